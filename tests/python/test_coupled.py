"""Tether.fmu coupled both ways with Airship.fmu (tests/airship/, built here from its C source
with build/airship_fmu.py): the coupling in build/coupled.py, checked against what the
physics says must come out, and run under three masters (FMPy with the algebraic loop
iterated, FMPy with libcosim's call sequence, libcosim itself).

First Airship.fmu alone (its conformance and its exact step response), then the coupled
scenes. Every tolerance says why it is what it is.
"""

import ctypes
import functools
import math
import os
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from tether_fmu import Tether
from tetherfmu import ROOT

sys.path.insert(0, os.path.join(ROOT, "build"))
from tether_fmu import coupling as coupled  # noqa: E402
from airship_fmu import build as build_airship  # noqa: E402

G = 9.80665
MASS = 2000.0                       # airship mass default, kg
WEIGHT = (18.0 + 0.03 / 5.5 * 550.0) * G  # the tether's default body + tether weight, N
NO_DRAG = {"tether.cd_normal": 0.0, "tether.cd_tangential": 0.0, "body.cd_area": 0.0}
FMI2_DISCARD = 2


@pytest.fixture(scope="session")
def airship_path(tmp_path_factory):
    """Airship.fmu freshly built from tests/airship/ (so the test sees the current source)."""
    return build_airship(str(tmp_path_factory.mktemp("airship") / "Airship.fmu"), quiet=True)


@pytest.fixture
def airship(airship_path):
    """Factory for Airship instances, freed at teardown whatever their state."""
    made = []

    def factory(name="airship", **kwargs):
        a = Tether(name, fmu_path=airship_path, **kwargs)
        made.append(a)
        return a

    yield factory
    for a in made:
        try:
            a.close(terminate=False)
        except Exception:  # noqa: BLE001 - teardown must free every instance
            pass


def scene(fmu_path, airship_path, **kwargs):
    return coupled.Scene(tether_fmu=fmu_path, airship_fmu=airship_path, **kwargs)


def run_alone(a, stop, h=0.02, inputs=None):
    """Steps an initialized airship to `stop`; returns time and the named outputs."""
    names = ["x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "work.tether",
             "work.control", "work.drag", "work.disturbance"]
    rows = [(0.0, *a.get(*names))]
    for _ in range(int(round(stop / h))):
        if inputs:
            a.set_values(inputs(a.time))
        a.step(h)
        rows.append((a.time, *a.get(*names)))
    r = np.array(rows)
    return {n: r[:, i] for i, n in enumerate(["time"] + names)}


def expect_error(fmu, call, *args):
    """call(*args) returns fmi2Error with one log line; returns the message."""
    before = len(fmu.log)
    with pytest.raises(FMICallException) as e:
        call(*args)
    assert e.value.status == 3
    lines = fmu.log_since(before)
    assert len(lines) == 1 and lines[0][0] == 3 and lines[0][1] == "logStatusError", lines
    return lines[0][2]


# --------------------------------------------------------------------------------------------
# Airship.fmu alone
# --------------------------------------------------------------------------------------------

def test_airship_fmu_validates_and_has_the_files(airship_path):
    assert validate_fmu(airship_path) == []
    with zipfile.ZipFile(airship_path) as z:
        assert sorted(z.namelist()) == ["binaries/linux64/airship.so", "modelDescription.xml"]
    md = read_model_description(airship_path)
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "airship"
    assert md.modelExchange is None


def test_airship_interface(airship_path):
    """The names, units and causalities the coupling relies on."""
    v = {s.name: s for s in read_model_description(airship_path).modelVariables}
    for n in coupled.AIRSHIP_FORCE + ["wind.vx", "wind.vy", "wind.vz"]:
        assert v[n].causality == "input" and v[n].start == "0"
    units = {"x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
             "ax": "m/s2", "ay": "m/s2", "az": "m/s2", "force.fx": "N", "mass": "kg",
             "control.omega": "rad/s", "work.tether": "J"}
    for n, u in units.items():
        assert v[n].unit == u, n
    for n in coupled.AIRSHIP_STATE:
        assert v[n].causality == "output"
    assert float(v["mass"].start) == MASS and float(v["station.z"].start) == 3000.0


