"""Sweeps: a grid or a Monte Carlo of cases of one scene, run on dask.distributed (a
LocalCluster on this machine, or an existing scheduler by address) or serially, with the same
results either way (each case is a pure function of its settings: the FMU is deterministic).

The specification (TOML; `load_spec` reads it, `Spec` holds it):

    scene = "hover"          # a scene of the package (tether_fmu.scenes.SCENES)
    duration = 20.0          # s
    step = 0.1               # communication step, s
    metrics = ["body.x", "body.y", "body.z", "top.tension"]   # optional (this is the default)
    [parameters]             # FMU parameters held for every case
    "tether.segments" = 20
    [settings]               # scene settings held for every case (optional)
    radius = 5.0
    [grid]                   # every combination of these
    "wind.vx" = [0.0, 5.0]
    "tether.length" = [300.0, 550.0]
    [random]                 # Monte Carlo (optional; with a grid: every grid case n times)
    n = 8
    seed = 1
    "body.mass" = { uniform = [10.0, 30.0] }
    wind_speed = { normal = [5.0, 1.0] }

A swept or held name is an FMU parameter (set before initialization), an FMU input (held at
that value over the scene's own), or a setting of the scene (a keyword of its function, such as
the hover's wind_speed, wind_direction, gust_amplitude, gust_start, gust_duration, radius).

Results: one row per case, a column per swept name (as written), `status` (ok, discard,
error), `message`, and for each metric `<name>.min`, `<name>.max`, `<name>.mean` over the
run's second half (t >= duration / 2), and `cpu_s` (the case's CPU time: the only column that
differs between runs)."""

import itertools
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

from .fmu import locate
from .progress import Progress
from .scenes import scene as get_scene

METRICS = ["body.x", "body.y", "body.z", "top.tension"]
#: Columns that depend on the run, not on the case.
TIMING = ["cpu_s"]


@dataclass
class Spec:
    """A sweep: the scene, its duration and step, the held values, the grid and the random
    draws (see the module's doc)."""
    scene: str
    duration: float
    step: float
    parameters: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    grid: dict = field(default_factory=dict)
    random: dict = field(default_factory=dict)
    metrics: list = field(default_factory=lambda: list(METRICS))
    fmu: str = None

    @classmethod
    def from_dict(cls, d):
        known = {"scene", "duration", "step", "parameters", "settings", "grid", "random",
                 "metrics", "fmu"}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown keys in the sweep spec: {', '.join(sorted(unknown))}")
        for k in ("scene", "duration", "step"):
            if k not in d:
                raise ValueError(f"the sweep spec needs `{k}`")
        spec = cls(**d)
        spec.validate()
        return spec

    def swept(self):
        """The swept names, grid first, as written."""
        return list(self.grid) + [k for k in self.random if k not in ("n", "seed")]

    def validate(self):
        """Checks every name against the scene and the FMU, and the random laws; raises
        ValueError naming what is wrong."""
        sc = get_scene(self.scene)
        variables = {v.name: v for v in _model_variables(self.fmu)}
        for name in list(self.parameters) + self.swept():
            kind = classify(name, sc, variables)
            if kind is None:
                raise ValueError(f"{name!r} is neither a setting of the scene {self.scene!r} "
                                 f"({', '.join(sc.settings)}) nor an FMU parameter or input")
        for name in self.settings:
            if name not in sc.settings:
                raise ValueError(f"{name!r} is not a setting of the scene {self.scene!r}")
        for name, values in self.grid.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid {name!r}: a non-empty list of values")
        for name, law in self.random.items():
            if name in ("n", "seed"):
                continue
            if not (isinstance(law, dict) and len(law) == 1
                    and next(iter(law)) in ("uniform", "normal", "choice")):
                raise ValueError(f"random {name!r}: one of {{uniform = [lo, hi]}}, "
                                 f"{{normal = [mean, sd]}}, {{choice = [values]}}")
        if self.random and int(self.random.get("n", 0)) < 1:
            raise ValueError("[random] needs n >= 1")
        for m in self.metrics:
            if m not in variables:
                raise ValueError(f"metric {m!r} is not a variable of the FMU")

    def cases(self):
        """Every case as a dict {swept name: value}, in a fixed order: the grid's product
        (last name fastest), each combination with n random draws if [random] is given (drawn
        here, from `seed`, before anything runs: the cases do not depend on where they run)."""
        names = list(self.grid)
        combos = [dict(zip(names, c)) for c in itertools.product(*self.grid.values())] or [{}]
        if not self.random:
            return combos
        n, rng = int(self.random["n"]), np.random.default_rng(self.random.get("seed", 0))
        laws = {k: v for k, v in self.random.items() if k not in ("n", "seed")}
        out = []
        for combo in combos:
            for _ in range(n):
                case = dict(combo)
                for name, law in laws.items():
                    (kind, args), = law.items()
                    if kind == "uniform":
                        case[name] = float(rng.uniform(*args))
                    elif kind == "normal":
                        case[name] = float(rng.normal(*args))
                    else:
                        case[name] = args[int(rng.integers(len(args)))]
                out.append(case)
        return out


