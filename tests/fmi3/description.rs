//! The FMI 3.0 model description of both models against their FMI 2.0 one: the same variables
//! (name, value reference, causality, variability, initial, unit, display unit, start, min,
//! max, nominal, description; Real -> Float64, Integer -> Int32, Enumeration values as long,
//! String start as `<Start>`), plus the independent variable `time` at VR = number of
//! declared variables; the same Output / derivative / initial-unknown structure with value
//! references in place of 1-based indices; the same GUID as instantiationToken. Both sides are
//! read back from the written XML text, so the writers are checked too.

use fmi::md::{self, fmi3, Causality, VariableKind};
use fmi::Model;
use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;

fn both<M: Model>() -> (md::ModelDescription, fmi3::ModelDescription, String, String) {
    let (xml2, guid) = fmi::describe::<M>().unwrap();
    let (xml3, token) = fmi::describe3::<M>().unwrap();
    assert_eq!(token, guid, "instantiationToken is the 2.0 GUID");
    let md2 = md::read(&xml2).unwrap();
    let md3 = fmi3::read(&xml3).unwrap();
    (md2, md3, xml2, xml3)
}

/// Every attribute of every 2.0 variable is the same in 3.0, in the same order (3.0 adds
/// `time` at the end).
fn same_variables(md2: &md::ModelDescription, md3: &fmi3::ModelDescription) {
    let v2 = &md2.model_variables.variables;
    let v3 = &md3.model_variables.variables;
    assert_eq!(v3.len(), v2.len() + 1, "the 2.0 variables and time");
    for (a, b) in v2.iter().zip(v3) {
        let c = b.common();
        let who = &a.name;
        assert_eq!(c.name, a.name);
        assert_eq!(c.value_reference, a.value_reference, "{who}");
        assert_eq!(c.causality, a.causality, "{who}");
        assert_eq!(c.variability, a.variability, "{who}");
        assert_eq!(c.initial, a.initial, "{who}");
        assert_eq!(c.description, a.description.as_deref(), "{who}");
        match (&a.kind, b) {
            (VariableKind::Real(r), fmi3::Variable::Float64(f)) => {
                assert_eq!(f.unit, r.unit, "{who} unit");
                assert_eq!(f.display_unit, r.display_unit, "{who} displayUnit");
                assert_eq!(
                    f.start.map(f64::to_bits),
                    r.start.map(f64::to_bits),
                    "{who}"
                );
                assert_eq!(f.min.map(f64::to_bits), r.min.map(f64::to_bits), "{who}");
                assert_eq!(f.max.map(f64::to_bits), r.max.map(f64::to_bits), "{who}");
                assert_eq!(f.nominal, r.nominal, "{who} nominal");
                // derivative: a 1-based index in 2.0, the state's value reference in 3.0
                let state2 = r.derivative.map(|i| v2[i as usize - 1].value_reference);
                assert_eq!(f.derivative, state2, "{who} derivative");
            }
            (VariableKind::Integer(i), fmi3::Variable::Int32(j)) => {
                assert_eq!((j.start, j.min, j.max), (i.start, i.min, i.max), "{who}");
            }
            (VariableKind::Boolean(x), fmi3::Variable::Boolean(y)) => {
                assert_eq!(y.start, x.start, "{who}")
            }
            (VariableKind::String(x), fmi3::Variable::String(y)) => {
                assert_eq!(
                    y.start.as_ref().map(|s| &s.value),
                    x.start.as_ref(),
                    "{who}"
                )
            }
            (VariableKind::Enumeration(x), fmi3::Variable::Enumeration(y)) => {
                assert_eq!(y.declared_type, x.declared_type, "{who}");
                assert_eq!(y.start, x.start.map(i64::from), "{who}");
                assert_eq!(y.min, x.min.map(i64::from), "{who}");
                assert_eq!(y.max, x.max.map(i64::from), "{who}");
            }
            (k, t) => panic!("{who}: 2.0 {} became 3.0 {}", k.type_name(), t.type_name()),
        }
    }
    // units, enumeration types, categories, default experiment
    for u in &md2.unit_definitions.units {
        assert!(md3.unit_definitions.units.contains(u), "unit {}", u.name);
    }
    assert_eq!(
        md3.type_definitions.enumeration_types.len(),
        md2.type_definitions.simple_types.len()
    );
    for (t2, t3) in md2
        .type_definitions
        .simple_types
        .iter()
        .zip(&md3.type_definitions.enumeration_types)
    {
        assert_eq!((&t3.name, &t3.description), (&t2.name, &t2.description));
        assert_eq!(t3.items, t2.enumeration.items, "items of {}", t2.name);
    }
    let names = |c: &[md::Category]| c.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&md3.log_categories.categories),
        names(&md2.log_categories.categories)
    );
    assert_eq!(md3.default_experiment, md2.default_experiment);
    assert_eq!(md3.model_name, md2.model_name);
    assert_eq!(md3.description, md2.description);
}

