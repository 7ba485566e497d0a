"""What the SSP and libcosim tests share: the controllers (discovered), the short bump scenario they
run, and the comparison with the continuous references of tests/reference/controllers/."""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

from .controllers import USABLE_STEP
from .fmi import REPO, controller_reference

PLANT = "HalfCar"

# The short scenario: the front wheel meets the bump at BUMP_TIME instead of 3 s, the run ends at
# T_END. The loop starts at rest and is time invariant, so the continuous reference (bump at 3 s) is
# the same trace shifted by BUMP_TIME - 3 s. 0.58 s after the bump covers the rear wheel's bump
# (0.179 s later) and every controller's peaks (the last one, SequentialPID's x_b, at 0.51 s).
BUMP_TIME = 0.02
T_END = 0.6
REFERENCE_BUMP_TIME = 3.0

SIGNALS = ("x_b", "phi", "u1", "u2")


def _model_description(fmu: Path) -> ET.Element:
    with zipfile.ZipFile(fmu) as archive:
        return ET.fromstring(archive.read("modelDescription.xml"))


def controllers() -> list[str]:
    """Every packaged FMU in fmu/ with outputs u1, u2, other than the plant."""
    found = []
    for path in sorted((REPO / "fmu").glob("*.fmu")):
        root = _model_description(path)
        outputs = {v.get("name") for v in root.iter("ScalarVariable") if v.get("causality") == "output"}
        if root.get("modelName") != PLANT and {"u1", "u2"} <= outputs:
            found.append(root.get("modelName"))
    return found


def has_direct_feedthrough(controller: str) -> bool:
    """True if u1 or u2 depends directly on an input: an input among the `dependencies` of its entry
    in the ModelStructure's Outputs of the packaged FMU (which also lists the states it depends on)."""
    root = _model_description(REPO / "fmu" / f"{controller}.fmu")
    variables = list(root.find("ModelVariables").iter("ScalarVariable"))
    for unknown in root.find("ModelStructure").find("Outputs").iter("Unknown"):
        name = variables[int(unknown.get("index")) - 1].get("name")
        knowns = [variables[int(k) - 1] for k in (unknown.get("dependencies") or "").split()]
        if name in ("u1", "u2") and any(k.get("causality") == "input" for k in knowns):
            return True
    return False


def step_for(controller: str) -> float:
    """The controller's largest usable communication step of test_controllers.py (5 % of the
    continuous loop over 10 s for the sequential master); the smallest one for a controller that
    table does not know yet."""
    return USABLE_STEP.get(controller, min(USABLE_STEP.values()))


def relative_deviation(time, data: dict, controller: str) -> dict:
    """Per signal: (max trace error, peak error), relative to the reference's peak over the run."""
    ref = controller_reference(controller)
    ref_t = ref["time"] - REFERENCE_BUMP_TIME + BUMP_TIME
    keep = (ref_t >= 0.0) & (ref_t <= time[-1] + 1e-12)
    out = {}
    for s in SIGNALS:
        y = np.interp(ref_t[keep], time, data[s])
        peak = np.max(np.abs(ref[s][keep]))
        out[s] = (float(np.max(np.abs(y - ref[s][keep])) / peak), float(np.max(np.abs(data[s])) / peak - 1.0))
    return out


def max_relative_difference(a: dict, b: dict, names=SIGNALS) -> float:
    """max over names of max |a - b| / max |b| (same sample times)."""
    worst = 0.0
    for s in names:
        n = min(len(a[s]), len(b[s]))
        peak = np.max(np.abs(b[s][:n]))
        worst = max(worst, float(np.max(np.abs(a[s][:n] - b[s][:n])) / peak))
    return worst
