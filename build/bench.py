"""Accuracy against cost of Tether.fmu: a benchmark, not part of the test suite.

    build/bench            # full run, about 15 min on 2 cores
    build/bench --quick    # smoke run, about 1 min

Every run goes through the packaged FMU (a private copy of target/fmu/Tether.fmu in out/bench/,
so a re-packaging by someone else during the run does not change it) with FMPy's FMU2Slave, a
communication step of 0.1 s, and the usual master loop: at the start of every step all inputs
set in one fmi2SetReal call (the airship position, velocity and acceleration exactly; for the
circle scenes also jerk and snap through fmi2SetRealInputDerivatives, so the attachment follows
its path to O(h^5) inside a step), fmi2DoStep, then four outputs got in one fmi2GetReal call.
The scene inputs are tabulated before the clock starts (the master's own work is not timed).

Scenes
  hover    the seed paper's planar hover: model.planar = true, 550 m, airship on a circle of
           radius 5 m and period 40 s in the x-z plane at 3000 m (600 s; quick 120 s)
  station  spatial station keeping: airship on a 2 m circle of period 60 s in the horizontal
           plane at 3000 m, wind 10 m/s along x (300 s; quick 60 s)
  tow      steady tow: airship at 15 m/s along x at 3000 m, equilibrium start, then a 1 m/s
           head-wind gust step (wind.vx = -1 m/s) from t = 10 s (120 s; quick 40 s)
  drop     the drop of build/drop.py (its schedule, station and winch parameters): payout from
           a short hanging tether to 550 m; the grid's segment count N is the final one, set
           through the nominal segment length 550/N m: N >= 100 start, as drop.py, at 5.5 m in
           N/100 segments; N < 100 cannot (the nominal segment would be longer than the start)
           and start at 550/N m in 1 segment (120 s; quick 60 s)

For each point (segments, tolerance): CPU time per simulated second (time.process_time around
the stepping loop only), evaluations per simulated second (solver.evaluations), and errors
against a converged reference (many segments, tight tolerance) at every communication point:
body position error max |body - ref| (m) and top-tension error max |T - Tref| / |Tref|.
The FMI/Python overhead is measured per scene by the same loop with fmi2DoStep left out, and by
a 1-segment tether.

Outputs in out/bench/ (--quick: out/bench/quick/): bench.csv (all points), bench.md (tables,
recommendations, headline), pareto.png (error against cost), scaling.png (cost against segment
count). The points the recommendations and the headline rest on are timed again one at a time
after the grid (which runs --jobs workers side by side).

MoorDyn peer hook (--no-peer skips it): if build/moordyn_peer.py exists, it is imported and
called as
    moordyn_peer.run(reference=REFS, quick=QUICK)
REFS maps scene name -> dict with keys
    time (K,), body (K, 3), tension (K,)      the reference trajectory at communication points
    winch_rate (K,)                          winch.rate set before each step (drop; else zeros)
    segments, tolerance, step, stop          the reference's settings
    parameters                               FMU parameters of the reference run (dict)
    inputs                                   callable t -> dict of FMU input values (airship,
                                             wind) at time t (the drop's winch rate is in
                                             winch_rate, since it depends on the state)
    description                              one line of text
    cpu_per_s                                the FMU's CPU s per simulated s at the reference
    grid                                     list of this scene's grid rows (dicts, as in
                                             bench.csv) to compare against
It returns a dict {row label: {column: value}} (a "_notes" entry, if any, a string printed
under the table; an optional "_title"); bench.md shows it as one table with the union of the
columns, and bench.csv gets the rows with kind "moordyn". Without the module (or if it fails)
the section says so and the run goes on.
"""

import argparse
import os

# One BLAS thread: OpenBLAS's idle worker threads spin and would count as CPU time of the
# process that is timing the FMU (process_time covers all its threads).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import csv  # noqa: E402
import datetime  # noqa: E402
import hashlib  # noqa: E402
import importlib  # noqa: E402
import multiprocessing as mp  # noqa: E402
import platform  # noqa: E402
import shutil
import sys
import time
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "python"))
sys.path.insert(0, HERE)
from tether_fmu import Tether  # noqa: E402
from tetherfmu import ROOT  # noqa: E402
import drop  # noqa: E402

OUT = os.path.join(ROOT, "out", "bench")
FMU_COPY = os.path.join(OUT, "Tether.fmu")
STEP = 0.1
G = 9.80665
# solver.method items: the grid runs the default (auto: the implicit Rosenbrock-W integrator
# wherever the explicit one's stability bound is below the step); references, their
# convergence runs and the "explicit" family use Dormand-Prince 5(4), which resolves every mode.
METHOD_AUTO, METHOD_IMPLICIT, METHOD_EXPLICIT = 1, 2, 3
EXPLICIT_TOL = 1e-5

AIRSHIP = ["airship.x", "airship.y", "airship.z", "airship.vx", "airship.vy", "airship.vz",
           "airship.ax", "airship.ay", "airship.az"]
WIND = ["wind.vx", "wind.vy", "wind.vz"]
RECORD = ["body.x", "body.y", "body.z", "top.tension"]


# ---------------------------------------------------------------------------------------------
# Scenes: each gives the inputs at time t (12 values: airship 9, wind 3) and, for the circle
# scenes, the attachment jerk and snap (3 each) for the step from t.

def circle_motion(t, radius, period, axes, altitude=3000.0):
    """Circle in the plane of `axes` (two of 0, 1, 2) around (0, 0, altitude): p, v, a, j, s."""
    w = 2.0 * np.pi / period
    c, s = np.cos(w * t), np.sin(w * t)
    p, v, a = np.zeros(3), np.zeros(3), np.zeros(3)
    j, sn = np.zeros(3), np.zeros(3)
    p[2] = altitude
    i, k = axes
    r = radius
    p[i] += r * c
    p[k] += r * s
    v[i], v[k] = -r * w * s, r * w * c
    a[i], a[k] = -r * w * w * c, -r * w * w * s
    j[i], j[k] = r * w ** 3 * s, -r * w ** 3 * c
    sn[i], sn[k] = r * w ** 4 * c, r * w ** 4 * s
    return p, v, a, j, sn


def hover_inputs(t):
    p, v, a, j, s = circle_motion(t, 5.0, 40.0, (0, 2))
    return [*p, *v, *a, 0.0, 0.0, 0.0], [*j, *s]


def station_inputs(t):
    p, v, a, j, s = circle_motion(t, 2.0, 60.0, (0, 1))
    return [*p, *v, *a, 10.0, 0.0, 0.0], [*j, *s]


