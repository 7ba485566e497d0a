"""A small fmpy co-simulation master: HalfCar plus a controller FMU, connected by variable name.

At each communication point t = k h:
    plant outputs -> controller inputs (every controller input named like a plant output)
    controller outputs (direct feedthrough) -> plant inputs (u1, u2)
    record; then both FMUs step from t to t + h.
The same loop as the Rust master of the main job (src/master/mod.rs).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference

from conftest import CALLBACKS, REPO, initialize, unique_name

RECORDED = ("x_b", "phi", "u1", "u2", "x_f", "v_f")


@dataclass
class LoadedFmu:
    path: Path
    unzipdir: str
    md: object

    @property
    def vr(self) -> dict[str, int]:
        return {v.name: v.valueReference for v in self.md.modelVariables}

    def variables(self, causality: str) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def slave(self, prefix: str) -> FMU2Slave:
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName=unique_name(prefix))
        s.instantiate(callbacks=CALLBACKS, loggingOn=False)
        return s


_CACHE: dict[str, LoadedFmu] = {}


def load(model_identifier: str) -> LoadedFmu:
    """fmu/<Id>.fmu, unzipped once per test session."""
    if model_identifier not in _CACHE:
        path = REPO / "fmu" / f"{model_identifier}.fmu"
        assert path.is_file(), f"{path} missing: run `cargo build --release` first"
        unzipdir = fmpy.extract(str(path))
        _CACHE[model_identifier] = LoadedFmu(path, unzipdir, read_model_description(unzipdir))
    return _CACHE[model_identifier]


def closed_loop(controller_id: str | None, h: float, t_end: float = 10.0, every: int = 1,
                plant_params: dict | None = None, controller_params: dict | None = None,
                recorded: tuple[str, ...] = RECORDED, interpolate: bool = False):
    """Runs the bump with HalfCar and the controller (None: the plant alone); returns
    (time, {name: samples}) of the plant variables `recorded` (the first one must be x_b).

    interpolate: also pass first derivatives along every connection (fmi2GetRealOutputDerivatives
    -> fmi2SetRealInputDerivatives), so each FMU sees its inputs as ramps over the step instead of
    holds (first-order extrapolation; canInterpolateInputs of both FMUs).

    Samples are taken every `every` steps. A run that blows up (non-finite or > 1e6 m) stops early
    and returns what it has, with 'diverged' = True."""
    if controller_id is None:
        return _open_loop(h, t_end, every, plant_params, recorded)
    plant_fmu, ctrl_fmu = load("HalfCar"), load(controller_id)
    pvr, cvr = plant_fmu.vr, ctrl_fmu.vr
    plant, ctrl = plant_fmu.slave("plant"), ctrl_fmu.slave(controller_id)
    try:
        for s, vr, params in ((plant, pvr, plant_params), (ctrl, cvr, controller_params)):
            initialize(s, vr, params, stop=None)
        plant_outputs = plant_fmu.variables("output")
        links = [name for name in ctrl_fmu.variables("input") if name in plant_outputs]
        forces = [name for name in ctrl_fmu.variables("output") if name in ("u1", "u2")]
        assert forces == ["u1", "u2"], forces
        # Raw fmi2GetReal/fmi2SetReal on preallocated ctypes arrays: the same calls FMU2Slave
        # makes, without building new arrays at every communication point.
        def refs(vr, names):
            return (fmi2ValueReference * len(names))(*[vr[n] for n in names])

        y_refs, c_in = refs(pvr, links), refs(cvr, links)
        c_out, p_in = refs(cvr, forces), refs(pvr, forces)
        rec = refs(pvr, recorded)
        y = (fmi2Real * len(links))()
        u = (fmi2Real * 2)()
        dy = (fmi2Real * len(links))()
        du = (fmi2Real * 2)()
        ones_y = (fmi2Integer * len(links))(*([1] * len(links)))
        ones_u = (fmi2Integer * 2)(1, 1)
        r = (fmi2Real * len(recorded))()
        pc, cc = plant.component, ctrl.component
        n = int(round(t_end / h))
        times, rows = [], []
        diverged = False
        for k in range(n + 1):
            t = k * h
            plant.fmi2GetReal(pc, y_refs, len(links), y)
            ctrl.fmi2SetReal(cc, c_in, len(links), y)
            if interpolate:
                plant.fmi2GetRealOutputDerivatives(pc, y_refs, len(links), ones_y, dy)
                ctrl.fmi2SetRealInputDerivatives(cc, c_in, len(links), ones_y, dy)
            ctrl.fmi2GetReal(cc, c_out, 2, u)
            plant.fmi2SetReal(pc, p_in, 2, u)
            if interpolate:
                ctrl.fmi2GetRealOutputDerivatives(cc, c_out, 2, ones_u, du)
                plant.fmi2SetRealInputDerivatives(pc, p_in, 2, ones_u, du)
            if k % every == 0 or k == n:
                plant.fmi2GetReal(pc, rec, len(recorded), r)
                row = list(r)
                times.append(t)
                rows.append(row)
                if not np.all(np.isfinite(row)) or abs(row[0]) > 1e6:
                    diverged = True
                    break
            if k == n:
                break
            plant.fmi2DoStep(pc, t, h, fmi2True)
            ctrl.fmi2DoStep(cc, t, h, fmi2True)
        data = {name: np.array([r[i] for r in rows]) for i, name in enumerate(recorded)}
        data["diverged"] = diverged
        return np.array(times), data
    finally:
        for s in (plant, ctrl):
            s.freeInstance()


def _open_loop(h: float, t_end: float, every: int, plant_params: dict | None, recorded: tuple[str, ...]):
    """The plant alone over the bump, sampled like closed_loop."""
    plant_fmu = load("HalfCar")
    pvr = plant_fmu.vr
    plant = plant_fmu.slave("plant")
    try:
        initialize(plant, pvr, plant_params, stop=None)
        rec = (fmi2ValueReference * len(recorded))(*[pvr[n] for n in recorded])
        r = (fmi2Real * len(recorded))()
        pc = plant.component
        n = int(round(t_end / h))
        times, rows = [], []
        for k in range(n + 1):
            t = k * h
            if k % every == 0 or k == n:
                plant.fmi2GetReal(pc, rec, len(recorded), r)
                times.append(t)
                rows.append(list(r))
            if k == n:
                break
            plant.fmi2DoStep(pc, t, h, fmi2True)
        data = {name: np.array([r[i] for r in rows]) for i, name in enumerate(recorded)}
        data["diverged"] = False
        return np.array(times), data
    finally:
        plant.freeInstance()
