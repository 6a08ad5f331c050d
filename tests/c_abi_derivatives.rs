//! Inputs between communication points and output derivatives through the C ABI:
//! `fmi2SetRealInputDerivatives` (canInterpolateInputs) and `fmi2GetRealOutputDerivatives`
//! (maxOutputDerivativeOrder = 2), checked against a closed form, against a finer master step
//! with sampled constant inputs, and against finite differences of the outputs; and every
//! refusal of the two functions, each with its logged message.

mod common;

use common::*;
use std::ptr::{null, null_mut};

/// The model's only input.
const EXT: u32 = vr::EXTERNAL_FORCE;

// ------------------------------------------------------------------ a ramp input

/// The car at rest 5 m above the door on a shaft too shallow to start it: with
/// `sin(0.5 deg) < f cos(0.5 deg)` track stiction holds it until the external force is large
/// enough (MODEL.md, phase 1).
const RAMP_START: [(u32, f64); 3] = [
    (vr::SHAFT_ANGLE, 0.5),
    (vr::TRAMCAR_START_POSITION, -5.0),
    (vr::TRAMCAR_INITIAL_VELOCITY, 0.0),
];
/// d(externalForce)/dt of the ramp, N/s.
const SLOPE: f64 = 1000.0;
const RAMP_STOP: f64 = 2.0;

/// Position and velocity at `t` under `F = SLOPE t` from docs/MODEL.md, phase 1: at rest until
/// `m g sin a + F = f m g cos a`, then `m v' = m g sin a - f m g cos a + F`.
fn ramp_closed_form(t: f64) -> (f64, f64) {
    let (m, g, f) = (3000.0, 9.81, 0.015);
    let a = 0.5f64.to_radians();
    let t_release = m * g * (f * a.cos() - a.sin()) / SLOPE;
    assert!(t_release > 0.0);
    let s = (t - t_release).max(0.0);
    (
        -5.0 + SLOPE * s * s * s / (6.0 * m),
        SLOPE * s * s / (2.0 * m),
    )
}

/// The ramp run to `RAMP_STOP` with master step `h`: at every communication point `t` the
/// master sets `externalForce = SLOPE t` and, with `derivative`, its slope `SLOPE`.
fn ramp_run(h: f64, derivative: bool) -> (f64, f64) {
    let mut f = Fmu::new("ramp", false);
    for (r, x) in RAMP_START {
        assert_eq!(f.set_reals(&[r], &[x]), OK);
    }
    assert_eq!(f.setup(Some(1e-10), 0.0, Some(RAMP_STOP)), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.exit(), OK);
    let n = (RAMP_STOP / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[SLOPE * t]), OK);
        if derivative {
            assert_eq!(
                f.set_input_derivatives(&[vr::EXTERNAL_FORCE], &[1], &[SLOPE]),
                OK,
                "{:?}",
                f.new_messages()
            );
        }
        let next = (k + 1) as f64 * h;
        assert_eq!(f.step(t, next - t), OK, "t = {t}: {:?}", f.new_messages());
    }
    (f.real(vr::TRAMCAR_POSITION), f.real(vr::TRAMCAR_VELOCITY))
}

#[test]
fn a_ramp_input_follows_its_derivative_within_each_step() {
    let (x_cf, v_cf) = ramp_closed_form(RAMP_STOP);
    assert!(v_cf > 0.1, "the ramp releases the car well before the end");
    // with the derivative, a coarse master step gives the ramp's exact response ...
    let coarse = ramp_run(0.1, true);
    assert!(
        (coarse.0 - x_cf).abs() < 1e-7 && (coarse.1 - v_cf).abs() < 1e-7,
        "{coarse:?} vs closed form {:?}",
        (x_cf, v_cf)
    );
    // ... independent of the step
    let fine = ramp_run(0.025, true);
    assert!((coarse.0 - fine.0).abs() < 1e-8 && (coarse.1 - fine.1).abs() < 1e-8);
    // without it, the sampled constant inputs lag behind the ramp and converge to it as the
    // master step shrinks (first order: the force lags by half a step)
    let mut last_error = f64::INFINITY;
    for h in [0.1, 0.01, 0.001] {
        let (x, v) = ramp_run(h, false);
        let error = (x - coarse.0).abs() + (v - coarse.1).abs();
        assert!(
            x < coarse.0 && v < coarse.1,
            "h = {h}: the lagging force is smaller"
        );
        assert!(
            error < last_error / 5.0,
            "h = {h}: error {error:e} after {last_error:e}"
        );
        last_error = error;
    }
    assert!(last_error < 2e-3, "{last_error}");
}

