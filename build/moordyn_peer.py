"""The seed paper's hover scene through MoorDyn v2 (PyPI `moordyn`), side by side with Tether.fmu.

    .venv/bin/python build/moordyn_peer.py           # full: 600 s scene, about 10 min
    .venv/bin/python build/moordyn_peer.py --quick   # smoke: 60 s scene, about 1.5 min

build/bench.py imports this module and calls run(reference=REFS, quick=QUICK); run returns
{row label: {column: value}} plus "_title" and "_notes" (see build/bench.py's docstring).

The scene: 550 m line, 0.03 kg per 5.5 m, 3 mm, cross-flow drag coefficient 1.2, tangential
0.01 (on pi d), 18 kg end body with CdA 0.05 m2, gravity 9.80665, constant air density 0.9093
(ISA at 3000 m) in both models; the attachment moves on a circle of radius 5 m, period 40 s, in
the x-z plane. MoorDyn applies fluid loads only below its free surface z = 0 and has no rigid
line, so its system is an elastic line (EA 6e5 N, a Dyneema-like 3 mm line) hung below z = 0:
"water" density = the air density, a seabed 1e5 m down, the attachment a Coupled point at
z = -100 m driven through Step(x, xd, t, dt), the body a Free point. Both run the same motion;
they are compared on the body's position relative to the attachment (body - attachment).

MoorDyn-C's conventions, checked in its source (Line.cpp, Point.cpp):
  - transverse drag per length 0.5 rho Cd d |vn| vn, axial 0.5 rho CdAx pi d |vt| vt (as the
    FMU: kn = 0.5 cd_normal d, kt = 0.5 cd_tangential pi d); MoorDyn takes the node velocity
    and the node tangent, the FMU the link mid-point velocity and the link direction: the same
    continuum, different lumping (a discretization difference, gone as segments grow);
  - a point's drag 0.5 rho CdA |v| v, weight (M - rho V) g: Volume 0, so no buoyancy on the body;
  - a line's weight per length (Mass/m - rho pi d^2/4) g: Mass/m is entered as
    0.0054545 + rho pi d^2 / 4 (+0.12 %), so the line weighs what the FMU's does (its inertia is
    then 0.12 % higher; the FMU has no buoyancy);
  - Ca = CaAx = 0 (no added mass; the FMU has none), EI = 0;
  - BA/-zeta < 0 sets the internal damping to -BA times the critical damping of one segment's
    axial mode (MoorDyn's docs recommend a value near critical to damp the discretization's
    segment resonance); the mode it damps has no counterpart in the rigid FMU, and at the
    scene's slow strain rates the damping force is negligible (~1e-4 N).
  - dtM is MoorDyn's internal step (RK2, its default); Step() sub-steps a coupling interval
    with the coupled point moving at the given constant velocity from the given position, so
    each coupling step gets x(t) and the secant velocity (x(t + h) - x(t)) / h: the attachment
    is exact at every coupling point (h = 0.02 s; chord error 6 micrometres).

Start: MoorDyn's own initial-condition solver (the line hanging at rest), then a 20 s lead-in in
which the attachment's vertical velocity ramps smoothly (smoothstep) from 0 to the circle's
initial velocity, ending at the circle's initial position at scene time 0 (an abrupt start would
ring the 18 kg body on the line's axial spring, 0.9 s period, barely damped). The FMU starts from
its steady shape under the initial inputs. The comparison is over the last 200 s (quick: 20 s),
after the start-up transients have decayed; the FMU's sensitivity to its start (hanging vs
equilibrium) is measured and reported alongside.
"""

import contextlib
import math
import os
import shutil
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "python"))
from tether_fmu import Tether  # noqa: E402

# ---- the scene ---------------------------------------------------------------------------
LENGTH = 550.0
SEGMENTS = 100
MU = 0.03 / 5.5            # kg/m
DIAMETER = 0.003           # m
CD_NORMAL = 1.2
CD_TANGENTIAL = 0.01
BODY_MASS = 18.0           # kg
BODY_CDA = 0.05            # m2
G = 9.80665
RHO = 0.9093               # kg/m3, ISA at 3000 m, constant in both models
RADIUS, PERIOD, ALTITUDE = 5.0, 40.0, 3000.0
EA = 6e5                   # N, the elastic peer's axial stiffness (3 mm Dyneema-like line)
ZETA = 0.8                 # MoorDyn segment damping ratio (BA/-zeta = -0.8)
MD_DEPTH = -100.0          # MoorDyn's attachment altitude (below its free surface z = 0)
WATER_DEPTH = 1e5          # MoorDyn's seabed depth
MD_COUPLING = 0.02         # s, MoorDyn coupling step (Step calls)
FMU_STEP = 0.1             # s, FMU communication step (as build/bench.py)
LEAD_IN = 20.0             # s, MoorDyn's lead-in ramp before scene time 0
#: A run whose top tension's second difference between coupling steps ever exceeds this (N)
#: rings: its segment axial mode is not damped at that step (neutrally stable at best). The
#: scene's own tension changes by ~1e-4 N per coupling step; a ringing run shows 10..40 N.
RING_LIMIT = 1.0
DTM_CANDIDATES = [1e-3, 8e-4, 7e-4, 6e-4, 5e-4, 4e-4, 3e-4, 2e-4, 1.5e-4, 1e-4, 5e-5]

FMU_BASE = {"env.atmosphere": 1, "env.air_density": RHO, "env.gravity": G,
            "model.planar": True, "tether.length": LENGTH, "tether.linear_density": MU,
            "tether.diameter": DIAMETER, "tether.cd_normal": CD_NORMAL,
            "tether.cd_tangential": CD_TANGENTIAL, "body.mass": BODY_MASS,
            "body.cd_area": BODY_CDA, "solver.max_steps": 2_000_000}
FMU_INPUTS = ["airship.x", "airship.y", "airship.z", "airship.vx", "airship.vy", "airship.vz",
              "airship.ax", "airship.ay", "airship.az", "wind.vx", "wind.vy", "wind.vz"]
