"""Constrained optimal control by the indirect method, from Python.

The solver is the Rust library ``pontryagin`` (its README and docs/problem-format.md
describe the method and the problem format); this package calls it in-process:

- :func:`solve` solves an optimal control problem given as a file path, TOML text or a
  dict of the same shape, and returns a :class:`Solution` (numpy arrays, the summary,
  dense evaluation ``sol(t)``);
- :func:`solve_bvp` solves a plain two-point BVP in the shape of
  ``scipy.integrate.solve_bvp`` (expression strings, compiled; no Python callbacks);
- :func:`derive` returns the derived necessary conditions as text or LaTeX;
- :func:`sweep` solves a family of problems that differ in constants, fixed boundary
  values or a fixed ``tf``, in parallel on threads, or on a Dask cluster with ``client=``.

Errors are :class:`ProblemError` (a ``ValueError``: a problem that cannot be read; the
message names ``file:line:column`` and the variable; for a dict, the line of the TOML it
was written as, which the message shows), :class:`SolverError` (a ``RuntimeError``: the
solver could not start), ``ValueError`` for an invalid setting value, schedule or sweep
axis, ``TypeError`` for an unknown setting or a value of the wrong type, and
``KeyboardInterrupt`` on Ctrl-C. A solve that runs but does not converge returns a
:class:`Solution` whose ``status`` says why (``success`` is False).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any, Optional, Union

import numpy as np

from . import _native
from ._native import SETTINGS, ProblemError, SolverError

__all__ = [
    "solve",
    "solve_bvp",
    "derive",
    "sweep",
    "Solution",
    "BvpResult",
    "SweepResult",
    "ProblemError",
    "SolverError",
    "SETTINGS",
]

Problem = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _plain(value: Any, path: str) -> Any:
    """``value`` as JSON-ready Python values: numpy scalars and arrays as numbers and lists,
    a non-finite float as ``{"$float": "nan"}`` (written as TOML's ``nan``, which the reader
    then refuses with its own located message)."""
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise TypeError(f"problem dict: the key {k!r} at `{path}` is not a string")
            out[k] = _plain(v, f"{path}.{k}" if path else k)
        return out
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), path)
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        return _plain(value.item(), path)
    if isinstance(value, float) and not math.isfinite(value):
        return {"$float": "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"problem dict: `{path}` is a {type(value).__name__}; values are numbers, strings, booleans, lists and dicts")


def _source(problem: Problem) -> tuple[str, str, str, Optional[str]]:
    """``(name, text, format, base)`` of a problem: a path, TOML text, or a dict (sent as
    JSON, turned into TOML by the extension). ``base`` locates a ``[guess]`` file."""
    if isinstance(problem, Mapping):
        return ("<dict>", json.dumps(_plain(problem, "")), "json", None)
    if isinstance(problem, str) and ("\n" in problem or problem.lstrip().startswith("[")):
        return ("<string>", problem, "toml", None)
    if isinstance(problem, (str, os.PathLike)):
        path = os.fspath(problem)
        with open(path, encoding="utf-8") as f:
            return (path, f.read(), "toml", path)
    raise TypeError(f"problem must be a path, TOML text or a dict, not {type(problem).__name__}")


def _hermite(t: np.ndarray, y: np.ndarray, dy: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The cubic Hermite interpolant through ``(t, y, dy)`` (rows of ``y`` are variables) at
    the times ``q``; zero-length intervals (a repeated interface node) are skipped."""
    m = t.size
    k = np.clip(np.searchsorted(t, q, side="right") - 1, 0, m - 2)
    # a repeated node: move to the next interval of positive length, else the previous one
    for _ in range(2):
        flat = t[k + 1] <= t[k]
        k = np.where(flat & (k + 1 <= m - 2), k + 1, k)
        flat = t[k + 1] <= t[k]
        k = np.where(flat & (k >= 1), k - 1, k)
    h = t[k + 1] - t[k]
    s = (q - t[k]) / h
    s2, s3 = s * s, s * s * s
    w00, w10 = 2 * s3 - 3 * s2 + 1, h * (s3 - 2 * s2 + s)
    w01, w11 = -2 * s3 + 3 * s2, h * (s3 - s2)
    return w00 * y[:, k] + w10 * dy[:, k] + w01 * y[:, k + 1] + w11 * dy[:, k + 1]


