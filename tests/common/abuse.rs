//! The plant under controllers that misbehave (issue 28): commands that rough controllers
//! produce (bang-bang, random steps and holds, chirps, a saturating high-gain P controller),
//! external force steps in both directions, communication steps of 0.1, 1 and 10 ms, through
//! the C ABI of a packaged plant FMU (either edition: [`CsPlant`]). After every step:
//!
//! * the step answered OK and every output and state derivative is finite;
//! * every pressure (p_A1, p_B1, p_A, p_B) is >= p_min, and one at p_min does not fall further
//!   (its `der(...)` is >= 0: the guard's "no further fall");
//! * a line (p_A1, p_B1) at p_min loses no oil to the tank (meter-out and bleed flows <= 0):
//!   the guard may hold a pressure but must not make the oil that would leave it;
//! * the counterbalance openings are in [0, 1];
//! * the stroke is within the end-stop penetration bound [`Bound`];
//! * no orifice generates power (Δp·Q >= 0 for every orifice and F_fr·v >= 0, the check of the
//!   closed-loop test, `tests/models/support/dissipation.rs`), evaluated on the Rust model set to
//!   the FMU's state; that the Rust model is the FMU is checked on every step (its outputs and
//!   derivatives at that state equal the FMU's bit for bit);
//! * with a Model Exchange probe ([`MeProbe`]): at each state where a pressure sits at p_min,
//!   the same state with that pressure below p_min (as a variable-step solver overshoots it)
//!   gives bitwise the same derivatives and non-state outputs (flows and forces see
//!   max(p, p_min)).
//!
//! [`Report`] counts the steps at p_min and in end-stop contact, so that a suite can assert
//! that the cavitation guard and both end stops were engaged.

use super::{Inst, InstantiateArgs, Vr, MODEL_EXCHANGE, OK};
use fmi::{Model, NoLog};
use knuckle::plant::{KnuckleCylinder, RawInputs};
use std::f64::consts::PI;

#[path = "../models/support/dissipation.rs"]
mod dissipation;

/// The 19 outputs of the plant, in declaration order (the fields of `plant::Outputs`).
pub const OUTPUTS: [&str; 19] = [
    "x", "v", "beta", "omega", "p_A", "p_B", "p_A1", "p_B1", "p_P", "p_load", "F_cyl", "u_s",
    "u_cbv_a", "u_cbv_b", "u_pc", "Q_in", "Q_out", "h_arm", "M_g",
];
/// The 9 states (outputs), in state-vector order.
pub const STATES: [&str; 9] = [
    "x", "omega", "p_A1", "p_B1", "p_A", "p_B", "u_cbv_a", "u_cbv_b", "u_s",
];
const NO: usize = OUTPUTS.len();
const NX: usize = STATES.len();
/// The four pressures: (name, index among the outputs, index among the states).
const PRESSURES: [(&str, usize, usize); 4] =
    [("p_A1", 6, 2), ("p_B1", 7, 3), ("p_A", 4, 4), ("p_B", 5, 5)];

fn o(name: &str) -> usize {
    OUTPUTS.iter().position(|n| *n == name).unwrap()
}

/// A co-simulation instance of the plant FMU, of either edition, as the campaign drives it.
pub trait CsPlant {
    fn vr(&self, name: &str) -> Vr;
    fn set(&self, vrs: &[Vr], v: &[f64]) -> Result<(), String>;
    fn step(&self, t: f64, h: f64) -> Result<(), String>;
    fn get(&self, vrs: &[Vr]) -> Result<Vec<f64>, String>;
}

impl CsPlant for Inst {
    fn vr(&self, name: &str) -> Vr {
        self.fmu.vr(name)
    }
    fn set(&self, vrs: &[Vr], v: &[f64]) -> Result<(), String> {
        status(self.set_real(vrs, v), "fmi2SetReal", || self.messages())
    }
    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        status(self.do_step(t, h), "fmi2DoStep", || self.messages())
    }
    fn get(&self, vrs: &[Vr]) -> Result<Vec<f64>, String> {
        let (s, v) = self.get_real(vrs);
        status(s, "fmi2GetReal", || self.messages()).map(|_| v)
    }
}

