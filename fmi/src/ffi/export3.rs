//! The FMI 3.0 symbol table: the `extern "C"` entry points of `fmi3Functions.h`, each a
//! one-line call of its body in [`crate::ffi::fmi3`] or [`crate::ffi::shared`], instantiated
//! for the model, most of them from one table row of [`crate::__fmi_forward!`],
//! [`__fmi3_get_set!`] or [`__fmi3_no_clocks!`]. Expanded by [`crate::export_fmu!`] only.

/// The typed Get/Set pairs of [`__export_fmi3!`] that go through [`get_typed`] / [`set_typed`]:
/// one row `fmi3GetX, fmi3SetX: C type => Kind;` a pair. Used by [`crate::export_fmu!`] only.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_get_set {
    ($model:ty, $id:ident; $($get:ident, $set:ident: $t:ty => $kind:ident $(($type_name:literal))?;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: $crate::ffi::types::fmi3Instance,
            vr: *const $crate::ffi::types::fmi3ValueReference,
            n_vr: usize,
            v: *mut $t,
            n_v: usize,
        ) -> $crate::ffi::types::fmi3Status {
            $crate::ffi::fmi3::get_typed::<$model, $id, $t>(
                c,
                stringify!($get),
                $crate::instance::Kind::$kind $(($type_name))?,
                vr,
                n_vr,
                v,
                n_v,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: $crate::ffi::types::fmi3Instance,
            vr: *const $crate::ffi::types::fmi3ValueReference,
            n_vr: usize,
            v: *const $t,
            n_v: usize,
        ) -> $crate::ffi::types::fmi3Status {
            $crate::ffi::fmi3::set_typed::<$model, $id, $t>(
                c,
                stringify!($set),
                $crate::instance::Kind::$kind $(($type_name))?,
                vr,
                n_vr,
                v,
                n_v,
            )
        }
    )*};
}

/// The clock functions of [`__export_fmi3!`] (see [`no_clocks`]): one row
/// `fmi3Name(the arguments after valueReferences, nValueReferences);` a function. Used by
/// [`crate::export_fmu!`] only.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_clocks {
    ($model:ty, $id:ident; $($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::types::fmi3Instance,
            vr: *const $crate::ffi::types::fmi3ValueReference,
            n_vr: usize,
            $($arg: $t),*
        ) -> $crate::ffi::types::fmi3Status {
            $crate::ffi::fmi3::no_clocks::<$model, $id>(c, stringify!($name), vr, n_vr)
        }
    )*};
}

