"""Shared fixtures of the roughtraj pytest suite."""

import os
import pathlib
import shutil

import pytest

import roughtraj as rt

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = REPO / "examples"

CRATER = {
    "kind": "crater",
    "cx": 1.0,
    "cy": 0.5,
    "radius": 4.5,
    "depth": 1.5,
    "rim_height": 0.4,
    "rim_width": 1.0,
}
START = {"x": 0.0, "y": 0.0, "yaw": 0.0, "v": 1.0, "omega": 0.0}
GOAL = {"x": 3.0, "y": 5.0, "yaw": 1.0, "v": 1.0, "omega": 0.0}


@pytest.fixture(scope="session")
def crater():
    return rt.Terrain.from_spec(CRATER)


@pytest.fixture(scope="session")
def rocky7():
    return rt.Vehicle.preset("rocky7")


@pytest.fixture(scope="session")
def planner(crater, rocky7):
    return rt.Planner(crater, rocky7)


@pytest.fixture(scope="session")
def cli():
    """The `roughtraj` binary (`cargo xtask test` sets ROUGHTRAJ_CLI after building it)."""
    path = os.environ.get("ROUGHTRAJ_CLI")
    if path:
        assert pathlib.Path(path).exists(), f"ROUGHTRAJ_CLI={path} does not exist"
        return path
    for candidate in (REPO / "target" / "debug" / "roughtraj", shutil.which("roughtraj")):
        if candidate and pathlib.Path(candidate).exists():
            return str(candidate)
    pytest.skip("the roughtraj CLI is not built: cargo build -p roughtraj-cli (or set ROUGHTRAJ_CLI)")