impl CsPlant for super::fmi3::Inst3 {
    fn vr(&self, name: &str) -> Vr {
        self.fmu.vr(name)
    }
    fn set(&self, vrs: &[Vr], v: &[f64]) -> Result<(), String> {
        status(self.set_f64(vrs, v), "fmi3SetFloat64", || self.messages())
    }
    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        status(self.do_step(t, h), "fmi3DoStep", || self.messages())
    }
    fn get(&self, vrs: &[Vr]) -> Result<Vec<f64>, String> {
        let (s, v) = self.get_f64(vrs);
        status(s, "fmi3GetFloat64", || self.messages()).map(|_| v)
    }
}

fn status<L: std::fmt::Debug>(s: i32, func: &str, log: impl Fn() -> L) -> Result<(), String> {
    if s == OK {
        Ok(())
    } else {
        Err(format!("{func} answered status {s}; log: {:?}", log()))
    }
}

// ---------------------------------------------------------------------------------------------
// Commands and loads

/// What a misbehaving controller sends as the spool command `u`.
#[derive(Debug, Clone)]
pub enum Command {
    /// u = sign(sin(2π f t)): ±1 at `f` Hz.
    BangBang(f64),
    /// Piecewise constant (t from, u), e.g. random steps and holds ([`Command::random_steps`]).
    Schedule(Vec<(f64, f64)>),
    /// u = sin(2π (f0 t + (f1 − f0) t² / (2 t1))): a linear chirp from f0 to f1 Hz over t1 s.
    Chirp { f0: f64, f1: f64, t1: f64 },
    /// u = kp (x_ref − x), not saturated by the controller (the plant clips it to [-1, 1]),
    /// with a piecewise constant reference (t from, x_ref), possibly beyond the stroke.
    HighGainP { kp: f64, refs: Vec<(f64, f64)> },
}

impl Command {
    /// Random steps: levels uniform in [-amp, amp] (beyond ±1 when amp > 1: the plant clips
    /// them), held for times uniform in [hold_min, hold_max].
    pub fn random_steps(seed: u64, t_end: f64, (hold_min, hold_max): (f64, f64), amp: f64) -> Self {
        let mut rng = super::rng::Rng::new(seed);
        let mut s = Vec::new();
        let mut t = 0.0;
        while t < t_end {
            s.push((t, amp * rng.signed()));
            t += hold_min + (hold_max - hold_min) * rng.unit();
        }
        Command::Schedule(s)
    }

    fn u(&self, t: f64, x: f64) -> f64 {
        match self {
            Command::BangBang(f) => {
                if (2.0 * PI * f * t).sin() >= 0.0 {
                    1.0
                } else {
                    -1.0
                }
            }
            Command::Schedule(s) => at(s, t),
            Command::Chirp { f0, f1, t1 } => {
                (2.0 * PI * (f0 * t + (f1 - f0) * t * t / (2.0 * t1))).sin()
            }
            Command::HighGainP { kp, refs } => kp * (at(refs, t) - x),
        }
    }
}

/// The value of a piecewise constant schedule (t from, value) at `t` (0 before the first).
fn at(s: &[(f64, f64)], t: f64) -> f64 {
    s.iter().rev().find(|(t0, _)| *t0 <= t).map_or(0.0, |p| p.1)
}

/// One run of the campaign.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub cmd: Command,
    /// F_ext [N], piecewise constant (t from, F_ext).
    pub force: Vec<(f64, f64)>,
    /// Communication step [s].
    pub h: f64,
    pub t_end: f64,
    /// Plant parameters set before initialization (the Rust model gets the same).
    pub params: Vec<(&'static str, f64)>,
}

impl Case {
    pub fn new(name: &str, cmd: Command, h: f64, t_end: f64) -> Case {
        Case {
            name: name.to_string(),
            cmd,
            force: Vec::new(),
            h,
            t_end,
            params: Vec::new(),
        }
    }
    pub fn force(mut self, f: &[(f64, f64)]) -> Case {
        self.force = f.to_vec();
        self
    }
    pub fn param(mut self, name: &'static str, v: f64) -> Case {
        self.params.push((name, v));
        self
    }
}

// ---------------------------------------------------------------------------------------------
// The end-stop penetration bound

