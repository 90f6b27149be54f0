//! [`Edition`]: one value per edition of the standard ([`FMI2`], [`FMI3`]) that carries what
//! the two editions do differently besides their calling-sequence tables: function and state
//! names, the state an Error leads to, log escaping, the `time` variable, type names, the
//! SetTime limits. The instance logic reads them from its edition, so it is written once,
//! without branches on the version.

use super::machine::{Func, Interface, MachineState, Version};
use super::tables::{ALL_STATES, CFG, CTM, EM, ERR, FAT, INI, INS, SC, SCA, SF, SM};
use crate::logging::{escape, escape3};

impl Version {
    /// The edition of the standard of this version.
    pub fn edition(self) -> &'static Edition {
        match self {
            Version::Fmi2 => &FMI2,
            Version::Fmi3 => &FMI3,
        }
    }
}

/// What differs between FMI 2.0 and FMI 3.0 for an instance of this layer, as data. An
/// instance holds the edition it was created through ([`FMI2`] or [`FMI3`]) and reads every
/// such difference from it.
#[derive(Debug)]
pub struct Edition {
    pub version: Version,
    /// "FMI 2.0" / "FMI 3.0", for messages.
    pub title: &'static str,
    /// The name of each function in this edition (see [`Func::names`]), by [`Func`].
    function_names: [&'static str; FUNCS],
    /// The name of each state in this edition's text (see [`MachineState::names`]).
    state_names: [&'static str; STATES],
    /// The calling-sequence tables: the states in which each function may be called (a mask
    /// of [`MachineState`] bits, by [`Func`]), for co-simulation and for Model Exchange.
    co_simulation: [u16; FUNCS],
    model_exchange: [u16; FUNCS],
    /// The states an instance of each interface type can be in (an FMU state in any other is
    /// refused): co-simulation, Model Exchange.
    co_simulation_states: u16,
    model_exchange_states: u16,
    /// "a" / "an FMI 3.0": how a message names an instance of this edition ("which a Model
    /// Exchange instance does not have").
    pub instance_of: &'static str,
    /// The state an Error answer leads to: `error` in FMI 2.0 (§2.1.3), Terminated in FMI 3.0
    /// (§2.3.1: "If any function called in super state FMU State Setable returns fmi3Error, the
    /// FMU enters state Terminated"; every function that takes an instance is called there).
    pub error_state: MachineState,
    /// Where ExitInitializationMode leads a co-simulation instance: stepComplete (FMI 2.0),
    /// Step Mode (FMI 3.0 with hasEventMode=false, §4.2).
    pub initialized_co_simulation: MachineState,
    /// The state a discarded DoStep leaves behind: stepFailed (FMI 2.0); FMI 3.0 has none, the
    /// FMU stays in Step Mode "in the same state as before the call" (§4.2.1, §2.2.3).
    pub discarded_step: Option<MachineState>,
    /// Why EnterEventMode is refused on a co-simulation instance, before the state check (FMI
    /// 3.0: hasEventMode=false); `None`: the state table answers.
    pub co_simulation_event_mode: Option<&'static str>,
    /// Log message escaping: FMI 2.0 messages are printf formats (`%` and `#` escaped), FMI 3.0
    /// messages plain strings in which only `#` is escaped.
    pub escape: fn(&str) -> String,
    /// Is the independent variable `time` a variable with a value reference (FMI 3.0: one past
    /// the last model variable)?
    pub time_variable: bool,
    /// The names of fmi2GetReal/fmi3GetFloat64 and fmi2SetReal/fmi3SetFloat64.
    pub get_real: &'static str,
    pub set_real: &'static str,
    /// The times SetTime must not go before (Model Exchange): FMI 3.0 §3.2.1 "time must be
    /// larger or equal to: startTime, the time at the second last call to
    /// fmi3CompletedIntegratorStep, the time at the last call to fmi3EnterEventMode" (and, here,
    /// the time of an FMU state restored from its serialized form); FMI 2.0 §3.2.1 only the
    /// last: "As soon as an event occurred (fmi2EnterEventMode was called), going back in time
    /// is forbidden".
    pub set_time_limits: &'static [TimeLimit],
    /// Does the refusal of such a time name the state (FMI 2.0)?
    pub set_time_names_state: bool,
    /// The name of the FMU-state argument: `FMUstate` (FMI 2.0), `FMUState` (FMI 3.0).
    pub fmu_state: &'static str,
    /// The names of the Real and Integer types (Real/Float64, Integer/Int32) and of the
    /// Enumeration type in messages.
    pub real: &'static str,
    pub integer: &'static str,
    pub enumeration: &'static str,
    /// Are Enumeration variables read and set through the Int64 functions (FMI 3.0), rather
    /// than the Integer ones (FMI 2.0)?
    pub enumerations_as_int64: bool,
    /// The argument names of the directional derivative (unknowns, knowns, seed).
    pub derivative_arguments: [&'static str; 3],
    /// Why the directional and the adjoint derivatives are refused by a model that does not
    /// provide them (the capability flag of this edition's model description).
    pub no_directional_derivatives: &'static str,
    pub no_adjoint_derivatives: &'static str,
}

/// A time that SetTime must not go before (see [`Edition::set_time_limits`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeLimit {
    /// startTime.
    StartTime,
    /// The time of the second last CompletedIntegratorStep.
    SecondLastCompletedStep,
    /// The time of the last EnterEventMode.
    LastEvent,
    /// The time of an FMU state restored from its serialized form.
    Restored,
}

impl Edition {
    /// The name of function `f` in this edition. For a [`Func`] that stands for several
    /// functions (Get, Set, GetStatus, Clock) the caller names the function itself.
    pub fn name(&self, f: Func) -> &'static str {
        self.function_names[f as usize]
    }

    /// The name of `state` in this edition's text, for messages.
    pub fn state_name(&self, state: MachineState) -> &'static str {
        self.state_names[state as usize]
    }

