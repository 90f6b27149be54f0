//! The FMI layer on a toy model, through the safe `Instance` API and the derived description.

use fmi::instance::{Got, Kind, Status, Value};
use fmi::{EnumType, Instance, Log, Model, ModelError, ModelInfo, Var};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

static MODE: EnumType = EnumType {
    name: "Mode",
    description: "Toy mode",
    items: &[("slow", "Half speed"), ("fast", "Full speed")],
};

#[derive(Clone, Serialize, Deserialize)]
struct Toy {
    u: f64,
    y: f64,
    k: f64,
    g: f64,
    two_k: f64,
    mode: i32,
    on: bool,
    n: i32,
    label: String,
}

impl Default for Toy {
    fn default() -> Self {
        Toy {
            u: 0.0,
            y: 0.0,
            k: 2.0,
            g: 1.0,
            two_k: 0.0,
            mode: 2,
            on: true,
            n: 3,
            label: "a%b#c".into(),
        }
    }
}

impl Model for Toy {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Toy",
            model_identifier: "Toy",
            description: "Integrator y' = k*g*u",
            author: "tests",
            version: "1",
            default_experiment: (0.0, 10.0, 1e-6, 0.01),
        }
    }
    fn units() -> fmi::Units {
        vec![fmi::md::Unit::si("m", [0, 1, 0, 0, 0, 0, 0, 0]).display("mm", 1e3, 0.0)]
    }
    fn variables() -> Vec<Var<Self>> {
        type V = Var<Toy>;
        vec![
            V::real("u", "input", |m| m.u, |m, v| m.u = v)
                .input()
                .min(-10.0)
                .max(10.0),
            V::real("y", "output", |m| m.y, |m, v| m.y = v)
                .output()
                .unit("m")
                .display_unit("mm")
                .depends_on(&[]),
            V::real("k", "fixed gain", |m| m.k, |m, v| m.k = v)
                .parameter()
                .min(0.0),
            V::real("g", "tunable gain", |m| m.g, |m, v| m.g = v)
                .parameter()
                .tunable(),
            V::real("two_k", "2k", |m| m.two_k, |m, v| m.two_k = v).calculated_parameter(),
            V::enumeration("mode", "speed", &MODE, |m| m.mode, |m, v| m.mode = v).parameter(),
            V::boolean("on", "switch", |m| m.on, |m, v| m.on = v).parameter(),
            V::integer("n", "count", |m| m.n, |m, v| m.n = v)
                .parameter()
                .min(0.0)
                .max(10.0),
            V::string("label", "text", |m| m.label.clone(), |m, v| m.label = v).parameter(),
        ]
    }
    fn calculate(&mut self) {
        self.two_k = 2.0 * self.k;
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if self.k > 100.0 {
            return Err(ModelError::Error("parameter k must be at most 100".into()));
        }
        self.y = 0.0;
        Ok(())
    }
    fn validate_restored(&mut self, _initialized: bool) -> Result<(), String> {
        // All of the toy's state is declared variables, which the layer checks; k is bounded.
        if self.k > 100.0 {
            return Err("k above 100".into());
        }
        self.two_k = 2.0 * self.k;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if self.u > 9.0 {
            return Err(ModelError::Discard("u too large for this toy".into()));
        }
        let speed = if self.mode == 1 { 0.5 } else { 1.0 };
        self.y += h * self.k * self.g * self.u * speed;
        Ok(())
    }
}

type Msgs = Arc<Mutex<Vec<(Status, String, String)>>>;

/// A sink that records every message, and the record.
fn recorder() -> (Box<dyn fmi::instance::Sink>, Msgs) {
    let msgs: Msgs = Arc::default();
    let m2 = msgs.clone();
    let sink = move |_name: &str, s: Status, cat: &str, msg: &str| {
        m2.lock()
            .unwrap()
            .push((s, cat.to_string(), msg.to_string()))
    };
    (Box::new(sink), msgs)
}

fn toy() -> (Instance<Toy>, Msgs) {
    let (sink, msgs) = recorder();
    let guid: &'static str = Box::leak(fmi::guid::<Toy>().unwrap().into_boxed_str());
    (Instance::new("toy", guid, false, sink), msgs)
}

fn real(inst: &mut Instance<Toy>, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    assert_eq!(inst.get_real(&[vr], &mut v), Status::Ok);
    v[0]
}

fn ready() -> (Instance<Toy>, Msgs) {
    let (mut i, m) = toy();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, m)
}

#[test]
fn full_sequence_integrates_and_calculates() {
    let (mut i, _) = toy();
    assert_eq!(i.setup_experiment(Some(1e-6), 0.0, Some(10.0)), Status::Ok);
    assert_eq!(i.set_real(&[2], &[3.0]), Status::Ok); // k before init
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    // calculated parameter valid in initialization mode
    assert_eq!(real(&mut i, 4), 6.0);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&[0], &[1.0]), Status::Ok);
    for k in 0..10 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    assert!((real(&mut i, 1) - 3.0).abs() < 1e-12);
    assert_eq!(i.terminate(), Status::Ok);
}

#[test]
fn wrong_state_calls_fail_and_name_function_and_state() {
    let (mut i, msgs) = toy();
    assert_eq!(i.do_step(0.0, 0.1), Status::Error);
    let m = msgs.lock().unwrap().last().cloned().unwrap();
    assert_eq!(m.0, Status::Error);
    assert!(
        m.2.contains("fmi2DoStep") && m.2.contains("instantiated"),
        "{}",
        m.2
    );
    assert_eq!(i.state().name(), "error");
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state().name(), "instantiated");
    let mut v = [0.0];
    assert_eq!(
        i.get_real(&[0], &mut v),
        Status::Error,
        "Get not allowed in instantiated"
    );
}

#[test]
fn set_rules_follow_causality_and_variability() {
    let (mut i, msgs) = ready();
    assert_eq!(
        i.set_real(&[3], &[5.0]),
        Status::Ok,
        "tunable parameter in step mode"
    );
    let (mut i2, _) = ready();
    assert_eq!(
        i2.set_real(&[2], &[5.0]),
        Status::Error,
        "fixed parameter after init"
    );
    assert_eq!(real(&mut i2, 2), 2.0, "value unchanged");
    let (mut i3, _) = ready();
    assert_eq!(i3.set_real(&[1], &[5.0]), Status::Error, "output");
    let (mut i4, _) = ready();
    assert_eq!(i4.set_real(&[0], &[f64::NAN]), Status::Error);
    assert_eq!(real(&mut i4, 0), 0.0);
    let (mut i5, _) = ready();
    assert_eq!(i5.set_real(&[0], &[11.0]), Status::Error, "above max");
    let (mut i6, _) = ready();
    assert_eq!(i6.set_real(&[99], &[1.0]), Status::Error, "unknown vr");
    let (mut i7, _) = ready();
    assert_eq!(
        i7.set_real(&[5], &[1.0]),
        Status::Error,
        "Real set on an Enumeration"
    );
    let _ = msgs;
}

#[test]
fn enumeration_range_is_checked() {
    let (mut i, _) = toy();
    assert_eq!(
        i.set("fmi2SetInteger", Kind::Integer, &[5], &|_| Value::Integer(
            3
        )),
        Status::Error
    );
    let (mut i, _) = toy();
    assert_eq!(
        i.set("fmi2SetInteger", Kind::Integer, &[5], &|_| Value::Integer(
            1
        )),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut got = 0;
    assert_eq!(
        i.get(
            "fmi2GetInteger",
            Kind::Integer,
            &[5],
            &mut |_, g| if let Got::Integer(x) = g {
                got = x
            }
        ),
        Status::Ok
    );
    assert_eq!(got, 1);
}

#[test]
fn invalid_parameter_fails_exit_initialization_with_its_name() {
    let (mut i, msgs) = toy();
    assert_eq!(i.set_real(&[2], &[1000.0]), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(msgs
        .lock()
        .unwrap()
        .iter()
        .any(|m| m.2.contains("parameter k")));
}

#[test]
fn do_step_checks_time_and_step() {
    for (t, h) in [
        (0.0, 0.0),
        (0.0, -1.0),
        (0.0, f64::NAN),
        (0.0, f64::INFINITY),
        (0.5, 0.1),
        (f64::NAN, 0.1),
    ] {
        let (mut i, msgs) = ready();
        assert_eq!(i.do_step(t, h), Status::Error, "t={t} h={h}");
        assert!(msgs
            .lock()
            .unwrap()
            .last()
            .unwrap()
            .2
            .contains("fmi2DoStep"));
    }
    // Any finite positive step is accepted: there is no maximum communication step.
    let (mut i, _) = ready();
    assert_eq!(i.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 1e6), Status::Ok, "a long step");
    assert_eq!(i.last_successful_time(), 1e6);
    assert_eq!(real(&mut i, 1), 2e6);
}

/// fmi2EnterInitializationMode without fmi2SetupExperiment: fmi2Warning with a message that
/// says what is assumed, and the instance carries on from t = 0.
#[test]
fn enter_initialization_without_setup_experiment_warns_and_assumes_start_zero() {
    let (mut i, msgs) = toy();
    assert_eq!(i.enter_initialization_mode(), Status::Warning);
    let (status, cat, m) = msgs.lock().unwrap().last().cloned().unwrap();
    assert_eq!(
        (status, cat.as_str()),
        (Status::Warning, "logStatusWarning")
    );
    assert!(
        m.contains("fmi2SetupExperiment")
            && m.contains("startTime = 0 s")
            && m.contains("no stopTime"),
        "{m}"
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5), Status::Ok);
    // With fmi2SetupExperiment first there is no warning; fmi2Reset forgets the experiment.
    let (mut j, msgs) = toy();
    assert_eq!(j.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(j.enter_initialization_mode(), Status::Ok);
    assert_eq!(j.reset(), Status::Ok);
    assert_eq!(j.enter_initialization_mode(), Status::Warning);
    assert_eq!(
        msgs.lock()
            .unwrap()
            .iter()
            .filter(|m| m.0 == Status::Warning)
            .count(),
        1
    );
}

#[test]
fn model_discard_leaves_state_and_reports_last_successful_time() {
    let (mut i, _) = ready();
    assert_eq!(i.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5), Status::Ok);
    assert_eq!(i.set_real(&[0], &[9.5]), Status::Ok);
    assert_eq!(i.do_step(0.5, 0.5), Status::Discard);
    assert_eq!(i.last_successful_time(), 0.5);
    assert_eq!(real(&mut i, 1), 1.0);
}