def test_xml_and_c_table_agree(airship):
    """Every variable of modelDescription.xml answers at its value reference with its start
    value (parameters, inputs) or the initial state (outputs): the hand-written XML and the
    C table cannot drift apart. One past the last value reference is unknown."""
    a = airship()
    a.fmu.setupExperiment(startTime=0.0)
    a.fmu.enterInitializationMode()
    for name, v in a.vars.items():
        value = a.get(name)[0]
        if v.start is not None:
            assert value == float(v.start), name
    assert tuple(a.get("x", "y", "z")) == (0.0, 0.0, 3000.0)
    assert sorted(v.valueReference for v in a.vars.values()) == list(range(len(a.vars)))
    msg = expect_error(a, a.fmu.getReal, [len(a.vars)])
    assert "unknown value reference" in msg


def test_step_response_is_the_damped_oscillator(airship):
    """Alone, without hull drag, a constant disturbance F from rest: x(t) = F/k (1 - e^(-zeta w t)(cos wd t +
    zeta/sqrt(1 - zeta^2) sin wd t)), k = m w^2. RK4 at 5 ms on a 0.2 rad/s oscillator errs
    by ~(w dt)^4 ~ 1e-12 of the amplitude: 1e-9 m is safe. The offset after 100 s is F/k."""
    a = airship()
    a.initialize(parameters={"control.omega": 0.2, "control.zeta": 0.7,
                             "disturbance.fx": 200.0, "hull.cd_area": 0.0})
    r = run_alone(a, 100.0)
    w, z, k = 0.2, 0.7, MASS * 0.2 ** 2
    wd = w * math.sqrt(1 - z * z)
    t = r["time"]
    exact = 200.0 / k * (1 - np.exp(-z * w * t) * (np.cos(wd * t)
                                                   + z / math.sqrt(1 - z * z) * np.sin(wd * t)))
    np.testing.assert_allclose(r["x"], exact, rtol=0, atol=1e-9)
    assert abs(r["x"][-1] - 200.0 / k) < 1e-5  # e^(-0.14 * 100) of 2.5 m is left
    assert np.all(r["y"] == 0.0) and np.all(r["z"] == 3000.0)


def test_hull_drag_offset_and_energy(airship):
    """Alone in a 5 m/s wind the hull drag 1/2 rho CdA U^2 holds the airship off station by
    drag/k. The work outputs add up to the kinetic energy (RK4 integrates them with the motion:
    their sum matches 1/2 m v^2 to round-off of the largest term), and the acceleration output
    is the derivative of the velocity (central differences at 0.02 s err by h^2/6 |a'''|)."""
    a = airship()
    a.initialize(parameters={"control.omega": 0.2}, inputs={"wind.vx": 5.0, "wind.vy": 1.0})
    r = run_alone(a, 120.0)
    rel = np.hypot(5.0 - r["vx"][-1], 1.0 - r["vy"][-1])
    drag = 0.5 * 0.909 * 5.0 * rel * np.array([5.0, 1.0])
    np.testing.assert_allclose([r["x"][-1], r["y"][-1]], drag / (MASS * 0.04), rtol=1e-5)
    ke = 0.5 * MASS * (r["vx"] ** 2 + r["vy"] ** 2 + r["vz"] ** 2)
    work = r["work.tether"] + r["work.control"] + r["work.drag"] + r["work.disturbance"]
    scale = np.abs(r["work.control"]).max()
    assert scale > 1.0
    np.testing.assert_allclose(work, ke, rtol=0, atol=1e-12 * scale)
    assert np.all(r["work.drag"][1:] > 0)  # the wind pushes the airship where it goes
    dvdt = (r["vx"][2:] - r["vx"][:-2]) / 0.04
    np.testing.assert_allclose(dvdt, r["ax"][1:-1], rtol=0, atol=1e-6)


