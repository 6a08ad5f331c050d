//! `Instance<M>`: one FMU instance of a model `M`, with the whole FMI 2.0 Co-Simulation and
//! Model Exchange behaviour in safe Rust. The C shell (`shell.rs`) only converts arguments and
//! calls in here.
//!
//! Every public method is one FMI function. It logs the call (category `logCalls`), checks the
//! state machine ([`state::TABLE`]), validates every argument before it changes anything, and
//! reports a refusal as `fmi2Error` with a message that names the function, the variable (name
//! and value reference), the value and what is allowed. A refused call changes nothing.

mod co_simulation;
mod derivatives;
mod fmu_state;
mod lifecycle;
mod model_exchange;
mod values;

use std::collections::HashMap;
use std::hash::{BuildHasher, RandomState};

use model_description::{Causality, Initial, VarDef, VarType, Variability};

use super::state::{Call, State};
use crate::interface::Interface;
use crate::logging::{LogCategory, LogSink, Logger};
use crate::model::{Model, Value, Values};
use crate::serialize;
use crate::snapshot::{InputDerivative, Pending};
use crate::status::{Done, Outcome, Status};
use crate::variables::{self, list};

/// The FMU state of an FMI 2.0 instance.
pub(crate) type Snapshot<M> = crate::snapshot::Snapshot<M, State>;

/// `fmi2Type` value of Co-Simulation.
pub const FMI2_CO_SIMULATION: u32 = 1;
/// `fmi2Type` value of Model Exchange.
pub const FMI2_MODEL_EXCHANGE: u32 = 0;

/// How far `currentCommunicationPoint` may lie from the instance's time, relative to
/// `1 + |time|`: round-off of a master that sums its steps, not a different point in time.
pub const TIME_TOLERANCE: f64 = 1e-12;

/// An `fmi2FMUstate` as the master sees it: an opaque non-zero handle (0 is NULL). The handles
/// are keys into the instance's own table, never pointers, so a stale or foreign handle is
/// recognised and refused instead of being dereferenced. They are never reused, and they start
/// at a random offset per instance, so that the handle of another instance, or a small integer
/// passed by mistake, is not taken for one of this instance's states.
pub type FmuStateHandle = usize;

/// `fmi2StatusKind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    pub fn from_raw(kind: u32) -> Option<StatusKind> {
        match kind {
            0 => Some(StatusKind::DoStepStatus),
            1 => Some(StatusKind::PendingStatus),
            2 => Some(StatusKind::LastSuccessfulTime),
            3 => Some(StatusKind::Terminated),
            _ => None,
        }
    }
    fn name(self) -> &'static str {
        match self {
            StatusKind::DoStepStatus => "fmi2DoStepStatus",
            StatusKind::PendingStatus => "fmi2PendingStatus",
            StatusKind::LastSuccessfulTime => "fmi2LastSuccessfulTime",
            StatusKind::Terminated => "fmi2Terminated",
        }
    }
}

/// What a read needs to be current (the argument of `Instance::refresh`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Need {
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

/// `fmi2EventInfo`, as `fmi2NewDiscreteStates` returns it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// One FMU instance.
pub struct Instance<M: Model> {
    logger: Logger,
    /// The interface the instance was created for (`fmuType`); it never changes.
    interface: Interface,
    now: Snapshot<M>,
    /// Before the model exists (instantiated, initializationMode): the calculated values and
    /// the model for the current parameter and input values (see `probe`; `None` = not built
    /// since the last change).
    probe: Option<Probe<M>>,
    /// FMU states handed out by `fmi2GetFMUstate` / `fmi2DeSerializeFMUstate`.
    saved: HashMap<FmuStateHandle, Snapshot<M>>,
    /// Random per instance: handle `k` is `salt + k * odd constant` (never 0, never repeated).
    handle_salt: u64,
    handles_issued: u64,
}

