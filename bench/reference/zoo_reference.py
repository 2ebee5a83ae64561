#!/usr/bin/env python3
"""Independent reference values for the problem zoo (examples/zoo/, issue #15).

Each problem is transcribed here by hand from its statement (the comment at the top of the
file), not read from the TOML, so a typo in a file shows up as a disagreement.

Transcription: Hermite-Simpson collocation in separated form (states and controls at the
nodes and the interval midpoints; Betts, Practical Methods for Optimal Control Using
Nonlinear Programming, 2nd ed., sec. 4.6.6), cost and integral constraints by Simpson's
rule on the same points, every path constraint at every node and midpoint.

Phases: a problem lists its arcs (e.g. "u = -1", "on the constraint", "free"); each arc is
a phase with its own duration as an NLP variable and uniform intervals inside, and an arc
imposes its defining equality (control on a bound, constraint active) at its points. The
junctions are then mesh nodes and Hermite-Simpson keeps a high order; the arc structure of
each problem was read off a one-phase solve (--structure prints it). A problem with a
smooth solution has one phase.

Meshes: N intervals per phase, N doubled from N0 (warm start from the previous mesh) until
two successive costs agree to REL_TOL relative (or N_MAX is reached); the value is the
Richardson extrapolation of the last two meshes with the order observed on the last three,
the error estimate the larger of |J_N - J_rich| and the IPOPT floor.

Analytic values (closed forms derived in the files' comments) are recorded next to the
direct value; the script checks that they agree within the direct method's error.

Usage:  bench/.venv/bin/python bench/reference/zoo_reference.py [--structure] [problem ...]
        [--out FILE]
Writes: bench/reference/zoo_reference.json (merged with the problems already in it)
"""

import argparse
import datetime
import json
import math
import os
import platform
import sys
import time

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "zoo_reference.json")

IPOPT_OPTIONS = {
    "tol": 1e-12,
    "acceptable_iter": 0,
    "acceptable_tol": 1e-12,
    "bound_relax_factor": 0.0,
    "constr_viol_tol": 1e-12,
    "max_iter": 3000,
    "print_level": 0,
    "sb": "yes",
}
REL_TOL = 1e-9      # stop refining when two successive meshes agree to this
N_MAX = 400         # intervals per phase at most (one phase)
N_MAX_PHASES = 200  # intervals per phase at most (several phases: junctions are nodes)
ERROR_FLOOR = 1e-10  # smallest error claimed (IPOPT tolerance, accumulated)
STRUCTURE_N = 200   # one-phase mesh that starts a multi-phase problem


class Problem:
    """An OCP for the direct method.

    f(x, u, t) -> x', L(x, u, t) -> running cost (or None), phi(xf, tf) -> terminal cost,
    x0, xf: lists with a value or None (free), tf: a number (fixed) or (guess, lo, hi),
    ubounds: [(lo, hi)] per control (None = unbounded), path: [g(x, u, t)] meaning g <= 0,
    integrals: [(k(x, u, t), value)], bc: [psi(x0, xf, tf)] meaning psi = 0,
    phases: [(name, eq(x, u, t) -> list of expressions = 0, duration guess fraction)],
    junction: [(k, e(x) -> list of expressions = 0 at the end of phase k)] (the entry of a
    state-constrained arc: the arc itself imposes the control that keeps g = 0, e.g. u = 0
    for x = l with x'' = u, so that the NLP constraints stay independent; on an arc
    the control bounds and path constraints are not imposed, only its equalities),
    guess(t_normalized) -> (x list, u list).
    """

    def __init__(self, name, nx, nu, f, x0, xf, tf, L=None, phi=None, ubounds=None,
                 path=(), integrals=(), bc=(), phases=None, guess=None, analytic=None,
                 analytic_note="", n0=25, n_max=None, statement="", junction=()):
        self.name, self.nx, self.nu, self.f = name, nx, nu, f
        self.x0, self.xf, self.tf = x0, xf, tf
        self.L, self.phi = L, phi
        self.ubounds = ubounds or [(None, None)] * nu
        self.path, self.integrals, self.bc = list(path), list(integrals), list(bc)
        self.phases = phases or [("free", None, 1.0)]
        self.guess = guess
        self.analytic, self.analytic_note = analytic, analytic_note
        self.n0 = n0
        # an analytic value is the reference: the direct method only cross-checks it,
        # on two meshes (catches a typo in a file, not a 1e-9 discrepancy)
        self.n_max = n_max or (2 * n0 if analytic is not None else
                               N_MAX_PHASES if phases and len(phases) > 1 else N_MAX)
        self.statement = statement
        self.junction = list(junction)


