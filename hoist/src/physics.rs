//! The hoist: a drum driven by a PI speed-controlled motor with a torque limit, and an elastic
//! hoist rope from the drum down the incline to the car, which fails at `failure_time`.
//! Pure Rust, no FMI words.
//!
//! # Coordinates and signs
//! One coordinate along the incline, positive downhill (TramcarBrake's). The drum stands
//! uphill of the car. `payout` s is the rope let out from the drum since t = 0 (R times the drum
//! angle), positive when the drum lowers the car, negative while it hauls in; the drum speed
//! ω and the motor torque τ are positive in the pay-out sense. The rope tension T >= 0 pulls
//! the car uphill, so the force on the car is -T (`hoist_force`).
//!
//! # Equations
//! - Rope span: unstretched length `l = l0 + s`, stiffness `k = EA / l`. The stretch is
//!   `δ = (x - x0) - s + δ0` with the car position x, its position x0 at t = 0 and the initial
//!   stretch `δ0 = T0 l0 / EA` (the rope starts at tension T0, holding the car). Elastic force
//!   `f_c = k δ`; the rope only pulls: `T = 0` if `f_c <= 0` (slack), else
//!   `T = f_c + clamp(c (v - R ω), -f_c, f_c)` (damping bounded so that `T >= 0`). From
//!   `failure_time` on, `T = 0` (the rope or coupling pin has failed).
//! - Drum: `J ω' = τ + R T` (the rope pulls the drum in the pay-out sense).
//! - Motor: speed reference `u_ref(t) = u_set · min(1, t / t_ramp)` (rope speed), i.e.
//!   `ω_ref = u_ref / R`; PI control `τ_cmd = Kp (ω_ref - ω) + z`, `τ = clamp(τ_cmd, ±τ_max)`,
//!   integral `z' = Ki (ω_ref - ω) + (Ki / Kp)(τ - τ_cmd)` (back-calculation anti-windup with
//!   tracking time Kp/Ki). At t = 0 the integral holds the rope: `z = -R T(0)`, so a car at rest
//!   with the setpoint 0 stays at rest exactly.
//!
//! # The car between communication points
//! The car is an input: position and velocity sampled at the start of each communication step.
//! Within the step the car position is extrapolated with the sampled velocity,
//! `x(t) = x_k + v_k (t - t_k)` (first-order hold), and the velocity is held. The position
//! error at the end of a step is `a h² / 2` and does not accumulate (the next sample resets it).
//!
//! # Integration
//! Classical fixed-step Runge-Kutta 4 with sub-steps of at most [`MAX_SUBSTEP`], the step cut at
//! the failure time and at the end of the ramp so that neither falls inside a sub-step. The
//! hoist's own modes are slow (drum on the rope ~20 rad/s, controller ~40 rad/s with the
//! defaults), so 0.1 ms sub-steps resolve them with RK4 errors far below anything the coupling
//! can see; the non-smooth points (slack/taut, torque limit) are crossed inside a sub-step,
//! which costs accuracy of the order of the sub-step only there. The project's event-locating
//! Dormand-Prince solver lives in the TramcarBrake crate and is not used: depending on that
//! crate would link its exported `fmi2*` symbols into this library.

/// Largest sub-step of the RK4 integration, s.
pub const MAX_SUBSTEP: f64 = 1.0e-4;

/// Times closer than this (relative to 1 s + |t|) count as equal, so that a communication point
/// computed as `t + h` one rounding error off the failure time still sees the failure.
const TIME_EPS: f64 = 1.0e-9;

/// The unstretched free rope may not shrink below this fraction of `rope_free_length`.
const MIN_FREE_LENGTH_FRACTION: f64 = 0.01;

/// The hoist's parameters (SI units; see the variable table for their meaning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub drum_radius: f64,
    pub drum_inertia: f64,
    pub max_torque: f64,
    pub proportional_gain: f64,
    pub integral_gain: f64,
    pub speed_setpoint: f64,
    pub ramp_time: f64,
    pub rope_axial_stiffness: f64,
    pub rope_free_length: f64,
    pub rope_damping: f64,
    pub rope_initial_tension: f64,
    pub failure_time: f64,
}

impl Default for Params {
    /// The defaults of the variable table.
    fn default() -> Params {
        Params {
            drum_radius: 1.0,
            drum_inertia: 500.0,
            max_torque: 25000.0,
            proportional_gain: 20000.0,
            integral_gain: 40000.0,
            speed_setpoint: -1.0,
            ramp_time: 2.0,
            rope_axial_stiffness: 2.0e7,
            rope_free_length: 100.0,
            rope_damping: 5000.0,
            rope_initial_tension: 10000.0,
            failure_time: 6.0,
        }
    }
}