/// The end-stop penetration bound. The end stops are one-sided penalty springs with a damper
/// that only resists motion into the stop (spec §4.3: F_es = −k_es δ − c_es ẋ while moving in,
/// δ the penetration). The damper only takes energy out, so the energy balance of the boom
/// (kinetic energy ½ I_K ω², the cylinder force doing work along x, dx = h dβ) from the last
/// communication point before the contact, at a gap g from the stop with kinetic energy E, to
/// the deepest point gives ½ k_es δ² <= E + F (g + δ), with F the largest force that pushes
/// the rod towards the stop meanwhile:
///
///   δ <= F/k_es + sqrt((F/k_es)² + 2 (E + F g)/k_es).
///
/// Into the retracted stop (x < 0) F = p_B A_a − p_min A + |F_ext| + |M_g|/h + F_c, into the
/// extended one (x > s) F = p_A A − p_min A_a + |F_ext| + |M_g|/h + F_c: the driving chamber at
/// its highest pressure, the other at p_min, the external force, the gravity force and the
/// Coulomb friction (which pushes into the stop on a rebound), each the largest seen over the
/// contact (the last communication point before it included). The pressures are sampled at the
/// communication points only, so this is the bound at those points. At the deepest points of the
/// campaign it is 9-31 mm (twice the static part F/k_es, the load of a suddenly applied force,
/// and more; 200 bar on the annulus alone is 3.9 mm static); the rod reaches at most 51 % of it.
/// Without an end stop it goes on until the chamber's volume floor or the linkage stops it,
/// beyond the bound.
#[derive(Debug, Clone, Copy, Default)]
pub struct Bound {
    k_es: f64,
    i_k: f64,
    a: f64,
    a_a: f64,
    p_min: f64,
    f_c: f64,
    stroke: f64,
    // over the current contact, from the last communication point before it
    p_a: f64,
    p_b: f64,
    g: f64,
    f_ext: f64,
    e0: f64,
    gap_lower: f64,
    gap_upper: f64,
}

impl Bound {
    /// Take the outputs after a step whose F_ext was `f`.
    fn observe(&mut self, out: &[f64], f: f64) {
        let x = out[o("x")];
        let g = (out[o("M_g")] / out[o("h_arm")]).abs();
        if (0.0..=self.stroke).contains(&x) {
            // out of contact: a contact would start from here
            let w = out[o("omega")];
            (self.p_a, self.p_b, self.g, self.f_ext) = (out[o("p_A")], out[o("p_B")], g, f.abs());
            self.e0 = 0.5 * self.i_k * w * w;
            (self.gap_lower, self.gap_upper) = (x, self.stroke - x);
        } else {
            self.p_a = self.p_a.max(out[o("p_A")]);
            self.p_b = self.p_b.max(out[o("p_B")]);
            self.g = self.g.max(g);
            self.f_ext = self.f_ext.max(f.abs());
        }
    }
    fn delta(&self, f: f64, gap: f64) -> f64 {
        let s = f / self.k_es;
        s + (s * s + 2.0 * (self.e0 + f * gap) / self.k_es).sqrt()
    }
    /// The bound on the penetration of the retracted stop (x >= −this) [m].
    pub fn lower(&self) -> f64 {
        let f = self.p_b * self.a_a - self.p_min * self.a + self.f_ext + self.g + self.f_c;
        self.delta(f, self.gap_lower)
    }
    /// The bound on the penetration of the extended stop (x <= s + this) [m].
    pub fn upper(&self) -> f64 {
        let f = self.p_a * self.a - self.p_min * self.a_a + self.f_ext + self.g + self.f_c;
        self.delta(f, self.gap_upper)
    }
}

// ---------------------------------------------------------------------------------------------
// The Model Exchange probe

/// A Model Exchange instance of the 2.0 plant (same parameters as the case) that evaluates the
/// right-hand side at given states.
pub struct MeProbe {
    i: Inst,
    states: Vec<Vr>,
    ders: Vec<Vr>,
    outs: Vec<Vr>,
    inputs: [Vr; 2],
}

