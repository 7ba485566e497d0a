"""The three baseline controller FMUs (docs/DESIGNS.md sections 8-10) against the independent
reference of tests/reference/baselines/ (baselines_reference.py: scipy's Riccati solver, its own
UKF checked against a Kalman filter, exact propagation of the plant). The references never come
from the FMUs. Validation and the bad-call checks of every controller are in test_controllers.py.

Steps (co-simulation with the sequential master of cosim.py, zero-order hold both ways):
- LQR and Skyhook are static feedbacks of continuous-time signals: the sampling error is first order
  in the step; CONVERGED_STEP (1 % of the peak, traces and peaks of x_b, phi, u1, u2) and
  USABLE_STEP (5 %, not at the next step of the grid) as in test_controllers.py.
- UKF_STC is a sampled-data controller (T = 1e-3 s): at every step that divides T the co-simulation
  is the reference's sampled-data loop itself, to rounding (asserted to 1e-6 of the peak); at a step
  that does not divide T the loop is another one.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model

from support.controllers import GRID, initialized_values
from support.cosim import closed_loop, load
from support.fmi import CALLBACKS, REFERENCE_DIR, controller_reference, unique_name
from support.model_exchange import closed_loop_model_exchange, peak_error

REFERENCE = json.loads((REFERENCE_DIR / "baselines" / "baselines.json").read_text())
STATIC = ["LQR", "Skyhook"]
SIGNALS = ("x_b", "phi", "u1", "u2")
STATES = ["x_f", "v_f", "x_r", "v_r", "phi", "phi_dot", "x_b", "v_b"]

CONVERGED_STEP = {"LQR": 2e-4, "Skyhook": 2e-3}
USABLE_STEP = {"LQR": 1e-3, "Skyhook": 1e-2}


def deviation(name: str, h: float, interpolate: bool = False) -> dict:
    """Per signal (max trace error, peak error) relative to the reference peak over 10 s."""
    every = max(1, int(round(1e-3 / h)))
    time, data = closed_loop(name, h, every=every, interpolate=interpolate)
    ref = controller_reference(name)
    out = {"diverged": data["diverged"]}
    if data["diverged"]:
        return out
    for s in SIGNALS:
        y = np.interp(ref["time"], time, data[s])
        peak = np.max(np.abs(ref[s]))
        out[s] = (float(np.max(np.abs(y - ref[s])) / peak), float(np.max(np.abs(y)) / peak - 1.0))
    return out


def within(dev: dict, tolerance: float) -> bool:
    return not dev["diverged"] and all(abs(dev[s][0]) <= tolerance and abs(dev[s][1]) <= tolerance for s in SIGNALS)


def describe(name: str, h: float, dev: dict) -> str:
    if dev["diverged"]:
        return f"{name} at h = {h:g}: diverged"
    return f"{name} at h = {h:g}: " + ", ".join(f"{s} trace {dev[s][0]:.2e} peak {dev[s][1]:+.2e}" for s in SIGNALS)


# ------------------------------------------------------------------------------ designs


def test_lqr_gain_matches_the_independent_riccati_solution():
    names = [f"K{i}_{s}" for i in (1, 2) for s in STATES]
    got = initialized_values("LQR", names + ["lqr_riccati_residual"])
    k = np.array(REFERENCE["LQR"]["K"])
    worst = 0.0
    for i in (1, 2):
        for j, s in enumerate(STATES):
            ref = k[i - 1, j]
            worst = max(worst, abs(got[f"K{i}_{s}"] - ref) / abs(ref))
    print(f"LQR gain: largest relative difference to scipy's solve_continuous_are {worst:.2e}")
    assert worst <= 1e-8
    assert 0.0 <= got["lqr_riccati_residual"] <= 1e-9


@pytest.mark.parametrize("name", STATIC)
def test_static_gains_and_feedforward_match_the_reference(name):
    ref = REFERENCE[name]
    names = ["N_11", "N_12", "N_21", "N_22"] + (["c_sky_front", "c_sky_rear"] if name == "Skyhook" else [])
    got = initialized_values(name, names)
    n = np.array(ref["feedforward"])
    for i in (1, 2):
        for j in (1, 2):
            assert math.isclose(got[f"N_{i}{j}"], n[i - 1, j - 1], rel_tol=1e-8), (i, j)
    if name == "Skyhook":
        assert math.isclose(got["c_sky_front"], ref["c_sky_front"], rel_tol=1e-12)
        assert math.isclose(got["c_sky_rear"], ref["c_sky_rear"], rel_tol=1e-12)
        # velocity feedback only: the feedforward is G(0)^-1
        assert np.allclose(n, np.array(ref["G0_inverse"]), rtol=1e-9, atol=0.0)


@pytest.mark.parametrize("name", STATIC)
def test_closed_loop_analysis_matches_the_reference(name):
    ref = REFERENCE[name]
    got = initialized_values(name, ["controller_order", "closed_loop_slowest_pole", "wheel_hop_pole_real",
                                    "wheel_hop_pole_imag", "wheel_hop_damping"])
    assert got["controller_order"] == ref["controller_order"] == 0
    assert math.isclose(got["closed_loop_slowest_pole"], ref["max_real_part"], rel_tol=1e-8)
    assert math.isclose(got["wheel_hop_pole_real"], ref["pole_nearest_47.9j"][0], rel_tol=1e-8)
    assert math.isclose(got["wheel_hop_pole_imag"], ref["pole_nearest_47.9j"][1], rel_tol=1e-8)
    assert math.isclose(got["wheel_hop_damping"], ref["damping_pole_nearest_47.9j"], rel_tol=1e-8)
    assert got["closed_loop_slowest_pole"] < 0.0


def test_super_twisting_gains_and_sliding_motion_match_the_reference():
    ref = REFERENCE["UKF_STC"]
    got = initialized_values("UKF_STC", ["k1_x_b", "k2_x_b", "k1_phi", "k2_phi", "controller_order",
                                         "sliding_slowest_pole", "wheel_hop_pole_real", "wheel_hop_pole_imag",
                                         "wheel_hop_damping", "L_x_b", "L_phi"])
    for i, channel in enumerate(("x_b", "phi")):
        assert math.isclose(got[f"k1_{channel}"], ref["k1"][i], rel_tol=1e-12)
        assert math.isclose(got[f"k2_{channel}"], ref["k2"][i], rel_tol=1e-12)
        # the default bound covers the perturbation rate the reference's loop measures over the bump
        assert ref["max_rho_rate"][i] < got[f"L_{channel}"], (channel, ref["max_rho_rate"][i])
    assert got["controller_order"] == ref["controller_order"]
    assert math.isclose(got["wheel_hop_pole_imag"], ref["sliding_pole_nearest_47.9j"][1], rel_tol=1e-8)
    assert abs(got["wheel_hop_pole_real"]) < 1e-8 and abs(got["wheel_hop_damping"]) < 1e-9
    assert abs(got["sliding_slowest_pole"] - ref["sliding_slowest_pole"]) < 1e-8


# ------------------------------------------------------------------------------ closed loops


@pytest.mark.parametrize("name", STATIC)
def test_static_loop_converges_to_the_continuous_reference(name):
    h = CONVERGED_STEP[name]
    dev = deviation(name, h)
    print(describe(name, h, dev))
    assert within(dev, 0.01), describe(name, h, dev)


@pytest.mark.parametrize("name", STATIC)
def test_largest_usable_step_of_the_static_loops(name):
    h = USABLE_STEP[name]
    dev = deviation(name, h)
    print(describe(name, h, dev))
    assert within(dev, 0.05), describe(name, h, dev)
    at = GRID.index(h)
    larger = GRID[at + 1] if at + 1 < len(GRID) else 2 * h
    dev_larger = deviation(name, larger)
    print(describe(name, larger, dev_larger))
    assert not within(dev_larger, 0.05)


def test_default_steps_of_the_static_loops_are_converged_ones():
    for name in STATIC:
        assert float(load(name).md.defaultExperiment.stepSize) <= CONVERGED_STEP[name]


@pytest.mark.parametrize("h", [1e-3, 2.5e-4, 1e-5])
def test_ukf_stc_cosimulation_at_a_divisor_of_its_sample_time_is_the_sampled_data_loop(h):
    dev = deviation("UKF_STC", h)
    print(describe("UKF_STC", h, dev))
    assert within(dev, 1e-6), describe("UKF_STC", h, dev)


def test_ukf_stc_at_a_step_that_does_not_divide_its_sample_time_is_another_loop():
    # 3e-4 s: the samples at k T fall inside steps, on measurements up to 2e-4 s old, and their
    # forces reach the plant up to 2e-4 s late: x_b is an order of magnitude off the design's
    dev = deviation("UKF_STC", 3e-4)
    print(describe("UKF_STC", 3e-4, dev))
    assert dev["diverged"] or dev["x_b"][1] > 1.0


def test_ukf_stc_default_step_is_its_sample_time():
    md = load("UKF_STC").md
    sample_time = next(float(v.start) for v in md.modelVariables if v.name == "sample_time")
    assert float(md.defaultExperiment.stepSize) == sample_time


# ------------------------------------------------------------------------------ Model Exchange


@pytest.mark.parametrize("name", STATIC)
def test_static_loop_in_model_exchange_matches_the_continuous_reference(name):
    assert load(name).md.modelExchange is not None
    time, data = closed_loop_model_exchange(name)
    ref = controller_reference(name)
    for s in SIGNALS:
        error = peak_error(time, data[s], ref["time"], ref[s])
        print(f"{name} ME {s}: max error {error:.2e} of peak")
        assert error < 1e-3, (s, error)


def test_ukf_stc_offers_no_model_exchange_and_refuses_it():
    fmu = load("UKF_STC")
    assert fmu.md.modelExchange is None and fmu.md.coSimulation is not None
    model = FMU2Model(guid=fmu.md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier="UKF_STC",
                      instanceName=unique_name("me_UKF_STC"))
    with pytest.raises(Exception):
        model.instantiate(callbacks=CALLBACKS)
    model.freeLibrary()


# ------------------------------------------------------------------------------ FMU state


def test_ukf_stc_serialized_state_continues_identically():
    """The filter, the integrators and the sample clock travel in the serialized FMU state."""
    fmu = load("UKF_STC")
    vr = fmu.vr
    inputs = [vr[n] for n in ("x_b", "phi", "suspension_deflection_front", "suspension_deflection_rear")]

    def drive(s, k0, k1):
        out = []
        for k in range(k0, k1):
            t = k * 5e-4
            s.setReal(inputs, [1e-3 * math.sin(7 * t), 5e-4 * math.cos(5 * t), 2e-3 * math.sin(11 * t), 0.0])
            out.append(s.getReal([vr["u1"], vr["u2"]]))
            s.doStep(t, 5e-4)
        return out

    a, b = fmu.slave("serialize_a"), fmu.slave("serialize_b")
    try:
        for s in (a, b):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
        drive(a, 0, 23)
        blob = a.serializeFMUstate(a.getFMUstate())
        reference = drive(a, 23, 60)
        b.setFMUstate(b.deSerializeFMUstate(blob))
        assert drive(b, 23, 60) == reference
        assert any(abs(u[0]) > 1.0 for u in reference)
    finally:
        for s in (a, b):
            s.freeInstance()
