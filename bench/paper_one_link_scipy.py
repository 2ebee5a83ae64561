#!/usr/bin/env python3
"""The paper's one-link FDA method ported to scipy.integrate.solve_bvp (benchmark peer, issue 5).

Problem (paper sec. 4, eqs 30-32): x1' = x2, x2' = -9.8 sin x1 - 3 x2 + 0.5 u,
J = 0.5 int_0^2 (x1 - 0.4)^2 + (u - 7.63)^2 dt, |u| <= 10, x2 <= 0.4 handled by the FDA
(eq 36-37) with dt = 0.001, x(0) = (0, 0), x(2) = (0.4, 0).

Indirect method with the paper's equations, not its appendix code (which differs from them
and does not converge as printed; DESIGN.md sec. 4):
  u   = 7.63 - 0.5 p2 saturated into [-10, min(10, u_fda)],
        u_fda = 2 ((0.4 - x2)/dt + 9.8 sin x1 + 3 x2)                        (eqs 37, 39)
        (when u_fda < -10 the FDA bound wins, as in the paper's code);
  mu3 = 7.63 - 0.5 p2 - u_fda where the FDA bound is the active one, else 0   (eq 41);
  p1' = 0.4 - x1 + 9.8 p2 cos x1 + 19.6 c mu3 cos x1                          (eq 40, corrected)
  p2' = 3 p2 - p1 + 2 c mu3 (3 - 1/dt)                                         (eq 40)
Eq 40 as printed lacks the +0.4 in p1' (d/dx1 of 0.5 (x1 - 0.4)^2 is x1 - 0.4; the penalty
variant eq 35 and the appendix code have it): `--as-printed` runs the equations literally.
Continuation: the paper's fixed schedule c = 0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1 from a
zero guess on the appendix's initial mesh of 15 nodes, each step warm-started from the last.

solve_bvp's `tol` is a relative tolerance on the collocation residual r = y' - f(t, y) of its
C1 cubic interpolant: on each interval the RMS (Lobatto quadrature) of r / (1 + |f|) must
be below tol; boundary conditions are held to bc_tol (set equal to tol here).

Usage: bench/.venv/bin/python bench/paper_one_link_scipy.py [--repeats 5] [--as-printed]
Writes bench/reference/paper_one_link_scipy.json (the outcome, for the issue-5 table).
"""

import argparse
import datetime
import json
import os
import platform
import time

import numpy as np
import scipy
from scipy.integrate import simpson, solve_bvp

HERE = os.path.dirname(os.path.abspath(__file__))
DT = 0.001           # FDA step (paper eq 36)
U_MAX = 10.0         # |u| <= 10 (eq 32)
V_MAX = 0.4          # x2 <= 0.4 (eq 32)
T_F = 2.0
SCHEDULE = [0.0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1.0]  # the paper's zero path (appendix)
N_INIT = 15          # appendix: bvpinit(linspace(0, tf, 15), ...)
TOL = 1e-6
MAX_NODES = 1_000_000
FINE_GRID = 400_001  # points for the cost quadrature and the constraint check


def control(y):
    """u and mu3 from eqs 37, 39, 41 (vectorized over the columns of y)."""
    x1, x2, p2 = y[0], y[1], y[3]
    u_free = 7.63 - 0.5 * p2
    u_fda = 2.0 * ((V_MAX - x2) / DT + 9.8 * np.sin(x1) + 3.0 * x2)
    upper = np.minimum(U_MAX, u_fda)
    u = np.minimum(np.maximum(u_free, -U_MAX), upper)
    fda_active = (u_free > u_fda) & (u_fda < U_MAX)
    mu3 = np.where(fda_active, u_free - u_fda, 0.0)
    return u, mu3


def rhs(c, as_printed):
    """State and costate equations (eqs 30, 40) at homotopy parameter c."""
    q = 0.0 if as_printed else 0.4

    def f(t, y):
        x1, x2, p1, p2 = y
        u, mu3 = control(y)
        return np.vstack([
            x2,
            -9.8 * np.sin(x1) - 3.0 * x2 + 0.5 * u,
            q - x1 + 9.8 * p2 * np.cos(x1) + 19.6 * c * mu3 * np.cos(x1),
            3.0 * p2 - p1 + 2.0 * c * mu3 * (3.0 - 1.0 / DT),
        ])
    return f


