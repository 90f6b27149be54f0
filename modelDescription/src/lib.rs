//! Typed FMI 2.0 model description (co-simulation subset plus everything the schema orders
//! around it), written and read with quick-xml's serde support.

mod units;
pub use units::{BaseUnit, DisplayUnit, Unit};

use serde::{Deserialize, Serialize};

/// `causality` of a ScalarVariable (FMI 2.0 §2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// `variability` of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` of a ScalarVariable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}