/// `1 + |x|`-relative closeness used for communication points and the stop time.
fn tolerance_at(t: f64) -> f64 {
    TIME_TOLERANCE * (1.0 + t.abs())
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

impl<M: Model> Instance<M> {
    /// `fmi2Instantiate`. Refuses (`None`, with a logged message) a NULL instance name, an
    /// unknown `fmuType`, Model Exchange for a model without it (`INFO.model_exchange` is
    /// `None`), and a GUID other than `M::GUID`.
    pub fn instantiate(
        instance_name: Option<&str>,
        fmu_type: u32,
        guid: Option<&str>,
        sink: Option<Box<dyn LogSink>>,
        logging_on: bool,
    ) -> Option<Instance<M>> {
        let name = instance_name.unwrap_or("");
        let logger = Logger::new(sink, name, M::INFO.log_categories, logging_on);
        logger.log(Status::Ok, LogCategory::Calls, || {
            format!("fmi2Instantiate(fmuType = {fmu_type}, fmuGUID = {guid:?}, loggingOn = {logging_on})")
        });
        let has_me = M::INFO.model_exchange.is_some();
        let interface =
            Interface::from_fmu_type(fmu_type).filter(|i| *i == Interface::CoSimulation || has_me);
        let refusal = if instance_name.is_none() {
            Some("instanceName is NULL".to_string())
        } else if interface.is_none() {
            Some(if has_me {
                format!(
                    "fmuType = {fmu_type}: {} implements FMI 2.0 Model Exchange (fmuType = {FMI2_MODEL_EXCHANGE}) and Co-Simulation (fmuType = {FMI2_CO_SIMULATION})",
                    M::INFO.model_identifier
                )
            } else {
                format!(
                    "fmuType = {fmu_type}: {} implements FMI 2.0 Co-Simulation (fmuType = {FMI2_CO_SIMULATION}) only",
                    M::INFO.model_identifier
                )
            })
        } else {
            match guid {
                None => Some("fmuGUID is NULL".to_string()),
                Some(g) if g != M::GUID => Some(format!(
                    "fmuGUID \"{g}\" does not match this FMU's GUID \"{}\" (the modelDescription.xml belongs to another build)",
                    M::GUID
                )),
                Some(_) => None,
            }
        };
        if let Some(why) = refusal {
            logger.log(Status::Error, LogCategory::StatusError, || {
                format!("fmi2Instantiate: {why}; no instance created")
            });
            return None;
        }
        let interface = interface.expect("checked above");
        Some(Instance {
            logger,
            interface,
            now: Snapshot::instantiated(interface),
            probe: None,
            saved: HashMap::new(),
            handle_salt: RandomState::new().hash_one(M::GUID),
            handles_issued: 0,
        })
    }

    /// The current state of the state machine.
    pub fn state(&self) -> State {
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
    fn run(
        &mut self,
        call: Call,
        args: impl FnOnce() -> String,
        body: impl FnOnce(&mut Self) -> Outcome,
    ) -> Status {
        self.logger.log(Status::Ok, LogCategory::Calls, || {
            format!("{call}({})", args())
        });
        let state = self.now.state;
        let interface = self.interface;
        let allowed = call.allowed(interface);
        if !allowed.contains(state) {
            self.logger.log(Status::Error, LogCategory::StatusError, || {
                let hint = if state == State::Fatal {
                    "; after fmi2Fatal only fmi2FreeInstance is allowed"
                } else {
                    ""
                };
                if allowed.is_empty() {
                    format!(
                        "{call}: not allowed in state {state}: it is a function of {} and this instance was created for {interface} (fmuType = {}){hint}",
                        call.interfaces(),
                        interface.type_name()
                    )
                } else {
                    format!(
                        "{call}: not allowed in state {state} of a {interface} instance (allowed in: {allowed}){hint}"
                    )
                }
            });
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
    fn refresh(&mut self, need: Need) -> Result<(), String> {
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
            next.me_sync(&mut values).map_err(|e| {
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
    /// unusable (`fmi2Fatal`; only `fmi2FreeInstance` is accepted from now on).
    pub fn fatal(&mut self, call: &str, panic_message: &str) -> Status {
        self.now.state = State::Fatal;
        self.logger.log(Status::Fatal, LogCategory::StatusError, || {
            format!("{call}: internal error: {panic_message}; the instance is unusable (fmi2Fatal), only fmi2FreeInstance is allowed")
        });
        Status::Fatal
    }
}
