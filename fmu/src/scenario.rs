//! The default scenario through the packed binary, as a master would run it: load the shared
//! library, `fmi2Instantiate` with the GUID, `fmi2SetupExperiment`, initialization, then
//! `fmi2DoStep` over the default experiment, and read the results.
//!
//! This is an importer: calling C functions through pointers from a loaded library is
//! `unsafe`, and all of it is in this file, each block with its SAFETY argument. The C types
//! and function pointer types are the layer's (`fmi_layer::fmi2::c_types`, checked against
//! the standard's headers through fmi-sys in the layer's tests); the logger is the C function
//! of `c/logger.c` (FMI 2.0's logger is variadic).

use std::ffi::{c_char, c_void, CStr, CString};
use std::fmt::Write as _;
use std::path::Path;

use fmi_layer::fmi2::c_types as fmi;
use libloading::Library;
use model_description::{Causality, VarDef, VarType};
use tramcar_brake::generated::{self, vr};
use tramcar_brake::variables::{MODEL_INFO, VARIABLES};

extern "C" {
    // The C library's allocator, handed to the FMU as fmi2CallbackAllocateMemory/FreeMemory
    // (the FMU declares canNotUseMemoryManagementFunctions, but FMI 2.0 requires them anyway).
    fn calloc(nobj: usize, size: usize) -> *mut c_void;
    fn free(obj: *mut c_void);
}

extern "C" {
    // c/logger.c: prints each message to stderr (variadic, as fmi2CallbackLogger is).
    fn fmu_packager_logger(
        environment: fmi::fmi2ComponentEnvironment,
        instance_name: fmi::fmi2String,
        status: fmi::fmi2Status,
        category: fmi::fmi2String,
        message: fmi::fmi2String,
        ...
    );
}

/// The FMI 2.0 functions the scenario calls, loaded from the binary (the library stays
/// loaded as long as the binding lives).
struct Binding {
    _library: Library,
    get_version: unsafe extern "C" fn() -> *const c_char,
    get_types_platform: unsafe extern "C" fn() -> *const c_char,
    instantiate: fmi_fn::Instantiate,
    free_instance: unsafe extern "C" fn(fmi::fmi2Component),
    set_debug_logging: fmi_fn::SetDebugLogging,
    setup_experiment: fmi_fn::SetupExperiment,
    enter_initialization_mode: fmi_fn::ModeSwitch,
    exit_initialization_mode: fmi_fn::ModeSwitch,
    terminate: fmi_fn::ModeSwitch,
    do_step: fmi_fn::DoStep,
    get_real: fmi_fn::Get<fmi::fmi2Real>,
    get_integer: fmi_fn::Get<fmi::fmi2Integer>,
    get_boolean: fmi_fn::Get<fmi::fmi2Boolean>,
}

/// The function types of `fmi::fmi2*TYPE` without their `Option` (a loaded symbol exists).
mod fmi_fn {
    use super::fmi::*;
    pub type Instantiate = unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component;
    pub type SetDebugLogging =
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    pub type SetupExperiment = unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status;
    pub type ModeSwitch = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
    pub type DoStep =
        unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    pub type Get<T> =
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;

    // Each is the matching `fmi2*TYPE` of the layer (checked at compile time).
    const _: () = {
        let _: fmi2InstantiateTYPE = None::<Instantiate>;
        let _: fmi2SetDebugLoggingTYPE = None::<SetDebugLogging>;
        let _: fmi2SetupExperimentTYPE = None::<SetupExperiment>;
        let _: fmi2EnterInitializationModeTYPE = None::<ModeSwitch>;
        let _: fmi2ExitInitializationModeTYPE = None::<ModeSwitch>;
        let _: fmi2TerminateTYPE = None::<ModeSwitch>;
        let _: fmi2DoStepTYPE = None::<DoStep>;
        let _: fmi2GetRealTYPE = None::<Get<fmi2Real>>;
        let _: fmi2GetIntegerTYPE = None::<Get<fmi2Integer>>;
        let _: fmi2GetBooleanTYPE = None::<Get<fmi2Boolean>>;
        let _: fmi2FreeInstanceTYPE = None::<unsafe extern "C" fn(fmi2Component)>;
        let _: fmi2GetVersionTYPE = None::<unsafe extern "C" fn() -> *const std::ffi::c_char>;
    };
}

