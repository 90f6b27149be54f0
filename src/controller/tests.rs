//! Model-level tests of [`AdaptiveFeedforward`] (without the FMI machinery).

use super::*;
use fmi::{Access, NoLog};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn init(m: &mut AdaptiveFeedforward, t0: f64) {
    m.initialize(t0, &mut NoLog).expect("initialize");
}

fn step(m: &mut AdaptiveFeedforward, t: f64, h: f64) {
    m.do_step(t, h, &mut NoLog).expect("do_step");
}

#[test]
fn theoretical_gains() {
    let m = AdaptiveFeedforward::default();
    // A = pi*0.15^2/4 = 0.0176715 m2, A_a = pi*(0.15^2-0.1^2)/4 = 0.00981748 m2,
    // Q_max = 40 L/min = 6.66667e-4 m3/s -> 26.507 and 14.726 s/m (plant spec §6.2).
    assert!(close(m.a_piston, 0.017_671_46, 1e-8));
    assert!(close(m.a_annulus, 0.009_817_48, 1e-8));
    assert!(close(m.q_max, 6.666_667e-4, 1e-10));
    assert!(close(m.k_ff_pos, 26.507, 5e-4), "{}", m.k_ff_pos);
    assert!(close(m.k_ff_neg, 14.726, 5e-4), "{}", m.k_ff_neg);
    // Area ratio phi = 0.5556.
    assert!(close(m.k_ff_neg / m.k_ff_pos, 5.0 / 9.0, 1e-12));
}

#[test]
fn calculate_follows_parameters() {
    let mut m = AdaptiveFeedforward::default();
    m.q_max *= 2.0;
    m.calculate();
    assert!(close(m.k_ff_pos, 26.507 / 2.0, 5e-4));
    assert!(close(m.k_ff_neg, 14.726 / 2.0, 5e-4));
}

#[test]
fn sample_zero_at_initialize() {
    let mut m = AdaptiveFeedforward {
        x: 0.50,
        ..Default::default()
    };
    init(&mut m, 0.0);
    // Hold at 0.52: e0 = 0.02, v_ref = 0, z = 0: u = 7*0.02 = 0.14, no increment.
    assert_eq!(m.x_ref, 0.52);
    assert_eq!(m.v_ref, 0.0);
    assert!(close(m.e, 0.02, 1e-15));
    assert!(close(m.u, 0.14, 1e-15));
    assert!(close(m.u_fb, 0.14, 1e-15));
    assert_eq!(m.u_ff, 0.0);
    assert_eq!(m.states(), FeedforwardState::default());
    assert_eq!(m.time(), 0.0);
}

#[test]
fn do_step_gives_the_sample_at_t() {
    let mut m = AdaptiveFeedforward {
        z_ff_pos_start: 20.0,
        z_ff_neg_start: 10.0,
        x: 0.50,
        ..Default::default()
    };
    init(&mut m, 0.0);
    // The first step from t0 repeats sample 0 (no time has passed since it): no increment.
    step(&mut m, 0.0, 1e-3);
    assert_eq!(m.time(), 0.0);
    assert_eq!(
        m.states(),
        FeedforwardState {
            z_pos: 20.0,
            z_neg: 10.0
        }
    );
    // A previous sample at 2.249 s (hold the adaptation there by restoring the states) ...
    step(&mut m, 2.249, 1e-3);
    m.z = FeedforwardState {
        z_pos: 20.0,
        z_neg: 10.0,
    };
    // ... then the sample at 2.25 s: mid retract ramp, v_ref = -0.015,
    // x_ref = 0.52 - 1.875e-3 = 0.518125, e = 0.018125.
    // z_neg += 1e-3*200*(-0.015)*0.018125 = -5.4375e-5 (z_pos unchanged).
    // u = 7*0.018125 + (10 - 5.4375e-5)*(-0.015) = 0.126875 - 0.149999184375 = -0.023124184375.
    step(&mut m, 2.25, 1e-3);
    assert!(close(m.time(), 2.25, 1e-12));
    assert!(close(m.v_ref, -0.015, 1e-12));
    assert!(close(m.x_ref, 0.518125, 1e-12));
    assert!(close(m.e, 0.018125, 1e-12));
    assert_eq!(m.states().z_pos, 20.0);
    assert!(close(m.states().z_neg, 10.0 - 5.4375e-5, 1e-12));
    assert!(close(m.u, -0.023124184375, 1e-12), "u = {}", m.u);
    assert!(close(m.u, m.u_fb + m.u_ff, 1e-15));
}

