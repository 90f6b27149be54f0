//! The safe side of the FMI layer: what a model implements and how it declares its variables.
//!
//! A model is a plain Rust struct. It declares each variable exactly once, as a [`Var`] in
//! [`Model::variables`]: name, type, causality, variability, unit, range, description and the
//! accessor pair that reads and writes the struct field. Value references (the position in that
//! list), get/set, start values (read from `Model::default()`) and the `modelDescription.xml` are
//! all derived from that one list. Nothing here knows about C.

use model_description as md;
use serde::{de::DeserializeOwned, Serialize};

pub use md::{Causality, Initial, Variability};

/// Static facts about a model that end up in the model description.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: a C identifier, the stem of `binaries/linux64/<id>.so`.
    pub model_identifier: &'static str,
    /// One-sentence description.
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    /// DefaultExperiment: start, stop, tolerance, step size. Any finite positive communication
    /// step is accepted; the step size here is only the suggested one.
    pub default_experiment: (f64, f64, f64, f64),
}

/// The unit system of one model: every unit that a variable names must be declared here.
pub type Units = Vec<md::Unit>;

/// Error returned by a model hook. `Discard` is only meaningful from `do_step`.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// The step could not be completed; the state is unchanged and the master may retry smaller.
    Discard(String),
    /// The instance is unusable (the layer moves to the Error state).
    Error(String),
}

impl ModelError {
    pub fn message(&self) -> &str {
        match self {
            ModelError::Discard(m) | ModelError::Error(m) => m,
        }
    }
}

/// Log category of a message a model emits during a hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// `logEvents`: informational.
    Info,
    /// `logStatusWarning`.
    Warning,
}

/// Sink for log messages from model hooks. The FMI layer passes its logger; tests can pass
/// [`NoLog`] or a `Vec<String>`.
pub trait Log {
    fn log(&mut self, level: LogLevel, message: &str);
}

/// A logger that drops everything.
pub struct NoLog;
impl Log for NoLog {
    fn log(&mut self, _level: LogLevel, _message: &str) {}
}
impl Log for Vec<String> {
    fn log(&mut self, _level: LogLevel, message: &str) {
        self.push(message.to_string());
    }
}

/// What a model implements. All hooks are safe Rust.
///
/// Semantics (co-simulation):
/// * `Default::default()` is the instance right after `fmi2Instantiate` (and after `fmi2Reset`);
///   the start values in the XML are read from it.
/// * `calculate` recomputes calculated parameters (and any value derived from parameters only);
///   the layer calls it whenever a Get follows a Set before initialization is complete.
/// * `initialize(t0)` runs in `fmi2ExitInitializationMode`: validate parameters (an `Err` names
///   the parameter), set the internal state, and make every output valid at `t0`.
/// * `do_step(t, h)` advances from `t` to `t + h` with the inputs held constant; afterwards every
///   output is the value at `t + h`. On `Err(Discard)` the model must leave its state unchanged.
/// * The whole struct is the FMU state: `Clone` gives fmi2GetFMUstate, serde gives
///   fmi2SerializeFMUstate. Keep every piece of state in the struct.
pub trait Model: Default + Clone + Serialize + DeserializeOwned + Send + 'static {
    /// Static facts for the model description.
    fn info() -> ModelInfo;
    /// The unit definitions used by the variables.
    fn units() -> Units;
    /// The variable declarations, in value-reference order.
    fn variables() -> Vec<Var<Self>>;
    /// Recompute calculated parameters from the parameters.
    fn calculate(&mut self) {}
    /// Validate, set up the state at `t0` and make the outputs valid.
    fn initialize(&mut self, t0: f64, log: &mut dyn Log) -> Result<(), ModelError>;
    /// Advance from `t` to `t + h`.
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), ModelError>;
    /// Check a state decoded by fmi2DeSerializeFMUstate before it is used. The buffer may come
    /// from anywhere (its checksum only proves it was not damaged in transit), so verify that it
    /// is a state the model could have reached and rebuild everything derived from the
    /// parameters instead of trusting it. `initialized` tells whether the state was taken after
    /// fmi2ExitInitializationMode. The layer has already checked that every declared variable
    /// is finite and within its declared range. An `Err` refuses the buffer.
    /// The default accepts the state as the layer checked it: right for a model whose whole
    /// state is its declared variables.
    fn validate_restored(&mut self, initialized: bool) -> Result<(), String> {
        let _ = initialized;
        Ok(())
    }

    // ---- Model Exchange (optional). A model offers it by declaring the derivatives of its
    // continuous states (`real der(x): ...` in `fmi::variables!`); the state vector is the
    // declared states in the order of their derivative declarations. A model that declares no
    // derivative is co-simulation only, and these hooks are never called.

    /// Copy the continuous states into `x` (its length is the number of states).
    fn get_continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }
    /// Overwrite the continuous states (the layer has checked the length and that every value
    /// is finite). Outputs and derivatives are brought up to date by [`Model::evaluate`].
    fn set_continuous_states(&mut self, x: &[f64]) {
        let _ = x;
    }
    /// The independent variable moved to `t` (fmi2SetTime).
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }
    /// Recompute every output and every derivative variable from time, inputs and continuous
    /// states. The layer calls it, before a Get or fmi2GetDerivatives, whenever one of them
    /// changed since the last call. Must not allocate.
    fn evaluate(&mut self) {}

    // ---- Directional derivatives (optional, both interfaces).

    /// Does [`Model::jacobian`] provide exact partial derivatives
    /// (`providesDirectionalDerivative`)?
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = false;
    /// The dense Jacobian at the current time, states and inputs, row-major: rows are the state
    /// derivatives (state-vector order) followed by the Real outputs (declaration order),
    /// columns the continuous states followed by the Real inputs (declaration order).
    /// `jac.len()` is rows × columns. Called only if `PROVIDES_DIRECTIONAL_DERIVATIVE`; must
    /// not allocate.
    fn jacobian(&self, jac: &mut [f64]) {
        let _ = jac;
    }
}

