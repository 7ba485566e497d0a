"""The presets of docs/LEVELS.md against computations that share no code with the FMUs.

DecentralizedHinf presets 1 and 2 in Model Exchange. The reference is slycot's sb10fd design of the
same weight (tests/reference/hinf/hinf_reference.py, at the gamma its bisection found, 1.01 gamma_opt),
and its closed loop with the linear plant over the bump is exact: the matrix exponential of the loop
with the cosine bump as autonomous states, piecewise between the four times a wheel gets on or off it
(halfcar_reference.simulate_expm). The FMUs: HalfCar and DecentralizedHinf as Model Exchange
instances, their states stacked and integrated together by scipy's BDF, stopping at the plant's time
events. The loop is linear, so its Jacobian is constant: it is taken once from the FMUs' derivatives
(a column per unit state) and the integration runs in the coordinates that balance it. Tolerances:
x_b and phi, the signals at picometres, get their own absolute tolerance (ATOL_BODY); every other
state ATOL_OTHER. The states the FMUs nominate (fmi2GetNominalsOfContinuousStates) do not do:
HalfCar's nominals are its open-loop peaks (x_b 3.6e-2 m), 8e7 times preset 2's, and a tolerance on
the body's velocities near their nominals stalls the Newton iteration on the rounding of the loop's
1e12 gains (steps of 1e-8 s). Asserted: max |y_ME - y_ref| over 0 .. T_ME within 1 % of the
reference's peak, for x_b, phi, u1, u2.

DecentralizedPID preset 1 (z1 = 3, z2 = 6, N = 1e4, w_c1 = 18.93, w_c2 = 3 rad/s). The controller is
tests/reference/controllers/designs.py's (the tuning rule of DESIGNS.md section 4, from the plant
matrices of halfcar_reference.py); its floor (examples/pid_levels.rs): MIMO closed loop stable, every
gain crossover of both loops broken at a plant input with PM >= 30 deg, the closed-loop pole nearest
j sqrt(k_tf / m_wf) no less damped than the open loop's. Asserted: the FMU's gains and reported
damping, and the figures docs/LEVELS.md states, within 1 % of these; and that the preset is a local
optimum of the search's grid: each neighbour one grid step away in one coordinate either fails the
floor or has a larger peak |x_b|.
"""

from __future__ import annotations

import json
import math
import sys
from ctypes import c_double

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from fmpy.fmi2 import fmi2ValueReference

from support.fmi import REFERENCE_DIR, set_params
from support.cosim import closed_loop, load
import support.model_exchange as support_me

sys.path.insert(0, str(REFERENCE_DIR))
sys.path.insert(0, str(REFERENCE_DIR / "hinf"))
sys.path.insert(0, str(REFERENCE_DIR / "controllers"))
import halfcar_reference as hr  # noqa: E402

SIGNALS = ("x_b", "phi", "u1", "u2")
WITHIN = 0.01                # 1 % of the reference's peak
BUMP_CASE = hr.Case("bump", hr.BUMP["bump_height"], [0.0, 0.0])

# ------------------------------------------------------------------------------------------------
# DecentralizedHinf in Model Exchange
# ------------------------------------------------------------------------------------------------
HINF_PRESETS = {1: "DecentralizedHinf_preset1", 2: "DecentralizedHinf_preset2"}
T_ME = 4.0                   # both wheels are off the bump from 3.209 s; every peak is before 3.3 s
RTOL = 1e-6
ATOL_BODY = 1e-14            # x_b (m), phi (rad): 2.4e-5 of preset 2's peak x_b
ATOL_OTHER = 1e-4


def exact_hinf_reference(name: str):
    """(time, {signal: samples}) of slycot's design of the weight `name` with the plant, exact."""
    import hinf_reference as hinf
    with open(REFERENCE_DIR / "hinf" / "hinf_reference.json") as fh:
        gamma = json.load(fh)[name]["gamma"]
    A, B, E, C = hr.build_matrices(hr.PARAMS)
    d = hinf.decentralized_design(A, B, C, gamma=gamma, name=name)
    Acl, Ecl, Ccl = hinf.plant_loop(A, B, E, C, d["K"])
    ts, X = hinf.simulate_balanced(Acl, Ecl, BUMP_CASE)
    Y = X @ Ccl[:4].T
    return ts, dict(zip(SIGNALS, Y.T))


