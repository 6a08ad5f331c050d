//! FMI 2.0 over the standard-neutral rooms of the layer: the standard's state machines
//! ([`state::TABLE`]), `Instance<M>` (every FMI 2.0 Co-Simulation and Model Exchange function
//! in safe Rust, over the model's variable table), the C types of the FMI 2.0 headers
//! ([`c_types`]) and the thin `extern "C"` shell ([`shell`], the `export_fmi2!` macro) that
//! every FMU crate expands once for its own model. This module exports no symbol itself.

pub mod c_types;
pub mod instance;
pub mod shell;
pub mod state;

pub use crate::interface::Interface;
pub use crate::logging::LogSink;
pub use crate::model::{Model, ModelError, Value, Values};
pub use crate::status::Status;
pub use instance::{EventInfo, FmuStateHandle, Instance, StatusKind};
pub use state::{Call, State, States};

#[cfg(test)]
use crate::{serialize, snapshot::MachineState, test_models as test_model};
#[cfg(test)]
mod tests_cs;
#[cfg(test)]
mod tests_me;
