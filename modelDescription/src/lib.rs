//! The variable-table types shared by `build.rs` (which writes `modelDescription.xml` from the
//! table) and the FMU library (which dispatches value references from the same table).
//!
//! A model declares its variables once, as a `&'static [VarDef]` whose entry `i` has value
//! reference `i`. Everything else (XML, GUID, get/set dispatch, range checks, documentation) is
//! derived from that slice:
//! - [`validate_table`] checks a table against the rules of FMI 2.0 and of this project;
//! - [`model_description_xml`] writes `modelDescription.xml` through the serde types of
//!   [`schema`] (quick-xml), [`guid_of`] derives the GUID from that XML;
//! - [`documentation_html`] and [`variables_markdown`] write the documentation;
//! - [`fmi3_model_description_xml`] writes the FMI 3.0 `modelDescription.xml` from the same
//!   table through the serde types of [`schema3`], [`instantiation_token_of`] derives its
//!   instantiation token, and [`fmi3_layout`] says where the variables FMI 3.0 adds (the
//!   independent variable and the event indicators) sit;
//! - [`generated_rs`] writes the Rust items `build.rs` hands to the library.

pub mod schema;
pub mod schema3;

mod docs;
mod generated;
mod validate;
mod xml;
mod xml3;

pub use docs::{
    documentation_html, documentation_html_for, documentation_html_with, variables_markdown,
    DocNotes, Standard,
};
pub use generated::{generated_rs, vr_const_name, write_build_outputs, Fmi3Texts};
pub use validate::validate_table;
pub use xml::{
    guid_of, is_initial_unknown, model_description, model_description_xml, parse_model_description,
    to_xml, GENERATION_TOOL,
};
pub use xml3::{
    check_fmi3_names, event_indicator_name, fmi3_layout, fmi3_model_description,
    fmi3_model_description_xml, fmi3_to_xml, instantiation_token_of, parse_fmi3_model_description,
    Fmi3Layout, FMI3_TIME_DESCRIPTION,
};

/// The license texts every FMU of this workspace carries, as (path inside the FMU, text): the
/// repository's `LICENSE-MIT` and `LICENSE-APACHE` (the crates are `MIT OR Apache-2.0`), under
/// `documentation/licenses/` as the FMI 2.0 standard recommends.
pub const FMU_LICENSE_FILES: [(&str, &str); 2] = [
    (
        "documentation/licenses/LICENSE-MIT.txt",
        include_str!("../../LICENSE-MIT"),
    ),
    (
        "documentation/licenses/LICENSE-APACHE.txt",
        include_str!("../../LICENSE-APACHE"),
    ),
];

/// FMI 2.0 base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

impl VarType {
    /// The name of the type element (`Real`, `Integer`, `Boolean`).
    pub const fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    /// The attribute value as the standard spells it (`calculatedParameter`, ...).
    pub const fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    /// The attribute value as the standard spells it.
    pub const fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    /// The attribute value as the standard spells it.
    pub const fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// Dependencies of an unknown on knowns, by variable name (resolved to indices by the writer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Deps {
    /// Depends on every known (the `dependencies` attribute is omitted).
    All,
    /// Depends exactly on these variables (empty: on none).
    Of(&'static [&'static str]),
}

/// One row of the variable table. Integer and Boolean start/min/max are stored as `f64`
/// (exact for the ranges involved; a Boolean start is 0.0 or 1.0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarDef {
    pub name: &'static str,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Unit name (Real only); must be declared in the unit list of the model.
    pub unit: Option<&'static str>,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs and state derivatives: the inputs and continuous states the variable
    /// depends on directly (`ModelStructure/Outputs` and `Derivatives`). Must be `Of(&[])`
    /// for other variables (checked by [`validate_table`], so that a dependency never sits
    /// where it has no effect).
    pub output_deps: Deps,
    /// For initial unknowns (outputs with initial approx/calculated, calculated parameters):
    /// the exact parameters and inputs their initial value depends on
    /// (`ModelStructure/InitialUnknowns`). Must be `Of(&[])` for other variables.
    pub initial_deps: Deps,
    /// For a state derivative (Model Exchange): the name of the continuous state it is the
    /// derivative of (the `derivative` attribute of its Real element).
    pub derivative_of: Option<&'static str>,
    /// For a parameter: the field of the physics' parameter struct that its value feeds (not
    /// written to the XML). When a table names any, every parameter must name one, and
    /// `build.rs` generates `params_from` and the field-to-name map from them
    /// ([`generated_rs`]).
    pub feeds: Option<&'static str>,
}

