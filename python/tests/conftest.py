"""Shared fixtures: the repository's examples, and the `pontryagin` binary the CLI
comparisons run (built by `cargo build --release` when it is not there yet)."""

import os
import pathlib
import subprocess
try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # Python 3.9, 3.10: the same module from PyPI
    import tomli as tomllib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


@pytest.fixture(scope="module")
def cli() -> pathlib.Path:
    """The release binary of this checkout."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "pontryagin"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "pontryagin"], cwd=REPO, check=True)
    return exe


def one_link_with_speed_limit() -> dict:
    """examples/one_link.toml as a dict, with its speed limit as the constant `x2max`."""
    with open(EXAMPLES / "one_link.toml", "rb") as f:
        problem = tomllib.load(f)
    (speed,) = problem["state_constraint"]
    assert speed["constraint"] == "x2 <= 0.4"
    speed["constraint"] = "x2 <= x2max"
    problem["constants"]["x2max"] = 0.4
    return problem
