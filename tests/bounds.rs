//! Every declared bound of every FMU is the accepted one, through the C ABI: for each parameter and
//! input with a finite `min` or `max` in its modelDescription (the generated tables), the bound itself
//! is accepted by fmi2SetReal / fmi2SetInteger, while the next representable value outside is refused
//! with fmi2Error and changes nothing. With the bound set (the others at their defaults) the plant
//! and every PI/PID controller initialize. An H-infinity synthesis, an LQR or a skyhook design can
//! fail inside the box of its bounds (the Riccati solutions stop existing: extreme weights, a plant
//! without a spring); those refusals are a clean fmi2Error at fmi2ExitInitializationMode, listed in
//! docs/SSP_AND_IMPORTERS.md, and counted here so that a change shows.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Causality, ModelInfo, StartValue, VarType, VariableInfo};
use halfcar_fmu::models::MODELS;
use std::ffi::CString;

struct Instance(fmi2Component);

impl Instance {
    /// An instance given the FMU's resources folder of the source tree (the Road's table file).
    fn new(id: &str, guid: &str) -> Instance {
        let functions = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let name = CString::new("bounds").unwrap();
        let guid = CString::new(guid).unwrap();
        let resources = format!("file://{}/src/interface/resources/{id}", env!("CARGO_MANIFEST_DIR"));
        let resources = CString::new(resources).unwrap();
        let c = unsafe {
            fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), resources.as_ptr(), &functions, 0, 0)
        };
        assert!(!c.is_null());
        assert_eq!(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }, fmi2OK);
        Instance(c)
    }

    fn set(&self, vr: usize, info: &VariableInfo, value: f64) -> fmi2Status {
        let vr = vr as fmi2ValueReference;
        match info.var_type {
            VarType::Real => unsafe { fmi2SetReal(self.0, &vr, 1, &value) },
            VarType::Integer => {
                let v = value as fmi2Integer;
                unsafe { fmi2SetInteger(self.0, &vr, 1, &v) }
            }
            _ => unreachable!(),
        }
    }

    /// In initialization mode (fmi2Get is not allowed before it).
    fn get(&self, vr: usize, info: &VariableInfo) -> f64 {
        let vr = vr as fmi2ValueReference;
        match info.var_type {
            VarType::Real => {
                let mut v = f64::NAN;
                assert_eq!(unsafe { fmi2GetReal(self.0, &vr, 1, &mut v) }, fmi2OK);
                v
            }
            _ => {
                let mut v = 0;
                assert_eq!(unsafe { fmi2GetInteger(self.0, &vr, 1, &mut v) }, fmi2OK);
                f64::from(v)
            }
        }
    }

    fn enter_initialization(&self) {
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.0) }, fmi2OK);
    }

    fn exit_initialization(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.0) }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.0) };
    }
}

/// The next representable value beyond `bound` (away from the accepted range) for the type.
fn outside(info: &VariableInfo, bound: f64, below: bool) -> f64 {
    match (info.var_type, below) {
        (VarType::Integer, true) => bound - 1.0,
        (VarType::Integer, false) => bound + 1.0,
        (_, true) => bound.next_down(),
        (_, false) => bound.next_up(),
    }
}

/// The bounds of one model: (how many were checked, failures, controller designs refused at a bound).
fn check_bounds(info: &'static ModelInfo) -> (usize, Vec<String>, Vec<String>) {
    let mut checked = 0;
    let mut failures = Vec::new();
    let mut design_refusals = Vec::new();
    for (vr, variable) in info.variables.iter().enumerate() {
        let settable = matches!(variable.causality, Causality::Parameter | Causality::Input);
        if !settable || !matches!(variable.var_type, VarType::Real | VarType::Integer) {
            continue;
        }
        for (bound, below) in [(variable.min, true), (variable.max, false)] {
            // Nothing beyond the Integer type's own range is representable to try.
            let type_limit = variable.var_type == VarType::Integer
                && (bound == f64::from(fmi2Integer::MAX) || bound == f64::from(fmi2Integer::MIN));
            if !bound.is_finite() || type_limit {
                continue;
            }
            checked += 1;
            let id = info.model_identifier;
            let fmu = Instance::new(id, info.guid);
            let start = match variable.start {
                Some(StartValue::Real(x)) => x,
                Some(StartValue::Integer(i)) => f64::from(i),
                _ => unreachable!("parameters and inputs have start values"),
            };
            let beyond = outside(variable, bound, below);
            if fmu.set(vr, variable, beyond) != fmi2Error {
                failures.push(format!("{id}.{} = {beyond:e} (beyond {bound:e}) accepted", variable.name));
            }
            fmu.enter_initialization();
            if fmu.get(vr, variable) != start {
                failures.push(format!("{id}.{}: the refused value was stored", variable.name));
            }
            if fmu.set(vr, variable, bound) != fmi2OK {
                failures.push(format!("{id}.{} = {bound:e} (its bound) refused by fmi2Set", variable.name));
                continue;
            }
            if fmu.exit_initialization() != fmi2OK {
                let refusal = format!("{id}.{} = {bound:e}", variable.name);
                if info.index_of("u1").is_some() && variable.causality == Causality::Parameter {
                    design_refusals.push(refusal);
                } else {
                    failures.push(format!("{refusal} (its bound) refused at initialization"));
                }
            }
        }
    }
    (checked, failures, design_refusals)
}

#[test]
fn every_declared_bound_is_accepted_and_the_next_value_beyond_it_refused() {
    // One thread per model: the H-infinity syntheses at each bound take most of the time.
    let results: Vec<_> = std::thread::scope(|scope| {
        let workers: Vec<_> = MODELS.iter().map(|entry| scope.spawn(|| check_bounds(entry.info))).collect();
        workers.into_iter().map(|w| w.join().expect("a model's bounds checked")).collect()
    });
    let checked: usize = results.iter().map(|r| r.0).sum();
    let failures: Vec<String> = results.iter().flat_map(|r| r.1.clone()).collect();
    let design_refusals: Vec<String> = results.iter().flat_map(|r| r.2.clone()).collect();
    assert!(checked > 150, "only {checked} bounds checked");
    println!("{checked} bounds; controller designs that fail at a bound: {}", design_refusals.join(", "));
    // failed syntheses or designs, and H-infinity designs of another order than the
    // modelDescription declares
    assert_eq!(design_refusals.len(), 26, "{design_refusals:?}");
    assert!(failures.is_empty(), "{} of {checked} bounds wrong:\n{}", failures.len(), failures.join("\n"));
}
