//! Where the cost goes: one right-hand-side evaluation of the chain (ns per node), the
//! projection, the implicit integrator's linear algebra, and one communication step through
//! the Rust API, measured with criterion (the FMI call overhead per step is build/bench's).
//!
//! `cargo bench --bench rhs` (add `-- --quick` for a short run).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use tether::params::{AtmosphereKind, Parameters};
use tether::physics::chain::{Attachment, Chain, Vector};
use tether::physics::equilibrium;
use tether::simulation::{Inputs, Simulation};

fn chain_state(n: usize, atmosphere: AtmosphereKind, drag: bool) -> (Chain<3>, Vec<f64>, Vec<f64>) {
    let mut p = Parameters {
        segments: n as i32,
        atmosphere,
        ..Parameters::default()
    };
    if !drag {
        (p.cd_normal, p.cd_tangential, p.body_cd_area) = (0.0, 0.0, 0.0);
    }
    let chain = Chain::<3>::new(p.chain_properties(), vec![p.length / n as f64; n]);
    let att = Attachment::at_rest(Vector::<3>::new(0.0, 0.0, 3000.0));
    let (mut pos, mut vel) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
    equilibrium::solve(
        &chain,
        &att,
        &Vector::<3>::new(5.0, 0.0, 0.0),
        &mut pos,
        &mut vel,
    )
    .unwrap();
    for (k, v) in vel.iter_mut().enumerate() {
        *v += 0.1 * ((k as f64) * 0.7).sin();
    }
    (chain, pos, vel)
}

fn evaluation(c: &mut Criterion) {
    let mut group = c.benchmark_group("evaluate");
    for &(label, atm, drag) in &[
        ("isa+drag", AtmosphereKind::Isa, true),
        ("constant+drag", AtmosphereKind::Constant, true),
        ("no drag", AtmosphereKind::Constant, false),
    ] {
        for &n in &[10usize, 100, 1000] {
            let (mut chain, pos, vel) = chain_state(n, atm, drag);
            let att = Attachment::at_rest(Vector::<3>::new(0.0, 0.0, 3000.0));
            let wind = Vector::<3>::new(5.0, 0.0, 0.0);
            let mut acc = vec![0.0; 3 * n];
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| chain.evaluate(&att, &wind, black_box(&pos), black_box(&vel), &mut acc))
            });
        }
    }
    group.finish();
}

fn projection(c: &mut Criterion) {
    let (mut chain, pos, vel) = chain_state(100, AtmosphereKind::Isa, true);
    let att = Attachment::at_rest(Vector::<3>::new(0.0, 0.0, 3000.0));
    c.bench_function("project/100", |b| {
        b.iter(|| {
            let (mut p, mut v) = (pos.clone(), vel.clone());
            chain.project(&att, &mut p, &mut v)
        })
    });
}

fn implicit_solve(c: &mut Criterion) {
    // The implicit integrator's linear algebra on 100 spatial segments: capturing the
    // linearization, factoring I - beta J (once per step) and one solve (once per stage).
    let (mut chain, pos, vel) = chain_state(100, AtmosphereKind::Isa, true);
    let att = Attachment::at_rest(Vector::<3>::new(0.0, 0.0, 3000.0));
    let wind = Vector::<3>::new(5.0, 0.0, 0.0);
    let mut acc = vec![0.0; 300];
    chain.evaluate(&att, &wind, &pos, &vel, &mut acc);
    c.bench_function("implicit/linearize/100", |b| {
        b.iter(|| chain.linearize(&att, &wind, black_box(&pos), black_box(&vel), &acc))
    });
    c.bench_function("implicit/factor/100", |b| {
        b.iter(|| chain.factor(black_box(0.04)).unwrap())
    });
    let (mut x, mut y) = (pos.clone(), vel.clone());
    c.bench_function("implicit/solve/100", |b| {
        b.iter(|| chain.solve_linear(black_box(&mut x), black_box(&mut y)))
    });
}

fn communication_step(c: &mut Criterion) {
    // One 0.02 s step of 100 spatial segments hanging at 3000 m through the Rust API
    // (Simulation::step: projection, one implicit step, the outputs). The FMI call overhead
    // of a step is measured by build/bench as its loop without fmi2DoStep.
    let inputs = Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        ..Inputs::default()
    };
    let params = Parameters {
        segments: 100,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(params, inputs, 0.0).unwrap();
    c.bench_function("step/simulation/100", |b| {
        b.iter(|| sim.step(0.02).unwrap())
    });
}

criterion_group!(
    benches,
    evaluation,
    projection,
    implicit_solve,
    communication_step
);
criterion_main!(benches);
