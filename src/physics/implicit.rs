//! The chain's linearized dynamics for linearly implicit steps: solves (I - beta J) x = b in
//! O(n), where J approximates the Jacobian of the constrained dynamics y' = f(y),
//! y = (positions, velocities).
//!
//! J keeps the exact linearization of the link constraints and tensions (the stiff part: the
//! geometric stiffness T/l of every link and the instantaneous coupling through the rigid
//! links) and the velocity derivatives of the air drag; it leaves out the drag's dependence on
//! the link directions and the density's on altitude (small, slow terms). The Rosenbrock-W
//! integrator that uses it keeps its order for any J; J only decides which modes are treated
//! implicitly.
//!
//! With unit link vectors e_k (from node k-1 to node k, length l_k) and tensions T_k, the
//! dynamics are a_i = w_i (F_i - T_i e_i + T_(i+1) e_(i+1)) with the constraint rows
//! e_k . (a_k - a_(k-1)) = (l'_k^2 + l_k l''_k - |v_k - v_(k-1)|^2) / l_k. Their linearization
//! (de_k = P_k dd_k / l_k, P_k = I - e_k e_k^T) has the geometric stiffness K_k = T_k P_k / l_k
//! of each link. Eliminating the position part of x (x_r = b_r + beta x_v) leaves per index i
//! one link row and D node rows in the unknowns z_i = (nu_i, x_v,i) with nu = beta dT / l: a
//! block tridiagonal system with blocks of size 1 + D, solved by block elimination (the node
//! block is mass dominated, so each block is inverted through the Schur complement of its
//! D x D part).

use std::cell::{Cell, RefCell};

use nalgebra::SMatrix;

use super::chain::Vector;
use crate::bytes::{ByteReader, ByteWriter};

/// A D x D matrix (N/(m/s), kg or their products, as used).
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;

/// A (1 + D) x (1 + D) block [[a, c^T], [b, k]] acting on (s, v) as (a s + c.v, b s + k v).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Block<const D: usize> {
    a: f64,
    c: Vector<D>,
    b: Vector<D>,
    k: Matrix<D>,
}

impl<const D: usize> Block<D> {
    fn zero() -> Self {
        Block {
            a: 0.0,
            c: Vector::zeros(),
            b: Vector::zeros(),
            k: Matrix::zeros(),
        }
    }

    /// self * q.
    fn mul(&self, q: &Block<D>) -> Block<D> {
        Block {
            a: self.a * q.a + self.c.dot(&q.b),
            c: q.c * self.a + q.k.transpose() * self.c,
            b: self.b * q.a + self.k * q.b,
            k: self.b * q.c.transpose() + self.k * q.k,
        }
    }

    /// self * (s, v).
    fn apply(&self, s: f64, v: &Vector<D>) -> (f64, Vector<D>) {
        (self.a * s + self.c.dot(v), self.b * s + self.k * v)
    }

    fn sub(&self, q: &Block<D>) -> Block<D> {
        Block {
            a: self.a - q.a,
            c: self.c - q.c,
            b: self.b - q.b,
            k: self.k - q.k,
        }
    }

    /// The inverse through the Schur complement of k; None if k or the complement is singular
    /// or a result is not finite.
    fn inverse(&self) -> Option<Block<D>> {
        let ki = self.k.try_inverse()?;
        let kib = ki * self.b;
        let cki = ki.transpose() * self.c;
        let s = self.a - self.c.dot(&kib);
        // Cancellation down to 1e-10 of the terms' size counts as singular (a reel-in step
        // can bring the link row's g . d near 0): the caller then tries a smaller step.
        let size = self.a.abs() + self.c.norm() * kib.norm();
        if !s.is_finite() || s.abs() <= 1e-10 * size {
            return None;
        }
        let inv = Block {
            a: 1.0 / s,
            c: -cki / s,
            b: -kib / s,
            k: ki + kib * cki.transpose() / s,
        };
        let finite = inv.a.is_finite()
            && inv.c.iter().chain(inv.b.iter()).all(|x| x.is_finite())
            && inv.k.iter().all(|x| x.is_finite());
        finite.then_some(inv)
    }
}

