//! The FMI 3.0 harness: loads the binary of an FMU, resolves every `fmi3*` symbol of the FMI 3.0
//! standard headers (fmi3FunctionTypes.h) through `dlopen`/`dlsym`, and wraps an instance with a
//! per-instance log collector (`fmi3LogMessageCallback`, `instanceEnvironment` = the log).
//!
//! Value references are those of the 2.0 model description (shared decision 3 of the FMI 3.0
//! work: every variable keeps its 2.0 VR), plus the independent variable `time` at
//! VR = number of variables.

use super::{expect_status, opt_str, push_log, AssertLogged, Fmu, LogEntry, LogSink, Vr};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

pub type Instance = *mut c_void;
pub type FmuState = *mut c_void;
pub type Status = c_int;

pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

/// Name of an `fmi3Status`, for assertion messages.
pub fn status_name(s: Status) -> &'static str {
    match s {
        OK => "fmi3OK",
        WARNING => "fmi3Warning",
        DISCARD => "fmi3Discard",
        ERROR => "fmi3Error",
        FATAL => "fmi3Fatal",
        _ => "(not an fmi3Status)",
    }
}

type V = *const Vr;
type FnI = unsafe extern "C" fn(Instance) -> Status;
type Get<T> = unsafe extern "C" fn(Instance, V, usize, *mut T, usize) -> Status;
type Set<T> = unsafe extern "C" fn(Instance, V, usize, *const T, usize) -> Status;
pub type Deriv = unsafe extern "C" fn(
    Instance,
    V,
    usize,
    V,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> Status;
pub type Vec64 = unsafe extern "C" fn(Instance, *mut f64, usize) -> Status;

/// Every function of fmi3Functions.h (FMI 3.0), resolved from one shared object. fmi3Boolean
/// (C `bool`, one byte) is `bool` for by-value arguments and `u8` behind pointers, so that a
/// test can see every byte the FMU writes.
pub struct Api3 {
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(Instance, bool, usize, *const *const c_char) -> Status,
    pub instantiate_model_exchange: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        *mut c_void,
        *const c_void,
    ) -> Instance,
    pub instantiate_co_simulation: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        V,
        usize,
        *mut c_void,
        *const c_void,
        *const c_void,
    ) -> Instance,
    pub instantiate_scheduled_execution: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        *mut c_void,
        *const c_void,
        *const c_void,
        *const c_void,
        *const c_void,
    ) -> Instance,
    pub free_instance: unsafe extern "C" fn(Instance),
    pub enter_initialization_mode:
        unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status,
    pub exit_initialization_mode: FnI,
    pub enter_event_mode: FnI,
    pub terminate: FnI,
    pub reset: FnI,
    pub get_float32: Get<f32>,
    pub get_float64: Get<f64>,
    pub get_int8: Get<i8>,
    pub get_uint8: Get<u8>,
    pub get_int16: Get<i16>,
    pub get_uint16: Get<u16>,
    pub get_int32: Get<i32>,
    pub get_uint32: Get<u32>,
    pub get_int64: Get<i64>,
    pub get_uint64: Get<u64>,
    pub get_boolean: Get<u8>,
    pub get_string: Get<*const c_char>,
    pub get_binary:
        unsafe extern "C" fn(Instance, V, usize, *mut usize, *mut *const u8, usize) -> Status,
    pub get_clock: unsafe extern "C" fn(Instance, V, usize, *mut u8) -> Status,
    pub set_float32: Set<f32>,
    pub set_float64: Set<f64>,
    pub set_int8: Set<i8>,
    pub set_uint8: Set<u8>,
    pub set_int16: Set<i16>,
    pub set_uint16: Set<u16>,
    pub set_int32: Set<i32>,
    pub set_uint32: Set<u32>,
    pub set_int64: Set<i64>,
    pub set_uint64: Set<u64>,
    pub set_boolean: Set<u8>,
    pub set_string: Set<*const c_char>,
    pub set_binary:
        unsafe extern "C" fn(Instance, V, usize, *const usize, *const *const u8, usize) -> Status,
    pub set_clock: unsafe extern "C" fn(Instance, V, usize, *const u8) -> Status,
    pub get_number_of_variable_dependencies:
        unsafe extern "C" fn(Instance, Vr, *mut usize) -> Status,
    pub get_variable_dependencies: unsafe extern "C" fn(
        Instance,
        Vr,
        *mut usize,
        *mut Vr,
        *mut usize,
        *mut c_int,
        usize,
    ) -> Status,
    pub get_fmu_state: unsafe extern "C" fn(Instance, *mut FmuState) -> Status,
    pub set_fmu_state: unsafe extern "C" fn(Instance, FmuState) -> Status,
    pub free_fmu_state: unsafe extern "C" fn(Instance, *mut FmuState) -> Status,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Instance, FmuState, *mut usize) -> Status,
    pub serialize_fmu_state: unsafe extern "C" fn(Instance, FmuState, *mut u8, usize) -> Status,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(Instance, *const u8, usize, *mut FmuState) -> Status,
    pub get_directional_derivative: Deriv,
    pub get_adjoint_derivative: Deriv,
    pub enter_configuration_mode: FnI,
    pub exit_configuration_mode: FnI,
    pub get_interval_decimal:
        unsafe extern "C" fn(Instance, V, usize, *mut f64, *mut c_int) -> Status,
    pub get_interval_fraction:
        unsafe extern "C" fn(Instance, V, usize, *mut u64, *mut u64, *mut c_int) -> Status,
    pub get_shift_decimal: unsafe extern "C" fn(Instance, V, usize, *mut f64) -> Status,
    pub get_shift_fraction: unsafe extern "C" fn(Instance, V, usize, *mut u64, *mut u64) -> Status,
    pub set_interval_decimal: unsafe extern "C" fn(Instance, V, usize, *const f64) -> Status,
    pub set_interval_fraction:
        unsafe extern "C" fn(Instance, V, usize, *const u64, *const u64) -> Status,
    pub set_shift_decimal: unsafe extern "C" fn(Instance, V, usize, *const f64) -> Status,
    pub set_shift_fraction:
        unsafe extern "C" fn(Instance, V, usize, *const u64, *const u64) -> Status,
    pub evaluate_discrete_states: FnI,
    pub update_discrete_states: unsafe extern "C" fn(
        Instance,
        *mut u8,
        *mut u8,
        *mut u8,
        *mut u8,
        *mut u8,
        *mut f64,
    ) -> Status,
    pub enter_continuous_time_mode: FnI,
    pub completed_integrator_step: unsafe extern "C" fn(Instance, bool, *mut u8, *mut u8) -> Status,
    pub set_time: unsafe extern "C" fn(Instance, f64) -> Status,
    pub set_continuous_states: unsafe extern "C" fn(Instance, *const f64, usize) -> Status,
    pub get_continuous_state_derivatives: Vec64,
    pub get_event_indicators: Vec64,
    pub get_continuous_states: Vec64,
    pub get_nominals_of_continuous_states: Vec64,
    pub get_number_of_event_indicators: unsafe extern "C" fn(Instance, *mut usize) -> Status,
    pub get_number_of_continuous_states: unsafe extern "C" fn(Instance, *mut usize) -> Status,
    pub enter_step_mode: FnI,
    pub get_output_derivatives:
        unsafe extern "C" fn(Instance, V, usize, *const i32, *mut f64, usize) -> Status,
    pub do_step: unsafe extern "C" fn(
        Instance,
        f64,
        f64,
        bool,
        *mut u8,
        *mut u8,
        *mut u8,
        *mut f64,
    ) -> Status,
    pub activate_model_partition: unsafe extern "C" fn(Instance, Vr, f64) -> Status,
}

