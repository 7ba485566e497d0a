//! The five controller FMUs through the `Model` trait: the design runs at initialization, the
//! calculated parameters report it, outputs are right before the step, and a master loop of
//! HalfCar + controller converges to the continuous-time closed loop of the same design.

use halfcar_fmu::design::interconnect::closed_loop;
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::pid::PidTuning;
use halfcar_fmu::design::{centralized_pi, inverse_decoupling, pid, sequential, state_feedback, Controller};
use halfcar_fmu::fmi2::variables::{ModelInfo, Value, Values};
use halfcar_fmu::halfcar::{HalfCarParameters, RoadBump};
use halfcar_fmu::lti::{apply_transition, exosystem_transition};
use halfcar_fmu::model::Model;
use halfcar_fmu::models::MODELS;
use nalgebra::{DMatrix, DVector};

struct Fmu {
    info: &'static ModelInfo,
    model: Box<dyn Model>,
    values: Values,
}

impl Fmu {
    fn new(id: &str) -> Fmu {
        let entry = MODELS.iter().find(|e| e.info.model_identifier == id).unwrap_or_else(|| panic!("no FMU {id}"));
        Fmu { info: entry.info, model: (entry.create)(), values: Values::new(entry.info.variables) }
    }
    fn vr(&self, name: &str) -> usize {
        self.info.index_of(name).unwrap_or_else(|| panic!("{} has no {name}", self.info.model_identifier))
    }
    fn set(&mut self, name: &str, value: Value) {
        let vr = self.vr(name);
        self.values.set(vr, value);
    }
    fn real(&self, name: &str) -> f64 {
        self.values.real(self.vr(name))
    }
    fn initialize(&mut self) -> Result<(), String> {
        self.model.initialize(&mut self.values)?;
        self.model.update_outputs(0.0, &mut self.values);
        Ok(())
    }
}

const CONTROLLERS: [&str; 5] =
    ["CentralizedPI", "DecentralizedPIInverse", "DecentralizedPIStateFeedback", "DecentralizedPID", "SequentialPID"];

/// The design of each FMU at its declared defaults, by the library directly.
fn library_design(id: &str) -> Controller {
    use halfcar_fmu::generated::blocks::{
        InverseDecouplingDesign, PidTuningParameters, SequentialPidDesign, StateFeedbackDesign,
    };
    let plant = HalfCarParameters::default().matrices().system;
    let s = SequentialPidDesign::default();
    let t = |w_c| PidTuning { z1: s.z1, z2: s.z2, n: s.n, w_c };
    let (inverse, d) = (InverseDecouplingDesign::default(), PidTuningParameters::default());
    match id {
        "CentralizedPI" => centralized_pi::controller(&centralized_pi::printed_gains(), &plant).unwrap(),
        "DecentralizedPIInverse" => inverse_decoupling::design(&plant, inverse.p, inverse.k_i).unwrap(),
        "DecentralizedPIStateFeedback" => {
            state_feedback::design(&plant, state_feedback::outer_gains(StateFeedbackDesign::default().w_c)).unwrap()
        }
        "DecentralizedPID" => pid::decentralized(&plant, d.z1, d.z2, d.n, d.w_c1, d.w_c2).unwrap().controller,
        "SequentialPID" => sequential::design(&plant, t(s.w_c1), t(s.w_c2)).unwrap().controller,
        _ => unreachable!(),
    }
}

/// Names of the controller inputs fed from the plant, in the design's order.
fn measured_names(id: &str) -> Vec<&'static str> {
    if id == "DecentralizedPIStateFeedback" {
        vec!["x_f", "v_f", "x_r", "v_r", "phi", "phi_dot", "x_b", "v_b"]
    } else {
        vec!["x_b", "phi"]
    }
}

