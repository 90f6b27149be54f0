//! Point-to-point trapezoidal velocity reference in actuator space (plant spec §6.1).
//!
//! Time `s` is measured from the start of the simulation (`initialize(t0)`, so `s = t − t0`).
//!
//! * `s < t_hold`: hold at `x_hi`, `v = 0`.
//! * then, with `c = (s − t_hold) mod T`, `T = 2·(t_move + t_dwell)`:
//!   retract `x_hi → x_lo` during `t_move`, dwell `t_dwell` at `x_lo`, extend `x_lo → x_hi`
//!   during `t_move`, dwell `t_dwell` at `x_hi`, repeat.
//!
//! One move of length `D = x_hi − x_lo` with `a = v_max / t_ramp`:
//! * trapezoid (`v_max·t_ramp ≤ D`): ramp `t_ramp`, cruise at `v_max`, ramp down;
//!   `t_move = D/v_max + t_ramp`;
//! * triangle (`v_max·t_ramp > D`, the move is too short to reach `v_max`): peak speed
//!   `√(a·D)` after `√(D/a)`, `t_move = 2·√(D/a)`;
//! * `t_ramp = 0`: rectangular velocity (`v` jumps to ±`v_max`), `t_move = D/v_max`.
//!
//! Within a move (τ = time since the move started, σ = −1 retract, +1 extend), as in the spec:
//! ramp up `v = σ·a·τ, d = ½·a·τ²`; cruise `v = σ·v_p, d = ½·v_p·t_acc + v_p·(τ − t_acc)`;
//! ramp down `v = σ·a·(t_move − τ), d = D − ½·a·(t_move − τ)²`; `x_ref = x_start + σ·d`.

use fmi::{num, ModelError};
use serde::{Deserialize, Serialize};

/// A validated trapezoidal point-to-point path. Build it with [`Trapezoid::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trapezoid {
    x_hi: f64,
    x_lo: f64,
    t_hold: f64,
    t_dwell: f64,
    /// Stroke D = x_hi − x_lo.
    stroke: f64,
    /// Peak speed of a move (v_max, or less for a triangular profile).
    v_peak: f64,
    /// Duration of the acceleration ramp actually used (t_ramp, or less for a triangle).
    t_acc: f64,
    /// Acceleration magnitude (0 when t_ramp = 0: velocity steps).
    accel: f64,
    /// Duration of one move.
    t_move: f64,
}

fn err(msg: String) -> ModelError {
    ModelError::Error(msg)
}

fn finite(name: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(format!("parameter {name} = {v} must be finite")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), ModelError> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(err(format!("parameter {name} = {} s must be >= 0", num(v))))
    }
}

impl Trapezoid {
    /// Validate the path parameters and precompute the move profile.
    ///
    /// Errors name the parameter: `x_hi`/`x_lo` (finite, `x_lo < x_hi`), `v_max` (finite,
    /// `> 0`), `t_ramp`, `t_dwell`, `t_hold` (finite, `>= 0`).
    pub fn new(
        x_hi: f64,
        x_lo: f64,
        v_max: f64,
        t_ramp: f64,
        t_dwell: f64,
        t_hold: f64,
    ) -> Result<Self, ModelError> {
        finite("x_hi", x_hi)?;
        finite("x_lo", x_lo)?;
        if x_lo >= x_hi {
            return Err(err(format!(
                "parameter x_lo = {} m must be smaller than x_hi = {} m",
                num(x_lo),
                num(x_hi)
            )));
        }
        finite("v_max", v_max)?;
        if v_max <= 0.0 {
            return Err(err(format!(
                "parameter v_max = {} m/s must be > 0",
                num(v_max)
            )));
        }
        non_negative("t_ramp", t_ramp)?;
        non_negative("t_dwell", t_dwell)?;
        non_negative("t_hold", t_hold)?;
        let path = Self::build(x_hi, x_lo, v_max, t_ramp, t_dwell, t_hold);
        if !(path.period().is_finite() && path.period() > 0.0) {
            return Err(err(format!(
                "parameters x_hi, x_lo, v_max give a non-finite period {} s",
                num(path.period())
            )));
        }
        Ok(path)
    }

