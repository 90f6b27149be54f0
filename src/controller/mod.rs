//! Adaptive feedforward controller (paper Eqs. 7-12, 20-28) and reference generator.
//!
//! [`AdaptiveFeedforward`] is a sampled (discrete-time) position controller of the knuckle
//! cylinder: `u = sat(db(kp·e + z·v_ref))`, with `e = x_ref − x`, a feedforward gain `z` that is
//! fixed or adapted (see [`laws`]), optional deadband compensation `db` (paper Eq. 28, see
//! [`deadband`]) and saturation to [−1, 1]. The reference comes from the trapezoidal
//! point-to-point generator of [`reference`] or, with `external_reference = true`, from the inputs
//! `x_ref_ext`, `v_ref_ext`.
//!
//! # Discrete-time semantics
//!
//! The controller is a sampled-data controller with sample-and-hold at the communication points,
//! as on the paper's CompactRIO (read x, compute, write u, every tick) and as Simulink-generated
//! co-simulation FMUs behave:
//! * `initialize(t0)` computes sample 0: the reference at `t0`, `e0 = x_ref(t0) − x`, the states
//!   at their start values (no increment), and `u0`. All outputs are valid right after it.
//!   The generator's time origin is `t0` (the path is a function of `t − t0`).
//! * `do_step(t, h)` takes the sample at `t`: the reference at `t`, `e = x_ref(t) − x` with `x`
//!   the input as set before the call (the measurement at `t`), a backward-Euler increment
//!   `z += Δt·ż(e, v_ref)` with `Δt` the time since the previous sample (0 for the first step
//!   from `t0`, which therefore repeats sample 0 with the current `x`; anti-windup: see
//!   [`laws`]), then `u` from the new `z`. `u` is a zero-order-hold output: after
//!   `DoStep(t, h)` it is the command issued at `t` and held over `[t, t + h)`, and every other
//!   output belongs to the same sample at `t` (they are consistent with each other: `e` is
//!   `x_ref − x` of one instant). A Gauss-Seidel master that steps the controller first thus
//!   gives the plant, over `[t, t + h)`, exactly the command computed from `x(t)`: the loop of
//!   the paper, with no extra delay. A Jacobi master adds one step of delay.
//! * With the sample period `T_s > 0` the samples are on the fixed grid `t0 + k·T_s` instead,
//!   whatever the communication step: `do_step(t, h)` takes the grid's instants in `[t, t + h)`
//!   in turn, with the inputs held and `Δt = T_s`, or none (the outputs are held); see [`grid`].
//!   `T_s = 0` (the default) is the sample at every communication point above.
//! * Outputs: `u_fb = kp·e`, `u_ff = z_active·v_ref` (the parts before compensation and
//!   saturation), `u` = saturated (and, if enabled, compensated) command, `z_ff_pos`/`z_ff_neg` =
//!   the states (single-state laws show their one state in both; `fixed` shows the fixed gains).
//!
//! `do_step` does not allocate (only its error path formats a message).

pub mod deadband;
pub mod grid;
pub mod laws;
pub mod reference;

use fmi::{num, Log, Model, ModelError, ModelInfo, Units, Var};
use serde::{Deserialize, Serialize};

pub use laws::{Adaptation, FeedforwardState, Gains, Law};
pub use reference::Trapezoid;

/// The controller model. Public fields are the FMI variables (SI units); the rest is state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveFeedforward {
    // ---- inputs
    /// Measured cylinder stroke [m].
    pub x: f64,
    /// External position reference [m].
    pub x_ref_ext: f64,
    /// External velocity reference [m/s].
    pub v_ref_ext: f64,

    // ---- parameters
    /// Control law.
    pub law: Law,
    /// Control law as an Integer, for importers without FMI Enumerations: 0 = as `law`, 1..5 =
    /// the item of that value, which then overrides `law` (see [`AdaptiveFeedforward::active_law`]).
    pub law_int: i32,
    pub kp: f64,
    pub gamma_mit: f64,
    pub gamma_ss: f64,
    pub k_e: f64,
    pub k_v: f64,
    pub z_ff_pos_start: f64,
    pub z_ff_neg_start: f64,
    pub a_piston: f64,
    pub a_annulus: f64,
    pub q_max: f64,
    pub x_hi: f64,
    pub x_lo: f64,
    pub v_max: f64,
    pub t_ramp: f64,
    pub t_dwell: f64,
    pub t_hold: f64,
    pub external_reference: bool,
    pub deadband_compensation: bool,
    pub u_db_pos: f64,
    pub u_db_neg: f64,
    pub u_db_band: f64,
    /// Sample period [s]; 0 = a sample at every communication point (see [`grid`]).
    pub t_s: f64,

    // ---- calculated parameters
    pub k_ff_pos: f64,
    pub k_ff_neg: f64,
    /// The value of the law in use (1..5, calculated from `law` and `law_int`).
    pub law_in_use: i32,

    // ---- outputs
    pub u: f64,
    pub x_ref: f64,
    pub v_ref: f64,
    pub e: f64,
    pub u_ff: f64,
    pub u_fb: f64,

    // ---- state
    /// The law in use, fixed at `initialize` ([`AdaptiveFeedforward::active_law`]: `law` and
    /// `law_int` are fixed parameters), so that a sample does not resolve it again.
    running_law: Law,
    z: FeedforwardState,
    gains: Gains,
    path: Trapezoid,
    /// Time origin of the reference generator (`t0` of `initialize`).
    t_start: f64,
    /// Time of the current sample.
    time: f64,
    /// Number of samples in which the anti-windup rule dropped the increment.
    frozen_samples: u64,
    /// With `t_s > 0`: the grid index of the current sample (its instant is `t_start + k·t_s`).
    k: u64,
}

