//! One FMU instance: the FMI 2.0 co-simulation state machine, the checks on every value the
//! importer sets, and logging through the importer's callback. Knows nothing about suspensions:
//! it drives any `Model` through the trait.

use super::state::{self, Snapshot};
use super::types::*;
use super::variables::{Causality, ModelInfo, Value, Values, VarType, Variability, VariableInfo};
use crate::interface::LOG_CATEGORIES;
use crate::lti::all_finite;
use crate::model::{Model, ModelEntry};
use std::ffi::{CStr, CString};
use std::path::PathBuf;

/// States of the co-simulation state machine (FMI 2.0, section 4.2.4), as bits of a mask. Its
/// `Fatal` state is never entered: fmi2Fatal says that the computations of every instance are
/// corrupted, and instances share no mutable data; a caught panic puts its own instance in `Error`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LifeState {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    StepCanceled = 16,
    Terminated = 32,
    Error = 64,
    /// Model Exchange only.
    EventMode = 256,
    ContinuousTimeMode = 512,
}

/// What the importer asked fmi2Instantiate for; a bit of the masks of [`allowed`], beside the
/// life states' bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Kind {
    CoSimulation = 1 << 30,
    ModelExchange = 1 << 31,
}

impl Kind {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Kind::CoSimulation => "Co-Simulation",
            Kind::ModelExchange => "Model Exchange",
        }
    }

    /// The life states an instance of this kind passes through.
    #[must_use]
    pub fn lives_in(self, life: LifeState) -> bool {
        let only = match self {
            Kind::CoSimulation => allowed::CS_ONLY_STATES,
            Kind::ModelExchange => allowed::ME_ONLY_STATES,
        };
        let other = (allowed::CS_ONLY_STATES | allowed::ME_ONLY_STATES) & !only;
        life as u32 & other == 0
    }
}

impl LifeState {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            LifeState::Instantiated => "Instantiated",
            LifeState::InitializationMode => "InitializationMode",
            LifeState::StepComplete => "StepComplete",
            LifeState::StepFailed => "StepFailed",
            LifeState::StepCanceled => "StepCanceled",
            LifeState::Terminated => "Terminated",
            LifeState::Error => "Error",
            LifeState::EventMode => "EventMode",
            LifeState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    #[must_use]
    pub fn from_code(code: u32) -> Option<LifeState> {
        [
            LifeState::Instantiated,
            LifeState::InitializationMode,
            LifeState::StepComplete,
            LifeState::StepFailed,
            LifeState::StepCanceled,
            LifeState::Terminated,
            LifeState::Error,
            LifeState::EventMode,
            LifeState::ContinuousTimeMode,
        ]
        .into_iter()
        .find(|s| *s as u32 == code)
    }
}

