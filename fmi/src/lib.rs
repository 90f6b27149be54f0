//! Generic FMI 2.0 co-simulation layer. A model implements [`Model`] in safe Rust; the
//! `export_fmu!` macro turns it into the C ABI of an FMU. All `unsafe` of the project lives here.

pub mod model;

pub use model::{Access, EnumType, Log, LogLevel, Model, ModelError, ModelInfo, NoLog, Phase, Setter, Units, Var};
