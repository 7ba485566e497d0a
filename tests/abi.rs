//! The exported C ABI, called in-process exactly as an importer calls it: state machine,
//! argument checks, FMU state, reset and independence of instances.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::generated::halfcar as vr;
use std::ffi::CString;
use std::ptr::{null, null_mut};

mod common;

use common::{callbacks, Fmu};

/// A HalfCar co-simulation instance.
fn halfcar() -> Fmu {
    Fmu::new(&vr::INFO, fmi2CoSimulation)
}

/// A HalfCar instance initialized with these Real parameters.
fn initialized(parameters: &[(usize, f64)]) -> Fmu {
    let fmu = halfcar();
    unsafe {
        assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        for (reference, value) in parameters {
            assert_eq!(fmu.set_real(*reference, *value), fmi2OK);
        }
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2OK);
    }
    fmu
}

/// Steps from `from` for `count` steps and returns x_b and phi after each.
fn run(fmu: &Fmu, from: f64, step: f64, count: usize) -> Vec<(f64, f64)> {
    (0..count)
        .map(|i| {
            assert_eq!(fmu.step(from + i as f64 * step, step), fmi2OK);
            (fmu.real(vr::X_B), fmu.real(vr::PHI))
        })
        .collect()
}

#[test]
fn do_step_before_initialization_is_refused() {
    let fmu = halfcar();
    assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("fmi2DoStep is not allowed in state Instantiated"), "{}", fmu.last_error());
    // Nothing is lost: the instance still initializes and steps.
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2OK);
    }
    assert_eq!(fmu.step(0.0, 1e-3), fmi2OK);
}

#[test]
fn calls_out_of_sequence_are_refused() {
    let fmu = initialized(&[]);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2Error);
        assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        assert_eq!(fmi2CancelStep(fmu.component), fmi2Error);
        assert_eq!(fmi2Terminate(fmu.component), fmi2OK);
        assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
        assert!(fmu.last_error().contains("not allowed in state Terminated"));
    }
}

#[test]
fn null_component_and_null_arguments_are_refused() {
    let reference: fmi2ValueReference = 0;
    let mut value = 0.0;
    unsafe {
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1e-3, 1), fmi2Error);
        assert_eq!(fmi2GetReal(null_mut(), &reference, 1, &mut value), fmi2Error);
        assert_eq!(fmi2SetReal(null_mut(), &reference, 1, &value), fmi2Error);
        assert_eq!(fmi2SetupExperiment(null_mut(), 0, 0.0, 0.0, 0, 0.0), fmi2Error);
        assert_eq!(fmi2EnterInitializationMode(null_mut()), fmi2Error);
        assert_eq!(fmi2Terminate(null_mut()), fmi2Error);
        assert_eq!(fmi2Reset(null_mut()), fmi2Error);
        fmi2FreeInstance(null_mut());
        let fmu = initialized(&[]);
        assert_eq!(fmi2GetReal(fmu.component, null(), 1, &mut value), fmi2Error);
        assert!(fmu.last_error().contains("argument 'vr' is a null pointer"));
        assert_eq!(fmi2GetReal(fmu.component, &reference, 1, null_mut()), fmi2Error);
        assert_eq!(fmi2SetReal(fmu.component, &reference, 1, null()), fmi2Error);
        assert_eq!(fmi2GetFMUstate(fmu.component, null_mut()), fmi2Error);
        assert_eq!(fmi2SerializedFMUstateSize(fmu.component, null_mut(), &mut 0), fmi2Error);
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(fmu.component, &mut state), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(fmu.component, state, null_mut()), fmi2Error);
        assert!(fmu.last_error().contains("argument 'size' is a null pointer"), "{}", fmu.last_error());
        assert_eq!(fmi2FreeFMUstate(fmu.component, &mut state), fmi2OK);
        // Zero-length arrays may be null.
        assert_eq!(fmi2GetReal(fmu.component, null(), 0, null_mut()), fmi2OK);
        let functions = callbacks(&fmu.log);
        let guid = CString::new(halfcar_fmu::generated::halfcar::INFO.guid).unwrap();
        assert!(fmi2Instantiate(null(), fmi2CoSimulation, guid.as_ptr(), null(), &functions, 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), null(), 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), fmi2CoSimulation, null(), null(), &functions, 0, 0).is_null());
        // The process lives on: the instance still steps.
        assert_eq!(fmu.step(0.0, 1e-3), fmi2OK);
    }
}

