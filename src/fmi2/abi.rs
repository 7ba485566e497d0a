//! The exported FMI 2.0 co-simulation functions, with the standard's exact C names and signatures
//! (fmi2Functions.h / fmi2FunctionTypes.h of FMI 2.0.x, declared anew in `types.rs`).
//!
//! Every function: catches panics (none unwinds into C), refuses a component that is not a live
//! instance (a registry of their addresses, never a read through the pointer), checks the state
//! machine and the instance's kind (Co-Simulation or Model Exchange), turns the C arguments into checked Rust slices (null pointers are
//! refused), then calls the instance. A refused call returns fmi2Error, logs why through the
//! importer's logger, and leaves the instance as it was.
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use super::instance::{allowed, c_str, Instance, Kind, MAX_INSTANCES};
use super::resources::resource_folder;
use super::types::*;
use super::variables::{Value, Values, VarType};
use crate::model::ModelEntry;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `body` on the instance behind `c` if the call is allowed in its state.
unsafe fn guarded(
    c: fmi2Component,
    function: &str,
    mask: u32,
    body: impl FnOnce(&mut Instance) -> Result<fmi2Status, String>,
) -> fmi2Status {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let Some(instance) = Instance::from_component(c) else { return fmi2Error };
        let result = instance.check_state(function, mask).and_then(|()| body(instance));
        match result {
            Ok(status) => status,
            Err(message) => {
                instance.log_error(function, &message);
                fmi2Error
            }
        }
    }));
    outcome.unwrap_or_else(|panic| {
        let reason = panic
            .downcast_ref::<&str>()
            .map(std::string::ToString::to_string)
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        // The panic may have left the instance half-updated: only reset, get and free from here.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            if let Some(instance) = Instance::from_component(c) {
                instance.enter_error_state();
                instance.log_error(function, &format!("internal error (please report): {reason}"));
            }
        }));
        fmi2Error
    })
}

/// The refusal of a null pointer argument (built only when it happens).
#[cold]
#[inline(never)]
fn null_pointer(argument: &str) -> String {
    format!("argument '{argument}' is a null pointer")
}

/// An input array of `n` elements; null only when `n` is 0.
#[inline]
unsafe fn input<'a, T>(pointer: *const T, n: usize, argument: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(null_pointer(argument));
    }
    Ok(std::slice::from_raw_parts(pointer, n))
}

/// An output array of `n` elements; null only when `n` is 0.
#[inline]
unsafe fn output<'a, T>(pointer: *mut T, n: usize, argument: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(null_pointer(argument));
    }
    Ok(std::slice::from_raw_parts_mut(pointer, n))
}

/// A single output value.
unsafe fn out_ref<'a, T>(pointer: *mut T, argument: &str) -> Result<&'a mut T, String> {
    pointer.as_mut().ok_or_else(|| null_pointer(argument))
}

fn ok(_: ()) -> fmi2Status {
    fmi2OK
}

// ---------------------------------------------------------------- inquire, logging, lifecycle

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const fmi2Char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const fmi2Char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING, |instance| {
        let pointers = input(categories, nCategories, "categories")?;
        let names = pointers
            .iter()
            .map(|p| c_str(*p, "categories[i]").map(str::to_string))
            .collect::<Result<Vec<String>, String>>()?;
        instance.set_debug_logging(loggingOn != fmi2False, &names).map(ok)
    })
}

/// The models this binary serves, chosen by the GUID the importer hands over.
fn find_model(guid: &str) -> Option<&'static ModelEntry> {
    crate::models::MODELS.iter().find(|entry| entry.info.guid == guid)
}

