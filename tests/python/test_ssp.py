"""The coupled airship example as an SSP (tether_fmu.ssp): SystemStructure.ssd validates
against the SSP 1.0 schema (FMPy's reader), names both FMUs, the twelve connections and the
parameters, and Ecos (ecospy) runs it with the results of the package's own coupling within
the coupling's own difference."""

import functools
import os
import sys
import zipfile

import numpy as np
import pytest

from tether_fmu import coupling, ssp
from tetherfmu import ROOT

sys.path.insert(0, os.path.join(ROOT, "build"))
import airship_fmu  # noqa: E402


@pytest.fixture(scope="module")
def scene(fmu_path, tmp_path_factory):
    path = airship_fmu.build(str(tmp_path_factory.mktemp("ssp") / "Airship.fmu"), quiet=True)
    # 20 s with the example's gust compressed into it (peak 10 m/s from 2 s for 10 s).
    wind = functools.partial(coupling.gust, start=2.0, duration=10.0, peak=10.0,
                             steady_from=1e9)
    return coupling.Scene(stop=20.0, wind=wind, tether_fmu=fmu_path, airship_fmu=path)


def test_ssp_validates_and_holds_the_system(scene, tmp_path):
    path = ssp.write(str(tmp_path / "coupled.ssp"), scene)
    d = ssp.validate(path)  # raises if the schema refuses it
    with zipfile.ZipFile(path) as z:
        assert {"SystemStructure.ssd", "resources/Tether.fmu",
                "resources/Airship.fmu"} <= set(z.namelist())
    names = {e.name for e in d.system.elements}
    assert names == {"airship", "tether"}
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in d.system.connections}
    assert len(pairs) == 12
    assert ("airship", "az", "tether", "airship.az") in pairs
    assert ("tether", "top.fz", "airship", "force.fz") in pairs
    # A broken structure is refused (the validation can fail).
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(broken, "w") as b:
        for n in z.namelist():
            data = z.read(n)
            if n == "SystemStructure.ssd":
                data = data.replace(b'kind="input"', b'kind="sideways"', 1)
            b.writestr(n, data)
    with pytest.raises(Exception, match="validate"):
        ssp.validate(str(broken))


def test_ecos_runs_the_ssp_as_the_package_couples(scene, tmp_path):
    path = ssp.write(str(tmp_path / "coupled.ssp"), scene)
    ecos = ssp.run_ecos(path, scene).to_numpy()
    iterated = coupling.run_fmpy(scene, "iterated")[0][1:]
    jacobi = coupling.run_fmpy(scene, "jacobi")[0][1:]
    assert ecos.shape == iterated.shape
    for name in ["airship.x", "airship.z", "top.tension", "top.fz", "body.x", "body.z"]:
        i = coupling.COLUMNS.index(name)
        own = np.abs(jacobi[:, i] - iterated[:, i]).max()
        off = np.abs(ecos[:, i] - iterated[:, i]).max()
        # Ecos steps the loop as libcosim's sequence does (Jacobi, the direct feedthrough
        # lagging a step): its difference from the iterated coupling is that scheme's own
        # difference (measured: within 0.3 % of it, its start differing from FMPy's
        # sequence by 1e-4 m in airship.z); twice it allows for that start.
        assert off <= 2.0 * own, (name, off, own)
        assert own > 0.0
