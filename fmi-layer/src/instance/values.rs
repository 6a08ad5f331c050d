//! Get and set by value reference (`fmi2Get*` / `fmi2Set*`, `fmi3Get*` / `fmi3Set*`): which variable may be set in which state, the
//! checks of every element before any is applied, and where a read value comes from (the
//! instance's values, brought up to date by `refresh`, or the probe model before
//! initialization).

use super::*;
use crate::variables::{Extra, Extras};

/// May `def` be set in a state of `phase`? (FMI 2.0, footnotes of the calling-sequence
/// tables; FMI 3.0, the same rules per mode.)
fn may_set(def: &VarDef, phase: Phase) -> bool {
    if def.variability == Variability::Constant
        || matches!(
            def.causality,
            Causality::Output | Causality::CalculatedParameter | Causality::Independent
        )
    {
        return false;
    }
    let input = def.causality == Causality::Input;
    match phase {
        Phase::Instantiated => {
            input || matches!(def.initial, Some(Initial::Exact) | Some(Initial::Approx))
        }
        Phase::Initialization => input || def.initial == Some(Initial::Exact),
        Phase::Step | Phase::Event => {
            input
                || (def.causality == Causality::Parameter
                    && def.variability == Variability::Tunable)
        }
        Phase::ContinuousTime => input && def.variability == Variability::Continuous,
        _ => false,
    }
}

/// Why `def` cannot be set in `state` (for the message).
fn why_not_settable<S: Standard>(def: &VarDef, state: S::State) -> String {
    let phase = state.phase();
    match def.causality {
        Causality::Output => "it is an output, computed by the FMU; outputs cannot be set".into(),
        Causality::CalculatedParameter => {
            "it is a calculated parameter, computed by the FMU from the parameters; it cannot be set"
                .into()
        }
        Causality::Independent => "it is the independent variable; it cannot be set".into(),
        _ if def.variability == Variability::Constant => "it is a constant".into(),
        Causality::Parameter if def.variability == Variability::Fixed => format!(
            "it is a fixed parameter: it can be set only in states {} and {} (before {}), the \
             instance is in {state}",
            S::State::INSTANTIATED,
            S::State::INITIALIZATION_MODE,
            S::EXIT_INITIALIZATION_MODE
        ),
        Causality::Input if phase == Phase::ContinuousTime => format!(
            "it is a {} input: in {state} only continuous inputs can be set (discrete inputs \
             in {})",
            def.variability.as_str(),
            S::State::EVENT_MODE
        ),
        Causality::Parameter if phase == Phase::ContinuousTime => format!(
            "parameters cannot be set in {state} (tunable parameters in {})",
            S::State::EVENT_MODE
        ),
        c => format!(
            "a variable of causality {c:?}, variability {:?} cannot be set in state {state}",
            def.variability
        ),
    }
}