/// What the linearization needs of one link, captured at the linearization point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkData<const D: usize> {
    /// Link vector d_k = r_k - r_(k-1), m.
    pub d: Vector<D>,
    /// Relative velocity v_k - v_(k-1), m/s.
    pub w: Vector<D>,
    /// Transverse part of the relative acceleration, P_k (a_k - a_(k-1)), m/s^2.
    pub da: Vector<D>,
    /// Geometric stiffness T_k (I - e_k e_k^T) / l_k, N/m.
    pub stiffness: Matrix<D>,
    /// Derivative of the link's drag force with respect to the relative air velocity at its
    /// middle, N/(m/s) (symmetric, positive semi-definite).
    pub drag: Matrix<D>,
}

impl<const D: usize> LinkData<D> {
    /// A straight, slack, drag-free link (placeholder before the first linearization).
    fn zero() -> Self {
        LinkData {
            d: Vector::zeros(),
            w: Vector::zeros(),
            da: Vector::zeros(),
            stiffness: Matrix::zeros(),
            drag: Matrix::zeros(),
        }
    }
}

/// The captured linearization and its factorization for one step size.
#[derive(Clone, Debug)]
pub struct Linearization<const D: usize> {
    /// Per link (index k-1 for link k).
    links: Vec<LinkData<D>>,
    /// Node masses of nodes 1..=n, kg.
    mass: Vec<f64>,
    /// Extra velocity damping of each node, N/(m/s): body drag on the last node, payout
    /// thrust on the first (d F_i / d v_i = -damping_i).
    damping: Vec<Matrix<D>>,
    /// Whether the data above were captured at a state (false for placeholders).
    captured: bool,
    /// Whether `upper`, `inv` and `x` hold the factorization at `beta` of the data above.
    factored: bool,
    beta: f64,
    upper: Vec<Block<D>>,
    inv: Vec<Block<D>>,
    /// inv_i * L_i, for the forward substitution.
    x: Vec<Block<D>>,
    q: Vec<(f64, Vector<D>)>,
    /// The captured data as [`Linearization::encode`] writes them, made at the first encoding
    /// after a capture and copied by the ones after it: an FMU saves its state before every
    /// step, and a linearization held for up to 20 steps cost that save most of its time
    /// (issue 13). The buffer keeps its capacity, so a step allocates nothing.
    encoded: RefCell<Vec<u8>>,
    /// Whether `encoded` holds the data captured last.
    encoded_fresh: Cell<bool>,
    /// Counts the changes of what [`Linearization::encode`] writes (captures, factorizations,
    /// decodes; see [`Linearization::version`]).
    version: u64,
}

/// The linear system was singular at this step size (the caller tries a smaller step).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular;

impl<const D: usize> Linearization<D> {
    /// Storage for a chain of `n` links.
    pub fn new(n: usize) -> Self {
        Linearization {
            links: vec![LinkData::zero(); n],
            mass: vec![1.0; n],
            damping: vec![Matrix::zeros(); n],
            captured: false,
            factored: false,
            beta: 0.0,
            upper: vec![Block::zero(); n],
            inv: vec![Block::zero(); n],
            x: vec![Block::zero(); n],
            q: vec![(0.0, Vector::zeros()); n],
            encoded: RefCell::default(),
            encoded_fresh: Cell::new(false),
            version: 0,
        }
    }

    /// A version of what [`Linearization::encode`] writes: it increases at every capture,
    /// factorization and decode (whether or not the bytes change), so equal versions of one
    /// linearization mean equal encodings.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Continues the versions of `old`, which this storage replaces (a chain that changes its
    /// number of links replaces its linearization): from here this one's versions are
    /// greater than any of `old`'s.
    pub fn succeed(&mut self, old: &Linearization<D>) {
        self.version = self.version.max(old.version + 1);
    }

    /// Number of links.
    pub fn links(&self) -> usize {
        self.links.len()
    }

