//! Restoring a serialized FMU state of CentralizedHinf, whose model is built by a 0.3 s
//! H-infinity synthesis, through the C ABI: the model built for the same parameters before is
//! reused (no `Model::initialize` runs, counted by `model_builds` on this thread) and the run
//! continues bit for bit; a state whose parameters no model was built for gets its own design.
//!
//! One test function: the models kept are shared by the whole process, so that the counts are
//! not disturbed by another test building, evicting or freeing models at the same time.

mod common;

use common::Fmu;
use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::instance::model_builds;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::generated::centralizedhinf::INFO;
use std::ptr::null_mut;

const INPUTS: [&str; 4] = ["x_b", "phi", "x_b_ref", "phi_ref"];
const H: f64 = 5e-4;

fn serialize(fmu: &Fmu) -> Vec<u8> {
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(fmi2GetFMUstate(fmu.component, &mut state), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(fmu.component, state, &mut size), fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi2SerializeFMUstate(fmu.component, state, bytes.as_mut_ptr() as *mut fmi2Byte, size), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(fmu.component, &mut state), fmi2OK);
        bytes
    }
}

fn restore(fmu: &Fmu, bytes: &[u8]) -> fmi2Status {
    let mut state: fmi2FMUstate = null_mut();
    unsafe {
        let status = fmi2DeSerializeFMUstate(fmu.component, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut state);
        if status != fmi2OK {
            return status;
        }
        let status = fmi2SetFMUstate(fmu.component, state);
        assert_eq!(fmi2FreeFMUstate(fmu.component, &mut state), fmi2OK);
        status
    }
}

/// `steps` communication points from step `first` on, inputs changing every step: u1, u2 (bits).
fn run(fmu: &Fmu, first: usize, steps: usize) -> Vec<(u64, u64)> {
    (first..first + steps)
        .map(|k| {
            let t = k as f64 * H;
            fmu.set_reals(&INPUTS, &[1e-3 * (30.0 * t).sin(), 2e-3 * (17.0 * t).cos(), 0.0, 1e-4]);
            assert_eq!(fmu.step(t, H), fmi2OK, "{}", fmu.last_message());
            let u = fmu.reals(&["u1", "u2"]);
            (u[0].to_bits(), u[1].to_bits())
        })
        .collect()
}

#[test]
fn a_restored_state_reuses_the_model_built_for_its_parameters() {
    // A body mass of this test's own: no other test builds a model for it.
    let parameters = [("m_b", 1794.01 * (1.0 + 3.0e-7))];
    let builds = model_builds();
    let original = Fmu::initialized(&INFO, &parameters, &[]);
    assert_eq!(model_builds(), builds + 1, "the first instance synthesizes");
    run(&original, 0, 200);
    let bytes = serialize(&original);
    let after = run(&original, 200, 200);

    // A fresh instance with the same parameters: initialized, then the state restored.
    let builds = model_builds();
    let fresh = Fmu::initialized(&INFO, &parameters, &[]);
    assert_eq!(restore(&fresh, &bytes), fmi2OK, "{}", fresh.last_message());
    assert_eq!(model_builds(), builds, "neither the initialization nor the restore synthesizes again");
    assert_eq!(run(&fresh, 200, 200), after, "the restored run is bit for bit the original");

    // Restored into an instance that was only instantiated: the state carries the parameters.
    let builds = model_builds();
    let bare = Fmu::new(&INFO, fmi2CoSimulation);
    assert_eq!(restore(&bare, &bytes), fmi2OK, "{}", bare.last_message());
    assert_eq!(model_builds(), builds);
    assert_eq!(run(&bare, 200, 200), after);

    // An instance of other parameters restores the state of the original: the state's parameters
    // are the ones that count, and their model is the original's.
    let other = Fmu::initialized(&INFO, &[("m_b", 1794.01 * (1.0 - 5.0e-7))], &[]);
    let builds = model_builds();
    assert_eq!(restore(&other, &bytes), fmi2OK, "{}", other.last_message());
    assert_eq!(model_builds(), builds);
    assert_eq!(run(&other, 200, 200), after);
    assert_eq!(other.real("m_b"), parameters[0].1);

    // A state of parameters no model was built for (serialized by `other` before it restored)
    // is designed for them when restored: one synthesis, and the run of `other` itself.
    let changed = Fmu::initialized(&INFO, &[("m_b", 1794.01 * (1.0 + 9.0e-7))], &[]);
    run(&changed, 0, 50);
    let changed_bytes = serialize(&changed);
    let reference = run(&changed, 50, 100);
    for _ in 0..8 {
        // evict every model kept (8 of them) with designs of other parameters
        let k = model_builds();
        let _ = Fmu::initialized(&INFO, &[("m_b", 1794.01 * (1.0 + 1e-6 + k as f64 * 1e-7))], &[]);
    }
    let builds = model_builds();
    let target = Fmu::new(&INFO, fmi2CoSimulation);
    assert_eq!(restore(&target, &changed_bytes), fmi2OK, "{}", target.last_message());
    assert_eq!(model_builds(), builds + 1, "a state of parameters no model is kept for is designed again");
    assert_eq!(run(&target, 50, 100), reference);

    // Freeing the last instance frees the models kept (nothing is left when the library unloads).
    drop((original, fresh, bare, other, changed, target));
    let builds = model_builds();
    let _again = Fmu::initialized(&INFO, &parameters, &[]);
    assert_eq!(model_builds(), builds + 1, "the models kept are freed with the last instance");
}
