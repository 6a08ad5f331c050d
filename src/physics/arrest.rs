//! The arrest simulation: the [`Arrest`] run (parameters, mode, integrator, pending segment,
//! records), its construction and the run driver that advances it event by event, and the
//! external-force input.
//!
//! Within one integrator step every discrete mode is frozen (the right-hand side is smooth, see
//! `equations`); every switch (impact, break-away, roller stop, slack/taut, damping clamp, car
//! stop, car release, rope reserve, rope break, fade-out) is an event function (`events`)
//! located on the dense output, after which the mode changes (`modes`) and the integrator
//! restarts. Where the rollers stand and the rope is taut the motion is a linear oscillator,
//! stepped in closed form (`rocking`) instead of by the integrator.

use super::equations::{frozen, stepping, Derived, Frozen, Span, THIRD};
use super::events::{active_events, Event};
use super::math;
use super::modes::{Car, Dir, Mode, Phase, Roller, Rope};
use super::params::{ParamError, Params};
use super::peaks::{segment_peaks, Peak};
use super::rocking::{rocking_segment, Rocking};
use super::state::*;
use crate::solver::{Integrator, Segment, SolverError, Stats, System};
use std::cell::Cell;

/// Why a simulation stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    Param(ParamError),
    Solver(SolverError),
    /// Too many events at one instant or in a vanishing interval.
    EventLoop {
        t: f64,
        events: u32,
    },
    /// `advance_to` was asked for a time before the current one, or a non-finite one.
    BadTime {
        t: f64,
        now: f64,
    },
    /// A non-finite external force.
    BadInput {
        value: f64,
    },
    /// A reported quantity is not a finite number at `t` (the run is unchanged).
    NonFinite {
        t: f64,
        name: &'static str,
        value: f64,
    },
    /// One call would take more than [`MAX_SEGMENTS_PER_CALL`] pieces of solution (steps or
    /// closed-form segments): refused instead of running for minutes (the run is unchanged).
    TooMuchWork {
        t: f64,
        target: f64,
        segments: u64,
    },
}

/// The most pieces of solution (integrator steps or closed-form segments) one `advance_to`
/// may take: a few tenths of a second of work at most. The whole default arrest takes 440 at
/// the tightest tolerance (test `real_runs_need_far_fewer_pieces_than_the_bound_of_one_call`);
/// at rest none are taken (the state is constant, see [`Arrest::at_rest`]).
pub const MAX_SEGMENTS_PER_CALL: u64 = 20_000;

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Param(e) => e.fmt(f),
            SimError::Solver(e) => e.fmt(f),
            SimError::EventLoop { t, events } => write!(
                f,
                "event loop: {events} mode switches at t = {t} s without progress in time (chattering)"
            ),
            SimError::BadTime { t, now } => {
                write!(f, "cannot advance to t = {t} s from the current time {now} s")
            }
            SimError::BadInput { value } => {
                write!(f, "external force {value} N is not a finite number")
            }
            SimError::NonFinite { t, name, value } => write!(
                f,
                "{name} = {value} at t = {t} s is not a finite number: refused, the run is unchanged"
            ),
            SimError::TooMuchWork { t, target, segments } => write!(
                f,
                "advancing from t = {t} s to {target} s needs more than {segments} integrator steps in one call (the car is moving or the force ramps all the way): refused, the run is unchanged; take shorter steps"
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// The external force on the car, a ramp from the time it was set: F(t) = value + slope (t - since).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    pub value: f64,
    pub slope: f64,
    pub since: f64,
}

impl Input {
    pub(super) fn at(&self, t: f64) -> f64 {
        if self.slope == 0.0 {
            self.value
        } else {
            self.value + self.slope * (t - self.since)
        }
    }
}

