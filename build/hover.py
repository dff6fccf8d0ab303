"""The seed paper's hover scene through the packaged FMU: 550 m tether, 100 segments, 18 kg
body, airship at 3000 m moving on a circle of radius 5 m with period 40 s in the x-z plane.

Writes out/hover.csv and out/hover.png (the body's steady ellipse and the top tension)."""

import csv
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
from tetherfmu import OUTPUTS, ROOT, Tether, circle  # noqa: E402

STOP, STEP = 600.0, 0.02


def run(parameters=None, stop=STOP, step=STEP):
    fmu = Tether("hover")
    fmu.initialize(parameters=parameters or {}, inputs=circle(0.0))
    rows = [(0.0, *fmu.get(*OUTPUTS))]
    t0 = time.process_time()
    for k in range(int(round(stop / step))):
        fmu.step(step)
        fmu.set_values(circle(fmu.time))
        rows.append((fmu.time, *fmu.get(*OUTPUTS)))
    cpu = time.process_time() - t0
    evaluations = fmu.fmu.getInteger([fmu.vr("solver.evaluations")])[0]
    drift = fmu.get("solver.length_error")[0]
    fmu.close()
    return np.array(rows), cpu, evaluations, drift


def main():
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    rows, cpu, evaluations, drift = run()
    csv_path = os.path.join(out, "hover.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + OUTPUTS)
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = rows[:, 0]
    col = {n: rows[:, i + 1] for i, n in enumerate(OUTPUTS)}
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    late = t >= STOP - 200.0
    a.plot(col["body.x"], col["body.z"], lw=0.6, color="0.7", label="whole run")
    a.plot(col["body.x"][late], col["body.z"][late], lw=1.2, label="last 200 s (steady)")
    a.set_xlabel("body x [m]")
    a.set_ylabel("body altitude z [m]")
    a.set_title("End body trajectory (airship: 5 m circle, 40 s)")
    a.axis("equal")
    a.legend()
    b.plot(t, col["top.tension"], lw=0.8)
    b.set_xlabel("time [s]")
    b.set_ylabel("top tension [N]")
    b.set_title("Force on the airship at the attachment")
    fig.tight_layout()
    png_path = os.path.join(out, "hover.png")
    fig.savefig(png_path, dpi=120)
    print(f"hover scene: {STOP:.0f} s simulated in {cpu:.2f} s CPU ({STOP / cpu:.0f}x real time), "
          f"{evaluations} right-hand-side evaluations ({evaluations / STOP:.0f} per simulated second), "
          f"link-length drift {drift:.1e}")
    print(f"wrote {csv_path}")
    print(f"wrote {png_path}")


if __name__ == "__main__":
    main()
