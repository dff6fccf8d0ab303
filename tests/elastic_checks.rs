//! Issue 9: the elastic level (`model.tether` = 2) against exact results, through the
//! `Simulation` interface: the static stretch, the snatch load, the first axial mode, the
//! rigid limit EA -> infinity, tension-only slack, and the energy balance with damping.
//!
//! Run with `cargo test --release --test elastic_checks -- --nocapture` to see the measured
//! errors.

use nalgebra::{SVector, Vector3};
use tether::integrator::{Dopri5, System};
use tether::params::{AtmosphereKind, InitMode, Parameters, SolverMethod, TetherLevel};
use tether::physics::chain::Attachment;
use tether::physics::elastic::{ElasticChain, Elasticity};
use tether::simulation::{Inputs, Simulation};

const G: f64 = 9.80665;

/// The paper's tether at the elastic level in vacuum, at rest at 3000 m.
fn vacuum_elastic() -> Parameters {
    Parameters {
        level: TetherLevel::Elastic,
        cd_normal: 0.0,
        cd_tangential: 0.0,
        body_cd_area: 0.0,
        ..Parameters::default()
    }
}

fn at_rest() -> Inputs {
    Inputs {
        position: Vector3::new(0.0, 0.0, 3000.0),
        ..Default::default()
    }
}

/// Static stretch. Segment k carries the weight below it: with half-half lumping the nodes
/// below segment k weigh g (M + mu l (n - k + 1/2)), so the stretch is
/// sum_k T_k l / EA = g (M L + mu l^2 sum_(j=0)^(n-1) (j + 1/2)) / EA = g (M L + mu L^2 / 2) / EA,
/// exactly for any segment count n. The body must hang there to 1e-9 of the stretch, at
/// initialization and after 2 s of integration from that state (at rest, it must stay).
#[test]
fn static_stretch_is_exact_for_any_segment_count() {
    for n in [1, 7, 100] {
        for mode in [InitMode::Equilibrium, InitMode::Hanging] {
            let p = Parameters {
                segments: n,
                init_mode: mode,
                ..vacuum_elastic()
            };
            let (m, mu, l, ea) = (p.body_mass, p.linear_density, p.length, p.axial_stiffness);
            let stretch = G * (m * l + mu * l * l / 2.0) / ea;
            let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
            let expected = 3000.0 - l - stretch;
            let e0 = (sim.outputs().body_position.z - expected).abs() / stretch;
            for _ in 0..20 {
                sim.step(0.1).unwrap();
            }
            let o = sim.outputs();
            let e1 = (o.body_position.z - expected).abs() / stretch;
            let weight = G * (m + mu * l);
            let ew = (o.top_tension - weight).abs() / weight;
            println!(
                "n = {n:3} {mode:?}: stretch {stretch:.6} m, body error {e0:.1e} at start, {e1:.1e} after 2 s; top force {ew:.1e} off the weight"
            );
            assert!(e0 < 1e-9 && e1 < 1e-9, "n = {n}: {e0:e} {e1:e}");
            assert!(ew < 1e-9, "n = {n}: top force {ew:e}");
            assert_eq!(o.slack_segments, 0);
        }
    }
}

/// Steps a simulation at rest whose airship starts rising at `v` (m/s) at t = 0, returning
/// (time, top tension, body altitude above the airship's path) at every step of `h`.
fn rising(p: Parameters, v: f64, h: f64, steps: usize) -> Vec<(f64, f64, f64)> {
    let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * h;
        sim.set_inputs(Inputs {
            position: Vector3::new(0.0, 0.0, 3000.0 + v * t),
            velocity: Vector3::new(0.0, 0.0, v),
            ..Default::default()
        });
        sim.step(h).unwrap();
        let t1 = t + h;
        sim.set_inputs(Inputs {
            position: Vector3::new(0.0, 0.0, 3000.0 + v * t1),
            velocity: Vector3::new(0.0, 0.0, v),
            ..Default::default()
        });
        let o = sim.outputs();
        out.push((t1, o.top_tension, o.body_position.z - (3000.0 + v * t1)));
    }
    out
}

