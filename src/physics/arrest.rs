//! The hybrid arrest model: car on the incline, plastic impact with the door, braking ropes that
//! only pull, friction-plate absorbers with stick/slip, and its event-located simulation.
//!
//! Within one integrator step every discrete mode is frozen (the right-hand side is smooth);
//! every switch (impact, break-away, roller stop, slack/taut, damping clamp, car stop, car
//! release, rope reserve, rope break, fade-out) is an event function located on the dense output,
//! after which the mode changes and the integrator restarts. Mode transitions are written out
//! explicitly, in the manner of the Modelica Standard Library's `PartialFriction`. Where the
//! rollers stand and the rope is taut the motion is a linear oscillator, stepped in closed form
//! (`Rocking`) instead of by the integrator.

use super::codec::{Reader, Writer};
use super::params::{ParamError, Params};
use crate::solver::{bracketed_root, Integrator, Segment, SolverError, Stats, System, MAX_EVENTS};
use std::cell::Cell;

/// Number of continuous states.
pub const NS: usize = 11;
// State indices (public for the Model-Exchange mapping). The right-hand side reads the first
// four (five with friction fade), the event functions the first six; the rest are the energy
// account's quadratures.
pub const V: usize = 0; // car velocity [m/s]
pub const P: usize = 1; // rope pay-out [m]
pub const W: usize = 2; // pay-out speed [m/s]
/// Rope stretch delta = x - p + e0 \[m\], integrated as a state of its own (delta' = v - w): it
/// is a small difference of two large numbers, and the rope force depends on it alone.
pub const DELTA: usize = 3;
pub const THETA: usize = 4; // plate temperature [K]
pub const X: usize = 5; // car position [m]
/// The states the right-hand side and the event functions read (V..=X).
pub const DYNAMIC: usize = 6;
pub const E_ABS: usize = 6; // absorber work, all absorbers [J]
pub const W_TRACK: usize = 7; // track-resistance work [J]
pub const W_EXT: usize = 8; // external-force work [J]
pub const W_DAMP: usize = 9; // rope damping loss, all ropes [J]
pub const W_NEGL: usize = 10; // work of the neglected dl/dp terms [J]

/// Direction of car motion along the incline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    Downhill,
    Uphill,
}

impl Dir {
    fn sign(self) -> f64 {
        match self {
            Dir::Downhill => 1.0,
            Dir::Uphill => -1.0,
        }
    }
    fn of(force: f64) -> Dir {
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

/// The mode switches, each with its event function (>= 0 while the mode holds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Event {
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
const ALL_EVENTS: [Event; 13] = [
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
}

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
    fn at(&self, t: f64) -> f64 {
        if self.slope == 0.0 {
            self.value
        } else {
            self.value + self.slope * (t - self.since)
        }
    }
}

/// Constants derived once from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    n: f64,
    m_car: f64,
    m_total: f64,
    g_sin: f64,
    g_cos: f64,
    roller_mass: f64, // J / r^2
    brake_force: f64, // F_k at ambient
    inv_heat_capacity: f64,
    /// n rho / 3: the span mass's share of m_c and m_r per metre of rope.
    span_third: f64,
    offset: f64, // e0
}

/// Quantities of the rope at one state.
#[derive(Clone, Copy, Debug)]
struct RopeState {
    /// Tension of one rope.
    tension: f64,
    /// Elastic part f_c = k delta (may be negative when slack).
    elastic: f64,
    /// Damping part of the tension (T - f_c when stretched, 0 otherwise).
    damping: f64,
    /// Stretch delta = x - p + e0.
    stretch: f64,
    /// Span stiffness k = EA / l.
    stiffness: f64,
    /// 1 / l.
    inv_length: f64,
    /// See [`Span`].
    mc: f64,
    mr: f64,
    mcr: f64,
    inv_mass: f64,
    /// Span mass m_r = rho l (0 when broken).
    span_mass: f64,
    /// c (v - w).
    relative: f64,
}

/// What the model reports at the current time (MODEL.md, "What the model reports").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub time: f64,
    pub braking_distance: f64,
    pub rope_force: f64,
    pub peak_rope_force: f64,
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
    pub peak_deceleration: f64,
    pub payout: f64,
    pub payout_speed: f64,
    pub absorbed_energy: f64,
    pub plate_temperature: f64,
    pub arrest_time: f64,
    pub slipping: bool,
    pub slack: bool,
    pub arrested: bool,
    pub exhausted: bool,
    pub broken: bool,
}

/// Time derivatives of the continuous outputs at the current time (in the current mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rates {
    /// d(position)/dt = velocity \[m/s\].
    pub velocity: f64,
    /// d(velocity)/dt \[m/s²\].
    pub acceleration: f64,
    /// d(payout)/dt \[m/s\].
    pub payout_speed: f64,
    /// d(payout speed)/dt \[m/s²\].
    pub payout_acceleration: f64,
    /// d(absorbed energy)/dt, all absorbers \[W\].
    pub absorbed_power: f64,
    /// d(plate temperature)/dt \[K/s\].
    pub heating_rate: f64,
    /// d(braking distance)/dt \[m/s\]: the velocity while the car advances past its farthest
    /// point so far, 0 otherwise.
    pub braking_distance_rate: f64,
    /// d(rope stretch)/dt = v - w \[m/s\].
    pub stretch_rate: f64,
    /// Power of the track resistance, of the external force, of the rope damping and of the
    /// neglected terms (the derivatives of the energy account's integrals) \[W\].
    pub track_resistance_power: f64,
    pub external_power: f64,
    pub rope_damping_power: f64,
    pub neglected_terms_power: f64,
}

/// Everything reported at one time (see [`Arrest::report`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    pub outputs: Outputs,
    pub energy: EnergyAccount,
    pub rates: Rates,
    /// Rope stretch \[m\].
    pub stretch: f64,
}

/// Every term of the energy balance (J):
/// initial kinetic + initial rope elastic (pretension) + gravity work + external work =
/// track resistance + impact loss + absorber work + rope damping + kinetic + rope elastic +
/// event losses + neglected terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyAccount {
    pub initial_kinetic: f64,
    /// Elastic energy of the pretensioned ropes at t = 0, N T0² l0 / (2 EA).
    pub initial_elastic: f64,
    pub gravity_work: f64,
    pub external_work: f64,
    pub track_resistance: f64,
    pub impact_loss: f64,
    pub absorber_work: f64,
    pub rope_damping: f64,
    pub kinetic: f64,
    pub rope_elastic: f64,
    /// Kinetic and elastic energy lost when the rope breaks or its end is anchored (exhaustion).
    pub event_losses: f64,
    /// Work of the terms MODEL.md neglects in the equations of motion (the rope span's changing
    /// length: d(m_r)/dt in the kinetic energy and dk/dt in the elastic energy). Small.
    pub neglected_terms: f64,
}

impl EnergyAccount {
    /// Energy put in: initial kinetic and elastic energy, work of gravity and external force.
    pub fn input(&self) -> f64 {
        self.initial_kinetic + self.initial_elastic + self.gravity_work + self.external_work
    }
    /// Energy in minus energy accounted for (0 up to integration error).
    pub fn residual(&self) -> f64 {
        self.input()
            - (self.track_resistance
                + self.impact_loss
                + self.absorber_work
                + self.rope_damping
                + self.kinetic
                + self.rope_elastic
                + self.event_losses
                + self.neglected_terms)
    }
}

/// The largest value of a quantity over one pending segment: its value at the segment's start,
/// and the time and value of its maximum over the whole segment (located on the dense output
/// when the segment becomes pending). Within a step resolved by the error control a quantity
/// rises to that maximum and falls after it, so its largest value up to a time t inside the
/// segment is the larger of the start value and the value at t, and the maximum once t has
/// passed its time.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Peak {
    start: f64,
    at: f64,
    max: f64,
}

impl Peak {
    const NONE: Peak = Peak {
        start: f64::NEG_INFINITY,
        at: f64::INFINITY,
        max: f64::NEG_INFINITY,
    };

    /// The largest value over [t0, t], given the value `now` at t.
    fn until(&self, t: f64, now: f64) -> f64 {
        let m = self.start.max(now);
        if self.at <= t {
            m.max(self.max)
        } else {
            m
        }
    }
}

/// Running extremes and event records, committed segment by segment.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Records {
    peak_rope_force: f64,
    peak_deceleration: f64,
    max_position: f64,
    impact_time: f64, // NaN before the impact
    impact_position: f64,
    impact_velocity: f64, // door-arrival velocity before the jump
    arrest_time: f64,     // 0 until the first stop after the impact
    impact_loss: f64,
    event_losses: f64,
    /// Events at (nearly) the same time, for the chattering guard.
    burst: u32,
    last_event_time: f64,
    total_events: u64,
}

