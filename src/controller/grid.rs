//! The sample grid of a controller with a sample period `T_s > 0`.
//!
//! The sample instants are `t_k = t0 + k·T_s` (k = 0, 1, 2, ...; computed from the integer `k`,
//! never by accumulation, so that they do not drift over a day). Sample 0 is taken at
//! initialization. A step `DoStep(t, h)` takes, in order, every instant not taken yet with
//! `t_k < t + h − tol`, with `tol = GRID_TOLERANCE·T_s`: the instants in `[t, t + h)`, where a
//! communication point within `tol` of an instant counts as being at it. So an instant is taken
//! by the step that starts at it (or within `tol` of it), or, if no communication point falls on
//! it, by the step whose interval contains it; a step that contains no instant takes none and
//! holds the outputs.

use super::{AdaptiveFeedforward, FeedforwardState};
use fmi::{num, ModelError};

/// The most samples one DoStep may take (a 1000 s step at `T_s` = 1 ms). A step that would take
/// more answers Discard before taking any, so no step, whatever a forged FMU state holds, keeps
/// DoStep busy for longer than about 10^6 samples (some 20 ms of computing).
pub const MAX_SAMPLES_PER_STEP: u64 = 1_000_000;

/// A communication point within `GRID_TOLERANCE·T_s` of a sample instant counts as being at it.
pub const GRID_TOLERANCE: f64 = 1e-6;

/// Instant `k` of the grid `t0 + k·T_s`.
pub fn instant(t0: f64, t_s: f64, k: u64) -> f64 {
    t0 + k as f64 * t_s
}

/// The number of instants after `k_last` that a step ending at `end` takes: those with
/// `t_k < end − GRID_TOLERANCE·T_s`. The result may be astronomically large (a f64, so that it
/// can be compared with [`MAX_SAMPLES_PER_STEP`] before anything is computed); at most two
/// comparisons with exact instants correct the rounding of the division.
pub fn new_samples(t0: f64, t_s: f64, k_last: u64, end: f64) -> f64 {
    let limit = end - GRID_TOLERANCE * t_s;
    let estimate = ((limit - t0) / t_s).ceil() - 1.0;
    if estimate.is_nan() {
        return 0.0;
    }
    if estimate >= k_last as f64 + 2.0 * MAX_SAMPLES_PER_STEP as f64 {
        return estimate - k_last as f64;
    }
    let mut k = estimate.max(k_last as f64) as u64;
    while instant(t0, t_s, k + 1) < limit {
        k += 1;
    }
    while k > k_last && instant(t0, t_s, k) >= limit {
        k -= 1;
    }
    (k - k_last) as f64
}

/// What a step changes: states, anti-windup count, sample time and index, outputs.
type UndoPoint = (FeedforwardState, u64, f64, u64, [f64; 6]);

impl AdaptiveFeedforward {
    pub(super) fn before_previous(t: f64, previous: f64) -> ModelError {
        ModelError::Error(format!(
            "sample time {} s is before the previous sample {} s",
            num(t),
            num(previous)
        ))
    }

    pub(super) fn undo_point(&self) -> UndoPoint {
        (
            self.z,
            self.frozen_samples,
            self.time,
            self.k,
            self.outputs(),
        )
    }

    /// Ok if every output of the step's last sample is finite; otherwise restore `previous`.
    pub(super) fn finite_or_undo(&mut self, previous: UndoPoint, t: f64) -> Result<(), ModelError> {
        if self.outputs_finite() {
            return Ok(());
        }
        let outputs;
        (self.z, self.frozen_samples, self.time, self.k, outputs) = previous;
        [self.u, self.x_ref, self.v_ref, self.e, self.u_ff, self.u_fb] = outputs;
        Err(ModelError::Error(format!(
            "the sample at t = {} s is not a finite number (check the gains and the reference); state kept",
            num(t)
        )))
    }

    /// `do_step` with `T_s > 0`: the samples of the grid in `[t, t + h)` (see [`grid`]), in
    /// order, with the inputs held and `Δt = T_s`; none if the step falls between two instants.
    pub(super) fn step_on_grid(&mut self, t: f64, h: f64) -> Result<(), ModelError> {
        let tol = GRID_TOLERANCE * self.t_s;
        if t < self.time - tol {
            return Err(Self::before_previous(t, self.time));
        }
        let n = new_samples(self.t_start, self.t_s, self.k, t + h);
        if n > MAX_SAMPLES_PER_STEP as f64 {
            return Err(ModelError::Discard(format!(
                "communication step h = {} s at t = {} s would take {} samples of T_s = {} s \
                 (at most {} per step); use communication steps of at most {} s",
                num(h),
                num(t),
                num(n),
                num(self.t_s),
                MAX_SAMPLES_PER_STEP,
                num(MAX_SAMPLES_PER_STEP as f64 * self.t_s)
            )));
        }
        let previous = self.undo_point();
        if t <= self.time + tol {
            // The step starts at the current sample's instant (the first step from t0): that
            // sample again with the current inputs, without adaptation, as with T_s = 0.
            self.sample(self.time, None);
        }
        for _ in 0..n as u64 {
            self.k += 1;
            let t_k = instant(self.t_start, self.t_s, self.k);
            self.sample(t_k, Some(self.t_s));
            if !self.outputs_finite() {
                break;
            }
        }
        self.finite_or_undo(previous, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_in_a_step() {
        // T_s = 10 ms from t0 = 0: the 1 ms step [0.029, 0.03) takes none, [0.03, 0.031) takes
        // t_3 = 0.03, also when the communication point misses it by rounding either way.
        let n = |k_last, end| new_samples(0.0, 0.01, k_last, end);
        assert_eq!(n(2, 0.03), 0.0);
        assert_eq!(n(2, 0.03 + 1e-12), 0.0);
        assert_eq!(n(2, 0.03 - 1e-12), 0.0);
        assert_eq!(n(2, 0.031), 1.0);
        assert_eq!(n(3, 0.031), 0.0);
        // 30 * 0.001 (0.030000000000000002) as the communication point
        assert_eq!(n(2, 29.0 * 0.001 + 0.001), 0.0);
        assert_eq!(n(2, 30.0 * 0.001 + 0.001), 1.0);
        // A 10 ms step with T_s = 1 ms from t = 2.2 takes the 10 instants 2.2 ... 2.209.
        assert_eq!(new_samples(0.0, 1e-3, 2199, 2.2 + 0.01), 10.0);
        // A step just past an instant (more than the tolerance) takes it.
        assert_eq!(n(2, 0.03 + 2e-8), 1.0);
        // Huge steps are counted, not looped over.
        assert!(new_samples(0.0, 1e-6, 0, 1e9) > 0.99e15);
        // No instant is taken twice, whatever the end.
        assert_eq!(n(100, 0.5), 0.0);
    }
}
