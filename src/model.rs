//! `TramcarBrake`: the arrest physics behind the generic FMI layer's [`Model`] trait. Reads the
//! parameters from the variable values, runs [`Arrest`], writes the outputs back. No FMI calls
//! here and no physics either: only the mapping between the table and the physics.

use crate::fmi::model::{Model, ModelError, Values};
use crate::generated::{vr, GUID};
use crate::physics::{Arrest, Outputs, Params, Report};
use crate::variables::{MODEL_INFO, VARIABLES};
use model_description::{ModelInfo, VarDef};

/// The FMU's model: one arrest run and the FMI start time it is offset by.
#[derive(Clone, Debug, PartialEq)]
pub struct TramcarBrake {
    run: Arrest,
    /// FMI time of the physics' t = 0.
    start_time: f64,
    /// d(externalForce)/dt for the next step (fmi2SetRealInputDerivatives), N/s.
    force_slope: f64,
}

/// The physics state behind each Model-Exchange state, in the table's order of the state
/// derivatives (checked by a test).
const ME_STATES: [usize; crate::physics::NS] = {
    use crate::physics::state::*;
    [
        POSITION,
        VELOCITY,
        PAYOUT,
        STRETCH,
        PAYOUT_SPEED,
        ABSORBER_WORK,
        PLATE_TEMPERATURE,
        TRACK_WORK,
        EXTERNAL_WORK,
        DAMPING_WORK,
        NEGLECTED_WORK,
    ]
};

/// Physics parameter (Rust field name) -> FMI variable, for messages in the table's words.
const PARAMETER_NAMES: &[(&str, u32)] = &[
    ("mass", vr::TRAMCAR_MASS),
    ("initial_velocity", vr::TRAMCAR_INITIAL_VELOCITY),
    ("start_position", vr::TRAMCAR_START_POSITION),
    ("shaft_angle_deg", vr::SHAFT_ANGLE),
    ("travel_resistance", vr::SHAFT_TRAVEL_RESISTANCE),
    ("gravity", vr::SHAFT_GRAVITY),
    ("door_mass", vr::DOOR_MASS),
    ("absorber_count", vr::ABSORBER_COUNT),
    ("roller_radius", vr::ABSORBER_ROLLER_RADIUS),
    ("roller_inertia", vr::ABSORBER_ROLLER_INERTIA),
    ("friction_surfaces", vr::ABSORBER_FRICTION_SURFACES),
    ("friction_coefficient", vr::ABSORBER_FRICTION_COEFFICIENT),
    ("static_friction_ratio", vr::ABSORBER_STATIC_FRICTION_RATIO),
    ("friction_radius", vr::ABSORBER_FRICTION_RADIUS),
    ("spring_preload", vr::ABSORBER_SPRING_PRELOAD),
    ("heat_capacity", vr::ABSORBER_HEAT_CAPACITY),
    ("ambient_temperature", vr::ABSORBER_AMBIENT_TEMPERATURE),
    ("friction_fade", vr::ABSORBER_FRICTION_FADE),
    ("rope_preload", vr::ROPE_PRELOAD),
    ("rope_axial_stiffness", vr::ROPE_AXIAL_STIFFNESS),
    ("rope_free_length", vr::ROPE_FREE_LENGTH),
    ("rope_damping", vr::ROPE_DAMPING),
    ("rope_linear_density", vr::ROPE_LINEAR_DENSITY),
    ("rope_reserve", vr::ROPE_RESERVE),
    ("rope_breaking_force", vr::ROPE_BREAKING_FORCE),
];

