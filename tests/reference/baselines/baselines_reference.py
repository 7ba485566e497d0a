#!/usr/bin/env python3
"""Independent Python reference of the three baseline controllers of docs/DESIGNS.md (sections 8-10):
LQR, Skyhook and UKF_STC, each in closed loop with the HalfCar plant over the paper's bump.

Written from docs/DESIGNS.md with numpy and scipy; it reads no Rust code or output. The plant, its
parameters and the bump come from ../halfcar_reference.py (build_matrices, PARAMS, BUMP, Case,
simulate_expm), the only project code it imports.

LQR (section 8)
    z = Cz x + Dz u = [a_b, l phi'', s_f, s_r, t_f, t_r], W = diag(1/a_max^2, 1/a_max^2, 1/s_max^2,
    1/s_max^2, 1/t_f,max^2, 1/t_r,max^2), R0 = I / F_max^2, t_max the static tyre deflections
    (m_b g b2/(b1+b2) + m_wf g)/k_tf and (m_b g b1/(b1+b2) + m_wr g)/k_tr, g = 9.81.
    Q = Cz' W Cz, N = Cz' W Dz, R = Dz' W Dz + R0; X = scipy.linalg.solve_continuous_are(A, B, Q, R,
    s=N) (LAPACK's ordered Schur method, nothing in common with the Rust solver's matrix sign
    function); K = R^-1 (B' X + N'). Feedforward Nr = -(C (A - B K)^-1 B)^-1.
    Self-check: over the bump every Bryson bound holds (peak |a_b| <= a_max, |s| <= s_max, tyre
    extension <= t_max, |u| <= F_max).
Skyhook (section 9)
    c_i = 2 zeta sqrt(RR_i m_i), RR = k_s k_t/(k_s + k_t), m_f = m_b b2/(b1+b2), m_r = m_b b1/(b1+b2),
    zeta = 1/sqrt(2); u1 = -c_f (v_b - b1 phi_dot), u2 = -c_r (v_b + b2 phi_dot).
Both are static: the closed loop A - B K is propagated exactly by simulate_expm (r = 0).

UKF_STC (section 10): a sampled-data loop, period T = 1e-3 s
    Filter state xi = [x; d1; d2], model xi' = F xi + G u + w, F = [A E; 0 0], G = [B; 0], road rates
    white with intensity q = 2 pi^2 Gd(n0) n0^2 v (ISO 8608 class H, Gd(n0) = 262144e-6 m^3,
    n0 = 0.1 cycles/m, v = 60/3.6 m/s). [Phi Gamma] from expm([F G; 0 0] T); Q_d by Van Loan
    (expm([-F Qc; 0 F'] T) = [. M12; 0 M22], Q_d = M22' M12). z = [x_b, phi, s_f, s_r],
    R = diag(1e-8, 1e-8, 1e-8, 1e-8), xi^(0) = 0, P(0) = 1e-8 I.
    UKF (Wan and van der Merwe 2000) with alpha = 1, beta = 2, kappa = 0; sigma points from the lower
    Cholesky factor of (n + lambda) P; sums over the sigma points W0 X0 + W sum(X_i + X_(n+i)) (the
    pairs first, DESIGNS.md). Each sample k: update with z_k; e = C x^ - r, e' = C A x^ (r = 0);
    s_i = e_i' + lambda_i e_i (lambda = 10, 10); v_i = -B-bar_i x^ - lambda_i e_i'
    - k1 |s_i|^(1/2) sgn(s_i) + w_i; w_i <- w_i - T k2 sgn(s_i); u = (CAB)^-1 v; predict with u.
    k1 = 1.5 sqrt(L), k2 = 1.1 (3 L + 2 L^2/k1^2), L = (15 m/s^3, 12 rad/s^3).
    The plant is propagated exactly over each sample interval with u held (its own matrix
    exponential with the bump's cosine generators and u as constant exogenous states, split where
    a wheel gets on or off the bump). Self-checks: the filter's estimate equals a Kalman filter's
    run alongside (the unscented transform is exact on this linear model) to 1e-9 of its peak; the
    perturbation the estimation error leaves, rho = B-bar (x - x^) + Lambda C A (x - x^), changes
    by less than L T per sample (the bound the gains are designed for).
    Variants (figures of DESIGNS.md, no traces): boundary layers, T = 1e-4 s, and a filter that
    measures x_b and phi only (the information of the paper's output-feedback designs), with
    L = (450 m/s^3, 300 rad/s^3) to cover the larger perturbation that leaves.

Writes, in this folder:
    LQR.csv, Skyhook.csv, UKF_STC.csv   time, x_b, phi, u1, u2, x_f, v_f; 10001 rows, t = k/1000 s
                                        (UKF_STC: the plant at the sample instants and the force of
                                        that sample, held until the next); values as repr()
    baselines.json                      every design number, the closed-loop analysis, the bump
                                        summaries, the UKF_STC figures

Run: python tests/reference/baselines/baselines_reference.py   (about 100 s)
Deterministic: with the pinned numpy/scipy (tests/requirements.txt) the files come out bit-identical.
"""

