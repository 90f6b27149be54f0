"""knuckle_cosim.gym_env: the plant FMU as a Gymnasium environment (issue 28).

Gymnasium's own checker passes; reset restores the initial state (through the FMU state, and
bitwise the same as instantiating again); the paper's fixed-gain feedforward tracks the path as
the controller FMU's fixed law does in the co-simulation loop; and under a random policy, with
loads beyond what the counterbalance valves hold, the stress assertions of the co-simulation
campaign (tests/fmi2/abuse.rs) hold after every step, with the guard and the end stops engaged.
"""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from knuckle_cosim import gym_env  # noqa: E402
from knuckle_cosim.gym_env import OUTPUTS, FixedGainPolicy, KnuckleCylinderEnv, RandomPolicy  # noqa: E402

O = {n: k for k, n in enumerate(OUTPUTS)}


@pytest.fixture
def env(fmus):
    e = KnuckleCylinderEnv(episode_s=2.0)
    yield e
    e.close()


def test_gymnasium_env_checker_passes_without_warnings(env):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
    assert env.action_space.shape == (1,) and env.observation_space.shape == (6,)


def test_registered_and_made_by_id(fmus):
    e = gym.make(gym_env.ENV_ID, episode_s=0.5)
    obs, info = e.reset(seed=1)
    n = 0
    while True:
        obs, r, term, trunc, info = e.step(np.array([0.3]))
        n += 1
        if term or trunc:
            break
    e.close()
    assert n == 50 and trunc and not term and info["t"] == pytest.approx(0.5)


def _trajectory(e, actions):
    obs, _ = e.reset(seed=0)
    rows = [obs]
    for a in actions:
        rows.append(e.step(a)[0])
    return np.array(rows)


@pytest.mark.parametrize("mode", ["fmu-state", "reinstantiate"])
def test_reset_restores_the_initial_state(fmus, mode):
    actions = np.random.default_rng(3).uniform(-1, 1, size=(150, 1))
    e = KnuckleCylinderEnv(episode_s=10.0, reset_mode=mode)
    first = _trajectory(e, actions)
    # the initial observation is the static equilibrium at x0: at rest, chamber A holds
    assert first[0, 0] == pytest.approx(0.52) and first[0, 1] == 0.0 and first[0, 2] > 17e5
    assert np.abs(first[-1] - first[0]).max() > 0  # the actions moved the plant
    again = _trajectory(e, actions)
    e.close()
    assert np.array_equal(first, again), "a reset does not restore the initial state"
    fresh = KnuckleCylinderEnv(episode_s=10.0)
    assert np.array_equal(_trajectory(fresh, actions), first), "differs from a fresh instance"
    fresh.close()


def test_fmi3_edition_gives_the_same_trajectory(fmus3):
    actions = np.random.default_rng(4).uniform(-1, 1, size=(100, 1))
    e2, e3 = KnuckleCylinderEnv(fmi="2"), KnuckleCylinderEnv(fmi="3")
    assert np.array_equal(_trajectory(e2, actions), _trajectory(e3, actions))
    e2.close()
    e3.close()


def test_fixed_gain_feedforward_tracks_as_the_controller_fmu(fmus):
    from knuckle_cosim.cosim import run_closed_loop

    e = KnuckleCylinderEnv(episode_s=40.0)
    ret, rms, n, _ = gym_env.run_episode(e, FixedGainPolicy(e))
    e.close()
    res = run_closed_loop({"law": "fixed"}, {}, t_end=40.0, h=0.01)
    rms_fmu = float(np.sqrt(np.mean(res["e"][1:] ** 2)))
    print(f"fixed gain in the env: return {ret:.1f}, RMS e {1e3 * rms:.3f} mm; controller FMU "
          f"{1e3 * rms_fmu:.3f} mm")
    assert n == 4000
    assert 1.5e-3 < rms < 3.5e-3
    assert abs(rms / rms_fmu - 1) < 0.05
    # the return is the sum of -(e / 1 cm)^2
    assert ret == pytest.approx(-n * (rms / 0.01) ** 2, rel=0.05)


class Bound:
    """The end-stop penetration bound of tests/common/abuse.rs (energy balance of the penalty
    stop from the last step before the contact), on the outputs of the environment."""

    def __init__(self, e):
        s = e._slave
        self.k, self.i_k, self.a, self.a_a, self.f_c = (float(s.get(n)) for n in ("k_es", "I_K", "A", "A_a", "F_c"))
        self.p_min, self.s = e.p_min, e.stroke
        self.f = max(abs(f) for _, f in e.loads)

    def observe(self, o):
        x, g = o[O["x"]], abs(o[O["M_g"]] / o[O["h_arm"]])
        if 0.0 <= x <= self.s:
            self.pa, self.pb, self.g = o[O["p_A"]], o[O["p_B"]], g
            self.e0 = 0.5 * self.i_k * o[O["omega"]] ** 2
            self.gap_lo, self.gap_hi = x, self.s - x
        else:
            self.pa, self.pb, self.g = max(self.pa, o[O["p_A"]]), max(self.pb, o[O["p_B"]]), max(self.g, g)

    def _delta(self, f, gap):
        s = f / self.k
        return s + np.sqrt(s * s + 2 * (self.e0 + f * gap) / self.k)

    def lower(self):
        return self._delta(self.pb * self.a_a - self.p_min * self.a + self.f + self.g + self.f_c, self.gap_lo)

    def upper(self):
        return self._delta(self.pa * self.a - self.p_min * self.a_a + self.f + self.g + self.f_c, self.gap_hi)


