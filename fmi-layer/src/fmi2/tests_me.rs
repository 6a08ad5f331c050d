//! Unit tests of the layer's Model Exchange interface against the falling-ball test model
//! [`MeBall`] (states height and velocity, one event indicator: the height).

use super::test_model::*;
use super::*;
use crate::LogCategory;
use std::sync::{Arc, Mutex};

const LOG_STATUS_ERROR: &str = LogCategory::StatusError.name();
const LOG_STATUS_WARNING: &str = LogCategory::StatusWarning.name();
const LOG_EVENTS: &str = LogCategory::Events.name();

type Log = Arc<Mutex<Vec<(Status, String, String)>>>;
type Me = Instance<MeBall>;

fn me_instance(logging_on: bool) -> (Me, Log) {
    let log: Log = Arc::default();
    let l = log.clone();
    let sink = move |s: Status, cat: &str, msg: &str| {
        l.lock()
            .unwrap()
            .push((s, cat.to_string(), msg.to_string()));
    };
    let inst = Me::instantiate(
        Some("me1"),
        FMI2_MODEL_EXCHANGE,
        Some(MeBall::GUID),
        Some(Box::new(sink)),
        logging_on,
    )
    .expect("instantiate Model Exchange");
    (inst, log)
}

fn last(log: &Log) -> (Status, String, String) {
    log.lock()
        .unwrap()
        .last()
        .cloned()
        .expect("a message was logged")
}

fn assert_refused(status: Status, log: &Log, needles: &[&str]) {
    assert_eq!(status, Status::Error);
    let (s, cat, msg) = last(log);
    assert_eq!(s, Status::Error, "{msg}");
    assert_eq!(cat, LOG_STATUS_ERROR, "{msg}");
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
}

/// Instantiated, initialized, event iteration done: in continuousTimeMode at t = 0.
fn continuous() -> (Me, Log) {
    continuous_logging(false)
}

fn continuous_logging(logging_on: bool) -> (Me, Log) {
    let (mut i, log) = me_instance(logging_on);
    assert_eq!(i.setup_experiment(true, 1e-6, 0.0, true, 2.0), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::EventMode);
    let mut info = EventInfo {
        new_discrete_states_needed: true,
        ..EventInfo::default()
    };
    assert_eq!(i.new_discrete_states(Some(&mut info)), Status::Ok);
    assert_eq!(info, EventInfo::default(), "nothing happens at t = 0");
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    (i, log)
}

fn states(i: &mut Me) -> [f64; 2] {
    let mut x = [f64::NAN; 2];
    assert_eq!(i.get_continuous_states(Some(&mut x)), Status::Ok);
    x
}

fn derivatives(i: &mut Me) -> [f64; 2] {
    let mut dx = [f64::NAN; 2];
    assert_eq!(i.get_derivatives(Some(&mut dx)), Status::Ok);
    dx
}

fn indicator(i: &mut Me) -> f64 {
    let mut z = [f64::NAN];
    assert_eq!(i.get_event_indicators(Some(&mut z)), Status::Ok);
    z[0]
}

fn real(i: &mut Me, vr: u32) -> f64 {
    let mut x = [f64::NAN];
    assert_eq!(i.get_real(Some(&[vr]), Some(&mut x)), Status::Ok);
    x[0]
}

/// One explicit Euler step of length `h` the way a master does it.
fn euler_step(i: &mut Me, h: f64) -> bool {
    let x = states(i);
    let dx = derivatives(i);
    let t = i.time() + h;
    assert_eq!(i.set_time(t), Status::Ok);
    assert_eq!(
        i.set_continuous_states(Some(&[x[0] + h * dx[0], x[1] + h * dx[1]])),
        Status::Ok
    );
    let (mut enter, mut terminate) = (true, true);
    assert_eq!(
        i.completed_integrator_step(true, Some(&mut enter), Some(&mut terminate)),
        Status::Ok
    );
    assert!(!enter && !terminate);
    indicator(i) <= 0.0
}

