//! The importer's stepping loops of the child processes: set-up and warm-up with the filter
//! off, then the loop under the filter. Everything after `filter_or_skip` calls only the FMUs
//! and writes to fixed-size buffers on the stack.

use super::common::{self, fmi3, CallbackFunctions, EventInfo, Vr};
use super::{filter_or_skip, logger2, logger3, ok, put, STEPS};
use std::ffi::{c_void, CStr, CString};
use std::ptr::{null, null_mut};

/// The nine continuous states of the plant, in the order of its state vector.
const STATES: [&str; 9] = [
    "x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s",
];

/// One co-simulation instance of either edition, as the loops use it.
enum Cs {
    Two(&'static common::Api, common::Component),
    Three(&'static fmi3::Api3, fmi3::Instance),
}

/// A C string that lives as long as the process (so that no free happens under the filter).
fn cstr(s: &str) -> &'static CStr {
    Box::leak(CString::new(s).unwrap().into_boxed_c_str())
}

impl Cs {
    /// Instantiate (logging on, every category), set the real parameters, initialize at 0.
    fn new(fmi3: bool, controller: bool, params: &[(&str, f64)]) -> Cs {
        let fmu = if controller {
            common::controller()
        } else {
            common::plant()
        };
        let (name, guid, res) = (cstr("rt"), cstr(fmu.guid()), cstr("file:///nonexistent"));
        let vrs: Vec<(Vr, f64)> = params.iter().map(|&(n, v)| (fmu.vr(n), v)).collect();
        // (dropped here, before any filter)
        // SAFETY: the standard calling sequence with pointers valid for each call; the callback
        // structure is leaked (FMI 2.0 keeps a pointer to it for the instance's lifetime).
        unsafe {
            if fmi3 {
                let f3 = if controller {
                    fmi3::controller3()
                } else {
                    fmi3::plant3()
                };
                let api = &f3.api;
                let token = cstr(&f3.token);
                let i = (api.instantiate_co_simulation)(
                    name.as_ptr(),
                    token.as_ptr(),
                    res.as_ptr(),
                    false,
                    true,
                    false,
                    false,
                    null(),
                    0,
                    null_mut(),
                    logger3 as *const c_void,
                    null(),
                );
                assert!(!i.is_null(), "fmi3InstantiateCoSimulation");
                ok(
                    (api.set_debug_logging)(i, true, 0, null()),
                    "fmi3SetDebugLogging",
                );
                ok(
                    (api.enter_initialization_mode)(i, false, 0.0, 0.0, false, 0.0),
                    "fmi3EnterInitializationMode",
                );
                for (vr, v) in vrs {
                    ok((api.set_float64)(i, &vr, 1, &v, 1), "fmi3SetFloat64");
                }
                ok(
                    (api.exit_initialization_mode)(i),
                    "fmi3ExitInitializationMode",
                );
                Cs::Three(api, i)
            } else {
                let api = &fmu.api;
                let c = instantiate2(api, common::CO_SIMULATION, name, guid, res);
                for (vr, v) in vrs {
                    ok((api.set_real)(c, &vr, 1, &v), "fmi2SetReal");
                }
                ok(
                    (api.exit_initialization_mode)(c),
                    "fmi2ExitInitializationMode",
                );
                Cs::Two(api, c)
            }
        }
    }

    fn set(&self, vrs: &[Vr], v: &[f64]) {
        // SAFETY: arrays of the given lengths on a live instance.
        unsafe {
            match *self {
                Cs::Two(a, c) => ok((a.set_real)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()), "set"),
                Cs::Three(a, i) => ok(
                    (a.set_float64)(i, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()),
                    "set",
                ),
            }
        }
    }

    fn get(&self, vrs: &[Vr], v: &mut [f64]) {
        // SAFETY: arrays of the given lengths on a live instance.
        unsafe {
            match *self {
                Cs::Two(a, c) => ok(
                    (a.get_real)(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()),
                    "get",
                ),
                Cs::Three(a, i) => ok(
                    (a.get_float64)(i, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()),
                    "get",
                ),
            }
        }
    }

