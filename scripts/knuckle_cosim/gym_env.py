"""The plant FMU as a Gymnasium environment, for learning controllers (issue 28).

``python -m knuckle_cosim gym [--policy random|fixed] [--episodes 3] [--fmi 2|3] [--bench]``

``KnuckleCylinderEnv`` (registered as ``knuckle_cosim/KnuckleCylinder-v0``) wraps
``KnuckleCylinder.fmu`` (co-simulation, either edition) stepped at a fixed communication step
``h`` (default 10 ms):

* **Action**: the valve command u, ``Box(-1, 1, (1,))``. The plant saturates it to [-1, 1]
  itself, so an action outside the box is clipped by the plant, not refused; a non-finite one is
  refused with ``ValueError`` (the FMU would answer fmi2Error).
* **Observation**: ``[x, v, p_A, p_B, x_ref, v_ref]`` (float64, SI units: m, m/s, Pa, Pa, m,
  m/s): the measured stroke, velocity and the two chamber pressures after the step, and the
  reference of the tracking task at the time of the next action (the trapezoidal path of plant
  spec §6.1, ``knuckle_cosim.reference.Path``; with ``task="regulate"`` the reference is the
  start stroke x0, held).
* **Reward**: ``-((x_ref - x) / 0.01 m)**2`` per step, with x after the step and x_ref at the same
  time: 0 for perfect tracking, -1 for 1 cm of error.
* **Episodes**: ``episode_s`` seconds (default 20 s = 2000 steps); then ``truncated`` is True.
  ``terminated`` is always False (the plant has no terminal state; its end stops hold the rod).
* **Reset**: restores the state after initialization (the static equilibrium at x0) through
  ``fmi2SetFMUstate`` / ``fmi3SetFMUState`` (``reset_mode="fmu-state"``, the default), or by
  freeing and instantiating the FMU again (``"reinstantiate"``); ``--bench`` measures both.
  The environment is deterministic: ``seed`` only seeds ``self.np_random`` (and the spaces).
* **info**: the time ``t`` and every output of the plant after the step, ``info["out"]``, an
  array in the order of ``OUTPUTS`` (p_A1, p_B1, u_cbv_a, u_cbv_b, F_cyl, ...; ``OUTPUTS.index``
  finds one).

Plant parameters (``plant_params``, e.g. ``{"x0": 0.3}``) are set before initialization;
``p_s`` is a held input, and so is ``F_ext`` (``f_ext``: a number, or load steps as a list of
(t from, F_ext) pairs, e.g. ``[(0, 0), (0.5, 3e5)]``; the initial equilibrium holds F_ext(0)). The paper's fixed-gain feedforward
(``FixedGainPolicy``: u = kp e + z v_ref, kp = 7 1/m, z = A/Q_max out and A_a/Q_max in) and a
random policy are the examples.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import PLANT_FMU, PLANT_FMU3
from .fmu import Slave
from .reference import Path

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError:  # pragma: no cover - gymnasium is pinned in scripts/requirements.txt
    gym = None

OBS = ["x", "v", "p_A", "p_B"]
OUTPUTS = ["x", "v", "beta", "omega", "p_A", "p_B", "p_A1", "p_B1", "p_P", "p_load", "F_cyl", "u_s",
           "u_cbv_a", "u_cbv_b", "u_pc", "Q_in", "Q_out", "h_arm", "M_g"]
E_SCALE = 0.01  # m: the reward is -(e / E_SCALE)**2
ENV_ID = "knuckle_cosim/KnuckleCylinder-v0"


class KnuckleCylinderEnv(gym.Env if gym else object):
    """The plant FMU as a Gymnasium ``Env`` (see the module docstring)."""

    metadata = {"render_modes": []}

    def __init__(self, fmi="2", h=0.01, episode_s=20.0, task="track", path=None, plant_params=None,
                 f_ext=0.0, p_s=None, reset_mode="fmu-state", fmu_path=None):
        if gym is None:
            raise ImportError("gymnasium is not installed (pinned in scripts/requirements.txt)")
        if task not in ("track", "regulate"):
            raise ValueError(f"task = {task!r}: 'track' or 'regulate'")
        if reset_mode not in ("fmu-state", "reinstantiate"):
            raise ValueError(f"reset_mode = {reset_mode!r}: 'fmu-state' or 'reinstantiate'")
        if not (h > 0 and episode_s >= h):
            raise ValueError(f"h = {h} s, episode_s = {episode_s} s: need 0 < h <= episode_s")
        self.fmu_path = fmu_path or (PLANT_FMU3 if str(fmi) == "3" else PLANT_FMU)
        self.h = float(h)
        self.n_steps = int(round(episode_s / h))
        self.task = task
        self.path = path or Path()
        self.plant_params = dict(plant_params or {})
        self.loads = [(0.0, float(f_ext))] if np.isscalar(f_ext) else [(float(t), float(f)) for t, f in f_ext]
        self.inputs = {"F_ext": self._load(0.0)}
        if p_s is not None:
            self.inputs["p_s"] = float(p_s)
        self.reset_mode = reset_mode
        self._slave = None
        self._state = None
        self._open()
        self.p_min = float(self._slave.get("p_min"))
        self.x0 = float(self._slave.get("x0"))
        self.stroke = float(self._slave.get("stroke"))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        # x: the linkage cannot reach beyond |r_b - r_r| and r_b + r_r; the pressures are >= p_min
        # and below 1e9 Pa (10 kbar; 461 bar is the highest the stress campaign saw, with a
        # 300 kN load step); |v| below 10 m/s (the flow-limited speeds are 0.04-0.07 m/s)
        r_b, r_r, l_min = (float(self._slave.get(n)) for n in ("r_b", "r_r", "L_min"))
        v_ref = self.path.v_max if task == "track" else 0.0
        lo = [abs(r_b - r_r) - l_min, -10.0, self.p_min, self.p_min, 0.0, -v_ref]
        hi = [r_b + r_r - l_min, 10.0, 1e9, 1e9, self.stroke, v_ref]
        self.observation_space = spaces.Box(np.array(lo), np.array(hi), dtype=np.float64)
        self._k = 0

    # -- the FMU --------------------------------------------------------------------------
    def _open(self):
        s = Slave(self.fmu_path, instance_name="gym", echo_warnings=False)
        s.initialize(0.0, None, self.plant_params, inputs=self.inputs)
        self._slave = s
        self._c = s.component
        self._vr_u = s.vr_array(["u", "F_ext"])
        self._vr_out = s.vr_array(OUTPUTS)
        self._u = np.zeros(2)
        self._out = np.zeros(len(OUTPUTS))
        self._tail1, self._tailn = s.n_tail(2), s.n_tail(len(OUTPUTS))
        self._ix = np.array([OUTPUTS.index(n) for n in OBS])
        self._read()
        if self.reset_mode == "fmu-state":
            self._state = s.fmu.getFMUState() if s.fmi3 else s.fmu.getFMUstate()

    def _read(self):
        s = self._slave
        st = s.c_get_real(self._c, self._vr_out, len(OUTPUTS), self._out.ctypes.data, *self._tailn)
        if st:
            raise s.failed(s.get_name, st, self._k * self.h)

    def _load(self, t):
        return next((f for t0, f in reversed(self.loads) if t0 <= t + 1e-9 * self.h), 0.0)

    def _reference(self, t):
        if self.task == "regulate":
            return self.x0, 0.0
        return self.path(t)

    def _obs(self):
        obs = np.empty(6)
        obs[:4] = self._out[self._ix]
        obs[4:] = self._reference(self._k * self.h)
        return obs

    def _info(self):
        return {"t": self._k * self.h, "out": self._out.copy()}

    # -- the Env API ------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        s = self._slave
        if self.reset_mode == "fmu-state":
            if s.fmi3:
                s._call("fmi3SetFMUState", s.fmu.setFMUState, self._state)
            else:
                s._call("fmi2SetFMUstate", s.fmu.setFMUstate, self._state)
        else:
            self._free()
            self._open()
        self._k = 0
        self._read()
        return self._obs(), self._info()

    def step(self, action):
        u = float(np.asarray(action, dtype=float).reshape(-1)[0])
        if not np.isfinite(u):
            raise ValueError(f"action {action!r} is not finite")
        s = self._slave
        t = self._k * self.h
        self._u[0], self._u[1] = u, self._load(t)
        st = s.c_set_real(self._c, self._vr_u, 2, self._u.ctypes.data, *self._tail1)
        if st:
            raise s.failed(s.set_name + "(u, F_ext)", st, t)
        st = s.c_do_step(self._c, t, self.h, 1, *s.step_tail)
        if st:
            raise s.failed(s.step_name, st, t)
        self._k += 1
        self._read()
        obs = self._obs()
        e = obs[4] - obs[0]
        reward = -((e / E_SCALE) ** 2)
        truncated = self._k >= self.n_steps
        return obs, float(reward), False, truncated, self._info()

    def _free(self):
        if self._slave is not None:
            s = self._slave
            if self._state is not None and s.state == "stepComplete":
                (s.fmu.freeFMUState if s.fmi3 else s.fmu.freeFMUstate)(self._state)
            self._state = None
            s.close()
            self._slave = None

    def close(self):
        self._free()


if gym is not None and ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=KnuckleCylinderEnv)


# ---- example policies ---------------------------------------------------------------------------
class FixedGainPolicy:
    """The paper's fixed-gain feedforward on the observation: u = kp (x_ref - x) + z v_ref with
    z = A/Q_max for v_ref > 0 and A_a/Q_max otherwise (the theoretical gains, plant spec §6.2),
    saturated to [-1, 1]."""

    def __init__(self, env, kp=7.0):
        s = env.unwrapped._slave
        a, a_a, q_max = (float(s.get(n)) for n in ("A", "A_a", "Q_max"))
        self.kp, self.z_out, self.z_in = kp, a / q_max, a_a / q_max

    def __call__(self, obs):
        x, _, _, _, x_ref, v_ref = obs
        z = self.z_out if v_ref > 0 else self.z_in
        return np.array([np.clip(self.kp * (x_ref - x) + z * v_ref, -1.0, 1.0)])


class RandomPolicy:
    """Uniform random actions from the action space (seeded), each held for a number of steps
    drawn uniformly from ``hold`` (default (1, 1): a new action every step; holds of a few tens
    of steps are the random steps and holds of a rough controller)."""

    def __init__(self, env, seed=0, hold=(1, 1)):
        self.space = env.action_space
        self.space.seed(seed)
        self.rng = np.random.default_rng(seed)
        self.hold = hold
        self.left, self.a = 0, None

    def __call__(self, obs):
        if self.left <= 0:
            self.a = self.space.sample()
            self.left = int(self.rng.integers(self.hold[0], self.hold[1] + 1))
        self.left -= 1
        return self.a


def run_episode(env, policy, seed=None):
    """One episode; returns (return, RMS tracking error [m], steps, wall time [s])."""
    obs, _ = env.reset(seed=seed)
    total, se, n = 0.0, 0.0, 0
    w0 = time.perf_counter()
    while True:
        obs, r, term, trunc, _ = env.step(policy(obs))
        total += r
        se += (obs[4] - obs[0]) ** 2
        n += 1
        if term or trunc:
            break
    return total, float(np.sqrt(se / n)), n, time.perf_counter() - w0


# ---- the benchmark ------------------------------------------------------------------------------
def bench(fmi="2", h=0.01, steps=20000, repeat=3):
    """Steps per second of the environment (random policy, pre-drawn actions) against the same
    calls made directly through fmpy (``FMU2Slave.setReal``/``doStep``/``getReal`` of u and the
    outputs, a plain Python loop), the raw doStep calls alone, and a no-op pair of fmpy calls
    (``setReal``/``getReal`` of no variable), interleaved, best of ``repeat``; and the wall time
    of one reset in each mode. Returns a dict of the figures."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    path = PLANT_FMU3 if str(fmi) == "3" else PLANT_FMU
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, 1))

    # the plain fmpy loop: the Python overhead of a co-simulation loop of this plant
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    make = FMU3Slave if md.fmiVersion.startswith("3.") else FMU2Slave
    f = make(guid=md.guid, unzipDirectory=extract(str(path)),
             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bare")
    f.instantiate()
    if make is FMU2Slave:
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        get, set_ = f.getReal, f.setReal
    else:
        f.enterInitializationMode(startTime=0.0)
        get, set_ = f.getFloat64, f.setFloat64
    f.exitInitializationMode()
    vr_u, vr_obs = [vr["u"]], [vr[n] for n in OUTPUTS]
    state = f.getFMUState() if make is FMU3Slave else f.getFMUstate()
    restore = f.setFMUState if make is FMU3Slave else f.setFMUstate
    import ctypes

    do = getattr(f.dll, "fmi3DoStep" if make is FMU3Slave else "fmi2DoStep")
    tail = ((True, *[ctypes.byref(ctypes.c_bool()) for _ in range(3)], ctypes.byref(ctypes.c_double()))
            if make is FMU3Slave else (1,))

    def fmpy_loop():
        restore(state)
        for k in range(steps):
            set_(vr_u, [float(actions[k, 0])])
            f.doStep(k * h, h)
            get(vr_obs)

    def noop_pair():
        # two fmpy calls into the FMU that do no work (set and get of no variable): the cost of
        # Python and fmpy per call pair, the baseline of the overhead
        for k in range(steps):
            set_([], [])
            get([])

    def do_step_only():
        # the FMU's own share: the same steps through the raw doStep alone (ctypes, no get/set)
        restore(state)
        for k in range(steps):
            do(f.component, k * h, h, *tail)

    env = KnuckleCylinderEnv(fmi=fmi, h=h, episode_s=steps * h)

    def env_loop():
        env.reset(seed=0)
        for k in range(steps):
            env.step(actions[k])

    # interleaved, best of `repeat` each: the machine's load changes from run to run
    runs = {"fmpy_loop": fmpy_loop, "do_step_only": do_step_only, "noop_pair": noop_pair, "env": env_loop}
    best = dict.fromkeys(runs, np.inf)
    for _ in range(repeat):
        for name, fn in runs.items():
            w0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - w0)
    res = {f"{name}_steps_per_s": steps / w for name, w in best.items()}
    f.terminate()
    f.freeInstance()
    env.close()
    for mode in ("fmu-state", "reinstantiate"):
        env = KnuckleCylinderEnv(fmi=fmi, h=h, episode_s=steps * h, reset_mode=mode)
        walls = []
        for _ in range(max(repeat, 5)):
            env.step(actions[0])
            w0 = time.perf_counter()
            env.reset(seed=0)
            walls.append(time.perf_counter() - w0)
        res[f"reset_{mode}_ms"] = 1e3 * min(walls)
        env.close()
    res["env_over_fmpy_loop"] = res["env_steps_per_s"] / res["fmpy_loop_steps_per_s"]
    return res