/// The arrest simulation: create it from parameters, `advance_to` any later time, read
/// `outputs()`. Clone it to save the complete state; `to_bytes`/`from_bytes` serialize it.
#[derive(Clone, Debug)]
pub struct Arrest {
    params: Params,
    d: Derived,
    mode: Mode,
    integ: Integrator<NS>,
    /// An accepted piece of solution beyond the current time, not yet committed (its event,
    /// if any, is applied when the current time reaches its end): valid while `pending`.
    /// Between calls a pending segment always has its dense output.
    seg: Segment<NS>,
    pending: bool,
    /// The closed-form flow of the pending segment, when it is one (derived from the segment's
    /// start and the mode; it stands in for the dense output).
    rocking: Option<Rocking>,
    /// Whether the rocking motion is computed in closed form (tests compare both ways).
    closed_form: bool,
    /// Peaks of the rope force and of the deceleration over the pending segment (derived from
    /// it and the records, so not serialized but recomputed).
    peaks: [Peak; 2],
    /// The peak quantities at the end of the last segment, when the next one continues from
    /// it (same mode and input): its start values. Derived, not compared or serialized.
    q_end: Option<(f64, [(f64, f64); 2])>,
    /// The current (communication) time.
    t: f64,
    input: Input,
    rec: Records,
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

/// The system seen by the integrator: the model frozen in one mode with a given input.
#[derive(Clone)]
struct Frozen<'a> {
    p: &'a Params,
    d: &'a Derived,
    mode: Mode,
    input: Input,
    /// The rope geometry at the last pay-out asked for, in this mode: while the rollers stand
    /// still every stage of a step has the same pay-out, and the event functions and peaks at
    /// a step's end read the geometry its last stage made, so the divisions are done once.
    span: Cell<Span>,
}

/// What depends on the pay-out p alone: 1 / l, k = EA / l, the span mass and the inverse of
/// the mass (matrix) the mode's accelerations divide by.
#[derive(Clone, Copy, Debug)]
struct Span {
    p: f64,
    inv_length: f64,
    stiffness: f64,
    span_mass: f64,
    /// The mass matrix M = [[m_c, m_cr], [m_cr, m_r]] of car and rollers with the span mass.
    mc: f64,
    mr: f64,
    mcr: f64,
    /// 1 / det M (car and rollers moving), 1 / m_c (car alone), 1 / m_r (rollers alone).
    inv_mass: f64,
}

impl Span {
    /// No cached geometry (matches no pay-out).
    const NONE: Span = Span {
        p: f64::NAN,
        inv_length: f64::NAN,
        stiffness: f64::NAN,
        span_mass: f64::NAN,
        mc: f64::NAN,
        mr: f64::NAN,
        mcr: f64::NAN,
        inv_mass: f64::NAN,
    };

    #[inline(always)]
    fn of(p: &Params, d: &Derived, mode: &Mode, payout: f64) -> Span {
        let length = p.rope_free_length + payout;
        // this is on the path from a stage's states to its derivatives: few dependent steps
        // from the length to the mass matrix
        let (rho, third) = if mode.rope == Rope::Broken {
            (0.0, 0.0)
        } else {
            (p.rope_linear_density, d.span_third)
        };
        let span_mass = rho * length;
        let mc = d.m_total + third * length;
        let mr = d.n * d.roller_mass + third * length;
        let mcr = (0.5 * third) * length;
        let inv_length = 1.0 / length;
        let inv_mass = match (mode.car, mode.roller) {
            (Car::Moving(_), Roller::Slipping) => 1.0 / (mc * mr - mcr * mcr),
            (Car::Moving(_), Roller::Stuck) => 1.0 / mc,
            (Car::Stuck, Roller::Slipping) => 1.0 / mr,
            (Car::Stuck, Roller::Stuck) => 0.0,
        };
        Span {
            p: payout,
            inv_length,
            stiffness: p.rope_axial_stiffness * inv_length,
            span_mass,
            mc,
            mr,
            mcr,
            inv_mass,
        }
    }
}

/// The closed-form flow of the car rocking on the taut rope while the rollers stand (the motion
/// after the first stop): the pay-out is fixed, so the car is a mass on a linear spring-damper
/// with constant coefficients, m_c v' = D - n k delta - n c v with delta' = x' = v and D the
/// constant force (gravity, external force, track resistance in the direction of motion). With
/// u = delta - D / (n k): u'' + 2 sigma u' + omega_0^2 u = 0, underdamped here,
/// u = exp(-sigma t) (a cos(omega_d t) + b sin(omega_d t)). The energy account follows in closed
/// form: the track and external work from the displacement, the damping loss from the energy
/// balance of the oscillator. Events are located on it as on the dense output.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rocking {
    t0: f64,
    y0: [f64; NS],
    sigma: f64,
    omega: f64,
    delta_eq: f64,
    a: f64,
    b: f64,
    /// D, the external force, the track force (N), m_c (kg), n k (N/m).
    drive: f64,
    force: f64,
    track: f64,
    mc: f64,
    nk: f64,
}

impl Rocking {
    /// The flow from (t0, y0) in the mode of `sys`, if it is one this applies to: braking, the
    /// car moving, the rollers stuck, the rope taut, no force ramp, clearly underdamped.
    fn new(sys: &Frozen, t0: f64, y0: &[f64; NS]) -> Option<Rocking> {
        let m = sys.mode;
        if m.phase != Phase::Braking
            || m.roller != Roller::Stuck
            || m.rope != Rope::Taut
            || sys.input.slope != 0.0
        {
            return None;
        }
        let Car::Moving(dir) = m.car else {
            return None;
        };
        let d = sys.d;
        let n = d.n;
        let span = sys.span(y0[P]);
        let mc = span.mc;
        let nk = n * span.stiffness;
        let sigma = 0.5 * n * sys.p.rope_damping / mc;
        let w0sq = nk / mc;
        let wd2 = w0sq - sigma * sigma;
        // away from critical damping (the rocking of the defaults has zeta ~ 0.1)
        if !(wd2 > 0.25 * w0sq && w0sq.is_finite()) {
            return None;
        }
        let omega = wd2.sqrt();
        let force = sys.input.at(t0);
        let track = sys.track_force(dir);
        let drive = d.m_total * d.g_sin + force + track;
        let delta_eq = drive / nk;
        let a = y0[DELTA] - delta_eq;
        let b = (y0[V] + sigma * a) / omega;
        Some(Rocking {
            t0,
            y0: *y0,
            sigma,
            omega,
            delta_eq,
            a,
            b,
            drive,
            force,
            track,
            mc,
            nk,
        })
    }

    /// The state at time t.
    fn state(&self, t: f64) -> [f64; NS] {
        let tau = t - self.t0;
        let e = (-self.sigma * tau).exp();
        let (s, c) = (self.omega * tau).sin_cos();
        let (a, b, w, sg) = (self.a, self.b, self.omega, self.sigma);
        let u = e * (a * c + b * s);
        let v = e * ((b * w - sg * a) * c - (a * w + sg * b) * s);
        let y0 = &self.y0;
        let delta = self.delta_eq + u;
        let moved = delta - y0[DELTA];
        let mut y = *y0;
        y[V] = v;
        y[DELTA] = delta;
        y[X] = y0[X] + moved;
        y[W_TRACK] = y0[W_TRACK] - self.track * moved;
        y[W_EXT] = y0[W_EXT] + self.force * moved;
        // n c v^2 = D v - d/dt (m_c v^2 / 2 + n k delta^2 / 2)
        y[W_DAMP] = y0[W_DAMP] + self.drive * moved
            - 0.5 * self.mc * (v * v - y0[V] * y0[V])
            - 0.5 * self.nk * (delta * delta - y0[DELTA] * y0[DELTA]);
        y
    }

    /// The next time after t0 at which the car's velocity is zero (its next stop).
    fn next_stop(&self) -> f64 {
        // v = exp(-sigma t) (p cos(w t) + q sin(w t)) = 0 where w t = phi + pi/2 (mod pi)
        let (a, b, w, sg) = (self.a, self.b, self.omega, self.sigma);
        let (p, q) = (b * w - sg * a, -(a * w + sg * b));
        let phase = q.atan2(p) + std::f64::consts::FRAC_PI_2;
        // the first root beyond a hair of the half period (the run may start at a stop)
        let pi = std::f64::consts::PI;
        let k = ((1e-9 * pi - phase) / pi).ceil();
        self.t0 + (phase + k * pi) / w
    }
}

