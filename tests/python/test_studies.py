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


@pytest.mark.parametrize("gamma, verdict", [("1000", "converged"), ("100000", "oscillating")])
def test_verdict_on_real_loops(fmus, gamma, verdict):
    """Differential MIT, nominal, kp = 7, 400 s (W = 320-400 s, three per-period samples): with
    gamma_mit = 1000 the states settle within the first two periods; with 1e5 they swing by more
    than their own size from period to period (measured in the full study at 1000 s as well)."""
    params = [("law", "ctrl", "law", ["mit_differential"]), ("gamma_mit", "ctrl", "gamma_mit", [gamma])]
    (point,) = sweep.grid(params, "nominal", 400.0, 1e-3)
    blobs = {k: (Path(f).name, Path(f).read_bytes()) for k, f in fmus.items()}
    row = sweep.run_point(point, blobs)
    assert row["status"] == "ok", row["error"]
    assert row["verdict"] == verdict
    if verdict == "converged":
        assert row["z_drift_pct"] < 0.01 and row["t_conv_s"] < 150 and row["rms_e_mm"] < 2.0
    else:
        assert row["z_drift_pct"] > 50
