//! The life cycle of an instance: `fmi2SetDebugLogging`, `fmi2FreeInstance`,
//! `fmi2SetupExperiment`, entering and leaving initialization mode (where the model is
//! built), `fmi2Terminate` and `fmi2Reset`.

use super::*;

impl<M: Model> Instance<M> {
    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: Option<&[Option<&str>]>,
    ) -> Status {
        self.run(
            Call::SetDebugLogging,
            || format!("loggingOn = {logging_on}, categories = {categories:?}"),
            |inst| {
                let cats = categories.ok_or("categories[] is NULL with nCategories > 0")?;
                inst.logger.set(logging_on, cats)?;
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2FreeInstance`: only the log line; the shell drops the instance.
    pub fn free_instance(&mut self) -> Status {
        self.run(Call::FreeInstance, String::new, |_| Ok(Done::Ok))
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
                inst.now.start_time = start_time;
                inst.now.time = start_time;
                inst.now.tolerance = tolerance_defined.then_some(tolerance);
                inst.now.stop_time = stop_time_defined.then_some(stop_time);
                inst.probe = None;
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        self.run(Call::EnterInitializationMode, String::new, |inst| {
            inst.now.state = State::InitializationMode;
            inst.now.time = inst.now.start_time;
            inst.probe = None;
            Ok(Done::Ok)
        })
    }

    /// `fmi2ExitInitializationMode`: builds the model (`M::initialize`) and hands it the input
    /// derivatives set so far; Co-Simulation goes to stepComplete, Model Exchange to eventMode.
    /// Invalid parameters are refused and the instance stays in initialization mode (they can
    /// be corrected).
    pub fn exit_initialization_mode(&mut self) -> Status {
        self.run(Call::ExitInitializationMode, String::new, |inst| {
            let mut values = inst.now.values.clone();
            let mut model = M::initialize(&mut values, inst.now.start_time, inst.now.tolerance)
                .map_err(|e| format!("the model cannot be initialized: {e}"))?;
            Self::hand_input_derivatives(&mut model, &inst.now.input_derivatives)
                .map_err(|e| format!("the model cannot be initialized: {e}"))?;
            inst.now.input_derivatives.clear();
            inst.now.values = values;
            inst.now.model = Some(model);
            inst.now.time = inst.now.start_time;
            inst.now.event_time = inst.now.start_time;
            inst.now.pending = Pending::Current;
            // Model Exchange goes on with the event iteration at the start time
            inst.now.state = match inst.interface {
                Interface::CoSimulation => State::StepComplete,
                Interface::ModelExchange => State::EventMode,
            };
            inst.probe = None;
            Ok(Done::Ok)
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
            inst.now = Snapshot::instantiated(inst.interface);
            inst.probe = None;
            Ok(Done::Ok)
        })
    }
}
