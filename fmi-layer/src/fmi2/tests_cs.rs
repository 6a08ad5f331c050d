//! Unit tests of the generic layer against the falling-mass test model.

use super::test_model::*;
use super::*;
use crate::LogCategory;
use std::sync::{Arc, Mutex};

const LOG_STATUS_ERROR: &str = LogCategory::StatusError.name();
const LOG_STATUS_WARNING: &str = LogCategory::StatusWarning.name();
const LOG_EVENTS: &str = LogCategory::Events.name();
const LOG_CALLS: &str = LogCategory::Calls.name();

type Log = Arc<Mutex<Vec<(Status, String, String)>>>;
type Inst = Instance<FallingMass>;

/// An instance of `M` for `interface` (None: the model refuses it), logging into `Log`.
fn instance_of<M: Model>(interface: Interface, logging_on: bool) -> Option<(Instance<M>, Log)> {
    let log: Log = Arc::default();
    let l = log.clone();
    let sink = move |s: Status, cat: &str, msg: &str| {
        l.lock()
            .unwrap()
            .push((s, cat.to_string(), msg.to_string()));
    };
    let inst = Instance::<M>::instantiate(
        Some("ball1"),
        interface.fmu_type(),
        Some(M::GUID),
        Some(Box::new(sink)),
        logging_on,
    )?;
    Some((inst, log))
}

fn instance(logging_on: bool) -> (Inst, Log) {
    instance_of::<FallingMass>(Interface::CoSimulation, logging_on).expect("instantiate")
}

/// The last message logged (panics if there is none).
fn last(log: &Log) -> (Status, String, String) {
    log.lock()
        .unwrap()
        .last()
        .cloned()
        .expect("a message was logged")
}

fn count(log: &Log) -> usize {
    log.lock().unwrap().len()
}

/// Assert that the last call returned fmi2Error and logged an error containing every needle.
fn assert_refused(status: Status, log: &Log, needles: &[&str]) {
    assert_eq!(status, Status::Error);
    let (s, cat, msg) = last(log);
    assert_eq!(s, Status::Error, "{msg}");
    assert_eq!(cat, LOG_STATUS_ERROR, "{msg}");
    assert!(msg.starts_with("ball1: "), "instance name missing: {msg}");
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
}

fn stepping() -> (Inst, Log) {
    let (mut i, log) = instance(false);
    assert_eq!(i.setup_experiment(true, 1e-6, 0.0, true, 2.0), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, log)
}

fn real(i: &mut Inst, vr: u32) -> f64 {
    let mut x = [f64::NAN];
    assert_eq!(i.get_real(Some(&[vr]), Some(&mut x)), Status::Ok);
    x[0]
}

fn boolean(i: &mut Inst, vr: u32) -> i32 {
    let mut x = [-7];
    assert_eq!(i.get_boolean(Some(&[vr]), Some(&mut x)), Status::Ok);
    x[0]
}

#[test]
fn full_run_matches_the_closed_form_and_logs_the_event() {
    let (mut i, log) = instance(true);
    assert_eq!(i.setup_experiment(false, 0.0, 0.0, false, 0.0), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(Some(&[MASS]), Some(&[4.0])), Status::Ok);
    // calculated parameter in initialization mode, from a trial initialization
    assert_eq!(real(&mut i, WEIGHT), 4.0 * 9.81);
    assert_eq!(i.set_real(Some(&[MASS]), Some(&[5.0])), Status::Ok);
    assert_eq!(
        real(&mut i, WEIGHT),
        5.0 * 9.81,
        "the trial values must follow new parameters"
    );
    assert_eq!(real(&mut i, HEIGHT), 10.0);
    assert!(
        i.model().is_none(),
        "initialization mode builds no model for real"
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::StepComplete);
    let mut t = 0.0;
    for _ in 0..100 {
        assert_eq!(i.do_step(t, 0.01, true), Status::Ok);
        t += 0.01;
    }
    let expected = 10.0 - 0.5 * 9.81 * 1.0;
    assert!((real(&mut i, HEIGHT) - expected).abs() < 1e-9);
    assert!((real(&mut i, VELOCITY) + 9.81).abs() < 1e-9);
    assert_eq!(boolean(&mut i, LANDED), 0);
    for _ in 0..100 {
        assert_eq!(i.do_step(t, 0.01, true), Status::Ok);
        t += 0.01;
    }
    assert_eq!(boolean(&mut i, LANDED), 1);
    assert_eq!(real(&mut i, HEIGHT), 0.0);
    let logged = log.lock().unwrap().clone();
    let events: Vec<_> = logged.iter().filter(|(_, c, _)| c == LOG_EVENTS).collect();
    assert_eq!(events.len(), 1, "{events:?}");
    // touch-down at sqrt(2 h / g)
    let t_hit = (2.0 * 10.0 / 9.81f64).sqrt();
    assert!(
        events[0]
            .2
            .contains(&format!("touch-down at t = {}", t_hit)[..24]),
        "{:?}",
        events[0]
    );
    assert!(logged
        .iter()
        .any(|(_, c, m)| c == LOG_CALLS && m.contains("fmi2DoStep(currentCommunicationPoint = 0")));
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.state(), State::Terminated);
    assert_eq!(
        real(&mut i, HEIGHT),
        0.0,
        "values stay readable after terminate"
    );
}

#[test]
fn tolerance_from_setup_experiment_reaches_the_model() {
    let (i, _) = stepping();
    assert_eq!(i.model().unwrap().tolerance, Some(1e-6));
    let (mut i, _) = instance(false);
    i.setup_experiment(false, 1e-3, 0.0, false, 0.0);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    assert_eq!(
        i.model().unwrap().tolerance,
        None,
        "toleranceDefined = false"
    );
}

#[test]
fn instantiate_refuses_wrong_guid_type_and_name() {
    let log: Log = Arc::default();
    let sink = |log: &Log| {
        let l = log.clone();
        Some(Box::new(move |s: Status, c: &str, m: &str| {
            l.lock().unwrap().push((s, c.into(), m.into()))
        }) as Box<dyn LogSink>)
    };
    let none = Inst::instantiate(Some("x"), 1, Some("{other}"), sink(&log), false);
    assert!(none.is_none());
    let (_, _, msg) = last(&log);
    assert!(
        msg.contains("{other}") && msg.contains(FallingMass::GUID),
        "{msg}"
    );
    assert!(Inst::instantiate(Some("x"), 0, Some(FallingMass::GUID), sink(&log), false).is_none());
    assert!(last(&log).2.contains("Co-Simulation"), "{:?}", last(&log));
    assert!(Inst::instantiate(Some("x"), 7, Some(FallingMass::GUID), sink(&log), false).is_none());
    assert!(Inst::instantiate(Some("x"), 1, None, sink(&log), false).is_none());
    assert!(last(&log).2.contains("fmuGUID is NULL"));
    assert!(Inst::instantiate(None, 1, Some(FallingMass::GUID), sink(&log), false).is_none());
    assert!(last(&log).2.contains("instanceName is NULL"));
    assert_eq!(count(&log), 5);
}

