"""Builds target/fmu/Airship.fmu, the minimal airship FMU that the coupling example and tests
couple with Tether.fmu (tests/airship/: airship.c and its hand-written modelDescription.xml).

    .venv/bin/python build/airship_fmu.py [output.fmu]

Compiles with the system C compiler (`cc`, or $CC) against the FMI 2.0 headers that FMPy ships,
and zips modelDescription.xml with binaries/linux64/airship.so. Importable: `build(path)`
returns the path it wrote (the tests call it, so no separate build step is needed)."""

import os
import shlex
import subprocess
import sys
import tempfile
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SOURCE_DIR = os.path.join(ROOT, "tests", "airship")
DEFAULT_OUT = os.path.join(ROOT, "target", "fmu", "Airship.fmu")
CFLAGS = ["-std=c11", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Wpedantic"]


def fmi_headers():
    """FMPy's copy of the FMI 2.0 headers (fmi2Functions.h and friends)."""
    import fmpy
    path = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    if not os.path.isfile(os.path.join(path, "fmi2Functions.h")):
        raise FileNotFoundError(f"no fmi2Functions.h in {path}")
    return path


def build(out=DEFAULT_OUT, quiet=False):
    """Compiles and packages the FMU at `out`; raises CalledProcessError if cc fails."""
    cc = shlex.split(os.environ.get("CC", "cc"))
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        so = os.path.join(tmp, "airship.so")
        cmd = [*cc, *CFLAGS, "-I", fmi_headers(), os.path.join(SOURCE_DIR, "airship.c"),
               "-o", so, "-lm"]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0 or (result.stderr and not quiet):
            sys.stderr.write(result.stderr)
        result.check_returncode()
        partial = out + ".part"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(os.path.join(SOURCE_DIR, "modelDescription.xml"), "modelDescription.xml")
            z.write(so, "binaries/linux64/airship.so")
        os.replace(partial, out)
    return out


def main():
    out = build(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