impl Default for AdaptiveFeedforward {
    fn default() -> Self {
        use crate::crane::{D_PISTON, D_ROD, Q_MAX};
        let a_piston = std::f64::consts::PI * D_PISTON * D_PISTON / 4.0;
        let a_annulus = std::f64::consts::PI * (D_PISTON * D_PISTON - D_ROD * D_ROD) / 4.0;
        let q_max = Q_MAX;
        let (x_hi, x_lo, v_max, t_ramp, t_dwell, t_hold) = (0.52, 0.06, 0.03, 0.5, 2.0, 2.0);
        let mut m = AdaptiveFeedforward {
            x: 0.52,
            x_ref_ext: 0.52,
            v_ref_ext: 0.0,
            law: Law::default(),
            law_int: 0,
            kp: 7.0,
            gamma_mit: 200.0,
            gamma_ss: 0.1,
            k_e: 100.0,
            k_v: 100.0,
            z_ff_pos_start: 0.0,
            z_ff_neg_start: 0.0,
            a_piston,
            a_annulus,
            q_max,
            x_hi,
            x_lo,
            v_max,
            t_ramp,
            t_dwell,
            t_hold,
            external_reference: false,
            deadband_compensation: false,
            u_db_pos: 0.21,
            u_db_neg: -0.31,
            u_db_band: 0.001,
            t_s: 0.0,
            k_ff_pos: 0.0,
            k_ff_neg: 0.0,
            law_in_use: 0,
            u: 0.0,
            x_ref: x_hi,
            v_ref: 0.0,
            e: 0.0,
            u_ff: 0.0,
            u_fb: 0.0,
            running_law: Law::default(),
            z: FeedforwardState::default(),
            gains: Gains {
                kp: 0.0,
                gamma_mit: 0.0,
                gamma_ss: 0.0,
                k_e: 0.0,
                k_v: 0.0,
                k_ff_pos: 0.0,
                k_ff_neg: 0.0,
            },
            path: Trapezoid::build(x_hi, x_lo, v_max, t_ramp, t_dwell, t_hold),
            t_start: 0.0,
            time: 0.0,
            frozen_samples: 0,
            k: 0,
        };
        m.calculate();
        m.gains = m.collect_gains();
        m
    }
}

fn fail(msg: String) -> ModelError {
    ModelError::Error(msg)
}

impl AdaptiveFeedforward {
    /// The current feedforward states.
    pub fn states(&self) -> FeedforwardState {
        self.z
    }

    /// Number of samples so far in which the anti-windup rule froze the adaptation.
    pub fn frozen_samples(&self) -> u64 {
        self.frozen_samples
    }

    /// The control law in use: the item of `law_int` if it is one (1..5), else `law` (`law_int`
    /// = 0, its default). Importers that skip FMI Enumerations (libcosim, Ecos) set `law_int`;
    /// the others set `law` and leave `law_int` at 0.
    pub fn active_law(&self) -> Law {
        Law::from_value(self.law_int).unwrap_or(self.law)
    }

    /// Time of the current sample (the time the outputs belong to).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// With `T_s > 0`, the grid index `k` of the current sample (`time = t0 + k·T_s`): the number
    /// of samples taken since initialization, not counting repeats; 0 with `T_s = 0`.
    pub fn sample_index(&self) -> u64 {
        self.k
    }

