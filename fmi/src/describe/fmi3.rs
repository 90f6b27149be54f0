//! The FMI 3.0 model description of a [`Model`], written from the same derivation as the 2.0
//! one.
//!
//! [`model_description3`] does not read the declarations a second time: it takes the typed 2.0
//! description that [`super::fmi2::declared_description`] derived (and checked) from
//! `Model::info`, `Model::units` and `Model::variables`, and writes it in the 3.0 form, checked
//! against the 3.0 value-reference rules ([`super::rules::check_value_references3`]: unique
//! value references, one independent variable). So the variables, their value references, types, causality,
//! variability, initial, units, start values,
//! ranges and descriptions are the 2.0 ones by construction. What the 3.0 edition adds or
//! spells differently:
//! * `instantiationToken` = the 2.0 GUID (the fingerprint compiled into the binary);
//! * the independent variable `time` (Float64, causality="independent", unit "s" when the model
//!   declares that unit) at value reference `M::variables().len()`;
//! * Real -> `<Float64>`, Integer -> `<Int32>`, Enumeration values as xs:long, a String start
//!   value as `<Start value=.../>`;
//! * `derivative` and the ModelStructure name value references instead of 1-based indices;
//! * the 3.0 capability flags of `<CoSimulation>` and `<ModelExchange>` (see COMMON decision 5);
//! * Output and ContinuousStateDerivative dependencies also list every tunable parameter: FMI
//!   3.0 counts parameters among the knowns at a communication point / in Event Mode, while
//!   fixed ones are "frozen" and not listed. (The models of this project have none, so the
//!   lists are the 2.0 ones.)

use super::fmi2::{guid, DeclarationError};
use crate::model::Model;
use md::fmi3;
use md::{Causality, Variability, VariableKind};
use model_description as md;

/// The name of the independent variable added in the 3.0 edition.
pub const TIME_NAME: &str = "time";

/// The value reference of the independent variable `time` of `M` in the 3.0 edition: one past
/// the last declared variable (aliases, which the 3.0 edition refuses, do not count).
pub fn time_value_reference<M: Model>() -> u32 {
    M::variables()
        .iter()
        .filter(|v| v.alias_of.is_none())
        .count() as u32
}

/// The FMI 3.0 model description of `M` with the given instantiation token.
pub fn model_description3<M: Model>(
    token: &str,
) -> Result<fmi3::ModelDescription, DeclarationError> {
    let md2 = super::fmi2::declared_description::<M>(token)?;
    let time_unit = M::units().into_iter().find(|u| u.name == "s");
    let md3 = from_fmi2(
        &md2,
        time_value_reference::<M>(),
        time_unit,
        M::PROVIDES_DIRECTIONAL_DERIVATIVE,
    );
    super::rules::check_value_references3(&md3).map_err(DeclarationError)?;
    Ok(md3)
}

/// The final FMI 3.0 `modelDescription.xml` text and its instantiation token (= the 2.0 GUID).
pub fn describe3<M: Model>() -> Result<(String, String), DeclarationError> {
    let token = guid::<M>()?;
    let md = model_description3::<M>(&token)?;
    let xml = fmi3::write(&md).map_err(|e| DeclarationError(e.to_string()))?;
    Ok((xml, token))
}

