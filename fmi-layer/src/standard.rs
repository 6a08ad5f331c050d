//! What a standard (FMI 2.0, FMI 3.0) tells the shared `Instance` code: its state machine
//! ([`Standard::State`], through [`MachineState`] and its [`Phase`]s), its functions
//! ([`Standard::Call`]) with the table of where each may be called, and the names of the few
//! functions that the shared messages point a master to. Everything else of an instance —
//! value access, range checks, FMU states, stepping, the Model Exchange bodies — is written
//! once, in `instance/`, over this trait.

use std::fmt;

use crate::interface::Interface;
use crate::model::Model;
use crate::snapshot::MachineState;
use crate::variables::Extras;

/// What a state of a standard's state machine means to the shared code. Each standard maps
/// its states onto these (FMI 2.0 `stepComplete` and FMI 3.0 `Step Mode` are both `Step`);
/// states the shared code never enters or tests for are `Other`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Event Mode (Model Exchange; FMI 3.0 Co-Simulation with event mode).
    Event,
    /// Continuous-Time Mode (Model Exchange).
    ContinuousTime,
    /// Co-Simulation between steps (FMI 2.0 `stepComplete`, FMI 3.0 `Step Mode`).
    Step,
    Terminated,
    Error,
    Fatal,
    /// A state that is never entered by this layer (FMI 2.0 `stepInProgress`, FMI 3.0
    /// Configuration Mode, ...).
    Other,
}

/// A standard's side of an instance.
pub trait Standard: Send + 'static {
    /// Its states (the codes of a serialized FMU state are the standard's own).
    type State: MachineState;
    /// Its functions that take an instance.
    type Call: Copy + Eq + fmt::Debug + fmt::Display + 'static;

    /// "FMI 2.0", "FMI 3.0".
    const VERSION: &'static str;
    /// The prefix of its C names ("fmi2", "fmi3"): `{PREFIX}Fatal` is the fatal status.
    const PREFIX: &'static str;
    /// The C type of an FMU state ("fmi2FMUstate", "fmi3FMUState").
    const FMU_STATE_TYPE: &'static str;
    /// The functions the shared messages refer to.
    const SET_FMU_STATE: &'static str;
    const RESET: &'static str;
    const FREE_INSTANCE: &'static str;
    const SERIALIZED_FMU_STATE_SIZE: &'static str;
    const EXIT_INITIALIZATION_MODE: &'static str;
    /// The capability attributes the shared messages name.
    const CAN_GET_AND_SET_FMU_STATE: &'static str;
    const CAN_SERIALIZE_FMU_STATE: &'static str;

    /// The variables the standard adds to `M`'s table (none by default).
    fn extras<M: Model>() -> Extras {
        Extras::NONE
    }

    /// An interface as the standard names it in messages ("Co-Simulation (fmuType =
    /// fmi2CoSimulation)").
    fn interface_name(interface: Interface) -> String;

    /// `None` if `call` is allowed in `state` for an instance of `interface`, else the
    /// refusal's message (it names the function, the state and where the call is allowed).
    fn refusal(call: Self::Call, interface: Interface, state: Self::State) -> Option<String>;
}
