"""The closed loop in the order of a *parallel* (Jacobi) master: fmpy's SSP master
(fmpy.ssp.simulation.simulate_ssp) and libcosim's fixed-step algorithm both run it.

At every communication step both FMUs get the inputs transferred after the previous step, step
together, and only then are their outputs read and transferred:

    plant.u <- u;  controller.y <- y;  both doStep(t, h);  y <- plant outputs;  u <- controller u1, u2

so the plant steps with u = C xc(t_k) + D y(t_{k-1}): the controller's direct feedthrough D reaches
the plant one step late. tests/python/support/cosim.py (sequential, Gauss-Seidel) evaluates the feedthrough
at the same communication point: u = C xc(t_k) + D y(t_k). For a controller without direct
feedthrough (D = 0) the two loops are the same.

Start: y(0) = plant outputs after initialization, u(0) = the controller's u for them (libcosim
iterates the connections in initialization mode; fmpy's SSP master starts every connector at 0.0,
the same here because the loop starts at rest, which `closed_loop_jacobi` checks).

Times passed to fmi2DoStep: `times="accumulate"` gives t += h like simulate_ssp, `times="ns"` gives
k * h_ns / 1e9 like libcosim's integer nanosecond clock; the FMUs step from the time they are given,
so matching the master's arithmetic makes the comparison exact.
"""

from __future__ import annotations

import numpy as np

from fmpy.fmi2 import fmi2Real, fmi2True, fmi2ValueReference

from .cosim import load

PLANT_RECORDED = ("x_b", "phi", "x_f", "v_f")


def closed_loop_jacobi(controller_id: str, h: float, t_end: float, plant_params: dict | None = None,
                       times: str = "accumulate"):
    """Returns (time, {name: samples}) at t_0 .. t_n; names: x_b, phi, x_f, v_f, u1, u2."""
    plant_fmu, ctrl_fmu = load("HalfCar"), load(controller_id)
    pvr, cvr = plant_fmu.vr, ctrl_fmu.vr
    plant, ctrl = plant_fmu.slave("jacobi_plant"), ctrl_fmu.slave(f"jacobi_{controller_id}")
    try:
        for s, vr, params in ((plant, pvr, plant_params), (ctrl, cvr, None)):
            s.setupExperiment(startTime=0.0)
            for name, value in (params or {}).items():
                s.setReal([vr[name]], [float(value)])
            s.enterInitializationMode()
            s.exitInitializationMode()
        links = [n for n in ctrl_fmu.variables("input") if n in plant_fmu.variables("output")]

        def refs(vr, names):
            return (fmi2ValueReference * len(names))(*[vr[n] for n in names])

        y_refs, c_in = refs(pvr, links), refs(cvr, links)
        c_out, p_in = refs(cvr, ["u1", "u2"]), refs(pvr, ["u1", "u2"])
        rec = refs(pvr, PLANT_RECORDED)
        y, u, r = (fmi2Real * len(links))(), (fmi2Real * 2)(), (fmi2Real * len(PLANT_RECORDED))()
        pc, cc = plant.component, ctrl.component
        n = int(round(t_end / h))
        h_ns = int(round(h * 1e9))

        plant.fmi2GetReal(pc, y_refs, len(links), y)
        ctrl.fmi2SetReal(cc, c_in, len(links), y)
        ctrl.fmi2GetReal(cc, c_out, 2, u)
        assert list(y) == [0.0] * len(links) and list(u) == [0.0, 0.0], "the loop must start at rest"
        plant.fmi2GetReal(pc, rec, len(PLANT_RECORDED), r)
        t_list, rows = [0.0], [list(r) + list(u)]
        t = 0.0
        for k in range(n):
            t_k = t if times == "accumulate" else k * h_ns / 1e9
            step = h if times == "accumulate" else h_ns / 1e9
            plant.fmi2SetReal(pc, p_in, 2, u)
            ctrl.fmi2SetReal(cc, c_in, len(links), y)
            plant.fmi2DoStep(pc, t_k, step, fmi2True)
            ctrl.fmi2DoStep(cc, t_k, step, fmi2True)
            plant.fmi2GetReal(pc, y_refs, len(links), y)
            ctrl.fmi2GetReal(cc, c_out, 2, u)
            plant.fmi2GetReal(pc, rec, len(PLANT_RECORDED), r)
            t += h
            t_list.append((k + 1) * h)
            rows.append(list(r) + list(u))
        names = PLANT_RECORDED + ("u1", "u2")
        return np.array(t_list), {name: np.array([row[i] for row in rows]) for i, name in enumerate(names)}
    finally:
        for s in (plant, ctrl):
            s.freeInstance()