/// Put a fresh instance of `M` for `interface` into `state` (None: the instance or the state
/// cannot be reached).
fn in_state<M: Model>(interface: Interface, state: State) -> Option<(Instance<M>, Log)> {
    let (mut i, log) = instance_of::<M>(interface, false)?;
    if !interface.states().contains(state) {
        return None;
    }
    let me = interface == Interface::ModelExchange;
    let running = |i: &mut Instance<M>| {
        assert_eq!(i.setup_experiment(true, 1e-6, 0.0, true, 2.0), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
    };
    match state {
        State::Instantiated => {}
        State::InitializationMode => {
            i.enter_initialization_mode();
        }
        State::StepComplete | State::EventMode => running(&mut i),
        State::ContinuousTimeMode => {
            running(&mut i);
            assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
        }
        State::Terminated => {
            running(&mut i);
            assert_eq!(i.terminate(), Status::Ok);
        }
        State::Error => {
            running(&mut i);
            // a force beyond forceLimit makes the model fail
            assert_eq!(i.set_real(Some(&[FORCE]), Some(&[5000.0])), Status::Ok);
            let status = if me {
                i.new_discrete_states(Some(&mut EventInfo::default()))
            } else {
                i.do_step(0.0, 0.1, false)
            };
            assert_eq!(status, Status::Error);
        }
        State::Fatal => {
            i.fatal("test", "simulated panic");
        }
        State::StepFailed | State::StepInProgress | State::StepCanceled => return None,
    }
    assert_eq!(i.state(), state);
    Some((i, log))
}

/// Call `call` with arguments that are fine in some state (of a model with the variables of
/// the test models).
fn invoke<M: Model>(i: &mut Instance<M>, call: Call) -> Status {
    let mut h: FmuStateHandle = 0;
    match call {
        Call::SetDebugLogging => i.set_debug_logging(true, Some(&[Some(LOG_EVENTS)])),
        Call::FreeInstance => i.free_instance(),
        Call::SetupExperiment => i.setup_experiment(false, 0.0, 0.0, false, 0.0),
        Call::EnterInitializationMode => i.enter_initialization_mode(),
        Call::ExitInitializationMode => i.exit_initialization_mode(),
        Call::Terminate => i.terminate(),
        Call::Reset => i.reset(),
        Call::GetReal => i.get_real(Some(&[HEIGHT0, HEIGHT]), Some(&mut [0.0; 2])),
        Call::GetInteger => i.get_integer(Some(&[FORCE_LIMIT]), Some(&mut [0])),
        Call::GetBoolean => i.get_boolean(Some(&[STICKY, LANDED]), Some(&mut [0; 2])),
        Call::GetString => i.get_string(Some(&[]), true),
        Call::SetReal => i.set_real(Some(&[FORCE]), Some(&[1.0])),
        Call::SetInteger => i.set_integer(Some(&[FORCE_LIMIT]), Some(&[900])),
        Call::SetBoolean => i.set_boolean(Some(&[STICKY]), Some(&[1])),
        Call::SetString => i.set_string(Some(&[]), true),
        Call::GetFmuState => i.get_fmu_state(Some(&mut h)),
        Call::SetFmuState => {
            // a handle from the same state (GetFMUstate is allowed wherever SetFMUstate is)
            i.get_fmu_state(Some(&mut h));
            i.set_fmu_state(h)
        }
        Call::FreeFmuState => {
            i.get_fmu_state(Some(&mut h));
            i.free_fmu_state(Some(&mut h))
        }
        Call::SerializedFmuStateSize => {
            i.get_fmu_state(Some(&mut h));
            i.serialized_fmu_state_size(h, Some(&mut 0))
        }
        Call::SerializeFmuState => {
            i.get_fmu_state(Some(&mut h));
            let mut n = 0;
            i.serialized_fmu_state_size(h, Some(&mut n));
            i.serialize_fmu_state(h, Some(&mut vec![0; n]))
        }
        Call::DeSerializeFmuState => {
            i.get_fmu_state(Some(&mut h));
            let mut n = 0;
            i.serialized_fmu_state_size(h, Some(&mut n));
            let mut buf = vec![0; n];
            i.serialize_fmu_state(h, Some(&mut buf));
            let mut h2 = 0;
            i.deserialize_fmu_state(Some(&buf), Some(&mut h2))
        }
        Call::GetDirectionalDerivative => i.get_directional_derivative(),
        Call::SetRealInputDerivatives => {
            i.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[2.0]))
        }
        Call::GetRealOutputDerivatives => i.get_real_output_derivatives(
            Some(&[HEIGHT, VELOCITY]),
            Some(&[2, 1]),
            Some(&mut [0.0; 2]),
        ),
        Call::DoStep => {
            let t = i.time();
            i.do_step(t, 0.01, false)
        }
        Call::CancelStep => i.cancel_step(),
        Call::GetStatus => i.get_status(0, true),
        Call::GetRealStatus => i.get_real_status(2, Some(&mut 0.0)),
        Call::GetIntegerStatus => i.get_integer_status(0, Some(&mut 0)),
        Call::GetBooleanStatus => i.get_boolean_status(3, Some(&mut 1)),
        Call::GetStringStatus => i.get_string_status(1, true),
        Call::EnterEventMode => i.enter_event_mode(),
        Call::NewDiscreteStates => i.new_discrete_states(Some(&mut EventInfo::default())),
        Call::EnterContinuousTimeMode => i.enter_continuous_time_mode(),
        Call::CompletedIntegratorStep => {
            i.completed_integrator_step(true, Some(&mut true), Some(&mut true))
        }
        Call::SetTime => {
            let t = i.time();
            i.set_time(t + 0.01)
        }
        Call::SetContinuousStates => i.set_continuous_states(Some(&[5.0, -1.0])),
        Call::GetEventIndicators => i.get_event_indicators(Some(&mut [0.0])),
        Call::GetContinuousStates => i.get_continuous_states(Some(&mut [0.0; 2])),
        Call::GetDerivatives => i.get_derivatives(Some(&mut [0.0; 2])),
        Call::GetNominalsOfContinuousStates => {
            i.get_nominals_of_continuous_states(Some(&mut [0.0; 2]))
        }
    }
}

/// What `invoke` returns where the call is allowed.
fn expected_when_allowed(call: Call, state: State) -> Status {
    match call {
        Call::GetDirectionalDerivative | Call::CancelStep => Status::Error,
        Call::GetStatus | Call::GetIntegerStatus | Call::GetStringStatus => Status::Discard,
        // fixed parameters after initialization
        Call::SetInteger | Call::SetBoolean
            if matches!(state, State::StepComplete | State::EventMode) =>
        {
            Status::Error
        }
        _ => Status::Ok,
    }
}

/// Every call in every state of `M` used through `interface`, against the table.
fn check_table<M: Model>(interface: Interface) -> usize {
    let mut checked = 0;
    for state in State::ALL {
        for &(call, name, _, _) in state::TABLE {
            let Some((mut i, log)) = in_state::<M>(interface, state) else {
                continue;
            };
            let allowed = call.allowed(interface);
            let before = i.values().clone();
            let status = invoke(&mut i, call);
            let context = format!("{name} in {state} ({interface}, {})", M::INFO.model_name);
            if allowed.contains(state) {
                assert_eq!(
                    status,
                    expected_when_allowed(call, state),
                    "{context}: {:?}",
                    log.lock().unwrap().last()
                );
                if status == Status::Error {
                    assert!(!last(&log).2.contains("not allowed in state"), "{context}");
                }
            } else {
                let mut needles = vec![name.to_string(), format!("not allowed in state {state}")];
                needles.push(if allowed.is_empty() {
                    format!("this instance was created for {interface}")
                } else {
                    format!("of a {interface} instance (allowed in: {allowed})")
                });
                let needles: Vec<&str> = needles.iter().map(|n| n.as_str()).collect();
                assert_refused(status, &log, &needles);
                assert_eq!(i.state(), state, "{context} changed the state");
                assert_eq!(i.values(), &before, "{context} changed values");
            }
            checked += 1;
        }
    }
    checked
}

