"""The honest HalfCar (unilateral tyres, travel limits) through fmpy, against the independent
reference of tests/reference/vehicle/ (exact piecewise matrix exponential, cross-checked with
solve_ivp): the open loop at 30 km/h over the paper's bump, in which the front wheel hits its bump
stop and the rear tyre leaves the road.

- Co-simulation: within 1e-6 of the peak in x_b, phi, x_f; every switch (the FMU logs them under
  logEvents) within 1e-6 s of the reference; the same answer at 10 ms and 0.1 ms steps.
- Model Exchange with fmpy's CVode (rtol 1e-8): within 1e-4 of the peak, with the events found.
- fmpy validate stays clean; FMU states (get/set and serialized) keep the contact mode.
"""

from __future__ import annotations

import ctypes
import json
import re

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from support.cosim import load
from support.fmi import CALLBACKS, LOG, REFERENCE_DIR, free, initialize, new_slave, unique_name

HONEST = {"speed": 30 / 3.6, "unilateral_tyres": True, "travel_limits": True}
T_END = 8.0
SIGNALS = ("x_b", "phi", "x_f", "contact_rear", "tyre_force_rear")


def reference():
    data = np.genfromtxt(REFERENCE_DIR / "vehicle" / "open_loop_30kmh.csv", delimiter=",", names=True)
    events = json.loads((REFERENCE_DIR / "vehicle" / "events.json").read_text())
    return data, events["scenarios"]["open_loop_30kmh"]["events"]


def honest_slave(logging: bool = False):
    fmu = load("HalfCar")
    slave = new_slave(fmu.unzipdir, fmu.md, name=unique_name("honest"), logging_on=logging)
    initialize(slave, fmu.vr, HONEST, stop=None)
    if logging:
        slave.setDebugLogging(True, ["logEvents"])
    return slave, fmu.vr


def co_simulate(slave, vr, h, t_end=T_END):
    refs = [vr[s] for s in SIGNALS]
    n = int(round(t_end / h))
    rows = [slave.getReal(refs)]
    for k in range(n):
        slave.doStep(k * h, h)
        rows.append(slave.getReal(refs))
    return np.arange(n + 1) * h, np.array(rows)


SWITCH = re.compile(r"t = ([0-9.eE+-]+) s: (\w+) ")


def test_co_simulation_matches_the_reference_and_logs_every_switch():
    ref, ref_events = reference()
    slave, vr = honest_slave(logging=True)
    mark = LOG.mark()
    try:
        t, data = co_simulate(slave, vr, 1e-3)
    finally:
        free(slave)
    for i, name in enumerate(("x_b", "phi", "x_f")):
        error = np.max(np.abs(data[:, i] - ref[name])) / np.max(np.abs(ref[name]))
        print(f"CS 1 ms {name}: {error:.2e} of peak")
        assert error < 1e-6
    assert np.array_equal(data[:, 3], ref["contact_rear"])
    switches = [(float(m.group(1)), m.group(2)) for r in LOG.since(mark) if r.category == "logEvents"
                for m in SWITCH.finditer(r.message)]
    assert [s for _, s in switches] == [e["surface"] for e in ref_events]
    for (time, surface), e in zip(switches, ref_events):
        print(f"{surface}: {time:.12f} s, reference {e['time']:.12f} s")
        assert abs(time - e["time"]) < 1e-6
    # the rear tyre lifts off for 46 ms and carries nothing meanwhile
    airborne = data[:, 3] == 0.0
    assert 0.044 < airborne.sum() * 1e-3 < 0.048 and np.all(data[airborne, 4] == 0.0)


def test_the_co_simulation_answer_does_not_depend_on_the_step():
    runs = {}
    for h in (1e-2, 1e-4):
        slave, vr = honest_slave()
        try:
            runs[h] = co_simulate(slave, vr, h)
        finally:
            free(slave)
    (t_coarse, coarse), (t_fine, fine) = runs[1e-2], runs[1e-4]
    fine_at_coarse = fine[::100]
    assert np.allclose(t_fine[::100], t_coarse)
    assert np.any(coarse[:, 3] == 0.0), "the rear tyre lifts off within the run"
    for i, name in enumerate(("x_b", "phi", "x_f")):
        peak = np.max(np.abs(fine[:, i]))
        error = np.max(np.abs(coarse[:, i] - fine_at_coarse[:, i])) / peak
        print(f"10 ms vs 0.1 ms {name}: {error:.2e} of peak")
        assert error < 1e-9
    assert abs(np.max(np.abs(coarse[:, 0])) - np.max(np.abs(fine_at_coarse[:, 0]))) < 1e-9 * np.max(np.abs(fine[:, 0]))


