//! Property test of the FMI 3.0 C ABI: random sequences of fmi3 calls with random and hostile
//! arguments (NaN, infinities, out of range, wrong or unknown value references, wrong array
//! lengths, NULL where the shell accepts it, stale and foreign FMU-state handles, corrupted
//! serialized states) on a Co-Simulation instance (with and without Event Mode and early
//! return) and on a Model Exchange instance.
//!
//! Oracle, after every call: the status is fmi3OK or fmi3Error (never fmi3Fatal, never a
//! crash); every fmi3Error comes with a logged error message that names the function; the
//! state, read back from the instance's serialized FMU state, is the one tracked here from
//! the state machine (tests/common/standard3.rs: a refused call leaves it unchanged, a
//! successful one takes the standard's transition; a failed step or event iteration may put
//! the instance into the layer's error state, saying so). After the sequence: fmi3Reset
//! brings the instance back to Instantiated and a full default run on it succeeds and gives
//! the result of a fresh instance bit for bit (Co-Simulation: 0 to 10 s; Model Exchange: a
//! fixed-step explicit Euler loop over 1 s).

mod common;

use common::fmi3::{lib3, nx, nz, time_vr, vr, Fmu3, Kind, ERROR, OK};
use common::standard3::S3;
use proptest::prelude::*;
use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

#[derive(Clone, Debug)]
enum Op {
    EnterInit {
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    ExitInit,
    EnterEventMode,
    EnterStepMode,
    EnterContinuousTimeMode,
    Terminate,
    Reset,
    Update {
        null_out: bool,
    },
    Step {
        offset: f64,
        h: f64,
        null_out: bool,
    },
    SetF64 {
        vr: u32,
        x: f64,
        extra_len: bool,
    },
    GetF64 {
        vr: u32,
        null_values: bool,
    },
    SetI32 {
        vr: u32,
        x: i32,
    },
    GetI32 {
        vr: u32,
    },
    SetBool {
        vr: u32,
        x: bool,
    },
    GetBool {
        vr: u32,
    },
    /// A get or set of a type without variables (0: GetFloat32, 1: SetInt8, 2: GetUInt64,
    /// 3: SetString), with no or one value reference.
    Absent {
        which: u8,
        vr: Option<u32>,
    },
    /// Clocks, configuration mode, derivatives, evaluateDiscreteStates, model partitions.
    NotProvided {
        which: u8,
    },
    OutputDerivative {
        vr: u32,
        order: i32,
    },
    Dependencies {
        vr: u32,
        n_delta: i8,
        null_n: bool,
    },
    DebugLogging {
        on: bool,
        categories: Vec<u8>,
    },
    Save,
    Restore {
        k: usize,
    },
    Free {
        k: usize,
    },
    /// Serialize saved state `k`, optionally corrupt byte `at`, deserialize, restore.
    Roundtrip {
        k: usize,
        corrupt: Option<usize>,
    },
    /// A handle that was never issued.
    ForeignHandle {
        h: usize,
    },
    SetTime {
        dt: f64,
    },
    SetStates {
        scale: f64,
        n_delta: i8,
    },
    /// 0 states, 1 derivatives, 2 event indicators, 3 nominals; NULL array when `null`.
    GetVector {
        which: u8,
        n_delta: i8,
        null: bool,
    },
    Completed {
        null_out: bool,
    },
    Number {
        states: bool,
        null: bool,
    },
}

fn hostile_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(1.0),
        2 => -1.0e3..1.0e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1.0e12),
        1 => Just(-0.0),
    ]
}

