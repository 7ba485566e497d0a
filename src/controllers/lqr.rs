//! The LQR FMU (DESIGNS.md section 8): u = -K x + N r, K the LQR gain of the ride cost weighted by
//! Bryson's rule, N the reference feedforward; no controller states.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::lqr::{design as lqr, RideBounds};
use crate::fmi2::variables::Values;
use crate::generated::blocks::{LqrGains, ReferenceFeedforward};
use crate::generated::lqr as vr;
use crate::model::Model;
use nalgebra::DMatrix;

/// The eight plant states in the plant's order, then the references.
static INPUTS: &[usize] =
    &[vr::X_F, vr::V_F, vr::X_R, vr::V_R, vr::PHI, vr::PHI_DOT, vr::X_B, vr::V_B, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

/// The feedforward block of a 2 x 2 N (rows u1, u2; columns x_b_ref, phi_ref).
#[must_use]
pub fn feedforward_block(n: &DMatrix<f64>) -> ReferenceFeedforward {
    ReferenceFeedforward { n_11: n[(0, 0)], n_12: n[(0, 1)], n_21: n[(1, 0)], n_22: n[(1, 1)] }
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let knobs = vr::lqr_design(values);
    let bounds = RideBounds {
        acceleration: knobs.accel_max,
        pitch_factor: knobs.pitch_factor,
        travel: knobs.travel_max,
        force: knobs.force_max,
    };
    let d = lqr(&parameters, bounds).map_err(|e| format!("the LQR design failed: {e}"))?;
    let k = |i: usize, j: usize| d.k[(i, j)];
    vr::set_lqr_gains(
        values,
        &LqrGains {
            k1_x_f: k(0, 0),
            k1_v_f: k(0, 1),
            k1_x_r: k(0, 2),
            k1_v_r: k(0, 3),
            k1_phi: k(0, 4),
            k1_phi_dot: k(0, 5),
            k1_x_b: k(0, 6),
            k1_v_b: k(0, 7),
            k2_x_f: k(1, 0),
            k2_v_f: k(1, 1),
            k2_x_r: k(1, 2),
            k2_v_r: k(1, 3),
            k2_phi: k(1, 4),
            k2_phi_dot: k(1, 5),
            k2_x_b: k(1, 6),
            k2_v_b: k(1, 7),
            lqr_riccati_residual: d.riccati_residual,
        },
    );
    vr::set_reference_feedforward(values, &feedforward_block(&d.feedforward));
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &d.controller)?);
    Ok(Design { controller: d.controller, plant, parameters })
}