import math
import os
import sys

import numpy as np
import scipy
import scipy.linalg

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
from halfcar_reference import BUMP, PARAMS, Case, build_matrices, json_compact, simulate_expm  # noqa: E402

GRAVITY = 9.81
CSV_COLUMNS = ["time", "x_b", "phi", "u1", "u2", "x_f", "v_f"]
XF, VF, XR, VR, PH, PD, XB, VB = range(8)
TARGET_POLE = 47.9j

# ---------------------------------------------------------------------------------------------
# Design parameters (docs/DESIGNS.md sections 8-10)
# ---------------------------------------------------------------------------------------------
LQR_A_MAX = 1.0              # m/s^2
LQR_PITCH_FACTOR = 0.4       # m/rad (ISO 2631-1, pitch on a seat)
LQR_S_MAX = 0.0535           # m
LQR_F_MAX = 10600.0          # N
SKY_ZETA = 1.0 / math.sqrt(2.0)
STC_T = 1e-3                 # s
STC_LAMBDA = (10.0, 10.0)    # 1/s
STC_L = (15.0, 12.0)         # m/s^3, rad/s^3
STC_ISO_H_GD = 262144e-6     # m^3, ISO 8608 class H
STC_N0 = 0.1                 # cycles/m
STC_SPEED = 60.0 / 3.6       # m/s
STC_Q = 2.0 * math.pi ** 2 * STC_ISO_H_GD * STC_N0 ** 2 * STC_SPEED
STC_SENSOR = 1e-4            # m and rad
STC_P0 = 1e-8
STC_ALPHA, STC_BETA, STC_KAPPA = 1.0, 2.0, 0.0


def log(msg=""):
    print(msg, flush=True)


def plant():
    A, B, E, C = build_matrices(PARAMS)
    return A, B, E, C


def static_tyre_deflections(p=PARAMS):
    wb = p["b1"] + p["b2"]
    front = (p["m_b"] * GRAVITY * p["b2"] / wb + p["m_wf"] * GRAVITY) / p["k_tf"]
    rear = (p["m_b"] * GRAVITY * p["b1"] / wb + p["m_wr"] * GRAVITY) / p["k_tr"]
    return front, rear


# ---------------------------------------------------------------------------------------------
# LQR and skyhook
# ---------------------------------------------------------------------------------------------
def lqr_cost(A, B, p=PARAMS):
    b1, b2 = p["b1"], p["b2"]
    Cz = np.zeros((6, 8))
    Dz = np.zeros((6, 2))
    Cz[0], Dz[0] = A[VB], B[VB]
    Cz[1], Dz[1] = LQR_PITCH_FACTOR * A[PD], LQR_PITCH_FACTOR * B[PD]
    Cz[2, XB], Cz[2, PH], Cz[2, XF] = 1.0, -b1, -1.0
    Cz[3, XB], Cz[3, PH], Cz[3, XR] = 1.0, b2, -1.0
    Cz[4, XF] = 1.0
    Cz[5, XR] = 1.0
    tf, tr = static_tyre_deflections(p)
    W = np.diag([1 / LQR_A_MAX ** 2, 1 / LQR_A_MAX ** 2, 1 / LQR_S_MAX ** 2, 1 / LQR_S_MAX ** 2, 1 / tf ** 2, 1 / tr ** 2])
    Q = Cz.T @ W @ Cz
    N = Cz.T @ W @ Dz
    R = Dz.T @ W @ Dz + np.eye(2) / LQR_F_MAX ** 2
    return Q, N, R


