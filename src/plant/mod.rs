//! Knuckle-cylinder plant (`shared/design/plant-model.md`): HMF 2020K4 knuckle boom driven by a
//! differential cylinder through a pressure-compensated closed-centre proportional valve and a
//! double counterbalance valve.
//!
//! * States (9): y = [x, omega, p_A1, p_B1, p_A2, p_B2, u_a, u_b, u_s]: the spec's §3 states
//!   with the stroke x in place of the angle beta (same ODE, algebraic kinematics, see
//!   [`rhs::X`]); beta is an output.
//! * Equations: [`rhs::Consts::eval`] (spec §4, evaluated in the order of §4.9); the pressure
//!   compensator is solved algebraically ([`compensator::compensator`]).
//! * Integrator: a fixed-step 4-stage explicit Runge-Kutta method, by default the order-3
//!   extended-stability method [`integrator::Tableau::RKX3`] at `h_int` = 1/3 ms (parameter
//!   `integrator` = 2 selects classic RK4, to be used at `h_int` <= 0.25 ms). A communication
//!   step h is split into n = ceil(h/h_int - 1e-9) equal substeps with the inputs held constant
//!   (ZOH). After every substep the pressures are
//!   clamped to >= p_min and the CBV openings to [0, 1].
//! * Initial state: exact static equilibrium at x0 (§4.10), see [`equilibrium`].

pub mod compensator;
pub mod integrator;
pub mod kinematics;
pub mod params;
pub mod rhs;

use fmi::{Log, Model, ModelError, ModelInfo, Units, Var};
use params::{Derived, Params};
use rhs::{Consts, Eval, Inputs, State};
use serde::{Deserialize, Serialize};

/// Largest communication step accepted by `do_step` [s] (larger steps: fmi2Discard by the layer).
pub const MAX_COMMUNICATION_STEP: f64 = 1.0;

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
            pc_hint: rhs::PcHint::NONE,
            t: 0.0,
            initialized: false,
        };
        // Outputs of the default instance are those of the default equilibrium.
        m.y = equilibrium(&m.c, &m.p, &m.inp.sanitised());
        m.update_outputs();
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
        self.update_outputs();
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

    fn update_outputs(&mut self) {
        let e = self.c.eval(&self.y, &self.inp.sanitised());
        let y = &self.y;
        self.out = Outputs {
            x: e.x,
            v: e.v,
            beta: self.c.geo.beta_of_x(e.x),
            omega: y[rhs::OMEGA],
            p_a2: y[rhs::PA2],
            p_b2: y[rhs::PB2],
            p_a1: y[rhs::PA1],
            p_b1: y[rhs::PB1],
            p_p: e.p_p,
            p_load: e.p_load,
            f_cyl: e.f_cyl,
            u_s: y[rhs::US],
            u_a: y[rhs::UA],
            u_b: y[rhs::UB],
            u_pc: e.u_pc,
            q_in: e.q_pa + e.q_pb,
            q_out: e.q_at + e.q_bt,
            h: e.h,
            m_g: e.m_g,
        };
    }

    /// Advance by `h` without the FMI bookkeeping (n equal integrator substeps, inputs held).
    /// On a non-finite state the previous state is kept and an error returned.
    pub fn advance(&mut self, h: f64) -> Result<(), ModelError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(ModelError::Error(format!(
                "communication step must be > 0 and finite (got {h})"
            )));
        }
        let n = (h / self.p.h_int - 1e-9).ceil().max(1.0) as usize;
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
        if y.iter().all(|v| v.is_finite()) {
            self.y = y;
            self.pc_hint = hint;
            self.t += h;
            self.update_outputs();
            Ok(())
        } else {
            Err(ModelError::Error(format!(
                "numerical blow-up between t = {} s and t = {} s (non-finite state); state kept at the step start. Reduce h_int or check the parameters",
                self.t,
                self.t + h
            )))
        }
    }
}

macro_rules! param {
    ($name:literal, $f:ident, $unit:literal, $desc:literal) => {
        Var::real(
            $name,
            $desc,
            |m: &KnuckleCylinder| m.p.$f,
            |m: &mut KnuckleCylinder, v| m.p.$f = v,
        )
        .parameter()
        .unit($unit)
    };
}