class Solution:
    """A solved optimal control problem (or the last converged solution of a stopped run).

    Arrays follow ``scipy.integrate.solve_bvp``: ``x[i]`` is state ``i`` over the nodes
    ``t``. ``sol(t)`` evaluates the states by the collocation's own cubic, ``sol.costate(t)``
    the costates, ``sol.control(t)`` the controls (linear between nodes).

    Attributes: ``t``, ``x``, ``u``, ``costates``, ``multipliers`` (rows named by
    ``multiplier_names``), ``H``, ``status`` (as summary.json's: ``converged``, ``stopped``,
    ...), ``success``, ``message``, ``cost``, ``final_time``, ``initial_time``,
    ``parameters`` (dict), ``boundary_multipliers`` (dict), ``summary`` (the dict of
    ``pontryagin solve``'s summary.json), ``state_names``, ``control_names``, and ``c``,
    the homotopy parameter of the solution: 1 for the real problem; below 1 (a stopped
    run) the arrays and the cost are those of the last converged step.

    ``sol(t)`` and ``sol.costate(t)`` extrapolate the end cubics outside ``[t0, tf]``;
    ``sol.control(t)`` holds the end values there.
    """

    def __init__(self, d: Mapping[str, Any]):
        self.t = np.asarray(d["t"], dtype=float)
        m = self.t.size
        self.state_names: list[str] = list(d["state_names"])
        self.control_names: list[str] = list(d["control_names"])
        self.multiplier_names: list[str] = list(d["multiplier_names"])
        self.x = np.asarray(d["x"], dtype=float).reshape(len(self.state_names), m)
        self.u = np.asarray(d["u"], dtype=float).reshape(len(self.control_names), m)
        self.costates = np.asarray(d["costates"], dtype=float).reshape(len(self.state_names), m)
        self.multipliers = np.asarray(d["multipliers"], dtype=float).reshape(len(self.multiplier_names), m)
        self.H = np.asarray(d["H"], dtype=float)
        self._rates = np.asarray(d["rates"], dtype=float).reshape(2 * len(self.state_names), m)
        self.summary: dict[str, Any] = json.loads(d["summary_json"])
        self.status: str = self.summary["status"]
        self.success: bool = self.status == "converged"
        self.c: float = float(self.summary["c"])
        self.message: Optional[str] = self.summary.get("message")
        self.cost: float = float(self.summary["cost"])
        self.final_time: float = float(self.summary["final_time"])
        self.initial_time: float = float(self.summary["initial_time"])
        self.parameters: dict[str, float] = dict(self.summary.get("parameters", {}))
        self.boundary_multipliers: dict[str, float] = dict(self.summary.get("boundary_multipliers", {}))

    def _dense(self, t: Any) -> np.ndarray:
        q = np.asarray(t, dtype=float)
        y = np.vstack([self.x, self.costates])
        out = _hermite(self.t, y, self._rates, np.atleast_1d(q))
        return out if q.ndim else out[:, 0]

    def __call__(self, t: Any) -> np.ndarray:
        """The states at ``t`` (a number: shape ``(n,)``; an array: ``(n, len(t))``)."""
        return self._dense(t)[: len(self.state_names)]

    def costate(self, t: Any) -> np.ndarray:
        """The costates at ``t``, shaped as ``sol(t)``."""
        return self._dense(t)[len(self.state_names) :]

    def control(self, t: Any) -> np.ndarray:
        """The controls at ``t``, linear between nodes, shaped as ``sol(t)``."""
        q = np.asarray(t, dtype=float)
        out = np.array([np.interp(np.atleast_1d(q), self.t, row) for row in self.u]).reshape(len(self.control_names), -1)
        return out if q.ndim else out[:, 0]

    def as_guess(self) -> dict[str, Any]:
        """This solution as the ``guess=`` of another solve."""
        return {
            "t": self.t.tolist(),
            "x": self.x.tolist(),
            "costates": self.costates.tolist(),
            "u": self.u.tolist(),
            "state_names": self.state_names,
            "control_names": self.control_names,
            "parameters": self.parameters,
            "boundary_multipliers": self.boundary_multipliers,
        }

    def __repr__(self) -> str:
        c = "" if self.c == 1.0 else f", c={self.c:.6g}"
        return (
            f"Solution(status={self.status!r}, cost={self.cost:.12g}, final_time={self.final_time:.9g}{c}, "
            f"nodes={self.t.size}, states={self.state_names}, controls={self.control_names})"
        )


