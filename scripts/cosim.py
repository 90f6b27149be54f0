#!/usr/bin/env python3
"""Closed-loop co-simulation of the AdaptiveFeedforward controller FMU and the KnuckleCylinder plant FMU.

Coupling (fixed communication step h, default 1 ms):
* Gauss-Seidel (default), controller first: ctrl.x = plant.x(t); ctrl.doStep(t, h);
  plant.u = ctrl.u (the command the controller sampled at t from x(t), held over [t, t+h));
  plant.doStep(t, h). This is the paper's loop with no extra delay.
* Jacobi: ctrl.x = plant.x(t) and plant.u = ctrl.u(t) (both outputs at t, i.e. the command of the
  previous sample: one step of delay), then both doStep(t, h).

The master loop uses the FMUs' raw fmi2GetReal/fmi2SetReal/fmi2DoStep through ctypes with integer
addresses into preallocated numpy arrays: every step's outputs are written straight into row i of a
(steps+1) x signals array, and inputs are read from there, so there is no per-step allocation.
Metrics are computed from every step (scripts/metrics.py); CSV files are decimated (default 10 ms).

Examples:
    python scripts/cosim.py --ctrl law=mit_differential --plant K_out=0.88 --t-end 1000
    python scripts/cosim.py --ctrl law=1 --scheme jacobi --h 0.01 --csv results/fixed_jacobi.csv
    python scripts/cosim.py --list
"""

from __future__ import annotations

import argparse
import json
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fmuio  # noqa: E402
import metrics as _metrics  # noqa: E402

CTRL_SIGNALS = ["u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"]
PLANT_SIGNALS = ["x", "v", "p_A", "p_B", "p_A1", "p_B1", "p_P", "u_s", "u_cbv_a", "u_cbv_b", "Q_in", "F_cyl"]
# Controller parameters read back after initialization (for the metrics: theory, law, areas).
CTRL_INFO = ["law", "kp", "A_piston", "A_annulus", "Q_max", "k_ff_pos", "k_ff_neg", "deadband_compensation"]
SCHEMES = ("gauss-seidel", "jacobi")


@dataclass
class Result:
    """Full-resolution record of one closed-loop run (row i = communication point t_i = i*h)."""

    t: np.ndarray
    ctrl: dict
    plant: dict
    h: float
    scheme: str
    ctrl_params: dict
    plant_params: dict
    ctrl_info: dict
    wall_time: float
    label: str = ""
    extra: dict = field(default_factory=dict)

    def __getitem__(self, name):
        if name == "t":
            return self.t
        if name in self.ctrl:
            return self.ctrl[name]
        if name in self.plant:
            return self.plant[name]
        raise KeyError(name)

    def decimated(self, dt=0.01):
        k = max(1, int(round(dt / self.h)))
        cols = {"time": self.t[::k]}
        for name, a in self.ctrl.items():
            cols[name] = a[::k]
        for name, a in self.plant.items():
            cols["plant_" + name if name in self.ctrl else name] = a[::k]
        return cols

    def write_csv(self, path, dt=0.01, columns=None):
        """Decimated CSV; ``columns`` selects a subset (default: every recorded signal)."""
        cols = self.decimated(dt)
        if columns is not None:
            cols = {k: v for k, v in cols.items() if k == "time" or k in columns}
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        data = np.column_stack(list(cols.values()))
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.8g")


