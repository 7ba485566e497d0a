"""The communication step of every controller FMU's DefaultExperiment, measured.

A controller's default step (the stepSize of its modelDescription's DefaultExperiment, declared in
src/interface/fmus.rs; the main job runs at it) is the largest step of GRID at which HalfCar and the
controller, co-simulated with first-order input derivatives on both connections (cosim.py with
interpolate=True: the main job's master, call for call), meet both
- REFERENCE: x_b, phi, u1, u2 against the continuous-time reference of tests/reference/controllers/
  or hinf/ (never computed by the FMUs): each trace within 1 % of the reference's peak, each peak
  within 1 % (deviations_of of support/controllers.py);
- FIGURES: every figure of the main job's table within 1 % of its converged value, the main job at
  CONVERGED_STEP (`halfcar --step 1e-5`, within 0.003 % of the same runs at 2e-5 s; the sampling
  error with input derivatives is second order in the step);
and at the next step of GRID one of them fails. The state-feedback design rejects the road exactly in
continuous time (C A E = 0): its x_b, phi and a_b are sampling residue (zero in the reference, second
order in the step), so they are bounded in absolute terms instead.

HELD_STEP is the same measurement for a master that holds every input over the step (the main job's
--hold, zero-order hold): the largest step of GRID meeting both criteria. It is measured with the
binary, which is call for call the fmpy master (test_main_job.py compares the two with --hold),
because it is 10 to 250 times smaller and fmpy would take minutes.
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from support.controllers import ALL_CONTROLLERS, SIGNALS, compared_signals, deviations_of
from support.cosim import TABLE_SIGNALS, closed_loop, default_step, table_figures
from support.fmi import REPO, controller_reference
from support.main_job import BINARY

GRID = [1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2]
CONVERGED_STEP = 1e-5
TOLERANCE = 0.01
END = 10.0

HELD_STEP = {
    "CentralizedPI": 5e-5,
    "DecentralizedPIInverse": 5e-5,
    "DecentralizedPIStateFeedback": 2e-6,
    "DecentralizedPID": 2e-6,
    "SequentialPID": 2e-6,
    "CentralizedHinf": 1e-4,
    "DecentralizedHinf": 1e-5,
}

# The figures of the main job's table that depend on the step (the table.json names; not the time
# stamps, the run's length or the static tyre loads).
FIGURES = ("peak_x_b", "peak_phi", "rms_x_b", "rms_phi", "peak_u1", "peak_u2", "peak_power", "settling_time",
           "peak_suspension_travel_front", "peak_suspension_travel_rear", "peak_tyre_extension_front",
           "peak_tyre_extension_rear", "peak_a_b", "rms_a_b", "peak_x_f", "end_x_f", "end_u1")
# What the state-feedback loop leaves of the road in x_b, phi and a_b: zero in continuous time.
SAMPLING_RESIDUE = {"peak_x_b": 1e-6, "rms_x_b": 1e-6, "peak_phi": 1e-6, "rms_phi": 1e-6,
                    "peak_a_b": 1e-3, "rms_a_b": 1e-3}


def run_binary(out, *args: str) -> dict:
    assert BINARY.is_file(), f"{BINARY} missing: run `cargo build --release` first"
    subprocess.run([str(BINARY), "--no-open-loop", "--no-plots", "--no-roads", "--out", str(out), *args], cwd=REPO, check=True,
                   capture_output=True, text=True, timeout=1200)
    return {r["run"]: r for r in json.loads((out / "table.json").read_text())["runs"]}


@pytest.fixture(scope="module")
def converged(tmp_path_factory):
    """The main job's figures at CONVERGED_STEP with input derivatives."""
    return run_binary(tmp_path_factory.mktemp("converged"), "--step", repr(CONVERGED_STEP))


def next_step(h: float) -> float:
    return GRID[GRID.index(h) + 1]


