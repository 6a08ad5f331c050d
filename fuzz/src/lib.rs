//! The fuzz harness of TramcarBrake: the oracles every target applies and the two inputs it
//! drives the FMU's exported C functions with (both standards, in this process, through the
//! same `#[no_mangle]` functions a master calls):
//!
//! - [`serialized_state`]: bytes taken as a serialized FMU state (FMI 2.0 or 3.0, Co-Simulation
//!   or Model Exchange, chosen by the bytes), with the length and checksum fixed up so that the
//!   fuzzer reaches the body; an accepted state is restored, stepped and serialized again.
//! - [`call_program`]: bytes taken as a program of FMI calls over two instances: every exported
//!   function, with hostile counts, NULL pointers, garbage FMU-state handles, non-finite and
//!   range-end values.
//!
//! Oracles (a violation panics, and libFuzzer's panic hook aborts, so it is a crash):
//! - any panic, even one the FMU's `catch_unwind` would catch (libfuzzer-sys installs a hook
//!   that aborts on every panic; a status `Fatal` is the FMU's report of a caught one and is
//!   failed here too);
//! - AddressSanitizer (the targets are built with `-Zsanitizer=address`);
//! - a status outside the standard's enum;
//! - a non-finite output (an output or local, a state, derivative, event indicator, nominal,
//!   output derivative) returned with status OK;
//! - any single call that takes longer than [`CALL_LIMIT`].

use std::ffi::{c_char, c_void, CStr};
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

use fmi_layer::ffi::MAX_ELEMENTS;
use fmi_layer::fmi2::c_types as s2;
use fmi_layer::fmi3::c_types as s3;
use model_description::Causality;
use tramcar_brake as fmu;
use tramcar_brake::variables::VARIABLES;

/// The longest a single FMI call may take (the bound; the default run takes ms).
pub const CALL_LIMIT: Duration = Duration::from_secs(1);

/// The FMU's GUID / instantiation token as C strings.
fn guid() -> std::ffi::CString {
    std::ffi::CString::new(fmu::generated::GUID).unwrap()
}
fn token() -> std::ffi::CString {
    std::ffi::CString::new(fmu::generated::INSTANTIATION_TOKEN).unwrap()
}

/// Run `f` (one FMI call) and fail if it takes longer than [`CALL_LIMIT`].
fn timed<R>(name: &str, f: impl FnOnce() -> R) -> R {
    let start = Instant::now();
    let r = f();
    let took = start.elapsed();
    assert!(
        took <= CALL_LIMIT,
        "{name} took {took:?} (limit {CALL_LIMIT:?})"
    );
    r
}

/// An FMI 2.0 status: one of the enum, never fmi2Fatal (only a caught panic gives it) nor
/// fmi2Pending (this FMU has no asynchronous step).
fn ok2(name: &str, s: s2::fmi2Status) -> bool {
    assert!(
        s <= 3,
        "{name} returned status {s} (fmi2Fatal, fmi2Pending or outside the enum)"
    );
    s == 0
}

/// An FMI 3.0 status: one of the enum, never fmi3Fatal.
fn ok3(name: &str, s: s3::fmi3Status) -> bool {
    assert!(
        s <= 3,
        "{name} returned status {s} (fmi3Fatal or outside the enum)"
    );
    s == 0
}

fn finite(name: &str, what: &str, xs: &[f64]) {
    if let Some((i, x)) = xs.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        panic!("{name} returned OK with a non-finite {what}[{i}] = {x}");
    }
}

/// The value references of the Reals a step or an evaluation computes (outputs and locals:
/// a calculated parameter may be +inf by its definition).
fn computed_reals() -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| v.is_computed_real())
        .map(|v| v.vr)
        .collect()
}

/// The number of continuous states and event indicators (asked of the FMU once).
fn me_sizes() -> (usize, usize) {
    let nx = VARIABLES
        .iter()
        .filter(|v| v.derivative_of.is_some())
        .count();
    (nx, fmu::physics::EVENT_INDICATORS)
}

/// FMI 3.0 log messages: the status must be of the enum and the texts valid C strings.
unsafe extern "C" fn log3(
    _env: s3::fmi3InstanceEnvironment,
    status: s3::fmi3Status,
    category: s3::fmi3String,
    message: s3::fmi3String,
) {
    assert!(status <= 4, "logged status {status} outside the enum");
    assert!(!category.is_null() && !message.is_null(), "NULL log text");
    // SAFETY: the FMU passes NUL-terminated strings for the duration of the call.
    let m = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    assert!(!m.contains("panic"), "the FMU logged a panic: {m}");
}

// ------------------------------------------------------------------ the byte reader

/// The fuzzer's bytes as a stream of choices (zeros once exhausted).
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, at: 0 }
    }
    pub fn done(&self) -> bool {
        self.at >= self.data.len()
    }
    pub fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    fn raw_f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.byte();
        }
        f64::from_le_bytes(b)
    }
    /// A real: hostile ends of the range, everyday values, or any 64 bits.
    pub fn real(&mut self) -> f64 {
        match self.byte() % 26 {
            0 => 0.0,
            1 => 1.0,
            2 => -1.0,
            3 => 0.1,
            4 => 1e-300,
            5 => 1e300,
            6 => -1e300,
            7 => f64::MAX,
            8 => f64::MIN,
            9 => f64::MIN_POSITIVE,
            10 => f64::NAN,
            11 => f64::INFINITY,
            12 => f64::NEG_INFINITY,
            13 => 1e8,
            14 => 1e12,
            15 => -0.0,
            16 => 1e-14,
            17 => 5.0,
            18 => 3000.0,
            19 => 1e6,
            20 => -1e8,
            21 => 0.5,
            22 => 2.0,
            23 => 4.9e-324,
            _ => self.raw_f64(),
        }
    }
    /// A count around `own` (the FMU's own size), or hostile.
    pub fn count(&mut self, own: usize) -> usize {
        match self.byte() % 14 {
            0 => 0,
            1 => 1,
            2 | 3 | 4 => own,
            5 => own.saturating_add(1),
            6 => own.saturating_sub(1),
            7 => usize::MAX,
            8 => usize::MAX / 8,
            9 => isize::MAX as usize,
            10 => MAX_ELEMENTS + 1,
            11 => usize::MAX / 4 + 1,
            _ => usize::from(self.byte()),
        }
    }
    /// A value reference: one of the table, one past it, an FMI 3.0 extra, or hostile.
    pub fn vr(&mut self) -> u32 {
        let n = VARIABLES.len() as u32;
        match self.byte() % 8 {
            0 => u32::MAX,
            1 => n,
            2 => n + u32::from(self.byte() % 12),
            _ => u32::from(self.byte()) % n,
        }
    }
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }
}

/// A caller's array of `n` elements: NULL, or a buffer of `n` elements when that is a size a
/// master could have (up to `MAX_ELEMENTS`, 2^20), else a small buffer (the FMU must refuse
/// such a count before it reads or writes anything: AddressSanitizer reports it if it does not).
pub struct Array<T> {
    buf: Vec<T>,
    null: bool,
}

