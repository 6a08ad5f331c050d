//! The closed-form rocking: where the rollers stand and the rope is taut (the motion after the
//! first stop) the car is a mass on a linear spring-damper, and its flow is stepped in closed
//! form instead of by the integrator, with the events located on it as on the dense output.

use super::equations::Frozen;
use super::events::{active_events, Event};
use super::math;
use super::modes::{Car, Phase, Roller, Rope};
use super::state::*;
use crate::solver::{bracketed_root, Integrator, Segment, System, MAX_EVENTS};

/// The closed-form flow of the car rocking on the taut rope while the rollers stand (the motion
/// after the first stop): the pay-out is fixed, so the car is a mass on a linear spring-damper
/// with constant coefficients, m_c v' = D - n k delta - n c v with delta' = x' = v and D the
/// constant force (gravity, external force, track resistance in the direction of motion). With
/// u = delta - D / (n k): u'' + 2 sigma u' + omega_0^2 u = 0, underdamped here,
/// u = exp(-sigma t) (a cos(omega_d t) + b sin(omega_d t)). The energy account follows in closed
/// form: the track and external work from the displacement, the damping loss from the energy
/// balance of the oscillator. Events are located on it as on the dense output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rocking {
    t0: f64,
    y0: [f64; NS],
    sigma: f64,
    omega: f64,
    delta_eq: f64,
    a: f64,
    b: f64,
    /// D, the external force, the track force (N), m_c (kg), n k (N/m).
    drive: f64,
    force: f64,
    track: f64,
    mc: f64,
    nk: f64,
}

impl Rocking {
    /// The flow from (t0, y0) in the mode of `sys`, if it is one this applies to: braking, the
    /// car moving, the rollers stuck, the rope taut, no force ramp, clearly underdamped.
    pub(super) fn new(sys: &Frozen, t0: f64, y0: &[f64; NS]) -> Option<Rocking> {
        let m = sys.mode;
        if m.phase != Phase::Braking
            || m.roller != Roller::Stuck
            || m.rope != Rope::Taut
            || sys.input.slope != 0.0
        {
            return None;
        }
        let Car::Moving(dir) = m.car else {
            return None;
        };
        let d = sys.d;
        let n = d.n;
        let span = sys.span(y0[PAYOUT]);
        let mc = span.mc;
        let nk = n * span.stiffness;
        let sigma = 0.5 * n * sys.p.rope_damping / mc;
        let w0sq = nk / mc;
        let wd2 = w0sq - sigma * sigma;
        // away from critical damping (the rocking of the defaults has zeta ~ 0.1)
        if !(wd2 > 0.25 * w0sq && w0sq.is_finite()) {
            return None;
        }
        let omega = wd2.sqrt();
        let force = sys.input.at(t0);
        let track = sys.track_force(dir);
        let drive = d.m_total * d.g_sin + force + track;
        let delta_eq = drive / nk;
        let a = y0[STRETCH] - delta_eq;
        let b = (y0[VELOCITY] + sigma * a) / omega;
        Some(Rocking {
            t0,
            y0: *y0,
            sigma,
            omega,
            delta_eq,
            a,
            b,
            drive,
            force,
            track,
            mc,
            nk,
        })
    }

    /// The state at time t.
    pub(super) fn state(&self, t: f64) -> [f64; NS] {
        let tau = t - self.t0;
        let e = math::exp(-self.sigma * tau);
        let (s, c) = math::sin_cos(self.omega * tau);
        let (a, b, w, sg) = (self.a, self.b, self.omega, self.sigma);
        let u = e * (a * c + b * s);
        let v = e * ((b * w - sg * a) * c - (a * w + sg * b) * s);
        let y0 = &self.y0;
        let delta = self.delta_eq + u;
        let moved = delta - y0[STRETCH];
        let mut y = *y0;
        y[VELOCITY] = v;
        y[STRETCH] = delta;
        y[POSITION] = y0[POSITION] + moved;
        y[TRACK_WORK] = y0[TRACK_WORK] - self.track * moved;
        y[EXTERNAL_WORK] = y0[EXTERNAL_WORK] + self.force * moved;
        // n c v^2 = D v - d/dt (m_c v^2 / 2 + n k delta^2 / 2)
        y[DAMPING_WORK] = y0[DAMPING_WORK] + self.drive * moved
            - 0.5 * self.mc * (v * v - y0[VELOCITY] * y0[VELOCITY])
            - 0.5 * self.nk * (delta * delta - y0[STRETCH] * y0[STRETCH]);
        y
    }

    /// The next time after t0 at which the car's velocity is zero (its next stop).
    fn next_stop(&self) -> f64 {
        // v = exp(-sigma t) (p cos(w t) + q sin(w t)) = 0 where w t = phi + pi/2 (mod pi)
        let (a, b, w, sg) = (self.a, self.b, self.omega, self.sigma);
        let (p, q) = (b * w - sg * a, -(a * w + sg * b));
        let phase = math::atan2(q, p) + std::f64::consts::FRAC_PI_2;
        // the first root beyond a hair of the half period (the run may start at a stop)
        let pi = std::f64::consts::PI;
        let k = ((1e-9 * pi - phase) / pi).ceil();
        self.t0 + (phase + k * pi) / w
    }
}

