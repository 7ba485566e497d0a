//! The H-infinity designs (DESIGNS.md sections 6, 7): the centralized one reproduces eq. (12),
//! the decentralized one is reduced honestly, and every synthesis checks.

use halfcar_fmu::design::analysis::analyze;
use halfcar_fmu::design::hinf::norm::{grid_peak, hinf_norm};
use halfcar_fmu::design::hinf::{centralized, decentralized, CentralizedSpec, DecentralizedSpec};
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::transfer::{transfer_function, C64};
use halfcar_fmu::design::DesignError;
use halfcar_fmu::generated::blocks::{CentralizedHinfDesign, DecentralizedHinfDesign};
use halfcar_fmu::halfcar::HalfCarParameters;
/// The centralized design of the CentralizedHinf FMU's declared defaults (eq. 10-12).
fn paper_spec() -> CentralizedSpec {
    halfcar_fmu::controllers::centralized_hinf::spec_of(&CentralizedHinfDesign::default()).unwrap()
}

/// The decentralized design of the DecentralizedHinf FMU's declared defaults.
fn default_decentralized() -> DecentralizedSpec {
    halfcar_fmu::controllers::decentralized_hinf::spec_of(&DecentralizedHinfDesign::default()).unwrap()
}

fn plant() -> halfcar_fmu::halfcar::HalfCarMatrices {
    HalfCarParameters::default().matrices()
}

#[test]
fn centralized_gamma_opt_is_the_weight_at_the_axis_zero() {
    let m = plant();
    let d = centralized(&m.system, paper_spec()).unwrap();
    let w_zero = paper_spec().weight.evaluate(C64::new(0.0, (199989.0f64 / 87.145).sqrt())).norm();
    let g = d.search.gamma_opt;
    println!(
        "gamma_opt = {g:.8} (|w(j 47.905)| = {w_zero:.8}), bracket lower {:.8}, {} iterations",
        d.search.lower, d.search.iterations
    );
    assert!((g / w_zero - 1.0).abs() < 1e-4, "gamma_opt {g} vs {w_zero}");
    assert!(d.search.gamma_opt - d.search.lower <= 1e-6 * d.search.gamma_opt);
    println!(
        "design gamma {:.8}: closed-loop norm {:.8}, abscissa {:.4e}, X residual {:.1e}, Y residual {:.1e}, rho {:.2e}",
        d.design.gamma,
        d.design.closed_loop_norm,
        d.design.closed_loop_abscissa,
        d.design.x.relative_residual,
        d.design.y.relative_residual,
        d.design.coupling
    );
    assert_eq!(d.k.states(), 14);
    // every result checked: Riccati residuals, stability, norm <= gamma (and a grid agrees)
    assert!(d.design.x.relative_residual < 1e-10 && d.design.y.relative_residual < 1e-10);
    assert!(d.design.x.closed_loop_abscissa < 0.0 && d.design.y.closed_loop_abscissa < 0.0);
    assert!(d.design.closed_loop_abscissa < 0.0);
    assert!(d.design.closed_loop_norm <= d.design.gamma);
    assert!(d.design.coupling < 1.0);
}

#[test]
fn centralized_controller_reproduces_eq_12() {
    let m = plant();
    let d = centralized(&m.system, paper_spec()).unwrap();
    // eq. (12): numerators 4.432e11 s^13 + 2.169e15 s^12, -3.935e11 - 2.168e15, 3.863e11 + 1.751e15,
    // 4.447e11 + 2.293e15; denominator s^14 + 9959 s^13 + 4.956e07 s^12
    let printed = [[(4.432e11, 2.169e15), (-3.935e11, -2.168e15)], [(3.863e11, 1.751e15), (4.447e11, 2.293e15)]];
    for (i, row) in printed.iter().enumerate() {
        for (j, &(p13, p12)) in row.iter().enumerate() {
            let tf = transfer_function(&d.k, i, j).unwrap();
            assert_eq!(tf.den.len(), 15);
            let (n13, n12) = (tf.num[1], tf.num[2]);
            println!(
                "K{}{}: {:.4e} s^13 + {:.4e} s^12, den s^14 + {:.2} s^13 + {:.4e} s^12",
                i + 1,
                j + 1,
                n13,
                n12,
                tf.den[1],
                tf.den[2]
            );
            assert!(tf.num[0].abs() < 1e-6 * n13.abs(), "K is strictly proper");
            assert!((n13 / p13 - 1.0).abs() < 0.01, "s^13 of K{}{}: {n13:.4e}", i + 1, j + 1);
            assert!((n12 / p12 - 1.0).abs() < 0.01, "s^12 of K{}{}: {n12:.4e}", i + 1, j + 1);
            assert!((tf.den[1] / 9959.0 - 1.0).abs() < 0.01, "den s^13 {}", tf.den[1]);
            assert!((tf.den[2] / 4.956e7 - 1.0).abs() < 0.01, "den s^12 {}", tf.den[2]);
        }
    }
}

