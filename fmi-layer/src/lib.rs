//! The generic FMI layer, shared by every FMU of the workspace (TramcarBrake, HoistWinch) and
//! by both standards, FMI 2.0 and FMI 3.0. It exports no symbol itself: each FMU crate expands
//! `export_fmi2!(ItsModel)` and `export_fmi3!(ItsModel)` once.
//!
//! Rooms (see ARCHITECTURE.md at the top of the repository):
//! - standard-neutral, used by every standard's shell: [`model`] (the `Model` trait a model
//!   implements, the variable values), [`interface`] (Model Exchange / Co-Simulation),
//!   [`status`] (the status codes and the result type of an FMI function's body),
//!   [`logging`] (typed log categories, the master's sink), [`variables`] (value-reference
//!   look-up, range checks and their messages), [`snapshot`] (what an FMU state holds, and
//!   when cached values are recomputed), [`serialize`] (its checked byte format),
//!   [`standard`] (what a standard tells the shared code), [`instance`] (`Instance<M, S>`:
//!   the bodies of the functions both standards share), [`ffi`] (the C-boundary helpers) and
//!   [`dependencies`] (a model's declared `ModelStructure` dependencies checked against
//!   what its values depend on, for the models' tests);
//! - [`fmi2`] and [`fmi3`]: each standard's state machine table, its functions on `Instance`
//!   (named after its C functions), the C types of its headers and its `export_fmi*!` shell.

pub mod dependencies;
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
