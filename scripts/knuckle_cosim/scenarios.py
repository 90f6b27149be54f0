"""Scenarios of the paper reproduction, run in parallel, with the tables and the robustness check.

Scenarios (plant spec §6-7), each run with every law of the controller's ControlLaw enumeration
(read from its model description; 1000 s each):
* ``nominal``: plant defaults, controller defaults.
* ``lab``: plant K_out = 0.88, K_in = 1.20, plant deadband +0.23/-0.29; controller deadband
  compensation on with +0.21/-0.31 (paper Table 4).

Robustness (nominal, fixed and mit_differential): Gauss-Seidel vs Jacobi and 1 ms vs 10 ms
(each relative to Gauss-Seidel at 1 ms); relative differences of the RMS error. With both
scenarios, five laws and the robustness cases that makes 16 runs.

Outputs under results/: metrics.csv, metrics.json, metrics.md, paper_tables.md,
robustness.{csv,json,md}, runs/<scenario>_<law>.csv (10 ms decimated records) and runs/*.npz (for
the figures).
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing as mp
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

import numpy as np
from fmpy.model_description import read_model_description

from . import CTRL_FMU, RESULTS
from . import metrics as _metrics
from .cosim import run_closed_loop
from .errors import UserError
from .progress import Progress

# Signals of the per-run files (10 ms decimated): CSV for people, npz (float32) for the figures.
CSV_COLUMNS = ["x_ref", "v_ref", "x", "v", "e", "u", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg",
               "p_A", "p_B", "u_s"]
FIG_COLUMNS = ["x_ref", "v_ref", "x", "v", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"]
REFERENCE_LAW = "fixed"  # the "vs fixed" column and the paper's comparison
ROBUSTNESS_LAWS = ("fixed", "mit_differential")

SCENARIOS = {
    "nominal": {"ctrl": {}, "plant": {}},
    "lab": {
        "ctrl": {"deadband_compensation": "true", "u_db_pos": "0.21", "u_db_neg": "-0.31"},
        "plant": {"K_out": "0.88", "K_in": "1.20", "u_db_pos_pl": "0.23", "u_db_neg_pl": "-0.29"},
    },
}


def control_laws(ctrl_fmu=CTRL_FMU):
    """Item names of the controller's ``law`` enumeration (ControlLaw), in declaration order."""
    md = read_model_description(str(ctrl_fmu))
    law = next((v for v in md.modelVariables if v.name == "law"), None)
    if law is None or law.declaredType is None:
        raise UserError(f"{ctrl_fmu.name} has no enumeration parameter 'law'")
    return [i.name for i in law.declaredType.items]


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


_COUNTER = None  # simulated seconds done, shared by the worker processes


def _init_worker(counter):
    global _COUNTER
    _COUNTER = counter


def _count(seconds):
    with _COUNTER.get_lock():
        _COUNTER.value += seconds


def job(spec, progress=None):
    """Run one closed-loop case (in a worker process); save the records, return the metrics."""
    if progress is None and _COUNTER is not None:
        progress = _count
    res = run_closed_loop(
        spec["ctrl"], spec["plant"], t_end=spec["t_end"], h=spec["h"], scheme=spec["scheme"],
        progress=progress, label=spec["label"],
    )
    m = _metrics.compute(res, window=spec["window"])
    m["scenario"] = spec["scenario"]
    m["case"] = spec["label"]
    out = Path(spec["out_dir"])
    if spec.get("save", True):
        res.write_csv(out / "runs" / f"{spec['label']}.csv", dt=0.01, columns=CSV_COLUMNS)
        cols = {k: v.astype(np.float32) for k, v in res.decimated(0.01).items() if k in FIG_COLUMNS}
        cols["time"] = res.decimated(0.01)["time"]
        np.savez_compressed(out / "runs" / f"{spec['label']}.npz", **cols)
    return m