#[test]
fn every_call_in_every_state_follows_the_table() {
    let calls = state::TABLE.len();
    // Co-Simulation: instantiated, initializationMode, stepComplete, terminated, error, fatal
    assert_eq!(
        check_table::<FallingMass>(Interface::CoSimulation),
        6 * calls
    );
    // a model with Model Exchange, used through Co-Simulation, behaves the same
    assert_eq!(check_table::<MeBall>(Interface::CoSimulation), 6 * calls);
    // Model Exchange: and eventMode, continuousTimeMode instead of stepComplete
    assert_eq!(check_table::<MeBall>(Interface::ModelExchange), 7 * calls);
    // a model without Model Exchange cannot be instantiated for it
    assert!(instance_of::<FallingMass>(Interface::ModelExchange, false).is_none());
}

#[test]
fn unknown_and_mistyped_value_references_are_refused() {
    let (mut i, log) = stepping();
    assert_refused(
        i.get_real(Some(&[99]), Some(&mut [0.0])),
        &log,
        &[
            "fmi2GetReal",
            "value reference 99 does not exist",
            "0 to 10",
        ],
    );
    assert_refused(
        i.get_real(Some(&[LANDED]), Some(&mut [0.0])),
        &log,
        &["landed (vr 8)", "Boolean", "not a Real"],
    );
    assert_refused(
        i.get_integer(Some(&[MASS]), Some(&mut [0])),
        &log,
        &["ball.mass (vr 0)", "not a Integer"],
    );
    assert_refused(
        i.set_boolean(Some(&[FORCE]), Some(&[1])),
        &log,
        &["force (vr 5)", "not a Boolean"],
    );
    assert_refused(i.get_real(None, Some(&mut [0.0])), &log, &["vr[] is NULL"]);
    assert_refused(i.get_real(Some(&[0]), None), &log, &["value[] is NULL"]);
    assert_refused(
        i.set_real(Some(&[FORCE]), None),
        &log,
        &["fmi2SetReal", "value[] is NULL"],
    );
    assert_eq!(
        i.get_real(Some(&[]), Some(&mut [])),
        Status::Ok,
        "nvr = 0 is fine"
    );
}

#[test]
fn bad_values_are_refused_with_name_value_and_range_and_change_nothing() {
    let (mut i, log) = instance(false);
    let before = i.values().clone();
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[f64::NAN])),
        &log,
        &[
            "ball.mass (vr 0)",
            "NaN",
            "not a finite number",
            "[0.1, 100] kg",
        ],
    );
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[f64::INFINITY])),
        &log,
        &["inf"],
    );
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[0.05])),
        &log,
        &[
            "ball.mass (vr 0) = 0.05 kg",
            "outside its range [0.1, 100] kg",
        ],
    );
    assert_refused(
        i.set_integer(Some(&[FORCE_LIMIT]), Some(&[0])),
        &log,
        &["forceLimit (vr 3) = 0", "[1, 100000]"],
    );
    // all elements are checked before any is applied
    assert_refused(
        i.set_real(Some(&[MASS, HEIGHT0]), Some(&[3.0, f64::NAN])),
        &log,
        &["ball.height0 (vr 1)"],
    );
    assert_eq!(i.values(), &before);
    assert_refused(
        i.set_real(Some(&[HEIGHT]), Some(&[1.0])),
        &log,
        &["cannot set ball.height (vr 6)", "output"],
    );
    assert_refused(
        i.set_real(Some(&[WEIGHT]), Some(&[1.0])),
        &log,
        &["ball.weight (vr 4)", "calculated parameter"],
    );
    assert_refused(
        i.set_boolean(Some(&[LANDED]), Some(&[1])),
        &log,
        &["landed (vr 8)", "output"],
    );
    assert_eq!(i.values(), &before);
    // boundaries are allowed; any non-zero Boolean is true
    assert_eq!(
        i.set_real(Some(&[MASS, HEIGHT0]), Some(&[0.1, 1000.0])),
        Status::Ok
    );
    assert_eq!(i.set_boolean(Some(&[STICKY]), Some(&[0])), Status::Ok);
    assert!(!i.values().boolean(STICKY));
    assert_eq!(i.set_boolean(Some(&[STICKY]), Some(&[-5])), Status::Ok);
    assert!(
        i.values().boolean(STICKY),
        "any non-zero fmi2Boolean is true"
    );
}

#[test]
fn what_may_be_set_in_which_state() {
    let (mut i, log) = stepping();
    // fixed parameter after initialization
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[3.0])),
        &log,
        &[
            "ball.mass (vr 0)",
            "fixed parameter",
            "before fmi2ExitInitializationMode",
            "stepComplete",
        ],
    );
    assert_refused(
        i.set_integer(Some(&[FORCE_LIMIT]), Some(&[5])),
        &log,
        &["forceLimit", "fixed parameter"],
    );
    // tunable parameter and input during stepping
    assert_eq!(
        i.set_real(Some(&[GRAVITY, FORCE]), Some(&[1.0, 0.5])),
        Status::Ok
    );
    assert_eq!(i.do_step(0.0, 1.0, false), Status::Ok);
    // a = -g + F/m = -1 + 0.25
    assert!((real(&mut i, VELOCITY) + 0.75).abs() < 1e-12);
    // inputs are checked during stepping too
    assert_refused(
        i.set_real(Some(&[FORCE]), Some(&[f64::NAN])),
        &log,
        &["force (vr 5)", "NaN"],
    );
    assert_refused(
        i.set_real(Some(&[FORCE]), Some(&[2.0e4])),
        &log,
        &["force (vr 5) = 20000 N", "[-10000, 10000] N"],
    );
    assert_eq!(i.values().real(FORCE), 0.5);
}

