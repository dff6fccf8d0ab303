"""The package's scenes (tether_fmu.scenes) through the packaged FMU: each returns a table with
the time, the inputs it set and the outputs; the shape locals tether.shape[k] read through FMPy
start at the attachment input and end at the body output, bit for bit; a held input overrides
the scene's own; a refused parameter carries the FMU's message."""

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

import tether_fmu as tf
from tether_fmu.plots import shape_points

SHORT = {"parameters": {"tether.segments": 10}}


@pytest.mark.parametrize("name", ["hover", "station", "tow"])
def test_scene_tables_and_shape_ends(name):
    table = tf.SCENES[name].function(duration=3.0, step=0.1, shape=True, **SHORT)
    assert len(table) == 31
    assert np.allclose(np.diff(table["time"]), 0.1)
    for row in (0, 15, 30):
        p = shape_points(table, row)
        r = table.iloc[row]
        assert [p[-1, 0], p[-1, 1], p[-1, 2]] == [r["body.x"], r["body.y"], r["body.z"]]
        for c, axis in enumerate("xyz"):
            if f"airship.{axis}" in table:
                assert p[0, c] == r[f"airship.{axis}"]
    # Along the tether the points are about L / 10 apart (550 m, nearly straight).
    gaps = np.linalg.norm(np.diff(shape_points(table, 30), axis=0), axis=1)
    assert np.all(np.abs(gaps - 55.0) < 0.5)


def test_held_input_overrides_the_scene():
    still = tf.hover(duration=2.0, step=0.1, **SHORT)
    windy = tf.hover(duration=2.0, step=0.1, inputs={"wind.vx": 8.0}, **SHORT)
    assert (windy["wind.vx"] == 8.0).all() and (still["wind.vx"] == 0.0).all()
    assert windy["body.x"].iloc[-1] > still["body.x"].iloc[-1] + 1.0


def test_reel_in_continues_the_drop():
    reel = tf.reel_in(duration=4.0, step=0.02, drop_settings={"duration": 6.0})
    drop = reel.attrs["drop"]
    assert drop["tether.length"].iloc[-1] > 5.5
    assert reel["time"].iloc[0] == pytest.approx(6.02)
    assert (reel["winch.rate"] < 0).all()
    assert reel["tether.length"].iloc[-1] < drop["tether.length"].iloc[-1]


def test_refused_parameter_carries_the_fmus_message():
    with pytest.raises(FMICallException) as e:
        tf.hover(duration=1.0, step=0.1, parameters={"body.mass": -1.0})
    assert "body.mass = -1 is out of range" in e.value.tether_log
