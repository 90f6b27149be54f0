//! The FMI 2.0 symbol table: the `extern "C"` entry points of `fmi2Functions.h`, each a
//! one-line call of its body in [`crate::ffi::fmi2`] or [`crate::ffi::shared`], instantiated
//! for the model, most of them from one table row of [`crate::__fmi_forward!`] (as the FMI 3.0
//! table). Expanded by [`crate::export_fmu!`] only.

/// The FMI 2.0 entry points of `$model`, whose GUID is the constant `$guid` and whose
/// components carry the model id `$id`. Use [`crate::export_fmu!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2 {
    ($model:ty, $guid:ident, $id:ident) => {
        use $crate::ffi::fmi2 as _fmi2;
        use $crate::ffi::shared as _fmi2_shared;
        use $crate::ffi::types::*;

        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            _fmi2::get_types_platform()
        }
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            _fmi2::get_version()
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: fmi2String,
            ty: fmi2Type,
            guid: fmi2String,
            resources: fmi2String,
            functions: *const fmi2CallbackFunctions,
            visible: fmi2Boolean,
            logging_on: fmi2Boolean,
        ) -> fmi2Component {
            _fmi2::instantiate::<$model, $id>(
                $guid, name, ty, guid, resources, functions, visible, logging_on,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
            _fmi2_shared::free_instance::<$model, $id>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: fmi2Component,
            _no_prior: fmi2Boolean,
            enter_event_mode: *mut fmi2Boolean,
            terminate: *mut fmi2Boolean,
        ) -> fmi2Status {
            _fmi2_shared::completed_integrator_step::<$model, $id, _>(
                c,
                enter_event_mode,
                terminate,
                [fmi2False, fmi2True],
            )
        }
        $crate::__fmi_forward! {
            $model, $id, fmi2Component => fmi2Status;
            fmi2SetDebugLogging(
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) => shared::set_debug_logging(on != 0, n, cats);
            fmi2SetupExperiment(
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) => fmi2::setup_experiment(tol_defined, tol, start, stop_defined, stop);
            fmi2EnterInitializationMode() => fmi2::enter_initialization_mode();
            fmi2ExitInitializationMode() => shared::exit_initialization_mode();
            fmi2Terminate() => shared::terminate();
            fmi2Reset() => shared::reset();
            fmi2GetReal(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) => fmi2::get_real(vr, n, v);
            fmi2GetInteger(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) => fmi2::get_integer(vr, n, v);
            fmi2GetBoolean(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) => fmi2::get_boolean(vr, n, v);
            fmi2GetString(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) => fmi2::get_string(vr, n, v);
            fmi2SetReal(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) => fmi2::set_real(vr, n, v);
            fmi2SetInteger(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) => fmi2::set_integer(vr, n, v);
            fmi2SetBoolean(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) => fmi2::set_boolean(vr, n, v);
            fmi2SetString(
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) => fmi2::set_string(vr, n, v);
            fmi2GetFMUstate(s: *mut fmi2FMUstate) => shared::get_fmu_state(s);
            fmi2SetFMUstate(s: fmi2FMUstate) => shared::set_fmu_state(s);
            fmi2FreeFMUstate(s: *mut fmi2FMUstate) => shared::free_fmu_state(s);
            fmi2SerializedFMUstateSize(
                s: fmi2FMUstate,
                size: *mut usize,
            ) => shared::serialized_fmu_state_size(s, size);
            fmi2SerializeFMUstate(
                s: fmi2FMUstate,
                buf: *mut fmi2Byte,
                size: usize,
            ) => shared::serialize_fmu_state(s, buf as *mut u8, size);
            fmi2DeSerializeFMUstate(
                buf: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) => shared::deserialize_fmu_state(buf as *const u8, size, s);
            fmi2GetDirectionalDerivative(
                _u: *const fmi2ValueReference,
                _nu: usize,
                _k: *const fmi2ValueReference,
                _nk: usize,
                _dk: *const fmi2Real,
                _du: *mut fmi2Real,
            ) => fmi2::get_directional_derivative(_u, _nu, _k, _nk, _dk, _du);
            fmi2SetRealInputDerivatives(
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) => shared::unsupported(
                $crate::sequence::Func::SetRealInputDerivatives,
                "input derivatives are not used (canInterpolateInputs=false)",
            );
            fmi2GetRealOutputDerivatives(
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) => shared::unsupported(
                $crate::sequence::Func::GetRealOutputDerivatives,
                "output derivatives are not provided (maxOutputDerivativeOrder=0)",
            );
            fmi2DoStep(
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) => fmi2::do_step(t, h, no_prior);
            fmi2CancelStep() => fmi2::cancel_step();
            fmi2GetStatus(k: fmi2StatusKind, v: *mut fmi2Status) => fmi2::get_status(k, v);
            fmi2GetRealStatus(k: fmi2StatusKind, v: *mut fmi2Real) => fmi2::get_real_status(k, v);
            fmi2GetIntegerStatus(
                k: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) => fmi2::get_integer_status(k, v);
            fmi2GetBooleanStatus(
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) => fmi2::get_boolean_status(k, v);
            fmi2EnterEventMode() => shared::enter_event_mode();
            fmi2NewDiscreteStates(info: *mut fmi2EventInfo) => fmi2::new_discrete_states(info);
            fmi2EnterContinuousTimeMode() => shared::enter_continuous_time_mode();
            fmi2SetTime(t: fmi2Real) => shared::set_time(t);
            fmi2SetContinuousStates(
                x: *const fmi2Real,
                nx: usize,
            ) => shared::set_continuous_states(x, nx);
            fmi2GetContinuousStates(
                x: *mut fmi2Real,
                nx: usize,
            ) => shared::get_continuous_states(x, nx);
            fmi2GetDerivatives(dx: *mut fmi2Real, nx: usize) => shared::get_derivatives(dx, nx);
            fmi2GetEventIndicators(
                z: *mut fmi2Real,
                ni: usize,
            ) => shared::get_event_indicators(z, ni);
            fmi2GetNominalsOfContinuousStates(
                x: *mut fmi2Real,
                nx: usize,
            ) => shared::get_nominals_of_continuous_states(x, nx);
            fmi2GetStringStatus(
                k: fmi2StatusKind,
                v: *mut fmi2String,
            ) => fmi2::get_string_status(k, v);
        }
    };
}