def _guess_arg(guess: Any) -> Any:
    if guess is None or isinstance(guess, (str, os.PathLike)):
        return None if guess is None else os.fspath(guess)
    if isinstance(guess, Solution):
        return guess.as_guess()
    if isinstance(guess, Mapping):
        return dict(guess)
    raise TypeError(f"guess must be a Solution, a dict like Solution.as_guess(), or a CSV path; not {type(guess).__name__}")


def solve(problem: Problem, *, schedule: Optional[str] = None, guess: Any = None, **settings: Any) -> Solution:
    """Solves an optimal control problem by the indirect method.

    ``problem`` is the path of a problem file, its TOML text, or a dict of the same shape
    (docs/problem-format.md). ``settings`` are the keys of a file's ``[solver]`` table
    (``tol``, ``max_nodes``, ``max_steps``, ... : see :data:`SETTINGS`), over the file's.
    ``schedule`` names a homotopy schedule of the file; ``guess`` (a :class:`Solution`, or
    a CSV table such as a ``solution.csv``) starts from it: the real problem is solved
    from the guess first, the continuation runs only where that fails.

    Raises :class:`ProblemError` for a problem that cannot be read, :class:`SolverError`
    when the solver cannot start, ``TypeError`` for an unknown setting, ``ValueError`` for
    an invalid setting value or schedule, ``KeyboardInterrupt`` on Ctrl-C (checked between
    continuation steps). A run that stops returns its last converged solution with
    ``success`` False and its ``c`` below 1.
    """
    name, text, fmt, base = _source(problem)
    _check_schedule(schedule)
    return Solution(_native.solve(name, text, fmt, base, schedule, _guess_arg(guess), **settings))


def _check_schedule(schedule: Any) -> None:
    if schedule is not None and not isinstance(schedule, str):
        raise TypeError(f"schedule must be the name of a homotopy schedule of the problem (a str), not {type(schedule).__name__}")


def derive(problem: Problem, *, latex: bool = False, homotopy: bool = False) -> str:
    """The necessary conditions derived from an optimal control problem (Hamiltonian,
    costate equations, control law, multipliers, boundary conditions) as text, or as a
    LaTeX fragment; with ``homotopy`` those of the whole ``c``-family."""
    name, text, fmt, _ = _source(problem)
    return _native.derive(name, text, fmt, latex, homotopy).replace("(`--homotopy` prints", "(`homotopy=True` prints")


class BvpResult:
    """The result of :func:`solve_bvp`, with the fields of scipy's: ``x`` (mesh), ``y``
    (``y[i]`` is variable ``i``), ``yp``, ``p``, ``sol`` (callable: the cubic interpolant),
    ``rms_residuals``, ``niter`` (meshes solved, as scipy's: refinements + 1), ``status``
    (0 converged, 1 the node limit, 2 a singular Jacobian, 3 otherwise), ``message``,
    ``success``; and ``newton_iterations`` (over all meshes), ``variables``, ``parameters``
    (names) and ``summary`` (``pontryagin bvp``'s summary.json). ``sol(x)`` extrapolates the
    end cubics outside the interval.
    """

    def __init__(self, d: Mapping[str, Any]):
        self.x = np.asarray(d["x"], dtype=float)
        self.variables: list[str] = list(d["variables"])
        self.parameters: list[str] = list(d["parameters"])
        n = len(self.variables)
        self.y = np.asarray(d["y"], dtype=float).reshape(n, self.x.size)
        self.yp = np.asarray(d["yp"], dtype=float).reshape(n, self.x.size)
        self.p = np.asarray(d["p"], dtype=float) if self.parameters else None
        self.rms_residuals = np.asarray(d["rms_residuals"], dtype=float)
        self.status: int = int(d["status"])
        self.message: str = d["message"]
        self.niter: int = int(d["niter"])
        self.newton_iterations: int = int(d["newton_iterations"])
        self.success: bool = bool(d["success"])
        self.summary: dict[str, Any] = json.loads(d["summary_json"])

    def sol(self, x: Any) -> np.ndarray:
        """The solution at ``x`` by the collocation's cubic (shaped as scipy's ``sol``)."""
        q = np.asarray(x, dtype=float)
        out = _hermite(self.x, self.y, self.yp, np.atleast_1d(q))
        return out if q.ndim else out[:, 0]

    def __repr__(self) -> str:
        return f"BvpResult(status={self.status}, success={self.success}, nodes={self.x.size}, niter={self.niter}, message={self.message!r})"