class MeInstance(support_me.MeInstance):
    """The support instance with preallocated state arrays, for raw fmi2 calls in the right-hand side."""

    def __init__(self, model_identifier: str, params: dict | None = None):
        super().__init__(model_identifier, params)
        self.x, self.dx = (c_double * self.n)(), (c_double * self.n)()
        self.x_view, self.dx_view = np.ctypeslib.as_array(self.x), np.ctypeslib.as_array(self.dx)

    def refs(self, names):
        return (fmi2ValueReference * len(names))(*[self.vr[n] for n in names]), len(names)


def hinf_in_model_exchange(preset: int, times: np.ndarray, rtol=RTOL, atol_body=ATOL_BODY, atol_other=ATOL_OTHER):
    """x_b, phi, u1, u2 at `times` of HalfCar + DecentralizedHinf (`preset`) integrated together
    (module docstring); also the number of right-hand sides evaluated."""
    plant, ctrl = MeInstance("HalfCar"), MeInstance("DecentralizedHinf", {"preset": preset})
    try:
        P, K = plant.model, ctrl.model
        links = [n for n in ctrl.fmu.variables("input") if n in plant.fmu.variables("output")]
        (y_out, ny), (c_in, _) = plant.refs(links), ctrl.refs(links)
        (c_out, nu), (p_in, _) = ctrl.refs(["u1", "u2"]), plant.refs(["u1", "u2"])
        (recorded, nr) = plant.refs(["x_b", "phi"])
        y, u, rec = (c_double * ny)(), (c_double * nu)(), (c_double * nr)()
        n_p, n = plant.n, plant.n + ctrl.n
        calls = [0]

        def connect(t, z):
            P.fmi2SetTime(P.component, t)
            K.fmi2SetTime(K.component, t)
            plant.x_view[:], ctrl.x_view[:] = z[:n_p], z[n_p:]
            P.fmi2SetContinuousStates(P.component, plant.x, n_p)
            K.fmi2SetContinuousStates(K.component, ctrl.x, ctrl.n)
            P.fmi2GetReal(P.component, y_out, ny, y)
            K.fmi2SetReal(K.component, c_in, ny, y)
            K.fmi2GetReal(K.component, c_out, nu, u)
            P.fmi2SetReal(P.component, p_in, nu, u)

        def rhs(t, z):
            calls[0] += 1
            connect(t, z)
            P.fmi2GetDerivatives(P.component, plant.dx, n_p)
            K.fmi2GetDerivatives(K.component, ctrl.dx, ctrl.n)
            return np.concatenate([plant.dx_view, ctrl.dx_view])

        # the Jacobian of the linear loop, one column per unit state, before the bump (d = 0)
        f0 = rhs(0.0, np.zeros(n))
        J = np.column_stack([rhs(0.0, np.eye(n)[i]) - f0 for i in range(n)])
        _, (D, _) = sla.matrix_balance(J, permute=False, separate=True)     # z = D z~
        Jb = J * D[None, :] / D[:, None]
        atol = np.full(n, atol_other)
        states = [d.variable.derivative.name for d in plant.fmu.md.derivatives]
        for name in ("x_b", "phi"):
            atol[states.index(name)] = atol_body

        def rhs_balanced(t, zb):
            return rhs(t, zb * D) / D

        z, t = np.zeros(n), 0.0
        out = np.full((len(times), 4), np.nan)
        while t < times[-1]:
            stop = min(plant.next_event or times[-1], times[-1])
            inside = (times >= t) & (times <= stop)
            sol = solve_ivp(rhs_balanced, (t, stop), z / D, method="BDF", t_eval=np.union1d(times[inside], [stop]),
                            rtol=rtol, atol=atol / D, jac=Jb)
            assert sol.success, sol.message
            for k, tk in enumerate(sol.t):
                i = np.searchsorted(times, tk)
                if i < len(times) and times[i] == tk:
                    connect(tk, sol.y[:, k] * D)
                    P.fmi2GetReal(P.component, recorded, nr, rec)
                    out[i] = [rec[0], rec[1], u[0], u[1]]
            z, t = sol.y[:, -1] * D, stop
            if plant.next_event is not None and stop == plant.next_event:
                connect(t, z)
                for m in (P, K):
                    m.enterEventMode()
                plant.next_event = plant.event_update()
                ctrl.event_update()
                for m in (P, K):
                    m.enterContinuousTimeMode()
        assert not np.isnan(out).any()
        return dict(zip(SIGNALS, out.T)), calls[0]
    finally:
        plant.free()
        ctrl.free()