#[test]
fn every_controller_designs_at_initialization_and_reports_the_design() {
    for id in CONTROLLERS {
        let mut fmu = Fmu::new(id);
        fmu.initialize().unwrap_or_else(|e| panic!("{id}: {e}"));
        let controller = library_design(id);
        assert_eq!(fmu.values.integer(fmu.vr("controller_order")) as usize, controller.order(), "{id}");
        assert_eq!(fmu.model.states().len(), controller.order(), "{id}");
        let plant = HalfCarParameters::default().matrices();
        let cl = closed_loop(&plant.system, &plant.e, &controller).unwrap();
        let slowest = eigenvalues(cl.a()).unwrap()[0];
        assert_eq!(fmu.real("closed_loop_slowest_pole"), slowest.re, "{id}");
        let hop = fmu.real("wheel_hop_pole_imag");
        assert!(hop > 44.0 && hop < 50.0, "{id}: {hop}");
        eprintln!(
            "{id}: order {}, slowest {:.6e}, wheel hop {:.6} {:+.6}j, zeta {:.3e}",
            controller.order(),
            slowest.re,
            fmu.real("wheel_hop_pole_real"),
            hop,
            fmu.real("wheel_hop_damping")
        );
    }
    let fmu = {
        let mut f = Fmu::new("CentralizedPI");
        f.initialize().unwrap();
        f
    };
    assert_eq!(fmu.real("Kp_12"), -1.8103e5);
    assert_eq!(fmu.real("Ki_21"), 2.2236e3);
    assert!((fmu.real("closed_loop_slowest_pole") + 0.028095).abs() < 1e-6);
    let mut seq = Fmu::new("SequentialPID");
    seq.initialize().unwrap();
    assert!(seq.real("closed_loop_slowest_pole") < -0.3);
    assert!((seq.real("P2") + 1.811387541810052e6).abs() < 1.0);
    seq.set("use_printed_gains", Value::Boolean(true));
    seq.initialize().unwrap();
    assert_eq!(seq.real("P1"), 64285555.48);
    assert!((seq.real("closed_loop_slowest_pole") - 0.011166).abs() < 1e-5, "printed gains are unstable");
    let mut dec = Fmu::new("DecentralizedPID");
    dec.initialize().unwrap();
    assert!((dec.real("phase_margin1") - 91.968661).abs() < 1e-5);
    let mut sf = Fmu::new("DecentralizedPIStateFeedback");
    sf.initialize().unwrap();
    assert_eq!((sf.real("kp"), sf.real("ki"), sf.real("kd")), (300.0, 1000.0, 30.0));
}

#[test]
fn a_design_that_cannot_be_made_is_refused_with_the_reason() {
    // no suspension springs: the body floats, A is singular and G(0) does not exist
    let mut fmu = Fmu::new("CentralizedPI");
    fmu.set("use_printed_gains", Value::Boolean(false));
    fmu.set("k_sf", Value::Real(0.0));
    fmu.set("k_sr", Value::Real(0.0));
    let e = fmu.initialize().unwrap_err();
    assert!(e.contains("G(0)"), "{e}");
    let mut fmu = Fmu::new("DecentralizedPID");
    fmu.set("m_b", Value::Real(f64::NAN));
    assert!(fmu.initialize().unwrap_err().contains("m_b"));
}

#[test]
fn outputs_follow_the_inputs_before_the_step() {
    let mut fmu = Fmu::new("CentralizedPI");
    fmu.initialize().unwrap();
    fmu.set("x_b", Value::Real(0.01));
    fmu.set("phi_ref", Value::Real(0.002));
    fmu.model.update_outputs(0.0, &mut fmu.values);
    // u = Kp e, e = [-0.01, 0.002], the integrators still at zero
    let u1 = 1.4483e5 * -0.01 + -1.8103e5 * 0.002;
    let u2 = 0.8276e5 * -0.01 + 0.9655e5 * 0.002;
    assert!((fmu.real("u1") - u1).abs() < 1e-9 * u1.abs());
    assert!((fmu.real("u2") - u2).abs() < 1e-9 * u2.abs());
    // one step with the held error integrates it exactly: x_c = e h, u adds Ki e h
    let h = 0.25;
    fmu.model.do_step(0.0, h, &fmu.values).unwrap();
    fmu.model.update_outputs(h, &mut fmu.values);
    let u1_after = u1 + (5.7891e3 * -0.01 + -7.3593e3 * 0.002) * h;
    assert!((fmu.real("u1") - u1_after).abs() < 1e-9 * u1.abs(), "{} vs {u1_after}", fmu.real("u1"));
    // the inverse design has no feedthrough
    let mut inv = Fmu::new("DecentralizedPIInverse");
    inv.initialize().unwrap();
    inv.set("x_b", Value::Real(0.01));
    inv.model.update_outputs(0.0, &mut inv.values);
    assert_eq!((inv.real("u1"), inv.real("u2")), (0.0, 0.0));
}

/// Sampled trace: rows t_k = k dt, columns [x_b, phi, u1, u2, x_f].
type Trace = Vec<[f64; 5]>;

