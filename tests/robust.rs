//! What a hostile importer tries, through the exported C ABI of every FMU: calls that must be
//! answered in bounded time with fmi2Error and the reason (steps beyond the system's time
//! scales, calls of the other kind, crafted FMU states, non-finite results, stray pointers), and
//! legal calls that must be answered without a caught panic.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Causality, ModelInfo, VarType};
use halfcar_fmu::models::MODELS;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::null_mut;
use std::sync::mpsc;
use std::sync::Mutex;
use std::time::Duration;

type Log = Mutex<Vec<String>>;

extern "C" fn record(
    env: *mut c_void,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    message: fmi2String,
) {
    // SAFETY: env is the &Log handed to fmi2Instantiate; the message is NUL-terminated.
    let log = unsafe { &*(env as *const Log) };
    let text = unsafe { CStr::from_ptr(message as *const c_char) }.to_string_lossy().into_owned();
    log.lock().unwrap().push(text);
}

/// An instance with a recording logger (a non-variadic logger, as in tests/abi.rs).
struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
    info: &'static ModelInfo,
}

// The component is used by one thread at a time (moved into the timed thread and back).
unsafe impl Send for Fmu {}

fn info(id: &str) -> &'static ModelInfo {
    MODELS.iter().find(|m| m.info.model_identifier == id).expect("a model").info
}

fn vr(info: &ModelInfo, name: &str) -> fmi2ValueReference {
    info.index_of(name).unwrap_or_else(|| panic!("{} has no {name}", info.model_identifier)) as fmi2ValueReference
}

impl Fmu {
    fn new(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
        let log: Box<Log> = Box::default();
        let functions = fmi2CallbackFunctions {
            logger: Some(unsafe {
                std::mem::transmute::<
                    *const (),
                    unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
                >(record as *const ())
            }),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*log as *const Log as *mut c_void,
        };
        let id = info.model_identifier;
        let resources =
            CString::new(format!("file://{}/src/interface/resources/{id}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let (name, guid) = (CString::new("robust").unwrap(), CString::new(info.guid).unwrap());
        let c = unsafe { fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), resources.as_ptr(), &functions, 0, 0) };
        assert!(!c.is_null(), "{id}");
        Fmu { c, log, info }
    }

    /// Set up and in Initialization Mode.
    fn initializing(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
        let fmu = Fmu::new(info, kind);
        unsafe {
            assert_eq!(fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
        }
        fmu
    }

    fn initialized(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
        let fmu = Fmu::initializing(info, kind);
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, fmi2OK, "{}: {:?}", info.model_identifier, fmu.log);
        fmu
    }

    fn set(&self, name: &str, value: f64) -> fmi2Status {
        let r = vr(self.info, name);
        unsafe { fmi2SetReal(self.c, &r, 1, &value) }
    }

    fn set_integer(&self, name: &str, value: fmi2Integer) -> fmi2Status {
        let r = vr(self.info, name);
        unsafe { fmi2SetInteger(self.c, &r, 1, &value) }
    }

    fn get(&self, name: &str) -> (fmi2Status, f64) {
        let r = vr(self.info, name);
        let mut value = 0.0;
        (unsafe { fmi2GetReal(self.c, &r, 1, &mut value) }, value)
    }

    fn last(&self) -> String {
        self.log.lock().unwrap().last().cloned().unwrap_or_default()
    }

    /// No message of a caught panic was ever logged.
    fn assert_no_panic(&self) {
        let log = self.log.lock().unwrap();
        assert!(!log.iter().any(|m| m.contains("internal error")), "{}: {log:?}", self.info.model_identifier);
    }