/// A closed-form segment of the rocking motion from the integrator's time and state, ending at
/// the car's next stop or at the first other event before it (the event functions are sampled
/// at quarters of the way, as steps of this length would see them, and the crossing located on
/// the flow). Advances the integrator to the segment's end; None where the flow does not apply.
fn rocking_segment(
    sys: &Frozen,
    integ: &mut Integrator<NS>,
    seg: &mut Segment<NS>,
) -> Option<Rocking> {
    let (t0, y0) = (integ.t, integ.y);
    let r = Rocking::new(sys, t0, &y0)?;
    let (kinds, n) = active_events(&sys.mode, sys.p);
    let stop = kinds[..n].iter().position(|&k| k == Event::CarStop)?;
    let t_stop = r.next_stop();
    const SAMPLES: usize = 4;
    let mut g_prev = [0.0; MAX_EVENTS];
    sys.events(t0, &y0, &mut g_prev);
    let mut t_prev = t0;
    let mut first: Option<(f64, usize)> = None;
    for j in 1..=SAMPLES {
        let t = if j == SAMPLES {
            t_stop
        } else {
            t0 + (t_stop - t0) * j as f64 / SAMPLES as f64
        };
        let mut g = [0.0; MAX_EVENTS];
        sys.events(t, &r.state(t), &mut g);
        for i in (0..n).filter(|&i| i != stop) {
            if g_prev[i] >= 0.0 && g[i] < 0.0 {
                let te = bracketed_root(
                    |tt| sys.event(i, tt, &r.state(tt)),
                    t_prev,
                    t,
                    g_prev[i],
                    g[i],
                );
                if first.is_none_or(|(tf, _)| te < tf) {
                    first = Some((te, i));
                }
            }
        }
        if first.is_some() {
            break;
        }
        (g_prev, t_prev) = (g, t);
    }
    let (t1, event) = first.unwrap_or((t_stop, stop));
    seg.t0 = t0;
    seg.t1 = t1;
    seg.y0 = y0;
    seg.y1 = r.state(t1);
    seg.f0 = integ.k1;
    sys.rhs(t1, &seg.y1, &mut seg.f1);
    seg.has_dense = false;
    seg.event = Some(event);
    integ.t = t1;
    integ.y = seg.y1;
    integ.forget();
    integ.stats.events += 1;
    integ.stats.closed_form_segments += 1;
    Some(r)
}

const MAX_BURST: u32 = 200;

/// The span-mass fractions of the consistent mass matrix (a product is cheaper than a division).
const THIRD: f64 = 1.0 / 3.0;
const SIXTH: f64 = 1.0 / 6.0;

const NO_INPUT: Input = Input {
    value: 0.0,
    slope: 0.0,
    since: 0.0,
};

/// The frozen system of `$run`, borrowing only the fields it needs (so that the integrator
/// field can be borrowed mutably beside it).
macro_rules! frozen {
    ($run:expr) => {
        Frozen {
            p: &$run.params,
            d: &$run.d,
            mode: $run.mode,
            input: $run.input,
            span: Cell::new(Span::NONE),
        }
    };
}

