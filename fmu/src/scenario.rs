//! The default scenario through the packed binary, as a master would run it: load the shared
//! library, `fmi2Instantiate` with the GUID, `fmi2SetupExperiment`, initialization, then
//! `fmi2DoStep` over the default experiment, and read the results.
//!
//! This is an importer: calling C functions through pointers from a loaded library is
//! `unsafe`, and all of it is in this file, each block with its SAFETY argument. The function
//! pointer types are fmi-sys's FMI 2.0 bindings (`fmi_sys::fmi2`), checked against the
//! standard's headers.

use std::ffi::{c_char, c_void, CStr, CString};
use std::fmt::Write as _;
use std::path::Path;

use fmi_sys::fmi2 as fmi;
use model_description::{Causality, VarDef, VarType};
use tramcar_brake::generated::{self, vr};
use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

extern "C" {
    // The C library's allocator, handed to the FMU as fmi2CallbackAllocateMemory/FreeMemory
    // (the FMU declares canNotUseMemoryManagementFunctions, but FMI 2.0 requires them anyway).
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(obj: *mut c_void);
}

/// Prints the FMU's log messages (forwarded by fmi-sys's C logger shim to the `log` crate).
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        eprintln!(
            "  [{}] {}: {}",
            record.target(),
            record.level(),
            record.args()
        );
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

/// Every output at every communication point of a run (Booleans as 0 and 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// The outputs in value-reference order.
    pub names: Vec<&'static str>,
    /// One row per communication point: the time, then the outputs in the order of `names`.
    pub rows: Vec<Vec<f64>>,
}

/// The outputs of the table, Reals first, then Booleans, each in value-reference order
/// (the order the run reads them in).
fn outputs() -> (Vec<&'static VarDef>, Vec<&'static VarDef>) {
    let is = |ty: VarType| {
        VARIABLES
            .iter()
            .filter(move |v| v.causality == Causality::Output && v.ty == ty)
            .collect::<Vec<_>>()
    };
    (is(VarType::Real), is(VarType::Boolean))
}

/// What the default scenario gives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScenarioResult {
    pub fmi_version: String,
    pub start_time: f64,
    pub stop_time: f64,
    pub end_time: f64,
    pub step_size: f64,
    pub steps: usize,
    pub mass: f64,
    pub initial_velocity: f64,
    pub absorbers: i32,
    pub braking_force: f64,
    pub gravity: f64,
    pub rope_reserve: f64,
    pub estimated_braking_distance: f64,
    pub braking_distance: f64,
    pub peak_rope_force: f64,
    pub arrest_time: f64,
    pub absorbed_energy: f64,
    pub peak_deceleration: f64,
    pub rope_payout: f64,
    pub plate_temperature: f64,
    pub ambient_temperature: f64,
    pub final_velocity: f64,
    pub arrested: bool,
    pub rope_broken: bool,
    pub rope_exhausted: bool,
    /// Every output at every communication point, from the start time on.
    pub trajectory: Trajectory,
}

fn status_name(s: fmi::fmi2Status) -> &'static str {
    match s {
        fmi::fmi2Status_fmi2OK => "fmi2OK",
        fmi::fmi2Status_fmi2Warning => "fmi2Warning",
        fmi::fmi2Status_fmi2Discard => "fmi2Discard",
        fmi::fmi2Status_fmi2Error => "fmi2Error",
        fmi::fmi2Status_fmi2Fatal => "fmi2Fatal",
        fmi::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "an unknown status",
    }
}

/// OK and Warning pass; anything else is an error naming the call.
fn check(call: &str, s: fmi::fmi2Status) -> Result<(), String> {
    match s {
        fmi::fmi2Status_fmi2OK | fmi::fmi2Status_fmi2Warning => Ok(()),
        other => Err(format!("{call} returned {}", status_name(other))),
    }
}

