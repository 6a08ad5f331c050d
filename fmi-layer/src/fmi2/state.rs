//! The FMI 2.0 state machines as one table: for every function of the common, the
//! Co-Simulation and the Model Exchange interface, the states in which a call is allowed for
//! each interface (FMI 2.0.4, section 4.2.4 for Co-Simulation, section 3.2.3 for Model
//! Exchange), side by side.
//!
//! The table follows the standard's "calling sequence" tables column by column, with one
//! deliberate addition: `fmi2FreeInstance` is also allowed in `fatal`, so that a master can
//! always release an instance (after `fmi2Fatal` nothing else works).
//! `stepInProgress` and `stepCanceled` exist in the table but are never entered: this FMU never
//! runs `fmi2DoStep` asynchronously (it never returns `fmi2Pending`).
//! A function of one interface is refused by an instance of the other one: its column is empty
//! (e.g. `fmi2DoStep` for Model Exchange, `fmi2SetTime` for Co-Simulation).

use std::fmt;

pub use crate::interface::Interface;
use crate::snapshot::MachineState;
use crate::standard::{Phase, Standard};

/// What FMI 2.0 says of an interface: its `fmi2Type` and the states of its state machine.
impl Interface {
    /// The interface of an `fmi2Type` value (`fmi2ModelExchange` = 0, `fmi2CoSimulation` = 1).
    pub const fn from_fmu_type(fmu_type: u32) -> Option<Interface> {
        match fmu_type {
            0 => Some(Interface::ModelExchange),
            1 => Some(Interface::CoSimulation),
            _ => None,
        }
    }

    /// The `fmi2Type` value.
    pub const fn fmu_type(self) -> u32 {
        match self {
            Interface::ModelExchange => 0,
            Interface::CoSimulation => 1,
        }
    }

    /// The name of the `fmi2Type` value.
    pub const fn type_name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "fmi2ModelExchange",
            Interface::CoSimulation => "fmi2CoSimulation",
        }
    }

    /// The states an instance of this interface can be in.
    pub const fn states(self) -> States {
        match self {
            Interface::ModelExchange => States::of(&[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
                Fatal,
            ]),
            Interface::CoSimulation => States::of(&[
                Instantiated,
                InitializationMode,
                StepComplete,
                StepInProgress,
                StepFailed,
                StepCanceled,
                Terminated,
                Error,
                Fatal,
            ]),
        }
    }
}

/// A state of an FMU instance (the standard's `startAndEnd` is the absence of an instance).
/// The discriminants are the codes of a serialized FMU state: new states go at the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    /// Model Exchange: Event Mode.
    EventMode,
    /// Model Exchange: Continuous-Time Mode.
    ContinuousTimeMode,
}

impl State {
    /// Every state an instance can be in, in the order of the standard's tables (the Model
    /// Exchange modes next to the Co-Simulation step states).
    pub const ALL: [State; 11] = [
        State::Instantiated,
        State::InitializationMode,
        State::EventMode,
        State::ContinuousTimeMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The name used by the standard (and in every message).
    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepInProgress => "stepInProgress",
            State::StepFailed => "stepFailed",
            State::StepCanceled => "stepCanceled",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
            State::EventMode => "eventMode",
            State::ContinuousTimeMode => "continuousTimeMode",
        }
    }

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// What FMU states and their byte format need of an FMI 2.0 state.
impl MachineState for State {
    const INSTANTIATED: State = State::Instantiated;
    const INITIALIZATION_MODE: State = State::InitializationMode;
    const EVENT_MODE: State = State::EventMode;
    const CONTINUOUS_TIME_MODE: State = State::ContinuousTimeMode;
    const ERROR: State = State::Error;
    const FATAL: State = State::Fatal;
    const MAGIC: [u8; 8] = *b"FMI2RSST";

