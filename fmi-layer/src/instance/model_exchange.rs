//! Model Exchange, for both standards: continuous states, derivatives, event indicators,
//! nominals, time, the event iteration (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`)
//! and the mode switches between event mode and continuous-time mode.

use super::*;

impl<M: Model, S: Standard> Instance<M, S> {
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
            .map_or(0, |info| info.number_of_event_indicators as usize)
    }

    /// The name of continuous state `i` (the variable its derivative names).
    pub(super) fn state_name(i: usize) -> &'static str {
        M::VARIABLES
            .iter()
            .filter_map(|v| v.derivative_of)
            .nth(i)
            .unwrap_or("?")
    }

    /// The name of the derivative of continuous state `i`.
    pub(super) fn derivative_name(i: usize) -> &'static str {
        M::VARIABLES
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .nth(i)
            .map_or("?", |v| v.name)
    }

    /// An array argument of a Model-Exchange function: present (not NULL) and of the size the
    /// FMU has (`what` names the count, e.g. "nx").
    pub(super) fn sized<T>(
        array: Option<T>,
        len: impl Fn(&T) -> usize,
        name: &str,
        count: &str,
        expected: usize,
        of_what: &str,
    ) -> Result<T, String> {
        let array = array.ok_or_else(|| absent(name, count))?;
        let n = len(&array);
        if n != expected {
            return Err(format!(
                "{count} = {n}, but this FMU has {expected} {of_what}"
            ));
        }
        Ok(array)
    }

    /// `f` on the model the Model-Exchange queries read: the instance's model (with the
    /// inputs set so far, see `refresh`), or before `fmi2ExitInitializationMode` the
    /// model that the current parameter and input values build.
    pub(super) fn with_me_model<R>(&mut self, f: impl FnOnce(&M) -> R) -> Result<R, String> {
        self.refresh(Need::ModelInputs)?;
        if let Some(model) = self.now.model.as_ref() {
            return Ok(f(model));
        }
        Ok(f(&self.probe()?.model))
    }

    /// The model of a running Model-Exchange instance (eventMode, continuousTimeMode).
    pub(super) fn running_model(&mut self) -> &mut M {
        self.now
            .model
            .as_mut()
            .expect("a model exists in eventMode and continuousTimeMode")
    }

    /// `EnterEventMode`: to event mode; the current time becomes the event instant (the time
    /// cannot be set back before it).
    pub(crate) fn switch_to_event_mode(&mut self, call: S::Call) -> Status {
        self.run(call, String::new, |inst| {
            inst.now.state = S::State::EVENT_MODE;
            inst.now.event_time = inst.now.time;
            Ok(Done::Ok)
        })
    }

    /// The event iteration of the model at the current time (mode switches, jumps of the
    /// continuous states). The model settles every switch in one call, so no further
    /// iteration is needed; it never asks to terminate, its nominals never change and it has
    /// no time events. `valuesOfContinuousStatesChanged` is the model's answer to "must the
    /// master restart its integrator" (`Model::me_event_update`): true when the states jumped
    /// and also when a mode switch changed the right-hand side, so that a master that
    /// restarts only when the standard's flags say so (the Reference FMUs' fmusim) does not
    /// step over the discontinuity with its old history. A model failure leaves values and model as they were and puts the
    /// instance into the error state. `info` is `None` when the master passed NULL for what
    /// the standard requires (`what` names it).
    pub(crate) fn event_iteration(
        &mut self,
        call: S::Call,
        info: Option<&mut EventInfo>,
        what: &str,
    ) -> Status {
        self.run(call, String::new, |inst| {
            let info = info.ok_or_else(|| format!("{what} is NULL"))?;
            inst.refresh(Need::ModelInputs)?;
            let t = inst.now.time;
            let logger = &inst.logger;
            let mut event = |what: std::fmt::Arguments<'_>| {
                logger.log(Status::Ok, LogCategory::Events, || {
                    format!("{call}: event at t = {t}: {what}")
                })
            };
            let model = inst
                .now
                .model
                .as_mut()
                .expect("a model exists in eventMode");
            match model.me_event_update(&inst.now.values, &mut event) {
                Ok(changed) => {
                    inst.now.pending.raise(Pending::Outputs);
                    *info = EventInfo {
                        values_of_continuous_states_changed: changed,
                        ..EventInfo::default()
                    };
                    Ok(Done::Ok)
                }
                Err(e) => {
                    inst.now.state = S::State::ERROR;
                    Err(format!(
                        "the model failed in the event iteration at t = {t}: {e}; values and states are those before the call, the instance is in state {} ({} or {} recover)",
                        S::State::ERROR,
                        S::SET_FMU_STATE,
                        S::RESET
                    ))
                }
            }
        })
    }

    /// `EnterContinuousTimeMode`.
    pub(crate) fn switch_to_continuous_time_mode(&mut self, call: S::Call) -> Status {
        self.run(call, String::new, |inst| {
            inst.now.state = S::State::CONTINUOUS_TIME_MODE;
            Ok(Done::Ok)
        })
    }

    /// `CompletedIntegratorStep`: the master accepted an integrator step at the current
    /// time (the model updates its running extremes). The model never asks for an event or
    /// to terminate here: `enterEventMode` and `terminateSimulation` are false.
    pub(crate) fn integrator_step_completed(
        &mut self,
        call: S::Call,
        no_set_fmu_state_prior_to_current_point: bool,
        enter_event_mode: Option<&mut bool>,
        terminate_simulation: Option<&mut bool>,
    ) -> Status {
        self.run(
            call,
            || {
                format!(
                    "noSetFMUStatePriorToCurrentPoint = {no_set_fmu_state_prior_to_current_point}"
                )
            },
            |inst| {
                let enter = enter_event_mode.ok_or("enterEventMode is NULL")?;
                let terminate = terminate_simulation.ok_or("terminateSimulation is NULL")?;
                inst.refresh(Need::ModelInputs)?;
                inst.running_model().me_completed_step();
                inst.now.pending.raise(Pending::Outputs);
                *enter = false;
                *terminate = false;
                Ok(Done::Ok)
            },
        )
    }

    /// `SetTime`: a finite time, not before the last event instant (an event cannot be
    /// undone; `fmi2SetFMUstate` can go back). Times after `stopTime` are accepted: a
    /// variable-step integrator evaluates the model beyond the end of its interval.
    pub(crate) fn time_to(&mut self, call: S::Call, time: f64) -> Status {
        self.run(
            call,
            || format!("time = {time}"),
            |inst| {
                if !time.is_finite() {
                    return Err(format!("time = {time} is not a finite number"));
                }
                let event = inst.now.event_time;
                if time < event - tolerance_at(event) {
                    return Err(format!(
                        "time = {time} is before the last event instant t = {event} (difference {:e}): the FMU cannot go back over an event (restore an FMU state taken before it instead)",
                        time - event
                    ));
                }
                let mut next = inst.running_model().clone();
                next.me_set_time(time)
                    .map_err(|e| format!("time = {time} is refused by the model: {e}"))?;
                inst.now.model = Some(next);
                inst.now.time = time;
                if inst.now.state.phase() == Phase::Event {
                    inst.now.event_time = time;
                }
                inst.now.pending.raise(Pending::Outputs);
                Ok(Done::Ok)
            },
        )
    }

    /// `SetContinuousStates`: `nx` finite states in the order of the `derivative`
    /// attributes (the state derivatives of the ModelStructure).
    pub(crate) fn states_to(&mut self, call: S::Call, x: Option<&[f64]>) -> Status {
        self.run(
            call,
            || format!("x = {}", x.map_or("NULL".into(), list)),
            |inst| {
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
                let mut next = inst.running_model().clone();
                next.me_set_states(x)
                    .map_err(|e| format!("the states are refused by the model: {e}"))?;
                inst.now.model = Some(next);
                inst.now.pending.raise(Pending::Outputs);
                Ok(Done::Ok)
            },
        )
    }

    /// `GetDerivatives` (FMI 3.0 `GetContinuousStateDerivatives`): the state derivatives at the current time, states and inputs.
    /// A non-finite derivative (states far outside the model's range) is `fmi2Discard`
    /// (the integrator should reduce its step), and nothing is written.
    pub(crate) fn derivatives(&mut self, call: S::Call, dx: Option<&mut [f64]>) -> Status {
        self.get_finite_vector(
            call,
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

    /// `GetEventIndicators`: `ni` indicators at the current time, states and inputs (an
    /// event is a change of sign). Non-finite values are `fmi2Discard`, as for derivatives.
    pub(crate) fn event_indicators(&mut self, call: S::Call, z: Option<&mut [f64]>) -> Status {
        self.get_finite_vector(
            call,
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

    /// The shared part of `GetDerivatives` and `GetEventIndicators`: the caller's
    /// array must have the FMU's size; the model fills a scratch copy (on the stack for up to
    /// 64 elements: no allocation per call), which is handed over only if every value is
    /// finite, else `fmi2Discard` naming the first bad element.
    pub(super) fn get_finite_vector(
        &mut self,
        call: S::Call,
        out: Option<&mut [f64]>,
        (array, count, expected, of_what): (&str, &str, usize, &str),
        name_of: fn(usize) -> String,
        fill: impl FnOnce(&M, &mut [f64]),
    ) -> Status {
        let n = out.as_ref().map_or(0, |a| a.len());
        self.run(
            call,
            || format!("{count} = {n}"),
            |inst| {
                let out = Self::sized(out, |o| o.len(), array, count, expected, of_what)?;
                let mut stack = [0.0; 64];
                let mut heap = Vec::new();
                let scratch: &mut [f64] = if out.len() <= stack.len() {
                    &mut stack[..out.len()]
                } else {
                    heap.resize(out.len(), 0.0);
                    &mut heap
                };
                inst.with_me_model(|m| fill(m, scratch))?;
                if let Some(i) = scratch.iter().position(|v| !v.is_finite()) {
                    let (t, v) = (inst.now.time, scratch[i]);
                    let name = array.trim_end_matches("[]");
                    return Ok(Done::Discarded(format!(
                        "{name}[{i}]{} = {v} at t = {t} is not a finite number (the states are outside what the model can evaluate); reduce the step",
                        name_of(i)
                    )));
                }
                out.copy_from_slice(scratch);
                Ok(Done::Ok)
            },
        )
    }

    /// `GetContinuousStates`.
    pub(crate) fn states(&mut self, call: S::Call, x: Option<&mut [f64]>) -> Status {
        let n = x.as_ref().map_or(0, |a| a.len());
        self.run(
            call,
            || format!("nx = {n}"),
            |inst| {
                let x = Self::sized(
                    x,
                    |x| x.len(),
                    "x[]",
                    "nx",
                    Self::number_of_states(),
                    "continuous states",
                )?;
                inst.with_me_model(|m| m.me_states(x))?;
                Ok(Done::Ok)
            },
        )
    }

    /// `GetNominalsOfContinuousStates` (each finite and > 0, as the standard requires).
    pub(crate) fn nominals(&mut self, call: S::Call, nominal: Option<&mut [f64]>) -> Status {
        let n = nominal.as_ref().map_or(0, |a| a.len());
        self.run(
            call,
            || format!("nx = {n}"),
            |inst| {
                let nominal = Self::sized(
                    nominal,
                    |x| x.len(),
                    "x_nominal[]",
                    "nx",
                    Self::number_of_states(),
                    "continuous states",
                )?;
                let mut out = vec![1.0; nominal.len()];
                inst.with_me_model(|m| m.me_nominals(&mut out))?;
                if let Some(i) = out.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(format!(
                        "the model gives the nominal {} for state {} (a nominal must be finite and > 0)",
                        out[i],
                        Self::state_name(i)
                    ));
                }
                nominal.copy_from_slice(&out);
                Ok(Done::Ok)
            },
        )
    }
}
