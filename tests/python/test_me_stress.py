"""The plant as Model Exchange under controllers that misbehave (issue 28; the co-simulation
campaign is tests/fmi2/abuse.rs): bang-bang at 5 Hz against a -20 kN load, random steps with
a +300 kN load beyond what the counterbalance valves hold (it yields through the relief into
the extended stop), and a saturating high-gain P controller with references beyond both stops.
Integrated by fmpy's CVode (simulate_fmu) and by scipy's BDF (solve_ivp between communication
points, the FMU's exact Jacobian, as knuckle_cosim.me_loop). No call may answer Discard or Error
(fmpy raises on either), every recorded value is finite, the openings stay in [0, 1], and every
pressure stays >= p_min - P_TOL.

P_TOL: a variable-step solver can step past p_min by its local error before the cut-off rate
(dp/dt = 0 at p_min while falling) stops the pressure; every flow and force sees max(p, p_min),
so the overshoot has no effect (docs/src/operating-envelope.md). Measured here (2026-12-24): at
most 166 Pa below p_min with CVode and 192 Pa with BDF, at relative tolerance 1e-6 (absolute:
10 Pa on the pressures, the nominals times 1e-6); allowed: 0.01 bar, as in
test_model_exchange.py.
"""

import numpy as np
import pytest

pytest.importorskip("scipy")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import FMU2Model  # noqa: E402

from knuckle_cosim.me_loop import STATES, plant_ode  # noqa: E402
PRESSURES = ["p_A1", "p_B1", "p_A", "p_B"]
P_TOL = 1e3  # Pa
RTOL = 1e-6
H = 0.01  # communication step of the BDF runs [s]
KN = 1e3


def bang_bang(t, x):
    return 1.0 if np.sin(2 * np.pi * 5.0 * t) >= 0 else -1.0


def random_steps(seed, t_end, hold=(0.05, 0.5)):
    rng = np.random.default_rng(seed)
    ts, us, t = [], [], 0.0
    while t < t_end:
        ts.append(t)
        us.append(rng.uniform(-1, 1))
        t = round(t + rng.uniform(*hold), 2)  # on the 10 ms grid
    return np.array(ts), np.array(us)


RS_T, RS_U = random_steps(28, 4.0)


def random_u(t, x):
    return float(RS_U[np.searchsorted(RS_T, t + 1e-9, side="right") - 1])


def high_gain_p(t, x):
    ref = 0.65 if t < 1.5 else -0.05
    return 300.0 * (ref - x)  # sent unsaturated: the plant clips it


# (name, command(t, x), F_ext(t), parameters, t_end, open loop?)
CASES = [
    ("bang-bang 5 Hz, F_ext -20 kN", bang_bang, lambda t: -20 * KN, {}, 4.0, True),
    ("random steps, F_ext +300 kN", random_u, lambda t: 300 * KN if t >= 0.5 else 0.0,
     {"x0": 0.45}, 4.0, True),
    ("high-gain P beyond both stops", high_gain_p, lambda t: 0.0, {"x0": 0.55}, 12.0, False),
]


def check(name, solver, rec, p_min):
    """The assertions on a record {variable: array}; returns the lowest pressure - p_min."""
    for k, v in rec.items():
        assert np.isfinite(v).all(), f"{name} ({solver}): {k} not finite"
    for u in ["u_cbv_a", "u_cbv_b"]:
        assert rec[u].min() >= -1e-6 and rec[u].max() <= 1 + 1e-6, (name, solver, u)
    low = min(rec[p].min() for p in PRESSURES) - p_min
    print(f"{name} ({solver}): lowest pressure p_min {low:+.3g} Pa; "
          + ", ".join(f"{p} at p_min (+-{P_TOL:g} Pa) {np.mean(rec[p] <= p_min + P_TOL):.1%}" for p in PRESSURES)
          + f"; x {rec['x'].min():.4f}..{rec['x'].max():.4f} m")
    assert low >= -P_TOL, f"{name} ({solver}): a pressure fell {-low:.3g} Pa below p_min"
    return low


