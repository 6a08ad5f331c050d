//! The Model Exchange interface of the built cdylib through its C ABI: a master of its own
//! (classic RK4 on fmi2GetDerivatives, state events located by bisection on the event
//! indicators, fmi2NewDiscreteStates at each) against the Co-Simulation run of the same FMU;
//! the refusals of bad arrays, states and times; FMU state save/restore and serialization.

mod common;

use common::*;
use std::ptr::{null, null_mut};

/// A Model Exchange run from the current state (continuousTimeMode) to `t_end` with RK4 steps
/// of `h`; an indicator that changes sign is located by bisection of the step length, then the
/// event iteration. Returns the number of events. Asserts on the way that no event indicator
/// is exactly 0 between events.
fn me_run(f: &Fmu, t_end: f64, h: f64) -> usize {
    let deriv = |t: f64, y: &[f64]| {
        assert_eq!(f.set_time(t), OK);
        assert_eq!(f.set_states(y), OK);
        f.derivatives()
    };
    let rk4 = |t: f64, y: &[f64], h: f64| {
        let n = y.len();
        let k1 = deriv(t, y);
        let y2: Vec<f64> = (0..n).map(|i| y[i] + h / 2.0 * k1[i]).collect();
        let k2 = deriv(t + h / 2.0, &y2);
        let y3: Vec<f64> = (0..n).map(|i| y[i] + h / 2.0 * k2[i]).collect();
        let k3 = deriv(t + h / 2.0, &y3);
        let y4: Vec<f64> = (0..n).map(|i| y[i] + h * k3[i]).collect();
        let k4 = deriv(t + h, &y4);
        let y1: Vec<f64> = (0..n)
            .map(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect();
        assert_eq!(f.set_time(t + h), OK);
        assert_eq!(f.set_states(&y1), OK);
    };
    let mut t = 0.0;
    let mut events = 0;
    while t < t_end - 1e-12 {
        let y0 = f.states();
        let z0 = f.indicators();
        let step = h.min(t_end - t);
        rk4(t, &y0, step);
        // a sign change either way; and between events no indicator is exactly zero (issue
        // 21: a root function identically zero over an interval, as CVode warns about)
        let crossed = || {
            let z = f.indicators();
            assert!(
                z.iter().all(|&z| z != 0.0),
                "an event indicator is exactly 0 between events (after t = {t}): {z:?}"
            );
            z.iter().zip(&z0).any(|(z, z0)| (*z0 > 0.0) != (*z > 0.0))
        };
        let advanced = if crossed() {
            let (mut lo, mut hi) = (0.0, step);
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                rk4(t, &y0, mid);
                if crossed() {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            rk4(t, &y0, hi);
            hi
        } else {
            step
        };
        t += advanced;
        let (s, enter, terminate) = f.completed_integrator_step();
        assert_eq!((s, enter, terminate), (OK, 0, 0));
        if advanced < step {
            events += 1;
            assert_eq!(f.enter_event_mode(), OK);
            let (s, info) = f.new_discrete_states();
            assert_eq!(s, OK);
            assert_eq!(info.newDiscreteStatesNeeded, 0);
            assert_eq!(info.terminateSimulation, 0);
            assert_eq!(info.nominalsOfContinuousStatesChanged, 0);
            assert_eq!(info.nextEventTimeDefined, 0);
            assert_eq!(f.enter_continuous_time_mode(), OK);
            // every mode indicator holds again after the event (the last one is dT/dt)
            let z = f.indicators();
            assert!(z[..nz() - 1].iter().all(|&z| z > 0.0), "{z:?} at t = {t}");
        }
    }
    events
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// brakingDistance, peakRopeForce, arrestTime and arrested after a Co-Simulation run.
fn cs_figures(mass: f64, v0: f64, t_end: f64) -> [f64; 4] {
    let f = Fmu::new("cs-reference", false);
    assert_eq!(f.setup(Some(1e-8), 0.0, None), OK);
    assert_eq!(
        f.set_reals(
            &[vr::TRAMCAR_MASS, vr::TRAMCAR_INITIAL_VELOCITY],
            &[mass, v0]
        ),
        OK
    );
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    f.run(0.0, t_end, 0.01);
    figures(&f)
}

fn figures(f: &Fmu) -> [f64; 4] {
    [
        f.real(vr::BRAKING_DISTANCE),
        f.real(vr::PEAK_ROPE_FORCE),
        f.real(vr::ARREST_TIME),
        f64::from(u8::from(f.boolean(vr::ARRESTED))),
    ]
}

#[test]
fn the_model_exchange_counts_are_those_of_the_physics() {
    assert_eq!(nz(), tramcar_brake::physics::EVENT_INDICATORS);
    assert_eq!(nz(), 14);
    assert_eq!(nx(), tramcar_brake::physics::NS);
    // the states are the variables the derivatives name, in the order of the derivatives
    let names: Vec<&str> = state_vrs()
        .iter()
        .map(|&v| VARIABLES[v as usize].name)
        .collect();
    assert_eq!(
        &names[..3],
        ["tramcar.position", "tramcar.velocity", "rope.payout"]
    );
}

#[test]
fn a_model_exchange_run_reproduces_the_co_simulation_run() {
    for (mass, v0) in [(3000.0, 5.0), (5000.0, 7.0)] {
        let t_end = 3.5;
        let cs = cs_figures(mass, v0, t_end);
        let f = Fmu::new_me("me-run", false);
        assert_eq!(f.setup(Some(1e-8), 0.0, None), OK);
        assert_eq!(
            f.set_reals(
                &[vr::TRAMCAR_MASS, vr::TRAMCAR_INITIAL_VELOCITY],
                &[mass, v0]
            ),
            OK
        );
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        let (s, _) = f.new_discrete_states();
        assert_eq!(s, OK);
        assert_eq!(f.enter_continuous_time_mode(), OK);
        let events = me_run(&f, t_end, 1e-3);
        // break-away, slack/taut, roller stop, first stop, reversals (and the force peaks)
        assert!(events >= 7, "{events} events");
        let me = figures(&f);
        // the same final mode: arrested (held by stiction) or still rocking on the rope
        assert_eq!(me[3], cs[3], "arrested: ME {me:?}, CS {cs:?}");
        assert!(me[2] > 0.0, "the car has stopped once");
        for (k, name) in ["brakingDistance", "peakRopeForce", "arrestTime"]
            .iter()
            .enumerate()
        {
            assert!(
                rel(me[k], cs[k]) < 1e-6,
                "{mass} kg, {v0} m/s: {name} ME {} CS {}",
                me[k],
                cs[k]
            );
        }
        // outputs are those of the states the master set (no stale values)
        let x = f.states();
        for (&v, xi) in state_vrs().iter().zip(&x) {
            assert_eq!(f.real(v), *xi, "{}", VARIABLES[v as usize].name);
        }
        assert_eq!(f.terminate(), OK);
    }
}

#[test]
fn derivatives_follow_the_input_at_once() {
    let f = Fmu::continuous("me-input");
    let dx0 = f.derivatives();
    let a0 = f.real(vr::TRAMCAR_ACCELERATION);
    // the acceleration is the derivative of the velocity (state 1)
    assert_eq!(dx0[1], a0);
    // an uphill force in continuous-time mode: the car decelerates at once
    assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[-20000.0]), OK);
    let dx1 = f.derivatives();
    assert!(dx1[1] < dx0[1], "{} !< {}", dx1[1], dx0[1]);
    assert_eq!(f.real(vr::TRAMCAR_ACCELERATION), dx1[1]);
    // and back
    assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[0.0]), OK);
    assert_eq!(f.derivatives(), dx0);
}

