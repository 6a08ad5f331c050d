//! The writer: variable table -> schema types -> `modelDescription.xml`, and the GUID.

use crate::schema::{
    BaseUnit, BooleanAttributes, Category, CoSimulation, DefaultExperiment, FmiModelDescription,
    IntegerAttributes, LogCategories, ModelExchange, ModelStructure, ModelVariables,
    RealAttributes, ScalarVariable, TypeElement, Unit, UnitDefinitions, Unknown, UnknownList,
    XsDouble,
};
use crate::{Causality, Deps, Initial, ModelInfo, UnitDef, VarDef, VarType};
use serde::Serialize;

/// The `generationTool` attribute: this crate and its version.
pub const GENERATION_TOOL: &str = concat!(
    env!("CARGO_PKG_NAME"),
    " ",
    env!("CARGO_PKG_VERSION"),
    " (Rust, serde + quick-xml)"
);

/// Namespace of the name-based (v5) GUIDs: the v5 UUID of this URN in the URL namespace.
const GUID_NAMESPACE_NAME: &[u8] = b"urn:x-fmi2:model-description:guid-of-content";

/// Whether the variable is an `InitialUnknown`: an output with `initial` approx or calculated,
/// a calculated parameter, or a continuous state or state derivative with `initial` approx or
/// calculated (FMI 2.0, section 2.2.8). `vars` is the whole table (to find the states).
pub fn is_initial_unknown(v: &VarDef, vars: &[VarDef]) -> bool {
    let approx_or_calculated = matches!(v.initial, Some(Initial::Approx | Initial::Calculated));
    match v.causality {
        Causality::Output => approx_or_calculated,
        Causality::CalculatedParameter => true,
        _ => approx_or_calculated && (v.derivative_of.is_some() || is_state(v.name, vars)),
    }
}

/// Whether `name` is a continuous state: some variable of the table is its derivative.
pub fn is_state(name: &str, vars: &[VarDef]) -> bool {
    vars.iter().any(|v| v.derivative_of == Some(name))
}

/// 1-based `ModelVariables` index of the variable called `name`.
fn index_of(vars: &[VarDef], name: &str) -> Option<u32> {
    vars.iter()
        .position(|v| v.name == name)
        .map(|i| i as u32 + 1)
}

/// The `dependencies` list of `deps` (ascending indices); `None` for [`Deps::All`].
/// Panics on a name that is not in the table: [`crate::validate_table`] rejects such tables.
fn dependency_indices(vars: &[VarDef], of: &str, deps: Deps) -> Option<Vec<u32>> {
    match deps {
        Deps::All => None,
        Deps::Of(names) => {
            let mut idx: Vec<u32> = names
                .iter()
                .map(|n| {
                    index_of(vars, n).unwrap_or_else(|| {
                        panic!("dependency `{n}` of `{of}` is not a variable of the table")
                    })
                })
                .collect();
            idx.sort_unstable();
            Some(idx)
        }
    }
}

/// The `BaseUnit` of a unit (zero exponents and a factor of 1 left out); shared with the FMI 3.0
/// writer, whose `BaseUnit` is the same element.
/// `UnitDefinitions` of the model (the same element in FMI 2.0 and 3.0); none without units.
pub(crate) fn unit_definitions(info: &ModelInfo) -> Option<UnitDefinitions> {
    (!info.units.is_empty()).then(|| UnitDefinitions {
        units: info
            .units
            .iter()
            .map(|u| Unit {
                name: u.name.to_string(),
                base_unit: Some(base_unit(u)),
            })
            .collect(),
    })
}

/// `LogCategories` of the model (the same element in FMI 2.0 and 3.0).
pub(crate) fn log_categories(info: &ModelInfo) -> Option<LogCategories> {
    (!info.log_categories.is_empty()).then(|| LogCategories {
        categories: info
            .log_categories
            .iter()
            .map(|(category, description)| Category {
                name: category.name().to_string(),
                description: (!description.is_empty()).then(|| description.to_string()),
            })
            .collect(),
    })
}

/// `DefaultExperiment` of the model (the same element in FMI 2.0 and 3.0).
pub(crate) fn default_experiment(info: &ModelInfo) -> DefaultExperiment {
    DefaultExperiment {
        start_time: Some(XsDouble(info.default_start_time)),
        stop_time: Some(XsDouble(info.default_stop_time)),
        tolerance: Some(XsDouble(info.default_tolerance)),
        step_size: Some(XsDouble(info.default_step_size)),
    }
}

pub(crate) fn base_unit(u: &UnitDef) -> BaseUnit {
    let nz = |e: i32| (e != 0).then_some(e);
    BaseUnit {
        kg: nz(u.kg),
        m: nz(u.m),
        s: nz(u.s),
        k: nz(u.k),
        rad: nz(u.rad),
        factor: (u.factor != 1.0).then_some(XsDouble(u.factor)),
        ..BaseUnit::default()
    }
}

