"""The extremes (issue 5, part 5): one segment and 2000 segments; a massless body and a 1000 kg
body; a tether a hundred times heavier than its body; no air and a 60 m/s wind; airship
accelerations of 5 g and step changes of the airship velocity between communication points;
communication steps from 1e-5 s to 100 s; a 24-hour simulated hover; absurd requests.

Each case either gives the accurate answer, checked against something exact where one exists
(closed forms, or the steady chain re-derived here from model.md), or refuses clearly
(fmi2Discard / fmi2Error with a log line). Every output read is checked to be finite, every
step's status is checked against its log lines, and every test is kept small enough to finish
in seconds. A hang guard (faulthandler) kills the run with a traceback if one test ever takes
longer than HANG_LIMIT seconds, even inside the FMU's C call.

Run `build/package` first, then `.venv/bin/python -m pytest -q tests/python/test_extremes.py`.
Every tolerance carries a comment with its reason and, where useful, the value seen.
"""

import faulthandler
import math
import re
import time

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from tether_fmu import OUTPUTS, circle

G = 9.80665                  # env.gravity default, m/s2
MU = 0.03 / 5.5              # tether.linear_density default, kg/m
L0 = 550.0                   # tether.length default, m
M0 = 18.0                    # body.mass default, kg
D0, CN0, CT0, CDA0 = 0.003, 1.2, 0.01, 0.05   # diameter, cd_normal, cd_tangential, body.cd_area
RHO0 = 1.225                 # env.air_density default, kg/m3

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR = 0, 1, 2, 3
CONSTANT, ISA = 1, 2         # env.atmosphere items
EQUILIBRIUM, HANGING = 1, 2  # init.mode items
MAX_SEGMENTS = 100_000       # tether.segments max declared in modelDescription.xml

#: "No air": the default drag coefficients stay, the air has no density.
NO_AIR = {"env.atmosphere": CONSTANT, "env.air_density": 0.0}

#: Seconds after which the hang guard aborts the whole run (each test needs < 10 s).
HANG_LIMIT = 60.0

#: The clock for the time bounds below: this process's CPU time (the FMU runs in it), so the
#: bounds measure the FMU's work and not how busy the machine is.
cpu = time.process_time


