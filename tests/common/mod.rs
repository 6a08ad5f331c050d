//! A small FMI 2.0 master for the tests: loads the built cdylib through the C ABI (fmi-sys's
//! libloading bindings), with fmi-sys's printf-style C logger whose messages are captured
//! per instance name through the `log` crate.

#![allow(dead_code, unused_imports)]

use std::ffi::{c_void, CString};
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

pub mod fmi3;
pub mod standard;
pub mod standard3;

pub use fmi_sys::fmi2 as sys;
use sys::{fmi2Component, fmi2FMUstate, Fmi2Binding};
pub use tramcar_brake::generated::{vr, GUID};
pub use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

pub const OK: u32 = sys::fmi2Status_fmi2OK;
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;

/// The file name of the cdylib on the platform the tests run on (`libtramcar_brake.so` on Linux,
/// also under qemu for aarch64; `tramcar_brake.dll`, `libtramcar_brake.dylib` elsewhere).
pub fn library_file() -> String {
    use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
    format!("{DLL_PREFIX}tramcar_brake{DLL_SUFFIX}")
}

/// The FMI 2.0 platform folder of the platform the tests run on (`binaries/<folder>/`); FMI
/// 2.0 names none for other platforms (Linux aarch64 among them).
pub fn fmi2_platform() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Some("linux64"),
        ("windows", "x86_64") => Some("win64"),
        ("macos", _) => Some("darwin64"),
        _ => None,
    }
}

/// A zip archive (stored, no compression) of `files` (path inside, contents).
pub fn zip_of(files: Vec<(String, Vec<u8>)>) -> Vec<u8> {
    use std::io::Write;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in files {
        zip.start_file(name, options).unwrap();
        zip.write_all(&data).unwrap();
    }
    zip.finish().unwrap().into_inner()
}

/// The FMI 2.0 FMU assembled from the cdylib of this test run and the generated
/// modelDescription.xml and documentation page (for the importer tests, when the packager has
/// not built one for this build).
pub fn assembled_fmu2() -> Vec<u8> {
    let id = MODEL_INFO.model_identifier;
    zip_of(vec![
        (
            "modelDescription.xml".to_string(),
            tramcar_brake::generated::MODEL_DESCRIPTION
                .as_bytes()
                .to_vec(),
        ),
        (
            format!(
                "binaries/{}/{id}.{}",
                fmi2_platform().expect("an FMI 2.0 platform"),
                std::env::consts::DLL_EXTENSION
            ),
            std::fs::read(library_path()).expect("read the cdylib"),
        ),
        (
            "documentation/index.html".to_string(),
            tramcar_brake::generated::DOCUMENTATION_HTML
                .as_bytes()
                .to_vec(),
        ),
    ])
}

/// The cdylib that cargo built for this test run: cargo writes it next to the test executable
/// (`target/<profile>/deps/`; `cargo test` does not copy it up to `target/<profile>/`).
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("target/<profile>/deps").to_path_buf();
    let file = library_file();
    let candidates = [
        deps.join(&file),
        deps.parent().map(|p| p.join(&file)).unwrap_or_default(),
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("target/debug")
            .join(&file),
    ];
    candidates
        .iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{file} not found in {candidates:?}"))
        .clone()
}

/// The library, loaded once per test process.
pub fn lib() -> &'static Fmi2Binding {
    static LIB: OnceLock<Fmi2Binding> = OnceLock::new();
    LIB.get_or_init(|| {
        // SAFETY: loading our own cdylib runs no foreign initialisation code.
        unsafe { Fmi2Binding::new(library_path()) }.expect("load the cdylib")
    })
}

/// Messages of the C logger: (instance name, level, text).
struct Capture(Mutex<Vec<(String, log::Level, String)>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        self.0
            .lock()
            .unwrap()
            .push((r.target().to_string(), r.level(), r.args().to_string()));
    }
    fn flush(&self) {}
}

fn capture() -> &'static Capture {
    static CAPTURE: OnceLock<&'static Capture> = OnceLock::new();
    CAPTURE.get_or_init(|| {
        let c: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        log::set_logger(c).expect("the tests own the logger");
        log::set_max_level(log::LevelFilter::Trace);
        c
    })
}

/// Route the `log` crate into the capture (the `fmi` importer logs through it).
pub fn capture_logs() {
    capture();
}

