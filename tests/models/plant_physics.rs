//! Checkable physical facts of `plant-model.md` §8 on the Rust plant model (no C).
//! Run with `cargo test --release` (the horizons are tuned for release speed).

use fmi::{Model, NoLog};
use knuckle::plant::compensator::{compensator, PcHint};
use knuckle::plant::rhs::{self, Eval};
use knuckle::plant::KnuckleCylinder;

#[path = "support/dissipation.rs"]
mod dissipation;
#[path = "support/scenario.rs"]
mod scenario;
use scenario::{run_closed_loop, FixedGain, Path, Segment};

fn plant_at(x0: f64) -> KnuckleCylinder {
    let mut m = KnuckleCylinder::default();
    m.p.x0 = x0;
    m.initialize(0.0, &mut NoLog).unwrap();
    m
}

/// Step the plant for `t_end` seconds at `dt`, calling `f(t, plant, diagnostics)` after each step.
fn run(
    m: &mut KnuckleCylinder,
    t_end: f64,
    dt: f64,
    mut f: impl FnMut(f64, &KnuckleCylinder, &Eval),
) {
    let n = (t_end / dt).round() as usize;
    let t0 = m.time();
    for i in 0..n {
        m.do_step(t0 + i as f64 * dt, dt, &mut NoLog).unwrap();
        let e = m.diagnostics();
        f(m.time(), m, &e);
    }
}

// ---------------------------------------------------------------------------------------- §8.1
#[test]
fn holding_no_drift_100s() {
    for x0 in [0.52, 0.06] {
        let mut m = plant_at(x0);
        let (pa0, pb0) = (m.out.p_a2, m.out.p_b2);
        let (mut dx, mut dp, mut cbv) = (0.0f64, 0.0f64, 0.0f64);
        run(&mut m, 100.0, 0.01, |_, m, _| {
            dx = dx.max((m.out.x - x0).abs());
            dp = dp
                .max((m.out.p_a2 - pa0).abs())
                .max((m.out.p_b2 - pb0).abs());
            cbv = cbv.max(m.out.u_a).max(m.out.u_b);
        });
        assert!(dx < 1e-6, "x0 = {x0}: drift {dx} m");
        assert!(dp < 1.0, "x0 = {x0}: pressure change {dp} Pa");
        assert_eq!(cbv, 0.0, "x0 = {x0}: CBV opened");
    }
}

