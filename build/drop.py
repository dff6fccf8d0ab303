"""The drop scene (the seed paper's airdrop test, its figures 2 and 3) and a reel-in scene,
through the package (tether_fmu.drop, tether_fmu.reel_in: the braked-reel schedule and the
start are documented there).

Writes out/drop.csv, out/drop.png, out/reelin.csv, out/reelin.png, out/drop_shape.png (the
tether's shape every 10 s of the drop) and out/drop.gif (its animation).

Importable: PARAMETERS, STATION, STEP, TARGET, drop_rate and reel_rate are the scene's (the
tests and benchmarks use them)."""

import os

from tether_fmu import reel_in
from tether_fmu.plots import drop_animation, drop_overview, shape_snapshots
from tether_fmu.scenes import DROP_PARAMETERS as PARAMETERS  # noqa: F401 (importable)
from tether_fmu.scenes import DROP_STATION as STATION  # noqa: F401
from tether_fmu.scenes import DROP_TARGET as TARGET
from tether_fmu.scenes import drop_rate, reel_rate  # noqa: F401

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
STEP = 0.02
COLUMNS = ["time", "body.x", "body.z", "body.vz", "tether.length", "winch.rate", "top.tension",
           "tether.min_tension"]


def main():
    out = os.path.join(ROOT, "out")
    os.makedirs(out, exist_ok=True)
    reel = reel_in(step=STEP, shape=True, progress=True)
    drop = reel.attrs["drop"]
    a, b = drop.attrs, reel.attrs
    final = drop["tether.length"].iloc[-1]
    segments = "100" if abs(final - TARGET) < 1e-9 else "?"
    print(f"drop: 120 s simulated in {a['cpu_s']:.2f} s CPU, {a['remesh_events']} re-mesh events "
          f"to 550 m ({segments} segments), largest top-tension jump at a re-mesh "
          f"{100 * a['remesh_jump']:.3f} %")
    print(f"reel-in: 120 s simulated in {b['cpu_s']:.2f} s CPU, "
          f"{b['remesh_events'] - a['remesh_events']} re-mesh events, largest jump overall "
          f"{100 * b['remesh_jump']:.3f} %, final length {reel['tether.length'].iloc[-1]:.6f} m")
    for m in b["warnings"]:
        print(f"  warning: {m}")
    paths = []
    for name, table, title in (("drop", drop, "drop"), ("reelin", reel, "reel-in")):
        paths.append(os.path.join(out, f"{name}.csv"))
        table[COLUMNS].to_csv(paths[-1], index=False)
        paths.append(os.path.join(out, f"{name}.png"))
        drop_overview(table, paths[-1], title)
    paths.append(os.path.join(out, "drop_shape.png"))
    shape_snapshots(drop, paths[-1], [1.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 90.0, 120.0],
                    "Drop: the tether's shape (11 points, s/L = 0 ... 1)")
    paths.append(os.path.join(out, "drop.gif"))
    drop_animation(drop, paths[-1])
    for p in paths:
        print(f"wrote {p}")


if __name__ == "__main__":
    main()
