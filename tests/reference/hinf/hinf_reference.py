#!/usr/bin/env python3
"""Independent Python reference of the two H-infinity designs (docs/DESIGNS.md sections 6, 7).

SLICOT-based: the central controller at a fixed gamma is slycot's sb10fd (SLICOT SB10FD, Glover-Doyle
formulas), gamma_opt comes from a bisection around it. Nothing here reads Rust or FMU output; the plant
is halfcar_reference.build_matrices (the physics), the generalized plant is python-control's augw.

Numerics (the part that is not routine). Wu = 1e-11 makes the problem badly scaled. sb10fd on the
augw plant as it comes returns, depending on gamma, either the right controller or one with garbage
leading coefficients (the X-Riccati condition estimate is 1e-15, and the bisection's verdicts are not
monotone in gamma). What makes it reliable here:
  1. u scaled by 1/wu (D12 -> [0; I]), which sb10fd would do internally anyway, done up front;
  2. a symplectic diagonal state scaling x = T x~ that balances the X Hamiltonian of the scaled problem:
     scipy.linalg.matrix_balance(H) gives D, t_i = sqrt(d_i / d_(n+i)); if sb10fd fails or its answer
     does not check, the scalings t_X^a t_Y^(1-a) (t_Y from the Y Hamiltonian) for a = 0.75, 0.5, ... are
     tried in turn (on the SISO problem sb10fd's Y Riccati fails at some gammas for one and not another);
  3. every sb10fd answer is checked: closed loop stable, and max sigma of [Ws S; Wu K S] on a
     frequency grid (dense around 47.9 rad/s, evaluated on a balanced realization) <= gamma (1 + 1e-6).
     A gamma counts as achievable only if sb10fd succeeds AND the check passes.

Centralized: Ws = diag(w, w), w = 0.066667 (s + 11.45)^3 / (s + 0.2154)^3, Wu = 1e-11 I, controller at
1.0094 gamma_opt (it reproduces eq. (12)).
Decentralized: decoupler Dec = G^-1 p^2/(s + p)^2 (p = 1000), built as the 12-state inverse of DESIGNS.md
section 2 (filters + z' = (A - B M^-1 C A^2) z + B M^-1 v'', u = M^-1 (v'' - C A^2 z), M = C A B);
SISO S/KS on g = p^2/(s + p)^2 with Skogestad's weight w = ((s/M^(1/n) + omega_B)/(s + omega_B A^(1/n)))^n
= (1/M) ((s + omega_B M^(1/n))/(s + omega_B A^(1/n)))^n at 1.01 gamma_opt; K = Dec diag(k_red, k_red). Three
weights (DECENTRALIZED, transcribed from docs/LEVELS.md): the FMU default (M = 2, A = 1e-4, omega_B = 100,
n = 1, Wu = 1e-11, modes above 1e6 rad/s residualized), preset 1 (the same with omega_B = 500) and preset 2
(M = 2, A = 1e-8, omega_B = 1e5, n = 2, Wu = 1e-5, no residualization).
Residualization (modal): with the slow poles lambda_i (|lambda| <= cutoff, simple) and their residues
r_i = (C v_i)(w_i' B) / (w_i' v_i) from the right and left eigenvectors of the balanced realization,
k_red(s) = k(0) + sum_i r_i / lambda_i + sum_i r_i / (s - lambda_i): the slow modes, and the fast ones
replaced by their static gain. (An ordered Schur form and a Sylvester decoupling of sb10fd's realization,
whose output matrix is near 1e15 while the slow residue is 200, lose 1.2 % of that residue.)

Closed loops over the bump (continuous time, exact, through halfcar_reference.simulate_expm on the balanced
closed loop: without the diagonal balancing, the matrix exponential of a loop with gains near 1e12 is accurate
norm-wise only, and x_b at 1e-10 m drowns in its error): e = -y, u = K e. Each decentralized loop is also
computed the ideal way, y = S(s) y_open with S = 1/(1 + g k_red) (G Dec = diag(g) exactly), and the two must
agree within 1e-3 of the peak. Written: CentralizedHinf.csv, DecentralizedHinf.csv, DecentralizedHinf_preset1.csv,
DecentralizedHinf_preset2.csv (time, x_b, phi, u1, u2, x_f, v_f; 10001 rows every 1e-3 s), and
hinf_reference.json (gammas, controllers, frequency responses, poles, peaks and RMS over the run).

Run: python tests/reference/hinf/hinf_reference.py   (needs slycot, pinned in tests/requirements.txt)
"""