#[test]
fn input_derivatives_set_before_initialization_survive_a_state_round_trip() {
    // set in instantiated, then the state serialized and restored into another instance
    let run = |f: &Fmu| {
        assert_eq!(f.setup(Some(1e-10), 0.0, Some(RAMP_STOP)), OK);
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        assert_eq!(f.step(0.0, RAMP_STOP), OK);
        (f.real(vr::TRAMCAR_POSITION), f.real(vr::TRAMCAR_VELOCITY))
    };
    let a = Fmu::new("ramp-saved", false);
    for (r, x) in RAMP_START {
        assert_eq!(a.set_reals(&[r], &[x]), OK);
    }
    assert_eq!(
        a.set_input_derivatives(&[vr::EXTERNAL_FORCE], &[1], &[SLOPE]),
        OK
    );
    let (s, mut saved) = a.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = a.serialize(saved);
    assert_eq!(s, OK);
    assert_eq!(a.free_state(&mut saved), OK);
    let b = Fmu::new("ramp-restored", false);
    let (s, mut restored) = b.deserialize(&bytes);
    assert_eq!(s, OK);
    assert_eq!(b.set_state(restored), OK);
    assert_eq!(b.free_state(&mut restored), OK);
    let (xa, va) = run(&a);
    let (xb, vb) = run(&b);
    assert_eq!((xa.to_bits(), va.to_bits()), (xb.to_bits(), vb.to_bits()));
    // one step over the whole ramp gives the closed form: the derivative reached the model
    let (x_cf, v_cf) = ramp_closed_form(RAMP_STOP);
    assert!((xa - x_cf).abs() < 1e-7 && (va - v_cf).abs() < 1e-7);
    // fmi2Reset forgets it
    assert_eq!(b.reset(), OK);
    for (r, x) in RAMP_START {
        assert_eq!(b.set_reals(&[r], &[x]), OK);
    }
    assert_eq!(run(&b), (-5.0, 0.0), "no force, no motion");
}

// ------------------------------------------------------------------ output derivatives

/// Outputs and their known derivatives: (output, order, the output whose finite difference it
/// must match: the same output for order 1, its first derivative for order 2).
const KNOWN: [(u32, i32, u32); 10] = [
    (vr::TRAMCAR_POSITION, 1, vr::TRAMCAR_POSITION),
    (vr::TRAMCAR_POSITION, 2, vr::TRAMCAR_VELOCITY),
    (vr::TRAMCAR_VELOCITY, 1, vr::TRAMCAR_VELOCITY),
    (vr::ROPE_PAYOUT, 1, vr::ROPE_PAYOUT),
    (vr::ROPE_PAYOUT, 2, vr::ROPE_PAYOUT_SPEED),
    (vr::ROPE_PAYOUT_SPEED, 1, vr::ROPE_PAYOUT_SPEED),
    (vr::BRAKING_DISTANCE, 1, vr::BRAKING_DISTANCE),
    (
        vr::ABSORBER_ABSORBED_ENERGY,
        1,
        vr::ABSORBER_ABSORBED_ENERGY,
    ),
    (
        vr::ABSORBER_PLATE_TEMPERATURE,
        1,
        vr::ABSORBER_PLATE_TEMPERATURE,
    ),
    (vr::ARREST_TIME, 1, vr::ARREST_TIME),
];

