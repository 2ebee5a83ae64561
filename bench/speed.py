#!/usr/bin/env python3
"""Issue 18: solve times of pontryagin against the direct method, in one process.

pontryagin runs in-process through its Python package (`pontryagin.solve(file)`: the
file's own schedule from the zero guess, default settings, BVP tol 1e-6); time = the
solve's wall time, best of --repeats. The peer is CasADi + IPOPT direct collocation
(Hermite-Simpson, uniform mesh, the transcription and IPOPT options of
bench/reference/direct_reference.py) on the same problem from its naive guess, timed two
ways: Opti build + IPOPT solve, and the IPOPT solve alone. Two direct meshes: N = 150
(the benchmark mesh of bench/solve_one_link.py), and the coarsest N of MESHES whose cost
error is at most pontryagin's ("equal accuracy").

Cost errors are against bench/reference/direct_reference.json (refined direct meshes of
the same FDA problem). The two-link files have no direct peer here; their tf is compared
with the direct value at N = 800 of docs/robots.md.

Usage: bench/.venv/bin/python bench/speed.py [--repeats 3] [--constrained]
(the venv of bench/setup.sh with the package installed: bench/.venv/bin/pip install ./python)
"""

import argparse
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(HERE, "reference"))

import direct_reference as dr  # noqa: E402
import pontryagin  # noqa: E402

# (file, direct_reference.json problem) for the problems with a direct peer.
WITH_PEER = [("one_link.toml", "one_link_fda"), ("van_der_pol.toml", "van_der_pol_fda")]
# (file, direct tf at N = 800, docs/robots.md "Indirect solutions").
TWO_LINK = [("two_link_tocp.toml", 1.254467869), ("two_link_tocp_b.toml", 1.081870528)]
TWO_LINK_CONSTRAINED = [("two_link_tocp_constrained.toml", 1.327283086),
                        ("two_link_tocp_b_constrained.toml", 1.095211635)]
# Direct meshes tried for the equal-accuracy column, coarse to fine.
MESHES = [50, 100, 150, 200, 300, 400, 600, 800, 1200, 1600]
BENCH_N = 150


def best_solve(path, repeats):
    """pontryagin's best wall time over `repeats` solves, and the last solution."""
    best, sol = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = pontryagin.solve(path)
        best = min(best, time.perf_counter() - t0)
        if not sol.success:
            raise SystemExit("%s: %s" % (path, sol.message))
    return best, sol


def direct(prob, n, repeats):
    """(best build + solve, best IPOPT solve alone, cost) of CasADi + IPOPT at N = n."""
    total, alone, cost = math.inf, math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = dr.build_and_solve(prob, dr.Mesh(prob["T"], [n]), dr.naive_guess(prob))
        total = min(total, time.perf_counter() - t0)
        alone = min(alone, r["wall"])
        cost = r["J"]
    return total, alone, cost


def equal_accuracy_mesh(prob, ref, err):
    """The coarsest N of MESHES whose direct cost error is at most `err`, or None."""
    for n in MESHES:
        r = dr.build_and_solve(prob, dr.Mesh(prob["T"], [n]), dr.naive_guess(prob))
        if abs(r["J"] - ref) <= err:
            return n
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--constrained", action="store_true",
                    help="also the constrained two-link files (about a minute each)")
    args = ap.parse_args()
    with open(os.path.join(HERE, "reference", "direct_reference.json")) as fh:
        refs = json.load(fh)
    print("best of %d, load %.1f at the start" % (args.repeats, os.getloadavg()[0]))
    print("| problem | pontryagin [ms] | nodes | cost error | direct N = %d: build+solve / IPOPT [ms] "
          "| ratio | direct at equal accuracy: N, build+solve / IPOPT [ms] | ratio |" % BENCH_N)
    print("|---|---|---|---|---|---|---|---|")
    for file, name in WITH_PEER:
        prob, ref = dr.PROBLEMS[name], refs[name]["best_cost"]
        t, sol = best_solve(os.path.join(ROOT, "examples", file), args.repeats)
        err = abs(sol.cost - ref)
        total, alone, _ = direct(prob, BENCH_N, args.repeats)
        n_eq = equal_accuracy_mesh(prob, ref, err)
        if n_eq is None:
            eq, eq_ratio = "none up to N = %d" % MESHES[-1], ""
        else:
            eq_total, eq_alone, _ = direct(prob, n_eq, args.repeats)
            eq = "%d, %.0f / %.0f" % (n_eq, 1e3 * eq_total, 1e3 * eq_alone)
            eq_ratio = "%.1fx / %.1fx" % (eq_total / t, eq_alone / t)
        print("| %s | %.1f | %d | %.1e | %.0f / %.0f | %.1fx / %.1fx | %s | %s |" % (
            file, 1e3 * t, len(sol.t), err, 1e3 * total, 1e3 * alone, total / t, alone / t, eq, eq_ratio))
    files = TWO_LINK + (TWO_LINK_CONSTRAINED if args.constrained else [])
    print()
    print("| file | pontryagin [ms] | nodes | tf | tf - direct (N = 800) |")
    print("|---|---|---|---|---|")
    for file, tf_direct in files:
        repeats = args.repeats if (file, tf_direct) in TWO_LINK else 1
        t, sol = best_solve(os.path.join(ROOT, "examples", file), repeats)
        print("| %s | %.1f | %d | %.10f | %.1e |" % (file, 1e3 * t, len(sol.t), sol.final_time,
                                                      sol.final_time - tf_direct))


if __name__ == "__main__":
    main()
