"""Payout and reel-in through the packaged FMU: the drop scene of build/drop.py (release, braked
reel to 550 m, reel-in to 1 m), and FMU state serialization across re-meshing events.

Run `build/package` first. `pytest -s tests/python/test_payout.py` prints the measured numbers.
"""

import os
import sys

import numpy as np
import pytest

from tether_fmu import OUTPUTS
from tetherfmu import ROOT

sys.path.insert(0, os.path.join(ROOT, "build"))
import drop  # noqa: E402  (build/drop.py: the scene's parameters and winch schedules)

EPS = np.finfo(float).eps
#: fmi2Warning, the status of the log lines that carry the winch and slack warnings.
WARNING = 1


def start_drop(make, planar):
    """An FMU instance set up as build/drop.py's drop scene (5.5 m, one segment, hanging at
    3000 m in a 5 m/s wind), planar or spatial."""
    fmu = make("drop")
    fmu.initialize(parameters={**drop.PARAMETERS, "model.planar": planar}, inputs=drop.STATION)
    return fmu


def observe(fmu):
    """Every interface output, the deployed length, and the re-meshing locals."""
    values = fmu.get(*OUTPUTS, "winch.remesh_jump")
    (events,) = fmu.get_integer("winch.remesh_events")
    return values, events


# --------------------------------------------------------------------------------------------
# 9. The drop scene, down to 550 m and back to 1 m
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("planar", [False, True], ids=["spatial", "planar"])
def test_drop_and_reel_in(make, planar):
    fmu = start_drop(make, planar)
    lo, hi = drop.PARAMETERS["winch.min_length"], drop.PARAMETERS["winch.max_length"]
    (length0,) = fmu.get("tether.length")
    assert length0 == 5.5
    integral = length0  # L_0 + the integral of the effective rate (piecewise constant per step)
    # Round-off bound on |tether.length - integral|: each step rounds l_1 = l_1(t_0) + rate
    # (t - t_0) with t up to 240 s, re-sums the lengths (up to 550 m) and the reference sum
    # rounds once; allow 4 eps of (L_max + |rate| t) per step, accumulated.
    bound = 0.0
    worst = 0.0
    at_limit_steps = 0
    events_at_550 = None
    for phase, schedule, stop in [("drop", drop.drop_rate, 120.0),
                                  ("reel-in", drop.reel_rate, 240.0)]:
        while fmu.time < stop - 1e-9:
            rate = schedule(fmu)
            fmu.set(winch__rate=rate)
            fmu.step(drop.STEP)  # FMPy raises on fmi2Discard, fmi2Error and fmi2Fatal
            values, events = observe(fmu)
            assert np.all(np.isfinite(values)), f"{phase}, t = {fmu.time}: non-finite output {values}"
            length = values[OUTPUTS.index("tether.length")]
            free = integral + rate * drop.STEP
            bound += 4 * EPS * (hi + abs(rate) * fmu.time)
            if lo < free < hi:
                # Not at a limit: the length is the integral of the rate.
                integral = free
                err = abs(length - integral)
                assert err <= bound, (f"{phase}, t = {fmu.time}: length {length} vs integral "
                                      f"{integral} ({err:.3e} > {bound:.3e})")
                worst = max(worst, err)
            else:
                # At (or reaching) a limit: the length lands on it and stays.
                integral = min(max(free, lo), hi)
                at_limit_steps += 1
                assert abs(length - integral) <= 16 * EPS * integral, (
                    f"{phase}, t = {fmu.time}: length {length} at the limit {integral}")
        if phase == "drop":
            events_at_550 = events
            (length_550,) = fmu.get("tether.length")
            assert abs(length_550 - drop.TARGET) <= 16 * EPS * drop.TARGET
    values, events = observe(fmu)
    jump = values[-1]
    final = values[OUTPUTS.index("tether.length")]
    print(f"\ndrop + reel-in ({'planar' if planar else 'spatial'}): {events_at_550} re-mesh events "
          f"to 550 m, {events} in all; largest top-tension jump at a re-mesh {100 * jump:.3f} %; "
          f"worst |length - integral of rate| {worst:.2e} m (bound {bound:.1e} m); final length "
          f"{float(final)!r} m; {at_limit_steps} steps at a limit")
    # One segment of 5.5 m (the nominal length) grows to 100: 99 splits, no merge on the way
    # down (the rate never goes below 0.5 m/s); reel-in merges all of them back, 99 merges.
    assert events_at_550 == 99, f"{events_at_550} re-mesh events to 550 m (100 segments need 99)"
    assert events == 198, f"{events} re-mesh events in all (99 splits + 99 merges expected)"
    assert jump < 0.005, f"a re-mesh jumped the top tension by {100 * jump:.3f} %"
    assert final == pytest.approx(1.0, abs=1e-12)
    # One warning per limit episode: 550 m, then 1 m.
    stops = [m for s, c, m in fmu.log if s == WARNING and "winch stopped" in m]
    assert len(stops) == 2, stops
    assert "550 m" in stops[0] and "reached 1 m" in stops[1], stops
    others = [m for s, c, m in fmu.log if s == WARNING and "winch stopped" not in m]
    if others:
        print("  other warnings:", *others, sep="\n    ")