/// The physics parameters from the current variable values.
pub fn params_from(values: &Values) -> Params {
    let count = |v: u32| u32::try_from(values.integer(v)).unwrap_or(0);
    Params {
        mass: values.real(vr::TRAMCAR_MASS),
        initial_velocity: values.real(vr::TRAMCAR_INITIAL_VELOCITY),
        start_position: values.real(vr::TRAMCAR_START_POSITION),
        shaft_angle_deg: values.real(vr::SHAFT_ANGLE),
        travel_resistance: values.real(vr::SHAFT_TRAVEL_RESISTANCE),
        gravity: values.real(vr::SHAFT_GRAVITY),
        door_mass: values.real(vr::DOOR_MASS),
        absorber_count: count(vr::ABSORBER_COUNT),
        roller_radius: values.real(vr::ABSORBER_ROLLER_RADIUS),
        roller_inertia: values.real(vr::ABSORBER_ROLLER_INERTIA),
        friction_surfaces: count(vr::ABSORBER_FRICTION_SURFACES),
        friction_coefficient: values.real(vr::ABSORBER_FRICTION_COEFFICIENT),
        static_friction_ratio: values.real(vr::ABSORBER_STATIC_FRICTION_RATIO),
        friction_radius: values.real(vr::ABSORBER_FRICTION_RADIUS),
        spring_preload: values.real(vr::ABSORBER_SPRING_PRELOAD),
        heat_capacity: values.real(vr::ABSORBER_HEAT_CAPACITY),
        ambient_temperature: values.real(vr::ABSORBER_AMBIENT_TEMPERATURE),
        friction_fade: values.real(vr::ABSORBER_FRICTION_FADE),
        rope_preload: values.real(vr::ROPE_PRELOAD),
        rope_axial_stiffness: values.real(vr::ROPE_AXIAL_STIFFNESS),
        rope_free_length: values.real(vr::ROPE_FREE_LENGTH),
        rope_damping: values.real(vr::ROPE_DAMPING),
        rope_linear_density: values.real(vr::ROPE_LINEAR_DENSITY),
        rope_reserve: values.real(vr::ROPE_RESERVE),
        rope_breaking_force: values.real(vr::ROPE_BREAKING_FORCE),
    }
}

fn fmi_name(field: &str) -> &'static str {
    PARAMETER_NAMES
        .iter()
        .find(|(f, _)| *f == field)
        .map_or("tolerance", |&(_, v)| VARIABLES[v as usize].name)
}

/// Everything the model reports, from the run at its current time.
fn write_run(values: &mut Values, run: &Arrest) {
    let Report {
        outputs,
        energy: e,
        rates: r,
        stretch,
    } = run.report();
    write_outputs(values, &outputs);
    values.set_real(vr::ROPE_STRETCH, stretch);
    values.set_real(vr::ROPE_STRETCH_RATE, r.stretch_rate);
    values.set_real(vr::ROPE_PAYOUT_ACCELERATION, r.payout_acceleration);
    values.set_real(vr::ABSORBER_ABSORBED_POWER, r.absorbed_power);
    values.set_real(vr::ABSORBER_HEATING_RATE, r.heating_rate);
    values.set_real(vr::ENERGY_TRACK_RESISTANCE, e.track_resistance);
    values.set_real(vr::ENERGY_TRACK_RESISTANCE_POWER, r.track_resistance_power);
    values.set_real(vr::ENERGY_EXTERNAL_WORK, e.external_work);
    values.set_real(vr::ENERGY_EXTERNAL_POWER, r.external_power);
    values.set_real(vr::ENERGY_ROPE_DAMPING, e.rope_damping);
    values.set_real(vr::ENERGY_ROPE_DAMPING_POWER, r.rope_damping_power);
    values.set_real(vr::ENERGY_NEGLECTED_TERMS, e.neglected_terms);
    values.set_real(vr::ENERGY_NEGLECTED_TERMS_POWER, r.neglected_terms_power);
}

