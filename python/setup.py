"""Bundles the repository's built FMU (../target/fmu/Tether.fmu, written by build/package) into
the wheel when it exists, so that `pip install ./python` after `build/package` carries it.
Without it the package locates the FMU at run time (see tether_fmu.fmu.locate)."""

import os
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
BUILT = os.path.join(HERE, "..", "target", "fmu", "Tether.fmu")


class BuildPy(build_py):
    def run(self):
        super().run()
        if os.path.isfile(BUILT) and not getattr(self, "editable_mode", False):
            target = os.path.join(self.build_lib, "tether_fmu", "Tether.fmu")
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copyfile(BUILT, target)


setup(cmdclass={"build_py": BuildPy})
