//! The paper's planar hover scene run through the Rust API (no FMI), for a quick look at the
//! cost and accuracy of each integrator: `cargo run --release --example hover_scene -- N TOL`.
//!
//! Prints evaluations and CPU time per simulated second and the largest body-position
//! difference against the explicit integrator at tolerance 1e-10 with the same segments.
//! `ELASTIC=1` runs the elastic level, `NODRAG=1` drops the air loads, `ONLY=1` times the
//! default method alone.

use std::time::Instant;

use nalgebra::Vector3;
use tether::params::{Parameters, SolverMethod};
use tether::simulation::Simulation;

#[path = "common/circle.rs"]
mod circle;
use circle::circle;

fn run(n: i32, tol: f64, method: SolverMethod, stop: f64) -> (Vec<Vector3<f64>>, f64, u64) {
    let params = Parameters {
        segments: n,
        planar: true,
        tolerance: tol,
        method,
        ..Default::default()
    };
    let mut params = params;
    if std::env::var("ELASTIC").is_ok() {
        params.level = tether::params::TetherLevel::Elastic;
    }
    if std::env::var("NODRAG").is_ok() {
        (params.cd_normal, params.cd_tangential, params.body_cd_area) = (0.0, 0.0, 0.0);
    }
    let mut sim = Simulation::new(params, circle(0.0).0, 0.0).expect("initialization");
    let h = 0.1;
    let steps = (stop / h).round() as usize;
    let mut body = Vec::with_capacity(steps);
    let start = Instant::now();
    for k in 0..steps {
        let (inputs, rates) = circle(k as f64 * h);
        sim.set_inputs(inputs);
        sim.step_with(h, &rates).expect("step");
        body.push(sim.outputs().body_position);
    }
    let cpu = start.elapsed().as_secs_f64();
    if std::env::var("VERBOSE").is_ok() {
        eprintln!("{:?}", sim.stats());
    }
    (body, cpu, sim.stats().evaluations)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: i32 = args.get(1).map_or(100, |a| a.parse().unwrap());
    let tol: f64 = args.get(2).map_or(1e-6, |a| a.parse().unwrap());
    let stop: f64 = args.get(3).map_or(600.0, |a| a.parse().unwrap());
    if std::env::var("ONLY").is_ok() {
        let (_, cpu, evals) = run(n, tol, SolverMethod::Auto, stop);
        println!(
            "auto: {:.3} ms CPU / sim s, {:.0} evaluations / sim s",
            1e3 * cpu / stop,
            evals as f64 / stop
        );
        return;
    }
    let (reference, ref_cpu, ref_evals) = run(n, 1e-10, SolverMethod::Explicit, stop);
    println!(
        "reference (explicit, 1e-10): {:.3} ms CPU / sim s, {:.0} evaluations / sim s",
        1e3 * ref_cpu / stop,
        ref_evals as f64 / stop
    );
    for method in [
        SolverMethod::Explicit,
        SolverMethod::Implicit,
        SolverMethod::Auto,
    ] {
        let (body, cpu, evals) = run(n, tol, method, stop);
        let err = body
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        println!(
            "{method:?} n {n} tol {tol:e}: {:.3} ms CPU / sim s ({:.0}x real time), {:.0} evaluations / sim s, body error {err:.3e} m",
            1e3 * cpu / stop,
            stop / cpu,
            evals as f64 / stop
        );
    }
}
