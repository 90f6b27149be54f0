//! Shared harness of the FMI integration tests: loads the PACKAGED FMUs (`target/fmu/*.fmu`,
//! written by `scripts/build_fmus.sh`), resolves every `fmi2*` symbol of the binary through
//! `dlopen`/`dlsym`, and wraps an instance with a per-instance log collector.
//!
//! Nothing here knows the FMI layer's Rust types: the tests see the FMUs exactly as an importer
//! (fmpy, a C master) does, through the C ABI and `modelDescription.xml`.

#![allow(dead_code, clippy::missing_safety_doc)]

/// Declares an enum of FMI functions (`#[derive(Debug, Clone, Copy, PartialEq, Eq)]`) together
/// with the constant array of all its variants in declaration order.
macro_rules! function_table {
    ($(#[$m:meta])* $vis:vis enum $name:ident; $all_vis:vis const $all:ident; { $($v:ident),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis enum $name {
            $($v),*
        }

        $all_vis const $all: [$name; [$($name::$v),*].len()] = [$($name::$v),*];
    };
}

pub mod abuse;
pub mod calls;
pub mod calls3;
pub mod fmi3;
pub mod rng;
pub mod spec;
pub mod spec3;

use model_description::{Causality, ModelDescription, VariableKind};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

// ---------------------------------------------------------------------------------------------
// C types of FMI 2.0 (fmi2TypesPlatform.h, fmi2FunctionTypes.h)

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;
pub type Vr = u32;

pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;
pub const PENDING: c_int = 5;

pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

pub const DO_STEP_STATUS: c_int = 0;
pub const PENDING_STATUS: c_int = 1;
pub const LAST_SUCCESSFUL_TIME: c_int = 2;
pub const TERMINATED: c_int = 3;

/// Name of an `fmi2Status`, for assertion messages.
pub fn status_name(s: c_int) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "(not an fmi2Status)",
    }
}

/// `fmi2CallbackFunctions`, with the function pointers as raw pointers so that a test can pass
/// NULL for any of them (same layout as `Option<fn>`).
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: *const c_void,
    pub allocate_memory: *const c_void,
    pub free_memory: *const c_void,
    pub step_finished: *const c_void,
    pub component_environment: *mut c_void,
}

type FnVoid = unsafe extern "C" fn(Component) -> c_int;

/// Every function of the FMI 2.0 co-simulation interface, resolved from one shared object.
pub struct Api {
    pub get_types_platform: unsafe extern "C" fn() -> *const c_char,
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> c_int,
    pub instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const CallbackFunctions,
        c_int,
        c_int,
    ) -> Component,
    pub free_instance: unsafe extern "C" fn(Component),
    pub setup_experiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int,
    pub enter_initialization_mode: FnVoid,
    pub exit_initialization_mode: FnVoid,
    pub terminate: FnVoid,
    pub reset: FnVoid,
    pub get_real: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> c_int,
    pub get_integer: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    pub get_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    pub get_string: unsafe extern "C" fn(Component, *const Vr, usize, *mut *const c_char) -> c_int,
    pub set_real: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> c_int,
    pub set_integer: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    pub set_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    pub set_string:
        unsafe extern "C" fn(Component, *const Vr, usize, *const *const c_char) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(Component, FmuState) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Component, FmuState, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(Component, FmuState, *mut c_char, usize) -> c_int,
    pub de_serialize_fmu_state:
        unsafe extern "C" fn(Component, *const c_char, usize, *mut FmuState) -> c_int,
    pub get_directional_derivative: unsafe extern "C" fn(
        Component,
        *const Vr,
        usize,
        *const Vr,
        usize,
        *const f64,
        *mut f64,
    ) -> c_int,
    pub set_real_input_derivatives:
        unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *const f64) -> c_int,
    pub get_real_output_derivatives:
        unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *mut f64) -> c_int,
    pub do_step: unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int,
    pub cancel_step: FnVoid,
    pub get_status: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int,
    pub get_real_status: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int,
    pub get_integer_status: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int,
    pub get_boolean_status: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int,
    pub get_string_status: unsafe extern "C" fn(Component, c_int, *mut *const c_char) -> c_int,
    // Model Exchange (exported by every FMU of the layer; refused on co-simulation instances)
    pub enter_event_mode: FnVoid,
    pub new_discrete_states: unsafe extern "C" fn(Component, *mut EventInfo) -> c_int,
    pub enter_continuous_time_mode: FnVoid,
    pub completed_integrator_step:
        unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> c_int,
    pub set_time: unsafe extern "C" fn(Component, f64) -> c_int,
    pub set_continuous_states: unsafe extern "C" fn(Component, *const f64, usize) -> c_int,
    pub get_continuous_states: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    pub get_derivatives: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    pub get_event_indicators: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    pub get_nominals_of_continuous_states:
        unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

