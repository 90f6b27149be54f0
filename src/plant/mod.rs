//! Knuckle-cylinder plant (`shared/design/plant-model.md`): HMF 2020K4 knuckle boom driven by a
//! differential cylinder through a pressure-compensated closed-centre proportional valve and a
//! double counterbalance valve.
//!
//! * States (9): y = [x, omega, p_A1, p_B1, p_A2, p_B2, u_a, u_b, u_s]: the spec's §3 states
//!   with the stroke x in place of the angle beta (same ODE, algebraic kinematics, see
//!   [`rhs::X`]); beta is an output.
//! * Equations: [`rhs::Consts::rhs`] (spec §4, evaluated in the order of §4.9, generic over the
//!   scalar: f64 for stepping, [`scalar::Dual`] for the exact Jacobian); the pressure
//!   compensator is solved algebraically ([`compensator::compensator`]).
//! * Integrator: a fixed-step 4-stage explicit Runge-Kutta method, by default the order-3
//!   extended-stability method [`integrator::Tableau::RKX3`] at `h_int` = 1/3 ms (parameter
//!   `integrator` = 2 selects classic RK4, to be used at `h_int` <= 0.25 ms). A communication
//!   step h is split into n = ceil(h/h_int - 1e-9) equal substeps with the inputs held constant
//!   (ZOH). After every substep the pressures are
//!   clamped to >= p_min and the CBV openings to [0, 1].
//! * Initial state: exact static equilibrium at x0 (§4.10), see [`equilibrium`].
//! * Model Exchange: the same 9 states (declared as the outputs `x`, `omega`, `p_A1`, `p_B1`,
//!   `p_A`, `p_B`, `u_cbv_a`, `u_cbv_b`, `u_s`, with derivatives `der(x)`, ...) and the same
//!   right-hand side. The post-step clamps of CS have no place in a continuous model; the
//!   right-hand side already keeps the states in range on its own (see [`rhs`] §4.7-4.8): the
//!   flows and forces see max(p, p_min) and clamp(u_a, 0, 1), a pressure at or below p_min
//!   cannot fall further (ṗ = 0 there when ṗ < 0), and u̇_a = (u_a* − u_a)/τ_cb with
//!   u_a* in [0, 1] makes [0, 1] invariant. A variable-step solver can overshoot a bound only by
//!   its local error, and that overshoot has no effect on any flow or force.

pub mod compensator;
pub mod integrator;
pub mod jacobian;
pub mod kinematics;
pub mod params;
pub mod rhs;
pub mod scalar;
mod variables;

use fmi::{Log, Model, ModelError, ModelInfo, Units, Var};
use params::{Derived, Params};
use rhs::{Consts, Eval, Inputs, State};
use serde::{Deserialize, Serialize};

/// The most substeps one communication step may take: 1e8, some 20 s of computing (a 1000 s
/// step at the default h_int takes 3e6, about half a second; the longest step at the default
/// h_int is 9.2 h). Longer steps answer fmi2Discard at once, so no step, whatever a forged FMU
/// state holds, keeps `fmi2DoStep` busy for longer.
pub const MAX_SUBSTEPS: f64 = 1e8;

/// The number of equal substeps of at most `h_int` (to a relative 1e-9) into which `advance`
/// splits a step `h`: `max(1, ceil(r - 1e-9 max(r, 1)))` with `r = h/h_int`, so that
/// `h = n h_int`, as rounded, takes n substeps also for n near [`MAX_SUBSTEPS`] (an absolute
/// 1e-9 is below the rounding of `r` there), as a f64 that may exceed [`MAX_SUBSTEPS`]. Each
/// substep is 4 right-hand-side evaluations (both tableaus have 4 stages).
pub fn substeps(h: f64, h_int: f64) -> f64 {
    let r = h / h_int;
    (r - 1e-9 * r.max(1.0)).ceil().max(1.0)
}

