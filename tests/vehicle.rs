//! The physically honest half car (`halfcar_fmu::halfcar::physical`) against its independent Python
//! reference (`tests/reference/vehicle/`), its independence of the step, its identity with the
//! linear plant when every option is off, and its refusals.

use halfcar_fmu::fmi2::variables::Values;
use halfcar_fmu::generated::halfcar::{self as vr, VARIABLES};
use halfcar_fmu::halfcar::physical::{PhysicalHalfCar, Surface, TyreContact, VehicleInputs, VehicleOptions};
use halfcar_fmu::halfcar::{HalfCarModel, HalfCarParameters, RoadBump};
use halfcar_fmu::model::Model;
use halfcar_fmu::pwa::{AffineDynamics, Event, Exosystem, Mode, PiecewiseAffine, PwaSettings, PwaStepper};
use nalgebra::DMatrix;
use serde_json::Value;
use std::collections::HashMap;

const REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/vehicle");

struct Table {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(name: &str) -> Table {
        let text = std::fs::read_to_string(format!("{REFERENCE}/{name}.csv")).expect("reference trace");
        let mut lines = text.lines();
        let columns = lines.next().unwrap().split(',').enumerate().map(|(i, c)| (c.to_string(), i)).collect();
        let rows = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        Table { columns, rows }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let c = self.columns[name];
        self.rows.iter().map(|r| r[c]).collect()
    }
}

fn reference() -> Value {
    serde_json::from_str(&std::fs::read_to_string(format!("{REFERENCE}/events.json")).unwrap()).unwrap()
}

/// The scenario's vehicle, built from its description in events.json.
fn vehicle(scenario: &Value, settings: PwaSettings) -> PhysicalHalfCar {
    let surfaces: Vec<&str> = scenario["surfaces"].as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect();
    let options = VehicleOptions {
        tyre_contact: if surfaces.contains(&"tyre_front") { TyreContact::Unilateral } else { TyreContact::Linear },
        travel_limits: surfaces.contains(&"compression_front"),
        actuator_saturation: surfaces.contains(&"upper_front"),
        actuator_lag: scenario["lag"].as_bool().unwrap(),
        ..VehicleOptions::default()
    };
    let p = HalfCarParameters::default();
    let f = |k: &str| scenario[k].as_f64().unwrap();
    let bump = RoadBump::new(f("bump_height"), f("bump_length"), f("speed"), f("bump_time"), p.b1 + p.b2, true);
    PhysicalHalfCar::new(p, options, bump, settings).unwrap()
}

/// The command piece in force at `time` (right-continuous) as held-or-ramped inputs.
fn inputs(scenario: &Value, time: f64) -> VehicleInputs {
    let mut current = VehicleInputs::held(time, [0.0; 2], [0.0; 2]);
    for piece in scenario["commands"].as_array().unwrap() {
        let f = |k: &str| piece[k].as_f64().unwrap();
        if f("time") <= time + 1e-9 {
            let dt = time - f("time");
            current.force = [f("u1") + f("u1_rate") * dt, f("u2") + f("u2_rate") * dt];
            current.force_rate = [f("u1_rate"), f("u2_rate")];
        }
    }
    current
}

