//! The state machines of the FMI 3.0 standard for Co-Simulation and Model Exchange, written
//! out for the tests from the text of the standard (FMI 3.0.1,
//! https://fmi-standard.org/docs/3.0.1/, sources modelica/fmi-standard tag v3.0.1), NOT from
//! fmi-layer/src/fmi3/state.rs.
//!
//! FMI 3.0 has no single calling-sequence table as FMI 2.0 had: every state lists its
//! "Allowed Function Calls" (section 2.3 "State Machine and Semantics" for the common states,
//! 3.2 "State Machine for Model Exchange" for Continuous-Time Mode, 4.2 "State Machine for
//! Co-Simulation" for Step Mode), and a super state's list applies to every state inside it:
//!
//! - 2.3.1 Super State FMU State Settable (every state between instantiation and
//!   fmi3FreeInstance): fmi3SetDebugLogging, fmi3Reset, fmi3FreeInstance, fmi3GetFMUState,
//!   fmi3SetFMUState, fmi3FreeFMUState, fmi3SerializedFMUStateSize, fmi3SerializeFMUState,
//!   fmi3DeserializeFMUState.
//! - 2.3.2 Instantiated: fmi3Set{VariableType} (initial = exact or approx),
//!   fmi3EnterConfigurationMode, fmi3GetNumberOfContinuousStates and
//!   fmi3GetNumberOfEventIndicators ("can only be called in Model Exchange"),
//!   fmi3EnterInitializationMode.
//! - 2.3.3 Initialization Mode: fmi3Set{VariableType} (initial = exact), fmi3Get{VariableType},
//!   fmi3GetContinuousStateDerivatives, fmi3GetContinuousStates,
//!   fmi3GetNominalsOfContinuousStates, fmi3GetEventIndicators (these four Model Exchange
//!   only), fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative, fmi3GetShift*,
//!   fmi3GetInterval*, fmi3SetShift*, fmi3SetInterval*, fmi3ExitInitializationMode.
//! - 2.3.4 Super State Initialized (Event Mode, Continuous-Time Mode, Step Mode, ...; not
//!   Terminated): fmi3GetNominalsOfContinuousStates ("can only be called in Model Exchange"),
//!   fmi3Terminate.
//! - 2.3.5 Event Mode: fmi3Set{VariableType} (inputs, tunable parameters), fmi3Get{VariableType},
//!   fmi3SetClock, fmi3GetClock, fmi3GetInterval*, fmi3GetDirectionalDerivative,
//!   fmi3GetAdjointDerivative, fmi3GetContinuousStates, fmi3GetContinuousStateDerivatives,
//!   fmi3GetEventIndicators, fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators
//!   (these five "Not allowed in Co-Simulation and Scheduled Execution"),
//!   fmi3EvaluateDiscreteStates, fmi3UpdateDiscreteStates, fmi3EnterConfigurationMode ("in
//!   Model Exchange"), fmi3EnterContinuousTimeMode (Model Exchange), fmi3EnterStepMode
//!   (Co-Simulation).
//! - 2.3.8 Terminated: fmi3Get{VariableType}, fmi3GetContinuousStateDerivatives,
//!   fmi3GetContinuousStates, fmi3GetNominalsOfContinuousStates, fmi3GetEventIndicators
//!   (these four not in Co-Simulation), fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative,
//!   fmi3GetOutputDerivatives (not in Model Exchange).
//! - 3.2.1 Continuous-Time Mode (Model Exchange): fmi3SetTime, fmi3Set{VariableType} ("only for
//!   variables with causality = input and variability = continuous"), fmi3Get{VariableType},
//!   fmi3SetContinuousStates, fmi3GetContinuousStates, fmi3GetContinuousStateDerivatives,
//!   fmi3GetEventIndicators, fmi3CompletedIntegratorStep, fmi3EnterEventMode,
//!   fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative.
//! - 4.2.1 Step Mode (Co-Simulation): fmi3Set{VariableType} (inputs, tunable parameters),
//!   fmi3Get{VariableType}, fmi3GetOutputDerivatives, fmi3GetDirectionalDerivative,
//!   fmi3GetAdjointDerivative, fmi3DoStep, fmi3EnterEventMode ("must not be called, if
//!   fmi3InstantiateCoSimulation signaled eventModeUsed = fmi3False"),
//!   fmi3EnterConfigurationMode.
//!
//! Two readings where the text is silent:
//! - fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies (2.2.10 "Dependencies
//!   of Variables") are listed in no state; the text puts no restriction on them, so they are
//!   taken as allowed in every state of FMU State Settable.
//! - The standard has no error state: "If any function called in super state FMU State
//!   Settable returns fmi3Error, the FMU enters state Terminated" (2.3.1; the figures of 3.2
//!   and 4.2 draw this transition), and after fmi3Error "it is possible to restore a
//!   previously retrieved FMU state ... Otherwise fmi3FreeInstance or fmi3Reset must be
//!   called" (2.2.3 Status Returned by Functions). So the row of the layer's error state is
//!   the standard's Terminated row (whose gets are "only ... for debugging purposes").
//!
//! Configuration Mode, Reconfiguration Mode, Intermediate Update Mode, Step Discarded and
//! Clock Activation Mode are left out: this FMU never enters them (fmi-layer/src/fmi3/state.rs).
//! So is fatal (only after a caught panic; covered by the layer's unit tests).

