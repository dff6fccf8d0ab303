//! Issue 10: never a wrong answer with an OK. Classes 1 (after a failed step), 2 (large body-
//! to-node mass ratios), 3 (very short segments) and 8 (the work budget), and a bounded
//! property-based run over parameters x inputs x step sizes.
//!
//! The property run tries `ENVELOPE_CASES` random scenes (default 48 in CI, a few seconds;
//! the longer run, about 4 min, is
//! `ENVELOPE_CASES=400 cargo test --release --test envelope -- --nocapture`; `ENVELOPE_FROM=400`
//! starts at scene 400). Each scene
//! draws the level, dimension, segment count, tether and body, wind, an airship motion, a
//! winch paying out or reeling in (a third of the moving scenes) and a communication step,
//! and checks:
//! - initialization either succeeds or refuses with an error naming the envelope's quantity;
//! - at rest in still air (a third of the scenes) the top tension equals the total weight to
//!   1e-9 relative (rigid: exact statics; elastic: the same static balance);
//! - every doStep either succeeds with finite outputs and link lengths at round-off of the
//!   absolute coordinates, or fails and leaves the simulation exactly as it was;
//! - no doStep spends more work than the budget allows plus one trial step.

mod common;

use common::Rng;
use nalgebra::Vector3;
use tether::bytes::{ByteReader, ByteWriter};
use tether::error::ModelError;
use tether::params::{InitMode, Parameters, SolverMethod, TetherLevel};
use tether::simulation::{Inputs, Simulation};

const G: f64 = 9.80665;

fn at_rest() -> Inputs {
    Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        ..Default::default()
    }
}

fn refusal(p: Parameters) -> String {
    match Simulation::new(p, at_rest(), 0.0) {
        Err(ModelError::InconsistentParameters(why)) => why,
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => panic!("accepted {p:?}"),
    }
}

