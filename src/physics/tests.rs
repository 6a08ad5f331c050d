//! Physics checks: closed forms, energy balance, an independent tight-tolerance integration,
//! the reference figures of docs/MODEL.md, scenarios with a known outcome, cut independence.

use super::*;

fn run(p: Params, t_end: f64) -> Arrest {
    run_tol(p, t_end, Arrest::DEFAULT_TOLERANCE)
}

fn run_tol(p: Params, t_end: f64, rtol: f64) -> Arrest {
    let mut a = Arrest::new(p, rtol).unwrap();
    a.advance_to(t_end, &mut |_| {}).unwrap();
    a
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn cell(mass: f64, velocity: f64) -> Params {
    Params {
        mass,
        initial_velocity: velocity,
        ..Params::default()
    }
}

#[test]
fn reference_figures_of_model_md() {
    let o = run(cell(5000.0, 7.0), 10.0).outputs();
    assert!(o.arrested);
    assert!(
        (o.braking_distance - 9.8).abs() < 0.1,
        "{}",
        o.braking_distance
    );
    assert!(rel(o.peak_rope_force, 61e3) < 0.02, "{}", o.peak_rope_force);
    assert!((o.arrest_time - 3.0).abs() < 0.06, "{}", o.arrest_time);
    let o = run(cell(1000.0, 3.0), 10.0).outputs();
    assert!(o.arrested);
    assert!(
        (o.braking_distance - 0.14).abs() < 0.005,
        "{}",
        o.braking_distance
    );
}

#[test]
fn default_grid_agrees_with_the_closed_form_within_two_percent() {
    for mass in [1000.0, 2000.0, 3000.0, 4000.0, 5000.0] {
        for velocity in [3.0, 4.0, 5.0, 6.0, 7.0] {
            let p = cell(mass, velocity);
            let a = run(p, 10.0);
            let o = a.outputs();
            let s = p.estimated_braking_distance();
            assert!(o.arrested, "{mass} kg {velocity} m/s not arrested");
            assert!(
                rel(o.braking_distance, s) < 0.02,
                "{mass} kg {velocity} m/s: simulated {} vs closed form {s}",
                o.braking_distance
            );
            // the car first stops before it is finally held
            assert!(o.arrest_time > 0.0 && o.arrest_time < 10.0);
            assert!(o.peak_rope_force < p.rope_breaking_force);
        }
    }
}

#[test]
fn energy_balance_closes_over_whole_arrests() {
    let scenarios = [
        Params::default(),
        cell(5000.0, 7.0),
        cell(1000.0, 3.0),
        Params {
            start_position: -12.0,
            initial_velocity: 0.0,
            ..Params::default()
        },
        Params {
            friction_fade: 2e-3,
            heat_capacity: 2000.0,
            ..Params::default()
        },
        Params {
            rope_breaking_force: 30e3,
            ..Params::default()
        },
        Params {
            shaft_angle_deg: 45.0,
            mass: 5000.0,
            rope_reserve: 3.0,
            ..Params::default()
        },
        Params {
            rope_preload: 0.0,
            rope_damping: 0.0,
            ..Params::default()
        },
    ];
    for p in scenarios {
        let mut a = Arrest::new(p, 1e-8).unwrap();
        a.set_external_force(-500.0, &mut |_| {}).unwrap();
        for k in 1..=10 {
            a.advance_to(k as f64, &mut |_| {}).unwrap();
            let e = a.energy();
            assert!(
                e.residual().abs() < 1e-6 * e.input(),
                "{p:?} at {k} s: residual {} of {} ({e:?})",
                e.residual(),
                e.input()
            );
            // the neglected dl/dp terms are small next to the energy turned over
            assert!(e.neglected_terms.abs() < 2e-3 * e.input(), "{e:?}");
        }
    }
}

#[test]
fn run_up_reaches_the_door_at_the_closed_form_velocity() {
    for (run_up, angle) in [(10.0, 20.0), (50.0, 12.0), (3.0, 30.0)] {
        let p = Params {
            start_position: -run_up,
            initial_velocity: 0.0,
            shaft_angle_deg: angle,
            ..Params::default()
        };
        let a = run(p, 20.0);
        let expected = p.run_up_velocity(run_up);
        assert!(
            rel(a.impact_velocity(), expected) < 1e-8,
            "{} vs {expected}",
            a.impact_velocity()
        );
        // E = m g L s_e
        let ke = 0.5 * p.mass * a.impact_velocity().powi(2);
        assert!(rel(ke, p.mass * p.gravity * run_up * p.slope_factor()) < 2e-8);
    }
}

#[test]
fn a_car_held_by_track_stiction_stays_put() {
    // f > tan(alpha): the track resistance holds the car at rest
    let p = Params {
        start_position: -5.0,
        initial_velocity: 0.0,
        shaft_angle_deg: 0.5,
        ..Params::default()
    };
    let o = run(p, 10.0).outputs();
    assert_eq!(o.position, -5.0);
    assert_eq!(o.velocity, 0.0);
    assert_eq!(o.braking_distance, 0.0);
}

#[test]
fn tight_tolerance_agrees() {
    for p in [Params::default(), cell(5000.0, 7.0), cell(1000.0, 6.0)] {
        let a = run_tol(p, 10.0, 1e-8).outputs();
        let b = run_tol(p, 10.0, 1e-12).outputs();
        assert!(
            rel(a.braking_distance, b.braking_distance) < 1e-7,
            "{a:?}\n{b:?}"
        );
        assert!(
            rel(a.peak_rope_force, b.peak_rope_force) < 1e-7,
            "{a:?}\n{b:?}"
        );
        assert!(rel(a.arrest_time, b.arrest_time) < 1e-7, "{a:?}\n{b:?}");
    }
}

#[test]
fn the_run_does_not_depend_on_how_it_is_cut() {
    for p in [Params::default(), cell(5000.0, 7.0)] {
        let whole = run(p, 6.0).outputs();
        let mut a = Arrest::new(p, 1e-8).unwrap();
        for k in 1..=6000 {
            a.advance_to(k as f64 * 1e-3, &mut |_| {}).unwrap();
        }
        let cut = a.outputs();
        assert_eq!(cut.time, 6.0);
        for (x, y) in [
            (whole.braking_distance, cut.braking_distance),
            (whole.peak_rope_force, cut.peak_rope_force),
            (whole.peak_deceleration, cut.peak_deceleration),
            (whole.arrest_time, cut.arrest_time),
            (whole.absorbed_energy, cut.absorbed_energy),
            (whole.position, cut.position),
            (whole.payout, cut.payout),
        ] {
            assert!(
                rel(x, y) < 1e-9 || (x - y).abs() < 1e-12,
                "{whole:?}\n{cut:?}"
            );
        }
        assert_eq!(whole.arrested, cut.arrested);
    }
}

#[test]
fn absorbers_that_cannot_hold_slip_until_the_rope_is_exhausted() {
    let p = Params {
        shaft_angle_deg: 60.0,
        mass: 5000.0,
        ..Params::default()
    };
    assert!(p.estimated_braking_distance().is_infinite());
    let mut a = Arrest::new(p, 1e-8).unwrap();
    let mut arrested_ever = false;
    for k in 1..=100 {
        a.advance_to(k as f64 * 0.1, &mut |_| {}).unwrap();
        arrested_ever |= a.outputs().arrested;
    }
    let o = a.outputs();
    assert!(o.exhausted, "{o:?}");
    assert!(!arrested_ever);
    assert!(o.payout >= p.rope_reserve * (1.0 - 1e-9) && o.payout < p.rope_reserve + 1e-6);
    // with the default 180 kN rope the anchored rope catches or breaks: either way not arrested
    // by the absorbers; the car went past the rope reserve
    assert!(o.braking_distance > p.rope_reserve);
}

#[test]
fn a_weak_rope_breaks_at_impact_and_the_car_runs_on() {
    let p = Params {
        rope_breaking_force: 5000.0,
        ..Params::default()
    };
    let mut a = Arrest::new(p, 1e-8).unwrap();
    a.advance_to(0.05, &mut |_| {}).unwrap();
    let o = a.outputs();
    assert!(o.broken && o.slack);
    assert_eq!(o.rope_force, 0.0);
    // it broke at its breaking force, within a few milliseconds of the impact
    assert!(
        rel(o.peak_rope_force, 5000.0) < 1e-9,
        "{}",
        o.peak_rope_force
    );
    a.advance_to(5.0, &mut |_| {}).unwrap();
    let o = a.outputs();
    assert!(!o.arrested && o.velocity > 10.0, "{o:?}");
}

#[test]
fn fade_lengthens_the_braking_distance() {
    let base = run(Params::default(), 10.0).outputs();
    let faded = run(
        Params {
            friction_fade: 5e-3,
            heat_capacity: 1000.0,
            ..Params::default()
        },
        10.0,
    )
    .outputs();
    assert!(
        faded.braking_distance > base.braking_distance * 1.05,
        "{base:?}\n{faded:?}"
    );
    assert!(faded.plate_temperature > base.plate_temperature);
    // the plates heat up by the absorbed energy over the heat capacity
    let p = Params::default();
    let heat = base.absorbed_energy / (p.n() * p.heat_capacity);
    assert!(rel(base.plate_temperature - p.ambient_temperature, heat) < 1e-7);
}

#[test]
fn a_large_pretension_shortens_the_slip() {
    let base = run(Params::default(), 10.0).outputs();
    let tight = run(
        Params {
            rope_preload: 12e3,
            ..Params::default()
        },
        10.0,
    )
    .outputs();
    assert!(tight.arrested);
    // less stretch needed before break-away, so a shorter distance
    assert!(tight.braking_distance < base.braking_distance);
    let p = Params {
        rope_preload: 12e3,
        ..Params::default()
    };
    assert!(rel(tight.braking_distance, p.estimated_braking_distance()) < 0.02);
}

#[test]
fn a_slack_start_takes_up_the_rope_first() {
    // no pretension and a run-up: the rope is just straight at impact
    let p = Params {
        rope_preload: 0.0,
        start_position: -2.0,
        initial_velocity: 3.0,
        ..Params::default()
    };
    let mut a = Arrest::new(p, 1e-8).unwrap();
    let mut log = vec![];
    a.advance_to(10.0, &mut |m| log.push(m.to_string()))
        .unwrap();
    let o = a.outputs();
    assert!(o.arrested, "{o:?}");
    assert!(log.iter().any(|m| m.contains("impact")));
    // an uphill start: car moving away from the door and rope slack for good
    let q = Params {
        rope_preload: 0.0,
        ..Params::default()
    };
    let mut b = Arrest::new(q, 1e-8).unwrap();
    b.set_external_force(-2e5, &mut |_| {}).unwrap();
    b.advance_to(0.5, &mut |_| {}).unwrap();
    let o = b.outputs();
    assert!(o.slack && o.velocity < 0.0 && o.rope_force == 0.0, "{o:?}");
}

#[test]
fn an_uphill_external_force_holds_the_car() {
    let p = Params {
        start_position: -10.0,
        initial_velocity: 0.0,
        ..Params::default()
    };
    let hold = -p.mass * p.gravity * p.shaft_angle().sin();
    let mut a = Arrest::new(p, 1e-8).unwrap();
    a.set_external_force(hold, &mut |_| {}).unwrap();
    a.advance_to(10.0, &mut |_| {}).unwrap();
    let o = a.outputs();
    assert_eq!(o.position, -10.0);
    assert_eq!(o.braking_distance, 0.0);
    // releasing the hoist: the car runs down, hits the door and is arrested
    a.set_external_force(0.0, &mut |_| {}).unwrap();
    a.advance_to(25.0, &mut |_| {}).unwrap();
    let o = a.outputs();
    assert!(o.arrested && o.braking_distance > 0.0, "{o:?}");
    let v = p.run_up_velocity(10.0);
    assert!(rel(a.impact_velocity(), v) < 1e-8);
    assert!(a.impact_time() > 10.0);
}

#[test]
fn saved_state_continues_bit_for_bit() {
    let mut a = Arrest::new(Params::default(), 1e-8).unwrap();
    a.advance_to(0.4321, &mut |_| {}).unwrap();
    let saved = a.clone();
    let mut bytes = vec![];
    a.to_bytes(&mut bytes);
    let mut restored = Arrest::from_bytes(&bytes).unwrap();
    assert_eq!(restored, a);
    a.advance_to(3.0, &mut |_| {}).unwrap();
    restored.advance_to(3.0, &mut |_| {}).unwrap();
    let mut again = saved;
    again.advance_to(3.0, &mut |_| {}).unwrap();
    assert_eq!(a.outputs(), restored.outputs());
    assert_eq!(a.outputs(), again.outputs());
    assert!(Arrest::from_bytes(&bytes[..bytes.len() - 1]).is_err());
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(Arrest::from_bytes(&longer).is_err());
}

#[test]
fn going_back_in_time_is_refused_and_changes_nothing() {
    let mut a = Arrest::new(Params::default(), 1e-8).unwrap();
    a.advance_to(1.0, &mut |_| {}).unwrap();
    let before = a.clone();
    assert!(matches!(
        a.advance_to(0.5, &mut |_| {}),
        Err(SimError::BadTime { .. })
    ));
    assert!(a.advance_to(f64::NAN, &mut |_| {}).is_err());
    assert!(a.set_external_force(f64::INFINITY, &mut |_| {}).is_err());
    assert_eq!(a, before);
}

#[test]
fn events_come_in_time_order_and_the_absorbers_stick_at_the_end() {
    let mut a = Arrest::new(cell(5000.0, 7.0), 1e-8).unwrap();
    let mut log = vec![];
    a.advance_to(10.0, &mut |m| log.push(m.to_string()))
        .unwrap();
    let times: Vec<f64> = log
        .iter()
        .map(|m| {
            m.trim_start_matches("t = ")
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "{log:#?}");
    assert!(log.iter().any(|m| m.contains("break away")));
    assert!(log.iter().any(|m| m.contains("stop and stick")));
    assert!(log.iter().any(|m| m.contains("first stop")));
    let o = a.outputs();
    assert!(o.arrested && !o.slipping);
    // held: the rope carries the gravity drive within the track stiction band
    let p = cell(5000.0, 7.0);
    let n_t = p.n() * o.rope_force;
    let band = p.travel_resistance * p.combined_mass() * p.gravity * p.shaft_angle().cos();
    let drive = p.combined_mass() * p.gravity * p.shaft_angle().sin();
    assert!(
        (drive - n_t).abs() <= band * (1.0 + 1e-9),
        "{n_t} vs {drive} ± {band}"
    );
}

/// An independent integration written straight from docs/MODEL.md's equations: classic fixed-step
/// RK4, the rope law with its clamp written as one formula, the stick/slip switches tested
/// after each step. Crude but independent of the production integrator, event location and
/// frozen-mode logic; it runs from the impact to the first stop of the car.
fn reference_first_stop(p: &Params, h: f64) -> (f64, f64, f64) {
    let n = p.n();
    let m_total = p.mass + p.door_mass;
    let a = p.shaft_angle_deg.to_radians();
    let fk =
        p.friction_surfaces as f64 * p.friction_coefficient * p.spring_preload * p.friction_radius
            / p.roller_radius;
    let fs = p.static_friction_ratio * fk;
    let e0 = p.rope_preload * p.rope_free_length / p.rope_axial_stiffness;
    let jr = p.roller_inertia / (p.roller_radius * p.roller_radius);
    // returns (v', w', T, H) for state s = [x, v, p, w]
    let f = |s: [f64; 4], slipping: bool| -> (f64, f64, f64, f64) {
        let l = p.rope_free_length + s[2];
        let k = p.rope_axial_stiffness / l;
        let mr = p.rope_linear_density * l;
        let fc = k * (s[0] - s[2] + e0);
        let t = if fc <= 0.0 {
            0.0
        } else {
            fc + (p.rope_damping * (s[1] - s[3])).clamp(-fc, fc)
        };
        let drive = m_total * p.gravity * (a.sin() - p.travel_resistance * a.cos());
        let (m11, m12, m22) = (m_total + n * mr / 3.0, n * mr / 6.0, n * (jr + mr / 3.0));
        if slipping {
            let (f1, f2) = (drive - n * t, n * (t - fk));
            let det = m11 * m22 - m12 * m12;
            let (dv, dw) = ((m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det);
            (dv, dw, t, 0.0)
        } else {
            let dv = (drive - n * t) / m11;
            (dv, 0.0, t, t - mr / 6.0 * dv)
        }
    };
    let deriv = |s: [f64; 4], slipping: bool| {
        let (dv, dw, _, _) = f(s, slipping);
        [s[1], dv, if slipping { s[3] } else { 0.0 }, dw]
    };
    let mut s = [0.0, p.mass * p.initial_velocity / m_total, 0.0, 0.0];
    let mut slipping = false;
    let mut t = 0.0;
    let mut peak = 0.0f64;
    loop {
        let k1 = deriv(s, slipping);
        let add = |s: [f64; 4], k: [f64; 4], c: f64| std::array::from_fn(|i| s[i] + c * k[i]);
        let k2 = deriv(add(s, k1, h / 2.0), slipping);
        let k3 = deriv(add(s, k2, h / 2.0), slipping);
        let k4 = deriv(add(s, k3, h), slipping);
        let prev = s;
        for i in 0..4 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
        if s[1] <= 0.0 {
            // first stop: interpolate the crossing linearly inside the last step
            let frac = prev[1] / (prev[1] - s[1]);
            let x = prev[0] + frac * (s[0] - prev[0]);
            return (x, t - h + frac * h, peak);
        }
        if slipping && s[3] <= 0.0 {
            s[3] = 0.0;
            slipping = f(s, false).3 > fs;
        } else if !slipping && f(s, false).3 > fs {
            slipping = true;
        }
        peak = peak.max(f(s, slipping).2);
    }
}

#[test]
fn an_independent_fixed_step_integration_agrees() {
    for p in [Params::default(), cell(5000.0, 7.0), cell(2000.0, 4.0)] {
        let (x_stop, t_stop, peak) = reference_first_stop(&p, 2e-6);
        let o = run(p, 10.0).outputs();
        assert!(
            rel(o.braking_distance, x_stop) < 1e-5,
            "{} vs {x_stop}",
            o.braking_distance
        );
        assert!(
            rel(o.arrest_time, t_stop) < 1e-5,
            "{} vs {t_stop}",
            o.arrest_time
        );
        // the reference switches stick/slip only at step ends (an O(h) timing error that shows
        // most in the peak force, which follows the break-away closely)
        assert!(
            rel(o.peak_rope_force, peak) < 1e-4,
            "{} vs {peak}",
            o.peak_rope_force
        );
    }
}

#[test]
fn a_ramped_force_releases_a_held_car_at_the_stiction_limit() {
    let p = Params {
        start_position: -20.0,
        initial_velocity: 0.0,
        shaft_angle_deg: 0.5,
        ..Params::default()
    };
    let mut a = Arrest::new(p, 1e-8).unwrap();
    let slope = 100.0; // N/s, downhill
    a.set_input(0.0, slope, &mut |_| {}).unwrap();
    let mut log = vec![];
    a.advance_to(4.0, &mut |m| log.push(m.to_string())).unwrap();
    let a_sin = p.mass * p.gravity * p.shaft_angle().sin();
    let limit = p.travel_resistance * p.mass * p.gravity * p.shaft_angle().cos();
    let expected = (limit - a_sin) / slope;
    let release = log
        .iter()
        .find(|m| m.contains("breaks loose"))
        .expect("released");
    let t: f64 = release
        .trim_start_matches("t = ")
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (t - expected).abs() < 1e-8,
        "released at {t}, expected {expected}"
    );
    assert!(a.outputs().velocity > 0.0);
    let e = a.energy();
    assert!(
        e.external_work > 0.0 && e.residual().abs() < 1e-6 * e.input(),
        "{e:?}"
    );
}

#[test]
fn rates_are_the_time_derivatives_of_the_outputs() {
    let mut a = Arrest::new(Params::default(), 1e-10).unwrap();
    a.advance_to(0.3, &mut |_| {}).unwrap();
    let (o0, r) = (a.outputs(), a.rates());
    let h = 1e-6;
    a.advance_to(0.3 + h, &mut |_| {}).unwrap();
    let o1 = a.outputs();
    let fd = |x1: f64, x0: f64| (x1 - x0) / h;
    assert!(o0.slipping, "the absorbers slip at 0.3 s");
    assert!(rel(fd(o1.position, o0.position), r.velocity) < 1e-5);
    assert!(rel(fd(o1.velocity, o0.velocity), r.acceleration) < 1e-4);
    assert!(rel(fd(o1.payout, o0.payout), r.payout_speed) < 1e-5);
    assert!(rel(fd(o1.absorbed_energy, o0.absorbed_energy), r.absorbed_power) < 1e-4);
    assert!(
        rel(
            fd(o1.plate_temperature, o0.plate_temperature),
            r.heating_rate
        ) < 1e-4
    );
    assert!(
        rel(
            fd(o1.braking_distance, o0.braking_distance),
            r.braking_distance_rate
        ) < 1e-5
    );
    assert_eq!(r.acceleration, o0.acceleration);
}

/// What one event of `me_run` did: the mode switched, the states jumped, and whether the
/// update asked for a restart of the integrator.
#[derive(Debug)]
struct MeEvent {
    switched: bool,
    jumped: bool,
    restart: bool,
}

/// A minimal Model-Exchange master: fixed-step RK4 on `me_derivatives`, an indicator that turns
/// negative is located by bisection of the last step, then `me_event_update`.
fn me_run(p: Params, t_end: f64, h: f64) -> Arrest {
    me_run_events(p, t_end, h).0
}

/// `me_run`, with what each event did.
fn me_run_events(p: Params, t_end: f64, h: f64) -> (Arrest, Vec<MeEvent>) {
    let mut events = Vec::new();
    let mut a = Arrest::new(p, 1e-8).unwrap();
    let deriv = |a: &mut Arrest, t: f64, y: &[f64; NS]| {
        a.me_set(t, y).unwrap();
        a.me_derivatives()
    };
    let rk4 = |a: &mut Arrest, t: f64, y: [f64; NS], h: f64| {
        let k1 = deriv(a, t, &y);
        let y2: [f64; NS] = std::array::from_fn(|i| y[i] + h / 2.0 * k1[i]);
        let k2 = deriv(a, t + h / 2.0, &y2);
        let y3: [f64; NS] = std::array::from_fn(|i| y[i] + h / 2.0 * k2[i]);
        let k3 = deriv(a, t + h / 2.0, &y3);
        let y4: [f64; NS] = std::array::from_fn(|i| y[i] + h * k3[i]);
        let k4 = deriv(a, t + h, &y4);
        let y1: [f64; NS] =
            std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        a.me_set(t + h, &y1).unwrap();
        y1
    };
    let mut t = 0.0;
    while t < t_end - 1e-12 {
        let y0 = a.me_states();
        let z0 = a.me_event_indicators();
        let step = h.min(t_end - t);
        rk4(&mut a, t, y0, step);
        // a sign change either way, as FMI masters see events; and between events no
        // indicator is exactly zero (issue 21: CVode warns about, and can mislocate, a root
        // function that is identically zero)
        let crossed = |a: &Arrest| {
            let z = a.me_event_indicators();
            assert!(
                z.iter().all(|&z| z != 0.0),
                "an event indicator is exactly 0 between events at t = {}: {z:?}",
                a.t
            );
            z.iter().zip(&z0).any(|(z, z0)| (*z0 > 0.0) != (*z > 0.0))
        };
        if crossed(&a) {
            // bisect on the step length: [lo, hi] with no crossing at lo, a crossing at hi
            let (mut lo, mut hi) = (0.0, step);
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                rk4(&mut a, t, y0, mid);
                if crossed(&a) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            rk4(&mut a, t, y0, hi);
            t += hi;
            a.me_completed_step();
            let (mode, y) = (a.mode(), a.me_states());
            let restart = a.me_event_update(&mut |_| {}).unwrap();
            events.push(MeEvent {
                switched: a.mode() != mode,
                jumped: a.me_states() != y,
                restart,
            });
        } else {
            t += step;
            a.me_completed_step();
        }
    }
    (a, events)
}

#[test]
fn the_model_exchange_view_reproduces_the_co_simulation_run() {
    for p in [Params::default(), cell(5000.0, 7.0)] {
        let cs = run(p, 6.0).outputs();
        let me = me_run(p, 6.0, 2e-4).outputs();
        assert_eq!(me.arrested, cs.arrested);
        assert!(
            rel(me.braking_distance, cs.braking_distance) < 1e-6,
            "{me:?}\n{cs:?}"
        );
        assert!(rel(me.arrest_time, cs.arrest_time) < 1e-6, "{me:?}\n{cs:?}");
        // peaks are sampled at the master's steps in Model Exchange
        assert!(
            rel(me.peak_rope_force, cs.peak_rope_force) < 1e-4,
            "{me:?}\n{cs:?}"
        );
        assert!(rel(me.absorbed_energy, cs.absorbed_energy) < 1e-6);
    }
}

/// Issue 21: the event update asks the master to restart its integrator (the flag that
/// becomes valuesOfContinuousStatesChanged) at every switch of the mode, also when the states
/// do not jump (the right-hand side does), and not at an event that switches nothing (a
/// rope-force peak).
#[test]
fn the_event_update_asks_for_a_restart_at_every_mode_switch_and_only_there() {
    let (_, events) = me_run_events(Params::default(), 3.0, 2e-4);
    for e in &events {
        assert_eq!(e.restart, e.switched || e.jumped, "{e:?}");
    }
    // the kinds of events of the default run: a switch without a jump (break-away, slack and
    // taut, the clamps), a switch with one (the impact), a peak that switches nothing
    assert!(events.iter().any(|e| e.switched && !e.jumped), "{events:?}");
    assert!(events.iter().any(|e| e.jumped), "{events:?}");
    assert!(events.iter().any(|e| !e.restart), "{events:?}");
}

/// Issue 21: with car and rollers held (arrested) the tension rate is exactly 0; its indicator
/// is then the inactive constant, and no indicator is 0.
#[test]
fn no_event_indicator_sits_on_zero_while_the_car_is_held() {
    let a = run(Params::default(), 8.0);
    let m = a.mode();
    assert!(
        matches!((m.car, m.roller), (Car::Stuck, Roller::Stuck)),
        "{m:?}"
    );
    let z = a.me_event_indicators();
    assert!(z.iter().all(|&z| z != 0.0), "{z:?}");
    assert_eq!(z[EVENT_INDICATORS - 1], 1.0);
}

#[test]
fn model_exchange_indicators_are_positive_after_every_event_update() {
    let mut a = Arrest::new(Params::default(), 1e-8).unwrap();
    assert!(a.me_event_indicators().iter().all(|&z| z >= 0.0));
    // put the car past a stop: v slightly negative while moving downhill
    let mut y = a.me_states();
    y[state::VELOCITY] = -1e-9;
    a.me_set(0.5, &y).unwrap();
    assert!(a.me_event_indicators().iter().any(|&z| z < 0.0));
    let changed = a.me_event_update(&mut |_| {}).unwrap();
    assert!(changed);
    // every mode indicator holds again (the last one, dT/dt, may have either sign)
    let z = a.me_event_indicators();
    assert!(z[..EVENT_INDICATORS - 1].iter().all(|&z| z >= 0.0), "{z:?}");
    assert!(a.me_set(0.6, &[f64::NAN; NS]).is_err());
}

/// The peaks come from the rates at the segment ends and a located interior maximum: they must
/// agree with the largest value met when the run is read at fine intervals. The sampled
/// maximum lies below the true one by at most about |second difference| / 8 at the sample
/// maximum (a parabola through its neighbours), which bounds the difference from above.
#[test]
fn peaks_agree_with_a_finely_sampled_maximum() {
    /// Largest sample and the curvature bound there (from the neighbouring samples).
    #[derive(Default)]
    struct Sampled {
        prev: [f64; 2],
        max: f64,
        bound: f64,
    }
    impl Sampled {
        fn push(&mut self, v: f64) {
            let [a, b] = self.prev;
            if b >= self.max && b >= a && b >= v {
                self.max = b;
                self.bound = (a - 2.0 * b + v).abs() / 8.0;
            }
            self.prev = [b, v];
        }
    }
    for (mass, velocity) in [(3000.0, 5.0), (1000.0, 3.0), (5000.0, 7.0), (1000.0, 7.0)] {
        let p = cell(mass, velocity);
        let mut a = Arrest::new(p, Arrest::DEFAULT_TOLERANCE).unwrap();
        let dt = 2e-5;
        let (mut force, mut decel) = (Sampled::default(), Sampled::default());
        let mut t = 0.0;
        while t < 1.5 * p.estimated_braking_distance() / velocity + 0.5 {
            t += dt;
            a.advance_to(t, &mut |_| {}).unwrap();
            let o = a.outputs();
            force.push(o.rope_force);
            decel.push(-o.acceleration);
            // the running peaks never fall below what has been met
            assert!(o.peak_rope_force >= o.rope_force, "{t}: {o:?}");
            assert!(o.peak_deceleration >= -o.acceleration, "{t}: {o:?}");
        }
        let o = a.outputs();
        for (name, peak, s) in [
            ("rope force", o.peak_rope_force, &force),
            ("deceleration", o.peak_deceleration, &decel),
        ] {
            assert!(
                peak >= s.max * (1.0 - 1e-12) && peak <= s.max + 2.0 * s.bound + 1e-9 * s.max,
                "{mass} kg {velocity} m/s, {name}: {peak} vs sampled {} (+ {})",
                s.max,
                s.bound
            );
        }
        // and one call gives the same peaks as the fine cut
        let one = run(p, t).outputs();
        assert_eq!(one.peak_rope_force, o.peak_rope_force);
        assert_eq!(one.peak_deceleration, o.peak_deceleration);
    }
}

/// The start of a run (issue 16): the mode at t = 0 is the one the first step uses, with the
/// external force set at the start, so that the outputs at t = 0 agree with the motion after.
fn started(p: Params, force: f64) -> Arrest {
    let mut a = Arrest::new(p, Arrest::DEFAULT_TOLERANCE).unwrap();
    a.set_external_force(force, &mut |_| {}).unwrap();
    a
}

#[test]
fn a_car_held_at_rest_by_the_force_set_at_the_start_does_not_accelerate_at_t0() {
    let p = Params {
        start_position: -20.0,
        initial_velocity: 0.0,
        ..Params::default()
    };
    // the hoist holds the car: gravity 10065 N downhill, 10 kN uphill, stiction 414 N
    let mut a = started(p, -1e4);
    assert_eq!(a.mode().car, Car::Stuck);
    let o = a.outputs();
    assert_eq!((o.acceleration, a.rates().acceleration), (0.0, 0.0));
    assert!(!o.slipping && !o.arrested, "{o:?}");
    let mut events = vec![];
    for t in [1e-9, 0.01, 1.0, 10.0] {
        a.advance_to(t, &mut |m| events.push(m.to_string()))
            .unwrap();
        let o = a.outputs();
        assert_eq!(
            (o.position, o.velocity, o.acceleration),
            (-20.0, 0.0, 0.0),
            "{t}"
        );
    }
    assert!(events.is_empty(), "{events:?}");
    // at rest at the door, gravity alone (less the pretension) would release it, 8.5 kN
    // uphill hold it: held from t = 0 on, and no stop of a moving car (arrestTime stays 0)
    let door = Params {
        initial_velocity: 0.0,
        ..Params::default()
    };
    let mut a = started(door, -8500.0);
    assert_eq!(a.mode().car, Car::Stuck);
    assert_eq!(a.outputs().acceleration, 0.0);
    a.advance_to(1.0, &mut |_| {}).unwrap();
    let o = a.outputs();
    assert_eq!((o.position, o.acceleration, o.arrest_time), (0.0, 0.0, 0.0));
}

#[test]
fn a_car_released_by_the_force_set_at_the_start_accelerates_from_t0() {
    let held = Params {
        start_position: -20.0,
        initial_velocity: 0.0,
        shaft_angle_deg: 0.5,
        ..Params::default()
    };
    let free = Params {
        shaft_angle_deg: 20.0,
        ..held
    };
    // released downhill by the force (gravity alone cannot: 257 N < 414 N), and pulled uphill
    // against gravity (which alone releases the car downhill)
    for (p, force, dir) in [
        (held, 1000.0, Dir::Downhill),
        (free, 0.0, Dir::Downhill),
        (free, -2e4, Dir::Uphill),
    ] {
        let mut a = started(p, force);
        assert_eq!(a.mode().car, Car::Moving(dir), "{force}");
        let drive = p.mass * p.gravity * p.shaft_angle().sin() + force;
        let resistance = p.travel_resistance * p.mass * p.gravity * p.shaft_angle().cos();
        let expected = (drive - dir.sign() * resistance) / p.mass;
        let a0 = a.outputs().acceleration;
        assert!(rel(a0, expected) < 1e-12, "{force}: {a0} vs {expected}");
        assert_eq!(a.rates().acceleration, a0);
        a.advance_to(0.01, &mut |_| {}).unwrap();
        let o = a.outputs();
        assert_eq!(o.acceleration, a0, "{force}");
        assert!(rel(o.velocity, a0 * 0.01) < 1e-9, "{force}: {o:?}");
    }
}

#[test]
fn a_car_at_the_door_at_t0_is_braked_from_t0() {
    // without pretension the rope is straight at t = 0: stretched at once by a moving car, and
    // by a car at rest that gravity (or the force) releases
    let straight = Params {
        rope_preload: 0.0,
        ..Params::default()
    };
    let at_rest = Params {
        initial_velocity: 0.0,
        ..straight
    };
    for (p, force) in [
        (Params::default(), 0.0),
        (Params::default(), -3000.0),
        (Params::default(), 3000.0),
        (straight, 0.0),
        (at_rest, 0.0),
        (at_rest, -9000.0),
    ] {
        let a = started(p, force);
        assert_eq!(a.mode().phase, Phase::Braking);
        assert_eq!(a.impact_time(), 0.0);
        let o0 = a.outputs();
        assert_eq!(o0.velocity, p.velocity_after_impact(p.initial_velocity));
        assert!(!o0.slack && !o0.arrested, "{force}: {o0:?}");
        // the outputs at t = 0 are the limits of those just after (the acceleration
        // extrapolated linearly from two instants after)
        let mut b = a.clone();
        let h = 1e-9;
        let mut events = vec![];
        b.advance_to(h, &mut |m| events.push(m.to_string()))
            .unwrap();
        let o1 = b.outputs();
        assert_eq!(b.mode(), a.mode(), "{p:?} {force}");
        assert!(events.is_empty(), "{p:?} {force}: {events:?}");
        assert_eq!(
            (o0.slipping, o0.slack, o0.arrested),
            (o1.slipping, o1.slack, o1.arrested)
        );
        b.advance_to(2.0 * h, &mut |_| {}).unwrap();
        let limit = 2.0 * o1.acceleration - b.outputs().acceleration;
        assert!(
            rel(limit, o0.acceleration) < 1e-9,
            "{force}: {} vs {limit}",
            o0.acceleration
        );
    }
}