#[test]
fn initialization_errors_are_reported_and_can_be_corrected() {
    let (mut i, log) = instance(false);
    i.enter_initialization_mode();
    assert_eq!(
        i.set_real(Some(&[HEIGHT0]), Some(&[-1.0])),
        Status::Ok,
        "within the declared range"
    );
    // a parameter read back is the set value, a calculated one needs the model
    assert_eq!(real(&mut i, HEIGHT0), -1.0);
    assert_refused(
        i.get_real(Some(&[WEIGHT]), Some(&mut [0.0])),
        &log,
        &["fmi2GetReal", "ball.height0 = -1 m is below the ground"],
    );
    assert_refused(
        i.exit_initialization_mode(),
        &log,
        &["fmi2ExitInitializationMode", "below the ground"],
    );
    assert_eq!(i.state(), State::InitializationMode);
    assert_eq!(i.set_real(Some(&[HEIGHT0]), Some(&[1.0])), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(real(&mut i, HEIGHT), 1.0);
}

#[test]
fn do_step_checks_its_arguments_and_changes_nothing_when_refused() {
    let (mut i, log) = stepping();
    assert_eq!(i.do_step(0.0, 0.5, false), Status::Ok);
    let before = i.values().clone();
    assert_refused(
        i.do_step(0.5, 0.0, false),
        &log,
        &["communicationStepSize = 0", "> 0"],
    );
    assert_refused(
        i.do_step(0.5, -0.1, false),
        &log,
        &["communicationStepSize = -0.1"],
    );
    assert_refused(i.do_step(0.5, f64::NAN, false), &log, &["NaN"]);
    assert_refused(
        i.do_step(f64::INFINITY, 0.1, false),
        &log,
        &["currentCommunicationPoint = inf"],
    );
    assert_refused(
        i.do_step(0.4, 0.1, false),
        &log,
        &["currentCommunicationPoint = 0.4 is not the instance's time 0.5"],
    );
    assert_refused(
        i.do_step(0.5 + 1e-9, 0.1, false),
        &log,
        &["not the instance's time"],
    );
    assert_refused(
        i.do_step(0.5, 1.6, false),
        &log,
        &["would end at 2.1", "stopTime = 2"],
    );
    assert_eq!(i.values(), &before);
    assert_eq!(i.time(), 0.5);
    assert_eq!(i.state(), State::StepComplete);
    // round-off of a summing master is accepted
    assert_eq!(i.do_step(0.5 + 1e-14, 0.25, false), Status::Ok);
    // up to the stop time exactly, and a round-off beyond it
    assert_eq!(i.do_step(i.time(), 1.25 + 1e-13, false), Status::Ok);
}

#[test]
fn a_model_failure_keeps_values_and_time_and_enters_error() {
    let (mut i, log) = stepping();
    assert_eq!(i.do_step(0.0, 0.5, false), Status::Ok);
    let mut saved = 0;
    assert_eq!(i.get_fmu_state(Some(&mut saved)), Status::Ok);
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[5000.0])), Status::Ok);
    let before = i.values().clone();
    assert_refused(
        i.do_step(0.5, 0.5, false),
        &log,
        &[
            "the model failed",
            "t = 0.5 to 1",
            "exceeds forceLimit = 1000 N",
            "state error",
        ],
    );
    assert_eq!(i.state(), State::Error);
    assert_eq!(i.values(), &before);
    assert_eq!(i.time(), 0.5);
    assert_eq!(
        real(&mut i, HEIGHT),
        before.real(HEIGHT),
        "values stay readable in state error"
    );
    assert_refused(
        i.do_step(0.5, 0.5, false),
        &log,
        &["not allowed in state error"],
    );
    // roll back
    assert_eq!(i.set_fmu_state(saved), Status::Ok);
    assert_eq!(i.state(), State::StepComplete);
    assert_eq!(i.do_step(0.5, 0.5, false), Status::Ok);
}

#[test]
fn reset_returns_to_the_start_values() {
    let (mut i, _) = stepping();
    let start = Values::from_table(VARIABLES);
    i.set_real(Some(&[FORCE]), Some(&[3.0]));
    i.do_step(0.0, 0.5, false);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), State::Instantiated);
    assert_eq!(i.values(), &start);
    assert!(i.model().is_none());
    // and a second run works, with a new experiment
    assert_eq!(i.setup_experiment(false, 0.0, 5.0, false, 0.0), Status::Ok);
    i.enter_initialization_mode();
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.time(), 5.0);
    assert_eq!(i.do_step(5.0, 0.5, false), Status::Ok);
}

#[test]
fn setup_experiment_checks_its_arguments() {
    let (mut i, log) = instance(false);
    assert_refused(
        i.setup_experiment(true, 0.0, 0.0, false, 0.0),
        &log,
        &["tolerance = 0"],
    );
    assert_refused(
        i.setup_experiment(true, f64::NAN, 0.0, false, 0.0),
        &log,
        &["tolerance = NaN"],
    );
    assert_refused(
        i.setup_experiment(false, 0.0, f64::NAN, false, 0.0),
        &log,
        &["startTime = NaN"],
    );
    assert_refused(
        i.setup_experiment(false, 0.0, 1.0, true, 0.5),
        &log,
        &["stopTime = 0.5", "startTime = 1"],
    );
    // undefined tolerance and stop time are not looked at
    assert_eq!(
        i.setup_experiment(false, f64::NAN, 0.0, false, f64::NAN),
        Status::Ok
    );
}

/// Run `n` steps of `h` from the current time and return every value after each step.
fn run(i: &mut Inst, n: usize, h: f64) -> Vec<Values> {
    (0..n)
        .map(|_| {
            let t = i.time();
            assert_eq!(i.do_step(t, h, false), Status::Ok);
            i.values().clone()
        })
        .collect()
}

fn bits(v: &[Values]) -> Vec<Vec<u64>> {
    v.iter()
        .map(|vals| {
            vals.0
                .iter()
                .map(|x| match *x {
                    Value::Real(r) => r.to_bits(),
                    Value::Integer(k) => k as u64,
                    Value::Boolean(b) => b as u64,
                })
                .collect()
        })
        .collect()
}

#[test]
fn restored_state_continues_bit_for_bit() {
    let (mut i, _) = stepping();
    i.set_real(Some(&[FORCE]), Some(&[3.0]));
    run(&mut i, 37, 0.013);
    let mut h = 0;
    assert_eq!(i.get_fmu_state(Some(&mut h)), Status::Ok);
    assert_ne!(h, 0);
    let first = run(&mut i, 100, 0.011);
    assert_eq!(i.set_fmu_state(h), Status::Ok);
    let second = run(&mut i, 100, 0.011);
    assert_eq!(bits(&first), bits(&second));
    // the state can be overwritten in place, then freed; a freed handle is refused
    let h_before = h;
    assert_eq!(i.get_fmu_state(Some(&mut h)), Status::Ok);
    assert_eq!(h, h_before, "an existing FMUstate is reused");
    assert_eq!(i.free_fmu_state(Some(&mut h)), Status::Ok);
    assert_eq!(h, 0);
    assert_eq!(
        i.free_fmu_state(Some(&mut h)),
        Status::Ok,
        "freeing NULL is ignored"
    );
}

#[test]
fn stale_and_foreign_state_handles_are_refused() {
    let (mut a, log) = stepping();
    let (mut b, _) = stepping();
    let mut h = 0;
    a.get_fmu_state(Some(&mut h));
    let mut hb = 0;
    b.get_fmu_state(Some(&mut hb));
    b.get_fmu_state(Some(&mut 0));
    let mut other = 0;
    b.get_fmu_state(Some(&mut other)); // a handle a has never issued
    assert_refused(
        a.set_fmu_state(other),
        &log,
        &["fmi2SetFMUstate", "not a live FMU state of this instance"],
    );
    let mut stale = h;
    a.free_fmu_state(Some(&mut stale));
    assert_refused(a.set_fmu_state(h), &log, &["not a live FMU state"]);
    assert_refused(
        a.free_fmu_state(Some(&mut h.clone())),
        &log,
        &["fmi2FreeFMUstate"],
    );
    assert_refused(a.set_fmu_state(0), &log, &["FMUstate is NULL"]);
    assert_refused(a.get_fmu_state(None), &log, &["FMUstate is NULL"]);
    let mut bogus = 0xdead_beef;
    assert_refused(a.get_fmu_state(Some(&mut bogus)), &log, &["0xdeadbeef"]);
}