#[test]
fn generator_time_origin_is_t0() {
    let mut a = AdaptiveFeedforward::default();
    let mut b = AdaptiveFeedforward::default();
    init(&mut a, 0.0);
    init(&mut b, 100.0);
    step(&mut a, 2.25, 0.25);
    step(&mut b, 102.25, 0.25);
    assert_eq!(a.x_ref, b.x_ref);
    assert_eq!(a.v_ref, b.v_ref);
    assert!(close(a.v_ref, -0.015, 1e-12));
}

#[test]
fn external_reference_is_echoed() {
    let mut m = AdaptiveFeedforward {
        external_reference: true,
        law: Law::Fixed,
        x_ref_ext: 0.3,
        v_ref_ext: -0.02,
        x: 0.31,
        ..Default::default()
    };
    init(&mut m, 0.0);
    assert_eq!((m.x_ref, m.v_ref), (0.3, -0.02));
    // e = -0.01, u = 7*(-0.01) + 14.726*(-0.02) = -0.07 - 0.29452 = -0.36452.
    assert!(close(m.e, -0.01, 1e-15));
    assert!(close(m.u, -0.07 + m.k_ff_neg * -0.02, 1e-15));
    assert!(close(m.u, -0.36452, 1e-5));
    // Positive external velocity switches to the piston gain: e = 0.02,
    // u = 0.14 + 26.507*0.02 = 0.67014.
    m.v_ref_ext = 0.02;
    m.x_ref_ext = 0.33;
    step(&mut m, 0.0, 1e-3);
    assert_eq!((m.x_ref, m.v_ref), (0.33, 0.02));
    assert!(close(m.u, 7.0 * 0.02 + m.k_ff_pos * 0.02, 1e-14));
    assert!(close(m.u, 0.67014, 1e-5));
}

#[test]
fn fixed_law_outputs_fixed_gains() {
    let mut m = AdaptiveFeedforward {
        law: Law::Fixed,
        z_ff_pos_start: 3.0,
        ..Default::default()
    };
    init(&mut m, 0.0);
    for k in 0..5000 {
        step(&mut m, k as f64 * 1e-3, 1e-3);
    }
    assert_eq!(m.states().z_pos, m.k_ff_pos);
    assert_eq!(m.states().z_neg, m.k_ff_neg);
}

#[test]
fn single_state_laws_show_one_state_in_both_outputs() {
    for law in [Law::Mit, Law::SignSign] {
        let mut m = AdaptiveFeedforward {
            law,
            z_ff_pos_start: 5.0,
            z_ff_neg_start: 9.0, // ignored by single-state laws
            x: 0.51,             // lag behind the retract: e < 0, v < 0 -> z grows
            ..Default::default()
        };
        init(&mut m, 0.0);
        assert_eq!(m.states().z_neg, 5.0, "{law:?}");
        for k in 0..5000 {
            step(&mut m, k as f64 * 1e-3, 1e-3);
        }
        let z = m.states();
        assert_eq!(z.z_pos, z.z_neg, "{law:?}");
        assert!(z.z_pos != 5.0, "{law:?}: the single state adapted");
    }
}

