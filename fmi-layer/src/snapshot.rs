//! What an FMU state holds (`Snapshot`: `fmi2GetFMUstate` clones it, `serialize.rs` writes
//! it), and the one rule that says when the values a master reads must be recomputed
//! ([`Pending`]). Shared by every standard: a standard's state machine plugs in through
//! [`MachineState`].

use std::fmt;

use crate::interface::Interface;
use crate::model::{Model, Values};
use crate::standard::Phase;

/// A state of a standard's state machine, as far as FMU states and their byte format need it.
pub trait MachineState: Copy + Eq + fmt::Debug + fmt::Display + 'static {
    /// The state right after instantiation (and after a reset).
    const INSTANTIATED: Self;
    /// Initialization Mode and Event Mode (named in messages).
    const INITIALIZATION_MODE: Self;
    const EVENT_MODE: Self;
    /// Continuous-Time Mode (Model Exchange).
    const CONTINUOUS_TIME_MODE: Self;
    /// The state after a failed step or event iteration (recoverable by restoring an FMU
    /// state or a reset).
    const ERROR: Self;
    /// The state after an internal error (only freeing the instance is allowed).
    const FATAL: Self;
    /// The first bytes of a serialized FMU state of this standard: a state of one standard
    /// is never taken for one of the other (their state codes differ).
    const MAGIC: [u8; 8];
    /// What the state means to the shared code.
    fn phase(self) -> Phase;
    /// The state's code in a serialized FMU state.
    fn code(self) -> u8;
    /// The state of a code.
    fn from_code(code: u8) -> Option<Self>;
    /// Whether an instance of `interface` can be in this state.
    fn exists_for(self, interface: Interface) -> bool;
    /// Whether an FMU state can be taken in this state (not while a step runs, not after a
    /// fatal error).
    fn can_be_saved(self) -> bool;
    /// Whether the model exists in this state: `Some(true)` after initialization,
    /// `Some(false)` before it, `None` where either is possible (error).
    fn has_model(self) -> Option<bool>;
}

/// How far the model's inputs and the calculated entries of `Snapshot::values` lag behind
/// what the master has set. THE rule for recomputing: a setter raises it, `Instance::refresh`
/// lowers it before anything reads what it covers. Ordered: each level includes the ones
/// below it.
///
/// - Co-Simulation: always `Current` (a step and a set input update the values at once).
/// - Model Exchange: `fmi2SetTime`, `fmi2SetContinuousStates`, an event iteration or a
///   completed integrator step raise it to `Outputs`; a set input to `Inputs`.
/// - Before the model exists (instantiated, initializationMode) the calculated values come
///   from a probe model that the instance builds when first asked and drops on every set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Pending {
    /// Values and model inputs are current.
    Current,
    /// The outputs and locals are stale; the model has every input.
    Outputs,
    /// Inputs were set and have not reached the model yet (the outputs are stale too).
    Inputs,
}

impl Pending {
    /// Raise to at least `level`.
    pub fn raise(&mut self, level: Pending) {
        *self = (*self).max(level);
    }

    /// The two flag bits of the serialized format (bit 0 outputs stale, bit 1 inputs not yet
    /// handed to the model).
    pub const fn flags(self) -> u8 {
        match self {
            Pending::Current => 0,
            Pending::Outputs => 1,
            Pending::Inputs => 3,
        }
    }

    /// The level of the serialized flag bits (bit 1 implies bit 0).
    pub const fn from_flags(flags: u8) -> Option<Pending> {
        match flags {
            0 => Some(Pending::Current),
            1 => Some(Pending::Outputs),
            2 | 3 => Some(Pending::Inputs),
            _ => None,
        }
    }
}

/// Everything that makes up the FMU state of an instance, for the state machine `S` of its
/// standard.
#[derive(Clone, Debug)]
pub struct Snapshot<M, S> {
    pub state: S,
    /// The interface of the instance the state belongs to.
    pub interface: Interface,
    pub values: Values,
    /// The model, built when initialization mode is left.
    pub model: Option<M>,
    /// Co-Simulation: the last communication point; Model Exchange: the model's time.
    pub time: f64,
    pub start_time: f64,
    /// Model Exchange: the time of the last event instant (leaving initialization mode,
    /// entering event mode); the time cannot be set back before it.
    pub event_time: f64,
    /// What `values` and the model's inputs lag behind (see [`Pending`]).
    pub pending: Pending,
    pub tolerance: Option<f64>,
    pub stop_time: Option<f64>,
    /// Input derivatives set before the model exists, sorted by (vr, order), at most one per
    /// pair; handed to the model when it is built (then empty). Once the model exists,
    /// derivatives go straight to it (and are part of its own state).
    pub input_derivatives: Vec<InputDerivative>,
}

/// One input derivative kept until the model exists.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputDerivative {
    pub vr: u32,
    pub order: i32,
    pub value: f64,
}

impl<M: Model, S: MachineState> Snapshot<M, S> {
    /// As right after instantiation (and after a reset).
    pub fn instantiated(interface: Interface) -> Snapshot<M, S> {
        Snapshot {
            state: S::INSTANTIATED,
            interface,
            values: Values::from_table(M::VARIABLES),
            model: None,
            time: M::INFO.default_start_time,
            start_time: M::INFO.default_start_time,
            event_time: M::INFO.default_start_time,
            pending: Pending::Current,
            tolerance: None,
            stop_time: None,
            input_derivatives: Vec::new(),
        }
    }
}
