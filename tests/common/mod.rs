//! An FMU instance called through the exported C ABI exactly as an importer calls it, with a
//! recording logger, its variables named by name or by generated value reference (shared by the
//! integration tests).
#![allow(dead_code, reason = "each test binary uses a part of the shared helpers")]

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::ModelInfo;
use halfcar_fmu::models::MODELS;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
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

/// Callbacks whose logger appends to `log`. The logger type of the standard is variadic, which
/// stable Rust cannot define; a non-variadic function called with no extra arguments is what
/// ctypes importers (fmpy) pass as well.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see above.
        logger: Some(unsafe {
            std::mem::transmute::<
                *const (),
                unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
            >(record as *const ())
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

/// Callbacks without a logger.
pub fn silent_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

/// The model `id` of the library.
pub fn info(id: &str) -> &'static ModelInfo {
    MODELS.iter().find(|m| m.info.model_identifier == id).unwrap_or_else(|| panic!("no model {id}")).info
}

/// fmuResourceLocation of the model `id`: its resources folder in the source tree, as a file URI.
pub fn resources(id: &str) -> CString {
    CString::new(format!("file://{}/src/interface/resources/{id}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// A variable: its name, or its value reference (the generated constants).
pub trait Variable {
    fn reference(self, info: &ModelInfo) -> fmi2ValueReference;
}

impl Variable for usize {
    fn reference(self, _: &ModelInfo) -> fmi2ValueReference {
        fmi2ValueReference::try_from(self).expect("a value reference")
    }
}

impl<S: AsRef<str> + ?Sized> Variable for &S {
    fn reference(self, info: &ModelInfo) -> fmi2ValueReference {
        let name = self.as_ref();
        let index = info.index_of(name).unwrap_or_else(|| panic!("{} has no {name}", info.model_identifier));
        fmi2ValueReference::try_from(index).expect("a value reference")
    }
}

/// One instance, freed when dropped.
pub struct Fmu {
    pub component: fmi2Component,
    pub info: &'static ModelInfo,
    pub log: Box<Log>,
}

// An instance is used by one thread at a time (FMI 2.0 section 2.1.2), and may move between them.
unsafe impl Send for Fmu {}

impl Fmu {
    /// fmi2Instantiate with `guid` and the resource location `location` (None: null): the instance, or
    /// the messages logged by the refusal.
    pub fn instantiate(
        info: &'static ModelInfo,
        kind: fmi2Type,
        guid: &str,
        location: Option<&CStr>,
    ) -> Result<Fmu, Vec<String>> {
        let log: Box<Log> = Box::default();
        let functions = callbacks(&log);
        let guid = CString::new(guid).unwrap();
        let location = location.map_or(null(), CStr::as_ptr);
        let component = unsafe { fmi2Instantiate(c"test".as_ptr(), kind, guid.as_ptr(), location, &functions, 0, 0) };
        if component.is_null() {
            return Err(log.lock().unwrap().iter().map(|m| m.2.clone()).collect());
        }
        Ok(Fmu { component, info, log })
    }

    /// An instance with its resources folder.
    pub fn new(info: &'static ModelInfo, kind: fmi2Type) -> Fmu {
        let location = resources(info.model_identifier);
        Fmu::instantiate(info, kind, info.guid, Some(&location))
            .unwrap_or_else(|log| panic!("{}: fmi2Instantiate: {log:?}", info.model_identifier))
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

    pub fn vr(&self, variable: impl Variable) -> fmi2ValueReference {
        variable.reference(self.info)
    }

    pub fn set_real(&self, variable: impl Variable, value: f64) -> fmi2Status {
        let reference = self.vr(variable);
        unsafe { fmi2SetReal(self.component, &reference, 1, &value) }
    }

    pub fn set_reals<V: Variable + Copy>(&self, variables: &[V], values: &[f64]) {
        let references: Vec<fmi2ValueReference> = variables.iter().map(|v| self.vr(*v)).collect();
        let status = unsafe { fmi2SetReal(self.component, references.as_ptr(), references.len(), values.as_ptr()) };
        assert_eq!(status, fmi2OK, "{}", self.last_message());
    }

    pub fn set_rates<V: Variable + Copy>(&self, variables: &[V], rates: &[f64]) {
        let references: Vec<fmi2ValueReference> = variables.iter().map(|v| self.vr(*v)).collect();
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

    pub fn set_boolean(&self, variable: impl Variable, value: bool) -> fmi2Status {
        let reference = self.vr(variable);
        let flag = fmi2Boolean::from(value);
        unsafe { fmi2SetBoolean(self.component, &reference, 1, &flag) }
    }

    pub fn set_integer(&self, variable: impl Variable, value: fmi2Integer) -> fmi2Status {
        let reference = self.vr(variable);
        unsafe { fmi2SetInteger(self.component, &reference, 1, &value) }
    }

    pub fn set_string(&self, variable: impl Variable, value: &str) -> fmi2Status {
        let reference = self.vr(variable);
        let text = CString::new(value).unwrap();
        unsafe { fmi2SetString(self.component, &reference, 1, &text.as_ptr()) }
    }

    /// fmi2GetReal of one variable: its status and value.
    pub fn get_real(&self, variable: impl Variable) -> (fmi2Status, f64) {
        let reference = self.vr(variable);
        let mut value = f64::NAN;
        (unsafe { fmi2GetReal(self.component, &reference, 1, &mut value) }, value)
    }

    /// The value of a Real variable, which must be readable.
    pub fn real(&self, variable: impl Variable) -> f64 {
        let (status, value) = self.get_real(variable);
        assert_eq!(status, fmi2OK, "{}", self.last_message());
        value
    }

    pub fn reals<V: Variable + Copy>(&self, variables: &[V]) -> Vec<f64> {
        variables.iter().map(|v| self.real(*v)).collect()
    }

    pub fn step(&self, time: f64, step: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.component, time, step, 1) }
    }

    /// The last message logged, whatever its status.
    pub fn last_message(&self) -> String {
        self.log.lock().unwrap().last().map(|m| m.2.clone()).unwrap_or_default()
    }

    /// The last message logged, which must be an error in category logStatusError.
    pub fn last_error(&self) -> String {
        let log = self.log.lock().unwrap();
        let (status, category, message) = log.last().cloned().expect("a logged message");
        assert_eq!((status, category.as_str()), (fmi2Error, "logStatusError"), "{message}");
        message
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

    /// fmi2GetFMUstate and fmi2SerializeFMUstate: the bytes of the present state.
    pub fn serialize(&self) -> Vec<u8> {
        let c = self.component;
        let mut state: fmi2FMUstate = null_mut();
        let mut size = 0;
        unsafe {
            assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr().cast::<fmi2Byte>(), size), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
            bytes
        }
    }

    /// fmi2DeSerializeFMUstate then fmi2SetFMUstate: the status of the first refusal.
    pub fn restore(&self, bytes: &[u8]) -> fmi2Status {
        let c = self.component;
        let mut state: fmi2FMUstate = null_mut();
        unsafe {
            let status = fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast::<fmi2Byte>(), bytes.len(), &mut state);
            if status != fmi2OK {
                assert!(state.is_null());
                return status;
            }
            let status = fmi2SetFMUstate(c, state);
            assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
            status
        }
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
