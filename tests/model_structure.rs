//! ModelStructure from the physics: at a communication point of a generic scene (motion,
//! wind, payout), each input is perturbed alone and the outputs that change at that instant
//! are recorded, for every level. The declared direct dependencies (the variable table, which
//! the XML is generated from) must contain every observed one, and each declared one must be
//! observed at some level (the XML cannot depend on `model.tether`, so it declares the union).

use nalgebra::Vector3;
use tether::params::{Parameters, TetherLevel};
use tether::simulation::{Inputs, Simulation};
use tether::variables::{Causality, Type, VARIABLES, Vr, output_value};

fn slot(i: &mut Inputs, v: Vr) -> &mut f64 {
    match v {
        Vr::AirshipX => &mut i.position.x,
        Vr::AirshipY => &mut i.position.y,
        Vr::AirshipZ => &mut i.position.z,
        Vr::AirshipVx => &mut i.velocity.x,
        Vr::AirshipVy => &mut i.velocity.y,
        Vr::AirshipVz => &mut i.velocity.z,
        Vr::AirshipAx => &mut i.acceleration.x,
        Vr::AirshipAy => &mut i.acceleration.y,
        Vr::AirshipAz => &mut i.acceleration.z,
        Vr::WindVx => &mut i.wind.x,
        Vr::WindVy => &mut i.wind.y,
        Vr::WindVz => &mut i.wind.z,
        Vr::WinchRate => &mut i.winch_rate,
        _ => unreachable!("inputs only"),
    }
}

/// (output, input) pairs seen to depend directly at one level.
fn observed(level: TetherLevel) -> Vec<(Vr, Vr)> {
    let p = Parameters {
        level,
        segments: 12,
        ..Parameters::default()
    };
    let mut inputs = Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        velocity: Vector3::new(4.0, 1.0, 0.5),
        acceleration: Vector3::new(0.3, -0.2, 0.1),
        wind: Vector3::new(6.0, -2.0, 0.3),
        winch_rate: 0.8,
    };
    let mut sim = Simulation::new(p, inputs, 0.0).unwrap();
    for _ in 0..5 {
        sim.set_inputs(inputs);
        sim.step(0.1).unwrap();
        inputs = *sim.inputs();
    }
    let base = sim.outputs_at(&inputs);
    let mut seen = Vec::new();
    for inp in VARIABLES.iter().filter(|v| v.causality == Causality::Input) {
        // A step large enough that a real dependency shows far above round-off (1e-3 of the
        // unit), small enough to stay within every level's regime (no slack, no jump).
        let mut moved = inputs;
        *slot(&mut moved, inp.vr) += 1e-3;
        let o = sim.outputs_at(&moved);
        for out in VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            let (a, b) = (output_value(&base, out.vr), output_value(&o, out.vr));
            if let (Some(a), Some(b)) = (a, b)
                && (a - b).abs() > 1e-12 * a.abs().max(1.0)
            {
                seen.push((out.vr, inp.vr));
            }
        }
    }
    seen
}

#[test]
fn declared_dependencies_are_the_observed_ones() {
    let levels = [
        TetherLevel::Rigid,
        TetherLevel::Elastic,
        TetherLevel::QuasiStatic,
    ];
    let mut union = Vec::new();
    for level in levels {
        for (out, inp) in observed(level) {
            let declared = out.info().depends_on.contains(&inp);
            assert!(
                declared || out.info().initial == Some(tether::variables::Initial::Exact),
                "{level:?}: {} changes with {} at once, but it is not declared",
                out.info().name,
                inp.info().name
            );
            union.push((out, inp));
        }
    }
    // Which segment is the slackest or the tautest depends on the state, so any input can
    // move those two; the others' declared dependencies must each show.
    let state_dependent = [Vr::TetherMinTension, Vr::TetherMaxTension];
    for out in VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
    {
        for inp in out.depends_on {
            assert!(
                union.contains(&(out.vr, *inp))
                    || out.ty != Type::Real
                    || state_dependent.contains(&out.vr),
                "{} is declared to depend on {}, which no level shows",
                out.name,
                inp.info().name
            );
        }
    }
}