impl<T: Copy> Array<T> {
    pub fn new(n: usize, null: bool, fill: T) -> Self {
        let len = if n <= MAX_ELEMENTS { n } else { 4 };
        Array {
            buf: vec![fill; len],
            null,
        }
    }
    pub fn ptr(&mut self) -> *mut T {
        if self.null {
            null_mut()
        } else {
            self.buf.as_mut_ptr()
        }
    }
    pub fn cptr(&mut self) -> *const T {
        self.ptr()
    }
}

// ------------------------------------------------------------------ instances

/// The interfaces of an instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Fmi2Cs,
    Fmi2Me,
    Fmi3Cs {
        early_return: bool,
        event_mode: bool,
    },
    Fmi3Me,
}

impl Kind {
    fn fmi3(self) -> bool {
        matches!(self, Kind::Fmi3Cs { .. } | Kind::Fmi3Me)
    }
}

/// One instance and the FMU-state handles it gave out.
pub struct Slot {
    pub kind: Kind,
    pub c: *mut c_void,
    pub states: Vec<*mut c_void>,
    /// The instance's time as the harness tracks it (for well-formed steps).
    pub time: f64,
}

impl Drop for Slot {
    fn drop(&mut self) {
        // SAFETY: `c` is an instance of this library, freed once here.
        unsafe {
            if self.kind.fmi3() {
                fmu::fmi3FreeInstance(self.c);
            } else {
                fmu::fmi2FreeInstance(self.c);
            }
        }
    }
}

/// Instantiate an instance of `kind` (well-formed arguments); None if refused.
pub fn instantiate(kind: Kind, name: &CStr) -> Option<Slot> {
    let (g, t) = (guid(), token());
    // SAFETY: valid C strings; callbacks NULL (FMI 2.0) or a valid logger (FMI 3.0).
    let c = unsafe {
        match kind {
            Kind::Fmi2Cs | Kind::Fmi2Me => fmu::fmi2Instantiate(
                name.as_ptr(),
                if kind == Kind::Fmi2Me { 0 } else { 1 },
                g.as_ptr(),
                null(),
                null(),
                0,
                0,
            ),
            Kind::Fmi3Cs {
                early_return,
                event_mode,
            } => fmu::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                t.as_ptr(),
                null(),
                false,
                false,
                event_mode,
                early_return,
                null(),
                0,
                null_mut(),
                Some(log3),
                None,
            ),
            Kind::Fmi3Me => fmu::fmi3InstantiateModelExchange(
                name.as_ptr(),
                t.as_ptr(),
                null(),
                false,
                false,
                null_mut(),
                Some(log3),
            ),
        }
    };
    (!c.is_null()).then(|| Slot {
        kind,
        c,
        states: vec![],
        time: 0.0,
    })
}

