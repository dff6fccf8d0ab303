"""What is test-specific: the repository root and the FMU under test ($TETHER_FMU, else the
build's target/fmu/Tether.fmu). The FMU helpers themselves are the package's (tether_fmu)."""

import os

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FMU_PATH = os.environ.get("TETHER_FMU", os.path.join(ROOT, "target", "fmu", "Tether.fmu"))