    /// Is `f` allowed in `state` of an instance of this edition and interface type?
    pub fn allowed(&self, f: Func, interface: Interface, state: MachineState) -> bool {
        let mask = match interface {
            Interface::CoSimulation => self.co_simulation[f as usize],
            Interface::ModelExchange => self.model_exchange[f as usize],
        };
        mask & state.bit() != 0
    }

    /// The states of `interface` in which Set is allowed once initialization is over
    /// (stepComplete, Step Mode, Event Mode, Continuous-Time Mode): the running simulation,
    /// where Get and Set of Real values take their allocation-free paths. Read once per
    /// instance, so that the test of every communication step is one bit.
    pub fn running(&self, interface: Interface) -> States {
        let set = match interface {
            Interface::CoSimulation => self.co_simulation[Func::Set as usize],
            Interface::ModelExchange => self.model_exchange[Func::Set as usize],
        };
        States(set & !(INS | CFG | INI))
    }

    /// Can an instance of this edition and interface type be in `state`?
    pub fn has_state(&self, interface: Interface, state: MachineState) -> bool {
        let states = match interface {
            Interface::CoSimulation => self.co_simulation_states,
            Interface::ModelExchange => self.model_exchange_states,
        };
        states & state.bit() != 0
    }
}

/// A set of states (see [`Edition::running`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub fn contains(self, state: MachineState) -> bool {
        self.0 & state.bit() != 0
    }
}

const FUNCS: usize = Func::ALL.len();
const STATES: usize = MachineState::ALL.len();

/// The names of every function in FMI 2.0 (`fmi3` false) or FMI 3.0, by [`Func`], at compile
/// time: a name is one load at run time.
const fn function_names(fmi3: bool) -> [&'static str; FUNCS] {
    let mut names = [""; FUNCS];
    let mut i = 0;
    while i < FUNCS {
        let (n2, n3) = Func::ALL[i].names();
        names[i] = if fmi3 { n3 } else { n2 };
        i += 1;
    }
    names
}

/// The names of every state in FMI 2.0 (`fmi3` false) or FMI 3.0, by [`MachineState`].
const fn state_names(fmi3: bool) -> [&'static str; STATES] {
    let mut names = [""; STATES];
    let mut i = 0;
    while i < STATES {
        let (n2, n3) = MachineState::ALL[i].names();
        names[i] = if fmi3 { n3 } else { n2 };
        i += 1;
    }
    names
}

/// The calling-sequence table of [`super::tables`] of FMI 2.0 (`fmi3` false) or FMI 3.0, for
/// co-simulation or Model Exchange, as an array by [`Func`], at compile time.
const fn table(fmi3: bool, model_exchange: bool) -> [u16; FUNCS] {
    let mut masks = [0; FUNCS];
    let mut i = 0;
    while i < FUNCS {
        let f = Func::ALL[i];
        masks[i] = match (fmi3, model_exchange) {
            (false, false) => f.mask(),
            (false, true) => f.mask_me(),
            (true, false) => f.mask_cs3(),
            (true, true) => f.mask_me3(),
        };
        i += 1;
    }
    masks
}

/// FMI 2.0.
pub static FMI2: Edition = Edition {
    version: Version::Fmi2,
    title: "FMI 2.0",
    function_names: function_names(false),
    state_names: state_names(false),
    co_simulation: table(false, false),
    model_exchange: table(false, true),
    co_simulation_states: ALL_STATES & !(EM | CTM | SM | CFG),
    model_exchange_states: ALL_STATES & !(SC | SF | SCA | SM | CFG),
    instance_of: "a",
    error_state: MachineState::Error,
    initialized_co_simulation: MachineState::StepComplete,
    discarded_step: Some(MachineState::StepFailed),
    co_simulation_event_mode: None,
    escape,
    time_variable: false,
    get_real: "fmi2GetReal",
    set_real: "fmi2SetReal",
    set_time_limits: &[TimeLimit::LastEvent],
    set_time_names_state: true,
    fmu_state: "FMUstate",
    real: "Real",
    integer: "Integer",
    enumeration: "Enumeration",
    enumerations_as_int64: false,
    derivative_arguments: ["vUnknown_ref", "vKnown_ref", "dvKnown"],
    no_directional_derivatives:
        "directional derivatives are not provided (providesDirectionalDerivative=false)",
    // FMI 2.0 has no adjoint derivatives (no function asks for them)
    no_adjoint_derivatives:
        "directional derivatives are not provided (providesDirectionalDerivative=false)",
};

