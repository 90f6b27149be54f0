"""The closed loop in libcosim (libcosimpy) and in Ecos (ecospy), each control law selected through
the controller's Integer parameter ``law_int`` (both engines skip FMI 2.0 Enumeration variables,
so ``law`` stays at its default; ``law_int`` = 1..5 overrides it), against our fmpy master with the same law, step (1 ms) and scenario
(the FMUs' defaults), Jacobi coupling like both engines (knuckle_cosim.importers).

30 s: three reversals of the reference, and every pair of laws differs by at least 6 mm in x
over it (measured: fixed/mit 78 mm, sign_sign/sign_sign_differential 6.0 mm), so a run whose
law was not selected (the default mit_differential) is far outside the tolerance. Measured
agreement: max |dx| 3e-15 m (libcosim) and 3e-13 m (Ecos), max |du| 2e-14 and 3e-12.
"""

import platform
import sys

import numpy as np
import pytest

from knuckle_cosim import cosim, importers

T = 30.0
H = 1e-3
EVERY = 10  # compare every 10 ms
LAWS = ["fixed", "mit", "sign_sign", "mit_differential", "sign_sign_differential"]
TOL_X = 1e-12  # m
TOL_U = 1e-11

# libcosimpy 0.0.6 and ecospy 0.7.2 ship binaries for x86_64 Linux and Windows only; there
# scripts/requirements.txt installs them, and a failing import is a failure.
if not (platform.machine().lower() in ("x86_64", "amd64") and sys.platform in ("linux", "win32")):
    pytest.skip(f"libcosimpy/ecospy have no binaries for {sys.platform} {platform.machine()}",
                allow_module_level=True)


@pytest.fixture(scope="module")
def reference(fmus):
    """Our fmpy master, Jacobi, each law: x and the controller outputs at the compared times."""
    out = {}
    for law in LAWS:
        r = cosim.run_closed_loop({"law": law}, t_end=T, h=H, scheme="jacobi",
                                  ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"])
        out[law] = {k: r[k][EVERY::EVERY] for k in ("t", "x") + importers.CTRL_OUT}
    return out


def test_the_laws_differ(reference):
    """The comparison can tell the laws apart: any two differ by far more than the tolerance."""
    for i, a in enumerate(LAWS):
        for b in LAWS[i + 1:]:
            d = np.max(np.abs(reference[a]["x"] - reference[b]["x"]))
            assert d > 1e-3, f"{a} vs {b}: max |dx| = {d:.3g} m"


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
@pytest.mark.parametrize("law", LAWS)
def test_engine_runs_the_selected_law_like_fmpy(engine, law, reference, fmus):
    run = importers.run_libcosim if engine == "libcosim" else importers.run_ecos
    got = run(law, T, H, every=EVERY, ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"])
    ref = reference[law]
    assert got["law"] == importers.law_value(law, fmus["ctrl"]) == LAWS.index(law) + 1
    assert got["law_in_use"] == got["law"], f"{engine} reads back law_in_use = {got['law_in_use']}"
    np.testing.assert_allclose(got["t"], ref["t"], rtol=0, atol=1e-12)
    dx = np.max(np.abs(got["x"] - ref["x"]))
    du = np.max(np.abs(got["u"] - ref["u"]))
    print(f"{engine} {law}: max |dx| = {dx:.2g} m, max |du| = {du:.2g}")
    assert dx < TOL_X, f"{engine} {law}: max |dx| = {dx:.3g} m"
    for k in importers.CTRL_OUT:
        d = np.max(np.abs(got[k] - ref[k]))
        assert d < TOL_U * max(1.0, np.max(np.abs(ref[k]))), f"{engine} {law}: max |d{k}| = {d:.3g}"