import json
import os
import sys
import warnings

import numpy as np
import scipy.linalg as sla

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import halfcar_reference as hr  # noqa: E402

import control  # noqa: E402
from slycot import sb10fd  # noqa: E402

WU = 1e-11
CENTRAL_WEIGHT = (0.066667, 11.45, 0.2154, 3)   # gain, zero, pole, order
CENTRAL_FACTOR = 1.0094
DEC_P = 1000.0
DEC_FACTOR = 1.01
NO_REDUCTION = None
# name: ((M, A, omega_B, n), Wu, residualization cutoff in rad/s or NO_REDUCTION)
DECENTRALIZED = {
    "DecentralizedHinf": ((2.0, 1e-4, 100.0, 1), 1e-11, 1e6),
    "DecentralizedHinf_preset1": ((2.0, 1e-4, 500.0, 1), 1e-11, 1e6),
    "DecentralizedHinf_preset2": ((2.0, 1e-8, 1e5, 2), 1e-5, NO_REDUCTION),
}
GAMMA_TOL = 1e-6
CSV_COLUMNS = ["time", "x_b", "phi", "u1", "u2", "x_f", "v_f"]
FREQS = np.logspace(-2, 5, 141)


def log(msg=""):
    print(msg, flush=True)


def weight_tf(gain, zero, pole, order):
    s = control.tf("s")
    return gain * ((s + zero) / (s + pole)) ** order


def skogestad(M, A, wB, n):
    """(gain, zero, pole, order) of ((s/M^(1/n) + wB)/(s + wB A^(1/n)))^n = (1/M) ((s + wB M^(1/n))/(s + wB A^(1/n)))^n."""
    return (1.0 / M, wB * M ** (1.0 / n), wB * A ** (1.0 / n), n)


def generalized_plant(G, w, nu, wu=WU):
    ny = G.noutputs
    Ws = control.append(*[control.ss(w)] * ny) if ny > 1 else control.ss(w)
    Wu = control.ss([], [], [], wu * np.eye(nu))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        P = control.augw(G, w1=Ws, w2=Wu)
    return P, ny, nu


def closed_loop_lft(A, B1, B2, C1, C2, D11, D12, D21, K):
    ak, bk, ck, dk = K
    n, nk = A.shape[0], ak.shape[0]
    Acl = np.block([[A + B2 @ dk @ C2, B2 @ ck], [bk @ C2, ak]])
    Bcl = np.vstack([B1 + B2 @ dk @ D21, bk @ D21])
    Ccl = np.hstack([C1 + D12 @ dk @ C2, D12 @ ck])
    Dcl = D11 + D12 @ dk @ D21
    return Acl, Bcl, Ccl, Dcl


def balanced(A, B, C):
    _, (s, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]


def freq_resp(A, B, C, D, w):
    return C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D


def grid_norm(A, B, C, D, extra=()):
    A, B, C = balanced(A, B, C)
    ws = np.concatenate([np.logspace(-4, 10, 2800), np.linspace(47.0, 49.0, 4001), np.asarray(extra, float)])
    return max(np.linalg.norm(freq_resp(A, B, C, D, w), 2) for w in ws)


