//! The check of a model's declared dependencies (`ModelStructure`) against what its values
//! actually depend on, for the models' own tests: each known is perturbed alone and the
//! unknowns that change are its actual dependents.
//!
//! - Initial unknowns (`InitialUnknowns`, FMI 2.0; `InitialUnknown`, FMI 3.0): the values that
//!   `Model::initialize` writes (what the layer answers in Initialization Mode) for each
//!   parameter with `initial = exact` and each input perturbed alone. Every initial unknown
//!   must have a list (`Deps::Of`; a missing list makes an importer assume it depends on
//!   every known, which OMSimulator reports as an algebraic loop when an input is connected)
//!   and the list must be exactly the knowns that changed it in at least one of the probe
//!   points. A discrete initial unknown (a Boolean, a discrete Real) is a switch of continuous
//!   quantities: a known shows in it only where the switch flips, so its list must contain every
//!   known that changed it, and may name more (the knowns of the quantities it switches on,
//!   listed in the table with that reason).
//! - Outputs and state derivatives (`Outputs`, `Derivatives`; Model Exchange): at points of a
//!   run, each continuous state and each input perturbed alone (`me_set_states`, `me_sync`,
//!   `me_derivatives`); the list must be exactly what changed the unknown at one of the points.
//!
//! "Changed" is a change of the bits: a perturbation that the model does not read changes
//! nothing, one that it reads changes the result (the perturbations are large enough for
//! that, 1e-3 relative; the initial unknowns also get large moves, half and twice, which
//! cross the switches that decide the mode at the start). Over-declared dependencies show up as
//! well as missing ones, as long as the probe points cover the modes in which each dependency
//! acts: the caller picks them.

use crate::model::{Model, Value, Values};
use model_description::{
    is_initial_unknown, Causality, Deps, Initial, VarDef, VarType, Variability,
};
use std::collections::BTreeSet;

/// The variables an initial unknown may depend on: inputs and parameters with
/// `initial = exact` (FMI 2.0 section 2.2.8; FMI 3.0 section 2.4.8).
fn is_known(v: &VarDef) -> bool {
    match v.causality {
        Causality::Input => true,
        Causality::Parameter => v.initial == Some(Initial::Exact),
        _ => false,
    }
}

/// The values `value` is moved to, each alone, inside `[min, max]`: a small step (Real: 1e-3
/// relative, at least 1e-3 absolute; Integer: 1), up or else down, which shows where a
/// continuous value reads the known; and two large ones (half and twice the value, or -1 and 1
/// around 0), which show the knowns that act through a switch (a mode at the start, a Boolean).
/// A Boolean is negated.
fn moves(v: &VarDef, value: Value) -> Vec<Value> {
    let (min, max) = (
        v.min.unwrap_or(f64::NEG_INFINITY),
        v.max.unwrap_or(f64::INFINITY),
    );
    let inside = |y: f64| (min..=max).contains(&y);
    let mut out = Vec::new();
    match value {
        Value::Real(x) => {
            let step = 1e-3 * x.abs().max(1.0);
            if let Some(y) = [x + step, x - step].into_iter().find(|y| inside(*y)) {
                out.push(y);
            }
            let large = if x == 0.0 {
                [-1.0, 1.0]
            } else {
                [0.5 * x, 2.0 * x]
            };
            out.extend(large.into_iter().map(|y| y.clamp(min, max)));
            out.retain(|y| *y != x);
            out.dedup();
            out.into_iter().map(Value::Real).collect()
        }
        Value::Integer(i) => {
            let mut ys = vec![i + 1, i - 1, i / 2, i * 2];
            ys.retain(|&j| j != i && inside(j as f64));
            ys.dedup();
            ys.into_iter().map(Value::Integer).collect()
        }
        Value::Boolean(b) => vec![Value::Boolean(!b)],
    }
}

fn names(set: &BTreeSet<&'static str>) -> String {
    set.iter().copied().collect::<Vec<_>>().join(", ")
}

