#!/usr/bin/env python3
"""pontryagin's BVP core against scipy.integrate.solve_bvp, same problems, same tolerance,
same initial mesh and guess, analytic Jacobians on both sides.

Run from the repository root (scipy from bench/setup.sh's venv):
    bench/.venv/bin/python bench/bvp_vs_scipy.py [--tol 1e-3] [--min-seconds 1]
It builds `cargo build --release --example bvp_bench` (honouring CARGO_TARGET_DIR) and
prints one table row per problem: both median CPU times per solve (thread CPU time: the
machine may be shared), the ratio, node counts and
the max nodal error against the closed form.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_bvp
from scipy.optimize import brentq
from scipy.special import erf


def linspace(a, b, n):
    return np.linspace(a, b, n)


# ----------------------------------------------------------------------------------------
# Problems: (fun, bc, fun_jac, bc_jac, x0, y0, p0, exact(x) -> (n, m) array)

def shock(eps=1e-4):
    def fun(x, y):
        return np.vstack([y[1], -x * y[1] / eps])

    def fun_jac(x, y):
        j = np.zeros((2, 2, x.size))
        j[0, 1] = 1.0
        j[1, 1] = -x / eps
        return j

    def bc(ya, yb):
        return np.array([ya[0] + 1.0, yb[0] - 1.0])

    def bc_jac(ya, yb):
        return np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]])

    s = 1.0 / np.sqrt(2.0 * eps)

    def exact(x):
        return np.vstack([erf(x * s) / erf(s), 2.0 / np.sqrt(np.pi) * s * np.exp(-(x * s) ** 2) / erf(s)])

    x0 = linspace(-1.0, 1.0, 21)
    y0 = np.vstack([x0, np.ones_like(x0)])
    return fun, bc, fun_jac, bc_jac, x0, y0, None, exact


def bratu(upper, lam=1.0):
    def fun(x, y):
        return np.vstack([y[1], -lam * np.exp(y[0])])

    def fun_jac(x, y):
        j = np.zeros((2, 2, x.size))
        j[0, 1] = 1.0
        j[1, 0] = -lam * np.exp(y[0])
        return j

    def bc(ya, yb):
        return np.array([ya[0], yb[0]])

    def bc_jac(ya, yb):
        return np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]])

    c = np.sqrt(2.0 * lam)
    g = lambda th: th - c * np.cosh(th / 4.0)
    top = 4.0 * np.arcsinh(4.0 / c)
    th = brentq(g, top, 100.0) if upper else brentq(g, 1e-12, top)

    def exact(x):
        u = (x - 0.5) * th / 2.0
        return np.vstack([-2.0 * np.log(np.cosh(u) / np.cosh(th / 4.0)), -th * np.tanh(u)])

    amp = 3.0 if upper else 0.1
    x0 = linspace(0.0, 1.0, 10)
    y0 = np.vstack([amp * 4.0 * x0 * (1.0 - x0), amp * 4.0 * (1.0 - 2.0 * x0)])
    return fun, bc, fun_jac, bc_jac, x0, y0, None, exact


def chain(m=10, omega=3.0, t_end=10.0, dense=False):
    n = 2 * m
    if dense:
        d = np.abs(np.subtract.outer(np.arange(m), np.arange(m)))
        K = np.where(d == 0, 3.0, 0.5 / (1.0 + d))
    else:
        K = 3.0 * np.eye(m) - np.eye(m, k=1) - np.eye(m, k=-1)
    w = omega * (1.0 + np.arange(m) / m)
    ph = np.arange(m, dtype=float)

    def q(x):
        return np.sin(np.outer(w, x) + ph[:, None])

    def fun(x, y):
        qs = q(x)
        g = -(w ** 2)[:, None] * qs - K @ qs
        return np.vstack([y[m:], K @ y[:m] + g])

    jac = np.zeros((n, n))
    jac[:m, m:] = np.eye(m)
    jac[m:, :m] = K

    def fun_jac(x, y):
        return np.broadcast_to(jac[:, :, None], (n, n, x.size))

    def bc(ya, yb):
        return np.concatenate([ya[:m] - q(np.array([0.0]))[:, 0], yb[:m] - q(np.array([t_end]))[:, 0]])

    da = np.zeros((n, n))
    db = np.zeros((n, n))
    da[np.arange(m), np.arange(m)] = 1.0
    db[m + np.arange(m), np.arange(m)] = 1.0

    def bc_jac(ya, yb):
        return da, db

    def exact(x):
        return np.vstack([q(x), w[:, None] * np.cos(np.outer(w, x) + ph[:, None])])

    x0 = linspace(0.0, t_end, 11)
    y0 = np.zeros((n, x0.size))
    return fun, bc, fun_jac, bc_jac, x0, y0, None, exact


def sturm(k=2):
    def fun(x, y, p):
        return np.vstack([y[1], -p[0] * y[0]])

    def fun_jac(x, y, p):
        j = np.zeros((2, 2, x.size))
        j[0, 1] = 1.0
        j[1, 0] = -p[0]
        jp = np.zeros((2, 1, x.size))
        jp[1, 0] = -y[0]
        return j, jp

    def bc(ya, yb, p):
        return np.array([ya[0], yb[0], ya[1] - 1.0])

    def bc_jac(ya, yb, p):
        da = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
        db = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
        return da, db, np.zeros((3, 1))

    def exact(x):
        return np.vstack([np.sin(k * x) / k, np.cos(k * x)])

    x0 = linspace(0.0, np.pi, 20)
    y0 = np.vstack([1.1 * np.sin(k * x0) / k, np.cos(k * x0)])
    return fun, bc, fun_jac, bc_jac, x0, y0, np.array([3.2]), exact


def periodic():
    def fun(x, y):
        return np.vstack([y[1], y[0] - 2.0 * np.cos(x) - 2.5 * np.sin(2.0 * x)])

    def fun_jac(x, y):
        j = np.zeros((2, 2, x.size))
        j[0, 1] = 1.0
        j[1, 0] = 1.0
        return j

    def bc(ya, yb):
        return ya - yb

    def bc_jac(ya, yb):
        return np.eye(2), -np.eye(2)

    def exact(x):
        return np.vstack([np.cos(x) + 0.5 * np.sin(2 * x), -np.sin(x) + np.cos(2 * x)])

    x0 = linspace(0.0, 2.0 * np.pi, 10)
    return fun, bc, fun_jac, bc_jac, x0, np.zeros((2, 10)), None, exact


PROBLEMS = {
    "shock": ("shock layer eps=1e-4 (n=2)", shock),
    "bratu_lower": ("Bratu lambda=1, lower (n=2)", lambda: bratu(False)),
    "bratu_upper": ("Bratu lambda=1, upper (n=2)", lambda: bratu(True)),
    "chain20": ("linear chain, tridiagonal K (n=20)", chain),
    "dense20": ("linear system, dense K (n=20)", lambda: chain(dense=True)),
    "sturm": ("Sturm-Liouville, lambda=4 as parameter", sturm),
    "periodic": ("periodic BCs (n=2)", periodic),
}


def run_scipy(key, tol, min_seconds):
    fun, bc, fun_jac, bc_jac, x0, y0, p0, exact = PROBLEMS[key][1]()
    kw = dict(fun_jac=fun_jac, bc_jac=bc_jac, tol=tol, bc_tol=tol, max_nodes=100000)
    solve = lambda: solve_bvp(fun, bc, x0, y0, p=p0, **kw)
    sol = solve()
    # Batches of about 0.1 s; per-solve thread CPU time of each batch.
    t0 = time.perf_counter()
    solve()
    batch = max(1, int(np.ceil(0.1 / max(time.perf_counter() - t0, 1e-7))))
    times = []
    start = time.perf_counter()
    while len(times) < 5 or time.perf_counter() - start < min_seconds:
        c0 = time.thread_time()
        for _ in range(batch):
            solve()
        times.append((time.thread_time() - c0) / batch)
    times.sort()
    err = float(np.max(np.abs(sol.y - exact(sol.x))))
    return dict(time=times[len(times) // 2], nodes=int(sol.x.size), max_error=err, status=int(sol.status),
                p=None if sol.p is None else sol.p.tolist())


def build_rust():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    subprocess.run(["cargo", "build", "--quiet", "--release", "--example", "bvp_bench"], cwd=root, check=True)
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
    return os.path.join(target, "release", "examples", "bvp_bench")


def run_rust(binary, key, tol, min_seconds):
    out = subprocess.run([binary, key, repr(tol), repr(min_seconds)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--min-seconds", type=float, default=1.0)
    ap.add_argument("--binary", help="prebuilt examples/bvp_bench binary (default: build it)")
    ap.add_argument("--problems", nargs="*", default=list(PROBLEMS))
    args = ap.parse_args()
    binary = args.binary or build_rust()
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    print(f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, {rustc}, {cpu}")
    print(f"tol = {args.tol:g} (bc_tol = tol), median thread CPU time per solve, error = max |y - exact| at the nodes\n")
    hdr = f"| {'problem':40s} | {'scipy [ms]':>10s} | {'ours [ms]':>9s} | {'speed-up':>8s} | {'nodes scipy':>11s} | {'nodes ours':>10s} | {'err scipy':>9s} | {'err ours':>9s} |"
    print(hdr)
    print("|" + "|".join("-" * (len(c)) for c in hdr.split("|")[1:-1]) + "|")
    for key in args.problems:
        s = run_scipy(key, args.tol, args.min_seconds)
        r = run_rust(binary, key, args.tol, args.min_seconds)
        flag = "" if (s["status"] == 0 and r["status"] == "Converged") else f" (scipy status {s['status']}, ours {r['status']})"
        print(f"| {PROBLEMS[key][0] + flag:40s} | {s['time'] * 1e3:10.3f} | {r['time'] * 1e3:9.4f} | {s['time'] / r['time']:7.0f}x "
              f"| {s['nodes']:11d} | {r['nodes']:10d} | {s['max_error']:9.2e} | {r['max_error']:9.2e} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