    fn serialize(&self) -> Vec<u8> {
        let mut state: fmi2FMUstate = null_mut();
        let mut size = 0;
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.c, &mut state), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(self.c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(self.c, &mut state), fmi2OK);
            bytes
        }
    }

    /// fmi2DeSerializeFMUstate then fmi2SetFMUstate: the status of the first refusal.
    fn restore(&self, bytes: &[u8]) -> fmi2Status {
        let mut state: fmi2FMUstate = null_mut();
        unsafe {
            let status = fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut state);
            if status != fmi2OK {
                return status;
            }
            let status = fmi2SetFMUstate(self.c, state);
            assert_eq!(fmi2FreeFMUstate(self.c, &mut state), fmi2OK);
            status
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Runs `call` on another thread and fails the test if it does not return within 20 s.
fn timed<T: Send + 'static>(what: &str, call: impl FnOnce() -> T + Send + 'static) -> T {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(call());
    });
    receive.recv_timeout(Duration::from_secs(20)).unwrap_or_else(|_| panic!("{what} did not return within 20 s"))
}

/// The models with continuous states (a matrix exponential per step).
const DYNAMIC: [&str; 6] =
    ["HalfCar", "DecentralizedPIInverse", "DecentralizedPID", "SequentialPID", "CentralizedHinf", "DecentralizedHinf"];

#[test]
fn a_step_longer_than_the_system_can_be_computed_over_is_refused_at_once() {
    for entry in MODELS {
        let info = entry.info;
        let fmu = Fmu::initialized(info, fmi2CoSimulation);
        let (status, fmu) = timed(info.model_identifier, move || (unsafe { fmi2DoStep(fmu.c, 0.0, 1e40, 1) }, fmu));
        if DYNAMIC.contains(&info.model_identifier) {
            assert_eq!(status, fmi2Error, "{}", info.model_identifier);
            let message = fmu.last();
            assert!(message.contains("too long for the system's time scales"), "{}: {message}", info.model_identifier);
        }
        // Whatever the answer, the instance is still served.
        assert_eq!(unsafe { fmi2Reset(fmu.c) }, fmi2OK);
        fmu.assert_no_panic();
    }
}

