"""HalfCar FMU (FMI 2.0 co-simulation) against fmpy and the independent reference in
tests/reference/.

Every test drives the packaged fmu/HalfCar.fmu; the expected numbers come from the reference
CSVs (an exact matrix-exponential solution of the linear plant) or from the FMU's own contract
(bit-identical reruns, linearity, error statuses and log messages)."""

from __future__ import annotations

import ctypes
import math
import threading
from ctypes import byref, c_double, c_uint

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error, fmi2FMUstate
from fmpy.validation import validate_fmu

from support.fmi import (
    CALLBACKS,
    LOG,
    assert_bad_call_refused,
    assert_error,
    free,
    initialize,
    max_error_vs_reference,
    new_slave,
    read_reference,
    run,
    unique_name,
)

REL_TOL_REFERENCE = 0.005   # 0.5 % of the peak
REL_TOL_STEP_SIZE = 0.001   # 0.1 % of the peak


def all_outputs(md) -> list[str]:
    return [v.name for v in md.modelVariables if v.causality == "output"]


def error_records(name: str):
    return [r for r in LOG.for_instance(name) if r.status >= fmi2Error]


# --------------------------------------------------------------------------------------------
# The packaged FMU and its interface
# --------------------------------------------------------------------------------------------


def test_validate_fmu_reports_no_problem(fmu_path):
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "\n".join(problems)


def test_declared_start_values_read_back_through_the_c_abi(unzipdir, md):
    """Every parameter and input reads back, before initialization, as the start value its
    modelDescription declares; every state has its der(x), declared after all other variables."""
    by_name = {v.name: v for v in md.modelVariables}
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
# FMU state
# --------------------------------------------------------------------------------------------


@pytest.fixture
def state_at_2_5(unzipdir, md, vr):
    """An instance stepped to t = 2.5 s, its FMU state there, and the trace 2.5 -> 5 s."""
    s = new_slave(unzipdir, md)
    outs = all_outputs(md)
    initialize(s, vr)
    run(s, vr, 0.0, 2.5, 1e-3)
    state = s.getFMUstate()
    ta, ya = run(s, vr, 2.5, 5.0, 1e-3, outputs=outs)
    yield s, state, ta, ya, outs
    s.freeFMUstate(state)
    free(s)


def test_get_set_fmu_state_reproduces_trace_bit_for_bit(state_at_2_5, vr):
    s, state, ta, ya, outs = state_at_2_5
    assert np.max(np.abs(ya[:, outs.index("x_b")])) > 1e-3, "the bump (t = 3 s) must show"
    s.setFMUstate(state)
    tb, yb = run(s, vr, 2.5, 5.0, 1e-3, outputs=outs)
    assert np.array_equal(ta, tb)
    assert np.array_equal(ya, yb), f"max difference {np.max(np.abs(ya - yb))}"
    # and once more: the state object is reusable
    s.setFMUstate(state)
    tc, yc = run(s, vr, 2.5, 5.0, 1e-3, outputs=outs)
    assert np.array_equal(ya, yc)


def test_serialized_fmu_state_restores_into_fresh_instance(state_at_2_5, unzipdir, md, vr):
    s, state, ta, ya, outs = state_at_2_5
    blob = s.serializeFMUstate(state)
    assert len(blob) > 8 * 8, len(blob)
    fresh = new_slave(unzipdir, md)
    try:
        initialize(fresh, vr)
        st = fresh.deSerializeFMUstate(blob)
        fresh.setFMUstate(st)
        fresh.freeFMUstate(st)
        tb, yb = run(fresh, vr, 2.5, 5.0, 1e-3, outputs=outs)
    finally:
        free(fresh)
    assert np.array_equal(ta, tb)
    assert np.array_equal(ya, yb), f"max difference {np.max(np.abs(ya - yb))}"


