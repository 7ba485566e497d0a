//! What a hostile importer tries, through the exported C ABI of every FMU: calls that must be
//! answered in bounded time with fmi2Error and the reason (steps beyond the system's time
//! scales, calls of the other kind, crafted FMU states, non-finite results, stray pointers), and
//! legal calls that must be answered without a caught panic.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Causality, ModelInfo, VarType};
use halfcar_fmu::models::MODELS;
use std::ffi::CString;
use std::sync::mpsc;
use std::time::Duration;

mod common;

use common::{info, silent_callbacks, Fmu, Variable};

fn vr(info: &ModelInfo, name: &str) -> fmi2ValueReference {
    name.reference(info)
}

/// Set up and in Initialization Mode.
fn initializing(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
    let fmu = Fmu::new(info, kind);
    unsafe {
        assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
    }
    fmu
}

fn initialized(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
    let fmu = initializing(info, kind);
    assert_eq!(fmu.exit_initialization(), fmi2OK, "{}: {:?}", info.model_identifier, fmu.log);
    fmu
}

/// No message of a caught panic was ever logged.
fn assert_no_panic(fmu: &Fmu) {
    let log = fmu.log.lock().unwrap();
    assert!(!log.iter().any(|m| m.2.contains("internal error")), "{}: {log:?}", fmu.info.model_identifier);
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
        let fmu = initialized(info, fmi2CoSimulation);
        let (status, fmu) =
            timed(info.model_identifier, move || (unsafe { fmi2DoStep(fmu.component, 0.0, 1e40, 1) }, fmu));
        if DYNAMIC.contains(&info.model_identifier) {
            assert_eq!(status, fmi2Error, "{}", info.model_identifier);
            let message = fmu.last_message();
            assert!(message.contains("too long for the system's time scales"), "{}: {message}", info.model_identifier);
        }
        // Whatever the answer, the instance is still served.
        assert_eq!(unsafe { fmi2Reset(fmu.component) }, fmi2OK);
        assert_no_panic(&fmu);
    }
}

