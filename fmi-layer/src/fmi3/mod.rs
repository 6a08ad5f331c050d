//! FMI 3.0 over the standard-neutral rooms of the layer, beside FMI 2.0: the standard's state
//! machines ([`state::TABLE`]), its functions on `Instance<M>` ([`functions`]), the C types of
//! the FMI 3.0 headers ([`c_types`]) and the thin `extern "C"` shell ([`shell`], the
//! `export_fmi3!` macro) that an FMU crate expands once for its model, beside `export_fmi2!`.

pub mod c_types;
pub mod functions;
pub mod shell;
pub mod state;

pub use functions::{Dependency, Instance, StepResult, FMI3_DEPENDENT};
pub use state::{Call, Fmi3, State, States};
