//! A small FMI 3.0 master for the tests: the built cdylib through its C ABI (fmi-sys's
//! libloading bindings of the FMI 3.0 headers) with a plain (non-variadic, FMI 3.0 has no
//! format strings) C logger that captures every message per instance, keyed by the
//! `instanceEnvironment` pointer each instance is given.

#![allow(dead_code, unused_imports)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

pub use fmi_sys::fmi3 as sys3;
use sys3::{fmi3FMUState, fmi3Instance, Fmi3Binding};
pub use tramcar_brake::generated::{vr, INSTANTIATION_TOKEN};
pub use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

pub const OK: u32 = sys3::fmi3Status_fmi3OK;
pub const WARNING: u32 = sys3::fmi3Status_fmi3Warning;
pub const DISCARD: u32 = sys3::fmi3Status_fmi3Discard;
pub const ERROR: u32 = sys3::fmi3Status_fmi3Error;
pub const FATAL: u32 = sys3::fmi3Status_fmi3Fatal;

/// The library's FMI 3.0 functions, loaded once per test process.
pub fn lib3() -> &'static Fmi3Binding {
    static LIB: OnceLock<Fmi3Binding> = OnceLock::new();
    LIB.get_or_init(|| {
        // SAFETY: loading our own cdylib runs no foreign initialisation code.
        unsafe { Fmi3Binding::new(super::library_path()) }.expect("load the cdylib (FMI 3.0)")
    })
}

/// Every message of the C logger: (instance id, status, category, message).
type Logged = (usize, u32, String, String);

fn log_store() -> &'static Mutex<Vec<Logged>> {
    static STORE: OnceLock<Mutex<Vec<Logged>>> = OnceLock::new();
    STORE.get_or_init(|| Mutex::new(Vec::new()))
}

/// The `fmi3LogMessageCallback` of every test instance.
unsafe extern "C" fn log_message(
    environment: *mut c_void,
    status: u32,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let entry = (environment as usize, status, text(category), text(message));
    if let Ok(mut store) = log_store().lock() {
        store.push(entry);
    }
}

/// The interface and the Co-Simulation options an instance was created with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `fmi3InstantiateCoSimulation`.
    Cs {
        event_mode_used: bool,
        early_return_allowed: bool,
    },
    /// `fmi3InstantiateModelExchange`.
    Me,
}

impl Kind {
    pub const CS: Kind = Kind::Cs {
        event_mode_used: false,
        early_return_allowed: false,
    };
    pub const CS_EVENT: Kind = Kind::Cs {
        event_mode_used: true,
        early_return_allowed: false,
    };
    pub const CS_EARLY: Kind = Kind::Cs {
        event_mode_used: false,
        early_return_allowed: true,
    };
    pub const CS_EVENT_EARLY: Kind = Kind::Cs {
        event_mode_used: true,
        early_return_allowed: true,
    };

    pub fn is_me(self) -> bool {
        self == Kind::Me
    }

    pub fn event_mode_used(self) -> bool {
        matches!(
            self,
            Kind::Cs {
                event_mode_used: true,
                ..
            }
        )
    }

    pub fn early_return_allowed(self) -> bool {
        matches!(
            self,
            Kind::Cs {
                early_return_allowed: true,
                ..
            }
        )
    }
}

/// One FMI 3.0 instance, freed on drop.
pub struct Fmu3 {
    pub c: fmi3Instance,
    pub kind: Kind,
    pub id: usize,
    seen: usize,
}

// SAFETY: an instance is used by one thread at a time (`Fmu3` is not `Sync`).
unsafe impl Send for Fmu3 {}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        // SAFETY: a live instance, not used afterwards.
        unsafe { lib3().fmi3FreeInstance(self.c) }
    }
}

/// What `fmi3DoStep` reported (the outputs hold 7 / NaN where nothing was written).
#[derive(Clone, Copy, Debug)]
pub struct StepOut {
    pub status: u32,
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// What `fmi3UpdateDiscreteStates` reported.
#[derive(Clone, Copy, Debug)]
pub struct UpdateOut {
    pub status: u32,
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// The number of continuous states (Model Exchange).
pub fn nx() -> usize {
    VARIABLES
        .iter()
        .filter(|v| v.derivative_of.is_some())
        .count()
}

/// The number of event indicators (Model Exchange).
pub fn nz() -> usize {
    MODEL_INFO
        .model_exchange
        .expect("the FMU has Model Exchange")
        .number_of_event_indicators as usize
}

/// The value reference of the FMI 3.0 independent variable `time` (after the table).
pub fn time_vr() -> u32 {
    VARIABLES.len() as u32
}

/// The offset of the state-machine byte in a serialized FMU state (see
/// fmi-layer/src/serialize.rs: magic, version, length, checksum, then the GUID).
pub fn state_byte_offset() -> usize {
    super::state_byte_offset()
}

/// The FMI 3.0 state codes of the serialized format (the discriminants of
/// fmi-layer/src/fmi3/state.rs `State`, which that file says are the serialized codes).
pub mod code {
    pub const INSTANTIATED: u8 = 0;
    pub const INITIALIZATION_MODE: u8 = 2;
    pub const EVENT_MODE: u8 = 3;
    pub const CONTINUOUS_TIME_MODE: u8 = 4;
    pub const STEP_MODE: u8 = 5;
    pub const TERMINATED: u8 = 10;
    pub const ERROR: u8 = 11;
}

impl Fmu3 {
    /// A new instance of `kind` with the right instantiation token and logging on.
    pub fn new(kind: Kind) -> Fmu3 {
        Fmu3::try_new(kind, "fmi3-test", INSTANTIATION_TOKEN, true).expect("fmi3Instantiate*")
    }