#[test]
fn a_step_of_the_honest_vehicle_longer_than_its_time_scales_is_refused_at_once() {
    // The piecewise-affine stepping takes the same bounded matrix exponential as the linear plant:
    // refused with the reason, in bounded time, with every honest option (and with the tyres only).
    let info = info("HalfCar");
    let all = ["unilateral_tyres", "travel_limits", "actuator_saturation", "actuator_lag"];
    for options in [&all[..], &all[..1]] {
        let mut fmu = initializing(info, fmi2CoSimulation);
        for name in options {
            let r = vr(info, name);
            assert_eq!(unsafe { fmi2SetBoolean(fmu.component, &r, 1, &fmi2True) }, fmi2OK, "{name}");
        }
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.component) }, fmi2OK, "{:?}", fmu.log);
        for step in [1e40, 1e12] {
            let (status, back) =
                timed("the honest HalfCar", move || (unsafe { fmi2DoStep(fmu.component, 0.0, step, 1) }, fmu));
            assert_eq!(status, fmi2Error, "{options:?}, step {step:e}");
            let message = back.last_message();
            assert!(message.contains("too long for the system's time scales"), "{options:?}: {message}");
            assert!(!message.contains("non-finite"), "{message}");
            assert_eq!(unsafe { fmi2Reset(back.component) }, fmi2OK);
            assert_no_panic(&back);
            // after the reset the instance is set up again for the next step size
            unsafe {
                assert_eq!(fmi2SetupExperiment(back.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                assert_eq!(fmi2EnterInitializationMode(back.component), fmi2OK);
                for name in options {
                    let r = vr(info, name);
                    assert_eq!(fmi2SetBoolean(back.component, &r, 1, &fmi2True), fmi2OK, "{name}");
                }
                assert_eq!(fmi2ExitInitializationMode(back.component), fmi2OK);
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
        assert_eq!(fmu.set_real(name, value), fmi2Error, "{name}");
        assert!(fmu.last_message().contains("out of range"), "{}", fmu.last_message());
        // The same value in a crafted state (the checksum recomputed) is refused as well.
        let fmu = initialized(info, fmi2CoSimulation);
        let mut bytes = fmu.serialize();
        Blob::parse(&bytes).set_real(&mut bytes, vr(info, name) as usize, value);
        assert_eq!(fmu.restore(&bytes), fmi2Error, "{name}");
        assert!(fmu.last_message().contains(&format!("{name} = {value}")), "{}", fmu.last_message());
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
    let fmu = initialized(info, fmi2CoSimulation);
    assert_eq!(unsafe { fmi2DoStep(fmu.component, 0.0, 1e-3, 1) }, fmi2OK);
    let good = fmu.serialize();
    assert_eq!(fmu.restore(&good), fmi2OK, "{}", fmu.last_message());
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
        assert!(fmu.last_message().contains(reason), "{what}: {}", fmu.last_message());
    }
    // Nothing was lost: the instance steps on from where it was.
    assert_eq!(unsafe { fmi2DoStep(fmu.component, 1e-3, 1e-3, 1) }, fmi2OK, "{}", fmu.last_message());
    assert_no_panic(&fmu);
}

#[test]
fn a_state_of_one_kind_is_refused_by_an_instance_of_the_other() {
    let info = info("HalfCar");
    let cs = initialized(info, fmi2CoSimulation);
    let me = initialized(info, fmi2ModelExchange);
    assert_eq!(me.restore(&cs.serialize()), fmi2Error);
    assert!(me.last_message().contains("state of a Co-Simulation instance"), "{}", me.last_message());
    assert_eq!(cs.restore(&me.serialize()), fmi2Error);
    assert!(cs.last_message().contains("state of a Model Exchange instance"), "{}", cs.last_message());
    // and the ME instance still refuses fmi2DoStep
    assert_eq!(unsafe { fmi2DoStep(me.component, 0.0, 1e-3, 1) }, fmi2Error);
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
            let cs =
                if phase == 0 { initializing(info, fmi2CoSimulation) } else { initialized(info, fmi2CoSimulation) };
            let me =
                if phase == 0 { initializing(info, fmi2ModelExchange) } else { initialized(info, fmi2ModelExchange) };
            let (c, m) = (cs.component, me.component);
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
                assert!(cs.log.lock().unwrap().iter().any(|l| l.2.starts_with(function)
                    && l.2.contains("is a Model Exchange function: this instance was instantiated for Co-Simulation")));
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
                assert!(me.log.lock().unwrap().iter().any(|l| l.2.starts_with(function)
                    && l.2.contains("is a Co-Simulation function: this instance was instantiated for Model Exchange")));
            }
            assert_no_panic(&cs);
            assert_no_panic(&me);
        }
    }
}

#[test]
fn a_non_finite_output_or_derivative_is_an_error_naming_the_variable() {
    // An input of 1e308 overflows the PI controller's proportional path.
    let fmu = initialized(info("CentralizedPI"), fmi2CoSimulation);
    assert_eq!(fmu.set_real("x_b", 1e308), fmi2OK);
    assert_eq!(fmu.set_real("phi", -1e308), fmi2OK);
    let (status, _) = fmu.get_real("u1");
    assert_eq!(status, fmi2Error);
    assert!(
        fmu.last_message().contains("u1 = ") && fmu.last_message().contains("is not finite"),
        "{}",
        fmu.last_message()
    );
    // Its output derivative (C_c B_c m) overflows as well.
    let (u1, order, mut value) = (vr(fmu.info, "u1"), 1, 0.0);
    assert_eq!(unsafe { fmi2GetRealOutputDerivatives(fmu.component, &u1, 1, &order, &mut value) }, fmi2Error);
    assert!(fmu.last_message().contains("the derivative of u1 = "), "{}", fmu.last_message());
    // Back to finite inputs, finite outputs.
    assert_eq!(fmu.set_real("x_b", 1e-3), fmi2OK);
    assert_eq!(fmu.set_real("phi", 0.0), fmi2OK);
    let (status, u1) = fmu.get_real("u1");
    assert!(status == fmi2OK && u1.is_finite(), "{u1}");

    // The plant in Model Exchange with states of 1e308: the derivatives overflow.
    let info = info("HalfCar");
    let me = initialized(info, fmi2ModelExchange);
    let n = info.states.len();
    let (x, mut dx) = (vec![1e308; n], vec![0.0; n]);
    unsafe {
        assert_eq!(fmi2EnterContinuousTimeMode(me.component), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(me.component, x.as_ptr(), n), fmi2OK);
        assert_eq!(fmi2GetDerivatives(me.component, dx.as_mut_ptr(), n), fmi2Error);
    }
    assert!(me.last_message().contains("der(") && me.last_message().contains("is not finite"), "{}", me.last_message());
    let (status, _) = me.get_real("a_b");
    assert_eq!(status, fmi2Error);
    assert_no_panic(&me);
    assert_no_panic(&fmu);
}

