//! The model descriptions, derived from a model's declarations: [`fmi2`] writes the FMI 2.0
//! `modelDescription.xml` and its GUID (the fingerprint compiled into the binary), [`fmi3`]
//! writes the same typed description in the FMI 3.0 form (instantiationToken = that GUID);
//! [`rules`] checks the value-reference rules of both editions on the derived descriptions.

pub mod fmi2;
pub mod fmi3;
pub mod rules;
