//! The FMI 3.0 state machines as one table: for every function of the common, the
//! Co-Simulation and the Model Exchange interface, the states in which a call is allowed, per
//! interface (FMI 3.0.1, sections 3.2 (Model Exchange) and 4.2 (Co-Simulation), the state
//! machines and their tables), side by side.
//!
//! Decisions where the standard leaves room, all toward strictness:
//! - Scheduled Execution is not implemented (`fmi3InstantiateScheduledExecution` refuses), so
//!   Clock Activation Mode is never entered; neither are Configuration and Reconfiguration
//!   Mode (no structural parameters), Intermediate Update Mode (no intermediate update
//!   callback is ever called) and Step Discarded (a step never returns `fmi3Discard`). Those
//!   states exist in the table so that it can be compared with the standard's, and the
//!   functions that would lead into them refuse with a message.
//! - `error` and `fatal` are states, as in FMI 2.0: after `fmi3Error` from a failed step or
//!   event iteration only the diagnostic gets, the FMU-state functions, `fmi3Reset` and
//!   `fmi3FreeInstance` are allowed; after `fmi3Fatal` only `fmi3FreeInstance`.
//! - A refused call (wrong state, bad argument) changes nothing: the instance stays where it
//!   was and can go on.
//! - Event Mode in Co-Simulation exists only for an instance created with `eventModeUsed`;
//!   `fmi3EnterEventMode` of a Co-Simulation instance without it is refused by its body.
//! - The standard lists the allowed calls per state (sections 2.3, 3.2.1, 4.2.1), and the table
//!   follows those lists: `fmi3SetTime` only in Continuous-Time Mode, the nominals not before
//!   Initialization Mode. The error state has the rows of Terminated (the standard sends an
//!   instance to Terminated after `fmi3Error`; this layer keeps its own state, where
//!   restoring an FMU state also works). `tests/c_abi_fmi3_state_table.rs` compares the table
//!   with the standard's lists written out separately (`tests/common/standard3.rs`).
//! - One departure toward leniency: `fmi3GetNumberOfContinuousStates` and
//!   `fmi3GetNumberOfEventIndicators` are allowed in every state of a Model Exchange instance
//!   (not only in Instantiated and Event Mode, as the standard lists them; fatal excepted).
//!   They are pure queries whose answer never changes, the Reference FMUs allow them in every
//!   state, and masters call them elsewhere: the Rust `fmusim` 0.8.0 calls
//!   `fmi3GetNumberOfContinuousStates` in Continuous-Time Mode and failed on the strict table
//!   (issue 21). They stay Model Exchange functions (refused by a Co-Simulation instance).
//! - Where else the Reference FMUs (`src/fmi3Functions.c`, the `MASK_` of each function) allow
//!   a query this table refuses, the refusal is kept on purpose: `fmi3Get{VariableType}` in
//!   Instantiated (the standard lists no get there, 2.3.2; the calculated variables have no
//!   value before initialization, and a start value is in modelDescription.xml), the clock,
//!   interval and shift queries in every state (this FMU has no clocks: refused whatever the
//!   state). Their other extra states are calls that change something (`fmi3SetTime` in Event
//!   Mode, sets in Terminated) or states this FMU never enters.

use std::fmt;

pub use crate::interface::Interface;
use crate::model::Model;
use crate::snapshot::MachineState;
use crate::standard::{Phase, Standard};
use crate::variables::Extras;

/// A state of an FMI 3.0 instance (the standard's `Start and End` is the absence of an
/// instance). The discriminants are the codes of a serialized FMU state: new states go at the
/// end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum State {
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    StepDiscarded,
    ClockActivationMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
    Terminated,
    Error,
    Fatal,
}

