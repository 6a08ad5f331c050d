//! The built cdylib driven through its C ABI (libloading): exported symbols, a full run,
//! refusals with their messages, state save/restore, serialization, threads.

mod common;

use common::*;
use std::ptr::{null, null_mut};

/// The 44 functions of FMI 2.0: the four that take no instance, then those of the common part
/// and Co-Simulation that do, then those of Model Exchange.
fn fmi2_functions() -> Vec<&'static str> {
    let without_instance = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2Instantiate",
        "fmi2FreeInstance",
    ];
    without_instance
        .into_iter()
        .chain(common::standard::CS_FUNCTIONS)
        .chain(common::standard::ME_FUNCTIONS)
        .collect()
}

/// The 75 functions of the FMI 3.0 headers (fmi3FunctionTypes.h), which the binary exports too.
fn fmi3_functions() -> Vec<&'static str> {
    include_str!("fmi3_functions.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .collect()
}

#[test]
fn exports_exactly_the_fmi2_and_the_fmi3_functions() {
    let path = library_path();
    let out = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&path)
        .output()
        .expect("run nm (binutils)");
    assert!(
        out.status.success(),
        "nm failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().last().map(str::to_string))
        .collect();
    names.sort();
    let mut expected: Vec<String> = fmi2_functions().iter().map(|s| s.to_string()).collect();
    assert_eq!(expected.len(), 44);
    let fmi3 = fmi3_functions();
    assert_eq!(fmi3.len(), 75);
    expected.extend(fmi3.iter().map(|s| s.to_string()));
    expected.sort();
    assert_eq!(names, expected, "dynamic symbols of {}", path.display());
    // and every one of them resolves in the loaded library
    let b = lib();
    assert!(b.fmi2DoStep.is_ok() && b.fmi2GetStringStatus.is_ok() && b.fmi2Instantiate.is_ok());
    assert!(b.fmi2NewDiscreteStates.is_ok() && b.fmi2GetNominalsOfContinuousStates.is_ok());
}

#[test]
fn version_and_platform() {
    // SAFETY: functions without arguments returning static strings.
    unsafe {
        let v = std::ffi::CStr::from_ptr(lib().fmi2GetVersion());
        let p = std::ffi::CStr::from_ptr(lib().fmi2GetTypesPlatform());
        assert_eq!(v.to_str().unwrap(), "2.0");
        assert_eq!(p.to_str().unwrap(), "default");
    }
}

#[test]
fn default_experiment_runs_and_arrests_the_car() {
    let mut f = Fmu::new("full-run", true);
    assert_eq!(
        f.setup(
            Some(MODEL_INFO.default_tolerance),
            0.0,
            Some(MODEL_INFO.default_stop_time)
        ),
        OK
    );
    assert_eq!(f.enter(), OK);
    // calculated parameters during initialization mode
    let preload = f.real(vr::ROPE_PRELOAD);
    let braking_force = f.real(vr::ABSORBER_BRAKING_FORCE);
    assert!(braking_force > 0.0);
    assert_eq!(f.exit(), OK);
    let t = f.run(
        0.0,
        MODEL_INFO.default_stop_time,
        MODEL_INFO.default_step_size,
    );
    assert!((t - 10.0).abs() < 1e-9);
    assert!(f.boolean(vr::ARRESTED), "the car is arrested at the end");
    assert!(f.real(vr::BRAKING_DISTANCE) > 0.0);
    assert!(f.real(vr::PEAK_ROPE_FORCE) > preload);
    assert!(f.real(vr::ARREST_TIME) > 0.0);
    assert!(f.real(vr::TRAMCAR_VELOCITY).abs() < 1e-6);
    // events were logged (loggingOn = true turns logEvents on)
    let msgs = f.new_messages();
    assert!(
        msgs.iter().any(|(_, m)| m.contains("event")),
        "no event message: {msgs:?}"
    );
    // the final time as fmi2LastSuccessfulTime
    let mut last = f64::NAN;
    // SAFETY: a live instance and a valid out pointer.
    let s = unsafe {
        lib().fmi2GetRealStatus(f.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut last)
    };
    assert_eq!(s, OK);
    assert_eq!(last, t);
    assert_eq!(f.terminate(), OK);
}

