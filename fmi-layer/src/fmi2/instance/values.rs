//! `fmi2Get*` / `fmi2Set*` by value reference: which variable may be set in which state, the
//! checks of every element before any is applied, and where a read value comes from (the
//! instance's values, brought up to date by `refresh`, or the probe model before
//! initialization).

use super::*;

/// May `def` be set in `state`? (FMI 2.0 CS, footnotes of the calling-sequence table.)
fn may_set(def: &VarDef, state: State) -> bool {
    if def.variability == Variability::Constant
        || matches!(
            def.causality,
            Causality::Output | Causality::CalculatedParameter | Causality::Independent
        )
    {
        return false;
    }
    let input = def.causality == Causality::Input;
    match state {
        State::Instantiated => {
            input || matches!(def.initial, Some(Initial::Exact) | Some(Initial::Approx))
        }
        State::InitializationMode => input || def.initial == Some(Initial::Exact),
        State::StepComplete | State::EventMode => {
            input
                || (def.causality == Causality::Parameter
                    && def.variability == Variability::Tunable)
        }
        State::ContinuousTimeMode => input && def.variability == Variability::Continuous,
        _ => false,
    }
}

/// Why `def` cannot be set in `state` (for the message).
fn why_not_settable(def: &VarDef, state: State) -> String {
    match def.causality {
        Causality::Output => "it is an output, computed by the FMU; outputs cannot be set".into(),
        Causality::CalculatedParameter => {
            "it is a calculated parameter, computed by the FMU from the parameters; it cannot be set"
                .into()
        }
        Causality::Independent => "it is the independent variable; it cannot be set".into(),
        _ if def.variability == Variability::Constant => "it is a constant".into(),
        Causality::Parameter if def.variability == Variability::Fixed => format!(
            "it is a fixed parameter: it can be set only in states instantiated and \
             initializationMode (before fmi2ExitInitializationMode), the instance is in {state}"
        ),
        Causality::Input if state == State::ContinuousTimeMode => format!(
            "it is a {} input: in continuousTimeMode only continuous inputs can be set \
             (discrete inputs in eventMode)",
            def.variability.as_str()
        ),
        Causality::Parameter if state == State::ContinuousTimeMode => {
            "parameters cannot be set in continuousTimeMode (tunable parameters in eventMode)"
                .into()
        }
        c => format!(
            "a variable of causality {c:?}, variability {:?} cannot be set in state {state}",
            def.variability
        ),
    }
}

impl<M: Model> Instance<M> {
    pub(super) fn get<T>(
        &mut self,
        call: Call,
        ty: VarType,
        vr: Option<&[u32]>,
        value: Option<&mut [T]>,
        convert: fn(Value) -> T,
    ) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |inst| {
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                same_lengths(vr.len(), &[("value[]", value.len())])?;
                for &r in vr {
                    variables::lookup::<M>(r, ty)?;
                }
                inst.refresh(Need::Values)?;
                let from_init = inst.now.state == State::InitializationMode
                    && vr
                        .iter()
                        .any(|&r| variables::is_calculated(&M::VARIABLES[r as usize]));
                if from_init {
                    inst.probe()?;
                }
                for (out, &r) in value.iter_mut().zip(vr) {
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
    pub(super) fn set<T: Copy + std::fmt::Debug>(
        &mut self,
        call: Call,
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
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                let value = value.ok_or("value[] is NULL with nvr > 0")?;
                same_lengths(vr.len(), &[("value[]", value.len())])?;
                let state = inst.now.state;
                let mut checked = Vec::with_capacity(vr.len());
                for (&r, &x) in vr.iter().zip(value) {
                    let def = variables::lookup::<M>(r, ty)?;
                    if !may_set(def, state) {
                        return Err(format!(
                            "cannot set {} (vr {r}) to {x:?}: {}",
                            def.name,
                            why_not_settable(def, state)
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

    pub fn get_real(&mut self, vr: Option<&[u32]>, value: Option<&mut [f64]>) -> Status {
        self.get(Call::GetReal, VarType::Real, vr, value, |v| match v {
            Value::Real(x) => x,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    pub fn get_integer(&mut self, vr: Option<&[u32]>, value: Option<&mut [i32]>) -> Status {
        self.get(Call::GetInteger, VarType::Integer, vr, value, |v| match v {
            Value::Integer(i) => i,
            other => unreachable!("type checked: {other:?}"),
        })
    }

    /// Booleans as `fmi2Boolean` (1 = true, 0 = false).
    pub fn get_boolean(&mut self, vr: Option<&[u32]>, value: Option<&mut [i32]>) -> Status {
        self.get(Call::GetBoolean, VarType::Boolean, vr, value, |v| match v {
            Value::Boolean(b) => i32::from(b),
            other => unreachable!("type checked: {other:?}"),
        })
    }

    pub fn set_real(&mut self, vr: Option<&[u32]>, value: Option<&[f64]>) -> Status {
        self.set(
            Call::SetReal,
            VarType::Real,
            vr,
            value,
            variables::check_real,
        )
    }

    pub fn set_integer(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetInteger,
            VarType::Integer,
            vr,
            value,
            variables::check_integer,
        )
    }

    /// Booleans as `fmi2Boolean` (any non-zero value is true).
    pub fn set_boolean(&mut self, vr: Option<&[u32]>, value: Option<&[i32]>) -> Status {
        self.set(
            Call::SetBoolean,
            VarType::Boolean,
            vr,
            value,
            variables::check_boolean,
        )
    }

    /// `fmi2GetString` / `fmi2SetString`: the model has no String variables, so any value
    /// reference is refused; `nvr = 0` is fine. `arrays_present`: the value array is not NULL
    /// (only looked at when `nvr > 0`).
    pub(super) fn string_access(
        &mut self,
        call: Call,
        vr: Option<&[u32]>,
        arrays_present: bool,
    ) -> Status {
        self.run(
            call,
            || format!("vr = {}", vr.map_or("NULL".into(), list)),
            |_| {
                let vr = vr.ok_or("vr[] is NULL with nvr > 0")?;
                if !vr.is_empty() && !arrays_present {
                    return Err("value[] is NULL with nvr > 0".into());
                }
                match vr.first() {
                    None => Ok(Done::Ok),
                    Some(&r) => Err(match M::VARIABLES.get(r as usize) {
                        Some(def) => format!(
                            "{} (vr {r}) is a {:?} variable, not a String; this FMU has no String variables",
                            def.name, def.ty
                        ),
                        None => format!(
                            "value reference {r} does not exist; this FMU has no String variables"
                        ),
                    }),
                }
            },
        )
    }

    pub fn get_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::GetString, vr, value_present)
    }

    pub fn set_string(&mut self, vr: Option<&[u32]>, value_present: bool) -> Status {
        self.string_access(Call::SetString, vr, value_present)
    }
}