#[test]
fn output_derivatives_are_the_rates_of_the_outputs() {
    let f = Fmu::initialized("derivatives");
    let vrs: Vec<u32> = KNOWN.iter().map(|k| k.0).collect();
    let orders: Vec<i32> = KNOWN.iter().map(|k| k.1).collect();
    let watched: Vec<u32> = KNOWN.iter().map(|k| k.2).collect();
    let delta = 1e-7;
    let mut t = 0.0;
    // braking (slipping and the rope swinging), and after the arrest
    for t_probe in [0.05, 0.3, 0.9, 1.6, 6.0] {
        while t < t_probe - 1e-12 {
            assert_eq!(f.step(t, 0.01), OK);
            t += 0.01;
        }
        let (s, d) = f.get_output_derivatives(&vrs, &orders);
        assert_eq!(s, OK);
        assert!(d.iter().all(|x| x.is_finite()), "{d:?}");
        // the derivatives the model has as outputs too
        let (_, y) = f.get_reals(&[
            vr::TRAMCAR_VELOCITY,
            vr::TRAMCAR_ACCELERATION,
            vr::ROPE_PAYOUT_SPEED,
        ]);
        assert_eq!(d[0], y[0], "t = {t}: d position/dt = velocity");
        assert_eq!(d[1], y[1], "t = {t}: d2 position/dt2 = acceleration");
        assert_eq!(d[2], d[1], "t = {t}: d velocity/dt = d2 position/dt2");
        assert_eq!(d[3], y[2], "t = {t}: d payout/dt = payout speed");
        assert_eq!(d[5], d[4], "t = {t}: d payoutSpeed/dt = d2 payout/dt2");
        assert_eq!(d[9], 0.0, "arrestTime is piecewise constant");
        // finite differences over a tiny step (from a saved state, restored afterwards)
        let (s, mut saved) = f.get_state();
        assert_eq!(s, OK);
        let (_, y0) = f.get_reals(&watched);
        assert_eq!(f.step(t, delta), OK);
        let (_, y1) = f.get_reals(&watched);
        // again at half the step: the difference quotient must converge to the derivative
        assert_eq!(f.set_state(saved), OK);
        assert_eq!(f.step(t, delta / 2.0), OK);
        let (_, y_half) = f.get_reals(&watched);
        assert_eq!(f.set_state(saved), OK);
        assert_eq!(f.free_state(&mut saved), OK);
        for (i, (&(r, k, _), &di)) in KNOWN.iter().zip(&d).enumerate() {
            let fd = (y1[i] - y0[i]) / delta;
            let fd_half = (y_half[i] - y0[i]) / (delta / 2.0);
            let name = VARIABLES[r as usize].name;
            let scale = di.abs().max(1e-3);
            // forward differences: error ~ delta/2 * (next derivative); halving delta halves it
            let err = (fd - di).abs();
            let err_half = (fd_half - di).abs();
            assert!(
                err <= 1e-4 * scale || err_half <= 0.6 * err + 1e-6 * scale,
                "t = {t}: derivative {k} of {name} = {di}, difference quotients {fd} ({delta}) and {fd_half} ({})",
                delta / 2.0
            );
            assert!(
                err_half <= 1e-3 * scale,
                "t = {t}: derivative {k} of {name} = {di}, difference quotient {fd_half}"
            );
        }
    }
    assert!(
        f.boolean(vr::ARRESTED),
        "the last probe is after the arrest"
    );
}

// ------------------------------------------------------------------ refusals

/// A refused `fmi2SetRealInputDerivatives`: vr, order, value, words of the message.
type SetCase = (
    &'static [u32],
    &'static [i32],
    &'static [f64],
    Vec<&'static str>,
);

/// The serialized state, to check that a refused call changed nothing.
fn snapshot(f: &Fmu) -> Vec<u8> {
    let (s, mut st) = f.get_state();
    assert_eq!(s, OK);
    let (s, bytes) = f.serialize(st);
    assert_eq!(s, OK);
    assert_eq!(f.free_state(&mut st), OK);
    bytes
}

