#!/usr/bin/env python3
"""Reference optimal costs by a direct method (CasADi Opti + IPOPT).

Transcription: Hermite-Simpson collocation in separated form (states and controls at the
mesh nodes and the interval midpoints; Betts, "Practical Methods for Optimal Control Using
Nonlinear Programming", 2nd ed., sec. 4.6.6), cost by Simpson's rule on the same points.
Control bounds, state constraints and FDA mixed constraints are imposed at every node and
every midpoint.

Three mesh families per problem (README.md in this folder explains each number):
  * "uniform": N equal intervals, N doubled. Constraint junctions and control saturation
    kinks fall inside intervals, so the observed order is below 4.
  * "junction" (problems without FDA constraints): the arc structure (control saturated /
    constraint active / free) is read off the finest uniform solution; each arc is one
    phase of the mesh with uniform intervals inside, the junction times are NLP decision
    variables and each constrained phase imposes its constraint as an equality, so every
    kink is a mesh node and Hermite-Simpson keeps its 4th order. N is doubled exactly; the
    best estimate is the Richardson extrapolation of the two finest meshes.
  * "graded": fixed meshes refined geometrically to GRADE_DELTA at the junctions estimated
    from the previous solve, plus a dense FDA boundary layer of width LAYER_WIDTH_IN_DT*dt
    behind the entry of a constrained arc (x - bound ~ exp(-s/dt) there). The only accurate
    family for the FDA problems, where free junction times are ill-posed.

Usage:  bench/.venv/bin/python bench/reference/direct_reference.py [--quick] [problem ...]
        [--junction-ns 200 400 800 1600] [--out FILE]; --merge A.json B.json ... combines runs
Writes: bench/reference/direct_reference.json, bench/reference/one_link*_direct.csv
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

# IPOPT settings: tolerance 1e-12, acceptable-termination heuristic off, and no bound
# relaxation (IPOPT relaxes bounds by 1e-8 relative by default, which would move the
# cost of an active-constraint problem at the 1e-8 level).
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

# FDA step of the paper (eq 36, 43).
FDA_DT = 0.001
# Width of the dense sub-phase behind the entry of an FDA-constrained arc, in units of dt
# (the layer decays like exp(-s/dt), so e^-30 ~ 1e-13 is left at its end).
LAYER_WIDTH_IN_DT = 30.0
# Activity threshold used to read the arc structure from a solution (IPOPT tol is 1e-12).
ACTIVE_TOL = 1e-9
# Arcs shorter than this are chattering of the activity flags, not arcs (the problems'
# true arcs are all longer than 0.03).
MIN_ARC = 1e-3
# Smallest error claimed: the IPOPT tolerance (the cost is an NLP optimum to ~tol).
ERROR_FLOOR = 1e-12
# FDA layer spacing = base spacing / LAYER_REFINE.
LAYER_REFINE = 20
# Graded meshes: smallest interval at an estimated junction, and growth ratio away from it.
GRADE_DELTA = 1e-8
GRADE_RATIO = 1.25


def one_link_f(x, u):
    """Eq 30 with m = 2, l = 1, v = 6: x1' = x2, x2' = -9.8 sin x1 - 3 x2 + 0.5 u."""
    return ca.vertcat(x[1], -9.8 * ca.sin(x[0]) - 3.0 * x[1] + 0.5 * u[0])


def one_link_l(x, u):
    """Eq 31 integrand: 0.5 ((x1 - 0.4)^2 + (u - 7.63)^2)."""
    return 0.5 * ((x[0] - 0.4) ** 2 + (u[0] - 7.63) ** 2)


def vdp_f(x, u):
    """Eq 42: x1' = (1 - x2^2) x1 - x2 + u, x2' = x1."""
    return ca.vertcat((1.0 - x[1] ** 2) * x[0] - x[1] + u[0], x[0])


def vdp_l(x, u):
    """Eq 42 integrand: x1^2 + x2^2 + u^2."""
    return x[0] ** 2 + x[1] ** 2 + u[0] ** 2


def one_link_state(x, u):
    """x2 <= 0.4 as g <= 0 (eq 32)."""
    return x[1] - 0.4


def one_link_fda(x, u):
    """Eq 36: x2 + (-9.8 sin x1 - 3 x2 + 0.5 u) dt <= 0.4, as h <= 0."""
    return x[1] + one_link_f(x, u)[1] * FDA_DT - 0.4


def vdp_state(x, u):
    """x1 >= -0.4 as g = -0.4 - x1 <= 0 (eq 42)."""
    return -0.4 - x[0]


def vdp_fda(x, u):
    """Eq 43: x1 + ((1 - x2^2) x1 - x2 + u) dt >= -0.4, as h = -0.4 - (...) <= 0."""
    return -0.4 - (x[0] + vdp_f(x, u)[0] * FDA_DT)


ONE_LINK = dict(nx=2, nu=1, T=2.0, f=one_link_f, L=one_link_l, x0=[0.0, 0.0],
                xf=[0.4, 0.0], ulo=-10.0, uhi=10.0)
VDP = dict(nx=2, nu=1, T=5.0, f=vdp_f, L=vdp_l, x0=[0.0, 1.0], xf=[None, None],
           ulo=-0.3, uhi=1.0)

PROBLEMS = {
    "one_link_unconstrained": dict(ONE_LINK, path=[], statement=(
        "x1'=x2, x2'=-9.8 sin x1-3x2+0.5u, J=0.5 int_0^2 (x1-0.4)^2+(u-7.63)^2 dt, "
        "|u|<=10, x(0)=(0,0), x(2)=(0.4,0)")),
    "one_link": dict(ONE_LINK, path=[("state", one_link_state)], statement=(
        "one_link_unconstrained plus the state constraint x2 <= 0.4")),
    "one_link_fda": dict(ONE_LINK, path=[("mixed", one_link_fda)], statement=(
        "one_link_unconstrained plus the FDA mixed constraint "
        "x2 + (-9.8 sin x1 - 3 x2 + 0.5 u)*0.001 <= 0.4")),
    "van_der_pol_unconstrained": dict(VDP, path=[], statement=(
        "x1'=(1-x2^2)x1-x2+u, x2'=x1, J=int_0^5 x1^2+x2^2+u^2 dt, -0.3<=u<=1, "
        "x(0)=(0,1), x(5) free")),
    "van_der_pol": dict(VDP, path=[("state", vdp_state)], statement=(
        "van_der_pol_unconstrained plus the state constraint x1 >= -0.4")),
    "van_der_pol_fda": dict(VDP, path=[("mixed", vdp_fda)], statement=(
        "van_der_pol_unconstrained plus the FDA mixed constraint "
        "x1 + ((1-x2^2)x1-x2+u)*0.001 >= -0.4")),
}


def casadi_functions(prob):
    """Symbolic f, L and path constraints as CasADi Functions of (x, u)."""
    x = ca.SX.sym("x", prob["nx"])
    u = ca.SX.sym("u", prob["nu"])
    f = ca.Function("f", [x, u], [prob["f"](x, u)])
    L = ca.Function("L", [x, u], [prob["L"](x, u)])
    gs = [ca.Function("g%d" % i, [x, u], [fn(x, u)]) for i, (_, fn) in enumerate(prob["path"])]
    return f, L, gs


def state_constraint_derivative(prob, k):
    """d/dt g_k(x) = g_x f(x, u): on a boundary arc of a first-order state constraint this
    index-1 form (plus g = 0 at the arc entry) replaces g = 0 at every point, which in
    Hermite-Simpson leaves a spurious oscillating control mode (an index-2 DAE)."""
    x = ca.SX.sym("x", prob["nx"])
    u = ca.SX.sym("u", prob["nu"])
    g = prob["path"][k][1](x, u)
    return ca.Function("gdot%d" % k, [x, u], [ca.mtimes(ca.jacobian(g, x), prob["f"](x, u))])


class Mesh:
    """Phases [tau_j, tau_j+1] with n_j uniform intervals each.

    breaks: list of interior breakpoints, each ("free", t_guess) -- a decision variable --
    or ("offset", k, delta) -- the k-th breakpoint (0 = t0) plus a fixed delta.
    """

    def __init__(self, T, counts, breaks=(), labels=None):
        assert len(counts) == len(breaks) + 1
        self.T = T
        self.counts = list(counts)
        self.breaks = list(breaks)
        # per phase: "free", "uhi", "ulo" or "g<k>"; a labelled phase enforces its
        # constraint as an equality at all its points, which pins the junction times.
        self.labels = list(labels) if labels is not None else ["free"] * len(counts)

    @property
    def n(self):
        return sum(self.counts)

    def guess_breaks(self):
        vals = [0.0]
        for b in self.breaks:
            vals.append(b[1] if b[0] == "free" else vals[b[1]] + b[2])
        return vals + [self.T]

    def describe(self):
        return {"intervals_per_phase": self.counts, "phase_labels": self.labels,
                "breaks": [list(b) for b in self.breaks]}


class FixedMesh:
    """An explicit node vector (no free junctions)."""

    def __init__(self, nodes, info=None):
        self.nodes = np.asarray(nodes, dtype=float)
        self.T = float(self.nodes[-1])
        self.labels, self.counts, self.breaks = ["free"], [len(self.nodes) - 1], []
        self.info = info or {}

    @property
    def n(self):
        return len(self.nodes) - 1

    def describe(self):
        return dict(self.info, nodes=self.n)


def graded_nodes(T, h0, junctions, layers, h_layer):
    """Nodes with spacing min(h0, GRADE_DELTA + (GRADE_RATIO - 1)|t - t_j|) around every
    estimated junction t_j (a kink of u then lies in an interval of size ~GRADE_DELTA), and
    spacing h_layer on each FDA layer [t_e, t_e + LAYER_WIDTH_IN_DT*dt]."""
    def spacing(t):
        s = h0
        for tj in junctions:
            s = min(s, GRADE_DELTA + (GRADE_RATIO - 1.0) * abs(t - tj))
        for te in layers:
            if te - h_layer <= t <= te + LAYER_WIDTH_IN_DT * FDA_DT:
                s = min(s, h_layer)
        return s
    nodes = [0.0]
    while nodes[-1] < T:
        t = nodes[-1]
        s = spacing(t)
        s = min(s, spacing(t + s))  # do not step over a finer zone
        nodes.append(min(T, t + s))
    if T - nodes[-2] < 0.25 * (nodes[-2] - nodes[-3]):
        nodes.pop(-2)
    return np.array(nodes)


def build_and_solve(prob, mesh, guess):
    """Hermite-Simpson NLP on `mesh`; guess(t) -> (x[nx, len t], u[nu, len t]) warm start."""
    f, L, gs = casadi_functions(prob)
    nx, nu, N = prob["nx"], prob["nu"], mesh.n
    opti = ca.Opti()
    X = opti.variable(nx, N + 1)
    Xm = opti.variable(nx, N)
    U = opti.variable(nu, N + 1)
    Um = opti.variable(nu, N)

    # breakpoints: t0, interior (free or offset), tf
    tau = [ca.MX(0.0)]
    free_vars = []
    for b in mesh.breaks:
        if b[0] == "free":
            v = opti.variable()
            free_vars.append((v, b[1]))
            tau.append(v)
        else:
            tau.append(tau[b[1]] + b[2])
    tau.append(ca.MX(mesh.T))
    for j in range(len(tau) - 1):
        if not (tau[j + 1] - tau[j]).is_constant():
            opti.subject_to(tau[j + 1] - tau[j] >= 1e-5)
    if isinstance(mesh, FixedMesh):
        h = ca.MX(ca.DM(np.diff(mesh.nodes)).T)
    else:
        h = ca.horzcat(*[ca.repmat((tau[j + 1] - tau[j]) / c, 1, c)
                         for j, c in enumerate(mesh.counts)])  # 1 x N

    fN, fM = f.map(N + 1), f.map(N)
    F, Fm = fN(X, U), fM(Xm, Um)
    hx = ca.repmat(h, nx, 1)
    opti.subject_to(Xm == 0.5 * (X[:, :-1] + X[:, 1:]) + hx / 8 * (F[:, :-1] - F[:, 1:]))
    opti.subject_to(X[:, 1:] - X[:, :-1] == hx / 6 * (F[:, :-1] + 4 * Fm + F[:, 1:]))
    Ln, Lm = L.map(N + 1)(X, U), L.map(N)(Xm, Um)
    J = ca.sum2(h / 6 * (Ln[:-1] + 4 * Lm + Ln[1:]))
    opti.minimize(J)
    # inequalities everywhere except where a labelled phase replaces them by an equality
    # (keeping both makes the constraint gradients dependent and stalls IPOPT)
    def free_points(skip):
        node_ok, mid_ok = np.ones(N + 1, bool), np.ones(N, bool)
        k0 = 0
        for label, c in zip(mesh.labels, mesh.counts):
            if label in skip:
                node_ok[k0:k0 + c + 1] = False
                mid_ok[k0:k0 + c] = False
            k0 += c
        return list(np.nonzero(node_ok)[0]), list(np.nonzero(mid_ok)[0])

    # duals of the inequalities, kept to read the arc structure (dual > slack = active)
    duals = []  # (kind, k, node indices, mid indices, node constraint, mid constraint)
    ni, mi = free_points(("uhi", "ulo"))
    for kind, sign, bound in (("uhi", 1.0, prob["uhi"]), ("ulo", -1.0, prob["ulo"])):
        cn = cm = None
        if ni:
            cn = sign * (ca.vec(U[:, ni]) - bound) <= 0
            opti.subject_to(cn)
        if mi:
            cm = sign * (ca.vec(Um[:, mi]) - bound) <= 0
            opti.subject_to(cm)
        duals.append((kind, 0, ni, mi, cn, cm))
    for k, g in enumerate(gs):
        ni, mi = free_points(("g%d" % k,))
        cn = cm = None
        if ni:
            cn = ca.vec(g.map(len(ni))(X[:, ni], U[:, ni])) <= 0
            opti.subject_to(cn)
        if mi:
            cm = ca.vec(g.map(len(mi))(Xm[:, mi], Um[:, mi])) <= 0
            opti.subject_to(cm)
        duals.append(("g", k, ni, mi, cn, cm))
    # arc structure: equality of the phase's active constraint at its nodes and midpoints
    k0 = 0
    for label, c in zip(mesh.labels, mesh.counts):
        nodes, mids = slice(k0, k0 + c + 1), slice(k0, k0 + c)
        if label == "uhi":
            opti.subject_to(ca.vec(U[:, nodes]) == prob["uhi"])
            opti.subject_to(ca.vec(Um[:, mids]) == prob["uhi"])
        elif label == "ulo":
            opti.subject_to(ca.vec(U[:, nodes]) == prob["ulo"])
            opti.subject_to(ca.vec(Um[:, mids]) == prob["ulo"])
        elif label.startswith("g"):
            k = int(label[1:])
            g = gs[k]
            if prob["path"][k][0] == "state":
                opti.subject_to(g(X[:, k0], U[:, k0]) == 0)
                g = state_constraint_derivative(prob, k)
            opti.subject_to(ca.vec(g.map(c + 1)(X[:, nodes], U[:, nodes])) == 0)
            opti.subject_to(ca.vec(g.map(c)(Xm[:, mids], Um[:, mids])) == 0)
        k0 += c
    for i in range(nx):
        opti.subject_to(X[i, 0] == prob["x0"][i])
        if prob["xf"][i] is not None:
            opti.subject_to(X[i, -1] == prob["xf"][i])

    # warm start from the guess on the guessed breakpoints
    if isinstance(mesh, FixedMesh):
        tn = mesh.nodes
    else:
        tb = mesh.guess_breaks()
        tn = np.concatenate([np.linspace(tb[j], tb[j + 1], c + 1)[:-1]
                             for j, c in enumerate(mesh.counts)] + [[mesh.T]])
    tm = 0.5 * (tn[:-1] + tn[1:])
    xg, ug = guess(tn)
    xmg, umg = guess(tm)
    opti.set_initial(X, xg)
    opti.set_initial(U, ug)
    opti.set_initial(Xm, xmg)
    opti.set_initial(Um, umg)
    for v, tg in free_vars:
        opti.set_initial(v, tg)

    opti.solver("ipopt", {"print_time": False, "expand": True}, IPOPT_OPTIONS)
    t_start = time.perf_counter()
    try:
        sol = opti.solve()
        ok = True
    except RuntimeError:
        sol = opti.debug
        ok = False
    wall = time.perf_counter() - t_start
    stats = opti.stats()

    val = lambda e: np.atleast_2d(np.array(sol.value(e), dtype=float))
    tauv = [float(sol.value(t)) for t in tau]
    hv = np.array(sol.value(h), dtype=float).ravel()
    tn = np.concatenate([[0.0], np.cumsum(hv)])
    tn[-1] = mesh.T
    Xv, Xmv = val(X).reshape(nx, N + 1), val(Xm).reshape(nx, N)
    Uv, Umv = val(U).reshape(nu, N + 1), val(Um).reshape(nu, N)
    res = dict(free_tau=[float(sol.value(v)) for v, _ in free_vars],
               ok=ok, status=stats["return_status"], iters=int(stats["iter_count"]),
               wall=wall, J=float(sol.value(J)), tau=tauv, t=tn, tm=0.5 * (tn[:-1] + tn[1:]),
               X=Xv, Xm=Xmv, U=Uv, Um=Umv)
    # duals at all nodes / midpoints (zero where the inequality was not imposed)
    for kind, k, ni, mi, cn, cm in duals:
        dn, dm = np.zeros(N + 1), np.zeros(N)
        # (control bounds: one dual per control at each point, vec() is point-major; the
        # largest one marks the point, which for one control is that dual)
        if cn is not None:
            dn[ni] = np.array(sol.value(opti.dual(cn))).ravel().reshape(len(ni), -1).max(axis=1)
        if cm is not None:
            dm[mi] = np.array(sol.value(opti.dual(cm))).ravel().reshape(len(mi), -1).max(axis=1)
        res["dual_%s%d" % (kind, k)] = (dn, dm)
    res["violation"] = violations(prob, res)
    return res


def violations(prob, r):
    """Max violation of bounds and path constraints at all collocation points, of the
    collocation defects, and of the state constraints on the cubic Hermite interpolant
    (10 points per interval)."""
    f, L, gs = casadi_functions(prob)
    Xa = np.hstack([r["X"], r["Xm"]])
    Ua = np.hstack([r["U"], r["Um"]])
    out = {"control_bounds": float(max(0.0, np.max(Ua - prob["uhi"]), np.max(prob["ulo"] - Ua)))}
    for k, ((kind, _), g) in enumerate(zip(prob["path"], gs)):
        gv = np.array(g.map(Xa.shape[1])(Xa, Ua)).ravel()
        key = "%s_constraint_at_collocation_points" % kind  # the worst over constraints
        out[key] = float(max(out.get(key, 0.0), gv.max()))
        if kind == "state":
            xs = hermite_dense(f, r, 10)
            gv = np.array(g.map(xs.shape[1])(xs, np.zeros((prob["nu"], xs.shape[1])))).ravel()
            key = "state_constraint_on_cubic_interpolant"
            out[key] = float(max(out.get(key, 0.0), gv.max()))
    F = np.array(f.map(r["X"].shape[1])(r["X"], r["U"]))
    Fm = np.array(f.map(r["Xm"].shape[1])(r["Xm"], r["Um"]))
    h = np.diff(r["t"])
    d1 = r["Xm"] - (0.5 * (r["X"][:, :-1] + r["X"][:, 1:]) + h / 8 * (F[:, :-1] - F[:, 1:]))
    d2 = r["X"][:, 1:] - r["X"][:, :-1] - h / 6 * (F[:, :-1] + 4 * Fm + F[:, 1:])
    out["collocation_defect"] = float(max(np.abs(d1).max(), np.abs(d2).max()))
    bc = [abs(r["X"][i, 0] - prob["x0"][i]) for i in range(prob["nx"])]
    bc += [abs(r["X"][i, -1] - prob["xf"][i]) for i in range(prob["nx"]) if prob["xf"][i] is not None]
    out["boundary_conditions"] = float(max(bc))
    return out


def hermite_dense(f, r, m):
    """Cubic Hermite interpolant of x from node values and node slopes, m points per interval."""
    F = np.array(f.map(r["X"].shape[1])(r["X"], r["U"]))
    s = np.linspace(0, 1, m, endpoint=False)[1:]
    h = np.diff(r["t"])
    h00, h10, h01, h11 = 2*s**3 - 3*s**2 + 1, s**3 - 2*s**2 + s, -2*s**3 + 3*s**2, s**3 - s**2
    pts = []
    for a, b, c, d in zip(h00, h10, h01, h11):
        pts.append(a * r["X"][:, :-1] + b * h * F[:, :-1] + c * r["X"][:, 1:] + d * h * F[:, 1:])
    return np.hstack(pts)


def interpolator(r):
    """Piecewise-linear guess through all nodes and midpoints of a solution."""
    t = np.concatenate([r["t"], r["tm"]])
    order = np.argsort(t, kind="stable")
    t = t[order]
    Xa = np.hstack([r["X"], r["Xm"]])[:, order]
    Ua = np.hstack([r["U"], r["Um"]])[:, order]

    def guess(tt):
        xs = np.vstack([np.interp(tt, t, row) for row in Xa])
        us = np.vstack([np.interp(tt, t, row) for row in Ua])
        return xs, us
    return guess


def naive_guess(prob):
    """Straight line between the boundary values (free ends: the initial value), u = 0."""
    def guess(tt):
        s = np.asarray(tt) / prob["T"]
        xs = np.vstack([(1 - s) * a + s * (a if b is None else b)
                        for a, b in zip(prob["x0"], prob["xf"])])
        return xs, np.zeros((prob["nu"], len(s)))
    return guess


def arc_structure(prob, r):
    """Labels of the arcs of a solution: 'uhi', 'ulo', 'g<k>' (path constraint k active),
    'free'; returns [(label, t_start, t_end)] from all collocation points."""
    f, L, gs = casadi_functions(prob)
    t = np.concatenate([r["t"], r["tm"]])
    order = np.argsort(t)
    t = t[order]
    Xa = np.hstack([r["X"], r["Xm"]])[:, order]
    Ua = np.hstack([r["U"], r["Um"]])[:, order]
    # a point is on a constraint when its IPOPT dual exceeds its slack (interior-point
    # complementarity s z ~ mu makes this scale-free, unlike a threshold on the slack)
    dual = lambda key: np.concatenate(r[key])[order]
    labels = np.array(["free"] * len(t), dtype=object)
    for k, g in enumerate(gs):
        gv = np.array(g.map(len(t))(Xa, Ua)).ravel()
        labels[np.abs(dual("dual_g%d" % k)) > -gv] = "g%d" % k
    labels[np.abs(dual("dual_uhi0")) > prob["uhi"] - Ua[0]] = "uhi"
    labels[np.abs(dual("dual_ulo0")) > Ua[0] - prob["ulo"]] = "ulo"
    arcs = []
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or labels[i] != labels[start]:
            arcs.append([labels[start], float(t[start]), float(t[i - 1])])
            start = i
    # activity flags chatter at the 1e-9 level next to a tangential junction: merge arcs
    # shorter than MIN_ARC into the previous one, then neighbours with equal labels
    merged = []
    for a in arcs:
        if merged and (a[2] - a[1] < MIN_ARC or a[0] == merged[-1][0]):
            if a[0] == merged[-1][0] or a[2] - a[1] < MIN_ARC:
                merged[-1][2] = a[2]
                continue
        merged.append(a)
    out = []
    for a in merged:
        if out and a[0] == out[-1][0]:
            out[-1][2] = a[2]
        else:
            out.append(a)
    return [tuple(a) for a in out]


def junction_mesh(prob, labels, juncs, n_base, scale, fda_layer):
    """Mesh with one phase per arc (junction times free, guessed at `juncs`), intervals in
    proportion to arc length at n_base total (at least 4 each), all multiplied by `scale`
    so that refinements halve every interval exactly; for FDA problems a dense layer
    sub-phase of width LAYER_WIDTH_IN_DT*dt after each constrained-arc entry, with
    n_base/4 intervals (times scale) in it."""
    T = prob["T"]
    edges = [0.0] + list(juncs) + [T]
    counts, breaks, phase_labels = [], [], []
    for i, label in enumerate(labels):
        length = edges[i + 1] - edges[i]
        n = max(4, int(round(n_base * length / T))) * scale
        if i > 0:
            breaks.append(("free", edges[i]))
        if fda_layer and label.startswith("g") and i > 0:
            counts.append(max(4, n_base // 4) * scale)
            breaks.append(("offset", len(breaks), LAYER_WIDTH_IN_DT * FDA_DT))
            counts.append(n)
            phase_labels += [label, label]
        else:
            counts.append(n)
            phase_labels.append(label)
    return Mesh(T, counts, breaks, phase_labels)


def richardson(ns, js):
    """Observed order from the last three costs on meshes doubling in N, and the
    extrapolated value from the last two; error bound = max(|correction|, |change of the
    extrapolated value from the previous triple|)."""
    if len(js) < 3:
        return None
    d1, d2 = js[-2] - js[-3], js[-1] - js[-2]
    if d2 == 0.0 or d1 == 0.0 or d1 / d2 <= 1.0:
        return None
    ratio = ns[-1] / ns[-2]
    p = math.log(d1 / d2) / math.log(ratio)
    corr = d2 / (ratio ** p - 1.0)
    est = js[-1] + corr
    bound = abs(corr)
    if len(js) >= 4:
        prev = richardson(ns[:-1], js[:-1])
        if prev is not None:
            bound = max(bound, abs(est - prev["estimate"]))
    return {"order": p, "estimate": est, "correction": corr, "bound": bound}


def observed_orders(ns, js):
    out = []
    for i in range(2, len(js)):
        d1, d2 = js[i - 1] - js[i - 2], js[i] - js[i - 1]
        out.append(math.log(abs(d1 / d2)) / math.log(ns[i] / ns[i - 1]) if d2 != 0 else None)
    return out


def run_problem(name, uniform_ns, junction_ns, graded_ns, log):
    prob = PROBLEMS[name]
    fda = any(kind == "mixed" for kind, _ in prob["path"])
    record = {"statement": prob["statement"], "uniform": [], "junction": [], "graded": []}
    guess = naive_guess(prob)
    last = None
    for n in uniform_ns:
        r = build_and_solve(prob, Mesh(prob["T"], [n]), guess)
        log("%-26s uniform  N=%6d J=%.15f it=%4d %6.2fs %s" % (name, n, r["J"], r["iters"], r["wall"], r["status"]))
        record["uniform"].append(entry(n, r, Mesh(prob["T"], [n])))
        if r["ok"]:
            guess, last = interpolator(r), r
    arcs = arc_structure(prob, last)
    record["arcs_from_finest_uniform"] = arcs
    log("  arcs: " + ", ".join("%s[%.6f,%.6f]" % a for a in arcs))
    record["graded"], best_g = run_graded(name, prob, arcs, guess, graded_ns, fda, log)
    if fda:
        return record, best_g
    best_j = last
    labels = [a[0] for a in arcs]
    # junction guess = midway between the last point of one arc and the first of the next
    juncs = [0.5 * (arcs[i][2] + arcs[i + 1][1]) for i in range(len(arcs) - 1)]
    for n in junction_ns:
        mesh = junction_mesh(prob, labels, juncs, junction_ns[0], n // junction_ns[0], fda)
        r = build_and_solve(prob, mesh, guess)
        log("%-26s junction N=%6d J=%.15f it=%4d %6.2fs %s tau=%s" % (
            name, mesh.n, r["J"], r["iters"], r["wall"], r["status"],
            ["%.9f" % x for x in r["tau"][1:-1]]))
        e = entry(mesh.n, r, mesh)
        e["junction_times"] = r["tau"][1:-1]
        record["junction"].append(e)
        if r["ok"]:
            guess, best_j = interpolator(r), r
            juncs = r["free_tau"]
    return record, best_j


def junctions_of(arcs):
    """Junction estimates (midway between the bracketing collocation points) and the entry
    times of path-constraint arcs."""
    juncs = [0.5 * (arcs[i][2] + arcs[i + 1][1]) for i in range(len(arcs) - 1)]
    entries = [juncs[i - 1] for i in range(1, len(arcs)) if arcs[i][0].startswith("g")]
    return juncs, entries


def run_graded(name, prob, arcs, guess, ns, fda, log):
    """Graded fixed meshes: base spacing T/N, refined to GRADE_DELTA at the junctions
    re-estimated from the previous solve (twice at the coarsest level), FDA layers at
    spacing h0/LAYER_REFINE."""
    rows, best = [], None
    plan = [ns[0]] * 3 + list(ns[1:])
    for level, n in enumerate(plan):
        juncs, entries = junctions_of(arcs)
        h0 = prob["T"] / n
        nodes = graded_nodes(prob["T"], h0, juncs, entries if fda else [], h0 / LAYER_REFINE)
        mesh = FixedMesh(nodes, {"base_intervals": n, "junction_estimates": juncs,
                                 "grade_delta": GRADE_DELTA, "grade_ratio": GRADE_RATIO,
                                 "layer_entries": entries if fda else []})
        r = build_and_solve(prob, mesh, guess)
        log("%-26s graded   N0=%5d nodes=%6d J=%.15f it=%4d %6.2fs %s" % (
            name, n, mesh.n, r["J"], r["iters"], r["wall"], r["status"]))
        e = entry(mesh.n, r, mesh)
        e["base_intervals"] = n
        if level >= 2:
            rows.append(e)
        if r["ok"]:
            guess, best = interpolator(r), r
            arcs = arc_structure(prob, r)
            e["arcs"] = arcs
    return rows, best


def entry(n, r, mesh):
    return {"intervals": n, "cost": r["J"], "ipopt_iterations": r["iters"],
            "wall_time_s": round(r["wall"], 4), "ipopt_status": r["status"],
            "max_violation": r["violation"], "mesh": mesh.describe()}


def family_estimate(rows, key):
    """Richardson over the successful rows of one mesh family (None when unclean)."""
    rows = [e for e in rows if e["ipopt_status"] == "Solve_Succeeded"]
    if len(rows) < 3:
        return None
    rich = richardson([e[key] for e in rows], [e["cost"] for e in rows])
    if rich is None or not 3.0 <= rich["order"] <= 5.0:
        return None
    return rich


def summarize(record):
    """Best estimate: Richardson on the junction-aligned family (free junction times) when
    its order is clean, else on the graded family; the error bound includes the spread
    between the two families when both are clean; without a clean order, the finest mesh
    and its change from the previous one."""
    keys = {"uniform": "intervals", "junction": "intervals", "graded": "base_intervals"}
    ests = {}
    for fam, key in keys.items():
        rows = [e for e in record[fam] if e["ipopt_status"] == "Solve_Succeeded"]
        record["observed_order_" + fam] = observed_orders([e[key] for e in rows],
                                                          [e["cost"] for e in rows]) if len(rows) >= 3 else []
        rich = family_estimate(record[fam], key)
        if rich is not None:
            record["richardson_" + fam] = rich
            ests[fam] = rich
    for fam in ("junction", "graded"):
        if fam in ests:
            rich = ests[fam]
            record["best_cost"] = rich["estimate"]
            bound = rich["bound"]
            other = "graded" if fam == "junction" else "junction"
            if other in ests:
                bound = max(bound, abs(rich["estimate"] - ests[other]["estimate"]))
            record["error_estimate"] = max(bound, ERROR_FLOOR)
            record["best_method"] = ("Richardson extrapolation (observed order %.3f) of the two finest "
                                     "%s meshes" % (rich["order"], fam)
                                     + ("; bound includes the spread to the %s family" % other
                                        if other in ests else ""))
            record["best_family"] = fam
            break
    else:
        fam = "graded" if record["graded"] else "uniform"
        rows = [e for e in record[fam] if e["ipopt_status"] == "Solve_Succeeded"]
        record["best_cost"] = rows[-1]["cost"]
        record["error_estimate"] = abs(rows[-1]["cost"] - rows[-2]["cost"])
        record["best_method"] = "finest %s mesh; error = change from the previous mesh" % fam
        record["best_family"] = fam
    allrows = record["junction"] + record["uniform"] + record["graded"]
    record["finest_mesh_intervals"] = max(e["intervals"] for e in allrows)
    last = record[record["best_family"]][-1]
    record["max_constraint_violation_finest"] = last["max_violation"]
    return record


SIBLING = {"one_link_fda": "one_link", "van_der_pol_fda": "van_der_pol"}


def finalize(out):
    """Calibrate the graded family, the only one for the FDA problems: on the sibling
    state-constrained problem, where the junction family is exact in structure, the
    finest graded cost differs from the best estimate by the junction-placement error of
    the graded meshes; the FDA error estimate is at least that spread (times 2), and at
    least the distance of the finest uniform mesh."""
    for name, rec in out.items():
        if name.startswith("_") or "best_cost" not in rec:
            continue
        rec["error_estimate"] = max(rec["error_estimate"], ERROR_FLOOR)
        rec["script"] = "bench/reference/direct_reference.py"
        rec["transcription"] = ("Hermite-Simpson (separated), %s mesh family; versions, "
                                "IPOPT options and date in _meta" % rec["best_family"])
        rec["best_family_finest_intervals"] = rec[rec["best_family"]][-1]["intervals"]
        if rec["graded"]:
            rec["graded_finest_minus_best"] = rec["graded"][-1]["cost"] - rec["best_cost"]
    for fda, sib in SIBLING.items():
        if fda in out and sib in out and "graded_finest_minus_best" in out[sib]:
            cal = 2.0 * abs(out[sib]["graded_finest_minus_best"])
            rec = out[fda]
            rec["graded_calibration_from"] = sib
            rec["graded_calibration"] = cal
            rec["error_estimate_own"] = rec.get("error_estimate_own", rec["error_estimate"])
            # and at least the distance to the finest uniform mesh (an estimate that does
            # not depend on the junction estimates at all)
            uni = [e for e in rec["uniform"] if e["ipopt_status"] == "Solve_Succeeded"]
            spread = abs(uni[-1]["cost"] - rec["best_cost"]) if uni else 0.0
            rec["finest_uniform_minus_best"] = uni[-1]["cost"] - rec["best_cost"] if uni else None
            rec["error_estimate"] = max(rec["error_estimate_own"], cal, spread, ERROR_FLOOR)
    return out


def write_csv(path, r):
    t = np.concatenate([r["t"], r["tm"]])
    order = np.argsort(t)
    Xa = np.hstack([r["X"], r["Xm"]])[:, order]
    Ua = np.hstack([r["U"], r["Um"]])[:, order]
    with open(path, "w") as fh:
        fh.write("t,x1,x2,u\n")
        for i, k in enumerate(order):
            fh.write("%.12f,%.15e,%.15e,%.15e\n" % (t[k], Xa[0, i], Xa[1, i], Ua[0, i]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("problems", nargs="*", default=list(PROBLEMS))
    ap.add_argument("--quick", action="store_true", help="small meshes, for a smoke test")
    ap.add_argument("--out", default=os.path.join(HERE, "direct_reference.json"))
    ap.add_argument("--junction-ns", type=int, nargs="+", help="override the junction meshes")
    ap.add_argument("--merge", nargs="+", help="combine the records of these JSON files "
                    "(runs of disjoint problem sets) into --out, and finalize")
    args = ap.parse_args()
    if args.merge:
        out = {}
        for path in args.merge:
            with open(path) as fh:
                part = json.load(fh)
            meta = part.pop("_meta")
            out.update(part)
            cmds = out.setdefault("_commands", [])
            cmds.append(meta["command"])
        meta["command"] = " ; ".join(cmds)
        meta["ipopt"] = ipopt_version()
        del out["_commands"]
        out = {"_meta": meta, **finalize(out)}
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=1)
        return
    uniform_ns = [100, 200, 400] if args.quick else [250, 500, 1000, 2000, 4000]
    graded_ns = [100, 200, 400] if args.quick else [200, 400, 800, 1600]
    junction_ns = [100, 200, 400, 800] if args.quick else [200, 400, 800, 1600, 3200]
    if args.junction_ns:
        junction_ns = args.junction_ns
    log = lambda s: (print(s), sys.stdout.flush())

    out = {}
    if os.path.exists(args.out):
        with open(args.out) as fh:
            out = json.load(fh)
    out["_meta"] = {
        "script": "bench/reference/direct_reference.py",
        "command": "bench/.venv/bin/python bench/reference/direct_reference.py " + " ".join(sys.argv[1:]),
        "transcription": "Hermite-Simpson collocation, separated form (x, u at nodes and midpoints), "
                         "Simpson cost; all constraints at nodes and midpoints",
        "ipopt_options": IPOPT_OPTIONS,
        "casadi": ca.__version__,
        "ipopt": ipopt_version(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "date": datetime.date.today().isoformat(),
        "fda_dt": FDA_DT,
    }
    for name in args.problems:
        record, best = run_problem(name, uniform_ns, junction_ns, graded_ns, log)
        record = summarize(record)
        log("%s: best %.12f +- %.1e (%s)" % (name, record["best_cost"], record["error_estimate"], record["best_method"]))
        out[name] = record
        if name in ("one_link_unconstrained", "one_link") and not args.quick:
            csv = os.path.join(HERE, name + "_direct.csv")
            write_csv(csv, best)
            record["trajectory_csv"] = "bench/reference/" + os.path.basename(csv)
        with open(args.out, "w") as fh:
            json.dump(finalize(out), fh, indent=1)


def ipopt_version():
    """IPOPT and linear-solver versions from the banner of the bundled plugin."""
    import subprocess
    code = ("import casadi as ca; x = ca.SX.sym('x'); "
            "ca.nlpsol('s', 'ipopt', {'x': x, 'f': x**2}, {'ipopt': {'print_level': 5}})(x0=1)")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=60).stdout
        for line in out.splitlines():
            if "Ipopt version" in line:
                return line.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return "bundled with casadi %s" % ca.__version__


if __name__ == "__main__":
    main()
