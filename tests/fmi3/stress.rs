//! FMI 3.0: many instances at once, threads, reset, 2.0 and 3.0 instances side by side.
//!
//! Needs `bash scripts/build_fmus.sh` first.

use crate::common;

use common::fmi3::*;
use common::{assert_bitwise_equal, Inst};
use model_description::Causality;

fn both() -> [&'static Fmu3; 2] {
    [controller3(), plant3()]
}

/// 1000 instances alive at once, stepped alternately with their own drives, give exactly the
/// outputs of each instance run alone (checked for a spread of them).
#[test]
fn thousand_instances_alternating() {
    let steps = 20;
    for fmu in both() {
        let n = long(1000);
        let insts: Vec<Inst3> = (0..n)
            .map(|k| Inst3::cs_initialized(fmu, &format!("many-{k}"), &[]))
            .collect();
        let h = fmu.step_size();
        let outs = fmu.output_vrs();
        let mut rows: Vec<Vec<Vec<u64>>> = vec![Vec::new(); n];
        for k in 0..steps {
            for (j, i) in insts.iter().enumerate() {
                i.step_driven(k as f64 * h, h, j as u32);
                let (s, v) = i.get_f64(&outs);
                i.ok(s, "fmi3GetFloat64");
                rows[j].push(v.iter().map(|x| x.to_bits()).collect());
            }
        }
        drop(insts);
        for j in (0..n).step_by(97).chain([n - 1]) {
            let solo = Inst3::cs_initialized(fmu, "solo", &[]).run(0, steps, j as u32);
            assert_bitwise_equal(&rows[j], &solo, &format!("{} instance {j} of {n}", fmu.id));
        }
        assert_ne!(rows[0], rows[n - 1], "the drives differ");
    }
}

/// Four threads per FMU, both FMUs at once (eight threads), each with its own instance and
/// FMU-state traffic, give the outputs of a sequential run.
#[test]
fn parallel_threads_equal_sequential() {
    let steps = 1000;
    let mut expected = Vec::new();
    for fmu in both() {
        for seed in 0..4u32 {
            expected.push(Inst3::cs_initialized(fmu, "sequential", &[]).run(0, steps, seed));
        }
    }
    let handles: Vec<_> = both()
        .into_iter()
        .flat_map(|fmu| (0..4u32).map(move |seed| (fmu, seed)))
        .map(|(fmu, seed)| {
            std::thread::spawn(move || {
                let i = Inst3::cs_initialized(fmu, &format!("thread-{seed}"), &[]);
                let (s, mut st) = i.get_state();
                i.ok(s, "fmi3GetFMUState");
                let (s, bytes) = i.serialize(st);
                i.ok(s, "fmi3SerializeFMUState");
                let rows = i.run(0, steps, seed);
                let (s, mut back) = i.deserialize(&bytes);
                i.ok(s, "fmi3DeserializeFMUState");
                i.ok(i.free_state(&mut back), "fmi3FreeFMUState");
                i.ok(i.free_state(&mut st), "fmi3FreeFMUState");
                rows
            })
        })
        .collect();
    for (k, h) in handles.into_iter().enumerate() {
        let rows = h.join().expect("thread panicked");
        assert_bitwise_equal(&rows, &expected[k], &format!("thread {k}"));
    }
}