/// The outputs (all functions of the state only: no direct feedthrough).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Outputs {
    pub x: f64,
    pub v: f64,
    pub beta: f64,
    pub omega: f64,
    pub p_a2: f64,
    pub p_b2: f64,
    pub p_a1: f64,
    pub p_b1: f64,
    pub p_p: f64,
    pub p_load: f64,
    pub f_cyl: f64,
    pub u_s: f64,
    pub u_a: f64,
    pub u_b: f64,
    pub u_pc: f64,
    pub q_in: f64,
    pub q_out: f64,
    pub h: f64,
    pub m_g: f64,
}

impl Outputs {
    /// Are all outputs finite numbers?
    pub fn all_finite(&self) -> bool {
        [
            self.x,
            self.v,
            self.beta,
            self.omega,
            self.p_a2,
            self.p_b2,
            self.p_a1,
            self.p_b1,
            self.p_p,
            self.p_load,
            self.f_cyl,
            self.u_s,
            self.u_a,
            self.u_b,
            self.u_pc,
            self.q_in,
            self.q_out,
            self.h,
            self.m_g,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// The state derivatives at the current state and inputs (Model Exchange's `der(...)`
/// variables; in CS they are those at the end of the last step).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Derivatives {
    pub x: f64,
    pub omega: f64,
    pub p_a1: f64,
    pub p_b1: f64,
    pub p_a2: f64,
    pub p_b2: f64,
    pub u_a: f64,
    pub u_b: f64,
    pub u_s: f64,
}

impl Derivatives {
    fn from_state(dy: &State) -> Self {
        Derivatives {
            x: dy[rhs::X],
            omega: dy[rhs::OMEGA],
            p_a1: dy[rhs::PA1],
            p_b1: dy[rhs::PB1],
            p_a2: dy[rhs::PA2],
            p_b2: dy[rhs::PB2],
            u_a: dy[rhs::UA],
            u_b: dy[rhs::UB],
            u_s: dy[rhs::US],
        }
    }
}

/// The raw inputs as set by the master (sanitised when used).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RawInputs {
    pub u: f64,
    pub p_s: f64,
    pub f_ext: f64,
    pub m_ext: f64,
}

impl Default for RawInputs {
    fn default() -> Self {
        RawInputs {
            u: 0.0,
            p_s: 200e5,
            f_ext: 0.0,
            m_ext: 0.0,
        }
    }
}

impl RawInputs {
    /// Saturate the spool command to [-1, 1] (NaN -> 0; the FMI layer refuses NaN anyway).
    pub fn sanitised(&self) -> Inputs {
        let u = if self.u.is_nan() {
            0.0
        } else {
            self.u.clamp(-1.0, 1.0)
        };
        Inputs {
            u,
            p_s: self.p_s,
            f_ext: self.f_ext,
            m_ext: self.m_ext,
        }
    }
}

/// The plant model: parameters, inputs, the 9 states and the outputs. The whole struct is the
/// FMU state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct KnuckleCylinder {
    /// Parameters (spec §2).
    pub p: Params,
    /// Calculated parameters.
    pub d: Derived,
    /// Inputs.
    pub inp: RawInputs,
    /// Precomputed RHS constants (set by `initialize`).
    c: Consts,
    /// States.
    y: State,
    /// Outputs at the current time.
    pub out: Outputs,
    /// State derivatives at the current time.
    pub der: Derivatives,
    /// Warm start of the compensator solve (part of the state only for exact reproducibility).
    pc_hint: rhs::PcHint,
    t: f64,
    initialized: bool,
}

impl Default for KnuckleCylinder {
    fn default() -> Self {
        let p = Params::default();
        let mut m = KnuckleCylinder {
            p,
            d: p.derived(),
            inp: RawInputs::default(),
            c: Consts::new(&p),
            y: [0.0; rhs::NY],
            out: Outputs::default(),
            der: Derivatives::default(),
            pc_hint: rhs::PcHint::NONE,
            t: 0.0,
            initialized: false,
        };
        // Outputs of the default instance are those of the default equilibrium.
        m.y = equilibrium(&m.c, &m.p, &m.inp.sanitised());
        m.update_outputs_and_derivatives();
        m
    }
}

