//! A communication point allocates nothing: fmi2SetReal, fmi2SetRealInputDerivatives, fmi2DoStep,
//! fmi2GetReal and fmi2GetRealOutputDerivatives, called through the exported C ABI of the FMU
//! library, once the step size has been seen (the transition cache hit), counted by a global
//! allocator that counts every allocation of this process.

use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Causality, ModelInfo};
use halfcar_fmu::models::MODELS;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr::null;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Counts the allocations (and reallocations) of the thread that switched `COUNTING` on (the
/// test harness's own threads allocate meanwhile).
struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

fn counting(on: bool) {
    COUNTING.with(|c| c.set(on));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The counter is process-wide: the tests of this file run one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

const STEPS: usize = 10_000;

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

fn of_causality(info: &ModelInfo, causality: Causality) -> Vec<fmi2ValueReference> {
    (0..info.variables.len())
        .filter(|i| info.variables[*i].causality == causality)
        .map(|i| fmi2ValueReference::try_from(i).unwrap())
        .collect()
}

/// Allocations over `STEPS` communication points of one FMU at a fixed step, inputs changing
/// every step, after one warm-up point; with input and output derivatives when `ramps`; the
/// Boolean parameters `switched_on` set true before initialization.
fn allocations_per_run(info: &'static ModelInfo, step: f64, ramps: bool, switched_on: &[&str]) -> usize {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let name = CString::new("alloc").unwrap();
    let guid = CString::new(info.guid).unwrap();
    let functions = callbacks();
    let inputs = of_causality(info, Causality::Input);
    let outputs = of_causality(info, Causality::Output);
    let orders_in = vec![1; inputs.len()];
    let orders_out = vec![1; outputs.len()];
    let mut values = vec![0.0; inputs.len()];
    let mut rates = vec![0.0; inputs.len()];
    let mut read = vec![0.0; outputs.len()];
    let mut read_rates = vec![0.0; outputs.len()];
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &functions, 0, 0);
        assert!(!c.is_null(), "{}: instantiate", info.model_identifier);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        // A step over the plant's bump is split where a wheel gets on or off it, into segments
        // of new lengths (cache misses by design): the plant's bump comes after the run.
        if let Some(bump_time) = info.variables.iter().position(|v| v.name == "bump_time") {
            let vr = fmi2ValueReference::try_from(bump_time).unwrap();
            assert_eq!(fmi2SetReal(c, &vr, 1, &1e5), fmi2OK);
        }
        for name in switched_on {
            let index = info.variables.iter().position(|v| v.name == *name).expect("a Boolean parameter");
            let vr = fmi2ValueReference::try_from(index).unwrap();
            assert_eq!(fmi2SetBoolean(c, &vr, 1, &1), fmi2OK, "{name}");
        }
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        // The outputs that have a first derivative (the honest vehicle gives none for its forces,
        // which jump at a switch): those whose derivative the FMU gives at the start.
        let rated: Vec<fmi2ValueReference> = outputs
            .iter()
            .copied()
            .filter(|vr| {
                let mut rate = 0.0;
                fmi2GetRealOutputDerivatives(c, vr, 1, &1, &mut rate) == fmi2OK
            })
            .collect();
        assert!(!ramps || !rated.is_empty(), "{}: no output derivative", info.model_identifier);
        let mut point = |k: usize| {
            let t = k as f64 * step;
            for (i, (v, r)) in values.iter_mut().zip(rates.iter_mut()).enumerate() {
                *v = 1e-3 * ((i + 1) as f64 * t * 7.0).sin();
                *r = 7e-3 * (i + 1) as f64 * ((i + 1) as f64 * t * 7.0).cos();
            }
            assert_eq!(fmi2SetReal(c, inputs.as_ptr(), inputs.len(), values.as_ptr()), fmi2OK);
            if ramps {
                let status =
                    fmi2SetRealInputDerivatives(c, inputs.as_ptr(), inputs.len(), orders_in.as_ptr(), rates.as_ptr());
                assert_eq!(status, fmi2OK);
            }
            assert_eq!(fmi2GetReal(c, outputs.as_ptr(), outputs.len(), read.as_mut_ptr()), fmi2OK);
            assert!(read.iter().all(|v| v.is_finite()));
            assert_eq!(fmi2DoStep(c, t, step, 1), fmi2OK);
            if ramps {
                let status = fmi2GetRealOutputDerivatives(
                    c,
                    rated.as_ptr(),
                    rated.len(),
                    orders_out.as_ptr(),
                    read_rates.as_mut_ptr(),
                );
                assert_eq!(status, fmi2OK);
            }
        };
        point(0);
        let debug = std::env::var_os("ALLOC_DEBUG").is_some();
        ALLOCATIONS.store(0, Ordering::Relaxed);
        counting(true);
        for k in 1..=STEPS {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            point(k);
            if debug && ALLOCATIONS.load(Ordering::Relaxed) != before {
                counting(false);
                eprintln!(
                    "{} step {k}: {} allocations",
                    info.model_identifier,
                    ALLOCATIONS.load(Ordering::Relaxed) - before
                );
                counting(true);
            }
        }
        counting(false);
        fmi2FreeInstance(c);
    }
    ALLOCATIONS.load(Ordering::Relaxed)
}

#[test]
fn a_communication_point_of_every_fmu_allocates_nothing() {
    for entry in MODELS {
        let info = entry.info;
        for ramps in [false, true] {
            let count = allocations_per_run(info, info.default_step, ramps, &[]);
            assert_eq!(
                count, 0,
                "{} (input derivatives: {ramps}): {count} allocations in {STEPS} steps",
                info.model_identifier
            );
        }
    }
}

#[test]
fn a_communication_point_of_the_honest_vehicle_without_a_switch_allocates_nothing() {
    // The piecewise-affine stepping (src/pwa.rs) with every surface far away: the inputs are
    // millinewtons, no tyre lifts off, no stop is reached, no actuator saturates.
    let info = &halfcar_fmu::generated::halfcar::INFO;
    let surfaces = ["unilateral_tyres", "travel_limits", "actuator_saturation"];
    let every_option = ["unilateral_tyres", "travel_limits", "actuator_saturation", "actuator_lag"];
    for options in [&surfaces[..], &every_option[..]] {
        for ramps in [false, true] {
            let count = allocations_per_run(info, 1e-3, ramps, options);
            assert_eq!(count, 0, "{options:?} (input derivatives: {ramps}): {count} allocations in {STEPS} steps");
        }
    }
}

#[test]
fn the_counter_sees_an_allocation_of_the_fmu() {
    // A new step size every point misses the transition cache: the matrix exponential allocates,
    // and the counter must see it (else the test above proves nothing).
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let info = &halfcar_fmu::generated::halfcar::INFO;
    let name = CString::new("alloc").unwrap();
    let guid = CString::new(info.guid).unwrap();
    let functions = callbacks();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &functions, 0, 0);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        ALLOCATIONS.store(0, Ordering::Relaxed);
        counting(true);
        let mut t = 0.0;
        for k in 0..10 {
            let h = 1e-3 * (1.0 + k as f64 * 0.1);
            assert_eq!(fmi2DoStep(c, t, h, 1), fmi2OK);
            t += h;
        }
        counting(false);
        fmi2FreeInstance(c);
    }
    assert!(ALLOCATIONS.load(Ordering::Relaxed) > 0);
}