FMU_RECORD = ["body.x", "body.y", "body.z", "top.tension"]

OMEGA = 2.0 * math.pi / PERIOD
AREA = math.pi / 4.0 * DIAMETER ** 2
TOP_TENSION = (BODY_MASS + MU * LENGTH) * G          # static, N
STATIC_STRETCH = LENGTH * 0.5 * (TOP_TENSION + BODY_MASS * G) / EA   # linear tension profile


def circle(t):
    """Attachment position, velocity, acceleration, jerk, snap relative to the circle's centre
    (x-z plane), each a 3-vector."""
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    r, w = RADIUS, OMEGA
    return (np.array([r * c, 0.0, r * s]), np.array([-r * w * s, 0.0, r * w * c]),
            np.array([-r * w * w * c, 0.0, -r * w * w * s]),
            np.array([r * w ** 3 * s, 0.0, -r * w ** 3 * c]),
            np.array([r * w ** 4 * c, 0.0, r * w ** 4 * s]))


def md_top(t):
    """MoorDyn's attachment position at scene time t (t < 0: the lead-in ramp)."""
    if t >= 0.0:
        p = circle(t)[0]
    else:
        tau = min(max((t + LEAD_IN) / LEAD_IN, 0.0), 1.0)
        v0 = circle(0.0)[1]
        # velocity v0 * smoothstep(tau); position integral of it, ending at circle(0) at t = 0
        p = circle(0.0)[0] + v0 * LEAD_IN * (tau ** 3 - 0.5 * tau ** 4 - 0.5)
    return p + np.array([0.0, 0.0, MD_DEPTH])


# ---- MoorDyn -----------------------------------------------------------------------------

def md_input(segments=SEGMENTS, dtm=None, zeta=ZETA):
    """The MoorDyn v2 input file text (dtm None: no dtM line, MoorDyn picks its step from
    CFL = 0.5)."""
    w = MU + RHO * AREA
    p_top = md_top(-LEAD_IN)
    z_body = p_top[2] - LENGTH - STATIC_STRETCH   # a guess; the IC solver settles it
    dt_line = f"{dtm:<12.6g} dtM          - time step (s)\n" if dtm else ""
    return (
        "MoorDyn v2 input: Tether.fmu's hover scene (air as the 'water', all below z = 0)\n"
        "---------------------- LINE TYPES -----------------------------------------------\n"
        "TypeName  Diam    Mass/m        EA      BA/-zeta  EI      Cd    Ca    CdAx  CaAx\n"
        "(name)    (m)     (kg/m)        (N)     (N-s/-)   (N-m^2) (-)   (-)   (-)   (-)\n"
        f"tether    {DIAMETER:<7g} {w:<13.8g} {EA:<7g} {-zeta:<9g} 0       {CD_NORMAL:<5g} 0     "
        f"{CD_TANGENTIAL:<5g} 0\n"
        "---------------------- POINTS ---------------------------------------------------\n"
        "ID  Attachment  X       Y     Z          Mass    Volume  CdA     Ca\n"
        "(#) (word)      (m)     (m)   (m)        (kg)    (m^3)   (m^2)   (-)\n"
        f"1   Coupled     {p_top[0]:<7g} 0     {p_top[2]:<10.6g} 0       0       0       0\n"
        f"2   Free        {p_top[0]:<7g} 0     {z_body:<10.6g} {BODY_MASS:<7g} 0       "
        f"{BODY_CDA:<7g} 0\n"
        "---------------------- LINES ----------------------------------------------------\n"
        "ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  LineOutputs\n"
        "(#) (name)    (#)      (#)      (m)       (-)      (-)\n"
        f"1   tether    2        1        {LENGTH:<9g} {segments:<8d} -\n"
        "---------------------- OPTIONS --------------------------------------------------\n"
        f"{dt_line}"
        "RK2          tScheme      - time integrator (MoorDyn's default)\n"
        f"{G:<12g} g            - gravity (m/s^2)\n"
        f"{RHO:<12g} rho          - 'water' density = air density (kg/m^3)\n"
        f"{WATER_DEPTH:<12g} WtrDpth      - seabed depth (m), far below everything\n"
        "0            writeLog     - no log file\n"
        "1            disableOutput - no console/file output while stepping\n"
        "1            disableOutTime - no time print\n"
        "---------------------- OUTPUTS --------------------------------------------------\n"
        "---------------------- (none; MoorDyn reads up to this header line) --------------\n")