macro_rules! calc {
    ($name:literal, $f:ident, $unit:literal, $desc:literal) => {
        Var::real(
            $name,
            $desc,
            |m: &KnuckleCylinder| m.d.$f,
            |_: &mut KnuckleCylinder, _| {},
        )
        .calculated_parameter()
        .unit($unit)
    };
}

macro_rules! input {
    ($name:literal, $f:ident, $unit:literal, $desc:literal) => {
        Var::real(
            $name,
            $desc,
            |m: &KnuckleCylinder| m.inp.$f,
            |m: &mut KnuckleCylinder, v| m.inp.$f = v,
        )
        .input()
        .unit($unit)
    };
}

macro_rules! output {
    ($name:literal, $f:ident, $unit:literal, $desc:literal) => {
        Var::real(
            $name,
            $desc,
            |m: &KnuckleCylinder| m.out.$f,
            |_: &mut KnuckleCylinder, _| {},
        )
        .output()
        .unit($unit)
    };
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
            max_communication_step: MAX_COMMUNICATION_STEP,
        }
    }

    fn units() -> Units {
        knuckle_units()
    }

    fn variables() -> Vec<Var<Self>> {
        plant_variables()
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
        self.update_outputs();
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

    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !self.initialized {
            return Err(ModelError::Error(
                "do_step called before initialize".to_string(),
            ));
        }
        self.advance(h)
    }
}

fn knuckle_units() -> Units {
    crate::units::select(&[
        "1",
        "m",
        "m/s",
        "m/s2",
        "m2",
        "m3",
        "m3/s",
        "s",
        "kg",
        "kg.m2",
        "N",
        "N.m",
        "N.s/m",
        "N/m",
        "N.m.s/rad",
        "Pa",
        "rad",
        "rad/s",
        "m3/(s.Pa0.5)",
        "m3/(s.Pa)",
    ])
}

