"""target/fmu/ClosedLoop.fmu (knuckle_cosim.system.write_container_fmu, made by the FMU Manipulation
Toolbox's container builder, with the container runtime built from its sources by
scripts/build_container.sh): fmpy's validator, fmpy.simulate_fmu with its defaults, and agreement
with our master.

The container is sequential, controller first, at its fixed internal step of 1 ms: the controller
steps with the plant's x of the last point, then the plant with the controller's fresh u, and the
plant is initialized first. That is our master's default Gauss-Seidel scheme call for call, so
the test asks for equality of every double at every communication point (1 ms) of 60 s.
"""

import math
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from knuckle_cosim import cosim, system
from knuckle_cosim.scenarios import SCENARIOS

T = 60.0


@pytest.fixture(scope="module")
def loop_fmu(fmus, tmp_path_factory):
    return system.write_container_fmu(tmp_path_factory.mktemp("loop") / "ClosedLoop.fmu", fmus["ctrl"], fmus["plant"])


def test_contents_and_validator(loop_fmu, fmus):
    assert validate_fmu(str(loop_fmu)) == []
    md = fmpy.read_model_description(str(loop_fmu))
    assert md.coSimulation.modelIdentifier == "ClosedLoop"
    outs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert outs == {f"{c}.{n}" for c, n in system.LOOP_OUTPUTS}
    params = {v.name for v in md.modelVariables if v.causality == "parameter"}
    for c, f in (("controller", fmus["ctrl"]), ("plant", fmus["plant"])):  # every parameter of both
        mine = {f"{c}.{v.name}" for v in fmpy.read_model_description(str(f)).modelVariables
                if v.causality == "parameter"}
        assert mine <= params
    with zipfile.ZipFile(loop_fmu) as z:
        names = set(z.namelist())
        bins = {n: z.read(n) for n in names if n.startswith("binaries/")}
    # the platforms of both nested FMUs that the runtime build has, each our runtime byte for byte
    nested = None
    for f in (fmus["ctrl"], fmus["plant"]):
        with zipfile.ZipFile(f) as z:
            mine = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/") and n.count("/") >= 2}
        nested = mine if nested is None else nested & mine
    ext = system.RUNTIME
    built = {p for p in nested if (system.RUNTIME_DIR / p / f"container.{ext[p]}").is_file()}
    assert "linux64" in built
    assert set(bins) == {f"binaries/{p}/ClosedLoop.{ext[p]}" for p in built}
    for p in built:
        assert bins[f"binaries/{p}/ClosedLoop.{ext[p]}"] == (system.RUNTIME_DIR / p / f"container.{ext[p]}").read_bytes()
    assert "resources/01/binaries/linux64/KnuckleCylinder.so" in names


def test_simulate_fmu_defaults(loop_fmu):
    """fmpy.simulate_fmu with no arguments: the default experiment 0-1000 s, communication step
    from the default experiment (0.1 s, doubled by fmpy to 1.6 s for at most 1000 points). The
    MIT states end 0-8 % above A/Q_max and A_a/Q_max (spec §6.3), the error within +-6 mm."""
    r = fmpy.simulate_fmu(str(loop_fmu))
    assert r["time"][-1] == pytest.approx(1000.0)
    A, A_a, Q = math.pi * 0.15**2 / 4, math.pi * (0.15**2 - 0.10**2) / 4, 40e-3 / 60
    zp, zn = r["controller.z_ff_pos"][-1], r["controller.z_ff_neg"][-1]
    assert 0.0 < zp / (A / Q) - 1 < 0.08
    assert 0.0 < zn / (A_a / Q) - 1 < 0.08
    late = r["time"] >= 800
    assert np.max(np.abs(r["controller.e"][late])) < 6e-3


@pytest.mark.parametrize("scenario", ["nominal", "lab"])
def test_equals_our_master_bitwise(loop_fmu, scenario):
    sc = SCENARIOS[scenario]
    start = {f"controller.{k}": v for k, v in sc["ctrl"].items()}
    start.update({f"plant.{k}": v for k, v in sc["plant"].items()})
    start = {k: (v == "true" if v in ("true", "false") else float(v)) for k, v in start.items()}
    r = fmpy.simulate_fmu(str(loop_fmu), stop_time=T, output_interval=1e-3, start_values=start)
    gs = cosim.run_closed_loop(sc["ctrl"], sc["plant"], t_end=T, h=1e-3, stop_time=T)
    assert len(r) == len(gs.t)
    assert np.allclose(r["time"], gs.t, rtol=0, atol=1e-9)
    for name in ("plant.x", "plant.v", "plant.p_A", "plant.p_B", "controller.e", "controller.u",
                 "controller.z_ff_pos", "controller.z_ff_neg", "controller.u_ff"):
        c, n = name.split(".")
        ours = (gs.plant if c == "plant" else gs.ctrl)[n]
        assert np.array_equal(r[name], ours), f"{name}: max diff {np.max(np.abs(r[name] - ours))}"
    # our Jacobi loop (one step of command delay) is another loop: a few hundredths of a mm
    jac = cosim.run_closed_loop(sc["ctrl"], sc["plant"], t_end=T, h=1e-3, scheme="jacobi", stop_time=T)
    assert 1e-7 < np.max(np.abs(r["plant.x"] - jac.plant["x"])) < 2e-4


@pytest.mark.parametrize("name, value", [("controller.kp", 2.0), ("plant.K_in", 0.5)])
def test_parameters_reach_the_components(loop_fmu, name, value):
    """A container parameter is passed on to its component: over the first retraction (2-10 s) a
    lower feedback gain, or a smaller in-stroke flow gain K_in (spec §4.5: it scales k_PB, the
    flow while retracting), changes the stroke by more than a millimetre."""
    a = fmpy.simulate_fmu(str(loop_fmu), stop_time=10.0, output_interval=1e-2)
    b = fmpy.simulate_fmu(str(loop_fmu), stop_time=10.0, output_interval=1e-2, start_values={name: value})
    assert np.max(np.abs(a["plant.x"] - b["plant.x"])) > 1e-3


@pytest.mark.parametrize("law", ["fixed", "sign_sign_differential"])
def test_law_as_integer(loop_fmu, law):
    """The controller's law (an FMI 2 enumeration) is the container's Integer parameter
    controller.law (the toolbox maps enumerations to the Integer that FMI 2.0 sets them with); set
    to an item's value it runs that law, equal to our master."""
    md = fmpy.read_model_description(str(loop_fmu))
    var = next(v for v in md.modelVariables if v.name == "controller.law")
    assert var.type == "Integer"
    value = {"fixed": 1, "sign_sign_differential": 5}[law]
    r = fmpy.simulate_fmu(str(loop_fmu), stop_time=20.0, output_interval=1e-3, start_values={"controller.law": value})
    gs = cosim.run_closed_loop({"law": law}, {}, t_end=20.0, h=1e-3, stop_time=20.0)
    assert np.array_equal(r["plant.x"], gs.plant["x"])
    assert (np.ptp(r["controller.z_ff_pos"]) == 0.0) == (law == "fixed")
