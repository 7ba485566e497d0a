"""The main job's road scenario checked from outside: the same three-FMU loop (Road.fmu ->
HalfCar.fmu with its bump height 0 <-> controller) driven through fmpy, its ride figures computed
here with numpy/scipy, compared with the main job's roads.json; and a chirp road through the FMUs
compared with the linear model's transmissibility (transmissibility.json).

Independent of the Rust code under test: the master is fmpy's ctypes calls in the order of
src/master/mod.rs (road -> plant, plant -> controller -> plant, derivatives after values); the
Wk filter is built here from the ISO 2631-1:1997 Annex A formula (four analogue sections,
multiplied as polynomials) and run with scipy.signal.lsim, whose input is linear between samples;
the weighted RMS is also estimated in the frequency domain, a_w^2 = integral |Wk(f)|^2 G_a(f) df
with G_a scipy's Welch PSD of a_b; the static tyre loads come from the modelDescription's start
values; the frequency response of the chirp run is the H1 estimate G_xy / G_xx (scipy.signal.csd,
welch) from the front road to a_b.
"""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from scipy import signal

from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference

from support.cosim import load
from support.fmi import REPO
from support.main_job import run_binary

CONTROLLER = "CentralizedPI"
CLASS = "C"
ISO_CLASS = 2
# A second class: the loop is linear and, for one seed, class D is exactly twice class C.
DOUBLE = "D"
SEED = 1
WARMUP = 2.0
DURATION = 20.0
GRAVITY = 9.81
# The chirp run: the 60 s sweep and 30 s for the response to die out.
CHIRP_END = 90.0


def start(fmu, name: str) -> float:
    v = next(v for v in fmu.md.modelVariables if v.name == name)
    return float(v.start)


def wk(f: np.ndarray | None = None):
    """Wk of ISO 2631-1:1997 Annex A: (numerator, denominator) in s, and |Wk(j 2 pi f)| if f is given.
    f1 = 0.4, f2 = 100, f3 = f4 = 12.5, Q4 = 0.63, f5 = 2.37, Q5 = 0.91, f6 = 3.35, Q6 = 0.91 Hz."""
    w = {k: 2 * np.pi * v for k, v in dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, f5=2.37, f6=3.35).items()}
    q1 = q2 = 1 / np.sqrt(2)
    q4, q5, q6 = 0.63, 0.91, 0.91
    sections = [
        ([1, 0, 0], [1, w["f1"] / q1, w["f1"] ** 2]),                               # high pass
        ([w["f2"] ** 2], [1, w["f2"] / q2, w["f2"] ** 2]),                          # low pass
        ([1 / w["f3"], 1], [1 / w["f4"] ** 2, 1 / (q4 * w["f4"]), 1]),              # a-v transition
        (np.array([1 / w["f5"] ** 2, 1 / (q5 * w["f5"]), 1]) * (w["f5"] / w["f6"]) ** 2,
         [1 / w["f6"] ** 2, 1 / (q6 * w["f6"]), 1]),                                # upward step
    ]
    num, den = np.array([1.0]), np.array([1.0])
    for b, a in sections:
        num, den = np.polymul(num, b), np.polymul(den, a)
    if f is None:
        return num, den
    s = 2j * np.pi * f
    return np.abs(np.polyval(num, s) / np.polyval(den, s))


def test_wk_is_the_standards_table_at_one_third_octaves():
    """ISO 2631-1:1997 Table 3 (Wk, factor x 1000) at a few one-third-octave centres: the filter
    built here is the standard's before it checks anything else."""
    table = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 8.0: 1036, 16.0: 768, 31.5: 405, 63.0: 186}
    for f, k in table.items():
        assert wk(np.array([f]))[0] * 1000 == pytest.approx(k, rel=0.03), f


