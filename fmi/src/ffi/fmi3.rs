//! The FMI 3.0 entry points whose C signatures are FMI 3.0's own (the ones FMI 2.0 shares are
//! in [`super::shared`]). An FMI 3.0 instance is the same [`Instance`], created in the
//! [`FMI3`] edition (so it follows the FMI 3.0 state machine and names the FMI 3.0 functions in
//! its messages), behind the same component header, with a model id of its own
//! ([`component_id`]) so that an FMI 2.0 instance passed to an fmi3 function (or the reverse) is
//! refused like any foreign pointer. [`crate::export_fmu!`] expands the `extern "C"` entry
//! points (see `export3.rs`).
//!
//! Conventions of this FMU for what the standard leaves open:
//! * `fmi3Boolean` is C `bool` (1 byte); a value read from the importer is true when its byte
//!   is nonzero, values written are 0 or 1.
//! * No arrays: `nValues` must equal `nValueReferences`, else fmi3Error.
//! * Out-pointer arguments (fmi3DoStep, fmi3UpdateDiscreteStates, fmi3CompletedIntegratorStep,
//!   the fmi3GetNumberOf... functions) must not be NULL: fmi3Error before anything is changed.
//! * `logMessage` may be NULL: the instance then logs nothing.

#![allow(non_snake_case, clippy::too_many_arguments)]

use super::shared::{
    self, arg_slice, arg_slice_mut, c_text, new_component, read_strings, with, with_component,
    write_strings, Component, TokenNames,
};
use super::types::*;
use crate::instance::{Got, Instance, Kind, Sink, Status, Value};
use crate::model::Model;
use crate::sequence::{Func, Interface, FMI3};
use std::ffi::c_char;

/// The model id in the header of FMI 3.0 components of the model with id `id` (see
/// [`crate::snapshot::model_id`]): different from the FMI 2.0 one, so the two kinds of
/// instance are told apart.
pub const fn component_id(id: u64) -> u64 {
    id ^ 0x0000_0003_0000_0003_u64.rotate_left(29)
}

/// The importer's `fmi3LogMessageCallback` (NULL: no logging). FMI 3.0 messages are plain
/// strings (no printf formatting) and the callback has no instance-name argument.
struct CLogger3 {
    f: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
}

impl Sink for CLogger3 {
    fn emit(&mut self, _instance_name: &str, status: Status, category: &str, message: &str) {
        let Some(f) = self.f else {
            return;
        };
        let cat = c_text(category);
        let msg = c_text(message);
        // SAFETY: `f` is the importer's callback; both strings are NUL-terminated and live
        // across the call.
        unsafe { f(self.env, status as fmi3Status, cat.as_ptr(), msg.as_ptr()) }
    }
}

/// The fingerprint argument of the fmi3Instantiate... functions.
const TOKEN: TokenNames = TokenNames {
    argument: "instantiationToken",
    what: "instantiationToken",
    whose: "the token",
};

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// What the three fmi3Instantiate... functions have in common: the importer's logger, then
/// [`new_component`] (shared with fmi2Instantiate: name and token checks, a new FMI 3.0
/// instance of `interface` behind a component header, or NULL after a message). `interface`
/// is the interface type to instantiate, or why this call is refused (an argument the FMU
/// cannot honour, an interface it does not offer).
unsafe fn instantiate<M: Model, const ID: u64>(
    func: &str,
    guid_compiled: &'static str,
    interface: Result<Interface, String>,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    let log = CLogger3 {
        f: log_message,
        env,
    };
    new_component::<M, _>(
        func,
        &FMI3,
        ID,
        &TOKEN,
        log,
        guid_compiled,
        instance_name,
        || interface,
        token,
        logging_on != 0,
    )
}

pub unsafe fn instantiate_model_exchange<M: Model, const ID: u64>(
    guid_compiled: &'static str,
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    let interface = if Instance::<M>::supports(Interface::ModelExchange) {
        Ok(Interface::ModelExchange)
    } else {
        Err(format!(
            "{} is a Co-Simulation FMU only (it has no continuous states)",
            M::info().model_identifier
        ))
    };
    instantiate::<M, ID>(
        "fmi3InstantiateModelExchange",
        guid_compiled,
        interface,
        instance_name,
        token,
        logging_on,
        env,
        log_message,
    )
}

