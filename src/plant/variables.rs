//! The plant's units and its variables, one declaration each (`fmi::variables!`): value
//! references, get/set, start values and the model description all come from these lines.

use super::KnuckleCylinder;
use fmi::{Units, Var};

pub(super) fn units() -> Units {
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
        "rad/s2",
        "Pa/s",
        "1/s",
        "m3/(s.Pa0.5)",
        "m3/(s.Pa)",
    ])
}

/// The plant's variables, one line each. Parameter ranges: where the model is defined (a
/// positive quantity gets a small positive minimum), bounded where a larger value is not a
/// plausible loader crane; relations between parameters are checked in [`Params::validate`].
#[rustfmt::skip]
pub(super) fn variables() -> Vec<Var<KnuckleCylinder>> {
    const PI: f64 = std::f64::consts::PI;
    fmi::variables![KnuckleCylinder;
        // ---- inputs
        real u: input, "1", "Spool command (after the controller's deadband compensation), saturated to [-1, 1] inside" => inp.u;
        real p_s: input, "Pa" / "bar", "Supply pressure (gauge)" => inp.p_s;
        real F_ext: input, "N" / "kN", nominal 1e4, "External force on the rod, positive in extension direction" => inp.f_ext;
        real M_ext: input, "N.m" / "kN.m", nominal 1e4, "External moment at the knuckle joint, positive counter-clockwise (increasing beta)" => inp.m_ext;
        // ---- outputs
        real x: output, "m" / "mm", nominal 0.1, depends(x), "Cylinder stroke (0 = fully retracted)" => out.x;
        real v: output, "m/s" / "mm/s", depends(x, omega), "Cylinder velocity, positive = extension" => out.v;
        real beta: output, "rad" / "deg", depends(x), "Absolute knuckle-boom angle from +X, counter-clockwise" => out.beta;
        real omega: output, "rad/s" / "deg/s", nominal 0.1, depends(omega), "Knuckle-boom angular rate" => out.omega;
        real p_A: output, "Pa" / "bar", nominal 1e7, depends(p_A), "Piston-side chamber pressure p_A2" => out.p_a2;
        real p_B: output, "Pa" / "bar", nominal 1e7, depends(p_B), "Rod-side chamber pressure p_B2" => out.p_b2;
        real p_A1: output, "Pa" / "bar", nominal 1e7, depends(p_A1), "Line pressure A1 (valve port A, upstream of CBV a)" => out.p_a1;
        real p_B1: output, "Pa" / "bar", nominal 1e7, depends(p_B1), "Line pressure B1 (valve port B, upstream of CBV b)" => out.p_b1;
        real p_P: output, "Pa" / "bar", depends(p_s, p_A1, p_B1, u_s), "Pressure between compensator and metering orifice" => out.p_p;
        real p_load: output, "Pa" / "bar", depends(p_A1, p_B1, u_s), "Load-sensing pressure (p_A1 if u_s >= 0 else p_B1)" => out.p_load;
        real F_cyl: output, "N" / "kN", depends(F_ext, x, omega, p_A, p_B), "Net cylinder force on the rod pin (pressures, friction, end stops, F_ext)" => out.f_cyl;
        real u_s: output, "1", nominal 1.0, depends(u_s), "Spool position (first-order lag of u)" => out.u_s;
        real u_cbv_a: output, "1", nominal 1.0, depends(u_cbv_a), "Opening of counterbalance valve a (piston side)" => out.u_a;
        real u_cbv_b: output, "1", nominal 1.0, depends(u_cbv_b), "Opening of counterbalance valve b (rod side)" => out.u_b;
        real u_pc: output, "1", depends(p_s, p_A1, p_B1, u_s), "Pressure compensator opening" => out.u_pc;
        real Q_in: output, "m3/s" / "L/min", depends(p_s, p_A1, p_B1, u_s), "Meter-in flow through the compensator (P->A or P->B)" => out.q_in;
        real Q_out: output, "m3/s" / "L/min", depends(p_A1, p_B1, u_s), "Meter-out flow to tank (B->T or A->T)" => out.q_out;
        real h_arm: output, "m" / "mm", depends(x), "Moment arm h = dL/dbeta of the cylinder about the knuckle joint" => out.h;
        real M_g: output, "N.m" / "kN.m", depends(x), "Gravity moment of the knuckle boom about the joint" => out.m_g;
        // ---- parameters: mechanics and geometry (§2.1)
        real m_k: parameter, "kg", min 1.0, max 1e5, "Knuckle-boom mass (paper Table 2)" => p.m_k;
        real I_cm: parameter, "kg.m2", min 0.0, max 1e6, "Knuckle-boom inertia about its centre of mass (paper Table 2)" => p.i_cm;
        real r_c: parameter, "m" / "mm", min 0.0, max 20.0, "Distance joint K to centre of mass along the boom axis" => p.r_c;
        real delta_c: parameter, "rad" / "deg", min -PI, max PI, "Angle of the centre of mass off the boom axis" => p.delta_c;
        real g: parameter, "m/s2", min 0.0, max 20.0, "Gravitational acceleration" => p.g;
        real theta1: parameter, "rad" / "deg", min -PI, max PI, "Main-boom inclination (held fixed)" => p.theta1;
        real r_b: parameter, "m" / "mm", min 0.01, max 20.0, "Distance joint K to cylinder base pin B" => p.r_b;
        real alpha_B: parameter, "rad" / "deg", min -2.0 * PI, max 2.0 * PI, "Angle of base pin B in the main-boom frame" => p.alpha_b;
        real r_r: parameter, "m" / "mm", min 0.01, max 20.0, "Distance joint K to rod pin R" => p.r_r;
        real gamma_R: parameter, "rad" / "deg", min -2.0 * PI, max 2.0 * PI, "Angle of rod pin R relative to the knuckle-boom axis" => p.gamma_r;
        real L_min: parameter, "m" / "mm", min 0.01, max 50.0, "Pin-to-pin length of the fully retracted cylinder" => p.l_min;
        real stroke: parameter, "m" / "mm", min 0.01, max 10.0, "Cylinder stroke s" => p.stroke;
        real c_j: parameter, "N.m.s/rad", min 0.0, max 1e9, "Joint viscous damping" => p.c_j;
        // ---- cylinder (§2.2)
        real D_p: parameter, "m" / "mm", min 1e-3, max 2.0, "Piston diameter (paper Table 1)" => p.d_p;
        real D_r: parameter, "m" / "mm", min 1e-3, max 2.0, "Rod diameter (paper Table 1)" => p.d_r;
        real V_A0: parameter, "m3" / "L", min 1e-7, max 1.0, "Dead volume of chamber A (CBV block to piston)" => p.v_a0;
        real V_B0: parameter, "m3" / "L", min 1e-7, max 1.0, "Dead volume of chamber B (CBV block to piston)" => p.v_b0;
        real F_c: parameter, "N" / "kN", min 0.0, max 1e7, "Coulomb seal friction (tanh-regularised)" => p.f_c;
        real v_s: parameter, "m/s" / "mm/s", min 1e-6, max 1.0, "Friction tanh regularisation velocity" => p.v_s;
        real b_v: parameter, "N.s/m", min 0.0, max 1e9, "Viscous cylinder friction" => p.b_v;
        real k_es: parameter, "N/m" / "kN/mm", min 0.0, max 1e12, "End-stop penalty stiffness" => p.k_es;
        real c_es: parameter, "N.s/m", min 0.0, max 1e10, "End-stop penalty damping" => p.c_es;
        real G_int: parameter, "m3/(s.Pa)", min 0.0, max 1e-6, "Internal (cross-piston) leakage conductance" => p.g_int;
        // ---- fluid and volumes (§2.3)
        real beta_c: parameter, "Pa" / "bar", min 1e6, max 1e10, "Bulk modulus used for the cylinder chambers" => p.beta_c;
        real beta_h: parameter, "Pa" / "bar", min 1e6, max 1e10, "Effective bulk modulus of the lines (oil + hose)" => p.beta_h;
        real V_A1: parameter, "m3" / "L", min 1e-7, max 1.0, "Volume of line A1 (valve to CBV block)" => p.v_a1;
        real V_B1: parameter, "m3" / "L", min 1e-7, max 1.0, "Volume of line B1 (valve to CBV block)" => p.v_b1;
        real p_lam: parameter, "Pa" / "bar", min 1.0, max 1e7, "Laminar-transition pressure of the orifice regularisation" => p.p_lam;
        real p_min: parameter, "Pa" / "bar", min -1e5, max 0.0, "Lowest allowed pressure (cavitation guard), gauge; at most the tank pressure 0: a floor above it would hold a draining line while oil still left it for the tank" => p.p_min;
        // ---- supply, compensator, directional valve (§2.4)
        real Q_max: parameter, "m3/s" / "L/min", min 1e-6, max 1.0, "Nominal valve flow at full spool and p_set metering drop (paper Table 1)" => p.q_max;
        real p_set: parameter, "Pa" / "bar", min 1e3, max 1e8, "Compensator spring setting (metering pressure drop)" => p.p_set;
        real dp_pc: parameter, "Pa" / "bar", min 1e2, max 1e8, "Compensator regulation range, closed to open" => p.dp_pc;
        real k_pc: parameter, "m3/(s.Pa0.5)", min 1e-10, max 1e-2, "Flow coefficient of the fully open compensator" => p.k_pc;
        real k_BT: parameter, "m3/(s.Pa0.5)", min 0.0, max 1e-2, "Meter-out flow coefficient B->T at full spool" => p.k_bt;
        real k_AT: parameter, "m3/(s.Pa0.5)", min 0.0, max 1e-2, "Meter-out flow coefficient A->T at full spool" => p.k_at;
        real tau_s: parameter, "s" / "ms", min 1e-4, max 10.0, "Spool time constant (first-order lag)" => p.tau_s;
        real G_bl: parameter, "m3/(s.Pa)", min 0.0, max 1e-6, "Laminar bleed conductance A1->T and B1->T" => p.g_bl;
        real K_out: parameter, "1", min 0.0, max 10.0, "Plant flow-gain factor on k_PA (out-stroke), uncertainty knob (§7)" => p.k_out;
        real K_in: parameter, "1", min 0.0, max 10.0, "Plant flow-gain factor on k_PB (in-stroke), uncertainty knob (§7)" => p.k_in;
        real u_db_pos_pl: parameter, "1", min 0.0, max 0.99, "Plant spool deadband, positive side u+_pl in [0, 1)" => p.u_db_pos_pl;
        real u_db_neg_pl: parameter, "1", min -0.99, max 0.0, "Plant spool deadband, negative side u-_pl in (-1, 0]" => p.u_db_neg_pl;
        // ---- counterbalance valves (§2.5)
        real psi: parameter, "1", min 0.0, max 100.0, "CBV pilot area ratio" => p.psi;
        real p_cr_a: parameter, "Pa" / "bar", min 0.0, max 1e8, "Crack pressure of CBV a (piston side)" => p.p_cr_a;
        real p_cr_b: parameter, "Pa" / "bar", min 0.0, max 1e8, "Crack pressure of CBV b (rod side)" => p.p_cr_b;
        real dp_cb: parameter, "Pa" / "bar", min 1e3, max 1e8, "CBV pressure from cracked to fully open" => p.dp_cb;
        real tau_cb: parameter, "s" / "ms", min 1e-4, max 10.0, "CBV opening time constant" => p.tau_cb;
        real k_cb: parameter, "m3/(s.Pa0.5)", min 0.0, max 1e-2, "Flow coefficient of the fully open CBV relief path" => p.k_cb;
        real k_ch: parameter, "m3/(s.Pa0.5)", min 0.0, max 1e-2, "Flow coefficient of the fully open CBV check path" => p.k_ch;
        real p_ch: parameter, "Pa" / "bar", min 0.0, max 1e7, "Check-valve cracking pressure" => p.p_ch;
        real dp_ch: parameter, "Pa" / "bar", min 1e2, max 1e7, "Check-valve opening range" => p.dp_ch;
        // ---- initial state and numerics
        real x0: parameter, "m" / "mm", min 0.0, max 10.0, "Initial stroke (static equilibrium)" => p.x0;
        real p_hold0: parameter, "Pa" / "bar", min 0.0, max 1e8, "Initial pressure of the non-holding chamber" => p.p_hold0;
        real h_int: parameter, "s" / "ms", min 1e-6, max 1e-3, "Internal integration step (communication steps are split into equal substeps <= h_int). Stability limit on this plant: ~5.6e-4 s with integrator 1, ~2.9e-4 s with integrator 2 (RK4)" => p.h_int;
        integer integrator: parameter, min 1, max 2, "Integrator: 1 = order-3 4-stage Runge-Kutta with extended real stability (default, h_int 1/3 ms), 2 = classic RK4 (use h_int <= 0.25 ms)" => p.integrator;
        // ---- calculated parameters
        real A: calculated_parameter, "m2", "Piston area pi D_p^2/4" => d.a;
        real A_a: calculated_parameter, "m2", "Annulus area pi (D_p^2 - D_r^2)/4" => d.a_a;
        real phi: calculated_parameter, "1", "Area ratio A_a/A" => d.phi;
        real I_K: calculated_parameter, "kg.m2", "Inertia about the knuckle joint I_cm + m_k r_c^2" => d.i_k;
        real k_PA: calculated_parameter, "m3/(s.Pa0.5)", "Meter-in flow coefficient k_PA = k_PB = Q_max/sqrt(p_set)" => d.k_pa;
        real beta0: calculated_parameter, "rad" / "deg", "Initial knuckle angle from the inverse kinematics at x0" => d.beta0;
        // ---- Model Exchange: the derivatives of the 9 continuous states, in state-vector order
        // (rhs::X, OMEGA, PA1, PB1, PA2, PB2, UA, UB, US), with their exact dependencies
        real der(x): local, "m/s" / "mm/s", depends(x, omega), "Stroke rate dx/dt = h(x) omega" => der.x;
        real der(omega): local, "rad/s2" / "deg/s2", depends(F_ext, M_ext, x, omega, p_A, p_B), "Angular acceleration of the knuckle boom" => der.omega;
        real der(p_A1): local, "Pa/s" / "bar/s", depends(p_s, p_A1, p_A, u_cbv_a, u_s), "Rate of the line pressure A1" => der.p_a1;
        real der(p_B1): local, "Pa/s" / "bar/s", depends(p_s, p_B1, p_B, u_cbv_b, u_s), "Rate of the line pressure B1" => der.p_b1;
        real der(p_A): local, "Pa/s" / "bar/s", depends(x, omega, p_A1, p_A, p_B, u_cbv_a), "Rate of the piston-side chamber pressure" => der.p_a2;
        real der(p_B): local, "Pa/s" / "bar/s", depends(x, omega, p_B1, p_A, p_B, u_cbv_b), "Rate of the rod-side chamber pressure" => der.p_b2;
        real der(u_cbv_a): local, "1/s", depends(p_B1, p_A, u_cbv_a), "Opening rate of counterbalance valve a" => der.u_a;
        real der(u_cbv_b): local, "1/s", depends(p_A1, p_B, u_cbv_b), "Opening rate of counterbalance valve b" => der.u_b;
        real der(u_s): local, "1/s", depends(u, u_s), "Spool rate (u - u_s)/tau_s" => der.u_s;
    ]
}
