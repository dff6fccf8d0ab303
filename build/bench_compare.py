"""Two builds of Tether.fmu side by side in one run, through build/bench.py's master loop on
the paper's hover (100 planar segments, 600 s, 0.1 s steps, exact jerk and snap), alternating
old and new three times per tolerance: the real-time factor with the loop and of the FMU alone
(the loop without fmi2DoStep taken off), and the ratio.

    .venv/bin/python build/bench_compare.py OLD.fmu NEW.fmu [TOL ...]

BENCH_REPS=k alternates k times instead of three; each line then also gives the ratio of the
fastest runs (on a shared machine the least disturbed: the median of three moved by 20 % from
one call to the next there).

An older build comes from a worktree: `git worktree add --detach /tmp/old REV &&
(cd /tmp/old && build/package --host)`, then /tmp/old/target/fmu/Tether.fmu.
"""

import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench  # noqa: E402  (the scenes and the master loop, written once)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    fmus = {"old": os.path.abspath(sys.argv[1]), "new": os.path.abspath(sys.argv[2])}
    tols = [float(x) for x in sys.argv[3:]] or [1e-3, 1e-6]
    for tol in tols:
        loop = {k: [] for k in fmus}
        io = {k: [] for k in fmus}
        for _ in range(int(os.environ.get("BENCH_REPS", "3"))):
            for name, path in fmus.items():
                bench.FMU_COPY = path
                task = dict(scene="hover", n=100, tol=tol, stop=600.0, kind="grid")
                loop[name].append(bench.run_point(task)["cpu"])
                io[name].append(bench.run_point(dict(task, nostep=True))["cpu"])
        alone, fastest = {}, {}
        line = [f"tol {tol:g}:"]
        for name in fmus:
            c, o = statistics.median(loop[name]), statistics.median(io[name])
            alone[name] = c - o
            fastest[name] = min(loop[name]) - min(io[name])
            line.append(f"{name} loop {600 / c:.0f}x, FMU alone {600 / (c - o):.0f}x "
                        f"({1e3 * (c - o) / 600:.4f} ms per simulated s)")
        line.append(f"old / new (FMU alone) {alone['old'] / alone['new']:.2f}, "
                    f"of the fastest runs {fastest['old'] / fastest['new']:.2f}")
        print("  ".join(line), flush=True)


if __name__ == "__main__":
    main()