#[test]
fn deadband_compensation_in_the_model() {
    let mut m = AdaptiveFeedforward {
        deadband_compensation: true,
        x: 0.50,
        ..Default::default()
    };
    init(&mut m, 0.0);
    // raw u = 0.14 -> 0.21 + 0.79*0.14 = 0.3206; u_fb/u_ff stay the raw parts.
    assert!(close(m.u, 0.3206, 1e-12), "u = {}", m.u);
    assert!(close(m.u_fb, 0.14, 1e-15));
    // raw u = -0.07 -> -0.31 + 0.69*(-0.07) = -0.3583.
    m.x = 0.53;
    step(&mut m, 0.0, 1e-3);
    assert!(close(m.u, -0.3583, 1e-12), "u = {}", m.u);
    // Inside the band the valve is closed.
    m.x = 0.52 - 1e-4; // raw u = 7e-4 < 0.001
    step(&mut m, 1e-3, 1e-3);
    assert_eq!(m.u, 0.0);
}

#[test]
fn command_saturates() {
    let mut m = AdaptiveFeedforward {
        x: 0.2, // e = 0.32, raw u = 2.24
        ..Default::default()
    };
    init(&mut m, 0.0);
    assert_eq!(m.u, 1.0);
    assert!(close(m.u_fb, 2.24, 1e-12));
    m.x = 0.9;
    step(&mut m, 0.0, 1e-3);
    assert_eq!(m.u, -1.0);
    m.deadband_compensation = true;
    m.x = 0.95;
    step(&mut m, 1e-3, 1e-3);
    assert_eq!(m.u, -1.0);
}

/// Stuck plant: x stays at 0.52 while the generator runs for 1000 s (28 cycles); the error
/// reaches -0.46 m. The test also integrates, next to the model, the increments a controller
/// without anti-windup would add (the error does not depend on z here, so that sum is exact):
/// for the differential laws it winds up to hundreds of s/m, while the model's states stay below 1/v_max + 10 %, the gain
/// beyond which the feedforward alone saturates the command at cruise speed.
#[test]
fn stuck_plant_keeps_states_bounded() {
    for law in Law::ALL {
        let mut m = AdaptiveFeedforward {
            law,
            ..Default::default()
        };
        init(&mut m, 0.0);
        let g = m.gains;
        let h = 1e-3;
        let n = 1_000_000;
        let mut z_max: f64 = 0.0;
        let mut free = FeedforwardState::default();
        let mut min_e: f64 = 0.0;
        for k in 0..n {
            step(&mut m, k as f64 * h, h);
            let z = m.states();
            z_max = z_max.max(z.z_pos.abs()).max(z.z_neg.abs());
            min_e = min_e.min(m.e);
            let dz = h * laws::adaptation_rate(law, &g, m.e, m.v_ref);
            if law.is_differential() && !laws::is_positive(m.v_ref) {
                free.z_neg += dz;
            } else {
                free.z_pos += dz;
            }
        }
        let z = m.states();
        let free_max = free.z_pos.abs().max(free.z_neg.abs());
        eprintln!("{law:?}: z = {z:?}, max |z| = {z_max}, without anti-windup {free:?}");
        assert!(min_e < -0.45, "{law:?}: the error became large ({min_e})");
        assert!(z_max < 1.1 / 0.03, "{law:?}: |z| reached {z_max}");
        if law != Law::Fixed {
            assert!(
                m.frozen_samples() > 100_000,
                "{law:?}: {}",
                m.frozen_samples()
            );
        }
        // (For the single-state laws the retract and extend increments cancel, so only the
        // differential laws wind up without anti-windup.)
        if law.is_differential() {
            assert!(free_max > 3.0 * z_max, "{law:?}: {free:?}");
        }
    }
}

/// A closed loop with an ideal, load-independent valve-cylinder: x' = u*Q_max/A with
/// A = A_piston for u > 0 and A_annulus otherwise, integrated at 1 ms (Gauss-Seidel, controller
/// first: the controller samples x(t), then the plant moves over [t, t + h) with the held u).
fn ideal_loop(
    m: &mut AdaptiveFeedforward,
    t_end: f64,
    mut each: impl FnMut(f64, &AdaptiveFeedforward),
) {
    let h = 1e-3;
    m.x = 0.52;
    init(m, 0.0);
    let (q, ap, aa) = (m.q_max, m.a_piston, m.a_annulus);
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        step(m, t, h);
        each(t, m);
        let a = if m.u > 0.0 { ap } else { aa };
        m.x += h * m.u * q / a;
    }
}

