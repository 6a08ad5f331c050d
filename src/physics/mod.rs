//! The arrest physics of docs/MODEL.md: parameters, the hybrid model (modes, equations of motion,
//! event functions, mode transitions, energy account) and its simulation. Pure Rust; no FMI.
//!
//! The rooms, in the order a run uses them:
//! - [`params`]: the parameters, their validation and closed forms;
//! - [`state`]: the continuous state vector and its named indices;
//! - `arrest`: the [`Arrest`] run, its construction and the run driver;
//! - `modes`: the discrete modes and their transitions;
//! - `equations`: the equations of one frozen mode (what the integrator sees);
//! - `events`: the event functions of the mode switches;
//! - `rocking`: the closed-form rocking on the taut rope;
//! - `peaks`: the peak rope force and deceleration per segment;
//! - `report`: outputs, rates and the energy account;
//! - `model_exchange`: the run seen by a Model-Exchange master;
//! - `snapshot` (with the byte `codec`): the state serialized;
//! - `math`: sin, cos, exp, atan2 that give the same bits on every platform.

mod arrest;
mod codec;
mod equations;
mod events;
mod math;
mod model_exchange;
mod modes;
pub mod params;
mod peaks;
mod report;
mod rocking;
mod snapshot;
pub mod state;

pub use arrest::{Arrest, Input, SimError};
pub use events::EVENT_INDICATORS;
pub use modes::{Car, Dir, Mode, Phase, Roller, Rope};
pub use params::{
    modal_analysis, Allowed, Modes, ParamError, ParamSlot, ParamType, ParamValue, Params,
};
pub use report::{EnergyAccount, Outputs, Rates, Report};
pub use state::NS;

#[cfg(test)]
mod tests;
