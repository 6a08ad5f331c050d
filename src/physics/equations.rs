//! The equations of one frozen mode: [`Frozen`], the system the integrator sees (the model in
//! one discrete mode with a given input), with the constants derived from the parameters, the
//! rope geometry that depends on the pay-out alone, the rope force, friction and track forces,
//! the accelerations of car and rollers, the energies, and the right-hand side.

use super::arrest::{Arrest, Input};
use super::events::active_events;
use super::modes::{Car, Dir, Mode, Phase, Roller, Rope};
use super::params::Params;
use super::state::*;
use crate::solver::{System, MAX_EVENTS};
use std::cell::Cell;

/// Constants derived once from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Derived {
    pub(super) n: f64,
    pub(super) m_car: f64,
    pub(super) m_total: f64,
    pub(super) g_sin: f64,
    pub(super) g_cos: f64,
    pub(super) roller_mass: f64, // J / r^2
    pub(super) brake_force: f64, // F_k at ambient
    pub(super) inv_heat_capacity: f64,
    /// n rho / 3: the span mass's share of m_c and m_r per metre of rope.
    pub(super) span_third: f64,
    pub(super) offset: f64, // e0
}

/// Quantities of the rope at one state.
#[derive(Clone, Copy, Debug)]
pub(super) struct RopeState {
    /// Tension of one rope.
    pub(super) tension: f64,
    /// Elastic part f_c = k delta (may be negative when slack).
    pub(super) elastic: f64,
    /// Damping part of the tension (T - f_c when stretched, 0 otherwise).
    pub(super) damping: f64,
    /// Stretch delta = x - p + e0.
    pub(super) stretch: f64,
    /// Span stiffness k = EA / l.
    pub(super) stiffness: f64,
    /// 1 / l.
    pub(super) inv_length: f64,
    /// See [`Span`].
    pub(super) mc: f64,
    pub(super) mr: f64,
    pub(super) mcr: f64,
    pub(super) inv_mass: f64,
    /// Span mass m_r = rho l (0 when broken).
    pub(super) span_mass: f64,
    /// c (v - w).
    pub(super) relative: f64,
}

/// The system seen by the integrator: the model frozen in one mode with a given input.
#[derive(Clone)]
pub(super) struct Frozen<'a> {
    pub(super) p: &'a Params,
    pub(super) d: &'a Derived,
    pub(super) mode: Mode,
    pub(super) input: Input,
    /// The rope geometry at the last pay-out asked for, in this mode: while the rollers stand
    /// still every stage of a step has the same pay-out, and the event functions and peaks at
    /// a step's end read the geometry its last stage made, so the divisions are done once.
    pub(super) span: Cell<Span>,
}

/// What depends on the pay-out p alone: 1 / l, k = EA / l, the span mass and the inverse of
/// the mass (matrix) the mode's accelerations divide by.
#[derive(Clone, Copy, Debug)]
pub(super) struct Span {
    pub(super) p: f64,
    pub(super) inv_length: f64,
    pub(super) stiffness: f64,
    pub(super) span_mass: f64,
    /// The mass matrix M = [[m_c, m_cr], [m_cr, m_r]] of car and rollers with the span mass.
    pub(super) mc: f64,
    pub(super) mr: f64,
    pub(super) mcr: f64,
    /// 1 / det M (car and rollers moving), 1 / m_c (car alone), 1 / m_r (rollers alone).
    pub(super) inv_mass: f64,
}