def judge(name: str, figures: dict, reference: dict, converged: dict) -> tuple[bool, str]:
    """Whether a run meets REFERENCE and FIGURES, and the worst deviation of each (printed)."""
    if reference["diverged"]:
        return False, "diverged"
    signals = compared_signals(name)
    worst_reference = max((max(abs(reference[s][0]), abs(reference[s][1])), s) for s in signals)
    worst_figure = (0.0, "")
    residue_ok = True
    for key in FIGURES:
        value = figures[key]
        if name == "DecentralizedPIStateFeedback" and key in SAMPLING_RESIDUE:
            residue_ok &= value < SAMPLING_RESIDUE[key]
            continue
        if name == "DecentralizedPIStateFeedback" and key == "settling_time":
            continue
        target = converged[name][key]
        worst_figure = max(worst_figure, (abs(value / target - 1) if target else abs(value), key))
    ok = worst_reference[0] <= TOLERANCE and worst_figure[0] <= TOLERANCE and residue_ok
    return ok, (f"reference {worst_reference[0]:.3%} ({worst_reference[1]}), figures {worst_figure[0]:.3%} "
                f"({worst_figure[1]}){'' if residue_ok else ', sampling residue too large'}")


def interpolating(name: str, h: float, converged: dict) -> tuple[bool, str]:
    time, data = closed_loop(name, h, t_end=END, recorded=TABLE_SIGNALS, interpolate=True)
    reference = deviations_of(name, time, data, END)
    if data["diverged"]:
        return False, "diverged"
    return judge(name, table_figures(time, data, END), reference, converged)


@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_the_default_step_is_the_largest_within_one_percent_with_input_derivatives(name, converged):
    h = default_step(name)
    assert h in GRID, h
    ok, report = interpolating(name, h, converged)
    print(f"{name} at h = {h:g} with input derivatives: {report}")
    assert ok, report
    larger = next_step(h)
    ok_larger, report_larger = interpolating(name, larger, converged)
    print(f"{name} at h = {larger:g} with input derivatives: {report_larger}")
    assert not ok_larger, report_larger


@pytest.mark.slow
def test_the_held_input_steps_are_the_largest_within_one_percent(tmp_path, converged):
    """HELD_STEP with --hold: within both criteria at the step, out at the next step of GRID. The
    trace is the binary's (sampled every 1 ms, the reference's times), the peaks its table's (every
    communication point)."""
    runs = {}
    for h in sorted(set(HELD_STEP.values()) | {next_step(h) for h in HELD_STEP.values()}):
        names = [n for n in ALL_CONTROLLERS if h in (HELD_STEP[n], next_step(HELD_STEP[n]))]
        out = tmp_path / f"held_{h:g}"
        table = run_binary(out, "--hold", "--step", repr(h), "--controllers", ",".join(names))
        for n in names:
            row = table[n]
            if row["diverged_at"] is not None:
                runs[(n, h)] = (False, "diverged")
                continue
            trace = np.genfromtxt(out / f"{n}.csv", delimiter=",", names=True)
            data = {s: trace[s] for s in SIGNALS} | {"diverged": False}
            reference = deviations_of(n, trace["time"], data, END)
            continuous = controller_reference(n)
            for s in SIGNALS:
                peak = np.max(np.abs(continuous[s][continuous["time"] <= END + 1e-12]))
                reference[s] = (reference[s][0], row[f"peak_{s}"] / peak - 1)
            runs[(n, h)] = judge(n, row, reference, converged)
    failures = []
    for n, h in HELD_STEP.items():
        (ok, report), (ok_larger, report_larger) = runs[(n, h)], runs[(n, next_step(h))]
        print(f"{n} held at h = {h:g}: {report}; at {next_step(h):g}: {report_larger}")
        if not ok or ok_larger:
            failures.append(f"{n}: at {h:g} {report}; at {next_step(h):g} {report_larger}")
    assert not failures, "\n".join(failures)


def test_input_derivatives_let_every_loop_take_a_step_at_least_five_times_larger():
    for name in ALL_CONTROLLERS:
        assert default_step(name) >= 5 * HELD_STEP[name], name