/// Masks of the states in which each group of calls is allowed (FMI 2.0 state machines of
/// co-simulation, section 4.2.4, and Model Exchange, section 3.2.3), with the bit of each
/// [`Kind`](super::Kind) whose instances offer the call (the functions of section 3.2 are Model
/// Exchange's only, those of section 4.2 Co-Simulation's only).
pub mod allowed {
    use super::Kind;
    #[allow(clippy::enum_glob_use, reason = "the masks list the standard's states by name")]
    use super::LifeState::*;
    const CS: u32 = Kind::CoSimulation as u32;
    const ME: u32 = Kind::ModelExchange as u32;
    /// The states of each kind's state machine alone.
    pub const CS_ONLY_STATES: u32 = StepComplete as u32 | StepFailed as u32 | StepCanceled as u32;
    pub const ME_ONLY_STATES: u32 = EventMode as u32 | ContinuousTimeMode as u32;
    /// Both kinds.
    const fn m(states: &[super::LifeState]) -> u32 {
        let mut mask = CS | ME;
        let mut i = 0;
        while i < states.len() {
            mask |= states[i] as u32;
            i += 1;
        }
        mask
    }
    /// Co-Simulation only.
    const fn cs(states: &[super::LifeState]) -> u32 {
        m(states) & !ME
    }
    /// Model Exchange only.
    const fn me(states: &[super::LifeState]) -> u32 {
        m(states) & !CS
    }
    pub const SET_DEBUG_LOGGING: u32 = m(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const SETUP_EXPERIMENT: u32 = m(&[Instantiated]);
    pub const ENTER_INITIALIZATION: u32 = m(&[Instantiated]);
    pub const EXIT_INITIALIZATION: u32 = m(&[InitializationMode]);
    pub const TERMINATE: u32 = m(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const RESET: u32 = SET_DEBUG_LOGGING;
    pub const GET: u32 = m(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const SET: u32 = m(&[Instantiated, InitializationMode, StepComplete, EventMode, ContinuousTimeMode]);
    pub const FMU_STATE: u32 = SET_DEBUG_LOGGING;
    pub const DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_INPUT_DERIVATIVES: u32 = cs(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: u32 = cs(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const DO_STEP: u32 = cs(&[StepComplete]);
    pub const CANCEL_STEP: u32 = cs(&[]);
    pub const STATUS: u32 = cs(&[StepComplete, StepFailed, StepCanceled, Terminated]);
    // Model Exchange
    pub const ENTER_EVENT_MODE: u32 = me(&[EventMode, ContinuousTimeMode]);
    pub const NEW_DISCRETE_STATES: u32 = me(&[EventMode]);
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = me(&[EventMode]);
    pub const COMPLETED_INTEGRATOR_STEP: u32 = me(&[ContinuousTimeMode]);
    pub const SET_TIME: u32 = me(&[EventMode, ContinuousTimeMode]);
    pub const SET_CONTINUOUS_STATES: u32 = me(&[ContinuousTimeMode]);
    pub const GET_DERIVATIVES: u32 = me(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    pub const GET_CONTINUOUS_STATES: u32 = GET_DERIVATIVES;
    pub const GET_NOMINALS: u32 = me(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]);
}

/// The addresses of the live instances: a component pointer is used only if it is one of them,
/// so that a freed, foreign or stray pointer is refused without being read.
///
/// An open-addressing hash table of atomics with linear probing and tombstones (Knuth, TAOCP
/// vol. 3, 6.4, algorithm L): a look-up reads a few slots without a lock (the communication
/// step's cost); fmi2Instantiate and fmi2FreeInstance change it under a lock. Entries never move,
/// so a look-up that runs beside a change on another thread sees its own instance.
mod registry {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;

    /// The most instances alive at once (a power of two).
    pub const CAPACITY: usize = 4096;
    const EMPTY: usize = 0;
    /// A freed slot: a look-up probes past it, an insertion reuses it. No instance is at address 1.
    const FREED: usize = 1;
    static SLOTS: [AtomicUsize; CAPACITY] = [const { AtomicUsize::new(EMPTY) }; CAPACITY];
    static WRITER: Mutex<()> = Mutex::new(());
    /// The number of registered instances.
    static LIVE: AtomicUsize = AtomicUsize::new(0);

    /// How many instances are registered.
    pub fn live() -> usize {
        LIVE.load(Ordering::Acquire)
    }

    /// The first slot to probe for `address` (Fibonacci hashing of the address without its
    /// alignment bits).
    #[inline]
    fn home(address: usize) -> usize {
        ((address as u64 >> 4).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - CAPACITY.trailing_zeros())) as usize
    }

    /// The slot holding `address`, if it is registered.
    #[inline]
    fn find(address: usize) -> Option<usize> {
        let mut slot = home(address);
        for _ in 0..CAPACITY {
            match SLOTS[slot].load(Ordering::Acquire) {
                EMPTY => return None,
                found if found == address => return Some(slot),
                _ => slot = (slot + 1) % CAPACITY,
            }
        }
        None
    }

    #[inline]
    pub fn contains(address: usize) -> bool {
        address > FREED && find(address).is_some()
    }

    /// Registers a new instance; false if `CAPACITY` instances are alive.
    pub fn insert(address: usize) -> bool {
        let _writer = WRITER.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if address <= FREED || find(address).is_some() {
            return false;
        }
        let mut slot = home(address);
        for _ in 0..CAPACITY {
            if matches!(SLOTS[slot].load(Ordering::Relaxed), EMPTY | FREED) {
                SLOTS[slot].store(address, Ordering::Release);
                LIVE.fetch_add(1, Ordering::AcqRel);
                return true;
            }
            slot = (slot + 1) % CAPACITY;
        }
        false
    }

    /// Unregisters an instance; false if it was not registered.
    pub fn remove(address: usize) -> bool {
        let _writer = WRITER.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        match (address > FREED).then(|| find(address)).flatten() {
            Some(slot) => {
                SLOTS[slot].store(FREED, Ordering::Release);
                LIVE.fetch_sub(1, Ordering::AcqRel);
                true
            }
            None => false,
        }
    }
}

pub use registry::CAPACITY as MAX_INSTANCES;

/// Models just built by `Model::initialize` (a controller's is its synthesis, 0.3 s for
/// CentralizedHinf), keyed by everything initialize reads ("builds the model from its
/// parameters"): the FMU, its resources folder and the value of every parameter (bit for bit);
/// with the calculated parameters it wrote. An instance whose parameters equal those of a model
/// built before, in any instance of the process (a restored FMU state, a reset, the next run of
/// a sweep), takes a clone of that model and those values instead of building it again: the
/// clone is the model initialize gives, so the run is bit for bit the same. They are kept while an
/// instance lives: freeing the last one frees them, so that unloading the library leaves no
/// memory behind.
mod built {
    use super::{Causality, Model, Value, Values};
    use std::cell::Cell;
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    /// Models kept (the last ones built; a controller's is a few kilobytes).
    const CAPACITY: usize = 8;

    struct Entry {
        guid: &'static str,
        resources: Option<PathBuf>,
        /// The value of every parameter, in value-reference order.
        key: Vec<Value>,
        model: Box<dyn Model>,
        /// (value reference, value) of every calculated parameter.
        computed: Vec<(usize, Value)>,
    }

    static MODELS: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

    thread_local! {
        /// `Model::initialize` runs on this thread (read by the tests; a Cell has no destructor,
        /// so nothing is left registered when the library is unloaded).
        static BUILDS: Cell<u64> = const { Cell::new(0) };
    }

    /// Forgets every model kept.
    pub fn clear() {
        let models = std::mem::take(&mut *MODELS.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
        drop(models);
    }

    /// How many models `Model::initialize` built on the calling thread so far.
    pub fn builds() -> u64 {
        BUILDS.with(Cell::get)
    }

    /// Equal bit for bit (a Real compared by its bits: -0 is not 0, NaN is itself).
    fn same(a: &Value, b: &Value) -> bool {
        match (a, b) {
            (Value::Real(x), Value::Real(y)) => x.to_bits() == y.to_bits(),
            _ => a == b,
        }
    }

    fn key(causalities: impl Iterator<Item = Causality>, values: &Values) -> Vec<Value> {
        causalities.zip(values.slots()).filter(|(c, _)| *c == Causality::Parameter).map(|(_, v)| v).collect()
    }

    /// The model built for `values` (a clone of the one kept, or `build` run and its result
    /// kept), with `values` given the computed values of that build.
    pub fn model_for(
        guid: &'static str,
        resources: Option<&Path>,
        causalities: &[Causality],
        values: &mut Values,
        build: impl FnOnce(&mut Values) -> Result<Box<dyn Model>, String>,
    ) -> Result<Box<dyn Model>, String> {
        let key = key(causalities.iter().copied(), values);
        let models = MODELS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let found = models.iter().position(|e| {
            e.guid == guid
                && e.resources.as_deref() == resources
                && e.key.len() == key.len()
                && e.key.iter().zip(&key).all(|(a, b)| same(a, b))
        });
        if let Some(index) = found {
            let entry = &models[index];
            for (vr, value) in &entry.computed {
                values.set(*vr, value.clone());
            }
            return Ok(entry.model.clone_box());
        }
        drop(models);
        BUILDS.with(|b| b.set(b.get() + 1));
        let model = build(values)?;
        let computed = causalities
            .iter()
            .zip(values.slots())
            .enumerate()
            .filter(|(_, (c, _))| **c == Causality::CalculatedParameter)
            .map(|(vr, (_, v))| (vr, v))
            .collect();
        let entry =
            Entry { guid, resources: resources.map(Path::to_path_buf), key, model: model.clone_box(), computed };
        let mut models = MODELS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if models.len() >= CAPACITY {
            models.remove(0);
        }
        models.push(entry);
        Ok(model)
    }
}

pub use built::builds as model_builds;

/// The importer's logger, with the instance name it logs under.
struct Logger {
    callbacks: fmi2CallbackFunctions,
    instance_name: CString,
    /// Debug logging switched on (fmi2Instantiate's loggingOn, fmi2SetDebugLogging).
    logging_on: bool,
    /// Per log category of the modelDescription: enabled for debug messages.
    categories_on: Vec<bool>,
}

impl Logger {
    fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let Some(logger) = self.callbacks.logger else { return };
        // The logger is printf-like: a '%' would be read as a format directive.
        let text = message.replace('%', " percent").replace('\0', " ");
        let (Ok(message), Ok(category)) = (CString::new(text), CString::new(category)) else { return };
        // SAFETY: the importer gave us this function pointer for exactly this call.
        unsafe {
            logger(
                self.callbacks.componentEnvironment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

pub struct Instance {
    kind: Kind,
    entry: &'static ModelEntry,
    model: Box<dyn Model>,
    values: Values,
    life: LifeState,
    time: f64,
    stop_time: Option<f64>,
    /// The model has been built (`Model::initialize`) from the current parameters.
    model_ready: bool,
    /// Inputs, parameters or time changed since the outputs were last computed.
    outputs_dirty: bool,
    /// The state and derivative variables hold the values of the current outputs.
    state_values_fresh: bool,
    logger: Logger,
    logging_on_at_instantiation: bool,
    /// Strings handed out by fmi2GetString stay valid until the next call.
    string_buffer: Vec<CString>,
    /// FMU state snapshots owned by this instance (addresses of live `Box<Snapshot>`).
    snapshots: Vec<usize>,
    /// Room for the derivatives when the state variables are read (no allocation per read).
    scratch: Vec<f64>,
    /// The FMU's unpacked resources folder (fmuResourceLocation), handed to every new model.
    resources: Option<PathBuf>,
    /// Per value reference, how a Real is read and set on a communication step (see
    /// [`RealAccess`]): one byte to look at instead of the variable's row.
    real_access: Vec<RealAccess>,
    /// Model Exchange: the nominals of the continuous states as of the last event (FMI's default
    /// 1 before the first), against which fmi2NewDiscreteStates reports a change.
    nominals_in_force: Vec<f64>,
}

/// What fmi2GetReal and fmi2SetReal need to know of a variable at a glance; anything but the
/// common cases goes through the full checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
enum RealAccess {
    /// Not a Real: refused by both.
    NotReal,
    /// A Real computed when read (a local state or a derivative).
    ComputedOnRead,
    /// A Real read from the value store; set only after the full checks.
    Plain,
    /// A continuous Real input without bounds: settable in the running states with a finite
    /// value (its only check), read from the value store.
    FreeInput,
}

impl RealAccess {
    fn table(info: &ModelInfo) -> Vec<RealAccess> {
        (0..info.variables.len())
            .map(|vr| {
                let v = &info.variables[vr];
                if v.var_type != VarType::Real {
                    RealAccess::NotReal
                } else if info.computed_on_read.get(vr).copied().unwrap_or(false) {
                    RealAccess::ComputedOnRead
                } else if v.causality == Causality::Input
                    && v.variability == Variability::Continuous
                    && v.min == f64::NEG_INFINITY
                    && v.max == f64::INFINITY
                {
                    RealAccess::FreeInput
                } else {
                    RealAccess::Plain
                }
            })
            .collect()
    }
}

/// What fmi2NewDiscreteStates reports (fmi2EventInfo).
pub struct DiscreteStates {
    pub states_changed: bool,
    pub nominals_changed: bool,
    pub next_time_event: Option<f64>,
}

impl Instance {
    #[must_use]
    pub fn new(
        entry: &'static ModelEntry,
        kind: Kind,
        instance_name: CString,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
        resources: Option<PathBuf>,
    ) -> Instance {
        let categories_on = vec![logging_on; LOG_CATEGORIES.len()];
        Instance {
            kind,
            entry,
            model: new_model(entry, resources.as_deref()),
            values: Values::new(entry.info.variables),
            life: LifeState::Instantiated,
            time: 0.0,
            stop_time: None,
            model_ready: false,
            outputs_dirty: true,
            state_values_fresh: false,
            logger: Logger { callbacks, instance_name, logging_on, categories_on },
            logging_on_at_instantiation: logging_on,
            string_buffer: Vec::new(),
            snapshots: Vec::new(),
            scratch: Vec::new(),
            resources,
            real_access: RealAccess::table(entry.info),
            nominals_in_force: vec![1.0; entry.info.states.len()],
        }
    }

    /// Moves the instance to the heap and registers it: the component handed to the importer,
    /// or None if [`MAX_INSTANCES`] are alive.
    #[must_use]
    pub fn register(self) -> Option<fmi2Component> {
        let pointer = Box::into_raw(Box::new(self));
        if registry::insert(pointer as usize) {
            Some(pointer as fmi2Component)
        } else {
            // SAFETY: just made by Box::into_raw and never handed out.
            drop(unsafe { Box::from_raw(pointer) });
            None
        }
    }

    /// The instance behind a component pointer, if it is a live one of ours (the pointer is not
    /// read otherwise).
    ///
    /// # Safety
    /// No other reference to the instance may be alive (FMI 2.0 forbids concurrent calls on one
    /// instance).
    #[inline]
    pub unsafe fn from_component<'a>(component: fmi2Component) -> Option<&'a mut Instance> {
        if registry::contains(component as usize) {
            component.cast::<Instance>().as_mut()
        } else {
            None
        }
    }

    /// Unregisters and drops the instance behind `component` if it is a live one of ours: a
    /// second free of the same pointer is ignored.
    ///
    /// # Safety
    /// As [`Instance::from_component`].
    pub unsafe fn free(component: fmi2Component) {
        if registry::remove(component as usize) {
            let mut instance = Box::from_raw(component.cast::<Instance>());
            instance.retire();
            drop(instance);
            if registry::live() == 0 {
                built::clear();
            }
        }
    }

    /// Frees the FMU states the instance still owns.
    fn retire(&mut self) {
        for address in self.snapshots.drain(..) {
            // SAFETY: every address in the list came from Box::into_raw and was not freed.
            drop(unsafe { Box::from_raw(address as *mut Snapshot) });
        }
    }

    #[must_use]
    pub fn info(&self) -> &'static ModelInfo {
        self.entry.info
    }

    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    // ----- logging -----

    pub fn log_error(&self, function: &str, message: &str) {
        self.logger.log(fmi2Error, "logStatusError", &format!("{function}: {message}"));
    }

    /// A debug message in `category`, if debug logging is on for it.
    /// `message` is only built when the category is switched on: a step pays nothing for it.
    pub fn log_debug(&self, category: &str, message: impl FnOnce() -> String) {
        if !self.logger.logging_on {
            return;
        }
        let enabled = LOG_CATEGORIES
            .iter()
            .zip(&self.logger.categories_on)
            .any(|((name, _), on)| *on && (*name == category || *name == "logAll"));
        if enabled {
            self.logger.log(fmi2OK, category, &message());
        }
    }

    /// Checks that a call of the group `mask` is allowed now.
    #[inline]
    pub fn check_state(&self, function: &str, mask: u32) -> Result<(), String> {
        let bits = self.life as u32 | self.kind as u32;
        if mask & bits == bits {
            Ok(())
        } else {
            Err(self.state_refusal(function, mask))
        }
    }

    #[cold]
    #[inline(never)]
    fn state_refusal(&self, function: &str, mask: u32) -> String {
        if mask & self.kind as u32 == 0 {
            let other = match self.kind {
                Kind::CoSimulation => Kind::ModelExchange,
                Kind::ModelExchange => Kind::CoSimulation,
            };
            return format!(
                "{function} is a {} function: this instance was instantiated for {}",
                other.name(),
                self.kind.name()
            );
        }
        format!("{function} is not allowed in state {}", self.life.name())
    }

    /// After a panic inside a call: the instance can only be read, reset or freed.
    pub fn enter_error_state(&mut self) {
        self.life = LifeState::Error;
    }

    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[String]) -> Result<(), String> {
        let mut indices = Vec::new();
        for category in categories {
            if let Some(i) = LOG_CATEGORIES.iter().position(|(k, _)| k == category) {
                indices.push(i);
            } else {
                let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(k, _)| *k).collect();
                return Err(format!("unknown log category '{category}' (known: {})", known.join(", ")));
            }
        }
        if indices.is_empty() {
            self.logger.categories_on.iter_mut().for_each(|c| *c = logging_on);
        } else {
            for i in indices {
                self.logger.categories_on[i] = logging_on;
            }
        }
        self.logger.logging_on = self.logger.categories_on.iter().any(|c| *c);
        Ok(())
    }

    // ----- lifecycle -----

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if !stop.is_finite() || stop < start_time {
                return Err(format!("stopTime = {stop} must be finite and not before startTime = {start_time}"));
            }
        }
        self.time = start_time;
        self.stop_time = stop_time;
        self.outputs_dirty = true;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), String> {
        self.life = LifeState::InitializationMode;
        self.log_debug("logEvents", || "entered initialization mode".into());
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), String> {
        self.build_model()?;
        self.refresh_outputs();
        self.life = match self.kind {
            Kind::CoSimulation => LifeState::StepComplete,
            Kind::ModelExchange => LifeState::EventMode,
        };
        self.log_debug("logEvents", || format!("initialized at t = {}", self.time));
        Ok(())
    }

    pub fn terminate(&mut self) -> Result<(), String> {
        self.life = LifeState::Terminated;
        self.log_debug("logEvents", || format!("terminated at t = {}", self.time));
        Ok(())
    }

    /// Back to the state right after fmi2Instantiate (snapshots stay valid).
    pub fn reset(&mut self) -> Result<(), String> {
        self.model = new_model(self.entry, self.resources.as_deref());
        self.values = Values::new(self.entry.info.variables);
        self.life = LifeState::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        self.model_ready = false;
        self.outputs_dirty = true;
        self.nominals_in_force.fill(1.0);
        let on = self.logging_on_at_instantiation;
        self.logger.logging_on = on;
        self.logger.categories_on.iter_mut().for_each(|c| *c = on);
        self.log_debug("logEvents", || "reset".into());
        Ok(())
    }

    fn build_model(&mut self) -> Result<(), String> {
        if !self.model_ready {
            self.model = build(self.entry, self.resources.as_deref(), &mut self.values)
                .map_err(|e| format!("the parameters are refused: {e}"))?;
            // A continuous-time FMU's modelDescription declares its states (Model Exchange's x,
            // state variables of both kinds): a model with another number cannot be served.
            let (built, declared) = (self.model.states().len(), self.info().states.len());
            if self.info().model_exchange && built != declared {
                return Err(format!(
                    "the parameters are refused: they give a model of {built} continuous states, the \
                     modelDescription declares {declared}"
                ));
            }
            self.model_ready = true;
            self.outputs_dirty = true;
        }
        Ok(())
    }

    fn refresh_outputs(&mut self) {
        if self.outputs_dirty && self.model_ready {
            self.model.update_outputs(self.time, &mut self.values);
            self.outputs_dirty = false;
            self.state_values_fresh = false;
        }
    }

    /// The values of the state and derivative variables (Model Exchange's `x`, `der(x)`), computed
    /// only when one of them is read: a co-simulation step does not pay for them.
    fn refresh_state_values(&mut self) {
        self.refresh_outputs();
        let info = self.entry.info;
        if self.state_values_fresh || !self.model_ready || info.derivatives.is_empty() {
            return;
        }
        self.scratch.resize(info.states.len(), 0.0);
        self.model.derivatives(self.time, self.model.states(), &self.values, &mut self.scratch);
        let states = self.model.states();
        for (((state_vr, derivative_vr), x), dx) in
            info.states.iter().zip(info.derivatives).zip(states).zip(&self.scratch)
        {
            self.values.set_real(*state_vr, *x);
            self.values.set_real(*derivative_vr, *dx);
        }
        self.state_values_fresh = true;
    }

    // ----- values -----

    #[inline]
    fn variable(&self, vr: fmi2ValueReference, expected: VarType) -> Result<&'static VariableInfo, String> {
        let variables = self.entry.info.variables;
        let info = variables.get(vr as usize).ok_or_else(|| {
            format!("unknown value reference {vr} ({} has {} variables)", self.info().model_identifier, variables.len())
        })?;
        if info.var_type != expected {
            return Err(format!(
                "value reference {vr} ({}) is of type {:?}, not of type {expected:?}",
                info.name, info.var_type
            ));
        }
        Ok(info)
    }

    /// Reads values of one type; outputs are brought up to date with the current inputs first.
    pub fn get<T>(
        &mut self,
        vrs: &[fmi2ValueReference],
        out: &mut [T],
        expected: VarType,
        read: impl Fn(&Values, usize) -> T,
    ) -> Result<(), String> {
        let info = self.entry.info;
        let mut wants_state_values = false;
        for vr in vrs {
            let index = *vr as usize;
            match (info.variables.get(index), info.computed_on_read.get(index)) {
                (Some(v), Some(computed)) if v.var_type == expected => wants_state_values |= *computed,
                _ => return self.variable(*vr, expected).map(|_| ()),
            }
        }
        self.build_model()?;
        if wants_state_values {
            self.refresh_state_values();
        } else {
            self.refresh_outputs();
        }
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = read(&self.values, *vr as usize);
        }
        Ok(())
    }

    /// Why the variable may not be set now, if it may not.
    #[inline]
    fn settable(&self, info: &VariableInfo) -> Result<(), String> {
        // The communication step's case first: a continuous input, outside Terminated and Error.
        let running =
            matches!(self.life, LifeState::StepComplete | LifeState::EventMode | LifeState::ContinuousTimeMode);
        if running && info.causality == Causality::Input && info.variability == Variability::Continuous {
            return Ok(());
        }
        self.settable_slow(info)
    }

    #[cold]
    fn settable_slow(&self, info: &VariableInfo) -> Result<(), String> {
        let kind = match info.causality {
            Causality::Output => Some("output"),
            Causality::CalculatedParameter => Some("calculated parameter"),
            Causality::Local => Some("local variable"),
            _ if info.variability == Variability::Constant => Some("constant"),
            _ => None,
        };
        if let Some(kind) = kind {
            return Err(format!("cannot set {kind} '{}': only inputs and parameters can be set", info.name));
        }
        #[allow(clippy::match_same_arms, reason = "one arm per row of the standard's table of fmi2SetXXX")]
        let ok = match (self.life, info.causality) {
            (LifeState::Instantiated | LifeState::InitializationMode, _) => true,
            (LifeState::StepComplete | LifeState::EventMode, Causality::Input) => true,
            (LifeState::StepComplete | LifeState::EventMode, Causality::Parameter) => {
                info.variability == Variability::Tunable
            }
            (LifeState::ContinuousTimeMode, Causality::Input) => info.variability == Variability::Continuous,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "setting the {:?} {:?} '{}' is not allowed in state {}",
                info.variability,
                info.causality,
                info.name,
                self.life.name()
            ))
        }
    }

    /// Sets values of one type, all or nothing: every value is checked before any is stored.
    /// `value_at(i)` gives the value for `vrs[i]`; it is asked twice (check, then store), so that
    /// setting Reals allocates nothing.
    pub fn set(
        &mut self,
        vrs: &[fmi2ValueReference],
        expected: VarType,
        value_at: impl Fn(usize) -> Value,
    ) -> Result<(), String> {
        let mut parameter_set = false;
        for (i, vr) in vrs.iter().enumerate() {
            let info = self.variable(*vr, expected)?;
            self.settable(info)?;
            match value_at(i) {
                Value::Real(v) => info.check_range(v)?,
                Value::Integer(v) => info.check_range(f64::from(v))?,
                _ => {}
            }
            parameter_set |= info.causality == Causality::Parameter;
        }
        for (i, vr) in vrs.iter().enumerate() {
            let vr = *vr as usize;
            // A new input value starts a new hold: its old derivative no longer applies.
            self.values.set_rate(vr, 0.0);
            self.values.set(vr, value_at(i));
        }
        if parameter_set {
            self.model_ready = false;
        }
        self.outputs_dirty = true;
        Ok(())
    }

    /// fmi2SetReal: [`Instance::set`] for Reals, with the same checks (all or nothing) and no
    /// `Value` in between. The communication step's case (an unbounded continuous input set to a
    /// finite value in a running state) costs a table lookup and a comparison per value; any
    /// other variable or value gets the checks of [`Instance::set`].
    pub fn set_reals(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<(), String> {
        let running =
            matches!(self.life, LifeState::StepComplete | LifeState::EventMode | LifeState::ContinuousTimeMode);
        // The common case, without a branch per value: every one a free input, every value finite.
        let mut common = running;
        for (vr, value) in vrs.iter().zip(values) {
            common &= self.real_access.get(*vr as usize) == Some(&RealAccess::FreeInput);
            common &= value.is_finite();
        }
        let mut parameter_set = false;
        if !common {
            for (vr, value) in vrs.iter().zip(values) {
                let free_input = self.real_access.get(*vr as usize) == Some(&RealAccess::FreeInput);
                if !(running && free_input && value.is_finite()) {
                    parameter_set |= self.check_real(*vr, *value)?;
                }
            }
        }
        for (vr, value) in vrs.iter().zip(values) {
            // A new input value starts a new hold: its old derivative no longer applies.
            self.values.set_real_and_rate(*vr as usize, *value, 0.0);
        }
        if parameter_set {
            self.model_ready = false;
        }
        self.outputs_dirty = true;
        Ok(())
    }

    /// The checks of [`Instance::set`] on one Real; whether it is a parameter.
    #[inline(never)]
    fn check_real(&self, vr: fmi2ValueReference, value: f64) -> Result<bool, String> {
        let info = self.variable(vr, VarType::Real)?;
        self.settable(info)?;
        info.check_range(value)?;
        Ok(info.causality == Causality::Parameter)
    }

    /// fmi2GetReal: [`Instance::get`] for Reals. On a communication step (the model built, no
    /// variable computed on read) the outputs are brought up to date, then each value is checked
    /// and read in one pass; anything else takes the checks of [`Instance::get`] first.
    pub fn get_reals(&mut self, vrs: &[fmi2ValueReference], out: &mut [f64]) -> Result<(), String> {
        if self.model_ready {
            if self.outputs_dirty {
                self.refresh_outputs();
            }
            let mut stored = true;
            // 0 v is 0 for a finite v, NaN otherwise: one sum tells whether every value is finite.
            let mut zero = 0.0;
            for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
                let access = self.real_access.get(*vr as usize).copied().unwrap_or(RealAccess::NotReal);
                stored &= access >= RealAccess::Plain;
                let value = self.values.real(*vr as usize);
                zero += value * 0.0;
                *slot = value;
            }
            if stored {
                return if zero == 0.0 { Ok(()) } else { Err(self.not_finite(vrs.iter().map(|vr| *vr as usize), out)) };
            }
        }
        let mut wants_state_values = false;
        for vr in vrs {
            let access = self.real_access.get(*vr as usize).copied().unwrap_or(RealAccess::NotReal);
            if access == RealAccess::NotReal {
                return Err(self.refusal(*vr, VarType::Real));
            }
            wants_state_values |= access == RealAccess::ComputedOnRead;
        }
        if !self.model_ready {
            self.build_model()?;
        }
        if wants_state_values {
            self.refresh_state_values();
        } else if self.outputs_dirty {
            self.refresh_outputs();
        }
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = self.values.real(*vr as usize);
        }
        self.check_finite(vrs, out)
    }

    /// Refuses values read for `vrs` of which one is not finite, naming the first such variable
    /// (a model whose states or inputs overflow gives no value).
    #[inline]
    fn check_finite(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<(), String> {
        if all_finite(values) {
            Ok(())
        } else {
            Err(self.not_finite(vrs.iter().map(|vr| *vr as usize), values))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_finite(&self, vrs: impl Iterator<Item = usize>, values: &[f64]) -> String {
        let (vr, value) =
            vrs.zip(values).find(|(_, v)| !v.is_finite()).map_or((usize::MAX, f64::NAN), |(r, v)| (r, *v));
        let name = self.info().variables.get(vr).map_or("?", |v| v.name);
        format!("{name} = {value} is not finite at t = {}: the model cannot be evaluated there", self.time)
    }

    /// Why `vr` is not a variable of type `expected` (the error of [`Instance::variable`]).
    #[cold]
    #[inline(never)]
    fn refusal(&self, vr: fmi2ValueReference, expected: VarType) -> String {
        match self.variable(vr, expected) {
            Err(message) => message,
            Ok(_) => format!("value reference {vr} refused"),
        }
    }

    /// Keeps the strings alive until the next fmi2GetString and returns pointers to them.
    pub fn keep_strings(&mut self, strings: Vec<String>) -> Vec<fmi2String> {
        self.string_buffer =
            strings.into_iter().map(|s| CString::new(s.replace('\0', " ")).unwrap_or_default()).collect();
        self.string_buffer.iter().map(|s| s.as_ptr()).collect()
    }

    // ----- stepping -----

    pub fn do_step(&mut self, current_time: f64, step: f64) -> Result<(), String> {
        // One comparison chain that NaN fails: positive and finite.
        if !(step > 0.0 && step <= f64::MAX) {
            return Err(format!("communication step size {step} must be positive and finite"));
        }
        if !current_time.is_finite() {
            return Err(format!("currentCommunicationPoint {current_time} is not finite"));
        }
        let tolerance = 1e-9 * self.time.abs().max(1.0);
        if (current_time - self.time).abs() > tolerance {
            return Err(format!("currentCommunicationPoint {current_time} differs from the FMU's time {}", self.time));
        }
        if let Some(stop) = self.stop_time {
            if current_time + step > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!("a step to {} goes beyond the stop time {stop}", current_time + step));
            }
        }
        if let Err(e) = self.model.do_step(current_time, step, &self.values) {
            self.life = LifeState::Error;
            return Err(format!("the step from t = {current_time} failed: {e}"));
        }
        if self.values.ramped() {
            self.values.advance_ramps(self.entry.info.inputs, step);
        }
        self.time = current_time + step;
        self.outputs_dirty = true;
        self.log_step_report();
        self.log_debug("logAll", || format!("stepped to t = {}", self.time));
        Ok(())
    }

    /// The mode switches of the step just done, under logEvents (built only when it is on).
    fn log_step_report(&self) {
        if self.logger.logging_on {
            let report = self.model.step_report();
            if !report.is_empty() {
                self.log_debug("logEvents", || format!("mode switches in the step to t = {}: {report}", self.time));
            }
        }
    }

    // ----- input and output derivatives (co-simulation) -----

    /// fmi2SetRealInputDerivatives: first-order ramps of continuous Real inputs over the coming
    /// steps (until the input is set again).
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[fmi2Integer],
        rates: &[f64],
    ) -> Result<(), String> {
        for ((vr, order), rate) in vrs.iter().zip(orders).zip(rates) {
            let info = self.variable(*vr, VarType::Real)?;
            if info.causality != Causality::Input || info.variability != Variability::Continuous {
                return Err(format!("'{}' is not a continuous Real input: it has no input derivative", info.name));
            }
            if *order != 1 {
                return Err(format!(
                    "derivative order {order} of '{}': only first-order input derivatives are supported",
                    info.name
                ));
            }
            if !rate.is_finite() {
                return Err(format!("the derivative {rate} of '{}' is not finite", info.name));
            }
        }
        for (vr, rate) in vrs.iter().zip(rates) {
            self.values.set_rate(*vr as usize, *rate);
        }
        Ok(())
    }

    /// fmi2GetRealOutputDerivatives: first derivatives of outputs at the current point.
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[fmi2Integer],
        out: &mut [f64],
    ) -> Result<(), String> {
        self.build_model()?;
        self.refresh_state_values();
        let info = self.entry.info;
        for ((vr, order), slot) in vrs.iter().zip(orders).zip(out.iter_mut()) {
            let variable = self.variable(*vr, VarType::Real)?;
            if variable.causality != Causality::Output {
                return Err(format!("'{}' is not an output", variable.name));
            }
            if *order != 1 {
                return Err(format!("derivative order {order} of '{}': maxOutputDerivativeOrder is 1", variable.name));
            }
            let vr = *vr as usize;
            // A state's derivative is known generically; other outputs ask the model.
            let from_state = info.states.iter().position(|s| *s == vr).map(|i| self.values.real(info.derivatives[i]));
            *slot = match from_state.or_else(|| self.model.output_derivative(self.time, &self.values, vr)) {
                Some(value) if value.is_finite() => value,
                Some(value) => {
                    return Err(format!(
                        "the derivative of {} = {value} is not finite at t = {}: the model cannot be evaluated there",
                        variable.name, self.time
                    ))
                }
                None => return Err(format!("the derivative of '{}' is not available", variable.name)),
            };
        }
        Ok(())
    }

    // ----- Model Exchange -----

    pub fn enter_event_mode(&mut self) -> Result<(), String> {
        self.life = LifeState::EventMode;
        Ok(())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), String> {
        self.life = LifeState::ContinuousTimeMode;
        Ok(())
    }

    pub fn set_time(&mut self, time: f64) -> Result<(), String> {
        if !time.is_finite() {
            return Err(format!("time {time} is not finite"));
        }
        self.time = time;
        self.outputs_dirty = true;
        Ok(())
    }

    fn check_state_count(&self, n: usize) -> Result<(), String> {
        let expected = self.info().states.len();
        if n != expected {
            return Err(format!("{n} continuous states given, {} has {expected}", self.info().model_identifier));
        }
        Ok(())
    }

    pub fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), String> {
        self.check_state_count(states.len())?;
        if let Some(bad) = states.iter().find(|x| !x.is_finite()) {
            return Err(format!("continuous state {bad} is not finite"));
        }
        self.model.set_states(states)?;
        self.outputs_dirty = true;
        Ok(())
    }

    /// fmi2GetContinuousStates; in Initialization Mode the model is built from the parameters
    /// first (its states are the start values).
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Result<(), String> {
        self.check_state_count(out.len())?;
        self.build_model()?;
        out.copy_from_slice(self.model.states());
        Ok(())
    }

    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), String> {
        self.check_state_count(out.len())?;
        self.build_model()?;
        self.model.derivatives(self.time, self.model.states(), &self.values, out);
        if !all_finite(out) {
            return Err(self.not_finite(self.info().derivatives.iter().copied(), out));
        }
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates: the model's nominals at the current time (1, FMI's
    /// default, before the model is initialized).
    pub fn get_nominals(&self, out: &mut [f64]) -> Result<(), String> {
        self.check_state_count(out.len())?;
        if self.model_ready {
            self.model.nominals(self.time, out);
        } else {
            out.fill(1.0);
        }
        Ok(())
    }

    /// fmi2GetEventIndicators: `numberOfEventIndicators` values (a sign change is a state event).
    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Result<(), String> {
        let expected = self.info().event_indicators;
        if out.len() != expected {
            return Err(format!(
                "{} event indicators asked for, {} has {expected}",
                out.len(),
                self.info().model_identifier
            ));
        }
        if expected == 0 {
            return Ok(());
        }
        self.build_model()?;
        self.model.event_indicators(self.time, &self.values, out)
    }

    /// fmi2NewDiscreteStates: the model's discrete update at the current time (a mode switch of
    /// the honest vehicle), whether it made the continuous states jump, whether the nominals of
    /// the continuous states changed at this event (FMI 2.0 section 3.2.2:
    /// nominalsOfContinuousStatesChanged; importers then re-read them and restart their
    /// integrator), and the next time event.
    pub fn new_discrete_states(&mut self) -> Result<DiscreteStates, String> {
        self.build_model()?;
        let update = self.model.update_discrete_states(self.time, &self.values)?;
        if !update.report.is_empty() {
            self.log_debug("logEvents", || format!("mode switch at t = {}: {}", self.time, update.report));
        }
        self.outputs_dirty = true;
        self.state_values_fresh = false;
        let n = self.nominals_in_force.len();
        self.scratch.resize(n.max(self.scratch.len()), 0.0);
        self.model.nominals(self.time, &mut self.scratch[..n]);
        let nominals_changed = self.scratch[..n] != self.nominals_in_force[..];
        self.nominals_in_force.copy_from_slice(&self.scratch[..n]);
        if nominals_changed {
            self.log_debug("logEvents", || format!("nominals of the continuous states changed at t = {}", self.time));
        }
        Ok(DiscreteStates {
            states_changed: update.states_changed,
            nominals_changed,
            next_time_event: self.model.next_time_event(self.time),
        })
    }

    // ----- FMU state -----

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            kind: self.kind,
            values: self.values.clone(),
            states: self.model.states().to_vec(),
            discrete_state: self.model.discrete_state(),
            model: Some(self.model.clone_box()),
            life: self.life,
            time: self.time,
            stop_time: self.stop_time,
            model_ready: self.model_ready,
        }
    }

    fn own_snapshot<'s>(&self, pointer: fmi2FMUstate) -> Result<&'s Snapshot, String> {
        if pointer.is_null() {
            return Err("the FMU state is a null pointer".into());
        }
        if !self.snapshots.contains(&(pointer as usize)) {
            return Err("the FMU state was not made by this instance, or was already freed".into());
        }
        // SAFETY: the address is one of our live boxes.
        Ok(unsafe { &*(pointer as *const Snapshot) })
    }

    fn keep_snapshot(&mut self, snapshot: Snapshot) -> fmi2FMUstate {
        let pointer = Box::into_raw(Box::new(snapshot));
        self.snapshots.push(pointer as usize);
        pointer as fmi2FMUstate
    }

    /// fmi2GetFMUstate: a new snapshot, or an existing one of ours overwritten.
    pub fn get_fmu_state(&mut self, existing: fmi2FMUstate) -> Result<fmi2FMUstate, String> {
        let snapshot = self.snapshot();
        if existing.is_null() {
            return Ok(self.keep_snapshot(snapshot));
        }
        self.own_snapshot(existing)?;
        // SAFETY: checked to be one of our live boxes; nothing else borrows it now.
        unsafe { *existing.cast::<Snapshot>() = snapshot };
        Ok(existing)
    }

    pub fn set_fmu_state(&mut self, pointer: fmi2FMUstate) -> Result<(), String> {
        let snapshot = self.own_snapshot(pointer)?;
        let model = match &snapshot.model {
            Some(model) => model.clone_box(),
            // A de-serialized snapshot carries data only: rebuild the model from its parameters.
            None => {
                let mut model = if snapshot.model_ready {
                    build(self.entry, self.resources.as_deref(), &mut snapshot.values.clone())?
                } else {
                    new_model(self.entry, self.resources.as_deref())
                };
                model.set_states(&snapshot.states)?;
                model.set_discrete_state(snapshot.discrete_state)?;
                model
            }
        };
        let mut values = self.values.clone();
        values.replace_all(snapshot.values.slots())?;
        values.replace_rates(snapshot.values.rates().to_vec())?;
        self.model = model;
        self.values = values;
        self.life = snapshot.life;
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        self.model_ready = snapshot.model_ready;
        self.outputs_dirty = true;
        Ok(())
    }

    pub fn free_fmu_state(&mut self, pointer: fmi2FMUstate) -> Result<(), String> {
        if pointer.is_null() {
            return Ok(());
        }
        self.own_snapshot(pointer)?;
        self.snapshots.retain(|a| *a != pointer as usize);
        // SAFETY: one of our live boxes, now removed from the list.
        drop(unsafe { Box::from_raw(pointer.cast::<Snapshot>()) });
        Ok(())
    }

    pub fn serialize_fmu_state(&self, pointer: fmi2FMUstate) -> Result<Vec<u8>, String> {
        let snapshot = self.own_snapshot(pointer)?;
        Ok(state::serialize(self.info(), snapshot))
    }

    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<fmi2FMUstate, String> {
        let snapshot = state::deserialize(self.info(), bytes)?;
        state::validate(self.info(), self.kind, &snapshot)?;
        Ok(self.keep_snapshot(snapshot))
    }
}

