"""target/ssp/ClosedLoop.ssp (knuckle_cosim.system.write_ssp): structure, SSP 1.0 schema validity,
parameter sets taken from knuckle_cosim.scenarios, and a run in fmpy's SSP master against ours.

fmpy's master (fmpy.ssp.simulation.simulate_ssp) steps every component with the connector values
of the previous communication point and only then copies outputs to inputs: Jacobi coupling, the
plant gets the command of the previous sample (one step of delay, as our ``scheme="jacobi"``).
It also starts every connector at 0 instead of the outputs after initialization, so the
controller's first sample sees x = 0 (e = 0.52 m, u = 1) and the plant gets u = 1 over its
second step. With the plant's default start (at rest, counterbalance valves closed) that only
moves the spool to 1.2 % and back, with no flow; it has decayed below 1e-12 before the reference
starts to move at 2 s. Measured over 6 s at 1 ms: fmpy vs our Jacobi 6e-15 m in x, vs our
Gauss-Seidel 1.3e-5 m (the one step of delay while the reference moves at 30 mm/s).
"""

import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv
from lxml import etree

from knuckle_cosim import cosim, system
from knuckle_cosim.scenarios import SCENARIOS
from knuckle_cosim.fmu import Slave

T = 6.0  # 2 s hold, then 4 s of the retraction at up to 30 mm/s
H = 1e-3


@pytest.fixture(scope="module")
def ssp(fmus, tmp_path_factory):
    return system.write_ssp(tmp_path_factory.mktemp("ssp") / "ClosedLoop.ssp", fmus["ctrl"], fmus["plant"])


@pytest.fixture(scope="module")
def master():
    out = {}
    for sc in ("nominal", "lab"):
        for scheme in ("jacobi", "gauss-seidel"):
            p = SCENARIOS[sc]
            out[sc, scheme] = cosim.run_closed_loop(p["ctrl"], p["plant"], t_end=T, h=H, scheme=scheme,
                                                    stop_time=1000.0)
    return out


def fmpy_run(path, variant):
    """simulate_ssp reads only SystemStructure.ssd and applies only the parameter set it is given,
    not the SSD's ParameterBindings: the variant's set is passed explicitly (none for nominal,
    whose set holds the FMUs' start values, see test_parameter_sets)."""
    ps = None if variant == "nominal" else read_ssv(str(path), resource=system.VARIANTS[variant][1])
    return simulate_ssp(str(path), stop_time=T, step_size=H, parameter_set=ps)


def test_members_and_schema(ssp):
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
    assert names == {"SystemStructure.ssd", "ClosedLoop_lab.ssd", "resources/nominal.ssv", "resources/lab.ssv",
                     "resources/AdaptiveFeedforward.fmu", "resources/KnuckleCylinder.fmu"}
    errors = system.validate_ssp(ssp)
    assert set(errors) == {"SystemStructure.ssd", "ClosedLoop_lab.ssd", "resources/nominal.ssv", "resources/lab.ssv"}
    assert all(v == [] for v in errors.values()), errors
    read_ssd(str(ssp), validate=True)  # fmpy's own reader and schema check of the default SSD


def test_schema_check_bites(ssp):
    """The same validator rejects a document with a child out of order and a missing version."""
    with zipfile.ZipFile(ssp) as z:
        doc = etree.fromstring(z.read("SystemStructure.ssd"))
    del doc.attrib["version"]
    assert system.schema_errors(etree.tostring(doc), "SystemStructureDescription.xsd")
    with zipfile.ZipFile(ssp) as z:
        doc = etree.fromstring(z.read("ClosedLoop_lab.ssd"))
    sysel = doc.find("ssd:System", system.NS)
    sysel.append(sysel.find("ssd:ParameterBindings", system.NS))  # after Connections: not allowed
    assert system.schema_errors(etree.tostring(doc), "SystemStructureDescription.xsd")


@pytest.mark.parametrize("variant", ["nominal", "lab"])
def test_structure(ssp, variant, ctrl_fmu, plant_fmu):
    ssd_name, ssv_name, _ = system.VARIANTS[variant]
    with zipfile.ZipFile(ssp) as z:
        doc = etree.fromstring(z.read(ssd_name))
    ns = system.NS
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in doc.iterfind(".//ssd:Connection", ns)}
    assert conns == {("plant", "x", "controller", "x"), ("controller", "u", "plant", "u")}
    comps = {c.get("name"): c for c in doc.iterfind(".//ssd:Component", ns)}
    assert {n: c.get("source") for n, c in comps.items()} == {
        "controller": "resources/AdaptiveFeedforward.fmu", "plant": "resources/KnuckleCylinder.fmu"}
    for name, fmu, connected in (("controller", ctrl_fmu, {"x"}), ("plant", plant_fmu, {"u"})):
        with Slave(fmu) as s:
            want = {(v.name, v.causality, v.unit) for v in s.md.modelVariables
                    if v.causality == "output" or v.name in connected}
        got = {(c.get("name"), c.get("kind"), c.find("ssc:Real", ns).get("unit"))
               for c in comps[name].iterfind("ssd:Connectors/ssd:Connector", ns)}
        assert got == want
    de = doc.find("ssd:DefaultExperiment", ns)
    assert (float(de.get("startTime")), float(de.get("stopTime"))) == (0.0, 1000.0)
    binding = doc.find("ssd:System/ssd:ParameterBindings/ssd:ParameterBinding", ns)
    assert binding.get("source") == ssv_name


