//! The CentralizedHinf FMU (DESIGNS.md section 6): the central H-infinity controller of the S/KS
//! problem with Ws = diag(w, w), Wu = wu I, at gamma = gamma_factor x gamma_opt (eq. 10-12).

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::hinf::{centralized, CentralizedSpec, GammaSpec, Weight};
use crate::fmi2::variables::Values;
use crate::generated::blocks::{CentralizedHinfDesign, HinfReport};
use crate::generated::centralizedhinf as vr;
use crate::model::Model;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

/// The design spec of the FMU's design parameters.
pub fn spec_of(design: &CentralizedHinfDesign) -> Result<CentralizedSpec, String> {
    let order = usize::try_from(design.ws_order).map_err(|_| "ws_order must be >= 1".to_string())?;
    let weight = Weight { gain: design.ws_gain, zero: design.ws_zero, pole: design.ws_pole, order };
    weight.validate()?;
    Ok(CentralizedSpec {
        weight,
        wu: design.wu,
        gamma: GammaSpec { tolerance: design.gamma_tolerance, factor: design.gamma_factor },
    })
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let spec = spec_of(&vr::centralized_hinf_design(values))?;
    let d = centralized(&plant.system, spec).map_err(|e| format!("the H-infinity synthesis failed: {e}"))?;
    vr::set_hinf_report(
        values,
        &HinfReport {
            gamma_opt: d.search.gamma_opt,
            gamma: d.design.gamma,
            closed_loop_norm: d.design.closed_loop_norm,
            riccati_residual: d.design.x.relative_residual.max(d.design.y.relative_residual),
        },
    );
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &d.controller)?);
    Ok(Design { controller: d.controller, plant, parameters })
}
