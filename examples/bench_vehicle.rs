//! Cost of one exact step of the honest half car (`halfcar_fmu::halfcar::physical`) beside the linear
//! plant's (`HalfCarModel::do_step`). Not a test: wall times depend on the machine and its load.
//!
//! ```text
//! cargo run --release --example bench_vehicle                 # the table
//! cargo run --release --example bench_vehicle -- linear N      # N repeated steps, for callgrind:
//! cargo run --release --example bench_vehicle -- no-switch N   #   valgrind --tool=callgrind
//! cargo run --release --example bench_vehicle -- switch N      #   target/release/examples/bench_vehicle ...
//! ```
//!
//! `no-switch` repeats a 1 ms step of the honest vehicle (unilateral tyres, travel limits) from a
//! state at rest before the bump; `switch` repeats the 1 ms step that holds the rear tyre's
//! lift-off at 30 km/h (after the first repetition its restart transition is cached).

use halfcar_fmu::fmi2::variables::Values;
use halfcar_fmu::generated::halfcar::{self as vr, VARIABLES};
use halfcar_fmu::halfcar::physical::{PhysicalHalfCar, TyreContact, VehicleInputs, VehicleOptions};
use halfcar_fmu::halfcar::{HalfCarModel, HalfCarParameters, RoadBump};
use halfcar_fmu::model::Model;
use halfcar_fmu::pwa::PwaSettings;
use std::time::Instant;

const STEP: f64 = 1e-3;

fn honest(speed: f64, options: VehicleOptions) -> PhysicalHalfCar {
    let p = HalfCarParameters::default();
    let bump = RoadBump::new(0.1, 0.5, speed, 3.0, p.b1 + p.b2, true);
    PhysicalHalfCar::new(p, options, bump, PwaSettings::default()).expect("valid vehicle")
}

fn open_loop_options() -> VehicleOptions {
    VehicleOptions { tyre_contact: TyreContact::Unilateral, travel_limits: true, ..VehicleOptions::default() }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Mean and median time of each 1 ms step of a 0..end run (first step, with its matrix
/// exponentials, excluded), split by whether the step held a switch.
fn timed_run(mut car: PhysicalHalfCar, end: f64) -> (Vec<f64>, Vec<f64>) {
    let u = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    let (mut quiet, mut switching) = (Vec::new(), Vec::new());
    let steps = (end / STEP).round() as usize;
    for k in 0..steps {
        let t = k as f64 * STEP;
        let started = Instant::now();
        let switched = !car.step(t, STEP, &u).expect("step").is_empty();
        let elapsed = started.elapsed().as_secs_f64() * 1e6;
        if k > 0 {
            if switched { &mut switching } else { &mut quiet }.push(elapsed);
        }
    }
    (quiet, switching)
}

fn linear_run(end: f64, speed: f64) -> Vec<f64> {
    let mut values = Values::new(VARIABLES);
    values.set_real(vr::SPEED, speed);
    let mut model = HalfCarModel::default();
    model.initialize(&mut values).expect("valid plant");
    let steps = (end / STEP).round() as usize;
    let mut times = Vec::new();
    for k in 0..steps {
        let started = Instant::now();
        model.do_step(k as f64 * STEP, STEP, &values).expect("step");
        if k > 0 {
            times.push(started.elapsed().as_secs_f64() * 1e6);
        }
    }
    times
}

/// The state 0.5 ms before the rear lift-off at 30 km/h, and that time.
fn before_lift_off() -> (PhysicalHalfCar, f64) {
    let mut car = honest(30.0 / 3.6, open_loop_options());
    let u = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    let mut probe = car.clone();
    let mut t = 0.0;
    let lift_off = loop {
        let events = probe.step(t, STEP, &u).expect("step").to_vec();
        if let Some(e) = events.iter().find(|e| e.entered) {
            break e.time;
        }
        t += STEP;
    };
    car.step(0.0, lift_off - 0.5e-3, &u).expect("step");
    (car, lift_off - 0.5e-3)
}

fn repeat(mode: &str, count: usize) {
    let u = VehicleInputs::held(0.0, [0.0; 2], [0.0; 2]);
    match mode {
        "linear" => {
            let mut values = Values::new(VARIABLES);
            let mut model = HalfCarModel::default();
            model.initialize(&mut values).expect("valid plant");
            for _ in 0..count {
                model.set_states(&[0.0; 10]).expect("states");
                model.do_step(1.0, STEP, &values).expect("step");
            }
        }
        "no-switch" => {
            let mut car = honest(30.0 / 3.6, open_loop_options());
            for _ in 0..count {
                car.set_states(&[0.0; 8]).expect("states");
                car.step(1.0, STEP, &u).expect("step");
            }
        }
        "switch" => {
            let (mut car, t) = before_lift_off();
            let x = car.states().to_vec();
            for _ in 0..count {
                car.set_states(&x).expect("states");
                // the restored state is in contact again at the step start, then lifts off inside
                let events = car.step(t, STEP, &u).expect("step");
                assert!(events.iter().any(|e| e.entered && e.time > t));
            }
        }
        other => panic!("unknown mode {other}: linear, no-switch or switch"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 3 {
        repeat(&args[1], args[2].parse().expect("a count"));
        return;
    }
    println!("one exact step of h = 1 ms (wall time, µs; mean / median; first step excluded)\n");
    println!("| model | steps | mean | median |");
    println!("| --- | --- | --- | --- |");
    let row = |name: &str, t: &[f64]| {
        let mean = t.iter().sum::<f64>() / t.len() as f64;
        println!("| {name} | {} | {mean:.2} | {:.2} |", t.len(), median(t.to_vec()));
    };
    row("linear HalfCar, 60 km/h bump", &linear_run(10.0, 60.0 / 3.6));
    let (quiet, _) = timed_run(honest(60.0 / 3.6, VehicleOptions::default()), 10.0);
    row("honest vehicle, every option off, 60 km/h", &quiet);
    let (quiet, switching) = timed_run(honest(30.0 / 3.6, open_loop_options()), 8.0);
    row("honest, tyres + travel limits, 30 km/h: steps without a switch", &quiet);
    row("  the same run: steps with a switch inside", &switching);
    let (quiet, switching) = timed_run(honest(30.0 / 3.6, VehicleOptions::honest()), 8.0);
    row("honest, every option on, 30 km/h: steps without a switch", &quiet);
    row("  the same run: steps with a switch inside", &switching);
    let repeated = |mode: &str| {
        let count = 20_000;
        let started = Instant::now();
        repeat(mode, count);
        started.elapsed().as_secs_f64() * 1e6 / count as f64
    };
    println!("\nthe same step repeated 20000 times (µs per step, incl. set_states):");
    println!("  linear plant at rest: {:.2}", repeated("linear"));
    println!("  honest, no switch: {:.2}", repeated("no-switch"));
    println!("  honest, one switch (restart transition cached): {:.2}", repeated("switch"));
}
