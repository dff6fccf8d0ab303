//! Physics verification through the `Simulation` interface (parameters and inputs in, stepping,
//! outputs out): static hang, the pendulum period, planar versus spatial runs, payout at
//! constant speed, constraint drift over a long run, and outputs read right after a step.
//!
//! Run with `cargo test --release --test simulation_checks -- --nocapture` to see the measured
//! errors.

use nalgebra::{Rotation3, Vector3};
use tether::params::{InitMode, Parameters};
use tether::simulation::{Inputs, Outputs, Simulation};

const G: f64 = 9.80665;

/// Attachment motion integrated exactly under piecewise-constant acceleration, so that the
/// inputs at each communication point are those the previous step's constant-acceleration
/// motion arrived at (position and velocity continuous, acceleration stepping).
#[derive(Clone, Copy, Debug)]
struct Airship {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    wind: Vector3<f64>,
    winch_rate: f64,
}

impl Airship {
    fn inputs(&self) -> Inputs {
        Inputs {
            position: self.position,
            velocity: self.velocity,
            acceleration: self.acceleration,
            wind: self.wind,
            winch_rate: self.winch_rate,
        }
    }
    /// Moves on by `h` seconds at the current acceleration.
    fn advance(&mut self, h: f64) {
        self.position += self.velocity * h + self.acceleration * (0.5 * h * h);
        self.velocity += self.acceleration * h;
    }
}

/// Steps `sim` by `h` from the airship state `ship` (sets the inputs first), then advances the
/// airship and sets the inputs of the new time, so outputs are read at consistent inputs.
fn step(sim: &mut Simulation, ship: &mut Airship, h: f64) {
    sim.set_inputs(ship.inputs());
    sim.step(h).expect("step succeeds");
    ship.advance(h);
    sim.set_inputs(ship.inputs());
}

/// The seed paper's tether and body without any air load.
fn vacuum() -> Parameters {
    Parameters {
        cd_normal: 0.0,
        cd_tangential: 0.0,
        body_cd_area: 0.0,
        ..Parameters::default()
    }
}

/// Total mass g (M + mu L) hanging from the attachment, N.
fn weight(p: &Parameters, length: f64) -> f64 {
    p.gravity * (p.body_mass + p.linear_density * length)
}

// ---------------------------------------------------------------------------------------------
// Static hang
// ---------------------------------------------------------------------------------------------

/// Through `Simulation`: a hanging tether at rest reports top force = total weight, before and after stepping.
#[test]
fn simulation_static_hang_top_force_equals_total_weight() {
    let mut worst: f64 = 0.0;
    for planar in [false, true] {
        for init_mode in [InitMode::Hanging, InitMode::Equilibrium] {
            // Default scene (drag on, ISA density) but with 20 segments to keep it quick.
            let params = Parameters {
                segments: 20,
                planar,
                init_mode,
                ..Parameters::default()
            };
            // The planar model lives in the x-z plane (y = 0).
            let y = if planar { 0.0 } else { -4.0 };
            let mut ship = Airship {
                position: Vector3::new(10.0, y, 1500.0),
                velocity: Vector3::zeros(),
                acceleration: Vector3::zeros(),
                wind: Vector3::zeros(),
                winch_rate: 0.0,
            };
            let mut sim = Simulation::new(params, ship.inputs(), 0.0).expect("simulation");
            let w = weight(&params, params.length);
            let expected = Vector3::new(0.0, 0.0, -w);
            for k in 0..=10 {
                if k > 0 {
                    step(&mut sim, &mut ship, 1.0);
                }
                let o = sim.outputs();
                let err = (o.top_force - expected).norm() / w;
                // Sums over 21 node masses: a few ulps relative.
                assert!(
                    err < 1e-12,
                    "planar {planar}, {init_mode:?}, t = {}: top force {:?} vs {expected:?}",
                    sim.time(),
                    o.top_force
                );
                assert!((o.top_tension - w).abs() < 1e-12 * w);
                let drop = ship.position - Vector3::new(0.0, 0.0, params.length);
                assert!(
                    (o.body_position - drop).norm() < 1e-9,
                    "the body moved: {:?}",
                    o.body_position
                );
                worst = worst.max(err);
            }
        }
    }
    println!("simulation static hang: top force rel err {worst:.2e}");
}

// ---------------------------------------------------------------------------------------------
// Pendulum through Simulation
// ---------------------------------------------------------------------------------------------

