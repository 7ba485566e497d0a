//! The DecentralizedPID FMU (DESIGNS.md section 4): one PID per diagonal loop, tuned by zero
//! placement for a crossover.

use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::pid::{decentralized, TunedLoop};
use crate::fmi2::variables::Values;
use crate::generated::blocks::PidLoops;
use crate::generated::decentralizedpid as vr;
use crate::model::Model;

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
    let t = vr::pid_tuning_parameters(values);
    let d = decentralized(&plant.system, t.z1, t.z2, t.n, t.w_c1, t.w_c2)?;
    vr::set_pid_loops(values, &loops_report(&d.loop1, &d.loop2));
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &d.controller)?);
    Ok(Design { controller: d.controller, plant, parameters })
}
