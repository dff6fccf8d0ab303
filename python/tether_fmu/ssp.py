"""The coupled airship example (tether_fmu.coupling) as an SSP 1.0 file: SystemStructure.ssd
with both FMUs in resources/, the twelve connections and the parameters (inline
ParameterBindings), checked against the SSP schema with FMPy's reader, and run in Ecos
(ecospy) with the example's gust set on both wind inputs at every step.

    write(path)          writes the .ssp (from Tether.fmu and Airship.fmu)
    validate(path)       reads it back with fmpy.ssp.ssd.read_ssd(validate=True)
    run_ecos(path, ...)  runs it in Ecos; returns a table with coupling.COLUMNS
"""

import os
import zipfile
from xml.sax.saxutils import quoteattr

import numpy as np
import pandas as pd

from .coupling import (AIRSHIP_FORCE, AIRSHIP_OUT, AIRSHIP_STATE, COLUMNS, TETHER_INPUT,
                       TETHER_OUT, TOP_FORCE, WIND, Scene, locate_airship)
from .fmu import locate

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')


#: The name of every component's ParameterSet: Ecos applies an SSD's parameter sets only when
#: its initialization is given the set's name (run_ecos gives this one).
PARAMETER_SET = "initial"


def _type(value):
    if isinstance(value, bool):
        return f'<ssv:Boolean value="{str(value).lower()}"/>'
    if isinstance(value, int):
        return f'<ssv:Integer value="{value}"/>'
    return f'<ssv:Real value="{float(value)!r}"/>'


def _component(name, source, inputs, outputs, parameters):
    def connector(n, kind, value=None):
        t = "<ssc:Real/>" if value is None or isinstance(value, float) else (
            "<ssc:Boolean/>" if isinstance(value, bool) else "<ssc:Integer/>")
        return f'        <ssd:Connector name={quoteattr(n)} kind="{kind}">{t}</ssd:Connector>'
    lines = [f'      <ssd:Component name="{name}" source="{source}" '
             f'type="application/x-fmu-sharedlibrary">', "        <ssd:Connectors>"]
    lines += [connector(n, "input") for n in inputs]
    lines += [connector(n, "output") for n in outputs]
    lines += [connector(n, "parameter", v) for n, v in parameters.items()]
    lines.append("        </ssd:Connectors>")
    if parameters:
        lines += ["        <ssd:ParameterBindings>", "          <ssd:ParameterBinding>",
                  "            <ssd:ParameterValues>",
                  f'              <ssv:ParameterSet version="1.0" name="{PARAMETER_SET}">',
                  "                <ssv:Parameters>"]
        lines += [f"                  <ssv:Parameter name={quoteattr(n)}>{_type(v)}"
                  f"</ssv:Parameter>" for n, v in parameters.items()]
        lines += ["                </ssv:Parameters>", "              </ssv:ParameterSet>",
                  "            </ssd:ParameterValues>", "          </ssd:ParameterBinding>",
                  "        </ssd:ParameterBindings>"]
    lines.append("      </ssd:Component>")
    return lines


def system_structure(scene):
    """The SystemStructure.ssd text of the coupled scene `scene` (a coupling.Scene: its
    parameters and step; the wind is the master's, left to the runner)."""
    conn = [("airship", a, "tether", t) for a, t in zip(AIRSHIP_STATE, TETHER_INPUT)]
    conn += [("tether", t, "airship", a) for t, a in zip(TOP_FORCE, AIRSHIP_FORCE)]
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription {NS} version="1.0" name="coupled_airship">',
             '  <ssd:System name="coupled_airship" description="Tether.fmu below Airship.fmu: '
             'the airship\'s motion drives the attachment, the top force acts on the airship">',
             "    <ssd:Elements>"]
    lines += _component("airship", "resources/Airship.fmu", AIRSHIP_FORCE + WIND,
                        AIRSHIP_OUT, scene.airship)
    lines += _component("tether", "resources/Tether.fmu", TETHER_INPUT + WIND, TETHER_OUT,
                        scene.tether)
    lines += ["    </ssd:Elements>", "    <ssd:Connections>"]
    lines += [f'      <ssd:Connection startElement="{a}" startConnector="{x}" '
              f'endElement="{b}" endConnector="{y}"/>' for a, x, b, y in conn]
    lines += ["    </ssd:Connections>", "  </ssd:System>",
              f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{scene.stop!r}"/>',
              "</ssd:SystemStructureDescription>", ""]
    return "\n".join(lines)


def write(path, scene=None):
    """Writes the coupled example as an .ssp at `path` (the FMUs of `scene`, a
    coupling.Scene, by default the example's); returns the path."""
    scene = scene or Scene()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", system_structure(scene))
        z.write(locate(scene.tether_fmu), "resources/Tether.fmu")
        z.write(locate_airship(scene.airship_fmu), "resources/Airship.fmu")
    return path


def validate(path):
    """Reads the .ssp with FMPy's SSP reader, which validates SystemStructure.ssd against the
    SSP 1.0 schema (raises with the schema's messages if it does not); returns FMPy's
    SystemStructureDescription."""
    from fmpy.ssp.ssd import read_ssd
    return read_ssd(path, validate=True)


def run_ecos(path, scene=None, progress=None):
    """Runs the .ssp in Ecos (ecospy) for `scene`'s duration and step (coupling.Scene),
    setting the scene's wind on both FMUs' wind inputs before every step (an SSP carries no
    time signal); returns a table with coupling.COLUMNS, one row after each step."""
    from ecospy import EcosSimulation

    from .progress import make as make_progress
    scene = scene or Scene()
    h = scene.step_ns / 1e9
    report = make_progress(progress, "ecos", scene.stop, "s simulated")
    rows = []
    with EcosSimulation(ssp_path=path, step_size=h) as sim:
        w0 = scene.wind(0.0)
        for name, value in zip(WIND, w0):
            for inst in ("airship", "tether"):
                sim.set_real(f"{inst}::{name}", value)
        sim.init(parameter_set=PARAMETER_SET)
        for k in range(scene.steps):
            if k > 0:
                for name, value in zip(WIND, scene.wind(scene.t(k))):
                    for inst in ("airship", "tether"):
                        sim.set_real(f"{inst}::{name}", value)
            sim.step(1)
            t1 = scene.t(k + 1)
            rows.append([t1, *[sim.get_real(f"airship::{n}") for n in AIRSHIP_OUT],
                         *[sim.get_real(f"tether::{n}") for n in TETHER_OUT],
                         *scene.wind(t1)])
            report.update(t1)
    return pd.DataFrame(np.array(rows), columns=COLUMNS)
