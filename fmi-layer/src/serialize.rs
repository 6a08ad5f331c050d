//! The byte format of a serialized FMU state (`fmi2SerializeFMUstate`), shared by every
//! standard: the state machine state is written as its standard's code ([`MachineState`]).
//!
//! All integers little-endian, floats as their IEEE-754 bits (a round trip is bit for bit):
//!
//! | offset | size | content                                                      |
//! |--------|------|--------------------------------------------------------------|
//! | 0      | 8    | magic: `FMI2RSST` (FMI 2.0), `FMI3RSST` (FMI 3.0)            |
//! | 8      | 4    | format version (`FORMAT_VERSION`)                            |
//! | 12     | 8    | total length of the buffer in bytes                          |
//! | 20     | 8    | FNV-1a 64 checksum of every byte except this field           |
//! | 28     | 4+n  | GUID of the model (length, UTF-8 bytes)                      |
//! | ..     | 1    | state machine state                                          |
//! | ..     | 1    | interface (its `fmi2Type`: 0 Model Exchange, 1 Co-Simulation)|
//! | ..     | 8×3  | time, start time, time of the last event instant             |
//! | ..     | 9×2  | tolerance, stop time (defined flag, value)                   |
//! | ..     | 1    | Model Exchange flags (see `snapshot::Pending`): bit 0 outputs|
//! |        |      | stale, bit 1 inputs not yet handed to the model             |
//! | ..     | 4    | number of variables, then per variable a type tag + 8 bytes  |
//! | ..     | 4    | number of input derivatives kept for initialization, then    |
//! |        |      | per derivative vr (4), order (4), value (8)                  |
//! | ..     | 1    | model present (0/1), then length (8) and `Model::serialize`  |
//!
//! Version 2 added the input derivatives (`fmi2SetRealInputDerivatives` before
//! `fmi2ExitInitializationMode`), version 3 the interface, the event instant and the flags
//! (Model Exchange); buffers of earlier versions are refused.
//!
//! A buffer that is truncated, padded, corrupted (checksum), of another format version or of
//! another model (GUID), or that does not fit the variable table, is refused with a message.

use crate::interface::Interface;
use crate::model::{Model, Value, Values};
use crate::snapshot::{InputDerivative, MachineState, Pending, Snapshot};
use crate::variables;
use model_description::{Causality, VarType, Variability};

/// 4: the TramcarBrake integrator state holds a DOP853 segment (7 dense-output rows, end derivatives).
pub(crate) const FORMAT_VERSION: u32 = 4;
/// Magic, version, length, checksum.
pub(crate) const HEADER_LEN: usize = 28;
const CHECKSUM_AT: usize = 20;