struct Run {
    /// Samples every `every` steps: (time, states).
    samples: Vec<(f64, Vec<f64>)>,
    events: Vec<(f64, &'static str, bool)>,
    tyre_force: Vec<[f64; 2]>,
    bump_stop_force: Vec<[f64; 2]>,
}

fn run(scenario: &Value, step: f64, every: usize, settings: PwaSettings) -> Run {
    let mut car = vehicle(scenario, settings);
    let steps = (scenario["t_end"].as_f64().unwrap() / step).round() as usize;
    let mut out = Run {
        samples: vec![(0.0, car.states().to_vec())],
        events: Vec::new(),
        tyre_force: Vec::new(),
        bump_stop_force: Vec::new(),
    };
    let seen = car.observe(0.0, &inputs(scenario, 0.0));
    out.tyre_force.push(seen.tyre_force);
    out.bump_stop_force.push(seen.bump_stop_force);
    for k in 0..steps {
        let (t, t_next) = (k as f64 * step, (k + 1) as f64 * step);
        let u = inputs(scenario, t);
        let events: Vec<Event> = car.step(t, t_next - t, &u).unwrap().to_vec();
        for e in events {
            out.events.push((e.time, car.surfaces()[e.surface].name(), e.entered));
        }
        if (k + 1) % every == 0 {
            out.samples.push((t_next, car.states().to_vec()));
            let seen = car.observe(t_next, &u);
            out.tyre_force.push(seen.tyre_force);
            out.bump_stop_force.push(seen.bump_stop_force);
        }
    }
    out
}

fn peak(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Every column against the reference within `tolerance` of its peak; returns the worst ratio.
fn compare(name: &str, run: &Run, table: &Table, columns: &[(&str, usize)], tolerance: f64) -> f64 {
    assert_eq!(run.samples.len(), table.rows.len(), "{name}: one sample per reference row");
    let mut worst: f64 = 0.0;
    for (column, index) in columns {
        let reference = table.column(column);
        let scale = peak(&reference);
        for (k, (time, x)) in run.samples.iter().enumerate() {
            let error = (x[*index] - reference[k]).abs() / scale;
            assert!((time - table.rows[k][0]).abs() < 1e-9);
            assert!(
                error <= tolerance,
                "{name} {column} at t = {time}: {} vs reference {} ({error:.2e} of peak)",
                x[*index],
                reference[k]
            );
            worst = worst.max(error);
        }
    }
    worst
}

fn compare_events(name: &str, run: &Run, scenario: &Value, tolerance: f64) -> f64 {
    let expected: Vec<(f64, String, bool)> = scenario["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (e["time"].as_f64().unwrap(), e["surface"].as_str().unwrap().to_string(), e["entered"].as_bool().unwrap())
        })
        .collect();
    let got: Vec<(String, bool)> = run.events.iter().map(|(_, s, e)| (s.to_string(), *e)).collect();
    let want: Vec<(String, bool)> = expected.iter().map(|(_, s, e)| (s.clone(), *e)).collect();
    assert_eq!(got, want, "{name}: the sequence of switches");
    let mut worst: f64 = 0.0;
    for ((t, s, _), (t_ref, _, _)) in run.events.iter().zip(&expected) {
        assert!((t - t_ref).abs() <= tolerance, "{name}: {s} at {t} s, reference {t_ref} s");
        worst = worst.max((t - t_ref).abs());
    }
    worst
}

const X_F: usize = 0;
const PHI: usize = 4;
const X_B: usize = 6;

#[test]
fn the_honest_open_loop_matches_the_reference() {
    let all = reference();
    let scenario = &all["scenarios"]["open_loop_30kmh"];
    let table = Table::read("open_loop_30kmh");
    let result = run(scenario, 1e-3, 1, PwaSettings::default());
    let worst = compare("open loop", &result, &table, &[("x_b", X_B), ("phi", PHI), ("x_f", X_F)], 1e-6);
    let dt = compare_events("open loop", &result, scenario, 1e-6);
    // the run shows a lift-off and a touch-down of the rear tyre and the front bump stop
    assert!(
        result.events.iter().any(|e| e.1 == "tyre_rear" && e.2)
            && result.events.iter().any(|e| e.1 == "tyre_rear" && !e.2)
    );
    assert!(result.events.iter().any(|e| e.1 == "compression_front" && e.2));
    // the forces the FMU will show, against the reference's
    for (column, axle, forces) in [
        ("tyre_force_rear", 1, &result.tyre_force),
        ("tyre_force_front", 0, &result.tyre_force),
        ("bump_stop_force_front", 0, &result.bump_stop_force),
    ] {
        let reference = table.column(column);
        let scale = peak(&reference);
        for (k, f) in forces.iter().enumerate() {
            assert!(
                (f[axle] - reference[k]).abs() <= 1e-6 * scale,
                "{column} at row {k}: {} vs {}",
                f[axle],
                reference[k]
            );
        }
    }
    println!("open loop: worst {worst:.2e} of peak, event times within {dt:.2e} s");
}

#[test]
fn saturated_lagged_actuators_match_the_reference() {
    let all = reference();
    let scenario = &all["scenarios"]["actuators"];
    let table = Table::read("actuators");
    let result = run(scenario, 1e-3, 1, PwaSettings::default());
    let columns = [("x_b", X_B), ("phi", PHI), ("x_f", X_F), ("f_1", 8), ("f_2", 9)];
    let worst = compare("actuators", &result, &table, &columns, 1e-6);
    let dt = compare_events("actuators", &result, scenario, 1e-6);
    // the ramp crosses the limits inside steps, at 2 + 1/6 s and 2 + 5/6 s
    for (surface, time) in [("upper_front", 2.0 + 1.0 / 6.0), ("lower_front", 2.0 + 5.0 / 6.0)] {
        let e = result.events.iter().find(|e| e.1 == surface && (e.0 - time).abs() < 1e-6).unwrap();
        assert!((e.0 - time).abs() < 1e-11, "{surface} at {} s", e.0);
    }
    println!("actuators: worst {worst:.2e} of peak, event times within {dt:.2e} s");
}

#[test]
fn the_answer_does_not_depend_on_the_step() {
    let all = reference();
    let scenario = &all["scenarios"]["open_loop_30kmh"];
    let coarse = run(scenario, 1e-2, 1, PwaSettings::default());
    let fine = run(scenario, 1e-4, 100, PwaSettings::default());
    assert_eq!(coarse.samples.len(), fine.samples.len());
    for (index, name) in [(X_B, "x_b"), (PHI, "phi"), (X_F, "x_f")] {
        let scale = peak(&fine.samples.iter().map(|s| s.1[index]).collect::<Vec<_>>());
        let worst =
            coarse.samples.iter().zip(&fine.samples).map(|(a, b)| (a.1[index] - b.1[index]).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-9 * scale, "{name}: 10 ms and 0.1 ms steps differ by {:.2e} of the peak", worst / scale);
        println!("{name}: 10 ms vs 0.1 ms steps: {:.2e} of peak", worst / scale);
    }
    let peak_coarse = peak(&coarse.samples.iter().map(|s| s.1[X_B]).collect::<Vec<_>>());
    let peak_fine = peak(&fine.samples.iter().map(|s| s.1[X_B]).collect::<Vec<_>>());
    assert!((peak_coarse - peak_fine).abs() <= 1e-9 * peak_fine, "{peak_coarse} vs {peak_fine}");
    // the lift-off is inside the run, at the same instant for both steps
    assert_eq!(coarse.events.len(), fine.events.len());
    let lift_off = |r: &Run| r.events.iter().find(|e| e.1 == "tyre_rear" && e.2).map(|e| e.0).unwrap();
    assert!((lift_off(&coarse) - lift_off(&fine)).abs() < 1e-10, "{} vs {}", lift_off(&coarse), lift_off(&fine));
}

#[test]
fn with_every_option_off_it_is_the_linear_plant_bit_for_bit() {
    let mut values = Values::new(VARIABLES);
    let mut linear = HalfCarModel::default();
    linear.initialize(&mut values).unwrap();
    let p = HalfCarParameters::default();
    let f = |name: usize| values.real(name);
    let bump = RoadBump::new(f(vr::BUMP_HEIGHT), f(vr::BUMP_LENGTH), f(vr::SPEED), f(vr::BUMP_TIME), p.b1 + p.b2, true);
    let mut honest = PhysicalHalfCar::new(p, VehicleOptions::default(), bump, PwaSettings::default()).unwrap();
    assert!(honest.surfaces().is_empty());
    // steps of several lengths (some straddle the bump's breakpoints) with ramped inputs
    let mut t = 2.9;
    // the FMU's two actuator-lag states stay 0 without the lag
    linear.set_states(&[1e-3, -2e-2, 3e-4, 1e-2, -1e-3, 2e-2, 5e-3, -3e-2, 0.0, 0.0]).unwrap();
    honest.set_states(&linear.states()[..8]).unwrap();
    for k in 0..2000 {
        let h = [1e-3, 3.7e-3, 1e-4, 2.5e-2][k % 4];
        let u = [300.0 * (k as f64 * 0.1).sin(), -200.0 + k as f64];
        let rate = [1e4 * (k as f64 * 0.3).cos(), -5e3];
        let road = [1e-3 * (k % 7) as f64, -2e-3];
        let road_rate = [0.05, -0.02 * (k % 3) as f64];
        for (i, name) in [vr::U1, vr::U2].into_iter().enumerate() {
            values.set_real(name, u[i]);
            values.set_rate(name, rate[i]);
        }
        for (i, name) in [vr::ROAD_FRONT, vr::ROAD_REAR].into_iter().enumerate() {
            values.set_real(name, road[i]);
            values.set_rate(name, road_rate[i]);
        }
        linear.do_step(t, h, &values).unwrap();
        let inputs = VehicleInputs { time: t, force: u, force_rate: rate, road, road_rate };
        assert!(honest.step(t, h, &inputs).unwrap().is_empty());
        assert_eq!(linear.states()[8..], [0.0, 0.0]);
        for (i, (a, b)) in linear.states().iter().zip(honest.states()).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "step {k} at t = {t}: state {i} {a} vs {b}");
        }
        t += h;
    }
    assert!(linear.states()[X_F].abs() > 1e-4, "the run must have moved the plant");
}

