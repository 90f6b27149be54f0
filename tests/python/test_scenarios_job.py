"""The scenarios job: laws from the controller's ControlLaw enumeration, one worker per core by
default, and, when the output is not a terminal, exactly one summary line per finished run."""

import io
import os
import xml.etree.ElementTree as ET
import zipfile

import pytest

from knuckle_cosim import scenarios


def test_laws_come_from_the_model_description(ctrl_fmu):
    root = ET.fromstring(zipfile.ZipFile(ctrl_fmu).read("modelDescription.xml"))
    law = next(v for v in root.iter("ScalarVariable") if v.get("name") == "law")
    declared = law.find("Enumeration").get("declaredType")
    st = next(t for t in root.iter("SimpleType") if t.get("name") == declared)
    assert scenarios.control_laws(ctrl_fmu) == [i.get("name") for i in st.iter("Item")]


def test_default_workers_are_the_available_cores():
    assert scenarios.default_workers() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize("workers", [1, 2])
def test_one_line_per_finished_run_when_not_a_terminal(fmus, tmp_path, capsys, monkeypatch, workers):
    lines = io.StringIO()
    real = scenarios.Progress

    def progress(*a, **k):  # the same display, with its per-run lines caught here
        return real(*a, **k, lines=lines)

    monkeypatch.setattr(scenarios, "Progress", progress)
    specs = [scenarios.make_spec("nominal", law, 2.0, out_dir=tmp_path, window=(1.0, 2.0), save=False)
             for law in ("fixed", "mit_differential", "sign_sign")]
    rows = scenarios.run_jobs(specs, workers)
    assert [r["law"] for r in rows] == ["fixed", "mit_differential", "sign_sign"]
    got = lines.getvalue().splitlines()
    assert len(got) == 3, got
    assert all(g.startswith(f"[{k + 1}/3] nominal_") and "2 s simulated" in g for k, g in enumerate(got)), got
    out, err = capsys.readouterr()
    assert out == "" and err == ""  # nothing per simulated interval, no bar off a terminal