class Problem:
    """A generalized plant P = augw(G, Ws, Wu), prepared for sb10fd (u normalized, see docstring)."""

    def __init__(self, P, nw, nu, wu=WU):
        self.P = P
        self.wu = wu
        self.nw, self.nu = nw, nu
        self.nz = P.noutputs - nw
        self.A, self.B, self.C, self.D = (np.asarray(m, float) for m in (P.A, P.B, P.C, P.D))
        self.n = self.A.shape[0]
        self.Bn = self.B.copy()
        self.Bn[:, nw:] /= wu
        self.Dn = self.D.copy()
        self.Dn[:, nw:] /= wu

    def parts(self):
        nw, nz = self.nw, self.nz
        A, B, C, D = self.A, self.B, self.C, self.D
        return A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw]

    def scaling(self, gamma):
        """Symplectic diagonal scaling that balances the X Hamiltonian of the normalized problem."""
        nw, nz, n = self.nw, self.nz, self.n
        A, B, C, D = self.A, self.Bn, self.C, self.Dn
        B1, B2, C1 = B[:, :nw], B[:, nw:], C[:nz]
        D1_ = D[:nz, :]
        R = D1_.T @ D1_ - np.diag([gamma ** 2] * nw + [0.0] * self.nu)
        Ri = np.linalg.inv(R)
        H = np.block([[A, np.zeros((n, n))], [-C1.T @ C1, -A.T]]) - np.vstack([B, -C1.T @ D1_]) @ Ri @ np.hstack([D1_.T @ C1, B.T])
        _, (s, _) = sla.matrix_balance(H, permute=False, separate=True)
        return np.sqrt(s[:n] / s[n:])

    def yscaling(self, gamma):
        """The same for the Y Hamiltonian (the dual: t_i = sqrt(d_(n+i) / d_i))."""
        nw, nz, n = self.nw, self.nz, self.n
        A, B, C, D = self.A, self.Bn, self.C, self.Dn
        B1, D_1 = B[:, :nw], D[:, :nw]
        Rt = D_1 @ D_1.T - np.diag([gamma ** 2] * nz + [0.0] * nw)
        Rti = np.linalg.inv(Rt)
        J = np.block([[A.T, np.zeros((n, n))], [-B1 @ B1.T, -A]]) - np.vstack([C.T, -B1 @ D_1.T]) @ Rti @ np.hstack([D_1 @ B1.T, C])
        _, (s, _) = sla.matrix_balance(J, permute=False, separate=True)
        return np.sqrt(s[n:] / s[:n])

    def sb10fd(self, gamma, t):
        """sb10fd at gamma on the problem in the coordinates x = diag(t) x~; K (y -> u) in the original units, or None."""
        As = self.A * t[None, :] / t[:, None]
        Bs = self.Bn / t[:, None]
        Cs = self.C * t[None, :]
        try:
            ak, bk, ck, dk, _ = sb10fd(self.n, self.nw + self.nu, self.nz + self.nw, self.nu, self.nw, gamma,
                                       As, Bs, Cs, self.Dn, ldwork=200000)
        except Exception:   # slycot raises on INFO != 0 (gamma not achievable or numerics)
            return None
        return ak, bk, ck / self.wu, dk / self.wu

    def scalings(self, gamma):
        """Candidate state scalings, tried in turn: t_X^a t_Y^(1-a). sb10fd's verdicts on the SISO problem
        depend on the scaling (its Y Riccati fails at some gammas for one scaling and not for another)."""
        tx, ty = self.scaling(gamma), self.yscaling(gamma)
        return [tx ** a * ty ** (1 - a) for a in (1.0, 0.75, 0.5, 0.9, 0.6, 0.25)]

    def check(self, gamma, K):
        A, B1, B2, C1, C2, D11, D12, D21 = self.parts()
        Acl, Bcl, Ccl, Dcl = closed_loop_lft(A, B1, B2, C1, C2, D11, D12, D21, K)
        abscissa = float(np.max(np.linalg.eigvals(Acl).real))
        if not abscissa < 0:
            return False, abscissa, np.inf
        nrm = grid_norm(Acl, Bcl, Ccl, Dcl)
        return nrm <= gamma * (1 + 1e-6), abscissa, nrm

    def design(self, gamma):
        """The first sb10fd controller that checks, over the candidate scalings; None if none does."""
        for t in self.scalings(gamma):
            K = self.sb10fd(gamma, t)
            if K is None:
                continue
            ok, abscissa, nrm = self.check(gamma, K)
            if ok:
                return K, abscissa, nrm
        return None

    def bisection(self, lo, hi, tol=GAMMA_TOL):
        assert self.design(hi) is not None, f"gamma = {hi} not achievable"
        it = 0
        while hi - lo > tol * hi:
            mid = 0.5 * (lo + hi)
            if self.design(mid) is None:
                lo = mid
            else:
                hi = mid
            it += 1
        return hi, lo, it


