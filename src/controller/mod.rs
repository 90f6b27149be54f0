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
//! * Outputs: `u_fb = kp·e`, `u_ff = z_active·v_ref` (the parts before compensation and
//!   saturation), `u` = saturated (and, if enabled, compensated) command, `z_ff_pos`/`z_ff_neg` =
//!   the states (single-state laws show their one state in both; `fixed` shows the fixed gains).
//!
//! `do_step` does not allocate (only its error path formats a message).

pub mod deadband;
pub mod laws;
pub mod reference;

use fmi::{EnumType, Log, Model, ModelError, ModelInfo, Units, Var};
use serde::{Deserialize, Serialize};

pub use laws::{Adaptation, FeedforwardState, Gains, Law};
pub use reference::Trapezoid;

/// The `ControlLaw` enumeration type; item k has value k+1 (= [`Law::value`]).
pub static CONTROL_LAW: EnumType = EnumType {
    name: "ControlLaw",
    description: "Feedforward control law",
    items: &[
        (
            "fixed",
            "Fixed theoretical gains A_piston/Q_max (v_ref > 0) and A_annulus/Q_max (Eq. 7)",
        ),
        ("mit", "MIT rule, one state for both directions (Eqs. 8-9)"),
        (
            "sign_sign",
            "Sign-sign with tanh, one state for both directions (Eqs. 10-12)",
        ),
        (
            "mit_differential",
            "Differential MIT rule, one state per direction (Eqs. 20-23)",
        ),
        (
            "sign_sign_differential",
            "Differential sign-sign with tanh, one state per direction (Eqs. 24-27)",
        ),
    ],
};

const D_PISTON: f64 = 0.15;
const D_ROD: f64 = 0.1;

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
    /// Control law, [`Law::value`].
    pub law: i32,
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

    // ---- calculated parameters
    pub k_ff_pos: f64,
    pub k_ff_neg: f64,

    // ---- outputs
    pub u: f64,
    pub x_ref: f64,
    pub v_ref: f64,
    pub e: f64,
    pub u_ff: f64,
    pub u_fb: f64,

    // ---- state
    z: FeedforwardState,
    active_law: Law,
    gains: Gains,
    path: Trapezoid,
    /// Time origin of the reference generator (`t0` of `initialize`).
    t_start: f64,
    /// Time of the current sample.
    time: f64,
    /// Number of samples in which the anti-windup rule dropped the increment.
    frozen_samples: u64,
}

impl Default for AdaptiveFeedforward {
    fn default() -> Self {
        let a_piston = std::f64::consts::PI * D_PISTON * D_PISTON / 4.0;
        let a_annulus = std::f64::consts::PI * (D_PISTON * D_PISTON - D_ROD * D_ROD) / 4.0;
        let q_max = 40.0 / 60000.0;
        let (x_hi, x_lo, v_max, t_ramp, t_dwell, t_hold) = (0.52, 0.06, 0.03, 0.5, 2.0, 2.0);
        let mut m = AdaptiveFeedforward {
            x: 0.52,
            x_ref_ext: 0.52,
            v_ref_ext: 0.0,
            law: Law::default().value(),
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
            k_ff_pos: 0.0,
            k_ff_neg: 0.0,
            u: 0.0,
            x_ref: x_hi,
            v_ref: 0.0,
            e: 0.0,
            u_ff: 0.0,
            u_fb: 0.0,
            z: FeedforwardState::default(),
            active_law: Law::default(),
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
        };
        m.calculate();
        m.gains = m.collect_gains();
        m
    }
}

fn fail(msg: String) -> ModelError {
    ModelError::Error(msg)
}

fn check_finite(name: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(fail(format!("parameter `{name}` = {v} must be finite")))
    }
}

fn check_non_negative(name: &str, v: f64) -> Result<(), ModelError> {
    check_finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(fail(format!("parameter `{name}` = {v} must be >= 0")))
    }
}

