//! The FMI 3.0 functions of an instance, each named after its C function: the standard's own
//! checks and state transitions around the shared bodies of `crate::instance`. What FMI 3.0
//! has and FMI 2.0 has not: the instantiation token and the two instantiate functions (with
//! event mode and early return for Co-Simulation), the experiment as arguments of
//! `fmi3EnterInitializationMode`, typed access with `nValues`, the variable dependencies from
//! the table, `fmi3DoStep` with early return at the model's events, Event Mode in
//! Co-Simulation, `fmi3UpdateDiscreteStates`, and the refusals of what this FMU does not
//! provide (Scheduled Execution, clocks, configuration mode, adjoint and directional
//! derivatives, `fmi3EvaluateDiscreteStates`).

use model_description::{Causality, Deps, Initial, VarDef, VarType, Variability};

use super::state::{Call, Fmi3, State};
use crate::instance::{EventInfo, StepEnd, StepOptions};
use crate::interface::Interface;
use crate::logging::{LogCategory, LogSink, Logger};
use crate::model::{Model, Value};
use crate::standard::Standard;
use crate::status::{Done, Status};
use crate::variables::{self, Extra};

/// An FMI 3.0 instance of the model `M`.
pub type Instance<M> = crate::instance::Instance<M, Fmi3>;

/// `fmi3DependencyKind` `fmi3Dependent`: the unknown depends on the known without a
/// particular structure (the only kind this FMU reports).
pub const FMI3_DEPENDENT: u32 = 5;

/// What `fmi3DoStep` returns besides its status.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepResult {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// One dependency of `fmi3GetVariableDependencies` (scalar variables: element indices 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dependency {
    pub independent: u32,
    pub kind: u32,
}

impl<M: Model> Instance<M> {
    /// `fmi3InstantiateModelExchange` / `fmi3InstantiateCoSimulation`. Refuses (`None`, with a
    /// logged message) a NULL or empty instance name, Model Exchange for a model without it, an
    /// instantiation token other than `M::INSTANTIATION_TOKEN`, and required intermediate
    /// variables (this FMU provides no intermediate update).
    pub fn instantiate(
        interface: Interface,
        instance_name: Option<&str>,
        token: Option<&str>,
        sink: Option<Box<dyn LogSink>>,
        logging_on: bool,
        options: StepOptions,
        required_intermediate_variables: usize,
    ) -> Option<Instance<M>> {
        let name = instance_name.unwrap_or("");
        let logger = Logger::new(sink, name, M::INFO.log_categories, logging_on);
        let function = super::state::instantiate_name(interface);
        logger.log(Status::Ok, LogCategory::Calls, || {
            format!(
                "{function}(instantiationToken = {token:?}, loggingOn = {logging_on}, eventModeUsed = {}, earlyReturnAllowed = {}, nRequiredIntermediateVariables = {required_intermediate_variables})",
                options.event_mode_used, options.early_return_allowed
            )
        });
        let refusal = if instance_name.is_none_or(|n| n.trim().is_empty()) {
            Some("instanceName is NULL or empty".to_string())
        } else if interface == Interface::ModelExchange && M::INFO.model_exchange.is_none() {
            Some(format!(
                "{} implements FMI 3.0 Co-Simulation only (fmi3InstantiateCoSimulation)",
                M::INFO.model_identifier
            ))
        } else if required_intermediate_variables > 0 {
            Some(format!(
                "nRequiredIntermediateVariables = {required_intermediate_variables}: this FMU provides no intermediate update (providesIntermediateUpdate = false)"
            ))
        } else {
            match token {
                None => Some("instantiationToken is NULL".to_string()),
                Some(t) if t != M::INSTANTIATION_TOKEN => Some(format!(
                    "instantiationToken \"{t}\" does not match this FMU's \"{}\" (the modelDescription.xml belongs to another build)",
                    M::INSTANTIATION_TOKEN
                )),
                Some(_) => None,
            }
        };
        if let Some(why) = refusal {
            logger.log(Status::Error, LogCategory::StatusError, || {
                format!("{function}: {why}; no instance created")
            });
            return None;
        }
        let options = match interface {
            Interface::CoSimulation => options,
            Interface::ModelExchange => StepOptions::default(),
        };
        Some(Instance::new(logger, interface, options))
    }

