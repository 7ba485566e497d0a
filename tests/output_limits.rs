//! The controllers' output limit and anti-windup (`halfcar_fmu::controllers::limited`), through
//! the C ABI: the CentralizedPI FMU against its independent reference
//! (`tests/reference/saturation/`), step independence, every controller's clamp, the unlimited
//! default left as it was, and the refusals.

mod common;

use common::{peak, Fmu, Table};
use halfcar_fmu::controllers::limited::{
    back_calculation_gain, integrator_states, BACK_CALCULATION, CONDITIONAL_INTEGRATION, PLAIN,
};
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::generated;
use halfcar_fmu::models::MODELS;

const H: f64 = 0.01;
const T_END: f64 = 8.0;

/// The reference's measured signals (its docstring): x_b, phi.
fn measured(t: f64) -> [f64; 2] {
    let x_b = if t < 4.0 { 5e-3 * t.min(1.0) } else { -2e-3 + 7e-3 * (-(t - 4.0)).exp() };
    [x_b, 2e-3 * (1.3 * t).sin()]
}

fn limited_pi(scheme: i32) -> Fmu {
    let fmu = Fmu::new(&generated::centralizedpi::INFO, fmi2CoSimulation);
    fmu.setup(&[("u1_max", 800.0), ("u2_max", 300.0), ("tracking_time", 0.05)], &[("limit_output", true)]);
    assert_eq!(fmu.set_integer("anti_windup", scheme), fmi2OK);
    assert_eq!(fmu.exit_initialization(), fmi2OK);
    fmu
}

/// u1, u2, x_c at every knot of the reference, stepping `substeps` steps per knot with the
/// inputs on the reference's piecewise-linear ramps.
fn run(fmu: &Fmu, substeps: usize) -> Vec<[f64; 4]> {
    let knots = (T_END / H).round() as usize;
    let h = H / substeps as f64;
    let mut out = Vec::new();
    for k in 0..=knots {
        let t0 = k as f64 * H;
        let y0 = measured(t0);
        let y1 = measured((k + 1) as f64 * H);
        let slope = [(y1[0] - y0[0]) / H, (y1[1] - y0[1]) / H];
        for i in 0..substeps {
            let t = t0 + i as f64 * h;
            let dt = t - t0;
            fmu.set_reals(&["x_b", "phi"], &[y0[0] + slope[0] * dt, y0[1] + slope[1] * dt]);
            fmu.set_rates(&["x_b", "phi"], &slope);
            if i == 0 {
                let u = fmu.reals(&["u1", "u2", "xc_1", "xc_2"]);
                out.push([u[0], u[1], u[2], u[3]]);
            }
            if k == knots {
                break;
            }
            assert_eq!(fmu.step(t, h), fmi2OK, "{}", fmu.last_message());
        }
    }
    out
}

/// Largest difference to the reference columns, relative to each column's peak.
fn worst(run: &[[f64; 4]], table: &Table, suffix: &str) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, name) in ["u1", "u2", "x1", "x2"].iter().enumerate() {
        let reference = table.column(&format!("{name}_{suffix}"));
        assert_eq!(reference.len(), run.len());
        let scale = peak(&reference);
        let error = run.iter().zip(&reference).map(|(r, v)| (r[i] - v).abs()).fold(0.0, f64::max) / scale;
        println!("{suffix} {name}: {error:.2e} of its peak {scale:.4e}");
        worst = worst.max(error);
    }
    worst
}

#[test]
fn the_limited_pi_matches_its_independent_reference() {
    let table = Table::read("tests/reference/saturation/saturated_pi.csv", false);
    for (scheme, suffix) in [(BACK_CALCULATION, "aw"), (CONDITIONAL_INTEGRATION, "ci"), (PLAIN, "plain")] {
        let fmu = limited_pi(scheme);
        let trace = run(&fmu, 1);
        assert!(worst(&trace, &table, suffix) < 1e-9, "{suffix}");
        // the limits hold and are reached
        assert!(trace.iter().all(|u| u[0].abs() <= 800.0 && u[1].abs() <= 300.0));
        assert!(trace.iter().any(|u| u[0] == -800.0) && trace.iter().any(|u| u[1] == -300.0));
    }
    // back-calculation keeps the integrators where the clamped outputs are: its u1 leaves the
    // limit 0.55 s before plain saturation's (3.746 s against 4.299 s in the reference)
    let release = |column: &str| {
        let (t, u) = (table.column("time"), table.column(column));
        (1..t.len()).find(|k| u[*k - 1] == -800.0 && u[*k] > -800.0).map(|k| t[k]).unwrap()
    };
    assert!(release("u1_aw") < release("u1_plain") - 0.5);
}

