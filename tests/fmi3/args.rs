//! FMI 3.0 misuse through the C ABI: NULL for every pointer argument, unknown and wrong-type
//! value references, nValues != nValueReferences, non-finite and out-of-range values, bad
//! steps, and the independent variable `time`.
//!
//! Needs `bash scripts/build_fmus.sh` first.

use crate::common;

use common::fmi3::*;
use common::VarInfo;
use model_description::Causality;
use std::ffi::{c_char, c_int};
use std::time::{Duration, Instant};

fn both() -> [&'static Fmu3; 2] {
    [controller3(), plant3()]
}

/// Call `f` on a fresh instance in Step Mode; expect fmi3Error with a message naming `func`
/// and containing `words`; afterwards fmi3Reset works and the instance runs.
fn expect_refused(fmu: &'static Fmu3, func: &str, words: &[&str], f: &dyn Fn(&Inst3) -> Status) {
    let i = Inst3::cs_initialized(fmu, "refused", &[]);
    let s = f(&i);
    i.expect(s, ERROR, func, words);
    i.ok(i.reset(), &format!("fmi3Reset after {func}"));
    i.init(&[]);
    i.run(0, 3, 0);
}

/// A NULL instance for every function: fmi3Error (nobody to tell), no crash.
#[test]
fn null_instance_everywhere() {
    for fmu in both() {
        let a = &fmu.api;
        let n: Instance = std::ptr::null_mut();
        let vr = [0u32];
        let v = vr.as_ptr();
        let mut d = [0f64; 4];
        let dp = d.as_mut_ptr();
        let mut u8s = [0u8; 8];
        let bp = u8s.as_mut_ptr();
        let mut sz = 0usize;
        let mut st: FmuState = std::ptr::null_mut();
        let mut u64s = [0u64; 2];
        let up = u64s.as_mut_ptr();
        let mut q = [0 as c_int; 2];
        let mut strs = [std::ptr::null::<c_char>(); 2];
        let mut bins = [std::ptr::null::<u8>(); 2];
        let ord = [1i32];
        let statuses = unsafe {
            (a.free_instance)(n);
            [
                (a.set_debug_logging)(n, true, 0, std::ptr::null()),
                (a.enter_initialization_mode)(n, false, 0.0, 0.0, false, 0.0),
                (a.exit_initialization_mode)(n),
                (a.enter_event_mode)(n),
                (a.terminate)(n),
                (a.reset)(n),
                (a.get_float32)(n, v, 1, dp as *mut f32, 1),
                (a.get_float64)(n, v, 1, dp, 1),
                (a.get_int8)(n, v, 1, bp as *mut i8, 1),
                (a.get_uint8)(n, v, 1, bp, 1),
                (a.get_int16)(n, v, 1, bp as *mut i16, 1),
                (a.get_uint16)(n, v, 1, bp as *mut u16, 1),
                (a.get_int32)(n, v, 1, bp as *mut i32, 1),
                (a.get_uint32)(n, v, 1, bp as *mut u32, 1),
                (a.get_int64)(n, v, 1, bp as *mut i64, 1),
                (a.get_uint64)(n, v, 1, bp as *mut u64, 1),
                (a.get_boolean)(n, v, 1, bp, 1),
                (a.get_string)(n, v, 1, strs.as_mut_ptr(), 1),
                (a.get_binary)(n, v, 1, &mut sz, bins.as_mut_ptr(), 1),
                (a.get_clock)(n, v, 1, bp),
                (a.set_float32)(n, v, 1, dp as *const f32, 1),
                (a.set_float64)(n, v, 1, dp, 1),
                (a.set_int8)(n, v, 1, bp as *const i8, 1),
                (a.set_uint8)(n, v, 1, bp, 1),
                (a.set_int16)(n, v, 1, bp as *const i16, 1),
                (a.set_uint16)(n, v, 1, bp as *const u16, 1),
                (a.set_int32)(n, v, 1, bp as *const i32, 1),
                (a.set_uint32)(n, v, 1, bp as *const u32, 1),
                (a.set_int64)(n, v, 1, bp as *const i64, 1),
                (a.set_uint64)(n, v, 1, bp as *const u64, 1),
                (a.set_boolean)(n, v, 1, bp, 1),
                (a.set_string)(n, v, 1, strs.as_ptr(), 1),
                (a.set_binary)(n, v, 1, &sz, bins.as_ptr(), 1),
                (a.set_clock)(n, v, 1, bp),
                (a.get_number_of_variable_dependencies)(n, 0, &mut sz),
                (a.get_variable_dependencies)(
                    n,
                    0,
                    &mut sz,
                    up as *mut u32,
                    &mut sz,
                    q.as_mut_ptr(),
                    1,
                ),
                (a.get_fmu_state)(n, &mut st),
                (a.set_fmu_state)(n, st),
                (a.free_fmu_state)(n, &mut st),
                (a.serialized_fmu_state_size)(n, st, &mut sz),
                (a.serialize_fmu_state)(n, st, bp, 8),
                (a.deserialize_fmu_state)(n, bp, 8, &mut st),
                (a.get_directional_derivative)(n, v, 1, v, 1, dp, 1, dp, 1),
                (a.get_adjoint_derivative)(n, v, 1, v, 1, dp, 1, dp, 1),
                (a.enter_configuration_mode)(n),
                (a.exit_configuration_mode)(n),
                (a.get_interval_decimal)(n, v, 1, dp, q.as_mut_ptr()),
                (a.get_interval_fraction)(n, v, 1, up, up, q.as_mut_ptr()),
                (a.get_shift_decimal)(n, v, 1, dp),
                (a.get_shift_fraction)(n, v, 1, up, up),
                (a.set_interval_decimal)(n, v, 1, dp),
                (a.set_interval_fraction)(n, v, 1, up, up),
                (a.set_shift_decimal)(n, v, 1, dp),
                (a.set_shift_fraction)(n, v, 1, up, up),
                (a.evaluate_discrete_states)(n),
                (a.update_discrete_states)(n, bp, bp, bp, bp, bp, dp),
                (a.enter_continuous_time_mode)(n),
                (a.completed_integrator_step)(n, true, bp, bp),
                (a.set_time)(n, 0.0),
                (a.set_continuous_states)(n, dp, 1),
                (a.get_continuous_state_derivatives)(n, dp, 1),
                (a.get_event_indicators)(n, dp, 1),
                (a.get_continuous_states)(n, dp, 1),
                (a.get_nominals_of_continuous_states)(n, dp, 1),
                (a.get_number_of_event_indicators)(n, &mut sz),
                (a.get_number_of_continuous_states)(n, &mut sz),
                (a.enter_step_mode)(n),
                (a.get_output_derivatives)(n, v, 1, ord.as_ptr(), dp, 1),
                (a.do_step)(n, 0.0, 1e-3, true, bp, bp, bp, dp),
                (a.activate_model_partition)(n, 0, 0.0),
            ]
        };
        assert_eq!(statuses.len(), 70);
        for (k, s) in statuses.iter().enumerate() {
            assert_eq!(*s, ERROR, "{}: function #{k} with a NULL instance", fmu.id);
        }
        assert!(st.is_null());
    }
}

