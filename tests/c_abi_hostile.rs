//! Regression tests of issue 20 (what a coverage-guided fuzzer found), through the C ABI of
//! the built library: hostile counts refused inside the guard, steps at rest of any length,
//! the work of one call bounded, non-finite Model Exchange values refused, and serialized
//! states no run could produce refused with a message (every numeric field of the states at
//! every event of the default run and of a run-up, set to NaN, inf, -1e300 and 1e300).

mod common;

use common::fmi3::{lib3, Fmu3, Kind};
use common::*;
use std::time::{Duration, Instant};
use tramcar_brake::generated::vr;
use tramcar_brake::physics::Arrest;
use tramcar_brake::variables::VARIABLES;

/// A generous bound for a call that must return (a debug build; the figures are in
/// BENCHMARKS.md): it catches a hang, it does not measure speed.
const RETURNS_WITHIN: Duration = Duration::from_secs(30);

fn initialized_without_stop(prefix: &str) -> Fmu {
    let f = Fmu::new(prefix, true);
    assert_eq!(f.setup(None, 0.0, None), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    f
}

fn outputs_finite(values: &[f64]) -> bool {
    values.iter().all(|x| x.is_finite())
}

/// The Reals a step computes (outputs and locals).
fn computed() -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| v.is_computed_real())
        .map(|v| v.vr)
        .collect()
}

#[test]
fn fmi3_variable_dependencies_with_a_count_beyond_the_fmus_own_is_refused_with_a_message() {
    let mut f = Fmu3::new(Kind::CS);
    // the unknown with the most dependencies (their lists are exact, and many are empty;
    // a variable that is no unknown of the ModelStructure is refused, and skipped here)
    let (dependent, n) = VARIABLES
        .iter()
        .filter_map(|v| {
            let mut n = 0usize;
            // SAFETY: a live instance, a writable count.
            let s = unsafe { lib3().fmi3GetNumberOfVariableDependencies(f.c, v.vr, &mut n) };
            (s == OK).then_some((v.vr, n))
        })
        .max_by_key(|&(_, n)| n)
        .expect("the FMU has unknowns");
    f.new_errors();
    assert!(n > 0, "no variable of the FMI 3.0 CS FMU has a dependency");
    for bad in [
        usize::MAX,
        usize::MAX / 8,
        isize::MAX as usize,
        n + 1,
        n - 1,
    ] {
        // real arrays of the count where a master could have them, else small ones: the FMU
        // must refuse the count before it touches them
        let len = if bad <= n + 1 { bad } else { 4 };
        let (s, _) = variable_dependencies(&f, dependent, len, bad);
        assert_eq!(s, ERROR, "nDependencies = {bad}");
        let errors = f.new_errors();
        assert!(
            errors.iter().any(|m| m.contains("nDependencies")),
            "{errors:?}"
        );
    }
    // the instance is still usable, and the FMU's own count works
    let (s, ind) = variable_dependencies(&f, dependent, n, n);
    assert_eq!(s, OK);
    assert!(ind.iter().all(|&v| (v as usize) < VARIABLES.len()));
}

/// `fmi3GetVariableDependencies` of `dependent` with four arrays of `len` elements each and
/// the count `count`: the status and the independents' value references.
fn variable_dependencies(f: &Fmu3, dependent: u32, len: usize, count: usize) -> (u32, Vec<u32>) {
    let (mut di, mut ind, mut ii, mut k) = (
        vec![0usize; len],
        vec![0u32; len],
        vec![0usize; len],
        vec![0u32; len],
    );
    // SAFETY: a live instance and four writable arrays of `len` elements; a `count` beyond
    // them is what the FMU must refuse before it writes (the tests' hostile counts).
    let s = unsafe {
        lib3().fmi3GetVariableDependencies(
            f.c,
            dependent,
            di.as_mut_ptr(),
            ind.as_mut_ptr(),
            ii.as_mut_ptr(),
            k.as_mut_ptr(),
            count,
        )
    };
    (s, ind)
}

