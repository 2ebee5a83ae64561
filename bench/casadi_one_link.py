#!/usr/bin/env python3
"""CasADi + IPOPT direct solve of the constrained one-link problem (benchmark column, issue 5).

Hermite-Simpson on a uniform mesh (the transcription of bench/reference/direct_reference.py,
whose build_and_solve this reuses), from a naive guess (straight line, u = 0), IPOPT tol
1e-12. The mesh is the coarsest one whose cost is within 1e-5 of the reference optimum of
bench/reference/direct_reference.json. Uniform-mesh errors are not monotone in N (the
junctions fall at different places inside intervals); measured 2026-12-12, J_N - J*:
  N         50       75       100      125      150      175      200      250
  one_link  1.1e-4   1.1e-5   2.0e-5   4.7e-6   4.0e-6   2.5e-6   1.5e-6   4.1e-7
  ..._fda   1.1e-4   8.5e-6   (n/a)    (n/a)    2.6e-6  -2.2e-6   3.6e-7  -1.3e-6
so N = 150 is the coarsest round mesh with every finer tested mesh inside 1e-5 (`--scan`
finds the first N within 1e-5, which can be a lucky one).
Timing: the whole Opti build + IPOPT solve, best of --repeats.

Usage: bench/.venv/bin/python bench/casadi_one_link.py [--problem one_link|one_link_fda] [--n N] [--scan]
"""

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "reference"))
import direct_reference as dr  # noqa: E402

ACCURACY = 1e-5
# Coarsest uniform N (from the scan below, run 2026-12-12) with |J_N - J*| <= 1e-5.
DEFAULT_N = {"one_link": 150, "one_link_fda": 150}


def solve(prob, n):
    t0, c0 = time.perf_counter(), time.process_time()
    r = dr.build_and_solve(prob, dr.Mesh(prob["T"], [n]), dr.naive_guess(prob))
    return r, time.perf_counter() - t0, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--problem", default="one_link", choices=["one_link", "one_link_fda"])
    ap.add_argument("--n", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scan", action="store_true", help="find the coarsest N within 1e-5")
    args = ap.parse_args()
    prob = dr.PROBLEMS[args.problem]
    with open(os.path.join(HERE, "reference", "direct_reference.json")) as fh:
        ref = json.load(fh)[args.problem]["best_cost"]
    n = args.n or DEFAULT_N[args.problem]
    if args.scan:
        for cand in (25, 50, 75, 100, 125, 150, 175, 200, 250, 300):
            r, _, _ = solve(prob, cand)
            print("scan N=%4d J=%.12f error=%.2e" % (cand, r["J"], r["J"] - ref))
            if abs(r["J"] - ref) <= ACCURACY:
                n = cand
                break
    best_wall, best_cpu = float("inf"), float("inf")
    for _ in range(args.repeats):
        r, wall, cpu = solve(prob, n)
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    print("casadi+ipopt %s N=%d cost=%.10f error=%.2e ipopt_iter=%d status=%s "
          "best wall %.3f s, best cpu %.3f s (of %d; load %.1f)" % (
              args.problem, n, r["J"], r["J"] - ref, r["iters"], r["status"],
              best_wall, best_cpu, args.repeats, os.getloadavg()[0]))


if __name__ == "__main__":
    main()