TOW_SPEED, GUST, GUST_TIME = 15.0, -1.0, 10.0


def tow_inputs(t):
    wind = GUST if t >= GUST_TIME - 1e-9 else 0.0
    return [TOW_SPEED * t, 0.0, 3000.0, TOW_SPEED, 0.0, 0.0, 0.0, 0.0, 0.0, wind, 0.0, 0.0], None


def drop_inputs(t):
    st = drop.STATION
    return [st.get("airship.x", 0.0), st.get("airship.y", 0.0), st.get("airship.z", 0.0),
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            st.get("wind.vx", 0.0), st.get("wind.vy", 0.0), st.get("wind.vz", 0.0)], None


def drop_parameters(n):
    target = drop.TARGET
    if n >= 100 and n % 100 == 0:
        length, segments = drop.PARAMETERS.get("tether.length", 5.5), n // 100
    else:
        length, segments = target / n, 1
    p = dict(drop.PARAMETERS)
    p["tether.length"] = length
    p["tether.segments"] = segments
    p["winch.min_length"] = min(drop.PARAMETERS.get("winch.min_length", 1.0), 0.5 * length)
    return p


SCENES = {
    "hover": dict(
        title="paper's planar hover (5 m circle, 40 s, x-z plane, 3000 m)",
        params=lambda n: {"tether.segments": n, "model.planar": True},
        inputs=hover_inputs, stop=(600.0, 120.0), schedule=None),
    "station": dict(
        title="spatial station keeping (2 m horizontal circle, 60 s, wind 10 m/s along x)",
        params=lambda n: {"tether.segments": n, "model.planar": False},
        inputs=station_inputs, stop=(300.0, 60.0), schedule=None),
    "tow": dict(
        title="steady tow at 15 m/s along x, head-wind gust step of 1 m/s at 10 s (spatial)",
        params=lambda n: {"tether.segments": n, "model.planar": False},
        inputs=tow_inputs, stop=(120.0, 40.0), schedule=None),
    "drop": dict(
        title="drop of build/drop.py: payout to 550 m, final segment count N (spatial)",
        params=drop_parameters, inputs=drop_inputs, stop=(120.0, 60.0),
        schedule=lambda fmu: drop.drop_rate(fmu)),
}


# ---------------------------------------------------------------------------------------------
# One run.

def run_point(task):
    """Runs one scene at one setting. task: dict with scene, n, tol, stop, budget, kind, and
    optional extra (parameter overrides) and nostep (leave fmi2DoStep out: the overhead)."""
    sc = SCENES[task["scene"]]
    n, tol, stop = task["n"], task["tol"], task["stop"]
    params = dict(sc["params"](n))
    params["solver.tolerance"] = tol
    params["solver.max_steps"] = task.get("max_steps", 2_000_000)
    params["solver.method"] = task.get("method", METHOD_AUTO)
    params.update(task.get("extra", {}))
    nostep = task.get("nostep", False)
    res = dict(task)
    res.pop("extra", None)
    res["label"] = task.get("label", "")
    try:
        fmu = Tether(f"{task['scene']}-{n}", fmu_path=FMU_COPY)
    except Exception as e:  # noqa: BLE001
        res.update(status=f"instantiate: {e}", cpu=np.nan, evaluations=np.nan, steps=0)
        return res
    status = "ok"
    vin = [fmu.vr(x) for x in AIRSHIP + WIND]
    vout = [fmu.vr(x) for x in RECORD]
    vrate = fmu.vr("winch.rate")
    vacc = [fmu.vr(x) for x in ("airship.ax", "airship.ay", "airship.az")]
    vder = vacc + vacc
    orders = [1, 1, 1, 2, 2, 2]
    f = fmu.fmu
    steps = int(round(stop / STEP))
    t_rec = np.full(steps + 1, np.nan)
    rec = np.full((steps + 1, len(RECORD)), np.nan)
    rates = np.zeros(steps + 1)
    schedule = sc["schedule"]
    k = 0
    try:
        values, _ = sc["inputs"](0.0)
        fmu.initialize(parameters=params, inputs=dict(zip(AIRSHIP + WIND, values)))
        t_rec[0] = 0.0
        rec[0] = f.getReal(vout)
        budget = task.get("budget", np.inf)
        # The scene's inputs are the master's work, not the FMU's: tabulated before the clock
        # starts, as the C arrays the FMI calls take (the calls go through FMPy's wrappers of
        # the C functions, which check every status, without its per-call list conversions).
        from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference
        table = [sc["inputs"](k * STEP) for k in range(steps + 1)]
        c_in = [(fmi2Real * len(vin))(*[float(x) for x in v]) for v, _ in table]
        c_der = [None if d is None else (fmi2Real * len(d))(*[float(x) for x in d])
                 for _, d in table]
        c_vin = (fmi2ValueReference * len(vin))(*vin)
        c_vout = (fmi2ValueReference * len(vout))(*vout)
        c_vder = (fmi2ValueReference * len(vder))(*vder)
        c_orders = (fmi2Integer * len(orders))(*orders)
        c_vrate = (fmi2ValueReference * 1)(vrate)
        c_rate = (fmi2Real * 1)()
        out = (fmi2Real * len(vout))()
        comp = f.component
        set_real, get_real, set_der = f.fmi2SetReal, f.fmi2GetReal, f.fmi2SetRealInputDerivatives
        do_step = f.fmi2DoStep
        c0 = time.process_time()
        for k in range(1, steps + 1):
            # The usual master loop: inputs at the step's start (with their derivatives),
            # fmi2DoStep, outputs at its end.
            set_real(comp, c_vin, len(vin), c_in[k - 1])
            if c_der[k - 1] is not None:
                set_der(comp, c_vder, len(vder), c_orders, c_der[k - 1])
            if schedule is not None:
                rate = schedule(fmu)
                c_rate[0] = rate
                set_real(comp, c_vrate, 1, c_rate)
                rates[k - 1] = rate
            if not nostep:
                do_step(comp, fmu.time, STEP, 1)
            fmu.time += STEP
            get_real(comp, c_vout, len(vout), out)
            rec[k] = out
            t_rec[k] = k * STEP
            if k % 20 == 0 and time.process_time() - c0 > budget:
                status = "budget"
                break
        cpu = time.process_time() - c0
        evaluations = fmu.get_integer("solver.evaluations")[0]
        length_error = float(fmu.get("solver.length_error")[0])
        fmu.close()
    except Exception as e:  # noqa: BLE001
        cpu = time.process_time() - c0 if "c0" in locals() else np.nan
        status = f"failed at t={k * STEP:g}: {str(e).splitlines()[0][:80]}"
        msgs = [m for s, _, m in fmu.log if s >= 2]
        if msgs:
            status += f" ({msgs[-1][:100]})"
        evaluations, length_error = np.nan, np.nan
        try:
            fmu.close(terminate=False)
        except Exception:  # noqa: BLE001
            pass
    done = k if status != "ok" else steps
    res.update(status=status, cpu=cpu, evaluations=evaluations, length_error=length_error,
               steps=done, simulated=done * STEP, t=t_rec[:done + 1], rec=rec[:done + 1],
               rates=rates[:done + 1])
    return res


