//! The real table of TramcarBrake (`src/variables.rs`) through the modelDescription writer: it
//! validates, and the XML says what issue 3 asks of it. (It lived in `modelDescription/tests`
//! and read the table through a `#[path]` into this crate; here it needs none.)

use model_description::schema::TypeElement;
use model_description::{
    guid_of, model_description_xml, parse_model_description, validate_table, Causality,
};
use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

#[test]
fn the_table_validates() {
    validate_table(&MODEL_INFO, VARIABLES).unwrap();
}

#[test]
fn the_xml_has_every_variable_and_the_required_attributes() {
    let guid = guid_of(&MODEL_INFO, VARIABLES);
    let md =
        parse_model_description(&model_description_xml(&MODEL_INFO, VARIABLES, &guid)).unwrap();
    assert_eq!(md.guid, guid);
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    let cs = md.co_simulation.unwrap();
    assert_eq!(cs.model_identifier, "TramcarBrake");
    let caps = MODEL_INFO.capabilities;
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(
        cs.can_get_and_set_fmu_state,
        Some(caps.can_get_and_set_fmu_state)
    );
    assert_eq!(
        cs.can_serialize_fmu_state,
        Some(caps.can_serialize_fmu_state)
    );
    assert_eq!(cs.can_interpolate_inputs, Some(caps.can_interpolate_inputs));
    assert_eq!(
        cs.max_output_derivative_order,
        Some(caps.max_output_derivative_order)
    );

    // DefaultExperiment 0 to 10 s, step 0.01 s (issue 3).
    let de = md.default_experiment.unwrap();
    assert_eq!(de.start_time.map(|x| x.0), Some(0.0));
    assert_eq!(de.stop_time.map(|x| x.0), Some(10.0));
    assert_eq!(de.step_size.map(|x| x.0), Some(0.01));

    // deg on a rad base unit with the exact factor.
    let units = md.unit_definitions.unwrap().units;
    let deg = units
        .iter()
        .find(|u| u.name == "deg")
        .unwrap()
        .base_unit
        .clone()
        .unwrap();
    assert_eq!(deg.rad, Some(1));
    assert_eq!(deg.factor.map(|f| f.0), Some(std::f64::consts::PI / 180.0));

    // Every unit a variable uses is declared.
    let vars = md.model_variables.variables;
    assert_eq!(vars.len(), VARIABLES.len());
    for v in &vars {
        if let TypeElement::Real(r) = &v.value {
            let u = r
                .unit
                .as_deref()
                .unwrap_or_else(|| panic!("{} has no unit", v.name));
            assert!(
                units.iter().any(|d| d.name == u),
                "{}: unit {u} not declared",
                v.name
            );
        }
    }

    // Every output is in Outputs; outputs, calculated parameters and the continuous states
    // and state derivatives (all initial calculated) are InitialUnknowns, in ascending index.
    let outputs: Vec<u32> = md
        .model_structure
        .outputs
        .unwrap()
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    let expected: Vec<u32> = (1..=VARIABLES.len() as u32)
        .filter(|i| VARIABLES[*i as usize - 1].causality == Causality::Output)
        .collect();
    assert_eq!(outputs, expected);
    let initial: Vec<u32> = md
        .model_structure
        .initial_unknowns
        .unwrap()
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert!(initial.windows(2).all(|w| w[0] < w[1]), "{initial:?}");
    for (i, v) in VARIABLES.iter().enumerate() {
        let listed = initial.contains(&(i as u32 + 1));
        let is_state = VARIABLES.iter().any(|d| d.derivative_of == Some(v.name));
        let should = matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) || v.derivative_of.is_some()
            || is_state;
        assert_eq!(listed, should, "{}", v.name);
    }
}