/// Class 2: the issue's cases are refused at initialization, naming the quantity, its value
/// and the limit; the same chain with fewer segments (inside the envelope) is accepted and
/// hangs with the top tension equal to the weight.
#[test]
fn issue_10_mass_ratio_outside_the_envelope_is_refused() {
    for (mass, segments) in [(1e5, 1000), (1e7, 1000), (1e5, 100)] {
        let p = Parameters {
            body_mass: mass,
            linear_density: 1e-7,
            segments,
            ..Parameters::default()
        };
        let why = refusal(p);
        assert!(
            why.contains("body.mass / node mass") && why.contains("limit 1e8"),
            "{why}"
        );
    }
    // 1e5 kg on 1e-3 kg/m in 100 segments: ratio 1.8e7, inside.
    let p = Parameters {
        body_mass: 1e5,
        linear_density: 1e-3,
        segments: 100,
        init_mode: InitMode::Hanging,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let weight = G * (1e5 + 1e-3 * 550.0);
    for _ in 0..3 {
        sim.step(0.5).unwrap();
        let t = sim.outputs().top_tension;
        assert!((t - weight).abs() < 1e-12 * weight, "{t} vs {weight}");
    }
}

/// Class 3: 1 cm and 1 mm tethers in 100 segments are refused (their transverse mode is
/// 3.6e6 and 1.1e8 rad/s); 1 m in 100 segments (3.6e4 rad/s) steps in a steady wind at about
/// the nominal cost and keeps the steady tension.
#[test]
fn issue_10_segments_too_short_for_their_load_are_refused() {
    let short = |length: f64| Parameters {
        length,
        min_length: length / 2.0,
        segments: 100,
        ..Parameters::default()
    };
    let why = refusal(short(0.01));
    assert!(
        why.contains("fastest transverse mode") && why.contains("limit 1e5 rad/s"),
        "{why}"
    );
    // At 1 mm the nodes are also too light for the body (mass ratio 3.3e8): that is named.
    let why = refusal(short(0.001));
    assert!(why.contains("body.mass / node mass"), "{why}");
    let p = Parameters {
        length: 1.0,
        min_length: 0.5,
        segments: 100,
        ..Parameters::default()
    };
    let inputs = Inputs {
        wind: Vector3::new(5.0, 0.0, 0.0),
        ..at_rest()
    };
    let mut sim = Simulation::new(p, inputs, 0.0).unwrap();
    let start = sim.outputs().top_tension;
    for _ in 0..10 {
        let before = sim.stats().evaluations;
        sim.step(0.02).unwrap();
        // Seen: 4 evaluations per step (one implicit step); 400 would be 100 nominal steps.
        assert!(sim.stats().evaluations - before <= 400);
        let t = sim.outputs().top_tension;
        // The steady shape is solved to about the tolerance (1e-6); it stays steady.
        assert!((t - start).abs() < 1e-6 * start, "{t} vs {start}");
    }
}

fn encoded(sim: &Simulation) -> Vec<u8> {
    let mut w = ByteWriter::default();
    sim.encode(&mut w);
    w.bytes
}

/// Classes 1 and 8: a step that cannot be done within its work budget fails quickly, after
/// at most the budget plus one trial step of work, and leaves the simulation exactly as it
/// was: the same outputs (finite), the same time, the same serialized state, which decodes;
/// with the budget raised a step then succeeds.
#[test]
fn issue_10_a_failed_step_keeps_the_last_good_state_and_bounded_work() {
    for level in [TetherLevel::Rigid, TetherLevel::Elastic] {
        let segments = 200;
        let p = Parameters {
            segments,
            level,
            method: SolverMethod::Explicit,
            ..Parameters::default()
        };
        let inputs = Inputs {
            wind: Vector3::new(8.0, 0.0, 0.0),
            ..at_rest()
        };
        let mut sim = Simulation::new(p, inputs, 0.0).unwrap();
        sim.step(1e-3).unwrap();
        // solver.max_work is tunable: 200 evaluations of 200 segments for the next step.
        sim.set_tunables(&Parameters { max_work: 4e4, ..p });
        let (out, time, state) = (sim.outputs(), sim.time(), encoded(&sim));
        let before = sim.stats().evaluations;
        let err = sim.step(1.0).unwrap_err();
        assert!(
            matches!(err, ModelError::StepFailed { time: t, .. } if t == time),
            "{err}"
        );
        assert!(err.to_string().contains("solver.max_work"), "{err}");
        assert!(
            sim.stats().evaluations > before,
            "the failed work stays counted"
        );
        assert_eq!(sim.time(), time);
        assert_eq!(sim.outputs(), out);
        assert!(out.top_force.iter().all(|x| x.is_finite()));
        assert_eq!(encoded(&sim), state);
        let back = Simulation::decode(&mut ByteReader::new(&state)).unwrap();
        assert_eq!(encoded(&back), state);
        // Raise the budget: the same step now succeeds.
        let mut p2 = *sim.parameters();
        p2.max_work = 1e9;
        sim.set_tunables(&p2);
        sim.step(0.01).unwrap();
    }
}

/// Class 8, the exact count: with the budget at W segment evaluations the failed step has
/// used at most W / n evaluations plus one trial step's (an explicit Dormand-Prince attempt
/// costs 6, the top force's check 2, and the evaluation at the point it starts from 1), and
/// no fewer than W / n less one trial step; the failed work stays counted.
#[test]
fn issue_10_work_budget_counts_segment_evaluations() {
    let n = 500;
    let budget = 50_000.0;
    let p = Parameters {
        segments: n,
        method: SolverMethod::Explicit,
        max_work: budget,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let before = sim.stats().evaluations;
    assert!(sim.step(10.0).is_err());
    let used = sim.stats().evaluations - before;
    let allowed = budget as u64 / n as u64;
    assert!(
        used <= allowed + 9 && used + 9 >= allowed,
        "{used} evaluations for a budget of {budget} segment evaluations at {n} segments"
    );
}

thread_local! {
    /// The largest differences from the tight reference seen, with the cases they came from:
    /// the body position over tolerance x tether length, the top tension over tolerance x
    /// the larger of the tension and the weight, the mean top force likewise.
    static WORST: std::cell::Cell<[(f64, u64); 3]> =
        const { std::cell::Cell::new([(0.0, 0); 3]) };
    /// Compared doSteps and those whose top tension, mean top force were more than 100
    /// tolerance units from the tight reference, per level (rigid, elastic).
    static OFF: std::cell::Cell<[[u64; 3]; 2]> = const { std::cell::Cell::new([[0; 3]; 2]) };
}

/// `ENVELOPE_TOL_SCALE=s` runs every scene at s times its drawn tolerance (and its reference
/// at a hundredth of that, down to 1e-12): with s = 0.01 the run compares the references of
/// the run at s = 1 with references a hundred times tighter again, which tells a step whose
/// answer converges with the tolerance from one whose model answer is not determined.
fn tolerance_scale() -> f64 {
    std::env::var("ENVELOPE_TOL_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0)
}

/// The tight reference's work budget per doStep, segment evaluations: 1e8 (five times the
/// scenes' own, 2e7), or `ENVELOPE_REFERENCE_WORK`. A reference that runs out of it ends
/// that scene's comparisons. The first 48 scenes (CI) compare the same doSteps with 1e9, in
/// 58 s instead of 23 (scene 45's reference, 219 elastic segments on 1.07 m at 1.2e-8, ran
/// 43 s of it); the figures of 400 scenes in the README were taken with 1e9.
fn reference_work() -> f64 {
    std::env::var("ENVELOPE_REFERENCE_WORK")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e8)
}

/// One random scene; returns (accepted at initialization, doSteps that failed).
fn property_case(index: u64) -> (bool, usize) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ (index.wrapping_mul(0x1000_0001) + 1));
    let level = rng.pick(&[TetherLevel::Rigid, TetherLevel::Elastic]);
    let length = rng.log(1.0, 2000.0);
    let p = Parameters {
        level,
        planar: rng.next() < 0.3,
        segments: rng.log(1.0, 400.0).round() as i32,
        length,
        min_length: length / 4.0,
        max_length: length * 4.0,
        linear_density: rng.log(1e-5, 1.0),
        body_mass: if rng.next() < 0.1 {
            0.0
        } else {
            rng.log(1e-2, 1e5)
        },
        init_mode: rng.pick(&[InitMode::Equilibrium, InitMode::Hanging]),
        method: rng.pick(&[SolverMethod::Auto, SolverMethod::Implicit]),
        tolerance: rng.log(1e-8, 1e-4) * tolerance_scale(),
        max_work: 2e7,
        ..Parameters::default()
    };
    let still = rng.next() < 0.35;
    let (wind, speed, accel) = if still {
        (0.0, 0.0, 0.0)
    } else {
        (rng.next() * 20.0, rng.next() * 10.0, rng.next() * 5.0)
    };
    let h = rng.log(1e-3, 1.0);
    let omega = rng.next() * 0.5;
    // A winch paying out or reeling in, in a third of the moving scenes (drawn last, so the
    // other draws of every case are what they were before the winch was added).
    let rate = if !still && rng.next() < 1.0 / 3.0 {
        10.0 * rng.next() - 5.0
    } else {
        0.0
    };
    let inputs = |t: f64| Inputs {
        position: Vector3::new(
            speed * t,
            0.0,
            3000.0 + accel / (omega * omega + 1e-9) * 0.0,
        ),
        velocity: Vector3::new(speed, 0.0, 0.0),
        acceleration: Vector3::new(accel * (omega * t).sin(), 0.0, 0.0),
        wind: Vector3::new(wind, 0.0, 0.0),
        winch_rate: rate,
    };
    let mut sim = match Simulation::new(p, inputs(0.0), 0.0) {
        Ok(s) => s,
        Err(ModelError::InconsistentParameters(why)) => {
            // Refusals name the envelope's quantity (or another consistency rule).
            assert!(
                why.contains("limit") || why.contains("must"),
                "case {index}: unclear refusal: {why}"
            );
            return (false, 0);
        }
        Err(e) => panic!("case {index}: {p:?}: initialization failed: {e}"),
    };
    let weight = p.gravity * (p.body_mass + p.linear_density * p.length);
    // The same scene at a hundred times the accuracy: an OK answer must agree with it.
    let tight = Parameters {
        tolerance: (p.tolerance / 100.0).max(1e-12),
        max_work: reference_work(),
        ..p
    };
    let mut reference = Simulation::new(tight, inputs(0.0), 0.0).ok();
    let mut failed = 0;
    for k in 0..6 {
        let t = k as f64 * h;
        sim.set_inputs(inputs(t));
        if let Some(r) = reference.as_mut() {
            r.set_inputs(inputs(t));
            if r.step(h).is_err() {
                reference = None;
            }
        }
        let (out, time, state) = (sim.outputs(), sim.time(), encoded(&sim));
        let before = sim.stats().evaluations;
        match sim.step(h) {
            Ok(()) => {
                let o = sim.outputs();
                if let Some(r) = reference.as_mut() {
                    assert_eq!(
                        sim.time(),
                        r.time(),
                        "case {index} step {k}: compared apart"
                    );
                    let ro = r.outputs();
                    let d = (o.body_position - ro.body_position).norm();
                    let ratio = d / (p.tolerance * p.length);
                    // The state is under error control: seen at most 11 x tolerance x length
                    // after six steps (scenes 0-799; 28 before the top force came under the
                    // steps' control too); a hundred leaves room for the error's growth over
                    // the steps without letting a wrong state through.
                    assert!(
                        ratio < 100.0,
                        "case {index} step {k}: {p:?}: body {:?} vs {:?} at a hundredth of the \
                         tolerance",
                        o.body_position,
                        ro.body_position
                    );
                    let scale = ro.top_tension.max(weight);
                    let tension = (o.top_tension - ro.top_tension).abs() / (p.tolerance * scale);
                    let mean = (o.top_mean_force - ro.top_mean_force).norm()
                        / (p.tolerance * ro.top_mean_force.norm().max(weight));
                    if std::env::var("ENVELOPE_ONLY").is_ok() {
                        println!(
                            "{p:?}\nwind {wind} speed {speed} accel {accel} omega {omega} rate {rate}\nstep {k} \
                             h {h}: T {} vs {}, mean {:?} vs {:?}, body {:?} vs {:?}, still {still}",
                            o.top_tension,
                            ro.top_tension,
                            o.top_mean_force,
                            ro.top_mean_force,
                            o.body_position,
                            ro.body_position
                        );
                    }
                    WORST.with(|w| {
                        let mut worst = w.get();
                        for (slot, value) in worst.iter_mut().zip([ratio, tension, mean]) {
                            if value > slot.0 {
                                *slot = (value, index);
                            }
                        }
                        w.set(worst);
                    });
                    if (tension > 100.0 || mean > 100.0)
                        && std::env::var_os("ENVELOPE_LIST_OFF").is_some()
                    {
                        println!(
                            "off: case {index} step {k} {:?} {:?} n {} h {h}: tension {tension:.3e} \
                             mean {mean:.3e} evaluations {}",
                            p.level,
                            p.method,
                            p.segments,
                            sim.stats().evaluations - before
                        );
                    }
                    OFF.with(|c| {
                        let mut counts = c.get();
                        let row = &mut counts[(p.level == TetherLevel::Elastic) as usize];
                        row[0] += 1;
                        row[1] += (tension > 100.0) as u64;
                        row[2] += (mean > 100.0) as u64;
                        c.set(counts);
                    });
                }
                let finite = o
                    .body_position
                    .iter()
                    .chain(o.body_velocity.iter())
                    .chain(o.top_force.iter())
                    .all(|x| x.is_finite());
                assert!(
                    finite,
                    "case {index} step {k}: {p:?}: non-finite outputs {o:?}"
                );
                // Link lengths at round-off of the absolute coordinates (rigid level).
                let reach = 3000.0 + speed * (t + h) + p.length.max(o.length);
                let shortest = p.length / p.segments as f64 / 2.0;
                let bound = (64.0 * f64::EPSILON * reach / shortest).max(1e-12);
                assert!(
                    sim.length_error() <= bound,
                    "case {index} step {k}: drift {:e} > {bound:e}",
                    sim.length_error()
                );
                if still {
                    let err = (o.top_tension - weight).abs() / weight.max(1e-300);
                    // Rigid: exact statics. Elastic: T = EA strain makes the tension as
                    // sensitive to position round-off (eps |r|) as EA eps |r| / l.
                    let allowed = match p.level {
                        TetherLevel::Rigid => 1e-9,
                        _ => {
                            1e-6 + 256.0 * p.axial_stiffness * f64::EPSILON * reach
                                / shortest
                                / weight
                        }
                    };
                    assert!(
                        weight == 0.0 || err < allowed,
                        "case {index} step {k}: {p:?}: static top tension {} vs weight {weight} ({err:e})",
                        o.top_tension
                    );
                }
            }
            Err(ModelError::StepFailed { .. }) => {
                failed += 1;
                // The simulation stays at the step's start while the reference went on:
                // later steps are not compared (they would be a step apart in time).
                reference = None;
                assert_eq!(
                    sim.time(),
                    time,
                    "case {index}: a failed step moved the time"
                );
                assert_eq!(
                    sim.outputs(),
                    out,
                    "case {index}: a failed step changed the outputs"
                );
                assert_eq!(
                    encoded(&sim),
                    state,
                    "case {index}: a failed step changed the state"
                );
            }
            Err(e) => panic!("case {index} step {k}: {e}"),
        }
        // Bounded work: the budget plus one implicit trial step (4 stages and a factorization).
        let used = (sim.stats().evaluations - before) * p.segments as u64;
        assert!(
            used as f64 <= p.max_work + 8.0 * p.segments as f64 * 4.0,
            "case {index} step {k}: {used} segment evaluations"
        );
    }
    (true, failed)
}