#[test]
fn absurd_counts_with_non_null_arrays_are_refused_before_anything_is_read() {
    let mut f = initialized_without_stop("hostile-counts");
    let vrs = [0u32; 4];
    let mut out = [0.0f64; 4];
    for n in [
        usize::MAX / 8,
        fmi_layer::ffi::MAX_ELEMENTS + 1,
        isize::MAX as usize / 8,
    ] {
        // SAFETY: the FMU must refuse n before it builds a slice of it.
        let s = unsafe { lib().fmi2GetReal(f.c, vrs.as_ptr(), n, out.as_mut_ptr()) };
        f.assert_refused(s, &["nvr"]);
    }
    let bytes = [0i8; 64];
    let mut state: *mut std::ffi::c_void = std::ptr::null_mut();
    // SAFETY: as above, for a serialized state of 2^21 bytes claimed over 64.
    let s = unsafe { lib().fmi2DeSerializeFMUstate(f.c, bytes.as_ptr(), 1 << 21, &mut state) };
    f.assert_refused(s, &["serializedState"]);
    assert_eq!(f.step(0.0, 0.1), OK, "the instance is still usable");
}

#[test]
fn fmi2_steps_at_rest_of_1e12_and_1e300_seconds_return() {
    for h in [1e8, 1e12, 1e300] {
        let f = initialized_without_stop("rest2");
        let start = Instant::now();
        assert_eq!(f.step(0.0, h), OK, "fmi2DoStep(0, {h})");
        assert!(
            start.elapsed() < RETURNS_WITHIN,
            "{h}: {:?}",
            start.elapsed()
        );
        assert!(f.boolean(vr::ARRESTED));
        let (s, values) = f.get_reals(&computed());
        assert_eq!(s, OK);
        assert!(outputs_finite(&values), "{values:?}");
        // and on from there: the run is at rest, its state the one at the end of the arrest
        assert_eq!(f.step(h, h), OK, "fmi2DoStep({h}, {h})");
        assert_eq!(f.real(vr::TRAMCAR_VELOCITY), 0.0);
    }
}

#[test]
fn fmi3_steps_at_rest_of_1e12_and_1e300_seconds_return() {
    for kind in [Kind::CS, Kind::CS_EARLY] {
        for h in [1e12, 1e300] {
            let f = Fmu3::new(kind);
            assert_eq!(f.enter_init(None, 0.0, None), OK);
            assert_eq!(f.exit_init(), OK);
            let start = Instant::now();
            let mut t = 0.0;
            // early return stops at the milestones (impact, arrest): at most a few calls
            for _ in 0..10 {
                let out = f.do_step(t, 0.0 + h - t);
                assert_eq!(out.status, OK, "fmi3DoStep({t}, {h})");
                t = out.last_successful_time;
                if !out.early_return {
                    break;
                }
            }
            assert_eq!(t, h);
            assert!(
                start.elapsed() < RETURNS_WITHIN,
                "{h}: {:?}",
                start.elapsed()
            );
            let (s, values) = f.get_f64(&computed());
            assert_eq!(s, OK);
            assert!(outputs_finite(&values), "{values:?}");
        }
    }
}

#[test]
fn a_call_that_needs_too_many_internal_steps_is_refused_not_hung() {
    let mut f = initialized_without_stop("budget");
    // a force ramp of 1e-9 N/s on the car at rest: it would release the car after ~1e12 s
    // of 10 s steps
    assert_eq!(f.step(0.0, 10.0), OK);
    assert!(f.boolean(vr::ARRESTED));
    assert_eq!(
        f.set_input_derivatives(&[vr::EXTERNAL_FORCE], &[1], &[1e-9]),
        OK
    );
    let start = Instant::now();
    let s = f.step(10.0, 1e12);
    assert!(start.elapsed() < RETURNS_WITHIN, "{:?}", start.elapsed());
    f.assert_refused(s, &["integrator steps in one call"]);
    // the values and time are those before the step; a restored state recovers
    assert_eq!(f.reset(), OK);
}