/// One massless link with an end mass, swung by an impulsive airship velocity: period 2 pi sqrt(l/g).
#[test]
fn simulation_single_link_pendulum_period_is_two_pi_sqrt_l_over_g() {
    let l = 2.0;
    let theta0: f64 = 1e-3;
    let params = Parameters {
        segments: 1,
        length: l,
        linear_density: 0.0,
        body_mass: 3.0,
        planar: true,
        init_mode: InitMode::Hanging,
        tolerance: 1e-12,
        ..vacuum()
    };
    // Hanging at rest, then the airship jumps to the horizontal speed V: the projection (the
    // rigid chain's impulsive response) leaves the body at rest, so in the airship's inertial
    // frame it swings with amplitude theta0, 1/2 V^2 = g l (1 - cos theta0).
    let speed = 2.0 * (G * l).sqrt() * (0.5 * theta0).sin();
    let start = Airship {
        position: Vector3::new(0.0, 0.0, 100.0),
        velocity: Vector3::zeros(),
        acceleration: Vector3::zeros(),
        wind: Vector3::zeros(),
        winch_rate: 0.0,
    };
    let sim = Simulation::new(params, start.inputs(), 0.0).expect("simulation");
    let ship = |t: f64| Airship {
        position: start.position + Vector3::new(speed * t, 0.0, 0.0),
        velocity: Vector3::new(speed, 0.0, 0.0),
        ..start
    };
    let advance = |s: &Simulation, tau: f64| {
        let mut s = s.clone();
        s.set_inputs(ship(s.time()).inputs());
        s.step(tau).expect("step succeeds");
        s.set_inputs(ship(s.time()).inputs());
        s
    };
    // Horizontal offset of the body from the attachment; zero at t = 0, T/2, T, ...
    let offset = |s: &Simulation| {
        let mut s = s.clone();
        s.outputs().body_position.x - ship(s.time()).position.x
    };
    let t0 = 2.0 * std::f64::consts::PI * (l / G).sqrt();
    let dt = t0 / 16.0;
    let mut sim = advance(&sim, dt);
    let mut f_a = offset(&sim);
    let mut crossings = Vec::new();
    while crossings.len() < 7 {
        assert!(sim.time() < 10.0 * t0, "no swing found");
        let next = advance(&sim, dt);
        let f_b = offset(&next);
        if f_a.signum() != f_b.signum() {
            // Regula falsi (Illinois) on the step length from the start of the bracket.
            let (mut lo, mut hi, mut f_lo, mut f_hi) = (0.0, dt, f_a, f_b);
            for _ in 0..60 {
                let mut tau = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
                if !(tau > lo && tau < hi) {
                    tau = 0.5 * (lo + hi);
                }
                let f = offset(&advance(&sim, tau));
                if f.signum() == f_lo.signum() {
                    (lo, f_lo) = (tau, f);
                    f_hi *= 0.5;
                } else {
                    (hi, f_hi) = (tau, f);
                    f_lo *= 0.5;
                }
                if f == 0.0 || hi - lo <= 1e-14 * dt {
                    break;
                }
            }
            crossings.push(sim.time() + 0.5 * (lo + hi));
        }
        sim = next;
        f_a = f_b;
    }
    let period =
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let rel = period / t0 - 1.0;
    // Finite amplitude adds theta0^2/16 = 6.25e-8 (next term ~4e-15); the rest is the
    // integration error of the crossing times at tolerance 1e-12, far below 1e-10.
    let corrected = rel - theta0 * theta0 / 16.0;
    println!(
        "simulation pendulum: T/T0 - 1 = {rel:.3e}, after theta0^2/16 correction {corrected:.2e}"
    );
    assert!(rel.abs() < 1e-7, "period {period} vs {t0}");
    assert!(
        corrected.abs() < 1e-10,
        "period {period} vs {t0}: {corrected:e} off"
    );
}

// ---------------------------------------------------------------------------------------------
// Planar versus spatial
// ---------------------------------------------------------------------------------------------

/// Runs the default scene (20 segments, drag, ISA) for `duration` s along a maneuvering
/// trajectory in the vertical plane of azimuth `azimuth` (rad), with a wind in that plane;
/// returns the outputs at every 0.25 s.
fn planar_scene(planar: bool, azimuth: f64, tolerance: f64, duration: f64) -> Vec<Outputs> {
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), azimuth);
    let params = Parameters {
        segments: 20,
        length: 110.0,
        planar,
        tolerance,
        ..Parameters::default()
    };
    let mut ship = Airship {
        position: Vector3::new(0.0, 0.0, 1000.0),
        velocity: rot * Vector3::new(15.0, 0.0, 0.0),
        acceleration: Vector3::zeros(),
        wind: rot * Vector3::new(-5.0, 0.0, 0.0),
        winch_rate: 0.0,
    };
    let mut sim = Simulation::new(params, ship.inputs(), 0.0).expect("simulation");
    let h = 0.25;
    let mut out = Vec::new();
    for k in 0..(duration / h) as usize {
        let t = k as f64 * h;
        // Surge and climb manoeuvres, piecewise constant over each step.
        ship.acceleration = rot * Vector3::new(0.8 * (0.3 * t).sin(), 0.0, 0.3 * (0.5 * t).cos());
        step(&mut sim, &mut ship, h);
        out.push(sim.outputs());
    }
    out
}

