//! Issue 9 regression guard: the rigid level stays bit for bit what it was before the model
//! seam was introduced. The digests below were recorded from commit d64f4d0 (the rigid chain
//! before the fidelity ladder) by this same test (`RECORD=1 cargo test --release --test
//! rigid_regression -- --nocapture` prints them); every scene runs a few seconds of the
//! paper's tether through the `Simulation` interface: planar and spatial, ISA and constant
//! density, each integrator, payout with splits and reel-in with merges, and a master whose
//! inputs jump.

use nalgebra::Vector3;
use tether::params::{AtmosphereKind, InitMode, Parameters, SolverMethod};
use tether::simulation::{Inputs, Simulation};

/// FNV-1a over the bit patterns of every output and node position at every communication
/// point: any change in any bit changes the digest.
struct Digest(u64, Vec<f64>);

impl Digest {
    fn add(&mut self, x: f64) {
        self.1.push(x);
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100000001b3);
        }
    }
}

fn run(
    name: &str,
    params: Parameters,
    wind: f64,
    rate: f64,
    jump: bool,
    steps: usize,
    h: f64,
) -> u64 {
    let mut inputs = Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        velocity: Vector3::new(2.0, 0.5, 0.0),
        acceleration: Vector3::new(0.0, 0.0, 0.0),
        wind: Vector3::new(wind, 1.0, 0.0),
        winch_rate: rate,
    };
    let mut sim = Simulation::new(params, inputs, 0.0).expect("initializes");
    let mut d = Digest(0xcbf29ce484222325, Vec::new());
    for k in 0..steps {
        let t = k as f64 * h;
        // A circling attachment: position, velocity and acceleration consistent.
        let w = 0.2;
        let r = 30.0;
        inputs.position = Vector3::new(r * (w * t).sin(), r * (1.0 - (w * t).cos()), 3000.0);
        inputs.velocity = Vector3::new(r * w * (w * t).cos(), r * w * (w * t).sin(), 0.0);
        inputs.acceleration =
            Vector3::new(-r * w * w * (w * t).sin(), r * w * w * (w * t).cos(), 0.0);
        if jump && k == steps / 2 {
            inputs.position.x += 0.5;
        }
        sim.set_inputs(inputs);
        sim.step(h).expect("steps");
        let o = sim.outputs();
        for x in o
            .body_position
            .iter()
            .chain(o.body_velocity.iter())
            .chain(o.top_force.iter())
        {
            d.add(*x);
        }
        d.add(o.top_tension);
        d.add(o.length);
        d.add(o.min_tension);
        for p in sim.node_positions() {
            p.iter().for_each(|&x| d.add(x));
        }
        d.add(sim.stats().evaluations as f64);
    }
    if let Ok(dir) = std::env::var("DUMP") {
        // Every number behind the digest, one per line, to measure a re-recording's change.
        let name = format!("{dir}/{}.txt", name.replace(' ', "_"));
        let text: Vec<String> = d.1.iter().map(|x| format!("{x:e}")).collect();
        std::fs::write(name, text.join("\n")).expect("DUMP directory is writable");
    }
    d.0
}

fn scenes() -> Vec<(&'static str, u64)> {
    let base = Parameters {
        segments: 20,
        ..Parameters::default()
    };
    vec![
        (
            "spatial isa auto",
            run("spatial isa auto", base, 5.0, 0.0, false, 40, 0.1),
        ),
        (
            "planar constant explicit",
            run(
                "planar constant explicit",
                Parameters {
                    planar: true,
                    atmosphere: AtmosphereKind::Constant,
                    method: SolverMethod::Explicit,
                    ..base
                },
                8.0,
                0.0,
                false,
                30,
                0.05,
            ),
        ),
        (
            "spatial implicit loose hanging",
            run(
                "spatial implicit loose hanging",
                Parameters {
                    method: SolverMethod::Implicit,
                    tolerance: 1e-4,
                    init_mode: InitMode::Hanging,
                    ..base
                },
                3.0,
                0.0,
                false,
                30,
                0.1,
            ),
        ),
        (
            "payout splits",
            run("payout splits", base, 4.0, 6.0, false, 40, 0.1),
        ),
        (
            "reel-in merges",
            run("reel-in merges", base, 4.0, -8.0, false, 40, 0.1),
        ),
        (
            "input jump",
            run("input jump", base, 5.0, 0.0, true, 20, 0.1),
        ),
    ]
}

