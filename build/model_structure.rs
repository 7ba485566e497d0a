//! The dependency structure of every FMU, measured on its model at build time: the FMU library
//! (the member package `library/`, a build-dependency) is linked into this build script, so each
//! model is built at its default parameters and every continuous state and every input is
//! perturbed in turn from rest (FMI 2.0 section 2.2.8: the knowns of continuous-time mode). The
//! models are affine in states and inputs before the bump, so the change of a perturbed unknown
//! from rest is exactly its coefficient times the perturbation. A
//! dependency is a coefficient above [`NEGLIGIBLE`] of the unknown's largest: a design's matrix
//! products leave entries of rounding size where the algebra gives 0 (1e-16 of their neighbours).
//! tests/python/test_model_structure.py measures the same through the packaged binary's C ABI
//! (another perturbation) and compares with the modelDescription.

use crate::flat::FlatFmu;
use crate::interface::spec::Causality;
use crate::model_description::Structure;
use halfcar_fmu_library::fmi2::variables::Values;
use halfcar_fmu_library::models::MODELS;

/// Before the default bump (the front wheel meets it at 3 s): no road term.
const TIME: f64 = 0.0;

/// A coefficient below this fraction of the largest coefficient of its unknown is rounding (10^4
/// times the double precision epsilon; genuine coefficients of one unknown differ by the ratios of
/// the models' time constants, at most 1e6 here).
pub const NEGLIGIBLE: f64 = 1e-12;

/// Outputs and state derivatives at states `x` and inputs already in `values`, by value reference.
fn evaluate(
    model: &mut dyn halfcar_fmu_library::model::Model,
    values: &mut Values,
    x: &[f64],
    outputs: &[usize],
    derivatives: &[usize],
) -> Vec<(usize, f64)> {
    // A model without continuous states (a sampled controller) keeps its discrete states as they are.
    if !x.is_empty() {
        model.set_states(x).unwrap_or_else(|e| panic!("set_states: {e}"));
    }
    model.update_outputs(TIME, values);
    let mut dx = vec![0.0; x.len()];
    model.derivatives(TIME, x, values, &mut dx);
    let mut out: Vec<(usize, f64)> = outputs.iter().map(|vr| (*vr, values.real(*vr))).collect();
    out.extend(derivatives.iter().copied().zip(dx));
    out
}

/// The measured structure of `fmu`.
pub fn measure(fmu: &FlatFmu) -> Structure {
    let id = fmu.id();
    let entry = MODELS
        .iter()
        .find(|e| e.info.model_identifier == id)
        .unwrap_or_else(|| panic!("{id}: no model in the FMU library"));
    let info = entry.info;
    let mut values = Values::new(info.variables);
    let mut model = (entry.create)();
    model.initialize(&mut values).unwrap_or_else(|e| panic!("{id}: the default model does not build: {e}"));
    let x0 = vec![0.0; info.states.len()];
    let outputs = fmu.with_causality(Causality::Output);
    let base = evaluate(model.as_mut(), &mut values, &x0, &outputs, info.derivatives);
    assert!(base.iter().all(|(_, v)| v.is_finite()), "{id}: not finite at rest before the bump");
    // coefficients[k]: (known, coefficient) of unknown k, for every known. The models are affine
    // (an output such as a total tyre force has the static load as its constant): a coefficient is
    // the change from rest.
    let mut coefficients: Vec<Vec<(usize, f64)>> = vec![Vec::new(); base.len()];
    let mut record = |known: usize, moved: Vec<(usize, f64)>| {
        for ((slot, (_, value)), (_, at_rest)) in coefficients.iter_mut().zip(moved).zip(&base) {
            slot.push((known, value - at_rest));
        }
    };
    for (i, state_vr) in info.states.iter().enumerate() {
        let mut x = x0.clone();
        x[i] = 1.0;
        record(*state_vr, evaluate(model.as_mut(), &mut values, &x, &outputs, info.derivatives));
    }
    for vr in info.inputs {
        values.set_real(*vr, 1.0);
        record(*vr, evaluate(model.as_mut(), &mut values, &x0, &outputs, info.derivatives));
        values.set_real(*vr, 0.0);
    }
    let mut structure = Structure::default();
    for ((unknown, _), row) in base.iter().zip(&coefficients) {
        let largest = row.iter().fold(0.0_f64, |m, (_, c)| m.max(c.abs()));
        let known = row.iter().filter(|(_, c)| c.abs() > NEGLIGIBLE * largest).map(|(k, _)| *k).collect();
        structure.continuous.insert(*unknown, known);
    }
    // The declared direct feedthrough (src/interface) must be what the model does.
    for i in &outputs {
        let on_inputs: Vec<usize> =
            structure.continuous[i].iter().copied().filter(|k| info.inputs.contains(k)).collect();
        let mut declared = fmu.variables[*i].depends_on.clone();
        declared.sort_unstable();
        assert_eq!(
            on_inputs, declared,
            "{id}: {} depends on the inputs {:?}, the interface declares {:?}",
            fmu.variables[*i].name, on_inputs, declared
        );
    }
    structure
}
