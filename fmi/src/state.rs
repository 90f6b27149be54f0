//! The calling-sequence state machine of FMI 2.0 co-simulation (spec §4.2.4), as one table.

use serde::{Deserialize, Serialize};

/// States of a co-simulation slave. `StepInProgress` never occurs: fmi2DoStep is synchronous.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl MachineState {
    fn bit(self) -> u16 {
        1 << (self as u16)
    }

    /// The spec's name of the state, for messages.
    pub fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "instantiated",
            MachineState::InitializationMode => "initializationMode",
            MachineState::StepComplete => "stepComplete",
            MachineState::StepFailed => "stepFailed",
            MachineState::StepCanceled => "stepCanceled",
            MachineState::Terminated => "terminated",
            MachineState::Error => "error",
            MachineState::Fatal => "fatal",
        }
    }
}

/// The FMI functions whose admissibility depends on the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

const INS: u16 = 1 << MachineState::Instantiated as u16;
const INI: u16 = 1 << MachineState::InitializationMode as u16;
const SC: u16 = 1 << MachineState::StepComplete as u16;
const SF: u16 = 1 << MachineState::StepFailed as u16;
const SCA: u16 = 1 << MachineState::StepCanceled as u16;
const TER: u16 = 1 << MachineState::Terminated as u16;
const ERR: u16 = 1 << MachineState::Error as u16;

impl Func {
    /// The states in which the function may be called (the table of spec §4.2.4; the same masks
    /// as the Reference FMUs). fmi2GetXXX stays allowed in `error` for diagnosis.
    fn mask(self) -> u16 {
        use Func::*;
        match self {
            SetDebugLogging => INS | INI | SC | SF | SCA | TER | ERR,
            SetupExperiment => INS,
            EnterInitializationMode => INS,
            ExitInitializationMode => INI,
            Terminate => SC | SF,
            Reset => INS | INI | SC | SF | SCA | TER | ERR,
            Get => INI | SC | SF | SCA | TER | ERR,
            Set => INS | INI | SC,
            GetFmuState | SetFmuState | FreeFmuState => INS | INI | SC | SF | SCA | TER | ERR,
            SerializedFmuStateSize | SerializeFmuState | DeSerializeFmuState => {
                INS | INI | SC | SF | SCA | TER | ERR
            }
            GetDirectionalDerivative => INI | SC | SF | SCA | TER | ERR,
            SetRealInputDerivatives => INS | INI | SC,
            GetRealOutputDerivatives => SC | SF | SCA | TER | ERR,
            DoStep => SC,
            CancelStep => 0, // only in stepInProgress, which never occurs
            GetStatus => SC | SF | TER,
        }
    }

    /// Is the function allowed in `state`?
    pub fn allowed_in(self, state: MachineState) -> bool {
        self.mask() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use MachineState::*;

    #[test]
    fn table_matches_the_spec_for_the_main_path() {
        assert!(Func::SetupExperiment.allowed_in(Instantiated));
        assert!(!Func::SetupExperiment.allowed_in(InitializationMode));
        assert!(Func::ExitInitializationMode.allowed_in(InitializationMode));
        assert!(!Func::DoStep.allowed_in(InitializationMode));
        assert!(Func::DoStep.allowed_in(StepComplete));
        assert!(!Func::DoStep.allowed_in(StepFailed));
        assert!(!Func::Get.allowed_in(Instantiated));
        assert!(Func::Get.allowed_in(Error));
        assert!(!Func::Set.allowed_in(Terminated));
        assert!(Func::Reset.allowed_in(Error));
        assert!(!Func::Reset.allowed_in(Fatal));
        assert!(!Func::Terminate.allowed_in(Instantiated));
        for s in [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
            Fatal,
        ] {
            assert!(!Func::CancelStep.allowed_in(s));
            assert!(!Func::DoStep.allowed_in(s) || s == StepComplete);
        }
    }
}