fn plant_variables() -> Vec<Var<KnuckleCylinder>> {
    vec![
        // ---- inputs
        input!("u", u, "1", "Spool command (after the controller's deadband compensation), saturated to [-1, 1] inside"),
        input!("p_s", p_s, "Pa", "Supply pressure (gauge)").display_unit("bar"),
        input!("F_ext", f_ext, "N", "External force on the rod, positive in extension direction").display_unit("kN"),
        input!("M_ext", m_ext, "N.m", "External moment at the knuckle joint, positive counter-clockwise (increasing beta)").display_unit("kN.m"),
        // ---- outputs
        output!("x", x, "m", "Cylinder stroke (0 = fully retracted)").display_unit("mm"),
        output!("v", v, "m/s", "Cylinder velocity, positive = extension").display_unit("mm/s"),
        output!("beta", beta, "rad", "Absolute knuckle-boom angle from +X, counter-clockwise").display_unit("deg"),
        output!("omega", omega, "rad/s", "Knuckle-boom angular rate").display_unit("deg/s"),
        output!("p_A", p_a2, "Pa", "Piston-side chamber pressure p_A2").display_unit("bar"),
        output!("p_B", p_b2, "Pa", "Rod-side chamber pressure p_B2").display_unit("bar"),
        output!("p_A1", p_a1, "Pa", "Line pressure A1 (valve port A, upstream of CBV a)").display_unit("bar"),
        output!("p_B1", p_b1, "Pa", "Line pressure B1 (valve port B, upstream of CBV b)").display_unit("bar"),
        output!("p_P", p_p, "Pa", "Pressure between compensator and metering orifice").display_unit("bar"),
        output!("p_load", p_load, "Pa", "Load-sensing pressure (p_A1 if u_s >= 0 else p_B1)").display_unit("bar"),
        output!("F_cyl", f_cyl, "N", "Net cylinder force on the rod pin (pressures, friction, end stops, F_ext)").display_unit("kN"),
        output!("u_s", u_s, "1", "Spool position (first-order lag of u)"),
        output!("u_cbv_a", u_a, "1", "Opening of counterbalance valve a (piston side)"),
        output!("u_cbv_b", u_b, "1", "Opening of counterbalance valve b (rod side)"),
        output!("u_pc", u_pc, "1", "Pressure compensator opening"),
        output!("Q_in", q_in, "m3/s", "Meter-in flow through the compensator (P->A or P->B)").display_unit("L/min"),
        output!("Q_out", q_out, "m3/s", "Meter-out flow to tank (B->T or A->T)").display_unit("L/min"),
        output!("h_arm", h, "m", "Moment arm h = dL/dbeta of the cylinder about the knuckle joint").display_unit("mm"),
        output!("M_g", m_g, "N.m", "Gravity moment of the knuckle boom about the joint").display_unit("kN.m"),
        // ---- parameters: mechanics and geometry (§2.1)
        param!("m_k", m_k, "kg", "Knuckle-boom mass (paper Table 2)"),
        param!("I_cm", i_cm, "kg.m2", "Knuckle-boom inertia about its centre of mass (paper Table 2)"),
        param!("r_c", r_c, "m", "Distance joint K to centre of mass along the boom axis").display_unit("mm"),
        param!("delta_c", delta_c, "rad", "Angle of the centre of mass off the boom axis").display_unit("deg"),
        param!("g", g, "m/s2", "Gravitational acceleration"),
        param!("theta1", theta1, "rad", "Main-boom inclination (held fixed)").display_unit("deg"),
        param!("r_b", r_b, "m", "Distance joint K to cylinder base pin B").display_unit("mm"),
        param!("alpha_B", alpha_b, "rad", "Angle of base pin B in the main-boom frame").display_unit("deg"),
        param!("r_r", r_r, "m", "Distance joint K to rod pin R").display_unit("mm"),
        param!("gamma_R", gamma_r, "rad", "Angle of rod pin R relative to the knuckle-boom axis").display_unit("deg"),
        param!("L_min", l_min, "m", "Pin-to-pin length of the fully retracted cylinder").display_unit("mm"),
        param!("stroke", stroke, "m", "Cylinder stroke s").display_unit("mm"),
        param!("c_j", c_j, "N.m.s/rad", "Joint viscous damping"),
        // ---- cylinder (§2.2)
        param!("D_p", d_p, "m", "Piston diameter (paper Table 1)").display_unit("mm"),
        param!("D_r", d_r, "m", "Rod diameter (paper Table 1)").display_unit("mm"),
        param!("V_A0", v_a0, "m3", "Dead volume of chamber A (CBV block to piston)").display_unit("L"),
        param!("V_B0", v_b0, "m3", "Dead volume of chamber B (CBV block to piston)").display_unit("L"),
        param!("F_c", f_c, "N", "Coulomb seal friction (tanh-regularised)").display_unit("kN"),
        param!("v_s", v_s, "m/s", "Friction tanh regularisation velocity").display_unit("mm/s"),
        param!("b_v", b_v, "N.s/m", "Viscous cylinder friction"),
        param!("k_es", k_es, "N/m", "End-stop penalty stiffness").display_unit("kN/mm"),
        param!("c_es", c_es, "N.s/m", "End-stop penalty damping"),
        param!("G_int", g_int, "m3/(s.Pa)", "Internal (cross-piston) leakage conductance"),
        // ---- fluid and volumes (§2.3)
        param!("beta_c", beta_c, "Pa", "Bulk modulus used for the cylinder chambers").display_unit("bar"),
        param!("beta_h", beta_h, "Pa", "Effective bulk modulus of the lines (oil + hose)").display_unit("bar"),
        param!("V_A1", v_a1, "m3", "Volume of line A1 (valve to CBV block)").display_unit("L"),
        param!("V_B1", v_b1, "m3", "Volume of line B1 (valve to CBV block)").display_unit("L"),
        param!("p_lam", p_lam, "Pa", "Laminar-transition pressure of the orifice regularisation").display_unit("bar"),
        param!("p_min", p_min, "Pa", "Lowest allowed pressure (cavitation guard)").display_unit("bar"),
        // ---- supply, compensator, directional valve (§2.4)
        param!("Q_max", q_max, "m3/s", "Nominal valve flow at full spool and p_set metering drop (paper Table 1)").display_unit("L/min"),
        param!("p_set", p_set, "Pa", "Compensator spring setting (metering pressure drop)").display_unit("bar"),
        param!("dp_pc", dp_pc, "Pa", "Compensator regulation range, closed to open").display_unit("bar"),
        param!("k_pc", k_pc, "m3/(s.Pa0.5)", "Flow coefficient of the fully open compensator"),
        param!("k_BT", k_bt, "m3/(s.Pa0.5)", "Meter-out flow coefficient B->T at full spool"),
        param!("k_AT", k_at, "m3/(s.Pa0.5)", "Meter-out flow coefficient A->T at full spool"),
        param!("tau_s", tau_s, "s", "Spool time constant (first-order lag)").display_unit("ms"),
        param!("G_bl", g_bl, "m3/(s.Pa)", "Laminar bleed conductance A1->T and B1->T"),
        param!("K_out", k_out, "1", "Plant flow-gain factor on k_PA (out-stroke), uncertainty knob (§7)"),
        param!("K_in", k_in, "1", "Plant flow-gain factor on k_PB (in-stroke), uncertainty knob (§7)"),
        param!("u_db_pos_pl", u_db_pos_pl, "1", "Plant spool deadband, positive side u+_pl in [0, 1)"),
        param!("u_db_neg_pl", u_db_neg_pl, "1", "Plant spool deadband, negative side u-_pl in (-1, 0]"),
        // ---- counterbalance valves (§2.5)
        param!("psi", psi, "1", "CBV pilot area ratio"),
        param!("p_cr_a", p_cr_a, "Pa", "Crack pressure of CBV a (piston side)").display_unit("bar"),
        param!("p_cr_b", p_cr_b, "Pa", "Crack pressure of CBV b (rod side)").display_unit("bar"),
        param!("dp_cb", dp_cb, "Pa", "CBV pressure from cracked to fully open").display_unit("bar"),
        param!("tau_cb", tau_cb, "s", "CBV opening time constant").display_unit("ms"),
        param!("k_cb", k_cb, "m3/(s.Pa0.5)", "Flow coefficient of the fully open CBV relief path"),
        param!("k_ch", k_ch, "m3/(s.Pa0.5)", "Flow coefficient of the fully open CBV check path"),
        param!("p_ch", p_ch, "Pa", "Check-valve cracking pressure").display_unit("bar"),
        param!("dp_ch", dp_ch, "Pa", "Check-valve opening range").display_unit("bar"),
        // ---- initial state and numerics
        param!("x0", x0, "m", "Initial stroke (static equilibrium)").display_unit("mm"),
        param!("p_hold0", p_hold0, "Pa", "Initial pressure of the non-holding chamber").display_unit("bar"),
        param!("h_int", h_int, "s", "Internal integration step (communication steps are split into equal substeps <= h_int). Stability limit on this plant: ~5.6e-4 s with integrator 1, ~2.9e-4 s with integrator 2 (RK4)").display_unit("ms"),
        Var::integer(
            "integrator",
            "Integrator: 1 = order-3 4-stage Runge-Kutta with extended real stability (default, h_int 1/3 ms), 2 = classic RK4 (use h_int <= 0.25 ms)",
            |m: &KnuckleCylinder| m.p.integrator,
            |m: &mut KnuckleCylinder, v| m.p.integrator = v,
        )
        .parameter(),
        // ---- calculated parameters
        calc!("A", a, "m2", "Piston area pi D_p^2/4"),
        calc!("A_a", a_a, "m2", "Annulus area pi (D_p^2 - D_r^2)/4"),
        calc!("phi", phi, "1", "Area ratio A_a/A"),
        calc!("I_K", i_k, "kg.m2", "Inertia about the knuckle joint I_cm + m_k r_c^2"),
        calc!("k_PA", k_pa, "m3/(s.Pa0.5)", "Meter-in flow coefficient k_PA = k_PB = Q_max/sqrt(p_set)"),
        calc!("beta0", beta0, "rad", "Initial knuckle angle from the inverse kinematics at x0").display_unit("deg"),
    ]
}