#[test]
fn a_model_exchange_run_lands_the_ball_with_one_event() {
    let (mut i, log) = me_instance(true);
    assert_eq!(i.interface(), Interface::ModelExchange);
    assert_eq!(i.setup_experiment(false, 0.0, 0.0, false, 0.0), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    // the states, derivatives and indicator of initialization mode come from a trial model
    assert_eq!(states(&mut i), [10.0, 0.0]);
    assert_eq!(derivatives(&mut i), [0.0, -9.81]);
    assert_eq!(indicator(&mut i), 10.0);
    assert!(i.model().is_none());
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::EventMode);
    let mut info = EventInfo::default();
    assert_eq!(i.new_discrete_states(Some(&mut info)), Status::Ok);
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(i.state(), State::ContinuousTimeMode);
    // exact solution of the Euler recursion: h_n = 10 - g h^2 n (n - 1) / 2
    let (h, g) = (1e-3, 9.81);
    let mut n = 0u32;
    while !euler_step(&mut i, h) {
        n += 1;
        let nf = f64::from(n);
        let expected = 10.0 - g * h * h * nf * (nf - 1.0) / 2.0;
        assert!((states(&mut i)[0] - expected).abs() < 1e-9, "step {n}");
        assert!(n < 10_000, "no touch-down");
    }
    n += 1;
    // touch-down after about sqrt(2 * 10 / g) = 1.428 s
    let t = i.time();
    assert!((t - (2.0 * 10.0 / g).sqrt()).abs() < 2e-3, "t = {t}");
    assert_eq!(i.model().unwrap().completed_steps, n);
    // the event
    assert_eq!(i.enter_event_mode(), Status::Ok);
    let mut info = EventInfo::default();
    assert_eq!(i.new_discrete_states(Some(&mut info)), Status::Ok);
    assert!(info.values_of_continuous_states_changed);
    assert!(!info.new_discrete_states_needed && !info.terminate_simulation);
    assert!(!info.nominals_of_continuous_states_changed && !info.next_event_time_defined);
    let events: Vec<_> = log
        .lock()
        .unwrap()
        .iter()
        .filter(|(_, c, _)| c == LOG_EVENTS)
        .cloned()
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    assert!(
        events[0]
            .2
            .contains(&format!("fmi2NewDiscreteStates: event at t = {t}"))
            && events[0].2.contains("touch-down"),
        "{events:?}"
    );
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_eq!(states(&mut i), [0.0, 0.0]);
    assert_eq!(derivatives(&mut i), [0.0, 0.0]);
    assert_eq!(indicator(&mut i), 1.0);
    let mut b = [0];
    assert_eq!(i.get_boolean(Some(&[LANDED]), Some(&mut b)), Status::Ok);
    assert_eq!(b, [1]);
    // a second event iteration changes nothing
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.new_discrete_states(Some(&mut info)), Status::Ok);
    assert!(!info.values_of_continuous_states_changed);
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.state(), State::Terminated);
    assert_eq!(states(&mut i), [0.0, 0.0]);
    assert_eq!(real(&mut i, HEIGHT), 0.0);
}

