//! The plant equations of `plant-model.md` §3-§4 as a fast, allocation-free right-hand side
//! ([`Consts::eval`], evaluated in the order of §4.9).
//!
//! * §3 states y = [x, ω, p_A1, p_B1, p_A2, p_B2, u_a, u_b, u_s] (the stroke x in place of β,
//!   see [`X`]); the inputs held over a step are [`Inputs`].
//! * §4.1 kinematics, algebraic in x ([`super::kinematics`]): L = x + L_min,
//!   cos φ = (r_b² + r_r² − L²) / (2 r_b r_r), sin φ = √(1 − cos² φ), h = r_b r_r sin φ / L, ẋ = h ω.
//! * §4.2 rigid body: M_g = −m_k g r_c cos(β + δ_c), I_K ω̇ = M_g + h F_cyl + M_ext − c_j ω.
//! * §4.3 forces: F_fr = F_c tanh(ẋ/v_s) + b_v ẋ, the end stops F_es, and
//!   F_cyl = p_A2 A − p_B2 A_a − F_fr + F_es + F_ext.
//! * §4.4 spool: τ_s u̇_s = u − u_s, and the plant deadband u_s → u_f.
//! * §4.5 pressure compensator and meter-in flow Q_PA or Q_PB ([`super::compensator`]).
//! * §4.6 directional valve: sq(Δp) = Δp / (Δp² + p_lam²)^(1/4),
//!   Q_BT = k_BT u_f max(sq(p_B1), 0) (u_f > 0), Q_AT = k_AT |u_f| max(sq(p_A1), 0) (u_f < 0),
//!   bleeds Q_blA = G_bl p_A1, Q_blB = G_bl p_B1.
//! * §4.7 counterbalance valves: u_a* = clamp((p_A2 + ψ p_B1 − p_cr,a)/Δp_cb, 0, 1) (b alike),
//!   τ_cb u̇_a = u_a* − u_a, checks u_chA = clamp((p_A1 − p_A2 − p_ch)/Δp_ch, 0, 1),
//!   Q_A12 = (k_ch u_chA + k_cb u_a) sq(p_A1 − p_A2) (B alike).
//! * §4.8 pressures: V_A2 = V_A0 + A x, V_B2 = V_B0 + A_a (s − x), Q_int = G_int (p_A2 − p_B2),
//!   ṗ_A1 = β_h/V_A1 (Q_PA − Q_AT − Q_A12 − Q_blA), ṗ_B1 = β_h/V_B1 (Q_PB − Q_BT − Q_B12 − Q_blB),
//!   ṗ_A2 = β_c/V_A2 (Q_A12 − A ẋ − Q_int), ṗ_B2 = β_c/V_B2 (Q_B12 + A_a ẋ + Q_int), with the
//!   cavitation guard max(p, p_min) in every flow and force and ṗ = 0 for p <= p_min, ṗ < 0.
//!
//! Every constant the RHS needs is precomputed once in [`Consts::new`]. The RHS uses no
//! trigonometry (cos(β + δ_c) from cos φ and sin φ), one `exp` (tanh friction), one division
//! for six reciprocals, the compensator solve (closed form, a warm-started chord step or
//! bracketed Halley steps) and a few square roots.

use super::compensator::compensator;
/// Part of [`Eval`] (the warm start of the compensator solve); defined in [`super::compensator`].
pub use super::compensator::PcHint;
use super::kinematics::Geometry;
use super::params::Params;
use serde::{Deserialize, Serialize};

/// Number of states.
pub const NY: usize = 9;
/// State indices: y = [x, omega, p_A1, p_B1, p_A2, p_B2, u_a, u_b, u_s].
///
/// The spec (§3) lists beta as the first state; the stroke x is used instead. It is the same ODE
/// in another coordinate (x = L(beta) - L_min is a diffeomorphism on phi in (0, pi)), but the
/// kinematics then needs one sqrt instead of a sin_cos per RHS, and x0 is set without the
/// acos round trip. beta is an output, computed from x once per communication step.
pub const X: usize = 0;
pub const OMEGA: usize = 1;
pub const PA1: usize = 2;
pub const PB1: usize = 3;
pub const PA2: usize = 4;
pub const PB2: usize = 5;
pub const UA: usize = 6;
pub const UB: usize = 7;
pub const US: usize = 8;

/// State vector.
pub type State = [f64; NY];

/// Inputs held constant over a communication step (already sanitised).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    /// Spool command, saturated to [-1, 1].
    pub u: f64,
    pub p_s: f64,
    pub f_ext: f64,
    pub m_ext: f64,
}

