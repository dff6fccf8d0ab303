//! The external loads, written once for every tether level: gravity, the drag law of a tether
//! segment (normal cross-flow and tangential skin friction) and of the end body, and their
//! velocity derivatives for implicit steps. The air density comes from [`super::atmosphere`].
//!
//! A segment of direction `e` (unit), length l and diameter d in the relative air velocity
//! v_rel = w - v (v the segment's own velocity) carries
//! F = rho l [k_n |v_n| v_n + k_t |v_t| v_t], with v_t = (v_rel . e) e, v_n = v_rel - v_t,
//! k_n = C_n d / 2 and k_t = C_t pi d / 2 (per metre: the cross-flow area d and the wetted
//! perimeter pi d). The body carries F = rho CdA |v_rel| v_rel / 2.

use nalgebra::SMatrix;

use super::chain::{ChainProperties, Vector};

/// A D x D matrix (kg/s for the drag derivatives).
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;

/// The drag-law constants per unit length and density, m: k_n = C_n d / 2, k_t = C_t pi d / 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragLaw {
    /// Normal coefficient C_n d / 2, m.
    pub kn: f64,
    /// Tangential coefficient C_t pi d / 2, m.
    pub kt: f64,
}

impl DragLaw {
    /// The drag law of a tether with these properties.
    pub fn of(p: &ChainProperties) -> Self {
        DragLaw {
            kn: 0.5 * p.cd_normal * p.diameter,
            kt: 0.5 * p.cd_tangential * std::f64::consts::PI * p.diameter,
        }
    }

    /// True when the segments carry no drag at all.
    pub fn is_zero(&self) -> bool {
        self.kn == 0.0 && self.kt == 0.0
    }

    /// Air load on a segment of direction `e` in the relative air velocity `v_rel` (m/s), N,
    /// for `rho_l` = density times segment length (kg/m^2).
    #[inline]
    pub fn segment<const D: usize>(
        &self,
        e: &Vector<D>,
        v_rel: &Vector<D>,
        rho_l: f64,
    ) -> Vector<D> {
        let vt_s = v_rel.dot(e);
        let v_n = v_rel - e * vt_s;
        (v_n * (self.kn * v_n.norm()) + e * (self.kt * vt_s.abs() * vt_s)) * rho_l
    }

    /// Derivative of [`DragLaw::segment`] with respect to `v_rel` at fixed `e`, kg/s
    /// (symmetric, positive semi-definite): rho l [2 k_t |v_t| e e^T + k_n (|v_n| P + v_n v_n^T / |v_n|)]
    /// with P = I - e e^T. The segment's own velocity enters v_rel with a minus sign.
    #[inline]
    pub fn segment_derivative<const D: usize>(
        &self,
        e: &Vector<D>,
        v_rel: &Vector<D>,
        rho_l: f64,
    ) -> Matrix<D> {
        let along = e * e.transpose();
        let proj = Matrix::<D>::identity() - along;
        let vt = v_rel.dot(e);
        let vn = v_rel - e * vt;
        let vn_norm = vn.norm();
        let mut dm = along * (2.0 * self.kt * vt.abs());
        if vn_norm > 0.0 {
            dm += (proj * vn_norm + vn * vn.transpose() / vn_norm) * self.kn;
        }
        dm * rho_l
    }
}

/// Segments [`DragLaw::half_loads`] evaluates side by side: independent chains that the
/// processor overlaps and packs two to a vector register (one segment's load is a chain of
/// about twenty dependent operations through a square root, and one segment at a time left
/// the processor waiting on it).
const SEGMENT_LANES: usize = 4;

