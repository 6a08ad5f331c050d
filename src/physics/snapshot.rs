//! The state codec: `Arrest::to_bytes` / `Arrest::from_bytes` write and read the complete run
//! as plain little-endian data (parameters, mode, integrator, pending segment, input, records);
//! what is derived (the closed-form flow, the peaks of the pending segment) is rebuilt.

use super::arrest::{Arrest, Input, Records};
use super::codec::{Reader, Writer};
use super::equations::frozen;
use super::events::active_events;
use super::modes::{Car, Dir, Mode, Phase, Roller, Rope, MAX_BURST};
use super::params::{ParamSlot, ParamValue, Params};
use super::peaks::segment_peaks;
use super::rocking::Rocking;
use super::state::NS;
use crate::solver::Stats;

impl Arrest {
    /// Serialize the complete state (plain data, little-endian).
    pub fn to_bytes(&self, out: &mut Vec<u8>) {
        self.write(&mut Writer::new(out));
    }

    /// Where each 8-byte number (f64 or counter) of [`Arrest::to_bytes`]' output starts: for
    /// the tests and fuzz seeds that set one field at a time to a hostile value.
    pub fn numeric_fields(&self) -> Vec<usize> {
        let (mut out, mut fields) = (Vec::new(), Vec::new());
        self.write(&mut Writer::recording(&mut out, &mut fields));
        fields
    }

    /// Where the mode code byte of [`Arrest::to_bytes`]' output is (the rope's code follows):
    /// for the tests that set a mode no transition leaves.
    pub fn mode_code_offset(&self) -> usize {
        let mut out = Vec::new();
        write_params(&mut Writer::new(&mut out), &self.params);
        out.len()
    }

