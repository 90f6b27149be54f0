"""The FMI 3.0 editions target/fmu/fmi3/<id>.fmu as fmpy and the FMI 3.0 schema see them.

* fmpy.validate_fmu finds no problem (schema, names, ModelStructure, start values, units,
  exactly one independent variable, unique value references), and the XML is valid against
  fmpy's fmi3ModelDescription.xsd checked directly with lxml;
* fmpy.read_model_description reads the same variables as from the 2.0 edition (name, value
  reference, causality, variability, initial, unit, display unit, start, min, max, nominal,
  description, declared type) plus `time`, the same outputs, state derivatives and initial
  unknowns with the same dependencies, and instantiationToken = the 2.0 GUID;
* the platforms: x86_64-linux always (the same .so as linux64 in the 2.0 FMU), x86_64-windows
  exactly when the 2.0 FMU has win64 (required when WIN64=1), aarch64-linux when it was built
  (required when AARCH64=1), each the right architecture; `fmpy info` lists them (fmpy 0.3.32
  names x86_64-linux "linux64" and x86_64-windows "win64" and does not know aarch64-linux);
* documentation/index.html parses strictly (html5lib) and states FMI 3.0, the interfaces, the
  platforms, the token and every capability flag of <CoSimulation> with its XML value.
"""

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import html5lib
import pytest
from fmpy.model_description import read_model_description
from fmpy.validation import validate_fmu
from lxml import etree

from test_documentation import Page

REQUIRE_WIN64 = os.environ.get("WIN64") == "1"
REQUIRE_AARCH64 = os.environ.get("AARCH64") == "1"
REQUIRE_MACOS = os.environ.get("MACOS") == "1"
XSD = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
WHICH = ["ctrl", "plant"]


def _folders(path):
    with zipfile.ZipFile(path) as z:
        return sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/") and n.count("/") == 2})


@pytest.mark.parametrize("which", WHICH)
def test_validate_fmu_reports_no_problem(fmus3, which):
    problems = validate_fmu(str(fmus3[which]))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("which", WHICH)
def test_valid_against_the_fmi3_schema(fmus3, which):
    schema = etree.XMLSchema(file=str(XSD))
    with zipfile.ZipFile(fmus3[which]) as z:
        root = etree.fromstring(z.read("modelDescription.xml"))
    ok = schema.validate(root)
    assert ok, "\n".join(f"line {e.line}: {e.message}" for e in schema.error_log)
    assert root.get("fmiVersion") == "3.0"


def _attrs(v):
    declared = v.declaredType.name if v.declaredType is not None else None
    return (v.name, v.valueReference, v.causality, v.variability, v.initial, v.unit, v.displayUnit,
            v.start, v.min, v.max, v.nominal, v.description, declared)


TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String",
         "Enumeration": "Enumeration"}


@pytest.mark.parametrize("which", WHICH)
def test_same_variables_and_structure_as_the_fmi2_edition(fmus, fmus3, which):
    md2 = read_model_description(str(fmus[which]))
    md3 = read_model_description(str(fmus3[which]))
    assert md3.guid == md2.guid, "instantiationToken is the 2.0 GUID"
    assert md3.modelName == md2.modelName
    v2, v3 = md2.modelVariables, md3.modelVariables
    # no alias in either edition: every value reference is its variable's own
    assert len({v.valueReference for v in v2}) == len(v2)
    assert len(v3) == len(v2) + 1
    for a, b in zip(v2, v3):
        assert _attrs(b) == _attrs(a), a.name
        assert b.type == TYPES[a.type], a.name
        # fmpy resolves `derivative` (a 1-based index in 2.0, a value reference in 3.0) to the state
        assert getattr(b.derivative, "name", None) == getattr(a.derivative, "name", None), a.name
    time = v3[-1]
    assert (time.name, time.causality, time.variability, time.type) == ("time", "independent", "continuous",
                                                                         "Float64")
    assert time.valueReference == len(v2) and time.start is None and time.unit == "s"

    def structure(unknowns):
        return [(u.variable.name, None if u.dependencies is None else [d.name for d in u.dependencies],
                 u.dependenciesKind) for u in unknowns]

    assert structure(md3.outputs) == structure(md2.outputs)
    assert structure(md3.derivatives) == structure(md2.derivatives)
    assert structure(md3.initialUnknowns) == structure(md2.initialUnknowns)
    assert [u.name for u in md3.unitDefinitions] == [u.name for u in md2.unitDefinitions] + \
        ([] if "s" in [u.name for u in md2.unitDefinitions] else ["s"])
    assert [(t.name, [(i.name, i.value) for i in t.items]) for t in md3.typeDefinitions] == \
        [(t.name, [(i.name, i.value) for i in t.items]) for t in md2.typeDefinitions]
    # the interfaces: Co-Simulation always, Model Exchange exactly when 2.0 has it
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier
    assert (md3.modelExchange is None) == (md2.modelExchange is None)
    assert len(md3.derivatives) == (9 if which == "plant" else 0)


def _elf_machine(b):
    assert b[:4] == b"\x7fELF" and b[4] == 2 and b[5] == 1, "a 64-bit little-endian ELF file"
    return int.from_bytes(b[18:20], "little")