#[test]
fn bad_arrays_states_and_times_are_refused_and_change_nothing() {
    let mut f = Fmu::continuous("me-bad");
    assert_eq!(f.set_time(0.01), OK);
    let before = {
        let (s, mut st) = f.get_state();
        assert_eq!(s, OK);
        let (s, b) = f.serialize(st);
        assert_eq!(s, OK);
        f.free_state(&mut st);
        b
    };
    let n = nx();
    let x = f.states();
    f.new_messages();
    // sizes
    f.assert_refused(
        f.set_states(&x[..n - 1]),
        &[
            "fmi2SetContinuousStates",
            &format!("nx = {}, but this FMU has {n} continuous states", n - 1),
        ],
    );
    let (s, out) = f.get_derivatives_n(n + 1);
    f.assert_refused(s, &["fmi2GetDerivatives", &format!("nx = {}", n + 1)]);
    assert!(out.iter().all(|v| v.is_nan()), "nothing written");
    let (s, _) = f.get_states_n(0);
    f.assert_refused(s, &["fmi2GetContinuousStates", "nx = 0"]);
    let (s, _) = f.get_nominals_n(3);
    f.assert_refused(s, &["fmi2GetNominalsOfContinuousStates", "nx = 3"]);
    let (s, _) = f.get_indicators_n(nz() - 1);
    f.assert_refused(
        s,
        &[
            "fmi2GetEventIndicators",
            &format!(
                "ni = {}, but this FMU has {} event indicators",
                nz() - 1,
                nz()
            ),
        ],
    );
    // NULL arrays with a count
    // SAFETY: a live instance; the NULL pointers are refused before they are read.
    unsafe {
        let l = lib();
        f.assert_refused(
            l.fmi2SetContinuousStates(f.c, null(), n),
            &["x[] is NULL with nx > 0"],
        );
        f.assert_refused(
            l.fmi2GetDerivatives(f.c, null_mut(), n),
            &["derivatives[] is NULL with nx > 0"],
        );
        f.assert_refused(
            l.fmi2GetEventIndicators(f.c, null_mut(), nz()),
            &["eventIndicators[] is NULL with ni > 0"],
        );
        f.assert_refused(
            l.fmi2GetContinuousStates(f.c, null_mut(), n),
            &["x[] is NULL"],
        );
        f.assert_refused(
            l.fmi2GetNominalsOfContinuousStates(f.c, null_mut(), n),
            &["x_nominal[] is NULL"],
        );
        let mut e = 7;
        f.assert_refused(
            l.fmi2CompletedIntegratorStep(f.c, 1, &mut e, null_mut()),
            &["terminateSimulation is NULL"],
        );
        assert_eq!(e, 7);
        f.assert_refused(
            l.fmi2CompletedIntegratorStep(f.c, 1, null_mut(), &mut e),
            &["enterEventMode is NULL"],
        );
    }
    // non-finite states, each named
    for (i, bad) in [
        (0, f64::NAN),
        (3, f64::INFINITY),
        (n - 1, f64::NEG_INFINITY),
    ] {
        let mut y = x.clone();
        y[i] = bad;
        let name = VARIABLES[state_vrs()[i] as usize].name;
        f.assert_refused(
            f.set_states(&y),
            &[&format!("x[{i}] = {bad} ({name}) is not a finite number")],
        );
    }
    // non-finite times, and a time before the last event (t = 0)
    for bad in [f64::NAN, f64::INFINITY] {
        f.assert_refused(
            f.set_time(bad),
            &[&format!("time = {bad} is not a finite number")],
        );
    }
    f.assert_refused(
        f.set_time(-0.5),
        &["time = -0.5 is before the last event instant t = 0"],
    );
    // inputs: NaN, and a discrete-time set in continuous-time mode
    f.assert_refused(
        f.set_reals(&[vr::EXTERNAL_FORCE], &[f64::NAN]),
        &["externalForce", "NaN", "not a finite number"],
    );
    f.assert_refused(
        f.set_integers(&[vr::ABSORBER_COUNT], &[3]),
        &["fmi2SetInteger: not allowed in state continuousTimeMode"],
    );
    f.assert_refused(
        f.set_reals(&[vr::TRAMCAR_MASS], &[4000.0]),
        &["tramcar.mass", "fixed parameter"],
    );
    let after = {
        let (s, mut st) = f.get_state();
        assert_eq!(s, OK);
        let (s, b) = f.serialize(st);
        assert_eq!(s, OK);
        f.free_state(&mut st);
        b
    };
    assert_eq!(after, before, "a refused call changed the instance");
    // NULL eventInfo in event mode
    assert_eq!(f.enter_event_mode(), OK);
    // SAFETY: a live instance; NULL is refused.
    let s = unsafe { lib().fmi2NewDiscreteStates(f.c, null_mut()) };
    f.assert_refused(s, &["fmi2NewDiscreteStates", "fmi2eventInfo is NULL"]);
}