pub unsafe fn instantiate_co_simulation<M: Model, const ID: u64>(
    guid_compiled: &'static str,
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    // FMI 3.0 §4.3.1: eventModeUsed may only be true if hasEventMode = true, otherwise the FMU
    // must raise an error.
    let interface = if event_mode_used != 0 {
        Err("eventModeUsed = true, but this FMU has no Event Mode in Co-Simulation (hasEventMode=false); instantiate with eventModeUsed = false".to_string())
    } else if n_required_intermediate_variables > 0 {
        // §2.3.1: "All variables referenced in this set must be marked with the attribute
        // intermediateUpdate = true in the model description"; no variable of this FMU is.
        Err(intermediate_refusal::<M>(
            required_intermediate_variables,
            n_required_intermediate_variables,
        ))
    } else {
        Ok(Interface::CoSimulation)
    };
    instantiate::<M, ID>(
        "fmi3InstantiateCoSimulation",
        guid_compiled,
        interface,
        instance_name,
        token,
        logging_on,
        env,
        log_message,
    )
}

/// Why a non-empty requiredIntermediateVariables is refused: it names the first value
/// reference (with its variable, if there is one).
unsafe fn intermediate_refusal<M: Model>(vrs: *const fmi3ValueReference, n: usize) -> String {
    let first = match arg_slice(vrs, n, "requiredIntermediateVariables") {
        Ok(v) => v[0],
        Err(e) => return e,
    };
    let vars = M::variables();
    let what = match vars.get(first as usize) {
        Some(v) => format!("value reference {first} ({})", v.name),
        None if first as usize == vars.len() => format!("value reference {first} (time)"),
        None => format!("value reference {first} (unknown)"),
    };
    format!(
        "requiredIntermediateVariables lists {what} ({n} in all), but no variable of this FMU has intermediateUpdate = true (providesIntermediateUpdate=false); instantiate with nRequiredIntermediateVariables = 0"
    )
}

pub unsafe fn instantiate_scheduled_execution<M: Model, const ID: u64>(
    guid_compiled: &'static str,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    instantiate::<M, ID>(
        "fmi3InstantiateScheduledExecution",
        guid_compiled,
        Err(format!(
            "{} does not offer Scheduled Execution (no ScheduledExecution element)",
            M::info().model_identifier
        )),
        instance_name,
        token,
        logging_on,
        env,
        log_message,
    )
}

pub unsafe fn enter_initialization_mode<M: Model, const ID: u64>(
    c: fmi3Instance,
    tol_defined: fmi3Boolean,
    tol: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    with::<M, ID>(c, Func::EnterInitializationMode, |inst| {
        inst.enter_initialization_mode_with(
            (tol_defined != 0).then_some(tol),
            start,
            (stop_defined != 0).then_some(stop),
        )
    }) as fmi3Status
}

/// The count rule of this FMU (no arrays): one value per value reference.
fn check_counts<M: Model>(
    inst: &mut Instance<M>,
    func: &str,
    n_vr: usize,
    n_values: usize,
) -> Result<(), Status> {
    if n_vr == n_values {
        Ok(())
    } else {
        let msg = format!(
            "nValues = {n_values}, but nValueReferences = {n_vr}: this FMU has no array variables, so there is one value per value reference"
        );
        Err(inst.fail(func, &msg))
    }
}

/// The out-pointer rule of this FMU: fmi3Error naming the first of `outs` (`(is NULL, argument
/// name)`) that is NULL ("earlyReturn is NULL"), before anything is changed.
fn check_outs<M: Model>(
    inst: &mut Instance<M>,
    func: &str,
    outs: &[(bool, &str)],
) -> Result<(), Status> {
    match outs.iter().find(|(null, _)| *null) {
        Some((_, what)) => Err(inst.fail(func, &format!("{what} is NULL"))),
        None => Ok(()),
    }
}