#[test]
fn state_replay_and_serialization_are_bitwise() {
    let (mut i, _) = ready();
    assert_eq!(i.set_real(&[0], &[0.3]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    let snap = i.get_state().unwrap();
    let bytes = i.serialize(&snap).unwrap();
    for k in 1..5 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    let y1 = real(&mut i, 1);
    assert_eq!(i.set_state(&snap), Status::Ok);
    for k in 1..5 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    assert_eq!(real(&mut i, 1).to_bits(), y1.to_bits());
    // a fresh instance restores the serialized state
    let (mut j, _) = toy();
    let s2 = j.deserialize(&bytes).unwrap();
    assert_eq!(j.set_state(&s2), Status::Ok);
    for k in 1..5 {
        assert_eq!(j.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    assert_eq!(real(&mut j, 1).to_bits(), y1.to_bits());
    // corrupted, truncated, empty buffers are refused
    let (mut k, _) = toy();
    assert!(k.deserialize(&[]).is_err());
    let (mut k, _) = toy();
    assert!(k.deserialize(&bytes[..bytes.len() - 1]).is_err());
    for pos in [0, 9, 20, bytes.len() / 2, bytes.len() - 3] {
        let mut b = bytes.clone();
        b[pos] ^= 0x40;
        let (mut k, _) = toy();
        assert!(k.deserialize(&b).is_err(), "flip at {pos}");
    }
}

#[test]
fn description_roundtrips_and_is_deterministic() {
    let (xml, guid) = fmi::describe::<Toy>().unwrap();
    let (xml2, guid2) = fmi::describe::<Toy>().unwrap();
    assert_eq!(xml, xml2);
    assert_eq!(guid, guid2);
    let md = fmi::md::read(&xml).unwrap();
    assert_eq!(md, fmi::model_description::<Toy>(&guid).unwrap());
    assert_eq!(fmi::md::write(&md).unwrap(), xml);
    assert_eq!(md.guid, guid);
    // start values come from Default; calculated parameter has none
    let y = md.variable("k").unwrap();
    assert!(matches!(&y.kind, fmi::md::VariableKind::Real(r) if r.start == Some(2.0)));
    let tk = md.variable("two_k").unwrap();
    assert!(matches!(&tk.kind, fmi::md::VariableKind::Real(r) if r.start.is_none()));
    let outs = md.model_structure.outputs.as_ref().unwrap();
    assert_eq!(outs.unknowns.len(), 1);
    assert_eq!(outs.unknowns[0].index, 2);
    assert_eq!(outs.unknowns[0].dependencies, Some(vec![]));
    let iu = md.model_structure.initial_unknowns.as_ref().unwrap();
    assert_eq!(
        iu.unknowns.iter().map(|u| u.index).collect::<Vec<_>>(),
        vec![2, 5]
    );
    assert!(xml.contains("<Item name=\"slow\" value=\"1\""));
    assert!(xml.contains("<ScalarVariable name=\"mode\" valueReference=\"5\" description=\"speed\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\">"), "{xml}");
}

#[test]
fn logger_receives_escaped_text() {
    let (mut i, msgs) = toy();
    assert_eq!(
        i.set("fmi2SetString", Kind::String, &[99], &|_| Value::String(
            "x"
        )),
        Status::Error
    );
    let (mut i, msgs2) = toy();
    let _ = i.set_debug_logging(true, &[]);
    i.log(Status::Ok, "logEvents", "100% #1");
    assert_eq!(msgs2.lock().unwrap().last().unwrap().2, "100%% ##1");
    assert!(!msgs.lock().unwrap().is_empty());
    let (mut i, _) = toy();
    assert_eq!(i.set_debug_logging(true, &["logNothing"]), Status::Error);
}

#[test]
fn packaging_is_deterministic_and_checks_the_guid() {
    let dir = std::env::temp_dir().join(format!("fmi-pack-test-{}", std::process::id()));
    let guid = fmi::guid::<Toy>().unwrap();
    let lib = dir.join("libtoy.so");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&lib, fake_x86_64_elf(&guid)).unwrap();
    let a = fmi::package::write_fmu::<Toy>(untested, &lib, &dir.join("a")).unwrap();
    let b = fmi::package::write_fmu::<Toy>(untested, &lib, &dir.join("b")).unwrap();
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ba, bb, "same inputs, same bytes");
    assert_eq!(a.file_name().unwrap(), "Toy.fmu");
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(ba)).unwrap();
    let names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml",
            "binaries/linux64/Toy.so",
            "documentation/index.html"
        ]
    );
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
        .unwrap();
    assert_eq!(xml, fmi::describe::<Toy>().unwrap().0);
    // a binary built from other declarations is refused
    std::fs::write(&lib, "no guid here").unwrap();
    let e = fmi::package::write_fmu::<Toy>(untested, &lib, &dir.join("c")).unwrap_err();
    assert!(e.contains("does not contain GUID"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A minimal 64-bit little-endian x86-64 ELF header followed by text carrying `guid` (the
/// packager checks the ELF class and machine).
fn fake_x86_64_elf(guid: &str) -> Vec<u8> {
    let mut b = vec![0u8; 64];
    b[..4].copy_from_slice(b"\x7fELF");
    b[4] = 2; // ELFCLASS64
    b[5] = 1; // little endian
    b[18..20].copy_from_slice(&0x3Eu16.to_le_bytes()); // EM_X86_64
    b.extend(format!(" fake library carrying {guid} inside").bytes());
    b
}

#[test]
fn fmi3_description_of_every_variable_kind() {
    use fmi::md::fmi3;
    let (xml, token) = fmi::describe3::<Toy>().unwrap();
    assert_eq!(token, fmi::guid::<Toy>().unwrap());
    let md = fmi3::read(&xml).unwrap();
    assert_eq!(fmi3::write(&md).unwrap(), xml, "round trip");
    // each 2.0 type as its 3.0 element, at its 2.0 value reference
    let kinds: Vec<(&str, u32)> = md
        .model_variables
        .variables
        .iter()
        .map(|v| (v.type_name(), v.value_reference()))
        .collect();
    assert_eq!(
        kinds,
        [
            ("Float64", 0),
            ("Float64", 1),
            ("Float64", 2),
            ("Float64", 3),
            ("Float64", 4),
            ("Enumeration", 5),
            ("Boolean", 6),
            ("Int32", 7),
            ("String", 8),
            ("Float64", 9),
        ]
    );
    // a String start value is the <Start> child (FMI 3.0 schema), escaped
    assert!(
        xml.contains("causality=\"parameter\" variability=\"fixed\" initial=\"exact\">\n      <Start value=\"a%b#c\"/>\n    </String>"),
        "{xml}"
    );
    assert!(xml.contains("<Int32 name=\"n\" valueReference=\"7\" description=\"count\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\" min=\"0\" max=\"10\" start=\"3\"/>"), "{xml}");
    assert!(xml.contains("<Boolean name=\"on\" valueReference=\"6\" description=\"switch\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\" start=\"true\"/>"), "{xml}");
    assert!(xml.contains("<Enumeration name=\"mode\" valueReference=\"5\" description=\"speed\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\" declaredType=\"Mode\" min=\"1\" max=\"2\" start=\"2\"/>"), "{xml}");
    assert!(xml.contains("<EnumerationType name="), "{xml}");
    // time: no unit, since the toy declares no "s"
    assert!(
        xml.contains("<Float64 name=\"time\" valueReference=\"9\" description=\"Simulation time (the independent variable)\" causality=\"independent\" variability=\"continuous\"/>"),
        "{xml}"
    );
    // y depends on no input in 2.0; in 3.0 it also lists the tunable parameter g (VR 3)
    let y = &md.model_structure.outputs[0];
    assert_eq!(y.value_reference, 1);
    assert_eq!(y.dependencies.as_deref(), Some(&[3u32][..]));
    assert_eq!(
        y.dependencies_kind.as_deref(),
        Some(&["dependent".to_string()][..])
    );
}

/// The generic declaration checks: the toy passes, and a copy whose `k` setter writes `g`
/// (a setter wired to the wrong field) fails, naming both variables.
#[test]
fn generic_setter_check_catches_a_miswired_setter() {
    fmi::conformance::setters_are_independent::<Toy>().unwrap();

    #[derive(Clone, Default, Serialize, Deserialize)]
    struct Miswired {
        t: Toy,
    }
    impl Model for Miswired {
        fn info() -> ModelInfo {
            Toy::info()
        }
        fn units() -> fmi::Units {
            Toy::units()
        }
        fn variables() -> Vec<Var<Self>> {
            fmi::variables![Miswired;
                real k: parameter, "m", min 0.0, "fixed gain" => t.k;
                real g: parameter tunable, "m", "tunable gain" => t.g;
            ]
            .into_iter()
            .enumerate()
            .map(|(i, mut v)| {
                if i == 0 {
                    v.access = fmi::Access::Real(|m| m.t.k, |m, x| m.t.g = x);
                }
                v
            })
            .collect()
        }
        fn initialize(&mut self, t0: f64, log: &mut dyn Log) -> Result<(), ModelError> {
            self.t.initialize(t0, log)
        }
        fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), ModelError> {
            self.t.do_step(t, h, log)
        }
    }
    let e = fmi::conformance::setters_are_independent::<Miswired>().unwrap_err();
    assert!(e.contains("k set to") && e.contains("changed g"), "{e}");
}

/// Declared bounds are accepted; a value beyond one is refused by the set.
#[test]
fn generic_bounds_check_on_the_toy() {
    let o = fmi::conformance::declared_bounds::<Toy>().unwrap();
    // k: min 0 (no max); n: min 0, max 10.
    assert_eq!(o.len(), 3, "{o:?}");
    assert!(o.iter().all(|b| b.refused.is_none()), "{o:?}");
}

/// The step-mode fast path of fmi2SetReal refuses like the slow path: an input outside its
/// declared range gives fmi2Error and changes nothing, also in a batch with a valid value.
#[test]
fn step_mode_set_real_refuses_out_of_range_inputs_and_changes_nothing() {
    let (mut i, msgs) = ready();
    assert_eq!(i.set_real(&[0], &[10.0]), Status::Ok, "max itself");
    let (mut j, msgs_j) = ready();
    assert_eq!(j.set_real(&[0, 0], &[1.0, 10.5]), Status::Error);
    assert_eq!(j.model().u, 0.0, "nothing changed");
    let m = msgs_j.lock().unwrap().last().cloned().unwrap();
    assert!(
        m.2.contains("fmi2SetReal: u (value reference 0) = 10.5 is above its maximum 10"),
        "{}",
        m.2
    );
    assert!(msgs.lock().unwrap().is_empty());
}

/// A one-state Model Exchange toy, y' = u - a y, declared with `der(y)`. `WRONG` selects a broken
/// declaration: 1 leaves the dependency on u out, 2 names a state that does not exist, 3 names
/// a parameter as the state.
#[derive(Clone, Default, Serialize, Deserialize)]
struct Lag<const WRONG: u8> {
    u: f64,
    y: f64,
    dy: f64,
    a: f64,
}

impl<const WRONG: u8> Model for Lag<WRONG> {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Lag",
            model_identifier: "Lag",
            description: "First-order lag y' = u - a y",
            author: "tests",
            version: "1",
            default_experiment: (0.0, 1.0, 1e-6, 0.01),
        }
    }
    fn units() -> fmi::Units {
        vec![fmi::md::Unit::si("m", [0, 1, 0, 0, 0, 0, 0, 0])]
    }
    fn variables() -> Vec<Var<Self>> {
        let mut v = fmi::variables![Lag<WRONG>;
            real u: input, "m", "input" => u;
            real y: output, "m", nominal 0.5, depends(y), "state" => y;
            real a: parameter, "m", min 0.0, "rate" => a;
            real der(y): local, "m", depends(u, y), "its derivative" => dy;
        ];
        match WRONG {
            1 => v[3].depends_on = &["y"],       // u left out
            2 => v[3].derivative_of = Some("z"), // no such state
            3 => v[3].derivative_of = Some("a"), // a parameter
            _ => {}
        }
        v
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.a = 2.0;
        self.evaluate();
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.y += h * self.dy;
        self.evaluate();
        Ok(())
    }
    fn get_continuous_states(&self, x: &mut [f64]) {
        x[0] = self.y;
    }
    fn set_continuous_states(&mut self, x: &[f64]) {
        self.y = x[0];
    }
    fn evaluate(&mut self) {
        self.dy = self.u - self.a * self.y;
    }
}

