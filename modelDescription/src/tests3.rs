//! Unit tests of the FMI 3.0 writer (`xml3.rs`, `schema3.rs`) over the small table of
//! `tests.rs`, with and without Model Exchange and continuous states, and the check that the
//! FMI 2.0 output of that table is unchanged by it.

use crate::schema3::{FmiModelDescription, Unknown, Variable};
use crate::tests::{INFO, VARS};
use crate::Deps::{All, Of};
use crate::*;

/// The units of the test table and `s`, so that `time` gets a unit.
const UNITS_WITH_SECONDS: &[UnitDef] = &[
    UnitDef::new("kg", 1, 0, 0, 0, 0),
    UnitDef::new("m", 0, 1, 0, 0, 0),
    UnitDef::new("s", 0, 0, 1, 0, 0),
    UnitDef::new("N", 1, 1, -2, 0, 0),
    UnitDef::new("rad", 0, 0, 0, 0, 1),
    UnitDef::new("deg", 0, 0, 0, 0, 1).with_factor(0.017453292519943295),
];

/// The test table with a continuous state `body.x` and its derivative `body.dx`, and its
/// ModelInfo with Model Exchange (3 event indicators) and the unit `s`.
fn me_table() -> (ModelInfo, Vec<VarDef>) {
    let mut t = VARS.to_vec();
    let n = t.len() as u32;
    t.push(VarDef::real_local(n, "body.x", "m", "a state"));
    t.push(
        VarDef::real_local(n + 1, "body.dx", "m", "its derivative (unit simplified)")
            .derivative("body.x", Of(&["force", "body.x"])),
    );
    let mut info = INFO;
    info.units = UNITS_WITH_SECONDS;
    info.model_exchange = Some(ModelExchangeInfo {
        number_of_event_indicators: 3,
    });
    validate_table(&info, &t).unwrap();
    check_fmi3_names(&info, &t).unwrap();
    (info, t)
}

fn md3(info: &ModelInfo, vars: &[VarDef]) -> FmiModelDescription {
    parse_fmi3_model_description(&fmi3_model_description_xml(info, vars, "{t}")).unwrap()
}

fn find(md: &FmiModelDescription, vr: u32) -> &Variable {
    let found: Vec<&Variable> = md
        .model_variables
        .variables
        .iter()
        .filter(|v| v.value_reference() == vr)
        .collect();
    assert_eq!(found.len(), 1, "value reference {vr} is not unique");
    found[0]
}

fn float64(v: &Variable) -> &schema3::Float64 {
    match v {
        Variable::Float64(f) => f,
        other => panic!("not a Float64: {other:?}"),
    }
}

/// The value references of `names`, ascending (what a `dependencies` attribute must hold).
fn vrs(vars: &[VarDef], names: &[&str]) -> Vec<u32> {
    let mut v: Vec<u32> = names
        .iter()
        .map(|n| vars.iter().find(|v| v.name == *n).unwrap().vr)
        .collect();
    v.sort_unstable();
    v
}

fn expected_deps(vars: &[VarDef], deps: Deps) -> Option<Vec<u32>> {
    match deps {
        All => None,
        Of(names) => Some(vrs(vars, names)),
    }
}

#[test]
fn fmi3_xml_parses_back_into_what_was_written() {
    for (info, vars) in [(INFO, VARS.to_vec()), me_table()] {
        let written = fmi3_model_description(&info, &vars, "{token}");
        let text = fmi3_to_xml(&written);
        assert!(
            text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "),
            "{text}"
        );
        assert!(text.ends_with("</fmiModelDescription>\n"), "{text}");
        let read = parse_fmi3_model_description(&text).unwrap();
        assert_eq!(read, written);
        assert_eq!(text, fmi3_model_description_xml(&info, &vars, "{token}"));
        assert_eq!(read.fmi_version, "3.0");
        assert_eq!(read.instantiation_token, "{token}");
        assert_eq!(read.model_name, "Spring");
        assert_eq!(read.generation_tool.as_deref(), Some(GENERATION_TOOL));
        assert_eq!(
            read.variable_naming_convention.as_deref(),
            Some("structured")
        );
        // FMI 2.0 names that FMI 3.0 does not have
        for gone in [
            "guid=",
            "numberOfEventIndicators",
            "canInterpolateInputs",
            "ScalarVariable",
            "<Real",
            "<Integer",
            "<Unknown",
            "canNotUseMemoryManagementFunctions",
            "FMUstate",
        ] {
            assert!(!text.contains(gone), "{gone} in {text}");
        }
    }
}