fn write_outputs(values: &mut Values, o: &Outputs) {
    values.set_real(vr::BRAKING_DISTANCE, o.braking_distance);
    values.set_real(vr::ROPE_FORCE, o.rope_force);
    values.set_real(vr::PEAK_ROPE_FORCE, o.peak_rope_force);
    values.set_real(vr::TRAMCAR_POSITION, o.position);
    values.set_real(vr::TRAMCAR_VELOCITY, o.velocity);
    values.set_real(vr::TRAMCAR_ACCELERATION, o.acceleration);
    values.set_real(vr::PEAK_DECELERATION, o.peak_deceleration);
    values.set_real(vr::ROPE_PAYOUT, o.payout);
    values.set_real(vr::ROPE_PAYOUT_SPEED, o.payout_speed);
    values.set_real(vr::ABSORBER_ABSORBED_ENERGY, o.absorbed_energy);
    values.set_real(vr::ABSORBER_PLATE_TEMPERATURE, o.plate_temperature);
    values.set_real(vr::ARREST_TIME, o.arrest_time);
    values.set_boolean(vr::ABSORBER_SLIPPING, o.slipping);
    values.set_boolean(vr::ROPE_SLACK, o.slack);
    values.set_boolean(vr::ARRESTED, o.arrested);
    values.set_boolean(vr::ROPE_EXHAUSTED, o.exhausted);
    values.set_boolean(vr::ROPE_BROKEN, o.broken);
}

fn write_calculated(values: &mut Values, p: &Params) {
    values.set_real(vr::ABSORBER_BRAKING_FORCE, p.braking_force());
    values.set_real(vr::ABSORBER_BREAKAWAY_FORCE, p.breakaway_force());
    values.set_real(vr::ROPE_STIFFNESS, p.rope_stiffness());
    values.set_real(vr::GRAVITY_DRIVE, p.gravity_drive());
    values.set_real(
        vr::ESTIMATED_BRAKING_DISTANCE,
        p.estimated_braking_distance(),
    );
}

fn model_error(e: crate::physics::SimError) -> ModelError {
    match e {
        crate::physics::SimError::Param(p) => ModelError(format!(
            "parameter {} = {} is not allowed: it must be {}",
            fmi_name(p.parameter),
            p.value,
            p.allowed
        )),
        other => ModelError(other.to_string()),
    }
}

impl TramcarBrake {
    /// The physics run behind the FMU (for tests and the energy account).
    pub fn run(&self) -> &Arrest {
        &self.run
    }
}

impl Model for TramcarBrake {
    const INFO: ModelInfo = MODEL_INFO;
    const VARIABLES: &'static [VarDef] = VARIABLES;
    const GUID: &'static str = GUID;

