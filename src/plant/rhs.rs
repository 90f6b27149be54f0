//! The plant equations of `plant-model.md` §4 as a fast, allocation-free right-hand side.
//!
//! Every constant the RHS needs is precomputed once in [`Consts::new`]. The RHS uses no
//! trigonometry (cos(β + δ_c) from cos φ and sin φ), one `exp` (tanh friction), one division
//! for six reciprocals, the compensator solve (closed form, a warm-started chord step or
//! bracketed Halley steps) and a few square roots.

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

/// A 4-stage explicit Runge-Kutta method whose stage i uses only stage i-1:
/// Y_i = y + c_i h k_{i-1}, y_new = y + h sum b_i k_i. Its stability function is
/// R(z) = 1 + z + z^2/2 + z^3/6 + b_4 c_4 c_3 c_2 z^4 when the order-3 conditions hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau {
    pub c: [f64; 4],
    pub b: [f64; 4],
}

impl Tableau {
    /// Classic RK4 (order 4); real stability interval [-2.785, 0]: stable on this plant up to
    /// h_int ~ 2.9e-4 s (measured on the nominal closed loop).
    pub const RK4: Tableau = Tableau {
        c: [0.0, 0.5, 0.5, 1.0],
        b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    };
    /// Order-3, 4-stage method with extended real stability: c = (0, 0.3, c3, 1), b from the
    /// four order-3 conditions, c3 chosen so that R(z) has z^4 coefficient 0.02 instead of
    /// RK4's 1/24. Real stability interval [-5.42, 0] (RK4: -2.785), i.e. twice RK4's step on
    /// this plant, whose fast modes are real and decaying: stable up to h_int ~ 5.6e-4 s
    /// (measured on the nominal closed loop). On the imaginary axis
    /// |R(iy)|^2 = 1 - 0.0467 y^4 + ...: stable and only slightly dissipative for the
    /// oscillatory modes (|omega h| <= 0.05 here).
    pub const RKX3: Tableau = Tableau {
        c: [0.0, 0.3, 0.626_556_443_707_463_8, 1.0],
        b: [
            0.160_706_595_184_079_73,
            0.200_883_243_980_104_68,
            0.532_008_467_363_178_4,
            0.106_401_693_472_637_21,
        ],
    };
}

/// Closed-form kinematics of the cylinder linkage (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Geometry {
    /// r_b^2 + r_r^2.
    pub c0: f64,
    /// 2 r_b r_r.
    pub c1: f64,
    /// r_b r_r.
    pub rbrr: f64,
    /// phi = beta + phi_off (mod 2 pi), phi_off = gamma_R - (theta1 + alpha_B).
    pub phi_off: f64,
    pub l_min: f64,
}

impl Geometry {
    pub fn new(p: &Params) -> Self {
        let alpha_bw = p.theta1 + p.alpha_b;
        Geometry {
            c0: p.r_b * p.r_b + p.r_r * p.r_r,
            c1: 2.0 * p.r_b * p.r_r,
            rbrr: p.r_b * p.r_r,
            phi_off: p.gamma_r - alpha_bw,
            l_min: p.l_min,
        }
    }

    /// Inverse kinematics: beta(x) with phi = acos(...) in (0, pi), beta wrapped to (-pi, pi].
    pub fn beta_of_x(&self, x: f64) -> f64 {
        use std::f64::consts::PI;
        let l = self.l_min + x;
        let cphi = ((self.c0 - l * l) / self.c1).clamp(-1.0, 1.0);
        let b = cphi.acos() - self.phi_off;
        // wrap into (-pi, pi]
        let two_pi = 2.0 * PI;
        let mut w = b - two_pi * (b / two_pi).round();
        if w <= -PI {
            w += two_pi;
        }
        w
    }
}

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
        let geo = Geometry::new(p);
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

/// Warm start of the compensator solve: the previous root s = sqrt(dp_meter) and the reciprocal
/// g = 1/F'(s) of the residual slope at some earlier root (see [`compensator`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PcHint {
    pub s: f64,
    pub g: f64,
}

impl PcHint {
    /// No warm start.
    pub const NONE: PcHint = PcHint { s: 0.0, g: 0.0 };
}

/// Result of the compensator solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcSolution {
    /// Warm start for the next solve (PcHint::NONE when solved in closed form: no flow, load
    /// at supply, or compensator fully open).
    pub hint: PcHint,
    /// Metering pressure drop p_P - p_load [Pa].
    pub dp_meter: f64,
    /// Compensator opening u_pc in [0, 1].
    pub u_pc: f64,
    /// Meter-in flow [m3/s].
    pub q: f64,
    /// Halley iterations used (0 when solved in closed form or by the accepted chord step).
    pub iters: u32,
}