/// The names of all functions of fmi3Functions.h (FMI 3.0), in the header's order.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// Resolve `name`: `Err(name)` if the binary does not export it.
unsafe fn sym<T: Copy>(handle: *mut c_void, name: &str, missing: &mut Vec<String>) -> T {
    assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
    let c = CString::new(name).unwrap();
    let mut p = libc::dlsym(handle, c.as_ptr());
    if p.is_null() {
        missing.push(name.to_string());
        // A placeholder that is never called: load() fails before an Api3 is handed out.
        p = placeholder as *mut c_void;
    }
    std::mem::transmute_copy::<*mut c_void, T>(&p)
}

extern "C" fn placeholder() {}

impl Api3 {
    /// Resolve all 75 functions; fails naming every missing one.
    pub unsafe fn load(h: *mut c_void) -> Result<Api3, Vec<String>> {
        let mut m = Vec::new();
        let a = Api3 {
            get_version: sym(h, "fmi3GetVersion", &mut m),
            set_debug_logging: sym(h, "fmi3SetDebugLogging", &mut m),
            instantiate_model_exchange: sym(h, "fmi3InstantiateModelExchange", &mut m),
            instantiate_co_simulation: sym(h, "fmi3InstantiateCoSimulation", &mut m),
            instantiate_scheduled_execution: sym(h, "fmi3InstantiateScheduledExecution", &mut m),
            free_instance: sym(h, "fmi3FreeInstance", &mut m),
            enter_initialization_mode: sym(h, "fmi3EnterInitializationMode", &mut m),
            exit_initialization_mode: sym(h, "fmi3ExitInitializationMode", &mut m),
            enter_event_mode: sym(h, "fmi3EnterEventMode", &mut m),
            terminate: sym(h, "fmi3Terminate", &mut m),
            reset: sym(h, "fmi3Reset", &mut m),
            get_float32: sym(h, "fmi3GetFloat32", &mut m),
            get_float64: sym(h, "fmi3GetFloat64", &mut m),
            get_int8: sym(h, "fmi3GetInt8", &mut m),
            get_uint8: sym(h, "fmi3GetUInt8", &mut m),
            get_int16: sym(h, "fmi3GetInt16", &mut m),
            get_uint16: sym(h, "fmi3GetUInt16", &mut m),
            get_int32: sym(h, "fmi3GetInt32", &mut m),
            get_uint32: sym(h, "fmi3GetUInt32", &mut m),
            get_int64: sym(h, "fmi3GetInt64", &mut m),
            get_uint64: sym(h, "fmi3GetUInt64", &mut m),
            get_boolean: sym(h, "fmi3GetBoolean", &mut m),
            get_string: sym(h, "fmi3GetString", &mut m),
            get_binary: sym(h, "fmi3GetBinary", &mut m),
            get_clock: sym(h, "fmi3GetClock", &mut m),
            set_float32: sym(h, "fmi3SetFloat32", &mut m),
            set_float64: sym(h, "fmi3SetFloat64", &mut m),
            set_int8: sym(h, "fmi3SetInt8", &mut m),
            set_uint8: sym(h, "fmi3SetUInt8", &mut m),
            set_int16: sym(h, "fmi3SetInt16", &mut m),
            set_uint16: sym(h, "fmi3SetUInt16", &mut m),
            set_int32: sym(h, "fmi3SetInt32", &mut m),
            set_uint32: sym(h, "fmi3SetUInt32", &mut m),
            set_int64: sym(h, "fmi3SetInt64", &mut m),
            set_uint64: sym(h, "fmi3SetUInt64", &mut m),
            set_boolean: sym(h, "fmi3SetBoolean", &mut m),
            set_string: sym(h, "fmi3SetString", &mut m),
            set_binary: sym(h, "fmi3SetBinary", &mut m),
            set_clock: sym(h, "fmi3SetClock", &mut m),
            get_number_of_variable_dependencies: sym(
                h,
                "fmi3GetNumberOfVariableDependencies",
                &mut m,
            ),
            get_variable_dependencies: sym(h, "fmi3GetVariableDependencies", &mut m),
            get_fmu_state: sym(h, "fmi3GetFMUState", &mut m),
            set_fmu_state: sym(h, "fmi3SetFMUState", &mut m),
            free_fmu_state: sym(h, "fmi3FreeFMUState", &mut m),
            serialized_fmu_state_size: sym(h, "fmi3SerializedFMUStateSize", &mut m),
            serialize_fmu_state: sym(h, "fmi3SerializeFMUState", &mut m),
            deserialize_fmu_state: sym(h, "fmi3DeserializeFMUState", &mut m),
            get_directional_derivative: sym(h, "fmi3GetDirectionalDerivative", &mut m),
            get_adjoint_derivative: sym(h, "fmi3GetAdjointDerivative", &mut m),
            enter_configuration_mode: sym(h, "fmi3EnterConfigurationMode", &mut m),
            exit_configuration_mode: sym(h, "fmi3ExitConfigurationMode", &mut m),
            get_interval_decimal: sym(h, "fmi3GetIntervalDecimal", &mut m),
            get_interval_fraction: sym(h, "fmi3GetIntervalFraction", &mut m),
            get_shift_decimal: sym(h, "fmi3GetShiftDecimal", &mut m),
            get_shift_fraction: sym(h, "fmi3GetShiftFraction", &mut m),
            set_interval_decimal: sym(h, "fmi3SetIntervalDecimal", &mut m),
            set_interval_fraction: sym(h, "fmi3SetIntervalFraction", &mut m),
            set_shift_decimal: sym(h, "fmi3SetShiftDecimal", &mut m),
            set_shift_fraction: sym(h, "fmi3SetShiftFraction", &mut m),
            evaluate_discrete_states: sym(h, "fmi3EvaluateDiscreteStates", &mut m),
            update_discrete_states: sym(h, "fmi3UpdateDiscreteStates", &mut m),
            enter_continuous_time_mode: sym(h, "fmi3EnterContinuousTimeMode", &mut m),
            completed_integrator_step: sym(h, "fmi3CompletedIntegratorStep", &mut m),
            set_time: sym(h, "fmi3SetTime", &mut m),
            set_continuous_states: sym(h, "fmi3SetContinuousStates", &mut m),
            get_continuous_state_derivatives: sym(h, "fmi3GetContinuousStateDerivatives", &mut m),
            get_event_indicators: sym(h, "fmi3GetEventIndicators", &mut m),
            get_continuous_states: sym(h, "fmi3GetContinuousStates", &mut m),
            get_nominals_of_continuous_states: sym(h, "fmi3GetNominalsOfContinuousStates", &mut m),
            get_number_of_event_indicators: sym(h, "fmi3GetNumberOfEventIndicators", &mut m),
            get_number_of_continuous_states: sym(h, "fmi3GetNumberOfContinuousStates", &mut m),
            enter_step_mode: sym(h, "fmi3EnterStepMode", &mut m),
            get_output_derivatives: sym(h, "fmi3GetOutputDerivatives", &mut m),
            do_step: sym(h, "fmi3DoStep", &mut m),
            activate_model_partition: sym(h, "fmi3ActivateModelPartition", &mut m),
        };
        if m.is_empty() {
            Ok(a)
        } else {
            Err(m)
        }
    }
}