/// fmi3Reset returns every parameter and input to its start value (read in Initialization
/// Mode), and a run after it equals a fresh instance's; also from Terminated after an error.
#[test]
fn reset_returns_to_start_values() {
    for fmu in both() {
        let (p, v) = fmu.fmu2.sensitive_parameter();
        let i = Inst3::cs_initialized(fmu, "reset", &[(p, v)]);
        let changed = i.run(0, 200, 4);
        i.ok(i.reset(), "fmi3Reset");
        i.ok(i.enter_init(0.0, None), "fmi3EnterInitializationMode");
        let params: Vec<_> = fmu
            .fmu2
            .vars()
            .into_iter()
            .filter(|x| {
                x.type_name == "Real"
                    && x.start.is_some()
                    && matches!(x.causality, Causality::Parameter | Causality::Input)
            })
            .collect();
        assert!(params.iter().any(|x| x.name == p));
        for x in &params {
            let got = i.f64(&x.name);
            assert_eq!(
                got.to_bits(),
                x.start.unwrap().to_bits(),
                "{} after fmi3Reset",
                x.name
            );
        }
        assert_eq!(i.time(), 0.0);
        i.ok(i.exit_init(), "fmi3ExitInitializationMode");
        let after = i.run(0, 300, 4);
        let fresh = Inst3::cs_initialized(fmu, "fresh", &[]).run(0, 300, 4);
        assert_bitwise_equal(&fresh, &after, "after fmi3Reset vs fresh");
        assert_ne!(changed[..], fresh[..200], "{p} = {v} changed nothing");
        // From Terminated after an error.
        let s = i.do_step(0.0, fmu.step_size());
        i.expect(s, ERROR, "fmi3DoStep", &[]);
        i.ok(i.reset(), "fmi3Reset after an error");
        i.init(&[]);
        assert_bitwise_equal(&fresh, &i.run(0, 300, 4), "after fmi3Reset from Terminated");
    }
}

/// 2.0 and 3.0 instances of the same model, interleaved in one process, do not interfere.
#[test]
fn fmi2_and_fmi3_instances_side_by_side() {
    for fmu in both() {
        let i3 = Inst3::cs_initialized(fmu, "three", &[]);
        let i2 = Inst::initialized(fmu.fmu2, "two", &[]);
        let h = fmu.step_size();
        let outs = fmu.output_vrs();
        let (mut r2, mut r3) = (Vec::new(), Vec::new());
        for k in 0..300 {
            let t = k as f64 * h;
            i3.step_driven(t, h, 6);
            i2.step_driven(t, h, 6);
            r3.push(
                i3.get_f64(&outs)
                    .1
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>(),
            );
            r2.push(
                i2.get_real(&outs)
                    .1
                    .iter()
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>(),
            );
        }
        assert_bitwise_equal(&r2, &r3, "fmi2 vs fmi3 interleaved");
        // An error in the 3.0 instance is not seen by the 2.0 one.
        let _ = unsafe { (fmu.api.enter_configuration_mode)(i3.c) };
        assert!(i2.messages().is_empty(), "{:?}", i2.messages());
        i2.step_driven(300.0 * h, h, 6);
    }
}

/// The stress campaign of `tests/common/abuse.rs` through the 3.0 binary, for the cases that
/// reach the stops: every step passes the same checks, engages the guard and the stops, and
/// gives bitwise the outputs of the 2.0 binary.
#[test]
fn the_plant_under_controllers_that_misbehave_in_fmi3() {
    use common::abuse::{campaign, run};
    let cases: Vec<_> = campaign()
        .into_iter()
        .filter(|c| c.name.contains("high-gain P") && c.h == 1e-3 || c.name.contains("300 kN"))
        .collect();
    assert_eq!(cases.len(), 3);
    for case in &cases {
        let i3 = Inst3::cs_initialized(plant3(), "abuse3", &case.params);
        let r3 = run(&i3, case, None).unwrap_or_else(|e| panic!("FMI 3.0: {e}"));
        let i2 = Inst::initialized(common::plant(), "abuse2", &case.params);
        let r2 = run(&i2, case, None).unwrap_or_else(|e| panic!("FMI 2.0: {e}"));
        println!(
            "{}: {} steps, at p_min {}, contact {} / {}",
            case.name, r3.steps, r3.at_p_min, r3.contact_lower, r3.contact_upper
        );
        assert!(r3.at_p_min > 100, "{}: guard not engaged", case.name);
        assert!(
            r3.contact_lower + r3.contact_upper > 100,
            "{}: no contact",
            case.name
        );
        assert_bitwise_equal(
            &r3.rows,
            &r2.rows,
            &format!("{}: FMI 3.0 vs 2.0", case.name),
        );
    }
}