    fn write(&self, w: &mut Writer) {
        write_params(w, &self.params);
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

    /// Inverse of [`Arrest::to_bytes`]; refuses truncated bytes and every state no run could
    /// produce (see [`check_restored`]), with a message that names the field.
    pub fn from_bytes(bytes: &[u8]) -> Result<Arrest, String> {
        let mut r = Reader::new(bytes);
        let params = read_params(&mut r)?;
        let mode_c = r.u8()?;
        let rope_c = r.u8()?;
        let mode = mode_from_codes(mode_c, rope_c).ok_or("snapshot has an unknown mode code")?;
        let t = r.f64()?;
        let y: [f64; NS] = r.f64s()?;
        let k1: [f64; NS] = r.f64s()?;
        let h = r.f64()?;
        let rtol = r.f64()?;
        // The integrator's tolerances are those the constructor derives from the parameters
        // and the relative tolerance (clamped to [1e-14, 1e-2]); the derived constants are
        // rebuilt through it (it validates the parameters).
        if !((1e-14..=1e-2).contains(&rtol)) {
            return Err(format!(
                "snapshot field integrator.rtol = {rtol} is outside [1e-14, 1e-2]"
            ));
        }
        let mut run = Arrest::new(params, rtol).map_err(|e| e.to_string())?;
        run.mode = mode;
        let atol: [f64; NS] = r.f64s()?;
        let h_max = r.f64()?;
        for (i, (&a, &b)) in atol.iter().zip(&run.integ.atol).enumerate() {
            if a.to_bits() != b.to_bits() {
                return Err(format!(
                    "snapshot field integrator.atol[{i}] = {a} is not the {b} the parameters and rtol give"
                ));
            }
        }
        if h_max.to_bits() != run.integ.h_max.to_bits() {
            return Err(format!(
                "snapshot field integrator.h_max = {h_max} s is not the integrator's {} s",
                run.integ.h_max
            ));
        }
        let it = &mut run.integ;
        it.t = t;
        it.y = y;
        it.k1 = k1;
        it.h = h;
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
                    if ev >= n as u64 {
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
        let burst = r.u64()?;
        if burst > u64::from(MAX_BURST) {
            return Err(format!(
                "snapshot field records.burst = {burst} is above the chattering guard's {MAX_BURST}"
            ));
        }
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
            burst: burst as u32,
            total_events: r.u64()?,
        };
        r.finish()?;
        check_restored(&run)?;
        if tag == 2 {
            let flow = Rocking::new(&frozen!(run), run.seg.t0, &run.seg.y0)
                .ok_or("snapshot has a closed-form segment its mode does not allow")?;
            // the segment's end is where the flow puts it (as `rocking_segment` made it)
            if flow.state(run.seg.t1) != run.seg.y1 {
                return Err(
                    "snapshot field segment.y1 is not the end of its closed-form flow".into(),
                );
            }
            run.rocking = Some(flow);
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
        // what the outputs are computed from must give finite numbers
        if let Some((name, x)) = run.report().first_non_finite() {
            return Err(format!(
                "snapshot gives a non-finite {name} ({x}): no run can be in this state"
            ));
        }
        // (a peak not tracked in the mode is -inf)
        if let Some(p) = run
            .peaks
            .iter()
            .find(|p| p.max.is_nan() || p.max == f64::INFINITY)
        {
            return Err(format!(
                "snapshot gives a peak {} over its pending segment: no run can be in this state",
                p.max
            ));
        }
        Ok(run)
    }
}

/// The invariants every run keeps between two calls, checked on a restored run (its fields
/// set from the bytes): every number finite, times ordered, step sizes in their range, counters bounded, the records consistent
/// with the phase, a pending segment well formed around the current time.
fn check_restored(run: &Arrest) -> Result<(), String> {
    let it = &run.integ;
    let finite = |name: &str, x: f64| -> Result<(), String> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(format!(
                "snapshot field {name} = {x} is not a finite number"
            ))
        }
    };
    // (no bound on the magnitude: a step from an odd but valid state can make any finite
    // number, and the FMU must accept every state it produces; what would overflow is caught
    // by the finite report below and by the step itself, `SimError::NonFinite`)
    let all = |name: &str, xs: &[f64]| -> Result<(), String> {
        for (i, &x) in xs.iter().enumerate() {
            finite(&format!("{name}[{i}]"), x)?;
        }
        Ok(())
    };
    finite("integrator.t", it.t)?;
    finite("time", run.t)?;
    all("integrator.y", &it.y)?;
    all("integrator.k1", &it.k1)?;
    // a proposed step: > 0, at most six times the longest step (the growth of one step)
    if !(it.h > 0.0 && it.h <= 6.0 * it.h_max) {
        return Err(format!(
            "snapshot field integrator.h = {} s is not in (0, {}] s",
            it.h,
            6.0 * it.h_max
        ));
    }
    const MAX_COUNT: u64 = 1 << 60;
    for (name, n) in [
        ("integrator.stats.rhs_evaluations", it.stats.rhs_evaluations),
        ("integrator.stats.accepted_steps", it.stats.accepted_steps),
        ("integrator.stats.rejected_steps", it.stats.rejected_steps),
        ("integrator.stats.events", it.stats.events),
        (
            "integrator.stats.closed_form_segments",
            it.stats.closed_form_segments,
        ),
        ("records.total_events", run.rec.total_events),
    ] {
        if n > MAX_COUNT {
            return Err(format!(
                "snapshot field {name} = {n} is above {MAX_COUNT} (no run counts that far)"
            ));
        }
    }
    finite("input.value", run.input.value)?;
    finite("input.slope", run.input.slope)?;
    finite("input.since", run.input.since)?;
    if run.input.slope != 0.0 && run.input.since > run.t {
        return Err(format!(
            "snapshot field input.since = {} s is after the time {} s (a ramp starts when it is set)",
            run.input.since, run.t
        ));
    }
    if run.pending {
        let seg = &run.seg;
        finite("segment.t0", seg.t0)?;
        finite("segment.t1", seg.t1)?;
        // between calls the time lies inside the pending piece, whose end the integrator is at
        if !(seg.t0 <= run.t && run.t < seg.t1) {
            return Err(format!(
                "snapshot fields segment.t0 = {} s, segment.t1 = {} s: the time {} s is not inside the pending segment",
                seg.t0, seg.t1, run.t
            ));
        }
        if it.t != seg.t1 || it.y != seg.y1 {
            return Err("snapshot fields integrator.t / integrator.y are not the end of the pending segment".into());
        }
        all("segment.y0", &seg.y0)?;
        all("segment.y1", &seg.y1)?;
        all("segment.f0", &seg.f0)?;
        all("segment.f1", &seg.f1)?;
        if seg.has_dense {
            let d = &seg.dense;
            if d.t0 != seg.t0 || d.y0 != seg.y0 {
                return Err("snapshot fields segment.dense.t0 / segment.dense.y0 are not the segment's start".into());
            }
            if !(d.h > 0.0 && d.h <= it.h_max && seg.t1 <= d.t0 + d.h) {
                return Err(format!(
                    "snapshot field segment.dense.h = {} s does not span the segment (t1 - t0 = {} s, longest step {} s)",
                    d.h,
                    seg.t1 - seg.t0,
                    it.h_max
                ));
            }
            for (k, row) in d.r.iter().enumerate() {
                all(&format!("segment.dense.r[{k}]"), row)?;
            }
        }
    } else if it.t != run.t {
        return Err(format!(
            "snapshot fields integrator.t = {} s and time = {} s differ without a pending segment",
            it.t, run.t
        ));
    }
    let rec = &run.rec;
    for (name, x) in [
        ("records.peak_rope_force", rec.peak_rope_force),
        ("records.peak_deceleration", rec.peak_deceleration),
        ("records.max_position", rec.max_position),
        ("records.impact_position", rec.impact_position),
        ("records.arrest_time", rec.arrest_time),
        ("records.impact_loss", rec.impact_loss),
        ("records.event_losses", rec.event_losses),
    ] {
        finite(name, x)?;
    }
    if rec.peak_rope_force < 0.0 || rec.arrest_time < 0.0 {
        return Err(format!(
            "snapshot fields records.peak_rope_force = {} N / records.arrest_time = {} s: negative",
            rec.peak_rope_force, rec.arrest_time
        ));
    }
    if !(rec.last_event_time.is_finite() || rec.last_event_time == f64::NEG_INFINITY) {
        return Err(format!(
            "snapshot field records.last_event_time = {} is neither finite nor -inf (no event yet)",
            rec.last_event_time
        ));
    }
    // The mode as the transitions leave it. Before the impact only the car's mode changes (the
    // rope keeps its placeholder Taut, the rollers are held, nothing is exhausted or faded); the
    // reserve, once run out, holds the rollers for good; fade exists only with a fade rate.
    // (Not checked against the continuous states: a Model Exchange master may set any states
    // in a mode, and the FMU must accept every state it saves.)
    let m = run.mode;
    if m.phase == Phase::Approach
        && (m.rope != Rope::Taut || m.roller != Roller::Stuck || m.exhausted || m.faded)
    {
        return Err(format!(
            "snapshot field mode = {m:?}: before the impact (phase approach) the rope, rollers, reserve and fade are those of the start"
        ));
    }
    if m.exhausted && m.roller != Roller::Stuck {
        return Err(format!(
            "snapshot field mode = {m:?}: the rollers slip with the rope reserve exhausted"
        ));
    }
    if m.faded && run.params.friction_fade <= 0.0 {
        return Err(format!(
            "snapshot field mode = {m:?}: faded without a friction fade rate (absorber.frictionFade = {})",
            run.params.friction_fade
        ));
    }
    // the impact's records exist exactly from the impact on
    match run.mode.phase {
        Phase::Approach => {
            if !(rec.impact_time.is_nan() && rec.impact_velocity.is_nan()) {
                return Err("snapshot fields records.impact_time / records.impact_velocity: set before the impact (phase approach)".into());
            }
        }
        Phase::Braking => {
            finite("records.impact_time", rec.impact_time)?;
            finite("records.impact_velocity", rec.impact_velocity)?;
            if rec.impact_time < 0.0 {
                return Err(format!(
                    "snapshot field records.impact_time = {} s is before the run's start",
                    rec.impact_time
                ));
            }
        }
    }
    Ok(())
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
    use super::super::arrest::MAX_SEGMENTS_PER_CALL;
    use super::super::state::STRETCH;
    use super::super::{Params, SimError};
    use super::*;

