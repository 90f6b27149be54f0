"""The plant as Model Exchange: one KnuckleCylinder.fmu with both interfaces, integrated by fmpy's
own ME driver with CVode, agrees with the co-simulation FMU (fixed-step RKX3) in open loop.

The open-loop command retracts from x0 = 0.52 m across the gravity flip at 0.292 m, holds,
extends back across the flip, and ends with a short step of each sign, so that every
combination of direction and load (resistive and assistive) is met. Travel is the range of x
the run covers.
"""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.model_description import read_model_description
from fmpy.validation import validate_fmu

OUT = ["x", "v", "p_A", "p_B", "p_A1", "p_B1", "u_cbv_a", "u_cbv_b", "u_s"]
STATES = ["x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s"]
GRAVITY_FLIP = 0.292


def _command():
    # (time, u): steps of both signs; -0.5 for 11 s retracts ~0.36 m across the flip, +0.6
    # for 9 s extends back across it.
    pts = [(0.0, 0.0), (0.5, 0.0), (0.5, -0.5), (11.5, -0.5), (11.5, 0.0), (13.0, 0.0),
           (13.0, 0.6), (22.0, 0.6), (22.0, 0.0), (23.0, 0.0), (23.0, -0.3), (24.0, -0.3),
           (24.0, 0.3), (25.0, 0.3), (25.0, 0.0), (26.0, 0.0)]
    return np.array(pts, dtype=[("time", float), ("u", float)])


@pytest.fixture(scope="module")
def runs(plant_fmu):
    u = _command()
    kw = dict(stop_time=26.0, input=u, output=OUT, output_interval=0.01)
    me = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", solver="CVode", **kw)
    cs = simulate_fmu(str(plant_fmu), fmi_type="CoSimulation", **kw)
    return me, cs


def test_one_fmu_declares_both_interfaces_and_validates(plant_fmu, ctrl_fmu):
    assert validate_fmu(str(plant_fmu)) == []
    md = read_model_description(str(plant_fmu))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    assert md.numberOfEventIndicators == 0
    # the 9 states, in state-vector order, each with its der(...) variable
    assert [d.variable.derivative.name for d in md.derivatives] == STATES
    assert [d.variable.name for d in md.derivatives] == [f"der({s})" for s in STATES]
    nominal = {v.name: float(v.nominal) for v in md.modelVariables if v.name in STATES}
    assert nominal["p_A"] == nominal["p_B1"] == 1e7 and nominal["x"] == 0.1
    # the controller stays co-simulation only
    assert read_model_description(str(ctrl_fmu)).modelExchange is None


def test_derivative_dependencies_are_the_declared_ones(plant_fmu):
    md = read_model_description(str(plant_fmu))
    deps = {d.variable.name: {k.name for k in d.dependencies} for d in md.derivatives}
    assert deps["der(x)"] == {"x", "omega"}
    assert deps["der(u_s)"] == {"u", "u_s"}
    assert deps["der(omega)"] == {"x", "omega", "p_A", "p_B", "F_ext", "M_ext"}
    # the spool command enters only through the spool lag
    assert [n for n, d in deps.items() if "u" in d] == ["der(u_s)"]


def test_cvode_agrees_with_cosimulation_within_0_1_percent_of_travel(runs):
    me, cs = runs
    x_cs = cs["x"]
    travel = x_cs.max() - x_cs.min()
    assert travel > 0.3, travel
    assert x_cs.min() < GRAVITY_FLIP - 0.05 < GRAVITY_FLIP + 0.05 < x_cs.max()
    # fmpy's ME recorder puts extra samples at the input events: compare on the CS grid
    x_me = np.interp(cs["time"], me["time"], me["x"])
    err = np.abs(x_me - x_cs).max()
    print(f"max |x_ME - x_CS| = {err:.3g} m = {100 * err / travel:.3g} % of travel {travel:.3f} m")
    assert err < 1e-3 * travel
    # both directions were driven (velocities of both signs)
    assert cs["v"].min() < -0.02 and cs["v"].max() > 0.02


def test_the_continuous_model_keeps_pressures_and_openings_in_range(runs, plant_fmu):
    me, _ = runs
    md = read_model_description(str(plant_fmu))
    p_min = next(float(v.start) for v in md.modelVariables if v.name == "p_min")
    # CVode may step past p_min by its local error before the cut-off rate (dp/dt = 0 below
    # p_min) stops the pressure; every flow and force sees max(p, p_min), so the overshoot has
    # no effect. Measured: 394 Pa (4 mbar) on p_A1 while it drains; allowed: 0.01 bar.
    for p in ["p_A", "p_B", "p_A1", "p_B1"]:
        print(f"min {p} = {me[p].min():.6g} Pa")
        assert me[p].min() >= p_min - 1e3, p
    for u in ["u_cbv_a", "u_cbv_b"]:
        assert me[u].min() >= -1e-6 and me[u].max() <= 1 + 1e-6, u


def test_directional_derivatives_match_finite_differences_through_fmpy(plant_fmu):
    """providesDirectionalDerivative in both elements; the Jacobian of the derivatives w.r.t.
    the states from fmi2GetDirectionalDerivative against central differences of
    fmi2GetDerivatives, at a moving state."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(str(plant_fmu))
    assert md.modelExchange.providesDirectionalDerivative
    assert md.coSimulation.providesDirectionalDerivative
    d = extract(str(plant_fmu))
    fmu = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier="KnuckleCylinder",
                    instanceName="jac")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setReal([vr["u"]], [0.6])
    x = np.array([0.31, 0.012, 95e5, 42e5, 88e5, 61e5, 0.35, 0.6, 0.45])
    nominal = np.array([0.1, 0.1, 1e7, 1e7, 1e7, 1e7, 1, 1, 1])
    states = [vr[s] for s in STATES]
    ders = [vr[f"der({s})"] for s in STATES]

    import ctypes

    def f(z):
        z = np.ascontiguousarray(z, dtype=float)
        dz = np.zeros(len(z))
        ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))  # noqa: E731
        fmu.setContinuousStates(ptr(z), len(z))
        fmu.getDerivatives(ptr(dz), len(z))
        return dz

    f(x)
    J = np.array([fmu.getDirectionalDerivative(ders, [s], [1.0]) for s in states]).T
    fd = np.zeros_like(J)
    for j in range(9):
        h = 1e-6 * nominal[j]
        e = np.zeros(9)
        e[j] = h
        fd[:, j] = (f(x + e) - f(x - e)) / (2 * h)
    scale = np.abs(J * nominal).max(axis=1, keepdims=True)
    err = np.abs((J - fd) * nominal) / scale
    print(f"max scaled |J - FD| = {err.max():.2e}")
    assert err.max() < 1e-5
    # the structure is the declared one: zero exactly where ModelStructure has no dependency
    deps = {dv.variable.name: {k.name for k in dv.dependencies} for dv in md.derivatives}
    for i, dn in enumerate(f"der({s})" for s in STATES):
        for j, s in enumerate(STATES):
            if s not in deps[dn]:
                assert J[i, j] == 0.0, (dn, s)
    fmu.terminate()
    fmu.freeInstance()