    fn phase(self) -> Phase {
        match self {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::EventMode => Phase::Event,
            State::ContinuousTimeMode => Phase::ContinuousTime,
            State::StepComplete => Phase::Step,
            State::Terminated => Phase::Terminated,
            State::Error => Phase::Error,
            State::Fatal => Phase::Fatal,
            State::StepInProgress | State::StepFailed | State::StepCanceled => Phase::Other,
        }
    }

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(code: u8) -> Option<State> {
        State::ALL.iter().copied().find(|s| *s as u8 == code)
    }

    fn exists_for(self, interface: Interface) -> bool {
        interface.states().contains(self)
    }

    fn can_be_saved(self) -> bool {
        !matches!(self, State::StepInProgress | State::Fatal)
    }

    fn has_model(self) -> Option<bool> {
        match self {
            State::Instantiated | State::InitializationMode => Some(false),
            State::StepComplete
            | State::StepFailed
            | State::StepCanceled
            | State::Terminated
            | State::EventMode
            | State::ContinuousTimeMode => Some(true),
            State::StepInProgress | State::Error | State::Fatal => None,
        }
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of states (a bit mask over [`State`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    /// No state (the column of a function that the interface does not have).
    pub const NONE: States = States(0);

    pub const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        States(bits)
    }

    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit() != 0
    }

    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl fmt::Display for States {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = State::ALL
            .iter()
            .filter(|s| self.contains(**s))
            .map(|s| s.name())
            .collect();
        if names.is_empty() {
            f.write_str("no state")
        } else {
            f.write_str(&names.join(", "))
        }
    }
}

/// An FMI 2.0 function of the common, the Co-Simulation or the Model Exchange interface that
/// takes an instance. (`fmi2GetTypesPlatform`, `fmi2GetVersion` and `fmi2Instantiate` take
/// none.) New functions go at the end (the table is indexed by `Call`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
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
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
}

use State::{
    ContinuousTimeMode, Error, EventMode, Fatal, InitializationMode, Instantiated, StepCanceled,
    StepComplete, StepFailed, StepInProgress, Terminated,
};

/// Co-Simulation: after instantiation, in every state but the running step and fatal.
const ANY_BUT_RUNNING: &[State] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
];
/// Co-Simulation: where values can be read: from initialization mode on.
const READABLE: &[State] = &[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
];
/// Co-Simulation: where values can be written (which variable in which state: see `Instance`).
const WRITABLE: &[State] = &[Instantiated, InitializationMode, StepComplete];
/// Co-Simulation: where the status of a step can be inquired.
const STEP_STATUS: &[State] = &[StepComplete, StepInProgress, StepFailed, Terminated];