/// A parameter value the physics cannot work with.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The Rust field name (the model maps it to the FMI variable).
    pub parameter: &'static str,
    pub value: f64,
    pub allowed: &'static str,
}

/// Why a step cannot be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum HoistError {
    Param(ParamError),
    /// The input car sample is not finite.
    Input(&'static str, f64),
    /// The drum has wound in (almost) the whole free rope.
    RopeWoundUp {
        time: f64,
        free_length: f64,
    },
    /// The state became non-finite (should not happen with valid parameters).
    NotFinite {
        time: f64,
    },
    /// `advance_to` was asked to go back in time.
    Backwards {
        now: f64,
        target: f64,
    },
}

impl std::fmt::Display for HoistError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HoistError::Param(p) => write!(
                f,
                "parameter {} = {} is not allowed: it must be {}",
                p.parameter, p.value, p.allowed
            ),
            HoistError::Input(name, x) => write!(f, "input {name} = {x} is not a finite number"),
            HoistError::RopeWoundUp { time, free_length } => write!(
                f,
                "at t = {time} s the drum has wound in the hoist rope down to a free length of \
                 {free_length} m: the car would be hauled into the drum"
            ),
            HoistError::NotFinite { time } => {
                write!(f, "the hoist state is not finite at t = {time} s")
            }
            HoistError::Backwards { now, target } => {
                write!(f, "cannot step back from t = {now} s to t = {target} s")
            }
        }
    }
}

impl Params {
    /// Initial span stiffness `k0 = EA / l0`, N/m.
    pub fn rope_stiffness(&self) -> f64 {
        self.rope_axial_stiffness / self.rope_free_length
    }

    /// The largest rope tension the motor can hold, `τ_max / R`, N.
    pub fn max_rope_pull(&self) -> f64 {
        self.max_torque / self.drum_radius
    }

    /// The speed reference (rope speed at the drum, m/s) at time `t`.
    pub fn speed_reference(&self, t: f64) -> f64 {
        if self.ramp_time <= 0.0 || t >= self.ramp_time {
            self.speed_setpoint
        } else {
            self.speed_setpoint * (t / self.ramp_time).max(0.0)
        }
    }

    /// Whether the rope has failed at time `t` (with the rounding allowance [`TIME_EPS`]).
    pub fn failed_at(&self, t: f64) -> bool {
        t >= self.failure_time - TIME_EPS * (1.0 + self.failure_time.abs())
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        let checks: [(&'static str, f64, bool, &'static str); 12] = [
            (
                "drum_radius",
                self.drum_radius,
                self.drum_radius > 0.0,
                "> 0",
            ),
            (
                "drum_inertia",
                self.drum_inertia,
                self.drum_inertia > 0.0,
                "> 0",
            ),
            (
                "max_torque",
                self.max_torque,
                self.max_torque >= 0.0,
                ">= 0",
            ),
            (
                "proportional_gain",
                self.proportional_gain,
                self.proportional_gain > 0.0,
                "> 0",
            ),
            (
                "integral_gain",
                self.integral_gain,
                self.integral_gain >= 0.0,
                ">= 0",
            ),
            ("speed_setpoint", self.speed_setpoint, true, "finite"),
            ("ramp_time", self.ramp_time, self.ramp_time >= 0.0, ">= 0"),
            (
                "rope_axial_stiffness",
                self.rope_axial_stiffness,
                self.rope_axial_stiffness > 0.0,
                "> 0",
            ),
            (
                "rope_free_length",
                self.rope_free_length,
                self.rope_free_length > 0.0,
                "> 0",
            ),
            (
                "rope_damping",
                self.rope_damping,
                self.rope_damping >= 0.0,
                ">= 0",
            ),
            (
                "rope_initial_tension",
                self.rope_initial_tension,
                self.rope_initial_tension >= 0.0,
                ">= 0",
            ),
            (
                "failure_time",
                self.failure_time,
                self.failure_time >= 0.0,
                ">= 0",
            ),
        ];
        for (parameter, value, ok, allowed) in checks {
            if !value.is_finite() || !ok {
                let allowed = if value.is_finite() {
                    allowed
                } else {
                    "a finite number"
                };
                return Err(ParamError {
                    parameter,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }
}

/// The integrated state of the drum and its controller.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State {
    /// Rope paid out since t = 0, s, m.
    payout: f64,
    /// Drum angular velocity ω, rad/s.
    drum_speed: f64,
    /// Integral part z of the PI controller, N·m.
    integral: f64,
}

impl State {
    fn axpy(&self, h: f64, d: &State) -> State {
        State {
            payout: self.payout + h * d.payout,
            drum_speed: self.drum_speed + h * d.drum_speed,
            integral: self.integral + h * d.integral,
        }
    }
    fn is_finite(&self) -> bool {
        self.payout.is_finite() && self.drum_speed.is_finite() && self.integral.is_finite()
    }
}

/// The car as the hoist sees it: a sample of the inputs at `time`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CarSample {
    time: f64,
    position: f64,
    velocity: f64,
}

impl CarSample {
    /// First-order hold: the position extrapolated with the sampled velocity.
    fn position_at(&self, t: f64) -> f64 {
        self.position + self.velocity * (t - self.time)
    }
}

/// Everything that follows from the state at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Forces {
    stretch: f64,
    tension: f64,
    reference: f64,
    torque_command: f64,
    torque: f64,
}

/// The hoist's outputs at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    /// Force of the rope on the car, downhill positive (-tension), N.
    pub hoist_force: f64,
    pub tension: f64,
    pub peak_tension: f64,
    pub stretch: f64,
    pub payout: f64,
    pub drum_speed: f64,
    pub rope_speed: f64,
    pub speed_reference: f64,
    pub torque: f64,
    pub power: f64,
    pub slack: bool,
    pub failed: bool,
    pub saturated: bool,
}

