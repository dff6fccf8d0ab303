"""The coupled airship example (tether_fmu.coupled: Tether.fmu and Airship.fmu in a two-way
coupling): runs it under FMPy iterated, FMPy in libcosim's sequence and libcosim, compares them,
and writes out/coupled.csv and out/coupled.png.

    .venv/bin/python build/coupled.py          # 300 s"""

import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from airship_fmu import DEFAULT_OUT as AIRSHIP_FMU_PATH, build as build_airship  # noqa: E402
from tether_fmu.coupling import COLUMNS, G, Scene, columns, plot, run_fmpy, run_libcosim  # noqa: E402

ROOT = os.path.abspath(os.path.join(HERE, ".."))


def ensure_airship_fmu(path=AIRSHIP_FMU_PATH):
    """Builds Airship.fmu if it is missing or older than its sources."""
    src = os.path.join(ROOT, "tests", "airship")
    newest = max(os.path.getmtime(os.path.join(src, f)) for f in os.listdir(src))
    if not os.path.isfile(path) or os.path.getmtime(path) < newest:
        build_airship(path, quiet=True)
    return path


def main():
    ensure_airship_fmu()
    scene = Scene(airship_fmu=AIRSHIP_FMU_PATH)
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    timings = {}
    t0 = time.process_time()
    ref, info = run_fmpy(scene, "iterated", progress=True)
    timings["FMPy, iterated"] = time.process_time() - t0
    t0 = time.process_time()
    jac, _ = run_fmpy(scene, "jacobi", progress=True)
    timings["FMPy, libcosim's sequence"] = time.process_time() - t0
    lib = None
    try:
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        log_output_level(CosimLogLevel.ERROR)  # only its errors
        t0 = time.process_time()
        lib = run_libcosim(scene)
        timings["libcosim"] = time.process_time() - t0
    except ImportError:
        print("libcosimpy not installed: libcosim run skipped")
    csv_path = os.path.join(out, "coupled.csv")
    np.savetxt(csv_path, ref, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.17g")
    png_path = os.path.join(out, "coupled.png")
    plot(ref, png_path, "Tether.fmu + Airship.fmu, two-way coupling through FMPy "
         "(gust 10 m/s at 30 s, steady 5 m/s from 150 s)")
    c = columns(ref)
    dev = np.hypot(c["airship.x"], c["airship.z"] - 3000.0)
    print(f"coupled scene: {scene.stop:.0f} s, step {scene.step_ns / 1e9} s; "
          + ", ".join(f"{k} {v:.1f} s CPU" for k, v in timings.items()))
    print(f"  loop iterations per point: mean {info['iterations'].mean():.2f}, "
          f"max {info['iterations'].max()}; largest residual {info['residual']:.1e}")
    print(f"  airship: largest excursion {dev.max():.2f} m, final x {c['airship.x'][-1]:.3f} m, "
          f"z - 3000 {c['airship.z'][-1] - 3000:.3f} m")
    print(f"  top tension: {c['top.tension'].min():.1f} .. {c['top.tension'].max():.1f} N, "
          f"final top.fz {c['top.fz'][-1]:.2f} N (body + tether weight {21 * G:.2f} N)")
    d = np.abs(jac[1:, 1:] - ref[1:, 1:]).max(axis=0)
    print(f"  iterated vs libcosim's sequence (FMPy): largest difference airship.x "
          f"{d[COLUMNS.index('airship.x') - 1]:.2e} m, top.tension "
          f"{d[COLUMNS.index('top.tension') - 1]:.2e} N")
    if lib is not None:
        same = np.array_equal(lib[1:], jac[1:])
        print(f"  libcosim vs FMPy with libcosim's sequence: "
              f"{'bit-identical' if same else 'DIFFERENT: largest %.3e' % np.nanmax(np.abs(lib[1:] - jac[1:]))}")
    print(f"wrote {csv_path}")
    print(f"wrote {png_path}")


if __name__ == "__main__":
    main()
