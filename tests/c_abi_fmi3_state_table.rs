//! Every FMI 3.0 function in every state this FMU can be in, through the C ABI, against the
//! state machines of the FMI 3.0.1 standard (section 4.2 for Co-Simulation, 3.2 for Model
//! Exchange, 2.3 for the common states), written out in tests/common/standard3.rs
//! independently of the layer's own table (fmi-layer/src/fmi3/state.rs). The layer's
//! documented departures (the first comment of state.rs) are listed in
//! `standard3::DOCUMENTED`, each with its reason; any other difference fails the test.
//!
//! Three kinds of instances: Co-Simulation with eventModeUsed = false, Co-Simulation with
//! eventModeUsed = true, Model Exchange. Each call is made once, with valid arguments, on a
//! fresh instance brought into the state:
//! - allowed by the table: not refused for the state (no "not allowed" in a message), and the
//!   status this FMU gives for valid arguments (`expected`);
//! - not allowed: fmi3Error, a logged error message naming the function and containing "not
//!   allowed", and the instance unchanged (its serialized FMU state is the same bytes, and a
//!   harmless call allowed in the state still succeeds);
//! - the functions this FMU does not provide (clocks, configuration mode, directional and
//!   adjoint derivatives, fmi3EvaluateDiscreteStates, Scheduled Execution): fmi3Error with a
//!   message naming the function in every state, the instance unchanged.
//!
//! The layer's error state (after a failed step) is reached by restoring a serialized state
//! whose state byte was edited and re-sealed (format: fmi-layer/src/serialize.rs), as
//! tests/c_abi_state_table.rs does for FMI 2.0.

mod common;

use common::fmi3::{lib3, nx, nz, time_vr, vr, Fmu3, Kind, ERROR, OK};
use common::standard3::{
    allowed, documented, expected_acceptance, refused_anyway, states_of, FUNCTIONS, S3,
};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

/// The three kinds of instances the table is checked for.
const KINDS: [Kind; 3] = [Kind::CS, Kind::CS_EVENT, Kind::Me];

/// The continuous states at t = 0 of the default experiment (valid states to set).
fn initial_states() -> &'static Vec<f64> {
    static X: OnceLock<Vec<f64>> = OnceLock::new();
    X.get_or_init(|| {
        let f = in_state(Kind::Me, S3::ContinuousTimeMode);
        let (s, x) = f.get_states_n(nx());
        assert_eq!(s, OK);
        x
    })
}

/// A fresh instance of `kind` in `state`.
fn in_state(kind: Kind, state: S3) -> Fmu3 {
    let f = Fmu3::new(kind);
    let ok = |s: u32, what: &str| assert_eq!(s, OK, "{kind:?} to {state:?}: {what}");
    if state == S3::Instantiated {
        return f;
    }
    ok(f.enter_default(), "fmi3EnterInitializationMode");
    if state == S3::InitializationMode {
        return f;
    }
    ok(f.exit_init(), "fmi3ExitInitializationMode");
    // now in Step Mode (Co-Simulation without event mode) or Event Mode
    match (kind, state) {
        (Kind::Me, S3::ContinuousTimeMode | S3::Terminated | S3::Error) => {
            ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
            ok(
                f.enter_continuous_time_mode(),
                "fmi3EnterContinuousTimeMode",
            );
        }
        (Kind::Cs { .. }, S3::StepMode | S3::Terminated | S3::Error) if kind.event_mode_used() => {
            ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
            ok(f.enter_step_mode(), "fmi3EnterStepMode");
        }
        _ => {}
    }
    match state {
        S3::Terminated => ok(f.terminate(), "fmi3Terminate"),
        S3::Error => {
            if !kind.is_me() {
                // a state of a stepping instance, t = 0.05
                ok(f.do_step(0.0, 0.05).status, "fmi3DoStep");
            }
            f.force_state(S3::Error.code());
        }
        _ => {}
    }
    assert_eq!(
        f.state_code(),
        state.code(),
        "{kind:?}: not in {state:?} after the set-up"
    );
    f
}