#[test]
fn model_exchange_values_that_cannot_be_computed_finitely_are_not_returned_with_ok() {
    let mut f = Fmu::continuous("me-inf");
    assert_eq!(f.set_time(1e300), OK);
    // the states pushed by +-1e308 (finite, as fmi2SetContinuousStates requires): the rope's
    // damping power, force times speed, overflows
    let x: Vec<f64> = f
        .states()
        .iter()
        .enumerate()
        .map(|(i, x)| if i % 2 == 0 { x + 1e308 } else { x - 1e308 })
        .collect();
    assert_eq!(f.set_states(&x), OK);
    let (s, v) = f.get_reals(&[vr::ENERGY_ROPE_DAMPING_POWER]);
    assert!(s == DISCARD || s == ERROR, "status {s} with {v:?}");
    let m = f.last_message().1;
    assert!(
        m.contains("is not a finite number") && m.contains("the model cannot compute it"),
        "{m}"
    );
    // every computed value is either refused or finite
    for v in computed() {
        let (s, x) = f.get_reals(&[v]);
        assert!(s != OK || x[0].is_finite(), "vr {v}: {x:?} with OK");
    }
}

// ---------------------------------------------------------------- serialized states

/// Where the fields of a serialized FMI 2.0 state are (fmi-layer/src/serialize.rs).
struct Layout {
    /// Offsets of the 8-byte numbers of the wrapper: time, start time, event time, tolerance,
    /// stop time, the Real values, the model's start time and input slope.
    wrapper: Vec<usize>,
    /// Offset of the physics run's bytes, and its numeric fields (relative).
    physics: Option<(usize, Vec<usize>)>,
    /// The value reference and offset of each Real value.
    reals: Vec<(u32, usize)>,
}

fn layout(buf: &[u8]) -> Layout {
    let u32_at = |at: usize| u32::from_le_bytes(buf[at..at + 4].try_into().unwrap()) as usize;
    let guid_len = u32_at(28);
    let mut at = 32 + guid_len + 2; // state, interface
    let mut wrapper = vec![at, at + 8, at + 16];
    at += 24;
    wrapper.extend([at + 1, at + 10]); // tolerance and stop time values
    at += 18 + 1; // the two options, the Model Exchange flags
    let n = u32_at(at);
    at += 4;
    let mut reals = vec![];
    for (k, def) in VARIABLES.iter().enumerate().take(n) {
        if def.ty == model_description::VarType::Real {
            wrapper.push(at + 9 * k + 1);
            reals.push((def.vr, at + 9 * k + 1));
        }
    }
    at += 9 * n;
    let nd = u32_at(at);
    at += 4 + 16 * nd;
    let physics = (buf[at] == 1).then(|| {
        let model = at + 1 + 8;
        wrapper.extend([model, model + 8]);
        let run = Arrest::from_bytes(&buf[model + 16..]).expect("a state of a real run");
        (model + 16, run.numeric_fields())
    });
    Layout {
        wrapper,
        physics,
        reals,
    }
}

/// Outputs and locals are the model's: a state whose stored values are finite but not what its
/// model gives (found by an audit: they were returned with OK until the next step) is refused,
/// naming the variable.
#[test]
fn a_state_whose_outputs_are_not_its_models_is_refused_naming_the_variable() {
    let states = states_at_events(-20.0);
    let original = &states[states.len() / 2];
    let mut g = Fmu::new("outputs", true);
    assert_eq!(g.deserialize(original).0, OK);
    let l = layout(original);
    for (v, bad) in [
        (vr::TRAMCAR_POSITION, 1e300),
        (vr::PEAK_ROPE_FORCE, -5.0),
        (vr::ARREST_TIME, -1e300),
        (vr::ENERGY_ROPE_DAMPING_POWER, 1.0),
    ] {
        let at = l.reals.iter().find(|(r, _)| *r == v).expect("a Real").1;
        let mut buf = original.clone();
        buf[at..at + 8].copy_from_slice(&f64::to_bits(bad).to_le_bytes());
        fix_checksum(&mut buf);
        let (s, _) = g.deserialize(&buf);
        let name = VARIABLES.iter().find(|d| d.vr == v).unwrap().name;
        g.assert_refused(
            s,
            &[
                "fmi2DeSerializeFMUstate",
                name,
                "is not the value the model's state gives",
            ],
        );
    }
}