def ss_arrays(K):
    return [np.asarray(m, float) for m in K]


def tf_leading(K, i, j):
    ak, bk, ck, dk = K
    den = np.real(np.poly(np.linalg.eigvals(ak)))
    c, b = ck[i], bk[:, j]
    m1, m2 = c @ b, c @ ak @ b
    return {"num_s13": float(m1), "num_s12": float(m2 + den[1] * m1), "den_s13": float(den[1]), "den_s12": float(den[2])}


def schur_split(K, cutoff):
    """Ordered real Schur form (fast modes last) and Sylvester block diagonalization of K: the slow and
    the fast blocks (A_s, B_s, C_s), (A_f, B_f, C_f)."""
    ak, bk, ck, dk = K
    T, U, sdim = sla.schur(ak, output="real", sort=lambda re, im: abs(complex(re, im)) <= cutoff)
    ns = sdim
    A11, A12, A22 = T[:ns, :ns], T[:ns, ns:], T[ns:, ns:]
    X = sla.solve_sylvester(A11, -A22, -A12)      # A11 X - X A22 + A12 = 0
    n = ak.shape[0]
    W = np.eye(n)
    W[:ns, ns:] = X
    Wi = np.eye(n)
    Wi[:ns, ns:] = -X
    V, Vi = U @ W, Wi @ U.T
    B = Vi @ bk
    C = ck @ V
    return (A11, B[:ns], C[:, :ns]), (A22, B[ns:], C[:, ns:])


def residualize(K, cutoff):
    """Residualization of the SISO K's modes faster than `cutoff` (module docstring): returns (k_red, the
    discarded poles). k_red = D_red + sum_i r_i / (s - lambda_i) over the slow poles lambda_i, with
    D_red = D - C_f A_f^-1 B_f of the Schur block split and the residues r_i = (C v_i)(w_i' B) / (w_i' v_i)
    from the eigenvectors of the balanced realization. Each of the two is the accurate one of its pair:
    the Schur split's slow block C_s B_s is 1.2 % off (C near 1e15, the residue 200), and the modal
    D_red = k(0) + sum r_i / lambda_i is the difference of two numbers near 2e4."""
    lam = np.linalg.eigvals(K[0])
    slow = np.abs(lam) <= cutoff
    if np.all(slow):
        return K, np.array([])
    _, (a_f, b_f, c_f) = schur_split(K, cutoff)
    d_red = float((K[3] - c_f @ np.linalg.solve(a_f, b_f)).item())
    ak, bk, ck = balanced(*K[:3])
    lam, V = np.linalg.eig(ak)
    slow = np.abs(lam) <= cutoff
    ls = lam[slow]
    gaps = [abs(a - b) / max(abs(a), abs(b)) for i, a in enumerate(ls) for b in ls[i + 1:]]
    assert not gaps or min(gaps) > 1e-6, f"residualize: slow poles {ls} are not simple"
    W = np.linalg.inv(V)            # rows: left eigenvectors, W V = I
    residues = (ck @ V[:, slow]).ravel() * (W[slow] @ bk).ravel()
    # real realization: a real pole, or a pair as [[re, im], [-im, re]] with residue r:
    # r/(s - l) + conj(r)/(s - conj(l)) = C (sI - A)^-1 B with B = [2; 0], C = [re r, im r]
    blocks_a, blocks_b, blocks_c = [], [], []
    for l, r in zip(ls, residues):
        if abs(l.imag) <= 1e-12 * abs(l):
            blocks_a.append(np.array([[l.real]]))
            blocks_b.append(np.array([[1.0]]))
            blocks_c.append(np.array([[r.real]]))
        elif l.imag > 0:
            blocks_a.append(np.array([[l.real, l.imag], [-l.imag, l.real]]))
            blocks_b.append(np.array([[2.0], [0.0]]))
            blocks_c.append(np.array([[r.real, r.imag]]))
    A_red = sla.block_diag(*blocks_a)
    B_red = np.vstack(blocks_b)
    C_red = np.hstack(blocks_c)
    return (A_red, B_red, C_red, np.array([[d_red]])), lam[~slow]