    /// Storage to capture a linearization into: per link its data, the masses of nodes
    /// 1..=n (kg) and each node's extra velocity damping (N/(m/s)), all to be overwritten.
    /// From here the linearization counts as captured at the new state: any factorization
    /// or encoding held is of older data.
    pub fn capture(&mut self) -> (&mut [LinkData<D>], &mut [f64], &mut [Matrix<D>]) {
        self.version += 1;
        self.captured = true;
        self.factored = false;
        self.encoded_fresh.set(false);
        (&mut self.links, &mut self.mass, &mut self.damping)
    }

    /// Whether a captured linearization is held.
    pub fn is_captured(&self) -> bool {
        self.captured
    }

    /// Whether the factorization held is that of the captured data at step scale `beta`
    /// (s), bit for bit: a solve may then use it without factoring again.
    pub fn factored_for(&self, beta: f64) -> bool {
        self.captured && self.factored && self.beta.to_bits() == beta.to_bits()
    }

    /// Appends the captured data: each link's 3 D + 2 D^2 numbers, then the masses and the
    /// damping blocks, each kind written as one block (a block per link cost as much as the
    /// rest of the state).
    fn encode_data(&self, w: &mut ByteWriter) {
        w.f64_records(&self.links, 3 * D + 2 * D * D, |link, out| {
            let parts: [&[f64]; 5] = [
                link.d.as_slice(),
                link.w.as_slice(),
                link.da.as_slice(),
                link.stiffness.as_slice(),
                link.drag.as_slice(),
            ];
            let mut k = 0;
            for part in parts {
                out[k..k + part.len()].copy_from_slice(part);
                k += part.len();
            }
        });
        w.f64_block(&self.mass);
        w.f64_records(&self.damping, D * D, |m, out| {
            out.copy_from_slice(m.as_slice())
        });
    }

    /// Appends the captured data and the step scale of the factorization held (the
    /// factorization itself is a function of the two, rebuilt by [`Linearization::decode`]).
    pub fn encode(&self, w: &mut ByteWriter) {
        w.bool(self.captured);
        if !self.captured {
            return;
        }
        let mut encoded = self.encoded.borrow_mut();
        if !self.encoded_fresh.get() {
            let mut fresh = ByteWriter {
                bytes: std::mem::take(&mut *encoded),
            };
            fresh.bytes.clear();
            self.encode_data(&mut fresh);
            *encoded = fresh.bytes;
            self.encoded_fresh.set(true);
        }
        w.bytes.extend_from_slice(&encoded);
        w.opt_f64(self.factored.then_some(self.beta));
    }

    /// Reads what [`Linearization::encode`] wrote into this storage (sized for the same
    /// links) and factors again at the recorded step scale, which reproduces the factorization
    /// bit for bit.
    pub fn decode(&mut self, r: &mut ByteReader) -> Result<(), String> {
        self.version += 1;
        self.captured = r.bool()?;
        self.factored = false;
        self.encoded_fresh.set(false);
        if !self.captured {
            return Ok(());
        }
        let mut finite = true;
        let mut read = |r: &mut ByteReader| -> Result<f64, String> {
            let x = r.f64()?;
            finite &= x.is_finite();
            Ok(x)
        };
        for link in self.links.iter_mut() {
            for v in [&mut link.d, &mut link.w, &mut link.da] {
                for x in v.iter_mut() {
                    *x = read(r)?;
                }
            }
            for m in [&mut link.stiffness, &mut link.drag] {
                for x in m.iter_mut() {
                    *x = read(r)?;
                }
            }
        }
        for x in self.mass.iter_mut() {
            *x = read(r)?;
        }
        for m in self.damping.iter_mut() {
            for x in m.iter_mut() {
                *x = read(r)?;
            }
        }
        if !finite {
            return Err("the held linearization must be finite".into());
        }
        if let Some(beta) = r.opt_f64()? {
            if !(beta.is_finite() && beta > 0.0) {
                return Err(format!("factorization step scale {beta} is not positive"));
            }
            self.factor(beta)
                .map_err(|_| "the held factorization did not factor again".to_string())?;
        }
        Ok(())
    }