def add_arguments(ap):
    ap.add_argument("--policy", choices=("fixed", "random"), default="fixed")
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--episode-s", type=float, default=40.0, help="episode length [s] (default 40)")
    ap.add_argument("--h", type=float, default=0.01, help="communication step [s] (default 0.01)")
    ap.add_argument("--fmi", choices=("2", "3"), default="2")
    ap.add_argument("--task", choices=("track", "regulate"), default="track")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hold", type=int, nargs=2, default=(1, 1), metavar=("MIN", "MAX"),
                    help="random policy: hold each action for MIN-MAX steps (default 1 1)")
    ap.add_argument("--bench", action="store_true",
                    help="measure steps/s against a plain fmpy loop and the reset times, then exit")


def run(a):
    if a.bench:
        r = bench(a.fmi, a.h)
        print(f"env {r['env_steps_per_s']:.0f} steps/s, plain fmpy loop {r['fmpy_loop_steps_per_s']:.0f} "
              f"steps/s (ratio {r['env_over_fmpy_loop']:.2f}), the raw doStep calls alone "
              f"{r['do_step_only_steps_per_s']:.0f} steps/s, a no-op fmpy call pair "
              f"{r['noop_pair_steps_per_s']:.0f} /s; reset through the FMU state "
              f"{r['reset_fmu-state_ms']:.3f} ms, by instantiating again {r['reset_reinstantiate_ms']:.1f} ms")
        return 0
    env = KnuckleCylinderEnv(fmi=a.fmi, h=a.h, episode_s=a.episode_s, task=a.task)
    try:
        policy = FixedGainPolicy(env) if a.policy == "fixed" else RandomPolicy(env, a.seed, tuple(a.hold))
        for ep in range(a.episodes):
            ret, rms, n, wall = run_episode(env, policy, seed=a.seed + ep)
            print(f"episode {ep}: {a.policy} policy, {n} steps, return {ret:.1f}, RMS e {1e3 * rms:.2f} mm, "
                  f"{n / wall:.0f} steps/s")
    finally:
        env.close()
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m knuckle_cosim gym", description=__doc__.split("\n\n")[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))
