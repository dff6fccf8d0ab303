"""Writes the FMI cross-check files that build/package puts beside Tether.fmu, into
modelDescription/crosscheck/: Tether_in.csv (the hover scene's inputs), Tether_ref.opt (the
experiment), Tether_cmp.csv (the compared outputs) and Tether_ref.csv (the reference result:
the FMU run by FMPy's command line on the inputs, as the README shows). Rerun it, after
build/package, when the physics changes on purpose; tests/python/test_metadata.py reruns the
same command line and compares.

    .venv/bin/python build/crosscheck.py
"""

import os
import subprocess
import sys

import numpy as np

from tether_fmu.scenes import circle  # the hover scene's motion, written once in the package

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

OUT = os.path.join(ROOT, "modelDescription", "crosscheck")
FMU = os.path.join(ROOT, "target", "fmu", "Tether.fmu")
START, STOP, STEP = 0.0, 20.0, 0.02
#: The relative tolerance handed to the FMU (its solver.tolerance default).
REL_TOL = 1e-6
#: Every input (wind and winch 0 here), so no importer falls back on start values.
INPUTS = ["airship.x", "airship.y", "airship.z", "airship.vx", "airship.vy", "airship.vz",
          "airship.ax", "airship.ay", "airship.az", "wind.vx", "wind.vy", "wind.vz",
          "winch.rate"]
COMPARED = ["body.x", "body.y", "body.z", "top.fx", "top.fz", "top.tension",
            "tether.min_tension"]


def simulate_command(fmu, folder, output_file):
    """The `fmpy simulate` command line that runs the cross-check experiment."""
    return ["fmpy", "simulate", fmu,
            "--input-file", os.path.join(folder, "Tether_in.csv"),
            "--output-file", output_file,
            "--start-time", repr(START), "--stop-time", repr(STOP),
            "--output-interval", repr(STEP),
            "--output-variables", *COMPARED]


def write_inputs(folder):
    t = START + STEP * np.arange(round((STOP - START) / STEP) + 1)
    rows = []
    for ti in t:
        values = dict.fromkeys(INPUTS, 0.0)
        values.update(circle(ti))
        rows.append([ti] + [values[n] for n in INPUTS])
    with open(os.path.join(folder, "Tether_in.csv"), "w") as f:
        f.write(",".join(["time"] + INPUTS) + "\n")
        for row in rows:
            f.write(",".join(repr(float(x)) for x in row) + "\n")


def main():
    os.makedirs(OUT, exist_ok=True)
    write_inputs(OUT)
    with open(os.path.join(OUT, "Tether_ref.opt"), "w") as f:
        f.write(f"StartTime,{START!r}\nStopTime,{STOP!r}\nStepSize,{STEP!r}\nRelTol,{REL_TOL!r}\n")
    with open(os.path.join(OUT, "Tether_cmp.csv"), "w") as f:
        f.write("\n".join(COMPARED) + "\n")
    env = dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    subprocess.run(simulate_command(FMU, OUT, os.path.join(OUT, "Tether_ref.csv")),
                   check=True, env=env)


if __name__ == "__main__":
    main()