/// Under valgrind (scripts/valgrind.sh sets FMI_UNDER_VALGRIND) the long runs are shortened.
pub fn under_valgrind() -> bool {
    std::env::var_os("FMI_UNDER_VALGRIND").is_some()
}

/// `n`, or `n / 10` under valgrind.
pub fn long(n: usize) -> usize {
    if under_valgrind() {
        (n / 10).max(1)
    } else {
        n
    }
}

// ---------------------------------------------------------------------------------------------
// Loading

/// One FMU as an FMI 3.0 importer sees it: the 2.0 model description (for the VRs), the fmi3
/// API, and the fmi2 API of the SAME loaded library (for the cross-API tests).
pub struct Fmu3 {
    /// The 2.0 FMU of the same model (model description, VRs, drive, helpers).
    pub fmu2: &'static Fmu,
    pub id: &'static str,
    pub api: Api3,
    /// The fmi2* functions of the same loaded library as `api`.
    pub api2: super::Api,
    /// Where the loaded binary came from (for messages).
    pub binary: String,
    /// The instantiation token (= the 2.0 GUID, shared decision 2).
    pub token: String,
}

unsafe impl Sync for Fmu3 {}
unsafe impl Send for Fmu3 {}

/// ===========================================================================================
/// THE ONE PLACE THAT CHOOSES THE FMI 3.0 BINARY.
///
/// The x86_64-linux binary of the packaged FMI 3.0 FMU `target/fmu/fmi3/<id>.fmu` (written by
/// scripts/build_fmus.sh since the fmi3-xml packaging). With `FMI3_FROM_FMU2=1` the linux64
/// binary of the 2.0 FMU `target/fmu/<id>.fmu` instead: the same library, which exports the
/// fmi3* functions too (shared decision 1) -- what the suite used before the 3.0 packaging
/// existed. Returns (the .fmu, the binary's path inside the archive).
/// ===========================================================================================
pub fn fmi3_binary_source(id: &str) -> (PathBuf, String) {
    if std::env::var_os("FMI3_FROM_FMU2").is_some() {
        return (
            super::fmu_dir().join(format!("{id}.fmu")),
            format!("binaries/linux64/{id}.so"),
        );
    }
    (
        super::fmu_dir().join("fmi3").join(format!("{id}.fmu")),
        format!("binaries/x86_64-linux/{id}.so"),
    )
}

