//! Derive the model description of a [`Model`] from its declarations, and its GUID.
//!
//! Everything comes from `Model::info`, `Model::units` and `Model::variables`; start values are
//! read from `Model::default()` through the declared getters, so the XML can never disagree with
//! the binary. The GUID is a SHA-256 fingerprint of the XML written with an empty GUID.

use super::rules::check_alias_sets;
use crate::logging::CATEGORIES;
use crate::model::{Access, Model, Var};
use md::{Causality, Initial, Variability};
use model_description as md;
use sha2::{Digest, Sha256};

/// A declaration that breaks an FMI rule. Raised when the description is derived (at build
/// time, by the FMU's build script, and by the tests).
#[derive(Debug, Clone, PartialEq)]
pub struct DeclarationError(pub String);

impl std::fmt::Display for DeclarationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "invalid variable declaration: {}", self.0)
    }
}

impl std::error::Error for DeclarationError {}

fn check_var<M: Model>(v: &Var<M>, units: &[md::Unit], start: &M) -> Result<(), DeclarationError> {
    let err = |m: String| Err(DeclarationError(format!("{}: {m}", v.name)));
    if v.name.is_empty() || v.name.chars().any(|c| c.is_control()) {
        return err("empty name or control character".into());
    }
    if v.description.is_empty() {
        return err("no description".into());
    }
    let real = matches!(v.access, Access::Real(..));
    if !real && v.variability == Variability::Continuous {
        return err("only Real variables may be continuous".into());
    }
    let legal = matches!(
        (v.causality, v.variability, v.initial),
        (
            Causality::Parameter,
            Variability::Fixed | Variability::Tunable,
            Some(Initial::Exact)
        ) | (
            Causality::CalculatedParameter,
            Variability::Fixed | Variability::Tunable,
            Some(Initial::Calculated | Initial::Approx)
        ) | (
            Causality::Input,
            Variability::Discrete | Variability::Continuous,
            None
        ) | (
            Causality::Output,
            Variability::Constant,
            Some(Initial::Exact)
        ) | (
            Causality::Output,
            Variability::Discrete | Variability::Continuous,
            Some(Initial::Calculated | Initial::Exact | Initial::Approx)
        ) | (Causality::Local, _, _)
    );
    if !legal {
        return err(format!(
            "illegal combination causality={:?} variability={:?} initial={:?}",
            v.causality, v.variability, v.initial
        ));
    }
    if let Some(u) = v.unit {
        let Some(def) = units.iter().find(|d| d.name == u) else {
            return err(format!("unit {u} is not declared in Model::units()"));
        };
        if let Some(du) = v.display_unit {
            if !def.display_units.iter().any(|d| d.name == du) {
                return err(format!("display unit {du} is not a display unit of {u}"));
            }
        }
    } else if v.display_unit.is_some() {
        return err("display unit without unit".into());
    }
    if v.unit.is_some() && !real {
        return err("unit on a non-Real variable".into());
    }
    if let (Some(lo), Some(hi)) = (v.min, v.max) {
        if lo > hi {
            return err(format!("min {lo} > max {hi}"));
        }
    }
    if let Access::Real(get, _) = v.access {
        let s = get(start);
        if v.has_start() {
            if !s.is_finite() {
                return err(format!("start value {s} is not finite"));
            }
            if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
                return err(format!(
                    "start value {} outside [{:?}, {:?}]",
                    crate::logging::num(s),
                    v.min,
                    v.max
                ));
            }
        }
    }
    if !v.depends_on.is_empty() && v.causality != Causality::Output && v.derivative_of.is_none() {
        return err("depends_on is only meaningful for outputs and state derivatives".into());
    }
    if let Some(n) = v.nominal {
        if !(n.is_finite() && n > 0.0 && real) {
            return err(format!("nominal {n} must be a finite positive Real"));
        }
    }
    if v.derivative_of.is_some()
        && !(real
            && v.variability == Variability::Continuous
            && matches!(v.causality, Causality::Local | Causality::Output))
    {
        return err("a state derivative must be a continuous Real local or output".into());
    }
    Ok(())
}

