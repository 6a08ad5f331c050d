//! The discrete state of the arrest model (phase, car, rollers, rope, and the flags exhausted
//! and faded) and its transitions: `settle` applies mode switches until every event function of
//! the mode holds, `apply` makes one switch (with its jump of the continuous state and its log
//! message), `classify_rope` picks the rope regime of a state. Mode transitions are written out
//! explicitly, in the manner of the Modelica Standard Library's `PartialFriction`.

use super::arrest::{Arrest, SimError};
use super::events::{active_events, Event};
use super::state::*;
use crate::solver::{System, MAX_EVENTS};

/// Direction of car motion along the incline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    Downhill,
    Uphill,
}

impl Dir {
    pub(super) fn sign(self) -> f64 {
        match self {
            Dir::Downhill => 1.0,
            Dir::Uphill => -1.0,
        }
    }
    pub(super) fn of(force: f64) -> Dir {
        if force >= 0.0 {
            Dir::Downhill
        } else {
            Dir::Uphill
        }
    }
}

/// Car on the track: moving (Coulomb resistance against `Dir`) or held by track stiction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Car {
    Moving(Dir),
    Stuck,
}

/// Absorber roller: held by static friction, or turning forward against kinetic friction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Roller {
    Stuck,
    Slipping,
}

/// Tension regime of the braking rope: T = f_c + clamp(c (v - w), -f_c, f_c) when stretched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rope {
    /// Stretch <= 0: no tension.
    Slack,
    /// Damping inside its bounds: T = f_c + c (v - w).
    Taut,
    /// Damping at its upper bound: T = 2 f_c.
    ClampHigh,
    /// Damping at its lower bound: T = 0 while stretched.
    ClampLow,
    /// Broken for good: no tension, no span mass.
    Broken,
}

/// Phase of the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The car alone, above the door.
    Approach,
    /// Car and door tied to the ropes.
    Braking,
}

/// The complete discrete state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mode {
    pub phase: Phase,
    pub car: Car,
    pub roller: Roller,
    pub rope: Rope,
    /// The pay-out has reached the reserve: roller stuck for good.
    pub exhausted: bool,
    /// Fade has driven the friction coefficient to 0 for good.
    pub faded: bool,
}

/// The most events at (nearly) one instant before the run reports chattering.
pub(super) const MAX_BURST: u32 = 200;

impl Arrest {
    pub(super) fn count_event(&mut self, t: f64) -> Result<(), SimError> {
        // bounded on restore (a run cannot come near u64::MAX); saturating all the same
        self.rec.total_events = self.rec.total_events.saturating_add(1);
        if t - self.rec.last_event_time <= 1e-10 * t.abs().max(1.0) {
            self.rec.burst += 1;
            if self.rec.burst > MAX_BURST {
                return Err(SimError::EventLoop {
                    t,
                    events: self.rec.burst,
                });
            }
        } else {
            self.rec.burst = 0;
        }
        self.rec.last_event_time = t;
        Ok(())
    }

    /// Apply mode switches until every event function of the current mode is >= 0, a car at
    /// rest is in the mode its forces give it and a straight rope in the regime it moves into.
    pub(super) fn settle(
        &mut self,
        t: f64,
        y: &mut [f64; NS],
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), SimError> {
        for _ in 0..64 {
            let (kinds, n) = active_events(&self.mode, &self.params);
            let mut g = [0.0; MAX_EVENTS];
            self.frozen().events(t, y, &mut g);
            match (0..n).find(|&i| g[i] < 0.0) {
                Some(i) => {
                    self.count_event(t)?;
                    self.apply(kinds[i], t, y, event);
                }
                None if self.at_rest_in_another_mode(t, y).is_some() => {
                    self.count_event(t)?;
                    self.reclassify_at_rest(t, y, event);
                }
                None if self.slack_but_parting(t, y) => {
                    self.count_event(t)?;
                    self.apply(Event::RopeTaut, t, y, event);
                }
                None => return Ok(()),
            }
        }
        Err(SimError::EventLoop { t, events: 64 })
    }