#[test]
fn centralized_closed_loop_norm_checks_against_a_frequency_grid() {
    let m = plant();
    let d = centralized(&m.system, paper_spec()).unwrap();
    let a = analyze(&m.system, &m.e, &d.controller, HalfCarParameters::default().wheel_hop_frequency()).unwrap();
    println!("slowest {:?}, near 47.9j {:?}", a.slowest, a.near_wheel_hop);
    for lm in &a.input_margins {
        println!("loop broken at u{}: {:?}", lm.input + 1, lm.margins);
    }
    assert!(a.stable());
    // the Hamiltonian norm of the generalized closed loop against a dense grid around its peak
    let plant_p = halfcar_fmu::design::hinf::plant::augw(
        &m.system,
        &paper_spec().weight.diagonal(2),
        &halfcar_fmu::design::hinf::static_weight(1e-11, 2),
    )
    .unwrap();
    let cl = halfcar_fmu::design::hinf::norm::balance_realization(&plant_p.close(&d.k).unwrap());
    let n = hinf_norm(&cl, 1e-9).unwrap();
    let (grid, w) = grid_peak(&cl, 47.0, 49.0, 20001);
    println!("closed-loop norm {:.9} at {:.5} rad/s, grid {:.9} at {w:.5}", n.norm, n.peak_frequency, grid);
    assert!(grid <= n.norm * (1.0 + 1e-8));
    assert!(n.norm <= d.design.gamma);
    assert!(eigenvalues(cl.a()).unwrap().iter().all(|p| p.re < 0.0));
}

#[test]
fn decentralized_design_reports_its_reduction() {
    let m = plant();
    let d = decentralized(&m.system, default_decentralized()).unwrap();
    println!(
        "gamma_opt {:.8}, design gamma {:.8}, siso full order {}, reduced {}, discarded {:?}",
        d.search.gamma_opt,
        d.design.gamma,
        d.siso_full.states(),
        d.siso_reduced.states(),
        d.discarded
    );
    println!("margins {:?}", d.margins);
    for c in &d.loop_changes {
        println!(
            "w = {:.4e}: |L_red/L_full - 1| = {:.3e}, phase {:+.4} deg",
            c.omega, c.relative_change, c.phase_change_deg
        );
    }
    let a = analyze(&m.system, &m.e, &d.controller, HalfCarParameters::default().wheel_hop_frequency()).unwrap();
    println!("order {}, slowest {:?}, near 47.9j {:?}", d.controller.order(), a.slowest, a.near_wheel_hop);
    for lm in &a.input_margins {
        println!("loop broken at u{}: {:?}", lm.input + 1, lm.margins);
    }
    assert_eq!(d.controller.order(), 10);
    assert_eq!(d.siso_full.states(), 3);
    assert_eq!(d.discarded.len(), 2);
    assert!(d.discarded.iter().all(|p| p.norm() > 1e8), "the roll-off poles are far");
    // the inversion puts a closed-loop pole pair on the axis at the front wheel's zero
    assert!(a.near_wheel_hop.re.abs() < 1e-6 && (a.near_wheel_hop.im - 47.905).abs() < 1e-3);
    // every other closed-loop pole is stable
    assert!(a.poles.iter().filter(|p| (p.im.abs() - 47.905).abs() > 1e-3).all(|p| p.re < 0.0));
    let wc = d.margins.crossover.unwrap();
    assert!(d.margins.phase_margin_deg.unwrap() > 60.0);
    let at_wc = d.loop_changes.iter().find(|c| c.omega == wc).unwrap();
    assert!(at_wc.relative_change < 0.1, "the reduction changes the loop by {} at crossover", at_wc.relative_change);
    assert!(d.design.closed_loop_norm <= d.design.gamma);
}