/// Exact static equilibrium at x0 (§4.10) for the given inputs (F_ext, M_ext included): x = x0
/// (beta0 = inverse kinematics, an output), omega = 0, line pressures 0 (or p_min), valves closed, and the chamber
/// pressures such that M_g + h F_cyl + M_ext = 0 with the non-holding chamber at p_hold0
/// (rod side for x0 above the gravity flip, piston side below it).
pub fn equilibrium(c: &Consts, p: &Params, inp: &Inputs) -> State {
    let p0 = p.p_hold0;
    let pl = p.p_min.max(0.0);
    let mut y: State = [p.x0, 0.0, pl, pl, p0, p0, 0.0, 0.0, 0.0];
    let e = c.eval(&y, inp);
    // Required net pressure force p_A2 A - p_B2 A_a (friction is zero at rest).
    let f_req = -(e.m_g + inp.m_ext) / e.h - inp.f_ext - e.f_es;
    if f_req >= p0 * (c.a - c.a_a) {
        y[rhs::PA2] = (f_req + p0 * c.a_a) / c.a;
    } else {
        y[rhs::PB2] = (p0 * c.a - f_req) / c.a_a;
    }
    y
}

impl KnuckleCylinder {
    /// The current state vector.
    pub fn state(&self) -> &State {
        &self.y
    }

    /// Overwrite the state (tests); outputs are recomputed. Requires `initialize` first.
    pub fn set_state(&mut self, y: State) {
        self.y = y;
        self.update_outputs_and_derivatives();
    }

    /// The precomputed RHS constants (valid after `initialize`).
    pub fn consts(&self) -> &Consts {
        &self.c
    }

    /// Full diagnostic evaluation of the equations at the current state and inputs: all flows,
    /// pressure drops, forces and the derivative.
    pub fn diagnostics(&self) -> Eval {
        self.c.eval(&self.y, &self.inp.sanitised())
    }

    /// Simulation time of the current state.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Outputs and state derivatives at the current state and inputs.
    fn update_outputs_and_derivatives(&mut self) {
        let e = self.c.eval(&self.y, &self.inp.sanitised());
        self.set_outputs(&e);
        self.der = Derivatives::from_state(&e.dy);
    }

    /// Outputs at the current state and inputs; `der` is left as it is (the FMI layer asks for
    /// the derivatives through [`Model::evaluate`] when a co-simulation importer reads one), so
    /// that the compiler may drop the derivative part of the evaluation after each step.
    fn update_outputs(&mut self) {
        let e = self.c.eval(&self.y, &self.inp.sanitised());
        self.set_outputs(&e);
    }

    #[inline(always)]
    fn set_outputs(&mut self, e: &Eval) {
        let [x, v, beta, omega, p_a2, p_b2, p_a1, p_b1, p_p, p_load, f_cyl, u_s, u_a, u_b, u_pc, q_in, q_out, h, m_g] =
            e.outputs(&self.c, &self.y);
        self.out = Outputs {
            x,
            v,
            beta,
            omega,
            p_a2,
            p_b2,
            p_a1,
            p_b1,
            p_p,
            p_load,
            f_cyl,
            u_s,
            u_a,
            u_b,
            u_pc,
            q_in,
            q_out,
            h,
            m_g,
        };
    }

