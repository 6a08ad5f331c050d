//! `Instance<M, S>`: one FMU instance of a model `M` under the standard `S` (FMI 2.0 or 3.0),
//! with everything that is the same in both standards written once, in safe Rust: the state
//! check and logging around every function (`run`), value access and range checks, FMU states,
//! stepping, the Model Exchange bodies. Each standard adds its functions, named after its C
//! functions, in its own folder (`fmi2/functions.rs`, `fmi3/functions.rs`); the C shells only
//! convert arguments and call those.
//!
//! Every function logs the call (category `logCalls`), checks the standard's state machine
//! ([`Standard::refusal`]), validates every argument before it changes anything, and reports a
//! refusal as an error status with a message that names the function, the variable (name and
//! value reference), the value and what is allowed. A refused call changes nothing.

mod co_simulation;
pub(crate) use co_simulation::StepEnd;
mod derivatives;
mod fmu_state;
mod lifecycle;
mod model_exchange;
mod values;

use std::collections::HashMap;
use std::hash::{BuildHasher, RandomState};

use model_description::{Causality, Initial, VarDef, VarType, Variability};

use crate::interface::Interface;
use crate::logging::{LogCategory, Logger};
use crate::model::{Model, Value, Values};
use crate::serialize;
use crate::snapshot::{InputDerivative, MachineState, Pending};
use crate::standard::{Phase, Standard};
use crate::status::{Done, Outcome, Status};
use crate::variables::{self, list};

/// The FMU state of an instance of standard `S`.
pub(crate) type Snapshot<M, S> = crate::snapshot::Snapshot<M, <S as Standard>::State>;

/// How far `currentCommunicationPoint` may lie from the instance's time, relative to
/// `1 + |time|`: round-off of a master that sums its steps, not a different point in time.
pub const TIME_TOLERANCE: f64 = 1e-12;

/// An `fmi2FMUstate` as the master sees it: an opaque non-zero handle (0 is NULL). The handles
/// are keys into the instance's own table, never pointers, so a stale or foreign handle is
/// recognised and refused instead of being dereferenced. They are never reused, and they start
/// at a random offset per instance, so that the handle of another instance, or a small integer
/// passed by mistake, is not taken for one of this instance's states.
pub type FmuStateHandle = usize;

/// What a read needs to be current (the argument of `Instance::refresh`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Need {
    /// The model has every input that was set.
    ModelInputs,
    /// And the outputs and locals in the values are those of the model's current state.
    Values,
}

/// The result of `M::initialize` on a copy of the current values, before the model exists.
struct Probe<M> {
    /// The calculated parameters and outputs for the current parameter and input values.
    values: Values,
    /// The model those values would build (Model Exchange: states, nominals, derivatives and
    /// event indicators before `fmi2ExitInitializationMode`).
    model: M,
}

/// The result of an event iteration (`fmi2EventInfo` of `fmi2NewDiscreteStates`; the
/// outputs of `fmi3UpdateDiscreteStates`, where the first flag is `discreteStatesNeedUpdate`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// How a Co-Simulation master drives the steps (FMI 3.0 `fmi3InstantiateCoSimulation`; FMI 2.0
/// has neither: both false).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepOptions {
    /// The master enters Event Mode when a step ends with `eventHandlingNeeded`.
    pub event_mode_used: bool,
    /// A step may end early, at the first model event in it.
    pub early_return_allowed: bool,
}

/// One FMU instance.
pub struct Instance<M: Model, S: Standard> {
    pub(crate) logger: Logger,
    /// The interface the instance was created for (`fmuType`); it never changes.
    pub(crate) interface: Interface,
    /// Co-Simulation: event mode and early return (fixed at instantiation).
    pub(crate) options: StepOptions,
    pub(crate) now: Snapshot<M, S>,
    /// Before the model exists (instantiated, initializationMode): the calculated values and
    /// the model for the current parameter and input values (see `probe`; `None` = not built
    /// since the last change).
    probe: Option<Probe<M>>,
    /// FMU states handed out by `fmi2GetFMUstate` / `fmi2DeSerializeFMUstate`.
    saved: HashMap<FmuStateHandle, Snapshot<M, S>>,
    /// Random per instance: handle `k` is `salt + k * odd constant` (never 0, never repeated).
    handle_salt: u64,
    handles_issued: u64,
}

/// `1 + |x|`-relative closeness used for communication points and the stop time.
fn tolerance_at(t: f64) -> f64 {
    TIME_TOLERANCE * (1.0 + t.abs())
}

/// The largest count of elements any array argument of this layer's FMUs can need (value
/// references may repeat, so this is not the number of variables but a bound far above any
/// real call: a serialized state of a few kB, a few hundred variables). A larger count is
/// garbage from the master: the shell refuses to make a slice of it (the array counts as
/// missing, and [`absent`] says why).
pub const MAX_ELEMENTS: usize = 1 << 20;

/// The message for an array argument the shell could not pass: NULL with a count above zero, or
/// a count above [`MAX_ELEMENTS`] (`array` e.g. "vr[]", `count` e.g. "nvr").
fn absent(array: &str, count: &str) -> String {
    format!("{array} is NULL with {count} > 0 (or {count} is over {MAX_ELEMENTS}, more than any call needs)")
}