#[test]
fn a_gamma_below_the_optimum_is_refused_with_a_reason() {
    use halfcar_fmu::design::hinf::plant::augw;
    use halfcar_fmu::design::hinf::static_weight;
    use halfcar_fmu::design::hinf::synthesis::central_controller;
    let m = plant();
    let p = augw(&m.system, &paper_spec().weight.diagonal(2), &static_weight(1e-11, 2)).unwrap();
    for g in [0.99 * 0.0724584, 0.07, 0.0666] {
        let e = central_controller(&p, g).expect_err("below gamma_opt nothing may pass the checks");
        println!("gamma = {g}: {e}");
        assert!(e.message().contains("gamma"), "{e}");
    }
}

#[test]
fn the_fmus_design_at_initialization_and_a_failed_synthesis_refuses_it() {
    use halfcar_fmu::fmi2::variables::{Value, Values};
    use halfcar_fmu::models::MODELS;
    for id in ["CentralizedHinf", "DecentralizedHinf"] {
        let entry = MODELS.iter().find(|e| e.info.model_identifier == id).unwrap();
        let vr = |name: &str| entry.info.index_of(name).unwrap();
        let mut values = Values::new(entry.info.variables);
        let mut model = (entry.create)();
        model.initialize(&mut values).unwrap();
        model.update_outputs(0.0, &mut values);
        let order = values.integer(vr("controller_order"));
        let (g_opt, g) = (values.real(vr("gamma_opt")), values.real(vr("gamma")));
        println!(
            "{id}: order {order}, gamma_opt {g_opt:.8}, gamma {g:.8}, norm {:.8}, residual {:.1e}",
            values.real(vr("closed_loop_norm")),
            values.real(vr("riccati_residual"))
        );
        // Model Exchange: the modelDescription declares the model's states (checked again at
        // fmi2ExitInitializationMode of an ME instance): the design's, and for DecentralizedHinf as
        // many as its largest preset has (the default's 10 and 6 that stay at zero).
        assert_eq!(entry.info.states.len(), model.states().len(), "{id}: declared states vs the model's");
        let declared = if id == "CentralizedHinf" { 14 } else { 16 };
        assert!(model.states().len() == declared && order == if id == "CentralizedHinf" { 14 } else { 10 });
        assert!(values.real(vr("closed_loop_norm")) <= g && g >= g_opt);
        assert!(values.real(vr("riccati_residual")) < 1e-9);
        // A front tyre of zero stiffness puts a pole and a zero of the plant at s = 0: the S/KS
        // problem's Hamiltonians then have eigenvalues on the axis for every gamma, and the
        // centralized FMU must refuse to initialize, with the reason. (The decentralized design
        // inverts the plant instead and reports the closed-loop pole at 0.)
        values.set(vr("k_tf"), Value::Real(0.0));
        let e = model.initialize(&mut values).err();
        println!("{id} with k_tf = 0: {e:?}");
        if id == "CentralizedHinf" {
            let e = e.expect("the synthesis must fail");
            assert!(e.contains("H-infinity synthesis failed") && e.contains("Riccati"), "{e}");
        }
    }
}

/// A control weight so small (Wu = 1e-160) that the normalized B2 Wu^-1 overflows in the Riccati
/// data: the synthesis breaks down numerically at every gamma. The bisection must report that
/// breakdown at the first gamma it tries, not count it as "gamma too small" and grow gamma 40
/// times to "no achievable gamma found".
#[test]
fn a_numerical_breakdown_ends_the_gamma_search_with_its_reason() {
    let m = plant();
    let spec = CentralizedSpec { wu: 1e-160, ..paper_spec() };
    let e = centralized(&m.system, spec).unwrap_err();
    println!("{e:?}");
    assert!(matches!(e, DesignError::NumericalFailure(_)), "{e:?}");
    assert!(e.message().contains("non-finite") && !e.message().contains("no achievable gamma"), "{e}");
}

/// Below gamma_opt the central controller is refused as infeasible; a gamma that is no gamma is
/// an invalid specification.
#[test]
fn the_central_controller_says_why_a_gamma_fails() {
    use halfcar_fmu::design::hinf::plant::augw;
    use halfcar_fmu::design::hinf::static_weight;
    use halfcar_fmu::design::hinf::synthesis::central_controller;
    let m = plant();
    let p = augw(&m.system, &paper_spec().weight.diagonal(2), &static_weight(1e-11, 2)).unwrap();
    for g in [0.99 * 0.072_458_4, 0.0666] {
        assert!(matches!(central_controller(&p, g), Err(DesignError::Infeasible(_))), "gamma = {g}");
    }
    for g in [-1.0, 0.0, f64::NAN] {
        assert!(matches!(central_controller(&p, g), Err(DesignError::InvalidSpecification(_))), "gamma = {g}");
    }
    assert!(central_controller(&p, 0.0731).is_ok());
}