/// The mode codes are checked against what the transitions can leave: a rope broken before
/// the impact (found by an audit: accepted, and `rope.broken` true after one step) is refused.
#[test]
fn a_state_with_a_mode_no_transition_leaves_is_refused() {
    let states = states_at_events(-20.0);
    let original = &states[0]; // at the start, 20 m above the door
    let l = layout(original);
    let (base, _) = l.physics.expect("a model");
    let run = Arrest::from_bytes(&original[base..]).unwrap();
    assert_eq!(run.mode().phase, tramcar_brake::physics::Phase::Approach);
    let mut g = Fmu::new("modes", true);
    // the rope code (the byte after the mode code) set to Broken
    let mut buf = original.clone();
    let at = base + run.mode_code_offset() + 1;
    buf[at] = 4;
    fix_checksum(&mut buf);
    let (s, _) = g.deserialize(&buf);
    g.assert_refused(s, &["fmi2DeSerializeFMUstate", "phase approach"]);
}

fn fix_checksum(buf: &mut [u8]) {
    let sum = fnv1a64(&[&buf[..20], &buf[28..]]);
    buf[20..28].copy_from_slice(&sum.to_le_bytes());
}

/// The serialized states of an FMI 2.0 Co-Simulation run at every kind of event (the
/// communication point of 10 ms right after its first two occurrences: the rocking after the
/// arrest repeats the same few switches hundreds of times) and at its start and end.
fn states_at_events(start_position: f64) -> Vec<Vec<u8>> {
    states_of_run(start_position, false)
}

/// As [`states_at_events`], or (`every`) the state after every communication point at which
/// any event happened, however often its kind came before.
fn states_of_run(start_position: f64, every: bool) -> Vec<Vec<u8>> {
    let mut f = Fmu::new("events", true);
    assert_eq!(f.setup(None, 0.0, None), OK);
    assert_eq!(
        f.set_reals(&[vr::TRAMCAR_START_POSITION], &[start_position]),
        OK
    );
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.debug_logging(true, &["logEvents"]), OK);
    let mut states = vec![];
    let mut save = |f: &Fmu| {
        let (s, h) = f.get_state();
        assert_eq!(s, OK);
        let (s, bytes) = f.serialize(h);
        assert_eq!(s, OK);
        states.push(bytes);
    };
    save(&f);
    f.new_messages();
    let h = 0.01;
    let mut seen: std::collections::HashMap<String, usize> = Default::default();
    for k in 0..800 {
        assert_eq!(f.step(k as f64 * h, h), OK);
        let mut new_kind = false;
        for (_, m) in f.new_messages() {
            // an event's message is "... t = T s: what happened ...": its kind, the first words
            let Some(at) = m.find(" s: ") else { continue };
            let kind: Vec<&str> = m[at + 4..].split_whitespace().take(3).collect();
            let n = seen.entry(kind.join(" ")).or_default();
            *n += 1;
            new_kind |= *n <= 2 || every;
        }
        if new_kind {
            save(&f);
        }
    }
    save(&f);
    states
}