#[test]
fn the_limited_answer_does_not_depend_on_the_step() {
    let coarse = run(&limited_pi(BACK_CALCULATION), 1);
    let fine = run(&limited_pi(BACK_CALCULATION), 10);
    let scale = coarse.iter().fold([0.0f64; 4], |m, r| [0, 1, 2, 3].map(|i| m[i].max(r[i].abs())));
    let error = coarse
        .iter()
        .zip(&fine)
        .flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs() / scale[i]))
        .fold(0.0, f64::max);
    println!("10 ms vs 1 ms steps: {error:.2e} of peak");
    assert!(error < 1e-10, "{error}");
}

#[test]
fn every_controller_clamps_its_outputs_and_is_unchanged_without_a_limit() {
    let limited_controllers: Vec<_> = MODELS.iter().filter(|e| e.info.index_of("u1_max").is_some()).collect();
    // The seven paper controllers, LQR and Skyhook (UKF_STC's sampled law has no output limit).
    assert_eq!(limited_controllers.len(), 9);
    for entry in limited_controllers {
        let info = entry.info;
        let inputs: Vec<&str> = info.inputs.iter().map(|i| info.variables[*i].name).collect();
        let drive = |fmu: &Fmu, k: usize| {
            let t = k as f64 * 1e-3;
            let values: Vec<f64> = (0..inputs.len()).map(|i| 2e-3 * ((i + 1) as f64 * 5.0 * t).sin() + 1e-3).collect();
            fmu.set_reals(&inputs, &values);
        };
        let unlimited = Fmu::initialized(info, &[], &[]);
        let default_off = Fmu::initialized(info, &[("u1_max", 1.0), ("tracking_time", 3.0)], &[]);
        let limited = Fmu::initialized(info, &[("u1_max", 50.0), ("u2_max", 20.0)], &[("limit_output", true)]);
        let mut clamped = [false; 2];
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            for fmu in [&unlimited, &default_off, &limited] {
                drive(fmu, k);
            }
            let u = unlimited.reals(&["u1", "u2"]);
            // limit_output = false: bit for bit the unlimited controller, whatever the limits
            assert_eq!(
                u.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                default_off.reals(&["u1", "u2"]).iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{} at step {k}",
                info.model_identifier
            );
            let v = limited.reals(&["u1", "u2"]);
            assert!(v[0].abs() <= 50.0 && v[1].abs() <= 20.0, "{}: {v:?}", info.model_identifier);
            clamped[0] |= v[0].abs() == 50.0;
            clamped[1] |= v[1].abs() == 20.0;
            for fmu in [&unlimited, &default_off, &limited] {
                assert_eq!(fmu.step(t, 1e-3), fmi2OK, "{}: {}", info.model_identifier, fmu.last_message());
            }
        }
        assert!(clamped[0] && clamped[1], "{}: the test drives both outputs to their limits", info.model_identifier);
    }
}

#[test]
fn back_calculation_acts_on_the_integrators_of_the_pi_and_pid_designs_only() {
    use halfcar_fmu::design::{centralized_pi, pid, state_feedback};
    use halfcar_fmu::halfcar::HalfCarParameters;
    let plant = HalfCarParameters::default().matrices().system;
    let pi = centralized_pi::controller(&centralized_pi::printed_gains(), &plant).expect("the printed PI");
    assert_eq!(integrator_states(pi.system.a()), vec![0, 1]);
    let l = back_calculation_gain(&pi, 0.05).expect("two integrators");
    // C_I L = I / T_t: clamping one output pulls its own integral part only
    let c_l = pi.system.c() * &l;
    for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
        let expected = if i == j { 1.0 / 0.05 } else { 0.0 };
        assert!((c_l[(i, j)] - expected).abs() < 1e-9, "{c_l}");
    }
    let d = pid::decentralized(&plant, 1.0, 5.0, 2000.0, 200.0, 200.0).unwrap();
    assert_eq!(integrator_states(d.controller.system.a()), vec![0, 2], "the PIDs' integral states");
    let sf = state_feedback::design(&plant, state_feedback::outer_gains(10.0)).unwrap();
    assert!(back_calculation_gain(&sf, 0.05).is_some());
}