@pytest.mark.parametrize("preset", sorted(HINF_PRESETS))
def test_decentralized_hinf_preset_in_model_exchange_within_1_percent_of_slycot(preset):
    ts, ref = exact_hinf_reference(HINF_PRESETS[preset])
    times = ts[ts <= T_ME + 1e-12]
    got, calls = hinf_in_model_exchange(preset, times)
    for signal in SIGNALS:
        r = ref[signal][: len(times)]
        peak = np.max(np.abs(r))
        error = float(np.max(np.abs(got[signal] - r)) / peak)
        print(f"DecentralizedHinf preset {preset} ME ({calls} right-hand sides) {signal}: peak {peak:.4e}, "
              f"max error {error:.2e} of it")
        assert error < WITHIN, (signal, error)


# ------------------------------------------------------------------------------------------------
# DecentralizedPID preset 1
# ------------------------------------------------------------------------------------------------
PID_PRESET = dict(z1=3.0, ratio=2.0, N=1e4, w_c1=18.93, w_c2=3.0)     # z2 = ratio z1
PM_FLOOR = 30.0
# examples/pid_levels.rs's grid: w_c1, w_c2 = 3 .. 3000 rad/s in 16 logarithmic steps, z1, z2 / z1, N
PID_GRID = dict(z1=[0.1, 0.3, 1.0, 3.0, 10.0, 30.0], ratio=[2.0, 5.0, 20.0], N=[100.0, 300.0, 1000.0, 3000.0, 1e4],
                w_c1=list(np.logspace(math.log10(3.0), math.log10(3000.0), 16)),
                w_c2=list(np.logspace(math.log10(3.0), math.log10(3000.0), 16)))
# docs/LEVELS.md, "DecentralizedPID" (main job, --set DecentralizedPID.preset=1, 2e-4 s)
PID_DOCUMENTED = dict(x_b=2.201e-3, phi=3.669e-3, u1=2.346e3, u2=188.9, worst_pm=52.3, wheel_hop_damping=0.3239)
PID_FMU_STEP = 2e-4
PID_MARGIN_GRID = np.logspace(-3.0, 6.0, 9001)


def pid_floor_and_peaks(z1, ratio, N, w_c1, w_c2, bump=True):
    """designs.py's decentralized PID of this tuning: its floor's figures and its exact bump peaks."""
    import designs
    plant = designs.Plant()
    ctrl = designs.decentralized_pid(plant, wc=(w_c1, w_c2), z1=z1, z2=z1 * ratio, N=N)
    Acl, Bcl, Ccl, _, _ = designs.closed_loop(plant, ctrl)
    wheel_hop = 1j * math.sqrt(hr.PARAMS["k_tf"] / hr.PARAMS["m_wf"])

    def damping_near_wheel_hop(poles):
        p = poles[np.argmin(np.abs(poles - wheel_hop))]
        return float(-p.real / abs(p))

    poles = np.linalg.eigvals(Acl)
    crossovers = []
    for j in range(2):
        L, L_batch = designs.input_loop_gain(plant, ctrl, j)
        crossovers += designs.margins(L, L_batch, grid=PID_MARGIN_GRID)["gain_crossovers"]
    out = dict(stable=bool(np.all(poles.real < 0)), wheel_hop_damping=damping_near_wheel_hop(poles),
               open_loop_damping=damping_near_wheel_hop(np.linalg.eigvals(plant.A)),
               worst_pm=min((pm for _, pm in crossovers), default=None), loops=ctrl.info["loops"],
               design_pm=[designs.margins(L, None, wc, grid=PID_MARGIN_GRID)["phase_margin_deg"]
                          for _, L, wc in ctrl.design_loops])
    out["passes"] = (out["stable"] and out["worst_pm"] is not None and out["worst_pm"] >= PM_FLOOR
                     and out["wheel_hop_damping"] >= out["open_loop_damping"])
    if bump:
        _, X = hr.simulate_expm(Acl, None, Bcl[:, :2], BUMP_CASE)
        out.update(zip(SIGNALS, np.max(np.abs(X @ Ccl[:4].T), axis=0)))
    return out


