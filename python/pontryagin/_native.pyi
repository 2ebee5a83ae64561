"""Type stubs of the extension module (python/src/lib.rs); use the package's functions."""

from typing import Any, Optional

SETTINGS: list[str]

class ProblemError(ValueError): ...
class SolverError(RuntimeError): ...

def solve(
    name: str,
    text: str,
    format: str,
    base: Optional[str],
    schedule_name: Optional[str] = None,
    guess: Any = None,
    **kwargs: Any,
) -> dict[str, Any]: ...
def solve_bvp(
    name: str,
    text: str,
    mesh: Optional[list[float]] = None,
    y: Optional[list[list[float]]] = None,
    p: Optional[list[float]] = None,
    tol: Optional[float] = None,
    bc_tol: Optional[float] = None,
    max_nodes: Optional[int] = None,
) -> dict[str, Any]: ...
def derive(name: str, text: str, format: str, latex: bool = False, homotopy: bool = False) -> str: ...
def sweep_order(sizes: list[int]) -> list[int]: ...
def sweep(
    name: str,
    text: str,
    format: str,
    base: Optional[str],
    axes: list[tuple[str, list[float]]],
    workers: int = 0,
    warm_start: bool = True,
    schedule_name: Optional[str] = None,
    **kwargs: Any,
) -> tuple[list[tuple[dict[str, Any], Optional[dict[str, Any]]]], int, float]: ...
def solve_points(
    name: str,
    text: str,
    format: str,
    base: Optional[str],
    names: list[str],
    points: list[tuple[int, list[float]]],
    warm_start: bool = True,
    worker: int = 0,
    schedule_name: Optional[str] = None,
    **kwargs: Any,
) -> list[tuple[dict[str, Any], Optional[dict[str, Any]]]]: ...
