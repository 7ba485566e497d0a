"""The five PI/PID controller FMUs in closed loop with HalfCar, co-simulated with fmpy, against the
independent continuous-time references of tests/reference/controllers/ (designs.py,
closed_loop_reference.py). The references never come from the FMUs. The generic checks of a
controller FMU (validation, bad calls, closed-loop analysis) also cover the two H-infinity FMUs;
their syntheses and co-simulated bump are tested against their own reference in test_hinf.py.

Two figures per controller, both in the table of docs/CONTROLLERS.md:
- CONVERGED_STEP: a communication step at which the co-simulation reproduces the continuous
  reference: peaks of x_b, phi, u1, u2 within 1 %, each trace within 1 % of its peak;
- USABLE_STEP: the largest step of GRID at which the loop stays within 5 % of the reference over
  the 10 s run; at the next larger step of GRID it does not.
The sampling error of this master (zero-order hold on both sides, no input interpolation) is
first order in the step, so the figures halve with the step.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from fmpy.validation import validate_fmu

from support.controllers import (ALL_CONTROLLERS, CHECKED_FMUS, CONTROLLERS, CONVERGED_STEP, GRID, HINF_CONTROLLERS,
                                 USABLE_STEP, compare, designs, initialized_values)
from support.cosim import load
from support.fmi import REFERENCE_DIR, assert_bad_call_refused


def hinf_analysis(name: str) -> dict:
    """The closed-loop analysis of the SLICOT design of tests/reference/hinf/ (the keys of designs.json),
    at the FMU's own gamma: gamma_opt of the two bisections differs by 3e-6 relative, which moves the
    lightly damped wheel-hop pole of CentralizedHinf by 2e-4 of its real part.

    The reference's decoupler (DecentralizedHinf) is the 12-state inverse of DESIGNS.md section 2, not
    minimal: A - B M^-1 C A^2 keeps 4 modes at s = 0 that are neither controllable nor observable (the
    FMU's 8-state decoupler drops them). In the closed loop rounding spreads them to |s| ~ 1e-5, so they
    are removed from the order and the poles here; what remains is the FMU's minimal loop."""
    sys.path[:0] = [str(REFERENCE_DIR / "hinf"), str(REFERENCE_DIR)]
    import halfcar_reference as hr
    import hinf_reference as hr_inf
    gamma = initialized_values(name, ["gamma"])["gamma"]
    A, B, E, C = hr.build_matrices(hr.PARAMS)
    fn = hr_inf.centralized_design if name == "CentralizedHinf" else hr_inf.decentralized_design
    ref = fn(A, B, C, gamma=gamma)
    poles = np.linalg.eigvals(hr_inf.plant_loop(A, B, E, C, ref["K"])[0])
    spurious = 0
    if "decoupler" in ref:
        spurious = int(np.sum(np.abs(np.linalg.eigvals(ref["decoupler"][0])) < 1e-6))
        assert spurious == 4, spurious
        poles = poles[np.argsort(np.abs(poles))][spurious:]
        assert np.min(np.abs(poles)) > 1.0
    up = poles[poles.imag >= 0]
    near = up[np.argmin(np.abs(up - 47.9j))]
    return {"controller_order": ref["K"][0].shape[0] - spurious, "max_real_part": float(np.max(poles.real)),
            "pole_nearest_47.9j": [float(near.real), float(near.imag)],
            "damping_pole_nearest_47.9j": float(-near.real / abs(near))}


def close(a: float, b: float, rel: float = 1e-6) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=1e-9)


# ------------------------------------------------------------------------------ the FMUs themselves


@pytest.mark.parametrize("name", CHECKED_FMUS)
def test_controller_fmu_validates(name):
    assert validate_fmu(str(load(name).path)) == []


@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_closed_loop_analysis_read_from_the_fmu_matches_the_python_design(name):
    d = hinf_analysis(name) if name in HINF_CONTROLLERS else designs()[name]
    got = initialized_values(name, ["controller_order", "closed_loop_slowest_pole", "wheel_hop_pole_real",
                                    "wheel_hop_pole_imag", "wheel_hop_damping"])
    assert got["controller_order"] == d["controller_order"]
    assert close(got["wheel_hop_pole_imag"], d["pole_nearest_47.9j"][1])
    assert abs(got["wheel_hop_pole_real"] - d["pole_nearest_47.9j"][0]) <= 1e-6 * abs(d["pole_nearest_47.9j"][1])
    assert abs(got["closed_loop_slowest_pole"] - d["max_real_part"]) <= 1e-6 * max(1e-3, abs(d["max_real_part"]))
    assert abs(got["wheel_hop_damping"] - d["damping_pole_nearest_47.9j"]) <= 1e-6 * max(1e-3, abs(d["damping_pole_nearest_47.9j"]))


def test_centralized_pi_gains_are_the_printed_ones_and_the_method_ones():
    names = [f"K{k}_{i}{j}" for k in "pi" for i in (1, 2) for j in (1, 2)]
    for params, key in (({}, "CentralizedPI"), ({"use_printed_gains": False}, "CentralizedPI_method")):
        got = initialized_values("CentralizedPI", names + ["closed_loop_slowest_pole"], params)
        d = designs()[key]
        for k, matrix in (("p", d["Kp"]), ("i", d["Ki"])):
            for i in (1, 2):
                for j in (1, 2):
                    assert close(got[f"K{k}_{i}{j}"], matrix[i - 1][j - 1]), (key, k, i, j)
        assert close(got["closed_loop_slowest_pole"], d["max_real_part"])