fn serialized(i: &mut Inst) -> Vec<u8> {
    let mut h = 0;
    assert_eq!(i.get_fmu_state(Some(&mut h)), Status::Ok);
    let mut n = 0;
    assert_eq!(i.serialized_fmu_state_size(h, Some(&mut n)), Status::Ok);
    let mut buf = vec![0u8; n];
    assert_eq!(i.serialize_fmu_state(h, Some(&mut buf)), Status::Ok);
    assert_eq!(i.free_fmu_state(Some(&mut h)), Status::Ok);
    buf
}

#[test]
fn serialization_round_trip_into_another_instance_continues_bit_for_bit() {
    let (mut a, _) = stepping();
    a.set_real(Some(&[FORCE, GRAVITY]), Some(&[2.0, 3.0]));
    run(&mut a, 20, 0.02);
    let buf = serialized(&mut a);
    let t_saved = a.time();
    assert_eq!(&buf[..8], b"FMI2RSST");
    let first = run(&mut a, 100, 0.015);

    let (mut b, _) = instance(false); // a fresh instance, never initialized
    let mut h = 0;
    assert_eq!(
        b.deserialize_fmu_state(Some(&buf), Some(&mut h)),
        Status::Ok
    );
    assert_eq!(b.set_fmu_state(h), Status::Ok);
    assert_eq!(b.state(), State::StepComplete);
    assert_eq!(b.time(), t_saved);
    let second = run(&mut b, 100, 0.015);
    assert_eq!(bits(&first), bits(&second));
    // deserializing into an existing handle overwrites it
    let h_before = h;
    assert_eq!(
        b.deserialize_fmu_state(Some(&buf), Some(&mut h)),
        Status::Ok
    );
    assert_eq!(h, h_before);
    // and a state taken in instantiated round-trips too
    let (mut c, _) = instance(false);
    c.set_real(Some(&[MASS]), Some(&[7.0]));
    let buf = serialized(&mut c);
    let (mut d, _) = stepping();
    let mut h = 0;
    assert_eq!(
        d.deserialize_fmu_state(Some(&buf), Some(&mut h)),
        Status::Ok
    );
    assert_eq!(d.set_fmu_state(h), Status::Ok);
    assert_eq!(d.state(), State::Instantiated);
    assert_eq!(d.values().real(MASS), 7.0);
}

#[test]
fn truncated_corrupted_and_foreign_buffers_are_refused() {
    let (mut a, log) = stepping();
    run(&mut a, 3, 0.1);
    let buf = serialized(&mut a);
    let mut h = 0;
    // every truncation
    for n in 0..buf.len() {
        assert_refused(
            a.deserialize_fmu_state(Some(&buf[..n]), Some(&mut h)),
            &log,
            &["fmi2DeSerializeFMUstate", "refused"],
        );
    }
    assert!(last(&log).2.contains("length mismatch"), "{:?}", last(&log));
    assert_refused(
        a.deserialize_fmu_state(Some(&buf[..10]), Some(&mut h)),
        &log,
        &["truncated"],
    );
    // padding
    let mut long = buf.clone();
    long.push(0);
    assert_refused(
        a.deserialize_fmu_state(Some(&long), Some(&mut h)),
        &log,
        &["length mismatch"],
    );
    // every single-bit flip of every byte
    for k in 0..buf.len() {
        for bit in 0..8 {
            let mut bad = buf.clone();
            bad[k] ^= 1 << bit;
            assert_refused(
                a.deserialize_fmu_state(Some(&bad), Some(&mut h)),
                &log,
                &["refused"],
            );
        }
    }
    assert_eq!(h, 0, "no handle was issued");
    // a foreign GUID with a valid checksum
    let guid_at = serialize::HEADER_LEN + 4;
    let mut foreign = buf.clone();
    foreign[guid_at + 1] = b'1';
    let sum = serialize::checksum(&foreign);
    foreign[20..28].copy_from_slice(&sum.to_le_bytes());
    assert_refused(
        a.deserialize_fmu_state(Some(&foreign), Some(&mut h)),
        &log,
        &["belongs to another FMU", FallingMass::GUID],
    );
    // another format version (1: before input derivatives were part of the state, 2: before
    // Model Exchange, 3: before the DOP853 integrator state, 5: a later one)
    for version in [1u8, 2, 3, 5] {
        let mut other = buf.clone();
        other[8] = version;
        let sum = serialize::checksum(&other);
        other[20..28].copy_from_slice(&sum.to_le_bytes());
        assert_refused(
            a.deserialize_fmu_state(Some(&other), Some(&mut h)),
            &log,
            &[&format!(
                "format version {version}, this FMU reads version {}",
                serialize::FORMAT_VERSION
            )],
        );
    }
    assert_refused(
        a.deserialize_fmu_state(None, Some(&mut h)),
        &log,
        &["serializedState[] is NULL"],
    );
    // the instance itself is untouched by all this
    assert_eq!(a.state(), State::StepComplete);
    assert!((a.time() - 0.3).abs() < 1e-15);
}

/// Offset of the input-derivative count in a serialized state of the test model.
fn input_derivatives_at() -> usize {
    // GUID, state, interface, 3 times, tolerance and stop time, stale flag, the values
    serialize::HEADER_LEN + 4 + FallingMass::GUID.len() + 2 + 24 + 18 + 1 + 4 + 9 * VARIABLES.len()
}

fn reseal(buf: &mut [u8]) {
    let len = buf.len() as u64;
    buf[12..20].copy_from_slice(&len.to_le_bytes());
    let sum = serialize::checksum(buf);
    buf[20..28].copy_from_slice(&sum.to_le_bytes());
}

#[test]
fn malformed_input_derivatives_in_a_sealed_buffer_are_refused() {
    let (mut a, log) = instance(false);
    assert_eq!(
        a.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[40.0])),
        Status::Ok
    );
    let buf = serialized(&mut a);
    let at = input_derivatives_at();
    assert_eq!(&buf[at..at + 4], &1u32.to_le_bytes(), "one derivative kept");
    assert_eq!(&buf[at + 4..at + 8], &FORCE.to_le_bytes());
    let mut h = 0;
    let refused = |edit: &dyn Fn(&mut Vec<u8>), needle: &str, a: &mut Inst, h: &mut usize| {
        let mut bad = buf.clone();
        edit(&mut bad);
        reseal(&mut bad);
        assert_refused(
            a.deserialize_fmu_state(Some(&bad), Some(h)),
            &log,
            &[needle],
        );
    };
    // of a variable that is no continuous input, order 0, not finite
    refused(
        &|b| b[at + 4..at + 8].copy_from_slice(&MASS.to_le_bytes()),
        "malformed: input derivative of order 1 of vr 0",
        &mut a,
        &mut h,
    );
    refused(
        &|b| b[at + 4..at + 8].copy_from_slice(&THROTTLE.to_le_bytes()),
        "vr 10",
        &mut a,
        &mut h,
    );
    refused(
        &|b| b[at + 4..at + 8].copy_from_slice(&999u32.to_le_bytes()),
        "vr 999",
        &mut a,
        &mut h,
    );
    refused(
        &|b| b[at + 8..at + 12].copy_from_slice(&0i32.to_le_bytes()),
        "order 0",
        &mut a,
        &mut h,
    );
    refused(
        &|b| b[at + 12..at + 20].copy_from_slice(&f64::NAN.to_bits().to_le_bytes()),
        "= NaN",
        &mut a,
        &mut h,
    );
    // a count beyond the buffer, or one entry short
    refused(
        &|b| b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes()),
        "do not fit",
        &mut a,
        &mut h,
    );
    refused(
        &|b| b[at..at + 4].copy_from_slice(&2u32.to_le_bytes()),
        "malformed",
        &mut a,
        &mut h,
    );
    // the same pair twice (the instance keeps one per pair, sorted)
    refused(
        &|b| {
            let entry = b[at + 4..at + 20].to_vec();
            b[at..at + 4].copy_from_slice(&2u32.to_le_bytes());
            b.splice(at + 20..at + 20, entry);
        },
        "malformed: input derivative",
        &mut a,
        &mut h,
    );
    // next to model data (derivatives are kept only until the model exists)
    let (mut b, _) = stepping();
    let stepping_buf = serialized(&mut b);
    let mut bad = stepping_buf.clone();
    bad[at..at + 4].copy_from_slice(&1u32.to_le_bytes());
    let entry = buf[at + 4..at + 20].to_vec();
    bad.splice(at + 4..at + 4, entry);
    reseal(&mut bad);
    assert_refused(
        a.deserialize_fmu_state(Some(&bad), Some(&mut h)),
        &log,
        &["input derivatives kept for initialization next to model data"],
    );
    assert_eq!(h, 0, "no handle was issued");
    // the untouched buffer is fine
    assert_eq!(
        a.deserialize_fmu_state(Some(&buf), Some(&mut h)),
        Status::Ok
    );
}