#[test]
fn a_step_of_the_honest_vehicle_longer_than_its_time_scales_is_refused_at_once() {
    // The piecewise-affine stepping takes the same bounded matrix exponential as the linear plant:
    // refused with the reason, in bounded time, with every honest option (and with the tyres only).
    let info = info("HalfCar");
    let all = ["unilateral_tyres", "travel_limits", "actuator_saturation", "actuator_lag"];
    for options in [&all[..], &all[..1]] {
        let mut fmu = Fmu::initializing(info, fmi2CoSimulation);
        for name in options {
            let r = vr(info, name);
            assert_eq!(unsafe { fmi2SetBoolean(fmu.c, &r, 1, &fmi2True) }, fmi2OK, "{name}");
        }
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, fmi2OK, "{:?}", fmu.log);
        for step in [1e40, 1e12] {
            let (status, back) = timed("the honest HalfCar", move || (unsafe { fmi2DoStep(fmu.c, 0.0, step, 1) }, fmu));
            assert_eq!(status, fmi2Error, "{options:?}, step {step:e}");
            let message = back.last();
            assert!(message.contains("too long for the system's time scales"), "{options:?}: {message}");
            assert!(!message.contains("non-finite"), "{message}");
            assert_eq!(unsafe { fmi2Reset(back.c) }, fmi2OK);
            back.assert_no_panic();
            // after the reset the instance is set up again for the next step size
            unsafe {
                assert_eq!(fmi2SetupExperiment(back.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                assert_eq!(fmi2EnterInitializationMode(back.c), fmi2OK);
                for name in options {
                    let r = vr(info, name);
                    assert_eq!(fmi2SetBoolean(back.c, &r, 1, &fmi2True), fmi2OK, "{name}");
                }
                assert_eq!(fmi2ExitInitializationMode(back.c), fmi2OK);
            }
            fmu = back;
        }
    }
}

#[test]
fn plant_parameters_whose_model_cannot_be_computed_are_refused_before_the_first_step() {
    let info = info("HalfCar");
    for (name, value) in [("c_sf", 1e44), ("m_wf", 1e-38)] {
        let fmu = Fmu::new(info, fmi2CoSimulation);
        assert_eq!(fmu.set(name, value), fmi2Error, "{name}");
        assert!(fmu.last().contains("out of range"), "{}", fmu.last());
        // The same value in a crafted state (the checksum recomputed) is refused as well.
        let fmu = Fmu::initialized(info, fmi2CoSimulation);
        let mut bytes = fmu.serialize();
        Blob::parse(&bytes).set_real(&mut bytes, vr(info, name) as usize, value);
        assert_eq!(fmu.restore(&bytes), fmi2Error, "{name}");
        assert!(fmu.last().contains(&format!("{name} = {value}")), "{}", fmu.last());
    }
    // The library's own check, for its direct users: every value inside its declared range but the
    // system's time scales beyond what a step can compute.
    let mut values = halfcar_fmu::fmi2::variables::Values::new(info.variables);
    let mut model = (MODELS[0].create)();
    assert!(model.initialize(&mut values).is_ok());
    values.set_real(vr(info, "c_sf") as usize, 1e44);
    let refused = model.initialize(&mut values).unwrap_err();
    assert!(refused.contains("c_sf"), "{refused}");
}

/// The layout of a serialized state (src/fmi2/state.rs), read independently of the FMU's reader,
/// with the FNV-1a checksum recomputed after an edit.
struct Blob {
    time: usize,
    kind: usize,
    /// Offset of each value's tag.
    values: Vec<usize>,
}

impl Blob {
    fn parse(bytes: &[u8]) -> Blob {
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        assert_eq!(&bytes[..8], b"HCFMI2ST");
        let guid = u32_at(12);
        let payload = 16 + guid + 8;
        let kind = payload + 4;
        let time = kind + 2;
        let count_at = time + 8 + 1 + 8;
        let mut at = count_at + 4;
        let mut values = Vec::new();
        for _ in 0..u32_at(count_at) {
            values.push(at);
            at += 1 + match bytes[at] {
                0 => 8,
                1 => 4,
                2 => 1,
                _ => 4 + u32_at(at + 1),
            };
        }
        Blob { time, kind, values }
    }

    fn reseal(bytes: &mut [u8]) {
        let body = bytes.len() - 8;
        let hash = bytes[..body]
            .iter()
            .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3));
        bytes[body..].copy_from_slice(&hash.to_le_bytes());
    }

    fn set_real(&self, bytes: &mut [u8], vr: usize, value: f64) {
        let at = self.values[vr];
        assert_eq!(bytes[at], 0, "value {vr} is a Real");
        bytes[at + 1..at + 9].copy_from_slice(&value.to_le_bytes());
        Blob::reseal(bytes);
    }
}

#[test]
fn a_crafted_state_is_refused_with_the_field_that_no_call_could_have_set() {
    let info = info("HalfCar");
    let fmu = Fmu::initialized(info, fmi2CoSimulation);
    assert_eq!(unsafe { fmi2DoStep(fmu.c, 0.0, 1e-3, 1) }, fmi2OK);
    let good = fmu.serialize();
    assert_eq!(fmu.restore(&good), fmi2OK, "{}", fmu.last());
    let blob = Blob::parse(&good);
    type Edit<'a> = Box<dyn Fn(&mut Vec<u8>) + 'a>;
    let cases: [(&str, Edit, &str); 5] = [
        (
            "time NaN",
            Box::new(|b: &mut Vec<u8>| {
                b[blob.time..blob.time + 8].copy_from_slice(&f64::NAN.to_le_bytes());
                Blob::reseal(b);
            }),
            "time NaN is not finite",
        ),
        ("u1 NaN", Box::new(|b: &mut Vec<u8>| blob.set_real(b, vr(info, "u1") as usize, f64::NAN)), "u1 = NaN"),
        (
            "bump_height 1e300",
            Box::new(|b: &mut Vec<u8>| blob.set_real(b, vr(info, "bump_height") as usize, 1e300)),
            "bump_height = 10000000000",
        ),
        (
            "a state of the other kind",
            Box::new(|b: &mut Vec<u8>| {
                b[blob.kind] = fmi2ModelExchange as u8;
                Blob::reseal(b);
            }),
            "Model Exchange",
        ),
        (
            "an unknown kind",
            Box::new(|b: &mut Vec<u8>| {
                b[blob.kind] = 7;
                Blob::reseal(b);
            }),
            "unknown instance kind 7",
        ),
    ];
    for (what, edit, reason) in cases {
        let mut bytes = good.clone();
        edit(&mut bytes);
        assert_eq!(fmu.restore(&bytes), fmi2Error, "{what}");
        assert!(fmu.last().contains(reason), "{what}: {}", fmu.last());
    }
    // Nothing was lost: the instance steps on from where it was.
    assert_eq!(unsafe { fmi2DoStep(fmu.c, 1e-3, 1e-3, 1) }, fmi2OK, "{}", fmu.last());
    fmu.assert_no_panic();
}