/// Running extremes and event records, committed segment by segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Records {
    pub(super) peak_rope_force: f64,
    pub(super) peak_deceleration: f64,
    pub(super) max_position: f64,
    pub(super) impact_time: f64, // NaN before the impact
    pub(super) impact_position: f64,
    pub(super) impact_velocity: f64, // door-arrival velocity before the jump
    pub(super) arrest_time: f64,     // 0 until the first stop after the impact
    pub(super) impact_loss: f64,
    pub(super) event_losses: f64,
    /// Events at (nearly) the same time, for the chattering guard.
    pub(super) burst: u32,
    pub(super) last_event_time: f64,
    pub(super) total_events: u64,
}

/// The arrest simulation: create it from parameters, `advance_to` any later time, read
/// `outputs()`. Clone it to save the complete state; `to_bytes`/`from_bytes` serialize it.
#[derive(Clone, Debug)]
pub struct Arrest {
    pub(super) params: Params,
    pub(super) d: Derived,
    pub(super) mode: Mode,
    pub(super) integ: Integrator<NS>,
    /// An accepted piece of solution beyond the current time, not yet committed (its event,
    /// if any, is applied when the current time reaches its end): valid while `pending`.
    /// Between calls a pending segment always has its dense output.
    pub(super) seg: Segment<NS>,
    pub(super) pending: bool,
    /// The closed-form flow of the pending segment, when it is one (derived from the segment's
    /// start and the mode; it stands in for the dense output).
    pub(super) rocking: Option<Rocking>,
    /// Whether the rocking motion is computed in closed form (tests compare both ways).
    pub(super) closed_form: bool,
    /// Peaks of the rope force and of the deceleration over the pending segment (derived from
    /// it and the records, so not serialized but recomputed).
    pub(super) peaks: [Peak; 2],
    /// The peak quantities at the end of the last segment, when the next one continues from
    /// it (same mode and input): its start values. Derived, not compared or serialized.
    pub(super) q_end: Option<(f64, [(f64, f64); 2])>,
    /// The current (communication) time.
    pub(super) t: f64,
    pub(super) input: Input,
    pub(super) rec: Records,
}

/// Equal states: the pending segment and its peaks count only while a segment is pending.
impl PartialEq for Arrest {
    fn eq(&self, o: &Self) -> bool {
        self.params == o.params
            && self.d == o.d
            && self.mode == o.mode
            && self.integ == o.integ
            && self.pending == o.pending
            && (!self.pending || (self.seg == o.seg && self.peaks == o.peaks))
            && self.t == o.t
            && self.input == o.input
            && self.rec == o.rec
    }
}

const NO_INPUT: Input = Input {
    value: 0.0,
    slope: 0.0,
    since: 0.0,
};

impl Arrest {
    /// Default relative tolerance of the integrator.
    pub const DEFAULT_TOLERANCE: f64 = 1e-8;

