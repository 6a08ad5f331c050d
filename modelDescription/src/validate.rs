//! The checks a variable table must pass before anything is generated from it: the rules of
//! FMI 2.0 (causality/variability/initial combinations, start values, ModelStructure) and of
//! this project (value reference = index, every Real with a declared unit, descriptions).

use crate::generated::vr_const_name;
use crate::xml::is_initial_unknown;
use crate::{Causality, Deps, Initial, ModelInfo, VarDef, VarType, Variability};
use std::collections::HashMap;

/// Checks the model facts and the table; `Err` lists every problem found, one per line, each
/// naming the variable (or model field) and what is wrong.
pub fn validate_table(info: &ModelInfo, vars: &[VarDef]) -> Result<(), String> {
    let mut errors = Vec::new();
    check_info(info, &mut errors);
    check_variables(info, vars, &mut errors);
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("\n"))
    }
}

/// A C identifier: the `modelIdentifier` names the shared library and prefixes symbols.
fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A name of the `structured` naming convention as this project uses it: identifiers
/// (`[A-Za-z_][A-Za-z0-9_]*`) joined by dots. Array subscripts, `der(...)` and quoted names,
/// which the convention also allows, are not used here and rejected.
fn is_structured_name(s: &str) -> bool {
    !s.is_empty() && s.split('.').all(is_c_identifier)
}

fn check_info(info: &ModelInfo, errors: &mut Vec<String>) {
    if info.model_name.trim().is_empty() {
        errors.push("modelName is empty".to_string());
    }
    if !is_c_identifier(info.model_identifier) {
        errors.push(format!(
            "modelIdentifier `{}` is not a C identifier (it names the shared library)",
            info.model_identifier
        ));
    }
    if info.description.trim().is_empty() {
        errors.push("the model description is empty".to_string());
    }
    if info.version.trim().is_empty() {
        errors.push("the model version is empty".to_string());
    }
    let mut seen = HashMap::new();
    for u in info.units {
        if u.name.trim().is_empty() {
            errors.push("a unit has an empty name".to_string());
        }
        if seen.insert(u.name, ()).is_some() {
            errors.push(format!("unit `{}` is declared twice", u.name));
        }
        if !u.factor.is_finite() || u.factor == 0.0 {
            errors.push(format!(
                "unit `{}`: factor {} is not a finite non-zero number",
                u.name, u.factor
            ));
        }
    }
    let mut seen = HashMap::new();
    for (category, description) in info.log_categories {
        let name = category.name();
        if seen.insert(name, ()).is_some() {
            errors.push(format!("log category `{name}` is declared twice"));
        }
        if description.trim().is_empty() {
            errors.push(format!("log category `{name}` has no description"));
        }
    }
    let (t0, t1) = (info.default_start_time, info.default_stop_time);
    if !t0.is_finite() || !t1.is_finite() || t1 <= t0 {
        errors.push(format!(
            "DefaultExperiment: stopTime {t1} must be finite and after startTime {t0}"
        ));
    }
    if !(info.default_tolerance.is_finite() && info.default_tolerance > 0.0) {
        errors.push(format!(
            "DefaultExperiment: tolerance {} must be positive",
            info.default_tolerance
        ));
    }
    let h = info.default_step_size;
    if !(h.is_finite() && h > 0.0 && h <= t1 - t0) {
        errors.push(format!(
            "DefaultExperiment: stepSize {h} must be positive and at most stopTime - startTime"
        ));
    }
}

/// The FMI 2.0 table of allowed causality/variability combinations and the `initial` values
/// each allows (section 2.2.7). `None`: the combination is not allowed. `Some(&[])`: allowed,
/// and `initial` must not be given.
fn allowed_initials(c: Causality, v: Variability) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::{Approx, Calculated, Exact};
    use Variability as V;
    match (c, v) {
        (C::Output | C::Local, V::Constant) => Some(&[Exact]),
        (C::Parameter, V::Fixed | V::Tunable) => Some(&[Exact]),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(&[Approx, Calculated]),
        (C::Local, V::Fixed | V::Tunable) => Some(&[Approx, Calculated]),
        (C::Input, V::Discrete | V::Continuous) => Some(&[]),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(&[Exact, Approx, Calculated]),
        (C::Independent, V::Continuous) => Some(&[]),
        _ => None,
    }
}

