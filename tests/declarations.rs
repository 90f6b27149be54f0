//! The layer's generic declaration checks on both models: every parameter and input has its own
//! getter/setter pair, and every declared range is the accepted range.

use fmi::conformance::{declared_bounds, relation_refusals_name_two_parameters};
use fmi::Model;
use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;

fn setters<M: Model>() {
    if let Err(e) = fmi::conformance::setters_are_independent::<M>() {
        panic!("{}:\n{e}", M::info().model_name);
    }
}

/// Every bound is accepted by the set, a value just beyond it refused, and initialization
/// refuses a bound only for a relation that its message names.
fn bounds<M: Model>() -> Vec<fmi::conformance::BoundOutcome> {
    let name = M::info().model_name;
    let outcomes = declared_bounds::<M>().unwrap_or_else(|e| panic!("{name}:\n{e}"));
    let bad = relation_refusals_name_two_parameters::<M>(&outcomes);
    assert!(bad.is_empty(), "{name}:\n{}", bad.join("\n"));
    let refused: Vec<_> = outcomes.iter().filter(|o| o.refused.is_some()).collect();
    println!(
        "{name}: {} bounds, {} accepted alone, {} refused as a relation",
        outcomes.len(),
        outcomes.len() - refused.len(),
        refused.len()
    );
    for o in &refused {
        println!(
            "  {} {} = {}: {}",
            o.name,
            o.bound,
            o.value,
            o.refused.as_ref().unwrap()
        );
    }
    outcomes
}

/// The number of Real and Integer parameters.
fn numeric_parameters<M: Model>() -> usize {
    M::variables()
        .into_iter()
        .filter(|v| v.causality == fmi::Causality::Parameter)
        .filter(|v| matches!(v.access, fmi::Access::Real(..) | fmi::Access::Integer(..)))
        .count()
}

#[test]
fn controller_setters_are_independent() {
    setters::<AdaptiveFeedforward>();
}

#[test]
fn plant_setters_are_independent() {
    setters::<KnuckleCylinder>();
}

#[test]
fn controller_declared_ranges_are_accepted_ranges() {
    let o = bounds::<AdaptiveFeedforward>();
    // Every Real parameter has both bounds (the Boolean and Enumeration ones need none).
    assert_eq!(o.len(), 2 * numeric_parameters::<AdaptiveFeedforward>());
    // Bounds that need no other parameter are accepted alone.
    for (name, bound) in [("k_e", "min"), ("k_v", "min"), ("u_db_pos", "max")] {
        let b = o
            .iter()
            .find(|b| b.name == name && b.bound == bound)
            .unwrap();
        assert_eq!(b.refused, None, "{name} {bound}");
    }
}

#[test]
fn plant_declared_ranges_are_accepted_ranges() {
    let o = bounds::<KnuckleCylinder>();
    // Every plant parameter (all Real ones and the integer `integrator`) has both bounds.
    let params = numeric_parameters::<KnuckleCylinder>();
    assert_eq!(params, 54);
    assert_eq!(o.len(), 2 * params, "bounds of {params} parameters");
    let alone = o.iter().filter(|b| b.refused.is_none()).count();
    assert!(
        alone * 10 >= o.len() * 8,
        "only {alone} of {} bounds accepted alone",
        o.len()
    );
}