#[test]
fn serialize_needs_the_exact_size() {
    let (mut a, log) = stepping();
    let mut h = 0;
    a.get_fmu_state(Some(&mut h));
    let mut n = 0;
    a.serialized_fmu_state_size(h, Some(&mut n));
    assert_refused(
        a.serialize_fmu_state(h, Some(&mut vec![0; n - 1])),
        &log,
        &[&format!("size = {}", n - 1), &format!("{n} bytes")],
    );
    assert_refused(
        a.serialize_fmu_state(h, None),
        &log,
        &["serializedState[] is NULL"],
    );
    assert_refused(
        a.serialized_fmu_state_size(h, None),
        &log,
        &["size is NULL"],
    );
    assert_refused(
        a.serialized_fmu_state_size(h + 1, Some(&mut n)),
        &log,
        &["not a live FMU state"],
    );
}

#[test]
fn status_inquiries() {
    let (mut i, log) = stepping();
    assert_eq!(
        i.set_debug_logging(true, Some(&[Some(LOG_STATUS_WARNING)])),
        Status::Ok
    );
    i.do_step(0.0, 0.25, false);
    let mut t = 0.0;
    assert_eq!(i.get_real_status(2, Some(&mut t)), Status::Ok);
    assert_eq!(t, 0.25);
    let mut b = 1;
    assert_eq!(i.get_boolean_status(3, Some(&mut b)), Status::Ok);
    assert_eq!(b, 0);
    assert_eq!(i.get_status(0, true), Status::Discard);
    let (s, cat, msg) = last(&log);
    assert_eq!((s, cat.as_str()), (Status::Discard, LOG_STATUS_WARNING));
    assert!(
        msg.contains("fmi2DoStepStatus") && msg.contains("fmi2Pending"),
        "{msg}"
    );
    assert_eq!(i.get_real_status(0, Some(&mut t)), Status::Discard);
    assert_eq!(i.get_string_status(1, true), Status::Discard);
    assert_refused(
        i.get_real_status(9, Some(&mut t)),
        &log,
        &["unknown fmi2StatusKind 9"],
    );
    assert_refused(i.get_real_status(2, None), &log, &["value is NULL"]);
    assert_refused(
        i.cancel_step(),
        &log,
        &[
            "fmi2CancelStep",
            "not allowed in state stepComplete",
            "stepInProgress",
        ],
    );
}

#[test]
fn unsupported_capabilities_say_so() {
    let (mut i, log) = stepping();
    assert_refused(
        i.get_directional_derivative(),
        &log,
        &[
            "fmi2GetDirectionalDerivative",
            "not supported (capability providesDirectionalDerivative is false)",
        ],
    );
    // a model without canInterpolateInputs and output derivatives
    let log: Log = Arc::default();
    let l = log.clone();
    let sink = move |s: Status, cat: &str, msg: &str| {
        l.lock()
            .unwrap()
            .push((s, cat.to_string(), msg.to_string()));
    };
    let mut r = Instance::<Rigid>::instantiate(
        Some("ball1"),
        FMI2_CO_SIMULATION,
        Some(Rigid::GUID),
        Some(Box::new(sink)),
        false,
    )
    .unwrap();
    assert_refused(
        r.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[1.0])),
        &log,
        &[
            "fmi2SetRealInputDerivatives",
            "canInterpolateInputs is false",
        ],
    );
    assert_eq!(r.enter_initialization_mode(), Status::Ok);
    assert_eq!(r.exit_initialization_mode(), Status::Ok);
    assert_refused(
        r.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[1.0])),
        &log,
        &["canInterpolateInputs is false"],
    );
    assert_refused(
        r.get_real_output_derivatives(Some(&[HEIGHT]), Some(&[1]), Some(&mut [0.0])),
        &log,
        &[
            "fmi2GetRealOutputDerivatives",
            "maxOutputDerivativeOrder is 0",
        ],
    );
}

/// Height, velocity and acceleration of the falling mass from rest at `h0` under gravity `g`,
/// mass `m` and a force `f0 + slope * t` (closed form, before touch-down).
fn ramp_closed_form(h0: f64, g: f64, m: f64, f0: f64, slope: f64, t: f64) -> [f64; 3] {
    let a0 = -g + f0 / m;
    let j = slope / m;
    [
        h0 + 0.5 * a0 * t * t + j * t * t * t / 6.0,
        a0 * t + 0.5 * j * t * t,
        a0 + j * t,
    ]
}

