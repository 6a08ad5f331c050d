//! Native driver bench: loads the built cdylib through the FMI 2.0 C ABI (as any C master
//! would) and times `fmi2DoStep`.
//!
//!   cargo bench --bench fmi_native
//!
//! `cargo bench` builds the library in the bench (= release) profile, so
//! target/release/libtramcar_brake.so is the one just built; TRAMCAR_SO=/path/to/lib.so
//! overrides it (e.g. the binary unpacked from target/fmu/TramcarBrake.fmu), and TRAMCAR_GUID
//! gives that library's GUID when it is another build's (an A/B of two builds).
//!
//! What it reports (medians over repeated 10 s default arrests):
//! - fmi2DoStep at h = 1e-3 s and 1e-2 s: median of the per-run mean time per call, and the
//!   median single call (each call timed alone, the timer's own cost subtracted);
//! - the same with one fmi2GetReal of four outputs after each step, as a master does;
//! - one fmi2DoStep(0, 10): the whole arrest in one call;
//! - the per-arrest set-up (fmi2Reset + SetupExperiment + Enter/ExitInitializationMode) and
//!   fmi2Instantiate + fmi2FreeInstance.
//!
//! Every run is checked: each call must return fmi2OK and the car must be arrested at 10 s
//! with a braking distance equal to the one of the physics core. Timings are never asserted.

use libloading::{Library, Symbol};
use std::ffi::{c_char, c_int, c_uint, c_void, CString};
use std::hint::black_box;
use std::time::Instant;
use tramcar_brake::generated::{vr, GUID};
use tramcar_brake::physics::{Arrest, Params};

type Component = *mut c_void;
type Status = c_int;
const OK: Status = 0;
const CO_SIMULATION: c_int = 1;

/// The FMI 2.0 logger is variadic; this one ignores the variadic arguments, which the x86-64
/// and AArch64 calling conventions allow (a variadic call can reach a non-variadic callee that
/// reads only the fixed arguments).
type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

#[repr(C)]
struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    component_environment: *mut c_void,
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the FMU passes a NUL-terminated message (FMI 2.0, fmi2CallbackLogger).
    let text = unsafe { std::ffi::CStr::from_ptr(message) }.to_string_lossy();
    eprintln!("[FMU status {status}] {text}");
}

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    c_int,
    c_int,
) -> Component;
type Setup = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status;
type OneArg = unsafe extern "C" fn(Component) -> Status;
type DoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> Status;
type GetReal = unsafe extern "C" fn(Component, *const c_uint, usize, *mut f64) -> Status;
type Free = unsafe extern "C" fn(Component);

/// The FMI functions this driver calls, resolved once.
struct Fmu<'l> {
    instantiate: Symbol<'l, Instantiate>,
    setup: Symbol<'l, Setup>,
    enter_init: Symbol<'l, OneArg>,
    exit_init: Symbol<'l, OneArg>,
    do_step: Symbol<'l, DoStep>,
    get_real: Symbol<'l, GetReal>,
    reset: Symbol<'l, OneArg>,
    free_instance: Symbol<'l, Free>,
}