impl VarDef {
    /// A Real output or local: a value the model computes at each step or evaluation (a
    /// calculated parameter is not one: it is fixed at initialization).
    pub fn is_computed_real(&self) -> bool {
        self.ty == VarType::Real && matches!(self.causality, Causality::Output | Causality::Local)
    }

    /// This variable is the time derivative of the continuous state `state` (Model Exchange);
    /// `deps` are the states and inputs it depends on (`ModelStructure/Derivatives`).
    pub const fn derivative(mut self, state: &'static str, deps: Deps) -> VarDef {
        self.derivative_of = Some(state);
        self.output_deps = deps;
        self
    }

    /// The dependencies of this initial unknown on the parameters and inputs
    /// (`ModelStructure/InitialUnknowns`): for a continuous state or a state derivative, whose
    /// constructor ([`VarDef::real_local`]) leaves them `All` until given.
    pub const fn initial_deps(mut self, deps: Deps) -> VarDef {
        self.initial_deps = deps;
        self
    }

    /// This parameter feeds field `field` of the physics' parameter struct: the generated
    /// `params_from` sets that field from the variable's value (a Real into an `f64` field, an
    /// Integer into a `u32` field; another pairing does not compile).
    pub const fn feeds(mut self, field: &'static str) -> VarDef {
        self.feeds = Some(field);
        self
    }

    /// A continuous Real local variable calculated by the model (e.g. a continuous state of
    /// Model Exchange, or a state derivative).
    pub const fn real_local(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        description: &'static str,
    ) -> VarDef {
        let mut v = VarDef::real_output(vr, name, unit, Deps::Of(&[]), Deps::All, description);
        v.causality = Causality::Local;
        v
    }

    /// A fixed Real parameter with an exact start value.
    pub const fn real_parameter(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        start: f64,
        min: f64,
        max: f64,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Real,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            unit: Some(unit),
            start: Some(start),
            min: Some(min),
            max: Some(max),
            description,
            output_deps: Deps::Of(&[]),
            initial_deps: Deps::Of(&[]),
            derivative_of: None,
            feeds: None,
        }
    }

    /// A fixed Integer parameter with an exact start value.
    pub const fn integer_parameter(
        vr: u32,
        name: &'static str,
        start: i32,
        min: i32,
        max: i32,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Integer,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            unit: None,
            start: Some(start as f64),
            min: Some(min as f64),
            max: Some(max as f64),
            description,
            output_deps: Deps::Of(&[]),
            initial_deps: Deps::Of(&[]),
            derivative_of: None,
            feeds: None,
        }
    }

    /// A fixed Real parameter computed from other parameters.
    pub const fn calculated_parameter(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        initial_deps: Deps,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Real,
            causality: Causality::CalculatedParameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Calculated),
            unit: Some(unit),
            start: None,
            min: None,
            max: None,
            description,
            output_deps: Deps::Of(&[]),
            initial_deps,
            derivative_of: None,
            feeds: None,
        }
    }

    /// A continuous Real input (no `initial` attribute; start required by FMI 2.0).
    pub const fn real_input(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        start: f64,
        min: f64,
        max: f64,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            unit: Some(unit),
            start: Some(start),
            min: Some(min),
            max: Some(max),
            description,
            output_deps: Deps::Of(&[]),
            initial_deps: Deps::Of(&[]),
            derivative_of: None,
            feeds: None,
        }
    }

    /// A continuous Real output, calculated by the model.
    pub const fn real_output(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        output_deps: Deps,
        initial_deps: Deps,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Real,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            unit: Some(unit),
            start: None,
            min: None,
            max: None,
            description,
            output_deps,
            initial_deps,
            derivative_of: None,
            feeds: None,
        }
    }

    /// A discrete Real output (changes only at events), calculated by the model.
    pub const fn discrete_real_output(
        vr: u32,
        name: &'static str,
        unit: &'static str,
        initial_deps: Deps,
        description: &'static str,
    ) -> VarDef {
        let mut v = VarDef::real_output(vr, name, unit, Deps::Of(&[]), initial_deps, description);
        v.variability = Variability::Discrete;
        v
    }

    /// A discrete Boolean output, calculated by the model.
    pub const fn boolean_output(
        vr: u32,
        name: &'static str,
        initial_deps: Deps,
        description: &'static str,
    ) -> VarDef {
        VarDef {
            name,
            vr,
            ty: VarType::Boolean,
            causality: Causality::Output,
            variability: Variability::Discrete,
            initial: Some(Initial::Calculated),
            unit: None,
            start: None,
            min: None,
            max: None,
            description,
            output_deps: Deps::Of(&[]),
            initial_deps,
            derivative_of: None,
            feeds: None,
        }
    }
}

