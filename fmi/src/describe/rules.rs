//! The value-reference rules of both editions, checked on the derived descriptions: FMI 2.0
//! §2.2.7 (alias sets) on the 2.0 description, FMI 3.0 §2.4.7 (unique value references, one
//! independent variable) on the 3.0 one. A description that breaks one is refused with a
//! message that names the variables (the derivations make it a `DeclarationError`); nothing is
//! written.
//!
//! In FMI 2.0 the variables of one base type (`Real`, `Integer`/`Enumeration`, `Boolean`,
//! `String`) that share a value reference are one *alias set*: one value under several names.
//! The standard allows that only within limits, checked by [`check_alias_sets`]:
//! * at most one variable of the set can be set with `fmi2SetXXX`: a parameter, an input, or a
//!   variable with `initial` exact or approx (settable before initialization), unless it is a
//!   constant;
//! * at most one variable of the set with `variability` other than constant has a start
//!   attribute;
//! * all variables of the set have the same variability, and the constants of a set the same
//!   start value;
//! * the Real variables of a set have the same unit (one value cannot be in two units).

use md::{fmi3, Causality, Initial, Variability, VariableKind};
use model_description as md;

/// The FMI 2.0 base type of a variable: the value-reference space it lives in.
fn base_type(k: &VariableKind) -> &'static str {
    match k {
        VariableKind::Real(_) => "Real",
        VariableKind::Integer(_) | VariableKind::Enumeration(_) => "Integer",
        VariableKind::Boolean(_) => "Boolean",
        VariableKind::String(_) => "String",
    }
}

/// The start attribute of a variable, as text (`None`: it has none).
fn start(k: &VariableKind) -> Option<String> {
    match k {
        VariableKind::Real(a) => a.start.map(|x| x.to_string()),
        VariableKind::Integer(a) => a.start.map(|x| x.to_string()),
        VariableKind::Enumeration(a) => a.start.map(|x| x.to_string()),
        VariableKind::Boolean(a) => a.start.map(|x| x.to_string()),
        VariableKind::String(a) => a.start.clone(),
    }
}

/// Can `v` be set with fmi2SetXXX at some point (FMI 2.0 §2.2.7, §4.2.4)?
fn settable(v: &md::ScalarVariable) -> bool {
    v.variability != Variability::Constant
        && (matches!(v.causality, Causality::Parameter | Causality::Input)
            || matches!(v.initial, Some(Initial::Exact | Initial::Approx)))
}

/// FMI 2.0 §2.2.7: the alias sets of `md` (variables of one base type at one value reference)
/// keep the rules listed in the [module](self) documentation.
pub fn check_alias_sets(md: &md::ModelDescription) -> Result<(), String> {
    let vars = &md.model_variables.variables;
    for (i, a) in vars.iter().enumerate() {
        let base = base_type(&a.kind);
        let same = |w: &&md::ScalarVariable| {
            w.value_reference == a.value_reference && base_type(&w.kind) == base
        };
        // Each set once, from its first member.
        if vars[..i].iter().any(|w| same(&w)) {
            continue;
        }
        let set: Vec<&md::ScalarVariable> = vars[i..].iter().filter(same).collect();
        if set.len() < 2 {
            continue;
        }
        let names = |f: &dyn Fn(&md::ScalarVariable) -> bool| {
            set.iter()
                .filter(|v| f(v))
                .map(|v| v.name.as_str())
                .collect::<Vec<_>>()
        };
        let all = names(&|_| true).join(", ");
        let err = |rule: String| {
            Err(format!(
                "alias set {all} ({base} value reference {}): {rule} (FMI 2.0 section 2.2.7)",
                a.value_reference
            ))
        };
        let setters = names(&settable);
        if setters.len() > 1 {
            return err(format!(
                "{} can all be set with fmi2Set{base}; at most one variable of an alias set may be settable (parameter, input, or initial exact/approx)",
                setters.join(" and ")
            ));
        }
        let starts = names(&|v| v.variability != Variability::Constant && start(&v.kind).is_some());
        if starts.len() > 1 {
            return err(format!(
                "{} all have a start attribute; at most one non-constant variable of an alias set may have one",
                starts.join(" and ")
            ));
        }
        if let Some(b) = set.iter().find(|v| v.variability != a.variability) {
            return err(format!(
                "{} is {:?} but {} is {:?}; the variables of an alias set have one variability",
                a.name, a.variability, b.name, b.variability
            ));
        }
        if a.variability == Variability::Constant {
            if let Some(b) = set.iter().find(|v| start(&v.kind) != start(&a.kind)) {
                return err(format!(
                    "constants {} and {} have different start values",
                    a.name, b.name
                ));
            }
        }
        let unit = |v: &md::ScalarVariable| match &v.kind {
            VariableKind::Real(r) => r.unit.clone(),
            _ => None,
        };
        if let Some(b) = set.iter().find(|v| unit(v) != unit(a)) {
            return err(format!(
                "{} has unit {:?} but {} has unit {:?}; one value has one unit",
                a.name,
                unit(a),
                b.name,
                unit(b)
            ));
        }
    }
    Ok(())
}

/// FMI 3.0 §2.4.7: every variable has its own value reference (3.0 has no typed aliases; an
/// `<Alias>` element names the same variable), and there is exactly one independent variable, a
/// Float64 without a start value.
pub fn check_value_references3(md: &fmi3::ModelDescription) -> Result<(), String> {
    let vars = &md.model_variables.variables;
    for (i, v) in vars.iter().enumerate() {
        let c = v.common();
        if let Some(w) = vars[..i]
            .iter()
            .find(|w| w.value_reference() == c.value_reference)
        {
            return Err(format!(
                "{} and {} have the same value reference {}; FMI 3.0 requires unique value references (section 2.4.7)",
                w.common().name,
                c.name,
                c.value_reference
            ));
        }
    }
    let independent: Vec<&fmi3::Variable> = vars
        .iter()
        .filter(|v| v.common().causality == Causality::Independent)
        .collect();
    match independent[..] {
        [fmi3::Variable::Float64(t)] if t.start.is_none() => Ok(()),
        [t] => Err(format!(
            "{}: the independent variable must be a Float64 without a start value (FMI 3.0 section 2.4.7.4)",
            t.common().name
        )),
        _ => Err(format!(
            "{} independent variables; FMI 3.0 requires exactly one (section 2.4.7.4)",
            independent.len()
        )),
    }
}