def test_pid_gains_match_the_python_tuning():
    for name in ("DecentralizedPID", "SequentialPID"):
        names = [f"{g}{loop}" for g in "PIDN" for loop in (1, 2)]
        got = initialized_values(name, names)
        for loop, ref in enumerate(designs()[name]["loops"], start=1):
            for g in "PIDN":
                assert close(got[f"{g}{loop}"], ref[g]), (name, g, loop)


def test_state_feedback_outer_gains_place_a_triple_pole():
    d = designs()["DecentralizedPIStateFeedback"]
    got = initialized_values("DecentralizedPIStateFeedback", ["kp", "ki", "kd"])
    assert (got["kp"], got["ki"], got["kd"]) == pytest.approx((d["kp"], d["ki"], d["kd"]), rel=1e-12)


def test_printed_sequential_gains_give_an_unstable_loop_one_switch_away():
    d = designs()["SequentialPID_printed"]
    got = initialized_values("SequentialPID", ["closed_loop_slowest_pole", "wheel_hop_pole_imag", "P1", "P2"],
                             {"use_printed_gains": True})
    assert got["P1"] == 64285555.48 and got["P2"] == -9145780.33
    assert got["closed_loop_slowest_pole"] > 0.0
    assert close(got["closed_loop_slowest_pole"], d["max_real_part"], rel=1e-5)
    assert close(got["wheel_hop_pole_imag"], d["pole_nearest_47.9j"][1])


def test_outputs_are_right_after_setting_inputs_before_the_step():
    """Direct feedthrough: u = Dc e right after the inputs are set (printed Kp of eq. 8)."""
    fmu = load("CentralizedPI")
    s = fmu.slave("feedthrough")
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([fmu.vr["x_b"], fmu.vr["phi"]], [1e-3, -2e-3])
        u1, u2 = s.getReal([fmu.vr["u1"], fmu.vr["u2"]])
        kp = designs()["CentralizedPI"]["Kp"]
        e = (-1e-3, 2e-3)
        assert u1 == pytest.approx(kp[0][0] * e[0] + kp[0][1] * e[1], rel=1e-12)
        assert u2 == pytest.approx(kp[1][0] * e[0] + kp[1][1] * e[1], rel=1e-12)
    finally:
        s.freeInstance()


BAD_CALLS = [
    ("doStep_before_initialization", "instantiated", lambda s, vr: s.doStep(0.0, 1e-3), "not allowed in state"),
    ("getReal_unknown_value_reference", "initialized", lambda s, vr: s.getReal([9999]), "unknown value reference"),
    ("setReal_output_u1", "initialized", lambda s, vr: s.setReal([vr["u1"]], [1.0]), "cannot set"),
    # a measured input: x_b, or v_b for the skyhook, which measures only the body velocities
    ("setReal_input_nan", "initialized", lambda s, vr: s.setReal([vr.get("x_b", vr.get("v_b"))], [math.nan]),
     "not finite"),
    ("setReal_reference_inf", "initialized", lambda s, vr: s.setReal([vr["phi_ref"]], [math.inf]), "not finite"),
    ("doStep_negative_step", "initialized", lambda s, vr: s.doStep(0.0, -1e-3), "step size"),
    ("setReal_plant_mass_negative", "instantiated", lambda s, vr: s.setReal([vr["m_b"]], [-1.0]), "out of range"),
    ("setReal_parameter_after_initialization", "initialized",
     lambda s, vr: s.setReal([vr["k_tf"]], [1e5]), "not allowed"),
    ("getInteger_on_real", "initialized", lambda s, vr: s.getInteger([vr["u1"]]), "not of type"),
]


@pytest.mark.parametrize("name", CHECKED_FMUS)
@pytest.mark.parametrize("state,call,expected", [c[1:] for c in BAD_CALLS], ids=[c[0] for c in BAD_CALLS])
def test_bad_call_to_a_controller_is_refused(name, state, call, expected):
    fmu = load(name)
    categories = {c.name for c in fmu.md.logCategories}
    assert_bad_call_refused(fmu.unzipdir, fmu.md, fmu.vr, categories, state, call, expected, probe="u1")


# ------------------------------------------------------------------------------ closed loops


def by_cost(steps: dict) -> list:
    """The controllers, those whose step is below 1e-4 s (a million steps or more over the 10 s bump in this
    Python master) marked slow."""
    return [pytest.param(n, marks=pytest.mark.slow) if steps[n] < 1e-4 else n for n in CONTROLLERS]


@pytest.mark.parametrize("name", by_cost(CONVERGED_STEP))
def test_closed_loop_converges_to_the_continuous_reference(name):
    h = CONVERGED_STEP[name]
    dev, ok, report = compare(name, h, 0.01)
    assert ok, report
    if name == "DecentralizedPIStateFeedback":
        # What sampling leaves of the road in x_b and phi (zero in continuous time).
        residual_x_b = np.max(np.abs(dev["data"]["x_b"]))
        residual_phi = np.max(np.abs(dev["data"]["phi"]))
        print(f"state feedback at h = {h:g}: residual peak |x_b| = {residual_x_b:.3e} m, |phi| = {residual_phi:.3e} rad")
        assert residual_x_b < 1e-6 and residual_phi < 1e-6


@pytest.mark.parametrize("name", by_cost(USABLE_STEP))
def test_largest_usable_communication_step(name):
    h = USABLE_STEP[name]
    _, ok, report = compare(name, h, 0.05)
    assert ok, report
    larger = GRID[GRID.index(h) + 1]
    _, ok_larger, report_larger = compare(name, larger, 0.05)
    assert not ok_larger, report_larger
