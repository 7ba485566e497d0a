//! The linear controller behind a controller FMU of this crate, read off its model (`models::MODELS`)
//! at the FMU's declared parameter defaults, as a [`Controller`] of the design library: for a model
//!
//! ```text
//! x_c' = A_c x_c + B_c m,   u = [u1, u2] = C_c x_c + D_c m,   m = [z; r]
//! ```
//!
//! column j of [A_c; C_c] is (x_c', u) at x_c = e_j, m = 0, and column i of [B_c; D_c] is
//! (x_c', u) at x_c = 0, m = e_i (`Model::derivatives`, `Model::update_outputs`): each entry is
//! one product by 1 and products by 0, so the matrices are those the model steps, exactly.
//! Linearity is checked, not assumed: at a point with every state and input non-zero the model
//! must give A_c x_c + B_c m and C_c x_c + D_c m to 1e-12 relative.
//!
//! The measured inputs z are the inputs named like a HalfCar state output (x_b, phi, v_b, ...): z =
//! M x with M the rows of the identity for those states. Every other input is a reference r (left
//! at 0 by a master that does not connect it). A sampled-data model (no Model Exchange, like
//! UKF_STC) or one measuring a plant output that is not a state has no linear model here.

use crate::design::Controller;
use crate::fmi2::variables::{Causality, ModelInfo, Values};
use crate::generated::halfcar::INFO as PLANT;
use crate::halfcar::parameters::state::COUNT;
use crate::models::MODELS;
use crate::state_space::StateSpace;
use nalgebra::DMatrix;

/// What [`controller_of`] gives for a model: the controller, or why there is none.
pub type Linear = Result<Controller, String>;

/// The registered model of `model_identifier`, if this crate serves it.
fn entry(model_identifier: &str) -> Option<&'static crate::model::ModelEntry> {
    MODELS.iter().find(|m| m.info.model_identifier == model_identifier)
}

/// The index in the linear plant's state vector (`crate::halfcar::parameters::state`, the first
/// states of the FMU's) of the HalfCar state output called `name`.
fn plant_state(name: &str) -> Option<usize> {
    PLANT.states.iter().position(|vr| PLANT.variables.get(*vr).is_some_and(|v| v.name == name)).filter(|i| *i < COUNT)
}

fn name_of(info: &ModelInfo, vr: usize) -> &'static str {
    info.variables.get(vr).map_or("?", |v| v.name)
}