def _ssv_values(ssp, variant):
    ps = read_ssv(str(ssp), resource=system.VARIANTS[variant][1])
    return {p.name: (p.type, p.value) for p in ps.parameters}


def test_parameter_sets(ssp, ctrl_fmu, plant_fmu):
    """lab = SCENARIOS['lab'] (typed), nominal = the start values of the same parameters."""
    lab, nom = _ssv_values(ssp, "lab"), _ssv_values(ssp, "nominal")
    assert set(lab) == set(nom) == {f"controller.{k}" for k in SCENARIOS["lab"]["ctrl"]} | {
        f"plant.{k}" for k in SCENARIOS["lab"]["plant"]}
    for comp, key, fmu in (("controller", "ctrl", ctrl_fmu), ("plant", "plant", plant_fmu)):
        with Slave(fmu) as s:
            for k, text in SCENARIOS["lab"][key].items():
                v = s.var(k)
                t, val = lab[f"{comp}.{k}"]
                t0, val0 = nom[f"{comp}.{k}"]
                assert t == t0 == v.type
                if v.type == "Real":
                    assert float(val) == float(text)
                    assert float(val0) == float(v.start)
                else:
                    assert val == text.lower() and val0 == v.start
    # the lab plant and the compensation switch differ from nominal (the controller's default
    # deadband values already are the paper's +0.21/-0.31)
    assert all(lab[k] != nom[k] for k in lab if k.startswith("plant.") or k.endswith("compensation"))


@pytest.mark.parametrize("variant", ["nominal", "lab"])
def test_fmpy_runs_the_ssp_like_our_master(ssp, master, variant):
    r = fmpy_run(ssp, variant)
    # row k of fmpy's result: connector values after the step from t_k (= our record row k+1)
    assert np.allclose(r["time"], np.arange(len(r)) * H)
    jac, gs = master[variant, "jacobi"], master[variant, "gauss-seidel"]
    x = r["plant.x"]
    dx_jac = np.max(np.abs(x - jac.plant["x"][1:]))
    dx_gs = np.max(np.abs(x - gs.plant["x"][1:]))
    # same coupling as our Jacobi: equal to rounding (the start kick has died out, see module doc)
    assert dx_jac < 1e-9
    assert np.max(np.abs(r["controller.e"][1:] - jac.ctrl["e"][2:])) < 1e-9
    assert np.max(np.abs(r["controller.z_ff_pos"] - jac.ctrl["z_ff_pos"][1:])) < 1e-9
    # against Gauss-Seidel: one step of command delay while moving at up to 30 mm/s; measured 1.3e-5 m
    assert 1e-7 < dx_gs < 1e-4
    # fmpy's start: the controller's first sample sees the connector's initial 0, not x0
    assert r["controller.e"][0] == pytest.approx(0.52)
    # the reference moved 60 mm and the plant followed it
    assert x[-1] < 0.47 and abs(x[-1] - r["controller.x_ref"][-1]) < 0.06


def test_lab_variant_differs_from_nominal(master):
    """The lab parameters change the loop by far more than the tolerance above (so a parameter
    set that was not applied would fail the comparison)."""
    d = np.max(np.abs(master["lab", "jacobi"].plant["x"] - master["nominal", "jacobi"].plant["x"]))
    assert d > 1e-3


def test_wrong_connection_fails_the_comparison(fmus, master, tmp_path):
    """plant.v instead of plant.x into the controller: valid SSP, but far outside the tolerance."""
    wrong = [(("plant", "v"), ("controller", "x")), (("controller", "u"), ("plant", "u"))]
    p = system.write_ssp(tmp_path / "wrong.ssp", fmus["ctrl"], fmus["plant"], connections=wrong)
    assert all(v == [] for v in system.validate_ssp(p).values())
    r = fmpy_run(p, "nominal")
    assert np.max(np.abs(r["plant.x"] - master["nominal", "jacobi"].plant["x"][1:])) > 1e-2


def test_cli_writes_the_ssp(fmus, tmp_path):
    from knuckle_cosim.cli import main

    out = tmp_path / "x.ssp"
    assert main(["system", "--ssp", str(out)]) == 0
    assert all(v == [] for v in system.validate_ssp(out).values())


def test_same_fmus_same_archives(fmus, tmp_path):
    """Fixed time stamps and ordering: writing twice gives byte-identical SSP and container FMU."""
    a = system.write_ssp(tmp_path / "a.ssp", fmus["ctrl"], fmus["plant"]).read_bytes()
    b = system.write_ssp(tmp_path / "b.ssp", fmus["ctrl"], fmus["plant"]).read_bytes()
    assert a == b
    a = system.write_container_fmu(tmp_path / "a.fmu", fmus["ctrl"], fmus["plant"]).read_bytes()
    b = system.write_container_fmu(tmp_path / "b.fmu", fmus["ctrl"], fmus["plant"]).read_bytes()
    assert a == b