/// Constants of the RHS, precomputed from the parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Consts {
    pub geo: Geometry,
    /// 1 / (2 r_b r_r).
    pub inv_c1: f64,
    /// m_k g r_c.
    pub mgr: f64,
    /// cos and sin of (delta_c - phi_off): beta + delta_c = phi + (delta_c - phi_off).
    pub cos_k: f64,
    pub sin_k: f64,
    pub inv_ik: f64,
    pub c_j: f64,
    pub a: f64,
    pub a_a: f64,
    pub stroke: f64,
    pub v_a0: f64,
    pub v_b0: f64,
    /// Smallest chamber volume used (guards end-stop penetration).
    pub v_a_floor: f64,
    pub v_b_floor: f64,
    pub f_c: f64,
    pub inv_vs: f64,
    pub b_v: f64,
    pub k_es: f64,
    pub c_es: f64,
    pub g_int: f64,
    pub beta_c: f64,
    /// beta_h / V_A1 and beta_h / V_B1.
    pub ka1: f64,
    pub kb1: f64,
    pub plam2: f64,
    pub p_min: f64,
    pub inv_tau_s: f64,
    pub db_pos: f64,
    pub db_neg: f64,
    pub inv_db_pos: f64,
    pub inv_db_neg: f64,
    pub p_set: f64,
    pub dp_pc: f64,
    pub kpc2: f64,
    /// K_out k_PA and K_in k_PB.
    pub kv_out: f64,
    pub kv_in: f64,
    pub k_bt: f64,
    pub k_at: f64,
    pub g_bl: f64,
    pub psi: f64,
    pub p_cr_a: f64,
    pub p_cr_b: f64,
    pub inv_dp_cb: f64,
    pub inv_tau_cb: f64,
    pub k_cb: f64,
    pub k_ch: f64,
    pub p_ch: f64,
    pub inv_dp_ch: f64,
}

impl Consts {
    pub fn new(p: &Params) -> Self {
        let d = p.derived();
        let geo = Geometry::new(p.r_b, p.r_r, p.theta1, p.alpha_b, p.gamma_r, p.l_min);
        let k = p.delta_c - geo.phi_off;
        Consts {
            geo,
            inv_c1: 1.0 / geo.c1,
            mgr: p.m_k * p.g * p.r_c,
            cos_k: k.cos(),
            sin_k: k.sin(),
            inv_ik: 1.0 / d.i_k,
            c_j: p.c_j,
            a: d.a,
            a_a: d.a_a,
            stroke: p.stroke,
            v_a0: p.v_a0,
            v_b0: p.v_b0,
            v_a_floor: 0.05 * p.v_a0,
            v_b_floor: 0.05 * p.v_b0,
            f_c: p.f_c,
            inv_vs: 1.0 / p.v_s,
            b_v: p.b_v,
            k_es: p.k_es,
            c_es: p.c_es,
            g_int: p.g_int,
            beta_c: p.beta_c,
            ka1: p.beta_h / p.v_a1,
            kb1: p.beta_h / p.v_b1,
            plam2: p.p_lam * p.p_lam,
            p_min: p.p_min,
            inv_tau_s: 1.0 / p.tau_s,
            db_pos: p.u_db_pos_pl,
            db_neg: p.u_db_neg_pl,
            inv_db_pos: 1.0 / (1.0 - p.u_db_pos_pl),
            inv_db_neg: 1.0 / (1.0 + p.u_db_neg_pl),
            p_set: p.p_set,
            dp_pc: p.dp_pc,
            kpc2: p.k_pc * p.k_pc,
            kv_out: p.k_out * d.k_pa,
            kv_in: p.k_in * d.k_pa,
            k_bt: p.k_bt,
            k_at: p.k_at,
            g_bl: p.g_bl,
            psi: p.psi,
            p_cr_a: p.p_cr_a,
            p_cr_b: p.p_cr_b,
            inv_dp_cb: 1.0 / p.dp_cb,
            inv_tau_cb: 1.0 / p.tau_cb,
            k_cb: p.k_cb,
            k_ch: p.k_ch,
            p_ch: p.p_ch,
            inv_dp_ch: 1.0 / p.dp_ch,
        }
    }
}