/// Snatch load. A light tether is a massless spring k = EA / L holding the body; when the
/// airship's upward velocity steps from 0 to v, the body, at rest, sees the spring stretch at
/// rate v: the tension swings about the weight with amplitude v sqrt(k M) (energy:
/// k x^2 / 2 = M v^2 / 2), so the first peak is M g + v sqrt(EA M / L). The tether's own mass
/// adds the stress wave the velocity step sends down it, v sqrt(EA mu) (its impedance), which
/// rings on top of that swing at the top: relative to the swing it is sqrt(mu L / M), so the
/// formula holds within 1 % only for mu L / M below about 1e-4 (at mu L / M = 3e-4 the wave
/// is 1.7 %, and the peak is the sum of both). Sampled every 2 ms, the sampled peak lies within
/// 1 - cos(omega h / 2) = 2e-5 of the true one.
#[test]
fn snatch_load_of_a_light_tether() {
    let v = 2.0;
    for (mu, with_wave) in [(3e-7, false), (1e-5, true)] {
        let p = Parameters {
            segments: 10,
            linear_density: mu,
            axial_damping: 0.0,
            ..vacuum_elastic()
        };
        let (m, l, ea) = (p.body_mass, p.length, p.axial_stiffness);
        let mut expected = m * G + v * (ea * m / l).sqrt();
        if with_wave {
            expected += v * (ea * mu).sqrt();
        }
        let run = rising(p, v, 0.002, 250);
        let peak = run.iter().map(|r| r.1).fold(0.0, f64::max);
        let err = (peak - expected) / expected;
        println!(
            "snatch, mu L / M = {:.1e}: peak {peak:.3} N against {expected:.3} N{} ({err:+.2e})",
            mu * l / m,
            if with_wave { " with the wave" } else { "" }
        );
        assert!(err.abs() < if with_wave { 2e-3 } else { 0.01 }, "{err:e}");
        // The tension-only line then goes slack (the swing exceeds the weight), never pushing.
        let least = run.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        assert!(
            least >= 0.0 && least < 1e-3 * expected,
            "least top tension {least}"
        );
    }
}

/// The body's vertical oscillation period from the zero crossings of its displacement about
/// the mean (taken over whole cycles), s.
fn period(run: &[(f64, f64, f64)]) -> f64 {
    let mean = run.iter().map(|r| r.2).sum::<f64>() / run.len() as f64;
    let mut crossings = Vec::new();
    for w in run.windows(2) {
        let (a, b) = (w[0].2 - mean, w[1].2 - mean);
        if a < 0.0 && b >= 0.0 {
            crossings.push(w[0].0 + (w[1].0 - w[0].0) * a / (a - b));
        }
    }
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

/// First root of beta tan(beta) = r, by Newton from atan-based start.
fn first_root(r: f64) -> f64 {
    let mut b = r.sqrt().min(1.2);
    for _ in 0..100 {
        let f = b * b.tan() - r;
        let df = b.tan() + b / b.cos().powi(2);
        b -= f / df;
    }
    b
}

/// Steps a simulation at rest whose airship gets a smooth upward kick: an acceleration pulse
/// a(t) = A sin^2(pi t / tau) for t < tau, after which it rises at A tau / 2. With tau the
/// fundamental period the pulse's spectrum vanishes at 2, 3, ... times the fundamental
/// frequency and is small beyond, so the higher axial modes are barely excited.
fn kicked(p: Parameters, a: f64, tau: f64, h: f64, steps: usize) -> Vec<(f64, f64, f64)> {
    let w = 2.0 * std::f64::consts::PI / tau;
    let ship = |t: f64| {
        let t = t.min(tau);
        let acc = a * (0.5 - 0.5 * (w * t).cos());
        let vel = a * (t / 2.0 - (w * t).sin() / (2.0 * w));
        let pos = a * (t * t / 4.0 + ((w * t).cos() - 1.0) / (2.0 * w * w));
        (pos, vel, acc)
    };
    let at = |t: f64| {
        let (mut z, v, acc) = ship(t);
        let mut vz = v;
        if t > tau {
            z += ship(tau).1 * (t - tau);
            vz = ship(tau).1;
        }
        let acc = if t > tau { 0.0 } else { acc };
        Inputs {
            position: Vector3::new(0.0, 0.0, 3000.0 + z),
            velocity: Vector3::new(0.0, 0.0, vz),
            acceleration: Vector3::new(0.0, 0.0, acc),
            ..Default::default()
        }
    };
    let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * h;
        sim.set_inputs(at(t));
        sim.step(h).unwrap();
        let next = at(t + h);
        sim.set_inputs(next);
        let o = sim.outputs();
        out.push((t + h, o.top_tension, o.body_position.z - next.position.z));
    }
    out
}