@contextlib.contextmanager
def _quiet(log_path):
    """Sends the C library's stdout/stderr (MoorDyn prints its set-up) to a file."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(log_path, "ab") as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


class _MoorDyn:
    """One MoorDyn instance of the scene in its own folder."""

    def __init__(self, work, segments, dtm, zeta, ic_state=None):
        import moordyn
        import cmoordyn
        self.md, self.c = moordyn, cmoordyn
        self.text = md_input(segments, dtm, zeta)
        os.makedirs(work, exist_ok=True)
        self.path = os.path.join(work, "hover.txt")
        self.log = os.path.join(work, "moordyn.log")
        with open(self.path, "w") as f:
            f.write(self.text)
        p0 = md_top(-LEAD_IN)
        with _quiet(self.log):
            self.s = moordyn.Create(self.path)
            c0 = time.process_time()
            if ic_state is None:
                rc = moordyn.Init(self.s, list(p0), [0.0, 0.0, 0.0])
            else:
                rc = moordyn.Init_NoIC(self.s, list(p0), [0.0, 0.0, 0.0])
                moordyn.Load(self.s, ic_state)
            self.ic_cpu = time.process_time() - c0
        if rc:
            raise RuntimeError(f"MoorDyn Init returned {rc}")
        self.dt = cmoordyn.get_dt(self.s)
        self.cfl = cmoordyn.get_cfl(self.s)
        self.body = moordyn.GetPoint(self.s, 2)

    def save(self, path):
        self.md.Save(self.s, path)

    def close(self):
        with _quiet(self.log):
            self.md.Close(self.s)


def md_step(m, t, h, t_md):
    """One coupling step of MoorDyn instance `m` from scene time t (its own clock `t_md`): the
    coupled point from md_top(t) at the secant velocity to md_top(t + h). Returns (body
    position, attachment at t + h, top tension N); raises FloatingPointError on a non-finite
    state or a tension more than 100 N off the static one (a diverged run)."""
    xa, xb = md_top(t), md_top(t + h)
    f = m.md.Step(m.s, list(xa), list((xb - xa) / h), t_md, h)
    b = np.array(m.md.GetPointPos(m.body))
    tension = math.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2)
    if not (np.all(np.isfinite(b)) and abs(tension - TOP_TENSION) < 100.0):
        raise FloatingPointError("non-finite state or tension off by > 100 N")
    return b, xb, tension


def second_difference(last):
    """|T(k) - 2 T(k-1) + T(k-2)| of the last three top tensions (0 before there are three):
    what RING_LIMIT bounds."""
    return abs(last[2] - 2.0 * last[1] + last[0]) if len(last) == 3 else 0.0


def md_run(work, segments, dtm, duration, zeta=ZETA, ic_state=None, record=True):
    """Runs MoorDyn: IC (or a loaded IC state), lead-in, then `duration` s of the scene.

    Returns dict: status ('ok'; where it diverged, in the lead-in or at a scene time; or that
    it rings), ringing (max second difference of the top tension between coupling steps, N),
    dt, cfl, ic_cpu, cpu (process time of the scene part), simulated, t, rel (body -
    attachment), tension."""
    res = dict(segments=segments, dtm=dtm, zeta=zeta, status="ok")
    try:
        m = _MoorDyn(work, segments, dtm, zeta, ic_state)
    except Exception as e:  # noqa: BLE001
        res.update(status=f"init failed: {str(e).splitlines()[0][:80]}", cpu=np.nan,
                   simulated=0.0, t=np.zeros(0), rel=np.zeros((0, 3)), tension=np.zeros(0))
        return res
    res.update(dt=m.dt, cfl=m.cfl, ic_cpu=m.ic_cpu, input=m.text, instance=m)
    h = MD_COUPLING
    n_lead = int(round(LEAD_IN / h))
    n = int(round(duration / h))
    ts, rel, ten = [], [], []
    last = []            # the last three tensions, for the ringing check
    ringing = 0.0
    t_md = 0.0
    k = -n_lead
    c0 = None
    try:
        with _quiet(m.log):
            for k in range(-n_lead, n):
                if k == 0:
                    c0 = time.process_time()
                    if record:
                        b = np.array(m.md.GetPointPos(m.body))
                        ts.append(0.0)
                        rel.append(b - md_top(0.0))
                        ten.append(np.nan)
                t = k * h
                b, xb, tension = md_step(m, t, h, t_md)
                t_md += h
                last = (last + [tension])[-3:]
                if k >= -n_lead + 5:
                    ringing = max(ringing, second_difference(last))
                if record and k >= 0:
                    ts.append(t + h)
                    rel.append(b - xb)
                    ten.append(tension)
        cpu = time.process_time() - c0 if c0 is not None else 0.0
        done = n * h
    except Exception:  # noqa: BLE001
        cpu = time.process_time() - c0 if c0 is not None else np.nan
        if k < 0:
            res["status"] = f"diverged in the lead-in, after {(k + n_lead + 1) * h:.2f} s"
        else:
            res["status"] = f"diverged at scene t = {(k + 1) * h:.2f} s"
        done = max(k, 0) * h
    if record and len(ten) > 1:
        ten[0] = ten[1]
    if res["status"] == "ok" and ringing > RING_LIMIT:
        res["status"] = (f"finite, but rings: top tension's second difference up to "
                         f"{ringing:.1f} N")
    res.update(ringing=ringing, cpu=cpu, simulated=done, t=np.array(ts),
               rel=np.array(rel).reshape(-1, 3),
               tension=np.array(ten))
    return res


def _close(r):
    m = r.pop("instance", None)
    if m is not None:
        m.close()


def md_stable_step(work, segments, zeta, probe, ic_state, candidates=DTM_CANDIDATES):
    """Tries dtM from the largest candidate down (after the lead-in, `probe` s of the scene);
    returns (largest step that stayed finite and sane, list of probe rows)."""
    rows = []
    for dtm in candidates:
        r = md_run(os.path.join(work, f"probe-{segments}-{zeta}-{dtm:g}"), segments, dtm, probe,
                   zeta=zeta, ic_state=ic_state, record=False)
        _close(r)
        rows.append(r)
        if r["status"] == "ok":
            return dtm, rows
    return None, rows


# ---- the FMU -----------------------------------------------------------------------------

#: The FMU the runs use: run() points it at a private copy (a re-packaging during the run
#: does not change it).
FMU = {"path": None}


def fmu_run(params, stop, step=FMU_STEP):
    """The scene through Tether.fmu at communication step `step`, inputs set at the start of each
    step (position, velocity, acceleration exactly; jerk and snap by
    fmi2SetRealInputDerivatives), as build/bench.py drives it. Returns dict: t, rel (body - attachment), tension, cpu,
    evaluations, status."""
    p = dict(FMU_BASE)
    p.update(params)
    fmu = Tether("moordyn-peer", **({"fmu_path": FMU["path"]} if FMU["path"] else {}))
    f = fmu.fmu
    vin = [fmu.vr(x) for x in FMU_INPUTS]
    vout = [fmu.vr(x) for x in FMU_RECORD]
    vacc = [fmu.vr(x) for x in ("airship.ax", "airship.ay", "airship.az")]
    vder, orders = vacc + vacc, [1, 1, 1, 2, 2, 2]
    centre = np.array([0.0, 0.0, ALTITUDE])

    def values(t):
        pos, vel, acc, jerk, snap = circle(t)
        return [*(pos + centre), *vel, *acc, 0.0, 0.0, 0.0], [*jerk, *snap]

    n = int(round(stop / step))
    t = np.arange(n + 1) * step
    rec = np.full((n + 1, 4), np.nan)
    status, k = "ok", 0
    try:
        v0, _ = values(0.0)
        fmu.initialize(parameters=p, inputs=dict(zip(FMU_INPUTS, v0)))
        rec[0] = f.getReal(vout)
        # As build/bench.py: the inputs tabulated as C arrays before the clock starts, the usual
        # master loop (inputs and their derivatives, fmi2DoStep, outputs) through FMPy's
        # wrappers of the C functions.
        from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference
        table = [values(k * step) for k in range(n + 1)]
        c_in = [(fmi2Real * len(vin))(*[float(x) for x in v]) for v, _ in table]
        c_der = [(fmi2Real * len(d))(*[float(x) for x in d]) for _, d in table]
        c_vin = (fmi2ValueReference * len(vin))(*vin)
        c_vout = (fmi2ValueReference * len(vout))(*vout)
        c_vder = (fmi2ValueReference * len(vder))(*vder)
        c_orders = (fmi2Integer * len(orders))(*orders)
        out = (fmi2Real * len(vout))()
        comp = f.component
        c0 = time.process_time()
        for k in range(1, n + 1):
            f.fmi2SetReal(comp, c_vin, len(vin), c_in[k - 1])
            f.fmi2SetRealInputDerivatives(comp, c_vder, len(vder), c_orders, c_der[k - 1])
            f.fmi2DoStep(comp, fmu.time, step, 1)
            fmu.time += step
            f.fmi2GetReal(comp, c_vout, len(vout), out)
            rec[k] = out
        cpu = time.process_time() - c0
        evaluations = fmu.get_integer("solver.evaluations")[0]
        fmu.close()
    except Exception as e:  # noqa: BLE001
        cpu, evaluations = np.nan, np.nan
        status = f"failed at t = {k * step:g} s: {str(e).splitlines()[0][:80]}"
        try:
            fmu.close(terminate=False)
        except Exception:  # noqa: BLE001
            pass
    top = np.array([circle(x)[0] + centre for x in t])
    return dict(status=status, t=t, rel=rec[:, :3] - top, tension=rec[:, 3], cpu=cpu,
                simulated=stop if status == "ok" else k * step, evaluations=evaluations,
                params=p)


def _reference_from(reference, stop):
    """A usable constant-density hover reference from build/bench.py's REFS (or None), and a
    note on why not."""
    if not reference:
        return None, None, ""
    r = reference.get("hover", reference) if isinstance(reference, dict) else None
    if not isinstance(r, dict) or "time" not in r or "body" not in r:
        return None, None, "the given reference has no hover trajectory"
    p = r.get("parameters", {}) or {}
    t = np.asarray(r["time"], float)
    body = np.asarray(r["body"], float)
    centre = np.array([0.0, 0.0, ALTITUDE])
    top = np.array([circle(x)[0] + centre for x in t])
    given = dict(t=t, rel=body - top, tension=np.asarray(r.get("tension", np.full(len(t), np.nan))),
                 cpu=r.get("cpu_per_s", np.nan) * float(r.get("stop", t[-1] if len(t) else 0)),
                 simulated=float(r.get("stop", t[-1] if len(t) else 0)), status="ok",
                 segments=r.get("segments"), tolerance=r.get("tolerance"), params=p)
    constant = int(p.get("env.atmosphere", 2)) == 1 and abs(float(p.get("env.air_density", 0))
                                                            - RHO) < 1e-3
    if not constant:
        return None, given, ("the given hover reference uses ISA density (env.atmosphere = isa), "
                             "which MoorDyn cannot represent (one constant fluid density)")
    if len(t) == 0 or t[-1] < stop - 1e-9:
        return None, given, "the given reference is shorter than this scene"
    return given, given, ""


# ---- comparison --------------------------------------------------------------------------

def _on(run, times):
    """run's rel and tension interpolated at `times`."""
    t = run["t"]
    rel = np.column_stack([np.interp(times, t, run["rel"][:, i]) for i in range(3)])
    ten = np.interp(times, t, run["tension"])
    return rel, ten