/// `file://` URI of a directory, percent-encoding everything but unreserved characters and `/`.
fn file_uri(path: &Path) -> String {
    let mut s = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            s.push(b as char);
        } else {
            write!(s, "%{b:02X}").unwrap();
        }
    }
    s
}

/// An instance of the FMU, freed when dropped.
struct Instance<'a> {
    lib: &'a fmi::Fmi2Binding,
    c: fmi::fmi2Component,
    // Handed to fmi2Instantiate: the FMU may keep the pointer for the instance's life, so it
    // lives (boxed, at a fixed address) as long as the instance.
    _callbacks: Box<fmi::fmi2CallbackFunctions>,
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from this library's fmi2Instantiate, is non-null, and is freed
        // exactly once, here.
        unsafe { self.lib.fmi2FreeInstance(self.c) }
    }
}

impl Instance<'_> {
    fn get_reals(&self, vrs: &[u32]) -> Result<Vec<f64>, String> {
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s = unsafe {
            self.lib
                .fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        check("fmi2GetReal", s)?;
        Ok(values)
    }
    fn get_integers(&self, vrs: &[u32]) -> Result<Vec<i32>, String> {
        let mut values = vec![0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s = unsafe {
            self.lib
                .fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        check("fmi2GetInteger", s)?;
        Ok(values)
    }
    fn get_booleans(&self, vrs: &[u32]) -> Result<Vec<bool>, String> {
        let mut values: Vec<fmi::fmi2Boolean> = vec![0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s = unsafe {
            self.lib
                .fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        check("fmi2GetBoolean", s)?;
        Ok(values.into_iter().map(|b| b != 0).collect())
    }
}

/// Runs the default experiment of the table through the shared library at `binary`
/// (unpacked from the FMU into `unpacked`).
pub fn run_default(
    binary: &Path,
    unpacked: &Path,
    logging: bool,
) -> Result<ScenarioResult, String> {
    let _ = log::set_logger(&LOGGER);
    log::set_max_level(if logging {
        log::LevelFilter::Trace
    } else {
        log::LevelFilter::Warn
    });

    // SAFETY: loading runs the library's initializers; it is our own cdylib, built just now,
    // whose Rust code has no load-time side effects.
    let lib = unsafe { fmi::Fmi2Binding::new(binary) }
        .map_err(|e| format!("cannot load {}: {e}", binary.display()))?;
    let needed = [
        ("fmi2GetVersion", lib.fmi2GetVersion.is_ok()),
        ("fmi2GetTypesPlatform", lib.fmi2GetTypesPlatform.is_ok()),
        ("fmi2Instantiate", lib.fmi2Instantiate.is_ok()),
        ("fmi2FreeInstance", lib.fmi2FreeInstance.is_ok()),
        ("fmi2SetupExperiment", lib.fmi2SetupExperiment.is_ok()),
        (
            "fmi2EnterInitializationMode",
            lib.fmi2EnterInitializationMode.is_ok(),
        ),
        (
            "fmi2ExitInitializationMode",
            lib.fmi2ExitInitializationMode.is_ok(),
        ),
        ("fmi2DoStep", lib.fmi2DoStep.is_ok()),
        ("fmi2GetReal", lib.fmi2GetReal.is_ok()),
        ("fmi2GetInteger", lib.fmi2GetInteger.is_ok()),
        ("fmi2GetBoolean", lib.fmi2GetBoolean.is_ok()),
        ("fmi2Terminate", lib.fmi2Terminate.is_ok()),
    ];
    let missing: Vec<&str> = needed
        .iter()
        .filter(|(_, ok)| !ok)
        .map(|(n, _)| *n)
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "{} does not export {}",
            binary.display(),
            missing.join(", ")
        ));
    }

    // SAFETY: fmi2GetVersion/fmi2GetTypesPlatform return static NUL-terminated strings.
    let (version, platform) = unsafe {
        (
            CStr::from_ptr(lib.fmi2GetVersion())
                .to_string_lossy()
                .into_owned(),
            CStr::from_ptr(lib.fmi2GetTypesPlatform())
                .to_string_lossy()
                .into_owned(),
        )
    };
    if version != "2.0" || platform != "default" {
        return Err(format!(
            "fmi2GetVersion gives `{version}`, fmi2GetTypesPlatform `{platform}`"
        ));
    }

    let callbacks = Box::new(fmi::fmi2CallbackFunctions {
        logger: Some(fmi::logger::callback_logger_handler),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    });
    let name = CString::new(format!("{}-default", MODEL_INFO.model_identifier)).unwrap();
    let guid = CString::new(generated::GUID).unwrap();
    let resources = std::fs::canonicalize(unpacked)
        .map_err(|e| format!("{}: {e}", unpacked.display()))?
        .join("resources");
    let location = CString::new(file_uri(&resources)).unwrap();
    let on = |b: bool| {
        if b {
            fmi::fmi2True as fmi::fmi2Boolean
        } else {
            fmi::fmi2False as fmi::fmi2Boolean
        }
    };
    // SAFETY: every pointer is a valid NUL-terminated string or the boxed callbacks, all of
    // which outlive the instance (the callbacks move into it below).
    let c = unsafe {
        lib.fmi2Instantiate(
            name.as_ptr(),
            fmi::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            location.as_ptr(),
            &*callbacks,
            on(false),
            on(logging),
        )
    };
    if c.is_null() {
        return Err("fmi2Instantiate returned NULL (see the log above)".to_string());
    }
    let inst = Instance {
        lib: &lib,
        c,
        _callbacks: callbacks,
    };

    if logging {
        let categories: Vec<CString> = MODEL_INFO
            .log_categories
            .iter()
            .map(|(n, _)| CString::new(n.name()).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = categories.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds `ptrs.len()` valid strings that outlive the call.
        let s = unsafe { lib.fmi2SetDebugLogging(c, on(true), ptrs.len(), ptrs.as_ptr()) };
        check("fmi2SetDebugLogging", s)?;
    }

    let (t0, t1, h) = (
        MODEL_INFO.default_start_time,
        MODEL_INFO.default_stop_time,
        MODEL_INFO.default_step_size,
    );
    // SAFETY: `c` is a live instance of this library (here and in every call below).
    unsafe {
        check(
            "fmi2SetupExperiment",
            lib.fmi2SetupExperiment(c, on(true), MODEL_INFO.default_tolerance, t0, on(true), t1),
        )?;
        check(
            "fmi2EnterInitializationMode",
            lib.fmi2EnterInitializationMode(c),
        )?;
        check(
            "fmi2ExitInitializationMode",
            lib.fmi2ExitInitializationMode(c),
        )?;
    }

    let p = inst.get_reals(&[
        vr::TRAMCAR_MASS,
        vr::TRAMCAR_INITIAL_VELOCITY,
        vr::ABSORBER_BRAKING_FORCE,
        vr::SHAFT_GRAVITY,
        vr::ROPE_RESERVE,
        vr::ESTIMATED_BRAKING_DISTANCE,
        vr::ABSORBER_AMBIENT_TEMPERATURE,
    ])?;
    let absorbers = inst.get_integers(&[vr::ABSORBER_COUNT])?[0];

    // Every output at every communication point.
    let (reals, booleans) = outputs();
    let real_vrs: Vec<u32> = reals.iter().map(|v| v.vr).collect();
    let boolean_vrs: Vec<u32> = booleans.iter().map(|v| v.vr).collect();
    let mut trajectory = Trajectory {
        names: reals.iter().chain(&booleans).map(|v| v.name).collect(),
        rows: Vec::new(),
    };
    let mut record = |t: f64| -> Result<(), String> {
        let mut row = vec![t];
        row.extend(inst.get_reals(&real_vrs)?);
        row.extend(
            inst.get_booleans(&boolean_vrs)?
                .into_iter()
                .map(|b| if b { 1.0 } else { 0.0 }),
        );
        trajectory.rows.push(row);
        Ok(())
    };
    record(t0)?;

    // Communication points t0 + i h, computed from i (no accumulated round-off).
    let n = ((t1 - t0) / h).round() as usize;
    let mut end_time = t0;
    let mut steps = 0;
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let next = t0 + (i + 1) as f64 * h;
        // SAFETY: as above.
        let s = unsafe { lib.fmi2DoStep(c, t, next - t, on(true)) };
        if s == fmi::fmi2Status_fmi2Discard {
            eprintln!("fmu: fmi2DoStep at t = {t} s returned fmi2Discard; the run ends there");
            break;
        }
        check(&format!("fmi2DoStep at t = {t} s"), s)?;
        end_time = next;
        steps += 1;
        record(next)?;
    }

    let r = inst.get_reals(&[
        vr::BRAKING_DISTANCE,
        vr::PEAK_ROPE_FORCE,
        vr::ARREST_TIME,
        vr::ABSORBER_ABSORBED_ENERGY,
        vr::PEAK_DECELERATION,
        vr::ROPE_PAYOUT,
        vr::ABSORBER_PLATE_TEMPERATURE,
        vr::TRAMCAR_VELOCITY,
    ])?;
    let b = inst.get_booleans(&[vr::ARRESTED, vr::ROPE_BROKEN, vr::ROPE_EXHAUSTED])?;
    // SAFETY: as above.
    check("fmi2Terminate", unsafe { lib.fmi2Terminate(c) })?;
    drop(inst);

    Ok(ScenarioResult {
        fmi_version: version,
        start_time: t0,
        stop_time: t1,
        end_time,
        step_size: h,
        steps,
        mass: p[0],
        initial_velocity: p[1],
        absorbers,
        braking_force: p[2],
        gravity: p[3],
        rope_reserve: p[4],
        estimated_braking_distance: p[5],
        ambient_temperature: p[6],
        braking_distance: r[0],
        peak_rope_force: r[1],
        arrest_time: r[2],
        absorbed_energy: r[3],
        peak_deceleration: r[4],
        rope_payout: r[5],
        plate_temperature: r[6],
        final_velocity: r[7],
        arrested: b[0],
        rope_broken: b[1],
        rope_exhausted: b[2],
        trajectory,
    })
}

/// The unit of a variable in the table (for the summary's labels).
fn unit_of(name: &str) -> &'static str {
    VARIABLES
        .iter()
        .find(|v| v.name == name)
        .and_then(|v| v.unit)
        .unwrap_or("")
}