/// An enumeration type: its XML name and its items `(name, description)`; item k has value k+1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    pub items: &'static [(&'static str, &'static str)],
}

/// Accessor pair of one variable.
///
/// The setter is only called with a value the layer has checked against the declaration
/// (finite, within `[min, max]`, an item of the enumeration), so it cannot refuse.
pub enum Access<M> {
    Real(fn(&M) -> f64, fn(&mut M, f64)),
    Integer(fn(&M) -> i32, fn(&mut M, i32)),
    Boolean(fn(&M) -> bool, fn(&mut M, bool)),
    /// Enumeration values are 1-based item indices.
    Enumeration(&'static EnumType, fn(&M) -> i32, fn(&mut M, i32)),
    String(fn(&M) -> String, fn(&mut M, String)),
}

impl<M> Clone for Access<M> {
    fn clone(&self) -> Self {
        match self {
            Access::Real(g, s) => Access::Real(*g, *s),
            Access::Integer(g, s) => Access::Integer(*g, *s),
            Access::Boolean(g, s) => Access::Boolean(*g, *s),
            Access::Enumeration(t, g, s) => Access::Enumeration(t, *g, *s),
            Access::String(g, s) => Access::String(*g, *s),
        }
    }
}

/// One variable declaration. Build it with [`Var::real`] & co. and the chained setters.
pub struct Var<M> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Names of the inputs (and, for Model Exchange, the continuous states) an output or a
    /// state derivative depends on (empty: none).
    pub depends_on: &'static [&'static str],
    /// For a state derivative: the name of the continuous state it is the derivative of.
    pub derivative_of: Option<&'static str>,
    /// Nominal value (magnitude) of a Real variable; the solver scales a state by it.
    pub nominal: Option<f64>,
    /// For an FMI 2.0 alias: the name of the declared variable whose value reference (and so
    /// whose value) this one shares (see [`Var::alias_of`]).
    pub alias_of: Option<&'static str>,
    pub access: Access<M>,
}

impl<M> Clone for Var<M> {
    fn clone(&self) -> Self {
        Var {
            access: self.access.clone(),
            ..*self
        }
    }
}

impl<M> Var<M> {
    fn new(name: &'static str, description: &'static str, access: Access<M>) -> Self {
        Var {
            name,
            description,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            depends_on: &[],
            derivative_of: None,
            nominal: None,
            alias_of: None,
            access,
        }
    }

    /// A Real variable with a plain accessor pair: `Var::real("x", "...", |m| m.x, |m, v| m.x = v)`.
    pub fn real(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
    ) -> Self {
        Self::new(name, description, Access::Real(get, set))
    }

    pub fn integer(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        let mut v = Self::new(name, description, Access::Integer(get, set));
        v.variability = Variability::Discrete;
        v
    }

    pub fn boolean(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> bool,
        set: fn(&mut M, bool),
    ) -> Self {
        let mut v = Self::new(name, description, Access::Boolean(get, set));
        v.variability = Variability::Discrete;
        v
    }

    /// An Enumeration variable; the setter receives a value already checked to be in
    /// `1..=items.len()`.
    pub fn enumeration(
        name: &'static str,
        description: &'static str,
        ty: &'static EnumType,
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
    ) -> Self {
        let mut v = Self::new(name, description, Access::Enumeration(ty, get, set));
        v.variability = Variability::Discrete;
        v
    }

    pub fn string(
        name: &'static str,
        description: &'static str,
        get: fn(&M) -> String,
        set: fn(&mut M, String),
    ) -> Self {
        let mut v = Self::new(name, description, Access::String(get, set));
        v.variability = Variability::Discrete;
        v
    }