def load_spec(path):
    """Reads a TOML sweep specification."""
    with open(path, "rb") as f:
        return Spec.from_dict(tomllib.load(f))


def _model_variables(fmu):
    from fmpy import read_model_description
    return read_model_description(locate(fmu)).modelVariables


def classify(name, sc, variables):
    """"setting", "parameter", "input" or None for a name in a spec of the scene `sc`."""
    if name in sc.settings:
        return "setting"
    v = variables.get(name)
    if v is None:
        return None
    if v.causality == "parameter" or (v.causality == "output" and v.initial == "exact"):
        return "parameter"  # (tether.length's start value is the initial length)
    if v.causality == "input":
        return "input"
    return None


def run_case(spec, case):
    """Runs one case (a dict {swept name: value}) of `spec` in this process and returns its
    row: the case's values, status, message, the metrics and cpu_s. Never raises for a
    failure of the case itself: a refused parameter or a failed step is its status."""
    sc = get_scene(spec.scene)
    row = dict(case)
    cpu0 = time.process_time()
    variables = {v.name: v for v in _model_variables(spec.fmu)}
    parameters, inputs, settings = dict(spec.parameters), {}, dict(spec.settings)
    for name, value in {**spec.parameters, **case}.items():
        kind = classify(name, sc, variables)
        {"parameter": parameters, "input": inputs, "setting": settings}[kind][name] = value
    metrics = {}
    try:
        table = sc.function(duration=spec.duration, step=spec.step, parameters=parameters,
                            inputs=inputs, outputs=list(spec.metrics), fmu_path=spec.fmu,
                            **settings)
        late = table[table["time"] >= spec.duration / 2]
        for m in spec.metrics:
            x = late[m].to_numpy()
            metrics.update({f"{m}.min": x.min(), f"{m}.max": x.max(), f"{m}.mean": x.mean()})
        status, message = "ok", ""
    except Exception as e:  # noqa: BLE001 - a failed case is a result, not the sweep's end
        status = "discard" if getattr(e, "status", None) == 2 else "error"
        message = _message(e)
    row.update(status=status, message=message)
    for m in spec.metrics:
        for s in ("min", "max", "mean"):
            row[f"{m}.{s}"] = metrics.get(f"{m}.{s}", np.nan)
    row["cpu_s"] = time.process_time() - cpu0
    return row


def _message(e):
    """The exception and the FMU's last error log line, where FMPy's exception carries none."""
    text = f"{type(e).__name__}: {e}"
    log = getattr(e, "tether_log", None)
    if log:
        text += " | " + log
    return text


