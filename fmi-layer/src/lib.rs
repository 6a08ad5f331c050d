//! The generic FMI layer, shared by every FMU of the workspace (TramcarBrake, HoistWinch) and
//! written so that a second standard can sit beside FMI 2.0. It exports no symbol itself:
//! each FMU crate expands `export_fmi2!(ItsModel)` once.
//!
//! Rooms (see ARCHITECTURE.md at the top of the repository):
//! - standard-neutral, used by every standard's shell: [`model`] (the `Model` trait a model
//!   implements, the variable values), [`interface`] (Model Exchange / Co-Simulation),
//!   [`status`] (the status codes and the result type of an FMI function's body),
//!   [`logging`] (typed log categories, the master's sink), [`variables`] (value-reference
//!   look-up, range checks and their messages), [`snapshot`] (what an FMU state holds, and
//!   when cached values are recomputed) and [`serialize`] (its checked byte format);
//! - [`fmi2`]: FMI 2.0 — its state machine table, `Instance<M>` (every FMI 2.0 function in
//!   safe Rust), the C types of its headers and the `export_fmi2!` shell.

pub mod ffi;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod interface;
pub mod logging;
pub mod model;
pub mod serialize;
pub mod snapshot;
pub mod standard;
pub mod status;
pub mod variables;

pub use fmi2::shell;
pub use fmi2::state::{Call, State, States};
pub use fmi2::{EventInfo, FmuStateHandle, Instance, StatusKind};
pub use interface::Interface;
pub use logging::LogSink;
pub use model::{Model, ModelError, Value, Values};
pub use model_description::LogCategory;
pub use status::Status;

#[cfg(test)]
pub(crate) mod test_models;