/// The engineer's summary of a run.
pub fn summary(fmu: &Path, r: &ScenarioResult) -> String {
    let mut s = String::new();
    let w = &mut s;
    writeln!(
        w,
        "Default scenario through {} (FMI {}), {} s to {} s in {} steps of {} s:",
        fmu.display(),
        r.fmi_version,
        r.start_time,
        r.end_time,
        r.steps,
        r.step_size
    )
    .unwrap();
    writeln!(
        w,
        "  tramcar {:.0} {} at {:.2} {}, {} absorbers of {:.2} kN braking force each",
        r.mass,
        unit_of("tramcar.mass"),
        r.initial_velocity,
        unit_of("tramcar.initialVelocity"),
        r.absorbers,
        r.braking_force / 1000.0
    )
    .unwrap();
    let estimate = if r.estimated_braking_distance.is_finite() {
        format!("{:.2} m", r.estimated_braking_distance)
    } else {
        "none: the absorbers cannot stop the car".to_string()
    };
    writeln!(
        w,
        "  braking distance        {:8.2} m   (closed-form estimate {estimate})",
        r.braking_distance
    )
    .unwrap();
    writeln!(
        w,
        "  peak rope force         {:8.1} kN per rope",
        r.peak_rope_force / 1000.0
    )
    .unwrap();
    if r.arrest_time > 0.0 {
        writeln!(
            w,
            "  arrested after          {:8.2} s   (impact to first stop)",
            r.arrest_time
        )
        .unwrap();
    } else {
        writeln!(
            w,
            "  arrested after              --     (the car did not stop within the run)"
        )
        .unwrap();
    }
    writeln!(
        w,
        "  peak deceleration       {:8.2} m/s2 ({:.2} g)",
        r.peak_deceleration,
        r.peak_deceleration / r.gravity
    )
    .unwrap();
    writeln!(
        w,
        "  energy absorbed         {:8.1} kJ  (all {} absorbers)",
        r.absorbed_energy / 1000.0,
        r.absorbers
    )
    .unwrap();
    writeln!(
        w,
        "  friction-plate heating  {:8.2} K   (to {:.2} K)",
        r.plate_temperature - r.ambient_temperature,
        r.plate_temperature
    )
    .unwrap();
    writeln!(
        w,
        "  rope paid out           {:8.2} m   of {:.1} m reserve",
        r.rope_payout, r.rope_reserve
    )
    .unwrap();
    let yes = |b: bool| if b { "yes" } else { "no" };
    writeln!(
        w,
        "  car arrested: {}; rope broken: {}; rope exhausted: {}; final velocity {:.3} m/s",
        yes(r.arrested),
        yes(r.rope_broken),
        yes(r.rope_exhausted),
        r.final_velocity
    )
    .unwrap();
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_percent_encoded() {
        assert_eq!(file_uri(Path::new("/a/b c/ä")), "file:///a/b%20c/%C3%A4");
    }

    #[test]
    fn statuses_other_than_ok_and_warning_fail() {
        assert!(check("f", fmi::fmi2Status_fmi2OK).is_ok());
        assert!(check("f", fmi::fmi2Status_fmi2Warning).is_ok());
        assert_eq!(
            check("f", fmi::fmi2Status_fmi2Error).unwrap_err(),
            "f returned fmi2Error"
        );
        assert!(check("f", fmi::fmi2Status_fmi2Discard).is_err());
    }

    #[test]
    fn summary_reports_the_figures_with_units() {
        let r = ScenarioResult {
            fmi_version: "2.0".into(),
            stop_time: 10.0,
            end_time: 10.0,
            step_size: 0.01,
            steps: 1000,
            mass: 3000.0,
            initial_velocity: 5.0,
            absorbers: 2,
            braking_force: 14220.0,
            gravity: 9.81,
            rope_reserve: 20.0,
            estimated_braking_distance: 4.08,
            braking_distance: 4.1,
            peak_rope_force: 43210.0,
            arrest_time: 2.31,
            absorbed_energy: 52300.0,
            peak_deceleration: 9.81,
            rope_payout: 4.05,
            plate_temperature: 296.0,
            ambient_temperature: 293.15,
            arrested: true,
            ..ScenarioResult::default()
        };
        let s = summary(Path::new("T.fmu"), &r);
        assert!(
            s.contains("braking distance            4.10 m   (closed-form estimate 4.08 m)"),
            "{s}"
        );
        assert!(
            s.contains("peak rope force             43.2 kN per rope"),
            "{s}"
        );
        assert!(s.contains("arrested after              2.31 s"), "{s}");
        assert!(s.contains("(1.00 g)"), "{s}");
        assert!(s.contains("car arrested: yes; rope broken: no"), "{s}");
        let never = ScenarioResult {
            arrest_time: 0.0,
            estimated_braking_distance: f64::INFINITY,
            ..r
        };
        let s = summary(Path::new("T.fmu"), &never);
        assert!(s.contains("did not stop"), "{s}");
        assert!(s.contains("cannot stop the car"), "{s}");
    }
}