/// The first variable of an FMI 3.0 type, else the first Float64 input.
fn var_of(fmu: &Fmu3, ty: &str) -> VarInfo {
    let vars = fmu.vars();
    vars.iter()
        .find(|v| common::calls3::type3(v.type_name) == ty)
        .or_else(|| vars.iter().find(|v| v.causality == Causality::Input))
        .cloned()
        .unwrap()
}

/// `p`, or NULL if `null`.
fn or_null<T>(null: bool, p: *const T) -> *const T {
    if null {
        std::ptr::null()
    } else {
        p
    }
}

/// `p`, or NULL if `null`.
fn or_null_mut<T>(null: bool, p: *mut T) -> *mut T {
    if null {
        std::ptr::null_mut()
    } else {
        p
    }
}

type Case<'a> = (&'a str, Box<dyn Fn(&Inst3) -> Status + 'a>);

/// Every pointer argument NULL (with a nonzero count) on a live instance.
#[test]
fn null_pointer_arguments() {
    for fmu in both() {
        let a = &fmu.api;
        let out = [fmu.output_vrs()[0]];
        let input = [var_of(fmu, "Float64").vr];
        let vi32 = [var_of(fmu, "Int32").vr];
        let vi64 = [var_of(fmu, "Int64").vr];
        let vb = [var_of(fmu, "Boolean").vr];
        let mut cases: Vec<Case> = Vec::new();
        macro_rules! case {
            ($name:expr, $f:expr) => {
                cases.push(($name, Box::new($f)))
            };
        }
        // A typed getter with a NULL valueReferences and with a NULL values array.
        macro_rules! get_nulls {
            ($name:literal, $get:ident, $vr:ident, $zero:expr) => {
                case!($name, |i: &Inst3| unsafe {
                    (a.$get)(i.c, std::ptr::null(), 1, [$zero].as_mut_ptr(), 1)
                });
                case!($name, |i: &Inst3| unsafe {
                    (a.$get)(i.c, $vr.as_ptr(), 1, std::ptr::null_mut(), 1)
                });
            };
        }
        // A typed setter with a NULL values array.
        macro_rules! set_null_values {
            ($name:literal, $set:ident, $vr:ident) => {
                case!($name, |i: &Inst3| unsafe {
                    (a.$set)(i.c, $vr.as_ptr(), 1, std::ptr::null(), 1)
                });
            };
        }
        case!("fmi3SetDebugLogging", |i: &Inst3| unsafe {
            (a.set_debug_logging)(i.c, true, 2, std::ptr::null())
        });
        case!("fmi3SetDebugLogging", |i: &Inst3| unsafe {
            (a.set_debug_logging)(i.c, true, 1, [std::ptr::null()].as_ptr())
        });
        get_nulls!("fmi3GetFloat64", get_float64, out, 0.0);
        get_nulls!("fmi3GetInt32", get_int32, vi32, 0);
        get_nulls!("fmi3GetInt64", get_int64, vi64, 0);
        get_nulls!("fmi3GetBoolean", get_boolean, vb, 0);
        case!("fmi3GetString", |i: &Inst3| unsafe {
            (a.get_string)(i.c, out.as_ptr(), 1, std::ptr::null_mut(), 1)
        });
        case!("fmi3SetFloat64", |i: &Inst3| unsafe {
            (a.set_float64)(i.c, std::ptr::null(), 1, [0.0].as_ptr(), 1)
        });
        set_null_values!("fmi3SetFloat64", set_float64, input);
        set_null_values!("fmi3SetInt32", set_int32, vi32);
        set_null_values!("fmi3SetInt64", set_int64, vi64);
        set_null_values!("fmi3SetBoolean", set_boolean, vb);
        case!("fmi3SetString", |i: &Inst3| unsafe {
            (a.set_string)(i.c, out.as_ptr(), 1, [std::ptr::null()].as_ptr(), 1)
        });
        case!("fmi3GetFMUState", |i: &Inst3| unsafe {
            (a.get_fmu_state)(i.c, std::ptr::null_mut())
        });
        case!("fmi3SetFMUState", |i: &Inst3| unsafe {
            (a.set_fmu_state)(i.c, std::ptr::null_mut())
        });
        case!("fmi3FreeFMUState", |i: &Inst3| unsafe {
            (a.free_fmu_state)(i.c, std::ptr::null_mut())
        });
        case!("fmi3SerializedFMUStateSize", |i: &Inst3| unsafe {
            (a.serialized_fmu_state_size)(i.c, std::ptr::null_mut(), &mut 0)
        });
        case!("fmi3SerializedFMUStateSize", |i: &Inst3| {
            let (s, mut st) = i.get_state();
            i.ok(s, "fmi3GetFMUState");
            let r = unsafe { (a.serialized_fmu_state_size)(i.c, st, std::ptr::null_mut()) };
            let _ = i.free_state(&mut st);
            r
        });
        case!("fmi3SerializeFMUState", |i: &Inst3| unsafe {
            (a.serialize_fmu_state)(i.c, std::ptr::null_mut(), [0u8; 64].as_mut_ptr(), 64)
        });
        case!("fmi3SerializeFMUState", |i: &Inst3| {
            let (s, mut st) = i.get_state();
            i.ok(s, "fmi3GetFMUState");
            let r = unsafe { (a.serialize_fmu_state)(i.c, st, std::ptr::null_mut(), 1 << 20) };
            let _ = i.free_state(&mut st);
            r
        });
        case!("fmi3DeserializeFMUState", |i: &Inst3| unsafe {
            (a.deserialize_fmu_state)(i.c, std::ptr::null(), 100, &mut std::ptr::null_mut())
        });
        case!("fmi3DeserializeFMUState", |i: &Inst3| unsafe {
            (a.deserialize_fmu_state)(i.c, [0u8; 100].as_ptr(), 100, std::ptr::null_mut())
        });
        // fmi3DoStep with each of its four output pointers NULL in turn (lastSuccessfulTime,
        // eventHandlingNeeded, terminateSimulation, earlyReturn).
        for null in [3, 0, 1, 2] {
            case!("fmi3DoStep", move |i: &Inst3| unsafe {
                let (mut x, mut y, mut z, mut t) = (0u8, 0u8, 0u8, 0.0);
                (a.do_step)(
                    i.c,
                    0.0,
                    i.fmu.step_size(),
                    true,
                    or_null_mut(null == 0, &mut x),
                    or_null_mut(null == 1, &mut y),
                    or_null_mut(null == 2, &mut z),
                    or_null_mut(null == 3, &mut t),
                )
            });
        }
        case!("fmi3GetOutputDerivatives", |i: &Inst3| unsafe {
            (a.get_output_derivatives)(
                i.c,
                out.as_ptr(),
                1,
                std::ptr::null(),
                std::ptr::null_mut(),
                1,
            )
        });
        if fmu.provides_directional_derivatives() {
            for (name, g) in [
                ("fmi3GetDirectionalDerivative", a.get_directional_derivative),
                ("fmi3GetAdjointDerivative", a.get_adjoint_derivative),
            ] {
                // Each of unknowns, knowns, seed and sensitivity NULL in turn.
                for null in 0..4 {
                    let (u, k) = (out, input);
                    case!(name, move |i: &Inst3| unsafe {
                        let (seed, mut sens) = ([1.0], [0.0]);
                        g(
                            i.c,
                            or_null(null == 0, u.as_ptr()),
                            1,
                            or_null(null == 1, k.as_ptr()),
                            1,
                            or_null(null == 2, seed.as_ptr()),
                            1,
                            or_null_mut(null == 3, sens.as_mut_ptr()),
                            1,
                        )
                    });
                }
            }
        }
        for (func, f) in &cases {
            let words: &[&str] = if func.contains("OutputDerivatives") {
                &[]
            } else {
                &["NULL"]
            };
            expect_refused(fmu, func, words, f.as_ref());
        }
        // Zero-length arrays may be NULL; fmi3FreeFMUState(&NULL) does nothing.
        let i = Inst3::cs_initialized(fmu, "empty", &[]);
        unsafe {
            i.ok(
                (a.get_float64)(i.c, std::ptr::null(), 0, std::ptr::null_mut(), 0),
                "fmi3GetFloat64(n=0)",
            );
            i.ok(
                (a.set_float64)(i.c, std::ptr::null(), 0, std::ptr::null(), 0),
                "fmi3SetFloat64(n=0)",
            );
            i.ok(
                (a.set_debug_logging)(i.c, false, 0, std::ptr::null()),
                "fmi3SetDebugLogging(n=0)",
            );
            let mut st: FmuState = std::ptr::null_mut();
            i.ok((a.free_fmu_state)(i.c, &mut st), "fmi3FreeFMUState(&NULL)");
        }
        i.run(0, 3, 0);
    }
}