#[test]
fn outputs_follow_time_states_and_inputs_at_once() {
    let (mut i, _) = continuous();
    assert_eq!(i.set_continuous_states(Some(&[4.0, -2.0])), Status::Ok);
    // outputs and the state derivatives as locals, without any other call
    assert_eq!(real(&mut i, HEIGHT), 4.0);
    assert_eq!(real(&mut i, VELOCITY), -2.0);
    assert_eq!(real(&mut i, HEIGHT_RATE), -2.0);
    assert_eq!(real(&mut i, ACCELERATION), -9.81);
    // an input in continuous-time mode takes effect at once (mass 2 kg)
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[9.81 * 2.0])), Status::Ok);
    assert_eq!(derivatives(&mut i), [-2.0, 0.0]);
    assert_eq!(real(&mut i, ACCELERATION), 0.0);
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[0.0])), Status::Ok);
    assert_eq!(real(&mut i, ACCELERATION), -9.81);
    assert_eq!(derivatives(&mut i)[1], -9.81);
    // a tunable parameter in event mode
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.set_real(Some(&[GRAVITY]), Some(&[1.62])), Status::Ok);
    assert_eq!(derivatives(&mut i), [-2.0, -1.62]);
    assert_eq!(i.set_time(0.25), Status::Ok);
    assert_eq!(i.time(), 0.25);
    assert_eq!(real(&mut i, HEIGHT), 4.0, "time alone moves no state");
    // the nominals
    let mut n = [0.0; 2];
    assert_eq!(
        i.get_nominals_of_continuous_states(Some(&mut n)),
        Status::Ok
    );
    assert_eq!(n, [10.0, 1.0]);
}

#[test]
fn nominals_before_initialization_come_from_the_start_values() {
    let (mut i, log) = me_instance(false);
    let mut n = [0.0; 2];
    assert_eq!(
        i.get_nominals_of_continuous_states(Some(&mut n)),
        Status::Ok
    );
    assert_eq!(n, [10.0, 1.0]);
    // parameters the model refuses: said so, nothing written
    assert_eq!(i.set_real(Some(&[HEIGHT0]), Some(&[-1.0])), Status::Ok);
    let mut n = [7.0; 2];
    assert_refused(
        i.get_nominals_of_continuous_states(Some(&mut n)),
        &log,
        &["ball.height0 = -1 m is below the ground"],
    );
    assert_eq!(n, [7.0; 2]);
}

#[test]
fn which_variable_may_be_set_in_event_and_continuous_time_mode() {
    let (mut i, log) = continuous();
    // continuousTimeMode: continuous inputs only
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[1.0])), Status::Ok);
    assert_refused(
        i.set_real(Some(&[THROTTLE]), Some(&[0.5])),
        &log,
        &[
            "throttle (vr 10)",
            "discrete input",
            "only continuous inputs",
        ],
    );
    assert_refused(
        i.set_real(Some(&[GRAVITY]), Some(&[3.0])),
        &log,
        &["gravity (vr 2)", "tunable parameters in eventMode"],
    );
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[3.0])),
        &log,
        &["fixed parameter", "continuousTimeMode"],
    );
    assert_refused(
        i.set_integer(Some(&[FORCE_LIMIT]), Some(&[10])),
        &log,
        &[
            "fmi2SetInteger: not allowed in state continuousTimeMode",
            "allowed in: instantiated, initializationMode, eventMode",
        ],
    );
    // eventMode: inputs of any variability and tunable parameters
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.set_real(Some(&[THROTTLE]), Some(&[0.5])), Status::Ok);
    assert_eq!(i.set_real(Some(&[GRAVITY]), Some(&[3.0])), Status::Ok);
    assert_refused(
        i.set_real(Some(&[MASS]), Some(&[3.0])),
        &log,
        &["fixed parameter", "eventMode"],
    );
    assert_refused(
        i.set_boolean(Some(&[STICKY]), Some(&[0])),
        &log,
        &["sticky (vr 9)", "fixed parameter"],
    );
    assert_refused(
        i.set_real(Some(&[HEIGHT_RATE]), Some(&[1.0])),
        &log,
        &["ball.heightRate (vr 11)"],
    );
}

