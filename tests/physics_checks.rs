//! Physics verification of the chain model against exact values, conservation laws and the
//! independent dense Kane formulation (the "Checks every implementation should pass" of
//! `spec/model.md`), at the level of `Chain`, `equilibrium` and `Dopri5`.
//!
//! Run with `cargo test --release --test physics_checks -- --nocapture` to see the measured
//! errors. Sizes are chosen so the whole file runs in well under a second in release.

use nalgebra::{DMatrix, Vector2, Vector3};
use tether::integrator::{Dopri5, System};
use tether::physics::atmosphere::{Atmosphere, isa_density};
use tether::physics::chain::{Attachment, Chain, ChainProperties, Vector, node, up};
use tether::physics::equilibrium;
use tether::physics::kane::PlanarKane;

const G: f64 = 9.80665;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// SplitMix64: a tiny deterministic generator, so every run checks the same states.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn vector<const D: usize>(&mut self, scale: f64) -> Vector<D> {
        Vector::<D>::from_fn(|_, _| self.range(-scale, scale))
    }
    fn unit<const D: usize>(&mut self) -> Vector<D> {
        loop {
            let v = self.vector::<D>(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

/// Tether and body without air loads.
fn vacuum(linear_density: f64, body_mass: f64) -> ChainProperties {
    ChainProperties {
        linear_density,
        diameter: 0.003,
        cd_normal: 0.0,
        cd_tangential: 0.0,
        body_mass,
        body_cd_area: 0.0,
        gravity: G,
        atmosphere: Atmosphere::Constant(1.225),
    }
}

/// Tether and body with strong air loads (thick tether, large body), so that drag is a
/// sizeable part of every node force in the comparisons.
fn draggy(linear_density: f64, body_mass: f64, atmosphere: Atmosphere) -> ChainProperties {
    ChainProperties {
        linear_density,
        diameter: 0.02,
        cd_normal: 1.2,
        cd_tangential: 0.05,
        body_mass,
        body_cd_area: 0.3,
        gravity: G,
        atmosphere,
    }
}

/// Flat state slices of a chain whose link k has direction `dirs[k]`, hanging from `att`.
fn state_from_dirs<const D: usize>(
    chain: &Chain<D>,
    att: &Attachment<D>,
    dirs: &[Vector<D>],
) -> Vec<f64> {
    let mut pos = vec![0.0; D * chain.links()];
    let mut r = att.position;
    for (k, e) in dirs.iter().enumerate() {
        r += e * chain.lengths()[k];
        pos[D * k..D * k + D].copy_from_slice(r.as_slice());
    }
    pos
}

/// Energy of node 0, which rides with the attachment and is not in `Chain::energy`.
fn node0_energy<const D: usize>(chain: &Chain<D>, att: &Attachment<D>) -> f64 {
    let m0 = chain.masses()[0];
    0.5 * m0 * att.velocity.norm_squared() + m0 * G * att.position[D - 1]
}

/// Chain dynamics under a prescribed attachment motion, with three extra integrated
/// quantities appended to the state [positions, velocities]:
/// - the work done on the tether by the airship, W_top' = -F_top . v_0;
/// - the work of the air loads on nodes 0..n, W_air' = sum_i D_i . v_i;
/// - the impulse of the external loads on nodes 0..n less the top force,
///   J' = sum_i F_i - F_top, which by momentum balance equals d/dt sum_{i=0..n} m_i v_i.
struct Driven<'a, const D: usize, A: Fn(f64) -> Attachment<D>> {
    chain: &'a mut Chain<D>,
    attachment: A,
    wind: Vector<D>,
    pos_scale: f64,
    vel_scale: f64,
    energy_scale: f64,
    momentum_scale: f64,
}

impl<const D: usize, A: Fn(f64) -> Attachment<D>> Driven<'_, D, A> {
    fn nodes(&self) -> usize {
        D * self.chain.links()
    }
}

impl<const D: usize, A: Fn(f64) -> Attachment<D>> System for Driven<'_, D, A> {
    fn dim(&self) -> usize {
        2 * self.nodes() + 2 + D
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let m = self.nodes();
        let att = (self.attachment)(t);
        let (pos, rest) = y.split_at(m);
        let vel = &rest[..m];
        let (dpos, drest) = dy.split_at_mut(m);
        let (dvel, dextra) = drest.split_at_mut(m);
        dpos.copy_from_slice(vel);
        self.chain.evaluate(&att, &self.wind, pos, vel, dvel);
        let top = self.chain.top_force(&att);
        let g = self.chain.gravity();
        let masses = self.chain.masses();
        let forces = self.chain.forces();
        let mut air_power = (forces[0] - g * masses[0]).dot(&att.velocity);
        for i in 1..=self.chain.links() {
            air_power += (forces[i] - g * masses[i]).dot(&node::<D>(vel, i - 1));
        }
        let impulse_rate: Vector<D> = forces.iter().sum::<Vector<D>>() - top;
        dextra[0] = -top.dot(&att.velocity);
        dextra[1] = air_power;
        dextra[2..].copy_from_slice(impulse_rate.as_slice());
    }
    fn project(&mut self, t: f64, y: &mut [f64]) {
        let m = self.nodes();
        let att = (self.attachment)(t);
        let (pos, rest) = y.split_at_mut(m);
        self.chain.project(&att, pos, &mut rest[..m]);
    }
    fn scale(&self, s: &mut [f64]) {
        let m = self.nodes();
        s[..m].iter_mut().for_each(|x| *x = self.pos_scale);
        s[m..2 * m].iter_mut().for_each(|x| *x = self.vel_scale);
        s[2 * m] = self.energy_scale;
        s[2 * m + 1] = self.energy_scale;
        s[2 * m + 2..]
            .iter_mut()
            .for_each(|x| *x = self.momentum_scale);
    }
}

/// A `Driven` system with the error scales of the chain: positions by the length L, velocities
/// by sqrt(g L) (at least `v_min`), energies by M g L, momenta by M sqrt(g L).
fn driven<const D: usize, A: Fn(f64) -> Attachment<D>>(
    chain: &mut Chain<D>,
    attachment: A,
    wind: Vector<D>,
    v_min: f64,
) -> Driven<'_, D, A> {
    let length = chain.total_length();
    let mass: f64 = chain.masses().iter().sum();
    let vel_scale = (G * length).sqrt().max(v_min);
    Driven {
        chain,
        attachment,
        wind,
        pos_scale: length,
        vel_scale,
        energy_scale: mass * G * length,
        momentum_scale: mass * vel_scale,
    }
}