#[test]
fn wrong_guid_or_fmu_type_gives_null_with_a_message() {
    let name = unique_name("guid");
    assert!(instantiate_raw(
        &name,
        sys::fmi2Type_fmi2CoSimulation,
        "{not-the-guid}",
        false
    )
    .is_none());
    let m = messages(&name);
    let (level, text) = m.last().expect("a message was logged");
    assert_eq!(*level, log::Level::Error);
    assert!(
        text.contains("{not-the-guid}") && text.contains(GUID),
        "{text}"
    );
    // an fmuType that is neither Model Exchange (0) nor Co-Simulation (1)
    let name = unique_name("type");
    assert!(instantiate_raw(&name, 2, GUID, false).is_none());
    assert!(messages(&name).last().unwrap().1.contains(
        "fmuType = 2: TramcarBrake implements FMI 2.0 Model Exchange (fmuType = 0) and Co-Simulation (fmuType = 1)"
    ));
    // Model Exchange is an interface of this FMU (tests/c_abi_model_exchange.rs)
    let name = unique_name("me");
    assert!(instantiate_raw(&name, sys::fmi2Type_fmi2ModelExchange, GUID, false).is_some());
    // NULL GUID and NULL name
    let cb = callbacks();
    // SAFETY: valid (or NULL) C strings and callbacks.
    unsafe {
        let c = lib().fmi2Instantiate(c"nullguid".as_ptr(), 1, null(), null(), &cb, 0, 0);
        assert!(c.is_null());
        let g = std::ffi::CString::new(GUID).unwrap();
        let c = lib().fmi2Instantiate(null(), 1, g.as_ptr(), null(), &cb, 0, 0);
        assert!(c.is_null());
    }
    assert!(messages("nullguid")
        .last()
        .unwrap()
        .1
        .contains("fmuGUID is NULL"));
}

#[test]
fn bad_values_are_refused_with_a_message_and_change_nothing() {
    let mut f = Fmu::new("bad-values", false);
    let mass = vr::TRAMCAR_MASS;
    f.assert_refused(
        f.set_reals(&[mass], &[f64::NAN]),
        &[
            "fmi2SetReal",
            "tramcar.mass (vr 0)",
            "NaN",
            "not a finite number",
        ],
    );
    f.assert_refused(
        f.set_reals(&[mass], &[f64::NEG_INFINITY]),
        &["tramcar.mass", "-inf"],
    );
    f.assert_refused(
        f.set_reals(&[mass], &[0.5]),
        &[
            "tramcar.mass (vr 0) = 0.5 kg",
            "outside its range [1, 1000000] kg",
        ],
    );
    f.assert_refused(
        f.set_integers(&[vr::ABSORBER_COUNT], &[0]),
        &["absorber.count", "= 0", "[1, 100]"],
    );
    f.assert_refused(
        f.set_integers(&[vr::ABSORBER_COUNT], &[101]),
        &["absorber.count", "= 101"],
    );
    f.assert_refused(
        f.set_reals(&[9999], &[1.0]),
        &["value reference 9999 does not exist"],
    );
    f.assert_refused(
        f.set_reals(&[vr::ABSORBER_COUNT], &[2.0]),
        &["absorber.count", "Integer variable, not a Real"],
    );
    f.assert_refused(
        f.set_booleans(&[vr::ARRESTED], &[1]),
        &["arrested", "output"],
    );
    f.assert_refused(
        f.set_reals(&[vr::BRAKING_DISTANCE], &[1.0]),
        &["brakingDistance", "output"],
    );
    f.assert_refused(
        f.set_reals(&[vr::ABSORBER_BRAKING_FORCE], &[1.0]),
        &["absorber.brakingForce", "calculated parameter"],
    );
    // one bad element rejects the whole call
    f.assert_refused(
        f.set_reals(&[mass, vr::SHAFT_ANGLE], &[4000.0, 95.0]),
        &["shaft.angle", "95"],
    );
    // NULL arrays with a non-zero count
    // SAFETY: a live instance; NULL arrays are what is tested.
    unsafe {
        f.assert_refused(
            lib().fmi2SetReal(f.c, null(), 1, [1.0].as_ptr()),
            &["vr[] is NULL"],
        );
        f.assert_refused(
            lib().fmi2SetReal(f.c, [mass].as_ptr(), 1, null()),
            &["value[] is NULL"],
        );
        assert_eq!(
            lib().fmi2SetReal(f.c, null(), 0, null()),
            OK,
            "nvr = 0 with NULL arrays is fine"
        );
        // strings: none exist
        let s = [c"x".as_ptr()];
        f.assert_refused(
            lib().fmi2SetString(f.c, [mass].as_ptr(), 1, s.as_ptr()),
            &["tramcar.mass (vr 0)", "not a String"],
        );
        assert_eq!(lib().fmi2SetString(f.c, null(), 0, null()), OK);
    }
    assert_eq!(f.enter(), OK);
    // no parameter changed: all still at their start values
    for v in VARIABLES
        .iter()
        .filter(|v| v.causality == model_description::Causality::Parameter)
    {
        let value = match v.ty {
            model_description::VarType::Real => f.real(v.vr),
            model_description::VarType::Integer => f64::from(f.get_integers(&[v.vr]).1[0]),
            model_description::VarType::Boolean => f64::from(i32::from(f.boolean(v.vr))),
        };
        assert_eq!(Some(value), v.start, "{}", v.name);
    }
    // gets during initialization mode check too
    // SAFETY: a live instance; a NULL output array.
    unsafe {
        f.assert_refused(
            lib().fmi2GetReal(f.c, [mass].as_ptr(), 1, null_mut()),
            &["fmi2GetReal", "value[] is NULL"],
        );
    }
    f.assert_refused(
        f.get_reals(&[vr::ARRESTED]).0,
        &["arrested", "Boolean variable, not a Real"],
    );
    assert_eq!(f.exit(), OK);
    // after initialization: fixed parameters are frozen, inputs are checked
    f.assert_refused(
        f.set_reals(&[mass], &[4000.0]),
        &["tramcar.mass (vr 0)", "fixed parameter", "stepComplete"],
    );
    f.assert_refused(
        f.set_reals(&[vr::EXTERNAL_FORCE], &[f64::NAN]),
        &["externalForce", "NaN"],
    );
    f.assert_refused(
        f.set_reals(&[vr::EXTERNAL_FORCE], &[2.0e8]),
        &["externalForce", "[-100000000, 100000000] N"],
    );
    assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[-500.0]), OK);
    assert_eq!(f.real(vr::TRAMCAR_MASS), 3000.0);
}