#[test]
fn bad_arrays_times_and_states_are_refused_and_change_nothing() {
    let (mut i, log) = continuous();
    assert_eq!(i.set_time(0.5), Status::Ok);
    assert_eq!(i.set_continuous_states(Some(&[3.0, -1.0])), Status::Ok);
    let model = i.model().unwrap().clone();
    let values = i.values().clone();
    let check_unchanged = |i: &Me| {
        assert_eq!(i.model().unwrap(), &model);
        assert_eq!(i.time(), 0.5);
        assert_eq!(i.state(), State::ContinuousTimeMode);
    };
    // array sizes
    assert_refused(
        i.set_continuous_states(Some(&[1.0, 2.0, 3.0])),
        &log,
        &[
            "fmi2SetContinuousStates",
            "nx = 3, but this FMU has 2 continuous states",
        ],
    );
    assert_refused(
        i.set_continuous_states(Some(&[])),
        &log,
        &["nx = 0, but this FMU has 2 continuous states"],
    );
    let mut one = [9.0];
    assert_refused(
        i.get_derivatives(Some(&mut one)),
        &log,
        &["fmi2GetDerivatives", "nx = 1"],
    );
    assert_eq!(one, [9.0], "nothing written");
    let mut three = [9.0; 3];
    assert_refused(
        i.get_continuous_states(Some(&mut three)),
        &log,
        &["fmi2GetContinuousStates", "nx = 3"],
    );
    assert_refused(
        i.get_nominals_of_continuous_states(Some(&mut three)),
        &log,
        &["fmi2GetNominalsOfContinuousStates", "nx = 3"],
    );
    let mut two = [9.0; 2];
    assert_refused(
        i.get_event_indicators(Some(&mut two)),
        &log,
        &[
            "fmi2GetEventIndicators",
            "ni = 2, but this FMU has 1 event indicators",
        ],
    );
    assert_eq!(two, [9.0; 2]);
    // NULL arrays
    assert_refused(
        i.set_continuous_states(None),
        &log,
        &["x[] is NULL with nx > 0"],
    );
    assert_refused(i.get_derivatives(None), &log, &["derivatives[] is NULL"]);
    assert_refused(
        i.get_event_indicators(None),
        &log,
        &["eventIndicators[] is NULL"],
    );
    assert_refused(i.get_continuous_states(None), &log, &["x[] is NULL"]);
    assert_refused(
        i.get_nominals_of_continuous_states(None),
        &log,
        &["x_nominal[] is NULL"],
    );
    assert_refused(
        i.completed_integrator_step(true, None, Some(&mut false)),
        &log,
        &["enterEventMode is NULL"],
    );
    assert_refused(
        i.completed_integrator_step(true, Some(&mut false), None),
        &log,
        &["terminateSimulation is NULL"],
    );
    assert_eq!(i.model().unwrap().completed_steps, 0, "no step was counted");
    // non-finite states and times
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_refused(
            i.set_continuous_states(Some(&[1.0, bad])),
            &log,
            &[&format!(
                "x[1] = {bad} (ball.velocity) is not a finite number"
            )],
        );
        assert_refused(
            i.set_time(bad),
            &log,
            &[&format!("time = {bad} is not a finite number")],
        );
    }
    check_unchanged(&i);
    assert_eq!(i.values(), &values);
    // NULL eventInfo in event mode
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_refused(
        i.new_discrete_states(None),
        &log,
        &["fmi2NewDiscreteStates", "fmi2eventInfo is NULL"],
    );
    assert_eq!(i.state(), State::EventMode);
    assert_eq!(i.model().unwrap(), &model);
}

#[test]
fn time_cannot_go_back_over_an_event() {
    let (mut i, log) = continuous();
    assert_eq!(i.set_time(0.4), Status::Ok);
    // going back within the continuous phase is fine (dense output, event location)
    assert_eq!(i.set_time(0.1), Status::Ok);
    assert_eq!(i.set_time(0.0), Status::Ok);
    assert_refused(
        i.set_time(-0.1),
        &log,
        &["time = -0.1 is before the last event instant t = 0"],
    );
    assert_eq!(i.set_time(0.3), Status::Ok);
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(
        i.new_discrete_states(Some(&mut EventInfo::default())),
        Status::Ok
    );
    assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
    assert_refused(
        i.set_time(0.2),
        &log,
        &["time = 0.2 is before the last event instant t = 0.3"],
    );
    assert_eq!(i.time(), 0.3);
    // round-off of the master's time is no going back
    assert_eq!(i.set_time(0.3 - 1e-15), Status::Ok);
    // past stopTime (2 s): a variable-step integrator evaluates beyond its interval
    assert_eq!(i.set_time(2.5), Status::Ok);
}

