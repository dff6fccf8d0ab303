//! The seed paper's planar Kane formulation, dense: M(theta) theta'' = B, O(n^3) per solve.
//!
//! Kept as the reference that the O(n) maximal-coordinate solver is tested against; the FMU
//! never calls it. Coordinates are the paper's: theta_k is the angle of link k from the downward
//! vertical in the x-z plane, node k = node (k-1) - l_k (sin theta_k, cos theta_k), and
//! u_k = (-cos theta_k, sin theta_k). With S_k = sum_{i>=k} m_i, for j = 1..n:
//!
//! ```text
//! sum_k S_max(j,k) l_j l_k cos(theta_j - theta_k) theta''_k
//!   = l_j [ u_j . (sum_{i>=j} F_i - S_j a_0)
//!           - sum_k S_max(j,k) ((l_k theta'_k^2 - l''_k) sin(theta_j - theta_k)
//!                               + 2 l'_k theta'_k cos(theta_j - theta_k)) ]
//! ```

use nalgebra::{DMatrix, DVector, Vector2};

/// A planar chain state in the paper's generalized coordinates.
#[derive(Clone, Debug)]
pub struct PlanarKane {
    /// Link angles from the downward vertical, rad.
    pub theta: Vec<f64>,
    /// Angular rates, rad/s.
    pub theta_dot: Vec<f64>,
    /// Link lengths, m.
    pub length: Vec<f64>,
    /// Link length rates, m/s.
    pub length_dot: Vec<f64>,
    /// Link length accelerations, m/s^2.
    pub length_ddot: Vec<f64>,
    /// Node masses m_1..m_n, kg.
    pub mass: Vec<f64>,
}

impl PlanarKane {
    /// Unit vector along link k, from node k-1 to node k, in (x, z).
    pub fn e(&self, k: usize) -> Vector2<f64> {
        -Vector2::new(self.theta[k].sin(), self.theta[k].cos())
    }

    /// Unit vector d e_k / d theta_k, in (x, z).
    pub fn u(&self, k: usize) -> Vector2<f64> {
        Vector2::new(-self.theta[k].cos(), self.theta[k].sin())
    }

    /// Node positions and velocities of nodes 1..n for attachment position `p0` and velocity
    /// `v0` (each in (x, z)).
    pub fn nodes(
        &self,
        p0: Vector2<f64>,
        v0: Vector2<f64>,
    ) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
        let (mut p, mut v) = (p0, v0);
        let mut pos = Vec::new();
        let mut vel = Vec::new();
        for k in 0..self.theta.len() {
            p += self.e(k) * self.length[k];
            v += self.e(k) * self.length_dot[k] + self.u(k) * (self.length[k] * self.theta_dot[k]);
            pos.push(p);
            vel.push(v);
        }
        (pos, vel)
    }

    /// Solves the dense Kane equations for theta'' (rad/s^2), given the external forces on
    /// nodes 1..n (N) and the attachment acceleration (m/s^2).
    pub fn theta_ddot(&self, force: &[Vector2<f64>], a0: Vector2<f64>) -> DVector<f64> {
        let n = self.theta.len();
        let mut s = vec![0.0; n + 1];
        let mut f_below = vec![Vector2::zeros(); n + 1];
        for i in (0..n).rev() {
            s[i] = s[i + 1] + self.mass[i];
            f_below[i] = f_below[i + 1] + force[i];
        }
        let (l, ld, ldd, th, thd) = (
            &self.length,
            &self.length_dot,
            &self.length_ddot,
            &self.theta,
            &self.theta_dot,
        );
        let mut m = DMatrix::<f64>::zeros(n, n);
        let mut b = DVector::<f64>::zeros(n);
        for j in 0..n {
            let mut rhs = self.u(j).dot(&(f_below[j] - a0 * s[j]));
            for k in 0..n {
                let sjk = s[j.max(k)];
                let c = (th[j] - th[k]).cos();
                let sn = (th[j] - th[k]).sin();
                m[(j, k)] = sjk * l[j] * l[k] * c;
                rhs -= sjk * ((l[k] * thd[k] * thd[k] - ldd[k]) * sn + 2.0 * ld[k] * thd[k] * c);
            }
            b[j] = l[j] * rhs;
        }
        m.lu()
            .solve(&b)
            .expect("the Kane mass matrix is positive definite")
    }
}
