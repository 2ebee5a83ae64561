"""Sweep throughput: solves per second of the 20-point one-link sweep over the speed limit
(0.3 .. 0.6) on 1 and 2 worker threads, warm-started from neighbours and cold (each point
from the zero guess), and on a Dask LocalCluster of 2 single-thread worker processes.

    pip install "./python[test]"
    python bench/sweep_throughput.py [--repeats 3]

Prints one row per configuration: best wall time of the repeats, solves per second,
and the largest cost difference from the 1-thread cold sweep (the single solves).
"""

import argparse
import os
import pathlib
import sys
import time

import numpy as np

import pontryagin

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python" / "tests"))
from conftest import one_link_with_speed_limit  # noqa: E402

LIMITS = np.linspace(0.3, 0.6, 20)


def best(repeats, run):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    problem = one_link_with_speed_limit()
    rows = []
    reference = None
    for warm in (False, True):
        for workers in (1, 2):
            t, r = best(args.repeats, lambda: pontryagin.sweep(problem, {"x2max": LIMITS}, workers=workers, warm_start=warm))
            if reference is None:
                reference = r.cost
            rows.append((f"threads={workers}", "warm" if warm else "cold", t, r))
    try:
        import distributed

        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with distributed.Client(cluster) as client:
                pontryagin.sweep(problem, {"x2max": LIMITS[:2]}, client=client)  # import on the workers
                t, r = best(args.repeats, lambda: pontryagin.sweep(problem, {"x2max": LIMITS}, client=client))
                rows.append(("dask 2 processes", "warm", t, r))
    except ImportError:
        print("(dask.distributed not installed: no Dask row)")
    print(f"one-link speed-limit sweep, {LIMITS.size} points, {os.cpu_count()} cores, best of {args.repeats}")
    print("| workers | start | wall (s) | solves/s | converged | max |dJ| vs cold 1-thread |")
    print("|---|---|---|---|---|---|")
    for name, start, t, r in rows:
        dj = np.max(np.abs(r.cost - reference))
        print(f"| {name} | {start} | {t:.3f} | {r.converged / t:.1f} | {r.converged}/{len(r)} | {dj:.1e} |")


if __name__ == "__main__":
    main()
