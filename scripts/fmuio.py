"""Small helpers around fmpy's FMU2Slave shared by the runner, the scenarios and the tests.

* where the FMUs are (``target/fmu/``), and building them if asked;
* loading an FMU into an ``FMU2Slave`` with value references looked up by name from its
  ``modelDescription.xml`` (never hard-coded);
* setting parameters from ``name=value`` strings with the type taken from the model description
  (Real, Integer, Enumeration by number or item name, Boolean);
* raw ctypes entry points (``fmi2GetReal`` etc. with ``c_void_p`` arguments) so that a master loop
  can pass plain integer addresses into preallocated numpy arrays without per-step allocations.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description

REPO = Path(__file__).resolve().parent.parent
FMU_DIR = REPO / "target" / "fmu"
CTRL_FMU = FMU_DIR / "AdaptiveFeedforward.fmu"
PLANT_FMU = FMU_DIR / "KnuckleCylinder.fmu"

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = range(5)


def build_fmus(force: bool = False) -> None:
    """Run scripts/build_fmus.sh unless both FMUs exist (or always with ``force``)."""
    if not force and CTRL_FMU.is_file() and PLANT_FMU.is_file():
        return
    script = REPO / "scripts" / "build_fmus.sh"
    if not script.is_file():
        raise FileNotFoundError(f"{script} is missing: cannot build the FMUs")
    subprocess.run(["bash", str(script)], cwd=REPO, check=True)
    for f in (CTRL_FMU, PLANT_FMU):
        if not f.is_file():
            raise FileNotFoundError(f"{f} was not produced by {script}")


def parse_value(var, text):
    """Convert ``text`` (str, or an already typed value) to the Python value for ``var``."""
    t = var.type
    if t == "Real":
        return float(text)
    if t == "Boolean":
        if isinstance(text, bool):
            return text
        s = str(text).strip().lower()
        if s in ("1", "true", "yes", "on"):
            return True
        if s in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"{var.name}: not a Boolean: {text!r}")
    if t == "Enumeration":
        if isinstance(text, int):
            return text
        s = str(text).strip()
        try:
            return int(s)
        except ValueError:
            pass
        items = var.declaredType.items if var.declaredType is not None else []
        for k, item in enumerate(items):
            if item.name == s:
                # FMI 2: the items are numbered by their value attribute, else 1, 2, ...
                return int(item.value) if item.value is not None else k + 1
        raise ValueError(f"{var.name}: no enumeration item {s!r} (items: {[i.name for i in items]})")
    if t == "Integer":
        return int(text)
    if t == "String":
        return str(text)
    raise ValueError(f"{var.name}: unsupported type {t}")


def parse_assignments(items) -> dict:
    """['law=4', 'K_out=0.88'] -> {'law': '4', 'K_out': '0.88'} (values stay strings)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ValueError(f"expected name=value, got {it!r}")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def input_signal(fmu_path, times, **columns):
    """Structured input array for fmpy.simulate_fmu with every input of the FMU: the given
    columns (arrays over ``times`` or scalars), the other inputs at their start values."""
    import numpy as np

    md = read_model_description(str(fmu_path))
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    unknown = set(columns) - {v.name for v in inputs}
    if unknown:
        raise KeyError(f"{md.modelName} has no inputs {sorted(unknown)}")
    times = np.asarray(times, dtype=float)
    dtype = [("time", np.float64)] + [(v.name, np.float64) for v in inputs]
    sig = np.zeros(len(times), dtype=dtype)
    sig["time"] = times
    for v in inputs:
        sig[v.name] = columns[v.name] if v.name in columns else float(v.start)
    return sig


def _raw(dll, name, argtypes, restype=ctypes.c_int):
    # dll[name] makes a new function object, so fmpy's own argtypes on dll.name stay untouched.
    f = dll[name]
    f.argtypes = argtypes
    f.restype = restype
    return f


class Slave:
    """One instantiated co-simulation FMU with by-name access and raw fast calls."""

    def __init__(self, fmu_path, instance_name=None, unzipdir=None, logging_on=False):
        self.path = Path(fmu_path)
        if not self.path.is_file():
            raise FileNotFoundError(f"FMU not found: {self.path}")
        self.md = read_model_description(str(self.path))
        self._own_dir = unzipdir is None
        self.unzipdir = fmpy.extract(str(self.path), unzipdir=unzipdir or tempfile.mkdtemp(prefix="fmu_"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name or self.md.coSimulation.modelIdentifier,
        )
        self.fmu.instantiate(loggingOn=logging_on)
        vp, sz, cd, ci = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double, ctypes.c_int
        dll = self.fmu.dll
        self.c_get_real = _raw(dll, "fmi2GetReal", [vp, vp, sz, vp])
        self.c_set_real = _raw(dll, "fmi2SetReal", [vp, vp, sz, vp])
        self.c_do_step = _raw(dll, "fmi2DoStep", [vp, cd, cd, ci])
        self.component = self.fmu.component

    # -- names and value references -------------------------------------------------------
    def var(self, name):
        try:
            return self.vars[name]
        except KeyError:
            raise KeyError(f"{self.md.modelName}: no variable named {name!r}") from None

    def vr(self, name) -> int:
        return self.var(name).valueReference

    def vr_array(self, names):
        """A ctypes array of the value references of ``names`` (kept alive by the caller)."""
        return (ctypes.c_uint * len(names))(*[self.vr(n) for n in names])

    def names(self, causality=None):
        return [v.name for v in self.md.modelVariables if causality is None or v.causality == causality]

    def start(self, name):
        v = self.var(name)
        return None if v.start is None else parse_value(v, v.start)

    # -- typed get/set by name ------------------------------------------------------------
    def set(self, name, value):
        v = self.var(name)
        val = parse_value(v, value)
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [val])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger([v.valueReference], [val])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [val])
        else:
            self.fmu.setString([v.valueReference], [val])

    def get(self, name):
        v = self.var(name)
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type in ("Integer", "Enumeration"):
            return self.fmu.getInteger([v.valueReference])[0]
        if v.type == "Boolean":
            return bool(self.fmu.getBoolean([v.valueReference])[0])
        return self.fmu.getString([v.valueReference])[0]

    def set_many(self, assignments: dict, inputs_too=True):
        """Set parameters (before initialization) from a name -> value dict.

        Inputs are also accepted (they are settable in initialization mode); calculated
        parameters and outputs are refused with a clear message.
        """
        for name, value in assignments.items():
            v = self.var(name)
            if v.causality == "parameter" or (inputs_too and v.causality == "input"):
                self.set(name, value)
            else:
                raise ValueError(f"{self.md.modelName}.{name} has causality {v.causality}: cannot be set")

    # -- life cycle -----------------------------------------------------------------------
    def initialize(self, t0=0.0, t_end=None, params=None, inputs=None):
        """setupExperiment, parameters, enter/exit initialization mode with ``inputs`` set."""
        params = dict(params or {})
        pre = {k: v for k, v in params.items() if self.var(k).causality == "parameter"}
        late = {k: v for k, v in params.items() if k not in pre}
        self.fmu.setupExperiment(startTime=t0, stopTime=t_end)
        self.set_many(pre, inputs_too=False)
        self.fmu.enterInitializationMode()
        self.set_many(late)
        for k, v in (inputs or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()  # fmpy also unloads the library here
        except Exception:
            pass
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def check(status: int, what: str):
    if status > FMI2_WARNING:
        raise RuntimeError(f"{what} returned status {status}")


def env_cpu_count() -> int:
    return max(1, min(2, os.cpu_count() or 1))
