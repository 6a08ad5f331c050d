//! The life cycle of an instance, the part both standards share: debug logging, freeing,
//! the experiment (FMI 2.0 `fmi2SetupExperiment`, FMI 3.0 the arguments of
//! `fmi3EnterInitializationMode`), entering and leaving initialization mode (where the model
//! is built), terminating and resetting.

use super::*;

impl<M: Model, S: Standard> Instance<M, S> {
    /// `SetDebugLogging`.
    pub(crate) fn debug_logging(
        &mut self,
        call: S::Call,
        logging_on: bool,
        categories: Option<&[Option<&str>]>,
    ) -> Status {
        self.run(
            call,
            || format!("loggingOn = {logging_on}, categories = {categories:?}"),
            |inst| {
                let cats = categories.ok_or_else(|| absent("categories[]", "nCategories"))?;
                inst.logger.set(logging_on, cats)?;
                Ok(Done::Ok)
            },
        )
    }

    /// `FreeInstance`: only the log line; the shell drops the instance.
    pub(crate) fn free(&mut self, call: S::Call) -> Status {
        self.run(call, String::new, |_| Ok(Done::Ok))
    }

    /// Check and apply the experiment: the tolerance (if defined), the start time and the stop
    /// time (if defined). Nothing changes if any is refused.
    pub(crate) fn experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} is not a finite number"));
        }
        if let Some(tol) = tolerance.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(format!(
                "tolerance = {tol} (toleranceDefined = true): a tolerance must be a finite number > 0"
            ));
        }
        if let Some(stop) = stop_time.filter(|s| !(s.is_finite() && *s >= start_time)) {
            return Err(format!(
                "stopTime = {stop} (stopTimeDefined = true): it must be a finite number >= startTime = {start_time}"
            ));
        }
        self.now.start_time = start_time;
        self.now.time = start_time;
        self.now.tolerance = tolerance;
        self.now.stop_time = stop_time;
        self.probe = None;
        Ok(())
    }

    /// Enter initialization mode at the start time.
    pub(crate) fn enter_initialization(&mut self) {
        self.now.state = S::State::INITIALIZATION_MODE;
        self.now.time = self.now.start_time;
        self.probe = None;
    }

    /// Leave initialization mode into `next`: builds the model (`M::initialize`) and hands it
    /// the input derivatives set so far. Invalid parameters are refused and the instance stays
    /// in initialization mode (they can be corrected).
    pub(crate) fn exit_initialization(&mut self, next: S::State) -> Outcome {
        let mut values = self.now.values.clone();
        let mut model = M::initialize(&mut values, self.now.start_time, self.now.tolerance)
            .map_err(|e| format!("the model cannot be initialized: {e}"))?;
        Self::hand_input_derivatives(&mut model, &self.now.input_derivatives)
            .map_err(|e| format!("the model cannot be initialized: {e}"))?;
        self.now.input_derivatives.clear();
        self.now.values = values;
        self.now.model = Some(model);
        self.now.time = self.now.start_time;
        self.now.event_time = self.now.start_time;
        self.now.pending = Pending::Current;
        self.now.state = next;
        self.probe = None;
        Ok(Done::Ok)
    }

    /// Back to the state after instantiation with the start values (the debug-logging
    /// settings and the saved FMU states stay).
    pub(crate) fn reset_to_start(&mut self) {
        self.now = Snapshot::<M, S>::instantiated(self.interface);
        self.probe = None;
    }
}