/// Eigenvalues omega^2 (ascending, 1/s^2) of the small planar oscillations about the straight
/// hanging shape of a chain with a fixed top, from a central-difference Jacobian of the
/// horizontal node accelerations with respect to the horizontal node displacements.
///
/// Displacing node j sideways by eps keeps every link length to O(eps^2), i.e. stays on the
/// constraint manifold to first order, so the Jacobian is the linearized dynamics
/// x'' = -M^-1 K x with K symmetric. M^(1/2) (M^-1 K) M^(-1/2) is then symmetric, and its
/// eigenvalues are the omega^2. Central differences are exact for the linear part and the
/// accelerations are odd in x, so the truncation error is O((eps/l)^2) (measured: (eps/l)^2
/// for one link, ~100 (eps/l)^2 for the top mode of 20 links). The horizontal accelerations
/// are all proportional to the displacements (nothing large cancels in them), so round-off
/// stays at ~n eps_machine relative. With eps = 1e-7 l both are ~1e-12.
fn hanging_omega_squared(chain: &mut Chain<2>) -> Vec<f64> {
    let n = chain.links();
    let att = Attachment::at_rest(Vector2::zeros());
    let mut pos = vec![0.0; 2 * n];
    let mut vel = vec![0.0; 2 * n];
    equilibrium::hanging(chain, &att, &mut pos, &mut vel);
    let wind = Vector2::zeros();
    let eps = 1e-7
        * chain
            .lengths()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
    let mut jac = DMatrix::<f64>::zeros(n, n);
    let (mut acc_plus, mut acc_minus) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    for j in 0..n {
        let mut p = pos.clone();
        p[2 * j] = pos[2 * j] + eps;
        chain.evaluate(&att, &wind, &p, &vel, &mut acc_plus);
        p[2 * j] = pos[2 * j] - eps;
        chain.evaluate(&att, &wind, &p, &vel, &mut acc_minus);
        for i in 0..n {
            jac[(i, j)] = -(acc_plus[2 * i] - acc_minus[2 * i]) / (2.0 * eps);
        }
    }
    let m = &chain.masses()[1..];
    let sym = DMatrix::<f64>::from_fn(n, n, |i, j| jac[(i, j)] * (m[i] / m[j]).sqrt());
    let asym = (&sym - sym.transpose()).amax() / sym.amax();
    assert!(
        asym < 1e-8,
        "the linearized stiffness is not symmetric: {asym:e}"
    );
    let sym = (&sym + sym.transpose()) * 0.5;
    let mut w2: Vec<f64> = sym.symmetric_eigen().eigenvalues.iter().copied().collect();
    w2.sort_by(f64::total_cmp);
    w2
}

/// L_n(x) and L_n'(x) from the three-term recurrence
/// (k+1) L_{k+1} = (2k+1-x) L_k - k L_{k-1}, with x L_n' = n (L_n - L_{n-1}).
fn laguerre(n: usize, x: f64) -> (f64, f64) {
    let (mut prev, mut cur) = (0.0, 1.0); // L_{-1} (unused), L_0
    for k in 0..n {
        let next = ((2 * k + 1) as f64 - x) * cur / (k + 1) as f64
            - if k > 0 {
                k as f64 * prev / (k + 1) as f64
            } else {
                0.0
            };
        prev = cur;
        cur = next;
    }
    (cur, n as f64 * (cur - prev) / x)
}

/// Roots of the Laguerre polynomial L_n, ascending: Golub-Welsch (eigenvalues of the Jacobi
/// matrix of the monic recurrence x p_k = p_{k+1} + (2k+1) p_k + k^2 p_{k-1}, i.e. diagonal
/// 2k+1 and off-diagonal k), each polished by Newton on the recurrence. Asserts the two agree
/// and that the polished value is a root.
fn laguerre_roots(n: usize) -> Vec<f64> {
    let jacobi = DMatrix::<f64>::from_fn(n, n, |i, j| {
        if i == j {
            (2 * i + 1) as f64
        } else if i.abs_diff(j) == 1 {
            i.max(j) as f64
        } else {
            0.0
        }
    });
    let mut roots: Vec<f64> = jacobi
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    roots.sort_by(f64::total_cmp);
    for x in roots.iter_mut() {
        let start = *x;
        for _ in 0..20 {
            let (p, dp) = laguerre(n, *x);
            *x -= p / dp;
        }
        assert!(
            (*x - start).abs() < 1e-10 * start,
            "Golub-Welsch {start} vs Newton {x}"
        );
        let (p, dp) = laguerre(n, *x);
        assert!((p / dp).abs() < 1e-13 * *x, "L_{n}({x}) = {p}");
    }
    roots
}

// ---------------------------------------------------------------------------------------------
// 1. Dense Kane vs the O(n) solver
// ---------------------------------------------------------------------------------------------

/// The Kane mass matrix M_jk = S_max(j,k) l_j l_k cos(theta_j - theta_k), for its condition number.
fn kane_mass_matrix(kane: &PlanarKane) -> DMatrix<f64> {
    let n = kane.theta.len();
    let s: Vec<f64> = (0..n).map(|k| kane.mass[k..].iter().sum()).collect();
    DMatrix::from_fn(n, n, |j, k| {
        s[j.max(k)] * kane.length[j] * kane.length[k] * (kane.theta[j] - kane.theta[k]).cos()
    })
}