@pytest.fixture(scope="module")
def pid_preset():
    return pid_floor_and_peaks(**PID_PRESET)


def test_decentralized_pid_preset_passes_the_floor_at_the_documented_figures(pid_preset):
    r = pid_preset
    print("DecentralizedPID preset 1 (python-control/scipy): " + ", ".join(
        f"{k} {r[k]:.5g}" for k in ("worst_pm", "wheel_hop_damping", "open_loop_damping", *SIGNALS)))
    assert r["passes"]
    for name, documented in PID_DOCUMENTED.items():
        assert abs(r[name] / documented - 1) < WITHIN, (name, r[name], documented)


def test_decentralized_pid_fmu_preset_is_the_reference_tuning(pid_preset):
    fmu = load("DecentralizedPID")
    names = ["P1", "I1", "D1", "N1", "P2", "I2", "D2", "N2", "phase_margin1", "phase_margin2", "wheel_hop_damping"]
    slave = fmu.slave("levels_pid")
    try:
        set_params(slave, fmu.vr, {"preset": 1})
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        got = dict(zip(names, slave.getReal([fmu.vr[n] for n in names])))
    finally:
        slave.terminate()
        slave.freeInstance()
    loops = pid_preset["loops"]
    for k in range(2):
        for g in "PIDN":
            assert abs(got[f"{g}{k + 1}"] / loops[k][g] - 1) < 1e-9, (g, k, got[f"{g}{k + 1}"], loops[k][g])
        assert abs(got[f"phase_margin{k + 1}"] / pid_preset["design_pm"][k] - 1) < WITHIN
    assert abs(got["wheel_hop_damping"] / pid_preset["wheel_hop_damping"] - 1) < WITHIN


def test_decentralized_pid_preset_co_simulated_within_1_percent_of_the_exact_peaks(pid_preset):
    time, d = closed_loop("DecentralizedPID", PID_FMU_STEP, t_end=10.0, controller_params={"preset": 1},
                          recorded=("x_b", "phi", "u1", "u2"), interpolate=True)
    for signal in SIGNALS:
        peak = float(np.max(np.abs(d[signal])))
        print(f"DecentralizedPID preset 1 at {PID_FMU_STEP} s: peak {signal} {peak:.5g} (exact {pid_preset[signal]:.5g})")
        assert abs(peak / pid_preset[signal] - 1) < WITHIN, signal


def grid_neighbours(point):
    """The tunings one grid step from `point` in one coordinate (none past the grid's ends)."""
    for key, values in PID_GRID.items():
        k = int(np.argmin([abs(math.log(v / point[key])) for v in values]))
        assert abs(values[k] / point[key] - 1) < 1e-3, (key, point[key])
        for j in (k - 1, k + 1):
            if 0 <= j < len(values):
                yield key, dict(point, **{key: values[j]})


def test_decentralized_pid_preset_is_a_local_optimum_of_the_grid(pid_preset):
    for key, tuning in grid_neighbours(PID_PRESET):
        r = pid_floor_and_peaks(**tuning)
        print(f"{key} = {tuning[key]:.4g}: stable {r['stable']}, worst PM {r['worst_pm']:.1f} deg, wheel-hop zeta "
              f"{r['wheel_hop_damping']:.4f} (floor {r['open_loop_damping']:.4f}), peak x_b {r['x_b'] * 1e3:.4f} mm")
        assert not r["passes"] or r["x_b"] > pid_preset["x_b"], (key, tuning, r["x_b"])