fn check_variables(info: &ModelInfo, vars: &[VarDef], errors: &mut Vec<String>) {
    let mut by_name: HashMap<&str, &VarDef> = HashMap::new();
    let mut by_const: HashMap<String, &str> = HashMap::new();
    for (i, v) in vars.iter().enumerate() {
        let n = v.name;
        if v.vr as usize != i {
            errors.push(format!(
                "`{n}`: value reference {} but entry {i} of the table",
                v.vr
            ));
        }
        if !is_structured_name(n) {
            errors.push(format!(
                "`{n}`: not a structured name (identifiers joined by dots)"
            ));
        }
        if by_name.insert(n, v).is_some() {
            errors.push(format!("`{n}`: the name is used twice"));
        }
        let c = vr_const_name(n);
        if let Some(other) = by_const.insert(c.clone(), n) {
            if other != n {
                errors.push(format!(
                    "`{n}` and `{other}` both give the constant vr::{c}"
                ));
            }
        }
        if v.description.trim().is_empty() {
            errors.push(format!("`{n}`: no description"));
        }
        check_attributes(info, v, errors);
    }
    for v in vars {
        check_dependencies(v, vars, &by_name, errors);
        check_derivative(v, &by_name, errors);
    }
    check_feeds(vars, errors);
}

/// The physics fields the parameters feed (`VarDef::feeds`): only parameters of type Real or
/// Integer feed one, each field is a Rust identifier fed once, and once a table names any
/// field every parameter names one.
fn check_feeds(vars: &[VarDef], errors: &mut Vec<String>) {
    let mut fed: HashMap<&str, &str> = HashMap::new();
    let any = vars.iter().any(|v| v.feeds.is_some());
    for v in vars {
        let n = v.name;
        let is_parameter = v.causality == Causality::Parameter;
        match v.feeds {
            Some(field) => {
                if !is_parameter || v.ty == VarType::Boolean {
                    errors.push(format!(
                        "`{n}`: feeds the physics field `{field}` but is not a Real or Integer \
                         parameter"
                    ));
                }
                if !is_c_identifier(field) {
                    errors.push(format!("`{n}`: feeds `{field}`, which is not a field name"));
                }
                if let Some(other) = fed.insert(field, n) {
                    errors.push(format!(
                        "`{n}` and `{other}` both feed the physics field `{field}`"
                    ));
                }
            }
            None if any && is_parameter => errors.push(format!(
                "`{n}`: a parameter that feeds no physics field (add `.feeds(\"field\")`)"
            )),
            None => {}
        }
    }
}