impl Span {
    /// No cached geometry (matches no pay-out).
    pub(super) const NONE: Span = Span {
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
    pub(super) fn of(p: &Params, d: &Derived, mode: &Mode, payout: f64) -> Span {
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

/// The span-mass fractions of the consistent mass matrix (a product is cheaper than a division).
pub(super) const THIRD: f64 = 1.0 / 3.0;
pub(super) const SIXTH: f64 = 1.0 / 6.0;

/// The frozen system of `$run`, borrowing only the fields it needs (so that the integrator
/// field can be borrowed mutably beside it).
macro_rules! frozen {
    ($run:expr) => {
        $crate::physics::equations::Frozen {
            p: &$run.params,
            d: &$run.d,
            mode: $run.mode,
            input: $run.input,
            span: ::std::cell::Cell::new($crate::physics::equations::Span::NONE),
        }
    };
}

/// The frozen system for the integrator's next step, with the rope geometry at the step's
/// start cached.
macro_rules! stepping {
    ($run:expr) => {
        $crate::physics::equations::Frozen {
            span: ::std::cell::Cell::new($crate::physics::equations::Span::of(
                &$run.params,
                &$run.d,
                &$run.mode,
                $run.integ.y[$crate::physics::state::PAYOUT],
            )),
            ..$crate::physics::equations::frozen!($run)
        }
    };
}
pub(super) use {frozen, stepping};

impl Arrest {
    pub(super) fn frozen(&self) -> Frozen<'_> {
        frozen!(self)
    }

    pub(super) fn rope_at(&self, y: &[f64; NS], mode: Mode) -> RopeState {
        self.frozen_with(mode).rope(y)
    }

    pub(super) fn frozen_with(&self, mode: Mode) -> Frozen<'_> {
        Frozen {
            mode,
            ..self.frozen()
        }
    }
}

impl Frozen<'_> {
    /// The rope geometry at pay-out `payout` (cached for the step's pay-out).
    #[inline(always)]
    pub(super) fn span(&self, payout: f64) -> Span {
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
    pub(super) fn rope(&self, y: &[f64; NS]) -> RopeState {
        let p = self.p;
        let span = self.span(y[PAYOUT]);
        let stiffness = span.stiffness;
        let stretch = y[STRETCH];
        // (EA delta) / l: the product is formed while the division runs
        let elastic = (p.rope_axial_stiffness * stretch) * span.inv_length;
        let relative = p.rope_damping * (y[VELOCITY] - y[PAYOUT_SPEED]);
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
    pub(super) fn kinetic_friction(&self, y: &[f64; NS]) -> f64 {
        if self.mode.faded {
            return 0.0;
        }
        if self.p.friction_fade == 0.0 {
            // no fade: the plate temperature is not read (the stages do not compute it)
            return self.d.brake_force;
        }
        let fade = 1.0 - self.p.friction_fade * (y[PLATE_TEMPERATURE] - self.p.ambient_temperature);
        self.d.brake_force * fade
    }

    pub(super) fn breakaway_force(&self, y: &[f64; NS]) -> f64 {
        self.p.static_friction_ratio * self.kinetic_friction(y)
    }

    /// Track resistance force on the moving car (N, along the incline).
    #[inline(always)]
    pub(super) fn track_force(&self, dir: Dir) -> f64 {
        let mass = self.car_mass();
        -self.p.travel_resistance * mass * self.d.g_cos * dir.sign()
    }

    pub(super) fn car_mass(&self) -> f64 {
        match self.mode.phase {
            Phase::Approach => self.d.m_car,
            Phase::Braking => self.d.m_total,
        }
    }

    /// Car and roller accelerations (v', w') in the frozen mode.
    pub(super) fn accelerations(&self, t: f64, y: &[f64; NS]) -> (f64, f64) {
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
    pub(super) fn braking_accelerations(
        &self,
        force: f64,
        rope: &RopeState,
        friction: f64,
    ) -> (f64, f64) {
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

    /// Holding force of one stuck roller, H = T − (m_r/6) v' (`rope`: the rope at `y`).
    pub(super) fn holding_force(&self, t: f64, y: &[f64; NS], rope: &RopeState) -> f64 {
        let (a, _) = self.braking_accelerations(self.input.at(t), rope, self.kinetic_friction(y));
        rope.tension - rope.span_mass * SIXTH * a
    }

    /// For a car at rest: the force the track must hold (downhill positive, without track
    /// resistance) and the stiction limit f M g cos α.
    pub(super) fn car_holding(&self, t: f64, y: &[f64; NS]) -> (f64, f64) {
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

    pub(super) fn kinetic_energy(&self, y: &[f64; NS]) -> f64 {
        let (v, w) = (y[VELOCITY], y[PAYOUT_SPEED]);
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

    pub(super) fn elastic_energy(&self, y: &[f64; NS]) -> f64 {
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

    /// VELOCITY, PAYOUT, PAYOUT_SPEED, STRETCH, and PLATE_TEMPERATURE where the friction
    /// fades with it.
    fn stage_components(&self) -> usize {
        if self.p.friction_fade == 0.0 {
            PLATE_TEMPERATURE
        } else {
            POSITION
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
    pub(super) fn derivatives<const QUADRATURES: bool>(
        &self,
        t: f64,
        y: &[f64; NS],
        dy: &mut [f64; NS],
    ) {
        let d = self.d;
        let force = self.input.at(t);
        if self.mode.phase == Phase::Approach {
            *dy = [0.0; NS];
            if let Car::Moving(dir) = self.mode.car {
                let v = y[VELOCITY];
                let track = self.track_force(dir);
                dy[POSITION] = v;
                dy[VELOCITY] = (d.m_car * d.g_sin + force + track) / d.m_car;
                dy[TRACK_WORK] = -track * v;
                dy[EXTERNAL_WORK] = force * v;
            }
            return;
        }
        let p = self.p;
        let n = d.n;
        let rope = self.rope(y);
        let friction = self.kinetic_friction(y);
        let (a, b) = self.braking_accelerations(force, &rope, friction);
        let v = match self.mode.car {
            Car::Moving(_) => y[VELOCITY],
            Car::Stuck => 0.0,
        };
        let w = match self.mode.roller {
            Roller::Slipping => y[PAYOUT_SPEED],
            Roller::Stuck => 0.0,
        };
        dy[POSITION] = v;
        dy[VELOCITY] = a;
        dy[PAYOUT] = w;
        dy[PAYOUT_SPEED] = b;
        dy[PLATE_TEMPERATURE] = friction * w * d.inv_heat_capacity;
        dy[STRETCH] = v - w;
        if !QUADRATURES {
            return;
        }
        dy[ABSORBER_WORK] = n * friction * w;
        dy[TRACK_WORK] = match self.mode.car {
            Car::Moving(dir) => -self.track_force(dir) * v,
            Car::Stuck => 0.0,
        };
        dy[EXTERNAL_WORK] = force * v;
        dy[DAMPING_WORK] = n * rope.damping * (v - w);
        // the neglected dl/dp terms exist while the rollers turn
        dy[NEGLECTED_WORK] = if w == 0.0 {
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
}

#[cfg(test)]
mod tests {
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
                assert_eq!(
                    reads,
                    if fade == 0.0 {
                        PLATE_TEMPERATURE
                    } else {
                        POSITION
                    }
                );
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
}