impl DragLaw {
    /// Half the air load (N) of each segment of a chain into `half`: segment k runs from node
    /// k to node k + 1 (node 0 the attachment, of velocity `v_top`; `vel` the free nodes',
    /// flat, D per node, m/s) along the unit `e[k]`, its load [`DragLaw::segment`] at the
    /// mean velocity and density of its end nodes (`rho` at nodes 0..=n, kg/m^3; `lengths`
    /// in m).
    ///
    /// The same operations in the same order as [`DragLaw::segment`] per segment, so the same
    /// bits: only blocks of [`SEGMENT_LANES`] segments go side by side.
    #[allow(clippy::too_many_arguments)]
    pub fn half_loads<const D: usize>(
        &self,
        wind: &Vector<D>,
        v_top: &Vector<D>,
        vel: &[f64],
        e: &[Vector<D>],
        rho: &[f64],
        lengths: &[f64],
        half: &mut [Vector<D>],
    ) {
        const L: usize = SEGMENT_LANES;
        let n = half.len();
        assert!(vel.len() == D * n && e.len() == n && rho.len() == n + 1 && lengths.len() == n);
        let one = |k: usize, v_prev: &Vector<D>| {
            let v_next = Vector::<D>::from_column_slice(&vel[D * k..D * k + D]);
            let rho_l = 0.5 * (rho[k] + rho[k + 1]) * lengths[k] * 0.5;
            self.segment(&e[k], &(wind - (v_prev + v_next) * 0.5), rho_l)
        };
        if n == 0 {
            return;
        }
        half[0] = one(0, v_top);
        let mut k0 = 1;
        while k0 + L <= n {
            // Velocities of nodes k0..=k0 + L (chunks k0 - 1..k0 + L), densities likewise.
            let v = &vel[D * (k0 - 1)..D * (k0 + L)];
            let r = &rho[k0..k0 + L + 1];
            let (ek, lk) = (&e[k0..k0 + L], &lengths[k0..k0 + L]);
            let mut vr = [[0.0; L]; D];
            let mut ec = [[0.0; L]; D];
            let mut rho_l = [0.0; L];
            for j in 0..L {
                for c in 0..D {
                    vr[c][j] = wind[c] - (v[D * j + c] + v[D * (j + 1) + c]) * 0.5;
                    ec[c][j] = ek[j][c];
                }
                rho_l[j] = 0.5 * (r[j] + r[j + 1]) * lk[j] * 0.5;
            }
            // v_t = v_rel . e, v_n = v_rel - v_t e, in nalgebra's order of the sums.
            let mut vt = [0.0; L];
            for j in 0..L {
                vt[j] = vr[0][j] * ec[0][j];
            }
            for c in 1..D {
                for j in 0..L {
                    vt[j] += vr[c][j] * ec[c][j];
                }
            }
            let mut vn = [[0.0; L]; D];
            for c in 0..D {
                for j in 0..L {
                    vn[c][j] = vr[c][j] - ec[c][j] * vt[j];
                }
            }
            let mut sq = [0.0; L];
            for j in 0..L {
                sq[j] = vn[0][j] * vn[0][j];
            }
            for row in &vn[1..] {
                for j in 0..L {
                    sq[j] += row[j] * row[j];
                }
            }
            let (mut across, mut along) = ([0.0; L], [0.0; L]);
            for j in 0..L {
                across[j] = self.kn * sq[j].sqrt();
                along[j] = self.kt * vt[j].abs() * vt[j];
            }
            for (j, h) in half[k0..k0 + L].iter_mut().enumerate() {
                for c in 0..D {
                    h[c] = (vn[c][j] * across[j] + ec[c][j] * along[j]) * rho_l[j];
                }
            }
            k0 += L;
        }
        for k in k0..n {
            let v_prev = Vector::<D>::from_column_slice(&vel[D * (k - 1)..D * k]);
            half[k] = one(k, &v_prev);
        }
    }
}

/// Drag on the end body in the relative air velocity `v_rel` (m/s), N, for density `rho`
/// (kg/m^3) and drag area `cd_area` (m^2).
#[inline]
pub fn body_drag<const D: usize>(v_rel: &Vector<D>, rho: f64, cd_area: f64) -> Vector<D> {
    v_rel * (0.5 * rho * cd_area * v_rel.norm())
}