fn extract_binary(id: &str) -> PathBuf {
    let (fmu, inner) = fmi3_binary_source(id);
    assert!(
        fmu.is_file(),
        "{} does not exist: run `bash scripts/build_fmus.sh` first",
        fmu.display()
    );
    let f = std::fs::File::open(&fmu).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut entry = z
        .by_name(&inner)
        .unwrap_or_else(|e| panic!("{} has no {inner}: {e}", fmu.display()));
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut entry, &mut bytes).unwrap();
    let dir = super::repo_root()
        .join("target")
        .join("fmi-tests")
        .join(format!("{}-fmi3-{id}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let so = dir.join(format!("{id}.so"));
    std::fs::write(&so, bytes).unwrap();
    so
}

fn load(fmu2: &'static Fmu) -> Fmu3 {
    let id = fmu2.id;
    let so = extract_binary(id);
    let cso = CString::new(so.to_str().unwrap()).unwrap();
    // SAFETY: loading a shared object we built; RTLD_LOCAL keeps the models' symbols apart.
    let h = unsafe { libc::dlopen(cso.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    if h.is_null() {
        let e = unsafe { CStr::from_ptr(libc::dlerror()) }
            .to_string_lossy()
            .into_owned();
        panic!("dlopen {}: {e}", so.display());
    }
    let api = unsafe { Api3::load(h) }.unwrap_or_else(|missing| {
        panic!(
            "{}: the binary {} does not export {} of the {} FMI 3.0 functions: {missing:?}",
            id,
            so.display(),
            missing.len(),
            FMI3_FUNCTIONS.len()
        )
    });
    let api2 = unsafe { super::Api::load(h) };
    Fmu3 {
        fmu2,
        id,
        api,
        api2,
        binary: so.display().to_string(),
        token: fmu2.guid().to_string(),
    }
}

/// The controller for FMI 3.0, loaded once per test process.
pub fn controller3() -> &'static Fmu3 {
    static F: OnceLock<Fmu3> = OnceLock::new();
    F.get_or_init(|| load(super::controller()))
}

/// The plant for FMI 3.0, loaded once per test process.
pub fn plant3() -> &'static Fmu3 {
    static F: OnceLock<Fmu3> = OnceLock::new();
    F.get_or_init(|| load(super::plant()))
}

impl Fmu3 {
    pub fn vr(&self, name: &str) -> Vr {
        self.fmu2.vr(name)
    }
    /// The VR of the independent variable `time` (shared decision 3): the number of declared
    /// variables.
    pub fn time_vr(&self) -> Vr {
        self.fmu2.vars().len() as Vr
    }
    /// The variables of the 3.0 edition other than time: the 2.0 ones.
    pub fn vars(&self) -> Vec<super::VarInfo> {
        self.fmu2.vars()
    }
    pub fn is_controller(&self) -> bool {
        self.id == super::CONTROLLER
    }
    pub fn other(&self) -> &'static Fmu3 {
        if self.is_controller() {
            plant3()
        } else {
            controller3()
        }
    }
    pub fn has_model_exchange(&self) -> bool {
        self.fmu2.has_model_exchange()
    }
    /// Number of continuous states (0 without Model Exchange).
    pub fn nx(&self) -> usize {
        self.fmu2
            .md
            .model_structure
            .derivatives
            .as_ref()
            .map_or(0, |d| d.unknowns.len())
    }
    pub fn provides_directional_derivatives(&self) -> bool {
        self.fmu2.md.co_simulation.provides_directional_derivative
    }
    pub fn step_size(&self) -> f64 {
        self.fmu2.step_size()
    }
    pub fn output_vrs(&self) -> Vec<Vr> {
        self.fmu2.output_vrs()
    }
}