def three_fmu_loop(road_params: dict, t_end: float, step: float, record_every: int):
    """Road -> HalfCar (bump 0) <-> CONTROLLER in fmpy, the main job's call order; returns
    (time, {plant output or u1/u2: samples}) every `record_every` steps, from t = 0."""
    road_fmu, plant_fmu, ctrl_fmu = load("Road"), load("HalfCar"), load(CONTROLLER)
    rvr, pvr, cvr = road_fmu.vr, plant_fmu.vr, ctrl_fmu.vr
    road, plant, ctrl = road_fmu.slave("road"), plant_fmu.slave("plant"), ctrl_fmu.slave("ctrl")
    try:
        for s in (road, plant, ctrl):
            s.setupExperiment(startTime=0.0)
        for name, value in road_params.items():
            v = next(x for x in road_fmu.md.modelVariables if x.name == name)
            if v.type == "Integer":
                road.setInteger([rvr[name]], [int(value)])
            elif v.type == "Boolean":
                road.setBoolean([rvr[name]], [bool(value)])
            else:
                road.setReal([rvr[name]], [float(value)])
        plant.setReal([pvr["bump_height"], pvr["speed"]], [0.0, road_params["speed"]])
        for s in (road, plant, ctrl):
            s.enterInitializationMode()
            s.exitInitializationMode()
        outputs = plant_fmu.variables("output")
        links = [n for n in ctrl_fmu.variables("input") if n in outputs]

        def refs(vr, names):
            return (fmi2ValueReference * len(names))(*[vr[n] for n in names])

        wheels_out, wheels_in = refs(rvr, ["road_front", "road_rear"]), refs(pvr, ["road_front", "road_rear"])
        y_refs, c_in = refs(pvr, links), refs(cvr, links)
        c_out, p_in = refs(cvr, ["u1", "u2"]), refs(pvr, ["u1", "u2"])
        recorded = outputs + ["u1", "u2"]
        rec = refs(pvr, recorded)
        h2, dh2, y, dy = (fmi2Real * 2)(), (fmi2Real * 2)(), (fmi2Real * len(links))(), (fmi2Real * len(links))()
        u, du, r = (fmi2Real * 2)(), (fmi2Real * 2)(), (fmi2Real * len(recorded))()
        ones2, ones_y = (fmi2Integer * 2)(1, 1), (fmi2Integer * len(links))(*([1] * len(links)))
        rc, pc, cc = road.component, plant.component, ctrl.component
        n = int(round(t_end / step))
        times, rows = [], []
        for k in range(n + 1):
            t = k * step
            road.fmi2GetReal(rc, wheels_out, 2, h2)
            plant.fmi2SetReal(pc, wheels_in, 2, h2)
            road.fmi2GetRealOutputDerivatives(rc, wheels_out, 2, ones2, dh2)
            plant.fmi2SetRealInputDerivatives(pc, wheels_in, 2, ones2, dh2)
            plant.fmi2GetReal(pc, y_refs, len(links), y)
            ctrl.fmi2SetReal(cc, c_in, len(links), y)
            ctrl.fmi2GetReal(cc, c_out, 2, u)
            plant.fmi2SetReal(pc, p_in, 2, u)
            plant.fmi2GetRealOutputDerivatives(pc, y_refs, len(links), ones_y, dy)
            ctrl.fmi2SetRealInputDerivatives(cc, c_in, len(links), ones_y, dy)
            ctrl.fmi2GetRealOutputDerivatives(cc, c_out, 2, ones2, du)
            plant.fmi2SetRealInputDerivatives(pc, p_in, 2, ones2, du)
            if k % record_every == 0:
                plant.fmi2GetReal(pc, rec, len(recorded), r)
                times.append(t)
                rows.append(list(r))
            if k == n:
                break
            plant.fmi2DoStep(pc, t, step, fmi2True)
            ctrl.fmi2DoStep(cc, t, step, fmi2True)
            road.fmi2DoStep(rc, t, step, fmi2True)
        data = np.array(rows)
        return np.array(times), {name: data[:, i] for i, name in enumerate(recorded)}
    finally:
        for s in (road, plant, ctrl):
            s.freeInstance()


@pytest.fixture(scope="module")
def main_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("roads")
    run_binary("--controllers", CONTROLLER, "--vehicle", "paper", "--no-plots", "--end", "1", "--roads", "--road-classes", f"{CLASS},{DOUBLE}",
               "--road-seed", str(SEED), "--road-time", str(DURATION), "--road-warmup", str(WARMUP), "--out", str(out))
    roads = json.loads((out / "roads.json").read_text())
    responses = json.loads((out / "transmissibility.json").read_text())
    return roads, responses


@pytest.fixture(scope="module")
def iso_run(main_job):
    roads, _ = main_job
    row = next(r for r in roads["runs"] if r["run"] == CONTROLLER and r["class"] == CLASS)
    step, dt = row["step"], row["dt"]
    every = int(round(dt / step))
    t_end = WARMUP + DURATION
    params = dict(profile=4, iso_class=ISO_CLASS, iso_seed=SEED, speed=roads["speed"],
                  iso_length=roads["speed"] * t_end)
    t, data = three_fmu_loop(params, t_end, step, every)
    return row, dt, t, data, roads["seat"]


