//! The most work one call of the plant can do (issue 27): a DoStep takes
//! `substeps(h, h_int) = max(1, ceil(h/h_int - 1e-9))` Runge-Kutta substeps of 4 right-hand-side
//! evaluations each, at most `MAX_SUBSTEPS` (1e8), checked before any work; each evaluation
//! solves the pressure compensator with at most `compensator::MAX_ITERATIONS` (40) Halley
//! iterations per meter-in path.

use fmi::{Model, ModelError, NoLog};
use knuckle::plant::compensator::{compensator, PcHint, MAX_ITERATIONS};
use knuckle::plant::params::H_INT_DEFAULT;
use knuckle::plant::{substeps, KnuckleCylinder, MAX_SUBSTEPS};

#[test]
fn substep_count_and_the_largest_step() {
    // h = n h_int (as rounded) takes n substeps, a step between takes the next integer
    for n in 1..=3000 {
        assert_eq!(
            substeps(n as f64 * H_INT_DEFAULT, H_INT_DEFAULT),
            n as f64,
            "n = {n}"
        );
    }
    assert_eq!(substeps(1e-3, H_INT_DEFAULT), 3.0);
    assert_eq!(substeps(6e-4, H_INT_DEFAULT), 2.0);
    assert_eq!(substeps(1e-9, H_INT_DEFAULT), 1.0);
    for h_int in [1e-6, H_INT_DEFAULT, 1e-3] {
        // the largest step accepted takes exactly MAX_SUBSTEPS substeps ...
        let h_max = MAX_SUBSTEPS * h_int;
        assert_eq!(substeps(h_max, h_int), MAX_SUBSTEPS, "h_int = {h_int}");
        // ... one substep more is discarded before any work, the state unchanged
        let mut m = KnuckleCylinder::default();
        m.p.h_int = h_int;
        m.initialize(0.0, &mut NoLog).unwrap();
        let before = m.clone();
        let h = h_max * (1.0 + 1e-8);
        assert_eq!(substeps(h, h_int), MAX_SUBSTEPS + 1.0);
        match m.do_step(0.0, h, &mut NoLog) {
            Err(ModelError::Discard(msg)) => {
                assert!(msg.contains("100000001 substeps"), "{msg}")
            }
            other => panic!("h_int = {h_int}: expected a discard, got {other:?}"),
        }
        assert_eq!(m.state(), before.state());
        assert_eq!(m.out, before.out);
    }
}

/// xorshift64*, for a reproducible sweep.
fn rng(state: &mut u64) -> f64 {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
}

/// Over the declared parameter ranges (p_set 1e3-1e8 Pa, dp_pc up to p_set, k_pc 1e-10-1e-2),
/// supply-to-load drops from 1 Pa to 1e9 Pa, valve coefficients over eleven decades, cold and
/// perturbed warm starts: no solve takes more than MAX_ITERATIONS, every root is finite and in
/// its bracket. Prints the most iterations seen.
#[test]
fn compensator_iterations_stay_within_the_bound() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let (mut worst, mut solves) = (0u32, 0usize);
    let mut hist = [0usize; 41];
    let log_uniform = |s: &mut u64, lo: f64, hi: f64| (lo.ln() + rng(s) * (hi / lo).ln()).exp();
    for _ in 0..200_000 {
        let p_set = log_uniform(&mut state, 1e3, 1e8);
        let dp_pc = p_set * log_uniform(&mut state, 1e-3, 1.0);
        let k_pc = log_uniform(&mut state, 1e-10, 1e-2);
        let ps_rel = log_uniform(&mut state, 1.0, 1e9);
        let kv = log_uniform(&mut state, 1e-14, 1e-3);
        let cold = compensator(ps_rel, kv, p_set, dp_pc, k_pc * k_pc, PcHint::NONE);
        let mut hints = vec![PcHint::NONE];
        if cold.hint.s > 0.0 {
            let f = 1.0 + (rng(&mut state) - 0.5) * 0.2;
            hints.push(PcHint {
                s: cold.hint.s * f,
                g: cold.hint.g * (1.0 + (rng(&mut state) - 0.5)),
            });
        }
        for hint in hints {
            let s = compensator(ps_rel, kv, p_set, dp_pc, k_pc * k_pc, hint);
            solves += 1;
            assert!(s.iters <= MAX_ITERATIONS);
            hist[s.iters as usize] += 1;
            worst = worst.max(s.iters);
            assert!(
                s.dp_meter.is_finite() && s.q.is_finite() && s.u_pc.is_finite(),
                "p_set {p_set} dp_pc {dp_pc} k_pc {k_pc} ps_rel {ps_rel} kv {kv}: {s:?}"
            );
            assert!(
                s.dp_meter >= 0.0 && s.dp_meter <= p_set.max(ps_rel) * (1.0 + 1e-12),
                "p_set {p_set} ps_rel {ps_rel}: dp_meter {}",
                s.dp_meter
            );
        }
    }
    let shown: Vec<String> = hist
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(k, n)| format!("{k}: {n}"))
        .collect();
    println!(
        "compensator: {solves} solves, at most {worst} iterations (bound {MAX_ITERATIONS}); iterations: {}",
        shown.join(", ")
    );
}