/// The continuous closed loop of the design over the default bump, exact (matrix exponential
/// of the closed loop and the bump's cosine generators, split at the bump's ends).
fn continuous(controller: &Controller, dt: f64, t_end: f64) -> Trace {
    let p = HalfCarParameters::default();
    let plant = p.matrices();
    let cl = closed_loop(&plant.system, &plant.e, controller).unwrap();
    let bump = RoadBump::new(0.1, 0.5, 60.0 / 3.6, 3.0, p.b1 + p.b2, true);
    let n = cl.a().nrows();
    let nz = controller.measured();
    let e_cl = cl.b().columns(2, 2).into_owned();
    let mut x = DVector::zeros(n);
    let sample = |x: &DVector<f64>| {
        let u = cl.c().rows(nz, 2) * x;
        [x[6], x[4], u[0], u[1], x[0]]
    };
    let steps = (t_end / dt).round() as usize;
    let mut trace = vec![sample(&x)];
    for k in 0..steps {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let (points, count) = bump.cuts(t0, t1);
        let cuts = &points[..count];
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let tau = if cuts.len() == 2 { dt } else { b - a };
            let mid = 0.5 * (a + b);
            let (on_f, on_r) = (bump.front.is_on_bump(mid), bump.rear.is_on_bump(mid));
            let (hf, hr) = (if on_f { 0.05 } else { 0.0 }, if on_r { 0.05 } else { 0.0 });
            let mut g = DMatrix::zeros(n, 5);
            g.column_mut(0).copy_from(&(e_cl.column(0) * hf + e_cl.column(1) * hr));
            g.column_mut(1).copy_from(&(e_cl.column(0) * -hf));
            g.column_mut(3).copy_from(&(e_cl.column(1) * -hr));
            let mut s = DMatrix::zeros(5, 5);
            s[(1, 2)] = -bump.front.angular_frequency;
            s[(2, 1)] = bump.front.angular_frequency;
            s[(3, 4)] = -bump.rear.angular_frequency;
            s[(4, 3)] = bump.rear.angular_frequency;
            let (cf, sf) = bump.front.phase(a);
            let (cr, sr) = bump.rear.phase(a);
            let w = DVector::from_row_slice(&[1.0, cf, sf, cr, sr]);
            let phi = if !on_f && !on_r {
                exosystem_transition(cl.a(), &DMatrix::zeros(n, 5), &s, tau)
            } else {
                exosystem_transition(cl.a(), &g, &s, tau)
            };
            x = apply_transition(&phi, &x, &w);
        }
        trace.push(sample(&x));
    }
    trace
}

/// Master loop HalfCar + controller at communication step h, sampled every `every` steps.
fn cosimulate(id: &str, h: f64, every: usize, t_end: f64) -> Trace {
    let mut plant = Fmu::new("HalfCar");
    let mut ctrl = Fmu::new(id);
    plant.initialize().unwrap();
    ctrl.initialize().unwrap();
    let names = measured_names(id);
    let steps = (t_end / h).round() as usize;
    let mut trace = Vec::new();
    for k in 0..=steps {
        let t = k as f64 * h;
        plant.model.update_outputs(t, &mut plant.values);
        for name in &names {
            let v = plant.real(name);
            ctrl.set(name, Value::Real(v));
        }
        ctrl.model.update_outputs(t, &mut ctrl.values);
        let (u1, u2) = (ctrl.real("u1"), ctrl.real("u2"));
        plant.set("u1", Value::Real(u1));
        plant.set("u2", Value::Real(u2));
        if k % every == 0 {
            trace.push([plant.real("x_b"), plant.real("phi"), u1, u2, plant.real("x_f")]);
        }
        // a diverging loop ends the run (the state became non-finite): the trace is short
        if k < steps
            && (plant.model.do_step(t, h, &plant.values).is_err() || ctrl.model.do_step(t, h, &ctrl.values).is_err())
        {
            break;
        }
    }
    trace
}

/// Per column: (peak of the reference, largest deviation / that peak, relative peak difference).
fn compare(ours: &Trace, reference: &Trace) -> Vec<(f64, f64, f64)> {
    assert_eq!(ours.len(), reference.len());
    (0..5)
        .map(|c| {
            let peak_ref = reference.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            let peak_ours = ours.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            let dev = ours.iter().zip(reference).map(|(a, b)| (a[c] - b[c]).abs()).fold(0.0, f64::max);
            (peak_ref, dev / peak_ref, (peak_ours - peak_ref).abs() / peak_ref)
        })
        .collect()
}