/// Derivative of [`body_drag`] with respect to `v_rel`, kg/s:
/// rho CdA (|v| I + v v^T / |v|) / 2 (zero at |v| = 0, where the drag is flat).
#[inline]
pub fn body_drag_derivative<const D: usize>(
    v_rel: &Vector<D>,
    rho: f64,
    cd_area: f64,
) -> Matrix<D> {
    let speed = v_rel.norm();
    if speed > 0.0 {
        (Matrix::<D>::identity() * speed + v_rel * v_rel.transpose() / speed)
            * (0.5 * rho * cd_area)
    } else {
        Matrix::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocked loads are the per-segment law to the bit, for chains that fill whole
    /// blocks, leave a tail, or are shorter than one block, planar and spatial.
    #[test]
    fn half_loads_match_the_segment_law_bit_for_bit() {
        fn check<const D: usize>(n: usize) {
            let law = DragLaw {
                kn: 0.0018,
                kt: 4.7e-5,
            };
            let wave = |k: usize, c: usize| ((k * 7 + c * 3) as f64 * 0.37).sin();
            let wind = Vector::<D>::from_fn(|c, _| 5.0 - c as f64);
            let v_top = Vector::<D>::from_fn(|c, _| 0.3 * wave(0, c));
            let vel: Vec<f64> = (0..D * n).map(|i| 2.0 * wave(i / D + 1, i % D)).collect();
            let e: Vec<Vector<D>> = (0..n)
                .map(|k| Vector::<D>::from_fn(|c, _| wave(k, c) - 0.5).normalize())
                .collect();
            let rho: Vec<f64> = (0..=n).map(|k| 1.0 - 0.01 * k as f64).collect();
            let lengths: Vec<f64> = (0..n).map(|k| 0.5 + 0.1 * wave(k, 2)).collect();
            let mut half = vec![Vector::<D>::zeros(); n];
            law.half_loads(&wind, &v_top, &vel, &e, &rho, &lengths, &mut half);
            for k in 0..n {
                let v_prev = match k {
                    0 => v_top,
                    _ => Vector::<D>::from_column_slice(&vel[D * (k - 1)..D * k]),
                };
                let v_next = Vector::<D>::from_column_slice(&vel[D * k..D * k + D]);
                let v_rel = wind - (v_prev + v_next) * 0.5;
                let rho_l = 0.5 * (rho[k] + rho[k + 1]) * lengths[k] * 0.5;
                let want = law.segment(&e[k], &v_rel, rho_l);
                for c in 0..D {
                    assert_eq!(half[k][c].to_bits(), want[c].to_bits(), "n {n} k {k} c {c}");
                }
            }
        }
        for n in [1, 2, 4, 5, 8, 9, 11, 100] {
            check::<2>(n);
            check::<3>(n);
        }
    }

    /// The derivatives against central differences of the loads (a cross-flow with an axial part).
    #[test]
    fn derivatives_match_differences() {
        let law = DragLaw {
            kn: 0.0018,
            kt: 4.7e-5,
        };
        let e = Vector::<3>::new(0.3, -0.2, -0.9).normalize();
        let v = Vector::<3>::new(7.0, -2.0, 1.5);
        let dm = law.segment_derivative(&e, &v, 0.9 * 5.5);
        let db = body_drag_derivative(&v, 0.9, 0.05);
        for j in 0..3 {
            let mut dv = Vector::<3>::zeros();
            dv[j] = 1e-6;
            let fd = (law.segment(&e, &(v + dv), 0.9 * 5.5)
                - law.segment(&e, &(v - dv), 0.9 * 5.5))
                / 2e-6;
            let bd = (body_drag(&(v + dv), 0.9, 0.05) - body_drag(&(v - dv), 0.9, 0.05)) / 2e-6;
            for i in 0..3 {
                assert!(
                    (fd[i] - dm[(i, j)]).abs() < 1e-9 * dm.amax(),
                    "segment {i}{j}"
                );
                assert!((bd[i] - db[(i, j)]).abs() < 1e-9 * db.amax(), "body {i}{j}");
            }
        }
    }
}