def run(spec, *, scheduler=None, workers=2, serial=False, progress=True, client=None):
    """Runs every case of `spec` (a Spec, a dict, or a TOML path) and returns the results
    table (see the module's doc), one row per case in the order of `spec.cases()`.

    serial: in this process, one after the other. Else on dask.distributed: `client` (a
    distributed.Client) if given, else the scheduler at `scheduler` (an address such as
    tcp://host:8786, e.g. of a dask-jobqueue cluster), else a LocalCluster of `workers`
    single-threaded worker processes, closed at the end. progress: True (stderr), a stream,
    or False."""
    if isinstance(spec, (str, os.PathLike)):
        spec = load_spec(spec)
    elif isinstance(spec, dict):
        spec = Spec.from_dict(spec)
    cases = spec.cases()
    stream = sys.stderr if progress is True else (progress or None)
    report = Progress(f"sweep {spec.scene}", len(cases), "cases", stream=stream)
    rows = [None] * len(cases)
    counts = {"ok": 0, "discard": 0, "error": 0}

    def done(i, row):
        rows[i] = row
        counts[row["status"]] += 1
        report.update(sum(counts.values()), f"{counts['discard']} discard, "
                      f"{counts['error']} error")

    if serial:
        for i, case in enumerate(cases):
            done(i, run_case(spec, case))
    else:
        from distributed import Client, LocalCluster, as_completed
        own_cluster = own_client = None
        if client is None:
            if scheduler is None:
                own_cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True, dashboard_address=None)
                client = own_client = Client(own_cluster)
            else:
                client = own_client = Client(scheduler)
        try:
            futures = [client.submit(run_case, spec, case, key=f"case-{i}-{id(spec)}",
                                     pure=False) for i, case in enumerate(cases)]
            index = {f.key: i for i, f in enumerate(futures)}
            for future in as_completed(futures):
                i = index[future.key]
                try:
                    row = future.result()
                except Exception as e:  # noqa: BLE001 - a lost worker fails one case only
                    row = {**cases[i], "status": "error",
                           "message": f"worker: {type(e).__name__}: {e}",
                           **{f"{m}.{s}": np.nan for m in spec.metrics
                              for s in ("min", "max", "mean")}, "cpu_s": np.nan}
                done(i, row)
        finally:
            if own_client is not None:
                own_client.close()
            if own_cluster is not None:
                own_cluster.close()
    columns = spec.swept() + ["status", "message"] + [
        f"{m}.{s}" for m in spec.metrics for s in ("min", "max", "mean")] + TIMING
    return pd.DataFrame(rows, columns=columns)


def write(results, out, spec=None):
    """Writes DIR/results.parquet and, where the sweep has a numeric first swept name,
    DIR/summary.png (see `plot`); returns the paths written."""
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "results.parquet")
    results.to_parquet(path, index=False)
    paths = [path]
    names = spec.swept() if spec is not None else []
    if names and pd.api.types.is_numeric_dtype(results[names[0]]):
        png = os.path.join(out, "summary.png")
        plot(results, names, png, title=f"sweep of the {spec.scene} scene" if spec else "")
        paths.append(png)
    return paths


def plot(results, names, path, title=""):
    """The summary: the body's sway envelope (max - min of body.x, and of body.y where it
    moves, over the second half) and the top-tension range (min to max, a band) against the
    first swept name, one line per value of the second (if any), the envelope taken over
    every other swept name."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = results[results["status"] == "ok"]
    x = names[0]
    group = names[1] if len(names) > 1 else None
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    groups = ok.groupby(group) if group else [(None, ok)]
    for k, (g, rows) in enumerate(groups):
        # The envelope over every other swept name: the largest max, the smallest min.
        agg = {c: ("max" if c.endswith(".max") else "min" if c.endswith(".min") else "mean")
               for c in rows.columns if c.endswith((".max", ".min", ".mean"))}
        rows = rows.groupby(x).agg(agg).reset_index()
        label = f"{group} = {g:g}" if group and isinstance(g, (int, float)) else (
            f"{group} = {g}" if group else None)
        color = f"C{k % 10}"
        for axis, style in (("x", "o-"), ("y", "s--")):
            sway = rows[f"body.{axis}.max"] - rows[f"body.{axis}.min"]
            if axis == "x" or (sway > 0).any():
                a.plot(rows[x], sway, style, color=color,
                       label=f"{axis}, {label}" if label else axis)
        b.fill_between(rows[x], rows["top.tension.min"], rows["top.tension.max"], color=color,
                       alpha=0.25)
        b.plot(rows[x], rows["top.tension.mean"], "o-", color=color, label=label)
    a.set(xlabel=x, ylabel="body sway envelope, max - min [m]",
          title="body sway over the second half (envelope over the other names)")
    b.set(xlabel=x, ylabel="top tension [N]", title="top tension: range (band) and mean")
    a.legend(fontsize=8)
    if group:
        b.legend(fontsize=8)
    bad = len(results) - len(ok)
    fig.suptitle(title + (f" ({bad} case(s) not ok, left out)" if bad else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