/// x' = -1 above x = 0, +1 below: the state slides along the surface once it reaches it.
struct Relay;

impl PiecewiseAffine for Relay {
    fn state_count(&self) -> usize {
        1
    }
    fn exo_count(&self) -> usize {
        1
    }
    fn surface_count(&self) -> usize {
        1
    }
    fn surface_name(&self, _surface: usize) -> String {
        "relay".into()
    }
    fn dynamics(&self, mode: Mode, _phase: u64) -> AffineDynamics {
        let rate = if mode & 1 == 1 { -1.0 } else { 1.0 };
        AffineDynamics { a: DMatrix::zeros(1, 1), g: DMatrix::from_element(1, 1, rate), s: DMatrix::zeros(1, 1) }
    }
    fn indicator_rows(&self, _phase: u64) -> DMatrix<f64> {
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0])
    }
}

struct One;

impl Exosystem for One {
    fn value(&self, _time: f64, out: &mut [f64]) {
        out.fill(1.0);
    }
    fn phase(&self, _from: f64, _to: f64) -> u64 {
        0
    }
    fn breakpoints(&self, _from: f64, _to: f64, _out: &mut Vec<f64>) {}
}

#[test]
fn a_chattering_surface_ends_in_an_error_not_a_hang() {
    let mut stepper = PwaStepper::new(PwaSettings { max_switches: 50, ..PwaSettings::default() }).unwrap();
    let (mut x, mut mode, mut events) = ([0.25], 1, Vec::new());
    // reaches the surface at 0.25 s, then switches every ~1e-12 s
    let started = std::time::Instant::now();
    let error = stepper.step(&Relay, &One, 0.0, 1.0, &mut x, &mut mode, &mut events).unwrap_err();
    assert!(error.contains("more than 50 mode switches") && error.contains("relay"), "{error}");
    assert!(started.elapsed().as_secs_f64() < 5.0);
    assert_eq!((x, mode, events.len()), ([0.25], 1, 0), "a refused step changes nothing");
    // the same system up to the surface is fine
    stepper.step(&Relay, &One, 0.0, 0.2, &mut x, &mut mode, &mut events).unwrap();
    assert!((x[0] - 0.05).abs() < 1e-15 && events.is_empty());

    // the vehicle: two switches inside one step with at most one allowed
    let all = reference();
    let scenario = &all["scenarios"]["open_loop_30kmh"];
    let mut car = vehicle(scenario, PwaSettings { max_switches: 1, ..PwaSettings::default() });
    let u = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    car.step(0.0, 3.0, &u).unwrap();
    let before = car.states().to_vec();
    let error = car.step(3.0, 1.0, &u).unwrap_err();
    assert!(error.contains("more than 1 mode switches"), "{error}");
    assert_eq!(car.states(), &before[..]);
}

