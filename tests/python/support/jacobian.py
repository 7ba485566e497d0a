"""The dependency structure of an FMU measured through its C ABI (test_model_structure.py): perturb
each known and see which unknowns move.

The models are linear in their states and inputs and at rest before the bump every output and state
derivative is 0, so from rest a perturbed unknown is exactly its coefficient times the perturbation:
a dependency is a coefficient above 1e-12 of the unknown's largest (build/model_structure.rs: a design's
matrix products leave entries of rounding size where the algebra gives 0).
"""

from __future__ import annotations

from ctypes import c_double

import numpy as np
from fmpy.fmi2 import FMU2Model, FMU2Slave

from .cosim import load
from .fmi import CALLBACKS, unique_name

NEGLIGIBLE = 1e-12


def _model(name: str):
    fmu = load(name)
    md = fmu.md
    m = FMU2Model(guid=md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName=unique_name(f"jac_{name}"))
    m.instantiate(callbacks=CALLBACKS)
    return fmu, md, m


def continuous_time_dependencies(name: str, size: float = 0.37):
    """{unknown name: set of known names} for the outputs and the state derivatives, in continuous-time
    mode, each state and input perturbed by `size` from rest (knowns: continuous states and inputs,
    FMI 2.0 section 2.2.8)."""
    fmu, md, m = _model(name)
    states = [u.variable.derivative.name for u in md.derivatives]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [u.variable.name for u in md.outputs]
    n = len(states)
    out_vrs = [fmu.vr[o] for o in outputs]
    in_vrs = [fmu.vr[i] for i in inputs]
    try:
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.newDiscreteStates()
        m.enterContinuousTimeMode()
        x0 = np.zeros(n)
        u0 = np.zeros(len(inputs))
        m.setTime(1.0)  # before the bump

        def evaluate(x, u):
            m.setContinuousStates((c_double * n)(*x), n)
            m.setReal(in_vrs, list(u))
            dx = (c_double * n)()
            m.getDerivatives(dx, n)
            return dict(zip(outputs, m.getReal(out_vrs))) | {f"der({s})": v for s, v in zip(states, dx)}

        # The models are affine before the bump (a total tyre force has the static load as its
        # constant): a coefficient is the change from rest.
        base = evaluate(x0, u0)
        assert all(np.isfinite(v) for v in base.values()), "not finite at rest"
        coefficients = {k: {} for k in base}
        for i, s in enumerate(states):
            x = x0.copy()
            x[i] += size
            for k, v in evaluate(x, u0).items():
                coefficients[k][s] = (v - base[k]) / size
        for j, name_in in enumerate(inputs):
            u = u0.copy()
            u[j] += size
            for k, v in evaluate(x0, u).items():
                coefficients[k][name_in] = (v - base[k]) / size
        found = {}
        for k, row in coefficients.items():
            largest = max([abs(c) for c in row.values()] + [0.0])
            found[k] = {known for known, c in row.items() if abs(c) > NEGLIGIBLE * largest}
        return found
    finally:
        m.terminate()
        m.freeInstance()


def _perturbed(v, value):
    """A different valid value of a parameter or input v near `value` (bounds respected)."""
    if v.type == "Boolean":
        return not value
    if v.type == "Integer":
        up = int(value) + 1
        return up if v.max is None or up <= float(v.max) else int(value) - 1
    step = 1e-3 * max(abs(value), 1.0)
    up = value + step
    return up if v.max is None or up <= float(v.max) else value - step


def initialization_dependencies(name: str):
    """{initial unknown name: set of known names} in initialization mode (knowns: the inputs and the
    variables with initial="exact", the parameters, FMI 2.0 section 2.2.8), each known perturbed from
    its start value on a fresh instance; the states and derivatives read as variables."""
    fmu, md, _ = None, None, None
    fmu = load(name)
    md = fmu.md
    unknowns = [u.variable for u in md.initialUnknowns]
    knowns = [v for v in md.modelVariables if v.causality in ("input", "parameter")]

    def read(changed=None):
        # A co-simulation-only FMU (UKF_STC) is read through its co-simulation interface.
        if md.modelExchange is not None:
            m = FMU2Model(guid=md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                          instanceName=unique_name(f"init_{name}"))
        else:
            m = FMU2Slave(guid=md.guid, unzipDirectory=fmu.unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=unique_name(f"init_{name}"))
        m.instantiate(callbacks=CALLBACKS)
        try:
            m.setupExperiment(startTime=0.0)
            if changed is not None:
                v, value = changed
                setter = {"Real": m.setReal, "Integer": m.setInteger, "Boolean": m.setBoolean}[v.type]
                setter([v.valueReference], [value])
            m.enterInitializationMode()
            out = {}
            for u in unknowns:
                getter = {"Real": m.getReal, "Integer": m.getInteger, "Boolean": m.getBoolean}[u.type]
                out[u.name] = getter([u.valueReference])[0]
            return out
        finally:
            m.freeInstance()

    base = read()
    found = {k: set() for k in base}
    input_coefficients = {k: {} for k in base}
    refused = []
    for v in knowns:
        start = {"Real": float, "Integer": int, "Boolean": lambda s: s in (True, "true", 1)}[v.type](v.start)
        perturbed = _perturbed(v, start)
        try:
            moved = read((v, perturbed))
        except Exception:  # the design refuses the perturbed parameter (an H-infinity synthesis, say)
            refused.append(v.name)
            continue
        for k, value in moved.items():
            if v.causality == "input":
                input_coefficients[k][v.name] = (value - base[k]) / (perturbed - start)
            elif value != base[k] and not (value != value and base[k] != base[k]):
                found[k].add(v.name)
    for k, row in input_coefficients.items():
        largest = max([abs(c) for c in row.values()] + [0.0])
        found[k] |= {name for name, c in row.items() if abs(c) > NEGLIGIBLE * largest}
    return found, refused