#[test]
fn input_derivatives_ramp_the_force_within_each_step() {
    // the master sets value and slope of the ramp f(t) = 3 + 40 t at every communication point
    let (mut i, _) = stepping();
    let (f0, slope, h) = (3.0, 40.0, 0.05);
    let mut t = 0.0;
    for k in 0..10 {
        let f = f0 + slope * t;
        assert_eq!(i.set_real(Some(&[FORCE]), Some(&[f])), Status::Ok);
        assert_eq!(
            i.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[slope])),
            Status::Ok
        );
        assert_eq!(i.do_step(t, h, false), Status::Ok);
        t = (k + 1) as f64 * h;
        let [y, v, a] = ramp_closed_form(10.0, 9.81, 2.0, f0, slope, t);
        assert!((real(&mut i, HEIGHT) - y).abs() < 1e-12, "t = {t}");
        assert!((real(&mut i, VELOCITY) - v).abs() < 1e-12, "t = {t}");
        let mut d = [f64::NAN; 3];
        assert_eq!(
            i.get_real_output_derivatives(
                Some(&[HEIGHT, HEIGHT, VELOCITY]),
                Some(&[1, 2, 1]),
                Some(&mut d)
            ),
            Status::Ok
        );
        assert!((d[0] - v).abs() < 1e-12 && d[0] == real(&mut i, VELOCITY));
        assert!((d[1] - a).abs() < 1e-12, "t = {t}: {} vs {a}", d[1]);
        assert_eq!(d[2], d[1]);
    }
    // the derivative holds for one step: without a new one the force is constant again
    let (mut a, _) = stepping();
    let (mut b, _) = stepping();
    for inst in [&mut a, &mut b] {
        inst.set_real(Some(&[FORCE]), Some(&[3.0]));
    }
    a.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[40.0]));
    assert_eq!(a.do_step(0.0, 0.1, false), Status::Ok);
    assert_eq!(b.do_step(0.0, 0.1, false), Status::Ok);
    assert_ne!(real(&mut a, HEIGHT), real(&mut b, HEIGHT));
    let (ha, hb) = (real(&mut a, HEIGHT), real(&mut b, HEIGHT));
    let (va, vb) = (real(&mut a, VELOCITY), real(&mut b, VELOCITY));
    assert_eq!(a.do_step(0.1, 0.1, false), Status::Ok);
    assert_eq!(b.do_step(0.1, 0.1, false), Status::Ok);
    // the same constant acceleration in the second step for both
    let da = real(&mut a, HEIGHT) - ha - va * 0.1;
    let db = real(&mut b, HEIGHT) - hb - vb * 0.1;
    assert!((da - db).abs() < 1e-15, "{da} vs {db}");
}

#[test]
fn input_derivatives_set_before_initialization_reach_the_first_step() {
    for state in [State::Instantiated, State::InitializationMode] {
        let (mut i, _) = instance(false);
        if state == State::InitializationMode {
            i.enter_initialization_mode();
        }
        assert_eq!(i.set_real(Some(&[FORCE]), Some(&[3.0])), Status::Ok);
        // set twice: the later value counts
        for slope in [7.0, 40.0] {
            assert_eq!(
                i.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[slope])),
                Status::Ok
            );
        }
        assert_eq!(i.values().real(FORCE), 3.0);
        if state == State::Instantiated {
            i.enter_initialization_mode();
        }
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
        assert_eq!(i.do_step(0.0, 0.2, false), Status::Ok);
        let [y, ..] = ramp_closed_form(10.0, 9.81, 2.0, 3.0, 40.0, 0.2);
        assert!((real(&mut i, HEIGHT) - y).abs() < 1e-12, "{state}");
    }
    // fmi2Reset forgets them
    let (mut i, _) = instance(false);
    i.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[40.0]));
    assert_eq!(i.reset(), Status::Ok);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    i.do_step(0.0, 0.2, false);
    let [y, ..] = ramp_closed_form(10.0, 9.81, 2.0, 0.0, 0.0, 0.2);
    assert!((real(&mut i, HEIGHT) - y).abs() < 1e-12);
}

#[test]
fn input_derivatives_survive_a_state_round_trip() {
    // kept for initialization (in the snapshot) and held by the model (in its state)
    for initialized in [false, true] {
        let (mut a, _) = if initialized {
            stepping()
        } else {
            instance(false)
        };
        a.set_real(Some(&[FORCE]), Some(&[3.0]));
        assert_eq!(
            a.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[40.0])),
            Status::Ok
        );
        let buf = serialized(&mut a);
        let (mut b, _) = instance(false);
        let mut h = 0;
        assert_eq!(
            b.deserialize_fmu_state(Some(&buf), Some(&mut h)),
            Status::Ok
        );
        assert_eq!(b.set_fmu_state(h), Status::Ok);
        for inst in [&mut a, &mut b] {
            if !initialized {
                inst.enter_initialization_mode();
                assert_eq!(inst.exit_initialization_mode(), Status::Ok);
            }
            assert_eq!(inst.do_step(0.0, 0.2, false), Status::Ok);
        }
        let [y, ..] = ramp_closed_form(10.0, 9.81, 2.0, 3.0, 40.0, 0.2);
        assert!((real(&mut a, HEIGHT) - y).abs() < 1e-12);
        assert_eq!(
            real(&mut a, HEIGHT).to_bits(),
            real(&mut b, HEIGHT).to_bits()
        );
        // fmi2GetFMUstate / fmi2SetFMUstate alike
        let (mut c, _) = instance(false);
        c.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[40.0]));
        let mut saved = 0;
        c.get_fmu_state(Some(&mut saved));
        c.reset();
        assert_eq!(c.set_fmu_state(saved), Status::Ok);
        c.enter_initialization_mode();
        c.exit_initialization_mode();
        c.do_step(0.0, 0.2, false);
        let [y0, ..] = ramp_closed_form(10.0, 9.81, 2.0, 0.0, 40.0, 0.2);
        assert!((real(&mut c, HEIGHT) - y0).abs() < 1e-12);
    }
}

#[test]
fn input_derivative_refusals_name_variable_order_and_value_and_change_nothing() {
    for initialized in [false, true] {
        let (mut i, log) = if initialized {
            stepping()
        } else {
            instance(false)
        };
        let before = serialized(&mut i);
        let mut refused =
            |vr: Option<&[u32]>, order: Option<&[i32]>, value: Option<&[f64]>, needles: &[&str]| {
                let status = i.set_real_input_derivatives(vr, order, value);
                assert_refused(
                    status,
                    &log,
                    &[&["fmi2SetRealInputDerivatives: "], needles].concat(),
                );
            };
        refused(
            None,
            Some(&[1]),
            Some(&[1.0]),
            &["vr[] is NULL with nvr > 0"],
        );
        refused(
            Some(&[FORCE]),
            None,
            Some(&[1.0]),
            &["order[] is NULL with nvr > 0"],
        );
        refused(
            Some(&[FORCE]),
            Some(&[1]),
            None,
            &["value[] is NULL with nvr > 0"],
        );
        refused(
            Some(&[99]),
            Some(&[1]),
            Some(&[1.0]),
            &["value reference 99 does not exist"],
        );
        refused(
            Some(&[FORCE_LIMIT]),
            Some(&[1]),
            Some(&[1.0]),
            &["forceLimit (vr 3) is a Integer variable, not a Real"],
        );
        refused(
            Some(&[MASS]),
            Some(&[1]),
            Some(&[1.0]),
            &[
                "ball.mass (vr 0)",
                "order 1",
                "= 1",
                "causality Parameter",
                "only derivatives of inputs",
            ],
        );
        refused(
            Some(&[HEIGHT]),
            Some(&[1]),
            Some(&[1.0]),
            &["ball.height (vr 6)", "causality Output"],
        );
        refused(
            Some(&[THROTTLE]),
            Some(&[1]),
            Some(&[0.5]),
            &[
                "throttle (vr 10)",
                "= 0.5",
                "variability Discrete",
                "only continuous inputs",
            ],
        );
        refused(
            Some(&[FORCE]),
            Some(&[0]),
            Some(&[1.0]),
            &["force (vr 5)", "order 0", "must be >= 1"],
        );
        refused(
            Some(&[FORCE]),
            Some(&[-3]),
            Some(&[1.0]),
            &["order -3", "must be >= 1"],
        );
        refused(
            Some(&[FORCE]),
            Some(&[1]),
            Some(&[f64::NAN]),
            &["force (vr 5) = NaN", "not a finite number"],
        );
        refused(
            Some(&[FORCE]),
            Some(&[1]),
            Some(&[f64::NEG_INFINITY]),
            &["= -inf", "not a finite number"],
        );
        // the model's refusal: only the first derivative
        refused(
            Some(&[FORCE]),
            Some(&[2]),
            Some(&[1.0]),
            &[
                "derivative of order 2 of force (vr 5) = 1",
                "refused by the model",
                "only the first derivative",
            ],
        );
        // all or nothing: a good element next to a bad one is not applied either
        refused(
            Some(&[FORCE, FORCE]),
            Some(&[1, 2]),
            Some(&[40.0, 1.0]),
            &["order 2"],
        );
        refused(
            Some(&[FORCE, THROTTLE]),
            Some(&[1, 1]),
            Some(&[40.0, 1.0]),
            &["throttle"],
        );
        assert_eq!(
            serialized(&mut i),
            before,
            "a refused call changed the instance"
        );
        // and the instance goes on as if nothing had happened
        if !initialized {
            i.enter_initialization_mode();
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
        }
        assert_eq!(i.do_step(0.0, 0.2, false), Status::Ok);
        let [y, ..] = ramp_closed_form(10.0, 9.81, 2.0, 0.0, 0.0, 0.2);
        assert!((real(&mut i, HEIGHT) - y).abs() < 1e-12);
        // nvr = 0 with NULL arrays is fine
        assert_eq!(
            i.set_real_input_derivatives(Some(&[]), Some(&[]), Some(&[])),
            Status::Ok
        );
    }
    // before initialization the derivative is checked against a model built from the current
    // parameters; with invalid ones it cannot be
    let (mut i, log) = instance(false);
    assert_eq!(i.set_real(Some(&[HEIGHT0]), Some(&[-5.0])), Status::Ok);
    assert_refused(
        i.set_real_input_derivatives(Some(&[FORCE]), Some(&[1]), Some(&[1.0])),
        &log,
        &[
            "cannot be checked against the model",
            "ball.height0 = -5 m is below the ground",
        ],
    );
}

