"""Command line: ``python -m knuckle_cosim {run,scenarios,figures,validate,system,sweep,studies,gym} [--help]``.

A bad argument or a parameter the FMU refuses ends in one line on stderr and exit status 2
(a failure of an FMU call during a run: one line, exit status 1); ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import figures, scenarios, validate
from .errors import RunError, UserError

RUN_EPILOG = """\
NAME=VALUE: a parameter or an input of the FMU, typed from its model description. A Real takes
an optional unit, the variable's unit or one of its display units (p_s=180bar, x0=50mm); an
Enumeration takes an item name or its value (law=mit or law=2); a Boolean true/false.

examples:
  python -m knuckle_cosim run --ctrl law=mit_differential --plant K_out=0.88 --t-end 1000
  python -m knuckle_cosim run --ctrl law=fixed --scheme jacobi --h 0.01 --csv results/fixed_jacobi.csv
  python -m knuckle_cosim run --fmi 3 --ctrl law=sign_sign_differential --t-end 200
  python -m knuckle_cosim run --list
"""


class Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (exit status 2, as argparse's own)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _num(v):
    if isinstance(v, float):
        return "nan" if v != v else f"{v:.10g}"
    if isinstance(v, list):
        return "[" + ", ".join(_num(x) for x in v) + "]"
    return str(v)


def cmd_run(a):
    from . import CTRL_FMU, CTRL_FMU3, PLANT_FMU, PLANT_FMU3, metrics
    from .cosim import run_closed_loop
    from .fmu import build_fmus, list_variables, parse_assignments
    from .progress import Progress

    if a.build:
        build_fmus()
    fmus = (CTRL_FMU3, PLANT_FMU3) if a.fmi == "3" else (CTRL_FMU, PLANT_FMU)
    if a.list:
        list_variables(fmus)
        return 0
    ctrl, plant = parse_assignments(a.ctrl), parse_assignments(a.plant)
    with Progress(1, a.t_end, enabled=not a.quiet) as prog:
        res = run_closed_loop(ctrl, plant, t_end=a.t_end, h=a.h, scheme=a.scheme, progress=prog.advance,
                              ctrl_fmu=fmus[0], plant_fmu=fmus[1])
    m = metrics.compute(res, window=tuple(a.window))
    n = len(res.t) - 1
    print(f"wall time {res.wall_time:.2f} s for {n} steps ({1e6 * res.wall_time / n:.1f} us/step)")
    for k, v in m.items():
        print(f"  {k:28s} {_num(v)}")
    if a.csv:
        res.write_csv(a.csv, a.csv_dt)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({k: (None if isinstance(v, float) and v != v else v) for k, v in m.items()},
                                     indent=2, default=float))
    return 0


def build_parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show the Python traceback of an error")
    ap = Parser(prog="knuckle_cosim", description=__doc__, parents=[common],
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND", parser_class=Parser)

    from . import cosim

    r = sub.add_parser("run", parents=[common], help="one closed loop (controller + plant)",
                       description=cosim.__doc__, epilog=RUN_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--ctrl", nargs="*", default=[], metavar="NAME=VALUE", help="controller parameters")
    r.add_argument("--plant", nargs="*", default=[], metavar="NAME=VALUE", help="plant parameters and inputs")
    r.add_argument("--t-end", type=float, default=1000.0, help="stop time [s] (default 1000)")
    r.add_argument("--h", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    r.add_argument("--scheme", choices=cosim.SCHEMES, default="gauss-seidel")
    r.add_argument("--fmi", choices=("2", "3"), default="2",
                   help="which edition of the FMUs: 2 = target/fmu/*.fmu (FMI 2.0, default), "
                        "3 = target/fmu/fmi3/*.fmu (FMI 3.0)")
    r.add_argument("--csv", type=Path, help="write the decimated record to this CSV file")
    r.add_argument("--csv-dt", type=float, default=0.01, help="CSV sample interval [s] (default 0.01)")
    r.add_argument("--json", type=Path, help="write the metrics to this JSON file")
    r.add_argument("--window", type=float, nargs=2, default=(800.0, 1000.0), metavar=("T0", "T1"),
                   help="metrics window [s] (default 800 1000; a shorter run uses its last 20 %%)")
    r.add_argument("--quiet", action="store_true", help="no progress display")
    r.add_argument("--build", action="store_true", help="run scripts/build_fmus.sh if the FMUs are missing")
    r.add_argument("--list", action="store_true", help="list the variables of both FMUs (fmpy dump) and exit")
    r.set_defaults(func=cmd_run)

    from . import engine_bench, gym_env, linearize, me_loop, studies, sweep, system

    # (command, module with add_arguments/run and a docstring, help line, returns an exit status)
    commands = [
        ("scenarios", scenarios, "all scenarios, robustness cases and tables", True),
        ("figures", figures, "the PNG figures from a scenarios run", True),
        ("validate", validate, "fmpy validation and standalone runs of each FMU", True),
        ("system", system, "write the SSP of the loop and the container FMU", True),
        ("sweep", sweep, "a parameter grid of closed loops on Dask", True),
        ("studies", studies, "the adaptation-gain map and the robustness study on Dask", True),
        ("engine-bench", engine_bench, "a study point: engine vs Python master vs C master; Dask 1 vs 2 workers",
         True),
        ("linearize", linearize, "A, B, C, D of the plant, its modes and Bode plots", False),
        ("me-loop", me_loop, "the closed loop with the plant in Model Exchange (solve_ivp)", False),
        ("gym", gym_env, "the plant as a Gymnasium environment: example policies, --bench", True),
    ]
    for name, module, help_text, returns_status in commands:
        p = sub.add_parser(name, parents=[common], help=help_text, description=module.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        # linearize and me-loop return their results (for the tests), not an exit status
        p.set_defaults(func=module.run if returns_status else (lambda a, run=module.run: run(a) and 0))
    return ap


def main(argv=None):
    a = build_parser().parse_args(argv)
    try:
        return a.func(a) or 0
    except (UserError, RunError) as e:
        if a.debug:
            raise
        print(f"knuckle_cosim {a.cmd}: error: {e}", file=sys.stderr)
        return e.exit_status
    except BrokenPipeError:  # e.g. piped into head: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print(f"knuckle_cosim {a.cmd}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: still one line, the traceback with --debug
        if a.debug:
            raise
        print(f"knuckle_cosim {a.cmd}: internal error: {type(e).__name__}: {e} (--debug shows the traceback)",
              file=sys.stderr)
        return 1
