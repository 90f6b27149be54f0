//! Unit definitions: SI base-unit exponents plus display units.

use serde::{Deserialize, Serialize};

/// `<BaseUnit>`: exponents of the SI base units, factor and offset.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default, skip_serializing_if = "is_zero")]
    pub kg: i32,
    #[serde(rename = "@m", default, skip_serializing_if = "is_zero")]
    pub m: i32,
    #[serde(rename = "@s", default, skip_serializing_if = "is_zero")]
    pub s: i32,
    #[serde(rename = "@A", default, skip_serializing_if = "is_zero")]
    pub a: i32,
    #[serde(rename = "@K", default, skip_serializing_if = "is_zero")]
    pub k: i32,
    #[serde(rename = "@mol", default, skip_serializing_if = "is_zero")]
    pub mol: i32,
    #[serde(rename = "@cd", default, skip_serializing_if = "is_zero")]
    pub cd: i32,
    #[serde(rename = "@rad", default, skip_serializing_if = "is_zero")]
    pub rad: i32,
}

fn is_zero(v: &i32) -> bool {
    *v == 0
}

/// `<DisplayUnit>`: display value = factor * value + offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@factor", default = "one")]
    pub factor: f64,
    #[serde(rename = "@offset", default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// `<Unit>` with its base-unit exponents and display units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
    #[serde(rename = "DisplayUnit", default, skip_serializing_if = "Vec::is_empty")]
    pub display_units: Vec<DisplayUnit>,
}

impl Unit {
    /// A unit with SI exponents `[kg, m, s, A, K, mol, cd, rad]`.
    pub fn si(name: &str, exponents: [i32; 8]) -> Unit {
        let [kg, m, s, a, k, mol, cd, rad] = exponents;
        Unit {
            name: name.to_string(),
            base_unit: Some(BaseUnit {
                kg,
                m,
                s,
                a,
                k,
                mol,
                cd,
                rad,
            }),
            display_units: Vec::new(),
        }
    }

    /// Add a display unit: display value = factor * value + offset.
    pub fn display(mut self, name: &str, factor: f64, offset: f64) -> Unit {
        self.display_units.push(DisplayUnit {
            name: name.to_string(),
            factor,
            offset,
        });
        self
    }
}
