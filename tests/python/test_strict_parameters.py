"""A strict importer's check of each packaged FMU (both editions of both models), through fmpy's
FMU2Slave/FMU3Slave and nothing of ours: in Initialization Mode, every parameter and input
(not calculated parameters, outputs, locals, constants or the independent variable) is set to a
new valid value (inside its min/max, different from the current one, an item for an
Enumeration) and must read back as that value, while every other parameter and input reads
back unchanged. Calculated parameters and outputs may change.

It is what FMI 2.0 section 2.2.7 promises a tool that sets each parameter on its own: two
parameters are two values. An FMU with an alias set of two parameters (the Integer alias
``law_int`` of the Enumeration ``law`` that this project's controller had) fails it: setting
one changes the other.
"""

import shutil
import tempfile

import fmpy
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import read_model_description

REAL = ("Real", "Float64")
INTEGER = ("Integer", "Int32")


def _num(x):
    return None if x is None else float(x)


def new_value(v, current):
    """A valid value of variable ``v`` other than ``current``."""
    if v.type == "Boolean":
        return not current
    if v.type == "String":
        return current + "_x"
    if v.type == "Enumeration":
        items = [int(i.value) for i in v.declaredType.items]
        lo, hi = _num(v.min), _num(v.max)
        items = [i for i in items if (lo is None or i >= lo) and (hi is None or i <= hi)]
        return next(i for i in items if i != current)
    lo, hi = _num(v.min), _num(v.max)
    if v.type in INTEGER:
        up = current + 1
        return up if hi is None or up <= hi else current - 1
    # Real: halfway to a bound, or a step of 10 % (+1 at 0) where there is none
    if hi is not None and current < hi:
        x = current + 0.5 * (hi - current) if lo is None or current >= lo else hi
    elif lo is not None and current > lo:
        x = current - 0.5 * (current - lo)
    else:
        x = current + 0.1 * abs(current) + 1.0
    assert x != current and (lo is None or x >= lo) and (hi is None or x <= hi), (v.name, x)
    return x


class Strict:
    """One instance of the FMU at ``path`` in Initialization Mode, with typed get/set by
    variable."""

    def __init__(self, path):
        self.md = read_model_description(str(path))
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        self.dir = fmpy.extract(str(path), unzipdir=tempfile.mkdtemp(prefix="strict_"))
        make = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = make(guid=self.md.guid, unzipDirectory=self.dir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="strict")
        self.fmu.instantiate()
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()

    def _fns(self, v):
        f = self.fmu
        if v.type in REAL:
            return (f.getFloat64, f.setFloat64) if self.fmi3 else (f.getReal, f.setReal)
        if v.type in INTEGER:
            return (f.getInt32, f.setInt32) if self.fmi3 else (f.getInteger, f.setInteger)
        if v.type == "Enumeration":
            return (f.getInt64, f.setInt64) if self.fmi3 else (f.getInteger, f.setInteger)
        if v.type == "Boolean":
            return f.getBoolean, f.setBoolean
        return f.getString, f.setString

    def get(self, v):
        x = self._fns(v)[0]([v.valueReference])[0]
        return x.decode() if isinstance(x, bytes) else x

    def set(self, v, x):
        self._fns(v)[1]([v.valueReference], [x.encode() if isinstance(x, str) else x])

    def close(self):
        self.fmu.freeInstance()
        self.fmu.freeLibrary()
        shutil.rmtree(self.dir, ignore_errors=True)


def settable(md):
    return [v for v in md.modelVariables
            if v.causality in ("parameter", "input") and v.variability != "constant"]


def strict_check(path):
    """The failures of the check on the FMU at ``path``: one line per variable that did not
    read back its new value and per other variable that changed."""
    s = Strict(path)
    try:
        vars_ = settable(s.md)
        assert vars_, f"{path}: no parameter or input"
        expected = {v.name: s.get(v) for v in vars_}
        failures = []
        for v in vars_:
            x = new_value(v, expected[v.name])
            s.set(v, x)
            expected[v.name] = x
            if s.get(v) != x:
                failures.append(f"{v.name} set to {x!r} reads back {s.get(v)!r}")
            for w in vars_:
                got = s.get(w)
                if got != expected[w.name]:
                    failures.append(f"setting {v.name} = {x!r} changed {w.name}: {expected[w.name]!r} -> {got!r}")
                    expected[w.name] = got
        return len(vars_), failures
    finally:
        s.close()


@pytest.mark.parametrize("edition", ["2.0", "3.0"])
@pytest.mark.parametrize("which", ["ctrl", "plant"])
def test_each_parameter_and_input_is_its_own_value(fmus, fmus3, which, edition):
    path = (fmus if edition == "2.0" else fmus3)[which]
    n, failures = strict_check(path)
    assert not failures, f"{path}: {len(failures)} failures over {n} variables:\n" + "\n".join(failures)
    assert n >= (20 if which == "ctrl" else 50), n