#[test]
fn bad_values_are_refused_and_nothing_is_stored() {
    let fmu = halfcar();
    let cases: [(usize, f64, &str); 8] = [
        (vr::M_B, -1.0, "out of range"),
        (vr::M_B, 0.0, "out of range"),
        (vr::K_TF, -5.0, "out of range"),
        (vr::U1, f64::NAN, "not finite"),
        (vr::U2, f64::INFINITY, "not finite"),
        (vr::U2, f64::NEG_INFINITY, "not finite"),
        (vr::X_B, 1.0, "cannot set output 'x_b'"),
        (999, 1.0, "unknown value reference 999"),
    ];
    for (reference, value, expected) in cases {
        assert_eq!(fmu.set_real(reference, value), fmi2Error);
        assert!(fmu.last_error().contains(expected), "{}", fmu.last_error());
    }
    let flag_reference = vr::REAR_DELAY_ENABLED as fmi2ValueReference;
    assert_eq!(unsafe { fmi2SetBoolean(fmu.component, &flag_reference, 1, &2) }, fmi2Error);
    assert!(fmu.last_error().contains("neither fmi2True (1) nor fmi2False (0)"));
    // All or nothing: a valid u1 together with an invalid m_b stores neither.
    let references = [vr::U1 as fmi2ValueReference, vr::M_B as fmi2ValueReference];
    let values = [500.0, -3.0];
    assert_eq!(unsafe { fmi2SetReal(fmu.component, references.as_ptr(), 2, values.as_ptr()) }, fmi2Error);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
    }
    assert_eq!(fmu.step(0.0, 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("not allowed in state InitializationMode"), "{}", fmu.last_error());
    assert_eq!(fmu.real(vr::U1), 0.0);
    assert_eq!(fmu.real(vr::M_B), 1794.01);
}

#[test]
fn wrong_variables_and_types_are_refused() {
    let fmu = initialized(&[]);
    assert_eq!(fmu.set_real(vr::X_B, 1.0), fmi2Error);
    assert!(fmu.last_error().contains("cannot set output 'x_b'"));
    assert_eq!(fmu.set_real(vr::M_B, 1500.0), fmi2Error);
    assert!(fmu.last_error().contains("not allowed in state StepComplete"), "{}", fmu.last_error());
    let unknown: fmi2ValueReference = 999;
    let mut value = 0.0;
    assert_eq!(unsafe { fmi2GetReal(fmu.component, &unknown, 1, &mut value) }, fmi2Error);
    assert!(fmu.last_error().contains("unknown value reference 999"));
    let real_reference = vr::X_B as fmi2ValueReference;
    let mut integer = 0;
    assert_eq!(unsafe { fmi2GetInteger(fmu.component, &real_reference, 1, &mut integer) }, fmi2Error);
    assert!(fmu.last_error().contains("not of type Integer"));
    let mut flag = 0;
    assert_eq!(unsafe { fmi2GetBoolean(fmu.component, &real_reference, 1, &mut flag) }, fmi2Error);
    assert!(fmu.last_error().contains("not of type Boolean"), "{}", fmu.last_error());
    let boolean_reference = vr::REAR_DELAY_ENABLED as fmi2ValueReference;
    assert_eq!(unsafe { fmi2GetBoolean(fmu.component, &boolean_reference, 1, &mut flag) }, fmi2OK);
    assert_eq!(flag, fmi2True);
    for step in [0.0, -1e-3, f64::NAN] {
        assert_eq!(fmu.step(0.0, step), fmi2Error);
        assert!(fmu.last_error().contains("step size"));
    }
    assert_eq!(fmu.step(0.5, 1e-3), fmi2Error);
    assert!(fmu.last_error().contains("differs from the FMU's time"));
    assert_eq!(fmu.step(0.0, 1e-3), fmi2OK);
}