#[test]
fn fixed_gains_track_an_ideal_plant_almost_exactly() {
    let mut m = AdaptiveFeedforward {
        law: Law::Fixed,
        ..Default::default()
    };
    let mut max_e: f64 = 0.0;
    ideal_loop(&mut m, 60.0, |_, m| max_e = max_e.max(m.e.abs()));
    // The exact feedforward leaves only the sampling error of the ramps, of order h*a*t_ramp
    // = 1e-3*0.06*0.5 = 3e-5 m, far below the mm-errors of a wrong gain.
    assert!(max_e < 1e-4, "max |e| = {max_e}");
}

#[test]
fn mit_differential_converges_on_an_ideal_plant() {
    let mut m = AdaptiveFeedforward::default();
    let period = 2.0 * (0.46 / 0.03 + 0.5 + 2.0);
    let mut max_e_first: f64 = 0.0;
    let mut max_e_last: f64 = 0.0;
    let t_end = 200.0;
    let last_start = t_end - period;
    let mut z_mid = m.states();
    ideal_loop(&mut m, t_end, |t, m| {
        if t <= 2.0 + period {
            max_e_first = max_e_first.max(m.e.abs());
        }
        if t >= last_start {
            max_e_last = max_e_last.max(m.e.abs());
        }
        if (t - 100.0).abs() < 5e-4 {
            z_mid = m.states();
        }
    });
    let z = m.states();
    let (kp, kn) = (m.k_ff_pos, m.k_ff_neg);
    eprintln!("first {max_e_first} last {max_e_last} z_mid {z_mid:?} z {z:?}");
    // States move from 0 towards the theoretical gains without overshooting them ...
    assert!(z_mid.z_pos > 0.0 && z.z_pos > z_mid.z_pos && z.z_pos < kp * 1.05);
    assert!(z_mid.z_neg > 0.0 && z.z_neg > z_mid.z_neg && z.z_neg < kn * 1.05);
    // ... and have covered more than 70 % of the way after 200 s.
    assert!(z.z_pos > 0.7 * kp, "z_pos = {}", z.z_pos);
    assert!(z.z_neg > 0.7 * kn, "z_neg = {}", z.z_neg);
    // The error shrinks.
    assert!(
        max_e_last < 0.3 * max_e_first,
        "{max_e_first} -> {max_e_last}"
    );
}

#[test]
fn sign_sign_differential_moves_towards_theory_on_an_ideal_plant() {
    let mut m = AdaptiveFeedforward {
        law: Law::SignSignDifferential,
        ..Default::default()
    };
    ideal_loop(&mut m, 200.0, |_, _| {});
    let z = m.states();
    eprintln!("ss z {z:?}");
    // Each increment is at most h*gamma_ss = 1e-4 s/m, i.e. at most 0.1 s/m per second of
    // motion; about 44 % of the 200 s are out-stroke and 44 % in-stroke: |z| <= 8.9 s/m.
    assert!(z.z_pos > 1.0 && z.z_pos < 0.1 * 0.45 * 200.0, "{z:?}");
    assert!(z.z_neg > 1.0 && z.z_neg < 0.1 * 0.45 * 200.0, "{z:?}");
}

#[test]
fn state_is_the_whole_struct() {
    // A clone taken mid-run continues exactly like the original (FMU state semantics).
    let mut a = AdaptiveFeedforward::default();
    init(&mut a, 0.0);
    for k in 0..7000 {
        a.x = 0.52 - 1e-6 * k as f64;
        step(&mut a, k as f64 * 1e-3, 1e-3);
    }
    let mut b = a.clone();
    for k in 7000..9000 {
        a.x = 0.5;
        b.x = 0.5;
        step(&mut a, k as f64 * 1e-3, 1e-3);
        step(&mut b, k as f64 * 1e-3, 1e-3);
    }
    assert_eq!(a, b);
    assert!(a.states().z_neg != 0.0);
}

