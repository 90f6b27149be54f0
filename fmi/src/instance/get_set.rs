//! Get and Set: the lookup of value references (with the edition's type names in messages),
//! reading values (from the preview in Initialization Mode, from the current model otherwise),
//! setting them after checking every one (type, causality and variability in the current
//! state, finiteness, ranges), and the allocation-free paths of fmi2GetReal/fmi2SetReal (and
//! fmi3GetFloat64/fmi3SetFloat64, which also read `time`).

use super::common::{Instance, Status};
use crate::model::{Access, Model, Phase, Var};
use crate::sequence::{Edition, Func, MachineState};

/// A value for a Set call, checked against the declaration before anything is changed.
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    /// FMI 3.0 fmi3SetInt64: the value of an Enumeration variable.
    Int64(i64),
    Boolean(bool),
    String(&'a str),
}

/// A value read by a Get call.
pub enum Got {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// The type family a Get/Set call addresses. FMI 2.0: Enumeration goes through Integer.
/// FMI 3.0: Real is Float64, Integer is Int32, Enumeration goes through `Int64`, and the typed
/// functions of types no variable has (Float32, Int8, ..., Binary) address `Other(type name)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
    /// FMI 3.0 only: Enumeration variables.
    Int64,
    /// FMI 3.0 only: a type that no variable of this layer has.
    Other(&'static str),
}

impl Kind {
    /// The name of the type family in `edition`'s messages.
    fn name(self, edition: &Edition) -> &'static str {
        match self {
            Kind::Real => edition.real,
            Kind::Integer => edition.integer,
            Kind::Boolean => "Boolean",
            Kind::String => "String",
            Kind::Int64 => "Int64",
            Kind::Other(n) => n,
        }
    }
    fn matches<M>(self, a: &Access<M>, edition: &Edition) -> bool {
        match (self, a) {
            (Kind::Real, Access::Real(..))
            | (Kind::Integer, Access::Integer(..))
            | (Kind::Boolean, Access::Boolean(..))
            | (Kind::String, Access::String(..)) => true,
            (Kind::Integer, Access::Enumeration(..)) => !edition.enumerations_as_int64,
            (Kind::Int64, Access::Enumeration(..)) => edition.enumerations_as_int64,
            _ => false,
        }
    }
}

/// The type name of a variable in `edition`'s messages.
fn type_name<M>(v: &Var<M>, edition: &Edition) -> &'static str {
    match v.access {
        Access::Real(..) => edition.real,
        Access::Integer(..) => edition.integer,
        Access::Boolean(..) => "Boolean",
        Access::Enumeration(..) => edition.enumeration,
        Access::String(..) => "String",
    }
}

impl<M: Model> Instance<M> {
    fn lookup(&mut self, func: &str, vr: u32, kind: Kind) -> Result<usize, Status> {
        let i = vr as usize;
        if Some(vr) == self.time_vr() {
            // Get of Float64 `time` is answered before any lookup, so this is a Set or a Get of
            // another type.
            let msg = if kind == Kind::Real {
                format!("value reference {vr} (time) is the independent variable; it cannot be set")
            } else {
                format!(
                    "value reference {vr} (time) is a Float64 variable, not {}",
                    kind.name(self.edition)
                )
            };
            return Err(self.fail(func, &msg));
        }
        let edition = self.edition;
        match self.vars.get(i) {
            None => Err(self.fail(func, &format!("unknown value reference {vr}"))),
            Some(v) if !kind.matches(&v.access, edition) => {
                let msg = format!(
                    "value reference {vr} ({}) is a {} variable, not {}",
                    v.name,
                    type_name(v, edition),
                    kind.name(edition)
                );
                Err(self.fail(func, &msg))
            }
            Some(_) => Ok(i),
        }
    }