impl MeProbe {
    pub fn new(params: &[(&str, f64)]) -> MeProbe {
        let fmu = super::plant();
        let mut a = InstantiateArgs::new(fmu, "probe");
        a.fmu_type = MODEL_EXCHANGE;
        let i = Inst::try_new(fmu, &a).expect("ME instantiation");
        i.init(params);
        let mut e = super::EventInfo::default();
        i.ok(
            unsafe { (fmu.api.new_discrete_states)(i.c, &mut e) },
            "fmi2NewDiscreteStates",
        );
        i.ok(
            unsafe { (fmu.api.enter_continuous_time_mode)(i.c) },
            "fmi2EnterContinuousTimeMode",
        );
        MeProbe {
            states: STATES.iter().map(|n| fmu.vr(n)).collect(),
            ders: STATES
                .iter()
                .map(|n| fmu.vr(&format!("der({n})")))
                .collect(),
            outs: OUTPUTS.iter().map(|n| fmu.vr(n)).collect(),
            inputs: [fmu.vr("u"), fmu.vr("F_ext")],
            i,
        }
    }

    /// (derivatives, outputs) at state `y` and inputs (u, F_ext).
    fn eval(&self, y: &[f64; NX], u: f64, f: f64) -> (Vec<f64>, Vec<f64>) {
        let i = &self.i;
        i.ok(i.set_real(&self.inputs, &[u, f]), "fmi2SetReal(u, F_ext)");
        let s = unsafe { (i.fmu.api.set_continuous_states)(i.c, y.as_ptr(), NX) };
        i.ok(s, "fmi2SetContinuousStates");
        let mut dx = [f64::NAN; NX];
        let s = unsafe { (i.fmu.api.get_derivatives)(i.c, dx.as_mut_ptr(), NX) };
        i.ok(s, "fmi2GetDerivatives");
        let (s, out) = i.get_real(&self.outs);
        i.ok(s, "fmi2GetReal(outputs)");
        let (s, der) = i.get_real(&self.ders);
        i.ok(s, "fmi2GetReal(der)");
        assert_eq!(bits(&dx), bits(&der), "fmi2GetDerivatives against der(...)");
        // the states are outputs: drop them, the rest depends on the state through the guard
        let rest = out
            .iter()
            .zip(OUTPUTS)
            .filter(|(_, n)| !STATES.contains(n))
            .map(|(v, _)| *v)
            .collect();
        (der, rest)
    }

