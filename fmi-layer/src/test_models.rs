//! Test scaffolding (compiled only for the layer's unit tests, never exported): a mass falling
//! under gravity and an external force onto the ground, solved exactly (constant acceleration
//! within a step, the touch-down located by the quadratic formula). Small enough to check by
//! hand, and it has one variable of every kind the layer dispatches: fixed Real, Integer and
//! Boolean parameters, a tunable parameter, a calculated parameter, a continuous and a discrete
//! input, Real and Boolean outputs. The force follows its first derivative within a step
//! (`canInterpolateInputs`), and height and velocity have output derivatives up to order 2.
//! [`Rigid`] is the same model without those two capabilities.

use crate::model::{Model, ModelError, Values};
use model_description::{
    Capabilities, Causality, Deps, Initial, LogCategory, ModelInfo, UnitDef, VarDef, Variability,
};

pub const MASS: u32 = 0;
pub const HEIGHT0: u32 = 1;
pub const GRAVITY: u32 = 2;
pub const FORCE_LIMIT: u32 = 3;
pub const WEIGHT: u32 = 4;
pub const FORCE: u32 = 5;
pub const HEIGHT: u32 = 6;
pub const VELOCITY: u32 = 7;
pub const LANDED: u32 = 8;
pub const STICKY: u32 = 9;
pub const THROTTLE: u32 = 10;

const fn tunable(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    start: f64,
    min: f64,
    max: f64,
) -> VarDef {
    let mut v = VarDef::real_parameter(vr, name, unit, start, min, max, "tunable");
    v.variability = Variability::Tunable;
    v
}

/// A fixed Boolean parameter (built from a constructor, so that new `VarDef` fields get their
/// defaults).
const fn sticky() -> VarDef {
    let mut v = VarDef::boolean_output(STICKY, "sticky", Deps::All, "stays on the ground");
    v.causality = Causality::Parameter;
    v.variability = Variability::Fixed;
    v.initial = Some(Initial::Exact);
    v.start = Some(1.0);
    v.output_deps = Deps::Of(&[]);
    v.initial_deps = Deps::Of(&[]);
    v
}

/// A discrete Real input (not read by the model): it has no input derivatives.
const fn throttle() -> VarDef {
    let mut v = VarDef::real_input(THROTTLE, "throttle", "1", 0.0, 0.0, 1.0, "a discrete input");
    v.variability = Variability::Discrete;
    v
}

pub const VARIABLES: &[VarDef] = &[
    VarDef::real_parameter(MASS, "ball.mass", "kg", 2.0, 0.1, 100.0, "mass"),
    VarDef::real_parameter(
        HEIGHT0,
        "ball.height0",
        "m",
        10.0,
        -100.0,
        1000.0,
        "start height (>= 0 for the model)",
    ),
    tunable(GRAVITY, "gravity", "m/s2", 9.81, 0.0, 100.0),
    VarDef::integer_parameter(
        FORCE_LIMIT,
        "forceLimit",
        1000,
        1,
        100000,
        "largest |force| the model accepts",
    ),
    VarDef::calculated_parameter(WEIGHT, "ball.weight", "N", Deps::All, "mass * gravity"),
    VarDef::real_input(FORCE, "force", "N", 0.0, -1.0e4, 1.0e4, "upward force"),
    VarDef::real_output(
        HEIGHT,
        "ball.height",
        "m",
        Deps::Of(&[]),
        Deps::All,
        "height",
    ),
    VarDef::real_output(
        VELOCITY,
        "ball.velocity",
        "m/s",
        Deps::Of(&[]),
        Deps::All,
        "velocity, up",
    ),
    VarDef::boolean_output(LANDED, "landed", Deps::All, "on the ground"),
    sticky(),
    throttle(),
];

pub const INFO: ModelInfo = ModelInfo {
    model_name: "FallingMass",
    model_identifier: "FallingMass",
    description: "test model",
    author: "",
    version: "0",
    units: &[
        UnitDef::new("kg", 1, 0, 0, 0, 0),
        UnitDef::new("m", 0, 1, 0, 0, 0),
        UnitDef::new("m/s", 0, 1, -1, 0, 0),
        UnitDef::new("m/s2", 0, 1, -2, 0, 0),
        UnitDef::new("N", 1, 1, -2, 0, 0),
        UnitDef::new("1", 0, 0, 0, 0, 0),
    ],
    log_categories: &[
        (LogCategory::StatusError, ""),
        (LogCategory::StatusWarning, ""),
        (LogCategory::Events, ""),
        (LogCategory::Calls, ""),
    ],
    default_start_time: 0.0,
    default_stop_time: 2.0,
    default_tolerance: 1e-8,
    default_step_size: 0.01,
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: true,
        max_output_derivative_order: 2,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    },
    model_exchange: None,
};