/// FNV-1a, 64 bit, over several byte slices in a row.
pub(crate) fn fnv1a64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in *part {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

pub(crate) fn checksum(buf: &[u8]) -> u64 {
    fnv1a64(&[&buf[..CHECKSUM_AT], &buf[HEADER_LEN..]])
}

const TAG_REAL: u8 = 0;
const TAG_INTEGER: u8 = 1;
const TAG_BOOLEAN: u8 = 2;

fn put_opt(out: &mut Vec<u8>, x: Option<f64>) {
    out.push(u8::from(x.is_some()));
    out.extend_from_slice(&x.unwrap_or(0.0).to_bits().to_le_bytes());
}

pub(crate) fn serialize<M: Model, S: MachineState>(s: &Snapshot<M, S>) -> Vec<u8> {
    let mut out = Vec::with_capacity(256 + 9 * s.values.0.len());
    out.extend_from_slice(&S::MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&[0; 16]); // length and checksum, filled in below
    out.extend_from_slice(&(M::GUID.len() as u32).to_le_bytes());
    out.extend_from_slice(M::GUID.as_bytes());
    out.push(s.state.code());
    out.push(s.interface.code());
    out.extend_from_slice(&s.time.to_bits().to_le_bytes());
    out.extend_from_slice(&s.start_time.to_bits().to_le_bytes());
    out.extend_from_slice(&s.event_time.to_bits().to_le_bytes());
    put_opt(&mut out, s.tolerance);
    put_opt(&mut out, s.stop_time);
    out.push(s.pending.flags());
    out.extend_from_slice(&(s.values.0.len() as u32).to_le_bytes());
    for v in &s.values.0 {
        let (tag, bits) = match *v {
            Value::Real(x) => (TAG_REAL, x.to_bits()),
            Value::Integer(i) => (TAG_INTEGER, i64::from(i) as u64),
            Value::Boolean(b) => (TAG_BOOLEAN, u64::from(b)),
        };
        out.push(tag);
        out.extend_from_slice(&bits.to_le_bytes());
    }
    out.extend_from_slice(&(s.input_derivatives.len() as u32).to_le_bytes());
    for d in &s.input_derivatives {
        out.extend_from_slice(&d.vr.to_le_bytes());
        out.extend_from_slice(&d.order.to_le_bytes());
        out.extend_from_slice(&d.value.to_bits().to_le_bytes());
    }
    match &s.model {
        Some(m) => {
            let mut bytes = Vec::new();
            m.serialize(&mut bytes);
            out.push(1);
            out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            out.extend_from_slice(&bytes);
        }
        None => out.push(0),
    }
    let len = out.len() as u64;
    out[12..20].copy_from_slice(&len.to_le_bytes());
    let sum = checksum(&out);
    out[CHECKSUM_AT..HEADER_LEN].copy_from_slice(&sum.to_le_bytes());
    out
}

/// A cursor over the body of a checked buffer.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        match self.at.checked_add(n) {
            Some(end) if end <= self.buf.len() => {
                let s = &self.buf[self.at..end];
                self.at = end;
                Ok(s)
            }
            _ => Err(format!(
                "malformed: {what} ({n} bytes at offset {}) runs past the end ({} bytes)",
                self.at,
                self.buf.len()
            )),
        }
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn flag(&mut self, what: &str) -> Result<bool, String> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("malformed: {what} flag is {b}, not 0 or 1")),
        }
    }
    fn opt(&mut self, what: &str) -> Result<Option<f64>, String> {
        let defined = self.flag(what)?;
        let x = self.f64(what)?;
        Ok(defined.then_some(x))
    }
}