    fn refused(run: &Arrest, field: &str) {
        let mut bytes = vec![];
        run.to_bytes(&mut bytes);
        match Arrest::from_bytes(&bytes) {
            Ok(_) => panic!("a state with a bad {field} was accepted"),
            Err(e) => assert!(e.contains(field), "{field}: {e}"),
        }
    }

    /// The states the fuzzer found (issue 20), refused with the field named: a tiny longest
    /// step (3.6e-14 s: ~3e12 steps for 0.1 s), a pending closed-form segment ending at NaN
    /// (it tripped an assert), an event counter at the end of u64, an absurd number in the
    /// stored segment (it gave peakRopeForce = +inf with status OK).
    #[test]
    fn states_no_run_could_produce_are_refused_naming_the_field() {
        let mut a = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
        a.advance_to(1.5, &mut |_| {}).unwrap();
        assert!(a.pending && a.rocking.is_some());
        let mut b = a.clone();
        b.integ.h_max = 3.6e-14;
        refused(&b, "integrator.h_max");
        let mut b = a.clone();
        b.seg.t1 = f64::NAN;
        refused(&b, "segment.t1");
        let mut b = a.clone();
        b.rec.total_events = u64::MAX - 1;
        refused(&b, "records.total_events");
        let mut b = a.clone();
        b.seg.y0[STRETCH] = 4.8e305;
        refused(&b, "segment.y1 is not the end of its closed-form flow");
        // and where no other invariant catches it, through the outputs it gives
        let mut b = a.clone();
        b.pending = false;
        b.integ.t = b.t;
        b.integ.y[STRETCH] = 4.8e305;
        refused(&b, "snapshot gives a non-finite");
        let mut b = a.clone();
        b.seg.y0[STRETCH] = f64::INFINITY;
        refused(&b, "segment.y0");
        let mut b = a.clone();
        b.integ.h = 0.0;
        refused(&b, "integrator.h");
        let mut b = a.clone();
        b.t = b.seg.t1 + 1.0;
        refused(&b, "segment.t0");
        let mut b = a.clone();
        b.rec.impact_time = f64::NAN;
        refused(&b, "records.impact_time");
        // modes the transitions never leave (found by an audit: the codes were only checked
        // to be valid)
        let mut b = a.clone();
        b.mode.exhausted = true;
        b.mode.roller = Roller::Slipping;
        refused(&b, "reserve exhausted");
        let mut b = a.clone();
        b.mode.faded = true;
        refused(&b, "faded without a friction fade rate");
        let runup = Params {
            start_position: -2.0,
            ..Params::default()
        };
        let mut early = Arrest::new(runup, Arrest::DEFAULT_TOLERANCE).unwrap();
        early.advance_to(1e-3, &mut |_| {}).unwrap();
        assert_eq!(early.mode().phase, Phase::Approach);
        for broken in [
            Mode {
                rope: Rope::Broken,
                ..early.mode
            },
            Mode {
                rope: Rope::Slack,
                ..early.mode
            },
            Mode {
                roller: Roller::Slipping,
                ..early.mode
            },
            Mode {
                exhausted: true,
                ..early.mode
            },
        ] {
            let mut b = early.clone();
            b.mode = broken;
            refused(&b, "phase approach");
        }
        // and the unmodified state is accepted
        let mut bytes = vec![];
        a.to_bytes(&mut bytes);
        assert!(Arrest::from_bytes(&bytes).is_ok());
    }

