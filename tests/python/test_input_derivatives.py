"""Co-simulation with input interpolation: canInterpolateInputs, fmi2SetRealInputDerivatives and
fmi2GetRealOutputDerivatives.

With first derivatives passed along every connection (tests/python/support/cosim.py, interpolate=True)
each FMU sees its inputs as ramps over the step, integrated exactly; the sampling error of the
loop becomes second order in the step, and the closed loops stay within 5 % of the continuous
references at much larger communication steps than with held inputs (USABLE_STEP of
test_controllers.py). USABLE_STEP_WITH_DERIVATIVES is in the table of docs/CONTROLLERS.md.
"""

from __future__ import annotations

import math

import pytest

from fmpy.fmi1 import FMICallException

from support.controllers import CONTROLLERS, USABLE_STEP, compared_signals, describe, deviations, within
from support.cosim import load

USABLE_STEP_WITH_DERIVATIVES = {
    "CentralizedPI": 1e-2,
    "DecentralizedPIInverse": 1e-3,
    "DecentralizedPIStateFeedback": 1e-3,
    "DecentralizedPID": 1e-3,
    "SequentialPID": 5e-4,
}
GRID_WITH_DERIVATIVES = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2]


@pytest.mark.parametrize("name", CONTROLLERS)
def test_derivatives_make_the_usable_step_visibly_larger(name):
    h = USABLE_STEP_WITH_DERIVATIVES[name]
    signals = compared_signals(name)
    with_derivatives = deviations(name, h, interpolate=True)
    print("with derivatives: " + describe(name, h, with_derivatives))
    assert within(with_derivatives, 0.05, signals), describe(name, h, with_derivatives)
    larger = GRID_WITH_DERIVATIVES[GRID_WITH_DERIVATIVES.index(h) + 1]
    beyond = deviations(name, larger, interpolate=True)
    print("with derivatives: " + describe(name, larger, beyond))
    assert not within(beyond, 0.05, signals)
    # At that step, holding the inputs instead is out of the 5 % band (or unstable).
    held = deviations(name, h, interpolate=False)
    print("held inputs:      " + describe(name, h, held))
    assert not within(held, 0.05, signals)
    assert h >= 2 * USABLE_STEP[name]


def slave(model_identifier: str, params: dict | None = None):
    fmu = load(model_identifier)
    s = fmu.slave("derivatives")
    s.setupExperiment(startTime=0.0)
    for key, value in (params or {}).items():
        s.setReal([fmu.vr[key]], [value])
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s, fmu.vr


def test_a_ramp_is_integrated_exactly_whatever_the_step():
    """u1 ramps at 2000 N/s from 0: one step of 0.5 s equals 5000 steps of 1e-4 s (the FMU carries
    the ramp on between steps), to rounding, though the bump lies inside the long step."""
    results = []
    for h, n in ((0.5, 1), (1e-4, 5000)):
        s, vr = slave("HalfCar", {"bump_time": 0.2})
        try:
            s.setReal([vr["u1"]], [0.0])
            s.setRealInputDerivatives([vr["u1"]], [1], [2000.0])
            for k in range(n):
                s.doStep(k * h, h)
            results.append(s.getReal([vr["x_b"], vr["phi"], vr["x_f"], vr["u1"]]))
        finally:
            s.freeInstance()
    (x_b1, phi1, x_f1, u1_1), (x_b2, phi2, x_f2, u1_2) = results
    assert u1_1 == pytest.approx(1000.0, rel=1e-12) and u1_2 == pytest.approx(1000.0, rel=1e-9)
    for a, b in ((x_b1, x_b2), (phi1, phi2), (x_f1, x_f2)):
        assert a == pytest.approx(b, rel=1e-9), (a, b)
    assert abs(x_b1) > 1e-3


def test_output_derivatives_are_the_rates_of_the_outputs():
    s, vr = slave("HalfCar")
    try:
        s.setReal([vr["u1"], vr["u2"]], [800.0, -300.0])
        for k in range(3100):
            s.doStep(k * 1e-3, 1e-3)   # onto the bump
        names = ["x_b", "phi", "suspension_deflection_front", "tyre_deflection_front", "road_height_front"]
        d = dict(zip(names, s.getRealOutputDerivatives([vr[n] for n in names], [1] * len(names))))
        v = dict(zip(["v_b", "phi_dot", "v_f", "b1"], s.getReal([vr[n] for n in ["v_b", "phi_dot", "v_f", "b1"]])))
        assert d["x_b"] == v["v_b"] and d["phi"] == v["phi_dot"]
        assert d["suspension_deflection_front"] == pytest.approx(v["v_b"] - v["b1"] * v["phi_dot"] - v["v_f"], rel=1e-12)
        # at t = 3.1 s the rear wheel is on the bump, the front is past it
        assert d["road_height_front"] == 0.0
        assert d["tyre_deflection_front"] == pytest.approx(v["v_f"], rel=1e-12)
    finally:
        s.freeInstance()


@pytest.mark.parametrize("call,expected", [
    (lambda s, vr: s.setRealInputDerivatives([vr["x_b"]], [1], [1.0]), "not a continuous real input"),
    (lambda s, vr: s.setRealInputDerivatives([vr["u1"]], [2], [1.0]), "only first-order"),
    (lambda s, vr: s.setRealInputDerivatives([vr["u1"]], [1], [math.nan]), "not finite"),
    (lambda s, vr: s.getRealOutputDerivatives([vr["x_b"]], [2]), "maxoutputderivativeorder is 1"),
    (lambda s, vr: s.getRealOutputDerivatives([vr["u1"]], [1]), "not an output"),
])
def test_bad_derivative_calls_are_refused(call, expected):
    from support.fmi import LOG
    s, vr = slave("HalfCar")
    try:
        mark = LOG.mark()
        with pytest.raises(FMICallException):
            call(s, vr)
        assert any(expected in r.message.lower() for r in LOG.since(mark)), [str(r) for r in LOG.since(mark)]
        s.doStep(0.0, 1e-3)
    finally:
        s.freeInstance()
