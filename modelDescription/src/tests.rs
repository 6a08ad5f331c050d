//! Unit tests over a small table of their own (the real table is tested in
//! `tests/tramcar_table.rs`). The test table is shared with the FMI 3.0 tests (`tests3.rs`).

use crate::schema::{TypeElement, XsDouble};
use crate::Deps::{All, Of};
use crate::*;
use quick_xml::events::Event;

pub(crate) const UNITS: &[UnitDef] = &[
    UnitDef::new("kg", 1, 0, 0, 0, 0),
    UnitDef::new("m", 0, 1, 0, 0, 0),
    UnitDef::new("N", 1, 1, -2, 0, 0),
    UnitDef::new("rad", 0, 0, 0, 0, 1),
    UnitDef::new("deg", 0, 0, 0, 0, 1).with_factor(0.017453292519943295),
];

pub(crate) const INFO: ModelInfo = ModelInfo {
    model_name: "Spring",
    model_identifier: "Spring",
    description: "A mass on a spring, for the tests",
    author: "tests",
    version: "1.2.3",
    units: UNITS,
    log_categories: &[
        (LogCategory::Events, "Events"),
        (LogCategory::Calls, "Calls"),
    ],
    default_start_time: 0.0,
    default_stop_time: 2.0,
    default_tolerance: 1e-6,
    default_step_size: 0.01,
    capabilities: Capabilities {
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: false,
        provides_directional_derivative: false,
    },
    model_exchange: None,
};

pub(crate) const VARS: &[VarDef] = &[
    VarDef::real_parameter(
        0,
        "body.mass",
        "kg",
        2.0,
        0.1,
        100.0,
        "Mass \"m\" of the body",
    ),
    VarDef::real_parameter(
        1,
        "spring.angle",
        "deg",
        30.0,
        0.0,
        90.0,
        "Angle <alpha> & more",
    ),
    VarDef::integer_parameter(2, "spring.count", 3, 1, 10, "Number of springs"),
    VarDef::calculated_parameter(
        3,
        "spring.stiffness",
        "N",
        Of(&["spring.count"]),
        "Total stiffness",
    ),
    VarDef::real_input(4, "force", "N", 0.0, -1e6, 1e6, "External force | pushing"),
    VarDef::real_output(
        5,
        "body.position",
        "m",
        Of(&[]),
        Of(&["body.mass"]),
        "Position",
    ),
    VarDef::real_output(
        6,
        "body.acceleration",
        "m",
        Of(&["force"]),
        All,
        "Acceleration",
    ),
    VarDef::boolean_output(7, "body.resting", All, "True at rest"),
];

fn xml() -> String {
    model_description_xml(&INFO, VARS, "{guid}")
}

/// A table with one row replaced.
fn with_row(i: usize, v: VarDef) -> Vec<VarDef> {
    let mut t = VARS.to_vec();
    t[i] = v;
    t
}

