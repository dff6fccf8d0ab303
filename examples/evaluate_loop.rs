//! One right-hand-side evaluation of the chain in a loop (spatial, ISA, drag, the state of
//! benches/rhs.rs), for a deterministic count of its instructions and a robust timing on a
//! shared machine:
//!
//! - `valgrind --tool=callgrind target/release/examples/evaluate_loop 1000 100` (subtract
//!   the same run with 0 evaluations for the setup);
//! - `TIME=1 target/release/examples/evaluate_loop 1000 300`: the fastest of 300 batches
//!   of evaluations, ns per node (the minimum is what another process's load disturbs least).
//!
//! Arguments: segments (1000) and evaluations or batches (100); `PLANAR=1` runs the planar
//! chain (the paper's hover is planar).

use tether::params::{AtmosphereKind, Parameters};
use tether::physics::chain::{Attachment, Chain, Vector};
use tether::physics::equilibrium;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(1000, |s| s.parse().unwrap());
    let reps: usize = args.get(2).map_or(100, |s| s.parse().unwrap());
    if std::env::var("PLANAR").is_ok() {
        run::<2>(n, reps);
    } else {
        run::<3>(n, reps);
    }
}

fn run<const D: usize>(n: usize, reps: usize) {
    let p = Parameters {
        segments: n as i32,
        atmosphere: AtmosphereKind::Isa,
        ..Parameters::default()
    };
    let mut chain = Chain::<D>::new(p.chain_properties(), vec![p.length / n as f64; n]);
    let att = Attachment::at_rest(Vector::<D>::from_fn(
        |c, _| if c == D - 1 { 3000.0 } else { 0.0 },
    ));
    let wind = Vector::<D>::from_fn(|c, _| if c == 0 { 5.0 } else { 0.0 });
    let (mut pos, mut vel) = (vec![0.0; D * n], vec![0.0; D * n]);
    equilibrium::solve(&chain, &att, &wind, &mut pos, &mut vel).unwrap();
    for (k, v) in vel.iter_mut().enumerate() {
        *v += 0.1 * ((k as f64) * 0.7).sin();
    }
    let mut acc = vec![0.0; D * n];
    let mut evaluate = |acc: &mut [f64]| {
        chain.evaluate(
            &att,
            &wind,
            std::hint::black_box(&pos),
            std::hint::black_box(&vel),
            acc,
        )
    };
    let mut s = 0.0;
    if std::env::var("TIME").is_ok() {
        let batch = (200_000 / n).max(1);
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t0 = std::time::Instant::now();
            for _ in 0..batch {
                evaluate(&mut acc);
            }
            best = best.min(t0.elapsed().as_secs_f64() / (batch * n) as f64);
        }
        println!("{:.2} ns/node", best * 1e9);
        return;
    }
    for _ in 0..reps {
        evaluate(&mut acc);
        s += acc[D * n - 1];
    }
    println!("{s:e} {:e}", chain.tensions()[0]);
}
