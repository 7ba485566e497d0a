//! Seeded random call sequences through the exported C ABI of every FMU, checked against the
//! FMI 2.0 state machines written out here from the standard (Co-Simulation section 4.2.4, Model
//! Exchange section 3.2.3), not taken from the code under test.
//!
//! After every call: it returned within [`CALL_BOUND`]; a call that the state machine does not
//! allow in the current state, or with an argument no FMU may accept (a null array, an unknown
//! value reference, a NaN, a wrong count, a communication point that is not the FMU's time,
//! random bytes as a serialized state), returned fmi2Error and changed nothing; a call allowed
//! with valid arguments returned fmi2OK, except where the outcome depends on the values (a
//! design refused for a parameter inside its range, a step or read after an input of 1e300); every
//! Real read after fmi2OK is finite. The FMUs whose initialization runs a synthesis or a design of
//! 10 ms to 1 s are re-initialized a few times only (and keep their parameters), so that the test
//! takes seconds.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Causality, ModelInfo, StartValue, VarType, Variability};
use halfcar_fmu::models::MODELS;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

mod common;

use common::{resources, silent_callbacks};

const CALLS_PER_FMU: usize = 100_000;
const CALL_BOUND: Duration = Duration::from_secs(10);
/// The FMUs whose model is expensive to build (a synthesis, or a PID design of ~10 ms), and how
/// many times a sequence may build it.
const EXPENSIVE: [&str; 5] = ["CentralizedHinf", "DecentralizedHinf", "UKF_STC", "DecentralizedPID", "SequentialPID"];
const EXPENSIVE_BUILDS: usize = 3;

/// PCG-XSH-RR 64/32 (O'Neill 2014).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() as usize) % n.max(1)
    }
    fn chance(&mut self, percent: u32) -> bool {
        self.next() % 100 < percent
    }
    fn unit(&mut self) -> f64 {
        f64::from(self.next()) / f64::from(u32::MAX)
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    Event,
    Continuous,
    Terminated,
    Error,
}
use S::*;

/// Where each call is allowed, for a Co-Simulation (`cs`) or Model Exchange instance.
fn allowed(call: &str, cs: bool, s: S) -> bool {
    let any = true;
    match call {
        "SetDebugLogging"
        | "Reset"
        | "GetFMUstate"
        | "SetFMUstate"
        | "FreeFMUstate"
        | "SerializeFMUstate"
        | "DeSerializeFMUstate" => any,
        "SetupExperiment" | "EnterInitializationMode" => s == Instantiated,
        "ExitInitializationMode" => s == Init,
        "Terminate" => matches!(s, StepComplete | Event | Continuous),
        "GetReal" => matches!(s, Init | StepComplete | Event | Continuous | Terminated | Error),
        "SetRealParameter" => matches!(s, Instantiated | Init),
        "SetRealInput" => matches!(s, Instantiated | Init | StepComplete | Event | Continuous),
        // Co-Simulation only
        "SetRealInputDerivatives" => cs && matches!(s, Instantiated | Init | StepComplete),
        "GetRealOutputDerivatives" => cs && matches!(s, StepComplete | Terminated | Error),
        "DoStep" => cs && s == StepComplete,
        "GetRealStatus" | "GetBooleanStatus" => cs && matches!(s, StepComplete | Terminated),
        // Model Exchange only
        "EnterEventMode" => !cs && matches!(s, Event | Continuous),
        "NewDiscreteStates" | "EnterContinuousTimeMode" => !cs && s == Event,
        "CompletedIntegratorStep" | "SetContinuousStates" => !cs && s == Continuous,
        "SetTime" => !cs && matches!(s, Event | Continuous),
        "GetDerivatives" | "GetContinuousStates" => !cs && matches!(s, Init | Event | Continuous | Terminated | Error),
        "GetNominals" => !cs && matches!(s, Instantiated | Event | Continuous | Terminated | Error),
        // never provided: fmi2CancelStep (no asynchronous step), directional derivatives
        _ => false,
    }
}