def decoupler(A, B, C, p):
    """Dec = G^-1 p^2/(s+p)^2 from v to u: states [v_f (2), v_f' (2), z (8)] (DESIGNS.md section 2)."""
    M = C @ A @ B
    Mi = np.linalg.inv(M)
    CA2 = C @ A @ A
    Abar = A - B @ Mi @ CA2
    ny, n = 2, A.shape[0]
    N = 2 * ny + n
    # v_f'' = p^2 v - p^2 v_f - 2 p v_f' (row map over [v_f, v_f', z] and the input v)
    V2x = np.hstack([-p * p * np.eye(ny), -2 * p * np.eye(ny), np.zeros((ny, n))])
    V2u = p * p * np.eye(ny)
    Ad = np.zeros((N, N))
    Ad[:ny, ny:2 * ny] = np.eye(ny)
    Ad[ny:2 * ny] = V2x
    Ad[2 * ny:] = B @ Mi @ V2x
    Ad[2 * ny:, 2 * ny:] += Abar
    Bd = np.zeros((N, ny))
    Bd[ny:2 * ny] = V2u
    Bd[2 * ny:] = B @ Mi @ V2u
    Cd = Mi @ (V2x - np.hstack([np.zeros((ny, 2 * ny)), CA2]))
    Dd = Mi @ V2u
    return Ad, Bd, Cd, Dd


def series(K1, K2):
    """y = K2(K1(u))."""
    a1, b1, c1, d1 = K1
    a2, b2, c2, d2 = K2
    n1, n2 = a1.shape[0], a2.shape[0]
    A = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    B = np.vstack([b1, b2 @ d1])
    C = np.hstack([d2 @ c1, c2])
    return A, B, C, d2 @ d1


def block_diag_ss(K, copies):
    a, b, c, d = K
    return (sla.block_diag(*[a] * copies), sla.block_diag(*[b] * copies), sla.block_diag(*[c] * copies), sla.block_diag(*[d] * copies))


def plant_loop(A, B, E, C, K):
    """Closed loop of the plant and u = K e, e = -y: states [x; xc], input d, outputs [x_b, phi, u1, u2, x_f, v_f]."""
    ak, bk, ck, dk = K
    n, nk = A.shape[0], ak.shape[0]
    Acl = np.block([[A - B @ dk @ C, B @ ck], [-bk @ C, ak]])
    Ecl = np.vstack([E, np.zeros((nk, 2))])
    Cu = np.hstack([-dk @ C, ck])
    Cy = np.hstack([C, np.zeros((2, nk))])
    Cx = np.zeros((2, n + nk))
    Cx[0, 0], Cx[1, 1] = 1.0, 1.0
    return Acl, Ecl, np.vstack([Cy, Cu, Cx])


def centralized_design(A, B, C, factor=CENTRAL_FACTOR, gamma=None):
    G = control.ss(A, B, C, np.zeros((2, 2)))
    P, nw, nu = generalized_plant(G, weight_tf(*CENTRAL_WEIGHT), 2)
    prob = Problem(P, nw, nu)
    floor = CENTRAL_WEIGHT[0]
    out = {}
    if gamma is None:
        g_opt, lower, it = prob.bisection(floor * (1 + 1e-9), 10 * floor)
        out.update(gamma_opt=g_opt, gamma_lower=lower, bisection_iterations=it)
        gamma = factor * g_opt
    res = prob.design(gamma)
    assert res is not None, f"centralized: sb10fd at gamma = {gamma} does not check"
    K, abscissa, nrm = res
    out.update(gamma=gamma, K=ss_arrays(K), closed_loop_norm=nrm, closed_loop_abscissa=abscissa)
    return out


def siso_plant(p=DEC_P):
    return control.ss([[0.0, 1.0], [-p * p, -2 * p]], [[0.0], [p * p]], [[1.0, 0.0]], [[0.0]])


