//! A compile-time check that every FMI 3.0 function the crate exports has exactly the C type of
//! the standard: each `tramcar_brake::fmi3Xxx` must coerce to `fmi_sys::fmi3::fmi3XxxTYPE`, the
//! bindgen translation of the `fmi3XxxTYPE` typedef of the FMI 3.0 headers
//! (`fmi3FunctionTypes.h`), an `Option<unsafe extern "C" fn(..) -> ..>`. A function with another
//! parameter list, parameter type, return type or ABI fails to compile here. The runtime test
//! checks that the list of checked names is the one of `tests/fmi3_functions.txt` (the 75
//! functions of the headers, also read by tests/c_abi.rs and tests/python/test_platforms.py).

/// For each `name => name TYPE` pair: a constant of the standard's type initialised with our
/// exported function (a function item coerces to a function pointer only when its signature is
/// the same; our safe `extern "C" fn fmi3GetVersion` coerces to the `unsafe extern "C" fn` of the
/// header as well), and the list of the checked names with the aliases they were checked against.
macro_rules! check {
    ($($name:ident => $ty:ident,)*) => {
        $(
            const _: fmi_sys::fmi3::$ty = Some(tramcar_brake::$name);
        )*
        /// (exported function, `fmi_sys::fmi3` alias it was checked against)
        const CHECKED: &[(&str, &str)] = &[$((stringify!($name), stringify!($ty))),*];
    };
}