    /// Advance by `h` without the FMI bookkeeping (n equal integrator substeps, inputs held).
    /// On a non-finite state the previous state is kept and an error returned.
    pub fn advance(&mut self, h: f64) -> Result<(), ModelError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(ModelError::Error(format!(
                "communication step must be > 0 and finite (got {} s)",
                fmi::num(h)
            )));
        }
        let substeps = substeps(h, self.p.h_int);
        if substeps > MAX_SUBSTEPS {
            return Err(ModelError::Discard(format!(
                "communication step {} s would take {} substeps of h_int = {} s (at most {} per \
                 call); use communication steps of at most {} s",
                fmi::num(h),
                fmi::num(substeps),
                fmi::num(self.p.h_int),
                fmi::num(MAX_SUBSTEPS),
                fmi::num(MAX_SUBSTEPS * self.p.h_int)
            )));
        }
        let n = substeps as usize;
        let hs = h / n as f64;
        let inp = self.inp.sanitised();
        let mut y = self.y;
        let mut hint = self.pc_hint;
        let tab = if self.p.integrator == params::INTEGRATOR_RK4 {
            integrator::Tableau::RK4
        } else {
            integrator::Tableau::RKX3
        };
        for _ in 0..n {
            self.c.rk_step(&tab, &mut y, hs, &inp, &mut hint);
        }
        let previous = (self.y, self.pc_hint, self.out);
        if y.iter().all(|v| v.is_finite()) {
            self.y = y;
            self.pc_hint = hint;
            self.update_outputs();
            if self.out.all_finite() {
                self.t += h;
                return Ok(());
            }
        }
        (self.y, self.pc_hint, self.out) = previous;
        Err(ModelError::Error(format!(
            "numerical blow-up between t = {} s and t = {} s (non-finite state or outputs); state kept at the step start. Reduce h_int or check the parameters",
            fmi::num(self.t),
            fmi::num(self.t + h)
        )))
    }
}

impl Model for KnuckleCylinder {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "KnuckleCylinder",
            model_identifier: "KnuckleCylinder",
            description: "HMF 2020K4 knuckle-boom cylinder with pressure-compensated proportional valve and double counterbalance valve (plant of Jensen, Ebbesen, Hansen, Appl. Sci. 2020)",
            author: "knuckle-fmu developers",
            version: "0.1.0",
            default_experiment: (0.0, 1000.0, 1e-6, 1e-3),
        }
    }

    fn units() -> Units {
        variables::units()
    }

    fn variables() -> Vec<Var<Self>> {
        variables::variables()
    }

    fn calculate(&mut self) {
        self.d = self.p.derived();
    }

    fn initialize(&mut self, t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.p.validate().map_err(ModelError::Error)?;
        self.d = self.p.derived();
        self.c = Consts::new(&self.p);
        let inp = self.inp.sanitised();
        let y = equilibrium(&self.c, &self.p, &inp);
        if !y.iter().all(|v| v.is_finite()) {
            return Err(ModelError::Error(
                "initial equilibrium is not finite (check the geometry parameters r_b, r_r, L_min, x0)"
                    .to_string(),
            ));
        }
        self.y = y;
        self.pc_hint = rhs::PcHint::NONE;
        self.t = t0;
        self.initialized = true;
        self.update_outputs_and_derivatives();
        Ok(())
    }

    fn validate_restored(&mut self, initialized: bool) -> Result<(), String> {
        // The layer checked the declared variables (parameters, inputs, outputs); the derived
        // constants are rebuilt from the parameters and the states checked here, so that a
        // forged buffer cannot produce a state `initialize` could not.
        self.d = self.p.derived();
        self.c = Consts::new(&self.p);
        if !initialized {
            return Ok(());
        }
        self.p.validate()?;
        if !self.initialized {
            return Err("the model was not initialized".to_string());
        }
        if !(self.y.iter().all(|v| v.is_finite())
            && self.t.is_finite()
            && self.pc_hint.s.is_finite()
            && self.pc_hint.g.is_finite())
        {
            return Err("non-finite state".to_string());
        }
        Ok(())
    }

    fn get_continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.y);
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.y.copy_from_slice(x);
    }

    fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    fn evaluate(&mut self) {
        self.update_outputs_and_derivatives();
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    fn jacobian(&self, jac: &mut [f64]) {
        let i = &self.inp;
        let raw = Inputs {
            u: i.u,
            p_s: i.p_s,
            f_ext: i.f_ext,
            m_ext: i.m_ext,
        };
        jacobian::jacobian(&self.c, &self.y, &raw, jac);
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !self.initialized {
            return Err(ModelError::Error(
                "do_step called before initialize".to_string(),
            ));
        }
        self.advance(h)
    }
}
