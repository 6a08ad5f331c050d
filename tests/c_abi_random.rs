//! Property test through the C ABI: random sequences of FMI calls with random and hostile
//! arguments. After every call: no crash, a status the standard allows, the state the standard
//! prescribes (tracked here independently), a logged message for every fmi2Error. After the
//! sequence: fmi2Reset and a well-formed run on the same instance give the reference result
//! bit for bit.

mod common;

use common::standard::{allowed, may_set, St};
use common::*;
use model_description::VarType;
use proptest::prelude::*;
use std::sync::OnceLock;

#[derive(Clone, Debug)]
enum Op {
    Setup {
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    Step {
        offset: f64,
        h: f64,
    },
    SetReal {
        vr: u32,
        x: f64,
    },
    SetInteger {
        vr: u32,
        x: i32,
    },
    SetBoolean {
        vr: u32,
        x: i32,
    },
    GetReal {
        vr: u32,
    },
    SetInputDerivative {
        vr: u32,
        order: i32,
        x: f64,
    },
    GetOutputDerivative {
        vr: u32,
        order: i32,
    },
    Save,
    Restore {
        k: usize,
    },
    Free {
        k: usize,
    },
    RoundTrip {
        k: usize,
        flip: Option<(usize, u8)>,
    },
    Status {
        kind: u32,
    },
    Cancel,
    Logging {
        on: bool,
        category: usize,
    },
}

fn hostile_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e308),
        Just(-1e308),
        Just(f64::MIN_POSITIVE),
        any::<f64>(),
        -1.0e4..1.0e4,
        0.0..20.0,
    ]
}

fn value_reference() -> impl Strategy<Value = u32> {
    prop_oneof![8 => 0..VARIABLES.len() as u32 + 4, 1 => Just(u32::MAX)]
}

fn derivative_order() -> impl Strategy<Value = i32> {
    prop_oneof![4 => Just(1), 2 => Just(2), 1 => -1..4, 1 => any::<i32>()]
}

/// The outputs whose derivatives the model knows, and up to which order (src/model.rs).
fn known_output_derivative(vr: u32, order: i32) -> bool {
    let max = match vr {
        vr::TRAMCAR_POSITION | vr::ROPE_PAYOUT => 2,
        vr::TRAMCAR_VELOCITY
        | vr::ROPE_PAYOUT_SPEED
        | vr::BRAKING_DISTANCE
        | vr::ABSORBER_ABSORBED_ENERGY
        | vr::ABSORBER_PLATE_TEMPERATURE
        | vr::ARREST_TIME => 1,
        _ => 0,
    };
    (1..=max).contains(&order)
}

fn op() -> impl Strategy<Value = Op> {
    let tol = prop_oneof![Just(None), Just(Some(1e-8)), hostile_f64().prop_map(Some)];
    let stop = prop_oneof![
        Just(None),
        Just(Some(10.0)),
        Just(Some(0.2)),
        hostile_f64().prop_map(Some)
    ];
    let start = prop_oneof![3 => Just(0.0), 1 => hostile_f64()];
    let offset =
        prop_oneof![6 => Just(0.0), 1 => Just(1e-3), 1 => Just(-1e-3), 1 => Just(f64::NAN)];
    let h = prop_oneof![
        3 => Just(0.01),
        2 => Just(0.05),
        1 => Just(0.3),
        1 => Just(0.0),
        1 => Just(-0.01),
        1 => Just(1e-300),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY)
    ];
    prop_oneof![
        2 => (tol, start, stop).prop_map(|(tolerance, start, stop)| Op::Setup { tolerance, start, stop }),
        2 => Just(Op::Enter),
        2 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        8 => (offset, h).prop_map(|(offset, h)| Op::Step { offset, h }),
        5 => (value_reference(), hostile_f64()).prop_map(|(vr, x)| Op::SetReal { vr, x }),
        2 => (value_reference(), prop_oneof![any::<i32>(), -2..120]).prop_map(|(vr, x)| Op::SetInteger { vr, x }),
        1 => (value_reference(), any::<i32>()).prop_map(|(vr, x)| Op::SetBoolean { vr, x }),
        2 => value_reference().prop_map(|vr| Op::GetReal { vr }),
        2 => (prop_oneof![3 => Just(vr::EXTERNAL_FORCE), 1 => value_reference()], derivative_order(), hostile_f64())
            .prop_map(|(vr, order, x)| Op::SetInputDerivative { vr, order, x }),
        2 => (prop_oneof![1 => Just(vr::TRAMCAR_POSITION), 2 => value_reference()], derivative_order())
            .prop_map(|(vr, order)| Op::GetOutputDerivative { vr, order }),
        2 => Just(Op::Save),
        2 => (0..4usize).prop_map(|k| Op::Restore { k }),
        1 => (0..4usize).prop_map(|k| Op::Free { k }),
        2 => (0..4usize, proptest::option::of((0..2000usize, 1..=255u8)))
            .prop_map(|(k, flip)| Op::RoundTrip { k, flip }),
        1 => (0..6u32).prop_map(|kind| Op::Status { kind }),
        1 => Just(Op::Cancel),
        1 => (any::<bool>(), 0..4usize).prop_map(|(on, category)| Op::Logging { on, category }),
    ]
}