/// A closed-form segment of the rocking motion from the integrator's time and state, ending at
/// the car's next stop or at the first other event before it (the event functions are sampled
/// at quarters of the way, as steps of this length would see them, and the crossing located on
/// the flow). Advances the integrator to the segment's end; None where the flow does not apply.
pub(super) fn rocking_segment(
    sys: &Frozen,
    integ: &mut Integrator<NS>,
    seg: &mut Segment<NS>,
) -> Option<Rocking> {
    let (t0, y0) = (integ.t, integ.y);
    let r = Rocking::new(sys, t0, &y0)?;
    let (kinds, n) = active_events(&sys.mode, sys.p);
    let stop = kinds[..n].iter().position(|&k| k == Event::CarStop)?;
    let t_stop = r.next_stop();
    const SAMPLES: usize = 4;
    let mut g_prev = [0.0; MAX_EVENTS];
    sys.events(t0, &y0, &mut g_prev);
    let mut t_prev = t0;
    let mut first: Option<(f64, usize)> = None;
    for j in 1..=SAMPLES {
        let t = if j == SAMPLES {
            t_stop
        } else {
            t0 + (t_stop - t0) * j as f64 / SAMPLES as f64
        };
        let mut g = [0.0; MAX_EVENTS];
        sys.events(t, &r.state(t), &mut g);
        for i in (0..n).filter(|&i| i != stop) {
            if g_prev[i] >= 0.0 && g[i] < 0.0 {
                let te = bracketed_root(
                    |tt| sys.event(i, tt, &r.state(tt)),
                    t_prev,
                    t,
                    g_prev[i],
                    g[i],
                );
                if first.is_none_or(|(tf, _)| te < tf) {
                    first = Some((te, i));
                }
            }
        }
        if first.is_some() {
            break;
        }
        (g_prev, t_prev) = (g, t);
    }
    let (t1, event) = first.unwrap_or((t_stop, stop));
    seg.t0 = t0;
    seg.t1 = t1;
    seg.y0 = y0;
    seg.y1 = r.state(t1);
    seg.f0 = integ.k1;
    sys.rhs(t1, &seg.y1, &mut seg.f1);
    seg.has_dense = false;
    seg.event = Some(event);
    integ.t = t1;
    integ.y = seg.y1;
    integ.forget();
    integ.stats.events += 1;
    integ.stats.closed_form_segments += 1;
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::super::{Arrest, Params};
    use super::*;

    /// The rocking motion after the first stop is computed in closed form; stepping it with the
    /// integrator instead (tight tolerance) must give the same run.
    #[test]
    fn the_rocking_motion_in_closed_form_agrees_with_the_integrator() {
        for (mass, velocity) in [(3000.0, 5.0), (1000.0, 3.0), (5000.0, 7.0), (2000.0, 6.0)] {
            let p = Params {
                mass,
                initial_velocity: velocity,
                ..Params::default()
            };
            let run = |closed: bool| {
                let mut a = Arrest::new(p, 1e-12).unwrap();
                a.closed_form = closed;
                let mut states = vec![];
                for k in 1..=1000 {
                    a.advance_to(k as f64 * 0.004, &mut |_| {}).unwrap();
                    states.push(a.state_now());
                }
                a.advance_to(10.0, &mut |_| {}).unwrap();
                (a, states)
            };
            let (exact, se) = run(true);
            let (stepped, ss) = run(false);
            assert!(
                exact.stats().closed_form_segments > 3,
                "{:?}",
                exact.stats()
            );
            assert_eq!(stepped.stats().closed_form_segments, 0);
            assert_eq!(exact.stats().events, stepped.stats().events);
            let (oe, os) = (exact.outputs(), stepped.outputs());
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            assert!(
                rel(oe.braking_distance, os.braking_distance) < 1e-11,
                "{oe:?}\n{os:?}"
            );
            assert!((oe.arrest_time - os.arrest_time).abs() < 1e-11);
            assert!(rel(oe.peak_rope_force, os.peak_rope_force) < 1e-10);
            assert!(rel(oe.peak_deceleration, os.peak_deceleration) < 1e-10);
            assert!((oe.position - os.position).abs() < 1e-10, "{oe:?}\n{os:?}");
            let (ee, es) = (exact.energy(), stepped.energy());
            for (a, b) in [
                (ee.rope_damping, es.rope_damping),
                (ee.track_resistance, es.track_resistance),
                (ee.absorber_work, es.absorber_work),
                (ee.rope_elastic, es.rope_elastic),
            ] {
                assert!((a - b).abs() < 1e-8 * ee.input(), "{ee:?}\n{es:?}");
            }
            assert!(ee.residual().abs() < 1e-9 * ee.input(), "{ee:?}");
            // and along the way, every 4 ms
            for (k, (a, b)) in se.iter().zip(&ss).enumerate() {
                for i in [VELOCITY, PAYOUT, PAYOUT_SPEED, STRETCH, POSITION] {
                    assert!(
                        (a[i] - b[i]).abs() < 1e-9,
                        "{} s, state {i}: {a:?} vs {b:?}",
                        (k + 1) as f64 * 0.004
                    );
                }
                assert!((a[DAMPING_WORK] - b[DAMPING_WORK]).abs() < 1e-8 * ee.input());
            }
        }
    }
}
