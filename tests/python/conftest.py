"""Shared fixtures: the packaged FMUs in target/fmu/ (built with scripts/build_fmus.sh if missing).

The tools under test are the package knuckle_cosim (scripts/knuckle_cosim), installed editable
into the venv by scripts/venv.sh.
"""

import ctypes

import fmpy.fmi2
import pytest
from fmpy.logging import addLoggerProxy

from knuckle_cosim.fmu import build_fmus

# fmpy 0.3.32 keeps one process-wide target for its variadic logger proxy (logging.so,
# addLoggerProxy): simulate_fmu(..., logger=f) points it at f's callback object and never points
# it back, so the next simulate_fmu without a logger calls a freed callback as soon as an FMU
# logs (the container runtime of ClosedLoop.fmu logs at fmi2Instantiate: SIGFPE/SIGSEGV in
# logMessage). Each test gets fmpy's default logger behind the proxy again.
_DEFAULT_LOGGER = fmpy.fmi2.fmi2CallbackLoggerTYPE(fmpy.fmi2.printLogMessage)


@pytest.fixture(autouse=True)
def _fmpy_default_logger_proxy():
    yield
    fmpy.fmi2.defaultCallbacks.logger = _DEFAULT_LOGGER
    addLoggerProxy(ctypes.byref(fmpy.fmi2.defaultCallbacks))


@pytest.fixture(scope="session")
def fmus():
    build_fmus()
    from knuckle_cosim import CTRL_FMU, PLANT_FMU

    return {"ctrl": CTRL_FMU, "plant": PLANT_FMU}


@pytest.fixture(scope="session")
def fmus3(fmus):
    """The FMI 3.0 editions (target/fmu/fmi3/), written by the same build."""
    from knuckle_cosim import CTRL_FMU3, PLANT_FMU3

    return {"ctrl": CTRL_FMU3, "plant": PLANT_FMU3}


@pytest.fixture(scope="session")
def ctrl_fmu(fmus):
    return fmus["ctrl"]


@pytest.fixture(scope="session")
def plant_fmu(fmus):
    return fmus["plant"]