#![allow(dead_code)]

use super::fmi3::Kind;

/// A state an instance of this FMU can be in (the last one is the layer's own).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum S3 {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
    /// The layer's error state after a failed step (the standard: Terminated, see above).
    Error,
}
use S3::*;

impl S3 {
    /// The state's name as the standard (and the layer's messages) spell it.
    pub fn name(self) -> &'static str {
        match self {
            Instantiated => "Instantiated",
            InitializationMode => "Initialization Mode",
            EventMode => "Event Mode",
            ContinuousTimeMode => "Continuous-Time Mode",
            StepMode => "Step Mode",
            Terminated => "Terminated",
            Error => "error",
        }
    }

    /// The code of the state in a serialized FMU state.
    pub fn code(self) -> u8 {
        use super::fmi3::code;
        match self {
            Instantiated => code::INSTANTIATED,
            InitializationMode => code::INITIALIZATION_MODE,
            EventMode => code::EVENT_MODE,
            ContinuousTimeMode => code::CONTINUOUS_TIME_MODE,
            StepMode => code::STEP_MODE,
            Terminated => code::TERMINATED,
            Error => code::ERROR,
        }
    }

    pub fn from_code(c: u8) -> Option<S3> {
        ALL.iter().copied().find(|s| s.code() == c)
    }
}

pub const ALL: [S3; 7] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
    Error,
];

/// The states an instance of `kind` can reach (Event Mode in Co-Simulation only with
/// eventModeUsed: 2.3.3 fmi3ExitInitializationMode, 4.2.1 fmi3EnterEventMode).
pub fn states_of(kind: Kind) -> Vec<S3> {
    match kind {
        Kind::Me => vec![
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ],
        Kind::Cs {
            event_mode_used, ..
        } => {
            let mut v = vec![Instantiated, InitializationMode];
            if event_mode_used {
                v.push(EventMode);
            }
            v.extend([StepMode, Terminated, Error]);
            v
        }
    }
}