#[test]
fn do_step_refusals_change_nothing() {
    let mut f = Fmu::initialized("step-refusals");
    let t = f.run(0.0, 0.5, 0.05);
    let before = f.all_bits();
    f.assert_refused(f.step(t, 0.0), &["fmi2DoStep", "communicationStepSize = 0"]);
    f.assert_refused(f.step(t, -0.01), &["communicationStepSize = -0.01"]);
    f.assert_refused(
        f.step(t - 0.05, 0.05),
        &[
            "currentCommunicationPoint = 0.45",
            "not the instance's time 0.5",
        ],
    );
    f.assert_refused(f.step(f64::NAN, 0.05), &["currentCommunicationPoint = NaN"]);
    f.assert_refused(f.step(t, 9.6), &["after stopTime = 10"]);
    assert_eq!(f.all_bits(), before);
    assert_eq!(f.step(t, 0.05), OK, "still in stepComplete");
    // wrong state
    assert_eq!(f.terminate(), OK);
    f.assert_refused(
        f.step(t + 0.05, 0.05),
        &[
            "fmi2DoStep",
            "not allowed in state terminated",
            "allowed in: stepComplete",
        ],
    );
    f.assert_refused(
        f.set_reals(&[vr::EXTERNAL_FORCE], &[1.0]),
        &["fmi2SetReal", "not allowed in state terminated"],
    );
    f.assert_refused(
        f.exit(),
        &[
            "fmi2ExitInitializationMode",
            "not allowed in state terminated",
        ],
    );
    // fmi2Reset and a second run
    assert_eq!(f.reset(), OK);
    assert_eq!(f.real_status_refused(), ERROR);
    assert_eq!(f.setup(None, 0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.step(0.0, 0.5), OK);
}

trait StatusHelpers {
    fn real_status_refused(&mut self) -> u32;
}

impl StatusHelpers for Fmu {
    /// fmi2GetRealStatus in state instantiated: not allowed.
    fn real_status_refused(&mut self) -> u32 {
        let mut t = 0.0;
        // SAFETY: a live instance, a valid out pointer.
        let s = unsafe {
            lib().fmi2GetRealStatus(self.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t)
        };
        self.assert_refused(
            s,
            &["fmi2GetRealStatus", "not allowed in state instantiated"],
        );
        s
    }
}

/// Outputs after each of `n` steps of `h`, as bits.
fn trajectory(f: &Fmu, t0: f64, n: usize, h: f64) -> Vec<Vec<u64>> {
    (0..n)
        .map(|k| {
            assert_eq!(f.step(t0 + k as f64 * h, h), OK);
            f.all_bits()
        })
        .collect()
}

#[test]
fn restored_state_continues_bit_for_bit() {
    let f = Fmu::initialized("restore");
    let t = f.run(0.0, 0.3, 0.01);
    let (s, mut state) = f.get_state();
    assert_eq!(s, OK);
    assert!(!state.is_null());
    let first = trajectory(&f, t, 150, 0.02);
    assert_eq!(f.set_state(state), OK);
    let second = trajectory(&f, t, 150, 0.02);
    assert_eq!(first, second);
    assert_eq!(f.free_state(&mut state), OK);
    assert!(state.is_null());
}

#[test]
fn serialized_state_continues_bit_for_bit_in_another_instance() {
    let a = Fmu::initialized("ser-a");
    let t = a.run(0.0, 0.3, 0.01);
    let (_, mut state) = a.get_state();
    let (s, bytes) = a.serialize(state);
    assert_eq!(s, OK);
    assert_eq!(&bytes[..8], b"FMI2RSST");
    let first = trajectory(&a, t, 100, 0.02);
    a.free_state(&mut state);

    let b = Fmu::new("ser-b", false);
    let (s, mut restored) = b.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(restored), OK);
    let second = trajectory(&b, t, 100, 0.02);
    assert_eq!(first, second);
    b.free_state(&mut restored);
}