#[test]
fn non_finite_derivatives_and_indicators_are_discarded() {
    // fmi2Discard is logged in category logStatusWarning, on with loggingOn
    let (mut i, log) = continuous_logging(true);
    assert_eq!(
        i.set_continuous_states(Some(&[2.0 * ME_RANGE, 0.0])),
        Status::Ok
    );
    let mut dx = [7.0; 2];
    assert_eq!(i.get_derivatives(Some(&mut dx)), Status::Discard);
    let (s, cat, msg) = last(&log);
    assert_eq!((s, cat.as_str()), (Status::Discard, LOG_STATUS_WARNING));
    assert!(
        msg.contains("derivatives[0] (ball.heightRate) = NaN") && msg.contains("reduce the step"),
        "{msg}"
    );
    assert_eq!(dx, [7.0; 2], "nothing written");
    let mut z = [7.0];
    assert_eq!(i.get_event_indicators(Some(&mut z)), Status::Discard);
    assert!(last(&log).2.contains("eventIndicators[0] = NaN"));
    assert_eq!(z, [7.0]);
    // the instance goes on
    assert_eq!(i.state(), State::ContinuousTimeMode);
    assert_eq!(i.set_continuous_states(Some(&[2.0, 0.0])), Status::Ok);
    assert_eq!(derivatives(&mut i), [0.0, -9.81]);
}

#[test]
fn a_failing_event_iteration_enters_error_and_a_saved_state_recovers() {
    let (mut i, log) = continuous();
    assert_eq!(i.set_continuous_states(Some(&[5.0, -1.0])), Status::Ok);
    let mut saved = 0;
    assert_eq!(i.get_fmu_state(Some(&mut saved)), Status::Ok);
    assert_eq!(i.enter_event_mode(), Status::Ok);
    assert_eq!(i.set_real(Some(&[FORCE]), Some(&[5000.0])), Status::Ok);
    // (reading brings the model up to date with the new input)
    assert_eq!(real(&mut i, HEIGHT), 5.0);
    let model = i.model().unwrap().clone();
    let mut info = EventInfo {
        terminate_simulation: true,
        ..EventInfo::default()
    };
    assert_refused(
        i.new_discrete_states(Some(&mut info)),
        &log,
        &[
            "the model failed in the event iteration at t = 0",
            "exceeds forceLimit",
            "state error",
        ],
    );
    assert!(info.terminate_simulation, "eventInfo untouched");
    assert_eq!(i.state(), State::Error);
    assert_eq!(
        i.model().unwrap(),
        &model,
        "the model is as before the call"
    );
    // readable for debugging, nothing else
    assert_eq!(states(&mut i), [5.0, -1.0]);
    assert_eq!(real(&mut i, HEIGHT), 5.0);
    assert_refused(
        i.enter_continuous_time_mode(),
        &log,
        &["not allowed in state error of a Model Exchange instance"],
    );
    assert_eq!(i.set_fmu_state(saved), Status::Ok);
    assert_eq!(i.state(), State::ContinuousTimeMode);
    assert_eq!(real(&mut i, VELOCITY), -1.0);
}

/// Euler steps of a ball thrown down, with an event when it lands: every value after every
/// step, as bits.
fn me_run(i: &mut Me, n: usize) -> Vec<Vec<u64>> {
    (0..n)
        .map(|_| {
            if euler_step(i, 0.01) {
                assert_eq!(i.enter_event_mode(), Status::Ok);
                assert_eq!(
                    i.new_discrete_states(Some(&mut EventInfo::default())),
                    Status::Ok
                );
                assert_eq!(i.enter_continuous_time_mode(), Status::Ok);
            }
            let mut x = [0.0; 2];
            assert_eq!(i.get_continuous_states(Some(&mut x)), Status::Ok);
            let mut out = vec![0.0; ME_VARIABLES.len()];
            let vrs: Vec<u32> = ME_VARIABLES
                .iter()
                .filter(|v| v.ty == model_description::VarType::Real)
                .map(|v| v.vr)
                .collect();
            out.truncate(vrs.len());
            assert_eq!(i.get_real(Some(&vrs), Some(&mut out)), Status::Ok);
            out.iter()
                .chain(&x)
                .chain(&[i.time()])
                .map(|v| v.to_bits())
                .collect()
        })
        .collect()
}