    /// The mode of a car at rest (v = 0) in a moving mode, when its forces give it another:
    /// held by stiction, or moving the other way (the decision of a car stop). The event
    /// function of the car stop is 0 there, not negative, so without this the first step would
    /// make the switch, after the outputs at the current time were reported in the wrong mode.
    /// It happens when the forces change on a car at rest: the external force set at the start
    /// (the run is classified without it) or at the instant of a stop. A car just released or
    /// reversed already has the mode this gives, so it is never re-examined into a loop.
    fn at_rest_in_another_mode(&self, t: f64, y: &[f64; NS]) -> Option<Car> {
        match self.mode.car {
            Car::Moving(dir) if y[VELOCITY] == 0.0 => {
                let (force, limit) = self.frozen().car_holding(t, y);
                let car = if force.abs() > limit {
                    Car::Moving(Dir::of(force))
                } else {
                    Car::Stuck
                };
                (car != Car::Moving(dir)).then_some(car)
            }
            _ => None,
        }
    }

    /// Put a car at rest into the mode its forces give it (see `at_rest_in_another_mode`). No
    /// state jumps, and it is no stop of a moving car: `arrestTime` is not set.
    fn reclassify_at_rest(
        &mut self,
        t: f64,
        y: &[f64; NS],
        log: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) {
        if let Some(car) = self.at_rest_in_another_mode(t, y) {
            self.mode.car = car;
            log(format_args!(
                "t = {t:.9} s: car at rest at x = {:.6} m {}",
                y[POSITION],
                match car {
                    Car::Stuck => "is held by track stiction",
                    Car::Moving(Dir::Downhill) => "moves off downhill",
                    Car::Moving(Dir::Uphill) => "moves off uphill",
                }
            ));
        }
    }

    /// Apply one mode switch at time `t` to the state `y` (in place).
    pub(super) fn apply(
        &mut self,
        ev: Event,
        t: f64,
        y: &mut [f64; NS],
        log: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) {
        let p = self.params;
        match ev {
            Event::Impact => {
                let v_before = y[VELOCITY];
                let ke_before = self.frozen().kinetic_energy(y);
                y[VELOCITY] = p.velocity_after_impact(v_before);
                y[STRETCH] = y[POSITION] - y[PAYOUT] + p.rope_offset();
                self.mode.phase = Phase::Braking;
                // a car at rest is re-examined by `settle` through the release condition
                self.mode.car = match y[VELOCITY] {
                    v if v > 0.0 => Car::Moving(Dir::Downhill),
                    v if v < 0.0 => Car::Moving(Dir::Uphill),
                    _ => Car::Stuck,
                };
                self.mode.roller = Roller::Stuck;
                self.mode.exhausted = p.rope_reserve <= 0.0;
                self.mode.rope = self.classify_rope(t, y);
                self.rec.impact_time = t;
                self.rec.impact_position = y[POSITION];
                self.rec.impact_velocity = v_before;
                self.rec.max_position = y[POSITION].max(0.0);
                self.rec.impact_loss = ke_before - self.frozen().kinetic_energy(y);
                log(format_args!(
                    "t = {t:.9} s: impact with the door at {v_before:.6} m/s; car and door move on at {:.6} m/s",
                    y[VELOCITY]
                ));
            }
            Event::CarStop => {
                y[VELOCITY] = 0.0;
                self.mode.car = Car::Stuck;
                let (force, limit) = self.frozen().car_holding(t, y);
                if force.abs() > limit {
                    self.mode.car = Car::Moving(Dir::of(force));
                }
                if self.mode.phase == Phase::Braking && self.rec.arrest_time == 0.0 {
                    self.rec.arrest_time = (t - self.rec.impact_time).max(f64::MIN_POSITIVE);
                    log(format_args!(
                        "t = {t:.9} s: first stop of the car, {:.6} m past the door",
                        y[POSITION]
                    ));
                } else {
                    log(format_args!(
                        "t = {t:.9} s: car stops at x = {:.6} m ({})",
                        y[POSITION],
                        if self.mode.car == Car::Stuck {
                            "held by track stiction"
                        } else {
                            "reverses"
                        }
                    ));
                }
            }
            Event::CarRelease => {
                let (force, _) = self.frozen().car_holding(t, y);
                self.mode.car = Car::Moving(Dir::of(force));
                log(format_args!(
                    "t = {t:.9} s: car breaks loose ({force:.3} N)"
                ));
            }
            Event::RollerStop => {
                y[PAYOUT_SPEED] = 0.0;
                let stuck = Mode {
                    roller: Roller::Stuck,
                    ..self.mode
                };
                let held = self.frozen_with(stuck);
                let hold = held.holding_force(t, y, &held.rope(y));
                if hold <= self.frozen().breakaway_force(y) {
                    self.mode.roller = Roller::Stuck;
                    log(format_args!(
                        "t = {t:.9} s: rollers stop and stick (holding force {hold:.3} N)"
                    ));
                }
            }
            Event::BreakAway => {
                self.mode.roller = Roller::Slipping;
                log(format_args!(
                    "t = {t:.9} s: absorbers break away (rope force {:.3} N)",
                    self.frozen().rope(y).tension
                ));
            }
            Event::RopeBreak => {
                let before = self.frozen();
                let lost = before.kinetic_energy(y) + before.elastic_energy(y);
                let tension = before.rope(y).tension;
                self.mode.rope = Rope::Broken;
                let after = self.frozen().kinetic_energy(y);
                self.rec.event_losses += lost - after;
                log(format_args!(
                    "t = {t:.9} s: braking rope breaks at {tension:.3} N"
                ));
            }
            Event::RopeReserve => {
                let ke_before = self.frozen().kinetic_energy(y);
                y[PAYOUT_SPEED] = 0.0;
                self.mode.exhausted = true;
                self.mode.roller = Roller::Stuck;
                self.rec.event_losses += ke_before - self.frozen().kinetic_energy(y);
                log(format_args!(
                    "t = {t:.9} s: rope reserve exhausted at pay-out {:.6} m; rope end anchored",
                    y[PAYOUT]
                ));
            }
            Event::FadeOut => {
                self.mode.faded = true;
                log(format_args!(
                    "t = {t:.9} s: friction faded out at plate temperature {:.3} K",
                    y[PLATE_TEMPERATURE]
                ));
            }
            Event::RopeTaut
            | Event::RopeSlack
            | Event::ClampHighEnter
            | Event::ClampLowEnter
            | Event::ClampExit => {
                let old = self.mode.rope;
                self.mode.rope = self.classify_rope(t, y);
                if matches!(ev, Event::RopeTaut | Event::RopeSlack) && old != self.mode.rope {
                    log(format_args!(
                        "t = {t:.9} s: rope {:?} -> {:?}",
                        old, self.mode.rope
                    ));
                }
            }
        }
    }