/// Read every computed Real of an instance and check it after OK.
pub fn check_outputs(slot: &Slot, name: &str) {
    let vrs = computed_reals();
    let mut out = vec![0.0; vrs.len()];
    // SAFETY: arrays of the given lengths.
    let s = timed(name, || unsafe {
        if slot.kind.fmi3() {
            fmu::fmi3GetFloat64(slot.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        } else {
            fmu::fmi2GetReal(slot.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }
    });
    let ok = if slot.kind.fmi3() {
        ok3(name, s)
    } else {
        ok2(name, s)
    };
    if ok {
        finite(name, "output", &out);
    }
}

// ------------------------------------------------------------------ serialized states

/// FNV-1a 64 over the buffer without its checksum field (the FMU's format, fmi-layer's
/// serialize.rs: bytes 20..28 hold the checksum, 12..20 the length).
pub fn fix_up(buf: &mut [u8]) {
    if buf.len() < 28 {
        return;
    }
    let len = buf.len() as u64;
    buf[12..20].copy_from_slice(&len.to_le_bytes());
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in buf[..20].iter().chain(&buf[28..]) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    buf[20..28].copy_from_slice(&h.to_le_bytes());
}

/// The buffer with its GUID field (length and bytes at offset 28) replaced by this build's
/// GUID: the committed seeds stay useful when the model description (and so the GUID)
/// changes. (A wrong GUID is refused at once; `call_program` deserializes garbage too.)
fn with_current_guid(data: &[u8]) -> Vec<u8> {
    let g = fmu::generated::GUID.as_bytes();
    let Some(n) = data
        .get(28..32)
        .map(|b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
    else {
        return data.to_vec();
    };
    match 32usize.checked_add(n).filter(|&end| end <= data.len()) {
        Some(end) => [
            &data[..28],
            &(g.len() as u32).to_le_bytes(),
            g,
            &data[end..],
        ]
        .concat(),
        None => data.to_vec(),
    }
}

/// The interface byte of a serialized state (after magic, version, length, checksum, GUID and
/// the state code): 0 Model Exchange, 1 Co-Simulation.
fn interface_of(buf: &[u8]) -> Option<u8> {
    let n = u32::from_le_bytes(buf.get(28..32)?.try_into().ok()?) as usize;
    buf.get(32usize.checked_add(n)?.checked_add(1)?).copied()
}

/// The serialized-state target: the first byte picks how the state is used after it is
/// accepted (the step size, the calls), the rest is the serialized state.
pub fn serialized_state(data: &[u8]) {
    let Some((&choice, rest)) = data.split_first() else {
        return;
    };
    let mut buf = with_current_guid(rest);
    fix_up(&mut buf);
    let fmi3 = buf.starts_with(b"FMI3");
    let me = interface_of(&buf) == Some(0);
    let kind = match (fmi3, me) {
        (false, false) => Kind::Fmi2Cs,
        (false, true) => Kind::Fmi2Me,
        (true, false) => Kind::Fmi3Cs {
            early_return: choice & 2 != 0,
            event_mode: false,
        },
        (true, true) => Kind::Fmi3Me,
    };
    let Some(slot) = instantiate(kind, c"fuzz") else {
        panic!("instantiation of {kind:?} failed");
    };
    let mut h: *mut c_void = null_mut();
    // SAFETY: a buffer of buf.len() bytes; h writable.
    let s = timed("DeserializeFMUState", || unsafe {
        if fmi3 {
            fmu::fmi3DeserializeFMUState(slot.c, buf.as_ptr(), buf.len(), &mut h)
        } else {
            fmu::fmi2DeSerializeFMUstate(slot.c, buf.as_ptr().cast(), buf.len(), &mut h)
        }
    });
    let accepted = if fmi3 {
        ok3("DeserializeFMUState", s)
    } else {
        ok2("DeserializeFMUState", s)
    };
    if !accepted {
        return;
    }
    // SAFETY: a handle of this instance.
    let s = timed("SetFMUState", || unsafe {
        if fmi3 {
            fmu::fmi3SetFMUState(slot.c, h)
        } else {
            fmu::fmi2SetFMUstate(slot.c, h)
        }
    });
    let set = if fmi3 {
        ok3("SetFMUState", s)
    } else {
        ok2("SetFMUState", s)
    };
    if !set {
        return;
    }
    check_outputs(&slot, "GetReal after restoring");
    let h_step = [0.1, 1.0, 1e-3, 1e12, 1e300, 7.5][usize::from(choice >> 2) % 6];
    exercise(&slot, h_step);
    // A state the FMU itself produces (after the calls above) must serialize and be accepted.
    round_trip(&slot);
}

/// Use a restored instance: read its time, step it (CS) or evaluate it (ME).
fn exercise(slot: &Slot, h: f64) {
    let c = slot.c;
    let (nx, ni) = me_sizes();
    // SAFETY: valid arrays of the sizes given, a live instance.
    unsafe {
        match slot.kind {
            Kind::Fmi2Cs => {
                let mut t = 0.0;
                let s = fmu::fmi2GetRealStatus(c, 2, &mut t); // fmi2LastSuccessfulTime
                if ok2("GetRealStatus", s) {
                    let s = timed("fmi2DoStep", || fmu::fmi2DoStep(c, t, h, 1));
                    if ok2("fmi2DoStep", s) {
                        check_outputs(slot, "fmi2GetReal after a step");
                    }
                }
            }
            Kind::Fmi3Cs { .. } => {
                let time_vr = VARIABLES.len() as u32;
                let mut t = 0.0;
                let s = fmu::fmi3GetFloat64(c, &time_vr, 1, &mut t, 1);
                if ok3("fmi3GetFloat64(time)", s) {
                    let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
                    let s = timed("fmi3DoStep", || {
                        fmu::fmi3DoStep(c, t, h, true, &mut e, &mut term, &mut early, &mut last)
                    });
                    if ok3("fmi3DoStep", s) {
                        assert!(last.is_finite(), "fmi3DoStep: lastSuccessfulTime {last}");
                        check_outputs(slot, "fmi3GetFloat64 after a step");
                    }
                }
            }
            Kind::Fmi2Me | Kind::Fmi3Me => {
                let fmi3 = slot.kind == Kind::Fmi3Me;
                let mut dx = vec![0.0; nx];
                let mut z = vec![0.0; ni];
                let mut x = vec![0.0; nx];
                let s = timed("GetDerivatives", || {
                    if fmi3 {
                        fmu::fmi3GetContinuousStateDerivatives(c, dx.as_mut_ptr(), nx)
                    } else {
                        fmu::fmi2GetDerivatives(c, dx.as_mut_ptr(), nx)
                    }
                });
                if if fmi3 {
                    ok3("derivatives", s)
                } else {
                    ok2("derivatives", s)
                } {
                    finite("GetDerivatives", "derivative", &dx);
                }
                let s = timed("GetEventIndicators", || {
                    if fmi3 {
                        fmu::fmi3GetEventIndicators(c, z.as_mut_ptr(), ni)
                    } else {
                        fmu::fmi2GetEventIndicators(c, z.as_mut_ptr(), ni)
                    }
                });
                if if fmi3 {
                    ok3("indicators", s)
                } else {
                    ok2("indicators", s)
                } {
                    finite("GetEventIndicators", "indicator", &z);
                }
                let s = timed("GetContinuousStates", || {
                    if fmi3 {
                        fmu::fmi3GetContinuousStates(c, x.as_mut_ptr(), nx)
                    } else {
                        fmu::fmi2GetContinuousStates(c, x.as_mut_ptr(), nx)
                    }
                });
                if if fmi3 {
                    ok3("states", s)
                } else {
                    ok2("states", s)
                } {
                    finite("GetContinuousStates", "state", &x);
                }
                check_outputs(slot, "GetReal (Model Exchange)");
            }
        }
    }
}

/// Serialize the instance's current state and deserialize it again: must be accepted.
fn round_trip(slot: &Slot) {
    let fmi3 = slot.kind.fmi3();
    let c = slot.c;
    let mut h: *mut c_void = null_mut();
    // SAFETY: valid pointers and sizes throughout; a live instance.
    unsafe {
        let s = if fmi3 {
            fmu::fmi3GetFMUState(c, &mut h)
        } else {
            fmu::fmi2GetFMUstate(c, &mut h)
        };
        if !(if fmi3 {
            ok3("GetFMUState", s)
        } else {
            ok2("GetFMUState", s)
        }) {
            return; // e.g. in state error after a refused step: no state can be taken
        }
        let mut n = 0usize;
        let s = if fmi3 {
            fmu::fmi3SerializedFMUStateSize(c, h, &mut n)
        } else {
            fmu::fmi2SerializedFMUstateSize(c, h, &mut n)
        };
        assert!(
            if fmi3 { ok3("size", s) } else { ok2("size", s) },
            "size of a state refused"
        );
        let mut bytes = vec![0u8; n];
        let s = if fmi3 {
            fmu::fmi3SerializeFMUState(c, h, bytes.as_mut_ptr(), n)
        } else {
            fmu::fmi2SerializeFMUstate(c, h, bytes.as_mut_ptr().cast(), n)
        };
        assert!(
            if fmi3 {
                ok3("serialize", s)
            } else {
                ok2("serialize", s)
            },
            "serialize refused"
        );
        let mut h2: *mut c_void = null_mut();
        let s = if fmi3 {
            fmu::fmi3DeserializeFMUState(c, bytes.as_ptr(), n, &mut h2)
        } else {
            fmu::fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), n, &mut h2)
        };
        assert!(
            if fmi3 {
                ok3("deserialize", s)
            } else {
                ok2("deserialize", s)
            },
            "the FMU refused a state it serialized itself: {}",
            why_refused(&bytes)
        );
    }
}

// ------------------------------------------------------------------ programs of calls

/// The call-program target: up to 64 calls over two instance slots.
pub fn call_program(data: &[u8]) {
    let mut b = Bytes::new(data);
    let mut slots: [Option<Slot>; 2] = [None, None];
    let mut steps = 0;
    while !b.done() && steps < 64 {
        steps += 1;
        let k = usize::from(b.byte() & 1);
        let op = b.byte();
        if op % 16 == 0 || slots[k].is_none() {
            slots[k] = None; // frees the old one
            slots[k] = instantiate_hostile(&mut b);
            continue;
        }
        if op % 16 == 1 {
            slots[k] = None;
            continue;
        }
        // the other instance, when it is of the same standard (a component of one standard
        // handed to the other's functions is a master's type error, not a test of the FMU)
        let fmi3 = slots[k].as_ref().is_some_and(|s| s.kind.fmi3());
        let other = slots[1 - k]
            .as_ref()
            .filter(|s| s.kind.fmi3() == fmi3)
            .map(|s| s.c);
        let slot = slots[k].as_mut().expect("checked");
        if slot.kind.fmi3() {
            call3(&mut b, slot, op, other);
        } else {
            call2(&mut b, slot, op, other);
        }
    }
}

/// An instantiation with hostile arguments (NULL or wrong GUID / token, NULL or empty name,
/// an fmuType outside the enum); it may be refused (None).
fn instantiate_hostile(b: &mut Bytes) -> Option<Slot> {
    let which = b.byte();
    let bad = b.byte() % 8;
    let (g, t) = (guid(), token());
    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    let name: *const c_char = match bad {
        1 => null(),
        2 => c"".as_ptr(),
        _ => c"fuzz".as_ptr(),
    };
    let id = |good: *const c_char| match bad {
        3 => null(),
        4 => wrong.as_ptr(),
        _ => good,
    };
    let kind = match which % 5 {
        0 => Kind::Fmi2Cs,
        1 => Kind::Fmi2Me,
        2 | 3 => Kind::Fmi3Cs {
            early_return: which & 8 != 0,
            event_mode: which & 16 != 0,
        },
        _ => Kind::Fmi3Me,
    };
    // SAFETY: NULL or valid C strings; callbacks NULL or valid.
    let c = timed("instantiate", || unsafe {
        match kind {
            Kind::Fmi2Cs | Kind::Fmi2Me => {
                let ty = match bad {
                    5 => 7,
                    _ => u32::from(kind == Kind::Fmi2Cs),
                };
                fmu::fmi2Instantiate(
                    name,
                    ty,
                    id(g.as_ptr()),
                    null(),
                    null(),
                    0,
                    i32::from(bad == 6),
                )
            }
            Kind::Fmi3Cs {
                early_return,
                event_mode,
            } => {
                let required = [0u32; 2];
                let (p, n) = if bad == 5 {
                    (required.as_ptr(), 2)
                } else {
                    (null(), 0)
                };
                fmu::fmi3InstantiateCoSimulation(
                    name,
                    id(t.as_ptr()),
                    null(),
                    false,
                    bad == 6,
                    event_mode,
                    early_return,
                    p,
                    n,
                    null_mut(),
                    Some(log3),
                    None,
                )
            }
            Kind::Fmi3Me => {
                if bad == 5 {
                    fmu::fmi3InstantiateScheduledExecution(
                        name,
                        t.as_ptr(),
                        null(),
                        false,
                        false,
                        null_mut(),
                        Some(log3),
                        None,
                        None,
                        None,
                    )
                } else {
                    fmu::fmi3InstantiateModelExchange(
                        name,
                        id(t.as_ptr()),
                        null(),
                        false,
                        bad == 6,
                        null_mut(),
                        Some(log3),
                    )
                }
            }
        }
    });
    (!c.is_null()).then(|| Slot {
        kind,
        c,
        states: vec![],
        time: 0.0,
    })
}

/// An FMU-state handle: one the instance gave out, one of the other instance, NULL or garbage.
fn handle(b: &mut Bytes, slot: &Slot) -> *mut c_void {
    match b.byte() % 5 {
        0 => null_mut(),
        1 => std::ptr::without_provenance_mut(usize::from(b.byte()) + 1),
        2 => std::ptr::without_provenance_mut(usize::MAX),
        _ if !slot.states.is_empty() => slot.states[usize::from(b.byte()) % slot.states.len()],
        _ => null_mut(),
    }
}

/// The time of a step: mostly where the instance is (as the harness tracks it), or hostile.
fn step_start(b: &mut Bytes, slot: &Slot) -> f64 {
    if b.byte() % 4 == 0 {
        b.real()
    } else {
        slot.time
    }
}

/// One FMI 2.0 call chosen by `op`.
fn call2(b: &mut Bytes, slot: &mut Slot, op: u8, other: Option<*mut c_void>) {
    let c = if b.byte() % 32 == 0 {
        other.unwrap_or(null_mut())
    } else {
        slot.c
    };
    let (nx, ni) = me_sizes();
    let nv = VARIABLES.len();
    // SAFETY: every array passed has the count passed with it, or is NULL, or the count is
    // beyond 2^20 (see `Array`); strings are valid C strings; `c` is a live instance or NULL.
    unsafe {
        match op % 41 {
            2 => {
                let (td, tol, start, sd, stop) = (b.flag(), b.real(), b.real(), b.flag(), b.real());
                let s = timed("fmi2SetupExperiment", || {
                    fmu::fmi2SetupExperiment(c, td.into(), tol, start, sd.into(), stop)
                });
                if ok2("fmi2SetupExperiment", s) && c == slot.c {
                    slot.time = start;
                }
            }
            3 => {
                ok2(
                    "fmi2EnterInitializationMode",
                    timed("enter", || fmu::fmi2EnterInitializationMode(c)),
                );
            }
            4 => {
                ok2(
                    "fmi2ExitInitializationMode",
                    timed("exit", || fmu::fmi2ExitInitializationMode(c)),
                );
            }
            5 => {
                ok2(
                    "fmi2Terminate",
                    timed("terminate", || fmu::fmi2Terminate(c)),
                );
            }
            6 => {
                if ok2("fmi2Reset", timed("reset", || fmu::fmi2Reset(c))) && c == slot.c {
                    slot.time = 0.0;
                }
            }
            7 | 8 => {
                let n = b.count(nv);
                let vr0 = b.vr();
                let mut vr = Array::new(n, b.byte() % 16 == 0, vr0);
                let mut out = Array::new(n, b.byte() % 16 == 0, 0.0f64);
                let s = timed("fmi2GetReal", || {
                    fmu::fmi2GetReal(c, vr.cptr(), n, out.ptr())
                });
                if ok2("fmi2GetReal", s) && n <= MAX_ELEMENTS {
                    let def = VARIABLES.get(vr0 as usize);
                    if def.is_some_and(|d| {
                        matches!(d.causality, Causality::Output | Causality::Local)
                    }) {
                        finite("fmi2GetReal", "value", &out.buf);
                    }
                }
            }
            9 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut out = Array::new(n, b.byte() % 16 == 0, 0i32);
                ok2(
                    "fmi2GetInteger",
                    timed("GetInteger", || {
                        fmu::fmi2GetInteger(c, vr.cptr(), n, out.ptr())
                    }),
                );
            }
            10 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut out = Array::new(n, b.byte() % 16 == 0, 0i32);
                ok2(
                    "fmi2GetBoolean",
                    timed("GetBoolean", || {
                        fmu::fmi2GetBoolean(c, vr.cptr(), n, out.ptr())
                    }),
                );
            }
            11 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut out = Array::new(n, b.byte() % 16 == 0, null::<c_char>());
                ok2(
                    "fmi2GetString",
                    timed("GetString", || {
                        fmu::fmi2GetString(c, vr.cptr(), n, out.ptr())
                    }),
                );
            }
            12 | 13 | 14 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut x = Array::new(n, b.byte() % 16 == 0, b.real());
                ok2(
                    "fmi2SetReal",
                    timed("SetReal", || fmu::fmi2SetReal(c, vr.cptr(), n, x.cptr())),
                );
            }
            15 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let v = [0, 1, -1, i32::MAX, i32::MIN, 3][usize::from(b.byte()) % 6];
                let mut x = Array::new(n, b.byte() % 16 == 0, v);
                ok2(
                    "fmi2SetInteger",
                    timed("SetInteger", || {
                        fmu::fmi2SetInteger(c, vr.cptr(), n, x.cptr())
                    }),
                );
            }
            16 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut x = Array::new(n, b.byte() % 16 == 0, i32::from(b.byte()) - 1);
                ok2(
                    "fmi2SetBoolean",
                    timed("SetBoolean", || {
                        fmu::fmi2SetBoolean(c, vr.cptr(), n, x.cptr())
                    }),
                );
            }
            17 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let text: *const c_char = if b.flag() { null() } else { c"x".as_ptr() };
                let mut x = Array::new(n, b.byte() % 16 == 0, text);
                ok2(
                    "fmi2SetString",
                    timed("SetString", || {
                        fmu::fmi2SetString(c, vr.cptr(), n, x.cptr())
                    }),
                );
            }
            18 => {
                let mut h = handle(b, slot);
                let p: *mut *mut c_void = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut h
                };
                if ok2(
                    "fmi2GetFMUstate",
                    timed("GetFMUstate", || fmu::fmi2GetFMUstate(c, p)),
                ) && !h.is_null()
                {
                    slot.states.push(h);
                }
            }
            19 => {
                let h = handle(b, slot);
                if ok2(
                    "fmi2SetFMUstate",
                    timed("SetFMUstate", || fmu::fmi2SetFMUstate(c, h)),
                ) {
                    let mut t = 0.0;
                    if fmu::fmi2GetRealStatus(c, 2, &mut t) == 0 {
                        slot.time = t;
                    }
                }
            }
            20 => {
                let mut h = handle(b, slot);
                let p: *mut *mut c_void = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut h
                };
                ok2(
                    "fmi2FreeFMUstate",
                    timed("FreeFMUstate", || fmu::fmi2FreeFMUstate(c, p)),
                );
            }
            21 | 22 => {
                let h = handle(b, slot);
                let mut n = 0usize;
                let p: *mut usize = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut n
                };
                let _ = ok2(
                    "size",
                    timed("SerializedFMUstateSize", || {
                        fmu::fmi2SerializedFMUstateSize(c, h, p)
                    }),
                );
                let m = if b.flag() { n } else { b.count(n) };
                let mut out = Array::new(m, b.byte() % 16 == 0, 0 as c_char);
                if ok2(
                    "fmi2SerializeFMUstate",
                    timed("Serialize", || {
                        fmu::fmi2SerializeFMUstate(c, h, out.ptr(), m)
                    }),
                ) && m <= MAX_ELEMENTS
                {
                    // flip a byte (the checksum must catch it) or not, and read it back
                    if b.flag() && !out.buf.is_empty() {
                        let i = usize::from(b.byte()) % out.buf.len();
                        out.buf[i] ^= 1 << (b.byte() % 8);
                    }
                    let mut h2: *mut c_void = null_mut();
                    if ok2(
                        "fmi2DeSerializeFMUstate",
                        timed("Deserialize", || {
                            fmu::fmi2DeSerializeFMUstate(c, out.cptr(), m, &mut h2)
                        }),
                    ) {
                        slot.states.push(h2);
                    }
                }
            }
            23 => {
                let m = b.count(64);
                let mut bytes = Array::new(m, b.byte() % 16 == 0, b.byte() as c_char);
                let mut h2 = handle(b, slot);
                ok2(
                    "fmi2DeSerializeFMUstate",
                    timed("Deserialize", || {
                        fmu::fmi2DeSerializeFMUstate(c, bytes.cptr(), m, &mut h2)
                    }),
                );
            }
            24 => {
                let n = b.count(1);
                let mut v = Array::new(n, b.flag(), 0u32);
                let mut d = Array::new(n, b.flag(), 0.0f64);
                ok2(
                    "fmi2GetDirectionalDerivative",
                    timed("GetDirectionalDerivative", || {
                        fmu::fmi2GetDirectionalDerivative(
                            c,
                            v.cptr(),
                            n,
                            v.cptr(),
                            n,
                            d.cptr(),
                            d.ptr(),
                        )
                    }),
                );
            }
            25 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut order = Array::new(n, b.byte() % 16 == 0, i32::from(b.byte() % 4) - 1);
                let mut x = Array::new(n, b.byte() % 16 == 0, b.real());
                ok2(
                    "fmi2SetRealInputDerivatives",
                    timed("SetRealInputDerivatives", || {
                        fmu::fmi2SetRealInputDerivatives(c, vr.cptr(), n, order.cptr(), x.cptr())
                    }),
                );
            }
            26 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut order = Array::new(n, b.byte() % 16 == 0, i32::from(b.byte() % 4) - 1);
                let mut x = Array::new(n, b.byte() % 16 == 0, 0.0);
                if ok2(
                    "fmi2GetRealOutputDerivatives",
                    timed("GetRealOutputDerivatives", || {
                        fmu::fmi2GetRealOutputDerivatives(c, vr.cptr(), n, order.cptr(), x.ptr())
                    }),
                ) && n <= MAX_ELEMENTS
                {
                    finite("fmi2GetRealOutputDerivatives", "derivative", &x.buf);
                }
            }
            27..=30 => {
                let t = step_start(b, slot);
                let h = b.real();
                let s = timed("fmi2DoStep", || fmu::fmi2DoStep(c, t, h, b.flag().into()));
                if ok2("fmi2DoStep", s) && c == slot.c {
                    slot.time = t + h;
                    check_outputs(slot, "fmi2GetReal after a step");
                }
            }
            31 => {
                ok2(
                    "fmi2CancelStep",
                    timed("CancelStep", || fmu::fmi2CancelStep(c)),
                );
            }
            32 => {
                let kind = u32::from(b.byte() % 6);
                let mut st = 0u32;
                let mut r = 0.0;
                let mut i = 0i32;
                let mut text: *const c_char = null();
                ok2(
                    "fmi2GetStatus",
                    timed("GetStatus", || fmu::fmi2GetStatus(c, kind, &mut st)),
                );
                ok2(
                    "fmi2GetRealStatus",
                    timed("GetRealStatus", || fmu::fmi2GetRealStatus(c, kind, &mut r)),
                );
                ok2(
                    "fmi2GetIntegerStatus",
                    timed("GetIntegerStatus", || {
                        fmu::fmi2GetIntegerStatus(c, kind, &mut i)
                    }),
                );
                ok2(
                    "fmi2GetBooleanStatus",
                    timed("GetBooleanStatus", || {
                        fmu::fmi2GetBooleanStatus(c, kind, &mut i)
                    }),
                );
                ok2(
                    "fmi2GetStringStatus",
                    timed("GetStringStatus", || {
                        fmu::fmi2GetStringStatus(c, kind, &mut text)
                    }),
                );
                ok2(
                    "fmi2GetStatus(NULL)",
                    fmu::fmi2GetStatus(c, kind, null_mut()),
                );
            }
            33 => {
                ok2(
                    "fmi2EnterEventMode",
                    timed("EnterEventMode", || fmu::fmi2EnterEventMode(c)),
                );
            }
            34 => {
                let mut info = s2::fmi2EventInfo {
                    newDiscreteStatesNeeded: 0,
                    terminateSimulation: 0,
                    nominalsOfContinuousStatesChanged: 0,
                    valuesOfContinuousStatesChanged: 0,
                    nextEventTimeDefined: 0,
                    nextEventTime: 0.0,
                };
                let p: *mut s2::fmi2EventInfo = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut info
                };
                ok2(
                    "fmi2NewDiscreteStates",
                    timed("NewDiscreteStates", || fmu::fmi2NewDiscreteStates(c, p)),
                );
            }
            35 => {
                ok2(
                    "fmi2EnterContinuousTimeMode",
                    timed("EnterContinuousTimeMode", || {
                        fmu::fmi2EnterContinuousTimeMode(c)
                    }),
                );
            }
            36 => {
                let (mut e, mut t) = (0, 0);
                let pe: *mut i32 = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut e
                };
                ok2(
                    "fmi2CompletedIntegratorStep",
                    timed("CompletedIntegratorStep", || {
                        fmu::fmi2CompletedIntegratorStep(c, b.flag().into(), pe, &mut t)
                    }),
                );
            }
            37 => {
                ok2(
                    "fmi2SetTime",
                    timed("SetTime", || fmu::fmi2SetTime(c, b.real())),
                );
            }
            38 => {
                let n = b.count(nx);
                let mut x = Array::new(n, b.byte() % 16 == 0, b.real());
                if n <= MAX_ELEMENTS && !x.buf.is_empty() {
                    let i = usize::from(b.byte()) % x.buf.len();
                    x.buf[i] = b.real();
                }
                ok2(
                    "fmi2SetContinuousStates",
                    timed("SetContinuousStates", || {
                        fmu::fmi2SetContinuousStates(c, x.cptr(), n)
                    }),
                );
            }
            39 => {
                let which = b.byte() % 4;
                let own = if which == 1 { ni } else { nx };
                let n = b.count(own);
                let mut out = Array::new(n, b.byte() % 16 == 0, 0.0);
                let s = timed("fmi2 ME get", || match which {
                    0 => fmu::fmi2GetDerivatives(c, out.ptr(), n),
                    1 => fmu::fmi2GetEventIndicators(c, out.ptr(), n),
                    2 => fmu::fmi2GetContinuousStates(c, out.ptr(), n),
                    _ => fmu::fmi2GetNominalsOfContinuousStates(c, out.ptr(), n),
                });
                if ok2("fmi2 ME get", s) && n <= MAX_ELEMENTS {
                    finite("fmi2 Model Exchange get", "element", &out.buf);
                }
            }
            _ => {
                let n = b.count(2);
                let name =
                    [c"logAll".as_ptr(), c"nonsense".as_ptr(), null()][usize::from(b.byte()) % 3];
                let mut cats = Array::new(n, b.byte() % 8 == 0, name);
                ok2(
                    "fmi2SetDebugLogging",
                    timed("SetDebugLogging", || {
                        fmu::fmi2SetDebugLogging(c, b.flag().into(), n, cats.cptr())
                    }),
                );
                let _ = (
                    CStr::from_ptr(fmu::fmi2GetVersion()),
                    CStr::from_ptr(fmu::fmi2GetTypesPlatform()),
                );
            }
        }
    }
}

