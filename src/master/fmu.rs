//! Loading a packaged `.fmu` exactly as an importing tool does: unzip it, read its
//! modelDescription.xml, dlopen `binaries/linux64/<modelIdentifier>.so`, look up the FMI 2.0
//! functions, and drive an instance through them.

use crate::fmi2::types::*;
use serde::Deserialize;
use std::collections::HashMap;
use std::ffi::{c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::rc::Rc;

#[derive(Deserialize)]
struct ModelDescriptionXml {
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulationXml,
    #[serde(rename = "DefaultExperiment", default)]
    default_experiment: Option<DefaultExperimentXml>,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariablesXml,
    #[serde(rename = "ModelStructure", default)]
    model_structure: Option<ModelStructureXml>,
}

#[derive(Deserialize)]
struct ModelStructureXml {
    #[serde(rename = "Derivatives", default)]
    derivatives: Option<UnknownsXml>,
}

/// A list of `<Unknown index=... />` (their attributes are not needed).
#[derive(Deserialize)]
struct UnknownsXml {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<TypeXml>,
}

#[derive(Deserialize)]
struct CoSimulationXml {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@canInterpolateInputs", default)]
    can_interpolate_inputs: Option<String>,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    max_output_derivative_order: Option<String>,
}

/// An xs:boolean attribute ("true", "false", "1", "0"; FMI 2.0 section 2.2.1); absent: `false`.
fn xs_boolean(value: Option<&str>, attribute: &str) -> Result<bool, String> {
    match value.map(str::trim) {
        None | Some("false" | "0") => Ok(false),
        Some("true" | "1") => Ok(true),
        Some(other) => Err(format!("modelDescription.xml: {attribute}=\"{other}\" is not an xs:boolean")),
    }
}

#[derive(Deserialize)]
struct DefaultExperimentXml {
    #[serde(rename = "@stepSize", default)]
    step_size: Option<f64>,
}

#[derive(Deserialize)]
struct ModelVariablesXml {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<ScalarVariableXml>,
}

#[derive(Deserialize)]
struct ScalarVariableXml {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality", default)]
    causality: Option<String>,
    #[serde(rename = "Real", default)]
    real: Option<TypeXml>,
    #[serde(rename = "Integer", default)]
    integer: Option<TypeXml>,
    #[serde(rename = "Boolean", default)]
    boolean: Option<TypeXml>,
}

/// The type element of a ScalarVariable (`<Real/>`, `<Integer/>`, ...); its attributes are not needed.
#[derive(Deserialize)]
struct TypeXml {}

/// The type of a variable, from the element inside its ScalarVariable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    /// String or Enumeration: not read by this master.
    Other,
}

/// One variable of a modelDescription.xml, as the master needs it.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub value_reference: fmi2ValueReference,
    pub causality: String,
    pub var_type: VariableType,
}

/// What the master needs from a modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub guid: String,
    pub model_identifier: String,
    /// name -> (value reference, causality)
    pub variables: HashMap<String, (fmi2ValueReference, String)>,
    /// Output names in declaration order.
    pub outputs: Vec<String>,
    /// Every variable in declaration order, with its type.
    pub all: Vec<Variable>,
    /// The step of the DefaultExperiment, if the FMU states one.
    pub default_step: Option<f64>,
    /// CoSimulation canInterpolateInputs: the FMU takes first-order input derivatives
    /// (fmi2SetRealInputDerivatives) and integrates its inputs as ramps over a step.
    pub can_interpolate_inputs: bool,
    /// CoSimulation maxOutputDerivativeOrder: the FMU gives output derivatives up to this order
    /// (fmi2GetRealOutputDerivatives).
    pub max_output_derivative_order: u32,
    /// The number of continuous states: the entries of ModelStructure/Derivatives (FMI 2.0
    /// section 2.2.8).
    pub continuous_states: usize,
}

