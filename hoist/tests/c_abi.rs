//! HoistWinch through its C ABI: the cdylib cargo built for this test run, loaded with fmi-sys's
//! libloading bindings and driven like a master drives it.

use std::ffi::CString;
use std::path::PathBuf;
use std::process::Command;
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

use fmi_sys::fmi2 as sys;
use hoist_winch::generated::{vr, GUID};
use sys::{fmi2Component, fmi2FMUstate, Fmi2Binding};

const OK: u32 = sys::fmi2Status_fmi2OK;
const ERROR: u32 = sys::fmi2Status_fmi2Error;

/// The cdylib of this test run (cargo writes it next to the test executable's deps), named as
/// on the platform the test runs on (`libhoist_winch.so` on Linux, also under qemu).
fn library_path() -> PathBuf {
    use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
    let file = format!("{DLL_PREFIX}hoist_winch{DLL_SUFFIX}");
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("target/<profile>/deps").to_path_buf();
    let candidates = [
        deps.join(&file),
        deps.parent().map(|p| p.join(&file)).unwrap_or_default(),
    ];
    candidates
        .iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{file} not found in {candidates:?}"))
        .clone()
}

fn lib() -> &'static Fmi2Binding {
    static LIB: OnceLock<Fmi2Binding> = OnceLock::new();
    // SAFETY: loading our own cdylib runs no foreign initialisation code.
    LIB.get_or_init(|| unsafe { Fmi2Binding::new(library_path()) }.expect("load the cdylib"))
}

/// Messages of fmi-sys's C logger, by instance name.
struct Capture(Mutex<Vec<(String, String)>>);

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        self.0
            .lock()
            .unwrap()
            .push((r.target().to_string(), r.args().to_string()));
    }
    fn flush(&self) {}
}

fn capture() -> &'static Capture {
    static C: OnceLock<&'static Capture> = OnceLock::new();
    C.get_or_init(|| {
        let c: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        log::set_logger(c).expect("the test owns the logger");
        log::set_max_level(log::LevelFilter::Trace);
        c
    })
}

fn messages(name: &str) -> Vec<String> {
    capture()
        .0
        .lock()
        .unwrap()
        .iter()
        .filter(|(t, _)| t == name)
        .map(|(_, m)| m.clone())
        .collect()
}

struct Fmu {
    c: fmi2Component,
    name: String,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: a live instance, not used afterwards.
        unsafe { lib().fmi2FreeInstance(self.c) }
    }
}

fn instantiate(name: &str, guid: &str, logging_on: bool) -> Option<Fmu> {
    capture();
    let cb = sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let (cname, cguid) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
    // SAFETY: valid C strings and callbacks that outlive the call.
    let c = unsafe {
        lib().fmi2Instantiate(
            cname.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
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
    })
}

// SAFETY (all methods): `self.c` is a live instance; the pointers are to live slices of the
// stated lengths.
impl Fmu {
    fn set_reals(&self, vrs: &[u32], values: &[f64]) -> u32 {
        unsafe { lib().fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn real(&self, v: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { lib().fmi2GetReal(self.c, &v, 1, &mut x) }, OK);
        x
    }
    fn boolean(&self, v: u32) -> bool {
        let mut x = -1;
        assert_eq!(unsafe { lib().fmi2GetBoolean(self.c, &v, 1, &mut x) }, OK);
        x != 0
    }
    fn setup_and_enter(&self) {
        assert_eq!(
            unsafe { lib().fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) },
            OK
        );
        assert_eq!(unsafe { lib().fmi2EnterInitializationMode(self.c) }, OK);
    }
    fn exit(&self) -> u32 {
        unsafe { lib().fmi2ExitInitializationMode(self.c) }
    }
    fn step(&self, t: f64, h: f64) -> u32 {
        unsafe { lib().fmi2DoStep(self.c, t, h, 1) }
    }
    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(unsafe { lib().fmi2GetFMUstate(self.c, &mut s) }, OK);
        s
    }
    fn set_state(&self, s: fmi2FMUstate) {
        assert_eq!(unsafe { lib().fmi2SetFMUstate(self.c, s) }, OK);
    }
    fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { lib().fmi2FreeFMUstate(self.c, &mut s) }, OK);
    }
    fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            unsafe { lib().fmi2SerializedFMUstateSize(self.c, s, &mut n) },
            OK
        );
        let mut buf = vec![0u8; n];
        assert_eq!(
            unsafe { lib().fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr().cast(), n) },
            OK
        );
        buf
    }
    fn deserialize(&self, bytes: &[u8]) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(
            unsafe {
                lib().fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s)
            },
            OK
        );
        s
    }
}

