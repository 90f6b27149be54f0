//! The controller's sample period `T_s` in the closed loop with the plant, through the FMI
//! layer's instances of both editions: stepping at 1 ms with `T_s` = 10 ms gives the loop
//! stepped at 10 ms with `T_s` = 0 (the same sample instants and held commands; the plant
//! integrates on the same 1/3 ms substep grid either way), while `T_s` = 0 at 1 ms samples ten
//! times as often and differs by several percent.

use fmi::sequence::Interface;
use fmi::{Instance, Status};
use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;

#[path = "support/instances.rs"]
mod instances;
use instances::vr;

/// An initialized co-simulation instance of `M` in FMI 2.0 or 3.0 with the given real parameters.
fn instance<M: fmi::Model>(fmi3: bool, params: &[(&str, f64)]) -> Instance<M> {
    let guid: &'static str = Box::leak(fmi::guid::<M>().unwrap().into_boxed_str());
    let sink = |_: &str, _: Status, _: &str, _: &str| {};
    let mut i = if fmi3 {
        Instance::<M>::new_fmi3(Interface::CoSimulation, "ts", guid, false, Box::new(sink))
    } else {
        Instance::<M>::new("ts", guid, false, Box::new(sink))
    };
    if fmi3 {
        assert_eq!(
            i.enter_initialization_mode_with(None, 0.0, None),
            Status::Ok
        );
    } else {
        assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
    }
    for &(name, v) in params {
        assert_eq!(i.set_real(&[vr::<M>(name)], &[v]), Status::Ok, "{name}");
    }
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

/// What a run gives: RMS of the controller's `e` over the communication points in
/// [800 s, 1000 s), the final states and stroke.
#[derive(Debug, Clone, Copy)]
struct Run {
    rms: f64,
    z_pos: f64,
    z_neg: f64,
    x: f64,
}

/// The paper's loop (default parameters, MIT differential law), Gauss-Seidel with the
/// controller first, communication step `h`, sample period `t_s`, for `t_end` s.
fn closed_loop(fmi3: bool, h: f64, t_s: f64, t_end: f64) -> Run {
    let mut c = instance::<AdaptiveFeedforward>(fmi3, &[("T_s", t_s)]);
    let mut p = instance::<KnuckleCylinder>(fmi3, &[]);
    let (c_x, c_u, c_e) = (
        vr::<AdaptiveFeedforward>("x"),
        vr::<AdaptiveFeedforward>("u"),
        vr::<AdaptiveFeedforward>("e"),
    );
    let c_z = [
        vr::<AdaptiveFeedforward>("z_ff_pos"),
        vr::<AdaptiveFeedforward>("z_ff_neg"),
    ];
    let (p_x, p_u) = (vr::<KnuckleCylinder>("x"), vr::<KnuckleCylinder>("u"));
    let n = (t_end / h).round() as usize;
    let (mut x, mut u, mut e) = ([0.0], [0.0], [0.0]);
    let (mut se2, mut cnt) = (0.0, 0usize);
    for k in 0..n {
        let t = k as f64 * h;
        assert_eq!(p.get_real(&[p_x], &mut x), Status::Ok);
        assert_eq!(c.set_real(&[c_x], &x), Status::Ok);
        assert_eq!(c.do_step(t, h), Status::Ok, "controller at t = {t}");
        assert_eq!(c.get_real(&[c_u], &mut u), Status::Ok);
        assert_eq!(c.get_real(&[c_e], &mut e), Status::Ok);
        if t >= 0.8 * t_end - 1e-9 {
            se2 += e[0] * e[0];
            cnt += 1;
        }
        assert_eq!(p.set_real(&[p_u], &u), Status::Ok);
        assert_eq!(p.do_step(t, h), Status::Ok, "plant at t = {t}");
    }
    let mut z = [0.0; 2];
    assert_eq!(c.get_real(&c_z, &mut z), Status::Ok);
    assert_eq!(p.get_real(&[p_x], &mut x), Status::Ok);
    Run {
        rms: (se2 / cnt as f64).sqrt(),
        z_pos: z[0],
        z_neg: z[1],
        x: x[0],
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn one_ms_steps_at_ten_ms_sample_period_are_the_ten_ms_loop() {
    let at_10ms = closed_loop(false, 0.01, 0.0, 1000.0);
    let held = closed_loop(false, 1e-3, 0.01, 1000.0);
    let every_1ms = closed_loop(false, 1e-3, 0.0, 1000.0);
    println!("10 ms, T_s = 0:     {at_10ms:?}");
    println!("1 ms, T_s = 10 ms:  {held:?}");
    println!("1 ms, T_s = 0:      {every_1ms:?}");
    let d = [
        rel(held.rms, at_10ms.rms),
        rel(held.z_pos, at_10ms.z_pos),
        rel(held.z_neg, at_10ms.z_neg),
        rel(held.x, at_10ms.x),
    ];
    println!("relative differences (rms, z_ff_pos, z_ff_neg, x): {d:?}");
    assert!(d.iter().all(|&d| d < 1e-9), "{d:?}");
    // Sampling ten times as often is another controller: the RMS differs by several percent.
    let d0 = rel(every_1ms.rms, at_10ms.rms);
    println!(
        "T_s = 0 at 1 ms against 10 ms: RMS differs by {:.2} %",
        100.0 * d0
    );
    assert!(d0 > 0.02, "{d0}");
}

/// The same loop through the FMI 3.0 instances equals the FMI 2.0 one bitwise (200 s).
#[test]
fn sample_period_is_the_same_in_both_editions() {
    let a = closed_loop(false, 1e-3, 0.01, 200.0);
    let b = closed_loop(true, 1e-3, 0.01, 200.0);
    assert_eq!(
        [a.rms, a.z_pos, a.z_neg, a.x].map(f64::to_bits),
        [b.rms, b.z_pos, b.z_neg, b.x].map(f64::to_bits)
    );
}

/// T_s negative or NaN is refused by the set, with a message naming T_s.
#[test]
fn bad_sample_periods_are_refused_by_the_set() {
    let guid: &'static str =
        Box::leak(fmi::guid::<AdaptiveFeedforward>().unwrap().into_boxed_str());
    let t_s = vr::<AdaptiveFeedforward>("T_s");
    for fmi3 in [false, true] {
        for bad in [-1e-3, f64::NAN] {
            let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
            let l = log.clone();
            let sink = move |_: &str, _: Status, _: &str, m: &str| l.lock().unwrap().push(m.into());
            let mut i = if fmi3 {
                Instance::<AdaptiveFeedforward>::new_fmi3(
                    Interface::CoSimulation,
                    "ts",
                    guid,
                    true,
                    Box::new(sink),
                )
            } else {
                Instance::<AdaptiveFeedforward>::new("ts", guid, true, Box::new(sink))
            };
            assert_eq!(i.set_real(&[t_s], &[bad]), Status::Error, "T_s = {bad}");
            let last = log.lock().unwrap().last().cloned().unwrap_or_default();
            println!("T_s = {bad}: {last}");
            assert!(last.contains("T_s"), "{last}");
        }
    }
}

/// The FMU state carries the sample grid: serialized between two instants (2.345 s with
/// T_s = 10 ms), restored into a fresh instance, the run goes on bitwise as the original
/// (the same held outputs, the next sample at 2.35 s).
#[test]
fn fmu_state_carries_the_sample_grid() {
    let mut a = instance::<AdaptiveFeedforward>(false, &[("T_s", 0.01)]);
    let (c_x, c_out) = (
        vr::<AdaptiveFeedforward>("x"),
        ["u", "e", "z_ff_neg", "x_ref"].map(vr::<AdaptiveFeedforward>),
    );
    let x_at = |k: usize| 0.52 - 0.01 * (k as f64 * 1e-3 - 2.0).max(0.0);
    for k in 0..2345 {
        assert_eq!(a.set_real(&[c_x], &[x_at(k)]), Status::Ok);
        assert_eq!(a.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    let bytes = {
        let s = a.get_state().expect("get state");
        a.serialize(&s).expect("serialize")
    };
    let mut b = instance::<AdaptiveFeedforward>(false, &[("T_s", 0.01)]);
    let s = b.deserialize(&bytes).expect("deserialize");
    assert_eq!(b.set_state(&s), Status::Ok);
    let (mut ya, mut yb) = ([0.0; 4], [0.0; 4]);
    for k in 2345..3000 {
        for i in [&mut a, &mut b] {
            assert_eq!(i.set_real(&[c_x], &[x_at(k)]), Status::Ok);
            assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
        }
        assert_eq!(a.get_real(&c_out, &mut ya), Status::Ok);
        assert_eq!(b.get_real(&c_out, &mut yb), Status::Ok);
        assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits), "k = {k}");
        if k == 2349 {
            // held since the sample at 2.34 s: x_ref of 2.34 s
            let t = 2.34f64;
            assert!((ya[3] - (0.52 - 0.03 * (t - 2.0) * (t - 2.0))).abs() < 1e-12);
        }
    }
    assert!(ya[2] != 0.0);
}
