//! The Road FMU against what it must reproduce: the plant's built-in bump (its road and rates, and
//! the HalfCar traces when the road comes from the Road FMU instead), the ride library's profiles
//! (the rear wheel a wheelbase later, exactly), its refusals, its resources folder and its Model
//! Exchange time events, through the Model trait and through the C ABI.

use halfcar_fmu::design::ride::iso8608::{Iso8608Road, RoadClass};
use halfcar_fmu::design::ride::road::{Profile, TableProfile};
use halfcar_fmu::fmi2::abi::*;
use halfcar_fmu::fmi2::types::*;
use halfcar_fmu::fmi2::variables::{Value, Values};
use halfcar_fmu::generated::{halfcar as pv, road as rv};
use halfcar_fmu::halfcar::parameters::state;
use halfcar_fmu::halfcar::HalfCarModel;
use halfcar_fmu::interface::fmus::profile_kind;
use halfcar_fmu::model::Model;
use halfcar_fmu::road::RoadModel;
use std::ffi::CString;
use std::path::{Path, PathBuf};

mod common;

use common::Fmu;

const RESOURCES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src/interface/resources/Road");

/// A Road model initialized with `set` applied to its default values.
fn road_with(set: impl FnOnce(&mut Values)) -> Result<(RoadModel, Values), String> {
    let mut model = RoadModel::default();
    model.set_resources(Some(Path::new(RESOURCES)));
    let mut values = Values::new(rv::VARIABLES);
    set(&mut values);
    model.initialize(&mut values)?;
    Ok((model, values))
}

/// (road_front, road_rear, their rates) at `t`.
fn road_at(model: &RoadModel, values: &mut Values, t: f64) -> [f64; 4] {
    model.update_outputs(t, values);
    let rate = |vr| model.output_derivative(t, values, vr).expect("a road rate");
    [values.real(rv::ROAD_FRONT), values.real(rv::ROAD_REAR), rate(rv::ROAD_FRONT), rate(rv::ROAD_REAR)]
}

fn plant(bump_height: f64) -> (HalfCarModel, Values) {
    let mut model = HalfCarModel::default();
    let mut values = Values::new(pv::VARIABLES);
    values.set_real(pv::BUMP_HEIGHT, bump_height);
    model.initialize(&mut values).expect("the default plant");
    (model, values)
}

// ---------------------------------------------------------------------------------------------
// The plant's bump
// ---------------------------------------------------------------------------------------------

#[test]
fn road_outputs_and_rates_are_the_plants_built_in_bump() {
    // both FMUs at their defaults: H = 0.1 m, L = 0.5 m, 60 km/h, front wheel on it at 3 s
    let (road, mut r) = road_with(|_| {}).unwrap();
    let (half_car, mut p) = plant(0.1);
    let peak_rate = 0.5 * 0.1 * std::f64::consts::TAU * (60.0 / 3.6) / 0.5;
    let delay = r.real(rv::REAR_DELAY);
    assert_eq!(delay, (1.271 + 1.71299) / (60.0 / 3.6));
    let edges = [3.0, 3.0 + 0.5 / (60.0 / 3.6), 3.0 + delay, 3.0 + delay + 0.5 / (60.0 / 3.6)];
    let times = (0..50_000).map(|k| 2.95 + k as f64 * 6e-6).chain(edges);
    // The two differ by rounding only: the plant's phase is 2 pi v (t - t_b) / L, the Road's
    // 2 pi (v t - v t_b) / L, a few ulp of v t = 53 m apart (1e-13 rad).
    let (mut height_error, mut rate_error) = (0.0f64, 0.0f64);
    for t in times {
        let [front, rear, front_rate, rear_rate] = road_at(&road, &mut r, t);
        half_car.update_outputs(t, &mut p);
        let plant_rate = |vr| half_car.output_derivative(t, &p, vr).unwrap();
        height_error = height_error
            .max((front - p.real(pv::ROAD_HEIGHT_FRONT)).abs())
            .max((rear - p.real(pv::ROAD_HEIGHT_REAR)).abs());
        rate_error = rate_error
            .max((front_rate - plant_rate(pv::ROAD_HEIGHT_FRONT)).abs())
            .max((rear_rate - plant_rate(pv::ROAD_HEIGHT_REAR)).abs());
    }
    eprintln!("Road against the built-in bump: heights {height_error:.1e} m, rates {rate_error:.1e} m/s");
    assert!(height_error <= 1e-13 * 0.1 && rate_error <= 1e-12 * peak_rate, "{height_error:e} m, {rate_error:e} m/s");
}