/// Skogestad's weight ((s / M^(1/n) + omega_B) / (s + omega_B A^(1/n)))^n = (1/M) ((s + omega_B
/// M^(1/n)) / (s + omega_B A^(1/n)))^n: eq. (10) prints its n = 3 case, 0.066667 (s + 11.45)^3 /
/// (s + 0.2154)^3 for M = 15, A = 1e-4, omega_B = 4.643 rad/s (the gain to its 5 digits; the zero
/// 11.4506 and the pole 0.21551 to 1e-3: the paper rounded them from slightly different omega_B),
/// and |w| -> 1/M at high frequency, 1/A at s = 0, for every n.
#[test]
fn skogestad_weight_is_eq_10_for_its_parameters() {
    use halfcar_fmu::design::hinf::Weight;
    let w = Weight::skogestad(15.0, 1e-4, 4.643, 3).unwrap();
    println!("{w:?}");
    assert!((w.gain - 0.066_667).abs() < 5e-7, "{w:?}");
    assert!((w.zero / 11.45 - 1.0).abs() < 1e-3 && (w.pole / 0.2154 - 1.0).abs() < 1e-3, "{w:?}");
    for n in 1..=4 {
        let w = Weight::skogestad(2.0, 1e-8, 1e4, n).unwrap();
        let high = w.evaluate(C64::new(0.0, 1e12)).norm();
        let low = w.evaluate(C64::new(0.0, 0.0)).norm();
        assert!(
            (high * 2.0 - 1.0).abs() < 1e-6 && (low * 1e-8 - 1.0).abs() < 1e-9,
            "n = {n}: |w(inf)| {high}, |w(0)| {low}"
        );
    }
}

/// The closed loop of a DecentralizedHinf design (the FMU's parameters with `preset` set) over the
/// bump, exactly (matrix exponential, every 1 ms for 10 s): peak and RMS of x_b, phi, peak u1, u2.
fn decentralized_bump_figures(preset: i32) -> ([f64; 6], halfcar_fmu::design::hinf::DecentralizedHinf) {
    use halfcar_fmu::design::bump::bump_response;
    use halfcar_fmu::design::interconnect::closed_loop;
    use halfcar_fmu::generated::blocks::RoadBump as RoadBumpBlock;
    use halfcar_fmu::halfcar::road::RoadBump;
    let parameters = HalfCarParameters::default();
    let m = parameters.matrices();
    let spec = halfcar_fmu::controllers::decentralized_hinf::spec_of(&DecentralizedHinfDesign {
        preset,
        ..DecentralizedHinfDesign::default()
    })
    .unwrap();
    let d = decentralized(&m.system, spec).unwrap();
    let b = RoadBumpBlock::default();
    let bump = RoadBump::new(b.bump_height, b.bump_length, b.speed, b.bump_time, parameters.b1 + parameters.b2, true);
    let cl = closed_loop(&m.system, &m.e, &d.controller).unwrap();
    let r = bump_response(cl.a(), &cl.b().columns(2, 2).into_owned(), &bump, 10.0, 1e-3).unwrap();
    let signal = |row: usize| r.output(cl.c().row(row).transpose().as_slice());
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let (x_b, phi) = (signal(0), signal(1));
    ([peak(&x_b), peak(&phi), rms(&x_b), rms(&phi), peak(&signal(2)), peak(&signal(3))], d)
}

