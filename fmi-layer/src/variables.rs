//! The variable table as every standard's get/set sees it: value-reference look-up, the range
//! and type checks of a value to be set, and the words of their messages (each names the
//! variable, its value reference, the value and what is allowed).

use model_description::{Causality, Initial, VarDef, VarType};

use crate::model::{Model, Value};

/// The definition of `vr` in `M`'s table, which must exist and be of type `ty`.
pub fn lookup<M: Model>(vr: u32, ty: VarType) -> Result<&'static VarDef, String> {
    let def = M::VARIABLES.get(vr as usize).ok_or_else(|| {
        format!(
            "value reference {vr} does not exist (this FMU has value references 0 to {})",
            M::VARIABLES.len().saturating_sub(1)
        )
    })?;
    if def.ty != ty {
        return Err(format!(
            "{} (vr {vr}) is a {:?} variable, not a {ty:?} one",
            def.name, def.ty
        ));
    }
    Ok(def)
}

/// Variables a standard adds to the model's table (FMI 3.0: the independent variable `time`
/// and one variable per event indicator, after the table's value references; FMI 2.0: none).
/// They are Real, can be read and never set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Extras {
    /// The value reference of `time`.
    pub time: Option<u32>,
    /// The value reference of `eventIndicator1`, and how many there are.
    pub first_event_indicator: u32,
    pub event_indicators: u32,
}

/// One variable of [`Extras`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extra {
    Time,
    /// Event indicator `k` (0-based; its name says `k + 1`).
    EventIndicator(usize),
}

impl Extras {
    pub const NONE: Extras = Extras {
        time: None,
        first_event_indicator: 0,
        event_indicators: 0,
    };

    /// Which added variable `vr` is, if it is one.
    pub fn of(self, vr: u32) -> Option<Extra> {
        if self.time == Some(vr) {
            return Some(Extra::Time);
        }
        let k = vr.checked_sub(self.first_event_indicator)?;
        (k < self.event_indicators).then_some(Extra::EventIndicator(k as usize))
    }

    /// Its name in the modelDescription.
    pub fn name(extra: Extra) -> String {
        match extra {
            Extra::Time => "time".into(),
            Extra::EventIndicator(k) => format!("eventIndicator{}", k + 1),
        }
    }
}

/// " unit" for messages ("" without a unit).
pub fn unit_of(def: &VarDef) -> String {
    def.unit.map(|u| format!(" {u}")).unwrap_or_default()
}

/// "[min, max] unit" for messages.
pub fn range_of(def: &VarDef) -> String {
    let lo = def.min.map_or("-inf".to_string(), |m| m.to_string());
    let hi = def.max.map_or("+inf".to_string(), |m| m.to_string());
    format!("[{lo}, {hi}]{}", unit_of(def))
}

/// Variables the model computes (read from the probe model before initialization ends).
pub fn is_calculated(def: &VarDef) -> bool {
    matches!(
        def.causality,
        Causality::CalculatedParameter | Causality::Output | Causality::Local
    ) || def.initial == Some(Initial::Calculated)
}

/// A Real to be set: finite and within `[min, max]`.
pub fn check_real(def: &VarDef, x: f64) -> Result<Value, String> {
    if !x.is_finite() {
        return Err(format!(
            "{} (vr {}) = {x} is not a finite number (allowed: {})",
            def.name,
            def.vr,
            range_of(def)
        ));
    }
    if def.min.is_some_and(|m| x < m) || def.max.is_some_and(|m| x > m) {
        return Err(format!(
            "{} (vr {}) = {x}{} is outside its range {}",
            def.name,
            def.vr,
            unit_of(def),
            range_of(def)
        ));
    }
    Ok(Value::Real(x))
}

/// An Integer to be set: within `[min, max]`.
pub fn check_integer(def: &VarDef, i: i32) -> Result<Value, String> {
    let x = f64::from(i);
    if def.min.is_some_and(|m| x < m) || def.max.is_some_and(|m| x > m) {
        return Err(format!(
            "{} (vr {}) = {i} is outside its range {}",
            def.name,
            def.vr,
            range_of(def)
        ));
    }
    Ok(Value::Integer(i))
}

/// A Boolean from C: any non-zero value is true.
pub fn check_boolean(_: &VarDef, b: i32) -> Result<Value, String> {
    Ok(Value::Boolean(b != 0))
}

/// A Boolean from FMI 3.0 (`fmi3Boolean` is C `bool`).
pub fn check_bool(_: &VarDef, b: bool) -> Result<Value, String> {
    Ok(Value::Boolean(b))
}

/// A list of values for a log line, cut after 16 elements.
pub fn list<T: std::fmt::Debug>(xs: &[T]) -> String {
    const MAX: usize = 16;
    if xs.len() <= MAX {
        format!("{xs:?}")
    } else {
        format!("{:?} and {} more", &xs[..MAX], xs.len() - MAX)
    }
}

/// The first Real of `values` that is not a finite number, as a message naming it: a value
/// the model could not compute finitely is never returned with status OK (the step, or the
/// get that would read it, is refused instead).
/// Only what a step or an evaluation computes is checked (outputs and locals); a calculated
/// parameter is fixed at initialization and may be infinite by its definition.
pub fn non_finite(table: &[VarDef], values: &crate::model::Values) -> Option<String> {
    // One pass over the values without branches (x * 0 is NaN exactly when x is not finite,
    // so the sum is NaN exactly when some Real is not); the table only when one is (rare).
    let probe = values.0.iter().fold(0.0, |acc, v| match *v {
        Value::Real(x) => acc + x * 0.0,
        _ => acc,
    });
    if !probe.is_nan() {
        return None;
    }
    values.0.iter().enumerate().find_map(|(i, v)| match *v {
        Value::Real(x) if !x.is_finite() => table
            .get(i)
            .filter(|def| matches!(def.causality, Causality::Output | Causality::Local))
            .map(|def| {
                format!(
                    "{} (vr {}) = {x} is not a finite number: the model cannot compute it in this state",
                    def.name, def.vr
                )
            }),
        _ => None,
    })
}