#[test]
fn nonsense_is_refused_with_the_reason() {
    let p = HalfCarParameters::default();
    let bump = RoadBump::new(0.1, 0.5, 10.0, 3.0, p.b1 + p.b2, true);
    let build =
        |options: VehicleOptions| PhysicalHalfCar::new(p.clone(), options, bump.clone(), PwaSettings::default());
    let d = VehicleOptions::honest();
    let cases: Vec<(VehicleOptions, &str)> = vec![
        (
            VehicleOptions {
                front: halfcar_fmu::halfcar::physical::AxleLimits { clearance_compression: -0.01, ..d.front.clone() },
                ..d.clone()
            },
            "clearance_compression_front = -0.01 m",
        ),
        (
            VehicleOptions {
                rear: halfcar_fmu::halfcar::physical::AxleLimits { clearance_extension: f64::NAN, ..d.rear.clone() },
                ..d.clone()
            },
            "clearance_extension_rear = NaN",
        ),
        (
            VehicleOptions {
                front: halfcar_fmu::halfcar::physical::AxleLimits { force_limit: 0.0, ..d.front.clone() },
                ..d.clone()
            },
            "force_limit_front = 0 N",
        ),
        (
            VehicleOptions {
                rear: halfcar_fmu::halfcar::physical::AxleLimits { force_limit: -5.0, ..d.rear.clone() },
                ..d.clone()
            },
            "force_limit_rear = -5 N",
        ),
        (
            VehicleOptions {
                rear: halfcar_fmu::halfcar::physical::AxleLimits { bump_stop_stiffness: -1.0, ..d.rear.clone() },
                ..d.clone()
            },
            "bump_stop_stiffness_rear = -1 N/m",
        ),
        (VehicleOptions { actuator_time_constant: 0.0, ..d.clone() }, "actuator_time_constant = 0 s"),
        (VehicleOptions { gravity: f64::INFINITY, ..d.clone() }, "gravity = inf"),
    ];
    for (options, reason) in cases {
        let error = build(options).unwrap_err();
        assert!(error.contains(reason) && error.contains("out of range"), "{error} should say {reason}");
    }
    let error = PhysicalHalfCar::new(
        HalfCarParameters { k_tr: 0.0, ..p.clone() },
        d.clone(),
        bump.clone(),
        PwaSettings::default(),
    )
    .unwrap_err();
    assert!(error.contains("k_tr = 0") && error.contains("unilateral"), "{error}");
    let error = PhysicalHalfCar::new(
        HalfCarParameters { m_b: f64::NAN, ..p.clone() },
        d.clone(),
        bump.clone(),
        PwaSettings::default(),
    )
    .unwrap_err();
    assert!(error.contains("m_b = NaN"), "{error}");
    let error = PwaStepper::new(PwaSettings { time_tolerance: -1.0, ..PwaSettings::default() }).unwrap_err();
    assert!(error.contains("time_tolerance = -1 s"), "{error}");

    let mut car = build(d).unwrap();
    let states = car.states().to_vec();
    let held = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    for (time, step, inputs, reason) in [
        (0.0, f64::NAN, held.clone(), "finite"),
        (0.0, -1e-3, held.clone(), "the step > 0"),
        (0.0, 1e-3, VehicleInputs::held(0.0, [f64::NAN, 0.0], [0.0; 2]), "the inputs must be finite"),
    ] {
        let error = car.step(time, step, &inputs).unwrap_err();
        assert!(error.contains(reason), "{error} should say {reason}");
        assert_eq!(car.states(), &states[..]);
    }
    assert!(car.set_states(&[0.0; 8]).unwrap_err().contains("8 states given, the vehicle has 10"));
    assert!(car.set_states(&[f64::NAN; 10]).unwrap_err().contains("finite"));
    assert!(car.event_indicators(0.0, &[0.0; 3], &held).unwrap_err().contains("3 states given"));
    assert!(car.derivatives(0.0, &[0.0; 3], &held, 0).unwrap_err().contains("3 states given"));
}

