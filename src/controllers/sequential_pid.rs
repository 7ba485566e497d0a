//! The SequentialPID FMU (DESIGNS.md section 5): loop 1 u2 <- e_x_b on G12, then loop 2
//! u1 <- e_phi on the plant with loop 1 closed; the printed gains of eq. (18), (19) one switch away.

use super::decentralized_pid::loops_report;
use super::limited::ControllerModel;
use super::{closed_loop_report, plant_of, Design};
use crate::design::pid::PidTuning;
use crate::design::sequential;
use crate::fmi2::variables::Values;
use crate::generated::sequentialpid as vr;
use crate::model::Model;

static INPUTS: &[usize] = &[vr::X_B, vr::PHI, vr::X_B_REF, vr::PHI_REF];

pub fn new_model() -> Box<dyn Model> {
    Box::new(ControllerModel::new(design, INPUTS, [vr::U1, vr::U2], vr::OUTPUT_LIMITS))
}

fn design(values: &mut Values) -> Result<Design, String> {
    let parameters = vr::plant_parameters(values);
    let plant = plant_of(&parameters)?;
    let spec = vr::sequential_pid_design(values);
    let s = if spec.use_printed_gains {
        sequential::printed(&plant.system)?
    } else {
        let t = |w_c| PidTuning { z1: spec.z1, z2: spec.z2, n: spec.n, w_c };
        sequential::design(&plant.system, t(spec.w_c1), t(spec.w_c2))?
    };
    vr::set_pid_loops(values, &loops_report(&s.loop1, &s.loop2));
    vr::set_closed_loop_report(values, &closed_loop_report(&parameters, &plant, &s.controller)?);
    Ok(Design { controller: s.controller, plant, parameters })
}