fn any_vr() -> impl Strategy<Value = u32> {
    prop_oneof![
        3 => Just(vr::EXTERNAL_FORCE),
        1 => Just(vr::TRAMCAR_MASS),
        1 => Just(vr::ABSORBER_COUNT),
        1 => Just(vr::BRAKING_DISTANCE),
        1 => Just(vr::TRAMCAR_POSITION),
        1 => Just(vr::ARRESTED),
        1 => Just(vr::ESTIMATED_BRAKING_DISTANCE),
        1 => Just(time_vr()),
        1 => Just(time_vr() + 1),
        1 => Just(time_vr() + nz() as u32 + 1),
        1 => Just(u32::MAX),
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(0.01),
        2 => Just(0.1),
        1 => Just(1.0),
        1 => Just(0.0),
        1 => Just(-0.1),
        1 => Just(f64::NAN),
        1 => Just(1.0e-300),
        1 => Just(100.0),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (
            prop_oneof![3 => Just(None), 1 => hostile_f64().prop_map(Some)],
            prop_oneof![4 => Just(0.0), 1 => hostile_f64()],
            prop_oneof![
                3 => Just(Some(10.0)),
                1 => Just(None),
                1 => hostile_f64().prop_map(Some)
            ],
        )
            .prop_map(|(tolerance, start, stop)| Op::EnterInit { tolerance, start, stop }),
        3 => Just(Op::ExitInit),
        2 => Just(Op::EnterEventMode),
        2 => Just(Op::EnterStepMode),
        2 => Just(Op::EnterContinuousTimeMode),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        2 => prop_oneof![3 => Just(false), 1 => Just(true)].prop_map(|null_out| Op::Update { null_out }),
        6 => (
            prop_oneof![6 => Just(0.0), 1 => hostile_f64()],
            step_size(),
            prop_oneof![6 => Just(false), 1 => Just(true)],
        )
            .prop_map(|(offset, h, null_out)| Op::Step { offset, h, null_out }),
        3 => (any_vr(), hostile_f64(), prop_oneof![5 => Just(false), 1 => Just(true)])
            .prop_map(|(vr, x, extra_len)| Op::SetF64 { vr, x, extra_len }),
        2 => (any_vr(), prop_oneof![5 => Just(false), 1 => Just(true)])
            .prop_map(|(vr, null_values)| Op::GetF64 { vr, null_values }),
        1 => (any_vr(), -3..200i32).prop_map(|(vr, x)| Op::SetI32 { vr, x }),
        1 => any_vr().prop_map(|vr| Op::GetI32 { vr }),
        1 => (any_vr(), any::<bool>()).prop_map(|(vr, x)| Op::SetBool { vr, x }),
        1 => any_vr().prop_map(|vr| Op::GetBool { vr }),
        1 => (0..4u8, prop_oneof![Just(None), any_vr().prop_map(Some)])
            .prop_map(|(which, vr)| Op::Absent { which, vr }),
        1 => (0..6u8).prop_map(|which| Op::NotProvided { which }),
        1 => (any_vr(), -1..4i32).prop_map(|(vr, order)| Op::OutputDerivative { vr, order }),
        1 => (any_vr(), -1..2i8, prop_oneof![5 => Just(false), 1 => Just(true)])
            .prop_map(|(vr, n_delta, null_n)| Op::Dependencies { vr, n_delta, null_n }),
        1 => (any::<bool>(), prop::collection::vec(0..6u8, 0..3))
            .prop_map(|(on, categories)| Op::DebugLogging { on, categories }),
        3 => Just(Op::Save),
        3 => (0..4usize).prop_map(|k| Op::Restore { k }),
        1 => (0..4usize).prop_map(|k| Op::Free { k }),
        1 => (0..4usize, prop_oneof![3 => Just(None), 1 => (0..2000usize).prop_map(Some)])
            .prop_map(|(k, corrupt)| Op::Roundtrip { k, corrupt }),
        1 => any::<usize>().prop_map(|h| Op::ForeignHandle { h }),
        3 => prop_oneof![4 => Just(0.001), 1 => Just(0.0), 1 => hostile_f64()]
            .prop_map(|dt| Op::SetTime { dt }),
        2 => (prop_oneof![4 => Just(1.0), 1 => hostile_f64()], -1..2i8)
            .prop_map(|(scale, n_delta)| Op::SetStates { scale, n_delta }),
        3 => (0..4u8, prop_oneof![4 => Just(0i8), 1 => -1..2i8], prop_oneof![6 => Just(false), 1 => Just(true)])
            .prop_map(|(which, n_delta, null)| Op::GetVector { which, n_delta, null }),
        2 => prop_oneof![4 => Just(false), 1 => Just(true)].prop_map(|null_out| Op::Completed { null_out }),
        1 => (any::<bool>(), prop_oneof![4 => Just(false), 1 => Just(true)])
            .prop_map(|(states, null)| Op::Number { states, null }),
    ]
}

