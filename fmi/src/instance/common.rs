//! The instance itself: its fields, its constructors, and what every call uses: the messages
//! (`log`, `fail`, `discard`), the calling-sequence check against the tables of its
//! [`Edition`], and the rules for bringing what Get reads up to date (`touch`, `refresh`,
//! `view`). The calls themselves are in the sibling files, one file a concern.

use crate::logging::{category_index, CATEGORIES};
use crate::model::{Access, Model, Var};
use crate::sequence::{Edition, Func, Interface, MachineState, States, Version, FMI2, FMI3};
use crate::snapshot::{Core, TimeFloor};

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// Index of `logAll` in [`CATEGORIES`].
const LOG_ALL: usize = CATEGORIES.len() - 1;
const _: () = assert!(matches!(CATEGORIES[LOG_ALL].0.as_bytes(), b"logAll"));

/// Whether a message reaches the logger: every status other than OK always does (it comes with
/// a message); an OK message only when debug logging is `on` and its category or `logAll` is
/// `enabled`. The one rule for the layer's own messages and the model's hooks.
pub(super) fn shows(
    status: Status,
    category: &str,
    on: bool,
    enabled: &[bool; CATEGORIES.len()],
) -> bool {
    let i = category_index(category).unwrap_or(0);
    status > Status::Ok || (on && (enabled[i] || enabled[LOG_ALL]))
}

/// Where log messages go: the importer's callback (see `ffi/`) or, in tests, a Rust closure.
pub trait Sink {
    /// `message` is already escaped: for printf and `#` references (FMI 2.0), for `#`
    /// references (FMI 3.0).
    fn emit(&mut self, instance_name: &str, status: Status, category: &str, message: &str);
}

impl<F: FnMut(&str, Status, &str, &str)> Sink for F {
    fn emit(&mut self, instance_name: &str, status: Status, category: &str, message: &str) {
        self(instance_name, status, category, message)
    }
}

/// One FMU instance.
pub struct Instance<M: Model> {
    pub(crate) name: String,
    pub(super) edition: &'static Edition,
    pub(super) interface: Interface,
    /// The states of a running simulation for this edition and interface type
    /// ([`Edition::running`]): where the Real Get and Set take their fast paths.
    pub(super) running: States,
    /// Model Exchange: (state, derivative) value references, in state-vector order.
    pub(super) states: Vec<(usize, usize)>,
    /// Model Exchange: time, inputs or states changed since the last `Model::evaluate`.
    pub(super) stale: bool,
    /// Directional derivatives: the Jacobian of the model (rows, columns) and whether it is
    /// that of the current time, states and inputs; row and column of each value reference.
    pub(super) jac: Vec<f64>,
    pub(super) jac_valid: bool,
    pub(super) jac_row: Vec<Option<usize>>,
    pub(super) jac_col: Vec<Option<usize>>,
    pub(super) guid: &'static str,
    pub(super) sink: Box<dyn Sink>,
    pub(super) logging_on: bool,
    pub(super) enabled: [bool; CATEGORIES.len()],
    pub(crate) core: Core<M>,
    pub(super) vars: Vec<Var<M>>,
    /// In initialization mode Get reads from a copy initialized with the current values, so that
    /// outputs and calculated parameters are valid before fmi2ExitInitializationMode.
    pub(super) preview: Option<M>,
    pub(super) dirty: bool,
    /// FMI 3.0 Model Exchange: the times fmi3SetTime must not go before (besides startTime).
    pub(super) time_floor: TimeFloor,
}

/// Rows and columns of [`Model::jacobian`] by value reference: rows are the state derivatives
/// (state-vector order) then the Real outputs, columns the states then the Real inputs.
fn jacobian_layout<M>(
    vars: &[Var<M>],
    states: &[(usize, usize)],
) -> (Vec<Option<usize>>, Vec<Option<usize>>) {
    use crate::model::Causality;
    let real = |v: &Var<M>| matches!(v.access, Access::Real(..));
    let mut row = vec![None; vars.len()];
    let mut col = vec![None; vars.len()];
    for (k, &(s, d)) in states.iter().enumerate() {
        row[d] = Some(k);
        col[s] = Some(k);
    }
    let outputs = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output && real(v));
    for (n, (i, _)) in outputs.enumerate() {
        row[i] = Some(states.len() + n);
    }
    let inputs = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input && real(v));
    for (n, (i, _)) in inputs.enumerate() {
        col[i] = Some(states.len() + n);
    }
    (row, col)
}