#[test]
fn co_simulation_functions_are_refused_by_a_model_exchange_instance_and_vice_versa() {
    let mut me = Fmu::continuous("me-vs-cs");
    me.new_messages();
    me.assert_refused(
        me.step(0.0, 0.01),
        &[
            "fmi2DoStep: not allowed in state continuousTimeMode",
            "a function of Co-Simulation",
            "created for Model Exchange (fmuType = fmi2ModelExchange)",
        ],
    );
    let mut cs = Fmu::initialized("cs-vs-me");
    cs.new_messages();
    cs.assert_refused(
        cs.set_time(0.5),
        &[
            "fmi2SetTime: not allowed in state stepComplete",
            "a function of Model Exchange",
            "created for Co-Simulation (fmuType = fmi2CoSimulation)",
        ],
    );
    let (s, _) = cs.get_derivatives_n(nx());
    cs.assert_refused(s, &["fmi2GetDerivatives", "a function of Model Exchange"]);
    // a serialized state of one interface is refused by the other
    let (_, mut st) = me.get_state();
    let (_, me_bytes) = me.serialize(st);
    me.free_state(&mut st);
    let (s, _) = cs.deserialize(&me_bytes);
    cs.assert_refused(
        s,
        &[
            "taken from a Model Exchange instance",
            "created for Co-Simulation",
        ],
    );
}