/// [`with_component`] for an FMI 3.0 Get call: counts, then both arrays, then `f`.
unsafe fn with_get_component<M: Model, const ID: u64, T>(
    c: fmi3Instance,
    func: &'static str,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *mut T,
    n_v: usize,
    f: impl FnOnce(&mut Component<M>, &[u32], &mut [T]) -> Status,
) -> fmi3Status {
    with_component::<M, ID>(c, func, |comp| {
        if let Err(s) = check_counts(&mut comp.inst, func, n_vr, n_v) {
            return s;
        }
        match (
            arg_slice(vr, n_vr, "valueReferences"),
            arg_slice_mut(v, n_v, "values"),
        ) {
            (Ok(vr), Ok(v)) => f(comp, vr, v),
            (Err(e), _) | (_, Err(e)) => comp.inst.fail(func, &e),
        }
    })
}

/// [`with_get_component`] for the Get calls that need the instance only.
unsafe fn with_get<M: Model, const ID: u64, T>(
    c: fmi3Instance,
    func: &'static str,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *mut T,
    n_v: usize,
    f: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> Status,
) -> fmi3Status {
    with_get_component::<M, ID, T>(c, func, vr, n_vr, v, n_v, |comp, vr, v| {
        f(&mut comp.inst, vr, v)
    })
}

/// [`with`] for an FMI 3.0 Set call: counts, then both arrays, then `f`.
unsafe fn with_set<M: Model, const ID: u64, T>(
    c: fmi3Instance,
    func: &'static str,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *const T,
    n_v: usize,
    f: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Status,
) -> fmi3Status {
    with::<M, ID>(c, func, |inst| {
        if let Err(s) = check_counts(inst, func, n_vr, n_v) {
            return s;
        }
        match (
            arg_slice(vr, n_vr, "valueReferences"),
            arg_slice(v, n_v, "values"),
        ) {
            (Ok(vr), Ok(v)) => f(inst, vr, v),
            (Err(e), _) | (_, Err(e)) => inst.fail(func, &e),
        }
    })
}

pub unsafe fn get_float64<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *mut fmi3Float64,
    n_v: usize,
) -> fmi3Status {
    with_get::<M, ID, _>(c, "fmi3GetFloat64", vr, n_vr, v, n_v, |inst, vr, v| {
        inst.get_float64(vr, v)
    })
}

pub unsafe fn set_float64<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *const fmi3Float64,
    n_v: usize,
) -> fmi3Status {
    with_set::<M, ID, _>(c, "fmi3SetFloat64", vr, n_vr, v, n_v, |inst, vr, v| {
        inst.set_real(vr, v)
    })
}

/// A C value type of the typed fmi3Get.../fmi3Set... functions that go through
/// [`get_typed`] / [`set_typed`]: how a value read is written to the importer's array and how
/// a value passed in is handed to the instance. The types no variable has (Float32, Int8, ...,
/// UInt64) keep the defaults: the instance refuses each of their value references, so neither
/// is ever used.
pub trait CValue: Copy {
    fn from_got(_g: Got) -> Option<Self> {
        None
    }
    fn to_value(self) -> Value<'static> {
        Value::Boolean(false)
    }
}

/// fmi3Int32: the Integer variables.
impl CValue for fmi3Int32 {
    fn from_got(g: Got) -> Option<Self> {
        match g {
            Got::Integer(x) => Some(x),
            _ => None,
        }
    }
    fn to_value(self) -> Value<'static> {
        Value::Integer(self)
    }
}

/// fmi3Int64: the Enumeration variables.
impl CValue for fmi3Int64 {
    fn from_got(g: Got) -> Option<Self> {
        match g {
            Got::Integer(x) => Some(x as i64),
            _ => None,
        }
    }
    fn to_value(self) -> Value<'static> {
        Value::Int64(self)
    }
}