    /// The rows of index i: (lower, diagonal, upper) blocks for W at step scale `beta` (s).
    fn rows(&self, i: usize, beta: f64) -> (Block<D>, Block<D>, Block<D>) {
        let n = self.links();
        let b2 = beta * beta;
        let here = &self.links[i];
        let g = here.d + here.w * (2.0 * beta) + here.da * b2;
        let eye = Matrix::<D>::identity();
        let mut k = eye * self.mass[i]
            + here.stiffness * b2
            + here.drag * (0.25 * beta)
            + self.damping[i] * beta;
        let mut upper = Block::zero();
        if i + 1 < n {
            let next = &self.links[i + 1];
            k += next.stiffness * b2 + next.drag * (0.25 * beta);
            upper.b = -next.d;
            upper.k = next.stiffness * (-b2) + next.drag * (0.25 * beta);
        }
        let diag = Block {
            a: 0.0,
            c: g,
            b: here.d,
            k,
        };
        let lower = Block {
            a: 0.0,
            c: -g,
            b: Vector::zeros(),
            k: here.stiffness * (-b2) + here.drag * (0.25 * beta),
        };
        (lower, diag, upper)
    }

    /// Factors W = I - beta J for step scale `beta` = gamma h (s).
    ///
    /// The elimination runs from the body up, as the articulated-body recursion of
    /// `Chain::evaluate` does: each block's Schur complement then adds the chain below to the
    /// node above (masses along the chain only grow), where elimination from the attachment
    /// down would subtract nearly equal quantities whenever the body outweighs the nodes by
    /// many orders (the link matrix's condition n M / m).
    pub fn factor(&mut self, beta: f64) -> Result<(), Singular> {
        self.version += 1;
        let n = self.links();
        self.beta = beta;
        self.factored = false;
        for i in (0..n).rev() {
            let (lower, mut diag, upper) = self.rows(i, beta);
            if i + 1 < n {
                diag = diag.sub(&upper.mul(&self.x[i + 1]));
            }
            let inv = diag.inverse().ok_or(Singular)?;
            self.x[i] = inv.mul(&lower);
            self.inv[i] = inv;
            self.upper[i] = upper;
        }
        self.factored = true;
        Ok(())
    }

