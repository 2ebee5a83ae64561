"""pontryagin.solve_bvp: scipy's fields, the CLI's numbers, closed forms."""

import csv
import json
import math
import subprocess

import numpy as np
import pytest

import pontryagin
from conftest import EXAMPLES

BVP_FILES = sorted(p.name for p in EXAMPLES.glob("bvp_*.toml"))


@pytest.mark.parametrize("name", BVP_FILES)
def test_a_bvp_file_gives_what_pontryagin_bvp_gives(cli, tmp_path, name):
    out = tmp_path / name
    subprocess.run([cli, "bvp", EXAMPLES / name, "--out", out, "--quiet"], check=True)
    summary = json.loads((out / "summary.json").read_text())
    with open(out / "solution.csv", newline="") as f:
        rows = list(csv.reader(f))
    table = np.array([[float(v) for v in r] for r in rows[1:]])
    r = pontryagin.solve_bvp(EXAMPLES / name)
    assert r.success and r.status == 0
    assert r.x.size == summary["nodes"]
    np.testing.assert_array_equal(r.x, table[:, 0])
    n = len(r.variables)
    np.testing.assert_allclose(r.y.T, table[:, 1 : 1 + n], rtol=0, atol=1e-13)
    np.testing.assert_allclose(r.yp.T, table[:, 1 + n : 1 + 2 * n], rtol=0, atol=1e-11)
    for k, v in summary["parameters"].items():
        assert r.p[r.parameters.index(k)] == pytest.approx(v, rel=1e-14)


def test_the_shock_layer_meets_its_closed_form():
    r = pontryagin.solve_bvp(EXAMPLES / "bvp_shock.toml")
    eps = 1e-4
    t = np.linspace(-1, 1, 401)
    exact = np.array([math.erf(v / math.sqrt(2 * eps)) / math.erf(1 / math.sqrt(2 * eps)) for v in t])
    assert np.max(np.abs(r.sol(t)[0] - exact)) < 1e-5


def test_expression_strings_in_scipys_shape_bratu_lower_branch():
    # y'' + exp(y) = 0, y(0) = y(1) = 0 (scipy's documentation example). Lower branch:
    # y = -2 ln(cosh((t - 1/2) theta/2) / cosh(theta/4)), theta = sqrt(2) cosh(theta/4).
    x = np.linspace(0, 1, 5)
    r = pontryagin.solve_bvp(["y1", "-exp(y0)"], ["y0_a", "y0_b"], x, np.zeros((2, x.size)), tol=1e-8)
    assert r.success, r.message
    theta = 1.5171645990507543
    assert theta == pytest.approx(math.sqrt(2) * math.cosh(theta / 4), rel=1e-14)
    t = np.linspace(0, 1, 101)
    exact = -2 * np.log(np.cosh((t - 0.5) * theta / 2) / math.cosh(theta / 4))
    assert np.max(np.abs(r.sol(t)[0] - exact)) < 1e-7
    assert r.niter >= 1 and r.rms_residuals.size == r.x.size - 1
    assert r.sol(0.5).shape == (2,) and r.yp.shape == r.y.shape


def test_an_unknown_parameter_scipys_eigenvalue_example():
    # y'' + k^2 y = 0, y(0) = y(1) = 0, y'(0) = k; from p = 6 scipy finds k = 2 pi.
    x = np.linspace(0, 1, 5)
    y = np.zeros((2, x.size))
    y[0, 1], y[0, 3] = 1, -1
    r = pontryagin.solve_bvp({"y": "yp", "yp": "-k^2*y"}, ["y_a", "y_b", "yp_a = k"], x, y, p=[6.0], parameters=["k"], tol=1e-6)
    assert r.success and r.p[0] == pytest.approx(2 * math.pi, rel=1e-6)


def test_bad_bvp_input_raises_with_the_place():
    x = np.linspace(0, 1, 5)
    with pytest.raises(pontryagin.ProblemError, match="unknown symbol `z`"):
        pontryagin.solve_bvp(["y1", "-z"], ["y0_a", "y0_b"], x, np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"y must have shape \(2, 5\)"):
        pontryagin.solve_bvp(["y1", "-y0"], ["y0_a", "y0_b"], x, np.zeros((3, 5)))
    with pytest.raises(pontryagin.ProblemError, match="optimal control problem"):
        pontryagin.solve_bvp(EXAMPLES / "one_link.toml")
    with pytest.raises(TypeError, match="boundary conditions"):
        pontryagin.solve_bvp(["y1", "-y0"])


def test_scipy_habits_get_clear_errors():
    x = np.linspace(0, 1, 5)
    with pytest.raises(TypeError, match="expression strings"):
        pontryagin.solve_bvp(lambda t, y: y, lambda a, b: a, x, np.zeros((2, 5)))
    with pytest.raises(TypeError, match="bc must be a list of strings"):
        pontryagin.solve_bvp(["y1", "-exp(y0)"], "y0_a", x)
    with pytest.raises(pontryagin.ProblemError, match="independent variable is `t`"):
        pontryagin.solve_bvp(["y1", "-x"], ["y0_a", "y0_b"], x, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="strictly increasing"):
        pontryagin.solve_bvp(["y1", "-y0"], ["y0_a", "y0_b"], x[::-1], np.zeros((2, 5)))
    with pytest.raises(ValueError, match="not a valid name"):
        pontryagin.solve_bvp({"y 0": "y1", "y1": "-y0"}, ["y1_a"], x, np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"interval \[0, 1\]"):
        pontryagin.solve_bvp(EXAMPLES / "bvp_bratu.toml", x=np.linspace(0, 2, 5), y=np.zeros((2, 5)))
    with pytest.raises(pontryagin.ProblemError, match="not a finite number"):
        pontryagin.solve_bvp(["y1", "-k*exp(y0)"], ["y0_a", "y0_b"], x, np.zeros((2, 5)), constants={"k": float("inf")})
    r = pontryagin.solve_bvp(["y1", "-exp(y0)"], ["y0_a", "y0_b"], x, np.zeros((2, 5)))
    assert r.niter >= 1 and r.newton_iterations >= r.niter