/// The presets of the DecentralizedHinf FMU (docs/LEVELS.md) and its default, against the
/// independent SLICOT design of the same weights (tests/reference/hinf/hinf_reference.py, which
/// computes its closed loop apart and checks it against S y_open): gamma_opt within 5e-3; the exact
/// bump figures within 1e-3 relative (measured: 1.4e-4 for the default, 1e-4 for preset 1, 2.5e-4 for
/// preset 2; the two syntheses stop their bisections at slightly different gamma_opt, and the
/// controller at 1.01 gamma_opt moves with it). And each reaches the level it is named for: preset 1
/// below 0.1 mm peak |x_b|, preset 2 at or below the RMS x_b and phi of Table IV.
#[test]
fn decentralized_presets_reach_their_levels_as_the_slycot_design_does() {
    use halfcar_fmu::design::linalg::eigenvalues;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference/hinf/hinf_reference.json");
    let reference: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let keys = ["peak_abs_x_b", "peak_abs_phi", "rms_x_b", "rms_phi", "peak_abs_u1", "peak_abs_u2"];
    let wheel_hop = HalfCarParameters::default().wheel_hop_frequency();
    let m = plant();
    let mut figures = Vec::new();
    for (preset, name) in [(0, "DecentralizedHinf"), (1, "DecentralizedHinf_preset1"), (2, "DecentralizedHinf_preset2")]
    {
        let (got, d) = decentralized_bump_figures(preset);
        let r = &reference[name];
        let g_ref = r["gamma_opt"].as_f64().unwrap();
        println!(
            "preset {preset}: gamma_opt {:.7} (slycot {g_ref:.7}), gamma {:.7}, norm {:.7}, residual {:.1e}, order {}",
            d.search.gamma_opt,
            d.design.gamma,
            d.design.closed_loop_norm,
            d.design.x.relative_residual.max(d.design.y.relative_residual),
            d.controller.order()
        );
        assert!((d.search.gamma_opt / g_ref - 1.0).abs() < 5e-3);
        assert!(d.design.closed_loop_norm <= d.design.gamma);
        assert!(d.design.x.relative_residual < 1e-9 && d.design.y.relative_residual < 1e-9);
        let cl = halfcar_fmu::design::interconnect::closed_loop(&m.system, &m.e, &d.controller).unwrap();
        let poles = eigenvalues(cl.a()).unwrap();
        assert!(poles.iter().filter(|p| (p.im.abs() - wheel_hop).abs() > 1e-2).all(|p| p.re < 0.0));
        assert!(poles.iter().filter(|p| (p.im.abs() - wheel_hop).abs() <= 1e-2).all(|p| p.re.abs() < 1e-6));
        for (key, value) in keys.iter().zip(got) {
            let expected = r[*key].as_f64().unwrap();
            let error = value / expected - 1.0;
            println!("  {key}: {value:.6e} (slycot {expected:.6e}, {error:+.1e})");
            assert!(error.abs() < 1e-3, "preset {preset} {key}: {value} vs {expected}");
        }
        figures.push(got);
    }
    assert!(
        figures[0][0] > 1e-4 && figures[1][0] < 1e-4,
        "0.1 mm: default {:e}, preset 1 {:e}",
        figures[0][0],
        figures[1][0]
    );
    assert!(figures[2][2] <= 8.4467e-11 && figures[2][3] <= 2.498e-11, "Table IV: {:?}", &figures[2][2..4]);
}

/// A preset sets the weight: it refuses a weight parameter that is not at its default (naming it),
/// and designs with its own weight otherwise; the FMU keeps its declared number of states for every
/// design (the lower orders padded with states that stay at zero).
#[test]
fn a_decentralized_preset_refuses_a_weight_parameter_set_beside_it() {
    use halfcar_fmu::fmi2::variables::{Value, Values};
    use halfcar_fmu::models::MODELS;
    let entry = MODELS.iter().find(|e| e.info.model_identifier == "DecentralizedHinf").unwrap();
    let vr = |name: &str| entry.info.index_of(name).unwrap();
    for (preset, order, crossover) in [(0, 10, 207.6), (1, 10, 1094.8), (2, 16, 1.726e5)] {
        let mut values = Values::new(entry.info.variables);
        let mut model = (entry.create)();
        values.set(vr("preset"), Value::Integer(preset));
        model.initialize(&mut values).unwrap();
        let wc = values.real(vr("crossover"));
        println!("preset {preset}: order {}, crossover {wc:.1}", values.integer(vr("controller_order")));
        assert_eq!(values.integer(vr("controller_order")), order);
        assert_eq!(model.states().len(), entry.info.states.len());
        assert!((wc / crossover - 1.0).abs() < 1e-3, "preset {preset}: crossover {wc}");
    }
    let mut values = Values::new(entry.info.variables);
    let mut model = (entry.create)();
    values.set(vr("preset"), Value::Integer(2));
    values.set(vr("ws_omega_B"), Value::Real(200.0));
    values.set(vr("wu"), Value::Real(1e-9));
    let e = model.initialize(&mut values).unwrap_err();
    println!("{e}");
    assert!(e.contains("preset = 2") && e.contains("ws_omega_B, wu are set"), "{e}");
}