pub(crate) fn deserialize<M: Model, S: MachineState>(buf: &[u8]) -> Result<Snapshot<M, S>, String> {
    if buf.len() < HEADER_LEN {
        return Err(format!(
            "truncated: {} bytes, a serialized state has a header of {HEADER_LEN} bytes",
            buf.len()
        ));
    }
    if buf[..8] != S::MAGIC {
        return Err("not a serialized state of this FMU (wrong magic bytes)".into());
    }
    let version = u32::from_le_bytes(buf[8..12].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(format!(
            "format version {version}, this FMU reads version {FORMAT_VERSION}"
        ));
    }
    let len = u64::from_le_bytes(buf[12..20].try_into().unwrap());
    if len != buf.len() as u64 {
        return Err(format!(
            "length mismatch: the header says {len} bytes, the buffer has {} (truncated or padded)",
            buf.len()
        ));
    }
    let stored = u64::from_le_bytes(buf[CHECKSUM_AT..HEADER_LEN].try_into().unwrap());
    let actual = checksum(buf);
    if stored != actual {
        return Err(format!(
            "checksum mismatch (stored {stored:#018x}, computed {actual:#018x}): the buffer is corrupted"
        ));
    }
    let mut r = Reader {
        buf,
        at: HEADER_LEN,
    };
    let guid_len = r.u32("GUID length")? as usize;
    let guid = r.take(guid_len, "GUID")?;
    if guid != M::GUID.as_bytes() {
        return Err(format!(
            "the state belongs to another FMU (GUID \"{}\", this FMU has \"{}\")",
            String::from_utf8_lossy(guid),
            M::GUID
        ));
    }
    let code = r.u8("state")?;
    let state = S::from_code(code).ok_or_else(|| format!("malformed: state code {code}"))?;
    if !state.can_be_saved() {
        return Err(format!(
            "malformed: a state cannot be saved in state {state}"
        ));
    }
    let code = r.u8("interface")?;
    let interface =
        Interface::from_code(code).ok_or_else(|| format!("malformed: interface code {code}"))?;
    if !state.exists_for(interface) {
        return Err(format!(
            "malformed: state {state} in a state of a {interface} instance"
        ));
    }
    let time = r.f64("time")?;
    let start_time = r.f64("start time")?;
    let event_time = r.f64("event time")?;
    let tolerance = r.opt("tolerance")?;
    let stop_time = r.opt("stop time")?;
    let flags = r.u8("Model Exchange flags")?;
    let pending = Pending::from_flags(flags)
        .ok_or_else(|| format!("malformed: Model Exchange flags {flags:#04x}"))?;
    if !time.is_finite() || !start_time.is_finite() || !event_time.is_finite() {
        return Err(format!(
            "malformed: time {time}, start time {start_time}, event time {event_time}"
        ));
    }
    if tolerance.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
        return Err(format!(
            "malformed: tolerance {tolerance:?} is not a finite number > 0"
        ));
    }
    if stop_time.is_some_and(|t| !(t.is_finite() && t >= start_time)) {
        return Err(format!(
            "malformed: stop time {stop_time:?} is not a finite number >= the start time {start_time}"
        ));
    }

    let n = r.u32("number of variables")? as usize;
    if n != M::VARIABLES.len() {
        return Err(format!(
            "the state has {n} variables, this FMU has {}",
            M::VARIABLES.len()
        ));
    }
    let mut values = Vec::with_capacity(n);
    for def in M::VARIABLES {
        let tag = r.u8("type tag")?;
        let bits = r.u64("value")?;
        let settable = matches!(def.causality, Causality::Parameter | Causality::Input);
        let real = f64::from_bits(bits);
        let v = match (def.ty, tag) {
            // every Real a run holds is finite; what a master sets is in its range
            (VarType::Real, TAG_REAL) if settable => {
                variables::check_real(def, real).map_err(|e| format!("malformed: {e}"))?
            }
            // (a calculated parameter may be +inf by its definition, e.g. a distance that is
            // never reached)
            (VarType::Real, TAG_REAL)
                if real.is_finite()
                    || (def.causality == Causality::CalculatedParameter
                        && real == f64::INFINITY) =>
            {
                Value::Real(real)
            }
            (VarType::Real, TAG_REAL) => {
                return Err(format!(
                    "malformed: {} (vr {}) = {real} is not a finite number",
                    def.name, def.vr
                ))
            }
            (VarType::Integer, TAG_INTEGER) => {
                let i = i32::try_from(bits as i64)
                    .map_err(|_| format!("malformed: Integer {} out of range", def.name))?;
                if settable {
                    variables::check_integer(def, i).map_err(|e| format!("malformed: {e}"))?
                } else {
                    Value::Integer(i)
                }
            }
            (VarType::Boolean, TAG_BOOLEAN) if bits <= 1 => Value::Boolean(bits == 1),
            _ => {
                return Err(format!(
                    "malformed: {} (vr {}) is a {:?}, the state has type tag {tag} / {bits:#x}",
                    def.name, def.vr, def.ty
                ))
            }
        };
        values.push(v);
    }
    let input_derivatives = read_input_derivatives::<M>(&mut r)?;
    let model = if r.flag("model present")? {
        let mlen = r.u64("model length")?;
        let mlen = usize::try_from(mlen).map_err(|_| "malformed: model length".to_string())?;
        let bytes = r.take(mlen, "model data")?;
        let model = M::deserialize(bytes).map_err(|e| format!("model data refused: {e}"))?;
        model
            .check_restored(time, start_time)
            .map_err(|e| format!("model data refused: {e}"))?;
        Some(model)
    } else {
        None
    };
    if r.at != buf.len() {
        return Err(format!(
            "malformed: {} unread bytes at the end",
            buf.len() - r.at
        ));
    }
    // The order a run keeps once the model exists (initialization sets all three to the start
    // time): start time <= last event instant <= time (Model Exchange may set the time back by
    // round-off, see `time_to`).
    let slack = |t: f64| 1e-9 * (1.0 + t.abs());
    if model.is_some() {
        if event_time < start_time - slack(start_time) {
            return Err(format!(
                "malformed: event time {event_time} is before the start time {start_time}"
            ));
        }
        if time < event_time - slack(event_time) || time < start_time - slack(start_time) {
            return Err(format!(
                "malformed: time {time} is before the last event instant {event_time} or the start time {start_time}"
            ));
        }
    }
    let needs_model = state.has_model() == Some(true);
    let forbids_model = state.has_model() == Some(false);
    if (needs_model && model.is_none()) || (forbids_model && model.is_some()) {
        return Err(format!(
            "malformed: state {state} with{} model data",
            if model.is_some() { "" } else { "out" }
        ));
    }
    if model.is_some() && !input_derivatives.is_empty() {
        return Err(
            "malformed: input derivatives kept for initialization next to model data".into(),
        );
    }
    if flags != 0 && (model.is_none() || interface != Interface::ModelExchange) {
        return Err("malformed: Model Exchange flags without a Model-Exchange model".into());
    }
    if interface == Interface::ModelExchange && !input_derivatives.is_empty() {
        return Err("malformed: input derivatives in a state of a Model Exchange instance".into());
    }
    // Outputs and locals are computed from the model's state: where they are current, they must
    // be the model's own (a crafted state could otherwise hand any finite number to the next get).
    if let (Some(model), Pending::Current) = (model.as_ref(), pending) {
        let mut expect = Values(values.clone());
        model.current_values(&mut expect);
        for (def, (got, want)) in M::VARIABLES.iter().zip(values.iter().zip(&expect.0)) {
            let computed = matches!(def.causality, Causality::Output | Causality::Local);
            if computed && !got.same_bits(*want) {
                return Err(format!(
                    "malformed: {} (vr {}) = {got:?} is not the value the model's state gives ({want:?})",
                    def.name, def.vr
                ));
            }
        }
    }
    Ok(Snapshot {
        state,
        interface,
        values: Values(values),
        model,
        time,
        start_time,
        event_time,
        pending,
        tolerance,
        stop_time,
        input_derivatives,
    })
}

