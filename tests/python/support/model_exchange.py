"""Model Exchange instances driven through fmpy, and the plant with a controller integrated together by
scipy's solve_ivp (a stand-in for any importer's solver), stopping at the time events the plant
announces (the wheels getting on and off the bump)."""

from __future__ import annotations

from ctypes import c_double

import numpy as np
from fmpy.fmi2 import FMU2Model
from scipy.integrate import solve_ivp

from .cosim import load
from .fmi import CALLBACKS, set_params, unique_name

ME_TOLERANCE = 0.001   # 0.1 % of the peak


METHOD, RTOL = "Radau", 1e-8


def peak_error(time, values, ref_time, ref_values):
    y = np.interp(ref_time, time, values)
    return float(np.max(np.abs(y - ref_values)) / np.max(np.abs(ref_values)))


class MeInstance:
    """One FMU instantiated for Model Exchange and taken to continuous-time mode."""

    def __init__(self, model_identifier: str, params: dict | None = None):
        self.fmu = load(model_identifier)
        self.vr = self.fmu.vr
        self.n = len(self.fmu.md.derivatives)
        self.model = FMU2Model(guid=self.fmu.md.guid, unzipDirectory=self.fmu.unzipdir,
                               modelIdentifier=self.fmu.md.modelExchange.modelIdentifier,
                               instanceName=unique_name(f"me_{model_identifier}"))
        self.model.instantiate(callbacks=CALLBACKS)
        self.model.setupExperiment(startTime=0.0)
        if params:
            set_params(self.model, self.vr, params)
        self.model.enterInitializationMode()
        self.model.exitInitializationMode()
        self.next_event = self.event_update()
        self.model.enterContinuousTimeMode()

    def event_update(self):
        *_, next_defined, next_time = self.model.newDiscreteStates()
        return next_time if next_defined else None

    def set_states(self, z):
        self.model.setContinuousStates((c_double * self.n)(*z), self.n)

    def derivatives(self):
        dx = (c_double * self.n)()
        self.model.getDerivatives(dx, self.n)
        return list(dx)

    def free(self):
        self.model.terminate()
        self.model.freeInstance()


def closed_loop_model_exchange(controller_id: str, t_end: float = 10.0, params: dict | None = None):
    """Plant and controller (its parameters `params`) as ME instances, integrated together by solve_ivp
    (Radau)."""
    plant, ctrl = MeInstance("HalfCar"), MeInstance(controller_id, params)
    try:
        plant_outputs = plant.fmu.variables("output")
        links = [n for n in ctrl.fmu.variables("input") if n in plant_outputs]
        y_refs = [plant.vr[n] for n in links]
        c_in = [ctrl.vr[n] for n in links]
        c_out = [ctrl.vr["u1"], ctrl.vr["u2"]]
        p_in = [plant.vr["u1"], plant.vr["u2"]]
        recorded = [plant.vr[n] for n in ("x_b", "phi")]
        n_p = plant.n

        def connect(t, z):
            for m in (plant.model, ctrl.model):
                m.setTime(t)
            plant.set_states(z[:n_p])
            ctrl.set_states(z[n_p:])
            ctrl.model.setReal(c_in, plant.model.getReal(y_refs))
            u = ctrl.model.getReal(c_out)
            plant.model.setReal(p_in, u)
            return u

        def rhs(t, z):
            connect(t, z)
            return np.array(plant.derivatives() + ctrl.derivatives())

        samples = np.round(np.arange(0.0, t_end + 1e-9, 1e-3), 12)
        z = np.zeros(n_p + ctrl.n)
        t = 0.0
        out_t, out = [], []
        while t < t_end:
            stop = min(plant.next_event or t_end, t_end)
            # the segment's end is always an output point: the next segment starts from it
            inside = np.union1d(samples[(samples >= t) & (samples <= stop)], [stop])
            sol = solve_ivp(rhs, (t, stop), z, method=METHOD, t_eval=inside, rtol=RTOL, atol=1e-13)
            assert sol.success, sol.message
            for k, tk in enumerate(sol.t):
                if out_t and tk <= out_t[-1]:
                    continue
                u = connect(tk, sol.y[:, k])
                out_t.append(tk)
                out.append(list(plant.model.getReal(recorded)) + list(u))
            z, t = sol.y[:, -1], stop
            if plant.next_event is not None and stop == plant.next_event:
                connect(t, z)
                for m in (plant.model, ctrl.model):
                    m.enterEventMode()
                plant.next_event = plant.event_update()
                ctrl.event_update()
                for m in (plant.model, ctrl.model):
                    m.enterContinuousTimeMode()
        data = np.array(out)
        return np.array(out_t), {name: data[:, i] for i, name in enumerate(("x_b", "phi", "u1", "u2"))}
    finally:
        plant.free()
        ctrl.free()