/// The O(n) maximal-coordinate solver reproduces theta'' and tensions of the dense Kane equations.
#[test]
fn fast_solver_matches_dense_kane_on_random_planar_states() {
    let mut rng = Rng(0x5eed_0001);
    let (mut worst_acc, mut worst_tension, mut worst_cond): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut cases = 0;
    for case in 0..240usize {
        let n = 1 + case % 12;
        let nominal = rng.range(0.5, 5.0);
        let lengths: Vec<f64> = (0..n).map(|_| nominal * rng.range(0.3, 2.0)).collect();
        let atmosphere = if case.is_multiple_of(2) {
            Atmosphere::Isa
        } else {
            Atmosphere::Constant(rng.range(0.5, 1.3))
        };
        let props = draggy(rng.range(0.01, 1.0), rng.range(0.0, 20.0), atmosphere);
        let mut chain = Chain::<2>::new(props, lengths.clone());
        // The first link's length may vary (payout and reel-in, l'_1 of either sign, with
        // l''_1); every fourth state keeps it fixed. Paying out adds the thrust of the joining
        // material to node 1's force, which `forces()` reports and Kane takes as external.
        let (rate, accel) = if case.is_multiple_of(4) {
            (0.0, 0.0)
        } else {
            (rng.range(-3.0, 3.0), rng.range(-1.0, 1.0))
        };
        chain.set_top(lengths[0], rate, accel);
        let mut length_dot = vec![0.0; n];
        let mut length_ddot = vec![0.0; n];
        length_dot[0] = rate;
        length_ddot[0] = accel;
        // Three families: near hanging, moderate, and anywhere (folded chains included).
        let spread = [1e-3, 0.6, std::f64::consts::PI][case % 3];
        let omega = (G / nominal).sqrt();
        let kane = PlanarKane {
            theta: (0..n).map(|_| rng.range(-spread, spread)).collect(),
            theta_dot: (0..n)
                .map(|_| rng.range(-2.0, 2.0) * omega * spread.min(1.0))
                .collect(),
            length: lengths.clone(),
            length_dot,
            length_ddot,
            mass: chain.masses()[1..].to_vec(),
        };
        let att = Attachment {
            position: Vector2::new(rng.range(-100.0, 100.0), rng.range(200.0, 3000.0)),
            velocity: rng.vector::<2>(20.0),
            acceleration: rng.vector::<2>(3.0),
        };
        let wind = rng.vector::<2>(15.0);
        let (p, v) = kane.nodes(att.position, att.velocity);
        let pos: Vec<f64> = p.iter().flat_map(|r| [r.x, r.y]).collect();
        let vel: Vec<f64> = v.iter().flat_map(|r| [r.x, r.y]).collect();
        let mut acc = vec![0.0; 2 * n];
        chain.evaluate(&att, &wind, &pos, &vel, &mut acc);
        let forces: Vec<Vector2<f64>> = chain.forces()[1..].to_vec();
        let dense = kane.theta_ddot(&forces, att.acceleration);

        // theta''_k = (u_k . (a_k - a_{k-1}) - 2 l'_k theta'_k) / l_k from the O(n) accelerations.
        let mut a_prev = att.acceleration;
        let mut scale_acc: f64 = 0.0;
        let mut err_acc: f64 = 0.0;
        for k in 0..n {
            let a = node::<2>(&acc, k);
            let fast = (kane.u(k).dot(&(a - a_prev))
                - 2.0 * kane.length_dot[k] * kane.theta_dot[k])
                / lengths[k];
            a_prev = a;
            err_acc = err_acc.max((fast - dense[k]).abs());
            scale_acc = scale_acc.max(dense[k].abs());
        }
        // Scale: the largest theta'' or the gravity scale g / l_min, whichever is larger (near
        // hanging and at rest every theta'' may be small).
        let l_min = lengths.iter().copied().fold(f64::INFINITY, f64::min);
        let scale_acc = scale_acc.max(G / l_min);

        // Dense node accelerations
        // a_k = a_{k-1} + (l''_k - l_k theta'_k^2) e_k + (l_k theta''_k + 2 l'_k theta'_k) u_k,
        // then T_k = e_k . sum_{i>=k} (F_i - m_i a_i).
        let mut a = att.acceleration;
        let mut a_dense = Vec::with_capacity(n);
        for j in 0..n {
            let (l, ld, ldd, w) = (
                lengths[j],
                kane.length_dot[j],
                kane.length_ddot[j],
                kane.theta_dot[j],
            );
            a += kane.e(j) * (ldd - l * w * w) + kane.u(j) * (l * dense[j] + 2.0 * ld * w);
            a_dense.push(a);
        }
        let mut below = Vector2::zeros();
        let mut err_t: f64 = 0.0;
        let mut scale_t: f64 = 0.0;
        for k in (0..n).rev() {
            below += forces[k] - a_dense[k] * kane.mass[k];
            let t_dense = kane.e(k).dot(&below);
            err_t = err_t.max((chain.tensions()[k] - t_dense).abs());
            scale_t = scale_t.max(t_dense.abs()).max(forces[k].norm());
        }
        let sv = kane_mass_matrix(&kane).singular_values();
        let cond = sv.max() / sv.min();
        // Both solve the same well-posed linear problem in different coordinates: the dense
        // LU loses about cond(M) eps (cond(M) reaches ~1e5 here, from node-mass ratios up to
        // ~1e3 and link-length ratios up to ~7), the Thomas solve only O(n eps). 1e-9 of the
        // scale is ~50 times the worst cond(M) eps.
        let (rel_acc, rel_t) = (err_acc / scale_acc, err_t / scale_t);
        assert!(
            rel_acc < 1e-9,
            "case {case} (n = {n}, spread {spread}, l'_1 = {rate}): theta'' error {rel_acc:e}, cond {cond:e}"
        );
        assert!(
            rel_t < 1e-9,
            "case {case} (n = {n}, spread {spread}, l'_1 = {rate}): tension error {rel_t:e}, cond {cond:e}"
        );
        worst_acc = worst_acc.max(rel_acc);
        worst_tension = worst_tension.max(rel_t);
        worst_cond = worst_cond.max(cond);
        cases += 1;
    }
    assert!(
        worst_cond < 1e6,
        "the states are worse conditioned than the tolerance assumes: {worst_cond:e}"
    );
    println!(
        "dense Kane vs O(n), {cases} states: theta'' rel err {worst_acc:.2e}, tension rel err \
         {worst_tension:.2e}, worst cond(M) {worst_cond:.1e}"
    );
}

/// Node masses follow the half-half rule and node forces are gravity, the spec's drag (ISA) and the payout thrust.
#[test]
fn node_masses_and_forces_match_spec_lumping_drag_and_thrust() {
    let mut rng = Rng(0x5eed_0002);
    let mut worst: f64 = 0.0;
    for case in 0..40usize {
        let n = 1 + case % 9;
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(1.0, 30.0)).collect();
        let props = draggy(rng.range(0.001, 0.1), rng.range(0.0, 30.0), Atmosphere::Isa);
        let mut chain = Chain::<3>::new(props, lengths.clone());
        let att = Attachment {
            position: Vector3::new(0.0, 0.0, rng.range(300.0, 12_000.0)),
            velocity: rng.vector::<3>(30.0),
            acceleration: rng.vector::<3>(2.0),
        };
        let wind = rng.vector::<3>(20.0);
        let dirs: Vec<Vector3<f64>> = (0..n).map(|_| rng.unit::<3>()).collect();
        let pos = state_from_dirs(&chain, &att, &dirs);
        let vel: Vec<f64> = (0..3 * n).map(|_| rng.range(-30.0, 30.0)).collect();
        // Payout (l'_1 > 0) adds the thrust of the joining material; reel-in does not.
        let rate = if case.is_multiple_of(3) {
            0.0
        } else {
            rng.range(-2.0, 2.0)
        };
        chain.set_top(lengths[0], rate, 0.0);
        let mut acc = vec![0.0; 3 * n];
        chain.evaluate(&att, &wind, &pos, &vel, &mut acc);

        // The half-half lumping: m_0 = mu l_1 / 2, m_i = mu (l_i + l_{i+1}) / 2, m_n = mu l_n / 2 + M.
        let mu = props.linear_density;
        let m: Vec<f64> = (0..=n)
            .map(|i| {
                let above = if i > 0 { lengths[i - 1] } else { 0.0 };
                let below = if i < n { lengths[i] } else { 0.0 };
                0.5 * mu * (above + below) + if i == n { props.body_mass } else { 0.0 }
            })
            .collect();
        for (i, (a, b)) in chain.masses().iter().zip(&m).enumerate() {
            assert!(
                (a - b).abs() <= 1e-15 * b.max(1.0),
                "case {case}: m_{i} = {a} vs {b}"
            );
        }
        // Independent evaluation of the spec's loads.
        let mut f: Vec<Vector3<f64>> = m.iter().map(|mi| Vector3::new(0.0, 0.0, -G * mi)).collect();
        let r = |i: usize| {
            if i == 0 {
                att.position
            } else {
                node::<3>(&pos, i - 1)
            }
        };
        let v = |i: usize| {
            if i == 0 {
                att.velocity
            } else {
                node::<3>(&vel, i - 1)
            }
        };
        for k in 1..=n {
            let e = (r(k) - r(k - 1)).normalize();
            let rho = 0.5 * (isa_density(r(k - 1).z) + isa_density(r(k).z));
            let v_rel = wind - (v(k - 1) + v(k)) * 0.5;
            let v_t = e * v_rel.dot(&e);
            let v_n = v_rel - v_t;
            let l = lengths[k - 1];
            let load = v_n * (0.5 * rho * props.cd_normal * props.diameter * l * v_n.norm())
                + v_t
                    * (0.5
                        * rho
                        * props.cd_tangential
                        * std::f64::consts::PI
                        * props.diameter
                        * l
                        * v_t.norm());
            f[k - 1] += load * 0.5;
            f[k] += load * 0.5;
        }
        let w_b = wind - v(n);
        f[n] += w_b * (0.5 * isa_density(r(n).z) * props.body_cd_area * w_b.norm());
        if rate > 0.0 {
            // (mu L' / 2) (v_exit - v_1) with v_exit = v_0 + L' e_1.
            let v_exit = v(0) + (r(1) - r(0)).normalize() * rate;
            f[1] += (v_exit - v(1)) * (0.5 * mu * rate);
        }
        let scale = f.iter().map(|x| x.norm()).fold(0.0, f64::max);
        for (i, fi) in f.iter().enumerate() {
            let err = (chain.forces()[i] - fi).norm() / scale;
            // The same formula evaluated in a different order: a few ulps of the largest load.
            assert!(
                err < 1e-13,
                "case {case}, node {i}: {:?} vs {fi:?} ({err:e})",
                chain.forces()[i]
            );
            worst = worst.max(err);
        }
    }
    println!("node forces vs spec formula: rel err {worst:.2e}");
}

