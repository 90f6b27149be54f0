"""Linear models of the KnuckleCylinder plant from its exact directional derivatives.

``python -m knuckle_cosim linearize [--out DIR]``

At operating points along the stroke the plant's co-simulation interface is stopped at a
communication point and asked for the Jacobian with fmi2GetDirectionalDerivative (one column
per known): A = d der(states)/d states, B = d der(states)/d inputs, C = d outputs/d states,
D = d outputs/d inputs (the FMU's exact dual-number Jacobian, no finite differences).

* holding: the exact static equilibrium at x0 = the stroke (valves and CBVs closed, u = 0);
* extending / retracting at constant speed: open loop with u = +0.5 / -0.5 from an end of the
  stroke, the state taken when x passes the stroke (the transients have died out by then).

From A: the eigenvalues and every oscillatory mode (frequency, damping ratio); from (A, B, C):
the frequency response x/u. The frequencies are checked against the ringing of the open-loop
step response (v after u = +0.5 from rest) and a hand estimate from the oil stiffness and the
boom inertia (printed). Figures and a table go to ``results/linearization``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import PLANT_FMU, RESULTS

STATES = ["x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s"]
INPUTS = ["u", "p_s", "F_ext", "M_ext"]
NOMINAL = np.array([0.1, 0.1, 1e7, 1e7, 1e7, 1e7, 1.0, 1.0, 1.0])


@dataclass
class LinearModel:
    condition: str
    x: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    outputs: list
    y: np.ndarray  # the state at the operating point

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def dominant_mode(self):
        """(frequency [Hz], damping ratio, eigenvalue) of the complex pair whose eigenvector has
        the largest stroke component relative to the other states (in nominal units)."""
        w, v = np.linalg.eig(self.A)
        best, score = None, -1.0
        for k, lam in enumerate(w):
            if lam.imag <= 1e-9:
                continue
            vec = np.abs(v[:, k]) / NOMINAL
            s = vec[0] / vec.max()
            if s > score:
                best, score = lam, s
        if best is None:
            return float("nan"), float("nan"), None
        wn = abs(best)
        return wn / (2 * np.pi), -best.real / wn, best

    def modes(self):
        """Every lightly damped oscillatory mode: (frequency [Hz], damping ratio), by frequency."""
        w = [lam for lam in self.eigenvalues() if lam.imag > 1e-9]
        return sorted((abs(lam) / (2 * np.pi), -lam.real / abs(lam)) for lam in w)

    def frequency_response(self, f_hz, out="x", inp="u"):
        i, j = self.outputs.index(out), INPUTS.index(inp)
        g = []
        for f in f_hz:
            s = 2j * np.pi * f
            g.append(self.C[i] @ np.linalg.solve(s * np.eye(9) - self.A, self.B[:, j]) + self.D[i, j])
        return np.array(g)


def _slave(path, name, params=None):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    d = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for k, val in (params or {}).items():
        fmu.setReal([vr[k]], [val])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    return fmu, vr, outputs


def _linearize(fmu, vr, outputs, condition, x):
    ders = [vr[f"der({s})"] for s in STATES]
    outs = [vr[o] for o in outputs]
    cols = []
    for k in STATES + INPUTS:
        cols.append(fmu.getDirectionalDerivative(ders + outs, [vr[k]], [1.0]))
    J = np.array(cols).T  # (9 + n_out) x 13
    y = np.array(fmu.getReal([vr[s] for s in STATES]))
    return LinearModel(condition, x, J[:9, :9], J[:9, 9:], J[9:, :9], J[9:, 9:], outputs, y)


def holding(x, path=PLANT_FMU):
    fmu, vr, outputs = _slave(path, "hold", {"x0": x})
    m = _linearize(fmu, vr, outputs, "holding", x)
    fmu.terminate()
    fmu.freeInstance()
    return m


def moving(strokes, u, path=PLANT_FMU, h=1e-3, t_max=60.0):
    """Open loop at constant command u from the far end of the stroke; a linear model each time
    x passes one of `strokes` (in the direction of motion)."""
    x0 = 0.03 if u > 0 else 0.57
    todo = sorted(strokes, reverse=u < 0)
    fmu, vr, outputs = _slave(path, "move", {"x0": x0})
    fmu.setReal([vr["u"]], [u])
    models, t, xv = [], 0.0, x0
    while todo and t < t_max:
        fmu.doStep(t, h)
        t += h
        x_new = fmu.getReal([vr["x"]])[0]
        if (u > 0 and x_new >= todo[0]) or (u < 0 and x_new <= todo[0]):
            models.append(_linearize(fmu, vr, outputs, "extending" if u > 0 else "retracting", x_new))
            todo.pop(0)
        xv = x_new
    fmu.terminate()
    fmu.freeInstance()
    return models


def ringing(path=PLANT_FMU, x0=0.1, u=0.5, t_end=3.0, h=1e-3):
    """Frequency [Hz] of the fast velocity ringing after a step u from rest: the spectral peak
    of v minus its 100 ms moving average over 0.3 s to t_end. Returns (f, t, v)."""
    fmu, vr, _ = _slave(path, "ring", {"x0": x0})
    fmu.setReal([vr["u"]], [u])
    t, v = [], []
    for k in range(int(t_end / h)):
        fmu.doStep(k * h, h)
        t.append((k + 1) * h)
        v.append(fmu.getReal([vr["v"]])[0])
    fmu.terminate()
    fmu.freeInstance()
    t, v = np.array(t), np.array(v)
    n = int(0.1 / h)
    w = (v - np.convolve(v, np.ones(n) / n, mode="same"))[(t > 0.3) & (t < t_end - 0.1)]
    spec = np.abs(np.fft.rfft(w * np.hanning(len(w))))
    fr = np.fft.rfftfreq(len(w), h)
    return fr[1 + np.argmax(spec[1:])], t, v


def hand_estimate(m: LinearModel, params):
    """Frequency [Hz] of the oil stiffness of the two chambers (with the line in series where
    the CBV is open), seen at the joint, against the boom inertia:
    f = sqrt(h^2 (A^2 / (V_A/beta_c [+ V_A1/beta_h]) + A_a^2 / (V_B/beta_c [+ V_B1/beta_h])) / I_K) / 2 pi."""
    p = params
    A = np.pi * p["D_p"] ** 2 / 4
    Aa = np.pi * (p["D_p"] ** 2 - p["D_r"] ** 2) / 4
    x = m.x
    va = p["V_A0"] + A * x
    vb = p["V_B0"] + Aa * (p["stroke"] - x)
    # an open CBV adds the line (with its own bulk modulus) in series on that side
    ua, ub = m.y[6], m.y[7]

    def side(v_ch, v_line, open_):
        c = v_ch / p["beta_c"] + (v_line / p["beta_h"] if open_ > 0.05 else 0.0)
        return 1.0 / c

    k = A ** 2 * side(va, p["V_A1"], ua) + Aa ** 2 * side(vb, p["V_B1"], ub)
    I_K = p["I_cm"] + p["m_k"] * p["r_c"] ** 2
    return np.sqrt(_h_at(m, p) ** 2 * k / I_K) / (2 * np.pi)


def add_arguments(ap):
    ap.add_argument("--out", type=Path, default=RESULTS / "linearization")
    ap.add_argument("--fmu", type=Path, default=PLANT_FMU)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m knuckle_cosim linearize", description=__doc__.split("\n\n")[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


def run(a):
    a.out.mkdir(parents=True, exist_ok=True)
    from fmpy import read_model_description

    md = read_model_description(str(a.fmu))
    params = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}
    strokes = [0.1, 0.2, 0.292, 0.4, 0.5]
    models = [holding(x, a.fmu) for x in strokes]
    models += moving(strokes, +0.5, a.fmu)
    models += moving(strokes, -0.5, a.fmu)
    f_ring, t_ring, v_ring = ringing(a.fmu)
    rows = []
    print("condition   x [m]  oscillatory modes f [Hz] (damping ratio)   hand estimate [Hz]  real eigenvalues [1/s]")
    for m in models:
        f, z, _ = m.dominant_mode()
        f_hand = hand_estimate(m, params)
        md_ = m.modes()
        real = sorted(e.real for e in m.eigenvalues() if abs(e.imag) <= 1e-9)
        rows.append((m.condition, m.x, f, z, f_hand, md_))
        print(f"{m.condition:11s} {m.x:5.3f}  "
              + ", ".join(f"{fm:6.2f} ({zm:.3f})" for fm, zm in md_).ljust(40)
              + f" {f_hand:7.2f}            " + " ".join(f"{e:.3g}" for e in real))
    print(f"ringing of v after u = +0.5 from rest at x = 0.1 m (0.3-3 s, x up to 0.15 m): {f_ring:.2f} Hz")
    _write(a.out, rows, models, f_ring, t_ring, v_ring)
    return rows, f_ring


def _h_at(m: LinearModel, p):
    """Moment arm h = r_b r_r sin(phi) / L at the operating stroke (spec §4.1)."""
    L = p["L_min"] + m.x
    c = (p["r_b"] ** 2 + p["r_r"] ** 2 - L ** 2) / (2 * p["r_b"] * p["r_r"])
    return p["r_b"] * p["r_r"] * np.sqrt(1 - c * c) / L


def _write(out, rows, models, f_ring, t_ring, v_ring):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(out / "modes.md", "w") as fh:
        fh.write("| condition | x [m] | oscillatory modes [Hz] (damping ratio) | hand estimate [Hz] |\n|---|---|---|---|\n")
        for c, x, f, z, fh_, md_ in rows:
            modes = ", ".join(f"{fm:.2f} ({zm:.3f})" for fm, zm in md_)
            fh.write(f"| {c} | {x:.3f} | {modes} | {fh_:.2f} |\n")
        fh.write(f"\nOpen-loop ringing of v after u = +0.5 from rest at x = 0.1 m: {f_ring:.2f} Hz\n")
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for cond, mk in [("holding", "o"), ("extending", "s"), ("retracting", "^")]:
        sel = [r for r in rows if r[0] == cond]
        for k in range(2):
            pts = [(r[1], r[5][k]) for r in sel if len(r[5]) > k]
            if not pts:
                continue
            ax[0].plot([p[0] for p in pts], [p[1][0] for p in pts], mk + ("-" if k else ":"),
                       label=f"{cond}, mode {k + 1}")
            ax[1].plot([p[0] for p in pts], [p[1][1] for p in pts], mk + ("-" if k else ":"))
    ax[0].set_ylabel("oscillatory modes [Hz]")
    ax[1].set_ylabel("damping ratio [-]")
    ax[1].set_xlabel("stroke x [m]")
    ax[0].legend(fontsize=7)
    ax[0].grid(True)
    ax[1].grid(True)
    fig.tight_layout()
    fig.savefig(out / "modes_vs_stroke.png", dpi=110)
    plt.close(fig)
    f = np.logspace(-2, 2, 400)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for m in [m for m in models if m.condition == "extending" and round(m.x, 1) in (0.1, 0.3, 0.5)]:
        g = m.frequency_response(f)
        ax[0].loglog(f, np.abs(g), label=f"extending, x = {m.x:.2f} m")
        ax[1].semilogx(f, np.degrees(np.unwrap(np.angle(g))))
    ax[0].set_ylabel("|x/u| [m]")
    ax[1].set_ylabel("phase [deg]")
    ax[1].set_xlabel("frequency [Hz]")
    ax[0].legend()
    ax[0].grid(True, which="both")
    ax[1].grid(True, which="both")
    fig.tight_layout()
    fig.savefig(out / "bode_x_u.png", dpi=110)
    plt.close(fig)
    print(f"wrote {out / 'modes.md'}, {out / 'modes_vs_stroke.png'}, {out / 'bode_x_u.png'}")


if __name__ == "__main__":
    main()
