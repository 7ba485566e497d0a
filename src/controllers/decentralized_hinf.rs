//! The DecentralizedHinf FMU (DESIGNS.md section 7): K = Dec diag(k_red, k_red), the inverse
//! decoupler of PI method 1 and one reduced SISO H-infinity controller per loop (eq. 15-17).

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::hinf::{decentralized, DecentralizedSpec, GammaSpec, Weight};
use crate::fmi2::variables::Values;
use crate::generated::blocks::{DecentralizedHinfDesign, DecentralizedHinfReport, HinfReport};
use crate::generated::decentralizedhinf as vr;
use crate::model::Model;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

/// The design spec of the FMU's design parameters.
pub fn spec_of(design: &DecentralizedHinfDesign) -> Result<DecentralizedSpec, String> {
    let order = usize::try_from(design.ws_order).map_err(|_| "ws_order must be >= 1".to_string())?;
    let weight = Weight::skogestad(design.ws_m, design.ws_a, design.ws_omega_b, order)?;
    Ok(DecentralizedSpec {
        p: design.p,
        weight,
        wu: design.wu,
        gamma: GammaSpec { tolerance: design.gamma_tolerance, factor: design.gamma_factor },
        reduction_cutoff: design.reduction_cutoff,
    })
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let spec = spec_of(&vr::decentralized_hinf_design(values))?;
    let d = decentralized(&plant.system, spec).map_err(|e| format!("the H-infinity synthesis failed: {e}"))?;
    let crossover = d.margins.crossover.ok_or("the decoupled loop has no gain crossover in 1e-3 .. 1e8 rad/s")?;
    vr::set_hinf_report(
        values,
        &HinfReport {
            gamma_opt: d.search.gamma_opt,
            gamma: d.design.gamma,
            closed_loop_norm: d.design.closed_loop_norm,
            riccati_residual: d.design.x.relative_residual.max(d.design.y.relative_residual),
        },
    );
    vr::set_decentralized_hinf_report(
        values,
        &DecentralizedHinfReport {
            siso_order_full: i32::try_from(d.siso_full.states())
                .map_err(|_| "the SISO order does not fit an Integer")?,
            fastest_discarded_pole: d.discarded.iter().map(|p| p.norm()).fold(0.0, f64::max),
            crossover,
            phase_margin: d.margins.phase_margin_deg.unwrap_or(f64::NAN),
            loop_change_at_crossover: d
                .loop_changes
                .iter()
                .find(|c| c.omega == crossover)
                .map_or(f64::NAN, |c| c.relative_change),
        },
    );
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &d.controller)?);
    Ok(Design { controller: d.controller, plant, parameters })
}