#[test]
fn input_derivative_refusals_are_logged_and_change_nothing() {
    let before_init = Fmu::new("set-derivative-refusals", false);
    let stepping = Fmu::initialized("set-derivative-refusals");
    assert_eq!(stepping.step(0.0, 0.1), OK);
    for mut f in [before_init, stepping] {
        let before = snapshot(&f);
        f.new_messages();
        let cases: Vec<SetCase> = vec![
            (
                &[12345],
                &[1],
                &[1.0],
                vec!["value reference 12345 does not exist"],
            ),
            (
                &[vr::ABSORBER_COUNT],
                &[1],
                &[1.0],
                vec!["absorber.count (vr 7) is a Integer variable, not a Real"],
            ),
            (
                &[vr::ARRESTED],
                &[1],
                &[1.0],
                vec!["arrested (vr 45) is a Boolean variable"],
            ),
            (
                &[vr::TRAMCAR_MASS],
                &[1],
                &[2.0],
                vec![
                    "derivative of order 1 of tramcar.mass (vr 0) = 2",
                    "causality Parameter",
                    "only derivatives of inputs",
                ],
            ),
            (
                &[vr::BRAKING_DISTANCE],
                &[1],
                &[2.0],
                vec!["brakingDistance (vr 31)", "causality Output"],
            ),
            (
                &[vr::ABSORBER_BRAKING_FORCE],
                &[1],
                &[2.0],
                vec![
                    "absorber.brakingForce (vr 25)",
                    "causality CalculatedParameter",
                ],
            ),
            (
                &[EXT],
                &[0],
                &[2.0],
                vec!["order 0 of externalForce (vr 30) = 2", "must be >= 1"],
            ),
            (&[EXT], &[-1], &[2.0], vec!["order -1", "must be >= 1"]),
            (
                &[EXT],
                &[2],
                &[2.0],
                vec![
                    "order 2 of externalForce (vr 30) = 2",
                    "refused by the model",
                    "only the first derivative",
                ],
            ),
            (
                &[EXT],
                &[1],
                &[f64::NAN],
                vec!["externalForce (vr 30) = NaN", "not a finite number"],
            ),
            (
                &[EXT],
                &[1],
                &[f64::INFINITY],
                vec!["= inf", "not a finite number"],
            ),
            // all elements are checked before any is applied
            (
                &[EXT, EXT],
                &[1, 2],
                &[500.0, 1.0],
                vec!["order 2 of externalForce"],
            ),
            (
                &[EXT, vr::TRAMCAR_MASS],
                &[1, 1],
                &[500.0, 1.0],
                vec!["tramcar.mass"],
            ),
        ];
        for (vrs, orders, values, needles) in &cases {
            let s = f.set_input_derivatives(vrs, orders, values);
            let mut all = vec!["fmi2SetRealInputDerivatives: "];
            all.extend(needles);
            f.assert_refused(s, &all);
        }
        // NULL arrays with nvr > 0
        let one = [EXT];
        // SAFETY: a live instance; the non-NULL arrays have one element.
        unsafe {
            let l = lib();
            let s = l.fmi2SetRealInputDerivatives(f.c, null(), 1, [1].as_ptr(), [1.0].as_ptr());
            f.assert_refused(s, &["vr[] is NULL with nvr > 0"]);
            let s = l.fmi2SetRealInputDerivatives(f.c, one.as_ptr(), 1, null(), [1.0].as_ptr());
            f.assert_refused(s, &["order[] is NULL with nvr > 0"]);
            let s = l.fmi2SetRealInputDerivatives(f.c, one.as_ptr(), 1, [1].as_ptr(), null());
            f.assert_refused(s, &["value[] is NULL with nvr > 0"]);
            // nvr = 0: nothing to do, whatever the pointers
            assert_eq!(
                l.fmi2SetRealInputDerivatives(f.c, null(), 0, null(), null()),
                OK
            );
        }
        assert_eq!(snapshot(&f), before, "a refused call changed the instance");
    }
}