fn scalar<M: Model>(vr: u32, v: &Var<M>, start: &M, derivative: Option<u32>) -> md::ScalarVariable {
    let with_start = v.has_start();
    let kind = match &v.access {
        Access::Real(get, _) => md::VariableKind::Real(md::RealAttributes {
            unit: v.unit.map(str::to_string),
            display_unit: v.display_unit.map(str::to_string),
            min: v.min,
            max: v.max,
            start: with_start.then(|| get(start)),
            derivative,
            nominal: v.nominal,
        }),
        Access::Integer(get, _) => md::VariableKind::Integer(md::IntegerAttributes {
            min: v.min.map(|x| x as i32),
            max: v.max.map(|x| x as i32),
            start: with_start.then(|| get(start)),
        }),
        Access::Boolean(get, _) => md::VariableKind::Boolean(md::BooleanAttributes {
            start: with_start.then(|| get(start)),
        }),
        Access::String(get, _) => md::VariableKind::String(md::StringAttributes {
            start: with_start.then(|| get(start)),
        }),
        Access::Enumeration(ty, get, _) => {
            md::VariableKind::Enumeration(md::EnumerationAttributes {
                declared_type: ty.name.to_string(),
                min: Some(1),
                max: Some(ty.items.len() as i32),
                start: with_start.then(|| get(start)),
            })
        }
    };
    md::ScalarVariable {
        name: v.name.to_string(),
        value_reference: vr,
        description: Some(v.description.to_string()),
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
        kind,
    }
}

/// The FMI 2.0 model description of `M` with the given GUID, derived from its declarations
/// and checked against the alias rules of FMI 2.0 §2.2.7 ([`check_alias_sets`]).
pub fn model_description<M: Model>(guid: &str) -> Result<md::ModelDescription, DeclarationError> {
    let md = declared_description::<M>(guid)?;
    check_alias_sets(&md).map_err(DeclarationError)?;
    Ok(md)
}

/// The value reference of each declaration of `vars`: its position, and for an alias
/// ([`Var::alias_of`]) that of the variable it is an alias of. Aliases come after every other
/// declaration, so that the positions of the others are their value references in the
/// instance's variable table too, and have the type of their variable, through whose accessor
/// the instance serves the value reference.
pub fn value_references<M>(vars: &[Var<M>]) -> Result<Vec<u32>, DeclarationError> {
    let first_alias = vars
        .iter()
        .position(|v| v.alias_of.is_some())
        .unwrap_or(vars.len());
    vars.iter()
        .enumerate()
        .map(|(i, v)| {
            let Some(target) = v.alias_of else {
                if i > first_alias {
                    return Err(DeclarationError(format!(
                        "{}: declared after the alias {}; aliases come after every other variable",
                        v.name, vars[first_alias].name
                    )));
                }
                return Ok(i as u32);
            };
            let err = |m: String| Err(DeclarationError(format!("{}: {m}", v.name)));
            let Some(j) = vars[..first_alias].iter().position(|w| w.name == target) else {
                return err(format!("alias of {target}, which is not a declared variable (or is an alias itself)"));
            };
            let kind = |a: &Access<M>| std::mem::discriminant(a);
            if kind(&vars[j].access) != kind(&v.access) {
                return err(format!(
                    "alias of {target}, a variable of another type (an alias is served through the accessor of its variable)"
                ));
            }
            if let (Access::Enumeration(a, ..), Access::Enumeration(b, ..)) = (&v.access, &vars[j].access) {
                if a.name != b.name {
                    return err(format!("alias of {target}, an Enumeration of another type ({} is not {})", a.name, b.name));
                }
            }
            Ok(j as u32)
        })
        .collect()
}

