"""The main job (`cargo run --release`, the `halfcar` binary) on a short horizon, checked against
the same loops co-simulated through fmpy (tests/python/support/cosim.py).

The binary's master (src/master/mod.rs) and cosim.py make the same fmi2 calls in the same order at
the same communication step, input derivatives included (interpolate=True; with --hold, none), so
the FMU outputs are the same bits; only the arithmetic of the figures (sums for the RMS) may
differ, by rounding. Every figure of the binary's table.json is recomputed here from the fmpy
samples, by the definitions of `halfcar --help`, and must agree within 1e-9 relative.

Short horizon: the bump is moved to t = 0.1 s (--bump-time) and the run ends at 0.5 s, past the
rear wheel's bump (0.279 s); each loop runs at its FMU's DefaultExperiment step.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from support.controllers import ALL_CONTROLLERS, BASELINE_CONTROLLERS, CONTROLLERS
from support.cosim import TABLE_SIGNALS, closed_loop, default_step, load, plant_default, table_figures
from support.fmi import REPO
from support.main_job import run_binary

BUMP_TIME = 0.1
END = 0.5
ROAD_TIME = 4.0
# Loops also compared with the held-input binary (--hold), at their DefaultExperiment step.
HELD = ["CentralizedPI", "DecentralizedPIInverse"]


@pytest.fixture(scope="module")
def main_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("main_job")
    # The default run but shorter: the bump early, and 4 s of road figures instead of 30.
    result = run_binary("--bump-time", str(BUMP_TIME), "--end", str(END), "--road-time", str(ROAD_TIME),
                        "--road-warmup", "1", "--out", str(out))
    table = json.loads((out / "table.json").read_text())
    return out, result.stdout, table


@pytest.fixture(scope="module")
def held_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("held_job")
    run_binary("--hold", "--controllers", ",".join(HELD), "--bump-time", str(BUMP_TIME), "--end", str(END),
               "--no-plots", "--no-roads", "--out", str(out))
    return json.loads((out / "table.json").read_text())


def calculated(controller: str, name: str) -> float | None:
    """A calculated parameter of the controller after initialization (Integer or Real)."""
    fmu = load(controller)
    variables = {v.name: v for v in fmu.md.modelVariables}
    if name not in variables:
        return None
    s = fmu.slave(controller)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vr = [variables[name].valueReference]
        return float(s.getInteger(vr)[0] if variables[name].type == "Integer" else s.getReal(vr)[0])
    finally:
        s.terminate()
        s.freeInstance()


VEHICLE_SIGNALS = ("contact_front", "contact_rear", "bump_stop_force_front", "bump_stop_force_rear",
                   "actuator_force_front", "actuator_force_rear", "tyre_force_front", "tyre_force_rear")
HONEST_PLANT = {"unilateral_tyres": True, "travel_limits": True, "actuator_saturation": True}


def figures(controller: str | None, h: float, interpolate: bool = True, physical: bool = False) -> dict:
    """The table's figures from an fmpy co-simulation sampled at every communication point; on
    the honest vehicle (the binary's `--vehicle physical`) with what the vehicle did."""
    plant_params = {"bump_time": BUMP_TIME, **(HONEST_PLANT if physical else {})}
    limits = [plant_default("force_limit_front"), plant_default("force_limit_rear")]
    controller_params = {"limit_output": True, "u1_max": limits[0], "u2_max": limits[1]} if physical else None
    time, d = closed_loop(controller, h, t_end=END, plant_params=plant_params, controller_params=controller_params,
                          recorded=TABLE_SIGNALS + (VEHICLE_SIGNALS if physical else ()), interpolate=interpolate)
    assert not d["diverged"]
    return {**table_figures(time, d, END), **(vehicle_figures(d, h, limits) if physical else {})}


def mismatches(row: dict, expected: dict) -> list[str]:
    """The figures of a table.json row that differ from `expected` by more than 1e-9 relative."""
    worst = max((abs(row[n] - v) / abs(v) if v else abs(row[n]), n) for n, v in expected.items())
    print(f"{row['run']}: largest relative difference binary vs fmpy {worst[0]:.2e} ({worst[1]})")
    return [f"{name}: binary {row[name]!r}, fmpy {value!r}" for name, value in expected.items()
            if not math.isclose(row[name], value, rel_tol=1e-9, abs_tol=0.0)]


def vehicle_figures(d: dict, h: float, limits: list[float]) -> dict:
    """What the honest vehicle did, by the definitions of MAIN_JOB.md: each state counts for the
    step after the point it is seen at (so the last point does not count)."""
    out = {}
    for axle in ("front", "rear"):
        stop = d[f"bump_stop_force_{axle}"][:-1]
        on = stop != 0.0
        out[f"airborne_time_{axle}"] = float(np.sum(d[f"contact_{axle}"][:-1] == 0.0) * h)
        out[f"bump_stop_hits_{axle}"] = float(np.sum(on & ~np.concatenate([[False], on[:-1]])))
        out[f"peak_bump_stop_force_{axle}"] = float(np.max(np.abs(stop)))
        limit = limits[0 if axle == "front" else 1]
        out[f"saturated_time_{axle}"] = float(np.sum(np.abs(d[f"actuator_force_{axle}"][:-1]) >= limit * (1 - 1e-12)) * h)
        out[f"least_tyre_force_{axle}"] = float(np.min(d[f"tyre_force_{axle}"][:-1]))
    return out


def test_main_job_runs_the_open_loop_and_every_controller_fmu(main_job):
    out, stdout, table = main_job
    runs = [r["run"] for r in table["runs"]]
    assert runs[0] == "open loop"
    assert set(runs[1:]) >= set(CONTROLLERS)
    found = sorted(p.stem for p in (REPO / "fmu").glob("*.fmu") if p.stem not in ("HalfCar", "Road"))
    assert sorted(runs[1:]) == found
    for r in table["runs"]:
        assert f"] {r['run']}" in stdout, f"no progress line for {r['run']}"
        assert r["diverged_at"] is None
        stem = r["run"].replace(" ", "_")
        assert (out / f"{stem}.csv").stat().st_size > 0
        assert (out / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "overlay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "table.csv").read_text().count("\n") == len(runs) + 1
    assert r"peak \|x_b\|" in (out / "table.md").read_text()


def test_each_run_uses_its_fmus_default_experiment_step_with_input_derivatives(main_job):
    _, _, table = main_job
    steps = {r["run"]: (r["step"], r["step_source"]) for r in table["runs"]}
    assert steps["open loop"] == (default_step("HalfCar"), "DefaultExperiment")
    for name in ALL_CONTROLLERS:
        assert steps[name] == (default_step(name), "DefaultExperiment"), name
    assert table["scenario"]["coupling"] == "interpolate"


@pytest.mark.parametrize("run", ["open loop"] + ALL_CONTROLLERS + BASELINE_CONTROLLERS)
def test_main_job_table_matches_the_fmpy_cosimulation(main_job, run):
    _, _, table = main_job
    row = next(r for r in table["runs"] if r["run"] == run)
    controller = row["controller"]
    bad = mismatches(row, figures(controller, row["step"]))
    assert not bad, "\n".join(bad)
    if controller is None:
        assert row["order"] is None
    else:
        assert row["order"] == calculated(controller, "controller_order")
        assert math.isclose(row["wheel_hop_damping"], calculated(controller, "wheel_hop_damping"),
                            rel_tol=1e-12, abs_tol=1e-15)
    # Definitions read off the table: settled, lift-off.
    assert row["settled"] == (row["settling_time"] < row["end_time"])
    assert row["front_lift_off"] == (row["peak_tyre_extension_front"] > row["static_tyre_deflection_front"])


@pytest.mark.parametrize("run", HELD)
def test_held_main_job_matches_the_held_fmpy_cosimulation(main_job, held_job, run):
    assert held_job["scenario"]["coupling"] == "hold"
    row = next(r for r in held_job["runs"] if r["run"] == run)
    assert row["step"] == default_step(run)
    bad = mismatches(row, figures(run, row["step"], interpolate=False))
    assert not bad, "\n".join(bad)
    # Holding the inputs at the same step is another (first-order) sampling of the same loop.
    interpolating = next(r for r in main_job[2]["runs"] if r["run"] == run)
    assert abs(row["peak_u1"] / interpolating["peak_u1"] - 1) > 1e-6


# Runs that between them show every honest behaviour at a short fmpy cost: none (open loop), lift-off,
# a bump-stop hit and saturation on both axles (DecentralizedPID), a loop inside every limit
# (CentralizedHinf), a baseline (Skyhook).
HONEST_CHECKED = ["open loop", "DecentralizedPID", "CentralizedHinf", "Skyhook"]


@pytest.mark.parametrize("run", HONEST_CHECKED)
def test_the_honest_vehicle_table_matches_the_fmpy_cosimulation(main_job, run):
    """The physical runs (results/physical/table.json): the same loops with the honest plant and
    limited controllers through fmpy give the same figures, what the vehicle did included."""
    out, stdout, _ = main_job
    table = json.loads((out / "physical" / "table.json").read_text())
    row = next(r for r in table["runs"] if r["run"] == run)
    bad = mismatches(row, figures(row["controller"], row["step"], physical=True))
    assert not bad, "\n".join(bad)
    assert "What the vehicle did" in stdout


def test_help_explains_every_option():
    text = run_binary("--help").stdout
    for option in ("--controllers", "--step", "--hold", "--end", "--speed", "--bump-height", "--bump-length", "--bump-time",
                   "--out", "--record", "--jobs", "--no-plots", "--fmu-dir", "--vehicle", "DEFAULT COMMUNICATION STEPS",
                   "power"):
        assert option in text, option


def test_help_lists_each_fmus_default_experiment_step():
    """The step table of --help is read from the FMUs' declared DefaultExperiment: each line
    names an FMU and the stepSize of its packaged modelDescription."""
    lines = run_binary("--help").stdout.split("DEFAULT COMMUNICATION STEPS", 1)[1].splitlines()
    names = ["HalfCar"] + ALL_CONTROLLERS
    listed = {}
    for line in lines:
        words = [w.strip("()") for w in line.split()]
        known = [w for w in words if w in names]
        if known and "s" in words:
            listed[known[0]] = float(words[words.index("s") - 1])
    assert listed == {name: default_step(name) for name in ["HalfCar"] + ALL_CONTROLLERS}, listed


@pytest.mark.parametrize("args,code,message", [
    (["--speed"], 2, "needs a value"),
    (["--speed", "fast"], 2, "not a number"),
    (["--frobnicate", "1"], 2, "unknown option"),
    (["--step", "-1"], 2, "must be positive"),
    (["--controllers", "NoSuchController", "--end", "0.01"], 1, "not found"),
    (["--fmu-dir", "/nonexistent", "--end", "0.01"], 1, "not found"),
    (["--speed", "-5", "--end", "0.01", "--controllers", "none", "--no-plots"], 2, "out of range"),
])
def test_bad_arguments_are_reported_cleanly(args, code, message, tmp_path):
    result = run_binary("--out", str(tmp_path), *args, check=False)
    assert result.returncode == code, (result.stdout, result.stderr)
    assert message in result.stderr, result.stderr
    assert "panicked" not in result.stderr


def test_a_step_too_large_for_a_loop_is_reported_as_diverged_not_as_a_crash(tmp_path):
    """DecentralizedPID is unstable when sampled at 5 ms: the run ends where it blows up."""
    result = run_binary("--controllers", "DecentralizedPID", "--no-open-loop", "--step", "5e-3", "--end", "10",
                        "--no-plots", "--no-roads", "--out", str(tmp_path), check=False)
    assert "panicked" not in result.stderr
    row = json.loads((tmp_path / "table.json").read_text())["runs"][0]
    assert row["diverged_at"] is not None and "DIVERGED" in result.stdout
    assert result.returncode == 0


def test_the_default_run_drives_every_loop_over_a_class_c_road_on_both_vehicles(main_job):
    """Besides the bump, every loop of the run on the ISO 8608 class C road at 60 km/h (docs/RIDE.md),
    for the paper's vehicle and the honest one: a row with figures for each in roads.json, and the
    ride table printed after the bump tables."""
    out, stdout, table = main_job
    runs = [r["run"] for r in table["runs"]]
    for folder in (out, out / "physical"):
        roads = json.loads((folder / "roads.json").read_text())
        assert roads["speed"] == pytest.approx(60 / 3.6) and roads["duration"] == ROAD_TIME
        assert [r["run"] for r in roads["runs"]] == runs
        assert {r["class"] for r in roads["runs"]} == {"C"}
        for r in roads["runs"]:
            assert r["diverged_at"] is None and r["a_w_centre"] > 0 and r["tyre_load_ratio_front"] > 0, r
    title = "ISO 8608 class C (Gd(n0) = 256 x 1e-6 m^3), 16.6667 m/s (60.0 km/h), seed 1"
    assert stdout.count(title) == 2
    assert stdout.index("Like the paper's Tables III/IV") < stdout.index(title)