/// The bounded property run (see the module comment for what it checks).
#[test]
fn issue_10_property_run_over_parameters_inputs_and_step_sizes() {
    let cases: u64 = std::env::var("ENVELOPE_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(48);
    // ENVELOPE_FROM=k starts at scene k (scenes the first 400 did not show).
    let from: u64 = std::env::var("ENVELOPE_FROM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let (mut accepted, mut failed_steps) = (0, 0);
    for i in from..from + cases {
        if std::env::var("ENVELOPE_ONLY").is_ok_and(|c| c != i.to_string()) {
            continue;
        }
        let (ok, failed) = property_case(i);
        accepted += ok as usize;
        failed_steps += failed;
    }
    println!(
        "property run: {cases} scenes, {accepted} inside the envelope, {failed_steps} doSteps refused with the state kept"
    );
    let [(body, bc), (tension, tc), (mean, mc)] = WORST.with(|w| w.get());
    println!(
        "largest differences from the tight reference: body {body:.3e} x tolerance x length \
         (case {bc}), top tension {tension:.3e} x tolerance x max(tension, weight) (case {tc}), \
         mean top force {mean:.3e} x tolerance x max(|mean|, weight) (case {mc})"
    );
    let [rigid, elastic] = OFF.with(|c| c.get());
    println!(
        "beyond 100 tolerance units: top tension in {} of {} rigid and {} of {} elastic doSteps, \
         mean top force in {} and {}",
        rigid[1], rigid[0], elastic[1], elastic[0], rigid[2], elastic[2]
    );
}
