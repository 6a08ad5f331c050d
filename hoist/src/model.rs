//! `HoistWinch`: the hoist physics behind the generic FMI layer's [`Model`] trait. Reads the
//! parameters and inputs from the variable values, runs [`Hoist`], writes the outputs back.
//! Only the mapping between the table and the physics lives here.

use crate::generated::{vr, GUID};
use crate::physics::{Hoist, HoistError, Outputs, Params};
use crate::variables::{MODEL_INFO, VARIABLES};
use fmi_layer::model::{Model, ModelError, Values};
use model_description::{ModelInfo, VarDef};

/// The FMU's model: one hoist run and the FMI start time it is offset by.
#[derive(Clone, Debug, PartialEq)]
pub struct HoistWinch {
    hoist: Hoist,
    /// FMI time of the physics' t = 0.
    start_time: f64,
}

/// Physics parameter (Rust field name) -> FMI variable, for messages in the table's words.
const PARAMETER_NAMES: &[(&str, u32)] = &[
    ("drum_radius", vr::DRUM_RADIUS),
    ("drum_inertia", vr::DRUM_INERTIA),
    ("max_torque", vr::MOTOR_MAX_TORQUE),
    ("proportional_gain", vr::MOTOR_PROPORTIONAL_GAIN),
    ("integral_gain", vr::MOTOR_INTEGRAL_GAIN),
    ("speed_setpoint", vr::HOIST_SPEED_SETPOINT),
    ("ramp_time", vr::HOIST_RAMP_TIME),
    ("rope_axial_stiffness", vr::ROPE_AXIAL_STIFFNESS),
    ("rope_free_length", vr::ROPE_FREE_LENGTH),
    ("rope_damping", vr::ROPE_DAMPING),
    ("rope_initial_tension", vr::ROPE_INITIAL_TENSION),
    ("failure_time", vr::FAILURE_TIME),
];

/// The physics parameters from the current variable values.
pub fn params_from(values: &Values) -> Params {
    Params {
        drum_radius: values.real(vr::DRUM_RADIUS),
        drum_inertia: values.real(vr::DRUM_INERTIA),
        max_torque: values.real(vr::MOTOR_MAX_TORQUE),
        proportional_gain: values.real(vr::MOTOR_PROPORTIONAL_GAIN),
        integral_gain: values.real(vr::MOTOR_INTEGRAL_GAIN),
        speed_setpoint: values.real(vr::HOIST_SPEED_SETPOINT),
        ramp_time: values.real(vr::HOIST_RAMP_TIME),
        rope_axial_stiffness: values.real(vr::ROPE_AXIAL_STIFFNESS),
        rope_free_length: values.real(vr::ROPE_FREE_LENGTH),
        rope_damping: values.real(vr::ROPE_DAMPING),
        rope_initial_tension: values.real(vr::ROPE_INITIAL_TENSION),
        failure_time: values.real(vr::FAILURE_TIME),
    }
}

fn fmi_name(field: &str) -> &'static str {
    PARAMETER_NAMES
        .iter()
        .find(|(f, _)| *f == field)
        .map_or("?", |&(_, v)| VARIABLES[v as usize].name)
}

fn model_error(e: HoistError) -> ModelError {
    match e {
        HoistError::Param(p) => ModelError(format!(
            "parameter {} = {} is not allowed: it must be {}",
            fmi_name(p.parameter),
            p.value,
            p.allowed
        )),
        other => ModelError(other.to_string()),
    }
}

fn write_outputs(values: &mut Values, o: &Outputs) {
    values.set_real(vr::HOIST_FORCE, o.hoist_force);
    values.set_real(vr::ROPE_TENSION, o.tension);
    values.set_real(vr::ROPE_PEAK_TENSION, o.peak_tension);
    values.set_real(vr::ROPE_STRETCH, o.stretch);
    values.set_real(vr::ROPE_PAYOUT, o.payout);
    values.set_real(vr::DRUM_SPEED, o.drum_speed);
    values.set_real(vr::DRUM_ROPE_SPEED, o.rope_speed);
    values.set_real(vr::HOIST_SPEED_REFERENCE, o.speed_reference);
    values.set_real(vr::MOTOR_TORQUE, o.torque);
    values.set_real(vr::MOTOR_POWER, o.power);
    values.set_boolean(vr::ROPE_SLACK, o.slack);
    values.set_boolean(vr::ROPE_FAILED, o.failed);
    values.set_boolean(vr::MOTOR_SATURATED, o.saturated);
}

impl HoistWinch {
    /// The physics run behind the FMU.
    pub fn hoist(&self) -> &Hoist {
        &self.hoist
    }
}