/// One HalfCar run on the grid `times`: the plant's own bump (`road` None), or the built-in bump
/// off and the Road model's outputs and rates at each communication point passed on as ramps, as
/// a master does with fmi2GetRealOutputDerivatives and fmi2SetRealInputDerivatives. Returns the
/// states and their derivatives at every point after the first.
fn half_car_run(times: &[f64], road: Option<&RoadModel>) -> Vec<([f64; 8], [f64; 8])> {
    let (mut half_car, mut p) = plant(if road.is_some() { 0.0 } else { 0.1 });
    let mut r = Values::new(rv::VARIABLES);
    let mut trace = Vec::with_capacity(times.len());
    for pair in times.windows(2) {
        let (t, h) = (pair[0], pair[1] - pair[0]);
        if let Some(road) = road {
            let [front, rear, front_rate, rear_rate] = road_at(road, &mut r, t);
            p.set(pv::ROAD_FRONT, Value::Real(front));
            p.set(pv::ROAD_REAR, Value::Real(rear));
            p.set_rate(pv::ROAD_FRONT, front_rate);
            p.set_rate(pv::ROAD_REAR, rear_rate);
        }
        half_car.do_step(t, h, &p).unwrap();
        // The plant's eight states (the two of the actuator lag after them stay 0).
        let all = half_car.states().to_vec();
        let mut x = [0.0; 8];
        x.copy_from_slice(&all[..8]);
        // (with the built-in bump: dx/dt at the new point; the Road's run does not use it)
        let mut dx_all = vec![0.0; all.len()];
        half_car.derivatives(pair[1], &all, &p, &mut dx_all);
        let mut dx = [0.0; 8];
        dx.copy_from_slice(&dx_all[..8]);
        trace.push((x, dx));
    }
    trace
}

/// The largest |a - b| of state `i` over two traces, and the peak |a| of it.
fn worst(a: &[([f64; 8], [f64; 8])], b: &[([f64; 8], [f64; 8])], i: usize) -> (f64, f64) {
    let error = a.iter().zip(b).map(|(x, y)| (x.0[i] - y.0[i]).abs()).fold(0.0, f64::max);
    (error, a.iter().map(|x| x.0[i].abs()).fold(0.0, f64::max))
}