#[test]
fn model_exchange_declarations_derive_and_are_checked() {
    let md = fmi::model_description::<Lag<0>>("").unwrap();
    assert!(md.model_exchange.is_some());
    let der = md.variable("der(y)").unwrap();
    match &der.kind {
        fmi::md::VariableKind::Real(r) => assert_eq!(r.derivative, Some(2)),
        _ => panic!("der(y) is not Real"),
    }
    let d = &md.model_structure.derivatives.as_ref().unwrap().unknowns;
    assert_eq!(
        (d[0].index, d[0].dependencies.clone()),
        (4, Some(vec![1, 2]))
    );
    let points = [vec![0.3], vec![-1.0]];
    fmi::conformance::states_are_the_declared_variables::<Lag<0>>(&points).unwrap();
    fmi::conformance::dependencies_are_exact(Lag::<0>::default(), &points).unwrap();
    // a dependency left out is found by the perturbation check
    let e = fmi::conformance::dependencies_are_exact(Lag::<1>::default(), &points).unwrap_err();
    assert!(e.contains("der(y) changes with u"), "{e}");
    // a derivative of something that is not a state is refused at build time
    let e = fmi::model_description::<Lag<2>>("").unwrap_err();
    assert!(e.0.contains("unknown variable z"), "{}", e.0);
    let e = fmi::model_description::<Lag<3>>("").unwrap_err();
    assert!(e.0.contains("cannot be a continuous state"), "{}", e.0);
    // the co-simulation-only toy offers no Model Exchange
    assert!(fmi::model_description::<Toy>("")
        .unwrap()
        .model_exchange
        .is_none());
    assert!(!Instance::<Toy>::supports(
        fmi::sequence::Interface::ModelExchange
    ));
    assert!(Instance::<Lag<0>>::supports(
        fmi::sequence::Interface::ModelExchange
    ));
}

// ---- The GUID fingerprints the whole description; FMU states do not cross models (issue 22)

/// The UUID form of the first 16 bytes of the SHA-256 of `text`: 8-4-4-4-12 hex digits in
/// braces, as the layer writes its GUIDs.
fn uuid_of(text: &str) -> String {
    use sha2::{Digest, Sha256};
    let bytes = &Sha256::digest(text.as_bytes())[..16];
    let mut out = String::from("{");
    for (k, b) in bytes.iter().enumerate() {
        if [4, 6, 8, 10].contains(&k) {
            out.push('-');
        }
        out.push_str(&format!("{b:02x}"));
    }
    out + "}"
}

/// `fmi::describe::guid` is documented as the SHA-256 of the XML written with an empty GUID:
/// recomputed here from the final modelDescription.xml with its guid attribute emptied (so
/// every byte of it, the last ones included, goes into the fingerprint). The 3.0 description
/// carries the same value as its instantiationToken.
#[test]
fn guid_is_the_fingerprint_of_the_complete_description() {
    for (xml, guid) in [
        fmi::describe::<Toy>().unwrap(),
        fmi::describe::<Tail<0>>().unwrap(),
        fmi::describe::<Lag<0>>().unwrap(),
    ] {
        let attr = format!(" guid=\"{guid}\"");
        assert_eq!(xml.matches(&attr).count(), 1, "{xml}");
        let unguided = xml.replace(&attr, " guid=\"\"");
        assert!(unguided.ends_with("</fmiModelDescription>\n"), "{unguided}");
        assert_eq!(uuid_of(&unguided), guid);
    }
    let (xml3, guid3) = fmi::describe3::<Toy>().unwrap();
    assert_eq!(guid3, fmi::guid::<Toy>().unwrap());
    assert!(xml3.contains(&format!(" instantiationToken=\"{guid3}\"")));
}

/// Four toy models that differ only near the end of their modelDescription.xml: `V` = 1 gives
/// the last variable another unit (both units are used before it, so the unit definitions are
/// the same), 2 another description text, 3 the output another dependency (ModelStructure).
#[derive(Clone, Default, Serialize, Deserialize)]
struct Tail<const V: u8> {
    u: f64,
    w: f64,
    t: f64,
    y: f64,
    z: f64,
}

impl<const V: u8> Model for Tail<V> {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Tail",
            model_identifier: "Tail",
            description: "Models that differ near the end of their description",
            author: "tests",
            version: "1",
            default_experiment: (0.0, 1.0, 1e-6, 0.01),
        }
    }
    fn units() -> fmi::Units {
        vec![
            fmi::md::Unit::si("m", [0, 1, 0, 0, 0, 0, 0, 0]),
            fmi::md::Unit::si("s", [0, 0, 1, 0, 0, 0, 0, 0]),
        ]
    }
    fn variables() -> Vec<Var<Self>> {
        type T<const V: u8> = Var<Tail<V>>;
        vec![
            T::real("u", "input", |m| m.u, |m, v| m.u = v)
                .input()
                .unit("m"),
            T::real("w", "second input", |m| m.w, |m, v| m.w = v).input(),
            T::real("t", "a time", |m| m.t, |m, v| m.t = v)
                .parameter()
                .unit("s"),
            T::real("y", "output", |m| m.y, |m, v| m.y = v)
                .output()
                .depends_on(if V == 3 { &["w"] } else { &["u"] }),
            T::real(
                "z",
                if V == 2 { "last value." } else { "last value" },
                |m| m.z,
                |m, v| m.z = v,
            )
            .parameter()
            .unit(if V == 1 { "s" } else { "m" }),
        ]
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.y = self.u;
        Ok(())
    }
}

#[test]
fn models_that_differ_only_near_the_end_have_different_guids() {
    let (base, g0) = fmi::describe::<Tail<0>>().unwrap();
    let base = base.replace(&g0, "");
    let mut same_guid = Vec::new();
    for (what, (xml, g)) in [
        (
            "the last variable's unit",
            fmi::describe::<Tail<1>>().unwrap(),
        ),
        (
            "the last variable's description",
            fmi::describe::<Tail<2>>().unwrap(),
        ),
        ("the model structure", fmi::describe::<Tail<3>>().unwrap()),
    ] {
        let xml = xml.replace(&g, "");
        assert!(xml.len().abs_diff(base.len()) <= 1, "{what}");
        // the two texts agree on more than the first three quarters
        let first_difference = base
            .bytes()
            .zip(xml.bytes())
            .position(|(a, b)| a != b)
            .unwrap();
        assert!(
            first_difference > base.len() * 3 / 4,
            "{what}: first difference at byte {first_difference} of {}",
            base.len()
        );
        if g == g0 {
            same_guid.push(what);
        }
    }
    assert!(same_guid.is_empty(), "the same GUID despite {same_guid:?}");
}

/// A serialized FMU state of another model (another GUID) is refused by
/// fmi2DeSerializeFMUstate with a message that names both GUIDs: a state with the toy's own
/// layout (so only the GUID tells the models apart; its own model takes it), and one of a model
/// with another layout (refused the same way, before any decoding).
#[test]
fn serialized_state_of_another_model_is_refused_naming_its_guid() {
    fn quiet<M: Model>(guid: &'static str) -> Instance<M> {
        let sink = |_: &str, _: Status, _: &str, _: &str| {};
        Instance::new("other", guid, false, Box::new(sink))
    }
    let ours = fmi::guid::<Toy>().unwrap();
    let theirs: &'static str = Box::leak(fmi::guid::<Tail<0>>().unwrap().into_boxed_str());
    assert_ne!(ours, theirs);
    let expected = format!(
        "fmi2DeSerializeFMUstate: serialized FMU state belongs to another model (GUID {theirs}), this is {ours}"
    );
    let mut other = quiet::<Toy>(theirs);
    assert_eq!(other.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(other.enter_initialization_mode(), Status::Ok);
    assert_eq!(other.exit_initialization_mode(), Status::Ok);
    assert_eq!(other.set_real(&[0], &[0.5]), Status::Ok);
    assert_eq!(other.do_step(0.0, 0.1), Status::Ok);
    let snap = other.get_state().unwrap();
    let same_layout = other.serialize(&snap).unwrap();
    assert!(quiet::<Toy>(theirs).deserialize(&same_layout).is_ok());
    let (mut i, msgs) = ready();
    assert!(i.deserialize(&same_layout).is_err());
    assert_eq!(last(&msgs), expected);
    assert_eq!(i.state().name(), "error");

    let mut tail = quiet::<Tail<0>>(theirs);
    let snap = tail.get_state().unwrap();
    let other_layout = tail.serialize(&snap).unwrap();
    let (mut j, msgs) = toy();
    assert!(j.deserialize(&other_layout).is_err());
    assert_eq!(last(&msgs), expected);
}

// ---- FMI 3.0 through the safe Instance API (the C side in ffi/fmi3.rs and ffi/shared.rs is a
// thin layer over these)

use fmi::sequence::{Interface, MachineState, Version};

fn toy3() -> (Instance<Toy>, Msgs) {
    toy3_of::<Toy>(Interface::CoSimulation)
}

fn toy3_of<M: Model>(interface: Interface) -> (Instance<M>, Msgs) {
    let (sink, msgs) = recorder();
    let guid: &'static str = Box::leak(fmi::guid::<M>().unwrap().into_boxed_str());
    (
        Instance::new_fmi3(interface, "toy3", guid, false, sink),
        msgs,
    )
}

fn last(msgs: &Msgs) -> String {
    msgs.lock()
        .unwrap()
        .last()
        .map(|m| m.2.clone())
        .unwrap_or_default()
}

fn ready3() -> (Instance<Toy>, Msgs) {
    let (mut i, m) = toy3();
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, m)
}

