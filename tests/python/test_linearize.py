"""The linearization tool (python -m knuckle_cosim linearize): A, B, C, D of the plant from its
exact directional derivatives, checked against physics: the holding mode is the oil stiffness
of the trapped chambers against the boom inertia, and the open-loop ringing after a step is a
lightly damped mode of the linear model at that stroke."""

import numpy as np
import pytest

from knuckle_cosim import linearize as lin


@pytest.fixture(scope="module")
def params(plant_fmu):
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.causality == "parameter" and v.type == "Real"}


@pytest.mark.parametrize("x", [0.1, 0.292, 0.5])
def test_holding_mode_is_oil_stiffness_against_boom_inertia(plant_fmu, params, x):
    m = lin.holding(x, plant_fmu)
    modes = m.modes()
    assert len(modes) == 1, modes  # valves and CBVs closed: one hydraulic-mechanical pair
    f, zeta = modes[0]
    f_hand = lin.hand_estimate(m, params)
    print(f"x = {x}: {f:.3f} Hz (zeta {zeta:.3f}), hand estimate {f_hand:.3f} Hz")
    assert abs(f - f_hand) < 0.01 * f_hand
    assert 0.0 < zeta < 1.0
    # the stroke is an integrator (der(x) = h omega) and x/u has no direct feedthrough
    assert np.min(np.abs(m.eigenvalues())) < 1e-9
    assert m.D[m.outputs.index("x")].tolist() == [0.0] * 4


def test_open_loop_ringing_is_a_mode_of_the_linear_model(plant_fmu):
    f_ring, _, v = lin.ringing(plant_fmu, x0=0.1)
    models = lin.moving([0.12], +0.5, plant_fmu)
    modes = [f for f, _ in models[0].modes()]
    print(f"ringing {f_ring:.2f} Hz, linear modes at x = 0.12 m extending: {modes}")
    assert v.max() > 0.015  # it moved
    assert min(abs(f - f_ring) for f in modes) < 0.1 * f_ring


def test_bode_low_frequency_is_the_flow_gain_integrator(plant_fmu, params):
    """Below the hydraulic modes x/u is an integrator with the valve's velocity gain."""
    m = lin.moving([0.3], +0.5, plant_fmu)[0]
    f = np.array([0.01, 0.02])
    g = m.frequency_response(f)
    gain = np.abs(g) * 2 * np.pi * f  # velocity per unit command [m/s]
    A = np.pi * params["D_p"] ** 2 / 4
    nominal = params["Q_max"] / A  # velocity at u = 1 and the nominal metering drop
    assert np.allclose(gain[0], gain[1], rtol=0.01)
    assert 0.8 * nominal < gain[0] < 1.2 * nominal, (gain, nominal)
