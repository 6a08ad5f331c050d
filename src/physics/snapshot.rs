//! The state codec: `Arrest::to_bytes` / `Arrest::from_bytes` write and read the complete run
//! as plain little-endian data (parameters, mode, integrator, pending segment, input, records);
//! what is derived (the closed-form flow, the peaks of the pending segment) is rebuilt.

use super::arrest::{Arrest, Input, Records};
use super::codec::{Reader, Writer};
use super::equations::frozen;
use super::events::active_events;
use super::modes::{Car, Dir, Mode, Phase, Roller, Rope};
use super::params::{ParamSlot, ParamValue, Params};
use super::peaks::segment_peaks;
use super::rocking::Rocking;
use crate::solver::Stats;

impl Arrest {
    /// Serialize the complete state (plain data, little-endian).
    pub fn to_bytes(&self, out: &mut Vec<u8>) {
        let mut w = Writer(out);
        write_params(&mut w, &self.params);
        w.u8(mode_code(&self.mode));
        w.u8(rope_code(self.mode.rope));
        let it = &self.integ;
        w.f64(it.t);
        w.f64s(&it.y);
        w.f64s(&it.k1);
        w.f64(it.h);
        w.f64(it.rtol);
        w.f64s(&it.atol);
        w.f64(it.h_max);
        w.u64(it.stats.rhs_evaluations);
        w.u64(it.stats.accepted_steps);
        w.u64(it.stats.rejected_steps);
        w.u64(it.stats.events);
        w.u64(it.stats.closed_form_segments);
        match self.pending_segment() {
            None => w.u8(0),
            Some(s) => {
                // 1: a step with its dense output; 2: a closed-form segment (its flow follows
                // from the start and the mode)
                let closed = self.rocking.is_some();
                debug_assert!(closed || s.has_dense, "a resting step has its dense output");
                w.u8(if closed { 2 } else { 1 });
                w.f64(s.t0);
                w.f64(s.t1);
                w.f64s(&s.y0);
                w.f64s(&s.y1);
                w.f64s(&s.f0);
                w.f64s(&s.f1);
                if !closed {
                    w.f64(s.dense.t0);
                    w.f64(s.dense.h);
                    w.f64s(&s.dense.y0);
                    for r in &s.dense.r {
                        w.f64s(r);
                    }
                }
                w.u64(s.event.map_or(u64::MAX, |e| e as u64));
            }
        }
        w.f64(self.t);
        w.f64s(&[self.input.value, self.input.slope, self.input.since]);
        let r = &self.rec;
        w.f64s(&[
            r.peak_rope_force,
            r.peak_deceleration,
            r.max_position,
            r.impact_time,
            r.impact_position,
            r.impact_velocity,
            r.arrest_time,
            r.impact_loss,
            r.event_losses,
            r.last_event_time,
        ]);
        w.u64(r.burst as u64);
        w.u64(r.total_events);
    }

    /// Inverse of [`Arrest::to_bytes`]; refuses truncated or inconsistent bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Arrest, String> {
        let mut r = Reader::new(bytes);
        let params = read_params(&mut r)?;
        let mode_c = r.u8()?;
        let rope_c = r.u8()?;
        let mode = mode_from_codes(mode_c, rope_c).ok_or("snapshot has an unknown mode code")?;
        // Rebuild the derived constants through the constructor (validates the parameters).
        let mut run = Arrest::new(params, Arrest::DEFAULT_TOLERANCE).map_err(|e| e.to_string())?;
        run.mode = mode;
        let it = &mut run.integ;
        it.t = r.f64()?;
        it.y = r.f64s()?;
        it.k1 = r.f64s()?;
        it.h = r.f64()?;
        it.rtol = r.f64()?;
        it.atol = r.f64s()?;
        it.h_max = r.f64()?;
        it.stats = Stats {
            rhs_evaluations: r.u64()?,
            accepted_steps: r.u64()?,
            rejected_steps: r.u64()?,
            events: r.u64()?,
            closed_form_segments: r.u64()?,
        };
        run.integ.forget();
        let tag = r.u8()?;
        run.pending = match tag {
            0 => false,
            1 | 2 => {
                let seg = &mut run.seg;
                seg.t0 = r.f64()?;
                seg.t1 = r.f64()?;
                seg.y0 = r.f64s()?;
                seg.y1 = r.f64s()?;
                seg.f0 = r.f64s()?;
                seg.f1 = r.f64s()?;
                seg.has_dense = tag == 1;
                if seg.has_dense {
                    seg.dense.t0 = r.f64()?;
                    seg.dense.h = r.f64()?;
                    seg.dense.y0 = r.f64s()?;
                    for row in seg.dense.r.iter_mut() {
                        *row = r.f64s()?;
                    }
                }
                let ev = r.u64()?;
                seg.event = if ev == u64::MAX {
                    None
                } else {
                    let (_, n) = active_events(&mode, &params);
                    if ev as usize >= n {
                        return Err("snapshot names an event the mode does not have".into());
                    }
                    Some(ev as usize)
                };
                true
            }
            _ => return Err("snapshot has a bad segment tag".into()),
        };
        run.t = r.f64()?;
        let [value, slope, since] = r.f64s()?;
        run.input = Input {
            value,
            slope,
            since,
        };
        let rv: [f64; 10] = r.f64s()?;
        run.rec = Records {
            peak_rope_force: rv[0],
            peak_deceleration: rv[1],
            max_position: rv[2],
            impact_time: rv[3],
            impact_position: rv[4],
            impact_velocity: rv[5],
            arrest_time: rv[6],
            impact_loss: rv[7],
            event_losses: rv[8],
            last_event_time: rv[9],
            burst: u32::try_from(r.u64()?).map_err(|e| e.to_string())?,
            total_events: r.u64()?,
        };
        r.finish()?;
        if tag == 2 {
            let flow = Rocking::new(&frozen!(run), run.seg.t0, &run.seg.y0);
            if flow.is_none() {
                return Err("snapshot has a closed-form segment its mode does not allow".into());
            }
            run.rocking = flow;
        }
        if run.pending {
            run.peaks = segment_peaks(
                &frozen!(run),
                &mut run.integ,
                &mut run.seg,
                run.rocking.as_ref(),
                [run.rec.peak_rope_force, run.rec.peak_deceleration],
                None,
            )
            .0;
        }
        Ok(run)
    }
}

