//! Co-Simulation stepping, the part both standards share: the checks of a step (strict: a
//! step starts where the last one ended) and the step itself, to the end of the step or, with
//! early return, to the first model event in it.

use super::*;

/// Where a step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum StepEnd {
    /// At the end of the step.
    Completed,
    /// Early, at this time, at a model event (only when the step was asked to stop there).
    Event(f64),
}

impl<M: Model, S: Standard> Instance<M, S> {
    /// The body of a step from `t` (the instance's time, up to round-off) over `h` > 0; with
    /// `early_return`, the step ends at the first discrete event of the model in it. A model
    /// failure leaves values, model and time as they were and puts the instance into the
    /// error state (restoring an FMU state or a reset recover).
    pub(crate) fn step(
        &mut self,
        call: S::Call,
        t: f64,
        h: f64,
        early_return: bool,
    ) -> Result<StepEnd, String> {
        let now = self.now.time;
        if !t.is_finite() {
            return Err(format!(
                "currentCommunicationPoint = {t} is not a finite number"
            ));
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
        if let Some(stop) = self.now.stop_time {
            if t_end > stop + tolerance_at(stop) {
                return Err(format!(
                    "the step would end at {t_end}, after stopTime = {stop} of the experiment"
                ));
            }
        }
        let mut values = self.now.values.clone();
        let logger = &self.logger;
        let model = self
            .now
            .model
            .as_mut()
            .expect("a model exists in the states where a step is allowed");
        let mut event = |what: std::fmt::Arguments<'_>| {
            logger.log(Status::Ok, LogCategory::Events, || {
                format!("{call}: event in the step from t = {now} to {t_end}: {what}")
            })
        };
        // (A model refuses a step whose values it cannot compute finitely, leaving itself
        // unchanged: `Model::do_step`. The layer does not scan the values after every step:
        // that is a quarter of the time of a step inside the model's pending piece.)
        let result = if early_return {
            model.do_step_to_event(&mut values, t_end, &mut event)
        } else {
            model.do_step(&mut values, t_end, &mut event).map(|()| None)
        };
        match result {
            Ok(None) => {
                self.now.values = values;
                self.now.time = t_end;
                Ok(StepEnd::Completed)
            }
            Ok(Some(t_event)) => {
                self.now.values = values;
                self.now.time = t_event;
                Ok(StepEnd::Event(t_event))
            }
            Err(e) => {
                self.now.state = S::State::ERROR;
                Err(format!(
                    "the model failed in the step from t = {now} to {t_end}: {e}; values and time are those at t = {now}, the instance is in state {} ({} or {} recover)",
                    S::State::ERROR,
                    S::SET_FMU_STATE,
                    S::RESET
                ))
            }
        }
    }
}