/// The FMI 3.0 Co-Simulation path: fmi3EnterInitializationMode with the experiment, Step Mode
/// right after fmi3ExitInitializationMode, the same steps as FMI 2.0 bit for bit, and the
/// independent variable `time` readable (not settable) at VR = number of model variables.
#[test]
fn fmi3_co_simulation_steps_like_fmi2_bit_for_bit_and_reads_time() {
    let (mut i3, msgs) = toy3();
    assert_eq!(i3.version(), Version::Fmi3);
    assert_eq!(i3.set_real(&[2], &[3.0]), Status::Ok);
    assert_eq!(
        i3.enter_initialization_mode_with(Some(1e-6), 0.25, Some(10.0)),
        Status::Ok
    );
    assert_eq!(i3.state(), MachineState::InitializationMode);
    assert_eq!(i3.exit_initialization_mode(), Status::Ok);
    assert_eq!(i3.state(), MachineState::StepMode);
    let (mut i2, _) = toy();
    assert_eq!(i2.set_real(&[2], &[3.0]), Status::Ok);
    assert_eq!(
        i2.setup_experiment(Some(1e-6), 0.25, Some(10.0)),
        Status::Ok
    );
    assert_eq!(i2.enter_initialization_mode(), Status::Ok);
    assert_eq!(i2.exit_initialization_mode(), Status::Ok);
    let time = Toy::variables().len() as u32;
    assert_eq!(i3.time_vr(), Some(time));
    assert_eq!(i2.time_vr(), None);
    let mut t = 0.25;
    for k in 0..25 {
        let u = 0.37 * (k as f64).sin();
        assert_eq!(i3.set_real(&[0], &[u]), Status::Ok);
        assert_eq!(i2.set_real(&[0], &[u]), Status::Ok);
        assert_eq!(i3.do_step(t, 0.013), Status::Ok);
        assert_eq!(i2.do_step(t, 0.013), Status::Ok);
        t += 0.013;
        assert_eq!(
            real(&mut i3, 1).to_bits(),
            real(&mut i2, 1).to_bits(),
            "step {k}"
        );
    }
    let mut v = [0.0; 3];
    assert_eq!(i3.get_float64(&[1, time, 4], &mut v), Status::Ok);
    assert_eq!(v[1].to_bits(), i3.time().to_bits());
    assert_eq!(v[1].to_bits(), t.to_bits());
    assert_eq!(v[0].to_bits(), real(&mut i2, 1).to_bits());
    assert_eq!(v[2], 6.0);
    assert!(msgs.lock().unwrap().is_empty());
    // time cannot be set, and FMI 2.0 has no such value reference
    assert_eq!(i3.set_real(&[time], &[1.0]), Status::Error);
    assert_eq!(
        last(&msgs),
        format!(
            "fmi3SetFloat64: value reference {time} (time) is the independent variable; it cannot be set"
        )
    );
    let mut w = [0.0];
    assert_eq!(i2.get_real(&[time], &mut w), Status::Error);
}

/// Messages of an FMI 3.0 instance name the FMI 3.0 functions, types and states.
#[test]
fn fmi3_messages_name_fmi3_functions_types_and_states() {
    let (mut i, msgs) = toy3();
    assert_eq!(i.do_step(0.0, 0.1), Status::Error);
    assert_eq!(last(&msgs), "fmi3DoStep: not allowed in state Instantiated");
    assert_eq!(i.reset(), Status::Ok);
    let (mut i, msgs) = ready3();
    assert_eq!(
        i.get("fmi3GetInt8", Kind::Other("Int8"), &[1], &mut |_, _| {}),
        Status::Error
    );
    assert_eq!(
        last(&msgs),
        "fmi3GetInt8: value reference 1 (y) is a Float64 variable, not Int8"
    );
    let (mut i, msgs) = ready3();
    let time = Toy::variables().len() as u32;
    assert_eq!(
        i.get("fmi3GetInt32", Kind::Integer, &[time], &mut |_, _| {}),
        Status::Error
    );
    assert_eq!(
        last(&msgs),
        format!("fmi3GetInt32: value reference {time} (time) is a Float64 variable, not Int32")
    );
    let (mut i, msgs) = ready3();
    assert_eq!(i.set_real(&[2], &[5.0]), Status::Error, "fixed parameter");
    assert_eq!(
        last(&msgs),
        "fmi3SetFloat64: k (value reference 2, causality Parameter, variability Fixed) cannot be set in state Step Mode"
    );
    let (mut i, msgs) = ready3();
    let mut x = [0.0];
    assert_eq!(i.get_continuous_states(&mut x), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3GetContinuousStates: not allowed in state Step Mode"
    );
    let (mut i, msgs) = ready3();
    let mut v = [0.0; 2];
    assert_eq!(i.get_float64(&[1, 99], &mut v), Status::Error);
    assert_eq!(last(&msgs), "fmi3GetFloat64: unknown value reference 99");
    // FMI 2.0 messages stay FMI 2.0
    let (mut j, msgs2) = toy();
    assert_eq!(j.do_step(0.0, 0.1), Status::Error);
    assert_eq!(
        last(&msgs2),
        "fmi2DoStep: not allowed in state instantiated"
    );
}

/// fmi3EnterInitializationMode checks its experiment arguments as fmi2SetupExperiment does,
/// and has no warning case.
#[test]
fn fmi3_enter_initialization_mode_checks_the_experiment() {
    for (tol, start, stop, what) in [
        (None, f64::NAN, None, "startTime NaN is not finite"),
        (
            Some(-1.0),
            0.0,
            None,
            "tolerance -1 is not a finite non-negative number",
        ),
        (
            None,
            1.0,
            Some(0.5),
            "stopTime 0.5 s is before startTime 1 s",
        ),
    ] {
        let (mut i, msgs) = toy3();
        assert_eq!(
            i.enter_initialization_mode_with(tol, start, stop),
            Status::Error
        );
        assert_eq!(last(&msgs), format!("fmi3EnterInitializationMode: {what}"));
        // FMI 3.0 §2.3.1: an fmi3Error (here in Instantiated) enters Terminated
        assert_eq!(i.state(), MachineState::Terminated);
    }
    let (mut i, msgs) = toy3();
    assert_eq!(
        i.enter_initialization_mode_with(None, 2.0, None),
        Status::Ok
    );
    assert!(msgs.lock().unwrap().is_empty(), "no warning in FMI 3.0");
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.time(), 2.0);
    assert_eq!(i.do_step(0.0, 0.1), Status::Error, "starts at startTime");
    // a second fmi3EnterInitializationMode is out of sequence
    let (mut i, msgs) = toy3();
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Error
    );
    assert_eq!(
        last(&msgs),
        "fmi3EnterInitializationMode: not allowed in state Initialization Mode"
    );
}

/// FMI 3.0 §2.3.1: an fmi3Error in any state enters Terminated (FMI 3.0 has no separate error
/// state). Afterwards Get works, fmi3DoStep and fmi3Terminate are refused naming Terminated, the
/// FMU state (also of an instance terminated by an error before initialization) serializes and
/// restores, and fmi3Reset starts over. An FMI 2.0 instance still enters `error`.
#[test]
fn fmi3_an_error_enters_terminated() {
    let (mut i, msgs) = ready3();
    assert_eq!(i.set_real(&[0], &[0.3]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    let y = real(&mut i, 1);
    assert_eq!(i.set_real(&[99], &[1.0]), Status::Error);
    assert_eq!(i.state(), MachineState::Terminated);
    assert_eq!(real(&mut i, 1).to_bits(), y.to_bits());
    assert_eq!(i.do_step(0.1, 0.1), Status::Error);
    assert_eq!(last(&msgs), "fmi3DoStep: not allowed in state Terminated");
    assert_eq!(i.terminate(), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3Terminate: not allowed in state Terminated"
    );
    // an error in Instantiated: Terminated without initialization, and its FMU state restores
    let (mut e, _) = toy3();
    assert_eq!(e.set_real(&[99], &[1.0]), Status::Error);
    assert_eq!(e.state(), MachineState::Terminated);
    let snap = e.get_state().unwrap();
    let bytes = e.serialize(&snap).unwrap();
    let (mut f, fmsgs) = toy3();
    let restored = f.deserialize(&bytes);
    assert!(restored.is_ok(), "{}", last(&fmsgs));
    assert_eq!(f.set_state(&restored.unwrap()), Status::Ok);
    assert_eq!(f.state(), MachineState::Terminated);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), MachineState::Instantiated);
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    // FMI 2.0 unchanged
    let (mut i2, msgs2) = ready();
    assert_eq!(i2.set_real(&[99], &[1.0]), Status::Error);
    assert_eq!(i2.state(), MachineState::Error);
    assert_eq!(i2.do_step(0.0, 0.1), Status::Error);
    assert_eq!(last(&msgs2), "fmi2DoStep: not allowed in state error");
}

