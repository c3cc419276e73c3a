"""Shared fixtures of the Python tests (run by ctest with PYTHONPATH=BUILD/python)."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("SLGP_BUILD_DIR", ROOT / "build"))
if str(BUILD / "python") not in sys.path:
    sys.path.insert(0, str(BUILD / "python"))

import slgp  # noqa: E402


@pytest.fixture(scope="session")
def models():
    return slgp.Models.bundled()


@pytest.fixture(scope="session")
def colordoor():
    return slgp.Maze.bundled("colordoor")


@pytest.fixture(scope="session")
def slgp_program():
    program = BUILD / "app" / "slgp"
    if not program.exists():
        pytest.skip(f"{program} is not built")
    return program


def run_program(program, *args):
    """The `slgp` program's stdout (JSON commands), failing the test on a non-zero exit."""
    done = subprocess.run([str(program), *map(str, args)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert done.returncode in (0, 3), done.stderr
    return done.stdout


def small(planner, samples=64, horizon=10, iterations=2):
    planner.params.update({"samples": samples, "elites": 8, "horizon": horizon, "iterations": iterations})
    return planner
