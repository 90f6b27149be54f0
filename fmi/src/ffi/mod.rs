//! The C side of the layer, and all of its `unsafe` code (the rest of the crate denies it):
//! [`types`] the C types of both standards; [`shared`] the handle, argument checks, panic
//! containment, FMU-state pointers and the entry-point bodies both editions share; [`fmi2`]
//! and [`fmi3`] the bodies of each edition's own entry points; `export2.rs` and `export3.rs`
//! the `extern "C"` symbol tables of each edition, which [`crate::export_fmu!`] expands
//! (`forward.rs`: the macro of their forwarding rows). Every
//! pointer is checked; no panic unwinds into the importer.
//!
//! Imports go one way: `fmi2` and `fmi3` use `shared` and `types`, `shared` uses `types`; the
//! symbol tables name all of them by `$crate::ffi::...` paths.

#![allow(clippy::missing_safety_doc)]

#[doc(hidden)]
pub mod fmi2;
#[doc(hidden)]
pub mod fmi3;
#[doc(hidden)]
pub mod shared;
pub mod types;

mod export2;
mod export3;
mod forward;

/// Export the FMI 2.0 and the FMI 3.0 C API of a model type (co-simulation, and the Model
/// Exchange functions, which answer Error unless the model declares continuous states). Use
/// once, in the FMU's cdylib crate:
/// `fmi::export_fmu!(my_models::Thing, include_str!(concat!(env!("OUT_DIR"), "/guid.txt")));`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty, $guid:expr) => {
        const _FMI_GUID: &str = $guid;
        const _FMI_ID: u64 = $crate::snapshot::model_id(_FMI_GUID);
        $crate::__export_fmi2!($model, _FMI_GUID, _FMI_ID);
        $crate::__export_fmi3!($model, _FMI_GUID, _FMI_ID);
    };
}