#[test]
fn a_state_of_one_kind_is_refused_by_an_instance_of_the_other() {
    let info = info("HalfCar");
    let cs = Fmu::initialized(info, fmi2CoSimulation);
    let me = Fmu::initialized(info, fmi2ModelExchange);
    assert_eq!(me.restore(&cs.serialize()), fmi2Error);
    assert!(me.last().contains("state of a Co-Simulation instance"), "{}", me.last());
    assert_eq!(cs.restore(&me.serialize()), fmi2Error);
    assert!(cs.last().contains("state of a Model Exchange instance"), "{}", cs.last());
    // and the ME instance still refuses fmi2DoStep
    assert_eq!(unsafe { fmi2DoStep(me.c, 0.0, 1e-3, 1) }, fmi2Error);
}

/// Every function of one kind called on an instance of the other, each in a state where its own
/// kind would allow it (Initialization Mode or after it), with valid arguments.
#[test]
fn every_function_of_the_other_kind_is_refused() {
    for entry in MODELS.iter().filter(|m| m.info.model_exchange) {
        let info = entry.info;
        let n = info.states.len();
        let output = info.variables.iter().position(|v| v.causality == Causality::Output).unwrap() as u32;
        let input = info.inputs.first().map(|i| *i as u32);
        let mut x = vec![0.0; n];
        let mut flag = 0;
        let mut real = 0.0;
        let mut status = 0;
        let mut event = fmi2EventInfo::default();
        for phase in 0..2 {
            let cs = if phase == 0 {
                Fmu::initializing(info, fmi2CoSimulation)
            } else {
                Fmu::initialized(info, fmi2CoSimulation)
            };
            let me = if phase == 0 {
                Fmu::initializing(info, fmi2ModelExchange)
            } else {
                Fmu::initialized(info, fmi2ModelExchange)
            };
            let (c, m) = (cs.c, me.c);
            let order = 1;
            let me_calls: Vec<(&str, fmi2Status)> = unsafe {
                vec![
                    ("fmi2EnterEventMode", fmi2EnterEventMode(c)),
                    ("fmi2NewDiscreteStates", fmi2NewDiscreteStates(c, &mut event)),
                    ("fmi2EnterContinuousTimeMode", fmi2EnterContinuousTimeMode(c)),
                    ("fmi2CompletedIntegratorStep", fmi2CompletedIntegratorStep(c, 1, &mut flag, &mut flag)),
                    ("fmi2SetTime", fmi2SetTime(c, 0.0)),
                    ("fmi2SetContinuousStates", fmi2SetContinuousStates(c, x.as_ptr(), n)),
                    ("fmi2GetDerivatives", fmi2GetDerivatives(c, x.as_mut_ptr(), n)),
                    ("fmi2GetEventIndicators", fmi2GetEventIndicators(c, x.as_mut_ptr(), 0)),
                    ("fmi2GetContinuousStates", fmi2GetContinuousStates(c, x.as_mut_ptr(), n)),
                    ("fmi2GetNominalsOfContinuousStates", fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), n)),
                ]
            };
            for (function, status) in me_calls {
                assert_eq!(status, fmi2Error, "{} {function} on CS", info.model_identifier);
                assert!(cs.log.lock().unwrap().iter().any(|l| l.starts_with(function)
                    && l.contains("is a Model Exchange function: this instance was instantiated for Co-Simulation")));
            }
            let mut cs_calls: Vec<(&str, fmi2Status)> = unsafe {
                vec![
                    ("fmi2DoStep", fmi2DoStep(m, 0.0, 1e-3, 1)),
                    ("fmi2CancelStep", fmi2CancelStep(m)),
                    ("fmi2GetRealOutputDerivatives", fmi2GetRealOutputDerivatives(m, &output, 1, &order, &mut real)),
                    ("fmi2GetStatus", fmi2GetStatus(m, fmi2DoStepStatus, &mut status)),
                    ("fmi2GetRealStatus", fmi2GetRealStatus(m, fmi2LastSuccessfulTime, &mut real)),
                    ("fmi2GetBooleanStatus", fmi2GetBooleanStatus(m, fmi2Terminated, &mut flag)),
                ]
            };
            if let Some(input) = input {
                let rate = 1.0;
                cs_calls.push(("fmi2SetRealInputDerivatives", unsafe {
                    fmi2SetRealInputDerivatives(m, &input, 1, &order, &rate)
                }));
            }
            for (function, status) in cs_calls {
                assert_eq!(status, fmi2Error, "{} {function} on ME", info.model_identifier);
                assert!(me.log.lock().unwrap().iter().any(|l| l.starts_with(function)
                    && l.contains("is a Co-Simulation function: this instance was instantiated for Model Exchange")));
            }
            cs.assert_no_panic();
            me.assert_no_panic();
        }
    }
}