/// A get or set of one of the FMI 3.0 value types this FMU has no variables of (or has).
macro_rules! typed3 {
    ($b:expr, $c:expr, $get:ident, $set:ident, $t:ty, $fill:expr) => {{
        let n = $b.count(1);
        let mut vr = Array::new(n, $b.byte() % 16 == 0, $b.vr());
        let m = if $b.flag() { n } else { $b.count(n) };
        let mut x = Array::new(m, $b.byte() % 16 == 0, $fill);
        if $b.flag() {
            ok3(
                stringify!($get),
                timed(stringify!($get), || fmu::$get($c, vr.cptr(), n, x.ptr(), m)),
            );
        } else {
            ok3(
                stringify!($set),
                timed(stringify!($set), || {
                    fmu::$set($c, vr.cptr(), n, x.cptr(), m)
                }),
            );
        }
    }};
}

/// One FMI 3.0 call chosen by `op`.
fn call3(b: &mut Bytes, slot: &mut Slot, op: u8, other: Option<*mut c_void>) {
    let c = if b.byte() % 32 == 0 {
        other.unwrap_or(null_mut())
    } else {
        slot.c
    };
    let (nx, ni) = me_sizes();
    let nv = VARIABLES.len();
    // SAFETY: as in `call2`.
    unsafe {
        match op % 48 {
            2 => {
                let (td, tol, start, sd, stop) = (b.flag(), b.real(), b.real(), b.flag(), b.real());
                let s = timed("fmi3EnterInitializationMode", || {
                    fmu::fmi3EnterInitializationMode(c, td, tol, start, sd, stop)
                });
                if ok3("fmi3EnterInitializationMode", s) && c == slot.c {
                    slot.time = start;
                }
            }
            3 => {
                if ok3(
                    "fmi3ExitInitializationMode",
                    timed("exit", || fmu::fmi3ExitInitializationMode(c)),
                ) {
                    let time_vr = nv as u32;
                    let mut t = 0.0;
                    if fmu::fmi3GetFloat64(c, &time_vr, 1, &mut t, 1) == 0 {
                        slot.time = t;
                    }
                }
            }
            4 => {
                ok3(
                    "fmi3EnterEventMode",
                    timed("EnterEventMode", || fmu::fmi3EnterEventMode(c)),
                );
            }
            5 => {
                ok3(
                    "fmi3Terminate",
                    timed("Terminate", || fmu::fmi3Terminate(c)),
                );
            }
            6 => {
                if ok3("fmi3Reset", timed("Reset", || fmu::fmi3Reset(c))) && c == slot.c {
                    slot.time = 0.0;
                }
            }
            7 | 8 => {
                let n = b.count(nv);
                let vr0 = b.vr();
                let mut vr = Array::new(n, b.byte() % 16 == 0, vr0);
                let m = if b.flag() { n } else { b.count(n) };
                let mut out = Array::new(m, b.byte() % 16 == 0, 0.0f64);
                let s = timed("fmi3GetFloat64", || {
                    fmu::fmi3GetFloat64(c, vr.cptr(), n, out.ptr(), m)
                });
                if ok3("fmi3GetFloat64", s) && m <= MAX_ELEMENTS {
                    let def = VARIABLES.get(vr0 as usize);
                    let extra = vr0 as usize >= nv; // time and event indicators
                    if extra
                        || def.is_some_and(|d| {
                            matches!(d.causality, Causality::Output | Causality::Local)
                        })
                    {
                        finite("fmi3GetFloat64", "value", &out.buf);
                    }
                }
            }
            9 | 10 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let m = if b.flag() { n } else { b.count(n) };
                let mut x = Array::new(m, b.byte() % 16 == 0, b.real());
                ok3(
                    "fmi3SetFloat64",
                    timed("SetFloat64", || {
                        fmu::fmi3SetFloat64(c, vr.cptr(), n, x.cptr(), m)
                    }),
                );
            }
            11 => typed3!(
                b,
                c,
                fmi3GetInt32,
                fmi3SetInt32,
                i32,
                [0, 1, -1, i32::MAX, i32::MIN][usize::from(b.byte()) % 5]
            ),
            12 => typed3!(b, c, fmi3GetBoolean, fmi3SetBoolean, bool, b.flag()),
            13 => match b.byte() % 9 {
                0 => typed3!(b, c, fmi3GetFloat32, fmi3SetFloat32, f32, b.real() as f32),
                1 => typed3!(b, c, fmi3GetInt8, fmi3SetInt8, i8, -1),
                2 => typed3!(b, c, fmi3GetUInt8, fmi3SetUInt8, u8, 1),
                3 => typed3!(b, c, fmi3GetInt16, fmi3SetInt16, i16, -1),
                4 => typed3!(b, c, fmi3GetUInt16, fmi3SetUInt16, u16, 1),
                5 => typed3!(b, c, fmi3GetUInt32, fmi3SetUInt32, u32, 1),
                6 => typed3!(b, c, fmi3GetInt64, fmi3SetInt64, i64, -1),
                7 => typed3!(b, c, fmi3GetUInt64, fmi3SetUInt64, u64, 1),
                _ => typed3!(
                    b,
                    c,
                    fmi3GetString,
                    fmi3SetString,
                    *const c_char,
                    c"x".as_ptr()
                ),
            },
            14 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut sizes = Array::new(n, b.flag(), 0usize);
                let mut vals = Array::new(n, b.flag(), null::<u8>());
                ok3(
                    "fmi3GetBinary",
                    fmu::fmi3GetBinary(c, vr.cptr(), n, sizes.ptr(), vals.ptr(), n),
                );
                ok3(
                    "fmi3SetBinary",
                    fmu::fmi3SetBinary(c, vr.cptr(), n, sizes.cptr(), vals.cptr(), n),
                );
            }
            15 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut f = Array::new(n, b.flag(), false);
                let mut d = Array::new(n, b.flag(), 0.0f64);
                let mut u = Array::new(n, b.flag(), 0u64);
                let mut u2 = Array::new(n, b.flag(), 0u64);
                let mut q = Array::new(n, b.flag(), 0u32);
                let v = vr.cptr();
                ok3("fmi3GetClock", fmu::fmi3GetClock(c, v, n, f.ptr()));
                ok3("fmi3SetClock", fmu::fmi3SetClock(c, v, n, f.cptr()));
                ok3(
                    "fmi3GetIntervalDecimal",
                    fmu::fmi3GetIntervalDecimal(c, v, n, d.ptr(), q.ptr()),
                );
                ok3(
                    "fmi3GetIntervalFraction",
                    fmu::fmi3GetIntervalFraction(c, v, n, u.ptr(), u2.ptr(), q.ptr()),
                );
                ok3(
                    "fmi3GetShiftDecimal",
                    fmu::fmi3GetShiftDecimal(c, v, n, d.ptr()),
                );
                ok3(
                    "fmi3GetShiftFraction",
                    fmu::fmi3GetShiftFraction(c, v, n, u.ptr(), u2.ptr()),
                );
                ok3(
                    "fmi3SetIntervalDecimal",
                    fmu::fmi3SetIntervalDecimal(c, v, n, d.cptr()),
                );
                ok3(
                    "fmi3SetIntervalFraction",
                    fmu::fmi3SetIntervalFraction(c, v, n, u.cptr(), u2.cptr()),
                );
                ok3(
                    "fmi3SetShiftDecimal",
                    fmu::fmi3SetShiftDecimal(c, v, n, d.cptr()),
                );
                ok3(
                    "fmi3SetShiftFraction",
                    fmu::fmi3SetShiftFraction(c, v, n, u.cptr(), u2.cptr()),
                );
                ok3(
                    "fmi3ActivateModelPartition",
                    fmu::fmi3ActivateModelPartition(c, b.vr(), b.real()),
                );
                ok3(
                    "fmi3EnterConfigurationMode",
                    fmu::fmi3EnterConfigurationMode(c),
                );
                ok3(
                    "fmi3ExitConfigurationMode",
                    fmu::fmi3ExitConfigurationMode(c),
                );
                ok3(
                    "fmi3EvaluateDiscreteStates",
                    fmu::fmi3EvaluateDiscreteStates(c),
                );
            }
            16 | 17 => {
                let vr = b.vr();
                let mut n = 0usize;
                let p: *mut usize = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut n
                };
                let _ = ok3(
                    "fmi3GetNumberOfVariableDependencies",
                    timed("deps", || {
                        fmu::fmi3GetNumberOfVariableDependencies(c, vr, p)
                    }),
                );
                let m = if b.flag() { n } else { b.count(n) };
                let null = b.byte() % 8 == 0;
                let mut di = Array::new(m, null, 0usize);
                let mut ind = Array::new(m, false, 0u32);
                let mut ii = Array::new(m, false, 0usize);
                let mut k = Array::new(m, false, 0u32);
                ok3(
                    "fmi3GetVariableDependencies",
                    timed("GetVariableDependencies", || {
                        fmu::fmi3GetVariableDependencies(
                            c,
                            vr,
                            di.ptr(),
                            ind.ptr(),
                            ii.ptr(),
                            k.ptr(),
                            m,
                        )
                    }),
                );
            }
            18 => {
                let mut h = handle(b, slot);
                let p: *mut *mut c_void = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut h
                };
                if ok3(
                    "fmi3GetFMUState",
                    timed("GetFMUState", || fmu::fmi3GetFMUState(c, p)),
                ) && !h.is_null()
                {
                    slot.states.push(h);
                }
            }
            19 => {
                let h = handle(b, slot);
                if ok3(
                    "fmi3SetFMUState",
                    timed("SetFMUState", || fmu::fmi3SetFMUState(c, h)),
                ) {
                    let time_vr = nv as u32;
                    let mut t = 0.0;
                    if fmu::fmi3GetFloat64(c, &time_vr, 1, &mut t, 1) == 0 {
                        slot.time = t;
                    }
                }
            }
            20 => {
                let mut h = handle(b, slot);
                let p: *mut *mut c_void = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut h
                };
                ok3(
                    "fmi3FreeFMUState",
                    timed("FreeFMUState", || fmu::fmi3FreeFMUState(c, p)),
                );
            }
            21 | 22 => {
                let h = handle(b, slot);
                let mut n = 0usize;
                let p: *mut usize = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut n
                };
                let _ = ok3(
                    "size",
                    timed("SerializedFMUStateSize", || {
                        fmu::fmi3SerializedFMUStateSize(c, h, p)
                    }),
                );
                let m = if b.flag() { n } else { b.count(n) };
                let mut out = Array::new(m, b.byte() % 16 == 0, 0u8);
                if ok3(
                    "fmi3SerializeFMUState",
                    timed("Serialize", || {
                        fmu::fmi3SerializeFMUState(c, h, out.ptr(), m)
                    }),
                ) && m <= MAX_ELEMENTS
                {
                    if b.flag() && !out.buf.is_empty() {
                        let i = usize::from(b.byte()) % out.buf.len();
                        out.buf[i] ^= 1 << (b.byte() % 8);
                    }
                    let mut h2: *mut c_void = null_mut();
                    if ok3(
                        "fmi3DeserializeFMUState",
                        timed("Deserialize", || {
                            fmu::fmi3DeserializeFMUState(c, out.cptr(), m, &mut h2)
                        }),
                    ) {
                        slot.states.push(h2);
                    }
                }
            }
            23 => {
                let m = b.count(64);
                let mut bytes = Array::new(m, b.byte() % 16 == 0, b.byte());
                let mut h2 = handle(b, slot);
                ok3(
                    "fmi3DeserializeFMUState",
                    timed("Deserialize", || {
                        fmu::fmi3DeserializeFMUState(c, bytes.cptr(), m, &mut h2)
                    }),
                );
            }
            24 => {
                let n = b.count(1);
                let mut v = Array::new(n, b.flag(), 0u32);
                let mut d = Array::new(n, b.flag(), 0.0f64);
                ok3(
                    "fmi3GetDirectionalDerivative",
                    fmu::fmi3GetDirectionalDerivative(
                        c,
                        v.cptr(),
                        n,
                        v.cptr(),
                        n,
                        d.cptr(),
                        n,
                        d.ptr(),
                        n,
                    ),
                );
                ok3(
                    "fmi3GetAdjointDerivative",
                    fmu::fmi3GetAdjointDerivative(
                        c,
                        v.cptr(),
                        n,
                        v.cptr(),
                        n,
                        d.cptr(),
                        n,
                        d.ptr(),
                        n,
                    ),
                );
            }
            25 => {
                let n = b.count(1);
                let mut vr = Array::new(n, b.byte() % 16 == 0, b.vr());
                let mut order = Array::new(n, b.byte() % 16 == 0, i32::from(b.byte() % 4) - 1);
                let m = if b.flag() { n } else { b.count(n) };
                let mut x = Array::new(m, b.byte() % 16 == 0, 0.0);
                if ok3(
                    "fmi3GetOutputDerivatives",
                    timed("GetOutputDerivatives", || {
                        fmu::fmi3GetOutputDerivatives(c, vr.cptr(), n, order.cptr(), x.ptr(), m)
                    }),
                ) && m <= MAX_ELEMENTS
                {
                    finite("fmi3GetOutputDerivatives", "derivative", &x.buf);
                }
            }
            26..=30 => {
                let t = step_start(b, slot);
                let h = b.real();
                let (mut e, mut term, mut early, mut last) = (false, false, false, 0.0);
                let pl: *mut f64 = if b.byte() % 16 == 0 {
                    null_mut()
                } else {
                    &mut last
                };
                let s = timed("fmi3DoStep", || {
                    fmu::fmi3DoStep(c, t, h, b.flag(), &mut e, &mut term, &mut early, pl)
                });
                if ok3("fmi3DoStep", s) && c == slot.c {
                    assert!(
                        last.is_finite(),
                        "fmi3DoStep returned OK with lastSuccessfulTime {last}"
                    );
                    slot.time = last;
                    check_outputs(slot, "fmi3GetFloat64 after a step");
                }
            }
            31 => {
                let mut f = [false; 5];
                let mut next = 0.0;
                let [a, b2, c2, d2, e2] = &mut f;
                let p: *mut bool = if b.byte() % 8 == 0 { null_mut() } else { a };
                if ok3(
                    "fmi3UpdateDiscreteStates",
                    timed("UpdateDiscreteStates", || {
                        fmu::fmi3UpdateDiscreteStates(c, p, b2, c2, d2, e2, &mut next)
                    }),
                ) && *e2
                {
                    assert!(next.is_finite(), "nextEventTime {next} after OK");
                }
            }
            32 => {
                ok3(
                    "fmi3EnterContinuousTimeMode",
                    timed("EnterContinuousTimeMode", || {
                        fmu::fmi3EnterContinuousTimeMode(c)
                    }),
                );
            }
            33 => {
                let (mut e, mut t) = (false, false);
                let pe: *mut bool = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut e
                };
                ok3(
                    "fmi3CompletedIntegratorStep",
                    timed("CompletedIntegratorStep", || {
                        fmu::fmi3CompletedIntegratorStep(c, b.flag(), pe, &mut t)
                    }),
                );
            }
            34 => {
                ok3(
                    "fmi3SetTime",
                    timed("SetTime", || fmu::fmi3SetTime(c, b.real())),
                );
            }
            35 => {
                let n = b.count(nx);
                let mut x = Array::new(n, b.byte() % 16 == 0, b.real());
                if n <= MAX_ELEMENTS && !x.buf.is_empty() {
                    let i = usize::from(b.byte()) % x.buf.len();
                    x.buf[i] = b.real();
                }
                ok3(
                    "fmi3SetContinuousStates",
                    timed("SetContinuousStates", || {
                        fmu::fmi3SetContinuousStates(c, x.cptr(), n)
                    }),
                );
            }
            36 | 37 => {
                let which = b.byte() % 4;
                let own = if which == 1 { ni } else { nx };
                let n = b.count(own);
                let mut out = Array::new(n, b.byte() % 16 == 0, 0.0);
                let s = timed("fmi3 ME get", || match which {
                    0 => fmu::fmi3GetContinuousStateDerivatives(c, out.ptr(), n),
                    1 => fmu::fmi3GetEventIndicators(c, out.ptr(), n),
                    2 => fmu::fmi3GetContinuousStates(c, out.ptr(), n),
                    _ => fmu::fmi3GetNominalsOfContinuousStates(c, out.ptr(), n),
                });
                if ok3("fmi3 ME get", s) && n <= MAX_ELEMENTS {
                    finite("fmi3 Model Exchange get", "element", &out.buf);
                }
            }
            38 => {
                let mut n = 0usize;
                let p: *mut usize = if b.byte() % 8 == 0 {
                    null_mut()
                } else {
                    &mut n
                };
                ok3(
                    "fmi3GetNumberOfEventIndicators",
                    fmu::fmi3GetNumberOfEventIndicators(c, p),
                );
                ok3(
                    "fmi3GetNumberOfContinuousStates",
                    fmu::fmi3GetNumberOfContinuousStates(c, p),
                );
            }
            39 => {
                ok3(
                    "fmi3EnterStepMode",
                    timed("EnterStepMode", || fmu::fmi3EnterStepMode(c)),
                );
            }
            _ => {
                let n = b.count(2);
                let name =
                    [c"logAll".as_ptr(), c"nonsense".as_ptr(), null()][usize::from(b.byte()) % 3];
                let mut cats = Array::new(n, b.byte() % 8 == 0, name);
                ok3(
                    "fmi3SetDebugLogging",
                    timed("SetDebugLogging", || {
                        fmu::fmi3SetDebugLogging(c, b.flag(), n, cats.cptr())
                    }),
                );
                let _ = CStr::from_ptr(fmu::fmi3GetVersion());
            }
        }
    }
}