#[test]
fn truncated_corrupted_and_foreign_buffers_are_refused() {
    let mut f = Fmu::initialized("corrupt");
    f.run(0.0, 0.2, 0.05);
    let (_, mut state) = f.get_state();
    let (_, bytes) = f.serialize(state);
    f.free_state(&mut state);
    let refused = |f: &mut Fmu, buf: &[u8], needle: &str| {
        let (s, st) = f.deserialize(buf);
        f.assert_refused(s, &["fmi2DeSerializeFMUstate", needle]);
        assert!(st.is_null());
    };
    for n in [0, 7, 27, 28, 40, bytes.len() / 2, bytes.len() - 1] {
        refused(&mut f, &bytes[..n], "refused");
    }
    let mut padded = bytes.clone();
    padded.extend_from_slice(&[0; 4]);
    refused(&mut f, &padded, "length mismatch");
    for k in (0..bytes.len()).step_by(3) {
        let mut bad = bytes.clone();
        bad[k] ^= 0x5a;
        refused(&mut f, &bad, "refused");
    }
    let mut foreign = bytes.clone();
    let g = 28 + 4 + 1;
    foreign[g] = if foreign[g] == b'0' { b'1' } else { b'0' };
    reseal(&mut foreign);
    refused(&mut f, &foreign, "belongs to another FMU");
    let mut other_version = bytes.clone();
    other_version[8] = 99;
    reseal(&mut other_version);
    refused(&mut f, &other_version, "format version 99");
    // SAFETY: a live instance; a NULL buffer with a non-zero size.
    let s = unsafe { lib().fmi2DeSerializeFMUstate(f.c, null(), 10, &mut null_mut()) };
    f.assert_refused(s, &["serializedState[] is NULL"]);
    // the instance still runs
    assert_eq!(f.step(0.2, 0.05), OK);
}

#[test]
fn foreign_state_handles_are_refused() {
    let mut a = Fmu::initialized("handles-a");
    let b = Fmu::initialized("handles-b");
    let (_, mut sb) = b.get_state();
    let (_, mut sb2) = b.get_state();
    // a has issued no state: b's handles mean nothing to it
    a.assert_refused(
        a.set_state(sb2),
        &["fmi2SetFMUstate", "not a live FMU state of this instance"],
    );
    a.assert_refused(a.set_state(null_mut()), &["FMUstate is NULL"]);
    a.assert_refused(a.set_state(dangling()), &["not a live FMU state"]);
    assert_eq!(b.free_state(&mut sb), OK);
    assert_eq!(b.free_state(&mut sb2), OK);
}

/// The final outputs of the default experiment with `mass`, as bits.
fn default_run(mass: f64, h: f64) -> Vec<u64> {
    let f = Fmu::new("thread", false);
    assert_eq!(f.set_reals(&[vr::TRAMCAR_MASS], &[mass]), OK);
    assert_eq!(
        f.setup(Some(MODEL_INFO.default_tolerance), 0.0, Some(10.0)),
        OK
    );
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    f.run(0.0, 4.0, h);
    f.all_bits()
}