    /// At state `y` with the pressures `low` (state indices) at p_min: the same state with those
    /// pressures `dp` below p_min gives bitwise the same derivatives and non-state outputs.
    fn check(&self, y: &[f64; NX], low: &[usize], dp: f64, u: f64, f: f64) -> Result<(), String> {
        let at = self.eval(y, u, f);
        let mut y2 = *y;
        for &k in low {
            y2[k] -= dp;
        }
        let below = self.eval(&y2, u, f);
        if bits(&at.0) != bits(&below.0) || bits(&at.1) != bits(&below.1) {
            return Err(format!(
                "pressures {:?} {dp} Pa below p_min change the right-hand side: der {:?} -> {:?}, \
                 outputs {:?} -> {:?}",
                low.iter().map(|&k| STATES[k]).collect::<Vec<_>>(),
                at.0,
                below.0,
                at.1,
                below.1
            ));
        }
        Ok(())
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

// ---------------------------------------------------------------------------------------------
// The run

/// What one run saw.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub steps: usize,
    /// Steps after which at least one pressure was at p_min.
    pub at_p_min: usize,
    /// ... per pressure (p_A1, p_B1, p_A, p_B).
    pub at_p_min_each: [usize; 4],
    /// Steps after which the rod was in the retracted (x < 0) or extended (x > s) stop.
    pub contact_lower: usize,
    pub contact_upper: usize,
    /// Deepest penetrations and the bounds they were checked against (at their step) [m].
    pub pen_lower: f64,
    pub pen_upper: f64,
    pub bound_lower: f64,
    pub bound_upper: f64,
    /// The largest penetration / bound over the contact steps.
    pub worst_ratio: f64,
    /// Steps whose command was beyond ±1 (clipped by the plant).
    pub clipped: usize,
    /// States probed through Model Exchange.
    pub probes: usize,
    /// Highest pressure seen [Pa].
    pub p_max: f64,
    /// The outputs after every step, as bits.
    pub rows: Vec<Vec<u64>>,
}

/// A Rust model with the case's parameters, initialized.
fn twin(params: &[(&str, f64)]) -> KnuckleCylinder {
    let mut m = KnuckleCylinder::default();
    for &(name, v) in params {
        match name {
            "x0" => m.p.x0 = v,
            "p_min" => m.p.p_min = v,
            "p_hold0" => m.p.p_hold0 = v,
            _ => panic!("the campaign's Rust model does not know parameter {name}"),
        }
    }
    m.initialize(0.0, &mut NoLog).unwrap();
    m
}

/// Run `case` on the initialized instance `p` (parameters `case.params`), checking every step;
/// `probe`: also probe the states at p_min through Model Exchange. Returns what it saw, or the
/// first violation.
pub fn run<P: CsPlant>(p: &P, case: &Case, probe: Option<&MeProbe>) -> Result<Report, String> {
    let who = |t: f64| format!("{} at t = {t:.4} s", case.name);
    let outs: Vec<Vr> = OUTPUTS.iter().map(|n| p.vr(n)).collect();
    let ders: Vec<Vr> = STATES.iter().map(|n| p.vr(&format!("der({n})"))).collect();
    let mut all = outs.clone();
    all.extend(&ders);
    let inputs = [p.vr("u"), p.vr("F_ext")];
    let par = |n: &str| p.get(&[p.vr(n)]).map(|v| v[0]);
    let p_min = par("p_min")?;
    let stroke = par("stroke")?;
    let p_s = par("p_s")?;
    let mut bound = Bound {
        k_es: par("k_es")?,
        i_k: par("I_K")?,
        a: par("A")?,
        a_a: par("A_a")?,
        p_min,
        f_c: par("F_c")?,
        stroke,
        ..Bound::default()
    };
    bound.observe(&p.get(&outs)?, at(&case.force, 0.0));
    let mut m = twin(&case.params);
    let mut r = Report {
        p_max: f64::MIN,
        ..Report::default()
    };
    let n = (case.t_end / case.h).round() as usize;
    let mut x = p.get(&[p.vr("x")])?[0];
    for k in 0..n {
        let t = k as f64 * case.h;
        let u = case.cmd.u(t, x);
        let f = at(&case.force, t);
        if u.abs() > 1.0 {
            r.clipped += 1;
        }
        p.set(&inputs, &[u, f])
            .map_err(|e| format!("{}: {e}", who(t)))?;
        p.step(t, case.h).map_err(|e| format!("{}: {e}", who(t)))?;
        let t1 = (k + 1) as f64 * case.h;
        let v = p.get(&all).map_err(|e| format!("{}: {e}", who(t1)))?;
        let (out, der) = v.split_at(NO);
        r.steps += 1;
        r.rows.push(bits(out));
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            let name = OUTPUTS
                .get(i)
                .map_or_else(|| format!("der({})", STATES[i - NO]), |n| n.to_string());
            return Err(format!("{}: {name} = {} is not finite", who(t1), v[i]));
        }
        // pressures: >= p_min, and no further fall at p_min
        let mut low = Vec::new();
        for (j, &(name, io, ix)) in PRESSURES.iter().enumerate() {
            let pr = out[io];
            r.p_max = r.p_max.max(pr);
            if pr < p_min {
                return Err(format!(
                    "{}: {name} = {pr} Pa < p_min = {p_min} Pa",
                    who(t1)
                ));
            }
            if pr == p_min {
                r.at_p_min_each[j] += 1;
                low.push(ix);
                if der[ix] < 0.0 {
                    return Err(format!(
                        "{}: {name} at p_min falls further: der({name}) = {} Pa/s",
                        who(t1),
                        der[ix]
                    ));
                }
            }
        }
        if !low.is_empty() {
            r.at_p_min += 1;
        }
        for name in ["u_cbv_a", "u_cbv_b"] {
            let ua = out[o(name)];
            if !(0.0..=1.0).contains(&ua) {
                return Err(format!("{}: {name} = {ua} is outside [0, 1]", who(t1)));
            }
        }
        // end stops
        bound.observe(out, f);
        x = out[o("x")];
        if x < 0.0 {
            r.contact_lower += 1;
            r.worst_ratio = r.worst_ratio.max(-x / bound.lower());
            if -x > r.pen_lower {
                (r.pen_lower, r.bound_lower) = (-x, bound.lower());
            }
            if -x > bound.lower() {
                return Err(format!(
                    "{}: x = {x} m penetrates the retracted stop deeper than the bound {} m",
                    who(t1),
                    bound.lower()
                ));
            }
        } else if x > stroke {
            r.contact_upper += 1;
            r.worst_ratio = r.worst_ratio.max((x - stroke) / bound.upper());
            if x - stroke > r.pen_upper {
                (r.pen_upper, r.bound_upper) = (x - stroke, bound.upper());
            }
            if x - stroke > bound.upper() {
                return Err(format!(
                    "{}: x = {x} m penetrates the extended stop (s = {stroke} m) deeper than the \
                     bound {} m",
                    who(t1),
                    bound.upper()
                ));
            }
        }
        // the Rust model at the FMU's state: the same outputs and derivatives, and dissipation
        let mut y = [0.0; NX];
        for (k, n) in STATES.iter().enumerate() {
            y[k] = out[o(n)];
        }
        m.inp = RawInputs {
            u,
            p_s,
            f_ext: f,
            m_ext: 0.0,
        };
        m.set_state(y);
        let mo = m.out;
        let mine = [
            mo.x, mo.v, mo.beta, mo.omega, mo.p_a2, mo.p_b2, mo.p_a1, mo.p_b1, mo.p_p, mo.p_load,
            mo.f_cyl, mo.u_s, mo.u_a, mo.u_b, mo.u_pc, mo.q_in, mo.q_out, mo.h, mo.m_g,
        ];
        let md = m.der;
        let my_der = [
            md.x, md.omega, md.p_a1, md.p_b1, md.p_a2, md.p_b2, md.u_a, md.u_b, md.u_s,
        ];
        if bits(&mine) != bits(out) || bits(&my_der) != bits(der) {
            return Err(format!(
                "{}: the Rust model at the FMU's state differs from the FMU: outputs {mine:?} vs \
                 {out:?}, derivatives {my_der:?} vs {der:?}",
                who(t1)
            ));
        }
        let e = m.diagnostics();
        for (name, pw) in dissipation::powers(&m, &e) {
            if pw < 0.0 {
                return Err(format!("{}: {name} generates power: {pw} W", who(t1)));
            }
        }
        // A line held at p_min loses no oil to the tank: the guard keeps a pressure from falling
        // but must not create the oil that would then leave through the meter-out or the bleed.
        for (name, io, q) in [("p_A1", 6, e.q_at + e.q_bla), ("p_B1", 7, e.q_bt + e.q_blb)] {
            if out[io] == p_min && q > 0.0 {
                return Err(format!(
                    "{}: {name} is held at p_min = {p_min} Pa while {q} m3/s flow from it to the \
                     tank",
                    who(t1)
                ));
            }
        }
        if let (Some(pr), false) = (probe, low.is_empty()) {
            pr.check(&y, &low, 1e4, u, f)
                .map_err(|e| format!("{}: {e}", who(t1)))?;
            r.probes += 1;
        }
    }
    Ok(r)
}