/// The independent variable: last, VR = number of declared variables, unit s, no start.
fn time_variable<M: Model>(md3: &fmi3::ModelDescription) {
    let n = M::variables().len() as u32;
    let t = md3.model_variables.variables.last().unwrap();
    let fmi3::Variable::Float64(t) = t else {
        panic!("time is a {}", t.type_name())
    };
    assert_eq!(t.name, "time");
    assert_eq!(t.value_reference, n);
    assert_eq!(t.causality, Causality::Independent);
    assert_eq!(t.variability, md::Variability::Continuous);
    assert_eq!((t.initial, t.start), (None, None));
    assert_eq!(t.unit.as_deref(), Some("s"));
    assert!(md3.unit_definitions.units.iter().any(|u| u.name == "s"));
    let independent = md3
        .model_variables
        .variables
        .iter()
        .filter(|v| v.common().causality == Causality::Independent)
        .count();
    assert_eq!(independent, 1);
    // value references unique
    let mut vrs: Vec<u32> = md3
        .model_variables
        .variables
        .iter()
        .map(|v| v.value_reference())
        .collect();
    vrs.sort_unstable();
    vrs.dedup();
    assert_eq!(vrs.len(), md3.model_variables.variables.len());
}

/// (value reference, dependencies, kinds) of a 2.0 list, with indices turned into VRs.
type Entry = (u32, Option<Vec<u32>>, Option<Vec<String>>);

fn entries2(md2: &md::ModelDescription, list: &Option<md::Unknowns>) -> Vec<Entry> {
    let vr = |i: u32| md2.model_variables.variables[i as usize - 1].value_reference;
    list.iter()
        .flat_map(|l| &l.unknowns)
        .map(|u| {
            (
                vr(u.index),
                u.dependencies
                    .as_ref()
                    .map(|d| d.iter().map(|&i| vr(i)).collect()),
                u.dependencies_kind.clone(),
            )
        })
        .collect()
}

fn entries3(list: &[fmi3::Unknown]) -> Vec<Entry> {
    list.iter()
        .map(|u| {
            (
                u.value_reference,
                u.dependencies.clone(),
                u.dependencies_kind.clone(),
            )
        })
        .collect()
}

fn same_structure(md2: &md::ModelDescription, md3: &fmi3::ModelDescription) {
    let s2 = &md2.model_structure;
    let s3 = &md3.model_structure;
    assert_eq!(entries3(&s3.outputs), entries2(md2, &s2.outputs), "Output");
    assert_eq!(
        entries3(&s3.continuous_state_derivatives),
        entries2(md2, &s2.derivatives),
        "ContinuousStateDerivative"
    );
    assert_eq!(
        entries3(&s3.initial_unknowns),
        entries2(md2, &s2.initial_unknowns),
        "InitialUnknown"
    );
    // and what the 3.0 rules require of the lists themselves
    let var = |vr: u32| md3.by_value_reference(vr).unwrap().common();
    let outputs: Vec<u32> = md3
        .model_variables
        .variables
        .iter()
        .filter(|v| v.common().causality == Causality::Output)
        .map(|v| v.value_reference())
        .collect();
    let listed: Vec<u32> = s3.outputs.iter().map(|u| u.value_reference).collect();
    assert_eq!(listed, outputs, "every output once, in declaration order");
    for u in s3
        .outputs
        .iter()
        .chain(&s3.continuous_state_derivatives)
        .chain(&s3.initial_unknowns)
    {
        for &d in u.dependencies.iter().flatten() {
            let k = var(d);
            assert_ne!(k.name, "time", "no explicit time dependence is declared");
            assert!(
                matches!(
                    k.causality,
                    Causality::Input | Causality::Parameter | Causality::Output | Causality::Local
                ),
                "{} depends on {}",
                var(u.value_reference).name,
                k.name
            );
        }
    }
    for u in &s3.continuous_state_derivatives {
        let fmi3::Variable::Float64(d) = md3.by_value_reference(u.value_reference).unwrap() else {
            panic!("a derivative that is not Float64")
        };
        assert!(
            d.derivative.is_some(),
            "{} has no derivative attribute",
            d.name
        );
    }
    let mut iu: Vec<u32> = s3
        .initial_unknowns
        .iter()
        .map(|u| u.value_reference)
        .collect();
    let n = iu.len();
    iu.sort_unstable();
    iu.dedup();
    assert_eq!(iu.len(), n, "InitialUnknown has no duplicates");
}