/// The serialized current state of an instance (for the seed corpus).
pub fn serialized(slot: &Slot) -> Option<Vec<u8>> {
    let fmi3 = slot.kind.fmi3();
    let c = slot.c;
    let mut h: *mut c_void = null_mut();
    let mut n = 0usize;
    // SAFETY: valid pointers and sizes; a live instance.
    unsafe {
        let s = if fmi3 {
            fmu::fmi3GetFMUState(c, &mut h)
        } else {
            fmu::fmi2GetFMUstate(c, &mut h)
        };
        if s != 0 {
            return None;
        }
        if fmi3 {
            fmu::fmi3SerializedFMUStateSize(c, h, &mut n);
        } else {
            fmu::fmi2SerializedFMUstateSize(c, h, &mut n);
        }
        let mut bytes = vec![0u8; n];
        let s = if fmi3 {
            fmu::fmi3SerializeFMUState(c, h, bytes.as_mut_ptr(), n)
        } else {
            fmu::fmi2SerializeFMUstate(c, h, bytes.as_mut_ptr().cast(), n)
        };
        (s == 0).then_some(bytes)
    }
}

/// Why the model refuses the model part of a serialized state (a diagnostic for the
/// round-trip oracle; the FMI 2.0 instances here have no logger).
fn why_refused(buf: &[u8]) -> String {
    use fmi_layer::Model;
    let u32_at = |at: usize| {
        buf.get(at..at + 4)
            .map_or(0, |b| u32::from_le_bytes(b.try_into().unwrap()) as usize)
    };
    let mut at = 32 + u32_at(28) + 2 + 24 + 18 + 1;
    let n = u32_at(at);
    at += 4 + 9 * n;
    at += 4 + 16 * u32_at(at);
    match buf.get(at) {
        Some(1) => match buf.get(at + 9..) {
            Some(model) => match fmu::model::TramcarBrake::deserialize(model) {
                Ok(_) => "the model part is accepted (the wrapper is refused)".into(),
                Err(e) => e.0,
            },
            None => "truncated".into(),
        },
        _ => "no model part".into(),
    }
}