/// Everything the RHS computes: the derivative and the intermediate quantities (diagnostics for
/// outputs and tests). Flows are positive in the nominal direction of the spec (§4.6-4.8).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Eval {
    pub dy: State,
    pub x: f64,
    pub v: f64,
    pub l: f64,
    pub h: f64,
    /// Gravity moment M_g [N m].
    pub m_g: f64,
    pub f_cyl: f64,
    pub f_fr: f64,
    pub f_es: f64,
    /// Flow-effective spool opening after the plant deadband.
    pub u_f: f64,
    pub p_load: f64,
    pub p_p: f64,
    pub u_pc: f64,
    /// Warm start for the next compensator solve.
    pub pc_hint: PcHint,
    /// Halley iterations of the compensator solve (0: closed form or accepted chord step).
    pub pc_iters: u32,
    pub q_pa: f64,
    pub q_pb: f64,
    pub q_at: f64,
    pub q_bt: f64,
    pub q_bla: f64,
    pub q_blb: f64,
    pub q_a12: f64,
    pub q_b12: f64,
    pub q_int: f64,
    pub u_a_star: f64,
    pub u_b_star: f64,
    pub u_cha: f64,
    pub u_chb: f64,
    pub v_a2: f64,
    pub v_b2: f64,
}

/// tanh through one exp (a few times faster than libm tanh; absolute error ~1e-16).
#[inline(always)]
pub fn tanh_fast(z: f64) -> f64 {
    if z.abs() > 19.5 {
        // 1 - tanh(19.5) = 2e-17 < half an ulp of 1: exactly +-1 in f64.
        return 1.0f64.copysign(z);
    }
    let e = (-2.0 * z.abs()).exp();
    ((1.0 - e) / (1.0 + e)).copysign(z)
}

#[inline(always)]
fn clamp01(v: f64) -> f64 {
    v.clamp(0.0, 1.0)
}

impl Consts {
    /// Full evaluation of the plant equations at state `y` (§4.9 order).
    #[inline(always)]
    pub fn eval(&self, y: &State, inp: &Inputs) -> Eval {
        self.eval_hinted(y, inp, PcHint::NONE)
    }