/// The function an op calls (for the message check).
fn function_of(op: &Op) -> &'static str {
    match op {
        Op::EnterInit { .. } => "fmi3EnterInitializationMode",
        Op::ExitInit => "fmi3ExitInitializationMode",
        Op::EnterEventMode => "fmi3EnterEventMode",
        Op::EnterStepMode => "fmi3EnterStepMode",
        Op::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
        Op::Terminate => "fmi3Terminate",
        Op::Reset => "fmi3Reset",
        Op::Update { .. } => "fmi3UpdateDiscreteStates",
        Op::Step { .. } => "fmi3DoStep",
        Op::SetF64 { .. } => "fmi3SetFloat64",
        Op::GetF64 { .. } => "fmi3GetFloat64",
        Op::SetI32 { .. } => "fmi3SetInt32",
        Op::GetI32 { .. } => "fmi3GetInt32",
        Op::SetBool { .. } => "fmi3SetBoolean",
        Op::GetBool { .. } => "fmi3GetBoolean",
        Op::Absent { which, .. } => [
            "fmi3GetFloat32",
            "fmi3SetInt8",
            "fmi3GetUInt64",
            "fmi3SetString",
        ][*which as usize],
        Op::NotProvided { which } => [
            "fmi3GetClock",
            "fmi3SetIntervalDecimal",
            "fmi3EnterConfigurationMode",
            "fmi3GetDirectionalDerivative",
            "fmi3EvaluateDiscreteStates",
            "fmi3ActivateModelPartition",
        ][*which as usize],
        Op::OutputDerivative { .. } => "fmi3GetOutputDerivatives",
        Op::Dependencies { .. } => "fmi3GetNumberOfVariableDependencies",
        Op::DebugLogging { .. } => "fmi3SetDebugLogging",
        Op::Save => "fmi3GetFMUState",
        Op::Restore { .. } => "fmi3SetFMUState",
        Op::Free { .. } => "fmi3FreeFMUState",
        Op::Roundtrip { .. } => "FMUState",
        Op::ForeignHandle { .. } => "fmi3SetFMUState",
        Op::SetTime { .. } => "fmi3SetTime",
        Op::SetStates { .. } => "fmi3SetContinuousStates",
        Op::GetVector { which, .. } => [
            "fmi3GetContinuousStates",
            "fmi3GetContinuousStateDerivatives",
            "fmi3GetEventIndicators",
            "fmi3GetNominalsOfContinuousStates",
        ][*which as usize],
        Op::Completed { .. } => "fmi3CompletedIntegratorStep",
        Op::Number { states: true, .. } => "fmi3GetNumberOfContinuousStates",
        Op::Number { states: false, .. } => "fmi3GetNumberOfEventIndicators",
    }
}

/// The tracked model of the instance: its state, time and saved FMU states.
struct Tracked {
    state: S3,
    time: f64,
    /// (handle, state and time when it was taken); freed handles stay, to be refused.
    saved: Vec<(usize, S3, f64, bool)>,
}

const CATEGORIES: [&str; 6] = [
    "logEvents",
    "logCalls",
    "logStatusError",
    "logStatusWarning",
    "noSuchCategory",
    "",
];

