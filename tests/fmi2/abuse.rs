//! The plant under controllers that misbehave, through the FMI 2.0 C ABI of the packaged FMU:
//! the campaign of `tests/common/abuse.rs` (bang-bang, random steps, chirps, a saturating
//! high-gain P controller; F_ext steps in both directions up to ±80 kN; communication steps of
//! 0.1, 1 and 10 ms), every step checked, the states at p_min probed through Model Exchange.
//! It must engage the cavitation guard and both end stops, and fails when a part of the guard
//! or an end stop is removed (docs/src/operating-envelope.md, "How it is tested").

use crate::common;

use common::abuse::{campaign, run, MeProbe, Report};
use common::{plant, Inst};

#[test]
fn the_plant_under_controllers_that_misbehave() {
    let mut total = Report::default();
    let mut lines = Vec::new();
    for case in campaign() {
        let i = Inst::initialized(plant(), "abuse", &case.params);
        let probe = MeProbe::new(&case.params);
        let r = run(&i, &case, Some(&probe)).unwrap_or_else(|e| panic!("{e}"));
        lines.push(format!(
            "{:55} {:6} steps, at p_min {:6} [p_A1 {} p_B1 {} p_A {} p_B {}], contact {} / {}, \
             penetration {:.2} / {:.2} mm (bounds {:.2} / {:.2} mm, worst {:.0} %), clipped {}, p_max {:.0} bar",
            case.name,
            r.steps,
            r.at_p_min,
            r.at_p_min_each[0],
            r.at_p_min_each[1],
            r.at_p_min_each[2],
            r.at_p_min_each[3],
            r.contact_lower,
            r.contact_upper,
            1e3 * r.pen_lower,
            1e3 * r.pen_upper,
            1e3 * r.bound_lower,
            1e3 * r.bound_upper,
            100.0 * r.worst_ratio,
            r.clipped,
            r.p_max / 1e5
        ));
        total.steps += r.steps;
        total.at_p_min += r.at_p_min;
        for k in 0..4 {
            total.at_p_min_each[k] += r.at_p_min_each[k];
        }
        total.contact_lower += r.contact_lower;
        total.contact_upper += r.contact_upper;
        total.clipped += r.clipped;
        total.probes += r.probes;
        total.worst_ratio = total.worst_ratio.max(r.worst_ratio);
    }
    for l in &lines {
        println!("{l}");
    }
    let t = &total;
    println!(
        "total {} steps: {} at p_min {:?}, {} in the retracted and {} in the extended stop, {} \
         commands clipped, {} states probed through Model Exchange, deepest penetration {:.0} % of \
         its bound",
        t.steps,
        t.at_p_min,
        t.at_p_min_each,
        t.contact_lower,
        t.contact_upper,
        t.clipped,
        t.probes,
        100.0 * t.worst_ratio
    );
    // The guard and both stops were engaged: every pressure sat at p_min in some steps, and
    // the rod was in either stop for some steps.
    for (k, name) in ["p_A1", "p_B1", "p_A", "p_B"].iter().enumerate() {
        assert!(
            t.at_p_min_each[k] >= 100,
            "{name} was at p_min in only {} steps: the campaign does not engage the guard there",
            t.at_p_min_each[k]
        );
    }
    assert!(t.at_p_min >= 5000, "only {} steps at p_min", t.at_p_min);
    assert_eq!(t.probes, t.at_p_min);
    assert!(
        t.contact_lower >= 1000 && t.contact_upper >= 1000,
        "end-stop contact in only {} / {} steps",
        t.contact_lower,
        t.contact_upper
    );
    assert!(t.clipped >= 1000, "only {} commands beyond +-1", t.clipped);
}

/// A cavitation floor above the tank pressure is refused: with p_min = +2 bar the guard held a
/// line at 2 bar while its meter-out and bleed still drained it to the tank (oil made from
/// nothing; the campaign's check "a line held at p_min loses no oil to the tank" found it).
#[test]
fn a_cavitation_floor_above_the_tank_pressure_is_refused() {
    let i = Inst::new(plant(), "p_min");
    i.ok(i.setup(0.0, None), "fmi2SetupExperiment");
    let s = i.set_real(&[plant().vr("p_min")], &[2e5]);
    i.expect(s, common::ERROR, "fmi2SetReal", &["p_min", "maximum 0"]);
    // the tank pressure itself and below it (a vapour pressure in gauge terms) are fine
    for p_min in [0.0, -0.9e5] {
        Inst::initialized(plant(), "p_min", &[("p_min", p_min)]);
    }
}
