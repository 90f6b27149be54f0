"""FMU state serialized in this process restores in a fresh process and continues bitwise identically.

For each FMU: non-default parameters, some steps, fmi2GetFMUstate + fmi2SerializeFMUstate (through
fmpy's FMU2Slave), then N more steps here. A fresh Python process (tests/python/state_helper.py)
instantiates the FMU with its defaults, de-serializes and sets the state and makes the same N
steps. The outputs must be equal to the last bit. A second check restores the state in this
process too (fmi2SetFMUstate rewinds).
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from knuckle_cosim.fmu import Slave

HERE = Path(__file__).resolve().parent
H = 1e-3
N_BEFORE, N_AFTER = 2500, 1500

CASES = {
    # FMU, parameters differing from the defaults, input name, input signal, outputs compared
    "ctrl": (
        {"law": 5, "kp": 6.5, "z_ff_pos_start": 3.0, "z_ff_neg_start": 2.0},
        "x",
        lambda t: 0.52 - 0.025 * np.maximum(t - 2.1, 0.0) + 1e-3 * np.sin(3.0 * t),
        ["u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg"],
    ),
    "plant": (
        {"K_out": 0.9, "x0": 0.4},
        "u",
        lambda t: 0.6 * np.sin(1.5 * t),
        ["x", "v", "beta", "omega", "p_A", "p_B", "p_A1", "p_B1", "u_s", "u_cbv_a", "u_cbv_b", "Q_in"],
    ),
}


@pytest.mark.parametrize("which", ["ctrl", "plant"])
def test_serialized_state_restores_in_fresh_process(fmus, which, tmp_path):
    params, in_name, signal, out_names = CASES[which]
    t = np.arange(N_BEFORE + N_AFTER) * H
    u = signal(t)
    s = Slave(fmus[which], instance_name="original")
    try:
        s.initialize(0.0, None, params=params, inputs={in_name: float(u[0])})
        vr_in, vrs = s.vr(in_name), [s.vr(n) for n in out_names]
        for k in range(N_BEFORE):
            s.fmu.setReal([vr_in], [float(u[k])])
            s.fmu.doStep(t[k], H)
        state = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(state)
        assert len(blob) > 0
        ours = np.zeros((N_AFTER, len(vrs)))
        for k in range(N_AFTER):
            s.fmu.setReal([vr_in], [float(u[N_BEFORE + k])])
            s.fmu.doStep(t[N_BEFORE + k], H)
            ours[k] = s.fmu.getReal(vrs)
        # rewinding in this process reproduces the first step after the snapshot
        s.fmu.setFMUstate(state)
        s.fmu.setReal([vr_in], [float(u[N_BEFORE])])
        s.fmu.doStep(t[N_BEFORE], H)
        assert np.array_equal(np.array(s.fmu.getReal(vrs)), ours[0])
        s.fmu.freeFMUstate(state)
    finally:
        s.close()

    (tmp_path / "state.bin").write_bytes(blob)
    np.save(tmp_path / "inputs.npy", np.column_stack([t[N_BEFORE:], u[N_BEFORE:]]))
    cmd = [sys.executable, str(HERE / "state_helper.py"), str(fmus[which]), str(tmp_path / "state.bin"),
           str(tmp_path / "inputs.npy"), str(tmp_path / "out.npy"), repr(H),
           in_name, *out_names]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    theirs = np.load(tmp_path / "out.npy")
    assert theirs.shape == ours.shape
    # the run must actually move (else equality would prove nothing)
    assert np.ptp(ours, axis=0).max() > 0
    assert ours.tobytes() == theirs.tobytes(), (
        f"first difference at step {np.argmax(np.any(ours != theirs, axis=1))}: "
        f"max |diff| {np.max(np.abs(ours - theirs)):g}")


@pytest.mark.parametrize("edition", ["2.0", "3.0"])
def test_state_carries_law_int(fmus, fmus3, edition):
    """A state taken with law_int = 3 (sign_sign, overriding law = 5) and serialized restores,
    in an instance left at the defaults (law_int = 0, law 4), law_int = 3 and law_in_use = 3,
    and continues as the original: the law travels with the state."""
    path = (fmus if edition == "2.0" else fmus3)["ctrl"]
    with Slave(path, instance_name="original") as a, Slave(path, instance_name="fresh") as b:
        a.initialize(0.0, None, params={"law": 5, "law_int": 3})
        b.initialize(0.0, None)
        real = "Float64" if a.fmi3 else "Real"
        st = "State" if a.fmi3 else "state"  # fmpy: getFMUState (3.0), getFMUstate (2.0)
        get_u = getattr(a.fmu, f"get{real}")
        vr_x, vr_u = a.vr("x"), a.vr("u")
        for k in range(3000):
            getattr(a.fmu, f"set{real}")([vr_x], [0.52 - 1e-5 * k])
            a.fmu.doStep(k * H, H)
        state = getattr(a.fmu, f"getFMU{st}")()
        blob = getattr(a.fmu, f"serializeFMU{st}")(state)
        getattr(a.fmu, f"freeFMU{st}")(state)
        assert (b.get("law_int"), b.get("law_in_use"), b.get("law")) == (0, 4, 4)
        restored = (b.fmu.deserializeFMUState if b.fmi3 else b.fmu.deSerializeFMUstate)(blob)
        getattr(b.fmu, f"setFMU{st}")(restored)
        getattr(b.fmu, f"freeFMU{st}")(restored)
        assert (b.get("law_int"), b.get("law_in_use"), b.get("law")) == (3, 3, 5)
        for s in (a, b):
            getattr(s.fmu, f"set{real}")([vr_x], [0.49])
            s.fmu.doStep(3000 * H, H)
        assert get_u([vr_u]) == getattr(b.fmu, f"get{real}")([vr_u])