    fn initialize(
        values: &mut Values,
        start_time: f64,
        tolerance: Option<f64>,
    ) -> Result<Self, ModelError> {
        let params = params_from(values);
        let rtol = tolerance.unwrap_or(Arrest::DEFAULT_TOLERANCE);
        let mut run = Arrest::new(params, rtol).map_err(model_error)?;
        run.set_external_force(values.real(vr::EXTERNAL_FORCE), &mut |_| {})
            .map_err(model_error)?;
        write_calculated(values, &params);
        write_run(values, &run);
        Ok(TramcarBrake {
            run,
            start_time,
            force_slope: 0.0,
        })
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError> {
        let force = values.real(vr::EXTERNAL_FORCE);
        let t = t_end - self.start_time;
        let input = self.run.input();
        let unchanged = force.to_bits() == input.value.to_bits()
            && self.force_slope == 0.0
            && input.slope == 0.0;
        if unchanged {
            // `advance_to` leaves the run unchanged when it fails.
            self.run.advance_to(t, event).map_err(model_error)?;
        } else {
            let mut next = self.run.clone();
            next.set_input(force, self.force_slope, event)
                .map_err(model_error)?;
            next.advance_to(t, event).map_err(model_error)?;
            self.run = next;
        }
        // input derivatives hold for one communication step
        self.force_slope = 0.0;
        write_run(values, &self.run);
        Ok(())
    }

    fn set_input_derivative(&mut self, v: u32, order: i32, value: f64) -> Result<(), ModelError> {
        match (v, order) {
            (vr::EXTERNAL_FORCE, 1) => {
                self.force_slope = value;
                Ok(())
            }
            _ => Err(ModelError(format!(
                "only the first derivative of externalForce can be set, not order {order} of {} (vr {v})",
                VARIABLES.get(v as usize).map_or("?", |d| d.name)
            ))),
        }
    }

    fn output_derivative(&self, v: u32, order: i32) -> Result<f64, ModelError> {
        let r = self.run.rates();
        Ok(match (v, order) {
            (vr::TRAMCAR_POSITION, 1) => r.velocity,
            (vr::TRAMCAR_POSITION, 2) | (vr::TRAMCAR_VELOCITY, 1) => r.acceleration,
            (vr::ROPE_PAYOUT, 1) => r.payout_speed,
            (vr::ROPE_PAYOUT, 2) | (vr::ROPE_PAYOUT_SPEED, 1) => r.payout_acceleration,
            (vr::BRAKING_DISTANCE, 1) => r.braking_distance_rate,
            (vr::ABSORBER_ABSORBED_ENERGY, 1) => r.absorbed_power,
            (vr::ABSORBER_PLATE_TEMPERATURE, 1) => r.heating_rate,
            // piecewise constant between events
            (vr::ARREST_TIME, 1) => 0.0,
            _ => {
                return Err(ModelError(format!(
                    "the derivative of order {order} of {} (vr {v}) is not known; known: tramcar.position (1, 2), tramcar.velocity (1), rope.payout (1, 2), rope.payoutSpeed (1), brakingDistance (1), absorber.absorbedEnergy (1), absorber.plateTemperature (1), arrestTime (1)",
                    VARIABLES.get(v as usize).map_or("?", |d| d.name)
                )))
            }
        })
    }

    fn inputs_changed(&mut self, values: &mut Values) -> Result<(), ModelError> {
        // the same cut at the communication point that the next do_step would make
        let mut next = self.run.clone();
        next.set_input(
            values.real(vr::EXTERNAL_FORCE),
            self.force_slope,
            &mut |_| {},
        )
        .map_err(model_error)?;
        write_run(values, &next);
        self.run = next;
        Ok(())
    }

    fn me_states(&self, x: &mut [f64]) {
        let y = self.run.me_states();
        for (xi, &k) in x.iter_mut().zip(&ME_STATES) {
            *xi = y[k];
        }
    }

    fn me_nominals(&self, nominal: &mut [f64]) {
        let n = self.run.me_nominals();
        for (ni, &k) in nominal.iter_mut().zip(&ME_STATES) {
            *ni = n[k];
        }
    }

    fn me_set_time(&mut self, t: f64) -> Result<(), ModelError> {
        self.run
            .me_set_time(t - self.start_time)
            .map_err(model_error)
    }

    fn me_set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        let mut y = self.run.me_states();
        for (&xi, &k) in x.iter().zip(&ME_STATES) {
            y[k] = xi;
        }
        let t = self.run.time();
        self.run.me_set(t, &y).map_err(model_error)
    }

    fn me_derivatives(&self, dx: &mut [f64]) {
        let d = self.run.me_derivatives();
        for (di, &k) in dx.iter_mut().zip(&ME_STATES) {
            *di = d[k];
        }
    }

    fn me_event_indicators(&self, z: &mut [f64]) {
        z.copy_from_slice(&self.run.me_event_indicators());
    }