/// First axial mode. A bar of axial stiffness EA and density mu, fixed at the top and
/// carrying a mass M at its end: u'' = (EA / mu) u_ss, with EA u_s(L) = -M u_tt(L), gives
/// beta tan(beta) = mu L / M and omega = beta sqrt(EA / mu) / L. A small smooth kick of the
/// airship (no drag, no damping) excites it; the period measured over ten cycles converges
/// with the segment count (the lumped masses' dispersion error falls as n^-2).
#[test]
fn first_axial_mode_converges_to_the_continuum() {
    for (name, body) in [("light tether", 18.0), ("heavy tether", 0.6)] {
        let base = Parameters {
            body_mass: body,
            axial_damping: 0.0,
            tolerance: 1e-9,
            ..vacuum_elastic()
        };
        let r = base.linear_density * base.length / body;
        let beta = first_root(r);
        let omega = beta * (base.axial_stiffness / base.linear_density).sqrt() / base.length;
        let t_exact = 2.0 * std::f64::consts::PI / omega;
        let h = t_exact / 200.0;
        let mut errors = Vec::new();
        for n in [10, 20, 40] {
            let p = Parameters {
                segments: n,
                ..base
            };
            let run = kicked(p, 1e-3, t_exact, h, 200 * 12);
            let err = period(&run[400..]) / t_exact - 1.0;
            println!(
                "{name} (mu L / M = {r:.3}, beta = {beta:.6}): n = {n}: period error {err:+.2e}"
            );
            errors.push(err.abs());
        }
        // n^-2: each doubling divides the error by about 4 (measured 4.0 and 4.0 light,
        // 4.3 and 5.3 heavy, where the measurement's own 1e-5 floor begins to show).
        assert!(errors[2] < 1e-4, "{name}: {errors:?}");
        assert!(
            errors[1] < errors[0] / 3.0 && errors[2] < errors[1] / 3.0,
            "{name}: not n^-2 {errors:?}"
        );
    }
}

/// The hover scene's circle (radius 5 m, period 40 s, x-z plane at 3000 m) at time t.
fn circle(t: f64) -> Inputs {
    let w = 2.0 * std::f64::consts::PI / 40.0;
    let (c, s) = ((w * t).cos(), (w * t).sin());
    Inputs {
        position: Vector3::new(5.0 * c, 0.0, 3000.0 + 5.0 * s),
        velocity: Vector3::new(-5.0 * w * s, 0.0, 5.0 * w * c),
        acceleration: Vector3::new(-5.0 * w * w * c, 0.0, -5.0 * w * w * s),
        ..Default::default()
    }
}

fn hover(p: Parameters, seconds: f64, h: f64) -> Vec<Vector3<f64>> {
    let mut sim = Simulation::new(p, circle(0.0), 0.0).unwrap();
    let mut out = Vec::new();
    let steps = (seconds / h).round() as usize;
    for k in 0..steps {
        sim.set_inputs(circle(k as f64 * h));
        sim.step(h).unwrap();
        sim.set_inputs(circle((k + 1) as f64 * h));
        out.push(sim.outputs().body_position);
    }
    out
}

/// EA -> infinity: with EA = 1e10 N the static stretch is 1e-5 m and the axial modes are at
/// 1e5 rad/s and more, far above the hover's motion; the elastic level must follow the rigid
/// chain on the paper's hover (ISA, drag, 20 segments, 60 s) within 1 mm. (Both converged:
/// at tolerance 1e-9 they stay 1.1e-5 m apart, the stretch; the elastic level at 1e-8 is
/// within 1.4e-5 m, at 1e-7 within 8e-4 m.)
#[test]
fn stiff_elastic_tether_follows_the_rigid_chain() {
    let rigid = Parameters {
        segments: 20,
        planar: true,
        ..Parameters::default()
    };
    let stiff = Parameters {
        level: TetherLevel::Elastic,
        axial_stiffness: 1e10,
        method: SolverMethod::Implicit,
        tolerance: 1e-8,
        ..rigid
    };
    let a = hover(rigid, 60.0, 0.1);
    let b = hover(stiff, 60.0, 0.1);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    println!("EA = 1e10: body within {worst:.2e} m of the rigid chain over 60 s");
    assert!(worst < 1e-3, "{worst}");
}