/// FMI 3.0 §3.2.1 fmi3SetTime: "time must be larger or equal to: startTime, the time at the
/// second last call to fmi3CompletedIntegratorStep, the time at the last call to
/// fmi3EnterEventMode"; a refusal names the limit. FMI 2.0 has only the last limit (see
/// `fmi2_set_time_not_in_event_mode_nor_before_the_last_event`).
#[test]
fn fmi3_set_time_does_not_go_back_too_far() {
    let ctm = |start: f64| {
        let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
        assert_eq!(
            i.enter_initialization_mode_with(None, start, None),
            Status::Ok
        );
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
        (i, msgs)
    };
    let (mut i, msgs) = ctm(1.0);
    assert_eq!(i.set_time(0.5), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3SetTime: time 0.5 s is before startTime 1 s; going back in time is allowed only to there"
    );
    let (mut i, msgs) = ctm(0.0);
    for t in [0.1, 0.2, 0.3] {
        assert_eq!(i.set_time(t), Status::Ok);
        assert_eq!(i.completed_integrator_step(), Ok((false, false)));
    }
    assert_eq!(
        i.set_time(0.2),
        Status::Ok,
        "the second last step is allowed"
    );
    assert_eq!(i.set_time(0.15), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3SetTime: time 0.15 s is before the time of the second last fmi3CompletedIntegratorStep 0.2 s; going back in time is allowed only to there"
    );
    let (mut i, msgs) = ctm(0.0);
    assert_eq!(i.set_time(0.5), Status::Ok);
    let snap = i.get_state().unwrap();
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(i.set_time(0.5), Status::Ok);
    assert_eq!(i.set_time(0.4), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3SetTime: time 0.4 s is before the time of the last fmi3EnterEventMode 0.5 s; going back in time is allowed only to there"
    );
    // an FMU state brings its own history: before the event, 0.4 is allowed again
    assert_eq!(i.reset(), Status::Ok);
    let (mut j, _) = ctm(0.0);
    assert_eq!(j.set_state(&snap), Status::Ok);
    assert_eq!(j.set_time(0.4), Status::Ok);
    // restored from bytes: not before the state's own time
    let bytes = j.serialize(&snap).unwrap();
    let (mut k, kmsgs) = toy3_of::<Lin>(Interface::ModelExchange);
    let restored = k.deserialize(&bytes).unwrap();
    assert_eq!(k.set_state(&restored), Status::Ok);
    assert_eq!(k.set_time(0.5), Status::Ok);
    assert_eq!(k.set_time(0.45), Status::Error);
    assert!(
        last(&kmsgs).contains("restored by fmi3DeserializeFMUState 0.5 s"),
        "{}",
        last(&kmsgs)
    );
    // FMI 2.0: no startTime limit
    let (mut i2, _) = lin2();
    assert_eq!(i2.setup_experiment(None, 1.0, None), Status::Ok);
    assert_eq!(i2.enter_initialization_mode(), Status::Ok);
    assert_eq!(i2.exit_initialization_mode(), Status::Ok);
    assert_eq!(i2.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(i2.set_time(0.5), Status::Ok);
}

/// A new FMI 2.0 Model Exchange instance of `Lin`.
fn lin2() -> (Instance<Lin>, Msgs) {
    let (sink, msgs) = recorder();
    let guid: &'static str = Box::leak(fmi::guid::<Lin>().unwrap().into_boxed_str());
    let i = Instance::<Lin>::new_for(Interface::ModelExchange, "lin2", guid, false, sink);
    (i, msgs)
}

/// ... in event mode right after initialization.
fn lin2_event_mode() -> (Instance<Lin>, Msgs) {
    let (mut i, msgs) = lin2();
    let started = [
        i.setup_experiment(None, 0.0, None),
        i.enter_initialization_mode(),
    ];
    assert_eq!(started, [Status::Ok; 2]);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), MachineState::EventMode);
    (i, msgs)
}

/// FMI 2.0 §3.2.3: fmi2SetTime in event mode only for an FMU without continuous states
/// (condition 8; `Lin` has two, and the layer offers Model Exchange only to models with
/// some); §3.2.1: "As soon as an event occurred (fmi2EnterEventMode was called), going back in
/// time is forbidden". Both answer fmi2Error naming the function and the state, and the
/// instance is in `error` afterwards.
#[test]
fn fmi2_set_time_not_in_event_mode_nor_before_the_last_event() {
    let (mut i, msgs) = lin2_event_mode();
    assert_eq!(i.set_time(0.0), Status::Error);
    assert_eq!(last(&msgs), "fmi2SetTime: not allowed in state eventMode");
    assert_eq!(i.state(), MachineState::Error);
    assert_eq!(i.enter_continuous_time_mode(), Status::Error);

    let (mut i, msgs) = lin2_event_mode();
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    // before any event the integrator may go back (a rejected step)
    for t in [0.3, 0.5, 0.2] {
        assert_eq!(i.set_time(t), Status::Ok, "t = {t}");
    }
    assert_eq!(i.set_time(0.5), Status::Ok);
    let snap = i.get_state().unwrap();
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.new_discrete_states().map(|_| ()), Ok(()));
    // the new rule in event mode: the state named is eventMode
    let (mut e, emsgs) = lin2_event_mode();
    assert_eq!(e.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(e.set_time(0.5), Status::Ok);
    assert_eq!(e.enter_event_mode(), Status::Ok);
    assert_eq!(e.set_time(0.5), Status::Error);
    assert_eq!(last(&emsgs), "fmi2SetTime: not allowed in state eventMode");
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(i.set_time(0.5), Status::Ok, "the time of the event itself");
    assert_eq!(i.set_time(0.1), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi2SetTime: time 0.1 s is before the time of the last fmi2EnterEventMode 0.5 s; going back in time is allowed only to there (state continuousTimeMode)"
    );
    assert_eq!(i.state(), MachineState::Error);
    assert_eq!(i.completed_integrator_step(), Err(Status::Error));
    // fmi2Reset forgets the event; an FMU state from before it brings its own history
    assert_eq!(i.reset(), Status::Ok);
    let (mut j, _) = lin2_event_mode();
    assert_eq!(j.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(j.set_time(0.1), Status::Ok, "after fmi2Reset");
    assert_eq!(j.set_state(&snap), Status::Ok);
    assert_eq!(
        j.set_time(0.1),
        Status::Ok,
        "the FMU state is from before the event"
    );
}

/// FMI 3.0 §3.2.1: fmi3SetTime is listed for Continuous-Time Mode only; in Event Mode it
/// answers fmi3Error naming the function and the state, and the instance is in Terminated.
#[test]
fn fmi3_set_time_only_in_continuous_time_mode() {
    let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
    let start = i.enter_initialization_mode_with(Some(1e-6), 0.5, Some(2.0));
    assert_eq!(
        (start, i.exit_initialization_mode()),
        (Status::Ok, Status::Ok)
    );
    assert_eq!(i.state(), MachineState::EventMode);
    assert_eq!(i.new_discrete_states().map(|_| ()), Ok(()));
    assert_eq!(i.set_time(0.5), Status::Error);
    assert_eq!(last(&msgs), "fmi3SetTime: not allowed in state Event Mode");
    assert_eq!(i.state(), MachineState::Terminated);
}

/// FMI 3.0 §2.3.2, Instantiated: "Get variable start values as defined in modelDescription.xml
/// | fmi3Get{VariableType}". Every typed getter answers the start values; a value set in
/// Instantiated is the start value from then on and is read back; a variable without a start
/// value (initial = calculated: the output y, the calculated parameter two_k; the independent
/// variable time) is refused naming the function, the state and the variable.
#[test]
fn fmi3_get_in_instantiated_answers_the_start_values() {
    let (mut i, msgs) = toy3();
    let mut x = [f64::NAN; 3];
    assert_eq!(i.get_float64(&[0, 2, 3], &mut x), Status::Ok);
    assert_eq!(x, [0.0, 2.0, 1.0]);
    let got = |i: &mut Instance<Toy>, func: &str, kind: Kind, vr: u32| {
        let mut g = None;
        assert_eq!(
            i.get(func, kind, &[vr], &mut |_, v| g = Some(v)),
            Status::Ok
        );
        g.unwrap()
    };
    assert!(matches!(
        got(&mut i, "fmi3GetInt32", Kind::Integer, 7),
        Got::Integer(3)
    ));
    assert!(matches!(
        got(&mut i, "fmi3GetInt64", Kind::Int64, 5),
        Got::Integer(2)
    ));
    assert!(matches!(
        got(&mut i, "fmi3GetBoolean", Kind::Boolean, 6),
        Got::Boolean(true)
    ));
    assert!(
        matches!(got(&mut i, "fmi3GetString", Kind::String, 8), Got::String(s) if s == "a%b#c")
    );
    // Set, then Get: the value set
    assert_eq!(i.set_real(&[2], &[3.5]), Status::Ok);
    assert_eq!(
        i.set("fmi3SetInt64", Kind::Int64, &[5], &|_| Value::Int64(1)),
        Status::Ok
    );
    assert_eq!(
        i.set("fmi3SetInt32", Kind::Integer, &[7], &|_| Value::Integer(9)),
        Status::Ok
    );
    assert_eq!(
        i.set("fmi3SetBoolean", Kind::Boolean, &[6], &|_| Value::Boolean(
            false
        )),
        Status::Ok
    );
    assert_eq!(
        i.set("fmi3SetString", Kind::String, &[8], &|_| Value::String(
            "set"
        )),
        Status::Ok
    );
    let mut k = [f64::NAN];
    assert_eq!(i.get_float64(&[2], &mut k), Status::Ok);
    assert_eq!(k, [3.5]);
    assert!(matches!(
        got(&mut i, "fmi3GetInt64", Kind::Int64, 5),
        Got::Integer(1)
    ));
    assert!(matches!(
        got(&mut i, "fmi3GetInt32", Kind::Integer, 7),
        Got::Integer(9)
    ));
    assert!(matches!(
        got(&mut i, "fmi3GetBoolean", Kind::Boolean, 6),
        Got::Boolean(false)
    ));
    assert!(matches!(got(&mut i, "fmi3GetString", Kind::String, 8), Got::String(s) if s == "set"));
    assert_eq!(i.state(), MachineState::Instantiated);
    // no start value: refused, and the instance is in Terminated
    for (vr, what) in [
        (1, "y (value reference 1) has"),
        (4, "two_k (value reference 4) has"),
        (
            9,
            "value reference 9 (time) is the independent variable and has",
        ),
    ] {
        let (mut i, msgs) = toy3();
        assert_eq!(i.get_float64(&[0, vr], &mut [0.0; 2]), Status::Error);
        assert_eq!(
            last(&msgs),
            format!("fmi3GetFloat64: not allowed in state Instantiated: {what} no start value")
        );
        assert_eq!(i.state(), MachineState::Terminated);
    }
    // FMI 2.0 keeps its table: no Get in instantiated
    let (mut i2, msgs2) = toy();
    assert_eq!(i2.get_real(&[2], &mut k), Status::Error);
    assert_eq!(
        last(&msgs2),
        "fmi2GetReal: not allowed in state instantiated"
    );
    drop(msgs);
}

/// FMI 3.0: an Enumeration is read and written through fmi3GetInt64/fmi3SetInt64, not Int32.
#[test]
fn fmi3_enumerations_go_through_int64() {
    let (mut i, msgs) = toy3();
    assert_eq!(
        i.set("fmi3SetInt32", Kind::Integer, &[5], &|_| Value::Integer(1)),
        Status::Error
    );
    assert_eq!(
        last(&msgs),
        "fmi3SetInt32: value reference 5 (mode) is a Enumeration (Int64) variable, not Int32"
    );
    for (n, ok) in [
        (1_i64, true),
        (2, true),
        (0, false),
        (3, false),
        (1 << 40, false),
    ] {
        let (mut i, msgs) = toy3();
        let s = i.set("fmi3SetInt64", Kind::Int64, &[5], &|_| Value::Int64(n));
        assert_eq!(s == Status::Ok, ok, "{n}: {}", last(&msgs));
        if ok {
            assert_eq!(i.model().mode as i64, n);
        } else {
            assert_eq!(i.model().mode, 2, "unchanged");
            assert!(last(&msgs).contains(&format!("= {n} is not an item of enumeration Mode")));
        }
    }
    let (mut i, _) = ready3();
    let mut got = None;
    assert_eq!(
        i.get(
            "fmi3GetInt64",
            Kind::Int64,
            &[5],
            &mut |_, g| if let Got::Integer(x) = g {
                got = Some(x)
            }
        ),
        Status::Ok
    );
    assert_eq!(got, Some(2));
    // Int64 is no FMI 2.0 type
    let (mut j, _) = toy();
    assert_eq!(
        j.set("x", Kind::Int64, &[5], &|_| Value::Int64(1)),
        Status::Error
    );
}

/// FMI 3.0 log messages are plain strings: only `#` is escaped (as `##`).
#[test]
fn fmi3_log_messages_escape_only_hash() {
    let (mut i, msgs) = toy3();
    let _ = i.set_debug_logging(true, &[]);
    i.log(Status::Ok, "logEvents", "100% #1#");
    // no printf in FMI 3.0 (`%` stays), but `#` is the escape character of variable
    // references (§2.3.1 logMessage)
    assert_eq!(last(&msgs), "100% ##1##");
    assert_eq!(
        i.set("fmi3SetString", Kind::String, &[99], &|_| Value::String(
            "a%b"
        )),
        Status::Error
    );
    assert_eq!(last(&msgs), "fmi3SetString: unknown value reference 99");
}

/// A discarded fmi3DoStep leaves the instance in Step Mode in the same state as before the call
/// (FMI 3.0 has no Step Discarded state, §4.2.1): Get reads the values from before the step,
/// and the next fmi3DoStep from the same point with a step the model accepts works. FMI 2.0
/// still goes to stepFailed.
#[test]
fn fmi3_discarded_step_stays_in_step_mode() {
    let (mut i, msgs) = ready3();
    assert_eq!(i.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5), Status::Ok);
    let snap = i.get_state().unwrap();
    assert_eq!(i.set_real(&[0], &[9.5]), Status::Ok);
    assert_eq!(i.do_step(0.5, 0.5), Status::Discard);
    assert_eq!(last(&msgs), "fmi3DoStep: u too large for this toy");
    assert_eq!(i.state(), MachineState::StepMode);
    assert_eq!(i.last_successful_time(), 0.5);
    assert_eq!(i.time(), 0.5);
    assert_eq!(real(&mut i, 1), 1.0);
    // the same instance continues from t = 0.5 (with an input the toy accepts)
    assert_eq!(i.set_real(&[0], &[2.0]), Status::Ok);
    assert_eq!(i.do_step(0.5, 0.5), Status::Ok);
    assert_eq!(i.time(), 1.0);
    // bit for bit what an instance that never saw the discard computes
    let (mut j, _) = ready3();
    assert_eq!(j.set_real(&[0], &[1.0]), Status::Ok);
    assert_eq!(j.do_step(0.0, 0.5), Status::Ok);
    assert_eq!(j.set_real(&[0], &[2.0]), Status::Ok);
    assert_eq!(j.do_step(0.5, 0.5), Status::Ok);
    assert_eq!(real(&mut i, 1).to_bits(), real(&mut j, 1).to_bits());
    // fmi3Terminate after a discard, and the saved state restores into Step Mode
    let (mut k, _) = ready3();
    assert_eq!(k.set_real(&[0], &[9.5]), Status::Ok);
    assert_eq!(k.do_step(0.0, 0.5), Status::Discard);
    assert_eq!(k.terminate(), Status::Ok);
    assert_eq!(k.state(), MachineState::Terminated);
    assert_eq!(i.set_state(&snap), Status::Ok);
    assert_eq!(i.state(), MachineState::StepMode);
    assert_eq!(i.do_step(0.5, 0.5), Status::Ok);
    // FMI 2.0 unchanged: stepFailed, no further step
    let (mut i2, msgs2) = ready();
    assert_eq!(i2.set_real(&[0], &[9.5]), Status::Ok);
    assert_eq!(i2.do_step(0.0, 0.5), Status::Discard);
    assert_eq!(i2.state(), MachineState::StepFailed);
    assert_eq!(i2.do_step(0.0, 0.5), Status::Error);
    assert_eq!(last(&msgs2), "fmi2DoStep: not allowed in state stepFailed");
}

