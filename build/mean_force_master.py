"""What a master that sets no input derivatives does to the mean top force, through the
packaged FMU (README, "The mean top force"; issue 10).

    .venv/bin/python build/mean_force_master.py            # about 1 min on 2 cores
    .venv/bin/python build/mean_force_master.py A.fmu B.fmu # builds side by side

The seed paper's hover (5 m circle of period 40 s in the x-z plane, 100 planar segments, no
wind, 0.1 s communication steps, tolerance 1e-8, 60 s), on the rigid and the elastic level,
run twice: once with the circle's jerk and snap set as input derivatives before every step
(the FMU's extrapolation then follows the circle to O(h^4)), once without (each point's
velocity then differs from where the FMU's constant-acceleration extrapolation ended by
j h^2 / 2, which the rigid chain takes as an impulse). Prints how far the second run's mean
force is from the first's, largest and on average, in N."""

import argparse
import os
import sys

import numpy as np
from tether_fmu import Tether

sys.path.insert(0, os.path.dirname(__file__))
import bench_levels  # noqa: E402

STOP = 60.0  # s
STEP = 0.1  # s


def run(path, level, derivatives):
    """Mean force (x, z) and top tension after every step of one run."""
    fmu = Tether("mean", fmu_path=path) if path else Tether("mean")
    fmu.initialize(parameters={"model.tether": level, "tether.segments": 100,
                               "solver.tolerance": 1e-8, "model.planar": True},
                   inputs=bench_levels.hover(0.0, STOP))
    names = list(bench_levels.hover(0.0, STOP))
    vin = [fmu.vr(n) for n in names]
    vout = [fmu.vr(n) for n in ("top.mean_fx", "top.mean_fz", "top.tension")]
    vrates = [fmu.vr(n) for n in bench_levels.HOVER_RATE_INPUTS]
    f = fmu.fmu
    rec = []
    for k in range(int(round(STOP / STEP))):
        t = k * STEP
        if derivatives:
            f.setRealInputDerivatives(vrates, bench_levels.HOVER_RATE_ORDERS,
                                      bench_levels.hover_rates(t))
        f.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        row = bench_levels.hover(t + STEP, STOP)
        f.setReal(vin, [row[n] for n in names])
        rec.append(f.getReal(vout))
    fmu.close()
    return np.array(rec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmus", nargs="*", help="FMUs to measure (default: the packaged one)")
    args = ap.parse_args()
    for path in args.fmus or [None]:
        name = os.path.basename(path) if path else "target/fmu/Tether.fmu"
        for level, label in ((1, "rigid"), (2, "elastic")):
            smooth, plain = run(path, level, True), run(path, level, False)
            d = np.hypot(*(plain[:, :2] - smooth[:, :2]).T)
            print(f"{name} {label}: mean force without input derivatives against with: largest "
                  f"{d.max():.3g} N, on average {d.mean():.3g} N (weight "
                  f"{np.abs(smooth[:, 1]).mean():.1f} N)", flush=True)


if __name__ == "__main__":
    main()