/// Run `op`; returns (status, the new state and time if the call succeeded).
fn apply(f: &Fmu3, t: &mut Tracked, op: &Op) -> (u32, Option<(S3, f64)>) {
    let l = lib3();
    let c = f.c;
    let same = Some((t.state, t.time));
    let ok_then = |s: u32, next: Option<(S3, f64)>| (s, if s == OK { next } else { None });
    // SAFETY: a live instance; every array passed has at least the length given with it
    // (wrong lengths are only ever shorter than the buffer); NULL only where the shell maps it
    // to a refusal.
    unsafe {
        match op {
            Op::EnterInit {
                tolerance,
                start,
                stop,
            } => ok_then(
                f.enter_init(*tolerance, *start, *stop),
                Some((S3::InitializationMode, *start)),
            ),
            Op::ExitInit => {
                let next = if f.kind == Kind::Me || f.kind.event_mode_used() {
                    S3::EventMode
                } else {
                    S3::StepMode
                };
                ok_then(f.exit_init(), Some((next, t.time)))
            }
            Op::EnterEventMode => ok_then(f.enter_event_mode(), Some((S3::EventMode, t.time))),
            Op::EnterStepMode => ok_then(f.enter_step_mode(), Some((S3::StepMode, t.time))),
            Op::EnterContinuousTimeMode => ok_then(
                f.enter_continuous_time_mode(),
                Some((S3::ContinuousTimeMode, t.time)),
            ),
            Op::Terminate => ok_then(f.terminate(), Some((S3::Terminated, t.time))),
            Op::Reset => ok_then(f.reset(), Some((S3::Instantiated, 0.0))),
            Op::Update { null_out } => {
                let s = if *null_out {
                    l.fmi3UpdateDiscreteStates(
                        c,
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                    )
                } else {
                    f.update_discrete_states().status
                };
                ok_then(s, same)
            }
            Op::Step {
                offset,
                h,
                null_out,
            } => {
                let t0 = t.time + offset;
                if *null_out {
                    let s = l.fmi3DoStep(
                        c,
                        t0,
                        *h,
                        false,
                        null_mut(),
                        null_mut(),
                        null_mut(),
                        null_mut(),
                    );
                    // without lastSuccessfulTime the new time is not known: must be refused
                    assert_ne!(s, OK, "fmi3DoStep with NULL outputs succeeded");
                    (s, None)
                } else {
                    let out = f.do_step(t0, *h);
                    ok_then(out.status, Some((t.state, out.last_successful_time)))
                }
            }
            Op::SetF64 { vr, x, extra_len } => {
                let n = if *extra_len { 0 } else { 1 };
                let s = l.fmi3SetFloat64(c, [*vr].as_ptr(), 1, [*x, *x].as_ptr(), n);
                ok_then(s, same)
            }
            Op::GetF64 { vr, null_values } => {
                let mut v = [0.0];
                let p = if *null_values {
                    null_mut()
                } else {
                    v.as_mut_ptr()
                };
                ok_then(l.fmi3GetFloat64(c, [*vr].as_ptr(), 1, p, 1), same)
            }
            Op::SetI32 { vr, x } => ok_then(f.set_i32(&[*vr], &[*x]), same),
            Op::GetI32 { vr } => ok_then(f.get_i32(&[*vr]).0, same),
            Op::SetBool { vr, x } => ok_then(f.set_bool(&[*vr], &[*x]), same),
            Op::GetBool { vr } => ok_then(f.get_bool(&[*vr]).0, same),
            Op::Absent { which, vr } => {
                let refs: Vec<u32> = vr.iter().copied().collect();
                let n = refs.len();
                let s = match which {
                    0 => {
                        let mut v = [0f32];
                        l.fmi3GetFloat32(c, refs.as_ptr(), n, v.as_mut_ptr(), n)
                    }
                    1 => l.fmi3SetInt8(c, refs.as_ptr(), n, [1i8].as_ptr(), n),
                    2 => {
                        let mut v = [0u64];
                        l.fmi3GetUInt64(c, refs.as_ptr(), n, v.as_mut_ptr(), n)
                    }
                    _ => {
                        let text = CString::new("x").unwrap();
                        l.fmi3SetString(c, refs.as_ptr(), n, [text.as_ptr()].as_ptr(), n)
                    }
                };
                ok_then(s, same)
            }
            Op::NotProvided { which } => {
                let one = [vr::EXTERNAL_FORCE];
                let s = match which {
                    0 => {
                        let mut v = [false];
                        l.fmi3GetClock(c, one.as_ptr(), 1, v.as_mut_ptr())
                    }
                    1 => l.fmi3SetIntervalDecimal(c, one.as_ptr(), 1, [0.5].as_ptr()),
                    2 => l.fmi3EnterConfigurationMode(c),
                    3 => {
                        let mut out = [0.0];
                        l.fmi3GetDirectionalDerivative(
                            c,
                            [vr::BRAKING_DISTANCE].as_ptr(),
                            1,
                            one.as_ptr(),
                            1,
                            [1.0].as_ptr(),
                            1,
                            out.as_mut_ptr(),
                            1,
                        )
                    }
                    4 => l.fmi3EvaluateDiscreteStates(c),
                    _ => l.fmi3ActivateModelPartition(c, 0, t.time),
                };
                assert_eq!(s, ERROR, "{op:?}: not provided by this FMU, yet accepted");
                (s, None)
            }
            Op::OutputDerivative { vr, order } => {
                let mut v = [0.0];
                let s = l.fmi3GetOutputDerivatives(
                    c,
                    [*vr].as_ptr(),
                    1,
                    [*order].as_ptr(),
                    v.as_mut_ptr(),
                    1,
                );
                ok_then(s, same)
            }
            Op::Dependencies {
                vr,
                n_delta,
                null_n,
            } => {
                let mut n = 0usize;
                let p = if *null_n {
                    null_mut()
                } else {
                    &mut n as *mut usize
                };
                let s = l.fmi3GetNumberOfVariableDependencies(c, *vr, p);
                if s != OK {
                    return (s, None);
                }
                let m = (n as isize + *n_delta as isize).max(0) as usize;
                let (mut a, mut b, mut d, mut k) = (
                    vec![0usize; m],
                    vec![0u32; m],
                    vec![0usize; m],
                    vec![0u32; m],
                );
                let s = l.fmi3GetVariableDependencies(
                    c,
                    *vr,
                    a.as_mut_ptr(),
                    b.as_mut_ptr(),
                    d.as_mut_ptr(),
                    k.as_mut_ptr(),
                    m,
                );
                if *n_delta == 0 {
                    assert_eq!(
                        s, OK,
                        "fmi3GetVariableDependencies after a successful count"
                    );
                }
                ok_then(s, same)
            }
            Op::DebugLogging { on, categories } => {
                let owned: Vec<CString> = categories
                    .iter()
                    .map(|i| CString::new(CATEGORIES[*i as usize]).unwrap())
                    .collect();
                let mut ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                // a NULL element when the empty name was drawn
                for (p, i) in ptrs.iter_mut().zip(categories) {
                    if *i == 5 {
                        *p = null();
                    }
                }
                let p = if ptrs.is_empty() {
                    null()
                } else {
                    ptrs.as_ptr()
                };
                let s = l.fmi3SetDebugLogging(c, *on, ptrs.len(), p);
                // keep logging on: the oracle reads the messages
                let _ = f.debug_logging(true, &[]);
                ok_then(s, same)
            }
            Op::Save => {
                let (s, h) = f.get_state();
                if s == OK {
                    t.saved.push((h as usize, t.state, t.time, true));
                }
                ok_then(s, same)
            }
            Op::Restore { k } => match t.saved.get(*k).copied() {
                Some((h, state, time, live)) => {
                    let s = f.set_state(h as *mut _);
                    if !live {
                        assert_eq!(s, ERROR, "a freed FMU state was restored");
                    }
                    ok_then(s, Some((state, time)))
                }
                None => (OK, same),
            },
            Op::Free { k } => match t.saved.get(*k).copied() {
                Some((h, state, time, live)) => {
                    let mut p = h as *mut std::ffi::c_void;
                    let s = f.free_state(&mut p);
                    if s == OK {
                        assert!(
                            p.is_null(),
                            "fmi3FreeFMUState did not set the handle to NULL"
                        );
                        t.saved[*k] = (h, state, time, false);
                    }
                    if !live {
                        assert_eq!(s, ERROR, "a freed FMU state was freed again");
                    }
                    (s, same)
                }
                None => (OK, same),
            },
            Op::Roundtrip { k, corrupt } => match t.saved.get(*k).copied() {
                Some((h, state, time, live)) => {
                    let (s, mut bytes) = f.serialize(h as *mut _);
                    if s != OK {
                        assert!(!live, "a live FMU state could not be serialized");
                        return (s, None);
                    }
                    let mut changed = false;
                    if let Some(at) = corrupt {
                        if *at < bytes.len() {
                            bytes[*at] ^= 0x5a;
                            changed = true;
                        }
                    }
                    let (s, st) = f.deserialize(&bytes);
                    if changed {
                        assert_eq!(s, ERROR, "a corrupted serialized state was accepted");
                        return (s, None);
                    }
                    assert_eq!(s, OK, "a serialized state could not be deserialized");
                    t.saved.push((st as usize, state, time, true));
                    (s, same)
                }
                None => (OK, same),
            },
            Op::ForeignHandle { h } => {
                let s = f.set_state(*h as *mut _);
                // a handle never issued by this instance (they are random per instance)
                if !t.saved.iter().any(|(k, ..)| k == h) {
                    assert_eq!(s, ERROR, "a foreign FMU-state handle was accepted");
                }
                (s, None)
            }
            Op::SetTime { dt } => {
                let to = t.time + dt;
                ok_then(f.set_time(to), Some((t.state, to)))
            }
            Op::SetStates { scale, n_delta } => {
                let n = (nx() as isize + *n_delta as isize).max(0) as usize;
                let (s0, x) = f.get_states_n(nx());
                let x: Vec<f64> = if s0 == OK {
                    x.iter().map(|v| v * scale).collect()
                } else {
                    vec![*scale; nx()]
                };
                let mut buf = x.clone();
                buf.resize(n.max(nx()), 0.0);
                let s = l.fmi3SetContinuousStates(c, buf.as_ptr(), n);
                ok_then(s, same)
            }
            Op::GetVector {
                which,
                n_delta,
                null,
            } => {
                let base = if *which == 2 { nz() } else { nx() };
                let n = (base as isize + *n_delta as isize).max(0) as usize;
                let mut buf = vec![0.0; n.max(1)];
                let p = if *null { null_mut() } else { buf.as_mut_ptr() };
                let s = match which {
                    0 => l.fmi3GetContinuousStates(c, p, n),
                    1 => l.fmi3GetContinuousStateDerivatives(c, p, n),
                    2 => l.fmi3GetEventIndicators(c, p, n),
                    _ => l.fmi3GetNominalsOfContinuousStates(c, p, n),
                };
                ok_then(s, same)
            }
            Op::Completed { null_out } => {
                let s = if *null_out {
                    l.fmi3CompletedIntegratorStep(c, false, null_mut(), null_mut())
                } else {
                    f.completed_integrator_step().0
                };
                ok_then(s, same)
            }
            Op::Number { states, null } => {
                let mut n = 0usize;
                let p = if *null {
                    null_mut()
                } else {
                    &mut n as *mut usize
                };
                let s = if *states {
                    l.fmi3GetNumberOfContinuousStates(c, p)
                } else {
                    l.fmi3GetNumberOfEventIndicators(c, p)
                };
                if s == OK {
                    assert_eq!(n, if *states { nx() } else { nz() });
                }
                ok_then(s, same)
            }
        }
    }
}