#[test]
fn cosimulation_converges_to_the_continuous_closed_loop() {
    let dt = 1e-3;
    let t_end = 10.0;
    let names = ["x_b", "phi", "u1", "u2", "x_f"];
    for id in CONTROLLERS {
        let reference = continuous(&library_design(id), dt, t_end);
        let mut deviations = Vec::new();
        for (h, every) in [(1e-3, 1), (1e-4, 10), (1e-5, 100)] {
            let ours = cosimulate(id, h, every, t_end);
            let cmp = compare(&ours, &reference);
            let line: Vec<String> = names
                .iter()
                .zip(&cmp)
                .map(|(n, (peak, dev, dpeak))| format!("{n}: peak {peak:.4e} dev {dev:.2e} dpeak {dpeak:.2e}"))
                .collect();
            eprintln!("{id} h = {h:e}: {}", line.join(", "));
            deviations.push(cmp);
        }
        let fine = &deviations[1];
        if id == "DecentralizedPIStateFeedback" {
            // In continuous time x_b, phi stay at rounding level (1e-16 m): in co-simulation the
            // residual is pure sampling error. And the undamped wheel-hop pair of this loop is
            // pushed into the right half-plane by the sample-and-hold (Re about 122 h 1/s, see
            // tests/design.rs): at h = 1e-4 the wheel oscillation grows by about 9 percent
            // over the 7 s after the bump. So the residual is bounded in absolute terms, and the
            // traces are compared over the bump and the half second after it, where the error is
            // of first order in h (the static feedthrough sees the 30 ms bump through the held x).
            let window = |h: f64, every: usize| {
                let ours = cosimulate(id, h, every, 3.5);
                compare(&ours, &reference[..ours.len()].to_vec())
            };
            let (coarse, finer) = (window(1e-4, 10), window(5e-5, 20));
            for c in [2, 3, 4] {
                eprintln!(
                    "{id} {} up to 3.5 s: deviation {:.3e} at h = 1e-4, {:.3e} at 5e-5",
                    names[c], coarse[c].1, finer[c].1
                );
                assert!(finer[c].1 < 0.01 && finer[c].2 < 0.01, "{id} {} up to 3.5 s: {:?}", names[c], finer[c]);
                let order = coarse[c].1 / finer[c].1;
                assert!(order > 1.7 && order < 2.3, "{id} {}: not first order in h ({order})", names[c]);
            }
            let residual = |k: usize, c: usize| deviations[k][c].1 * deviations[k][c].0;
            eprintln!(
                "{id}: co-simulation residual |x_b| {:.3e} m at h = 1e-3, {:.3e} m at h = 1e-4",
                residual(0, 0),
                residual(1, 0)
            );
            assert!(residual(1, 0) < 1e-5 && residual(1, 1) < 1e-5);
            assert!(fine[4].2 > 0.05 && fine[4].2 < 0.12, "growth of x_f at h = 1e-4: {}", fine[4].2);
            continue;
        }
        if id.ends_with("PID") {
            // The PIDs converge to first order but slowly: the sample-and-hold detunes their
            // lightly damped wheel-hop pair (about 46 rad/s, damping ratio 0.005; at h = 1e-4 its
            // frequency moves by 0.2 rad/s, see tests/design.rs) and the phase error accumulates
            // over the 7 s of ringing after the bump. Within 1 percent needs h of a few 1e-6 s.
            for c in 0..5 {
                let order = deviations[1][c].1 / deviations[2][c].1;
                assert!(order > 7.0 && order < 13.0, "{id} {}: not first order in h ({order})", names[c]);
                assert!(
                    deviations[2][c].1 < 0.04,
                    "{id} {}: trace deviation {:.3e} at h = 1e-5",
                    names[c],
                    deviations[2][c].1
                );
            }
            continue;
        }
        for c in 0..5 {
            assert!(fine[c].1 < 0.01, "{id} {}: trace deviation {:.3e} of the peak at h = 1e-4", names[c], fine[c].1);
            assert!(fine[c].2 < 0.01, "{id} {}: peak differs by {:.3e} at h = 1e-4", names[c], fine[c].2);
            let order = deviations[1][c].1 / deviations[2][c].1;
            assert!(order > 7.0 && order < 13.0, "{id} {}: not first order in h ({order})", names[c]);
        }
    }
}

