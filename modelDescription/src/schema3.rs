//! Serde types for the part of the FMI 3.0 `modelDescription.xml` schema this project writes
//! (`fmi3ModelDescription.xsd` and the files it includes: `fmi3InterfaceType.xsd`,
//! `fmi3Variable.xsd`, `fmi3AttributeGroups.xsd`, `fmi3Unit.xsd`, `fmi3VariableDependency.xsd`).
//!
//! The conventions are those of [`crate::schema`] (the FMI 2.0 types): attributes are fields
//! renamed `@name`, child elements are fields renamed to the element name, optional attributes
//! are `Option`s left out when `None`, and element order follows the schema's `xs:sequence`s.
//! `UnitDefinitions`, `LogCategories` and `DefaultExperiment` have the same shape in both
//! standards (the same elements and attributes), so their FMI 2.0 types are reused here.
//!
//! The same types deserialize, which the tests use to read the written XML back.

use serde::{Deserialize, Deserializer, Serialize};

pub use crate::schema::{
    BaseUnit, Category, DefaultExperiment, LogCategories, Unit, UnitDefinitions, XsDouble,
};

/// The root element `fmiModelDescription` (FMI 3.0: `instantiationToken` instead of `guid`, no
/// `numberOfEventIndicators`: the event indicators are listed in `ModelStructure`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@instantiationToken")]
    pub instantiation_token: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    #[serde(
        rename = "@copyright",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub copyright: Option<String>,
    #[serde(rename = "@license", default, skip_serializing_if = "Option::is_none")]
    pub license: Option<String>,
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    #[serde(
        rename = "@generationDateAndTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_date_and_time: Option<String>,
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    #[serde(
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<ModelExchange>,
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `ModelExchange` (`fmi3ModelExchange`: the attributes of `fmi3InterfaceType` and its own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_execution_tool: Option<bool>,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    #[serde(
        rename = "@canGetAndSetFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(
        rename = "@canSerializeFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(
        rename = "@providesDirectionalDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_directional_derivatives: Option<bool>,
    #[serde(
        rename = "@providesAdjointDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_adjoint_derivatives: Option<bool>,
    #[serde(
        rename = "@providesPerElementDependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_per_element_dependencies: Option<bool>,
    #[serde(
        rename = "@needsCompletedIntegratorStep",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_completed_integrator_step: Option<bool>,
    #[serde(
        rename = "@providesEvaluateDiscreteStates",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_evaluate_discrete_states: Option<bool>,
}

/// `CoSimulation` (`fmi3CoSimulation`: the attributes of `fmi3InterfaceType` and its own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_execution_tool: Option<bool>,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    #[serde(
        rename = "@canGetAndSetFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(
        rename = "@canSerializeFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(
        rename = "@providesDirectionalDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_directional_derivatives: Option<bool>,
    #[serde(
        rename = "@providesAdjointDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_adjoint_derivatives: Option<bool>,
    #[serde(
        rename = "@providesPerElementDependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_per_element_dependencies: Option<bool>,
    #[serde(
        rename = "@canHandleVariableCommunicationStepSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_variable_communication_step_size: Option<bool>,
    #[serde(
        rename = "@fixedInternalStepSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub fixed_internal_step_size: Option<XsDouble>,
    #[serde(
        rename = "@maxOutputDerivativeOrder",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub max_output_derivative_order: Option<u32>,
    #[serde(
        rename = "@recommendedIntermediateInputSmoothness",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub recommended_intermediate_input_smoothness: Option<i32>,
    #[serde(
        rename = "@providesIntermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_intermediate_update: Option<bool>,
    #[serde(
        rename = "@mightReturnEarlyFromDoStep",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub might_return_early_from_do_step: Option<bool>,
    #[serde(
        rename = "@canReturnEarlyAfterIntermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_return_early_after_intermediate_update: Option<bool>,
    #[serde(
        rename = "@hasEventMode",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub has_event_mode: Option<bool>,
    #[serde(
        rename = "@providesEvaluateDiscreteStates",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_evaluate_discrete_states: Option<bool>,
}