    /// The instantiate function of `kind`; NULL -> None.
    pub fn try_new(kind: Kind, name: &str, token: &str, logging_on: bool) -> Option<Fmu3> {
        static N: AtomicUsize = AtomicUsize::new(1);
        let id = N.fetch_add(1, Ordering::Relaxed);
        let cname = CString::new(format!("{name}-{id}")).unwrap();
        let ctoken = CString::new(token).unwrap();
        let env = id as *mut c_void;
        // SAFETY: valid C strings and a callback that outlives the instance.
        let c = unsafe {
            match kind {
                Kind::Me => lib3().fmi3InstantiateModelExchange(
                    cname.as_ptr(),
                    ctoken.as_ptr(),
                    null(),
                    false,
                    logging_on,
                    env,
                    Some(log_message),
                ),
                Kind::Cs {
                    event_mode_used,
                    early_return_allowed,
                } => lib3().fmi3InstantiateCoSimulation(
                    cname.as_ptr(),
                    ctoken.as_ptr(),
                    null(),
                    false,
                    logging_on,
                    event_mode_used,
                    early_return_allowed,
                    null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                ),
            }
        };
        (!c.is_null()).then_some(Fmu3 {
            c,
            kind,
            id,
            seen: 0,
        })
    }

    /// Every message logged for this instance: (status, category, text).
    pub fn messages(&self) -> Vec<(u32, String, String)> {
        log_store()
            .lock()
            .unwrap()
            .iter()
            .filter(|(i, ..)| *i == self.id)
            .map(|(_, s, c, m)| (*s, c.clone(), m.clone()))
            .collect()
    }

    /// Messages logged since the last call of `new_messages`.
    pub fn new_messages(&mut self) -> Vec<(u32, String, String)> {
        let all = self.messages();
        let new = all[self.seen.min(all.len())..].to_vec();
        self.seen = all.len();
        new
    }

    /// The error messages (status fmi3Error) among `new_messages`.
    pub fn new_errors(&mut self) -> Vec<String> {
        self.new_messages()
            .into_iter()
            .filter(|(s, ..)| *s == ERROR)
            .map(|(_, _, m)| m)
            .collect()
    }

