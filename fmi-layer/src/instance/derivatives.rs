//! Derivatives, for both standards: directional (and FMI 3.0 adjoint) derivatives (refused
//! while not provided), input derivatives (FMI 2.0 `fmi2SetRealInputDerivatives`: kept until
//! the model exists, then handed to it) and output derivatives.

use super::*;

impl<M: Model, S: Standard> Instance<M, S> {
    /// `GetDirectionalDerivative` (and FMI 3.0 `GetAdjointDerivative`); `capability` is the
    /// attribute that would provide it.
    pub(crate) fn directional_derivative(&mut self, call: S::Call, capability: &str) -> Status {
        self.run(call, String::new, |_| {
            Self::require(
                M::INFO.capabilities.provides_directional_derivative,
                capability,
            )?;
            Err("not implemented by this FMU's model".into())
        })
    }

    /// Hand input derivatives to `model` in order (at `fmi2ExitInitializationMode`, and to
    /// check them against a probe model before).
    pub(super) fn hand_input_derivatives(
        model: &mut M,
        derivatives: &[InputDerivative],
    ) -> Result<(), String> {
        for d in derivatives {
            let def = &M::VARIABLES[d.vr as usize];
            model
                .set_input_derivative(d.vr, d.order, d.value)
                .map_err(|e| {
                    format!(
                        "the derivative of order {} of {} (vr {}) = {} is refused by the model: {e}",
                        d.order, def.name, d.vr, d.value
                    )
                })?;
        }
        Ok(())
    }

    /// The checks of `fmi2SetRealInputDerivatives` that need no model: a Real input of
    /// continuous variability, order >= 1, a finite value.
    pub(super) fn check_input_derivative(
        r: u32,
        order: i32,
        x: f64,
    ) -> Result<&'static VarDef, String> {
        let def = variables::lookup::<M>(r, VarType::Real)?;
        let what = || {
            format!(
                "the derivative of order {order} of {} (vr {r}) = {x}",
                def.name
            )
        };
        if def.causality != Causality::Input {
            return Err(format!(
                "cannot set {}: it is a variable of causality {:?}; only derivatives of inputs can be set",
                what(),
                def.causality
            ));
        }
        if def.variability != Variability::Continuous {
            return Err(format!(
                "cannot set {}: the input has variability {:?}; only continuous inputs have derivatives",
                what(),
                def.variability
            ));
        }
        if order < 1 {
            return Err(format!(
                "cannot set {}: the order must be >= 1 (1 is the first derivative)",
                what()
            ));
        }
        if !x.is_finite() {
            return Err(format!(
                "cannot set {}: the value is not a finite number",
                what()
            ));
        }
        Ok(def)
    }

    /// `fmi2SetRealInputDerivatives`: the `order[i]`-th derivative of the continuous Real input
    /// `vr[i]` for the next `fmi2DoStep`. Every element is checked, including by the model,
    /// before any is applied. Before the model exists (instantiated, initializationMode) the
    /// derivatives are checked against a model built from the current values and kept until
    /// `fmi2ExitInitializationMode`; in stepComplete they go to the model.
    pub(crate) fn input_derivatives(
        &mut self,
        call: S::Call,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&[f64]>,
    ) -> Status {
        self.run(
            call,
            || {
                format!(
                    "vr = {}, order = {}, value = {}",
                    vr.map_or("NULL".into(), list),
                    order.map_or("NULL".into(), list),
                    value.map_or("NULL".into(), list)
                )
            },
            |inst| {
                Self::require(
                    M::INFO.capabilities.can_interpolate_inputs,
                    "canInterpolateInputs",
                )?;
                let vr = vr.ok_or_else(|| absent("vr[]", "nvr"))?;
                let order = order.ok_or_else(|| absent("order[]", "nvr"))?;
                let value = value.ok_or_else(|| absent("value[]", "nvr"))?;
                same_lengths(vr.len(), &[("order[]", order.len()), ("value[]", value.len())])?;
                let mut new = Vec::with_capacity(vr.len());
                for ((&r, &k), &x) in vr.iter().zip(order).zip(value) {
                    Self::check_input_derivative(r, k, x)?;
                    new.push(InputDerivative {
                        vr: r,
                        order: k,
                        value: x,
                    });
                }
                match inst.now.model.as_ref() {
                    Some(model) => {
                        // all or nothing: apply to a copy, keep it if every element is accepted
                        let mut next = model.clone();
                        Self::hand_input_derivatives(&mut next, &new)?;
                        inst.now.model = Some(next);
                    }
                    None => {
                        let mut pending = inst.now.input_derivatives.clone();
                        for d in new {
                            match pending.binary_search_by_key(&(d.vr, d.order), |p| (p.vr, p.order)) {
                                Ok(i) => pending[i] = d,
                                Err(i) => pending.insert(i, d),
                            }
                        }
                        let mut values = inst.now.values.clone();
                        let mut probe =
                            M::initialize(&mut values, inst.now.start_time, inst.now.tolerance)
                                .map_err(|e| {
                                    format!(
                                        "the derivatives cannot be checked against the model while its parameters are invalid: {e}"
                                    )
                                })?;
                        Self::hand_input_derivatives(&mut probe, &pending)?;
                        inst.now.input_derivatives = pending;
                    }
                }
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2GetRealOutputDerivatives`: the `order[i]`-th derivative of the Real output `vr[i]`
    /// at the current time, for the outputs whose derivatives the model knows. All are computed
    /// before any is written (a refused call leaves `value[]` as it was).
    pub(crate) fn output_derivatives(
        &mut self,
        call: S::Call,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&mut [f64]>,
    ) -> Status {
        self.run(
            call,
            || {
                format!(
                    "vr = {}, order = {}",
                    vr.map_or("NULL".into(), list),
                    order.map_or("NULL".into(), list)
                )
            },
            |inst| {
                let max = M::INFO.capabilities.max_output_derivative_order;
                if max == 0 {
                    return Err("not supported (capability maxOutputDerivativeOrder is 0)".into());
                }
                let vr = vr.ok_or_else(|| absent("vr[]", "nvr"))?;
                let order = order.ok_or_else(|| absent("order[]", "nvr"))?;
                let value = value.ok_or_else(|| absent("value[]", "nvr"))?;
                same_lengths(vr.len(), &[("order[]", order.len()), ("value[]", value.len())])?;
                for (&r, &k) in vr.iter().zip(order) {
                    let def = variables::lookup::<M>(r, VarType::Real)?;
                    if def.causality != Causality::Output {
                        return Err(format!(
                            "{} (vr {r}) is a variable of causality {:?}; derivatives are provided for outputs only",
                            def.name, def.causality
                        ));
                    }
                    if !(1..=i64::from(max)).contains(&i64::from(k)) {
                        return Err(format!(
                            "order {k} for {} (vr {r}): the order must be between 1 and maxOutputDerivativeOrder = {max}",
                            def.name
                        ));
                    }
                }
                let model = inst.now.model.as_ref().ok_or_else(|| {
                    format!(
                        "the instance has no model (state {} was restored from a state taken before initialization)",
                        inst.now.state
                    )
                })?;
                let mut out = Vec::with_capacity(vr.len());
                for (&r, &k) in vr.iter().zip(order) {
                    let def = &M::VARIABLES[r as usize];
                    let d = model.output_derivative(r, k).map_err(|e| {
                        format!(
                            "the derivative of order {k} of {} (vr {r}) is not available: {e}",
                            def.name
                        )
                    })?;
                    out.push(d);
                }
                value.copy_from_slice(&out);
                Ok(Done::Ok)
            },
        )
    }
}