@pytest.fixture(autouse=True)
def hang_guard(request):
    """Never a hang: a test stuck anywhere (also inside fmi2DoStep) ends the run with a
    traceback after HANG_LIMIT seconds instead of blocking it forever. (Left to pytest when its
    own faulthandler_timeout is configured: faulthandler has one timer.)"""
    if float(request.config.getini("faulthandler_timeout") or 0) > 0:
        yield
        return
    faulthandler.dump_traceback_later(HANG_LIMIT, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------

def read(t, *extra):
    """All interface outputs (and `extra` Reals) as a dict, asserting every one is finite."""
    names = OUTPUTS + list(extra)
    values = t.get(*names)
    assert np.all(np.isfinite(values)), f"non-finite at t = {t.time}: {dict(zip(names, values))}"
    return dict(zip(names, values))


def advance(t, h, inputs=None):
    """One fmi2DoStep of h from t.time, checked: the status must be fmi2OK or fmi2Warning
    (FMPy raises on worse), fmi2Warning exactly when the step logged warning lines, every
    output finite, and a rigid link that starts pushing (min tension < 0) announced by a
    warning. Then sets the inputs for the next step, if given (a dict, or a function of the new
    time returning one), and returns the outputs at the new time and inputs (all finite) plus
    solver.length_error."""
    n = len(t.log)
    status = t.fmu.fmi2DoStep(t.fmu.component, t.time, h, 1)
    t.time += h
    lines = t.log[n:]
    warnings = [m for s, _, m in lines if s == FMI2_WARNING]
    assert status in (FMI2_OK, FMI2_WARNING), (status, lines)
    assert (status == FMI2_WARNING) == bool(warnings), (status, lines)
    o = read(t, "solver.length_error")
    slack = o["tether.min_tension"] < 0.0
    if slack and not getattr(t, "_slack", False):
        assert any("tether.min_tension" in m for m in warnings), (o["tether.min_tension"], lines)
    t._slack = slack
    if callable(inputs):
        inputs = inputs(t.time)
    if inputs:
        t.set_values(inputs)
        o = read(t, "solver.length_error")
    return o


def link_tol(l, z=3000.0):
    """Round-off floor of solver.length_error, with a factor 50 of margin: node coordinates at
    altitude ~z carry a relative error eps, so a link of length l is known to eps z / l only
    (1.2e-13 for 5.5 m links at 3000 m, 2.4e-12 for 2000 links of 0.275 m). A projection that
    does not converge leaves errors many orders of magnitude above this."""
    return 50.0 * np.finfo(float).eps * max(abs(z), l) / l


def vec(o, prefix, names=("x", "y", "z")):
    return np.array([o[f"{prefix}{c}"] for c in names])


def body_pos(o):
    return vec(o, "body.")


def body_vel(o):
    return vec(o, "body.v")


def top_force(o):
    return vec(o, "top.f")


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def mentions_number(message, x):
    """Whether a message writes the number x (in any notation: 1e6, 1000000, 1e5)."""
    return any(math.isclose(float(y), x, rel_tol=1e-9) for y in _NUMBER.findall(message))


def expect_refusal(t, status, call, *args):
    """Asserts call(*args) returns `status` (FMPy raises) and that the FMU logged exactly one
    line for it at that status. Returns the message."""
    n = len(t.log)
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == status, info.value
    lines = t.log[n:]
    assert len(lines) == 1, lines
    assert lines[0][0] == status, lines
    return lines[0][2]


def complete_elliptic_k(k):
    """K(k) = pi / (2 AGM(1, sqrt(1 - k^2))): exact to round-off (the AGM converges
    quadratically), for the exact period of the finite-amplitude pendulum."""
    a, b = 1.0, math.sqrt(1.0 - k * k)
    while abs(a - b) > 1e-16 * a:
        a, b = 0.5 * (a + b), math.sqrt(a * b)
    return math.pi / (2.0 * a)


def steady_chain_xz(n, length, mu, body_mass, diameter, cd_n, cd_t, cd_area, rho, g, vrel_x):
    """The steady shape of the finite-segment chain moving rigidly with the attachment in a
    uniform relative air velocity (vrel_x, 0, 0), re-derived from model.md with plain floats:
    half-half mass lumping, segment drag at the (here uniform) relative velocity split into
    normal and tangential parts, half to each end node, body drag on node n. Node balance
    sweeping up from the body, T_k e_k = m_k g_vec + D_k/2 + D_{k+1}/2 (+ body drag at k = n) +
    T_{k+1} e_{k+1}, where link k's drag D_k depends on its own direction e_k: a fixed point.
    Returns (body offset from the attachment (x, z), top force (x, z), total air load (x, z))."""
    l = length / n
    m = [mu * l] * (n + 1)
    m[0] = m[n] = mu * l / 2
    m[n] += body_mass
    kn = 0.5 * rho * cd_n * diameter * l
    kt = 0.5 * rho * cd_t * math.pi * diameter * l

    def drag(ex, ez):
        s = vrel_x * ex                       # v_rel . e
        vnx, vnz = vrel_x - s * ex, -s * ez   # v_n = v_rel - (v_rel . e) e
        vn = math.hypot(vnx, vnz)
        return (kn * vn * vnx + kt * abs(s) * s * ex, kn * vn * vnz + kt * abs(s) * s * ez)

    below_x = below_z = 0.0                                    # T_{k+1} e_{k+1}
    share_x, share_z = 0.5 * rho * cd_area * abs(vrel_x) * vrel_x, 0.0   # load from below
    total_x, total_z = share_x, 0.0
    off_x = off_z = 0.0
    ex, ez = 0.0, -1.0
    for k in range(n, 0, -1):
        known_x = share_x + below_x
        known_z = -m[k] * g + share_z + below_z
        for _ in range(500):
            fx, fz = drag(ex, ez)
            tx, tz = known_x + fx / 2, known_z + fz / 2
            norm = math.hypot(tx, tz)
            nx, nz = tx / norm, tz / norm
            done = abs(nx - ex) + abs(nz - ez) < 1e-15
            ex, ez = nx, nz
            if done:
                break
        else:
            raise AssertionError(f"reference fixed point for link {k} did not converge")
        fx, fz = drag(ex, ez)
        below_x, below_z = known_x + fx / 2, known_z + fz / 2
        share_x, share_z = fx / 2, fz / 2
        total_x += fx
        total_z += fz
        off_x += l * ex
        off_z += l * ez
    top = (below_x + share_x, below_z - m[0] * g + share_z)
    return (off_x, off_z), top, (total_x, total_z)


# --------------------------------------------------------------------------------------------
# one segment
# --------------------------------------------------------------------------------------------

def test_one_segment_large_swing_exact_period_energy_and_length(make):
    # One massless 10 m link, 1 kg body, no air: an exact pendulum. Started as in model.md's
    # pendulum check but at a large amplitude (80 degrees): hanging, moving with the airship at
    # -v0; then the airship stops (a velocity step perpendicular to the link, which the rigid
    # link does not pass on), so the body swings from the bottom at v0, with
    # v0 = 2 sqrt(g l) sin(theta_m / 2). Exact period T = 4 sqrt(l/g) K(sin(theta_m / 2)).
    l, m, z0 = 10.0, 1.0, 100.0
    theta_m = math.radians(80.0)
    v0 = 2.0 * math.sqrt(G * l) * math.sin(theta_m / 2)
    period = 4.0 * math.sqrt(l / G) * complete_elliptic_k(math.sin(theta_m / 2))
    p = dict(NO_AIR, **{"tether.segments": 1, "tether.linear_density": 0.0, "body.mass": m,
                        "tether.length": l, "init.mode": HANGING})
    t = make("pendulum")
    t.initialize(parameters=p, inputs={"airship.z": z0, "airship.vx": -v0})
    assert read(t)["body.vx"] == -v0
    t.set_values({"airship.vx": 0.0})
    o = read(t)
    # the perpendicular velocity step leaves the body velocity alone, exactly, and the tension
    # jumps to the centripetal m (g + v0^2 / l) (rel 1e-12: a few roundings)
    assert o["body.vx"] == -v0 and o["body.vz"] == 0.0
    assert o["top.tension"] == pytest.approx(m * (G + v0 * v0 / l), rel=1e-12)
    e0 = 0.5 * m * v0 * v0 + m * G * (z0 - l)
    n = 400                                   # communication points per period
    for k in range(1, 2 * n + 1):
        o = advance(t, period / n)
        r = body_pos(o) - np.array([0.0, 0.0, z0])
        v = body_vel(o)
        # the rigid link keeps its length to round-off (seen 2e-14 relative)
        assert abs(np.linalg.norm(r) - l) <= 1e-12 * l
        assert o["solver.length_error"] <= link_tol(l, z0)
        # energy: exact conservation; 1e-9 m g l (1e-7 J): seen 7e-11 m g l; the integrator's
        # steps are <= T/400 = 0.0125 s here, far inside solver.tolerance
        assert abs(0.5 * m * v.dot(v) + m * G * o["body.z"] - e0) <= 1e-9 * m * G * l
        if k in (n // 4, 3 * n // 4):
            # the turning points: x = -+ l sin(theta_m), at rest, tension m g cos(theta_m).
            # 1e-7 m, 1e-7 m/s, rel 1e-7: seen 1e-13 m, 4e-11 m/s, 1e-13
            assert abs(r[0]) == pytest.approx(l * math.sin(theta_m), abs=1e-7)
            assert np.linalg.norm(v) < 1e-7
            assert o["top.tension"] == pytest.approx(m * G * math.cos(theta_m), rel=1e-7)
        if k in (n, 2 * n):
            # after exactly one and two periods: back at the bottom with -v0. 1e-7 m at 12.7
            # m/s is a period error of 8e-9 s (1.6e-9 relative); seen 1.3e-9 m after two
            # periods. The small-amplitude period is 13 % shorter: far outside.
            assert r[0] == pytest.approx(0.0, abs=1e-7)
            assert v[0] == pytest.approx(-v0, abs=1e-7)
    assert period > 1.1 * 2 * math.pi * math.sqrt(l / G)   # the finite amplitude matters


def test_one_segment_24_hour_hover_conserves_energy_and_length(make):
    # 24 simulated hours of a frictionless pendulum (no air, airship still, communication step
    # 10 s: 8640 steps, ~13,700 swings of 60 degrees). One 10 m link with tether mass (0.1 kg/m:
    # half of it, 0.5 kg, rides on the body node with the 1 kg body, half with the airship):
    # the chain's energy is the body node's, so it is computable from the outputs alone.
    l, mu, m_body, z0 = 10.0, 0.1, 1.0, 100.0
    m1 = m_body + mu * l / 2
    theta_m = math.radians(60.0)
    v0 = 2.0 * math.sqrt(G * l) * math.sin(theta_m / 2)
    p = dict(NO_AIR, **{"tether.segments": 1, "tether.linear_density": mu, "body.mass": m_body,
                        "tether.length": l, "init.mode": HANGING, "solver.tolerance": 1e-8})
    t = make("24 h pendulum")
    t.initialize(parameters=p, inputs={"airship.z": z0, "airship.vx": -v0})
    t.set_values({"airship.vx": 0.0})
    e0 = 0.5 * m1 * v0 * v0 + m1 * G * (z0 - l)
    worst_energy = worst_length = 0.0
    started = cpu()
    for _ in range(8640):
        o = advance(t, 10.0)
        r = body_pos(o) - np.array([0.0, 0.0, z0])
        v = body_vel(o)
        worst_length = max(worst_length, abs(np.linalg.norm(r) - l) / l)
        worst_energy = max(worst_energy, abs(0.5 * m1 * v.dot(v) + m1 * G * o["body.z"] - e0))
        assert o["solver.length_error"] <= link_tol(l, z0)          # seen 2e-14
        assert o["tether.length"] == l
        # a 60 degree swing never unloads the link: T >= m1 g cos(60 deg) = m1 g / 2
        assert o["tether.min_tension"] > 0.49 * m1 * G
    assert t.time == pytest.approx(86400.0, abs=1e-6)
    # No drift of the link length over a day: round-off only (seen 2e-14).
    assert worst_length <= 1e-12
    # Energy balance over a day: the integrator is not symplectic, so energy drifts by the
    # accumulated local errors. Its error control bounds each internal step by ~tol x scale,
    # i.e. ~2 tol m1 g l of energy; ~1.2e6 steps give a worst case of 2e-2 m1 g l if every
    # error had one sign. Seen: a steady numerical loss of 1.1e-4 m1 g l over the day (1.1e-5
    # after 2.4 h: linear in time). 1e-3 m1 g l is 10x that and catches any physical energy
    # source or sink (a drag, a bad projection). (At the default tolerance 1e-6 the loss is
    # 1.4 %: inside its own bound too, hence 1e-8 here, to make the check sharp.)
    assert worst_energy <= 1e-3 * m1 * G * l, worst_energy / (m1 * G * l)
    assert cpu() - started < 20.0   # seen 1.7 s


# --------------------------------------------------------------------------------------------
# 2000 segments
# --------------------------------------------------------------------------------------------

def test_2000_segments_static_weight_and_hover(make):
    n = 2000
    t = make("2000 static")
    t.initialize(parameters={"tether.segments": n},
                 inputs={"airship.x": 12.0, "airship.y": -7.0, "airship.z": 3000.0})
    o = read(t)
    w = (M0 + MU * L0) * G
    # rel 1e-9 (exact in theory; a sum of 2001 node weights, seen 7e-14)
    assert o["top.fz"] == pytest.approx(-w, rel=1e-9)
    assert abs(o["top.fx"]) <= 1e-9 * w and abs(o["top.fy"]) <= 1e-9 * w
    # the body 550 m straight below: 1e-8 m covers 2000 summed 0.275 m links at z ~ 3000 m
    assert tuple(body_pos(o)) == pytest.approx((12.0, -7.0, 3000.0 - L0), abs=1e-8)
    # the lowest link carries the body and half a segment
    assert o["tether.min_tension"] == pytest.approx((M0 + MU * L0 / n / 2) * G, rel=1e-9)

    # Two seconds of the hover scene (started consistently on its circle): 2000 segments are
    # stiff (0.0015 kg nodes under ~200 N: the integrator steps at ~1 ms), but the answer is
    # the 100-segment one: tension within 2 % of the weight (the 0.12 m/s2 circle gives 1.3 %),
    # links rigid, never longer than L.
    h = make("2000 hover")
    h.initialize(parameters={"tether.segments": n}, inputs=circle(0.0))
    for _ in range(100):
        o = advance(h, 0.02, circle)
        airship = np.array([circle(h.time)["airship.x"], 0.0, circle(h.time)["airship.z"]])
        assert np.linalg.norm(body_pos(o) - airship) <= L0 * (1 + 1e-12)
        assert abs(o["top.tension"] / w - 1.0) < 0.02
        assert o["tether.min_tension"] > 0.5 * M0 * G
        # round-off of 0.275 m links at ~3000 m: link_tol = 1.2e-10 (seen 2e-11)
        assert o["solver.length_error"] < link_tol(L0 / n)


@pytest.mark.parametrize("wind", [10.0, 60.0])
def test_2000_segments_wind_equilibrium_converges(make, wind):
    # The steady shape in a wind (constant density, default drag) for 250..2000 segments:
    # each equals the independent reference for its own n, and the sequence converges at second
    # order (the difference quarters when n doubles) towards the continuum shape.
    body = {}
    for n in (250, 500, 1000, 2000):
        t = make(f"{n} segments in {wind} m/s")
        t.initialize(parameters={"tether.segments": n, "env.atmosphere": CONSTANT},
                     inputs={"airship.z": 3000.0, "wind.vx": wind})
        o = read(t)
        (ox, oz), (fx, fz), (dx, dz) = steady_chain_xz(n, L0, MU, M0, D0, CN0, CT0, CDA0, RHO0,
                                                       G, wind)
        # 1e-7 m and 1e-6 N: both are fixed points converged to 1e-15 per link; what is left
        # is round-off over n links (seen 6e-12 m, 4e-8 N at n = 2000)
        assert o["body.x"] == pytest.approx(ox, abs=1e-7)
        assert o["body.z"] - 3000.0 == pytest.approx(oz, abs=1e-7)
        assert o["body.y"] == 0.0 and o["top.fy"] == 0.0
        assert o["top.fx"] == pytest.approx(fx, abs=1e-6)
        assert o["top.fz"] == pytest.approx(fz, abs=1e-6)
        # momentum balance of model.md: the horizontal pull is the total air load, and the
        # vertical one the weight less the air load's lift (exact, same 1e-6 N)
        assert o["top.fx"] == pytest.approx(dx, abs=1e-6)
        assert o["top.fz"] == pytest.approx(-(M0 + MU * L0) * G + dz, abs=1e-6)
        body[n] = np.array([o["body.x"], o["body.z"]])
    d = [np.linalg.norm(body[a] - body[b]) for a, b in ((250, 500), (500, 1000), (1000, 2000))]
    # second order: ratios 4 (seen 4.0000 and 4.0003 / 4.0012); 3.5..4.5 tells 2nd order from
    # 1st (ratio 2) and from a non-converging sequence
    assert 3.5 < d[0] / d[1] < 4.5 and 3.5 < d[1] / d[2] < 4.5, d
    # 2000 segments give the continuum body position to < 1 mm (seen 5e-6 m at 10 m/s and
    # 2.3e-4 m at 60 m/s between 1000 and 2000; the remaining error is a third of that)
    assert d[2] < 1e-3


def test_2000_segments_velocity_step_is_the_rigid_impulse(make):
    # A hanging 2000-segment chain at rest, no air; between communication points the airship
    # velocity jumps from 0 to 10 m/s (x). The jump is perpendicular to every link: the body
    # velocity does not change at all. The first link turns at dv / l, so node 1 must
    # accelerate towards node 0 at dv^2 / l; the vertical rigid chain below follows as one
    # body (the tridiagonal link system gives equal accelerations of every node), so the top
    # tension jumps by the whole free mass times dv^2 / l:
    #     T_top = (M + mu L) g + (M + mu (L - l/2)) dv^2 / l   (node 0's half segment rides).
    n, dv = 2000, 10.0
    l = L0 / n
    t = make("2000 velocity step")
    t.initialize(parameters=dict(NO_AIR, **{"tether.segments": n}), inputs={"airship.z": 3000.0})
    t.set_values({"airship.vx": dv})
    o = read(t)
    assert tuple(body_vel(o)) == (0.0, 0.0, 0.0)
    expected = (M0 + MU * L0) * G + (M0 + MU * (L0 - l / 2)) * dv * dv / l
    # rel 1e-9: exact; a 2000-row tridiagonal solve in floating point (seen 1e-13)
    assert o["top.tension"] == pytest.approx(expected, rel=1e-9)
    assert abs(o["top.fx"]) < 1e-9 * expected and abs(o["top.fy"]) == 0.0
    assert expected > 35.0 * (M0 + MU * L0) * G      # a violent jolt: 7842 N on 206 N
    # and the chain copes: finite, rigid, not longer than L, taut (seen min 178 N)
    for _ in range(10):
        o = advance(t, 0.02, lambda s: {"airship.x": dv * s})
        airship = np.array([dv * t.time, 0.0, 3000.0])
        assert np.linalg.norm(body_pos(o) - airship) <= L0 * (1 + 1e-12)
        assert o["solver.length_error"] < link_tol(l)
        assert o["tether.min_tension"] > 0.0


# --------------------------------------------------------------------------------------------
# body and tether mass extremes
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("body_mass", [0.0, 0.03, 1000.0],
                         ids=["massless body", "tether 100x heavier", "1000 kg body"])
def test_mass_extremes_static_and_hover(make, body_mass):
    # body.mass 0 (the lowest node keeps half a segment, 0.0027 kg), 0.03 kg (the 3 kg tether
    # is 100 times heavier than its body: mu L = 0.03 / 5.5 * 550 = 3 kg) and 1000 kg.
    assert MU * L0 == pytest.approx(100 * 0.03)
    w = (body_mass + MU * L0) * G
    t = make("static")
    t.initialize(parameters={"body.mass": body_mass}, inputs={"airship.z": 3000.0})
    o = read(t)
    # exact: rel 1e-10 (a sum of 101 weights; seen 2e-12 with the 1000 kg body)
    assert o["top.fz"] == pytest.approx(-w, rel=1e-10)
    assert o["top.tension"] == pytest.approx(w, rel=1e-10)
    assert o["top.fx"] == 0.0 and o["top.fy"] == 0.0
    assert o["body.z"] == pytest.approx(3000.0 - L0, abs=1e-9)
    assert o["tether.min_tension"] == pytest.approx((body_mass + MU * L0 / 200) * G, rel=1e-10)

    # ten seconds of the hover scene (started on its circle)
    h = make("hover")
    h.initialize(parameters={"body.mass": body_mass}, inputs=circle(0.0))
    for _ in range(500):
        o = advance(h, 0.02, circle)
        c = circle(h.time)
        airship = np.array([c["airship.x"], 0.0, c["airship.z"]])
        assert np.linalg.norm(body_pos(o) - airship) <= L0 * (1 + 1e-12)
        assert o["solver.length_error"] < link_tol(L0 / 100)  # seen 8e-14
        # 2 %: the circle's acceleration is 1.3 % of g and the drag < 1 N; seen -1.3 %..+0.1 %
        # for all three masses. A lost or doubled mass changes it by far more.
        assert abs(o["top.tension"] / w - 1.0) < 0.02
        # taut everywhere, even at the free end of the massless body (seen 0.1455 N there,
        # static 0.1471 N)
        assert o["tether.min_tension"] > 0.9 * (body_mass + MU * L0 / 200) * G
        # no whip at the light end (body speeds seen <= 0.79 m/s, the airship's)
        assert np.linalg.norm(body_vel(o)) < 2.0


# --------------------------------------------------------------------------------------------
# no air, 60 m/s wind
# --------------------------------------------------------------------------------------------

def test_no_air_tow_hangs_straight_down(make):
    # env.air_density 0 with the default drag coefficients: towing at 20 m/s in a 10 m/s
    # cross wind, the chain hangs straight down and moves rigidly with the airship, exactly.
    v = np.array([20.0, 0.0, 0.0])

    def at(s):
        return {"airship.x": v[0] * s, "airship.z": 3000.0, "airship.vx": v[0], "wind.vy": 10.0}

    t = make()
    t.initialize(parameters=NO_AIR, inputs=at(0.0))
    w = (M0 + MU * L0) * G
    for _ in range(3):
        o = read(t)
        airship = np.array([v[0] * t.time, 0.0, 3000.0])
        # 1e-8 m / 1e-9 N relative: an exact fixed point, only round-off moves it
        assert np.allclose(body_pos(o) - airship, [0.0, 0.0, -L0], rtol=0, atol=1e-8)
        assert np.allclose(body_vel(o), v, rtol=0, atol=1e-10)
        assert np.allclose(top_force(o), [0.0, 0.0, -w], rtol=0, atol=1e-9 * w)
        for _ in range(50):
            advance(t, 0.05, at)


@pytest.mark.parametrize("atmosphere", [CONSTANT, ISA], ids=["constant", "isa"])
def test_60_mps_wind_equilibrium_is_steady(make, atmosphere):
    # A 60 m/s wind on the default chain: the tether streams out nearly horizontally (the
    # horizontal pull is 1.5 times the weight). The equilibrium start must be a steady state of
    # the dynamics: it stays put for 2 s of stepping.
    t = make()
    t.initialize(parameters={"env.atmosphere": atmosphere},
                 inputs={"airship.z": 3000.0, "wind.vx": 60.0})
    o0 = read(t)
    w = (M0 + MU * L0) * G
    assert o0["top.fx"] > 1.3 * w and o0["body.x"] > 500.0     # really blown out
    if atmosphere == CONSTANT:
        (ox, oz), (fx, fz), (dx, _) = steady_chain_xz(100, L0, MU, M0, D0, CN0, CT0, CDA0, RHO0,
                                                      G, 60.0)
        # fixed points against each other: 1e-7 m, 1e-6 N (seen 1e-13 m, 2e-10 N)
        assert (o0["body.x"], o0["body.z"] - 3000.0) == pytest.approx((ox, oz), abs=1e-7)
        assert (o0["top.fx"], o0["top.fz"]) == pytest.approx((fx, fz), abs=1e-6)
        assert o0["top.fx"] == pytest.approx(dx, abs=1e-6)     # pull = total air load
    for _ in range(100):
        o = advance(t, 0.02)
    # 1e-8 of the scale (550 m, 1 m/s, the weight): the state starts at an exact fixed point,
    # so only round-off moves it (seen: no change at all in 2 s); a wrong drag or equilibrium
    # moves it by metres and newtons within a second
    for name, scale in (("body.x", L0), ("body.z", L0), ("body.vx", 1.0), ("body.vz", 1.0),
                        ("top.fx", w), ("top.fz", w), ("tether.min_tension", w)):
        assert abs(o[name] - o0[name]) < 1e-8 * scale, name


@pytest.mark.parametrize("change", ["gust 0 -> 60 m/s", "lull 60 -> 0 m/s"])
def test_60_mps_wind_step_dynamics(make, change):
    # The wind jumping between communication points: a hanging chain hit by a 60 m/s gust, or
    # the streamed-out chain dropped when the wind stops. Violent but physical: every output
    # finite, links rigid, chain never longer than L, any pushing announced (advance()).
    before, after = (0.0, 60.0) if change.startswith("gust") else (60.0, 0.0)
    t = make()
    t.initialize(parameters={"env.atmosphere": CONSTANT},
                 inputs={"airship.z": 3000.0, "wind.vx": before})
    z_start = read(t)["body.z"]
    t.set_values({"wind.vx": after})
    for _ in range(250):
        o = advance(t, 0.02)
        assert np.linalg.norm(body_pos(o) - np.array([0.0, 0.0, 3000.0])) <= L0 * (1 + 1e-12)
        assert o["solver.length_error"] < link_tol(L0 / 100)  # seen 8e-14
        assert o["tether.length"] == L0
    # after 5 s the gust has blown the body well downwind / the lull has let it swing down
    if after > 0:
        assert o["body.x"] > 100.0                               # seen 177 m
    else:
        assert o["body.z"] < z_start - 50.0                      # seen 84 m lower


# --------------------------------------------------------------------------------------------
# 5 g airship accelerations and velocity steps
# --------------------------------------------------------------------------------------------

def test_5g_acceleration_straight_chain_and_velocity_step(make):
    # model.md: constant attachment acceleration a, no drag: the steady chain is straight along
    # g_vec - a and the top force is the total mass times (g_vec - a). Here a = 5 g sideways,
    # started in that equilibrium; the acceleration input is set once: inputs not set again
    # follow the step's motion (p + v t + a t^2 / 2).
    a = np.array([5.0 * G, 0.0, 0.0])
    g_vec = np.array([0.0, 0.0, -G])
    d = (g_vec - a) / np.linalg.norm(g_vec - a)
    m_total = M0 + MU * L0
    t = make()
    t.initialize(parameters=NO_AIR, inputs={"airship.z": 3000.0, "airship.ax": a[0]})
    for k in range(51):
        o = read(t)
        s = t.time
        airship, v_airship = np.array([0.0, 0.0, 3000.0]) + a * s * s / 2, a * s
        # 1e-8 m over 550 m (seen 1e-12 m after 1 s at 49 m/s); 1e-5 N (seen 6e-9 N at the
        # start, 1e-6 N later: the force is an acceleration-level quantity and carries the
        # integrator's velocity error)
        assert np.allclose(body_pos(o) - airship, L0 * d, rtol=0, atol=1e-8)
        assert np.allclose(body_vel(o), v_airship, rtol=0, atol=1e-8)
        assert np.allclose(top_force(o), m_total * (g_vec - a), rtol=0, atol=1e-5)
        assert o["top.tension"] == pytest.approx(m_total * np.linalg.norm(g_vec - a), abs=1e-5)
        if k < 50:
            advance(t, 0.02)
    assert t.time == pytest.approx(1.0)

    # A velocity step between communication points: +10 m/s in x and -3 m/s in z (position
    # continuous). A rigid straight chain passes on exactly the component along itself, to
    # every node at once: the body's velocity jumps by (dv . d) d.
    s = t.time
    dv = np.array([10.0, 0.0, -3.0])
    before = body_vel(read(t))
    t.set_values({"airship.x": a[0] * s * s / 2, "airship.z": 3000.0,
                  "airship.vx": a[0] * s + dv[0], "airship.vz": dv[2]})
    o = read(t)
    # 1e-7 |dv|: one linear solve on a 100-node chain with a 600:1 mass ratio (seen 5e-10)
    assert np.allclose(body_vel(o) - before, d * dv.dot(d), rtol=0, atol=1e-7 * np.linalg.norm(dv))
    assert np.isfinite(o["top.tension"]) and o["top.tension"] > m_total * np.linalg.norm(g_vec - a)
    for _ in range(25):
        o = advance(t, 0.02)
        assert o["solver.length_error"] < link_tol(L0 / 100)
        assert o["tether.min_tension"] > 0.0


def test_5g_acceleration_released_pendulum_energy(make):
    # A hanging one-link pendulum (10 m, 1 kg, massless link, no air) whose airship suddenly
    # accelerates at 5 g sideways: in the airship's frame a pendulum in the effective gravity
    # g_eff = g_vec - a (|g_eff| = 5.1 g) released at rest 78.7 degrees from its equilibrium.
    # Exact: E' = |v - v_A|^2 / 2 - g_eff . (r - r_A) is conserved, the swing reaches
    # 2 atan(5) = 157.4 degrees from the vertical, and the link stays taut (turning-point
    # tension m |g_eff| cos(78.7 deg) = m g).
    l, m = 10.0, 1.0
    a = np.array([5.0 * G, 0.0, 0.0])
    g_eff = np.array([0.0, 0.0, -G]) - a
    p = dict(NO_AIR, **{"tether.segments": 1, "tether.linear_density": 0.0, "body.mass": m,
                        "tether.length": l, "init.mode": HANGING})
    t = make()
    t.initialize(parameters=p, inputs={"airship.z": 3000.0, "airship.ax": a[0]})
    o = read(t)
    # at the start the vertical link cannot pass on the sideways acceleration (node 0 has no
    # mass here): top force = weight, exactly
    assert tuple(top_force(o)) == pytest.approx((0.0, 0.0, -m * G), abs=1e-12)
    e0 = -g_eff.dot([0.0, 0.0, -l])
    angles = []
    for _ in range(400):
        o = advance(t, 0.01)
        s = t.time
        r = body_pos(o) - (np.array([0.0, 0.0, 3000.0]) + a * s * s / 2)
        v = body_vel(o) - a * s
        # rel 1e-8 of the energy scale |g_eff| l (seen 6e-10)
        assert 0.5 * v.dot(v) - g_eff.dot(r) == pytest.approx(e0, abs=1e-8 * abs(e0))
        assert abs(np.linalg.norm(r) - l) <= 1e-12 * l
        # taut: seen min 9.807 N = m g (1 % margin for the sampling)
        assert o["tether.min_tension"] > 0.99 * m * G
        angles.append(math.degrees(math.atan2(-r[0], -r[2])))
    # sampled every 0.01 s near a turning point: 0.01 degree (seen 1.4e-4 degree)
    assert max(angles) == pytest.approx(2.0 * math.degrees(math.atan(5.0)), abs=1e-2)


def test_velocity_square_wave_between_communication_points(make):
    # The airship velocity flips between +10 and -10 m/s at every communication point (its
    # position continuous): 250 steps of 0.02 s of violent jolts with drag (ISA). Every output
    # finite, links rigid, chain never longer than L, any pushing announced.
    t = make()
    t.initialize(inputs={"airship.z": 3000.0})
    x, tensions = 0.0, []
    for k in range(250):
        v = 10.0 if k % 2 == 0 else -10.0
        t.set_values({"airship.x": x, "airship.vx": v})
        o = advance(t, 0.02)
        x += v * 0.02
        assert np.linalg.norm(body_pos(o) - np.array([x, 0.0, 3000.0])) <= L0 * (1 + 1e-12)
        assert o["solver.length_error"] < link_tol(L0 / 100)  # seen 8e-14
        tensions.append(o["top.tension"])
    # the jolts load the top (seen 117..958 N around the 206 N weight) but stay finite
    assert max(tensions) > 1.5 * (M0 + MU * L0) * G


# --------------------------------------------------------------------------------------------
# communication step sizes
# --------------------------------------------------------------------------------------------

def test_communication_steps_of_1e_minus_5_s(make):
    # 300 communication steps of 1e-5 s, inputs set once: the attachment then follows one
    # quadratic p + v t + a t^2 / 2 (inputs not set again follow the step's motion), the same
    # as in one step of 3e-3 s. Both integrate the same equations; the results may differ by
    # the error control's different step sequences only.
    rows = {}
    for name, h, n in (("tiny", 1e-5, 300), ("one", 3e-3, 1)):
        t = make(name)
        t.initialize(inputs=circle(0.0))
        for _ in range(n):
            o = advance(t, h)
        assert t.last_successful_time() == pytest.approx(3e-3, abs=1e-15)
        rows[name] = o
    for key in OUTPUTS:
        scale = 1e-9 if key.startswith("body.") else 1e-6
        # 1e-9 m, 1e-9 m/s, 1e-6 N: seen 4e-11 m, 1e-14 m/s, 3e-10 N
        assert rows["tiny"][key] == pytest.approx(rows["one"][key], abs=scale), key

    # the same at a late time, where 1e-5 s is 1e-10 relative of the clock
    late = make("late")
    late.initialize(inputs=circle(86400.0), start=86400.0)
    for _ in range(300):
        advance(late, 1e-5)
    # 1e-8 s: 300 additions on the clock, each rounded by up to half an ulp of 86400 (7e-12)
    assert late.last_successful_time() == pytest.approx(86400.003, abs=1e-8)


def test_communication_step_of_100_s(make):
    # One communication step of 100 s against 100 steps of 1 s: the chain (equilibrium in a
    # 5 m/s wind, then the wind stops) swings freely and decays under drag; same answer. At
    # solver.tolerance 1e-9, so that the two step sequences agree far below a millimetre.
    final = {}
    for name, h, n in (("100 s", 100.0, 1), ("1 s", 1.0, 100)):
        t = make(name)
        t.initialize(parameters={"solver.tolerance": 1e-9},
                     inputs={"airship.z": 3000.0, "wind.vx": 5.0})
        t.set_values({"wind.vx": 0.0})
        for _ in range(n):
            o = advance(t, h)
        assert t.last_successful_time() == pytest.approx(100.0, abs=1e-9)
        final[name] = o
    assert abs(final["1 s"]["body.x"]) > 1.0          # still swinging: a real comparison
    for key in OUTPUTS:
        # 1e-6 m, 1e-6 m/s, 1e-3 N: both runs integrate 100 s at solver.tolerance 1e-9 with
        # different step sequences
        scale = 1e-6 if key.startswith("body.") else 1e-3
        assert final["100 s"][key] == pytest.approx(final["1 s"][key], abs=scale), key


# --------------------------------------------------------------------------------------------
# 24-hour hover of a chain with drag
# --------------------------------------------------------------------------------------------

def test_chain_24_hour_hover_decays_to_periodic_and_stays_rigid(make):
    # 5 segments (so a day takes ~2 s), default tether and body, ISA air with drag, the airship
    # circling slowly (20 m radius, 600 s period: at a 10 s communication step the piecewise
    # quadratic attachment path is off the circle by r w^3 h^3 / 6 = 1e-2 m), started in the
    # equilibrium of a 5 m/s wind that then stops: a 17 m swing that drag must damp. 8640 steps.
    radius, period = 20.0, 600.0

    def scene(s):
        return circle(s, radius=radius, period=period, altitude=3000.0)

    first = scene(0.0)
    first["wind.vx"] = 5.0
    t = make()
    t.initialize(parameters={"tether.segments": 5, "solver.tolerance": 1e-8}, inputs=first)
    t.set_values({"wind.vx": 0.0})
    w = (M0 + MU * L0) * G
    offsets, tensions = [], []
    started = cpu()
    for _ in range(8640):
        o = advance(t, 10.0, scene)
        c = scene(t.time)
        offset = body_pos(o) - np.array([c["airship.x"], 0.0, c["airship.z"]])
        # no drift of the segment lengths over a day (link_tol = 3e-13, seen 6e-14) and never
        # longer than L
        assert o["solver.length_error"] < link_tol(L0 / 5)
        assert np.linalg.norm(offset) <= L0 * (1 + 1e-12)
        assert o["tether.length"] == L0
        offsets.append(offset[[0, 2]])
        tensions.append(o["top.tension"])
    offsets, tensions = np.array(offsets), np.array(tensions)
    assert cpu() - started < 30.0                     # seen 2 s
    per = int(period / 10.0)                                     # steps per circle
    change = np.max(np.abs(offsets[per:] - offsets[:-per]), axis=1)
    # the start really swings (seen 17 m within the first circle) ...
    assert np.max(change[:per]) > 1.0
    # ... and drag damps it to the forced periodic response: in the second half of the day the
    # motion repeats every circle to 1e-6 m (seen 2e-11 m at solver.tolerance 1e-8, set so that
    # the integration error stays far below the check; at the default 1e-6 the repeat is only
    # as good as the 1e-6 x 550 m per-step error allowance: seen 3e-4 m)
    assert np.max(change[len(change) // 2:]) < 1e-6
    # the forced lean is the quasi-static L a / g of the circle's acceleration a = r w^2
    # (0.123 m), within 10 % for the dynamic amplification (~1 %) and the drag of the 0.2 m/s
    # motion (seen 0.1256 m, +2 %)
    accel = radius * (2 * math.pi / period) ** 2
    lean = np.max(np.abs(offsets[-per:, 0]))
    assert lean == pytest.approx(L0 * accel / G, rel=0.1)
    # and the top tension swings by the vertical acceleration: W (1 +- r w^2 / g), to 1 %
    # (seen 2.2366e-4 against 2.2365e-4)
    swing = np.max(np.abs(tensions[len(tensions) // 2:] / w - 1.0))
    assert swing == pytest.approx(accel / G, rel=0.01)


# --------------------------------------------------------------------------------------------
# refusals
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("segments", [1_000_000, 0, -5, MAX_SEGMENTS + 1])
def test_absurd_segment_count_is_refused(make, md_variables, segments):
    t = make()
    t.fmu.setupExperiment(startTime=0.0)
    msg = expect_refusal(t, FMI2_ERROR, t.set_values, {"tether.segments": segments})
    # the log line names the variable, the value and the valid range
    assert "tether.segments" in msg and mentions_number(msg, segments), msg
    assert mentions_number(msg, 1) and mentions_number(msg, MAX_SEGMENTS), msg
    assert float(md_variables["tether.segments"].max) == MAX_SEGMENTS


@pytest.fixture(scope="module")
def md_variables(fmu_path):
    from fmpy import read_model_description
    return {v.name: v for v in read_model_description(fmu_path).modelVariables}


@pytest.mark.parametrize("params, words", [
    ({"body.mass": 0.0, "tether.linear_density": 0.0, "tether.segments": 1},
     ["body.mass", "tether.linear_density"]),
    ({"body.mass": 1.0, "tether.linear_density": 0.0, "tether.segments": 2},
     ["tether.linear_density", "tether.segments"]),
], ids=["no mass at all", "massless inner node"])
def test_massless_chain_is_refused(make, params, words):
    # a chain with a massless free node has no dynamics: refused at fmi2ExitInitializationMode
    t = make()
    t.fmu.setupExperiment(startTime=0.0)
    t.set_values(params)
    t.fmu.enterInitializationMode()
    msg = expect_refusal(t, FMI2_ERROR, t.fmu.exitInitializationMode)
    assert "fmi2ExitInitializationMode" in msg and all(w in msg for w in words), msg


@pytest.mark.parametrize("segments, mode, inputs, budget, h, method", [
    (2000, EQUILIBRIUM, circle(0.0), 50, 1.0, 3),
    (25000, HANGING, {"airship.z": 3000.0}, 5, 0.02, 3),
    (400, EQUILIBRIUM, circle(0.0), 20, 100.0, 2),
], ids=["explicit, 2000 segments, 1 s step, 50 internal steps",
        "explicit, 25000 segments, budget 5", "implicit, 400 segments, 100 s step, budget 20"])
def test_step_beyond_budget_is_discarded_quickly(make, segments, mode, inputs, budget, h, method):
    # A communication step that would need more than solver.max_steps internal steps returns
    # fmi2Discard with a log line saying why and where it stopped, in a bounded time (the
    # budget exists so that one fmi2DoStep can never hang a master), and (issue 10) keeps the
    # last good state: fmi2LastSuccessfulTime is the step's start, the outputs those before.
    t = make()
    t.initialize(parameters={"tether.segments": segments, "init.mode": mode,
                             "solver.max_steps": budget, "solver.method": method},
                 inputs=inputs)
    o = read(t)
    if mode == HANGING:
        # the static weight, exact for the big chain as well (rel 1e-9; seen 3e-12)
        assert o["top.tension"] == pytest.approx((M0 + MU * L0) * G, rel=1e-9)
    started = cpu()
    msg = expect_refusal(t, FMI2_DISCARD, t.fmu.doStep, 0.0, h)
    assert cpu() - started < 5.0                      # seen 0.25 s
    assert "solver.max_steps" in msg and "keeps its state" in msg, msg
    assert t.last_successful_time() == 0.0
    assert read(t) == o
    # the state kept is a good one
    o = read(t, "solver.length_error")
    assert o["solver.length_error"] < link_tol(L0 / segments)
    assert o["tether.min_tension"] > 0.0


def test_work_budget_bounds_a_step_on_a_fine_mesh(make):
    # Issue 10, class 8: solver.max_steps counts internal steps, whose cost grows with the
    # segment count; solver.max_work counts segment evaluations, so a hopeless step ends in
    # fmi2Discard after a bounded amount of work whatever the mesh: here 2000 segments and a
    # budget of 2e6 segment evaluations (1000 evaluations), and the state kept.
    t = make()
    t.initialize(parameters={"tether.segments": 2000, "solver.method": 3,
                             "solver.max_work": 2e6}, inputs=circle(0.0))
    o = read(t)
    state = t.fmu.getFMUstate()
    n0 = t.get_integer("solver.evaluations")[0]
    msg = expect_refusal(t, FMI2_DISCARD, t.fmu.doStep, 0.0, 10.0)
    assert "solver.max_work" in msg and "keeps its state" in msg, msg
    used = t.get_integer("solver.evaluations")[0] - n0
    assert 2e6 / 2000 - 6 <= used <= 2e6 / 2000 + 6     # the budget, to one trial step
    assert t.last_successful_time() == 0.0 and read(t) == o
    # back to stepComplete with the kept state, the budget raised (it is tunable): a short
    # step goes through
    t.fmu.setFMUstate(state)
    t.set(solver__max_work=2e8)
    t.fmu.doStep(0.0, 0.01)


# --------------------------------------------------------------------------------------------
# regressions of bugs this suite found (issue: the extremes)
# --------------------------------------------------------------------------------------------

# A step of the attachment position larger than about a segment used to leave the projection
# unconverged (length error 0.04..0.7, top tension 0.3 N); the chain now moves with the
# attachment's position mismatch before it is projected.
def test_attachment_position_step_keeps_the_chain_rigid_or_is_refused(make):
    # Repro: 500 segments hanging still at z = 3000 m; set airship.x = 5 (a 5 m jump); doStep.
    t = make()
    t.initialize(parameters={"tether.segments": 500}, inputs={"airship.z": 3000.0})
    t.set_values({"airship.x": 5.0})
    airship = np.array([5.0, 0.0, 3000.0])
    n = len(t.log)
    try:
        for _ in range(5):
            o = advance(t, 0.02)
            assert o["solver.length_error"] < 1e-9, o["solver.length_error"]
            assert np.linalg.norm(body_pos(o) - airship) <= L0 * (1 + 1e-9)
    except FMICallException as e:
        # a clear refusal is fine: fmi2Discard or fmi2Error with a log line
        assert e.status in (FMI2_DISCARD, FMI2_ERROR) and len(t.log) > n


# The equilibrium start used a prefix sum per node (O(n^2): 8.6 s at 100000 segments).
def test_equilibrium_start_of_a_large_chain_takes_linear_time(make):
    times = {}
    for mode in (HANGING, HANGING, EQUILIBRIUM):
        t = make(f"mode {mode}")
        t.fmu.setupExperiment(startTime=0.0)
        t.set_values({"tether.segments": 25000, "init.mode": mode})
        t.fmu.enterInitializationMode()
        t.set_values({"airship.z": 3000.0})
        started = cpu()
        t.fmu.exitInitializationMode()
        times[mode] = min(times.get(mode, math.inf), cpu() - started)
        read(t)
        t.close()
    # O(n) work in both (the equilibrium sweep has a few fixed-point iterations per link):
    # 20x the hanging start plus 0.1 s of slack; seen 0.007 s hanging vs 0.58 s equilibrium
    assert times[EQUILIBRIUM] < 20.0 * times[HANGING] + 0.1, times
