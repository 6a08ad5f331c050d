//! The outputs at t = 0 through the C ABI (issue 16): the mode a run starts in (car held by
//! track stiction or moving, rollers stuck, rope slack or taut) is settled with the parameters
//! and the external force set in initialization mode before any output is reported: in
//! initialization mode's calculated values and after fmi2ExitInitializationMode
//! (Co-Simulation), in the derivatives and event indicators after the initial event iteration
//! (Model Exchange). The outputs at t = 0 are those of the mode the first step uses.

mod common;

use common::*;

/// Index of the car velocity among the Model Exchange states (so that of the acceleration
/// among the derivatives).
const VELOCITY: usize = 1;

/// An instance of `fmu` set up for the default experiment, in initialization mode with
/// `reals` set.
fn initializing(fmu: Fmu, reals: &[(u32, f64)]) -> Fmu {
    assert_eq!(
        fmu.setup(Some(MODEL_INFO.default_tolerance), 0.0, Some(10.0)),
        OK
    );
    assert_eq!(fmu.enter(), OK);
    for &(v, x) in reals {
        assert_eq!(fmu.set_reals(&[v], &[x]), OK);
    }
    fmu
}

/// The outputs that tell the mode: acceleration, velocity, slipping, slack, arrested.
fn mode_outputs(f: &Fmu) -> (f64, f64, [bool; 3]) {
    (
        f.real(vr::TRAMCAR_ACCELERATION),
        f.real(vr::TRAMCAR_VELOCITY),
        [
            f.boolean(vr::ABSORBER_SLIPPING),
            f.boolean(vr::ROPE_SLACK),
            f.boolean(vr::ARRESTED),
        ],
    )
}

/// Co-Simulation: the mode outputs in initialization mode and after its exit (equal), then
/// the instance, at t = 0.
fn cs_start(reals: &[(u32, f64)]) -> ((f64, f64, [bool; 3]), Fmu) {
    let f = initializing(Fmu::new("start", false), reals);
    let calculated = mode_outputs(&f);
    assert_eq!(f.exit(), OK);
    let after = mode_outputs(&f);
    assert_eq!(
        calculated.0.to_bits(),
        after.0.to_bits(),
        "initialization mode's calculated acceleration"
    );
    assert_eq!(calculated, after);
    (after, f)
}

/// Model Exchange, in continuousTimeMode at t = 0 after the initial event iteration: the
/// derivatives, the event indicators and the acceleration output.
fn me_start(reals: &[(u32, f64)]) -> (Vec<f64>, Vec<f64>, f64) {
    let f = initializing(Fmu::new_me("start-me", false), reals);
    assert_eq!(f.exit(), OK);
    let (s, info) = f.new_discrete_states();
    assert_eq!(s, OK);
    assert_eq!(info.newDiscreteStatesNeeded, 0);
    assert_eq!(f.enter_continuous_time_mode(), OK);
    // every mode holds (the last indicator, the rate of the rope force, is 0 where the rope
    // force starts from 0 at t = 0)
    let z = f.indicators();
    let (modes, rate) = z.split_at(z.len() - 1);
    assert!(
        modes.iter().all(|&z| z > 0.0) && rate[0] >= 0.0,
        "indicators at t = 0: {z:?}"
    );
    (f.derivatives(), z, f.real(vr::TRAMCAR_ACCELERATION))
}

const AT_REST: [(u32, f64); 2] = [
    (vr::TRAMCAR_START_POSITION, -20.0),
    (vr::TRAMCAR_INITIAL_VELOCITY, 0.0),
];

/// (m g sin a + F - sign f m g cos a) / m for the default car.
fn approach_acceleration(angle_deg: f64, force: f64, sign: f64) -> f64 {
    let (m, g, f) = (3000.0_f64, 9.81_f64, 0.015_f64);
    let a = angle_deg.to_radians();
    (m * g * a.sin() + force - sign * f * m * g * a.cos()) / m
}