#[test]
fn fmi3_types_and_counts_follow_the_table() {
    for (info, vars) in [(INFO, VARS.to_vec()), me_table()] {
        let md = md3(&info, &vars);
        let layout = fmi3_layout(&info, &vars);
        let count = |ty: VarType| vars.iter().filter(|v| v.ty == ty).count();
        let (mut f, mut i, mut b) = (0, 0, 0);
        for v in &md.model_variables.variables {
            match v {
                Variable::Float64(_) => f += 1,
                Variable::Int32(_) => i += 1,
                Variable::Boolean(_) => b += 1,
            }
        }
        // + time + the event indicators
        assert_eq!(
            f,
            count(VarType::Real) + 1 + layout.event_indicators as usize
        );
        assert_eq!(i, count(VarType::Integer));
        assert_eq!(b, count(VarType::Boolean));
        assert_eq!(
            md.model_variables.variables.len(),
            vars.len() + 1 + layout.event_indicators as usize
        );
        // value reference i = table entry i, with the table's attributes
        for v in &vars {
            let w = find(&md, v.vr);
            assert_eq!(w.name(), v.name);
            assert_eq!(w.causality(), Some(v.causality.as_str()));
            let (desc, variability, initial) = match w {
                Variable::Float64(x) => (&x.description, &x.variability, &x.initial),
                Variable::Int32(x) => (&x.description, &x.variability, &x.initial),
                Variable::Boolean(x) => (&x.description, &x.variability, &x.initial),
            };
            assert_eq!(desc.as_deref(), Some(v.description));
            assert_eq!(variability.as_deref(), Some(v.variability.as_str()));
            assert_eq!(initial.as_deref(), v.initial.map(Initial::as_str));
            match (v.ty, w) {
                (VarType::Real, Variable::Float64(x)) => {
                    assert_eq!(x.unit.as_deref(), v.unit);
                    assert_eq!(x.start.map(|s| s.0), v.start);
                    assert_eq!(x.min.map(|s| s.0), v.min);
                    assert_eq!(x.max.map(|s| s.0), v.max);
                }
                (VarType::Integer, Variable::Int32(x)) => {
                    assert_eq!(x.start.map(f64::from), v.start);
                    assert_eq!(x.min.map(f64::from), v.min);
                    assert_eq!(x.max.map(f64::from), v.max);
                }
                (VarType::Boolean, Variable::Boolean(x)) => {
                    assert_eq!(x.start, v.start.map(|s| s != 0.0));
                }
                (ty, w) => panic!("{ty:?} written as {w:?}"),
            }
        }
    }
    // Boolean start values are written true/false
    let mut t = VARS.to_vec();
    let n = t.len() as u32;
    let mut flag = VarDef::boolean_output(n, "flag", Of(&[]), "a Boolean parameter");
    flag.causality = Causality::Parameter;
    flag.variability = Variability::Fixed;
    flag.initial = Some(Initial::Exact);
    flag.start = Some(1.0);
    flag.initial_deps = Of(&[]);
    t.push(flag);
    validate_table(&INFO, &t).unwrap();
    let xml = fmi3_model_description_xml(&INFO, &t, "");
    assert!(
        xml.contains(&format!(
            "<Boolean name=\"flag\" valueReference=\"{n}\" description=\"a Boolean parameter\" \
             causality=\"parameter\" variability=\"fixed\" initial=\"exact\" start=\"true\"/>"
        )),
        "{xml}"
    );
}

