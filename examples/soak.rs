//! A day-long soak of the closed loop (issue 27): 24 h of simulated time (8.64e7 steps at 1 ms)
//! of the paper's loop (controller first, default parameters, the MIT differential law) through
//! the C ABI of the two shared libraries (the controller's sample period `T_s` as given, default
//! 0), in FMI 2.0 or FMI 3.0 (the same binaries export both
//! editions), with logging on in every category. It prints its figures and checks them:
//!
//! * every output of both FMUs finite at every step (all 8 controller and 19 plant outputs);
//! * the adaptive states after the first hour inside the band [0.9, 1.15] x the theoretical
//!   gains A_piston/Q_max and A_annulus/Q_max;
//! * the RMS error of the last hour within 5 % of the 800-1000 s figure;
//! * the end time (each FMU's own: fmi2GetRealStatus(fmi2LastSuccessfulTime), the 3.0 `time`
//!   variable) 86400 s to 1e-9 relative;
//! * memory flat: the process's RSS and glibc's heap in use (mallinfo2) after the first hour and
//!   at the end;
//! * no message logged with a status other than OK after initialization.
//!
//! ```text
//! bash scripts/build_fmus.sh
//! cargo run --release --example soak [-- fmi2|fmi3|both [hours [T_s [controller.so plant.so]]]]
//! ```
//! Exit status 1 if a check fails. The unsafe code here is the importer side of the C ABI only.

use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::time::Instant;

// only `default_library` of the importer's side is used here (the calls are looked up below)
#[allow(dead_code)]
#[path = "support/importer.rs"]
mod importer;
#[path = "../tests/models/support/instances.rs"]
mod instances;
use importer::default_library;
use instances::vr;

/// Messages the FMUs logged after initialization: all, and those with a status other than OK.
#[derive(Default)]
struct Counter {
    messages: usize,
    not_ok: usize,
    last: String,
}

unsafe fn count(env: *mut c_void, status: c_int, message: *const c_char) {
    // SAFETY (caller): env is the Counter given at instantiation, message a C string.
    let c = &mut *(env as *mut Counter);
    c.messages += 1;
    if status != 0 {
        c.not_ok += 1;
        if !message.is_null() {
            c.last = CStr::from_ptr(message).to_string_lossy().into_owned();
        }
    }
}

unsafe extern "C" fn logger2(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    count(env, status, message);
}

unsafe extern "C" fn logger3(
    env: *mut c_void,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    count(env, status, message);
}