/// A full default run on `f` (which must be in Instantiated): Co-Simulation 0 to 10 s in
/// steps of 0.5 s (with early return: to each event, with Event Mode: through it),
/// Model Exchange an explicit Euler loop with h = 1 ms over 1 s. Returns the final outputs.
fn default_run(f: &Fmu3) -> Vec<u64> {
    let ok = |s: u32, what: &str| assert_eq!(s, OK, "default run: {what}");
    ok(f.enter_default(), "fmi3EnterInitializationMode");
    ok(f.exit_init(), "fmi3ExitInitializationMode");
    if f.kind.is_me() {
        ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
        ok(
            f.enter_continuous_time_mode(),
            "fmi3EnterContinuousTimeMode",
        );
        let h = 1.0e-3;
        let (s, mut x) = f.get_states_n(nx());
        ok(s, "fmi3GetContinuousStates");
        let (s, mut z) = f.get_indicators_n(nz());
        ok(s, "fmi3GetEventIndicators");
        for k in 1..=1000 {
            let (s, dx) = f.get_derivatives_n(nx());
            ok(s, "fmi3GetContinuousStateDerivatives");
            for (xi, di) in x.iter_mut().zip(&dx) {
                *xi += h * di;
            }
            ok(f.set_time(k as f64 * h), "fmi3SetTime");
            ok(f.set_states(&x), "fmi3SetContinuousStates");
            let (s, z_new) = f.get_indicators_n(nz());
            ok(s, "fmi3GetEventIndicators");
            let (s, step_event, terminate) = f.completed_integrator_step();
            ok(s, "fmi3CompletedIntegratorStep");
            assert!(!terminate);
            let crossed = z.iter().zip(&z_new).any(|(a, b)| (*a > 0.0) != (*b > 0.0));
            z = z_new;
            if crossed || step_event {
                ok(f.enter_event_mode(), "fmi3EnterEventMode");
                ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
                ok(
                    f.enter_continuous_time_mode(),
                    "fmi3EnterContinuousTimeMode",
                );
                let (s, xs) = f.get_states_n(nx());
                ok(s, "fmi3GetContinuousStates");
                x = xs;
                let (s, zs) = f.get_indicators_n(nz());
                ok(s, "fmi3GetEventIndicators");
                z = zs;
            }
        }
    } else {
        if f.kind.event_mode_used() {
            ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
            ok(f.enter_step_mode(), "fmi3EnterStepMode");
        }
        let stop = 10.0;
        let mut t = 0.0;
        let mut n = 0;
        while t < stop - 1e-9 {
            let out = f.do_step(t, (stop - t).min(0.5));
            ok(out.status, "fmi3DoStep");
            assert!(out.last_successful_time > t || out.early_return);
            t = out.last_successful_time;
            if out.event_handling_needed {
                ok(f.enter_event_mode(), "fmi3EnterEventMode");
                ok(f.event_iteration(), "fmi3UpdateDiscreteStates");
                ok(f.enter_step_mode(), "fmi3EnterStepMode");
            }
            n += 1;
            assert!(n < 10_000, "the default run does not advance");
        }
    }
    let outputs = [
        vr::BRAKING_DISTANCE,
        vr::PEAK_ROPE_FORCE,
        vr::TRAMCAR_POSITION,
        vr::TRAMCAR_VELOCITY,
        vr::ABSORBER_ABSORBED_ENERGY,
        time_vr(),
    ];
    let (s, v) = f.get_f64(&outputs);
    ok(s, "fmi3GetFloat64");
    v.iter().map(|x| x.to_bits()).collect()
}

