//! The registry of the FMUs this library serves, matched by GUID in `fmi2Instantiate`.

use crate::controllers;
use crate::generated;
use crate::halfcar::HalfCarModel;
use crate::model::{Model, ModelEntry};
use crate::road;

fn new_half_car() -> Box<dyn Model> {
    Box::new(HalfCarModel::default())
}

pub static MODELS: &[ModelEntry] = &[
    ModelEntry { info: &generated::halfcar::INFO, create: new_half_car },
    ModelEntry { info: &generated::centralizedpi::INFO, create: controllers::centralized_pi::new_model },
    ModelEntry {
        info: &generated::decentralizedpiinverse::INFO,
        create: controllers::decentralized_pi_inverse::new_model,
    },
    ModelEntry {
        info: &generated::decentralizedpistatefeedback::INFO,
        create: controllers::decentralized_pi_state_feedback::new_model,
    },
    ModelEntry { info: &generated::decentralizedpid::INFO, create: controllers::decentralized_pid::new_model },
    ModelEntry { info: &generated::sequentialpid::INFO, create: controllers::sequential_pid::new_model },
    ModelEntry { info: &generated::centralizedhinf::INFO, create: controllers::centralized_hinf::new_model },
    ModelEntry { info: &generated::decentralizedhinf::INFO, create: controllers::decentralized_hinf::new_model },
    ModelEntry { info: &generated::road::INFO, create: road::new_model },
    ModelEntry { info: &generated::lqr::INFO, create: controllers::lqr::new_model },
    ModelEntry { info: &generated::skyhook::INFO, create: controllers::skyhook::new_model },
    ModelEntry { info: &generated::ukf_stc::INFO, create: controllers::ukf_stc::new_model },
];