#[test]
fn model_exchange_state_restores_and_round_trips_bit_for_bit() {
    let a = Fmu::continuous("me-save");
    me_run(&a, 0.05, 1e-3);
    let (s, mut saved) = a.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = a.serialize(saved);
    assert_eq!(s, OK);
    // on through the impact phase's events
    let t0 = 0.05;
    let run_on = |f: &Fmu| {
        // me_run starts at t = 0: shift by running on relative to t0
        let mut out = Vec::new();
        let mut t = t0;
        for _ in 0..40 {
            let y = f.states();
            let dx = f.derivatives();
            let h = 1e-3;
            t += h;
            assert_eq!(f.set_time(t), OK);
            let y1: Vec<f64> = y.iter().zip(&dx).map(|(y, d)| y + h * d).collect();
            assert_eq!(f.set_states(&y1), OK);
            if f.indicators().iter().take(nz() - 1).any(|&z| z <= 0.0) {
                assert_eq!(f.completed_integrator_step().0, OK);
                assert_eq!(f.enter_event_mode(), OK);
                assert_eq!(f.new_discrete_states().0, OK);
                assert_eq!(f.enter_continuous_time_mode(), OK);
            } else {
                assert_eq!(f.completed_integrator_step().0, OK);
            }
            out.push(f.all_bits());
        }
        out
    };
    let first = run_on(&a);
    assert_eq!(a.set_state(saved), OK);
    assert_eq!(run_on(&a), first, "restored in the same instance");
    let b = Fmu::new_me("me-load", false);
    let (s, mut st) = b.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(st), OK);
    assert_eq!(run_on(&b), first, "deserialized into a fresh instance");
    b.free_state(&mut st);
    a.free_state(&mut saved);
}

#[test]
fn states_nominals_and_indicators_before_the_model_exists() {
    let f = Fmu::new_me("me-early", false);
    // nominals in instantiated (the standard allows them there)
    let (s, nominal) = f.get_nominals_n(nx());
    assert_eq!(s, OK);
    assert!(
        nominal.iter().all(|&n| n.is_finite() && n > 0.0),
        "{nominal:?}"
    );
    assert_eq!(f.set_reals(&[vr::TRAMCAR_START_POSITION], &[-5.0]), OK);
    assert_eq!(f.enter(), OK);
    // initialization mode: the start of the run-up, 5 m above the door
    let x = f.states();
    assert_eq!(x[0], -5.0);
    assert_eq!(x[1], f.real(vr::TRAMCAR_INITIAL_VELOCITY));
    let dx = f.derivatives();
    assert_eq!(dx[0], x[1]);
    assert!(dx[1] > 0.0, "the car accelerates downhill: {dx:?}");
    let z = f.indicators();
    assert!(
        (z[0] - 5.0).abs() < 1e-6,
        "impact indicator = distance to the door: {z:?}"
    );
    assert_eq!(f.exit(), OK);
    assert_eq!(f.states(), x);
}

#[test]
fn a_run_up_reaches_the_door_and_arrests_as_in_co_simulation() {
    let t_end = 5.0;
    let cs = {
        let f = Fmu::new("cs-run-up", false);
        assert_eq!(f.setup(Some(1e-8), 0.0, None), OK);
        assert_eq!(f.set_reals(&[vr::TRAMCAR_START_POSITION], &[-5.0]), OK);
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        f.run(0.0, t_end, 0.01);
        figures(&f)
    };
    let f = Fmu::new_me("me-run-up", false);
    assert_eq!(f.setup(Some(1e-8), 0.0, None), OK);
    assert_eq!(f.set_reals(&[vr::TRAMCAR_START_POSITION], &[-5.0]), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(f.enter_continuous_time_mode(), OK);
    me_run(&f, t_end, 1e-3);
    let me = figures(&f);
    assert_eq!((me[3], cs[3]), (1.0, 1.0));
    for k in 0..3 {
        assert!(
            rel(me[k], cs[k]) < 1e-6,
            "figure {k}: ME {} CS {}",
            me[k],
            cs[k]
        );
    }
}
