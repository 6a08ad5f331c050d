//! The FMI 3.0 writer: variable table -> [`crate::schema3`] types -> the FMI 3.0
//! `modelDescription.xml`, its instantiation token, and the value-reference layout of the
//! variables FMI 3.0 needs beyond the table (the independent variable `time` and the event
//! indicators). The FMI 2.0 writer ([`crate::model_description_xml`]) is not touched by it.

use crate::schema3::{
    Boolean, CoSimulation, Float64, FmiModelDescription, Int32, ModelExchange, ModelStructure,
    ModelVariables, Unknown, Variable, XsDouble,
};
use crate::xml::{
    default_experiment, is_initial_unknown, is_state, log_categories, unit_definitions,
};
use crate::{Causality, Deps, ModelInfo, VarDef, VarType, GENERATION_TOOL};
use serde::Serialize;

/// Namespace of the name-based (v5) instantiation tokens: the v5 UUID of this URN in the URL
/// namespace (a different one from the FMI 2.0 GUIDs', so the two never coincide).
const TOKEN_NAMESPACE_NAME: &[u8] = b"urn:x-fmi3:model-description:instantiation-token-of-content";

/// Description of the independent variable the FMI 3.0 writer adds.
pub const FMI3_TIME_DESCRIPTION: &str = "Simulation time";

/// Where the FMI 3.0 model description puts the variables that are not rows of the table.
/// Value reference `i < vars.len()` is table entry `i` in both standards; after them come the
/// independent variable (when the table has none) and the event indicators of Model Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fmi3Layout {
    /// Value reference of the independent variable: the table's own independent variable if it
    /// has one, else the added `time`, at `vars.len()`.
    pub time_vr: u32,
    /// Value reference of `eventIndicator1`; indicator `k` (1-based) has
    /// `first_event_indicator_vr + k - 1`.
    pub first_event_indicator_vr: u32,
    /// Number of event indicators (0 without Model Exchange).
    pub event_indicators: u32,
}

impl Fmi3Layout {
    /// Whether the writer adds `time` (the table has no independent variable).
    pub const fn adds_time(&self, vars: &[VarDef]) -> bool {
        self.time_vr as usize == vars.len()
    }

    /// The 1-based event indicator `vr` is, if it is one.
    pub const fn event_indicator_of(&self, vr: u32) -> Option<u32> {
        if vr >= self.first_event_indicator_vr
            && vr - self.first_event_indicator_vr < self.event_indicators
        {
            Some(vr - self.first_event_indicator_vr + 1)
        } else {
            None
        }
    }
}

/// The FMI 3.0 value-reference layout of a table (see [`Fmi3Layout`]).
pub const fn fmi3_layout(info: &ModelInfo, vars: &[VarDef]) -> Fmi3Layout {
    let n = vars.len() as u32;
    let mut time_vr = n;
    let mut i = 0;
    while i < vars.len() {
        if matches!(vars[i].causality, Causality::Independent) {
            time_vr = vars[i].vr;
            break;
        }
        i += 1;
    }
    let first_event_indicator_vr = if time_vr == n { n + 1 } else { n };
    let event_indicators = match info.model_exchange {
        Some(me) => me.number_of_event_indicators,
        None => 0,
    };
    Fmi3Layout {
        time_vr,
        first_event_indicator_vr,
        event_indicators,
    }
}

/// The name of event indicator `k` (1-based).
pub fn event_indicator_name(k: u32) -> String {
    format!("eventIndicator{k}")
}

/// Checks that the names the FMI 3.0 writer adds (`time`, `eventIndicator1`...) are not taken
/// by rows of the table (which [`crate::validate_table`], an FMI 2.0 check, does not know).
pub fn check_fmi3_names(info: &ModelInfo, vars: &[VarDef]) -> Result<(), String> {
    let layout = fmi3_layout(info, vars);
    let mut added = Vec::new();
    if layout.adds_time(vars) {
        added.push("time".to_string());
    }
    added.extend((1..=layout.event_indicators).map(event_indicator_name));
    let clashes: Vec<String> = added
        .iter()
        .filter(|name| vars.iter().any(|v| v.name == name.as_str()))
        .map(|name| format!("`{name}`: the FMI 3.0 model description adds a variable of this name"))
        .collect();
    if clashes.is_empty() {
        Ok(())
    } else {
        Err(clashes.join("\n"))
    }
}

/// Value reference of the variable called `name`.
fn vr_of(vars: &[VarDef], name: &str) -> Option<u32> {
    vars.iter().find(|v| v.name == name).map(|v| v.vr)
}

/// The `dependencies` list of `deps` as ascending value references; `None` for [`Deps::All`].
/// Panics on a name that is not in the table: [`crate::validate_table`] rejects such tables.
fn dependency_vrs(vars: &[VarDef], of: &str, deps: Deps) -> Option<Vec<u32>> {
    match deps {
        Deps::All => None,
        Deps::Of(names) => {
            let mut vrs: Vec<u32> = names
                .iter()
                .map(|n| {
                    vr_of(vars, n).unwrap_or_else(|| {
                        panic!("dependency `{n}` of `{of}` is not a variable of the table")
                    })
                })
                .collect();
            vrs.sort_unstable();
            Some(vrs)
        }
    }
}