def compare(a, b, times):
    """Differences of run a against run b at `times`: max 3-D |d rel|, its components along
    and across b's tether chord, the mean along-chord offset, max relative tension error."""
    if a["status"] != "ok" or b["status"] != "ok" or len(times) == 0:
        return dict(body=np.nan, radial=np.nan, normal=np.nan, radial_mean=np.nan,
                    tension=np.nan, normal_max_minus_mean_radial=np.nan)
    ra, ta = _on(a, times)
    rb, tb = _on(b, times)
    d = ra - rb
    e = rb / np.linalg.norm(rb, axis=1)[:, None]
    radial = np.sum(d * e, axis=1)
    normal = np.linalg.norm(d - radial[:, None] * e, axis=1)
    shifted = np.linalg.norm(d - np.mean(radial) * e, axis=1)
    return dict(body=float(np.max(np.linalg.norm(d, axis=1))),
                radial=float(np.max(np.abs(radial))), normal=float(np.max(normal)),
                radial_mean=float(np.mean(radial)),
                normal_max_minus_mean_radial=float(np.max(shifted)),
                tension=float(np.nanmax(np.abs(ta - tb) / np.abs(tb))))


def _window(stop, quick):
    w = 20.0 if quick else 200.0
    n = int(round(w / FMU_STEP))
    return np.round(stop - w + np.arange(n + 1) * FMU_STEP, 9)


# ---- the run -----------------------------------------------------------------------------

