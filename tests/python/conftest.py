"""Shared fixtures: the packaged FMUs in target/fmu/ (built with scripts/build_fmus.sh if missing)."""

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

import fmuio  # noqa: E402


@pytest.fixture(scope="session")
def fmus():
    fmuio.build_fmus()
    return {"ctrl": fmuio.CTRL_FMU, "plant": fmuio.PLANT_FMU}


@pytest.fixture(scope="session")
def ctrl_fmu(fmus):
    return fmus["ctrl"]


@pytest.fixture(scope="session")
def plant_fmu(fmus):
    return fmus["plant"]
