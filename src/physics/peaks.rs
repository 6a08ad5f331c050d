//! Peak location: the largest rope force and deceleration over each pending segment, from the
//! rates at the segment's ends and, where the ends say it can beat the record, the interior
//! maximum located on the dense output (or the closed form); the rope-force and deceleration
//! rates they use; and the records they are merged into.

use super::arrest::Arrest;
use super::equations::{Frozen, SIXTH, THIRD};
use super::modes::{Car, Phase, Roller, Rope};
use super::rocking::Rocking;
use super::state::*;
use crate::solver::{bracketed_root, Integrator, Segment, System};

/// The largest value of a quantity over one pending segment: its value at the segment's start,
/// and the time and value of its maximum over the whole segment (located on the dense output
/// when the segment becomes pending). Within a step resolved by the error control a quantity
/// rises to that maximum and falls after it, so its largest value up to a time t inside the
/// segment is the larger of the start value and the value at t, and the maximum once t has
/// passed its time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Peak {
    pub(super) start: f64,
    pub(super) at: f64,
    pub(super) max: f64,
}

impl Peak {
    pub(super) const NONE: Peak = Peak {
        start: f64::NEG_INFINITY,
        at: f64::INFINITY,
        max: f64::NEG_INFINITY,
    };

    /// The largest value over [t0, t], given the value `now` at t.
    fn until(&self, t: f64, now: f64) -> f64 {
        let m = self.start.max(now);
        if self.at <= t {
            m.max(self.max)
        } else {
            m
        }
    }
}

/// The peaks of the rope force (index 0) and of the deceleration (index 1, while braking) over
/// a new pending segment, from their values and time derivatives at the segment's ends (free:
/// the states and derivatives there are known). Within a step resolved by the error control
/// a quantity has at most one interior extremum; an interior maximum exists where the
/// derivative falls from > 0 to < 0, and it is located on the dense output (built for it) only
/// when the cubic Hermite interpolant of the ends says it can come near the record (within
/// 10 %, several times the interpolant's error at these step sizes); a lower peak cannot
/// change the record. `start` gives the start values when the segment continues the last
/// one; the end values are returned for the next.
pub(super) fn segment_peaks(
    sys: &Frozen,
    integ: &mut Integrator<NS>,
    seg: &mut Segment<NS>,
    rocking: Option<&Rocking>,
    records: [f64; 2],
    start: Option<[(f64, f64); 2]>,
) -> ([Peak; 2], [(f64, f64); 2]) {
    let q0 = start.unwrap_or_else(|| sys.peak_quantities(seg.t0, &seg.y0, &seg.f0));
    let q1 = sys.peak_quantities(seg.t1, &seg.y1, &seg.f1);
    let tracked = if sys.mode.phase == Phase::Braking {
        2
    } else {
        1
    };
    let mut peaks = [Peak::NONE; 2];
    for j in 0..tracked {
        let ((a, da), (b, db)) = (q0[j], q1[j]);
        let (mut max, mut at) = if b > a { (b, seg.t1) } else { (a, seg.t0) };
        let h = seg.t1 - seg.t0;
        if da > 0.0 && db < 0.0 && h > 0.0 {
            let estimate = hermite_max(a, da * h, b, db * h);
            if estimate >= records[j] - 0.1 * records[j].abs() {
                let (tm, qm) = match rocking {
                    Some(r) => interior_max(sys, seg.t0, seg.t1, |t| r.state(t), j, da, db),
                    None => {
                        if !seg.has_dense {
                            integ.dense_output(sys, seg);
                        }
                        let dense = &seg.dense;
                        let mut y = [0.0; NS];
                        let state = |t| {
                            dense.eval(t, &mut y);
                            y
                        };
                        interior_max(sys, seg.t0, seg.t1, state, j, da, db)
                    }
                };
                if qm > max {
                    (max, at) = (qm, tm);
                }
            }
        }
        peaks[j] = Peak { start: a, at, max };
    }
    (peaks, q1)
}

