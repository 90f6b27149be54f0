"""Study points through the engine (knuckle_cosim.engine: the FMU Manipulation Toolbox's container,
sequential, 1 ms) against our 1 ms Python master (knuckle_cosim.cosim, Gauss-Seidel).

Datalog mode: a short run (40 s: the 2 s hold and more than one path period of 35.67 s) in the
nominal and the lab scenario, and a robustness-like point that sets the plant's parameters, its
free input p_s and the controller's law through the container. Window mode: a 200 s study point
through sweep.run_point with either engine. Equality is ``==`` on every double: the engine runs
the same FMU binaries with the same calls in the same order, so any other outcome (a coupling
with one step of delay, a parameter that did not reach its component, a sample lost or rounded
in the datalog) is a bug. The one stated bound: the 2 % band times of z from 0.1 s samples.
"""

from pathlib import Path

import numpy as np
import pytest

from knuckle_cosim import cosim, engine, metrics, sweep
from knuckle_cosim.errors import RunError, UserError
from knuckle_cosim.scenarios import SCENARIOS

T = 40.0
ROBUST = ({"law": "sign_sign_differential", "deadband_compensation": "true", "u_db_pos": "0.21",
           "u_db_neg": "-0.31", "gamma_ss": "1"},
          {"K_out": "0.93", "K_in": "1.12", "u_db_pos_pl": "0.2", "u_db_neg_pl": "-0.3", "p_s": "185bar"})
CASES = {"nominal": (SCENARIOS["nominal"]["ctrl"], SCENARIOS["nominal"]["plant"]),
         "lab": (SCENARIOS["lab"]["ctrl"], SCENARIOS["lab"]["plant"]), "robust": ROBUST}


@pytest.fixture(scope="module")
def eng(fmus):
    e = engine.Engine(fmus["ctrl"], fmus["plant"])
    yield e
    e.close()


EXACT = ("rms_e_mm", "max_abs_e_mm", "z_ff_pos_final", "z_ff_neg_final", "ff_share_pct")


def same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b))


@pytest.mark.parametrize("case", list(CASES))
def test_full_record_equals_the_master(eng, fmus, case):
    """Datalog mode: every 1 ms sample of the run, row 0 (the outputs after initialization, the
    plant initialized first) included."""
    ctrl, plant = CASES[case]
    ours = cosim.run_closed_loop(ctrl, plant, t_end=T, h=1e-3, ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"])
    res = eng.run(ctrl, plant, T, mode="datalog")
    assert len(res.t) == len(ours.t) == int(T / 1e-3) + 1
    for name in engine.RECORD["controller"]:
        a, b = res.ctrl[name], ours.ctrl[name]
        assert np.array_equal(a, b), f"{case} {name}: max diff {np.max(np.abs(a - b))}"
    assert res.ctrl_info["law_name"] == ours.ctrl_info["law_name"]
    w = (0.8 * T, T)
    m_e, m_p = metrics.compute(res, window=w), metrics.compute(ours, window=w)
    for k in EXACT + ("t_band_z_pos_s", "t_band_z_neg_s"):
        assert same(m_e[k], m_p[k]), (case, k, m_e[k], m_p[k])
    # the loop did something: the states moved and e is not zero
    assert m_e["rms_e_mm"] > 0.1 and np.ptp(res.ctrl["z_ff_pos"]) > 0


def test_window_mode_and_sweep_rows(fmus):
    """Window mode (what a study point runs), 200 s in the lab scenario with a fast MIT gain
    (gamma_mit = 1000: the states settle within two periods, before the 1 ms span starts): the
    span is the master's record bit for bit, the states are the master's at every coarse sample,
    and the sweep row is the master's row: the same numbers except the 2 % band times of z, which
    before the span come from the 0.1 s samples (engine minus master in [0, 0.1 s))."""
    T2 = 200.0
    params = [("law", "ctrl", "law", ["mit_differential"]), ("gamma_mit", "ctrl", "gamma_mit", ["1000"]),
              ("K_in", "plant", "K_in", ["1.1"])]
    (point,) = sweep.grid(params, "lab", T2, 1e-3)
    blobs = {k: (Path(f).name, Path(f).read_bytes()) for k, f in fmus.items()}
    a = sweep.run_point({**point, "engine": "container"}, blobs)
    b = sweep.run_point({**point, "engine": "python"}, blobs)
    assert a["status"] == b["status"] == "ok", (a["error"], b["error"])
    assert (a["engine"], b["engine"]) == ("container", "python")
    bands = ("t_band_z_pos_s", "t_band_z_neg_s")
    for k in sweep.ROW_METRICS:
        if k not in ("wall_time_s", "worker", "engine") + bands:
            assert same(a[k], b[k]), (k, a[k], b[k])
    assert a["verdict"] == "converged" and a["t_conv_s"] < 150
    for k in bands:
        assert 0.0 <= a[k] - b[k] < 0.1, (k, a[k], b[k])
        assert a[k] < T2 - 78  # before the span: the bound is what this checks

    eng = engine.engine_for(fmus["ctrl"], fmus["plant"])
    res = eng.run(point["ctrl"], point["plant"], T2)
    ours = cosim.run_closed_loop(point["ctrl"], point["plant"], t_end=T2, h=1e-3)
    i0 = res.extra["span_start"]
    assert 0 < i0 < 0.8 * len(res.t)
    for name in engine.RECORD["controller"]:
        assert np.array_equal(res.ctrl[name][i0:], ours.ctrl[name][i0:]), name
    s = res.extra["sampled"]
    assert s.sum() > 0.8 * T2 / engine.COARSE
    for name in ("z_ff_pos", "z_ff_neg"):
        assert np.array_equal(res.ctrl[name][s], ours.ctrl[name][s]), name
    assert np.isnan(res.ctrl["e"][:i0]).all()


def test_refused_values_are_clear_errors(eng):
    with pytest.raises(RunError, match="K_in"):
        eng.run({}, {"K_in": "-1"}, 1.0)
    with pytest.raises(UserError, match="not an item"):
        eng.run({"law": "nonsense"}, {}, 1.0)
    with pytest.raises(UserError, match="driven by the loop"):
        eng.run({"x": "0.1"}, {}, 1.0)
    with pytest.raises(UserError, match="1 ms"):
        eng.run({}, {}, 1.0, h=1e-2)
    # the engine is still usable after the refusals
    assert len(eng.run({}, {}, 0.5).t) == 501