/// Planar inputs to the spatial model reproduce the planar model (in the x-z plane and in a rotated vertical plane).
#[test]
fn spatial_model_reproduces_planar_model_on_planar_inputs() {
    let tol = 1e-9;
    let duration = 20.0;
    let planar = planar_scene(true, 0.0, tol, duration);
    for azimuth in [0.0, 0.6] {
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), azimuth);
        let spatial = planar_scene(false, azimuth, tol, duration);
        let (mut d_pos, mut d_vel, mut d_force, mut off_plane): (f64, f64, f64, f64) =
            (0.0, 0.0, 0.0, 0.0);
        let normal = rot * Vector3::y();
        for (p, s) in planar.iter().zip(&spatial) {
            d_pos = d_pos.max((rot * p.body_position - s.body_position).norm());
            d_vel = d_vel.max((rot * p.body_velocity - s.body_velocity).norm());
            d_force = d_force.max((rot * p.top_force - s.top_force).norm() / p.top_tension);
            off_plane = off_plane.max(
                s.body_position.dot(&normal).abs() + s.top_force.dot(&normal).abs() / p.top_tension,
            );
        }
        println!(
            "planar vs spatial, azimuth {azimuth}: body position {d_pos:.2e} m, velocity {d_vel:.2e} m/s, \
             top force {d_force:.2e} rel, out of plane {off_plane:.2e}"
        );
        // The two runs integrate the same equations with different step sequences (the error
        // norm sees rotated components), so they differ by the global integration error:
        // with the local error held below tol * scale (110 m, 33 m/s) per step and ~1e3 steps,
        // at most ~1e3 tol * scale. Forces are differentiated quantities; relative 1e-5.
        assert!(
            d_pos < 1e3 * tol * 110.0,
            "azimuth {azimuth}: body positions differ by {d_pos:e} m"
        );
        assert!(
            d_vel < 1e3 * tol * 33.0,
            "azimuth {azimuth}: body velocities differ by {d_vel:e} m/s"
        );
        assert!(
            d_force < 1e-5,
            "azimuth {azimuth}: top forces differ by {d_force:e}"
        );
        // Symmetry keeps the spatial motion in the plane; only rounding of the rotated
        // coordinates (~1e3 m * eps) can leave it.
        assert!(
            off_plane < 1e-10,
            "azimuth {azimuth}: motion leaves the plane by {off_plane:e}"
        );
        // The scene is not trivial: the body moves far and the top force varies.
        let travel = (planar[planar.len() - 1].body_position - planar[0].body_position).norm();
        assert!(travel > 100.0, "the body barely moved ({travel} m)");
    }
}

// ---------------------------------------------------------------------------------------------
// Payout at constant speed
// ---------------------------------------------------------------------------------------------

/// Paying out straight down at constant speed, no drag, airship still: top tension = g (M + mu L(t)).
#[test]
fn payout_at_constant_speed_keeps_top_tension_at_airborne_weight() {
    for planar in [false, true] {
        let params = Parameters {
            segments: 10,
            length: 55.0,
            planar,
            init_mode: InitMode::Hanging,
            tolerance: 1e-9,
            ..vacuum()
        };
        let rate = 2.0;
        let mut ship = Airship {
            position: Vector3::new(0.0, 0.0, 800.0),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            wind: Vector3::zeros(),
            winch_rate: rate,
        };
        let mut sim = Simulation::new(params, ship.inputs(), 0.0).expect("simulation");
        let mut worst: f64 = 0.0;
        for k in 1..=60 {
            step(&mut sim, &mut ship, 0.5);
            let o = sim.outputs();
            let length = params.length + rate * 0.5 * k as f64;
            // The deployed length grows linearly: exact up to rounding of the event times.
            assert!(
                (o.length - length).abs() < 1e-9 * length,
                "length {} vs {length}",
                o.length
            );
            let w = weight(&params, o.length);
            let err = (o.top_force - Vector3::new(0.0, 0.0, -w)).norm() / w;
            // Every node moves down at the payout speed with no acceleration (the material
            // leaves the winch at that speed, so no thrust), so the link tensions are static
            // sums of weights: round-off only.
            assert!(
                err < 1e-10,
                "planar {planar}, t = {}: top force {:?} vs weight {w}",
                sim.time(),
                o.top_force
            );
            let v = o.body_velocity + Vector3::new(0.0, 0.0, rate);
            assert!(v.norm() < 1e-9, "body velocity {:?}", o.body_velocity);
            worst = worst.max(err);
        }
        let (events, jump) = sim.remesh();
        println!(
            "payout, planar {planar}: top force rel err {worst:.2e} over 30 s, {events} re-meshings, \
             largest tension jump {jump:.1e}"
        );
        assert!(events >= 5, "the payout never re-meshed ({events} events)");
    }
}

