"""The package's sweeps (tether_fmu.sweep): the same 16 cases on a Dask LocalCluster of 2
workers and serially give the same results bit for bit; failed and discarded cases are
recorded with their message and do not stop the sweep; the spec is checked before anything
runs; Monte Carlo draws are fixed by the seed."""

import numpy as np
import pandas as pd
import pytest

from tether_fmu import sweep

# Small cases (a 5-segment tether, 10 s at 0.1 s: well under a second each), so that the
# Dask run's cost is mostly the cluster's start.
BASE = dict(scene="hover", duration=10.0, step=0.1, parameters={"tether.segments": 5})


def spec16(fmu_path):
    """16 cases over an FMU input held constant, an FMU parameter and a scene setting."""
    return sweep.Spec.from_dict({
        **BASE, "fmu": fmu_path,
        "grid": {"wind_speed": [0.0, 3.0, 6.0, 9.0], "tether.length": [300.0, 550.0],
                 "wind.vz": [0.0, 1.0]},
    })


def identical(a, b):
    """Every column but the CPU time equal, floats bit for bit (NaN where both are NaN)."""
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        if c in sweep.TIMING:
            continue
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.int64), y.view(np.int64)), c
        else:
            assert list(x) == list(y), c


def test_dask_local_cluster_equals_serial(fmu_path):
    spec = spec16(fmu_path)
    serial = sweep.run(spec, serial=True, progress=False)
    dask = sweep.run(spec, workers=2, progress=False)
    assert len(serial) == 16
    assert (serial["status"] == "ok").all(), serial["message"].tolist()
    identical(serial, dask)
    # The cases differ (the comparison above is not between copies of one run): the body's
    # mean x grows with the wind speed (the scene's wind, along x), and an updraft (the FMU
    # input wind.vz held) lifts it.
    for (vz, length), rows in serial.groupby(["wind.vz", "tether.length"]):
        assert np.all(np.diff(rows["body.x.mean"].to_numpy()) > 0), (vz, length)
    still, up = (serial[serial["wind.vz"] == v].reset_index() for v in (0.0, 1.0))
    assert (up["body.z.mean"] > still["body.z.mean"]).all()
    for m in sweep.METRICS:
        assert (serial[f"{m}.min"] <= serial[f"{m}.mean"]).all()
        assert (serial[f"{m}.mean"] <= serial[f"{m}.max"]).all()


def test_failed_cases_are_recorded_and_the_sweep_goes_on(fmu_path, tmp_path):
    spec = sweep.Spec.from_dict({**BASE, "fmu": fmu_path, "duration": 2.0,
                                 "grid": {"body.mass": [18.0, -1.0],
                                          "solver.max_steps": [1, 1000000]}})
    r = sweep.run(spec, serial=True, progress=False)
    by = {(row["body.mass"], row["solver.max_steps"]): row for _, row in r.iterrows()}
    assert by[(18.0, 1000000)]["status"] == "ok"
    # One internal step cannot cover a communication step: fmi2Discard, the FMU's reason kept.
    assert by[(18.0, 1)]["status"] == "discard"
    assert "solver.max_steps" in by[(18.0, 1)]["message"]
    for steps in (1, 1000000):
        bad = by[(-1.0, steps)]
        assert bad["status"] == "error"
        assert "body.mass = -1 is out of range" in bad["message"]
        assert np.isnan(bad["body.x.mean"])
    paths = sweep.write(r, str(tmp_path), spec)
    back = pd.read_parquet(paths[0])
    identical(r, back)


def test_spec_is_checked_before_running(fmu_path):
    with pytest.raises(ValueError, match="neither a setting"):
        sweep.Spec.from_dict({**BASE, "fmu": fmu_path, "grid": {"wind.speed": [1.0]}})
    with pytest.raises(ValueError, match="unknown keys"):
        sweep.Spec.from_dict({**BASE, "fmu": fmu_path, "grids": {}})
    with pytest.raises(ValueError, match="uniform"):
        sweep.Spec.from_dict({**BASE, "fmu": fmu_path, "random": {"n": 2, "body.mass": 3}})


def test_monte_carlo_draws_follow_the_seed(fmu_path):
    d = {**BASE, "fmu": fmu_path, "grid": {"tether.length": [300.0, 550.0]},
         "random": {"n": 3, "seed": 7, "body.mass": {"uniform": [10.0, 30.0]},
                    "wind_speed": {"normal": [5.0, 1.0]}}}
    a, b = sweep.Spec.from_dict(d).cases(), sweep.Spec.from_dict(d).cases()
    assert a == b and len(a) == 6
    assert len({c["body.mass"] for c in a}) == 6
    assert all(10.0 <= c["body.mass"] <= 30.0 for c in a)
    other = sweep.Spec.from_dict({**d, "random": {**d["random"], "seed": 8}}).cases()
    assert other != a