impl ModelDescription {
    pub fn parse(text: &str) -> Result<ModelDescription, String> {
        let xml: ModelDescriptionXml =
            quick_xml::de::from_str(text).map_err(|e| format!("modelDescription.xml: {e}"))?;
        let mut variables = HashMap::new();
        let mut outputs = Vec::new();
        let mut all = Vec::new();
        for v in xml.model_variables.variables {
            let causality = v.causality.unwrap_or_else(|| "local".into());
            if causality == "output" {
                outputs.push(v.name.clone());
            }
            let var_type = if v.real.is_some() {
                VariableType::Real
            } else if v.integer.is_some() {
                VariableType::Integer
            } else if v.boolean.is_some() {
                VariableType::Boolean
            } else {
                VariableType::Other
            };
            all.push(Variable {
                name: v.name.clone(),
                value_reference: v.value_reference,
                causality: causality.clone(),
                var_type,
            });
            variables.insert(v.name, (v.value_reference, causality));
        }
        let co_simulation = xml.co_simulation;
        let can_interpolate_inputs =
            xs_boolean(co_simulation.can_interpolate_inputs.as_deref(), "canInterpolateInputs")?;
        let max_output_derivative_order = match co_simulation.max_output_derivative_order.as_deref().map(str::trim) {
            None => 0,
            Some(text) => text.parse().map_err(|_| {
                format!("modelDescription.xml: maxOutputDerivativeOrder=\"{text}\" is not an unsigned integer")
            })?,
        };
        Ok(ModelDescription {
            guid: xml.guid,
            model_identifier: co_simulation.model_identifier,
            variables,
            outputs,
            all,
            default_step: xml.default_experiment.and_then(|d| d.step_size),
            can_interpolate_inputs,
            max_output_derivative_order,
            continuous_states: xml.model_structure.and_then(|m| m.derivatives).map_or(0, |d| d.unknowns.len()),
        })
    }

    /// The modelDescription.xml inside a packaged `.fmu`, without unpacking or loading it.
    pub fn of_fmu(fmu: &Path) -> Result<ModelDescription, String> {
        let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
        let mut entry = archive
            .by_name("modelDescription.xml")
            .map_err(|e| format!("{}: modelDescription.xml: {e}", fmu.display()))?;
        let mut text = String::new();
        std::io::Read::read_to_string(&mut entry, &mut text)
            .map_err(|e| format!("{}: modelDescription.xml: {e}", fmu.display()))?;
        ModelDescription::parse(&text).map_err(|e| format!("{}: {e}", fmu.display()))
    }

    pub fn reference(&self, name: &str) -> Result<fmi2ValueReference, String> {
        self.variables
            .get(name)
            .map(|(vr, _)| *vr)
            .ok_or_else(|| format!("{} has no variable '{name}'", self.model_identifier))
    }
}

type GetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type GetIntegerFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
type SetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
/// fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives (vr, nvr, order, value).
type SetDerivativesFn = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
type GetDerivativesFn = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
type SetIntegerFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type SetBooleanFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
type SetStringFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
type InstantiateFn = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type SetupExperimentFn =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type ComponentFn = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type DoStepFn = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
type FreeInstanceFn = unsafe extern "C" fn(fmi2Component);

/// The FMI functions the master calls, looked up with dlsym.
struct Functions {
    instantiate: InstantiateFn,
    free_instance: FreeInstanceFn,
    setup_experiment: SetupExperimentFn,
    enter_initialization_mode: ComponentFn,
    exit_initialization_mode: ComponentFn,
    terminate: ComponentFn,
    get_real: GetRealFn,
    get_integer: GetIntegerFn,
    set_real: SetRealFn,
    set_real_input_derivatives: SetDerivativesFn,
    get_real_output_derivatives: GetDerivativesFn,
    set_integer: SetIntegerFn,
    set_boolean: SetBooleanFn,
    set_string: SetStringFn,
    do_step: DoStepFn,
}

/// An unzipped, dlopen-ed FMU. Dropping it closes the library and removes the unzipped files.
pub struct LoadedFmu {
    pub description: ModelDescription,
    unzipped: PathBuf,
    library: *mut c_void,
    functions: Functions,
}

static UNZIP_COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn unzip(fmu: &Path, into: &Path) -> Result<(), String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    archive.extract(into).map_err(|e| format!("{}: cannot unzip: {e}", fmu.display()))
}

/// The last dlerror() message.
fn dl_error() -> String {
    // SAFETY: dlerror returns null or a NUL-terminated string owned by libc.
    unsafe {
        let message = libc::dlerror();
        if message.is_null() {
            "unknown dl error".into()
        } else {
            CStr::from_ptr(message).to_string_lossy().into_owned()
        }
    }
}