/// Digests of the rigid level (see the module comment). Recorded at commit d64f4d0 and kept
/// through the seam refactor; recorded again when the integrators moved to time since the
/// communication point (issue 10, a Unix-time clock), which changed these scenes' outputs by
/// round-off only: at most 9.3e-11 m and 4.4e-13 relative against d64f4d0's own numbers;
/// and again when the tensions moved from the link matrix to the articulated-body recursion
/// and the implicit solves to elimination from the body up (issue 10, large body-to-node mass
/// ratios): at most 9.0e-11 m, 9.1e-12 relative against the numbers before, with the same
/// evaluation counts (`DUMP=dir` writes every number behind each digest, to measure that);
/// and again when the ISA densities moved to a Taylor series about the attachment (issue 13):
/// at most 5.7e-11 m, 7.5e-11 relative; and again when the outputs and the start of a step
/// stopped projecting a state already on the constraints (issue 13): at most 2.5e-12 m,
/// 1.4e-14 relative, the same evaluation counts; and again when the implicit steps began to
/// keep a linearization for up to 20 points (issue 13). That is not round-off but a
/// different, equally valid W-method Jacobian: against the numbers before, node positions
/// moved at most 1.4e-7 m at tolerance 1e-6 ("spatial isa auto", "input jump"; 2.5e-4 of
/// the error allowed, tolerance x 550 m) and 1.7e-4 m at 1e-4 ("loose hanging", 3e-3 of
/// it), the top force 1.5e-3 N of 208 N there, with 322 evaluations instead of 315; the
/// explicit, payout and reel-in scenes (no reuse while the winch runs) are bit for bit; and
/// again when each step's end evaluation (the outputs') began to be counted as integrator
/// work (issue 13): every output and position bit for bit, evaluation counts one more per
/// step in the scenes with a still winch; and again when the articulated-body recursion
/// began to carry the axial mass as a fraction and to pass the tensions down as a scalar
/// recurrence (issue 13), which changed these scenes by round-off only: against the numbers
/// before, node positions at most 2.6e-12 m (8.6e-16 of their coordinates), the top force
/// and the tensions at most 7.2e-11 N (4.0e-13 relative), the body velocity at most
/// 2.2e-13 m/s, with the same evaluation counts; and again when the top force came under
/// the integrators' error control (issue 10: a step is also rejected when the force moves by
/// more than the tolerance between its result and its embedded solution). That is not
/// round-off: where the force's error had been above the tolerance (the first steps from
/// rest, the jumps) the steps are shorter. Against the numbers before, every output and node
/// position moved at most 1.2e-4 m or 1.5e-5 relative at tolerance 1e-6 ("spatial isa auto",
/// "input jump"; the tolerance allows 5.5e-4 m per step), 7.8e-3 m or 9.5e-4 relative at
/// 1e-4 ("loose hanging"), 1.7e-6 m explicit; evaluations 917 -> 989, 352 -> 471 and
/// 458 -> 470 over those runs; and again when the projection's link solve began to carry its
/// pivots as ratios of leading minors and the evaluation to multiply by 1 / l_k and to take
/// 1 / den and 1 / t of its recursion from one division (issue 13), which changed these
/// scenes by round-off only: against the numbers before, every output and node coordinate at
/// most 1.5e-10 (m, m/s or N) or 1.2e-10 relative, with the same evaluation counts; and
/// again when the bound on the fastest mode began to multiply by reciprocal lengths and
/// masses (issue 13; the bound caps the explicit steps, so their sizes moved by an ulp):
/// "payout splits" alone changed, every number at most 1.9e-11 or 5.5e-13 relative, with the
/// same evaluation counts.
const RECORDED: &[(&str, u64)] = &[
    ("spatial isa auto", 0x821eac9c82c446c3),
    ("planar constant explicit", 0x56576c2dd5622417),
    ("spatial implicit loose hanging", 0xfe139235627089de),
    ("payout splits", 0x09fb86493207234d),
    ("reel-in merges", 0xe2a3905273c5eb8b),
    ("input jump", 0x422f8fbdf6aa8821),
];

#[test]
fn rigid_level_is_bit_identical_to_the_recorded_chain() {
    let got = scenes();
    if std::env::var("RECORD").is_ok() {
        for (name, d) in &got {
            println!("    (\"{name}\", 0x{d:016x}),");
        }
        return;
    }
    assert_eq!(got.len(), RECORDED.len());
    for ((name, d), (rname, r)) in got.iter().zip(RECORDED) {
        assert_eq!(name, rname);
        assert_eq!(d, r, "{name}: the rigid level's results changed");
    }
}
