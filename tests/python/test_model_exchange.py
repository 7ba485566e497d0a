"""FMI 2.0 Model Exchange in the same FMUs: the importer's own solver integrates the plant, and
the plant and a controller together, with no communication step at all.

- HalfCar alone: fmpy's simulate_fmu with CVode against the independent open-loop reference.
- HalfCar + controller: both FMUs as Model Exchange instances, their continuous states stacked and
  integrated by scipy's solve_ivp (a stand-in for any importer's solver), stopping at the time
  events the plant announces (the wheels getting on and off the bump). The result matches the
  continuous closed-loop reference of tests/reference/controllers/ (tests/reference/hinf/ for the
  H-infinity controllers), which no co-simulation at a practical step does for the high-gain
  controllers.
"""

from __future__ import annotations

from ctypes import c_double

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Model

from conftest import CALLBACKS, controller_reference, read_reference, unique_name
from cosim import load
from test_controllers import ALL_CONTROLLERS, compared_signals

ME_TOLERANCE = 0.001   # 0.1 % of the peak


def me_tolerance(name: str) -> float:
    """DecentralizedHinf: its SLICOT reference is a different controller, not a more accurate one. The two
    SISO syntheses agree only to about 3e-5 relative (as much as double precision determines with
    Wu = 1e-11), and that leaks the undamped front-wheel oscillation into x_b and phi: the continuous
    loops differ by 0.83 % of peak (test_hinf.py), and this test measures 0.83 % in x_b and phi, 0.2 % in
    u1, u2. So it is held to 1 % of peak (no sampling error here), not 0.1 %. (CentralizedHinf,
    whose controllers agree to 2e-9, meets the 0.1 %.)"""
    return 0.01 if name == "DecentralizedHinf" else ME_TOLERANCE
METHOD, RTOL = "Radau", 1e-8


def peak_error(time, values, ref_time, ref_values):
    y = np.interp(ref_time, time, values)
    return float(np.max(np.abs(y - ref_values)) / np.max(np.abs(ref_values)))


def test_halfcar_model_exchange_with_cvode_matches_the_open_loop_reference():
    # fmpy sets CVode's absolute tolerance to rtol x the nominal 1 of every state, so at rtol 1e-6 a
    # 6 mm peak is held to about 1e-3 of itself: the answer then moves with CVode's step sequence
    # (0.03 to 0.14 % of the peak of phi for the same right-hand side with 8 or 10 states); at
    # rtol 1e-7 it is 3e-5.
    ref = read_reference("open_loop_bump.csv")
    result = simulate_fmu(str(load("HalfCar").path), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-7, stop_time=10.0, output_interval=1e-3, output=["x_b", "phi"])
    for name in ("x_b", "phi"):
        error = peak_error(result["time"], result[name], ref["time"], ref[name])
        print(f"HalfCar ME (CVode, rtol 1e-7) {name}: max error {error:.2e} of peak")
        assert error < ME_TOLERANCE


class MeInstance:
    """One FMU instantiated for Model Exchange and taken to continuous-time mode."""

    def __init__(self, model_identifier: str):
        self.fmu = load(model_identifier)
        self.vr = self.fmu.vr
        self.n = len(self.fmu.md.derivatives)
        self.model = FMU2Model(guid=self.fmu.md.guid, unzipDirectory=self.fmu.unzipdir,
                               modelIdentifier=self.fmu.md.modelExchange.modelIdentifier,
                               instanceName=unique_name(f"me_{model_identifier}"))
        self.model.instantiate(callbacks=CALLBACKS)
        self.model.setupExperiment(startTime=0.0)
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


def test_time_events_are_announced_where_the_wheels_meet_the_bump():
    plant = MeInstance("HalfCar")
    try:
        events = [plant.next_event]
        while events[-1] is not None:
            plant.model.enterEventMode()
            plant.model.setTime(events[-1])
            events.append(plant.event_update())
        wheelbase_delay = (1.271 + 1.71299) / (60 / 3.6)
        expected = [3.0, 3.03, 3.0 + wheelbase_delay, 3.03 + wheelbase_delay, None]
        assert events[:-1] == pytest.approx(expected[:-1], abs=1e-12) and events[-1] is None
    finally:
        plant.free()


def closed_loop_model_exchange(controller_id: str, t_end: float = 10.0):
    """Plant and controller as ME instances, integrated together by solve_ivp (Radau)."""
    plant, ctrl = MeInstance("HalfCar"), MeInstance(controller_id)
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


@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_closed_loop_in_model_exchange_matches_the_continuous_reference(name):
    time, data = closed_loop_model_exchange(name)
    ref = controller_reference(name)
    for signal in compared_signals(name):
        error = peak_error(time, data[signal], ref["time"], ref[signal])
        print(f"{name} ME {signal}: max error {error:.2e} of peak")
        assert error < me_tolerance(name), (signal, error)