def run(reference=None, quick=False, overhead=None):
    """Runs the MoorDyn peer and the FMU side by side; returns {row label: {column: value}}
    with "_title" and "_notes" entries (build/bench.py's peer hook). The detailed results
    (errors, costs, probes, the input file, the window's trajectories) are left in LAST.
    `overhead`: the CPU s per simulated s of the FMU's master loop without fmi2DoStep, as the
    caller measured it in the same run (build/bench.py's); with it the notes also give the
    ratio against the FMU alone (its share of the loop)."""
    import moordyn  # noqa: F401  (fail early if it is missing)
    try:
        from importlib.metadata import version
        md_version = version("moordyn")
    except Exception:  # noqa: BLE001
        md_version = "?"
    t_start = time.time()
    load0 = os.getloadavg()
    stop = 60.0 if quick else 600.0
    probe = 10.0 if quick else 30.0
    win = _window(stop, quick)
    work = tempfile.mkdtemp(prefix="moordyn-peer-")
    from tetherfmu import FMU_PATH
    FMU["path"] = os.path.join(work, "Tether.fmu")
    shutil.copyfile(FMU_PATH, FMU["path"])
    D = dict(stop=stop, window=(float(win[0]), float(win[-1])), moordyn_version=md_version,
             overhead=overhead)
    log = []

    def say(msg):
        print(f"  [moordyn-peer {time.time() - t_start:5.0f} s] {msg}", flush=True)
        log.append(msg)

    try:
        # -- references (FMU, constant density)
        ref, given, why = _reference_from(reference, stop)
        if ref is None:
            say("FMU reference: 400 segments, tolerance 1e-9, constant density"
                + (f" ({why})" if why else ""))
            ref = fmu_run({"tether.segments": 400, "solver.tolerance": 1e-9}, stop)
            ref.update(segments=400, tolerance=1e-9)
        D["reference"] = dict(segments=ref.get("segments"), tolerance=ref.get("tolerance"),
                              cpu_per_s=ref["cpu"] / ref["simulated"], note=why)
        fmu100 = fmu_run({"tether.segments": 100, "solver.tolerance": 1e-6}, stop)
        hang = fmu_run({"tether.segments": 100, "solver.tolerance": 1e-6, "init.mode": 2}, stop)
        stretched_len = LENGTH + STATIC_STRETCH
        stretched_p = {"tether.segments": 100, "solver.tolerance": 1e-9,
                       "tether.length": stretched_len,
                       "tether.linear_density": MU * LENGTH / stretched_len}
        stretched = fmu_run(stretched_p, stop)
        # MoorDyn's lead-in ends with the line hanging straight and moving with the attachment:
        # the FMU's hanging start; these isolate the models from their different starts
        stretched_hang = fmu_run(dict(stretched_p, **{"init.mode": 2}), stop)
        say(f"FMU 100 segments: {1e3 * fmu100['cpu'] / stop:.2f} ms CPU / sim s")
        # cheapest FMU settings: a small sweep
        sweep = []

        def sweep_point(n, tol):
            r = fmu_run({"tether.segments": n, "solver.tolerance": tol}, stop)
            if n <= 100:
                # best of two timings (the machine may be shared)
                r["cpu"] = min(r["cpu"], fmu_run({"tether.segments": n,
                                                  "solver.tolerance": tol}, stop)["cpu"])
            r.update(segments=n, tolerance=tol, err=compare(r, ref, win))
            sweep.append(r)
            return r

        for n in (5, 10, 20, 50, 100):
            for tol in (1e-3, 1e-6):
                r = sweep_point(n, tol)
                if (n, tol) == (100, 1e-6):
                    # the same setting twice: keep the lower CPU time (the machine is shared)
                    fmu100["cpu"] = r["cpu"] = min(fmu100["cpu"], r["cpu"])
        say(f"FMU sweep: {len(sweep)} runs")

        # -- MoorDyn: IC state, automatic step, stable step
        ic_path = os.path.join(work, "ic-100.state")
        m = _MoorDyn(os.path.join(work, "ic-100"), SEGMENTS, 4e-4, ZETA)
        m.save(ic_path)
        ic_cpu = m.ic_cpu
        body0 = np.array(m.md.GetPointPos(m.body))
        ic_stretch = float(md_top(-LEAD_IN)[2] - body0[2] - LENGTH)
        m.close()
        say(f"MoorDyn IC (100 segments): {ic_cpu:.1f} s CPU, static stretch {ic_stretch:.4f} m")
        auto = md_run(os.path.join(work, "auto"), SEGMENTS, None, probe, ic_state=ic_path,
                      record=False)
        _close(auto)
        say(f"MoorDyn automatic step (CFL 0.5): dtM = {auto.get('dt', np.nan):.3g} s, "
            f"{auto['status']}")
        dtm, probes = md_stable_step(work, SEGMENTS, ZETA, probe, ic_path)
        for r in probes:
            say(f"  probe dtM = {r['dtm']:g} s: {r['status']}")
        if dtm is None:
            raise RuntimeError("MoorDyn did not stay stable at any candidate dtM")
        # -- the main run at the stable step (falls back to smaller steps if the long run fails)
        i = DTM_CANDIDATES.index(dtm)
        while True:
            main = md_run(os.path.join(work, "main"), SEGMENTS, dtm, stop, ic_state=ic_path)
            _close(main)
            if main["status"] == "ok":
                # best of two timings, as the FMU's
                again = md_run(os.path.join(work, "main-2"), SEGMENTS, dtm, stop,
                               ic_state=ic_path, record=False)
                _close(again)
                if again["status"] == "ok":
                    main["cpu"] = min(main["cpu"], again["cpu"])
            say(f"MoorDyn 100 segments, dtM = {dtm:g} s: {main['status']}, "
                f"{1e3 * main['cpu'] / max(main['simulated'], 1e-9):.1f} ms CPU / sim s")
            if main["status"] == "ok" or i + 1 >= len(DTM_CANDIDATES):
                break
            probes.append(dict(main, dtm=dtm, status=f"{main['status']} (long run)"))
            i += 1
            dtm = DTM_CANDIDATES[i]
        main_text = md_input(SEGMENTS, dtm, ZETA)
        # -- MoorDyn converged runs: same segments at a quarter step; twice the segments
        fine_t = md_run(os.path.join(work, "fine-dt"), SEGMENTS, dtm / 2, stop, ic_state=ic_path)
        _close(fine_t)
        say(f"MoorDyn 100 segments, dtM = {dtm / 2:g} s: {fine_t['status']}")
        conv = md_run(os.path.join(work, "conv"), 2 * SEGMENTS, dtm / 4, stop)
        _close(conv)
        say(f"MoorDyn {2 * SEGMENTS} segments, dtM = {dtm / 4:g} s: {conv['status']} "
            f"(IC {conv.get('ic_cpu', np.nan):.1f} s CPU)")
        # -- damping-ratio sensitivity of the stable step (full run only)
        zeta_rows = []
        if not quick:
            for z in (0.1, 0.3, 1.0):
                d, rows = md_stable_step(work, SEGMENTS, z, probe, ic_path)
                first_bad = [r["dtm"] for r in rows if r["status"] != "ok"]
                zeta_rows.append(dict(zeta=z, stable=d, diverged=min(first_bad) if first_bad
                                      else None))
                say(f"zeta {z}: stable dtM {d}, diverged at {first_bad}")

        # -- comparisons
        e_main_ref = compare(main, ref, win)
        e_main_conv = compare(main, conv, win)
        e_main_finet = compare(main, fine_t, win)
        e_finet_conv = compare(fine_t, conv, win)
        e_conv_ref = compare(conv, ref, win)
        e_main_str = compare(main, stretched, win)
        e_main_hang = compare(main, hang, win)
        e_main_str_hang = compare(main, stretched_hang, win)
        e_conv_str_hang = compare(conv, stretched_hang, win)
        e_conv_str = compare(conv, stretched, win)
        e_100_ref = compare(fmu100, ref, win)
        e_hang = compare(hang, fmu100, win)
        e_str_ref = compare(stretched, ref, win)
        md_cost = main["cpu"] / main["simulated"]
        f100_cost = fmu100["cpu"] / stop

        def cheapest(acc):
            ok = [r for r in sweep if r["status"] == "ok" and np.isfinite(r["err"]["body"])
                  and r["err"]["body"] <= acc]
            return min(ok, key=lambda r: r["cpu"]) if ok else None

        eq_ref = cheapest(e_main_ref["body"])
        eq_self = cheapest(e_main_conv["body"])
        if eq_self is None:
            # finer FMU points only when needed (they are the expensive ones)
            for n, tol in ((200, 1e-6), (400, 1e-6)):
                sweep_point(n, tol)
                eq_self = cheapest(e_main_conv["body"])
                if eq_self is not None:
                    break

        # -- rows for build/bench.py
        rows = {}

        def row(label, r, err, kind_note, **extra):
            sim = r.get("simulated", 0.0) or np.nan
            c = r["cpu"] / sim if sim else np.nan
            rows[label] = dict(
                scene="hover", segments=r.get("segments"), tolerance=r.get("tolerance", ""),
                dtM_s=r.get("dtm", ""), simulated_s=r.get("simulated", np.nan),
                status=r["status"], cpu_s=r["cpu"], cpu_ms_per_sim_s=1e3 * c,
                real_time_factor=1.0 / c if c and np.isfinite(c) and c > 0 else np.nan,
                body_err_m=err["body"] if err else np.nan,
                tension_err_rel=err["tension"] if err else np.nan, note=kind_note, **extra)

        row("MoorDyn auto step (CFL 0.5)", dict(auto, segments=SEGMENTS, dtm=auto.get("dt")),
            None, "MoorDyn's own step from its CFL factor")
        for r in probes:
            if r["status"] != "ok":
                row(f"MoorDyn dtM {r['dtm']:g} s", dict(r, segments=SEGMENTS), None,
                    f"stability probe ({probe:g} s after the lead-in)")
        row(f"MoorDyn 100 seg, dtM {dtm:g} s (stable step)", dict(main, segments=SEGMENTS),
            e_main_ref, "vs the FMU reference",
            body_err_self_m=e_main_conv["body"], ic_cpu_s=main.get("ic_cpu"),
            ringing_N=main.get("ringing"))
        row(f"MoorDyn 100 seg, dtM {dtm / 2:g} s", dict(fine_t, segments=SEGMENTS), compare(
            fine_t, ref, win), "vs the FMU reference", body_err_self_m=e_finet_conv["body"],
            ringing_N=fine_t.get("ringing"))
        row(f"MoorDyn 200 seg, dtM {dtm / 4:g} s (MoorDyn converged)",
            dict(conv, segments=2 * SEGMENTS), e_conv_ref, "vs the FMU reference",
            body_err_self_m=0.0, ic_cpu_s=conv.get("ic_cpu"), ringing_N=conv.get("ringing"))
        row(f"FMU reference ({ref.get('segments')} seg, tol {ref.get('tolerance')})",
            dict(ref), dict(body=0.0, tension=0.0), "constant density 0.9093",
            body_err_self_m=0.0)
        row("FMU 100 seg, tol 1e-6", dict(fmu100, segments=100, tolerance=1e-6), e_100_ref,
            "vs the FMU reference", body_err_self_m=e_100_ref["body"])
        for label, r in (("FMU cheapest within MoorDyn's error vs the reference", eq_ref),
                         ("FMU cheapest within MoorDyn's error vs its own converged run",
                          eq_self)):
            if r is not None:
                row(f"{label}: {r['segments']} seg, tol {r['tolerance']:g}", r, r["err"],
                    "vs the FMU reference", body_err_self_m=r["err"]["body"])
        row(f"FMU 100 seg, length {stretched_len:.3f} m (stretched, mass kept)",
            dict(stretched, segments=100, tolerance=1e-9), e_str_ref,
            "vs the FMU reference (550 m)")

        ratio_ref = md_cost / (eq_ref["cpu"] / stop) if eq_ref else np.nan
        ratio_self = md_cost / (eq_self["cpu"] / stop) if eq_self else np.nan
        ratio_100 = md_cost / f100_cost
        D.update(
            moordyn_input=main_text, stable_dtm=dtm, auto=dict(dt=auto.get("dt"),
                                                                cfl=auto.get("cfl"),
                                                                status=auto["status"]),
            probes=[dict(dtm=r["dtm"], status=r["status"]) for r in probes],
            zeta=zeta_rows, ic_cpu=ic_cpu, ic_stretch=ic_stretch,
            static_stretch=STATIC_STRETCH, costs=dict(
                moordyn=md_cost, moordyn_fine_dt=fine_t["cpu"] / fine_t["simulated"],
                moordyn_converged=conv["cpu"] / conv["simulated"], fmu100=f100_cost,
                fmu_eq_ref=eq_ref["cpu"] / stop if eq_ref else np.nan,
                fmu_eq_self=eq_self["cpu"] / stop if eq_self else np.nan,
                reference=ref["cpu"] / ref["simulated"]),
            errors=dict(main_ref=e_main_ref, main_conv=e_main_conv, main_fine_dt=e_main_finet,
                        fine_dt_conv=e_finet_conv, conv_ref=e_conv_ref,
                        main_stretched=e_main_str, conv_stretched=e_conv_str,
                        main_hanging=e_main_hang, main_stretched_hanging=e_main_str_hang,
                        conv_stretched_hanging=e_conv_str_hang,
                        fmu100_ref=e_100_ref, fmu_hanging_vs_equilibrium=e_hang,
                        stretched_ref=e_str_ref),
            eq_ref=(eq_ref["segments"], eq_ref["tolerance"]) if eq_ref else None,
            eq_self=(eq_self["segments"], eq_self["tolerance"]) if eq_self else None,
            ratios=dict(equal_accuracy_vs_reference=ratio_ref,
                        equal_accuracy_vs_own_converged=ratio_self, same_segments=ratio_100),
            sweep=[dict(segments=r["segments"], tolerance=r["tolerance"],
                        cpu_per_s=r["cpu"] / stop, body_err=r["err"]["body"]) for r in sweep],
            series=dict(t=win, moordyn=_on(main, win)[0], reference=_on(ref, win)[0],
                        moordyn_converged=_on(conv, win)[0]),
            wall=time.time() - t_start, load=(load0[0], os.getloadavg()[0]))
        if given is not None and given is not ref:
            D["errors"]["given_isa_reference_vs_constant"] = compare(given, ref, win)
        rows["_title"] = (f"Hover scene through MoorDyn {md_version} (elastic lumped-mass line, "
                          f"EA {EA:g} N, RK2) beside Tether.fmu, constant density {RHO} kg/m3, "
                          f"{stop:.0f} s; errors over t = {win[0]:.0f}..{win[-1]:.0f} s on "
                          f"body - attachment")
        rows["_notes"] = notes(D)
        LAST.clear()
        LAST.update(D)
        return rows
    finally:
        shutil.rmtree(work, ignore_errors=True)