#[test]
fn model_exchange_sees_the_same_events_and_rates() {
    let all = reference();
    let scenario = &all["scenarios"]["open_loop_30kmh"];
    let lift_off = scenario["events"].as_array().unwrap().iter().find(|e| e["surface"] == "tyre_rear").unwrap()["time"]
        .as_f64()
        .unwrap();
    let mut car = vehicle(scenario, PwaSettings::default());
    let u = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    // just before the lift-off: in contact, indicator < 0; just after: > 0
    car.step(0.0, lift_off - 1e-6, &u).unwrap();
    let rear = car.surfaces().iter().position(|s| *s == Surface::TyreRear).unwrap();
    let before = car.event_indicators(lift_off - 1e-6, car.states(), &u).unwrap()[rear];
    assert!(before < 0.0 && car.observe(lift_off - 1e-6, &u).contact[1]);
    // the right-hand side in the current mode is the exact step's slope
    let x0 = car.states().to_vec();
    let rate = car.derivatives(lift_off - 1e-6, &x0, &u, car.mode()).unwrap();
    let mut probe = car.clone();
    let h = 1e-9;
    probe.step(lift_off - 1e-6, h, &u).unwrap();
    for i in 0..8 {
        let slope = (probe.states()[i] - x0[i]) / h;
        assert!(
            (slope - rate[i]).abs() <= 1e-5 * rate.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
            "state {i}: {slope} vs {}",
            rate[i]
        );
    }
    // past the crossing with the mode held (as an integrator would be), the indicator has changed
    // sign, and the mode update at the event lifts the wheel off
    let mode = car.mode();
    let mut held = car.clone();
    let mut states = held.states().to_vec();
    let mut t = lift_off - 1e-6;
    for _ in 0..20 {
        let r = held.derivatives(t, &states, &u, mode).unwrap();
        for (s, v) in states.iter_mut().zip(&r) {
            *s += 1e-7 * v;
        }
        t += 1e-7;
    }
    assert!(held.event_indicators(t, &states, &u).unwrap()[rear] > 0.0);
    held.set_states(&states).unwrap();
    let events = held.update_mode(t, &u).unwrap();
    assert_eq!(events.len(), 1);
    assert_eq!((held.surfaces()[events[0].surface], events[0].entered), (Surface::TyreRear, true));
    assert!(!held.observe(t, &u).contact[1] && held.observe(t, &u).tyre_force[1] == 0.0);
}

