//! The baseline designs (docs/DESIGNS.md sections 8-10) against the independent reference of
//! tests/reference/baselines/ (baselines_reference.py): the LQR gain and Riccati solution against
//! scipy's, the skyhook gains, and UKF_STC's sampled-data loop driven through the `Model` trait
//! against the reference's trace.

use halfcar_fmu::design::lqr::{self, RideBounds};
use halfcar_fmu::design::skyhook;
use halfcar_fmu::fmi2::variables::{ModelInfo, Value, Values};
use halfcar_fmu::halfcar::HalfCarParameters;
use halfcar_fmu::model::Model;
use halfcar_fmu::models::MODELS;
use nalgebra::DMatrix;
use serde_json::Value as Json;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn reference() -> Json {
    let path = format!("{ROOT}/tests/reference/baselines/baselines.json");
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))).unwrap()
}

fn matrix(v: &Json) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// max over entries of |a - b| / |b|.
fn worst_relative(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs() / y.abs()).fold(0.0, f64::max)
}

#[test]
fn the_lqr_gain_is_scipys_to_1e_8() {
    let r = reference();
    let bounds = RideBounds { acceleration: 1.0, pitch_factor: 0.4, travel: 0.0535, force: 10600.0 };
    let d = lqr::design(&HalfCarParameters::default(), bounds).unwrap();
    let k_err = worst_relative(&d.k, &matrix(&r["LQR"]["K"]));
    let x_ref = matrix(&r["LQR"]["X"]);
    let x_err = (&d.x - &x_ref).amax() / x_ref.amax();
    let n_err = worst_relative(&d.feedforward, &matrix(&r["LQR"]["feedforward"]));
    eprintln!("LQR vs scipy: K {k_err:.2e} (entry-wise), X {x_err:.2e} (of its largest entry), N {n_err:.2e}");
    assert!(k_err < 1e-8 && x_err < 1e-8 && n_err < 1e-8);
    assert!(d.riccati_residual < 1e-9);
}

#[test]
fn the_skyhook_gains_are_the_references() {
    let r = reference();
    let g = skyhook::gains(&HalfCarParameters::default(), std::f64::consts::FRAC_1_SQRT_2).unwrap();
    let (front, rear) = (r["Skyhook"]["c_sky_front"].as_f64().unwrap(), r["Skyhook"]["c_sky_rear"].as_f64().unwrap());
    assert!((g.front - front).abs() < 1e-12 * front && (g.rear - rear).abs() < 1e-12 * rear);
}

struct Fmu {
    info: &'static ModelInfo,
    model: Box<dyn Model>,
    values: Values,
}

impl Fmu {
    fn new(id: &str) -> Fmu {
        let entry = MODELS.iter().find(|e| e.info.model_identifier == id).unwrap();
        let mut fmu = Fmu { info: entry.info, model: (entry.create)(), values: Values::new(entry.info.variables) };
        fmu.model.initialize(&mut fmu.values).unwrap();
        fmu
    }
    fn vr(&self, name: &str) -> usize {
        self.info.index_of(name).unwrap()
    }
    fn real(&self, name: &str) -> f64 {
        self.values.real(self.vr(name))
    }
    fn set(&mut self, name: &str, v: f64) {
        let vr = self.vr(name);
        self.values.set(vr, Value::Real(v));
    }
}

/// Rows [time, x_b, phi, u1, u2, x_f, v_f] of a reference CSV.
fn csv(name: &str) -> Vec<[f64; 7]> {
    let text = std::fs::read_to_string(format!("{ROOT}/tests/reference/baselines/{name}.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]]
        })
        .collect()
}

#[test]
fn the_ukf_stc_loop_through_the_model_is_the_references_sampled_data_loop() {
    let reference = csv("UKF_STC");
    let mut plant = Fmu::new("HalfCar");
    let mut ctrl = Fmu::new("UKF_STC");
    let measured = ["x_b", "phi", "suspension_deflection_front", "suspension_deflection_rear"];
    let h = 5e-4;
    let mut worst = [0.0f64; 4];
    let mut peaks = [0.0f64; 4];
    for k in 0..=20_000usize {
        let t = k as f64 * h;
        plant.model.update_outputs(t, &mut plant.values);
        for name in measured {
            let v = plant.real(name);
            ctrl.set(name, v);
        }
        ctrl.model.update_outputs(t, &mut ctrl.values);
        let (u1, u2) = (ctrl.real("u1"), ctrl.real("u2"));
        plant.set("u1", u1);
        plant.set("u2", u2);
        if k % 2 == 0 {
            let row = &reference[k / 2];
            assert!((row[0] - t).abs() < 1e-12);
            for (i, (ours, theirs)) in [plant.real("x_b"), plant.real("phi"), u1, u2].iter().zip(&row[1..5]).enumerate()
            {
                worst[i] = worst[i].max((ours - theirs).abs());
                peaks[i] = peaks[i].max(theirs.abs());
            }
        }
        if k < 20_000 {
            plant.model.do_step(t, h, &plant.values).unwrap();
            ctrl.model.do_step(t, h, &ctrl.values).unwrap();
        }
    }
    let relative: Vec<f64> = worst.iter().zip(&peaks).map(|(w, p)| w / p).collect();
    eprintln!("UKF_STC at h = {h}: largest deviation from the reference / its peak (x_b, phi, u1, u2): {relative:?}");
    assert!(relative.iter().all(|r| *r < 1e-6), "{relative:?}");
}