def _corruptions(blob: bytes):
    n = len(blob)
    yield "truncated by 1 byte", blob[:-1]
    yield "truncated to half", blob[: n // 2]
    yield "empty", b""
    for pos in (0, n // 2, n - 1):
        b = bytearray(blob)
        b[pos] ^= 0xFF
        yield f"byte {pos} of {n} flipped", bytes(b)


def test_corrupted_serialized_state_is_refused(state_at_2_5, unzipdir, md, vr):
    s, state, ta, ya, outs = state_at_2_5
    blob = s.serializeFMUstate(state)
    name = unique_name("deser")
    fresh = new_slave(unzipdir, md, name=name)
    try:
        initialize(fresh, vr)
        for what, bad in _corruptions(blob):
            if not bad:
                # fmpy cannot pass an empty buffer; call the raw function with size 0
                buf = ctypes.create_string_buffer(1)
                st = fmi2FMUstate()
                mark = LOG.mark()
                with pytest.raises(FMICallException) as exc:
                    fresh.fmi2DeSerializeFMUstate(fresh.component, buf, 0, byref(st))
            else:
                mark = LOG.mark()
                with pytest.raises(FMICallException) as exc:
                    fresh.deSerializeFMUstate(bad)
            assert_error(exc)
            msgs = [r for r in LOG.since(mark) if r.instance == name and r.status >= fmi2Error]
            assert any("serialized" in r.message.lower() for r in msgs), \
                f"{what}: no error message mentioning 'serialized': {[str(r) for r in msgs]}"
        # the instance still accepts the intact blob afterwards
        st = fresh.deSerializeFMUstate(blob)
        fresh.setFMUstate(st)
        fresh.freeFMUstate(st)
        tb, yb = run(fresh, vr, 2.5, 5.0, 1e-3, outputs=outs)
        assert np.array_equal(ya, yb)
    finally:
        free(fresh)


# --------------------------------------------------------------------------------------------
# Reset and repeatability
# --------------------------------------------------------------------------------------------


def _fresh_trace(unzipdir, md, vr, params=None, t_end=5.0):
    s = new_slave(unzipdir, md)
    try:
        initialize(s, vr, params)
        return run(s, vr, 0.0, t_end, 1e-3, outputs=all_outputs(md))
    finally:
        free(s)


def _run_reset_rerun(unzipdir, md, vr, first_params=None):
    """One instance: a run (with `first_params`), fmi2Reset, a run with the defaults; the outputs
    of both runs, sampled like _fresh_trace."""
    outs = all_outputs(md)
    s = new_slave(unzipdir, md)
    try:
        initialize(s, vr, first_params)
        _, y1 = run(s, vr, 0.0, 5.0, 1e-3, outputs=outs)
        s.reset()
        initialize(s, vr)
        _, y2 = run(s, vr, 0.0, 5.0, 1e-3, outputs=outs)
    finally:
        free(s)
    return y1, y2


def test_reset_then_rerun_equals_fresh_instance(unzipdir, md, vr):
    _, fresh_y = _fresh_trace(unzipdir, md, vr)
    y1, y2 = _run_reset_rerun(unzipdir, md, vr)
    assert np.array_equal(y1, fresh_y)
    assert np.array_equal(y2, fresh_y), f"max difference {np.max(np.abs(y2 - fresh_y))}"


def test_reset_restores_parameter_start_values(unzipdir, md, vr):
    """fmi2Reset: 'the same state as if fmi2Instantiate would have been called'."""
    _, fresh_y = _fresh_trace(unzipdir, md, vr)
    y1, y2 = _run_reset_rerun(unzipdir, md, vr, {"bump_height": 0.05, "u1": 100.0})
    assert not np.array_equal(y1, fresh_y)
    assert np.array_equal(y2, fresh_y), f"max difference {np.max(np.abs(y2 - fresh_y))}"


def test_simulate_fmu_twice_on_same_unzipdir_is_identical(unzipdir):
    r1 = simulate_fmu(unzipdir, stop_time=5.0, output_interval=1e-3)
    r2 = simulate_fmu(unzipdir, stop_time=5.0, output_interval=1e-3)
    assert r1.dtype.names == r2.dtype.names and len(r1.dtype.names) > 10
    for name in r1.dtype.names:
        assert np.array_equal(r1[name], r2[name]), name
    assert np.max(np.abs(r1["x_b"])) > 1e-3


# --------------------------------------------------------------------------------------------
# Several instances in one process
# --------------------------------------------------------------------------------------------


def test_two_instances_stay_independent(unzipdir, md, vr):
    h, t_end = 1e-3, 6.0
    params = [{"bump_height": 0.1}, {"bump_height": 0.05}]

    separate = [_fresh_trace(unzipdir, md, vr, p, t_end)[1] for p in params]
    outs = all_outputs(md)
    ix = outs.index("x_b")
    peak_a = np.max(np.abs(separate[0][:, ix]))
    peak_b = np.max(np.abs(separate[1][:, ix]))
    ratio = peak_b / peak_a
    print(f"peak x_b: {peak_a:.6e} (H = 0.1), {peak_b:.6e} (H = 0.05), ratio {ratio!r}")
    assert peak_a > 1e-3
    assert abs(ratio - 0.5) <= 1e-9 * 0.5, ratio
    # linearity over the whole trace, not only at the peak
    assert np.max(np.abs(separate[1][:, ix] - 0.5 * separate[0][:, ix])) <= 1e-9 * peak_a

    # interleaved: both alive, stepped alternately
    insts = [new_slave(unzipdir, md) for _ in params]
    try:
        for s, p in zip(insts, params):
            initialize(s, vr, p)
        vrs = [vr[o] for o in outs]
        inter = [[s.getReal(vrs)] for s in insts]
        n = int(round(t_end / h))
        for k in range(n):
            for s, rec in zip(insts, inter):
                s.doStep(k * h, h)
                rec.append(s.getReal(vrs))
    finally:
        for s in insts:
            free(s)
    for sep, it in zip(separate, inter):
        assert np.array_equal(sep, np.array(it))


def test_two_instances_on_two_threads_match_serial(unzipdir, md, vr):
    params = [{"bump_height": 0.1}, {"bump_height": 0.05, "rear_delay_enabled": False}]
    serial = [_fresh_trace(unzipdir, md, vr, p, 10.0)[1] for p in params]
    insts = [new_slave(unzipdir, md) for _ in params]
    results: list = [None, None]
    errors: list = []
    barrier = threading.Barrier(2)

    def work(i):
        try:
            initialize(insts[i], vr, params[i])
            barrier.wait()
            results[i] = run(insts[i], vr, 0.0, 10.0, 1e-3, outputs=all_outputs(md))[1]
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    try:
        for th in threads:
            th.start()
        for th in threads:
            th.join(60)
    finally:
        for s in insts:
            free(s)
    assert not errors, errors
    for i in range(2):
        assert np.array_equal(results[i], serial[i]), f"instance {i}"
    assert not np.array_equal(serial[0], 2 * serial[1])


# --------------------------------------------------------------------------------------------
# Bad calls: fmi2Error, a message in the log, and the process lives on
# --------------------------------------------------------------------------------------------


def _real_array(*v):
    return (c_double * len(v))(*v)


def _vr_array(*v):
    return (c_uint * len(v))(*v)


BAD_CALLS = [
    # id, state the call is made in, call(slave, vr), expected text (lower case)
    ("doStep_before_initialization", "instantiated",
     lambda s, vr: s.doStep(0.0, 1e-3), "not allowed in state"),
    ("doStep_in_initialization_mode", "initializationMode",
     lambda s, vr: s.doStep(0.0, 1e-3), "not allowed in state"),
    ("getReal_unknown_value_reference", "initialized",
     lambda s, vr: s.getReal([999]), "unknown value reference"),
    ("setReal_unknown_value_reference", "instantiated",
     lambda s, vr: s.setReal([999], [1.0]), "unknown value reference"),
    ("setReal_output_x_b", "initialized",
     lambda s, vr: s.setReal([vr["x_b"]], [1.0]), "cannot set"),
    ("setReal_output_x_b_before_init", "instantiated",
     lambda s, vr: s.setReal([vr["x_b"]], [1.0]), "cannot set"),
    ("setReal_u1_nan", "initialized",
     lambda s, vr: s.setReal([vr["u1"]], [math.nan]), "not finite"),
    ("setReal_u1_inf", "initialized",
     lambda s, vr: s.setReal([vr["u1"]], [math.inf]), "not finite"),
    ("setReal_u2_minus_inf", "initialized",
     lambda s, vr: s.setReal([vr["u2"]], [-math.inf]), "not finite"),
    ("doStep_zero_step", "initialized",
     lambda s, vr: s.doStep(0.0, 0.0), "step size"),
    ("doStep_negative_step", "initialized",
     lambda s, vr: s.doStep(0.0, -1e-3), "step size"),
    ("setReal_m_b_negative", "instantiated",
     lambda s, vr: s.setReal([vr["m_b"]], [-1.0]), "out of range"),
    ("setReal_m_b_zero", "instantiated",
     lambda s, vr: s.setReal([vr["m_b"]], [0.0]), "out of range"),
    ("setReal_bump_height_above_max", "instantiated",
     lambda s, vr: s.setReal([vr["bump_height"]], [1.5]), "out of range"),
    ("setReal_fixed_parameter_after_initialization", "initialized",
     lambda s, vr: s.setReal([vr["m_b"]], [1800.0]), "not allowed"),
    ("getInteger_on_real", "initialized",
     lambda s, vr: s.getInteger([vr["m_b"]]), "not of type"),
    ("getBoolean_on_real", "initialized",
     lambda s, vr: s.getBoolean([vr["x_b"]]), "not of type"),
    ("getReal_null_vr", "initialized",
     lambda s, vr: s.fmi2GetReal(s.component, None, 1, _real_array(0.0)), "null pointer"),
    ("getReal_null_value", "initialized",
     lambda s, vr: s.fmi2GetReal(s.component, _vr_array(vr["x_b"]), 1, None), "null pointer"),
    ("setReal_null_value", "initialized",
     lambda s, vr: s.fmi2SetReal(s.component, _vr_array(vr["u1"]), 1, None), "null pointer"),
    ("getFMUstate_null_pointer", "initialized",
     lambda s, vr: s.fmi2GetFMUstate(s.component, None), "null pointer"),
    ("serializedFMUstateSize_null_size", "initialized",
     lambda s, vr: s.fmi2SerializedFMUstateSize(s.component, s.getFMUstate(), None), "null pointer"),
]


@pytest.mark.parametrize("state,call,expected", [c[1:] for c in BAD_CALLS],
                         ids=[c[0] for c in BAD_CALLS])
def test_bad_call_returns_error_and_logs(unzipdir, md, vr, log_categories, state, call, expected):
    assert_bad_call_refused(unzipdir, md, vr, log_categories, state, call, expected, probe="x_b")


def test_instantiate_with_wrong_guid_returns_null(unzipdir, md, log_categories):
    name = unique_name("guid")
    with pytest.raises(Exception, match="Failed to instantiate"):
        new_slave(unzipdir, md, name=name, guid="{00000000-0000-0000-0000-000000000000}")
    errs = error_records(name)
    assert any("guid" in r.message.lower() for r in errs), [str(r) for r in LOG.for_instance(name)]
    for r in errs:
        assert r.category in log_categories, str(r)
    # a correct instantiation still works
    s = new_slave(unzipdir, md)
    free(s, terminate=False)


def test_instantiate_with_an_unknown_fmu_type_returns_null(unzipdir, md, log_categories):
    s = new_slave(unzipdir, md)   # only to reach the raw library through fmpy's prototypes
    try:
        name = unique_name("type7")
        assert s.fmi2Instantiate(name.encode(), 7, md.guid.encode(), b"file:///tmp",
                                 byref(CALLBACKS), 0, 1) is None
        errs = error_records(name)
        assert any("unknown fmutype 7" in r.message.lower() for r in errs), [str(r) for r in LOG.for_instance(name)]
        for r in errs:
            assert r.category in log_categories, str(r)
        initialize(s)
        s.doStep(0.0, 1e-3)
    finally:
        free(s)


def test_instantiate_null_arguments_returns_null(unzipdir, md):
    s = new_slave(unzipdir, md)
    try:
        assert s.fmi2Instantiate(None, 1, md.guid.encode(), b"", byref(CALLBACKS), 0, 1) is None
        assert s.fmi2Instantiate(b"x", 1, None, b"", byref(CALLBACKS), 0, 1) is None
        assert s.fmi2Instantiate(b"x", 1, md.guid.encode(), b"", None, 0, 1) is None
    finally:
        free(s, terminate=False)


NULL_COMPONENT_CALLS = [
    ("fmi2DoStep", lambda s: s.fmi2DoStep(None, 0.0, 1e-3, 1)),
    ("fmi2GetReal", lambda s: s.fmi2GetReal(None, _vr_array(28), 1, _real_array(0.0))),
    ("fmi2SetReal", lambda s: s.fmi2SetReal(None, _vr_array(18), 1, _real_array(0.0))),
    ("fmi2SetupExperiment", lambda s: s.fmi2SetupExperiment(None, 0, 0.0, 0.0, 0, 0.0)),
    ("fmi2EnterInitializationMode", lambda s: s.fmi2EnterInitializationMode(None)),
    ("fmi2Terminate", lambda s: s.fmi2Terminate(None)),
    ("fmi2Reset", lambda s: s.fmi2Reset(None)),
]


@pytest.mark.parametrize("call", [c[1] for c in NULL_COMPONENT_CALLS],
                         ids=[c[0] for c in NULL_COMPONENT_CALLS])
def test_null_component_returns_error_without_crash(unzipdir, md, vr, call):
    s = new_slave(unzipdir, md)
    try:
        with pytest.raises(FMICallException) as exc:
            call(s)
        assert_error(exc)
        s.fmi2FreeInstance(None)   # must be a no-op
        initialize(s, vr)
        s.doStep(0.0, 1e-3)
    finally:
        free(s)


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
