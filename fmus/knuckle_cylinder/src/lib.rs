//! The KnuckleCylinder FMU: the model `knuckle::plant::KnuckleCylinder` exported through the generic FMI 2.0
//! layer, as co-simulation and Model Exchange from the same binary. The GUID is the fingerprint of the model description derived from the
//! model's declarations by `build.rs`.

/// The model description this binary was built with (the packager writes the same text).
pub const MODEL_DESCRIPTION: &str = include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));

fmi::export_fmu!(
    knuckle::plant::KnuckleCylinder,
    include_str!(concat!(env!("OUT_DIR"), "/guid.txt"))
);