    /// FMI 3.0 Instantiated: Get answers the start values (the declared ones, or the ones set
    /// since instantiation); a variable without a start value (initial = calculated, or the
    /// independent variable `time`) is refused. Every other state: `Ok`.
    fn start_value_readable(&mut self, func: &str, vr: u32) -> Result<(), Status> {
        if self.core.state != MachineState::Instantiated {
            return Ok(());
        }
        let v = self.vars.get(vr as usize);
        if v.is_some_and(|v| v.has_start()) {
            return Ok(());
        }
        let what = match v {
            Some(v) => format!("{} (value reference {vr}) has", v.name),
            None => format!("value reference {vr} (time) is the independent variable and has"),
        };
        let state = self.edition.state_name(self.core.state);
        Err(self.fail(
            func,
            &format!("not allowed in state {state}: {what} no start value"),
        ))
    }

    /// Read values, in initialization mode from the preview.
    pub fn get(
        &mut self,
        func: &str,
        kind: Kind,
        vrs: &[u32],
        out: &mut dyn FnMut(usize, Got),
    ) -> Status {
        if let Err(s) = self.check_as(Func::Get, func) {
            return s;
        }
        // Check every value reference first (nothing is read on an error); no allocation.
        for &vr in vrs {
            if let Err(s) = self.lookup(func, vr, kind) {
                return s;
            }
            if let Err(s) = self.start_value_readable(func, vr) {
                return s;
            }
        }
        self.refresh();
        self.refresh_derivatives_for(vrs);
        let m = self.view();
        for (k, &vr) in vrs.iter().enumerate() {
            let g = match &self.vars[vr as usize].access {
                Access::Real(g, _) => Got::Real(g(m)),
                Access::Integer(g, _) | Access::Enumeration(_, g, _) => Got::Integer(g(m)),
                Access::Boolean(g, _) => Got::Boolean(g(m)),
                Access::String(g, _) => Got::String(g(m)),
            };
            out(k, g);
        }
        Status::Ok
    }

    /// Is the simulation running: initialization is over (no preview, no start-value rules)
    /// and the edition's table allows Set ([`crate::sequence::Edition::running`])? There the
    /// Real Get and Set take their allocation-free fast paths.
    fn running(&self) -> bool {
        self.running.contains(self.core.state)
    }

