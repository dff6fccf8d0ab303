"""The drop scene (the seed paper's airdrop test, its figures 2 and 3) and a reel-in scene,
through the packaged FMU.

Drop: the airship holds station at 3000 m in a 5 m/s wind along x. The body hangs at rest on a
5.5 m tether (one segment; 5.5 m is also the nominal segment length, so 550 m ends with 100
segments). At t = 0 it is released and the winch pays out on a braked-reel schedule:

    rate = max(min(15 m/s * tanh(0.9 g t / 15 m/s), sqrt(2 * 1.5 m/s^2 * (550 m - L))), 0.5 m/s)

until winch.max_length = 550 m stops it: the reel runs up at 0.9 g at first (the body falls
nearly freely, the tether keeps about a tenth of its weight), its brake takes it smoothly to
15 m/s, and it decelerates at 1.5 m/s^2 before the end. (A rate with a kink, such as
min(0.9 g t, 15 m/s), jerks the rigid chain: the body's acceleration drops by 0.9 g at once.)
Reel-in: from the end of the drop (at 120 s), the winch rate ramps to -5 m/s at 0.5 m/s^2 and
reels in until winch.min_length = 1 m stops it.

Writes out/drop.csv, out/drop.png, out/reelin.csv, out/reelin.png."""

import csv
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
from tetherfmu import ROOT, Tether  # noqa: E402

STEP = 0.02
TARGET = 550.0
COLUMNS = ["time", "body.x", "body.z", "body.vz", "tether.length", "winch.rate", "top.tension",
           "tether.min_tension"]
PARAMETERS = {"tether.length": 5.5, "tether.segments": 1, "init.mode": 2,
              "winch.max_length": TARGET, "winch.min_length": 1.0}
STATION = {"airship.z": 3000.0, "wind.vx": 5.0}


def drop_rate(fmu):
    """The braked-reel schedule (m/s) from the time and the FMU's deployed length."""
    (length,) = fmu.get("tether.length")
    brake = np.sqrt(2.0 * 1.5 * max(TARGET - length, 0.0))
    return max(min(15.0 * np.tanh(0.9 * 9.80665 * fmu.time / 15.0), brake), 0.5)


def reel_rate(fmu, start=120.0):
    """Reel-in at 5 m/s, reached with a 0.5 m/s^2 ramp from `start` (s)."""
    return -min(5.0, 0.5 * (fmu.time - start + STEP))


def run(schedule, stop, fmu=None, record=None):
    """Steps the FMU to `stop` seconds, setting winch.rate = schedule(fmu) before each step."""
    if fmu is None:
        fmu = Tether("drop")
        fmu.initialize(parameters=PARAMETERS, inputs=STATION)
    rows = record if record is not None else []
    while fmu.time < stop - 1e-9:
        rate = schedule(fmu)
        fmu.set(winch__rate=rate)
        fmu.step(STEP)
        rows.append((fmu.time, *fmu.get("body.x", "body.z", "body.vz", "tether.length"), rate,
                     *fmu.get("top.tension", "tether.min_tension")))
    return fmu, rows


def write(name, rows, title):
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, f"{name}.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    a = np.array(rows)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    ax[0].plot(a[:, 0], a[:, 2])
    ax[0].set(xlabel="time [s]", ylabel="body altitude [m]", title=f"{title}: body altitude")
    ax[1].plot(a[:, 0], a[:, 1])
    ax[1].set(xlabel="time [s]", ylabel="body x [m]", title="lateral position (wind 5 m/s along x)")
    ax[2].plot(a[:, 0], a[:, 6], label="top tension")
    ax[2].plot(a[:, 0], a[:, 7], lw=0.8, label="smallest link tension")
    ax[2].set(xlabel="time [s]", ylabel="[N]", title="tension")
    ax[2].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"{name}.png"), dpi=110)
    plt.close(fig)
    return os.path.join(out, f"{name}.csv"), os.path.join(out, f"{name}.png")


def main():
    t0 = time.process_time()
    fmu, drop = run(drop_rate, 120.0)
    drop_cpu = time.process_time() - t0
    events, jump = fmu.fmu.getInteger([fmu.vr("winch.remesh_events")])[0], fmu.get("winch.remesh_jump")[0]
    segments = "100" if abs(fmu.get("tether.length")[0] - TARGET) < 1e-9 else "?"
    t0 = time.process_time()
    reel = []
    run(reel_rate, 240.0, fmu=fmu, record=reel)
    reel_cpu = time.process_time() - t0
    events2, jump2 = fmu.fmu.getInteger([fmu.vr("winch.remesh_events")])[0], fmu.get("winch.remesh_jump")[0]
    warnings = [m for s, c, m in fmu.log if s == 1]
    fmu.close()
    print(f"drop: 120 s simulated in {drop_cpu:.2f} s CPU, {events} re-mesh events to 550 m "
          f"({segments} segments), largest top-tension jump at a re-mesh {100 * jump:.3f} %")
    print(f"reel-in: 120 s simulated in {reel_cpu:.2f} s CPU, {events2 - events} re-mesh events, "
          f"largest jump overall {100 * jump2:.3f} %, final length {reel[-1][4]:.6f} m")
    for m in warnings:
        print(f"  warning: {m}")
    for p in write("drop", drop, "drop") + write("reelin", reel, "reel-in"):
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