// ---------------------------------------------------------------------------------------------
// 2. Static hang
// ---------------------------------------------------------------------------------------------

fn check_static_hang<const D: usize>(rng: &mut Rng) -> f64 {
    let mut worst: f64 = 0.0;
    for n in [1, 2, 7, 50] {
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.5, 20.0)).collect();
        let (mu, body) = (rng.range(0.001, 0.5), rng.range(0.0, 25.0));
        // With drag on: a chain at rest in still air has no air load.
        let mut chain = Chain::<D>::new(draggy(mu, body, Atmosphere::Isa), lengths.clone());
        let mut pos_att = Vector::<D>::zeros();
        pos_att[D - 1] = 1500.0;
        let att = Attachment::at_rest(pos_att);
        let mut pos = vec![0.0; D * n];
        let mut vel = vec![0.0; D * n];
        equilibrium::hanging(&chain, &att, &mut pos, &mut vel);
        let mut acc = vec![0.0; D * n];
        chain.evaluate(&att, &Vector::<D>::zeros(), &pos, &vel, &mut acc);
        let weight = G * (body + mu * lengths.iter().sum::<f64>());
        let expected = up::<D>() * (-weight);
        let err = (chain.top_force(&att) - expected).norm() / weight;
        // Sums of n positive terms: rounding ~ n eps relative; 1e-12 covers n = 50.
        assert!(
            err < 1e-12,
            "D = {D}, n = {n}: top force {:?} vs {expected:?}",
            chain.top_force(&att)
        );
        let accel = acc.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        assert!(
            accel < 1e-12 * G,
            "D = {D}, n = {n}: hanging chain accelerates, |a| = {accel:e}"
        );
        worst = worst.max(err);
    }
    worst
}

/// Hanging at rest, the top force is exactly the total weight g (M + mu L), spatial and planar.
#[test]
fn static_hang_top_force_equals_total_weight() {
    let mut rng = Rng(0x5eed_0003);
    let e3 = check_static_hang::<3>(&mut rng);
    let e2 = check_static_hang::<2>(&mut rng);
    println!("static hang top force rel err: spatial {e3:.2e}, planar {e2:.2e}");
}

/// Issue 10, class 2: a body many orders heavier than the nodes. The link matrix
/// J M^-1 J^T has condition about n M / m there (the top tension was 1.3e-4 off the weight at
/// M / m = 1.8e12 with 1000 links); the articulated-body recursion only adds masses along the
/// chain. Hanging at rest, every link's tension equals the weight below it and every node
/// stays at rest, to round-off of sums of n terms, at mass ratios from 1e2 to 1e14.
#[test]
fn issue_10_static_hang_holds_at_extreme_body_to_node_mass_ratios() {
    let mut worst: f64 = 0.0;
    for n in [2usize, 100, 1000, 3000] {
        for ratio in [1e2, 1e6, 1e10, 1e14] {
            let l = 550.0 / n as f64;
            let body = 1e5;
            let mu = body / ratio / l;
            let lengths = vec![l; n];
            let mut chain = Chain::<3>::new(draggy(mu, body, Atmosphere::Isa), lengths);
            let att = Attachment::at_rest(Vector::<3>::new(0.0, 0.0, 3000.0));
            let mut pos = vec![0.0; 3 * n];
            let mut vel = vec![0.0; 3 * n];
            equilibrium::hanging(&chain, &att, &mut pos, &mut vel);
            let mut acc = vec![0.0; 3 * n];
            chain.evaluate(&att, &Vector::<3>::zeros(), &pos, &vel, &mut acc);
            let masses = chain.masses().to_vec();
            for (k, t) in chain.tensions().iter().enumerate() {
                let below: f64 = masses[k + 1..].iter().sum();
                let err = (t - G * below).abs() / (G * below);
                // n eps: each tension sums up to n masses.
                assert!(
                    err < 4.0 * n as f64 * f64::EPSILON,
                    "n = {n}, M/m = {ratio:e}: link {k} tension {t} vs weight below {}",
                    G * below
                );
                worst = worst.max(err);
            }
            let accel = acc.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            assert!(
                accel < 1e-9 * G,
                "n = {n}, M/m = {ratio:e}: the hanging chain accelerates, |a| = {accel:e}"
            );
        }
    }
    println!("extreme mass ratios: worst tension error {worst:.2e}");
}

// ---------------------------------------------------------------------------------------------
// 3. Pendulum
// ---------------------------------------------------------------------------------------------

/// Times at which `value` changes sign after `start`, found by marching with steps of `dt`
/// (at most `max_steps` of them) and refining each bracket by the Illinois variant of regula
/// falsi (bisection as a fallback) on fresh re-integrations from the start of the bracket.
fn zero_crossings<T>(
    start: T,
    dt: f64,
    count: usize,
    max_steps: usize,
    advance: impl Fn(&T, f64) -> T,
    value: impl Fn(&T) -> f64,
) -> Vec<f64> {
    let mut times = Vec::new();
    let mut state = start;
    let mut f_a = value(&state);
    for step in 0..max_steps {
        if times.len() == count {
            break;
        }
        let next = advance(&state, dt);
        let f_b = value(&next);
        if f_a != 0.0 && f_a.signum() != f_b.signum() {
            let (mut lo, mut hi, mut f_lo, mut f_hi) = (0.0, dt, f_a, f_b);
            let mut side = 0;
            for _ in 0..60 {
                let mut tau = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
                if !(tau > lo && tau < hi) {
                    tau = 0.5 * (lo + hi);
                }
                let f = value(&advance(&state, tau));
                if f == 0.0 {
                    (lo, hi) = (tau, tau);
                } else if f.signum() == f_lo.signum() {
                    (lo, f_lo) = (tau, f);
                    if side == -1 {
                        f_hi *= 0.5;
                    }
                    side = -1;
                } else {
                    (hi, f_hi) = (tau, f);
                    if side == 1 {
                        f_lo *= 0.5;
                    }
                    side = 1;
                }
                if hi - lo <= 1e-14 * dt {
                    break;
                }
            }
            times.push(step as f64 * dt + 0.5 * (lo + hi));
        }
        state = next;
        f_a = f_b;
    }
    assert_eq!(
        times.len(),
        count,
        "found only {} zero crossings",
        times.len()
    );
    times
}

