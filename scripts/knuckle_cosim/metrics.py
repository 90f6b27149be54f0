"""Metrics of one closed-loop run (analogues of the paper's Tables 3 and 5), from every step.

The tracking error used is the controller's own output e = x_ref(t_i) - x(t_i), the error it
measures at its sample t_i (sample-and-hold semantics: the sample at t_i is the output after
doStep(t_i, h), recorded at t_{i+1}). The paper's error is this measured error.

The law's name is the ControlLaw item the controller reports (``Result.ctrl_info["law_name"]``,
read from the FMU and its model description); the feedforward share counts the samples in the
window while the reference moves (v_ref != 0), as the paper and the plant spec do.
"""

from __future__ import annotations

import math

import numpy as np

def settle_time(t, z, band=0.02):
    """First time after which z stays within +-band*|z_final| of its final value z[-1]."""
    zf = z[-1]
    outside = np.abs(z - zf) > band * abs(zf)
    if not outside.any():
        return float(t[0])
    k = int(np.flatnonzero(outside)[-1])
    return float(t[k + 1]) if k + 1 < len(t) else math.nan


def velocity_ripple(v, v_ref):
    """RMS of v about its mean in each constant-velocity (cruise) phase, pooled (spec §8.14)."""
    vmax = np.max(np.abs(v_ref))
    cruise = np.abs(np.abs(v_ref) - vmax) < 1e-9 * max(vmax, 1e-12)
    if vmax == 0 or not cruise.any():
        return math.nan
    edges = np.flatnonzero(np.diff(cruise.astype(np.int8)))
    bounds = np.concatenate(([0], edges + 1, [len(v)]))
    sq, n = 0.0, 0
    for a, b in zip(bounds[:-1], bounds[1:]):
        if cruise[a] and b - a > 1:
            seg = v[a:b]
            sq += float(np.sum((seg - seg.mean()) ** 2))
            n += b - a
    return math.sqrt(sq / n) if n else math.nan


def _window_mask(t, window):
    w0, w1 = window
    m = (t >= w0 - 1e-9) & (t <= w1 + 1e-9)
    if m.sum() < 2:  # shorter run: use its last 20 %
        m = t >= 0.8 * t[-1]
    return m


def compute(res, window=(800.0, 1000.0), band=0.02) -> dict:
    t = res.t
    e = res.ctrl["e"]
    m = _window_mask(t, window)
    info = res.ctrl_info
    out = {
        "label": res.label,
        "law": info.get("law_name", str(info.get("law", ""))),
        "scheme": res.scheme,
        "h_s": res.h,
        "t_end_s": float(t[-1]),
        "window_s": [float(t[m][0]), float(t[m][-1])],
        "wall_time_s": res.wall_time,
        "rms_e_mm": 1e3 * float(np.sqrt(np.mean(e[m] ** 2))),
        "max_abs_e_mm": 1e3 * float(np.max(np.abs(e[m]))),
    }
    first = t <= min(100.0, t[-1])
    out["max_abs_e_first100s_mm"] = 1e3 * float(np.max(np.abs(e[first])))

    A, Aa, Q = info.get("A_piston"), info.get("A_annulus"), info.get("Q_max")
    zp_th = A / Q if A and Q else math.nan
    zn_th = Aa / Q if Aa and Q else math.nan
    zp = res.ctrl.get("z_ff_pos")
    zn = res.ctrl.get("z_ff_neg")
    if zp is not None and zn is not None:
        out["z_ff_pos_final"] = float(zp[-1])
        out["z_ff_neg_final"] = float(zn[-1])
        out["z_ff_pos_theory"] = zp_th
        out["z_ff_neg_theory"] = zn_th
        out["z_ff_pos_diff_pct"] = 100.0 * (zp[-1] - zp_th) / zp_th
        out["z_ff_neg_diff_pct"] = 100.0 * (zn[-1] - zn_th) / zn_th
        adaptive = bool(np.ptp(zp) > 0 or np.ptp(zn) > 0)  # the fixed law's gains never move
        out["t_band_z_pos_s"] = settle_time(t, zp, band) if adaptive else math.nan
        out["t_band_z_neg_s"] = settle_time(t, zn, band) if adaptive else math.nan
        out["z_ratio_neg_pos"] = float(zn[-1] / zp[-1]) if zp[-1] != 0 else math.nan
        out["area_ratio"] = Aa / A if A and Aa else math.nan
    if "u_ff" in res.ctrl and "u_fb" in res.ctrl and "v_ref" in res.ctrl:
        # share of |u_ff| in |u_ff| + |u_fb| while the reference moves (dwells excluded)
        mv = m & (res.ctrl["v_ref"] != 0.0)
        sff = float(np.sum(np.abs(res.ctrl["u_ff"][mv])))
        sfb = float(np.sum(np.abs(res.ctrl["u_fb"][mv])))
        out["ff_share_pct"] = 100.0 * sff / (sff + sfb) if sff + sfb > 0 else math.nan
    if "u" in res.ctrl:
        out["u_saturated_pct"] = 100.0 * float(np.mean(np.abs(res.ctrl["u"]) >= 1.0 - 1e-12))
    if "v" in res.plant and "v_ref" in res.ctrl:
        out["v_ripple_rms_mm_s"] = 1e3 * velocity_ripple(res.plant["v"][m], res.ctrl["v_ref"][m])
    for p in ("p_A", "p_B"):
        if p in res.plant:
            out[f"min_{p}_bar"] = float(np.min(res.plant[p])) / 1e5
            out[f"max_{p}_bar"] = float(np.max(res.plant[p])) / 1e5
    return out


def add_reduction(rows):
    """Add 'rms_reduction_pct' to each row: change of RMS against the fixed-gain row of the
    same scenario (negative = better than fixed gain)."""
    fixed = {r["scenario"]: r["rms_e_mm"] for r in rows if r["law"] == "fixed"}
    for r in rows:
        f = fixed.get(r["scenario"])
        r["rms_reduction_pct"] = 100.0 * (r["rms_e_mm"] - f) / f if f else math.nan
    return rows
