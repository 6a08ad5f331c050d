//! The contract between the generic FMI layer (both standards) and a model. The layer owns the values of all
//! variables (indexed by value reference, typed by the table), the state machine, logging and
//! the C ABI; the model owns the physics. Nothing here knows about tramcars.

use model_description::{ModelInfo, VarDef, VarType};

/// The current value of one scalar variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Value {
    /// The same value to the bit (Reals by their bits: -0.0 differs from 0.0), as a value the
    /// model recomputes from the same state is.
    pub fn same_bits(self, other: Value) -> bool {
        match (self, other) {
            (Value::Real(x), Value::Real(y)) => x.to_bits() == y.to_bits(),
            (a, b) => a == b,
        }
    }
}

/// Values of every variable of a model, entry `i` for value reference `i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<Value>);

impl Values {
    /// The start values of the table (variables without a start get 0 / false).
    pub fn from_table(table: &[VarDef]) -> Values {
        Values(
            table
                .iter()
                .map(|v| {
                    let s = v.start.unwrap_or(0.0);
                    match v.ty {
                        VarType::Real => Value::Real(s),
                        VarType::Integer => Value::Integer(s as i32),
                        VarType::Boolean => Value::Boolean(s != 0.0),
                    }
                })
                .collect(),
        )
    }
    /// Real value of `vr`. Panics if `vr` is not a Real: a programming error of the model,
    /// caught by the layer's `catch_unwind` and by the model's own tests.
    pub fn real(&self, vr: u32) -> f64 {
        match self.0[vr as usize] {
            Value::Real(x) => x,
            other => panic!("value reference {vr} is not a Real: {other:?}"),
        }
    }
    pub fn integer(&self, vr: u32) -> i32 {
        match self.0[vr as usize] {
            Value::Integer(x) => x,
            other => panic!("value reference {vr} is not an Integer: {other:?}"),
        }
    }
    pub fn boolean(&self, vr: u32) -> bool {
        match self.0[vr as usize] {
            Value::Boolean(x) => x,
            other => panic!("value reference {vr} is not a Boolean: {other:?}"),
        }
    }
    pub fn set_real(&mut self, vr: u32, x: f64) {
        debug_assert!(matches!(self.0[vr as usize], Value::Real(_)));
        self.0[vr as usize] = Value::Real(x);
    }
    pub fn set_integer(&mut self, vr: u32, x: i32) {
        debug_assert!(matches!(self.0[vr as usize], Value::Integer(_)));
        self.0[vr as usize] = Value::Integer(x);
    }
    pub fn set_boolean(&mut self, vr: u32, x: bool) {
        debug_assert!(matches!(self.0[vr as usize], Value::Boolean(_)));
        self.0[vr as usize] = Value::Boolean(x);
    }
}

