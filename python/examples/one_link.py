"""The one-link manipulator from Python: solve, look at the solution, sweep the speed limit.

    pip install ./python            # from the repository root
    python python/examples/one_link.py
"""

import pathlib
try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # Python 3.9, 3.10: the same module from PyPI
    import tomli as tomllib

import numpy as np

import pontryagin

examples = pathlib.Path(__file__).resolve().parents[2] / "examples"

# %% Solve the file as it is: a zero guess, the file's homotopy.
sol = pontryagin.solve(examples / "one_link.toml")
print(sol)
print("certificate holds:", sol.summary["certificate"]["holds"])
print("x(t) at t = 0.5, 1.0:\n", sol([0.5, 1.0]))
print("u(1.0) =", sol.control(1.0))

# %% The derived conditions, as a new user would check them.
print(pontryagin.derive(examples / "one_link.toml")[:600], "...")

# %% The same problem as a dict, with the speed limit as a constant, swept over 0.3 .. 0.6
# on all cores, each point from its neighbour's solution.
with open(examples / "one_link.toml", "rb") as f:
    problem = tomllib.load(f)
problem["state_constraint"][0]["constraint"] = "x2 <= x2max"
problem["constants"]["x2max"] = 0.4
limits = np.linspace(0.3, 0.6, 20)
family = pontryagin.sweep(problem, {"x2max": limits})
print(family)
for v, j, s in zip(limits, family.cost, family.status):
    print(f"  x2max = {v:.3f}   J = {j:.9f}   {s}")

# %% A plain BVP in scipy's shape: y'' + exp(y) = 0, y(0) = y(1) = 0.
x = np.linspace(0, 1, 5)
bvp = pontryagin.solve_bvp(["y1", "-exp(y0)"], ["y0_a", "y0_b"], x, np.zeros((2, x.size)))
print(bvp, "y(0.5) =", bvp.sol(0.5)[0])