#[test]
fn xml_parses_back_with_the_table_content() {
    let text = xml();
    assert!(text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "));
    let md = parse_model_description(&text).unwrap();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Spring");
    assert_eq!(md.guid, "{guid}");
    assert_eq!(md.version.as_deref(), Some("1.2.3"));
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    assert_eq!(md.number_of_event_indicators, Some(0));

    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "Spring");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(false));
    assert_eq!(cs.can_interpolate_inputs, Some(false));
    assert_eq!(cs.max_output_derivative_order, Some(0));
    assert_eq!(cs.can_not_use_memory_management_functions, Some(true));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.needs_execution_tool, Some(false));

    let units = &md.unit_definitions.as_ref().unwrap().units;
    assert_eq!(units.len(), UNITS.len());
    let deg = units
        .iter()
        .find(|u| u.name == "deg")
        .unwrap()
        .base_unit
        .clone()
        .unwrap();
    assert_eq!(deg.rad, Some(1));
    assert_eq!(deg.factor, Some(XsDouble(0.017453292519943295)));
    let newton = units
        .iter()
        .find(|u| u.name == "N")
        .unwrap()
        .base_unit
        .clone()
        .unwrap();
    assert_eq!(
        (newton.kg, newton.m, newton.s, newton.rad),
        (Some(1), Some(1), Some(-2), None)
    );
    assert_eq!(newton.factor, None);

    assert_eq!(md.log_categories.as_ref().unwrap().categories.len(), 2);
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(de.stop_time, Some(XsDouble(2.0)));
    assert_eq!(de.step_size, Some(XsDouble(0.01)));
    assert_eq!(de.tolerance, Some(XsDouble(1e-6)));

    let sv = &md.model_variables.variables;
    assert_eq!(sv.len(), VARS.len());
    for (i, (s, v)) in sv.iter().zip(VARS).enumerate() {
        assert_eq!(s.value_reference as usize, i);
        assert_eq!(s.name, v.name);
        assert_eq!(s.description.as_deref(), Some(v.description));
        assert_eq!(s.causality.as_deref(), Some(v.causality.as_str()));
        assert_eq!(s.variability.as_deref(), Some(v.variability.as_str()));
        assert_eq!(s.initial.as_deref(), v.initial.map(Initial::as_str));
    }
    match &sv[1].value {
        TypeElement::Real(r) => {
            assert_eq!(r.unit.as_deref(), Some("deg"));
            assert_eq!(r.start, Some(XsDouble(30.0)));
            assert_eq!((r.min, r.max), (Some(XsDouble(0.0)), Some(XsDouble(90.0))));
        }
        other => panic!("spring.angle is not a Real: {other:?}"),
    }
    match &sv[2].value {
        TypeElement::Integer(r) => {
            assert_eq!((r.start, r.min, r.max), (Some(3), Some(1), Some(10)))
        }
        other => panic!("spring.count is not an Integer: {other:?}"),
    }
    match &sv[3].value {
        TypeElement::Real(r) => assert_eq!(r.start, None, "a calculated parameter has no start"),
        other => panic!("spring.stiffness is not a Real: {other:?}"),
    }
    assert!(matches!(&sv[7].value, TypeElement::Boolean(b) if b.start.is_none()));
    assert_eq!(sv[4].initial, None, "an input has no initial attribute");
}

#[test]
fn model_structure_has_outputs_and_initial_unknowns_with_dependencies() {
    let md = parse_model_description(&xml()).unwrap();
    let outputs = &md.model_structure.outputs.as_ref().unwrap().unknowns;
    let out: Vec<(u32, Option<Vec<u32>>)> = outputs
        .iter()
        .map(|u| (u.index, u.dependencies.clone()))
        .collect();
    // body.position depends on nothing, body.acceleration on force (index 5), body.resting: "".
    assert_eq!(
        out,
        vec![(6, Some(vec![])), (7, Some(vec![5])), (8, Some(vec![]))]
    );

    let init = &md
        .model_structure
        .initial_unknowns
        .as_ref()
        .unwrap()
        .unknowns;
    let init: Vec<(u32, Option<Vec<u32>>)> = init
        .iter()
        .map(|u| (u.index, u.dependencies.clone()))
        .collect();
    // The calculated parameter and the three outputs, in ascending index; All -> no attribute.
    assert_eq!(
        init,
        vec![(4, Some(vec![3])), (6, Some(vec![1])), (7, None), (8, None)]
    );
    assert!(md.model_structure.derivatives.is_none());

    // The raw text: All omits the attribute, Of(&[]) writes it empty.
    let text = xml();
    assert!(
        text.contains("<Unknown index=\"6\" dependencies=\"\"/>"),
        "{text}"
    );
    assert!(text.contains("<Unknown index=\"7\"/>"), "{text}");
}

#[test]
fn initial_unknowns_are_in_ascending_index_and_dependencies_sorted() {
    // A calculated parameter after the outputs, with dependencies listed out of order.
    let mut t = VARS.to_vec();
    t.push(VarDef::calculated_parameter(
        8,
        "spring.energy",
        "N",
        Of(&["spring.angle", "body.mass", "spring.count"]),
        "Late calculated parameter",
    ));
    validate_table(&INFO, &t).unwrap();
    let md = parse_model_description(&model_description_xml(&INFO, &t, "")).unwrap();
    let init = md.model_structure.initial_unknowns.unwrap().unknowns;
    let idx: Vec<u32> = init.iter().map(|u| u.index).collect();
    assert_eq!(idx, vec![4, 6, 7, 8, 9]);
    assert_eq!(init[4].dependencies, Some(vec![1, 2, 3]));
}

