"""pontryagin.solve and derive against the command line and closed forms."""

import csv
import json
import math
import subprocess

import numpy as np
import pytest

import pontryagin
from conftest import EXAMPLES

ONE_LINK = EXAMPLES / "one_link.toml"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def test_one_link_from_python_equals_the_cli(cli, tmp_path):
    out = tmp_path / "one_link"
    subprocess.run([cli, "solve", ONE_LINK, "--out", out, "--quiet"], check=True)
    summary = json.loads((out / "summary.json").read_text())
    header, table = read_csv(out / "solution.csv")
    sol = pontryagin.solve(ONE_LINK)
    assert sol.success and sol.status == "converged"
    # The same solver on the same problem: the same numbers.
    assert sol.cost == pytest.approx(summary["cost"], rel=1e-12)
    assert sol.summary["mesh_nodes"] == summary["mesh_nodes"] == sol.t.size
    assert sol.summary["homotopy_steps"] == summary["homotopy_steps"]
    np.testing.assert_allclose(sol.t, table[:, header.index("t")], rtol=0, atol=1e-14)
    for i, name in enumerate(sol.state_names):
        np.testing.assert_allclose(sol.x[i], table[:, header.index(name)], rtol=0, atol=1e-12)
        np.testing.assert_allclose(sol.costates[i], table[:, header.index(f"lambda_{name}")], rtol=0, atol=1e-10)
    np.testing.assert_allclose(sol.u[0], table[:, header.index("u")], rtol=0, atol=1e-10)
    # The FDA problem's cost from the direct reference (tests/cli_solve.rs).
    assert sol.cost == pytest.approx(2.1212368823308, abs=5e-8)
    assert sol.final_time == 2.0 and sol.summary["certificate"]["holds"]


def test_a_dict_and_a_toml_string_are_the_same_problem():
    text = ONE_LINK.read_text()
    from conftest import tomllib

    a = pontryagin.solve(text)
    b = pontryagin.solve(tomllib.loads(text))
    assert a.cost == b.cost and np.array_equal(a.x, b.x)


def exponential_problem():
    """x' = u, min int (x^2 + u^2)/2, x(0) = 1, x(1) = 0: x = sinh(1 - t)/sinh(1),
    lambda = -u = cosh(1 - t)/sinh(1), J = coth(1)/2."""
    return {
        "ocp": {"name": "exp", "t0": 0.0, "tf": 1.0},
        "states": {"x": {"initial": 1.0, "final": 0.0}},
        "controls": {"u": {}},
        "dynamics": {"x": "u"},
        "cost": {"running": "0.5*(x^2 + u^2)"},
    }


def test_dense_output_is_the_collocation_cubic_and_meets_the_closed_form():
    sol = pontryagin.solve(exponential_problem(), tol=1e-8)
    assert sol.cost == pytest.approx(0.5 / math.tanh(1.0), abs=1e-8)
    np.testing.assert_allclose(sol(sol.t), sol.x, rtol=0, atol=1e-15)
    mid = 0.5 * (sol.t[1:] + sol.t[:-1])
    exact = np.sinh(1 - mid) / np.sinh(1)
    np.testing.assert_allclose(sol(mid)[0], exact, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sol.costate(mid)[0], np.cosh(1 - mid) / np.sinh(1), rtol=0, atol=1e-7)
    assert sol(0.25).shape == (1,) and sol([0.25, 0.5]).shape == (1, 2)
    np.testing.assert_allclose(sol.control(mid)[0], -np.cosh(1 - mid) / np.sinh(1), atol=1e-4)


def test_a_solution_is_a_guess_that_needs_no_continuation():
    first = pontryagin.solve(ONE_LINK)
    again = pontryagin.solve(ONE_LINK, guess=first)
    assert again.summary["warm_start"]["path"] == "solved_at_target"
    assert again.summary["homotopy_steps"] == 1
    assert again.cost == pytest.approx(first.cost, abs=1e-9)


def test_settings_are_the_solver_table_keys():
    loose = pontryagin.solve(ONE_LINK, tol=1e-4)
    tight = pontryagin.solve(ONE_LINK, tol=1e-8)
    assert tight.t.size > loose.t.size
    with pytest.raises(TypeError, match="unknown setting `max_node`; did you mean `max_nodes`"):
        pontryagin.solve(ONE_LINK, max_node=10)
    with pytest.raises(TypeError, match="`max_nodes` must be a whole number >= 0"):
        pontryagin.solve(ONE_LINK, max_nodes="many")
    with pytest.raises(ValueError, match="min_step"):
        pontryagin.solve(ONE_LINK, min_step=0.5, max_step=0.1)
    with pytest.raises(ValueError, match="no homotopy schedule named `fast`"):
        pontryagin.solve(ONE_LINK, schedule="fast")
    paper = pontryagin.solve(ONE_LINK, schedule="paper")
    assert paper.success and paper.cost == pytest.approx(2.1212368823308, abs=5e-8)