    /// Fixed parameter (settable before initialization only), initial = exact.
    pub fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self
    }
    /// Tunable parameter (settable also in step mode).
    pub fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }
    /// Calculated parameter: computed by `Model::calculate` from the parameters.
    pub fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// Input (start value from `Default`). Real inputs are continuous, others discrete.
    pub fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self.initial = None;
        self
    }
    /// Output computed by the model (initial = calculated).
    pub fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// Local variable computed by the model (initial = calculated), e.g. a state derivative.
    pub fn local(mut self) -> Self {
        self.causality = Causality::Local;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// Declare this variable the derivative of the continuous state `state` (Model Exchange).
    pub fn derivative_of(mut self, state: &'static str) -> Self {
        self.derivative_of = Some(state);
        self
    }
    /// Nominal value (FMI `nominal`): the scale of the variable, > 0.
    pub fn nominal(mut self, nominal: f64) -> Self {
        self.nominal = Some(nominal);
        self
    }
    /// Declare this variable an alias of the declared variable `target` (FMI 2.0 §2.2.7): it
    /// gets the value reference of `target`, and the instance serves that value reference
    /// through `target`'s declaration, so the alias must have its type and read the same
    /// field. Aliases come after every other declaration. The description derivation refuses
    /// the alias sets the standard forbids (two settable variables, two start values, two
    /// variabilities or units: [`crate::describe::rules`]), and the FMI 3.0 edition refuses
    /// every alias (3.0 value references are unique, and this layer writes no `<Alias>`
    /// element): a model that declares one has no 3.0 edition.
    pub fn alias_of(mut self, target: &'static str) -> Self {
        self.alias_of = Some(target);
        self
    }
    /// Make a Real variable discrete (changes only at communication points).
    pub fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    pub fn display_unit(mut self, unit: &'static str) -> Self {
        self.display_unit = Some(unit);
        self
    }
    pub fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }
    pub fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }
    /// Is `x` inside the declared `[min, max]`?
    pub fn in_range(&self, x: f64) -> bool {
        self.min.is_none_or(|lo| x >= lo) && self.max.is_none_or(|hi| x <= hi)
    }

    /// Why `x` is outside the declared range, e.g. `= -1 Pa is below its minimum 0 Pa`; `None`
    /// inside it.
    pub fn range_problem(&self, x: f64) -> Option<String> {
        let unit = match self.unit {
            Some(u) if u != "1" => format!(" {u}"),
            _ => String::new(),
        };
        let n = crate::logging::num;
        match (self.min, self.max) {
            (Some(lo), _) if x < lo => Some(format!(
                "= {}{unit} is below its minimum {}{unit}",
                n(x),
                n(lo)
            )),
            (_, Some(hi)) if x > hi => Some(format!(
                "= {}{unit} is above its maximum {}{unit}",
                n(x),
                n(hi)
            )),
            _ => None,
        }
    }
    /// The inputs (by name) this output depends on directly; for Model Exchange also the
    /// continuous states an output or a state derivative depends on.
    pub fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.depends_on = inputs;
        self
    }

    /// Does the variable declare a start value? Those with initial = exact or approx and the
    /// inputs; not the calculated ones (initial = calculated: outputs, calculated parameters,
    /// locals such as state derivatives), which may not have one (FMI 2.0 §2.2.7, FMI 3.0
    /// §2.4.7.5).
    pub fn has_start(&self) -> bool {
        matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx))
            || self.causality == Causality::Input
    }

    /// May this variable be set in the given phase? (FMI 2.0 §2.2.7 and §4.2.4.)
    pub fn settable_in(&self, phase: Phase) -> bool {
        let has_start = self.has_start();
        match phase {
            Phase::Instantiated => self.variability != Variability::Constant && has_start,
            Phase::Initialization => {
                self.causality == Causality::Input
                    || (self.initial == Some(Initial::Exact) && self.causality != Causality::Output)
            }
            Phase::Step => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
            // FMI 2.0 §3.2.3: in continuous-time mode only continuous inputs.
            Phase::ContinuousTime => {
                self.causality == Causality::Input && self.variability == Variability::Continuous
            }
        }
    }
}

/// The continuous states of a model: `(state, derivative)` as positions in `vars` (= value
/// references), in the order of the derivative declarations. Empty for a co-simulation-only
/// model. A derivative naming an unknown variable is skipped here; [`crate::describe`] refuses
/// such a declaration at build time.
pub fn state_table<M>(vars: &[Var<M>]) -> Vec<(usize, usize)> {
    vars.iter()
        .enumerate()
        .filter_map(|(d, v)| {
            let s = v.derivative_of?;
            vars.iter().position(|w| w.name == s).map(|i| (i, d))
        })
        .collect()
}

/// The phases in which Set is allowed, for [`Var::settable_in`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Co-simulation step mode, and Model Exchange event mode.
    Step,
    /// Model Exchange continuous-time mode.
    ContinuousTime,
}