/// Initialization refuses the edited parameters with a message naming every one of `names`.
fn expect_error(names: &[&str], edit: impl FnOnce(&mut AdaptiveFeedforward)) {
    let mut m = AdaptiveFeedforward::default();
    edit(&mut m);
    match m.initialize(0.0, &mut NoLog) {
        Err(ModelError::Error(msg)) => {
            for name in names {
                assert!(
                    msg.contains(&format!("{name} = ")),
                    "{name}: message {msg:?}"
                )
            }
        }
        other => panic!("{names:?}: expected an error, got {other:?}"),
    }
}

/// Each parameter's own range is declared and enforced by the FMI layer (see
/// `tests/models/declarations.rs`); what initialization checks are the relations between parameters.
#[test]
fn parameter_relations_name_the_parameters() {
    assert!(AdaptiveFeedforward::default()
        .initialize(0.0, &mut NoLog)
        .is_ok());
    expect_error(&["A_annulus", "A_piston"], |m| m.a_annulus = m.a_piston);
    expect_error(&["x_lo", "x_hi"], |m| m.x_lo = 0.52);
    expect_error(&["x_lo", "x_hi"], |m| m.x_lo = 0.7);
    // 0.04*A_piston/Q_max = 1.06 > 1 (limit Q_max/A_piston = 0.0377 m/s out).
    expect_error(&["v_max"], |m| m.v_max = 0.04);
    // A smaller valve: 0.03*A_piston/Q_max = 0.03*26.507*40/30 = 1.06 > 1.
    expect_error(&["v_max"], |m| m.q_max = 30.0 / 60000.0);
}

#[test]
fn boundary_parameters_are_accepted() {
    let ok = |edit: fn(&mut AdaptiveFeedforward)| {
        let mut m = AdaptiveFeedforward::default();
        edit(&mut m);
        m.initialize(0.0, &mut NoLog)
    };
    assert!(ok(|m| m.u_db_pos = 0.0).is_ok());
    assert!(ok(|m| m.u_db_pos = 1.0).is_ok());
    assert!(ok(|m| m.u_db_neg = -1.0).is_ok());
    assert!(ok(|m| m.k_e = 0.0).is_ok());
    assert!(ok(|m| m.u_db_neg = 0.0).is_ok());
    assert!(ok(|m| m.t_ramp = 0.0).is_ok());
    assert!(ok(|m| m.kp = 0.0).is_ok());
    // Exactly the valve limit in the out-stroke: u = 1.
    assert!(ok(|m| m.v_max = m.q_max / m.a_piston).is_ok());
    // Triangular profile (stroke shorter than v_max*t_ramp).
    assert!(ok(|m| m.x_lo = m.x_hi - 0.005).is_ok());
}

#[test]
fn do_step_rejects_bad_steps() {
    let mut m = AdaptiveFeedforward::default();
    init(&mut m, 0.0);
    let before = m.clone();
    assert!(matches!(
        m.do_step(0.0, 0.0, &mut NoLog),
        Err(ModelError::Discard(_))
    ));
    assert!(matches!(
        m.do_step(0.0, f64::NAN, &mut NoLog),
        Err(ModelError::Discard(_))
    ));
    assert_eq!(m, before);
}

/// The `ControlLaw` enumeration of the model description is the Rust enum `Law`.
#[test]
fn control_law_enumeration_comes_from_the_enum() {
    let vars = AdaptiveFeedforward::variables();
    let law = vars.iter().find(|v| v.name == "law").unwrap();
    match law.access {
        Access::Enumeration(ty, get, _) => {
            assert_eq!(ty.name, "ControlLaw");
            let items: Vec<&str> = ty.items.iter().map(|i| i.0).collect();
            assert_eq!(
                items,
                [
                    "fixed",
                    "mit",
                    "sign_sign",
                    "mit_differential",
                    "sign_sign_differential"
                ]
            );
            for l in Law::ALL {
                assert_eq!(items[l.value() as usize - 1], l.name());
            }
            assert_eq!(get(&AdaptiveFeedforward::default()), 4);
        }
        _ => panic!("law is not an enumeration"),
    }
}

