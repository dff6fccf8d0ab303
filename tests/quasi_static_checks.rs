//! Issue 9: the quasi-static level (`model.tether` = 3) through the `Simulation` interface:
//! it is the limit of the rigid level's steady state as the segment count grows (n^-2), its
//! cost and results do not depend on `tether.segments`, and its body velocity is that of the
//! steady shape's end while the winch pays out.
//!
//! Run with `cargo test --release --test quasi_static_checks -- --nocapture` for the numbers.

use nalgebra::Vector3;
use tether::params::{AtmosphereKind, Parameters, TetherLevel};
use tether::simulation::{Inputs, Simulation};

/// A tow: the airship at 3000 m moving at 8 m/s along x in a 4 m/s cross wind along y.
fn tow() -> Inputs {
    Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        velocity: Vector3::new(8.0, 0.0, 0.0),
        wind: Vector3::new(0.0, 4.0, 0.0),
        ..Default::default()
    }
}

/// The rigid chain's steady shape (its initialization, `init.mode` = equilibrium) converges
/// to the continuous towed-cable shape as n^-2: each link is a midpoint rule for r' = e and
/// the half-half node loads a trapezoid rule for T' (the towed-cable module's unit tests
/// measure the same on the solvers; here through the levels, ISA and constant density).
#[test]
fn rigid_steady_state_converges_to_the_quasi_static_shape() {
    for atmosphere in [AtmosphereKind::Isa, AtmosphereKind::Constant] {
        let base = Parameters {
            atmosphere,
            air_density: 0.9093,
            ..Parameters::default()
        };
        // The continuous shape integrated to 1e-10 (at the default 1e-6 its own error, about
        // 1e-6 L, would hide the chain's at 400 segments).
        let qs = Simulation::new(
            Parameters {
                level: TetherLevel::QuasiStatic,
                tolerance: 1e-10,
                ..base
            },
            tow(),
            0.0,
        )
        .unwrap()
        .outputs();
        let mut errors = Vec::new();
        for n in [100, 200, 400] {
            let o = Simulation::new(
                Parameters {
                    segments: n,
                    ..base
                },
                tow(),
                0.0,
            )
            .unwrap()
            .outputs();
            let body = (o.body_position - qs.body_position).norm();
            let force = (o.top_force - qs.top_force).norm();
            println!(
                "{atmosphere:?}, n = {n}: body {body:.3e} m, top force {force:.3e} N from the continuous shape"
            );
            errors.push((body, force));
        }
        for w in errors.windows(2) {
            let (rb, rf) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
            assert!(
                (3.5..4.5).contains(&rb) && (3.5..4.5).contains(&rf),
                "ratios {rb} {rf}"
            );
        }
    }
}

/// No discretization: the same run at 10 and 1000 segments gives the same numbers bit for
/// bit, with the same number of shape solves (the cost is independent of `tether.segments`).
#[test]
fn quasi_static_level_ignores_the_segment_count() {
    let run = |segments| {
        let p = Parameters {
            level: TetherLevel::QuasiStatic,
            segments,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(p, tow(), 0.0).unwrap();
        let mut inputs = tow();
        let mut out = Vec::new();
        for k in 0..20 {
            inputs.velocity.x = 8.0 + 0.1 * k as f64;
            inputs.acceleration.x = 1.0;
            sim.set_inputs(inputs);
            sim.step(0.1).unwrap();
            let o = sim.outputs();
            out.push((o.body_position, o.top_force, o.max_tension));
        }
        (out, sim.stats().evaluations)
    };
    let (a, ea) = run(10);
    let (b, eb) = run(1000);
    assert_eq!(a, b);
    assert_eq!(ea, eb);
}

/// Paying out dL adds tether at the attachment of the shape integrated from the body, so in
/// a uniform atmosphere the body moves by -e_top dL: its reported velocity is v_0 - L' e_top,
/// which the difference of its positions over a short step matches to O(h) (the top's
/// curvature; 1e-3 m/s allowed at h = 1 ms and 3 m/s).
#[test]
fn quasi_static_body_velocity_follows_the_payout() {
    let p = Parameters {
        level: TetherLevel::QuasiStatic,
        atmosphere: AtmosphereKind::Constant,
        air_density: 0.9093,
        tolerance: 1e-10,
        ..Parameters::default()
    };
    let mut inputs = tow();
    inputs.winch_rate = 3.0;
    let mut sim = Simulation::new(p, inputs, 0.0).unwrap();
    let h = 1e-3;
    let before = sim.outputs();
    sim.step(h).unwrap();
    inputs.position += inputs.velocity * h;
    sim.set_inputs(inputs);
    let after = sim.outputs();
    let fd = (after.body_position - before.body_position) / h;
    let err = (fd - before.body_velocity).norm();
    println!(
        "payout 3 m/s: body velocity {:?}, position difference {:?}, {err:.2e} m/s apart",
        before.body_velocity, fd
    );
    assert!((after.length - before.length - 3.0 * h).abs() < 1e-12);
    assert!(err < 1e-3, "{err}");
}