fn check_positive(name: &str, v: f64) -> Result<(), ModelError> {
    check_finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(fail(format!("parameter `{name}` = {v} must be > 0")))
    }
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

    /// Time of the current sample (the time the outputs belong to).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The control law in use after `initialize`.
    pub fn active_law(&self) -> Law {
        self.active_law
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

    /// Check every parameter; the error message names the offending parameter.
    pub fn validate(&self) -> Result<(Law, Trapezoid), ModelError> {
        let law = Law::from_value(self.law).ok_or_else(|| {
            fail(format!(
                "parameter `law` = {} is not a ControlLaw value (1..=5)",
                self.law
            ))
        })?;
        check_non_negative("kp", self.kp)?;
        check_non_negative("gamma_mit", self.gamma_mit)?;
        check_non_negative("gamma_ss", self.gamma_ss)?;
        check_positive("k_e", self.k_e)?;
        check_positive("k_v", self.k_v)?;
        check_non_negative("z_ff_pos_start", self.z_ff_pos_start)?;
        check_non_negative("z_ff_neg_start", self.z_ff_neg_start)?;
        check_positive("A_piston", self.a_piston)?;
        check_positive("A_annulus", self.a_annulus)?;
        if self.a_annulus >= self.a_piston {
            return Err(fail(format!(
                "parameter `A_annulus` = {} m2 must be smaller than `A_piston` = {} m2",
                self.a_annulus, self.a_piston
            )));
        }
        check_positive("Q_max", self.q_max)?;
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
                "parameter `v_max` = {} m/s needs a valve command of {:.3} out / {:.3} in \
                 (v_max*A/Q_max), more than 1: the valve cannot deliver it (limit {:.5} m/s)",
                self.v_max,
                u_out,
                u_in,
                self.q_max / self.a_piston
            )));
        }
        if !(self.u_db_pos.is_finite() && (0.0..1.0).contains(&self.u_db_pos)) {
            return Err(fail(format!(
                "parameter `u_db_pos` = {} must lie in [0, 1)",
                self.u_db_pos
            )));
        }
        if !(self.u_db_neg.is_finite() && self.u_db_neg > -1.0 && self.u_db_neg <= 0.0) {
            return Err(fail(format!(
                "parameter `u_db_neg` = {} must lie in (-1, 0]",
                self.u_db_neg
            )));
        }
        if !(self.u_db_band.is_finite() && (0.0..1.0).contains(&self.u_db_band)) {
            return Err(fail(format!(
                "parameter `u_db_band` = {} must lie in [0, 1)",
                self.u_db_band
            )));
        }
        Ok((law, path))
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
        if let Some(h) = h {
            let a = laws::adapt(self.active_law, &self.gains, &mut self.z, e, v_ref, h);
            if matches!(a, Adaptation::Frozen(_)) {
                self.frozen_samples += 1;
            }
        }
        let c = laws::command(self.active_law, &self.gains, &self.z, e, v_ref);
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
            max_communication_step: 1.0,
        }
    }

    fn units() -> Units {
        crate::units::select(&["1", "m", "m/s", "m2", "m3/s", "s", "1/m", "s/m", "s/m3"])
    }

    fn variables() -> Vec<Var<Self>> {
        type V = Var<AdaptiveFeedforward>;
        const ALL_IN: &[&str] = &["x", "x_ref_ext", "v_ref_ext"];
        vec![
            // ---- inputs
            V::real(
                "x",
                "Measured cylinder stroke",
                |m| m.x,
                |m, v| m.x = v,
            )
            .input()
            .unit("m")
            .display_unit("mm"),
            V::real(
                "x_ref_ext",
                "External position reference (used if external_reference)",
                |m| m.x_ref_ext,
                |m, v| m.x_ref_ext = v,
            )
            .input()
            .unit("m")
            .display_unit("mm"),
            V::real(
                "v_ref_ext",
                "External velocity reference (used if external_reference)",
                |m| m.v_ref_ext,
                |m, v| m.v_ref_ext = v,
            )
            .input()
            .unit("m/s")
            .display_unit("mm/s"),
            // ---- outputs
            V::real(
                "u",
                "Valve command: kp*e + u_ff, deadband-compensated if enabled, saturated to [-1, 1]",
                |m| m.u,
                |m, v| m.u = v,
            )
            .output()
            .discrete()
            .unit("1")
            .min(-1.0)
            .max(1.0)
            .depends_on(ALL_IN),
            V::real(
                "x_ref",
                "Position reference (generator, or x_ref_ext if external_reference)",
                |m| m.x_ref,
                |m, v| m.x_ref = v,
            )
            .output()
            .discrete()
            .unit("m")
            .display_unit("mm")
            .depends_on(&["x_ref_ext"]),
            V::real(
                "v_ref",
                "Velocity reference (generator, or v_ref_ext if external_reference)",
                |m| m.v_ref,
                |m, v| m.v_ref = v,
            )
            .output()
            .discrete()
            .unit("m/s")
            .display_unit("mm/s")
            .depends_on(&["v_ref_ext"]),
            V::real(
                "e",
                "Position error x_ref - x",
                |m| m.e,
                |m, v| m.e = v,
            )
            .output()
            .discrete()
            .unit("m")
            .display_unit("mm")
            .depends_on(&["x", "x_ref_ext"]),
            V::real(
                "u_ff",
                "Feedforward part of the command, z*v_ref (before compensation and saturation)",
                |m| m.u_ff,
                |m, v| m.u_ff = v,
            )
            .output()
            .discrete()
            .unit("1")
            .depends_on(ALL_IN),
            V::real(
                "u_fb",
                "Feedback part of the command, kp*e (before compensation and saturation)",
                |m| m.u_fb,
                |m, v| m.u_fb = v,
            )
            .output()
            .discrete()
            .unit("1")
            .depends_on(&["x", "x_ref_ext"]),
            V::real(
                "z_ff_pos",
                "Out-stroke feedforward gain (the single state for mit/sign_sign, k_ff_pos for fixed)",
                |m| m.z.z_pos,
                |m, v| m.z.z_pos = v,
            )
            .output()
            .discrete()
            .unit("s/m")
            .depends_on(ALL_IN),
            V::real(
                "z_ff_neg",
                "In-stroke feedforward gain (the single state for mit/sign_sign, k_ff_neg for fixed)",
                |m| m.z.z_neg,
                |m, v| m.z.z_neg = v,
            )
            .output()
            .discrete()
            .unit("s/m")
            .depends_on(ALL_IN),
            // ---- controller parameters
            V::enumeration(
                "law",
                "Control law",
                &CONTROL_LAW,
                |m| m.law,
                |m, v| m.law = v,
            )
            .parameter(),
            V::real(
                "kp",
                "Proportional position gain",
                |m| m.kp,
                |m, v| m.kp = v,
            )
            .parameter()
            .unit("1/m")
            .min(0.0),
            V::real(
                "gamma_mit",
                "Adaptation gain of the MIT laws",
                |m| m.gamma_mit,
                |m, v| m.gamma_mit = v,
            )
            .parameter()
            .unit("s/m3")
            .min(0.0),
            V::real(
                "gamma_ss",
                "Adaptation gain of the sign-sign laws (dz/dt = gamma_ss*tanh*tanh)",
                |m| m.gamma_ss,
                |m, v| m.gamma_ss = v,
            )
            .parameter()
            .unit("1/m")
            .min(0.0),
            V::real(
                "k_e",
                "tanh sharpness for the position error (sign-sign laws)",
                |m| m.k_e,
                |m, v| m.k_e = v,
            )
            .parameter()
            .unit("1/m")
            .min(0.0),
            V::real(
                "k_v",
                "tanh sharpness for the velocity reference (sign-sign laws)",
                |m| m.k_v,
                |m, v| m.k_v = v,
            )
            .parameter()
            .unit("s/m")
            .min(0.0),
            V::real(
                "z_ff_pos_start",
                "Initial out-stroke feedforward state (also the single state of mit/sign_sign)",
                |m| m.z_ff_pos_start,
                |m, v| m.z_ff_pos_start = v,
            )
            .parameter()
            .unit("s/m")
            .min(0.0),
            V::real(
                "z_ff_neg_start",
                "Initial in-stroke feedforward state (differential laws)",
                |m| m.z_ff_neg_start,
                |m, v| m.z_ff_neg_start = v,
            )
            .parameter()
            .unit("s/m")
            .min(0.0),
            V::real(
                "A_piston",
                "Piston area of the cylinder (nominal model of the feedforward)",
                |m| m.a_piston,
                |m, v| m.a_piston = v,
            )
            .parameter()
            .unit("m2")
            .display_unit("cm2")
            .min(0.0),
            V::real(
                "A_annulus",
                "Annulus (rod-side) area of the cylinder (nominal model)",
                |m| m.a_annulus,
                |m, v| m.a_annulus = v,
            )
            .parameter()
            .unit("m2")
            .display_unit("cm2")
            .min(0.0),
            V::real(
                "Q_max",
                "Valve flow at full command (nominal model)",
                |m| m.q_max,
                |m, v| m.q_max = v,
            )
            .parameter()
            .unit("m3/s")
            .display_unit("L/min")
            .min(0.0),
            V::real(
                "k_ff_pos",
                "Theoretical out-stroke feedforward gain A_piston/Q_max",
                |m| m.k_ff_pos,
                |m, v| m.k_ff_pos = v,
            )
            .calculated_parameter()
            .unit("s/m"),
            V::real(
                "k_ff_neg",
                "Theoretical in-stroke feedforward gain A_annulus/Q_max",
                |m| m.k_ff_neg,
                |m, v| m.k_ff_neg = v,
            )
            .calculated_parameter()
            .unit("s/m"),
            // ---- reference generator
            V::boolean(
                "external_reference",
                "Take the reference from x_ref_ext/v_ref_ext instead of the generator",
                |m| m.external_reference,
                |m, v| m.external_reference = v,
            )
            .parameter(),
            V::real(
                "x_hi",
                "Generator: extended end position (start of the path)",
                |m| m.x_hi,
                |m, v| m.x_hi = v,
            )
            .parameter()
            .unit("m")
            .display_unit("mm"),
            V::real(
                "x_lo",
                "Generator: retracted end position",
                |m| m.x_lo,
                |m, v| m.x_lo = v,
            )
            .parameter()
            .unit("m")
            .display_unit("mm"),
            V::real(
                "v_max",
                "Generator: cruise speed of a move",
                |m| m.v_max,
                |m, v| m.v_max = v,
            )
            .parameter()
            .unit("m/s")
            .display_unit("mm/s")
            .min(0.0),
            V::real(
                "t_ramp",
                "Generator: acceleration ramp time (acceleration v_max/t_ramp)",
                |m| m.t_ramp,
                |m, v| m.t_ramp = v,
            )
            .parameter()
            .unit("s")
            .min(0.0),
            V::real(
                "t_dwell",
                "Generator: dwell time at each end",
                |m| m.t_dwell,
                |m, v| m.t_dwell = v,
            )
            .parameter()
            .unit("s")
            .min(0.0),
            V::real(
                "t_hold",
                "Generator: initial hold at x_hi",
                |m| m.t_hold,
                |m, v| m.t_hold = v,
            )
            .parameter()
            .unit("s")
            .min(0.0),
            // ---- deadband compensation
            V::boolean(
                "deadband_compensation",
                "Apply the valve deadband compensation of Eq. 28",
                |m| m.deadband_compensation,
                |m, v| m.deadband_compensation = v,
            )
            .parameter(),
            V::real(
                "u_db_pos",
                "Out-stroke valve deadband u+ (Eq. 28)",
                |m| m.u_db_pos,
                |m, v| m.u_db_pos = v,
            )
            .parameter()
            .unit("1")
            .min(0.0)
            .max(1.0),
            V::real(
                "u_db_neg",
                "In-stroke valve deadband u- (Eq. 28)",
                |m| m.u_db_neg,
                |m, v| m.u_db_neg = v,
            )
            .parameter()
            .unit("1")
            .min(-1.0)
            .max(0.0),
            V::real(
                "u_db_band",
                "Desired closed band u~ around zero command (Eq. 28)",
                |m| m.u_db_band,
                |m, v| m.u_db_band = v,
            )
            .parameter()
            .unit("1")
            .min(0.0)
            .max(1.0),
        ]
    }

    fn calculate(&mut self) {
        self.k_ff_pos = self.a_piston / self.q_max;
        self.k_ff_neg = self.a_annulus / self.q_max;
    }

    fn initialize(&mut self, t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !t0.is_finite() {
            return Err(fail(format!("start time {t0} must be finite")));
        }
        let (law, path) = self.validate()?;
        self.calculate();
        self.active_law = law;
        self.path = path;
        self.gains = self.collect_gains();
        self.z = laws::initial_state(law, &self.gains, self.z_ff_pos_start, self.z_ff_neg_start);
        self.t_start = t0;
        self.frozen_samples = 0;
        self.sample(t0, None);
        Ok(())
    }

    fn validate_restored(&mut self, initialized: bool) -> Result<(), String> {
        // The layer checked the declared variables; the rest is rebuilt from the parameters or
        // checked here, so that a forged buffer cannot produce a state `initialize` could not.
        if !initialized {
            return Ok(());
        }
        let (law, path) = self.validate().map_err(|e| e.message().to_string())?;
        self.calculate();
        self.active_law = law;
        self.path = path;
        self.gains = self.collect_gains();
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
        if self.time < self.t_start {
            return Err(format!(
                "sample time {} is before the start {}",
                self.time, self.t_start
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !(h.is_finite() && h > 0.0 && t.is_finite()) {
            return Err(ModelError::Discard(format!(
                "communication step h = {h} at t = {t} must be finite and > 0"
            )));
        }
        let dt = t - self.time;
        if dt < 0.0 {
            return Err(ModelError::Error(format!(
                "sample time {t} is before the previous sample {}",
                self.time
            )));
        }
        self.sample(t, (dt > 0.0).then_some(dt));
        Ok(())
    }
}

#[cfg(test)]
mod tests;