#[test]
fn model_description_is_derivable() {
    // The FMI layer's own declaration checks (legal causality/variability/initial, units, start
    // within [min, max], ...) accept the declarations.
    let (xml, guid) = fmi::describe::<AdaptiveFeedforward>().expect("valid declarations");
    assert!(guid.starts_with('{') && guid.ends_with('}'));
    for needle in [
        "modelName=\"AdaptiveFeedforward\"",
        "name=\"ControlLaw\"",
        "name=\"mit_differential\"",
        "name=\"k_ff_pos\"",
        "name=\"deadband_compensation\"",
    ] {
        assert!(xml.contains(needle), "{needle} missing");
    }
}

/// 1000 s on the ideal plant: with an exact valve-cylinder model the theoretical gains are the
/// fixed point of the adaptation (zero tracking error at constant speed), so both laws end
/// within 0.5 % of A/Q_max and A_a/Q_max, and the remaining error is far below the first cycle's.
#[test]
fn adaptive_laws_reach_the_theoretical_gains_on_an_ideal_plant() {
    for law in [Law::MitDifferential, Law::SignSignDifferential] {
        let mut m = AdaptiveFeedforward {
            law,
            ..Default::default()
        };
        let (mut sum_first, mut n_first, mut sum_last, mut n_last) = (0.0, 0, 0.0, 0);
        ideal_loop(&mut m, 1000.0, |t, m| {
            if t < 100.0 {
                sum_first += m.e * m.e;
                n_first += 1;
            } else if t >= 800.0 {
                sum_last += m.e * m.e;
                n_last += 1;
            }
        });
        let rms_first = (sum_first / n_first as f64).sqrt();
        let rms_last = (sum_last / n_last as f64).sqrt();
        let z = m.states();
        let dp = z.z_pos / m.k_ff_pos - 1.0;
        let dn = z.z_neg / m.k_ff_neg - 1.0;
        eprintln!("{law:?}: rms 0-100 s {rms_first:e} m, 800-1000 s {rms_last:e} m, z {z:?} ({dp:+.4}, {dn:+.4})");
        assert!(dp.abs() < 0.005 && dn.abs() < 0.005, "{law:?}: {z:?}");
        assert!(
            rms_last < 0.01 * rms_first,
            "{law:?}: {rms_first} -> {rms_last}"
        );
    }
}

/// A sample that is not a finite number answers an error and leaves the model exactly as it
/// was before the step (states, sample time and every output).
#[test]
fn non_finite_sample_is_refused_and_undone() {
    let mut m = AdaptiveFeedforward {
        external_reference: true,
        x_ref_ext: 0.5,
        v_ref_ext: 0.03,
        ..Default::default()
    };
    init(&mut m, 0.0);
    step(&mut m, 0.0, 1e-3);
    step(&mut m, 1e-3, 1e-3);
    // z * v_ref overflows to infinity in the next sample.
    m.z.z_pos = f64::MAX;
    m.v_ref_ext = 10.0;
    let before = m.clone();
    match m.do_step(2e-3, 1e-3, &mut NoLog) {
        Err(ModelError::Error(msg)) => assert!(msg.contains("not a finite number"), "{msg}"),
        other => panic!("expected an error, got {other:?}"),
    }
    assert_eq!(m, before);
}

