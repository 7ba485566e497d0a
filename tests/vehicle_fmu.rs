//! The HalfCar FMU with the honest options, through the C ABI: every option off is the linear FMU
//! (to the rounding of its matrix exponential), the honest open loop against the independent reference
//! (`tests/reference/vehicle/`), the switches in the log, chattering and nonsense refused with the
//! reason, and FMU states that keep the contact mode.

mod common;

use common::{peak, Fmu, Table};
use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::generated::halfcar::INFO;
use serde_json::Value;
use std::ptr::null_mut;

const HONEST: [(&str, bool); 2] = [("unilateral_tyres", true), ("travel_limits", true)];
const OPEN_LOOP_30: [(&str, f64); 1] = [("speed", 30.0 / 3.6)];

/// The input sequence of `tests/reference/vehicle/linear_fmu_baseline.csv` (its README): steps
/// of 1 ms and 3.7 ms in turn, the inputs on ramps two points in three, 2400 points.
fn baseline_run(fmu: &Fmu, names: &[String]) -> Vec<Vec<f64>> {
    let inputs = ["u1", "u2", "road_front", "road_rear"];
    let mut rows = Vec::new();
    let mut t = 0.0f64;
    for k in 0..2400 {
        let h = [1e-3, 3.7e-3][k % 2];
        let values = [300.0 * (7.0 * t).sin(), -200.0 + 50.0 * t, 1e-3 * (3.0 * t).sin(), -2e-3];
        let rates = [2100.0 * (7.0 * t).cos(), 50.0, 3e-3 * (3.0 * t).cos(), 0.0];
        fmu.set_reals(&inputs, &values);
        if k % 3 != 0 {
            fmu.set_rates(&inputs, &rates);
        }
        if k % 10 == 0 {
            let mut row = vec![t];
            row.extend(names.iter().skip(1).map(|n| fmu.real(n)));
            rows.push(row);
        }
        assert_eq!(fmu.step(t, h), fmi2OK);
        t += h;
    }
    rows
}

#[test]
fn every_option_off_is_the_fmu_of_before_bit_for_bit() {
    let baseline = Table::read("tests/reference/vehicle/linear_fmu_baseline.csv", true);
    let default = Fmu::initialized(&INFO, &[], &[]);
    // the limits do nothing while their options are off
    let other_limits = Fmu::initialized(
        &INFO,
        &[("clearance_compression_front", 1e-3), ("force_limit_rear", 1.0), ("actuator_time_constant", 1.0)],
        &[],
    );
    // The baseline was recorded by the linear FMU; the rounding of its matrix exponential is not part of
    // the contract, so the runs must agree with it to 1e-12 of each signal's peak, and with each other
    // bit for bit (the limits of options that are off change nothing).
    let runs: Vec<_> = [&default, &other_limits].iter().map(|fmu| baseline_run(fmu, &baseline.names)).collect();
    let mut largest = 0.0f64;
    for rows in &runs {
        assert_eq!(rows.len(), baseline.rows.len());
        for (i, name) in baseline.names.iter().enumerate() {
            let scale = baseline.rows.iter().map(|r| r[i].abs()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
            for (k, (row, expected)) in rows.iter().zip(&baseline.rows).enumerate() {
                let deviation = (row[i] - expected[i]).abs() / scale;
                largest = largest.max(deviation);
                assert!(
                    deviation <= 1e-12,
                    "point {k}, {name}: {} vs {} ({deviation:.1e} of its peak)",
                    row[i],
                    expected[i]
                );
            }
        }
    }
    println!("every option off against the baseline: largest deviation {largest:.1e} of a signal's peak");
    for (k, (a, b)) in runs[0].iter().zip(&runs[1]).enumerate() {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "point {k}, {}: {x} vs {y}", baseline.names[i]);
        }
    }
    // and the new outputs are the linear plant's: the tyres always in contact, no stop force,
    // the command applied as it is
    assert_eq!(default.reals(&["contact_front", "contact_rear"]), [1.0, 1.0]);
    assert_eq!(default.reals(&["bump_stop_force_front", "bump_stop_force_rear"]), [0.0, 0.0]);
    assert_eq!(default.real("actuator_force_front"), default.real("u1"));
}

fn reference() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/vehicle/events.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// (time, surface) of the switches logged under logEvents ("... t = 3.04 s: compression_front
/// hits the bump stop; t = ...").
fn logged_switches(fmu: &Fmu) -> Vec<(f64, String)> {
    let mut out = Vec::new();
    for message in fmu.messages("logEvents") {
        for part in message.split("t = ").skip(1) {
            if let Some((time, rest)) = part.split_once(" s: ") {
                let surface = rest.split_whitespace().next().unwrap_or_default().to_string();
                out.push((time.parse().unwrap(), surface));
            }
        }
    }
    out
}