def lqr_design(A, B):
    Q, N, R = lqr_cost(A, B)
    X = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R, B.T @ X + N.T)
    residual = A.T @ X + X @ A - (X @ B + N) @ np.linalg.solve(R, B.T @ X + N.T) + Q
    return {"Q": Q, "N": N, "R": R, "X": X, "K": K,
            "riccati_residual_rel": float(np.linalg.norm(residual) / (np.linalg.norm(A.T @ X) + np.linalg.norm(Q)))}


def skyhook_gains(p=PARAMS):
    wb = p["b1"] + p["b2"]
    rr_f = p["k_sf"] * p["k_tf"] / (p["k_sf"] + p["k_tf"])
    rr_r = p["k_sr"] * p["k_tr"] / (p["k_sr"] + p["k_tr"])
    m_f, m_r = p["m_b"] * p["b2"] / wb, p["m_b"] * p["b1"] / wb
    return 2 * SKY_ZETA * math.sqrt(rr_f * m_f), 2 * SKY_ZETA * math.sqrt(rr_r * m_r)


def skyhook_k(p=PARAMS):
    c_f, c_r = skyhook_gains(p)
    K = np.zeros((2, 8))
    K[0, VB], K[0, PD] = c_f, -c_f * p["b1"]
    K[1, VB], K[1, PD] = c_r, c_r * p["b2"]
    return K


def feedforward(A, B, C, K):
    return -np.linalg.inv(C @ np.linalg.inv(A - B @ K) @ B)


def pole_summary(poles):
    poles = sorted(poles, key=lambda z: (-z.real, -z.imag))
    slowest = poles[0] if poles[0].imag >= 0 else np.conj(poles[0])
    up = [z for z in poles if z.imag >= 0]
    near = min(up, key=lambda z: abs(z - TARGET_POLE))
    return {"poles": [[float(z.real), float(z.imag)] for z in poles],
            "slowest_pole": [float(slowest.real), float(slowest.imag)],
            "max_real_part": float(slowest.real),
            "pole_nearest_47.9j": [float(near.real), float(near.imag)],
            "damping_pole_nearest_47.9j": float(-near.real / abs(near))}


def road_heights(ts, case):
    d = np.zeros((len(ts), 2))
    for i, t in enumerate(ts):
        d[i] = case.d(t)
    return d


def bump_summary(ts, X, U, d):
    """Figures of the bump over the 10 s (sampled every 1e-3 s)."""
    b1, b2 = PARAMS["b1"], PARAMS["b2"]
    xb, ph = X[:, XB], X[:, PH]
    s_f = X[:, XB] - b1 * X[:, PH] - X[:, XF]
    s_r = X[:, XB] + b2 * X[:, PH] - X[:, XR]
    last = ts >= 9.0 - 1e-12
    return {
        "peak_abs_x_b": float(np.max(np.abs(xb))), "peak_abs_phi": float(np.max(np.abs(ph))),
        "rms_x_b": float(np.sqrt(np.mean(xb * xb))), "rms_phi": float(np.sqrt(np.mean(ph * ph))),
        "peak_abs_u1": float(np.max(np.abs(U[:, 0]))), "peak_abs_u2": float(np.max(np.abs(U[:, 1]))),
        "peak_abs_s_f": float(np.max(np.abs(s_f))), "peak_abs_s_r": float(np.max(np.abs(s_r))),
        "peak_tyre_extension_front": float(np.max(X[:, XF] - d[:, 0])),
        "peak_tyre_extension_rear": float(np.max(X[:, XR] - d[:, 1])),
        "max_abs_x_f_last_second": float(np.max(np.abs(X[last, XF]))),
        "max_abs_u1_last_second": float(np.max(np.abs(U[last, 0]))),
    }