/// T_s > 0: a single 10 ms step from 2.2 s with T_s = 1 ms takes the 10 samples 2.200 ...
/// 2.209 s in turn (x held), each adapting with Δt = T_s: z_neg grows by
/// Σ T_s·γ·v_ref(t_k)·(x_ref(t_k) − x), computed here from the retract ramp by hand
/// (x_ref = 0.52 − 0.03 (t − 2)², v_ref = −0.06 (t − 2) for 2 <= t <= 2.5).
#[test]
fn a_step_spanning_ten_instants_takes_ten_samples() {
    let mut m = AdaptiveFeedforward {
        t_s: 1e-3,
        z_ff_neg_start: 10.0,
        ..Default::default()
    };
    init(&mut m, 0.0);
    for k in 0..2200 {
        step(&mut m, k as f64 * 1e-3, 1e-3);
    }
    assert_eq!(m.sample_index(), 2199);
    let z0 = m.states().z_neg;
    m.x = 0.519;
    step(&mut m, 2.2, 0.01);
    assert_eq!(m.sample_index(), 2209, "10 samples in one step");
    assert_eq!(m.time(), 2209.0 * 1e-3);
    let mut dz = 0.0;
    for k in 0..10 {
        let t = 2.2 + k as f64 * 1e-3;
        let (x_ref, v_ref) = (0.52 - 0.03 * (t - 2.0).powi(2), -0.06 * (t - 2.0));
        dz += 1e-3 * 200.0 * v_ref * (x_ref - 0.519);
    }
    let z = m.states().z_neg;
    assert!(close(z, z0 + dz, 1e-12), "z_neg = {z}, by hand {}", z0 + dz);
    // One sample with Δt = 10 ms at 2.2 s (what T_s = 0 gives) differs by 4 %.
    let one = 0.01 * 200.0 * (-0.06 * 0.2) * (0.52 - 0.03 * 0.04 - 0.519);
    assert!((dz / one - 1.0).abs() > 0.03, "{dz} vs {one}");
    // The outputs belong to the last sample, 2.209 s.
    assert!(close(m.v_ref, -0.06 * 0.209, 1e-12));
    assert!(close(m.e, 0.52 - 0.03 * 0.209f64.powi(2) - 0.519, 1e-12));
}

/// T_s > 0: steps between instants hold every output; the instant is taken by the step that
/// starts at it, also when the communication point misses it by rounding (either way, within
/// 1e-6 T_s), and only once.
#[test]
fn steps_between_instants_hold_the_outputs() {
    let mut m = AdaptiveFeedforward {
        t_s: 0.01,
        ..Default::default()
    };
    init(&mut m, 0.0);
    for k in 0..2300u64 {
        // lag behind the path, so that every sample changes the outputs
        m.x = 0.52 - 0.015 * (k as f64 * 1e-3 - 2.0).max(0.0);
        let before = m.clone();
        step(&mut m, k as f64 * 1e-3, 1e-3);
        if k.is_multiple_of(10) {
            assert_eq!(m.sample_index(), k / 10, "k = {k}");
            assert_eq!(m.time(), (k / 10) as f64 * 0.01);
            assert_eq!(m.e, m.x_ref - m.x);
        } else {
            assert_eq!(
                (m.u, m.e, m.states()),
                (before.u, before.e, before.states())
            );
            assert_eq!(m.sample_index(), before.sample_index());
        }
    }
    assert!(m.states().z_neg != 0.0);
    // Communication points off the grid by rounding: 2.3 - 1e-12 and 2.31 + 1e-12.
    let (mut a, mut b) = (m.clone(), m.clone());
    step(&mut a, 2.3, 0.01);
    step(&mut b, 2.3 - 1e-12, 0.01 + 1e-12);
    assert_eq!(a.sample_index(), 230);
    assert_eq!(b.sample_index(), 230);
    assert_eq!(a.states(), b.states());
    step(&mut a, 2.31, 0.01);
    step(&mut b, 2.31 + 1e-12, 0.01 - 1e-12);
    assert_eq!((a.sample_index(), b.sample_index()), (231, 231));
}