#[test]
fn instantiate_refuses_a_wrong_guid_and_model_exchange_where_it_is_not_offered() {
    let log = Fmu::instantiate(&vr::INFO, fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", None)
        .err()
        .expect("a wrong GUID is refused");
    assert!(log.iter().any(|m| m.contains("GUID mismatch")), "{log:?}");
    let log = Fmu::instantiate(&vr::INFO, 7, vr::INFO.guid, None).err().expect("an unknown fmuType is refused");
    assert!(log.iter().any(|m| m.contains("unknown fmuType 7")), "{log:?}");
    // Every continuous-time model offers Model Exchange, with states or (a static controller)
    // without; the sampled-data UKF_STC is co-simulation only and says so.
    let mut co_simulation_only = Vec::new();
    for entry in halfcar_fmu::models::MODELS {
        let id = entry.info.model_identifier;
        let instance = Fmu::instantiate(entry.info, fmi2ModelExchange, entry.info.guid, None);
        if entry.info.model_exchange {
            assert!(instance.is_ok(), "{id}: {:?}", instance.err());
        } else {
            let log = instance.err().expect("refused");
            assert!(log.iter().any(|m| m.contains("does not support Model Exchange")), "{id}: {log:?}");
            assert!(entry.info.states.is_empty(), "{id}");
            co_simulation_only.push(id);
        }
    }
    assert_eq!(co_simulation_only, ["UKF_STC"]);
}

#[test]
fn restored_fmu_state_continues_bit_for_bit() {
    let fmu = initialized(&[]);
    run(&fmu, 0.0, 1e-3, 2900);
    let mut state: fmi2FMUstate = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.component, &mut state) }, fmi2OK);
    let first = run(&fmu, 2.9, 1e-3, 400);
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.component, state) }, fmi2OK);
    let second = run(&fmu, 2.9, 1e-3, 400);
    assert_eq!(first, second);
    // The state is kept: restored once more, it continues identically again.
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.component, state) }, fmi2OK);
    assert_eq!(run(&fmu, 2.9, 1e-3, 400), first);
    assert!(first.iter().any(|(x_b, _)| x_b.abs() > 1e-3), "the bump must be inside the compared run");

    // Serialized into a fresh instance, the state continues identically too.
    let mut size = 0;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(fmu.component, state, &mut size) }, fmi2OK);
    let mut bytes = vec![0 as fmi2Byte; size];
    assert_eq!(unsafe { fmi2SerializeFMUstate(fmu.component, state, bytes.as_mut_ptr(), size) }, fmi2OK);
    let other = initialized(&[]);
    let mut restored: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(fmi2DeSerializeFMUstate(other.component, bytes.as_ptr(), size, &mut restored), fmi2OK);
        assert_eq!(fmi2SetFMUstate(other.component, restored), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(other.component, &mut restored), fmi2OK);
        assert!(restored.is_null());
    }
    assert_eq!(run(&other, 2.9, 1e-3, 400), first);
    unsafe { assert_eq!(fmi2FreeFMUstate(fmu.component, &mut state), fmi2OK) };
}