#[derive(Clone, Debug, PartialEq)]
pub struct FallingMass {
    time: f64,
    height: f64,
    velocity: f64,
    pub landed: bool,
    mass: f64,
    /// The acceleration at `time` (for the output derivatives).
    acceleration: f64,
    /// d(force)/dt for the next step (fmi2SetRealInputDerivatives), then 0 again.
    force_slope: f64,
    limit: i32,
    sticky: bool,
    /// The tolerance given to `initialize` (checked by the tests).
    pub tolerance: Option<f64>,
}

impl FallingMass {
    fn write(&self, values: &mut Values) {
        values.set_real(HEIGHT, self.height);
        values.set_real(VELOCITY, self.velocity);
        values.set_boolean(LANDED, self.landed);
    }
}

impl Model for FallingMass {
    const INFO: ModelInfo = INFO;
    const VARIABLES: &'static [VarDef] = VARIABLES;
    const GUID: &'static str = "{00000000-test-falling-mass}";
    const INSTANTIATION_TOKEN: &'static str = "{00000000-token-falling-mass}";

    fn initialize(
        values: &mut Values,
        start_time: f64,
        tolerance: Option<f64>,
    ) -> Result<Self, ModelError> {
        let h0 = values.real(HEIGHT0);
        if h0 < 0.0 {
            return Err(ModelError(format!(
                "ball.height0 = {h0} m is below the ground"
            )));
        }
        let mass = values.real(MASS);
        let landed = h0 == 0.0;
        let m = FallingMass {
            time: start_time,
            height: h0,
            velocity: 0.0,
            landed,
            mass,
            acceleration: if landed {
                0.0
            } else {
                -values.real(GRAVITY) + values.real(FORCE) / mass
            },
            force_slope: 0.0,
            limit: values.integer(FORCE_LIMIT),
            sticky: values.boolean(STICKY),
            tolerance,
        };
        values.set_real(WEIGHT, m.mass * values.real(GRAVITY));
        m.write(values);
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError> {
        let force = values.real(FORCE);
        if force == -1234.5 {
            panic!("test panic inside the model");
        }
        if force.abs() > f64::from(self.limit) {
            return Err(ModelError(format!(
                "|force| = {} N exceeds forceLimit = {} N",
                force.abs(),
                self.limit
            )));
        }
        let a = -values.real(GRAVITY) + force / self.mass;
        // within the step the force is force + slope * s (s = time since the step's start)
        let slope = std::mem::take(&mut self.force_slope);
        let jerk = slope / self.mass;
        if self.landed && self.sticky {
            self.time = t_end;
            self.acceleration = 0.0;
            self.write(values);
            return Ok(());
        }
        let dt = t_end - self.time;
        let height_at = |s: f64| {
            let h = self.height + self.velocity * s + 0.5 * a * s * s;
            if jerk != 0.0 {
                h + jerk * s * s * s / 6.0
            } else {
                h
            }
        };
        let h = height_at(dt);
        if h < 0.0 {
            let s = if jerk != 0.0 {
                // a root of the cubic in (0, dt] by bisection (height_at(0) >= 0 > height_at(dt))
                let (mut lo, mut hi) = (0.0, dt);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if height_at(mid) < 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                hi
            } else {
                // 0.5 a s^2 + v s + h0 = 0, the first root s in (0, dt]
                let disc = (self.velocity * self.velocity - 2.0 * a * self.height).max(0.0);
                if a != 0.0 {
                    (-self.velocity - disc.sqrt()) / a
                } else {
                    -self.height / self.velocity
                }
            };
            event(format_args!("touch-down at t = {}", self.time + s));
            self.height = 0.0;
            self.velocity = 0.0;
            self.acceleration = 0.0;
            self.landed = true;
        } else {
            self.height = h;
            self.velocity += a * dt;
            self.acceleration = a;
            if jerk != 0.0 {
                self.velocity += 0.5 * jerk * dt * dt;
                self.acceleration += jerk * dt;
            }
        }
        self.time = t_end;
        self.write(values);
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), ModelError> {
        if (vr, order) == (FORCE, 1) {
            self.force_slope = value;
            Ok(())
        } else {
            Err(ModelError(format!(
                "FallingMass: only the first derivative of the force can be set, not order {order} of vr {vr}"
            )))
        }
    }

    fn output_derivative(&self, vr: u32, order: i32) -> Result<f64, ModelError> {
        match (vr, order) {
            (HEIGHT, 1) => Ok(self.velocity),
            (HEIGHT, 2) | (VELOCITY, 1) => Ok(self.acceleration),
            _ => Err(ModelError(format!(
                "FallingMass: no derivative of order {order} of vr {vr} (known: ball.height 1 and 2, ball.velocity 1)"
            ))),
        }
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        for x in [
            self.time,
            self.height,
            self.velocity,
            self.mass,
            self.acceleration,
            self.force_slope,
        ] {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.extend_from_slice(&self.limit.to_le_bytes());
        out.push(u8::from(self.landed));
        out.push(u8::from(self.sticky));
        match self.tolerance {
            Some(t) => {
                out.push(1);
                out.extend_from_slice(&t.to_bits().to_le_bytes());
            }
            None => out.push(0),
        }
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let bad = || {
            ModelError(format!(
                "FallingMass: malformed state of {} bytes",
                bytes.len()
            ))
        };
        if bytes.len() != 55 && bytes.len() != 63 {
            return Err(bad());
        }
        let f = |i: usize| {
            f64::from_bits(u64::from_le_bytes(
                bytes[8 * i..8 * i + 8].try_into().unwrap(),
            ))
        };
        let flag = |b: u8| match b {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(bad()),
        };
        let tolerance = match (bytes[54], bytes.len()) {
            (0, 55) => None,
            (1, 63) => Some(f64::from_bits(u64::from_le_bytes(
                bytes[55..63].try_into().unwrap(),
            ))),
            _ => return Err(bad()),
        };
        Ok(FallingMass {
            time: f(0),
            height: f(1),
            velocity: f(2),
            mass: f(3),
            acceleration: f(4),
            force_slope: f(5),
            limit: i32::from_le_bytes(bytes[48..52].try_into().unwrap()),
            landed: flag(bytes[52])?,
            sticky: flag(bytes[53])?,
            tolerance,
        })
    }
}

/// [`FallingMass`] without `canInterpolateInputs` and output derivatives (for the layer's
/// refusals of functions whose capability is not declared).
#[derive(Clone, Debug, PartialEq)]
pub struct Rigid(pub FallingMass);

pub const RIGID_INFO: ModelInfo = {
    let mut info = INFO;
    info.model_name = "Rigid";
    info.model_identifier = "Rigid";
    info.capabilities.can_interpolate_inputs = false;
    info.capabilities.max_output_derivative_order = 0;
    info
};

impl Model for Rigid {
    const INFO: ModelInfo = RIGID_INFO;
    const VARIABLES: &'static [VarDef] = VARIABLES;
    const GUID: &'static str = "{00000000-test-rigid-mass}";
    const INSTANTIATION_TOKEN: &'static str = "{00000000-token-rigid-mass}";

    fn initialize(
        values: &mut Values,
        start_time: f64,
        tolerance: Option<f64>,
    ) -> Result<Self, ModelError> {
        FallingMass::initialize(values, start_time, tolerance).map(Rigid)
    }
    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError> {
        self.0.do_step(values, t_end, event)
    }
    fn serialize(&self, out: &mut Vec<u8>) {
        self.0.serialize(out)
    }
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        FallingMass::deserialize(bytes).map(Rigid)
    }
}

// ---------------------------------------------------------------- Model Exchange

/// `d(ball.height)/dt` (a state derivative of [`MeBall`]).
pub const HEIGHT_RATE: u32 = 11;
/// `d(ball.velocity)/dt` (a state derivative of [`MeBall`]).
pub const ACCELERATION: u32 = 12;

/// [`VARIABLES`] and the two state derivatives of the Model-Exchange view: the continuous
/// states are `ball.height` and `ball.velocity`, in this order.
pub const ME_VARIABLES: &[VarDef] = &[
    VARIABLES[0],
    VARIABLES[1],
    VARIABLES[2],
    VARIABLES[3],
    VARIABLES[4],
    VARIABLES[5],
    VARIABLES[6],
    VARIABLES[7],
    VARIABLES[8],
    VARIABLES[9],
    VARIABLES[10],
    VarDef::real_local(HEIGHT_RATE, "ball.heightRate", "m/s", "d(height)/dt")
        .derivative("ball.height", Deps::Of(&["ball.velocity"])),
    VarDef::real_local(ACCELERATION, "ball.acceleration", "m/s2", "d(velocity)/dt")
        .derivative("ball.velocity", Deps::Of(&["force"])),
];

/// The largest height [`MeBall`] evaluates.
pub const ME_RANGE: f64 = 1e300;

pub const ME_INFO: ModelInfo = {
    let mut info = INFO;
    info.model_name = "MeBall";
    info.model_identifier = "MeBall";
    info.model_exchange = Some(model_description::ModelExchangeInfo {
        number_of_event_indicators: 1,
    });
    info
};

/// [`FallingMass`] with a Model-Exchange view: states height and velocity, one event
/// indicator (the height while in the air, 1 on the ground); the touch-down is the event
/// (the states jump to 0). The force and the gravity (a tunable parameter) are read at
/// `me_sync`. A force beyond `forceLimit` makes the event iteration fail; a height above
/// [`ME_RANGE`] is outside what the model can evaluate (its derivatives and indicator are NaN).
#[derive(Clone, Debug, PartialEq)]
pub struct MeBall {
    pub ball: FallingMass,
    gravity: f64,
    force: f64,
    /// Number of `me_completed_step` calls (checked by the tests).
    pub completed_steps: u32,
}

impl MeBall {
    fn acceleration(&self) -> f64 {
        if self.ball.landed {
            0.0
        } else {
            -self.gravity + self.force / self.ball.mass
        }
    }
}

impl Model for MeBall {
    const INFO: ModelInfo = ME_INFO;
    const VARIABLES: &'static [VarDef] = ME_VARIABLES;
    const GUID: &'static str = "{00000000-test-me-ball}";
    const INSTANTIATION_TOKEN: &'static str = "{00000000-token-me-ball}";