    fn step(&self, t: f64, h: f64) {
        // SAFETY: a live instance in its stepping state; out-pointers to locals.
        unsafe {
            match *self {
                Cs::Two(a, c) => ok((a.do_step)(c, t, h, 1), "DoStep"),
                Cs::Three(a, i) => {
                    let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
                    ok(
                        (a.do_step)(i, t, h, true, &mut ev, &mut term, &mut early, &mut last),
                        "DoStep",
                    )
                }
            }
        }
    }
}

/// The FMI 2.0 callbacks of every instance: the test's logger, no memory functions (the layer
/// allocates with Rust's allocator), leaked.
/// fmi2Instantiate of `kind` (logging on, every category), fmi2SetupExperiment at t = 0 and
/// fmi2EnterInitializationMode: the instance in Initialization Mode.
///
/// # Safety
/// `api` is the FMI 2.0 API of a loaded FMU whose GUID is `guid`.
unsafe fn instantiate2(
    api: &common::Api,
    kind: std::ffi::c_int,
    name: &CStr,
    guid: &CStr,
    res: &CStr,
) -> common::Component {
    let c = (api.instantiate)(
        name.as_ptr(),
        kind,
        guid.as_ptr(),
        res.as_ptr(),
        callbacks(),
        0,
        1,
    );
    assert!(!c.is_null(), "fmi2Instantiate (type {kind})");
    ok(
        (api.set_debug_logging)(c, 1, 0, null()),
        "fmi2SetDebugLogging",
    );
    ok(
        (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
        "fmi2SetupExperiment",
    );
    ok(
        (api.enter_initialization_mode)(c),
        "fmi2EnterInitializationMode",
    );
    c
}

fn callbacks() -> *const CallbackFunctions {
    Box::leak(Box::new(CallbackFunctions {
        logger: logger2 as *const c_void,
        allocate_memory: null(),
        free_memory: null(),
        step_finished: null(),
        component_environment: null_mut(),
    }))
}

/// The closed loop at 1 ms: the plant driven by a controller with T_s = 0, and a second
/// controller with T_s = 5 ms observing the same stroke (samples every fifth step, holds in
/// between). Returns (steps under the filter, final stroke).
pub fn co_simulation(fmi3: bool) -> (usize, f64) {
    let c = Cs::new(fmi3, true, &[]);
    let c5 = Cs::new(fmi3, true, &[("T_s", 5e-3)]);
    let p = Cs::new(fmi3, false, &[]);
    let (cf, pf) = (common::controller(), common::plant());
    let c_x = [cf.vr("x")];
    let c_out = ["u", "e", "z_ff_pos", "z_ff_neg", "x_ref", "v_ref"].map(|n| cf.vr(n));
    let p_u = [pf.vr("u")];
    let p_out = ["x", "v", "p_A", "p_B", "Q_in", "F_cyl"].map(|n| pf.vr(n));
    let (mut co, mut co5, mut po) = ([0.0; 6], [0.0; 6], [0.52, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let h = 1e-3;
    let mut step = |k: usize| {
        let t = k as f64 * h;
        c.set(&c_x, &po[..1]);
        c5.set(&c_x, &po[..1]);
        c.step(t, h);
        c5.step(t, h);
        c.get(&c_out, &mut co);
        c5.get(&c_out, &mut co5);
        p.set(&p_u, &co[..1]);
        p.step(t, h);
        p.get(&p_out, &mut po);
    };
    for k in 0..1000 {
        step(k);
    }
    filter_or_skip();
    for k in 1000..1000 + STEPS {
        step(k);
    }
    if !(po[0] < 0.5 && co5[2] != 0.0) {
        say!(
            "FAILED: the loop did not move: x = {}, z = {}\n",
            po[0],
            co5[2]
        );
        // SAFETY: _exit ends the process at once.
        unsafe { libc::_exit(3) };
    }
    (STEPS, po[0])
}

/// The plant in Model Exchange, explicit Euler at 0.1 ms, with a controller (co-simulation,
/// T_s = 1 ms) stepped every tenth substep. Returns (substeps under the filter, final stroke).
pub fn model_exchange(fmi3: bool) -> (usize, f64) {
    let c = Cs::new(fmi3, true, &[("T_s", 1e-3)]);
    let (cf, pf) = (common::controller(), common::plant());
    // arrays, not Vecs: nothing is freed after the loop either
    let states: [Vr; 9] = STATES.map(|n| pf.vr(n));
    let ders: [Vr; 9] = STATES.map(|n| pf.vr(&format!("der({n})")));
    let p_u = pf.vr("u");
    let outs = ["x", "v", "p_A", "Q_in", "der(p_A)"].map(|n| pf.vr(n));
    let (c_x, c_u) = ([cf.vr("x")], [cf.vr("u")]);
    let (name, guid, res) = (cstr("rt-me"), cstr(pf.guid()), cstr("file:///nonexistent"));
    let (mut x, mut dx, mut out, mut jcol, mut u) = ([0.0; 9], [0.0; 9], [0.0; 5], [0.0; 9], [0.0]);
    let hs = 1e-4;
    // SAFETY: the standard calling sequences of Model Exchange with arrays of the declared sizes.
    unsafe {
        if fmi3 {
            let api = &fmi3::plant3().api;
            let token = cstr(&fmi3::plant3().token);
            let i = (api.instantiate_model_exchange)(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                true,
                null_mut(),
                logger3 as *const c_void,
            );
            assert!(!i.is_null(), "fmi3InstantiateModelExchange");
            ok(
                (api.set_debug_logging)(i, true, 0, null()),
                "fmi3SetDebugLogging",
            );
            ok(
                (api.enter_initialization_mode)(i, false, 0.0, 0.0, false, 0.0),
                "fmi3EnterInitializationMode",
            );
            ok(
                (api.exit_initialization_mode)(i),
                "fmi3ExitInitializationMode",
            );
            let mut flags = [0u8; 5];
            let mut next = 0.0;
            let [a, b, cc, d, e] = &mut flags;
            ok(
                (api.update_discrete_states)(i, a, b, cc, d, e, &mut next),
                "fmi3UpdateDiscreteStates",
            );
            ok(
                (api.enter_continuous_time_mode)(i),
                "fmi3EnterContinuousTimeMode",
            );
            ok(
                (api.get_continuous_states)(i, x.as_mut_ptr(), 9),
                "fmi3GetContinuousStates",
            );
            let mut step = |k: usize| {
                let t = k as f64 * hs;
                if k.is_multiple_of(10) {
                    c.set(&c_x, &x[..1]);
                    c.step(t, 10.0 * hs);
                    c.get(&c_u, &mut u);
                }
                ok((api.set_time)(i, t), "fmi3SetTime");
                ok(
                    (api.set_continuous_states)(i, x.as_ptr(), 9),
                    "fmi3SetContinuousStates",
                );
                ok(
                    (api.set_float64)(i, &p_u, 1, u.as_ptr(), 1),
                    "fmi3SetFloat64",
                );
                ok(
                    (api.get_continuous_state_derivatives)(i, dx.as_mut_ptr(), 9),
                    "fmi3GetContinuousStateDerivatives",
                );
                ok(
                    (api.get_float64)(i, outs.as_ptr(), 5, out.as_mut_ptr(), 5),
                    "fmi3GetFloat64",
                );
                let (mut enter, mut term) = (0u8, 0u8);
                ok(
                    (api.completed_integrator_step)(i, true, &mut enter, &mut term),
                    "fmi3CompletedIntegratorStep",
                );
                let col = states[k % 9];
                ok(
                    (api.get_directional_derivative)(
                        i,
                        ders.as_ptr(),
                        9,
                        &col,
                        1,
                        &1.0,
                        1,
                        jcol.as_mut_ptr(),
                        9,
                    ),
                    "fmi3GetDirectionalDerivative",
                );
                for j in 0..9 {
                    x[j] += hs * dx[j];
                }
            };
            for k in 0..1000 {
                step(k);
            }
            filter_or_skip();
            for k in 1000..1000 + STEPS {
                step(k);
            }
        } else {
            let api = &pf.api;
            let cp = instantiate2(api, common::MODEL_EXCHANGE, name, guid, res);
            ok(
                (api.exit_initialization_mode)(cp),
                "fmi2ExitInitializationMode",
            );
            let mut info = EventInfo::default();
            ok(
                (api.new_discrete_states)(cp, &mut info),
                "fmi2NewDiscreteStates",
            );
            ok(
                (api.enter_continuous_time_mode)(cp),
                "fmi2EnterContinuousTimeMode",
            );
            ok(
                (api.get_continuous_states)(cp, x.as_mut_ptr(), 9),
                "fmi2GetContinuousStates",
            );
            let mut step = |k: usize| {
                let t = k as f64 * hs;
                if k.is_multiple_of(10) {
                    c.set(&c_x, &x[..1]);
                    c.step(t, 10.0 * hs);
                    c.get(&c_u, &mut u);
                }
                ok((api.set_time)(cp, t), "fmi2SetTime");
                ok(
                    (api.set_continuous_states)(cp, x.as_ptr(), 9),
                    "fmi2SetContinuousStates",
                );
                ok((api.set_real)(cp, &p_u, 1, u.as_ptr()), "fmi2SetReal");
                ok(
                    (api.get_derivatives)(cp, dx.as_mut_ptr(), 9),
                    "fmi2GetDerivatives",
                );
                ok(
                    (api.get_real)(cp, outs.as_ptr(), 5, out.as_mut_ptr()),
                    "fmi2GetReal",
                );
                let (mut enter, mut term) = (0, 0);
                ok(
                    (api.completed_integrator_step)(cp, 1, &mut enter, &mut term),
                    "fmi2CompletedIntegratorStep",
                );
                let col = states[k % 9];
                ok(
                    (api.get_directional_derivative)(
                        cp,
                        ders.as_ptr(),
                        9,
                        &col,
                        1,
                        &1.0,
                        jcol.as_mut_ptr(),
                    ),
                    "fmi2GetDirectionalDerivative",
                );
                for j in 0..9 {
                    x[j] += hs * dx[j];
                }
            };
            for k in 0..1000 {
                step(k);
            }
            filter_or_skip();
            for k in 1000..1000 + STEPS {
                step(k);
            }
        }
    }
    if !(x[0] < 0.5 && out[0] == x[0] - hs * dx[0]) {
        say!("FAILED: the cylinder did not move: x = {}\n", x[0]);
        // SAFETY: _exit ends the process at once.
        unsafe { libc::_exit(3) };
    }
    (STEPS, x[0])
}

/// The largest controller step (10^6 samples at T_s = 1 ms) and a 10 s plant step (3·10^4
/// substeps), FMI 2.0, under the filter. Returns (samples, final z_ff_neg).
pub fn bound() -> (usize, f64) {
    let c = Cs::new(false, true, &[("T_s", 1e-3)]);
    let p = Cs::new(false, false, &[]);
    let cf = common::controller();
    let z = [cf.vr("z_ff_neg")];
    let mut zv = [0.0];
    c.step(0.0, 1e-3);
    p.step(0.0, 1e-3);
    c.get(&z, &mut zv);
    filter_or_skip();
    // 1000 s at x = 0.52 held: the generator moves, the error adapts z_ff_neg.
    c.step(1e-3, 1000.0);
    p.step(1e-3, 10.0);
    c.get(&z, &mut zv);
    (1_000_000, zv[0])
}
