//! The `ModelStructure` of TramcarBrake against the physics: every initial unknown has a
//! `dependencies` list (issue 21: OMSimulator took `tramcar.velocity`, which had none, to
//! depend on everything and reported an algebraic loop in HoistRunaway.ssp), and every list,
//! of the initial unknowns, the outputs and the state derivatives, is exactly what the values
//! the FMU computes depend on: each known perturbed alone (fmi_layer::dependencies).

use fmi_layer::dependencies::{check_initial_unknowns, check_outputs_and_derivatives};
use fmi_layer::model::{Model, Value, Values};
use model_description::{
    fmi3_model_description_xml, guid_of, instantiation_token_of, is_initial_unknown,
    model_description_xml, parse_fmi3_model_description, parse_model_description,
};
use tramcar_brake::generated::vr;
use tramcar_brake::model::TramcarBrake;
use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

/// The probe points of the initial unknowns: the default experiment (the car starts at the
/// door: the impact is the first event, at t = 0), a car that starts before the door, one
/// that starts there at rest, one on a flat incline held by stiction with an external force,
/// a rope without preload and with fade.
fn initial_probes() -> Vec<Vec<(u32, Value)>> {
    vec![
        vec![],
        vec![(vr::TRAMCAR_START_POSITION, Value::Real(-2.0))],
        vec![(vr::TRAMCAR_INITIAL_VELOCITY, Value::Real(0.0))],
        vec![
            (vr::TRAMCAR_START_POSITION, Value::Real(-2.0)),
            (vr::TRAMCAR_INITIAL_VELOCITY, Value::Real(0.0)),
            (vr::SHAFT_ANGLE, Value::Real(0.5)),
            (vr::EXTERNAL_FORCE, Value::Real(-100.0)),
        ],
        vec![
            (vr::ROPE_PRELOAD, Value::Real(0.0)),
            (vr::ABSORBER_FRICTION_FADE, Value::Real(1e-3)),
        ],
        // an external force at the impact
        vec![(vr::EXTERNAL_FORCE, Value::Real(500.0))],
        // the rope damping below its clamp at the impact, and rollers that slip at once
        vec![(vr::ROPE_DAMPING, Value::Real(100.0))],
        vec![(vr::ABSORBER_SPRING_PRELOAD, Value::Real(500.0))],
        vec![
            (vr::ABSORBER_SPRING_PRELOAD, Value::Real(500.0)),
            (vr::ROPE_DAMPING, Value::Real(100.0)),
            (vr::ABSORBER_FRICTION_FADE, Value::Real(1e-3)),
        ],
    ]
}

#[test]
fn every_initial_unknown_has_exactly_the_dependencies_of_the_physics() {
    let probes = initial_probes();
    let probes: Vec<&[(u32, Value)]> = probes.iter().map(|p| p.as_slice()).collect();
    let errors = check_initial_unknowns::<TramcarBrake>(&probes, 0.0);
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// A model of the default experiment advanced to `t` (Co-Simulation steps), as a Model
/// Exchange master would find it there, with its values.
fn at(t: f64, start: &[(u32, Value)]) -> (TramcarBrake, Values) {
    let mut values = Values::from_table(VARIABLES);
    for &(r, v) in start {
        values.0[r as usize] = v;
    }
    let mut m = TramcarBrake::initialize(&mut values, 0.0, None).unwrap();
    if t > 0.0 {
        m.do_step(&mut values, t, &mut |_| {}).unwrap();
    }
    (m, values)
}

#[test]
fn every_output_and_state_derivative_has_exactly_the_dependencies_of_the_physics() {
    // the modes of the default experiment: impact and braking with slipping rollers and a
    // taut rope (0.2 s), the rollers stuck and the car moving (about 0.9 s), rocking on the
    // rope (1.5 s), at rest (8 s); and the approach of a car before the door
    let mut probes: Vec<(TramcarBrake, Values)> = [0.0, 0.2, 0.5, 0.85, 0.9, 1.5, 3.0, 8.0]
        .iter()
        .map(|&t| at(t, &[]))
        .collect();
    probes.push(at(0.1, &[(vr::TRAMCAR_START_POSITION, Value::Real(-2.0))]));
    probes.push(at(
        0.3,
        &[
            (vr::ABSORBER_FRICTION_FADE, Value::Real(1e-3)),
            (vr::EXTERNAL_FORCE, Value::Real(500.0)),
        ],
    ));
    let errors = check_outputs_and_derivatives(&probes);
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// Both standards' modelDescription.xml give every initial unknown a `dependencies`
/// attribute (the lists themselves are the table's, checked above).
#[test]
fn both_xmls_give_every_initial_unknown_a_dependencies_list() {
    let guid = guid_of(&MODEL_INFO, VARIABLES);
    let md2 =
        parse_model_description(&model_description_xml(&MODEL_INFO, VARIABLES, &guid)).unwrap();
    let initial = md2.model_structure.initial_unknowns.unwrap().unknowns;
    let expected = VARIABLES
        .iter()
        .filter(|v| is_initial_unknown(v, VARIABLES))
        .count();
    assert_eq!(initial.len(), expected);
    for u in &initial {
        assert!(
            u.dependencies.is_some(),
            "FMI 2.0: InitialUnknown index {} has no dependencies",
            u.index
        );
    }
    let token = instantiation_token_of(&MODEL_INFO, VARIABLES);
    let md3 =
        parse_fmi3_model_description(&fmi3_model_description_xml(&MODEL_INFO, VARIABLES, &token))
            .unwrap();
    let initial3 = md3.model_structure.initial_unknowns;
    assert_eq!(initial3.len(), expected);
    for u in &initial3 {
        assert!(
            u.dependencies.is_some(),
            "FMI 3.0: InitialUnknown vr {} has no dependencies",
            u.value_reference
        );
    }
}