#: The detailed results of the last run() (a dict).
LAST = {}


def _len(x):
    if x is None or not np.isfinite(x):
        return "-"
    if abs(x) >= 1:
        return f"{x:.3g} m"
    if abs(x) >= 1e-2:
        return f"{100 * x:.3g} cm"
    if abs(x) >= 1e-3:
        return f"{1e3 * x:.3g} mm"
    return f"{x:.2e} m"


def notes(D):
    e, c, r = D["errors"], D["costs"], D["ratios"]
    a = D["auto"]
    probes = ", ".join(f"{p['dtm']:g} s: {p['status']}" for p in D["probes"])
    lines = [
        f"- MoorDyn's automatic step (CFL 0.5 on the segment axial period): dtM = "
        f"{a['dt']:.3g} s, {a['status']}. Probes (RK2, BA/-zeta = -{ZETA}, {SEGMENTS} segments) "
        f"from 1e-3 s down: {probes}. Stable step used: dtM = {D['stable_dtm']:g} s.",
    ]
    if D["zeta"]:
        lines.append("- Stable dtM against the segment damping ratio: " + "; ".join(
            f"zeta {z['zeta']}: {z['stable']:g} s ({z['diverged']:g} s diverged or rang)"
            if z["stable"] and z["diverged"] else f"zeta {z['zeta']}: {z['stable']} s"
            for z in D["zeta"]) + f"; zeta {ZETA}: {D['stable_dtm']:g} s.")
    lines += [
        f"- MoorDyn cost at its stable step: {1e3 * c['moordyn']:.1f} ms CPU per simulated s "
        f"({1 / c['moordyn']:.0f}x real time), plus {D['ic_cpu']:.1f} s CPU for its initial "
        f"condition; at dtM/2: {1e3 * c['moordyn_fine_dt']:.1f} ms/s; 200 segments at dtM/4 "
        f"(its converged run): {1e3 * c['moordyn_converged']:.1f} ms/s. The FMU at 100 segments, "
        f"tolerance 1e-6: {1e3 * c['fmu100']:.2f} ms/s ({1 / c['fmu100']:.0f}x real time); its "
        f"reference: {1e3 * c['reference']:.1f} ms/s. (Both through Python: MoorDyn's Step "
        f"every {MD_COUPLING} s, the FMU's doStep every {FMU_STEP} s; CPU = process time of "
        f"the stepping loop, best of two for the MoorDyn run and the FMU sweep; load average "
        f"{D['load'][0]:.1f} at the start, {D['load'][1]:.1f} at the end, on "
        f"{os.cpu_count()} CPUs.)",
        f"- MoorDyn against the FMU reference (rigid links, converged): max |d(body - "
        f"attachment)| = {_len(e['main_ref']['body'])}; along the tether "
        f"{_len(e['main_ref']['radial'])} (mean {_len(e['main_ref']['radial_mean'])}), across "
        f"{_len(e['main_ref']['normal'])}; its converged run: {_len(e['conv_ref']['body'])} "
        f"(mean along {_len(e['conv_ref']['radial_mean'])}). Top tension within "
        f"{100 * e['main_ref']['tension']:.2f} %.",
        f"- MoorDyn against its own converged run (200 segments, dtM/4): "
        f"{_len(e['main_conv']['body'])}; of which the time step (100 segments, dtM vs dtM/2): "
        f"{_len(e['main_fine_dt']['body'])}, the segments (100 at dtM/2 vs 200 at dtM/4): "
        f"{_len(e['fine_dt_conv']['body'])}.",
        f"- Elastic against rigid: the line's static stretch is {_len(D['ic_stretch'])} "
        f"(MoorDyn's initial condition; L (T_top + T_body) / (2 EA) = "
        f"{_len(D['static_stretch'])}), so the elastic body hangs that much further from the "
        f"attachment: the agreement with a rigid model cannot be better than about "
        f"{_len(D['static_stretch'])} along the tether. Removing the mean along-tether offset "
        f"leaves {_len(e['main_ref']['normal_max_minus_mean_radial'])}; against a rigid FMU run "
        f"of the stretched length ({LENGTH + STATIC_STRETCH:.3f} m, same mass) MoorDyn differs "
        f"by {_len(e['main_stretched']['body'])} (its converged run by "
        f"{_len(e['conv_stretched']['body'])}), and that run differs from the 550 m reference "
        f"by {_len(e['stretched_ref']['body'])}. MoorDyn's lead-in ends like the FMU's hanging "
        f"start (straight down, moving with the attachment): against the FMU started hanging "
        f"(100 segments) MoorDyn differs by {_len(e['main_hanging']['body'])}, against the "
        f"stretched rigid run started hanging by {_len(e['main_stretched_hanging']['body'])} "
        f"(its converged run by {_len(e['conv_stretched_hanging']['body'])}): what is left of "
        f"elastic against rigid once the mean stretch and the start are matched.",
        f"- The FMU at 100 segments, tolerance 1e-6, is {_len(e['fmu100_ref']['body'])} from its "
        f"reference; its start (hanging vs steady shape) changes the window by "
        f"{_len(e['fmu_hanging_vs_equilibrium']['body'])}, a measure of what the two "
        f"models' different starts contribute.",
    ]
    if e["fmu_hanging_vs_equilibrium"]["body"] > 0.01:
        lines.append("- The window is still inside the start-up transient (the FMU's two starts "
                     "differ by more than 1 cm there): the errors against the reference above "
                     "measure the different starts, not the models; the full 600 s run is the "
                     "comparison.")
    if D["eq_ref"]:
        lines.append(
            f"- Equal accuracy against the reference ({_len(e['main_ref']['body'])}): cheapest "
            f"FMU point {D['eq_ref'][0]} segments, tolerance {D['eq_ref'][1]:g}, "
            f"{1e3 * c['fmu_eq_ref']:.2f} ms/s: MoorDyn costs {r['equal_accuracy_vs_reference']:.0f}"
            f"x as much (but its error there is the elastic stretch, not a numerical one).")
    if D["eq_self"]:
        lines.append(
            f"- Equal numerical accuracy (each against its own converged run, "
            f"{_len(e['main_conv']['body'])}): cheapest FMU point {D['eq_self'][0]} segments, "
            f"tolerance {D['eq_self'][1]:g}, {1e3 * c['fmu_eq_self']:.2f} ms/s: MoorDyn costs "
            f"{r['equal_accuracy_vs_own_converged']:.0f}x as much.")
        o = D.get("overhead")
        if o is not None and np.isfinite(o) and 0.0 < o < c["fmu_eq_self"]:
            lines.append(
                f"- The same against the FMU alone (its share of the loop: the loop's FMI/Python "
                f"overhead, {1e3 * o:.3f} ms/s measured in this run, subtracted from "
                f"{1e3 * c['fmu_eq_self']:.2f}): MoorDyn costs "
                f"{c['moordyn'] / (c['fmu_eq_self'] - o):.0f}x as much (MoorDyn's own figure "
                f"keeps its Python Step calls, 50 per simulated s).")
    else:
        lines.append(f"- Equal numerical accuracy: no FMU point in the sweep reaches MoorDyn's "
                     f"{_len(e['main_conv']['body'])}.")
    lines.append(f"- Same discretization (100 segments; FMU tol 1e-6, MoorDyn at its stable "
                 f"step): MoorDyn costs {r['same_segments']:.1f}x as much as the FMU.")
    if "given_isa_reference_vs_constant" in e:
        lines.append(f"- The benchmark's hover reference (ISA density) differs from this "
                     f"constant-density reference by "
                     f"{_len(e['given_isa_reference_vs_constant']['body'])} in the window (the "
                     f"density model alone moves the body that much).")
    lines.append("\nMoorDyn input file of the stable run:\n\n```\n" + D["moordyn_input"] + "```")
    return "\n".join(lines)


def main():
    quick = "--quick" in sys.argv[1:]
    t0 = time.time()
    rows = run(quick=quick)
    title, note, data = rows.pop("_title"), rows.pop("_notes"), LAST
    print("\n" + title + "\n")
    cols = ["segments", "tolerance", "dtM_s", "status", "cpu_ms_per_sim_s", "real_time_factor",
            "body_err_m", "body_err_self_m", "tension_err_rel"]
    head = ["run"] + cols
    table = [head]
    for label, row in rows.items():
        cells = [label]
        for k in cols:
            v = row.get(k, "")
            if isinstance(v, float):
                v = "-" if not np.isfinite(v) else f"{v:.4g}"
            cells.append(str(v))
        table.append(cells)
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    for i, r in enumerate(table):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    print("\n" + note)
    print(f"\nFMU sweep (segments, tolerance: ms CPU / sim s, body error vs reference):")
    for s in data["sweep"]:
        print(f"  {s['segments']:4d}  {s['tolerance']:7.0e}  {1e3 * s['cpu_per_s']:8.3f}  "
              f"{_len(s['body_err'])}")
    print(f"\nwall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
