"""The two studies of the closed loop, on Dask (``python -m knuckle_cosim studies [--quick]``).

* Adaptation-gain map (the paper's stated future work): differential MIT over gamma_mit (log grid)
  x kp, and differential sign-sign over gamma_ss (log grid) x k_e, in the nominal and the lab
  scenario. Each point is a 1000 s closed loop; the figures show the RMS error over the last 20 %
  and the convergence time (``sweep.convergence_time``: from when on the once-per-period samples
  of z+ and z- stay within 2 % of their final values), with each cell's
  stability verdict (``sweep.stability_verdict``) and the boundary of the converged region.
* Robustness: seeded Monte Carlo over the plant's K_out, K_in, deadband (u_db_pos_pl,
  u_db_neg_pl) and supply pressure p_s, each sample run with the fixed gain, differential MIT and
  differential sign-sign; the controller is the lab controller (deadband compensation on with the
  paper's +0.21/-0.31). Figures: the distribution of RMS per law, and RMS against each parameter.

Every point is a row of ``OUT/<study>/sweep.csv`` (the sweep's columns), so a rerun resumes.
``--quick`` runs small grids for 200 s (for CI: it checks the machinery and the figures, its
verdicts are mostly ``unsettled`` since 200 s is too short to tell).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from . import RESULTS
from .errors import UserError
from . import sweep

FULL = {
    "t_end": 1000.0,
    "mit": {"gamma_mit": ["10", "100", "1000", "10000", "100000"], "kp": ["3.5", "7", "14"]},
    "ss": {"gamma_ss": ["0.01", "0.1", "1", "10"], "k_e": ["10", "100", "1000"]},
    "scenarios": ["nominal", "lab"],
    "samples": 8,
}
QUICK = {
    "t_end": 200.0,
    "mit": {"gamma_mit": ["200", "100000"], "kp": ["7"]},
    "ss": {"gamma_ss": ["0.1", "10"], "k_e": ["100"]},
    "scenarios": ["nominal"],
    "samples": 2,
}
LAWS = ("fixed", "mit_differential", "sign_sign_differential")
SEED = 20201107  # the paper's publication date
# Monte Carlo ranges (uniform): around the lab plant of spec §7, wide enough to reach its limits
RANGES = {
    "K_out": (0.85, 1.15),  # spec §7: below about 0.85 the out-stroke saturates at v = 0.03 m/s
    "K_in": (0.8, 1.25),
    "u_db_pos_pl": (0.15, 0.27),
    "u_db_neg_pl": (-0.35, -0.23),
    "p_s": (170e5, 230e5),  # Pa
}
VERDICT_MARK = {"converged": "", "drifting": "d", "oscillating": "O", "diverged": "X", "unsettled": "u",
                "too_short": "s", "failed": "F"}


def gain_points(kind, grid, scenario, t_end):
    law = "mit_differential" if kind == "mit" else "sign_sign_differential"
    params = [("law", "ctrl", "law", [law])] + [(n, "ctrl", n, v) for n, v in grid.items()]
    return sweep.grid(params, scenario, t_end, 1e-3), ["scenario", "t_end_s", "h_s"] + [p[0] for p in params]


def robustness_points(samples, t_end, seed=SEED):
    """``samples`` seeded uniform draws of RANGES, each with every law of LAWS."""
    from .scenarios import SCENARIOS

    rng = np.random.default_rng(seed)
    draws = [{k: float(rng.uniform(*r)) for k, r in RANGES.items()} for _ in range(samples)]
    points = []
    for i, d in enumerate(draws):
        for law in LAWS:
            ctrl = dict(SCENARIOS["lab"]["ctrl"], law=law)
            plant = {k: repr(v) for k, v in d.items()}
            key = {"scenario": "lab_controller", "t_end_s": repr(float(t_end)), "h_s": repr(1e-3), "sample": str(i),
                   "law": law, **plant}
            points.append({"key": key, "ctrl": ctrl, "plant": plant, "t_end": float(t_end), "h": 1e-3})
    return points, ["scenario", "t_end_s", "h_s", "sample", "law"] + list(RANGES)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _f(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


# ---- figures ----------------------------------------------------------------------------------
def gain_map_figure(rows, xname, yname, title, path):
    """Two heat maps (RMS over the last 20 %, convergence time) over xname (log axis) x yname, the
    verdict of each non-converged cell as a letter and the converged region outlined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    xs = sorted({r[xname] for r in rows}, key=float)
    ys = sorted({r[yname] for r in rows}, key=float)
    rms = np.full((len(ys), len(xs)), np.nan)
    tconv = np.full_like(rms, np.nan)
    conv = np.zeros_like(rms)
    verdict = np.full(rms.shape, "", dtype=object)
    for r in rows:
        i, j = ys.index(r[yname]), xs.index(r[xname])
        rms[i, j] = _f(r.get("rms_e_mm"))
        tconv[i, j] = _f(r.get("t_conv_s"))
        verdict[i, j] = r.get("verdict", "")
        conv[i, j] = 1.0 if r.get("verdict") == "converged" else 0.0
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    panels = [(rms, "RMS e over the last 20 % [mm]", LogNorm(vmin=np.nanmin(rms), vmax=np.nanmax(rms))),
              (tconv, "convergence time t_conv [s]", None)]
    for ax, (data, label, norm) in zip(axes, panels):
        m = ax.pcolormesh(np.arange(len(xs) + 1), np.arange(len(ys) + 1), np.ma.masked_invalid(data),
                          norm=norm, cmap="viridis", shading="flat")
        fig.colorbar(m, ax=ax, label=label)
        for i in range(len(ys)):
            for j in range(len(xs)):
                v = data[i, j]
                txt = ("-" if not np.isfinite(v) else f"{v:.3g}") + (f"\n{VERDICT_MARK.get(verdict[i, j], '?')}"
                                                                     if verdict[i, j] != "converged" else "")
                ax.text(j + 0.5, i + 0.5, txt, ha="center", va="center", fontsize=8, color="white")
        if 0 < conv.sum() < conv.size:  # the boundary of the converged region (cell edges)
            for i in range(len(ys)):
                for j in range(len(xs)):
                    if conv[i, j]:
                        for di, dj, seg in ((0, 1, ([j + 1, j + 1], [i, i + 1])), (0, -1, ([j, j], [i, i + 1])),
                                            (1, 0, ([j, j + 1], [i + 1, i + 1])), (-1, 0, ([j, j + 1], [i, i]))):
                            ii, jj = i + di, j + dj
                            if 0 <= ii < len(ys) and 0 <= jj < len(xs) and not conv[ii, jj]:
                                ax.plot(*seg, color="red", lw=2.5)
        ax.set_xticks(np.arange(len(xs)) + 0.5, xs)
        ax.set_yticks(np.arange(len(ys)) + 0.5, ys)
        ax.set_xlabel(f"{xname} (log grid)")
        ax.set_ylabel(yname)
    fig.suptitle(f"{title}: red line = edge of the converged region; letters: d drifting, O oscillating, "
                 f"X diverged, u unsettled", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def robustness_figure(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 1 + len(RANGES), figsize=(3.0 * (1 + len(RANGES)), 3.8), constrained_layout=True)
    colors = dict(zip(LAWS, ("tab:gray", "tab:blue", "tab:orange")))
    ok = [r for r in rows if r.get("status") == "ok"]
    ax = axes[0]
    for k, law in enumerate(LAWS):
        vals = [_f(r["rms_e_mm"]) for r in ok if r["law"] == law]
        conv = [r.get("verdict") == "converged" for r in ok if r["law"] == law]
        x = k + np.linspace(-0.15, 0.15, max(1, len(vals)))[: len(vals)]
        ax.scatter(x, vals, c=colors[law], marker="o", s=[30 if c else 60 for c in conv],
                   edgecolors=["none" if c else "red" for c in conv])
        if vals:
            ax.hlines(np.median(vals), k - 0.3, k + 0.3, color="k")
    ax.set_xticks(range(len(LAWS)), ["fixed", "MIT diff.", "sign-sign diff."], rotation=20)
    ax.set_yscale("log")
    ax.set_ylabel("RMS e over the last 20 % [mm]")
    ax.set_title("per law (bar: median;\nred edge: not converged)", fontsize=9)
    for ax, name in zip(axes[1:], RANGES):
        scale = 1e-5 if name == "p_s" else 1.0
        for law in LAWS:
            sel = [r for r in ok if r["law"] == law]
            ax.scatter([_f(r[name]) * scale for r in sel], [_f(r["rms_e_mm"]) for r in sel], c=colors[law],
                       s=18, label=law)
        ax.set_yscale("log")
        ax.set_xlabel(name + (" [bar]" if name == "p_s" else ""))
    axes[1].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---- the command ----------------------------------------------------------------------------------
def summary_lines(gain_rows, robust_rows):
    lines = []
    for (kind, sc), rows in gain_rows.items():
        counts = {}
        for r in rows:
            counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        lines.append(f"gain map {kind} {sc}: " + ", ".join(f"{n} {v}" for v, n in sorted(counts.items())))
    for law in LAWS:
        sel = [r for r in robust_rows if r["law"] == law]
        vals = [_f(r["rms_e_mm"]) for r in sel if r["status"] == "ok"]
        nconv = sum(r["verdict"] == "converged" for r in sel)
        if vals:
            lines.append(f"robustness {law}: RMS median {np.median(vals):.3g} mm, max {np.max(vals):.3g} mm, "
                         f"converged {nconv}/{len(sel)}")
    return lines


def add_arguments(ap):
    ap.add_argument("--quick", action="store_true", help="small grids, 200 s runs (CI)")
    ap.add_argument("--only", choices=("gain", "robustness"), help="one of the two studies")
    ap.add_argument("--out", type=Path, default=RESULTS / "studies", help="output directory (default results/studies)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="LocalCluster worker processes (default: the cores available)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="address of a running dask scheduler")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar or per-point lines")
    sweep.add_engine_argument(ap)


def run(a):
    cfg = QUICK if a.quick else FULL
    if a.workers is not None and a.workers < 1:
        raise UserError(f"--workers {a.workers}: must be >= 1")
    out = Path(a.out)
    jobs = []  # (name, points, key columns)
    if a.only in (None, "gain"):
        for kind in ("mit", "ss"):
            for sc in cfg["scenarios"]:
                pts, cols = gain_points(kind, cfg[kind], sc, cfg["t_end"])
                jobs.append((f"gain_{kind}_{sc}", pts, cols))
    if a.only in (None, "robustness"):
        pts, cols = robustness_points(cfg["samples"], cfg["t_end"])
        jobs.append(("robustness", pts, cols))
    total, wall = 0, 0.0
    with sweep.dask_client(a.workers, a.scheduler) as client:
        for name, pts, cols in jobs:
            print(f"studies: {name}: {len(pts)} points of {cfg['t_end']:g} s", flush=True)
            rows, skipped, w = sweep.run_points(pts, cols, out / name / "sweep.csv", client,
                                                progress=not a.no_progress, engine=a.engine)
            total += len(rows)
            wall += w
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    gain_rows = {}
    for name, _, _ in jobs:
        rows = read_csv(out / name / "sweep.csv")
        if name.startswith("gain_"):
            _, kind, sc = name.split("_", 2)
            gain_rows[kind, sc] = rows
            x, y = ("gamma_mit", "kp") if kind == "mit" else ("gamma_ss", "k_e")
            law = "differential MIT" if kind == "mit" else "differential sign-sign"
            gain_map_figure(rows, x, y, f"{law}, {sc}, {cfg['t_end']:g} s", figs / f"{name}.png")
        else:
            robustness_figure(rows, figs / "robustness.png")
    robust_rows = read_csv(out / "robustness" / "sweep.csv") if (out / "robustness" / "sweep.csv").is_file() else []
    lines = summary_lines(gain_rows, robust_rows)
    lines.append(f"{total} points run in {wall:.0f} s of wall time"
                 + (f" ({60 * total / wall:.1f} runs/min)" if wall > 0 else ""))
    (out / "summary.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"studies: figures in {figs}, rows in {out}/*/sweep.csv")
    failed = sum(r["status"] != "ok" for name, _, _ in jobs for r in read_csv(out / name / "sweep.csv"))
    return 1 if failed else 0