/// Model Exchange arrays NULL (the plant).
#[test]
fn null_pointer_arguments_me() {
    let fmu = plant3();
    let a = &fmu.api;
    let nx = fmu.nx();
    type MeCase<'a> = (&'a str, Box<dyn Fn(&Inst3) -> Status + 'a>);
    let cases: Vec<MeCase> = vec![
        (
            "fmi3SetContinuousStates",
            Box::new(|i| unsafe { (a.set_continuous_states)(i.c, std::ptr::null(), nx) }),
        ),
        (
            "fmi3GetContinuousStates",
            Box::new(|i| unsafe { (a.get_continuous_states)(i.c, std::ptr::null_mut(), nx) }),
        ),
        (
            "fmi3GetContinuousStateDerivatives",
            Box::new(|i| unsafe {
                (a.get_continuous_state_derivatives)(i.c, std::ptr::null_mut(), nx)
            }),
        ),
        (
            "fmi3GetNominalsOfContinuousStates",
            Box::new(|i| unsafe {
                (a.get_nominals_of_continuous_states)(i.c, std::ptr::null_mut(), nx)
            }),
        ),
        (
            "fmi3GetNumberOfContinuousStates",
            Box::new(|i| unsafe { (a.get_number_of_continuous_states)(i.c, std::ptr::null_mut()) }),
        ),
        (
            "fmi3GetNumberOfEventIndicators",
            Box::new(|i| unsafe { (a.get_number_of_event_indicators)(i.c, std::ptr::null_mut()) }),
        ),
        (
            "fmi3CompletedIntegratorStep",
            Box::new(|i| unsafe {
                (a.completed_integrator_step)(i.c, true, std::ptr::null_mut(), &mut 0)
            }),
        ),
        (
            "fmi3CompletedIntegratorStep",
            Box::new(|i| unsafe {
                (a.completed_integrator_step)(i.c, true, &mut 0, std::ptr::null_mut())
            }),
        ),
    ];
    for (func, f) in &cases {
        let i = me_ctm("me-null");
        let s = f(&i);
        i.expect(s, ERROR, func, &["NULL"]);
        i.ok(i.reset(), "fmi3Reset");
    }
    let i = me_event_mode("uds-null");
    let mut b = [0u8; 4];
    let mut t = 0.0;
    let s = unsafe {
        let [x, y, z, w] = &mut b;
        (a.update_discrete_states)(i.c, std::ptr::null_mut(), x, y, z, w, &mut t)
    };
    i.expect(s, ERROR, "fmi3UpdateDiscreteStates", &["NULL"]);
}