#[test]
fn the_honest_open_loop_through_the_c_abi_matches_the_reference() {
    let table = Table::read("tests/reference/vehicle/open_loop_30kmh.csv", false);
    let fmu = Fmu::initialized(&INFO, &OPEN_LOOP_30, &HONEST);
    fmu.debug_logging("logEvents");
    let signals = ["x_b", "phi", "x_f", "tyre_force_front", "tyre_force_rear", "contact_rear", "bump_stop_force_front"];
    let columns = ["x_b", "phi", "x_f", "tyre_force_front", "tyre_force_rear", "contact_rear", "bump_stop_force_front"];
    let mut trace = Vec::new();
    let mut worst_acceleration: f64 = 0.0;
    for k in 0..table.rows.len() {
        let t = k as f64 * 1e-3;
        trace.push(fmu.reals(&signals));
        // a_b is dv_b/dt of the mode in force
        let a_b = fmu.real("a_b");
        worst_acceleration = worst_acceleration.max((a_b - fmu.real("der(v_b)")).abs());
        if k + 1 < table.rows.len() {
            assert_eq!(fmu.step(t, 1e-3), fmi2OK, "{}", fmu.last_message());
        }
    }
    for (i, (signal, column)) in signals.iter().zip(columns).enumerate() {
        let reference = table.column(column);
        let scale = peak(&reference);
        let error = trace.iter().zip(&reference).map(|(r, v)| (r[i] - v).abs()).fold(0.0, f64::max) / scale;
        println!("{signal}: {error:.2e} of its peak {scale:.5e}");
        assert!(error < 1e-9, "{signal}: {error}");
    }
    assert!(worst_acceleration < 1e-9, "a_b against der(v_b): {worst_acceleration}");
    // the rear tyre carries nothing in the air, and the front never leaves the road
    assert!(trace.iter().all(|r| r[5] == 1.0 || r[4] == 0.0));
    // the four switches, logged at the reference's times
    let events = reference()["scenarios"]["open_loop_30kmh"]["events"].as_array().unwrap().clone();
    let logged = logged_switches(&fmu);
    assert_eq!(logged.len(), events.len(), "{logged:?}");
    for ((time, surface), e) in logged.iter().zip(&events) {
        assert_eq!(surface, e["surface"].as_str().unwrap());
        let expected = e["time"].as_f64().unwrap();
        assert!((time - expected).abs() < 1e-9, "{surface}: {time} vs {expected}");
    }
}

#[test]
fn chattering_ends_the_step_in_an_error_that_says_why() {
    // the front bump stop engages and releases within 10.4 ms: a 20 ms step holds two switches
    let fmu = Fmu::new(&INFO, fmi2CoSimulation);
    fmu.setup(&OPEN_LOOP_30, &HONEST);
    assert_eq!(fmu.set_integer("max_switches", 1), fmi2OK);
    assert_eq!(fmu.exit_initialization(), fmi2OK);
    let mut t = 0.0;
    while t < 3.04 - 1e-9 {
        assert_eq!(fmu.step(t, 0.01), fmi2OK);
        t += 0.01;
    }
    let before = fmu.real("x_f");
    assert_eq!(fmu.step(t, 0.02), fmi2Error);
    let message = fmu.last_message();
    assert!(message.contains("more than 1 mode switches") && message.contains("compression_front"), "{message}");
    // the instance is in Error: no further step, its outputs still readable and unchanged
    assert_eq!(fmu.step(t, 0.02), fmi2Error);
    assert_eq!(fmu.real("x_f"), before);
}

#[test]
fn nonsense_is_refused_with_the_reason() {
    let fmu = Fmu::new(&INFO, fmi2CoSimulation);
    fmu.setup(&[], &[]);
    let refused = [
        ("clearance_compression_front", -0.01),
        ("bump_stop_stiffness_rear", -1.0),
        ("force_limit_front", 0.0),
        ("force_limit_rear", -100.0),
        ("actuator_time_constant", 0.0),
        ("clearance_extension_rear", f64::NAN),
        ("gravity", 0.0),
    ];
    for (name, value) in refused {
        assert_eq!(fmu.set_real(name, value), fmi2Error, "{name} = {value}");
        let message = fmu.last_message();
        assert!(message.contains(name), "{message}");
    }
    assert_eq!(fmu.set_integer("max_switches", 0), fmi2Error);
    // what only the combination makes wrong is refused when initialization ends
    let fmu = Fmu::new(&INFO, fmi2CoSimulation);
    fmu.setup(&[("k_tf", 0.0)], &[("unilateral_tyres", true)]);
    assert_eq!(fmu.exit_initialization(), fmi2Error);
    assert!(fmu.last_message().contains("unilateral tyres need a tyre stiffness > 0"), "{}", fmu.last_message());
}

