//! Coverage-guided fuzzing of the exported FMI 2.0 C ABI of every model: the input picks a model
//! and a kind, then drives a sequence of calls with arguments taken from it (value references in
//! and out of range, extreme and non-finite numbers, null pointers, wrong counts, random buffers and
//! bit-flipped serialized states as FMU states, foreign pointers as components and FMU states).
//!
//! A finding is a crash of the process (a sanitizer report, an abort) or a violated invariant:
//! a panic caught at the ABI (logged as "internal error"), a non-finite Real read after fmi2OK, a
//! status outside fmi2OK/fmi2Error.
//!
//!     cargo +nightly fuzz run abi fuzz/corpus/abi -- -max_total_time=600
#![no_main]

use halfcar_fmu_library::fmi2::abi::*;
use halfcar_fmu_library::fmi2::types::*;
use halfcar_fmu_library::fmi2::variables::{ModelInfo, VarType};
use halfcar_fmu_library::models::MODELS;
use libfuzzer_sys::fuzz_target;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};

/// Models whose initialization is a synthesis of ~0.1-1 s: built at most once per input.
const EXPENSIVE: [&str; 2] = ["CentralizedHinf", "DecentralizedHinf"];
const MAX_CALLS: usize = 256;

extern "C" fn logger(
    _env: *mut c_void,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    message: fmi2String,
) {
    // SAFETY: the FMU passes a NUL-terminated message.
    let text = unsafe { CStr::from_ptr(message as *const c_char) }.to_string_lossy();
    if text.contains("internal error") {
        eprintln!("caught panic: {text}");
        std::process::abort();
    }
}

/// The input as a stream of arguments (zeros once it runs out).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn f64(&mut self) -> f64 {
        const SPECIAL: [f64; 16] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-3,
            0.5,
            1e-300,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN_POSITIVE,
            1e40,
            3.0,
        ];
        let tag = self.u8();
        if tag < 128 {
            SPECIAL[usize::from(tag) % SPECIAL.len()]
        } else {
            f64::from_bits(u64::from(self.u32()) | (u64::from(self.u32()) << 32))
        }
    }
    fn empty(&self) -> bool {
        self.0.is_empty()
    }
}

struct Harness {
    info: &'static ModelInfo,
    kind: fmi2Type,
    c: fmi2Component,
    states: Vec<fmi2FMUstate>,
    blob: Vec<u8>,
    time: f64,
    builds: usize,
}

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: a non-variadic logger called without extra arguments (as in tests/abi.rs).
        logger: Some(unsafe {
            std::mem::transmute::<
                *const (),
                unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
            >(logger as *const ())
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

fn instantiate(info: &ModelInfo, kind: fmi2Type) -> fmi2Component {
    let resources = CString::new(format!(
        "file://{}/../src/interface/resources/{}",
        env!("CARGO_MANIFEST_DIR"),
        info.model_identifier
    ))
    .unwrap();
    let (name, guid) = (CString::new("fuzz").unwrap(), CString::new(info.guid).unwrap());
    unsafe { fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), resources.as_ptr(), &callbacks(), 0, 1) }
}

fn status_ok(status: fmi2Status) -> bool {
    assert!(status == fmi2OK || status == fmi2Error, "status {status}");
    status == fmi2OK
}

fn finite(status: fmi2Status, values: &[f64], what: &str) {
    if status_ok(status) {
        assert!(values.iter().all(|v| v.is_finite()), "{what} returned fmi2OK with {values:?}");
    }
}

impl Harness {
    fn expensive(&self) -> bool {
        EXPENSIVE.contains(&self.info.model_identifier)
    }

    /// Whether a call that may build the model is affordable.
    fn may_build(&mut self) -> bool {
        self.builds += 1;
        !self.expensive() || self.builds <= 2
    }

    fn vr(&self, b: &mut Bytes) -> fmi2ValueReference {
        let n = self.info.variables.len() as u32;
        let raw = b.u8();
        if raw == 255 {
            b.u32()
        } else {
            u32::from(raw) % (n + 2)
        }
    }

    fn vrs(&self, b: &mut Bytes) -> Vec<fmi2ValueReference> {
        let count = usize::from(b.u8() % 5);
        (0..count).map(|_| self.vr(b)).collect()
    }

    /// A component: ours, or now and then a null or foreign pointer.
    fn component(&self, b: &mut Bytes, foreign: &mut [u8; 64]) -> fmi2Component {
        match b.u8() % 32 {
            0 => null_mut(),
            1 => foreign.as_mut_ptr() as fmi2Component,
            _ => self.c,
        }
    }