/// The input derivatives of a buffer: each of a continuous Real input, order >= 1, finite,
/// in strictly increasing (vr, order) order (as the instance keeps them).
fn read_input_derivatives<M: Model>(r: &mut Reader<'_>) -> Result<Vec<InputDerivative>, String> {
    let n = r.u32("number of input derivatives")? as usize;
    // every entry takes 16 bytes: a count beyond the buffer is refused before allocating
    if n > (r.buf.len() - r.at) / 16 {
        return Err(format!(
            "malformed: {n} input derivatives do not fit into the buffer"
        ));
    }
    let mut out: Vec<InputDerivative> = Vec::with_capacity(n);
    for _ in 0..n {
        let vr = r.u32("input derivative vr")?;
        let order = r.u32("input derivative order")? as i32;
        let value = r.f64("input derivative value")?;
        let ok = M::VARIABLES.get(vr as usize).is_some_and(|def| {
            def.ty == VarType::Real
                && def.causality == Causality::Input
                && def.variability == Variability::Continuous
        }) && order >= 1
            && value.is_finite()
            && out.last().is_none_or(|p| (p.vr, p.order) < (vr, order));
        if !ok {
            return Err(format!(
                "malformed: input derivative of order {order} of vr {vr} = {value}"
            ));
        }
        out.push(InputDerivative { vr, order, value });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_known_values() {
        // Reference values of the FNV-1a 64 specification.
        assert_eq!(fnv1a64(&[b""]), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(&[b"a"]), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(&[b"foobar"]), 0x85944171f73967e8);
        assert_eq!(fnv1a64(&[b"foo", b"bar"]), fnv1a64(&[b"foobar"]));
    }
}