/// What the test knows about the instance (tracked from the standard, not asked).
#[derive(Clone, Copy, Debug)]
struct Known {
    state: St,
    time: f64,
    stop: Option<f64>,
}

struct Saved {
    state: sys::fmi2FMUstate,
    known: Known,
    live: bool,
}

/// The well-formed run every sequence must still reproduce afterwards.
fn clean_run(f: &Fmu) -> Vec<u64> {
    assert_eq!(f.setup(Some(1e-8), 0.0, Some(10.0)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    f.run(0.0, 1.5, 0.1);
    f.all_bits()
}

fn reference() -> &'static Vec<u64> {
    static R: OnceLock<Vec<u64>> = OnceLock::new();
    R.get_or_init(|| clean_run(&Fmu::new("random-reference", false)))
}

fn value_ok(v: &model_description::VarDef, x: f64) -> bool {
    x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m)
}

/// Run one op; check the status against the standard; update `k`.
fn apply(f: &mut Fmu, op: &Op, k: &mut Known, saved: &mut Vec<Saved>) -> Result<(), TestCaseError> {
    let function = match op {
        Op::Setup { .. } => "fmi2SetupExperiment",
        Op::Enter => "fmi2EnterInitializationMode",
        Op::Exit => "fmi2ExitInitializationMode",
        Op::Terminate => "fmi2Terminate",
        Op::Reset => "fmi2Reset",
        Op::Step { .. } => "fmi2DoStep",
        Op::SetReal { .. } => "fmi2SetReal",
        Op::SetInteger { .. } => "fmi2SetInteger",
        Op::SetBoolean { .. } => "fmi2SetBoolean",
        Op::GetReal { .. } => "fmi2GetReal",
        Op::SetInputDerivative { .. } => "fmi2SetRealInputDerivatives",
        Op::GetOutputDerivative { .. } => "fmi2GetRealOutputDerivatives",
        Op::Save => "fmi2GetFMUstate",
        Op::Restore { .. } => "fmi2SetFMUstate",
        Op::Free { .. } => "fmi2FreeFMUstate",
        Op::RoundTrip { .. } => "fmi2DeSerializeFMUstate",
        Op::Status { .. } => "fmi2GetStatus",
        Op::Cancel => "fmi2CancelStep",
        Op::Logging { .. } => "fmi2SetDebugLogging",
    };
    let is_allowed = allowed(function).contains(&k.state);
    let var = |vr: u32| VARIABLES.get(vr as usize);
    // the status the standard requires (None: either, decided by the model)
    let (status, expect): (u32, Option<u32>) = match *op {
        Op::Setup {
            tolerance,
            start,
            stop,
        } => {
            let valid = start.is_finite()
                && tolerance.is_none_or(|t| t.is_finite() && t > 0.0)
                && stop.is_none_or(|s| s.is_finite() && s >= start);
            let s = f.setup(tolerance, start, stop);
            if s == OK {
                k.time = start;
                k.stop = stop;
            }
            (s, Some(if valid { OK } else { ERROR }))
        }
        Op::Enter => {
            let s = f.enter();
            if s == OK {
                k.state = St::InitializationMode;
            }
            (s, Some(OK))
        }
        Op::Exit => {
            let s = f.exit();
            if s == OK {
                k.state = St::StepComplete;
            }
            // the model may refuse a parameter combination the table's ranges allow
            (s, None)
        }
        Op::Terminate => {
            let s = f.terminate();
            if s == OK {
                k.state = St::Terminated;
            }
            (s, Some(OK))
        }
        Op::Reset => {
            let s = f.reset();
            if s == OK {
                *k = Known {
                    state: St::Instantiated,
                    time: 0.0,
                    stop: None,
                };
            }
            (s, Some(OK))
        }
        Op::Step { offset, h } => {
            let ccp = k.time + offset;
            let valid = offset == 0.0
                && h.is_finite()
                && h > 0.0
                && ccp + h > k.time
                && k.stop
                    .is_none_or(|stop| ccp + h <= stop + 1e-12 * (1.0 + stop.abs()));
            let s = f.step(ccp, h);
            if s == OK {
                k.time = ccp + h;
            }
            (s, if valid { None } else { Some(ERROR) })
        }
        Op::SetReal { vr, x } => {
            let ok = var(vr)
                .is_some_and(|v| v.ty == VarType::Real && may_set(v, k.state) && value_ok(v, x));
            (f.set_reals(&[vr], &[x]), Some(if ok { OK } else { ERROR }))
        }
        Op::SetInteger { vr, x } => {
            let ok = var(vr).is_some_and(|v| {
                v.ty == VarType::Integer && may_set(v, k.state) && value_ok(v, f64::from(x))
            });
            (
                f.set_integers(&[vr], &[x]),
                Some(if ok { OK } else { ERROR }),
            )
        }
        Op::SetBoolean { vr, x } => {
            let ok = var(vr).is_some_and(|v| v.ty == VarType::Boolean && may_set(v, k.state));
            (
                f.set_booleans(&[vr], &[x]),
                Some(if ok { OK } else { ERROR }),
            )
        }
        Op::GetReal { vr } => {
            let ok = var(vr).is_some_and(|v| v.ty == VarType::Real);
            (f.get_reals(&[vr]).0, Some(if ok { OK } else { ERROR }))
        }
        Op::SetInputDerivative { vr, order, x } => {
            // the model takes the first derivative of its input, externalForce, only
            let ok = vr == vr::EXTERNAL_FORCE && order == 1 && x.is_finite();
            (
                f.set_input_derivatives(&[vr], &[order], &[x]),
                Some(if ok { OK } else { ERROR }),
            )
        }
        Op::GetOutputDerivative { vr, order } => {
            let (s, d) = f.get_output_derivatives(&[vr], &[order]);
            if s == OK {
                prop_assert!(d[0].is_finite(), "{op:?}: {}", d[0]);
            }
            let ok = known_output_derivative(vr, order);
            (s, Some(if ok { OK } else { ERROR }))
        }
        Op::Save => {
            let (s, st) = f.get_state();
            if s == OK {
                saved.push(Saved {
                    state: st,
                    known: *k,
                    live: true,
                });
            }
            (s, Some(OK))
        }
        Op::Restore { k: i } => match saved.get(i) {
            Some(sv) => {
                let s = f.set_state(sv.state);
                let expect = if sv.live { OK } else { ERROR };
                if s == OK {
                    *k = sv.known;
                }
                (s, Some(expect))
            }
            None => (f.set_state(dangling()), Some(ERROR)),
        },
        Op::Free { k: i } => match saved.get_mut(i) {
            Some(sv) => {
                let expect = if sv.live { OK } else { ERROR };
                let mut p = sv.state;
                let s = f.free_state(&mut p);
                if s == OK {
                    sv.live = false;
                }
                (s, Some(expect))
            }
            None => (f.free_state(&mut std::ptr::null_mut()), Some(OK)),
        },
        Op::RoundTrip { k: i, flip } => {
            let Some(sv) = saved.get(i).filter(|s| s.live) else {
                return Ok(());
            };
            let (s, mut bytes) = f.serialize(sv.state);
            if !is_allowed {
                (s, Some(ERROR))
            } else {
                prop_assert_eq!(s, OK, "serialize a live state in {:?}", k.state);
                let corrupt = flip.is_some_and(|(at, x)| at < bytes.len() && x != 0);
                if let Some((at, x)) = flip.filter(|_| corrupt) {
                    bytes[at] ^= x;
                }
                let (s, mut st) = f.deserialize(&bytes);
                if s == OK {
                    f.free_state(&mut st);
                }
                (s, Some(if corrupt { ERROR } else { OK }))
            }
        }
        Op::Status { kind } => {
            let mut v = 0u32;
            // SAFETY: a live instance, a valid out pointer.
            let s = unsafe { lib().fmi2GetStatus(f.c, kind, &mut v) };
            (s, Some(if kind <= 3 { DISCARD } else { ERROR }))
        }
        Op::Cancel => {
            // SAFETY: a live instance.
            (unsafe { lib().fmi2CancelStep(f.c) }, Some(ERROR))
        }
        Op::Logging { on, category } => {
            // never switch logStatusError off: every refusal below must be logged
            let names = ["logEvents", "logCalls", "logStatusWarning", "logUnknown"];
            let s = f.debug_logging(on, &[names[category]]);
            (s, Some(if category < 3 { OK } else { ERROR }))
        }
    };
    prop_assert!(
        [OK, DISCARD, ERROR].contains(&status),
        "{op:?}: status {status}"
    );
    if is_allowed
        && expect == Some(OK)
        && status == ERROR
        && matches!(k.state, St::Instantiated | St::InitializationMode)
    {
        // Before the model is initialized the parameters set so far may form a combination
        // the model refuses although each lies in its range (a breaking force below the
        // preload); what needs the model (calculated values, input derivatives, ...) is then
        // refused with the reason, and the instance stays where it was.
        let (_, msg) = f.last_message();
        prop_assert!(
            msg.contains("parameter") && msg.contains("is not allowed"),
            "{op:?} in {:?}: {msg}",
            k.state
        );
        f.new_messages();
        return Ok(());
    }
    if !is_allowed {
        prop_assert_eq!(status, ERROR, "{:?} in {:?} must be refused", op, k.state);
    } else if let Some(e) = expect {
        prop_assert_eq!(
            status,
            e,
            "{:?} in {:?}: {:?}",
            op,
            k.state,
            f.new_messages()
        );
    } else if status == ERROR {
        let (_, msg) = f.last_message();
        if matches!(op, Op::Exit) {
            // refused parameters: the instance stays in initialization mode
            prop_assert!(
                msg.contains("the model cannot be initialized"),
                "{op:?}: {msg}"
            );
        } else {
            // a valid step the model could not take: state error, as the standard says
            prop_assert!(msg.contains("the model failed"), "{op:?}: {msg}");
            k.state = St::Error;
        }
        return Ok(());
    }
    // the round trip starts with fmi2SerializedFMUstateSize (same row of the table)
    let named = if matches!(op, Op::RoundTrip { .. }) {
        "FMUstate"
    } else {
        function
    };
    refusal_named(f, status, named, op, &k.state)
}