    unsafe fn call(&mut self, b: &mut Bytes) {
        let mut foreign = [0u8; 64];
        let c = self.component(b, &mut foreign);
        let n = self.info.states.len();
        match b.u8() % 34 {
            0 => {
                let _ = status_ok(fmi2SetupExperiment(c, 0, 0.0, b.f64(), i32::from(b.u8() & 1), b.f64()));
            }
            1 => {
                let _ = status_ok(fmi2EnterInitializationMode(c));
            }
            2 => {
                if self.may_build() {
                    let _ = status_ok(fmi2ExitInitializationMode(c));
                }
            }
            3 => {
                let _ = status_ok(fmi2Terminate(c));
            }
            4 => {
                if self.may_build() {
                    let _ = status_ok(fmi2Reset(c));
                    self.time = 0.0;
                }
            }
            5 => {
                if !self.may_build() {
                    return;
                }
                let vrs = self.vrs(b);
                let mut out = vec![0.0; vrs.len()];
                let ptr = if b.u8() == 0 { null_mut() } else { out.as_mut_ptr() };
                finite(fmi2GetReal(c, vrs.as_ptr(), vrs.len(), ptr), &out, "fmi2GetReal");
            }
            6 => {
                let vrs = self.vrs(b);
                let values: Vec<f64> = vrs.iter().map(|_| b.f64()).collect();
                let _ = status_ok(fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()));
            }
            7 => {
                let vrs = self.vrs(b);
                let values: Vec<fmi2Integer> = vrs.iter().map(|_| b.u32() as i32).collect();
                let _ = status_ok(fmi2SetInteger(c, vrs.as_ptr(), vrs.len(), values.as_ptr()));
            }
            8 => {
                if !self.may_build() {
                    return;
                }
                let vrs = self.vrs(b);
                let mut out = vec![0; vrs.len()];
                let _ = status_ok(fmi2GetInteger(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()));
                let mut flags = vec![0; vrs.len()];
                let _ = status_ok(fmi2GetBoolean(c, vrs.as_ptr(), vrs.len(), flags.as_mut_ptr()));
                let mut strings = vec![null(); vrs.len()];
                if status_ok(fmi2GetString(c, vrs.as_ptr(), vrs.len(), strings.as_mut_ptr())) {
                    assert!(strings.iter().all(|s| !s.is_null()));
                }
            }
            9 => {
                let vrs = self.vrs(b);
                let flags: Vec<fmi2Boolean> = vrs.iter().map(|_| i32::from(b.u8() % 3)).collect();
                let _ = status_ok(fmi2SetBoolean(c, vrs.as_ptr(), vrs.len(), flags.as_ptr()));
            }
            10 => {
                let vrs = self.vrs(b);
                let texts: Vec<CString> = vrs
                    .iter()
                    .map(|_| CString::new(vec![b'a' + b.u8() % 26; usize::from(b.u8() % 8)]).unwrap())
                    .collect();
                let pointers: Vec<fmi2String> = texts.iter().map(|t| t.as_ptr()).collect();
                let _ = status_ok(fmi2SetString(c, vrs.as_ptr(), vrs.len(), pointers.as_ptr()));
            }
            11 | 12 | 13 => {
                let at = if b.u8() % 8 == 0 { b.f64() } else { self.time };
                let h = if b.u8() % 2 == 0 { self.info.default_step } else { b.f64() };
                if status_ok(fmi2DoStep(c, at, h, 1)) {
                    self.time = at + h;
                }
            }
            14 => {
                let vrs = self.vrs(b);
                let orders: Vec<fmi2Integer> = vrs.iter().map(|_| i32::from(b.u8() % 3)).collect();
                let values: Vec<f64> = vrs.iter().map(|_| b.f64()).collect();
                let _ = status_ok(fmi2SetRealInputDerivatives(
                    c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    values.as_ptr(),
                ));
            }
            15 => {
                let vrs = self.vrs(b);
                let orders: Vec<fmi2Integer> = vrs.iter().map(|_| i32::from(b.u8() % 3)).collect();
                let mut out = vec![0.0; vrs.len()];
                let status =
                    fmi2GetRealOutputDerivatives(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr());
                finite(status, &out, "fmi2GetRealOutputDerivatives");
            }
            16 => {
                let mut state = null_mut();
                if status_ok(fmi2GetFMUstate(c, &mut state)) {
                    self.states.push(state);
                }
            }
            17 => {
                let state = match b.u8() % 4 {
                    0 => foreign.as_mut_ptr() as fmi2FMUstate,
                    1 => null_mut(),
                    _ => self.states.last().copied().unwrap_or(null_mut()),
                };
                let _ = status_ok(fmi2SetFMUstate(c, state));
            }
            18 => {
                if let Some(mut state) = self.states.pop() {
                    let _ = status_ok(fmi2FreeFMUstate(c, &mut state));
                }
            }
            19 => {
                let Some(state) = self.states.last().copied() else { return };
                let mut size = 0;
                if status_ok(fmi2SerializedFMUstateSize(c, state, &mut size)) {
                    let mut bytes = vec![0u8; size];
                    let short = if b.u8() % 8 == 0 { size / 2 } else { size };
                    if status_ok(fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, short)) {
                        self.blob = bytes;
                    }
                }
            }
            20 => {
                if !self.may_build() {
                    return;
                }
                let mut bytes = self.blob.clone();
                match b.u8() % 4 {
                    0 if !bytes.is_empty() => {
                        let at = usize::from(b.u8()) * bytes.len() / 256;
                        bytes[at] ^= b.u8() | 1;
                    }
                    1 => bytes = (0..usize::from(b.u8())).map(|_| b.u8()).collect(),
                    2 => bytes.truncate(usize::from(b.u8())),
                    _ => {}
                }
                let mut state = null_mut();
                if status_ok(fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut state)) {
                    let _ = status_ok(fmi2SetFMUstate(c, state));
                    self.states.push(state);
                }
            }
            21 => {
                let _ = status_ok(fmi2EnterEventMode(c));
            }
            22 => {
                let mut info = fmi2EventInfo::default();
                let _ = status_ok(fmi2NewDiscreteStates(c, if b.u8() == 0 { null_mut() } else { &mut info }));
            }
            23 => {
                let _ = status_ok(fmi2EnterContinuousTimeMode(c));
            }
            24 => {
                let (mut enter, mut stop) = (0, 0);
                let _ = status_ok(fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut stop));
            }
            25 => {
                let _ = status_ok(fmi2SetTime(c, b.f64()));
            }
            26 => {
                let count = if b.u8() % 8 == 0 { usize::from(b.u8() % 16) } else { n };
                let x: Vec<f64> = (0..count).map(|_| b.f64()).collect();
                let _ = status_ok(fmi2SetContinuousStates(c, x.as_ptr(), count));
            }
            27 | 28 => {
                if !self.may_build() {
                    return;
                }
                let count = if b.u8() % 8 == 0 { usize::from(b.u8() % 16) } else { n };
                let mut x = vec![0.0; count];
                let (status, what) = match b.u8() % 3 {
                    0 => (fmi2GetDerivatives(c, x.as_mut_ptr(), count), "fmi2GetDerivatives"),
                    1 => (fmi2GetContinuousStates(c, x.as_mut_ptr(), count), "fmi2GetContinuousStates"),
                    _ => (fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), count), "fmi2GetNominals"),
                };
                finite(status, &x, what);
            }
            29 => {
                let mut x = [0.0; 4];
                let _ = status_ok(fmi2GetEventIndicators(c, x.as_mut_ptr(), usize::from(b.u8() % 3)));
            }
            30 => {
                let mut real = 0.0;
                let mut flag = 0;
                let mut status = 0;
                let mut text = null();
                let mut integer = 0;
                let kind = i32::from(b.u8() % 5);
                finite(fmi2GetRealStatus(c, kind, &mut real), &[real], "fmi2GetRealStatus");
                let _ = status_ok(fmi2GetBooleanStatus(c, kind, &mut flag));
                let _ = status_ok(fmi2GetStatus(c, kind, &mut status));
                let _ = status_ok(fmi2GetStringStatus(c, kind, &mut text));
                let _ = status_ok(fmi2GetIntegerStatus(c, kind, &mut integer));
                let _ = status_ok(fmi2CancelStep(c));
            }
            31 => {
                let category =
                    CString::new(["logAll", "logEvents", "logStatusError", "nonsense"][usize::from(b.u8() % 4)])
                        .unwrap();
                let categories = [category.as_ptr()];
                let _ = status_ok(fmi2SetDebugLogging(
                    c,
                    i32::from(b.u8() & 1),
                    usize::from(b.u8() % 2),
                    categories.as_ptr(),
                ));
            }
            32 => {
                let (vr, dv) = (self.vr(b), b.f64());
                let mut out = 0.0;
                let _ = status_ok(fmi2GetDirectionalDerivative(c, &vr, 1, &vr, 1, &dv, &mut out));
            }
            _ => {
                if self.may_build() {
                    self.free();
                    self.c = instantiate(self.info, self.kind);
                    assert!(!self.c.is_null());
                    self.time = 0.0;
                }
            }
        }
    }

    fn free(&mut self) {
        for mut state in self.states.drain(..) {
            unsafe { fmi2FreeFMUstate(self.c, &mut state) };
        }
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let info = MODELS[usize::from(b.u8()) % MODELS.len()].info;
    let kind = if info.model_exchange && b.u8() & 1 == 1 { fmi2ModelExchange } else { fmi2CoSimulation };
    let c = instantiate(info, kind);
    assert!(!c.is_null(), "{}", info.model_identifier);
    let _ = VarType::Real;
    let mut harness = Harness { info, kind, c, states: Vec::new(), blob: Vec::new(), time: 0.0, builds: 0 };
    let mut calls = 0;
    while !b.empty() && calls < MAX_CALLS {
        unsafe { harness.call(&mut b) };
        calls += 1;
    }
    harness.free();
});