    fn initialize(
        values: &mut Values,
        start_time: f64,
        tolerance: Option<f64>,
    ) -> Result<Self, ModelError> {
        let ball = FallingMass::initialize(values, start_time, tolerance)?;
        let mut m = MeBall {
            ball,
            gravity: values.real(GRAVITY),
            force: values.real(FORCE),
            completed_steps: 0,
        };
        m.me_sync(values)?;
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError> {
        self.ball.do_step(values, t_end, event)
    }

    fn set_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), ModelError> {
        self.ball.set_input_derivative(vr, order, value)
    }

    fn output_derivative(&self, vr: u32, order: i32) -> Result<f64, ModelError> {
        self.ball.output_derivative(vr, order)
    }

    fn me_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&[self.ball.height, self.ball.velocity]);
    }

    fn me_nominals(&self, nominal: &mut [f64]) {
        nominal.copy_from_slice(&[10.0, 1.0]);
    }

    fn me_set_time(&mut self, t: f64) -> Result<(), ModelError> {
        if !t.is_finite() {
            return Err(ModelError(format!("MeBall: t = {t}")));
        }
        self.ball.time = t;
        Ok(())
    }

    fn me_set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ModelError(format!("MeBall: states {x:?}")));
        }
        self.ball.height = x[0];
        self.ball.velocity = x[1];
        Ok(())
    }

    fn me_derivatives(&self, dx: &mut [f64]) {
        if self.ball.height > ME_RANGE {
            dx.fill(f64::NAN);
            return;
        }
        let v = if self.ball.landed {
            0.0
        } else {
            self.ball.velocity
        };
        dx.copy_from_slice(&[v, self.acceleration()]);
    }

    fn me_event_indicators(&self, z: &mut [f64]) {
        z[0] = if self.ball.height > ME_RANGE {
            f64::NAN
        } else if self.ball.landed {
            1.0
        } else {
            self.ball.height
        };
    }

    fn me_event_update(
        &mut self,
        values: &Values,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<bool, ModelError> {
        let force = values.real(FORCE);
        if force.abs() > f64::from(self.ball.limit) {
            return Err(ModelError(format!(
                "|force| = {} N exceeds forceLimit = {} N",
                force.abs(),
                self.ball.limit
            )));
        }
        self.force = force;
        self.gravity = values.real(GRAVITY);
        if !self.ball.landed && self.ball.height <= 0.0 {
            event(format_args!("touch-down at t = {}", self.ball.time));
            self.ball.landed = true;
            self.ball.height = 0.0;
            self.ball.velocity = 0.0;
            return Ok(true);
        }
        Ok(false)
    }

    fn me_completed_step(&mut self) {
        self.completed_steps += 1;
    }

    fn me_sync(&mut self, values: &mut Values) -> Result<(), ModelError> {
        self.force = values.real(FORCE);
        self.gravity = values.real(GRAVITY);
        self.ball.acceleration = self.acceleration();
        self.ball.write(values);
        let mut dx = [0.0; 2];
        self.me_derivatives(&mut dx);
        values.set_real(HEIGHT_RATE, dx[0]);
        values.set_real(ACCELERATION, dx[1]);
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        self.ball.serialize(out);
        out.extend_from_slice(&self.gravity.to_bits().to_le_bytes());
        out.extend_from_slice(&self.force.to_bits().to_le_bytes());
        out.extend_from_slice(&self.completed_steps.to_le_bytes());
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let n = bytes.len();
        if n < 20 {
            return Err(ModelError(format!("MeBall: malformed state of {n} bytes")));
        }
        let (ball, tail) = bytes.split_at(n - 20);
        let f = |i: usize| f64::from_bits(u64::from_le_bytes(tail[i..i + 8].try_into().unwrap()));
        Ok(MeBall {
            ball: FallingMass::deserialize(ball)?,
            gravity: f(0),
            force: f(8),
            completed_steps: u32::from_le_bytes(tail[16..20].try_into().unwrap()),
        })
    }
}
