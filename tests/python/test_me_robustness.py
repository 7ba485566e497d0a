"""Model Exchange as importers other than fmpy's simulate_fmu run it (docs/SSP_AND_IMPORTERS.md).

1. An integrator that is restarted only when the FMU asks for it. fmusim (Reference FMUs) re-initializes
   CVode after an event only if fmi2NewDiscreteStates reports nominalsOfContinuousStatesChanged or
   valuesOfContinuousStatesChanged (FMI2MESimulation.c), and calls CVode in CV_NORMAL mode, whose
   internal steps run past the requested time. Over the 3 s at rest before the bump CVode's step grows
   to seconds, so without a restart at the bump one internal step jumps over the 30 ms bump and x_b
   stays 0 for the whole run. The plant's nominals are the peaks of its response per road segment, so
   they change at every bump event and the FMU reports it. `cvode_like_fmusim` is that importer loop,
   driven by fmpy's own CVode wrapper (fmpy.sundials.CVodeSolver).
2. Controller states of 1e-7 .. 1e-6 (the PID filter and integrator states): with the default nominal
   1 an importer's absolute tolerance rtol * 1 swamps them. The controllers' nominals are the states'
   peaks in their continuous closed loop over the default bump. Each controller alone, driven by the
   continuous reference's x_b(t), phi(t) held over each output interval, in Model Exchange (fmpy CVode,
   rtol 1e-8) against co-simulation with the same held inputs (exact for held inputs): u1, u2 within
   0.1 % of their peak.
"""

from __future__ import annotations

from ctypes import POINTER, addressof, c_double, cast, sizeof

import numpy as np
import pytest

from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.sundials import CVodeSolver

from support.controllers import ALL_CONTROLLERS, compared_signals
from support.cosim import load
from support.fmi import CALLBACKS, controller_reference, read_reference, unique_name
from support.model_exchange import ME_TOLERANCE, MeInstance

BUMP_EVENTS = 4   # front on, front off, rear on, rear off


class _NoInput:
    def apply(self, *args, **kwargs):
        pass

    def nextEvent(self, time):
        return float("inf")


def cvode_like_fmusim(model_identifier: str, rtol: float, t_end: float, interval: float, outputs):
    """fmusim's Model Exchange loop (FMI2MESimulation.c, Reference FMUs v0.0.39): CVode (BDF, dense
    LU, atol = rtol * nominal) stepped to each output point or time event, re-initialized after an
    event only when the FMU reports changed nominals or state values. Returns (time, values, events,
    restarts)."""
    fmu = load(model_identifier)
    md = fmu.md
    n = len(md.derivatives)
    model = FMU2Model(guid=md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName=unique_name(f"fmusim_{model_identifier}"))
    model.instantiate(callbacks=CALLBACKS)
    vrs = [fmu.vr[o] for o in outputs]
    try:
        model.setupExperiment(tolerance=rtol, startTime=0.0)
        model.enterInitializationMode()
        model.exitInitializationMode()
        *_, next_defined, next_time = model.newDiscreteStates()
        model.enterContinuousTimeMode()
        solver = CVodeSolver(nx=n, nz=0, get_x=model.getContinuousStates, set_x=model.setContinuousStates,
                             get_dx=model.getDerivatives, get_z=model.getEventIndicators,
                             get_nominals=model.getNominalsOfContinuousStates, set_time=model.setTime,
                             input=_NoInput(), startTime=0.0, relativeTolerance=rtol, maxNumSteps=100_000)
        time, k, events, restarts = 0.0, 0, 0, 0
        out_t, out = [0.0], [model.getReal(vrs)]
        while time < t_end - 1e-12:
            target = min((k + 1) * interval, t_end)
            event = next_defined and next_time <= target + 1e-12
            if event:
                target = next_time
            _, _, time = solver.step(time, target)
            model.setTime(time)
            if abs(time - (k + 1) * interval) < 1e-12:
                k += 1
            out_t.append(time)
            out.append(model.getReal(vrs))
            if event:
                events += 1
                model.enterEventMode()
                _, _, nominals_changed, values_changed, next_defined, next_time = model.newDiscreteStates()
                model.enterContinuousTimeMode()
                if nominals_changed or values_changed:
                    solver.reset(time)
                    restarts += 1
        del solver
        model.terminate()
        return np.array(out_t), np.array(out), events, restarts
    finally:
        model.freeInstance()


