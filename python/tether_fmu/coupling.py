"""Two-way coupling of Tether.fmu with Airship.fmu (tests/airship/), the coupling the tether FMU
exists for: the airship's motion drives the tether's attachment, the tether's top force acts
on the airship, which a station-keeping controller holds against a wind gust.

    tether_fmu.coupling.coupled()  # the 300 s scene as a table (build/coupled.py plots it)

Connections (every communication point, step 0.02 s):

    airship x, y, z, vx, vy, vz, ax, ay, az  ->  tether airship.x ... airship.az
    tether top.fx, top.fy, top.fz            ->  airship force.fx, force.fy, force.fz
    master's gust wind(t)                    ->  both wind.vx, wind.vy, wind.vz

The loop is algebraic: the airship's acceleration output depends directly on its force input,
and the tether's top force directly on the attachment acceleration (a rigid chain is
accelerated with its attachment). Three masters run the same scene:

* `run_fmpy(scene, "iterated")`: FMPy, both FMUs stepped from t to t+h with inputs held
  (Jacobi), after a fixed-point iteration of the loop at each communication point t until the
  force changes by less than 1e-9 N: the exchanged values are consistent at t.
* `run_fmpy(scene, "jacobi")`: FMPy, the exact call sequence of libcosim's fixed-step
  algorithm: step both, read outputs, pass them on, no iteration (the direct-feedthrough parts
  lag one step).
* `run_libcosim(scene)`: OSP libcosim (libcosimpy) with the connections declared to it, the
  wind set per step through an override manipulator. It must equal "jacobi" bit for bit.

Communication points are libcosim's: t_k = k * step_ns / 1e9 (integer nanoseconds) and
h_k = t_{k+1} - t_k, which differs from 0.02 in the last bit; all three masters use them, so
that differences between them are the schemes' and not the clocks'.
"""

import os
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .fmu import Tether
from .progress import make as make_progress

_HERE = os.path.dirname(os.path.abspath(__file__))

G = 9.80665
AIRSHIP_STATE = ["x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az"]
TETHER_INPUT = ["airship." + n for n in AIRSHIP_STATE]
TOP_FORCE = ["top.fx", "top.fy", "top.fz"]
AIRSHIP_FORCE = ["force.fx", "force.fy", "force.fz"]
WIND = ["wind.vx", "wind.vy", "wind.vz"]
AIRSHIP_OUT = AIRSHIP_STATE + AIRSHIP_FORCE + ["control.fx", "control.fy", "control.fz", "drag.fx", "drag.fy",
                               "drag.fz", "work.tether", "work.control", "work.drag",
                               "work.disturbance"]
TETHER_OUT = ["body.x", "body.y", "body.z", "body.vx", "body.vy", "body.vz", "top.fx", "top.fy",
              "top.fz", "top.tension", "tether.min_tension"]
COLUMNS = (["time"] + ["airship." + n for n in AIRSHIP_OUT] + TETHER_OUT
           + ["wind.vx", "wind.vy", "wind.vz"])


def still_air(t):
    return (0.0, 0.0, 0.0)


def gust(t, start=30.0, duration=30.0, peak=10.0, steady_from=150.0, steady=5.0, ramp=10.0):
    """The example's wind along x: still air, a (1 - cos) gust of `peak` m/s lasting
    `duration` s from `start`, then from `steady_from` a steady wind of `steady` m/s
    reached over `ramp` s (a half-cosine ramp)."""
    u = 0.0
    if start <= t <= start + duration:
        u += 0.5 * peak * (1.0 - np.cos(2.0 * np.pi * (t - start) / duration))
    if t >= steady_from:
        s = min((t - steady_from) / ramp, 1.0)
        u += steady * 0.5 * (1.0 - np.cos(np.pi * s))
    return (float(u), 0.0, 0.0)