def _toml_string(s: str) -> str:
    return json.dumps(s)  # a JSON string is a TOML basic string


def _bvp_text(fun: Any, bc: Sequence[str], x: np.ndarray, variables: Optional[Sequence[str]], parameters: Any, constants: Optional[Mapping[str, float]], name: str) -> str:
    if isinstance(fun, Mapping):
        names, rhs = list(fun.keys()), list(fun.values())
    else:
        rhs = list(fun)
        names = list(variables) if variables is not None else [f"y{i}" for i in range(len(rhs))]
    if len(names) != len(rhs):
        raise ValueError(f"solve_bvp: {len(rhs)} right-hand sides for {len(names)} variables ({', '.join(names)})")
    lines = ["[bvp]", f"name = {_toml_string(name)}", f"interval = [{float(x[0])!r}, {float(x[-1])!r}]", ""]
    if constants:
        lines.append("[constants]")
        lines += [f"{k} = {float(v)!r}" for k, v in constants.items()]
        lines.append("")
    lines.append("[variables]")
    lines += [f"{n} = {{ guess = 0.0 }}" for n in names]
    lines.append("")
    if parameters:
        lines.append("[parameters]")
        lines += [f"{n} = {{ guess = 0.0 }}" for n in parameters]
        lines.append("")
    lines.append("[ode]")
    lines += [f"{n} = {_toml_string(str(e))}" for n, e in zip(names, rhs)]
    for e in bc:
        e = str(e)
        lines += ["", "[[boundary_condition]]", f"equation = {_toml_string(e if '=' in e else e + ' = 0')}"]
    return "\n".join(lines) + "\n"


def solve_bvp(
    fun: Any,
    bc: Optional[Sequence[str]] = None,
    x: Any = None,
    y: Any = None,
    p: Any = None,
    *,
    variables: Optional[Sequence[str]] = None,
    parameters: Optional[Sequence[str]] = None,
    constants: Optional[Mapping[str, float]] = None,
    tol: Optional[float] = None,
    bc_tol: Optional[float] = None,
    max_nodes: Optional[int] = None,
    name: str = "bvp",
) -> BvpResult:
    """Solves a two-point BVP ``y' = f(t, y, p)``, ``bc(y(a), y(b), p) = 0`` by 4th-order
    collocation with residual control (the method of ``scipy.integrate.solve_bvp``).

    Either ``fun`` is a BVP problem file (path or TOML text with ``[bvp]``), with ``x``,
    ``y``, ``p`` optional (the file's guess otherwise), or the problem is given as
    expression strings, compiled once (no Python callback per point):

    - ``fun``: one right-hand side per variable, a list (variables ``y0, y1, ...``, or
      ``variables=``) or a dict ``{name: expression}``; the independent variable is ``t``;
    - ``bc``: residuals or equations in the values at the ends, ``NAME_a`` and ``NAME_b``
      (``"y0_a"``, ``"y1_b = 1"``), and the parameters;
    - ``x``: the initial mesh, ``y``: the guess with shape ``(n, len(x))``, ``p``: the
      guesses of the unknown parameters named by ``parameters`` (default ``p0, ...``);
    - ``constants``: named numbers used in the expressions.

    ``tol`` (default 1e-3 as scipy's, or the file's), ``bc_tol`` (default ``tol``) and
    ``max_nodes`` (default 1000, or the file's) set the tolerances. Returns a
    :class:`BvpResult` with scipy's fields.
    """
    if callable(fun) or callable(bc):
        raise TypeError(
            "solve_bvp takes the right-hand sides and boundary conditions as expression strings (compiled once), "
            "not Python callables: e.g. solve_bvp(['y1', '-exp(y0)'], ['y0_a', 'y0_b'], x, y)"
        )
    if isinstance(bc, str):
        raise TypeError(f"bc must be a list of strings, one per condition (got the string {bc!r}; write [{bc!r}])")
    if bc is None and x is None and (isinstance(fun, os.PathLike) or isinstance(fun, str)):
        fname, text, _, _ = _source(fun)
        return BvpResult(_native.solve_bvp(fname, text, None, None, None, tol, bc_tol, max_nodes))
    if isinstance(fun, (str, os.PathLike)):
        fname, text, _, _ = _source(fun)
        mesh = None if x is None else np.asarray(x, dtype=float).tolist()
        guess = None if y is None else np.asarray(y, dtype=float).tolist()
        pp = None if p is None else np.atleast_1d(np.asarray(p, dtype=float)).tolist()
        return BvpResult(_native.solve_bvp(fname, text, mesh, guess, pp, tol, bc_tol, max_nodes))
    if bc is None or x is None:
        raise TypeError("solve_bvp(fun, bc, x, y): with expression strings, give the boundary conditions `bc` and the mesh `x`")
    xa = np.asarray(x, dtype=float)
    if xa.ndim != 1 or xa.size < 2:
        raise ValueError("solve_bvp: x must be a 1-D mesh of at least 2 points")
    n = len(fun)
    ya = np.zeros((n, xa.size)) if y is None else np.asarray(y, dtype=float)
    if ya.shape != (n, xa.size):
        raise ValueError(f"solve_bvp: y must have shape ({n}, {xa.size}), got {ya.shape}")
    pa = None if p is None else np.atleast_1d(np.asarray(p, dtype=float))
    if parameters is None and pa is not None:
        parameters = [f"p{i}" for i in range(pa.size)]
    if not np.all(np.diff(xa) > 0):
        raise ValueError("solve_bvp: the mesh x must be strictly increasing")
    names = list(fun.keys()) if isinstance(fun, Mapping) else (list(variables) if variables is not None else [])
    for v in names + list(parameters or []) + list(constants or {}):
        if not (isinstance(v, str) and v.isidentifier()):
            raise ValueError(f"solve_bvp: {v!r} is not a valid name (letters, digits and _, not starting with a digit)")
    text = _bvp_text(fun, bc, xa, variables, parameters, constants, name)
    try:
        return BvpResult(
            _native.solve_bvp(
                "<solve_bvp>",
                text,
                xa.tolist(),
                ya.tolist(),
                None if pa is None else pa.tolist(),
                1e-3 if tol is None else tol,
                bc_tol,
                1000 if max_nodes is None else max_nodes,
            )
        )
    except ProblemError as e:
        if "unknown symbol `x`" in str(e):
            raise ProblemError(f"{e}\n(the independent variable is `t`, not `x`)") from None
        raise


