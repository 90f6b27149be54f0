"""Metrics on a hand-made record: the feedforward share counts the samples while the reference
moves (v_ref != 0), as the paper and the plant spec do; dwells do not dilute it."""

import numpy as np
import pytest

from knuckle_cosim.cosim import Result
from knuckle_cosim.metrics import compute


def record(n=1000, h=1.0):
    t = np.arange(n + 1) * h
    moving = (np.arange(n + 1) // 100) % 2 == 0  # 100 samples moving, 100 dwelling, ...
    v_ref = np.where(moving, 0.03, 0.0)
    ctrl = {
        "e": np.full(n + 1, 1e-3),
        "v_ref": v_ref,
        "u_ff": np.where(moving, 0.9, 0.0),
        "u_fb": np.where(moving, 0.1, 0.5),  # large feedback in the dwells
        "z_ff_pos": np.full(n + 1, 26.5),
        "z_ff_neg": np.full(n + 1, 14.7),
        "u": np.where(moving, 1.0, 0.5),
    }
    info = {"law": 1, "law_name": "fixed", "A_piston": 0.0177, "A_annulus": 0.00982, "Q_max": 40e-3 / 60}
    return Result(t=t, ctrl=ctrl, plant={}, h=h, scheme="gauss-seidel", ctrl_params={}, plant_params={},
                  ctrl_info=info, wall_time=0.0)


def test_ff_share_counts_only_moving_samples():
    m = compute(record(), window=(0.0, 1000.0))
    # moving: 0.9 / (0.9 + 0.1) = 90 %; over all samples it would be about 47 %
    assert m["ff_share_pct"] == pytest.approx(90.0, abs=1e-9)
    assert m["law"] == "fixed"
    # the fixed law's gains never move: no settling time
    assert np.isnan(m["t_band_z_pos_s"]) and np.isnan(m["t_band_z_neg_s"])