def one_phase(p):
    """The problem without its arcs: one phase, every constraint at every point."""
    q = Problem(p.name, p.nx, p.nu, p.f, p.x0, p.xf, p.tf, p.L, p.phi, p.ubounds, p.path,
                p.integrals, p.bc, None, p.guess)
    return q


def solve(p, n, warm=None):
    """One NLP: every phase with n intervals. Returns (J, solution dict).

    A multi-phase problem without a warm start starts from the one-phase solution on a
    uniform mesh of STRUCTURE_N intervals (the phases cut at the guessed arc fractions)."""
    if warm is None and len(p.phases) > 1:
        _, s1 = solve(one_phase(p), STRUCTURE_N)
        tau1, X1, U1 = s1["phases"][0]
        fr = np.array([ph[2] for ph in p.phases], float)
        fr = fr / fr.sum()
        edges = np.concatenate([[0.0], np.cumsum(fr)])
        ph = []
        for k in range(len(p.phases)):
            s = edges[k] + (edges[k + 1] - edges[k]) * tau1
            ph.append((tau1, np.array([np.interp(s, tau1, r) for r in X1]),
                       np.array([np.interp(s, tau1, r) for r in U1])))
        warm = {"phases": ph, "T": s1["T"].sum() * fr}
    opti = ca.Opti()
    free_tf = not isinstance(p.tf, (int, float))
    K = len(p.phases)
    if free_tf:
        tf_guess, tf_lo, tf_hi = p.tf
    else:
        tf_guess = float(p.tf)
    fr = np.array([ph[2] for ph in p.phases], float)
    fr = fr / fr.sum()
    if K > 1 or free_tf:
        T = opti.variable(K)
        opti.subject_to(T >= 1e-6)
        tf = ca.sum1(T)
        if free_tf:
            opti.subject_to(opti.bounded(tf_lo, tf, tf_hi))
        else:
            opti.subject_to(tf == tf_guess)
    else:
        T = ca.DM([tf_guess])
        tf = tf_guess
    J = 0
    ints = [0] * len(p.integrals)
    Xs, Xms, Us, Ums = [], [], [], []
    t_start = 0
    for k, (_, eq, _) in enumerate(p.phases):
        X = opti.variable(p.nx, n + 1)
        Xm = opti.variable(p.nx, n)
        U = opti.variable(p.nu, n + 1)
        Um = opti.variable(p.nu, n)
        Xs.append(X), Xms.append(Xm), Us.append(U), Ums.append(Um)
        h = T[k] / n
        if k > 0:
            opti.subject_to(X[:, 0] == Xs[k - 1][:, -1])
        def tt(s):
            return t_start + s * h
        F = [p.f(X[:, i], U[:, i], tt(i)) for i in range(n + 1)]
        for i in range(n):
            fm = p.f(Xm[:, i], Um[:, i], tt(i + 0.5))
            opti.subject_to(Xm[:, i] == (X[:, i] + X[:, i + 1]) / 2 + h / 8 * (F[i] - F[i + 1]))
            opti.subject_to(X[:, i + 1] - X[:, i] == h / 6 * (F[i] + 4 * fm + F[i + 1]))
            if p.L is not None:
                J += h / 6 * (p.L(X[:, i], U[:, i], tt(i)) + 4 * p.L(Xm[:, i], Um[:, i], tt(i + 0.5))
                              + p.L(X[:, i + 1], U[:, i + 1], tt(i + 1)))
            for j, (kf, _) in enumerate(p.integrals):
                ints[j] += h / 6 * (kf(X[:, i], U[:, i], tt(i)) + 4 * kf(Xm[:, i], Um[:, i], tt(i + 0.5))
                                    + kf(X[:, i + 1], U[:, i + 1], tt(i + 1)))
        pts = [(X[:, i], U[:, i], tt(i)) for i in range(n + 1)] + \
              [(Xm[:, i], Um[:, i], tt(i + 0.5)) for i in range(n)]
        for (x, u, t) in pts:
            if eq is not None:
                # an arc: its equalities define it; the bounds and path constraints it
                # satisfies next to them would be degenerate (active with the equality)
                for e in eq(x, u, t):
                    opti.subject_to(e == 0)
                continue
            for j, (lo, hi) in enumerate(p.ubounds):
                if lo is not None:
                    opti.subject_to(u[j] >= lo)
                if hi is not None:
                    opti.subject_to(u[j] <= hi)
            for g in p.path:
                opti.subject_to(g(x, u, t) <= 0)
        for (kk, fn) in p.junction:
            if kk == k:
                for e in fn(X[:, -1]):
                    opti.subject_to(e == 0)
        t_start = t_start + T[k]
    x0, xfv = Xs[0][:, 0], Xs[-1][:, -1]
    for i, v in enumerate(p.x0):
        if v is not None:
            opti.subject_to(x0[i] == v)
    for i, v in enumerate(p.xf):
        if v is not None:
            opti.subject_to(xfv[i] == v)
    for psi in p.bc:
        opti.subject_to(psi(x0, xfv, tf) == 0)
    for j, (_, val) in enumerate(p.integrals):
        opti.subject_to(ints[j] == val)
    if p.phi is not None:
        J += p.phi(xfv, tf)
    opti.minimize(J)

    # guess
    for k in range(K):
        if warm is not None:
            tauw, Xw, Uw = warm["phases"][k]
            tau = np.linspace(0, 1, n + 1)
            taum = (tau[:-1] + tau[1:]) / 2
            ip = lambda A, s: np.array([np.interp(s, tauw, A[r]) for r in range(A.shape[0])])
            opti.set_initial(Xs[k], ip(Xw, tau)), opti.set_initial(Xms[k], ip(Xw, taum))
            opti.set_initial(Us[k], ip(Uw, tau)), opti.set_initial(Ums[k], ip(Uw, taum))
        elif p.guess is not None:
            c0 = fr[:k].sum()
            tau = c0 + fr[k] * np.linspace(0, 1, 2 * n + 1)
            G = [p.guess(s) for s in tau]
            XG = np.array([g[0] for g in G]).T
            UG = np.array([g[1] for g in G]).T
            opti.set_initial(Xs[k], XG[:, ::2]), opti.set_initial(Xms[k], XG[:, 1::2])
            opti.set_initial(Us[k], UG[:, ::2]), opti.set_initial(Ums[k], UG[:, 1::2])
    if K > 1 or free_tf:
        if warm is not None:
            opti.set_initial(T, warm["T"])
        else:
            opti.set_initial(T, tf_guess * fr)
    opti.solver("ipopt", {"print_time": False}, IPOPT_OPTIONS)
    sol = opti.solve()
    Tv = np.atleast_1d(np.array(sol.value(T), float)) if (K > 1 or free_tf) else np.array([tf_guess])
    phases = []
    for k in range(K):
        # nodes and midpoints merged, in normalized phase time
        Xn, Xmn = np.atleast_2d(sol.value(Xs[k])), np.atleast_2d(sol.value(Xms[k]))
        Un, Umn = np.atleast_2d(sol.value(Us[k])), np.atleast_2d(sol.value(Ums[k]))
        tau = np.linspace(0, 1, 2 * n + 1)
        Xa = np.zeros((p.nx, 2 * n + 1)); Xa[:, ::2] = Xn; Xa[:, 1::2] = Xmn
        Ua = np.zeros((p.nu, 2 * n + 1)); Ua[:, ::2] = Un; Ua[:, 1::2] = Umn
        phases.append((tau, Xa, Ua))
    return float(sol.value(J)), {"phases": phases, "T": Tv}


