"""Small helpers to drive Tether.fmu from Python with FMPy's low-level FMU2Slave API."""

import os
import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, addLoggerProxy, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from ctypes import byref

#: fmi2StatusKind fmi2LastSuccessfulTime.
fmi2LastSuccessfulTime = 2

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FMU_PATH = os.environ.get("TETHER_FMU", os.path.join(ROOT, "target", "fmu", "Tether.fmu"))

INPUTS = ["airship.x", "airship.y", "airship.z", "airship.vx", "airship.vy", "airship.vz",
          "airship.ax", "airship.ay", "airship.az", "wind.vx", "wind.vy", "wind.vz", "winch.rate"]
OUTPUTS = ["body.x", "body.y", "body.z", "body.vx", "body.vy", "body.vz",
           "top.fx", "top.fy", "top.fz", "top.tension", "tether.length", "tether.min_tension"]


class Tether:
    """One instance of the FMU, with values addressed by name."""

    def __init__(self, name="tether", fmu_path=FMU_PATH, logging_on=False, guid=None, log=None,
                 unzip_dir=None):
        """Instantiates the FMU. `guid` overrides the model description's GUID (to test the
        FMU's refusal); `log` is an optional list to collect log lines in, which the caller
        keeps even when instantiation fails (FMPy raises if fmi2Instantiate returns NULL);
        `unzip_dir` reuses an extracted FMU (another instance's `.dir`: both then share one
        loaded library), which this instance then does not delete."""
        self.md = read_model_description(fmu_path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._owns_dir = unzip_dir is None
        self.dir = extract(fmu_path) if unzip_dir is None else unzip_dir
        #: (status, category, message) of every log line the FMU sent.
        self.log = [] if log is None else log

        def record(env, instance, status, category, message):
            self.log.append((status, category.decode(), message.decode()))

        self._callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(record)
        self._callbacks.logger = self._logger
        addLoggerProxy(byref(self._callbacks))
        self.fmu = FMU2Slave(guid=self.md.guid if guid is None else guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        try:
            self.fmu.instantiate(loggingOn=logging_on, callbacks=self._callbacks)
        except Exception:
            if self._owns_dir:
                shutil.rmtree(self.dir, ignore_errors=True)
            raise
        self.closed = False
        self.time = 0.0

    def vr(self, name):
        return self.vars[name].valueReference

    def set(self, **values):
        """Sets variables by name (dots written as '__'), each with its own type."""
        for key, value in values.items():
            name = key.replace("__", ".")
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])

    def set_values(self, mapping):
        self.set(**{k.replace(".", "__"): v for k, v in mapping.items()})

    def get(self, *names):
        return np.array(self.fmu.getReal([self.vr(n) for n in names]))

    def get_integer(self, *names):
        return list(self.fmu.getInteger([self.vr(n) for n in names]))

    def get_boolean(self, *names):
        return list(self.fmu.getBoolean([self.vr(n) for n in names]))

    def outputs(self):
        """All interface outputs as a dict."""
        return dict(zip(OUTPUTS, self.get(*OUTPUTS)))

    def last_successful_time(self):
        """fmi2GetRealStatus(fmi2LastSuccessfulTime)."""
        return self.fmu.getRealStatus(fmi2LastSuccessfulTime)

    def log_since(self, n):
        """Log lines after the first n."""
        return self.log[n:]

    def initialize(self, parameters=None, inputs=None, start=0.0):
        self.fmu.setupExperiment(startTime=start)
        if parameters:
            self.set_values(parameters)
        self.fmu.enterInitializationMode()
        if inputs:
            self.set_values(inputs)
        self.fmu.exitInitializationMode()
        self.time = start

    def step(self, h):
        status = self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h
        return status

    def close(self, terminate=True):
        """Terminates (unless `terminate` is false, e.g. in the Error state, where
        fmi2Terminate is not allowed) and frees the instance and its unzipped files.
        A second call does nothing."""
        if self.closed:
            return
        self.closed = True
        try:
            if terminate:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            if self._owns_dir:
                shutil.rmtree(self.dir, ignore_errors=True)


def circle(t, radius=5.0, period=40.0, altitude=3000.0):
    """The hover scene's attachment motion: a circle in the x-z plane (position, velocity,
    acceleration as dicts of input values)."""
    w = 2.0 * np.pi / period
    c, s = np.cos(w * t), np.sin(w * t)
    return {
        "airship.x": radius * c, "airship.z": altitude + radius * s,
        "airship.vx": -radius * w * s, "airship.vz": radius * w * c,
        "airship.ax": -radius * w * w * c, "airship.az": -radius * w * w * s,
    }
