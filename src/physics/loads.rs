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
