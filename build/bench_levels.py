"""The fidelity ladder's trade, measured side by side in one run through the packaged FMU:
CPU per simulated second and model error of the rigid, elastic and quasi-static levels.

    .venv/bin/python build/bench_levels.py            # about 2 min on 2 cores
    .venv/bin/python build/bench_levels.py --quick    # about 20 s

Scenes (communication step 0.1 s, the usual master loop through FMPy's FMU2Slave: inputs set,
fmi2DoStep, four outputs got; CPU = time.process_time of that loop):
  tow      the airship at 3000 m tows along x, its speed going smoothly from 5 to 15 m/s
           over 600 s (v = 10 - 5 cos(pi t / 600)), ISA, spatial, 100 segments for the
           dynamic levels, equilibrium start;
  hover    the seed paper's planar hover (5 m circle of period 40 s in the x-z plane).
Model error: the largest distance between the body positions of two levels over the run (and
of the top tensions, relative), with the elastic level (EA 6e5 N, BA 3000 N s) as the most
faithful; the numerical error of each level at its tolerance is far below these (see
build/bench for the rigid level's convergence).

Writes out/bench/levels.md with the table."""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
from tetherfmu import ROOT, Tether  # noqa: E402

STEP = 0.1
LEVELS = {1: "rigid", 2: "elastic", 3: "quasi_static"}
RECORD = ["body.x", "body.y", "body.z", "top.tension"]


def tow(t, stop):
    """Tow speed 10 - 5 cos(pi t / stop): 5 m/s at the start, 15 m/s at the end."""
    w = np.pi / stop
    return {"airship.x": 10.0 * t - 5.0 * np.sin(w * t) / w, "airship.z": 3000.0,
            "airship.vx": 10.0 - 5.0 * np.cos(w * t), "airship.ax": 5.0 * w * np.sin(w * t)}


def hover(t, stop):
    w = 2.0 * np.pi / 40.0
    c, s = np.cos(w * t), np.sin(w * t)
    return {"airship.x": 5.0 * c, "airship.z": 3000.0 + 5.0 * s,
            "airship.vx": -5.0 * w * s, "airship.vz": 5.0 * w * c,
            "airship.ax": -5.0 * w * w * c, "airship.az": -5.0 * w * w * s}


SCENES = {"tow": (tow, {"model.planar": False}), "hover": (hover, {"model.planar": True})}


def run(scene, level, stop, segments=100, tolerance=1e-6, nostep=False):
    motion, extra = SCENES[scene]
    fmu = Tether(f"{scene}-{level}")
    params = {"model.tether": level, "tether.segments": segments, "solver.tolerance": tolerance,
              **extra}
    fmu.initialize(parameters=params, inputs=motion(0.0, stop))
    steps = int(round(stop / STEP))
    table = [motion(k * STEP, stop) for k in range(steps + 1)]
    names = list(table[0])
    vin = [fmu.vr(n) for n in names]
    vout = [fmu.vr(n) for n in RECORD]
    values = [[row[n] for n in names] for row in table]
    rec = np.empty((steps, len(RECORD)))
    f = fmu.fmu
    c0 = time.process_time()
    for k in range(steps):
        # Without fmi2DoStep the same inputs each time: the FMU's output cache answers, so
        # only the calls' own cost is timed.
        f.setReal(vin, values[0 if nostep else k])
        if not nostep:
            f.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        rec[k] = f.getReal(vout)
    cpu = time.process_time() - c0
    evaluations = fmu.get_integer("solver.evaluations")[0]
    fmu.close()
    return rec, cpu / stop, evaluations / stop


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="120 s scenes instead of 600 s")
    args = ap.parse_args()
    stop = 120.0 if args.quick else 600.0
    lines = [f"# The fidelity ladder, measured (communication step {STEP} s, {stop:.0f} s scenes)",
             "", "The loop's own cost (the same FMPy calls without fmi2DoStep and with unchanged inputs, "
             "so the FMU answers from its output cache) is taken off for the FMU-alone column.", "",
             "| scene | level | CPU ms per simulated s | FMU alone, ms per s | real-time factor, FMU alone | "
             "evaluations per s | body vs elastic, max [m] | top tension vs elastic, max rel. |",
             "|---|---|---|---|---|---|---|---|"]
    for scene in SCENES:
        overhead = run(scene, 1, stop, nostep=True)[1]
        print(f"{scene}: the loop alone {1e3 * overhead:.3f} ms per simulated s", flush=True)
        runs = {}
        for level in LEVELS:
            runs[level] = run(scene, level, stop)
            print(f"{scene} {LEVELS[level]}: {1e3 * runs[level][1]:.3f} ms per simulated s",
                  flush=True)
        ref = runs[2][0]
        for level, (rec, cpu, ev) in runs.items():
            body = np.max(np.linalg.norm(rec[:, :3] - ref[:, :3], axis=1))
            tension = np.max(np.abs(rec[:, 3] - ref[:, 3]) / np.abs(ref[:, 3]))
            alone = cpu - overhead
            lines.append(f"| {scene} | {LEVELS[level]} | {1e3 * cpu:.3f} | {1e3 * alone:.3f} | "
                         f"{1 / alone:.0f}x | {ev:.0f} | {body:.3g} | {tension:.3g} |")
        rigid, qs = runs[1], runs[3]
        lag = np.max(np.linalg.norm(rigid[0][:, :3] - qs[0][:, :3], axis=1))
        lines.append(f"| {scene} | rigid / quasi_static | {rigid[1] / qs[1]:.1f}x | "
                     f"{(rigid[1] - overhead) / (qs[1] - overhead):.1f}x | | | {lag:.3g} (rigid vs quasi_static) | |")
    text = "\n".join(lines)
    print(text)
    out = os.path.join(ROOT, "out", "bench")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "levels.md"), "w") as f:
        f.write(text + "\n")
    print(f"wrote {os.path.join(out, 'levels.md')}")


if __name__ == "__main__":
    main()