impl LoadedFmu {
    pub fn load(fmu: &Path) -> Result<LoadedFmu, String> {
        let unzipped = std::env::temp_dir().join(format!(
            "halfcar-master-{}-{}",
            std::process::id(),
            UNZIP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        ));
        unzip(fmu, &unzipped)?;
        let text = std::fs::read_to_string(unzipped.join("modelDescription.xml"))
            .map_err(|e| format!("{}: modelDescription.xml: {e}", fmu.display()))?;
        let description = ModelDescription::parse(&text)?;
        let binary = unzipped.join("binaries").join("linux64").join(format!("{}.so", description.model_identifier));
        let path = CString::new(binary.to_string_lossy().as_bytes()).map_err(|e| e.to_string())?;
        // SAFETY: dlopen of a file we just unpacked; RTLD_LOCAL keeps each FMU's symbols apart.
        let library = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if library.is_null() {
            return Err(format!("dlopen {}: {}", binary.display(), dl_error()));
        }
        let symbol = |name: &str| -> Result<*mut c_void, String> {
            let c_name = CString::new(name).map_err(|e| e.to_string())?;
            // SAFETY: library is a live handle.
            let pointer = unsafe { libc::dlsym(library, c_name.as_ptr()) };
            if pointer.is_null() {
                Err(format!("{}: no symbol {name}", binary.display()))
            } else {
                Ok(pointer)
            }
        };
        // SAFETY: each symbol is the FMI 2.0 function of that name, with the standard's signature.
        let functions = unsafe {
            Functions {
                instantiate: std::mem::transmute::<*mut c_void, InstantiateFn>(symbol("fmi2Instantiate")?),
                free_instance: std::mem::transmute::<*mut c_void, FreeInstanceFn>(symbol("fmi2FreeInstance")?),
                setup_experiment: std::mem::transmute::<*mut c_void, SetupExperimentFn>(symbol("fmi2SetupExperiment")?),
                enter_initialization_mode: std::mem::transmute::<*mut c_void, ComponentFn>(symbol(
                    "fmi2EnterInitializationMode",
                )?),
                exit_initialization_mode: std::mem::transmute::<*mut c_void, ComponentFn>(symbol(
                    "fmi2ExitInitializationMode",
                )?),
                terminate: std::mem::transmute::<*mut c_void, ComponentFn>(symbol("fmi2Terminate")?),
                get_real: std::mem::transmute::<*mut c_void, GetRealFn>(symbol("fmi2GetReal")?),
                get_integer: std::mem::transmute::<*mut c_void, GetIntegerFn>(symbol("fmi2GetInteger")?),
                set_real: std::mem::transmute::<*mut c_void, SetRealFn>(symbol("fmi2SetReal")?),
                set_real_input_derivatives: std::mem::transmute::<*mut c_void, SetDerivativesFn>(symbol(
                    "fmi2SetRealInputDerivatives",
                )?),
                get_real_output_derivatives: std::mem::transmute::<*mut c_void, GetDerivativesFn>(symbol(
                    "fmi2GetRealOutputDerivatives",
                )?),
                set_integer: std::mem::transmute::<*mut c_void, SetIntegerFn>(symbol("fmi2SetInteger")?),
                set_boolean: std::mem::transmute::<*mut c_void, SetBooleanFn>(symbol("fmi2SetBoolean")?),
                set_string: std::mem::transmute::<*mut c_void, SetStringFn>(symbol("fmi2SetString")?),
                do_step: std::mem::transmute::<*mut c_void, DoStepFn>(symbol("fmi2DoStep")?),
            }
        };
        Ok(LoadedFmu { description, unzipped, library, functions })
    }

