"""Closed loop with the plant as Model Exchange, integrated by scipy's ``solve_ivp`` (BDF, with the
FMU's exact Jacobian), against the same loop with the plant in co-simulation.

``python -m knuckle_cosim me-loop [--t-end 60] [--h 0.01]``   (needs scipy)

Both loops are Gauss-Seidel with the controller first, at communication step h: the controller
(co-simulation) samples x(t) and issues u, held over [t, t+h). In the ME loop the master puts the
plant into event mode to change u (an input discontinuity), then integrates the 9 states over
[t, t+h) with ``solve_ivp(method="BDF")``: right-hand side fmi2SetTime / fmi2SetContinuousStates /
fmi2GetDerivatives, Jacobian A = d der(states) / d states from 9 fmi2GetDirectionalDerivative
columns, absolute tolerance rtol x the nominals from fmi2GetNominalsOfContinuousStates.
"""

from __future__ import annotations

import argparse
import ctypes
import time
from dataclasses import dataclass

import numpy as np

from . import CTRL_FMU, PLANT_FMU

STATES = ["x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s"]


def plant_ode(p, vr):
    """The plant instance ``p`` (fmpy ``FMU2Model`` in Continuous-Time Mode) as an ODE for
    ``scipy.integrate.solve_ivp``: its continuous states now, ``y`` (in the order of
    ``STATES``), their nominals ``nom``, and ``set_point(t, y)`` (fmi2SetTime,
    fmi2SetContinuousStates), ``rhs(t, y)`` (fmi2GetDerivatives) and ``jac(t, y)`` (the exact
    Jacobian, a column per fmi2GetDirectionalDerivative). ``vr`` maps names to value references."""
    nx = len(STATES)
    dbl = ctypes.POINTER(ctypes.c_double)
    y, dy, nom, buf = (np.zeros(nx) for _ in range(4))
    p.getContinuousStates(y.ctypes.data_as(dbl), nx)
    p.getNominalsOfContinuousStates(nom.ctypes.data_as(dbl), nx)
    ders = [vr[f"der({s})"] for s in STATES]
    states = [vr[s] for s in STATES]

    def set_point(tt, yy):
        p.setTime(tt)
        buf[:] = yy
        p.setContinuousStates(buf.ctypes.data_as(dbl), nx)

    def rhs(tt, yy):
        set_point(tt, yy)
        p.getDerivatives(dy.ctypes.data_as(dbl), nx)
        return dy.copy()

    def jac(tt, yy):
        set_point(tt, yy)
        return np.array([p.getDirectionalDerivative(ders, [s], [1.0]) for s in states]).T

    return y, nom, set_point, rhs, jac


@dataclass
class LoopResult:
    t: np.ndarray
    x: np.ndarray
    e: np.ndarray
    wall: float
    stats: dict

    def rms(self, t0: float) -> float:
        sel = self.t >= t0
        return float(np.sqrt(np.mean(self.e[sel] ** 2)))


def _md(path):
    from fmpy import extract, read_model_description

    md = read_model_description(str(path))
    return md, extract(str(path)), {v.name: v.valueReference for v in md.modelVariables}


LAWS = ("fixed", "mit", "sign_sign", "mit_differential", "sign_sign_differential")


def _controller(law):
    from fmpy.fmi2 import FMU2Slave

    md, d, vr = _md(CTRL_FMU)
    c = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="ctrl")
    c.instantiate()
    c.setupExperiment(startTime=0.0)
    c.setInteger([vr["law"]], [LAWS.index(law) + 1])
    c.enterInitializationMode()
    c.exitInitializationMode()
    return c, vr