fn variable(v: &VarDef, vars: &[VarDef]) -> Variable {
    let description = (!v.description.is_empty()).then(|| v.description.to_string());
    let causality = Some(v.causality.as_str().to_string());
    let variability = Some(v.variability.as_str().to_string());
    let initial = v.initial.map(|i| i.as_str().to_string());
    match v.ty {
        VarType::Real => Variable::Float64(Float64 {
            name: v.name.to_string(),
            value_reference: v.vr,
            description,
            causality,
            variability,
            initial,
            unit: v.unit.map(str::to_string),
            min: v.min.map(XsDouble),
            max: v.max.map(XsDouble),
            start: v.start.map(XsDouble),
            derivative: v.derivative_of.and_then(|state| vr_of(vars, state)),
            ..Float64::default()
        }),
        VarType::Integer => Variable::Int32(Int32 {
            name: v.name.to_string(),
            value_reference: v.vr,
            description,
            causality,
            variability,
            initial,
            min: v.min.map(|x| x as i32),
            max: v.max.map(|x| x as i32),
            start: v.start.map(|x| x as i32),
            ..Int32::default()
        }),
        VarType::Boolean => Variable::Boolean(Boolean {
            name: v.name.to_string(),
            value_reference: v.vr,
            description,
            causality,
            variability,
            initial,
            start: v.start.map(|x| x != 0.0),
            ..Boolean::default()
        }),
    }
}