#[test]
fn only_fmi2_functions_are_exported() {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(library_path())
        .output()
        .expect("run nm (binutils)");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let symbols: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    let foreign: Vec<&&str> = symbols
        .iter()
        .filter(|s| !(s.starts_with("fmi2") || s.starts_with("fmi3")))
        .collect();
    assert!(
        foreign.is_empty(),
        "exported besides fmi2* and fmi3*: {foreign:?}"
    );
    for f in [
        "fmi2Instantiate",
        "fmi2DoStep",
        "fmi2GetReal",
        "fmi2SerializeFMUstate",
    ] {
        assert!(symbols.contains(&f), "{f} missing from {symbols:?}");
    }
    // the 34 functions of FMI 2.0 common + Co-Simulation, and the 10 of Model Exchange that
    // every FMU of the layer exports (HoistWinch refuses them: it declares no ModelExchange)
    assert!(symbols.contains(&"fmi2GetDerivatives"), "{symbols:?}");
    let fmi2 = symbols.iter().filter(|s| s.starts_with("fmi2")).count();
    assert_eq!(fmi2, 44, "{symbols:?}");
    // and the 75 of FMI 3.0 (the same binary is in the FMI 3.0 HoistWinch.fmu)
    let mut fmi3: Vec<&str> = symbols
        .iter()
        .copied()
        .filter(|s| s.starts_with("fmi3"))
        .collect();
    fmi3.sort_unstable();
    let mut expected: Vec<&str> = include_str!("../../tests/fmi3_functions.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .collect();
    expected.sort_unstable();
    assert_eq!(expected.len(), 75);
    assert_eq!(fmi3, expected);
}

#[test]
fn a_foreign_guid_is_refused_with_a_message() {
    assert!(instantiate("hoist-guid", "{not-ours}", false).is_none());
    let m = messages("hoist-guid");
    assert!(m.iter().any(|m| m.contains("does not match")), "{m:?}");
}

#[test]
fn out_of_range_parameter_is_refused_naming_the_variable() {
    let f = instantiate("hoist-range", GUID, false).unwrap();
    f.setup_and_enter();
    assert_eq!(f.set_reals(&[vr::DRUM_RADIUS], &[0.0]), ERROR);
    let m = messages(&f.name);
    assert!(m.iter().any(|m| m.contains("drum.radius")), "{m:?}");
    // a refused set changes nothing
    assert_eq!(f.real(vr::DRUM_RADIUS), 1.0);
}

/// Holds a car fixed at -20 m (setpoint 0), the rope failing at 1 s.
fn holding(name: &str, logging_on: bool) -> Fmu {
    let f = instantiate(name, GUID, logging_on).unwrap();
    f.setup_and_enter();
    assert_eq!(
        f.set_reals(
            &[vr::HOIST_SPEED_SETPOINT, vr::FAILURE_TIME, vr::CAR_POSITION],
            &[0.0, 1.0, -20.0]
        ),
        OK
    );
    // initialization mode: the calculated values follow the parameters set so far
    assert_eq!(f.real(vr::ROPE_STIFFNESS), 2.0e5);
    assert_eq!(f.real(vr::HOIST_FORCE), -10000.0);
    assert_eq!(f.exit(), OK);
    f
}

#[test]
fn the_hoist_holds_the_car_until_the_rope_fails() {
    let f = holding("hoist-hold", true);
    let h = 1e-3;
    for k in 0..2000 {
        let t = k as f64 * h;
        let before_failure = t + h < 1.0 - 1e-9;
        assert_eq!(f.step(t, h), OK, "t = {t}");
        let force = f.real(vr::HOIST_FORCE);
        if before_failure {
            assert!((force + 10000.0).abs() < 1e-6, "t = {}: {force}", t + h);
            assert!(!f.boolean(vr::ROPE_FAILED));
        } else {
            assert_eq!(force, 0.0, "t = {}", t + h);
            assert!(f.boolean(vr::ROPE_FAILED) && f.boolean(vr::ROPE_SLACK));
        }
    }
    let m = messages(&f.name);
    assert!(
        m.iter()
            .any(|m| m.contains("t = 1 s: the hoist rope (coupling pin) failed")),
        "{m:?}"
    );
}

#[test]
fn do_step_refuses_a_wrong_communication_point() {
    let f = holding("hoist-time", false);
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!(f.step(0.5, 0.01), ERROR);
    assert_eq!(f.step(0.01, 0.01), OK);
}

#[test]
fn state_save_restore_and_serialization_continue_identically() {
    let f = holding("hoist-state", false);
    // haul for a while with the car creeping up, so the state is not trivial
    assert_eq!(f.set_reals(&[vr::CAR_VELOCITY], &[-0.1]), OK);
    assert_eq!(f.step(0.0, 0.3), OK);
    let saved = f.get_state();
    let bytes = f.serialize(saved);
    assert_eq!(f.step(0.3, 0.5), OK);
    let (force, payout) = (f.real(vr::HOIST_FORCE), f.real(vr::ROPE_PAYOUT));
    // the car creeps up faster than the holding drum follows: the tension has dropped
    assert!(
        force > -10000.0 && force < 0.0 && payout < 0.0,
        "{force} {payout}"
    );

    f.set_state(saved);
    assert_eq!(f.step(0.3, 0.5), OK);
    assert_eq!(f.real(vr::HOIST_FORCE).to_bits(), force.to_bits());
    assert_eq!(f.real(vr::ROPE_PAYOUT).to_bits(), payout.to_bits());

    let restored = f.deserialize(&bytes);
    f.set_state(restored);
    assert_eq!(f.step(0.3, 0.5), OK);
    assert_eq!(f.real(vr::HOIST_FORCE).to_bits(), force.to_bits());
    f.free_state(saved);
    f.free_state(restored);
}
