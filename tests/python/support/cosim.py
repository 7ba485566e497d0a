"""A small fmpy co-simulation master: HalfCar plus a controller FMU, connected by variable name.

At each communication point t = k h:
    y = plant outputs -> controller inputs (every controller input named like a plant output)
    u = controller outputs (direct feedthrough) -> plant inputs (u1, u2)
    interpolate=True, on each connection whose producer declares maxOutputDerivativeOrder >= 1
    and whose consumer declares canInterpolateInputs:
        dy/dt (fmi2GetRealOutputDerivatives of the plant, which now has u) -> controller
        du/dt (of the controller, which now has dy/dt) -> plant   (fmi2SetRealInputDerivatives)
    record; then both FMUs step from t to t + h.
The same calls in the same order as the Rust master of the main job (src/master/mod.rs), so both
give the same numbers to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference

from .fmi import CALLBACKS, REPO, initialize, unique_name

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


def interpolates(producer: LoadedFmu, consumer: LoadedFmu) -> bool:
    """A connection carries first-order derivatives: the producer gives them and the consumer
    takes them (the modelDescriptions' CoSimulation attributes)."""
    return producer.md.coSimulation.maxOutputDerivativeOrder >= 1 and consumer.md.coSimulation.canInterpolateInputs


def closed_loop(controller_id: str | None, h: float, t_end: float = 10.0, every: int = 1,
                plant_params: dict | None = None, controller_params: dict | None = None,
                recorded: tuple[str, ...] = RECORDED, interpolate: bool = False):
    """Runs the bump with HalfCar and the controller (None: the plant alone); returns
    (time, {name: samples}) of the plant variables `recorded` (the first one must be x_b).

    interpolate: pass first derivatives along every connection where both FMUs declare them
    (module docs), so each FMU integrates its inputs as ramps over the step instead of holds; the
    sampling error of the loop is then second order in h instead of first.

    Samples are taken every `every` steps. A run that blows up (non-finite or > 1e6 m) stops early
    and returns what it has, with 'diverged' = True."""
    if controller_id is None:
        return _open_loop(h, t_end, every, plant_params, recorded)
    plant_fmu, ctrl_fmu = load("HalfCar"), load(controller_id)
    pvr, cvr = plant_fmu.vr, ctrl_fmu.vr
    ramp_to_controller = interpolate and interpolates(plant_fmu, ctrl_fmu)
    ramp_to_plant = interpolate and interpolates(ctrl_fmu, plant_fmu)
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
            ctrl.fmi2GetReal(cc, c_out, 2, u)
            plant.fmi2SetReal(pc, p_in, 2, u)
            # fmi2SetReal ends an input's ramp: derivatives go after the values.
            if ramp_to_controller:
                plant.fmi2GetRealOutputDerivatives(pc, y_refs, len(links), ones_y, dy)
                ctrl.fmi2SetRealInputDerivatives(cc, c_in, len(links), ones_y, dy)
            if ramp_to_plant:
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


# The plant outputs the main job's table is computed from (src/master/mod.rs, Summary).
TABLE_SIGNALS = ("x_b", "phi", "u1", "u2", "a_b", "suspension_deflection_front", "suspension_deflection_rear",
                 "tyre_deflection_front", "tyre_deflection_rear", "v_b", "phi_dot", "v_f", "v_r", "x_f")
GRAVITY = 9.81


def plant_default(name: str) -> float:
    """The start value of a HalfCar parameter in its modelDescription."""
    return float(next(v for v in load("HalfCar").md.modelVariables if v.name == name).start)


def table_figures(time: np.ndarray, d: dict, end: float) -> dict:
    """The figures of the main job's table (the definitions of `halfcar --help`) from samples of
    TABLE_SIGNALS at every communication point, for the plant's default parameters."""
    b1, b2 = plant_default("b1"), plant_default("b2")
    power = np.abs(d["u1"] * (d["v_b"] - b1 * d["phi_dot"] - d["v_f"])) + \
        np.abs(d["u2"] * (d["v_b"] + b2 * d["phi_dot"] - d["v_r"]))

    def peak(x):
        i = int(np.argmax(np.abs(x)))
        return float(abs(x[i])), float(time[i])

    peak_x_b, peak_x_b_time = peak(d["x_b"])
    peak_phi, peak_phi_time = peak(d["phi"])
    peak_power, peak_power_time = peak(power)
    over = time[np.abs(d["x_b"]) > 0.02 * peak_x_b]
    window = time >= end - 1.0
    m_b, m_wf, m_wr = plant_default("m_b"), plant_default("m_wf"), plant_default("m_wr")
    return {
        "steps": len(time) - 1,
        "end_time": float(time[-1]),
        "peak_x_b": peak_x_b, "peak_x_b_time": peak_x_b_time,
        "peak_phi": peak_phi, "peak_phi_time": peak_phi_time,
        "rms_x_b": float(np.sqrt(np.mean(d["x_b"] ** 2))),
        "rms_phi": float(np.sqrt(np.mean(d["phi"] ** 2))),
        "peak_u1": peak(d["u1"])[0], "peak_u2": peak(d["u2"])[0],
        "peak_power": peak_power, "peak_power_time": peak_power_time,
        "settling_time": float(over.max()) if len(over) else 0.0,
        "peak_suspension_travel_front": peak(d["suspension_deflection_front"])[0],
        "peak_suspension_travel_rear": peak(d["suspension_deflection_rear"])[0],
        "peak_tyre_extension_front": float(d["tyre_deflection_front"].max()),
        "peak_tyre_extension_rear": float(d["tyre_deflection_rear"].max()),
        "static_tyre_deflection_front": (m_b * GRAVITY * b2 / (b1 + b2) + m_wf * GRAVITY) / plant_default("k_tf"),
        "static_tyre_deflection_rear": (m_b * GRAVITY * b1 / (b1 + b2) + m_wr * GRAVITY) / plant_default("k_tr"),
        "peak_a_b": peak(d["a_b"])[0],
        "rms_a_b": float(np.sqrt(np.mean(d["a_b"] ** 2))),
        "peak_x_f": peak(d["x_f"])[0],
        "end_x_f": float(np.max(np.abs(d["x_f"][window]))),
        "end_u1": float(np.max(np.abs(d["u1"][window]))),
    }


def default_step(model_identifier: str) -> float:
    """The DefaultExperiment stepSize of a packaged FMU."""
    return float(load(model_identifier).md.defaultExperiment.stepSize)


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
