#!/usr/bin/env python3
"""CasADi + IPOPT column of the direct-method benchmark (issue 6): the one-link problems on
the same transcription (Hermite-Simpson separated form, bench/reference/direct_reference.py),
the same uniform mesh, the same naive guess and IPOPT options as benches/direct_one_link.rs.
Timing: Opti build + IPOPT solve, best of --repeats (as bench/casadi_one_link.py).

Usage: bench/.venv/bin/python bench/direct_vs_casadi.py [--n 150] [--repeats 5]
"""

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "reference"))
import direct_reference as dr  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=150)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    for name in ("one_link_unconstrained", "one_link"):
        prob = dr.PROBLEMS[name]
        best = float("inf")
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            r = dr.build_and_solve(prob, dr.Mesh(prob["T"], [args.n]), dr.naive_guess(prob))
            best = min(best, time.perf_counter() - t0)
        print("casadi %s N=%d cost=%.10f ipopt_iter=%d status=%s best total %.3f s of %d" % (
            name, args.n, r["J"], r["iters"], r["status"], best, args.repeats))


if __name__ == "__main__":
    main()
