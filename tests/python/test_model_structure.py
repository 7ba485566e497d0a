"""The ModelStructure of every packaged FMU against a numerical Jacobian through its C ABI
(jacobian.py: each known perturbed, a dependency is an unknown that moves).

- Outputs and Derivatives, the knowns of continuous-time mode (states and inputs): exactly the
  declared dependencies (measured by the build on the model, build/model_structure.rs; here through the
  packaged binary with other perturbations).
- InitialUnknowns, the knowns of initialization mode (inputs and parameters): exactly the declared
  inputs, and no parameter outside the declared ones (the parameters are declared conservatively:
  every parameter of the FMU for an unknown that is not identically 0 at the start).
"""

from __future__ import annotations

import pytest

from support.cosim import load
from support.jacobian import continuous_time_dependencies, initialization_dependencies
from support.loops import PLANT, controllers

FMUS = [PLANT] + controllers()
# Continuous-time mode exists only for the FMUs that offer Model Exchange (not the sampled UKF_STC).
CONTINUOUS_TIME = [name for name in FMUS if load(name).md.modelExchange is not None]


def declared(md, element):
    variables = md.modelVariables
    out = {}
    for u in element:
        out[u.variable.name] = {d.name for d in (u.dependencies or [])}
    return out


@pytest.mark.parametrize("name", CONTINUOUS_TIME)
def test_outputs_and_derivatives_depend_on_exactly_the_declared_states_and_inputs(name):
    md = load(name).md
    expected = declared(md, md.outputs) | declared(md, md.derivatives)
    for size in (0.37, -1e3):
        measured = continuous_time_dependencies(name, size)
        assert set(measured) == set(expected)
        wrong = {k: (sorted(measured[k]), sorted(expected[k])) for k in expected if measured[k] != expected[k]}
        assert not wrong, wrong


@pytest.mark.parametrize("name", FMUS)
def test_initial_unknowns_depend_on_exactly_the_declared_inputs_and_within_the_declared_parameters(name):
    md = load(name).md
    expected = declared(md, md.initialUnknowns)
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    measured, refused = initialization_dependencies(name)
    assert set(measured) == set(expected)
    assert len(refused) <= 2, refused
    for k in expected:
        assert measured[k] & inputs == expected[k] & inputs, (k, sorted(measured[k]), sorted(expected[k]))
        assert measured[k] - inputs <= expected[k] - inputs, (k, sorted(measured[k] - expected[k]))
    # the declared parameters are not vacuous: every calculated Real parameter moves with one
    for v in md.modelVariables:
        if v.causality == "calculatedParameter" and v.type == "Real":
            assert measured[v.name], v.name