    /// At rest a step of any length costs no integrator step (the state is constant).
    #[test]
    fn a_run_at_rest_jumps_to_any_time_without_steps() {
        let mut a = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
        a.advance_to(20.0, &mut |_| {}).unwrap();
        assert!(a.at_rest(), "{:?}", a.mode());
        let (before, outputs) = (a.stats(), a.outputs());
        for t in [1e8, 1e12, 1e300] {
            a.advance_to(t, &mut |_| {}).unwrap();
            assert_eq!(a.time(), t);
            assert_eq!(a.stats().accepted_steps, before.accepted_steps);
            let o = a.outputs();
            assert_eq!(
                (o.position, o.velocity),
                (outputs.position, outputs.velocity)
            );
            assert_eq!(o.peak_rope_force, outputs.peak_rope_force);
        }
        // a state at 1e300 s serializes and restores
        let mut bytes = vec![];
        a.to_bytes(&mut bytes);
        assert_eq!(Arrest::from_bytes(&bytes).unwrap(), a);
    }

    /// Real runs stay far below the bound of one call: the default arrest and a 50 m run-up,
    /// at the tightest tolerance, the whole run in one call.
    #[test]
    fn real_runs_need_far_fewer_pieces_than_the_bound_of_one_call() {
        for start_position in [0.0, -50.0] {
            let p = Params {
                start_position,
                ..Params::default()
            };
            let mut a = Arrest::new(p, 1e-14).unwrap();
            a.advance_to(1000.0, &mut |_| {}).unwrap();
            let st = a.stats();
            let pieces = st.accepted_steps + st.rejected_steps + st.closed_form_segments;
            eprintln!("start {start_position} m, rtol 1e-14: {pieces} pieces ({st:?})");
            assert!(pieces < MAX_SEGMENTS_PER_CALL / 4, "{st:?}");
        }
    }

    /// One call takes at most MAX_SEGMENTS_PER_CALL pieces; beyond, it is refused and the
    /// run is unchanged.
    #[test]
    fn the_work_of_one_call_is_finite() {
        let mut a = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
        a.advance_to(20.0, &mut |_| {}).unwrap();
        a.set_input(0.0, 1e-9, &mut |_| {}).unwrap();
        let before = a.clone();
        match a.advance_to(1e12, &mut |_| {}) {
            Err(SimError::TooMuchWork { .. }) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(a, before);
    }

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