/// The callbacks every test instance gets: fmi-sys's variadic C logger (it formats the
/// message with vsnprintf and hands it to `log`).
pub fn callbacks() -> sys::fmi2CallbackFunctions {
    capture();
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

/// A name no other instance of this process has.
pub fn unique_name(prefix: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!("{prefix}-{}", N.fetch_add(1, Ordering::Relaxed))
}

/// Every message logged for instance `name`.
pub fn messages(name: &str) -> Vec<(log::Level, String)> {
    capture()
        .0
        .lock()
        .unwrap()
        .iter()
        .filter(|(t, _, _)| t == name)
        .map(|(_, l, m)| (*l, m.clone()))
        .collect()
}

/// One instance of the FMU, freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub name: String,
    seen: usize,
}

// SAFETY: an FMI 2.0 instance may be used from any thread, one call at a time; `Fmu` is not
// `Sync`, so it is used by one thread at a time.
unsafe impl Send for Fmu {}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: a live instance, not used afterwards.
        unsafe { lib().fmi2FreeInstance(self.c) }
    }
}

/// `fmi2Instantiate` with any GUID and type; NULL -> None.
pub fn instantiate_raw(name: &str, fmu_type: u32, guid: &str, logging_on: bool) -> Option<Fmu> {
    let cb = callbacks();
    let cname = CString::new(name).unwrap();
    let cguid = CString::new(guid).unwrap();
    // SAFETY: valid C strings and callbacks that outlive the call.
    let c = unsafe {
        lib().fmi2Instantiate(
            cname.as_ptr(),
            fmu_type,
            cguid.as_ptr(),
            null(),
            &cb,
            0,
            i32::from(logging_on),
        )
    };
    (!c.is_null()).then(|| Fmu {
        c,
        name: name.to_string(),
        seen: 0,
    })
}

/// The number of continuous states (Model Exchange): the table's variables named by a
/// `derivative_of`.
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

/// The value references of the continuous states, in the order of the state vector.
pub fn state_vrs() -> Vec<u32> {
    VARIABLES
        .iter()
        .filter_map(|v| v.derivative_of)
        .map(|name| VARIABLES.iter().find(|v| v.name == name).unwrap().vr)
        .collect()
}

/// An `fmi2EventInfo` whose fields no call writes (to see what a call wrote).
pub fn junk_event_info() -> sys::fmi2EventInfo {
    sys::fmi2EventInfo {
        newDiscreteStatesNeeded: 7,
        terminateSimulation: 7,
        nominalsOfContinuousStatesChanged: 7,
        valuesOfContinuousStatesChanged: 7,
        nextEventTimeDefined: 7,
        nextEventTime: 7.0,
    }
}

impl Fmu {
    /// A Co-Simulation instance with the right GUID.
    pub fn new(prefix: &str, logging_on: bool) -> Fmu {
        let name = unique_name(prefix);
        instantiate_raw(&name, sys::fmi2Type_fmi2CoSimulation, GUID, logging_on)
            .expect("fmi2Instantiate")
    }

    /// A Model Exchange instance with the right GUID.
    pub fn new_me(prefix: &str, logging_on: bool) -> Fmu {
        let name = unique_name(prefix);
        instantiate_raw(&name, sys::fmi2Type_fmi2ModelExchange, GUID, logging_on)
            .expect("fmi2Instantiate (Model Exchange)")
    }

    /// A Model Exchange instance set up like `initialized`, after the initial event
    /// iteration: in continuousTimeMode at t = 0.
    pub fn continuous(prefix: &str) -> Fmu {
        let f = Fmu::new_me(prefix, false);
        assert_eq!(
            f.setup(
                Some(MODEL_INFO.default_tolerance),
                0.0,
                Some(MODEL_INFO.default_stop_time)
            ),
            OK
        );
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        let (s, _) = f.new_discrete_states();
        assert_eq!(s, OK);
        assert_eq!(f.enter_continuous_time_mode(), OK);
        f
    }

    /// Instantiated, set up for the default experiment, initialized.
    pub fn initialized(prefix: &str) -> Fmu {
        let f = Fmu::new(prefix, false);
        assert_eq!(
            f.setup(
                Some(MODEL_INFO.default_tolerance),
                0.0,
                Some(MODEL_INFO.default_stop_time)
            ),
            OK
        );
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        f
    }

    /// Messages logged since the last call of `new_messages`.
    pub fn new_messages(&mut self) -> Vec<(log::Level, String)> {
        let all = messages(&self.name);
        let new = all[self.seen.min(all.len())..].to_vec();
        self.seen = all.len();
        new
    }