def run_cs(t_end: float, h: float, law: str = "fixed") -> LoopResult:
    from fmpy.fmi2 import FMU2Slave

    c, cvr = _controller(law)
    md, d, vr = _md(PLANT_FMU)
    p = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="plant-cs")
    p.instantiate()
    p.setupExperiment(startTime=0.0)
    p.enterInitializationMode()
    p.exitInitializationMode()
    n = int(round(t_end / h))
    t, xs, es = np.zeros(n), np.zeros(n), np.zeros(n)
    w0 = time.perf_counter()
    for k in range(n):
        tk = k * h
        x = p.getReal([vr["x"]])[0]
        c.setReal([cvr["x"]], [x])
        c.doStep(tk, h)
        u, e = c.getReal([cvr["u"], cvr["e"]])
        p.setReal([vr["u"]], [u])
        p.doStep(tk, h)
        t[k], xs[k], es[k] = tk, x, e
    wall = time.perf_counter() - w0
    for f in (c, p):
        f.terminate()
        f.freeInstance()
    return LoopResult(t, xs, es, wall, {})


def run_me(t_end: float, h: float, rtol: float = 1e-6, law: str = "fixed") -> LoopResult:
    from fmpy.fmi2 import FMU2Model
    from scipy.integrate import solve_ivp

    c, cvr = _controller(law)
    md, d, vr = _md(PLANT_FMU)
    p = FMU2Model(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName="plant-me")
    p.instantiate()
    p.setupExperiment(startTime=0.0)
    p.enterInitializationMode()
    p.exitInitializationMode()
    p.newDiscreteStates()
    p.enterContinuousTimeMode()
    y, nom, set_point, rhs, jac = plant_ode(p, vr)
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "intervals": 0}

    n = int(round(t_end / h))
    t, xs, es = np.zeros(n), np.zeros(n), np.zeros(n)
    w0 = time.perf_counter()
    for k in range(n):
        tk = k * h
        x = y[0]
        c.setReal([cvr["x"]], [x])
        c.doStep(tk, h)
        u, e = c.getReal([cvr["u"], cvr["e"]])
        # the command jumps: an input event
        p.enterEventMode()
        p.setReal([vr["u"]], [u])
        p.newDiscreteStates()
        p.enterContinuousTimeMode()
        # the interval ends at the next communication point as the next step computes it
        # ((k + 1) * h, not k * h + h): after fmi2EnterEventMode there, time may not go back
        tk1 = (k + 1) * h
        sol = solve_ivp(rhs, (tk, tk1), y, method="BDF", jac=jac, rtol=rtol, atol=rtol * nom,
                        t_eval=[tk1])
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp failed at t = {tk}: {sol.message}")
        y = sol.y[:, -1].copy()
        set_point(tk1, y)
        p.completedIntegratorStep()
        stats["nfev"] += sol.nfev
        stats["njev"] += sol.njev
        stats["nlu"] += sol.nlu
        stats["intervals"] += 1
        t[k], xs[k], es[k] = tk, x, e
    wall = time.perf_counter() - w0
    c.terminate()
    c.freeInstance()
    p.terminate()
    p.freeInstance()
    return LoopResult(t, xs, es, wall, stats)


def add_arguments(ap):
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--law", choices=LAWS, default="fixed")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m knuckle_cosim me-loop", description=__doc__.split("\n\n")[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


def run(a):
    cs = run_cs(a.t_end, a.h, a.law)
    me = run_me(a.t_end, a.h, a.rtol, a.law)
    t0 = min(10.0, a.t_end / 2)
    r_cs, r_me = cs.rms(t0), me.rms(t0)
    print(f"closed loop ({a.law}) {a.t_end} s at h = {a.h} s: RMS e over {t0}-{a.t_end} s CS {r_cs * 1e3:.4f} mm, "
          f"ME/BDF {r_me * 1e3:.4f} mm ({f'{100 * (r_me / r_cs - 1):+.3f} %' if r_cs > 0 else 'no error yet'}); max |x_ME - x_CS| "
          f"{np.abs(me.x - cs.x).max():.3g} m")
    s = me.stats
    print(f"ME: {s['intervals']} solve_ivp calls, {s['nfev']} right-hand sides, {s['njev']} Jacobians, "
          f"{s['nlu']} LU decompositions; wall {me.wall:.1f} s (CS loop {cs.wall:.1f} s)")
    return cs, me


if __name__ == "__main__":
    main()