def errors(res, ref):
    """(max body position error m, max relative top-tension error) of res against ref, over the
    communication points both have."""
    if "rec" not in res or "rec" not in ref:
        return np.nan, np.nan
    m = min(len(res["rec"]), len(ref["rec"]))
    if res["status"] != "ok" or m < 2:
        return np.nan, np.nan
    a, b = res["rec"][:m], ref["rec"][:m]
    body = float(np.max(np.linalg.norm(a[:, :3] - b[:, :3], axis=1)))
    # relative to the reference's tension at that time, floored at a tenth of its mean (the
    # drop's reference goes nearly slack for moments: see the note in the drop's section)
    floor = max(0.1 * float(np.mean(np.abs(b[:, 3]))), 1e-300)
    tension = float(np.max(np.abs(a[:, 3] - b[:, 3]) / np.maximum(np.abs(b[:, 3]), floor)))
    return body, tension


def per_s(res, key):
    s = res.get("simulated", 0.0)
    return res[key] / s if s else np.nan


# ---------------------------------------------------------------------------------------------
# Plans.

def plan(quick):
    if quick:
        return dict(segments=[10, 50, 100], tolerances=[1e-3, 1e-6], ref=(400, 1e-9),
                    budget=60.0,
                    scaling=[10, 25, 50, 100, 200, 400, 800], scaling_budget=6.0,
                    options_stop=30.0, options_repeats=1)
    return dict(segments=[5, 10, 25, 50, 100, 200, 400], tolerances=[1e-3, 1e-5, 1e-7, 1e-9],
                ref=(800, 1e-10), budget=300.0,
                scaling=[10, 25, 50, 100, 200, 400, 800, 1600, 3200, 6400, 12800],
                scaling_budget=40.0,
                options_stop=120.0, options_repeats=3)


def cost_guess(task):
    """Rough CPU seconds, to start the long runs first."""
    n = task["n"]
    sp = 1.0 if SCENES[task["scene"]]["params"](1).get("model.planar", False) else 2.0
    if task.get("method", METHOD_AUTO) == METHOD_EXPLICIT:
        return task["stop"] * (3e-4 + sp * 4e-7 * n * n * (1 + 0.1 * -np.log10(task["tol"])))
    return task["stop"] * (3e-4 + sp * 5e-6 * n * (1 + 0.3 * -np.log10(task["tol"])))


def run_all(tasks, jobs, what):
    tasks = sorted(tasks, key=cost_guess, reverse=True)
    out = []
    t0 = time.time()
    if jobs > 1:
        with mp.get_context("fork").Pool(jobs, maxtasksperchild=4) as pool:
            for i, r in enumerate(pool.imap_unordered(run_point, tasks), 1):
                out.append(r)
                progress(what, i, len(tasks), r, t0)
    else:
        for i, task in enumerate(tasks, 1):
            r = run_point(task)
            out.append(r)
            progress(what, i, len(tasks), r, t0)
    return out


def progress(what, i, total, r, t0):
    """One line per finished run: how many of how many, the time so far and an estimate of
    the time left (the runs go longest first, so the estimate errs high)."""
    elapsed = time.time() - t0
    print(f"  [{what} {i}/{total} {elapsed:5.0f} s, ~{elapsed * (total - i) / i:4.0f} s left] "
          f"{r['scene']:7s} {r['kind']:11s} "
          f"n={r['n']:<5d} tol={r['tol']:.0e} {r['simulated']:6.1f} s sim, "
          f"{1e3 * per_s(r, 'cpu'):9.3f} ms CPU/s  {r['status']}", flush=True)


# ---------------------------------------------------------------------------------------------
# Formatting.

def fmt(x, spec=".3g"):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return format(x, spec)


def fmt_len(x):
    if x is None or not np.isfinite(x):
        return "-"
    if x >= 1:
        return f"{x:.3g} m"
    if x >= 1e-2:
        return f"{100 * x:.3g} cm"
    if x >= 1e-3:
        return f"{1e3 * x:.3g} mm"
    return f"{x:.2e} m"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def machine():
    model = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return os.cpu_count(), model


