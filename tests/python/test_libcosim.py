"""libcosimpy (the Open Simulation Platform's libcosim, C++): a second, independent importer.

How libcosim's fixed-step algorithm runs a system (libcosim fixed_step_algorithm.cpp and
slave_simulator.cpp): in initialization mode it transfers every connection N times (N = number of
slaves), which resolves the controller's feedthrough at t = 0; then at each step every slave, in
parallel on a thread pool, sets its cached inputs, calls doStep(t, h) and reads its outputs; only
after all have stepped are the outputs copied to the connected inputs. That is a parallel (Jacobi)
master, like fmpy's SSP master (tests/python/support/jacobi.py): the plant steps with
u = C xc(t_k) + D y(t_{k-1}), where tests/python/support/cosim.py (sequential) uses D y(t_k). No
configuration of libcosim gives the sequential loop: the order step-all-then-transfer is the
algorithm itself; decimation factors only make a slave step less often (it then holds its
outputs), the ECCO algorithm adapts the step size, and manipulators (override, scenarios) change
values, not the order. Time is integer nanoseconds: doStep gets k h_ns / 1e9 and h_ns / 1e9.

So what holds, and is asserted, within 1e-9 of the peak of each signal:
1. every FMU loads, with its variables (name, value reference, causality, variability, type) as
   in its modelDescription.xml;
2. HalfCar alone (no connection, no order question) matches fmpy stepping it at the same times;
3. every closed loop, wired with libcosim's connections by name, and the same loop loaded from
   ssp/<Controller>Loop.ssp by libcosim's own SSP parser, match the parallel loop driven by fmpy
   (jacobi.py) at the same step (measured: 1e-14 to 1.5e-11 of the peak, not bit for bit: the
   last bits of the times libcosim's nanosecond clock hands to doStep, or of its arithmetic);
4. cosim.py's sequential result: for a controller without direct feedthrough
   (DecentralizedPIInverse) the orders coincide and libcosim matches it; with feedthrough the late
   D y is an O(h) difference (0.8-3.5 % of the peak at the usable steps, see test_ssp.py), and both
   stay within 5 % of the continuous loop.
"""

from __future__ import annotations

import re
import zipfile

import numpy as np

import pytest

from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType, CosimVariableVariability
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from support.controllers import compared_signals
from support.cosim import closed_loop, load
from support.fmi import REPO
from support.jacobi import closed_loop_jacobi
from support.loops import (BUMP_TIME, PLANT, SIGNALS, T_END, controllers, has_direct_feedthrough,
                           max_relative_difference, relative_deviation, step_for)

log_output_level(CosimLogLevel.ERROR)

CONTROLLERS = controllers()
TYPES = {CosimVariableType.REAL: "Real", CosimVariableType.INTEGER: "Integer",
         CosimVariableType.BOOLEAN: "Boolean", CosimVariableType.STRING: "String"}


def fmu_path(name: str) -> str:
    path = REPO / "fmu" / f"{name}.fmu"
    assert path.is_file(), f"{path} missing: run `cargo build --release` first"
    return str(path)