# --------------------------------------------------------------------------------------------
# 10. Serialization across re-meshing
# --------------------------------------------------------------------------------------------

def continue_drop(fmu, stop):
    """Steps the drop schedule on to `stop` (s), recording every output, the re-meshing locals
    and the integrator's evaluation count after each step."""
    rows = []
    while fmu.time < stop - 1e-9:
        fmu.set(winch__rate=drop.drop_rate(fmu))
        fmu.step(drop.STEP)
        values, events = observe(fmu)
        rows.append(np.concatenate([values, [events, *fmu.get_integer("solver.evaluations")]]))
    return np.array(rows)


@pytest.mark.parametrize("planar", [False, True], ids=["spatial", "planar"])
def test_serialized_state_before_a_split_continues_bit_identically(make, planar):
    fmu = start_drop(make, planar)
    # The first split comes when the single 5.5 m segment reaches 8.8 m: save just before.
    while fmu.get("tether.length")[0] < 8.0:
        fmu.set(winch__rate=drop.drop_rate(fmu))
        fmu.step(drop.STEP)
    (events,) = fmu.get_integer("winch.remesh_events")
    assert events == 0, "the state must be taken before the first split"
    saved_at = fmu.time
    state = fmu.fmu.getFMUstate()
    data = fmu.fmu.serializeFMUstate(state)
    fmu.fmu.freeFMUstate(state)

    # A fresh instance of the same FMU (its own extracted copy), only instantiated: the state
    # carries the parameters (model.planar included), the inputs and the time.
    fresh = make("fresh")
    restored = fresh.fmu.deSerializeFMUstate(data)
    fresh.fmu.setFMUstate(restored)
    fresh.fmu.freeFMUstate(restored)
    fresh.time = saved_at
    assert fresh.last_successful_time() == saved_at
    assert np.array_equal(fresh.get(*OUTPUTS), fmu.get(*OUTPUTS))

    stop = saved_at + 8.0
    original = continue_drop(fmu, stop)
    copy = continue_drop(fresh, stop)
    splits = int(original[-1, -2])
    print(f"\nserialized at t = {saved_at:.2f} s ({len(data)} bytes, "
          f"{'planar' if planar else 'spatial'}); {splits} splits in the next 8 s, "
          f"{len(original)} steps compared")
    assert splits >= 10, f"only {splits} splits after the save"
    assert original.shape == copy.shape
    # Bit for bit (np.array_equal compares values; NaN never occurs, checked above too).
    assert np.all(np.isfinite(original))
    diff = np.argwhere(original != copy)
    assert diff.size == 0, f"first difference at step {diff[0][0]}, column {diff[0][1]}"


# --------------------------------------------------------------------------------------------
# The winch limit reached exactly at a communication point
# --------------------------------------------------------------------------------------------

# Regression: this used to stop the winch silently (no Limit event at a step's end).
@pytest.mark.parametrize("rate, limit", [(-3.0, 20.0), (3.0, 80.0)], ids=["min", "max"])
def test_limit_reached_at_a_communication_point_warns(make, rate, limit):
    fmu = make()
    fmu.initialize(parameters={"tether.length": 50.0, "tether.segments": 10,
                               "winch.min_length": 20.0, "winch.max_length": 80.0},
                   inputs={"airship.z": 1000.0})
    for _ in range(15):
        fmu.set(winch__rate=rate)
        fmu.step(1.0)
    (length,) = fmu.get("tether.length")
    stops = [m for s, c, m in fmu.log if s == WARNING and "winch stopped" in m]
    print(f"\nlimit {limit} m reached at a communication point: length {float(length)!r}, "
          f"{len(stops)} warnings")
    assert abs(length - limit) <= 16 * EPS * limit
    assert len(stops) == 1, stops
