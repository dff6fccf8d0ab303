//! The measurements behind the validated envelope (issue 10; `MAX_MASS_RATIO` and
//! `MAX_FREQUENCY` in `src/model/dynamic/mod.rs`): `cargo run --release --example envelope_scan`.
//!
//! Each row is a rigid chain on the hover circle (5 m radius, 40 s period, at 3000 m) in a
//! 5 m/s wind, 25 communication steps of 0.02 s at the default tolerance and integrator,
//! against the explicit integrator at tolerance 1e-10 on the same chain. It prints the
//! body-to-node mass ratio, the transverse-mode bound at the initial state, the top tension
//! and body altitude differences, and the evaluations of each run. The chains are built with
//! `Simulation::new_unchecked` (outside the envelope the FMU refuses them); `solver.max_work`
//! bounds each run (2e8 segment evaluations for the candidate, 2e10 for the reference), so a
//! hopeless case ends as "budget" instead of running for minutes. About 10 minutes here,
//! nearly all of it the explicit references of the stiffest chains.

use std::time::Instant;

use nalgebra::Vector3;
use tether::params::{Parameters, SolverMethod};
use tether::simulation::{Inputs, Simulation};

#[path = "common/circle.rs"]
mod circle;

/// The hover circle in a 5 m/s wind.
fn at(t: f64) -> Inputs {
    Inputs {
        wind: Vector3::new(5.0, 0.0, 0.0),
        ..circle::circle(t).0
    }
}

/// (top tension N, body z m, evaluations, CPU s), or None when the work budget ran out.
fn run(p: Parameters) -> Option<(f64, f64, u64, f64)> {
    let mut sim = Simulation::new_unchecked(p, at(0.0), 0.0).ok()?;
    let start = Instant::now();
    for k in 0..25 {
        sim.set_inputs(at(k as f64 * 0.02));
        sim.step(0.02).ok()?;
    }
    let o = sim.outputs();
    Some((
        o.top_tension,
        o.body_position.z,
        sim.stats().evaluations,
        start.elapsed().as_secs_f64(),
    ))
}

fn main() {
    // (body mass kg, linear density kg/m, segments, length m)
    let cases = [
        (18.0, 0.0054545, 100, 550.0),
        (18.0, 0.0054545, 10, 1.0),
        (18.0, 0.0054545, 100, 1.0),
        (1e4, 0.0054545, 100, 550.0),
        (1e5, 1e-4, 100, 550.0),
        (1e5, 1e-5, 100, 550.0),
        (18.0, 0.0054545, 100, 0.1),
        (1e5, 1e-6, 100, 550.0),
        (18.0, 0.0054545, 100, 0.03),
        (1e5, 1e-7, 100, 550.0),
        (18.0, 0.0054545, 100, 0.01),
    ];
    println!(
        "| M kg | mu kg/m | n | L m | M/m | omega rad/s | dT/T | dz m | evaluations | reference evaluations | CPU s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (mass, mu, n, length) in cases {
        let l = length / n as f64;
        let node = mu * l;
        let omega = 2.0 * ((mass + mu * length) * 9.80665 / (node * l)).sqrt();
        let base = Parameters {
            body_mass: mass,
            linear_density: mu,
            segments: n,
            length,
            min_length: length.min(1.0) * 0.5,
            max_work: 2e8,
            ..Parameters::default()
        };
        let candidate = run(base);
        let reference = run(Parameters {
            method: SolverMethod::Explicit,
            tolerance: 1e-10,
            max_work: 2e10,
            ..base
        });
        let cell = |x: Option<String>| x.unwrap_or_else(|| "budget".into());
        let (dt, dz) = match (candidate, reference) {
            (Some(a), Some(b)) => (
                Some(format!("{:.1e}", (a.0 - b.0).abs() / b.0)),
                Some(format!("{:.1e}", (a.1 - b.1).abs())),
            ),
            _ => (None, None),
        };
        println!(
            "| {mass} | {mu} | {n} | {length} | {:.1e} | {omega:.2e} | {} | {} | {} | {} | {} |",
            mass / node,
            cell(dt),
            cell(dz),
            cell(candidate.map(|a| a.2.to_string())),
            cell(reference.map(|b| b.2.to_string())),
            cell(candidate.map(|a| format!("{:.2}", a.3))),
        );
    }
}
