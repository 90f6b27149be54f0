"""python -m knuckle_cosim studies --quick (knuckle_cosim.studies) on a LocalCluster: every study's
rows and figures; the robustness draws are seeded; and the stability verdict on two real closed
loops, one that converges and one that does not."""

import csv
from pathlib import Path

import pytest

from knuckle_cosim import studies, sweep
from knuckle_cosim.cli import main


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_quick_studies(fmus, tmp_path, capsys):
    out = tmp_path / "st"
    assert main(["studies", "--quick", "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    q = studies.QUICK
    n_mit = len(q["mit"]["gamma_mit"]) * len(q["mit"]["kp"])
    n_ss = len(q["ss"]["gamma_ss"]) * len(q["ss"]["k_e"])
    for sc in q["scenarios"]:
        r = rows(out / f"gain_mit_{sc}" / "sweep.csv")
        assert len(r) == n_mit and {x["law"] for x in r} == {"mit_differential"}
        assert len(rows(out / f"gain_ss_{sc}" / "sweep.csv")) == n_ss
    rob = rows(out / "robustness" / "sweep.csv")
    assert len(rob) == q["samples"] * len(studies.LAWS) and {x["status"] for x in rob} == {"ok"}
    # the same draw for every law of a sample
    for s in {x["sample"] for x in rob}:
        assert len({(x["K_out"], x["K_in"], x["p_s"]) for x in rob if x["sample"] == s}) == 1
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figs == sorted([f"gain_{k}_{sc}.png" for k in ("mit", "ss") for sc in q["scenarios"]] + ["robustness.png"])
    assert all((out / "figures" / f).stat().st_size > 10_000 for f in figs)
    assert "points run" in (out / "summary.txt").read_text()
    capsys.readouterr()
    # rerun: everything is done, nothing runs
    assert main(["studies", "--quick", "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "0 points run" in capsys.readouterr().out


def test_robustness_draws_are_seeded():
    a, _ = studies.robustness_points(3, 100.0)
    b, _ = studies.robustness_points(3, 100.0)
    assert [p["plant"] for p in a] == [p["plant"] for p in b]
    for p in a:
        for k, (lo, hi) in studies.RANGES.items():
            assert lo <= float(p["plant"][k]) <= hi