class Execution:
    """A libcosim fixed-step execution and the variables of its slaves, by name."""

    def __init__(self, h: float, ssp: str | None = None, ssp_step: bool = False):
        """ssp_step: load the SSP without a step, so that libcosim takes the one it declares
        (osp:FixedStepAlgorithm baseStepSize); `h` is then the step expected."""
        self.h_ns = int(round(h * 1e9))
        assert self.h_ns / 1e9 == h
        if ssp is None:
            self.ex = CosimExecution.from_step_size(self.h_ns)
        elif ssp_step:
            self.ex = CosimExecution.from_ssp_file(ssp)
        else:
            self.ex = CosimExecution.from_ssp_file(ssp, step_size=self.h_ns)
        self.keep = []
        self.index, self.variables = {}, {}
        self._refresh()

    def _refresh(self):
        for info in self.ex.slave_infos():
            name = info.name.decode()
            self.index[name] = info.index
            self.variables[name] = {v.name.decode(): v for v in self.ex.slave_variables(info.index)}

    def add(self, name: str):
        slave = CosimLocalSlave(fmu_path=fmu_path(name), instance_name=name)
        self.keep.append(slave)
        index = self.ex.add_local_slave(slave)
        assert index >= 0
        self._refresh()
        return index

    def vr(self, slave: str, variable: str) -> int:
        return self.variables[slave][variable].reference

    def connect(self, source: str, output: str, target: str, input_: str):
        assert self.ex.connect_real_variables(self.index[source], self.vr(source, output),
                                              self.index[target], self.vr(target, input_)) == 0

    def set_real(self, slave: str, variable: str, value: float):
        assert self.ex.real_initial_value(self.index[slave], self.vr(slave, variable), value)

    def run(self, t_end: float, observed: dict[str, list[str]]):
        """Steps to t_end; returns (time, {(slave, variable): samples}) at t_1 .. t_n."""
        n = int(round(t_end * 1e9 / self.h_ns))
        observer = CosimObserver.create_time_series(buffer_size=n + 2)
        assert self.ex.add_observer(observer)
        for slave, names in observed.items():
            for v in names:
                assert observer.start_time_series(self.index[slave], self.vr(slave, v), CosimVariableType.REAL)
        assert self.ex.simulate_until(n * self.h_ns), self.ex.status()
        out, time = {}, None
        for slave, names in observed.items():
            for v in names:
                t_ns, steps, values = observer.time_series_real_samples(self.index[slave], self.vr(slave, v),
                                                                        from_step=1, sample_count=n)
                assert list(steps) == list(range(1, n + 1))
                assert list(t_ns) == [k * self.h_ns for k in range(1, n + 1)]
                time = np.array(t_ns) / 1e9
                out[(slave, v)] = np.array(values)
        return time, out


@pytest.mark.parametrize("name", [PLANT] + CONTROLLERS)
def test_libcosim_loads_every_fmu_with_its_variables(name):
    ex = Execution(1e-3)
    ex.add(name)
    got = {v.name.decode(): (v.reference, CosimVariableCausality(v.causality).name.lower(),
                             CosimVariableVariability(v.variability).name.lower(), TYPES[CosimVariableType(v.type)])
           for v in ex.ex.slave_variables(ex.index[name])}
    md = load(name).md
    causality = {"calculatedParameter": "calculated_parameter"}
    expected = {v.name: (v.valueReference, causality.get(v.causality, v.causality), v.variability, v.type)
                for v in md.modelVariables}
    assert got == expected


def test_halfcar_alone_matches_fmpy():
    h, t_end = 1e-3, 10.0
    outputs = load(PLANT).variables("output")
    ex = Execution(h)
    ex.add(PLANT)
    time, got = ex.run(t_end, {PLANT: outputs})

    fmu = load(PLANT)
    s = fmu.slave("libcosim_open_loop")
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vrs = [fmu.vr[v] for v in outputs]
        rows = []
        for k in range(len(time)):
            s.doStep(k * ex.h_ns / 1e9, ex.h_ns / 1e9)
            rows.append(s.getReal(vrs))
    finally:
        s.freeInstance()
    expected = np.array(rows)
    for i, v in enumerate(outputs):
        peak = np.max(np.abs(expected[:, i]))
        assert np.max(np.abs(got[(PLANT, v)] - expected[:, i])) <= 1e-9 * peak, v
    assert np.max(np.abs(got[(PLANT, "x_b")])) == pytest.approx(6.1587e-3, rel=1e-4)  # tests/reference/README.md


