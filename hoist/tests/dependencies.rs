//! The `InitialUnknowns` of HoistWinch against its physics: every initial unknown has a
//! `dependencies` list (issue 21), and each list is exactly what the value at the start is
//! computed from, each parameter and input perturbed alone at several starts
//! (fmi_layer::dependencies). HoistWinch has no Model Exchange, so its `Outputs` lists (no
//! direct feed-through: all empty) have no state to be checked at.

use fmi_layer::dependencies::check_initial_unknowns;
use fmi_layer::model::Value;
use hoist_winch::generated::vr;
use hoist_winch::model::HoistWinch;
use hoist_winch::variables::{MODEL_INFO, VARIABLES};
use model_description::{
    fmi3_model_description_xml, guid_of, instantiation_token_of, is_initial_unknown,
    model_description_xml, parse_fmi3_model_description, parse_model_description,
};

#[test]
fn every_initial_unknown_has_exactly_the_dependencies_of_the_physics() {
    // the default start (the drum holds the car, the reference ramps from 0), a car that
    // moves at the start, a step of the reference, a rope without tension, a rope failed at
    // the start, a motor too weak to hold the car
    let probes: Vec<Vec<(u32, Value)>> = vec![
        vec![],
        vec![
            (vr::CAR_VELOCITY, Value::Real(0.5)),
            (vr::CAR_POSITION, Value::Real(-3.0)),
        ],
        vec![(vr::HOIST_RAMP_TIME, Value::Real(0.0))],
        vec![(vr::ROPE_INITIAL_TENSION, Value::Real(0.0))],
        vec![(vr::FAILURE_TIME, Value::Real(0.0))],
        vec![(vr::MOTOR_MAX_TORQUE, Value::Real(5000.0))],
        vec![
            (vr::HOIST_RAMP_TIME, Value::Real(0.0)),
            (vr::CAR_VELOCITY, Value::Real(-0.5)),
        ],
    ];
    let probes: Vec<&[(u32, Value)]> = probes.iter().map(|p| p.as_slice()).collect();
    let errors = check_initial_unknowns::<HoistWinch>(&probes, 0.0);
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn both_xmls_give_every_initial_unknown_a_dependencies_list() {
    let expected = VARIABLES
        .iter()
        .filter(|v| is_initial_unknown(v, VARIABLES))
        .count();
    let guid = guid_of(&MODEL_INFO, VARIABLES);
    let md2 =
        parse_model_description(&model_description_xml(&MODEL_INFO, VARIABLES, &guid)).unwrap();
    let initial = md2.model_structure.initial_unknowns.unwrap().unknowns;
    assert_eq!(initial.len(), expected);
    for u in &initial {
        assert!(u.dependencies.is_some(), "FMI 2.0: index {}", u.index);
    }
    let token = instantiation_token_of(&MODEL_INFO, VARIABLES);
    let md3 =
        parse_fmi3_model_description(&fmi3_model_description_xml(&MODEL_INFO, VARIABLES, &token))
            .unwrap();
    assert_eq!(md3.model_structure.initial_unknowns.len(), expected);
    for u in &md3.model_structure.initial_unknowns {
        assert!(
            u.dependencies.is_some(),
            "FMI 3.0: vr {}",
            u.value_reference
        );
    }
}