/// Largest value on s in [0, 1] of the cubic Hermite interpolant with values a, b and
/// derivatives (per unit s) m0 > 0 > m1 at the ends.
fn hermite_max(a: f64, m0: f64, b: f64, m1: f64) -> f64 {
    let p = |s: f64| {
        let s2 = s * s;
        let s3 = s2 * s;
        (2.0 * s3 - 3.0 * s2 + 1.0) * a
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * b
            + (s3 - s2) * m1
    };
    // p'(s) = A s^2 + B s + m0 falls from m0 > 0 to m1 < 0: one root in (0, 1)
    let ca = 6.0 * a + 3.0 * m0 - 6.0 * b + 3.0 * m1;
    let cb = -6.0 * a - 4.0 * m0 + 6.0 * b - 2.0 * m1;
    let disc = (cb * cb - 4.0 * ca * m0).max(0.0);
    let q = -0.5 * (cb + disc.sqrt().copysign(cb));
    let roots = [
        if ca != 0.0 { q / ca } else { f64::NAN },
        if q != 0.0 { m0 / q } else { f64::NAN },
    ];
    let mut best = a.max(b);
    for s in roots {
        if (0.0..=1.0).contains(&s) {
            best = best.max(p(s));
        }
    }
    best
}

/// The interior maximum of peak quantity `j` on [t0, t1] (the states from `state`), where its
/// derivative falls from `da` > 0 at t0 to `db` < 0 at t1: the root of the derivative, and the
/// value there.
fn interior_max(
    sys: &Frozen,
    t0: f64,
    t1: f64,
    mut state: impl FnMut(f64) -> [f64; NS],
    j: usize,
    da: f64,
    db: f64,
) -> (f64, f64) {
    let mut quantity = |t: f64| {
        let y = state(t);
        let mut f = [0.0; NS];
        sys.rhs(t, &y, &mut f);
        sys.peak_quantities(t, &y, &f)[j]
    };
    let tm = bracketed_root(|t| quantity(t).1, t0, t1, da, db);
    (tm, quantity(tm).0)
}

impl Frozen<'_> {
    /// dT/dt of one rope in the frozen mode, where the rope carries tension (None elsewhere).
    pub(super) fn tension_rate(&self, t: f64, y: &[f64; NS]) -> Option<f64> {
        if self.mode.phase != Phase::Braking
            || !matches!(self.mode.rope, Rope::Taut | Rope::ClampHigh)
        {
            return None;
        }
        let mut f = [0.0; NS];
        self.rhs(t, y, &mut f);
        Some(self.peak_quantities(t, y, &f)[0].1)
    }

    /// The rope force of one rope and the car's deceleration, each with its time derivative,
    /// at (t, y) with y' = f (the right-hand side there). The deceleration is meaningful while
    /// braking; its derivative comes from differentiating the mass-matrix equation
    /// M(p) (v', w') = F(t, y): M (v'', w'') = F' - M' (v', w').
    pub(super) fn peak_quantities(&self, _t: f64, y: &[f64; NS], f: &[f64; NS]) -> [(f64, f64); 2] {
        let p = self.p;
        let rope = self.rope(y);
        if self.mode.phase == Phase::Approach {
            return [(rope.tension, 0.0), (-f[VELOCITY], 0.0)];
        }
        // f[POSITION], f[PAYOUT] are the car's and the rollers' velocities in the mode (0 when held)
        let length = p.rope_free_length + y[PAYOUT];
        let elastic_rate = rope.stiffness * f[STRETCH]
            - rope.stretch * p.rope_axial_stiffness * f[PAYOUT] / (length * length);
        let tension_rate = match self.mode.rope {
            Rope::Taut => elastic_rate + p.rope_damping * (f[VELOCITY] - f[PAYOUT_SPEED]),
            Rope::ClampHigh => 2.0 * elastic_rate,
            _ => 0.0,
        };
        let d = self.d;
        let n = d.n;
        let slope = self.input.slope;
        let jerk = match (self.mode.car, self.mode.roller) {
            (Car::Stuck, _) => 0.0,
            (Car::Moving(_), Roller::Stuck) => {
                // rope.inv_mass = 1 / m_c in this mode
                (slope - n * tension_rate) * rope.inv_mass
            }
            (Car::Moving(_), Roller::Slipping) => {
                let (mr, mcr) = (rope.mr, rope.mcr);
                // dF_k/dt = dF_k/dtheta theta'
                let friction_rate = if self.mode.faded {
                    0.0
                } else {
                    -d.brake_force * p.friction_fade * f[PLATE_TEMPERATURE]
                };
                let rho = if self.mode.rope == Rope::Broken {
                    0.0
                } else {
                    p.rope_linear_density
                };
                // dM/dt = dM/dp w: d(mc) = n rho w / 3, d(mcr) = n rho w / 6, d(mr) = n rho w / 3
                let dm = n * rho * f[PAYOUT];
                let r1 = slope
                    - n * tension_rate
                    - (dm * THIRD * f[VELOCITY] + dm * SIXTH * f[PAYOUT_SPEED]);
                let r2 = n * (tension_rate - friction_rate)
                    - (dm * SIXTH * f[VELOCITY] + dm * THIRD * f[PAYOUT_SPEED]);
                // rope.inv_mass = 1 / det M in this mode
                (mr * r1 - mcr * r2) * rope.inv_mass
            }
        };
        [(rope.tension, tension_rate), (-f[VELOCITY], -jerk)]
    }
}

