//! Feedforward control laws (paper Eqs. 7-12 and 20-27), discrete with backward Euler.
//!
//! Every law computes `u_raw = kp·e + u_ff` with `u_ff = z·v_ref`, where the feedforward gain `z`
//! is
//! * [`Law::Fixed`] (Eq. 7): the theoretical gain of the active direction,
//!   `k_ff_pos = A_piston/Q_max` if `v_ref > 0`, `k_ff_neg = A_annulus/Q_max` otherwise;
//! * [`Law::Mit`] (Eqs. 8-9) / [`Law::SignSign`] (Eqs. 10-12): a single state `z`, used and
//!   adapted in both directions (stored in `z_pos`, mirrored in `z_neg`);
//! * [`Law::MitDifferential`] (Eqs. 20-23) / [`Law::SignSignDifferential`] (Eqs. 24-27): two
//!   states, `z_pos` used and adapted when `v_ref > 0`, `z_neg` otherwise (`v_ref = 0` counts as
//!   "otherwise").
//!
//! Adaptation rates: MIT `ż = γ_mit·v_ref·e`; sign-sign `ż = γ_ss·tanh(k_v·v_ref)·tanh(k_e·e)`
//! (Eq. 12 replaces sign by tanh). Backward Euler: `z_k = z_{k−1} + h·ż(e_k, v_ref,k)`.
//!
//! **Anti-windup.** The valve command is saturated to [−1, 1]. The increment `Δz` changes the
//! raw command by `Δz·v_ref`. The increment of a sample is dropped (the active state is frozen
//! for that sample) when the raw command computed with the previous state, `u_raw(z_{k−1})`, is
//! beyond ±1 and `Δz·v_ref` has the same sign as `u_raw`, i.e. adapting would push the command
//! further into saturation. Increments that move the command back towards the linear range are
//! always applied. So while the actuator cannot follow (stuck plant, large error) the state stays
//! where it was when saturation began, instead of growing without bound. Since deadband
//! compensation (Eq. 28) maps ±1 to ±1 monotonically, the raw command saturates exactly when the
//! compensated one does, and the same test applies with compensation on.

use serde::{Deserialize, Serialize};

fmi::enumeration! {
    /// The control law: the FMI enumeration `ControlLaw`, values 1..=5 in this order.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub enum Law: "ControlLaw", "Feedforward control law" {
        Fixed = "fixed", "Fixed theoretical gains A_piston/Q_max (v_ref > 0) and A_annulus/Q_max (Eq. 7)";
        Mit = "mit", "MIT rule, one state for both directions (Eqs. 8-9)";
        SignSign = "sign_sign", "Sign-sign with tanh, one state for both directions (Eqs. 10-12)";
        #[default]
        MitDifferential = "mit_differential", "Differential MIT rule, one state per direction (Eqs. 20-23)";
        SignSignDifferential = "sign_sign_differential", "Differential sign-sign with tanh, one state per direction (Eqs. 24-27)";
    }
}

impl Law {
    /// Does the law keep separate states for the two directions?
    pub fn is_differential(self) -> bool {
        matches!(self, Law::MitDifferential | Law::SignSignDifferential)
    }
}

/// The gains a law needs (all validated by the model before use).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// Proportional gain [1/m].
    pub kp: f64,
    /// MIT adaptation gain [s/m³].
    pub gamma_mit: f64,
    /// Sign-sign adaptation gain [1/m].
    pub gamma_ss: f64,
    /// tanh sharpness for the error [1/m].
    pub k_e: f64,
    /// tanh sharpness for the velocity reference [s/m].
    pub k_v: f64,
    /// Fixed out-stroke gain A_piston/Q_max [s/m].
    pub k_ff_pos: f64,
    /// Fixed in-stroke gain A_annulus/Q_max [s/m].
    pub k_ff_neg: f64,
}

/// The adaptive feedforward states [s/m].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FeedforwardState {
    pub z_pos: f64,
    pub z_neg: f64,
}

/// The parts of the (unsaturated, uncompensated) command of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Feedback part kp·e.
    pub u_fb: f64,
    /// Feedforward part z·v_ref.
    pub u_ff: f64,
    /// u_fb + u_ff.
    pub u_raw: f64,
}

/// What the adaptation did in one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Adaptation {
    /// The increment (possibly 0) was added to the active state.
    Applied(f64),
    /// The increment was dropped by the anti-windup rule.
    Frozen(f64),
}

/// Out-stroke (positive) direction? `v_ref = 0` counts as "otherwise" (in-stroke state).
pub fn is_positive(v_ref: f64) -> bool {
    v_ref > 0.0
}