fn scalar_variable(v: &VarDef, vars: &[VarDef]) -> ScalarVariable {
    let value = match v.ty {
        VarType::Real => TypeElement::Real(RealAttributes {
            unit: v.unit.map(str::to_string),
            min: v.min.map(XsDouble),
            max: v.max.map(XsDouble),
            start: v.start.map(XsDouble),
            derivative: v.derivative_of.and_then(|state| index_of(vars, state)),
            ..RealAttributes::default()
        }),
        VarType::Integer => TypeElement::Integer(IntegerAttributes {
            min: v.min.map(|x| x as i32),
            max: v.max.map(|x| x as i32),
            start: v.start.map(|x| x as i32),
            ..IntegerAttributes::default()
        }),
        VarType::Boolean => TypeElement::Boolean(BooleanAttributes {
            start: v.start.map(|x| x != 0.0),
            ..BooleanAttributes::default()
        }),
    };
    ScalarVariable {
        name: v.name.to_string(),
        value_reference: v.vr,
        description: (!v.description.is_empty()).then(|| v.description.to_string()),
        causality: Some(v.causality.as_str().to_string()),
        variability: Some(v.variability.as_str().to_string()),
        initial: v.initial.map(|i| i.as_str().to_string()),
        value,
    }
}

fn non_empty(unknowns: Vec<Unknown>) -> Option<UnknownList> {
    (!unknowns.is_empty()).then_some(UnknownList { unknowns })
}

/// The schema value of the model description (what [`model_description_xml`] serializes).
/// Expects a table that [`crate::validate_table`] accepts.
pub fn model_description(info: &ModelInfo, vars: &[VarDef], guid: &str) -> FmiModelDescription {
    let caps = &info.capabilities;
    let outputs = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| Unknown {
            index: i as u32 + 1,
            dependencies: dependency_indices(vars, v.name, v.output_deps),
            dependencies_kind: None,
        })
        .collect();
    // State derivatives in table order (this order is the order of the state vector).
    let derivatives = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.derivative_of.is_some())
        .map(|(i, v)| Unknown {
            index: i as u32 + 1,
            dependencies: dependency_indices(vars, v.name, v.output_deps),
            dependencies_kind: None,
        })
        .collect();
    // Ascending index, as the standard requires for InitialUnknowns.
    let initial_unknowns = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| is_initial_unknown(v, vars))
        .map(|(i, v)| Unknown {
            index: i as u32 + 1,
            dependencies: dependency_indices(vars, v.name, v.initial_deps),
            dependencies_kind: None,
        })
        .collect();
    FmiModelDescription {
        fmi_version: "2.0".to_string(),
        model_name: info.model_name.to_string(),
        guid: guid.to_string(),
        description: Some(info.description.to_string()),
        author: Some(info.author.to_string()),
        version: Some(info.version.to_string()),
        copyright: None,
        license: None,
        generation_tool: Some(GENERATION_TOOL.to_string()),
        // No date: the XML (and with it the GUID) is a pure function of the table.
        generation_date_and_time: None,
        variable_naming_convention: Some("structured".to_string()),
        number_of_event_indicators: Some(
            info.model_exchange
                .map_or(0, |me| me.number_of_event_indicators),
        ),
        model_exchange: info.model_exchange.map(|_| ModelExchange {
            model_identifier: info.model_identifier.to_string(),
            needs_execution_tool: Some(false),
            completed_integrator_step_not_needed: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(caps.can_get_and_set_fmu_state),
            can_serialize_fmu_state: Some(caps.can_serialize_fmu_state),
            provides_directional_derivative: Some(caps.provides_directional_derivative),
        }),
        co_simulation: Some(CoSimulation {
            model_identifier: info.model_identifier.to_string(),
            needs_execution_tool: Some(false),
            can_handle_variable_communication_step_size: Some(
                caps.can_handle_variable_communication_step_size,
            ),
            can_interpolate_inputs: Some(caps.can_interpolate_inputs),
            max_output_derivative_order: Some(caps.max_output_derivative_order),
            can_run_asynchronuously: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(caps.can_get_and_set_fmu_state),
            can_serialize_fmu_state: Some(caps.can_serialize_fmu_state),
            provides_directional_derivative: Some(caps.provides_directional_derivative),
        }),
        unit_definitions: unit_definitions(info),
        log_categories: log_categories(info),
        default_experiment: Some(default_experiment(info)),
        model_variables: ModelVariables {
            variables: vars.iter().map(|v| scalar_variable(v, vars)).collect(),
        },
        model_structure: ModelStructure {
            outputs: non_empty(outputs),
            derivatives: non_empty(derivatives),
            initial_unknowns: non_empty(initial_unknowns),
        },
    }
}

/// Serializes a model description: XML declaration, two-space indentation, final newline.
pub fn to_xml(md: &FmiModelDescription) -> String {
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    md.serialize(ser)
        .expect("the schema types always serialize");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

/// Reads a `modelDescription.xml` back into the schema types.
pub fn parse_model_description(xml: &str) -> Result<FmiModelDescription, String> {
    quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml does not parse: {e}"))
}

/// The complete `modelDescription.xml` of the table, with the given GUID.
/// Expects a table that [`crate::validate_table`] accepts.
pub fn model_description_xml(info: &ModelInfo, vars: &[VarDef], guid: &str) -> String {
    to_xml(&model_description(info, vars, guid))
}

/// The GUID of the table: a name-based (v5) UUID over the XML written with an empty GUID, so
/// that it changes whenever anything in the XML changes and never otherwise. Braced,
/// lower-case: `{xxxxxxxx-xxxx-5xxx-xxxx-xxxxxxxxxxxx}`.
pub fn guid_of(info: &ModelInfo, vars: &[VarDef]) -> String {
    let namespace = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_URL, GUID_NAMESPACE_NAME);
    let xml = model_description_xml(info, vars, "");
    uuid::Uuid::new_v5(&namespace, xml.as_bytes())
        .braced()
        .to_string()
}