/// The 71 FMI 3.0 functions that take an instance (fmi3FunctionTypes.h without
/// fmi3GetVersion and the three instantiate functions).
pub const FUNCTIONS: [&str; 71] = [
    "fmi3SetDebugLogging",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// The functions this FMU refuses in every state, whatever the state machine says: it has no
/// clocks, no structural parameters (no Configuration Mode), no directional or adjoint
/// derivatives (providesDirectionalDerivatives / providesAdjointDerivatives = false), no
/// fmi3EvaluateDiscreteStates (providesEvaluateDiscreteStates = false) and no Scheduled
/// Execution.
pub const REFUSED_ANYWAY: [&str; 16] = [
    "fmi3GetClock",
    "fmi3SetClock",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EvaluateDiscreteStates",
    "fmi3ActivateModelPartition",
];

pub fn refused_anyway(function: &str) -> bool {
    REFUSED_ANYWAY.contains(&function)
}

/// The value types of fmi3Get/Set{VariableType} that can be continuous (2.4.7.4: only
/// Float32 and Float64 variables may have variability = continuous), so the only ones that
/// fmi3Set{VariableType} can set in Continuous-Time Mode (3.2.1).
fn float_type(function: &str) -> bool {
    function.ends_with("Float32") || function.ends_with("Float64")
}

fn typed_get(function: &str) -> bool {
    function.starts_with("fmi3Get")
        && [
            "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
            "UInt64", "Boolean", "String", "Binary",
        ]
        .iter()
        .any(|t| function == format!("fmi3Get{t}"))
}

fn typed_set(function: &str) -> bool {
    function.starts_with("fmi3Set") && typed_get(&function.replacen("Set", "Get", 1))
}

/// Does the FMI 3.0.1 state machine allow `function` in `state` for an instance of `kind`?
/// (Error: the Terminated row, see the module comment.)
pub fn allowed(function: &str, kind: Kind, state: S3) -> bool {
    let state = if state == Error { Terminated } else { state };
    let me = kind.is_me();
    let cs = !me;
    // The states of super state Initialized that this FMU can be in (2.3.4).
    let initialized = matches!(state, EventMode | ContinuousTimeMode | StepMode);
    match function {
        // 2.3.1 FMU State Settable: every state
        "fmi3SetDebugLogging"
        | "fmi3Reset"
        | "fmi3FreeInstance"
        | "fmi3GetFMUState"
        | "fmi3SetFMUState"
        | "fmi3FreeFMUState"
        | "fmi3SerializedFMUStateSize"
        | "fmi3SerializeFMUState"
        | "fmi3DeserializeFMUState" => true,
        // 2.2.10: no state restriction in the text (see the module comment)
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => true,
        "fmi3EnterInitializationMode" => state == Instantiated,
        "fmi3ExitInitializationMode" => state == InitializationMode,
        // 2.3.4
        "fmi3Terminate" => initialized,
        // 3.2.1 (Model Exchange), 4.2.1 (Co-Simulation, only with eventModeUsed)
        "fmi3EnterEventMode" => {
            if me {
                state == ContinuousTimeMode
            } else {
                state == StepMode && kind.event_mode_used()
            }
        }
        // 2.3.5
        "fmi3EnterStepMode" => cs && state == EventMode,
        "fmi3EnterContinuousTimeMode" => me && state == EventMode,
        "fmi3UpdateDiscreteStates" | "fmi3EvaluateDiscreteStates" => state == EventMode,
        // 2.3.3, 2.3.5, 2.3.8, 3.2.1, 4.2.1
        f if typed_get(f) => matches!(
            state,
            InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated
        ),
        // 2.3.2, 2.3.3, 2.3.5, 4.2.1; 3.2.1: continuous inputs only
        f if typed_set(f) => match state {
            Instantiated | InitializationMode | EventMode | StepMode => true,
            ContinuousTimeMode => float_type(f),
            Terminated | Error => false,
        },
        // clocks: 2.3.3, 2.3.5
        "fmi3GetClock" | "fmi3SetClock" => state == EventMode,
        "fmi3GetIntervalDecimal" | "fmi3GetIntervalFraction" => {
            matches!(state, InitializationMode | EventMode)
        }
        "fmi3GetShiftDecimal"
        | "fmi3GetShiftFraction"
        | "fmi3SetIntervalDecimal"
        | "fmi3SetIntervalFraction"
        | "fmi3SetShiftDecimal"
        | "fmi3SetShiftFraction" => state == InitializationMode,
        // 2.3.2; 2.3.5 (Model Exchange); 4.2.1 (Co-Simulation)
        "fmi3EnterConfigurationMode" => {
            state == Instantiated || (me && state == EventMode) || (cs && state == StepMode)
        }
        // only in Configuration / Reconfiguration Mode (2.3.6, 2.3.7), never entered
        "fmi3ExitConfigurationMode" => false,
        // 2.3.3, 2.3.5, 2.3.8, 3.2.1, 4.2.1
        "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => matches!(
            state,
            InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated
        ),
        // Model Exchange only
        "fmi3GetNumberOfContinuousStates" | "fmi3GetNumberOfEventIndicators" => {
            me && matches!(state, Instantiated | EventMode)
        }
        "fmi3GetContinuousStates"
        | "fmi3GetContinuousStateDerivatives"
        | "fmi3GetEventIndicators"
        | "fmi3GetNominalsOfContinuousStates" => {
            me && matches!(
                state,
                InitializationMode | EventMode | ContinuousTimeMode | Terminated
            )
        }
        "fmi3SetTime" | "fmi3SetContinuousStates" | "fmi3CompletedIntegratorStep" => {
            me && state == ContinuousTimeMode
        }
        // Co-Simulation only (4.2.1, 2.3.8)
        "fmi3GetOutputDerivatives" => cs && matches!(state, StepMode | Terminated),
        "fmi3DoStep" => cs && state == StepMode,
        // Scheduled Execution only (5.2)
        "fmi3ActivateModelPartition" => false,
        other => panic!("no row for {other}"),
    }
}

