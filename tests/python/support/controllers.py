"""The controller FMUs the tests know, the communication steps measured on them (the table of
docs/CONTROLLERS.md, asserted by test_controllers.py), and their closed loops compared with the
continuous references of tests/reference/.

- CONVERGED_STEP: a communication step at which the co-simulation reproduces the continuous
  reference: peaks of x_b, phi, u1, u2 within 1 %, each trace within 1 % of its peak;
- USABLE_STEP: the largest step of GRID at which the loop stays within 5 % of the reference over
  the 10 s run; at the next larger step of GRID it does not.
"""

from __future__ import annotations

import json

import numpy as np

from .cosim import closed_loop, load
from .fmi import REFERENCE_DIR, controller_reference

CONTROLLERS = [
    "CentralizedPI",
    "DecentralizedPIInverse",
    "DecentralizedPIStateFeedback",
    "DecentralizedPID",
    "SequentialPID",
]

# The H-infinity FMUs have the same interface (the HalfCar plant parameters; inputs x_b, phi, x_b_ref,
# phi_ref; outputs u1, u2) and the same closed-loop analysis parameters. Their references are
# tests/reference/hinf/ (SLICOT), not designs.json; CONVERGED_STEP, USABLE_STEP stay PI/PID only
# (test_hinf.py checks the H-infinity loops at 1e-5 s over the bump).
HINF_CONTROLLERS = ["CentralizedHinf", "DecentralizedHinf"]
ALL_CONTROLLERS = CONTROLLERS + HINF_CONTROLLERS

# The baselines on the same plant (docs/DESIGNS.md sections 8-10) pass the same generic checks of a
# controller FMU; their designs and loops are tested against tests/reference/baselines/ in
# test_baselines.py. UKF_STC is co-simulation only (no Model Exchange).
BASELINE_CONTROLLERS = ["LQR", "Skyhook", "UKF_STC"]
CHECKED_FMUS = ALL_CONTROLLERS + BASELINE_CONTROLLERS


GRID = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2]

CONVERGED_STEP = {
    "CentralizedPI": 1e-4,
    "DecentralizedPIInverse": 1e-4,
    "DecentralizedPIStateFeedback": 2.5e-6,
    "DecentralizedPID": 2.5e-6,
    "SequentialPID": 2.5e-6,
}

USABLE_STEP = {
    "CentralizedPI": 5e-4,
    "DecentralizedPIInverse": 5e-4,
    "DecentralizedPIStateFeedback": 2e-5,
    "DecentralizedPID": 1e-5,
    "SequentialPID": 1e-5,
}

SIGNALS = ("x_b", "phi", "u1", "u2")


def compared_signals(name: str) -> tuple[str, ...]:
    """The state-feedback law rejects the road exactly in continuous time (C A E = 0): its x_b and
    phi reference is rounding noise (2e-16), so only u1, u2 are compared relatively; what the
    co-simulation leaves in x_b and phi is checked in absolute terms. UKF_STC's x_b and phi are the
    micrometre residue of its sampled super-twisting loop: a master that hands its direct
    feedthrough on one step late (the parallel masters of test_ssp.py, test_libcosim.py) adds a
    delay the design does not know and moves them by tens of per cent, u1, u2 by about 1 %
    (test_baselines.py compares all four with the sequential master, to rounding)."""
    return ("u1", "u2") if name in ("DecentralizedPIStateFeedback", "UKF_STC") else SIGNALS


def deviations(name: str, h: float, t_end: float = 10.0, interpolate: bool = False) -> dict:
    """Per signal: (max trace error / reference peak, peak / reference peak - 1), at step h."""
    every = max(1, int(round(1e-3 / h)))
    time, data = closed_loop(name, h, t_end=t_end, every=every, interpolate=interpolate)
    return deviations_of(name, time, data, t_end)


def deviations_of(name: str, time, data: dict, t_end: float = 10.0) -> dict:
    """`deviations` of samples (time, data) of a run: the trace at the reference's times (the
    samples interpolated linearly), the peak over the samples."""
    ref = controller_reference(name)
    keep = ref["time"] <= t_end + 1e-12
    result = {"diverged": data["diverged"], "data": data, "time": time}
    if data["diverged"]:
        return result
    for s in SIGNALS:
        ref_t, ref_y = ref["time"][keep], ref[s][keep]
        y = np.interp(ref_t, time, data[s])
        peak = np.max(np.abs(ref_y))
        result[s] = (float(np.max(np.abs(y - ref_y)) / peak), float(np.max(np.abs(data[s])) / peak - 1.0))
    return result


def within(dev: dict, tolerance: float, signals) -> bool:
    return not dev["diverged"] and all(abs(dev[s][0]) <= tolerance and abs(dev[s][1]) <= tolerance for s in signals)


def describe(name: str, h: float, dev: dict) -> str:
    if dev["diverged"]:
        return f"{name} at h = {h:g}: diverged"
    return f"{name} at h = {h:g}: " + ", ".join(
        f"{s} trace {dev[s][0]:.2e} peak {dev[s][1]:+.2e}" for s in compared_signals(name))


def compare(name: str, h: float, tolerance: float) -> tuple[dict, bool, str]:
    """The closed loop at step h against the reference: its deviations, whether they are within
    `tolerance` on the compared signals, and their description (printed)."""
    dev = deviations(name, h)
    report = describe(name, h, dev)
    print(report)
    return dev, within(dev, tolerance, compared_signals(name)), report


def designs() -> dict:
    return json.loads((REFERENCE_DIR / "controllers" / "designs.json").read_text())["designs"]


def initialized_values(name: str, names: list[str], params: dict | None = None) -> dict:
    """Values of `names` after initialization with `params` (Real, Integer or Boolean)."""
    fmu = load(name)
    md_vars = {v.name: v for v in fmu.md.modelVariables}
    s = fmu.slave(name)
    try:
        s.setupExperiment(startTime=0.0)
        for key, value in (params or {}).items():
            if isinstance(value, bool):
                s.setBoolean([fmu.vr[key]], [value])
            else:
                s.setReal([fmu.vr[key]], [float(value)])
        s.enterInitializationMode()
        s.exitInitializationMode()
        out = {}
        for n in names:
            if md_vars[n].type == "Integer":
                out[n] = s.getInteger([fmu.vr[n]])[0]
            else:
                out[n] = s.getReal([fmu.vr[n]])[0]
        return out
    finally:
        s.terminate()
        s.freeInstance()