#[test]
fn output_derivatives_and_their_refusals() {
    let (mut i, log) = stepping();
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[4.0])), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5, false), Status::Ok);
    let mut d = [f64::NAN; 3];
    assert_eq!(
        i.get_real_output_derivatives(
            Some(&[HEIGHT, HEIGHT, VELOCITY]),
            Some(&[1, 2, 1]),
            Some(&mut d)
        ),
        Status::Ok
    );
    let a = -9.81 + 4.0 / 2.0;
    assert_eq!(d, [a * 0.5, a, a]);
    let mut out = [7.0, 7.0];
    let mut refused =
        |vr: Option<&[u32]>, order: Option<&[i32]>, value: Option<&mut [f64]>, needles: &[&str]| {
            let status = i.get_real_output_derivatives(vr, order, value);
            assert_refused(
                status,
                &log,
                &[&["fmi2GetRealOutputDerivatives: "], needles].concat(),
            );
        };
    refused(None, Some(&[1]), Some(&mut out[..1]), &["vr[] is NULL"]);
    refused(
        Some(&[HEIGHT]),
        None,
        Some(&mut out[..1]),
        &["order[] is NULL"],
    );
    refused(Some(&[HEIGHT]), Some(&[1]), None, &["value[] is NULL"]);
    refused(
        Some(&[1234]),
        Some(&[1]),
        Some(&mut out[..1]),
        &["value reference 1234 does not exist"],
    );
    refused(
        Some(&[LANDED]),
        Some(&[1]),
        Some(&mut out[..1]),
        &["landed (vr 8) is a Boolean variable, not a Real"],
    );
    refused(
        Some(&[FORCE]),
        Some(&[1]),
        Some(&mut out[..1]),
        &["force (vr 5)", "causality Input", "outputs only"],
    );
    refused(
        Some(&[WEIGHT]),
        Some(&[1]),
        Some(&mut out[..1]),
        &["ball.weight (vr 4)", "causality CalculatedParameter"],
    );
    refused(
        Some(&[HEIGHT]),
        Some(&[0]),
        Some(&mut out[..1]),
        &[
            "order 0 for ball.height (vr 6)",
            "between 1 and maxOutputDerivativeOrder = 2",
        ],
    );
    refused(
        Some(&[HEIGHT]),
        Some(&[3]),
        Some(&mut out[..1]),
        &["order 3", "maxOutputDerivativeOrder = 2"],
    );
    refused(
        Some(&[HEIGHT]),
        Some(&[i32::MIN]),
        Some(&mut out[..1]),
        &["order -2147483648"],
    );
    // known to the layer's limits, not to the model: nothing is written
    refused(
        Some(&[HEIGHT, VELOCITY]),
        Some(&[1, 2]),
        Some(&mut out),
        &[
            "derivative of order 2 of ball.velocity (vr 7) is not available",
            "FallingMass: no derivative",
        ],
    );
    assert_eq!(out, [7.0, 7.0], "a refused call wrote values");
}

#[test]
fn strings() {
    let (mut i, log) = stepping();
    assert_eq!(i.get_string(Some(&[]), false), Status::Ok);
    assert_eq!(i.set_string(Some(&[]), false), Status::Ok);
    assert_refused(
        i.get_string(Some(&[MASS]), true),
        &log,
        &[
            "ball.mass (vr 0) is a Real variable, not a String",
            "no String variables",
        ],
    );
    assert_refused(
        i.set_string(Some(&[77]), true),
        &log,
        &["value reference 77 does not exist"],
    );
    assert_refused(i.set_string(Some(&[0]), false), &log, &["value[] is NULL"]);
}

#[test]
fn debug_logging_categories() {
    let (mut i, log) = instance(false);
    let n = count(&log);
    i.setup_experiment(false, 0.0, 0.0, false, 0.0);
    assert_eq!(count(&log), n, "logCalls is off by default");
    assert_eq!(
        i.set_debug_logging(true, Some(&[Some(LOG_CALLS)])),
        Status::Ok
    );
    i.enter_initialization_mode();
    assert!(last(&log).2.contains("fmi2EnterInitializationMode()"));
    assert_refused(
        i.set_debug_logging(true, Some(&[Some("logWhatever")])),
        &log,
        &[
            "unknown log category \"logWhatever\"",
            "logStatusError, logStatusWarning, logEvents, logCalls",
        ],
    );
    assert_refused(
        i.set_debug_logging(true, None),
        &log,
        &["categories[] is NULL"],
    );
    // all off (errors included)
    assert_eq!(i.set_debug_logging(false, Some(&[])), Status::Ok);
    let n = count(&log);
    assert_eq!(i.do_step(0.0, 1.0, false), Status::Error);
    assert_eq!(count(&log), n);
}

#[test]
fn after_fatal_only_free_instance() {
    let (mut i, log) = stepping();
    assert_eq!(i.fatal("fmi2DoStep", "panic: boom"), Status::Fatal);
    let (s, _, msg) = last(&log);
    assert_eq!(s, Status::Fatal);
    assert!(
        msg.contains("fmi2DoStep: internal error: panic: boom"),
        "{msg}"
    );
    assert_refused(
        i.reset(),
        &log,
        &["not allowed in state fatal", "only fmi2FreeInstance"],
    );
    assert_refused(
        i.get_real(Some(&[0]), Some(&mut [0.0])),
        &log,
        &["state fatal"],
    );
    assert_eq!(i.free_instance(), Status::Ok);
}