def test_model_exchange_with_cvode_finds_the_events():
    ref, ref_events = reference()
    result = simulate_fmu(str(load("HalfCar").path), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-8, stop_time=T_END, output_interval=1e-3,
                          start_values=HONEST, output=["x_b", "phi", "x_f", "contact_rear", "bump_stop_force_front"])
    for name in ("x_b", "phi", "x_f"):
        y = np.interp(ref["time"], result["time"], result[name])
        error = np.max(np.abs(y - ref[name])) / np.max(np.abs(ref[name]))
        print(f"ME CVode rtol 1e-8 {name}: {error:.2e} of peak")
        assert error < 1e-4
    # fmpy records every event point twice (before and after it): the rear tyre's lift-off and
    # touch-down are among them, at the reference's times
    t, contact = result["time"], result["contact_rear"]
    changes = t[1:][np.diff(contact) != 0]
    expected = [e["time"] for e in ref_events if e["surface"] == "tyre_rear"]
    assert len(changes) == 2, changes
    for found, e in zip(changes, expected):
        print(f"ME event {found:.9f} s, reference {e:.9f} s")
        assert abs(found - e) < 1e-6
    stop = t[1:][np.diff(result["bump_stop_force_front"] != 0) != 0]
    assert len(stop) == 2 and abs(stop[0] - ref_events[0]["time"]) < 1e-6


def test_fmpy_validate_stays_clean():
    assert validate_fmu(str(load("HalfCar").path)) == []


def test_fmu_states_keep_the_contact_mode():
    slave, vr = honest_slave()
    refs = [vr[s] for s in SIGNALS]
    try:
        h = 1e-3
        for k in range(3430):
            slave.doStep(k * h, h)
        t = 3430 * h
        assert slave.getReal([vr["contact_rear"]]) == [0.0], "airborne at 3.43 s"
        state = slave.getFMUstate()
        blob = slave.serializeFMUstate(state)

        def continuation():
            return [slave.doStep(t + i * h, h) or slave.getReal(refs) for i in range(40)]

        first = continuation()
        assert any(row[3] == 1.0 for row in first), "the touch-down is inside the continuation"
        slave.setFMUstate(state)
        assert continuation() == first
        restored = slave.deSerializeFMUstate(blob)
        slave.setFMUstate(restored)
        assert slave.getReal([vr["contact_rear"], vr["tyre_force_rear"]]) == [0.0, 0.0]
        assert np.allclose(continuation(), first, rtol=1e-12, atol=1e-15)
        slave.freeFMUstate(state)
        slave.freeFMUstate(restored)
    finally:
        free(slave)


def test_a_serialized_model_exchange_state_keeps_the_held_mode():
    fmu = load("HalfCar")
    vr = fmu.vr

    def airborne(update):
        m = FMU2Model(guid=fmu.md.guid, unzipDirectory=fmu.unzipdir,
                      modelIdentifier=fmu.md.modelExchange.modelIdentifier, instanceName=unique_name("me"))
        m.instantiate(callbacks=CALLBACKS)
        m.setupExperiment(startTime=0.0)
        m.setBoolean([vr["unilateral_tyres"], vr["travel_limits"]], [True, True])
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.newDiscreteStates()
        m.enterContinuousTimeMode()
        m.setTime(1.0)
        x = np.zeros(10)
        x[2] = 0.1   # rear wheel 0.1 m up: beyond the 44.4 mm static compression
        m.setContinuousStates((ctypes.c_double * 10)(*x), 10)
        if update:
            m.enterEventMode()
            m.newDiscreteStates()
            m.enterContinuousTimeMode()
        return m

    def derivatives(m):
        dx = (ctypes.c_double * 10)()
        m.getDerivatives(dx, 10)
        return list(dx)

    held, switched = airborne(False), airborne(True)
    try:
        assert switched.getReal([vr["contact_rear"]]) == [0.0]
        d_air = derivatives(switched)
        assert abs(derivatives(held)[3] - d_air[3]) > 100.0
        blob = switched.serializeFMUstate(switched.getFMUstate())
        switched.setContinuousStates((ctypes.c_double * 10)(), 10)
        switched.enterEventMode()
        switched.newDiscreteStates()
        switched.enterContinuousTimeMode()
        assert derivatives(switched) != d_air
        switched.setFMUstate(switched.deSerializeFMUstate(blob))
        assert derivatives(switched) == d_air
    finally:
        for m in (held, switched):
            m.terminate()
            m.freeInstance()