/// The arrays of a call that go with `vr[]` (e.g. `value[]`, `order[]`): each must have as many
/// elements as `vr[]` (`others` are (name, length)).
fn same_lengths(vr: usize, others: &[(&str, usize)]) -> Result<(), String> {
    if others.iter().all(|&(_, n)| n == vr) {
        return Ok(());
    }
    let rest: Vec<String> = others
        .iter()
        .map(|(name, n)| format!("{name} {n}"))
        .collect();
    Err(format!("vr[] has {vr} elements, {}", rest.join(", ")))
}

impl<M: Model, S: Standard> Instance<M, S> {
    /// A new instance for `interface`, in the state after instantiation; `logger` was made
    /// (and the instantiation call logged) by the standard's instantiate function, which
    /// checked its arguments.
    pub(crate) fn new(
        logger: Logger,
        interface: Interface,
        options: StepOptions,
    ) -> Instance<M, S> {
        Instance {
            logger,
            interface,
            options,
            now: Snapshot::<M, S>::instantiated(interface),
            probe: None,
            saved: HashMap::new(),
            handle_salt: RandomState::new().hash_one(M::GUID),
            handles_issued: 0,
        }
    }

    /// The current state of the state machine.
    pub fn state(&self) -> S::State {
        self.now.state
    }

    /// The interface the instance was created for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The instance's time (the last communication point reached).
    pub fn time(&self) -> f64 {
        self.now.time
    }

    /// The model (built at fmi2ExitInitializationMode), for tests.
    #[cfg(test)]
    pub(crate) fn model(&self) -> Option<&M> {
        self.now.model.as_ref()
    }

    /// The current values of all variables, for tests.
    #[cfg(test)]
    pub(crate) fn values(&self) -> &Values {
        &self.now.values
    }

    /// The state machine check and the logging around the body of every FMI function: the
    /// call is traced (`logCalls`), refused with a message if the table does not allow it in
    /// the current state, and the body's refusal (`Err`) or discard is logged with the
    /// function's name before its status is returned.
    pub(crate) fn run(
        &mut self,
        call: S::Call,
        args: impl FnOnce() -> String,
        body: impl FnOnce(&mut Self) -> Outcome,
    ) -> Status {
        self.logger.log(Status::Ok, LogCategory::Calls, || {
            format!("{call}({})", args())
        });
        if let Some(why) = S::refusal(call, self.interface, self.now.state) {
            self.logger
                .log(Status::Error, LogCategory::StatusError, || why);
            return Status::Error;
        }
        match body(self) {
            Ok(Done::Ok) => Status::Ok,
            Ok(Done::Discarded(why)) => {
                self.logger
                    .log(Status::Discard, LogCategory::StatusWarning, || {
                        format!("{call}: {why}")
                    });
                Status::Discard
            }
            Err(why) => {
                self.logger
                    .log(Status::Error, LogCategory::StatusError, || {
                        format!("{call}: {why}")
                    });
                Status::Error
            }
        }
    }

    /// THE rule for recomputing (see [`Pending`]): bring the model's inputs up to date
    /// (`Need::ModelInputs`: what derivatives, event indicators, steps and events read) or also
    /// the outputs and locals in `values` (`Need::Values`: what a get reads). Only a Model
    /// Exchange instance ever has something pending; the model and the values are unchanged
    /// if the model refuses.
    pub(crate) fn refresh(&mut self, need: Need) -> Result<(), String> {
        let due = match need {
            Need::ModelInputs => self.now.pending == Pending::Inputs,
            Need::Values => self.now.pending != Pending::Current,
        };
        if !due {
            return Ok(());
        }
        if let Some(model) = self.now.model.as_ref() {
            let mut next = model.clone();
            let mut values = self.now.values.clone();
            let evaluated = next.me_sync(&mut values).map_err(|e| e.to_string());
            evaluated
                .and_then(|()| variables::non_finite(M::VARIABLES, &values).map_or(Ok(()), Err))
                .map_err(|e| {
                    format!(
                        "the model cannot be evaluated at t = {} with the current states and inputs: {e}",
                        self.now.time
                    )
                })?;
            self.now.model = Some(next);
            self.now.values = values;
        }
        self.now.pending = Pending::Current;
        Ok(())
    }

    /// Before the model exists: the probe model for the current parameter and input values
    /// (built by `M::initialize` on a copy of the values when first needed, dropped by every
    /// set, experiment set-up and state change).
    fn probe(&mut self) -> Result<&Probe<M>, String> {
        if self.probe.is_none() {
            let mut values = self.now.values.clone();
            let model = M::initialize(&mut values, self.now.start_time, self.now.tolerance)
                .map_err(|e| format!("the calculated values cannot be computed: {e}"))?;
            self.probe = Some(Probe { values, model });
        }
        Ok(self.probe.as_ref().expect("just built"))
    }

    /// After a panic caught by the shell: the instance may be inconsistent, so it becomes
    /// unusable (status and state fatal; only freeing it is accepted from now on).
    pub fn fatal(&mut self, call: &str, panic_message: &str) -> Status {
        self.now.state = S::State::FATAL;
        self.logger.log(Status::Fatal, LogCategory::StatusError, || {
            format!(
                "{call}: internal error: {panic_message}; the instance is unusable ({}Fatal), only {} is allowed",
                S::PREFIX,
                S::FREE_INSTANCE
            )
        });
        Status::Fatal
    }
}