#[test]
fn nonsense_limits_are_refused_with_the_reason() {
    let fmu = Fmu::new(&generated::centralizedpi::INFO, fmi2CoSimulation);
    fmu.setup(&[], &[]);
    for (name, value) in [("u1_max", 0.0), ("u2_max", -5.0), ("tracking_time", 0.0), ("u1_max", f64::NAN)] {
        assert_eq!(fmu.set_real(name, value), fmi2Error, "{name} = {value}");
        let message = fmu.last_message();
        assert!(
            message.contains(name) && (message.contains("out of range") || message.contains("not finite")),
            "{message}"
        );
    }
}

/// A 20 mm level step of the body (x_b_ref from 1 s) on the honest plant (unilateral tyres,
/// travel limits, saturating actuators; no bump), DecentralizedPIStateFeedback limited to 1 kN
/// per axle, 1e-4 s steps: (overshoot of x_b above the reference, last time |x_b - x_b_ref|
/// exceeds 2 % of the step).
fn level_step(scheme: Option<i32>) -> (f64, f64) {
    let plant = Fmu::initialized(
        &generated::halfcar::INFO,
        &[("bump_height", 0.0)],
        &[("unilateral_tyres", true), ("travel_limits", true), ("actuator_saturation", true)],
    );
    let controller = Fmu::new(&generated::decentralizedpistatefeedback::INFO, fmi2CoSimulation);
    match scheme {
        Some(scheme) => {
            controller.setup(&[("u1_max", 1000.0), ("u2_max", 1000.0)], &[("limit_output", true)]);
            assert_eq!(controller.set_integer("anti_windup", scheme), fmi2OK);
        }
        None => controller.setup(&[], &[]),
    }
    assert_eq!(controller.exit_initialization(), fmi2OK);
    let measured = ["x_f", "v_f", "x_r", "v_r", "phi", "phi_dot", "x_b", "v_b"];
    let (h, target) = (1e-4, 0.02);
    let (mut overshoot, mut settled_at) = (f64::NEG_INFINITY, 0.0);
    for k in 0..=60_000 {
        let t = k as f64 * h;
        controller.set_reals(&measured, &plant.reals(&measured));
        let reference = if t >= 1.0 { target } else { 0.0 };
        controller.set_reals(&["x_b_ref"], &[reference]);
        plant.set_reals(&["u1", "u2"], &controller.reals(&["u1", "u2"]));
        let error = plant.real("x_b") - reference;
        if t >= 1.0 {
            overshoot = overshoot.max(error);
            if error.abs() > 0.02 * target {
                settled_at = t;
            }
        }
        assert_eq!(plant.step(t, h), fmi2OK, "{}", plant.last_message());
        assert_eq!(controller.step(t, h), fmi2OK, "{}", controller.last_message());
    }
    (overshoot, settled_at)
}

#[test]
fn anti_windup_takes_the_overshoot_out_of_a_saturated_level_step() {
    let (plain_overshoot, plain_settled) = level_step(Some(PLAIN));
    let (bc_overshoot, bc_settled) = level_step(Some(BACK_CALCULATION));
    let (ci_overshoot, ci_settled) = level_step(Some(CONDITIONAL_INTEGRATION));
    for (name, (overshoot, settled)) in [
        ("plain saturation", (plain_overshoot, plain_settled)),
        ("back-calculation", (bc_overshoot, bc_settled)),
        ("conditional integration", (ci_overshoot, ci_settled)),
    ] {
        println!("{name}: overshoot {:.4} mm, settled at {settled:.3} s", overshoot * 1e3);
    }
    // the integrators wind up while 1 kN lifts the body: 8.7 mm overshoot, settled at 1.98 s
    assert!(plain_overshoot > 5e-3, "{plain_overshoot}");
    // back-calculation (T_t = 0.1 s): 1.2 mm, 1.73 s; conditional integration: 2.4 mm, 1.83 s
    assert!(bc_overshoot < 0.25 * plain_overshoot && bc_settled < plain_settled - 0.2);
    assert!(ci_overshoot < 0.5 * plain_overshoot && ci_settled < plain_settled);
    // the unlimited controller (the plant's 10.6 kN apply) overshoots by 5.0 mm: its own design's
    let (free_overshoot, _) = level_step(None);
    println!("unlimited: overshoot {:.4} mm", free_overshoot * 1e3);
    assert!(bc_overshoot < free_overshoot && free_overshoot < plain_overshoot);
}