/// `ModelVariables`: a sequence of typed variable elements (`Float64`, `Int32`, `Boolean`, ...),
/// referred to by value reference (FMI 3.0 has no `ScalarVariable` and no index).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "$value", default)]
    pub variables: Vec<Variable>,
}

/// One variable element, named by the variant (the FMI 3.0 types this project uses).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Variable {
    Float64(Float64),
    Int32(Int32),
    Boolean(Boolean),
}

impl Variable {
    /// The `name` attribute.
    pub fn name(&self) -> &str {
        match self {
            Variable::Float64(v) => &v.name,
            Variable::Int32(v) => &v.name,
            Variable::Boolean(v) => &v.name,
        }
    }

    /// The `valueReference` attribute.
    pub fn value_reference(&self) -> u32 {
        match self {
            Variable::Float64(v) => v.value_reference,
            Variable::Int32(v) => v.value_reference,
            Variable::Boolean(v) => v.value_reference,
        }
    }

    /// The `causality` attribute (None: the default, `local`).
    pub fn causality(&self) -> Option<&str> {
        match self {
            Variable::Float64(v) => v.causality.as_deref(),
            Variable::Int32(v) => v.causality.as_deref(),
            Variable::Boolean(v) => v.causality.as_deref(),
        }
    }
}

/// `Float64` (`fmi3Float64`): the common attributes (`fmi3AbstractVariable`, `initial`), the
/// real base attributes (`unit`), `min`/`max`/`nominal`, `start` and `derivative`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `parameter`, `calculatedParameter`, `input`, `output`, `local`, `independent` or
    /// `structuralParameter`.
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<String>,
    /// `constant`, `fixed`, `tunable`, `discrete` or `continuous`.
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<String>,
    /// `exact`, `approx` or `calculated`.
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<XsDouble>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<XsDouble>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<XsDouble>,
    /// A scalar start value (the schema's `xs:list` of one `xs:double`).
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<XsDouble>,
    /// The value reference of the continuous state this variable is the derivative of.
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
}

/// `Int32` (`fmi3Int32`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Int32 {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<String>,
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<String>,
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// `Boolean` (`fmi3Boolean`); `start` is written `true` / `false`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Boolean {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<String>,
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<String>,
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

/// `ModelStructure`: the ordered lists of the unknowns, each element one unknown
/// (`fmi3Unknown`); FMI 3.0 has no list elements (`Outputs`, `Derivatives`, ...) around them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Output", default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<Unknown>,
    #[serde(
        rename = "ContinuousStateDerivative",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub continuous_state_derivatives: Vec<Unknown>,
    #[serde(
        rename = "InitialUnknown",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub initial_unknowns: Vec<Unknown>,
    #[serde(
        rename = "EventIndicator",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub event_indicators: Vec<Unknown>,
}

/// `fmi3Unknown`: the value reference of an unknown and the value references of the knowns it
/// depends on. `dependencies: None` means "on all knowns"; `Some(vec![])` means "on none"
/// (written `dependencies=""`). `dependenciesKind` (an `xs:list` of `dependent`, `constant`,
/// `fixed`, `tunable`, `discrete`) is kept as its text; absent, every dependency is
/// `dependent`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "deserialize_value_reference_list"
    )]
    pub dependencies: Option<Vec<u32>>,
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies_kind: Option<String>,
}

/// Reads a space-separated `xs:list` of value references (an empty attribute is the empty
/// list).
fn deserialize_value_reference_list<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<u32>>, D::Error> {
    let s = String::deserialize(d)?;
    s.split_ascii_whitespace()
        .map(|t| {
            t.parse::<u32>()
                .map_err(|_| serde::de::Error::custom(format!("`{t}` is not a value reference")))
        })
        .collect::<Result<Vec<u32>, D::Error>>()
        .map(Some)
}