/// Logs through the importer's logger before an instance exists.
unsafe fn log_without_instance(functions: &fmi2CallbackFunctions, name: fmi2String, message: &str) {
    if let Some(logger) = functions.logger {
        let name = if name.is_null() { c"?".as_ptr() } else { name };
        if let Ok(message) = CString::new(format!("fmi2Instantiate: {}", message.replace('%', " percent"))) {
            logger(functions.componentEnvironment, name, fmi2Error, c"logStatusError".as_ptr(), message.as_ptr());
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = visible;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // Without callbacks there is no one to tell what went wrong.
        let Some(functions) = functions.as_ref() else { return std::ptr::null_mut() };
        let functions = *functions;
        let fail = |message: String| {
            log_without_instance(&functions, instanceName, &message);
            std::ptr::null_mut()
        };
        let name = match c_str(instanceName, "instanceName") {
            Ok("") => return fail("the instance name is empty".into()),
            Ok(name) => name,
            Err(e) => return fail(e),
        };
        let guid = match c_str(fmuGUID, "fmuGUID") {
            Ok(guid) => guid,
            Err(e) => return fail(e),
        };
        let Some(entry) = find_model(guid) else {
            let known: Vec<String> =
                crate::models::MODELS.iter().map(|m| format!("{} {}", m.info.model_identifier, m.info.guid)).collect();
            return fail(format!(
                "GUID mismatch: {guid} is not the GUID of this FMU (this binary serves: {})",
                known.join(", ")
            ));
        };
        let kind = match fmuType {
            fmi2CoSimulation => Kind::CoSimulation,
            fmi2ModelExchange if entry.info.model_exchange => Kind::ModelExchange,
            fmi2ModelExchange => {
                return fail(format!(
                    "{} does not support Model Exchange: only Co-Simulation is offered",
                    entry.info.model_identifier
                ))
            }
            other => return fail(format!("unknown fmuType {other} (0 = Model Exchange, 1 = Co-Simulation)")),
        };
        // Optional (null or not a file URI: a model that needs its resources says so when it reads them).
        let resources = c_str(fmuResourceLocation, "fmuResourceLocation").ok().and_then(resource_folder);
        let Ok(name) = CString::new(name) else { return std::ptr::null_mut() };
        let instance = Instance::new(entry, kind, name, functions, loggingOn != fmi2False, resources);
        instance
            .log_debug("logEvents", || format!("instantiated {} ({})", entry.info.model_identifier, entry.info.guid));
        match instance.register() {
            Some(component) => component,
            None => fail(format!("{MAX_INSTANCES} instances are alive: free one before instantiating another")),
        }
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        Instance::free(c);
    }));
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let _ = (toleranceDefined, tolerance);
    guarded(c, "fmi2SetupExperiment", allowed::SETUP_EXPERIMENT, |instance| {
        let stop = (stopTimeDefined != fmi2False).then_some(stopTime);
        instance.setup_experiment(startTime, stop).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2EnterInitializationMode", allowed::ENTER_INITIALIZATION, |i| i.enter_initialization_mode().map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2ExitInitializationMode", allowed::EXIT_INITIALIZATION, |i| i.exit_initialization_mode().map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2Terminate", allowed::TERMINATE, |i| i.terminate().map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2Reset", allowed::RESET, |i| i.reset().map(ok))
}