    /// A new co-simulation instance, in state Instantiated.
    pub fn instantiate(&self, name: &str) -> Result<Slave<'_>, String> {
        let name_c = CString::new(name).map_err(|e| e.to_string())?;
        let guid = CString::new(self.description.guid.as_str()).map_err(|e| e.to_string())?;
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(print_log_message()),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        // fmuResourceLocation (FMI 2.0 section 2.1.5): a file URI of the unzipped resources folder.
        let resources = CString::new(file_uri(&self.unzipped.join("resources"))).map_err(|e| e.to_string())?;
        // SAFETY: a valid call of fmi2Instantiate; callbacks outlive the instance (kept in Slave).
        let component = unsafe {
            (self.functions.instantiate)(
                name_c.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if component.is_null() {
            return Err(format!("{}: fmi2Instantiate failed", self.description.model_identifier));
        }
        Ok(Slave { fmu: self, component, _callbacks: callbacks, name: name.to_string() })
    }
}

/// The FMUs one thread has loaded: each unzipped and dlopen-ed at its first use and kept for the
/// thread's later runs, one instance at a time (an FMU is never shared between threads, so no
/// importer assumption about thread safety is made).
#[derive(Default)]
pub struct FmuCache {
    loaded: HashMap<PathBuf, Rc<LoadedFmu>>,
}

impl FmuCache {
    /// The FMU at `path`, loaded now or at an earlier call.
    pub fn get(&mut self, path: &Path) -> Result<Rc<LoadedFmu>, String> {
        if let Some(fmu) = self.loaded.get(path) {
            return Ok(Rc::clone(fmu));
        }
        let fmu = Rc::new(LoadedFmu::load(path)?);
        self.loaded.insert(path.to_path_buf(), Rc::clone(&fmu));
        Ok(fmu)
    }
}

/// `file://` and the absolute path, every byte but the unreserved ones and '/' percent-encoded
/// (RFC 3986 section 2).
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for byte in path.to_string_lossy().bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~/".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

impl Drop for LoadedFmu {
    fn drop(&mut self) {
        // SAFETY: every Slave borrows self, so none is alive any more.
        unsafe { libc::dlclose(self.library) };
        let _ = std::fs::remove_dir_all(&self.unzipped);
    }
}

extern "C" fn log_to_stderr(
    _env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let text = |p: fmi2String| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    eprintln!("[{}] status {status} {}: {}", text(name), text(category), text(message));
}

/// The logger callback. The standard's type is variadic, which stable Rust cannot define; our
/// FMUs never pass extra arguments (messages carry no format directives), so a non-variadic
/// function is called correctly, as with every ctypes-based importer.
fn print_log_message(
) -> unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...) {
    // SAFETY: see above; identical C calling convention for the fixed arguments.
    unsafe {
        std::mem::transmute::<
            extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String),
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(log_to_stderr)
    }
}

/// The derivative order of every entry of a derivative call (first order), for up to this many
/// connected variables at once.
static FIRST_ORDER: [fmi2Integer; 64] = [1; 64];

/// The number of entries of a derivative call: one value per reference, at most 64.
fn derivative_count(references: usize, values: usize) -> Result<usize, String> {
    if references != values || references > FIRST_ORDER.len() {
        return Err(format!(
            "{references} references and {values} derivatives (at most {} per call)",
            FIRST_ORDER.len()
        ));
    }
    Ok(references)
}

/// One instance of a loaded FMU.
pub struct Slave<'a> {
    fmu: &'a LoadedFmu,
    component: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
    name: String,
}

