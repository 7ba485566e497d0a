#!/usr/bin/env python3
"""Closed-loop reference of the five PI/PID designs over the bump scenario.

Runs the designs of designs.py (docs/DESIGNS.md) with the HalfCar plant of ../halfcar_reference.py:
    CentralizedPI (printed gains, FMU default), CentralizedPI_method, DecentralizedPIInverse,
    DecentralizedPIStateFeedback, DecentralizedPID, SequentialPID (method, FMU default),
    SequentialPID_printed (poles only: it is unstable, no trace).
For each simulated design it writes <Name>.csv with the columns time, x_b, phi, u1, u2, x_f, v_f
(10001 rows, t = k/1000 s, k = 0..10000, values as repr(), i.e. round-trip exact), and it writes
designs.json with every design number (gains, controller and closed-loop matrices, poles as [re, im],
slowest pole, pole nearest +47.9j and its damping, margins) and the bump summary of every design.

Simulation: continuous time, zero initial state, r = 0, road bump of eq. (1) (H = 0.1 m, L = 0.5 m,
v = 60/3.6 m/s) under the front tyre at t0 = 3 s and under the rear tyre (b1 + b2)/v later. It is
propagated exactly (to rounding) with the matrix exponential of the closed loop augmented with the
cosine generators, x' = Acl x + G w, w' = S w, split at the samples and at the start and end of both
bumps (the rear ones fall between samples) - the method of halfcar_reference.simulate_expm, generalized
to the closed-loop order. --crosscheck also integrates every case with solve_ivp (DOP853, rtol 1e-13,
atol 1e-16, restarted at the breakpoints) and prints the largest difference (about 10 s more).

Run: python tests/reference/controllers/closed_loop_reference.py [--crosscheck]
Deterministic: with the pinned numpy/scipy (tests/requirements.txt) the files come out bit-identical.
"""

import math
import os
import sys

import numpy as np
import scipy
import scipy.linalg
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
import designs as dz  # noqa: E402
from halfcar_reference import BUMP, N_SAMPLES, PARAMS, Case, json_compact, sample_times  # noqa: E402

CSV_COLUMNS = ["time", "x_b", "phi", "u1", "u2", "x_f", "v_f"]


def log(msg=""):
    print(msg, flush=True)


def bump_case():
    return Case("bump", BUMP["bump_height"], [0.0, 0.0])


def simulate_closed_loop(Acl, Ecl, case):
    """Exact propagation of x' = Acl x + Ecl d(t) from x(0) = 0 (see the module docstring)."""
    n = Acl.shape[0]
    S = np.zeros((5, 5))
    S[1, 2], S[2, 1] = -case.w0, case.w0
    S[3, 4], S[4, 3] = -case.w0, case.w0
    cache = {}

    def propagator(h, mode):
        key = (h, mode)
        if key not in cache:
            _, _, f_on, r_on = mode
            G = np.zeros((n, 5))
            hh = 0.5 * case.H
            if f_on:   # d1 = H/2 (1 - cos(w0 (t - a1)))
                G[:, 0] += Ecl[:, 0] * hh
                G[:, 1] -= Ecl[:, 0] * hh
            if r_on:
                G[:, 0] += Ecl[:, 1] * hh
                G[:, 3] -= Ecl[:, 1] * hh
            M = np.zeros((n + 5, n + 5))
            M[:n, :n] = Acl
            M[:n, n:] = G
            M[n:, n:] = S
            P = scipy.linalg.expm(M * h)
            cache[key] = (P[:n, :n].copy(), P[:n, n:].copy())
        return cache[key]

    ts = sample_times()
    bps = case.breakpoints()
    X = np.zeros((N_SAMPLES, n))
    x = np.zeros(n)
    for k in range(N_SAMPLES - 1):
        ta, tb = ts[k], ts[k + 1]
        cuts = [ta] + [p for p in bps if ta + 1e-9 < p < tb - 1e-9] + [tb]
        for a, b in zip(cuts[:-1], cuts[1:]):
            h = 1e-3 if (a == ta and b == tb) else (b - a)
            Phi, Gam = propagator(h, case.mode(0.5 * (a + b)))
            x = Phi @ x + Gam @ case.exo(a)
        X[k + 1] = x
    return ts, X