    /// [`Consts::eval`] with a warm start for the compensator solve (see [`compensator`]).
    #[inline(always)]
    pub fn eval_hinted(&self, y: &State, inp: &Inputs, hint: PcHint) -> Eval {
        let k = self;
        let pm = k.p_min;
        // pressures with the cavitation guard
        let pa1 = y[PA1].max(pm);
        let pb1 = y[PB1].max(pm);
        let pa2 = y[PA2].max(pm);
        let pb2 = y[PB2].max(pm);

        // 2. spool and plant deadband (computed first: it selects the meter-out port)
        let us = y[US];
        let u_f = if us > k.db_pos {
            (us - k.db_pos) * k.inv_db_pos
        } else if us < k.db_neg {
            (us - k.db_neg) * k.inv_db_neg
        } else {
            0.0
        };

        // 1. geometry (algebraic in x) and volumes
        let x = y[X];
        let l = x + k.geo.l_min;
        let c_phi = (k.geo.c0 - l * l) * k.inv_c1;
        let s_phi = (1.0 - c_phi * c_phi).sqrt();
        let v_a2 = (k.v_a0 + k.a * x).max(k.v_a_floor);
        let v_b2 = (k.v_b0 + k.a_a * (k.stroke - x)).max(k.v_b_floor);

        // Orifice radicands: sq(dp) = dp * sqrt(r) / r with r = sqrt(dp^2 + p_lam^2).
        // Meter-out port: B1 for u_f > 0, A1 for u_f < 0 (tank at 0).
        let p_out = if u_f > 0.0 { pb1 } else { pa1 };
        let dpa = pa1 - pa2;
        let dpb = pb1 - pb2;
        let r_o = (p_out * p_out + k.plam2).sqrt();
        let r_a = (dpa * dpa + k.plam2).sqrt();
        let r_b = (dpb * dpb + k.plam2).sqrt();
        // All six reciprocals 1/l, 1/V_A2, 1/V_B2, 1/r_o, 1/r_a, 1/r_b with ONE division
        // (prefix/suffix products; the divider is the bottleneck of this RHS).
        let p1 = l * v_a2;
        let p2 = p1 * v_b2;
        let p3 = p2 * r_o;
        let p4 = p3 * r_a;
        let inv_all = 1.0 / (p4 * r_b);
        let s4 = r_b;
        let s3 = s4 * r_a;
        let s2 = s3 * r_o;
        let s1 = s2 * v_b2;
        let inv_rb = inv_all * p4;
        let inv_ra = inv_all * p3 * s4;
        let inv_ro = inv_all * p2 * s3;
        let inv_vb = inv_all * p1 * s2;
        let inv_va = inv_all * l * s1;
        let inv_l = inv_all * (v_a2 * s1);

        let h = k.geo.rbrr * s_phi * inv_l;
        let omega = y[OMEGA];
        let v = h * omega;
        // gravity: cos(beta + delta_c) = cos(phi + K)
        let m_g = -k.mgr * (c_phi * k.cos_k - s_phi * k.sin_k);

        // 3. compensator and directional valve
        let p_load = if us >= 0.0 { pa1 } else { pb1 };
        let kv = if u_f > 0.0 {
            k.kv_out * u_f
        } else {
            -k.kv_in * u_f
        };
        let pc = compensator(inp.p_s - p_load, kv, k.p_set, k.dp_pc, k.kpc2, hint);
        // meter-out flow (>= 0 since p_out >= p_min >= ... and the tank is at 0)
        let q_o = (p_out * r_o.sqrt() * inv_ro).max(0.0);
        let (q_pa, q_pb, q_at, q_bt) = if u_f > 0.0 {
            (pc.q, 0.0, 0.0, k.k_bt * u_f * q_o)
        } else if u_f < 0.0 {
            (0.0, pc.q, -k.k_at * u_f * q_o, 0.0)
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        let p_p = p_load + pc.dp_meter;
        let q_bla = k.g_bl * pa1;
        let q_blb = k.g_bl * pb1;

        // 4. counterbalance valves and checks
        let u_a_star = clamp01((pa2 + k.psi * pb1 - k.p_cr_a) * k.inv_dp_cb);
        let u_b_star = clamp01((pb2 + k.psi * pa1 - k.p_cr_b) * k.inv_dp_cb);
        let ua = clamp01(y[UA]);
        let ub = clamp01(y[UB]);
        let u_cha = clamp01((dpa - k.p_ch) * k.inv_dp_ch);
        let u_chb = clamp01((dpb - k.p_ch) * k.inv_dp_ch);
        let ga = k.k_ch * u_cha + k.k_cb * ua;
        let gb = k.k_ch * u_chb + k.k_cb * ub;
        let q_a12 = ga * (dpa * r_a.sqrt() * inv_ra);
        let q_b12 = gb * (dpb * r_b.sqrt() * inv_rb);

        // 5. pressure derivatives
        let q_int = k.g_int * (pa2 - pb2);
        let mut dpa1 = k.ka1 * (q_pa - q_at - q_a12 - q_bla);
        let mut dpb1 = k.kb1 * (q_pb - q_bt - q_b12 - q_blb);
        let mut dpa2 = k.beta_c * inv_va * (q_a12 - k.a * v - q_int);
        let mut dpb2 = k.beta_c * inv_vb * (q_b12 + k.a_a * v + q_int);
        if y[PA1] <= pm && dpa1 < 0.0 {
            dpa1 = 0.0;
        }
        if y[PB1] <= pm && dpb1 < 0.0 {
            dpb1 = 0.0;
        }
        if y[PA2] <= pm && dpa2 < 0.0 {
            dpa2 = 0.0;
        }
        if y[PB2] <= pm && dpb2 < 0.0 {
            dpb2 = 0.0;
        }

        // 6. forces and rigid body
        let f_fr = k.f_c * tanh_fast(v * k.inv_vs) + k.b_v * v;
        let f_es = if x < 0.0 {
            -k.k_es * x - k.c_es * v.min(0.0)
        } else if x > k.stroke {
            -k.k_es * (x - k.stroke) - k.c_es * v.max(0.0)
        } else {
            0.0
        };
        let f_cyl = pa2 * k.a - pb2 * k.a_a - f_fr + f_es + inp.f_ext;
        let domega = k.inv_ik * (m_g + h * f_cyl + inp.m_ext - k.c_j * omega);

        Eval {
            dy: [
                v,
                domega,
                dpa1,
                dpb1,
                dpa2,
                dpb2,
                (u_a_star - y[UA]) * k.inv_tau_cb,
                (u_b_star - y[UB]) * k.inv_tau_cb,
                (inp.u - us) * k.inv_tau_s,
            ],
            x,
            v,
            l,
            h,
            m_g,
            f_cyl,
            f_fr,
            f_es,
            u_f,
            p_load,
            p_p,
            u_pc: pc.u_pc,
            pc_hint: pc.hint,
            pc_iters: pc.iters,
            q_pa,
            q_pb,
            q_at,
            q_bt,
            q_bla,
            q_blb,
            q_a12,
            q_b12,
            q_int,
            u_a_star,
            u_b_star,
            u_cha,
            u_chb,
            v_a2,
            v_b2,
        }
    }
}
