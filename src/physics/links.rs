//! The link system J M^-1 J^T x = b of a chain of point masses joined by rigid links.
//!
//! Link k (k = 1..n) joins node k-1 to node k along the vector d_k. With inverse node masses
//! w_i (w_0 = 0 for the prescribed attachment node), the matrix is symmetric tridiagonal:
//!
//! ```text
//! A[k][k]   = |d_k|^2 (w_k + w_{k-1})
//! A[k][k+1] = -(d_k . d_{k+1}) w_k
//! ```
//!
//! It is positive definite (J has full row rank while no link has zero length), and irreducibly
//! diagonally dominant, so the Thomas algorithm needs no pivoting. It serves the position and
//! the velocity projection (`Chain::project`), where an error along its weak direction moves
//! only the heavy body, by little. The tensions no longer use it: its condition number grows
//! as n M / m (body mass over node mass), so `Chain::evaluate` solves them by the
//! articulated-body recursion instead.

use nalgebra::SVector;

/// The range the forward sweep keeps its leading minors in (see `LinkSolver::forward`).
const MINOR_MIN: f64 = f64::from_bits((1023 - 500) << 52);
/// See [`MINOR_MIN`].
const MINOR_MAX: f64 = f64::from_bits((1023 + 500) << 52);

/// The minors and the right-hand side they scale, multiplied by the power of two that brings
/// the first to [1, 2): exact (no bit of their ratios changes). Out of line: a branch that is
/// rarely taken, kept off the sweep's serial chains. A minor that is zero or not finite is
/// left as it is (the solve then gives non-finite values, which its callers check).
#[cold]
#[inline(never)]
fn rescaled(p1: f64, p2: f64, z: f64) -> (f64, f64, f64) {
    let exponent = ((p1.to_bits() >> 52) & 0x7ff) as i64;
    if exponent == 0 || exponent == 0x7ff {
        return (p1, p2, z);
    }
    let scale = f64::from_bits(((2 * 1023 - exponent).max(1) as u64) << 52);
    (p1 * scale, p2 * scale, z * scale)
}

/// Scratch storage for [`solve`], sized once per chain so the hot path never allocates.
#[derive(Clone, Debug, Default)]
pub struct LinkSolver {
    /// Modified super-diagonal of the forward sweep.
    c: Vec<f64>,
}

impl LinkSolver {
    /// Scratch space for a chain of `n` links.
    pub fn new(n: usize) -> Self {
        LinkSolver { c: vec![0.0; n] }
    }

    /// Solves A x = b in place (`rhs` holds b on entry and x on exit).
    ///
    /// `dirs[k]` is d_{k+1} (0-based), `inv_mass[i]` is w_i for nodes 0..=n.
    pub fn solve<const D: usize>(
        &mut self,
        dirs: &[SVector<f64, D>],
        inv_mass: &[f64],
        rhs: &mut [f64],
    ) {
        self.forward(dirs, inv_mass, rhs);
        let n = dirs.len();
        for k in (0..n.saturating_sub(1)).rev() {
            rhs[k] -= self.c[k] * rhs[k + 1];
        }
    }

    /// The forward sweep of the Thomas algorithm: `rhs` becomes the eliminated right-hand
    /// side, `c` the eliminated upper diagonal.
    ///
    /// The pivots are carried as ratios of leading principal minors, piv_k = P_k / P_(k-1)
    /// with P_k = diag_k P_(k-1) - lower_k^2 P_(k-2), and the eliminated right-hand side as
    /// z_k = x_k P_k = rhs_k P_(k-1) - lower_k z_(k-1): both serial chains are a multiply and
    /// a subtraction per link, and the one division per link (1 / P_k) hangs off them. The
    /// classic sweep, piv_k = diag_k - lower_k c_(k-1) with c_(k-1) = upper_(k-1) /
    /// piv_(k-1), holds a division in its chain (issue 13: the projection's solves then took
    /// about a tenth longer, the back substitution's own chain being the rest). The minors
    /// are positive (the matrix is positive definite) and are kept within 2^+-500 by exact
    /// powers of two, which leave every ratio unchanged.
    fn forward<const D: usize>(
        &mut self,
        dirs: &[SVector<f64, D>],
        inv_mass: &[f64],
        rhs: &mut [f64],
    ) {
        let n = dirs.len();
        debug_assert_eq!(inv_mass.len(), n + 1);
        debug_assert_eq!(rhs.len(), n);
        if self.c.len() != n {
            self.c.resize(n, 0.0);
        }
        // Row k (0-based) couples link k with links k-1 and k+1; the node shared by links k
        // and k+1 is node k+1 (1-based), with inverse mass inv_mass[k + 1]. Row k's lower
        // entry equals row k-1's upper one (the matrix is symmetric).
        // P_(k-1), P_(k-2) and z_(k-1), from the empty minor P_(-1) = 1.
        let (mut p1, mut p2, mut z) = (1.0, 0.0, 0.0);
        let mut lower = 0.0;
        for k in 0..n {
            let diag = dirs[k].norm_squared() * (inv_mass[k + 1] + inv_mass[k]);
            let upper = if k + 1 < n {
                -dirs[k].dot(&dirs[k + 1]) * inv_mass[k + 1]
            } else {
                0.0
            };
            let p = diag * p1 - lower * lower * p2;
            z = rhs[k] * p1 - lower * z;
            let inv = 1.0 / p;
            self.c[k] = upper * p1 * inv;
            rhs[k] = z * inv;
            (p2, p1) = (p1, p);
            if !(MINOR_MIN..=MINOR_MAX).contains(&p1.abs()) {
                (p1, p2, z) = rescaled(p1, p2, z);
            }
            lower = upper;
        }
    }