    /// The rope regime that holds at state `y` (ties broken towards the regime the state moves
    /// into: a straight rope is stretched when car and rope end part, or, with equal speeds,
    /// when their accelerations will part them, as for a car at rest at the door at t = 0).
    fn classify_rope(&self, t: f64, y: &[f64; NS]) -> Rope {
        if self.mode.rope == Rope::Broken {
            return Rope::Broken;
        }
        let r = self
            .frozen_with(Mode {
                rope: Rope::Taut,
                ..self.mode
            })
            .rope(y);
        let parting = || {
            let relative = y[VELOCITY] - y[PAYOUT_SPEED];
            relative > 0.0 || (relative == 0.0 && self.parting_at_equal_speeds(t, y))
        };
        if r.stretch > 0.0 || (r.stretch == 0.0 && parting()) {
            if r.relative >= r.elastic {
                Rope::ClampHigh
            } else if r.relative <= -r.elastic {
                Rope::ClampLow
            } else {
                Rope::Taut
            }
        } else {
            Rope::Slack
        }
    }

    /// Whether car and rope end, at equal speeds on a straight rope, accelerate apart (the
    /// accelerations of the slack rope: its tension is 0 in every regime here).
    fn parting_at_equal_speeds(&self, t: f64, y: &[f64; NS]) -> bool {
        let slack = self.frozen_with(Mode {
            rope: Rope::Slack,
            ..self.mode
        });
        let (car, roller) = slack.accelerations(t, y);
        car - roller > 0.0
    }

    /// Whether the rope is slack where `classify_rope` finds it stretched: straight
    /// (stretch exactly 0) with car and rope end parting. Its event function (minus the
    /// stretch) is 0 there, not negative; as for `at_rest_in_another_mode`, only a
    /// start (a car released at the door at t = 0 on a rope without pretension) or a change of
    /// the forces at that instant makes it.
    fn slack_but_parting(&self, t: f64, y: &[f64; NS]) -> bool {
        self.mode.phase == Phase::Braking
            && self.mode.rope == Rope::Slack
            && y[STRETCH] == 0.0
            && self.classify_rope(t, y) != Rope::Slack
    }
}