impl Model for HoistWinch {
    const INFO: ModelInfo = MODEL_INFO;
    const VARIABLES: &'static [VarDef] = VARIABLES;
    const GUID: &'static str = GUID;

    /// The tolerance is not used: the hoist integrates with fixed RK4 sub-steps.
    fn initialize(
        values: &mut Values,
        start_time: f64,
        _tolerance: Option<f64>,
    ) -> Result<Self, ModelError> {
        let params = params_from(values);
        let hoist = Hoist::new(
            params,
            values.real(vr::CAR_POSITION),
            values.real(vr::CAR_VELOCITY),
        )
        .map_err(model_error)?;
        values.set_real(vr::ROPE_STIFFNESS, params.rope_stiffness());
        values.set_real(vr::MOTOR_MAX_ROPE_PULL, params.max_rope_pull());
        write_outputs(values, &hoist.outputs());
        Ok(HoistWinch { hoist, start_time })
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError> {
        let mut next = self.hoist.clone();
        next.set_car(values.real(vr::CAR_POSITION), values.real(vr::CAR_VELOCITY))
            .map_err(model_error)?;
        next.advance_to(t_end - self.start_time, event)
            .map_err(model_error)?;
        self.hoist = next;
        write_outputs(values, &self.hoist.outputs());
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.start_time.to_le_bytes());
        self.hoist.to_bytes(out);
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        if bytes.len() < 8 {
            return Err(ModelError("model state truncated".into()));
        }
        let start_time = f64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
        let hoist = Hoist::from_bytes(&bytes[8..]).map_err(ModelError)?;
        Ok(HoistWinch { hoist, start_time })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::{Causality, VarType};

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
            assert_eq!(var.ty, VarType::Real, "{field}");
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
        values.set_real(vr::DRUM_RADIUS, 0.0);
        let e = HoistWinch::initialize(&mut values, 0.0, None).unwrap_err();
        assert!(e.0.contains("drum.radius"), "{e}");
    }

    #[test]
    fn initialization_takes_the_car_where_it_stands() {
        let mut values = Values::from_table(VARIABLES);
        values.set_real(vr::CAR_POSITION, -30.0);
        let mut m = HoistWinch::initialize(&mut values, 10.0, None).unwrap();
        assert_eq!(values.real(vr::HOIST_FORCE), -10000.0);
        assert_eq!(values.real(vr::ROPE_STIFFNESS), 2.0e5);
        assert_eq!(values.real(vr::MOTOR_MAX_ROPE_PULL), 25000.0);
        // the car still at -30 m after 1 s (FMI time 11 s): the drum has hauled in rope, so the
        // tension rose; the FMI start time offsets the physics time
        m.do_step(&mut values, 11.0, &mut |_| {}).unwrap();
        assert_eq!(m.hoist().time(), 1.0);
        assert!(values.real(vr::ROPE_TENSION) > 10000.0);
        assert!(values.real(vr::ROPE_PAYOUT) < 0.0);
        assert_eq!(values.real(vr::HOIST_SPEED_REFERENCE), -0.5);
    }

    #[test]
    fn a_failed_step_leaves_the_model_unchanged() {
        let mut values = Values::from_table(VARIABLES);
        values.set_real(vr::ROPE_FREE_LENGTH, 1.0);
        values.set_real(vr::HOIST_RAMP_TIME, 0.0);
        let mut m = HoistWinch::initialize(&mut values, 0.0, None).unwrap();
        // the car comes up with the rope at the hauling speed
        values.set_real(vr::CAR_VELOCITY, -1.0);
        let (m0, v0) = (m.clone(), values.clone());
        let e = m.do_step(&mut values, 5.0, &mut |_| {}).unwrap_err();
        assert!(e.0.contains("wound in"), "{e}");
        assert_eq!(m, m0);
        assert_eq!(values, v0);
    }

    #[test]
    fn serialization_round_trip_continues_identically() {
        let mut values = Values::from_table(VARIABLES);
        let mut m = HoistWinch::initialize(&mut values, 0.0, None).unwrap();
        values.set_real(vr::CAR_VELOCITY, -0.2);
        m.do_step(&mut values, 0.37, &mut |_| {}).unwrap();
        let mut bytes = vec![];
        m.serialize(&mut bytes);
        let mut copy = HoistWinch::deserialize(&bytes).unwrap();
        assert_eq!(copy, m);
        let mut v2 = values.clone();
        m.do_step(&mut values, 2.0, &mut |_| {}).unwrap();
        copy.do_step(&mut v2, 2.0, &mut |_| {}).unwrap();
        assert_eq!(values, v2);
        assert!(HoistWinch::deserialize(&bytes[..bytes.len() - 3]).is_err());
    }
}
