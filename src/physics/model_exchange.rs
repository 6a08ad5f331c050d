//! The Model Exchange view of the run: the same equations, modes and event handling, with the
//! master's integrator in charge. The master sets time and states, reads derivatives and event
//! indicators, and calls `me_event_update` when an indicator changes sign. The built-in
//! integrator is not used.

use super::arrest::{Arrest, Input, SimError};
use super::events::{
    active_events, rope_peak_possible, ALL_EVENTS, EVENT_INDICATORS, INACTIVE_INDICATOR,
};
use super::modes::Phase;
use super::state::*;
use crate::solver::{System, MAX_EVENTS};

impl Arrest {
    /// The continuous states at the current time (their count is [`NS`]).
    pub fn me_states(&self) -> [f64; NS] {
        self.state_now()
    }

    /// Nominal magnitudes of the continuous states.
    pub fn me_nominals(&self) -> [f64; NS] {
        let mut n = [1.0; NS];
        n[PLATE_TEMPERATURE] = self.params.ambient_temperature.max(1.0);
        for (a, &atol) in n[ABSORBER_WORK..=NEGLECTED_WORK]
            .iter_mut()
            .zip(&self.integ.atol[ABSORBER_WORK..=NEGLECTED_WORK])
        {
            *a = atol / self.integ.rtol;
        }
        n[STRETCH] = self.integ.atol[STRETCH] / self.integ.rtol;
        n
    }

    /// Set the time and the continuous states given by the master. Refuses non-finite values.
    pub fn me_set(&mut self, t: f64, y: &[f64; NS]) -> Result<(), SimError> {
        if !t.is_finite() {
            return Err(SimError::BadTime { t, now: self.t });
        }
        if let Some(value) = y.iter().copied().find(|x| !x.is_finite()) {
            return Err(SimError::BadInput { value });
        }
        self.pending = false;
        self.t = t;
        self.integ.t = t;
        self.integ.y = *y;
        self.integ.forget();
        self.q_end = None;
        Ok(())
    }

    /// Model Exchange: a new external force takes effect at once; the modes are re-examined at
    /// the next event update (the master sees the indicators change).
    pub fn me_set_input(&mut self, force: f64) -> Result<(), SimError> {
        if !force.is_finite() {
            return Err(SimError::BadInput { value: force });
        }
        self.input = Input {
            value: force,
            slope: 0.0,
            since: self.t,
        };
        Ok(())
    }

    /// Set the time alone (the states stay).
    pub fn me_set_time(&mut self, t: f64) -> Result<(), SimError> {
        let y = self.state_now();
        self.me_set(t, &y)
    }

    /// Time derivatives of the continuous states in the current mode.
    pub fn me_derivatives(&self) -> [f64; NS] {
        let mut dy = [0.0; NS];
        self.frozen().rhs(self.t, &self.state_now(), &mut dy);
        dy
    }

    /// Event indicators in the fixed order of [`EVENT_INDICATORS`]: the event function of each
    /// active switch (> 0 while its mode holds, zero only at its switch), the constant
    /// [`INACTIVE_INDICATOR`] for the switches the current mode cannot make; last the tension
    /// rate where the rope force can peak ([`rope_peak_possible`]), else the constant. No
    /// indicator is identically zero over an interval in any mode.
    pub fn me_event_indicators(&self) -> [f64; EVENT_INDICATORS] {
        let (kinds, n) = active_events(&self.mode, &self.params);
        let mut g = [0.0; MAX_EVENTS];
        self.frozen().events(self.t, &self.state_now(), &mut g);
        let mut z = [INACTIVE_INDICATOR; EVENT_INDICATORS];
        for (zi, kind) in z.iter_mut().zip(ALL_EVENTS) {
            if let Some(i) = kinds[..n].iter().position(|&k| k == kind) {
                // shifted up by a hair (helper "me", issue 5): a master's located root
                // (z <= 0) then has g < 0, so `settle` makes the switch, and z != 0 at a restart
                *zi = g[i] + 1e-10 * (1.0 + g[i].abs());
            }
        }
        z[ALL_EVENTS.len()] = if rope_peak_possible(&self.mode) {
            self.frozen()
                .tension_rate(self.t, &self.state_now())
                .unwrap_or(INACTIVE_INDICATOR)
        } else {
            INACTIVE_INDICATOR
        };
        z
    }

    /// Event iteration at the current time: apply every mode switch whose event function is
    /// negative (impact jump, stops, break-away, ...). Returns whether the master's integrator
    /// must start afresh: the continuous states jumped (their new values are in `me_states`)
    /// or the mode switched, which changes the right-hand side discontinuously (break-away,
    /// re-stick, slack/taut, a clamp bound, ...) although the states stay. A multistep
    /// integrator that kept its history across such a switch would step over the
    /// discontinuity with the old mode's derivatives (issue 21: CVode in the Reference FMUs'
    /// fmusim, which restarts only when told). An event that switches nothing (the rope-force
    /// peak, a sign change of the tension rate) returns false.
    pub fn me_event_update(
        &mut self,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<bool, SimError> {
        // the extremes at the event instant (a rope-force peak is one)
        self.me_completed_step();
        let before = self.state_now();
        let mut y = before;
        let mut next = self.clone();
        next.settle(self.t, &mut y, event)?;
        next.integ.y = y;
        next.integ.forget();
        let switched = next.mode != self.mode;
        *self = next;
        let jumped = y
            .iter()
            .zip(&before)
            .any(|(a, b)| a.to_bits() != b.to_bits());
        Ok(jumped || switched)
    }

    /// After an accepted step of the master's integrator: update the running extremes (sampled
    /// at the master's steps, so the peaks are those of the accepted points).
    pub fn me_completed_step(&mut self) {
        let y = self.state_now();
        let sys = self.frozen();
        let tension = sys.rope(&y).tension;
        let braking = self.mode.phase == Phase::Braking;
        let decel = -sys.accelerations(self.t, &y).0;
        self.rec.peak_rope_force = self.rec.peak_rope_force.max(tension);
        if braking {
            self.rec.peak_deceleration = self.rec.peak_deceleration.max(decel);
            self.rec.max_position = self.rec.max_position.max(y[POSITION]);
        }
    }
}