/// T_s negative or NaN is refused with a message naming T_s; a step that would take more than
/// grid::MAX_SAMPLES_PER_STEP samples is discarded with a message and changes nothing, and a
/// step of exactly that many is taken.
#[test]
fn sample_period_checks_and_the_samples_bound() {
    expect_error(&["T_s"], |m| m.t_s = -1e-3);
    expect_error(&["T_s"], |m| m.t_s = f64::NAN);
    let mut m = AdaptiveFeedforward {
        t_s: 1e-3,
        ..Default::default()
    };
    init(&mut m, 0.0);
    step(&mut m, 0.0, 1e-3);
    let before = m.clone();
    let max = grid::MAX_SAMPLES_PER_STEP;
    match m.do_step(1e-3, (max as f64 + 1.0) * 1e-3, &mut NoLog) {
        Err(ModelError::Discard(msg)) => {
            assert!(
                msg.contains("1000001 samples") && msg.contains("T_s"),
                "{msg}"
            )
        }
        other => panic!("expected a discard, got {other:?}"),
    }
    assert_eq!(m, before);
    step(&mut m, 1e-3, max as f64 * 1e-3);
    assert_eq!(m.sample_index(), max);
    assert!(close(m.time(), max as f64 * 1e-3, 1e-9));
}

/// A restored state whose sample time is not on the grid is refused.
#[test]
fn restored_state_must_be_on_the_grid() {
    let mut m = AdaptiveFeedforward {
        t_s: 1e-3,
        ..Default::default()
    };
    init(&mut m, 0.0);
    step(&mut m, 0.0, 0.005);
    assert!(m.validate_restored(true).is_ok());
    m.k += 1;
    let msg = m.validate_restored(true).unwrap_err();
    assert!(msg.contains("grid"), "{msg}");
}

/// `law_int` (for importers without Enumerations): 0 follows `law`; 1..5 select that law
/// whatever `law` says, sample for sample the same as setting `law`; `law_in_use` reports it.
#[test]
fn law_int_overrides_law_and_law_in_use_reports_it() {
    let run = |law: Law, law_int: i32| {
        let mut m = AdaptiveFeedforward {
            law,
            law_int,
            ..Default::default()
        };
        m.calculate();
        let in_use = m.law_in_use;
        init(&mut m, 0.0);
        let mut us = Vec::new();
        for k in 0..6000 {
            m.x = 0.52 - 0.9 * (0.52 - m.x_ref) + 1e-5 * m.u;
            step(&mut m, k as f64 * 1e-3, 1e-3);
            us.push((m.u, m.states()));
        }
        (in_use, m.law_in_use, us)
    };
    let other = |l: Law| Law::ALL[(l.value() as usize) % Law::ALL.len()];
    for l in Law::ALL {
        let by_law = run(l, 0);
        assert_eq!((by_law.0, by_law.1), (l.value(), l.value()), "{l:?}");
        let by_int = run(other(l), l.value());
        assert_eq!((by_int.0, by_int.1), (l.value(), l.value()), "{l:?}");
        assert_eq!(
            by_int.2,
            by_law.2,
            "{l:?}: law_int = {} differs from law",
            l.value()
        );
        assert_ne!(run(other(l), 0).2, by_law.2, "{l:?}: the laws must differ");
    }
}

/// The descriptions of `law_int` and `law_in_use` list the items of `ControlLaw` as they are.
#[test]
fn law_int_descriptions_list_the_items() {
    let list: Vec<String> = Law::ALL
        .iter()
        .map(|l| format!("{} = {}", l.value(), l.name()))
        .collect();
    let list = list.join(", ");
    let vars = AdaptiveFeedforward::variables();
    for name in ["law_int", "law_in_use"] {
        let v = vars.iter().find(|v| v.name == name).unwrap();
        assert!(
            v.description.ends_with(&list),
            "{name}: {} does not end with {list}",
            v.description
        );
    }
    let v = vars.iter().find(|v| v.name == "law_int").unwrap();
    assert_eq!((v.min, v.max), (Some(0.0), Some(Law::ALL.len() as f64)));
}