/// How the layer departs, on purpose, from the standard's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Departure {
    /// The standard forbids the call; the layer refuses it in the function's body, so the
    /// message gives the body's reason instead of "not allowed".
    RefusedByBody,
    /// The layer accepts a call the standard does not list in that state.
    Allows,
    /// The layer refuses a call the standard allows (stricter).
    Refuses,
}

/// One departure: function, which instances, state, what, and why.
pub struct Deviation {
    pub function: &'static str,
    pub applies: fn(Kind) -> bool,
    pub state: S3,
    pub departure: Departure,
    pub reason: &'static str,
}

/// The departures documented in the first comment of fmi-layer/src/fmi3/state.rs, each with
/// its reason. Everything else must follow the standard's table above.
///
/// Not listed here because they are not differences of the table: "a refused call changes
/// nothing" (the standard would go to Terminated on fmi3Error; the tests assert the layer's
/// choice, the state is unchanged after a refusal) and "error is a state" (its row is the
/// standard's Terminated row, see the module comment).
pub const DOCUMENTED: &[Deviation] = &[
    Deviation {
        function: "fmi3EnterEventMode",
        applies: |k| !k.is_me() && !k.event_mode_used(),
        state: StepMode,
        departure: Departure::RefusedByBody,
        reason: "state.rs: \"Event Mode in Co-Simulation exists only for an instance created with \
                 eventModeUsed; fmi3EnterEventMode of a Co-Simulation instance without it is \
                 refused by its body\" (the message names eventModeUsed = false)",
    },
    count_query("fmi3GetNumberOfContinuousStates", InitializationMode),
    count_query("fmi3GetNumberOfContinuousStates", ContinuousTimeMode),
    count_query("fmi3GetNumberOfContinuousStates", Terminated),
    count_query("fmi3GetNumberOfContinuousStates", Error),
    count_query("fmi3GetNumberOfEventIndicators", InitializationMode),
    count_query("fmi3GetNumberOfEventIndicators", ContinuousTimeMode),
    count_query("fmi3GetNumberOfEventIndicators", Terminated),
    count_query("fmi3GetNumberOfEventIndicators", Error),
];

/// The reason the two count queries are allowed beyond the standard's lists.
const COUNT_QUERY_REASON: &str = "state.rs: the numbers of continuous states and event \
    indicators are pure queries whose answer never changes; the Reference FMUs allow them in \
    every state and the Rust fmusim 0.8.0 calls fmi3GetNumberOfContinuousStates in \
    Continuous-Time Mode (issue 21); Model Exchange only, as the standard says";

/// A Model Exchange instance answers a count query in `state`, which the standard does not
/// list for it (2.3.2 and 2.3.5 list Instantiated and Event Mode).
const fn count_query(function: &'static str, state: S3) -> Deviation {
    Deviation {
        function,
        applies: |k| k.is_me(),
        state,
        departure: Departure::Allows,
        reason: COUNT_QUERY_REASON,
    }
}

/// The documented departure for this call, if any.
pub fn documented(function: &str, kind: Kind, state: S3) -> Option<&'static Deviation> {
    DOCUMENTED
        .iter()
        .find(|d| d.function == function && d.state == state && (d.applies)(kind))
}

/// What the layer is expected to do with the call in that state, by the standard's table and
/// the documented departures: `Some(true)` accepted (not refused for the state),
/// `Some(false)` refused with "not allowed", `None` refused by the body (a message naming the
/// function, no "not allowed").
pub fn expected_acceptance(function: &str, kind: Kind, state: S3) -> Option<bool> {
    let standard = allowed(function, kind, state);
    match documented(function, kind, state).map(|d| d.departure) {
        None => Some(standard),
        Some(Departure::RefusedByBody) => None,
        Some(Departure::Allows) => Some(true),
        Some(Departure::Refuses) => Some(false),
    }
}