/// A model's refusal, with a message for the logger (it names the variable and the cause).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError(pub String);

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A model the generic FMI layer can wrap. `Clone` is the FMU state (fmi2GetFMUstate).
pub trait Model: Clone + Send + 'static {
    /// Model-level facts (identifier, units, log categories, default experiment).
    const INFO: ModelInfo;
    /// The variable table; entry `i` has value reference `i`.
    const VARIABLES: &'static [VarDef];
    /// The GUID derived from the generated FMI 2.0 modelDescription.xml.
    const GUID: &'static str;
    /// The FMI 3.0 instantiation token, derived the same way from the FMI 3.0 XML.
    const INSTANTIATION_TOKEN: &'static str;

    /// Build the model at `start_time` from the parameter and input values in `values`
    /// (integrator tolerance `tolerance`, None for the model's default), validating every
    /// parameter, and write the calculated parameters and the outputs at `start_time` into
    /// `values`. Called by the layer in initialization mode (to answer gets of calculated
    /// values) and at fmi2ExitInitializationMode.
    fn initialize(
        values: &mut Values,
        start_time: f64,
        tolerance: Option<f64>,
    ) -> Result<Self, ModelError>;

    /// Advance from the model's current time to `t_end` (> current time), reading the inputs
    /// from `values` and writing the outputs at `t_end` into `values`.
    /// `event` is called once per model event with a short message (for the logEvents category).
    /// On error the model must be unchanged. A step whose outputs or locals would not be
    /// finite numbers must fail (the layer returns what `values` holds with status OK).
    fn do_step(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<(), ModelError>;

    /// As `do_step`, but the step ends early at the model's first discrete event after the
    /// current time and before `t_end` (FMI 3.0 Co-Simulation with early return): returns
    /// `Some(t_event)` with the outputs at `t_event` in `values`, or `None` when the step
    /// reached `t_end`. Stepping on from `t_event` must give the same results as a step that
    /// did not stop. Default: the model has no such events (`do_step`).
    fn do_step_to_event(
        &mut self,
        values: &mut Values,
        t_end: f64,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<Option<f64>, ModelError> {
        self.do_step(values, t_end, event).map(|()| None)
    }

    /// Set the `order`-th time derivative of the continuous Real input `vr` for the next
    /// `do_step` (fmi2SetRealInputDerivatives; the layer has checked that `vr` is a Real input,
    /// that `1 <= order` and that `value` is finite). The derivative holds for one step.
    /// Default: refused (for models without `canInterpolateInputs`).
    fn set_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), ModelError> {
        let _ = value;
        Err(ModelError(format!(
            "input derivatives are not supported (vr {vr}, order {order})"
        )))
    }

    /// The `order`-th time derivative of the Real output `vr` at the current time
    /// (fmi2GetRealOutputDerivatives; the layer has checked that `vr` is a Real output and that
    /// `1 <= order <= maxOutputDerivativeOrder`). Default: refused.
    fn output_derivative(&self, vr: u32, order: i32) -> Result<f64, ModelError> {
        Err(ModelError(format!(
            "output derivatives are not supported (vr {vr}, order {order})"
        )))
    }

    /// Co-Simulation: inputs were set at the current communication point. Bring the outputs
    /// that depend on them directly up to date in `values` (the next `do_step` starts from
    /// these inputs). Unchanged on error. Default: nothing to update.
    fn inputs_changed(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }

    // ------------------------------------------------------------ Model Exchange
    // Called by the layer only when `INFO.model_exchange` is set. The continuous states are
    // the table's variables named by some `derivative_of`, ordered as their derivatives
    // appear in the table; `x`, `dx` and `nominal` have that many elements, `z` has
    // `number_of_event_indicators`.

    /// The continuous states at the current time.
    fn me_states(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    /// Nominal magnitudes of the continuous states.
    fn me_nominals(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }
    /// Set the independent variable time.
    fn me_set_time(&mut self, t: f64) -> Result<(), ModelError> {
        Err(ModelError(format!(
            "Model Exchange is not supported (t = {t})"
        )))
    }
    /// Set the continuous states (refuses non-finite values; unchanged on error).
    fn me_set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        Err(ModelError(format!(
            "Model Exchange is not supported ({} states)",
            x.len()
        )))
    }
    /// Derivatives of the continuous states in the current mode.
    fn me_derivatives(&self, dx: &mut [f64]) {
        dx.fill(0.0);
    }
    /// Event indicators (an event is a sign change).
    fn me_event_indicators(&self, z: &mut [f64]) {
        z.fill(1.0);
    }
    /// Event iteration at the current time (inputs from `values`); whether the master must
    /// re-read the continuous states and restart its integrator (`valuesOfContinuousStatesChanged`):
    /// true when the states jumped and also when the right-hand side switched (a mode change),
    /// false when neither did. Unchanged on error.
    fn me_event_update(
        &mut self,
        values: &Values,
        event: &mut dyn FnMut(std::fmt::Arguments<'_>),
    ) -> Result<bool, ModelError> {
        let _ = (values, event);
        Err(ModelError("Model Exchange is not supported".into()))
    }
    /// An integrator step of the master has been completed.
    fn me_completed_step(&mut self) {}
    /// Set the inputs from `values` (Model Exchange: inputs take effect at once) and write the
    /// outputs and other calculated variables at the current state into `values`.
    fn me_sync(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let _ = values;
        Err(ModelError("Model Exchange is not supported".into()))
    }

    /// Write the outputs and locals at the model's current state into `values`, as `do_step`
    /// and `me_sync` leave them. The layer checks a restored FMU state with it: values that are
    /// current (no Model Exchange set pending) must be exactly what the model's state gives,
    /// bit for bit, or no run could have saved them. Default: writes nothing (no check).
    fn current_values(&self, values: &mut Values) {
        let _ = values;
    }

    /// Plain-data bytes of the model's complete state (for fmi2SerializeFMUstate).
    fn serialize(&self, out: &mut Vec<u8>);
    /// Inverse of `serialize`; refuses malformed bytes.
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError>;
    /// Whether a deserialized model fits the FMU state around it: `time` is the instance's
    /// time (Co-Simulation: the last communication point; Model Exchange: the model's time)
    /// and `start_time` the experiment's. A model that keeps its own clock refuses a state
    /// whose clock disagrees (no run could produce it). Default: nothing to check.
    fn check_restored(&self, time: f64, start_time: f64) -> Result<(), ModelError> {
        let _ = (time, start_time);
        Ok(())
    }
}