#[test]
fn the_continuous_states_are_answered_in_initialization_mode_without_a_panic() {
    for entry in MODELS.iter().filter(|m| m.info.model_exchange) {
        let info = entry.info;
        let fmu = initializing(info, fmi2ModelExchange);
        let n = info.states.len();
        let mut x = vec![f64::NAN; n];
        assert_eq!(
            unsafe { fmi2GetContinuousStates(fmu.component, x.as_mut_ptr(), n) },
            fmi2OK,
            "{}",
            fmu.last_message()
        );
        // The start values: at rest.
        assert!(x.iter().all(|v| *v == 0.0), "{}: {x:?}", info.model_identifier);
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.component) }, fmi2OK, "{}", fmu.last_message());
        assert_no_panic(&fmu);
    }
}

#[test]
fn a_design_with_more_states_than_declared_is_refused_at_initialization() {
    let info = info("DecentralizedHinf");
    for kind in [fmi2CoSimulation, fmi2ModelExchange] {
        let fmu = Fmu::new(info, kind);
        unsafe {
            assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            // A weight of order 8 per loop gives a controller of 28 states.
            assert_eq!(fmu.set_integer("ws_order", 8), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
            let n = info.states.len();
            let mut x = vec![0.0; n];
            if kind == fmi2ModelExchange {
                assert_eq!(fmi2GetContinuousStates(fmu.component, x.as_mut_ptr(), n), fmi2Error);
            }
            assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2Error);
            let message = fmu.last_message();
            let declared = info.states.len();
            assert!(message.contains(&format!("the {declared} states the FMU declares")), "{message}");
            // The instance is still usable: the default order initializes.
            let default = info.variables[vr(info, "ws_order") as usize].start;
            let Some(halfcar_fmu::fmi2::variables::StartValue::Integer(default)) = default else { panic!() };
            assert_eq!(fmu.set_integer("ws_order", default), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2OK, "{}", fmu.last_message());
        }
        assert_no_panic(&fmu);
    }
}

#[test]
fn a_pointer_that_is_not_a_live_instance_is_refused_without_being_read() {
    let info = info("HalfCar");
    let fmu = initialized(info, fmi2CoSimulation);
    // A buffer that looks like nothing, and the address of a freed instance.
    let mut foreign = vec![0x48u8; 4096];
    let freed = Fmu::new(info, fmi2CoSimulation);
    let stale = freed.component;
    drop(freed);
    for c in [foreign.as_mut_ptr() as fmi2Component, stale, 8 as fmi2Component] {
        unsafe {
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);
            assert_eq!(fmi2Reset(c), fmi2Error);
            fmi2FreeInstance(c);
        }
    }
    // The live one is untouched.
    assert_eq!(unsafe { fmi2DoStep(fmu.component, 0.0, 1e-3, 1) }, fmi2OK);
}

#[test]
fn instances_beyond_the_registry_capacity_are_refused_and_freed_slots_reused() {
    let info = info("Skyhook");
    let name = CString::new("many").unwrap();
    let guid = CString::new(info.guid).unwrap();
    let functions = silent_callbacks();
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
