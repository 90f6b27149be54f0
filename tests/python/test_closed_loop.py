"""Shortened closed loop (120 s, nominal plant) through the fmpy master of knuckle_cosim.

* fixed gain: the RMS position error over two full path cycles (37.7-109 s) lies in the
  spec §6.3 band for the fixed gain, 1.8-3.0 mm;
* differential MIT and sign-sign from z = 0: tracking stays bounded and improves, and both states
  grow from 0 towards (never past +8 % of) the theoretical A/Q_max and A_a/Q_max;
* Gauss-Seidel and Jacobi give the same RMS within 5 % (spec §8.13 style check, short run);
* velocity ripple in the cruise phases: < 1 mm/s with the defaults, > 10 mm/s with the
  unstable counterbalance-valve settings of spec §5.3.
"""

import math

import numpy as np
import pytest

from knuckle_cosim import cosim, metrics

T_END = 120.0
PERIOD = 2 * ((0.52 - 0.06) / 0.03 + 0.5 + 2.0)  # 35.667 s (spec §6.1)
CYCLES = (2.0 + PERIOD, 2.0 + 3 * PERIOD)  # two full cycles after the first one
A = math.pi * 0.15**2 / 4
A_A = math.pi * (0.15**2 - 0.10**2) / 4
Q_MAX = 40e-3 / 60


def rms_mm(res, t0, t1):
    m = (res.t >= t0) & (res.t <= t1)
    return 1e3 * float(np.sqrt(np.mean(res.ctrl["e"][m] ** 2)))


@pytest.fixture(scope="module")
def runs(fmus):
    out = {}
    for law in ("fixed", "mit_differential", "sign_sign_differential"):
        out[law] = cosim.run_closed_loop({"law": law}, {}, t_end=T_END, h=1e-3,
                                         ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"], label=law)
    return out


def test_fixed_gain_rms_in_expected_band(runs):
    res = runs["fixed"]
    r = rms_mm(res, *CYCLES)
    assert 1.8 <= r <= 3.0, f"fixed-gain RMS {r:.3f} mm over {CYCLES}"
    # the fixed law uses the theoretical gains
    assert res.ctrl["z_ff_pos"][-1] == pytest.approx(A / Q_MAX, rel=1e-4)
    assert res.ctrl["z_ff_neg"][-1] == pytest.approx(A_A / Q_MAX, rel=1e-4)
    # the controller follows the 0.52 -> 0.06 m path: at the end of the first retraction the
    # cylinder is near x_lo (within the fixed-gain error band)
    k = int(round((2.0 + PERIOD / 2 - 1.0) / res.h))
    assert res.plant["x"][k] == pytest.approx(0.06, abs=0.01)
    # no limit cycle with the defaults (spec §8.14): velocity ripple in the cruise phases < 1 mm/s
    m = (res.t >= CYCLES[0]) & (res.t <= CYCLES[1])
    ripple = metrics.velocity_ripple(res.plant["v"][m], res.ctrl["v_ref"][m])
    assert 0.0 < ripple < 1e-3, f"velocity ripple {1e3 * ripple:.3f} mm/s"
    # no cavitation in the chambers (spec §8.5)
    assert res.plant["p_A"].min() > 0 and res.plant["p_B"].min() > 0


@pytest.mark.parametrize("law", ["mit_differential", "sign_sign_differential"])
def test_adaptive_bounded_and_adapting_towards_theory(runs, law):
    res = runs[law]
    e = np.abs(res.ctrl["e"])
    assert np.all(np.isfinite(e)) and e.max() < 0.2, f"max |e| {e.max():.3f} m"
    # tracking improves: the last cycle is better than the first
    first = rms_mm(res, 2.0, 2.0 + PERIOD)
    last = rms_mm(res, T_END - PERIOD, T_END)
    assert last < first, f"RMS first cycle {first:.2f} mm, last {last:.2f} mm"
    t = res.t
    for name, th in (("z_ff_pos", A / Q_MAX), ("z_ff_neg", A_A / Q_MAX)):
        z = res.ctrl[name]
        assert z[0] == 0.0  # adaptive laws start at z = 0 (spec §6.2)
        # a growing trend (not monotone: at a reversal the cylinder still lags from the previous
        # move, e and v_ref have opposite signs and z steps back a little, which is physical)
        z30, z60, z_end = z[np.searchsorted(t, 30.0)], z[np.searchsorted(t, 60.0)], z[-1]
        assert 0.0 < z30 < z60 < z_end, f"{name}: {z30} at 30 s, {z60} at 60 s, {z_end} at 120 s"
        assert z_end < 1.08 * th, f"{name} = {z_end} overshoots the theory {th}"


def test_jacobi_matches_gauss_seidel(fmus, runs):
    res = cosim.run_closed_loop({"law": "fixed"}, {}, t_end=T_END, h=1e-3, scheme="jacobi",
                                ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"])
    a, b = rms_mm(runs["fixed"], *CYCLES), rms_mm(res, *CYCLES)
    assert abs(b - a) / a < 0.05, f"GS {a:.3f} mm vs Jacobi {b:.3f} mm"
    # the two schemes differ by one step of delay: they are not bitwise the same run
    assert not np.array_equal(res.plant["x"], runs["fixed"].plant["x"])


def test_metrics_of_short_run(runs):
    m = metrics.compute(runs["mit_differential"], window=CYCLES)
    assert m["law"] == "mit_differential"
    assert 0 < m["z_ratio_neg_pos"] < 1
    assert m["area_ratio"] == pytest.approx(A_A / A, rel=1e-4)
    # the feedforward share grows while z adapts from 0
    early = metrics.compute(runs["mit_differential"], window=(2.0, 2.0 + PERIOD))
    assert 0.0 < early["ff_share_pct"] < m["ff_share_pct"] < 100.0


def test_unstable_cbv_settings_show_limit_cycle(fmus):
    """Spec §5.3/§8.14: with psi = 4, dp_cb = 20 bar, tau_cb = 0.02 s (Hopsan-like) the
    meter-in compensator + CBV under an overrunning load oscillates: ripple > 10 mm/s
    (reference 37 mm/s), while the defaults stay below 1 mm/s (test above)."""
    res = cosim.run_closed_loop({"law": "fixed"}, {"psi": 4.0, "dp_cb": "20 bar", "tau_cb": 0.02},
                                t_end=2.0 + 2 * PERIOD, h=1e-3, ctrl_fmu=fmus["ctrl"], plant_fmu=fmus["plant"])
    m = res.t >= 2.0 + PERIOD
    ripple = metrics.velocity_ripple(res.plant["v"][m], res.ctrl["v_ref"][m])
    assert ripple > 10e-3, f"velocity ripple {1e3 * ripple:.2f} mm/s"