impl Slave<'_> {
    fn check(&self, what: &str, status: fmi2Status) -> Result<(), String> {
        if status == fmi2OK {
            Ok(())
        } else {
            Err(format!("{} ({}): {what} returned status {status}", self.name, self.fmu.description.model_identifier))
        }
    }

    pub fn description(&self) -> &ModelDescription {
        &self.fmu.description
    }

    /// setupExperiment + set the given parameters + enter/exit initialization.
    pub fn initialize(&mut self, start_time: f64, parameters: &[(&str, f64)]) -> Result<(), String> {
        let f = &self.fmu.functions;
        // SAFETY: calls on our live component.
        unsafe {
            self.check("fmi2SetupExperiment", (f.setup_experiment)(self.component, 0, 0.0, start_time, 0, 0.0))?;
            for (name, value) in parameters {
                self.set_parameter(name, *value)?;
            }
            self.check("fmi2EnterInitializationMode", (f.enter_initialization_mode)(self.component))?;
            self.check("fmi2ExitInitializationMode", (f.exit_initialization_mode)(self.component))
        }
    }

    /// Sets the variable `name` by its type: fmi2SetReal for a Real, fmi2SetInteger for an Integer
    /// (`value` must be a whole number in range), fmi2SetBoolean for a Boolean (true for any value
    /// but 0); a String variable is refused.
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let description = &self.fmu.description;
        let variable = description
            .all
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| format!("{} has no variable '{name}'", description.model_identifier))?;
        let reference = variable.value_reference;
        match variable.var_type {
            VariableType::Real => self.set(&[reference], &[value]),
            VariableType::Integer => {
                #[allow(clippy::cast_possible_truncation)] // checked: whole and within the i32 range
                let whole = (value.fract() == 0.0 && value.abs() <= f64::from(fmi2Integer::MAX))
                    .then_some(value as fmi2Integer);
                let integer = whole.ok_or_else(|| {
                    format!("{}.{name} is an Integer: {value} is not a whole number", description.model_identifier)
                })?;
                // SAFETY: one reference, one value.
                let status = unsafe { (self.fmu.functions.set_integer)(self.component, &reference, 1, &integer) };
                self.check("fmi2SetInteger", status)
            }
            VariableType::Boolean => {
                // SAFETY: one reference, one value.
                let status = unsafe {
                    (self.fmu.functions.set_boolean)(self.component, &reference, 1, &fmi2Boolean::from(value != 0.0))
                };
                self.check("fmi2SetBoolean", status)
            }
            VariableType::Other => Err(format!(
                "{}.{name} is not a Real, an Integer or a Boolean: this master sets only those",
                description.model_identifier
            )),
        }
    }

    /// Sets a String parameter (before initialization ends).
    pub fn set_string(&mut self, name: &str, value: &str) -> Result<(), String> {
        let reference = self.fmu.description.reference(name)?;
        let text = CString::new(value).map_err(|_| format!("{name}: the text contains a NUL byte"))?;
        let pointer = text.as_ptr();
        // SAFETY: one reference, one NUL-terminated string that outlives the call.
        let status = unsafe { (self.fmu.functions.set_string)(self.component, &reference, 1, &pointer) };
        self.check(&format!("setting {name}"), status)
    }

    pub fn references(&self, names: &[&str]) -> Result<Vec<fmi2ValueReference>, String> {
        names.iter().map(|n| self.fmu.description.reference(n)).collect()
    }

    pub fn set(&mut self, references: &[fmi2ValueReference], values: &[f64]) -> Result<(), String> {
        let n = references.len().min(values.len());
        // SAFETY: both arrays hold n elements.
        let status = unsafe { (self.fmu.functions.set_real)(self.component, references.as_ptr(), n, values.as_ptr()) };
        self.check("fmi2SetReal", status)
    }

    pub fn get(&mut self, references: &[fmi2ValueReference], values: &mut [f64]) -> Result<(), String> {
        let n = references.len().min(values.len());
        // SAFETY: both arrays hold n elements.
        let status =
            unsafe { (self.fmu.functions.get_real)(self.component, references.as_ptr(), n, values.as_mut_ptr()) };
        self.check("fmi2GetReal", status)
    }

    /// fmi2SetRealInputDerivatives of order 1: the inputs' first time derivatives over the coming
    /// step (the FMU must declare canInterpolateInputs).
    pub fn set_input_derivatives(&mut self, references: &[fmi2ValueReference], rates: &[f64]) -> Result<(), String> {
        let n = derivative_count(references.len(), rates.len())?;
        // SAFETY: the three arrays hold at least n elements.
        let status = unsafe {
            (self.fmu.functions.set_real_input_derivatives)(
                self.component,
                references.as_ptr(),
                n,
                FIRST_ORDER.as_ptr(),
                rates.as_ptr(),
            )
        };
        self.check("fmi2SetRealInputDerivatives", status)
    }

    /// fmi2GetRealOutputDerivatives of order 1 (the FMU must declare maxOutputDerivativeOrder >= 1).
    pub fn get_output_derivatives(
        &mut self,
        references: &[fmi2ValueReference],
        rates: &mut [f64],
    ) -> Result<(), String> {
        let n = derivative_count(references.len(), rates.len())?;
        // SAFETY: the three arrays hold at least n elements.
        let status = unsafe {
            (self.fmu.functions.get_real_output_derivatives)(
                self.component,
                references.as_ptr(),
                n,
                FIRST_ORDER.as_ptr(),
                rates.as_mut_ptr(),
            )
        };
        self.check("fmi2GetRealOutputDerivatives", status)
    }

    pub fn get_integer(&mut self, references: &[fmi2ValueReference], values: &mut [fmi2Integer]) -> Result<(), String> {
        let n = references.len().min(values.len());
        // SAFETY: both arrays hold n elements.
        let status =
            unsafe { (self.fmu.functions.get_integer)(self.component, references.as_ptr(), n, values.as_mut_ptr()) };
        self.check("fmi2GetInteger", status)
    }

    /// Every calculated parameter of type Real or Integer (the design's gains, order, closed-loop
    /// analysis), by name, in declaration order. Call after initialization.
    pub fn calculated_parameters(&mut self) -> Result<Vec<(String, f64)>, String> {
        let variables: Vec<Variable> =
            self.fmu.description.all.iter().filter(|v| v.causality == "calculatedParameter").cloned().collect();
        let mut out = Vec::new();
        for v in variables {
            match v.var_type {
                VariableType::Real => {
                    let mut value = [0.0];
                    self.get(&[v.value_reference], &mut value)?;
                    out.push((v.name, value[0]));
                }
                VariableType::Integer => {
                    let mut value = [0];
                    self.get_integer(&[v.value_reference], &mut value)?;
                    out.push((v.name, value[0] as f64));
                }
                _ => {}
            }
        }
        Ok(out)
    }

    pub fn do_step(&mut self, time: f64, step: f64) -> Result<(), String> {
        // SAFETY: a call on our live component.
        let status = unsafe { (self.fmu.functions.do_step)(self.component, time, step, 1) };
        self.check("fmi2DoStep", status)
    }

    pub fn terminate(&mut self) -> Result<(), String> {
        // SAFETY: a call on our live component.
        let status = unsafe { (self.fmu.functions.terminate)(self.component) };
        self.check("fmi2Terminate", status)
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is ours and freed exactly once.
        unsafe { (self.fmu.functions.free_instance)(self.component) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description(co_simulation: &str, structure: &str) -> Result<ModelDescription, String> {
        ModelDescription::parse(&format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{g}}">
  <CoSimulation modelIdentifier="M" {co_simulation}/>
  <DefaultExperiment stepSize="0.002"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  {structure}
</fmiModelDescription>"#
        ))
    }

    #[test]
    fn interpolation_capabilities_and_state_count_are_read_from_the_model_description() {
        let structure = r#"<ModelStructure><Outputs><Unknown index="2" dependencies=""/></Outputs>
            <Derivatives><Unknown index="3"/><Unknown index="4"/><Unknown index="5"/></Derivatives></ModelStructure>"#;
        let d = description(r#"canInterpolateInputs="true" maxOutputDerivativeOrder="1""#, structure).unwrap();
        assert!(d.can_interpolate_inputs);
        assert_eq!(d.max_output_derivative_order, 1);
        assert_eq!(d.continuous_states, 3);
        assert_eq!(d.default_step, Some(0.002));
        let d = description(r#"canInterpolateInputs="0" maxOutputDerivativeOrder="2""#, "").unwrap();
        assert!(!d.can_interpolate_inputs);
        assert_eq!(d.max_output_derivative_order, 2);
        assert_eq!(d.continuous_states, 0);
    }

    #[test]
    fn absent_capabilities_mean_none() {
        let d = description("", "<ModelStructure/>").unwrap();
        assert!(!d.can_interpolate_inputs);
        assert_eq!(d.max_output_derivative_order, 0);
        assert_eq!(d.continuous_states, 0);
    }

    #[test]
    fn malformed_capabilities_are_refused_with_the_attribute_named() {
        let e = description(r#"canInterpolateInputs="yes""#, "").unwrap_err();
        assert!(e.contains("canInterpolateInputs") && e.contains("yes"), "{e}");
        let e = description(r#"maxOutputDerivativeOrder="-1""#, "").unwrap_err();
        assert!(e.contains("maxOutputDerivativeOrder"), "{e}");
    }
}