/// The state initialisation of a law from the start values.
pub fn initial_state(law: Law, g: &Gains, z_pos_start: f64, z_neg_start: f64) -> FeedforwardState {
    match law {
        Law::Fixed => FeedforwardState {
            z_pos: g.k_ff_pos,
            z_neg: g.k_ff_neg,
        },
        Law::Mit | Law::SignSign => FeedforwardState {
            z_pos: z_pos_start,
            z_neg: z_pos_start,
        },
        Law::MitDifferential | Law::SignSignDifferential => FeedforwardState {
            z_pos: z_pos_start,
            z_neg: z_neg_start,
        },
    }
}

/// The feedforward gain in use for the direction of `v_ref`.
pub fn active_gain(law: Law, g: &Gains, z: &FeedforwardState, v_ref: f64) -> f64 {
    let pos = is_positive(v_ref);
    match law {
        Law::Fixed => {
            if pos {
                g.k_ff_pos
            } else {
                g.k_ff_neg
            }
        }
        Law::Mit | Law::SignSign => z.z_pos,
        Law::MitDifferential | Law::SignSignDifferential => {
            if pos {
                z.z_pos
            } else {
                z.z_neg
            }
        }
    }
}

/// The adaptation rate ż of the active state at (e, v_ref).
pub fn adaptation_rate(law: Law, g: &Gains, e: f64, v_ref: f64) -> f64 {
    match law {
        Law::Fixed => 0.0,
        Law::Mit | Law::MitDifferential => g.gamma_mit * v_ref * e,
        Law::SignSign | Law::SignSignDifferential => {
            g.gamma_ss * (g.k_v * v_ref).tanh() * (g.k_e * e).tanh()
        }
    }
}

/// The command of a sample from the current state: `u_raw = kp·e + z_active·v_ref`.
pub fn command(law: Law, g: &Gains, z: &FeedforwardState, e: f64, v_ref: f64) -> Command {
    let u_fb = g.kp * e;
    let u_ff = active_gain(law, g, z, v_ref) * v_ref;
    Command {
        u_fb,
        u_ff,
        u_raw: u_fb + u_ff,
    }
}