def closed_loop_libcosim(controller: str, h: float, from_ssp: bool):
    """The loop over the short scenario, wired by name here or by the SSP package."""
    if from_ssp:
        ex = Execution(h, ssp=str(REPO / "ssp" / f"{controller}Loop.ssp"))
        assert sorted(ex.index) == sorted([PLANT, controller])
    else:
        ex = Execution(h)
        ex.add(PLANT)
        ex.add(controller)
        plant_outputs = load(PLANT).variables("output")
        for name in load(controller).variables("input"):
            if name in plant_outputs:
                ex.connect(PLANT, name, controller, name)
        for name in ("u1", "u2"):
            ex.connect(controller, name, PLANT, name)
    ex.set_real(PLANT, "bump_time", BUMP_TIME)
    time, got = ex.run(T_END, {PLANT: ["x_b", "phi"], controller: ["u1", "u2"]})
    return time, {"x_b": got[(PLANT, "x_b")], "phi": got[(PLANT, "phi")],
                  "u1": got[(controller, "u1")], "u2": got[(controller, "u2")]}


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_libcosim_closed_loop_reproduces_the_fmpy_loop(controller):
    h = step_for(controller)
    _, jac = closed_loop_jacobi(controller, h, T_END, plant_params={"bump_time": BUMP_TIME}, times="ns")
    parallel = {s: jac[s][1:] for s in SIGNALS}
    _, seq = closed_loop(controller, h, t_end=T_END, plant_params={"bump_time": BUMP_TIME})
    sequential = {s: seq[s][1:] for s in SIGNALS}
    for from_ssp in (False, True):
        time, got = closed_loop_libcosim(controller, h, from_ssp)
        versus_parallel = max_relative_difference(got, parallel)
        versus_cosim = max_relative_difference(got, sequential, compared_signals(controller))
        dev = relative_deviation(time, got, controller)
        print(f"{controller} at h = {h:g} ({'from the SSP' if from_ssp else 'wired by name'}): libcosim vs the "
              f"parallel fmpy loop {versus_parallel:.1e}, vs cosim.py {versus_cosim:.2e} of the peak; vs continuous "
              + ", ".join(f"{s} {dev[s][0]:.2e}" for s in compared_signals(controller)))
        assert versus_parallel <= 1e-9
        if not has_direct_feedthrough(controller):
            assert versus_cosim <= 1e-9
        for s in compared_signals(controller):
            assert dev[s][0] <= 0.05 and abs(dev[s][1]) <= 0.05, (s, dev[s])


def ssp_step(controller: str) -> float:
    """The step the controller's SSP declares for libcosim (osp:FixedStepAlgorithm baseStepSize)."""
    with zipfile.ZipFile(REPO / "ssp" / f"{controller}Loop.ssp") as z:
        ssd = z.read("SystemStructure.ssd").decode()
    return float(re.search(r'baseStepSize="([^"]+)"', ssd).group(1))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_libcosim_runs_the_ssp_at_its_declared_step_within_1_percent_of_the_continuous_loop(controller):
    """The SSP declares the controller's held_step (src/interface/fmus.rs) for libcosim's fixed-step
    algorithm (a parallel master, inputs held), smaller than its DefaultExperiment step, which is for
    a master that interpolates: loaded without a step, libcosim steps at it (Execution.run
    checks every sample time is k h), and that loop is within 1 % of the continuous reference,
    traces and peaks of x_b, phi, u1, u2 (measured at today's steps: 0.02 % (CentralizedHinf) to
    0.87 % (SequentialPID x_b))."""
    h = ssp_step(controller)
    ex = Execution(h, ssp=str(REPO / "ssp" / f"{controller}Loop.ssp"), ssp_step=True)
    ex.set_real(PLANT, "bump_time", BUMP_TIME)
    time, got = ex.run(T_END, {PLANT: ["x_b", "phi"], controller: ["u1", "u2"]})
    data = {"x_b": got[(PLANT, "x_b")], "phi": got[(PLANT, "phi")],
            "u1": got[(controller, "u1")], "u2": got[(controller, "u2")]}
    dev = relative_deviation(time, data, controller)
    print(f"{controller} from its SSP at its declared step {h:g}: "
          + ", ".join(f"{s} trace {dev[s][0]:.2e} peak {dev[s][1]:+.1e}" for s in compared_signals(controller)))
    # UKF_STC samples at 1 ms: the parallel master's one-step-late feedthrough is a delay its design
    # does not know, and its u1, u2 stay 1.6 % off (docs/SSP_AND_IMPORTERS.md): the one SSP that is
    # not within 1 % with its importers' masters (with the sequential master it is exact)
    bound = 0.02 if controller == "UKF_STC" else 0.01
    for s in compared_signals(controller):
        assert dev[s][0] <= bound and abs(dev[s][1]) <= bound, (s, dev[s])
