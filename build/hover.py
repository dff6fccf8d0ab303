"""The seed paper's hover scene (tether_fmu.hover: 550 m tether, 100 segments, 18 kg body,
airship at 3000 m moving on a circle of radius 5 m with period 40 s in the x-z plane), 600 s.

Writes out/hover.csv (time, the airship inputs, the outputs), out/hover.png (the body's steady
ellipse and the top tension), out/hover_shape.png (the tether's shape through the last period),
out/hover_fig4-7.png (the paper's figures 4-7: airship track, body track, body horizontal and
vertical velocity)."""

import os

from tether_fmu import OUTPUTS, hover
from tether_fmu.plots import hover_overview, paper_figures, shape_snapshots
from tether_fmu.scenes import AIRSHIP

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
STOP, STEP = 600.0, 0.02


def main():
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    table = hover(duration=STOP, step=STEP, shape=True, progress=True)
    cpu, evaluations = table.attrs["cpu_s"], table.attrs["evaluations"]
    paths = {name: os.path.join(out, name) for name in
             ("hover.csv", "hover.png", "hover_shape.png", "hover_fig4-7.png")}
    given = [c for c in AIRSHIP if c in table]  # (the circle sets x and z)
    table[["time", *given, *OUTPUTS]].to_csv(paths["hover.csv"], index=False)
    hover_overview(table, paths["hover.png"])
    shape_snapshots(table, paths["hover_shape.png"], [STOP - 40.0 + 5.0 * k for k in range(9)],
                    "Hover: the tether through the last 40 s period (every 5 s)", relative=True)
    paper_figures(table, paths["hover_fig4-7.png"])
    print(f"hover scene: {STOP:.0f} s simulated in {cpu:.2f} s CPU ({STOP / cpu:.0f}x real time, "
          f"shape read at every point), {evaluations} right-hand-side evaluations "
          f"({evaluations / STOP:.0f} per simulated second), link-length drift "
          f"{table.attrs['length_error']:.1e}")
    for p in paths.values():
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