#[test]
fn the_design_follows_the_vehicle_parameters() {
    // a heavier body: the FMU designs for it, the same numbers as the library on that plant
    let p = HalfCarParameters { m_b: 2200.0, k_tf: 180000.0, ..Default::default() };
    let plant = p.matrices().system;
    let mut fmu = Fmu::new("DecentralizedPID");
    fmu.set("m_b", Value::Real(p.m_b));
    fmu.set("k_tf", Value::Real(p.k_tf));
    fmu.initialize().unwrap();
    let d = pid::decentralized(&plant, 1.0, 5.0, 2000.0, 200.0, 200.0).unwrap();
    assert_eq!(fmu.real("P1"), d.loop1.gains.p);
    assert_eq!(fmu.real("I2"), d.loop2.gains.i);
    let default =
        pid::decentralized(&HalfCarParameters::default().matrices().system, 1.0, 5.0, 2000.0, 200.0, 200.0).unwrap();
    assert!((fmu.real("P1") / default.loop1.gains.p - 1.0).abs() > 0.01, "the gains must change with the vehicle");
    // the inverse design moves its axis pole with the front tyre: sqrt(k_tf / m_wf)
    let mut inv = Fmu::new("DecentralizedPIInverse");
    inv.set("k_tf", Value::Real(p.k_tf));
    inv.initialize().unwrap();
    assert!((inv.real("wheel_hop_pole_imag") - (p.k_tf / p.m_wf).sqrt()).abs() < 1e-8);
}

#[test]
fn a_cloned_controller_continues_identically() {
    let mut fmu = Fmu::new("SequentialPID");
    fmu.initialize().unwrap();
    fmu.set("x_b", Value::Real(1e-3));
    fmu.set("phi", Value::Real(-2e-4));
    for k in 0..10 {
        fmu.model.do_step(k as f64 * 1e-3, 1e-3, &fmu.values).unwrap();
    }
    let mut copy = fmu.model.clone_box();
    let mut restored = Fmu::new("SequentialPID");
    restored.initialize().unwrap();
    restored.model.set_states(fmu.model.states()).unwrap();
    assert!(restored.model.set_states(&[0.0; 3]).is_err());
    for k in 10..20 {
        fmu.model.do_step(k as f64 * 1e-3, 1e-3, &fmu.values).unwrap();
        copy.do_step(k as f64 * 1e-3, 1e-3, &fmu.values).unwrap();
    }
    assert_eq!(fmu.model.states(), copy.states());
    assert!(fmu.model.states().iter().any(|x| *x != 0.0));
}

/// The communication-step table of docs/CONTROLLERS.md: per controller and step, the largest trace
/// deviation and peak difference of x_b, phi, u1, u2 relative to the continuous reference peak
/// (for the state-feedback loop u1, u2 only: its continuous x_b, phi are at rounding level).
/// Slow (1e6 steps at 1e-5 s): `cargo test --release --test controllers -- --ignored --nocapture`.
#[test]
#[ignore]
fn communication_step_table() {
    let grid: [f64; 10] = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2];
    for id in CONTROLLERS {
        let reference = continuous(&library_design(id), 1e-3, 10.0);
        let signals: &[usize] = if id == "DecentralizedPIStateFeedback" { &[2, 3] } else { &[0, 1, 2, 3] };
        let (mut within_1, mut usable) = (None, None);
        let mut previous: Option<f64> = None;
        for h in grid {
            // samples every 1 ms, or every step when the step is longer (the reference subsampled)
            let every = ((1e-3 / h).round() as usize).max(1);
            let stride = ((h / 1e-3).round() as usize).max(1);
            let reference: Trace = reference.iter().step_by(stride).copied().collect();
            let ours = cosimulate(id, h, every, 10.0);
            let finite =
                ours.len() == reference.len() && ours.iter().all(|r| r.iter().all(|v| v.is_finite() && v.abs() < 1e6));
            let worst = if finite {
                let cmp = compare(&ours, &reference);
                signals.iter().map(|c| cmp[*c].1.max(cmp[*c].2)).fold(0.0, f64::max)
            } else {
                f64::INFINITY
            };
            eprintln!("{id} h = {h:e}: worst deviation {worst:.3e}");
            // the largest step of the grid up to which every step is within the tolerance
            if worst <= 0.01 && within_1 == previous {
                within_1 = Some(h);
            }
            if worst <= 0.05 && usable == previous {
                usable = Some(h);
            }
            previous = Some(h);
        }
        eprintln!("{id}: largest step within 1 percent {within_1:?}, within 5 percent {usable:?}");
        // Measured (identical to an fmpy master with the same loop). The state-feedback loop and
        // the PIDs need steps below 1e-5 s for 1 percent (2.3 and 3.5 percent at 1e-5 s).
        let expected = match id {
            "CentralizedPI" | "DecentralizedPIInverse" => (Some(1e-4), Some(5e-4)),
            "DecentralizedPIStateFeedback" => (None, Some(2e-5)),
            _ => (None, Some(1e-5)),
        };
        assert_eq!((within_1, usable), expected, "{id}");
    }
}