/// Model Exchange: after instantiation, in every state but fatal.
const ME_ANY: &[State] = &[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Model Exchange: where values, states, derivatives and event indicators can be read (in
/// error "for debugging only", as the standard says).
const ME_READABLE: &[State] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Model Exchange: the two modes of a running simulation.
const ME_RUNNING: &[State] = &[EventMode, ContinuousTimeMode];

/// THE table: every function, its C name and the states in which it may be called, for a
/// Co-Simulation instance and for a Model Exchange instance.
/// Entry `i` is `Call` number `i` (checked by a unit test).
#[rustfmt::skip]
pub const TABLE: &[(Call, &str, States, States)] = &[
    //                                                                 Co-Simulation                          Model Exchange
    (Call::SetDebugLogging,           "fmi2SetDebugLogging",          States::of(&[Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error]),  States::of(ME_ANY)),
    (Call::FreeInstance,              "fmi2FreeInstance",             States::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error, Fatal]),  States::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error, Fatal])),
    (Call::SetupExperiment,           "fmi2SetupExperiment",          States::of(&[Instantiated]),                       States::of(&[Instantiated])),
    (Call::EnterInitializationMode,   "fmi2EnterInitializationMode",  States::of(&[Instantiated]),                       States::of(&[Instantiated])),
    (Call::ExitInitializationMode,    "fmi2ExitInitializationMode",   States::of(&[InitializationMode]),                       States::of(&[InitializationMode])),
    (Call::Terminate,                 "fmi2Terminate",                States::of(&[StepComplete, StepFailed]),                    States::of(ME_RUNNING)),
    (Call::Reset,                     "fmi2Reset",                    States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::GetReal,                   "fmi2GetReal",                  States::of(READABLE),                   States::of(ME_READABLE)),
    (Call::GetInteger,                "fmi2GetInteger",               States::of(READABLE),                   States::of(ME_READABLE)),
    (Call::GetBoolean,                "fmi2GetBoolean",               States::of(READABLE),                   States::of(ME_READABLE)),
    (Call::GetString,                 "fmi2GetString",                States::of(READABLE),                   States::of(ME_READABLE)),
    (Call::SetReal,                   "fmi2SetReal",                  States::of(WRITABLE),                   States::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode])),
    (Call::SetInteger,                "fmi2SetInteger",               States::of(WRITABLE),                   States::of(&[Instantiated, InitializationMode, EventMode])),
    (Call::SetBoolean,                "fmi2SetBoolean",               States::of(WRITABLE),                   States::of(&[Instantiated, InitializationMode, EventMode])),
    (Call::SetString,                 "fmi2SetString",                States::of(WRITABLE),                   States::of(&[Instantiated, InitializationMode, EventMode])),
    (Call::GetFmuState,               "fmi2GetFMUstate",              States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::SetFmuState,               "fmi2SetFMUstate",              States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::FreeFmuState,              "fmi2FreeFMUstate",             States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::SerializedFmuStateSize,    "fmi2SerializedFMUstateSize",   States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::SerializeFmuState,         "fmi2SerializeFMUstate",        States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::DeSerializeFmuState,       "fmi2DeSerializeFMUstate",      States::of(ANY_BUT_RUNNING),            States::of(ME_ANY)),
    (Call::GetDirectionalDerivative,  "fmi2GetDirectionalDerivative", States::of(READABLE),                   States::of(ME_READABLE)),
    (Call::SetRealInputDerivatives,   "fmi2SetRealInputDerivatives",  States::of(&[Instantiated, InitializationMode, StepComplete]),                 States::NONE),
    (Call::GetRealOutputDerivatives,  "fmi2GetRealOutputDerivatives", States::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),           States::NONE),
    (Call::DoStep,                    "fmi2DoStep",                   States::of(&[StepComplete]),                       States::NONE),
    (Call::CancelStep,                "fmi2CancelStep",               States::of(&[StepInProgress]),                       States::NONE),
    (Call::GetStatus,                 "fmi2GetStatus",                States::of(STEP_STATUS),                States::NONE),
    (Call::GetRealStatus,             "fmi2GetRealStatus",            States::of(STEP_STATUS),                States::NONE),
    (Call::GetIntegerStatus,          "fmi2GetIntegerStatus",         States::of(STEP_STATUS),                States::NONE),
    (Call::GetBooleanStatus,          "fmi2GetBooleanStatus",         States::of(STEP_STATUS),                States::NONE),
    (Call::GetStringStatus,           "fmi2GetStringStatus",          States::of(STEP_STATUS),                States::NONE),
    (Call::EnterEventMode,            "fmi2EnterEventMode",           States::NONE,                           States::of(ME_RUNNING)),
    (Call::NewDiscreteStates,         "fmi2NewDiscreteStates",        States::NONE,                           States::of(&[EventMode])),
    (Call::EnterContinuousTimeMode,   "fmi2EnterContinuousTimeMode",  States::NONE,                           States::of(&[EventMode])),
    (Call::CompletedIntegratorStep,   "fmi2CompletedIntegratorStep",  States::NONE,                           States::of(&[ContinuousTimeMode])),
    (Call::SetTime,                   "fmi2SetTime",                  States::NONE,                           States::of(ME_RUNNING)),
    (Call::SetContinuousStates,       "fmi2SetContinuousStates",      States::NONE,                           States::of(&[ContinuousTimeMode])),
    (Call::GetEventIndicators,        "fmi2GetEventIndicators",       States::NONE,                           States::of(ME_READABLE)),
    (Call::GetContinuousStates,       "fmi2GetContinuousStates",      States::NONE,                           States::of(ME_READABLE)),
    (Call::GetDerivatives,            "fmi2GetDerivatives",           States::NONE,                           States::of(ME_READABLE)),
    (Call::GetNominalsOfContinuousStates, "fmi2GetNominalsOfContinuousStates", States::NONE,                  States::of(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error])),
];