def peak_error(time, values, ref_time, ref_values):
    y = np.interp(ref_time, time, values)
    return float(np.max(np.abs(y - ref_values)) / np.max(np.abs(ref_values)))


@pytest.mark.parametrize("rtol", [1e-4, 1e-6])
def test_an_integrator_restarted_only_when_the_fmu_asks_still_sees_the_bump(rtol):
    ref = read_reference("open_loop_bump.csv")
    time, values, events, restarts = cvode_like_fmusim("HalfCar", rtol, 10.0, 1e-3, ("x_b", "phi"))
    assert events == BUMP_EVENTS
    assert restarts == BUMP_EVENTS, "the nominals change at every bump event"
    for i, name in enumerate(("x_b", "phi")):
        error = peak_error(time, values[:, i], ref["time"], ref[name])
        print(f"fmusim-like CVode rtol {rtol:g}: {name} peak {np.max(np.abs(values[:, i])):.4g}, "
              f"max error {error:.2e} of the reference peak")
        # CVode keeps the absolute tolerances it was set up with (CVodeReInit does not re-read them):
        # rtol x the nominals at the start, the peaks of the run (x_b 6.16 mm), so its error follows
        # rtol: 9.6e-4 (x_b), 7.7e-4 (phi) at 1e-4; 1.2e-5, 1.5e-5 at 1e-6. Nominals of 1 at the start
        # (atol 1e-4 m on a 6 mm peak) give 8.7e-4 .. 2.5e-2 for rtol 0.9e-4 .. 2e-4, erratic in
        # rtol (the two constant-zero lag states scale CVode's RMS error norm by sqrt(8/10), the
        # same as rtol x 1.118 on 8 states); an integrator that steps over the bump gives 1
        assert error < (3e-3 if rtol > 1e-5 else 1e-4), (name, error)


def test_the_plant_reports_changed_nominals_at_every_bump_event_and_not_otherwise():
    fmu = load("HalfCar")
    md = fmu.md
    model = FMU2Model(guid=md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName=unique_name("nominals"))
    model.instantiate(callbacks=CALLBACKS)
    n = len(md.derivatives)
    nominals = (c_double * n)()
    try:
        model.setupExperiment(startTime=0.0)
        model.enterInitializationMode()
        model.exitInitializationMode()
        _, _, changed, values_changed, defined, t_next = model.newDiscreteStates()
        model.getNominalsOfContinuousStates(nominals, n)
        at_rest = list(nominals)
        assert changed and not values_changed, "the change from FMI's default nominal 1"
        seen = []
        while defined:
            model.enterEventMode()
            model.setTime(t_next)
            _, _, changed, values_changed, defined, t_next_new = model.newDiscreteStates()
            assert not values_changed
            model.getNominalsOfContinuousStates(nominals, n)
            seen.append((changed, list(nominals)))
            t_next = t_next_new
        assert [c for c, _ in seen] == [True] * BUMP_EVENTS
        # at rest before the bump each state's nominal is its peak over the whole run: the largest
        # of the segments' (an importer that reads the nominals only once gets tolerances on the
        # scale of the response); the lag states, 0 without the lag, keep 1
        for i in range(n):
            largest = max(nom[i] for _, nom in seen)
            assert abs(at_rest[i] - largest) <= 1e-12 * largest, (i, at_rest[i], largest)
        assert at_rest[8:] == [1.0, 1.0], at_rest
        x_b = [i for i, u in enumerate(md.derivatives) if u.variable.derivative.name == "x_b"][0]
        # on the bump the body's heave scale is millimetres (peak 6.16 mm over the whole run)
        assert all(1e-4 < nom[x_b] < 1e-2 for _, nom in seen), [nom[x_b] for _, nom in seen]
        assert abs(at_rest[x_b] - 6.16e-3) < 0.01e-3, at_rest[x_b]
        # the event iteration converges: a second call at the same time changes nothing
        _, _, changed, *_ = model.newDiscreteStates()
        assert not changed
    finally:
        model.terminate()
        model.freeInstance()