const CALLS: &[&str] = &[
    "SetDebugLogging",
    "Reset",
    "GetFMUstate",
    "SetFMUstate",
    "FreeFMUstate",
    "SerializeFMUstate",
    "DeSerializeFMUstate",
    "SetupExperiment",
    "EnterInitializationMode",
    "ExitInitializationMode",
    "Terminate",
    "GetReal",
    "SetRealParameter",
    "SetRealInput",
    "SetRealInputDerivatives",
    "GetRealOutputDerivatives",
    "DoStep",
    "GetRealStatus",
    "GetBooleanStatus",
    "EnterEventMode",
    "NewDiscreteStates",
    "EnterContinuousTimeMode",
    "CompletedIntegratorStep",
    "SetContinuousStates",
    "SetTime",
    "GetDerivatives",
    "GetContinuousStates",
    "GetNominals",
    "CancelStep",
    "GetDirectionalDerivative",
    "FreeInstance",
];

/// The calls whose only argument is the instance.
const NO_ARGUMENTS: &[&str] = &[
    "Reset",
    "EnterInitializationMode",
    "ExitInitializationMode",
    "Terminate",
    "EnterEventMode",
    "EnterContinuousTimeMode",
    "CancelStep",
    "GetDirectionalDerivative",
];

/// What the test knows of the instance.
#[derive(Clone, Copy)]
struct Tracked {
    s: S,
    time: f64,
    /// An input or state of 1e300 was set: steps and reads may fail.
    extreme: bool,
    /// A parameter differs from its start value: the design may be refused.
    parameters_changed: bool,
}

struct Sequence {
    info: &'static ModelInfo,
    cs: bool,
    c: fmi2Component,
    t: Tracked,
    /// FMU states of this instance, with what was tracked when each was taken.
    snapshots: Vec<(fmi2FMUstate, Tracked)>,
    blob: Option<(Vec<u8>, Tracked)>,
    builds: usize,
    expensive: bool,
    reals: Vec<u32>,
    inputs: Vec<u32>,
    parameters: Vec<(u32, f64, f64, f64)>,
    calls: usize,
}

fn instantiate(info: &ModelInfo, cs: bool) -> fmi2Component {
    let functions = silent_callbacks();
    let id = info.model_identifier;
    let resources = resources(id);
    let (name, guid) = (CString::new("random").unwrap(), CString::new(info.guid).unwrap());
    let kind = if cs { fmi2CoSimulation } else { fmi2ModelExchange };
    let c = unsafe { fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), resources.as_ptr(), &functions, 0, 0) };
    assert!(!c.is_null(), "{id}");
    c
}

impl Sequence {
    fn new(info: &'static ModelInfo, cs: bool) -> Sequence {
        let reals = (0..info.variables.len() as u32)
            .filter(|v| info.variables[*v as usize].var_type == VarType::Real)
            .collect();
        // Continuous Real inputs: settable in every running state of both kinds.
        let inputs = info
            .inputs
            .iter()
            .filter(|v| info.variables[**v].variability == Variability::Continuous)
            .filter(|v| info.variables[**v].var_type == VarType::Real)
            .map(|v| *v as u32)
            .collect();
        let expensive = EXPENSIVE.contains(&info.model_identifier);
        // Real parameters with a finite range, moved by at most 10 % of their start value.
        let parameters = if expensive {
            Vec::new()
        } else {
            info.variables
                .iter()
                .enumerate()
                .filter_map(|(vr, v)| match (v.causality, v.var_type, v.start) {
                    (Causality::Parameter, VarType::Real, Some(StartValue::Real(start))) => {
                        Some((vr as u32, start, v.min, v.max))
                    }
                    _ => None,
                })
                .collect()
        };
        let t = Tracked { s: Instantiated, time: 0.0, extreme: false, parameters_changed: false };
        Sequence {
            info,
            cs,
            c: instantiate(info, cs),
            t,
            snapshots: Vec::new(),
            blob: None,
            builds: 0,
            expensive,
            reals,
            inputs,
            parameters,
            calls: 0,
        }
    }

    fn step_size(&self) -> f64 {
        self.info.default_step
    }

    /// Whether the next call may build the model (an initialization or a restored state).
    fn may_build(&self) -> bool {
        !self.expensive || self.builds < EXPENSIVE_BUILDS
    }

