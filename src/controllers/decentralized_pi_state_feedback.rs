//! The DecentralizedPIStateFeedback FMU (DESIGNS.md section 3): u = (B*)^-1 (-B-bar x + v) with
//! v_i = kp e_i + ki ∫e_i - kd y_i', all three poles of each channel at -w_c.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::state_feedback::{design as state_feedback, outer_gains};
use crate::fmi2::variables::Values;
use crate::generated::blocks::StateFeedbackGains;
use crate::generated::decentralizedpistatefeedback as vr;
use crate::model::Model;

/// The eight plant states in the plant's order, then the references.
static INPUTS: &[usize] =
    &[vr::X_F, vr::V_F, vr::X_R, vr::V_R, vr::PHI, vr::PHI_DOT, vr::X_B, vr::V_B, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let gains = outer_gains(vr::state_feedback_design(values).w_c);
    let controller = state_feedback(&plant.system, gains)?;
    vr::set_state_feedback_gains(values, &StateFeedbackGains { kp: gains.kp, ki: gains.ki, kd: gains.kd });
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &controller)?);
    Ok(Design { controller, plant, parameters })
}