impl State {
    /// Every state, in the order of the standard's tables.
    pub const ALL: [State; 13] = [
        State::Instantiated,
        State::ConfigurationMode,
        State::InitializationMode,
        State::EventMode,
        State::ContinuousTimeMode,
        State::StepMode,
        State::StepDiscarded,
        State::ClockActivationMode,
        State::IntermediateUpdateMode,
        State::ReconfigurationMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The name used by the standard (and in every message).
    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::ConfigurationMode => "Configuration Mode",
            State::InitializationMode => "Initialization Mode",
            State::EventMode => "Event Mode",
            State::ContinuousTimeMode => "Continuous-Time Mode",
            State::StepMode => "Step Mode",
            State::StepDiscarded => "Step Discarded",
            State::ClockActivationMode => "Clock Activation Mode",
            State::IntermediateUpdateMode => "Intermediate Update Mode",
            State::ReconfigurationMode => "Reconfiguration Mode",
            State::Terminated => "Terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The states an instance of each interface can be in.
pub const fn states_of(interface: Interface) -> States {
    match interface {
        Interface::ModelExchange => States::of(&[
            Instantiated,
            ConfigurationMode,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            ReconfigurationMode,
            Terminated,
            Error,
            Fatal,
        ]),
        Interface::CoSimulation => States::of(&[
            Instantiated,
            ConfigurationMode,
            InitializationMode,
            EventMode,
            StepMode,
            StepDiscarded,
            IntermediateUpdateMode,
            ReconfigurationMode,
            Terminated,
            Error,
            Fatal,
        ]),
    }
}

impl MachineState for State {
    const INSTANTIATED: State = State::Instantiated;
    const INITIALIZATION_MODE: State = State::InitializationMode;
    const EVENT_MODE: State = State::EventMode;
    const CONTINUOUS_TIME_MODE: State = State::ContinuousTimeMode;
    const ERROR: State = State::Error;
    const FATAL: State = State::Fatal;
    const MAGIC: [u8; 8] = *b"FMI3RSST";

    fn phase(self) -> Phase {
        match self {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::EventMode => Phase::Event,
            State::ContinuousTimeMode => Phase::ContinuousTime,
            State::StepMode => Phase::Step,
            State::Terminated => Phase::Terminated,
            State::Error => Phase::Error,
            State::Fatal => Phase::Fatal,
            State::ConfigurationMode
            | State::StepDiscarded
            | State::ClockActivationMode
            | State::IntermediateUpdateMode
            | State::ReconfigurationMode => Phase::Other,
        }
    }

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(code: u8) -> Option<State> {
        State::ALL.iter().copied().find(|s| *s as u8 == code)
    }

    fn exists_for(self, interface: Interface) -> bool {
        states_of(interface).contains(self)
    }

    fn can_be_saved(self) -> bool {
        self != State::Fatal
    }

    fn has_model(self) -> Option<bool> {
        match self {
            State::Instantiated | State::ConfigurationMode | State::InitializationMode => {
                Some(false)
            }
            State::Error | State::Fatal => None,
            _ => Some(true),
        }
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

/// An FMI 3.0 function that takes an instance (`fmi3GetVersion` and the three instantiate
/// functions take none). New functions go at the end (the table is indexed by `Call`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat32,
    GetFloat64,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetInt32,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBoolean,
    GetString,
    GetBinary,
    GetClock,
    SetFloat32,
    SetFloat64,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetInt32,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBoolean,
    SetString,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeserializeFmuState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
}

use State::{
    ConfigurationMode, ContinuousTimeMode, Error, EventMode, Fatal, InitializationMode,
    Instantiated, IntermediateUpdateMode, ReconfigurationMode, StepDiscarded, StepMode, Terminated,
};

/// Co-Simulation: every state but fatal.
const CS_ANY: &[State] = &[
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    StepMode,
    StepDiscarded,
    IntermediateUpdateMode,
    ReconfigurationMode,
    Terminated,
    Error,
];
/// Model Exchange: every state but fatal.
const ME_ANY: &[State] = &[
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    ReconfigurationMode,
    Terminated,
    Error,
];
/// Where values can be read (in error for diagnostics only).
const CS_GET: &[State] = &[
    InitializationMode,
    EventMode,
    StepMode,
    StepDiscarded,
    IntermediateUpdateMode,
    Terminated,
    Error,
];
const ME_GET: &[State] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Where Float64 values can be written (which variable in which state: see `Instance::set`).
const CS_SET_FLOAT: &[State] = &[
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    ReconfigurationMode,
];
const ME_SET_FLOAT: &[State] = &[
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    ReconfigurationMode,
];
/// Where values of the other types can be written (not in Continuous-Time Mode).
const CS_SET_OTHER: &[State] = CS_SET_FLOAT;
const ME_SET_OTHER: &[State] = &[
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    ReconfigurationMode,
];
/// Directional and adjoint derivatives.
const CS_DERIVATIVE: &[State] = &[
    InitializationMode,
    EventMode,
    StepMode,
    IntermediateUpdateMode,
    Terminated,
];
const ME_DERIVATIVE: &[State] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];
/// Model Exchange: where states, derivatives and event indicators can be read.
const ME_EVALUATE: &[State] = &[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Clocks (this FMU has none: the bodies refuse every value reference): `fmi3GetClock` and
/// `fmi3SetClock` in Event Mode, the intervals also in Initialization Mode, the shifts and the
/// setting of intervals in Initialization Mode only (FMI 3.0.1, 2.3.3 and 2.3.5).
const CLOCK: &[State] = &[EventMode];
const GET_INTERVAL: &[State] = &[InitializationMode, EventMode];
const INITIALIZATION_ONLY: &[State] = &[InitializationMode];

/// THE table: every function, its C name and the states in which it may be called, for a
/// Co-Simulation instance and for a Model Exchange instance. Entry `i` is `Call` number `i`
/// (checked by a unit test).
#[rustfmt::skip]
pub const TABLE: &[(Call, &str, States, States)] = &[
    //                                                                         Co-Simulation                      Model Exchange
    (Call::SetDebugLogging,                 "fmi3SetDebugLogging",                 States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::FreeInstance,                    "fmi3FreeInstance",                    States::of(&[Instantiated, ConfigurationMode, InitializationMode, EventMode, StepMode, StepDiscarded, IntermediateUpdateMode, ReconfigurationMode, Terminated, Error, Fatal]),
                                                                                                                      States::of(&[Instantiated, ConfigurationMode, InitializationMode, EventMode, ContinuousTimeMode, ReconfigurationMode, Terminated, Error, Fatal])),
    (Call::EnterInitializationMode,         "fmi3EnterInitializationMode",         States::of(&[Instantiated]),       States::of(&[Instantiated])),
    (Call::ExitInitializationMode,          "fmi3ExitInitializationMode",          States::of(&[InitializationMode]), States::of(&[InitializationMode])),
    (Call::EnterEventMode,                  "fmi3EnterEventMode",                  States::of(&[StepMode]),           States::of(&[ContinuousTimeMode])),
    (Call::Terminate,                       "fmi3Terminate",                       States::of(&[EventMode, StepMode, StepDiscarded]), States::of(&[EventMode, ContinuousTimeMode])),
    (Call::Reset,                           "fmi3Reset",                           States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::GetFloat32,                      "fmi3GetFloat32",                      States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetFloat64,                      "fmi3GetFloat64",                      States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetInt8,                         "fmi3GetInt8",                         States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetUInt8,                        "fmi3GetUInt8",                        States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetInt16,                        "fmi3GetInt16",                        States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetUInt16,                       "fmi3GetUInt16",                       States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetInt32,                        "fmi3GetInt32",                        States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetUInt32,                       "fmi3GetUInt32",                       States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetInt64,                        "fmi3GetInt64",                        States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetUInt64,                       "fmi3GetUInt64",                       States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetBoolean,                      "fmi3GetBoolean",                      States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetString,                       "fmi3GetString",                       States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetBinary,                       "fmi3GetBinary",                       States::of(CS_GET),                States::of(ME_GET)),
    (Call::GetClock,                        "fmi3GetClock",                        States::of(CLOCK),                 States::of(CLOCK)),
    (Call::SetFloat32,                      "fmi3SetFloat32",                      States::of(CS_SET_FLOAT),          States::of(ME_SET_FLOAT)),
    (Call::SetFloat64,                      "fmi3SetFloat64",                      States::of(CS_SET_FLOAT),          States::of(ME_SET_FLOAT)),
    (Call::SetInt8,                         "fmi3SetInt8",                         States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetUInt8,                        "fmi3SetUInt8",                        States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetInt16,                        "fmi3SetInt16",                        States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetUInt16,                       "fmi3SetUInt16",                       States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetInt32,                        "fmi3SetInt32",                        States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetUInt32,                       "fmi3SetUInt32",                       States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetInt64,                        "fmi3SetInt64",                        States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetUInt64,                       "fmi3SetUInt64",                       States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetBoolean,                      "fmi3SetBoolean",                      States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetString,                       "fmi3SetString",                       States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetBinary,                       "fmi3SetBinary",                       States::of(CS_SET_OTHER),          States::of(ME_SET_OTHER)),
    (Call::SetClock,                        "fmi3SetClock",                        States::of(CLOCK),                 States::of(CLOCK)),
    (Call::GetNumberOfVariableDependencies, "fmi3GetNumberOfVariableDependencies", States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::GetVariableDependencies,         "fmi3GetVariableDependencies",         States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::GetFmuState,                     "fmi3GetFMUState",                     States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::SetFmuState,                     "fmi3SetFMUState",                     States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::FreeFmuState,                    "fmi3FreeFMUState",                    States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::SerializedFmuStateSize,          "fmi3SerializedFMUStateSize",          States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::SerializeFmuState,               "fmi3SerializeFMUState",               States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::DeserializeFmuState,             "fmi3DeserializeFMUState",             States::of(CS_ANY),                States::of(ME_ANY)),
    (Call::GetDirectionalDerivative,        "fmi3GetDirectionalDerivative",        States::of(CS_DERIVATIVE),         States::of(ME_DERIVATIVE)),
    (Call::GetAdjointDerivative,            "fmi3GetAdjointDerivative",            States::of(CS_DERIVATIVE),         States::of(ME_DERIVATIVE)),
    (Call::EnterConfigurationMode,          "fmi3EnterConfigurationMode",          States::of(&[Instantiated, StepMode, EventMode]), States::of(&[Instantiated, EventMode])),
    (Call::ExitConfigurationMode,           "fmi3ExitConfigurationMode",           States::of(&[ConfigurationMode, ReconfigurationMode]), States::of(&[ConfigurationMode, ReconfigurationMode])),
    (Call::GetIntervalDecimal,              "fmi3GetIntervalDecimal",              States::of(GET_INTERVAL), States::of(GET_INTERVAL)),
    (Call::GetIntervalFraction,             "fmi3GetIntervalFraction",             States::of(GET_INTERVAL), States::of(GET_INTERVAL)),
    (Call::GetShiftDecimal,                 "fmi3GetShiftDecimal",                 States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::GetShiftFraction,                "fmi3GetShiftFraction",                States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::SetIntervalDecimal,              "fmi3SetIntervalDecimal",              States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::SetIntervalFraction,             "fmi3SetIntervalFraction",             States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::SetShiftDecimal,                 "fmi3SetShiftDecimal",                 States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::SetShiftFraction,                "fmi3SetShiftFraction",                States::of(INITIALIZATION_ONLY), States::of(INITIALIZATION_ONLY)),
    (Call::EvaluateDiscreteStates,          "fmi3EvaluateDiscreteStates",          States::of(&[EventMode]),          States::of(&[EventMode])),
    (Call::UpdateDiscreteStates,            "fmi3UpdateDiscreteStates",            States::of(&[EventMode]),          States::of(&[EventMode])),
    (Call::EnterContinuousTimeMode,         "fmi3EnterContinuousTimeMode",         States::NONE,                      States::of(&[EventMode])),
    (Call::CompletedIntegratorStep,         "fmi3CompletedIntegratorStep",         States::NONE,                      States::of(&[ContinuousTimeMode])),
    (Call::SetTime,                         "fmi3SetTime",                         States::NONE,                      States::of(&[ContinuousTimeMode])),
    (Call::SetContinuousStates,             "fmi3SetContinuousStates",             States::NONE,                      States::of(&[ContinuousTimeMode])),
    (Call::GetContinuousStateDerivatives,   "fmi3GetContinuousStateDerivatives",   States::NONE,                      States::of(ME_EVALUATE)),
    (Call::GetEventIndicators,              "fmi3GetEventIndicators",              States::NONE,                      States::of(ME_EVALUATE)),
    (Call::GetContinuousStates,             "fmi3GetContinuousStates",             States::NONE,                      States::of(ME_EVALUATE)),
    (Call::GetNominalsOfContinuousStates,   "fmi3GetNominalsOfContinuousStates",   States::NONE,                      States::of(ME_EVALUATE)),
    (Call::GetNumberOfEventIndicators,      "fmi3GetNumberOfEventIndicators",      States::NONE,                      States::of(ME_ANY)),
    (Call::GetNumberOfContinuousStates,     "fmi3GetNumberOfContinuousStates",     States::NONE,                      States::of(ME_ANY)),
    (Call::EnterStepMode,                   "fmi3EnterStepMode",                   States::of(&[EventMode]),          States::NONE),
    (Call::GetOutputDerivatives,            "fmi3GetOutputDerivatives",            States::of(&[StepMode, StepDiscarded, Terminated, Error]), States::NONE),
    (Call::DoStep,                          "fmi3DoStep",                          States::of(&[StepMode]),           States::NONE),
    (Call::ActivateModelPartition,          "fmi3ActivateModelPartition",          States::NONE,                      States::NONE),
];

impl Call {
    /// The C name of the function.
    pub fn name(self) -> &'static str {
        TABLE[self as usize].1
    }

    /// The states in which the function may be called by an instance of `interface`.
    pub fn allowed(self, interface: Interface) -> States {
        match interface {
            Interface::CoSimulation => TABLE[self as usize].2,
            Interface::ModelExchange => TABLE[self as usize].3,
        }
    }

    /// The interfaces the function belongs to, for messages.
    pub fn interfaces(self) -> &'static str {
        let (cs, me) = (TABLE[self as usize].2, TABLE[self as usize].3);
        match (cs.is_empty(), me.is_empty()) {
            (false, true) => "Co-Simulation",
            (true, false) => "Model Exchange",
            (true, true) => "Scheduled Execution",
            (false, false) => "Co-Simulation and Model Exchange",
        }
    }
}

impl fmt::Display for Call {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The name of the instantiate function of an interface.
pub const fn instantiate_name(interface: Interface) -> &'static str {
    match interface {
        Interface::ModelExchange => "fmi3InstantiateModelExchange",
        Interface::CoSimulation => "fmi3InstantiateCoSimulation",
    }
}

/// The variables FMI 3.0 adds to `M`'s table, computed once at compile time (every get and set
/// looks them up).
struct Layout<M>(std::marker::PhantomData<M>);

impl<M: Model> Layout<M> {
    const EXTRAS: Extras = {
        let layout = model_description::fmi3_layout(&M::INFO, M::VARIABLES);
        Extras {
            time: Some(layout.time_vr),
            first_event_indicator: layout.first_event_indicator_vr,
            event_indicators: layout.event_indicators,
        }
    };
}

/// FMI 3.0 as the shared instance code sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fmi3;

impl Standard for Fmi3 {
    type State = State;
    type Call = Call;
    const VERSION: &'static str = "FMI 3.0";
    const PREFIX: &'static str = "fmi3";
    const FMU_STATE_TYPE: &'static str = "fmi3FMUState";
    const SET_FMU_STATE: &'static str = "fmi3SetFMUState";
    const RESET: &'static str = "fmi3Reset";
    const FREE_INSTANCE: &'static str = "fmi3FreeInstance";
    const SERIALIZED_FMU_STATE_SIZE: &'static str = "fmi3SerializedFMUStateSize";
    const EXIT_INITIALIZATION_MODE: &'static str = "fmi3ExitInitializationMode";
    const CAN_GET_AND_SET_FMU_STATE: &'static str = "canGetAndSetFMUState";
    const CAN_SERIALIZE_FMU_STATE: &'static str = "canSerializeFMUState";