/// The model of the FMU type built for `values` by `Model::initialize`, or the clone of one built
/// before for the same parameters and inputs ([`built`]); `values` gets what initialize computes.
fn build(
    entry: &'static ModelEntry,
    resources: Option<&std::path::Path>,
    values: &mut Values,
) -> Result<Box<dyn Model>, String> {
    let causalities: Vec<Causality> = entry.info.variables.iter().map(|v| v.causality).collect();
    built::model_for(entry.info.guid, resources, &causalities, values, |values| {
        let mut model = new_model(entry, resources);
        model.initialize(values)?;
        Ok(model)
    })
}

/// A fresh model of the FMU type, told where its resources are.
fn new_model(entry: &'static ModelEntry, resources: Option<&std::path::Path>) -> Box<dyn Model> {
    let mut model = (entry.create)();
    model.set_resources(resources);
    model
}

/// Reads a C string argument, refusing null and invalid UTF-8.
///
/// # Safety
/// `text` must be null or point to a NUL-terminated string.
pub unsafe fn c_str<'a>(text: fmi2String, argument: &str) -> Result<&'a str, String> {
    if text.is_null() {
        return Err(format!("argument '{argument}' is a null pointer"));
    }
    CStr::from_ptr(text).to_str().map_err(|_| format!("argument '{argument}' is not valid UTF-8"))
}