/// The schema value of the FMI 3.0 model description (what [`fmi3_model_description_xml`]
/// serializes). Expects a table that [`crate::validate_table`] and [`check_fmi3_names`] accept.
pub fn fmi3_model_description(
    info: &ModelInfo,
    vars: &[VarDef],
    token: &str,
) -> FmiModelDescription {
    let caps = &info.capabilities;
    let layout = fmi3_layout(info, vars);

    let mut variables: Vec<Variable> = vars.iter().map(|v| variable(v, vars)).collect();
    if layout.adds_time(vars) {
        // FMI 3.0 requires exactly one independent variable; the tables have none (FMI 2.0
        // does not require it), so the writer adds it. It has no `initial` and no `start`
        // (its start is the startTime of fmi3EnterInitializationMode).
        let has_seconds = info.units.iter().any(|u| u.name == "s");
        variables.push(Variable::Float64(Float64 {
            name: "time".to_string(),
            value_reference: layout.time_vr,
            description: Some(FMI3_TIME_DESCRIPTION.to_string()),
            causality: Some(Causality::Independent.as_str().to_string()),
            variability: Some("continuous".to_string()),
            unit: has_seconds.then(|| "s".to_string()),
            ..Float64::default()
        }));
    }
    // The event indicators of Model Exchange, as variables (FMI 3.0 lists them in
    // ModelStructure by value reference): continuous Float64 locals calculated by the FMU,
    // hence `initial="calculated"` and no start value (the default of a local, written out).
    let event_indicator_vrs: Vec<u32> = (0..layout.event_indicators)
        .map(|k| layout.first_event_indicator_vr + k)
        .collect();
    for (k, &vr) in (1..).zip(&event_indicator_vrs) {
        variables.push(Variable::Float64(Float64 {
            name: event_indicator_name(k),
            value_reference: vr,
            description: Some(format!(
                "Event indicator {k} of Model Exchange (an event is a sign change)"
            )),
            causality: Some(Causality::Local.as_str().to_string()),
            variability: Some("continuous".to_string()),
            initial: Some("calculated".to_string()),
            ..Float64::default()
        }));
    }

    // Outputs, state derivatives and initial unknowns: exactly the selection and the
    // dependencies of the FMI 2.0 writer, with value references in place of indices. The
    // selection rules of InitialUnknown are the same in FMI 3.0 (outputs with initial approx
    // or calculated, calculated parameters, states and state derivatives with initial approx
    // or calculated); event indicators must NOT be InitialUnknowns (FMI 3.0, ModelStructure).
    let outputs = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| Unknown {
            value_reference: v.vr,
            dependencies: dependency_vrs(vars, v.name, v.output_deps),
            dependencies_kind: None,
        })
        .collect();
    // Table order, which is the order of the state vector.
    let continuous_state_derivatives = vars
        .iter()
        .filter(|v| v.derivative_of.is_some())
        .map(|v| Unknown {
            value_reference: v.vr,
            dependencies: dependency_vrs(vars, v.name, v.output_deps),
            dependencies_kind: None,
        })
        .collect();
    let initial_unknowns = vars
        .iter()
        .filter(|v| is_initial_unknown(v, vars))
        .map(|v| Unknown {
            value_reference: v.vr,
            dependencies: dependency_vrs(vars, v.name, v.initial_deps),
            dependencies_kind: None,
        })
        .collect();
    // The table says nothing about what the event indicators depend on; they are declared to
    // depend on every continuous state and every continuous input. This is conservative (an
    // indicator depends on a subset of these) and explicit (a list, not "all knowns").
    let mut event_indicator_deps: Vec<u32> = vars
        .iter()
        .filter(|v| {
            is_state(v.name, vars)
                || (v.causality == Causality::Input
                    && v.variability == crate::Variability::Continuous)
        })
        .map(|v| v.vr)
        .collect();
    event_indicator_deps.sort_unstable();
    let event_indicators = event_indicator_vrs
        .iter()
        .map(|&vr| Unknown {
            value_reference: vr,
            dependencies: Some(event_indicator_deps.clone()),
            dependencies_kind: None,
        })
        .collect();

    FmiModelDescription {
        fmi_version: "3.0".to_string(),
        model_name: info.model_name.to_string(),
        instantiation_token: token.to_string(),
        description: Some(info.description.to_string()),
        author: (!info.author.is_empty()).then(|| info.author.to_string()),
        version: Some(info.version.to_string()),
        copyright: None,
        license: None,
        generation_tool: Some(GENERATION_TOOL.to_string()),
        // No date: the XML (and with it the token) is a pure function of the table.
        generation_date_and_time: None,
        variable_naming_convention: Some("structured".to_string()),
        model_exchange: info.model_exchange.map(|_| ModelExchange {
            model_identifier: info.model_identifier.to_string(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_get_and_set_fmu_state: Some(caps.can_get_and_set_fmu_state),
            can_serialize_fmu_state: Some(caps.can_serialize_fmu_state),
            provides_directional_derivatives: Some(caps.provides_directional_derivative),
            provides_adjoint_derivatives: Some(false),
            provides_per_element_dependencies: None,
            // FMI 2.0 says completedIntegratorStepNotNeeded="false": the step is needed.
            needs_completed_integrator_step: Some(true),
            provides_evaluate_discrete_states: None,
        }),
        co_simulation: Some(CoSimulation {
            model_identifier: info.model_identifier.to_string(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_get_and_set_fmu_state: Some(caps.can_get_and_set_fmu_state),
            can_serialize_fmu_state: Some(caps.can_serialize_fmu_state),
            provides_directional_derivatives: Some(caps.provides_directional_derivative),
            provides_adjoint_derivatives: Some(false),
            provides_per_element_dependencies: None,
            can_handle_variable_communication_step_size: Some(
                caps.can_handle_variable_communication_step_size,
            ),
            fixed_internal_step_size: None,
            max_output_derivative_order: Some(caps.max_output_derivative_order),
            recommended_intermediate_input_smoothness: None,
            provides_intermediate_update: Some(false),
            might_return_early_from_do_step: Some(true),
            can_return_early_after_intermediate_update: Some(false),
            has_event_mode: Some(true),
            provides_evaluate_discrete_states: None,
        }),
        unit_definitions: unit_definitions(info),
        log_categories: log_categories(info),
        default_experiment: Some(default_experiment(info)),
        model_variables: ModelVariables { variables },
        model_structure: ModelStructure {
            outputs,
            continuous_state_derivatives,
            initial_unknowns,
            event_indicators,
        },
    }
}

/// Serializes an FMI 3.0 model description: XML declaration, two-space indentation, final
/// newline (the layout of [`crate::to_xml`]).
pub fn fmi3_to_xml(md: &FmiModelDescription) -> String {
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    md.serialize(ser)
        .expect("the schema types always serialize");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

/// Reads an FMI 3.0 `modelDescription.xml` back into the [`crate::schema3`] types.
pub fn parse_fmi3_model_description(xml: &str) -> Result<FmiModelDescription, String> {
    quick_xml::de::from_str(xml)
        .map_err(|e| format!("FMI 3.0 modelDescription.xml does not parse: {e}"))
}

/// The complete FMI 3.0 `modelDescription.xml` of the table, with the given instantiation
/// token. Expects a table that [`crate::validate_table`] and [`check_fmi3_names`] accept.
pub fn fmi3_model_description_xml(info: &ModelInfo, vars: &[VarDef], token: &str) -> String {
    fmi3_to_xml(&fmi3_model_description(info, vars, token))
}

/// The instantiation token of the table: the scheme of [`crate::guid_of`] (a name-based v5
/// UUID over the FMI 3.0 XML written with an empty token) in a namespace of its own. Braced,
/// lower-case: `{xxxxxxxx-xxxx-5xxx-xxxx-xxxxxxxxxxxx}`.
pub fn instantiation_token_of(info: &ModelInfo, vars: &[VarDef]) -> String {
    let namespace = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_URL, TOKEN_NAMESPACE_NAME);
    let xml = fmi3_model_description_xml(info, vars, "");
    uuid::Uuid::new_v5(&namespace, xml.as_bytes())
        .braced()
        .to_string()
}