/// The default run of a fresh instance of each kind.
fn reference(kind: Kind) -> &'static Vec<u64> {
    static REF: OnceLock<Vec<(Kind, Vec<u64>)>> = OnceLock::new();
    let all = REF.get_or_init(|| {
        [Kind::CS, Kind::CS_EVENT_EARLY, Kind::CS_EARLY, Kind::Me]
            .iter()
            .map(|k| (*k, default_run(&Fmu3::new(*k))))
            .collect()
    });
    &all.iter().find(|(k, _)| *k == kind).expect("a reference").1
}

fn run_sequence(kind: Kind, ops: &[Op]) {
    let mut f = Fmu3::new(kind);
    let mut t = Tracked {
        state: S3::Instantiated,
        time: 0.0,
        saved: Vec::new(),
    };
    f.new_messages();
    for (i, op) in ops.iter().enumerate() {
        let context = format!("op {i} {op:?} in {:?} ({kind:?})", t.state);
        let (status, next) = apply(&f, &mut t, op);
        assert!(
            status == OK || status == ERROR,
            "{context}: status {status}, {:?}",
            f.new_messages()
        );
        let errors = f.new_errors();
        let function = function_of(op);
        if status == ERROR {
            assert!(
                !errors.is_empty(),
                "{context}: fmi3Error without an error message"
            );
            assert!(
                errors.iter().any(|m| m.contains(function)),
                "{context}: no error message names {function}: {errors:?}"
            );
        }
        let actual = S3::from_code(f.state_code())
            .unwrap_or_else(|| panic!("{context}: a state this FMU should never be in"));
        match next {
            Some((state, time)) if status == OK => {
                t.state = state;
                t.time = time;
            }
            _ => {
                // refused: unchanged, unless a failed step or event iteration says it put
                // the instance into the error state
                if actual == S3::Error && actual != t.state {
                    assert!(
                        errors.iter().any(|m| m.contains("state error")),
                        "{context}: in the error state without saying so: {errors:?}"
                    );
                    t.state = S3::Error;
                }
            }
        }
        assert_eq!(
            actual, t.state,
            "{context}: the instance is in another state than the state machine says ({errors:?})"
        );
    }
    assert_eq!(f.reset(), OK, "fmi3Reset after the sequence");
    assert_eq!(f.state_code(), S3::Instantiated.code());
    assert_eq!(
        &default_run(&f),
        reference(kind),
        "{kind:?}: the default run after fmi3Reset differs from a fresh instance's"
    );
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::CS),
        Just(Kind::CS_EVENT_EARLY),
        Just(Kind::CS_EARLY),
        Just(Kind::Me),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_fmi3_call_sequences_keep_the_instance_usable(
        kind in kind(),
        ops in prop::collection::vec(op(), 1..60),
    ) {
        run_sequence(kind, &ops);
    }
}

// The same oracle on sequences that follow the happy path more often (long runs of steps
// and Model Exchange integration with a few hostile calls in between).
proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mostly_valid_sequences_keep_the_instance_usable(
        kind in kind(),
        hostile in prop::collection::vec(op(), 0..20),
        seed in any::<u64>(),
    ) {
        let mut ops = vec![
            Op::EnterInit { tolerance: None, start: 0.0, stop: Some(10.0) },
            Op::ExitInit,
            Op::Update { null_out: false },
            Op::EnterStepMode,
            Op::EnterContinuousTimeMode,
        ];
        let mut k = seed;
        for h in hostile {
            for _ in 0..(k % 4) {
                ops.push(Op::Step { offset: 0.0, h: 0.1, null_out: false });
                ops.push(Op::SetTime { dt: 0.001 });
                ops.push(Op::GetVector { which: 1, n_delta: 0, null: false });
            }
            k = k.rotate_left(7) ^ 0x9e37_79b9_7f4a_7c15;
            ops.push(h);
        }
        run_sequence(kind, &ops);
    }
}
