//! The plant's continuous right-hand side (what Model Exchange will integrate) agrees with its
//! exact co-simulation step: RK4 on `derivatives` over the bump converges to `do_step`.

use halfcar_fmu::fmi2::variables::Values;
use halfcar_fmu::generated::halfcar::{self as vr, VARIABLES};
use halfcar_fmu::halfcar::HalfCarModel;
use halfcar_fmu::model::Model;

fn rk4(model: &HalfCarModel, values: &Values, from: f64, to: f64, steps: usize, x: &mut [f64]) {
    let h = (to - from) / steps as f64;
    let n = x.len();
    let f = |t: f64, x: &[f64]| {
        let mut d = vec![0.0; n];
        model.derivatives(t, x, values, &mut d);
        d
    };
    for k in 0..steps {
        let t = from + k as f64 * h;
        let k1 = f(t, x);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = f(t + 0.5 * h, &x2);
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = f(t + 0.5 * h, &x3);
        let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
        let k4 = f(t + h, &x4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

#[test]
fn derivatives_integrated_by_rk4_match_the_exact_step_over_the_bump() {
    let mut values = Values::new(VARIABLES);
    values.set_real(vr::U1, 300.0);
    values.set_real(vr::U2, -200.0);
    values.set_real(vr::ROAD_REAR, 0.01);
    let mut model = HalfCarModel::default();
    model.initialize(&mut values).unwrap();
    // From 2.99 s to 3.25 s: the front wheel crosses the whole bump, the rear wheel enters it.
    let (from, to) = (2.99, 3.25);
    let mut x = vec![0.0; 10]; // the 8 plant states and the 2 actuator-lag states (0 without the lag)
    rk4(&model, &values, from, to, 26_000, &mut x);
    model.do_step(from, to - from, &values).unwrap();
    let exact = model.states();
    for (i, (a, b)) in x.iter().zip(exact).enumerate() {
        let scale = exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!((a - b).abs() < 1e-6 * scale, "state {i}: rk4 {a} vs exact step {b}");
    }
    assert!(exact[0].abs() > 1e-3, "the front wheel must have moved: {}", exact[0]);
}
