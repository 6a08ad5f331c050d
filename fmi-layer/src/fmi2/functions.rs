//! The FMI 2.0 functions of an instance, each named after its C function: the standard's own
//! checks and state transitions around the shared bodies of `crate::instance` (which check,
//! log and do the work for both standards). `fmi2Instantiate` with its `fmuType` and GUID,
//! `fmi2SetupExperiment`, the typed get/set, FMU states, derivatives, `fmi2DoStep` and the
//! status queries, and the Model Exchange functions.

use model_description::VarType;

use super::state::{Call, Fmi2, State};
use crate::instance::{EventInfo, FmuStateHandle, StepOptions};
use crate::interface::Interface;
use crate::logging::{LogCategory, LogSink, Logger};
use crate::model::{Model, Value};
use crate::status::{Done, Outcome, Status};
use crate::variables;

/// An FMI 2.0 instance of the model `M`.
pub type Instance<M> = crate::instance::Instance<M, Fmi2>;

/// `fmi2Type` value of Co-Simulation.
pub const FMI2_CO_SIMULATION: u32 = 1;
/// `fmi2Type` value of Model Exchange.
pub const FMI2_MODEL_EXCHANGE: u32 = 0;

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
        Some(Instance::new(logger, interface, StepOptions::default()))
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: Option<&[Option<&str>]>,
    ) -> Status {
        self.debug_logging(Call::SetDebugLogging, logging_on, categories)
    }

    /// `fmi2FreeInstance`: only the log line; the shell drops the instance.
    pub fn free_instance(&mut self) -> Status {
        self.free(Call::FreeInstance)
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
            |inst| {
                inst.experiment(
                    tolerance_defined.then_some(tolerance),
                    start_time,
                    stop_time_defined.then_some(stop_time),
                )?;
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        self.run(Call::EnterInitializationMode, String::new, |inst| {
            inst.enter_initialization();
            Ok(Done::Ok)
        })
    }

    /// `fmi2ExitInitializationMode`: builds the model; Co-Simulation goes to stepComplete,
    /// Model Exchange to eventMode (the event iteration at the start time).
    pub fn exit_initialization_mode(&mut self) -> Status {
        self.run(Call::ExitInitializationMode, String::new, |inst| {
            inst.exit_initialization(match inst.interface {
                Interface::CoSimulation => State::StepComplete,
                Interface::ModelExchange => State::EventMode,
            })
        })
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        self.run(Call::Terminate, String::new, |inst| {
            inst.now.state = State::Terminated;
            Ok(Done::Ok)
        })
    }

    /// `fmi2Reset`: back to instantiated with the start values (the debug-logging settings and
    /// the saved FMU states stay).
    pub fn reset(&mut self) -> Status {
        self.run(Call::Reset, String::new, |inst| {
            inst.reset_to_start();
            Ok(Done::Ok)
        })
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
        self.set(
            Call::SetReal,
            VarType::Real,
            vr,
            value,
            variables::check_real,
        )
    }

    pub fn set_integer(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetInteger,
            VarType::Integer,
            vr,
            value,
            variables::check_integer,
        )
    }

    /// Booleans as `fmi2Boolean` (any non-zero value is true).
    pub fn set_boolean(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetBoolean,
            VarType::Boolean,
            vr,
            value,
            variables::check_boolean,
        )
    }

    pub fn get_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::GetString, vr, value_present)
    }

    pub fn set_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::SetString, vr, value_present)
    }

    // ------------------------------------------------------------ FMU states

    /// `fmi2GetFMUstate`.
    pub fn get_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.save_state(Call::GetFmuState, state)
    }

    /// `fmi2SetFMUstate`: values, model, time, experiment and state machine as saved.
    pub fn set_fmu_state(&mut self, state: FmuStateHandle) -> Status {
        self.restore_state(Call::SetFmuState, state)
    }

    /// `fmi2FreeFMUstate` (`*FMUstate == NULL` is ignored).
    pub fn free_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.free_state(Call::FreeFmuState, state)
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_fmu_state_size(
        &mut self,
        state: FmuStateHandle,
        size: Option<&mut usize>,
    ) -> Status {
        self.state_size(Call::SerializedFmuStateSize, state, size)
    }

    /// `fmi2SerializeFMUstate`: `out` must have exactly the size from
    /// `fmi2SerializedFMUstateSize`.
    pub fn serialize_fmu_state(&mut self, state: FmuStateHandle, out: Option<&mut [u8]>) -> Status {
        self.serialize_state(Call::SerializeFmuState, state, out)
    }

    /// `fmi2DeSerializeFMUstate`: refuses truncated, corrupted and foreign buffers.
    pub fn deserialize_fmu_state(
        &mut self,
        bytes: Option<&[u8]>,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.deserialize_state(Call::DeSerializeFmuState, bytes, state)
    }

    // ------------------------------------------------------------ derivatives

    /// `fmi2GetDirectionalDerivative`.
    pub fn get_directional_derivative(&mut self) -> Status {
        self.directional_derivative(
            Call::GetDirectionalDerivative,
            "providesDirectionalDerivative",
        )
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
        self.input_derivatives(Call::SetRealInputDerivatives, vr, order, value)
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
        self.output_derivatives(Call::GetRealOutputDerivatives, vr, order, value)
    }

    // ------------------------------------------------------------ Co-Simulation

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
            |inst| {
                inst.step(Call::DoStep, t, h, false)?;
                Ok(Done::Ok)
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
            |inst| {
                let k = StatusKind::from_raw(kind).ok_or_else(|| {
                    format!("unknown fmi2StatusKind {kind} (0 to 3 are defined)")
                })?;
                if !value_present {
                    return Err("value is NULL".into());
                }
                match answer(inst, k) {
                    Some(outcome) => outcome,
                    None => Ok(Done::Discarded(format!(
                        "{} is not available from {call} (this FMU runs every step synchronously and never returns fmi2Pending or fmi2Discard from fmi2DoStep)",
                        k.name()
                    ))),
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
        self.status_query(Call::GetRealStatus, kind, present, |inst, k| {
            (k == StatusKind::LastSuccessfulTime).then(|| {
                if let Some(v) = value {
                    *v = inst.now.time;
                }
                Ok(Done::Ok)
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
                Ok(Done::Ok)
            })
        })
    }

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` exists only for asynchronous steps.
    pub fn get_string_status(&mut self, kind: u32, value_present: bool) -> Status {
        self.status_query(Call::GetStringStatus, kind, value_present, |_, _| None)
    }

    // ------------------------------------------------------------ Model Exchange

    /// `fmi2EnterEventMode`: from continuousTimeMode (or eventMode) to eventMode; the current
    /// time becomes the event instant (`fmi2SetTime` cannot go back before it).
    pub fn enter_event_mode(&mut self) -> Status {
        self.switch_to_event_mode(Call::EnterEventMode)
    }

    /// `fmi2NewDiscreteStates`: the event iteration at the current time (see
    /// `event_iteration`): `newDiscreteStatesNeeded` is false after one call.
    pub fn new_discrete_states(&mut self, info: Option<&mut EventInfo>) -> Status {
        self.event_iteration(Call::NewDiscreteStates, info, "fmi2eventInfo")
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.switch_to_continuous_time_mode(Call::EnterContinuousTimeMode)
    }

    /// `fmi2CompletedIntegratorStep`.
    pub fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior_to_current_point: bool,
        enter_event_mode: Option<&mut bool>,
        terminate_simulation: Option<&mut bool>,
    ) -> Status {
        self.integrator_step_completed(
            Call::CompletedIntegratorStep,
            no_set_fmu_state_prior_to_current_point,
            enter_event_mode,
            terminate_simulation,
        )
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, time: f64) -> Status {
        self.time_to(Call::SetTime, time)
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: Option<&[f64]>) -> Status {
        self.states_to(Call::SetContinuousStates, x)
    }

    /// `fmi2GetDerivatives`.
    pub fn get_derivatives(&mut self, dx: Option<&mut [f64]>) -> Status {
        self.derivatives(Call::GetDerivatives, dx)
    }

    /// `fmi2GetEventIndicators`.
    pub fn get_event_indicators(&mut self, z: Option<&mut [f64]>) -> Status {
        self.event_indicators(Call::GetEventIndicators, z)
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status {
        self.states(Call::GetContinuousStates, x)
    }

    /// `fmi2GetNominalsOfContinuousStates`.
    pub fn get_nominals_of_continuous_states(&mut self, nominal: Option<&mut [f64]>) -> Status {
        self.nominals(Call::GetNominalsOfContinuousStates, nominal)
    }
}
