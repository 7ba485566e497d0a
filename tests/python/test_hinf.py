"""CentralizedHinf and DecentralizedHinf against the independent SLICOT-based reference
(tests/reference/hinf/hinf_reference.py; needs slycot and control, pinned in tests/requirements.txt).

The FMUs are loaded and driven by the shared helpers (cosim.py's master, support/fmi.py's logging).
- gamma_opt of each FMU within 0.5% of slycot's bisection;
- the Rust controller (its matrices from `cargo run --release --example hinf_export`) and slycot's
  sb10fd controller at the same gamma: frequency responses within 1e-6 relative on a grid;
- the co-simulated loop HalfCar + controller over the bump within 1% of the peak of each of x_b, phi,
  u1, u2 of the continuous reference, at communication step H_STEP.
The decentralized controller matches sb10fd's to 1e-4, not 1e-6; the reason is at the assert.
- each DecentralizedHinf preset co-simulated by the main job with input derivatives: within 1 % of its
  SLICOT reference at PRESET_STEP, and not at the next larger step of the 1, 2, 5 series.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from support.controllers import initialized_values
from support.cosim import closed_loop, load
from support.fmi import LOG, REFERENCE_DIR, REPO, free, new_slave, read_reference, unique_name
from support.main_job import BINARY

REF_DIR = REFERENCE_DIR / "hinf"
sys.path.insert(0, str(REF_DIR))
sys.path.insert(0, str(REFERENCE_DIR))

H_STEP = 1e-5          # communication step of the bump comparison
SHIFT = 2.9            # the FMU's bump at 0.1 s stands for the reference's at 3.0 s (all at rest before)
T_RUN = 1.0            # the FMU runs 0 .. 1.1 s: reference t in [2.9, 4.0]
IDS = ["CentralizedHinf", "DecentralizedHinf"]
FMU_TO_REF = {"CentralizedHinf": "centralized", "DecentralizedHinf": "decentralized"}


@pytest.fixture(scope="module")
def reference():
    with open(REF_DIR / "hinf_reference.json") as fh:
        return json.load(fh)


@pytest.fixture(scope="module")
def rust_export():
    out = subprocess.run(["cargo", "run", "--release", "--quiet", "--example", "hinf_export"], cwd=REPO,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def as_ss(d):
    return tuple(np.asarray(d[k], float) for k in ("A", "B", "C", "D"))


def max_relative_difference(K1, K2, freqs):
    import hinf_reference as hr_inf
    A1, B1, C1 = hr_inf.balanced(*K1[:3])
    A2, B2, C2 = hr_inf.balanced(*K2[:3])
    worst = 0.0
    for w in freqs:
        g1 = hr_inf.freq_resp(A1, B1, C1, K1[3], w)
        g2 = hr_inf.freq_resp(A2, B2, C2, K2[3], w)
        worst = max(worst, np.linalg.norm(g1 - g2, 2) / np.linalg.norm(g2, 2))
    return worst


@pytest.mark.parametrize("model_identifier", IDS)
def test_gamma_opt_matches_slycot(model_identifier, reference):
    got = initialized_values(model_identifier, ["gamma_opt", "controller_order"])
    g_opt, order = got["gamma_opt"], got["controller_order"]
    ref = reference[model_identifier]
    assert abs(g_opt / ref["gamma_opt"] - 1) < 5e-3, (g_opt, ref["gamma_opt"])
    assert order == (14 if model_identifier == "CentralizedHinf" else 10)


@pytest.mark.parametrize("model_identifier", IDS)
def test_controller_frequency_response_matches_slycot_at_the_same_gamma(model_identifier, rust_export):
    import halfcar_reference as hr
    import hinf_reference as hr_inf
    A, B, E, C = hr.build_matrices(hr.PARAMS)
    rust = rust_export[FMU_TO_REF[model_identifier]]
    fn = hr_inf.centralized_design if model_identifier == "CentralizedHinf" else hr_inf.decentralized_design
    ref = fn(A, B, C, gamma=rust["gamma"])
    K_rust, K_ref = as_ss(rust["K"]), tuple(ref["K"])
    freqs = np.logspace(-2, 5, 71)
    err = max_relative_difference(K_rust, K_ref, freqs)
    print(f"{model_identifier}: gamma {rust['gamma']:.9g}, max relative |K_rust - K_slycot| on the grid {err:.2e}")
    # Centralized: 2e-9. Decentralized: the SISO controllers of sb10fd and of the Rust synthesis differ by
    # about 3e-5 relative (both check: closed loop stable, norm <= gamma); the SISO problem at gamma =
    # 1.01 x its feedthrough bound spans poles from 1e-2 to 4e8 rad/s, and neither solver resolves it to
    # 1e-6. The decoupler alone agrees to 5e-7. So 1e-6 holds for the centralized design only.
    assert err < (1e-6 if model_identifier == "CentralizedHinf" else 1e-4)


def fmu_bump(model_identifier: str, h: float):
    """HalfCar + controller (cosim.closed_loop), bump at 0.1 s, run for T_RUN + 0.1 s at step h; samples
    every 1e-3 s, as rows (t, x_b, phi, u1, u2, x_f, v_f), the columns of the reference CSVs."""
    time, data = closed_loop(model_identifier, h, t_end=T_RUN + 0.1, every=int(round(1e-3 / h)),
                             plant_params={"bump_time": 0.1})
    assert not data["diverged"], f"{model_identifier} diverged at h = {h}"
    return np.column_stack([time] + [data[n] for n in ("x_b", "phi", "u1", "u2", "x_f", "v_f")])


def reference_trace(model_identifier):
    ref = read_reference(f"hinf/{model_identifier}.csv")
    return np.column_stack([ref[n] for n in ref.dtype.names])


@pytest.mark.parametrize("model_identifier", IDS)
def test_closed_loop_bump_matches_the_continuous_reference(model_identifier):
    sim = fmu_bump(model_identifier, H_STEP)
    ref = reference_trace(model_identifier)
    # reference rows at t = 2.9 + k/1000 (the FMU's t = 0.1 s is the reference's 3.0 s)
    k0 = int(round(SHIFT * 1000))
    ref = ref[k0:k0 + len(sim)]
    assert np.allclose(ref[:, 0] - SHIFT, sim[:, 0], atol=1e-9)
    for col, name in ((1, "x_b"), (2, "phi"), (3, "u1"), (4, "u2")):
        peak = np.max(np.abs(ref[:, col]))
        err = np.max(np.abs(sim[:, col] - ref[:, col]))
        print(f"{model_identifier} {name}: peak {peak:.4e}, max error {err:.3e} ({err / peak:.2e} of peak) at h = {H_STEP}")
        # Both within 1 % at h = 1e-5: the main job's master measures 1.4e-4 of peak for the decentralized
        # loop over the whole run (test_decentralized_hinf_presets_step_within_1_percent), most of it the
        # 1e-4 difference between the Rust and the sb10fd SISO controllers, not sampling.
        limit = 0.01
        assert err <= limit * peak, (name, err, peak)


def test_a_failed_synthesis_refuses_initialization_with_the_reason_logged():
    # k_tf = 0 puts a pole and a zero of the plant at s = 0: no gamma passes the Riccati checks.
    fmu = load("CentralizedHinf")
    name = unique_name("failing")
    s = new_slave(fmu.unzipdir, fmu.md, name=name, logging_on=True)
    mark = LOG.mark()
    try:
        s.setupExperiment(startTime=0.0)
        s.setReal([fmu.vr["k_tf"]], [0.0])
        s.enterInitializationMode()
        with pytest.raises(Exception):
            s.exitInitializationMode()
    finally:
        free(s, terminate=False)
    text = "\n".join(str(r) for r in LOG.since(mark) if r.instance == name)
    print(text)
    assert "H-infinity synthesis failed" in text and "Riccati" in text


# DecentralizedHinf preset: (its SLICOT reference, the largest step of the 1, 2, 5 x 10^k series at which the
# main job with input derivatives keeps x_b, phi, u1, u2 within 1 % of the reference's peak, the next larger).
# Measured (max error of the four over 0 .. 10 s): preset 0 3.4e-3 at 5e-4 s, 2.0e-2 at 1e-3; preset 1 2.5e-3
# at 5e-4, 1.6e-2 at 1e-3; preset 2 2.6e-4 at 1e-6, unstable at 2e-6 (crossover 1.7e5 rad/s).
PRESET_STEP = {0: ("DecentralizedHinf", 5e-4, 1e-3), 1: ("DecentralizedHinf_preset1", 5e-4, 1e-3),
               2: ("DecentralizedHinf_preset2", 1e-6, 2e-6)}


def preset_error(preset: int, reference: str, h: float, tmp_path) -> float:
    """Largest error of x_b, phi, u1, u2 of the main job's run of DecentralizedHinf `preset` at step h against
    the continuous reference, relative to the reference's peak; inf if the run diverged."""
    out = tmp_path / f"preset{preset}_{h:g}"
    command = [str(BINARY), "--controllers", "DecentralizedHinf", "--vehicle", "paper", "--no-open-loop", "--no-roads",
               "--no-plots", "--jobs", "1", "--set", f"DecentralizedHinf.preset={preset}", "--step", repr(h),
               "--out", str(out)]
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:   # the main job reports a diverged run and exits non-zero
        print(run.stdout[-500:], run.stderr[-500:])
        return float("inf")
    sim = np.genfromtxt(out / "DecentralizedHinf.csv", delimiter=",", names=True)
    ref = read_reference(f"hinf/{reference}.csv")
    if sim["time"][-1] < ref["time"][-1] - 1e-9:
        return float("inf")
    errors = [float(np.max(np.abs(np.interp(ref["time"], sim["time"], sim[n]) - ref[n])) / np.max(np.abs(ref[n])))
              for n in ("x_b", "phi", "u1", "u2")]
    return max(errors) if np.all(np.isfinite(errors)) else float("inf")


@pytest.mark.parametrize("preset", sorted(PRESET_STEP))
def test_decentralized_hinf_presets_step_within_1_percent(preset, tmp_path):
    reference, step, larger = PRESET_STEP[preset]
    at_step, beyond = preset_error(preset, reference, step, tmp_path), preset_error(preset, reference, larger, tmp_path)
    print(f"preset {preset}: {at_step:.2e} of peak at {step:g} s, {beyond:.2e} at {larger:g} s")
    assert at_step <= 0.01 < beyond