# (F_ext steps, x0): beyond what the CBVs hold in each direction, so that the rod yields into a
# stop; and +-20 kN, then overrunning +-80 kN
LOADS = [([(0, 0), (0.5, 300e3)], 0.45), ([(0, 0), (0.5, -400e3)], 0.15),
         ([(0, 0), (1, 20e3), (2, -20e3), (3, 80e3), (4, -80e3)], 0.52)]


@pytest.mark.parametrize("f_ext,x0", LOADS)
def test_random_policy_keeps_the_stress_assertions(fmus, f_ext, x0):
    e = KnuckleCylinderEnv(episode_s=5.0, plant_params={"x0": x0}, f_ext=f_ext)
    p_s = float(e._slave.get("p_s"))
    bound = Bound(e)
    policy = RandomPolicy(e, seed=5, hold=(5, 50))
    counts = {"p_min": 0, "contact": 0, "steps": 0}
    for ep in range(2):
        obs, info = e.reset(seed=ep)
        bound.observe(info["out"])
        while True:
            obs, r, term, trunc, info = e.step(policy(obs))
            o = info["out"]
            t = info["t"]
            assert np.isfinite(o).all() and np.isfinite(obs).all() and np.isfinite(r), t
            assert e.observation_space.contains(obs), (t, obs)
            p = o[[O["p_A1"], O["p_B1"], O["p_A"], O["p_B"]]]
            assert p.min() >= e.p_min, (t, p)
            counts["p_min"] += bool((p == e.p_min).any())
            assert 0.0 <= o[O["u_cbv_a"]] <= 1.0 and 0.0 <= o[O["u_cbv_b"]] <= 1.0, t
            bound.observe(o)
            x = o[O["x"]]
            if x < 0:
                assert -x <= bound.lower(), (t, x, bound.lower())
            elif x > e.stroke:
                assert x - e.stroke <= bound.upper(), (t, x, bound.upper())
            counts["contact"] += not (0.0 <= x <= e.stroke)
            # the orifices whose flow is an output dissipate: compensator, metering, meter-out
            q_in, q_out = o[O["Q_in"]], o[O["Q_out"]]
            p_out = o[O["p_B1"]] if o[O["u_s"]] > 0 else o[O["p_A1"]]
            assert (p_s - o[O["p_P"]]) * q_in >= 0 and (o[O["p_P"]] - o[O["p_load"]]) * q_in >= 0, t
            assert p_out * q_out >= 0, t
            counts["steps"] += 1
            if term or trunc:
                break
    e.close()
    print(f"F_ext {f_ext} N from x0 = {x0} m: {counts}")
    assert counts["steps"] == 1000
    assert counts["p_min"] > 10, "the random policy did not reach the cavitation guard"
    if len(f_ext) == 2:
        assert counts["contact"] > 10, "the load did not drive the rod into a stop"


def test_a_non_finite_action_is_refused(env):
    env.reset()
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan]))
    # an action beyond the box is clipped by the plant, not refused
    env.step(np.array([5.0]))
    assert env.step(np.array([-5.0]))[0][0] > 0.5


def test_the_command_line_runs_both_policies(fmus, capsys):
    from knuckle_cosim import cli

    assert cli.main(["gym", "--policy", "random", "--episode-s", "1"]) == 0
    assert cli.main(["gym", "--policy", "fixed", "--episode-s", "4"]) == 0
    out = capsys.readouterr().out
    assert "random policy, 100 steps" in out and "fixed policy, 400 steps" in out


def test_the_benchmark_prints_its_figures(fmus):
    r = gym_env.bench(steps=200, repeat=1)
    for k in ("env_steps_per_s", "fmpy_loop_steps_per_s", "do_step_only_steps_per_s", "noop_pair_steps_per_s",
              "reset_fmu-state_ms", "reset_reinstantiate_ms", "env_over_fmpy_loop"):
        assert np.isfinite(r[k]) and r[k] > 0, k
    # restoring the FMU state does not unpack and load the FMU again
    assert r["reset_fmu-state_ms"] < r["reset_reinstantiate_ms"]
