"""The packaged plant FMU alone through fmpy.simulate_fmu: physical facts of the plant spec §8.

* holding (§8.1): u = 0 from the initial state -> x constant within 1e-6 m over 20 s;
* load independence (§8.2): open loop u = +0.5 from x0 = 0.05: speed 0.5*Q_max/A*(1 - delta) with
  delta in [0, 3 %], and a spread < 1 % across the gravity flip at x = 0.292 m;
* area ratio (§8.3): u = -0.5 vs u = +0.5 gives a speed ratio A/A_a = 1.80 within 2 %.
Speeds are measured as the slope dx/dt over 1 s windows (not from single samples).
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from knuckle_cosim.fmu import input_signal

A = math.pi * 0.15**2 / 4  # piston area (paper Table 1)
A_A = math.pi * (0.15**2 - 0.10**2) / 4  # annulus area
Q_MAX = 40e-3 / 60  # 40 L/min
X_FLIP = 0.292
DT = 0.01


def plant_input(path, t_end, u):
    """Structured input array: u constant, the other inputs at their declared start values."""
    return input_signal(path, [0.0, t_end], u=u)


def run(path, t_end, u, **start_values):
    return simulate_fmu(str(path), start_time=0.0, stop_time=t_end, output_interval=DT,
                        input=plant_input(path, t_end, u), start_values=start_values,
                        output=["x", "v", "p_A", "p_B", "u_cbv_a", "u_cbv_b"])


def window_speeds(res, x_lo, x_hi, t_min=2.0, width=1.0):
    """Slopes of x over consecutive windows of `width` seconds, with x inside [x_lo, x_hi]."""
    t, x = res["time"], res["x"]
    n = int(round(width / DT))
    out = []
    for i in range(0, len(t) - n, n):
        if t[i] < t_min:
            continue
        xa, xb = x[i], x[i + n]
        if x_lo <= min(xa, xb) and max(xa, xb) <= x_hi:
            out.append(((xa + xb) / 2, (xb - xa) / (t[i + n] - t[i])))
    return np.array(out)


def test_holding_u0_keeps_position(plant_fmu):
    res = run(plant_fmu, 20.0, 0.0)
    drift = np.max(np.abs(res["x"] - res["x"][0]))
    assert drift < 1e-6, f"x drifts by {drift:g} m with u = 0"
    assert res["x"][0] == pytest.approx(0.52, abs=1e-9)  # x0 default (spec §4.10)
    assert np.max(np.abs(res["u_cbv_a"])) < 1e-9 and np.max(np.abs(res["u_cbv_b"])) < 1e-9
    # chamber pressures stay constant and positive (piston side holds at about 17.9 bar)
    assert res["p_A"][0] / 1e5 == pytest.approx(17.9, abs=0.2)
    assert np.ptp(res["p_A"]) < 100.0 and np.ptp(res["p_B"]) < 100.0  # Pa, i.e. < 1 mbar


@pytest.fixture(scope="module")
def out_stroke(plant_fmu):
    return run(plant_fmu, 28.0, 0.5, x0=0.05)


def test_load_independent_out_stroke_speed(out_stroke):
    sp = window_speeds(out_stroke, 0.10, 0.56)
    assert len(sp) >= 15
    below, above = sp[sp[:, 0] < X_FLIP - 0.02], sp[sp[:, 0] > X_FLIP + 0.02]
    assert len(below) >= 3 and len(above) >= 3, "the run must cross the gravity flip at 0.292 m"
    v_nom = 0.5 * Q_MAX / A
    delta = 1.0 - sp[:, 1] / v_nom
    assert np.all(delta >= 0.0) and np.all(delta <= 0.03), f"delta in [{delta.min():.4f}, {delta.max():.4f}]"
    spread = np.ptp(sp[:, 1]) / np.mean(sp[:, 1])
    assert spread < 0.01, f"speed spread {100 * spread:.2f} % across the gravity flip"


def test_area_ratio_in_vs_out(plant_fmu, out_stroke):
    v_out = np.mean(window_speeds(out_stroke, 0.10, 0.50)[:, 1])
    in_stroke = run(plant_fmu, 16.0, -0.5, x0=0.55)
    sp_in = window_speeds(in_stroke, 0.10, 0.50)
    assert len(sp_in) >= 5
    v_in = np.mean(sp_in[:, 1])
    assert v_in < 0 < v_out
    ratio = -v_in / v_out
    assert ratio == pytest.approx(A / A_A, rel=0.02), f"speed ratio {ratio:.4f}"
    # in-stroke speed itself: 0.5*Q_max/A_a*(1 - delta), delta in [0, 3 %]
    delta = 1.0 - (-v_in) / (0.5 * Q_MAX / A_A)
    assert 0.0 <= delta <= 0.03, f"in-stroke delta {delta:.4f}"