/// A Model Exchange instance of the honest half car in continuous-time mode at t = 1 s with the
/// rear wheel 0.1 m up (airborne: its tyre extension exceeds the 44.4 mm static compression).
fn airborne_model_exchange(update_mode: bool) -> (Fmu, [f64; 10]) {
    let fmu = Fmu::new(&INFO, fmi2ModelExchange);
    fmu.setup(&[], &HONEST);
    assert_eq!(fmu.exit_initialization(), fmi2OK);
    fmu.debug_logging("logEvents");
    let mut info = fmi2EventInfo::default();
    let mut x = [0.0; 10];
    x[2] = 0.1;
    unsafe {
        assert_eq!(fmi2NewDiscreteStates(fmu.component, &mut info), fmi2OK);
        assert_eq!(fmi2EnterContinuousTimeMode(fmu.component), fmi2OK);
        assert_eq!(fmi2SetTime(fmu.component, 1.0), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(fmu.component, x.as_ptr(), 10), fmi2OK);
        let mut g = [0.0; 10];
        assert_eq!(fmi2GetEventIndicators(fmu.component, g.as_mut_ptr(), 10), fmi2OK);
        // tyre_rear crossed (x_r - delta_r > 0); the disabled saturation surfaces never are
        assert!((g[1] - (0.1 - 0.04436363)).abs() < 1e-6 && g[0] < 0.0, "{g:?}");
        assert_eq!(g[6..], [-1.0; 4]);
        if update_mode {
            assert_eq!(fmi2EnterEventMode(fmu.component), fmi2OK);
            assert_eq!(fmi2NewDiscreteStates(fmu.component, &mut info), fmi2OK);
            assert_eq!(info.valuesOfContinuousStatesChanged, fmi2False);
            assert_eq!(fmi2EnterContinuousTimeMode(fmu.component), fmi2OK);
        }
    }
    (fmu, x)
}

fn derivatives(fmu: &Fmu) -> [f64; 10] {
    let mut dx = [0.0; 10];
    assert_eq!(unsafe { fmi2GetDerivatives(fmu.component, dx.as_mut_ptr(), 10) }, fmi2OK);
    dx
}

#[test]
fn model_exchange_switches_the_mode_at_an_event_and_fmu_states_keep_it() {
    let (held, _) = airborne_model_exchange(false);
    let (switched, x) = airborne_model_exchange(true);
    assert!(
        switched.messages("logEvents").iter().any(|m| m.contains("tyre_rear lifts off")),
        "{:?}",
        switched.messages("logEvents")
    );
    // airborne, the rear wheel falls under gravity and its springs alone: v_r' = -(k_sr (x_r - ...) + N_r)/m_wr
    let (d_held, d_air) = (derivatives(&held), derivatives(&switched));
    assert!((d_held[3] - d_air[3]).abs() > 100.0, "the mode changes the wheel's acceleration");
    assert_eq!(switched.real("contact_rear"), 0.0);
    unsafe {
        let c = switched.component;
        let mut state = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
        // back on the road in the held mode, then the serialized airborne state restored
        let mut info = fmi2EventInfo::default();
        let ground = [0.0; 10];
        assert_eq!(fmi2SetContinuousStates(c, ground.as_ptr(), 10), fmi2OK);
        assert_eq!(fmi2EnterEventMode(c), fmi2OK);
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), fmi2OK);
        assert_eq!(fmi2EnterContinuousTimeMode(c), fmi2OK);
        assert_ne!(derivatives(&switched), d_air);
        let mut restored = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, size, &mut restored), fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, restored), fmi2OK);
        let mut states = [0.0; 10];
        assert_eq!(fmi2GetContinuousStates(c, states.as_mut_ptr(), 10), fmi2OK);
        assert_eq!(states, x);
        // the mode came back with the states: the airborne derivatives, not the held ones
        assert_eq!(derivatives(&switched), d_air);
        assert_eq!(fmi2FreeFMUstate(c, &mut restored), fmi2OK);
    }
}

#[test]
fn a_restored_co_simulation_state_continues_in_the_air() {
    let fmu = Fmu::initialized(&INFO, &OPEN_LOOP_30, &HONEST);
    let mut t = 0.0;
    for _ in 0..3430 {
        assert_eq!(fmu.step(t, 1e-3), fmi2OK);
        t += 1e-3;
    }
    assert_eq!(fmu.real("contact_rear"), 0.0, "the rear tyre is airborne at 3.43 s");
    let names = ["x_r", "v_r", "x_b", "phi", "contact_rear", "tyre_force_rear"];
    unsafe {
        let c = fmu.component;
        let mut state = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size), fmi2OK);
        let run = |from: f64| -> Vec<Vec<f64>> {
            (0..40)
                .map(|i| {
                    assert_eq!(fmu.step(from + i as f64 * 1e-3, 1e-3), fmi2OK);
                    fmu.reals(&names)
                })
                .collect()
        };
        let first = run(t);
        // the touch-down (3.4572 s) is inside the continuation
        assert!(first.iter().any(|r| r[4] == 1.0));
        assert_eq!(fmi2SetFMUstate(c, state), fmi2OK);
        assert_eq!(run(t), first, "a restored snapshot continues bit for bit");
        let mut restored = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, size, &mut restored), fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, restored), fmi2OK);
        assert_eq!(fmu.reals(&["contact_rear", "tyre_force_rear"]), [0.0, 0.0]);
        let again = run(t);
        for (a, b) in again.iter().zip(&first) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * y.abs().max(1e-3), "{x} vs {y}");
            }
        }
        assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut restored), fmi2OK);
    }
}
