//! Co-Simulation stepping: `fmi2DoStep` (strict: a step starts where the last one ended),
//! `fmi2CancelStep` and the `fmi2Get*Status` queries.

use super::*;

impl<M: Model> Instance<M> {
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
                let now = inst.now.time;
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
                if let Some(stop) = inst.now.stop_time {
                    if t_end > stop + tolerance_at(stop) {
                        return Err(format!(
                            "the step would end at {t_end}, after stopTime = {stop} set in fmi2SetupExperiment"
                        ));
                    }
                }
                let mut values = inst.now.values.clone();
                let logger = &inst.logger;
                let model = inst.now.model.as_mut().expect("a model exists in state stepComplete");
                let mut event = |what: std::fmt::Arguments<'_>| {
                    logger.log(Status::Ok, LogCategory::Events, || {
                        format!("fmi2DoStep: event in the step from t = {now} to {t_end}: {what}")
                    })
                };
                match model.do_step(&mut values, t_end, &mut event) {
                    Ok(()) => {
                        inst.now.values = values;
                        inst.now.time = t_end;
                        Ok(Done::Ok)
                    }
                    Err(e) => {
                        inst.now.state = State::Error;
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
    pub(super) fn status_query(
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
}
