"""pytest fixtures for the Tether.fmu tests. Nothing here builds the FMU: run `build/package`
first (or point TETHER_FMU at a Tether.fmu)."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
from tether_fmu import Tether  # noqa: E402
from tetherfmu import FMU_PATH  # noqa: E402

# The package's Tether defaults to the FMU under test.
os.environ.setdefault("TETHER_FMU", FMU_PATH)


@pytest.fixture(scope="session")
def fmu_path():
    """Path of the FMU under test; fails (not skips: a missing FMU is a broken build, not an
    optional feature) with a clear message if it is not there."""
    if not os.path.isfile(FMU_PATH):
        pytest.fail(f"{FMU_PATH} does not exist: run `build/package` first "
                    f"(or set TETHER_FMU to the FMU to test)", pytrace=False)
    return FMU_PATH


@pytest.fixture
def make(fmu_path):
    """Factory for Tether instances that are freed at teardown, whatever state the test left
    them in (fmi2Terminate is only attempted where it is allowed)."""
    made = []

    def factory(name="test", **kwargs):
        t = Tether(name, fmu_path=fmu_path, **kwargs)
        made.append(t)
        return t

    yield factory
    for t in made:
        try:
            t.close(terminate=False)
        except Exception:  # noqa: BLE001 - teardown must free every instance
            pass