impl Binding {
    /// Load `binary` and every function the scenario needs; a missing one is an error that
    /// names all that are missing.
    fn load(binary: &Path) -> Result<Binding, String> {
        // SAFETY: loading runs the library's initializers; it is our own cdylib, built just
        // now, whose Rust code has no load-time side effects.
        let library = unsafe { Library::new(binary) }
            .map_err(|e| format!("cannot load {}: {e}", binary.display()))?;
        let mut missing = Vec::new();
        macro_rules! symbol {
            ($name:literal) => {
                // SAFETY: the symbol, if present, is the FMI 2.0 function of that name, whose
                // type is the one of the field it is stored in (fmi2FunctionTypes.h).
                match unsafe { library.get(concat!($name, "\0").as_bytes()) } {
                    Ok(f) => Some(*f),
                    Err(_) => {
                        missing.push($name);
                        None
                    }
                }
            };
        }
        let get_version = symbol!("fmi2GetVersion");
        let get_types_platform = symbol!("fmi2GetTypesPlatform");
        let instantiate = symbol!("fmi2Instantiate");
        let free_instance = symbol!("fmi2FreeInstance");
        let set_debug_logging = symbol!("fmi2SetDebugLogging");
        let setup_experiment = symbol!("fmi2SetupExperiment");
        let enter_initialization_mode = symbol!("fmi2EnterInitializationMode");
        let exit_initialization_mode = symbol!("fmi2ExitInitializationMode");
        let terminate = symbol!("fmi2Terminate");
        let do_step = symbol!("fmi2DoStep");
        let get_real = symbol!("fmi2GetReal");
        let get_integer = symbol!("fmi2GetInteger");
        let get_boolean = symbol!("fmi2GetBoolean");
        if !missing.is_empty() {
            return Err(format!(
                "{} does not export {}",
                binary.display(),
                missing.join(", ")
            ));
        }
        let all = "checked above: no symbol is missing";
        Ok(Binding {
            get_version: get_version.expect(all),
            get_types_platform: get_types_platform.expect(all),
            instantiate: instantiate.expect(all),
            free_instance: free_instance.expect(all),
            set_debug_logging: set_debug_logging.expect(all),
            setup_experiment: setup_experiment.expect(all),
            enter_initialization_mode: enter_initialization_mode.expect(all),
            exit_initialization_mode: exit_initialization_mode.expect(all),
            terminate: terminate.expect(all),
            do_step: do_step.expect(all),
            get_real: get_real.expect(all),
            get_integer: get_integer.expect(all),
            get_boolean: get_boolean.expect(all),
            _library: library,
        })
    }
}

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
        fmi::fmi2OK => "fmi2OK",
        fmi::fmi2Warning => "fmi2Warning",
        fmi::fmi2Discard => "fmi2Discard",
        fmi::fmi2Error => "fmi2Error",
        fmi::fmi2Fatal => "fmi2Fatal",
        fmi::fmi2Pending => "fmi2Pending",
        _ => "an unknown status",
    }
}

/// OK and Warning pass; anything else is an error naming the call.
fn check(call: &str, s: fmi::fmi2Status) -> Result<(), String> {
    match s {
        fmi::fmi2OK | fmi::fmi2Warning => Ok(()),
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
    lib: &'a Binding,
    c: fmi::fmi2Component,
    // Handed to fmi2Instantiate: the FMU may keep the pointer for the instance's life, so it
    // lives (boxed, at a fixed address) as long as the instance.
    _callbacks: Box<fmi::fmi2CallbackFunctions>,
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from this library's fmi2Instantiate, is non-null, and is freed
        // exactly once, here.
        unsafe { (self.lib.free_instance)(self.c) }
    }
}

impl Instance<'_> {
    fn get_reals(&self, vrs: &[u32]) -> Result<Vec<f64>, String> {
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s =
            unsafe { (self.lib.get_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        check("fmi2GetReal", s)?;
        Ok(values)
    }
    fn get_integers(&self, vrs: &[u32]) -> Result<Vec<i32>, String> {
        let mut values = vec![0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s =
            unsafe { (self.lib.get_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        check("fmi2GetInteger", s)?;
        Ok(values)
    }
    fn get_booleans(&self, vrs: &[u32]) -> Result<Vec<bool>, String> {
        let mut values: Vec<fmi::fmi2Boolean> = vec![0; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements and outlive the call.
        let s =
            unsafe { (self.lib.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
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
    let lib = Binding::load(binary)?;

    // SAFETY: fmi2GetVersion/fmi2GetTypesPlatform return static NUL-terminated strings.
    let (version, platform) = unsafe {
        (
            CStr::from_ptr((lib.get_version)())
                .to_string_lossy()
                .into_owned(),
            CStr::from_ptr((lib.get_types_platform)())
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
        logger: Some(fmu_packager_logger),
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
            fmi::fmi2True
        } else {
            fmi::fmi2False
        }
    };
    // SAFETY: every pointer is a valid NUL-terminated string or the boxed callbacks, all of
    // which outlive the instance (the callbacks move into it below).
    let c = unsafe {
        (lib.instantiate)(
            name.as_ptr(),
            fmi::fmi2CoSimulation,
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
        let s = unsafe { (lib.set_debug_logging)(c, on(true), ptrs.len(), ptrs.as_ptr()) };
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
            (lib.setup_experiment)(c, on(true), MODEL_INFO.default_tolerance, t0, on(true), t1),
        )?;
        check(
            "fmi2EnterInitializationMode",
            (lib.enter_initialization_mode)(c),
        )?;
        check(
            "fmi2ExitInitializationMode",
            (lib.exit_initialization_mode)(c),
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
        let s = unsafe { (lib.do_step)(c, t, next - t, on(true)) };
        if s == fmi::fmi2Discard {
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
    check("fmi2Terminate", unsafe { (lib.terminate)(c) })?;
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
        assert!(check("f", fmi::fmi2OK).is_ok());
        assert!(check("f", fmi::fmi2Warning).is_ok());
        assert_eq!(
            check("f", fmi::fmi2Error).unwrap_err(),
            "f returned fmi2Error"
        );
        assert!(check("f", fmi::fmi2Discard).is_err());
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
