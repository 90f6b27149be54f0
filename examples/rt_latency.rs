//! DoStep latency of both FMUs through their FMI 2.0 C ABI (dlopen of the shared libraries), next
//! to an empty loop's, in one run (issue 27): the paper's closed loop at 1 ms for `steps` steps
//! (default 10^6, 1000 s), each call timed with `Instant::now()` before and after; the empty
//! loop times nothing between the two clock reads. Prints p50, p99, p99.9 and max of each, and
//! the ratios to the empty loop's. Then the cost of the largest steps: the controller's 10^6
//! samples in one step (T_s = 1 ms, 1000 s) and a 10 s plant step (3·10^4 substeps), from which
//! the plant's largest step (10^8 substeps) is extrapolated.
//!
//! ```text
//! bash scripts/build_fmus.sh
//! cargo run --release --example rt_latency [-- [steps [controller.so plant.so]]]
//! ```
//! Not a real-time measurement: an ordinary Linux kernel on a shared machine, no CPU isolation
//! or priority. The unsafe code here is the importer side of the C ABI only.

use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;
use std::ffi::CString;
use std::hint::black_box;
use std::time::Instant;

#[path = "support/importer.rs"]
mod importer;
#[path = "../tests/models/support/instances.rs"]
mod instances;
use importer::{default_library, load, Api, Callbacks, Component};
use instances::vr;