fn check_attributes(info: &ModelInfo, v: &VarDef, errors: &mut Vec<String>) {
    let n = v.name;
    let (c, var) = (v.causality.as_str(), v.variability.as_str());
    match allowed_initials(v.causality, v.variability) {
        None => errors.push(format!(
            "`{n}`: causality {c} with variability {var} is not allowed by FMI 2.0"
        )),
        Some(allowed) => match v.initial {
            None if !allowed.is_empty() => errors.push(format!(
                "`{n}`: initial must be given for causality {c}, variability {var} \
                 (one of {})",
                allowed
                    .iter()
                    .map(|i| i.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            Some(i) if !allowed.contains(&i) => errors.push(format!(
                "`{n}`: initial {} is not allowed for causality {c}, variability {var}",
                i.as_str()
            )),
            _ => {}
        },
    }
    if v.causality == Causality::Independent && v.ty != VarType::Real {
        errors.push(format!("`{n}`: the independent variable must be a Real"));
    }

    // start: required for initial exact/approx and for inputs, forbidden for calculated
    // values and the independent variable.
    let start_required = matches!(v.initial, Some(Initial::Exact | Initial::Approx))
        || v.causality == Causality::Input;
    let start_forbidden =
        v.initial == Some(Initial::Calculated) || v.causality == Causality::Independent;
    match v.start {
        None if start_required => errors.push(format!("`{n}`: start value required")),
        Some(_) if start_forbidden => errors.push(format!(
            "`{n}`: must not have a start value (it is calculated by the model)"
        )),
        _ => {}
    }

    for (what, x) in [("start", v.start), ("min", v.min), ("max", v.max)] {
        if let Some(x) = x {
            if !x.is_finite() {
                errors.push(format!("`{n}`: {what} {x} is not finite"));
            }
        }
    }
    if let (Some(lo), Some(hi)) = (v.min, v.max) {
        if lo > hi {
            errors.push(format!("`{n}`: min {lo} > max {hi}"));
        }
    }
    if let Some(s) = v.start {
        if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
            errors.push(format!(
                "`{n}`: start {s} outside [{}, {}]",
                v.min.map_or("-inf".to_string(), |x| x.to_string()),
                v.max.map_or("+inf".to_string(), |x| x.to_string())
            ));
        }
    }

    match v.ty {
        VarType::Real => match v.unit {
            None => errors.push(format!(
                "`{n}`: a Real needs a unit (\"1\" for a dimensionless number)"
            )),
            Some(u) if !info.units.iter().any(|d| d.name == u) => errors.push(format!(
                "`{n}`: unit `{u}` is not declared in the model's units"
            )),
            Some(_) => {}
        },
        VarType::Integer => {
            if v.unit.is_some() {
                errors.push(format!("`{n}`: an Integer has no unit in FMI 2.0"));
            }
            for (what, x) in [("start", v.start), ("min", v.min), ("max", v.max)] {
                if let Some(x) = x {
                    if x.fract() != 0.0 || x < i32::MIN as f64 || x > i32::MAX as f64 {
                        errors.push(format!("`{n}`: Integer {what} {x} is not an i32"));
                    }
                }
            }
        }
        VarType::Boolean => {
            if v.unit.is_some() {
                errors.push(format!("`{n}`: a Boolean has no unit"));
            }
            if v.min.is_some() || v.max.is_some() {
                errors.push(format!("`{n}`: a Boolean has no min/max"));
            }
            if let Some(s) = v.start {
                if s != 0.0 && s != 1.0 {
                    errors.push(format!("`{n}`: Boolean start {s} is neither 0 nor 1"));
                }
            }
        }
    }
}

/// A known in the sense of the dependency lists: an input, or a parameter with initial exact.
fn is_known(v: &VarDef) -> bool {
    v.causality == Causality::Input
        || (v.causality == Causality::Parameter && v.initial == Some(Initial::Exact))
}

/// Whether `name` is a continuous state: some variable of the table is its derivative.
fn is_state(name: &str, by_name: &HashMap<&str, &VarDef>) -> bool {
    by_name.values().any(|v| v.derivative_of == Some(name))
}

/// A state derivative and its state are continuous Reals; a state has one derivative.
fn check_derivative(v: &VarDef, by_name: &HashMap<&str, &VarDef>, errors: &mut Vec<String>) {
    let Some(state) = v.derivative_of else { return };
    let n = v.name;
    if v.ty != VarType::Real || v.variability != Variability::Continuous {
        errors.push(format!(
            "`{n}`: a state derivative must be a continuous Real"
        ));
    }
    match by_name.get(state) {
        None => errors.push(format!(
            "`{n}`: derivative_of names `{state}`, which is not a variable"
        )),
        Some(s) if s.ty != VarType::Real || s.variability != Variability::Continuous => errors
            .push(format!(
                "`{n}`: derivative_of names `{state}`, which is not a continuous Real"
            )),
        Some(_) => {}
    }
    let twins = by_name
        .values()
        .filter(|w| w.derivative_of == Some(state))
        .count();
    if twins > 1 {
        errors.push(format!(
            "`{n}`: the state `{state}` has {twins} derivatives"
        ));
    }
}

fn check_dependencies(
    v: &VarDef,
    all: &[VarDef],
    by_name: &HashMap<&str, &VarDef>,
    errors: &mut Vec<String>,
) {
    let n = v.name;
    let lists = [
        (
            "output_deps",
            v.output_deps,
            v.causality == Causality::Output || v.derivative_of.is_some(),
            true,
        ),
        (
            "initial_deps",
            v.initial_deps,
            is_initial_unknown(v, all),
            false,
        ),
    ];
    for (field, deps, applies, inputs_only) in lists {
        if !applies {
            if deps != Deps::Of(&[]) {
                errors.push(format!(
                    "`{n}`: {field} given, but it is not an {} (it would be ignored)",
                    if inputs_only {
                        "output"
                    } else {
                        "initial unknown"
                    }
                ));
            }
            continue;
        }
        let Deps::Of(names) = deps else { continue };
        for (k, d) in names.iter().enumerate() {
            if names[..k].contains(d) {
                errors.push(format!("`{n}`: {field} lists `{d}` twice"));
            }
            if *d == n && !(inputs_only && is_state(d, by_name)) {
                errors.push(format!("`{n}`: {field} lists the variable itself"));
                continue;
            }
            match by_name.get(d) {
                None => errors.push(format!(
                    "`{n}`: {field} names `{d}`, which is not a variable"
                )),
                Some(k)
                    if inputs_only && k.causality != Causality::Input && !is_state(d, by_name) =>
                {
                    errors.push(format!(
                        "`{n}`: output_deps names `{d}`, which is neither an input nor a \
                         continuous state (outputs and derivatives depend directly on inputs \
                         and states only)"
                    ))
                }
                Some(k) if !inputs_only && !is_known(k) => errors.push(format!(
                    "`{n}`: initial_deps names `{d}`, which is neither an input nor a \
                     parameter with initial exact"
                )),
                Some(_) => {}
            }
        }
    }
}