def make_spec(scenario, law, t_end, h=1e-3, scheme="gauss-seidel", label=None, out_dir=RESULTS,
              window=(800.0, 1000.0), save=True):
    sc = SCENARIOS[scenario]
    ctrl = dict(sc["ctrl"])
    ctrl["law"] = law  # an item name of ControlLaw; the master checks it against the FMU
    return {
        "scenario": scenario,
        "law": law,
        "ctrl": ctrl,
        "plant": dict(sc["plant"]),
        "t_end": t_end,
        "h": h,
        "scheme": scheme,
        "label": label or f"{scenario}_{law}",
        "out_dir": str(out_dir),
        "window": window,
        "save": save,
    }


def _summary(m):
    return (f"{m['case']}: {m['t_end_s']:g} s simulated in {m['wall_time_s']:.1f} s wall, "
            f"RMS e {m['rms_e_mm']:.3f} mm")


def run_jobs(specs, workers, show_progress=True):
    """Run the specs on ``workers`` processes; metrics in the order of ``specs``."""
    out = [None] * len(specs)
    with Progress(len(specs), sum(s["t_end"] for s in specs), enabled=show_progress) as prog:
        if workers <= 1 or len(specs) == 1:
            for k, s in enumerate(specs):
                out[k] = job(s, progress=prog.advance)
                prog.run_done(_summary(out[k]))
            return out
        ctx = mp.get_context("spawn")
        counter = ctx.Value("d", 0.0)
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                 initargs=(counter,)) as ex:
            futures = {ex.submit(job, s): k for k, s in enumerate(specs)}
            pending = set(futures)
            try:
                while pending:
                    done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    prog.set_seconds(counter.value)
                    for f in sorted(done, key=futures.get):
                        out[futures[f]] = f.result()  # a worker's error is raised here
                        prog.run_done(_summary(out[futures[f]]))
            except BaseException:
                for f in pending:
                    f.cancel()
                raise
    return out


# ---- tables -------------------------------------------------------------------------------
def columns(window="800-1000 s"):
    """The metrics table's columns: (key, header, format)."""
    return [
        ("scenario", "scenario", "{}"),
        ("law", "law", "{}"),
        ("rms_e_mm", f"RMS e {window} [mm]", "{:.3f}"),
        ("max_abs_e_mm", f"max abs e {window} [mm]", "{:.2f}"),
        ("rms_reduction_pct", "RMS vs fixed [%]", "{:+.1f}"),
        ("z_ff_pos_final", "z+ final [s/m]", "{:.3f}"),
        ("z_ff_pos_diff_pct", "z+ vs A/Qmax [%]", "{:+.2f}"),
        ("z_ff_neg_final", "z- final [s/m]", "{:.3f}"),
        ("z_ff_neg_diff_pct", "z- vs Aa/Qmax [%]", "{:+.2f}"),
        ("t_band_z_pos_s", "z+ 2% band [s]", "{:.0f}"),
        ("t_band_z_neg_s", "z- 2% band [s]", "{:.0f}"),
        ("z_ratio_neg_pos", "z-/z+ (phi 0.556)", "{:.3f}"),
        ("ff_share_pct", "ff share while moving (v_ref != 0) [%]", "{:.1f}"),
        ("max_abs_e_first100s_mm", "max abs e 0-100 s [mm]", "{:.1f}"),
        ("v_ripple_rms_mm_s", "v ripple cruise [mm/s]", "{:.2f}"),
        ("min_p_A_bar", "min p_A [bar]", "{:.1f}"),
        ("min_p_B_bar", "min p_B [bar]", "{:.1f}"),
        ("wall_time_s", "wall [s]", "{:.1f}"),
    ]


def _fmt(fmt, v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    try:
        return fmt.format(v)
    except (ValueError, TypeError):
        return str(v)


def markdown_table(rows, columns):
    head = "| " + " | ".join(c[1] for c in columns) + " |"
    sep = "|" + "|".join("---" for _ in columns) + "|"
    lines = [head, sep]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(c[2], r.get(c[0])) for c in columns) + " |")
    return "\n".join(lines)