#[test]
fn broken_or_foreign_serialized_states_are_refused() {
    let fmu = initialized(&[]);
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(fmi2GetFMUstate(fmu.component, &mut state), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(fmu.component, state, &mut size), fmi2OK);
    }
    let mut bytes = vec![0 as fmi2Byte; size];
    unsafe { assert_eq!(fmi2SerializeFMUstate(fmu.component, state, bytes.as_mut_ptr(), size), fmi2OK) };
    let mut flipped = bytes.clone();
    flipped[size / 2] ^= 0x10;
    let mut foreign = bytes.clone();
    foreign[30] ^= 0x01; // inside the GUID
    let garbage = vec![7 as fmi2Byte; size];
    let cases: [(&[fmi2Byte], &str); 6] = [
        (&bytes[..0], "marker"),
        (&bytes[..size - 9], "invalid"),
        (&flipped, "checksum"),
        (&foreign, "belongs to GUID"),
        (&garbage, "marker"),
        (&bytes[..4], "marker"),
    ];
    for (blob, expected) in cases {
        let mut restored: fmi2FMUstate = null_mut();
        let status = unsafe { fmi2DeSerializeFMUstate(fmu.component, blob.as_ptr(), blob.len(), &mut restored) };
        assert_eq!(status, fmi2Error);
        assert!(restored.is_null());
        assert!(fmu.last_error().contains(expected), "{expected}: {}", fmu.last_error());
    }
    // Nothing is lost: the intact bytes still restore.
    let mut restored: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(fmi2DeSerializeFMUstate(fmu.component, bytes.as_ptr(), size, &mut restored), fmi2OK);
        assert_eq!(fmi2SetFMUstate(fmu.component, restored), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(fmu.component, &mut restored), fmi2OK);
    }
    // A pointer that is not one of our states is refused, not dereferenced.
    let mut not_a_state = 0u64;
    let status = unsafe { fmi2SetFMUstate(fmu.component, &mut not_a_state as *mut u64 as fmi2FMUstate) };
    assert_eq!(status, fmi2Error);
    assert!(fmu.last_error().contains("not made by this instance"));
    unsafe { assert_eq!(fmi2FreeFMUstate(fmu.component, &mut state), fmi2OK) };
}