def run_cvode(plant_fmu, case):
    name, cmd, force, params, t_end, _ = case
    # the command as an input table on the 10 ms grid, each step with a repeated time stamp
    grid = np.round(np.arange(0.0, t_end, H), 10)
    rows = []
    for t in grid:
        row = (cmd(t, 0.0), force(t))
        if rows:
            rows.append((t, *rows[-1][1:]))
        rows.append((t, *row))
    rows.append((t_end, *rows[-1][1:]))
    sig = np.array(rows, dtype=[("time", float), ("u", float), ("F_ext", float)])
    return simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", solver="CVode", stop_time=t_end,
                        relative_tolerance=RTOL, input=sig, start_values=params,
                        output=STATES + ["F_cyl", "Q_in", "Q_out"], output_interval=1e-3)


def run_bdf(plant_fmu, case):
    """The plant as ME between communication points of H, scipy's BDF with the exact Jacobian;
    every accepted solver step is recorded."""
    from scipy.integrate import solve_ivp

    name, cmd, force, params, t_end, _ = case
    md = read_model_description(str(plant_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    p = FMU2Model(guid=md.guid, unzipDirectory=extract(str(plant_fmu)),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me-stress")
    p.instantiate()
    p.setupExperiment(startTime=0.0)
    p.enterInitializationMode()
    for k, v in params.items():
        p.setReal([vr[k]], [v])
    p.exitInitializationMode()
    p.newDiscreteStates()
    p.enterContinuousTimeMode()
    y, nom, set_point, rhs, jac = plant_ode(p, vr)

    out = [y.copy()]
    for k in range(int(round(t_end / H))):
        tk, tk1 = k * H, (k + 1) * H
        p.enterEventMode()  # the inputs jump: an input event
        p.setReal([vr["u"], vr["F_ext"]], [cmd(tk, y[0]), force(tk)])
        p.newDiscreteStates()
        p.enterContinuousTimeMode()
        sol = solve_ivp(rhs, (tk, tk1), y, method="BDF", jac=jac, rtol=RTOL, atol=RTOL * nom)
        assert sol.status == 0, f"{name}: solve_ivp failed at t = {tk}: {sol.message}"
        out.extend(sol.y[:, 1:].T)
        y = sol.y[:, -1].copy()
        set_point(tk1, y)
        p.completedIntegratorStep()
    p.terminate()
    p.freeInstance()
    a = np.array(out)
    return {s: a[:, j] for j, s in enumerate(STATES)}


@pytest.fixture(scope="module")
def p_min(plant_fmu):
    md = read_model_description(str(plant_fmu))
    return next(float(v.start) for v in md.modelVariables if v.name == "p_min")


@pytest.mark.parametrize("case", [c for c in CASES if c[5]], ids=lambda c: c[0])
def test_cvode_keeps_the_guard(plant_fmu, p_min, case):
    res = run_cvode(plant_fmu, case)
    rec = {k: res[k] for k in res.dtype.names if k != "time"}
    check(case[0], "CVode", rec, p_min)
    # the guard was reached: some pressure sat at p_min for part of the run
    assert max(np.mean(rec[p] <= p_min + P_TOL) for p in PRESSURES) > 0.01


# scipy 1.17.1's BDF allocates its difference table with np.empty and subtracts a row it has
# not written yet on its first steps: depending on what the memory held, numpy warns "invalid
# value encountered in subtract" (seen once, in the high-gain P run, depending on test order);
# the row is overwritten before it is used, and the solution is checked finite below.
@pytest.mark.filterwarnings("ignore:invalid value encountered in subtract:RuntimeWarning")
@pytest.mark.parametrize("case", CASES, ids=lambda c: c[0])
def test_bdf_keeps_the_guard(plant_fmu, p_min, case):
    rec = run_bdf(plant_fmu, case)
    check(case[0], "BDF", rec, p_min)
    assert max(np.mean(rec[p] <= p_min + P_TOL) for p in PRESSURES) > 0.01
    if case[0].startswith("high-gain"):
        # the P controller drove the rod into both stops
        assert rec["x"].max() > 0.6 and rec["x"].min() < 0.0