/// Period (s) of a single massless link of length `l` carrying a point mass, released at rest
/// from angle `theta0`, integrated by `Chain` + `Dopri5` at relative tolerance `tol`.
fn pendulum_period(l: f64, theta0: f64, tol: f64) -> f64 {
    let chain = Chain::<2>::new(vacuum(0.0, 2.5), vec![l]);
    let att = Attachment::at_rest(Vector2::zeros());
    // [x, z, x', z', W_top, W_air, J_x, J_z]
    let y0 = vec![
        l * theta0.sin(),
        -l * theta0.cos(),
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    let t0 = 2.0 * std::f64::consts::PI * (l / G).sqrt();
    let advance = |y: &Vec<f64>, tau: f64| {
        let mut c = chain.clone();
        let mut sys = driven(&mut c, |_| att, Vector2::zeros(), 0.0);
        let mut y = y.clone();
        Dopri5::new()
            .integrate(&mut sys, 0.0, tau, &mut y, tol)
            .expect("pendulum integrates");
        y
    };
    // x of the mass crosses zero at T/4, 3T/4, ...: 8 crossings span 3.5 periods.
    let times = zero_crossings(y0, t0 / 16.0, 8, 200, advance, |y| y[0]);
    2.0 * (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
}

/// Exact period of the plane pendulum: T = 2 pi sqrt(l/g) / AGM(1, cos(theta0/2)).
fn exact_pendulum_period(l: f64, theta0: f64) -> f64 {
    let (mut a, mut b) = (1.0_f64, (0.5 * theta0).cos());
    // Quadratic convergence: 8 iterations reach round-off for any cos(theta0/2) > 1e-3.
    for _ in 0..8 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    2.0 * std::f64::consts::PI * (l / G).sqrt() / a
}

/// One massless link with an end mass, small amplitude: period 2 pi sqrt(l/g).
#[test]
fn single_link_small_amplitude_period_is_two_pi_sqrt_l_over_g() {
    let (l, theta0) = (3.0, 1e-3);
    let period = pendulum_period(l, theta0, 1e-12);
    let t0 = 2.0 * std::f64::consts::PI * (l / G).sqrt();
    let rel = period / t0 - 1.0;
    // Finite amplitude lengthens the period by theta0^2/16 = 6.25e-8 (next term
    // 11 theta0^4/3072 = 4e-15). With that correction the remaining error is the integration
    // error of the crossing times (tolerance 1e-12 over ~4 periods), so 1e-10 is a safe bound.
    let corrected = rel - theta0 * theta0 / 16.0;
    println!(
        "pendulum theta0 = {theta0}: T/T0 - 1 = {rel:.3e}, after theta0^2/16 correction {corrected:.2e}"
    );
    assert!(rel.abs() < 1e-7, "period {period} vs {t0}");
    assert!(
        corrected.abs() < 1e-10,
        "period {period} vs {t0}: {corrected:e} beyond the amplitude correction"
    );
}

/// One massless link with an end mass, large amplitude: the exact (elliptic-integral) period.
#[test]
fn single_link_large_amplitude_period_matches_elliptic_integral() {
    for (l, theta0) in [(1.0, 1.0), (7.0, 2.5)] {
        let period = pendulum_period(l, theta0, 1e-12);
        let exact = exact_pendulum_period(l, theta0);
        let rel = period / exact - 1.0;
        println!("pendulum theta0 = {theta0}: T/T_exact - 1 = {rel:.2e}");
        // The same integration error bound as for the small amplitude (tolerance 1e-12).
        assert!(
            rel.abs() < 1e-10,
            "theta0 = {theta0}: period {period} vs exact {exact}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Discrete chain: Laguerre roots. 5. Continuum limit: Bessel zeros.
// ---------------------------------------------------------------------------------------------

/// n equal masses on equal links: omega^2 = (g/l) x_k with x_k the roots of L_n.
#[test]
fn equal_mass_chain_frequencies_are_laguerre_roots() {
    let mut worst: f64 = 0.0;
    for n in [1, 2, 3, 4, 5, 6, 7, 8, 20] {
        let (l, mu) = (1.7, 0.4);
        // Body mass = half a segment: every free node then has the mass mu l.
        let mut chain = Chain::<2>::new(vacuum(mu, 0.5 * mu * l), vec![l; n]);
        let m = chain.masses();
        assert!(
            m[1..].iter().all(|&mi| (mi - mu * l).abs() < 1e-15),
            "unequal node masses {m:?}"
        );
        let w2 = hanging_omega_squared(&mut chain);
        let roots = laguerre_roots(n);
        let x_max = roots[n - 1];
        for (k, (w, x)) in w2.iter().zip(&roots).enumerate() {
            let got = w * l / G;
            // Eigenvalues of a symmetric matrix move by at most the norm of its perturbation
            // (Weyl), so the error is measured against the largest root. The Jacobian's
            // relative error is ~1e-12 (see `hanging_omega_squared`); 1e-10 is a margin of 100.
            let rel = (got - x).abs() / x_max;
            assert!(
                rel < 1e-10,
                "n = {n}, mode {}: omega^2 l/g = {got} vs Laguerre root {x}",
                k + 1
            );
            worst = worst.max(rel);
        }
    }
    println!("Laguerre roots: worst error of omega^2 l/g relative to the largest root {worst:.2e}");
}

/// Heavy chain, negligible body: omega_k sqrt(L/g) tends to j_{0,k}/2 as n grows.
#[test]
fn heavy_chain_frequencies_converge_to_bessel_zeros() {
    const J0: [f64; 3] = [2.404825557695773, 5.520078110286311, 8.653727912911013];
    let length = 40.0;
    let mu = 0.25;
    // Two lumpings of the same continuum: body = half a segment (equal node masses) and no
    // body at all (the last node carries half a segment).
    for body_fraction in [0.5, 0.0] {
        let mut previous = [f64::INFINITY; 3];
        for n in [25, 50, 100, 200] {
            let l = length / n as f64;
            let mut chain = Chain::<2>::new(vacuum(mu, body_fraction * mu * l), vec![l; n]);
            let w2 = hanging_omega_squared(&mut chain);
            let mut errors = [0.0; 3];
            for k in 0..3 {
                let got = w2[k].sqrt() * (length / G).sqrt();
                errors[k] = (got - 0.5 * J0[k]).abs() / (0.5 * J0[k]);
                // Discretization error is O(1/n) (about 1/(4n) for equal masses, O(1/n^2)
                // without a body): doubling n must cut it by at least 1.8 (the worst seen is
                // 1.86, mode 3 from n = 25 to 50, where higher-order terms still show).
                assert!(
                    errors[k] < previous[k] / 1.8,
                    "body {body_fraction}, n = {n}, mode {}: error not cut by 1.8",
                    k + 1
                );
            }
            println!(
                "continuum, body {body_fraction} segment, n = {n}: rel errors {:.2e} {:.2e} {:.2e}",
                errors[0], errors[1], errors[2]
            );
            if n == 200 {
                // Expected ~1/(4n) = 1.25e-3; the spec's 1 % is a loose upper bound.
                assert!(errors.iter().all(|&e| e < 0.01), "n = 200: {errors:?}");
            }
            previous = errors;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Energy
// ---------------------------------------------------------------------------------------------

/// Bound on the energy error that local error control admits: each accepted step is accurate
/// to tol times the scale of each component, which changes E = sum m (v^2/2 + g z) by at most
/// M (g pos_scale + sqrt(D) v_max vel_scale) tol; the projections move the state by less than
/// the local error. Summed over the accepted steps.
fn energy_error_bound(
    mass: f64,
    pos_scale: f64,
    vel_scale: f64,
    v_max: f64,
    d: usize,
    tol: f64,
    steps: u64,
) -> f64 {
    steps as f64 * tol * mass * (G * pos_scale + (d as f64).sqrt() * v_max * vel_scale)
}

/// No drag, fixed top: a large 3-D swing conserves energy.
#[test]
fn energy_is_conserved_with_fixed_top_and_no_drag() {
    let mut rng = Rng(0x5eed_0006);
    let n = 6;
    let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.5, 1.5)).collect();
    let mut chain = Chain::<3>::new(vacuum(0.3, 0.8), lengths.clone());
    let att = Attachment::at_rest(Vector3::new(1.0, -2.0, 50.0));
    // Far from hanging: links tilted up to ~80 degrees, with random velocities.
    let dirs: Vec<Vector3<f64>> = (0..n)
        .map(|_| (Vector3::new(rng.range(-2.5, 2.5), rng.range(-2.5, 2.5), -1.0)).normalize())
        .collect();
    let mut y = state_from_dirs(&chain, &att, &dirs);
    y.extend((0..3 * n).map(|_| rng.range(-2.0, 2.0)));
    y.extend([0.0; 5]);
    {
        let (pos, rest) = y.split_at_mut(3 * n);
        chain.project(&att, pos, &mut rest[..3 * n]);
    }
    let energy = |c: &Chain<3>, y: &[f64]| c.energy(&y[..3 * n], &y[3 * n..6 * n]);
    let e0 = energy(&chain, &y);
    let e_min = energy(&chain, &{
        let mut h = vec![0.0; 6 * n];
        let (p, v) = h.split_at_mut(3 * n);
        equilibrium::hanging(&chain, &att, p, v);
        h
    });
    let mass: f64 = chain.masses()[1..].iter().sum();
    let tol = 1e-10;
    let mut stepper = Dopri5::new();
    let mut worst: f64 = 0.0;
    let mut v_max: f64 = 0.0;
    let (pos_scale, vel_scale);
    {
        let c2 = chain.clone();
        let mut sys = driven(&mut chain, |_| att, Vector3::zeros(), 0.0);
        (pos_scale, vel_scale) = (sys.pos_scale, sys.vel_scale);
        for step in 0..200 {
            let t = 0.1 * step as f64;
            stepper
                .integrate(&mut sys, t, t + 0.1, &mut y, tol)
                .expect("swing integrates");
            worst = worst.max((energy(&c2, &y) - e0).abs());
            v_max = v_max.max(y[3 * n..6 * n].iter().fold(0.0, |a: f64, x| a.max(x.abs())));
        }
    }
    let swing = e0 - e_min;
    let bound = energy_error_bound(
        mass,
        pos_scale,
        vel_scale,
        v_max,
        3,
        tol,
        stepper.stats.accepted,
    );
    println!(
        "fixed top, 20 s swing: |E - E0| max {worst:.2e} J = {:.2e} of the swing energy {swing:.2} J \
         (bound {bound:.2e} J, {} steps)",
        worst / swing,
        stepper.stats.accepted
    );
    assert!(
        worst < bound,
        "energy drift {worst:e} J beyond the error-control bound {bound:e} J"
    );
    // The bound above is a worst case (every local error aligned with grad E, at the size of
    // the 4th-order estimate while the 5th-order solution is kept). A second, empirical bound:
    // 1e-6 of the swing energy, ~500 times the drift measured here (1.8e-9) and still a
    // million times tighter than any error in the forces or the projection would allow.
    assert!(
        worst < 1e-6 * swing,
        "energy drift {worst:e} J of a {swing} J swing"
    );
}

/// Sinusoidal 3-D motion of the attachment point at time t.
fn shaken(t: f64) -> Attachment<3> {
    let (w1, w2) = (1.3, 0.7);
    let (ax, ay, az) = (2.0, 1.0, 1.5);
    Attachment {
        position: Vector3::new(
            ax * (w1 * t).sin(),
            ay * (w2 * t).sin(),
            100.0 + az * (1.0 - (w1 * t).cos()),
        ),
        velocity: Vector3::new(
            ax * w1 * (w1 * t).cos(),
            ay * w2 * (w2 * t).cos(),
            az * w1 * (w1 * t).sin(),
        ),
        acceleration: Vector3::new(
            -ax * w1 * w1 * (w1 * t).sin(),
            -ay * w2 * w2 * (w2 * t).sin(),
            az * w1 * w1 * (w1 * t).cos(),
        ),
    }
}

/// Runs a chain hanging from `shaken` for 20 s and checks the energy balance
/// E(t) - E(0) = W_top + W_air at every 0.1 s, E including node 0; returns (worst error, max |W_top|, max |W_air|).
fn check_moving_top_energy(wind: Vector3<f64>, with_drag: bool) -> (f64, f64, f64) {
    let n = 8;
    let props = if with_drag {
        draggy(0.2, 1.0, Atmosphere::Isa)
    } else {
        vacuum(0.2, 1.0)
    };
    let mut chain = Chain::<3>::new(props, vec![1.25; n]);
    let att0 = shaken(0.0);
    let mut y = vec![0.0; 6 * n + 5];
    {
        let (p, v) = y[..6 * n].split_at_mut(3 * n);
        equilibrium::hanging(&chain, &att0, p, v);
    }
    let total = |c: &Chain<3>, y: &[f64], t: f64| {
        c.energy(&y[..3 * n], &y[3 * n..6 * n]) + node0_energy(c, &shaken(t))
    };
    let e0 = total(&chain, &y, 0.0);
    let mass: f64 = chain.masses().iter().sum();
    let tol = 1e-10;
    let mut stepper = Dopri5::new();
    let (mut worst, mut w_top, mut w_air, mut v_max): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    let c2 = chain.clone();
    let mut sys = driven(&mut chain, shaken, wind, 0.0);
    let (pos_scale, vel_scale, energy_scale) = (sys.pos_scale, sys.vel_scale, sys.energy_scale);
    for step in 0..200 {
        let t = 0.1 * step as f64;
        stepper
            .integrate(&mut sys, t, t + 0.1, &mut y, tol)
            .expect("shaken chain integrates");
        let balance = total(&c2, &y, t + 0.1) - e0 - y[6 * n] - y[6 * n + 1];
        worst = worst.max(balance.abs());
        w_top = w_top.max(y[6 * n].abs());
        w_air = w_air.max(y[6 * n + 1].abs());
        v_max = v_max.max(y[3 * n..6 * n].iter().fold(0.0, |a: f64, x| a.max(x.abs())));
    }
    // The error-control bound on E plus that on the two integrated works (tol * energy_scale per step each).
    let steps = stepper.stats.accepted;
    let bound = energy_error_bound(mass, pos_scale, vel_scale, v_max, 3, tol, steps)
        + 2.0 * steps as f64 * tol * energy_scale;
    assert!(
        worst < bound,
        "drag {with_drag}: energy balance off by {worst:e} J (bound {bound:e} J)"
    );
    println!(
        "moving top, drag {with_drag}: |dE - W_top - W_air| max {worst:.2e} J, max |W_top| {w_top:.2} J, \
         max |W_air| {w_air:.2} J (bound {bound:.1e} J, {steps} steps)"
    );
    (worst, w_top, w_air)
}

/// Moving top, no drag: the energy change equals the work -integral(F_top . v_0) of the top force.
#[test]
fn energy_change_equals_top_force_work_with_moving_top() {
    let (worst, w_top, w_air) = check_moving_top_energy(Vector3::zeros(), false);
    assert!(w_air == 0.0, "air work {w_air} without drag");
    assert!(
        w_top > 1.0,
        "the test is void: the top did no work ({w_top} J)"
    );
    // Empirically far tighter than the worst-case bound (measured 2e-10 of the work); 1e-7 of
    // the work exchanged leaves a margin of ~500 and would catch a missing m_0 a_0 in F_top.
    assert!(
        worst < 1e-7 * w_top,
        "energy balance {worst:e} J vs work {w_top} J"
    );
}

/// Moving top with drag and wind: energy change equals top-force work plus the work of the air loads.
#[test]
fn energy_change_equals_top_and_air_work_with_drag() {
    let (worst, w_top, w_air) = check_moving_top_energy(Vector3::new(4.0, -3.0, 0.0), true);
    assert!(
        w_top > 1.0 && w_air > 1.0,
        "the test is void: W_top {w_top} J, W_air {w_air} J"
    );
    assert!(
        worst < 1e-7 * w_top.max(w_air),
        "energy balance {worst:e} J vs works {w_top} J, {w_air} J"
    );
}

// ---------------------------------------------------------------------------------------------
// 7. Momentum balance
// ---------------------------------------------------------------------------------------------

fn check_momentum_identity<const D: usize>(rng: &mut Rng) -> f64 {
    let mut worst: f64 = 0.0;
    for case in 0..60 {
        let n = 1 + case % 15;
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.3, 10.0)).collect();
        let props = draggy(rng.range(0.01, 0.5), rng.range(0.0, 20.0), Atmosphere::Isa);
        let mut chain = Chain::<D>::new(props, lengths);
        let mut p0 = rng.vector::<D>(50.0);
        p0[D - 1] = rng.range(500.0, 4000.0);
        let att = Attachment {
            position: p0,
            velocity: rng.vector::<D>(20.0),
            acceleration: rng.vector::<D>(3.0),
        };
        let wind = rng.vector::<D>(15.0);
        let dirs: Vec<Vector<D>> = (0..n).map(|_| rng.unit::<D>()).collect();
        let mut pos = state_from_dirs(&chain, &att, &dirs);
        let mut vel: Vec<f64> = (0..D * n).map(|_| rng.range(-10.0, 10.0)).collect();
        chain.project(&att, &mut pos, &mut vel);
        let mut acc = vec![0.0; D * n];
        chain.evaluate(&att, &wind, &pos, &vel, &mut acc);
        let m = chain.masses();
        // F_top = sum_{i=0..n} (F_i - m_i a_i), with a_0 the attachment acceleration.
        let mut expected = chain.forces()[0] - att.acceleration * m[0];
        let mut scale = chain.forces()[0].norm() + (att.acceleration * m[0]).norm();
        for (i, (mi, fi)) in m.iter().zip(chain.forces()).enumerate().skip(1) {
            let ma = node::<D>(&acc, i - 1) * *mi;
            expected += fi - ma;
            scale += fi.norm() + ma.norm();
        }
        let err = (chain.top_force(&att) - expected).norm() / scale;
        // An exact identity of the link forces (they telescope); only summation round-off.
        assert!(
            err < 1e-13,
            "D = {D}, case {case}: top force {:?} vs {expected:?}",
            chain.top_force(&att)
        );
        worst = worst.max(err);
    }
    worst
}

/// The top force equals gravity plus drag minus the rate of change of momentum, at any state.
#[test]
fn top_force_equals_external_loads_minus_momentum_rate() {
    let mut rng = Rng(0x5eed_0007);
    let e3 = check_momentum_identity::<3>(&mut rng);
    let e2 = check_momentum_identity::<2>(&mut rng);
    println!("momentum balance identity: rel err spatial {e3:.2e}, planar {e2:.2e}");
}

/// Integrated over a shaken, dragged 3-D swing: the momentum change equals the impulse of the loads less the top force.
#[test]
fn momentum_change_equals_impulse_of_loads_less_top_force() {
    let n = 8;
    let mut chain = Chain::<3>::new(draggy(0.2, 1.0, Atmosphere::Isa), vec![1.25; n]);
    let mut y = vec![0.0; 6 * n + 5];
    {
        let (p, v) = y[..6 * n].split_at_mut(3 * n);
        equilibrium::hanging(&chain, &shaken(0.0), p, v);
    }
    let momentum = |c: &Chain<3>, y: &[f64], t: f64| {
        c.momentum(&y[3 * n..6 * n]) + shaken(t).velocity * c.masses()[0]
    };
    let p_start = momentum(&chain, &y, 0.0);
    let tol = 1e-10;
    let mut stepper = Dopri5::new();
    let c2 = chain.clone();
    let mut sys = driven(&mut chain, shaken, Vector3::new(4.0, -3.0, 0.0), 0.0);
    let momentum_scale = sys.momentum_scale;
    let (mut worst, mut largest): (f64, f64) = (0.0, 0.0);
    for step in 0..100 {
        let t = 0.1 * step as f64;
        stepper
            .integrate(&mut sys, t, t + 0.1, &mut y, tol)
            .expect("shaken chain integrates");
        let impulse = Vector3::from_column_slice(&y[6 * n + 2..]);
        let change = momentum(&c2, &y, t + 0.1) - p_start;
        worst = worst.max((change - impulse).norm());
        largest = largest.max(impulse.norm());
    }
    // Runge-Kutta steps preserve linear invariants exactly, so the only sources of mismatch are
    // the velocity projections (which exchange an impulse of the size of the local error with
    // the attachment) and round-off: bounded by steps * tol * momentum scale per component
    // (times 3 for the norm over the three components, a generous sqrt(3)).
    let bound = stepper.stats.accepted as f64 * tol * momentum_scale * 3.0;
    println!(
        "momentum balance over 10 s: max |dP - J| {worst:.2e} N s, max |J| {largest:.2} N s (bound {bound:.1e})"
    );
    assert!(largest > 1.0, "the test is void: impulse {largest}");
    assert!(
        worst < bound,
        "momentum change off the impulse by {worst:e} N s"
    );
}

// ---------------------------------------------------------------------------------------------
// 8. Constant attachment acceleration, no drag. 9. Equilibrium with drag, wind and ISA.
// ---------------------------------------------------------------------------------------------

fn check_straight_under_acceleration<const D: usize>(accel: Vector<D>) -> (f64, f64) {
    let n = 40;
    let mut rng = Rng(0x5eed_0008);
    let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.5, 3.0)).collect();
    let mut chain = Chain::<D>::new(vacuum(0.1, 5.0), lengths.clone());
    let mut p0 = Vector::<D>::zeros();
    p0[D - 1] = 800.0;
    let mut v0 = Vector::<D>::zeros();
    v0[0] = 25.0;
    let att = Attachment {
        position: p0,
        velocity: v0,
        acceleration: accel,
    };
    let mut pos = vec![0.0; D * n];
    let mut vel = vec![0.0; D * n];
    equilibrium::solve(&chain, &att, &Vector::<D>::zeros(), &mut pos, &mut vel)
        .expect("steady shape");
    let apparent = chain.gravity() - accel;
    let dir = apparent.normalize();
    let mut prev = p0;
    let mut worst_dir: f64 = 0.0;
    for (k, l) in lengths.iter().enumerate() {
        let r = node::<D>(&pos, k);
        let e = (r - prev) / *l;
        worst_dir = worst_dir.max((e - dir).norm());
        prev = r;
    }
    // Unit vectors from differences of coordinates of size ~1e3 m over links of ~1 m:
    // rounding ~ 1e3 eps / 1 m ~ 1e-13.
    assert!(
        worst_dir < 1e-12,
        "D = {D}: chain not straight along g - a ({worst_dir:e})"
    );
    let mut acc = vec![0.0; D * n];
    chain.evaluate(&att, &Vector::<D>::zeros(), &pos, &vel, &mut acc);
    let mut worst_acc: f64 = 0.0;
    for k in 0..n {
        worst_acc = worst_acc.max((node::<D>(&acc, k) - accel).norm());
    }
    let worst_acc = worst_acc / apparent.norm();
    // Round-off in the tension solve (tensions up to M |g - a| with n = 40 links) divided by
    // the node masses: ~n^2 eps relative; 1e-11 bounds it.
    assert!(
        worst_acc < 1e-11,
        "D = {D}: node accelerations differ from a by {worst_acc:e} |g - a|"
    );
    // Tensions T_k = |g - a| sum_{i>=k} m_i, and the top force M_total (g - a).
    let m = chain.masses();
    let mut below = 0.0;
    for k in (0..n).rev() {
        below += m[k + 1];
        let t = below * apparent.norm();
        assert!(
            (chain.tensions()[k] - t).abs() < 1e-12 * t,
            "D = {D}, link {}: T {} vs {t}",
            k + 1,
            chain.tensions()[k]
        );
    }
    let expected = apparent * m.iter().sum::<f64>();
    let err = (chain.top_force(&att) - expected).norm() / expected.norm();
    assert!(
        err < 1e-12,
        "D = {D}: top force {:?} vs {expected:?}",
        chain.top_force(&att)
    );
    (worst_dir, worst_acc)
}

/// Constant attachment acceleration a, no drag: the steady chain is straight along g - a and every node accelerates at a.
#[test]
fn steady_chain_under_constant_acceleration_is_straight_along_g_minus_a() {
    let (d3, a3) = check_straight_under_acceleration::<3>(Vector3::new(1.5, -0.7, 0.8));
    let (d2, a2) = check_straight_under_acceleration::<2>(Vector2::new(-2.5, -1.2));
    println!(
        "straight along g - a: direction err {d3:.1e} / {d2:.1e}, acceleration residual {a3:.1e} / {a2:.1e} (spatial / planar)"
    );
}

fn check_equilibrium_is_steady<const D: usize>(att: Attachment<D>, wind: Vector<D>) -> f64 {
    // The seed paper's scene: 100 segments of 5.5 m, 0.03 kg each, an 18 kg body.
    let props = tether::params::Parameters::default().chain_properties();
    assert_eq!(props.atmosphere, Atmosphere::Isa);
    let n = 100;
    let mut chain = Chain::<D>::new(props, vec![5.5; n]);
    let mut pos = vec![0.0; D * n];
    let mut vel = vec![0.0; D * n];
    equilibrium::solve(&chain, &att, &wind, &mut pos, &mut vel).expect("steady shape");
    let mut acc = vec![0.0; D * n];
    chain.evaluate(&att, &wind, &pos, &vel, &mut acc);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        worst = worst.max((node::<D>(&acc, k) - att.acceleration).norm());
    }
    // The shape must be visibly non-trivial (drag deflects the tether far from vertical).
    let tilt = (node::<D>(&pos, n - 1) - att.position)
        .normalize()
        .dot(&(-up::<D>()));
    assert!(
        tilt < 0.99,
        "the drag barely deflects the chain: cos(tilt) = {tilt}"
    );
    let worst = worst / G;
    // The equilibrium's direction fixed points converge to 1e-15 and the altitudes to 1e-9 m
    // (ISA density changes by ~1e-4 per metre, so ~1e-13 relative in the loads); with node
    // masses of 0.03 kg against tensions of ~200 N, a force residual delta (relative to the
    // tension) moves the accelerations by ~delta * 200 N / 0.03 kg = ~700 delta g. The bound
    // 1e-8 g is a force residual of ~1.5e-11 of the tension (~100 ulps).
    assert!(
        worst < 1e-8,
        "D = {D}: node accelerations of the steady shape differ from a_0 by {worst:e} g"
    );
    worst
}

/// The solved equilibrium with drag, wind and ISA density is a true steady state of the dynamics.
#[test]
fn equilibrium_with_drag_and_wind_is_a_steady_state() {
    let att3 = Attachment {
        position: Vector3::new(0.0, 0.0, 2000.0),
        velocity: Vector3::new(20.0, 5.0, 1.0),
        acceleration: Vector3::new(0.3, 0.1, 0.0),
    };
    let e3 = check_equilibrium_is_steady::<3>(att3, Vector3::new(-5.0, 8.0, 0.5));
    let att2 = Attachment {
        position: Vector2::new(0.0, 1000.0),
        velocity: Vector2::new(25.0, -0.5),
        acceleration: Vector2::new(-0.2, 0.1),
    };
    let e2 = check_equilibrium_is_steady::<2>(att2, Vector2::new(6.0, 0.0));
    println!("equilibrium residual |a_k - a_0| / g: spatial {e3:.2e}, planar {e2:.2e}");
}