// ---------------------------------------------------------------- get and set

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetReal", allowed::GET, |instance| {
        let (vrs, out) = (input(vr, nvr, "vr")?, output(value, nvr, "value")?);
        instance.get_reals(vrs, out).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2GetInteger", allowed::GET, |instance| {
        let (vrs, out) = (input(vr, nvr, "vr")?, output(value, nvr, "value")?);
        instance.get(vrs, out, VarType::Integer, Values::integer).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2GetBoolean", allowed::GET, |instance| {
        let (vrs, out) = (input(vr, nvr, "vr")?, output(value, nvr, "value")?);
        let boolean = |values: &Values, vr: usize| fmi2Boolean::from(values.boolean(vr));
        instance.get(vrs, out, VarType::Boolean, boolean).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2GetString", allowed::GET, |instance| {
        let (vrs, out) = (input(vr, nvr, "vr")?, output(value, nvr, "value")?);
        let mut strings = vec![String::new(); nvr];
        let string = |values: &Values, vr: usize| values.string(vr).to_string();
        instance.get(vrs, &mut strings, VarType::String, string)?;
        out.copy_from_slice(&instance.keep_strings(strings));
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2SetReal", allowed::SET, |instance| {
        let (vrs, values) = (input(vr, nvr, "vr")?, input(value, nvr, "value")?);
        instance.set_reals(vrs, values).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2SetInteger", allowed::SET, |instance| {
        let (vrs, values) = (input(vr, nvr, "vr")?, input(value, nvr, "value")?);
        instance.set(vrs, VarType::Integer, |i| Value::Integer(values[i])).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2SetBoolean", allowed::SET, |instance| {
        let (vrs, values) = (input(vr, nvr, "vr")?, input(value, nvr, "value")?);
        if let Some(bad) = values.iter().find(|v| **v != fmi2True && **v != fmi2False) {
            return Err(format!("{bad} is neither fmi2True (1) nor fmi2False (0)"));
        }
        instance.set(vrs, VarType::Boolean, |i| Value::Boolean(values[i] == fmi2True)).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2SetString", allowed::SET, |instance| {
        let (vrs, pointers) = (input(vr, nvr, "vr")?, input(value, nvr, "value")?);
        let strings = pointers
            .iter()
            .map(|p| c_str(*p, "value[i]").map(str::to_string))
            .collect::<Result<Vec<String>, String>>()?;
        instance.set(vrs, VarType::String, |i| Value::String(strings[i].clone())).map(ok)
    })
}

