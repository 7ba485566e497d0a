"""The SSP 1.0 closed loops ssp/<Controller>Loop.ssp (written by build.rs), run by fmpy's SSP master.

How fmpy.ssp.simulation.simulate_ssp steps (FMPy 0.3.32): every connector starts at 0.0; at each
step, for each component in turn, it sets the component's input connectors, calls doStep(time, h)
and reads its output connectors; only when all components have stepped does it copy each
connection's start value to its end; it records the connectors (the values at time + h, in the row
labelled time) and does time += h while time < stop_time. That is a parallel (Jacobi) master
(tests/python/support/jacobi.py): the plant steps with u = C xc(t_k) + D y(t_{k-1}), the controller's direct
feedthrough one step late, where tests/python/support/cosim.py uses D y(t_k). So, at the step h of each
controller (its largest usable step, USABLE_STEP of support/controllers.py), over the short bump scenario of
loops.py:

1. simulate_ssp gives the Jacobi loop of jacobi.py, driven by hand on the same FMUs, bit for bit:
   the package connects exactly what cosim.py connects.
2. A controller without direct feedthrough (DecentralizedPIInverse): the two loop orders are the
   same, and simulate_ssp matches cosim.py to 1e-9 of the peak (what is left, ~1e-12, is the
   master's time arithmetic t += h against k h).
3. With direct feedthrough the late D y is a second first-order sampling error, of the size of
   cosim.py's own and on the other side of the continuous loop (measured: the SSP master is 0.8 %
   to 3.5 % of the peak away from cosim.py, and as far from the continuous loop as cosim.py, within
   a factor 3). Both approximate the same continuous loop, so simulate_ssp is checked against the
   continuous reference with the usable-step tolerance of test_controllers.py: traces and peaks of
   x_b, phi, u1, u2 within 5 % of the peak (state feedback: u1, u2, and x_b, phi below 1e-5 in
   absolute terms, zero in continuous time).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

from support.controllers import compared_signals
from support.cosim import closed_loop
from support.fmi import REPO
from support.jacobi import closed_loop_jacobi
from support.loops import (BUMP_TIME, PLANT, SIGNALS, T_END, controllers, has_direct_feedthrough,
                           max_relative_difference, relative_deviation, step_for)

SSP_DIR = REPO / "ssp"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
CONTROLLERS = controllers()


def package(controller: str):
    path = SSP_DIR / f"{controller}Loop.ssp"
    assert path.is_file(), f"{path} missing: run `cargo build --release` first"
    return path


def test_every_controller_has_its_package_and_nothing_else():
    assert len(CONTROLLERS) >= 5
    # and the three-FMU systems with the Road FMU (test_ssp_road.py)
    expected = [f"{c}Loop" for c in CONTROLLERS] + [f"{c}RoadLoop" for c in CONTROLLERS]
    assert sorted(p.stem for p in SSP_DIR.glob("*.ssp")) == sorted(expected)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_package_is_valid_ssp_and_connects_by_name(controller):
    path = package(controller)
    with zipfile.ZipFile(path) as z:
        assert set(z.namelist()) >= {"SystemStructure.ssd", f"resources/{PLANT}.fmu", f"resources/{controller}.fmu"}
        for fmu in (PLANT, controller):
            assert z.read(f"resources/{fmu}.fmu") == (REPO / "fmu" / f"{fmu}.fmu").read_bytes()
    ssd = read_ssd(str(path), validate=True)  # against the SSP 1.0 schema fmpy ships
    assert ssd.version == "1.0"
    assert [e.name for e in ssd.system.elements] == [PLANT, controller]
    assert all(e.source == f"resources/{e.name}.fmu" for e in ssd.system.elements)

    plant_md = read_model_description(str(REPO / "fmu" / f"{PLANT}.fmu"))
    ctrl_md = read_model_description(str(REPO / "fmu" / f"{controller}.fmu"))
    plant_out = [v.name for v in plant_md.modelVariables if v.causality == "output"]
    plant_in = [v.name for v in plant_md.modelVariables if v.causality == "input"]
    expected = {(PLANT, v.name, controller, v.name) for v in ctrl_md.modelVariables
                if v.causality == "input" and v.name in plant_out}
    expected |= {(controller, v.name, PLANT, v.name) for v in ctrl_md.modelVariables
                 if v.causality == "output" and v.name in plant_in}
    got = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert got == expected
    assert {(controller, "u1", PLANT, "u1"), (controller, "u2", PLANT, "u2")} <= got

    # The step, which SSP 1.0 has no attribute for, in the annotations libcosim and OMSimulator read:
    # the controller's held_step, for these importers' held, parallel masters: no larger than its
    # DefaultExperiment step, which is for an interpolating master (test_libcosim.py runs the package
    # at it and checks it against the continuous loop).
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert (experiment.get("startTime"), experiment.get("stopTime")) == ("0", "10")
    osp = experiment.findall("ssd:Annotations/ssc:Annotation[@type='com.opensimulationplatform']"
                             "/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert len(osp) == 1
    step = float(osp[0].get("baseStepSize"))
    assert 0 < step <= float(ctrl_md.defaultExperiment.stepSize)
    oms = root.findall("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/oms:Annotations"
                       "/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert [(m.get("description"), float(m.get("stepSize"))) for m in oms] == [("oms-ma", step)]


def run_ssp(controller: str, h: float):
    """simulate_ssp over the short scenario; returns (time, {signal: samples}) at t_1 .. t_n."""
    parameters = ParameterSet(parameters=[Parameter(name=f"{PLANT}.bump_time", type="Real", value=BUMP_TIME)])
    result = simulate_ssp(str(package(controller)), stop_time=T_END, step_size=h, parameter_set=parameters)
    columns = {"x_b": f"{PLANT}.x_b", "phi": f"{PLANT}.phi", "u1": f"{controller}.u1", "u2": f"{controller}.u2"}
    return result["time"] + h, {s: np.asarray(result[c]) for s, c in columns.items()}


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_simulate_ssp_runs_the_closed_loop_over_the_bump(controller):
    h = step_for(controller)
    t_ssp, ssp = run_ssp(controller, h)
    n = len(t_ssp)  # simulate_ssp's float clock may take one step past T_END

    # 1. bit for bit the parallel loop over the same FMUs, connected by name
    _, jac = closed_loop_jacobi(controller, h, n * h, plant_params={"bump_time": BUMP_TIME})
    for s in SIGNALS:
        np.testing.assert_array_equal(ssp[s], jac[s][1:n + 1], err_msg=s)

    # 2. and 3. against the sequential master and the continuous loop
    t_seq, seq = closed_loop(controller, h, t_end=T_END, plant_params={"bump_time": BUMP_TIME})
    m = min(n, len(t_seq) - 1)
    versus_cosim = max_relative_difference({s: ssp[s][:m] for s in SIGNALS}, {s: seq[s][1:m + 1] for s in SIGNALS},
                                           compared_signals(controller))
    dev = relative_deviation(t_ssp, ssp, controller)
    print(f"{controller} at h = {h:g}: simulate_ssp vs cosim.py {versus_cosim:.2e} of the peak; vs continuous: "
          + ", ".join(f"{s} trace {dev[s][0]:.2e} peak {dev[s][1]:+.2e}" for s in compared_signals(controller)))
    if not has_direct_feedthrough(controller):
        assert versus_cosim < 1e-9
    for s in compared_signals(controller):
        assert dev[s][0] <= 0.05 and abs(dev[s][1]) <= 0.05, (s, dev[s])
    if controller == "DecentralizedPIStateFeedback":
        assert np.max(np.abs(ssp["x_b"])) < 1e-5 and np.max(np.abs(ssp["phi"])) < 1e-5
