"""The point-to-point trapezoidal path of plant spec §6.1, written out independently of the Rust
controller (used by the standalone runs and as the hand computation in tests/python)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Path:
    x_hi: float = 0.52
    x_lo: float = 0.06
    v_max: float = 0.03
    t_ramp: float = 0.5
    t_dwell: float = 2.0
    t_hold: float = 2.0

    @property
    def t_move(self):
        return (self.x_hi - self.x_lo) / self.v_max + self.t_ramp

    @property
    def period(self):
        return 2.0 * (self.t_move + self.t_dwell)

    def __call__(self, t):
        """(x_ref, v_ref) at time t: hold, retract, dwell, extend, dwell, repeat."""
        D = self.x_hi - self.x_lo
        a = self.v_max / self.t_ramp
        tm = self.t_move
        if t < self.t_hold:
            return self.x_hi, 0.0
        c = (t - self.t_hold) % self.period
        if c < tm:
            sigma, start, tau = -1.0, self.x_hi, c
        elif c < tm + self.t_dwell:
            return self.x_lo, 0.0
        elif c < 2 * tm + self.t_dwell:
            sigma, start, tau = 1.0, self.x_lo, c - tm - self.t_dwell
        else:
            return self.x_hi, 0.0
        if tau < self.t_ramp:
            v, d = a * tau, 0.5 * a * tau**2
        elif tau < tm - self.t_ramp:
            v, d = self.v_max, 0.5 * a * self.t_ramp**2 + self.v_max * (tau - self.t_ramp)
        else:
            v, d = a * (tm - tau), D - 0.5 * a * (tm - tau) ** 2
        return start + sigma * d, sigma * v


DEFAULT = Path()