// ------------------------------------------------------------------------------------ §8.2, 8.3
/// Open loop at constant u from x0; returns (mean, min, max) of v over the x window after 2 s.
fn open_loop_speed(x0: f64, u: f64, x_lo: f64, x_hi: f64) -> (f64, f64, f64) {
    let mut m = plant_at(x0);
    m.inp.u = u;
    let (mut sum, mut n, mut vmin, mut vmax) = (0.0, 0usize, f64::MAX, f64::MIN);
    let mut t = 0.0;
    while t < 60.0 {
        m.do_step(t, 0.01, &mut NoLog).unwrap();
        t += 0.01;
        let (x, v) = (m.out.x, m.out.v);
        if t > 2.0 && x >= x_lo && x <= x_hi {
            sum += v;
            n += 1;
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
        if (u > 0.0 && x > x_hi + 0.01) || (u < 0.0 && x < x_lo - 0.01) {
            break;
        }
    }
    assert!(n > 100, "too few samples in the window");
    (sum / n as f64, vmin, vmax)
}

#[test]
fn load_independence_and_area_ratio() {
    let m = KnuckleCylinder::default();
    let d = m.p.derived();
    let droop_lo = (1.0 - m.p.dp_pc / m.p.p_set).sqrt();
    // Extension across the gravity flip (x = 0.292 m): resistive -> ... assistive loads.
    // Window from x = 0.22: the start from rest at 0.05 excites a lightly damped ~0.8 Hz
    // CBV-b/compensator mode (overrunning load) that needs ~8 s to decay (reference: ~2 s).
    let (v_out, lo, hi) = open_loop_speed(0.05, 0.5, 0.22, 0.56);
    let v_nom_out = 0.5 * m.p.q_max / d.a;
    println!("out: mean {v_out:.6} min {lo:.6} max {hi:.6} nominal {v_nom_out:.6}");
    assert!(
        v_out < v_nom_out && v_out > droop_lo * v_nom_out,
        "v_out = {v_out}"
    );
    // the compensator droop of ~0.3 bar gives a 1.5-3 % deficit
    let deficit_out = 1.0 - v_out / v_nom_out;
    assert!(
        deficit_out > 0.005 && deficit_out < 0.04,
        "deficit {deficit_out}"
    );
    assert!((hi - lo) / v_out < 0.01, "spread out {}", (hi - lo) / v_out);

    // Retraction from rest at 0.56 rings at the ~9 Hz hydraulic resonance for ~4 s (to x = 0.41).
    let (v_in, lo, hi) = open_loop_speed(0.56, -0.5, 0.10, 0.40);
    let v_nom_in = -0.5 * m.p.q_max / d.a_a;
    println!("in: mean {v_in:.6} min {lo:.6} max {hi:.6} nominal {v_nom_in:.6}");
    assert!(
        v_in > v_nom_in && v_in < droop_lo * v_nom_in,
        "v_in = {v_in}"
    );
    let deficit_in = 1.0 - v_in / v_nom_in;
    assert!(
        deficit_in > 0.005 && deficit_in < 0.04,
        "deficit {deficit_in}"
    );
    assert!(
        (hi - lo) / v_in.abs() < 0.01,
        "spread in {}",
        (hi - lo) / v_in.abs()
    );

    // §8.3: for equal |u|, v_in / v_out = A / A_a = 1.80 (+-2 %)
    let ratio = v_in.abs() / v_out;
    println!("ratio {ratio:.4} (A/A_a = {:.4})", d.a / d.a_a);
    assert!((ratio / 1.80 - 1.0).abs() < 0.02, "ratio {ratio}");
}

// ---------------------------------------------------------------------------------------- §8.4
#[test]
fn compensator_solution_is_the_root() {
    let (p_set, dp_pc, k_pc): (f64, f64, f64) = (10e5, 3e5, 1e-6);
    let k_pa = (40e-3 / 60.0) / p_set.sqrt();
    let g = |ps_rel: f64, kv: f64, d: f64| {
        let u_pc = ((p_set - d) / dp_pc).clamp(0.0, 1.0);
        k_pc * u_pc * (ps_rel - d).max(0.0).sqrt() - kv * d.max(0.0).sqrt()
    };
    for &ps_rel in &[
        0.5e5, 3e5, 9e5, 10.5e5, 11e5, 13e5, 20e5, 60e5, 150e5, 199e5, 400e5,
    ] {
        for &uf in &[1e-6, 1e-3, 0.05, 0.3, 0.5, 0.8, 1.0, 1.2] {
            let kv = k_pa * uf;
            let s = compensator(ps_rel, kv, p_set, dp_pc, k_pc * k_pc, PcHint::NONE);
            // reference root by 200-step bisection of g on [0, min(ps_rel, p_set)]
            let (mut a, mut b) = (0.0, ps_rel.min(p_set));
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if g(ps_rel, kv, mid) > 0.0 {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            let d_ref = 0.5 * (a + b);
            assert!(
                (s.dp_meter - d_ref).abs() < 1e-3,
                "ps_rel {ps_rel} uf {uf}: d {} vs bisection {d_ref}",
                s.dp_meter
            );
            assert!((s.q - kv * d_ref.sqrt()).abs() <= 1e-9 * s.q.max(1e-12));
            // warm start from a perturbed hint gives the same root
            if s.hint.s > 0.0 {
                let (s0, g0) = (s.hint.s, s.hint.g);
                for hint in [
                    PcHint {
                        s: s0 * 0.999,
                        g: g0,
                    },
                    PcHint {
                        s: s0 * 1.001,
                        g: g0,
                    },
                    PcHint {
                        s: s0 * (1.0 + 1e-9),
                        g: g0,
                    },
                    PcHint {
                        s: s0 * (1.0 - 1e-9),
                        g: g0 * 1.5,
                    },
                    PcHint {
                        s: s0,
                        g: g0 * 1.0005,
                    },
                    PcHint {
                        s: (p_set - 0.999 * dp_pc).sqrt(),
                        g: g0,
                    },
                ] {
                    let s2 = compensator(ps_rel, kv, p_set, dp_pc, k_pc * k_pc, hint);
                    assert!(
                        (s2.dp_meter - s.dp_meter).abs() < 1e-4,
                        "ps_rel {ps_rel} uf {uf} hint {hint:?}: {} vs {}",
                        s2.dp_meter,
                        s.dp_meter
                    );
                }
            }
            // §8.4 bound whenever p_s > p_load + p_set and the fully open compensator can pass
            // the demand at the lower end of the band (always so for |u_f| <= 1, K = 1 once
            // p_s - p_load > 10.1 bar; u_f = 1.2 at 10.5-11 bar is the exception)
            let d_lo = p_set - dp_pc;
            if ps_rel > p_set && k_pc * k_pc * (ps_rel - d_lo) >= kv * kv * d_lo {
                assert!(s.dp_meter >= p_set - dp_pc - 1e-6 && s.dp_meter <= p_set + 1e-6);
            }
        }
    }
    // special cases of §4.5
    let s = compensator(-1e5, k_pa, p_set, dp_pc, k_pc * k_pc, PcHint::NONE);
    assert_eq!(s.q, 0.0);
    let s = compensator(50e5, 0.0, p_set, dp_pc, k_pc * k_pc, PcHint::NONE);
    assert_eq!((s.q, s.dp_meter), (0.0, p_set));
}

/// Initialise `m` and run the nominal closed loop (fixed gain, §6.1 path) for `t_end` s at 1 ms.
fn nominal_loop(
    m: &mut KnuckleCylinder,
    t_end: f64,
    mut f: impl FnMut(f64, &KnuckleCylinder, &Eval),
) {
    let path = Path::default();
    let ctrl = FixedGain::nominal(m);
    m.initialize(0.0, &mut NoLog).unwrap();
    run_closed_loop(m, &path, &ctrl, t_end, 1e-3, |s, m| {
        f(s.t, m, &m.diagnostics())
    })
    .unwrap();
}

#[test]
fn compensator_bound_no_cavitation_and_dissipation_in_closed_loop() {
    let mut m = KnuckleCylinder::default();
    let (p_set, dp_pc, p_s) = (m.p.p_set, m.p.dp_pc, m.inp.p_s);
    let (mut n_reg, mut p_chamber_min, mut p_line_min) = (0usize, f64::MAX, f64::MAX);
    let mut worst_orifice_power = 0.0f64;
    nominal_loop(&mut m, 40.0, |_, m, e| {
        if e.u_f != 0.0 && p_s > e.p_load + p_set {
            n_reg += 1;
            let d = e.p_p - e.p_load;
            assert!(
                d >= p_set - dp_pc - 1e-3 && d <= p_set + 1e-3,
                "metering dp {d}"
            );
        }
        p_chamber_min = p_chamber_min.min(m.out.p_a2).min(m.out.p_b2);
        p_line_min = p_line_min.min(m.out.p_a1).min(m.out.p_b1);
        // §8.11: every orifice dissipates: dp * Q >= 0
        let powers = dissipation::powers(m, e).map(|(_, pw)| pw);
        for pw in powers {
            worst_orifice_power = worst_orifice_power.min(pw);
        }
    });
    println!("regulating samples {n_reg}, min chamber p {p_chamber_min:.0} Pa, min line p {p_line_min:.0} Pa");
    assert!(n_reg > 20_000, "compensator rarely active: {n_reg}");
    // §8.5: reference minimum 5 bar
    assert!(
        p_chamber_min > 1e5,
        "chamber pressure fell to {p_chamber_min} Pa"
    );
    assert!(p_line_min >= m.p.p_min);
    assert!(
        worst_orifice_power >= 0.0,
        "an orifice generated power: {worst_orifice_power} W"
    );
}

// ---------------------------------------------------------------------------------------- §8.6
/// Ramp M_ext (so that p_A2 would reach `p_target` statically) over 1 s from the x0 = 0.52
/// equilibrium; returns (x(3 s), x(10 s), max u_a).
fn relief_run(p_target: f64) -> (f64, f64, f64) {
    let mut m = plant_at(0.52);
    let d = m.p.derived();
    let m_ext = -m.out.h * (p_target * d.a - m.p.p_hold0 * d.a_a) - m.out.m_g;
    let (mut x3, mut ua_max) = (0.0, 0.0f64);
    let dt = 0.001;
    for i in 0..10_000 {
        let t = i as f64 * dt;
        m.inp.m_ext = m_ext * (t / 1.0).min(1.0);
        m.do_step(t, dt, &mut NoLog).unwrap();
        ua_max = ua_max.max(m.out.u_a);
        if i + 1 == 3000 {
            x3 = m.out.x;
        }
    }
    (x3, m.out.x, ua_max)
}

#[test]
fn cbv_relieves_only_above_crack_pressure() {
    let p_cr = KnuckleCylinder::default().p.p_cr_a;
    let (x3, x10, ua) = relief_run(0.8 * p_cr);
    println!("below crack: x3 {x3:.6} x10 {x10:.6} u_a {ua}");
    assert_eq!(ua, 0.0);
    assert!((x10 - x3).abs() < 1e-6, "moved {} m below crack", x10 - x3);
    let (x3, x10, ua) = relief_run(1.1 * p_cr);
    println!("above crack: x3 {x3:.6} x10 {x10:.6} u_a {ua}");
    assert!(ua > 0.0);
    assert!(x10 - x3 < -1e-3, "did not yield: {} m", x10 - x3);
}

// ---------------------------------------------------------------------------------------- §8.7
#[test]
fn no_free_fall_without_supply() {
    for x0 in [0.52, 0.06] {
        for u in [1.0, -1.0, 0.3] {
            let mut m = plant_at(x0);
            m.inp.p_s = 0.0;
            m.inp.u = u;
            let mut dx = 0.0f64;
            run(&mut m, 10.0, 0.01, |_, m, _| {
                dx = dx.max((m.out.x - x0).abs())
            });
            assert!(dx < 1e-6, "x0 {x0}, u {u}: dropped {dx} m");
            assert_eq!(m.out.u_a + m.out.u_b, 0.0);
        }
    }
}

// ---------------------------------------------------------------------------------------- §8.8
#[test]
fn gravity_flip_and_static_table() {
    // (x, beta deg, h, M_g kN m, F_cyl kN) from the §4.1 table
    let table = [
        (0.000, -134.5, 0.311, 9.37, -30.1),
        (0.060, -124.2, 0.356, 7.52, -21.1),
        (0.150, -110.5, 0.391, 4.68, -12.0),
        (0.292, -90.0, 0.396, 0.0, 0.0),
        (0.400, -73.9, 0.367, -3.71, 10.1),
        (0.520, -53.4, 0.298, -7.98, 26.8),
        (0.600, -35.7, 0.220, -10.85, 49.4),
    ];
    for (x, beta, h, mg, f) in table {
        let m = plant_at(x);
        let d = m.p.derived();
        assert!((m.out.beta.to_degrees() - beta).abs() < 0.1, "beta at {x}");
        assert!((m.out.h - h).abs() < 0.001, "h at {x}");
        assert!(
            (m.out.m_g * 1e-3 - mg).abs() < 0.02,
            "M_g at {x}: {}",
            m.out.m_g
        );
        let f_stat = -m.out.m_g / m.out.h;
        assert!((f_stat * 1e-3 - f).abs() < 0.15, "F_stat at {x}: {f_stat}");
        // the equilibrium carries exactly F_stat
        let f_hyd = m.out.p_a2 * d.a - m.out.p_b2 * d.a_a;
        assert!((f_hyd - f_stat).abs() < 1e-6 * f_stat.abs().max(1.0));
        // holding side: rod below the flip, piston above it
        if x < 0.28 {
            assert!(m.out.p_b2 > m.out.p_a2, "rod side must hold at {x}");
        } else if x > 0.30 {
            assert!(m.out.p_a2 > m.out.p_b2, "piston side must hold at {x}");
        }
    }
    // the table's holding pressures (other side at 0): 31 bar rod side at x = 0, 18 bar piston
    // side at x = 0.52
    let d = KnuckleCylinder::default().p.derived();
    let m = plant_at(0.0);
    assert!(((-m.out.m_g / m.out.h).abs() / d.a_a * 1e-5 - 30.7).abs() < 0.5);
    let m = plant_at(0.52);
    assert!(((-m.out.m_g / m.out.h) / d.a * 1e-5 - 15.1).abs() < 0.5);
    // §4.10: p_A2,0 = 17.9 bar with p_B2,0 = 5 bar
    assert!(
        (m.out.p_a2 * 1e-5 - 17.9).abs() < 0.05,
        "p_A2,0 = {}",
        m.out.p_a2
    );
    assert_eq!(m.out.p_b2, 5e5);
}

// ---------------------------------------------------------------------------------------- §8.9
#[test]
fn kinematics() {
    let m = plant_at(0.3);
    let p = m.p;
    let geo = m.consts().geo;
    let inp = m.inp.sanitised();
    // §4.1 forward kinematics from the parameters (trig form), independent of the library's
    // precomputed constants
    let alpha_bw = p.theta1 + p.alpha_b;
    let phi = |beta: f64| beta + p.gamma_r - alpha_bw;
    let length =
        |beta: f64| (p.r_b * p.r_b + p.r_r * p.r_r - 2.0 * p.r_b * p.r_r * phi(beta).cos()).sqrt();
    let arm = |beta: f64| p.r_b * p.r_r * phi(beta).sin() / length(beta);
    // vector form: R = r_r (cos(beta + gamma_R), sin(beta + gamma_R)), n = (R - B)/|R - B|,
    // h = R_x n_y - R_y n_x (torque of a unit force along the cylinder axis about K)
    let arm_vector_form = |beta: f64| {
        let (rx, ry) = (
            p.r_r * (beta + p.gamma_r).cos(),
            p.r_r * (beta + p.gamma_r).sin(),
        );
        let (dx, dy) = (rx - p.r_b * alpha_bw.cos(), ry - p.r_b * alpha_bw.sin());
        (rx * dy - ry * dx) / (dx * dx + dy * dy).sqrt()
    };
    // (x [m], beta [deg], h [m]) of the §4.1 table
    let table = [
        (0.0, -134.5, 0.311),
        (0.06, -124.2, 0.356),
        (0.15, -110.5, 0.391),
        (0.292, -90.0, 0.396),
        (0.4, -73.9, 0.367),
        (0.52, -53.4, 0.298),
        (0.6, -35.7, 0.220),
    ];
    for (x, beta_deg, h_table) in table {
        let beta = geo.beta_of_x(x);
        assert!(
            (beta.to_degrees() - beta_deg).abs() < 0.06,
            "beta at {x}: {}",
            beta.to_degrees()
        );
        // inverse kinematics round trip
        assert!(
            (length(beta) - p.l_min - x).abs() < 1e-12,
            "round trip at {x}"
        );
        // numerical dL/dbeta vs closed-form h (central difference, error ~ 1e-11)
        let db = 1e-5;
        let num = (length(beta + db) - length(beta - db)) / (2.0 * db);
        let h = arm(beta);
        assert!((num - h).abs() < 1e-9, "dL/dbeta {num} vs h {h}");
        assert!((h - h_table).abs() < 6e-4, "h at {x}: {h}");
        assert!(
            (arm_vector_form(beta) - h).abs() < 1e-12,
            "vector form at {x}"
        );
        // the right-hand side's algebraic kinematics at stroke x agrees with the trig form
        let mut y = *m.state();
        y[rhs::X] = x;
        let e = m.consts().eval(&y, &inp);
        assert!(
            (e.l - (x + p.l_min)).abs() < 1e-15 && (e.h - h).abs() < 1e-12,
            "RHS kinematics at {x}: L {} h {} vs {h}",
            e.l,
            e.h
        );
    }
    // virtual power in a moving state: F_cyl xdot = (h F_cyl) omega, xdot from finite differences
    let mut m = plant_at(0.3);
    m.inp.u = 0.6;
    run(&mut m, 2.0, 0.01, |_, _, _| {});
    let (x1, v, omega, f, h) = (m.out.x, m.out.v, m.out.omega, m.out.f_cyl, m.out.h);
    assert!(v > 0.01);
    m.do_step(2.0, 1e-4, &mut NoLog).unwrap();
    let v_fd = (m.out.x - x1) / 1e-4;
    assert!(
        (v_fd - v).abs() < 1e-3 * v,
        "xdot {v} vs finite difference {v_fd}"
    );
    assert!((f * v - h * f * omega).abs() < 1e-9 * (f * v).abs());
}

// --------------------------------------------------------------------------------- §8.10, 8.11
#[test]
fn mass_and_energy_balance_over_a_cycle() {
    let mut m = KnuckleCylinder::default();
    let (beta_c, beta_h, v_a1, v_b1) = (m.p.beta_c, m.p.beta_h, m.p.v_a1, m.p.v_b1);
    let d = m.p.derived();
    let p_s = m.inp.p_s;
    let mgr = m.p.m_k * m.p.g * m.p.r_c;
    let path = Path::default();
    let t_cycle = path.t_hold + path.period();
    let ctrl = FixedGain::nominal(&m);
    let dt = m.p.h_int;
    m.initialize(0.0, &mut NoLog).unwrap();
    // per volume: integral of net inflow and of (V/beta) dp
    let mut q_int = [0.0f64; 4];
    let mut comp = [0.0f64; 4];
    let mut throughput = [0.0f64; 4];
    let mut e_supply = 0.0;
    let mut e_diss = 0.0;
    let mut e_comp = 0.0;
    type Sample = ([f64; 4], [f64; 4], [f64; 4], f64, f64, [f64; 4]);
    let mut prev: Option<Sample> = None;
    let e0 = m.diagnostics();
    let (pot0, kin0) = (mgr * (m.out.beta + m.p.delta_c).sin(), 0.0);
    let sample = |m: &KnuckleCylinder, e: &Eval| {
        let p = [m.out.p_a1, m.out.p_b1, m.out.p_a2, m.out.p_b2];
        let net = [
            e.q_pa - e.q_at - e.q_a12 - e.q_bla,
            e.q_pb - e.q_bt - e.q_b12 - e.q_blb,
            e.q_a12 - d.a * e.v - e.q_int,
            e.q_b12 + d.a_a * e.v + e.q_int,
        ];
        let cap = [
            v_a1 / beta_h,
            v_b1 / beta_h,
            e.v_a2 / beta_c,
            e.v_b2 / beta_c,
        ];
        let q_in = e.q_pa + e.q_pb;
        let diss = (p_s - e.p_p) * q_in
            + (e.p_p - e.p_load) * q_in
            + p[1] * e.q_bt
            + p[0] * e.q_at
            + (p[0] - p[2]) * e.q_a12
            + (p[1] - p[3]) * e.q_b12
            + p[0] * e.q_bla
            + p[1] * e.q_blb
            + e.f_fr * e.v
            + (p[2] - p[3]) * e.q_int;
        // gross flows (sum of |terms|) per volume, the scale of the balance error
        let gross = [
            e.q_pa + e.q_at + e.q_a12.abs() + e.q_bla,
            e.q_pb + e.q_bt + e.q_b12.abs() + e.q_blb,
            e.q_a12.abs() + (d.a * e.v).abs() + e.q_int.abs(),
            e.q_b12.abs() + (d.a_a * e.v).abs() + e.q_int.abs(),
        ];
        (p, net, cap, p_s * q_in, diss, gross)
    };
    prev = prev.or(Some(sample(&m, &e0)));
    run_closed_loop(&mut m, &path, &ctrl, t_cycle, dt, |_, m| {
        let e = m.diagnostics();
        let cur = sample(m, &e);
        let (p0, n0, c0, s0, d0, g0) = prev.unwrap();
        let (p1, n1, c1, s1, d1, g1) = cur;
        for i in 0..4 {
            q_int[i] += 0.5 * (n0[i] + n1[i]) * dt;
            comp[i] += 0.5 * (c0[i] + c1[i]) * (p1[i] - p0[i]);
            throughput[i] += 0.5 * (g0[i] + g1[i]) * dt;
            e_comp += 0.5 * (c0[i] * p0[i] + c1[i] * p1[i]) * (p1[i] - p0[i]);
        }
        e_supply += 0.5 * (s0 + s1) * dt;
        e_diss += 0.5 * (d0 + d1) * dt;
        prev = Some(cur);
    })
    .unwrap();
    // §8.10: per volume, integral of net inflow = integral of (V/beta) dp
    for i in 0..4 {
        let err = (q_int[i] - comp[i]).abs();
        println!(
            "volume {i}: net inflow {:.6e} m3, (V/beta) dp {:.6e} m3, gross {:.3e} m3, error {err:.2e}",
            q_int[i], comp[i], throughput[i]
        );
        assert!(throughput[i] > 0.0);
        assert!(
            err < 1e-6 * throughput[i],
            "volume {i}: mass balance error {err:.3e} m3"
        );
    }
    // §8.11: supply energy >= potential + kinetic change (+ zero external work); closure of the
    // full balance: supply = stored (potential, kinetic, compression) + dissipated.
    let pot1 = mgr * (m.out.beta + m.p.delta_c).sin();
    let kin1 = 0.5 * (m.p.i_cm + m.p.m_k * m.p.r_c * m.p.r_c) * m.out.omega * m.out.omega;
    let stored = (pot1 - pot0) + (kin1 - kin0) + e_comp;
    println!(
        "supply {e_supply:.3} J, dissipated {e_diss:.3} J, stored {stored:.3} J (potential {:.3} J), residual {:.3e} J",
        pot1 - pot0,
        e_supply - e_diss - stored
    );
    assert!(e_supply >= (pot1 - pot0) + (kin1 - kin0));
    assert!(e_diss > 0.0);
    assert!(
        (e_supply - e_diss - stored).abs() < 1e-6 * e_supply,
        "energy balance residual {} J of {e_supply} J",
        e_supply - e_diss - stored
    );
}

// ----------------------------------------------------------------------------------------- §4.8
/// Internal leakage Q_int = G_int (p_A2 - p_B2) flows from the higher to the lower chamber
/// pressure. At rest with the valve and the CBVs closed it is the only chamber flow, so the
/// chamber pressure derivatives are those of §4.8 computed here by hand and the leak moves oil
/// without creating any; then the load (held on the piston side at x0 = 0.52 m) sinks.
#[test]
fn internal_leakage_flows_from_high_to_low_chamber_pressure() {
    let mut m = KnuckleCylinder::default();
    m.p.g_int = 1e-13;
    m.initialize(0.0, &mut NoLog).unwrap();
    let p = m.p;
    let d = p.derived();
    let (pa2, pb2) = (m.out.p_a2, m.out.p_b2);
    assert!(
        pa2 > pb2 + 10e5,
        "piston side holds: p_A2 {pa2}, p_B2 {pb2}"
    );
    let e = m.diagnostics();
    assert_eq!((e.v, e.q_a12, e.q_b12), (0.0, 0.0, 0.0));
    // §4.8 by hand
    let q_int = p.g_int * (pa2 - pb2);
    let v_a2 = p.v_a0 + d.a * p.x0;
    let v_b2 = p.v_b0 + d.a_a * (p.stroke - p.x0);
    let dpa2 = p.beta_c / v_a2 * -q_int;
    let dpb2 = p.beta_c / v_b2 * q_int;
    assert!(q_int > 0.0 && dpa2 < 0.0 && dpb2 > 0.0);
    assert!(
        (e.q_int - q_int).abs() <= 1e-12 * q_int,
        "Q_int {} vs {q_int}",
        e.q_int
    );
    let (ea, eb) = (e.dy[rhs::PA2], e.dy[rhs::PB2]);
    assert!(
        (ea - dpa2).abs() <= 1e-12 * dpa2.abs(),
        "dp_A2 {ea} vs {dpa2}"
    );
    assert!(
        (eb - dpb2).abs() <= 1e-12 * dpb2.abs(),
        "dp_B2 {eb} vs {dpb2}"
    );
    // mass balance of the two chambers: (V_A2/beta_c) dp_A2 + (V_B2/beta_c) dp_B2 = 0
    let net = v_a2 / p.beta_c * ea + v_b2 / p.beta_c * eb;
    assert!(net.abs() <= 1e-12 * q_int, "net chamber inflow {net}");
    // over 0.2 s: oil moves into the rod side, the pressure difference drops and the load sinks
    // (compressing the piston side, so p_A2 itself may rise)
    run(&mut m, 0.2, 1e-3, |_, _, _| {});
    assert!(
        m.out.p_b2 > pb2 && m.out.p_a2 - m.out.p_b2 < pa2 - pb2,
        "p_A2 {pa2} -> {}, p_B2 {pb2} -> {}",
        m.out.p_a2,
        m.out.p_b2
    );
    assert!(m.out.x < p.x0, "x {} vs x0 {}", m.out.x, p.x0);
}

// ---------------------------------------------------------------------------------------- §8.12
#[test]
fn linear_resonance_with_cbvs_closed() {
    let mut m = plant_at(0.52);
    let d = m.p.derived();
    let (x0, h) = (m.out.x, m.out.h);
    // hand formula: k = beta_c (A^2/V_A + A_a^2/V_B), m_eq = I_K / h^2
    let v_a = m.p.v_a0 + d.a * x0;
    let v_b = m.p.v_b0 + d.a_a * (m.p.stroke - x0);
    let k = m.p.beta_c * (d.a * d.a / v_a + d.a_a * d.a_a / v_b);
    let f_h = (k * h * h / d.i_k).sqrt() / (2.0 * std::f64::consts::PI);
    assert!((f_h - 10.0).abs() < 0.3, "f_h {f_h}");
    m.inp.m_ext = -100.0;
    let mut crossings = Vec::new();
    let mut v_prev = 0.0;
    run(&mut m, 0.5, 1e-4, |t, m, _| {
        if v_prev < 0.0 && m.out.v >= 0.0 {
            crossings.push(t);
        }
        v_prev = m.out.v;
    });
    assert!(crossings.len() >= 3, "no ringing");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let f = 1.0 / period;
    println!("ringing {f:.3} Hz, hand formula {f_h:.3} Hz");
    // Small motion: the tanh friction is viscous, c = F_c/v_s + b_v, zeta = c/(2 sqrt(k m_eq)).
    let m_eq = d.i_k / (h * h);
    let zeta = (m.p.f_c / m.p.v_s + m.p.b_v) / (2.0 * (k * m_eq).sqrt());
    let f_d = f_h * (1.0 - zeta * zeta).sqrt();
    println!("zeta {zeta:.3}, damped {f_d:.3} Hz");
    assert!((f / f_d - 1.0).abs() < 0.01, "f {f} vs damped {f_d}");
    assert_eq!(m.out.u_a + m.out.u_b, 0.0);
}

// ---------------------------------------------------------------------------------------- §8.14
/// Velocity ripple RMS [m/s] over the constant-velocity phases (each phase's mean removed,
/// the first 1 s after the ramp skipped), closed loop over `t_end`.
fn ripple(m: &mut KnuckleCylinder, t_end: f64) -> f64 {
    let mut phases: Vec<Vec<f64>> = Vec::new();
    let mut in_phase = false;
    let mut t_start = 0.0;
    nominal_loop(m, t_end, |t, m, _| {
        let (_, _, seg, _) = Path::default().eval(t);
        if seg == Segment::Constant {
            if !in_phase {
                phases.push(Vec::new());
                t_start = t;
                in_phase = true;
            }
            if t - t_start > 1.0 {
                phases.last_mut().unwrap().push(m.out.v);
            }
        } else {
            in_phase = false;
        }
    });
    let (mut s2, mut n) = (0.0, 0usize);
    for ph in phases.iter().filter(|p| p.len() > 100) {
        let mean = ph.iter().sum::<f64>() / ph.len() as f64;
        s2 += ph.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
        n += ph.len();
    }
    assert!(n > 10_000);
    (s2 / n as f64).sqrt()
}

#[test]
fn stability_regression_limit_cycle() {
    let mut m = KnuckleCylinder::default();
    let r_nom = ripple(&mut m, 40.0);
    let mut m = KnuckleCylinder::default();
    m.p.psi = 4.0;
    m.p.dp_cb = 20e5;
    m.p.tau_cb = 0.02;
    let r_bad = ripple(&mut m, 40.0);
    println!(
        "ripple RMS: defaults {:.3} mm/s, psi 4 / 20 bar / 0.02 s {:.2} mm/s",
        r_nom * 1e3,
        r_bad * 1e3
    );
    assert!(r_nom < 1e-3, "default ripple {r_nom}");
    assert!(r_bad > 10e-3, "unstable set ripple only {r_bad}");
}

#[test]
fn state_layout_is_documented_order() {
    let m = plant_at(0.52);
    let y = m.state();
    assert_eq!(y[rhs::X], m.out.x);
    assert_eq!(y[rhs::PA2], m.out.p_a2);
    assert_eq!(y[rhs::PB2], m.out.p_b2);
    assert_eq!(y[rhs::US], m.out.u_s);
}