#[test]
fn reset_then_rerun_equals_a_fresh_instance() {
    let fresh = initialized(&[(vr::BUMP_HEIGHT, 0.05)]);
    let expected = run(&fresh, 0.0, 1e-2, 400);
    let reused = initialized(&[(vr::BUMP_HEIGHT, 0.08), (vr::SPEED, 10.0)]);
    run(&reused, 0.0, 1e-2, 350);
    unsafe {
        assert_eq!(fmi2Reset(reused.component), fmi2OK);
        assert_eq!(fmi2SetupExperiment(reused.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
    }
    assert_eq!(reused.set_real(vr::BUMP_HEIGHT, 0.05), fmi2OK);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(reused.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(reused.component), fmi2OK);
    }
    assert_eq!(run(&reused, 0.0, 1e-2, 400), expected);
}

#[test]
fn instances_on_two_threads_are_independent() {
    let serial: Vec<Vec<(f64, f64)>> =
        [0.1, 0.05].iter().map(|h| run(&initialized(&[(vr::BUMP_HEIGHT, *h)]), 0.0, 1e-3, 4000)).collect();
    let threads: Vec<_> = [0.1, 0.05]
        .into_iter()
        .map(|h| std::thread::spawn(move || run(&initialized(&[(vr::BUMP_HEIGHT, h)]), 0.0, 1e-3, 4000)))
        .collect();
    let parallel: Vec<Vec<(f64, f64)>> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    assert_eq!(serial, parallel);
    // Linear in the bump height: half the bump, half the response.
    let peak = |run: &Vec<(f64, f64)>| run.iter().map(|(x, _)| x.abs()).fold(0.0, f64::max);
    let ratio = peak(&serial[1]) / peak(&serial[0]);
    assert!((ratio - 0.5).abs() < 1e-9, "{ratio}");
}

#[test]
fn outputs_follow_inputs_before_the_step() {
    let fmu = initialized(&[]);
    // a_b depends directly on u1 + u2 (eq. 3, B row 8 = 1/m_b).
    assert_eq!(fmu.set_real(vr::U1, 1000.0), fmi2OK);
    assert_eq!(fmu.set_real(vr::U2, 794.01), fmi2OK);
    assert!((fmu.real(vr::A_B) - 1794.01 / 1794.01).abs() < 1e-12);
    assert_eq!(fmu.set_real(vr::ROAD_FRONT, 0.02), fmi2OK);
    assert!((fmu.real(vr::TYRE_DEFLECTION_FRONT) + 0.02).abs() < 1e-15);
}

#[test]
fn debug_logging_categories_are_checked() {
    let fmu = initialized(&[]);
    let known = CString::new("logEvents").unwrap();
    let unknown = CString::new("logNothing").unwrap();
    unsafe {
        assert_eq!(fmi2SetDebugLogging(fmu.component, 1, 1, &known.as_ptr()), fmi2OK);
        assert_eq!(fmi2SetDebugLogging(fmu.component, 1, 1, &unknown.as_ptr()), fmi2Error);
        assert!(fmu.last_error().contains("unknown log category 'logNothing'"));
        assert_eq!(fmi2Terminate(fmu.component), fmi2OK);
    }
    let log = fmu.log.lock().unwrap();
    assert!(log.iter().any(|(s, c, m)| *s == fmi2OK && c == "logEvents" && m.contains("terminated")), "{log:?}");
}

#[test]
fn model_exchange_follows_its_state_machine_and_checks_its_arguments() {
    let fmu = Fmu::new(&vr::INFO, fmi2ModelExchange);
    let c = fmu.component;
    let mut info = fmi2EventInfo::default();
    let mut x = [0.0; 10];
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        // Event mode after initialization: the first time event is the front wheel at the bump.
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), fmi2OK);
        assert_eq!((info.nextEventTimeDefined, info.nextEventTime), (fmi2True, 3.0));
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 10), fmi2Error);
        assert!(fmu.last_error().contains("not allowed in state EventMode"));
        assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error);
        assert_eq!(fmi2EnterContinuousTimeMode(c), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 7), fmi2Error);
        assert!(fmu.last_error().contains("7 continuous states given, HalfCar has 10"));
        x[0] = f64::NAN;
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 10), fmi2Error);
        assert!(fmu.last_error().contains("not finite"));
        assert_eq!(fmi2SetContinuousStates(c, null(), 10), fmi2Error);
        assert!(fmu.last_error().contains("null pointer"));
        // dx/dt of v_b for x_b = 1 mm, the rest at rest: A(8,7) x_b = -(k_sf + k_sr)/m_b 1e-3.
        x = [0.0; 10];
        x[6] = 1e-3;
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 10), fmi2OK);
        let mut dx = [0.0; 10];
        assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 10), fmi2OK);
        assert!((dx[7] + (28949.6 + 11115.7) / 1794.01 * 1e-3).abs() < 1e-12, "{}", dx[7]);
        assert_eq!(dx[6], 0.0);
        // ten event indicators, never crossed by the linear plant (every honest option off)
        assert_eq!(fmi2GetEventIndicators(c, dx.as_mut_ptr(), 10), fmi2OK);
        assert_eq!(dx, [-1.0; 10]);
        assert_eq!(fmi2GetEventIndicators(c, null_mut(), 0), fmi2Error);
        assert_eq!(fmi2GetEventIndicators(c, dx.as_mut_ptr(), 1), fmi2Error);
        let (mut enter, mut terminate) = (1, 1);
        assert_eq!(fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut terminate), fmi2OK);
        assert_eq!((enter, terminate), (fmi2False, fmi2False));
        assert_eq!(fmi2SetTime(c, f64::INFINITY), fmi2Error);
        assert_eq!(fmi2SetTime(c, 3.01), fmi2OK);
        assert_eq!(fmi2EnterEventMode(c), fmi2OK);
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), fmi2OK);
        assert!((info.nextEventTime - 3.03).abs() < 1e-12);
        assert_eq!(fmi2Terminate(c), fmi2OK);
    }
}

#[test]
fn derivative_variables_read_like_fmi2_get_derivatives() {
    let fmu = initialized(&[(vr::U1, 500.0)]);
    run(&fmu, 0.0, 1e-3, 3010); // on the bump
    let references: Vec<usize> = halfcar_fmu::generated::halfcar::INFO.derivatives.to_vec();
    let derivative_values: Vec<f64> = references.iter().map(|r| fmu.real(*r)).collect();
    // dx/dt of x_b is v_b, of v_b the body acceleration output a_b.
    assert_eq!(derivative_values[6], fmu.real(vr::V_B));
    assert_eq!(derivative_values[7], fmu.real(vr::A_B));
    assert!(derivative_values[1].abs() > 1.0, "the front wheel accelerates on the bump");
    // after the next step they follow the new state
    assert_eq!(fmu.step(3.01, 1e-3), fmi2OK);
    assert_ne!(fmu.real(references[1]), derivative_values[1]);
    assert_eq!(fmu.real(references[6]), fmu.real(vr::V_B));
}
