//! The AdaptiveFeedforward FMU: the model `knuckle::controller::AdaptiveFeedforward` exported through the generic FMI 2.0
//! co-simulation layer. The GUID is the fingerprint of the model description derived from the
//! model's declarations by `build.rs`.

/// The model description this binary was built with (the packager writes the same text).
pub const MODEL_DESCRIPTION: &str = include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));

fmi::export_fmu!(
    knuckle::controller::AdaptiveFeedforward,
    include_str!(concat!(env!("OUT_DIR"), "/guid.txt"))
);