def decentralized_design(A, B, C, factor=DEC_FACTOR, gamma=None, name="DecentralizedHinf"):
    """The decentralized design of the weight DECENTRALIZED[name] (module docstring)."""
    skogestad_parameters, wu, cutoff = DECENTRALIZED[name]
    p = DEC_P
    g = siso_plant(p)
    w = skogestad(*skogestad_parameters)
    P, nw, nu = generalized_plant(g, weight_tf(*w), 1, wu)
    prob = Problem(P, nw, nu, wu)
    out = {}
    if gamma is None:
        g_opt, lower, it = prob.bisection(w[0] * (1 + 1e-9), 10 * w[0])
        out.update(gamma_opt=g_opt, gamma_lower=lower, bisection_iterations=it)
        gamma = factor * g_opt
    res = prob.design(gamma)
    assert res is not None, f"{name}: sb10fd at gamma = {gamma} does not check"
    Kfull, abscissa, nrm = res
    Kfull = ss_arrays(Kfull)
    Kred, fast = (Kfull, np.array([])) if cutoff is NO_REDUCTION else residualize(Kfull, cutoff)
    dec = decoupler(A, B, C, p)
    K = series(block_diag_ss(Kred, 2), dec)
    out.update(gamma=gamma, siso_full=Kfull, siso_reduced=Kred, discarded=fast,
               decoupler=ss_arrays(dec), K=ss_arrays(K), closed_loop_norm=nrm, closed_loop_abscissa=abscissa)
    return out


def simulate_balanced(Acl, Ecl, case):
    """hr.simulate_expm on D^-1 A D, D^-1 E (D: scipy's diagonal balancing of A), states mapped back."""
    _, (d, _) = sla.matrix_balance(Acl, permute=False, separate=True)
    ts, Xb = hr.simulate_expm(Acl * d[None, :] / d[:, None], None, Ecl / d[:, None], case)
    return ts, Xb * d[None, :]


def ideal_outputs(A, E, C, g, Kred, case):
    """y_i = S(s) y_open,i for i = x_b, phi: the open-loop plant's output into 1/(1 + g k_red)."""
    ak, bk, ck, dk = Kred
    ga, gb, gc = (np.asarray(m, float) for m in (g.A, g.B, g.C))
    n0, ng, nk = A.shape[0], ga.shape[0], ak.shape[0]
    # loop states [x_g; x_k]: e = r - gc x_g, u = ck x_k + dk e
    As = np.block([[ga - gb @ dk @ gc, gb @ ck], [-bk @ gc, ak]])
    Bs = np.vstack([gb @ dk, bk])
    Cs = np.hstack([-gc, np.zeros((1, nk))])
    out = []
    for i in range(2):
        Ci = C[i:i + 1]
        Acas = np.block([[A, np.zeros((n0, ng + nk))], [Bs @ Ci, As]])
        Ecas = np.vstack([E, np.zeros((ng + nk, 2))])
        ts, X = simulate_balanced(Acas, Ecas, case)
        out.append(X @ np.hstack([Ci, Cs]).ravel())
    return np.column_stack(out)


def write_csv(path, ts, Y):
    with open(path, "w", newline="\n") as fh:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for k in range(len(ts)):
            fh.write(",".join(repr(float(v)) for v in (ts[k], *Y[k])) + "\n")


def jsonable(K):
    return {"A": K[0].tolist(), "B": K[1].tolist(), "C": K[2].tolist(), "D": K[3].tolist()}


def response(K):
    A, B, C = balanced(*K[:3])
    return [[[complex(v).real, complex(v).imag] for v in freq_resp(A, B, C, K[3], w).ravel()] for w in FREQS]


