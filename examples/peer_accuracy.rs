//! The MoorDyn peer comparison's accuracy measure through the Rust API (no FMI): the paper's
//! planar hover at constant air density (0.9093 kg/m^3, as `build/moordyn_peer.py` sets it),
//! body position relative to the attachment, largest 3-D difference over t = 400..600 s
//! against the converged run (400 segments, tolerance 1e-9).
//!
//! `cargo run --release --example peer_accuracy -- N TOL [N TOL ...]` prints, per point,
//! evaluations, accepted and rejected steps and linearizations per simulated second, the body
//! error, the largest relative top-tension error in the window and the largest second
//! difference of the top tension between communication points there (a ringing stiff mode
//! shows as one far above the motion's own). `ONLY=1` runs the first point alone without the reference (for callgrind);
//! `REF=N` takes the reference at N segments.

use nalgebra::Vector3;
use tether::params::{AtmosphereKind, Parameters};
use tether::simulation::Simulation;

#[path = "common/circle.rs"]
mod circle;
use circle::circle;

/// Simulated time, s, and the comparison window's start, s (as the peer script's full run).
const STOP: f64 = 600.0;
const WINDOW: f64 = 400.0;
/// Communication step, s.
const H: f64 = 0.1;

/// Body minus attachment and top tension (N) at every communication point, and the work per
/// simulated second.
fn run(n: i32, tol: f64) -> (Vec<(Vector3<f64>, f64)>, [f64; 4]) {
    let params = Parameters {
        segments: n,
        planar: true,
        tolerance: tol,
        atmosphere: AtmosphereKind::Constant,
        air_density: 0.9093,
        max_steps: 2_000_000,
        ..Default::default()
    };
    let mut sim = Simulation::new(params, circle(0.0).0, 0.0).expect("initialization");
    let steps = (STOP / H).round() as usize;
    let mut rel = Vec::with_capacity(steps);
    for k in 0..steps {
        let (inputs, rates) = circle(k as f64 * H);
        sim.set_inputs(inputs);
        sim.step_with(H, &rates).expect("step");
        let top = circle((k + 1) as f64 * H).0.position;
        let o = sim.outputs();
        rel.push((o.body_position - top, o.top_tension));
    }
    let s = sim.stats();
    let per = |x: u64| x as f64 / STOP;
    (
        rel,
        [
            per(s.evaluations),
            per(s.accepted),
            per(s.rejected),
            per(s.linearizations),
        ],
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let points: Vec<(i32, f64)> = args
        .chunks(2)
        .map(|p| (p[0].parse().unwrap(), p[1].parse().unwrap()))
        .collect();
    if std::env::var("ONLY").is_ok() {
        let (n, tol) = points[0];
        let (_, w) = run(n, tol);
        println!("n {n} tol {tol:e}: {w:?} per sim s");
        return;
    }
    // `REF=N` compares against N segments instead (100: the time integration's error alone).
    let ref_n = std::env::var("REF").map_or(400, |n| n.parse().unwrap());
    let (reference, _) = run(ref_n, 1e-9);
    let first = (WINDOW / H).round() as usize - 1;
    for (n, tol) in points {
        let (rel, w) = run(n, tol);
        let pairs = rel[first..].iter().zip(&reference[first..]);
        let err = pairs
            .clone()
            .map(|(a, b)| (a.0 - b.0).norm())
            .fold(0.0, f64::max);
        let tension = pairs
            .map(|(a, b)| ((a.1 - b.1) / b.1).abs())
            .fold(0.0, f64::max);
        // Step-to-step ringing: the largest second difference of the top tension, N.
        let ringing = rel[first..]
            .windows(3)
            .map(|x| (x[2].1 - 2.0 * x[1].1 + x[0].1).abs())
            .fold(0.0, f64::max);
        println!(
            "n {n} tol {tol:e}: {:.1} evaluations, {:.1} accepted, {:.1} rejected, {:.1} linearizations / sim s, body error {err:.3e} m, tension {tension:.1e}, ringing {ringing:.1e} N",
            w[0], w[1], w[2], w[3]
        );
    }
}