    /// Refusal of `fmi3InstantiateScheduledExecution`, logged to the master's logger.
    pub fn refuse_scheduled_execution(sink: Option<Box<dyn LogSink>>, instance_name: &str) {
        let logger = Logger::new(sink, instance_name, M::INFO.log_categories, true);
        logger.log(Status::Error, LogCategory::StatusError, || {
            format!(
                "fmi3InstantiateScheduledExecution: {} does not implement Scheduled Execution (only Co-Simulation and Model Exchange); no instance created",
                M::INFO.model_identifier
            )
        });
    }

    /// Event mode and early return of this instance.
    pub fn options(&self) -> StepOptions {
        self.options
    }

    // ------------------------------------------------------------ life cycle

    /// `fmi3SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: Option<&[Option<&str>]>,
    ) -> Status {
        self.debug_logging(Call::SetDebugLogging, logging_on, categories)
    }

    /// `fmi3FreeInstance`: only the log line; the shell drops the instance.
    pub fn free_instance(&mut self) -> Status {
        self.free(Call::FreeInstance)
    }

    /// `fmi3EnterInitializationMode`, with the experiment (FMI 2.0's `fmi2SetupExperiment`).
    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        self.run(
            Call::EnterInitializationMode,
            || {
                format!(
                    "tolerance = {tolerance:?}, startTime = {start_time}, stopTime = {stop_time:?}"
                )
            },
            |inst| {
                inst.experiment(tolerance, start_time, stop_time)?;
                inst.enter_initialization();
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi3ExitInitializationMode`: builds the model; Co-Simulation goes to Step Mode (Event
    /// Mode with `eventModeUsed`), Model Exchange to Event Mode.
    pub fn exit_initialization_mode(&mut self) -> Status {
        self.run(Call::ExitInitializationMode, String::new, |inst| {
            let next = match inst.interface {
                Interface::CoSimulation if !inst.options.event_mode_used => State::StepMode,
                _ => State::EventMode,
            };
            inst.exit_initialization(next)
        })
    }

    /// `fmi3EnterEventMode`: Model Exchange from Continuous-Time Mode, Co-Simulation (with
    /// `eventModeUsed`) from Step Mode.
    pub fn enter_event_mode(&mut self) -> Status {
        if self.interface == Interface::CoSimulation && !self.options.event_mode_used {
            return self.run(Call::EnterEventMode, String::new, |_| {
                Err("the instance was created with eventModeUsed = false: Co-Simulation without Event Mode".into())
            });
        }
        self.switch_to_event_mode(Call::EnterEventMode)
    }

    /// `fmi3EnterStepMode`: Co-Simulation from Event Mode.
    pub fn enter_step_mode(&mut self) -> Status {
        self.run(Call::EnterStepMode, String::new, |inst| {
            inst.now.state = State::StepMode;
            Ok(Done::Ok)
        })
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Status {
        self.run(Call::Terminate, String::new, |inst| {
            inst.now.state = State::Terminated;
            Ok(Done::Ok)
        })
    }

    /// `fmi3Reset`: back to Instantiated with the start values.
    pub fn reset(&mut self) -> Status {
        self.run(Call::Reset, String::new, |inst| {
            inst.reset_to_start();
            Ok(Done::Ok)
        })
    }

    /// `fmi3EnterConfigurationMode`: refused, the FMU has no structural parameters.
    pub fn enter_configuration_mode(&mut self) -> Status {
        self.run(Call::EnterConfigurationMode, String::new, |_| {
            Err("this FMU has no structural parameters (no Configuration Mode)".into())
        })
    }

    /// `fmi3ExitConfigurationMode`: never in Configuration Mode, so refused by the table.
    pub fn exit_configuration_mode(&mut self) -> Status {
        self.run(Call::ExitConfigurationMode, String::new, |_| {
            Err("this FMU has no structural parameters (no Configuration Mode)".into())
        })
    }

    // ------------------------------------------------------------ values

    /// `fmi3GetFloat64` (also `time` and the event indicators, see `Fmi3::extras`).
    pub fn get_float64(&mut self, vr: Option<&[u32]>, value: Option<&mut [f64]>) -> Status {
        self.get(Call::GetFloat64, VarType::Real, vr, value, |v| match v {
            Value::Real(x) => x,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    /// `fmi3GetInt32`.
    pub fn get_int32(&mut self, vr: Option<&[u32]>, value: Option<&mut [i32]>) -> Status {
        self.get(Call::GetInt32, VarType::Integer, vr, value, |v| match v {
            Value::Integer(i) => i,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    /// `fmi3GetBoolean`.
    pub fn get_boolean(&mut self, vr: Option<&[u32]>, value: Option<&mut [bool]>) -> Status {
        self.get(Call::GetBoolean, VarType::Boolean, vr, value, |v| match v {
            Value::Boolean(b) => b,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    /// `fmi3SetFloat64`.
    pub fn set_float64(&mut self, vr: Option<&[u32]>, value: Option<&[f64]>) -> Status {
        self.set(
            Call::SetFloat64,
            VarType::Real,
            vr,
            value,
            variables::check_real,
        )
    }

    /// `fmi3SetInt32`.
    pub fn set_int32(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetInt32,
            VarType::Integer,
            vr,
            value,
            variables::check_integer,
        )
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&mut self, vr: Option<&[u32]>, value: Option<&[bool]>) -> Status {
        self.set(
            Call::SetBoolean,
            VarType::Boolean,
            vr,
            value,
            variables::check_bool,
        )
    }

    /// Get or set of a type this FMU has no variables of (`fmi3GetFloat32`, `fmi3SetUInt8`,
    /// `fmi3GetString`, `fmi3GetClock`, ...; `type_name` as the standard spells it).
    /// `nvr = 0` succeeds; any value reference is refused.
    pub fn absent_type(
        &mut self,
        call: Call,
        type_name: &str,
        vr: Option<&[u32]>,
        arrays_present: bool,
    ) -> Status {
        self.absent_type_access(call, type_name, vr, arrays_present)
    }

    /// The clock functions without value arrays of their own type (`fmi3GetIntervalDecimal`,
    /// ...): this FMU has no clocks.
    pub fn no_clocks(&mut self, call: Call, vr: Option<&[u32]>, arrays_present: bool) -> Status {
        self.absent_type_access(call, "Clock", vr, arrays_present)
    }

    // ------------------------------------------------------------ dependencies

    /// The dependencies of `vr` in the current state, from the table (the same lists as the
    /// modelDescription's `ModelStructure`): in Instantiated and Initialization Mode those of
    /// an initial unknown, after it those of an output or state derivative; `Deps::All` is
    /// every known of that kind. Event indicators depend on every continuous state and input.
    fn dependencies_of(&self, vr: u32) -> Result<Vec<u32>, String> {
        let vars = M::VARIABLES;
        let extras = Fmi3::extras::<M>();
        let states = || -> Vec<u32> {
            vars.iter()
                .filter(|v| vars.iter().any(|d| d.derivative_of == Some(v.name)))
                .map(|v| v.vr)
                .collect()
        };
        let inputs = || -> Vec<u32> {
            vars.iter()
                .filter(|v| v.causality == Causality::Input)
                .map(|v| v.vr)
                .collect()
        };
        let resolve = |deps: Deps, all: Vec<u32>| -> Vec<u32> {
            let mut out = match deps {
                Deps::All => all,
                Deps::Of(names) => names
                    .iter()
                    .filter_map(|n| vars.iter().find(|v| v.name == *n).map(|v| v.vr))
                    .collect(),
            };
            out.sort_unstable();
            out.dedup();
            out
        };
        match extras.of(vr) {
            Some(Extra::Time) => {
                return Err(
                    "time (vr {vr}) is the independent variable: it has no dependencies"
                        .replace("{vr}", &vr.to_string()),
                )
            }
            Some(Extra::EventIndicator(_)) => {
                let mut all = states();
                all.extend(
                    inputs()
                        .into_iter()
                        .filter(|r| vars[*r as usize].variability == Variability::Continuous),
                );
                return Ok(resolve(Deps::All, all));
            }
            None => {}
        }
        let def: &VarDef = vars
            .get(vr as usize)
            .ok_or_else(|| format!("value reference {vr} does not exist"))?;
        let initializing = matches!(
            self.now.state,
            State::Instantiated | State::InitializationMode
        );
        if initializing && model_description::is_initial_unknown(def, vars) {
            let knowns: Vec<u32> = vars
                .iter()
                .filter(|v| {
                    v.causality == Causality::Input
                        || (v.causality == Causality::Parameter
                            && matches!(v.initial, None | Some(Initial::Exact)))
                })
                .map(|v| v.vr)
                .collect();
            return Ok(resolve(def.initial_deps, knowns));
        }
        if def.causality == Causality::Output || def.derivative_of.is_some() {
            let mut knowns = inputs();
            if self.interface == Interface::ModelExchange {
                knowns.extend(states());
            }
            return Ok(resolve(def.output_deps, knowns));
        }
        Err(format!(
            "{} (vr {vr}) is not an unknown of the ModelStructure (an output, a state derivative, an event indicator or, before initialization, an initial unknown): it has no dependencies",
            def.name
        ))
    }

    /// `fmi3GetNumberOfVariableDependencies`.
    pub fn get_number_of_variable_dependencies(
        &mut self,
        vr: u32,
        n: Option<&mut usize>,
    ) -> Status {
        self.run(
            Call::GetNumberOfVariableDependencies,
            || format!("valueReference = {vr}"),
            |inst| {
                let n = n.ok_or("nDependencies is NULL")?;
                *n = inst.dependencies_of(vr)?.len();
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi3GetVariableDependencies`: `out` must have exactly as many elements as
    /// `fmi3GetNumberOfVariableDependencies` says.
    /// `n` is the caller's `nDependencies` and `present` whether its four arrays are non-NULL:
    /// both are checked against the variable's own dependencies before anything is allocated
    /// or written (a count other than the FMU's own is refused with a message), then `write`
    /// receives exactly as many dependencies as the caller's arrays hold.
    pub fn get_variable_dependencies(
        &mut self,
        vr: u32,
        n: usize,
        present: bool,
        write: impl FnOnce(&[Dependency]),
    ) -> Status {
        self.run(
            Call::GetVariableDependencies,
            || format!("dependent = {vr}, nDependencies = {n}"),
            |inst| {
                let deps = inst.dependencies_of(vr)?;
                if n != deps.len() {
                    return Err(format!(
                        "nDependencies = {n} but vr {vr} has {} dependencies (ask fmi3GetNumberOfVariableDependencies)",
                        deps.len()
                    ));
                }
                if n > 0 && !present {
                    return Err("independents[] (or another output array) is NULL with nDependencies > 0".into());
                }
                let out: Vec<Dependency> = deps
                    .into_iter()
                    .map(|d| Dependency {
                        independent: d,
                        kind: FMI3_DEPENDENT,
                    })
                    .collect();
                write(&out);
                Ok(Done::Ok)
            },
        )
    }

    // ------------------------------------------------------------ FMU states

    /// `fmi3GetFMUState`.
    pub fn get_fmu_state(&mut self, state: Option<&mut crate::FmuStateHandle>) -> Status {
        self.save_state(Call::GetFmuState, state)
    }

    /// `fmi3SetFMUState`.
    pub fn set_fmu_state(&mut self, state: crate::FmuStateHandle) -> Status {
        self.restore_state(Call::SetFmuState, state)
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&mut self, state: Option<&mut crate::FmuStateHandle>) -> Status {
        self.free_state(Call::FreeFmuState, state)
    }

    /// `fmi3SerializedFMUStateSize`.
    pub fn serialized_fmu_state_size(
        &mut self,
        state: crate::FmuStateHandle,
        size: Option<&mut usize>,
    ) -> Status {
        self.state_size(Call::SerializedFmuStateSize, state, size)
    }

    /// `fmi3SerializeFMUState`.
    pub fn serialize_fmu_state(
        &mut self,
        state: crate::FmuStateHandle,
        out: Option<&mut [u8]>,
    ) -> Status {
        self.serialize_state(Call::SerializeFmuState, state, out)
    }

    /// `fmi3DeserializeFMUState`.
    pub fn deserialize_fmu_state(
        &mut self,
        bytes: Option<&[u8]>,
        state: Option<&mut crate::FmuStateHandle>,
    ) -> Status {
        self.deserialize_state(Call::DeserializeFmuState, bytes, state)
    }

    // ------------------------------------------------------------ derivatives

    /// `fmi3GetDirectionalDerivative`: refused while not provided.
    pub fn get_directional_derivative(&mut self) -> Status {
        self.directional_derivative(
            Call::GetDirectionalDerivative,
            "providesDirectionalDerivatives",
        )
    }

    /// `fmi3GetAdjointDerivative`: refused (`providesAdjointDerivatives` is false).
    pub fn get_adjoint_derivative(&mut self) -> Status {
        self.run(Call::GetAdjointDerivative, String::new, |_| {
            Err("not supported (capability providesAdjointDerivatives is false)".into())
        })
    }

    /// `fmi3GetOutputDerivatives`.
    pub fn get_output_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&mut [f64]>,
    ) -> Status {
        self.output_derivatives(Call::GetOutputDerivatives, vr, order, value)
    }

    // ------------------------------------------------------------ Co-Simulation

    /// `fmi3DoStep`. Without early return the step behaves as FMI 2.0's `fmi2DoStep`; with
    /// `earlyReturnAllowed` it ends at the first discrete event of the model in the step
    /// (`earlyReturn`, `lastSuccessfulTime` = the event time, and `eventHandlingNeeded` when
    /// the master uses Event Mode).
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
        no_set_fmu_state_prior_to_current_point: bool,
        result: Option<&mut StepResult>,
    ) -> Status {
        let (t, h) = (current_communication_point, communication_step_size);
        self.run(
            Call::DoStep,
            || format!("currentCommunicationPoint = {t}, communicationStepSize = {h}, noSetFMUStatePriorToCurrentPoint = {no_set_fmu_state_prior_to_current_point}"),
            |inst| {
                let result = result.ok_or("eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL")?;
                let early = inst.options.early_return_allowed;
                let end = inst.step(Call::DoStep, t, h, early)?;
                *result = StepResult {
                    event_handling_needed: matches!(end, StepEnd::Event(_)) && inst.options.event_mode_used,
                    terminate_simulation: false,
                    early_return: matches!(end, StepEnd::Event(_)),
                    last_successful_time: inst.now.time,
                };
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi3UpdateDiscreteStates`: Model Exchange: the event iteration; Co-Simulation in Event
    /// Mode: the model handled its events inside the step, nothing is left to update.
    pub fn update_discrete_states(&mut self, info: Option<&mut EventInfo>) -> Status {
        if self.interface == Interface::CoSimulation {
            return self.run(Call::UpdateDiscreteStates, String::new, |_| {
                let info = info.ok_or("an output argument is NULL")?;
                *info = EventInfo::default();
                Ok(Done::Ok)
            });
        }
        self.event_iteration(Call::UpdateDiscreteStates, info, "an output argument")
    }

    /// `fmi3EvaluateDiscreteStates`: refused (`providesEvaluateDiscreteStates` is false).
    pub fn evaluate_discrete_states(&mut self) -> Status {
        self.run(Call::EvaluateDiscreteStates, String::new, |_| {
            Err("not supported (capability providesEvaluateDiscreteStates is false)".into())
        })
    }

    /// `fmi3ActivateModelPartition`: Scheduled Execution only; refused by the table.
    pub fn activate_model_partition(&mut self, clock: u32, time: f64) -> Status {
        self.run(
            Call::ActivateModelPartition,
            || format!("clockReference = {clock}, activationTime = {time}"),
            |_| Err("Scheduled Execution is not implemented".into()),
        )
    }

    // ------------------------------------------------------------ Model Exchange

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.switch_to_continuous_time_mode(Call::EnterContinuousTimeMode)
    }

    /// `fmi3CompletedIntegratorStep`.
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

    /// `fmi3SetTime`.
    pub fn set_time(&mut self, time: f64) -> Status {
        self.time_to(Call::SetTime, time)
    }

    /// `fmi3SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: Option<&[f64]>) -> Status {
        self.states_to(Call::SetContinuousStates, x)
    }

    /// `fmi3GetContinuousStateDerivatives`.
    pub fn get_continuous_state_derivatives(&mut self, dx: Option<&mut [f64]>) -> Status {
        self.derivatives(Call::GetContinuousStateDerivatives, dx)
    }

    /// `fmi3GetEventIndicators`.
    pub fn get_event_indicators(&mut self, z: Option<&mut [f64]>) -> Status {
        self.event_indicators(Call::GetEventIndicators, z)
    }

    /// `fmi3GetContinuousStates`.
    pub fn get_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status {
        self.states(Call::GetContinuousStates, x)
    }

    /// `fmi3GetNominalsOfContinuousStates`.
    pub fn get_nominals_of_continuous_states(&mut self, nominal: Option<&mut [f64]>) -> Status {
        self.nominals(Call::GetNominalsOfContinuousStates, nominal)
    }

    /// `fmi3GetNumberOfEventIndicators`.
    pub fn get_number_of_event_indicators(&mut self, n: Option<&mut usize>) -> Status {
        self.run(Call::GetNumberOfEventIndicators, String::new, |_| {
            *n.ok_or("nEventIndicators is NULL")? = Self::number_of_event_indicators();
            Ok(Done::Ok)
        })
    }

    /// `fmi3GetNumberOfContinuousStates`.
    pub fn get_number_of_continuous_states(&mut self, n: Option<&mut usize>) -> Status {
        self.run(Call::GetNumberOfContinuousStates, String::new, |_| {
            *n.ok_or("nContinuousStates is NULL")? = Self::number_of_states();
            Ok(Done::Ok)
        })
    }
}
