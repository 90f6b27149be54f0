//! Spec §8.11: every orifice of the plant dissipates (Δp·Q >= 0), and so does the seal friction.
//! The powers at a plant's current state, from its diagnostic evaluation; shared by the
//! closed-loop test (`tests/models/plant_physics.rs`) and the stress campaign
//! (`tests/common/abuse.rs`), which include this file with `#[path]`.

use knuckle::plant::rhs::Eval;
use knuckle::plant::KnuckleCylinder;

/// The power [W] dissipated in each orifice and in the seal friction at the state of `m`
/// (`e` = `m.diagnostics()`), named: compensator, metering orifice, meter-out B→T and A→T,
/// CBV a and b (check + relief paths), the bleeds A1→T and B1→T, friction. Each is >= 0 when
/// no orifice generates power.
pub fn powers(m: &KnuckleCylinder, e: &Eval) -> [(&'static str, f64); 9] {
    let p_s = m.inp.p_s;
    let q_in = e.q_pa + e.q_pb;
    [
        ("compensator (p_s - p_P) Q_in", (p_s - e.p_p) * q_in),
        ("metering (p_P - p_load) Q_in", (e.p_p - e.p_load) * q_in),
        ("meter-out p_B1 Q_BT", m.out.p_b1 * e.q_bt),
        ("meter-out p_A1 Q_AT", m.out.p_a1 * e.q_at),
        (
            "CBV a (p_A1 - p_A2) Q_A12",
            (m.out.p_a1 - m.out.p_a2) * e.q_a12,
        ),
        (
            "CBV b (p_B1 - p_B2) Q_B12",
            (m.out.p_b1 - m.out.p_b2) * e.q_b12,
        ),
        ("bleed p_A1 Q_blA", m.out.p_a1 * e.q_bla),
        ("bleed p_B1 Q_blB", m.out.p_b1 * e.q_blb),
        ("friction F_fr v", e.f_fr * e.v),
    ]
}