def simulate_ivp(Acl, Ecl, case):
    ts = sample_times()
    edges = [0.0] + case.breakpoints() + [ts[-1]]
    n = Acl.shape[0]
    X = np.zeros((N_SAMPLES, n))
    x = np.zeros(n)
    for a, b in zip(edges[:-1], edges[1:]):
        mode = case.mode(0.5 * (a + b))

        def f(t, x, mode=mode):
            d = np.zeros(2)
            for k, (ba, _) in enumerate(case.bumps):
                if mode[2 + k]:
                    d[k] = 0.5 * case.H * (1.0 - math.cos(case.w0 * (t - ba)))
            return Acl @ x + Ecl @ d

        idx = np.nonzero((ts >= a - 1e-12) & (ts <= b + 1e-12))[0]
        t_eval = [a] + [ts[k] for k in idx if a < ts[k] < b] + [b]
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-13, atol=1e-16, t_eval=t_eval)
        assert sol.success, sol.message
        for k in idx:
            X[k] = sol.y[:, int(np.argmin(np.abs(np.asarray(t_eval) - ts[k])))]
        x = sol.y[:, -1]
    return ts, X


def write_csv(path, ts, Y):
    with open(path, "w", newline="\n") as fh:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for k in range(len(ts)):
            fh.write(",".join(repr(float(v)) for v in (ts[k], *Y[k])) + "\n")


def bump_summary(ts, Y, res):
    xb, ph, u1, u2, xf = Y[:, 0], Y[:, 1], Y[:, 2], Y[:, 3], Y[:, 4]
    last = ts >= 9.0 - 1e-12
    pxb = float(np.max(np.abs(xb)))
    above = np.nonzero(np.abs(xb) > 0.02 * pxb)[0]
    return {
        "peak_abs_x_b": pxb,
        "peak_abs_phi": float(np.max(np.abs(ph))),
        "peak_abs_u1": float(np.max(np.abs(u1))),
        "peak_abs_u2": float(np.max(np.abs(u2))),
        "rms_x_b": float(np.sqrt(np.mean(xb * xb))),
        "rms_phi": float(np.sqrt(np.mean(ph * ph))),
        "settling_2pct_x_b": float(ts[above[-1]]) if len(above) else 0.0,
        "settled_within_run": bool(len(above) == 0 or above[-1] < len(ts) - 1),
        "max_abs_x_f_last_second": float(np.max(np.abs(xf[last]))),
        "max_abs_u1_last_second": float(np.max(np.abs(u1[last]))),
        "peak_abs_x_f": float(np.max(np.abs(xf))),
    }


def settle_txt(s):
    if s["peak_abs_x_b"] < 1e-12:
        return "n/a (x_b is rounding noise)"
    if not s["settled_within_run"]:
        return "> 10 (not settled)"
    return f"{s['settling_2pct_x_b']:.3f}"


def fmt_pole(p):
    return f"{p[0]:.4g}{p[1]:+.4g}j"