/// Pressure compensator + meter-in orifice (§4.5), solved algebraically.
///
/// `ps_rel` = p_s - p_load, `kv` = K k_PA |u_f|, `kpc2` = k_pc^2. With d = p_P - p_load and
/// u_pc = clamp((p_set - d)/dp_pc, 0, 1), the root of
/// g = k_pc u_pc sqrt(p_s - p_P) - kv sqrt(p_P - p_load) = 0 is:
/// * fully open (u_pc = 1): d = k_pc^2 ps_rel / (k_pc^2 + kv^2), if that is <= p_set - dp_pc;
/// * otherwise, with w = p_set - d in [max(0, p_set - ps_rel), dp_pc]: the cubic
///   f(w) = w^3 + a w^2 + c w - c p_set = 0, a = ps_rel - p_set, c = (kv dp_pc / k_pc)^2,
///   which is increasing and convex on that interval. It is started at the root of the
///   quadratic without the w^3 term (closed form, right of the root, relative error ~ w/a) and
///   finished by bracketed Halley steps (cubic convergence; nominally one step, final error
///   ~1e-5 Pa).
///
/// With a warm start (`hint` from the previous evaluation, e.g. the previous Runge-Kutta stage)
/// one chord step with the stored slope reciprocal is tried first and accepted without
/// iteration when its estimated error is below 1e-6 Pa; otherwise the Halley steps start from
/// the previous root.
#[inline(always)]
pub fn compensator(
    ps_rel: f64,
    kv: f64,
    p_set: f64,
    dp_pc: f64,
    kpc2: f64,
    hint: PcHint,
) -> PcSolution {
    if ps_rel <= 0.0 {
        // Load at or above supply: built-in load-hold check, no flow, p_P = p_s.
        return PcSolution {
            hint: PcHint::NONE,
            dp_meter: ps_rel,
            u_pc: 1.0,
            q: 0.0,
            iters: 0,
        };
    }
    if kv <= 0.0 {
        let d = ps_rel.min(p_set);
        return PcSolution {
            hint: PcHint::NONE,
            dp_meter: d,
            u_pc: clamp01((p_set - d) / dp_pc),
            q: 0.0,
            iters: 0,
        };
    }
    let kv2 = kv * kv;
    // Fully open if d_open = kpc2 ps_rel / (kpc2 + kv2) <= p_set - dp_pc (tested without a division).
    if kpc2 * ps_rel <= (p_set - dp_pc) * (kpc2 + kv2) {
        let d_open = kpc2 * ps_rel / (kpc2 + kv2);
        return PcSolution {
            hint: PcHint::NONE,
            dp_meter: d_open,
            u_pc: 1.0,
            q: kv * d_open.sqrt(),
            iters: 0,
        };
    }
    let c = kv2 * dp_pc * dp_pc / kpc2;
    // Unknown: s = sqrt(d), so that Q = kv s needs no square root. With t = s^2, P = p_set - t,
    // R = ps_rel - t: F(t) = P^2 R - c t = 0, decreasing in t on the bracket
    // [p_set - dp_pc, min(p_set, ps_rel)] (F > 0 at the left end: not fully open).
    let mut t_lo = p_set - dp_pc;
    let mut t_hi = ps_rel.min(p_set);
    if hint.s > 0.0 && hint.g < 0.0 {
        // Warm start: one chord step with the stored slope reciprocal g (no division). The
        // chord error is ~ (|1 - F'(s) g| + |dt|/w) |dt|; accept when that is below 1e-6 Pa.
        let s0 = hint.s;
        let t0 = s0 * s0;
        if t0 > t_lo && t0 < t_hi {
            let p = p_set - t0;
            let r = ps_rel - t0;
            let f = p * p * r - c * t0;
            let fp = 2.0 * s0 * -(2.0 * p * r + p * p + c);
            let s1 = s0 - f * hint.g;
            let t1 = s1 * s1;
            let step = (t1 - t0).abs();
            let w1 = p_set - t1;
            let slope_err = (1.0 - fp * hint.g).abs();
            if t1 > t_lo && t1 < t_hi && slope_err < 1e-3 && step * (slope_err + step / w1) < 1e-6 {
                return PcSolution {
                    hint: PcHint { s: s1, g: hint.g },
                    dp_meter: t1,
                    u_pc: w1 / dp_pc,
                    q: kv * s1,
                    iters: 0,
                };
            }
        }
    }
    let mut s = if hint.s > 0.0 && hint.s * hint.s > t_lo && hint.s * hint.s < t_hi {
        // Start from the previous root (the caller's previous RK stage).
        hint.s
    } else {
        // Cold start: root of a+ w^2 + c w - c p_set (w = p_set - t, the cubic without w^3).
        let ap = (ps_rel - p_set).max(0.0);
        let cp = c * p_set;
        let w0 = 2.0 * cp / (c + (c * c + 4.0 * ap * cp).sqrt());
        let t0 = p_set - w0;
        if t0 > t_lo && t0 < t_hi {
            t0.sqrt()
        } else {
            (0.5 * (t_lo + t_hi)).sqrt()
        }
    };
    let mut iters = 0;
    while iters < 40 {
        iters += 1;
        let t = s * s;
        let p = p_set - t;
        let r = ps_rel - t;
        let f = p * p * r - c * t;
        if f > 0.0 {
            t_lo = t;
        } else {
            t_hi = t;
        }
        // Halley step in s (cubic convergence): s - 2 F F' / (2 F'^2 - F F''), with
        // F' = 2 s F_t, F'' = 2 F_t + 4 t F_tt, F_t = -(2 P R + P^2 + c), F_tt = 2 R + 4 P.
        let f_t = -(2.0 * p * r + p * p + c);
        let fp = 2.0 * s * f_t;
        let fpp = 2.0 * f_t + 4.0 * t * (2.0 * r + 4.0 * p);
        let mut sn = s - 2.0 * f * fp / (2.0 * fp * fp - f * fpp);
        let mut tn = sn * sn;
        if !(sn > 0.0 && tn > t_lo && tn < t_hi) {
            tn = 0.5 * (t_lo + t_hi);
            sn = tn.sqrt();
        }
        let step = (tn - t).abs();
        s = sn;
        // After a Halley step of relative size r (in w = p_set - t) the error is ~ r^3 w:
        // r < 1e-4 leaves ~1e-12 w.
        if step <= 1e-4 * (p_set - tn) || step < 1e-6 || t_hi - t_lo < 1e-6 {
            break;
        }
    }
    let d = s * s;
    let w = p_set - d;
    let p = w;
    let r = ps_rel - d;
    let g = 1.0 / (2.0 * s * -(2.0 * p * r + p * p + c));
    PcSolution {
        hint: PcHint { s, g },
        dp_meter: d,
        u_pc: w / dp_pc,
        q: kv * s,
        iters,
    }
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

    /// Post-step projection: pressures >= p_min, CBV openings in [0, 1]. NaN is left as is
    /// (comparisons are false for NaN) so that a blow-up is detected by the caller.
    #[inline(always)]
    pub fn project(&self, y: &mut State) {
        for i in [PA1, PB1, PA2, PB2] {
            if y[i] < self.p_min {
                y[i] = self.p_min;
            }
        }
        for i in [UA, UB] {
            // f64::clamp keeps NaN.
            y[i] = y[i].clamp(0.0, 1.0);
        }
    }

    /// One step of size `h` of the 4-stage explicit method `tab` (stage i uses only stage
    /// i-1), followed by the projection. `hint` carries the compensator warm start from stage to
    /// stage (and step to step).
    #[inline(always)]
    pub fn rk_step(&self, tab: &Tableau, y: &mut State, h: f64, inp: &Inputs, hint: &mut PcHint) {
        let e1 = self.eval_hinted(y, inp, *hint);
        let k1 = e1.dy;
        let mut t = *y;
        for i in 0..NY {
            t[i] = y[i] + tab.c[1] * h * k1[i];
        }
        let e2 = self.eval_hinted(&t, inp, e1.pc_hint);
        let k2 = e2.dy;
        for i in 0..NY {
            t[i] = y[i] + tab.c[2] * h * k2[i];
        }
        let e3 = self.eval_hinted(&t, inp, e2.pc_hint);
        let k3 = e3.dy;
        for i in 0..NY {
            t[i] = y[i] + tab.c[3] * h * k3[i];
        }
        let e4 = self.eval_hinted(&t, inp, e3.pc_hint);
        let k4 = e4.dy;
        *hint = e4.pc_hint;
        let b = tab.b;
        for i in 0..NY {
            y[i] += h * (b[0] * k1[i] + b[1] * k2[i] + b[2] * k3[i] + b[3] * k4[i]);
        }
        self.project(y);
    }
}
