//! The Skyhook FMU (DESIGNS.md section 9): u1 = -c_f (v_b - b1 phi_dot), u2 = -c_r (v_b + b2 phi_dot)
//! plus the reference feedforward N r; no controller states.

use super::limited::ControllerModel;
use super::lqr::feedforward_block;
use super::{closed_loop_report, plant_of, Design};
use crate::design::skyhook::{design as skyhook, gains};
use crate::design::static_feedback;
use crate::fmi2::variables::Values;
use crate::generated::blocks::SkyhookGains;
use crate::generated::skyhook as vr;
use crate::model::Model;

/// The body velocities in the plant's state order, then the references.
static INPUTS: &[usize] = &[vr::PHI_DOT, vr::V_B, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let g = gains(&parameters, vr::skyhook_design(values).zeta_sky)?;
    let controller = skyhook(&parameters, g).map_err(|e| format!("the skyhook design failed: {e}"))?;
    vr::set_skyhook_gains(values, &SkyhookGains { c_sky_front: g.front, c_sky_rear: g.rear });
    vr::set_reference_feedforward(values, &feedforward_block(&static_feedback::feedforward(&controller)));
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &controller)?);
    Ok(Design { controller, plant, parameters })
}