def test_acceleration_depends_directly_on_the_force_input(airship, airship_path):
    """ModelStructure declares ax depending on force.fx (and the wind) and x on nothing: a
    new force changes ax at once by F/m, and not x."""
    a = airship()
    a.initialize()
    a.step(0.02)
    x0, ax0 = a.get("x", "ax")
    a.set(force__fx=500.0)
    x1, ax1 = a.get("x", "ax")
    assert x1 == x0 and ax1 - ax0 == pytest.approx(500.0 / MASS, rel=1e-12)
    deps = {u.variable.name: {d.name for d in u.dependencies}
            for u in read_model_description(airship_path).outputs}
    assert deps["ax"] == {"force.fx", "wind.vx", "wind.vy", "wind.vz"}
    assert deps["x"] == set() and deps["work.tether"] == set()


def test_airship_refuses_what_the_standard_forbids(airship):
    a = airship()
    assert "not allowed in state Instantiated" in expect_error(a, a.fmu.doStep, 0.0, 0.02)
    a = airship("b")
    a.initialize()
    msg = expect_error(a, a.fmu.setReal, [a.vr("x")], [1.0])
    assert "cannot set x" in msg and "output" in msg
    a = airship("c")
    a.initialize()
    msg = expect_error(a, a.fmu.setReal, [a.vr("mass")], [1000.0])
    assert "mass" in msg and "fixed" in msg
    a = airship("d")
    a.initialize()
    a.set(control__omega=0.3)  # tunable: accepted after initialization
    msg = expect_error(a, a.fmu.setReal, [a.vr("force.fx"), a.vr("force.fy")], [1.0, math.nan])
    assert "force.fy" in msg and "finite" in msg
    assert a.get("force.fx")[0] == 0.0  # all or nothing
    a = airship("e")
    msg = expect_error(a, a.fmu.setReal, [a.vr("control.zeta")], [-1.0])
    assert "control.zeta = -1" in msg and "[0, 100]" in msg
    a = airship("f")
    a.initialize()
    assert "communicationStepSize" in expect_error(a, a.fmu.doStep, 0.0, 0.0)
    a = airship("g")
    a.initialize()
    assert "does not match" in expect_error(a, a.fmu.doStep, 1.0, 0.02)
    a = airship("h")
    a.initialize()
    with pytest.raises(FMICallException):
        a.fmu.getDirectionalDerivative([a.vr("ax")], [a.vr("force.fx")], [1.0])
    a = airship("i")
    with pytest.raises(FMICallException):
        a.fmu.exitInitializationMode()


def test_airship_status_reset_and_fmu_state(airship):
    """fmi2LastSuccessfulTime is the time reached; other status kinds are fmi2Discard; an FMU
    state (kept in memory or serialized) restores the run bit for bit; fmi2Reset restores the
    defaults."""
    a = airship()
    a.initialize(parameters={"disturbance.fx": 100.0})
    for _ in range(10):
        a.step(0.02)
    assert a.last_successful_time() == pytest.approx(0.2, abs=1e-15)
    value = ctypes.c_int(0)
    raw = a.fmu.dll.fmi2GetIntegerStatus
    assert raw(ctypes.c_void_p(a.fmu.component), 0, ctypes.byref(value)) == FMI2_DISCARD
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    t0 = a.time
    first = [a.step(0.02) or a.get("x", "vx", "work.disturbance") for _ in range(10)]
    for restore in (lambda: a.fmu.setFMUstate(state),
                    lambda: a.fmu.setFMUstate(a.fmu.deSerializeFMUstate(blob))):
        restore()
        a.time = t0
        again = [a.step(0.02) or a.get("x", "vx", "work.disturbance") for _ in range(10)]
        np.testing.assert_array_equal(first, again)
    a.fmu.freeFMUstate(state)
    a.fmu.reset()
    a.fmu.setupExperiment(startTime=0.0)
    a.fmu.enterInitializationMode()
    assert a.get("disturbance.fx", "x", "work.control").tolist() == [0.0, 0.0, 0.0]