/// Instantiate, set the real parameters, initialize at 0 (FMI 2.0 co-simulation).
fn instantiate(api: &Api, guid: &str, params: &[(u32, f64)], cb: &Callbacks) -> Component {
    let (name, guid, res) = (
        CString::new("rt").unwrap(),
        CString::new(guid).unwrap(),
        CString::new("file:///tmp").unwrap(),
    );
    // SAFETY: the standard calling sequence with pointers valid for each call.
    unsafe {
        let c = (api.instantiate)(name.as_ptr(), 1, guid.as_ptr(), res.as_ptr(), cb, 0, 0);
        assert!(!c.is_null(), "fmi2Instantiate");
        assert_eq!((api.setup)(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!((api.enter_init)(c), 0);
        for &(vr, v) in params {
            assert_eq!((api.set_real)(c, &vr, 1, &v), 0);
        }
        assert_eq!((api.exit_init)(c), 0);
        c
    }
}

/// Sorted latencies [ns] -> (p50, p99, p99.9, max).
fn percentiles(v: &mut [u32]) -> [f64; 4] {
    v.sort_unstable();
    let at = |q: f64| v[((v.len() as f64 - 1.0) * q).round() as usize] as f64;
    [at(0.5), at(0.99), at(0.999), *v.last().unwrap() as f64]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(1_000_000);
    let lib_c = args
        .get(2)
        .cloned()
        .unwrap_or_else(|| default_library("adaptive_feedforward"));
    let lib_p = args
        .get(3)
        .cloned()
        .unwrap_or_else(|| default_library("knuckle_cylinder"));
    let (api_c, api_p) = (load(&lib_c), load(&lib_p));
    let cb = Callbacks::new(true);
    let guid_c = fmi::guid::<AdaptiveFeedforward>().unwrap();
    let guid_p = fmi::guid::<KnuckleCylinder>().unwrap();
    let t_s = vr::<AdaptiveFeedforward>("T_s");
    let (c_x, c_u) = (
        vr::<AdaptiveFeedforward>("x"),
        vr::<AdaptiveFeedforward>("u"),
    );
    let (p_x, p_u) = (vr::<KnuckleCylinder>("x"), vr::<KnuckleCylinder>("u"));
    let c0 = instantiate(&api_c, &guid_c, &[], &cb);
    let c1 = instantiate(&api_c, &guid_c, &[(t_s, 1e-2)], &cb);
    let p = instantiate(&api_p, &guid_p, &[], &cb);
    let h = 1e-3;
    // empty, controller T_s = 0, T_s = 10 ms, plant (reserved: no allocation while timing)
    let mut lat: Vec<Vec<u32>> = (0..4).map(|_| Vec::with_capacity(steps)).collect();
    let (mut x, mut u, mut u1) = (0.52, 0.0, 0.0);
    let ns = |a: Instant, b: Instant| (b - a).as_nanos().min(u32::MAX as u128) as u32;
    // SAFETY: FMI 2.0 calls on live instances with pointers valid for each call.
    unsafe {
        for k in 0..steps {
            let t = k as f64 * h;
            let a = Instant::now();
            black_box(t);
            let b = Instant::now();
            lat[0].push(ns(a, b));
            assert_eq!((api_c.set_real)(c0, &c_x, 1, &x), 0);
            assert_eq!((api_c.set_real)(c1, &c_x, 1, &x), 0);
            let a = Instant::now();
            let s0 = (api_c.do_step)(c0, t, h, 1);
            let b = Instant::now();
            let s1 = (api_c.do_step)(c1, t, h, 1);
            let c = Instant::now();
            assert_eq!((s0, s1), (0, 0), "controller DoStep at t = {t}");
            lat[1].push(ns(a, b));
            lat[2].push(ns(b, c));
            assert_eq!((api_c.get_real)(c0, &c_u, 1, &mut u), 0);
            assert_eq!((api_c.get_real)(c1, &c_u, 1, &mut u1), 0);
            assert_eq!((api_p.set_real)(p, &p_u, 1, &u), 0);
            let a = Instant::now();
            let s = (api_p.do_step)(p, t, h, 1);
            let b = Instant::now();
            assert_eq!(s, 0, "plant DoStep at t = {t}");
            lat[3].push(ns(a, b));
            assert_eq!((api_p.get_real)(p, &p_x, 1, &mut x), 0);
        }
    }
    let names = [
        "empty loop (two clock reads)",
        "controller DoStep, T_s = 0",
        "controller DoStep, T_s = 10 ms",
        "plant DoStep, 1 ms (3 substeps)",
    ];
    let stats: Vec<[f64; 4]> = lat.iter_mut().map(|v| percentiles(v)).collect();
    println!(
        "rt_latency: {steps} steps of the closed loop at 1 ms (final x = {x:.6} m); latency in ns"
    );
    println!(
        "| call | p50 | p99 | p99.9 | max | p50 / empty | p99 / empty | p99.9 / empty | max / empty |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, s) in names.iter().zip(&stats) {
        let r: Vec<String> = (0..4)
            .map(|i| format!("{:.1}", s[i] / stats[0][i].max(1.0)))
            .collect();
        println!(
            "| {name} | {:.0} | {:.0} | {:.0} | {:.0} | {} |",
            s[0],
            s[1],
            s[2],
            s[3],
            r.join(" | ")
        );
    }
    // The largest steps.
    let c2 = instantiate(&api_c, &guid_c, &[(t_s, 1e-3)], &cb);
    let p2 = instantiate(&api_p, &guid_p, &[], &cb);
    // SAFETY: as above.
    let (tc, tp) = unsafe {
        assert_eq!((api_c.do_step)(c2, 0.0, 1e-3, 1), 0);
        let a = Instant::now();
        assert_eq!((api_c.do_step)(c2, 1e-3, 1000.0, 1), 0);
        let b = Instant::now();
        assert_eq!((api_p.do_step)(p2, 0.0, 10.0, 1), 0);
        let c = Instant::now();
        ((b - a).as_secs_f64(), (c - b).as_secs_f64())
    };
    println!(
        "largest controller step: 10^6 samples (1000 s at T_s = 1 ms) in {:.1} ms ({:.1} ns per sample)",
        tc * 1e3,
        tc * 1e3
    );
    println!(
        "plant step of 10 s (3e4 substeps, 1.2e5 right-hand sides) in {:.1} ms ({:.0} ns per substep); \
         the largest step (1e8 substeps) extrapolates to {:.0} s",
        tp * 1e3,
        tp / 3e4 * 1e9,
        tp / 3e4 * 1e8
    );
    // SAFETY: each instance is terminated and freed once, and not used afterwards.
    unsafe {
        for (api, c) in [
            (&api_c, c0),
            (&api_c, c1),
            (&api_c, c2),
            (&api_p, p),
            (&api_p, p2),
        ] {
            assert_eq!((api.terminate)(c), 0);
            (api.free)(c);
        }
    }
}