impl<M: Model> Instance<M> {
    /// A new co-simulation instance in state `instantiated`. `guid` is the one compiled into
    /// the binary.
    pub fn new(name: &str, guid: &'static str, logging_on: bool, sink: Box<dyn Sink>) -> Self {
        Self::new_for(Interface::CoSimulation, name, guid, logging_on, sink)
    }

    /// A new instance of the given interface type. Model Exchange needs a model that declares
    /// continuous states ([`Instance::supports`]).
    pub fn new_for(
        interface: Interface,
        name: &str,
        guid: &'static str,
        logging_on: bool,
        sink: Box<dyn Sink>,
    ) -> Self {
        Self::new_in(&FMI2, interface, name, guid, logging_on, sink)
    }

    /// A new FMI 3.0 instance of the given interface type (fmi3InstantiateCoSimulation or
    /// fmi3InstantiateModelExchange): the FMI 3.0 state machine, FMI 3.0 names in messages,
    /// plain (unescaped) log messages.
    pub fn new_fmi3(
        interface: Interface,
        name: &str,
        guid: &'static str,
        logging_on: bool,
        sink: Box<dyn Sink>,
    ) -> Self {
        Self::new_in(&FMI3, interface, name, guid, logging_on, sink)
    }

    /// A new instance of `edition` ([`FMI2`] or [`FMI3`]) and the given interface type.
    pub fn new_in(
        edition: &'static Edition,
        interface: Interface,
        name: &str,
        guid: &'static str,
        logging_on: bool,
        sink: Box<dyn Sink>,
    ) -> Self {
        // The value reference of a declaration is its position; aliases (declared last) share
        // the value reference of their variable and are served through its declaration.
        let mut vars = M::variables();
        vars.retain(|v| v.alias_of.is_none());
        let states = crate::model::state_table(&vars);
        let (jac_row, jac_col) = jacobian_layout(&vars, &states);
        let rows = jac_row.iter().flatten().count();
        let cols = jac_col.iter().flatten().count();
        Instance {
            name: name.to_string(),
            edition,
            interface,
            running: edition.running(interface),
            states,
            stale: true,
            jac: if M::PROVIDES_DIRECTIONAL_DERIVATIVE {
                vec![0.0; rows * cols]
            } else {
                Vec::new()
            },
            jac_valid: false,
            jac_row,
            jac_col,
            guid,
            sink,
            logging_on,
            enabled: [true; CATEGORIES.len()],
            core: Core::new(),
            vars,
            preview: None,
            dirty: true,
            time_floor: TimeFloor::default(),
        }
    }