#[test]
fn states_at_every_event_deserialize_and_any_one_hostile_field_is_refused_or_harmless() {
    let f = initialized_without_stop("sweep");
    let mut g = Fmu::new("sweep-one", true);
    let began = Instant::now();
    let mut fields_tried = 0usize;
    let (mut refused, mut accepted) = (0usize, 0usize);
    for start_position in [0.0, -20.0] {
        let states = states_at_events(start_position);
        eprintln!("run from {start_position} m: {} states", states.len());
        assert!(states.len() > 5, "{} states", states.len());
        for (k, original) in states.iter().enumerate() {
            // as it is: accepted
            let (s, _) = f.deserialize(original);
            assert_eq!(s, OK, "state {k} of the run from {start_position} m");
            let l = layout(original);
            let mut offsets = l.wrapper.clone();
            if let Some((base, fields)) = &l.physics {
                offsets.extend(fields.iter().map(|o| base + o));
            }
            for &at in &offsets {
                fields_tried += 1;
                for bad in [f64::NAN, f64::INFINITY, -1e300, 1e300] {
                    let mut buf = original.clone();
                    buf[at..at + 8].copy_from_slice(&bad.to_bits().to_le_bytes());
                    fix_checksum(&mut buf);
                    let (s, h) = g.deserialize(&buf);
                    if s != OK {
                        assert_eq!(s, ERROR, "state {k}, field at {at} = {bad}");
                        // the message (read for every 16th refusal: reading the captured log
                        // costs as much as it holds)
                        if refused % 16 == 0 {
                            let (_, m) = g.last_message();
                            assert!(
                                m.contains("fmi2DeSerializeFMUstate")
                                    && (m.contains("malformed: ")
                                        || m.contains("model data refused: ")),
                                "state {k}, field at {at} = {bad}: {m}"
                            );
                        }
                        refused += 1;
                        continue;
                    }
                    accepted += 1;
                    assert_eq!(g.set_state(h), OK);
                    let mut h = h;
                    assert_eq!(g.free_state(&mut h), OK);
                    let (s, values) = g.get_reals(&computed());
                    assert!(
                        s != OK || outputs_finite(&values),
                        "state {k}, field at {at} = {bad}: {values:?}"
                    );
                    let mut t = 0.0;
                    // SAFETY: a live instance, a writable real.
                    let st = unsafe { lib().fmi2GetRealStatus(g.c, 2, &mut t) };
                    if st == OK {
                        let start = Instant::now();
                        let s = g.step(t, 0.1);
                        assert!(start.elapsed() < RETURNS_WITHIN);
                        if s == OK {
                            let (s, values) = g.get_reals(&computed());
                            assert!(s != OK || outputs_finite(&values));
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "{fields_tried} fields tried: {refused} refused, {accepted} accepted, in {:?}",
        began.elapsed()
    );
    assert!(fields_tried > 1000, "{fields_tried}");
    assert!(
        refused > 0 && accepted > 0,
        "{refused} refused, {accepted} accepted"
    );
}

/// The state after every communication point with an event (not only the first two of each
/// kind, as in the field sweep), of the default run and of a 20 m run-up, deserializes in
/// another instance, is set, and steps on with finite outputs.
#[test]
fn the_state_after_every_event_deserializes_and_steps_on() {
    let g = Fmu::new("every-event", true);
    for start_position in [0.0, -20.0] {
        let states = states_of_run(start_position, true);
        assert!(states.len() > 10, "{} states", states.len());
        for (k, bytes) in states.iter().enumerate() {
            let (s, mut h) = g.deserialize(bytes);
            assert_eq!(s, OK, "state {k} of the run from {start_position} m");
            assert_eq!(g.set_state(h), OK);
            assert_eq!(g.free_state(&mut h), OK);
            let mut t = 0.0;
            // SAFETY: a live instance, a writable real.
            assert_eq!(unsafe { lib().fmi2GetRealStatus(g.c, 2, &mut t) }, OK);
            assert_eq!(g.step(t, 0.01), OK, "state {k}");
            let (s, values) = g.get_reals(&computed());
            assert!(s == OK && outputs_finite(&values), "state {k}: {values:?}");
        }
    }
}

#[test]
fn states_no_run_could_produce_are_refused_naming_the_field() {
    let f = initialized_without_stop("findings");
    let states = states_at_events(0.0);
    let mid = &states[states.len() / 2];
    let l = layout(mid);
    let model = l.wrapper[l.wrapper.len() - 2];
    // the model's start time 1e12 s from the state's time
    let mut buf = mid.clone();
    buf[model..model + 8].copy_from_slice(&1e12f64.to_le_bytes());
    fix_checksum(&mut buf);
    let mut g = Fmu::new("finding-start", true);
    let (s, _) = g.deserialize(&buf);
    g.assert_refused(s, &["startTime"]);
    drop(f);
}
