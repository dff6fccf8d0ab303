"""The coupled airship example as an SSP (tether_fmu.ssp): writes out/coupled.ssp, validates it
against the SSP 1.0 schema (FMPy's reader) and runs it in Ecos, against the package's own
coupling (FMPy, the loop iterated) and its libcosim-sequence twin.

    .venv/bin/python build/ssp.py          # the 300 s example"""

import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from coupled import AIRSHIP_FMU_PATH, ensure_airship_fmu  # noqa: E402
from tether_fmu import coupling, ssp  # noqa: E402

ROOT = os.path.abspath(os.path.join(HERE, ".."))


def main():
    ensure_airship_fmu()
    scene = coupling.Scene(airship_fmu=AIRSHIP_FMU_PATH)
    path = ssp.write(os.path.join(ROOT, "out", "coupled.ssp"), scene)
    ssp.validate(path)
    print(f"wrote {path} (validated against the SSP 1.0 schema)")
    t0 = time.process_time()
    ecos = ssp.run_ecos(path, scene, progress=True).to_numpy()
    cpu = time.process_time() - t0
    iterated = coupling.run_fmpy(scene, "iterated", progress=True)[0][1:]
    jacobi = coupling.run_fmpy(scene, "jacobi", progress=True)[0][1:]
    print(f"Ecos ran {scene.stop:.0f} s in {cpu:.1f} s CPU; largest differences:")
    print("| quantity | Ecos - iterated | libcosim sequence - iterated (the coupling's own) |"
          " Ecos - libcosim sequence |")
    print("|---|---|---|---|")
    for name, unit in [("airship.x", "m"), ("airship.z", "m"), ("top.tension", "N"),
                       ("body.x", "m"), ("body.z", "m")]:
        i = coupling.COLUMNS.index(name)
        d = [np.abs(a[:, i] - b[:, i]).max() for a, b in
             ((ecos, iterated), (jacobi, iterated), (ecos, jacobi))]
        print(f"| {name} [{unit}] | {d[0]:.2e} | {d[1]:.2e} | {d[2]:.2e} |")


if __name__ == "__main__":
    main()