def write_csv(path, ts, X, U):
    with open(path, "w", newline="\n") as fh:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for k in range(len(ts)):
            row = (ts[k], X[k, XB], X[k, PH], U[k, 0], U[k, 1], X[k, XF], X[k, VF])
            fh.write(",".join(repr(float(v)) for v in row) + "\n")


def static_loop(name, A, B, E, C, K, case):
    ts, X = simulate_expm(A - B @ K, None, E, case)
    U = -(X @ K.T)
    d = road_heights(ts, case)
    write_csv(os.path.join(HERE, f"{name}.csv"), ts, X, U)
    summary = bump_summary(ts, X, U, d)
    summary["peak_abs_a_b"] = float(np.max(np.abs(X @ (A - B @ K)[VB])))
    return summary


# ---------------------------------------------------------------------------------------------
# UKF_STC
# ---------------------------------------------------------------------------------------------
def sta_gains(L):
    k1 = 1.5 * math.sqrt(L)
    return k1, 1.1 * (3.0 * L + 2.0 * L * L / k1 ** 2)


class FilterModel:
    def __init__(self, A, B, E, T, q, sensor, rows=(0, 1, 2, 3)):
        n = 10
        F = np.zeros((n, n))
        F[:8, :8], F[:8, 8:] = A, E
        G = np.zeros((n, 2))
        G[:8] = B
        M = np.zeros((n + 2, n + 2))
        M[:n, :n], M[:n, n:] = F, G
        P = scipy.linalg.expm(M * T)
        self.Phi, self.Gamma = P[:n, :n], P[:n, n:]
        Qc = np.zeros((n, n))
        Qc[8, 8] = Qc[9, 9] = q
        V = np.zeros((2 * n, 2 * n))
        V[:n, :n], V[:n, n:], V[n:, n:] = -F, Qc, F.T
        EV = scipy.linalg.expm(V * T)
        Qd = EV[n:, n:].T @ EV[:n, n:]
        self.Q = 0.5 * (Qd + Qd.T)
        b1, b2 = PARAMS["b1"], PARAMS["b2"]
        H = np.zeros((4, n))
        H[0, XB] = 1.0
        H[1, PH] = 1.0
        H[2, XB], H[2, PH], H[2, XF] = 1.0, -b1, -1.0
        H[3, XB], H[3, PH], H[3, XR] = 1.0, b2, -1.0
        self.H = H[list(rows)]
        self.R = np.diag([sensor ** 2] * len(rows))
        self.n = n


class Ukf:
    """The scaled unscented transform of Wan and van der Merwe, additive noise."""

    def __init__(self, model, x0, P0):
        self.m = model
        self.x, self.P = x0.copy(), P0.copy()
        n = model.n
        lam = STC_ALPHA ** 2 * (n + STC_KAPPA) - n
        self.c = n + lam
        self.w0m = lam / self.c
        self.w0c = lam / self.c + 1.0 - STC_ALPHA ** 2 + STC_BETA
        self.wi = 0.5 / self.c

    def points(self):
        L = np.linalg.cholesky(0.5 * (self.P + self.P.T) * self.c)
        return self.x, [self.x + L[:, i] for i in range(self.m.n)], [self.x - L[:, i] for i in range(self.m.n)]

    def mean(self, y0, plus, minus):
        pairs = np.zeros_like(y0)
        for a, b in zip(plus, minus):
            pairs = pairs + (a + b)
        return self.w0m * y0 + self.wi * pairs

    def cov(self, a0, a_rest, a_mean, b0, b_rest, b_mean):
        """W0c (a0 - a_mean)(b0 - b_mean)' + W sum (a_i - a_mean)(b_i - b_mean)'."""
        out = self.w0c * np.outer(a0 - a_mean, b0 - b_mean)
        for a, b in zip(a_rest, b_rest):
            out = out + self.wi * np.outer(a - a_mean, b - b_mean)
        return out

    def update(self, z):
        x0, plus, minus = self.points()
        h = self.m.H
        z0, zp, zn = h @ x0, [h @ a for a in plus], [h @ b for b in minus]
        zhat = self.mean(z0, zp, zn)
        xs, zs = plus + minus, zp + zn
        Pzz = self.m.R + self.cov(z0, zs, zhat, z0, zs, zhat)
        Pxz = self.cov(x0, xs, self.x, z0, zs, zhat)
        K = Pxz @ np.linalg.inv(Pzz)
        self.x = self.x + K @ (z - zhat)
        P = self.P - K @ Pzz @ K.T
        self.P = 0.5 * (P + P.T)

    def predict(self, u):
        x0, plus, minus = self.points()
        f = lambda s: self.m.Phi @ s + self.m.Gamma @ u  # noqa: E731
        y0, yp, yn = f(x0), [f(a) for a in plus], [f(b) for b in minus]
        mean = self.mean(y0, yp, yn)
        self.P = self.m.Q + self.cov(y0, yp + yn, mean, y0, yp + yn, mean)
        self.x = mean