    /// Get without allocation on the hot path: Real values into a slice.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let func = self.edition.get_real;
        if matches!(
            self.core.state,
            MachineState::EventMode | MachineState::ContinuousTimeMode
        ) {
            self.refresh();
        }
        self.refresh_derivatives_for(vrs);
        if self.running() {
            // Fast path (every communication step): no preview, no allocation.
            for (k, &vr) in vrs.iter().enumerate() {
                match self.vars.get(vr as usize).map(|v| &v.access) {
                    Some(Access::Real(g, _)) => values[k] = g(&self.core.model),
                    _ => {
                        return match self.lookup(func, vr, Kind::Real) {
                            Err(s) => s,
                            Ok(_) => self.fail(func, "internal: inconsistent lookup"),
                        }
                    }
                }
            }
            return Status::Ok;
        }
        self.get(func, Kind::Real, vrs, &mut |k, g| {
            if let Got::Real(x) = g {
                values[k] = x;
            }
        })
    }

    /// fmi3GetFloat64: as [`Instance::get_real`], and the value reference of `time` (see
    /// [`Instance::time_vr`]) reads the current time.
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let t = match self.time_vr() {
            Some(t) if vrs.contains(&t) => t,
            _ => return self.get_real(vrs, values),
        };
        if let Err(s) = self.check_as(Func::Get, self.edition.get_real) {
            return s;
        }
        if let Err(s) = self.start_value_readable(self.edition.get_real, t) {
            return s;
        }
        // No allocation: the model variables one by one (on an error the values are undefined,
        // FMI 3.0 §2.2.3).
        for (k, &vr) in vrs.iter().enumerate() {
            if vr == t {
                values[k] = self.core.time;
                continue;
            }
            let s = self.get_real(&vrs[k..=k], &mut values[k..=k]);
            if s != Status::Ok {
                return s;
            }
        }
        Status::Ok
    }

    fn phase(&self) -> Phase {
        match self.core.state {
            MachineState::Instantiated => Phase::Instantiated,
            MachineState::InitializationMode => Phase::Initialization,
            MachineState::ContinuousTimeMode => Phase::ContinuousTime,
            _ => Phase::Step,
        }
    }

    /// Set values. Everything is checked first (value reference, type, causality/variability in
    /// the current state, finiteness, enumeration range); on any problem nothing is changed.
    pub fn set<'v>(
        &mut self,
        func: &str,
        kind: Kind,
        vrs: &[u32],
        value: &dyn Fn(usize) -> Value<'v>,
    ) -> Status {
        if let Err(s) = self.check_as(Func::Set, func) {
            return s;
        }
        let phase = self.phase();
        for (k, &vr) in vrs.iter().enumerate() {
            let i = match self.lookup(func, vr, kind) {
                Ok(i) => i,
                Err(s) => return s,
            };
            let v = &self.vars[i];
            if !v.settable_in(phase) {
                let msg = format!(
                    "{} (value reference {vr}, causality {:?}, variability {:?}) cannot be set in state {}",
                    v.name,
                    v.causality,
                    v.variability,
                    self.edition.state_name(self.core.state)
                );
                return self.fail(func, &msg);
            }
            let problem = match (&v.access, value(k)) {
                (Access::Real(..), Value::Real(x)) if !x.is_finite() => {
                    Some(format!("= {x} is not finite"))
                }
                (Access::Real(..), Value::Real(x)) => v.range_problem(x),
                (Access::Enumeration(t, ..), Value::Integer(n))
                    if n < 1 || n as usize > t.items.len() =>
                {
                    Some(format!(
                        "= {n} is not an item of enumeration {} (1..{})",
                        t.name,
                        t.items.len()
                    ))
                }
                (Access::Enumeration(t, ..), Value::Int64(n))
                    if n < 1 || n > t.items.len() as i64 =>
                {
                    Some(format!(
                        "= {n} is not an item of enumeration {} (1..{})",
                        t.name,
                        t.items.len()
                    ))
                }
                (Access::Integer(..), Value::Integer(n)) => v.range_problem(n as f64),
                _ => None,
            };
            if let Some(p) = problem {
                let msg = format!("{} (value reference {vr}) {p}", v.name);
                return self.fail(func, &msg);
            }
        }
        // Everything is checked: the setters cannot refuse.
        for (k, &vr) in vrs.iter().enumerate() {
            let m = &mut self.core.model;
            match (&self.vars[vr as usize].access, value(k)) {
                (Access::Real(_, s), Value::Real(x)) => s(m, x),
                (Access::Integer(_, s), Value::Integer(x))
                | (Access::Enumeration(_, _, s), Value::Integer(x)) => s(m, x),
                // checked above: 1 <= x <= number of items
                (Access::Enumeration(_, _, s), Value::Int64(x)) => s(m, x as i32),
                (Access::Boolean(_, s), Value::Boolean(x)) => s(m, x),
                (Access::String(_, s), Value::String(x)) => s(m, x.to_string()),
                _ => {}
            }
        }
        if !vrs.is_empty() {
            self.dirty = true;
            self.touch();
        }
        Status::Ok
    }

    /// Set Real values; the hot path of every communication step.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if self.running() {
            // Fast path: inputs only (in continuous-time mode continuous ones), checked one by
            // one before any change.
            let ctm = self.core.state == MachineState::ContinuousTimeMode;
            let ok = vrs.iter().zip(values).all(|(&vr, x)| {
                x.is_finite()
                    && self.vars.get(vr as usize).is_some_and(|v| {
                        v.causality == crate::model::Causality::Input
                            && matches!(v.access, Access::Real(..))
                            && (!ctm || v.variability == crate::model::Variability::Continuous)
                            && v.in_range(*x)
                    })
            });
            if ok {
                for (&vr, &x) in vrs.iter().zip(values) {
                    if let Access::Real(_, s) = &self.vars[vr as usize].access {
                        s(&mut self.core.model, x);
                    }
                }
                if !vrs.is_empty() {
                    self.touch();
                }
                return Status::Ok;
            }
        }
        self.set(self.edition.set_real, Kind::Real, vrs, &|k| {
            Value::Real(values[k])
        })
    }
}