/// A call allowed in `state` that changes nothing, to see that the instance still works
/// there.
fn harmless(f: &Fmu3, state: S3) -> u32 {
    match state {
        S3::Instantiated => f.set_f64(&[], &[]),
        S3::ContinuousTimeMode => f.get_states_n(nx()).0,
        _ => f.get_f64(&[vr::TRAMCAR_MASS]).0,
    }
}

/// Call `function` once with arguments that are valid wherever it is allowed.
fn invoke(f: &Fmu3, function: &str, state: S3) -> u32 {
    let l = lib3();
    let c = f.c;
    let one = [vr::TRAMCAR_MASS];
    // SAFETY: a live instance; every array has (at least) the length given with it; output
    // pointers point to locals.
    unsafe {
        match function {
            "fmi3SetDebugLogging" => f.debug_logging(true, &["logEvents"]),
            "fmi3FreeInstance" => unreachable!("see free_instance_in_every_state"),
            "fmi3EnterInitializationMode" => f.enter_default(),
            "fmi3ExitInitializationMode" => f.exit_init(),
            "fmi3EnterEventMode" => f.enter_event_mode(),
            "fmi3Terminate" => f.terminate(),
            "fmi3Reset" => f.reset(),
            // the types this FMU has no variables of: nValueReferences = 0
            "fmi3GetFloat32" => l.fmi3GetFloat32(c, null(), 0, null_mut(), 0),
            "fmi3GetInt8" => l.fmi3GetInt8(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt8" => l.fmi3GetUInt8(c, null(), 0, null_mut(), 0),
            "fmi3GetInt16" => l.fmi3GetInt16(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt16" => l.fmi3GetUInt16(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt32" => l.fmi3GetUInt32(c, null(), 0, null_mut(), 0),
            "fmi3GetInt64" => l.fmi3GetInt64(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt64" => l.fmi3GetUInt64(c, null(), 0, null_mut(), 0),
            "fmi3GetString" => l.fmi3GetString(c, null(), 0, null_mut(), 0),
            "fmi3GetBinary" => l.fmi3GetBinary(c, null(), 0, null_mut(), null_mut(), 0),
            "fmi3SetFloat32" => l.fmi3SetFloat32(c, null(), 0, null(), 0),
            "fmi3SetInt8" => l.fmi3SetInt8(c, null(), 0, null(), 0),
            "fmi3SetUInt8" => l.fmi3SetUInt8(c, null(), 0, null(), 0),
            "fmi3SetInt16" => l.fmi3SetInt16(c, null(), 0, null(), 0),
            "fmi3SetUInt16" => l.fmi3SetUInt16(c, null(), 0, null(), 0),
            "fmi3SetUInt32" => l.fmi3SetUInt32(c, null(), 0, null(), 0),
            "fmi3SetInt64" => l.fmi3SetInt64(c, null(), 0, null(), 0),
            "fmi3SetUInt64" => l.fmi3SetUInt64(c, null(), 0, null(), 0),
            "fmi3SetString" => l.fmi3SetString(c, null(), 0, null(), 0),
            "fmi3SetBinary" => l.fmi3SetBinary(c, null(), 0, null(), null(), 0),
            "fmi3GetFloat64" => {
                f.get_f64(&[vr::TRAMCAR_MASS, vr::BRAKING_DISTANCE, time_vr()])
                    .0
            }
            "fmi3GetInt32" => f.get_i32(&[vr::ABSORBER_COUNT]).0,
            "fmi3GetBoolean" => f.get_bool(&[vr::ARRESTED, vr::ROPE_SLACK]).0,
            "fmi3SetFloat64" => f.set_f64(&[vr::EXTERNAL_FORCE], &[1.0]),
            "fmi3SetInt32" => f.set_i32(&[vr::ABSORBER_COUNT], &[2]),
            // no Boolean variable can be set (all are outputs)
            "fmi3SetBoolean" => f.set_bool(&[], &[]),
            // this FMU has no clocks: value reference 0 is not one
            "fmi3GetClock" => {
                let mut v = [false];
                l.fmi3GetClock(c, one.as_ptr(), 1, v.as_mut_ptr())
            }
            "fmi3SetClock" => l.fmi3SetClock(c, one.as_ptr(), 1, [true].as_ptr()),
            "fmi3GetIntervalDecimal" => {
                let (mut i, mut q) = ([0.0], [0u32]);
                l.fmi3GetIntervalDecimal(c, one.as_ptr(), 1, i.as_mut_ptr(), q.as_mut_ptr())
            }
            "fmi3GetIntervalFraction" => {
                let (mut i, mut r, mut q) = ([0u64], [0u64], [0u32]);
                l.fmi3GetIntervalFraction(
                    c,
                    one.as_ptr(),
                    1,
                    i.as_mut_ptr(),
                    r.as_mut_ptr(),
                    q.as_mut_ptr(),
                )
            }
            "fmi3GetShiftDecimal" => {
                let mut i = [0.0];
                l.fmi3GetShiftDecimal(c, one.as_ptr(), 1, i.as_mut_ptr())
            }
            "fmi3GetShiftFraction" => {
                let (mut i, mut r) = ([0u64], [0u64]);
                l.fmi3GetShiftFraction(c, one.as_ptr(), 1, i.as_mut_ptr(), r.as_mut_ptr())
            }
            "fmi3SetIntervalDecimal" => {
                l.fmi3SetIntervalDecimal(c, one.as_ptr(), 1, [0.1].as_ptr())
            }
            "fmi3SetIntervalFraction" => {
                l.fmi3SetIntervalFraction(c, one.as_ptr(), 1, [1u64].as_ptr(), [10u64].as_ptr())
            }
            "fmi3SetShiftDecimal" => l.fmi3SetShiftDecimal(c, one.as_ptr(), 1, [0.0].as_ptr()),
            "fmi3SetShiftFraction" => {
                l.fmi3SetShiftFraction(c, one.as_ptr(), 1, [0u64].as_ptr(), [10u64].as_ptr())
            }
            "fmi3GetNumberOfVariableDependencies" => {
                let mut n = 0usize;
                l.fmi3GetNumberOfVariableDependencies(c, vr::BRAKING_DISTANCE, &mut n)
            }
            "fmi3GetVariableDependencies" => {
                let mut n = 0usize;
                let s = l.fmi3GetNumberOfVariableDependencies(c, vr::BRAKING_DISTANCE, &mut n);
                if s != OK {
                    // ask with 0 elements (the state check comes first)
                    n = 0;
                }
                let (mut a, mut b, mut d, mut k) = (
                    vec![0usize; n],
                    vec![0u32; n],
                    vec![0usize; n],
                    vec![0u32; n],
                );
                l.fmi3GetVariableDependencies(
                    c,
                    vr::BRAKING_DISTANCE,
                    a.as_mut_ptr(),
                    b.as_mut_ptr(),
                    d.as_mut_ptr(),
                    k.as_mut_ptr(),
                    n,
                )
            }
            "fmi3GetFMUState" => {
                let (s, mut st) = f.get_state();
                f.free_state(&mut st);
                s
            }
            "fmi3SetFMUState" => {
                let (_, mut st) = f.get_state();
                let s = f.set_state(st);
                f.free_state(&mut st);
                s
            }
            "fmi3FreeFMUState" => {
                let (_, mut st) = f.get_state();
                f.free_state(&mut st)
            }
            "fmi3SerializedFMUStateSize" => {
                let (_, mut st) = f.get_state();
                let mut n = 0;
                let s = l.fmi3SerializedFMUStateSize(c, st, &mut n);
                f.free_state(&mut st);
                s
            }
            "fmi3SerializeFMUState" => {
                let (_, mut st) = f.get_state();
                let mut n = 0;
                l.fmi3SerializedFMUStateSize(c, st, &mut n);
                let mut buf = vec![0u8; n];
                let s = l.fmi3SerializeFMUState(c, st, buf.as_mut_ptr(), n);
                f.free_state(&mut st);
                s
            }
            "fmi3DeserializeFMUState" => {
                let (_, mut st) = f.get_state();
                let (_, bytes) = f.serialize(st);
                f.free_state(&mut st);
                let (s, mut st) = f.deserialize(&bytes);
                f.free_state(&mut st);
                s
            }
            "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
                let (unknown, known, seed) = ([vr::BRAKING_DISTANCE], [vr::EXTERNAL_FORCE], [1.0]);
                let mut out = [0.0];
                let g = if function == "fmi3GetDirectionalDerivative" {
                    l.fmi3GetDirectionalDerivative
                        .as_ref()
                        .expect("fmi3GetDirectionalDerivative")
                } else {
                    l.fmi3GetAdjointDerivative
                        .as_ref()
                        .expect("fmi3GetAdjointDerivative")
                };
                g(
                    c,
                    unknown.as_ptr(),
                    1,
                    known.as_ptr(),
                    1,
                    seed.as_ptr(),
                    1,
                    out.as_mut_ptr(),
                    1,
                )
            }
            "fmi3EnterConfigurationMode" => l.fmi3EnterConfigurationMode(c),
            "fmi3ExitConfigurationMode" => l.fmi3ExitConfigurationMode(c),
            "fmi3EvaluateDiscreteStates" => l.fmi3EvaluateDiscreteStates(c),
            "fmi3UpdateDiscreteStates" => f.update_discrete_states().status,
            "fmi3EnterContinuousTimeMode" => f.enter_continuous_time_mode(),
            "fmi3CompletedIntegratorStep" => f.completed_integrator_step().0,
            // forward in Continuous-Time Mode, the event instant's own time in Event Mode
            "fmi3SetTime" => f.set_time(if state == S3::ContinuousTimeMode {
                0.01
            } else {
                0.0
            }),
            "fmi3SetContinuousStates" => f.set_states(initial_states()),
            "fmi3GetContinuousStateDerivatives" => f.get_derivatives_n(nx()).0,
            "fmi3GetEventIndicators" => f.get_indicators_n(nz()).0,
            "fmi3GetContinuousStates" => f.get_states_n(nx()).0,
            "fmi3GetNominalsOfContinuousStates" => f.get_nominals_n(nx()).0,
            "fmi3GetNumberOfEventIndicators" => {
                let mut n = 0usize;
                l.fmi3GetNumberOfEventIndicators(c, &mut n)
            }
            "fmi3GetNumberOfContinuousStates" => {
                let mut n = 0usize;
                l.fmi3GetNumberOfContinuousStates(c, &mut n)
            }
            "fmi3EnterStepMode" => f.enter_step_mode(),
            "fmi3GetOutputDerivatives" => {
                let mut v = [f64::NAN];
                l.fmi3GetOutputDerivatives(
                    c,
                    [vr::TRAMCAR_POSITION].as_ptr(),
                    1,
                    [1].as_ptr(),
                    v.as_mut_ptr(),
                    1,
                )
            }
            // the step mode the tests reach is at t = 0
            "fmi3DoStep" => f.do_step(0.0, 0.01).status,
            "fmi3ActivateModelPartition" => l.fmi3ActivateModelPartition(c, 0, 0.0),
            other => panic!("no call for {other}"),
        }
    }
}

/// The status a call with `invoke`'s arguments gives where the state machine allows it.
fn expected(function: &str, state: S3) -> u32 {
    match function {
        // absorber.count is a fixed parameter: settable only before initialization is done
        "fmi3SetInt32" if !matches!(state, S3::Instantiated | S3::InitializationMode) => ERROR,
        _ => OK,
    }
}

/// Check one call of `function` on a fresh instance of `kind` in `state`; a difference from
/// the standard's table (with the documented departures) is returned, other failures panic.
fn check(kind: Kind, state: S3, function: &str) -> Option<String> {
    let mut f = in_state(kind, state);
    let before = f.snapshot();
    f.new_messages();
    let status = invoke(&f, function, state);
    let errors = f.new_errors();
    let context = format!("{function} in {} ({kind:?})", state.name());
    assert!(
        status == OK || status == ERROR,
        "{context}: status {status} (only fmi3OK or fmi3Error expected)"
    );
    let unchanged = |f: &mut Fmu3, why: &str| {
        assert_eq!(
            f.snapshot(),
            before,
            "{context} ({why}) changed the instance"
        );
        assert_eq!(
            harmless(f, state),
            OK,
            "{context}: the instance is no longer usable in {}: {:?}",
            state.name(),
            f.new_messages()
        );
    };
    if status == ERROR {
        assert!(!errors.is_empty(), "{context}: fmi3Error without a message");
        assert!(
            errors.iter().any(|m| m.contains(function)),
            "{context}: no message names the function: {errors:?}"
        );
    }
    let not_allowed = errors.iter().any(|m| m.contains("not allowed"));
    if refused_anyway(function) {
        assert_eq!(status, ERROR, "{context}: this FMU does not provide it");
        unchanged(&mut f, "refused anyway");
        return None;
    }
    match expected_acceptance(function, kind, state) {
        Some(true) => {
            if status == ERROR && not_allowed {
                return Some(format!(
                    "{context}: the standard allows it, the layer refuses it for the state: {errors:?}"
                ));
            }
            assert_eq!(status, expected(function, state), "{context}: {errors:?}");
            None
        }
        Some(false) => {
            if status != ERROR {
                return Some(format!(
                    "{context}: the standard does not allow it, the layer accepts it (fmi3OK)"
                ));
            }
            if !not_allowed {
                return Some(format!(
                    "{context}: refused, but not for the state (no \"not allowed\"): {errors:?}"
                ));
            }
            unchanged(&mut f, "refused");
            None
        }
        None => {
            // documented: refused by the body, with its own reason
            assert_eq!(status, ERROR, "{context}: must be refused");
            let d = documented(function, kind, state).expect("a documented departure");
            assert!(
                !not_allowed,
                "{context}: documented as refused by the body ({})",
                d.reason
            );
            unchanged(&mut f, "refused by the body");
            None
        }
    }
}

#[test]
fn every_fmi3_function_in_every_state_follows_the_standards_table() {
    let mut differences = Vec::new();
    let mut checked = 0;
    for kind in KINDS {
        for state in states_of(kind) {
            for function in FUNCTIONS.iter().filter(|f| **f != "fmi3FreeInstance") {
                if let Some(d) = check(kind, state, function) {
                    differences.push(d);
                }
                checked += 1;
            }
        }
    }
    // 70 functions in 5 (Co-Simulation), 6 (with Event Mode) and 6 (Model Exchange) states
    assert_eq!(checked, 70 * (5 + 6 + 6));
    assert!(
        differences.is_empty(),
        "{} undocumented differences from the FMI 3.0.1 state machines:\n{}",
        differences.len(),
        differences.join("\n")
    );
}

/// The functions this FMU does not provide: where the standard's state machine would not
/// allow them either, the layer's message should say so; where it would, the message names
/// why this FMU refuses. Informational: printed, never failing (the refusal itself is
/// asserted by the test above).
#[test]
fn reasons_of_the_refusals_of_what_this_fmu_does_not_provide() {
    for kind in KINDS {
        for state in states_of(kind) {
            for function in FUNCTIONS.iter().filter(|f| refused_anyway(f)) {
                let mut f = in_state(kind, state);
                f.new_messages();
                assert_eq!(invoke(&f, function, state), ERROR);
                let errors = f.new_errors();
                let by_state = errors.iter().any(|m| m.contains("not allowed"));
                if by_state == allowed(function, kind, state) {
                    eprintln!(
                        "note: {function} in {} ({kind:?}): standard allows = {}, layer's reason: {errors:?}",
                        state.name(),
                        allowed(function, kind, state)
                    );
                }
            }
        }
    }
}

#[test]
fn free_instance_works_in_every_state() {
    for kind in KINDS {
        for state in states_of(kind) {
            let f = in_state(kind, state);
            // an FMU state left allocated is freed with the instance
            let (s, _left) = f.get_state();
            assert_eq!(s, OK);
            drop(f); // fmi3FreeInstance
        }
    }
    // NULL is ignored (2.3.1)
    // SAFETY: NULL is allowed for fmi3FreeInstance.
    unsafe { lib3().fmi3FreeInstance(null_mut()) };
}

#[test]
fn the_refusals_name_the_interface_the_function_belongs_to() {
    // a function of the other interface is refused in every state with a message that says
    // which interface it belongs to
    for (kind, function, interface) in [
        (Kind::CS, "fmi3GetContinuousStates", "Model Exchange"),
        (
            Kind::CS_EVENT,
            "fmi3EnterContinuousTimeMode",
            "Model Exchange",
        ),
        (Kind::Me, "fmi3DoStep", "Co-Simulation"),
        (Kind::Me, "fmi3EnterStepMode", "Co-Simulation"),
    ] {
        for state in states_of(kind) {
            let mut f = in_state(kind, state);
            f.new_messages();
            assert_eq!(invoke(&f, function, state), ERROR);
            let errors = f.new_errors();
            assert!(
                errors
                    .iter()
                    .any(|m| m.contains(function) && m.contains(interface)),
                "{function} in {} ({kind:?}): {errors:?}",
                state.name()
            );
        }
    }
}

#[test]
fn functions_without_an_instance() {
    // SAFETY: no arguments; a static string.
    let v = unsafe { std::ffi::CStr::from_ptr(lib3().fmi3GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "3.0");
    // a wrong instantiation token: NULL
    assert!(Fmu3::try_new(Kind::CS, "x", "{wrong token}", true).is_none());
    assert!(Fmu3::try_new(Kind::Me, "x", "{wrong token}", true).is_none());
    // Scheduled Execution is not provided: NULL
    let name = std::ffi::CString::new("se").unwrap();
    let token = std::ffi::CString::new(common::fmi3::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid C strings; no callbacks.
    let c = unsafe {
        lib3().fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            null_mut(),
            None,
            None,
            None,
            None,
        )
    };
    assert!(c.is_null());
}

/// `time` (FMI 3.0's independent variable, after the table) and, for Model Exchange, the
/// event indicators are Float64 variables like any other: fmi3GetFloat64 of them alone is
/// allowed wherever gets are (2.3.3: fmi3Get{VariableType} in Initialization Mode).
#[test]
fn time_and_event_indicators_alone_can_be_read_wherever_gets_are_allowed() {
    let mut failures = Vec::new();
    for kind in KINDS {
        for state in states_of(kind) {
            if !allowed("fmi3GetFloat64", kind, state) {
                continue;
            }
            let mut vrs = vec![time_vr()];
            if kind.is_me() {
                vrs.push(time_vr() + 1); // the first event indicator
            }
            for r in vrs {
                let mut f = in_state(kind, state);
                f.new_messages();
                let (s, v) = f.get_f64(&[r]);
                if s != OK {
                    failures.push(format!(
                        "fmi3GetFloat64(vr = [{r}]) in {} ({kind:?}): status {s}, value {v:?}, {:?}",
                        state.name(),
                        f.new_messages().last()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The two count queries of Model Exchange answer in every state of a Model Exchange instance
/// (issue 21: the Rust fmusim asks for the number of states in Continuous-Time Mode), with the
/// same numbers everywhere, those of modelDescription.xml; a Co-Simulation instance refuses
/// them in every state, naming Model Exchange.
#[test]
fn the_count_queries_answer_in_every_state_of_model_exchange() {
    let l = lib3();
    for kind in KINDS {
        for state in states_of(kind) {
            let mut f = in_state(kind, state);
            f.new_messages();
            let (mut n_x, mut n_z) = (usize::MAX, usize::MAX);
            // SAFETY: a live instance; the outputs point to locals.
            let (sx, sz) = unsafe {
                (
                    l.fmi3GetNumberOfContinuousStates(f.c, &mut n_x),
                    l.fmi3GetNumberOfEventIndicators(f.c, &mut n_z),
                )
            };
            let context = format!("{} ({kind:?})", state.name());
            if kind.is_me() {
                assert_eq!((sx, sz), (OK, OK), "{context}: {:?}", f.new_messages());
                assert_eq!((n_x, n_z), (nx(), nz()), "{context}");
            } else {
                assert_eq!((sx, sz), (ERROR, ERROR), "{context}");
                assert_eq!((n_x, n_z), (usize::MAX, usize::MAX), "{context}: written");
                let errors = f.new_errors();
                assert_eq!(errors.len(), 2, "{context}: {errors:?}");
                assert!(
                    errors.iter().all(|m| m.contains("Model Exchange")),
                    "{context}: {errors:?}"
                );
            }
        }
    }
    // and those are the physics' numbers
    assert_eq!(
        (nx(), nz()),
        (
            tramcar_brake::physics::NS,
            tramcar_brake::physics::EVENT_INDICATORS
        )
    );
}
