//! The CentralizedPI FMU (DESIGNS.md section 1): u = Kp e + Ki ∫e, printed gains of eq. (8), (9)
//! by default, or the method Kp = (C A B)^-1 diag(kp1, kp2), Ki = eps G(0)^-1.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::centralized_pi::{controller, method_gains, printed_gains};
use crate::fmi2::variables::Values;
use crate::generated::blocks::CentralizedPiGains;
use crate::generated::centralizedpi as vr;
use crate::model::Model;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let spec = vr::centralized_pi_design(values);
    let gains = if spec.use_printed_gains {
        printed_gains()
    } else {
        method_gains(&plant.system, spec.kp1, spec.kp2, spec.eps)?
    };
    let controller = controller(&gains, &plant.system)?;
    let entry = |m: &nalgebra::DMatrix<f64>, i: usize, j: usize| {
        m.get((i, j)).copied().ok_or("internal error: a PI gain matrix is not 2 x 2")
    };
    let (kp, ki) = (&gains.kp, &gains.ki);
    let reported = CentralizedPiGains {
        kp_11: entry(kp, 0, 0)?,
        kp_12: entry(kp, 0, 1)?,
        kp_21: entry(kp, 1, 0)?,
        kp_22: entry(kp, 1, 1)?,
        ki_11: entry(ki, 0, 0)?,
        ki_12: entry(ki, 0, 1)?,
        ki_21: entry(ki, 1, 0)?,
        ki_22: entry(ki, 1, 1)?,
    };
    vr::set_centralized_pi_gains(values, &reported);
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &controller)?);
    Ok(Design { controller, plant, parameters })
}
