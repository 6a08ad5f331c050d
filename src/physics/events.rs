//! The mode switches as events: each kind with its event function (>= 0 while the mode holds),
//! the list of those active in a mode in priority order, and the fixed order of the
//! Model-Exchange event indicators.

use super::equations::{Frozen, RopeState};
use super::modes::{Car, Mode, Phase, Roller, Rope};
use super::params::Params;
use super::state::*;
use crate::solver::MAX_EVENTS;

/// The mode switches, each with its event function (>= 0 while the mode holds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Event {
    /// x reaches 0 moving downhill.
    Impact,
    /// The rope tension reaches the breaking force.
    RopeBreak,
    /// The pay-out reaches the reserve.
    RopeReserve,
    /// The moving car's velocity reaches 0.
    CarStop,
    /// The roller's speed reaches 0.
    RollerStop,
    /// The holding force of the stuck roller exceeds the break-away force.
    BreakAway,
    /// The force on the held car exceeds the track stiction.
    CarRelease,
    /// Slack rope becomes stretched.
    RopeTaut,
    /// Stretched rope becomes slack.
    RopeSlack,
    /// Damping reaches its upper bound (Taut -> ClampHigh).
    ClampHighEnter,
    /// Damping reaches its lower bound (Taut -> ClampLow).
    ClampLowEnter,
    /// Damping leaves a bound (ClampHigh/ClampLow -> Taut).
    ClampExit,
    /// The fade factor 1 - beta (theta - ambient) reaches 0.
    FadeOut,
}

/// Every event kind, in the fixed order of the Model-Exchange event indicators.
pub(super) const ALL_EVENTS: [Event; 13] = [
    Event::Impact,
    Event::RopeBreak,
    Event::RopeReserve,
    Event::CarStop,
    Event::RollerStop,
    Event::BreakAway,
    Event::CarRelease,
    Event::RopeTaut,
    Event::RopeSlack,
    Event::ClampHighEnter,
    Event::ClampLowEnter,
    Event::ClampExit,
    Event::FadeOut,
];

/// Number of event indicators of the Model-Exchange view: one per event kind, and the rate of
/// the rope force (its sign changes at every peak, so that the master's event location finds
/// the peak rope force exactly; no mode changes there).
pub const EVENT_INDICATORS: usize = ALL_EVENTS.len() + 1;

/// The value of a Model-Exchange event indicator whose switch the current mode cannot make: a
/// constant away from zero, so that no indicator sits on zero over an interval (a master such
/// as CVode warns about, and may mislocate, root functions that are identically zero).
pub(super) const INACTIVE_INDICATOR: f64 = 1.0;

/// Whether the rope force can have a peak in `mode`, i.e. whether the last Model-Exchange
/// indicator (the tension rate) is active: braking, the rope carrying tension (taut or at
/// its upper clamp) and the car or the rollers moving. With car and rollers both held the
/// tension is constant and its rate exactly 0 for as long as they are held (issue 21: 764 of
/// 3,796 evaluations of one run): the indicator is then inactive.
pub(super) fn rope_peak_possible(mode: &Mode) -> bool {
    mode.phase == Phase::Braking
        && matches!(mode.rope, Rope::Taut | Rope::ClampHigh)
        && !(mode.car == Car::Stuck && mode.roller == Roller::Stuck)
}

/// The event functions active in `mode`, in priority order (the first negative one is handled
/// first when several switch at the same instant).
pub(super) fn active_events(mode: &Mode, p: &Params) -> ([Event; MAX_EVENTS], usize) {
    let mut list = [Event::Impact; MAX_EVENTS];
    let mut n = 0;
    let mut push = |e: Event| {
        list[n] = e;
        n += 1;
    };
    match mode.phase {
        Phase::Approach => {
            match mode.car {
                Car::Moving(_) => push(Event::CarStop),
                Car::Stuck => push(Event::CarRelease),
            }
            push(Event::Impact);
        }
        Phase::Braking => {
            if matches!(mode.rope, Rope::Taut | Rope::ClampHigh) {
                push(Event::RopeBreak);
            }
            match mode.roller {
                Roller::Slipping => {
                    push(Event::RopeReserve);
                    push(Event::RollerStop);
                }
                Roller::Stuck if !mode.exhausted => push(Event::BreakAway),
                Roller::Stuck => {}
            }
            match mode.car {
                Car::Moving(_) => push(Event::CarStop),
                Car::Stuck => push(Event::CarRelease),
            }
            match mode.rope {
                Rope::Slack => push(Event::RopeTaut),
                Rope::Taut => {
                    push(Event::RopeSlack);
                    push(Event::ClampHighEnter);
                    push(Event::ClampLowEnter);
                }
                Rope::ClampHigh | Rope::ClampLow => {
                    push(Event::RopeSlack);
                    push(Event::ClampExit);
                }
                Rope::Broken => {}
            }
            if p.friction_fade > 0.0 && !mode.faded {
                push(Event::FadeOut);
            }
        }
    }
    (list, n)
}

impl Frozen<'_> {
    /// The event function of switch `kind` (>= 0 while the mode holds).
    pub(super) fn event_value(&self, kind: Event, t: f64, y: &[f64; NS], r: &RopeState) -> f64 {
        match kind {
            Event::Impact => -y[POSITION],
            Event::CarStop => match self.mode.car {
                Car::Moving(dir) => dir.sign() * y[VELOCITY],
                Car::Stuck => 0.0,
            },
            Event::CarRelease => {
                let (force, limit) = self.car_holding(t, y);
                limit - force.abs()
            }
            Event::RollerStop => y[PAYOUT_SPEED],
            Event::BreakAway => self.breakaway_force(y) - self.holding_force(t, y, r),
            Event::RopeBreak => self.p.rope_breaking_force - r.tension,
            Event::RopeReserve => self.p.rope_reserve - y[PAYOUT],
            Event::RopeTaut => -r.stretch,
            Event::RopeSlack => r.stretch,
            Event::ClampHighEnter => r.elastic - r.relative,
            Event::ClampLowEnter => r.elastic + r.relative,
            Event::ClampExit => match self.mode.rope {
                Rope::ClampHigh => r.relative - r.elastic,
                _ => -r.elastic - r.relative,
            },
            Event::FadeOut => {
                1.0 - self.p.friction_fade * (y[PLATE_TEMPERATURE] - self.p.ambient_temperature)
            }
        }
    }
}