/// Write a 2.0 description in the 3.0 form, adding the independent variable at `time_vr` (with
/// unit `time_unit` when given; added to the unit definitions if no variable uses it yet).
/// `directional` is the model's PROVIDES_DIRECTIONAL_DERIVATIVE (the adjoint derivatives come
/// from the same Jacobian).
pub fn from_fmi2(
    md2: &md::ModelDescription,
    time_vr: u32,
    time_unit: Option<md::Unit>,
    directional: bool,
) -> fmi3::ModelDescription {
    let vars = &md2.model_variables.variables;
    // value reference of the variable at a 1-based 2.0 index
    let vr = |index: u32| vars[index as usize - 1].value_reference;
    let mut variables: Vec<fmi3::Variable> = vars.iter().map(|v| variable(v, &vr)).collect();
    variables.push(fmi3::Variable::Float64(fmi3::Float64 {
        name: TIME_NAME.into(),
        value_reference: time_vr,
        description: Some("Simulation time (the independent variable)".into()),
        causality: Causality::Independent,
        variability: Variability::Continuous,
        initial: None,
        unit: time_unit.as_ref().map(|u| u.name.clone()),
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        start: None,
        derivative: None,
    }));
    let mut units = md2.unit_definitions.clone();
    if let Some(u) = time_unit {
        if !units.units.iter().any(|d| d.name == u.name) {
            units.units.push(u);
        }
    }
    let tunable: Vec<u32> = vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        .map(|v| v.value_reference)
        .collect();
    let unknowns = |list: &Option<md::Unknowns>, with_tunable: bool| -> Vec<fmi3::Unknown> {
        list.iter()
            .flat_map(|l| &l.unknowns)
            .map(|u| {
                let mut deps: Option<Vec<(u32, String)>> = u.dependencies.as_ref().map(|d| {
                    let kinds = u.dependencies_kind.clone();
                    d.iter()
                        .enumerate()
                        .map(|(k, &i)| {
                            let kind = kinds
                                .as_ref()
                                .map(|ks| ks[k].clone())
                                .unwrap_or_else(|| "dependent".into());
                            (vr(i), kind)
                        })
                        .collect()
                });
                if with_tunable {
                    if let Some(d) = deps.as_mut() {
                        for &p in &tunable {
                            if !d.iter().any(|(j, _)| *j == p) {
                                d.push((p, "dependent".into()));
                            }
                        }
                        d.sort_by_key(|(j, _)| *j);
                    }
                }
                fmi3::Unknown {
                    value_reference: vr(u.index),
                    dependencies: deps.as_ref().map(|d| d.iter().map(|(j, _)| *j).collect()),
                    dependencies_kind: match (&deps, &u.dependencies_kind) {
                        (Some(d), Some(_)) => Some(d.iter().map(|(_, k)| k.clone()).collect()),
                        _ => None,
                    },
                }
            })
            .collect()
    };
    let cs = &md2.co_simulation;
    // the 3.0 interface element `$ty` of the 2.0 one `$i`: the common flags, then `$ty`'s own
    macro_rules! interface {
        ($i:expr, $ty:ident { $($f:ident: $e:expr),* $(,)? }) => {
            fmi3::$ty {
                model_identifier: $i.model_identifier.clone(),
                needs_execution_tool: $i.needs_execution_tool,
                can_be_instantiated_only_once_per_process: $i
                    .can_be_instantiated_only_once_per_process,
                can_get_and_set_fmu_state: $i.can_get_and_set_fmu_state,
                can_serialize_fmu_state: $i.can_serialize_fmu_state,
                provides_directional_derivatives: directional,
                provides_adjoint_derivatives: directional,
                provides_per_element_dependencies: false,
                $($f: $e,)*
            }
        };
    }
    fmi3::ModelDescription {
        fmi_version: "3.0".into(),
        model_name: md2.model_name.clone(),
        instantiation_token: md2.guid.clone(),
        description: md2.description.clone(),
        author: md2.author.clone(),
        version: md2.version.clone(),
        license: md2.license.clone(),
        generation_tool: md2.generation_tool.clone(),
        variable_naming_convention: md2.variable_naming_convention.clone(),
        model_exchange: md2.model_exchange.as_ref().map(|me| {
            interface!(
                me,
                ModelExchange {
                    // the 2.0 flag, inverted: the layer does nothing at fmi3CompletedIntegratorStep
                    needs_completed_integrator_step: !me.completed_integrator_step_not_needed,
                    provides_evaluate_discrete_states: false,
                }
            )
        }),
        co_simulation: interface!(
            cs,
            CoSimulation {
                can_handle_variable_communication_step_size: cs
                    .can_handle_variable_communication_step_size,
                max_output_derivative_order: cs.max_output_derivative_order,
                provides_intermediate_update: false,
                might_return_early_from_do_step: false,
                can_return_early_after_intermediate_update: false,
                has_event_mode: false,
                provides_evaluate_discrete_states: false,
            }
        ),
        unit_definitions: units,
        type_definitions: fmi3::TypeDefinitions {
            enumeration_types: md2
                .type_definitions
                .simple_types
                .iter()
                .map(|t| fmi3::EnumerationType {
                    name: t.name.clone(),
                    description: t.description.clone(),
                    items: t.enumeration.items.clone(),
                })
                .collect(),
        },
        // the same categories; their descriptions name the 3.0 status values
        log_categories: md::LogCategories {
            categories: md2
                .log_categories
                .categories
                .iter()
                .map(|c| md::Category {
                    name: c.name.clone(),
                    description: c.description.as_ref().map(|d| d.replace("fmi2", "fmi3")),
                })
                .collect(),
        },
        default_experiment: md2.default_experiment.clone(),
        model_variables: fmi3::ModelVariables { variables },
        model_structure: fmi3::ModelStructure {
            outputs: unknowns(&md2.model_structure.outputs, true),
            continuous_state_derivatives: unknowns(&md2.model_structure.derivatives, true),
            initial_unknowns: unknowns(&md2.model_structure.initial_unknowns, false),
        },
    }
}

/// One 2.0 ScalarVariable as its 3.0 element.
fn variable(v: &md::ScalarVariable, vr: &dyn Fn(u32) -> u32) -> fmi3::Variable {
    // the 3.0 element `$ty` in variant `$variant` with the common attributes of `v`
    macro_rules! element {
        ($variant:ident, $ty:ident { $($f:ident: $e:expr),* $(,)? }) => {
            fmi3::Variable::$variant(fmi3::$ty {
                name: v.name.clone(),
                value_reference: v.value_reference,
                description: v.description.clone(),
                causality: v.causality,
                variability: v.variability,
                initial: v.initial,
                $($f: $e,)*
            })
        };
    }
    match &v.kind {
        VariableKind::Real(r) => element!(
            Float64,
            Float64 {
                unit: r.unit.clone(),
                display_unit: r.display_unit.clone(),
                min: r.min,
                max: r.max,
                nominal: r.nominal,
                start: r.start,
                derivative: r.derivative.map(vr),
            }
        ),
        VariableKind::Integer(i) => element!(
            Int32,
            Int32 {
                min: i.min,
                max: i.max,
                start: i.start,
            }
        ),
        VariableKind::Boolean(b) => element!(Boolean, Boolean { start: b.start }),
        VariableKind::String(s) => element!(
            String,
            StringVariable {
                start: s
                    .start
                    .as_ref()
                    .map(|s| fmi3::StringStart { value: s.clone() }),
            }
        ),
        VariableKind::Enumeration(e) => element!(
            Enumeration,
            Enumeration {
                declared_type: e.declared_type.clone(),
                min: e.min.map(i64::from),
                max: e.max.map(i64::from),
                start: e.start.map(i64::from),
            }
        ),
    }
}