def test_the_main_jobs_ride_figures_are_those_of_the_fmpy_loop(iso_run):
    row, dt, t, data, seat_offset = iso_run
    plant = load("HalfCar")
    p = {n: start(plant, n) for n in ("m_b", "b1", "b2", "m_wf", "m_wr", "k_tf", "k_tr")}
    wheelbase = p["b1"] + p["b2"]
    static = {"front": p["m_b"] * GRAVITY * p["b2"] / wheelbase + p["m_wf"] * GRAVITY,
              "rear": p["m_b"] * GRAVITY * p["b1"] / wheelbase + p["m_wr"] * GRAVITY}
    window = t >= WARMUP - 1e-9
    assert window.sum() == row["samples"]
    num, den = wk()
    _, weighted, _ = signal.lsim((num, den), data["a_b"], t)
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))  # noqa: E731
    ours = {
        "a_w_centre": rms(weighted[window]),
        "rms_a_b": rms(data["a_b"][window]),
        "tyre_load_front": rms(p["k_tf"] * data["tyre_deflection_front"][window]),
        "tyre_load_rear": rms(p["k_tr"] * data["tyre_deflection_rear"][window]),
        "sws_rms_front": rms(data["suspension_deflection_front"][window]),
        "sws_peak_front": float(np.max(np.abs(data["suspension_deflection_front"][window]))),
        "sws_rms_rear": rms(data["suspension_deflection_rear"][window]),
        "sws_peak_rear": float(np.max(np.abs(data["suspension_deflection_rear"][window]))),
        "rms_u1": rms(data["u1"][window]),
        "peak_u1": float(np.max(np.abs(data["u1"][window]))),
        "rms_u2": rms(data["u2"][window]),
        "peak_u2": float(np.max(np.abs(data["u2"][window]))),
    }
    ours["tyre_load_ratio_front"] = ours["tyre_load_front"] / static["front"]
    ours["tyre_load_ratio_rear"] = ours["tyre_load_rear"] / static["rear"]
    for name, value in ours.items():
        print(f"{name}: main job {row[name]:.9g}, here {value:.9g}")
        assert row[name] == pytest.approx(value, rel=1e-6), name
    # The seat: phi'' here by central differences of phi_dot (error ~ (2 pi f dt)^2 / 6 of it).
    phi_ddot = np.gradient(data["phi_dot"], dt)
    _, seat, _ = signal.lsim((num, den), data["a_b"] - seat_offset * phi_ddot, t)
    assert row["a_w_seat"] == pytest.approx(rms(seat[window]), rel=0.01)


def test_the_weighted_rms_is_the_weighted_welch_psd_of_a_b(iso_run):
    """a_w^2 = integral |Wk(f)|^2 G_a(f) df over 0.1 .. 1/(2 dt) Hz: the frequency-domain estimate
    from scipy's Welch PSD (Hann, 8 s segments, half overlap) within 3 % of the main job's
    time-domain a_w (the difference is the estimate's leakage and the filter's memory at the
    window's start)."""
    row, dt, t, data, _ = iso_run
    a = data["a_b"][t >= WARMUP - 1e-9]
    f, g = signal.welch(a, fs=1 / dt, nperseg=int(8 / dt))
    keep = f > 0.1
    a_w = float(np.sqrt(np.trapezoid(wk(f[keep]) ** 2 * g[keep], f[keep])))
    print(f"a_w: main job {row['a_w_centre']:.5f}, Welch {a_w:.5f} m/s^2")
    assert a_w == pytest.approx(row["a_w_centre"], rel=0.03)


def test_a_chirp_road_through_the_fmus_gives_the_linear_models_transmissibility(main_job):
    """The Road FMU's logarithmic chirp (10 mm, 0.5 .. 30 Hz at 60 km/h over 60 s, 0 after it)
    through the three-FMU loop from rest, run on until the response has died out: the loop is
    linear and starts and ends at rest, so FFT(a_b) / FFT(front road height) over the whole record
    is its frequency response, of a_b and of the front dynamic tyre load (the rear road is the same a wheelbase later, as in the model's
    H_f + H_r e^(-j w tau)). Within 2 % of the model's |a_b / road| and |F_dyn,f / road| at each of its frequencies
    from 1 to 20 Hz, read off the record's 1 / T grid by linear interpolation."""
    roads, responses = main_job
    step, t_end = 2e-3, CHIRP_END
    t, data = three_fmu_loop(dict(profile=3, speed=roads["speed"]), t_end, step, 1)
    road = data["road_height_front"]
    k_tf = start(load("HalfCar"), "k_tf")
    f = np.fft.rfftfreq(len(t), step)
    model_f = np.array(responses["frequencies"])
    band = (model_f >= 1.0) & (model_f <= 20.0)
    for name, response in (("a_b", data["a_b"]), ("tyre_load_front", -k_tf * data["tyre_deflection_front"])):
        measured = np.abs(np.fft.rfft(response) / np.fft.rfft(road))
        model = np.array(responses["runs"][CONTROLLER][name])
        error = np.abs(np.interp(model_f[band], f, measured) / model[band] - 1)
        worst = int(np.argmax(error))
        print(f"{name}: worst {error[worst]:.3%} at {model_f[band][worst]:.2f} Hz; median {np.median(error):.3%}")
        assert np.all(error < 0.02), (name, model_f[band][worst], error[worst])


