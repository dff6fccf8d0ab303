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
        // Forward sweep. Row k (0-based) couples link k with links k-1 and k+1; the node shared
        // by links k and k+1 is node k+1 (1-based), with inverse mass inv_mass[k + 1]. Row k's
        // lower entry equals row k-1's upper one (the matrix is symmetric).
        let mut prev_c = 0.0;
        let mut prev_x = 0.0;
        let mut lower = 0.0;
        for k in 0..n {
            let diag = dirs[k].norm_squared() * (inv_mass[k + 1] + inv_mass[k]);
            let upper = if k + 1 < n {
                -dirs[k].dot(&dirs[k + 1]) * inv_mass[k + 1]
            } else {
                0.0
            };
            let inv = 1.0 / (diag - lower * prev_c);
            let ck = upper * inv;
            let xk = (rhs[k] - lower * prev_x) * inv;
            self.c[k] = ck;
            rhs[k] = xk;
            prev_c = ck;
            prev_x = xk;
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
        let mut a = DMatrix::<f64>::zeros(n, n);
        for k in 0..n {
            a[(k, k)] = dirs[k].norm_squared() * (inv_mass[k + 1] + inv_mass[k]);
            if k + 1 < n {
                let off = -dirs[k].dot(&dirs[k + 1]) * inv_mass[k + 1];
                a[(k, k + 1)] = off;
                a[(k + 1, k)] = off;
            }
        }
        let b = DVector::from_fn(n, |k, _| (k as f64 * 1.3).sin() + 0.5);
        let dense = a.lu().solve(&b).unwrap();
        let mut x: Vec<f64> = b.iter().copied().collect();
        LinkSolver::new(n).solve(&dirs, &inv_mass, &mut x);
        for k in 0..n {
            assert!(
                (x[k] - dense[k]).abs() < 1e-12 * dense.amax(),
                "{k}: {} vs {}",
                x[k],
                dense[k]
            );
        }
    }
}