// ---------------------------------------------------------------------------------------------
// Logging

/// `fmi3LogMessageCallback`: (instanceEnvironment, status, category, message); no formatting.
unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    let entry = LogEntry {
        instance_name: None,
        status,
        category: opt_str(category),
        message: opt_str(message),
    };
    push_log(env, entry, "fmi3 log without instanceEnvironment");
}

pub fn log_message_ptr() -> *const c_void {
    log_message as *const c_void
}

/// Normalize a state name for matching: "Step Mode", "StepMode" and "stepMode" are the same.
pub fn norm(s: &str) -> String {
    s.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(|c| c.to_lowercase())
        .collect()
}

/// Assert that `log` has an entry with `status` naming `func` and containing every word
/// (words compared after [`norm`], so that state names may be written with or without spaces).
#[track_caller]
pub fn assert_logged3(log: &[LogEntry], status: Status, func: &str, words: &[&str], who: &str) {
    let found = log.iter().any(|e| {
        let t = e.text();
        let n = norm(t);
        e.status == status && t.contains(func) && words.iter().all(|w| n.contains(&norm(w)))
    });
    assert!(
        found,
        "{who}: no {} message naming {func} and containing {words:?}; log: {log:?}",
        status_name(status)
    );
}

// ---------------------------------------------------------------------------------------------
// Instances