#[test]
fn a_non_finite_output_or_derivative_is_an_error_naming_the_variable() {
    // An input of 1e308 overflows the PI controller's proportional path.
    let fmu = Fmu::initialized(info("CentralizedPI"), fmi2CoSimulation);
    assert_eq!(fmu.set("x_b", 1e308), fmi2OK);
    assert_eq!(fmu.set("phi", -1e308), fmi2OK);
    let (status, _) = fmu.get("u1");
    assert_eq!(status, fmi2Error);
    assert!(fmu.last().contains("u1 = ") && fmu.last().contains("is not finite"), "{}", fmu.last());
    // Its output derivative (C_c B_c m) overflows as well.
    let (u1, order, mut value) = (vr(fmu.info, "u1"), 1, 0.0);
    assert_eq!(unsafe { fmi2GetRealOutputDerivatives(fmu.c, &u1, 1, &order, &mut value) }, fmi2Error);
    assert!(fmu.last().contains("the derivative of u1 = "), "{}", fmu.last());
    // Back to finite inputs, finite outputs.
    assert_eq!(fmu.set("x_b", 1e-3), fmi2OK);
    assert_eq!(fmu.set("phi", 0.0), fmi2OK);
    let (status, u1) = fmu.get("u1");
    assert!(status == fmi2OK && u1.is_finite(), "{u1}");

    // The plant in Model Exchange with states of 1e308: the derivatives overflow.
    let info = info("HalfCar");
    let me = Fmu::initialized(info, fmi2ModelExchange);
    let n = info.states.len();
    let (x, mut dx) = (vec![1e308; n], vec![0.0; n]);
    unsafe {
        assert_eq!(fmi2EnterContinuousTimeMode(me.c), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(me.c, x.as_ptr(), n), fmi2OK);
        assert_eq!(fmi2GetDerivatives(me.c, dx.as_mut_ptr(), n), fmi2Error);
    }
    assert!(me.last().contains("der(") && me.last().contains("is not finite"), "{}", me.last());
    let (status, _) = me.get("a_b");
    assert_eq!(status, fmi2Error);
    me.assert_no_panic();
    fmu.assert_no_panic();
}