class _Stacked:
    """Plant and controller as Model Exchange instances, their states stacked [plant; controller], the
    controller's inputs connected to the plant outputs of the same name and u1, u2 back to the plant,
    as the callbacks fmpy's CVodeSolver takes."""

    def __init__(self, controller: str, unit_nominals: bool = False):
        self.plant, self.ctrl = MeInstance("HalfCar"), MeInstance(controller)
        plant_outputs = self.plant.fmu.variables("output")
        links = [n for n in self.ctrl.fmu.variables("input") if n in plant_outputs]
        self.y, self.c_in = [self.plant.vr[n] for n in links], [self.ctrl.vr[n] for n in links]
        self.c_out, self.p_in = [self.ctrl.vr["u1"], self.ctrl.vr["u2"]], [self.plant.vr["u1"], self.plant.vr["u2"]]
        self.np, self.nc = self.plant.n, self.ctrl.n
        self.unit_nominals = unit_nominals

    def _split(self, pointer):
        second = cast(addressof(pointer.contents) + sizeof(c_double) * self.np, POINTER(c_double))
        return pointer, second

    def set_time(self, t):
        self.plant.model.setTime(t)
        self.ctrl.model.setTime(t)

    def connect(self):
        self.ctrl.model.setReal(self.c_in, self.plant.model.getReal(self.y))
        u = self.ctrl.model.getReal(self.c_out)
        self.plant.model.setReal(self.p_in, u)
        return u

    def get_x(self, x, n):
        a, b = self._split(x)
        self.plant.model.getContinuousStates(a, self.np)
        self.ctrl.model.getContinuousStates(b, self.nc)

    def set_x(self, x, n):
        a, b = self._split(x)
        self.plant.model.setContinuousStates(a, self.np)
        self.ctrl.model.setContinuousStates(b, self.nc)

    def get_dx(self, dx, n):
        self.connect()
        a, b = self._split(dx)
        self.plant.model.getDerivatives(a, self.np)
        self.ctrl.model.getDerivatives(b, self.nc)

    def get_nominals(self, x, n):
        a, b = self._split(x)
        self.plant.model.getNominalsOfContinuousStates(a, self.np)
        self.ctrl.model.getNominalsOfContinuousStates(b, self.nc)
        if self.unit_nominals:
            for i in range(n):
                x[i] = 1.0

    def free(self):
        self.plant.free()
        self.ctrl.free()


def closed_loop_cvode(controller: str, rtol: float, t_end: float, unit_nominals: bool = False):
    """The closed loop integrated by CVode (fmpy.sundials, atol = rtol * the FMUs' nominals), stopping
    and restarting at the plant's time events; samples x_b, phi, u1, u2 every 1 ms."""
    loop = _Stacked(controller, unit_nominals)
    try:
        solver = CVodeSolver(nx=loop.np + loop.nc, nz=0, get_x=loop.get_x, set_x=loop.set_x, get_dx=loop.get_dx,
                             get_z=None, get_nominals=loop.get_nominals, set_time=loop.set_time, input=_NoInput(),
                             startTime=0.0, relativeTolerance=rtol, maxNumSteps=1_000_000)
        recorded = [loop.plant.vr[n] for n in ("x_b", "phi")]
        out_t, out = [0.0], [[0.0] * 4]
        time, k = 0.0, 0
        while time < t_end - 1e-12:
            target = min((k + 1) * 1e-3, t_end)
            event = loop.plant.next_event is not None and loop.plant.next_event <= target + 1e-12
            if event:
                target = loop.plant.next_event
            _, _, time = solver.step(time, target)
            loop.set_time(time)
            u = loop.connect()
            if abs(time - (k + 1) * 1e-3) < 1e-12:
                k += 1
                out_t.append(time)
                out.append(list(loop.plant.model.getReal(recorded)) + list(u))
            if event:
                for m in (loop.plant.model, loop.ctrl.model):
                    m.enterEventMode()
                loop.plant.next_event = loop.plant.event_update()
                loop.ctrl.event_update()
                for m in (loop.plant.model, loop.ctrl.model):
                    m.enterContinuousTimeMode()
                solver.reset(time)
        del solver
        data = np.array(out)
        return np.array(out_t), {s: data[:, i] for i, s in enumerate(("x_b", "phi", "u1", "u2"))}
    finally:
        loop.free()


@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_closed_loop_with_cvode_at_rtol_1e8_matches_the_continuous_reference(name):
    t_end = 4.5
    time, data = closed_loop_cvode(name, 1e-8, t_end)
    ref = controller_reference(name)
    upto = ref["time"] <= t_end + 1e-9
    for signal in compared_signals(name):
        error = peak_error(time, data[signal], ref["time"][upto], ref[signal][upto])
        print(f"{name} ME closed loop, CVode rtol 1e-8, FMU nominals: {signal} max error {error:.2e} of peak")
        assert error < ME_TOLERANCE, (signal, error)


