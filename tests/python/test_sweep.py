"""python -m knuckle_cosim sweep (knuckle_cosim.sweep): the stability verdict on hand-made signals,
a grid on a LocalCluster, resume, a failing point, and a run against an explicitly started
``dask scheduler`` + ``dask worker`` on 127.0.0.1 (subprocesses, bounded in time, cleaned up)."""

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from knuckle_cosim import sweep
from knuckle_cosim.cli import main
from knuckle_cosim.reference import Path as RefPath

T_END = 8.0  # 2 s hold + 6 s of retraction: enough to tell the points apart, 0.1 s of work each


def read_rows(out):
    with open(Path(out) / "sweep.csv", newline="") as f:
        return list(csv.DictReader(f))


# ---- the verdict --------------------------------------------------------------------------
def _signals(T, z_pos, z_neg, e_extra=None, dt=0.01):
    t = np.arange(0.0, T + dt / 2, dt)
    ref = RefPath()
    xv = np.array([ref(tt) for tt in t])
    v_ref = xv[:, 1]
    e = 1e-3 * v_ref / ref.v_max  # a tracking error that repeats with the path
    if e_extra is not None:
        e = e + e_extra(t)
    return t, e, z_pos(t), z_neg(t), v_ref


def test_verdict_on_made_up_signals():
    T = 400.0  # W = 320-400 s holds three samples one path period (35.67 s) apart
    P = RefPath().period
    const = lambda t: np.full_like(t, 26.5)
    # settled states, periodic error
    assert sweep.stability_verdict(*_signals(T, const, const))[0] == "converged"
    # a ripple of 10 % locked to the path (adapting in every move) is a steady state
    locked = lambda t: 26.5 * (1 + 0.05 * np.sin(2 * np.pi * t / P))
    v, drift, ripple, _ = sweep.stability_verdict(*_signals(T, locked, const))
    assert v == "converged" and drift < 0.02 and ripple > 0.09
    # ... but a state that swings by more than half its value in every period oscillates
    big = lambda t: 26.5 * (1 + 0.4 * np.sin(2 * np.pi * t / P))
    v, drift, ripple, _ = sweep.stability_verdict(*_signals(T, big, const))
    assert v == "oscillating" and drift < 0.02 and ripple > 0.5
    # a state still rising by 4 % over W: drifting
    rise = lambda t: 26.5 * (1 + 0.25 * t / T)
    assert sweep.stability_verdict(*_signals(T, rise, const))[0] == "drifting"
    # a state swinging +-3 % with a 50 s period (not the path's): oscillating
    swing = lambda t: 26.5 * (1 + 0.03 * np.sin(2 * np.pi * t / 50.0))
    v, drift, _, _ = sweep.stability_verdict(*_signals(T, const, swing))
    assert v == "oscillating" and drift > 0.02
    # settled states but a limit cycle of 2 mm at 7 s in e: not periodic with the path
    v, _, _, defect = sweep.stability_verdict(*_signals(T, const, const, lambda t: 2e-3 * np.sin(2 * np.pi * t / 7.0)))
    assert v == "oscillating" and defect > 0.1
    # lost tracking, and non-finite states
    assert sweep.stability_verdict(*_signals(T, const, const, lambda t: 0.3 * (t > 390)))[0] == "diverged"
    nan_late = lambda t: np.where(t > 100, np.nan, 26.5)
    assert sweep.stability_verdict(*_signals(T, nan_late, const))[0] == "diverged"
    # W with two samples cannot tell drift from oscillation; a run under two periods says nothing
    rise300 = lambda t: 26.5 * (1 + 0.25 * t / 300.0)
    assert sweep.stability_verdict(*_signals(300.0, rise300, const))[0] == "unsettled"
    assert sweep.stability_verdict(*_signals(60.0, const, const))[0] == "too_short"
    # a small e changing by less than 0.5 mm RMS from period to period counts as periodic
    v, _, _, defect = sweep.stability_verdict(*_signals(T, const, const, lambda t: 3e-4 * np.sin(2 * np.pi * t / 7.0)))
    assert v == "converged" and defect > 0.1
    # convergence time: the per-period samples of a state that settles at 200 s
    settle = lambda t: 26.5 * (1 + 0.5 * np.clip(1 - t / 200.0, 0, None))
    t, _, zp, zn, v_ref = _signals(T, settle, const)
    tc = sweep.convergence_time(t, zp, zn, v_ref)
    assert 190.0 - P < tc <= 200.0 + P  # within one period of where it enters the 2 % band (196 s)
    assert sweep.convergence_time(t, zn, zn, v_ref) == pytest.approx(t[(len(t) - 1) % int(round(P / 0.01))], abs=0.02)
    # the period is measured from v_ref
    t, _, _, _, v_ref = _signals(T, const, const)
    assert sweep.path_period(t, v_ref) == pytest.approx(P, abs=0.011)


# ---- the command --------------------------------------------------------------------------
def test_parse_params(fmus):
    p = sweep.parse_params(["gamma_mit=10,100", "plant.K_in=1,1.2"])
    assert p == [("gamma_mit", "ctrl", "gamma_mit", ["10", "100"]), ("plant.K_in", "plant", "K_in", ["1", "1.2"])]
    for bad in (["nope=1"], ["kp"], ["kp=1,1"], ["ctrl.K_in=1"], ["u=0,1"]):
        with pytest.raises(sweep.UserError):
            sweep.parse_params(bad)


