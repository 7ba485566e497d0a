"""The packaged Road FMU (fmu/Road.fmu) through fmpy, against independent computations: the
profile formulas written here, the ISO 8608 class PSDs Gd(n) (scipy.signal.welch), the Python
re-implementation of the ISO generator (tests/reference/ride/iso8608_reference.json), the circular arc
of the road hump it ships, and HalfCar's own built-in bump.

The road under the rear wheel is the front one a wheelbase later in distance; the ISO roads repeat
bit for bit from their seed; bad calls are refused like those of every FMU.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.optimize
import scipy.signal

from fmpy import simulate_fmu
from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference
from fmpy.validation import validate_fmu

from support.cosim import load
from support.fmi import REFERENCE_DIR, assert_bad_call_refused, initialize

V_DEFAULT = 60.0 / 3.6
WHEELBASE_DEFAULT = 1.271 + 1.71299
# ISO 8608: Gd(n0) of classes A..H (1e-6 m^3 x 4^k), n0 = 0.1 cycles/m, w = 2
GD_N0 = [16e-6 * 4 ** k for k in range(8)]
N0 = 0.1


def road():
    return load("Road")


def set_parameters(slave, fmu, params: dict) -> None:
    """Sets each parameter with the setter of its declared type."""
    types = {v.name: v.type for v in fmu.md.modelVariables}
    for name, value in params.items():
        kind = types[name]
        if kind == "Integer":
            slave.setInteger([fmu.vr[name]], [int(value)])
        elif kind == "Boolean":
            slave.setBoolean([fmu.vr[name]], [bool(value)])
        elif kind == "String":
            slave.setString([fmu.vr[name]], [str(value)])
        else:
            slave.setReal([fmu.vr[name]], [float(value)])


def sample(params: dict, times: np.ndarray) -> dict[str, np.ndarray]:
    """road_front, road_rear and their output derivatives at `times` (increasing, from 0), one
    doStep from each to the next."""
    fmu = road()
    s = fmu.slave("road")
    try:
        s.setupExperiment(startTime=0.0)
        set_parameters(s, fmu, params)
        s.enterInitializationMode()
        s.exitInitializationMode()
        names = ("road_front", "road_rear")
        refs = (fmi2ValueReference * 2)(*[fmu.vr[n] for n in names])
        orders = (fmi2Integer * 2)(1, 1)
        y, dy = (fmi2Real * 2)(), (fmi2Real * 2)()
        out = np.empty((len(times), 4))
        c = s.component
        t_prev = 0.0
        for k, t in enumerate(times):
            if t > t_prev:
                s.fmi2DoStep(c, t_prev, t - t_prev, fmi2True)
                t_prev = t
            s.fmi2GetReal(c, refs, 2, y)
            s.fmi2GetRealOutputDerivatives(c, refs, 2, orders, dy)
            out[k] = (y[0], y[1], dy[0], dy[1])
        return {"front": out[:, 0], "rear": out[:, 1], "front_rate": out[:, 2], "rear_rate": out[:, 3]}
    finally:
        s.freeInstance()


def test_road_fmu_validates():
    assert validate_fmu(str(road().path)) == []


def test_default_wheelbase_and_speed_are_the_plants():
    plant, fmu = load("HalfCar"), road()
    starts = {v.name: v.start for v in fmu.md.modelVariables}
    plant_starts = {v.name: v.start for v in plant.md.modelVariables}
    assert float(starts["wheelbase"]) == float(plant_starts["b1"]) + float(plant_starts["b2"])
    for name in ("speed", "bump_height", "bump_length", "bump_time"):
        assert starts[name] == plant_starts[name], name


# ------------------------------------------------------------------------------ the profiles


def cosine_bump(x, height, length, start):
    """Eq. (1) in distance."""
    s = np.asarray(x) - start
    on = (s >= 0) & (s <= length)
    return np.where(on, 0.5 * height * (1 - np.cos(2 * np.pi * s / length)), 0.0)


def test_bump_and_pothole_are_eq_1_under_both_wheels():
    t = np.arange(0, 4.0, 2e-4)
    for height in (0.1, -0.05):
        got = sample({"bump_height": height, "bump_time": 1.5}, t)
        x = V_DEFAULT * t
        start = V_DEFAULT * 1.5
        assert np.max(np.abs(got["front"] - cosine_bump(x, height, 0.5, start))) < 1e-14
        assert np.max(np.abs(got["rear"] - cosine_bump(x - WHEELBASE_DEFAULT, height, 0.5, start))) < 1e-14
        assert np.min(got["front"]) == pytest.approx(min(height, 0.0), abs=1e-6)
        assert np.max(got["front"]) == pytest.approx(max(height, 0.0), abs=1e-6)


def test_sine_and_chirps_are_their_formulas_with_their_rates():
    t = np.arange(0, 12.0, 1e-3)
    x = 3.0 + V_DEFAULT * t
    a_sine, wavelength = 0.02, 7.0
    k = 2 * np.pi / wavelength
    cases = [({"profile": 2, "sine_amplitude": a_sine, "sine_wavelength": wavelength}, a_sine,
              lambda x: (a_sine * np.sin(k * x), a_sine * k * np.cos(k * x)))]
    na, nb, big_s, a, x_c = 0.05, 1.5, 150.0, 0.01, 3.0 + V_DEFAULT * 1.0
    r = nb / na
    sweeps = {
        # (theta(s), n(s)): theta' = 2 pi n, theta(0) = 0
        True: (lambda s: 2 * np.pi * na * big_s * (r ** (s / big_s) - 1) / math.log(r),
               lambda s: na * r ** (s / big_s)),
        False: (lambda s: 2 * np.pi * (na * s + (nb - na) * s ** 2 / (2 * big_s)),
                lambda s: na + (nb - na) * s / big_s),
    }
    for logarithmic, (theta, n) in sweeps.items():
        # the sweep ends on its last zero at or before S
        last = math.pi * math.floor(theta(big_s) / math.pi)
        end = scipy.optimize.brentq(lambda s: theta(s) - last, 0.0, big_s, xtol=1e-13)

        def chirp(x, theta=theta, n=n, end=end):
            s = np.asarray(x) - x_c
            inside = (s >= 0) & (s <= end)
            s = np.clip(s, 0.0, end)
            return (np.where(inside, a * np.sin(theta(s)), 0.0),
                    np.where(inside, a * np.cos(theta(s)) * 2 * np.pi * n(s), 0.0))

        params = {"profile": 3, "chirp_amplitude": a, "chirp_start_frequency": na, "chirp_end_frequency": nb,
                  "chirp_length": big_s, "chirp_logarithmic": logarithmic, "chirp_time": 1.0}
        cases.append((params, a, chirp))
    for params, amplitude, h in cases:
        got = sample({**params, "start_distance": 3.0}, t)
        for wheel, at in (("front", x), ("rear", x - WHEELBASE_DEFAULT)):
            height, slope = h(at)
            assert np.count_nonzero(height) > 1000
            assert np.max(np.abs(got[wheel] - height)) < 1e-9 * amplitude, (params, wheel)
            rate_scale = np.max(np.abs(V_DEFAULT * slope))
            assert np.max(np.abs(got[f"{wheel}_rate"] - V_DEFAULT * slope)) < 1e-9 * rate_scale, (params, wheel)


def watts_hump(x):
    """The circular arc of chord 3.7 m and height 0.075 m from 10 m of road_profile.csv."""
    c, height, start = 3.7, 0.075, 10.0
    radius = (c * c / 4 + height * height) / (2 * height)
    d = np.asarray(x) - (start + c / 2)
    on = np.abs(d) <= c / 2
    return np.where(on, np.sqrt(np.maximum(radius ** 2 - d ** 2, 0.0)) - (radius - height), 0.0)


def test_the_shipped_table_is_the_road_hump_read_from_the_fmu_resources():
    # the table's rows every 0.05 m: at each the interpolant is the row, the arc to its 0.1 um
    # rounding; between rows, away from the arc's kinked ends, within 1 um of the arc
    speed = 5.0
    rows = np.arange(0, 401) * 0.05
    got = sample({"profile": 5, "speed": speed}, rows / speed)
    assert np.max(np.abs(got["front"] - watts_hump(rows))) <= 5.1e-8
    assert np.max(got["front"]) == pytest.approx(0.075, abs=1e-7)
    middle = np.arange(10.2, 13.5, 0.0123)
    got = sample({"profile": 5, "speed": speed}, middle / speed)
    assert np.max(np.abs(got["front"] - watts_hump(middle))) < 1e-6


@pytest.mark.parametrize("profile", [1, 2, 3, 4, 5])
def test_the_rear_wheel_sees_the_front_one_wheelbase_over_speed_later_bit_for_bit(profile):
    # 16 m/s and 2 m: 1/8 s, 128 points of 2^-10 s; every distance 16 t - 2 is exact
    params = {"profile": profile, "speed": 16.0, "wheelbase": 2.0, "bump_time": 0.5, "chirp_length": 30.0}
    t = np.arange(0, 3072) / 1024.0
    got = sample(params, t)
    assert np.count_nonzero(got["front"]) > 20
    assert np.array_equal(got["rear"][128:], got["front"][:-128])
    assert np.array_equal(got["rear_rate"][128:], got["front_rate"][:-128])


# ------------------------------------------------------------------------------ ISO 8608


def iso_run(iso_class: int, seed: int, length: float = 8192.0, speed: float = 20.0, dt: float = 1 / 160):
    """road_front over `length` metres of the road of a class and seed, every speed dt = 1/8 m."""
    t = np.arange(int(round(length / (speed * dt)))) * dt
    params = {"profile": 4, "iso_class": iso_class, "iso_seed": seed, "iso_length": length, "speed": speed}
    return sample(params, t)["front"], speed * dt


def band_errors_db(heights: np.ndarray, dx: float, iso_class: int) -> list[tuple[float, float]]:
    """Welch (Hann, 512 m segments, 50 % overlap) of the spatial series, averaged in one-third-octave
    bands centred on 10^(m/10) cycles/m, m = -17..4 (inside the standard band 0.011..2.83), against
    the mean of Gd(n) over the same bins: 10 log10(estimate / Gd)."""
    segment = int(round(512 / dx))
    f, psd = scipy.signal.welch(heights, fs=1.0 / dx, window="hann", nperseg=segment, noverlap=segment // 2,
                                detrend=False, scaling="density")
    errors = []
    for m in range(-17, 5):
        centre = 10.0 ** (m / 10.0)
        band = (f >= centre * 2 ** (-1 / 6)) & (f < centre * 2 ** (1 / 6)) & (f > 0)
        target = np.mean(GD_N0[iso_class] * (N0 / f[band]) ** 2)
        errors.append((centre, 10 * math.log10(np.mean(psd[band]) / target)))
    return errors


@pytest.mark.parametrize("iso_class", range(8), ids=list("ABCDEFGH"))
def test_iso_road_has_the_psd_of_its_class_within_1_5_db(iso_class):
    heights, dx = iso_run(iso_class, seed=iso_class + 11)
    errors = band_errors_db(heights, dx, iso_class)
    worst = max(abs(e) for _, e in errors)
    print(f"class {'ABCDEFGH'[iso_class]}: worst band {worst:.2f} dB")
    for centre, db in errors:
        assert abs(db) <= 1.5, f"band {centre:.3f} cycles/m: {db:+.2f} dB"


def test_another_seed_gives_another_road_with_the_same_psd_and_the_same_seed_the_same_road():
    one, dx = iso_run(2, seed=1)
    two, _ = iso_run(2, seed=2)
    again, _ = iso_run(2, seed=1)
    assert one.tobytes() == again.tobytes()
    correlation = np.mean(one * two) / (np.std(one) * np.std(two))
    assert abs(correlation) < 0.05, correlation
    assert np.std(one) / np.std(two) == pytest.approx(1.0, abs=0.1)
    for heights in (one, two):
        for centre, db in band_errors_db(heights, dx, 2):
            assert abs(db) <= 1.5, f"band {centre:.3f}: {db:+.2f} dB"


def test_iso_road_is_the_python_reimplementation_of_the_generator():
    # class C, seed 1, 1000 m: the reference's direct trigonometric sums at x_j = j/32 m
    ref = json.loads((REFERENCE_DIR / "ride" / "iso8608_reference.json").read_text())
    heights, slopes = np.array(ref["heights"]), np.array(ref["slopes"])
    speed = 16.0
    t = np.arange(len(heights)) / (32 * speed)
    got = sample({"profile": 4, "iso_class": 2, "iso_seed": 1, "iso_length": 1000.0, "speed": speed}, t)
    assert np.max(np.abs(got["front"] - heights)) < 1e-12 * np.max(np.abs(heights))
    assert np.max(np.abs(got["front_rate"] - speed * slopes)) < 1e-12 * speed * np.max(np.abs(slopes))
    fmu = road()
    s = fmu.slave("period")
    try:
        initialize(s, stop=None)
        assert s.getReal([fmu.vr["iso_period"]]) == [0.0]
        s.reset()
        set_parameters(s, fmu, {"profile": 4, "iso_length": 1000.0})
        initialize(s, stop=None)
        assert s.getReal([fmu.vr["iso_period"]]) == [ref["period"]]
    finally:
        s.freeInstance()


# ------------------------------------------------------------------------------ HalfCar on the road


def test_half_car_driven_by_the_road_fmu_gives_the_built_in_bump_within_1e_9_of_the_peak():
    """HalfCar with bump_height = 0, its road_front/road_rear from Road.fmu as ramps (output ->
    input derivatives), against HalfCar with its built-in bump (exact at any step) on the same grid.
    The ramps miss the road by r'' tau^2/2 within a step, which leaves x_b low by (h^2/6) a_b(t)
    (tests/road.rs): 1e-9 of the peak needs h <= 2.5e-6 s while a wheel is on the bump. Elsewhere
    the road is flat and the ramps exact, so the run takes 2^-19 s from 2.875 s to 3.25 s only."""
    coarse, fine = 2.0 ** -10, 2.0 ** -19
    times = np.concatenate([np.arange(0, 2944) * coarse, 2.875 + np.arange(0, 196608) * fine,
                            3.25 + np.arange(0, 6913) * coarse])
    plant_fmu, road_fmu = load("HalfCar"), road()
    pvr, rvr = plant_fmu.vr, road_fmu.vr
    reference, driven, r = plant_fmu.slave("builtin"), plant_fmu.slave("driven"), road_fmu.slave("road")
    try:
        for s in (reference, driven, r):
            s.setupExperiment(startTime=0.0)
        driven.setReal([pvr["bump_height"]], [0.0])
        for s in (reference, driven, r):
            s.enterInitializationMode()
            s.exitInitializationMode()
        road_refs = (fmi2ValueReference * 2)(rvr["road_front"], rvr["road_rear"])
        plant_refs = (fmi2ValueReference * 2)(pvr["road_front"], pvr["road_rear"])
        out_refs = (fmi2ValueReference * 2)(pvr["x_b"], pvr["phi"])
        orders = (fmi2Integer * 2)(1, 1)
        y, dy, a, b = (fmi2Real * 2)(), (fmi2Real * 2)(), (fmi2Real * 2)(), (fmi2Real * 2)()
        rc, dc, refc = r.component, driven.component, reference.component
        trace = np.empty((len(times) - 1, 4))
        for k in range(len(times) - 1):
            t, h = times[k], times[k + 1] - times[k]
            r.fmi2GetReal(rc, road_refs, 2, y)
            r.fmi2GetRealOutputDerivatives(rc, road_refs, 2, orders, dy)
            driven.fmi2SetReal(dc, plant_refs, 2, y)
            driven.fmi2SetRealInputDerivatives(dc, plant_refs, 2, orders, dy)
            for s, c in ((r, rc), (driven, dc), (reference, refc)):
                s.fmi2DoStep(c, t, h, fmi2True)
            reference.fmi2GetReal(refc, out_refs, 2, a)
            driven.fmi2GetReal(dc, out_refs, 2, b)
            trace[k] = (a[0], a[1], b[0], b[1])
    finally:
        for s in (reference, driven, r):
            s.freeInstance()
    for name, i in (("x_b", 0), ("phi", 1)):
        peak = np.max(np.abs(trace[:, i]))
        error = np.max(np.abs(trace[:, i] - trace[:, i + 2]))
        print(f"{name}: error {error:.3e} = {error / peak:.3e} of the peak {peak:.4e}")
        assert error < 1e-9 * peak, (name, error, peak)
    assert np.max(np.abs(trace[:, 0])) == pytest.approx(6.159e-3, rel=1e-3)


# ------------------------------------------------------------------------------ Model Exchange


def test_model_exchange_gives_the_co_simulation_road():
    fmu = road()
    t = np.arange(0, 4.0, 1e-3)
    expected = cosine_bump(V_DEFAULT * t, 0.1, 0.5, V_DEFAULT * 3.0)
    result = simulate_fmu(str(fmu.path), fmi_type="ModelExchange", stop_time=4.0, output_interval=1e-3,
                          output=["road_front", "road_rear"])
    got = np.interp(t, result["time"], result["road_front"])
    assert np.max(np.abs(got - expected)) < 1e-12
    rear = np.interp(t, result["time"], result["road_rear"])
    assert np.max(np.abs(rear - cosine_bump(V_DEFAULT * t - WHEELBASE_DEFAULT, 0.1, 0.5, V_DEFAULT * 3.0))) < 1e-12


# ------------------------------------------------------------------------------ bad calls


def _table(path):
    def call(s, vr):
        s.setInteger([vr["profile"]], [5])
        s.setString([vr["table_file"]], [path])
        s.exitInitializationMode()
    return call


BAD_CALLS = [
    ("doStep_before_initialization", "instantiated", lambda s, vr: s.doStep(0.0, 1e-3), "not allowed in state"),
    ("getReal_unknown_value_reference", "initialized", lambda s, vr: s.getReal([9999]), "unknown value reference"),
    ("setReal_output_road_front", "initialized", lambda s, vr: s.setReal([vr["road_front"]], [1.0]), "cannot set"),
    ("setReal_speed_nan", "instantiated", lambda s, vr: s.setReal([vr["speed"]], [math.nan]), "not finite"),
    ("setReal_speed_negative", "instantiated", lambda s, vr: s.setReal([vr["speed"]], [-1.0]), "out of range"),
    ("setInteger_profile_unknown", "instantiated", lambda s, vr: s.setInteger([vr["profile"]], [6]), "out of range"),
    ("setInteger_iso_class_i", "instantiated", lambda s, vr: s.setInteger([vr["iso_class"]], [8]), "out of range"),
    ("setInteger_iso_seed_negative", "instantiated", lambda s, vr: s.setInteger([vr["iso_seed"]], [-1]),
     "out of range"),
    ("setReal_parameter_after_initialization", "initialized", lambda s, vr: s.setReal([vr["speed"]], [20.0]),
     "not allowed"),
    ("setString_table_after_initialization", "initialized",
     lambda s, vr: s.setString([vr["table_file"]], ["x.csv"]), "not allowed"),
    ("doStep_negative_step", "initialized", lambda s, vr: s.doStep(0.0, -1e-3), "step size"),
    ("getInteger_on_real", "initialized", lambda s, vr: s.getInteger([vr["road_front"]]), "not of type"),
    ("getString_on_integer", "initialized", lambda s, vr: s.getString([vr["profile"]]), "not of type"),
    ("iso_band_above_nyquist", "initializationMode",
     lambda s, vr: (s.setInteger([vr["profile"]], [4]), s.setReal([vr["iso_band_high"]], [16.0]),
                    s.exitInitializationMode()), "nyquist"),
    ("table_file_missing", "initializationMode", _table("/nonexistent/profile.csv"),
     "cannot read the road profile table /nonexistent/profile.csv"),
    ("table_file_not_csv", "initializationMode", _table("../modelDescription.xml"),
     "expected two (distance, height)"),
]


@pytest.mark.parametrize("state,call,expected", [c[1:] for c in BAD_CALLS], ids=[c[0] for c in BAD_CALLS])
def test_bad_call_to_the_road_is_refused(state, call, expected):
    fmu = road()
    categories = {c.name for c in fmu.md.logCategories}
    assert_bad_call_refused(fmu.unzipdir, fmu.md, fmu.vr, categories, state, call, expected, probe="road_front")