    pub fn guid(&self) -> &'static str {
        self.guid
    }

    /// Does model `M` offer this interface type? Co-simulation always; Model Exchange when it
    /// declares continuous states.
    pub fn supports(interface: Interface) -> bool {
        interface == Interface::CoSimulation
            || !crate::model::state_table(&M::variables()).is_empty()
    }

    pub fn version(&self) -> Version {
        self.edition.version
    }

    /// The edition of the standard this instance follows.
    pub fn edition(&self) -> &'static Edition {
        self.edition
    }

    /// The value reference of the independent variable `time` in FMI 3.0 (one past the last
    /// model variable); FMI 2.0 has none.
    pub fn time_vr(&self) -> Option<u32> {
        self.edition.time_variable.then_some(self.vars.len() as u32)
    }

    /// The name of function `f` in the API of this instance.
    pub fn name(&self, f: Func) -> &'static str {
        self.edition.name(f)
    }

    pub fn state(&self) -> MachineState {
        self.core.state
    }

    pub fn time(&self) -> f64 {
        self.core.time
    }

    /// Read access to the model, for tests.
    pub fn model(&self) -> &M {
        &self.core.model
    }

    /// Log a message in `category`, if [`shows`] lets it through.
    pub fn log(&mut self, status: Status, category: &str, message: &str) {
        if shows(status, category, self.logging_on, &self.enabled) {
            let text = (self.edition.escape)(message);
            self.sink.emit(&self.name, status, category, &text);
        }
    }

    /// The state check of `f`, then Error with `why` (a function this FMU does not offer).
    pub fn checked_refuse(&mut self, f: Func, why: &str) -> Status {
        if let Err(s) = self.check(f) {
            return s;
        }
        self.fail(self.name(f), why)
    }

    /// Log an error from function `func` (its name in this edition) and move to the state an
    /// Error leads to ([`Edition::error_state`]).
    pub fn fail(&mut self, func: &str, message: &str) -> Status {
        self.log(
            Status::Error,
            "logStatusError",
            &format!("{func}: {message}"),
        );
        if self.core.state != MachineState::Fatal {
            self.core.state = self.edition.error_state;
        }
        Status::Error
    }

    /// Log a discard from `func` (the state is left to the caller).
    pub fn discard(&mut self, func: &str, message: &str) -> Status {
        self.log(
            Status::Discard,
            "logStatusDiscard",
            &format!("{func}: {message}"),
        );
        Status::Discard
    }

    /// Check the calling sequence: `Err(status)` (already logged) if `f` is not allowed now.
    pub fn check(&mut self, f: Func) -> Result<(), Status> {
        self.check_as(f, self.name(f))
    }

    /// [`Instance::check`] for a function of a family ([`Func::Get`], [`Func::Set`], ...),
    /// named `name` in messages.
    pub fn check_as(&mut self, f: Func, name: &str) -> Result<(), Status> {
        if self.edition.allowed(f, self.interface, self.core.state) {
            Ok(())
        } else {
            let state = self.edition.state_name(self.core.state);
            Err(self.fail(name, &format!("not allowed in state {state}")))
        }
    }

    /// The state check of `f` (named `name` in messages), then the move to `to`.
    pub(super) fn checked_enter(&mut self, f: Func, to: MachineState) -> Status {
        if let Err(s) = self.check(f) {
            return s;
        }
        self.core.state = to;
        Status::Ok
    }

    /// Time, inputs, states or parameters changed: outputs, derivatives (Model Exchange) and
    /// the Jacobian must be recomputed before they are read.
    pub(super) fn touch(&mut self) {
        self.stale = true;
        self.jac_valid = false;
    }

    /// Bring what Get reads up to date: in initialization mode the preview (a copy initialized
    /// with the current values), in the Model Exchange modes the model evaluated at the current
    /// time, inputs and states. Allocates only for the preview.
    pub(super) fn refresh(&mut self) {
        if self.core.state == MachineState::InitializationMode
            && (self.dirty || self.preview.is_none())
        {
            let mut p = self.core.model.clone();
            p.calculate();
            let mut quiet = crate::model::NoLog;
            // An invalid parameter is reported by fmi2ExitInitializationMode; until then Get
            // shows the values as set, with calculated parameters updated.
            if p.initialize(self.core.start_time, &mut quiet).is_err() {
                p = self.core.model.clone();
                p.calculate();
            } else {
                p.evaluate();
            }
            self.preview = Some(p);
            self.dirty = false;
        }
        if self.interface == Interface::ModelExchange
            && self.stale
            && self.core.initialized
            && self.core.state != MachineState::InitializationMode
        {
            if self.dirty {
                self.core.model.calculate();
                self.dirty = false;
            }
            self.core.model.evaluate();
            self.stale = false;
        }
    }

    /// Co-simulation: a state derivative is brought up to date only when one is read (after a
    /// step the model refreshes its outputs, not its derivatives, which keeps fmi2DoStep as cheap
    /// as before Model Exchange existed).
    pub(super) fn refresh_derivatives_for(&mut self, vrs: &[u32]) {
        if self.stale
            && !self.states.is_empty()
            && self.interface == Interface::CoSimulation
            && self.core.initialized
            && vrs.iter().any(|&vr| {
                self.vars
                    .get(vr as usize)
                    .is_some_and(|v| v.derivative_of.is_some())
            })
        {
            self.core.model.evaluate();
            self.stale = false;
        }
    }

    /// The model as Get sees it (after [`Instance::refresh`]).
    pub(super) fn view(&self) -> &M {
        match (&self.preview, self.core.state) {
            (Some(p), MachineState::InitializationMode) => p,
            _ => &self.core.model,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_log_rule_passes_every_non_ok_status_and_ok_only_when_enabled() {
        let none = [false; CATEGORIES.len()];
        let mut events = none;
        events[category_index("logEvents").unwrap()] = true;
        let mut all = none;
        all[category_index("logAll").unwrap()] = true;
        // a warning (from the layer or a model hook) reaches the logger with logging off
        assert!(shows(Status::Warning, "logStatusWarning", false, &none));
        assert!(shows(Status::Error, "logStatusError", false, &none));
        // OK messages: only with logging on and the category or logAll enabled
        assert!(!shows(Status::Ok, "logEvents", false, &events));
        assert!(!shows(Status::Ok, "logEvents", true, &none));
        assert!(shows(Status::Ok, "logEvents", true, &events));
        assert!(shows(Status::Ok, "logEvents", true, &all));
        assert!(!shows(Status::Ok, "logStatusWarning", true, &events));
    }
}