/// The parameters, from the one list of [`Params`]: the real ones in declaration order, then the
/// counts (as u64) in declaration order.
fn write_params(w: &mut Writer, p: &Params) {
    p.visit(|_, value| {
        if let ParamValue::Real(x) = value {
            w.f64(x);
        }
    });
    p.visit(|_, value| {
        if let ParamValue::Count(n) = value {
            w.u64(n as u64);
        }
    });
}

/// Inverse of [`write_params`].
fn read_params(r: &mut Reader) -> Result<Params, String> {
    let mut p = Params::default();
    p.try_visit_mut(|_, slot| {
        if let ParamSlot::Real(x) = slot {
            *x = r.f64()?;
        }
        Ok::<(), String>(())
    })?;
    p.try_visit_mut(|_, slot| {
        if let ParamSlot::Count(n) = slot {
            *n = u32::try_from(r.u64()?).map_err(|e| e.to_string())?;
        }
        Ok::<(), String>(())
    })?;
    Ok(p)
}

fn mode_code(m: &Mode) -> u8 {
    let phase = (m.phase == Phase::Braking) as u8;
    let car = match m.car {
        Car::Moving(Dir::Downhill) => 0,
        Car::Moving(Dir::Uphill) => 1,
        Car::Stuck => 2,
    };
    let roller = (m.roller == Roller::Slipping) as u8;
    phase | car << 1 | roller << 3 | (m.exhausted as u8) << 4 | (m.faded as u8) << 5
}

fn rope_code(r: Rope) -> u8 {
    match r {
        Rope::Slack => 0,
        Rope::Taut => 1,
        Rope::ClampHigh => 2,
        Rope::ClampLow => 3,
        Rope::Broken => 4,
    }
}

fn mode_from_codes(c: u8, rope: u8) -> Option<Mode> {
    if c >> 6 != 0 {
        return None;
    }
    Some(Mode {
        phase: if c & 1 == 1 {
            Phase::Braking
        } else {
            Phase::Approach
        },
        car: match (c >> 1) & 3 {
            0 => Car::Moving(Dir::Downhill),
            1 => Car::Moving(Dir::Uphill),
            2 => Car::Stuck,
            _ => return None,
        },
        roller: if (c >> 3) & 1 == 1 {
            Roller::Slipping
        } else {
            Roller::Stuck
        },
        exhausted: (c >> 4) & 1 == 1,
        faded: (c >> 5) & 1 == 1,
        rope: match rope {
            0 => Rope::Slack,
            1 => Rope::Taut,
            2 => Rope::ClampHigh,
            3 => Rope::ClampLow,
            4 => Rope::Broken,
            _ => return None,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::super::Params;
    use super::*;

    /// A run saved inside a closed-form segment restores and continues bit for bit.
    #[test]
    fn a_run_saved_inside_a_closed_form_segment_continues_bit_for_bit() {
        let mut a = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
        a.advance_to(1.5, &mut |_| {}).unwrap();
        assert!(
            a.pending && a.rocking.is_some(),
            "1.5 s lies in the rocking motion"
        );
        let mut bytes = vec![];
        a.to_bytes(&mut bytes);
        let mut restored = Arrest::from_bytes(&bytes).unwrap();
        assert_eq!(restored, a);
        assert_eq!(restored.rocking, a.rocking);
        assert_eq!(restored.outputs(), a.outputs());
        a.advance_to(4.0, &mut |_| {}).unwrap();
        restored.advance_to(4.0, &mut |_| {}).unwrap();
        assert_eq!(restored.outputs(), a.outputs());
        assert_eq!(restored.energy(), a.energy());
    }
}