fn check<M: Model>() -> (usize, usize) {
    let (md2, md3, xml2, xml3) = both::<M>();
    same_variables(&md2, &md3);
    time_variable::<M>(&md3);
    same_structure(&md2, &md3);
    // the 3.0 writer is deterministic and reads back to the same description
    assert_eq!(fmi3::write(&md3).unwrap(), xml3);
    assert_eq!(fmi::describe3::<M>().unwrap().0, xml3);
    assert!(xml3.contains("fmiVersion=\"3.0\"") && !xml3.contains("ScalarVariable"));
    assert!(!xml2.contains("instantiationToken"));
    (
        md3.model_variables.variables.len(),
        md3.model_structure.continuous_state_derivatives.len(),
    )
}

#[test]
fn controller_fmi3_description_is_the_fmi2_one_plus_time() {
    let (n, states) = check::<AdaptiveFeedforward>();
    let (_, md3, _, _) = both::<AdaptiveFeedforward>();
    assert_eq!(states, 0);
    assert!(md3.model_exchange.is_none(), "co-simulation only");
    let cs = &md3.co_simulation;
    assert_eq!(cs.model_identifier, "AdaptiveFeedforward");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(!cs.has_event_mode && !cs.provides_intermediate_update);
    assert!(!cs.provides_directional_derivatives && !cs.provides_adjoint_derivatives);
    // law: an enumeration with its start item
    let Some(fmi3::Variable::Enumeration(law)) = md3.variable("law") else {
        panic!("law is not an Enumeration")
    };
    assert_eq!(law.start, Some(4));
    println!("AdaptiveFeedforward: {n} variables in 3.0");
}

#[test]
fn plant_fmi3_description_is_the_fmi2_one_plus_time() {
    let (n, states) = check::<KnuckleCylinder>();
    let (_, md3, _, _) = both::<KnuckleCylinder>();
    assert_eq!(states, 9);
    let me = md3
        .model_exchange
        .as_ref()
        .expect("the plant offers Model Exchange");
    assert_eq!(me.model_identifier, "KnuckleCylinder");
    // as 2.0's completedIntegratorStepNotNeeded="true": no work at fmi3CompletedIntegratorStep
    assert!(!me.needs_completed_integrator_step);
    assert!(me.provides_directional_derivatives && me.provides_adjoint_derivatives);
    assert!(md3.co_simulation.provides_adjoint_derivatives);
    println!("KnuckleCylinder: {n} variables in 3.0");
}

/// A tunable parameter is a known at communication points in FMI 3.0 (fixed ones are
/// "frozen"): the 3.0 edition lists it in every Output and derivative dependency list, but not
/// in InitialUnknown (where 2.0 already lists every parameter).
#[test]
fn a_tunable_parameter_is_listed_among_the_3_0_dependencies() {
    let (xml2, _) = fmi::describe::<KnuckleCylinder>().unwrap();
    let mut md2 = md::read(&xml2).unwrap();
    let p = md2
        .model_variables
        .variables
        .iter_mut()
        .find(|v| v.causality == Causality::Parameter)
        .unwrap();
    p.variability = md::Variability::Tunable;
    let vr = p.value_reference;
    let md3 = fmi::describe::fmi3::from_fmi2(&md2, 92, None, true);
    let s = &md3.model_structure;
    for u in s.outputs.iter().chain(&s.continuous_state_derivatives) {
        let d = u.dependencies.as_ref().unwrap();
        assert!(d.contains(&vr), "{}: {d:?}", u.value_reference);
        assert!(d.windows(2).all(|w| w[0] < w[1]), "sorted");
        assert_eq!(u.dependencies_kind.as_ref().unwrap().len(), d.len());
    }
    let (_, untouched, _, _) = both::<KnuckleCylinder>();
    assert_eq!(
        s.initial_unknowns,
        untouched.model_structure.initial_unknowns
    );
    assert!(untouched.model_structure.outputs.iter().all(|u| !u
        .dependencies
        .as_ref()
        .unwrap()
        .contains(&vr)));
}