/// The description of the declared variables, not yet checked against the alias rules: what
/// the FMI 2.0 edition ([`model_description`]) and the FMI 3.0 edition are written from.
pub fn declared_description<M: Model>(
    guid: &str,
) -> Result<md::ModelDescription, DeclarationError> {
    let info = M::info();
    let units = M::units();
    let vars = M::variables();
    let start = M::default();
    if !info
        .model_identifier
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_')
        || info
            .model_identifier
            .starts_with(|c: char| c.is_ascii_digit())
        || info.model_identifier.is_empty()
    {
        return Err(DeclarationError(format!(
            "model identifier {:?} is not a C identifier",
            info.model_identifier
        )));
    }
    if vars.is_empty() {
        return Err(DeclarationError(
            "a model needs at least one variable".into(),
        ));
    }
    for (i, v) in vars.iter().enumerate() {
        check_var(v, &units, &start)?;
        if vars[..i].iter().any(|w| w.name == v.name) {
            return Err(DeclarationError(format!("{}: name is not unique", v.name)));
        }
    }
    let vrs = value_references(&vars)?;
    // 1-based index in ModelVariables of each variable, by name.
    let index_of = |name: &str| {
        vars.iter()
            .position(|w| w.name == name)
            .map(|p| p as u32 + 1)
    };
    // Continuous states (Model Exchange): each derivative names a distinct continuous Real
    // variable that is not itself a derivative.
    for (i, v) in vars.iter().enumerate() {
        let Some(s) = v.derivative_of else { continue };
        let Some(j) = index_of(s) else {
            return Err(DeclarationError(format!(
                "{}: derivative of unknown variable {s}",
                v.name
            )));
        };
        let st = &vars[j as usize - 1];
        if !matches!(st.access, Access::Real(..))
            || st.variability != Variability::Continuous
            || st.derivative_of.is_some()
            || matches!(
                st.causality,
                Causality::Input | Causality::Parameter | Causality::CalculatedParameter
            )
        {
            return Err(DeclarationError(format!(
                "{}: {s} cannot be a continuous state (it must be a continuous Real output or local, not a derivative)",
                v.name
            )));
        }
        if vars[..i].iter().any(|w| w.derivative_of == Some(s)) {
            return Err(DeclarationError(format!(
                "{}: {s} has two derivatives",
                v.name
            )));
        }
    }
    let states = crate::model::state_table(&vars);
    let is_state = |j: usize| states.iter().any(|&(s, _)| s == j);
    let derivative_attr = |i: usize| {
        states
            .iter()
            .find(|&&(_, d)| d == i)
            .map(|&(s, _)| s as u32 + 1)
    };

    let mut enum_types: Vec<&'static crate::model::EnumType> = Vec::new();
    for v in &vars {
        if let Access::Enumeration(ty, ..) = v.access {
            if !enum_types.iter().any(|t| t.name == ty.name) {
                enum_types.push(ty);
            }
        }
    }
    let used_units: Vec<md::Unit> = units
        .iter()
        .filter(|u| vars.iter().any(|v| v.unit == Some(u.name.as_str())))
        .cloned()
        .collect();

    let mut outputs = Vec::new();
    let mut derivatives = Vec::new();
    let mut initial_unknowns = Vec::new();
    let params: Vec<u32> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Parameter)
        .map(|(i, _)| i as u32 + 1)
        .collect();
    for (i, v) in vars.iter().enumerate() {
        let index = i as u32 + 1;
        let mut deps = Vec::new();
        for d in v.depends_on {
            let Some(j) = index_of(d) else {
                return Err(DeclarationError(format!(
                    "{}: depends on unknown variable {d}",
                    v.name
                )));
            };
            if vars[j as usize - 1].causality != Causality::Input && !is_state(j as usize - 1) {
                return Err(DeclarationError(format!(
                    "{}: depends on {d}, which is neither an input nor a continuous state",
                    v.name
                )));
            }
            if deps.contains(&j) {
                return Err(DeclarationError(format!(
                    "{}: depends on {d} twice",
                    v.name
                )));
            }
            deps.push(j);
        }
        deps.sort_unstable();
        // At initialization the states are unknowns too: only inputs and parameters are known.
        let input_deps: Vec<u32> = deps
            .iter()
            .copied()
            .filter(|&j| vars[j as usize - 1].causality == Causality::Input)
            .collect();
        let initial_deps = || {
            let mut d: Vec<u32> = input_deps
                .iter()
                .copied()
                .chain(params.iter().copied())
                .collect();
            d.sort_unstable();
            d.dedup();
            d
        };
        if v.causality == Causality::Output {
            outputs.push(md::Unknown {
                index,
                dependencies_kind: Some(vec!["dependent".to_string(); deps.len()]),
                dependencies: Some(deps.clone()),
            });
        }
        if v.derivative_of.is_some() {
            derivatives.push(md::Unknown {
                index,
                dependencies_kind: Some(vec!["dependent".to_string(); deps.len()]),
                dependencies: Some(deps.clone()),
            });
        }
        let state_or_derivative = v.derivative_of.is_some() || is_state(i);
        if (v.causality == Causality::Output || state_or_derivative)
            && matches!(v.initial, Some(Initial::Approx | Initial::Calculated))
        {
            // During initialization an output, a state or a derivative may depend on its
            // inputs and on every parameter (they fix the initial state).
            initial_unknowns.push(md::Unknown {
                index,
                dependencies: Some(initial_deps()),
                dependencies_kind: None,
            });
        }
        if v.causality == Causality::CalculatedParameter {
            initial_unknowns.push(md::Unknown {
                index,
                dependencies: Some(params.clone()),
                dependencies_kind: None,
            });
        }
    }
    let (start_time, stop_time, tolerance, step) = info.default_experiment;
    Ok(md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: guid.into(),
        description: Some(info.description.into()),
        author: Some(info.author.into()),
        version: Some(info.version.into()),
        license: None,
        generation_tool: Some(format!(
            "knuckle-fmu fmi layer {}",
            env!("CARGO_PKG_VERSION")
        )),
        variable_naming_convention: "flat".into(),
        number_of_event_indicators: 0,
        model_exchange: (!states.is_empty()).then(|| md::ModelExchange {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: M::PROVIDES_DIRECTIONAL_DERIVATIVE,
        }),
        co_simulation: md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: M::PROVIDES_DIRECTIONAL_DERIVATIVE,
        },
        unit_definitions: md::UnitDefinitions { units: used_units },
        type_definitions: md::TypeDefinitions {
            simple_types: enum_types
                .iter()
                .map(|t| md::SimpleType {
                    name: t.name.into(),
                    description: Some(t.description.into()),
                    enumeration: md::EnumerationType {
                        items: t
                            .items
                            .iter()
                            .enumerate()
                            .map(|(k, (n, d))| md::EnumerationItem {
                                name: n.to_string(),
                                value: k as i32 + 1,
                                description: Some(d.to_string()),
                            })
                            .collect(),
                    },
                })
                .collect(),
        },
        log_categories: md::LogCategories {
            categories: CATEGORIES
                .iter()
                .map(|(n, d)| md::Category {
                    name: n.to_string(),
                    description: Some(d.to_string()),
                })
                .collect(),
        },
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(start_time),
            stop_time: Some(stop_time),
            tolerance: Some(tolerance),
            step_size: Some(step),
        }),
        model_variables: md::ModelVariables {
            variables: vars
                .iter()
                .enumerate()
                .map(|(i, v)| scalar(vrs[i], v, &start, derivative_attr(i)))
                .collect(),
        },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::Unknowns { unknowns: outputs }),
            derivatives: (!derivatives.is_empty()).then_some(md::Unknowns {
                unknowns: derivatives,
            }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::Unknowns {
                unknowns: initial_unknowns,
            }),
        },
    })
}

/// The GUID of `M`: SHA-256 of the XML written with an empty GUID, formatted as a UUID.
pub fn guid<M: Model>() -> Result<String, DeclarationError> {
    let md = model_description::<M>("")?;
    let xml = md::write(&md).map_err(|e| DeclarationError(e.to_string()))?;
    let digest = Sha256::digest(xml.as_bytes());
    let h: Vec<String> = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
    let h = h.concat();
    Ok(format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    ))
}

/// The final `modelDescription.xml` text and its GUID.
pub fn describe<M: Model>() -> Result<(String, String), DeclarationError> {
    let guid = guid::<M>()?;
    let md = model_description::<M>(&guid)?;
    let xml = md::write(&md).map_err(|e| DeclarationError(e.to_string()))?;
    Ok((xml, guid))
}
