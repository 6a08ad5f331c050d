//! `Instance<M>`: one FMU instance of a model `M`, with the whole FMI 2.0 Co-Simulation and
//! Model Exchange behaviour in safe Rust. The C shell (`shell.rs`) only converts arguments and
//! calls in here.
//!
//! Every public method is one FMI function. It logs the call (category `logCalls`), checks the
//! state machine ([`state::TABLE`]), validates every argument before it changes anything, and
//! reports a refusal as `fmi2Error` with a message that names the function, the variable (name
//! and value reference), the value and what is allowed. A refused call changes nothing.

use std::collections::HashMap;
use std::hash::{BuildHasher, RandomState};

use model_description::{Causality, Initial, VarDef, VarType, Variability};

use super::logging::{
    LogSink, Logger, LOG_CALLS, LOG_EVENTS, LOG_STATUS_ERROR, LOG_STATUS_WARNING,
};
use super::model::{Model, Value, Values};
use super::serialize;
use super::state::{Call, Interface, State};
use super::Status;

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

/// Everything that makes up the FMU state of an instance (`fmi2GetFMUstate` clones it).
#[derive(Clone, Debug)]
pub(crate) struct Snapshot<M> {
    pub state: State,
    /// The interface of the instance the state belongs to.
    pub interface: Interface,
    pub values: Values,
    /// The model, built at `fmi2ExitInitializationMode`.
    pub model: Option<M>,
    /// Co-Simulation: the last communication point; Model Exchange: the time of
    /// `fmi2SetTime` (the model's time).
    pub time: f64,
    pub start_time: f64,
    /// Model Exchange: the time of the last event instant (`fmi2ExitInitializationMode`,
    /// `fmi2EnterEventMode`); `fmi2SetTime` cannot go back before it.
    pub event_time: f64,
    /// Model Exchange: time, states or inputs changed since the outputs and locals in
    /// `values` were computed (`Model::me_sync` brings them up to date before they are read).
    pub stale: bool,
    /// Model Exchange: inputs (or tunable parameters) were set and have not reached the model
    /// yet (`Model::me_sync` hands them over before derivatives, indicators, steps, events).
    pub inputs_pending: bool,
    pub tolerance: Option<f64>,
    pub stop_time: Option<f64>,
    /// Input derivatives set by `fmi2SetRealInputDerivatives` before the model exists
    /// (states instantiated and initializationMode), sorted by (vr, order), at most one per
    /// pair; handed to the model at `fmi2ExitInitializationMode` (then empty). Once the model
    /// exists, derivatives go straight to it (and are part of its own state).
    pub input_derivatives: Vec<InputDerivative>,
}

/// One `fmi2SetRealInputDerivatives` element kept until the model exists.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct InputDerivative {
    pub vr: u32,
    pub order: i32,
    pub value: f64,
}

impl<M: Model> Snapshot<M> {
    /// As right after `fmi2Instantiate` (and after `fmi2Reset`).
    fn instantiated(interface: Interface) -> Snapshot<M> {
        Snapshot {
            state: State::Instantiated,
            interface,
            values: Values::from_table(M::VARIABLES),
            model: None,
            time: M::INFO.default_start_time,
            start_time: M::INFO.default_start_time,
            event_time: M::INFO.default_start_time,
            stale: false,
            inputs_pending: false,
            tolerance: None,
            stop_time: None,
            input_derivatives: Vec::new(),
        }
    }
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
    /// the model for the current parameter and input values (computed by `M::initialize` on a
    /// copy when first needed; `None` = stale).
    init_cache: Option<Probe<M>>,
    /// FMU states handed out by `fmi2GetFMUstate` / `fmi2DeSerializeFMUstate`.
    saved: HashMap<FmuStateHandle, Snapshot<M>>,
    /// Random per instance: handle `k` is `salt + k * odd constant` (never 0, never repeated).
    handle_salt: u64,
    handles_issued: u64,
}

type Outcome = Result<Status, String>;

/// `1 + |x|`-relative closeness used for communication points and the stop time.
fn tolerance_at(t: f64) -> f64 {
    TIME_TOLERANCE * (1.0 + t.abs())
}

fn unit_of(def: &VarDef) -> String {
    def.unit.map(|u| format!(" {u}")).unwrap_or_default()
}

fn range_of(def: &VarDef) -> String {
    let lo = def.min.map_or("-inf".to_string(), |m| m.to_string());
    let hi = def.max.map_or("+inf".to_string(), |m| m.to_string());
    format!("[{lo}, {hi}]{}", unit_of(def))
}

/// Variables the model computes (read from the initialization result in initialization mode).
fn is_calculated(def: &VarDef) -> bool {
    matches!(
        def.causality,
        Causality::CalculatedParameter | Causality::Output | Causality::Local
    ) || def.initial == Some(Initial::Calculated)
}

/// May `def` be set in `state`? (FMI 2.0 CS, footnotes of the calling-sequence table.)
fn may_set(def: &VarDef, state: State) -> bool {
    if def.variability == Variability::Constant
        || matches!(
            def.causality,
            Causality::Output | Causality::CalculatedParameter | Causality::Independent
        )
    {
        return false;
    }
    let input = def.causality == Causality::Input;
    match state {
        State::Instantiated => {
            input || matches!(def.initial, Some(Initial::Exact) | Some(Initial::Approx))
        }
        State::InitializationMode => input || def.initial == Some(Initial::Exact),
        State::StepComplete | State::EventMode => {
            input
                || (def.causality == Causality::Parameter
                    && def.variability == Variability::Tunable)
        }
        State::ContinuousTimeMode => input && def.variability == Variability::Continuous,
        _ => false,
    }
}

/// Why `def` cannot be set in `state` (for the message).
fn why_not_settable(def: &VarDef, state: State) -> String {
    match def.causality {
        Causality::Output => "it is an output, computed by the FMU; outputs cannot be set".into(),
        Causality::CalculatedParameter => {
            "it is a calculated parameter, computed by the FMU from the parameters; it cannot be set"
                .into()
        }
        Causality::Independent => "it is the independent variable; it cannot be set".into(),
        _ if def.variability == Variability::Constant => "it is a constant".into(),
        Causality::Parameter if def.variability == Variability::Fixed => format!(
            "it is a fixed parameter: it can be set only in states instantiated and \
             initializationMode (before fmi2ExitInitializationMode), the instance is in {state}"
        ),
        Causality::Input if state == State::ContinuousTimeMode => format!(
            "it is a {} input: in continuousTimeMode only continuous inputs can be set \
             (discrete inputs in eventMode)",
            def.variability.as_str()
        ),
        Causality::Parameter if state == State::ContinuousTimeMode => {
            "parameters cannot be set in continuousTimeMode (tunable parameters in eventMode)"
                .into()
        }
        c => format!(
            "a variable of causality {c:?}, variability {:?} cannot be set in state {state}",
            def.variability
        ),
    }
}