/// A unit of the model: its name and its SI base-unit exponents and factor
/// (FMI 2.0 `UnitDefinitions/Unit/BaseUnit`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub k: i32,
    pub rad: i32,
    pub factor: f64,
}

impl UnitDef {
    pub const fn new(name: &'static str, kg: i32, m: i32, s: i32, k: i32, rad: i32) -> UnitDef {
        UnitDef {
            name,
            kg,
            m,
            s,
            k,
            rad,
            factor: 1.0,
        }
    }
    pub const fn with_factor(mut self, factor: f64) -> UnitDef {
        self.factor = factor;
        self
    }
}

/// A log category of the FMI layer (`LogCategories` of the modelDescription). The layer logs
/// in these and no others, so a name cannot be misspelt: the model's table names the enum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LogCategory {
    /// Calls that return an error or fatal status (on unless switched off explicitly).
    StatusError,
    /// Calls that return a warning or discard status.
    StatusWarning,
    /// Model events (impact, mode switches, ...), as the model reports them.
    Events,
    /// A trace of every FMI call with its arguments.
    Calls,
}

impl LogCategory {
    /// Every category, in the order of the enum.
    pub const ALL: [LogCategory; 4] = [
        LogCategory::StatusError,
        LogCategory::StatusWarning,
        LogCategory::Events,
        LogCategory::Calls,
    ];

    /// The category's name in the modelDescription and in `fmi2SetDebugLogging`.
    pub const fn name(self) -> &'static str {
        match self {
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::Events => "logEvents",
            LogCategory::Calls => "logCalls",
        }
    }

    /// The category of a name, if it is one.
    pub fn from_name(name: &str) -> Option<LogCategory> {
        LogCategory::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl std::fmt::Display for LogCategory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Model-level facts written into the XML besides the variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub units: &'static [UnitDef],
    /// The log categories the FMU offers, each with the model's own description of what it
    /// reports (written into `LogCategories`).
    pub log_categories: &'static [(LogCategory, &'static str)],
    pub default_start_time: f64,
    pub default_stop_time: f64,
    pub default_tolerance: f64,
    pub default_step_size: f64,
    pub capabilities: Capabilities,
    /// The Model-Exchange interface, when the FMU implements it (None: Co-Simulation only).
    pub model_exchange: Option<ModelExchangeInfo>,
}

/// Facts of the Model-Exchange interface. The continuous states are the variables that some
/// table entry names in `derivative_of`; their derivatives are those entries, in table order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelExchangeInfo {
    pub number_of_event_indicators: u32,
}

/// What the FMU's Co-Simulation interface implements. Written into the `CoSimulation` element and
/// obeyed by the FMI layer (a function whose capability is false returns fmi2Error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests3;