    fn collect_gains(&self) -> Gains {
        Gains {
            kp: self.kp,
            gamma_mit: self.gamma_mit,
            gamma_ss: self.gamma_ss,
            k_e: self.k_e,
            k_v: self.k_v,
            k_ff_pos: self.k_ff_pos,
            k_ff_neg: self.k_ff_neg,
        }
    }

    /// Check the relations between parameters (each parameter's own range is declared and
    /// enforced by the FMI layer on every set); the message names the parameters involved.
    pub fn validate(&self) -> Result<Trapezoid, ModelError> {
        if !(self.t_s.is_finite() && self.t_s >= 0.0) {
            return Err(fail(format!(
                "parameter T_s = {} s must be finite and >= 0 (0: a sample at every communication point)",
                self.t_s
            )));
        }
        if self.a_annulus >= self.a_piston {
            return Err(fail(format!(
                "parameter A_annulus = {} m2 must be smaller than A_piston = {} m2",
                num(self.a_annulus),
                num(self.a_piston)
            )));
        }
        let path = Trapezoid::new(
            self.x_hi,
            self.x_lo,
            self.v_max,
            self.t_ramp,
            self.t_dwell,
            self.t_hold,
        )?;
        // The cruise speed must be deliverable by the valve at |u| <= 1 in both directions.
        let v = self.v_max;
        let u_out = v * self.a_piston / self.q_max;
        let u_in = v * self.a_annulus / self.q_max;
        if u_out > 1.0 || u_in > 1.0 {
            return Err(fail(format!(
                "parameter v_max = {} m/s needs a valve command of {:.3} out / {:.3} in \
                 (v_max*A_piston/Q_max, v_max*A_annulus/Q_max), more than 1: the valve cannot \
                 deliver it (limit {} m/s)",
                num(self.v_max),
                u_out,
                u_in,
                num(self.q_max / self.a_piston)
            )));
        }
        Ok(path)
    }

    fn outputs(&self) -> [f64; 6] {
        [self.u, self.x_ref, self.v_ref, self.e, self.u_ff, self.u_fb]
    }

    fn outputs_finite(&self) -> bool {
        [
            self.u,
            self.x_ref,
            self.v_ref,
            self.e,
            self.u_ff,
            self.u_fb,
            self.z.z_pos,
            self.z.z_neg,
        ]
        .iter()
        .all(|v| v.is_finite())
    }

    /// Compute the sample at time `t`; `h = Some(dt)` adapts with the time `dt` since the previous
    /// sample (backward Euler), `None` does not (sample 0).
    fn sample(&mut self, t: f64, h: Option<f64>) {
        let (x_ref, v_ref) = if self.external_reference {
            (self.x_ref_ext, self.v_ref_ext)
        } else {
            self.path.at(t - self.t_start)
        };
        let e = x_ref - self.x;
        let law = self.running_law;
        if let Some(h) = h {
            let a = laws::adapt(law, &self.gains, &mut self.z, e, v_ref, h);
            if matches!(a, Adaptation::Frozen(_)) {
                self.frozen_samples += 1;
            }
        }
        let c = laws::command(law, &self.gains, &self.z, e, v_ref);
        let u = if self.deadband_compensation {
            deadband::compensate(c.u_raw, self.u_db_pos, self.u_db_neg, self.u_db_band)
        } else {
            c.u_raw
        };
        self.x_ref = x_ref;
        self.v_ref = v_ref;
        self.e = e;
        self.u_fb = c.u_fb;
        self.u_ff = c.u_ff;
        self.u = u.clamp(-1.0, 1.0);
        self.time = t;
    }
}