def bc(ya, yb):
    """x(0) = (0, 0), x(2) = (0.4, 0)."""
    return np.array([ya[0], ya[1], yb[0] - 0.4, yb[1]])


def run_schedule(as_printed):
    """The whole continuation from a zero guess; returns per-step records and the last solution."""
    t = np.linspace(0.0, T_F, N_INIT)
    y = np.zeros((4, N_INIT))
    steps, sol = [], None
    for c in SCHEDULE:
        s = solve_bvp(rhs(c, as_printed), bc, t, y, tol=TOL, bc_tol=TOL, max_nodes=MAX_NODES)
        steps.append({"c": c, "status": int(s.status), "success": bool(s.success),
                      "message": s.message, "nodes": int(s.x.size), "niter": int(s.niter),
                      "max_rms_residual": float(np.max(s.rms_residuals))})
        if not s.success:
            return steps, s
        t, y, sol = s.x, s.y, s
    return steps, sol


def evaluate(sol):
    """Cost by Simpson quadrature of the interpolated solution on a fine grid, and the
    constraint violations there."""
    tt = np.linspace(0.0, T_F, FINE_GRID)
    yy = sol.sol(tt)
    u, mu3 = control(yy)
    integrand = 0.5 * ((yy[0] - 0.4) ** 2 + (u - 7.63) ** 2)
    fda = yy[1] + (-9.8 * np.sin(yy[0]) - 3.0 * yy[1] + 0.5 * u) * DT - V_MAX
    return {"cost": float(simpson(integrand, x=tt)),
            "max_x2_minus_0.4": float(np.max(yy[1]) - V_MAX),
            "max_fda_constraint": float(np.max(fda)),
            "max_abs_u_minus_10": float(np.max(np.abs(u)) - U_MAX),
            "fda_active_fraction_of_grid": float(np.mean(mu3 > 0)),
            "min_mu3_where_active": float(np.min(mu3[mu3 > 0])) if np.any(mu3 > 0) else None}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--as-printed", action="store_true", help="eq 40 literally (no +0.4 in p1')")
    ap.add_argument("--no-json", action="store_true")
    args = ap.parse_args()

    times, cpu = [], []
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        steps, sol = run_schedule(args.as_printed)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    ok = all(s["success"] for s in steps) and len(steps) == len(SCHEDULE)
    for s in steps:
        print("c=%-7g status=%d nodes=%6d niter=%d max_rms=%.2e %s" % (
            s["c"], s["status"], s["nodes"], s["niter"], s["max_rms_residual"], s["message"]))
    result = {"converged": ok, "steps": steps, "wall_time_best_s": min(times),
              "wall_time_all_s": times, "cpu_time_best_s": min(cpu),
              "load_average_1min": os.getloadavg()[0]}
    if ok:
        result.update(evaluate(sol))
        result["final_nodes"] = int(sol.x.size)
        print("converged: nodes=%d cost=%.10f max(x2)-0.4=%.3e best wall %.3f s, best cpu %.3f s (of %d)" % (
            sol.x.size, result["cost"], result["max_x2_minus_0.4"], min(times), min(cpu), args.repeats))
    else:
        print("NOT converged at c=%g: %s (best time %.3f s)" % (steps[-1]["c"], steps[-1]["message"], min(times)))
    if args.no_json:
        return
    path = os.path.join(HERE, "reference", "paper_one_link_scipy.json")
    out = {}
    if os.path.exists(path):
        with open(path) as fh:
            out = json.load(fh)
    key = "eq40_as_printed" if args.as_printed else "eq40_corrected"
    result.update({"script": "bench/paper_one_link_scipy.py",
                   "command": "bench/.venv/bin/python bench/paper_one_link_scipy.py"
                              + (" --as-printed" if args.as_printed else "")
                              + " --repeats %d" % args.repeats,
                   "tol": TOL, "bc_tol": TOL, "max_nodes": MAX_NODES, "initial_nodes": N_INIT,
                   "schedule": SCHEDULE, "fda_dt": DT, "jacobian": "solve_bvp finite differences",
                   "cost_quadrature": "Simpson on %d points of sol.sol" % FINE_GRID,
                   "scipy": scipy.__version__, "numpy": np.__version__,
                   "python": platform.python_version(), "date": datetime.date.today().isoformat()})
    out[key] = result
    with open(path, "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