/// The linear controller of the controller FMU `model_identifier` at its declared defaults (module
/// docs). `Err` says why there is none: not served by this crate, sampled-data, nonlinear, or not
/// a controller of the plant's states.
pub fn controller_of(model_identifier: &str) -> Linear {
    let entry = entry(model_identifier).ok_or_else(|| format!("{model_identifier} is not a model of this crate"))?;
    let info = entry.info;
    if !info.model_exchange {
        return Err(format!(
            "{model_identifier} is sampled-data (co-simulation only): it has no continuous-time linear model"
        ));
    }
    let output = |name: &str| {
        info.index_of(name)
            .filter(|vr| info.variables.get(*vr).is_some_and(|v| v.causality == Causality::Output))
            .ok_or_else(|| format!("{model_identifier} has no output {name}: it is not a controller"))
    };
    let outputs = [output("u1")?, output("u2")?];
    // [z; r]: the measured plant states first, in the order of the FMU's inputs, then the references.
    let mut measured = Vec::new();
    let mut references = Vec::new();
    for &vr in info.inputs {
        let name = name_of(info, vr);
        match plant_state(name) {
            Some(state) => measured.push((vr, state)),
            None if PLANT
                .index_of(name)
                .and_then(|i| PLANT.variables.get(i))
                .is_some_and(|v| v.causality == Causality::Output) =>
            {
                return Err(format!(
                    "{model_identifier} measures {name}, a plant output that is not a state: no linear model here"
                ))
            }
            None => references.push(vr),
        }
    }
    let inputs: Vec<usize> = measured.iter().map(|(vr, _)| *vr).chain(references.iter().copied()).collect();

    let mut model = (entry.create)();
    let mut values = Values::new(info.variables);
    model.initialize(&mut values).map_err(|e| format!("{model_identifier}: {e}"))?;
    let n = model.states().len();
    let m = inputs.len();
    let zero_states = vec![0.0; n];

    // (x_c', u) at states x and inputs given by `set`.
    let mut evaluate = |x: &[f64], input: &dyn Fn(usize) -> f64| -> Result<(Vec<f64>, [f64; 2]), String> {
        for (i, vr) in inputs.iter().enumerate() {
            values.set_real(*vr, input(i));
        }
        model.set_states(x).map_err(|e| format!("{model_identifier}: {e}"))?;
        let mut derivatives = vec![0.0; n];
        model.derivatives(0.0, x, &values, &mut derivatives);
        model.update_outputs(0.0, &mut values);
        Ok((derivatives, [values.real(outputs[0]), values.real(outputs[1])]))
    };

    let mut a = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(2, n);
    for j in 0..n {
        let mut x = zero_states.clone();
        x[j] = 1.0;
        let (dx, u) = evaluate(&x, &|_| 0.0)?;
        a.column_mut(j).copy_from_slice(&dx);
        c.column_mut(j).copy_from_slice(&u);
    }
    let mut b = DMatrix::zeros(n, m);
    let mut d = DMatrix::zeros(2, m);
    for i in 0..m {
        let (dx, u) = evaluate(&zero_states, &|k| if k == i { 1.0 } else { 0.0 })?;
        b.column_mut(i).copy_from_slice(&dx);
        d.column_mut(i).copy_from_slice(&u);
    }

    // Linearity at a point with every entry non-zero (fixed, irrational-looking values).
    let x: Vec<f64> = (0..n).map(|j| 0.37 + 0.113 * j as f64).collect();
    let input = |i: usize| -0.61 + 0.29 * i as f64;
    let (dx, u) = evaluate(&x, &input)?;
    let m_point = nalgebra::DVector::from_fn(m, |i, _| input(i));
    let x_point = nalgebra::DVector::from_column_slice(&x);
    let expected_dx = &a * &x_point + &b * &m_point;
    let expected_u = &c * &x_point + &d * &m_point;
    let scale = |v: &nalgebra::DVector<f64>, w: &[f64]| v.amax().max(w.iter().fold(0.0, |s: f64, x| s.max(x.abs())));
    let off = |v: &nalgebra::DVector<f64>, w: &[f64]| v.iter().zip(w).fold(0.0, |s: f64, (p, q)| s.max((p - q).abs()));
    if off(&expected_dx, &dx) > 1e-12 * scale(&expected_dx, &dx).max(1.0)
        || off(&expected_u, &u) > 1e-12 * scale(&expected_u, &u).max(1.0)
    {
        return Err(format!("{model_identifier} is not linear in its states and inputs: no linear model"));
    }

    let mut measurement = DMatrix::zeros(measured.len(), COUNT);
    for (row, (_, state)) in measured.iter().enumerate() {
        measurement[(row, *state)] = 1.0;
    }
    let system = StateSpace::new(a, b, c, d).map_err(|e| format!("{model_identifier}: {e}"))?;
    Ok(Controller { system, measurement })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::centralized_pi::{controller, printed_gains};
    use crate::halfcar::HalfCarParameters;

    #[test]
    fn the_centralized_pi_is_read_off_exactly() {
        let plant = HalfCarParameters::default().matrices();
        let designed = controller(&printed_gains(), &plant.system).unwrap();
        let read = controller_of("CentralizedPI").unwrap();
        assert_eq!(read.measurement, designed.measurement);
        for (ours, theirs) in [
            (read.system.a(), designed.system.a()),
            (read.system.b(), designed.system.b()),
            (read.system.c(), designed.system.c()),
            (read.system.d(), designed.system.d()),
        ] {
            assert_eq!(ours, theirs);
        }
    }

    #[test]
    fn a_sampled_data_controller_and_the_plant_have_none() {
        assert!(controller_of("UKF_STC").unwrap_err().contains("sampled-data"));
        assert!(controller_of("HalfCar").unwrap_err().contains("not a controller"));
        assert!(controller_of("Nonexistent").unwrap_err().contains("not a model of this crate"));
    }
}
