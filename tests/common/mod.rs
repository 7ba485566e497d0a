//! An FMU instance called through the exported C ABI exactly as an importer calls it, with a
//! recording logger and its variables looked up by name (shared by the integration tests).
#![allow(dead_code)]

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::ModelInfo;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::null;
use std::sync::Mutex;

/// Messages logged to one instance: (status, category, message).
pub type Log = Mutex<Vec<(fmi2Status, String, String)>>;

extern "C" fn record(
    env: *mut c_void,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    // SAFETY: env is the &Log we handed to fmi2Instantiate; strings are NUL-terminated.
    let log = unsafe { &*(env as *const Log) };
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    log.lock().unwrap().push((status, text(category), text(message)));
}

/// One instance. The logger type of the standard is variadic, which stable Rust cannot define; a
/// non-variadic function called with no extra arguments is what ctypes importers pass as well.
pub struct Fmu {
    pub component: fmi2Component,
    pub info: &'static ModelInfo,
    pub log: Box<Log>,
}

impl Fmu {
    pub fn new(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
        let log: Box<Log> = Box::default();
        let functions = fmi2CallbackFunctions {
            // SAFETY: see the note on `Fmu`.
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
        let name = CString::new("test").unwrap();
        let guid = CString::new(info.guid).unwrap();
        let component = unsafe { fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), null(), &functions, 0, 0) };
        assert!(!component.is_null(), "{}: fmi2Instantiate", info.model_identifier);
        Fmu { component, info, log }
    }

    pub fn vr(&self, name: &str) -> fmi2ValueReference {
        let index = self.info.index_of(name).unwrap_or_else(|| panic!("{} has no {name}", self.info.model_identifier));
        index as fmi2ValueReference
    }

    /// setupExperiment, the parameters (Real, or Boolean where the value is a bool), enter
    /// initialization; the exit is left to the caller (it may be refused).
    pub fn setup(&self, reals: &[(&str, f64)], booleans: &[(&str, bool)]) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        }
        for (name, value) in reals {
            assert_eq!(self.set_real(name, *value), fmi2OK, "{name}: {}", self.last_message());
        }
        for (name, value) in booleans {
            assert_eq!(self.set_boolean(name, *value), fmi2OK, "{name}");
        }
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(self.component), fmi2OK);
        }
    }

    pub fn exit_initialization(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.component) }
    }

    /// Co-simulation instance, initialized with these parameters.
    pub fn initialized(info: &'static ModelInfo, reals: &[(&str, f64)], booleans: &[(&str, bool)]) -> Fmu {
        let fmu = Fmu::new(info, fmi2CoSimulation);
        fmu.setup(reals, booleans);
        assert_eq!(fmu.exit_initialization(), fmi2OK, "{}", fmu.last_message());
        fmu
    }

    pub fn set_real(&self, name: &str, value: f64) -> fmi2Status {
        let reference = self.vr(name);
        unsafe { fmi2SetReal(self.component, &reference, 1, &value) }
    }

    pub fn set_reals(&self, names: &[&str], values: &[f64]) {
        let references: Vec<fmi2ValueReference> = names.iter().map(|n| self.vr(n)).collect();
        let status = unsafe { fmi2SetReal(self.component, references.as_ptr(), references.len(), values.as_ptr()) };
        assert_eq!(status, fmi2OK, "{}", self.last_message());
    }

    pub fn set_rates(&self, names: &[&str], rates: &[f64]) {
        let references: Vec<fmi2ValueReference> = names.iter().map(|n| self.vr(n)).collect();
        let orders = vec![1; references.len()];
        let status = unsafe {
            fmi2SetRealInputDerivatives(
                self.component,
                references.as_ptr(),
                references.len(),
                orders.as_ptr(),
                rates.as_ptr(),
            )
        };
        assert_eq!(status, fmi2OK, "{}", self.last_message());
    }

    pub fn set_boolean(&self, name: &str, value: bool) -> fmi2Status {
        let reference = self.vr(name);
        let flag = fmi2Boolean::from(value);
        unsafe { fmi2SetBoolean(self.component, &reference, 1, &flag) }
    }

    pub fn set_integer(&self, name: &str, value: i32) -> fmi2Status {
        let reference = self.vr(name);
        unsafe { fmi2SetInteger(self.component, &reference, 1, &value) }
    }

    pub fn real(&self, name: &str) -> f64 {
        let reference = self.vr(name);
        let mut value = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.component, &reference, 1, &mut value) }, fmi2OK, "{name}");
        value
    }

    pub fn reals(&self, names: &[&str]) -> Vec<f64> {
        names.iter().map(|n| self.real(n)).collect()
    }

    pub fn step(&self, time: f64, step: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.component, time, step, 1) }
    }

    /// The last message logged, whatever its status.
    pub fn last_message(&self) -> String {
        self.log.lock().unwrap().last().map(|m| m.2.clone()).unwrap_or_default()
    }

    /// Every message logged in `category`.
    pub fn messages(&self, category: &str) -> Vec<String> {
        self.log.lock().unwrap().iter().filter(|m| m.1 == category).map(|m| m.2.clone()).collect()
    }

    pub fn debug_logging(&self, category: &str) {
        let category = CString::new(category).unwrap();
        let pointer = category.as_ptr();
        assert_eq!(unsafe { fmi2SetDebugLogging(self.component, 1, 1, &pointer) }, fmi2OK);
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.component) };
    }
}

/// A CSV of numbers with a header row.
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `path` (relative to the crate); `hex`: values are f64 bit patterns in hexadecimal.
    pub fn read(path: &str, hex: bool) -> Table {
        let full = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{full}: {e}"));
        let mut lines = text.lines();
        let names = lines.next().expect("a header").split(',').map(str::to_string).collect();
        let parse = |v: &str| {
            if hex {
                f64::from_bits(u64::from_str_radix(v, 16).expect("hex bits"))
            } else {
                v.parse().expect("a number")
            }
        };
        let rows = lines.filter(|l| !l.is_empty()).map(|l| l.split(',').map(parse).collect()).collect();
        Table { names, rows }
    }

    pub fn column(&self, name: &str) -> Vec<f64> {
        let index = self.names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[index]).collect()
    }
}

/// max |v|.
pub fn peak(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}