# --------------------------------------------------------------------------------------------
# The coupled system
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def disturbed(fmu_path, airship_path):
    """60 s coupled, loop iterated: still air, a constant 200 N push along x, a stiffer
    controller (0.2 rad/s, so that 60 s is 8 time constants 1/(zeta w)) and no feed-forward,
    so that the tether's weight is the vertical disturbance."""
    s = scene(fmu_path, airship_path, stop=60.0, wind=coupled.still_air,
              airship={"control.omega": 0.2, "disturbance.fx": 200.0})
    rows, info = coupled.run_fmpy(s, "iterated")
    return coupled.columns(rows), info


def test_coupled_run_is_finite_and_consistent(disturbed):
    c, info = disturbed
    assert all(np.all(np.isfinite(v)) for v in c.values())
    # the loop converged at every communication point, to a residual far below round-off
    # of the forces (~1e-13 of 206 N)
    assert info["iterations"].max() <= 10 and info["residual"] < 1e-9
    assert np.all(c["tether.min_tension"] > 0)  # never slack


def test_airship_stays_near_station(disturbed):
    """The static offset is |(200, -WEIGHT)| / k = 3.6 m; a zeta = 0.7 response overshoots by
    5%: never more than 10% beyond it."""
    c, _ = disturbed
    k = MASS * 0.2 ** 2
    static = math.hypot(200.0, WEIGHT) / k
    dev = np.sqrt(c["airship.x"] ** 2 + c["airship.y"] ** 2 + (c["airship.z"] - 3000.0) ** 2)
    assert dev.max() < 1.1 * static
    assert np.all(np.abs(c["airship.y"]) < 1e-9)


def test_steady_offset_is_the_static_gain(disturbed):
    """Under constant disturbances the airship settles at F / (m w^2) from station: vertically
    the tether's weight pulls it down by WEIGHT / k (to 1e-4: the airship's vertical motion is
    8 time constants settled, and the tether hangs straight again); horizontally 200 N moves it
    by 2.5 m, to 2%: the tether, displaced with the airship, still swings (a 550 m pendulum,
    period 47 s, undamped in 60 s) and its horizontal pull of about +-1 N, 0.5% of 200 N,
    amplified near the controller's resonance, rides on the offset."""
    c, _ = disturbed
    k = MASS * 0.2 ** 2
    assert c["airship.z"][-1] - 3000.0 == pytest.approx(-WEIGHT / k, rel=1e-4)
    assert c["airship.x"][-1] == pytest.approx(200.0 / k, rel=0.02)
    assert abs(c["top.fx"][-1]) < 0.01 * 200.0


def test_top_force_balances_the_weight_at_the_end(disturbed):
    """At the end the tether hangs nearly still: its vertical force on the airship is the
    weight of body and tether, -(18 + 3) g, to 0.1% (the swing's second-order lift and the
    airship's remaining vertical acceleration times 21 kg are smaller)."""
    c, _ = disturbed
    assert c["top.fz"][-1] == pytest.approx(-WEIGHT, rel=1e-3)
    assert c["top.tension"][-1] == pytest.approx(WEIGHT, rel=1e-3)


def test_force_and_work_bookkeeping(disturbed):
    """The master gave the airship, for each step, the tether's top force at its start, and the
    airship held it over the step: the tether's work the airship integrated (work.tether) is
    then exactly the sum of F_k . (p_{k+1} - p_k) (RK4 keeps the linear invariant
    W - F . p within a step), to round-off. And its kinetic energy is the work of all forces."""
    c, _ = disturbed
    p = np.stack([c["airship.x"], c["airship.y"], c["airship.z"]], axis=1)
    f = np.stack([c["airship.force.fx"], c["airship.force.fy"], c["airship.force.fz"]], axis=1)
    zoh = np.sum(np.einsum("ij,ij->i", f[1:], np.diff(p, axis=0)))
    assert c["airship.work.tether"][-1] == pytest.approx(zoh, rel=1e-9)
    v = np.stack([c["airship.vx"], c["airship.vy"], c["airship.vz"]], axis=1)
    ke = 0.5 * MASS * np.sum(v * v, axis=1)
    work = (c["airship.work.tether"] + c["airship.work.control"] + c["airship.work.drag"]
            + c["airship.work.disturbance"])
    np.testing.assert_allclose(work, ke, rtol=0, atol=1e-12 * np.abs(c["airship.work.control"]).max())