/// After a call: an fmi2Error must have logged an error naming `named`; either way the
/// messages are consumed.
fn refusal_named(
    f: &mut Fmu,
    status: u32,
    named: &str,
    op: &dyn std::fmt::Debug,
    state: &dyn std::fmt::Debug,
) -> Result<(), TestCaseError> {
    let msgs = f.new_messages();
    if status == ERROR {
        prop_assert!(
            msgs.iter()
                .any(|(level, m)| *level == log::Level::Error && m.contains(named)),
            "{:?} in {:?}: no message naming {}: {:?}",
            op,
            state,
            named,
            msgs
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(192))]
    #[test]
    fn random_call_sequences_follow_the_standard(ops in proptest::collection::vec(op(), 1..50)) {
        let reference = reference().clone();
        let mut f = Fmu::new("random", false);
        let mut known = Known { state: St::Instantiated, time: 0.0, stop: None };
        let mut saved = Vec::new();
        for op in &ops {
            apply(&mut f, op, &mut known, &mut saved)?;
        }
        // a later well-formed run on the same instance gives the reference result
        prop_assert_eq!(f.reset(), OK);
        prop_assert_eq!(clean_run(&f), reference);
    }
}

// ---------------------------------------------------------------- Model Exchange

/// A call of a Model Exchange instance (the common calls as above, plus the ME functions).
#[derive(Clone, Debug)]
enum MeOp {
    Common(Op),
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime {
        offset: f64,
    },
    SetStates {
        scale: f64,
        poison: Option<(usize, f64)>,
        n: usize,
    },
    GetDerivatives {
        n: usize,
    },
    GetIndicators {
        n: usize,
    },
    GetStates {
        n: usize,
    },
    GetNominals {
        n: usize,
    },
}