    // ------------------------------------------------------------ life cycle
    pub fn enter_init(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: a live instance (all methods below alike); every array has the length
        // given with it.
        unsafe {
            lib3().fmi3EnterInitializationMode(
                self.c,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }
    /// `fmi3EnterInitializationMode` for the default experiment (0 to 10 s).
    pub fn enter_default(&self) -> u32 {
        self.enter_init(
            Some(MODEL_INFO.default_tolerance),
            0.0,
            Some(MODEL_INFO.default_stop_time),
        )
    }
    pub fn exit_init(&self) -> u32 {
        unsafe { lib3().fmi3ExitInitializationMode(self.c) }
    }
    pub fn enter_event_mode(&self) -> u32 {
        unsafe { lib3().fmi3EnterEventMode(self.c) }
    }
    pub fn enter_step_mode(&self) -> u32 {
        unsafe { lib3().fmi3EnterStepMode(self.c) }
    }
    pub fn enter_continuous_time_mode(&self) -> u32 {
        unsafe { lib3().fmi3EnterContinuousTimeMode(self.c) }
    }
    pub fn terminate(&self) -> u32 {
        unsafe { lib3().fmi3Terminate(self.c) }
    }
    pub fn reset(&self) -> u32 {
        unsafe { lib3().fmi3Reset(self.c) }
    }
    pub fn debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let p = if ptrs.is_empty() {
            null()
        } else {
            ptrs.as_ptr()
        };
        unsafe { lib3().fmi3SetDebugLogging(self.c, on, ptrs.len(), p) }
    }

    // ------------------------------------------------------------ values
    pub fn get_f64(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            lib3().fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        (s, out)
    }
    pub fn f64_of(&self, vr: u32) -> f64 {
        let (s, v) = self.get_f64(&[vr]);
        assert_eq!(s, OK, "fmi3GetFloat64({vr})");
        v[0]
    }
    pub fn set_f64(&self, vrs: &[u32], values: &[f64]) -> u32 {
        unsafe {
            lib3().fmi3SetFloat64(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn get_i32(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        let s = unsafe {
            lib3().fmi3GetInt32(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        (s, out)
    }
    pub fn set_i32(&self, vrs: &[u32], values: &[i32]) -> u32 {
        unsafe {
            lib3().fmi3SetInt32(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn get_bool(&self, vrs: &[u32]) -> (u32, Vec<bool>) {
        let mut out = vec![false; vrs.len()];
        let s = unsafe {
            lib3().fmi3GetBoolean(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        (s, out)
    }
    pub fn set_bool(&self, vrs: &[u32], values: &[bool]) -> u32 {
        unsafe {
            lib3().fmi3SetBoolean(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    // ------------------------------------------------------------ FMU states
    pub fn get_state(&self) -> (u32, fmi3FMUState) {
        let mut s: fmi3FMUState = null_mut();
        let status = unsafe { lib3().fmi3GetFMUState(self.c, &mut s) };
        (status, s)
    }
    pub fn set_state(&self, s: fmi3FMUState) -> u32 {
        unsafe { lib3().fmi3SetFMUState(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi3FMUState) -> u32 {
        unsafe { lib3().fmi3FreeFMUState(self.c, s) }
    }
    pub fn serialize(&self, s: fmi3FMUState) -> (u32, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { lib3().fmi3SerializedFMUStateSize(self.c, s, &mut n) };
        if st != OK {
            return (st, vec![]);
        }
        let mut buf = vec![0u8; n];
        let st = unsafe { lib3().fmi3SerializeFMUState(self.c, s, buf.as_mut_ptr(), n) };
        (st, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (u32, fmi3FMUState) {
        let mut s: fmi3FMUState = null_mut();
        let st =
            unsafe { lib3().fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        (st, s)
    }
    /// The instance as serialized bytes (taking an FMU state is allowed in every state the
    /// tests reach).
    pub fn snapshot(&self) -> Vec<u8> {
        let (s, mut st) = self.get_state();
        assert_eq!(s, OK, "fmi3GetFMUState");
        let (s, bytes) = self.serialize(st);
        assert_eq!(s, OK, "fmi3SerializeFMUState");
        assert_eq!(self.free_state(&mut st), OK, "fmi3FreeFMUState");
        bytes
    }
    /// The state-machine code of the instance, read from its serialized FMU state.
    pub fn state_code(&self) -> u8 {
        self.snapshot()[state_byte_offset()]
    }
    /// Put the instance into the state `code` by restoring a copy of its own serialized
    /// state with the state byte replaced (and the buffer re-sealed).
    pub fn force_state(&self, code: u8) {
        let mut b = self.snapshot();
        b[state_byte_offset()] = code;
        super::reseal(&mut b);
        let (s, mut st) = self.deserialize(&b);
        assert_eq!(s, OK, "crafted state {code}");
        assert_eq!(self.set_state(st), OK);
        assert_eq!(self.free_state(&mut st), OK);
    }

    // ------------------------------------------------------------ Co-Simulation
    pub fn do_step(&self, t: f64, h: f64) -> StepOut {
        let (mut e, mut term, mut early, mut last) = (false, false, false, f64::NAN);
        let status = unsafe {
            lib3().fmi3DoStep(
                self.c, t, h, false, &mut e, &mut term, &mut early, &mut last,
            )
        };
        StepOut {
            status,
            event_handling_needed: e,
            terminate_simulation: term,
            early_return: early,
            last_successful_time: last,
        }
    }
    pub fn update_discrete_states(&self) -> UpdateOut {
        let (mut a, mut b, mut c, mut d, mut e, mut t) = (false, false, false, false, false, 0.0);
        let status = unsafe {
            lib3().fmi3UpdateDiscreteStates(self.c, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t)
        };
        UpdateOut {
            status,
            discrete_states_need_update: a,
            terminate_simulation: b,
            nominals_changed: c,
            values_changed: d,
            next_event_time_defined: e,
            next_event_time: t,
        }
    }
    /// Event iteration until no further update is needed (at most 100 rounds).
    pub fn event_iteration(&self) -> u32 {
        for _ in 0..100 {
            let u = self.update_discrete_states();
            if u.status != OK || !u.discrete_states_need_update {
                return u.status;
            }
        }
        panic!("the event iteration did not converge");
    }

    // ------------------------------------------------------------ Model Exchange
    pub fn set_time(&self, t: f64) -> u32 {
        unsafe { lib3().fmi3SetTime(self.c, t) }
    }
    pub fn set_states(&self, x: &[f64]) -> u32 {
        unsafe { lib3().fmi3SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }
    pub fn get_states_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib3().fmi3GetContinuousStates(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }
    pub fn get_derivatives_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib3().fmi3GetContinuousStateDerivatives(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }
    pub fn get_indicators_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib3().fmi3GetEventIndicators(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }
    pub fn get_nominals_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib3().fmi3GetNominalsOfContinuousStates(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }
    pub fn completed_integrator_step(&self) -> (u32, bool, bool) {
        let (mut e, mut t) = (false, false);
        let s = unsafe { lib3().fmi3CompletedIntegratorStep(self.c, true, &mut e, &mut t) };
        (s, e, t)
    }
}
