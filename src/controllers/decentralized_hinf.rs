//! The DecentralizedHinf FMU (DESIGNS.md section 7): K = Dec diag(k_red, k_red), the inverse
//! decoupler of PI method 1 and one reduced SISO H-infinity controller per loop (eq. 15-17).
//!
//! `preset` = 0 designs with the weight parameters as set; `preset` = 1, 2 designs with one of
//! the weights of [`PRESETS`] (found by `cargo run --release --example hinf_levels`,
//! docs/LEVELS.md), and then every weight parameter it sets must be left at its declared default:
//! a preset never silently overrides a value the user set.
//!
//! The FMU declares as many states as its largest design has; a design of lower order leaves the
//! states beyond its own at zero (x' = 0, no input, no output).

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, refuse_set_beside_preset, Design};
use crate::design::hinf::{decentralized, DecentralizedSpec, GammaSpec, Weight};
use crate::design::Controller;
use crate::fmi2::variables::Values;
use crate::generated::blocks::{DecentralizedHinfDesign, DecentralizedHinfReport, HinfReport};
use crate::generated::decentralizedhinf as vr;
use crate::interface::fmus::DECENTRALIZED_HINF_PRESETS;
use crate::lti::StateSpace;
use crate::model::Model;
use nalgebra::DMatrix;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

/// The weight a preset sets: Skogestad's ((s / M^(1/n) + omega_B) / (s + omega_B A^(1/n)))^n, the
/// control weight Wu and the residualization cutoff of the SISO controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    pub name: &'static str,
    pub ws_m: f64,
    pub ws_a: f64,
    pub ws_omega_b: f64,
    pub ws_order: i32,
    pub wu: f64,
    pub reduction_cutoff: f64,
}

/// `preset` = 1, 2 (docs/LEVELS.md has the search that picked each and what it costs).
pub const PRESETS: [Preset; DECENTRALIZED_HINF_PRESETS] = [
    // The default design with omega_B 5 times higher: peak |x_b| below 0.1 mm.
    Preset {
        name: "sub_0.1mm",
        ws_m: 2.0,
        ws_a: 1e-4,
        ws_omega_b: 500.0,
        ws_order: 1,
        wu: 1e-11,
        reduction_cutoff: 1e6,
    },
    // RMS x_b and phi at or below the paper's Table IV; no reduction (the roll-off near 1.1e7 rad/s
    // is the controller's own).
    Preset { name: "table_iv", ws_m: 2.0, ws_a: 1e-8, ws_omega_b: 1e5, ws_order: 2, wu: 1e-5, reduction_cutoff: 1e12 },
];

/// The preset `number` (1, 2), None for any other number.
#[must_use]
pub fn preset(number: i32) -> Option<Preset> {
    usize::try_from(number).ok().and_then(|k| k.checked_sub(1)).and_then(|k| PRESETS.get(k)).copied()
}

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

/// The design parameters with the preset applied: `preset` = 0 leaves them as they are; a preset
/// replaces the weight parameters, which must then be at their declared defaults.
///
/// # Errors
/// An unknown preset, or a weight parameter set while a preset is chosen.
pub fn with_preset(design: &DecentralizedHinfDesign) -> Result<DecentralizedHinfDesign, String> {
    if design.preset == 0 {
        return Ok(design.clone());
    }
    let chosen = preset(design.preset).ok_or_else(|| {
        format!("preset = {} is not one of 0 (the weight parameters as set), 1 .. {}", design.preset, PRESETS.len())
    })?;
    let defaults = DecentralizedHinfDesign::default();
    #[allow(clippy::float_cmp)] // "left at its declared default": the exact start value
    let at_default = [
        ("ws_M", design.ws_m == defaults.ws_m),
        ("ws_A", design.ws_a == defaults.ws_a),
        ("ws_omega_B", design.ws_omega_b == defaults.ws_omega_b),
        ("ws_order", design.ws_order == defaults.ws_order),
        ("wu", design.wu == defaults.wu),
        ("reduction_cutoff", design.reduction_cutoff == defaults.reduction_cutoff),
    ];
    refuse_set_beside_preset(design.preset, chosen.name, "weight", &at_default)?;
    Ok(DecentralizedHinfDesign {
        ws_m: chosen.ws_m,
        ws_a: chosen.ws_a,
        ws_omega_b: chosen.ws_omega_b,
        ws_order: chosen.ws_order,
        wu: chosen.wu,
        reduction_cutoff: chosen.reduction_cutoff,
        ..design.clone()
    })
}

/// The design spec of the FMU's design parameters (the preset applied).
///
/// # Errors
/// As [`with_preset`], and a weight out of range.
pub fn spec_of(design: &DecentralizedHinfDesign) -> Result<DecentralizedSpec, String> {
    let design = with_preset(design)?;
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

/// The controller with `count - order` states appended that stay at zero (x' = 0, no input, no
/// output): the FMU's declared number of states for any design up to that order.
fn padded(controller: Controller, count: usize) -> Result<Controller, String> {
    let k = &controller.system;
    let n = k.states();
    if n > count {
        return Err(format!(
            "the design has order {n}, more than the {count} states the FMU declares (Model Exchange needs \
             their number fixed): choose a lower ws_order, or a reduction_cutoff below the controller's roll-off"
        ));
    }
    let mut a = DMatrix::zeros(count, count);
    a.view_mut((0, 0), (n, n)).copy_from(k.a());
    let mut b = DMatrix::zeros(count, k.inputs());
    b.rows_mut(0, n).copy_from(k.b());
    let mut c = DMatrix::zeros(k.outputs(), count);
    c.columns_mut(0, n).copy_from(k.c());
    let system = StateSpace::new(a, b, c, k.d().clone()).map_err(|e| e.to_string())?;
    Ok(Controller { system, measurement: controller.measurement })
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
    Ok(Design { controller: padded(d.controller, vr::INFO.states.len())?, plant, parameters })
}