def git_state():
    import subprocess
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "src"],
                               cwd=ROOT, text=True, capture_output=True).stdout.strip()
        return f"commit {head}" + (" with uncommitted changes in src/" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "an unknown revision"


def slope(ns, costs, lo=25, hi=12800):
    ns, costs = np.asarray(ns, float), np.asarray(costs, float)
    m = (ns >= lo) & (ns <= hi) & np.isfinite(costs) & (costs > 0)
    if m.sum() < 2:
        return np.nan, None
    p = np.polyfit(np.log(ns[m]), np.log(costs[m]), 1)
    return float(p[0]), p


# ---------------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs and a small grid (~1 min)")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="parallel worker processes for the grid (default: min(2, nproc)); "
                         "the scaling and model-option timings always run one at a time")
    ap.add_argument("--scenes", default=",".join(SCENES), help="comma-separated subset")
    ap.add_argument("--no-peer", action="store_true",
                    help="skip the MoorDyn peer comparison (build/moordyn_peer.py)")
    args = ap.parse_args()
    quick = args.quick
    P = plan(quick)
    scenes = [s for s in args.scenes.split(",") if s]
    global OUT, FMU_COPY
    if quick:  # the smoke run keeps its own files, so it never overwrites a full run's
        OUT = os.path.join(OUT, "quick")
        FMU_COPY = os.path.join(OUT, "Tether.fmu")
    os.makedirs(OUT, exist_ok=True)
    shutil.copyfile(os.path.join(ROOT, "target", "fmu", "Tether.fmu"), FMU_COPY)
    with open(FMU_COPY, "rb") as fh:
        fmu_hash = hashlib.sha256(fh.read()).hexdigest()[:16]
    started = datetime.datetime.now()
    rev = git_state()
    wall0 = time.time()
    nproc, cpu_model = machine()
    load0 = os.getloadavg()
    mode = "quick" if quick else "full"
    print(f"bench ({mode}): {nproc} CPUs ({cpu_model}), FMU {fmu_hash}, step {STEP} s, "
          f"{args.jobs} job(s)")

    nref, tref = P["ref"]
    # ---- grid, references, overhead
    tasks = []
    for s in scenes:
        stop = SCENES[s]["stop"][1 if quick else 0]
        base = dict(scene=s, stop=stop, budget=P["budget"])
        for n in P["segments"]:
            for tol in P["tolerances"]:
                tasks.append(dict(base, n=n, tol=tol, kind="grid"))
            tasks.append(dict(base, n=n, tol=EXPLICIT_TOL, kind="explicit",
                              method=METHOD_EXPLICIT, label="explicit"))
        big = dict(base, budget=np.inf, method=METHOD_EXPLICIT)
        tasks.append(dict(big, n=nref, tol=tref, kind="reference"))
        tasks.append(dict(big, n=nref // 2, tol=tref, kind="conv-n"))
        tasks.append(dict(big, n=nref, tol=tref * 10, kind="conv-tol"))
        tasks.append(dict(base, n=1, tol=1e-6, kind="overhead-1"))
        tasks.append(dict(base, n=1, tol=1e-6, kind="overhead-io", nostep=True))
        if s == "hover":
            tasks.append(dict(base, n=100, tol=tref, kind="ref-n100", method=METHOD_EXPLICIT))
    print(f"grid: {len(tasks)} runs")
    results = run_all(tasks, args.jobs, "grid")

    by = {}
    for r in results:
        by.setdefault(r["scene"], []).append(r)
    refs = {s: next(r for r in by[s] if r["kind"] == "reference") for s in scenes}
    for r in results:
        ref = refs[r["scene"]]
        if r["kind"] == "ref-n100":
            r["body_err"], r["tension_err"] = errors(r, ref)
        elif r is ref:
            r["body_err"], r["tension_err"] = 0.0, 0.0
        else:
            r["body_err"], r["tension_err"] = errors(r, ref)
    # hover at 100 segments against its own converged time integration
    same_n = {}
    if "hover" in by:
        r100 = next(r for r in by["hover"] if r["kind"] == "ref-n100")
        for r in by["hover"]:
            if r["kind"] == "grid" and r["n"] == 100:
                same_n[r["tol"]] = errors(r, r100)

    # ---- the points the recommendations and headline (a) rest on, timed again one at a time
    # (the grid runs --jobs workers side by side, which slows each on a 2-CPU machine)
    picks = {}
    for s in scenes:
        grid = [r for r in by[s] if r["kind"] == "grid"]
        for acc in ACCURACIES:
            b = cheapest(grid, acc[0])
            if b is not None:
                picks[id(b)] = b
        if s == "hover":
            for r in [r for r in grid if r["n"] == 100]:
                picks[id(r)] = r
    retimed = []
    print(f"re-timing {len(picks)} points one at a time")
    t0 = time.time()
    for r in sorted(picks.values(), key=lambda r: (r["scene"], r["n"], -r["tol"])):
        q = None
        for _ in range(P["options_repeats"]):  # best of the repeats: noise only adds
            x = run_point(dict(scene=r["scene"], n=r["n"], tol=r["tol"], stop=r["stop"],
                               kind="retime"))
            if q is None or (x["status"] == "ok" and x["cpu"] < q["cpu"]):
                q = x
        r["cpu_alone"] = per_s(q, "cpu") if q["status"] == "ok" else np.nan
        q["body_err"], q["tension_err"] = errors(q, refs[r["scene"]])
        retimed.append(q)
        progress("retime", len(retimed), len(picks), q, t0)

    # ---- scaling (serial)
    scaling = []
    if "hover" in scenes:
        print("scaling: planar hover, tol 1e-6")
        t0 = time.time()
        for n in P["scaling"]:
            base = dict(scene="hover", n=n, tol=1e-6, kind="scaling")
            if n <= 50:
                stop = 60.0 if not quick else 20.0
            else:
                # probe 1 s, then as many seconds (<= 20) as the budget allows
                probe = run_point(dict(base, stop=1.0, kind="probe"))
                c = per_s(probe, "cpu")
                stop = 20.0 if quick is False else 10.0
                if np.isfinite(c) and c > 0:
                    stop = float(np.clip(np.floor(P["scaling_budget"] / c), 2.0, stop))
            r = run_point(dict(base, stop=stop, budget=3 * P["scaling_budget"]))
            r["body_err"] = r["tension_err"] = np.nan
            scaling.append(r)
            progress("scaling", len(scaling), len(P["scaling"]), r, t0)

    # ---- model only what the scene requires (serial, best of repeats)
    options = []
    if "hover" in scenes:
        print("model options: planar hover, 100 segments, tol 1e-6")
        # (label, segments, parameter overrides): one change each from the baseline
        variants = [
            ("baseline: planar, drag on, ISA, 100 segments", 100, {}),
            ("spatial (model.planar = false)", 100, {"model.planar": False}),
            ("drag off (cd_normal = cd_tangential = body.cd_area = 0)", 100,
             {"tether.cd_normal": 0.0, "tether.cd_tangential": 0.0, "body.cd_area": 0.0}),
            ("constant density (env.atmosphere = constant)", 100, {"env.atmosphere": 1}),
            ("50 segments", 50, {}),
            ("explicit integrator (solver.method = explicit)", 100,
             {"solver.method": METHOD_EXPLICIT}),
        ]
        io = None
        t0 = time.time()
        for label, n, extra in variants:
            best = None
            for _ in range(P["options_repeats"]):
                r = run_point(dict(scene="hover", n=n, tol=1e-6, stop=P["options_stop"],
                                   kind="options", label=label, extra=extra))
                if best is None or r["cpu"] < best["cpu"]:
                    best = r
            best["body_err"] = best["tension_err"] = np.nan
            options.append(best)
            progress("options", len(options), len(variants), best, t0)
        io = run_point(dict(scene="hover", n=1, tol=1e-6, stop=P["options_stop"],
                            kind="options-io", nostep=True, label="loop without fmi2DoStep"))
        io["body_err"] = io["tension_err"] = np.nan

    # ---- MoorDyn peer
    peer_rows, peer_note = {}, ""
    peer_path = os.path.join(HERE, "moordyn_peer.py")
    peer_wall = time.time()
    if args.no_peer:
        peer_note = "skipped (--no-peer)."
    elif os.path.exists(peer_path):
        print("moordyn peer: build/moordyn_peer.py")
        try:
            peer = importlib.import_module("moordyn_peer")
            refs_out = {}
            for s in scenes:
                r = refs[s]
                sc = SCENES[s]
                params = dict(sc["params"](nref))
                params["solver.tolerance"] = tref
                refs_out[s] = dict(
                    time=r["t"], body=r["rec"][:, :3], tension=r["rec"][:, 3],
                    winch_rate=r["rates"], segments=nref, tolerance=tref, step=STEP,
                    stop=r["simulated"], parameters=params,
                    inputs=(lambda f: (lambda t: dict(zip(AIRSHIP + WIND, f(t)[0]))))(sc["inputs"]),
                    description=sc["title"], cpu_per_s=per_s(r, "cpu"),
                    grid=[csv_row(g) for g in by[s] if g["kind"] == "grid"])
            # The loop's FMI/Python overhead measured in this run (io is the options run's),
            # for the peer's ratio against the FMU alone.
            loop = overhead(dict(by=by, io=io if "hover" in scenes else None))
            got = peer.run(reference=refs_out, quick=quick, overhead=loop) or {}
            peer_note = str(got.pop("_notes", "")) if isinstance(got, dict) else ""
            peer_title = str(got.pop("_title", "")) if isinstance(got, dict) else ""
            peer_rows = dict(got)
            if peer_title:
                peer_note = (peer_title + "\n\n" + peer_note).strip()
        except Exception:  # noqa: BLE001
            peer_note = "build/moordyn_peer.py failed:\n\n```\n" + traceback.format_exc()[-1500:] + "```"
            print(peer_note)
    else:
        peer_note = "build/moordyn_peer.py does not exist: no MoorDyn comparison in this run."

    peer_wall = time.time() - peer_wall
    if peer_rows or "failed" in peer_note:
        peer_note += f"\n\n(The peer comparison took {peer_wall / 60:.1f} min of the wall time.)"
    wall = time.time() - wall0
    write_outputs(dict(quick=quick, P=P, scenes=scenes, results=results + retimed, by=by,
                       refs=refs, retimed=retimed,
                       same_n=same_n, scaling=scaling, options=options,
                       io=io if "hover" in scenes else None, peer_rows=peer_rows,
                       peer_note=peer_note, started=started, wall=wall, nproc=nproc,
                       cpu_model=cpu_model, load0=load0, load1=os.getloadavg(),
                       fmu_hash=fmu_hash, rev=rev, jobs=args.jobs))


ACCURACIES = [(1.0, "1 m"), (0.1, "10 cm"), (0.01, "1 cm"), (0.001, "1 mm")]

CSV_COLUMNS = ["kind", "scene", "label", "segments", "tolerance", "simulated_s", "status",
               "cpu_s", "cpu_ms_per_sim_s", "real_time_factor", "evaluations",
               "evaluations_per_sim_s", "body_err_m", "tension_err_rel", "length_error"]


def csv_row(r):
    c = per_s(r, "cpu")
    return dict(kind=r["kind"], scene=r["scene"], label=r.get("label", ""), segments=r["n"],
                tolerance=r["tol"], simulated_s=r.get("simulated", 0.0), status=r["status"],
                cpu_s=r["cpu"], cpu_ms_per_sim_s=1e3 * c,
                real_time_factor=1.0 / c if c and np.isfinite(c) and c > 0 else np.nan,
                evaluations=r["evaluations"], evaluations_per_sim_s=per_s(r, "evaluations"),
                body_err_m=r.get("body_err", np.nan), tension_err_rel=r.get("tension_err", np.nan),
                length_error=r.get("length_error", np.nan))


def cheapest(rows, acc):
    """The cheapest row with body error <= acc. CPU times differ by a few per cent from run to
    run, so rows within 10 % of the cheapest count as equal and the one with the fewest
    evaluations (then the loosest tolerance) wins."""
    ok = [r for r in rows if r["status"] == "ok" and np.isfinite(r.get("body_err", np.nan))
          and r["body_err"] <= acc]
    if not ok:
        return None
    c = min(per_s(r, "cpu") for r in ok)
    ties = [r for r in ok if per_s(r, "cpu") <= 1.1 * c]
    return min(ties, key=lambda r: (per_s(r, "evaluations"), -r["tol"]))


def alone(r):
    """CPU s per simulated s of r timed alone (the re-timing), else from the grid."""
    return r["cpu_alone"] if np.isfinite(r.get("cpu_alone", np.nan)) else per_s(r, "cpu")


def overhead(D):
    """The loop's FMI/Python overhead on the hover scene, CPU s per simulated s: the smallest
    of its measurements (grid and options), since noise only adds."""
    xs = [per_s(r, "cpu") for r in D["by"].get("hover", []) if r["kind"] == "overhead-io"]
    if D.get("io"):
        xs.append(per_s(D["io"], "cpu"))
    xs = [x for x in xs if np.isfinite(x)]
    return min(xs) if xs else 0.0


def inflation(D):
    """Text: how much slower the grid's side-by-side timings were than the re-timings."""
    ratios = [per_s(r, "cpu") / r["cpu_alone"] for r in D["results"]
              if r["kind"] == "grid" and np.isfinite(r.get("cpu_alone", np.nan))]
    if not ratios or D["jobs"] < 2:
        return ""
    return (f" (the grid's {D['jobs']} side-by-side workers measured these "
            f"{100 * (np.median(ratios) - 1):+.0f} % (median) against the one-at-a-time "
            f"timing; on a shared machine CPU times vary by tens of per cent from run to run)")


def write_outputs(D):
    quick, P, scenes, by, refs = D["quick"], D["P"], D["scenes"], D["by"], D["refs"]
    nref, tref = P["ref"]
    all_rows = list(D["results"]) + D["scaling"] + D["options"] + ([D["io"]] if D["io"] else [])
    csv_path = os.path.join(OUT, "bench.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in all_rows:
            w.writerow(csv_row(r))
        for label, row in D["peer_rows"].items():
            if isinstance(row, dict):
                w.writerow(dict({k: v for k, v in row.items() if k in CSV_COLUMNS},
                                kind="moordyn", label=label))

    md = []
    mode = "quick smoke run" if quick else "full run"
    md.append(f"# Tether.fmu benchmark: accuracy against cost ({mode})\n")
    md.append(f"- date: {D['started']:%Y-%m-%d %H:%M}; wall time {D['wall'] / 60:.1f} min, "
              f"{D['jobs']} worker process(es) for the grid")
    md.append(f"- machine: {D['nproc']} CPUs, {D['cpu_model']}, {platform.system()} "
              f"{platform.machine()}, Python {platform.python_version()}; load average "
              f"{D['load0'][0]:.2f} at the start, {D['load1'][0]:.2f} at the end (other work on "
              f"the machine slows the wall time; CPU times are per process)")
    md.append(f"- FMU: private copy of target/fmu/Tether.fmu, sha256 {D['fmu_hash']}..., built "
              f"from {D['rev']} (at the start of the run)")
    md.append(f"- communication step {STEP} s for every run; the usual master loop: all inputs "
              f"set at the start of each step (airship position, velocity, acceleration exact; "
              f"circle scenes also jerk and snap by fmi2SetRealInputDerivatives), fmi2DoStep, "
              f"then outputs body.x/y/z and top.tension got at its end")
    md.append("- integrators: the grid, scaling and options runs use the default solver.method = "
              "auto (per communication step the explicit Dormand-Prince 5(4) where its "
              "stability bound 0.9/omega_max allows the whole step or the tolerance keeps the "
              "steps below it, else the linearly implicit Rosenbrock-W: ROS2 at tolerances "
              ">= 1e-5, ROS34PW2 below); the references, their convergence runs and the "
              f"'explicit' rows (tolerance {EXPLICIT_TOL:g}) use the explicit integrator, which "
              "resolves every mode of the chain")
    md.append("- CPU = time.process_time around the stepping loop (FMU plus the FMPy calls; the scene inputs are tabulated before the clock starts), per "
              "simulated second; real-time factor = simulated s / CPU s")
    md.append(f"- errors against the reference ({nref} segments, tolerance {tref:g}) at every "
              "communication point: body = max |body - ref| (3-D distance), tension = "
              "max |T - Tref| / max(|Tref|, mean |Tref| / 10)")
    md.append(f"- per-point CPU budget {P['budget']:.0f} s for the grid (a point over it is "
              "stopped and marked); references and convergence runs have none\n")

    # headline
    md.append("## Headline against the goals\n")
    head = []
    hv = [r for r in by.get("hover", []) if r["kind"] == "grid"]
    if hv:
        n100 = [r for r in hv if r["n"] == 100]
        best = cheapest(n100, 0.01)
        stop = SCENES["hover"]["stop"][1 if quick else 0]
        if best:
            rtf = 1 / alone(best)
            head.append(f"(a) paper's hover, 100 segments, {stop:.0f} s, body within 1 cm of the "
                        f"reference: cheapest tolerance {best['tol']:g}, real-time factor "
                        f"{rtf:.0f}x timed alone, loop included (goal >= 4500x: "
                        f"{'met' if rtf >= 4500 else 'NOT met'}); body error "
                        f"{fmt_len(best['body_err'])}; in the grid {1 / per_s(best, 'cpu'):.0f}x")
        else:
            e = min((r["body_err"] for r in n100 if np.isfinite(r.get("body_err", np.nan))),
                    default=np.nan)
            head.append(f"(a) paper's hover, 100 segments, {stop:.0f} s: no tolerance keeps the "
                        f"body within 1 cm of the {nref}-segment reference (best "
                        f"{fmt_len(e)}: the 100-segment discretization itself differs by "
                        f"that much), so goal (a) cannot be met against that reference")
        # against the same model's converged time integration
        ok = [(tol, e) for tol, e in D["same_n"].items() if np.isfinite(e[0]) and e[0] <= 0.01]
        if ok:
            tol = max(t for t, _ in ok)
            r = next(r for r in n100 if r["tol"] == tol)
            head.append(f"    against the 100-segment model's own converged solution "
                        f"(tolerance {tref:g}), the loosest tolerance within 1 cm is {tol:g}: "
                        f"{1 / alone(r):.0f}x real time timed alone (body error "
                        f"{fmt_len(D['same_n'][tol][0])}), "
                        f"{'met' if 1 / alone(r) >= 4500 else 'NOT met'} (goal >= 4500x)")
        io = next((r for r in by["hover"] if r["kind"] == "overhead-io"), None)
        if io and best:
            c, o = alone(best), overhead(D)
            head.append(f"    of which FMI/Python loop overhead {1e3 * o:.3f} ms per simulated s; "
                        f"the FMU alone runs at {1 / max(c - o, 1e-12):.0f}x (goal >= 6000x: "
                        f"{'met' if 1 / max(c - o, 1e-12) >= 6000 else 'NOT met'}); the overhead "
                        f"alone caps this loop at {1 / o:.0f}x")
    sl = np.nan
    if D["scaling"]:
        ns = [r["n"] for r in D["scaling"]]
        cs = [per_s(r, "cpu") for r in D["scaling"]]
        sl, _ = slope(ns, cs)
        o = overhead(D)
        sl_model, _ = slope(ns, [c - o for c in cs])
        hi = max(n for n in ns if n <= 12800)
        head.append(f"(b) cost per simulated second against segment count, log-log slope over "
                    f"25..{hi}: {sl:.2f} (goal <= 1.0: {'met' if sl <= 1.0 else 'NOT met'}); "
                    f"FMU alone (loop overhead subtracted) {sl_model:.2f}")
    md.append("```\n" + "\n".join(head) + "\n```\n")
    for line in head:
        print(line)

    # overhead
    md.append("## FMI/Python overhead per scene\n")
    rows = []
    for s in scenes:
        io = next(r for r in by[s] if r["kind"] == "overhead-io")
        one = next(r for r in by[s] if r["kind"] == "overhead-1")
        rows.append([s, fmt(1e3 * per_s(io, "cpu"), ".3f"), fmt(1e3 * per_s(one, "cpu"), ".3f"),
                     fmt(per_s(one, "evaluations"), ".0f")])
    md.append(table(["scene", "loop without fmi2DoStep, ms CPU / sim s",
                     "1-segment tether, ms CPU / sim s", "1-segment evaluations / sim s"], rows))
    md.append("\nThe loop without fmi2DoStep is the set/get calls alone (10 communication steps "
              "per simulated second); it is included in every CPU figure below.\n")

    # per scene
    for s in scenes:
        sc = SCENES[s]
        ref = refs[s]
        stop = sc["stop"][1 if quick else 0]
        md.append(f"## Scene {s}: {sc['title']}\n")
        md.append(f"Simulated {stop:.0f} s. Reference: {nref} segments at tolerance {tref:g}, "
                  f"{fmt(1e3 * per_s(ref, 'cpu'), '.3g')} ms CPU / sim s "
                  f"({ref['status']}).\n")
        cn = next(r for r in by[s] if r["kind"] == "conv-n")
        ct = next(r for r in by[s] if r["kind"] == "conv-tol")
        md.append(table(["reference convergence", "body difference", "tension difference"], [
            [f"{cn['n']} vs {nref} segments at {tref:g}", fmt_len(cn["body_err"]),
             fmt(cn["tension_err"], ".2e")],
            [f"{ct['tol']:g} vs {tref:g} at {nref} segments", fmt_len(ct["body_err"]),
             fmt(ct["tension_err"], ".2e")]]))
        md.append("")
        rows = []
        grid = sorted((r for r in by[s] if r["kind"] == "grid"), key=lambda r: (r["n"], -r["tol"]))
        for r in grid:
            c = per_s(r, "cpu")
            rows.append([r["n"], f"{r['tol']:g}", fmt(1e3 * c, ".3g"), fmt(1 / c if c else np.nan, ".0f"),
                         fmt(per_s(r, "evaluations"), ".0f"), fmt_len(r["body_err"]),
                         fmt(r["tension_err"], ".2e"),
                         r["status"] if r["status"] == "ok" else f"{r['status']} ({r['simulated']:.0f} s)"])
        md.append(table(["segments", "tolerance", "CPU ms / sim s", "real time x",
                         "evaluations / sim s", "body error", "tension error", "status"], rows))
        ex = sorted((r for r in by[s] if r["kind"] == "explicit"), key=lambda r: r["n"])
        if ex:
            md.append(f"\nThe explicit integrator (solver.method = explicit, tolerance "
                      f"{EXPLICIT_TOL:g}) on the same scene, for comparison:\n")
            rows = []
            for r in ex:
                c = per_s(r, "cpu")
                rows.append([r["n"], fmt(1e3 * c, ".3g"), fmt(1 / c if c else np.nan, ".0f"),
                             fmt(per_s(r, "evaluations"), ".0f"), fmt_len(r.get("body_err", np.nan)),
                             fmt(r.get("tension_err", np.nan), ".2e"), r["status"]])
            md.append(table(["segments", "CPU ms / sim s", "real time x", "evaluations / sim s",
                             "body error", "tension error", "status"], rows))
        if s == "hover" and D["same_n"]:
            md.append("\nAt 100 segments against the 100-segment model's own converged solution "
                      f"(tolerance {tref:g}): " + ", ".join(
                          f"{tol:g}: {fmt_len(e[0])} / {fmt(e[1], '.1e')}"
                          for tol, e in sorted(D["same_n"].items(), reverse=True))
                      + " (body / tension).")
        if s == "drop":
            md.append("\nThe drop's N is the segment count at 550 m (nominal segment 550/N m). "
                      "N >= 100 start as build/drop.py, hanging 5.5 m in N/100 segments; N < 100 "
                      "start hanging 550/N m in one segment, so their error includes that "
                      "different start. winch.rate is set before each step and held over it "
                      "(the FMU takes no derivative for it), so the reel's acceleration comes "
                      "as jumps of the rate at the communication points: the body's motion "
                      "follows the schedule, but the top tension at a communication point is "
                      "the tension at constant reel speed (with one segment about the full "
                      "weight, 176 N, while the body accelerates downwards at 0.6 to 0.9 g) "
                      "and the links ring after each jump. The tension errors of this scene "
                      "measure that ringing rather than accuracy.")
        md.append("")

    # recommendations
    accs = ACCURACIES
    md.append("## Recommended settings (cheapest grid point meeting a body-position accuracy)\n")
    rows = []
    for s in scenes:
        grid = [r for r in by[s] if r["kind"] == "grid"]
        cells = []
        for acc, _ in accs:
            b = cheapest(grid, acc)
            cells.append(f"{b['n']} seg, tol {b['tol']:g}: {1e3 * alone(b):.3g} ms/s "
                         f"({1 / alone(b):.0f}x)" if b else "none in the grid")
        rows.append([s] + cells)
    md.append(table(["scene"] + [a for _, a in accs], rows))
    md.append(f"\nAccuracy is against the {nref}-segment reference; it cannot be better than "
              "the reference's own convergence (tables above). CPU figures here are the "
              "points timed again one at a time after the grid, best of "
              f"{P['options_repeats']}" + inflation(D) + ". Points "
              "within 10 % of the cheapest CPU count as equal; the fewest evaluations, then "
              "the loosest tolerance, wins.\n")

    # scaling
    if D["scaling"]:
        md.append("## Scaling: cost against segment count (planar hover, tolerance 1e-6)\n")
        rows = []
        o = overhead(D)
        for r in D["scaling"]:
            c = per_s(r, "cpu")
            rows.append([r["n"], f"{r['simulated']:.0f}", fmt(1e3 * c, ".4g"),
                         fmt(1e3 * (c - o), ".4g"), fmt(per_s(r, "evaluations"), ".0f"),
                         fmt(1e6 * c / max(per_s(r, "evaluations"), 1e-300), ".3g"), r["status"]])
        md.append(table(["segments", "simulated s", "CPU ms / sim s", "minus loop overhead",
                         "evaluations / sim s", "us CPU / evaluation", "status"], rows))
        md.append(f"\nLoop overhead subtracted: {1e3 * o:.3f} ms / sim s (the smallest "
                  "measurement of the hover loop without fmi2DoStep).")
        ns = [r["n"] for r in D["scaling"]]
        cs = [per_s(r, "cpu") for r in D["scaling"]]
        es = [per_s(r, "evaluations") for r in D["scaling"]]
        hi = max(ns)
        md.append(f"\nLog-log slope over 25..{hi}: CPU {slope(ns, cs)[0]:.2f}, CPU minus loop "
                  f"overhead {slope(ns, [c - o for c in cs])[0]:.2f}, evaluations "
                  f"{slope(ns, es)[0]:.2f} (goal for CPU: <= 1.0). Simulated durations: 60 s "
                  f"(quick 20 s) for n <= 50, else as many seconds up to 20 (quick 10) as a "
                  f"{P['scaling_budget']:.0f} s CPU budget allows, from a 1 s probe.\n")

    # options
    if D["options"]:
        md.append("## Model only what the scene requires (planar hover, 100 segments, "
                  "tolerance 1e-6)\n")
        o = {r["label"].split(" ")[0].rstrip(":"): per_s(r, "cpu") for r in D["options"]}
        ev = {r["label"].split(" ")[0].rstrip(":"): per_s(r, "evaluations") for r in D["options"]}
        # (choice, simpler model, fuller model)
        pairs = [("planar instead of spatial", "baseline", "spatial"),
                 ("drag off instead of on", "drag", "baseline"),
                 ("constant density instead of ISA", "constant", "baseline"),
                 ("50 instead of 100 segments", "50", "baseline")]
        rows = []
        for label, a, b in pairs:
            rows.append([label, f"{1e3 * o[a]:.3f} ({ev[a]:.0f} ev/s)",
                         f"{1e3 * o[b]:.3f} ({ev[b]:.0f} ev/s)", f"{100 * (1 - o[a] / o[b]):.0f} %"])
        md.append(table(["modelling choice", "simpler: CPU ms / sim s", "fuller: CPU ms / sim s",
                         "saving"], rows))
        io = D["io"]
        md.append(f"\nBaseline: planar, drag on, ISA, 100 segments, {1e3 * o['baseline']:.3f} ms "
                  f"CPU / sim s; {P['options_stop']:.0f} s simulated per variant, best of "
                  f"{P['options_repeats']}; each variant changes one thing. The loop overhead "
                  f"(set/get without fmi2DoStep), {1e3 * per_s(io, 'cpu'):.3f} ms / sim s, is "
                  "in every figure and is not saved by any choice.\n")

    # peer
    md.append("## MoorDyn peer comparison\n")
    if D["peer_rows"]:
        cols = []
        for row in D["peer_rows"].values():
            if isinstance(row, dict):
                for k in row:
                    if k not in cols:
                        cols.append(k)
        rows = [[label] + [fmt(row.get(k), ".4g") if isinstance(row.get(k), float)
                           else str(row.get(k, "-")) for k in cols]
                for label, row in D["peer_rows"].items() if isinstance(row, dict)]
        md.append(table(["run"] + cols, rows))
        md.append("")
    if D["peer_note"]:
        md.append(D["peer_note"] + "\n")

    md.append("## Files\n")
    rel = os.path.relpath(OUT, ROOT)
    md.append(f"{rel}/bench.csv (every run: grid, references, convergence, overhead, re-timing, "
              f"scaling, options), {rel}/pareto.png, {rel}/scaling.png, {rel}/bench.md (this "
              "file).\n")
    md_path = os.path.join(OUT, "bench.md")
    with open(md_path, "w") as f:
        f.write("\n".join(md))

    plots(D)
    print(f"wrote {csv_path}\nwrote {md_path}\nwrote {os.path.join(OUT, 'pareto.png')}")
    if D["scaling"]:
        print(f"wrote {os.path.join(OUT, 'scaling.png')}")
    print(f"wall time {D['wall'] / 60:.1f} min")


def plots(D):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    scenes, by, P = D["scenes"], D["by"], D["P"]
    cols = 2 if len(scenes) > 1 else 1
    rws = (len(scenes) + cols - 1) // cols
    fig, axes = plt.subplots(rws, cols, figsize=(6.5 * cols, 4.8 * rws), squeeze=False)
    for ax, s in zip(axes.flat, scenes):
        grid = [r for r in by[s] if r["kind"] == "grid"]
        for tol in P["tolerances"]:
            pts = sorted((r for r in grid if r["tol"] == tol and np.isfinite(r.get("body_err", np.nan))
                          and r["body_err"] > 0), key=lambda r: r["n"])
            if not pts:
                continue
            x = [per_s(r, "cpu") for r in pts]
            y = [r["body_err"] for r in pts]
            ax.loglog(x, y, "o-", label=f"tol {tol:g}")
            for r, xi, yi in zip(pts, x, y):
                ax.annotate(str(r["n"]), (xi, yi), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        ex = sorted((r for r in by[s] if r["kind"] == "explicit"
                     and np.isfinite(r.get("body_err", np.nan)) and r["body_err"] > 0),
                    key=lambda r: r["n"])
        if ex:
            ax.loglog([per_s(r, "cpu") for r in ex], [r["body_err"] for r in ex], "k^--",
                      ms=4, label=f"explicit, tol {EXPLICIT_TOL:g}")
        for acc in (1.0, 0.1, 0.01, 0.001):
            ax.axhline(acc, color="0.8", lw=0.7, zorder=0)
        ax.set(xlabel="CPU s per simulated s", ylabel="max body position error [m]",
               title=f"{s} (labels: segments)")
        ax.legend(fontsize=8)
        ax.grid(True, which="major", alpha=0.3)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    for ax in list(axes.flat)[len(scenes):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "pareto.png"), dpi=110)
    plt.close(fig)

    if not D["scaling"]:
        return
    fig, ax = plt.subplots(figsize=(7, 5))
    if D["scaling"]:
        ns = np.array([r["n"] for r in D["scaling"]], float)
        cs = np.array([per_s(r, "cpu") for r in D["scaling"]])
        o = overhead(D)
        ax.loglog(ns, cs, "o-", label="CPU per simulated s")
        ax.loglog(ns, np.maximum(cs - o, 1e-9), "s--", ms=4, label="minus loop overhead")
        sl, p = slope(ns, cs)
        if p is not None:
            m = ns >= 25
            ax.loglog(ns[m], np.exp(np.polyval(p, np.log(ns[m]))), "k:",
                      label=f"fit 25..{int(ns.max())}: slope {sl:.2f}")
        ref = cs[ns >= 25][0] if np.any(ns >= 25) else cs[0]
        n0 = ns[ns >= 25][0] if np.any(ns >= 25) else ns[0]
        ax.loglog(ns, ref * (ns / n0) ** 1.0, color="0.7", lw=0.8, label="slope 1.0 (goal)")
        ax.loglog(ns, ref * (ns / n0) ** 2, color="0.85", lw=0.8, label="slope 2")
        ax.axhline(1.0, color="r", lw=0.6, label="real time")
        ex = sorted((r for r in D["by"].get("hover", []) if r["kind"] == "explicit"
                     and r["status"] == "ok"), key=lambda r: r["n"])
        if ex:
            ax.loglog([r["n"] for r in ex], [per_s(r, "cpu") for r in ex], "k^--", ms=4,
                      label=f"explicit integrator (grid, tol {EXPLICIT_TOL:g})")
    ax.set(xlabel="segments", ylabel="CPU s per simulated s",
           title="planar hover, tolerance 1e-6, step 0.1 s")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "scaling.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