#[test]
fn a_car_held_at_rest_reports_no_acceleration_at_t0_or_after() {
    // the hoist's 10 kN uphill and the track stiction hold the car (the case)
    let reals = [AT_REST[0], AT_REST[1], (vr::EXTERNAL_FORCE, -1e4)];
    let ((acc, v, [slipping, slack, arrested]), f) = cs_start(&reals);
    assert_eq!((acc, v), (0.0, 0.0));
    assert!(!slipping && !slack && !arrested);
    let mut t = 0.0;
    for h in [1e-9, 0.01, 1.0] {
        assert_eq!(f.step(t, h), OK);
        t += h;
        assert_eq!(
            (
                f.real(vr::TRAMCAR_ACCELERATION),
                f.real(vr::TRAMCAR_VELOCITY),
                f.real(vr::TRAMCAR_POSITION)
            ),
            (0.0, 0.0, -20.0),
            "t = {t}"
        );
    }
    let (dx, _, acc) = me_start(&reals);
    assert_eq!((dx[VELOCITY], acc), (0.0, 0.0));
    assert!(dx.iter().all(|&d| d == 0.0), "{dx:?}");

    // the same force set only after the initialization, still at t = 0: gravity alone
    // released the car, the force holds it again at once
    let ((acc, ..), f) = cs_start(&AT_REST);
    assert!(acc > 0.0);
    assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[-1e4]), OK);
    assert_eq!(f.real(vr::TRAMCAR_ACCELERATION), 0.0);
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!(f.real(vr::TRAMCAR_POSITION), -20.0);
    // Model Exchange: set in event mode, before the initial event iteration
    let f = initializing(Fmu::new_me("start-me", false), &AT_REST);
    assert_eq!(f.exit(), OK);
    assert_eq!(f.set_reals(&[vr::EXTERNAL_FORCE], &[-1e4]), OK);
    assert_eq!(f.new_discrete_states().0, OK);
    assert_eq!(f.enter_continuous_time_mode(), OK);
    assert_eq!(f.derivatives()[VELOCITY], 0.0);
    assert!(
        f.indicators().iter().all(|&z| z > 0.0),
        "{:?}",
        f.indicators()
    );
}

#[test]
fn a_car_released_at_t0_accelerates_from_t0() {
    for (reals, expected) in [
        // on a flat shaft the stiction holds the car; 1 kN downhill releases it
        (
            vec![
                AT_REST[0],
                AT_REST[1],
                (vr::SHAFT_ANGLE, 0.5),
                (vr::EXTERNAL_FORCE, 1000.0),
            ],
            approach_acceleration(0.5, 1000.0, 1.0),
        ),
        // gravity alone releases it
        (AT_REST.to_vec(), approach_acceleration(20.0, 0.0, 1.0)),
        // 20 kN uphill pull it up against gravity
        (
            vec![AT_REST[0], AT_REST[1], (vr::EXTERNAL_FORCE, -2e4)],
            approach_acceleration(20.0, -2e4, -1.0),
        ),
    ] {
        let ((acc, v, flags), f) = cs_start(&reals);
        assert!(
            (acc - expected).abs() < 1e-12 * expected.abs(),
            "{reals:?}: {acc} vs {expected}"
        );
        assert_eq!((v, flags), (0.0, [false; 3]));
        // the value just after the start is the same (constant force, no rope yet)
        assert_eq!(f.step(0.0, 0.01), OK);
        assert_eq!(f.real(vr::TRAMCAR_ACCELERATION).to_bits(), acc.to_bits());
        let (dx, _, acc_me) = me_start(&reals);
        assert_eq!(dx[VELOCITY].to_bits(), acc.to_bits(), "{reals:?}");
        assert_eq!(acc_me.to_bits(), acc.to_bits());
    }
}

#[test]
fn a_car_at_the_door_at_t0_is_braked_from_t0() {
    for force in [0.0, -3000.0] {
        // the default: the car hits the door at 5 m/s at t = 0
        let reals = [(vr::EXTERNAL_FORCE, force)];
        let ((acc, v, flags), f) = cs_start(&reals);
        // after the impact: car and door move on together, rope taut, rollers stuck
        assert_eq!(v, 5.0 * 3000.0 / 3200.0);
        assert_eq!(flags, [false; 3]);
        assert!((f.real(vr::ROPE_FORCE) - 2000.0).abs() < 1e-9);
        // the same mode just after, the acceleration continuous (linear extrapolation)
        let h = 1e-9;
        assert_eq!(f.step(0.0, h), OK);
        let (a1, _, flags1) = mode_outputs(&f);
        assert_eq!(flags1, flags);
        assert_eq!(f.step(h, h), OK);
        let a2 = f.real(vr::TRAMCAR_ACCELERATION);
        assert!(
            ((2.0 * a1 - a2) - acc).abs() < 1e-9 * acc.abs(),
            "{force}: {acc} vs {}",
            2.0 * a1 - a2
        );
        let (dx, z, acc_me) = me_start(&reals);
        assert_eq!(dx[VELOCITY].to_bits(), acc.to_bits(), "{force}");
        assert_eq!(acc_me.to_bits(), acc.to_bits());
        // braking: the impact indicator is no longer active
        assert_eq!(z[0], 1.0);
    }
    // at rest at the door on a rope without pretension: gravity releases the car, which
    // stretches the straight rope from t = 0 on (not slack at t = 0, not slack after)
    let reals = [(vr::TRAMCAR_INITIAL_VELOCITY, 0.0), (vr::ROPE_PRELOAD, 0.0)];
    let ((acc, v, flags), f) = cs_start(&reals);
    assert_eq!((v, flags), (0.0, [false; 3]));
    assert!(acc > 0.0);
    assert_eq!(f.step(0.0, 1e-9), OK);
    assert_eq!(mode_outputs(&f).2, flags);
    let (dx, _, acc_me) = me_start(&reals);
    assert_eq!(dx[VELOCITY].to_bits(), acc.to_bits());
    assert_eq!(acc_me.to_bits(), acc.to_bits());
}