/// One backward-Euler adaptation step of length `h` at the new sample (e, v_ref), with the
/// anti-windup rule of the module doc. Only the active state changes (single-state laws keep
/// `z_neg = z_pos`).
pub fn adapt(
    law: Law,
    g: &Gains,
    z: &mut FeedforwardState,
    e: f64,
    v_ref: f64,
    h: f64,
) -> Adaptation {
    let dz = h * adaptation_rate(law, g, e, v_ref);
    if dz == 0.0 {
        return Adaptation::Applied(0.0);
    }
    let u_prev = command(law, g, z, e, v_ref).u_raw;
    if u_prev.abs() > 1.0 && dz * v_ref * u_prev > 0.0 {
        return Adaptation::Frozen(dz);
    }
    match law {
        Law::Fixed => {}
        Law::Mit | Law::SignSign => {
            z.z_pos += dz;
            z.z_neg = z.z_pos;
        }
        Law::MitDifferential | Law::SignSignDifferential => {
            if is_positive(v_ref) {
                z.z_pos += dz;
            } else {
                z.z_neg += dz;
            }
        }
    }
    Adaptation::Applied(dz)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> Gains {
        Gains {
            kp: 7.0,
            gamma_mit: 200.0,
            gamma_ss: 0.1,
            k_e: 100.0,
            k_v: 100.0,
            k_ff_pos: 26.5,
            k_ff_neg: 14.7,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    const START: FeedforwardState = FeedforwardState {
        z_pos: 20.0,
        z_neg: 10.0,
    };

    #[test]
    fn enumeration_values() {
        assert_eq!(Law::default(), Law::MitDifferential);
        for (k, law) in Law::ALL.into_iter().enumerate() {
            assert_eq!(law.value(), k as i32 + 1);
            assert_eq!(Law::from_value(k as i32 + 1), Some(law));
        }
        assert_eq!(Law::from_value(0), None);
        assert_eq!(Law::from_value(6), None);
    }

    #[test]
    fn fixed_law_switches_gain_on_direction() {
        let g = gains();
        let mut z = START;
        // v_ref = 0.03, e = 0.002: u = 7*0.002 + 26.5*0.03 = 0.014 + 0.795 = 0.809.
        let c = command(Law::Fixed, &g, &z, 0.002, 0.03);
        assert!(close(c.u_fb, 0.014, 1e-15) && close(c.u_ff, 0.795, 1e-15));
        assert!(close(c.u_raw, 0.809, 1e-15));
        // v_ref = -0.03: u_ff = 14.7*(-0.03) = -0.441.
        let c = command(Law::Fixed, &g, &z, 0.002, -0.03);
        assert!(close(c.u_ff, -0.441, 1e-15));
        // No adaptation.
        assert_eq!(
            adapt(Law::Fixed, &g, &mut z, 0.1, 0.03, 1e-3),
            Adaptation::Applied(0.0)
        );
        assert_eq!(z, START);
    }

    #[test]
    fn mit_single_state_one_step() {
        let g = gains();
        let mut z = FeedforwardState {
            z_pos: 20.0,
            z_neg: 20.0,
        };
        // dz = h*gamma*v*e = 1e-3*200*0.03*0.002 = 1.2e-5.
        let a = adapt(Law::Mit, &g, &mut z, 0.002, 0.03, 1e-3);
        assert!(matches!(a, Adaptation::Applied(d) if close(d, 1.2e-5, 1e-18)));
        assert!(close(z.z_pos, 20.000012, 1e-12) && z.z_neg == z.z_pos);
        let c = command(Law::Mit, &g, &z, 0.002, 0.03);
        assert!(close(c.u_raw, 0.014 + 20.000012 * 0.03, 1e-14));
        // Negative direction adapts the same single state: v = -0.03, e = -0.002 -> dz = +1.2e-5.
        adapt(Law::Mit, &g, &mut z, -0.002, -0.03, 1e-3);
        assert!(close(z.z_pos, 20.000024, 1e-12) && z.z_neg == z.z_pos);
        // And the single state is used in the negative direction too.
        let c = command(Law::Mit, &g, &z, -0.002, -0.03);
        assert!(close(c.u_ff, -20.000024 * 0.03, 1e-14));
    }

    #[test]
    fn sign_sign_single_state_one_step() {
        let g = gains();
        let mut z = FeedforwardState {
            z_pos: 20.0,
            z_neg: 20.0,
        };
        // dz = h*gamma*tanh(100*0.03)*tanh(100*0.002) = 1e-3*0.1*tanh(3)*tanh(0.2).
        let expect = 1e-3 * 0.1 * 0.9950547536867305 * 0.197375320224904;
        let a = adapt(Law::SignSign, &g, &mut z, 0.002, 0.03, 1e-3);
        assert!(
            matches!(a, Adaptation::Applied(d) if close(d, expect, 1e-18)),
            "{a:?}"
        );
        assert!(close(z.z_pos, 20.0 + expect, 1e-14) && z.z_neg == z.z_pos);
        // Large error: tanh(k_e e) = tanh(5) ~ 1, the increment is ~ h*gamma*tanh(3).
        let mut z2 = FeedforwardState {
            z_pos: 20.0,
            z_neg: 20.0,
        };
        adapt(Law::SignSign, &g, &mut z2, 0.05, 0.03, 1e-3);
        assert!(close(
            z2.z_pos - 20.0,
            1e-4 * 0.9950547536867305 * 0.9999092042625951,
            1e-14
        ));
    }

    #[test]
    fn mit_differential_adapts_only_the_active_state() {
        let g = gains();
        // v > 0 -> only z_pos: dz = 1e-3*200*0.03*0.002 = 1.2e-5.
        let mut z = START;
        adapt(Law::MitDifferential, &g, &mut z, 0.002, 0.03, 1e-3);
        assert!(close(z.z_pos, 20.000012, 1e-12));
        assert_eq!(z.z_neg, 10.0);
        // u = 7*0.002 + 20.000012*0.03.
        let c = command(Law::MitDifferential, &g, &z, 0.002, 0.03);
        assert!(close(c.u_raw, 0.014 + 0.60000036, 1e-14));
        // v < 0 -> only z_neg: v = -0.02, e = -0.003 -> dz = 1e-3*200*6e-5 = 1.2e-5.
        let mut z = START;
        adapt(Law::MitDifferential, &g, &mut z, -0.003, -0.02, 1e-3);
        assert_eq!(z.z_pos, 20.0);
        assert!(close(z.z_neg, 10.000012, 1e-12));
        let c = command(Law::MitDifferential, &g, &z, -0.003, -0.02);
        assert!(close(c.u_ff, -0.20000024, 1e-14));
        assert!(close(c.u_raw, -0.021 - 0.20000024, 1e-14));
        // v = 0 counts as "otherwise": the negative gain is used (u_ff = 0 anyway) and nothing
        // adapts because the rate is proportional to v.
        let mut z = START;
        assert_eq!(
            adapt(Law::MitDifferential, &g, &mut z, 0.01, 0.0, 1e-3),
            Adaptation::Applied(0.0)
        );
        assert_eq!(z, START);
        assert_eq!(active_gain(Law::MitDifferential, &g, &z, 0.0), 10.0);
        assert_eq!(active_gain(Law::MitDifferential, &g, &z, 1e-12), 20.0);
    }

    #[test]
    fn sign_sign_differential_adapts_only_the_active_state() {
        let g = gains();
        let mut z = START;
        // v = -0.01, e = 0.001: dz = 1e-3*0.1*tanh(-1)*tanh(0.1) < 0, on z_neg only.
        let expect = 1e-3 * 0.1 * (-0.7615941559557649) * 0.09966799462495582;
        adapt(Law::SignSignDifferential, &g, &mut z, 0.001, -0.01, 1e-3);
        assert_eq!(z.z_pos, 20.0);
        assert!(close(z.z_neg, 10.0 + expect, 1e-15), "{}", z.z_neg);
        let mut z = START;
        adapt(Law::SignSignDifferential, &g, &mut z, 0.001, 0.01, 1e-3);
        assert_eq!(z.z_neg, 10.0);
        assert!(close(z.z_pos, 20.0 - expect, 1e-15));
        assert_eq!(active_gain(Law::SignSignDifferential, &g, &z, 0.0), 10.0);
    }

    #[test]
    fn tanh_replaces_sign() {
        let g = gains();
        // Odd in both arguments, bounded by gamma, ~sign for large arguments, 0 at e = 0.
        let r = |e, v| adaptation_rate(Law::SignSignDifferential, &g, e, v);
        assert_eq!(r(0.0, 0.03), 0.0);
        assert_eq!(r(0.01, 0.0), 0.0);
        assert!(close(r(0.002, 0.03), -r(-0.002, 0.03), 1e-18));
        assert!(close(r(0.002, 0.03), -r(0.002, -0.03), 1e-18));
        assert!(close(r(1.0, 1.0), 0.1, 1e-15));
        assert!(r(10.0, 10.0) <= 0.1);
        // Small-argument slope: tanh(k x) ~ k x.
        assert!(close(r(1e-6, 1e-6) / (0.1 * 1e-4 * 1e-4), 1.0, 1e-7));
    }

    #[test]
    fn initial_states() {
        let g = gains();
        let f = initial_state(Law::Fixed, &g, 1.0, 2.0);
        assert_eq!((f.z_pos, f.z_neg), (26.5, 14.7));
        for law in [Law::Mit, Law::SignSign] {
            let s = initial_state(law, &g, 1.0, 2.0);
            assert_eq!((s.z_pos, s.z_neg), (1.0, 1.0));
        }
        for law in [Law::MitDifferential, Law::SignSignDifferential] {
            let s = initial_state(law, &g, 1.0, 2.0);
            assert_eq!((s.z_pos, s.z_neg), (1.0, 2.0));
        }
    }

    #[test]
    fn anti_windup_freezes_only_when_pushing_into_saturation() {
        let g = gains();
        // Retracting (v < 0), plant lags behind: e = -0.2, u = 7*(-0.2) + 10*(-0.03) = -1.7.
        // MIT: dz = h*200*(-0.03)*(-0.2) > 0 -> u_ff more negative -> deeper into saturation.
        let mut z = START;
        let a = adapt(Law::MitDifferential, &g, &mut z, -0.2, -0.03, 1e-3);
        assert!(
            matches!(a, Adaptation::Frozen(d) if close(d, 1.2e-3, 1e-15)),
            "{a:?}"
        );
        assert_eq!(z, START);
        // Saturated the other way (u = 7*0.2 - 0.3 = 1.1 > 1) while the increment (dz < 0)
        // raises u: frozen too.
        let mut z = START;
        let a = adapt(Law::MitDifferential, &g, &mut z, 0.2, -0.03, 1e-3);
        assert!(matches!(a, Adaptation::Frozen(_)), "{a:?}");
        // A huge gain makes u = 0 + 100*(-0.03)*... saturated negative, while the error asks for
        // a smaller |u_ff|: e = 0.01, v = -0.03, z_neg = 100: u = 0.07 - 3.0 = -2.93; dz < 0
        // -> u_ff less negative -> applied.
        let mut z = FeedforwardState {
            z_pos: 20.0,
            z_neg: 100.0,
        };
        let a = adapt(Law::MitDifferential, &g, &mut z, 0.01, -0.03, 1e-3);
        assert!(matches!(a, Adaptation::Applied(d) if d < 0.0), "{a:?}");
        assert!(z.z_neg < 100.0);
        // Unsaturated: applied.
        let mut z = START;
        assert!(matches!(
            adapt(Law::SignSign, &g, &mut z, -0.01, -0.03, 1e-3),
            Adaptation::Applied(d) if d > 0.0
        ));
    }
}