/// Arguments of the instantiation functions.
pub struct Args3<'a> {
    pub name: Option<&'a str>,
    pub token: Option<&'a str>,
    pub logging_on: bool,
    pub with_logger: bool,
    pub event_mode_used: bool,
    pub early_return_allowed: bool,
    pub required_intermediate: &'a [Vr],
    pub intermediate_update: *const c_void,
}

impl<'a> Args3<'a> {
    pub fn new(fmu: &'a Fmu3, name: &'a str) -> Self {
        Args3 {
            name: Some(name),
            token: Some(&fmu.token),
            logging_on: false,
            with_logger: true,
            event_mode_used: false,
            early_return_allowed: false,
            required_intermediate: &[],
            intermediate_update: std::ptr::null(),
        }
    }
}

/// Co-simulation or Model Exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Cs,
    Me,
}

/// One instance and its log; freed on drop.
pub struct Inst3 {
    pub fmu: &'static Fmu3,
    pub c: Instance,
    pub log: Box<LogSink>,
    pub kind: Kind,
}

unsafe impl Send for Inst3 {}

impl Inst3 {
    pub fn try_new(fmu: &'static Fmu3, kind: Kind, a: &Args3) -> Result<Inst3, Vec<LogEntry>> {
        let log: Box<LogSink> = Box::new(Mutex::new(Vec::new()));
        let env = &*log as *const LogSink as *mut c_void;
        let name = a.name.map(|s| CString::new(s).unwrap());
        let token = a.token.map(|s| CString::new(s).unwrap());
        let p = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
        let logger = if a.with_logger {
            log_message_ptr()
        } else {
            std::ptr::null()
        };
        let c = unsafe {
            match kind {
                Kind::Cs => (fmu.api.instantiate_co_simulation)(
                    p(&name),
                    p(&token),
                    std::ptr::null(),
                    false,
                    a.logging_on,
                    a.event_mode_used,
                    a.early_return_allowed,
                    if a.required_intermediate.is_empty() {
                        std::ptr::null()
                    } else {
                        a.required_intermediate.as_ptr()
                    },
                    a.required_intermediate.len(),
                    env,
                    logger,
                    a.intermediate_update,
                ),
                Kind::Me => (fmu.api.instantiate_model_exchange)(
                    p(&name),
                    p(&token),
                    std::ptr::null(),
                    false,
                    a.logging_on,
                    env,
                    logger,
                ),
            }
        };
        if c.is_null() {
            return Err(std::mem::take(&mut *log.lock().unwrap()));
        }
        Ok(Inst3 { fmu, c, log, kind })
    }