@dataclass
class Scene:
    """What to couple. `wind(t)` is the air velocity the master gives both FMUs at each
    communication point; parameters are by name."""
    stop: float = 300.0
    step_ns: int = 20_000_000
    wind: object = gust
    airship: dict = field(default_factory=lambda: {
        "control.feedforward_fz": (18.0 + 3.0) * G,  # the tether's static weight
    })
    tether: dict = field(default_factory=dict)
    tether_fmu: str = None
    airship_fmu: str = None

    @property
    def steps(self):
        return int(round(self.stop * 1e9 / self.step_ns))

    def t(self, k):
        """libcosim's k-th communication point: integer nanoseconds to double seconds."""
        return k * self.step_ns / 1e9


def locate_airship(path=None):
    """The Airship.fmu to use: `path`, else $AIRSHIP_FMU, else the repository's
    target/fmu/Airship.fmu (build/airship_fmu.py writes it from tests/airship/)."""
    for c in ([path] if path else [os.environ.get("AIRSHIP_FMU"),
                                   os.path.join(_HERE, "..", "..", "target", "fmu", "Airship.fmu")]):
        if c and os.path.isfile(c):
            return os.path.abspath(c)
    raise FileNotFoundError("no Airship.fmu (run build/airship_fmu.py, or set AIRSHIP_FMU)")


def _record(t, air, teth, wind):
    return [t, *air.get(*AIRSHIP_OUT), *teth.get(*TETHER_OUT), *wind]


def run_fmpy(scene, scheme="iterated", tol=1e-9, max_iterations=50, progress=None):
    """Runs the scene under FMPy; returns (rows, info). rows has COLUMNS; info holds the
    loop iterations per communication point and the largest force residual left.
    `progress`: True (stderr), a stream or a Progress, to report progress."""
    report = make_progress(progress, f"coupled ({scheme})", scene.stop, "s simulated")
    if scheme not in ("iterated", "jacobi"):
        raise ValueError(scheme)
    air = Tether("airship", fmu_path=locate_airship(scene.airship_fmu))
    teth = Tether("tether", fmu_path=scene.tether_fmu)
    iterations, residual = [], 0.0
    try:
        for f, params in ((air, scene.airship), (teth, scene.tether)):
            f.set_values(params)  # as libcosim: parameters also before initialization mode
            f.fmu.setupExperiment(startTime=0.0)
            f.fmu.enterInitializationMode()
        w0 = scene.wind(0.0)
        for f, params in ((air, scene.airship), (teth, scene.tether)):
            f.set_values({**params, **dict(zip(WIND, w0))})
        if scheme == "jacobi":
            # libcosim's fixed-step algorithm runs in phases: two rounds in initialization
            # mode (as many as there are slaves), the exit from it, then one phase per step.
            # In each phase every slave gets the values passed on after the previous phase,
            # acts, and is read; then the outputs are passed on (Jacobi).
            passed = {}

            def phase(act):
                for f in (air, teth):
                    f.set_values(passed.get(f, {}))
                    act(f)
                passed[teth] = dict(zip(TETHER_INPUT, air.get(*AIRSHIP_STATE)))
                passed[air] = dict(zip(AIRSHIP_FORCE, teth.get(*TOP_FORCE)))

            phase(lambda f: None)
            phase(lambda f: None)
            phase(lambda f: f.fmu.exitInitializationMode())
        else:
            _, n = _iterate(air, teth, tol, max_iterations)
            iterations.append(n)
            for f in (air, teth):
                f.fmu.exitInitializationMode()
        rows = [_record(0.0, air, teth, w0)]
        for k in range(scene.steps):
            t, t1 = scene.t(k), scene.t(k + 1)
            wind = dict(zip(WIND, scene.wind(t)))
            if scheme == "jacobi":
                if k > 0:  # libcosim: initial values at k = 0, the override from then on
                    air.set_values(wind)
                    teth.set_values(wind)
                phase(lambda f: f.fmu.doStep(currentCommunicationPoint=t,
                                             communicationStepSize=t1 - t))
            else:
                air.set_values(wind)
                teth.set_values(wind)
                _, n = _iterate(air, teth, tol, max_iterations)
                iterations.append(n)
                residual = max(residual, _residual(air, teth))
                for f in (air, teth):
                    f.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t1 - t)
            rows.append(_record(t1, air, teth, scene.wind(t1)))
            report.update(t1)
    finally:
        air.close()
        teth.close()
    return np.array(rows), {"iterations": np.array(iterations), "residual": residual}