fn list<T: std::fmt::Debug>(xs: &[T]) -> String {
    const MAX: usize = 16;
    if xs.len() <= MAX {
        format!("{xs:?}")
    } else {
        format!("{:?} and {} more", &xs[..MAX], xs.len() - MAX)
    }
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
        logger.log(Status::Ok, LOG_CALLS, || {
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
            logger.log(Status::Error, LOG_STATUS_ERROR, || {
                format!("fmi2Instantiate: {why}; no instance created")
            });
            return None;
        }
        let interface = interface.expect("checked above");
        Some(Instance {
            logger,
            interface,
            now: Snapshot::instantiated(interface),
            init_cache: None,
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

    /// The state machine check and the error report around the body of every FMI function.
    fn run(
        &mut self,
        call: Call,
        args: impl FnOnce() -> String,
        body: impl FnOnce(&mut Self) -> Outcome,
    ) -> Status {
        self.logger
            .log(Status::Ok, LOG_CALLS, || format!("{call}({})", args()));
        let state = self.now.state;
        let interface = self.interface;
        let allowed = call.allowed(interface);
        if !allowed.contains(state) {
            self.logger.log(Status::Error, LOG_STATUS_ERROR, || {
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
            Ok(status) => status,
            Err(why) => {
                self.logger
                    .log(Status::Error, LOG_STATUS_ERROR, || format!("{call}: {why}"));
                Status::Error
            }
        }
    }

    /// Log a `fmi2Discard` and return it.
    fn discard(&self, call: Call, why: impl FnOnce() -> String) -> Outcome {
        self.logger.log(Status::Discard, LOG_STATUS_WARNING, || {
            format!("{call}: {}", why())
        });
        Ok(Status::Discard)
    }

    /// After a panic caught by the shell: the instance may be inconsistent, so it becomes
    /// unusable (`fmi2Fatal`; only `fmi2FreeInstance` is accepted from now on).
    pub fn fatal(&mut self, call: &str, panic_message: &str) -> Status {
        self.now.state = State::Fatal;
        self.logger.log(Status::Fatal, LOG_STATUS_ERROR, || {
            format!("{call}: internal error: {panic_message}; the instance is unusable (fmi2Fatal), only fmi2FreeInstance is allowed")
        });
        Status::Fatal
    }

    // ---------------------------------------------------------------- common functions

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: Option<&[Option<&str>]>,
    ) -> Status {
        self.run(
            Call::SetDebugLogging,
            || format!("loggingOn = {logging_on}, categories = {categories:?}"),
            |me| {
                let cats = categories.ok_or("categories[] is NULL with nCategories > 0")?;
                me.logger.set(logging_on, cats)?;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2FreeInstance`: only the log line; the shell drops the instance.
    pub fn free_instance(&mut self) -> Status {
        self.run(Call::FreeInstance, String::new, |_| Ok(Status::Ok))
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance_defined: bool,
        tolerance: f64,
        start_time: f64,
        stop_time_defined: bool,
        stop_time: f64,
    ) -> Status {
        self.run(
            Call::SetupExperiment,
            || format!("toleranceDefined = {tolerance_defined}, tolerance = {tolerance}, startTime = {start_time}, stopTimeDefined = {stop_time_defined}, stopTime = {stop_time}"),
            |me| {
                if !start_time.is_finite() {
                    return Err(format!("startTime = {start_time} is not a finite number"));
                }
                if tolerance_defined && !(tolerance.is_finite() && tolerance > 0.0) {
                    return Err(format!(
                        "tolerance = {tolerance} (toleranceDefined = true): a tolerance must be a finite number > 0"
                    ));
                }
                if stop_time_defined && !(stop_time.is_finite() && stop_time >= start_time) {
                    return Err(format!(
                        "stopTime = {stop_time} (stopTimeDefined = true): it must be a finite number >= startTime = {start_time}"
                    ));
                }
                me.now.start_time = start_time;
                me.now.time = start_time;
                me.now.tolerance = tolerance_defined.then_some(tolerance);
                me.now.stop_time = stop_time_defined.then_some(stop_time);
                me.init_cache = None;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        self.run(Call::EnterInitializationMode, String::new, |me| {
            me.now.state = State::InitializationMode;
            me.now.time = me.now.start_time;
            me.init_cache = None;
            Ok(Status::Ok)
        })
    }

    /// `fmi2ExitInitializationMode`: builds the model (`M::initialize`) and hands it the input
    /// derivatives set so far; Co-Simulation goes to stepComplete, Model Exchange to eventMode.
    /// Invalid parameters are refused and the instance stays in initialization mode (they can
    /// be corrected).
    pub fn exit_initialization_mode(&mut self) -> Status {
        self.run(Call::ExitInitializationMode, String::new, |me| {
            let mut values = me.now.values.clone();
            let mut model = M::initialize(&mut values, me.now.start_time, me.now.tolerance)
                .map_err(|e| format!("the model cannot be initialized: {e}"))?;
            Self::hand_input_derivatives(&mut model, &me.now.input_derivatives)
                .map_err(|e| format!("the model cannot be initialized: {e}"))?;
            me.now.input_derivatives.clear();
            me.now.values = values;
            me.now.model = Some(model);
            me.now.time = me.now.start_time;
            me.now.event_time = me.now.start_time;
            me.now.stale = false;
            me.now.inputs_pending = false;
            // Model Exchange goes on with the event iteration at the start time
            me.now.state = match me.interface {
                Interface::CoSimulation => State::StepComplete,
                Interface::ModelExchange => State::EventMode,
            };
            me.init_cache = None;
            Ok(Status::Ok)
        })
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        self.run(Call::Terminate, String::new, |me| {
            me.now.state = State::Terminated;
            Ok(Status::Ok)
        })
    }

    /// `fmi2Reset`: back to instantiated with the start values (the debug-logging settings and
    /// the saved FMU states stay).
    pub fn reset(&mut self) -> Status {
        self.run(Call::Reset, String::new, |me| {
            me.now = Snapshot::instantiated(me.interface);
            me.init_cache = None;
            Ok(Status::Ok)
        })
    }

    // ---------------------------------------------------------------- get / set

    /// The definition of `vr`, which must exist and be of type `ty`.
    fn lookup(vr: u32, ty: VarType) -> Result<&'static VarDef, String> {
        let def = M::VARIABLES.get(vr as usize).ok_or_else(|| {
            format!(
                "value reference {vr} does not exist (this FMU has value references 0 to {})",
                M::VARIABLES.len().saturating_sub(1)
            )
        })?;
        if def.ty != ty {
            return Err(format!(
                "{} (vr {vr}) is a {:?} variable, not a {ty:?} one",
                def.name, def.ty
            ));
        }
        Ok(def)
    }

    fn ensure_init_cache(&mut self) -> Result<(), String> {
        if self.init_cache.is_none() {
            let mut values = self.now.values.clone();
            let model = M::initialize(&mut values, self.now.start_time, self.now.tolerance)
                .map_err(|e| format!("the calculated values cannot be computed: {e}"))?;
            self.init_cache = Some(Probe { values, model });
        }
        Ok(())
    }

    /// Model Exchange: hand the inputs to the model and bring the outputs and locals in
    /// `values` up to date with the model's time, states and inputs (after `fmi2SetTime`,
    /// `fmi2SetContinuousStates`, a set input, an event or a completed step). The model is
    /// unchanged if it refuses.
    fn sync(&mut self) -> Result<(), String> {
        if !(self.now.stale || self.now.inputs_pending) {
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
        self.now.stale = false;
        self.now.inputs_pending = false;
        Ok(())
    }

    /// Model Exchange: hand newly set inputs to the model (what derivatives, event
    /// indicators, steps and events need; the outputs may stay stale until they are read).
    fn sync_inputs(&mut self) -> Result<(), String> {
        if self.now.inputs_pending {
            self.sync()?;
        }
        Ok(())
    }

    fn get<T>(
        &mut self,
        call: Call,
        ty: VarType,
        vr: Option<&[u32]>,
        value: Option<&mut [T]>,
        convert: fn(Value) -> T,
    ) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |me| {
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                if vr.len() != value.len() {
                    return Err(format!(
                        "vr[] has {} elements, value[] {}",
                        vr.len(),
                        value.len()
                    ));
                }
                for &r in vr {
                    Self::lookup(r, ty)?;
                }
                me.sync()?;
                let from_init = me.now.state == State::InitializationMode
                    && vr.iter().any(|&r| is_calculated(&M::VARIABLES[r as usize]));
                if from_init {
                    me.ensure_init_cache()?;
                }
                for (out, &r) in value.iter_mut().zip(vr) {
                    let source = match &me.init_cache {
                        Some(cache) if from_init && is_calculated(&M::VARIABLES[r as usize]) => {
                            &cache.values
                        }
                        _ => &me.now.values,
                    };
                    *out = convert(source.0[r as usize]);
                }
                Ok(Status::Ok)
            },
        )
    }

    /// Validate every element, then apply all (a refused call changes nothing).
    fn set<T: Copy + std::fmt::Debug>(
        &mut self,
        call: Call,
        ty: VarType,
        vr: Option<&[u32]>,
        value: Option<&[T]>,
        check: fn(&VarDef, T) -> Result<Value, String>,
    ) -> Status {
        self.run(
            call,
            || {
                format!(
                    "vr = {}, value = {}",
                    vr.map_or("NULL".into(), list),
                    value.map_or("NULL".into(), list)
                )
            },
            |me| {
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                if vr.len() != value.len() {
                    return Err(format!(
                        "vr[] has {} elements, value[] {}",
                        vr.len(),
                        value.len()
                    ));
                }
                let state = me.now.state;
                let mut checked = Vec::with_capacity(vr.len());
                for (&r, &x) in vr.iter().zip(value) {
                    let def = Self::lookup(r, ty)?;
                    if !may_set(def, state) {
                        return Err(format!(
                            "cannot set {} (vr {r}) to {x:?}: {}",
                            def.name,
                            why_not_settable(def, state)
                        ));
                    }
                    checked.push((r, check(def, x)?));
                }
                // Co-Simulation after initialization: outputs with direct feedthrough follow
                // the new inputs at once (computed on copies, so a refusal changes nothing)
                let inputs_set = checked
                    .iter()
                    .any(|&(r, _)| M::VARIABLES[r as usize].causality == Causality::Input);
                if me.interface == Interface::CoSimulation && inputs_set {
                    if let Some(model) = me.now.model.as_ref() {
                        let mut next = model.clone();
                        let mut values = me.now.values.clone();
                        for &(r, v) in &checked {
                            values.0[r as usize] = v;
                        }
                        next.inputs_changed(&mut values)
                            .map_err(|e| format!("the model refuses the new inputs: {e}"))?;
                        me.now.model = Some(next);
                        me.now.values = values;
                        me.init_cache = None;
                        return Ok(Status::Ok);
                    }
                }
                for (r, v) in checked {
                    me.now.values.0[r as usize] = v;
                }
                me.init_cache = None;
                // Model Exchange: the inputs take effect at once (see `sync`)
                if me.interface == Interface::ModelExchange
                    && me.now.model.is_some()
                    && !vr.is_empty()
                {
                    me.now.stale = true;
                    me.now.inputs_pending = true;
                }
                Ok(Status::Ok)
            },
        )
    }

    fn check_real(def: &VarDef, x: f64) -> Result<Value, String> {
        if !x.is_finite() {
            return Err(format!(
                "{} (vr {}) = {x} is not a finite number (allowed: {})",
                def.name,
                def.vr,
                range_of(def)
            ));
        }
        if def.min.is_some_and(|m| x < m) || def.max.is_some_and(|m| x > m) {
            return Err(format!(
                "{} (vr {}) = {x}{} is outside its range {}",
                def.name,
                def.vr,
                unit_of(def),
                range_of(def)
            ));
        }
        Ok(Value::Real(x))
    }

    fn check_integer(def: &VarDef, i: i32) -> Result<Value, String> {
        let x = f64::from(i);
        if def.min.is_some_and(|m| x < m) || def.max.is_some_and(|m| x > m) {
            return Err(format!(
                "{} (vr {}) = {i} is outside its range {}",
                def.name,
                def.vr,
                range_of(def)
            ));
        }
        Ok(Value::Integer(i))
    }

    /// An `fmi2Boolean` from C: any non-zero value is true.
    fn check_boolean(_: &VarDef, b: i32) -> Result<Value, String> {
        Ok(Value::Boolean(b != 0))
    }

    pub fn get_real(&mut self, vr: Option<&[u32]>, value: Option<&mut [f64]>) -> Status {
        self.get(Call::GetReal, VarType::Real, vr, value, |v| match v {
            Value::Real(x) => x,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    pub fn get_integer(&mut self, vr: Option<&[u32]>, value: Option<&mut [i32]>) -> Status {
        self.get(Call::GetInteger, VarType::Integer, vr, value, |v| match v {
            Value::Integer(i) => i,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    /// Booleans as `fmi2Boolean` (1 = true, 0 = false).
    pub fn get_boolean(&mut self, vr: Option<&[u32]>, value: Option<&mut [i32]>) -> Status {
        self.get(Call::GetBoolean, VarType::Boolean, vr, value, |v| match v {
            Value::Boolean(b) => i32::from(b),
            other => unreachable!("type checked: {other:?}"),
        })
    }

    pub fn set_real(&mut self, vr: Option<&[u32]>, value: Option<&[f64]>) -> Status {
        self.set(Call::SetReal, VarType::Real, vr, value, Self::check_real)
    }

    pub fn set_integer(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetInteger,
            VarType::Integer,
            vr,
            value,
            Self::check_integer,
        )
    }

    /// Booleans as `fmi2Boolean` (any non-zero value is true).
    pub fn set_boolean(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetBoolean,
            VarType::Boolean,
            vr,
            value,
            Self::check_boolean,
        )
    }

    /// `fmi2GetString` / `fmi2SetString`: the model has no String variables, so any value
    /// reference is refused; `nvr = 0` is fine. `arrays_present`: the value array is not NULL
    /// (only looked at when `nvr > 0`).
    fn string_access(&mut self, call: Call, vr: Option<&[u32]>, arrays_present: bool) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |_| {
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                if !vr.is_empty() && !arrays_present {
                    return Err("value[] is NULL with nvr > 0".into());
                }
                match vr.first() {
                    None => Ok(Status::Ok),
                    Some(&r) => Err(match M::VARIABLES.get(r as usize) {
                        Some(def) => format!(
                            "{} (vr {r}) is a {:?} variable, not a String; this FMU has no String variables",
                            def.name, def.ty
                        ),
                        None => format!(
                            "value reference {r} does not exist; this FMU has no String variables"
                        ),
                    }),
                }
            },
        )
    }

    pub fn get_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::GetString, vr, value_present)
    }

    pub fn set_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::SetString, vr, value_present)
    }

    // ---------------------------------------------------------------- FMU state

    fn require(flag: bool, capability: &str) -> Result<(), String> {
        if flag {
            Ok(())
        } else {
            Err(format!("not supported (capability {capability} is false)"))
        }
    }

    fn known(&self, handle: FmuStateHandle) -> Result<&Snapshot<M>, String> {
        if handle == 0 {
            return Err("FMUstate is NULL".into());
        }
        self.saved.get(&handle).ok_or_else(|| {
            format!("FMUstate {handle:#x} is not a live FMU state of this instance (already freed, or of another instance)")
        })
    }

    /// Store `snapshot` under `*handle` (a new handle if `*handle` is NULL, else overwrite
    /// the existing one, as fmi2GetFMUstate and fmi2DeSerializeFMUstate allow).
    fn store(&mut self, handle: &mut FmuStateHandle, snapshot: Snapshot<M>) -> Result<(), String> {
        if *handle != 0 {
            self.known(*handle)?;
        } else {
            *handle = loop {
                self.handles_issued += 1;
                let h = self
                    .handle_salt
                    .wrapping_add(self.handles_issued.wrapping_mul(0x9e37_79b9_7f4a_7c15))
                    as FmuStateHandle;
                if h != 0 {
                    break h;
                }
            };
        }
        self.saved.insert(*handle, snapshot);
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn get_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.run(Call::GetFmuState, String::new, |me| {
            Self::require(
                M::INFO.capabilities.can_get_and_set_fmu_state,
                "canGetAndSetFMUstate",
            )?;
            let handle =
                state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
            let snapshot = me.now.clone();
            me.store(handle, snapshot)?;
            Ok(Status::Ok)
        })
    }

    /// `fmi2SetFMUstate`: values, model, time, experiment and state machine as saved.
    pub fn set_fmu_state(&mut self, state: FmuStateHandle) -> Status {
        self.run(
            Call::SetFmuState,
            || format!("FMUstate = {state:#x}"),
            |me| {
                Self::require(
                    M::INFO.capabilities.can_get_and_set_fmu_state,
                    "canGetAndSetFMUstate",
                )?;
                me.now = me.known(state)?.clone();
                me.init_cache = None;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2FreeFMUstate` (`*FMUstate == NULL` is ignored).
    pub fn free_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.run(Call::FreeFmuState, String::new, |me| {
            Self::require(
                M::INFO.capabilities.can_get_and_set_fmu_state,
                "canGetAndSetFMUstate",
            )?;
            let handle =
                state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
            if *handle != 0 {
                me.known(*handle)?;
                me.saved.remove(handle);
                *handle = 0;
            }
            Ok(Status::Ok)
        })
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_fmu_state_size(
        &mut self,
        state: FmuStateHandle,
        size: Option<&mut usize>,
    ) -> Status {
        self.run(
            Call::SerializedFmuStateSize,
            || format!("FMUstate = {state:#x}"),
            |me| {
                Self::require(
                    M::INFO.capabilities.can_serialize_fmu_state,
                    "canSerializeFMUstate",
                )?;
                let size = size.ok_or("size is NULL")?;
                *size = serialize::serialize(me.known(state)?).len();
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2SerializeFMUstate`: `out` must have exactly the size from
    /// `fmi2SerializedFMUstateSize`.
    pub fn serialize_fmu_state(&mut self, state: FmuStateHandle, out: Option<&mut [u8]>) -> Status {
        let size = out.as_ref().map(|o| o.len());
        self.run(
            Call::SerializeFmuState,
            || format!("FMUstate = {state:#x}, size = {size:?}"),
            |me| {
                Self::require(M::INFO.capabilities.can_serialize_fmu_state, "canSerializeFMUstate")?;
                let bytes = serialize::serialize(me.known(state)?);
                let out = out.ok_or("serializedState[] is NULL")?;
                if out.len() != bytes.len() {
                    return Err(format!(
                        "size = {} but the serialized state has {} bytes (ask fmi2SerializedFMUstateSize)",
                        out.len(),
                        bytes.len()
                    ));
                }
                out.copy_from_slice(&bytes);
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2DeSerializeFMUstate`: refuses truncated, corrupted and foreign buffers.
    pub fn deserialize_fmu_state(
        &mut self,
        bytes: Option<&[u8]>,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.run(
            Call::DeSerializeFmuState,
            || format!("size = {:?}", bytes.map(|b| b.len())),
            |me| {
                Self::require(
                    M::INFO.capabilities.can_serialize_fmu_state,
                    "canSerializeFMUstate",
                )?;
                let bytes = bytes.ok_or("serializedState[] is NULL")?;
                let handle =
                    state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
                let snapshot = serialize::deserialize::<M>(bytes)
                    .map_err(|e| format!("serialized state refused: {e}"))?;
                if snapshot.interface != me.interface {
                    return Err(format!(
                        "serialized state refused: it was taken from a {} instance, this instance was created for {} (fmuType = {})",
                        snapshot.interface,
                        me.interface,
                        me.interface.type_name()
                    ));
                }
                me.store(handle, snapshot)?;
                Ok(Status::Ok)
            },
        )
    }

    // ---------------------------------------------------------------- derivatives

    /// `fmi2GetDirectionalDerivative`.
    pub fn get_directional_derivative(&mut self) -> Status {
        self.run(Call::GetDirectionalDerivative, String::new, |_| {
            Self::require(
                M::INFO.capabilities.provides_directional_derivative,
                "providesDirectionalDerivative",
            )?;
            Err("not implemented by this FMU's model".into())
        })
    }

    /// Hand input derivatives to `model` in order (at `fmi2ExitInitializationMode`, and to
    /// check them against a probe model before).
    fn hand_input_derivatives(
        model: &mut M,
        derivatives: &[InputDerivative],
    ) -> Result<(), String> {
        for d in derivatives {
            let def = &M::VARIABLES[d.vr as usize];
            model
                .set_input_derivative(d.vr, d.order, d.value)
                .map_err(|e| {
                    format!(
                        "the derivative of order {} of {} (vr {}) = {} is refused by the model: {e}",
                        d.order, def.name, d.vr, d.value
                    )
                })?;
        }
        Ok(())
    }

    /// The checks of `fmi2SetRealInputDerivatives` that need no model: a Real input of
    /// continuous variability, order >= 1, a finite value.
    fn check_input_derivative(r: u32, order: i32, x: f64) -> Result<&'static VarDef, String> {
        let def = Self::lookup(r, VarType::Real)?;
        let what = || {
            format!(
                "the derivative of order {order} of {} (vr {r}) = {x}",
                def.name
            )
        };
        if def.causality != Causality::Input {
            return Err(format!(
                "cannot set {}: it is a variable of causality {:?}; only derivatives of inputs can be set",
                what(),
                def.causality
            ));
        }
        if def.variability != Variability::Continuous {
            return Err(format!(
                "cannot set {}: the input has variability {:?}; only continuous inputs have derivatives",
                what(),
                def.variability
            ));
        }
        if order < 1 {
            return Err(format!(
                "cannot set {}: the order must be >= 1 (1 is the first derivative)",
                what()
            ));
        }
        if !x.is_finite() {
            return Err(format!(
                "cannot set {}: the value is not a finite number",
                what()
            ));
        }
        Ok(def)
    }

    /// `fmi2SetRealInputDerivatives`: the `order[i]`-th derivative of the continuous Real input
    /// `vr[i]` for the next `fmi2DoStep`. Every element is checked, including by the model,
    /// before any is applied. Before the model exists (instantiated, initializationMode) the
    /// derivatives are checked against a model built from the current values and kept until
    /// `fmi2ExitInitializationMode`; in stepComplete they go to the model.
    pub fn set_real_input_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&[f64]>,
    ) -> Status {
        self.run(
            Call::SetRealInputDerivatives,
            || {
                format!(
                    "vr = {}, order = {}, value = {}",
                    vr.map_or("NULL".into(), list),
                    order.map_or("NULL".into(), list),
                    value.map_or("NULL".into(), list)
                )
            },
            |me| {
                Self::require(
                    M::INFO.capabilities.can_interpolate_inputs,
                    "canInterpolateInputs",
                )?;
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let order = order.ok_or("order[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                if vr.len() != order.len() || vr.len() != value.len() {
                    return Err(format!(
                        "vr[] has {} elements, order[] {}, value[] {}",
                        vr.len(),
                        order.len(),
                        value.len()
                    ));
                }
                let mut new = Vec::with_capacity(vr.len());
                for ((&r, &k), &x) in vr.iter().zip(order).zip(value) {
                    Self::check_input_derivative(r, k, x)?;
                    new.push(InputDerivative {
                        vr: r,
                        order: k,
                        value: x,
                    });
                }
                match me.now.model.as_ref() {
                    Some(model) => {
                        // all or nothing: apply to a copy, keep it if every element is accepted
                        let mut next = model.clone();
                        Self::hand_input_derivatives(&mut next, &new)?;
                        me.now.model = Some(next);
                    }
                    None => {
                        let mut pending = me.now.input_derivatives.clone();
                        for d in new {
                            match pending.binary_search_by_key(&(d.vr, d.order), |p| (p.vr, p.order)) {
                                Ok(i) => pending[i] = d,
                                Err(i) => pending.insert(i, d),
                            }
                        }
                        let mut values = me.now.values.clone();
                        let mut probe =
                            M::initialize(&mut values, me.now.start_time, me.now.tolerance)
                                .map_err(|e| {
                                    format!(
                                        "the derivatives cannot be checked against the model while its parameters are invalid: {e}"
                                    )
                                })?;
                        Self::hand_input_derivatives(&mut probe, &pending)?;
                        me.now.input_derivatives = pending;
                    }
                }
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2GetRealOutputDerivatives`: the `order[i]`-th derivative of the Real output `vr[i]`
    /// at the current time, for the outputs whose derivatives the model knows. All are computed
    /// before any is written (a refused call leaves `value[]` as it was).
    pub fn get_real_output_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&mut [f64]>,
    ) -> Status {
        self.run(
            Call::GetRealOutputDerivatives,
            || {
                format!(
                    "vr = {}, order = {}",
                    vr.map_or("NULL".into(), list),
                    order.map_or("NULL".into(), list)
                )
            },
            |me| {
                let max = M::INFO.capabilities.max_output_derivative_order;
                if max == 0 {
                    return Err("not supported (capability maxOutputDerivativeOrder is 0)".into());
                }
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let order = order.ok_or("order[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                if vr.len() != order.len() || vr.len() != value.len() {
                    return Err(format!(
                        "vr[] has {} elements, order[] {}, value[] {}",
                        vr.len(),
                        order.len(),
                        value.len()
                    ));
                }
                for (&r, &k) in vr.iter().zip(order) {
                    let def = Self::lookup(r, VarType::Real)?;
                    if def.causality != Causality::Output {
                        return Err(format!(
                            "{} (vr {r}) is a variable of causality {:?}; derivatives are provided for outputs only",
                            def.name, def.causality
                        ));
                    }
                    if !(1..=i64::from(max)).contains(&i64::from(k)) {
                        return Err(format!(
                            "order {k} for {} (vr {r}): the order must be between 1 and maxOutputDerivativeOrder = {max}",
                            def.name
                        ));
                    }
                }
                let model = me.now.model.as_ref().ok_or_else(|| {
                    format!(
                        "the instance has no model (state {} was restored from a state taken before initialization)",
                        me.now.state
                    )
                })?;
                let mut out = Vec::with_capacity(vr.len());
                for (&r, &k) in vr.iter().zip(order) {
                    let def = &M::VARIABLES[r as usize];
                    let d = model.output_derivative(r, k).map_err(|e| {
                        format!(
                            "the derivative of order {k} of {} (vr {r}) is not available: {e}",
                            def.name
                        )
                    })?;
                    out.push(d);
                }
                value.copy_from_slice(&out);
                Ok(Status::Ok)
            },
        )
    }

    // ---------------------------------------------------------------- stepping

    /// `fmi2DoStep` from `current_communication_point` (the instance's time, up to round-off)
    /// over `communication_step_size` > 0. A model failure leaves values, model and time as
    /// they were and puts the instance into state `error` (`fmi2SetFMUstate` or `fmi2Reset`
    /// recover).
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
        no_set_fmu_state_prior_to_current_point: bool,
    ) -> Status {
        let (t, h) = (current_communication_point, communication_step_size);
        self.run(
            Call::DoStep,
            || format!("currentCommunicationPoint = {t}, communicationStepSize = {h}, noSetFMUStatePriorToCurrentPoint = {no_set_fmu_state_prior_to_current_point}"),
            |me| {
                let now = me.now.time;
                if !t.is_finite() {
                    return Err(format!("currentCommunicationPoint = {t} is not a finite number"));
                }
                if !(h.is_finite() && h > 0.0) {
                    return Err(format!(
                        "communicationStepSize = {h}: the step size must be a finite number > 0"
                    ));
                }
                if (t - now).abs() > tolerance_at(now) {
                    return Err(format!(
                        "currentCommunicationPoint = {t} is not the instance's time {now} (difference {:e}): a step must start where the last one ended",
                        t - now
                    ));
                }
                let t_end = t + h;
                if t_end <= now {
                    return Err(format!(
                        "the step ends at {t_end}, not after the instance's time {now} (communicationStepSize = {h} is below round-off)"
                    ));
                }
                if let Some(stop) = me.now.stop_time {
                    if t_end > stop + tolerance_at(stop) {
                        return Err(format!(
                            "the step would end at {t_end}, after stopTime = {stop} set in fmi2SetupExperiment"
                        ));
                    }
                }
                let mut values = me.now.values.clone();
                let logger = &me.logger;
                let model = me.now.model.as_mut().expect("a model exists in state stepComplete");
                let mut event = |what: std::fmt::Arguments<'_>| {
                    logger.log(Status::Ok, LOG_EVENTS, || {
                        format!("fmi2DoStep: event in the step from t = {now} to {t_end}: {what}")
                    })
                };
                match model.do_step(&mut values, t_end, &mut event) {
                    Ok(()) => {
                        me.now.values = values;
                        me.now.time = t_end;
                        Ok(Status::Ok)
                    }
                    Err(e) => {
                        me.now.state = State::Error;
                        Err(format!(
                            "the model failed in the step from t = {now} to {t_end}: {e}; values and time are those at t = {now}, the instance is in state error (fmi2SetFMUstate or fmi2Reset recover)"
                        ))
                    }
                }
            },
        )
    }

    /// `fmi2CancelStep`: only allowed while an asynchronous step runs, which never happens.
    pub fn cancel_step(&mut self) -> Status {
        self.run(Call::CancelStep, String::new, |_| {
            Err("no asynchronous step is running (this FMU never returns fmi2Pending)".into())
        })
    }

    /// The common part of the `fmi2Get*Status` functions: state, kind and value pointer.
    fn status_query(
        &mut self,
        call: Call,
        kind: u32,
        value_present: bool,
        answer: impl FnOnce(&Self, StatusKind) -> Option<Outcome>,
    ) -> Status {
        self.run(
            call,
            || format!("s = {kind}"),
            |me| {
                let k = StatusKind::from_raw(kind).ok_or_else(|| {
                    format!("unknown fmi2StatusKind {kind} (0 to 3 are defined)")
                })?;
                if !value_present {
                    return Err("value is NULL".into());
                }
                match answer(me, k) {
                    Some(outcome) => outcome,
                    None => me.discard(call, || {
                        format!(
                            "{} is not available from {call} (this FMU runs every step synchronously and never returns fmi2Pending or fmi2Discard from fmi2DoStep)",
                            k.name()
                        )
                    }),
                }
            },
        )
    }

    /// `fmi2GetStatus`: `fmi2DoStepStatus` exists only for asynchronous steps -> fmi2Discard.
    pub fn get_status(&mut self, kind: u32, value_present: bool) -> Status {
        self.status_query(Call::GetStatus, kind, value_present, |_, _| None)
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the instance's time.
    pub fn get_real_status(&mut self, kind: u32, value: Option<&mut f64>) -> Status {
        let present = value.is_some();
        self.status_query(Call::GetRealStatus, kind, present, |me, k| {
            (k == StatusKind::LastSuccessfulTime).then(|| {
                if let Some(v) = value {
                    *v = me.now.time;
                }
                Ok(Status::Ok)
            })
        })
    }

    /// `fmi2GetIntegerStatus`: FMI 2.0 defines no Integer status -> fmi2Discard.
    pub fn get_integer_status(&mut self, kind: u32, value: Option<&mut i32>) -> Status {
        let present = value.is_some();
        self.status_query(Call::GetIntegerStatus, kind, present, |_, _| None)
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` is false (the FMU never asks to stop).
    pub fn get_boolean_status(&mut self, kind: u32, value: Option<&mut i32>) -> Status {
        let present = value.is_some();
        self.status_query(Call::GetBooleanStatus, kind, present, |_, k| {
            (k == StatusKind::Terminated).then(|| {
                if let Some(v) = value {
                    *v = 0;
                }
                Ok(Status::Ok)
            })
        })
    }

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` exists only for asynchronous steps.
    pub fn get_string_status(&mut self, kind: u32, value_present: bool) -> Status {
        self.status_query(Call::GetStringStatus, kind, value_present, |_, _| None)
    }

    // ---------------------------------------------------------------- Model Exchange

    /// The number of continuous states: the table's variables named by a `derivative_of`.
    pub fn number_of_states() -> usize {
        M::VARIABLES
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .count()
    }

    /// The number of event indicators (`numberOfEventIndicators`; 0 without Model Exchange).
    pub fn number_of_event_indicators() -> usize {
        M::INFO
            .model_exchange
            .map_or(0, |me| me.number_of_event_indicators as usize)
    }

    /// The name of continuous state `i` (the variable its derivative names).
    fn state_name(i: usize) -> &'static str {
        M::VARIABLES
            .iter()
            .filter_map(|v| v.derivative_of)
            .nth(i)
            .unwrap_or("?")
    }

    /// The name of the derivative of continuous state `i`.
    fn derivative_name(i: usize) -> &'static str {
        M::VARIABLES
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .nth(i)
            .map_or("?", |v| v.name)
    }

    /// An array argument of a Model-Exchange function: present (not NULL) and of the size the
    /// FMU has (`what` names the count, e.g. "nx").
    fn sized<T>(
        array: Option<T>,
        len: impl Fn(&T) -> usize,
        name: &str,
        count: &str,
        expected: usize,
        of_what: &str,
    ) -> Result<T, String> {
        let array = array.ok_or_else(|| format!("{name} is NULL with {count} > 0"))?;
        let n = len(&array);
        if n != expected {
            return Err(format!(
                "{count} = {n}, but this FMU has {expected} {of_what}"
            ));
        }
        Ok(array)
    }

    /// `f` on the model the Model-Exchange queries read: the instance's model (with the
    /// inputs set so far, see `sync_inputs`), or before `fmi2ExitInitializationMode` the
    /// model that the current parameter and input values build.
    fn with_me_model<R>(&mut self, f: impl FnOnce(&M) -> R) -> Result<R, String> {
        self.sync_inputs()?;
        if let Some(model) = self.now.model.as_ref() {
            return Ok(f(model));
        }
        self.ensure_init_cache()?;
        let probe = self.init_cache.as_ref().expect("just computed");
        Ok(f(&probe.model))
    }

    /// The model of a running Model-Exchange instance (eventMode, continuousTimeMode).
    fn running_model(&mut self) -> &mut M {
        self.now
            .model
            .as_mut()
            .expect("a model exists in eventMode and continuousTimeMode")
    }

    /// `fmi2EnterEventMode`: from continuousTimeMode (or eventMode) to eventMode; the current
    /// time becomes the event instant (`fmi2SetTime` cannot go back before it).
    pub fn enter_event_mode(&mut self) -> Status {
        self.run(Call::EnterEventMode, String::new, |me| {
            me.now.state = State::EventMode;
            me.now.event_time = me.now.time;
            Ok(Status::Ok)
        })
    }

    /// `fmi2NewDiscreteStates`: the event iteration of the model at the current time (mode
    /// switches, jumps of the continuous states). The model settles every switch in one
    /// call, so `newDiscreteStatesNeeded` is false; it never asks to terminate, its nominals
    /// never change and it has no time events. A model failure leaves values and model as
    /// they were and puts the instance into state `error`.
    pub fn new_discrete_states(&mut self, info: Option<&mut EventInfo>) -> Status {
        self.run(Call::NewDiscreteStates, String::new, |me| {
            let info = info.ok_or("fmi2eventInfo is NULL")?;
            me.sync_inputs()?;
            let t = me.now.time;
            let logger = &me.logger;
            let mut event = |what: std::fmt::Arguments<'_>| {
                logger.log(Status::Ok, LOG_EVENTS, || {
                    format!("fmi2NewDiscreteStates: event at t = {t}: {what}")
                })
            };
            let model = me
                .now
                .model
                .as_mut()
                .expect("a model exists in eventMode");
            match model.me_event_update(&me.now.values, &mut event) {
                Ok(changed) => {
                    me.now.stale = true;
                    *info = EventInfo {
                        values_of_continuous_states_changed: changed,
                        ..EventInfo::default()
                    };
                    Ok(Status::Ok)
                }
                Err(e) => {
                    me.now.state = State::Error;
                    Err(format!(
                        "the model failed in the event iteration at t = {t}: {e}; values and states are those before the call, the instance is in state error (fmi2SetFMUstate or fmi2Reset recover)"
                    ))
                }
            }
        })
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.run(Call::EnterContinuousTimeMode, String::new, |me| {
            me.now.state = State::ContinuousTimeMode;
            Ok(Status::Ok)
        })
    }

    /// `fmi2CompletedIntegratorStep`: the master accepted an integrator step at the current
    /// time (the model updates its running extremes). The model never asks for an event or
    /// to terminate here: `enterEventMode` and `terminateSimulation` are false.
    pub fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior_to_current_point: bool,
        enter_event_mode: Option<&mut bool>,
        terminate_simulation: Option<&mut bool>,
    ) -> Status {
        self.run(
            Call::CompletedIntegratorStep,
            || {
                format!(
                    "noSetFMUStatePriorToCurrentPoint = {no_set_fmu_state_prior_to_current_point}"
                )
            },
            |me| {
                let enter = enter_event_mode.ok_or("enterEventMode is NULL")?;
                let terminate = terminate_simulation.ok_or("terminateSimulation is NULL")?;
                me.sync_inputs()?;
                me.running_model().me_completed_step();
                me.now.stale = true;
                *enter = false;
                *terminate = false;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2SetTime`: a finite time, not before the last event instant (an event cannot be
    /// undone; `fmi2SetFMUstate` can go back). Times after `stopTime` are accepted: a
    /// variable-step integrator evaluates the model beyond the end of its interval.
    pub fn set_time(&mut self, time: f64) -> Status {
        self.run(
            Call::SetTime,
            || format!("time = {time}"),
            |me| {
                if !time.is_finite() {
                    return Err(format!("time = {time} is not a finite number"));
                }
                let event = me.now.event_time;
                if time < event - tolerance_at(event) {
                    return Err(format!(
                        "time = {time} is before the last event instant t = {event} (difference {:e}): the FMU cannot go back over an event (restore an FMU state taken before it instead)",
                        time - event
                    ));
                }
                let mut next = me.running_model().clone();
                next.me_set_time(time)
                    .map_err(|e| format!("time = {time} is refused by the model: {e}"))?;
                me.now.model = Some(next);
                me.now.time = time;
                if me.now.state == State::EventMode {
                    me.now.event_time = time;
                }
                me.now.stale = true;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2SetContinuousStates`: `nx` finite states in the order of the `derivative`
    /// attributes (ModelStructure/Derivatives).
    pub fn set_continuous_states(&mut self, x: Option<&[f64]>) -> Status {
        self.run(
            Call::SetContinuousStates,
            || format!("x = {}", x.map_or("NULL".into(), list)),
            |me| {
                let x = Self::sized(
                    x,
                    |x| x.len(),
                    "x[]",
                    "nx",
                    Self::number_of_states(),
                    "continuous states",
                )?;
                if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                    return Err(format!(
                        "x[{i}] = {} ({}) is not a finite number",
                        x[i],
                        Self::state_name(i)
                    ));
                }
                let mut next = me.running_model().clone();
                next.me_set_states(x)
                    .map_err(|e| format!("the states are refused by the model: {e}"))?;
                me.now.model = Some(next);
                me.now.stale = true;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2GetDerivatives`: the state derivatives at the current time, states and inputs.
    /// A non-finite derivative (states far outside the model's range) is `fmi2Discard`
    /// (the integrator should reduce its step), and nothing is written.
    pub fn get_derivatives(&mut self, dx: Option<&mut [f64]>) -> Status {
        self.get_finite_vector(
            Call::GetDerivatives,
            dx,
            (
                "derivatives[]",
                "nx",
                Self::number_of_states(),
                "continuous states",
            ),
            |i| format!(" ({})", Self::derivative_name(i)),
            |m, out| m.me_derivatives(out),
        )
    }

    /// `fmi2GetEventIndicators`: `ni` indicators at the current time, states and inputs (an
    /// event is a change of sign). Non-finite values are `fmi2Discard`, as for derivatives.
    pub fn get_event_indicators(&mut self, z: Option<&mut [f64]>) -> Status {
        self.get_finite_vector(
            Call::GetEventIndicators,
            z,
            (
                "eventIndicators[]",
                "ni",
                Self::number_of_event_indicators(),
                "event indicators",
            ),
            |_| String::new(),
            |m, out| m.me_event_indicators(out),
        )
    }

    /// The shared part of `fmi2GetDerivatives` and `fmi2GetEventIndicators`: the caller's
    /// array must have the FMU's size; the model fills a scratch copy (on the stack for up to
    /// 64 elements: no allocation per call), which is handed over only if every value is
    /// finite, else `fmi2Discard` naming the first bad element.
    fn get_finite_vector(
        &mut self,
        call: Call,
        out: Option<&mut [f64]>,
        (array, count, expected, of_what): (&str, &str, usize, &str),
        name_of: fn(usize) -> String,
        fill: impl FnOnce(&M, &mut [f64]),
    ) -> Status {
        let n = out.as_ref().map_or(0, |a| a.len());
        self.run(
            call,
            || format!("{count} = {n}"),
            |me| {
                let out = Self::sized(out, |o| o.len(), array, count, expected, of_what)?;
                let mut stack = [0.0; 64];
                let mut heap = Vec::new();
                let scratch: &mut [f64] = if out.len() <= stack.len() {
                    &mut stack[..out.len()]
                } else {
                    heap.resize(out.len(), 0.0);
                    &mut heap
                };
                me.with_me_model(|m| fill(m, scratch))?;
                if let Some(i) = scratch.iter().position(|v| !v.is_finite()) {
                    let (t, v) = (me.now.time, scratch[i]);
                    let name = array.trim_end_matches("[]");
                    return me.discard(call, || {
                        format!(
                            "{name}[{i}]{} = {v} at t = {t} is not a finite number (the states are outside what the model can evaluate); reduce the step",
                            name_of(i)
                        )
                    });
                }
                out.copy_from_slice(scratch);
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status {
        let n = x.as_ref().map_or(0, |a| a.len());
        self.run(
            Call::GetContinuousStates,
            || format!("nx = {n}"),
            |me| {
                let x = Self::sized(
                    x,
                    |x| x.len(),
                    "x[]",
                    "nx",
                    Self::number_of_states(),
                    "continuous states",
                )?;
                me.with_me_model(|m| m.me_states(x))?;
                Ok(Status::Ok)
            },
        )
    }

    /// `fmi2GetNominalsOfContinuousStates` (each finite and > 0, as the standard requires).
    pub fn get_nominals_of_continuous_states(&mut self, nominal: Option<&mut [f64]>) -> Status {
        let n = nominal.as_ref().map_or(0, |a| a.len());
        self.run(
            Call::GetNominalsOfContinuousStates,
            || format!("nx = {n}"),
            |me| {
                let nominal = Self::sized(
                    nominal,
                    |x| x.len(),
                    "x_nominal[]",
                    "nx",
                    Self::number_of_states(),
                    "continuous states",
                )?;
                let mut out = vec![1.0; nominal.len()];
                me.with_me_model(|m| m.me_nominals(&mut out))?;
                if let Some(i) = out.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(format!(
                        "the model gives the nominal {} for state {} (a nominal must be finite and > 0)",
                        out[i],
                        Self::state_name(i)
                    ));
                }
                nominal.copy_from_slice(&out);
                Ok(Status::Ok)
            },
        )
    }
}
