#!/usr/bin/env python3
"""Benchmark (issue 5): the whole one-link solve from a zero guess, in one script run.

- pontryagin: `pontryagin solve examples/one_link.toml --quiet --json` (release binary),
  automatic homotopy steps; time = the solver's own wall time (summary.json wall_time_s:
  all continuation steps, mapping back; no file writing), and the whole command as well
  (process start, reading the file, writing the CSVs and plots).
- scipy: the paper's method in solve_bvp (bench/paper_one_link_scipy.py), its fixed
  schedule c = 0, 0.0415, ..., 1 from the 15-node zero guess, tol = bc_tol = 1e-6.
- CasADi + IPOPT direct collocation (bench/casadi_one_link.py) on the coarsest uniform
  mesh reaching 1e-5 cost accuracy (N = 150).
Each is timed best of --repeats. Cost errors are against the FDA optimum
(bench/reference/direct_reference.json "one_link_fda"); the problem is the same for all
three (x2 <= 0.4 by the FDA with dt = 0.001, |u| <= 10).

Usage: bench/.venv/bin/python bench/solve_one_link.py [--repeats 5]
(build first: cargo build --release; bench/solve_one_link.sh does both.)
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "reference"))

import paper_one_link_scipy as paper  # noqa: E402
import casadi_one_link as cas  # noqa: E402
import direct_reference as dr  # noqa: E402


def binary():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "pontryagin")


def run_pontryagin(repeats):
    exe = binary()
    best_solve, best_cmd, summary = float("inf"), float("inf"), None
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeats):
            t0 = time.perf_counter()
            p = subprocess.run([exe, "solve", os.path.join(ROOT, "examples", "one_link.toml"),
                                "--quiet", "--json", "--out", out], capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if p.returncode != 0:
                raise SystemExit("pontryagin failed: " + p.stderr)
            summary = json.loads(p.stdout)
            best_solve = min(best_solve, summary["wall_time_s"])
            best_cmd = min(best_cmd, wall)
    return best_solve, best_cmd, summary


def run_scipy(repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        steps, sol = paper.run_schedule(False)
        best = min(best, time.perf_counter() - t0)
    ok = all(s["success"] for s in steps) and len(steps) == len(paper.SCHEDULE)
    if not ok:
        raise SystemExit("scipy port did not converge")
    return best, int(sol.x.size), paper.evaluate(sol)["cost"]


def run_casadi(repeats):
    prob = dr.PROBLEMS["one_link_fda"]
    n = cas.DEFAULT_N["one_link_fda"]
    best = float("inf")
    for _ in range(repeats):
        r, wall, _cpu = cas.solve(prob, n)
        best = min(best, wall)
    return best, n, r["J"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with open(os.path.join(HERE, "reference", "direct_reference.json")) as fh:
        ref = json.load(fh)["one_link_fda"]["best_cost"]
    solve_t, cmd_t, s = run_pontryagin(args.repeats)
    scipy_t, scipy_nodes, scipy_cost = run_scipy(args.repeats)
    cas_t, cas_n, cas_cost = run_casadi(args.repeats)
    rows = [
        ("pontryagin solve (auto steps, %d steps)" % s["homotopy_steps"], solve_t, "%d nodes" % s["mesh_nodes"], s["cost"]),
        ("  same, whole command incl. files/plots", cmd_t, "", s["cost"]),
        ("scipy solve_bvp, paper schedule (7 steps)", scipy_t, "%d nodes" % scipy_nodes, scipy_cost),
        ("CasADi + IPOPT direct, N = %d" % cas_n, cas_t, "%d intervals" % cas_n, cas_cost),
    ]
    print("one-link from a zero guess (FDA dt = 0.001), best of %d, load %.1f" % (args.repeats, os.getloadavg()[0]))
    print("| %-42s | %10s | %13s | %10s | %16s |" % ("method", "time [ms]", "mesh", "cost error", "time / pontryagin"))
    print("|%s|%s|%s|%s|%s|" % ("-" * 44, "-" * 12, "-" * 15, "-" * 12, "-" * 18))
    for name, t, mesh, cost in rows:
        print("| %-42s | %10.1f | %13s | %10.1e | %16.1f |" % (name, 1e3 * t, mesh, cost - ref, t / solve_t))


if __name__ == "__main__":
    main()