    /// A new co-simulation instance (panics with the log on NULL).
    pub fn cs(fmu: &'static Fmu3, name: &str) -> Inst3 {
        Inst3::try_new(fmu, Kind::Cs, &Args3::new(fmu, name)).unwrap_or_else(|log| {
            panic!(
                "{}: fmi3InstantiateCoSimulation returned NULL: {log:?}",
                fmu.id
            )
        })
    }

    /// A new Model Exchange instance (panics with the log on NULL).
    pub fn me(fmu: &'static Fmu3, name: &str) -> Inst3 {
        Inst3::try_new(fmu, Kind::Me, &Args3::new(fmu, name)).unwrap_or_else(|log| {
            panic!(
                "{}: fmi3InstantiateModelExchange returned NULL: {log:?}",
                fmu.id
            )
        })
    }

    /// A co-simulation instance in Step Mode at t = 0 with the given parameters.
    pub fn cs_initialized(fmu: &'static Fmu3, name: &str, params: &[(&str, f64)]) -> Inst3 {
        let i = Inst3::cs(fmu, name);
        i.init(params);
        i
    }

    /// A Model Exchange instance of `fmu`, initialized at t = 0 and taken from Event Mode to
    /// Continuous-Time Mode (fmi3UpdateDiscreteStates, fmi3EnterContinuousTimeMode; both must
    /// succeed).
    pub fn me_continuous_time(fmu: &'static Fmu3, name: &str) -> Inst3 {
        let i = Inst3::me(fmu, name);
        i.init(&[]);
        let mut b = [0u8; 5];
        let mut t = 0.0;
        let s = unsafe {
            let [x, y, z, w, v] = &mut b;
            (i.fmu.api.update_discrete_states)(i.c, x, y, z, w, v, &mut t)
        };
        i.ok(s, "fmi3UpdateDiscreteStates");
        i.ok(
            unsafe { (i.fmu.api.enter_continuous_time_mode)(i.c) },
            "fmi3EnterContinuousTimeMode",
        );
        i
    }

    /// Enter initialization mode (t = 0, no stop time), set the parameters, exit.
    pub fn init(&self, params: &[(&str, f64)]) {
        self.ok(self.enter_init(0.0, None), "fmi3EnterInitializationMode");
        for &(name, v) in params {
            let s = self.set_f64(&[self.fmu.vr(name)], &[v]);
            self.ok(s, &format!("fmi3SetFloat64({name})"));
        }
        self.ok(self.exit_init(), "fmi3ExitInitializationMode");
    }

    #[track_caller]
    pub fn ok(&self, status: Status, what: &str) {
        assert_eq!(
            status,
            OK,
            "{}: {what} answered {}; log: {:?}",
            self.fmu.id,
            status_name(status),
            self.messages()
        );
    }