/// Tension only: an airship that accelerates downward at 2 g for 0.5 s and then brakes at 2 g
/// outruns the free-falling tether, which goes slack (the rigid chain pushes instead), then
/// snaps taut. The elastic level never reports a negative tension.
#[test]
fn slack_and_snap_never_push() {
    for level in [TetherLevel::Rigid, TetherLevel::Elastic] {
        let p = Parameters {
            level,
            segments: 20,
            init_mode: InitMode::Equilibrium,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
        let mut ship = (Vector3::new(0.0, 0.0, 3000.0), Vector3::<f64>::zeros());
        let (mut least, mut most, mut slack) = (f64::INFINITY, 0.0f64, 0u32);
        let h = 0.01;
        for k in 0..300 {
            let t = k as f64 * h;
            let a = if t < 0.5 {
                -2.0 * G
            } else if t < 1.0 {
                2.0 * G
            } else {
                0.0
            };
            let a = Vector3::new(0.0, 0.0, a);
            sim.set_inputs(Inputs {
                position: ship.0,
                velocity: ship.1,
                acceleration: a,
                ..Default::default()
            });
            sim.step(h).unwrap();
            ship.0 += ship.1 * h + a * (0.5 * h * h);
            ship.1 += a * h;
            let o = sim.outputs();
            least = least.min(o.min_tension);
            most = most.max(o.max_tension);
            slack = slack.max(o.slack_segments);
        }
        println!(
            "{level:?}: min tension {least:.3} N, max tension {most:.1} N, up to {slack} slack segments"
        );
        match level {
            TetherLevel::Rigid => assert!(least < 0.0, "the rigid chain pushes"),
            _ => {
                assert!(least >= 0.0);
                assert!(slack >= 10, "most segments go slack: {slack}");
                assert!(most > 2.0 * 176.5, "the snap loads the line: {most}");
            }
        }
    }
}

/// The elastic equations with their dissipated energy as one more state: y = (r, v, W), W'
/// = damping power + power the attachment puts in, so E(t) - E(0) = W_in - W_damp exactly.
struct EnergySystem {
    chain: ElasticChain<3>,
    acc: Vec<f64>,
    /// Attachment acceleration as a function of time, m/s^2 (vertical).
    a0: fn(f64) -> f64,
}

impl EnergySystem {
    fn attachment(&self, t: f64) -> Attachment<3> {
        // The attachment starts at rest at 3000 m; a0 is piecewise constant with breaks at
        // 0.5 s and 1.0 s, integrated exactly.
        let (mut z, mut v) = (3000.0, 0.0);
        for (t0, t1) in [(0.0, 0.5), (0.5, 1.0), (1.0, f64::INFINITY)] {
            if t <= t0 {
                break;
            }
            let dt = t.min(t1) - t0;
            let a = (self.a0)(t0 + 1e-12);
            z += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
        }
        Attachment {
            position: SVector::<f64, 3>::new(0.0, 0.0, z),
            velocity: SVector::<f64, 3>::new(0.0, 0.0, v),
            acceleration: SVector::<f64, 3>::new(0.0, 0.0, (self.a0)(t)),
        }
    }
}

impl System for EnergySystem {
    fn dim(&self) -> usize {
        6 * self.chain.links() + 2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let m = 3 * self.chain.links();
        let att = self.attachment(t);
        let (pos, vel) = (&y[..m], &y[m..2 * m]);
        self.chain
            .evaluate(&att, &SVector::zeros(), pos, vel, &mut self.acc);
        dy[..m].copy_from_slice(vel);
        dy[m..2 * m].copy_from_slice(&self.acc);
        dy[2 * m] = self.chain.damping_power(&att, vel);
        // Power into the tether at the attachment: the attachment pulls segment 1 with
        // -T_1 e_1 (the tether pulls it with T_1 e_1) at velocity v_0.
        let d = SVector::<f64, 3>::from_column_slice(&pos[..3]) - att.position;
        let pull = d.normalize() * self.chain.tensions()[0];
        dy[2 * m + 1] = -pull.dot(&att.velocity);
    }
    fn scale(&self, s: &mut [f64]) {
        s.iter_mut().for_each(|x| *x = 1.0);
    }
}

/// Energy. With drag off and BA > 0 the free nodes' kinetic and potential energy plus the
/// segments' elastic energy change by the work the attachment does on segment 1 less the
/// work of the dampers (which never push, so it only dissipates): checked to 1e-6 of the
/// dissipated work through slack and snap episodes (the airship falls at 1.5 g for 0.5 s,
/// brakes at 1.5 g, then holds), integrated with Dormand-Prince at tolerance 1e-12.
#[test]
fn energy_lost_equals_damping_work() {
    let p = Parameters {
        segments: 12,
        ..vacuum_elastic()
    };
    let mut chain = ElasticChain::<3>::new(
        p.chain_properties(),
        Elasticity {
            stiffness: p.axial_stiffness,
            damping: p.axial_damping,
        },
        vec![p.length / 12.0; 12],
    );
    // The static stretched shape from the simulation's own initialization.
    let sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let nodes = sim.node_positions();
    let mut y = vec![0.0; 6 * 12 + 2];
    for (k, r) in nodes.iter().enumerate() {
        y[3 * k..3 * k + 3].copy_from_slice(r.as_slice());
    }
    chain.set_top(p.length / 12.0, 0.0, 0.0);
    let mut sys = EnergySystem {
        chain,
        acc: vec![0.0; 36],
        a0: |t| {
            if t < 0.5 {
                -1.5 * G
            } else if t < 1.0 {
                1.5 * G
            } else {
                0.0
            }
        },
    };
    let energy = |sys: &EnergySystem, t: f64, y: &[f64]| {
        let att = sys.attachment(t);
        sys.chain.energy(&att.position, &y[..36], &y[36..72])
    };
    let e0 = energy(&sys, 0.0, &y);
    let mut dopri = Dopri5::new();
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    let mut damped: f64 = 0.0;
    for stop in [0.5, 1.0, 1.5, 2.0, 3.0] {
        dopri.integrate(&mut sys, t, stop, &mut y, 1e-12).unwrap();
        t = stop;
        let change = energy(&sys, t, &y) - e0;
        let balance = y[73] - y[72];
        damped = y[72];
        worst = worst.max((change - balance).abs());
        println!(
            "t = {t:.1} s: energy change {change:.6} J, attachment work - damping work {balance:.6} J (damping {:.6} J)",
            y[72]
        );
    }
    println!("energy balance: worst imbalance {worst:.2e} J of {damped:.3} J dissipated");
    assert!(damped > 1.0, "the dampers worked: {damped}");
    assert!(worst < 1e-6 * damped, "imbalance {worst:e} J of {damped} J");
}

/// The tunable damping takes effect at once and the explicit integrator stays available.
#[test]
fn explicit_and_implicit_agree_on_a_swinging_elastic_tether() {
    let mut ends = Vec::new();
    for method in [SolverMethod::Explicit, SolverMethod::Implicit] {
        let p = Parameters {
            level: TetherLevel::Elastic,
            segments: 10,
            atmosphere: AtmosphereKind::Constant,
            tolerance: 1e-8,
            method,
            ..Parameters::default()
        };
        let mut sim = Simulation::new(p, circle(0.0), 0.0).unwrap();
        for k in 0..50 {
            sim.set_inputs(Inputs {
                wind: Vector3::new(6.0, 0.0, 0.0),
                ..circle(k as f64 * 0.1)
            });
            sim.step(0.1).unwrap();
        }
        ends.push((sim.outputs().body_position, sim.stats().evaluations));
    }
    let gap = (ends[0].0 - ends[1].0).norm();
    println!(
        "explicit {} evaluations, implicit {}: bodies {gap:.2e} m apart",
        ends[0].1, ends[1].1
    );
    assert!(gap < 1e-5, "{gap}");
}

/// Payout at the elastic level. Paying out straight down at a constant speed v with the
/// airship still and no drag, every node moves at v: no node accelerates, the paid-out
/// material joins at zero strain rate (eps' = (e . w - l l0' / l0) / l0 = 0 when the first
/// segment lengthens at l0' (1 + eps)), and the momentum flux of the half-half rule meets the
/// material's speed-up, so the top tension is the airborne weight g (M + mu L(t)), as for the
/// rigid chain. The payout starts smoothly (a 5 s smoothstep to 1 m/s, so the body is not
/// snatched) and runs through three splits of the first segment; checked from 15 s on, where
/// the ramp's remaining bounce (2 % damping) is below 1e-4 of the weight.
#[test]
fn steady_payout_keeps_the_top_tension_at_the_airborne_weight() {
    let p = Parameters {
        segments: 20,
        length: 110.0,
        ..vacuum_elastic()
    };
    let mut sim = Simulation::new(p, at_rest(), 0.0).unwrap();
    let h = 0.05;
    let mut worst: f64 = 0.0;
    for k in 0..600 {
        let t = k as f64 * h;
        let x = (t / 5.0).min(1.0);
        let rate = x * x * (3.0 - 2.0 * x);
        sim.set_inputs(Inputs {
            winch_rate: rate,
            ..at_rest()
        });
        sim.step(h).unwrap();
        let o = sim.outputs();
        if t + h >= 15.0 {
            let weight = G * (p.body_mass + p.linear_density * o.length);
            worst = worst.max((o.top_tension - weight).abs() / weight);
        }
        assert!(o.min_tension >= 0.0);
    }
    let (splits, _) = sim.remesh();
    println!(
        "payout 1 m/s: top tension within {worst:.2e} of the airborne weight, {splits} splits, {} evaluations",
        sim.stats().evaluations
    );
    assert!(splits >= 3, "{splits}");
    assert!(worst < 1e-4, "{worst:e}");
}