/// The FMI 3.0 entry points of `$model`, whose GUID is the constant `$guid`; their components
/// carry the FMI 3.0 model id of the model id `$id`. Use [`crate::export_fmu!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3 {
    ($model:ty, $guid:ident, $id:ident) => {
        const _FMI_GUID3: &str = $guid;
        const _FMI3_ID: u64 = $crate::ffi::fmi3::component_id($id);
        use $crate::ffi::fmi3 as _fmi3;
        use $crate::ffi::types::*;

        #[no_mangle]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            _fmi3::get_version()
        }
        $crate::__fmi_forward! {
            $model, _FMI3_ID, fmi3Instance => fmi3Status;
            fmi3SetDebugLogging(
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) => shared::set_debug_logging(on != 0, n, cats);
            fmi3EnterInitializationMode(
                tol_defined: fmi3Boolean,
                tol: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) => fmi3::enter_initialization_mode(tol_defined, tol, start, stop_defined, stop);
            fmi3ExitInitializationMode() => shared::exit_initialization_mode();
            fmi3Terminate() => shared::terminate();
            fmi3Reset() => shared::reset();
            fmi3EnterEventMode() => shared::enter_event_mode();
            fmi3GetFloat64(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                v: *mut fmi3Float64,
                n_v: usize,
            ) => fmi3::get_float64(vr, n_vr, v, n_v);
            fmi3SetFloat64(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                v: *const fmi3Float64,
                n_v: usize,
            ) => fmi3::set_float64(vr, n_vr, v, n_v);
            fmi3GetString(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                v: *mut fmi3String,
                n_v: usize,
            ) => fmi3::get_string(vr, n_vr, v, n_v);
            fmi3SetString(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                v: *const fmi3String,
                n_v: usize,
            ) => fmi3::set_string(vr, n_vr, v, n_v);
            fmi3GetBinary(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                sizes: *mut usize,
                v: *mut fmi3Binary,
                n_v: usize,
            ) => fmi3::get_binary(vr, n_vr, sizes, v, n_v);
            fmi3SetBinary(
                vr: *const fmi3ValueReference,
                n_vr: usize,
                sizes: *const usize,
                v: *const fmi3Binary,
                n_v: usize,
            ) => fmi3::set_binary(vr, n_vr, sizes, v, n_v);
            fmi3GetNumberOfVariableDependencies(
                vr: fmi3ValueReference,
                n: *mut usize,
            ) => fmi3::get_number_of_variable_dependencies(vr, n);
            fmi3GetVariableDependencies(
                dependent: fmi3ValueReference,
                element_indices_of_dependent: *mut usize,
                independents: *mut fmi3ValueReference,
                element_indices_of_independents: *mut usize,
                kinds: *mut fmi3DependencyKind,
                n: usize,
            ) => fmi3::get_variable_dependencies(
                dependent,
                element_indices_of_dependent,
                independents,
                element_indices_of_independents,
                kinds,
                n,
            );
            fmi3GetFMUState(s: *mut fmi3FMUState) => shared::get_fmu_state(s);
            fmi3SetFMUState(s: fmi3FMUState) => shared::set_fmu_state(s);
            fmi3FreeFMUState(s: *mut fmi3FMUState) => shared::free_fmu_state(s);
            fmi3SerializedFMUStateSize(
                s: fmi3FMUState,
                size: *mut usize,
            ) => shared::serialized_fmu_state_size(s, size);
            fmi3SerializeFMUState(
                s: fmi3FMUState,
                buf: *mut fmi3Byte,
                size: usize,
            ) => shared::serialize_fmu_state(s, buf, size);
            fmi3DeserializeFMUState(
                buf: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) => shared::deserialize_fmu_state(buf, size, s);
            fmi3GetDirectionalDerivative(
                unknowns: *const fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const fmi3ValueReference,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) => fmi3::derivative(
                false,
                unknowns,
                n_unknowns,
                knowns,
                n_knowns,
                seed,
                n_seed,
                sensitivity,
                n_sensitivity,
            );
            fmi3GetAdjointDerivative(
                unknowns: *const fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const fmi3ValueReference,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) => fmi3::derivative(
                true,
                unknowns,
                n_unknowns,
                knowns,
                n_knowns,
                seed,
                n_seed,
                sensitivity,
                n_sensitivity,
            );
            fmi3EnterConfigurationMode() => fmi3::enter_configuration_mode();
            fmi3ExitConfigurationMode() => fmi3::exit_configuration_mode();
            fmi3EvaluateDiscreteStates() => fmi3::evaluate_discrete_states();
            fmi3UpdateDiscreteStates(
                need_update: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean,
                next_defined: *mut fmi3Boolean,
                next_time: *mut fmi3Float64,
            ) => fmi3::update_discrete_states(
                need_update,
                terminate,
                nominals_changed,
                values_changed,
                next_defined,
                next_time,
            );
            fmi3EnterContinuousTimeMode() => shared::enter_continuous_time_mode();
            fmi3CompletedIntegratorStep(
                no_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
            ) => fmi3::completed_integrator_step(no_prior, enter_event_mode, terminate);
            fmi3SetTime(t: fmi3Float64) => shared::set_time(t);
            fmi3SetContinuousStates(
                x: *const fmi3Float64,
                nx: usize,
            ) => shared::set_continuous_states(x, nx);
            fmi3GetContinuousStateDerivatives(
                x: *mut fmi3Float64,
                n: usize,
            ) => shared::get_derivatives(x, n);
            fmi3GetEventIndicators(
                x: *mut fmi3Float64,
                n: usize,
            ) => shared::get_event_indicators(x, n);
            fmi3GetContinuousStates(
                x: *mut fmi3Float64,
                n: usize,
            ) => shared::get_continuous_states(x, n);
            fmi3GetNominalsOfContinuousStates(
                x: *mut fmi3Float64,
                n: usize,
            ) => shared::get_nominals_of_continuous_states(x, n);
            fmi3GetNumberOfEventIndicators(n: *mut usize) => fmi3::get_number_of(false, n);
            fmi3GetNumberOfContinuousStates(n: *mut usize) => fmi3::get_number_of(true, n);
            fmi3EnterStepMode() => fmi3::enter_step_mode();
            fmi3GetOutputDerivatives(
                _vr: *const fmi3ValueReference,
                _n_vr: usize,
                _orders: *const fmi3Int32,
                _v: *mut fmi3Float64,
                _n_v: usize,
            ) => shared::unsupported(
                $crate::sequence::Func::GetRealOutputDerivatives,
                "output derivatives are not provided (maxOutputDerivativeOrder=0)",
            );
            fmi3DoStep(
                t: fmi3Float64,
                h: fmi3Float64,
                no_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) => fmi3::do_step(
                t,
                h,
                no_prior,
                event_handling_needed,
                terminate,
                early_return,
                last_successful_time,
            );
            fmi3ActivateModelPartition(
                clock: fmi3ValueReference,
                time: fmi3Float64,
            ) => fmi3::activate_model_partition(clock, time);
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            name: fmi3String,
            token: fmi3String,
            resources: fmi3String,
            visible: fmi3Boolean,
            logging_on: fmi3Boolean,
            env: fmi3InstanceEnvironment,
            log: Option<fmi3LogMessageCallback>,
        ) -> fmi3Instance {
            _fmi3::instantiate_model_exchange::<$model, _FMI3_ID>(
                _FMI_GUID3, name, token, resources, visible, logging_on, env, log,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            name: fmi3String,
            token: fmi3String,
            resources: fmi3String,
            visible: fmi3Boolean,
            logging_on: fmi3Boolean,
            event_mode_used: fmi3Boolean,
            early_return_allowed: fmi3Boolean,
            required: *const fmi3ValueReference,
            n_required: usize,
            env: fmi3InstanceEnvironment,
            log: Option<fmi3LogMessageCallback>,
            intermediate_update: Option<fmi3IntermediateUpdateCallback>,
        ) -> fmi3Instance {
            _fmi3::instantiate_co_simulation::<$model, _FMI3_ID>(
                _FMI_GUID3,
                name,
                token,
                resources,
                visible,
                logging_on,
                event_mode_used,
                early_return_allowed,
                required,
                n_required,
                env,
                log,
                intermediate_update,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            name: fmi3String,
            token: fmi3String,
            _resources: fmi3String,
            _visible: fmi3Boolean,
            logging_on: fmi3Boolean,
            env: fmi3InstanceEnvironment,
            log: Option<fmi3LogMessageCallback>,
            _clock_update: Option<fmi3ClockUpdateCallback>,
            _lock: Option<fmi3LockPreemptionCallback>,
            _unlock: Option<fmi3UnlockPreemptionCallback>,
        ) -> fmi3Instance {
            _fmi3::instantiate_scheduled_execution::<$model, _FMI3_ID>(
                _FMI_GUID3, name, token, logging_on, env, log,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
            $crate::ffi::shared::free_instance::<$model, _FMI3_ID>(c)
        }
        $crate::__fmi3_get_set! {
            $model, _FMI3_ID;
            fmi3GetInt32, fmi3SetInt32: fmi3Int32 => Integer;
            fmi3GetInt64, fmi3SetInt64: fmi3Int64 => Int64;
            fmi3GetBoolean, fmi3SetBoolean: fmi3Boolean => Boolean;
            fmi3GetFloat32, fmi3SetFloat32: fmi3Float32 => Other("Float32");
            fmi3GetInt8, fmi3SetInt8: fmi3Int8 => Other("Int8");
            fmi3GetUInt8, fmi3SetUInt8: fmi3UInt8 => Other("UInt8");
            fmi3GetInt16, fmi3SetInt16: fmi3Int16 => Other("Int16");
            fmi3GetUInt16, fmi3SetUInt16: fmi3UInt16 => Other("UInt16");
            fmi3GetUInt32, fmi3SetUInt32: fmi3UInt32 => Other("UInt32");
            fmi3GetUInt64, fmi3SetUInt64: fmi3UInt64 => Other("UInt64");
        }
        $crate::__fmi3_no_clocks! {
            $model, _FMI3_ID;
            fmi3GetClock(_v: *mut fmi3Clock);
            fmi3SetClock(_v: *const fmi3Clock);
            fmi3GetIntervalDecimal(_intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier);
            fmi3GetIntervalFraction(_counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier);
            fmi3GetShiftDecimal(_shifts: *mut fmi3Float64);
            fmi3GetShiftFraction(_counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64);
            fmi3SetIntervalDecimal(_intervals: *const fmi3Float64);
            fmi3SetIntervalFraction(_counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64);
            fmi3SetShiftDecimal(_shifts: *const fmi3Float64);
            fmi3SetShiftFraction(_counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64);
        }
    };
}