    fn extras<M: Model>() -> Extras {
        Layout::<M>::EXTRAS
    }

    fn interface_name(interface: Interface) -> String {
        format!("{interface} ({})", instantiate_name(interface))
    }

    fn refusal(call: Call, interface: Interface, state: State) -> Option<String> {
        let allowed = call.allowed(interface);
        if allowed.contains(state) {
            return None;
        }
        let hint = if state == State::Fatal {
            "; after fmi3Fatal only fmi3FreeInstance is allowed"
        } else {
            ""
        };
        Some(if allowed.is_empty() {
            format!(
                "{call}: not allowed: it is a function of {} and this instance was created with {}{hint}",
                call.interfaces(),
                instantiate_name(interface)
            )
        } else {
            format!(
                "{call}: not allowed in state {state} of a {interface} instance (allowed in: {allowed}){hint}"
            )
        })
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
            assert!(name.starts_with("fmi3"));
        }
        assert_eq!(TABLE.len(), Call::ActivateModelPartition as usize + 1);
    }

    #[test]
    fn only_free_instance_is_allowed_in_fatal() {
        for &(call, name, cs, me) in TABLE {
            for states in [cs, me] {
                if !states.is_empty() {
                    assert_eq!(
                        states.contains(State::Fatal),
                        call == Call::FreeInstance,
                        "{name}"
                    );
                }
            }
        }
    }

    #[test]
    fn each_column_names_only_states_of_its_interface() {
        for &(_, name, cs, me) in TABLE {
            for s in State::ALL {
                assert!(!cs.contains(s) || states_of(Cs).contains(s), "{name}: {s}");
                assert!(!me.contains(s) || states_of(Me).contains(s), "{name}: {s}");
            }
        }
    }

    #[test]
    fn state_codes_round_trip() {
        for s in State::ALL {
            assert_eq!(State::from_code(s.code()), Some(s));
        }
        assert_eq!(State::from_code(200), None);
    }
}