def main(argv):
    crosscheck = "--crosscheck" in argv
    log(f"closed_loop_reference.py  (numpy {np.__version__}, scipy {scipy.__version__}, "
        f"Python {sys.version.split()[0]})")
    plant = dz.Plant()
    designs = dz.all_designs(plant)
    log("Self-checks of the designs:")
    inv14 = dz.check_designs(plant, designs, log)
    case = bump_case()

    out = {
        "description": "Independent reference of the PI/PID designs of docs/DESIGNS.md with the HalfCar "
                       "plant (tests/reference/plant_matrices.json). Generated by "
                       "tests/reference/controllers/closed_loop_reference.py. Controller: xc' = Ac xc + "
                       "Bc w, u = Cc xc + Dc w, w = e = r - y (or [e, x] for the state feedback). Closed "
                       "loop state [x (8), xc], input d = [d1, d2], outputs closed_loop_outputs. Poles "
                       "[re, im], sorted by real part descending. Margins: see designs.py docstring.",
        "plant_parameters": PARAMS, "bump": BUMP,
        "design_parameters": {
            "CentralizedPI": {"Kp_printed": dz.CPI_KP_PRINTED.tolist(), "Ki_printed": dz.CPI_KI_PRINTED.tolist(),
                              "kp1": dz.CPI_KP_DIAG[0], "kp2": dz.CPI_KP_DIAG[1], "eps": dz.CPI_EPS},
            "DecentralizedPIInverse": {"p": dz.INV_P, "k_i": dz.INV_KI},
            "DecentralizedPIStateFeedback": {"w_c": dz.SF_WC},
            "DecentralizedPID": {"w_c1": dz.PID_WC[0], "w_c2": dz.PID_WC[1], "z1": dz.PID_Z1,
                                 "z2": dz.PID_Z2, "N": dz.PID_N},
            "SequentialPID": {"w_c1": dz.PID_WC[0], "w_c2": dz.PID_WC[1], "z1": dz.PID_Z1,
                              "z2": dz.PID_Z2, "N": dz.PID_N,
                              "printed_loop1_PIDN": list(dz.SEQ_PRINTED_LOOP1),
                              "printed_loop2_PIDN": list(dz.SEQ_PRINTED_LOOP2)},
        },
        "designs": {},
    }
    rows = []
    log()
    log("Designs, closed loops and bump simulations:")
    for ctrl in designs:
        res = dz.analyse(plant, ctrl)
        # the gain margins at the inputs, checked on the closed loop: with output j scaled by GM the
        # closed loop has a pole at j w_GM
        for j, m in enumerate(res["input_loop_margins"]):
            for w, gm in m["phase_crossovers"]:
                ev = np.linalg.eigvals(dz.closed_loop(plant, dz.scaled_at_input(ctrl, j, gm))[0])
                dist = float(np.min(np.abs(ev - 1j * w)))
                assert dist < 1e-6 * w, (ctrl.name, j, w, gm, dist)
        Acl, Bcl, Ccl, _, _ = dz.closed_loop(plant, ctrl)
        simulate = ctrl.name != "SequentialPID_printed"
        if simulate:
            ts, X = simulate_closed_loop(Acl, Bcl[:, :2], case)
            Yall = X @ Ccl.T              # [x_b, phi, u1, u2, x (8)]
            Y = np.column_stack([Yall[:, 0], Yall[:, 1], Yall[:, 2], Yall[:, 3], Yall[:, 4], Yall[:, 5]])
            fname = f"{ctrl.name}.csv"
            write_csv(os.path.join(HERE, fname), ts, Y)
            summ = bump_summary(ts, Y, res)
            res["bump_summary"] = summ
            msg = f"  {ctrl.name}: order {ctrl.order}, {res['stability']}; wrote {fname}"
            if crosscheck:
                _, Xi = simulate_ivp(Acl, Bcl[:, :2], case)
                Yi = Xi @ Ccl.T
                scale = np.max(np.abs(Yall), axis=0)
                # signals that are rounding noise (the state feedback's x_b, phi, their rates: peaks
                # ~1e-15) are compared absolutely
                diff = np.max(np.abs(Yi - Yall), axis=0)
                noise = scale < 1e-12
                rel = diff[~noise] / scale[~noise]
                msg += f"; solve_ivp differs by at most {rel.max():.2e} of each output's peak"
                if noise.any():
                    msg += f" ({int(noise.sum())} outputs below 1e-12: by {diff[noise].max():.1e} absolute)"
                assert rel.max() < 1e-6 and np.all(diff[noise] < 1e-12), (rel, diff)
            if ctrl.name == "DecentralizedPIInverse":
                # the DESIGNS.md 14-state realization: same transfer function, 4 extra modes at 0
                A14, B14, C14, _, _ = dz.closed_loop(plant, inv14)
                _, X14 = simulate_closed_loop(A14, B14[:, :2], case)
                Y14 = X14 @ C14.T
                scale = np.max(np.abs(Yall[:, :6]), axis=0)
                d14 = np.max(np.abs(Y14[:, :6] - Yall[:, :6]), axis=0) / scale
                ps14 = dz.pole_summary(np.linalg.eigvals(A14))
                res["designs_md_14_state_realization"] = {
                    "controller_order": 14, "poles": ps14["poles"], "stability": ps14["stability"],
                    "max_trace_difference_rel_to_peak": dict(zip(dz.OUTPUT_NAMES[:6], d14.tolist())),
                }
                msg += (f"\n    DESIGNS.md 14-state realization: closed-loop max Re = {ps14['max_real_part']:.3g} "
                        f"({ps14['stability']}); its trace differs from the minimal one by at most "
                        f"{d14.max():.2e} of each output's peak")
            log(msg)
        else:
            log(f"  {ctrl.name}: order {ctrl.order}, {res['stability']}; not simulated")
        out["designs"][ctrl.name] = res
        rows.append(res)

    with open(os.path.join(HERE, "designs.json"), "w", newline="\n") as fh:
        fh.write(json_compact(out) + "\n")
    log("  wrote designs.json")

    # ---------------- report ----------------
    log()
    log("Gains:")
    for r in rows:
        nm = r["name"]
        if nm.startswith("CentralizedPI"):
            log(f"  {nm}: Kp = {np.array2string(np.array(r['Kp']), precision=6)}, "
                f"Ki = {np.array2string(np.array(r['Ki']), precision=6)}".replace("\n", ""))
        elif nm == "DecentralizedPIInverse":
            log(f"  {nm}: p = {r['p']:g}, k_i = {r['k_i']:g} (minimal order 10; DESIGNS.md realization 14)")
        elif nm == "DecentralizedPIStateFeedback":
            log(f"  {nm}: w_c = {r['w_c']:g}: kp = {r['kp']:g}, ki = {r['ki']:g}, kd = {r['kd']:g}")
        else:
            for k, lp in enumerate(r["loops"]):
                log(f"  {nm} loop {k + 1}: P = {lp['P']:.10g}, I = {lp['I']:.10g}, D = {lp['D']:.10g}, "
                    f"N = {lp['N']:.10g}" + (f" (K_n = {lp['K_n']:.10g})" if "K_n" in lp else ""))
    log()
    log("Margins (SISO design loops; loop at a time at the plant inputs):")
    for r in rows:
        for m in r["design_loop_margins"]:
            wc = m.get("designed_crossover", m.get("crossover"))
            gm = m["gain_margin"]
            log(f"  {r['name']} {m['loop']}: PM = {m['phase_margin_deg']:.4f} deg at "
                f"{wc:.6g} rad/s; GM = " + (f"{gm:.6g} ({m['gain_margin_dB']:.3f} dB) at "
                                             f"{m['gain_margin_frequency']:.6g} rad/s" if gm else "none")
                + "; gain crossovers [w, PM]: " + ", ".join(f"[{g[0]:.5g}, {g[1]:.4g}]" for g in m["gain_crossovers"]))
        for m in r["input_loop_margins"]:
            gm = m["gain_margin"]
            pm = m["phase_margin_deg"]
            log(f"  {r['name']} {m['loop']}: min PM = " +
                (f"{pm:.4f} deg at {m['crossover']:.6g} rad/s" if pm is not None else "none") +
                "; GM = " + (f"{gm:.6g} ({m['gain_margin_dB']:.3f} dB) at {m['gain_margin_frequency']:.6g} rad/s"
                             if gm else "none"))
    log()
    log("Closed-loop poles:")
    for r in rows:
        log(f"  {r['name']} ({len(r['poles'])}): " + ", ".join(fmt_pole(p) for p in r["poles"]))
    log()
    hdr = ("| design | peak \\|x_b\\| (m) | peak \\|phi\\| (rad) | peak \\|u1\\| (N) | peak \\|u2\\| (N) | "
           "RMS x_b (m) | RMS phi (rad) | 2% settling x_b (s) | slowest pole | zeta near 47.9j | "
           "\\|x_f\\| max, 9-10 s (m) | \\|u1\\| max, 9-10 s (N) |")
    log("Summary (bump, 0..10 s):")
    log(hdr)
    log("|" + " --- |" * 12)
    for r in rows:
        sp = fmt_pole(r["slowest_pole"])
        z = f"{r['damping_pole_nearest_47.9j']:.4g} ({fmt_pole(r['pole_nearest_47.9j'])})"
        if "bump_summary" in r:
            s = r["bump_summary"]
            log(f"| {r['name']} | {s['peak_abs_x_b']:.4g} | {s['peak_abs_phi']:.4g} | {s['peak_abs_u1']:.4g} | "
                f"{s['peak_abs_u2']:.4g} | {s['rms_x_b']:.4g} | {s['rms_phi']:.4g} | "
                f"{settle_txt(s)} | {sp} | {z} | {s['max_abs_x_f_last_second']:.4g} | "
                f"{s['max_abs_u1_last_second']:.4g} |")
        else:
            log(f"| {r['name']} | unstable, not simulated | | | | | | | {sp} | {z} | | |")

    # ---------------- checks against controllers.md ----------------
    log()
    log("Checks against shared/notes/controllers.md and docs/DESIGNS.md:")
    d = out["designs"]
    checks = [
        ("CentralizedPI printed: stable, slowest pole about -0.028 rad/s",
         d["CentralizedPI"]["stable"] and abs(d["CentralizedPI"]["slowest_pole"][0] + 0.028) < 0.0005),
        ("CentralizedPI method (kp = 6, 7, eps = 0.2): stable", d["CentralizedPI_method"]["stable"]),
        ("DecentralizedPIInverse: closed-loop pole pair at +-47.905j",
         abs(complex(*d["DecentralizedPIInverse"]["pole_nearest_47.9j"]) - 47.905j) < 1e-3),
        ("DecentralizedPIStateFeedback: closed-loop pole pair at +-47.905j",
         abs(complex(*d["DecentralizedPIStateFeedback"]["pole_nearest_47.9j"]) - 47.905j) < 1e-3),
        ("SequentialPID printed: unstable, pair near +0.0112 +- 46.72j",
         abs(complex(*d["SequentialPID_printed"]["slowest_pole"]) - (0.0112 + 46.72j)) < 0.005
         and sum(1 for p in d["SequentialPID_printed"]["poles"] if p[0] > 0) == 2),
        ("DecentralizedPID defaults: MIMO closed loop stable", d["DecentralizedPID"]["stable"]),
        ("SequentialPID defaults: MIMO closed loop stable", d["SequentialPID"]["stable"]),
    ]
    for what, ok in checks:
        log(("  ok    " if ok else "  FAIL  ") + what)
    assert all(ok for _, ok in checks)
    log("Done.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