def _iterate(air, teth, tol, max_iterations):
    """Fixed-point iteration of the algebraic loop at one communication point: airship state
    to the tether, its top force back, until the force settles. Returns (force, iterations)."""
    force = np.full(3, np.nan)
    for n in range(1, max_iterations + 1):
        teth.set_values(dict(zip(TETHER_INPUT, air.get(*AIRSHIP_STATE))))
        new = teth.get(*TOP_FORCE)
        air.set_values(dict(zip(AIRSHIP_FORCE, new)))
        if np.max(np.abs(new - force)) <= tol:
            return new, n
        force = new
    raise RuntimeError(f"algebraic loop did not converge in {max_iterations} iterations")


def _residual(air, teth):
    """How far the exchanged values are from consistent after the iteration: the larger of
    |acceleration the tether was given - the airship's own| (m/s2) and |force the airship was
    given - the tether's| (N)."""
    da = np.abs(teth.get(*TETHER_INPUT[6:]) - air.get("ax", "ay", "az")).max()
    df = np.abs(air.get(*AIRSHIP_FORCE) - teth.get(*TOP_FORCE)).max()
    return max(da, df)


def run_libcosim(scene):
    """Runs the scene under OSP libcosim's fixed-step algorithm (libcosimpy); returns rows
    with COLUMNS, sampled after every step by a last-value observer."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    ex = CosimExecution.from_step_size(scene.step_ns)
    from .fmu import locate
    slaves = [CosimLocalSlave(fmu_path=locate_airship(scene.airship_fmu), instance_name="airship"),
              CosimLocalSlave(fmu_path=locate(scene.tether_fmu), instance_name="tether")]
    ia, it = (ex.add_local_slave(s) for s in slaves)
    vra = {v.name.decode(): v.reference for v in ex.slave_variables(ia)}
    vrt = {v.name.decode(): v.reference for v in ex.slave_variables(it)}
    for a, t in zip(AIRSHIP_STATE, TETHER_INPUT):
        _ok(ex.connect_real_variables(ia, vra[a], it, vrt[t]) == 0, f"connect {a}")
    for t, a in zip(TOP_FORCE, AIRSHIP_FORCE):
        _ok(ex.connect_real_variables(it, vrt[t], ia, vra[a]) == 0, f"connect {t}")
    observer = CosimObserver.create_last_value()
    _ok(ex.add_observer(observer), "observer")
    manipulator = CosimManipulator.create_override()
    _ok(ex.add_manipulator(manipulator), "manipulator")
    for idx, vr, params in ((ia, vra, scene.airship), (it, vrt, scene.tether)):
        for name, value in params.items():
            if name not in vr:
                raise ValueError(f"libcosim does not offer {name}")
            if isinstance(value, bool):
                ok = ex.boolean_initial_value(idx, vr[name], value)
            elif isinstance(value, int):
                ok = ex.integer_initial_value(idx, vr[name], value)
            else:
                ok = ex.real_initial_value(idx, vr[name], float(value))
            _ok(ok, f"initial value {name}")
    w0 = scene.wind(0.0)
    for idx, vr in ((ia, vra), (it, vrt)):
        for name, value in zip(WIND, w0):
            _ok(ex.real_initial_value(idx, vr[name], value), f"initial value {name}")
    out_a = [vra[n] for n in AIRSHIP_OUT]
    out_t = [vrt[n] for n in TETHER_OUT]
    rows = []
    for k in range(scene.steps):
        t = scene.t(k)
        if k > 0:
            w = scene.wind(t)
            for idx, vr in ((ia, vra), (it, vrt)):
                _ok(manipulator.slave_real_values(idx, [vr[n] for n in WIND], list(w)), "wind")
        _ok(ex.step(), f"step {k} (t = {t} s)")
        if k == 0:
            rows.append([np.nan] * len(COLUMNS))  # no observation before the first step
        rows.append([scene.t(k + 1), *observer.last_real_values(ia, out_a),
                     *observer.last_real_values(it, out_t), *scene.wind(scene.t(k + 1))])
    del ex, slaves
    return np.array(rows)


def _ok(condition, what):
    if not condition:
        from libcosimpy._internal import get_last_error_message
        raise RuntimeError(f"libcosim: {what} failed: {get_last_error_message()}")


def columns(rows):
    return {n: rows[:, i] for i, n in enumerate(COLUMNS)}


def coupled(*, duration=300.0, step=0.02, gust_amplitude=10.0, gust_start=30.0,
            gust_duration=30.0, wind_speed=5.0, wind_from=150.0, scheme="iterated",
            parameters=None, airship_parameters=None, fmu_path=None, airship_fmu=None,
            progress=None, inputs=None, outputs=None, shape=False):
    """The coupled airship example as a scene: Tether.fmu and Airship.fmu in a two-way coupling
    under FMPy (`scheme` "iterated" or "jacobi", see `run_fmpy`), the airship's station
    keeping against a (1 - cos) gust of `gust_amplitude` m/s over `gust_duration` s from
    `gust_start` s, then a steady `wind_speed` m/s from `wind_from` s. `parameters` go to the
    tether, `airship_parameters` to the airship. Returns a table with COLUMNS (the attrs carry
    the loop's `iterations` and `residual`). Held `inputs` and `shape` are not offered here
    (the coupling sets every input; it records COLUMNS, which must hold `outputs`)."""
    if inputs or shape or not set(outputs or []) <= set(COLUMNS):
        raise ValueError("the coupled scene sets every input itself and records COLUMNS")
    step_ns = int(round(step * 1e9))

    def wind(t):
        return gust(t, start=gust_start, duration=gust_duration, peak=gust_amplitude,
                    steady_from=wind_from, steady=wind_speed)

    sc = Scene(stop=duration, step_ns=step_ns, wind=wind, tether=dict(parameters or {}),
               tether_fmu=fmu_path, airship_fmu=airship_fmu)
    if airship_parameters:
        sc.airship.update(airship_parameters)
    rows, info = run_fmpy(sc, scheme, progress=progress)
    table = pd.DataFrame(rows, columns=COLUMNS)
    table.attrs.update(info)
    return table


def plot(rows, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = columns(rows)
    t = c["time"]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    a, b, d = axes
    a.plot(t, c["airship.x"], label="x (downwind)")
    a.plot(t, c["airship.z"] - 3000.0, label="z - 3000 m")
    a.plot(t, c["wind.vx"], color="0.6", lw=0.8, ls="--", label="wind [m/s]")
    a.set_xlabel("time [s]")
    a.set_ylabel("airship excursion from station [m]")
    a.set_title("Airship on station (PD, 0.1 rad/s, zeta 0.7)")
    a.legend()
    b.plot(t, c["top.tension"], lw=0.8, label="|top force|")
    b.plot(t, -c["top.fz"], lw=0.8, label="-top.fz")
    b.axhline((18.0 + 3.0) * G, color="0.6", lw=0.8, ls=":", label="body + tether weight")
    b.set_xlabel("time [s]")
    b.set_ylabel("force of the tether on the airship [N]")
    b.set_title("Top tension")
    b.legend()
    d.plot(c["body.x"], c["body.z"], lw=0.8)
    d.plot(c["body.x"][:1], c["body.z"][:1], "ko", ms=4, label="start")
    d.plot(c["body.x"][-1:], c["body.z"][-1:], "ks", ms=4, label="end")
    d.set_xlabel("body x [m]")
    d.set_ylabel("body altitude z [m] (vertical exaggerated)")
    d.set_title("End body path, 550 m below the airship")
    d.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


