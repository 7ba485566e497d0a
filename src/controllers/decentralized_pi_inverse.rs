//! The DecentralizedPIInverse FMU (DESIGNS.md section 2): K(s) = G(s)^-1 p^2/(s + p)^2 k_i/s.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::inverse_decoupling;
use crate::fmi2::variables::Values;
use crate::generated::decentralizedpiinverse as vr;
use crate::model::Model;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let spec = vr::inverse_decoupling_design(values);
    let controller = inverse_decoupling::design(&plant.system, spec.p, spec.k_i)?;
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &controller)?);
    Ok(Design { controller, plant, parameters })
}