/// `fmi2CallbackFunctions`.
#[repr(C)]
struct Callbacks2 {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

type Inst = *mut c_void;

/// The functions of a co-simulation loop, of either edition, looked up with dlsym.
struct Lib {
    h: *mut c_void,
}

impl Lib {
    fn open(path: &str) -> Lib {
        let p = CString::new(path).unwrap();
        // SAFETY: dlopen with a valid C string.
        let h = unsafe { libc::dlopen(p.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!h.is_null(), "dlopen {path}");
        Lib { h }
    }
    /// The symbol `name` as a function pointer of type `T` (a fn pointer type).
    unsafe fn sym<T: Copy>(&self, name: &str) -> T {
        let c = CString::new(name).unwrap();
        let p = libc::dlsym(self.h, c.as_ptr());
        assert!(!p.is_null(), "symbol {name} missing");
        std::mem::transmute_copy::<*mut c_void, T>(&p)
    }
}

/// One initialized co-simulation instance and the calls of the loop.
struct Fmu {
    inst: Inst,
    fmi3: bool,
    set: unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> c_int,
    get: unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> c_int,
    set2: unsafe extern "C" fn(Inst, *const u32, usize, *const f64) -> c_int,
    get2: unsafe extern "C" fn(Inst, *const u32, usize, *mut f64) -> c_int,
    step2: unsafe extern "C" fn(Inst, f64, f64, c_int) -> c_int,
    step3: unsafe extern "C" fn(Inst, f64, f64, bool, *mut u8, *mut u8, *mut u8, *mut f64) -> c_int,
    real_status: unsafe extern "C" fn(Inst, c_int, *mut f64) -> c_int,
    /// The 3.0 `time` variable's value reference.
    time_vr: u32,
    _log: Box<Counter>,
    _cb: Box<Callbacks2>,
}

impl Fmu {
    unsafe fn new(
        lib: &Lib,
        fmi3: bool,
        guid: &str,
        time_vr: u32,
        params: &[(u32, f64)],
        log: Box<Counter>,
    ) -> Fmu {
        let (name, guid, res) = (
            CString::new("soak").unwrap(),
            CString::new(guid).unwrap(),
            CString::new("file:///tmp").unwrap(),
        );
        let mut log = log;
        let env = &mut *log as *mut Counter as *mut c_void;
        let cb = Box::new(Callbacks2 {
            logger: logger2 as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env,
        });
        type Unary = unsafe extern "C" fn(Inst) -> c_int;
        let inst = if fmi3 {
            type I3 = unsafe extern "C" fn(
                *const c_char,
                *const c_char,
                *const c_char,
                bool,
                bool,
                bool,
                bool,
                *const u32,
                usize,
                *mut c_void,
                *const c_void,
                *const c_void,
            ) -> Inst;
            let i = lib.sym::<I3>("fmi3InstantiateCoSimulation")(
                name.as_ptr(),
                guid.as_ptr(),
                res.as_ptr(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                logger3 as *const c_void,
                std::ptr::null(),
            );
            assert!(!i.is_null());
            type Dbg = unsafe extern "C" fn(Inst, bool, usize, *const *const c_char) -> c_int;
            assert_eq!(
                lib.sym::<Dbg>("fmi3SetDebugLogging")(i, true, 0, std::ptr::null()),
                0
            );
            type Enter = unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> c_int;
            assert_eq!(
                lib.sym::<Enter>("fmi3EnterInitializationMode")(i, false, 0.0, 0.0, false, 0.0),
                0
            );
            type Set = unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> c_int;
            for (vr, v) in params {
                assert_eq!(lib.sym::<Set>("fmi3SetFloat64")(i, vr, 1, v, 1), 0);
            }
            assert_eq!(lib.sym::<Unary>("fmi3ExitInitializationMode")(i), 0);
            i
        } else {
            type I2 = unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const Callbacks2,
                c_int,
                c_int,
            ) -> Inst;
            let i = lib.sym::<I2>("fmi2Instantiate")(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb,
                0,
                1,
            );
            assert!(!i.is_null());
            type Dbg = unsafe extern "C" fn(Inst, c_int, usize, *const *const c_char) -> c_int;
            assert_eq!(
                lib.sym::<Dbg>("fmi2SetDebugLogging")(i, 1, 0, std::ptr::null()),
                0
            );
            type Setup = unsafe extern "C" fn(Inst, c_int, f64, f64, c_int, f64) -> c_int;
            assert_eq!(
                lib.sym::<Setup>("fmi2SetupExperiment")(i, 0, 0.0, 0.0, 0, 0.0),
                0
            );
            assert_eq!(lib.sym::<Unary>("fmi2EnterInitializationMode")(i), 0);
            type Set = unsafe extern "C" fn(Inst, *const u32, usize, *const f64) -> c_int;
            for (vr, v) in params {
                assert_eq!(lib.sym::<Set>("fmi2SetReal")(i, vr, 1, v), 0);
            }
            assert_eq!(lib.sym::<Unary>("fmi2ExitInitializationMode")(i), 0);
            i
        };
        // the messages of initialization are not the soak's
        log.messages = 0;
        log.not_ok = 0;
        Fmu {
            inst,
            fmi3,
            set: lib.sym("fmi3SetFloat64"),
            get: lib.sym("fmi3GetFloat64"),
            set2: lib.sym("fmi2SetReal"),
            get2: lib.sym("fmi2GetReal"),
            step2: lib.sym("fmi2DoStep"),
            step3: lib.sym("fmi3DoStep"),
            real_status: lib.sym("fmi2GetRealStatus"),
            time_vr,
            _log: log,
            _cb: cb,
        }
    }
    fn set(&self, vrs: &[u32], v: &[f64]) {
        // SAFETY: arrays of the given lengths on a live instance.
        let s = unsafe {
            if self.fmi3 {
                (self.set)(self.inst, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len())
            } else {
                (self.set2)(self.inst, vrs.as_ptr(), vrs.len(), v.as_ptr())
            }
        };
        assert_eq!(s, 0, "set");
    }
    fn get(&self, vrs: &[u32], v: &mut [f64]) {
        // SAFETY: arrays of the given lengths on a live instance.
        let s = unsafe {
            if self.fmi3 {
                (self.get)(self.inst, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
            } else {
                (self.get2)(self.inst, vrs.as_ptr(), vrs.len(), v.as_mut_ptr())
            }
        };
        assert_eq!(s, 0, "get");
    }
    fn step(&self, t: f64, h: f64) {
        // SAFETY: a live instance in its stepping state; out-pointers to locals.
        let s = unsafe {
            if self.fmi3 {
                let (mut a, mut b, mut c, mut d) = (0u8, 0u8, 0u8, 0.0);
                (self.step3)(self.inst, t, h, true, &mut a, &mut b, &mut c, &mut d)
            } else {
                (self.step2)(self.inst, t, h, 1)
            }
        };
        assert_eq!(s, 0, "DoStep at t = {t}");
    }
    /// The FMU's own time after the last step.
    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        if self.fmi3 {
            self.get(&[self.time_vr], std::slice::from_mut(&mut t));
        } else {
            // SAFETY: fmi2GetRealStatus(fmi2LastSuccessfulTime) into a local.
            assert_eq!(unsafe { (self.real_status)(self.inst, 2, &mut t) }, 0);
        }
        t
    }
    fn log(&self) -> &Counter {
        &self._log
    }
}

/// (RSS in KiB, glibc heap in use in bytes).
fn memory() -> (u64, u64) {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    // SAFETY: mallinfo2 has no preconditions.
    let heap = unsafe { libc::mallinfo2() }.uordblks as u64;
    (pages * 4, heap)
}

/// One soak; returns whether every check passed.
fn soak(fmi3: bool, hours: f64, t_s: f64, lib_c: &Lib, lib_p: &Lib) -> bool {
    let edition = if fmi3 { "FMI 3.0" } else { "FMI 2.0" };
    let cvars = AdaptiveFeedforward::variables_len();
    let pvars = KnuckleCylinder::variables_len();
    // SAFETY: instantiation through the C ABI of the libraries loaded above.
    let (c, p) = unsafe {
        (
            Fmu::new(
                lib_c,
                fmi3,
                &fmi::guid::<AdaptiveFeedforward>().unwrap(),
                cvars,
                &[(vr::<AdaptiveFeedforward>("T_s"), t_s)],
                Box::default(),
            ),
            Fmu::new(
                lib_p,
                fmi3,
                &fmi::guid::<KnuckleCylinder>().unwrap(),
                pvars,
                &[],
                Box::default(),
            ),
        )
    };
    let c_out: Vec<u32> = [
        "u", "x_ref", "v_ref", "e", "u_ff", "u_fb", "z_ff_pos", "z_ff_neg",
    ]
    .iter()
    .map(|n| vr::<AdaptiveFeedforward>(n))
    .collect();
    let p_out: Vec<u32> = [
        "x", "v", "beta", "omega", "p_A", "p_B", "p_A1", "p_B1", "p_P", "p_load", "F_cyl", "u_s",
        "u_cbv_a", "u_cbv_b", "u_pc", "Q_in", "Q_out", "h_arm", "M_g",
    ]
    .iter()
    .map(|n| vr::<KnuckleCylinder>(n))
    .collect();
    let (c_x, p_u) = (vr::<AdaptiveFeedforward>("x"), vr::<KnuckleCylinder>("u"));
    let (mut co, mut po) = (vec![0.0; c_out.len()], vec![0.0; p_out.len()]);
    p.get(&p_out, &mut po);
    let h = 1e-3;
    let t_end = hours * 3600.0;
    let n = (t_end / h).round() as u64;
    let hour = (3600.0 / h).round() as u64;
    let last_hour_start = n.saturating_sub(hour);
    let (mut se_ref, mut n_ref, mut se_last, mut n_last) = (0.0, 0u64, 0.0, 0u64);
    let (mut non_finite, mut first_bad) = (0u64, f64::NAN);
    let mut z_min = [f64::INFINITY; 2];
    let mut z_max = [f64::NEG_INFINITY; 2];
    let mut mem_hour = (0, 0);
    let wall = Instant::now();
    for k in 0..n {
        let t = k as f64 * h;
        c.set(&[c_x], &po[..1]);
        c.step(t, h);
        c.get(&c_out, &mut co);
        p.set(&[p_u], &co[..1]);
        p.step(t, h);
        p.get(&p_out, &mut po);
        if !co.iter().chain(&po).all(|v| v.is_finite()) {
            non_finite += 1;
            if first_bad.is_nan() {
                first_bad = t;
            }
        }
        let e = co[3];
        if (800_000..1_000_000).contains(&k) {
            se_ref += e * e;
            n_ref += 1;
        }
        if k >= last_hour_start {
            se_last += e * e;
            n_last += 1;
        }
        if k >= hour {
            for i in 0..2 {
                z_min[i] = z_min[i].min(co[6 + i]);
                z_max[i] = z_max[i].max(co[6 + i]);
            }
        }
        if k + 1 == hour {
            mem_hour = memory();
        }
    }
    let wall = wall.elapsed().as_secs_f64();
    let mem_end = memory();
    let (t_c, t_p) = (c.time(), p.time());
    let rms_ref = (se_ref / n_ref.max(1) as f64).sqrt();
    let rms_last = (se_last / n_last.max(1) as f64).sqrt();
    let theory = {
        let m = AdaptiveFeedforward::default();
        [m.k_ff_pos, m.k_ff_neg]
    };
    let band = [0.9, 1.15];
    let in_band =
        (0..2).all(|i| z_min[i] >= band[0] * theory[i] && z_max[i] <= band[1] * theory[i]);
    let rms_dev = rms_last / rms_ref - 1.0;
    let end_err = ((t_c - t_end) / t_end)
        .abs()
        .max(((t_p - t_end) / t_end).abs());
    let logged = c.log().messages + p.log().messages;
    let not_ok = c.log().not_ok + p.log().not_ok;
    println!(
        "soak {edition}, T_s = {t_s} s: {n} steps at 1 ms ({hours} h simulated) in {wall:.0} s wall ({:.0}x real time)",
        t_end / wall
    );
    let checks = [
        (non_finite == 0, format!("outputs finite at every step: {non_finite} steps with a non-finite output (first at {first_bad} s)")),
        (in_band, format!(
            "states after the first hour: z_ff_pos {:.4}-{:.4} s/m ({:.3}-{:.3} x A_piston/Q_max), z_ff_neg {:.4}-{:.4} s/m ({:.3}-{:.3} x A_annulus/Q_max); band {}-{} x",
            z_min[0], z_max[0], z_min[0] / theory[0], z_max[0] / theory[0],
            z_min[1], z_max[1], z_min[1] / theory[1], z_max[1] / theory[1], band[0], band[1]
        )),
        (rms_dev.abs() < 0.05, format!(
            "RMS e 800-1000 s {:.4} mm, last hour {:.4} mm ({:+.3} %)",
            rms_ref * 1e3, rms_last * 1e3, rms_dev * 100.0
        )),
        (end_err < 1e-9, format!("end time: controller {t_c} s, plant {t_p} s (relative error {end_err:.1e})")),
        (mem_end.0 <= mem_hour.0 + 64 && mem_end.1 <= mem_hour.1, format!(
            "memory after the first hour / at the end: RSS {} / {} KiB, heap in use {} / {} B",
            mem_hour.0, mem_end.0, mem_hour.1, mem_end.1
        )),
        (not_ok == 0, format!(
            "messages logged after initialization: {logged}, with a status other than OK: {not_ok} {}",
            c.log().last.clone() + &p.log().last
        )),
    ];
    let mut all = true;
    for (ok, what) in &checks {
        println!("  {} {what}", if *ok { "ok  " } else { "FAIL" });
        all &= ok;
    }
    all
}

/// The number of declared variables of a model (the VR of the 3.0 `time` variable).
trait VariablesLen {
    fn variables_len() -> u32;
}

impl<M: fmi::Model> VariablesLen for M {
    fn variables_len() -> u32 {
        M::variables().len() as u32
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map(String::as_str).unwrap_or("both");
    let hours: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(24.0);
    let t_s: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let lib_c = args
        .get(4)
        .cloned()
        .unwrap_or_else(|| default_library("adaptive_feedforward"));
    let lib_p = args
        .get(5)
        .cloned()
        .unwrap_or_else(|| default_library("knuckle_cylinder"));
    let (lc, lp) = (Lib::open(&lib_c), Lib::open(&lib_p));
    let mut ok = true;
    for (name, fmi3) in [("fmi2", false), ("fmi3", true)] {
        if which == "both" || which == name {
            ok &= soak(fmi3, hours, t_s, &lc, &lp);
        }
    }
    if !ok {
        std::process::exit(1);
    }
}
