//! The registry of the FMUs this library serves, matched by GUID in `fmi2Instantiate`.

use crate::generated;
use crate::halfcar::HalfCarModel;
use crate::model::{Model, ModelEntry};

fn new_half_car() -> Box<dyn Model> {
    Box::new(HalfCarModel::default())
}

pub static MODELS: &[ModelEntry] = &[ModelEntry { info: &generated::halfcar::INFO, create: new_half_car }];