    pub fn enter_init(&self, start: f64, stop: Option<f64>) -> Status {
        unsafe {
            (self.fmu.api.enter_initialization_mode)(
                self.c,
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn exit_init(&self) -> Status {
        unsafe { (self.fmu.api.exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&self) -> Status {
        unsafe { (self.fmu.api.terminate)(self.c) }
    }
    pub fn reset(&self) -> Status {
        unsafe { (self.fmu.api.reset)(self.c) }
    }

    pub fn set_f64(&self, vrs: &[Vr], v: &[f64]) -> Status {
        unsafe { (self.fmu.api.set_float64)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()) }
    }
    pub fn get_f64(&self, vrs: &[Vr]) -> (Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            (self.fmu.api.get_float64)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
        };
        (s, v)
    }
    #[track_caller]
    pub fn f64(&self, name: &str) -> f64 {
        let (s, v) = self.get_f64(&[self.fmu.vr(name)]);
        self.ok(s, &format!("fmi3GetFloat64({name})"));
        v[0]
    }
    /// The time as the FMU reports it through the `time` variable.
    #[track_caller]
    pub fn time(&self) -> f64 {
        let (s, v) = self.get_f64(&[self.fmu.time_vr()]);
        self.ok(s, "fmi3GetFloat64(time)");
        v[0]
    }

    /// fmi3DoStep; returns (status, eventHandlingNeeded, terminateSimulation, earlyReturn,
    /// lastSuccessfulTime) with the flags as raw bytes.
    pub fn do_step_full(&self, t: f64, h: f64) -> (Status, [u8; 3], f64) {
        let mut f = [7u8; 3];
        let mut last = f64::NAN;
        let s = unsafe {
            let [a, b, c] = &mut f;
            (self.fmu.api.do_step)(self.c, t, h, true, a, b, c, &mut last)
        };
        (s, f, last)
    }
    pub fn do_step(&self, t: f64, h: f64) -> Status {
        self.do_step_full(t, h).0
    }

    pub fn get_state(&self) -> (Status, FmuState) {
        let mut s: FmuState = std::ptr::null_mut();
        let st = unsafe { (self.fmu.api.get_fmu_state)(self.c, &mut s) };
        (st, s)
    }
    pub fn set_state(&self, s: FmuState) -> Status {
        unsafe { (self.fmu.api.set_fmu_state)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut FmuState) -> Status {
        unsafe { (self.fmu.api.free_fmu_state)(self.c, s) }
    }
    pub fn serialize(&self, s: FmuState) -> (Status, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { (self.fmu.api.serialized_fmu_state_size)(self.c, s, &mut n) };
        if st != OK {
            return (st, Vec::new());
        }
        let mut buf = vec![0u8; n];
        let st = unsafe { (self.fmu.api.serialize_fmu_state)(self.c, s, buf.as_mut_ptr(), n) };
        (st, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (Status, FmuState) {
        let mut s: FmuState = std::ptr::null_mut();
        let st = unsafe {
            (self.fmu.api.deserialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), &mut s)
        };
        (st, s)
    }

    /// Call a function that fills an array of the `nx` continuous states' length
    /// (fmi3GetContinuousStates and the like), which must succeed; the array.
    pub fn nx_values(&self, f: Vec64, what: &str) -> Vec<f64> {
        let nx = self.fmu.nx();
        let mut v = vec![f64::NAN; nx];
        self.ok(unsafe { f(self.c, v.as_mut_ptr(), nx) }, what);
        v
    }

    pub fn messages(&self) -> Vec<LogEntry> {
        self.log.lock().unwrap().clone()
    }
    pub fn take_log(&self) -> Vec<LogEntry> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    /// Assert the status; for a non-OK status a message with that status naming `func` and
    /// containing `words`; clears the log.
    #[track_caller]
    pub fn expect(&self, status: Status, expected: Status, func: &str, words: &[&str]) {
        let log = self.take_log();
        let edition = (status_name as fn(_) -> _, assert_logged3 as AssertLogged);
        expect_status(self.fmu.id, &log, (status, expected), func, words, edition);
    }

    /// Set the 2.0 harness's drive inputs for time `t` and step by `h` (asserts fmi3OK).
    pub fn step_driven(&self, t: f64, h: f64, seed: u32) {
        let (vrs, vals): (Vec<Vr>, Vec<f64>) = self.fmu.fmu2.drive(t, seed).into_iter().unzip();
        self.ok(self.set_f64(&vrs, &vals), "fmi3SetFloat64(inputs)");
        self.ok(self.do_step(t, h), &format!("fmi3DoStep({t}, {h})"));
    }

    /// Step `n` times with the drive from step `k0`; the Float64 outputs after each step, as bits.
    pub fn run(&self, k0: usize, n: usize, seed: u32) -> Vec<Vec<u64>> {
        let h = self.fmu.step_size();
        let outs = self.fmu.output_vrs();
        (k0..k0 + n)
            .map(|k| {
                self.step_driven(k as f64 * h, h, seed);
                let (s, v) = self.get_f64(&outs);
                self.ok(s, "fmi3GetFloat64(outputs)");
                v.iter().map(|x| x.to_bits()).collect()
            })
            .collect()
    }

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

impl Drop for Inst3 {
    fn drop(&mut self) {
        self.free_now();
    }
}
