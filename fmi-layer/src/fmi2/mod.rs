//! FMI 2.0 over the standard-neutral rooms of the layer: the standard's state machines
//! ([`state::TABLE`]), its functions on `Instance<M>` ([`functions`]: every FMI 2.0
//! Co-Simulation and Model Exchange function in safe Rust, over the shared bodies), the C types of the FMI 2.0 headers
//! ([`c_types`]) and the thin `extern "C"` shell ([`shell`], the `export_fmi2!` macro) that
//! every FMU crate expands once for its own model. This module exports no symbol itself.

pub mod c_types;
pub mod functions;
pub mod shell;
pub mod state;

pub use crate::instance::{EventInfo, FmuStateHandle};
pub use crate::interface::Interface;
pub use crate::logging::LogSink;
pub use crate::model::{Model, ModelError, Value, Values};
pub use crate::status::Status;
pub use functions::{Instance, StatusKind, FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE};
pub use state::Fmi2;
pub use state::{Call, State, States};

#[cfg(test)]
use crate::{serialize, snapshot::MachineState, test_models as test_model};
#[cfg(test)]
mod tests_cs;
#[cfg(test)]
mod tests_me;