/// FMU states serialize in the same format as FMI 2.0 with the same validation, and a state
/// of one FMI version is refused by an instance of the other (their states differ).
#[test]
fn fmi3_states_serialize_and_do_not_cross_versions() {
    let (mut i, _) = ready3();
    assert_eq!(i.set_real(&[0], &[0.3]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    let snap = i.get_state().unwrap();
    let bytes = i.serialize(&snap).unwrap();
    for k in 1..5 {
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    let y = real(&mut i, 1);
    let (mut j, _) = toy3();
    let s = j.deserialize(&bytes).unwrap();
    assert_eq!(j.set_state(&s), Status::Ok);
    for k in 1..5 {
        assert_eq!(j.do_step(k as f64 * 0.1, 0.1), Status::Ok);
    }
    assert_eq!(real(&mut j, 1).to_bits(), y.to_bits());
    for pos in [0, 9, bytes.len() / 2, bytes.len() - 3] {
        let mut b = bytes.clone();
        b[pos] ^= 0x40;
        let (mut k, msgs) = toy3();
        assert!(k.deserialize(&b).is_err(), "flip at {pos}");
        assert!(
            last(&msgs).starts_with("fmi3DeserializeFMUState: "),
            "{}",
            last(&msgs)
        );
    }
    // FMI 2.0 state (stepComplete) into an FMI 3.0 instance, and the reverse
    let (mut i2, _) = ready();
    let snap2 = i2.get_state().unwrap();
    let b2 = i2.serialize(&snap2).unwrap();
    let (mut k, msgs) = toy3();
    assert!(k.deserialize(&b2).is_err());
    assert_eq!(
        last(&msgs),
        "fmi3DeserializeFMUState: serialized FMU state: the FMU state is in state stepComplete (FMI 2.0), which an FMI 3.0 Co-Simulation instance does not have"
    );
    let (mut k2, msgs2) = toy();
    assert!(k2.deserialize(&bytes).is_err());
    assert!(last(&msgs2).contains("stepMode"), "{}", last(&msgs2));
}

/// A serialized FMU state (checksum intact) that says its instance was in FMI 2.0's `fatal`,
/// where no FMU state can be taken, is refused: restored, it would leave an instance on which
/// not even fmi2FreeFMUstate is allowed.
#[test]
fn a_state_in_fatal_is_refused() {
    let (mut i, _) = ready();
    let snap = i.get_state().unwrap();
    let bytes = i.serialize(&snap).unwrap();
    let mut core = fmi::snapshot::deserialize::<Toy>(i.guid(), &bytes).unwrap();
    core.state = fmi::sequence::MachineState::Fatal;
    let forged = fmi::snapshot::serialize(i.guid(), &core).unwrap();
    let (mut k, msgs) = toy();
    assert!(k.deserialize(&forged).is_err());
    assert_eq!(
        last(&msgs),
        "fmi2DeSerializeFMUstate: serialized FMU state: the FMU state is in state fatal, in which no FMU state can be taken"
    );
}

/// An FMU-state pointer of one FMI version is refused by fmi3SetFMUState / fmi2SetFMUstate and
/// by serialization of the other version (the states differ), with a message; the instance is
/// then Terminated (3.0) or in `error` (2.0), as after any error.
#[test]
fn fmu_state_pointers_do_not_cross_versions() {
    let (mut i2, _) = ready();
    let s2 = i2.get_state().unwrap();
    let (mut i3, msgs3) = ready3();
    let s3 = i3.get_state().unwrap();
    assert_eq!(i3.set_state(&s2), Status::Error);
    assert_eq!(
        last(&msgs3),
        "fmi3SetFMUState: the FMU state was made by an FMI 2.0 instance; an FMI 3.0 instance takes only FMI 3.0 FMU states"
    );
    assert_eq!(i3.state(), MachineState::Terminated);
    assert!(i3.serialize(&s2).is_err());
    assert_eq!(
        last(&msgs3),
        "fmi3SerializeFMUState: the FMU state was made by an FMI 2.0 instance; an FMI 3.0 instance takes only FMI 3.0 FMU states"
    );
    // in a state both versions have (Instantiated) too
    let (mut fresh2, _) = toy();
    let s2i = fresh2.get_state().unwrap();
    let (mut fresh3, _) = toy3();
    assert_eq!(fresh3.set_state(&s2i), Status::Error);
    let (mut j2, msgs2) = ready();
    assert_eq!(j2.set_state(&s3), Status::Error);
    assert_eq!(
        last(&msgs2),
        "fmi2SetFMUstate: the FMU state was made by an FMI 3.0 instance; an FMI 2.0 instance takes only FMI 2.0 FMU states"
    );
    assert_eq!(j2.state(), MachineState::Error);
    // same version: accepted
    let (mut k3, _) = ready3();
    assert_eq!(k3.set_state(&s3), Status::Ok);
    let (mut k2, _) = ready();
    assert_eq!(k2.set_state(&s2), Status::Ok);
}

/// A two-state linear model with an exact Jacobian, for the FMI 3.0 Model Exchange path and
/// the adjoint derivative: x1' = -x1 + 2 x2, x2' = u - x2, z = x1 + 3 u.
#[derive(Clone, Default, Serialize, Deserialize)]
struct Lin {
    u: f64,
    x1: f64,
    x2: f64,
    z: f64,
    d1: f64,
    d2: f64,
}

impl Model for Lin {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Lin",
            model_identifier: "Lin",
            description: "Two-state linear system",
            author: "tests",
            version: "1",
            default_experiment: (0.0, 1.0, 1e-6, 0.01),
        }
    }
    fn units() -> fmi::Units {
        vec![fmi::md::Unit::si("m", [0, 1, 0, 0, 0, 0, 0, 0])]
    }
    fn variables() -> Vec<Var<Self>> {
        fmi::variables![Lin;
            real u: input, "m", "input" => u;
            real x1: output, "m", depends(x1), "state 1" => x1;
            real x2: output, "m", depends(x2), "state 2" => x2;
            real z: output, "m", depends(u, x1), "output" => z;
            real der(x1): local, "m", depends(x1, x2), "derivative 1" => d1;
            real der(x2): local, "m", depends(u, x2), "derivative 2" => d2;
        ]
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.x1 = 1.0;
        self.x2 = 0.5;
        self.evaluate();
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.evaluate();
        self.x1 += h * self.d1;
        self.x2 += h * self.d2;
        self.evaluate();
        Ok(())
    }
    fn get_continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&[self.x1, self.x2]);
    }
    fn set_continuous_states(&mut self, x: &[f64]) {
        (self.x1, self.x2) = (x[0], x[1]);
    }
    fn evaluate(&mut self) {
        self.d1 = -self.x1 + 2.0 * self.x2;
        self.d2 = self.u - self.x2;
        self.z = self.x1 + 3.0 * self.u;
    }
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;
    fn jacobian(&self, jac: &mut [f64]) {
        // rows der(x1), der(x2), x1, x2, z; columns x1, x2, u
        jac.copy_from_slice(&[
            -1.0, 2.0, 0.0, //
            0.0, -1.0, 1.0, //
            1.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, //
            1.0, 0.0, 3.0,
        ]);
    }
}