/// The ramp from the Road's output and derivative at t_k falls short of the road by
/// e(tau) = r'' tau^2 / 2 + O(tau^3) over a step; its mean over the step is r'' h^2 / 6. The
/// plant is linear and the bump is C1 with zero slope at its ends, so the response to that bias
/// is h^2 / 6 times the second derivative of the response to the road: x_b is low by
/// (h^2/6) a_b(t), phi by (h^2/6) phi''(t), and the zero-mean rest of e adds O(h^3). Hence a step
/// h <= sqrt(6e-9 max|y| / max|y''|) per output for 1e-9 of the peak: 3.3e-6 s for x_b
/// (max|a_b| = 3.33 m/s2), 2.5e-6 s for phi (max|phi''| = 959 max|phi| per s2). The test runs
/// at 2^-19 s = 1.9e-6 s, where the built-in bump (exact at any step) and the Road's agree within
/// 1e-9 of the peak, and checks the law itself at 2^-16 s.
#[test]
fn half_car_driven_by_the_road_fmu_gives_the_built_in_bump_traces() {
    let (road, _) = road_with(|_| {}).unwrap();
    let grid = |h: f64| -> Vec<f64> { (0..=(10.0 / h).round() as usize).map(|k| k as f64 * h).collect() };
    // the law: error = (h^2/6) y'' to within a few per cent of the error
    let h = 2f64.powi(-16);
    let times = grid(h);
    let (built_in, driven) = (half_car_run(&times, None), half_car_run(&times, Some(&road)));
    for (name, i, second) in [("x_b", state::X_B, state::V_B), ("phi", state::PHI, state::PHI_DOT)] {
        let (error, _) = worst(&built_in, &driven, i);
        let departure = built_in
            .iter()
            .zip(&driven)
            .map(|(x, y)| ((x.0[i] - y.0[i]) - h * h / 6.0 * x.1[second]).abs())
            .fold(0.0, f64::max);
        eprintln!("h = 2^-16 s: {name} error {error:.3e}, departure from (h^2/6) {name}'' {departure:.3e}");
        assert!(departure < 0.05 * error, "{name}: error {error:e}, departure from the law {departure:e}");
    }
    let h = 2f64.powi(-19);
    let times = grid(h);
    let (built_in, driven) = (half_car_run(&times, None), half_car_run(&times, Some(&road)));
    for (name, i) in [("x_b", state::X_B), ("phi", state::PHI)] {
        let (error, peak) = worst(&built_in, &driven, i);
        eprintln!("h = 2^-19 s: {name} error {error:.3e} = {:.3e} of its peak {peak:.4e}", error / peak);
        assert!(error < 1e-9 * peak, "{name}: {error:e} of a peak {peak:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Every profile through the FMU
// ---------------------------------------------------------------------------------------------

/// Parameter settings applied to a model's values before it is initialized.
type Setting = Box<dyn Fn(&mut Values)>;

fn set_integer(values: &mut Values, vr: usize, value: i32) {
    values.set(vr, Value::Integer(value));
}

/// A setting of every profile kind that has something on the road over the first seconds.
fn kinds() -> Vec<(&'static str, Setting)> {
    vec![
        ("bump", Box::new(|v: &mut Values| v.set_real(rv::BUMP_TIME, 0.5))),
        (
            "pothole",
            Box::new(|v: &mut Values| {
                v.set_real(rv::BUMP_TIME, 0.5);
                v.set_real(rv::BUMP_HEIGHT, -0.05);
            }),
        ),
        ("sine", Box::new(|v: &mut Values| set_integer(v, rv::PROFILE, profile_kind::SINE))),
        (
            "chirp",
            Box::new(|v: &mut Values| {
                set_integer(v, rv::PROFILE, profile_kind::CHIRP);
                v.set_real(rv::CHIRP_LENGTH, 40.0);
            }),
        ),
        ("iso8608", Box::new(|v: &mut Values| set_integer(v, rv::PROFILE, profile_kind::ISO8608))),
        (
            "table",
            Box::new(|v: &mut Values| {
                set_integer(v, rv::PROFILE, profile_kind::TABLE);
                v.set_real(rv::START_DISTANCE, 5.0);
            }),
        ),
    ]
}

#[test]
fn the_rear_wheel_sees_the_front_one_a_wheelbase_later_exactly() {
    // speed 16 m/s, wheelbase 2 m: the rear wheel is where the front one was 1/8 s = 128 points
    // of 2^-10 s before, and every distance v t - 2 is exact: equal bit for bit
    for (name, set) in kinds() {
        let (road, mut r) = road_with(|v| {
            set(v);
            v.set_real(rv::SPEED, 16.0);
            v.set_real(rv::WHEELBASE, 2.0);
        })
        .unwrap();
        assert_eq!(r.real(rv::REAR_DELAY), 0.125);
        let samples: Vec<[f64; 4]> = (0..4096).map(|k| road_at(&road, &mut r, k as f64 / 1024.0)).collect();
        let moving = samples.iter().filter(|s| s[0] != 0.0).count();
        assert!(moving > 20, "{name}: only {moving} points off zero");
        for k in 128..samples.len() {
            let (now, before) = (samples[k], samples[k - 128]);
            assert_eq!((now[1].to_bits(), now[3].to_bits()), (before[0].to_bits(), before[2].to_bits()), "{name} {k}");
        }
    }
}

#[test]
fn an_iso_road_through_the_fmu_is_the_ride_library_road_under_both_wheels() {
    let (road, mut r) = road_with(|v| {
        set_integer(v, rv::PROFILE, profile_kind::ISO8608);
        set_integer(v, rv::ISO_CLASS, 3);
        set_integer(v, rv::ISO_SEED, 7);
        v.set_real(rv::ISO_LENGTH, 300.0);
        v.set_real(rv::START_DISTANCE, 12.5);
    })
    .unwrap();
    let library = Iso8608Road::new(RoadClass::D, 7, 300.0).generate().unwrap();
    assert_eq!(r.real(rv::ISO_PERIOD), 512.0);
    assert_eq!(r.real(rv::ISO_PERIOD), library.period());
    let (speed, wheelbase) = (r.real(rv::SPEED), r.real(rv::WHEELBASE));
    for k in 0..2000 {
        let t = k as f64 * 0.0137;
        let x = 12.5 + speed * t;
        let [front, rear, front_rate, rear_rate] = road_at(&road, &mut r, t);
        assert_eq!((front, front_rate), (library.height(x), speed * library.slope(x)));
        assert_eq!((rear, rear_rate), (library.height(x - wheelbase), speed * library.slope(x - wheelbase)));
    }
    // another seed, another road; the same seed, the same road
    let (other, mut o) = road_with(|v| {
        set_integer(v, rv::PROFILE, profile_kind::ISO8608);
        set_integer(v, rv::ISO_SEED, 8);
    })
    .unwrap();
    let (same, mut s) = road_with(|v| {
        set_integer(v, rv::PROFILE, profile_kind::ISO8608);
        set_integer(v, rv::ISO_SEED, 1);
    })
    .unwrap();
    let (first, mut f) = road_with(|v| set_integer(v, rv::PROFILE, profile_kind::ISO8608)).unwrap();
    let t = 1.234;
    assert_ne!(road_at(&other, &mut o, t)[0], road_at(&first, &mut f, t)[0]);
    assert_eq!(road_at(&same, &mut s, t), road_at(&first, &mut f, t));
}

#[test]
fn nonsense_is_refused_with_the_reason() {
    let iso = |v: &mut Values| set_integer(v, rv::PROFILE, profile_kind::ISO8608);
    let table = |v: &mut Values, file: &str| {
        set_integer(v, rv::PROFILE, profile_kind::TABLE);
        v.set(rv::TABLE_FILE, Value::String(file.into()));
    };
    let folder = std::env::temp_dir().join(format!("road_test_{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let bad_row = folder.join("bad_row.csv");
    std::fs::write(&bad_row, "distance,height\n0,0\n1,0.01\n2,oops\n").unwrap();
    let backwards = folder.join("backwards.csv");
    std::fs::write(&backwards, "0 0\n1 0.01\n0.5 0\n").unwrap();
    let missing = folder.join("missing.csv");
    let cases: Vec<(Setting, String)> = vec![
        (
            Box::new(move |v: &mut Values| {
                iso(v);
                v.set_real(rv::ISO_BAND_HIGH, 16.0);
            }),
            "not below the Nyquist frequency 16".into(),
        ),
        (
            Box::new(move |v: &mut Values| {
                iso(v);
                v.set_real(rv::ISO_BAND_LOW, 3.0);
            }),
            "must have 0 < n_lo < n_hi".into(),
        ),
        (
            Box::new(move |v: &mut Values| {
                iso(v);
                v.set_real(rv::ISO_LENGTH, -5.0);
            }),
            "iso_length = -5 m is out of range".into(),
        ),
        (Box::new(|v: &mut Values| set_integer(v, rv::PROFILE, 9)), "profile = 9 is out of range".into()),
        (
            Box::new(|v: &mut Values| {
                set_integer(v, rv::PROFILE, profile_kind::CHIRP);
                v.set_real(rv::CHIRP_START_FREQUENCY, 0.0);
            }),
            "chirp_start_frequency = 0 1/m is out of range".into(),
        ),
        (
            {
                let path = missing.display().to_string();
                Box::new(move |v: &mut Values| table(v, &path))
            },
            format!("cannot read the road profile table {}", missing.display()),
        ),
        (
            {
                let path = bad_row.display().to_string();
                Box::new(move |v: &mut Values| table(v, &path))
            },
            format!("{}: line 4: \"oops\" is not a number", bad_row.display()),
        ),
        (
            {
                let path = backwards.display().to_string();
                Box::new(move |v: &mut Values| table(v, &path))
            },
            "line 3: distance 0.5 is not greater than the previous 1".into(),
        ),
        (Box::new(move |v: &mut Values| table(v, " ")), "table_file is empty".into()),
        (Box::new(move |v: &mut Values| table(v, "no_such.csv")), format!("{RESOURCES}/no_such.csv")),
    ];
    for (set, expected) in cases {
        let Err(error) = road_with(|v| set(v)) else { panic!("not refused: {expected}") };
        assert!(error.contains(&expected), "{error:?} does not say {expected:?}");
    }
    // a relative table without a resources folder
    let mut model = RoadModel::default();
    let mut values = Values::new(rv::VARIABLES);
    table(&mut values, "road_profile.csv");
    let error = model.initialize(&mut values).unwrap_err();
    assert!(error.contains("fmuResourceLocation"), "{error}");
    std::fs::remove_dir_all(&folder).unwrap();
}

// ---------------------------------------------------------------------------------------------
// Through the C ABI: resources, logged errors, Model Exchange
// ---------------------------------------------------------------------------------------------

/// A Road instance with fmuResourceLocation `location` (None: null).
fn road(kind: fmi2Type, location: Option<&str>) -> Fmu {
    let location = location.map(|l| CString::new(l).unwrap());
    Fmu::instantiate(&rv::INFO, kind, rv::INFO.guid, location.as_deref())
        .unwrap_or_else(|log| panic!("instantiate: {log:?}"))
}

/// A file URI of `path` with every byte outside the unreserved set percent-encoded.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for byte in path.to_str().unwrap().bytes() {
        if byte.is_ascii_alphanumeric() || b"/-._~".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

#[test]
fn a_table_is_read_from_the_resources_folder_and_a_bad_one_logged_without_losing_the_instance() {
    let folder: PathBuf = std::env::temp_dir().join(format!("road resources {}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let text = "# a ramp and a step\nx,h\n0,0\n2,0.02\n3,0.02\n3.5,0.05\n6,0.05\n";
    std::fs::write(folder.join("mine.csv"), text).unwrap();
    std::fs::write(folder.join("broken.csv"), "0,0\n1,2,3\n").unwrap();
    let expected = TableProfile::from_csv(text).unwrap();
    let fmu = road(fmi2CoSimulation, Some(&file_uri(&folder)));
    unsafe {
        assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmu.set_integer(rv::PROFILE, profile_kind::TABLE), fmi2OK);
        assert_eq!(fmu.set_string(rv::TABLE_FILE, "broken.csv"), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2Error);
        let message = fmu.last_error();
        assert!(message.starts_with("fmi2ExitInitializationMode: the parameters are refused"), "{message}");
        assert!(message.contains("broken.csv: line 2: 3 fields, expected two (distance, height)"), "{message}");
        // nothing lost: another file, and the instance initializes
        assert_eq!(fmu.set_string(rv::TABLE_FILE, "mine.csv"), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2OK);
        let (v, wheelbase) = (60.0 / 3.6, 1.271 + 1.71299);
        let mut t = 0.0;
        for _ in 0..500 {
            assert_eq!(fmi2DoStep(fmu.component, t, 1e-3, 1), fmi2OK);
            t += 1e-3;
            let got = fmu.reals(&[rv::ROAD_FRONT, rv::ROAD_REAR]);
            assert_eq!(got, [expected.height(v * t), expected.height(v * t - wheelbase)]);
            let vrs = [rv::ROAD_FRONT as fmi2ValueReference, rv::ROAD_REAR as fmi2ValueReference];
            let mut rates = [0.0; 2];
            assert_eq!(
                fmi2GetRealOutputDerivatives(fmu.component, vrs.as_ptr(), 2, [1, 1].as_ptr(), rates.as_mut_ptr()),
                fmi2OK
            );
            assert_eq!(rates, [v * expected.slope(v * t), v * expected.slope(v * t - wheelbase)]);
        }
    }
    // without a resources folder a relative name cannot be found, and the log says why
    let fmu = road(fmi2CoSimulation, None);
    unsafe {
        assert_eq!(fmu.set_integer(rv::PROFILE, profile_kind::TABLE), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2Error);
        assert!(fmu.last_error().contains("no file location of it (fmuResourceLocation)"), "{}", fmu.last_error());
    }
    std::fs::remove_dir_all(&folder).unwrap();
}

#[test]
fn model_exchange_without_states_announces_when_each_wheel_meets_the_bump() {
    let fmu = road(fmi2ModelExchange, None);
    let (v, wheelbase) = (60.0 / 3.6, 1.271 + 1.71299);
    let bump = |t: f64| {
        let s = v * t - v * 3.0;
        if (0.0..=0.5).contains(&s) {
            0.05 * (1.0 - (std::f64::consts::TAU * s / 0.5).cos())
        } else {
            0.0
        }
    };
    let mut info = fmi2EventInfo::default();
    let mut events = Vec::new();
    unsafe {
        assert_eq!(fmi2SetupExperiment(fmu.component, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(fmu.component), fmi2OK);
        assert_eq!(fmi2GetContinuousStates(fmu.component, std::ptr::null_mut(), 0), fmi2OK);
        assert_eq!(fmi2GetDerivatives(fmu.component, std::ptr::null_mut(), 0), fmi2OK);
        loop {
            assert_eq!(fmi2NewDiscreteStates(fmu.component, &mut info), fmi2OK);
            if info.nextEventTimeDefined == fmi2False {
                break;
            }
            events.push(info.nextEventTime);
            assert_eq!(fmi2EnterContinuousTimeMode(fmu.component), fmi2OK);
            // the integrator stops just before the event, then at it
            for t in [info.nextEventTime - 1e-4, info.nextEventTime] {
                assert_eq!(fmi2SetTime(fmu.component, t), fmi2OK);
                let got = fmu.reals(&[rv::ROAD_FRONT, rv::ROAD_REAR]);
                assert!((got[0] - bump(t)).abs() < 1e-15 && (got[1] - bump(t - wheelbase / v)).abs() < 1e-15, "{t}");
            }
            assert_eq!(fmi2EnterEventMode(fmu.component), fmi2OK);
        }
        assert_eq!(fmi2EnterContinuousTimeMode(fmu.component), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(fmu.component, [0.0].as_ptr(), 1), fmi2Error);
        assert!(fmu.last_error().contains("1 continuous states given, Road has 0"), "{}", fmu.last_error());
    }
    let length_time = 0.5 / v;
    let expected = [3.0, 3.0 + length_time, 3.0 + wheelbase / v, 3.0 + length_time + wheelbase / v];
    assert_eq!(events.len(), 4, "{events:?}");
    for (got, want) in events.iter().zip(expected) {
        assert!((got - want).abs() < 1e-14, "{events:?} vs {expected:?}");
    }
}