impl<'l> Fmu<'l> {
    fn load(lib: &'l Library) -> Fmu<'l> {
        // SAFETY: the symbols are the FMI 2.0 functions with exactly these C signatures.
        unsafe {
            Fmu {
                instantiate: lib.get(b"fmi2Instantiate").expect("fmi2Instantiate"),
                setup: lib
                    .get(b"fmi2SetupExperiment")
                    .expect("fmi2SetupExperiment"),
                enter_init: lib.get(b"fmi2EnterInitializationMode").expect("enter"),
                exit_init: lib.get(b"fmi2ExitInitializationMode").expect("exit"),
                do_step: lib.get(b"fmi2DoStep").expect("fmi2DoStep"),
                get_real: lib.get(b"fmi2GetReal").expect("fmi2GetReal"),
                reset: lib.get(b"fmi2Reset").expect("fmi2Reset"),
                free_instance: lib.get(b"fmi2FreeInstance").expect("fmi2FreeInstance"),
            }
        }
    }
}

/// One live instance (freed on drop).
struct Instance<'a, 'l> {
    fmu: &'a Fmu<'l>,
    c: Component,
    _callbacks: Box<CallbackFunctions>,
}

impl<'a, 'l> Instance<'a, 'l> {
    fn new(fmu: &'a Fmu<'l>) -> Instance<'a, 'l> {
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        let name = CString::new("bench").unwrap();
        // TRAMCAR_GUID: the GUID of another build's library (an A/B against TRAMCAR_SO)
        let guid =
            CString::new(std::env::var("TRAMCAR_GUID").unwrap_or_else(|_| GUID.into())).unwrap();
        let resources = CString::new("file:///tmp/").unwrap();
        // SAFETY: valid NUL-terminated strings and callbacks that outlive the instance.
        let c = unsafe {
            (fmu.instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        Instance {
            fmu,
            c,
            _callbacks: callbacks,
        }
    }

    /// SetupExperiment(0, stop 10, default tolerance) and initialization.
    fn initialize(&self) {
        // SAFETY: a live instance of this library.
        unsafe {
            check((self.fmu.setup)(self.c, 0, 0.0, 0.0, 1, T_END), "setup");
            check((self.fmu.enter_init)(self.c), "enter");
            check((self.fmu.exit_init)(self.c), "exit");
        }
    }

    fn reset(&self) {
        // SAFETY: a live instance.
        check(unsafe { (self.fmu.reset)(self.c) }, "fmi2Reset");
    }

    #[inline(always)]
    fn do_step(&self, t: f64, h: f64) -> Status {
        // SAFETY: a live instance in step mode.
        unsafe { (self.fmu.do_step)(self.c, t, h, 1) }
    }

    fn get(&self, vrs: &[c_uint], out: &mut [f64]) -> Status {
        // SAFETY: vr and value arrays of the given length.
        unsafe { (self.fmu.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
}

impl Drop for Instance<'_, '_> {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { (self.fmu.free_instance)(self.c) }
    }
}

fn check(s: Status, what: &str) {
    assert_eq!(s, OK, "{what} returned status {s}");
}

const T_END: f64 = 10.0;
const OUTPUTS: [c_uint; 4] = [
    vr::BRAKING_DISTANCE,
    vr::ROPE_FORCE,
    vr::TRAMCAR_VELOCITY,
    vr::TRAMCAR_POSITION,
];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The braking distance after the run, read through fmi2GetReal.
fn braking_distance(inst: &Instance) -> f64 {
    let mut out = [0.0; 4];
    check(inst.get(&OUTPUTS, &mut out), "fmi2GetReal");
    out[0]
}

/// One 10 s arrest in steps of h (n = 10 / h calls). `per_call` collects each call's time
/// (ns, timer cost not subtracted); returns the run's total time in the stepping loop (ns).
fn stepped_run(
    inst: &Instance,
    n: u32,
    with_get: bool,
    per_call: Option<&mut Vec<f64>>,
    expect: f64,
) -> f64 {
    inst.reset();
    inst.initialize();
    let h = T_END / f64::from(n);
    let mut out = [0.0; 4];
    let mut bad = 0;
    let total = match per_call {
        None => {
            let t0 = Instant::now();
            for i in 0..n {
                let t = f64::from(i) * h;
                let step = if i + 1 == n { T_END - t } else { h };
                bad |= inst.do_step(t, step);
                if with_get {
                    bad |= inst.get(&OUTPUTS, &mut out);
                    black_box(&out);
                }
            }
            t0.elapsed().as_nanos() as f64
        }
        Some(times) => {
            let t0 = Instant::now();
            for i in 0..n {
                let t = f64::from(i) * h;
                let step = if i + 1 == n { T_END - t } else { h };
                let s = Instant::now();
                bad |= inst.do_step(t, step);
                times.push(s.elapsed().as_nanos() as f64);
            }
            t0.elapsed().as_nanos() as f64
        }
    };
    check(bad, "fmi2DoStep/fmi2GetReal");
    let d = braking_distance(inst);
    assert!(
        (d - expect).abs() <= 1e-9 * expect,
        "braking distance {d} through the FMU, {expect} from the physics core"
    );
    total
}

/// Cost of Instant::now() + elapsed() around nothing (ns, median).
fn timer_overhead() -> f64 {
    let mut v: Vec<f64> = (0..100_000)
        .map(|_| {
            let s = Instant::now();
            black_box(());
            s.elapsed().as_nanos() as f64
        })
        .collect();
    median(&mut v)
}

fn main() {
    let path = std::env::var("TRAMCAR_SO").unwrap_or_else(|_| {
        let target = std::env::var("CARGO_TARGET_DIR")
            .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target").into());
        format!("{target}/release/libtramcar_brake.so")
    });
    // `cargo bench -- --list` and the like: nothing to list, nothing to run.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    println!("library: {path}");
    // SAFETY: loading our own FMU library; its initializers have no preconditions.
    let lib = match unsafe { Library::new(&path) } {
        Ok(lib) => lib,
        Err(e) => {
            eprintln!("cannot load {path}: {e} (build it with `cargo build --release`)");
            std::process::exit(1);
        }
    };
    let fmu = Fmu::load(&lib);

    // The physics core's answer, which every FMU run must reproduce.
    let mut core = Arrest::new(Params::default(), Arrest::DEFAULT_TOLERANCE).unwrap();
    core.advance_to(T_END, &mut |_| {}).unwrap();
    let expect = core.outputs().braking_distance;

    let inst = Instance::new(&fmu);
    inst.initialize();
    let timer = timer_overhead();
    println!("timer overhead (Instant::now + elapsed): {timer:.0} ns, subtracted from single-call times\n");
    println!(
        "{:<36} {:>12} {:>12} {:>12} {:>12}",
        "", "ns/call", "p10 ns", "p90 ns", "µs/arrest"
    );

    // (measurement, ns per call, ns per arrest) for bench/fmi_native.csv
    let mut rows: Vec<(String, f64, f64)> = Vec::new();
    let runs = |n: u32| if n >= 10_000 { 41 } else { 201 };
    for (label, n) in [("1e-3", 10_000u32), ("1e-2", 1_000)] {
        // mean per call within a run, median over runs
        let mut per_run: Vec<f64> = (0..runs(n))
            .map(|_| stepped_run(&inst, n, false, None, expect))
            .collect();
        let arrest_ns = median(&mut per_run);
        let mut calls = Vec::with_capacity(n as usize * 5);
        for _ in 0..5 {
            stepped_run(&inst, n, false, Some(&mut calls), expect);
        }
        for c in calls.iter_mut() {
            *c -= timer;
        }
        let single = median(&mut calls);
        let (p10, p90) = (percentile(&mut calls, 0.1), percentile(&mut calls, 0.9));
        println!(
            "{:<36} {:>12.0} {:>12.0} {:>12.0} {:>12.1}",
            format!("fmi2DoStep h = {label} s (run mean)"),
            arrest_ns / f64::from(n),
            "",
            "",
            arrest_ns / 1e3
        );
        println!(
            "{:<36} {:>12.0} {:>12.0} {:>12.0} {:>12}",
            format!("fmi2DoStep h = {label} s (single)"),
            single,
            p10,
            p90,
            ""
        );
        let mut with_get: Vec<f64> = (0..runs(n))
            .map(|_| stepped_run(&inst, n, true, None, expect))
            .collect();
        let g = median(&mut with_get);
        rows.push((
            format!("do_step_{label}_run_mean"),
            arrest_ns / f64::from(n),
            arrest_ns,
        ));
        rows.push((format!("do_step_{label}_single_median"), single, f64::NAN));
        rows.push((
            format!("do_step_get_real_{label}_run_mean"),
            g / f64::from(n),
            g,
        ));
        println!(
            "{:<36} {:>12.0} {:>12} {:>12} {:>12.1}",
            format!("  + fmi2GetReal(4) h = {label} s"),
            g / f64::from(n),
            "",
            "",
            g / 1e3
        );
    }

    // the whole arrest in one call
    let mut one: Vec<f64> = (0..2001)
        .map(|_| {
            inst.reset();
            inst.initialize();
            let t = Instant::now();
            let s = inst.do_step(0.0, T_END);
            let ns = t.elapsed().as_nanos() as f64;
            check(s, "fmi2DoStep(0, 10)");
            ns
        })
        .collect();
    let d = braking_distance(&inst);
    assert!((d - expect).abs() <= 1e-9 * expect, "{d} vs {expect}");
    let one_call = median(&mut one);
    rows.push(("do_step_0_10".into(), one_call, one_call));
    println!(
        "{:<36} {:>12.0} {:>12.0} {:>12.0} {:>12.1}",
        "fmi2DoStep(0, 10)",
        median(&mut one),
        percentile(&mut one, 0.1),
        percentile(&mut one, 0.9),
        median(&mut one) / 1e3
    );

    // A step at rest (issue 20): the whole arrest and then 1e8, 1e12 or 1e300 s at rest in
    // one call, without a stop time, against fmi2DoStep(0, 10) of the same run (the baseline).
    // A binary without the closed-form rest (TRAMCAR_SO of an older build) needs seconds for
    // 1e8 s and never returns from 1e12 s: the longer ones are skipped once 1e8 s took > 1 s.
    let mut slow = false;
    for h in [10.0, 1e8, 1e12, 1e300] {
        let once = || {
            inst.reset();
            // SAFETY: a live instance of this library.
            unsafe {
                check((inst.fmu.setup)(inst.c, 0, 0.0, 0.0, 0, 0.0), "setup");
                check((inst.fmu.enter_init)(inst.c), "enter");
                check((inst.fmu.exit_init)(inst.c), "exit");
            }
            let t = Instant::now();
            let s = inst.do_step(0.0, h);
            let ns = t.elapsed().as_nanos() as f64;
            check(s, "fmi2DoStep at rest");
            ns
        };
        let label = format!("fmi2DoStep(0, {h:e}) no stop time");
        if slow {
            println!("{label:<36} skipped: 1e8 s took more than 1 s (no closed-form rest)");
            continue;
        }
        let first = once();
        let mut v = if first > 1e9 {
            slow = true;
            vec![first]
        } else {
            (0..501).map(|_| once()).collect()
        };
        let m = median(&mut v);
        rows.push((format!("do_step_at_rest_{h:e}"), m, m));
        println!(
            "{label:<36} {m:>12.0} {:>12.0} {:>12.0} {:>12.1}   ({:.3} x fmi2DoStep(0, 10))",
            percentile(&mut v, 0.1),
            percentile(&mut v, 0.9),
            m / 1e3,
            m / one_call
        );
    }

    // per-arrest set-up costs
    let mut setup: Vec<f64> = (0..5001)
        .map(|_| {
            let t = Instant::now();
            inst.reset();
            inst.initialize();
            t.elapsed().as_nanos() as f64
        })
        .collect();
    let setup_ns = median(&mut setup);
    rows.push(("reset_setup_init".into(), setup_ns, setup_ns));
    println!(
        "{:<36} {:>12.0}",
        "Reset + Setup + Enter/ExitInit", setup_ns
    );
    drop(inst);
    let mut life: Vec<f64> = (0..2001)
        .map(|_| {
            let t = Instant::now();
            let i = Instance::new(&fmu);
            drop(black_box(i));
            t.elapsed().as_nanos() as f64
        })
        .collect();
    let life_ns = median(&mut life);
    rows.push(("instantiate_free".into(), life_ns, life_ns));
    println!(
        "{:<36} {:>12.0}",
        "fmi2Instantiate + fmi2FreeInstance", life_ns
    );
    println!("\nbraking distance through the FMU: {d:.9} m (physics core: {expect:.9} m)");
    let mut csv = String::from("measurement,ns_per_call,ns_per_arrest\n");
    for (m, c, a) in rows {
        csv.push_str(&format!("{m},{c:.1},{a:.1}\n"));
    }
    let out = concat!(env!("CARGO_MANIFEST_DIR"), "/bench/fmi_native.csv");
    std::fs::write(out, csv).expect("write bench/fmi_native.csv");
    println!("wrote {out}");
}