@pytest.mark.parametrize("args,message", [
    (["--road-classes", "Z"], "not an ISO 8608 class"),
    (["--road-classes", ","], "no class given"),
    (["--road-seed", "-1"], "whole number from 0 to 2147483647"),
    (["--road-time", "0"], "must be positive"),
    (["--road-speed", "fast"], "not a number"),
    (["--road-table", "/nonexistent/road.csv"], "no such file"),
    (["--road-table", str(REPO / "tests" / "python" / "test_ride_loop.py")], "expected two (distance, height)"),
])
def test_bad_road_options_are_reported_in_one_line(args, message, tmp_path):
    result = run_binary("--out", str(tmp_path), "--roads", *args, check=False)
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "panicked" not in result.stderr


def test_a_road_of_the_next_class_doubles_every_figure_of_a_linear_loop(main_job):
    """ISO 8608 classes differ by 4 in Gd(n0): for one seed the class D road is exactly twice the
    class C one (src/design/ride/iso8608.rs), so every figure of the linear loop doubles, through
    the FMUs, the master and the metrics, to rounding."""
    roads, _ = main_job
    rows = {r["class"]: r for r in roads["runs"] if r["run"] == CONTROLLER}
    homogeneous = ["a_w_centre", "a_w_seat", "rms_a_b", "tyre_load_front", "tyre_load_rear", "tyre_load_ratio_front",
                   "sws_rms_front", "sws_peak_rear", "rms_u1", "peak_u2"]
    for name in homogeneous:
        assert rows[DOUBLE][name] == pytest.approx(2 * rows[CLASS][name], rel=1e-12), name
    assert rows[DOUBLE]["mean_power"] == pytest.approx(4 * rows[CLASS]["mean_power"], rel=1e-12)


def test_help_explains_the_road_options():
    text = run_binary("--help").stdout
    for option in ("--roads", "--road-classes", "--road-speed", "--road-seed", "--road-time", "--road-warmup", "--seat",
                   "--report"):
        assert option in text, option


def test_a_loop_that_diverges_on_the_road_has_one_line_and_no_figures(tmp_path):
    """DecentralizedPID is unstable when sampled at 5 ms (test_main_job.py): on the road too its run
    ends where it blows up, the table and the report say so in one line, and no figure is given."""
    report = tmp_path / "sub" / "report.html"
    result = run_binary("--controllers", "DecentralizedPID", "--vehicle", "paper", "--no-open-loop", "--step", "5e-3",
                        "--no-plots", "--road-step", "5e-3",
                        "--road-classes", "A", "--road-time", "5", "--report", str(report),
                        "--out", str(tmp_path), check=False)
    assert result.returncode == 0 and "panicked" not in result.stderr, result.stderr
    row = json.loads((tmp_path / "roads.json").read_text())["runs"][0]
    assert row["diverged_at"] is not None and "a_w_centre" not in row
    line = f"DecentralizedPID: the loop diverged at t = {row['diverged_at']:.4f} s: no figures"
    assert line in result.stdout
    html = report.read_text()
    assert line in html
    road_tables = html.split('id="roads"', 1)[1].split('id="transmissibility"', 1)[0]
    assert 'data-run="DecentralizedPID"' not in road_tables


def test_a_measured_road_from_the_road_fmus_resources_is_the_same_file_given_by_path(tmp_path):
    """--road-table with the name of the table Road.fmu ships (a 75 mm road hump from 10 m): the
    FMU finds it in its resources folder, which the master hands to fmi2Instantiate, and the run is
    bit for bit the one with the same file given by its path."""
    with zipfile.ZipFile(REPO / "fmu" / "Road.fmu") as fmu:
        (tmp_path / "hump.csv").write_bytes(fmu.read("resources/road_profile.csv"))
    rows = []
    for table, out in (("road_profile.csv", tmp_path / "shipped"), (str(tmp_path / "hump.csv"), tmp_path / "given")):
        run_binary("--controllers", "LQR", "--vehicle", "paper", "--no-plots", "--end", "1", "--roads", "--road-classes", "none",
                   "--road-table", table, "--road-time", "3", "--road-warmup", "0", "--out", str(out))
        rows.append(json.loads((out / "roads.json").read_text())["runs"])
    for shipped, given in zip(*rows):
        assert shipped["class"] == "table" and shipped["sws_peak_front"] > 0.03, shipped
        assert shipped == given