    /// The last message, asserting there is one since the last look.
    pub fn last_message(&mut self) -> (log::Level, String) {
        self.new_messages()
            .pop()
            .unwrap_or_else(|| panic!("{}: no message was logged", self.name))
    }

    /// Assert that `status` is fmi2Error and an error message containing every needle was
    /// logged since the last look.
    pub fn assert_refused(&mut self, status: u32, needles: &[&str]) {
        assert_eq!(status, ERROR, "{}: expected fmi2Error", self.name);
        let (level, msg) = self.last_message();
        assert_eq!(level, log::Level::Error, "{msg}");
        for n in needles {
            assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
        }
    }

    pub fn setup(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: a live instance (all methods below alike).
        unsafe {
            lib().fmi2SetupExperiment(
                self.c,
                i32::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> u32 {
        unsafe { lib().fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> u32 {
        unsafe { lib().fmi2ExitInitializationMode(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { lib().fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn terminate(&self) -> u32 {
        unsafe { lib().fmi2Terminate(self.c) }
    }
    pub fn reset(&self) -> u32 {
        unsafe { lib().fmi2Reset(self.c) }
    }
    pub fn debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<_> = owned.iter().map(|c| c.as_ptr()).collect();
        unsafe { lib().fmi2SetDebugLogging(self.c, i32::from(on), ptrs.len(), ptrs.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { lib().fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_reals(&[vr]);
        assert_eq!(s, OK, "fmi2GetReal({vr})");
        v[0]
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        unsafe { lib().fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_integers(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        let s = unsafe { lib().fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> u32 {
        unsafe { lib().fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_booleans(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut out = vec![-1; vrs.len()];
        let s = unsafe { lib().fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn boolean(&self, vr: u32) -> bool {
        let (s, v) = self.get_booleans(&[vr]);
        assert_eq!(s, OK, "fmi2GetBoolean({vr})");
        assert!(
            v[0] == 0 || v[0] == 1,
            "an fmi2Boolean is 0 or 1, got {}",
            v[0]
        );
        v[0] == 1
    }
    pub fn set_booleans(&self, vrs: &[u32], values: &[i32]) -> u32 {
        unsafe { lib().fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2SetRealInputDerivatives`.
    pub fn set_input_derivatives(&self, vrs: &[u32], orders: &[i32], values: &[f64]) -> u32 {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        unsafe {
            lib().fmi2SetRealInputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        }
    }
    /// `fmi2GetRealOutputDerivatives` (NaN where nothing was written).
    pub fn get_output_derivatives(&self, vrs: &[u32], orders: &[i32]) -> (u32, Vec<f64>) {
        assert_eq!(vrs.len(), orders.len());
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            lib().fmi2GetRealOutputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        (s, out)
    }

    /// Every variable's value as bits (Reals, Integers, Booleans), `None` where a get fails.
    pub fn all_bits(&self) -> Vec<u64> {
        VARIABLES
            .iter()
            .map(|v| match v.ty {
                model_description::VarType::Real => self.get_reals(&[v.vr]).1[0].to_bits(),
                model_description::VarType::Integer => self.get_integers(&[v.vr]).1[0] as u64,
                model_description::VarType::Boolean => self.get_booleans(&[v.vr]).1[0] as u64,
            })
            .collect()
    }

    pub fn get_state(&self) -> (u32, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        let status = unsafe { lib().fmi2GetFMUstate(self.c, &mut s) };
        (status, s)
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> u32 {
        unsafe { lib().fmi2SetFMUstate(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> u32 {
        unsafe { lib().fmi2FreeFMUstate(self.c, s) }
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> (u32, Vec<u8>) {
        let mut n = 0usize;
        let st = unsafe { lib().fmi2SerializedFMUstateSize(self.c, s, &mut n) };
        if st != OK {
            return (st, vec![]);
        }
        let mut buf = vec![0u8; n];
        let st = unsafe { lib().fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr().cast(), n) };
        (st, buf)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (u32, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        let st = unsafe {
            lib().fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s)
        };
        (st, s)
    }

    // ---------------------------------------------------------------- Model Exchange
    pub fn enter_event_mode(&self) -> u32 {
        unsafe { lib().fmi2EnterEventMode(self.c) }
    }
    /// `fmi2NewDiscreteStates` into a junk-filled `fmi2EventInfo`.
    pub fn new_discrete_states(&self) -> (u32, sys::fmi2EventInfo) {
        let mut info = junk_event_info();
        let s = unsafe { lib().fmi2NewDiscreteStates(self.c, &mut info) };
        (s, info)
    }
    pub fn enter_continuous_time_mode(&self) -> u32 {
        unsafe { lib().fmi2EnterContinuousTimeMode(self.c) }
    }
    /// `fmi2CompletedIntegratorStep`: (status, enterEventMode, terminateSimulation), the flags
    /// 7 where nothing was written.
    pub fn completed_integrator_step(&self) -> (u32, i32, i32) {
        let (mut e, mut t) = (7, 7);
        let s = unsafe { lib().fmi2CompletedIntegratorStep(self.c, 1, &mut e, &mut t) };
        (s, e, t)
    }
    pub fn set_time(&self, t: f64) -> u32 {
        unsafe { lib().fmi2SetTime(self.c, t) }
    }
    pub fn set_states(&self, x: &[f64]) -> u32 {
        unsafe { lib().fmi2SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }
    /// `fmi2GetContinuousStates` with `n` elements (NaN where nothing was written).
    pub fn get_states_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib().fmi2GetContinuousStates(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }
    pub fn states(&self) -> Vec<f64> {
        let (s, x) = self.get_states_n(nx());
        assert_eq!(s, OK, "{}: fmi2GetContinuousStates", self.name);
        x
    }
    pub fn get_derivatives_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut dx = vec![f64::NAN; n];
        let s = unsafe { lib().fmi2GetDerivatives(self.c, dx.as_mut_ptr(), n) };
        (s, dx)
    }
    pub fn derivatives(&self) -> Vec<f64> {
        let (s, dx) = self.get_derivatives_n(nx());
        assert_eq!(s, OK, "{}: fmi2GetDerivatives", self.name);
        dx
    }
    pub fn get_indicators_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut z = vec![f64::NAN; n];
        let s = unsafe { lib().fmi2GetEventIndicators(self.c, z.as_mut_ptr(), n) };
        (s, z)
    }
    pub fn indicators(&self) -> Vec<f64> {
        let (s, z) = self.get_indicators_n(nz());
        assert_eq!(s, OK, "{}: fmi2GetEventIndicators", self.name);
        z
    }
    pub fn get_nominals_n(&self, n: usize) -> (u32, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        let s = unsafe { lib().fmi2GetNominalsOfContinuousStates(self.c, x.as_mut_ptr(), n) };
        (s, x)
    }

    /// Step from `t0` to `t_end` with `h`, returning the time reached.
    pub fn run(&self, t0: f64, t_end: f64, h: f64) -> f64 {
        let n = ((t_end - t0) / h).round() as usize;
        let mut t = t0;
        for k in 0..n {
            let s = self.step(t, h);
            assert_eq!(s, OK, "{}: fmi2DoStep at t = {t}", self.name);
            t = t0 + (k + 1) as f64 * h;
        }
        t
    }
}

/// The FNV-1a 64 checksum of the serialized-state format (written here from its definition,
/// to craft buffers; see src/fmi/serialize.rs for the layout).
pub fn fnv1a64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in *part {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Re-seal a serialized state after editing it (length and checksum fields).
pub fn reseal(buf: &mut [u8]) {
    let len = buf.len() as u64;
    buf[12..20].copy_from_slice(&len.to_le_bytes());
    let sum = fnv1a64(&[&buf[..20], &buf[28..]]);
    buf[20..28].copy_from_slice(&sum.to_le_bytes());
}

/// Offset of the state-machine byte in a serialized state.
pub fn state_byte_offset() -> usize {
    28 + 4 + GUID.len()
}

/// The state codes of the serialized format (the order of the standard's table).
pub const CODE_STEP_FAILED: u8 = 4;
pub const CODE_STEP_CANCELED: u8 = 5;
pub const CODE_ERROR: u8 = 7;
pub const CODE_EVENT_MODE: u8 = 9;
pub const CODE_CONTINUOUS_TIME_MODE: u8 = 10;

/// Any pointer, for arguments the FMU must not dereference.
pub fn dangling<T>() -> *mut T {
    std::ptr::NonNull::<T>::dangling().as_ptr()
}

pub fn void_null() -> *mut c_void {
    null_mut()
}