#[test]
fn fmi3_time_is_the_independent_variable_after_the_table() {
    // without the unit `s` declared: no unit
    let md = md3(&INFO, VARS);
    let layout = fmi3_layout(&INFO, VARS);
    assert_eq!(layout.time_vr, VARS.len() as u32);
    assert_eq!(layout.event_indicators, 0);
    let time = float64(find(&md, layout.time_vr));
    assert_eq!(time.name, "time");
    assert_eq!(time.causality.as_deref(), Some("independent"));
    assert_eq!(time.variability.as_deref(), Some("continuous"));
    assert_eq!(time.description.as_deref(), Some("Simulation time"));
    assert_eq!(time.unit, None);
    assert_eq!((time.initial.as_ref(), time.start), (None, None));
    let independents = md
        .model_variables
        .variables
        .iter()
        .filter(|v| v.causality() == Some("independent"))
        .count();
    assert_eq!(independents, 1);
    // with `s` declared: unit s
    let (info, vars) = me_table();
    let md = md3(&info, &vars);
    let layout = fmi3_layout(&info, &vars);
    assert_eq!(layout.time_vr, vars.len() as u32);
    let time = float64(find(&md, layout.time_vr));
    assert_eq!(
        (time.name.as_str(), time.unit.as_deref()),
        ("time", Some("s"))
    );
    let xml = fmi3_model_description_xml(&info, &vars, "");
    assert!(
        xml.contains(&format!(
            "<Float64 name=\"time\" valueReference=\"{}\" description=\"Simulation time\" \
             causality=\"independent\" variability=\"continuous\" unit=\"s\"/>",
            vars.len()
        )),
        "{xml}"
    );
    // the layout is usable in constants
    const L: Fmi3Layout = fmi3_layout(&INFO, VARS);
    assert_eq!(L.time_vr, VARS.len() as u32);
    // a table with its own independent variable keeps it, and nothing is added for it
    let mut t = VARS.to_vec();
    let n = t.len() as u32;
    let mut own = VarDef::real_local(n, "t", "m", "own independent variable");
    own.causality = Causality::Independent;
    own.initial = None;
    own.initial_deps = Of(&[]);
    t.push(own);
    validate_table(&INFO, &t).unwrap();
    let l = fmi3_layout(&INFO, &t);
    assert_eq!((l.time_vr, l.first_event_indicator_vr), (n, n + 1));
    assert!(!l.adds_time(&t));
    let md = md3(&INFO, &t);
    assert_eq!(md.model_variables.variables.len(), t.len());
    assert!(md
        .model_variables
        .variables
        .iter()
        .all(|v| v.name() != "time"));
}

#[test]
fn fmi3_derivatives_point_at_their_states_by_value_reference() {
    let (info, vars) = me_table();
    let md = md3(&info, &vars);
    let mut derivatives = 0;
    for v in &vars {
        let w = find(&md, v.vr);
        match v.derivative_of {
            Some(state) => {
                derivatives += 1;
                let state_vr = vars.iter().find(|s| s.name == state).unwrap().vr;
                assert_eq!(float64(w).derivative, Some(state_vr), "{}", v.name);
            }
            None => {
                if let Variable::Float64(x) = w {
                    assert_eq!(x.derivative, None, "{}", v.name);
                }
            }
        }
    }
    assert_eq!(derivatives, 1);
    let csd = &md.model_structure.continuous_state_derivatives;
    let want: Vec<u32> = vars
        .iter()
        .filter(|v| v.derivative_of.is_some())
        .map(|v| v.vr)
        .collect();
    assert_eq!(
        csd.iter().map(|u| u.value_reference).collect::<Vec<_>>(),
        want
    );
    // body.dx depends on force and body.x: value references, ascending
    let dx = vars.iter().find(|v| v.name == "body.dx").unwrap();
    assert_eq!(csd[0].value_reference, dx.vr);
    assert_eq!(csd[0].dependencies, Some(vrs(&vars, &["body.x", "force"])));
}

#[test]
fn fmi3_dependencies_are_the_tables_as_value_references() {
    for (info, vars) in [(INFO, VARS.to_vec()), me_table()] {
        let md = md3(&info, &vars);
        let ms = &md.model_structure;
        let pairs = |us: &[Unknown]| -> Vec<(u32, Option<Vec<u32>>)> {
            us.iter()
                .map(|u| (u.value_reference, u.dependencies.clone()))
                .collect()
        };
        let outputs: Vec<_> = vars
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| (v.vr, expected_deps(&vars, v.output_deps)))
            .collect();
        assert_eq!(pairs(&ms.outputs), outputs);
        let initial: Vec<_> = vars
            .iter()
            .filter(|v| is_initial_unknown(v, &vars))
            .map(|v| (v.vr, expected_deps(&vars, v.initial_deps)))
            .collect();
        assert_eq!(pairs(&ms.initial_unknowns), initial);
        // ascending value references in every list
        for u in ms
            .outputs
            .iter()
            .chain(&ms.continuous_state_derivatives)
            .chain(&ms.initial_unknowns)
            .chain(&ms.event_indicators)
        {
            if let Some(d) = &u.dependencies {
                assert!(d.windows(2).all(|w| w[0] < w[1]), "{u:?}");
            }
            assert_eq!(u.dependencies_kind, None);
        }
        // the same selection as the FMI 2.0 writer, index = value reference + 1
        let md2 = parse_model_description(&model_description_xml(&info, &vars, "")).unwrap();
        let from2 = |l: Option<&schema::UnknownList>| -> Vec<(u32, Option<Vec<u32>>)> {
            l.map(|l| {
                l.unknowns
                    .iter()
                    .map(|u| {
                        let d = u
                            .dependencies
                            .as_ref()
                            .map(|d| d.iter().map(|i| vars[*i as usize - 1].vr).collect());
                        (vars[u.index as usize - 1].vr, d)
                    })
                    .collect()
            })
            .unwrap_or_default()
        };
        let s2 = &md2.model_structure;
        assert_eq!(pairs(&ms.outputs), from2(s2.outputs.as_ref()));
        assert_eq!(
            pairs(&ms.continuous_state_derivatives),
            from2(s2.derivatives.as_ref())
        );
        assert_eq!(
            pairs(&ms.initial_unknowns),
            from2(s2.initial_unknowns.as_ref())
        );
    }
    // `All` omits the attribute, `Of(&[])` writes it empty
    let xml = fmi3_model_description_xml(&INFO, VARS, "");
    assert!(
        xml.contains("<Output valueReference=\"6\" dependencies=\"4\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<Output valueReference=\"5\" dependencies=\"\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<InitialUnknown valueReference=\"6\"/>"),
        "{xml}"
    );
    assert!(
        xml.contains("<InitialUnknown valueReference=\"3\" dependencies=\"2\"/>"),
        "{xml}"
    );
}