/// FMI 3.0.
pub static FMI3: Edition = Edition {
    version: Version::Fmi3,
    title: "FMI 3.0",
    function_names: function_names(true),
    state_names: state_names(true),
    co_simulation: table(true, false),
    model_exchange: table(true, true),
    // no `error` state (an fmi3Error enters Terminated) and no Step Discarded (a discarded
    // fmi3DoStep stays in Step Mode); no Event Mode in Co-Simulation (hasEventMode=false)
    co_simulation_states: ALL_STATES & !(SC | SF | SCA | ERR | FAT | EM | CTM),
    model_exchange_states: ALL_STATES & !(SC | SF | SCA | ERR | FAT | SM),
    instance_of: "an FMI 3.0",
    error_state: MachineState::Terminated,
    initialized_co_simulation: MachineState::StepMode,
    discarded_step: None,
    co_simulation_event_mode: Some("this Co-Simulation FMU has no Event Mode (hasEventMode=false)"),
    escape: escape3,
    time_variable: true,
    get_real: "fmi3GetFloat64",
    set_real: "fmi3SetFloat64",
    set_time_limits: &[
        TimeLimit::StartTime,
        TimeLimit::SecondLastCompletedStep,
        TimeLimit::LastEvent,
        TimeLimit::Restored,
    ],
    set_time_names_state: false,
    fmu_state: "FMUState",
    real: "Float64",
    integer: "Int32",
    enumeration: "Enumeration (Int64)",
    enumerations_as_int64: true,
    derivative_arguments: ["unknowns", "knowns", "seed"],
    no_directional_derivatives:
        "directional derivatives are not provided (providesDirectionalDerivatives=false)",
    no_adjoint_derivatives:
        "adjoint derivatives are not provided (providesAdjointDerivatives=false)",
};

#[cfg(test)]
mod tests {
    use super::*;
    use MachineState::*;

    #[test]
    fn each_edition_allows_functions_only_in_states_its_instances_can_be_in() {
        for e in [&FMI2, &FMI3] {
            for i in [Interface::CoSimulation, Interface::ModelExchange] {
                for f in Func::ALL {
                    for s in MachineState::ALL {
                        // the 3.0 Co-Simulation table has rows for Event Mode, which an
                        // instance without Event Mode (hasEventMode=false) never enters
                        let never_entered = i == Interface::CoSimulation
                            && s == EventMode
                            && e.co_simulation_event_mode.is_some();
                        if e.allowed(f, i, s) && !never_entered {
                            assert!(e.has_state(i, s), "{}: {f:?} in {s:?} ({i:?})", e.title);
                        }
                    }
                }
                assert!(e.has_state(i, e.error_state), "{} {i:?}", e.title);
                assert!(!e.has_state(i, Fatal) || e.version == Version::Fmi2);
            }
            let cs = Interface::CoSimulation;
            assert!(e.has_state(cs, e.initialized_co_simulation), "{}", e.title);
            assert!(e.discarded_step.is_none_or(|s| e.has_state(cs, s)));
        }
    }

    #[test]
    fn a_function_an_edition_allows_somewhere_has_a_name_of_that_edition() {
        for (e, prefix, other) in [
            (&FMI2, "fmi2", "(FMI 3.0 only)"),
            (&FMI3, "fmi3", "(FMI 2.0 only)"),
        ] {
            for f in Func::ALL {
                let anywhere = [Interface::CoSimulation, Interface::ModelExchange]
                    .into_iter()
                    .any(|i| MachineState::ALL.into_iter().any(|s| e.allowed(f, i, s)));
                let name = e.name(f);
                if anywhere {
                    assert!(
                        name.starts_with(prefix) && !name.contains(other),
                        "{}: {f:?} is allowed but named {name}",
                        e.title
                    );
                }
            }
        }
        // the names that differ by more than the prefix
        assert_eq!(
            FMI3.name(Func::DeSerializeFmuState),
            "fmi3DeserializeFMUState"
        );
        assert_eq!(
            FMI3.name(Func::NewDiscreteStates),
            "fmi3UpdateDiscreteStates"
        );
        assert_eq!(
            FMI3.name(Func::GetDerivatives),
            "fmi3GetContinuousStateDerivatives"
        );
        assert_eq!(FMI2.name(Func::GetFmuState), "fmi2GetFMUstate");
    }
}
