#!/usr/bin/env python3
"""Independent reference of an output-limited controller with back-calculation anti-windup.

This script reads nothing produced by the Rust code. The controller is the paper's centralized PI
with its printed gains (eq. 8, 9):

    e = r - y,  y = [x_b, phi],  r = 0
    v = Ki x + Kp e,               u_i = sat(v_i) = clamp(v_i, -F_i, F_i)
    x' = e + L (sat(v) - v),       L = Ki^-1 / T_t       (back-calculation, Astrom and Hagglund 2006)
    x' = (I - Ki^-1 E_S Ki) e                             (conditional integration: E_S has 1 on the
                                                           clamped channels, so (Ki x)_i' = 0 there)
    x' = e                                                (plain saturation)

Kp = 1e5 [1.4483 -1.8103; 0.8276 0.9655], Ki = 1e3 [5.7891 -7.3593; 2.2236 3.8072].
F_1 = 800 N, F_2 = 300 N, T_t = 0.05 s.

Inputs: y is the piecewise-linear interpolation, with knots every H = 10 ms, of
    x_b(t) = 5 mm min(t, 1)           for t < 4 s,   then -2 mm + 7 mm e^{-(t - 4)}
    phi(t) = 2 mrad sin(1.3 t)
(the values a co-simulation master sets at each communication point, with the slopes to the
next knot as input derivatives).

Method: solve_ivp (DOP853, rtol 1e-12, atol 1e-12) restarted at every knot, with terminal event
functions v_i -+ F_i (direction away from the current side) that switch the saturation pattern
exactly where an output reaches or leaves its limit. Output: saturated_pi.csv, one row per knot
(time, then x_1, x_2, u1, u2 for back-calculation, for conditional integration and for plain
saturation) and events.json (every switch of the three runs). Values written with repr().

Run: python tests/reference/saturation/saturated_pi.py   (numpy, scipy; a few seconds)
"""

import json
import os

import numpy as np
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
KP = 1e5 * np.array([[1.4483, -1.8103], [0.8276, 0.9655]])
KI = 1e3 * np.array([[5.7891, -7.3593], [2.2236, 3.8072]])
LIMITS = np.array([800.0, 300.0])
TRACKING_TIME = 0.05
H = 0.01
T_END = 8.0


def measured(t):
    x_b = 5e-3 * min(t, 1.0) if t < 4.0 else -2e-3 + 7e-3 * np.exp(-(t - 4.0))
    return np.array([x_b, 2e-3 * np.sin(1.3 * t)])


def run(scheme):
    knots = np.round(np.arange(int(round(T_END / H)) + 1) * H, 12)
    y_knots = np.array([measured(t) for t in knots])
    gain = np.linalg.inv(KI) / TRACKING_TIME
    x = np.zeros(2)
    rows, events = [], []

    def side(v):
        """Per channel: +1 above the limit, -1 below minus the limit, 0 inside."""
        return tuple(int(np.sign(vi) if abs(vi) > f else 0) for vi, f in zip(v, LIMITS))

    def rhs(t, x, y0, slope, t0, pattern):
        e = -(y0 + slope * (t - t0))
        if scheme == "plain":
            return e
        if scheme == "conditional":
            clamped = np.diag([1.0 if p else 0.0 for p in pattern])
            return (np.eye(2) - np.linalg.inv(KI) @ clamped @ KI) @ e
        v = KI @ x + KP @ e
        sat = np.array([p * f if p else vi for p, f, vi in zip(pattern, LIMITS, v)])
        return e + gain @ (sat - v)

    def v_of(t, x, y0, slope, t0):
        e = -(y0 + slope * (t - t0))
        return KI @ x + KP @ e

    for k, t0 in enumerate(knots):
        y0 = y_knots[k]
        v = v_of(t0, x, y0, np.zeros(2), t0)
        rows.append([t0, x[0], x[1], *np.clip(v, -LIMITS, LIMITS)])
        if k + 1 == len(knots):
            break
        slope = (y_knots[k + 1] - y0) / H
        t, t1 = t0, knots[k + 1]
        pattern = side(v_of(t, x, y0, slope, t0))
        while t < t1:
            fns = []
            for channel in range(2):
                for sign in (1, -1):
                    def ev(tt, xx, channel=channel, sign=sign):
                        return sign * v_of(tt, xx, y0, slope, t0)[channel] - LIMITS[channel]
                    ev.terminal = True
                    # leave the current side only
                    ev.direction = -1.0 if pattern[channel] == sign else 1.0
                    fns.append(ev)
            sol = solve_ivp(lambda tt, xx: rhs(tt, xx, y0, slope, t0, pattern), (t, t1), x,
                            method="DOP853", rtol=1e-12, atol=1e-12, events=fns)
            assert sol.status >= 0, sol.message
            x = sol.y[:, -1]
            if sol.status == 1:
                hits = [(te[0], i) for i, te in enumerate(sol.t_events) if len(te)]
                t_e, i = min(hits)
                channel, sign = divmod(i, 2)
                sign = 1 if sign == 0 else -1
                new = list(pattern)
                new[channel] = 0 if pattern[channel] == sign else sign
                events.append({"time": float(t_e), "channel": channel, "limit": sign,
                               "entered": new[channel] != 0})
                pattern = tuple(new)
                t = t_e
            else:
                t = t1
    return np.array(rows), events


def main():
    with_aw, events_aw = run("back-calculation")
    conditional, events_ci = run("conditional")
    plain, events_plain = run("plain")
    table = np.hstack([with_aw, conditional[:, 1:], plain[:, 1:]])
    header = ["time"] + [f"{name}_{run}" for run in ("aw", "ci", "plain") for name in ("x1", "x2", "u1", "u2")]
    with open(os.path.join(HERE, "saturated_pi.csv"), "w") as f:
        f.write(",".join(header) + "\n")
        for row in table:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    report = {"limits": LIMITS.tolist(), "tracking_time": TRACKING_TIME, "step": H, "t_end": T_END,
              "events_back_calculation": events_aw, "events_conditional_integration": events_ci,
              "events_plain": events_plain}
    with open(os.path.join(HERE, "events.json"), "w") as f:
        json.dump(report, f, indent=1)
    for name, ev in (("back-calculation", events_aw), ("conditional integration", events_ci),
                     ("plain", events_plain)):
        print(f"{name}: {len(ev)} switches")
        for e in ev:
            print(f"  {e['time']:.9f} s  u{e['channel'] + 1} {'+' if e['limit'] > 0 else '-'}limit "
                  f"{'entered' if e['entered'] else 'left'}")
    for name, t in (("back-calculation", with_aw), ("conditional integration", conditional), ("plain", plain)):
        print(f"peak |x1| {name}: {np.max(np.abs(t[:, 1])):.6g}")


if __name__ == "__main__":
    main()