fn me_op() -> impl Strategy<Value = MeOp> {
    let count = |n: usize| prop_oneof![6 => Just(n), 1 => 0..n + 3];
    let offset = prop_oneof![
        4 => 0.0..0.05,
        1 => Just(0.0),
        1 => -0.05..0.0,
        1 => hostile_f64(),
    ];
    let common = prop_oneof![
        2 => Just(Op::Enter),
        2 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        1 => Just(Op::Step { offset: 0.0, h: 0.01 }),
        3 => (prop_oneof![3 => Just(vr::EXTERNAL_FORCE), 1 => value_reference()], hostile_f64())
            .prop_map(|(vr, x)| Op::SetReal { vr, x }),
        1 => (value_reference(), -2..120).prop_map(|(vr, x)| Op::SetInteger { vr, x }),
        2 => value_reference().prop_map(|vr| Op::GetReal { vr }),
        2 => Just(Op::Save),
        2 => (0..4usize).prop_map(|k| Op::Restore { k }),
        1 => (0..4usize).prop_map(|k| Op::Free { k }),
        1 => (0..4usize, proptest::option::of((0..2000usize, 1..=255u8)))
            .prop_map(|(k, flip)| Op::RoundTrip { k, flip }),
        1 => (0..4usize).prop_map(|k| Op::Setup { tolerance: [None, Some(1e-8), Some(f64::NAN), Some(1e-6)][k], start: 0.0, stop: None }),
    ];
    prop_oneof![
        6 => common.prop_map(MeOp::Common),
        3 => Just(MeOp::EnterEventMode),
        3 => Just(MeOp::NewDiscreteStates),
        3 => Just(MeOp::EnterContinuousTimeMode),
        3 => Just(MeOp::CompletedIntegratorStep),
        4 => offset.prop_map(|offset| MeOp::SetTime { offset }),
        4 => (prop_oneof![4 => 0.999..1.001, 1 => -10.0..10.0], proptest::option::of((0..nx(), hostile_f64())), count(nx()))
            .prop_map(|(scale, poison, n)| MeOp::SetStates { scale, poison, n }),
        3 => count(nx()).prop_map(|n| MeOp::GetDerivatives { n }),
        3 => count(nz()).prop_map(|n| MeOp::GetIndicators { n }),
        1 => count(nx()).prop_map(|n| MeOp::GetStates { n }),
        1 => count(nx()).prop_map(|n| MeOp::GetNominals { n }),
    ]
}

