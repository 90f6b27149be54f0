"""The controller FMU alone through fmpy.simulate_fmu, checked against values computed here by hand.

Semantics under test (sample-and-hold): fmpy sets the input x(t_k) and calls doStep(t_k, h); the
controller samples at t_k and the outputs recorded at t_{k+1} are that sample, the command held
over [t_k, t_{k+1}):
    e_k = x_ref(t_k) - x(t_k),
    z_k = z_{k-1} + (t_k - t_{k-1}) * zdot(e_k, v_ref(t_k))   (backward Euler, active state only)
    u_k = kp * e_k + z_active * v_ref(t_k).
Sample 0 is valid right after exitInitializationMode (recorded at t_0) and the first doStep(t_0)
repeats it (no time has passed), so the record at t_1 shows sample 0 too, the record at t_{k+1}
sample k. The reference path is recomputed from the plant spec §6.1 formulas with the spec
defaults.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.model_description import read_model_description

from knuckle_cosim.fmu import input_signal
from knuckle_cosim.reference import Path

H = 1e-3
T_END = 4.0
# Spec defaults (plant spec §6.1/§6.2, paper Tables 1, 4).
X_HI, X_LO, V_MAX, T_RAMP, T_DWELL, T_HOLD = 0.52, 0.06, 0.03, 0.5, 2.0, 2.0
KP, GAMMA_MIT, GAMMA_SS, K_E, K_V = 7.0, 200.0, 0.1, 100.0, 100.0
A_PISTON = math.pi * 0.15**2 / 4
A_ANNULUS = math.pi * (0.15**2 - 0.10**2) / 4
Q_MAX = 40e-3 / 60
OUTPUTS = ["u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"]


reference = Path(X_HI, X_LO, V_MAX, T_RAMP, T_DWELL, T_HOLD)  # spec §6.1 formulas (knuckle_cosim.reference)


def x_input(t):
    # The "cylinder" holds, then retracts at 0.02 m/s from t = 2.2 s: it lags the reference
    # (e < 0 and growing). Piecewise linear with the knot on the grid, so fmpy's linear
    # interpolation reproduces it exactly at the communication points.
    return 0.52 - 0.02 * max(t - 2.2, 0.0)


def hand_controller(law, z_pos0, z_neg0, deadband=None):
    """The controller recursion of the module docstring, sample by sample."""
    n = int(round(T_END / H))
    t = np.arange(n + 1) * H
    k_pos, k_neg = A_PISTON / Q_MAX, A_ANNULUS / Q_MAX
    if law == "fixed":
        zp, zn = k_pos, k_neg
    elif law in ("mit", "sign_sign"):
        zp = zn = z_pos0
    else:
        zp, zn = z_pos0, z_neg0
    out = {k: np.zeros(n + 1) for k in OUTPUTS}
    for k in range(n + 1):
        ts = t[max(k - 1, 0)]  # the sample shown in record k
        xr, vr = reference(ts)
        e = xr - x_input(ts)
        if k >= 2 and law != "fixed":
            if law.startswith("mit"):
                dz = H * GAMMA_MIT * vr * e
            else:
                dz = H * GAMMA_SS * math.tanh(K_V * vr) * math.tanh(K_E * e)
            if law in ("mit", "sign_sign"):
                zp = zn = zp + dz
            elif vr > 0:
                zp += dz
            else:
                zn += dz
        z = zp if vr > 0 else zn
        u_fb, u_ff = KP * e, z * vr
        u = min(1.0, max(-1.0, u_fb + u_ff))
        if deadband is not None:
            up, un, band = deadband
            u = up + (1 - up) * u if u > band else (un + (1 + un) * u if u < -band else 0.0)
        for name, val in zip(OUTPUTS, (u, xr, vr, e, u_ff, u_fb, zp, zn)):
            out[name][k] = val
    return t, out


def run_fmu(path, start_values):
    t = np.arange(0.0, T_END + 1e-9, 0.1)
    t = np.union1d(t, [2.2])
    sig = input_signal(path, t, x=np.array([x_input(ti) for ti in t]))
    return simulate_fmu(str(path), start_time=0.0, stop_time=T_END, output_interval=H, input=sig,
                        output=OUTPUTS, start_values=start_values)


def test_default_parameters_are_the_spec_values(ctrl_fmu):
    md = read_model_description(str(ctrl_fmu))
    start = {v.name: v.start for v in md.modelVariables}
    expect = {"kp": KP, "gamma_mit": GAMMA_MIT, "gamma_ss": GAMMA_SS, "k_e": K_E, "k_v": K_V,
              "x_hi": X_HI, "x_lo": X_LO, "v_max": V_MAX, "t_ramp": T_RAMP, "t_dwell": T_DWELL,
              "t_hold": T_HOLD, "u_db_pos": 0.21, "u_db_neg": -0.31, "u_db_band": 0.001}
    for name, value in expect.items():
        assert float(start[name]) == pytest.approx(value, rel=1e-12), name
    assert float(start["A_piston"]) == pytest.approx(A_PISTON, rel=1e-4)
    assert float(start["A_annulus"]) == pytest.approx(A_ANNULUS, rel=1e-4)
    assert float(start["Q_max"]) == pytest.approx(Q_MAX, rel=1e-4)


CASES = [
    # (law name, enumeration value, z_pos_start, z_neg_start, deadband compensation)
    ("fixed", 1, 0.0, 0.0, None),
    ("mit_differential", 4, 20.0, 10.0, None),
    ("sign_sign_differential", 5, 20.0, 10.0, None),
    ("mit", 2, 12.0, 0.0, None),
    ("fixed", 1, 0.0, 0.0, (0.21, -0.31, 0.001)),
]


@pytest.mark.parametrize("law,value,zp0,zn0,deadband", CASES,
                         ids=[f"{c[0]}{'-deadband' if c[4] else ''}" for c in CASES])
def test_controller_output_equals_hand_computation(ctrl_fmu, law, value, zp0, zn0, deadband):
    sv = {"law": value, "z_ff_pos_start": zp0, "z_ff_neg_start": zn0}
    if deadband:
        sv.update(deadband_compensation=True, u_db_pos=deadband[0], u_db_neg=deadband[1], u_db_band=deadband[2])
    res = run_fmu(ctrl_fmu, sv)
    t, ref = hand_controller(law, zp0, zn0, deadband)
    assert len(res) == len(t)
    assert np.allclose(res["time"], t, rtol=0, atol=1e-9)
    # The hand recursion never saturates here (so the anti-windup rule never acts).
    assert np.max(np.abs(ref["u"])) < 1.0
    # e really is non-trivial, and both directions of the reference are visited in the hold/ramp
    assert np.min(ref["e"]) < -0.01 and np.min(ref["v_ref"]) == pytest.approx(-V_MAX)
    for name in OUTPUTS:
        err = np.max(np.abs(res[name] - ref[name]))
        assert err < 1e-9, f"{name}: max deviation {err:g} from the hand computation"
    # a few samples spelled out: t = 0 (valid after initialization), hold, ramp, cruise
    for tk in (0.0, 1.0, 2.3, 3.5, 4.0):
        k = int(round(tk / H))
        assert res["u"][k] == pytest.approx(ref["u"][k], abs=1e-10)


def test_fixed_law_sample_by_hand(ctrl_fmu):
    """One sample written out fully: the sample at t = 3.0 s (recorded at 3.001 s), fixed law.

    x_ref(3.0) = 0.52 - (0.5*0.06*0.5^2 + 0.03*(1.0 - 0.5)) = 0.4975, v_ref = -0.03;
    x(3.0) = 0.52 - 0.02*0.8 = 0.504, e = -0.0065;
    u = 7*(-0.0065) + (A_a/Q_max)*(-0.03) = -0.0455 - 0.441786... """
    res = run_fmu(ctrl_fmu, {"law": 1})
    k = 3001
    assert res["x_ref"][k] == pytest.approx(0.4975, abs=1e-12)
    assert res["v_ref"][k] == pytest.approx(-0.03, abs=1e-12)
    assert res["e"][k] == pytest.approx(-0.0065, abs=1e-12)
    assert res["u"][k] == pytest.approx(-0.0455 - 0.03 * A_ANNULUS / Q_MAX, abs=1e-9)
    assert res["z_ff_neg"][k] == pytest.approx(14.7262, abs=1e-3)  # A_a/Q_max, spec §6.2


def test_mit_adapts_in_the_direction_of_motion_only(ctrl_fmu):
    """With e < 0 during retraction, z_ff_neg grows (gamma*v*e > 0) and z_ff_pos does not move."""
    res = run_fmu(ctrl_fmu, {"law": 4, "z_ff_pos_start": 20.0, "z_ff_neg_start": 10.0})
    assert np.all(res["z_ff_pos"] == 20.0)
    assert res["z_ff_neg"][-1] > 10.0
    assert np.all(np.diff(res["z_ff_neg"]) >= 0.0)