class Kf:
    def __init__(self, model, x0, P0):
        self.m, self.x, self.P = model, x0.copy(), P0.copy()

    def update(self, z):
        H, R = self.m.H, self.m.R
        K = self.P @ H.T @ np.linalg.inv(H @ self.P @ H.T + R)
        self.x = self.x + K @ (z - H @ self.x)
        self.P = (np.eye(self.m.n) - K @ H) @ self.P

    def predict(self, u):
        self.x = self.m.Phi @ self.x + self.m.Gamma @ u
        self.P = self.m.Phi @ self.P @ self.m.Phi.T + self.m.Q


class SampledPlant:
    """x' = A x + B u + E d(t), u held over [a, b]: w = [1, c1, s1, c2, s2, u1, u2], exact."""

    def __init__(self, A, B, E, case):
        self.A, self.B, self.E, self.case = A, B, E, case
        self.cache = {}

    def transition(self, h, on):
        key = (h, on)
        if key not in self.cache:
            n, c = 8, self.case
            S = np.zeros((7, 7))
            S[1, 2], S[2, 1] = -c.w0, c.w0
            S[3, 4], S[4, 3] = -c.w0, c.w0
            G = np.zeros((n, 7))
            hh = 0.5 * c.H
            for k in range(2):
                if on[k]:
                    G[:, 0] += self.E[:, k] * hh
                    G[:, 1 + 2 * k] -= self.E[:, k] * hh
            G[:, 5:7] = self.B
            M = np.zeros((n + 7, n + 7))
            M[:n, :n], M[:n, n:], M[n:, n:] = self.A, G, S
            P = scipy.linalg.expm(M * h)
            self.cache[key] = P[:n]
        return self.cache[key]

    def step(self, x, u, t, T):
        c = self.case
        cuts = [t] + [e for ab in c.bumps for e in ab if t + 1e-12 < e < t + T - 1e-12] + [t + T]
        cuts = sorted(cuts)
        for a, b in zip(cuts[:-1], cuts[1:]):
            h = T if (a == t and b == t + T) else b - a
            on = tuple(bool(c.H != 0 and lo < 0.5 * (a + b) < hi) for lo, hi in c.bumps)
            w = np.concatenate([c.exo(a), u])
            x = self.transition(h, on) @ np.concatenate([x, w])
        return x


