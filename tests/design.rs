//! The control-design library (src/design) against the facts of docs/DESIGNS.md and
//! docs/CONTROLLER_ANALYSIS.md, and against the independent Python reference
//! tests/reference/controllers/designs.json (gains and closed-loop poles to 1e-6 relative).

use halfcar_fmu::design::analysis::{analyze, ClosedLoopAnalysis};
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::pid::{pid_matrix, PidGains, PidTuning};
use halfcar_fmu::design::transfer::{evaluate, C64};
use halfcar_fmu::design::{centralized_pi, inverse_decoupling, markov, pid, sequential, state_feedback, Controller};
use halfcar_fmu::halfcar::{HalfCarMatrices, HalfCarParameters};
use halfcar_fmu::lti::StateSpace;
use nalgebra::DMatrix;
use serde_json::Value as Json;

fn plant() -> HalfCarMatrices {
    HalfCarParameters::default().matrices()
}

fn analysis(c: &Controller) -> ClosedLoopAnalysis {
    let m = plant();
    analyze(&m.system, &m.e, c, HalfCarParameters::default().wheel_hop_frequency()).unwrap()
}

fn reference() -> Json {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/controllers/designs.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn design_ref(name: &str) -> Json {
    reference()["designs"][name].clone()
}

fn num(v: &Json) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The design parameters the reference designed with (`design_parameters` of designs.json).
fn parameter(design: &str, name: &str) -> f64 {
    num(&reference()["design_parameters"][design][name])
}

fn inverse_parameters() -> (f64, f64) {
    (parameter("DecentralizedPIInverse", "p"), parameter("DecentralizedPIInverse", "k_i"))
}

fn state_feedback_w_c() -> f64 {
    parameter("DecentralizedPIStateFeedback", "w_c")
}

/// The PID tunings of the two loops of `design` (both PID designs share the form).
fn pid_tunings(design: &str) -> (PidTuning, PidTuning) {
    let at = |w_c: &str| PidTuning {
        z1: parameter(design, "z1"),
        z2: parameter(design, "z2"),
        n: parameter(design, "N"),
        w_c: parameter(design, w_c),
    };
    (at("w_c1"), at("w_c2"))
}

fn decentralized_pid() -> pid::DecentralizedPid {
    let d = "DecentralizedPID";
    let m = plant();
    pid::decentralized(
        &m.system,
        parameter(d, "z1"),
        parameter(d, "z2"),
        parameter(d, "N"),
        parameter(d, "w_c1"),
        parameter(d, "w_c2"),
    )
    .unwrap()
}

#[test]
fn the_fmus_default_designs_are_the_ones_the_reference_checks() {
    use halfcar_fmu::generated::blocks::*;
    let p = HalfCarParameters::default();
    let plant_json = &reference()["plant_parameters"];
    for (name, value) in PlantParameters::NAMES
        .iter()
        .zip([p.m_b, p.i_pitch, p.b1, p.b2, p.k_sf, p.c_sf, p.k_sr, p.c_sr, p.m_wf, p.m_wr, p.k_tf, p.k_tr, p.c_tr])
    {
        assert_eq!(num(&plant_json[*name]), value, "{name}");
    }
    let c = CentralizedPiDesign::default();
    assert_eq!(
        (c.kp1, c.kp2, c.eps),
        (parameter("CentralizedPI", "kp1"), parameter("CentralizedPI", "kp2"), parameter("CentralizedPI", "eps"))
    );
    let i = InverseDecouplingDesign::default();
    assert_eq!((i.p, i.k_i), inverse_parameters());
    assert_eq!(StateFeedbackDesign::default().w_c, state_feedback_w_c());
    let d = PidTuningParameters::default();
    let r = "DecentralizedPID";
    assert_eq!(
        (d.z1, d.z2, d.n, d.w_c1, d.w_c2),
        (parameter(r, "z1"), parameter(r, "z2"), parameter(r, "N"), parameter(r, "w_c1"), parameter(r, "w_c2"))
    );
    let s = SequentialPidDesign::default();
    let r = "SequentialPID";
    assert_eq!(
        (s.z1, s.z2, s.n, s.w_c1, s.w_c2),
        (parameter(r, "z1"), parameter(r, "z2"), parameter(r, "N"), parameter(r, "w_c1"), parameter(r, "w_c2"))
    );
}

fn matrix(v: &Json) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> =
        v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(num).collect()).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn poles_ref(v: &Json) -> Vec<C64> {
    v.as_array().unwrap().iter().map(|p| C64::new(num(&p[0]), num(&p[1]))).collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

fn assert_matrix_close(name: &str, a: &DMatrix<f64>, b: &DMatrix<f64>, rel: f64) {
    assert_eq!(a.shape(), b.shape(), "{name}");
    let scale = b.amax();
    for (x, y) in a.iter().zip(b.iter()) {
        assert!((x - y).abs() <= rel * y.abs().max(1e-9 * scale), "{name}: {x} vs {y}\n{a}\n{b}");
    }
}

/// Every pole matches a distinct reference pole within rel * max(|p|, 1).
fn assert_poles_close(name: &str, ours: &[C64], theirs: &[C64], rel: f64) {
    assert_eq!(ours.len(), theirs.len(), "{name}: pole count");
    let mut used = vec![false; theirs.len()];
    for p in ours {
        let (k, q) = theirs
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .min_by(|a, b| (a.1 - p).norm().total_cmp(&(b.1 - p).norm()))
            .unwrap();
        assert!((q - p).norm() <= rel * p.norm().max(1.0), "{name}: pole {p} vs reference {q}");
        used[k] = true;
    }
}

fn max_real(c: &Controller) -> f64 {
    let m = plant();
    let cl = halfcar_fmu::design::interconnect::closed_loop(&m.system, &m.e, c).unwrap();
    eigenvalues(cl.a()).unwrap()[0].re
}

// ---------------------------------------------------------------- Markov parameters, eq. (7), (13)

#[test]
fn markov_parameters_g0_and_decoupling_matrices() {
    let m = plant();
    let sys = &m.system;
    assert_eq!(markov::markov_parameter(sys, 0).amax(), 0.0, "C B must be exactly zero");
    assert_eq!(markov::relative_degrees(sys), vec![Some(2), Some(2)]);
    let dec = markov::decoupling(sys).unwrap();
    // B* of eq. (13) as printed, 1e-3 [0.55741 0.55741; -0.36915 0.49752]
    let printed = DMatrix::from_row_slice(2, 2, &[0.55741e-3, 0.55741e-3, -0.36915e-3, 0.49752e-3]);
    assert_matrix_close("B*", &dec.b_star, &printed, 2e-5);
    // G(0) of eq. (7): 1e-4 [0.1983 0.3832; -0.1158 0.3015] (paper prints 0.1982 first)
    let g0 = markov::dc_gain(sys).unwrap();
    let printed = DMatrix::from_row_slice(2, 2, &[0.1983e-4, 0.3832e-4, -0.1158e-4, 0.3015e-4]);
    assert_matrix_close("G(0)", &g0, &printed, 5e-4);
    // the plant reference (independent Python build of the matrices)
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/plant_matrices.json");
    let json: Json = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_matrix_close("G0 vs reference", &g0, &matrix(&json["G0"]), 1e-10);
    assert_matrix_close("CAB vs reference", &dec.b_star, &matrix(&json["CAB"]), 1e-12);
    assert_matrix_close("CA2 vs reference", &dec.b_bar, &matrix(&json["CA2"]), 1e-12);
    // the road has relative degree 3: C A E = 0 (and C E = 0)
    assert_eq!((sys.c() * &m.e).amax(), 0.0);
    assert_eq!((sys.c() * sys.a() * &m.e).amax(), 0.0);
}

// ---------------------------------------------------------------- 1. CentralizedPI

#[test]
fn centralized_pi_printed_gains_are_stable_with_slowest_pole_near_minus_0_028() {
    let m = plant();
    let gains = centralized_pi::printed_gains();
    let r = design_ref("CentralizedPI");
    assert_matrix_close("Kp", &gains.kp, &matrix(&r["Kp"]), 1e-15);
    assert_matrix_close("Ki", &gains.ki, &matrix(&r["Ki"]), 1e-15);
    let a = analysis(&centralized_pi::controller(&gains, &m.system).unwrap());
    assert!(a.stable());
    assert_eq!(a.controller_order, 2);
    assert!((a.slowest.re - (-0.028095)).abs() < 1e-6, "{}", a.slowest);
    assert_eq!(a.slowest.im, 0.0);
    assert_poles_close("CentralizedPI", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    assert!(close(a.slowest.re, num(&r["slowest_pole"][0]), 1e-6));
    // margins, loop broken at u1 (u2 closed): crossover 12.3157 rad/s, PM 2.17 deg, GM 1.262
    let m0 = &a.input_margins[0].margins;
    let r0 = &r["input_loop_margins"][0];
    assert!(close(m0.crossover.unwrap(), num(&r0["crossover"]), 1e-6));
    assert!(close(m0.phase_margin_deg.unwrap(), num(&r0["phase_margin_deg"]), 1e-6));
    assert!(close(m0.gain_margin.unwrap(), num(&r0["gain_margin"]), 1e-6));
    // the opposite sign is unstable
    let neg = centralized_pi::PiGains { kp: -&gains.kp, ki: -&gains.ki };
    assert!(max_real(&centralized_pi::controller(&neg, &m.system).unwrap()) > 0.0);
}

#[test]
fn centralized_pi_method_reproduces_the_printed_ki_and_is_stable_up_to_kp_100() {
    let m = plant();
    let gains = centralized_pi::method_gains(&m.system, 6.0, 7.0, 0.2).unwrap();
    let r = design_ref("CentralizedPI_method");
    assert_matrix_close("Kp", &gains.kp, &matrix(&r["Kp"]), 1e-9);
    assert_matrix_close("Ki", &gains.ki, &matrix(&r["Ki"]), 1e-9);
    // printed Ki = 0.2 G(0)^-1 to four digits
    assert_matrix_close("Ki vs printed", &gains.ki, &centralized_pi::printed_gains().ki, 3e-4);
    let a = analysis(&centralized_pi::controller(&gains, &m.system).unwrap());
    assert_poles_close("CentralizedPI_method", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    assert!(close(a.slowest.re, -0.144055, 1e-5), "{}", a.slowest);
    for kp in [1.0, 6.0, 20.0, 50.0, 100.0] {
        let g = centralized_pi::method_gains(&m.system, kp, kp, 0.2).unwrap();
        let s = max_real(&centralized_pi::controller(&g, &m.system).unwrap());
        assert!(s < 0.0, "kp = {kp}: slowest pole real part {s}");
    }
    let g = centralized_pi::method_gains(&m.system, 200.0, 200.0, 0.2).unwrap();
    let s = max_real(&centralized_pi::controller(&g, &m.system).unwrap());
    assert!(s > 0.0, "kp = 200 should be unstable, slowest real part {s}");
}

// ---------------------------------------------------------------- 2. DecentralizedPIInverse

/// The front wheel on its undamped tyre: sqrt(k_tf / m_wf) = 47.905 rad/s.
fn wheel_zero() -> f64 {
    let p = HalfCarParameters::default();
    (p.k_tf / p.m_wf).sqrt()
}

#[test]
fn inverse_decoupling_makes_g_k_diagonal_and_keeps_a_pole_pair_on_47_905j() {
    let m = plant();
    let (p, k_i) = inverse_parameters();
    let c = inverse_decoupling::design(&m.system, p, k_i).unwrap();
    assert_eq!(c.order(), 10);
    // G K = k_i p^2 / (s (s + p)^2) I exactly (K from e: the r columns of the controller)
    let k_of_e = StateSpace::new(
        c.system.a().clone(),
        c.system.b().columns(2, 2).into_owned(),
        c.system.c().clone(),
        c.system.d().columns(2, 2).into_owned(),
    )
    .unwrap();
    for w in [0.3, 7.0, 40.0, 55.0, 300.0, 5000.0] {
        let s = C64::new(0.0, w);
        let gk = evaluate(&m.system, s).unwrap() * evaluate(&k_of_e, s).unwrap();
        let l = C64::new(k_i * p * p, 0.0) / (s * (s + p) * (s + p));
        for i in 0..2 {
            for j in 0..2 {
                let expected = if i == j { l } else { C64::new(0.0, 0.0) };
                assert!((gk[(i, j)] - expected).norm() < 1e-8 * l.norm(), "w = {w}: GK[{i}{j}] = {}", gk[(i, j)]);
            }
        }
    }
    let a = analysis(&c);
    let r = design_ref("DecentralizedPIInverse");
    assert_poles_close("DecentralizedPIInverse", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    // the pair on the axis: the inverted transmission zero
    let pair = a.near_wheel_hop;
    assert!(pair.re.abs() < 1e-9, "{pair}");
    assert!(close(pair.im, wheel_zero(), 1e-10), "{pair} vs {}", wheel_zero());
    assert!(close(pair.im, 47.905107, 1e-7));
    assert!(a.near_wheel_hop_damping.abs() < 1e-10);
    // the other zeros of G are closed-loop poles too: -5.391 +- 37.404j
    assert!(a.poles.iter().any(|q| (q - C64::new(-5.390511, 37.403843)).norm() < 1e-5));
    // per-loop margins: L = K G = l I, so PM 44.06 deg at 423.85 rad/s and GM 2 p / k_i = 4 at w = p
    for lm in &a.input_margins {
        assert!(close(lm.margins.crossover.unwrap(), 423.853799, 1e-6));
        assert!(close(lm.margins.phase_margin_deg.unwrap(), 44.060312, 1e-6));
        assert!(close(lm.margins.gain_margin.unwrap(), 2.0 * p / k_i, 1e-9));
        assert!(close(lm.margins.phase_crossover.unwrap(), p, 1e-9));
    }
}

// ---------------------------------------------------------------- 3. DecentralizedPIStateFeedback

#[test]
fn state_feedback_places_the_loops_at_minus_w_c_and_the_zeros_become_poles() {
    let m = plant();
    let gains = state_feedback::outer_gains(state_feedback_w_c());
    assert_eq!((gains.kp, gains.ki, gains.kd), (300.0, 1000.0, 30.0));
    let c = state_feedback::design(&m.system, gains).unwrap();
    assert_eq!(c.order(), 2);
    let r = design_ref("DecentralizedPIStateFeedback");
    let dec = markov::decoupling(&m.system).unwrap();
    assert_matrix_close("(CAB)^-1", &dec.b_star_inverse, &matrix(&r["inner_gain_inv_CAB"]), 1e-9);
    assert_matrix_close("CA^2", &dec.b_bar, &matrix(&r["inner_state_gain_CA2"]), 1e-12);
    let a = analysis(&c);
    // the triple poles at -10 are defective: their computed positions scatter by eps^(1/3)
    assert_poles_close("DecentralizedPIStateFeedback", &a.poles, &poles_ref(&r["poles"]), 1e-4);
    let triple = a.poles.iter().filter(|p| (*p - C64::new(-10.0, 0.0)).norm() < 1e-3).count();
    assert_eq!(triple, 6);
    let pair = a.near_wheel_hop;
    assert!(pair.re.abs() < 1e-9 && close(pair.im, wheel_zero(), 1e-10), "{pair}");
    assert!(a.poles.iter().any(|q| (q - C64::new(-5.390511, 37.403843)).norm() < 1e-5));
    // y'' = v: the road (d) does not reach x_b, phi at all (closed-loop rows z = y, columns d)
    let cl = &a.system;
    let road_to_y = StateSpace::new(
        cl.a().clone(),
        cl.b().columns(2, 2).into_owned(),
        DMatrix::from_fn(2, cl.a().nrows(), |i, j| if (i == 0 && j == 6) || (i == 1 && j == 4) { 1.0 } else { 0.0 }),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    for w in [0.5, 10.0, 37.0, 80.0] {
        let g = evaluate(&road_to_y, C64::new(0.0, w)).unwrap();
        assert!(g.iter().all(|v| v.norm() < 1e-12), "w = {w}: {g}");
    }
}

// ---------------------------------------------------------------- 4. DecentralizedPID

fn assert_pid_close(name: &str, g: &PidGains, r: &Json) {
    for (ours, key) in [(g.p, "P"), (g.i, "I"), (g.d, "D"), (g.n, "N")] {
        assert!(close(ours, num(&r[key]), 1e-9), "{name} {key}: {ours} vs {}", r[key]);
    }
}

#[test]
fn decentralized_pid_gains_poles_and_margins() {
    let d = decentralized_pid();
    let r = design_ref("DecentralizedPID");
    assert_pid_close("loop 1", &d.loop1.gains, &r["loops"][0]);
    assert_pid_close("loop 2", &d.loop2.gains, &r["loops"][1]);
    assert!(close(d.loop1.gains.p, 2.170581e6, 1e-6));
    // design-loop phase margins at the 200 rad/s crossover
    assert!(close(d.loop1.phase_margin_deg, 91.968661, 1e-6));
    assert!(close(d.loop2.phase_margin_deg, 88.859633, 1e-6));
    assert!(close(d.loop1.phase_margin_deg, num(&r["design_loop_margins"][0]["phase_margin_deg"]), 1e-9));
    let a = analysis(&d.controller);
    assert!(a.stable());
    assert_eq!(a.controller_order, 4);
    assert_poles_close("DecentralizedPID", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    assert!((a.slowest - C64::new(-0.232248, 45.829280)).norm() < 1e-5, "{}", a.slowest);
    // the wheel-hop pair is the slowest, lightly damped
    assert!(close(a.near_wheel_hop_damping, 0.0050676, 1e-4));
    let m0 = &a.input_margins[0].margins;
    assert!(close(m0.phase_margin_deg.unwrap(), num(&r["input_loop_margins"][0]["phase_margin_deg"]), 1e-6));
    assert!(close(m0.gain_margin.unwrap(), num(&r["input_loop_margins"][0]["gain_margin"]), 1e-6));
}

// ---------------------------------------------------------------- 5. SequentialPID

#[test]
fn sequential_pid_method_is_stable() {
    let m = plant();
    let (t1, t2) = pid_tunings("SequentialPID");
    let s = sequential::design(&m.system, t1, t2).unwrap();
    let r = design_ref("SequentialPID");
    assert_pid_close("loop 1", &s.loop1.gains, &r["loops"][0]);
    assert_pid_close("loop 2", &s.loop2.gains, &r["loops"][1]);
    assert!(s.loop2.gains.p < 0.0, "G21_cl(0) < 0: loop 2 has negative gains");
    assert!(close(s.loop1.phase_margin_deg, 88.766976, 1e-6));
    assert!(close(s.loop2.phase_margin_deg, 69.717839, 1e-6));
    let a = analysis(&s.controller);
    assert!(a.stable());
    assert_poles_close("SequentialPID", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    assert!((a.slowest - C64::new(-0.322594, 45.063024)).norm() < 1e-5, "{}", a.slowest);
}

#[test]
fn sequential_printed_gains_leave_one_unstable_pair_under_the_natural_pairing() {
    let m = plant();
    let s = sequential::printed(&m.system).unwrap();
    let a = analysis(&s.controller);
    let r = design_ref("SequentialPID_printed");
    assert_poles_close("SequentialPID_printed", &a.poles, &poles_ref(&r["poles"]), 1e-6);
    let unstable: Vec<C64> = a.poles.iter().copied().filter(|p| p.re > 0.0).collect();
    assert_eq!(unstable.len(), 2, "{unstable:?}");
    assert!((a.slowest - C64::new(0.011166, 46.717150)).norm() < 1e-5, "{}", a.slowest);
    assert!(close(a.slowest.re, num(&r["max_real_part"]), 1e-6));
    // each loop alone is stable
    for (entry, gains) in [((1, 0), sequential::PRINTED_LOOP1), ((0, 1), sequential::PRINTED_LOOP2)] {
        let k = pid_matrix(&[(entry.0, entry.1, gains)], 2, 2).unwrap();
        let c = Controller::from_error_feedback(k, m.system.c());
        assert!(max_real(&c) < 0.0, "loop {entry:?} alone");
    }
}

#[test]
fn sequential_printed_gains_are_unstable_under_every_pairing_and_sign_convention() {
    let m = plant();
    let (g19, g18) = (sequential::PRINTED_LOOP1, sequential::PRINTED_LOOP2);
    // (u index, e index) of the eq. (19) and eq. (18) loops
    let pairings = [
        ("natural: eq19 u2<-e1, eq18 u1<-e2", (1, 0), (0, 1)),
        ("sets swapped: eq19 u1<-e2, eq18 u2<-e1", (0, 1), (1, 0)),
        ("diagonal: eq19 u1<-e1, eq18 u2<-e2", (0, 0), (1, 1)),
        ("diagonal swapped: eq19 u2<-e2, eq18 u1<-e1", (1, 1), (0, 0)),
    ];
    // The slowest closed-loop pole per (pairing, signs). All 16 are unstable; 12 clearly (real part
    // above 100 1/s), but besides the natural reading three more leave only a slowly growing
    // wheel-hop pair (real part 0.012 .. 0.16 1/s): unstable, but not clearly.
    let mild = [
        ("natural", (1.0, 1.0), C64::new(0.011166, 46.7171)),
        ("sets swapped", (-1.0, -1.0), C64::new(0.161456, 47.5768)),
        ("diagonal:", (1.0, -1.0), C64::new(0.138147, 47.6115)),
        ("diagonal swapped", (1.0, -1.0), C64::new(0.012085, 46.8419)),
    ];
    let mut report = Vec::new();
    for (name, a19, a18) in pairings {
        for (s19, s18) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let sign = |g: PidGains, s: f64| if s > 0.0 { g } else { g.negated() };
            let k = pid_matrix(&[(a19.0, a19.1, sign(g19, s19)), (a18.0, a18.1, sign(g18, s18))], 2, 2).unwrap();
            let c = Controller::from_error_feedback(k, m.system.c());
            let a = analysis(&c);
            let worst = a.slowest;
            report.push(format!("{name}, signs ({s19:+}, {s18:+}): slowest pole {worst:.6}"));
            match mild.iter().find(|(n, s, _)| name.starts_with(n) && *s == (s19, s18)) {
                Some((_, _, expected)) => {
                    assert!((worst.re - expected.re).abs() < 2e-6, "{name} ({s19:+}, {s18:+}): {worst}");
                    assert!((worst.im - expected.im).abs() < 1e-3, "{name}: {worst}");
                }
                None => assert!(worst.re > 100.0, "{name} ({s19:+}, {s18:+}) should be clearly unstable: {worst}"),
            }
        }
    }
    eprintln!("{}", report.join("\n"));
}

/// The master loop at communication step h (zero-order hold on both sides, feedthrough at the
/// same communication point) as a discrete-time system, its poles mapped back by ln(z)/h.
#[test]
fn sampled_closed_loops_stability_against_the_communication_step() {
    use halfcar_fmu::design::analysis::sampled_poles;
    let m = plant();
    let (t1, t2) = pid_tunings("SequentialPID");
    let designs: Vec<(&str, Controller)> = vec![
        ("CentralizedPI", centralized_pi::controller(&centralized_pi::printed_gains(), &m.system).unwrap()),
        (
            "DecentralizedPIInverse",
            inverse_decoupling::design(&m.system, inverse_parameters().0, inverse_parameters().1).unwrap(),
        ),
        (
            "DecentralizedPIStateFeedback",
            state_feedback::design(&m.system, state_feedback::outer_gains(state_feedback_w_c())).unwrap(),
        ),
        ("DecentralizedPID", decentralized_pid().controller),
        ("SequentialPID", sequential::design(&m.system, t1, t2).unwrap().controller),
    ];
    let steps = [1e-5, 1e-4, 1e-3, 2e-3, 5e-3];
    for (name, c) in &designs {
        let slowest: Vec<C64> = steps.iter().map(|h| sampled_poles(&m.system, c, *h).unwrap()[0]).collect();
        for (h, p) in steps.iter().zip(&slowest) {
            eprintln!("{name} h = {h:e}: slowest {p:.6e}");
        }
        let re: Vec<f64> = slowest.iter().map(|p| p.re).collect();
        match *name {
            "CentralizedPI" => assert!(re.iter().all(|r| (r + 0.0281).abs() < 1e-4)),
            // the axis pair stays on the axis (to 5e-6) up to 2 ms, a 5 ms step is unstable
            "DecentralizedPIInverse" => {
                assert!(re[..4].iter().all(|r| r.abs() < 5e-6), "{re:?}");
                assert!(re[4] > 10.0);
            }
            // the sample-and-hold delay pushes the undamped wheel-hop pair into the right
            // half-plane at every step: Re grows like 122 h (1/s)
            "DecentralizedPIStateFeedback" => {
                for (h, r) in steps.iter().zip(&re).take(3) {
                    assert!(r / h > 115.0 && r / h < 125.0, "h = {h}: {r}");
                }
                assert!(re.iter().all(|r| *r > 0.0));
            }
            // the PIDs (crossover 200 rad/s, D N up to 8e8) are stable at 1 ms, unstable at 2 ms
            _ => {
                assert!(re[..3].iter().all(|r| *r < -0.1), "{name}: {re:?}");
                assert!(re[3] > 100.0, "{name}: {re:?}");
            }
        }
    }
}

/// Every gain and phase crossover of every loop broken at a plant input, against the reference.
#[test]
fn input_loop_margins_match_the_reference_crossover_by_crossover() {
    let m = plant();
    let (t1, t2) = pid_tunings("SequentialPID");
    let method = centralized_pi::method_gains(&m.system, 6.0, 7.0, 0.2).unwrap();
    let designs: Vec<(&str, Controller)> = vec![
        ("CentralizedPI", centralized_pi::controller(&centralized_pi::printed_gains(), &m.system).unwrap()),
        ("CentralizedPI_method", centralized_pi::controller(&method, &m.system).unwrap()),
        (
            "DecentralizedPIInverse",
            inverse_decoupling::design(&m.system, inverse_parameters().0, inverse_parameters().1).unwrap(),
        ),
        (
            "DecentralizedPIStateFeedback",
            state_feedback::design(&m.system, state_feedback::outer_gains(state_feedback_w_c())).unwrap(),
        ),
        ("DecentralizedPID", decentralized_pid().controller),
        ("SequentialPID", sequential::design(&m.system, t1, t2).unwrap().controller),
        ("SequentialPID_printed", sequential::printed(&m.system).unwrap().controller),
    ];
    for (name, c) in &designs {
        let a = analysis(c);
        let r = design_ref(name);
        for (input, lm) in a.input_margins.iter().enumerate() {
            let rm = &r["input_loop_margins"][input];
            for (ours, key) in
                [(&lm.margins.gain_crossovers, "gain_crossovers"), (&lm.margins.phase_crossovers, "phase_crossovers")]
            {
                let theirs: Vec<(f64, f64)> =
                    rm[key].as_array().unwrap().iter().map(|p| (num(&p[0]), num(&p[1]))).collect();
                eprintln!(
                    "{name} u{} {key}: ours {ours:?}\n{:>w$}theirs {theirs:?}",
                    input + 1,
                    "",
                    w = name.len() + 1
                );
                assert_eq!(ours.len(), theirs.len(), "{name} u{} {key}", input + 1);
                for ((w, v), (rw, rv)) in ours.iter().zip(&theirs) {
                    assert!(close(*w, *rw, 1e-6), "{name} u{} {key}: w {w} vs {rw}", input + 1);
                    // phase margins near 0 deg compare absolutely
                    assert!((v - rv).abs() <= 1e-6 * rv.abs().max(1.0), "{name} u{} {key}: {v} vs {rv}", input + 1);
                }
            }
        }
    }
}
