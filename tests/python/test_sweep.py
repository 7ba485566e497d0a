"""examples/sweep.py: the Dask sweep gives the same numbers as the same runs done serially.

A small sweep (3 controllers x 2 speeds x 2 bump heights, 12 runs in 4 partitions, so every
partition resets its instances between runs, and between controllers) run as a user runs it: the
script, in its own process, with --scheduler pointing at a 2-worker LocalCluster (the path an
existing cluster takes). Against: simulate_partition over all 12 runs in this process, one
partition, written with the script's own CSV writer (floats as repr, so the text round-trips them
exactly). Same FMUs, same steps, same arithmetic: the two tables are asserted identical, byte for
byte. Each run is at its FMU's DefaultExperiment step with input derivatives, the script's default
(the steps of test_default_steps.py).
"""

from __future__ import annotations

import csv
import importlib.util
import subprocess
import sys
import time

import pytest

from support.cosim import default_step
from support.fmi import REPO

distributed = pytest.importorskip("distributed")

SCRIPT = REPO / "examples" / "sweep.py"


def load_sweep():
    spec = importlib.util.spec_from_file_location("halfcar_sweep_example", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_sweep_on_a_two_worker_local_cluster_equals_serial_runs(tmp_path):
    sweep = load_sweep()
    assert {"CentralizedPI", "DecentralizedPIInverse"} <= set(sweep.discover_controllers())
    controllers = ["OpenLoop", "CentralizedPI", "DecentralizedPIInverse"]
    speeds, heights = [60.0, 90.0], [0.05, 0.1]
    steps = sweep.default_steps(controllers)
    assert steps == {name: default_step("HalfCar" if name == "OpenLoop" else name) for name in controllers}
    settings = sweep.Settings(t_end=1.0, bump_time=0.1, steps=steps)
    argv = ["--controllers", ",".join(controllers), "--speeds", "60,90", "--heights", "0.05,0.1",
            "--t-end", "1.0", "--bump-time", "0.1", "--partitions", "4",
            "--out", str(tmp_path / "dask"), "--no-plot"]

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, str(SCRIPT), *argv, "--scheduler", cluster.scheduler_address],
                              capture_output=True, text=True, timeout=300)
        elapsed = time.perf_counter() - t0
        workers = len(cluster.workers)
    assert done.returncode == 0, done.stdout + done.stderr
    assert workers == 2
    assert "12 runs" in done.stdout and "on 2 workers" in done.stdout

    runs = sweep.make_runs(controllers, speeds, heights)
    fmus = sweep.read_fmus(["HalfCar", "CentralizedPI", "DecentralizedPIInverse"])
    t0 = time.perf_counter()
    serial = sweep.serial(runs, fmus, settings)
    serial_time = time.perf_counter() - t0
    sweep.write_csv(serial, tmp_path / "serial.csv")
    print(f"{len(runs)} runs: {elapsed:.1f} s through the script on the 2-worker cluster (with start-up), "
          f"{serial_time:.1f} s serial in this process")

    assert (tmp_path / "dask.csv").read_text() == (tmp_path / "serial.csv").read_text()

    rows = list(csv.DictReader((tmp_path / "dask.csv").open()))
    assert len(rows) == 12
    by_key = {(r["controller"], float(r["speed_kmh"]), float(r["bump_height"])): r for r in rows}
    open_loop = by_key[("OpenLoop", 60.0, 0.1)]  # the open-loop figures of tests/reference/README.md
    assert float(open_loop["peak_x_b"]) == pytest.approx(6.1587e-3, rel=1e-4)
    assert float(open_loop["max_tyre_deflection_front"]) == pytest.approx(44.97e-3, rel=1e-3)
    assert float(open_loop["static_deflection_front"]) == pytest.approx(54.79e-3, rel=1e-3)
    assert open_loop["lift_off_front"] == "False" and float(open_loop["peak_force"]) == 0.0
    assert float(by_key[("CentralizedPI", 60.0, 0.1)]["peak_x_b"]) == pytest.approx(3.151e-3, rel=2e-3)
    assert all(r["finite"] == "True" for r in rows)
    assert all(float(r["step"]) == steps[r["controller"]] for r in rows)
    assert "inputs interpolated" in done.stdout