def structure(p, n=400):
    """One-phase solve on a uniform mesh; prints where controls sit on bounds and path
    constraints are active, to read off the arc structure."""
    J, s = solve(one_phase(p), n)
    tau, X, U = s["phases"][0]
    t = tau * s["T"].sum()
    print(f"{p.name}: J = {J:.12g}, tf = {s['T'].sum():.10g}")
    flags = []
    for i in range(len(t)):
        f = []
        for j, (lo, hi) in enumerate(p.ubounds):
            if lo is not None and abs(U[j, i] - lo) < 1e-6:
                f.append(f"u{j}=lo")
            if hi is not None and abs(U[j, i] - hi) < 1e-6:
                f.append(f"u{j}=hi")
        for j, g in enumerate(p.path):
            v = float(ca.DM(g(ca.DM(X[:, i]), ca.DM(U[:, i]), t[i])))
            if v > -1e-6:
                f.append(f"g{j}")
        flags.append(" ".join(f) or "free")
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or flags[i] != flags[start]:
            print(f"  [{t[start]:.5f}, {t[i - 1]:.5f}] {flags[start]}")
            start = i


def reference(p):
    """Meshes doubled from n0; Richardson on the last two."""
    rows, warm, n = [], None, p.n0
    t0 = time.time()
    fallback = None
    while n <= p.n_max:
        try:
            J, warm = solve(p, n, warm)
        except RuntimeError as e:
            if len(p.phases) == 1 or len(rows) >= 3:
                raise
            # the phased NLP failed (IPOPT at its iteration limit near a degenerate
            # junction): uniform meshes on one phase instead, the error from their spread
            fallback = f"{len(p.phases)}-phase NLP failed at N = {n} ({str(e).split('is ')[-1]}), one phase instead"
            print(f"  {p.name}: {fallback}", flush=True)
            q = one_phase(p)
            q.n0, q.n_max, q.analytic, q.analytic_note, q.statement = 50, 800, p.analytic, p.analytic_note, p.statement
            r = reference(q)
            r["fallback"] = fallback
            r["phased_meshes"] = [{"intervals_per_phase": a, "value": b} for a, b in rows]
            return r
        rows.append((n, J))
        print(f"  {p.name}: N = {n:5d} per phase, J = {J:.15g}", flush=True)
        if len(rows) >= 2 and abs(rows[-1][1] - rows[-2][1]) <= REL_TOL * max(1.0, abs(J)):
            break
        n *= 2
    Js = [r[1] for r in rows]
    best, order, err = Js[-1], None, abs(Js[-1] - Js[-2]) if len(Js) >= 2 else None
    if len(Js) >= 3 and Js[-2] != Js[-1] and (Js[-3] - Js[-2]) * (Js[-2] - Js[-1]) > 0:
        order = math.log2(abs((Js[-3] - Js[-2]) / (Js[-2] - Js[-1])))
        if order > 0.5:
            best = Js[-1] + (Js[-1] - Js[-2]) / (2 ** order - 1)
            err = abs(best - Js[-1])
    # conservative: at least the change between the two finest meshes
    if len(Js) >= 2:
        err = max(err or 0.0, abs(Js[-1] - Js[-2]))
    err = max(err or 0.0, ERROR_FLOOR * max(1.0, abs(best)))
    out = {
        "problem": p.name,
        "statement": p.statement,
        "value": best,
        "error_estimate": err,
        "method": ("direct: Hermite-Simpson, " + str(len(p.phases)) + " phase(s) "
                   + "(" + ", ".join(ph[0] for ph in p.phases) + "), N doubled"
                   + (f", Richardson with observed order {order:.2f}" if order and order > 0.5 else
                      ", finest mesh (error = change from the previous mesh)")),
        "meshes": [{"intervals_per_phase": r[0], "value": r[1]} for r in rows],
        "final_time": float(warm["T"].sum()),
        "phase_durations": [float(v) for v in warm["T"]],
        "wall_time_s": round(time.time() - t0, 2),
    }
    if p.analytic is not None:
        out["analytic"] = p.analytic
        out["analytic_formula"] = p.analytic_note
        out["direct_minus_analytic"] = best - p.analytic
    return out