#[test]
fn xml_is_well_formed_for_an_independent_reader() {
    // Read with quick-xml's event reader (not the serde types): every element closes, the
    // ScalarVariables carry value references 0.., and special characters come back unescaped.
    let text = xml();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut depth = 0i32;
    let mut roots = 0;
    let mut vrs = Vec::new();
    let mut descriptions = Vec::new();
    loop {
        let event = reader.read_event().unwrap();
        let (e, opens) = match event {
            Event::Start(e) => (e, true),
            Event::Empty(e) => (e, false),
            Event::End(_) => {
                depth -= 1;
                assert!(depth >= 0, "more end tags than start tags");
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        if depth == 0 {
            roots += 1;
        }
        if e.name().as_ref() == "ScalarVariable" {
            for a in e.attributes() {
                let a = a.unwrap();
                let value = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .unwrap()
                    .to_string();
                match a.key.as_ref() {
                    "valueReference" => vrs.push(value.parse::<u32>().unwrap()),
                    "description" => descriptions.push(value),
                    _ => {}
                }
            }
        }
        if opens {
            depth += 1;
        }
    }
    assert_eq!(depth, 0, "unclosed elements");
    assert_eq!(roots, 1, "exactly one root element");
    assert_eq!(vrs, (0..VARS.len() as u32).collect::<Vec<_>>());
    assert_eq!(descriptions[0], "Mass \"m\" of the body");
    assert_eq!(descriptions[1], "Angle <alpha> & more");
}

#[test]
fn capability_flags_follow_model_info() {
    let mut info = INFO;
    info.capabilities.can_serialize_fmu_state = true;
    info.capabilities.can_interpolate_inputs = true;
    info.capabilities.max_output_derivative_order = 2;
    let cs = parse_model_description(&model_description_xml(&info, VARS, ""))
        .unwrap()
        .co_simulation
        .unwrap();
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_interpolate_inputs, Some(true));
    assert_eq!(cs.max_output_derivative_order, Some(2));
}

#[test]
fn xs_double_round_trips_bit_for_bit() {
    for x in [
        0.0,
        -0.0,
        0.1,
        1e-8,
        12.75e6,
        0.017453292519943295,
        293.15,
        -1e8,
        1e300,
        5e-324,
        f64::MAX,
        1.0 / 3.0,
    ] {
        let s = XsDouble(x).to_xml();
        let y = XsDouble::parse(&s).unwrap().0;
        assert_eq!(x.to_bits(), y.to_bits(), "{x} -> {s} -> {y}");
    }
    assert_eq!(XsDouble(1e-8).to_xml(), "1e-8");
    assert_eq!(XsDouble(3000.0).to_xml(), "3000");
    assert_eq!(XsDouble(f64::INFINITY).to_xml(), "INF");
    assert!(XsDouble::parse("abc").is_err());
}

#[test]
fn guid_is_a_braced_v5_uuid_of_the_content() {
    let g = guid_of(&INFO, VARS);
    assert_eq!(g.len(), 38, "{g}");
    assert!(g.starts_with('{') && g.ends_with('}'), "{g}");
    let u = uuid::Uuid::parse_str(&g[1..37]).unwrap();
    assert_eq!(u.get_version_num(), 5);
    assert_eq!(
        guid_of(&INFO, VARS),
        g,
        "the GUID is a pure function of the table"
    );

    let mut t = VARS.to_vec();
    t[0].description = "Mass of the body (changed)";
    assert_ne!(
        guid_of(&INFO, &t),
        g,
        "a changed description changes the GUID"
    );
    let mut info = INFO;
    info.capabilities.can_serialize_fmu_state = true;
    assert_ne!(
        guid_of(&info, VARS),
        g,
        "a changed capability changes the GUID"
    );
    let mut t = VARS.to_vec();
    t[1].start = Some(31.0);
    assert_ne!(
        guid_of(&INFO, &t),
        g,
        "a changed start value changes the GUID"
    );
}

#[test]
fn validate_accepts_the_test_table() {
    validate_table(&INFO, VARS).unwrap();
}

/// Asserts that the table is rejected with a message containing every one of `needles`.
fn rejected(info: &ModelInfo, t: &[VarDef], needles: &[&str]) {
    let e = validate_table(info, t).expect_err("the broken table was accepted");
    for n in needles {
        assert!(e.contains(n), "error `{e}` does not mention `{n}`");
    }
}

#[test]
fn validate_rejects_broken_tables() {
    // vr != index
    let mut v = VARS[1];
    v.vr = 7;
    rejected(
        &INFO,
        &with_row(1, v),
        &["spring.angle", "value reference 7"],
    );
    // duplicate name
    let mut v = VARS[2];
    v.name = "body.mass";
    rejected(&INFO, &with_row(2, v), &["body.mass", "twice"]);
    // undeclared unit
    rejected(
        &INFO,
        &with_row(
            0,
            VarDef::real_parameter(0, "body.mass", "lb", 2.0, 0.1, 100.0, "Mass"),
        ),
        &["body.mass", "`lb`"],
    );
    // Real parameter without a unit
    let mut v = VARS[0];
    v.unit = None;
    rejected(&INFO, &with_row(0, v), &["body.mass", "unit"]);
    // start outside [min, max]
    rejected(
        &INFO,
        &with_row(
            0,
            VarDef::real_parameter(0, "body.mass", "kg", 200.0, 0.1, 100.0, "Mass"),
        ),
        &["body.mass", "start 200"],
    );
    // min > max
    let mut v = VARS[0];
    v.min = Some(500.0);
    rejected(&INFO, &with_row(0, v), &["body.mass", "min 500"]);
    // dependency on an unknown name
    rejected(
        &INFO,
        &with_row(
            3,
            VarDef::calculated_parameter(3, "spring.stiffness", "N", Of(&["nope"]), "k"),
        ),
        &["spring.stiffness", "`nope`"],
    );
    // initial dependency on an output (not a known)
    rejected(
        &INFO,
        &with_row(
            3,
            VarDef::calculated_parameter(3, "spring.stiffness", "N", Of(&["body.position"]), "k"),
        ),
        &["spring.stiffness", "body.position"],
    );
    // initial dependency on a calculated parameter (not initial exact)
    rejected(
        &INFO,
        &with_row(
            5,
            VarDef::real_output(
                5,
                "body.position",
                "m",
                Of(&[]),
                Of(&["spring.stiffness"]),
                "x",
            ),
        ),
        &["body.position", "spring.stiffness"],
    );
    // output dependency on a parameter (outputs depend on inputs and states only)
    rejected(
        &INFO,
        &with_row(
            5,
            VarDef::real_output(5, "body.position", "m", Of(&["body.mass"]), All, "x"),
        ),
        &["body.position", "neither an input nor a continuous state"],
    );
    // output dependency on itself
    rejected(
        &INFO,
        &with_row(
            5,
            VarDef::real_output(5, "body.position", "m", Of(&["body.position"]), All, "x"),
        ),
        &["body.position", "itself"],
    );
    // dependencies on a variable where they have no effect
    let mut v = VARS[0];
    v.output_deps = Of(&["force"]);
    rejected(&INFO, &with_row(0, v), &["body.mass", "output_deps"]);
    // calculated with a start value
    let mut v = VARS[3];
    v.start = Some(1.0);
    rejected(&INFO, &with_row(3, v), &["spring.stiffness", "start"]);
    // parameter without a start value
    let mut v = VARS[0];
    v.start = None;
    rejected(
        &INFO,
        &with_row(0, v),
        &["body.mass", "start value required"],
    );
    // input with an initial attribute
    let mut v = VARS[4];
    v.initial = Some(Initial::Exact);
    rejected(&INFO, &with_row(4, v), &["force", "initial exact"]);
    // a continuous parameter
    let mut v = VARS[0];
    v.variability = Variability::Continuous;
    rejected(&INFO, &with_row(0, v), &["body.mass", "not allowed"]);
    // Integer with a fractional start, Boolean with a start of 0.5
    let mut v = VARS[2];
    v.start = Some(2.5);
    rejected(&INFO, &with_row(2, v), &["spring.count", "2.5"]);
    let mut v = VARS[7];
    v.start = Some(0.5);
    v.initial = Some(Initial::Exact);
    rejected(&INFO, &with_row(7, v), &["body.resting", "0.5"]);
    // not a structured name; names that give the same vr constant
    let mut v = VARS[2];
    v.name = "spring..count";
    rejected(&INFO, &with_row(2, v), &["spring..count", "structured"]);
    let mut v = VARS[2];
    v.name = "body_mass";
    rejected(&INFO, &with_row(2, v), &["vr::BODY_MASS"]);
    // a missing description
    let mut v = VARS[2];
    v.description = " ";
    rejected(&INFO, &with_row(2, v), &["spring.count", "description"]);
}

#[test]
fn validate_rejects_broken_model_info() {
    let mut info = INFO;
    info.model_identifier = "Spring-1";
    rejected(&info, VARS, &["modelIdentifier"]);
    let mut info = INFO;
    info.default_stop_time = 0.0;
    rejected(&info, VARS, &["stopTime"]);
    let mut info = INFO;
    info.default_step_size = 0.0;
    rejected(&info, VARS, &["stepSize"]);
    let mut info = INFO;
    const TWICE: &[UnitDef] = &[
        UnitDef::new("m", 0, 1, 0, 0, 0),
        UnitDef::new("m", 0, 1, 0, 0, 0),
    ];
    info.units = TWICE;
    rejected(&info, &VARS[..0], &["`m` is declared twice"]);
    let mut info = INFO;
    info.log_categories = &[(LogCategory::Events, "a"), (LogCategory::Events, "b")];
    rejected(&info, VARS, &["logEvents"]);
}

#[test]
fn vr_const_names_follow_the_contract() {
    assert_eq!(vr_const_name("tramcar.mass"), "TRAMCAR_MASS");
    assert_eq!(
        vr_const_name("absorber.brakingForce"),
        "ABSORBER_BRAKING_FORCE"
    );
    assert_eq!(vr_const_name("externalForce"), "EXTERNAL_FORCE");
    assert_eq!(vr_const_name("rope.payoutSpeed"), "ROPE_PAYOUT_SPEED");
    assert_eq!(vr_const_name("arrested"), "ARRESTED");
    assert_eq!(vr_const_name("canGetFMUState"), "CAN_GET_FMU_STATE");
    assert_eq!(vr_const_name("stage2Force"), "STAGE2_FORCE");
}

#[test]
fn generated_rs_has_the_contract_items() {
    let text = xml();
    let fmi3 = Fmi3Texts {
        model_description: "<fmi3/>",
        instantiation_token: "{t}",
        documentation: "<html3/>",
    };
    let g = generated_rs(VARS, &text, "{g}", "<html>\"</html>", "| a |\n", &fmi3);
    assert!(
        g.contains("pub const MODEL_DESCRIPTION: &str = \"<?xml version=\\\"1.0\\\""),
        "{g}"
    );
    assert!(g.contains("pub const GUID: &str = \"{g}\";"), "{g}");
    assert!(
        g.contains("pub const DOCUMENTATION_HTML: &str = \"<html>\\\"</html>\";"),
        "{g}"
    );
    assert!(
        g.contains("pub const VARIABLES_MARKDOWN: &str = \"| a |\\n\";"),
        "{g}"
    );
    assert!(
        g.contains("pub const MODEL_DESCRIPTION_FMI3: &str = \"<fmi3/>\";"),
        "{g}"
    );
    assert!(
        g.contains("pub const INSTANTIATION_TOKEN: &str = \"{t}\";"),
        "{g}"
    );
    assert!(
        g.contains("pub const DOCUMENTATION_HTML_FMI3: &str = \"<html3/>\";"),
        "{g}"
    );
    assert!(g.contains("pub mod vr {"), "{g}");
    for v in VARS {
        let line = format!("pub const {}: u32 = {};", vr_const_name(v.name), v.vr);
        assert_eq!(g.matches(&line).count(), 1, "{line} in {g}");
    }
    // Doc comments escape what rustdoc would misread.
    assert!(g.contains("Angle \\<alpha\\> & more"), "{g}");
}

#[test]
fn markdown_table_has_one_row_per_variable() {
    let md = variables_markdown(VARS);
    let lines: Vec<&str> = md.lines().collect();
    assert_eq!(lines.len(), VARS.len() + 2);
    assert!(lines[0].starts_with("| Name | VR | Causality |"));
    assert!(lines[1].starts_with("|---|"));
    let cols = lines[0].matches(" | ").count();
    for (l, v) in lines[2..].iter().zip(VARS) {
        assert!(
            l.starts_with(&format!("| `{}` | {} |", v.name, v.vr)),
            "{l}"
        );
        // An escaped `|` inside a cell does not add a column.
        assert_eq!(l.replace("\\|", "").matches(" | ").count(), cols, "{l}");
    }
    assert!(md.contains("| `spring.angle` | 1 | parameter | fixed | Real | deg | 30 | 0 | 90 |"));
    assert!(md.contains("| `spring.count` | 2 | parameter | fixed | Integer |  | 3 | 1 | 10 |"));
}

#[test]
fn documentation_lists_every_variable_and_escapes_text() {
    let notes = DocNotes {
        overview: &["A body <on> a spring."],
        conventions: &["x positive downward"],
        diagram: Some("|--/\\/\\--[m]"),
        example_start_values: &[("body.mass", 3.0), ("spring.count", 2.0)],
        example_outputs: &["body.position", "body.resting"],
    };
    notes.check(VARS).unwrap();
    let h = documentation_html_with(&INFO, VARS, &notes);
    assert!(h.starts_with("<!DOCTYPE html>"));
    assert!(h.trim_end().ends_with("</html>"));
    for v in VARS {
        assert!(
            h.contains(&format!("<tr id=\"{0}\"><td><code>{0}</code></td>", v.name)),
            "{}",
            v.name
        );
    }
    assert!(h.contains("Angle &lt;alpha&gt; &amp; more"));
    assert!(h.contains("A body &lt;on&gt; a spring."));
    assert!(h.contains("<li>x positive downward</li>"));
    assert!(
        h.contains("&#39;body.mass&#39;: 3.0"),
        "fmpy start_values example"
    );
    assert!(h.contains("oms.setInteger(&#39;model.root.fmu.spring.count&#39;, 2)"));
    assert!(h.contains("oms.getBoolean(&#39;model.root.fmu.body.resting&#39;)"));
    assert!(h.contains("<td><code>deg</code></td><td><code>rad</code></td><td class=\"num\">0.017453292519943295</td>"));
    assert!(!h.contains("<alpha>"));

    let generic = documentation_html(&INFO, VARS);
    assert!(generic.contains(INFO.description));

    let bad = DocNotes {
        example_outputs: &["body.mass"],
        ..notes
    };
    assert!(bad.check(VARS).unwrap_err().contains("body.mass"));
    let bad = DocNotes {
        example_start_values: &[("body.mass", 1e9)],
        ..notes
    };
    assert!(bad.check(VARS).unwrap_err().contains("out of range"));
}

#[test]
fn state_derivatives_are_written_and_checked() {
    // body.velocity is the derivative of body.position (a state, here a local)
    let mut t = VARS.to_vec();
    let n = t.len() as u32;
    t.push(VarDef::real_local(n, "body.x", "m", "a state"));
    t.push(
        VarDef::real_local(n + 1, "body.dx", "m", "its derivative (unit simplified)")
            .derivative("body.x", Of(&["body.x"])),
    );
    validate_table(&INFO, &t).unwrap();
    let xml = model_description_xml(&INFO, &t, "{g}");
    let md = parse_model_description(&xml).unwrap();
    let der = md.model_structure.derivatives.expect("Derivatives written");
    assert_eq!(der.unknowns.len(), 1);
    assert_eq!(der.unknowns[0].index, n + 2);
    assert_eq!(der.unknowns[0].dependencies, Some(vec![n + 1]));
    assert!(xml.contains(&format!("derivative=\"{}\"", n + 1)), "{xml}");
    // both are initial unknowns (initial calculated)
    let iu = md.model_structure.initial_unknowns.unwrap();
    assert!(iu.unknowns.iter().any(|u| u.index == n + 1));
    assert!(iu.unknowns.iter().any(|u| u.index == n + 2));
    // a derivative of a missing state, and two derivatives of one state, are refused
    let mut bad = t.clone();
    bad[n as usize + 1] =
        VarDef::real_local(n + 1, "body.dx", "m", "d").derivative("body.y", Of(&[]));
    rejected(&INFO, &bad, &["body.dx", "not a variable"]);
    let mut twice = t.clone();
    twice.push(VarDef::real_local(n + 2, "body.dx2", "m", "d").derivative("body.x", Of(&[])));
    rejected(&INFO, &twice, &["has 2 derivatives"]);
}

#[test]
fn each_standard_gets_its_own_documentation_page() {
    let notes = DocNotes::default();
    let v2 = documentation_html_for(&INFO, VARS, &notes, Standard::Fmi2);
    let v3 = documentation_html_for(&INFO, VARS, &notes, Standard::Fmi3);
    assert_eq!(v2, documentation_html_with(&INFO, VARS, &notes));
    assert!(v2.contains("FMI 2.0") && v2.contains("binaries/linux64/"));
    assert!(v3.contains("FMI 3.0") && v3.contains("binaries/x86_64-linux/"));
    assert!(v3.contains("fmi3InstantiateCoSimulation") && v3.contains("earlyReturnAllowed"));
    assert!(!v3.contains("fmi2") && !v3.contains("FMI 2.0"), "{v3}");
}
