//! The DecentralizedPID FMU (DESIGNS.md section 4): one PID per diagonal loop, tuned by zero
//! placement for a crossover.
//!
//! `preset` = 0 tunes with z1, z2, N, w_c1, w_c2 as set; `preset` = 1 tunes with [`PRESET`] (the
//! smallest peak |x_b| over the bump under a robustness floor, found by `cargo run --release
//! --example pid_levels`, docs/LEVELS.md), and those five parameters must then stay at their
//! declared defaults: a preset never silently overrides a value the user set.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, refuse_set_beside_preset, Design};
use crate::design::pid::{decentralized, TunedLoop};
use crate::fmi2::variables::Values;
use crate::generated::blocks::{PidLoops, PidTuningParameters};
use crate::generated::decentralizedpid as vr;
use crate::model::Model;

/// The tuning a preset sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidPreset {
    pub name: &'static str,
    pub z1: f64,
    pub z2: f64,
    pub n: f64,
    pub w_c1: f64,
    pub w_c2: f64,
}

/// `preset` = 1: the grid point of `examples/pid_levels.rs` with the smallest peak |x_b| under its
/// floor (w_c1 = 3 x 10^0.8 rad/s to 4 digits; docs/LEVELS.md has the floor and what it costs).
pub const PRESET: PidPreset = PidPreset { name: "robust_best", z1: 3.0, z2: 6.0, n: 1e4, w_c1: 18.93, w_c2: 3.0 };

/// The tuning parameters with the preset applied: `preset` = 0 leaves them as they are, 1 replaces
/// them with [`PRESET`]'s, which must then be at their declared defaults.
///
/// # Errors
/// An unknown preset, or a tuning parameter set while the preset is chosen.
pub fn with_preset(t: &PidTuningParameters) -> Result<PidTuningParameters, String> {
    match t.preset {
        0 => return Ok(t.clone()),
        1 => {}
        other => {
            return Err(format!("preset = {other} is not one of 0 (z1, z2, N, w_c1, w_c2 as set), 1 ({})", PRESET.name))
        }
    }
    let defaults = PidTuningParameters::default();
    #[allow(clippy::float_cmp)] // "left at its declared default": the exact start value
    let at_default = [
        ("z1", t.z1 == defaults.z1),
        ("z2", t.z2 == defaults.z2),
        ("N", t.n == defaults.n),
        ("w_c1", t.w_c1 == defaults.w_c1),
        ("w_c2", t.w_c2 == defaults.w_c2),
    ];
    refuse_set_beside_preset(t.preset, PRESET.name, "tuning", &at_default)?;
    Ok(PidTuningParameters {
        z1: PRESET.z1,
        z2: PRESET.z2,
        n: PRESET.n,
        w_c1: PRESET.w_c1,
        w_c2: PRESET.w_c2,
        ..t.clone()
    })
}

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

/// The gains and phase margins of both loops (shared with the SequentialPID FMU).
pub fn loops_report(loop1: &TunedLoop, loop2: &TunedLoop) -> PidLoops {
    let (g1, g2) = (loop1.gains, loop2.gains);
    PidLoops {
        p1: g1.p,
        i1: g1.i,
        d1: g1.d,
        n1: g1.n,
        phase_margin1: loop1.phase_margin_deg,
        p2: g2.p,
        i2: g2.i,
        d2: g2.d,
        n2: g2.n,
        phase_margin2: loop2.phase_margin_deg,
    }
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let t = with_preset(&vr::pid_tuning_parameters(values))?;
    let d = decentralized(&plant.system, t.z1, t.z2, t.n, t.w_c1, t.w_c2)?;
    vr::set_pid_loops(values, &loops_report(&d.loop1, &d.loop2));
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &d.controller)?);
    Ok(Design { controller: d.controller, plant, parameters })
}