def _json_clean(v):
    """NaN (not applicable, e.g. a settling time of the fixed law) becomes null in JSON."""
    if isinstance(v, dict):
        return {k: _json_clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_clean(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return None if math.isnan(v) else float(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def write_rows(rows, stem, columns, out_dir=RESULTS):
    out_dir.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r})
    with open(out_dir / f"{stem}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in keys})
    (out_dir / f"{stem}.json").write_text(json.dumps(_json_clean(rows), indent=2))
    md = markdown_table(rows, columns)
    (out_dir / f"{stem}.md").write_text(md + "\n")
    return md


ROBUST_COLUMNS = [
    ("law", "law", "{}"),
    ("case", "case", "{}"),
    ("scheme", "scheme", "{}"),
    ("h_s", "h [s]", "{:g}"),
    ("rms_e_mm", "RMS e [mm]", "{:.4f}"),
    ("rel_diff_pct", "RMS e vs GS 1 ms [%]", "{:+.2f}"),
    ("z_ff_pos_final", "z+ final", "{:.3f}"),
    ("z_ff_neg_final", "z- final", "{:.3f}"),
    ("wall_time_s", "wall [s]", "{:.1f}"),
]


# Paper Tables 3 (simulation) and 5 (experiment): RMS error after convergence [mm].
PAPER_RMS = {"nominal": {"mit_differential": 1.6, "sign_sign_differential": 2.1, "fixed": 2.1},
             "lab": {"mit_differential": 5.2, "sign_sign_differential": 5.3, "fixed": 24.9}}


def paper_table(rows):
    """The analogue of the paper's Tables 3/5: RMS per law, ours next to the paper's."""
    by = {(r["scenario"], r["law"]): r for r in rows}
    laws = ["mit_differential", "sign_sign_differential", "fixed"]
    lines = ["| scenario (paper table) | " + " | ".join(f"{law} ours / paper [mm]" for law in laws)
             + " | reduction MIT vs fixed ours / paper |", "|---|---|---|---|---|"]
    for scen, tab in (("nominal", "Table 3, simulation"), ("lab", "Table 5, experiment")):
        if (scen, "fixed") not in by:
            continue
        cells = []
        for law in laws:
            r = by.get((scen, law))
            cells.append(f"{r['rms_e_mm']:.2f} / {PAPER_RMS[scen][law]:.1f}" if r else "–")
        p = PAPER_RMS[scen]
        paper_red = 100.0 * (p["mit_differential"] - p["fixed"]) / p["fixed"]
        r = by.get((scen, "mit_differential"))
        ours = f"{r['rms_reduction_pct']:+.0f} %" if r else "–"
        lines.append(f"| {scen} ({tab}) | " + " | ".join(cells) + f" | {ours} / {paper_red:+.0f} % |")
    return "\n".join(lines)


def robustness_rows(base_rows, extra_rows, limit_pct=5.0):
    base = {r["law"]: r for r in base_rows if r["scenario"] == "nominal"}
    rows = []
    for law in ("fixed", "mit_differential"):
        b = base.get(law)
        if b is None:
            continue
        rows.append(dict(b, rel_diff_pct=0.0, case=f"nominal_{law}"))
        for r in extra_rows:
            if r["law"] == law:
                d = 100.0 * (r["rms_e_mm"] - b["rms_e_mm"]) / b["rms_e_mm"]
                rows.append(dict(r, rel_diff_pct=d, within_limit=abs(d) < limit_pct))
    return rows


def add_arguments(ap):
    ap.add_argument("--t-end", type=float, default=1000.0, help="simulated time per run [s] (default 1000)")
    ap.add_argument("--h", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    ap.add_argument("--only", choices=sorted(SCENARIOS), nargs="*", help="scenarios to run (default all)")
    ap.add_argument("--laws", nargs="*", metavar="LAW",
                    help="ControlLaw items to run (default every item of the controller's enumeration)")
    ap.add_argument("--no-robustness", action="store_true", help="skip the coupling-scheme and step cases")
    ap.add_argument("--workers", type=int, default=default_workers(),
                    help=f"worker processes (default: the cores available, here {default_workers()})")
    ap.add_argument("--out", type=Path, default=RESULTS, help="output directory (default results/)")
    ap.add_argument("--no-progress", action="store_true", help="no progress display or per-run lines")


def run(a):
    if not (a.t_end > 0 and a.h > 0):
        raise UserError(f"--t-end {a.t_end} and --h {a.h}: both must be > 0")
    if a.workers < 1:
        raise UserError(f"--workers {a.workers}: must be >= 1")
    window = (0.8 * a.t_end, a.t_end) if a.t_end < 1000.0 else (800.0, 1000.0)
    scen = a.only or list(SCENARIOS)
    items = control_laws()
    laws = a.laws or items
    for law in list(laws) + [REFERENCE_LAW, *ROBUSTNESS_LAWS]:
        if law not in items:
            raise UserError(f"law {law!r} is not an item of ControlLaw; allowed: {', '.join(items)}")
    specs = [make_spec(s, law, a.t_end, a.h, out_dir=a.out, window=window) for s in scen for law in laws]
    rob_specs = []
    if not a.no_robustness and "nominal" in scen:
        for law in ROBUSTNESS_LAWS:
            if law in laws:
                rob_specs.append(make_spec("nominal", law, a.t_end, a.h, scheme="jacobi",
                                           label=f"nominal_{law}_jacobi_1ms", out_dir=a.out, window=window))
                rob_specs.append(make_spec("nominal", law, a.t_end, 10 * a.h,
                                           label=f"nominal_{law}_gs_10ms", out_dir=a.out, window=window))
                rob_specs.append(make_spec("nominal", law, a.t_end, 10 * a.h, scheme="jacobi",
                                           label=f"nominal_{law}_jacobi_10ms", out_dir=a.out, window=window))
    (a.out / "runs").mkdir(parents=True, exist_ok=True)
    workers = min(a.workers, len(specs) + len(rob_specs))
    t0 = time.perf_counter()
    all_rows = run_jobs(specs + rob_specs, workers, show_progress=not a.no_progress)
    wall = time.perf_counter() - t0
    rows = _metrics.add_reduction(all_rows[: len(specs)])
    w = f"{window[0]:g}-{window[1]:g} s"
    md = write_rows(rows, "metrics", columns(w), out_dir=a.out)
    print(f"\n## Closed-loop metrics ({a.t_end:g} s per run, h = {a.h:g} s, window {w})\n")
    print(md)
    pt = paper_table(rows)
    (a.out / "paper_tables.md").write_text(pt + "\n")
    print("\n## RMS error after convergence, analogue of the paper's Tables 3 and 5\n")
    print(pt)
    if rob_specs:
        rr = robustness_rows(rows, all_rows[len(specs):])
        md = write_rows(rr, "robustness", ROBUST_COLUMNS, out_dir=a.out)
        print("\n## Robustness: coupling scheme and communication step (nominal)\n")
        print(md)
        worst = {k: max((abs(r["rel_diff_pct"]) for r in rr if r["scheme"] == k), default=0.0)
                 for k in ("gauss-seidel", "jacobi")}
        print(f"\nlargest relative RMS difference against Gauss-Seidel at 1 ms (spec expects < 5 %): "
              f"{worst['gauss-seidel']:.2f} % with Gauss-Seidel, {worst['jacobi']:.2f} % with Jacobi")
        print("(Jacobi feeds the plant the command of the previous sample: one communication step of extra "
              "loop delay, 10 ms at h = 10 ms)")
    print(f"\n{len(specs) + len(rob_specs)} runs in {wall:.1f} s wall with {workers} worker processes")
    return 0