    /// Precompute without validation (the arguments must satisfy [`Trapezoid::new`]'s checks).
    pub(crate) fn build(
        x_hi: f64,
        x_lo: f64,
        v_max: f64,
        t_ramp: f64,
        t_dwell: f64,
        t_hold: f64,
    ) -> Self {
        let stroke = x_hi - x_lo;
        // A ramp so short that v_max/t_ramp overflows is a step in speed, like t_ramp = 0.
        let (v_peak, t_acc, accel, t_move) = if t_ramp == 0.0 || !(v_max / t_ramp).is_finite() {
            (v_max, 0.0, 0.0, stroke / v_max)
        } else {
            let a = v_max / t_ramp;
            if v_max * t_ramp <= stroke {
                (v_max, t_ramp, a, stroke / v_max + t_ramp)
            } else {
                let t_acc = (stroke / a).sqrt();
                (a * t_acc, t_acc, a, 2.0 * t_acc)
            }
        };
        Trapezoid {
            x_hi,
            x_lo,
            t_hold,
            t_dwell,
            stroke,
            v_peak,
            t_acc,
            accel,
            t_move,
        }
    }

    /// Period of the repeating cycle, `2·(t_move + t_dwell)`.
    pub fn period(&self) -> f64 {
        2.0 * (self.t_move + self.t_dwell)
    }

    /// Duration of one move.
    pub fn move_time(&self) -> f64 {
        self.t_move
    }

    /// Peak speed reached in a move (v_max unless the profile is triangular).
    pub fn peak_speed(&self) -> f64 {
        self.v_peak
    }

    /// Distance travelled and speed (both ≥ 0) at time `tau ∈ [0, t_move]` into a move.
    fn in_move(&self, tau: f64) -> (f64, f64) {
        if tau < self.t_acc {
            (0.5 * self.accel * tau * tau, self.accel * tau)
        } else if tau < self.t_move - self.t_acc {
            (
                0.5 * self.v_peak * self.t_acc + self.v_peak * (tau - self.t_acc),
                self.v_peak,
            )
        } else {
            let r = (self.t_move - tau).max(0.0);
            (
                self.stroke - 0.5 * self.accel * r * r,
                if self.t_acc > 0.0 {
                    self.accel * r
                } else {
                    0.0
                },
            )
        }
    }