/// One hoist run: parameters, state at `time`, and the car sample it is driven by.
#[derive(Clone, Debug, PartialEq)]
pub struct Hoist {
    params: Params,
    /// Time since the start, s.
    time: f64,
    state: State,
    car: CarSample,
    /// Car position at t = 0 (where the rope starts with tension T0).
    start_position: f64,
    /// Initial stretch δ0 = T0 l0 / EA.
    initial_stretch: f64,
    peak_tension: f64,
    /// The mode flags last reported to the event callback.
    reported: Flags,
}

/// The Boolean modes whose changes are model events.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Flags {
    slack: bool,
    failed: bool,
    saturated: bool,
}

impl Flags {
    fn of(o: &Outputs) -> Flags {
        Flags {
            slack: o.slack,
            failed: o.failed,
            saturated: o.saturated,
        }
    }
}

impl Hoist {
    /// The hoist at t = 0, holding the car at `car_position` (moving with `car_velocity`) with
    /// the rope at its initial tension.
    pub fn new(params: Params, car_position: f64, car_velocity: f64) -> Result<Hoist, HoistError> {
        params.validate().map_err(HoistError::Param)?;
        check_input("car.position", car_position)?;
        check_input("car.velocity", car_velocity)?;
        let mut hoist = Hoist {
            params,
            time: 0.0,
            state: State {
                payout: 0.0,
                drum_speed: 0.0,
                integral: 0.0,
            },
            car: CarSample {
                time: 0.0,
                position: car_position,
                velocity: car_velocity,
            },
            start_position: car_position,
            initial_stretch: params.rope_initial_tension * params.rope_free_length
                / params.rope_axial_stiffness,
            peak_tension: 0.0,
            reported: Flags {
                slack: false,
                failed: false,
                saturated: false,
            },
        };
        // The integral holds the rope's initial pull on the drum.
        let f = hoist.forces(0.0, &hoist.state, params.failed_at(0.0));
        hoist.state.integral = -params.drum_radius * f.tension;
        hoist.peak_tension = f.tension;
        hoist.reported = Flags::of(&hoist.outputs());
        Ok(hoist)
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Time since the start, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// A new sample of the car at the current time (the inputs for the next step).
    pub fn set_car(&mut self, position: f64, velocity: f64) -> Result<(), HoistError> {
        check_input("car.position", position)?;
        check_input("car.velocity", velocity)?;
        self.car = CarSample {
            time: self.time,
            position,
            velocity,
        };
        Ok(())
    }

    fn forces(&self, t: f64, y: &State, failed: bool) -> Forces {
        let p = &self.params;
        let stretch =
            self.car.position_at(t) - self.start_position - y.payout + self.initial_stretch;
        let tension = if failed {
            0.0
        } else {
            let stiffness = p.rope_axial_stiffness / (p.rope_free_length + y.payout);
            let elastic = stiffness * stretch;
            if elastic <= 0.0 {
                0.0
            } else {
                let stretch_rate = self.car.velocity - p.drum_radius * y.drum_speed;
                elastic + (p.rope_damping * stretch_rate).clamp(-elastic, elastic)
            }
        };
        let reference = p.speed_reference(t);
        let torque_command =
            p.proportional_gain * (reference / p.drum_radius - y.drum_speed) + y.integral;
        let torque = torque_command.clamp(-p.max_torque, p.max_torque);
        Forces {
            stretch,
            tension,
            reference,
            torque_command,
            torque,
        }
    }

    fn derivative(&self, t: f64, y: &State, failed: bool) -> State {
        let p = &self.params;
        let f = self.forces(t, y, failed);
        let speed_error = f.reference / p.drum_radius - y.drum_speed;
        State {
            payout: p.drum_radius * y.drum_speed,
            drum_speed: (f.torque + p.drum_radius * f.tension) / p.drum_inertia,
            integral: p.integral_gain * speed_error
                + p.integral_gain / p.proportional_gain * (f.torque - f.torque_command),
        }
    }

    /// One classical RK4 step of length `h` from `t`; `failed` holds for the whole step.
    fn rk4(&self, t: f64, y: &State, h: f64, failed: bool) -> State {
        let k1 = self.derivative(t, y, failed);
        let k2 = self.derivative(t + h / 2.0, &y.axpy(h / 2.0, &k1), failed);
        let k3 = self.derivative(t + h / 2.0, &y.axpy(h / 2.0, &k2), failed);
        let k4 = self.derivative(t + h, &y.axpy(h, &k3), failed);
        State {
            payout: y.payout
                + h / 6.0 * (k1.payout + 2.0 * k2.payout + 2.0 * k3.payout + k4.payout),
            drum_speed: y.drum_speed
                + h / 6.0
                    * (k1.drum_speed + 2.0 * k2.drum_speed + 2.0 * k3.drum_speed + k4.drum_speed),
            integral: y.integral
                + h / 6.0 * (k1.integral + 2.0 * k2.integral + 2.0 * k3.integral + k4.integral),
        }
    }

    /// Advances to `t_end` (time since the start). On error the hoist is unchanged.
    /// `event` gets one message per model event (failure, slack/taut, torque limit).
    pub fn advance_to(
        &mut self,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), HoistError> {
        // also refuses a NaN target
        if t_end.is_nan() || t_end < self.time {
            return Err(HoistError::Backwards {
                now: self.time,
                target: t_end,
            });
        }
        let mut next = self.clone();
        next.integrate(t_end, event)?;
        *self = next;
        Ok(())
    }

    fn integrate(
        &mut self,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), HoistError> {
        let p = self.params;
        let eps = |t: f64| TIME_EPS * (1.0 + t.abs());
        while self.time < t_end - eps(t_end) {
            // The next breakpoint (failure, end of ramp) or the end of the step.
            let mut segment_end = t_end;
            for b in [p.failure_time, p.ramp_time] {
                if b > self.time + eps(b) && b < segment_end - eps(b) {
                    segment_end = b;
                }
            }
            let failed = p.failed_at(self.time);
            let span = segment_end - self.time;
            let n = (span / MAX_SUBSTEP).ceil().max(1.0);
            let h = span / n;
            let t0 = self.time;
            for i in 0..n as u64 {
                let t = t0 + i as f64 * h;
                self.state = self.rk4(t, &self.state, h, failed);
                self.time = if i + 1 == n as u64 {
                    segment_end
                } else {
                    t + h
                };
                if !self.state.is_finite() {
                    return Err(HoistError::NotFinite { time: self.time });
                }
                // (after the failure the drum only winds in the loose end: no limit)
                let free_length = p.rope_free_length + self.state.payout;
                if !failed && free_length < MIN_FREE_LENGTH_FRACTION * p.rope_free_length {
                    return Err(HoistError::RopeWoundUp {
                        time: self.time,
                        free_length,
                    });
                }
                let now = self.outputs();
                self.peak_tension = self.peak_tension.max(now.tension);
                let flags = Flags::of(&now);
                report_events(
                    self.time,
                    &self.reported,
                    &flags,
                    now.tension,
                    now.torque,
                    event,
                );
                self.reported = flags;
            }
        }
        // Land exactly on the communication point.
        self.time = self.time.max(t_end);
        Ok(())
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        let p = &self.params;
        let failed = p.failed_at(self.time);
        let f = self.forces(self.time, &self.state, failed);
        Outputs {
            hoist_force: -f.tension,
            tension: f.tension,
            peak_tension: self.peak_tension.max(f.tension),
            stretch: f.stretch,
            payout: self.state.payout,
            drum_speed: self.state.drum_speed,
            rope_speed: p.drum_radius * self.state.drum_speed,
            speed_reference: f.reference,
            torque: f.torque,
            power: f.torque * self.state.drum_speed,
            slack: f.tension <= 0.0,
            failed,
            saturated: f.torque != f.torque_command,
        }
    }

    /// Plain little-endian bytes of the whole run (for FMU state serialization).
    pub fn to_bytes(&self, out: &mut Vec<u8>) {
        let p = &self.params;
        for x in [
            p.drum_radius,
            p.drum_inertia,
            p.max_torque,
            p.proportional_gain,
            p.integral_gain,
            p.speed_setpoint,
            p.ramp_time,
            p.rope_axial_stiffness,
            p.rope_free_length,
            p.rope_damping,
            p.rope_initial_tension,
            p.failure_time,
            self.time,
            self.state.payout,
            self.state.drum_speed,
            self.state.integral,
            self.car.time,
            self.car.position,
            self.car.velocity,
            self.start_position,
            self.initial_stretch,
            self.peak_tension,
            f64::from(u8::from(self.reported.slack)),
            f64::from(u8::from(self.reported.failed)),
            f64::from(u8::from(self.reported.saturated)),
        ] {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// Number of bytes [`Hoist::to_bytes`] writes.
    pub const BYTES: usize = 25 * 8;

    /// Inverse of [`Hoist::to_bytes`]; refuses a wrong length or invalid parameters.
    pub fn from_bytes(bytes: &[u8]) -> Result<Hoist, String> {
        if bytes.len() != Self::BYTES {
            return Err(format!(
                "hoist state has {} bytes, expected {}",
                bytes.len(),
                Self::BYTES
            ));
        }
        let x: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8")))
            .collect();
        let params = Params {
            drum_radius: x[0],
            drum_inertia: x[1],
            max_torque: x[2],
            proportional_gain: x[3],
            integral_gain: x[4],
            speed_setpoint: x[5],
            ramp_time: x[6],
            rope_axial_stiffness: x[7],
            rope_free_length: x[8],
            rope_damping: x[9],
            rope_initial_tension: x[10],
            failure_time: x[11],
        };
        params
            .validate()
            .map_err(|e| format!("hoist state: {}", HoistError::Param(e)))?;
        if x.iter().any(|v| !v.is_finite()) {
            return Err("hoist state: a value is not finite".into());
        }
        Ok(Hoist {
            params,
            time: x[12],
            state: State {
                payout: x[13],
                drum_speed: x[14],
                integral: x[15],
            },
            car: CarSample {
                time: x[16],
                position: x[17],
                velocity: x[18],
            },
            start_position: x[19],
            initial_stretch: x[20],
            peak_tension: x[21],
            reported: Flags {
                slack: flag(x[22])?,
                failed: flag(x[23])?,
                saturated: flag(x[24])?,
            },
        })
    }
}

fn flag(x: f64) -> Result<bool, String> {
    match x {
        0.0 => Ok(false),
        1.0 => Ok(true),
        _ => Err(format!("hoist state: flag {x} is neither 0 nor 1")),
    }
}

fn check_input(name: &'static str, x: f64) -> Result<(), HoistError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(HoistError::Input(name, x))
    }
}

/// Reports the changes from `before` to `now` (a change the car sample made between two steps
/// is reported at the end of the next sub-step).
fn report_events(
    t: f64,
    before: &Flags,
    now: &Flags,
    tension: f64,
    torque: f64,
    event: &mut dyn FnMut(std::fmt::Arguments<'_>),
) {
    if now.failed && !before.failed {
        event(format_args!(
            "t = {t} s: the hoist rope (coupling pin) failed; no rope force from now on"
        ));
    } else if now.slack != before.slack && !now.failed {
        if now.slack {
            event(format_args!("t = {t} s: the hoist rope went slack"));
        } else {
            event(format_args!(
                "t = {t} s: the hoist rope is taut again, tension {tension} N"
            ));
        }
    }
    if now.saturated != before.saturated {
        if now.saturated {
            event(format_args!(
                "t = {t} s: the motor reached its torque limit ({torque} N.m)"
            ));
        } else {
            event(format_args!(
                "t = {t} s: the motor torque is below its limit again"
            ));
        }
    }
}

#[cfg(test)]
mod tests;