#[test]
fn output_derivative_refusals_are_logged_and_write_nothing() {
    let mut f = Fmu::initialized("get-derivative-refusals");
    assert_eq!(f.step(0.0, 0.2), OK);
    let before = snapshot(&f);
    let cases: Vec<(&[u32], &[i32], Vec<&str>)> = vec![
        (&[999], &[1], vec!["value reference 999 does not exist"]),
        (
            &[vr::ARRESTED],
            &[1],
            vec!["arrested (vr 45) is a Boolean variable, not a Real"],
        ),
        (
            &[vr::ABSORBER_COUNT],
            &[1],
            vec!["absorber.count (vr 7) is a Integer variable"],
        ),
        (
            &[vr::EXTERNAL_FORCE],
            &[1],
            vec!["externalForce (vr 30)", "causality Input", "outputs only"],
        ),
        (
            &[vr::TRAMCAR_MASS],
            &[1],
            vec!["tramcar.mass (vr 0)", "causality Parameter"],
        ),
        (
            &[vr::GRAVITY_DRIVE],
            &[1],
            vec!["gravityDrive (vr 28)", "causality CalculatedParameter"],
        ),
        (
            &[vr::TRAMCAR_POSITION],
            &[0],
            vec![
                "order 0 for tramcar.position (vr 34)",
                "between 1 and maxOutputDerivativeOrder = 2",
            ],
        ),
        (
            &[vr::TRAMCAR_POSITION],
            &[3],
            vec!["order 3", "maxOutputDerivativeOrder = 2"],
        ),
        (&[vr::TRAMCAR_POSITION], &[-7], vec!["order -7"]),
        // outputs whose derivatives the model does not know
        (
            &[vr::ROPE_FORCE],
            &[1],
            vec!["derivative of order 1 of ropeForce (vr 32) is not available"],
        ),
        (
            &[vr::TRAMCAR_VELOCITY],
            &[2],
            vec!["derivative of order 2 of tramcar.velocity (vr 35) is not available"],
        ),
        (
            &[vr::TRAMCAR_POSITION, vr::PEAK_ROPE_FORCE],
            &[1, 1],
            vec!["peakRopeForce (vr 33) is not available"],
        ),
    ];
    for (vrs, orders, needles) in &cases {
        let mut out = vec![7.5; vrs.len()];
        // SAFETY: a live instance, arrays of vrs.len() elements.
        let s = unsafe {
            lib().fmi2GetRealOutputDerivatives(
                f.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        let mut all = vec!["fmi2GetRealOutputDerivatives: "];
        all.extend(needles);
        f.assert_refused(s, &all);
        assert!(
            out.iter().all(|&x| x == 7.5),
            "a refused call wrote {out:?}"
        );
    }
    let one = [vr::TRAMCAR_POSITION];
    let mut out = [0.0];
    // SAFETY: a live instance; the non-NULL arrays have one element.
    unsafe {
        let l = lib();
        let s = l.fmi2GetRealOutputDerivatives(f.c, null(), 1, [1].as_ptr(), out.as_mut_ptr());
        f.assert_refused(s, &["vr[] is NULL with nvr > 0"]);
        let s = l.fmi2GetRealOutputDerivatives(f.c, one.as_ptr(), 1, null(), out.as_mut_ptr());
        f.assert_refused(s, &["order[] is NULL with nvr > 0"]);
        let s = l.fmi2GetRealOutputDerivatives(f.c, one.as_ptr(), 1, [1].as_ptr(), null_mut());
        f.assert_refused(s, &["value[] is NULL with nvr > 0"]);
        assert_eq!(
            l.fmi2GetRealOutputDerivatives(f.c, null(), 0, null(), null_mut()),
            OK
        );
    }
    assert_eq!(snapshot(&f), before);
    // not before initialization (the standard's table), with a message naming the state
    let mut g = Fmu::new("get-derivative-early", false);
    let (s, _) = g.get_output_derivatives(&one, &[1]);
    g.assert_refused(
        s,
        &["fmi2GetRealOutputDerivatives: not allowed in state instantiated"],
    );
    assert_eq!(g.enter(), OK);
    let (s, _) = g.get_output_derivatives(&one, &[1]);
    g.assert_refused(s, &["not allowed in state initializationMode"]);
}

#[test]
fn refusals_leave_the_run_exact() {
    // a run with every kind of refused derivative call in between gives the reference result
    let reference = {
        let f = Fmu::initialized("derivative-reference");
        f.run(0.0, 2.0, 0.05);
        f.all_bits()
    };
    let f = Fmu::new("derivative-hostile", false);
    let hostile = |f: &Fmu| {
        f.set_input_derivatives(&[vr::EXTERNAL_FORCE], &[2], &[1.0]);
        f.set_input_derivatives(
            &[vr::EXTERNAL_FORCE, vr::EXTERNAL_FORCE],
            &[1, 1],
            &[5.0, f64::NAN],
        );
        f.set_input_derivatives(&[vr::TRAMCAR_MASS], &[1], &[1.0]);
        f.get_output_derivatives(&[vr::ROPE_FORCE], &[1]);
        f.get_output_derivatives(&[vr::TRAMCAR_POSITION], &[3]);
    };
    hostile(&f);
    assert_eq!(
        f.setup(
            Some(MODEL_INFO.default_tolerance),
            0.0,
            Some(MODEL_INFO.default_stop_time)
        ),
        OK
    );
    assert_eq!(f.enter(), OK);
    hostile(&f);
    assert_eq!(f.exit(), OK);
    let mut t = 0.0;
    for k in 0..40 {
        hostile(&f);
        assert_eq!(f.step(t, 0.05), OK);
        t = (k + 1) as f64 * 0.05;
    }
    assert_eq!(f.all_bits(), reference);
}
