//! Valve deadband compensation, paper Eq. 28.
//!
//! ```text
//!        | u⁺ + (1 − u⁺)·u   if u >  ũ
//! û  =   | u⁻ + (1 + u⁻)·u   if u < −ũ
//!        | 0                 otherwise
//! ```
//!
//! `u_pos` = u⁺ ∈ [0, 1), `u_neg` = u⁻ ∈ (−1, 0], `band` = ũ ≥ 0. The map sends u = 1 to 1 and
//! u = −1 to −1 and is increasing outside the band, so `û > 1 ⇔ u > 1` and `û < −1 ⇔ u < −1`:
//! saturation of the compensated command happens exactly when the raw command saturates.

/// Eq. 28: the compensated command for the raw command `u`.
pub fn compensate(u: f64, u_pos: f64, u_neg: f64, band: f64) -> f64 {
    if u > band {
        u_pos + (1.0 - u_pos) * u
    } else if u < -band {
        u_neg + (1.0 + u_neg) * u
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::compensate;

    const P: f64 = 0.21;
    const N: f64 = -0.31;
    const B: f64 = 0.001;

    #[test]
    fn hand_computed_values() {
        // 0.21 + 0.79*0.5 = 0.605
        assert!((compensate(0.5, P, N, B) - 0.605).abs() < 1e-15);
        // -0.31 + 0.69*(-0.5) = -0.655
        assert!((compensate(-0.5, P, N, B) + 0.655).abs() < 1e-15);
        // Full scale maps to full scale.
        assert!((compensate(1.0, P, N, B) - 1.0).abs() < 1e-15);
        assert!((compensate(-1.0, P, N, B) + 1.0).abs() < 1e-15);
    }

    #[test]
    fn band_and_its_boundaries() {
        assert_eq!(compensate(0.0, P, N, B), 0.0);
        assert_eq!(compensate(0.0009, P, N, B), 0.0);
        assert_eq!(compensate(-0.0009, P, N, B), 0.0);
        // Exactly at ±ũ: "otherwise" branch, valve stays closed.
        assert_eq!(compensate(B, P, N, B), 0.0);
        assert_eq!(compensate(-B, P, N, B), 0.0);
        // Just outside the band the command jumps to the deadband edge.
        let up = compensate(0.0011, P, N, B);
        assert!((up - (0.21 + 0.79 * 0.0011)).abs() < 1e-15);
        assert!(up > 0.21);
        let dn = compensate(-0.0011, P, N, B);
        assert!((dn - (-0.31 - 0.69 * 0.0011)).abs() < 1e-15);
        assert!(dn < -0.31);
    }

    #[test]
    fn zero_deadband_is_identity_outside_band() {
        for &u in &[-1.0, -0.3, 0.002, 0.7, 1.0] {
            assert_eq!(compensate(u, 0.0, 0.0, B), u);
        }
    }

    #[test]
    fn saturates_exactly_when_raw_command_does() {
        for i in -300..=300 {
            // Offset by half a grid step so that no sample sits exactly on ±1.
            let u = (i as f64 + 0.5) * 0.01;
            let c = compensate(u, P, N, B);
            assert_eq!(c > 1.0, u > 1.0, "u = {u}");
            assert_eq!(c < -1.0, u < -1.0, "u = {u}");
        }
    }
}