class SweepResult:
    """The result of :func:`sweep`: one row per grid point, by grid index (row-major over
    the axes, the last fastest).

    - ``axes``: ``{name: values}`` as given; ``values``: array ``(points, axes)``;
    - ``status`` (list of str, as summary.json's, or ``error``/``skipped``), ``cost``,
      ``final_time`` (arrays, NaN where the point did not converge), ``rows`` (a dict per
      point: status, message, cost and ``c`` of its last converged step, parameters,
      ``warm_from``, ``worker``, ``wall_time_s``, ...);
    - ``solutions``: a :class:`Solution` per point (``None`` where none was found);
    - ``converged``, ``workers``, ``wall_time_s``, ``solves_per_second``.
    """

    def __init__(self, axes: Mapping[str, Sequence[float]], results: Sequence[Any], workers: int, wall_time_s: float):
        self.axes = {k: [float(v) for v in vs] for k, vs in axes.items()}
        ordered = sorted(results, key=lambda r: r[0]["index"])
        self.rows: list[dict[str, Any]] = [r[0] for r in ordered]
        self.solutions: list[Optional[Solution]] = [None if r[1] is None else Solution(r[1]) for r in ordered]
        names = list(self.axes)
        self.values = np.array([[r["values"][n] for n in names] for r in self.rows], dtype=float).reshape(len(self.rows), len(names))
        self.status: list[str] = [r["status"] for r in self.rows]
        nan = float("nan")
        # Only a converged point has the problem's cost; a stopped one's row keeps the cost of
        # its last converged step (at its `c` < 1), which is not the problem's.
        ok = [s == "converged" for s in self.status]
        self.cost = np.array([r["cost"] if k and r["cost"] is not None else nan for r, k in zip(self.rows, ok)], dtype=float)
        self.final_time = np.array([r["final_time"] if k and r["final_time"] is not None else nan for r, k in zip(self.rows, ok)], dtype=float)
        self.converged = sum(s == "converged" for s in self.status)
        self.workers = workers
        self.wall_time_s = wall_time_s
        self.solves_per_second = self.converged / wall_time_s if wall_time_s > 0 else math.inf

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        return f"SweepResult(points={len(self)}, converged={self.converged}, workers={self.workers}, wall_time_s={self.wall_time_s:.3f})"


