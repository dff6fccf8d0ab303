"""The snap load at a braking reel (issue 9): the paper's drop with a reel that runs up at
0.9 g to 15 m/s and then brakes hard (20 m/s^2) to hold the tether at 550 m, at the rigid
and at the elastic level, through the packaged FMU.

The rigid chain can neither stretch nor go slack: braking, it decelerates the body with the
reel (its top tension peaks near 364 N). The elastic tether stretches as the falling body
overruns the braking reel: the peak of tether.max_tension is the snap load (974 N, 2.7 times
the rigid chain's); the body then recoils, the line goes slack (up to 93 of its segments) and
snaps taut again. The peak's convergence as the tolerance tightens shows that the error
control alone resolves the slack/taut switch (the integrators locate no events; a step across
a switch is rejected and retried smaller).

Writes out/snap.csv and out/snap.png; prints the peak-convergence table."""

import csv
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
from tether_fmu import Tether  # noqa: E402
from tetherfmu import ROOT  # noqa: E402

G = 9.80665
STEP = 0.02
TARGET = 550.0
STOP = 60.0
BRAKE = 20.0  # m/s^2
PARAMETERS = {"tether.length": 5.5, "tether.segments": 1, "init.mode": 2,
              "winch.max_length": TARGET, "winch.min_length": 1.0}
STATION = {"airship.z": 3000.0, "wind.vx": 5.0}


def rate(t, length):
    """min(0.9 g t, 15 m/s), then braking at 20 m/s^2 so as to stop at 550 m (m/s)."""
    stopping = np.sqrt(2.0 * BRAKE * max(TARGET - length, 0.0))
    return max(min(0.9 * G * t, 15.0, stopping), 0.0)


def run(level, tolerance=1e-6, stop=STOP):
    fmu = Tether(f"snap{level}")
    fmu.initialize(parameters={**PARAMETERS, "model.tether": level,
                               "solver.tolerance": tolerance}, inputs=STATION)
    rows = []
    t0 = time.process_time()
    while fmu.time < stop - 1e-9:
        (length,) = fmu.get("tether.length")
        r = rate(fmu.time, length)
        fmu.set(winch__rate=r)
        fmu.step(STEP)
        rows.append((fmu.time, *fmu.get("tether.length", "body.z", "top.tension",
                                        "tether.max_tension", "tether.min_tension"),
                     fmu.get_integer("tether.slack_segments")[0], r))
    cpu = time.process_time() - t0
    warnings = [m for s, c, m in fmu.log if s == 1]
    fmu.close()
    return np.array(rows), cpu, warnings


def main():
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    rigid, rigid_cpu, rigid_warnings = run(1)
    elastic, elastic_cpu, _ = run(2)
    print(f"snap: rigid {rigid_cpu:.2f} s CPU, elastic {elastic_cpu:.2f} s CPU for {STOP:.0f} s")
    pushing = [m for m in rigid_warnings if "pushing" in m]
    print(f"  rigid level: largest link tension {rigid[:, 4].max():.1f} N, smallest "
          f"{rigid[:, 5].min():.1f} N ({len(pushing)} warning(s) of a pushing chain); elastic "
          f"level: largest segment tension {elastic[:, 4].max():.1f} N, up to "
          f"{int(elastic[:, 6].max())} slack segments")
    print("elastic snap-load peak (largest tether.max_tension) against solver.tolerance:")
    print("| tolerance | peak max tension [N] | change from the previous | CPU [s] |")
    print("|---|---|---|---|")
    previous = None
    for tol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        rows, cpu, _ = run(2, tolerance=tol, stop=40.0)
        peak = rows[:, 4].max()
        change = "" if previous is None else f"{peak - previous:+.3f}"
        print(f"| {tol:.0e} | {peak:.3f} | {change} | {cpu:.2f} |")
        previous = peak
    with open(os.path.join(out, "snap.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "level", "tether.length", "body.z", "top.tension", "tether.max_tension",
                    "tether.min_tension", "tether.slack_segments", "winch.rate"])
        for name, rows in (("rigid", rigid), ("elastic", elastic)):
            for r in rows:
                w.writerow([r[0], name, *r[1:]])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    ax[0].plot(rigid[:, 0], rigid[:, 7], color="k", lw=0.8)
    ax[0].set(xlabel="time [s]", ylabel="winch rate [m/s]",
              title="reel: 0.9 g to 15 m/s, braking at 20 m/s2")
    ax[1].plot(elastic[:, 0], elastic[:, 4], color="C3", lw=0.8,
               label="elastic: largest segment tension")
    ax[1].plot(elastic[:, 0], elastic[:, 3], color="C1", lw=0.8, label="elastic: top tension")
    ax[1].plot(rigid[:, 0], rigid[:, 3], color="k", lw=1.4, label="rigid: top tension")
    ax[1].set(xlabel="time [s]", ylabel="[N]", title="tension: the rigid chain misses the snap load")
    ax[1].legend(fontsize=8)
    ax[2].plot(elastic[:, 0], elastic[:, 6], color="C1")
    ax[2].set(xlabel="time [s]", ylabel="slack segments", title="elastic: segments at zero tension")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "snap.png"), dpi=110)
    plt.close(fig)
    print(f"wrote {os.path.join(out, 'snap.csv')}")
    print(f"wrote {os.path.join(out, 'snap.png')}")


if __name__ == "__main__":
    main()