/// The FMI 3.0 Model Exchange path: Event Mode after initialization, fmi3UpdateDiscreteStates
/// (no events), Continuous-Time Mode, states and derivatives, the 3.0 names in messages, the
/// variable dependencies of the model structure.
#[test]
fn fmi3_model_exchange_path() {
    let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
    assert_eq!(i.number_of_continuous_states(), Ok(2));
    assert_eq!(i.number_of_event_indicators(), Ok(0));
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), MachineState::EventMode);
    let e = i.new_discrete_states().unwrap();
    assert!(!e.new_discrete_states_needed && e.next_event_time.is_none());
    assert_eq!(i.set_continuous_states(&[1.0, 2.0]), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3SetContinuousStates: not allowed in state Event Mode"
    );
    let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(i.set_time(0.5), Status::Ok);
    assert_eq!(i.set_continuous_states(&[1.0, 2.0]), Status::Ok);
    assert_eq!(i.set_real(&[0], &[4.0]), Status::Ok);
    let mut dx = [0.0; 2];
    assert_eq!(i.get_derivatives(&mut dx), Status::Ok);
    assert_eq!(dx, [3.0, 2.0]);
    let mut t = [0.0];
    assert_eq!(i.get_float64(&[6], &mut t), Status::Ok);
    assert_eq!(t[0], 0.5);
    assert_eq!(i.completed_integrator_step(), Ok((false, false)));
    let mut short = [0.0; 1];
    assert_eq!(i.get_derivatives(&mut short), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3GetContinuousStateDerivatives: nx = 1, but the model has 2"
    );
    // dependencies as in the ModelStructure (value references)
    let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
    let f = fmi::sequence::Func::GetVariableDependencies;
    assert_eq!(i.variable_dependencies(f, 4), Ok(vec![1, 2]));
    assert_eq!(i.variable_dependencies(f, 5), Ok(vec![0, 2]));
    assert_eq!(i.variable_dependencies(f, 3), Ok(vec![0, 1]));
    assert_eq!(i.variable_dependencies(f, 0), Err(Status::Error));
    assert!(
        last(&msgs).starts_with("fmi3GetVariableDependencies: value reference 0 (u) is neither an output nor a state derivative"),
        "{}",
        last(&msgs)
    );
    // a co-simulation-only model offers no FMI 3.0 Model Exchange functions in Co-Simulation
    let (mut c, msgs) = ready3();
    assert_eq!(c.number_of_continuous_states(), Err(Status::Error));
    assert_eq!(
        last(&msgs),
        "fmi3GetNumberOfContinuousStates: not allowed in state Step Mode"
    );
    assert_eq!(c.enter_event_mode(), Status::Error);
    assert_eq!(
        last(&msgs),
        "fmi3EnterEventMode: this Co-Simulation FMU has no Event Mode (hasEventMode=false)"
    );
}