#[test]
fn fmi3_event_indicators_follow_model_exchange() {
    let (info, vars) = me_table();
    let md = md3(&info, &vars);
    let layout = fmi3_layout(&info, &vars);
    let n = vars.len() as u32;
    assert_eq!(
        layout,
        Fmi3Layout {
            time_vr: n,
            first_event_indicator_vr: n + 1,
            event_indicators: 3
        }
    );
    assert_eq!(layout.event_indicator_of(n), None);
    assert_eq!(layout.event_indicator_of(n + 1), Some(1));
    assert_eq!(layout.event_indicator_of(n + 3), Some(3));
    assert_eq!(layout.event_indicator_of(n + 4), None);
    let ei = &md.model_structure.event_indicators;
    assert_eq!(ei.len(), 3);
    // dependencies: every continuous state and every continuous input
    let deps = vrs(&vars, &["force", "body.x"]);
    for (k, u) in (1..).zip(ei) {
        assert_eq!(u.value_reference, n + k);
        assert_eq!(u.dependencies.as_ref(), Some(&deps));
        let v = float64(find(&md, n + k));
        assert_eq!(v.name, format!("eventIndicator{k}"));
        assert_eq!(
            v.description.as_deref(),
            Some(
                format!("Event indicator {k} of Model Exchange (an event is a sign change)")
                    .as_str()
            )
        );
        assert_eq!(v.causality.as_deref(), Some("local"));
        assert_eq!(v.variability.as_deref(), Some("continuous"));
        assert_eq!(v.initial.as_deref(), Some("calculated"));
        assert_eq!((v.start, v.unit.as_ref()), (None, None));
        // event indicators must not be InitialUnknowns (FMI 3.0)
        assert!(md
            .model_structure
            .initial_unknowns
            .iter()
            .all(|i| i.value_reference != n + k));
    }
    // Model Exchange and Co-Simulation attributes
    let xml = fmi3_model_description_xml(&info, &vars, "");
    assert!(
        xml.contains(
            "<ModelExchange modelIdentifier=\"Spring\" needsExecutionTool=\"false\" \
             canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
             canSerializeFMUState=\"false\" providesDirectionalDerivatives=\"false\" \
             providesAdjointDerivatives=\"false\" needsCompletedIntegratorStep=\"true\"/>"
        ),
        "{xml}"
    );
    // without Model Exchange: no ModelExchange element, no event indicators
    let md = md3(&INFO, VARS);
    assert!(md.model_exchange.is_none());
    assert!(md.model_structure.event_indicators.is_empty());
    assert!(md
        .model_variables
        .variables
        .iter()
        .all(|v| !v.name().starts_with("eventIndicator")));
    // names the writer adds must be free
    let mut t = VARS.to_vec();
    t.push(VarDef::real_local(t.len() as u32, "time", "m", "taken"));
    assert!(check_fmi3_names(&INFO, &t).unwrap_err().contains("`time`"));
    let (info, mut t) = me_table();
    t.push(VarDef::real_local(
        t.len() as u32,
        "eventIndicator2",
        "m",
        "taken",
    ));
    assert!(check_fmi3_names(&info, &t)
        .unwrap_err()
        .contains("`eventIndicator2`"));
}