/// Resolve `name` in `handle` as a function pointer of type `T`.
unsafe fn sym<T: Copy>(handle: *mut c_void, name: &str) -> T {
    assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
    let c = CString::new(name).unwrap();
    let p = libc::dlsym(handle, c.as_ptr());
    assert!(!p.is_null(), "the FMU binary does not export {name}");
    std::mem::transmute_copy::<*mut c_void, T>(&p)
}

impl Api {
    unsafe fn load(h: *mut c_void) -> Api {
        Api {
            get_types_platform: sym(h, "fmi2GetTypesPlatform"),
            get_version: sym(h, "fmi2GetVersion"),
            set_debug_logging: sym(h, "fmi2SetDebugLogging"),
            instantiate: sym(h, "fmi2Instantiate"),
            free_instance: sym(h, "fmi2FreeInstance"),
            setup_experiment: sym(h, "fmi2SetupExperiment"),
            enter_initialization_mode: sym(h, "fmi2EnterInitializationMode"),
            exit_initialization_mode: sym(h, "fmi2ExitInitializationMode"),
            terminate: sym(h, "fmi2Terminate"),
            reset: sym(h, "fmi2Reset"),
            get_real: sym(h, "fmi2GetReal"),
            get_integer: sym(h, "fmi2GetInteger"),
            get_boolean: sym(h, "fmi2GetBoolean"),
            get_string: sym(h, "fmi2GetString"),
            set_real: sym(h, "fmi2SetReal"),
            set_integer: sym(h, "fmi2SetInteger"),
            set_boolean: sym(h, "fmi2SetBoolean"),
            set_string: sym(h, "fmi2SetString"),
            get_fmu_state: sym(h, "fmi2GetFMUstate"),
            set_fmu_state: sym(h, "fmi2SetFMUstate"),
            free_fmu_state: sym(h, "fmi2FreeFMUstate"),
            serialized_fmu_state_size: sym(h, "fmi2SerializedFMUstateSize"),
            serialize_fmu_state: sym(h, "fmi2SerializeFMUstate"),
            de_serialize_fmu_state: sym(h, "fmi2DeSerializeFMUstate"),
            get_directional_derivative: sym(h, "fmi2GetDirectionalDerivative"),
            set_real_input_derivatives: sym(h, "fmi2SetRealInputDerivatives"),
            get_real_output_derivatives: sym(h, "fmi2GetRealOutputDerivatives"),
            do_step: sym(h, "fmi2DoStep"),
            cancel_step: sym(h, "fmi2CancelStep"),
            get_status: sym(h, "fmi2GetStatus"),
            get_real_status: sym(h, "fmi2GetRealStatus"),
            get_integer_status: sym(h, "fmi2GetIntegerStatus"),
            get_boolean_status: sym(h, "fmi2GetBooleanStatus"),
            get_string_status: sym(h, "fmi2GetStringStatus"),
            enter_event_mode: sym(h, "fmi2EnterEventMode"),
            new_discrete_states: sym(h, "fmi2NewDiscreteStates"),
            enter_continuous_time_mode: sym(h, "fmi2EnterContinuousTimeMode"),
            completed_integrator_step: sym(h, "fmi2CompletedIntegratorStep"),
            set_time: sym(h, "fmi2SetTime"),
            set_continuous_states: sym(h, "fmi2SetContinuousStates"),
            get_continuous_states: sym(h, "fmi2GetContinuousStates"),
            get_derivatives: sym(h, "fmi2GetDerivatives"),
            get_event_indicators: sym(h, "fmi2GetEventIndicators"),
            get_nominals_of_continuous_states: sym(h, "fmi2GetNominalsOfContinuousStates"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Loading the packaged FMUs

/// One loaded FMU: its model description and the C API of its binary.
pub struct Fmu {
    /// The model identifier (stem of the .fmu and of the .so).
    pub id: &'static str,
    pub md: ModelDescription,
    pub api: Api,
    /// The raw modelDescription.xml text.
    pub xml: String,
}

// The API is a table of plain function pointers into a library that is never unloaded.
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

pub const CONTROLLER: &str = "AdaptiveFeedforward";
pub const PLANT: &str = "KnuckleCylinder";

/// The repository root (the root crate's manifest directory).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where the packaged FMUs are: `$FMU_DIR` or `<repo>/target/fmu`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join("target").join("fmu"))
}

fn unzip(fmu: &Path, dest: &Path) -> Result<(), String> {
    let f = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| format!("{}: {e}", fmu.display()))?;
    for i in 0..z.len() {
        let mut entry = z.by_index(i).map_err(|e| e.to_string())?;
        let Some(rel) = entry.enclosed_name() else {
            return Err(format!("unsafe path {} in {}", entry.name(), fmu.display()));
        };
        let out = dest.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
            continue;
        }
        if let Some(p) = out.parent() {
            std::fs::create_dir_all(p).map_err(|e| e.to_string())?;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
        std::fs::write(&out, bytes).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    Ok(())
}

/// Remove `<pid>-*` directories and files of processes that no longer exist.
fn remove_stale_unpacked(root: &Path) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() {
            let p = e.path();
            let _ = std::fs::remove_dir_all(&p).or_else(|_| std::fs::remove_file(&p));
        }
    }
}

fn load(id: &'static str) -> Fmu {
    let path = fmu_dir().join(format!("{id}.fmu"));
    assert!(
        path.is_file(),
        "{} does not exist: run `bash scripts/build_fmus.sh` first (the tests load the packaged FMUs)",
        path.display()
    );
    // Unpack into a directory unique to this process and this FMU.
    let dir = repo_root()
        .join("target")
        .join("fmi-tests")
        .join(format!("{}-{id}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    unzip(&path, &dir).unwrap_or_else(|e| panic!("cannot unpack {}: {e}", path.display()));
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml"))
        .unwrap_or_else(|e| panic!("{}: no modelDescription.xml: {e}", path.display()));
    let md = model_description::read(&xml)
        .unwrap_or_else(|e| panic!("{}: modelDescription.xml: {e:?}", path.display()));
    let mi = &md.co_simulation.model_identifier;
    assert_eq!(mi, id, "modelIdentifier of {}", path.display());
    let so = dir
        .join("binaries")
        .join("linux64")
        .join(format!("{mi}.so"));
    assert!(
        so.is_file(),
        "{} is missing in {}",
        so.display(),
        path.display()
    );
    let cso = CString::new(so.to_str().unwrap()).unwrap();
    // SAFETY: loading a shared object we built; RTLD_LOCAL keeps the two FMUs' symbols apart.
    let api = unsafe {
        let h = libc::dlopen(cso.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        if h.is_null() {
            let e = CStr::from_ptr(libc::dlerror())
                .to_string_lossy()
                .into_owned();
            panic!("dlopen {}: {e}", so.display());
        }
        Api::load(h)
    };
    // The unpacked files stay while this process lives (debuggers read the symbols from them);
    // the directories of earlier test processes that have ended are removed.
    remove_stale_unpacked(dir.parent().unwrap());
    Fmu { id, md, api, xml }
}

/// The controller FMU, loaded once per test process.
pub fn controller() -> &'static Fmu {
    static F: OnceLock<Fmu> = OnceLock::new();
    F.get_or_init(|| load(CONTROLLER))
}

/// The plant FMU, loaded once per test process.
pub fn plant() -> &'static Fmu {
    static F: OnceLock<Fmu> = OnceLock::new();
    F.get_or_init(|| load(PLANT))
}

/// Both FMUs.
pub fn both() -> [&'static Fmu; 2] {
    [controller(), plant()]
}

/// A variable of the model description, reduced to what the tests need.
#[derive(Debug, Clone)]
pub struct VarInfo {
    pub name: String,
    pub vr: Vr,
    pub causality: Causality,
    pub variability: model_description::Variability,
    /// "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub type_name: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub start: Option<f64>,
    /// Does the model description give a start value (also for a String)?
    pub has_start: bool,
}

impl Fmu {
    pub fn guid(&self) -> &str {
        &self.md.guid
    }

    /// Does the model description offer Model Exchange too?
    pub fn has_model_exchange(&self) -> bool {
        self.md.model_exchange.is_some()
    }

    pub fn vars(&self) -> Vec<VarInfo> {
        self.md
            .model_variables
            .variables
            .iter()
            .map(|v| {
                let (min, max, start) = match &v.kind {
                    VariableKind::Real(a) => (a.min, a.max, a.start),
                    VariableKind::Integer(a) => (
                        a.min.map(f64::from),
                        a.max.map(f64::from),
                        a.start.map(f64::from),
                    ),
                    VariableKind::Enumeration(a) => (
                        a.min.map(f64::from),
                        a.max.map(f64::from),
                        a.start.map(f64::from),
                    ),
                    VariableKind::Boolean(a) => (None, None, a.start.map(|b| b as i32 as f64)),
                    VariableKind::String(_) => (None, None, None),
                };
                VarInfo {
                    name: v.name.clone(),
                    vr: v.value_reference,
                    causality: v.causality,
                    variability: v.variability,
                    type_name: v.kind.type_name(),
                    min,
                    max,
                    start,
                    has_start: start.is_some()
                        || matches!(&v.kind, VariableKind::String(a) if a.start.is_some()),
                }
            })
            .collect()
    }

    /// The value reference of the variable `name` (panics if the description has none).
    pub fn vr(&self, name: &str) -> Vr {
        self.md
            .variable(name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
            .value_reference
    }

    pub fn var(&self, name: &str) -> VarInfo {
        self.vars()
            .into_iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
    }

    fn select(&self, f: impl Fn(&VarInfo) -> bool) -> Vec<VarInfo> {
        self.vars().into_iter().filter(f).collect()
    }

    pub fn real_outputs(&self) -> Vec<VarInfo> {
        self.select(|v| v.causality == Causality::Output && v.type_name == "Real")
    }

    pub fn real_inputs(&self) -> Vec<VarInfo> {
        self.select(|v| v.causality == Causality::Input && v.type_name == "Real")
    }

    /// Real parameters with variability fixed (not settable after initialization).
    pub fn fixed_real_parameters(&self) -> Vec<VarInfo> {
        self.select(|v| {
            v.causality == Causality::Parameter
                && v.type_name == "Real"
                && v.variability == model_description::Variability::Fixed
        })
    }

    /// The value references of all Real outputs.
    pub fn output_vrs(&self) -> Vec<Vr> {
        self.real_outputs().iter().map(|v| v.vr).collect()
    }

    /// A value reference no variable has.
    pub fn unknown_vr(&self) -> Vr {
        self.md
            .model_variables
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0)
            + 1000
    }

    /// The default communication step of the model description.
    pub fn step_size(&self) -> f64 {
        self.md
            .default_experiment
            .as_ref()
            .and_then(|d| d.step_size)
            .unwrap_or(1e-3)
    }

    /// The other FMU of the pair.
    pub fn other(&self) -> &'static Fmu {
        if self.id == CONTROLLER {
            plant()
        } else {
            controller()
        }
    }

    /// A parameter whose change visibly changes the trajectory, and a changed value.
    pub fn sensitive_parameter(&self) -> (&'static str, f64) {
        if self.id == CONTROLLER {
            ("kp", 20.0)
        } else {
            ("m_k", 1500.0)
        }
    }

    /// The inputs of a deterministic test drive at time `t` (vr, value), different for `seed`.
    pub fn drive(&self, t: f64, seed: u32) -> Vec<(Vr, f64)> {
        let s = seed as f64;
        if self.id == CONTROLLER {
            // A measured position that lags the internal reference: nonzero error and adaptation.
            vec![(self.vr("x"), 0.52 - 0.05 * (0.7 * t + 0.1 * s).sin().abs())]
        } else {
            vec![(
                self.vr("u"),
                0.4 * (2.0 * std::f64::consts::PI * (0.5 + 0.01 * s) * t).sin(),
            )]
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Logging

/// One call of the logger.
#[derive(Debug, Clone)]
pub struct LogEntry {
    /// `None` if the FMU passed NULL.
    pub instance_name: Option<String>,
    pub status: c_int,
    pub category: Option<String>,
    /// The message as received: an escaped printf format (`%%`, `##`).
    pub message: Option<String>,
}

impl LogEntry {
    pub fn text(&self) -> &str {
        self.message.as_deref().unwrap_or("")
    }
}

/// What `componentEnvironment` points to: the log of one instance.
pub type LogSink = Mutex<Vec<LogEntry>>;

pub fn opt_str(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the FMU passes NUL-terminated strings valid for the call.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The logger. FMI declares it variadic; the FMU never passes variadic arguments (all messages
/// are pre-formatted and escaped), so the five fixed arguments are all there is (x86_64 SysV:
/// a variadic call passes the fixed arguments like a plain call).
unsafe extern "C" fn logger(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let entry = LogEntry {
        instance_name: opt_str(instance_name),
        status,
        category: opt_str(category),
        message: opt_str(message),
    };
    push_log(env, entry, "log without componentEnvironment");
}

/// Append `entry` to the [`LogSink`] that the instance environment `env` points to (both
/// editions' loggers); without one, print it after `missing_env`.
pub unsafe fn push_log(env: *mut c_void, entry: LogEntry, missing_env: &str) {
    if env.is_null() {
        eprintln!("{missing_env}: {entry:?}");
        return;
    }
    let sink = &*(env as *const LogSink);
    sink.lock().unwrap_or_else(|e| e.into_inner()).push(entry);
}

/// The logger as the pointer stored in [`CallbackFunctions::logger`].
pub fn logger_ptr() -> *const c_void {
    logger as *const c_void
}

// ---------------------------------------------------------------------------------------------
// Instances

/// One instance and its log. Freed on drop (unless already freed).
pub struct Inst {
    pub fmu: &'static Fmu,
    pub c: Component,
    pub log: Box<LogSink>,
    callbacks: Box<CallbackFunctions>,
    pub name: String,
}

// The instance is used by one thread at a time (moved, never shared).
unsafe impl Send for Inst {}

/// Arguments of fmi2Instantiate, for the tests that vary them.
pub struct InstantiateArgs<'a> {
    pub name: Option<&'a str>,
    pub fmu_type: c_int,
    pub guid: Option<&'a str>,
    pub with_callbacks: bool,
    pub with_logger: bool,
    pub logging_on: bool,
}

impl<'a> InstantiateArgs<'a> {
    pub fn new(fmu: &'a Fmu, name: &'a str) -> Self {
        InstantiateArgs {
            name: Some(name),
            fmu_type: CO_SIMULATION,
            guid: Some(fmu.guid()),
            with_callbacks: true,
            with_logger: true,
            logging_on: false,
        }
    }
}

impl Inst {
    /// Call fmi2Instantiate; on NULL return the messages that were logged.
    pub fn try_new(fmu: &'static Fmu, a: &InstantiateArgs) -> Result<Inst, Vec<LogEntry>> {
        let log: Box<LogSink> = Box::new(Mutex::new(Vec::new()));
        let callbacks = Box::new(CallbackFunctions {
            logger: if a.with_logger {
                logger_ptr()
            } else {
                std::ptr::null()
            },
            allocate_memory: std::ptr::null(),
            free_memory: std::ptr::null(),
            step_finished: std::ptr::null(),
            component_environment: &*log as *const LogSink as *mut c_void,
        });
        let name = a.name.map(|s| CString::new(s).unwrap());
        let guid = a.guid.map(|s| CString::new(s).unwrap());
        let resources = CString::new("file:///nonexistent/resources").unwrap();
        let c = unsafe {
            (fmu.api.instantiate)(
                name.as_ref().map_or(std::ptr::null(), |s| s.as_ptr()),
                a.fmu_type,
                guid.as_ref().map_or(std::ptr::null(), |s| s.as_ptr()),
                resources.as_ptr(),
                if a.with_callbacks {
                    &*callbacks
                } else {
                    std::ptr::null()
                },
                0,
                a.logging_on as c_int,
            )
        };
        if c.is_null() {
            return Err(std::mem::take(&mut *log.lock().unwrap()));
        }
        Ok(Inst {
            fmu,
            c,
            log,
            callbacks,
            name: a.name.unwrap_or("").to_string(),
        })
    }

    /// A new instance named `name` (panics, with the log, if fmi2Instantiate fails).
    pub fn new(fmu: &'static Fmu, name: &str) -> Inst {
        Inst::try_new(fmu, &InstantiateArgs::new(fmu, name))
            .unwrap_or_else(|log| panic!("{}: fmi2Instantiate returned NULL: {log:?}", fmu.id))
    }

    /// A new instance, initialized at t = 0 with the given parameter values.
    pub fn initialized(fmu: &'static Fmu, name: &str, params: &[(&str, f64)]) -> Inst {
        let i = Inst::new(fmu, name);
        i.init(params);
        i
    }

    /// fmi2SetupExperiment(0, no stop), set parameters, enter and exit initialization mode.
    pub fn init(&self, params: &[(&str, f64)]) {
        self.ok(self.setup(0.0, None), "fmi2SetupExperiment");
        for &(name, v) in params {
            let vr = self.fmu.vr(name);
            let s = self.set_real(&[vr], &[v]);
            self.ok(s, "fmi2SetReal");
        }
        let s = unsafe { (self.fmu.api.enter_initialization_mode)(self.c) };
        self.ok(s, "fmi2EnterInitializationMode");
        let s = unsafe { (self.fmu.api.exit_initialization_mode)(self.c) };
        self.ok(s, "fmi2ExitInitializationMode");
    }

    /// Assert `status == fmi2OK`, showing the log otherwise.
    #[track_caller]
    pub fn ok(&self, status: c_int, what: &str) {
        assert_eq!(
            status,
            OK,
            "{}: {what} answered {}; log: {:?}",
            self.fmu.id,
            status_name(status),
            self.messages()
        );
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> c_int {
        unsafe {
            (self.fmu.api.setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_init(&self) -> c_int {
        unsafe { (self.fmu.api.enter_initialization_mode)(self.c) }
    }
    pub fn exit_init(&self) -> c_int {
        unsafe { (self.fmu.api.exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&self) -> c_int {
        unsafe { (self.fmu.api.terminate)(self.c) }
    }
    pub fn reset(&self) -> c_int {
        unsafe { (self.fmu.api.reset)(self.c) }
    }

    pub fn set_real(&self, vrs: &[Vr], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.fmu.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[Vr]) -> (c_int, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { (self.fmu.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }

    /// The value of one Real variable (asserts fmi2OK).
    #[track_caller]
    pub fn real(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[self.fmu.vr(name)]);
        self.ok(s, &format!("fmi2GetReal({name})"));
        v[0]
    }

    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        unsafe { (self.fmu.api.do_step)(self.c, t, h, 1) }
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> (c_int, FmuState) {
        let mut s: FmuState = std::ptr::null_mut();
        let st = unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut s) };
        (st, s)
    }

    pub fn set_state(&self, s: FmuState) -> c_int {
        unsafe { (self.fmu.api.set_fmu_state)(self.c, s) }
    }

    pub fn free_state(&self, s: &mut FmuState) -> c_int {
        unsafe { (self.fmu.api.free_fmu_state)(self.c, s) }
    }

    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate.
    pub fn serialize(&self, s: FmuState) -> (c_int, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { (self.fmu.api.serialized_fmu_state_size)(self.c, s, &mut n) };
        if st != OK {
            return (st, Vec::new());
        }
        let mut buf = vec![0u8; n];
        let st = unsafe {
            (self.fmu.api.serialize_fmu_state)(self.c, s, buf.as_mut_ptr() as *mut c_char, n)
        };
        (st, buf)
    }

    /// fmi2DeSerializeFMUstate into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, FmuState) {
        let mut s: FmuState = std::ptr::null_mut();
        let st = unsafe {
            (self.fmu.api.de_serialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut s,
            )
        };
        (st, s)
    }

    /// All log entries so far (not cleared).
    pub fn messages(&self) -> Vec<LogEntry> {
        self.log.lock().unwrap().clone()
    }

    /// Take and clear the log.
    pub fn take_log(&self) -> Vec<LogEntry> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    /// Assert that `status` is `expected`, that a message with that status was logged that names
    /// `func` and contains every word of `words`; clears the log.
    #[track_caller]
    pub fn expect(&self, status: c_int, expected: c_int, func: &str, words: &[&str]) {
        let log = self.take_log();
        let edition = (status_name as fn(_) -> _, assert_logged as AssertLogged);
        expect_status(self.fmu.id, &log, (status, expected), func, words, edition);
    }

    /// Step `n` times with the FMU's drive (seed), from communication step number `k0`
    /// (t = k * h, so that runs that start at different steps see identical inputs); the Real
    /// outputs after every step as bit patterns.
    pub fn run(&self, k0: usize, n: usize, seed: u32) -> Vec<Vec<u64>> {
        let h = self.fmu.step_size();
        let outs = self.fmu.output_vrs();
        let mut rows = Vec::with_capacity(n);
        for k in k0..k0 + n {
            let t = k as f64 * h;
            self.step_driven(t, h, seed);
            let (s, v) = self.get_real(&outs);
            self.ok(s, "fmi2GetReal(outputs)");
            rows.push(v.iter().map(|x| x.to_bits()).collect());
        }
        rows
    }

    /// Set the drive inputs for time `t` and step by `h` (asserts fmi2OK).
    pub fn step_driven(&self, t: f64, h: f64, seed: u32) {
        let (vrs, vals): (Vec<Vr>, Vec<f64>) = self.fmu.drive(t, seed).into_iter().unzip();
        let s = self.set_real(&vrs, &vals);
        self.ok(s, "fmi2SetReal(inputs)");
        let s = self.do_step(t, h);
        self.ok(s, &format!("fmi2DoStep({t}, {h})"));
    }

    /// Free now (also what drop does).
    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.c.is_null() {
            unsafe { (self.fmu.api.free_instance)(self.c) };
            self.c = std::ptr::null_mut();
        }
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        self.free_now();
    }
}

/// The assertion that a log names a function with words (one per edition).
pub type AssertLogged = fn(&[LogEntry], c_int, &str, &[&str], &str);

/// Assert that `status` (of `who`) is `expected` and, for a non-OK status, that `log` has a
/// message with that status naming `func` and containing `words`; status names and the log
/// assertion are the `edition`'s.
#[track_caller]
pub fn expect_status(
    who: &str,
    log: &[LogEntry],
    (status, expected): (c_int, c_int),
    func: &str,
    words: &[&str],
    (status_name, assert_logged): (fn(c_int) -> &'static str, AssertLogged),
) {
    assert_eq!(
        status,
        expected,
        "{who}: {func} answered {} instead of {}; log: {log:?}",
        status_name(status),
        status_name(expected)
    );
    if expected != OK {
        assert_logged(log, expected, func, words, who);
    }
}

/// Assert that `log` has an entry with `status` whose message names `func` and contains all
/// `words` (case-sensitive, in the unescaped text).
#[track_caller]
pub fn assert_logged(log: &[LogEntry], status: c_int, func: &str, words: &[&str], who: &str) {
    let found = log.iter().any(|e| {
        let t = unescape(e.text());
        e.status == status && t.contains(func) && words.iter().all(|w| t.contains(w))
    });
    assert!(
        found,
        "{who}: no {} message naming {func} and containing {words:?}; log: {log:?}",
        status_name(status)
    );
}

/// Undo the logger escapes (`%%` -> `%`, `##` -> `#`).
pub fn unescape(s: &str) -> String {
    s.replace("%%", "%").replace("##", "#")
}

/// Do two runs agree bit for bit? Reports the first difference.
#[track_caller]
pub fn assert_bitwise_equal(a: &[Vec<u64>], b: &[Vec<u64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        if ra != rb {
            let j = ra.iter().zip(rb).position(|(x, y)| x != y).unwrap_or(0);
            panic!(
                "{what}: step {k}, output {j}: {} vs {}",
                f64::from_bits(ra[j]),
                f64::from_bits(rb[j])
            );
        }
    }
}

/// Bytes the C allocator (glibc malloc, which the FMUs' Rust code uses too) has handed out and
/// not got back, over all arenas. Unlike VmRSS this sees a leak even when it lands in pages that
/// earlier, freed allocations had already made resident.
pub fn heap_in_use() -> u64 {
    // SAFETY: mallinfo2 has no preconditions (glibc >= 2.33).
    let m = unsafe { libc::mallinfo2() };
    (m.uordblks + m.hblkhd) as u64
}

/// Resident set size of this process in KiB (from /proc/self/status), after returning the
/// allocator's free pages to the system.
pub fn vm_rss_kib() -> u64 {
    // SAFETY: glibc's malloc_trim has no preconditions.
    unsafe { libc::malloc_trim(0) };
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("VmRSS in /proc/self/status")
}
