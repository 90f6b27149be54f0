//! Unit definitions shared by the models (SI inside, display units for people).
//!
//! Each model's `units()` returns the subset it uses (see [`select`]); a variable may name only
//! a unit declared there, and its display unit must be one of that unit's display units.

use model_description::Unit;

/// Every unit either model uses. Exponents are `[kg, m, s, A, K, mol, cd, rad]`.
pub fn all() -> Vec<Unit> {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    vec![
        Unit::si("1", [0; 8]).display("%", 100.0, 0.0),
        Unit::si("m", [0, 1, 0, 0, 0, 0, 0, 0]).display("mm", 1e3, 0.0),
        Unit::si("m/s", [0, 1, -1, 0, 0, 0, 0, 0]).display("mm/s", 1e3, 0.0),
        Unit::si("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]).display("mm/s2", 1e3, 0.0),
        Unit::si("m2", [0, 2, 0, 0, 0, 0, 0, 0]).display("cm2", 1e4, 0.0),
        Unit::si("m3", [0, 3, 0, 0, 0, 0, 0, 0]).display("L", 1e3, 0.0),
        Unit::si("m3/s", [0, 3, -1, 0, 0, 0, 0, 0]).display("L/min", 6e4, 0.0),
        Unit::si("s", [0, 0, 1, 0, 0, 0, 0, 0]).display("ms", 1e3, 0.0),
        Unit::si("1/s", [0, 0, -1, 0, 0, 0, 0, 0]),
        Unit::si("1/m", [0, -1, 0, 0, 0, 0, 0, 0]).display("1/mm", 1e-3, 0.0),
        Unit::si("s/m", [0, -1, 1, 0, 0, 0, 0, 0]).display("s/mm", 1e-3, 0.0),
        Unit::si("s/m3", [0, -3, 1, 0, 0, 0, 0, 0]),
        Unit::si("kg", [1, 0, 0, 0, 0, 0, 0, 0]).display("t", 1e-3, 0.0),
        Unit::si("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
        Unit::si("N", [1, 1, -2, 0, 0, 0, 0, 0]).display("kN", 1e-3, 0.0),
        Unit::si("N.m", [1, 2, -2, 0, 0, 0, 0, 0]).display("kN.m", 1e-3, 0.0),
        Unit::si("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
        Unit::si("N/m", [1, 0, -2, 0, 0, 0, 0, 0]).display("kN/mm", 1e-6, 0.0),
        Unit::si("N.m.s/rad", [1, 2, -1, 0, 0, 0, 0, -1]),
        Unit::si("Pa", [1, -1, -2, 0, 0, 0, 0, 0]).display("bar", 1e-5, 0.0),
        Unit::si("kg/m3", [1, -3, 0, 0, 0, 0, 0, 0]),
        Unit::si("rad", [0, 0, 0, 0, 0, 0, 0, 1]).display("deg", DEG, 0.0),
        Unit::si("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]).display("deg/s", DEG, 0.0),
        Unit::si("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]).display("deg/s2", DEG, 0.0),
        Unit::si("Pa/s", [1, -1, -3, 0, 0, 0, 0, 0]).display("bar/s", 1e-5, 0.0),
        // Orifice flow coefficient Q = k*sqrt(dp): m3/(s*Pa^0.5) = m^3.5 kg^-0.5 s^0 ... not an
        // integer-exponent unit, so it is declared without a BaseUnit (allowed by the schema).
        Unit {
            name: "m3/(s.Pa0.5)".to_string(),
            base_unit: None,
            display_units: vec![],
        },
        // Laminar conductance Q = G*dp: m3/(s*Pa) = m^4 s kg^-1.
        Unit::si("m3/(s.Pa)", [-1, 4, 1, 0, 0, 0, 0, 0]),
    ]
}

/// The units of `all()` whose names are in `names`, in `all()`'s order.
pub fn select(names: &[&str]) -> Vec<Unit> {
    let units: Vec<Unit> = all()
        .into_iter()
        .filter(|u| names.contains(&u.name.as_str()))
        .collect();
    assert_eq!(units.len(), names.len(), "unknown unit in {names:?}");
    units
}