#[test]
fn fmi3_co_simulation_and_model_level_elements() {
    let xml = fmi3_model_description_xml(&INFO, VARS, "{t}");
    assert!(
        xml.contains(
            "<CoSimulation modelIdentifier=\"Spring\" needsExecutionTool=\"false\" \
             canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" \
             canSerializeFMUState=\"false\" providesDirectionalDerivatives=\"false\" \
             providesAdjointDerivatives=\"false\" canHandleVariableCommunicationStepSize=\"true\" \
             maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" \
             mightReturnEarlyFromDoStep=\"true\" canReturnEarlyAfterIntermediateUpdate=\"false\" \
             hasEventMode=\"true\"/>"
        ),
        "{xml}"
    );
    let md = md3(&INFO, VARS);
    let md2 = parse_model_description(&model_description_xml(&INFO, VARS, "")).unwrap();
    // units, log categories and default experiment as in FMI 2.0
    assert_eq!(md.unit_definitions, md2.unit_definitions);
    assert_eq!(md.log_categories, md2.log_categories);
    assert_eq!(md.default_experiment, md2.default_experiment);
    assert_eq!(md.description, md2.description);
    assert_eq!(md.author, md2.author);
    assert_eq!(md.version, md2.version);
    // capabilities follow the ModelInfo
    let mut info = INFO;
    info.capabilities.can_serialize_fmu_state = true;
    info.capabilities.max_output_derivative_order = 2;
    let cs = md3(&info, VARS).co_simulation.unwrap();
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.max_output_derivative_order, Some(2));
}

#[test]
fn fmi3_instantiation_token_is_a_stable_v5_uuid_of_the_content() {
    let (info, vars) = me_table();
    let token = instantiation_token_of(&info, &vars);
    assert_eq!(token, instantiation_token_of(&info, &vars));
    assert_eq!(token.len(), 38, "{token}");
    assert!(token.starts_with('{') && token.ends_with('}'), "{token}");
    assert_eq!(token.as_bytes()[15], b'5', "version 5: {token}");
    assert_eq!(token, token.to_lowercase());
    // its own namespace: never the FMI 2.0 GUID of the same table
    assert_ne!(token, guid_of(&info, &vars));
    // the XML written with the token carries it
    let md =
        parse_fmi3_model_description(&fmi3_model_description_xml(&info, &vars, &token)).unwrap();
    assert_eq!(md.instantiation_token, token);
    // any change of the content changes it
    let mut t = vars.clone();
    t[0].description = "Mass of the body (changed)";
    assert_ne!(instantiation_token_of(&info, &t), token);
    let mut t = vars.clone();
    t[0].start = Some(2.5);
    assert_ne!(instantiation_token_of(&info, &t), token);
    let mut other = info;
    other.model_exchange = Some(ModelExchangeInfo {
        number_of_event_indicators: 4,
    });
    assert_ne!(instantiation_token_of(&other, &vars), token);
    let mut other = info;
    other.version = "1.2.4";
    assert_ne!(instantiation_token_of(&other, &vars), token);
}

/// The FMI 2.0 GUIDs (v5 UUIDs of the whole FMI 2.0 XML) of the test tables, computed with the
/// FMI 2.0 writer as it was before the FMI 3.0 writer was added: the FMI 2.0 output is
/// byte-identical.
#[test]
fn fmi2_output_is_unchanged_by_the_fmi3_writer() {
    assert_eq!(
        guid_of(&INFO, VARS),
        "{c805834f-b7e1-596f-8a83-748308bf2671}"
    );
    let mut t = VARS.to_vec();
    let n = t.len() as u32;
    t.push(VarDef::real_local(n, "body.x", "m", "a state"));
    t.push(
        VarDef::real_local(n + 1, "body.dx", "m", "its derivative (unit simplified)")
            .derivative("body.x", Of(&["body.x", "force"])),
    );
    let mut info = INFO;
    info.model_exchange = Some(ModelExchangeInfo {
        number_of_event_indicators: 2,
    });
    assert_eq!(guid_of(&info, &t), "{2cf83282-c8a4-5287-9427-7ce796fd0523}");
    // and the FMI 2.0 XML is still FMI 2.0
    let xml = model_description_xml(&info, &t, "{g}");
    assert!(xml.contains("fmiVersion=\"2.0\""));
    assert!(xml.contains("numberOfEventIndicators=\"2\""));
    assert!(!xml.contains("instantiationToken") && !xml.contains("Float64"));
}