    /// A new run at t = 0 with the given parameters and relative tolerance; validates the
    /// parameters. With start_position = 0 the impact happens at t = 0.
    pub fn new(params: Params, rtol: f64) -> Result<Arrest, SimError> {
        params.validate().map_err(SimError::Param)?;
        if !(rtol.is_finite() && rtol > 0.0) {
            return Err(SimError::Param(ParamError {
                parameter: "tolerance",
                value: rtol,
                allowed: "> 0".into(),
            }));
        }
        let rtol = rtol.clamp(1e-14, 1e-2);
        let a = params.shaft_angle();
        let d = Derived {
            n: params.n(),
            m_car: params.mass,
            m_total: params.combined_mass(),
            g_sin: params.gravity * math::sin(a),
            g_cos: params.gravity * math::cos(a),
            roller_mass: params.roller_inertia / (params.roller_radius * params.roller_radius),
            brake_force: params.braking_force(),
            inv_heat_capacity: 1.0 / params.heat_capacity,
            span_third: params.n() * params.rope_linear_density * THIRD,
            offset: params.rope_offset(),
        };
        let mut y = [0.0; NS];
        y[POSITION] = params.start_position;
        y[VELOCITY] = params.initial_velocity;
        y[PLATE_TEMPERATURE] = params.ambient_temperature;
        y[STRETCH] = params.rope_offset();
        let mode = Mode {
            phase: Phase::Approach,
            car: Car::Moving(Dir::Downhill),
            roller: Roller::Stuck,
            rope: Rope::Taut,
            exhausted: false,
            faded: false,
        };
        // Absolute tolerances: metres, m/s, kelvin and joules at the run's own scale.
        let e_ref = 0.5 * params.mass * params.initial_velocity.powi(2)
            + params.mass * params.gravity * (1.0 - params.start_position)
            + 1.0;
        let mut atol = [rtol; NS];
        for a in &mut atol[ABSORBER_WORK..=NEGLECTED_WORK] {
            *a = rtol * e_ref;
        }
        // The stretch at the scale of the braking force: the rope force to rtol of F_k.
        let stretch_scale =
            params.braking_force().max(params.rope_preload).max(1.0) / params.rope_stiffness();
        atol[STRETCH] = rtol * stretch_scale;
        let frozen = Frozen {
            p: &params,
            d: &d,
            mode,
            input: NO_INPUT,
            span: Cell::new(Span::NONE),
        };
        // Longest step 10 s: wherever anything moves the error control sets the step; the
        // cap matters only at rest, where the state is constant.
        let integ = Integrator::new(&frozen, 0.0, y, rtol, atol, 10.0);
        let mut run = Arrest {
            params,
            d,
            mode,
            integ,
            seg: Segment::EMPTY,
            pending: false,
            rocking: None,
            closed_form: true,
            peaks: [Peak::NONE; 2],
            q_end: None,
            t: 0.0,
            input: NO_INPUT,
            rec: Records {
                peak_rope_force: 0.0,
                peak_deceleration: 0.0,
                max_position: 0.0,
                impact_time: f64::NAN,
                impact_position: 0.0,
                impact_velocity: f64::NAN,
                arrest_time: 0.0,
                impact_loss: 0.0,
                event_losses: 0.0,
                burst: 0,
                last_event_time: f64::NEG_INFINITY,
                total_events: 0,
            },
        };
        let mut y = run.integ.y;
        // Initial classification: stiction of a car at rest, impact at t = 0 at the door. It
        // is made without the external force; `set_input` (the model sets the force next)
        // settles again, and `settle` re-decides a car at rest in a moving mode.
        if params.start_position >= 0.0 {
            run.apply(Event::Impact, 0.0, &mut y, &mut |_| {});
        } else if y[VELOCITY] == 0.0 {
            run.apply(Event::CarStop, 0.0, &mut y, &mut |_| {});
        } else {
            run.mode.car = Car::Moving(Dir::of(y[VELOCITY]));
        }
        run.settle(0.0, &mut y, &mut |_| {})?;
        run.integ.restart(&frozen!(run), 0.0, y);
        run.q_end = None;
        run.rec.peak_rope_force = run.rope_at(&y, run.mode).tension;
        Ok(run)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn stats(&self) -> Stats {
        self.integ.stats
    }
    /// Door-arrival velocity (before the impact's jump); NaN before the impact.
    pub fn impact_velocity(&self) -> f64 {
        self.rec.impact_velocity
    }
    /// Time of the impact; NaN before it.
    pub fn impact_time(&self) -> f64 {
        self.rec.impact_time
    }
    /// The external force input (value, slope and the time it was set).
    pub fn input(&self) -> Input {
        self.input
    }

    /// Set the external force on the car (N, downhill positive) from the current time on, as a
    /// ramp `force + slope (t - now)` (slope in N/s, 0 for a constant force). A changed input
    /// cuts the integration at the current time (what lies beyond used the old input) and may
    /// release a held car or hold a moving one at once.
    pub fn set_input(
        &mut self,
        force: f64,
        slope: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), SimError> {
        for value in [force, slope] {
            if !value.is_finite() {
                return Err(SimError::BadInput { value });
            }
        }
        if force.to_bits() == self.input.value.to_bits()
            && slope.to_bits() == self.input.slope.to_bits()
            && (slope == 0.0 || self.input.since == self.t)
        {
            return Ok(());
        }
        let mut y = self.state_now();
        let t = self.t;
        let mut next = self.clone();
        if next.pending {
            next.pending = false;
            let (pt, pd) = self.peaks_until_now(&self.frozen(), &y);
            next.set_records(pt, pd, y[POSITION]);
        }
        next.input = Input {
            value: force,
            slope,
            since: t,
        };
        next.settle(t, &mut y, event)?;
        next.integ.restart(&frozen!(next), t, y);
        next.q_end = None;
        *self = next;
        Ok(())
    }

    /// Set a constant external force (N, downhill positive) from the current time on.
    pub fn set_external_force(
        &mut self,
        force: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), SimError> {
        self.set_input(force, 0.0, event)
    }

    /// State at the current time.
    pub(super) fn state_now(&self) -> [f64; NS] {
        match self.pending_segment() {
            Some(seg) => match &self.rocking {
                Some(r) if self.t > seg.t0 && self.t < seg.t1 => r.state(self.t),
                _ => seg.state_at(self.t),
            },
            None => self.integ.y,
        }
    }

    pub(super) fn pending_segment(&self) -> Option<&Segment<NS>> {
        self.pending.then_some(&self.seg)
    }

    /// Advance to time `t` (>= the current time). `event` receives one message per mode switch.
    /// The result does not depend on how a run is cut into calls: the integrator takes its own
    /// steps and the outputs at `t` come from the dense output.
    pub fn advance_to(
        &mut self,
        t: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), SimError> {
        self.advance(t, false, event).map(|_| ())
    }

    /// As [`Arrest::advance_to`], but the run stops at its first milestone after the current
    /// time and before `t` (the impact at the door, the first stop = arrest, a rope break, the
    /// rope running out): `Some(t_milestone)`, with the run at that time. Going on from there
    /// gives the same run as not stopping (the integrator restarts at every event anyway).
    pub fn advance_to_milestone(
        &mut self,
        t: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<Option<f64>, SimError> {
        self.advance(t, true, event)
    }

    fn advance(
        &mut self,
        t: f64,
        stop_at_milestones: bool,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<Option<f64>, SimError> {
        if !(t.is_finite() && t >= self.t) {
            return Err(SimError::BadTime { t, now: self.t });
        }
        // Inside the pending piece nothing is integrated or committed: no copy needed.
        if self.pending && t < self.seg.t1 {
            self.t = t;
            return Ok(None);
        }
        // At rest nothing moves and nothing is recorded (`rest_until` changes only the
        // integrator's clock and step size): no copy and no check of the report, which were
        // finite after the last call or restore and are the same numbers now. This is the
        // path of every step after the arrest (nine tenths of a default 10 s run).
        if !self.pending && self.integ.t < t && self.at_rest() {
            self.rest_until(t);
            self.t = t;
            return Ok(None);
        }
        let saved = self.clone();
        let mut r = self.advance_inner(t, stop_at_milestones, event);
        if r.is_ok() {
            // what a caller reads must be finite (a run of absurd states overflows): refused
            // here, where the run can be put back at no cost
            let rec = &self.rec;
            let records = [
                ("records.maxPosition", rec.max_position),
                ("records.impactPosition", rec.impact_position),
                ("records.impactLoss", rec.impact_loss),
                ("records.eventLosses", rec.event_losses),
            ];
            let bad = records.into_iter().find(|(_, x)| !x.is_finite());
            if let Some((name, value)) = bad.or_else(|| self.report().first_non_finite()) {
                r = Err(SimError::NonFinite {
                    t: self.t,
                    name,
                    value,
                });
            }
        }
        if r.is_err() {
            *self = saved;
        }
        r
    }

    /// The milestones reached so far: (impact, arrest, rope broken, rope run out).
    fn milestones(&self) -> (bool, bool, bool, bool) {
        (
            self.mode.phase == Phase::Braking,
            self.rec.arrest_time > 0.0,
            self.mode.rope == Rope::Broken,
            self.mode.exhausted,
        )
    }

    /// At rest: every derivative is exactly zero and nothing depends on time (no force ramp),
    /// so the state is constant and no event function changes until the input does. The
    /// integrator would take steps of its longest size (10 s) through it, each exact; the run
    /// jumps instead (`advance_inner`), so that a step at rest costs O(1) whatever its length.
    pub(super) fn at_rest(&self) -> bool {
        if self.pending || self.input.slope != 0.0 {
            return false;
        }
        let mut f = [0.0; NS];
        self.frozen().rhs(self.integ.t, &self.integ.y, &mut f);
        f.iter().all(|&x| x == 0.0)
    }

    /// Jump the resting integrator to `t`, with the step size it would have after stepping
    /// there (it grows sixfold per exact step up to the longest step; a later restart bounds it).
    fn rest_until(&mut self, t: f64) {
        let it = &mut self.integ;
        let (mut now, mut h) = (it.t, it.h);
        // at most ~ log6(h_max / h) rounds: h > 0 and h_max >= h / 6 are checked on restore
        for _ in 0..2000 {
            let step = h.min(it.h_max);
            h = step * 6.0;
            now += step;
            if now >= t || step >= it.h_max {
                break;
            }
        }
        it.h = h;
        it.t = t;
        it.forget();
        self.q_end = None;
    }

    fn advance_inner(
        &mut self,
        t: f64,
        stop_at_milestones: bool,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<Option<f64>, SimError> {
        let mut segments = 0u64;
        loop {
            if self.pending {
                let seg = &self.seg;
                if t < seg.t1 {
                    // the run rests inside this piece: its states come from the dense output
                    // (or the closed form)
                    if !seg.has_dense && self.rocking.is_none() {
                        self.integ.dense_output(&frozen!(self), &mut self.seg);
                    }
                    break;
                }
                // commit the whole piece, then apply its event
                let (t1, y1, ev) = (seg.t1, seg.y1, seg.event);
                self.pending = false;
                let [tension, decel] = self.peaks;
                self.set_records(tension.max, decel.max, y1[POSITION]);
                self.t = t1;
                if let Some(i) = ev {
                    let (kinds, _) = active_events(&self.mode, &self.params);
                    let mut y = y1;
                    let before = self.milestones();
                    self.count_event(t1)?;
                    self.apply(kinds[i], t1, &mut y, event);
                    self.settle(t1, &mut y, event)?;
                    self.integ.restart(&frozen!(self), t1, y);
                    self.q_end = None;
                    if stop_at_milestones && t1 < t && self.milestones() != before {
                        return Ok(Some(t1));
                    }
                }
            } else {
                if self.integ.t >= t {
                    break;
                }
                if self.at_rest() {
                    self.rest_until(t);
                    break;
                }
                segments += 1;
                if segments > MAX_SEGMENTS_PER_CALL {
                    return Err(SimError::TooMuchWork {
                        t: self.t,
                        target: t,
                        segments: MAX_SEGMENTS_PER_CALL,
                    });
                }
                let sys = stepping!(self);
                self.rocking = if self.closed_form {
                    rocking_segment(&sys, &mut self.integ, &mut self.seg)
                } else {
                    None
                };
                if self.rocking.is_none() {
                    self.integ
                        .next_segment(&sys, &mut self.seg)
                        .map_err(SimError::Solver)?;
                }
                self.pending = true;
                let start = self
                    .q_end
                    .and_then(|(t1, q)| (t1 == self.seg.t0).then_some(q));
                let (peaks, end) = segment_peaks(
                    &sys,
                    &mut self.integ,
                    &mut self.seg,
                    self.rocking.as_ref(),
                    [self.rec.peak_rope_force, self.rec.peak_deceleration],
                    start,
                );
                self.peaks = peaks;
                self.q_end = self.seg.event.is_none().then_some((self.seg.t1, end));
            }
        }
        self.t = t;
        Ok(None)
    }
}