impl<M: Model, S: Standard> Instance<M, S> {
    pub(crate) fn get<T>(
        &mut self,
        call: S::Call,
        ty: VarType,
        vr: Option<&[u32]>,
        value: Option<&mut [T]>,
        convert: fn(Value) -> T,
    ) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |inst| {
                let vr = vr.ok_or_else(|| absent("vr[]", "nvr"))?;
                let value = value.ok_or_else(|| absent("value[]", "nvr"))?;
                same_lengths(vr.len(), &[("value[]", value.len())])?;
                let extras = S::extras::<M>();
                let mut indicators = false;
                for &r in vr {
                    match extras.of(r) {
                        Some(extra) if ty != VarType::Real => {
                            return Err(format!(
                                "{} (vr {r}) is a Real variable, not a {ty:?} one",
                                Extras::name(extra)
                            ))
                        }
                        Some(extra) => indicators |= matches!(extra, Extra::EventIndicator(_)),
                        None => {
                            variables::lookup::<M>(r, ty)?;
                        }
                    }
                }
                inst.refresh(Need::Values)?;
                // the event indicators, if any is asked for (all computed at once)
                let z = if indicators {
                    let mut z = vec![0.0; extras.event_indicators as usize];
                    inst.with_me_model(|m| m.me_event_indicators(&mut z))?;
                    if let Some(k) = z.iter().position(|x| !x.is_finite()) {
                        return Err(format!(
                            "event indicator {k} = {} is not a finite number: the model cannot compute it in this state",
                            z[k]
                        ));
                    }
                    z
                } else {
                    Vec::new()
                };
                let from_init = inst.now.state.phase() == Phase::Initialization
                    && vr.iter().any(|&r| {
                        M::VARIABLES
                            .get(r as usize)
                            .is_some_and(variables::is_calculated)
                    });
                if from_init {
                    inst.probe()?;
                }
                for (out, &r) in value.iter_mut().zip(vr) {
                    match extras.of(r) {
                        Some(Extra::Time) => {
                            *out = convert(Value::Real(inst.now.time));
                            continue;
                        }
                        Some(Extra::EventIndicator(k)) => {
                            *out = convert(Value::Real(z[k]));
                            continue;
                        }
                        None => {}
                    }
                    let source = match &inst.probe {
                        Some(probe)
                            if from_init && variables::is_calculated(&M::VARIABLES[r as usize]) =>
                        {
                            &probe.values
                        }
                        _ => &inst.now.values,
                    };
                    *out = convert(source.0[r as usize]);
                }
                Ok(Done::Ok)
            },
        )
    }

    /// Validate every element, then apply all (a refused call changes nothing).
    pub(crate) fn set<T: Copy + std::fmt::Debug>(
        &mut self,
        call: S::Call,
        ty: VarType,
        vr: Option<&[u32]>,
        value: Option<&[T]>,
        check: fn(&VarDef, T) -> Result<Value, String>,
    ) -> Status {
        self.run(
            call,
            || {
                format!(
                    "vr = {}, value = {}",
                    vr.map_or("NULL".into(), list),
                    value.map_or("NULL".into(), list)
                )
            },
            |inst| {
                let vr = vr.ok_or_else(|| absent("vr[]", "nvr"))?;
                let value = value.ok_or_else(|| absent("value[]", "nvr"))?;
                same_lengths(vr.len(), &[("value[]", value.len())])?;
                let state = inst.now.state;
                let mut checked = Vec::with_capacity(vr.len());
                let extras = S::extras::<M>();
                for (&r, &x) in vr.iter().zip(value) {
                    match extras.of(r) {
                        Some(Extra::Time) => {
                            return Err(format!(
                                "cannot set time (vr {r}) to {x:?}: it is the independent variable; it cannot be set"
                            ))
                        }
                        Some(extra) => {
                            return Err(format!(
                                "cannot set {} (vr {r}) to {x:?}: it is an event indicator, computed by the FMU",
                                Extras::name(extra)
                            ))
                        }
                        None => {}
                    }
                    let def = variables::lookup::<M>(r, ty)?;
                    if !may_set(def, state.phase()) {
                        return Err(format!(
                            "cannot set {} (vr {r}) to {x:?}: {}",
                            def.name,
                            why_not_settable::<S>(def, state)
                        ));
                    }
                    checked.push((r, check(def, x)?));
                }
                // Co-Simulation after initialization: outputs with direct feedthrough follow
                // the new inputs at once (computed on copies, so a refusal changes nothing)
                let inputs_set = checked
                    .iter()
                    .any(|&(r, _)| M::VARIABLES[r as usize].causality == Causality::Input);
                if inst.interface == Interface::CoSimulation && inputs_set {
                    if let Some(model) = inst.now.model.as_ref() {
                        let mut next = model.clone();
                        let mut values = inst.now.values.clone();
                        for &(r, v) in &checked {
                            values.0[r as usize] = v;
                        }
                        next.inputs_changed(&mut values)
                            .map_err(|e| format!("the model refuses the new inputs: {e}"))?;
                        inst.now.model = Some(next);
                        inst.now.values = values;
                        inst.probe = None;
                        return Ok(Done::Ok);
                    }
                }
                for (r, v) in checked {
                    inst.now.values.0[r as usize] = v;
                }
                inst.probe = None;
                // Model Exchange: the inputs take effect at once (see `sync`)
                if inst.interface == Interface::ModelExchange
                    && inst.now.model.is_some()
                    && !vr.is_empty()
                {
                    inst.now.pending.raise(Pending::Inputs);
                }
                Ok(Done::Ok)
            },
        )
    }

    /// Get and set of Strings: the model has no String variables, so any value
    /// reference is refused; `nvr = 0` is fine. `arrays_present`: the value array is not NULL
    /// (only looked at when `nvr > 0`).
    pub(crate) fn string_access(
        &mut self,
        call: S::Call,
        vr: Option<&[u32]>,
        arrays_present: bool,
    ) -> Status {
        self.absent_type_access(call, "String", vr, arrays_present)
    }

    /// Get and set of a type the model has no variables of (FMI 2.0 String; FMI 3.0 String,
    /// Binary, Clock and the integer and float types other than Int32 and Float64): any value
    /// reference is refused, `nvr = 0` is fine.
    pub(crate) fn absent_type_access(
        &mut self,
        call: S::Call,
        type_name: &str,
        vr: Option<&[u32]>,
        arrays_present: bool,
    ) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |_| {
                let vr = vr.ok_or_else(|| absent("vr[]", "nvr"))?;
                if !vr.is_empty() && !arrays_present {
                    return Err(absent("value[]", "nvr"));
                }
                match vr.first() {
                    None => Ok(Done::Ok),
                    Some(&r) => Err(match M::VARIABLES.get(r as usize) {
                        Some(def) => format!(
                            "{} (vr {r}) is a {:?} variable, not a {type_name}; this FMU has no {type_name} variables",
                            def.name, def.ty
                        ),
                        None => match S::extras::<M>().of(r) {
                            Some(extra) => format!(
                                "{} (vr {r}) is a Real variable, not a {type_name}; this FMU has no {type_name} variables",
                                Extras::name(extra)
                            ),
                            None => format!(
                                "value reference {r} does not exist; this FMU has no {type_name} variables"
                            ),
                        },
                    }),
                }
            },
        )
    }
}