def _grid(values: Mapping[str, Sequence[float]]) -> tuple[list[str], list[list[float]]]:
    if not isinstance(values, Mapping) or not values:
        raise ValueError("sweep: give the varied names and their values, e.g. {'x2max': numpy.linspace(0.3, 0.6, 20)}")
    names = list(values)
    axes = []
    for n in names:
        raw = values[n]
        items = list(raw) if isinstance(raw, (list, tuple)) else None
        if items is not None and any(v is None for v in items):
            raise ValueError(f"sweep: the axis `{n}` has None at position {[v is None for v in items].index(True)}")
        a = np.asarray(raw, dtype=float)
        if a.ndim > 1:
            raise ValueError(f"sweep: the values of `{n}` must be a 1-D sequence, not an array of shape {a.shape}")
        a = np.atleast_1d(a)
        if a.size == 0:
            raise ValueError(f"sweep: the axis `{n}` has no values")
        axes.append([float(v) for v in a])
    return names, axes


def _point_values(axes: list[list[float]], index: int) -> list[float]:
    out = [0.0] * len(axes)
    for i in range(len(axes) - 1, -1, -1):
        out[i] = axes[i][index % len(axes[i])]
        index //= len(axes[i])
    return out


def _solve_chunk(args: tuple) -> list:
    """One chunk of a sweep on a Dask worker: its points in order, each from the last
    converged one (module level, so that workers can import it)."""
    name, text, fmt, base, names, points, warm_start, worker, schedule, settings = args
    return list(_native.solve_points(name, text, fmt, base, names, points, warm_start, worker, schedule, **settings))


def sweep(
    problem: Problem,
    values: Mapping[str, Sequence[float]],
    *,
    workers: int = 0,
    warm_start: bool = True,
    client: Any = None,
    chunks: Optional[int] = None,
    schedule: Optional[str] = None,
    **settings: Any,
) -> SweepResult:
    """Solves every combination of ``values`` (``{name: values}``; a name is a constant of
    the problem, ``x_0`` / ``x_f`` of a state with a fixed end, or a fixed ``tf``).

    The points are visited so that consecutive ones are neighbours, cut into contiguous
    chunks, and each chunk solved in order, every point from the last solution its chunk
    converged (``warm_start``; a point whose guess fails falls back to the continuation).
    A point that fails is recorded with its status and never stops the others.

    Without ``client`` the chunks run on ``workers`` threads of this process (0: one per
    core). With a ``dask.distributed`` ``client`` they run as Dask tasks, ``chunks`` of
    them (default: the cluster's thread count), each on one worker thread.
    ``settings`` and ``schedule`` are as for :func:`solve`.
    """
    name, text, fmt, base = _source(problem)
    _check_schedule(schedule)
    names, axes = _grid(values)
    if not isinstance(workers, int) or workers < 0:
        raise ValueError(f"sweep: workers must be a whole number >= 0 (0: one per core), not {workers!r}")
    if client is None:
        results, used, wall = _native.sweep(name, text, fmt, base, list(zip(names, axes)), workers, warm_start, schedule, **settings)
        return SweepResult(dict(zip(names, axes)), results, used, wall)
    import time

    # Everything a worker would refuse is refused here, before any task is submitted.
    _native.check_sweep(name, text, fmt, base, list(zip(names, axes)), schedule, **settings)
    order = _native.sweep_order([len(a) for a in axes])
    if chunks is None:
        chunks = max(1, sum(client.nthreads().values()))
    chunks = max(1, min(int(chunks), len(order)))
    size = -(-len(order) // chunks)
    parts = [order[i : i + size] for i in range(0, len(order), size)]
    tasks = [
        (name, text, fmt, base, names, [(i, _point_values(axes, i)) for i in part], warm_start, w, schedule, dict(settings))
        for w, part in enumerate(parts)
    ]
    start = time.perf_counter()
    futures = client.map(_solve_chunk, tasks, pure=False)
    results = [r for part in client.gather(futures) for r in part]
    return SweepResult(dict(zip(names, axes)), results, len(parts), time.perf_counter() - start)