def test_bad_input_raises_with_the_place():
    text = ONE_LINK.read_text().replace('x1 = "x2"', 'x1 = "x2 +* 1"')
    with pytest.raises(pontryagin.ProblemError) as e:
        pontryagin.solve(text)
    lines = text.splitlines()
    row = next(i for i, l in enumerate(lines) if "x2 +* 1" in l) + 1
    assert f"<string>:{row}:" in str(e.value)
    problem = exponential_problem()
    problem["dynamics"]["x"] = "u + y"
    with pytest.raises(pontryagin.ProblemError, match="unknown symbol `y`"):
        pontryagin.solve(problem)
    problem["dynamics"]["x"] = None
    with pytest.raises(pontryagin.ProblemError):
        pontryagin.solve(problem)
    with pytest.raises(FileNotFoundError):
        pontryagin.solve(EXAMPLES / "no_such_file.toml")
    with pytest.raises(pontryagin.ProblemError, match="solve_bvp"):
        pontryagin.solve(EXAMPLES / "bvp_shock.toml")
    with pytest.raises(TypeError):
        pontryagin.solve(42)


def test_derive_gives_the_conditions_as_text_and_latex(cli):
    text = pontryagin.derive(ONE_LINK)
    assert text.startswith("Necessary conditions of `one_link`")
    assert "lambda_x1" in text
    cli_text = subprocess.run([cli, "derive", ONE_LINK], check=True, capture_output=True, text=True).stdout
    assert cli_text.replace("(`--homotopy` prints", "(`homotopy=True` prints").startswith(text)
    latex = pontryagin.derive(ONE_LINK, latex=True)
    assert "\\lambda" in latex
    assert "c" in pontryagin.derive(ONE_LINK, homotopy=True)


def test_a_solution_pickles():
    import pickle

    sol = pontryagin.solve(exponential_problem())
    back = pickle.loads(pickle.dumps(sol))
    assert back.cost == sol.cost and np.array_equal(back(0.3), sol(0.3))


def test_a_scop_file_solves_as_the_cli_solves_it(cli, tmp_path):
    scop = EXAMPLES / "one_link_scop.toml"
    out = tmp_path / "scop"
    subprocess.run([cli, "solve", scop, "--out", out, "--quiet"], check=True)
    summary = json.loads((out / "summary.json").read_text())
    sol = pontryagin.solve(scop)
    assert sol.success and sol.summary["scop"]["status"] == summary["scop"]["status"]
    assert sol.cost == pytest.approx(summary["cost"], rel=1e-12)
    assert sol.summary["scop"]["points"] == summary["scop"]["points"]


def test_ctrl_c_stops_a_solve_with_keyboard_interrupt():
    import _thread
    import threading
    import time

    threading.Timer(0.5, _thread.interrupt_main).start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        pontryagin.solve(EXAMPLES / "two_link_tocp_constrained.toml")  # about 18 s when left alone
    assert time.perf_counter() - start < 8


def test_numpy_values_and_non_finite_numbers_in_a_dict():
    problem = exponential_problem()
    problem["ocp"]["tf"] = np.float32(1.0)
    problem["states"]["x"]["initial"] = np.int64(1)
    assert pontryagin.solve(problem).cost == pytest.approx(0.5 / math.tanh(1.0), abs=1e-6)
    problem["states"]["x"]["initial"] = float("nan")
    with pytest.raises(pontryagin.ProblemError, match="(?i)nan|finite"):
        pontryagin.solve(problem)
    problem["states"]["x"]["initial"] = object()
    with pytest.raises(TypeError, match="states.x.initial"):
        pontryagin.solve(problem)


def test_a_stopped_run_says_its_c_and_the_message_reads_once():
    sol = pontryagin.solve(ONE_LINK, max_steps=2)
    assert not sol.success and sol.c < 1
    assert "converged: converged" not in (sol.message or "")
    assert pontryagin.solve(exponential_problem()).c == 1.0
    with pytest.raises(TypeError, match="schedule must be the name"):
        pontryagin.solve(ONE_LINK, schedule=3)
    with pytest.raises(TypeError, match="must be a whole number >= 0"):
        pontryagin.solve(ONE_LINK, max_nodes=100.5)
    assert "homotopy=True" in pontryagin.derive(ONE_LINK)