    /// One random call, checked.
    fn call(&mut self, rng: &mut Rng) {
        let name = rng.pick(CALLS);
        // Calls that rebuild an expensive model are skipped once its budget is spent.
        let builds = matches!(name, "Reset" | "FreeInstance" | "DeSerializeFMUstate");
        if builds && !self.may_build() {
            return;
        }
        let hostile = rng.chance(15);
        let ok_state = allowed(name, self.cs, self.t.s);
        let started = Instant::now();
        let (status, flexible, reals_read) = unsafe { self.perform(name, hostile, rng) };
        let elapsed = started.elapsed();
        self.calls += 1;
        let id = self.info.model_identifier;
        let kind = if self.cs { "CS" } else { "ME" };
        let context = format!("{id} {kind} call {} {name} (hostile {hostile}) in {:?}", self.calls, self.t.s);
        assert!(elapsed < CALL_BOUND, "{context} took {elapsed:?}");
        if name == "FreeInstance" {
            return;
        }
        let expected = if !ok_state || hostile {
            Some(fmi2Error)
        } else if flexible {
            None
        } else {
            Some(fmi2OK)
        };
        if let Some(expected) = expected {
            assert_eq!(status, expected, "{context}");
        } else {
            assert!(status == fmi2OK || status == fmi2Error, "{context}: {status}");
        }
        if status == fmi2OK {
            assert!(reals_read.iter().all(|v| v.is_finite()), "{context}: {reals_read:?}");
            self.after_ok(name);
        } else if ok_state && !hostile && name == "DoStep" {
            // A step the model could not take leaves the instance in Error (or where it was).
            let mut time = 0.0;
            let probe = unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut time) };
            self.t.s = if probe == fmi2OK { StepComplete } else { Error };
        }
    }

    fn after_ok(&mut self, name: &str) {
        let t = &mut self.t;
        match name {
            "EnterInitializationMode" => t.s = Init,
            "ExitInitializationMode" => t.s = if self.cs { StepComplete } else { Event },
            "Terminate" => t.s = Terminated,
            "Reset" => *t = Tracked { s: Instantiated, time: 0.0, extreme: false, parameters_changed: false },
            "EnterEventMode" => t.s = Event,
            "EnterContinuousTimeMode" => t.s = Continuous,
            _ => {}
        }
    }

    /// Performs `name`; returns its status, whether fmi2OK and fmi2Error are both legal for valid
    /// arguments in an allowed state, and the Reals it read.
    unsafe fn perform(&mut self, name: &str, hostile: bool, rng: &mut Rng) -> (fmi2Status, bool, Vec<f64>) {
        // Calls without arguments are hostile on a pointer that is not an instance.
        let mut foreign = [0x5Au8; 256];
        let bogus = if rng.chance(50) { null_mut() } else { foreign.as_mut_ptr() as fmi2Component };
        let c = if hostile && NO_ARGUMENTS.contains(&name) { bogus } else { self.c };
        let n = self.info.states.len();
        let flexible_values = self.t.extreme || self.t.parameters_changed;
        match name {
            "SetDebugLogging" => {
                let category = CString::new(if hostile { "noSuchCategory" } else { "logEvents" }).unwrap();
                let categories = [category.as_ptr()];
                (fmi2SetDebugLogging(c, fmi2False, 1, categories.as_ptr()), false, vec![])
            }
            "Reset" => {
                let status = fmi2Reset(c);
                if status == fmi2OK {
                    self.builds += 1;
                }
                (status, false, vec![])
            }
            "FreeInstance" => {
                for (mut state, _) in self.snapshots.drain(..) {
                    fmi2FreeFMUstate(c, &mut state);
                }
                fmi2FreeInstance(c);
                if hostile {
                    // a second free of the same pointer is harmless, a call on it refused
                    fmi2FreeInstance(c);
                    assert_eq!(fmi2Reset(c), fmi2Error);
                }
                self.c = instantiate(self.info, self.cs);
                self.t = Tracked { s: Instantiated, time: 0.0, extreme: false, parameters_changed: false };
                self.builds += 1;
                (fmi2OK, false, vec![])
            }
            "GetFMUstate" => {
                let mut state: fmi2FMUstate = null_mut();
                if hostile {
                    return (fmi2GetFMUstate(c, null_mut()), false, vec![]);
                }
                let status = fmi2GetFMUstate(c, &mut state);
                if status == fmi2OK {
                    self.snapshots.push((state, self.t));
                    if self.snapshots.len() > 4 {
                        let (mut old, _) = self.snapshots.remove(0);
                        assert_eq!(fmi2FreeFMUstate(c, &mut old), fmi2OK);
                    }
                }
                (status, false, vec![])
            }
            "SetFMUstate" => {
                if hostile || self.snapshots.is_empty() {
                    let mut foreign = [0u64; 8];
                    let status = fmi2SetFMUstate(c, foreign.as_mut_ptr() as fmi2FMUstate);
                    // With no snapshot, a non-hostile call is the same refusal.
                    return (status, self.snapshots.is_empty() && !hostile && status == fmi2Error, vec![]);
                }
                let (state, tracked) = self.snapshots[rng.below(self.snapshots.len())];
                let status = fmi2SetFMUstate(c, state);
                if status == fmi2OK {
                    self.t = tracked;
                }
                (status, false, vec![])
            }
            "FreeFMUstate" => {
                if hostile {
                    let mut foreign = [0u64; 8].as_mut_ptr() as fmi2FMUstate;
                    return (fmi2FreeFMUstate(c, &mut foreign), false, vec![]);
                }
                if self.snapshots.is_empty() {
                    let mut none: fmi2FMUstate = null_mut();
                    return (fmi2FreeFMUstate(c, &mut none), false, vec![]);
                }
                let (mut state, _) = self.snapshots.remove(rng.below(self.snapshots.len()));
                let status = fmi2FreeFMUstate(c, &mut state);
                assert!(state.is_null());
                (status, false, vec![])
            }
            "SerializeFMUstate" => {
                if hostile || self.snapshots.is_empty() {
                    let mut size = 0;
                    let status = fmi2SerializedFMUstateSize(c, null_mut(), &mut size);
                    return (status, !hostile && status == fmi2Error, vec![]);
                }
                let (state, tracked) = self.snapshots[rng.below(self.snapshots.len())];
                let mut size = 0;
                let status = fmi2SerializedFMUstateSize(c, state, &mut size);
                if status != fmi2OK {
                    return (status, false, vec![]);
                }
                let mut bytes = vec![0u8; size];
                let status = fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size);
                if status == fmi2OK {
                    self.blob = Some((bytes, tracked));
                }
                (status, false, vec![])
            }
            "DeSerializeFMUstate" => {
                let mut state: fmi2FMUstate = null_mut();
                let Some((mut bytes, tracked)) = self.blob.clone() else {
                    let junk: Vec<u8> = (0..64).map(|_| rng.next() as u8).collect();
                    let status = fmi2DeSerializeFMUstate(c, junk.as_ptr() as *const fmi2Byte, junk.len(), &mut state);
                    return (status, !hostile && status == fmi2Error, vec![]);
                };
                if hostile {
                    // one flipped byte (the checksum or the data it covers) or a truncation
                    if rng.chance(50) {
                        let at = rng.below(bytes.len());
                        bytes[at] ^= 1 << rng.below(8);
                    } else {
                        bytes.truncate(rng.below(bytes.len()));
                    }
                }
                let status = fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut state);
                if status == fmi2OK {
                    let restored = fmi2SetFMUstate(c, state);
                    self.builds += 1;
                    assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
                    if restored == fmi2OK {
                        self.t = tracked;
                    }
                    // A state of the other kind was never made here; a restored one may be refused
                    // only for a design that is refused (changed parameters).
                    assert!(restored == fmi2OK || tracked.parameters_changed, "restoring a serialized state");
                }
                (status, false, vec![])
            }
            "SetupExperiment" => {
                let start = if hostile { f64::NAN } else { 0.0 };
                (fmi2SetupExperiment(c, 0, 0.0, start, 0, 0.0), false, vec![])
            }
            "EnterInitializationMode" => (fmi2EnterInitializationMode(c), false, vec![]),
            "ExitInitializationMode" => {
                let status = fmi2ExitInitializationMode(c);
                if self.t.s == Init {
                    self.builds += 1;
                }
                (status, self.t.parameters_changed, vec![])
            }
            "Terminate" => (fmi2Terminate(c), false, vec![]),
            "GetReal" => {
                let count = 1 + rng.below(4);
                let mut vrs: Vec<u32> = (0..count).map(|_| rng.pick(&self.reals)).collect();
                if hostile {
                    vrs[0] = self.info.variables.len() as u32 + rng.next() % 100;
                }
                let mut out = vec![0.0; count];
                if hostile && rng.chance(30) {
                    return (fmi2GetReal(c, vrs.as_ptr(), count, null_mut()), false, vec![]);
                }
                let status = fmi2GetReal(c, vrs.as_ptr(), count, out.as_mut_ptr());
                // Reading in Initialization Mode builds the model.
                if self.t.s == Init && status == fmi2OK {
                    self.builds += 1;
                }
                (status, flexible_values, out)
            }
            "SetRealParameter" => {
                if self.parameters.is_empty() || (self.t.s == Init && !self.may_build()) {
                    return (
                        if allowed(name, self.cs, self.t.s) && !hostile { fmi2OK } else { fmi2Error },
                        false,
                        vec![],
                    );
                }
                let (vr, start, min, max) = rng.pick(&self.parameters);
                let value = if hostile { f64::NAN } else { (start * (0.9 + 0.2 * rng.unit())).clamp(min, max) };
                let status = fmi2SetReal(c, &vr, 1, &value);
                if status == fmi2OK {
                    self.t.parameters_changed |= value != start;
                }
                (status, false, vec![])
            }
            "SetRealInput" => {
                if self.inputs.is_empty() {
                    return (
                        if allowed(name, self.cs, self.t.s) && !hostile { fmi2OK } else { fmi2Error },
                        false,
                        vec![],
                    );
                }
                let vr = rng.pick(&self.inputs);
                let extreme = rng.chance(2);
                let value = if hostile {
                    f64::NAN
                } else if extreme {
                    1e300
                } else {
                    1e-2 * (2.0 * rng.unit() - 1.0)
                };
                let status = fmi2SetReal(c, &vr, 1, &value);
                if status == fmi2OK {
                    self.t.extreme |= extreme;
                }
                (status, false, vec![])
            }
            "SetRealInputDerivatives" => {
                let Some(vr) = self.inputs.first().copied() else {
                    return (
                        if allowed(name, self.cs, self.t.s) && !hostile { fmi2OK } else { fmi2Error },
                        false,
                        vec![],
                    );
                };
                let (order, rate) = if hostile { (2, 1.0) } else { (1, 0.1 * (2.0 * rng.unit() - 1.0)) };
                (fmi2SetRealInputDerivatives(c, &vr, 1, &order, &rate), false, vec![])
            }
            "GetRealOutputDerivatives" => {
                let outputs: Vec<u32> = (0..self.info.variables.len() as u32)
                    .filter(|v| self.info.variables[*v as usize].causality == Causality::Output)
                    .filter(|v| self.info.variables[*v as usize].var_type == VarType::Real)
                    .collect();
                let vr = rng.pick(&outputs);
                let order = if hostile { 0 } else { 1 };
                let mut value = 0.0;
                let status = fmi2GetRealOutputDerivatives(c, &vr, 1, &order, &mut value);
                (status, flexible_values, vec![value])
            }
            "DoStep" => {
                let h = self.step_size() * [0.5, 1.0, 1.0, 2.0, 10.0][rng.below(5)];
                let at = if hostile { self.t.time + 1.0 } else { self.t.time };
                let status = fmi2DoStep(c, at, h, 1);
                if status == fmi2OK {
                    self.t.time += h;
                }
                (status, flexible_values, vec![])
            }
            "GetRealStatus" => {
                let mut value = f64::NAN;
                let kind = if hostile { fmi2PendingStatus } else { fmi2LastSuccessfulTime };
                let status = fmi2GetRealStatus(c, kind, &mut value);
                if status == fmi2OK {
                    assert!((value - self.t.time).abs() <= 1e-9 * self.t.time.max(1.0), "{value} vs {}", self.t.time);
                }
                (status, false, vec![value])
            }
            "GetBooleanStatus" => {
                let mut value = 0;
                let kind = if hostile { fmi2DoStepStatus } else { fmi2Terminated };
                (fmi2GetBooleanStatus(c, kind, &mut value), false, vec![])
            }
            "EnterEventMode" => (fmi2EnterEventMode(c), false, vec![]),
            "NewDiscreteStates" => {
                let mut info = fmi2EventInfo::default();
                let target = if hostile { null_mut() } else { &mut info as *mut fmi2EventInfo };
                (fmi2NewDiscreteStates(c, target), false, vec![])
            }
            "EnterContinuousTimeMode" => (fmi2EnterContinuousTimeMode(c), false, vec![]),
            "CompletedIntegratorStep" => {
                let (mut enter, mut terminate) = (0, 0);
                let target = if hostile { null_mut() } else { &mut enter as *mut fmi2Boolean };
                (fmi2CompletedIntegratorStep(c, 1, target, &mut terminate), false, vec![])
            }
            "SetContinuousStates" => {
                let extreme = rng.chance(2);
                let x: Vec<f64> =
                    (0..n).map(|_| if extreme { 1e300 } else { 1e-3 * (2.0 * rng.unit() - 1.0) }).collect();
                let count = if hostile { n + 1 } else { n };
                let status = fmi2SetContinuousStates(c, if count == 0 { null() } else { x.as_ptr() }, count);
                if status == fmi2OK {
                    self.t.extreme |= extreme;
                }
                (status, false, vec![])
            }
            "SetTime" => {
                let time = if hostile { f64::INFINITY } else { self.t.time + 1e-4 * rng.unit() };
                let status = fmi2SetTime(c, time);
                if status == fmi2OK {
                    self.t.time = time;
                }
                (status, false, vec![])
            }
            "GetDerivatives" | "GetContinuousStates" | "GetNominals" => {
                let mut x = vec![0.0; n + 1];
                let count = if hostile { n + 1 } else { n };
                let f = match name {
                    "GetDerivatives" => fmi2GetDerivatives,
                    "GetContinuousStates" => fmi2GetContinuousStates,
                    _ => fmi2GetNominalsOfContinuousStates,
                };
                let status = f(c, x.as_mut_ptr(), count);
                if self.t.s == Init && status == fmi2OK && name != "GetNominals" {
                    self.builds += 1;
                }
                x.truncate(n);
                (status, flexible_values && name == "GetDerivatives", x)
            }
            "CancelStep" => (fmi2CancelStep(c), false, vec![]),
            "GetDirectionalDerivative" => {
                let (vr, dv) = (0u32, 1.0);
                let mut out = 0.0;
                (fmi2GetDirectionalDerivative(c, &vr, 1, &vr, 1, &dv, &mut out), false, vec![])
            }
            other => unreachable!("{other}"),
        }
    }
}

impl Drop for Sequence {
    fn drop(&mut self) {
        for (mut state, _) in self.snapshots.drain(..) {
            unsafe { fmi2FreeFMUstate(self.c, &mut state) };
        }
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fn run(entry_index: usize) {
    let info = MODELS[entry_index].info;
    let mut rng = Rng(0x5EED_0000 + entry_index as u64);
    let mut total = 0;
    let kinds: &[bool] = if info.model_exchange { &[true, false] } else { &[true] };
    for &cs in kinds {
        let mut sequence = Sequence::new(info, cs);
        while sequence.calls < CALLS_PER_FMU / kinds.len() {
            sequence.call(&mut rng);
        }
        total += sequence.calls;
    }
    assert!(total >= CALLS_PER_FMU, "{total}");
}

#[test]
fn random_call_sequences_follow_the_state_machine_of_every_fmu() {
    // One thread per FMU: the sequences are independent (and their instances too).
    let handles: Vec<_> = (0..MODELS.len()).map(|i| std::thread::spawn(move || run(i))).collect();
    let mut failures = Vec::new();
    for (i, handle) in handles.into_iter().enumerate() {
        if let Err(panic) = handle.join() {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!("{}: {message}", MODELS[i].info.model_identifier));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