/// The campaign: every command kind, loads in both directions (±20 kN, overrunning ±80 kN,
/// and loads beyond what the counterbalance valves hold, which yield through their relief into
/// a stop), communication steps of 0.1, 1 and 10 ms, starts near either stop.
pub fn campaign() -> Vec<Case> {
    const KN: f64 = 1e3;
    // Force steps in both directions: ±20 kN, then overrunning ±80 kN.
    let both_ways = vec![
        (0.0, 0.0),
        (1.0, 20.0 * KN),
        (2.5, -20.0 * KN),
        (4.0, 80.0 * KN),
        (5.5, -80.0 * KN),
        (7.0, 0.0),
    ];
    let loads: [(&str, Vec<(f64, f64)>); 4] = [
        ("", vec![]),
        (", F_ext steps +-20/80 kN", both_ways.clone()),
        (", F_ext -20 kN", vec![(0.0, -20.0 * KN)]),
        (", F_ext +20 kN", vec![(0.0, 20.0 * KN)]),
    ];
    let tag = |h: f64| format!("h {} ms", h * 1e3);
    let mut cases = Vec::new();
    // bang-bang +-1 at 0.5-20 Hz
    for (k, (f, h)) in [
        (0.5, 1e-3),
        (1.0, 1e-2),
        (2.0, 1e-3),
        (2.0, 1e-4),
        (5.0, 1e-3),
        (5.0, 1e-2),
        (10.0, 1e-3),
        (20.0, 1e-4),
        (20.0, 1e-3),
    ]
    .into_iter()
    .enumerate()
    {
        let (name, force) = &loads[k % loads.len()];
        let t_end = if h < 1e-3 { 3.0 } else { 8.0 };
        cases.push(
            Case::new(
                &format!("bang-bang {f} Hz, {}{name}", tag(h)),
                Command::BangBang(f),
                h,
                t_end,
            )
            .force(force),
        );
    }
    // random steps and holds, some beyond +-1
    for (k, (holds, amp, h)) in [
        ((0.02, 0.5), 1.0, 1e-3),
        ((0.01, 0.2), 1.5, 1e-2),
        ((1e-3, 0.05), 1.0, 1e-4),
        ((0.05, 1.0), 2.0, 1e-3),
    ]
    .into_iter()
    .enumerate()
    {
        let (name, force) = &loads[(k + 1) % loads.len()];
        let t_end = if h < 1e-3 { 3.0 } else { 10.0 };
        cases.push(
            Case::new(
                &format!(
                    "random steps {}-{} ms |u| <= {amp}, {}{name}",
                    holds.0 * 1e3,
                    holds.1 * 1e3,
                    tag(h)
                ),
                Command::random_steps(28 + k as u64, t_end, holds, amp),
                h,
                t_end,
            )
            .force(force),
        );
    }
    // chirps up and down
    for (k, (f0, f1, h)) in [(0.5, 20.0, 1e-3), (20.0, 0.5, 1e-2), (0.5, 20.0, 1e-4)]
        .into_iter()
        .enumerate()
    {
        let (name, force) = &loads[(k + 1) % loads.len()];
        let t1 = if h < 1e-3 { 3.0 } else { 8.0 };
        cases.push(
            Case::new(
                &format!("chirp {f0}-{f1} Hz, {}{name}", tag(h)),
                Command::Chirp { f0, f1, t1 },
                h,
                t1,
            )
            .force(force),
        );
    }
    // A saturating high-gain P controller (kp = 300 1/m: u = +-1 beyond 3.3 mm of error, and
    // up to +-200 sent) with references beyond both stops, from near the extended stop.
    let beyond = vec![(0.0, 0.65), (2.5, -0.05), (14.0, 0.65)];
    let p_load = vec![(0.0, 0.0), (1.5, 80.0 * KN), (5.0, -80.0 * KN), (9.0, 0.0)];
    for h in [1e-4, 1e-3, 1e-2] {
        let t_end = if h < 1e-3 { 3.0 } else { 18.0 };
        cases.push(
            Case::new(
                &format!("high-gain P beyond the stops, {}", tag(h)),
                Command::HighGainP {
                    kp: 300.0,
                    refs: beyond.clone(),
                },
                h,
                t_end,
            )
            .param("x0", 0.55)
            .force(&p_load),
        );
    }
    // Loads beyond what the counterbalance valves hold (p_cr = 200 bar): +300 kN pulls the rod
    // out (rod side above p_cr), -400 kN pushes it in (piston side above p_cr); the cylinder
    // yields through the relief into the stop, the other chamber cavitates. Random commands.
    for (k, (f, x0, h)) in [
        (300.0 * KN, 0.45, 1e-3),
        (-400.0 * KN, 0.15, 1e-3),
        (300.0 * KN, 0.45, 1e-2),
    ]
    .into_iter()
    .enumerate()
    {
        cases.push(
            Case::new(
                &format!(
                    "F_ext {} kN beyond the CBV setting, random steps, {}",
                    f / KN,
                    tag(h)
                ),
                Command::random_steps(40 + k as u64, 10.0, (0.05, 0.5), 1.0),
                h,
                10.0,
            )
            .param("x0", x0)
            .force(&[(0.0, 0.0), (0.5, f)]),
        );
    }
    // A negative p_min (vapour pressure in gauge terms, -0.9 bar): the same guard one level down.
    cases.push(
        Case::new(
            "bang-bang 5 Hz, p_min = -0.9 bar, h 1 ms, F_ext -20 kN",
            Command::BangBang(5.0),
            1e-3,
            5.0,
        )
        .param("p_min", -0.9e5)
        .force(&[(0.0, -20.0 * KN)]),
    );
    cases
}