impl Arrest {
    /// Merge a segment's peaks and end position into the records.
    pub(super) fn set_records(&mut self, peak_tension: f64, peak_deceleration: f64, x_end: f64) {
        self.rec.peak_rope_force = self.rec.peak_rope_force.max(peak_tension);
        self.rec.peak_deceleration = self.rec.peak_deceleration.max(peak_deceleration);
        if self.mode.phase == Phase::Braking {
            self.rec.max_position = self.rec.max_position.max(x_end);
        }
    }

    /// Peak rope force and peak deceleration over the pending segment up to the current time,
    /// given the state `y` at the current time.
    pub(super) fn peaks_until_now(&self, sys: &Frozen, y: &[f64; NS]) -> (f64, f64) {
        let [tension, decel] = self.peaks;
        let pt = tension.until(self.t, sys.rope(y).tension);
        let pd = if self.mode.phase == Phase::Braking {
            decel.until(self.t, -sys.accelerations(self.t, y).0)
        } else {
            f64::NEG_INFINITY
        };
        (pt, pd)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Arrest, Params};
    use super::*;

    /// The rates of the peak quantities are their time derivatives along the solution
    /// (central differences of the run; their error is of the order h^2 / 6 times the third
    /// derivative).
    #[test]
    fn peak_rates_are_the_time_derivatives() {
        let q = |run: &Arrest| {
            let y = run.state_now();
            let mut f = [0.0; NS];
            run.frozen().rhs(run.t, &y, &mut f);
            run.frozen().peak_quantities(run.t, &y, &f)
        };
        let h = 1e-6;
        for t in [0.3, 1.2] {
            let mut before = Arrest::new(Params::default(), 1e-12).unwrap();
            before.advance_to(t - h, &mut |_| {}).unwrap();
            let mut now = before.clone();
            now.advance_to(t, &mut |_| {}).unwrap();
            let mut after = now.clone();
            after.advance_to(t + h, &mut |_| {}).unwrap();
            assert!(
                before.mode == now.mode && after.mode == now.mode,
                "no event within"
            );
            let (q0, q1, q2) = (q(&before), q(&now), q(&after));
            for j in 0..2 {
                let fd = (q2[j].0 - q0[j].0) / (2.0 * h);
                let scale = q1[j].1.abs().max(1.0);
                assert!(
                    (fd - q1[j].1).abs() < 1e-5 * scale,
                    "{t} s, quantity {j}: {fd} vs {} ({:?})",
                    q1[j].1,
                    now.mode
                );
            }
        }
    }

    #[test]
    fn hermite_max_matches_a_brute_force_search() {
        for (a, m0, b, m1) in [
            (0.0, 1.0, 0.0, -1.0),
            (1.0, 0.3, 2.0, -5.0),
            (-3.0, 10.0, 1.0, -0.01),
            (5.0, 1e-9, 5.0, -1e-9),
        ] {
            let p = |s: f64| {
                let (s2, s3) = (s * s, s * s * s);
                (2.0 * s3 - 3.0 * s2 + 1.0) * a
                    + (s3 - 2.0 * s2 + s) * m0
                    + (-2.0 * s3 + 3.0 * s2) * b
                    + (s3 - s2) * m1
            };
            let brute = (0..=100_000)
                .map(|k| p(k as f64 / 1e5))
                .fold(f64::NEG_INFINITY, f64::max);
            let got = hermite_max(a, m0, b, m1);
            assert!(
                got >= brute - 1e-12 && got - brute < 1e-9,
                "{got} vs {brute}"
            );
        }
    }
}
