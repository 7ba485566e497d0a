"""HalfCar FMU (FMI 2.0 co-simulation) against fmpy and the independent reference in
tests/reference/.

Every test drives the packaged fmu/HalfCar.fmu; the expected numbers come from the reference
CSVs (an exact matrix-exponential solution of the linear plant). The C-ABI contract (state
machine, refused calls and their messages, FMU states, reset, independent instances) is asserted
in Rust, tests/abi.rs; here fmpy drives the FMU as an importer does."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from support.fmi import free, initialize, max_error_vs_reference, new_slave, read_reference, run

REL_TOL_REFERENCE = 0.005   # 0.5 % of the peak
REL_TOL_STEP_SIZE = 0.001   # 0.1 % of the peak


# --------------------------------------------------------------------------------------------
# The packaged FMU and its interface
# --------------------------------------------------------------------------------------------


def test_validate_fmu_reports_no_problem(fmu_path):
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "\n".join(problems)


def test_declared_start_values_read_back_through_the_c_abi(unzipdir, md):
    """Every parameter and input reads back, before initialization, as the start value its
    modelDescription declares; every state has its der(x), declared after all other variables."""
    states = [v for v in md.modelVariables if v.derivative is not None]
    assert len(states) == 10  # the plant's 8 and the actuator lag's 2
    first_derivative = min(v.valueReference for v in states)
    assert all(v.valueReference < first_derivative for v in md.modelVariables if v.derivative is None)
    for der in states:
        assert der.name == f"der({der.derivative.name})", der.name
    s = new_slave(unzipdir, md)
    s.instantiate()
    s.enterInitializationMode()
    try:
        for v in md.modelVariables:
            if v.causality not in ("parameter", "input"):
                continue
            if v.type == "Real":
                assert s.getReal([v.valueReference])[0] == float(v.start), v.name
            elif v.type == "Boolean":
                assert bool(s.getBoolean([v.valueReference])[0]) == (str(v.start).lower() in ("true", "1")), v.name
    finally:
        free(s)


# --------------------------------------------------------------------------------------------
# Against the reference solution
# --------------------------------------------------------------------------------------------


def _check_against_reference(t, values: dict, ref_name: str, what: str):
    ref = read_reference(ref_name)
    lines = []
    failures = []
    for col in ("x_b", "phi"):
        err, peak, t_err = max_error_vs_reference(t, values[col], ref["time"], ref[col])
        assert peak > 0, f"{ref_name}: reference {col} is identically 0"
        lines.append(f"{what} {col}: max error {err:.3e} = {err / peak:.3%} of peak {peak:.4e} "
                     f"(at t = {t_err:.3f} s)")
        if not err <= REL_TOL_REFERENCE * peak:
            failures.append(lines[-1])
    print("\n".join(lines))
    assert not failures, "\n".join(failures)


def test_simulate_fmu_open_loop_bump_matches_reference(fmu_path):
    res = simulate_fmu(str(fmu_path), stop_time=10.0, output_interval=1e-3, output=["x_b", "phi"])
    assert len(res) == 10001, len(res)
    _check_against_reference(res["time"], {c: res[c] for c in ("x_b", "phi")},
                             "open_loop_bump.csv", "open-loop bump")


def _step_response(unzipdir, md, vr, input_name):
    s = new_slave(unzipdir, md)
    try:
        initialize(s, vr, {"bump_height": 0.0}, stop=10.0)
        # u = 1000 N from exactly t = 1 s: set before the step that starts at k * 1e-3 = 1.
        t, y = run(s, vr, 0.0, 10.0, 1e-3,
                   inputs=lambda k, _t: {input_name: 1000.0 if k >= 1000 else 0.0})
    finally:
        free(s)
    return t, {"x_b": y[:, 0], "phi": y[:, 1]}


@pytest.mark.parametrize("input_name", ["u1", "u2"])
def test_step_in_actuator_force_matches_reference(unzipdir, md, vr, input_name):
    t, values = _step_response(unzipdir, md, vr, input_name)
    assert np.all(values["x_b"][t < 1.0 + 1e-9] == 0.0), "response before the step at t = 1 s"
    # u set before the step [1, 1.001] acts within that step (no extra delay of one step)
    assert values["x_b"][np.argmin(np.abs(t - 1.001))] != 0.0
    _check_against_reference(t, values, f"step_{input_name}.csv", f"step {input_name}")


# --------------------------------------------------------------------------------------------
# Communication step independence
# --------------------------------------------------------------------------------------------


def test_result_independent_of_communication_step(unzipdir, md, vr):
    traces = {}
    for h, every in ((1e-2, 1), (1e-4, 100)):
        s = new_slave(unzipdir, md)
        try:
            initialize(s, vr, stop=5.0)
            traces[h] = run(s, vr, 0.0, 5.0, h, every=every)   # samples every 0.01 s
        finally:
            free(s)
    (t1, y1), (t2, y2) = traces[1e-2], traces[1e-4]
    assert len(t1) == len(t2) == 501
    np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-9)
    failures = []
    for j, col in enumerate(("x_b", "phi")):
        peak = float(np.max(np.abs(y2[:, j])))
        err = float(np.max(np.abs(y1[:, j] - y2[:, j])))
        print(f"h = 0.01 vs 1e-4, {col}: max difference {err:.3e} = {err / peak:.4%} of peak {peak:.4e}")
        if not err <= REL_TOL_STEP_SIZE * peak:
            failures.append(f"{col}: {err:.3e} > {REL_TOL_STEP_SIZE} * {peak:.4e}")
    assert not failures, failures


# --------------------------------------------------------------------------------------------
# Repeatability through fmpy (the C-ABI contract itself, FMU states, reset, independent instances
# and refused calls, is asserted in tests/abi.rs)
# --------------------------------------------------------------------------------------------


def test_simulate_fmu_twice_on_same_unzipdir_is_identical(unzipdir):
    r1 = simulate_fmu(unzipdir, stop_time=5.0, output_interval=1e-3)
    r2 = simulate_fmu(unzipdir, stop_time=5.0, output_interval=1e-3)
    assert r1.dtype.names == r2.dtype.names and len(r1.dtype.names) > 10
    for name in r1.dtype.names:
        assert np.array_equal(r1[name], r2[name]), name
    assert np.max(np.abs(r1["x_b"])) > 1e-3


# --------------------------------------------------------------------------------------------
# Parameters and inputs are really used
# --------------------------------------------------------------------------------------------


def _reference_module():
    import importlib.util

    from support.fmi import REFERENCE_DIR

    spec = importlib.util.spec_from_file_location("halfcar_reference",
                                                  REFERENCE_DIR / "halfcar_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_changed_parameters_and_all_inputs_match_reference_plant(unzipdir, md, vr):
    """Every physical parameter changed (by 5 ... 65 %), the four inputs held at constant values
    from t = 0: the FMU's states follow the reference's A, B, E (build_matrices of
    tests/reference/halfcar_reference.py) propagated exactly with a zero-order hold."""
    import scipy.linalg

    ref = _reference_module()
    names = list(ref.PARAMS)
    assert len(names) == 13
    params = {n: ref.PARAMS[n] * (1.05 + 0.05 * i) for i, n in enumerate(names)}
    A, B, E, _ = ref.build_matrices(params)
    w = np.array([1000.0, -500.0, 0.01, -0.005])           # u1, u2, road_front, road_rear
    G = np.hstack([B, E]) @ w
    h, t_end = 1e-3, 4.0
    M = np.zeros((9, 9))
    M[:8, :8] = A * h
    M[:8, 8] = G * h
    P = scipy.linalg.expm(M)
    n = int(round(t_end / h))
    X = np.zeros((n + 1, 8))
    for k in range(n):
        X[k + 1] = P[:8, :8] @ X[k] + P[:8, 8]

    states = ref.STATE_NAMES
    s = new_slave(unzipdir, md)
    try:
        initialize(s, vr, dict(params, bump_height=0.0))
        inputs = dict(zip(("u1", "u2", "road_front", "road_rear"), w))
        s.setReal([vr[k] for k in inputs], list(inputs.values()))
        t, Y = run(s, vr, 0.0, t_end, h, outputs=states)
    finally:
        free(s)
    failures = []
    for j, name in enumerate(states):
        peak = float(np.max(np.abs(X[:, j])))
        err = float(np.max(np.abs(Y[:, j] - X[:, j])))
        print(f"{name}: max error {err:.3e} = {err / peak:.2e} of peak {peak:.4e}")
        if not err <= REL_TOL_REFERENCE * peak:
            failures.append(name)
    assert not failures, failures


@pytest.mark.parametrize("rear_delay", [True, False])
def test_bump_parameters_shape_the_road_profile(unzipdir, md, vr, rear_delay):
    H, L, v, t0 = -0.05, 1.0, 10.0, 2.0
    b1, b2 = 1.271, 1.71299
    s = new_slave(unzipdir, md)
    try:
        initialize(s, vr, {"bump_height": H, "bump_length": L, "speed": v, "bump_time": t0,
                           "rear_delay_enabled": rear_delay})
        t, y = run(s, vr, 0.0, 3.0, 1e-3, outputs=("road_height_front", "road_height_rear",
                                                    "tyre_deflection_front", "x_f"))
    finally:
        free(s)

    def bump(tt, start):
        on = (tt >= start) & (tt <= start + L / v)
        return np.where(on, 0.5 * H * (1.0 - np.cos(2.0 * np.pi * v * (tt - start) / L)), 0.0)

    tau = (b1 + b2) / v if rear_delay else 0.0
    np.testing.assert_allclose(y[:, 0], bump(t, t0), rtol=0, atol=1e-9)
    np.testing.assert_allclose(y[:, 1], bump(t, t0 + tau), rtol=0, atol=1e-9)
    np.testing.assert_allclose(y[:, 2], y[:, 3] - y[:, 0], rtol=0, atol=1e-12)
    assert np.min(y[:, 0]) == pytest.approx(H, abs=1e-6)
