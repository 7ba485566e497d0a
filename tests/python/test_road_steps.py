"""The road runs' steps (ROAD_STEPS of src/bin/halfcar/roads.rs, printed by `halfcar --help`): at
each loop's road step every ride figure of the class C road at 60 km/h is within 1 % of its value
at a step 4 times smaller (paper vehicle, seed 1, 10 s of figures after the 2 s warm-up).

A figure far below the open loop's own is compared against 1 % of the open loop's instead of
itself: DecentralizedPIStateFeedback keeps the body still (C A E = 0, docs/CONTROLLER_ANALYSIS.md),
and its a_w of 3e-4 m/s^2 is the master's sampling error (it falls as h^2: 1.9e-5 at h/4), not a
figure of the loop; 1 % of the open loop's a_w (0.33 m/s^2) is what a reader of the table could
notice. Measured at the road steps (printed with -s): 0.04 % (DecentralizedPIInverse, 5e-4 s) to
0.78 % (DecentralizedHinf a_w seat, 5e-4 s); at its bump step of 5e-4 s DecentralizedPIStateFeedback's
mean power is 1.3 % off, so its road step is 2e-4 s.
"""

from __future__ import annotations

import json
import re
import subprocess

import pytest

from support.fmi import REPO
from support.loops import controllers

BINARY = REPO / "target" / "release" / "halfcar"
FIGURES = ["a_w_centre", "a_w_seat", "rms_a_b", "tyre_load_ratio_front", "tyre_load_ratio_rear", "sws_rms_front",
           "sws_rms_rear", "rms_u1", "rms_u2", "mean_power"]
RUNS = ["open loop"] + controllers()


def road_steps() -> dict[str, float]:
    """The road step of every loop, as `halfcar --help` prints ROAD_STEPS ("HalfCar" is the open loop)."""
    text = subprocess.run([str(BINARY), "--help"], capture_output=True, text=True, check=True).stdout
    block = text.split("--road-step SECONDS", 1)[1].split("--seat", 1)[0]
    steps = {name: float(h) for name, h in re.findall(r"(\w+) (\d(?:\.\d+)?e-\d+)", block)}
    return {("open loop" if name == "HalfCar" else name): h for name, h in steps.items()}


def figures(run: str, h: float, out) -> dict:
    loop = ["--controllers", "none"] if run == "open loop" else ["--controllers", run, "--no-open-loop"]
    subprocess.run([str(BINARY), "--vehicle", "paper", "--no-plots", "--end", "0.5", "--road-classes", "C",
                    "--road-time", "10", "--road-step", repr(h), *loop, "--out", str(out)],
                   capture_output=True, text=True, check=True)
    (row,) = json.loads((out / "roads.json").read_text())["runs"]
    return row


@pytest.fixture(scope="module")
def open_loop(tmp_path_factory):
    return figures("open loop", road_steps()["open loop"], tmp_path_factory.mktemp("open_loop"))


def test_every_loop_has_a_road_step():
    assert set(road_steps()) == set(RUNS)


@pytest.mark.parametrize("run", RUNS)
def test_the_road_step_keeps_every_ride_figure_within_1_percent_of_a_step_4_times_smaller(run, open_loop, tmp_path):
    h = road_steps()[run]
    at_step = figures(run, h, tmp_path / "h")
    finer = figures(run, h / 4, tmp_path / "h4")
    errors = {}
    for name in FIGURES:
        scale = abs(finer[name])
        if open_loop[name] and scale < 0.1 * abs(open_loop[name]):
            scale = abs(open_loop[name])
        errors[name] = abs(at_step[name] - finer[name]) / scale if scale else abs(at_step[name])
    worst = max(errors, key=errors.get)
    print(f"{run} at {h:g} s: worst {100 * errors[worst]:.3f} % ({worst})")
    assert errors[worst] <= 0.01, errors
