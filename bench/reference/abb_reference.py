#!/usr/bin/env python3
"""Reference optimal costs of the ABB IRB 6400 examples by a direct method (CasADi + IPOPT).

The same transcription, IPOPT options and mesh families as direct_reference.py (imported
from there, so the two cannot drift apart), on the problems of examples/abb_irb6400.toml
and examples/abb_irb6400_constrained.toml, read from the files themselves: constants,
[definitions] (substituted in order), dynamics, running cost, fixed ends, control bounds,
and each two-sided state constraint "lo <= e <= hi" as the two path constraints lo - e <= 0
and e - hi <= 0. Problems:

  abb_irb6400              torque bounds only (the arm is smooth: no torque saturates)
  abb_irb6400_fda          plus the FDA mixed constraints e(x + f dt) within the bounds
                           (dt from the file; kappa = kappa0 (1 - c) is 0 at c = 1): what
                           the indirect FDA solves

Usage:  bench/.venv/bin/python bench/reference/abb_reference.py [problem ...] [--out FILE]
Writes: bench/reference/abb_reference.json (the format of direct_reference.json)
"""

import argparse
import datetime
import json
import os
import platform
import re
import sys
import tomllib

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import direct_reference as dr  # noqa: E402

EXAMPLES = os.path.join(HERE, "..", "..", "examples")

# The functions the problem files may use (docs/problem-format.md) that the ABB files use.
FUNCTIONS = {"sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "exp": ca.exp, "log": ca.log,
             "sqrt": ca.sqrt, "abs": ca.fabs}


def formula(text, env):
    """A problem-file formula as a CasADi expression: `^` is the power operator there."""
    return eval(re.sub(r"\^", "**", text.replace("\n", " ")), {"__builtins__": {}}, {**FUNCTIONS, **env})


def value(v, env):
    return float(v) if isinstance(v, (int, float)) else float(formula(v, env))


def read_problem(file, fda):
    """The problem dict of direct_reference.py for examples/<file>."""
    with open(os.path.join(EXAMPLES, file), "rb") as fh:
        spec = tomllib.load(fh)
    consts = dict(spec.get("constants", {}))
    states, controls = list(spec["states"]), list(spec["controls"])
    bounds = {(c["lower"], c["upper"]) for c in spec["controls"].values()}
    assert len(bounds) == 1, "direct_reference.py takes one bound pair for all controls"
    (ulo, uhi), = bounds

    def symbolic(x, u):
        env = dict(consts, c=1.0)
        env.update({s: x[i] for i, s in enumerate(states)})
        env.update({c: u[j] for j, c in enumerate(controls)})
        for name, text in spec.get("definitions", {}).items():
            env[name] = formula(text, env)
        return env

    def f(x, u):
        env = symbolic(x, u)
        return ca.vertcat(*[formula(spec["dynamics"][s], env) for s in states])

    def L(x, u):
        return formula(spec["cost"]["running"], symbolic(x, u))

    path = []
    for sc in spec.get("state_constraint", []) if fda else []:
        lo, e, hi = [p.strip() for p in sc["constraint"].split("<=")]
        dt = value(sc["dt"], consts)
        # e(x + f dt) within [lo, hi]: the FDA mixed constraints (eq 25), as h <= 0
        path.append(("mixed", lambda x, u, lo=lo, e=e, dt=dt: formula(lo, consts) - formula(
            e, symbolic(x + f(x, u) * dt, u))))
        path.append(("mixed", lambda x, u, hi=hi, e=e, dt=dt: formula(
            e, symbolic(x + f(x, u) * dt, u)) - formula(hi, consts)))
    x0 = [value(spec["states"][s]["initial"], consts) for s in states]
    xf = [value(spec["states"][s]["final"], consts) if "final" in spec["states"][s] else None for s in states]
    return dict(nx=len(states), nu=len(controls), T=float(spec["ocp"]["tf"]), f=f, L=L, x0=x0, xf=xf,
                ulo=float(ulo), uhi=float(uhi), path=path,
                statement="examples/%s%s at c = 1, read from the file" % (
                    file, " with its state constraints in FDA form" if fda else ""))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("problems", nargs="*", default=["abb_irb6400", "abb_irb6400_fda"])
    ap.add_argument("--out", default=os.path.join(HERE, "abb_reference.json"))
    args = ap.parse_args()
    dr.PROBLEMS["abb_irb6400"] = read_problem("abb_irb6400.toml", fda=False)
    dr.PROBLEMS["abb_irb6400_fda"] = read_problem("abb_irb6400_constrained.toml", fda=True)
    uniform_ns, junction_ns, graded_ns = [100, 200, 400, 800], [100, 200, 400, 800], [100, 200, 400, 800]
    log = lambda s: (print(s), sys.stdout.flush())
    out = {}
    if os.path.exists(args.out):
        with open(args.out) as fh:
            out = json.load(fh)
    out["_meta"] = {
        "script": "bench/reference/abb_reference.py (transcription and families of direct_reference.py)",
        "command": "bench/.venv/bin/python bench/reference/abb_reference.py " + " ".join(sys.argv[1:]),
        "ipopt_options": dr.IPOPT_OPTIONS,
        "casadi": ca.__version__,
        "ipopt": dr.ipopt_version(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "date": datetime.date.today().isoformat(),
        "meshes": {"uniform": uniform_ns, "junction": junction_ns, "graded_base": graded_ns},
    }
    for name in args.problems:
        record, _ = dr.run_problem(name, uniform_ns, junction_ns, graded_ns, log)
        record = dr.summarize(record)
        rows = [e for e in record["uniform"] if e["ipopt_status"] == "Solve_Succeeded"]
        record["finest_uniform_minus_best"] = rows[-1]["cost"] - record["best_cost"]
        log("%s: best %.13f +- %.1e (%s)" % (name, record["best_cost"], record["error_estimate"],
                                             record["best_method"]))
        out[name] = record
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