impl Call {
    /// The C name of the function.
    pub fn name(self) -> &'static str {
        TABLE[self as usize].1
    }

    /// The states in which the function may be called by an instance of `interface` (no
    /// state: the function does not belong to that interface).
    pub fn allowed(self, interface: Interface) -> States {
        match interface {
            Interface::CoSimulation => TABLE[self as usize].2,
            Interface::ModelExchange => TABLE[self as usize].3,
        }
    }

    /// The interfaces the function belongs to, for messages ("Co-Simulation", "Model
    /// Exchange", or both).
    pub fn interfaces(self) -> &'static str {
        let (cs, me) = (TABLE[self as usize].2, TABLE[self as usize].3);
        match (cs.is_empty(), me.is_empty()) {
            (false, true) => "Co-Simulation",
            (true, false) => "Model Exchange",
            _ => "Co-Simulation and Model Exchange",
        }
    }
}

/// FMI 2.0 as the shared instance code sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fmi2;

impl Standard for Fmi2 {
    type State = State;
    type Call = Call;
    const VERSION: &'static str = "FMI 2.0";
    const PREFIX: &'static str = "fmi2";
    const FMU_STATE_TYPE: &'static str = "fmi2FMUstate";
    const SET_FMU_STATE: &'static str = "fmi2SetFMUstate";
    const RESET: &'static str = "fmi2Reset";
    const FREE_INSTANCE: &'static str = "fmi2FreeInstance";
    const SERIALIZED_FMU_STATE_SIZE: &'static str = "fmi2SerializedFMUstateSize";
    const EXIT_INITIALIZATION_MODE: &'static str = "fmi2ExitInitializationMode";
    const CAN_GET_AND_SET_FMU_STATE: &'static str = "canGetAndSetFMUstate";
    const CAN_SERIALIZE_FMU_STATE: &'static str = "canSerializeFMUstate";

    fn interface_name(interface: Interface) -> String {
        format!("{interface} (fmuType = {})", interface.type_name())
    }

    fn refusal(call: Call, interface: Interface, state: State) -> Option<String> {
        let allowed = call.allowed(interface);
        if allowed.contains(state) {
            return None;
        }
        let hint = if state == State::Fatal {
            "; after fmi2Fatal only fmi2FreeInstance is allowed"
        } else {
            ""
        };
        Some(if allowed.is_empty() {
            format!(
                "{call}: not allowed in state {state}: it is a function of {} and this instance was created for {interface} (fmuType = {})",
                call.interfaces(),
                interface.type_name()
            ) + hint
        } else {
            format!(
                "{call}: not allowed in state {state} of a {interface} instance (allowed in: {allowed}){hint}"
            )
        })
    }
}

impl fmt::Display for Call {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Interface::{CoSimulation as Cs, ModelExchange as Me};

    #[test]
    fn table_is_indexed_by_call() {
        for (i, (call, name, _, _)) in TABLE.iter().enumerate() {
            assert_eq!(*call as usize, i, "{name} is at the wrong row");
            assert!(name.starts_with("fmi2"));
        }
        assert_eq!(
            TABLE.len(),
            Call::GetNominalsOfContinuousStates as usize + 1
        );
    }