#[test]
fn the_continuous_states_are_answered_in_initialization_mode_without_a_panic() {
    for entry in MODELS.iter().filter(|m| m.info.model_exchange) {
        let info = entry.info;
        let fmu = Fmu::initializing(info, fmi2ModelExchange);
        let n = info.states.len();
        let mut x = vec![f64::NAN; n];
        assert_eq!(unsafe { fmi2GetContinuousStates(fmu.c, x.as_mut_ptr(), n) }, fmi2OK, "{}", fmu.last());
        // The start values: at rest.
        assert!(x.iter().all(|v| *v == 0.0), "{}: {x:?}", info.model_identifier);
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, fmi2OK, "{}", fmu.last());
        fmu.assert_no_panic();
    }
}

#[test]
fn a_design_with_more_states_than_declared_is_refused_at_initialization() {
    let info = info("DecentralizedHinf");
    for kind in [fmi2CoSimulation, fmi2ModelExchange] {
        let fmu = Fmu::new(info, kind);
        unsafe {
            assert_eq!(fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            // A weight of order 8 per loop gives a controller of 28 states.
            assert_eq!(fmu.set_integer("ws_order", 8), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
            let n = info.states.len();
            let mut x = vec![0.0; n];
            if kind == fmi2ModelExchange {
                assert_eq!(fmi2GetContinuousStates(fmu.c, x.as_mut_ptr(), n), fmi2Error);
            }
            assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2Error);
            let message = fmu.last();
            let declared = info.states.len();
            assert!(message.contains(&format!("the {declared} states the FMU declares")), "{message}");
            // The instance is still usable: the default order initializes.
            let default = info.variables[vr(info, "ws_order") as usize].start;
            let Some(halfcar_fmu::fmi2::variables::StartValue::Integer(default)) = default else { panic!() };
            assert_eq!(fmu.set_integer("ws_order", default), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK, "{}", fmu.last());
        }
        fmu.assert_no_panic();
    }
}

#[test]
fn a_pointer_that_is_not_a_live_instance_is_refused_without_being_read() {
    let info = info("HalfCar");
    let fmu = Fmu::initialized(info, fmi2CoSimulation);
    // A buffer that looks like nothing, and the address of a freed instance.
    let mut foreign = vec![0x48u8; 4096];
    let freed = Fmu::new(info, fmi2CoSimulation);
    let stale = freed.c;
    drop(freed);
    for c in [foreign.as_mut_ptr() as fmi2Component, stale, 8 as fmi2Component] {
        unsafe {
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);
            assert_eq!(fmi2Reset(c), fmi2Error);
            fmi2FreeInstance(c);
        }
    }
    // The live one is untouched.
    assert_eq!(unsafe { fmi2DoStep(fmu.c, 0.0, 1e-3, 1) }, fmi2OK);
}

#[test]
fn instances_beyond_the_registry_capacity_are_refused_and_freed_slots_reused() {
    let info = info("Skyhook");
    let name = CString::new("many").unwrap();
    let guid = CString::new(info.guid).unwrap();
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let make = || unsafe {
        fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &functions, 0, 0)
    };
    // Other tests run beside this one: fill what is left, then some more.
    let mut live = Vec::new();
    loop {
        let c = make();
        if c.is_null() {
            break;
        }
        live.push(c);
        assert!(live.len() <= halfcar_fmu::fmi2::instance::MAX_INSTANCES, "more instances than the registry holds");
    }
    assert!(live.len() + 64 >= halfcar_fmu::fmi2::instance::MAX_INSTANCES, "{}", live.len());
    for c in live.drain(..) {
        unsafe { fmi2FreeInstance(c) };
    }
    // Every slot is usable again, each instance answered.
    for _ in 0..3 {
        let c = make();
        assert!(!c.is_null());
        assert_eq!(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }, fmi2OK);
        unsafe { fmi2FreeInstance(c) };
    }
    let _ = VarType::Real;
}