/// The frozen system for the integrator's next step, with the rope geometry at the step's
/// start cached.
macro_rules! stepping {
    ($run:expr) => {
        Frozen {
            span: Cell::new(Span::of(&$run.params, &$run.d, &$run.mode, $run.integ.y[P])),
            ..frozen!($run)
        }
    };
}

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
            g_sin: params.gravity * a.sin(),
            g_cos: params.gravity * a.cos(),
            roller_mass: params.roller_inertia / (params.roller_radius * params.roller_radius),
            brake_force: params.braking_force(),
            inv_heat_capacity: 1.0 / params.heat_capacity,
            span_third: params.n() * params.rope_linear_density * THIRD,
            offset: params.rope_offset(),
        };
        let mut y = [0.0; NS];
        y[X] = params.start_position;
        y[V] = params.initial_velocity;
        y[THETA] = params.ambient_temperature;
        y[DELTA] = params.rope_offset();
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
        for a in &mut atol[E_ABS..=W_NEGL] {
            *a = rtol * e_ref;
        }
        // The stretch at the scale of the braking force: the rope force to rtol of F_k.
        let stretch_scale =
            params.braking_force().max(params.rope_preload).max(1.0) / params.rope_stiffness();
        atol[DELTA] = rtol * stretch_scale;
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
        // Initial classification: stiction of a car at rest, impact at t = 0 at the door.
        if params.start_position >= 0.0 {
            run.apply(Event::Impact, 0.0, &mut y, &mut |_| {});
        } else if y[V] == 0.0 {
            run.apply(Event::CarStop, 0.0, &mut y, &mut |_| {});
        } else {
            run.mode.car = Car::Moving(Dir::of(y[V]));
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

    fn frozen(&self) -> Frozen<'_> {
        frozen!(self)
    }

    fn rope_at(&self, y: &[f64; NS], mode: Mode) -> RopeState {
        self.frozen_with(mode).rope(y)
    }

    fn frozen_with(&self, mode: Mode) -> Frozen<'_> {
        Frozen {
            mode,
            ..self.frozen()
        }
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
            next.set_records(pt, pd, y[X]);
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
    fn state_now(&self) -> [f64; NS] {
        match self.pending_segment() {
            Some(seg) => match &self.rocking {
                Some(r) if self.t > seg.t0 && self.t < seg.t1 => r.state(self.t),
                _ => seg.state_at(self.t),
            },
            None => self.integ.y,
        }
    }

    fn pending_segment(&self) -> Option<&Segment<NS>> {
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
        if !(t.is_finite() && t >= self.t) {
            return Err(SimError::BadTime { t, now: self.t });
        }
        // Inside the pending piece nothing is integrated or committed: no copy needed.
        if self.pending && t < self.seg.t1 {
            self.t = t;
            return Ok(());
        }
        let saved = self.clone();
        let r = self.advance_inner(t, event);
        if r.is_err() {
            *self = saved;
        }
        r
    }

    fn advance_inner(
        &mut self,
        t: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), SimError> {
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
                self.set_records(tension.max, decel.max, y1[X]);
                self.t = t1;
                if let Some(i) = ev {
                    let (kinds, _) = active_events(&self.mode, &self.params);
                    let mut y = y1;
                    self.count_event(t1)?;
                    self.apply(kinds[i], t1, &mut y, event);
                    self.settle(t1, &mut y, event)?;
                    self.integ.restart(&frozen!(self), t1, y);
                    self.q_end = None;
                }
            } else {
                if self.integ.t >= t {
                    break;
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
        Ok(())
    }

    fn count_event(&mut self, t: f64) -> Result<(), SimError> {
        self.rec.total_events += 1;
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

    /// Apply mode switches until every event function of the current mode is >= 0.
    fn settle(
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
                None => return Ok(()),
                Some(i) => {
                    self.count_event(t)?;
                    self.apply(kinds[i], t, y, event);
                }
            }
        }
        Err(SimError::EventLoop { t, events: 64 })
    }

    /// Merge a segment's peaks and end position into the records.
    fn set_records(&mut self, peak_tension: f64, peak_deceleration: f64, x_end: f64) {
        self.rec.peak_rope_force = self.rec.peak_rope_force.max(peak_tension);
        self.rec.peak_deceleration = self.rec.peak_deceleration.max(peak_deceleration);
        if self.mode.phase == Phase::Braking {
            self.rec.max_position = self.rec.max_position.max(x_end);
        }
    }

    /// Peak rope force and peak deceleration over the pending segment up to the current time,
    /// given the state `y` at the current time.
    fn peaks_until_now(&self, sys: &Frozen, y: &[f64; NS]) -> (f64, f64) {
        let [tension, decel] = self.peaks;
        let pt = tension.until(self.t, sys.rope(y).tension);
        let pd = if self.mode.phase == Phase::Braking {
            decel.until(self.t, -sys.accelerations(self.t, y).0)
        } else {
            f64::NEG_INFINITY
        };
        (pt, pd)
    }

    /// Everything the model reports at the current time.
    pub fn outputs(&self) -> Outputs {
        self.outputs_at(&self.frozen(), &self.state_now())
    }

    /// The outputs for the state `y` at the current time (`sys`: the frozen system, shared by
    /// the reads of one report so that the rope geometry is computed once).
    fn outputs_at(&self, sys: &Frozen, y: &[f64; NS]) -> Outputs {
        let y = *y;
        let mut rec = self.rec;
        if self.pending && self.t > self.seg.t0 {
            let (pt, pd) = self.peaks_until_now(sys, &y);
            rec.peak_rope_force = rec.peak_rope_force.max(pt);
            if self.mode.phase == Phase::Braking {
                rec.peak_deceleration = rec.peak_deceleration.max(pd);
                rec.max_position = rec.max_position.max(y[X]);
            }
        }
        let rope = sys.rope(&y);
        let m = self.mode;
        let braking = m.phase == Phase::Braking;
        Outputs {
            time: self.t,
            braking_distance: if braking {
                rec.max_position.max(y[X]).max(0.0)
            } else {
                0.0
            },
            rope_force: rope.tension,
            peak_rope_force: rec.peak_rope_force,
            position: y[X],
            velocity: y[V],
            acceleration: sys.accelerations(self.t, &y).0,
            peak_deceleration: rec.peak_deceleration,
            payout: y[P],
            payout_speed: y[W],
            absorbed_energy: y[E_ABS],
            plate_temperature: y[THETA],
            arrest_time: rec.arrest_time,
            slipping: m.roller == Roller::Slipping,
            slack: matches!(m.rope, Rope::Slack | Rope::Broken),
            arrested: braking && m.car == Car::Stuck && m.roller == Roller::Stuck,
            exhausted: m.exhausted,
            broken: m.rope == Rope::Broken,
        }
    }

    /// Elastic stretch of one rope, delta = x - p + e0 \[m\] (a continuous state; the rope
    /// pulls while it is > 0 and the rope is intact).
    pub fn stretch(&self) -> f64 {
        self.state_now()[DELTA]
    }

    /// Time derivatives of the continuous outputs at the current time.
    pub fn rates(&self) -> Rates {
        self.rates_at(&self.frozen(), &self.state_now())
    }

    /// Outputs, energy account, rates and rope stretch at the current time, from one
    /// evaluation of the state.
    pub fn report(&self) -> Report {
        let y = self.state_now();
        let sys = self.frozen();
        Report {
            outputs: self.outputs_at(&sys, &y),
            energy: self.energy_at(&sys, &y),
            rates: self.rates_at(&sys, &y),
            stretch: y[DELTA],
        }
    }

    fn rates_at(&self, sys: &Frozen, y: &[f64; NS]) -> Rates {
        let mut dy = [0.0; NS];
        sys.rhs(self.t, y, &mut dy);
        // the braking distance grows while the car moves on past its farthest point (within
        // the pending piece the position rises monotonically while the velocity is positive)
        let advancing = self.mode.phase == Phase::Braking
            && dy[X] > 0.0
            && y[X] >= self.rec.max_position
            && y[X] > 0.0;
        Rates {
            velocity: dy[X],
            acceleration: dy[V],
            payout_speed: dy[P],
            payout_acceleration: dy[W],
            absorbed_power: dy[E_ABS],
            heating_rate: dy[THETA],
            braking_distance_rate: if advancing { dy[X] } else { 0.0 },
            stretch_rate: dy[DELTA],
            track_resistance_power: dy[W_TRACK],
            external_power: dy[W_EXT],
            rope_damping_power: dy[W_DAMP],
            neglected_terms_power: dy[W_NEGL],
        }
    }

    /// The energy balance at the current time.
    pub fn energy(&self) -> EnergyAccount {
        self.energy_at(&self.frozen(), &self.state_now())
    }

    fn energy_at(&self, sys: &Frozen, y: &[f64; NS]) -> EnergyAccount {
        let y = *y;
        let p = &self.params;
        let d = &self.d;
        let braking = self.mode.phase == Phase::Braking;
        let x_imp = if braking {
            self.rec.impact_position
        } else {
            y[X]
        };
        let mut gravity = d.m_car * d.g_sin * (x_imp - p.start_position);
        if braking {
            gravity += d.m_total * d.g_sin * (y[X] - x_imp);
        }
        EnergyAccount {
            initial_kinetic: 0.5 * d.m_car * p.initial_velocity * p.initial_velocity,
            initial_elastic: 0.5 * d.n * p.rope_stiffness() * d.offset * d.offset,
            gravity_work: gravity,
            external_work: y[W_EXT],
            track_resistance: y[W_TRACK],
            impact_loss: self.rec.impact_loss,
            absorber_work: y[E_ABS],
            rope_damping: y[W_DAMP],
            kinetic: sys.kinetic_energy(&y),
            rope_elastic: sys.elastic_energy(&y),
            event_losses: self.rec.event_losses,
            neglected_terms: y[W_NEGL],
        }
    }

    /// Apply one mode switch at time `t` to the state `y` (in place).
    fn apply(
        &mut self,
        ev: Event,
        t: f64,
        y: &mut [f64; NS],
        log: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) {
        let p = self.params;
        match ev {
            Event::Impact => {
                let v_before = y[V];
                let ke_before = self.frozen().kinetic_energy(y);
                y[V] = p.velocity_after_impact(v_before);
                y[DELTA] = y[X] - y[P] + p.rope_offset();
                self.mode.phase = Phase::Braking;
                // a car at rest is re-examined by `settle` through the release condition
                self.mode.car = match y[V] {
                    v if v > 0.0 => Car::Moving(Dir::Downhill),
                    v if v < 0.0 => Car::Moving(Dir::Uphill),
                    _ => Car::Stuck,
                };
                self.mode.roller = Roller::Stuck;
                self.mode.exhausted = p.rope_reserve <= 0.0;
                self.mode.rope = self.classify_rope(y);
                self.rec.impact_time = t;
                self.rec.impact_position = y[X];
                self.rec.impact_velocity = v_before;
                self.rec.max_position = y[X].max(0.0);
                self.rec.impact_loss = ke_before - self.frozen().kinetic_energy(y);
                log(format_args!(
                    "t = {t:.9} s: impact with the door at {v_before:.6} m/s; car and door move on at {:.6} m/s",
                    y[V]
                ));
            }
            Event::CarStop => {
                y[V] = 0.0;
                self.mode.car = Car::Stuck;
                let (force, limit) = self.frozen().car_holding(t, y);
                if force.abs() > limit {
                    self.mode.car = Car::Moving(Dir::of(force));
                }
                if self.mode.phase == Phase::Braking && self.rec.arrest_time == 0.0 {
                    self.rec.arrest_time = (t - self.rec.impact_time).max(f64::MIN_POSITIVE);
                    log(format_args!(
                        "t = {t:.9} s: first stop of the car, {:.6} m past the door",
                        y[X]
                    ));
                } else {
                    log(format_args!(
                        "t = {t:.9} s: car stops at x = {:.6} m ({})",
                        y[X],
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
                y[W] = 0.0;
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
                y[W] = 0.0;
                self.mode.exhausted = true;
                self.mode.roller = Roller::Stuck;
                self.rec.event_losses += ke_before - self.frozen().kinetic_energy(y);
                log(format_args!(
                    "t = {t:.9} s: rope reserve exhausted at pay-out {:.6} m; rope end anchored",
                    y[P]
                ));
            }
            Event::FadeOut => {
                self.mode.faded = true;
                log(format_args!(
                    "t = {t:.9} s: friction faded out at plate temperature {:.3} K",
                    y[THETA]
                ));
            }
            Event::RopeTaut
            | Event::RopeSlack
            | Event::ClampHighEnter
            | Event::ClampLowEnter
            | Event::ClampExit => {
                let old = self.mode.rope;
                self.mode.rope = self.classify_rope(y);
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
    /// into).
    fn classify_rope(&self, y: &[f64; NS]) -> Rope {
        if self.mode.rope == Rope::Broken {
            return Rope::Broken;
        }
        let r = self
            .frozen_with(Mode {
                rope: Rope::Taut,
                ..self.mode
            })
            .rope(y);
        if r.stretch > 0.0 || (r.stretch == 0.0 && y[V] - y[W] > 0.0) {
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

    // ------------------------------------------------------------------ Model Exchange view
    //
    // The same equations, modes and event handling, with the master's integrator in charge:
    // the master sets time and states, reads derivatives and event indicators, and calls
    // `me_event_update` when an indicator changes sign. The built-in integrator is not used.

    /// The continuous states at the current time (their count is [`NS`]).
    pub fn me_states(&self) -> [f64; NS] {
        self.state_now()
    }

    /// Nominal magnitudes of the continuous states.
    pub fn me_nominals(&self) -> [f64; NS] {
        let mut n = [1.0; NS];
        n[THETA] = self.params.ambient_temperature.max(1.0);
        for (a, &atol) in n[E_ABS..=W_NEGL]
            .iter_mut()
            .zip(&self.integ.atol[E_ABS..=W_NEGL])
        {
            *a = atol / self.integ.rtol;
        }
        n[DELTA] = self.integ.atol[DELTA] / self.integ.rtol;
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
    /// active switch (> 0 while its mode holds), 1 for the switches the current mode cannot make.
    pub fn me_event_indicators(&self) -> [f64; EVENT_INDICATORS] {
        let (kinds, n) = active_events(&self.mode, &self.params);
        let mut g = [0.0; MAX_EVENTS];
        self.frozen().events(self.t, &self.state_now(), &mut g);
        let mut z = [1.0; EVENT_INDICATORS];
        for (zi, kind) in z.iter_mut().zip(ALL_EVENTS) {
            if let Some(i) = kinds[..n].iter().position(|&k| k == kind) {
                // shifted up by a hair (helper "me", issue 5): a master's located root
                // (z <= 0) then has g < 0, so `settle` makes the switch, and z != 0 at a restart
                *zi = g[i] + 1e-10 * (1.0 + g[i].abs());
            }
        }
        z[ALL_EVENTS.len()] = self
            .frozen()
            .tension_rate(self.t, &self.state_now())
            .unwrap_or(1.0);
        z
    }

    /// Event iteration at the current time: apply every mode switch whose event function is
    /// negative (impact jump, stops, break-away, ...). Returns whether the continuous states
    /// changed (their new values are in `me_states`).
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
        *self = next;
        Ok(y.iter()
            .zip(&before)
            .any(|(a, b)| a.to_bits() != b.to_bits()))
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
            self.rec.max_position = self.rec.max_position.max(y[X]);
        }
    }

    /// Serialize the complete state (plain data, little-endian).
    pub fn to_bytes(&self, out: &mut Vec<u8>) {
        let mut w = Writer(out);
        let p = &self.params;
        w.f64s(&params_array(p));
        w.u64(p.absorber_count as u64);
        w.u64(p.friction_surfaces as u64);
        w.u8(mode_code(&self.mode));
        w.u8(rope_code(self.mode.rope));
        let it = &self.integ;
        w.f64(it.t);
        w.f64s(&it.y);
        w.f64s(&it.k1);
        w.f64(it.h);
        w.f64(it.rtol);
        w.f64s(&it.atol);
        w.f64(it.h_max);
        w.u64(it.stats.rhs_evaluations);
        w.u64(it.stats.accepted_steps);
        w.u64(it.stats.rejected_steps);
        w.u64(it.stats.events);
        w.u64(it.stats.closed_form_segments);
        match self.pending_segment() {
            None => w.u8(0),
            Some(s) => {
                // 1: a step with its dense output; 2: a closed-form segment (its flow follows
                // from the start and the mode)
                let closed = self.rocking.is_some();
                debug_assert!(closed || s.has_dense, "a resting step has its dense output");
                w.u8(if closed { 2 } else { 1 });
                w.f64(s.t0);
                w.f64(s.t1);
                w.f64s(&s.y0);
                w.f64s(&s.y1);
                w.f64s(&s.f0);
                w.f64s(&s.f1);
                if !closed {
                    w.f64(s.dense.t0);
                    w.f64(s.dense.h);
                    w.f64s(&s.dense.y0);
                    for r in &s.dense.r {
                        w.f64s(r);
                    }
                }
                w.u64(s.event.map_or(u64::MAX, |e| e as u64));
            }
        }
        w.f64(self.t);
        w.f64s(&[self.input.value, self.input.slope, self.input.since]);
        let r = &self.rec;
        w.f64s(&[
            r.peak_rope_force,
            r.peak_deceleration,
            r.max_position,
            r.impact_time,
            r.impact_position,
            r.impact_velocity,
            r.arrest_time,
            r.impact_loss,
            r.event_losses,
            r.last_event_time,
        ]);
        w.u64(r.burst as u64);
        w.u64(r.total_events);
    }

    /// Inverse of [`Arrest::to_bytes`]; refuses truncated or inconsistent bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Arrest, String> {
        let mut r = Reader::new(bytes);
        let pa: [f64; 23] = r.f64s()?;
        let absorber_count = u32::try_from(r.u64()?).map_err(|e| e.to_string())?;
        let friction_surfaces = u32::try_from(r.u64()?).map_err(|e| e.to_string())?;
        let params = params_from_array(&pa, absorber_count, friction_surfaces);
        let mode_c = r.u8()?;
        let rope_c = r.u8()?;
        let mode = mode_from_codes(mode_c, rope_c).ok_or("snapshot has an unknown mode code")?;
        // Rebuild the derived constants through the constructor (validates the parameters).
        let mut run = Arrest::new(params, Arrest::DEFAULT_TOLERANCE).map_err(|e| e.to_string())?;
        run.mode = mode;
        let it = &mut run.integ;
        it.t = r.f64()?;
        it.y = r.f64s()?;
        it.k1 = r.f64s()?;
        it.h = r.f64()?;
        it.rtol = r.f64()?;
        it.atol = r.f64s()?;
        it.h_max = r.f64()?;
        it.stats = Stats {
            rhs_evaluations: r.u64()?,
            accepted_steps: r.u64()?,
            rejected_steps: r.u64()?,
            events: r.u64()?,
            closed_form_segments: r.u64()?,
        };
        run.integ.forget();
        let tag = r.u8()?;
        run.pending = match tag {
            0 => false,
            1 | 2 => {
                let seg = &mut run.seg;
                seg.t0 = r.f64()?;
                seg.t1 = r.f64()?;
                seg.y0 = r.f64s()?;
                seg.y1 = r.f64s()?;
                seg.f0 = r.f64s()?;
                seg.f1 = r.f64s()?;
                seg.has_dense = tag == 1;
                if seg.has_dense {
                    seg.dense.t0 = r.f64()?;
                    seg.dense.h = r.f64()?;
                    seg.dense.y0 = r.f64s()?;
                    for row in seg.dense.r.iter_mut() {
                        *row = r.f64s()?;
                    }
                }
                let ev = r.u64()?;
                seg.event = if ev == u64::MAX {
                    None
                } else {
                    let (_, n) = active_events(&mode, &params);
                    if ev as usize >= n {
                        return Err("snapshot names an event the mode does not have".into());
                    }
                    Some(ev as usize)
                };
                true
            }
            _ => return Err("snapshot has a bad segment tag".into()),
        };
        run.t = r.f64()?;
        let [value, slope, since] = r.f64s()?;
        run.input = Input {
            value,
            slope,
            since,
        };
        let rv: [f64; 10] = r.f64s()?;
        run.rec = Records {
            peak_rope_force: rv[0],
            peak_deceleration: rv[1],
            max_position: rv[2],
            impact_time: rv[3],
            impact_position: rv[4],
            impact_velocity: rv[5],
            arrest_time: rv[6],
            impact_loss: rv[7],
            event_losses: rv[8],
            last_event_time: rv[9],
            burst: u32::try_from(r.u64()?).map_err(|e| e.to_string())?,
            total_events: r.u64()?,
        };
        r.finish()?;
        if tag == 2 {
            let flow = Rocking::new(&frozen!(run), run.seg.t0, &run.seg.y0);
            if flow.is_none() {
                return Err("snapshot has a closed-form segment its mode does not allow".into());
            }
            run.rocking = flow;
        }
        if run.pending {
            run.peaks = segment_peaks(
                &frozen!(run),
                &mut run.integ,
                &mut run.seg,
                run.rocking.as_ref(),
                [run.rec.peak_rope_force, run.rec.peak_deceleration],
                None,
            )
            .0;
        }
        Ok(run)
    }
}

fn params_array(p: &Params) -> [f64; 23] {
    [
        p.mass,
        p.initial_velocity,
        p.start_position,
        p.shaft_angle_deg,
        p.travel_resistance,
        p.gravity,
        p.door_mass,
        p.roller_radius,
        p.roller_inertia,
        p.friction_coefficient,
        p.static_friction_ratio,
        p.friction_radius,
        p.spring_preload,
        p.heat_capacity,
        p.ambient_temperature,
        p.friction_fade,
        p.rope_preload,
        p.rope_axial_stiffness,
        p.rope_free_length,
        p.rope_damping,
        p.rope_linear_density,
        p.rope_reserve,
        p.rope_breaking_force,
    ]
}

fn params_from_array(a: &[f64; 23], absorber_count: u32, friction_surfaces: u32) -> Params {
    Params {
        mass: a[0],
        initial_velocity: a[1],
        start_position: a[2],
        shaft_angle_deg: a[3],
        travel_resistance: a[4],
        gravity: a[5],
        door_mass: a[6],
        absorber_count,
        roller_radius: a[7],
        roller_inertia: a[8],
        friction_surfaces,
        friction_coefficient: a[9],
        static_friction_ratio: a[10],
        friction_radius: a[11],
        spring_preload: a[12],
        heat_capacity: a[13],
        ambient_temperature: a[14],
        friction_fade: a[15],
        rope_preload: a[16],
        rope_axial_stiffness: a[17],
        rope_free_length: a[18],
        rope_damping: a[19],
        rope_linear_density: a[20],
        rope_reserve: a[21],
        rope_breaking_force: a[22],
    }
}

fn mode_code(m: &Mode) -> u8 {
    let phase = (m.phase == Phase::Braking) as u8;
    let car = match m.car {
        Car::Moving(Dir::Downhill) => 0,
        Car::Moving(Dir::Uphill) => 1,
        Car::Stuck => 2,
    };
    let roller = (m.roller == Roller::Slipping) as u8;
    phase | car << 1 | roller << 3 | (m.exhausted as u8) << 4 | (m.faded as u8) << 5
}

fn rope_code(r: Rope) -> u8 {
    match r {
        Rope::Slack => 0,
        Rope::Taut => 1,
        Rope::ClampHigh => 2,
        Rope::ClampLow => 3,
        Rope::Broken => 4,
    }
}

fn mode_from_codes(c: u8, rope: u8) -> Option<Mode> {
    if c >> 6 != 0 {
        return None;
    }
    Some(Mode {
        phase: if c & 1 == 1 {
            Phase::Braking
        } else {
            Phase::Approach
        },
        car: match (c >> 1) & 3 {
            0 => Car::Moving(Dir::Downhill),
            1 => Car::Moving(Dir::Uphill),
            2 => Car::Stuck,
            _ => return None,
        },
        roller: if (c >> 3) & 1 == 1 {
            Roller::Slipping
        } else {
            Roller::Stuck
        },
        exhausted: (c >> 4) & 1 == 1,
        faded: (c >> 5) & 1 == 1,
        rope: match rope {
            0 => Rope::Slack,
            1 => Rope::Taut,
            2 => Rope::ClampHigh,
            3 => Rope::ClampLow,
            4 => Rope::Broken,
            _ => return None,
        },
    })
}

/// The event functions active in `mode`, in priority order (the first negative one is handled
/// first when several switch at the same instant).
fn active_events(mode: &Mode, p: &Params) -> ([Event; MAX_EVENTS], usize) {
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

/// The peaks of the rope force (index 0) and of the deceleration (index 1, while braking) over
/// a new pending segment, from their values and time derivatives at the segment's ends (free:
/// the states and derivatives there are known). Within a step resolved by the error control
/// a quantity has at most one interior extremum; an interior maximum exists where the
/// derivative falls from > 0 to < 0, and it is located on the dense output (built for it) only
/// when the cubic Hermite interpolant of the ends says it can come near the record (within
/// 10 %, several times the interpolant's error at these step sizes); a lower peak cannot
/// change the record. `start` gives the start values when the segment continues the last
/// one; the end values are returned for the next.
fn segment_peaks(
    sys: &Frozen,
    integ: &mut Integrator<NS>,
    seg: &mut Segment<NS>,
    rocking: Option<&Rocking>,
    records: [f64; 2],
    start: Option<[(f64, f64); 2]>,
) -> ([Peak; 2], [(f64, f64); 2]) {
    let q0 = start.unwrap_or_else(|| sys.peak_quantities(seg.t0, &seg.y0, &seg.f0));
    let q1 = sys.peak_quantities(seg.t1, &seg.y1, &seg.f1);
    let tracked = if sys.mode.phase == Phase::Braking {
        2
    } else {
        1
    };
    let mut peaks = [Peak::NONE; 2];
    for j in 0..tracked {
        let ((a, da), (b, db)) = (q0[j], q1[j]);
        let (mut max, mut at) = if b > a { (b, seg.t1) } else { (a, seg.t0) };
        let h = seg.t1 - seg.t0;
        if da > 0.0 && db < 0.0 && h > 0.0 {
            let estimate = hermite_max(a, da * h, b, db * h);
            if estimate >= records[j] - 0.1 * records[j].abs() {
                let (tm, qm) = match rocking {
                    Some(r) => interior_max(sys, seg.t0, seg.t1, |t| r.state(t), j, da, db),
                    None => {
                        if !seg.has_dense {
                            integ.dense_output(sys, seg);
                        }
                        let dense = &seg.dense;
                        let mut y = [0.0; NS];
                        let state = |t| {
                            dense.eval(t, &mut y);
                            y
                        };
                        interior_max(sys, seg.t0, seg.t1, state, j, da, db)
                    }
                };
                if qm > max {
                    (max, at) = (qm, tm);
                }
            }
        }
        peaks[j] = Peak { start: a, at, max };
    }
    (peaks, q1)
}

/// Largest value on s in [0, 1] of the cubic Hermite interpolant with values a, b and
/// derivatives (per unit s) m0 > 0 > m1 at the ends.
fn hermite_max(a: f64, m0: f64, b: f64, m1: f64) -> f64 {
    let p = |s: f64| {
        let s2 = s * s;
        let s3 = s2 * s;
        (2.0 * s3 - 3.0 * s2 + 1.0) * a
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * b
            + (s3 - s2) * m1
    };
    // p'(s) = A s^2 + B s + m0 falls from m0 > 0 to m1 < 0: one root in (0, 1)
    let ca = 6.0 * a + 3.0 * m0 - 6.0 * b + 3.0 * m1;
    let cb = -6.0 * a - 4.0 * m0 + 6.0 * b - 2.0 * m1;
    let disc = (cb * cb - 4.0 * ca * m0).max(0.0);
    let q = -0.5 * (cb + disc.sqrt().copysign(cb));
    let roots = [
        if ca != 0.0 { q / ca } else { f64::NAN },
        if q != 0.0 { m0 / q } else { f64::NAN },
    ];
    let mut best = a.max(b);
    for s in roots {
        if (0.0..=1.0).contains(&s) {
            best = best.max(p(s));
        }
    }
    best
}

/// The interior maximum of peak quantity `j` on [t0, t1] (the states from `state`), where its
/// derivative falls from `da` > 0 at t0 to `db` < 0 at t1: the root of the derivative, and the
/// value there.
fn interior_max(
    sys: &Frozen,
    t0: f64,
    t1: f64,
    mut state: impl FnMut(f64) -> [f64; NS],
    j: usize,
    da: f64,
    db: f64,
) -> (f64, f64) {
    let mut quantity = |t: f64| {
        let y = state(t);
        let mut f = [0.0; NS];
        sys.rhs(t, &y, &mut f);
        sys.peak_quantities(t, &y, &f)[j]
    };
    let tm = bracketed_root(|t| quantity(t).1, t0, t1, da, db);
    (tm, quantity(tm).0)
}

impl Frozen<'_> {
    /// The rope geometry at pay-out `payout` (cached for the step's pay-out).
    #[inline(always)]
    fn span(&self, payout: f64) -> Span {
        let last = self.span.get();
        if payout.to_bits() == last.p.to_bits() {
            last
        } else {
            let span = Span::of(self.p, self.d, &self.mode, payout);
            self.span.set(span);
            span
        }
    }

    #[inline(always)]
    fn rope(&self, y: &[f64; NS]) -> RopeState {
        let p = self.p;
        let span = self.span(y[P]);
        let stiffness = span.stiffness;
        let stretch = y[DELTA];
        // (EA delta) / l: the product is formed while the division runs
        let elastic = (p.rope_axial_stiffness * stretch) * span.inv_length;
        let relative = p.rope_damping * (y[V] - y[W]);
        let (tension, damping) = match (self.mode.phase, self.mode.rope) {
            // Before the impact the ropes hold the door at their pretension.
            (Phase::Approach, _) => (p.rope_preload, 0.0),
            (_, Rope::Slack) | (_, Rope::Broken) => (0.0, 0.0),
            (_, Rope::Taut) => (elastic + relative, relative),
            (_, Rope::ClampHigh) => (2.0 * elastic, elastic),
            (_, Rope::ClampLow) => (0.0, -elastic),
        };
        RopeState {
            tension,
            elastic,
            damping,
            stretch,
            stiffness,
            inv_length: span.inv_length,
            span_mass: span.span_mass,
            mc: span.mc,
            mr: span.mr,
            mcr: span.mcr,
            inv_mass: span.inv_mass,
            relative,
        }
    }

    /// Kinetic braking force of one absorber at the current plate temperature.
    #[inline(always)]
    fn kinetic_friction(&self, y: &[f64; NS]) -> f64 {
        if self.mode.faded {
            return 0.0;
        }
        if self.p.friction_fade == 0.0 {
            // no fade: the plate temperature is not read (the stages do not compute it)
            return self.d.brake_force;
        }
        let fade = 1.0 - self.p.friction_fade * (y[THETA] - self.p.ambient_temperature);
        self.d.brake_force * fade
    }

    fn breakaway_force(&self, y: &[f64; NS]) -> f64 {
        self.p.static_friction_ratio * self.kinetic_friction(y)
    }

    /// Track resistance force on the moving car (N, along the incline).
    #[inline(always)]
    fn track_force(&self, dir: Dir) -> f64 {
        let mass = self.car_mass();
        -self.p.travel_resistance * mass * self.d.g_cos * dir.sign()
    }

    fn car_mass(&self) -> f64 {
        match self.mode.phase {
            Phase::Approach => self.d.m_car,
            Phase::Braking => self.d.m_total,
        }
    }

    /// Car and roller accelerations (v', w') in the frozen mode.
    fn accelerations(&self, t: f64, y: &[f64; NS]) -> (f64, f64) {
        let d = self.d;
        if self.mode.phase == Phase::Approach {
            return match self.mode.car {
                Car::Moving(dir) => {
                    let drive = d.m_car * d.g_sin + self.input.at(t);
                    ((drive + self.track_force(dir)) / d.m_car, 0.0)
                }
                Car::Stuck => (0.0, 0.0),
            };
        }
        self.braking_accelerations(self.input.at(t), &self.rope(y), self.kinetic_friction(y))
    }

    /// (v', w') while braking, given the external force, the rope and the kinetic friction of
    /// one absorber.
    #[inline(always)]
    fn braking_accelerations(&self, force: f64, rope: &RopeState, friction: f64) -> (f64, f64) {
        let d = self.d;
        let n = d.n;
        let drive = d.m_total * d.g_sin + force;
        match (self.mode.car, self.mode.roller) {
            (Car::Moving(dir), Roller::Slipping) => {
                // M (v', w') = (F - n T, n (T - F_k)), F = drive + track; the rope force comes
                // last (through the division by the rope length), so each numerator is
                // written as c0 + c1 T with c0, c1 formed meanwhile
                let (mc, mr, mcr) = (rope.mc, rope.mr, rope.mcr);
                let f = drive + self.track_force(dir);
                let nf = n * friction;
                let car = (mr * f + mcr * nf) - ((mr + mcr) * n) * rope.tension;
                let rollers = ((mc + mcr) * n) * rope.tension - (mc * nf + mcr * f);
                (car * rope.inv_mass, rollers * rope.inv_mass)
            }
            (Car::Moving(dir), Roller::Stuck) => (
                (drive + self.track_force(dir) - n * rope.tension) * rope.inv_mass,
                0.0,
            ),
            (Car::Stuck, Roller::Slipping) => (0.0, n * (rope.tension - friction) * rope.inv_mass),
            (Car::Stuck, Roller::Stuck) => (0.0, 0.0),
        }
    }

    /// dT/dt of one rope in the frozen mode, where the rope carries tension (None elsewhere).
    fn tension_rate(&self, t: f64, y: &[f64; NS]) -> Option<f64> {
        if self.mode.phase != Phase::Braking
            || !matches!(self.mode.rope, Rope::Taut | Rope::ClampHigh)
        {
            return None;
        }
        let mut f = [0.0; NS];
        self.rhs(t, y, &mut f);
        Some(self.peak_quantities(t, y, &f)[0].1)
    }

    /// The rope force of one rope and the car's deceleration, each with its time derivative,
    /// at (t, y) with y' = f (the right-hand side there). The deceleration is meaningful while
    /// braking; its derivative comes from differentiating the mass-matrix equation
    /// M(p) (v', w') = F(t, y): M (v'', w'') = F' - M' (v', w').
    fn peak_quantities(&self, _t: f64, y: &[f64; NS], f: &[f64; NS]) -> [(f64, f64); 2] {
        let p = self.p;
        let rope = self.rope(y);
        if self.mode.phase == Phase::Approach {
            return [(rope.tension, 0.0), (-f[V], 0.0)];
        }
        // f[X], f[P] are the car's and the rollers' velocities in the mode (0 when held)
        let length = p.rope_free_length + y[P];
        let elastic_rate = rope.stiffness * f[DELTA]
            - rope.stretch * p.rope_axial_stiffness * f[P] / (length * length);
        let tension_rate = match self.mode.rope {
            Rope::Taut => elastic_rate + p.rope_damping * (f[V] - f[W]),
            Rope::ClampHigh => 2.0 * elastic_rate,
            _ => 0.0,
        };
        let d = self.d;
        let n = d.n;
        let slope = self.input.slope;
        let jerk = match (self.mode.car, self.mode.roller) {
            (Car::Stuck, _) => 0.0,
            (Car::Moving(_), Roller::Stuck) => {
                // rope.inv_mass = 1 / m_c in this mode
                (slope - n * tension_rate) * rope.inv_mass
            }
            (Car::Moving(_), Roller::Slipping) => {
                let (mr, mcr) = (rope.mr, rope.mcr);
                // dF_k/dt = dF_k/dtheta theta'
                let friction_rate = if self.mode.faded {
                    0.0
                } else {
                    -d.brake_force * p.friction_fade * f[THETA]
                };
                let rho = if self.mode.rope == Rope::Broken {
                    0.0
                } else {
                    p.rope_linear_density
                };
                // dM/dt = dM/dp w: d(mc) = n rho w / 3, d(mcr) = n rho w / 6, d(mr) = n rho w / 3
                let dm = n * rho * f[P];
                let r1 = slope - n * tension_rate - (dm * THIRD * f[V] + dm * SIXTH * f[W]);
                let r2 =
                    n * (tension_rate - friction_rate) - (dm * SIXTH * f[V] + dm * THIRD * f[W]);
                // rope.inv_mass = 1 / det M in this mode
                (mr * r1 - mcr * r2) * rope.inv_mass
            }
        };
        [(rope.tension, tension_rate), (-f[V], -jerk)]
    }

    /// Holding force of one stuck roller, H = T − (m_r/6) v' (`rope`: the rope at `y`).
    fn holding_force(&self, t: f64, y: &[f64; NS], rope: &RopeState) -> f64 {
        let (a, _) = self.braking_accelerations(self.input.at(t), rope, self.kinetic_friction(y));
        rope.tension - rope.span_mass * SIXTH * a
    }

    /// For a car at rest: the force the track must hold (downhill positive, without track
    /// resistance) and the stiction limit f M g cos α.
    fn car_holding(&self, t: f64, y: &[f64; NS]) -> (f64, f64) {
        let d = self.d;
        let mass = self.car_mass();
        let limit = self.p.travel_resistance * mass * d.g_cos;
        let mut force = mass * d.g_sin + self.input.at(t);
        if self.mode.phase == Phase::Braking {
            let held = Frozen {
                mode: Mode {
                    car: Car::Stuck,
                    ..self.mode
                },
                span: Cell::new(Span::NONE),
                ..*self
            };
            let rope = self.rope(y);
            let (_, w_acc) = held.accelerations(t, y);
            force -= d.n * rope.tension + d.n * rope.span_mass * SIXTH * w_acc;
        }
        (force, limit)
    }

    fn kinetic_energy(&self, y: &[f64; NS]) -> f64 {
        let (v, w) = (y[V], y[W]);
        match self.mode.phase {
            Phase::Approach => 0.5 * self.d.m_car * v * v,
            Phase::Braking => {
                let n = self.d.n;
                let mr = self.rope(y).span_mass;
                0.5 * self.d.m_total * v * v
                    + n * 0.5 * self.d.roller_mass * w * w
                    + n * mr * SIXTH * (v * v + v * w + w * w)
            }
        }
    }

    fn elastic_energy(&self, y: &[f64; NS]) -> f64 {
        match (self.mode.phase, self.mode.rope) {
            // before the impact the ropes keep their pretension
            (Phase::Approach, _) => {
                0.5 * self.d.n * self.p.rope_stiffness() * self.d.offset * self.d.offset
            }
            (Phase::Braking, Rope::Taut | Rope::ClampHigh | Rope::ClampLow) => {
                let r = self.rope(y);
                0.5 * self.d.n * r.stiffness * r.stretch * r.stretch
            }
            _ => 0.0,
        }
    }
}

impl System<NS> for Frozen<'_> {
    const DYNAMIC: usize = DYNAMIC;

    /// V, P, W, DELTA, and THETA where the friction fades with it.
    fn stage_components(&self) -> usize {
        if self.p.friction_fade == 0.0 {
            THETA
        } else {
            X
        }
    }

    fn rhs(&self, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) {
        self.derivatives::<true>(t, y, dy)
    }

    fn rhs_dynamic(&self, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) {
        self.derivatives::<false>(t, y, dy)
    }

    fn events(&self, t: f64, y: &[f64; NS], g: &mut [f64; MAX_EVENTS]) -> usize {
        let (kinds, n) = active_events(&self.mode, self.p);
        let rope = self.rope(y);
        for i in 0..n {
            g[i] = self.event_value(kinds[i], t, y, &rope);
        }
        n
    }

    fn event(&self, i: usize, t: f64, y: &[f64; NS]) -> f64 {
        let (kinds, _) = active_events(&self.mode, self.p);
        self.event_value(kinds[i], t, y, &self.rope(y))
    }
}

impl Frozen<'_> {
    /// The right-hand side; with `QUADRATURES` false only the dynamic components.
    #[inline(always)]
    fn derivatives<const QUADRATURES: bool>(&self, t: f64, y: &[f64; NS], dy: &mut [f64; NS]) {
        let d = self.d;
        let force = self.input.at(t);
        if self.mode.phase == Phase::Approach {
            *dy = [0.0; NS];
            if let Car::Moving(dir) = self.mode.car {
                let v = y[V];
                let track = self.track_force(dir);
                dy[X] = v;
                dy[V] = (d.m_car * d.g_sin + force + track) / d.m_car;
                dy[W_TRACK] = -track * v;
                dy[W_EXT] = force * v;
            }
            return;
        }
        let p = self.p;
        let n = d.n;
        let rope = self.rope(y);
        let friction = self.kinetic_friction(y);
        let (a, b) = self.braking_accelerations(force, &rope, friction);
        let v = match self.mode.car {
            Car::Moving(_) => y[V],
            Car::Stuck => 0.0,
        };
        let w = match self.mode.roller {
            Roller::Slipping => y[W],
            Roller::Stuck => 0.0,
        };
        dy[X] = v;
        dy[V] = a;
        dy[P] = w;
        dy[W] = b;
        dy[THETA] = friction * w * d.inv_heat_capacity;
        dy[DELTA] = v - w;
        if !QUADRATURES {
            return;
        }
        dy[E_ABS] = n * friction * w;
        dy[W_TRACK] = match self.mode.car {
            Car::Moving(dir) => -self.track_force(dir) * v,
            Car::Stuck => 0.0,
        };
        dy[W_EXT] = force * v;
        dy[W_DAMP] = n * rope.damping * (v - w);
        // the neglected dl/dp terms exist while the rollers turn
        dy[W_NEGL] = if w == 0.0 {
            0.0
        } else {
            let p_stiffness = match self.mode.rope {
                Rope::Taut | Rope::ClampHigh | Rope::ClampLow => {
                    0.5 * n * rope.stretch * rope.stretch * rope.stiffness * rope.inv_length * w
                }
                _ => 0.0,
            };
            let rho = if self.mode.rope == Rope::Broken {
                0.0
            } else {
                p.rope_linear_density
            };
            p_stiffness - n * rho * w * (v * v + v * w + w * w) * SIXTH
        };
    }

    /// The event function of switch `kind` (>= 0 while the mode holds).
    fn event_value(&self, kind: Event, t: f64, y: &[f64; NS], r: &RopeState) -> f64 {
        match kind {
            Event::Impact => -y[X],
            Event::CarStop => match self.mode.car {
                Car::Moving(dir) => dir.sign() * y[V],
                Car::Stuck => 0.0,
            },
            Event::CarRelease => {
                let (force, limit) = self.car_holding(t, y);
                limit - force.abs()
            }
            Event::RollerStop => y[W],
            Event::BreakAway => self.breakaway_force(y) - self.holding_force(t, y, r),
            Event::RopeBreak => self.p.rope_breaking_force - r.tension,
            Event::RopeReserve => self.p.rope_reserve - y[P],
            Event::RopeTaut => -r.stretch,
            Event::RopeSlack => r.stretch,
            Event::ClampHighEnter => r.elastic - r.relative,
            Event::ClampLowEnter => r.elastic + r.relative,
            Event::ClampExit => match self.mode.rope {
                Rope::ClampHigh => r.relative - r.elastic,
                _ => -r.elastic - r.relative,
            },
            Event::FadeOut => 1.0 - self.p.friction_fade * (y[THETA] - self.p.ambient_temperature),
        }
    }
}

#[cfg(test)]
mod internal_tests {
    use super::*;

    /// The integrator's stages compute only the components the right-hand side reads
    /// (`stage_components`), and the event functions see only `DYNAMIC`: poisoning the others
    /// must change nothing there, in every mode a run passes through.
    #[test]
    fn the_right_hand_side_and_events_read_only_what_the_stages_compute() {
        for fade in [0.0, 2e-4] {
            let p = Params {
                friction_fade: fade,
                ..Params::default()
            };
            let mut run = Arrest::new(p, Arrest::DEFAULT_TOLERANCE).unwrap();
            let mut modes = vec![];
            for k in 1..=300 {
                run.advance_to(k as f64 * 0.01, &mut |_| {}).unwrap();
                let sys = run.frozen();
                let y = run.state_now();
                let reads = sys.stage_components();
                assert_eq!(reads, if fade == 0.0 { THETA } else { X });
                let mut poisoned = y;
                for v in &mut poisoned[reads..] {
                    *v = f64::NAN;
                }
                let (mut f, mut g) = ([0.0; NS], [0.0; NS]);
                sys.rhs(run.t, &y, &mut f);
                sys.rhs_dynamic(run.t, &poisoned, &mut g);
                assert_eq!(f[..reads], g[..reads], "{:?}", run.mode);
                let mut poisoned = y;
                for v in &mut poisoned[DYNAMIC..] {
                    *v = f64::NAN;
                }
                sys.rhs(run.t, &poisoned, &mut g);
                assert_eq!(f[..DYNAMIC], g[..DYNAMIC], "{:?}", run.mode);
                let (mut e, mut h) = ([0.0; MAX_EVENTS], [0.0; MAX_EVENTS]);
                let n = sys.events(run.t, &y, &mut e);
                assert_eq!(sys.events(run.t, &poisoned, &mut h), n);
                assert_eq!(e[..n], h[..n], "{:?}", run.mode);
                for (i, &ei) in e[..n].iter().enumerate() {
                    assert_eq!(sys.event(i, run.t, &poisoned), ei);
                }
                if !modes.contains(&run.mode) {
                    modes.push(run.mode);
                }
            }
            assert!(modes.len() >= 4, "{modes:?}");
        }
    }

    /// The rates of the peak quantities are their time derivatives along the solution
    /// (central differences of the run; their error is of the order h^2 / 6 times the third
    /// derivative).
    #[test]
    fn peak_rates_are_the_time_derivatives() {
        let q = |run: &Arrest| {
            let y = run.state_now();
            let mut f = [0.0; NS];
            run.frozen().rhs(run.t, &y, &mut f);
            run.frozen().peak_quantities(run.t, &y, &f)
        };
        let h = 1e-6;
        for t in [0.3, 1.2] {
            let mut before = Arrest::new(Params::default(), 1e-12).unwrap();
            before.advance_to(t - h, &mut |_| {}).unwrap();
            let mut now = before.clone();
            now.advance_to(t, &mut |_| {}).unwrap();
            let mut after = now.clone();
            after.advance_to(t + h, &mut |_| {}).unwrap();
            assert!(
                before.mode == now.mode && after.mode == now.mode,
                "no event within"
            );
            let (q0, q1, q2) = (q(&before), q(&now), q(&after));
            for j in 0..2 {
                let fd = (q2[j].0 - q0[j].0) / (2.0 * h);
                let scale = q1[j].1.abs().max(1.0);
                assert!(
                    (fd - q1[j].1).abs() < 1e-5 * scale,
                    "{t} s, quantity {j}: {fd} vs {} ({:?})",
                    q1[j].1,
                    now.mode
                );
            }
        }
    }

    /// The rocking motion after the first stop is computed in closed form; stepping it with the
    /// integrator instead (tight tolerance) must give the same run.
    #[test]
    fn the_rocking_motion_in_closed_form_agrees_with_the_integrator() {
        for (mass, velocity) in [(3000.0, 5.0), (1000.0, 3.0), (5000.0, 7.0), (2000.0, 6.0)] {
            let p = Params {
                mass,
                initial_velocity: velocity,
                ..Params::default()
            };
            let run = |closed: bool| {
                let mut a = Arrest::new(p, 1e-12).unwrap();
                a.closed_form = closed;
                let mut states = vec![];
                for k in 1..=1000 {
                    a.advance_to(k as f64 * 0.004, &mut |_| {}).unwrap();
                    states.push(a.state_now());
                }
                a.advance_to(10.0, &mut |_| {}).unwrap();
                (a, states)
            };
            let (exact, se) = run(true);
            let (stepped, ss) = run(false);
            assert!(
                exact.stats().closed_form_segments > 3,
                "{:?}",
                exact.stats()
            );
            assert_eq!(stepped.stats().closed_form_segments, 0);
            assert_eq!(exact.stats().events, stepped.stats().events);
            let (oe, os) = (exact.outputs(), stepped.outputs());
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            assert!(
                rel(oe.braking_distance, os.braking_distance) < 1e-11,
                "{oe:?}\n{os:?}"
            );
            assert!((oe.arrest_time - os.arrest_time).abs() < 1e-11);
            assert!(rel(oe.peak_rope_force, os.peak_rope_force) < 1e-10);
            assert!(rel(oe.peak_deceleration, os.peak_deceleration) < 1e-10);
            assert!((oe.position - os.position).abs() < 1e-10, "{oe:?}\n{os:?}");
            let (ee, es) = (exact.energy(), stepped.energy());
            for (a, b) in [
                (ee.rope_damping, es.rope_damping),
                (ee.track_resistance, es.track_resistance),
                (ee.absorber_work, es.absorber_work),
                (ee.rope_elastic, es.rope_elastic),
            ] {
                assert!((a - b).abs() < 1e-8 * ee.input(), "{ee:?}\n{es:?}");
            }
            assert!(ee.residual().abs() < 1e-9 * ee.input(), "{ee:?}");
            // and along the way, every 4 ms
            for (k, (a, b)) in se.iter().zip(&ss).enumerate() {
                for i in [V, P, W, DELTA, X] {
                    assert!(
                        (a[i] - b[i]).abs() < 1e-9,
                        "{} s, state {i}: {a:?} vs {b:?}",
                        (k + 1) as f64 * 0.004
                    );
                }
                assert!((a[W_DAMP] - b[W_DAMP]).abs() < 1e-8 * ee.input());
            }
        }
    }

    /// A run saved inside a closed-form segment restores and continues bit for bit.
    #[test]
    fn a_run_saved_inside_a_closed_form_segment_continues_bit_for_bit() {
        let mut a = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
        a.advance_to(1.5, &mut |_| {}).unwrap();
        assert!(
            a.pending && a.rocking.is_some(),
            "1.5 s lies in the rocking motion"
        );
        let mut bytes = vec![];
        a.to_bytes(&mut bytes);
        let mut restored = Arrest::from_bytes(&bytes).unwrap();
        assert_eq!(restored, a);
        assert_eq!(restored.rocking, a.rocking);
        assert_eq!(restored.outputs(), a.outputs());
        a.advance_to(4.0, &mut |_| {}).unwrap();
        restored.advance_to(4.0, &mut |_| {}).unwrap();
        assert_eq!(restored.outputs(), a.outputs());
        assert_eq!(restored.energy(), a.energy());
    }

    #[test]
    fn hermite_max_matches_a_brute_force_search() {
        for (a, m0, b, m1) in [
            (0.0, 1.0, 0.0, -1.0),
            (1.0, 0.3, 2.0, -5.0),
            (-3.0, 10.0, 1.0, -0.01),
            (5.0, 1e-9, 5.0, -1e-9),
        ] {
            let p = |s: f64| {
                let (s2, s3) = (s * s, s * s * s);
                (2.0 * s3 - 3.0 * s2 + 1.0) * a
                    + (s3 - 2.0 * s2 + s) * m0
                    + (-2.0 * s3 + 3.0 * s2) * b
                    + (s3 - s2) * m1
            };
            let brute = (0..=100_000)
                .map(|k| p(k as f64 / 1e5))
                .fold(f64::NEG_INFINITY, f64::max);
            let got = hermite_max(a, m0, b, m1);
            assert!(
                got >= brute - 1e-12 && got - brute < 1e-9,
                "{got} vs {brute}"
            );
        }
    }
}
