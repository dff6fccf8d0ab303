//! The steady shape of the chain under constant attachment velocity and acceleration and a
//! uniform wind, solved directly (not by running the dynamics).
//!
//! In steady motion every node moves with the attachment, so each node is in equilibrium in
//! the attachment's frame: F_k(e_k) - m_k a_0 - T_k e_k + T_{k+1} e_{k+1} = 0. Sweeping from the
//! body up, T_k e_k = F_k - m_k a_0 + T_{k+1} e_{k+1}; the air load on link k depends on e_k, so
//! each link's direction is a small fixed point, solved by relaxation. With altitude-dependent
//! density the sweep is repeated until the node altitudes settle.

use super::chain::{Attachment, Chain, ChainProperties, Vector, up};
use super::loads::DragLaw;

/// Why no steady shape could be found.
#[derive(Clone, Debug, PartialEq)]
pub enum EquilibriumError {
    /// The net load below a link vanishes, so its direction is undefined (k is 1-based).
    NoLoad {
        /// The link.
        link: usize,
    },
    /// The fixed point for a link's direction did not converge (k is 1-based).
    NotConverged {
        /// The link.
        link: usize,
    },
}

impl std::fmt::Display for EquilibriumError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EquilibriumError::NoLoad { link } => write!(
                f,
                "no steady shape: the net load below link {link} is zero, so its direction is undefined"
            ),
            EquilibriumError::NotConverged { link } => {
                write!(
                    f,
                    "no steady shape: the direction of link {link} did not converge"
                )
            }
        }
    }
}

/// Writes the steady node positions and velocities (flat, `D * n` each) of a rigid chain for
/// the attachment motion `att` and wind `wind` (m/s).
pub fn solve<const D: usize>(
    chain: &Chain<D>,
    att: &Attachment<D>,
    wind: &Vector<D>,
    pos: &mut [f64],
    vel: &mut [f64],
) -> Result<(), EquilibriumError> {
    solve_shape(
        chain.properties(),
        chain.lengths(),
        chain.masses(),
        att,
        wind,
        pos,
        vel,
        None,
    )
}

/// The steady shape for segments of the given lengths (m, which also carry the drag) and node
/// masses m_0..m_n (kg): node positions and velocities (flat, `D * n` each) and, where asked,
/// the segment tensions T_1..T_n (N).
#[allow(clippy::too_many_arguments)]
pub fn solve_shape<const D: usize>(
    p: &ChainProperties,
    lengths: &[f64],
    m: &[f64],
    att: &Attachment<D>,
    wind: &Vector<D>,
    pos: &mut [f64],
    vel: &mut [f64],
    mut tensions: Option<&mut [f64]>,
) -> Result<(), EquilibriumError> {
    let n = lengths.len();
    let p = *p;
    let g = up::<D>() * (-p.gravity);
    let law = DragLaw::of(&p);
    let link_drag = |k: usize, e: &Vector<D>, v_rel: &Vector<D>, rho: f64| {
        law.segment(e, v_rel, rho * lengths[k])
    };
    let v_rel = wind - att.velocity;
    // Start from the straight-down shape for the densities.
    let mut z = Vec::with_capacity(n + 1);
    z.push(att.position[D - 1]);
    for l in lengths {
        z.push(z[z.len() - 1] - l);
    }
    let mut dirs = vec![-up::<D>(); n];
    let sweeps = if p.atmosphere.is_uniform() || p.drag_free() {
        1
    } else {
        20
    };
    for _ in 0..sweeps {
        let rho: Vec<f64> = z.iter().map(|&zi| p.atmosphere.density(zi)).collect();
        let mut below = Vector::<D>::zeros(); // T_{k+1} e_{k+1}
        let mut drag_share_from_below = Vector::<D>::zeros(); // half of link k+1's load on node k
        if p.body_cd_area != 0.0 {
            drag_share_from_below = v_rel * (0.5 * rho[n] * p.body_cd_area * v_rel.norm());
        }
        for k in (0..n).rev() {
            // Known part of node k+1's balance (1-based node k+1 = end of link k).
            let known = g * m[k + 1] - att.acceleration * m[k + 1] + drag_share_from_below + below;
            let rho_k = 0.5 * (rho[k] + rho[k + 1]);
            let mut e = dirs[k];
            let mut converged = false;
            let mut relax = 1.0;
            let mut iterations = 0;
            while iterations < 400 {
                iterations += 1;
                let t_vec = known + link_drag(k, &e, &v_rel, rho_k) * 0.5;
                let norm = t_vec.norm();
                if norm.is_nan() || norm <= 1e-300 {
                    return Err(EquilibriumError::NoLoad { link: k + 1 });
                }
                let target = t_vec / norm;
                let next = (e * (1.0 - relax) + target * relax).normalize();
                let change = (next - e).norm();
                e = next;
                if change < 1e-15 {
                    converged = true;
                    break;
                }
                if iterations % 50 == 0 {
                    relax *= 0.5;
                }
            }
            if !converged {
                return Err(EquilibriumError::NotConverged { link: k + 1 });
            }
            let load = link_drag(k, &e, &v_rel, rho_k);
            let t_vec = known + load * 0.5;
            below = t_vec;
            drag_share_from_below = load * 0.5;
            dirs[k] = t_vec.normalize();
            if let Some(t) = tensions.as_deref_mut() {
                t[k] = t_vec.norm();
            }
        }
        let mut r = att.position;
        let mut moved: f64 = 0.0;
        for k in 0..n {
            r += dirs[k] * lengths[k];
            moved = moved.max((r[D - 1] - z[k + 1]).abs());
            z[k + 1] = r[D - 1];
        }
        if moved < 1e-9 {
            break;
        }
    }
    let mut r = att.position;
    for k in 0..n {
        r += dirs[k] * lengths[k];
        pos[D * k..D * k + D].copy_from_slice(r.as_slice());
        vel[D * k..D * k + D].copy_from_slice(att.velocity.as_slice());
    }
    Ok(())
}

/// Writes the straight-down shape moving with the attachment.
pub fn hanging<const D: usize>(
    chain: &Chain<D>,
    att: &Attachment<D>,
    pos: &mut [f64],
    vel: &mut [f64],
) {
    let mut r = att.position;
    for k in 0..chain.links() {
        r -= up::<D>() * chain.lengths()[k];
        pos[D * k..D * k + D].copy_from_slice(r.as_slice());
        vel[D * k..D * k + D].copy_from_slice(att.velocity.as_slice());
    }
}