check! {
    fmi3ActivateModelPartition => fmi3ActivateModelPartitionTYPE,
    fmi3CompletedIntegratorStep => fmi3CompletedIntegratorStepTYPE,
    fmi3DeserializeFMUState => fmi3DeserializeFMUStateTYPE,
    fmi3DoStep => fmi3DoStepTYPE,
    fmi3EnterConfigurationMode => fmi3EnterConfigurationModeTYPE,
    fmi3EnterContinuousTimeMode => fmi3EnterContinuousTimeModeTYPE,
    fmi3EnterEventMode => fmi3EnterEventModeTYPE,
    fmi3EnterInitializationMode => fmi3EnterInitializationModeTYPE,
    fmi3EnterStepMode => fmi3EnterStepModeTYPE,
    fmi3EvaluateDiscreteStates => fmi3EvaluateDiscreteStatesTYPE,
    fmi3ExitConfigurationMode => fmi3ExitConfigurationModeTYPE,
    fmi3ExitInitializationMode => fmi3ExitInitializationModeTYPE,
    fmi3FreeFMUState => fmi3FreeFMUStateTYPE,
    fmi3FreeInstance => fmi3FreeInstanceTYPE,
    fmi3GetAdjointDerivative => fmi3GetAdjointDerivativeTYPE,
    fmi3GetBinary => fmi3GetBinaryTYPE,
    fmi3GetBoolean => fmi3GetBooleanTYPE,
    fmi3GetClock => fmi3GetClockTYPE,
    fmi3GetContinuousStateDerivatives => fmi3GetContinuousStateDerivativesTYPE,
    fmi3GetContinuousStates => fmi3GetContinuousStatesTYPE,
    fmi3GetDirectionalDerivative => fmi3GetDirectionalDerivativeTYPE,
    fmi3GetEventIndicators => fmi3GetEventIndicatorsTYPE,
    fmi3GetFMUState => fmi3GetFMUStateTYPE,
    fmi3GetFloat32 => fmi3GetFloat32TYPE,
    fmi3GetFloat64 => fmi3GetFloat64TYPE,
    fmi3GetInt16 => fmi3GetInt16TYPE,
    fmi3GetInt32 => fmi3GetInt32TYPE,
    fmi3GetInt64 => fmi3GetInt64TYPE,
    fmi3GetInt8 => fmi3GetInt8TYPE,
    fmi3GetIntervalDecimal => fmi3GetIntervalDecimalTYPE,
    fmi3GetIntervalFraction => fmi3GetIntervalFractionTYPE,
    fmi3GetNominalsOfContinuousStates => fmi3GetNominalsOfContinuousStatesTYPE,
    fmi3GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStatesTYPE,
    fmi3GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicatorsTYPE,
    fmi3GetNumberOfVariableDependencies => fmi3GetNumberOfVariableDependenciesTYPE,
    fmi3GetOutputDerivatives => fmi3GetOutputDerivativesTYPE,
    fmi3GetShiftDecimal => fmi3GetShiftDecimalTYPE,
    fmi3GetShiftFraction => fmi3GetShiftFractionTYPE,
    fmi3GetString => fmi3GetStringTYPE,
    fmi3GetUInt16 => fmi3GetUInt16TYPE,
    fmi3GetUInt32 => fmi3GetUInt32TYPE,
    fmi3GetUInt64 => fmi3GetUInt64TYPE,
    fmi3GetUInt8 => fmi3GetUInt8TYPE,
    fmi3GetVariableDependencies => fmi3GetVariableDependenciesTYPE,
    fmi3GetVersion => fmi3GetVersionTYPE,
    fmi3InstantiateCoSimulation => fmi3InstantiateCoSimulationTYPE,
    fmi3InstantiateModelExchange => fmi3InstantiateModelExchangeTYPE,
    fmi3InstantiateScheduledExecution => fmi3InstantiateScheduledExecutionTYPE,
    fmi3Reset => fmi3ResetTYPE,
    fmi3SerializeFMUState => fmi3SerializeFMUStateTYPE,
    fmi3SerializedFMUStateSize => fmi3SerializedFMUStateSizeTYPE,
    fmi3SetBinary => fmi3SetBinaryTYPE,
    fmi3SetBoolean => fmi3SetBooleanTYPE,
    fmi3SetClock => fmi3SetClockTYPE,
    fmi3SetContinuousStates => fmi3SetContinuousStatesTYPE,
    fmi3SetDebugLogging => fmi3SetDebugLoggingTYPE,
    fmi3SetFMUState => fmi3SetFMUStateTYPE,
    fmi3SetFloat32 => fmi3SetFloat32TYPE,
    fmi3SetFloat64 => fmi3SetFloat64TYPE,
    fmi3SetInt16 => fmi3SetInt16TYPE,
    fmi3SetInt32 => fmi3SetInt32TYPE,
    fmi3SetInt64 => fmi3SetInt64TYPE,
    fmi3SetInt8 => fmi3SetInt8TYPE,
    fmi3SetIntervalDecimal => fmi3SetIntervalDecimalTYPE,
    fmi3SetIntervalFraction => fmi3SetIntervalFractionTYPE,
    fmi3SetShiftDecimal => fmi3SetShiftDecimalTYPE,
    fmi3SetShiftFraction => fmi3SetShiftFractionTYPE,
    fmi3SetString => fmi3SetStringTYPE,
    fmi3SetTime => fmi3SetTimeTYPE,
    fmi3SetUInt16 => fmi3SetUInt16TYPE,
    fmi3SetUInt32 => fmi3SetUInt32TYPE,
    fmi3SetUInt64 => fmi3SetUInt64TYPE,
    fmi3SetUInt8 => fmi3SetUInt8TYPE,
    fmi3Terminate => fmi3TerminateTYPE,
    fmi3UpdateDiscreteStates => fmi3UpdateDiscreteStatesTYPE,
}

#[test]
fn the_checked_functions_are_the_75_of_fmi3_functions_txt() {
    let listed: Vec<&str> = include_str!("fmi3_functions.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .collect();
    assert_eq!(listed.len(), 75, "tests/fmi3_functions.txt");
    let mut sorted = listed.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 75, "tests/fmi3_functions.txt has duplicates");
    for (name, ty) in CHECKED {
        assert_eq!(
            *ty,
            format!("{name}TYPE"),
            "{name} checked against the wrong alias"
        );
    }
    let mut checked: Vec<&str> = CHECKED.iter().map(|(name, _)| *name).collect();
    checked.sort_unstable();
    assert_eq!(
        checked, sorted,
        "the checked names against tests/fmi3_functions.txt"
    );
}