/// Compare the dependencies found (`actual`, per unknown) with the declared ones; the
/// differences, one line each.
fn compare(
    what: &str,
    unknowns: &[&'static VarDef],
    declared: impl Fn(&VarDef) -> Deps,
    one_sided: impl Fn(&VarDef) -> bool,
    actual: &[BTreeSet<&'static str>],
) -> Vec<String> {
    let mut errors = Vec::new();
    for (u, found) in unknowns.iter().zip(actual) {
        match declared(u) {
            Deps::All => errors.push(format!(
                "{what} `{}` has no dependencies list (it depends on: {})",
                u.name,
                names(found)
            )),
            Deps::Of(list) => {
                let list: BTreeSet<&'static str> = list.iter().copied().collect();
                let missing: BTreeSet<_> = found.difference(&list).copied().collect();
                let unused: BTreeSet<_> = list.difference(found).copied().collect();
                if !missing.is_empty() {
                    errors.push(format!(
                        "{what} `{}` depends on {} too, which its list does not name",
                        u.name,
                        names(&missing)
                    ));
                }
                if !unused.is_empty() && !one_sided(u) {
                    errors.push(format!(
                        "{what} `{}` lists {}, on which it depends at none of the probe points",
                        u.name,
                        names(&unused)
                    ));
                }
            }
        }
    }
    errors
}

/// Check the dependencies of every initial unknown of `M`: for each probe point (start values
/// to set on top of the table's, as (value reference, value)), each known is perturbed alone
/// and `M::initialize` run at `start_time`. Returns the differences (empty: every initial
/// unknown has a list, and it is exact at these points). A probe point the model refuses is
/// an error of the caller (panics); a move it refuses (out of a combined range) is skipped.
pub fn check_initial_unknowns<M: Model>(
    probes: &[&[(u32, Value)]],
    start_time: f64,
) -> Vec<String> {
    let vars = M::VARIABLES;
    let unknowns: Vec<&'static VarDef> = vars
        .iter()
        .filter(|v| is_initial_unknown(v, vars))
        .collect();
    let knowns: Vec<&'static VarDef> = vars.iter().filter(|v| is_known(v)).collect();
    let mut actual = vec![BTreeSet::new(); unknowns.len()];
    let initialized = |values: &Values| {
        let mut values = values.clone();
        M::initialize(&mut values, start_time, None).map(|_| values)
    };
    for probe in probes {
        let mut start = Values::from_table(vars);
        for &(vr, value) in *probe {
            start.0[vr as usize] = value;
        }
        let base = initialized(&start)
            .unwrap_or_else(|e| panic!("the probe point {probe:?} is refused: {}", e.0));
        for k in &knowns {
            for p in moves(k, start.0[k.vr as usize]) {
                let mut values = start.clone();
                values.0[k.vr as usize] = p;
                // a value the model refuses (out of a combined range) shows nothing
                let Ok(after) = initialized(&values) else {
                    continue;
                };
                for (u, found) in unknowns.iter().zip(actual.iter_mut()) {
                    if !base.0[u.vr as usize].same_bits(after.0[u.vr as usize]) {
                        found.insert(k.name);
                    }
                }
            }
        }
    }
    compare(
        "initial unknown",
        &unknowns,
        |u| u.initial_deps,
        |u| u.variability == Variability::Discrete,
        &actual,
    )
}

/// Check the `Outputs` and `Derivatives` lists of a Model Exchange model: at each probe point
/// (a model and the values it was synchronised with, e.g. states of a run in its different
/// modes), each continuous state and each input is perturbed alone; an output (read through
/// `me_sync`) or a state derivative (`me_derivatives`) that changes depends on it. Only Real
/// continuous outputs are checked (a discrete output changes only at events, where the
/// standard does not ask for a list of direct dependencies). Returns the differences.
pub fn check_outputs_and_derivatives<M: Model>(probes: &[(M, Values)]) -> Vec<String> {
    let vars = M::VARIABLES;
    let states: Vec<&'static str> = vars.iter().filter_map(|v| v.derivative_of).collect();
    let derivatives: Vec<&'static VarDef> =
        vars.iter().filter(|v| v.derivative_of.is_some()).collect();
    let outputs: Vec<&'static VarDef> = vars
        .iter()
        .filter(|v| {
            v.causality == Causality::Output
                && v.ty == VarType::Real
                && v.variability == Variability::Continuous
        })
        .collect();
    let inputs: Vec<&'static VarDef> = vars
        .iter()
        .filter(|v| v.causality == Causality::Input && v.ty == VarType::Real)
        .collect();
    let mut found_out = vec![BTreeSet::new(); outputs.len()];
    let mut found_der = vec![BTreeSet::new(); derivatives.len()];
    let n = states.len();
    for (model, values) in probes {
        let evaluate = |m: &M, v: &Values| {
            let mut m = m.clone();
            let mut v = v.clone();
            m.me_sync(&mut v).expect("me_sync at a probe point");
            let mut dx = vec![0.0; n];
            m.me_derivatives(&mut dx);
            (v, dx)
        };
        let (base_v, base_dx) = evaluate(model, values);
        let mut x = vec![0.0; n];
        model.me_states(&mut x);
        let mut record = |known: &'static str, (v, dx): (Values, Vec<f64>)| {
            for (o, found) in outputs.iter().zip(found_out.iter_mut()) {
                if !base_v.0[o.vr as usize].same_bits(v.0[o.vr as usize]) {
                    found.insert(known);
                }
            }
            for (i, found) in found_der.iter_mut().enumerate() {
                if dx[i].to_bits() != base_dx[i].to_bits() {
                    found.insert(known);
                }
            }
        };
        for (i, state) in states.iter().enumerate() {
            let mut y = x.clone();
            y[i] += 1e-3 * y[i].abs().max(1.0);
            let mut m = model.clone();
            m.me_set_states(&y).expect("perturbed states");
            record(state, evaluate(&m, values));
        }
        for input in &inputs {
            let mut v = values.clone();
            let Value::Real(u) = v.0[input.vr as usize] else {
                unreachable!("a Real input")
            };
            v.0[input.vr as usize] = Value::Real(u + 1e-3 * u.abs().max(1.0));
            record(input.name, evaluate(model, &v));
        }
    }
    let mut errors = compare("output", &outputs, |v| v.output_deps, |_| false, &found_out);
    errors.extend(compare(
        "state derivative",
        &derivatives,
        |v| v.output_deps,
        |_| false,
        &found_der,
    ));
    errors
}