fn serialized(i: &mut Me) -> Vec<u8> {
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
fn model_exchange_states_restore_and_round_trip_bit_for_bit() {
    let (mut a, _) = continuous();
    assert_eq!(a.set_continuous_states(Some(&[1.0, -3.0])), Status::Ok);
    me_run(&mut a, 10);
    // saved with stale outputs (states just set, nothing read since)
    assert_eq!(a.set_continuous_states(Some(&[0.5, -3.5])), Status::Ok);
    let mut h = 0;
    assert_eq!(a.get_fmu_state(Some(&mut h)), Status::Ok);
    let buf = serialized(&mut a);
    let first = me_run(&mut a, 60);
    assert!(a.model().unwrap().ball.landed, "the run crosses the event");
    // restore into the same instance
    assert_eq!(a.set_fmu_state(h), Status::Ok);
    assert_eq!(a.state(), State::ContinuousTimeMode);
    assert_eq!(me_run(&mut a, 60), first);
    // and into a fresh Model Exchange instance
    let (mut b, _) = me_instance(false);
    let mut hb = 0;
    assert_eq!(
        b.deserialize_fmu_state(Some(&buf), Some(&mut hb)),
        Status::Ok
    );
    assert_eq!(b.set_fmu_state(hb), Status::Ok);
    assert_eq!(b.state(), State::ContinuousTimeMode);
    assert_eq!(me_run(&mut b, 60), first);
}

#[test]
fn a_state_of_one_interface_is_refused_by_the_other() {
    let (mut me, me_log) = continuous();
    let me_buf = serialized(&mut me);
    let log: Log = Arc::default();
    let l = log.clone();
    let mut cs = Instance::<MeBall>::instantiate(
        Some("cs1"),
        FMI2_CO_SIMULATION,
        Some(MeBall::GUID),
        Some(Box::new(move |s: Status, c: &str, m: &str| {
            l.lock().unwrap().push((s, c.into(), m.into()))
        })),
        false,
    )
    .unwrap();
    assert_eq!(cs.interface(), Interface::CoSimulation);
    assert_eq!(cs.setup_experiment(false, 0.0, 0.0, false, 0.0), Status::Ok);
    assert_eq!(cs.enter_initialization_mode(), Status::Ok);
    assert_eq!(cs.exit_initialization_mode(), Status::Ok);
    assert_eq!(cs.state(), State::StepComplete);
    let mut h = 0;
    assert_refused(
        cs.deserialize_fmu_state(Some(&me_buf), Some(&mut h)),
        &log,
        &[
            "it was taken from a Model Exchange instance",
            "this instance was created for Co-Simulation (fmuType = fmi2CoSimulation)",
        ],
    );
    let mut hc = 0;
    assert_eq!(cs.get_fmu_state(Some(&mut hc)), Status::Ok);
    let mut n = 0;
    assert_eq!(cs.serialized_fmu_state_size(hc, Some(&mut n)), Status::Ok);
    let mut cs_buf = vec![0; n];
    assert_eq!(cs.serialize_fmu_state(hc, Some(&mut cs_buf)), Status::Ok);
    assert_refused(
        me.deserialize_fmu_state(Some(&cs_buf), Some(&mut h)),
        &me_log,
        &[
            "taken from a Co-Simulation instance",
            "Model Exchange (fmuType = fmi2ModelExchange)",
        ],
    );
    assert_eq!(h, 0);
    // each interface refuses the other's functions, naming both
    assert_refused(
        cs.set_time(1.0),
        &log,
        &[
            "fmi2SetTime: not allowed in state stepComplete",
            "a function of Model Exchange",
            "created for Co-Simulation (fmuType = fmi2CoSimulation)",
        ],
    );
    assert_refused(
        me.do_step(0.0, 0.1, false),
        &me_log,
        &[
            "fmi2DoStep: not allowed in state continuousTimeMode",
            "a function of Co-Simulation",
            "created for Model Exchange (fmuType = fmi2ModelExchange)",
        ],
    );
}

#[test]
fn a_state_byte_outside_the_interface_is_refused() {
    let (mut me, log) = continuous();
    let buf = serialized(&mut me);
    let at = serialize::HEADER_LEN + 4 + MeBall::GUID.len();
    assert_eq!(buf[at], State::ContinuousTimeMode.code());
    assert_eq!(buf[at + 1], 0, "interface: fmi2ModelExchange");
    let reseal = |b: &mut Vec<u8>| {
        let sum = serialize::checksum(b);
        b[20..28].copy_from_slice(&sum.to_le_bytes());
    };
    let mut h = 0;
    // a Co-Simulation state in a Model Exchange buffer
    let mut bad = buf.clone();
    bad[at] = State::StepComplete.code();
    reseal(&mut bad);
    assert_refused(
        me.deserialize_fmu_state(Some(&bad), Some(&mut h)),
        &log,
        &["malformed: state stepComplete in a state of a Model Exchange instance"],
    );
    // an unknown interface
    let mut bad = buf.clone();
    bad[at + 1] = 2;
    reseal(&mut bad);
    assert_refused(
        me.deserialize_fmu_state(Some(&bad), Some(&mut h)),
        &log,
        &["malformed: interface code 2"],
    );
    // another state of the interface (with the model it needs) is fine
    let mut ev = buf.clone();
    ev[at] = State::EventMode.code();
    reseal(&mut ev);
    assert_eq!(
        me.deserialize_fmu_state(Some(&ev), Some(&mut h)),
        Status::Ok
    );
    assert_eq!(me.set_fmu_state(h), Status::Ok);
    assert_eq!(me.state(), State::EventMode);
}

#[test]
fn model_exchange_is_instantiated_only_for_models_that_have_it() {
    let log: Log = Arc::default();
    let l = log.clone();
    let sink = move || {
        let l = l.clone();
        Some(Box::new(move |s: Status, c: &str, m: &str| {
            l.lock().unwrap().push((s, c.into(), m.into()))
        }) as Box<dyn LogSink>)
    };
    assert!(Me::instantiate(Some("x"), 0, Some(MeBall::GUID), sink(), false).is_some());
    assert!(Me::instantiate(Some("x"), 1, Some(MeBall::GUID), sink(), false).is_some());
    assert!(Me::instantiate(Some("x"), 2, Some(MeBall::GUID), sink(), false).is_none());
    assert!(
        last(&log)
            .2
            .contains("fmuType = 2: MeBall implements FMI 2.0 Model Exchange (fmuType = 0) and Co-Simulation (fmuType = 1)"),
        "{:?}",
        last(&log)
    );
    assert!(Instance::<FallingMass>::instantiate(
        Some("x"),
        0,
        Some(FallingMass::GUID),
        sink(),
        false
    )
    .is_none());
    assert!(last(&log)
        .2
        .contains("fmuType = 0: FallingMass implements FMI 2.0 Co-Simulation (fmuType = 1) only"));
}

#[test]
fn reset_keeps_the_interface() {
    let (mut i, _) = continuous();
    assert_eq!(i.set_continuous_states(Some(&[1.0, 1.0])), Status::Ok);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), State::Instantiated);
    assert_eq!(i.interface(), Interface::ModelExchange);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::EventMode);
    assert_eq!(states(&mut i), [10.0, 0.0]);
}