// ---------------------------------------------------------------- FMU state

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2GetFMUstate", allowed::FMU_STATE, |instance| {
        let slot = out_ref(FMUstate, "FMUstate")?;
        *slot = instance.get_fmu_state(*slot)?;
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2SetFMUstate", allowed::FMU_STATE, |instance| instance.set_fmu_state(FMUstate).map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    guarded(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |instance| {
        let slot = out_ref(FMUstate, "FMUstate")?;
        instance.free_fmu_state(*slot)?;
        *slot = std::ptr::null_mut();
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializedFMUstateSize", allowed::FMU_STATE, |instance| {
        let size = out_ref(size, "size")?;
        *size = instance.serialize_fmu_state(FMUstate)?.len();
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guarded(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |instance| {
        let bytes = instance.serialize_fmu_state(FMUstate)?;
        if size < bytes.len() {
            return Err(format!("the buffer holds {size} bytes, the state needs {}", bytes.len()));
        }
        let buffer = output(serializedState.cast::<u8>(), bytes.len(), "serializedState")?;
        buffer.copy_from_slice(&bytes);
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guarded(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |instance| {
        let slot = out_ref(FMUstate, "FMUstate")?;
        let bytes = input(serializedState.cast::<u8>(), size, "serializedState")?;
        let new_state = instance.deserialize_fmu_state(bytes)?;
        if !slot.is_null() {
            // The importer hands back a state to be overwritten: drop the old one if it is ours.
            let _ = instance.free_fmu_state(*slot);
        }
        *slot = new_state;
        Ok(fmi2OK)
    })
}

// ---------------------------------------------------------------- derivatives

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);
    guarded(c, "fmi2GetDirectionalDerivative", allowed::DIRECTIONAL_DERIVATIVE, |_| {
        Err("directional derivatives are not provided (providesDirectionalDerivative=\"false\")".into())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2SetRealInputDerivatives", allowed::SET_INPUT_DERIVATIVES, |instance| {
        let (vrs, orders, values) = (input(vr, nvr, "vr")?, input(order, nvr, "order")?, input(value, nvr, "value")?);
        instance.set_input_derivatives(vrs, orders, values).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    guarded(c, "fmi2GetRealOutputDerivatives", allowed::GET_OUTPUT_DERIVATIVES, |instance| {
        let (vrs, orders, out) = (input(vr, nvr, "vr")?, input(order, nvr, "order")?, output(value, nvr, "value")?);
        instance.get_output_derivatives(vrs, orders, out).map(ok)
    })
}

// ---------------------------------------------------------------- stepping and status

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    guarded(c, "fmi2DoStep", allowed::DO_STEP, |instance| {
        instance.do_step(currentCommunicationPoint, communicationStepSize).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2CancelStep", allowed::CANCEL_STEP, |_| Ok(fmi2OK))
}

fn no_status(kind: fmi2StatusKind, getter: &str) -> String {
    format!("status kind {kind} is not provided by {getter}: fmi2DoStep is synchronous and never returns fmi2Pending")
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    guarded(c, "fmi2GetStatus", allowed::STATUS, |_| {
        out_ref(value, "value")?;
        Err(no_status(s, "fmi2GetStatus"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    guarded(c, "fmi2GetRealStatus", allowed::STATUS, |instance| {
        let value = out_ref(value, "value")?;
        if s != fmi2LastSuccessfulTime {
            return Err(no_status(s, "fmi2GetRealStatus"));
        }
        *value = instance.time();
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guarded(c, "fmi2GetIntegerStatus", allowed::STATUS, |_| {
        out_ref(value, "value")?;
        Err(no_status(s, "fmi2GetIntegerStatus"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guarded(c, "fmi2GetBooleanStatus", allowed::STATUS, |_| {
        let value = out_ref(value, "value")?;
        if s != fmi2Terminated {
            return Err(no_status(s, "fmi2GetBooleanStatus"));
        }
        // The slave never asks to end the simulation early.
        *value = fmi2False;
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    guarded(c, "fmi2GetStringStatus", allowed::STATUS, |_| {
        out_ref(value, "value")?;
        Err(no_status(s, "fmi2GetStringStatus"))
    })
}

// ---------------------------------------------------------------- Model Exchange

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2EnterEventMode", allowed::ENTER_EVENT_MODE, |i| i.enter_event_mode().map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, fmi2eventInfo: *mut fmi2EventInfo) -> fmi2Status {
    guarded(c, "fmi2NewDiscreteStates", allowed::NEW_DISCRETE_STATES, |instance| {
        let info = out_ref(fmi2eventInfo, "fmi2eventInfo")?;
        let update = instance.new_discrete_states()?;
        let next = update.next_time_event;
        *info = fmi2EventInfo {
            valuesOfContinuousStatesChanged: fmi2Boolean::from(update.states_changed),
            nominalsOfContinuousStatesChanged: fmi2Boolean::from(update.nominals_changed),
            nextEventTimeDefined: fmi2Boolean::from(next.is_some()),
            nextEventTime: next.unwrap_or(0.0),
            ..fmi2EventInfo::default()
        };
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    guarded(c, "fmi2EnterContinuousTimeMode", allowed::ENTER_CONTINUOUS_TIME_MODE, |i| {
        i.enter_continuous_time_mode().map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    guarded(c, "fmi2CompletedIntegratorStep", allowed::COMPLETED_INTEGRATOR_STEP, |_| {
        let enter = out_ref(enterEventMode, "enterEventMode")?;
        let terminate = out_ref(terminateSimulation, "terminateSimulation")?;
        // State events are found by the importer from the event indicators; time events are
        // announced by fmi2NewDiscreteStates.
        *enter = fmi2False;
        *terminate = fmi2False;
        Ok(fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    guarded(c, "fmi2SetTime", allowed::SET_TIME, |i| i.set_time(time).map(ok))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    guarded(c, "fmi2SetContinuousStates", allowed::SET_CONTINUOUS_STATES, |instance| {
        instance.set_continuous_states(input(x, nx, "x")?).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    guarded(c, "fmi2GetDerivatives", allowed::GET_DERIVATIVES, |instance| {
        instance.get_derivatives(output(derivatives, nx, "derivatives")?).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    guarded(c, "fmi2GetEventIndicators", allowed::GET_DERIVATIVES, |instance| {
        instance.get_event_indicators(output(eventIndicators, ni, "eventIndicators")?).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    guarded(c, "fmi2GetContinuousStates", allowed::GET_CONTINUOUS_STATES, |instance| {
        instance.get_continuous_states(output(x, nx, "x")?).map(ok)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    guarded(c, "fmi2GetNominalsOfContinuousStates", allowed::GET_NOMINALS, |instance| {
        instance.get_nominals(output(x_nominal, nx, "x_nominal")?).map(ok)
    })
}
