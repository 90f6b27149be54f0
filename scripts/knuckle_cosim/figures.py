"""Figures of the reproduction (paper Figs. 15-21 and 23-27) from results/runs/*.npz.

Writes PNG files under results/figures/ (matplotlib Agg backend); run the scenarios first. The
laws are the items of the controller's ControlLaw enumeration, titled by their descriptions.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy.model_description import read_model_description  # noqa: E402

from . import CTRL_FMU, RESULTS  # noqa: E402

BAND_MM = 6.0  # the paper's +-6 mm bound (Figs. 16, 19)
# The paper's figure numbers (error, states) of the runs it shows.
PAPER_FIGS = {("nominal", "mit_differential"): (16, 17), ("nominal", "sign_sign_differential"): (19, 20),
              ("lab", "mit_differential"): (23, 24), ("lab", "sign_sign_differential"): (25, 26)}


def law_titles(ctrl_fmu=CTRL_FMU):
    """ControlLaw item name -> short title from its description (up to the first ',' or '(')."""
    md = read_model_description(str(ctrl_fmu))
    law = next(v for v in md.modelVariables if v.name == "law")
    return {i.name: re.split(r",| \(", i.description or i.name)[0].strip() for i in law.declaredType.items}


def load(runs, label):
    p = runs / f"{label}.npz"
    if not p.is_file():
        return None
    with np.load(p) as d:
        return {k: d[k] for k in d.files}


def theory(metrics_rows, scenario, law):
    for r in metrics_rows:
        if r.get("scenario") == scenario and r.get("law") == law:
            return r.get("z_ff_pos_theory"), r.get("z_ff_neg_theory")
    return None, None


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_reference(d, path, t_max=80.0):
    m = d["time"] <= t_max
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax[0].plot(d["time"][m], 1e3 * d["x_ref"][m], label="x_ref")
    ax[0].plot(d["time"][m], 1e3 * d["x"][m], "--", lw=1, label="x (plant, fixed gain)")
    ax[0].set_ylabel("position [mm]")
    ax[0].legend(loc="lower left", fontsize=8)
    ax[0].set_title("(a) position reference")
    ax[1].plot(d["time"][m], 1e3 * d["v_ref"][m], label="v_ref")
    ax[1].plot(d["time"][m], 1e3 * d["v"][m], "--", lw=1, label="v (plant, fixed gain)")
    ax[1].set_ylabel("velocity [mm/s]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(loc="lower left", fontsize=8)
    ax[1].set_title("(b) velocity reference")
    for a in ax:
        a.grid(alpha=0.3)
    save(fig, path)


def fig_error(d, path, title, band=BAND_MM):
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(d["time"], 1e3 * d["e"], lw=0.6)
    ax.axhline(band, color="k", ls="--", lw=1, label=f"±{band:g} mm")
    ax.axhline(-band, color="k", ls="--", lw=1)
    e_late = 1e3 * np.abs(d["e"][d["time"] >= 0.5 * d["time"][-1]])
    lim = max(3 * band, 1.3 * float(e_late.max()) if e_late.size else band)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error x_ref − x [mm]")
    ax.set_title(title + " (early transient clipped)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    save(fig, path)


def fig_states(d, path, title, zp_th, zn_th):
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(d["time"], d["z_ff_pos"], label="z_ff+ (out-stroke)")
    ax.plot(d["time"], d["z_ff_neg"], label="z_ff− (in-stroke)")
    if zp_th:
        ax.axhline(zp_th, color="C0", ls="--", lw=1, label=f"A/Q_max = {zp_th:.2f}")
    if zn_th:
        ax.axhline(zn_th, color="C1", ls="--", lw=1, label=f"A_a/Q_max = {zn_th:.2f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("feedforward gain [s/m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    save(fig, path)


def fig_u(d, path, title, t0=800.0, t1=880.0):
    m = (d["time"] >= t0) & (d["time"] <= t1)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(d["time"][m], d["u_ff"][m], label="u_ff (feedforward)")
    ax.plot(d["time"][m], d["u_fb"][m], label="u_fb (feedback)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("control signal [-]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", framealpha=0.9)
    save(fig, path)


def fig_compare(fixed, adaptive, path, title, t0=790.0, t1=830.0, band=BAND_MM):
    fig, ax = plt.subplots(figsize=(8, 4))
    for d, lab in ((fixed, "fixed gain"), (adaptive, "differential MIT rule")):
        m = (d["time"] >= t0) & (d["time"] <= t1)
        ax.plot(d["time"][m], 1e3 * d["e"][m], label=lab)
    ax.axhline(band, color="k", ls="--", lw=1)
    ax.axhline(-band, color="k", ls="--", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [mm]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    save(fig, path)


def fig_robustness(runs, path):
    fig, ax = plt.subplots(figsize=(8, 4))
    cases = (("", "-", "Gauss-Seidel 1 ms"), ("_jacobi_1ms", "--", "Jacobi 1 ms"),
             ("_gs_10ms", ":", "Gauss-Seidel 10 ms"), ("_jacobi_10ms", "-.", "Jacobi 10 ms"))
    for suffix, style, lab in cases:
        d = load(runs, "nominal_mit_differential" + suffix)
        if d is None:
            continue
        m = (d["time"] >= 800) & (d["time"] <= 840)
        ax.plot(d["time"][m], 1e3 * d["e"][m], style, label=lab)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [mm]")
    ax.set_title("Coupling scheme and communication step (nominal, differential MIT)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", framealpha=0.9)
    save(fig, path)


def add_arguments(ap):
    ap.add_argument("--results", type=Path, default=RESULTS,
                    help="results directory with runs/*.npz and metrics.json (default results/)")


def run(a):
    runs = a.results / "runs"
    out = a.results / "figures"
    out.mkdir(parents=True, exist_ok=True)
    mpath = a.results / "metrics.json"
    rows = json.loads(mpath.read_text()) if mpath.is_file() else []
    titles = law_titles()
    made = 0
    nom = load(runs, "nominal_mit_differential")
    fixed_nom = load(runs, "nominal_fixed")
    if fixed_nom is not None:
        fig_reference(fixed_nom, out / "fig15_references.png")
        made += 1
    if nom is not None:
        fig_u(nom, out / "fig18_uff_ufb_nominal_mit.png", f"Feedforward vs feedback, nominal, {titles['mit_differential']}")
        made += 1
    for scen in ("nominal", "lab"):
        for law, title in titles.items():
            if law == "fixed":
                continue
            d = load(runs, f"{scen}_{law}")
            if d is None:
                continue
            fe, fz = PAPER_FIGS.get((scen, law), (None, None))
            tag = f"fig{fe}_" if fe else ""
            fig_error(d, out / f"{tag}error_{scen}_{law}.png", f"Position error, {scen}, {title}")
            zp, zn = theory(rows, scen, law)
            tag = f"fig{fz}_" if fz else ""
            fig_states(d, out / f"{tag}states_{scen}_{law}.png", f"Feedforward states, {scen}, {title}", zp, zn)
            made += 2
        fixed = load(runs, f"{scen}_fixed")
        adap = load(runs, f"{scen}_mit_differential")
        if fixed is not None and adap is not None:
            num = 21 if scen == "nominal" else 27
            fig_compare(fixed, adap, out / f"fig{num}_fixed_vs_mit_{scen}.png",
                        f"Fixed vs adaptive position error around t = 800 s, {scen}")
            fig_error(fixed, out / f"error_{scen}_fixed.png", f"Position error, {scen}, {titles['fixed']}")
            made += 2
    if load(runs, "nominal_mit_differential_jacobi_1ms") is not None:
        fig_robustness(runs, out / "robustness_mit.png")
        made += 1
    print(f"{made} figures in {out}")
    return 0 if made else 1
