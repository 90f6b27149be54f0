"""The closed loop in two other co-simulation engines: libcosim (PyPI ``libcosimpy``, the engine of
the Open Simulation Platform) and Ecos (PyPI ``ecospy``), with the control law chosen through
the controller's Integer parameter ``law_int`` (both engines skip FMI 2.0 Enumeration variables,
so they cannot set ``law``): 0, its default, follows ``law``; 1..5 select that law, overriding
``law``. The calculated parameter ``law_in_use`` reports the law that runs.

Both engines run the FMI 2.0 co-simulation FMUs at a fixed step ``h``: every step both FMUs
take their inputs from the other's outputs at the start of the step, then step (a Jacobi
scheme). So a run here is compared with ``cosim.run_closed_loop(scheme="jacobi")`` of the same
law, step and scenario (the FMUs' default parameters).

Each runner returns ``{"t", "x", "u", "z_ff_pos", "z_ff_neg"}`` sampled every ``every`` steps
(t = every*h, 2*every*h, ..., t_end: the values after those steps), the value of ``law_int``
read back after the run (``"law"``) and the law the controller reports in use
(``"law_in_use"``).

Ecos's shared library needs ``libtbb.so.12``: the PyPI package ``tbb`` installs it into the
venv's ``lib/``, which is not on the loader's path, so it is loaded first (``_load_tbb``).
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np
from fmpy.model_description import read_model_description

from . import CTRL_FMU, PLANT_FMU
from .errors import RunError, UserError
from .fmu import _items

CTRL_OUT = ("u", "z_ff_pos", "z_ff_neg")
LAW_INT = "law_int"
LAW_IN_USE = "law_in_use"


def law_value(law: str, ctrl_fmu=CTRL_FMU) -> int:
    """The Integer value of the ControlLaw item ``law`` (from the model description)."""
    md = read_model_description(str(ctrl_fmu))
    items = dict(_items(next(v for v in md.modelVariables if v.name == "law")))
    if law not in items:
        raise UserError(f"law = {law!r}: allowed: {', '.join(items)}")
    return items[law]


def _result(t, x, outs, law, in_use):
    return {"t": np.asarray(t), "x": np.asarray(x),
            **{k: np.asarray(v) for k, v in zip(CTRL_OUT, outs)}, "law": law, "law_in_use": in_use}


def _steps(t_end, h, every):
    n = int(round(t_end / h))
    if every < 1 or n < every or n % every:
        raise UserError(f"t_end = {t_end} s is not a positive multiple of {every} steps of {h} s")
    return n // every


def run_libcosim(law: str, t_end: float, h: float = 1e-3, every: int = 1, ctrl_fmu=CTRL_FMU,
                 plant_fmu=PLANT_FMU):
    """The loop in libcosim: CosimExecution with a fixed step, the two FMUs as local slaves,
    plant.x -> controller.x and controller.u -> plant.u, ``law_int`` as an integer initial value."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    step_ns = int(round(h * 1e9))
    n = _steps(t_end, h, every)
    ex = CosimExecution.from_step_size(step_ns)
    ci = ex.add_local_slave(CosimLocalSlave(str(ctrl_fmu), "controller"))
    pi = ex.add_local_slave(CosimLocalSlave(str(plant_fmu), "plant"))
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(ci)}
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(pi)}
    if LAW_INT not in cv:
        raise RunError(f"libcosim does not list {LAW_INT} of {Path(ctrl_fmu).name}")
    law_int = law_value(law, ctrl_fmu)
    if not ex.integer_initial_value(ci, cv[LAW_INT], law_int):
        raise RunError(f"libcosim refused {LAW_INT} = {law_int}")
    ex.connect_real_variables(pi, pv["x"], ci, cv["x"])
    ex.connect_real_variables(ci, cv["u"], pi, pv["u"])
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    t, x, outs = [], [], []
    out_vrs = [cv[k] for k in CTRL_OUT]
    for i in range(1, n + 1):
        if not ex.step(every):
            raise RunError(f"libcosim failed in the {every} steps before t = {i * every * h:g} s")
        t.append(i * every * h)
        x.append(obs.last_real_values(pi, [pv["x"]])[0])
        outs.append(obs.last_real_values(ci, out_vrs))
    got, in_use = obs.last_integer_values(ci, [cv[LAW_INT], cv[LAW_IN_USE]])
    return _result(t, x, np.array(outs).T, got, in_use)


def _load_tbb():
    """Load the venv's libtbb.so.12 (PyPI ``tbb``) so that Ecos's library finds it."""
    for d in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        p = d / "libtbb.so.12"
        if p.exists():
            ctypes.CDLL(str(p), mode=ctypes.RTLD_GLOBAL)
            return


def run_ecos(law: str, t_end: float, h: float = 1e-3, every: int = 1, ctrl_fmu=CTRL_FMU,
             plant_fmu=PLANT_FMU):
    """The loop in Ecos: a simulation structure with the two FMUs, real connections
    plant::x -> controller::x and controller::u -> plant::u, and a parameter set with
    ``controller::law_int``."""
    if sys.platform.startswith("linux"):
        _load_tbb()
    from ecospy import EcosSimulation, EcosSimulationStructure

    n = _steps(t_end, h, every)
    value = law_value(law, ctrl_fmu)
    with EcosSimulationStructure() as ss:
        ss.add_model("controller", str(ctrl_fmu))
        ss.add_model("plant", str(plant_fmu))
        ss.make_real_connection("plant::x", "controller::x")
        ss.make_real_connection("controller::u", "plant::u")
        ss.add_parameter_set("law", {f"controller::{LAW_INT}": value})
        with EcosSimulation(structure=ss, step_size=h) as sim:
            sim.init(parameter_set="law")
            t, x, outs = [], [], []
            for i in range(1, n + 1):
                sim.step(every)
                t.append(i * every * h)
                x.append(sim.get_real("plant::x"))
                outs.append([sim.get_real(f"controller::{k}") for k in CTRL_OUT])
            got = sim.get_integer(f"controller::{LAW_INT}")
            in_use = sim.get_integer(f"controller::{LAW_IN_USE}")
            sim.terminate()
    return _result(t, x, np.array(outs).T, got, in_use)