def ukf_stc_loop(A, B, E, C, case, T=STC_T, boundary=(0.0, 0.0), t_end=10.0, check=True, L=STC_L,
                 rows=(0, 1, 2, 3)):
    """The sampled-data loop; returns sample times, plant states, forces and the figures. `rows`:
    the measured signals of [x_b, phi, s_f, s_r] (a variant measures x_b and phi only)."""
    model = FilterModel(A, B, E, T, STC_Q, STC_SENSOR, rows)
    CA, CA2, CAB = C @ A, C @ A @ A, C @ A @ B
    Minv = np.linalg.inv(CAB)
    gains = [sta_gains(bound) for bound in L]
    x0, P0 = np.zeros(10), STC_P0 * np.eye(10)
    ukf, kf = Ukf(model, x0, P0), Kf(model, x0, P0)
    sim = SampledPlant(A, B, E, case)
    n_samples = int(round(t_end / T))
    x = np.zeros(8)
    w = np.zeros(2)
    ts, Xs, Us, rhos, est_diff, est_peak = [], [], [], [], 0.0, 0.0
    for k in range(n_samples + 1):
        t = k * T
        z = model.H @ np.concatenate([x, case.d(t)])  # the road columns of H are zero
        ukf.update(z)
        xe = ukf.x[:8]
        if check:
            kf.update(z)
            est_diff = max(est_diff, float(np.max(np.abs(ukf.x - kf.x))))
            est_peak = max(est_peak, float(np.max(np.abs(kf.x))))
        e, ed = C @ xe, CA @ xe
        v = np.zeros(2)
        for i in range(2):
            lam = STC_LAMBDA[i]
            s = ed[i] + lam * e[i]
            eps = boundary[i]
            sg = float(np.clip(s / eps, -1.0, 1.0)) if eps > 0 else float(np.sign(s))
            k1, k2 = gains[i]
            v[i] = -(CA2 @ xe)[i] - lam * ed[i] - k1 * math.sqrt(abs(s)) * sg + w[i]
            w[i] = w[i] - T * k2 * sg
        u = Minv @ v
        rhos.append(CA2 @ (x - xe) + np.array(STC_LAMBDA) * (CA @ (x - xe)))
        ts.append(t)
        Xs.append(x.copy())
        Us.append(u.copy())
        if k == n_samples:
            break
        ukf.predict(u)
        if check:
            kf.predict(u)
        x = sim.step(x, u, t, T)
    ts, X, U, rho = np.array(ts), np.array(Xs), np.array(Us), np.array(rhos)
    return ts, X, U, {"rho": rho, "filter_vs_kalman": est_diff / est_peak if est_peak else est_diff,
                      "gains": gains, "model": model}


def wheel_hop_ripple(ts, U, column, window=(9.0, 10.0)):
    """What is left of u after a least-squares fit of a constant and the sinusoid at
    sqrt(k_tf/m_wf) over the window: the chattering, max |residual|."""
    keep = (ts >= window[0] - 1e-12) & (ts <= window[1] + 1e-12)
    t, y = ts[keep], U[keep, column]
    w = math.sqrt(PARAMS["k_tf"] / PARAMS["m_wf"])
    M = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(M, y, rcond=None)
    return float(np.max(np.abs(y - M @ c))), float(math.hypot(c[1], c[2]))


def sliding_poles(A, B, C):
    CA, CA2, CAB = C @ A, C @ A @ A, C @ A @ B
    Lm = np.diag(STC_LAMBDA)
    K = np.linalg.inv(CAB) @ (CA2 + 2 * Lm @ CA + Lm @ Lm @ C)
    return np.linalg.eigvals(A - B @ K)