# ---------------------------------------------------------------------------------------
# The zoo, each transcribed from the statement in examples/zoo/<name>.toml.

def v(*a):
    return ca.vertcat(*a)


def problems():
    P = []
    # Bryson-Denham, x <= l, J = 1/2 int u^2
    bd_f = lambda x, u, t: v(x[1], u[0])
    bd_guess = lambda s: ([s * (1 - s) * 0.3, 1 - 2 * s], [0.0])
    l = 1 / 9
    P.append(Problem("bryson_denham_arc", 2, 1, bd_f, [0, 1], [0, -1], 1.0,
                     L=lambda x, u, t: 0.5 * u[0] ** 2, path=[lambda x, u, t, l=l: x[0] - l],
                     phases=[("free", None, 3 * l), ("x = l", lambda x, u, t: [u[0]], 1 - 6 * l),
                             ("free", None, 3 * l)],
                     junction=[(0, lambda x, l=l: [x[0] - l, x[1]])],
                     guess=bd_guess, analytic=4 / (9 * l), analytic_note="J = 4/(9 l), l = 1/9",
                     statement="x'=v, v'=u, min 1/2 int_0^1 u^2, x(0)=0, v(0)=1, x(1)=0, v(1)=-1, x <= 1/9"))
    l2 = 0.2
    P.append(Problem("bryson_denham_touch", 2, 1, bd_f, [0, 1], [0, -1], 1.0,
                     L=lambda x, u, t: 0.5 * u[0] ** 2, path=[lambda x, u, t: x[0] - l2],
                     phases=[("free", None, 0.5), ("free", None, 0.5)],
                     bc=[], guess=bd_guess,
                     analytic=8 * (1 - 6 * l2 + 12 * l2 ** 2),
                     analytic_note="J = 8 (1 - 6 l + 12 l^2), 1/6 <= l <= 1/4, l = 1/5: 56/25",
                     statement="Bryson-Denham with x <= 1/5 (touch point at t = 1/2)"))
    # the touch point is the junction: x = l at the end of phase 1 (a point condition)
    P[-1].junction = [(0, lambda x: [x[0] - l2, x[1]])]
    # double integrator, minimum time
    di_f = lambda x, u, t: v(x[1], u[0])
    di_guess = lambda s: ([1 - s, 0.0], [0.0])
    P.append(Problem("double_integrator_min_time", 2, 1, di_f, [1, 0], [0, 0], (1.0, 0.1, 10.0),
                     phi=lambda xf, tf: tf, ubounds=[(-1, 1)],
                     phases=[("u = -1", lambda x, u, t: [u[0] + 1], 0.5), ("u = +1", lambda x, u, t: [u[0] - 1], 0.5)],
                     guess=di_guess, analytic=2.0, analytic_note="tf = 2 sqrt(x0), x0 = 1",
                     statement="min tf, x'=v, v'=u, |u|<=1, (1,0) -> (0,0)"))
    vmax = 0.5
    P.append(Problem("double_integrator_speed_limit", 2, 1, di_f, [1, 0], [0, 0], (2.0, 0.1, 10.0),
                     phi=lambda xf, tf: tf, ubounds=[(-1, 1)],
                     path=[lambda x, u, t: x[1] - vmax, lambda x, u, t: -vmax - x[1]],
                     phases=[("u = -1", lambda x, u, t: [u[0] + 1], 0.2),
                             ("v = -vmax", lambda x, u, t: [u[0]], 0.6),
                             ("u = +1", lambda x, u, t: [u[0] - 1], 0.2)],
                     guess=lambda s: ([1 - s, -0.5], [0.0]), analytic=1 / vmax + vmax,
                     analytic_note="tf = x0/vmax + vmax, x0 = 1, vmax = 0.5",
                     junction=[(0, lambda x: [x[1] + vmax])],
                     statement="min tf, x'=v, v'=u, |u|<=1, |v|<=0.5, (1,0) -> (0,0)"))
    # minimum fuel: u = up - um, |u| = up + um at the optimum
    P.append(Problem("double_integrator_min_fuel", 2, 2, lambda x, u, t: v(x[1], u[0] - u[1]),
                     [1, 0], [0, 0], 3.0, L=lambda x, u, t: u[0] + u[1], ubounds=[(0, 1), (0, 1)],
                     phases=[("u = -1", lambda x, u, t: [u[0], u[1] - 1], 0.13),
                             ("u = 0", lambda x, u, t: [u[0], u[1]], 0.74),
                             ("u = +1", lambda x, u, t: [u[0] - 1, u[1]], 0.13)],
                     guess=lambda s: ([1 - s, -0.4], [0.0, 0.0]), analytic=3 - math.sqrt(5),
                     analytic_note="J = tf - sqrt(tf^2 - 4 x0) = 3 - sqrt(5)",
                     statement="min int_0^3 |u|, x'=v, v'=u, |u|<=1, (1,0) -> (0,0)"))
    # brachistochrone, y down
    g = 9.81
    br_f = lambda x, u, t: v(x[2] * ca.cos(u[0]), x[2] * ca.sin(u[0]), g * ca.sin(u[0]))
    br_guess = lambda s: ([s, 0.6 * s, 2.0], [0.5])
    from scipy.optimize import brentq
    phf = brentq(lambda q: (q - math.sin(q)) / (1 - math.cos(q)) - 1 / 0.6, 1e-6, 2 * math.pi - 1e-6)
    R = 0.6 / (1 - math.cos(phf))
    P.append(Problem("brachistochrone", 3, 1, br_f, [0, 0, 0], [1, 0.6, None], (1.0, 0.01, 10.0),
                     phi=lambda xf, tf: tf, ubounds=[(-math.pi / 2, math.pi / 2)], guess=br_guess,
                     analytic=phf * math.sqrt(R / g),
                     analytic_note=f"cycloid: tf = phi_f sqrt(R/g), phi_f = {phf:.12g}, R = {R:.12g}",
                     statement="min tf, x'=v cos th, y'=v sin th, v'=g sin th, g=9.81, (0,0,0) -> (1,0.6,free), |th|<=pi/2"))
    c0 = 0.2
    P.append(Problem("brachistochrone_constrained", 3, 1, br_f, [0, 0, 0], [1, 0.6, None], (1.0, 0.01, 10.0),
                     phi=lambda xf, tf: tf, ubounds=[(-math.pi / 2, math.pi / 2)],
                     path=[lambda x, u, t: x[1] - x[0] / 2 - c0],
                     # one phase: the three-phase form (free, on y = x/2 + c0 with
                     # tan(theta) = 1/2, free) converged to a worse local point (0.5754);
                     # uniform meshes, so the error estimate is the spread of the last two
                     guess=br_guess, n0=50, n_max=800,
                     statement="brachistochrone with y <= x/2 + 0.2"))
    P.append(Problem("zermelo", 2, 1, lambda x, u, t: v(ca.cos(u[0]) - x[1], ca.sin(u[0])),
                     [3.66, -1.86], [0, 0], (5.0, 0.1, 20.0), phi=lambda xf, tf: tf,
                     guess=lambda s: ([3.66 * (1 - s), -1.86 * (1 - s)], [2.0]),
                     statement="min tf, x'=cos th - y, y'=sin th, (3.66,-1.86) -> (0,0)"))
    ray_f = lambda x, u, t: v(x[1], -x[0] + x[1] * (1.4 - 0.14 * x[1] ** 2) + 4 * u[0])
    ray_L = lambda x, u, t: u[0] ** 2 + x[0] ** 2
    ray_guess = lambda s: ([-5 * (1 - s), -5 * (1 - s)], [0.0])
    P.append(Problem("rayleigh_bounded", 2, 1, ray_f, [-5, -5], [None, None], 4.5, L=ray_L,
                     ubounds=[(-1, 1)], guess=ray_guess, statement="Rayleigh, |u| <= 1",
                     phases=[("u = +1", lambda x, u, t: [u[0] - 1], 1.04), ("free", None, 0.7),
                             ("u = -1", lambda x, u, t: [u[0] + 1], 1.1), ("free", None, 1.66)]))
    P.append(Problem("rayleigh_mixed", 2, 1, ray_f, [-5, -5], [None, None], 4.5, L=ray_L,
                     path=[lambda x, u, t: u[0] + x[0] / 6], guess=ray_guess,
                     statement="Rayleigh, u + x1/6 <= 0",
                     phases=[("u = -x1/6", lambda x, u, t: [u[0] + x[0] / 6], 1.27), ("free", None, 1.7),
                             ("u = -x1/6", lambda x, u, t: [u[0] + x[0] / 6], 1.32), ("free", None, 0.21)]))
    # Goddard (COPS)
    Dc, hc, ce, Tmax = 310.0, 500.0, 0.5, 3.5
    go_f = lambda x, u, t: v(x[1], (u[0] - Dc * x[1] ** 2 * ca.exp(-hc * (x[0] - 1))) / x[2] - 1 / x[0] ** 2,
                             -u[0] / ce)
    P.append(Problem("goddard", 3, 1, go_f, [1, 0, 1], [None, None, 0.6], (0.2, 0.01, 1.0),
                     phi=lambda xf, tf: -xf[0], ubounds=[(0, Tmax)],
                     guess=lambda s: ([1 + 0.01 * s, 0.1 * s * (1 - s), 1 - 0.4 * s], [Tmax / 2]),
                     phases=[("T = Tmax", lambda x, u, t: [u[0] - Tmax], 0.0208), ("singular", None, 0.054),
                             ("T = 0", lambda x, u, t: [u[0]], 0.124)],
                     statement="Goddard rocket (COPS), max h(tf)"))
    L = math.pi / (2 * math.sqrt(2))
    P.append(Problem("isoperimetric_dido", 1, 1, lambda x, u, t: v(u[0]), [0], [0], 1.0,
                     L=lambda x, u, t: -x[0], integrals=[(lambda x, u, t: ca.sqrt(1 + u[0] ** 2), L)],
                     guess=lambda s: ([0.5 * s * (1 - s)], [0.5 - s]),
                     analytic=-(math.pi / 8 - 0.25), analytic_note="J = -(pi/8 - 1/4), circular arc, alpha = pi/4",
                     statement="max int_0^1 y, y'=u, y(0)=y(1)=0, int sqrt(1+u^2) = pi/(2 sqrt 2)"))
    Tth, mdot = 0.1405, 0.0749
    orb_f = lambda x, u, t: v(x[1], x[2] ** 2 / x[0] - 1 / x[0] ** 2 + Tth * ca.sin(u[0]) / (1 - mdot * t),
                              -x[1] * x[2] / x[0] + Tth * ca.cos(u[0]) / (1 - mdot * t))
    P.append(Problem("orbit_raising", 3, 1, orb_f, [1, 0, 1], [None, 0, None], 3.32,
                     phi=lambda xf, tf: -xf[0], bc=[lambda x0, xf, tf: xf[2] - ca.sqrt(1 / xf[0])],
                     guess=lambda s: ([1 + 0.5 * s, 0.1, 1 - 0.2 * s], [0.5 if s < 0.5 else 2.5]),
                     statement="Bryson-Ho orbit raising, max r(3.32)"))
    ol_f = lambda x, u, t: v(x[1], -9.8 * ca.sin(x[0]) - 3 * x[1] + 0.5 * u[0])
    P.append(Problem("one_link_min_time", 2, 1, ol_f, [0, 0], [0.4, 0], (1.0, 0.05, 10.0),
                     phi=lambda xf, tf: tf, ubounds=[(-10, 10)],
                     phases=[("u = +10", lambda x, u, t: [u[0] - 10], 0.54), ("u = -10", lambda x, u, t: [u[0] + 10], 0.08)],
                     guess=lambda s: ([0.4 * s, 0.5], [0.0]),
                     statement="one-link, min tf, |u|<=10, (0,0) -> (0.4,0)"))
    # moon landing (Meditch): free fall, then full thrust; the analytic value is
    # bench/reference/moon_landing.py, cross-checked here
    ml_f = lambda x, u, t: v(x[1], -1.0 + u[0] / x[2], -0.5 * u[0])
    P.append(Problem("moon_landing", 3, 1, ml_f, [10, -2, 1], [0, 0, None], (4.0, 0.1, 20.0),
                     L=lambda x, u, t: u[0], ubounds=[(0, 3)],
                     phases=[("u = 0", lambda x, u, t: [u[0]], 0.8), ("u = umax", lambda x, u, t: [u[0] - 3], 0.2)],
                     guess=lambda s: ([10 * (1 - s), -2 * (1 - s), 1 - 0.6 * s], [1.0]),
                     analytic=1.843186282376407, analytic_note="bang-bang, 2 x 2 root: bench/reference/moon_landing.py",
                     statement="min int u, h'=v, v'=-1+u/m, m'=-u/2, 0<=u<=3, (10,-2,1) -> (0,0,free), tf free"))
    # cart-pole swing-up, minimum effort (a smooth problem: one phase)
    mc, mp, lp, g = 1.0, 0.3, 0.5, 9.81

    def cp_f(x, u, t):
        s, c = ca.sin(x[1]), ca.cos(x[1])
        return v(x[2], x[3],
                 (lp * mp * s * x[3] ** 2 + u[0] + mp * g * c * s) / (mc + mp * (1 - c ** 2)),
                 -(lp * mp * c * s * x[3] ** 2 + u[0] * c + (mc + mp) * g * s) / (lp * mc + lp * mp * (1 - c ** 2)))
    P.append(Problem("cartpole_swing_up", 4, 1, cp_f, [0, 0, 0, 0], [0, math.pi, 0, 0], 2.0,
                     L=lambda x, u, t: u[0] ** 2, ubounds=[(-20, 20)],
                     guess=lambda s: ([0.0, math.pi * s, 0.0, math.pi / 2], [0.0]),
                     statement="cart-pole swing-up, min int_0^2 u^2, |u| <= 20, (0,0,0,0) -> (0,pi,0,0)"))
    return P


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("problems", nargs="*")
    ap.add_argument("--structure", action="store_true", help="one-phase solve, print the arcs")
    ap.add_argument("--out", default=OUT)
    a = ap.parse_args()
    P = [p for p in problems() if not a.problems or p.name in a.problems]
    if a.structure:
        for p in P:
            structure(p)
        return
    try:
        data = json.load(open(a.out))
    except (OSError, ValueError):
        data = {}
    ipopt = ca.Opti()
    data["_meta"] = {
        "script": "bench/reference/zoo_reference.py",
        "command": "bench/.venv/bin/python bench/reference/zoo_reference.py " + " ".join(sys.argv[1:]),
        "transcription": "Hermite-Simpson (separated), arcs as phases with free durations, Simpson cost",
        "ipopt_options": IPOPT_OPTIONS,
        "rel_tol": REL_TOL,
        "casadi": ca.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "date": datetime.date.today().isoformat(),
    }
    for p in P:
        r = reference(p)
        if p.analytic is not None and abs(r["direct_minus_analytic"]) > 10 * r["error_estimate"] + 1e-9:
            print(f"  WARNING {p.name}: direct {r['value']!r} vs analytic {p.analytic!r}")
        data[p.name] = r
        print(f"{p.name}: {r['value']:.12g} +- {r['error_estimate']:.1e}", flush=True)
        with open(a.out, "w") as fh:
            json.dump(data, fh, indent=1)
            fh.write("\n")


if __name__ == "__main__":
    main()