impl Model for AdaptiveFeedforward {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "AdaptiveFeedforward",
            model_identifier: "AdaptiveFeedforward",
            description: "Adaptive feedforward position controller of a pressure-compensated \
                          differential cylinder (fixed, MIT and sign-sign laws, single or \
                          per-direction states) with a trapezoidal point-to-point reference",
            author: "knuckle-fmu developers",
            version: "0.1.0",
            default_experiment: (0.0, 1000.0, 1e-6, 1e-3),
        }
    }

    fn units() -> Units {
        crate::units::select(&["1", "m", "m/s", "m2", "m3/s", "s", "1/m", "s/m", "s/m3"])
    }

    /// One line per variable. Ranges: where the law is defined, bounded generously (gains up to
    /// 1e6-1e9, times up to 1e9 s) so that every command and state stays a finite number.
    #[rustfmt::skip]
    fn variables() -> Vec<Var<Self>> {
        fmi::variables![Self;
            // ---- inputs
            real x: input, "m" / "mm", "Measured cylinder stroke" => x;
            real x_ref_ext: input, "m" / "mm", "External position reference (used if external_reference)" => x_ref_ext;
            real v_ref_ext: input, "m/s" / "mm/s", "External velocity reference (used if external_reference)" => v_ref_ext;
            // ---- outputs
            real u: output discrete, "1", min -1.0, max 1.0, depends(x, x_ref_ext, v_ref_ext), "Valve command: kp*e + u_ff, deadband-compensated if enabled, saturated to [-1, 1]" => u;
            real x_ref: output discrete, "m" / "mm", depends(x_ref_ext), "Position reference (generator, or x_ref_ext if external_reference)" => x_ref;
            real v_ref: output discrete, "m/s" / "mm/s", depends(v_ref_ext), "Velocity reference (generator, or v_ref_ext if external_reference)" => v_ref;
            real e: output discrete, "m" / "mm", depends(x, x_ref_ext), "Position error x_ref - x" => e;
            real u_ff: output discrete, "1", depends(x, x_ref_ext, v_ref_ext), "Feedforward part of the command, z*v_ref (before compensation and saturation)" => u_ff;
            real u_fb: output discrete, "1", depends(x, x_ref_ext), "Feedback part of the command, kp*e (before compensation and saturation)" => u_fb;
            real z_ff_pos: output discrete, "s/m", depends(x, x_ref_ext, v_ref_ext), "Out-stroke feedforward gain (the single state for mit/sign_sign, k_ff_pos for fixed)" => z.z_pos;
            real z_ff_neg: output discrete, "s/m", depends(x, x_ref_ext, v_ref_ext), "In-stroke feedforward gain (the single state for mit/sign_sign, k_ff_neg for fixed)" => z.z_neg;
            // ---- controller parameters
            enumeration law: parameter, "Control law" => law;
            real kp: parameter, "1/m", min 0.0, max 1e6, "Proportional position gain" => kp;
            real gamma_mit: parameter, "s/m3", min 0.0, max 1e9, "Adaptation gain of the MIT laws" => gamma_mit;
            real gamma_ss: parameter, "1/m", min 0.0, max 1e6, "Adaptation gain of the sign-sign laws (dz/dt = gamma_ss*tanh*tanh)" => gamma_ss;
            real k_e: parameter, "1/m", min 0.0, max 1e9, "tanh sharpness for the position error (sign-sign laws)" => k_e;
            real k_v: parameter, "s/m", min 0.0, max 1e9, "tanh sharpness for the velocity reference (sign-sign laws)" => k_v;
            real z_ff_pos_start: parameter, "s/m", min 0.0, max 1e6, "Initial out-stroke feedforward state (also the single state of mit/sign_sign)" => z_ff_pos_start;
            real z_ff_neg_start: parameter, "s/m", min 0.0, max 1e6, "Initial in-stroke feedforward state (differential laws)" => z_ff_neg_start;
            real A_piston: parameter, "m2" / "cm2", min 1e-5, max 1.0, "Piston area of the cylinder (nominal model of the feedforward)" => a_piston;
            real A_annulus: parameter, "m2" / "cm2", min 1e-5, max 1.0, "Annulus (rod-side) area of the cylinder (nominal model)" => a_annulus;
            real Q_max: parameter, "m3/s" / "L/min", min 1e-6, max 1.0, "Valve flow at full command (nominal model)" => q_max;
            real k_ff_pos: calculated_parameter, "s/m", "Theoretical out-stroke feedforward gain A_piston/Q_max" => k_ff_pos;
            real k_ff_neg: calculated_parameter, "s/m", "Theoretical in-stroke feedforward gain A_annulus/Q_max" => k_ff_neg;
            // ---- reference generator
            boolean external_reference: parameter, "Take the reference from x_ref_ext/v_ref_ext instead of the generator" => external_reference;
            real x_hi: parameter, "m" / "mm", min 0.0, max 10.0, "Generator: extended end position (start of the path)" => x_hi;
            real x_lo: parameter, "m" / "mm", min 0.0, max 10.0, "Generator: retracted end position" => x_lo;
            real v_max: parameter, "m/s" / "mm/s", min 1e-4, max 10.0, "Generator: cruise speed of a move" => v_max;
            real t_ramp: parameter, "s", min 0.0, max 1e9, "Generator: acceleration ramp time (acceleration v_max/t_ramp)" => t_ramp;
            real t_dwell: parameter, "s", min 0.0, max 1e9, "Generator: dwell time at each end" => t_dwell;
            real t_hold: parameter, "s", min 0.0, max 1e9, "Generator: initial hold at x_hi" => t_hold;
            // ---- deadband compensation
            boolean deadband_compensation: parameter, "Apply the valve deadband compensation of Eq. 28" => deadband_compensation;
            real u_db_pos: parameter, "1", min 0.0, max 1.0, "Out-stroke valve deadband u+ (Eq. 28)" => u_db_pos;
            real u_db_neg: parameter, "1", min -1.0, max 0.0, "In-stroke valve deadband u- (Eq. 28)" => u_db_neg;
            real u_db_band: parameter, "1", min 0.0, max 1.0, "Desired closed band u~ around zero command (Eq. 28)" => u_db_band;
            // ---- the law for importers without FMI Enumerations (libcosim, Ecos)
            integer law_int: parameter, min 0, max 5, "Control law as an Integer, for importers without enumerations: 0 = as law (default), else this law, overriding law: 1 = fixed, 2 = mit, 3 = sign_sign, 4 = mit_differential, 5 = sign_sign_differential" => law_int;
            integer law_in_use: calculated_parameter, "Control law in use (law_int if it is not 0, else law): 1 = fixed, 2 = mit, 3 = sign_sign, 4 = mit_differential, 5 = sign_sign_differential" => law_in_use;
            // ---- sample period
            real T_s: parameter, "s" / "ms", min 0.0, max 1e9, "Sample period: samples at t0 + k*T_s whatever the communication step (inputs held, outputs held between samples); 0 = a sample at every communication point" => t_s;
        ]
    }

    fn calculate(&mut self) {
        self.k_ff_pos = self.a_piston / self.q_max;
        self.k_ff_neg = self.a_annulus / self.q_max;
        self.law_in_use = self.active_law().value();
    }

    fn initialize(&mut self, t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !t0.is_finite() {
            return Err(fail(format!("start time {t0} s must be finite")));
        }
        let path = self.validate()?;
        self.calculate();
        self.path = path;
        self.gains = self.collect_gains();
        self.running_law = self.active_law();
        self.z = laws::initial_state(
            self.running_law,
            &self.gains,
            self.z_ff_pos_start,
            self.z_ff_neg_start,
        );
        self.t_start = t0;
        self.frozen_samples = 0;
        self.k = 0;
        self.sample(t0, None);
        if !self.outputs_finite() {
            return Err(fail(format!(
                "the first sample at t = {} s is not a finite number (check the gains and the reference)",
                num(t0)
            )));
        }
        Ok(())
    }

    fn validate_restored(&mut self, initialized: bool) -> Result<(), String> {
        // The layer checked the declared variables; the rest is rebuilt from the parameters or
        // checked here, so that a forged buffer cannot produce a state `initialize` could not.
        if !initialized {
            return Ok(());
        }
        let path = self.validate().map_err(|e| e.message().to_string())?;
        self.calculate();
        self.path = path;
        self.gains = self.collect_gains();
        self.running_law = self.active_law();
        for (what, v) in [
            ("z_ff_pos state", self.z.z_pos),
            ("z_ff_neg state", self.z.z_neg),
            ("reference time origin", self.t_start),
            ("sample time", self.time),
        ] {
            if !v.is_finite() {
                return Err(format!("{what} is {v}"));
            }
        }
        if self.t_s == 0.0 && self.k != 0
            || self.t_s > 0.0 && self.time != grid::instant(self.t_start, self.t_s, self.k)
        {
            return Err(format!(
                "sample time {} s is not instant {} of the grid {} s + k * T_s (T_s = {} s)",
                num(self.time),
                self.k,
                num(self.t_start),
                num(self.t_s)
            ));
        }
        if self.time < self.t_start {
            return Err(format!(
                "sample time {} s is before the start {} s",
                num(self.time),
                num(self.t_start)
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !(h.is_finite() && h > 0.0 && t.is_finite()) {
            return Err(ModelError::Discard(format!(
                "communication step h = {} s at t = {} s must be finite and > 0",
                num(h),
                num(t)
            )));
        }
        if self.t_s > 0.0 {
            return self.step_on_grid(t, h);
        }
        let dt = t - self.time;
        if dt < 0.0 {
            return Err(Self::before_previous(t, self.time));
        }
        // What a sample changes, kept to undo a sample that is not finite (a copy of a few
        // words, not of the whole model, in every step).
        let previous = self.undo_point();
        self.sample(t, (dt > 0.0).then_some(dt));
        self.finite_or_undo(previous, t)
    }
}

#[cfg(test)]
mod tests;