    #[test]
    fn only_free_instance_is_allowed_in_fatal() {
        for &(call, name, cs, me) in TABLE {
            for states in [cs, me] {
                assert_eq!(
                    states.contains(State::Fatal),
                    call == Call::FreeInstance,
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn each_column_names_only_states_of_its_interface() {
        for &(_, name, cs, me) in TABLE {
            for s in State::ALL {
                assert!(!cs.contains(s) || Cs.states().contains(s), "{name}: {s}");
                assert!(!me.contains(s) || Me.states().contains(s), "{name}: {s}");
            }
            // every function belongs to at least one interface
            assert!(!(cs.is_empty() && me.is_empty()), "{name}");
        }
    }

    #[test]
    fn spot_checks_against_the_standard() {
        assert!(Call::DoStep.allowed(Cs) == States::of(&[State::StepComplete]));
        assert!(!Call::GetReal.allowed(Cs).contains(State::Instantiated));
        assert!(Call::GetReal.allowed(Cs).contains(State::Error));
        assert!(!Call::SetReal.allowed(Cs).contains(State::StepFailed));
        assert!(!Call::Terminate.allowed(Cs).contains(State::Instantiated));
        assert!(Call::Reset.allowed(Cs).contains(State::Error));
        assert!(!Call::GetStatus.allowed(Cs).contains(State::Instantiated));
        assert_eq!(
            Call::Terminate.allowed(Cs).to_string(),
            "stepComplete, stepFailed"
        );
    }

    #[test]
    fn spot_checks_against_the_model_exchange_table() {
        // FMI 2.0.4, section 3.2.3
        assert_eq!(
            Call::Terminate.allowed(Me).to_string(),
            "eventMode, continuousTimeMode"
        );
        assert_eq!(
            Call::SetReal.allowed(Me).to_string(),
            "instantiated, initializationMode, eventMode, continuousTimeMode"
        );
        assert!(!Call::SetInteger
            .allowed(Me)
            .contains(State::ContinuousTimeMode));
        assert!(Call::SetBoolean.allowed(Me).contains(State::EventMode));
        assert_eq!(
            Call::NewDiscreteStates.allowed(Me),
            States::of(&[State::EventMode])
        );
        assert_eq!(
            Call::CompletedIntegratorStep.allowed(Me),
            States::of(&[State::ContinuousTimeMode])
        );
        assert!(Call::GetDerivatives
            .allowed(Me)
            .contains(State::InitializationMode));
        assert!(!Call::GetDerivatives
            .allowed(Me)
            .contains(State::Instantiated));
        assert!(Call::GetNominalsOfContinuousStates
            .allowed(Me)
            .contains(State::Instantiated));
        assert!(!Call::GetNominalsOfContinuousStates
            .allowed(Me)
            .contains(State::InitializationMode));
        assert_eq!(
            Call::ExitInitializationMode.allowed(Me),
            Call::ExitInitializationMode.allowed(Cs)
        );
        // the functions of one interface only
        assert!(Call::DoStep.allowed(Me).is_empty());
        assert!(Call::SetRealInputDerivatives.allowed(Me).is_empty());
        assert!(Call::SetTime.allowed(Cs).is_empty());
        assert_eq!(Call::SetTime.interfaces(), "Model Exchange");
        assert_eq!(Call::DoStep.interfaces(), "Co-Simulation");
        assert_eq!(
            Call::GetReal.interfaces(),
            "Co-Simulation and Model Exchange"
        );
    }

    #[test]
    fn state_codes_round_trip_and_keep_their_values() {
        for s in State::ALL {
            assert_eq!(State::from_code(s.code()), Some(s));
        }
        assert_eq!(State::from_code(200), None);
        // the codes of serialized states written before Model Exchange existed
        assert_eq!(State::StepFailed.code(), 4);
        assert_eq!(State::Error.code(), 7);
        assert_eq!(State::EventMode.code(), 9);
        assert_eq!(State::ContinuousTimeMode.code(), 10);
    }

    #[test]
    fn interfaces_and_fmu_types() {
        assert_eq!(Interface::from_fmu_type(0), Some(Me));
        assert_eq!(Interface::from_fmu_type(1), Some(Cs));
        assert_eq!(Interface::from_fmu_type(2), None);
        for i in [Me, Cs] {
            assert_eq!(Interface::from_fmu_type(i.fmu_type()), Some(i));
        }
    }
}