def test_energy_the_tether_gives_the_sinking_airship(fmu_path, airship_path):
    """Drag off, no horizontal push: the airship sinks by WEIGHT / k under the tether's weight,
    and the rigid chain sinks with it unchanged. The work the tether did on the airship is then
    the potential energy body and tether released, WEIGHT dz, less their kinetic energy at the
    end (negligible). The coupling holds the force over each step while the tether saw the
    attachment's acceleration of the step's start: an O(h) error, here of order
    (h/2) 21 kg int(a' v dt) ~ 1e-4 of WEIGHT dz; measured 8e-6."""
    s = scene(fmu_path, airship_path, stop=60.0, wind=coupled.still_air,
              airship={"control.omega": 0.2}, tether=NO_DRAG)
    rows, _ = coupled.run_fmpy(s, "iterated")
    c = coupled.columns(rows)
    dz = 3000.0 - c["airship.z"][-1]
    assert dz == pytest.approx(WEIGHT / (MASS * 0.04), rel=1e-4)
    ke = 0.5 * WEIGHT / G * c["body.vz"][-1] ** 2
    assert c["airship.work.tether"][-1] == pytest.approx(WEIGHT * dz - ke, rel=1e-4)
    assert np.all(c["airship.x"] == 0.0) and np.all(c["body.x"] == 0.0)


def test_feedforward_holds_the_station_exactly(fmu_path, airship_path):
    """With the tether's weight fed forward, the airship in still air never leaves its station:
    the iterated coupling is exactly in balance from the start (init mode included), and
    libcosim's (unconverged two-round initialization, lagged feedthrough) only wobbles by
    micrometres."""
    s = scene(fmu_path, airship_path, stop=10.0, wind=coupled.still_air)
    c = coupled.columns(coupled.run_fmpy(s, "iterated")[0])
    assert np.max(np.abs(c["airship.z"] - 3000.0)) < 1e-9
    assert c["top.fz"][-1] == pytest.approx(-WEIGHT, rel=1e-12)
    j = coupled.columns(coupled.run_fmpy(s, "jacobi")[0])
    assert np.max(np.abs(j["airship.z"] - 3000.0)) < 1e-5


def test_three_masters_in_a_gust(fmu_path, airship_path):
    """A 10 m/s (1 - cos) gust for 10 s on airship and tether, 30 s. libcosim, with the two
    FMUs connected in it and the wind set per step by an override manipulator, equals FMPy
    replaying its call sequence bit for bit. The iterated coupling differs from that
    non-iterative one by the one-step lag of the direct feedthrough (the 21 kg chain's
    response to the airship's acceleration): O(h), measured 3 mm of a 2.2 m excursion and
    0.02 N of tension."""
    wind = functools.partial(coupled.gust, start=2.0, duration=10.0, peak=10.0,
                             steady_from=math.inf)
    s = scene(fmu_path, airship_path, stop=30.0, wind=wind)
    ref = coupled.run_fmpy(s, "iterated")[0]
    jac = coupled.run_fmpy(s, "jacobi")[0]
    lib = coupled.run_libcosim(s)
    assert np.all(np.isfinite(lib[1:]))
    np.testing.assert_array_equal(lib[1:], jac[1:])
    c, j = coupled.columns(ref), coupled.columns(jac)
    assert c["airship.x"].max() > 1.0  # the gust did push
    assert np.max(np.abs(c["airship.x"] - j["airship.x"])) < 1e-2
    assert np.max(np.abs(c["top.tension"] - j["top.tension"])) < 0.1