/// fmi3Boolean (a byte, also the type of fmi3UInt8, which is refused by its [`Kind`]): true is
/// any nonzero byte read, written as [`fmi3True`] / [`fmi3False`].
impl CValue for fmi3Boolean {
    fn from_got(g: Got) -> Option<Self> {
        match g {
            Got::Boolean(x) => Some(if x { fmi3True } else { fmi3False }),
            _ => None,
        }
    }
    fn to_value(self) -> Value<'static> {
        Value::Boolean(self != 0)
    }
}

impl CValue for fmi3Float32 {}
impl CValue for fmi3Int8 {}
impl CValue for fmi3Int16 {}
impl CValue for fmi3UInt16 {}
impl CValue for fmi3UInt32 {}
impl CValue for fmi3UInt64 {}

/// fmi3GetInt32 (`kind` Integer), fmi3GetInt64 (Int64: the Enumeration variables),
/// fmi3GetBoolean, and the Get functions of the types no variable has (`kind`
/// `Other(type name)`: every value reference is refused with fmi3Error naming its actual type,
/// "value reference 3 (y) is a Float64 variable, not Int8"; with no value reference the call
/// does nothing).
pub unsafe fn get_typed<M: Model, const ID: u64, T: CValue>(
    c: fmi3Instance,
    func: &'static str,
    kind: Kind,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *mut T,
    n_v: usize,
) -> fmi3Status {
    with_get::<M, ID, _>(c, func, vr, n_vr, v, n_v, |inst, vr, v| {
        inst.get(func, kind, vr, &mut |k, g| {
            if let Some(x) = T::from_got(g) {
                v[k] = x;
            }
        })
    })
}

/// The Set functions of the kinds of [`get_typed`].
pub unsafe fn set_typed<M: Model, const ID: u64, T: CValue>(
    c: fmi3Instance,
    func: &'static str,
    kind: Kind,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *const T,
    n_v: usize,
) -> fmi3Status {
    with_set::<M, ID, _>(c, func, vr, n_vr, v, n_v, |inst, vr, v| {
        inst.set(func, kind, vr, &|k| v[k].to_value())
    })
}

/// fmi3GetString: the pointers stay valid until the next fmi3GetString on this instance.
pub unsafe fn get_string<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *mut fmi3String,
    n_v: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetString";
    with_get_component::<M, ID, _>(c, F, vr, n_vr, v, n_v, |comp, vr, v| {
        read_strings(comp, F, vr, v)
    })
}

pub unsafe fn set_string<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    v: *const fmi3String,
    n_v: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetString";
    with_set::<M, ID, _>(c, F, vr, n_vr, v, n_v, |inst, vr, ptrs| {
        write_strings(inst, F, vr, ptrs)
    })
}

pub unsafe fn get_binary<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    sizes: *mut usize,
    v: *mut fmi3Binary,
    n_v: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetBinary";
    with_get::<M, ID, _>(c, F, vr, n_vr, v, n_v, |inst, vr, _| {
        if let Err(e) = arg_slice_mut(sizes, n_v, "valueSizes") {
            return inst.fail(F, &e);
        }
        inst.get(F, Kind::Other("Binary"), vr, &mut |_, _| {})
    })
}

pub unsafe fn set_binary<M: Model, const ID: u64>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    sizes: *const usize,
    v: *const fmi3Binary,
    n_v: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetBinary";
    with_set::<M, ID, _>(c, F, vr, n_vr, v, n_v, |inst, vr, _| {
        if let Err(e) = arg_slice(sizes, n_v, "valueSizes") {
            return inst.fail(F, &e);
        }
        inst.set(F, Kind::Other("Binary"), vr, &|_| Value::Boolean(false))
    })
}

/// The clock functions (fmi3GetClock, fmi3SetClock, fmi3Get/SetInterval*, fmi3Get/SetShift*):
/// the model declares no clocks, so every call is refused with fmi3Error.
pub unsafe fn no_clocks<M: Model, const ID: u64>(
    c: fmi3Instance,
    func: &'static str,
    vr: *const fmi3ValueReference,
    n_vr: usize,
) -> fmi3Status {
    with::<M, ID>(c, func, |inst| {
        match arg_slice(vr, n_vr, "valueReferences") {
            Ok(vr) => inst.no_clocks(func, vr),
            Err(e) => inst.fail(func, &e),
        }
    })
}

