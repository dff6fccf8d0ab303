"""Co-simulation capabilities through the packaged FMU: variable step sizes, discarded steps and
rollback, input derivatives, output derivatives, directional derivatives, serialized FMU
states, and many instances stepped from many threads."""

import threading
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tether_fmu import OUTPUTS, circle

G = 9.80665
MU = 0.03 / 5.5
NO_DRAG = {"tether.cd_normal": 0.0, "tether.cd_tangential": 0.0, "body.cd_area": 0.0}
SMALL = {"tether.segments": 10, "tether.length": 100.0}


def cs_flags(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root.find("CoSimulation").attrib


def test_capability_flags_are_declared(fmu_path):
    # Each flag below is exercised by a test in this file.
    f = cs_flags(fmu_path)
    for flag in ("canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate",
                 "canSerializeFMUstate", "canInterpolateInputs", "providesDirectionalDerivative"):
        assert f[flag] == "true", flag
    assert int(f["maxOutputDerivativeOrder"]) >= 1


def swing(make, steps, tolerance=1e-10):
    """A transient under a constant airship velocity (hanging start, the airship moving at
    3 m/s in a 4 m/s cross wind), stepped with the given communication steps and inputs set
    only once: inputs the master does not set again follow the step's motion."""
    t = make()
    t.initialize(parameters=dict(SMALL, **{"init.mode": 2, "solver.tolerance": tolerance}),
                 inputs={"airship.z": 1000.0, "airship.vx": 3.0, "wind.vy": 4.0})
    for h in steps:
        t.step(h)
    return t.get(*OUTPUTS), t


def test_steps_from_a_microsecond_to_100_seconds_give_one_trajectory(make):
    # With inputs that the step's own motion reproduces exactly (constant velocity), the
    # trajectory does not depend on the communication steps, only on the integration
    # tolerance: 1e-10 relative to the 100 m tether per internal step, i.e. micrometres after
    # 100 s. The comparison allows 1e-5 m and 1e-4 N.
    one, _ = swing(make, [100.0])
    rng = np.random.default_rng(7)
    mixed = list(1e-6 * np.ones(10))
    while sum(mixed) < 100.0 - 1e-9:
        mixed.append(min(float(rng.choice([1e-3, 0.01, 0.37, 2.0, 10.0])), 100.0 - sum(mixed)))
    many, t = swing(make, mixed)
    assert abs(t.time - 100.0) < 1e-9
    fine, _ = swing(make, [0.05] * 2000)
    for other in (many, fine):
        assert np.allclose(other[:6], one[:6], rtol=0, atol=1e-5)
        assert np.allclose(other[6:10], one[6:10], rtol=0, atol=1e-4)


def test_discarded_step_reports_last_successful_time_and_rolls_back(make):
    t = make()
    t.initialize(parameters={"solver.max_steps": 20}, inputs=circle(0.0))
    state = t.fmu.getFMUstate()
    before = t.get(*OUTPUTS)
    n = len(t.log)
    with pytest.raises(FMICallException) as e:
        t.fmu.doStep(0.0, 10.0)
    assert e.value.status == 2  # fmi2Discard
    # Issue 10: a failed step keeps the last good state, the communication point's: the
    # last successful time is the step's start and the outputs are those before it.
    assert t.last_successful_time() == 0.0
    assert np.array_equal(t.get(*OUTPUTS), before)
    assert any(s == 2 and "solver.max_steps" in m and "keeps its state" in m
               for s, _, m in t.log_since(n))
    # The status functions answer in the StepFailed state.
    assert t.fmu.getBooleanStatus(3) == 0  # fmi2Terminated: false
    # Roll back and retry with a larger budget: the same state as before the failed step.
    t.fmu.setFMUstate(state)
    assert np.array_equal(t.get(*OUTPUTS), before)
    t.set(solver__max_steps=1_000_000)
    t.fmu.doStep(0.0, 10.0)
    assert t.last_successful_time() == 10.0


def test_reset_returns_to_defaults(make):
    t = make()
    t.initialize(parameters={"tether.segments": 7, "body.mass": 3.0}, inputs={"airship.z": 100.0})
    t.step(0.5)
    t.fmu.reset()
    t.fmu.setupExperiment(startTime=0.0)
    t.fmu.enterInitializationMode()
    assert t.get_integer("tether.segments")[0] == 100
    assert t.get("body.mass")[0] == 18.0
    assert t.get("airship.z")[0] == 0.0
    t.fmu.exitInitializationMode()


def run_circle(make, h, stop, derivatives):
    """The hover scene's motion with communication step h, with or without jerk and snap."""
    t = make()
    t.initialize(parameters={"tether.segments": 20, "solver.tolerance": 1e-10}, inputs=circle(0.0))
    w = 2 * np.pi / 40.0
    while t.time < stop - 1e-9:
        if derivatives:
            c, s = np.cos(w * t.time), np.sin(w * t.time)
            vrs = [t.vr("airship.ax"), t.vr("airship.az")] * 2
            jerk = [5 * w ** 3 * s, -5 * w ** 3 * c]
            snap = [5 * w ** 4 * c, 5 * w ** 4 * s]
            t.fmu.setRealInputDerivatives(vrs, [1, 1, 2, 2], jerk + snap)
        t.step(h)
        t.set_values(circle(t.time))
    return t.get(*OUTPUTS)


def test_input_derivatives_make_the_motion_inside_a_step_exact(make):
    # Without derivatives the attachment follows p + v tau + a tau^2/2 inside a step, which
    # leaves the circle by R w^3 tau^3 / 6 (4e-4 m at tau = 0.5 s) and kinks the velocity at
    # every communication point; with jerk and snap the polynomial is exact to R w^5 tau^5/120
    # (3e-8 m). After 20 s at h = 0.5 s, the derivative run must be much closer to a fine-step
    # reference than the plain one.
    ref = run_circle(make, 0.01, 20.0, derivatives=True)
    plain = run_circle(make, 0.5, 20.0, derivatives=False)
    smooth = run_circle(make, 0.5, 20.0, derivatives=True)
    err_plain = np.abs(plain[6:9] - ref[6:9]).max()
    err_smooth = np.abs(smooth[6:9] - ref[6:9]).max()
    assert err_smooth < 0.1 * err_plain, (err_smooth, err_plain)
    assert np.abs(smooth[:3] - ref[:3]).max() < 1e-4


def test_input_derivatives_are_cleared_after_a_step(make):
    # They apply to the next step only: a second step without them equals a run that never
    # had them from that point (same state, same inputs).
    t = make()
    t.initialize(parameters=SMALL, inputs={"airship.z": 500.0})
    t.fmu.setRealInputDerivatives([t.vr("airship.ax")], [1], [0.5])
    t.step(0.2)
    state = t.fmu.getFMUstate()
    t.step(0.2)
    a = t.get(*OUTPUTS)
    t.fmu.setFMUstate(state)
    t.time = 0.2
    t.step(0.2)
    assert np.array_equal(a, t.get(*OUTPUTS))


def test_input_derivative_refusals(make):
    t = make()
    t.initialize(parameters=SMALL)
    for vrs, orders, values, what in (([t.vr("body.x")], [1], [1.0], "not an input"),
                                      ([t.vr("airship.ax")], [0], [1.0], "order 0"),
                                      ([t.vr("airship.ax")], [1], [float("nan")], "finite")):
        t2 = make()
        t2.initialize(parameters=SMALL)
        n = len(t2.log)
        with pytest.raises(FMICallException) as e:
            t2.fmu.setRealInputDerivatives(vrs, orders, values)
        assert e.value.status == 3
        assert any(s == 3 and what in m for s, _, m in t2.log_since(n)), t2.log_since(n)


def test_output_derivatives_match_the_trajectory(make):
    # d/dt of the outputs at t, against central differences of the outputs over +-1 ms taken
    # with FMU-state rollback (same inputs, constant within the steps). The difference error is
    # O(dt^2 x third derivative): the chain's fastest modes (about 30 rad/s for 20 links)
    # bound it to about 1e-3 relative; the body position rate is exactly its velocity.
    t = make()
    t.initialize(parameters={"tether.segments": 20, "solver.tolerance": 1e-12},
                 inputs=circle(0.0))
    for _ in range(100):
        t.step(0.05)
        t.set_values(circle(t.time))
    names = ["body.x", "body.z", "body.vx", "body.vz", "top.fx", "top.fz", "top.tension"]
    vrs = [t.vr(n) for n in names]
    rates = np.array(t.fmu.getRealOutputDerivatives(vrs, [1] * len(vrs)))
    vx, vz = t.get("body.vx", "body.vz")
    assert rates[0] == vx and rates[1] == vz
    state = t.fmu.getFMUstate()
    # Step forward twice by dt (the inputs, not set again, follow the step's motion) and use
    # the one-sided three-point rule.
    dt = 1e-3
    y0 = t.get(*names)
    t.step(dt)
    y1 = t.get(*names)
    t.step(dt)
    y2 = t.get(*names)
    t.fmu.setFMUstate(state)
    fd = (-3 * y0 + 4 * y1 - y2) / (2 * dt)
    scale = np.maximum(np.abs(rates), 1.0)
    assert np.all(np.abs(fd - rates) / scale < 2e-3), (fd, rates)


def test_output_derivative_refusals(make):
    t = make()
    t.initialize(parameters=SMALL)
    t.step(0.1)
    n = len(t.log)
    with pytest.raises(FMICallException):
        t.fmu.getRealOutputDerivatives([t.vr("top.fz")], [2])
    assert any("maxOutputDerivativeOrder" in m for _, _, m in t.log_since(n))


def test_apparent_mass_of_a_hanging_chain_is_exact(make):
    # A straight vertical rigid chain passes a vertical airship acceleration to all of its
    # mass at once (dFz/daz = -(M + mu L)), a horizontal one only to node 0's half segment
    # (dFx/dax = -mu l / 2): exact, so to round-off.
    t = make()
    t.initialize(parameters=dict(SMALL, **{"init.mode": 2}), inputs={"airship.z": 2000.0})
    t.step(0.1)
    unknown = [t.vr(n) for n in ("top.fx", "top.fz", "top.tension")]
    dz = t.fmu.getDirectionalDerivative(unknown, [t.vr("airship.az")], [1.0])
    dx = t.fmu.getDirectionalDerivative(unknown, [t.vr("airship.ax")], [1.0])
    m_total = 18.0 + MU * 100.0
    assert dz[1] == pytest.approx(-m_total, rel=1e-12)
    assert dz[2] == pytest.approx(m_total, rel=1e-12)
    assert dx[0] == pytest.approx(-MU * 10.0 / 2, rel=1e-12)


def test_directional_derivatives_match_finite_differences(make):
    # Mid-run on the hover scene (moving, drag on, curved chain): J v for random directions v
    # over all thirteen inputs, against central differences of the outputs with the inputs
    # moved by +-1e-5 v. The outputs are smooth in the inputs; the difference error is
    # O(1e-10 |d3F|) and round-off 1e-16 |F| / 1e-5: 1e-6 relative to the force is ample.
    t = make()
    t.initialize(parameters={"tether.segments": 30}, inputs=dict(circle(0.0), **{"wind.vx": 6.0}))
    for _ in range(50):
        t.step(0.1)
        t.set_values(dict(circle(t.time), **{"wind.vx": 6.0}))
    from tether_fmu import INPUTS
    knowns = [t.vr(n) for n in INPUTS]
    unknowns = [t.vr(n) for n in OUTPUTS]
    base = t.get(*INPUTS)
    rng = np.random.default_rng(3)
    for _ in range(4):
        v = rng.normal(size=len(INPUTS))
        jv = np.array(t.fmu.getDirectionalDerivative(unknowns, knowns, list(v)))
        eps = 1e-5
        t.fmu.setReal(knowns, list(base + eps * v))
        plus = t.get(*OUTPUTS)
        t.fmu.setReal(knowns, list(base - eps * v))
        minus = t.get(*OUTPUTS)
        t.fmu.setReal(knowns, list(base))
        fd = (plus - minus) / (2 * eps)
        assert np.allclose(jv, fd, rtol=1e-5, atol=1e-6 * 200), np.abs(jv - fd).max()


def test_directional_derivative_refusals(make):
    t = make()
    t.initialize(parameters=SMALL)
    n = len(t.log)
    with pytest.raises(FMICallException):
        t.fmu.getDirectionalDerivative([t.vr("top.fz")], [t.vr("body.mass")], [1.0])
    assert any("not an input" in m for _, _, m in t.log_since(n))


def test_serialized_state_round_trips_into_another_instance(make):
    a = make("a")
    a.initialize(parameters={"tether.segments": 30}, inputs=circle(0.0))
    for _ in range(20):
        a.step(0.1)
        a.set_values(circle(a.time))
    blob = a.fmu.serializeFMUstate(a.fmu.getFMUstate())
    b = make("b")
    b.initialize()
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    b.time = a.time
    for t in (a, b):
        for _ in range(20):
            t.step(0.1)
            t.set_values(circle(t.time))
    assert np.array_equal(a.get(*OUTPUTS), b.get(*OUTPUTS))


@pytest.mark.parametrize("damage", ["truncate", "flip", "extend", "foreign", "empty"])
def test_damaged_serialized_states_are_refused(make, damage):
    t = make()
    t.initialize(parameters=SMALL)
    blob = bytearray(t.fmu.serializeFMUstate(t.fmu.getFMUstate()))
    if damage == "truncate":
        blob = blob[: len(blob) // 2]
    elif damage == "flip":
        blob[len(blob) // 3] ^= 0x04
    elif damage == "extend":
        blob += b"\0"
    elif damage == "foreign":
        blob = bytearray(b"PK\x03\x04" + bytes(200))
    else:
        blob = bytearray()
    n = len(t.log)
    with pytest.raises(FMICallException) as e:
        t.fmu.deSerializeFMUstate(bytes(blob))
    assert e.value.status == 3
    assert any(s == 3 and "fmi2DeSerializeFMUstate" in m for s, _, m in t.log_since(n))


def test_many_instances_in_many_threads_match_sequential_runs(make):
    # FMPy's calls go through ctypes, which releases the GIL: eight instances of one loaded
    # library are stepped by eight threads at once, and must give bit-identical results to
    # the same eight stepped one after another.
    first = make("seq0")
    scenes = [dict(circle(0.0), **{"wind.vx": float(k)}) for k in range(8)]

    def run(t, k, out):
        t.initialize(parameters={"tether.segments": 10 + 5 * k}, inputs=scenes[k])
        for _ in range(150):
            t.step(0.05)
            t.set_values(dict(circle(t.time), **{"wind.vx": float(k)}))
        out[k] = t.get(*OUTPUTS)

    sequential, parallel = {}, {}
    seq = [first] + [make(f"seq{k}", unzip_dir=first.dir) for k in range(1, 8)]
    for k, t in enumerate(seq):
        run(t, k, sequential)
    par = [make(f"par{k}", unzip_dir=first.dir) for k in range(8)]
    threads = [threading.Thread(target=run, args=(t, k, parallel)) for k, t in enumerate(par)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for k in range(8):
        assert np.array_equal(sequential[k], parallel[k]), k


def test_zigzag_mode_does_not_grow_in_a_steady_wind(make):
    # Regression (found coupling with the airship FMU): Dormand-Prince amplifies an undamped
    # mode at omega h in (0.99, 3.3) (|R(1.4 i)| = 1.0017), and the chain's zig-zag mode
    # (about 70 rad/s at 100 segments) feels no drag, since drag sees midpoint velocities. With
    # one internal step per 0.02 s communication step it grew from 1e-9 N to 1.8 N of top
    # tension in 300 s. The step is now capped at 0.9 / omega_max: the ripple must stay at
    # round-off. 150 s at the default settings; last 50 s against the first 50 s.
    t = make()
    t.initialize(inputs={"airship.z": 3000.0, "wind.vx": 5.0})
    tension = []
    for _ in range(7500):
        t.step(0.02)
        tension.append(t.get("top.tension")[0])
    tension = np.array(tension)
    first, last = np.ptp(tension[:2500]), np.ptp(tension[-2500:])
    assert last < 1e-6 and last < 10 * max(first, 1e-9), (first, last)