/// What the test knows about a Model Exchange instance.
#[derive(Clone, Copy, Debug)]
struct MeKnown {
    state: St,
    time: f64,
    /// The last event instant (fmi2SetTime cannot go before it).
    event_time: f64,
}

/// The well-formed Model Exchange run every sequence must still reproduce afterwards:
/// explicit Euler steps with events at the step ends.
fn clean_me_run(f: &Fmu) -> Vec<u64> {
    assert_eq!(f.setup(Some(1e-8), 0.0, Some(10.0)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(f.enter_continuous_time_mode(), OK);
    let h = 1e-3;
    for k in 1..=300 {
        let x = f.states();
        let dx = f.derivatives();
        assert_eq!(f.set_time(k as f64 * h), OK);
        let x1: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
        assert_eq!(f.set_states(&x1), OK);
        assert_eq!(f.completed_integrator_step().0, OK);
        if f.indicators()[..nz() - 1].iter().any(|&z| z <= 0.0) {
            assert_eq!(f.enter_event_mode(), OK);
            assert_eq!(f.new_discrete_states().0, OK);
            assert_eq!(f.enter_continuous_time_mode(), OK);
        }
    }
    f.all_bits()
}

fn me_reference() -> &'static Vec<u64> {
    static R: OnceLock<Vec<u64>> = OnceLock::new();
    R.get_or_init(|| clean_me_run(&Fmu::new_me("random-me-reference", false)))
}

struct MeSaved {
    state: sys::fmi2FMUstate,
    known: MeKnown,
    live: bool,
}

/// Run one op on a Model Exchange instance; check the status against the standard; update `k`.
fn apply_me(
    f: &mut Fmu,
    op: &MeOp,
    k: &mut MeKnown,
    saved: &mut Vec<MeSaved>,
) -> Result<(), TestCaseError> {
    use common::standard::allowed_me;
    let function = match op {
        MeOp::Common(Op::Setup { .. }) => "fmi2SetupExperiment",
        MeOp::Common(Op::Enter) => "fmi2EnterInitializationMode",
        MeOp::Common(Op::Exit) => "fmi2ExitInitializationMode",
        MeOp::Common(Op::Terminate) => "fmi2Terminate",
        MeOp::Common(Op::Reset) => "fmi2Reset",
        MeOp::Common(Op::Step { .. }) => "fmi2DoStep",
        MeOp::Common(Op::SetReal { .. }) => "fmi2SetReal",
        MeOp::Common(Op::SetInteger { .. }) => "fmi2SetInteger",
        MeOp::Common(Op::GetReal { .. }) => "fmi2GetReal",
        MeOp::Common(Op::Save) => "fmi2GetFMUstate",
        MeOp::Common(Op::Restore { .. }) => "fmi2SetFMUstate",
        MeOp::Common(Op::Free { .. }) => "fmi2FreeFMUstate",
        MeOp::Common(Op::RoundTrip { .. }) => "fmi2DeSerializeFMUstate",
        MeOp::Common(other) => unreachable!("not generated: {other:?}"),
        MeOp::EnterEventMode => "fmi2EnterEventMode",
        MeOp::NewDiscreteStates => "fmi2NewDiscreteStates",
        MeOp::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
        MeOp::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
        MeOp::SetTime { .. } => "fmi2SetTime",
        MeOp::SetStates { .. } => "fmi2SetContinuousStates",
        MeOp::GetDerivatives { .. } => "fmi2GetDerivatives",
        MeOp::GetIndicators { .. } => "fmi2GetEventIndicators",
        MeOp::GetStates { .. } => "fmi2GetContinuousStates",
        MeOp::GetNominals { .. } => "fmi2GetNominalsOfContinuousStates",
    };
    let is_allowed = allowed_me(function).contains(&k.state);
    let var = |vr: u32| VARIABLES.get(vr as usize);
    // before fmi2ExitInitializationMode the states, nominals, derivatives and indicators come
    // from a trial model, which the parameters set so far may not allow
    let trial = matches!(k.state, St::Instantiated | St::InitializationMode);
    let sized = |n: usize, want: usize, ok: u32| match (n == want, trial) {
        (false, _) => Some(ERROR),
        (true, true) => None,
        (true, false) => Some(ok),
    };
    // the status the standard requires (None: decided by the model; Some(DISCARD) means
    // OK or DISCARD)
    let (status, expect): (u32, Option<u32>) = match op {
        MeOp::Common(Op::Setup { tolerance, .. }) => {
            let valid = tolerance.is_none_or(|t| t.is_finite() && t > 0.0);
            let s = f.setup(*tolerance, 0.0, None);
            (s, Some(if valid { OK } else { ERROR }))
        }
        MeOp::Common(Op::Enter) => {
            let s = f.enter();
            if s == OK {
                k.state = St::InitializationMode;
            }
            (s, Some(OK))
        }
        MeOp::Common(Op::Exit) => {
            let s = f.exit();
            if s == OK {
                *k = MeKnown {
                    state: St::EventMode,
                    time: 0.0,
                    event_time: 0.0,
                };
            }
            (s, None)
        }
        MeOp::Common(Op::Terminate) => {
            let s = f.terminate();
            if s == OK {
                k.state = St::Terminated;
            }
            (s, Some(OK))
        }
        MeOp::Common(Op::Reset) => {
            let s = f.reset();
            if s == OK {
                *k = MeKnown {
                    state: St::Instantiated,
                    time: 0.0,
                    event_time: 0.0,
                };
            }
            (s, Some(OK))
        }
        MeOp::Common(Op::Step { offset, h }) => (f.step(k.time + offset, *h), Some(ERROR)),
        MeOp::Common(Op::SetReal { vr, x }) => {
            let ok = var(*vr)
                .is_some_and(|v| v.ty == VarType::Real && may_set(v, k.state) && value_ok(v, *x));
            (
                f.set_reals(&[*vr], &[*x]),
                Some(if ok { OK } else { ERROR }),
            )
        }
        MeOp::Common(Op::SetInteger { vr, x }) => {
            let ok = var(*vr).is_some_and(|v| {
                v.ty == VarType::Integer && may_set(v, k.state) && value_ok(v, f64::from(*x))
            });
            (
                f.set_integers(&[*vr], &[*x]),
                Some(if ok { OK } else { ERROR }),
            )
        }
        MeOp::Common(Op::GetReal { vr }) => {
            let ok = var(*vr).is_some_and(|v| v.ty == VarType::Real);
            (f.get_reals(&[*vr]).0, Some(if ok { OK } else { ERROR }))
        }
        MeOp::Common(Op::Save) => {
            let (s, st) = f.get_state();
            if s == OK {
                saved.push(MeSaved {
                    state: st,
                    known: *k,
                    live: true,
                });
            }
            (s, Some(OK))
        }
        MeOp::Common(Op::Restore { k: i }) => match saved.get(*i) {
            Some(sv) => {
                let s = f.set_state(sv.state);
                let expect = if sv.live { OK } else { ERROR };
                if s == OK {
                    *k = sv.known;
                }
                (s, Some(expect))
            }
            None => (f.set_state(dangling()), Some(ERROR)),
        },
        MeOp::Common(Op::Free { k: i }) => match saved.get_mut(*i) {
            Some(sv) => {
                let expect = if sv.live { OK } else { ERROR };
                let mut p = sv.state;
                let s = f.free_state(&mut p);
                if s == OK {
                    sv.live = false;
                }
                (s, Some(expect))
            }
            None => (f.free_state(&mut std::ptr::null_mut()), Some(OK)),
        },
        MeOp::Common(Op::RoundTrip { k: i, flip }) => {
            let Some(sv) = saved.get(*i).filter(|s| s.live) else {
                return Ok(());
            };
            let (s, mut bytes) = f.serialize(sv.state);
            if !is_allowed {
                (s, Some(ERROR))
            } else {
                prop_assert_eq!(s, OK);
                let corrupt = flip.is_some_and(|(at, x)| at < bytes.len() && x != 0);
                if let Some((at, x)) = flip.filter(|_| corrupt) {
                    bytes[at] ^= x;
                }
                let (s, mut st) = f.deserialize(&bytes);
                if s == OK {
                    f.free_state(&mut st);
                }
                (s, Some(if corrupt { ERROR } else { OK }))
            }
        }
        MeOp::Common(_) => unreachable!(),
        MeOp::EnterEventMode => {
            let s = f.enter_event_mode();
            if s == OK {
                k.state = St::EventMode;
                k.event_time = k.time;
            }
            (s, Some(OK))
        }
        MeOp::NewDiscreteStates => {
            let (s, info) = f.new_discrete_states();
            if s == OK {
                prop_assert_eq!(info.newDiscreteStatesNeeded, 0);
                prop_assert!(info.valuesOfContinuousStatesChanged <= 1);
            }
            (s, None)
        }
        MeOp::EnterContinuousTimeMode => {
            let s = f.enter_continuous_time_mode();
            if s == OK {
                k.state = St::ContinuousTimeMode;
            }
            (s, Some(OK))
        }
        MeOp::CompletedIntegratorStep => {
            let (s, e, t) = f.completed_integrator_step();
            if s == OK {
                prop_assert_eq!((e, t), (0, 0));
            }
            (s, Some(OK))
        }
        MeOp::SetTime { offset } => {
            let t = k.time + offset;
            let valid = t.is_finite() && t >= k.event_time - 1e-12 * (1.0 + k.event_time.abs());
            let s = f.set_time(t);
            if s == OK {
                k.time = t;
                if k.state == St::EventMode {
                    k.event_time = t;
                }
            }
            (s, Some(if valid { OK } else { ERROR }))
        }
        MeOp::SetStates { scale, poison, n } => {
            // states near the current ones (or far off), possibly with a hostile element
            let (_, x) = f.get_states_n(nx());
            let mut x: Vec<f64> = x
                .iter()
                .map(|v| if v.is_nan() { 0.0 } else { v * scale })
                .collect();
            if let Some((i, bad)) = poison {
                x[*i] = *bad;
            }
            x.resize(*n, 0.0);
            let valid = *n == nx() && x.iter().all(|v| v.is_finite());
            (f.set_states(&x), Some(if valid { OK } else { ERROR }))
        }
        MeOp::GetDerivatives { n } => {
            let (s, dx) = f.get_derivatives_n(*n);
            if s == OK {
                prop_assert!(dx.iter().all(|d| d.is_finite()), "{dx:?}");
            }
            (s, sized(*n, nx(), DISCARD))
        }
        MeOp::GetIndicators { n } => {
            let (s, z) = f.get_indicators_n(*n);
            if s == OK {
                prop_assert!(z.iter().all(|d| d.is_finite()), "{z:?}");
            }
            (s, sized(*n, nz(), DISCARD))
        }
        MeOp::GetStates { n } => {
            let (s, x) = f.get_states_n(*n);
            if s == OK {
                prop_assert!(x.iter().all(|d| d.is_finite()), "{x:?}");
            }
            (s, sized(*n, nx(), OK))
        }
        MeOp::GetNominals { n } => {
            let (s, x) = f.get_nominals_n(*n);
            if s == OK {
                prop_assert!(x.iter().all(|d| d.is_finite() && *d > 0.0), "{x:?}");
            }
            (s, sized(*n, nx(), OK))
        }
    };
    prop_assert!(
        [OK, DISCARD, ERROR].contains(&status),
        "{op:?}: status {status}"
    );
    if !is_allowed {
        prop_assert_eq!(status, ERROR, "{:?} in {:?} must be refused", op, k.state);
    } else {
        match expect {
            // derivatives and indicators of hostile states may be discarded
            Some(DISCARD) => prop_assert!(
                status == OK || status == DISCARD,
                "{:?} in {:?}: {} {:?}",
                op,
                k.state,
                status,
                f.new_messages()
            ),
            Some(e) => prop_assert_eq!(
                status,
                e,
                "{:?} in {:?}: {:?}",
                op,
                k.state,
                f.new_messages()
            ),
            None if status == ERROR => {
                let (_, msg) = f.last_message();
                match op {
                    MeOp::NewDiscreteStates => {
                        // a failed event iteration (e.g. at hostile states): state error
                        prop_assert!(msg.contains("the model failed"), "{op:?}: {msg}");
                        k.state = St::Error;
                    }
                    MeOp::Common(Op::Exit) => prop_assert!(
                        msg.contains("the model cannot be initialized"),
                        "{op:?}: {msg}"
                    ),
                    // the trial model of parameters that do not go together
                    _ => prop_assert!(msg.contains("cannot be computed"), "{op:?}: {msg}"),
                }
                return Ok(());
            }
            None => {}
        }
    }
    let named = if matches!(op, MeOp::Common(Op::RoundTrip { .. })) {
        "FMUstate"
    } else {
        function
    };
    refusal_named(f, status, named, op, &k.state)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn random_model_exchange_sequences_follow_the_standard(ops in proptest::collection::vec(me_op(), 1..60)) {
        let reference = me_reference().clone();
        let mut f = Fmu::new_me("random-me", false);
        let mut known = MeKnown { state: St::Instantiated, time: 0.0, event_time: 0.0 };
        let mut saved = Vec::new();
        for op in &ops {
            apply_me(&mut f, op, &mut known, &mut saved)?;
        }
        prop_assert_eq!(f.reset(), OK);
        prop_assert_eq!(clean_me_run(&f), reference);
    }
}

/// Cases the random search found: before initialization a breaking force below the preload
/// (each value within its own range) makes what needs the model impossible (an input
/// derivative, the calculated values); the calls say so, and the instance goes on once the
/// parameter is mended.
#[test]
fn an_inconsistent_parameter_in_initialization_mode_is_reported_and_mended() {
    let mut f = Fmu::new("random-regression", false);
    let mut known = Known {
        state: St::Instantiated,
        time: 0.0,
        stop: None,
    };
    let mut saved = Vec::new();
    let ops = [
        Op::SetReal {
            vr: vr::ROPE_BREAKING_FORCE,
            x: 15.61916571112219,
        },
        Op::SetInputDerivative {
            vr: vr::EXTERNAL_FORCE,
            order: 1,
            x: 0.0,
        },
        Op::Enter,
        Op::SetReal {
            vr: vr::ROPE_BREAKING_FORCE,
            x: 3.5588929598057826,
        },
        Op::GetReal {
            vr: vr::ABSORBER_BRAKING_FORCE,
        },
    ];
    for op in &ops {
        apply(&mut f, op, &mut known, &mut saved).unwrap();
    }
    assert_eq!(f.get_reals(&[vr::ABSORBER_BRAKING_FORCE]).0, ERROR);
    let (status, msg) = f.last_message();
    assert!(msg.contains("rope.breakingForce"), "{status:?}: {msg}");
    assert_eq!(f.set_reals(&[vr::ROPE_BREAKING_FORCE], &[200e3]), OK);
    assert_eq!(f.get_reals(&[vr::ABSORBER_BRAKING_FORCE]).0, OK);
    assert_eq!(f.exit(), OK);
}