#[test]
fn the_defaults_are_the_ones_the_reference_derived_from_the_sources() {
    let all = reference();
    let d = &all["defaults"];
    let o = VehicleOptions::default();
    let pairs = [
        ("clearance_compression_front", o.front.clearance_compression),
        ("clearance_extension_front", o.front.clearance_extension),
        ("clearance_compression_rear", o.rear.clearance_compression),
        ("clearance_extension_rear", o.rear.clearance_extension),
        ("bump_stop_stiffness_front", o.front.bump_stop_stiffness),
        ("bump_stop_stiffness_rear", o.rear.bump_stop_stiffness),
        ("force_limit_front", o.front.force_limit),
        ("force_limit_rear", o.rear.force_limit),
        ("actuator_time_constant", o.actuator_time_constant),
    ];
    for (name, value) in pairs {
        let reference = d[name].as_f64().unwrap();
        assert!((value - reference).abs() <= 1e-12 * reference, "{name}: {value} vs {reference}");
    }
    assert_eq!(all["gravity"].as_f64().unwrap(), o.gravity);
    let p = HalfCarParameters::default();
    let bump = RoadBump::new(0.1, 0.5, 10.0, 3.0, p.b1 + p.b2, true);
    let car = PhysicalHalfCar::new(p, VehicleOptions::honest(), bump, PwaSettings::default()).unwrap();
    let s = &all["static"];
    for (axle, name) in ["front", "rear"].into_iter().enumerate() {
        let load = s[format!("tyre_load_{name}")].as_f64().unwrap();
        let compression = s[format!("static_compression_{name}")].as_f64().unwrap();
        assert!((car.static_tyre_load()[axle] - load).abs() <= 1e-12 * load);
        assert!((car.static_compression()[axle] - compression).abs() <= 1e-12 * compression);
    }
    // every option off by default
    assert_eq!(
        (o.tyre_contact, o.travel_limits, o.actuator_saturation, o.actuator_lag),
        (TyreContact::Linear, false, false, false)
    );
}
