//! What the model reports at the current time: the outputs, the time derivatives of the
//! continuous outputs (rates) and the energy account, each from one evaluation of the state.

use super::arrest::Arrest;
use super::equations::Frozen;
use super::modes::{Car, Phase, Roller, Rope};
use super::state::*;
use crate::solver::System;

/// What the model reports at the current time (docs/MODEL.md, section 7).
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

impl Report {
    /// The first reported number that is not finite (name, value): none in any real run.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        let (o, e, r) = (&self.outputs, &self.energy, &self.rates);
        [
            ("brakingDistance", o.braking_distance),
            ("rope.force", o.rope_force),
            ("peakRopeForce", o.peak_rope_force),
            ("tramcar.position", o.position),
            ("tramcar.velocity", o.velocity),
            ("tramcar.acceleration", o.acceleration),
            ("peakDeceleration", o.peak_deceleration),
            ("rope.payout", o.payout),
            ("rope.payoutSpeed", o.payout_speed),
            ("absorber.absorbedEnergy", o.absorbed_energy),
            ("absorber.plateTemperature", o.plate_temperature),
            ("arrestTime", o.arrest_time),
            ("energy.initialKinetic", e.initial_kinetic),
            ("energy.initialElastic", e.initial_elastic),
            ("energy.gravityWork", e.gravity_work),
            ("energy.externalWork", e.external_work),
            ("energy.trackResistance", e.track_resistance),
            ("energy.impactLoss", e.impact_loss),
            ("energy.absorberWork", e.absorber_work),
            ("energy.ropeDamping", e.rope_damping),
            ("energy.kinetic", e.kinetic),
            ("energy.ropeElastic", e.rope_elastic),
            ("energy.eventLosses", e.event_losses),
            ("energy.neglectedTerms", e.neglected_terms),
            ("rates.velocity", r.velocity),
            ("rates.brakingDistanceRate", r.braking_distance_rate),
            ("rope.payoutAcceleration", r.payout_acceleration),
            ("absorber.absorbedPower", r.absorbed_power),
            ("absorber.heatingRate", r.heating_rate),
            ("rope.stretchRate", r.stretch_rate),
            ("energy.trackResistancePower", r.track_resistance_power),
            ("energy.externalPower", r.external_power),
            ("energy.ropeDampingPower", r.rope_damping_power),
            ("energy.neglectedTermsPower", r.neglected_terms_power),
            ("rope.stretch", self.stretch),
        ]
        .into_iter()
        .find(|(_, x)| !x.is_finite())
    }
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
    /// Work of the terms docs/MODEL.md neglects in the equations of motion (the rope span's changing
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

impl Arrest {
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
                rec.max_position = rec.max_position.max(y[POSITION]);
            }
        }
        let rope = sys.rope(&y);
        let m = self.mode;
        let braking = m.phase == Phase::Braking;
        Outputs {
            time: self.t,
            braking_distance: if braking {
                rec.max_position.max(y[POSITION]).max(0.0)
            } else {
                0.0
            },
            rope_force: rope.tension,
            peak_rope_force: rec.peak_rope_force,
            position: y[POSITION],
            velocity: y[VELOCITY],
            acceleration: sys.accelerations(self.t, &y).0,
            peak_deceleration: rec.peak_deceleration,
            payout: y[PAYOUT],
            payout_speed: y[PAYOUT_SPEED],
            absorbed_energy: y[ABSORBER_WORK],
            plate_temperature: y[PLATE_TEMPERATURE],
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
        self.state_now()[STRETCH]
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
            stretch: y[STRETCH],
        }
    }

    fn rates_at(&self, sys: &Frozen, y: &[f64; NS]) -> Rates {
        let mut dy = [0.0; NS];
        sys.rhs(self.t, y, &mut dy);
        // the braking distance grows while the car moves on past its farthest point (within
        // the pending piece the position rises monotonically while the velocity is positive)
        let advancing = self.mode.phase == Phase::Braking
            && dy[POSITION] > 0.0
            && y[POSITION] >= self.rec.max_position
            && y[POSITION] > 0.0;
        Rates {
            velocity: dy[POSITION],
            acceleration: dy[VELOCITY],
            payout_speed: dy[PAYOUT],
            payout_acceleration: dy[PAYOUT_SPEED],
            absorbed_power: dy[ABSORBER_WORK],
            heating_rate: dy[PLATE_TEMPERATURE],
            braking_distance_rate: if advancing { dy[POSITION] } else { 0.0 },
            stretch_rate: dy[STRETCH],
            track_resistance_power: dy[TRACK_WORK],
            external_power: dy[EXTERNAL_WORK],
            rope_damping_power: dy[DAMPING_WORK],
            neglected_terms_power: dy[NEGLECTED_WORK],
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
            y[POSITION]
        };
        let mut gravity = d.m_car * d.g_sin * (x_imp - p.start_position);
        if braking {
            gravity += d.m_total * d.g_sin * (y[POSITION] - x_imp);
        }
        EnergyAccount {
            initial_kinetic: 0.5 * d.m_car * p.initial_velocity * p.initial_velocity,
            initial_elastic: 0.5 * d.n * p.rope_stiffness() * d.offset * d.offset,
            gravity_work: gravity,
            external_work: y[EXTERNAL_WORK],
            track_resistance: y[TRACK_WORK],
            impact_loss: self.rec.impact_loss,
            absorber_work: y[ABSORBER_WORK],
            rope_damping: y[DAMPING_WORK],
            kinetic: sys.kinetic_energy(&y),
            rope_elastic: sys.elastic_energy(&y),
            event_losses: self.rec.event_losses,
            neglected_terms: y[NEGLECTED_WORK],
        }
    }
}