def main():
    A, B, E, C = hr.build_matrices(hr.PARAMS)
    case = hr.Case("bump", hr.BUMP["bump_height"], [0.0, 0.0])
    result = {"wu": WU, "freqs": FREQS.tolist()}
    designs = [("CentralizedHinf", lambda: centralized_design(A, B, C))]
    designs += [(name, lambda name=name: decentralized_design(A, B, C, name=name)) for name in DECENTRALIZED]
    for name, fn in designs:
        d = fn()
        K = d["K"]
        Acl, Ecl, Ccl = plant_loop(A, B, E, C, K)
        poles = np.linalg.eigvals(Acl)
        ts, X = simulate_balanced(Acl, Ecl, case)
        Y = X @ Ccl.T
        write_csv(os.path.join(HERE, f"{name}.csv"), ts, Y)
        up = poles[poles.imag >= 0]
        near = up[np.argmin(np.abs(up - 47.9j))]
        entry = {k: v for k, v in d.items() if not isinstance(v, (list, np.ndarray))}
        entry.update(order=int(K[0].shape[0]), K=jsonable(K), K_response=response(K),
                     closed_loop_slowest_pole=float(np.max(poles.real)), pole_near_47_9j=[float(near.real), float(near.imag)],
                     peak_abs_x_b=float(np.max(np.abs(Y[:, 0]))), peak_abs_phi=float(np.max(np.abs(Y[:, 1]))),
                     rms_x_b=float(np.sqrt(np.mean(Y[:, 0] ** 2))), rms_phi=float(np.sqrt(np.mean(Y[:, 1] ** 2))),
                     peak_abs_u1=float(np.max(np.abs(Y[:, 2]))), peak_abs_u2=float(np.max(np.abs(Y[:, 3]))),
                     max_abs_x_f_last_second=float(np.max(np.abs(Y[ts >= 9.0 - 1e-12, 4]))))
        if name == "CentralizedHinf":
            entry["eq12_leading"] = {f"K{i + 1}{j + 1}": tf_leading(K, i, j) for i in range(2) for j in range(2)}
        else:
            skogestad_parameters, wu, cutoff = DECENTRALIZED[name]
            entry.update(weight=dict(M=skogestad_parameters[0], A=skogestad_parameters[1], omega_B=skogestad_parameters[2],
                                     n=skogestad_parameters[3], wu=wu, cutoff=cutoff))
            entry["discarded_poles"] = [[float(p.real), float(p.imag)] for p in d["discarded"]]
            entry["siso_full"] = jsonable(d["siso_full"])
            entry["siso_reduced"] = jsonable(d["siso_reduced"])
            Yi = ideal_outputs(A, E, C, siso_plant(), d["siso_reduced"], case)
            mismatch = float(np.max(np.abs(Yi - Y[:, :2]).max(axis=0) / np.abs(Yi).max(axis=0)))
            entry["mimo_vs_ideal"] = mismatch
            assert mismatch < 1e-3, f"{name}: the MIMO loop and S y_open differ by {mismatch:.2e} of the peak"
        result[name] = entry
        log(f"{name}: gamma_opt = {d['gamma_opt']:.9g} ({d['bisection_iterations']} bisections), gamma = {d['gamma']:.9g}, "
            f"order {entry['order']}, closed-loop norm / gamma = {d['closed_loop_norm'] / d['gamma']:.7f}, "
            f"slowest pole {entry['closed_loop_slowest_pole']:.4e}, near 47.9j {near:.6g}")
        log(f"   bump: peak |x_b| {entry['peak_abs_x_b']:.4e} m, |phi| {entry['peak_abs_phi']:.4e} rad, "
            f"RMS x_b {entry['rms_x_b']:.4e} m, phi {entry['rms_phi']:.4e} rad, "
            f"|u1| {entry['peak_abs_u1']:.4e} N, |u2| {entry['peak_abs_u2']:.4e} N, |x_f| in the last second {entry['max_abs_x_f_last_second']:.4e} m")
        if "mimo_vs_ideal" in entry:
            log(f"   MIMO loop against S y_open: {entry['mimo_vs_ideal']:.2e} of the peak")
        if "eq12_leading" in entry:
            for k, v in entry["eq12_leading"].items():
                log(f"   {k}: {v['num_s13']:.4e} s^13 + {v['num_s12']:.4e} s^12 / s^14 + {v['den_s13']:.2f} s^13 + {v['den_s12']:.4e} s^12")
    with open(os.path.join(HERE, "hinf_reference.json"), "w") as fh:
        json.dump(result, fh, indent=1)
        fh.write("\n")


if __name__ == "__main__":
    main()