// ---------------------------------------------------------------------------------------------
// Constraint drift
// ---------------------------------------------------------------------------------------------

/// A long maneuvering flight keeps the link lengths at round-off level (projection after every step).
#[test]
fn long_run_keeps_link_lengths_at_round_off() {
    let params = Parameters {
        segments: 10,
        ..Parameters::default()
    };
    let mut ship = Airship {
        position: Vector3::new(0.0, 0.0, 1000.0),
        velocity: Vector3::new(20.0, 0.0, 0.0),
        acceleration: Vector3::zeros(),
        wind: Vector3::new(3.0, -2.0, 0.0),
        winch_rate: 0.0,
    };
    let mut sim = Simulation::new(params, ship.inputs(), 0.0).expect("simulation");
    let h = 0.2;
    let (mut worst, mut largest_r): (f64, f64) = (0.0, 0.0);
    for k in 0..2000 {
        let t = k as f64 * h;
        // Coordinated turns alternating direction every 100 s, with a slow climb and descent.
        let turn = if ((t / 100.0) as usize).is_multiple_of(2) {
            0.05
        } else {
            -0.05
        };
        ship.acceleration = Vector3::z() * turn;
        ship.acceleration = ship.acceleration.cross(&ship.velocity)
            + Vector3::new(0.0, 0.0, 0.2 * (0.05 * t).sin());
        step(&mut sim, &mut ship, h);
        worst = worst.max(sim.length_error());
        largest_r = sim
            .node_positions()
            .iter()
            .fold(largest_r, |a, r| a.max(r.amax()));
    }
    let l = params.length / params.segments as f64;
    // The projection solves the lengths to 1e-15 relative, then the node coordinates are
    // rounded: |r| eps / l per coordinate, with |r| up to a few km here.
    let bound = 16.0 * largest_r * f64::EPSILON / l;
    println!(
        "constraint drift over {} s: max relative length error {worst:.2e} (bound {bound:.1e}, \
         coordinates up to {largest_r:.0} m), {:?}",
        sim.time(),
        sim.stats()
    );
    assert!(sim.time() > 399.0);
    assert!(worst < bound, "link lengths drifted by {worst:e} relative");
}

// ---------------------------------------------------------------------------------------------
// Outputs right after a step
// ---------------------------------------------------------------------------------------------

/// Outputs read right after a step, before new inputs arrive, are those of the attachment moved on by that step.
#[test]
fn outputs_after_step_use_the_attachment_advanced_over_the_step() {
    let params = Parameters {
        segments: 20,
        length: 110.0,
        ..Parameters::default()
    };
    let mut ship = Airship {
        position: Vector3::new(0.0, 0.0, 1000.0),
        velocity: Vector3::new(20.0, 0.0, 0.0),
        acceleration: Vector3::new(0.5, 0.2, -0.1),
        wind: Vector3::new(-3.0, 2.0, 0.0),
        winch_rate: 0.0,
    };
    let mut sim = Simulation::new(params, ship.inputs(), 0.0).expect("simulation");
    let (mut d_pos, mut d_force): (f64, f64) = (0.0, 0.0);
    for _ in 0..10 {
        sim.set_inputs(ship.inputs());
        sim.step(0.5).expect("step succeeds");
        ship.advance(0.5);
        // As a co-simulation master does: read the outputs before setting the next inputs.
        let before = sim.outputs();
        let mut fresh = sim.clone();
        fresh.set_inputs(ship.inputs());
        let after = fresh.outputs();
        d_pos = d_pos.max((before.body_position - after.body_position).norm());
        d_force = d_force.max((before.top_force - after.top_force).norm() / after.top_tension);
    }
    println!(
        "outputs after a step vs at advanced inputs: body {d_pos:.1e} m, top force {d_force:.1e} rel"
    );
    // Both sides extrapolate the attachment with constant acceleration over the step; they
    // differ only by the rounding of that extrapolation (~1e3 m * eps), which the projection
    // passes on to the nodes and the tension solve amplifies by ~1e3 at most.
    assert!(
        d_pos < 1e-9,
        "body position depends on whether the inputs were refreshed: {d_pos:e} m"
    );
    assert!(
        d_force < 1e-9,
        "top force depends on whether the inputs were refreshed: {d_force:e}"
    );
}