    /// Reference position and velocity at time `s` since the start (`s < 0` is treated as 0).
    pub fn at(&self, s: f64) -> (f64, f64) {
        let s = s.max(0.0);
        if s < self.t_hold {
            return (self.x_hi, 0.0);
        }
        let c = (s - self.t_hold).rem_euclid(self.period());
        let t_move = self.t_move;
        if c < t_move {
            let (d, v) = self.in_move(c);
            (self.x_hi - d, -v)
        } else if c < t_move + self.t_dwell {
            (self.x_lo, 0.0)
        } else if c < 2.0 * t_move + self.t_dwell {
            let (d, v) = self.in_move(c - t_move - self.t_dwell);
            (self.x_lo + d, v)
        } else {
            (self.x_hi, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_path() -> Trapezoid {
        Trapezoid::new(0.52, 0.06, 0.03, 0.5, 2.0, 2.0).unwrap()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn timing_of_the_default_path() {
        let p = default_path();
        // t_m = 0.46/0.03 + 0.5 = 15.8333 s, T = 2*(15.8333 + 2) = 35.6667 s.
        assert!(close(p.move_time(), 0.46 / 0.03 + 0.5, 1e-12));
        assert!(close(p.period(), 35.666_666_666_666_67, 1e-9));
        assert_eq!(p.peak_speed(), 0.03);
    }

    #[test]
    fn positions_and_velocities_at_chosen_times() {
        let p = default_path();
        // Hold.
        assert_eq!(p.at(1.0), (0.52, 0.0));
        assert_eq!(p.at(0.0), (0.52, 0.0));
        // Mid retract ramp: tau = 0.25, a = 0.06: v = -0.015, d = 0.5*0.06*0.0625 = 1.875e-3.
        let (x, v) = p.at(2.25);
        assert!(close(v, -0.015, 1e-12), "v = {v}");
        assert!(close(x, 0.52 - 1.875e-3, 1e-12), "x = {x}");
        // End of ramp: tau = 0.5: d = 0.0075, v = -0.03.
        let (x, v) = p.at(2.5);
        assert!(close(v, -0.03, 1e-12));
        assert!(close(x, 0.52 - 0.0075, 1e-12));
        // Constant speed: tau = 10: d = 0.0075 + 0.03*9.5 = 0.2925.
        let (x, v) = p.at(12.0);
        assert_eq!(v, -0.03);
        assert!(close(x, 0.52 - 0.2925, 1e-12), "x = {x}");
        // Mid ramp-down: tau = t_m - 0.25: v = -0.015, x = x_lo + 1.875e-3.
        let t_m = p.move_time();
        let (x, v) = p.at(2.0 + t_m - 0.25);
        assert!(close(v, -0.015, 1e-9), "v = {v}");
        assert!(close(x, 0.06 + 1.875e-3, 1e-9), "x = {x}");
        // End of the retract and dwell at x_lo.
        let (x, v) = p.at(2.0 + t_m + 1e-9);
        assert!(close(x, 0.06, 1e-12) && v == 0.0, "x = {x} v = {v}");
        let (x, v) = p.at(2.0 + t_m + 1.0);
        assert_eq!((x, v), (0.06, 0.0));
        // Extension, constant speed: tau = 8 into the extend move: x = 0.06 + 0.0075 + 0.03*7.5.
        let (x, v) = p.at(2.0 + t_m + 2.0 + 8.0);
        assert_eq!(v, 0.03);
        assert!(close(x, 0.06 + 0.0075 + 0.225, 1e-12), "x = {x}");
        // Dwell at x_hi after the extension.
        let (x, v) = p.at(2.0 + 2.0 * t_m + 2.0 + 1.0);
        assert_eq!((x, v), (0.52, 0.0));
    }

    #[test]
    fn continuity_at_1_ms() {
        let p = default_path();
        let dt = 1e-3;
        let a = 0.03 / 0.5;
        let (mut x0, mut v0) = p.at(0.0);
        let n = (2.5 * p.period() / dt) as usize;
        let mut max_dx: f64 = 0.0;
        let mut max_dv: f64 = 0.0;
        for k in 1..=n {
            let (x, v) = p.at(k as f64 * dt);
            max_dx = max_dx.max((x - x0).abs());
            max_dv = max_dv.max((v - v0).abs());
            assert!(v.abs() <= 0.03 + 1e-15);
            assert!((0.06 - 1e-12..=0.52 + 1e-12).contains(&x));
            (x0, v0) = (x, v);
        }
        assert!(max_dx <= 0.03 * dt + 1e-12, "max dx = {max_dx}");
        assert!(max_dv <= a * dt + 1e-12, "max dv = {max_dv}");
        // The profile really moves at full speed somewhere (the bound is attained).
        assert!(max_dx > 0.99 * 0.03 * dt);
    }

    #[test]
    fn periodic_after_the_hold() {
        let p = default_path();
        let t_per = p.period();
        for k in 0..400 {
            let s = 2.0 + k as f64 * 0.0917;
            let (x1, v1) = p.at(s);
            let (x2, v2) = p.at(s + t_per);
            let (x3, v3) = p.at(s + 20.0 * t_per);
            assert!(close(x1, x2, 1e-9) && close(v1, v2, 1e-9), "s = {s}");
            assert!(close(x1, x3, 1e-9) && close(v1, v3, 1e-9), "s = {s}");
        }
    }

    #[test]
    fn integral_of_velocity_is_position() {
        // Trapezoidal-rule integration of v over one full cycle reproduces x at 1 ms resolution.
        let p = default_path();
        let dt = 1e-3;
        let (mut x_int, mut v_prev) = p.at(0.0);
        for k in 1..=((p.period() + 2.0) / dt) as usize {
            let (x, v) = p.at(k as f64 * dt);
            x_int += 0.5 * (v + v_prev) * dt;
            v_prev = v;
            assert!(
                (x_int - x).abs() < 1e-6,
                "t = {} x = {x} int = {x_int}",
                k as f64 * dt
            );
        }
    }

    #[test]
    fn triangular_profile_when_the_move_is_short() {
        // D = 0.01 m, v_max = 0.03, t_ramp = 0.5: a = 0.06, v_max*t_ramp = 0.015 > D.
        // Peak speed sqrt(a D) = sqrt(6e-4) = 0.024495, t_acc = sqrt(D/a) = 0.40825 s.
        let p = Trapezoid::new(0.52, 0.51, 0.03, 0.5, 1.0, 0.0).unwrap();
        assert!(close(p.peak_speed(), 6e-4_f64.sqrt(), 1e-12));
        assert!(close(p.move_time(), 2.0 * (0.01_f64 / 0.06).sqrt(), 1e-12));
        let t_acc = (0.01_f64 / 0.06).sqrt();
        let (x, v) = p.at(t_acc);
        assert!(close(v, -6e-4_f64.sqrt(), 1e-9));
        assert!(close(x, 0.515, 1e-9), "x = {x}"); // half-way at the peak
        let (x, v) = p.at(p.move_time() + 0.5);
        assert_eq!((x, v), (0.51, 0.0));
    }

    #[test]
    fn rectangular_profile_without_ramp() {
        let p = Trapezoid::new(0.52, 0.06, 0.03, 0.0, 2.0, 2.0).unwrap();
        assert!(close(p.move_time(), 0.46 / 0.03, 1e-12));
        let (x, v) = p.at(2.0 + 1.0);
        assert_eq!(v, -0.03);
        assert!(close(x, 0.49, 1e-12));
    }

    #[test]
    fn invalid_parameters_name_the_parameter() {
        let cases: [(&str, Result<Trapezoid, ModelError>); 9] = [
            ("x_lo", Trapezoid::new(0.52, 0.52, 0.03, 0.5, 2.0, 2.0)),
            ("x_lo", Trapezoid::new(0.52, 0.6, 0.03, 0.5, 2.0, 2.0)),
            ("x_hi", Trapezoid::new(f64::NAN, 0.06, 0.03, 0.5, 2.0, 2.0)),
            ("v_max", Trapezoid::new(0.52, 0.06, 0.0, 0.5, 2.0, 2.0)),
            ("v_max", Trapezoid::new(0.52, 0.06, -0.03, 0.5, 2.0, 2.0)),
            ("t_ramp", Trapezoid::new(0.52, 0.06, 0.03, -0.1, 2.0, 2.0)),
            ("t_dwell", Trapezoid::new(0.52, 0.06, 0.03, 0.5, -1.0, 2.0)),
            ("t_hold", Trapezoid::new(0.52, 0.06, 0.03, 0.5, 2.0, -1.0)),
            (
                "t_hold",
                Trapezoid::new(0.52, 0.06, 0.03, 0.5, 2.0, f64::INFINITY),
            ),
        ];
        for (name, r) in cases {
            match r {
                Err(ModelError::Error(m)) => {
                    assert!(m.contains(&format!("parameter {name} ")), "{name}: {m}")
                }
                other => panic!("{name}: expected an error, got {other:?}"),
            }
        }
    }
}