    fn me_event_update(
        &mut self,
        values: &Values,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<bool, ModelError> {
        let mut next = self.run.clone();
        next.set_external_force(values.real(vr::EXTERNAL_FORCE), event)
            .map_err(model_error)?;
        let changed = next.me_event_update(event).map_err(model_error)?;
        self.run = next;
        Ok(changed)
    }

    fn me_completed_step(&mut self) {
        self.run.me_completed_step();
    }

    fn me_sync(&mut self, values: &mut Values) -> Result<(), ModelError> {
        self.run
            .me_set_input(values.real(vr::EXTERNAL_FORCE))
            .map_err(model_error)?;
        write_run(values, &self.run);
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.start_time.to_le_bytes());
        out.extend_from_slice(&self.force_slope.to_le_bytes());
        self.run.to_bytes(out);
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        if bytes.len() < 16 {
            return Err(ModelError("model state truncated".into()));
        }
        let start_time = f64::from_le_bytes(bytes[..8].try_into().unwrap());
        let force_slope = f64::from_le_bytes(bytes[8..16].try_into().unwrap());
        let run = Arrest::from_bytes(&bytes[16..]).map_err(ModelError)?;
        Ok(TramcarBrake {
            run,
            start_time,
            force_slope,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::{Causality, VarType};

    #[test]
    fn model_exchange_states_follow_the_tables_derivatives() {
        let states: Vec<&str> = VARIABLES.iter().filter_map(|v| v.derivative_of).collect();
        assert_eq!(states.len(), ME_STATES.len());
        // the physics state each table state stands for, checked through the outputs
        let mut values = Values::from_table(VARIABLES);
        let mut m = TramcarBrake::initialize(&mut values, 0.0, None).unwrap();
        m.do_step(&mut values, 0.3, &mut |_| {}).unwrap();
        let mut x = vec![0.0; ME_STATES.len()];
        m.me_states(&mut x);
        for (name, xi) in states.iter().zip(&x) {
            let def = VARIABLES.iter().find(|v| v.name == *name).unwrap();
            assert_eq!(values.real(def.vr), *xi, "{name}");
        }
    }

    #[test]
    fn a_new_input_shows_in_the_acceleration_at_once_and_changes_no_result() {
        let mut values = Values::from_table(VARIABLES);
        let mut a = TramcarBrake::initialize(&mut values, 0.0, None).unwrap();
        a.do_step(&mut values, 0.5, &mut |_| {}).unwrap();
        let mut b = a.clone();
        let mut vb = values.clone();
        let before = values.real(vr::TRAMCAR_ACCELERATION);
        // 10 kN uphill, set at the communication point
        values.set_real(vr::EXTERNAL_FORCE, -1e4);
        a.inputs_changed(&mut values).unwrap();
        let after = values.real(vr::TRAMCAR_ACCELERATION);
        assert!(after < before - 1.0, "{before} -> {after}");
        // the same input handed over only at the next step gives the same run
        vb.set_real(vr::EXTERNAL_FORCE, -1e4);
        a.do_step(&mut values, 1.5, &mut |_| {}).unwrap();
        b.do_step(&mut vb, 1.5, &mut |_| {}).unwrap();
        assert_eq!(values, vb);
    }

    #[test]
    fn table_start_values_are_the_physics_defaults() {
        let values = Values::from_table(VARIABLES);
        assert_eq!(params_from(&values), Params::default());
    }

    #[test]
    fn every_physics_parameter_maps_to_a_table_parameter() {
        for &(field, v) in PARAMETER_NAMES {
            let var = &VARIABLES[v as usize];
            assert_eq!(var.causality, Causality::Parameter, "{field}");
            assert!(matches!(var.ty, VarType::Real | VarType::Integer));
        }
        let n_params = VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .count();
        assert_eq!(n_params, PARAMETER_NAMES.len());
    }

    #[test]
    fn invalid_parameter_is_refused_in_the_tables_words() {
        let mut values = Values::from_table(VARIABLES);
        values.set_real(vr::ABSORBER_STATIC_FRICTION_RATIO, 0.5);
        let e = TramcarBrake::initialize(&mut values, 0.0, None).unwrap_err();
        assert!(e.0.contains("absorber.staticFrictionRatio"), "{e}");
    }

    #[test]
    fn serialization_round_trip_continues_identically() {
        let mut values = Values::from_table(VARIABLES);
        let mut m = TramcarBrake::initialize(&mut values, 0.0, None).unwrap();
        m.do_step(&mut values, 0.37, &mut |_| {}).unwrap();
        let mut bytes = vec![];
        m.serialize(&mut bytes);
        let mut copy = TramcarBrake::deserialize(&bytes).unwrap();
        assert_eq!(copy, m);
        let mut v2 = values.clone();
        m.do_step(&mut values, 2.0, &mut |_| {}).unwrap();
        copy.do_step(&mut v2, 2.0, &mut |_| {}).unwrap();
        assert_eq!(values, v2);
        assert!(TramcarBrake::deserialize(&bytes[..bytes.len() - 3]).is_err());
    }
}
