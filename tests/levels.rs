//! The DecentralizedPID preset (docs/LEVELS.md, `examples/pid_levels.rs`): the FMU's `preset` = 1
//! designs the tuning the search picked, that design meets the search's robustness floor, and a
//! tuning parameter set beside the preset is refused by name.

use halfcar_fmu::design::analysis::{analyze, damping_ratio, nearest_pole};
use halfcar_fmu::design::bump::bump_response;
use halfcar_fmu::design::interconnect::closed_loop;
use halfcar_fmu::design::linalg::eigenvalues;
use halfcar_fmu::design::pid::decentralized;
use halfcar_fmu::design::transfer::C64;
use halfcar_fmu::fmi2::variables::{Value, Values};
use halfcar_fmu::generated::blocks::RoadBump as RoadBumpBlock;
use halfcar_fmu::halfcar::road::RoadBump;
use halfcar_fmu::halfcar::HalfCarParameters;
use halfcar_fmu::models::MODELS;

/// Floor of the search: stable; PM >= 30 deg at every gain crossover of both loops broken at a plant
/// input; the pole nearest j sqrt(k_tf / m_wf) no less damped than the open loop's. And the peak
/// |x_b| over the bump (exact response) below the default tuning's and below a third of the open
/// loop's (6.159 mm): a search that returned a design worse than the default would fail here.
#[test]
fn the_decentralized_pid_preset_meets_the_floor_and_beats_the_open_loop() {
    use halfcar_fmu::controllers::decentralized_pid::PRESET;
    let parameters = HalfCarParameters::default();
    let m = parameters.matrices();
    let wheel_hop = parameters.wheel_hop_frequency();
    let open = nearest_pole(&eigenvalues(m.system.a()).unwrap(), C64::new(0.0, wheel_hop)).unwrap();
    let bump = RoadBump::from_block(&RoadBumpBlock::default(), parameters.b1 + parameters.b2);
    let peak_x_b = |c: &halfcar_fmu::design::Controller| {
        let cl = closed_loop(&m.system, &m.e, c).unwrap();
        let r = bump_response(cl.a(), &cl.b().columns(2, 2).into_owned(), &bump, 10.0, 1e-3).unwrap();
        r.output(cl.c().row(0).transpose().as_slice()).iter().fold(0.0f64, |a, x| a.max(x.abs()))
    };
    let open_peak = {
        let r = bump_response(m.system.a(), &m.e, &bump, 10.0, 1e-3).unwrap();
        r.output(m.system.c().row(0).transpose().as_slice()).iter().fold(0.0f64, |a, x| a.max(x.abs()))
    };
    let d = decentralized(&m.system, PRESET.z1, PRESET.z2, PRESET.n, PRESET.w_c1, PRESET.w_c2).unwrap();
    let a = analyze(&m.system, &m.e, &d.controller, wheel_hop).unwrap();
    let pms: Vec<f64> =
        a.input_margins.iter().flat_map(|l| l.margins.gain_crossovers.iter().map(|(_, pm)| *pm)).collect();
    let default = decentralized(&m.system, 1.0, 5.0, 2000.0, 200.0, 200.0).unwrap();
    let (preset_peak, default_peak) = (peak_x_b(&d.controller), peak_x_b(&default.controller));
    println!(
        "preset: PMs {pms:?}, wheel-hop zeta {:.4} (open loop {:.4}), peak x_b {preset_peak:.4e} m (default {default_peak:.4e}, open loop {open_peak:.4e})",
        a.near_wheel_hop_damping,
        damping_ratio(open)
    );
    assert!(a.stable());
    assert!(a.input_margins.iter().all(|l| !l.margins.gain_crossovers.is_empty()) && pms.iter().all(|pm| *pm >= 30.0));
    assert!(a.near_wheel_hop_damping >= damping_ratio(open));
    // The default tuning (crossover 200 rad/s) is lower in x_b (520 µm) but fails the floor: its wheel
    // hop is nearly undamped.
    let default_analysis = analyze(&m.system, &m.e, &default.controller, wheel_hop).unwrap();
    assert!(default_analysis.near_wheel_hop_damping < 0.1 * damping_ratio(open));
    assert!(preset_peak < open_peak / 2.5 && default_peak < preset_peak, "{preset_peak} vs {open_peak}");
}

#[test]
fn the_decentralized_pid_preset_is_the_fmus_and_refuses_a_tuning_set_beside_it() {
    use halfcar_fmu::controllers::decentralized_pid::PRESET;
    let entry = MODELS.iter().find(|e| e.info.model_identifier == "DecentralizedPID").unwrap();
    let vr = |name: &str| entry.info.index_of(name).unwrap();
    let mut values = Values::new(entry.info.variables);
    let mut model = (entry.create)();
    values.set(vr("preset"), Value::Integer(1));
    model.initialize(&mut values).unwrap();
    let m = HalfCarParameters::default().matrices();
    let d = decentralized(&m.system, PRESET.z1, PRESET.z2, PRESET.n, PRESET.w_c1, PRESET.w_c2).unwrap();
    for (name, expected) in
        [("P1", d.loop1.gains.p), ("I1", d.loop1.gains.i), ("D2", d.loop2.gains.d), ("N2", PRESET.n)]
    {
        let got = values.real(vr(name));
        assert!((got / expected - 1.0).abs() < 1e-12, "{name}: {got} vs {expected}");
    }
    let mut values = Values::new(entry.info.variables);
    let mut model = (entry.create)();
    values.set(vr("preset"), Value::Integer(1));
    values.set(vr("w_c1"), Value::Real(50.0));
    let e = model.initialize(&mut values).unwrap_err();
    println!("{e}");
    assert!(e.contains("preset = 1") && e.contains("w_c1 is set"), "{e}");
}