    /// Solves W x = b in place: `pos` holds b_r on entry and x_r on exit, `vel` b_v and x_v
    /// (flat, D n each), with the factorization of the last [`Linearization::factor`].
    pub fn solve(&mut self, pos: &mut [f64], vel: &mut [f64]) {
        let n = self.links();
        if n == 0 {
            return;
        }
        let beta = self.beta;
        let get = |flat: &[f64], i: usize| Vector::<D>::from_column_slice(&flat[D * i..D * i + D]);
        // Elimination from the body up: q_i = inv_i (y_i - U_i q_(i+1)). U_i = [[0, 0], [b, k]]
        // acts on the node rows only (its link row is zero, so the link row's y is kept).
        // Each index's right-hand side y_i (link row s, node rows) is formed in the same pass,
        // off the elimination's serial chain: link i's stiffness term K_i (r_i - r_(i-1))
        // enters node rows i-1 and i, so it is carried from one index to the next.
        let mut below: Option<Vector<D>> = None;
        let mut below_s = 0.0;
        let mut k_dr_below = Vector::<D>::zeros();
        // Node i's position and velocity, read as the previous index's node i - 1.
        let mut here = (get(pos, n - 1), get(vel, n - 1));
        for i in (0..n).rev() {
            let (r, v) = here;
            let (prev_r, prev_v) = if i > 0 {
                (get(pos, i - 1), get(vel, i - 1))
            } else {
                (Vector::<D>::zeros(), Vector::<D>::zeros())
            };
            here = (prev_r, prev_v);
            let link = &self.links[i];
            let ys = link.d.dot(&(v - prev_v)) - beta * link.da.dot(&(r - prev_r));
            let k_dr = link.stiffness * (r - prev_r) * beta;
            let mut yv = v * self.mass[i] - k_dr;
            if i + 1 < n {
                yv += k_dr_below;
            }
            k_dr_below = k_dr;
            if let Some(qv) = below {
                let upper = &self.upper[i];
                yv -= upper.b * below_s + upper.k * qv;
            }
            let q = self.inv[i].apply(ys, &yv);
            self.q[i] = q;
            below_s = q.0;
            below = Some(q.1);
        }
        // Substitution down the chain: z_i = q_i - X_i z_(i-1), X_i = inv_i L_i (L_i =
        // [[0, -g^T], [0, k]] has a zero first column, so X_i acts on the node part only);
        // then x_r = b_r + beta x_v.
        let mut above = Vector::<D>::zeros();
        for (i, ((q, x), (p, v))) in self
            .q
            .iter()
            .zip(&self.x)
            .zip(pos.chunks_exact_mut(D).zip(vel.chunks_exact_mut(D)))
            .enumerate()
        {
            let mut zv = q.1;
            if i > 0 {
                zv -= x.k * above;
            }
            for ((pc, vc), z) in p.iter_mut().zip(v.iter_mut()).zip(zv.iter()) {
                *pc += z * beta;
                *vc = *z;
            }
            above = zv;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// The encoding kept between captures is that of the data captured last: encoding twice
    /// gives the same bytes, a new capture gives the new data's bytes (never the old ones),
    /// and what is read back encodes the same again.
    #[test]
    fn encoding_follows_each_capture() {
        const D: usize = 2;
        let fill = |lin: &mut Linearization<D>, x: f64| {
            let (links, masses, damping) = lin.capture();
            for (k, (link, (m, c))) in links
                .iter_mut()
                .zip(masses.iter_mut().zip(damping.iter_mut()))
                .enumerate()
            {
                let a = x + k as f64;
                link.d = Vector::<D>::new(a, -1.0);
                link.stiffness = Matrix::<D>::identity() * a;
                *m = 2.0 + a;
                *c = Matrix::<D>::identity() * (0.1 * a);
            }
        };
        let encoded = |lin: &Linearization<D>| {
            let mut w = ByteWriter::default();
            lin.encode(&mut w);
            w.bytes
        };
        let (mut held, mut fresh) = (Linearization::<D>::new(4), Linearization::<D>::new(4));
        fill(&mut held, 1.0);
        let first = encoded(&held);
        assert_eq!(encoded(&held), first);
        fill(&mut held, 5.0);
        fill(&mut fresh, 5.0);
        let second = encoded(&held);
        assert_ne!(second, first);
        assert_eq!(second, encoded(&fresh));
        let mut read = Linearization::<D>::new(4);
        read.decode(&mut ByteReader::new(&second)).unwrap();
        assert_eq!(encoded(&read), second);
    }

    /// The block elimination equals a dense solve of the same assembled matrix.
    #[test]
    fn block_solve_matches_dense() {
        const D: usize = 3;
        let n = 6;
        let mut lin = Linearization::<D>::new(n);
        for k in 0..n {
            let a = 0.4 * k as f64;
            lin.links[k] = LinkData {
                d: Vector::<D>::new(a.sin(), 0.3 * a.cos(), -1.0 - 0.1 * a),
                w: Vector::<D>::new(0.2 * a.cos(), -0.1, 0.05 * a),
                da: Vector::<D>::new(-0.3, 0.1 * a, 0.2),
                stiffness: Matrix::<D>::from_fn(|r, c| {
                    if r == c {
                        10.0 + k as f64
                    } else {
                        0.3 * (r + c) as f64
                    }
                }),
                drag: Matrix::<D>::identity() * (0.1 + 0.02 * k as f64),
            };
            lin.mass[k] = 0.5 + 0.1 * k as f64;
        }
        lin.damping[n - 1] = Matrix::<D>::identity() * 0.7;
        let beta = 0.3;
        // Dense W in the unknowns (x_r, x_v), built from the linearized equations directly.
        let m = D * n;
        // Ordering for the dense check: (x_r, x_v, nu) with the link rows appended.
        let mut big = DMatrix::<f64>::zeros(2 * m + n, 2 * m + n);
        for i in 0..2 * m {
            big[(i, i)] = 1.0;
        }
        for i in 0..m {
            big[(i, m + i)] = -beta; // x_r - beta x_v = b_r
        }
        for i in 0..n {
            // Node rows: m_i (x_v - b_v)/beta = F_v x_v - mu_i dx_r... written as
            // m x_v + beta(damping) x_v - beta(drag terms) + nu terms + beta mu dd(x_r) = m b_v.
            for c in 0..D {
                let row = m + D * i + c;
                big[(row, row)] = lin.mass[i];
                for c2 in 0..D {
                    big[(row, m + D * i + c2)] += beta * lin.damping[i][(c, c2)];
                }
                let link = lin.links[i];
                // link i: -mu_i (r_i - r_(i-1)) - dmu_i d_i ; drag -1/4 D (v_i + v_(i-1))
                for c2 in 0..D {
                    big[(row, D * i + c2)] += beta * link.stiffness[(c, c2)];
                    if i > 0 {
                        big[(row, D * (i - 1) + c2)] -= beta * link.stiffness[(c, c2)];
                    }
                    big[(row, m + D * i + c2)] += 0.25 * beta * link.drag[(c, c2)];
                    if i > 0 {
                        big[(row, m + D * (i - 1) + c2)] += 0.25 * beta * link.drag[(c, c2)];
                    }
                }
                big[(row, 2 * m + i)] = link.d[c];
                if i + 1 < n {
                    let next = lin.links[i + 1];
                    for c2 in 0..D {
                        big[(row, D * (i + 1) + c2)] -= beta * next.stiffness[(c, c2)];
                        big[(row, D * i + c2)] += beta * next.stiffness[(c, c2)];
                        big[(row, m + D * i + c2)] += 0.25 * beta * next.drag[(c, c2)];
                        big[(row, m + D * (i + 1) + c2)] += 0.25 * beta * next.drag[(c, c2)];
                    }
                    big[(row, 2 * m + i + 1)] = -next.d[c];
                }
            }
            // Link row: beta da.(dr) + d.(dv) + 2 beta w.(dv_new) ... with dv = x_v - b_v:
            // written in x_r, x_v: beta da.(x_r_i - x_r_(i-1)) + (d + 2 beta w).(x_v_i - x_v_(i-1))
            //   = d.(b_v_i - b_v_(i-1)).
            let link = lin.links[i];
            let row = 2 * m + i;
            for c in 0..D {
                big[(row, D * i + c)] = beta * link.da[c];
                big[(row, m + D * i + c)] = link.d[c] + 2.0 * beta * link.w[c];
                if i > 0 {
                    big[(row, D * (i - 1) + c)] = -beta * link.da[c];
                    big[(row, m + D * (i - 1) + c)] = -(link.d[c] + 2.0 * beta * link.w[c]);
                }
            }
        }
        let rhs = DVector::from_fn(2 * m, |k, _| (1.7 * k as f64).sin());
        let mut full_rhs = DVector::<f64>::zeros(2 * m + n);
        for k in 0..m {
            full_rhs[k] = rhs[k];
            full_rhs[m + k] = lin.mass[k / D] * rhs[m + k];
        }
        for i in 0..n {
            let d = lin.links[i].d;
            let mut s = 0.0;
            for c in 0..D {
                let prev = if i > 0 { rhs[m + D * (i - 1) + c] } else { 0.0 };
                s += d[c] * (rhs[m + D * i + c] - prev);
            }
            full_rhs[2 * m + i] = s;
        }
        let dense = big.lu().solve(&full_rhs).expect("nonsingular");
        let (mut pos, mut vel): (Vec<f64>, Vec<f64>) =
            (rhs.as_slice()[..m].to_vec(), rhs.as_slice()[m..].to_vec());
        lin.factor(beta).unwrap();
        lin.solve(&mut pos, &mut vel);
        for k in 0..m {
            assert!(
                (pos[k] - dense[k]).abs() < 1e-12,
                "r {k}: {} {}",
                pos[k],
                dense[k]
            );
            assert!(
                (vel[k] - dense[m + k]).abs() < 1e-12,
                "v {k}: {} {}",
                vel[k],
                dense[m + k]
            );
        }
    }
}