#[test]
fn instances_in_threads_behave_like_sequential_runs() {
    let masses = [2000.0, 2500.0, 3000.0, 3500.0, 4000.0, 4500.0];
    let sequential: Vec<_> = masses.iter().map(|&m| default_run(m, 0.02)).collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = masses
            .iter()
            .map(|&m| s.spawn(move || default_run(m, 0.02)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
    assert_ne!(sequential[0], sequential[1], "the mass matters");
    // an instance created on one thread and used on others
    let f = Fmu::initialized("moved");
    let f = std::thread::spawn(move || {
        f.run(0.0, 2.0, 0.02);
        f
    })
    .join()
    .unwrap();
    let f = std::thread::spawn(move || {
        f.run(2.0, 4.0, 0.02);
        f
    })
    .join()
    .unwrap();
    let mut reference = Fmu::initialized("moved-ref");
    reference.run(0.0, 4.0, 0.02);
    assert_eq!(f.all_bits(), reference.all_bits());
    assert!(
        reference.new_messages().is_empty(),
        "no errors in a clean run"
    );
}

#[test]
fn debug_logging_categories_are_checked() {
    let mut f = Fmu::new("logging", false);
    assert_eq!(f.debug_logging(true, &["logEvents", "logCalls"]), OK);
    assert_eq!(f.setup(None, 0.0, None), OK);
    let (level, msg) = f.last_message();
    assert_eq!(level, log::Level::Info);
    assert!(
        msg.contains("fmi2SetupExperiment(toleranceDefined = false"),
        "{msg}"
    );
    f.assert_refused(
        f.debug_logging(true, &["logNothing"]),
        &["unknown log category \"logNothing\"", "logStatusError"],
    );
    for (category, _) in MODEL_INFO.log_categories {
        assert_eq!(f.debug_logging(false, &[category.name()]), OK, "{category}");
    }
    f.new_messages();
    // SAFETY: a live instance; a NULL list with a non-zero count.
    let s = unsafe { lib().fmi2SetDebugLogging(f.c, 1, 2, null()) };
    assert_eq!(
        s, ERROR,
        "refused (silently: logStatusError was switched off above)"
    );
    assert!(f.new_messages().is_empty());
}

#[test]
fn unsupported_functions_say_why() {
    let mut f = Fmu::initialized("unsupported");
    let caps = MODEL_INFO.capabilities;
    // SAFETY: a live instance; the arrays are never read.
    unsafe {
        let s = lib().fmi2GetDirectionalDerivative(f.c, null(), 0, null(), 0, null(), null_mut());
        assert_eq!(s, ERROR);
        let msg = f.last_message().1;
        if !caps.provides_directional_derivative {
            assert!(
                msg.contains("capability providesDirectionalDerivative is false"),
                "{msg}"
            );
        }
        // (nvr = 0: nothing to do where the capability is declared; see c_abi_derivatives.rs)
        let s = lib().fmi2SetRealInputDerivatives(f.c, null(), 0, null(), null());
        if !caps.can_interpolate_inputs {
            f.assert_refused(s, &["capability canInterpolateInputs is false"]);
        } else {
            assert_eq!(s, OK);
        }
        let s = lib().fmi2GetRealOutputDerivatives(f.c, null(), 0, null(), null_mut());
        if caps.max_output_derivative_order == 0 {
            f.assert_refused(s, &["maxOutputDerivativeOrder is 0"]);
        } else {
            assert_eq!(s, OK);
        }
        f.assert_refused(
            lib().fmi2CancelStep(f.c),
            &["fmi2CancelStep", "not allowed in state stepComplete"],
        );
        let mut st = 0u32;
        assert_eq!(
            lib().fmi2GetStatus(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st),
            DISCARD
        );
        let mut b = 7;
        assert_eq!(
            lib().fmi2GetBooleanStatus(f.c, sys::fmi2StatusKind_fmi2Terminated, &mut b),
            OK
        );
        assert_eq!(b, 0);
        f.assert_refused(
            lib().fmi2GetBooleanStatus(f.c, 42, &mut b),
            &["unknown fmi2StatusKind 42"],
        );
    }
}

#[test]
fn null_component_is_an_error_not_a_crash() {
    // SAFETY: NULL components are refused before anything is dereferenced.
    unsafe {
        assert_eq!(lib().fmi2DoStep(null_mut(), 0.0, 1.0, 0), ERROR);
        assert_eq!(lib().fmi2Reset(null_mut()), ERROR);
        lib().fmi2FreeInstance(null_mut());
    }
}