/// fmi3GetAdjointDerivative is the transpose of the same Jacobian as the directional
/// derivative: `<w, J s> = <Jᵀ w, s>`, and the entries where J is not symmetric are right.
#[test]
fn fmi3_adjoint_derivative_is_the_transposed_jacobian() {
    let (mut i, msgs) = toy3_of::<Lin>(Interface::ModelExchange);
    assert_eq!(
        i.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    // unknowns der(x1), der(x2), z; knowns x1, x2, u
    let unknowns = [4, 5, 3];
    let knowns = [1, 2, 0];
    let mut out = [0.0; 3];
    assert_eq!(
        i.get_adjoint_derivative(&unknowns, &knowns, &[1.0, 0.0, 0.0], &mut out),
        Status::Ok
    );
    assert_eq!(out, [-1.0, 2.0, 0.0], "row der(x1) of J = column of Jᵀ");
    assert_eq!(
        i.get_adjoint_derivative(&unknowns, &knowns, &[0.0, 1.0, 0.0], &mut out),
        Status::Ok
    );
    assert_eq!(out, [0.0, -1.0, 1.0]);
    let w = [0.3, -1.7, 2.2];
    let s = [1.1, 0.4, -0.9];
    let mut js = [0.0; 3];
    let mut jtw = [0.0; 3];
    assert_eq!(
        i.get_directional_derivative(&unknowns, &knowns, &s, &mut js),
        Status::Ok
    );
    assert_eq!(
        i.get_adjoint_derivative(&unknowns, &knowns, &w, &mut jtw),
        Status::Ok
    );
    let lhs: f64 = w.iter().zip(&js).map(|(a, b)| a * b).sum();
    let rhs: f64 = jtw.iter().zip(&s).map(|(a, b)| a * b).sum();
    assert!((lhs - rhs).abs() < 1e-12, "{lhs} vs {rhs}");
    // a non-square selection: one unknown (z), two knowns (x1, u)
    let mut two = [0.0; 2];
    assert_eq!(
        i.get_adjoint_derivative(&[3], &[1, 0], &[2.0], &mut two),
        Status::Ok
    );
    assert_eq!(two, [2.0, 6.0]);
    // counts must match: seed has one value per unknown
    assert_eq!(
        i.get_adjoint_derivative(&[3], &[1, 0], &[2.0, 1.0], &mut two),
        Status::Error
    );
    assert!(
        last(&msgs).starts_with("fmi3GetAdjointDerivative: nSeed = 2"),
        "{}",
        last(&msgs)
    );
    // the directional derivative of an FMI 3.0 instance equals the FMI 2.0 one bit for bit
    let (mut j, _) = toy3_of::<Lin>(Interface::ModelExchange);
    let mut j2 = {
        let guid: &'static str = Box::leak(fmi::guid::<Lin>().unwrap().into_boxed_str());
        Instance::<Lin>::new_for(
            Interface::ModelExchange,
            "l2",
            guid,
            false,
            Box::new(|_: &str, _: Status, _: &str, _: &str| {}),
        )
    };
    assert_eq!(
        j.enter_initialization_mode_with(None, 0.0, None),
        Status::Ok
    );
    assert_eq!(j2.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(j2.enter_initialization_mode(), Status::Ok);
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    assert_eq!(
        j.get_directional_derivative(&unknowns, &knowns, &s, &mut a),
        Status::Ok
    );
    assert_eq!(
        j2.get_directional_derivative(&unknowns, &knowns, &s, &mut b),
        Status::Ok
    );
    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
    assert_eq!(a, js);
}

unsafe extern "C" fn collect3(
    env: *mut std::ffi::c_void,
    _status: i32,
    _category: *const std::ffi::c_char,
    message: *const std::ffi::c_char,
) {
    let out = &mut *(env as *mut Vec<String>);
    out.push(
        std::ffi::CStr::from_ptr(message)
            .to_string_lossy()
            .into_owned(),
    );
}

/// fmi3InstantiateCoSimulation refuses requiredIntermediateVariables (no variable has
/// intermediateUpdate = true, §2.3.1) with NULL and a message naming the first one; an empty
/// set (also with a NULL array) instantiates.
#[test]
fn fmi3_required_intermediate_variables_are_refused() {
    use fmi::ffi::fmi3::instantiate_co_simulation;
    // a model id of the test's own: the component is made and freed here with it
    const ID: u64 = 0x746f_7933;
    let guid: &'static str = Box::leak(fmi::guid::<Toy>().unwrap().into_boxed_str());
    let token = std::ffi::CString::new(guid).unwrap();
    let name = c"toy";
    let mut log: Vec<String> = Vec::new();
    let env = &mut log as *mut Vec<String> as *mut std::ffi::c_void;
    let make = |vrs: &[u32], n: usize| unsafe {
        instantiate_co_simulation::<Toy, ID>(
            guid,
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            if vrs.is_empty() {
                std::ptr::null()
            } else {
                vrs.as_ptr()
            },
            n,
            env,
            Some(collect3),
            None,
        )
    };
    assert!(make(&[1], 1).is_null());
    assert!(make(&[], 2).is_null(), "NULL array with a count");
    let ok = make(&[], 0);
    assert!(!ok.is_null());
    // SAFETY: a live component of `Toy` with model id `ID`, freed once.
    unsafe { fmi::ffi::shared::free_instance::<Toy, ID>(ok) };
    assert_eq!(
        log[0],
        "fmi3InstantiateCoSimulation: requiredIntermediateVariables lists value reference 1 (y) (1 in all), but no variable of this FMU has intermediateUpdate = true (providesIntermediateUpdate=false); instantiate with nRequiredIntermediateVariables = 0"
    );
    assert_eq!(
        log[1],
        "fmi3InstantiateCoSimulation: requiredIntermediateVariables is NULL but 2 values were requested"
    );
    assert_eq!(log.len(), 2);
}

/// The toy of the alias rules: `u` (input), `y` (output, m), `k` (parameter), `mode`
/// (Enumeration parameter), `n` (Integer parameter), and then the alias (or misplaced
/// declaration) of case `C`, planted through the declaration API ([`Var::alias_of`]).
#[derive(Clone, Default, Serialize, Deserialize)]
struct Aliased<const C: u8> {
    u: f64,
    y: f64,
    k: f64,
    mode: i32,
    n: i32,
}

impl<const C: u8> Model for Aliased<C> {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Aliased",
            model_identifier: "Aliased",
            description: "variables and one alias",
            ..Toy::info()
        }
    }
    fn units() -> fmi::Units {
        Toy::units()
    }
    fn variables() -> Vec<Var<Self>> {
        type V<const C: u8> = Var<Aliased<C>>;
        let u = || V::<C>::real("u", "input", |m| m.u, |m, v| m.u = v).input();
        let y = || V::<C>::real("y", "output", |m| m.y, |m, v| m.y = v).output();
        let k = || V::<C>::real("k", "gain", |m| m.k, |m, v| m.k = v).parameter();
        let mode = || {
            V::<C>::enumeration("mode", "speed", &MODE, |m| m.mode.max(1), |m, v| m.mode = v)
                .parameter()
        };
        let n = || V::<C>::integer("n", "count", |m| m.n, |m, v| m.n = v).parameter();
        let mut vars = vec![u(), y().unit("m"), k(), mode(), n()];
        let mut exact_output = u();
        exact_output.causality = fmi::Causality::Output;
        exact_output.initial = Some(fmi::Initial::Exact);
        let mut approx = k();
        approx.causality = fmi::Causality::CalculatedParameter;
        approx.initial = Some(fmi::Initial::Approx);
        let mut extra = match C {
            // legal in FMI 2.0: an output under a second name
            0 => vec![y().unit("m")],
            // two parameters, two inputs, an Enumeration parameter twice (main's law_int)
            1 => vec![k()],
            2 => vec![u()],
            3 => vec![mode()],
            // a parameter and a calculated parameter with initial approx (settable before
            // initialization)
            4 => vec![approx],
            // an output whose alias is discrete (another variability)
            5 => vec![y().unit("m").discrete()],
            // an output whose alias has no unit
            6 => vec![y()],
            // an Integer alias of the Enumeration (another type: main's law_int by type)
            7 => vec![V::<C>::integer("n2", "count", |m| m.mode, |m, v| m.mode = v).parameter()],
            // a Real alias of an Integer
            8 => vec![V::<C>::real("n2", "count", |m| m.n as f64, |_, _| {}).local()],
            // an alias of a name that is not declared, an alias of an alias
            9 => vec![y().unit("m").alias_of("nothing")],
            10 => vec![
                y().unit("m").alias_of("y"),
                y().unit("m").alias_of("y_alias"),
            ],
            // an alias declared before an ordinary variable
            11 => vec![
                y().unit("m"),
                V::<C>::integer("late", "count", |m| m.n, |m, v| m.n = v).parameter(),
            ],
            // an output with initial exact (settable before initialization) as an alias of
            // the input u
            12 => vec![exact_output],
            _ => vec![],
        };
        // Every case's first extra declaration is the alias (if it is not already one): of
        // the variable of its name, under the name `<name>_alias`.
        if let Some(a) = extra.first_mut() {
            if a.alias_of.is_none() {
                a.alias_of = Some(match (C, a.name) {
                    (7, _) => "mode",
                    (8, _) => "n",
                    (_, name) => name,
                });
            }
            a.name = match C {
                7 | 8 => "n2",
                _ => Box::leak(format!("{}_alias", a.name).into_boxed_str()),
            };
        }
        if C == 10 {
            extra[0].name = "y_alias";
            extra[1].name = "y_alias2";
        }
        vars.extend(extra);
        vars
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
}

/// The 2.0 derivation's refusal of case `C`.
fn refusal<const C: u8>() -> String {
    match fmi::model_description::<Aliased<C>>("") {
        Ok(_) => panic!("case {C}: the 2.0 description was derived"),
        Err(e) => e.0,
    }
}

/// A legal FMI 2.0 alias: the alias has the value reference of its variable and appears in the
/// ModelStructure as an output; the instance serves the value reference through the
/// variable's declaration (the alias is not a second entry). The FMI 3.0 edition refuses it:
/// 3.0 value references are unique.
#[test]
fn a_legal_alias_shares_the_value_reference_and_has_no_fmi3_edition() {
    let md = fmi::model_description::<Aliased<0>>("").unwrap();
    let vars = &md.model_variables.variables;
    assert_eq!(vars.len(), 6);
    assert_eq!(
        (vars[5].name.as_str(), vars[5].value_reference),
        ("y_alias", vars[1].value_reference)
    );
    let outputs: Vec<u32> = md
        .model_structure
        .outputs
        .as_ref()
        .unwrap()
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert_eq!(outputs, [2, 6]);
    let e = fmi::model_description3::<Aliased<0>>("").unwrap_err();
    assert_eq!(
        e.0,
        "y and y_alias have the same value reference 1; FMI 3.0 requires unique value references (section 2.4.7)"
    );
    let (sink, _) = recorder();
    let mut i = Instance::<Aliased<0>>::new("a", "", false, sink);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    // value references 0..4 and nothing else
    let mut got = [0.0];
    assert_eq!(i.get_real(&[1], &mut got), Status::Ok);
    let mut none = 0;
    let s = i.get("fmi2GetReal", Kind::Real, &[5], &mut |_, _| none += 1);
    assert_eq!(
        (s, none),
        (Status::Error, 0),
        "value reference 5 is not a variable"
    );
}

/// FMI 2.0 §2.2.7, planted through the declarations: each forbidden alias set is refused when
/// the description is derived, with a message that names the variables and the rule.
#[test]
fn forbidden_alias_sets_are_refused_naming_the_variables() {
    let settable = "can all be set with fmi2Set";
    let cases: [(String, &str); 6] = [
        (refusal::<1>(), "alias set k, k_alias (Real value reference 2): k and k_alias can all be set with fmi2SetReal; at most one variable of an alias set may be settable (parameter, input, or initial exact/approx) (FMI 2.0 section 2.2.7)"),
        (refusal::<2>(), "alias set u, u_alias (Real value reference 0): u and u_alias"),
        (refusal::<3>(), "alias set mode, mode_alias (Integer value reference 3): mode and mode_alias"),
        (refusal::<4>(), "alias set k, k_alias (Real value reference 2): k and k_alias"),
        (refusal::<12>(), "alias set u, u_alias (Real value reference 0): u and u_alias"),
        (refusal::<5>(), "alias set y, y_alias (Real value reference 1): y is Continuous but y_alias is Discrete; the variables of an alias set have one variability (FMI 2.0 section 2.2.7)"),
    ];
    for (k, (got, want)) in cases.iter().enumerate() {
        assert!(got.starts_with(want), "case {k}: {got}");
        if k < 5 {
            assert!(got.contains(settable), "case {k}: {got}");
        }
    }
    assert_eq!(
        refusal::<6>(),
        "alias set y, y_alias (Real value reference 1): y has unit Some(\"m\") but y_alias has unit None; one value has one unit (FMI 2.0 section 2.2.7)"
    );
}

/// What the layer itself needs of an alias (it serves the value reference through the
/// variable's declaration): the same type, a declared variable that is not an alias, and
/// aliases after every other declaration.
#[test]
fn aliases_the_layer_cannot_serve_are_refused() {
    for (got, want) in [
        (
            refusal::<7>(),
            "n2: alias of mode, a variable of another type",
        ),
        (refusal::<8>(), "n2: alias of n, a variable of another type"),
        (
            refusal::<9>(),
            "y_alias: alias of nothing, which is not a declared variable",
        ),
        (
            refusal::<10>(),
            "y_alias2: alias of y_alias, which is not a declared variable (or is an alias itself)",
        ),
        (
            refusal::<11>(),
            "late: declared after the alias y_alias; aliases come after every other variable",
        ),
    ] {
        assert!(got.starts_with(want), "{got}");
    }
}

/// The rules that no declaration of this layer can break alone (every non-constant variable
/// with a start value is settable here, and the layer declares no constants), checked on a
/// derived description edited by hand: two start values without two setters, two constants
/// with different start values; and the 3.0 rules on a 3.0 description: the independent
/// variable at a taken value reference, or with a start value.
#[test]
fn the_alias_rules_on_edited_descriptions() {
    use fmi::describe::rules::{check_alias_sets, check_value_references3};
    use fmi::md::{fmi3, Variability, VariableKind};
    let legal = fmi::model_description::<Aliased<0>>("").unwrap();
    assert_eq!(check_alias_sets(&legal), Ok(()));
    let mut md = legal.clone();
    for i in [1, 5] {
        let VariableKind::Real(r) = &mut md.model_variables.variables[i].kind else {
            panic!()
        };
        r.start = Some(1.0);
    }
    assert_eq!(
        check_alias_sets(&md).unwrap_err(),
        "alias set y, y_alias (Real value reference 1): y and y_alias all have a start attribute; at most one non-constant variable of an alias set may have one (FMI 2.0 section 2.2.7)"
    );
    let mut md = legal.clone();
    for i in [1, 5] {
        let v = &mut md.model_variables.variables[i];
        v.variability = Variability::Constant;
        let VariableKind::Real(r) = &mut v.kind else {
            panic!()
        };
        r.start = Some(i as f64);
    }
    assert_eq!(
        check_alias_sets(&md).unwrap_err(),
        "alias set y, y_alias (Real value reference 1): constants y and y_alias have different start values (FMI 2.0 section 2.2.7)"
    );

    let toy2 = fmi::model_description::<Toy>("").unwrap();
    let at = |vr| fmi::describe::fmi3::from_fmi2(&toy2, vr, None, false);
    assert_eq!(check_value_references3(&at(9)), Ok(()));
    assert_eq!(
        check_value_references3(&at(2)).unwrap_err(),
        "k and time have the same value reference 2; FMI 3.0 requires unique value references (section 2.4.7)"
    );
    let mut md3 = at(9);
    if let Some(fmi3::Variable::Float64(t)) = md3.model_variables.variables.last_mut() {
        t.start = Some(0.0);
    }
    assert_eq!(
        check_value_references3(&md3).unwrap_err(),
        "time: the independent variable must be a Float64 without a start value (FMI 3.0 section 2.4.7.4)"
    );
}

/// The packager's words on how a platform was tested: none here.
fn untested(_: fmi::package::Platform) -> &'static str {
    ""
}