def test_local_cluster_resume_and_failure(fmus, tmp_path, capsys):
    out = tmp_path / "s"
    args = ["sweep", "--param", "kp=5,7", "--param", "K_in=1,1.2", "--t-end", str(T_END), "--out", str(out),
            "--workers", "2"]
    assert main(args) == 0
    rows = read_rows(out)
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
    assert {(r["kp"], r["K_in"]) for r in rows} == {("5", "1"), ("5", "1.2"), ("7", "1"), ("7", "1.2")}
    # the points are different closed loops: four different errors, a higher kp a smaller one
    rms = {(r["kp"], r["K_in"]): float(r["rms_e_mm"]) for r in rows}
    assert len(set(rms.values())) == 4 and rms["7", "1"] < rms["5", "1"]
    assert len({r["worker"] for r in rows}) <= 2 and all(r["worker"].split(":")[1] != str(os.getpid()) for r in rows)
    assert "4 points run" in capsys.readouterr().out

    # resume: nothing to do; then one more value of kp runs only its two new points
    assert main(args) == 0
    assert "0 points run" in capsys.readouterr().out and len(read_rows(out)) == 4
    args[2] = "kp=5,7,9"
    assert main(args) == 0
    assert "2 points run" in capsys.readouterr().out
    rows2 = read_rows(out)
    assert len(rows2) == 6 and rows2[:4] == rows

    # a failing point (a value the plant refuses) is recorded, the others run, exit status 1
    bad = ["sweep", "--param", "K_in=-1,1.1", "--t-end", str(T_END), "--out", str(tmp_path / "f"), "--workers", "1"]
    assert main(bad) == 1
    capsys.readouterr()
    rows = {r["K_in"]: r for r in read_rows(tmp_path / "f")}
    assert rows["-1"]["status"] == "error" and rows["-1"]["verdict"] == "failed"
    assert "K_in" in rows["-1"]["error"] and "refused" in rows["-1"]["error"]
    assert rows["1.1"]["status"] == "ok" and float(rows["1.1"]["rms_e_mm"]) > 0
    # rerun: the ok point is skipped, the failed one is tried again (and fails again)
    assert main(bad) == 1
    text = capsys.readouterr().out
    assert "1 points run" in text and "1 skipped as done, 1 failed" in text


def test_other_parameters_refused(fmus, tmp_path):
    out = tmp_path / "s"
    assert main(["sweep", "--param", "kp=7", "--t-end", "2", "--out", str(out), "--workers", "1"]) == 0
    # same directory, another grid: refused (a usage error), the file is left as it was
    assert main(["sweep", "--param", "gamma_mit=7", "--t-end", "2", "--out", str(out), "--workers", "1"]) == 2
    assert len(read_rows(out)) == 1


@pytest.fixture
def dask_cluster(tmp_path):
    """``dask scheduler`` and one ``dask worker`` on 127.0.0.1 (their HTTP servers too), with their
    own temporary directory; terminated (then killed) afterwards."""
    bindir = Path(sys.executable).parent
    sched_file = tmp_path / "scheduler.json"
    wtmp = tmp_path / "worker_tmp"
    wtmp.mkdir()
    env = dict(os.environ, TMPDIR=str(wtmp))
    procs = []
    try:
        procs.append(subprocess.Popen(
            [str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(sched_file)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path))
        deadline = time.monotonic() + 60
        while not sched_file.is_file():
            assert time.monotonic() < deadline, "dask scheduler did not start within 60 s"
            assert procs[0].poll() is None, "dask scheduler exited"
            time.sleep(0.2)
        time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen(
            [str(bindir / "dask"), "worker", "--scheduler-file", str(sched_file), "--nworkers", "1",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
             "--local-directory", str(wtmp)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path, env=env))
        yield address, wtmp, procs
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


def test_explicit_scheduler(fmus, tmp_path, dask_cluster):
    address, wtmp, procs = dask_cluster
    out = tmp_path / "s"
    assert main(["sweep", "--param", "kp=5,7", "--t-end", str(T_END), "--out", str(out), "--scheduler", address]) == 0
    rows = read_rows(out)
    assert len(rows) == 2 and {r["status"] for r in rows} == {"ok"}
    assert len({r["worker"] for r in rows}) == 1  # the one worker process we started
    # the FMUs travelled to the worker: it ran them from copies in its own temporary directory
    copies = sorted(p.name for p in wtmp.glob("knuckle_cosim_fmus_*/*.fmu"))
    assert copies == ["AdaptiveFeedforward.fmu", "KnuckleCylinder.fmu"]
    # scheduler, nanny and worker (and their HTTP servers) listen on the loopback interface only
    import psutil

    tree = [psutil.Process(p.pid) for p in procs]
    tree += [c for p in list(tree) for c in p.children(recursive=True)]
    listening = [c.laddr for p in tree for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    assert len(listening) >= 4 and {a.ip for a in listening} == {"127.0.0.1"}, listening