pub unsafe fn get_number_of_variable_dependencies<M: Model, const ID: u64>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    with::<M, ID>(c, F, |inst| {
        if let Err(s) = check_outs(inst, F, &[(n.is_null(), "nDependencies")]) {
            return s;
        }
        match inst.variable_dependencies(Func::GetNumberOfVariableDependencies, dependent) {
            Ok(d) => {
                *n = d.len();
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn get_variable_dependencies<M: Model, const ID: u64>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    element_indices_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_indices_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    with::<M, ID>(c, F, |inst| {
        let deps = match inst.variable_dependencies(Func::GetVariableDependencies, dependent) {
            Ok(d) => d,
            Err(s) => return s,
        };
        if n != deps.len() {
            let msg = format!(
                "nDependencies = {n}, but value reference {dependent} has {} dependencies (fmi3GetNumberOfVariableDependencies)",
                deps.len()
            );
            return inst.fail(F, &msg);
        }
        let arrays = (
            arg_slice_mut(element_indices_of_dependent, n, "elementIndicesOfDependent"),
            arg_slice_mut(independents, n, "independents"),
            arg_slice_mut(
                element_indices_of_independents,
                n,
                "elementIndicesOfIndependents",
            ),
            arg_slice_mut(kinds, n, "dependencyKinds"),
        );
        match arrays {
            (Ok(ed), Ok(ind), Ok(ei), Ok(k)) => {
                for (i, &d) in deps.iter().enumerate() {
                    ed[i] = 0; // scalar variables
                    ind[i] = d;
                    ei[i] = 0;
                    k[i] = fmi3Dependent;
                }
                Status::Ok
            }
            (Err(e), ..) | (_, Err(e), ..) | (_, _, Err(e), _) | (.., Err(e)) => inst.fail(F, &e),
        }
    })
}

/// fmi3GetDirectionalDerivative (`adjoint` false) and fmi3GetAdjointDerivative (`adjoint`
/// true): the arrays are checked (NULL only with length 0), then the instance checks the
/// counts (nSeed, nSensitivity) and applies the model's Jacobian (or its transpose).
pub unsafe fn derivative<M: Model, const ID: u64>(
    c: fmi3Instance,
    adjoint: bool,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let F = if adjoint {
        "fmi3GetAdjointDerivative"
    } else {
        "fmi3GetDirectionalDerivative"
    };
    with::<M, ID>(c, F, |inst| {
        let args = (
            arg_slice(unknowns, n_unknowns, "unknowns"),
            arg_slice(knowns, n_knowns, "knowns"),
            arg_slice(seed, n_seed, "seed"),
            arg_slice_mut(sensitivity, n_sensitivity, "sensitivity"),
        );
        match args {
            (Ok(u), Ok(k), Ok(s), Ok(out)) if adjoint => inst.get_adjoint_derivative(u, k, s, out),
            (Ok(u), Ok(k), Ok(s), Ok(out)) => inst.get_directional_derivative(u, k, s, out),
            (Err(e), ..) | (_, Err(e), ..) | (_, _, Err(e), _) | (.., Err(e)) => inst.fail(F, &e),
        }
    })
}

/// fmi3DoStep: the same step as fmi2DoStep (same checks, same model code). This FMU has no
/// events and never returns early: `eventHandlingNeeded`, `terminateSimulation` and
/// `earlyReturn` are false and `lastSuccessfulTime` is the time reached (after a discarded
/// step, the time the step started from). NULL out-pointers: fmi3Error before stepping.
pub unsafe fn do_step<M: Model, const ID: u64>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    with::<M, ID>(c, Func::DoStep, |inst| {
        let outs = [
            (event_handling_needed.is_null(), "eventHandlingNeeded"),
            (terminate_simulation.is_null(), "terminateSimulation"),
            (early_return.is_null(), "earlyReturn"),
            (last_successful_time.is_null(), "lastSuccessfulTime"),
        ];
        if let Err(s) = check_outs(inst, inst.name(Func::DoStep), &outs) {
            return s;
        }
        let s = inst.do_step(t, h);
        if matches!(s, Status::Ok | Status::Discard) {
            *event_handling_needed = fmi3False;
            *terminate_simulation = fmi3False;
            *early_return = fmi3False;
            *last_successful_time = inst.last_successful_time();
        }
        s
    })
}

pub unsafe fn enter_step_mode<M: Model, const ID: u64>(c: fmi3Instance) -> fmi3Status {
    with::<M, ID>(c, Func::EnterStepMode, |i| i.enter_step_mode())
}

pub unsafe fn enter_configuration_mode<M: Model, const ID: u64>(c: fmi3Instance) -> fmi3Status {
    with::<M, ID>(c, Func::EnterConfigurationMode, |i| {
        i.enter_configuration_mode()
    })
}

pub unsafe fn exit_configuration_mode<M: Model, const ID: u64>(c: fmi3Instance) -> fmi3Status {
    with::<M, ID>(c, Func::ExitConfigurationMode, |i| {
        i.exit_configuration_mode()
    })
}

pub unsafe fn evaluate_discrete_states<M: Model, const ID: u64>(c: fmi3Instance) -> fmi3Status {
    with::<M, ID>(c, Func::EvaluateDiscreteStates, |i| {
        i.evaluate_discrete_states()
    })
}

pub unsafe fn update_discrete_states<M: Model, const ID: u64>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    with::<M, ID>(c, F, |inst| {
        let outs = [
            (
                discrete_states_need_update.is_null(),
                "discreteStatesNeedUpdate",
            ),
            (terminate_simulation.is_null(), "terminateSimulation"),
            (
                nominals_changed.is_null(),
                "nominalsOfContinuousStatesChanged",
            ),
            (values_changed.is_null(), "valuesOfContinuousStatesChanged"),
            (next_event_time_defined.is_null(), "nextEventTimeDefined"),
            (next_event_time.is_null(), "nextEventTime"),
        ];
        if let Err(s) = check_outs(inst, F, &outs) {
            return s;
        }
        match inst.new_discrete_states() {
            Ok(e) => {
                let b = |x: bool| if x { fmi3True } else { fmi3False };
                *discrete_states_need_update = b(e.new_discrete_states_needed);
                *terminate_simulation = b(e.terminate_simulation);
                *nominals_changed = b(e.nominals_of_continuous_states_changed);
                *values_changed = b(e.values_of_continuous_states_changed);
                *next_event_time_defined = b(e.next_event_time.is_some());
                *next_event_time = e.next_event_time.unwrap_or(0.0);
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn completed_integrator_step<M: Model, const ID: u64>(
    c: fmi3Instance,
    _no_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    shared::completed_integrator_step::<M, ID, _>(
        c,
        enter_event_mode,
        terminate_simulation,
        [fmi3False, fmi3True],
    )
}

/// fmi3GetNumberOfContinuousStates (`states` true) and fmi3GetNumberOfEventIndicators.
pub unsafe fn get_number_of<M: Model, const ID: u64>(
    c: fmi3Instance,
    states: bool,
    n: *mut usize,
) -> fmi3Status {
    let F = if states {
        "fmi3GetNumberOfContinuousStates"
    } else {
        "fmi3GetNumberOfEventIndicators"
    };
    with::<M, ID>(c, F, |inst| {
        let r = if states {
            inst.number_of_continuous_states()
        } else {
            inst.number_of_event_indicators()
        };
        match r {
            Ok(k) if !n.is_null() => {
                *n = k;
                Status::Ok
            }
            Ok(_) => inst.fail(F, "the out-pointer is NULL"),
            Err(s) => s,
        }
    })
}

pub unsafe fn activate_model_partition<M: Model, const ID: u64>(
    c: fmi3Instance,
    _clock: fmi3ValueReference,
    _time: fmi3Float64,
) -> fmi3Status {
    with::<M, ID>(c, Func::ActivateModelPartition, |i| {
        i.activate_model_partition()
    })
}