/// A Model Exchange instance of the plant in Event Mode after initialization at t = 0.
fn me_event_mode(name: &str) -> Inst3 {
    let i = Inst3::me(plant3(), name);
    i.init(&[]);
    i
}

/// ... and in Continuous-Time Mode.
fn me_ctm(name: &str) -> Inst3 {
    Inst3::me_continuous_time(plant3(), name)
}

/// Every typed getter and setter with a VR of another type: fmi3Error naming the variable and
/// both types; Enumeration only through Int64, Integer only through Int32, Boolean as 1-byte
/// bool; unknown VRs named by number.
#[test]
fn unknown_and_wrong_type_value_references() {
    for fmu in both() {
        let a = &fmu.api;
        let vars = fmu.vars();
        let unknown = fmu.fmu2.unknown_vr();
        for v in &vars {
            let ty = common::calls3::type3(v.type_name);
            let vr = [v.vr];
            let p = vr.as_ptr();
            let mut buf = [0u64; 4];
            let b = buf.as_mut_ptr();
            let mut sz = [0usize; 2];
            let i = Inst3::cs(fmu, "types");
            i.ok(i.enter_init(0.0, None), "fmi3EnterInitializationMode");
            for (t, name) in [
                ("Float32", "fmi3GetFloat32"),
                ("Float64", "fmi3GetFloat64"),
                ("Int8", "fmi3GetInt8"),
                ("UInt8", "fmi3GetUInt8"),
                ("Int16", "fmi3GetInt16"),
                ("UInt16", "fmi3GetUInt16"),
                ("Int32", "fmi3GetInt32"),
                ("UInt32", "fmi3GetUInt32"),
                ("Int64", "fmi3GetInt64"),
                ("UInt64", "fmi3GetUInt64"),
                ("Boolean", "fmi3GetBoolean"),
                ("String", "fmi3GetString"),
                ("Binary", "fmi3GetBinary"),
            ] {
                buf = [0xAAAA_AAAA_AAAA_AAAA; 4];
                let s = unsafe {
                    match t {
                        "Float32" => (a.get_float32)(i.c, p, 1, b.cast(), 1),
                        "Float64" => (a.get_float64)(i.c, p, 1, b.cast(), 1),
                        "Int8" => (a.get_int8)(i.c, p, 1, b.cast(), 1),
                        "UInt8" => (a.get_uint8)(i.c, p, 1, b.cast(), 1),
                        "Int16" => (a.get_int16)(i.c, p, 1, b.cast(), 1),
                        "UInt16" => (a.get_uint16)(i.c, p, 1, b.cast(), 1),
                        "Int32" => (a.get_int32)(i.c, p, 1, b.cast(), 1),
                        "UInt32" => (a.get_uint32)(i.c, p, 1, b.cast(), 1),
                        "Int64" => (a.get_int64)(i.c, p, 1, b.cast(), 1),
                        "UInt64" => (a.get_uint64)(i.c, p, 1, b.cast(), 1),
                        "Boolean" => (a.get_boolean)(i.c, p, 1, b.cast(), 1),
                        "String" => (a.get_string)(i.c, p, 1, b.cast(), 1),
                        _ => (a.get_binary)(i.c, p, 1, sz.as_mut_ptr(), b.cast(), 1),
                    }
                };
                if t == ty {
                    i.ok(s, &format!("{name}({})", v.name));
                    let bytes: Vec<u8> = buf.iter().flat_map(|w| w.to_ne_bytes()).collect();
                    let width = match t {
                        "Float64" | "Int64" => 8,
                        "Int32" => 4,
                        "Boolean" => 1,
                        _ => 8,
                    };
                    assert!(
                        bytes[width..].iter().all(|x| *x == 0xAA),
                        "{}: {name}({}) wrote more than {width} bytes: {bytes:?}",
                        fmu.id,
                        v.name
                    );
                    if t == "Boolean" {
                        assert!(bytes[0] <= 1, "fmi3Boolean {}", bytes[0]);
                        assert_eq!(bytes[0] as f64, v.start.unwrap(), "{} start", v.name);
                    }
                    if t == "Int64" || t == "Int32" {
                        let x = if t == "Int64" {
                            buf[0] as i64
                        } else {
                            buf[0] as u32 as i32 as i64
                        };
                        // (a calculated parameter has no start value to compare)
                        if let Some(start) = v.start {
                            assert_eq!(x as f64, start, "{} start", v.name);
                        }
                    }
                } else {
                    // The refusal names the variable's type and the function's type.
                    i.expect(s, ERROR, name, &[ty, t]);
                    i.ok(i.reset(), "fmi3Reset");
                    i.ok(i.enter_init(0.0, None), "fmi3EnterInitializationMode");
                }
            }
        }
        // Unknown VRs, alone and after a valid one, get and set.
        let i = Inst3::cs_initialized(fmu, "unknown", &[]);
        let out = fmu.output_vrs()[0];
        let (s, _) = i.get_f64(&[out, unknown]);
        i.expect(s, ERROR, "fmi3GetFloat64", &[&unknown.to_string()]);
        let i = Inst3::cs_initialized(fmu, "unknown", &[]);
        let s = i.set_f64(&[unknown], &[1.0]);
        i.expect(s, ERROR, "fmi3SetFloat64", &[&unknown.to_string()]);
        let i = Inst3::cs_initialized(fmu, "unknown", &[]);
        let s = unsafe { (a.set_int8)(i.c, [unknown].as_ptr(), 1, [1i8].as_ptr(), 1) };
        i.expect(s, ERROR, "fmi3SetInt8", &[]);
        // A Float64 VR through every other setter, before initialization.
        let v = var_of(fmu, "Float64");
        let p = [v.vr];
        let ones = [1u64; 2];
        type Setter<'a> = (&'a str, Box<dyn Fn(Instance) -> Status + 'a>);
        let setters: Vec<Setter> = vec![
            (
                "fmi3SetFloat32",
                Box::new(|c| unsafe { (a.set_float32)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetInt8",
                Box::new(|c| unsafe { (a.set_int8)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetUInt8",
                Box::new(|c| unsafe { (a.set_uint8)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetInt16",
                Box::new(|c| unsafe { (a.set_int16)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetUInt16",
                Box::new(|c| unsafe { (a.set_uint16)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetInt32",
                Box::new(|c| unsafe { (a.set_int32)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetUInt32",
                Box::new(|c| unsafe { (a.set_uint32)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetInt64",
                Box::new(|c| unsafe { (a.set_int64)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetUInt64",
                Box::new(|c| unsafe { (a.set_uint64)(c, p.as_ptr(), 1, ones.as_ptr().cast(), 1) }),
            ),
            (
                "fmi3SetBoolean",
                Box::new(|c| unsafe { (a.set_boolean)(c, p.as_ptr(), 1, [1u8].as_ptr(), 1) }),
            ),
            (
                "fmi3SetString",
                Box::new(|c| unsafe {
                    (a.set_string)(c, p.as_ptr(), 1, [c"x".as_ptr()].as_ptr(), 1)
                }),
            ),
            (
                "fmi3SetBinary",
                Box::new(|c| unsafe {
                    (a.set_binary)(
                        c,
                        p.as_ptr(),
                        1,
                        [1usize].as_ptr(),
                        [[1u8].as_ptr()].as_ptr(),
                        1,
                    )
                }),
            ),
        ];
        for (name, f) in &setters {
            let i = Inst3::cs(fmu, "wrong setter");
            let s = f(i.c);
            i.expect(s, ERROR, name, &[&v.name, "Float64"]);
        }
        // Enumeration through Int32 (and Integer through Int64) is refused.
        for v in fmu.vars() {
            let i = Inst3::cs(fmu, "enum/int");
            match v.type_name {
                "Enumeration" => {
                    let s = unsafe { (a.set_int32)(i.c, [v.vr].as_ptr(), 1, [1].as_ptr(), 1) };
                    i.expect(s, ERROR, "fmi3SetInt32", &[&v.name]);
                }
                "Integer" => {
                    let s = unsafe { (a.set_int64)(i.c, [v.vr].as_ptr(), 1, [1].as_ptr(), 1) };
                    i.expect(s, ERROR, "fmi3SetInt64", &[&v.name]);
                }
                _ => {}
            }
        }
    }
}

/// nValues must equal nValueReferences (no arrays): both directions, get and set.
#[test]
fn n_values_must_equal_n_value_references() {
    for fmu in both() {
        let a = &fmu.api;
        let out = [fmu.output_vrs()[0]];
        let input = [var_of(fmu, "Float64").vr];
        for (nv, what) in [(0usize, "fewer"), (2, "more")] {
            let i = Inst3::cs_initialized(fmu, "nvalues", &[]);
            let mut v = [0.0; 3];
            let s = unsafe { (a.get_float64)(i.c, out.as_ptr(), 1, v.as_mut_ptr(), nv) };
            i.expect(s, ERROR, "fmi3GetFloat64", &["nValues"]);
            let i = Inst3::cs_initialized(fmu, "nvalues", &[]);
            let s = unsafe { (a.set_float64)(i.c, input.as_ptr(), 1, v.as_ptr(), nv) };
            i.expect(s, ERROR, "fmi3SetFloat64", &["nValues"]);
            let _ = what;
        }
        let b = var_of(fmu, "Boolean");
        if b.type_name == "Boolean" {
            let i = Inst3::cs(fmu, "nvalues bool");
            let s = unsafe { (a.set_boolean)(i.c, [b.vr].as_ptr(), 1, [0u8, 0].as_ptr(), 2) };
            i.expect(s, ERROR, "fmi3SetBoolean", &["nValues"]);
        }
        if fmu.provides_directional_derivatives() {
            let i = Inst3::cs_initialized(fmu, "nseed", &[]);
            let mut sens = [0.0; 2];
            let s = unsafe {
                (a.get_directional_derivative)(
                    i.c,
                    out.as_ptr(),
                    1,
                    input.as_ptr(),
                    1,
                    [1.0, 1.0].as_ptr(),
                    2,
                    sens.as_mut_ptr(),
                    1,
                )
            };
            i.expect(s, ERROR, "fmi3GetDirectionalDerivative", &["nSeed"]);
            let i = Inst3::cs_initialized(fmu, "nsens", &[]);
            let s = unsafe {
                (a.get_adjoint_derivative)(
                    i.c,
                    out.as_ptr(),
                    1,
                    input.as_ptr(),
                    1,
                    [1.0].as_ptr(),
                    1,
                    sens.as_mut_ptr(),
                    2,
                )
            };
            i.expect(s, ERROR, "fmi3GetAdjointDerivative", &["nSensitivity"]);
        }
    }
}

/// Non-finite inputs and parameters, and parameters outside [min, max], are refused naming the
/// variable; nothing changes.
#[test]
fn non_finite_and_out_of_range_values() {
    for fmu in both() {
        let input = fmu.fmu2.real_inputs()[0].clone();
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let i = Inst3::cs_initialized(fmu, "nan", &[]);
            i.run(0, 10, 0);
            let before = i.f64(&input.name);
            let s = i.set_f64(&[input.vr], &[x]);
            i.expect(s, ERROR, "fmi3SetFloat64", &[&input.name]);
            assert_eq!(
                i.f64(&input.name).to_bits(),
                before.to_bits(),
                "{} changed",
                input.name
            );
        }
        for p in fmu.fmu2.fixed_real_parameters() {
            for x in [f64::NAN, f64::INFINITY] {
                let i = Inst3::cs(fmu, "param nan");
                let s = i.set_f64(&[p.vr], &[x]);
                i.expect(s, ERROR, "fmi3SetFloat64", &[&p.name]);
            }
            if let Some(lo) = p.min {
                let i = Inst3::cs(fmu, "below");
                let bad = if lo == 0.0 {
                    -1.0
                } else {
                    lo - lo.abs().max(1.0)
                };
                let s = i.set_f64(&[p.vr], &[bad]);
                i.expect(s, ERROR, "fmi3SetFloat64", &[&p.name, "minimum"]);
            }
            if let Some(hi) = p.max {
                let i = Inst3::cs(fmu, "above");
                let s = i.set_f64(&[p.vr], &[hi + hi.abs().max(1.0)]);
                i.expect(s, ERROR, "fmi3SetFloat64", &[&p.name, "maximum"]);
            }
        }
        // Enumeration out of its range through fmi3SetInt64.
        for v in fmu
            .fmu2
            .vars()
            .iter()
            .filter(|v| v.type_name == "Enumeration")
        {
            for bad in [0i64, -1, v.max.unwrap() as i64 + 1, i64::MAX] {
                let i = Inst3::cs(fmu, "enum range");
                let s = unsafe { (fmu.api.set_int64)(i.c, [v.vr].as_ptr(), 1, [bad].as_ptr(), 1) };
                i.expect(s, ERROR, "fmi3SetInt64", &[&v.name]);
            }
            let i = Inst3::cs(fmu, "enum ok");
            let s = unsafe {
                (fmu.api.set_int64)(i.c, [v.vr].as_ptr(), 1, [v.min.unwrap() as i64].as_ptr(), 1)
            };
            i.ok(s, "fmi3SetInt64(min)");
        }
        // A fixed parameter cannot be set in Step Mode; an output never.
        let p = fmu.fmu2.fixed_real_parameters()[0].clone();
        let i = Inst3::cs_initialized(fmu, "fixed", &[]);
        let s = i.set_f64(&[p.vr], &[p.start.unwrap()]);
        i.expect(s, ERROR, "fmi3SetFloat64", &[&p.name]);
        let o = fmu.fmu2.real_outputs()[0].clone();
        let i = Inst3::cs_initialized(fmu, "output", &[]);
        let s = i.set_f64(&[o.vr], &[0.0]);
        i.expect(s, ERROR, "fmi3SetFloat64", &[&o.name]);
    }
}

#[test]
fn bad_step_arguments() {
    for fmu in both() {
        let h = fmu.step_size();
        let cases: [(f64, f64, &[&str]); 9] = [
            (0.0, 0.0, &["communicationStepSize"]),
            (0.0, -h, &["communicationStepSize"]),
            (0.0, f64::NAN, &["communicationStepSize"]),
            (0.0, f64::INFINITY, &["communicationStepSize"]),
            (0.0, f64::NEG_INFINITY, &["communicationStepSize"]),
            (f64::NAN, h, &["currentCommunicationPoint"]),
            (f64::INFINITY, h, &["currentCommunicationPoint"]),
            (0.5, h, &["currentCommunicationPoint"]),
            (-h, h, &["currentCommunicationPoint"]),
        ];
        for (t, hh, words) in cases {
            let i = Inst3::cs_initialized(fmu, "bad step", &[]);
            let t0 = Instant::now();
            let s = i.do_step(t, hh);
            assert!(t0.elapsed() < Duration::from_secs(1));
            i.expect(s, ERROR, "fmi3DoStep", words);
            assert_eq!(i.time(), 0.0, "time moved on a refused step");
        }
        // A step of 1e6 s: the controller samples once; the plant (3e9 substeps) discards it at
        // once, stays in Step Mode at the same time, and the next step of size h works.
        let i = Inst3::cs_initialized(fmu, "huge", &[]);
        i.run(0, 10, 0);
        let t = i.time();
        let t0 = Instant::now();
        let (s, flags, last) = i.do_step_full(t, 1e6);
        assert!(
            t0.elapsed() < Duration::from_secs(1),
            "fmi3DoStep(1e6) took {:?}",
            t0.elapsed()
        );
        if fmu.is_controller() {
            i.ok(s, "fmi3DoStep(1e6)");
            assert_eq!(last, t + 1e6);
        } else {
            i.expect(s, DISCARD, "fmi3DoStep", &["1000000"]);
            let _ = (flags, last);
            assert_eq!(
                i.time().to_bits(),
                t.to_bits(),
                "time after the discarded step"
            );
            i.ok(
                i.do_step(t, fmu.step_size()),
                "fmi3DoStep after fmi3Discard",
            );
        }
        // The stop time is enforced.
        let j = Inst3::cs(fmu, "stop");
        j.ok(
            j.enter_init(0.0, Some(10.0 * h)),
            "fmi3EnterInitializationMode",
        );
        j.ok(j.exit_init(), "fmi3ExitInitializationMode");
        j.run(0, 10, 0);
        let s = j.do_step(10.0 * h, 1.5 * h);
        j.expect(s, ERROR, "fmi3DoStep", &["stopTime"]);
        // Bad experiment arguments of fmi3EnterInitializationMode.
        for (tol_def, tol, start, stop) in [
            (false, 0.0, f64::NAN, None),
            (false, 0.0, 1.0, Some(0.5)),
            (true, -1.0, 0.0, None),
            (true, f64::NAN, 0.0, None),
        ] {
            let i = Inst3::cs(fmu, "setup");
            let s = unsafe {
                (fmu.api.enter_initialization_mode)(
                    i.c,
                    tol_def,
                    tol,
                    start,
                    stop.is_some(),
                    stop.unwrap_or(0.0),
                )
            };
            i.expect(s, ERROR, "fmi3EnterInitializationMode", &[]);
        }
    }
}

/// `time` (VR = number of variables) reads the current time in every state where getting is
/// allowed; setting it is refused with a message; the wrong getter is refused.
#[test]
fn the_time_variable() {
    for fmu in both() {
        let tv = fmu.time_vr();
        let i = Inst3::cs(fmu, "time");
        i.ok(i.enter_init(2.5, None), "fmi3EnterInitializationMode");
        assert_eq!(i.time(), 2.5, "time in Initialization Mode");
        i.ok(i.exit_init(), "fmi3ExitInitializationMode");
        let h = fmu.step_size();
        let mut t = 2.5f64;
        for _ in 0..20 {
            assert_eq!(i.time().to_bits(), t.to_bits());
            i.ok(i.do_step(t, h), "fmi3DoStep");
            t += h;
        }
        let s = i.set_f64(&[tv], &[0.0]);
        i.expect(s, ERROR, "fmi3SetFloat64", &["time"]);
        let j = Inst3::cs(fmu, "time-set-early");
        let s = j.set_f64(&[tv], &[1.0]);
        j.expect(s, ERROR, "fmi3SetFloat64", &["time"]);
        let k = Inst3::cs_initialized(fmu, "time-int", &[]);
        let mut v = [0i32];
        let s = unsafe { (fmu.api.get_int32)(k.c, [tv].as_ptr(), 1, v.as_mut_ptr(), 1) };
        k.expect(s, ERROR, "fmi3GetInt32", &["time", "Float64"]);
        // One past time is unknown.
        let l = Inst3::cs_initialized(fmu, "past-time", &[]);
        let (s, _) = l.get_f64(&[tv + 1]);
        l.expect(s, ERROR, "fmi3GetFloat64", &[&(tv + 1).to_string()]);
    }
    // Model Exchange: fmi3SetTime moves it.
    let i = me_ctm("me-time");
    for t in [0.0, 0.25, 1.5] {
        i.ok(unsafe { (i.fmu.api.set_time)(i.c, t) }, "fmi3SetTime");
        assert_eq!(i.time(), t);
    }
}

/// fmi3SetTime (§3.2.1): the time must be >= startTime, >= the time at the second last
/// fmi3CompletedIntegratorStep and >= the time at the last fmi3EnterEventMode; not finite is
/// refused. All cases are checked, the wrong answers reported together.
#[test]
fn set_time_refuses_going_back_too_far_and_non_finite() {
    let fmu = plant3();
    let a = &fmu.api;
    let mut wrong = Vec::new();
    let mut check = |i: &Inst3, s: Status, what: &str| {
        let log = i.take_log();
        if s != ERROR {
            wrong.push(format!("fmi3SetTime {what}: {}", status_name(s)));
        } else {
            assert_logged3(&log, ERROR, "fmi3SetTime", &[], what);
        }
    };
    for (t, what) in [
        (f64::NAN, "NaN"),
        (f64::INFINITY, "+Inf"),
        (f64::NEG_INFINITY, "-Inf"),
        (-1.0, "-1 before startTime 0"),
    ] {
        let i = me_ctm("set-time");
        let s = unsafe { (a.set_time)(i.c, t) };
        check(&i, s, what);
    }
    // Back over the second last fmi3CompletedIntegratorStep.
    let i = me_ctm("set-time-back");
    let (mut e, mut term) = (0u8, 0u8);
    for t in [0.1, 0.2, 0.3] {
        i.ok(unsafe { (a.set_time)(i.c, t) }, "fmi3SetTime");
        i.ok(
            unsafe { (a.completed_integrator_step)(i.c, true, &mut e, &mut term) },
            "fmi3CompletedIntegratorStep",
        );
    }
    // 0.25 >= 0.2 (second last): allowed; 0.15 < 0.2: refused.
    i.ok(unsafe { (a.set_time)(i.c, 0.25) }, "fmi3SetTime(0.25)");
    let s = unsafe { (a.set_time)(i.c, 0.15) };
    check(
        &i,
        s,
        "0.15 before the second last fmi3CompletedIntegratorStep at 0.2",
    );
    // Back over the last fmi3EnterEventMode.
    let i = me_ctm("set-time-event");
    i.ok(unsafe { (a.set_time)(i.c, 0.5) }, "fmi3SetTime");
    i.ok(unsafe { (a.enter_event_mode)(i.c) }, "fmi3EnterEventMode");
    let mut b = [0u8; 5];
    let mut te = 0.0;
    let s = unsafe {
        let [x, y, z, w, v] = &mut b;
        (a.update_discrete_states)(i.c, x, y, z, w, v, &mut te)
    };
    i.ok(s, "fmi3UpdateDiscreteStates");
    i.ok(
        unsafe { (a.enter_continuous_time_mode)(i.c) },
        "fmi3EnterContinuousTimeMode",
    );
    let s = unsafe { (a.set_time)(i.c, 0.4) };
    check(&i, s, "0.4 before the last fmi3EnterEventMode at 0.5");
    assert!(
        wrong.is_empty(),
        "fmi3SetTime accepted:\n{}",
        wrong.join("\n")
    );
}

/// Does every `ch` in `msg` come in pairs (escaped)?
fn only_doubled(msg: &str, ch: char) -> bool {
    let mut run = 0;
    for c in msg.chars().chain(std::iter::once('\0')) {
        if c == ch {
            run += 1;
        } else {
            if run % 2 == 1 {
                return false;
            }
            run = 0;
        }
    }
    true
}

/// FMI 3.0 logMessage (§2.3.1): no printf formatting, so `%` reaches the logger as it is;
/// `#` is still the escape character of value-reference references (`#<VR>#`), so a literal `#`
/// must come as `##`. The category is one of the model description's log categories.
#[test]
fn log_messages_are_plain_text_with_hash_escaped_and_declared_categories() {
    for fmu in both() {
        let cats: Vec<String> = fmu
            .fmu2
            .md
            .log_categories
            .categories
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let i = Inst3::cs(fmu, "50%_#r1#");
        let bad = std::ffi::CString::new("cat%s#x#").unwrap();
        let s = unsafe { (fmu.api.set_debug_logging)(i.c, true, 1, [bad.as_ptr()].as_ptr()) };
        let log = i.take_log();
        assert_eq!(s, ERROR, "{log:?}");
        assert_eq!(log.len(), 1, "{log:?}");
        let m = log[0].text();
        assert!(m.starts_with("fmi3SetDebugLogging"), "{m:?}");
        assert!(m.contains("cat%s##x##"), "{}: {m:?}", fmu.id);
        assert!(!m.contains("%%"), "{}: `%` doubled in {m:?}", fmu.id);
        assert!(only_doubled(m, '#'), "{}: a single `#` in {m:?}", fmu.id);
        // A wrong token with % and #.
        let mut a = Args3::new(fmu, "token");
        a.token = Some("%d#0#");
        let log = Inst3::try_new(fmu, Kind::Cs, &a)
            .err()
            .expect("wrong token accepted");
        let m = log[0].text();
        assert!(m.contains("%d##0##"), "{}: {m:?}", fmu.id);
        // With logging on, every message (a whole run) has a declared category and escaped `#`.
        let mut a = Args3::new(fmu, "logging #1");
        a.logging_on = true;
        let j = Inst3::try_new(fmu, Kind::Cs, &a).expect("instantiate with logging on");
        j.init(&[]);
        j.run(0, 5, 0);
        let _ = j.do_step(0.0, 0.0);
        let log = j.take_log();
        assert!(!log.is_empty(), "{}: logging on, no message", fmu.id);
        for e in &log {
            let c = e.category.as_deref().unwrap_or("(NULL)");
            assert!(
                cats.iter().any(|x| x == c),
                "{}: undeclared category {c:?}: {e:?}",
                fmu.id
            );
            assert!(only_doubled(e.text(), '#'), "{}: {e:?}", fmu.id);
            assert!(!e.text().contains("%%"), "{}: {e:?}", fmu.id);
        }
    }
}

/// The other model's instance, and memory that is no instance, are refused by the fmi3
/// functions without being touched.
#[test]
fn foreign_instance_pointers_are_refused() {
    for fmu in both() {
        let other = Inst3::cs_initialized(fmu.other(), "foreign", &[]);
        other.run(0, 3, 0);
        let outs = fmu.other().output_vrs();
        let before = other.get_f64(&outs).1;
        let decoy = Box::new([0u64; 1024]);
        let dp = decoy.as_ptr() as *mut std::ffi::c_void;
        let a = &fmu.api;
        for (c, what) in [
            (other.c, "the other model's instance"),
            (dp, "zeroed memory"),
        ] {
            let vr = [0u32, 1];
            let mut v = [0.0f64; 2];
            let mut st: FmuState = std::ptr::null_mut();
            let (mut x, mut y, mut z, mut t) = (0u8, 0u8, 0u8, 0.0);
            let statuses = unsafe {
                [
                    (a.get_float64)(c, vr.as_ptr(), 2, v.as_mut_ptr(), 2),
                    (a.set_float64)(c, vr.as_ptr(), 2, v.as_ptr(), 2),
                    (a.do_step)(c, 0.0, 1e-3, true, &mut x, &mut y, &mut z, &mut t),
                    (a.reset)(c),
                    (a.terminate)(c),
                    (a.get_fmu_state)(c, &mut st),
                    (a.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0),
                ]
            };
            for (k, s) in statuses.iter().enumerate() {
                assert_eq!(*s, ERROR, "{}: call {k} on {what}", fmu.id);
            }
            assert!(st.is_null());
        }
        assert!(decoy.iter().all(|w| *w == 0), "the decoy was written");
        assert_eq!(
            other.get_f64(&outs).1,
            before,
            "the foreign instance changed"
        );
        other.run(3, 3, 0);
    }
}