class _Input:
    """The continuous reference's x_b(t), phi(t), linear between its 1 ms samples."""

    def __init__(self, name: str):
        ref = controller_reference(name)
        self.t, self.x_b, self.phi = ref["time"], ref["x_b"], ref["phi"]

    def __call__(self, time: float):
        return [float(np.interp(time, self.t, self.x_b)), float(np.interp(time, self.t, self.phi))]


def controller_alone_cvode(name: str, rtol: float, t0: float, t_end: float, unit_nominals: bool = False):
    """The controller FMU alone in Model Exchange, its inputs x_b, phi the continuous reference's,
    evaluated at every right-hand side call, integrated by CVode (fmpy.sundials, atol = rtol * nominal);
    u1, u2 at every 1 ms knot of the input."""
    ctrl = MeInstance(name)
    signal = _Input(name)
    inputs = [ctrl.vr["x_b"], ctrl.vr["phi"]]
    outputs = [ctrl.vr["u1"], ctrl.vr["u2"]]
    clock = [t0]

    def set_time(t):
        clock[0] = t
        ctrl.model.setTime(t)

    def get_dx(dx, n):
        ctrl.model.setReal(inputs, signal(clock[0]))
        ctrl.model.getDerivatives(dx, n)

    def get_nominals(x, n):
        ctrl.model.getNominalsOfContinuousStates(x, n)
        if unit_nominals:
            for i in range(n):
                x[i] = 1.0

    try:
        ctrl.model.setTime(t0)
        solver = CVodeSolver(nx=ctrl.n, nz=0, get_x=ctrl.model.getContinuousStates,
                             set_x=ctrl.model.setContinuousStates, get_dx=get_dx, get_z=None,
                             get_nominals=get_nominals, set_time=set_time, input=_NoInput(), startTime=t0,
                             relativeTolerance=rtol, maxNumSteps=1_000_000)
        knots = np.round(np.arange(t0, t_end + 5e-4, 1e-3), 12)
        out = []
        for k, tk in enumerate(knots):
            if k:
                solver.step(knots[k - 1], tk)
            set_time(tk)
            ctrl.model.setReal(inputs, signal(tk))
            out.append(ctrl.model.getReal(outputs))
        del solver
        return knots, np.array(out)
    finally:
        ctrl.free()


def controller_alone_cosimulation(name: str, t0: float, t_end: float):
    """The same inputs in co-simulation: set at every knot with their slope to the next
    (fmi2SetRealInputDerivatives), which the FMU integrates exactly (a first-order ramp)."""
    fmu = load(name)
    slave = fmu.slave("cs_ramp")
    signal = _Input(name)
    vr = fmu.vr
    inputs, outputs = [vr["x_b"], vr["phi"]], [vr["u1"], vr["u2"]]
    knots = np.round(np.arange(t0, t_end + 5e-4, 1e-3), 12)
    try:
        slave.setupExperiment(startTime=t0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        out = []
        for k, tk in enumerate(knots):
            now = signal(tk)
            slave.setReal(inputs, now)
            out.append(slave.getReal(outputs))
            if k + 1 < len(knots):
                h = knots[k + 1] - tk
                slopes = [(b - a) / h for a, b in zip(now, signal(knots[k + 1]))]
                slave.setRealInputDerivatives(inputs, [1, 1], slopes)
                slave.doStep(tk, h)
        return knots, np.array(out)
    finally:
        slave.terminate()
        slave.freeInstance()


@pytest.mark.parametrize("name", [c for c in ALL_CONTROLLERS if c != "DecentralizedPIStateFeedback"])
def test_controller_model_exchange_at_rtol_1e8_matches_its_exact_cosimulation(name):
    t0, t_end = 2.95, 4.0
    _, me = controller_alone_cvode(name, 1e-8, t0, t_end)
    _, cs = controller_alone_cosimulation(name, t0, t_end)
    for i, signal in enumerate(("u1", "u2")):
        peak = float(np.max(np.abs(cs[:, i])))
        error = float(np.max(np.abs(me[:, i] - cs[:, i]))) / peak
        print(f"{name} alone, ME (CVode rtol 1e-8, FMU nominals) vs exact CS: {signal} {error:.2e} of peak {peak:.4g}")
        assert error < 1e-3, (signal, error)