def run_closed_loop(
    ctrl_params=None,
    plant_params=None,
    t_end=1000.0,
    h=1e-3,
    scheme="gauss-seidel",
    ctrl_fmu=None,
    plant_fmu=None,
    progress=True,
    progress_every=100.0,
    label="",
) -> Result:
    """Run the closed loop and return every communication point."""
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, not {scheme!r}")
    if not (h > 0 and t_end > 0):
        raise ValueError("h and t_end must be > 0")
    ctrl_params = dict(ctrl_params or {})
    plant_params = dict(plant_params or {})
    n = int(round(t_end / h))
    ctrl = fmuio.Slave(ctrl_fmu or fmuio.CTRL_FMU, instance_name="controller")
    plant = fmuio.Slave(plant_fmu or fmuio.PLANT_FMU, instance_name="plant")
    try:
        c_names = [s for s in CTRL_SIGNALS if s in ctrl.vars]
        p_names = [s for s in PLANT_SIGNALS if s in plant.vars]
        for need, names in (("u", c_names), ("x", p_names)):
            if need not in names:
                raise KeyError(f"required output {need!r} missing")
        rec_c = np.zeros((n + 1, len(c_names)))
        rec_p = np.zeros((n + 1, len(p_names)))
        c_vrs = ctrl.vr_array(c_names)
        p_vrs = plant.vr_array(p_names)
        vr_cx = ctrl.vr_array(["x"])
        vr_pu = plant.vr_array(["u"])

        # Initialization: the plant's outputs are valid after its exitInitializationMode; the
        # controller's first sample (t0) is computed from the plant's x(t0).
        plant.initialize(0.0, t_end, plant_params)
        plant.c_get_real(plant.component, p_vrs, len(p_names), rec_p.ctypes.data)
        x0 = float(rec_p[0, p_names.index("x")])
        ctrl.initialize(0.0, t_end, ctrl_params, inputs={"x": x0})
        ctrl.c_get_real(ctrl.component, c_vrs, len(c_names), rec_c.ctypes.data)
        info = {}
        for k in CTRL_INFO:
            if k in ctrl.vars:
                info[k] = ctrl.get(k)

        cc, pc = ctrl.component, plant.component
        c_get, c_set, c_do = ctrl.c_get_real, ctrl.c_set_real, ctrl.c_do_step
        p_get, p_set, p_do = plant.c_get_real, plant.c_set_real, plant.c_do_step
        ncs, nps = len(c_names), len(p_names)
        crow, prow = rec_c.strides[0], rec_p.strides[0]
        cbase, pbase = rec_c.ctypes.data, rec_p.ctypes.data
        off_x = p_names.index("x") * rec_p.strides[1]
        off_u = c_names.index("u") * rec_c.strides[1]
        jacobi = scheme == "jacobi"
        every = max(1, int(round(progress_every / h)))
        wall0 = _time.perf_counter()

        ca, pa = cbase, pbase  # addresses of row i
        for i in range(n):
            t = i * h
            c_set(cc, vr_cx, 1, pa + off_x)  # ctrl.x = plant.x(t)
            if jacobi:
                p_set(pc, vr_pu, 1, ca + off_u)  # plant.u = ctrl.u(t)
            s = c_do(cc, t, h, 1)
            if s > 1:
                raise RuntimeError(f"controller fmi2DoStep(t={t}) returned status {s}")
            ca += crow
            pa += prow
            c_get(cc, c_vrs, ncs, ca)
            if not jacobi:
                p_set(pc, vr_pu, 1, ca + off_u)  # plant.u = the command sampled at t from x(t)
            s = p_do(pc, t, h, 1)
            if s > 1:
                raise RuntimeError(f"plant fmi2DoStep(t={t}) returned status {s}")
            p_get(pc, p_vrs, nps, pa)
            if progress and (i + 1) % every == 0:
                el = _time.perf_counter() - wall0
                print(f"[{label or 'cosim'}] t = {(i + 1) * h:7.1f} s  wall {el:6.1f} s", file=sys.stderr, flush=True)
        wall = _time.perf_counter() - wall0
    finally:
        ctrl.close()
        plant.close()

    t = np.arange(n + 1) * h
    return Result(
        t=t,
        ctrl={k: rec_c[:, j] for j, k in enumerate(c_names)},
        plant={k: rec_p[:, j] for j, k in enumerate(p_names)},
        h=h,
        scheme=scheme,
        ctrl_params=ctrl_params,
        plant_params=plant_params,
        ctrl_info=info,
        wall_time=wall,
        label=label,
    )


def list_variables():
    for path in (fmuio.CTRL_FMU, fmuio.PLANT_FMU):
        from fmpy.model_description import read_model_description

        md = read_model_description(str(path))
        print(f"# {md.modelName} ({path.name})")
        for v in md.modelVariables:
            print(f"  {v.name:24s} {v.causality:20s} {v.variability:10s} {v.type:12s} start={v.start} {v.unit or ''}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ctrl", nargs="*", default=[], metavar="NAME=VALUE", help="controller parameters")
    ap.add_argument("--plant", nargs="*", default=[], metavar="NAME=VALUE", help="plant parameters/inputs")
    ap.add_argument("--t-end", type=float, default=1000.0, help="stop time [s] (default 1000)")
    ap.add_argument("--h", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    ap.add_argument("--scheme", choices=SCHEMES, default="gauss-seidel")
    ap.add_argument("--csv", type=Path, help="write the decimated record to this CSV file")
    ap.add_argument("--csv-dt", type=float, default=0.01, help="CSV sample interval [s] (default 0.01)")
    ap.add_argument("--json", type=Path, help="write the metrics to this JSON file")
    ap.add_argument("--window", type=float, nargs=2, default=(800.0, 1000.0), help="metrics window [s]")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    ap.add_argument("--build", action="store_true", help="run scripts/build_fmus.sh if the FMUs are missing")
    ap.add_argument("--list", action="store_true", help="list the variables of both FMUs and exit")
    a = ap.parse_args(argv)
    if a.build:
        fmuio.build_fmus()
    if a.list:
        list_variables()
        return 0
    res = run_closed_loop(
        fmuio.parse_assignments(a.ctrl),
        fmuio.parse_assignments(a.plant),
        t_end=a.t_end,
        h=a.h,
        scheme=a.scheme,
        progress=not a.quiet,
    )
    m = _metrics.compute(res, window=tuple(a.window))
    print(f"wall time {res.wall_time:.2f} s for {len(res.t) - 1} steps "
          f"({1e6 * res.wall_time / (len(res.t) - 1):.1f} us/step)")
    for k, v in m.items():
        print(f"  {k:28s} {v}")
    if a.csv:
        res.write_csv(a.csv, a.csv_dt)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({k: (None if isinstance(v, float) and v != v else v) for k, v in m.items()},
                                     indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
