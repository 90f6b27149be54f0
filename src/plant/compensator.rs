//! Pressure compensator and meter-in orifice, `plant-model.md` §4.5 (paper Eqs. 13-17), solved
//! algebraically.
//!
//! For u_f > 0 (u_f < 0: the same with B, K_in and k_PB):
//! * p_load = p_A1, k_v = K_out k_PA u_f;
//! * u_pc(p_P) = clamp((p_set + p_load − p_P) / Δp_pc, 0, 1);
//! * g(p_P) = k_pc u_pc √max(p_s − p_P, 0) − k_v √max(p_P − p_load, 0) = 0;
//! * Q_PA = k_v √(p_P − p_load);
//! * p_load ≥ p_s: Q = 0 (built-in load-hold check); u_f = 0: p_P = min(p_s, p_load + p_set), Q = 0.
//!
//! The spec suggests bisection on g; [`compensator`] finds the same root in closed form when the
//! compensator is wide open and otherwise from the equivalent cubic with a closed-form start and
//! bracketed Halley steps (see its documentation). It depends on nothing else of the plant.

use super::scalar::Scalar;
use serde::{Deserialize, Serialize};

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

impl PcSolution {
    /// A closed-form solution [dp_meter, u_pc, q] (no warm start, no iteration).
    #[inline(always)]
    fn closed([dp_meter, u_pc, q]: [f64; 3]) -> PcSolution {
        PcSolution {
            hint: PcHint::NONE,
            dp_meter,
            u_pc,
            q,
            iters: 0,
        }
    }
}

/// The closed-form cases of [`compensator`], over the scalar `T` (the branches decided on the
/// value): [dp_meter, u_pc, q] when the load is at or above supply (no flow), the valve is shut
/// (`kv` <= 0: p_P = min(p_s, p_load + p_set), no flow) or the compensator is fully open
/// (d_open = k_pc^2 ps_rel / (k_pc^2 + kv^2) <= p_set - dp_pc); `None` on the cubic. Over f64
/// these are the values of [`compensator`]; over a dual number also their derivatives.
#[inline(always)]
fn closed_form<T: Scalar>(ps_rel: T, kv: T, p_set: f64, dp_pc: f64, kpc2: f64) -> Option<[T; 3]> {
    let c = T::from;
    if ps_rel.re() <= 0.0 {
        // Load at or above supply: built-in load-hold check, no flow, p_P = p_s.
        return Some([ps_rel, c(1.0), c(0.0)]);
    }
    if kv.re() <= 0.0 {
        let d = ps_rel.min(p_set);
        return Some([d, ((c(p_set) - d) / dp_pc).clamp(0.0, 1.0), c(0.0)]);
    }
    let kv2 = kv * kv;
    // Fully open if d_open <= p_set - dp_pc (tested without a division).
    if kpc2 * ps_rel.re() <= (p_set - dp_pc) * (kpc2 + kv2.re()) {
        let d_open = ps_rel * kpc2 / (kv2 + kpc2);
        return Some([d_open, c(1.0), kv * d_open.sqrt()]);
    }
    None
}

/// The most Halley iterations of one solve on the cubic (the loop's hard bound; the warm-started
/// chord step, when accepted, takes none).
pub const MAX_ITERATIONS: u32 = 40;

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
    if let Some(v) = closed_form(ps_rel, kv, p_set, dp_pc, kpc2) {
        return PcSolution::closed(v);
    }
    cubic(ps_rel, kv, p_set, dp_pc, kpc2, hint)
}

/// [`compensator`] on the cubic (not a closed-form case): warm-started chord step or bracketed
/// Halley steps.
#[inline(always)]
fn cubic(ps_rel: f64, kv: f64, p_set: f64, dp_pc: f64, kpc2: f64, hint: PcHint) -> PcSolution {
    let kv2 = kv * kv;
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
    while iters < MAX_ITERATIONS {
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

/// The compensator over the scalar `T` of the right-hand side: (solution, [dp_meter, u_pc, q]).
///
/// The values are those of [`compensator`] (with the warm start `hint`). The closed-form cases
/// are evaluated over `T` (the same expressions, so for a dual `T` with their derivatives). On
/// the cubic the root is found in f64 and its derivatives (for a dual `T`; f64 takes the values
/// as they are, see [`Scalar::solved`]) come from the implicit function theorem on the residual
/// F(t) = P² R − c t (t = dp_meter, P = p_set − t, R = ps_rel − t, c = (k_v Δp_pc / k_pc)²):
/// dt = −(P² dps_rel − t dc) / F_t with F_t = −(2 P R + P² + c). No iteration is differentiated.
#[inline(always)]
pub fn compensator_over<T: Scalar>(
    ps_rel: T,
    kv: T,
    p_set: f64,
    dp_pc: f64,
    kpc2: f64,
    hint: PcHint,
) -> (PcSolution, [T; 3]) {
    if let Some(d) = closed_form(ps_rel, kv, p_set, dp_pc, kpc2) {
        return (PcSolution::closed(d.map(T::re)), d);
    }
    let pc = cubic(ps_rel.re(), kv.re(), p_set, dp_pc, kpc2, hint);
    let t0 = pc.dp_meter;
    let c = T::from;
    let d = T::solved(
        [t0, pc.u_pc, pc.q],
        #[inline(always)]
        || {
            let kv2 = kv * kv;
            let cc = kv2 * (dp_pc * dp_pc / kpc2);
            let p = p_set - t0;
            let r = ps_rel.re() - t0;
            let f_t = -(2.0 * p * r + p * p + cc.re());
            // dF = P^2 dps_rel - t dc (value 0, so that t has the value t0); dt = -dF / F_t
            let df = (ps_rel - ps_rel.re()) * (p * p) - (cc - cc.re()) * t0;
            let t = df * (-1.0 / f_t) + t0;
            [t, (c(p_set) - t) / dp_pc, kv * t.sqrt()]
        },
    );
    (pc, d)
}
