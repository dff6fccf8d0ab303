//! The paper's hover motion, shared by the examples that drive it.

use nalgebra::Vector3;
use tether::simulation::{InputRates, Inputs};

/// Airship on a 5 m circle in the x-z plane with a 40 s period at 3000 m, and its jerk and
/// snap, at time `t` (s).
pub fn circle(t: f64) -> (Inputs, InputRates) {
    let (r, w) = (5.0, 2.0 * std::f64::consts::PI / 40.0);
    let (c, s) = ((w * t).cos(), (w * t).sin());
    let inputs = Inputs {
        position: Vector3::new(r * c, 0.0, 3000.0 + r * s),
        velocity: Vector3::new(-r * w * s, 0.0, r * w * c),
        acceleration: Vector3::new(-r * w * w * c, 0.0, -r * w * w * s),
        ..Default::default()
    };
    let rates = InputRates {
        jerk: Vector3::new(r * w.powi(3) * s, 0.0, -r * w.powi(3) * c),
        snap: Vector3::new(r * w.powi(4) * c, 0.0, r * w.powi(4) * s),
        ..Default::default()
    };
    (inputs, rates)
}
