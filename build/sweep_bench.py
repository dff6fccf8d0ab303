"""The sweep's speed-up on this machine: the same sweep (default python/examples/hover_wind.toml,
16 cases of 300 s) serially and on a LocalCluster of 1 and 2 workers, wall time each (the
cluster's start included), and whether the results are the same bits. Not part of the suite.

    .venv/bin/python build/sweep_bench.py [SPEC.toml]

The machine's other load (os.getloadavg before each run) is printed beside: on a shared
machine the speed-up is only as good as the cores that are free."""

import os
import sys
import time

from tether_fmu import sweep

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "python", "examples",
                                                               "hover_wind.toml")
    spec = sweep.load_spec(path)
    runs = {}
    for label, kw in (("serial", {"serial": True}), ("dask, 1 worker", {"workers": 1}),
                      ("dask, 2 workers", {"workers": 2})):
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        result = sweep.run(spec, progress=False, **kw)
        wall = time.perf_counter() - t0
        runs[label] = (wall, load, result)
        print(f"{label}: {len(result)} cases in {wall:.1f} s wall (case CPU sum "
              f"{result['cpu_s'].sum():.1f} s; 1-min load before {load:.2f})", flush=True)
    base = runs["serial"][2].drop(columns=sweep.TIMING)
    for label, (wall, _, result) in runs.items():
        same = result.drop(columns=sweep.TIMING).equals(base)
        print(f"| {label} | {wall:.1f} s | {runs['serial'][0] / wall:.2f}x | "
              f"{'identical' if same else 'DIFFERENT'} |")


if __name__ == "__main__":
    main()