@pytest.mark.parametrize("which", WHICH)
def test_platforms_binaries_and_fmpy_info(fmus, fmus3, which):
    path, path2 = fmus3[which], fmus[which]
    folders = _folders(path)
    win = "win64" in _folders(path2)
    want = ["x86_64-linux"] + (["x86_64-windows"] if win or REQUIRE_WIN64 else [])
    if REQUIRE_AARCH64 or "aarch64-linux" in folders:
        want.append("aarch64-linux")
    if REQUIRE_MACOS or "x86_64-darwin" in folders or "aarch64-darwin" in folders:
        want += ["x86_64-darwin", "aarch64-darwin"]
    assert folders == sorted(want), folders
    md = read_model_description(str(path))
    mid = md.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(path2) as z2:
        so = z.read(f"binaries/x86_64-linux/{mid}.so")
        assert so == z2.read(f"binaries/linux64/{mid}.so"), "the same binary as the 2.0 edition"
        assert _elf_machine(so) == 0x3E
        assert md.guid.encode() in so
        if "x86_64-windows" in folders:
            dll = z.read(f"binaries/x86_64-windows/{mid}.dll")
            assert dll == z2.read(f"binaries/win64/{mid}.dll")
            pe = int.from_bytes(dll[0x3C:0x40], "little")
            assert dll[:2] == b"MZ" and dll[pe:pe + 4] == b"PE\0\0"
            assert int.from_bytes(dll[pe + 4:pe + 6], "little") == 0x8664
            assert md.guid.encode() in dll
        if "aarch64-linux" in folders:
            arm = z.read(f"binaries/aarch64-linux/{mid}.so")
            assert _elf_machine(arm) == 0xB7, "AArch64"
            assert md.guid.encode() in arm
    # what fmpy makes of the platform tuples, in its own names
    fmpy_names = {"x86_64-linux": "linux64", "x86_64-windows": "win64", "x86_64-darwin": "darwin64"}
    shown = sorted(fmpy_names[f] for f in folders if f in fmpy_names)
    assert sorted(fmpy.supported_platforms(str(path))) == shown
    out = subprocess.run([sys.executable, "-m", "fmpy", "info", str(path)], check=True,
                         capture_output=True, text=True).stdout
    def info(key):
        return next(m.group(1).strip() for m in (re.match(rf"\s+{key}\s+(.*)$", ln) for ln in out.splitlines()) if m)

    assert info("Platforms") == ", ".join(shown), out
    assert info("FMI Version") == "3.0", out


@pytest.fixture(scope="module", params=WHICH)
def page(request, fmus3):
    z = zipfile.ZipFile(fmus3[request.param])
    html = z.read("documentation/index.html").decode("utf-8")
    root = etree.fromstring(z.read("modelDescription.xml"))
    p = Page()
    p.feed(html)
    p.close()
    return html, root, _folders(fmus3[request.param]), p


def test_documentation_page_is_valid_html(page):
    html, _, _, p = page
    html5lib.HTMLParser(strict=True).parse(html)  # raises ParseError on any HTML5 parse error
    assert p.stack == [], f"unclosed elements {p.stack}"
    assert html.startswith("<!DOCTYPE html>")


def test_documentation_page_states_version_interfaces_platforms_flags(page):
    html, root, folders, p = page
    facts = {r[0]: r[1] for r in p.rows if len(r) == 2}
    assert facts["FMI version"] == "3.0" == root.get("fmiVersion")
    assert facts["instantiation token"] == root.get("instantiationToken")
    assert "FMI 3.0 edition" in html
    cs = root.find("CoSimulation")
    ident = cs.get("modelIdentifier")
    shown = re.findall(r"binaries/([\w-]+)/" + re.escape(ident) + r"\.(so|dll|dylib)", facts["platforms"])
    assert sorted(f for f, _ in shown) == folders, facts["platforms"]
    ext_of = {"windows": "dll", "darwin": "dylib", "linux": "so"}
    assert all(ext == ext_of[f.rsplit("-", 1)[1]] for f, ext in shown)
    assert "Co-Simulation" in facts["interfaces"]
    me = root.find("ModelExchange")
    assert ("Model Exchange is not provided" in facts["interfaces"]) == (me is None)
    flags = {k: v for k, v in cs.attrib.items() if k != "modelIdentifier"}
    assert len(flags) == 14
    for k, v in flags.items():
        assert facts.get(k) == v, f"capability flag {k}: page {facts.get(k)!r}, XML {v!r}"
    # every variable has its row, with the exact start value and its 3.0 type
    header = next(r for r in p.rows if r and r[0] == "name")
    col = {h: k for k, h in enumerate(header)}
    rows = {r[0]: r for r in p.rows if len(r) == len(header) and r[0] != "name"}
    variables = root.find("ModelVariables")
    assert len(variables) == len(rows)
    for v in variables:
        row = rows[v.get("name")]
        assert row[col["type"]].split()[0] == v.tag, v.get("name")
        if v.tag == "Float64" and v.get("start") is not None:
            assert float(row[col["start"]]) == float(v.get("start")), v.get("name")
    assert rows["time"][col["type"]] == "Float64" and rows["time"][col["start"]] == ""