    /// [`LinkSolver::solve`], then adds M^-1 J^T lambda to the flat node vectors `flat`
    /// (node k gets (d_k lambda_k - d_(k+1) lambda_(k+1)) / m_k), the back substitution and
    /// the update in one pass from the body up: the same operations as solving first.
    pub fn correct<const D: usize>(
        &mut self,
        dirs: &[SVector<f64, D>],
        inv_mass: &[f64],
        rhs: &mut [f64],
        flat: &mut [f64],
    ) {
        let n = dirs.len();
        debug_assert_eq!(flat.len(), D * n);
        self.forward(dirs, inv_mass, rhs);
        let mut below = 0.0;
        for k in (0..n).rev() {
            if k + 1 < n {
                rhs[k] -= self.c[k] * below;
            }
            let mut f = dirs[k] * rhs[k];
            if k + 1 < n {
                f -= dirs[k + 1] * below;
            }
            let node = &mut flat[D * k..D * k + D];
            for (x, fc) in node.iter_mut().zip(f.iter()) {
                *x += fc * inv_mass[k + 1];
            }
            below = rhs[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, Vector3};

    /// Solves the link system of `dirs` and `inv_mass` for the right-hand side `rhs(k, A_kk)`
    /// with [`LinkSolver::solve`] and with a dense LU solve of the assembled matrix, and asserts
    /// they agree to `bound` times the solution's size.
    fn assert_matches_dense(
        dirs: &[Vector3<f64>],
        inv_mass: &[f64],
        rhs: impl Fn(usize, f64) -> f64,
        bound: f64,
    ) {
        let n = dirs.len();
        let mut a = DMatrix::<f64>::zeros(n, n);
        for k in 0..n {
            a[(k, k)] = dirs[k].norm_squared() * (inv_mass[k + 1] + inv_mass[k]);
            if k + 1 < n {
                let off = -dirs[k].dot(&dirs[k + 1]) * inv_mass[k + 1];
                a[(k, k + 1)] = off;
                a[(k + 1, k)] = off;
            }
        }
        let b = DVector::from_fn(n, |k, _| rhs(k, a[(k, k)]));
        let dense = a.lu().solve(&b).unwrap();
        let mut x: Vec<f64> = b.iter().copied().collect();
        LinkSolver::new(n).solve(dirs, inv_mass, &mut x);
        for k in 0..n {
            assert!(
                (x[k] - dense[k]).abs() < bound * dense.amax(),
                "link {k} of {n}: {} vs {}",
                x[k],
                dense[k]
            );
        }
    }

    /// The Thomas solution equals a dense LU solution of the same matrix.
    #[test]
    fn thomas_matches_dense_solve() {
        let n = 7;
        let dirs: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let a = 0.3 * k as f64;
                Vector3::new(a.sin(), (0.7 * a).cos() * 0.2, -a.cos()) * (1.0 + 0.1 * k as f64)
            })
            .collect();
        let inv_mass: Vec<f64> = std::iter::once(0.0)
            .chain((1..=n).map(|i| 1.0 / (0.5 + i as f64)))
            .collect();
        assert_matches_dense(&dirs, &inv_mass, |k, _| (k as f64 * 1.3).sin() + 0.5, 1e-12);
    }

    /// Leading minors that would overflow (light nodes on long links: each pivot ~1e9) or
    /// underflow (heavy nodes on short links: ~1e-13) within 300 links are kept in range
    /// without changing the answer: the sweep equals a dense LU solve, with a heavy body at the
    /// end. The bound is 1e-9 of the solution's size: the matrix's condition number is about
    /// n^2 M / m (1e-9 / eps ~ 4.5e6 leaves room for n^2 = 9e4 and the body's weak direction).
    #[test]
    fn sweep_rescales_minors_that_leave_the_range() {
        let n = 300;
        for (node_mass, length, body) in [(1e-7, 10.0, 1e-3), (1e7, 1e-3, 1e9)] {
            let dirs: Vec<Vector3<f64>> = (0..n)
                .map(|k| {
                    let a = 0.05 * k as f64;
                    Vector3::new(0.2 * a.sin(), 0.1 * a.cos(), -1.0).normalize() * length
                })
                .collect();
            let inv_mass: Vec<f64> = std::iter::once(0.0)
                .chain((1..=n).map(|i| if i == n { 1.0 / body } else { 1.0 / node_mass }))
                .collect();
            assert_matches_dense(
                &dirs,
                &inv_mass,
                |k, akk| (k as f64 * 0.7).cos() * akk,
                1e-9,
            );
        }
    }
}