# ---------------------------------------------------------------------------------------------
def main():
    log(f"baselines_reference.py  (numpy {np.__version__}, scipy {scipy.__version__}, Python {sys.version.split()[0]})")
    A, B, E, C = plant()
    case = Case("bump", BUMP["bump_height"], [0.0, 0.0])
    out = {"description": "Independent reference of the baseline designs of docs/DESIGNS.md sections 8-10 "
                          "(tests/reference/baselines/baselines_reference.py). Poles [re, im] by decreasing "
                          "real part. Static controllers u = -K x + Nr r.",
           "plant_parameters": PARAMS, "bump": BUMP}
    checks = []

    # LQR
    lq = lqr_design(A, B)
    K = lq["K"]
    tf, tr = static_tyre_deflections()
    lqr_sum = static_loop("LQR", A, B, E, C, K, case)
    out["LQR"] = {"a_max": LQR_A_MAX, "pitch_factor": LQR_PITCH_FACTOR, "s_max": LQR_S_MAX, "F_max": LQR_F_MAX,
                  "static_tyre_deflections": [tf, tr], "Q": lq["Q"].tolist(), "N": lq["N"].tolist(),
                  "R": lq["R"].tolist(), "X": lq["X"].tolist(), "K": K.tolist(),
                  "feedforward": feedforward(A, B, C, K).tolist(), "riccati_residual_rel": lq["riccati_residual_rel"],
                  "controller_order": 0, **pole_summary(np.linalg.eigvals(A - B @ K)), "bump_summary": lqr_sum}
    log(f"LQR: K = {np.array2string(K, precision=6)}".replace("\n", ""))
    log(f"  residual {lq['riccati_residual_rel']:.2e}; slowest pole {out['LQR']['slowest_pole']}")
    checks += [
        ("LQR: peak |a_b| <= a_max", lqr_sum["peak_abs_a_b"] <= LQR_A_MAX),
        ("LQR: peak |s_f|, |s_r| <= s_max", max(lqr_sum["peak_abs_s_f"], lqr_sum["peak_abs_s_r"]) <= LQR_S_MAX),
        ("LQR: tyre extensions <= static deflections",
         lqr_sum["peak_tyre_extension_front"] <= tf and lqr_sum["peak_tyre_extension_rear"] <= tr),
        ("LQR: peak |u| <= F_max", max(lqr_sum["peak_abs_u1"], lqr_sum["peak_abs_u2"]) <= LQR_F_MAX),
        ("LQR: closed loop stable", out["LQR"]["max_real_part"] < 0),
    ]

    # Skyhook
    c_f, c_r = skyhook_gains()
    Ks = skyhook_k()
    sky_sum = static_loop("Skyhook", A, B, E, C, Ks, case)
    out["Skyhook"] = {"zeta": SKY_ZETA, "c_sky_front": c_f, "c_sky_rear": c_r, "K": Ks.tolist(),
                      "feedforward": feedforward(A, B, C, Ks).tolist(),
                      "G0_inverse": np.linalg.inv(-C @ np.linalg.solve(A, B)).tolist(),
                      "controller_order": 0, **pole_summary(np.linalg.eigvals(A - B @ Ks)), "bump_summary": sky_sum}
    log(f"Skyhook: c_f = {c_f:.6g} N s/m, c_r = {c_r:.6g} N s/m; slowest pole {out['Skyhook']['slowest_pole']}")
    checks += [("Skyhook: closed loop stable", out["Skyhook"]["max_real_part"] < 0),
               ("Skyhook: tyres stay on the road", sky_sum["peak_tyre_extension_front"] <= tf
                and sky_sum["peak_tyre_extension_rear"] <= tr)]

    # UKF_STC
    ts, X, U, info = ukf_stc_loop(A, B, E, C, case)
    d = road_heights(ts, case)
    write_csv(os.path.join(HERE, "UKF_STC.csv"), ts, X, U)
    stc_sum = bump_summary(ts, X, U, d)
    rho_rate = np.max(np.abs(np.diff(info["rho"], axis=0)), axis=0) / STC_T
    ripple = [wheel_hop_ripple(ts, U, c) for c in (0, 1)]
    sp = pole_summary(sliding_poles(A, B, C))
    variants = {}
    for label, kwargs in [("boundary_layer_1e-4", {"boundary": (1e-4, 1e-4)}),
                          ("boundary_layer_1e-3", {"boundary": (1e-3, 1e-3)}),
                          ("sample_time_1e-4", {"T": 1e-4}),
                          ("x_b_phi_only_L_450_300", {"rows": (0, 1), "L": (450.0, 300.0)})]:
        tv, Xv, Uv, iv = ukf_stc_loop(A, B, E, C, case, check=False, **kwargs)
        rate_v = np.max(np.abs(np.diff(iv["rho"], axis=0)), axis=0) / (tv[1] - tv[0])
        every = int(round(1e-3 / (tv[1] - tv[0])))
        tv, Xv, Uv = tv[::every], Xv[::every], Uv[::every]
        sv = bump_summary(tv, Xv, Uv, road_heights(tv, case))
        variants[label] = {"peak_abs_x_b": sv["peak_abs_x_b"], "rms_x_b": sv["rms_x_b"],
                           "peak_abs_phi": sv["peak_abs_phi"], "rms_phi": sv["rms_phi"],
                           "peak_abs_u1": sv["peak_abs_u1"], "peak_abs_u2": sv["peak_abs_u2"],
                           "u1_ripple": wheel_hop_ripple(tv, Uv, 0)[0], "u2_ripple": wheel_hop_ripple(tv, Uv, 1)[0],
                           "max_rho_rate": rate_v.tolist()}
        log(f"  UKF_STC variant {label}: {variants[label]}")
    out["UKF_STC"] = {
        "sample_time": STC_T, "lambda": list(STC_LAMBDA), "L": list(STC_L), "road_rate_intensity": STC_Q,
        "sensor_noise": STC_SENSOR, "P0": STC_P0,
        "k1": [g[0] for g in info["gains"]], "k2": [g[1] for g in info["gains"]],
        "controller_order": 12, "sliding_poles": sp["poles"], "sliding_slowest_pole": sp["max_real_part"],
        "sliding_pole_nearest_47.9j": sp["pole_nearest_47.9j"],
        "sliding_damping_pole_nearest_47.9j": sp["damping_pole_nearest_47.9j"],
        "max_rho_rate": rho_rate.tolist(), "filter_vs_kalman_rel": info["filter_vs_kalman"],
        "u1_ripple_9_10s": ripple[0][0], "u1_wheel_hop_amplitude_9_10s": ripple[0][1],
        "u2_ripple_9_10s": ripple[1][0], "u2_wheel_hop_amplitude_9_10s": ripple[1][1],
        "bump_summary": stc_sum, "variants": variants,
    }
    log(f"UKF_STC: k1 = {out['UKF_STC']['k1']}, k2 = {out['UKF_STC']['k2']}; max |rho'| = {rho_rate}; "
        f"filter vs Kalman {info['filter_vs_kalman']:.1e}; ripple u1 {ripple[0][0]:.4g} N on {ripple[0][1]:.4g} N, "
        f"u2 {ripple[1][0]:.4g} N on {ripple[1][1]:.4g} N")
    checks += [("UKF_STC: the filter is the Kalman filter (1e-9 of its peak)", info["filter_vs_kalman"] < 1e-9),
               ("UKF_STC: |rho'| below the design bound L in both channels", bool(np.all(rho_rate < np.array(STC_L)))),
               ("UKF_STC, x_b and phi only: |rho'| below its bound L = (450, 300)",
                bool(np.all(np.array(variants["x_b_phi_only_L_450_300"]["max_rho_rate"]) < np.array([450.0, 300.0])))),
               ("UKF_STC: the ideal sliding motion keeps the undamped wheel-hop zero",
                abs(sp["pole_nearest_47.9j"][0]) < 1e-6 and abs(sp["pole_nearest_47.9j"][1] - 47.905) < 1e-3)]

    for name in ("LQR", "Skyhook", "UKF_STC"):
        s = out[name]["bump_summary"]
        log(f"  {name}: peak |x_b| {s['peak_abs_x_b']:.4g} m, |phi| {s['peak_abs_phi']:.4g} rad, RMS x_b {s['rms_x_b']:.4g}, "
            f"RMS phi {s['rms_phi']:.4g}, |u1| {s['peak_abs_u1']:.4g} N, |u2| {s['peak_abs_u2']:.4g} N, "
            f"tyre ext {s['peak_tyre_extension_front'] * 1e3:.2f} / {s['peak_tyre_extension_rear'] * 1e3:.2f} mm, "
            f"x_f last s {s['max_abs_x_f_last_second']:.3g} m")
    with open(os.path.join(HERE, "baselines.json"), "w", newline="\n") as fh:
        fh.write(json_compact(out) + "\n")
    log("wrote LQR.csv, Skyhook.csv, UKF_STC.csv, baselines.json")
    for what, ok in checks:
        log(("  ok    " if ok else "  FAIL  ") + what)
    assert all(ok for _, ok in checks)
    return 0


if __name__ == "__main__":
    sys.exit(main())
