//! The thin `extern "C"` shell: `export_fmi2!(Model)` expands every FMI 2.0 common,
//! Co-Simulation and Model Exchange function under its standard name (the Model Exchange
//! functions refuse a Co-Simulation instance, and a model without Model Exchange refuses to
//! instantiate one), each a few lines that call the helpers below
//! and then the safe [`Instance`] API. All `unsafe` of the project lives in this file.
//!
//! - An `fmi2Component` is `Box::into_raw` of a [`Component`] (the instance behind a mutex, so
//!   that even a master that breaks the one-call-at-a-time rule cannot cause a data race);
//!   there is no global state, and instances are independent of each other and of threads.
//! - Every entry point runs the instance's code under `catch_unwind`: a panic never crosses
//!   the C boundary; it returns `fmi2Fatal`, logs the panic message and makes the instance
//!   unusable (state `fatal`).
//! - Pointer arguments become `Option`s of references and slices (`None` for NULL where the
//!   count says there must be data); the instance reports them.
//! - The signatures are checked at compile time against the FMI 2.0 function types of
//!   `fmi-sys` (`const _: fmi2DoStepTYPE = Some(fmi2DoStep);` for every function, in the test
//!   build of the crate that expands the macro; see [`sys`]).

use std::ffi::{CStr, CString};
use std::panic::catch_unwind;

/// The C types of the FMI 2.0 headers, under the name the macro uses.
pub use super::c_types as sys;

use super::state::{Call, Fmi2};
use super::Instance;
use crate::ffi;
pub use crate::ffi::{c_str, c_str_list, c_text, handle_of, slice, slice_mut, state_of, Component};
use crate::instance::EventInfo;
use crate::logging::LogSink;
use crate::model::Model;
use crate::status::Status;

/// `fmi2GetTypesPlatform`.
pub const TYPES_PLATFORM: &CStr = c"default";
/// `fmi2GetVersion`.
pub const VERSION: &CStr = c"2.0";

/// The master's `fmi2CallbackLogger` with its component environment and the instance name.
struct CLogger {
    logger: unsafe extern "C" fn(
        sys::fmi2ComponentEnvironment,
        sys::fmi2String,
        sys::fmi2Status,
        sys::fmi2String,
        sys::fmi2String,
        ...
    ),
    environment: sys::fmi2ComponentEnvironment,
    instance_name: CString,
}

// SAFETY: `environment` is an opaque pointer of the master that this library never
// dereferences; it is only handed back to the master's logger. The standard lets the master
// call an instance from any thread (one call at a time, which the mutex of `Component`
// enforces), so the logger must accept calls from the thread that calls the instance.
unsafe impl Send for CLogger {}

/// A C string of `text` for the printf-style `message` argument of the logger: `%` and `#`
/// are doubled (FMI 2.0: `message` is a format string, `##` is a literal `#`), NUL is dropped.
fn c_message(text: &str) -> CString {
    let mut out = Vec::with_capacity(text.len() + 8);
    for b in text.bytes() {
        match b {
            0 => {}
            b'%' | b'#' => out.extend_from_slice(&[b, b]),
            _ => out.push(b),
        }
    }
    CString::new(out).expect("NUL bytes removed")
}

impl LogSink for CLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = c_text(category);
        let message = c_message(message);
        // SAFETY: `logger` is the non-NULL function the master passed to fmi2Instantiate, to be
        // called with the component environment it passed there; all strings are valid
        // NUL-terminated C strings that live until the call returns, and `message` contains no
        // unescaped format directive, so no variadic argument is read.
        unsafe {
            (self.logger)(
                self.environment,
                self.instance_name.as_ptr(),
                status.raw(),
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

/// `fmi2NewDiscreteStates`: the event iteration, its result written into `*info` (left alone
/// when the call is refused or `info` is NULL).
///
/// # Safety
/// `info` is NULL or points to a writable `fmi2EventInfo`, not accessed by anyone else
/// during the call.
pub unsafe fn new_discrete_states<M: Model>(
    i: &mut Instance<M>,
    info: *mut sys::fmi2EventInfo,
) -> Status {
    let mut out = EventInfo::default();
    let status = i.new_discrete_states((!info.is_null()).then_some(&mut out));
    // SAFETY: NULL or writable (caller).
    if let (Some(c), true) = (unsafe { info.as_mut() }, status == Status::Ok) {
        *c = sys::fmi2EventInfo {
            newDiscreteStatesNeeded: i32::from(out.new_discrete_states_needed),
            terminateSimulation: i32::from(out.terminate_simulation),
            nominalsOfContinuousStatesChanged: i32::from(out.nominals_of_continuous_states_changed),
            valuesOfContinuousStatesChanged: i32::from(out.values_of_continuous_states_changed),
            nextEventTimeDefined: i32::from(out.next_event_time_defined),
            nextEventTime: out.next_event_time,
        };
    }
    status
}

/// `fmi2CompletedIntegratorStep`: the two flags written as `fmi2Boolean`s (left alone when
/// the call is refused).
///
/// # Safety
/// `enter_event_mode` and `terminate_simulation` are NULL or point to writable
/// `fmi2Boolean`s, not accessed by anyone else during the call.
pub unsafe fn completed_integrator_step<M: Model>(
    i: &mut Instance<M>,
    no_set_fmu_state_prior_to_current_point: sys::fmi2Boolean,
    enter_event_mode: *mut sys::fmi2Boolean,
    terminate_simulation: *mut sys::fmi2Boolean,
) -> Status {
    let (mut enter, mut terminate) = (false, false);
    let status = i.completed_integrator_step(
        no_set_fmu_state_prior_to_current_point != 0,
        (!enter_event_mode.is_null()).then_some(&mut enter),
        (!terminate_simulation.is_null()).then_some(&mut terminate),
    );
    if status == Status::Ok {
        // SAFETY: NULL or writable (caller); both are non-NULL when the call succeeds.
        unsafe {
            if let Some(e) = enter_event_mode.as_mut() {
                *e = i32::from(enter);
            }
            if let Some(t) = terminate_simulation.as_mut() {
                *t = i32::from(terminate);
            }
        }
    }
    status
}

/// `fmi2Instantiate`: a new instance, or NULL (with a logged message where a logger exists).
///
/// # Safety
/// The string arguments are NULL or NUL-terminated; `functions` is NULL or points to an
/// `fmi2CallbackFunctions` whose logger (if any) follows the FMI 2.0 signature.
pub unsafe fn instantiate<M: Model>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    fmu_guid: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    let made = catch_unwind(|| {
        // SAFETY: NULL or NUL-terminated strings (caller).
        let (name, guid) = unsafe { (c_str(instance_name), c_str(fmu_guid)) };
        // SAFETY: NULL or a valid fmi2CallbackFunctions for the duration of this call (caller);
        // it is copied, the master need not keep it.
        let functions = unsafe { functions.as_ref() }.copied();
        let sink = functions.and_then(|f| {
            f.logger.map(|logger| {
                Box::new(CLogger {
                    logger,
                    environment: f.componentEnvironment,
                    instance_name: c_text(name.as_deref().unwrap_or("")),
                }) as Box<dyn LogSink>
            })
        });
        let instance = Instance::<M>::instantiate(
            name.as_deref(),
            fmu_type,
            guid.as_deref(),
            sink,
            logging_on != 0,
        )?;
        Some(Component::into_raw(instance))
    });
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// Run `f` on the instance behind `c` under `catch_unwind`; NULL `c` is `fmi2Error`.
///
/// # Safety
/// `c` is NULL or a component returned by [`instantiate`] for the same `M` and not yet freed.
pub unsafe fn with<M: Model>(
    c: sys::fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded (caller).
    unsafe { ffi::with::<M, Fmi2>(c, function, f) }.raw()
}

/// `fmi2FreeInstance`: drops the component (NULL is ignored).
///
/// # Safety
/// As for [`with`]; `c` must not be used again.
pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    // SAFETY: forwarded (caller).
    unsafe { ffi::free::<M, Fmi2>(c, Call::FreeInstance) }
}

/// Expand the FMI 2.0 C API (common, Co-Simulation and Model Exchange functions) for a model
/// type.
/// Use once per cdylib: `export_fmi2!(crate::model::TramcarBrake);`
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// FMI 2.0 `fmi2GetTypesPlatform`.
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::fmi2::shell::TYPES_PLATFORM.as_ptr()
        }

        /// FMI 2.0 `fmi2GetVersion`.
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi2::shell::VERSION.as_ptr()
        }

        /// FMI 2.0 `fmi2SetDebugLogging`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::fmi2::shell::sys::fmi2Component,
            logging_on: $crate::fmi2::shell::sys::fmi2Boolean,
            n_categories: usize,
            categories: *const $crate::fmi2::shell::sys::fmi2String,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: the master passes a component of this library and valid arrays.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetDebugLogging", |i| {
                    let list = $crate::fmi2::shell::c_str_list(categories, n_categories);
                    let names: Option<Vec<Option<&str>>> = list
                        .as_ref()
                        .map(|l| l.iter().map(|s| s.as_deref()).collect());
                    i.set_debug_logging(logging_on != 0, names.as_deref())
                })
            }
        }

        /// FMI 2.0 `fmi2Instantiate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::fmi2::shell::sys::fmi2String,
            fmu_type: $crate::fmi2::shell::sys::fmi2Type,
            fmu_guid: $crate::fmi2::shell::sys::fmi2String,
            _fmu_resource_location: $crate::fmi2::shell::sys::fmi2String,
            functions: *const $crate::fmi2::shell::sys::fmi2CallbackFunctions,
            _visible: $crate::fmi2::shell::sys::fmi2Boolean,
            logging_on: $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Component {
            // SAFETY: the master passes C strings and callback functions as the standard says.
            unsafe {
                $crate::fmi2::shell::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    fmu_guid,
                    functions,
                    logging_on,
                )
            }
        }

        /// FMI 2.0 `fmi2FreeInstance`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::fmi2::shell::sys::fmi2Component) {
            // SAFETY: a component of this library, not used after this call (master).
            unsafe { $crate::fmi2::shell::free_instance::<$model>(c) }
        }

        /// FMI 2.0 `fmi2SetupExperiment`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::fmi2::shell::sys::fmi2Component,
            tolerance_defined: $crate::fmi2::shell::sys::fmi2Boolean,
            tolerance: $crate::fmi2::shell::sys::fmi2Real,
            start_time: $crate::fmi2::shell::sys::fmi2Real,
            stop_time_defined: $crate::fmi2::shell::sys::fmi2Boolean,
            stop_time: $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetupExperiment", |i| {
                    i.setup_experiment(
                        tolerance_defined != 0,
                        tolerance,
                        start_time,
                        stop_time_defined != 0,
                        stop_time,
                    )
                })
            }
        }

        /// FMI 2.0 `fmi2EnterInitializationMode`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2EnterInitializationMode", |i| {
                    i.enter_initialization_mode()
                })
            }
        }

        /// FMI 2.0 `fmi2ExitInitializationMode`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2ExitInitializationMode", |i| {
                    i.exit_initialization_mode()
                })
            }
        }

        /// FMI 2.0 `fmi2Terminate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe { $crate::fmi2::shell::with::<$model>(c, "fmi2Terminate", |i| i.terminate()) }
        }

        /// FMI 2.0 `fmi2Reset`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe { $crate::fmi2::shell::with::<$model>(c, "fmi2Reset", |i| i.reset()) }
        }

        /// FMI 2.0 `fmi2GetReal`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetReal", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice_mut(value, nvr),
                    );
                    i.get_real(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2GetInteger`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::fmi2::shell::sys::fmi2Integer,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetInteger", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice_mut(value, nvr),
                    );
                    i.get_integer(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2GetBoolean`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetBoolean", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice_mut(value, nvr),
                    );
                    i.get_boolean(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2GetString`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::fmi2::shell::sys::fmi2String,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr has nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetString", |i| {
                    let vr = $crate::fmi2::shell::slice(vr, nvr);
                    i.get_string(vr, nvr == 0 || !value.is_null())
                })
            }
        }

        /// FMI 2.0 `fmi2SetReal`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetReal", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice(value, nvr),
                    );
                    i.set_real(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2SetInteger`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::fmi2::shell::sys::fmi2Integer,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetInteger", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice(value, nvr),
                    );
                    i.set_integer(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2SetBoolean`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and value have nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetBoolean", |i| {
                    let (vr, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice(value, nvr),
                    );
                    i.set_boolean(vr, value)
                })
            }
        }

        /// FMI 2.0 `fmi2SetString`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::fmi2::shell::sys::fmi2String,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr has nvr elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetString", |i| {
                    let vr = $crate::fmi2::shell::slice(vr, nvr);
                    i.set_string(vr, nvr == 0 || !value.is_null())
                })
            }
        }

        /// FMI 2.0 `fmi2GetFMUstate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::fmi2::shell::sys::fmi2Component,
            state: *mut $crate::fmi2::shell::sys::fmi2FMUstate,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `state` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetFMUstate", |i| {
                    let mut handle = state.as_ref().map(|s| $crate::fmi2::shell::handle_of(*s));
                    let status = i.get_fmu_state(handle.as_mut());
                    if let (Some(s), Some(h)) = (state.as_mut(), handle) {
                        *s = $crate::fmi2::shell::state_of(h);
                    }
                    status
                })
            }
        }

        /// FMI 2.0 `fmi2SetFMUstate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::fmi2::shell::sys::fmi2Component,
            state: $crate::fmi2::shell::sys::fmi2FMUstate,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master); `state` is only a handle.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetFMUstate", |i| {
                    i.set_fmu_state($crate::fmi2::shell::handle_of(state))
                })
            }
        }

        /// FMI 2.0 `fmi2FreeFMUstate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::fmi2::shell::sys::fmi2Component,
            state: *mut $crate::fmi2::shell::sys::fmi2FMUstate,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `state` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2FreeFMUstate", |i| {
                    let mut handle = state.as_ref().map(|s| $crate::fmi2::shell::handle_of(*s));
                    let status = i.free_fmu_state(handle.as_mut());
                    if let (Some(s), Some(h)) = (state.as_mut(), handle) {
                        *s = $crate::fmi2::shell::state_of(h);
                    }
                    status
                })
            }
        }

        /// FMI 2.0 `fmi2SerializedFMUstateSize`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::fmi2::shell::sys::fmi2Component,
            state: $crate::fmi2::shell::sys::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `size` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SerializedFMUstateSize", |i| {
                    i.serialized_fmu_state_size(
                        $crate::fmi2::shell::handle_of(state),
                        size.as_mut(),
                    )
                })
            }
        }

        /// FMI 2.0 `fmi2SerializeFMUstate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::fmi2::shell::sys::fmi2Component,
            state: $crate::fmi2::shell::sys::fmi2FMUstate,
            serialized_state: *mut $crate::fmi2::shell::sys::fmi2Byte,
            size: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; serialized_state has `size` writable bytes.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SerializeFMUstate", |i| {
                    let out = $crate::fmi2::shell::slice_mut(serialized_state.cast::<u8>(), size);
                    i.serialize_fmu_state($crate::fmi2::shell::handle_of(state), out)
                })
            }
        }

        /// FMI 2.0 `fmi2DeSerializeFMUstate`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::fmi2::shell::sys::fmi2Component,
            serialized_state: *const $crate::fmi2::shell::sys::fmi2Byte,
            size: usize,
            state: *mut $crate::fmi2::shell::sys::fmi2FMUstate,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; serialized_state has `size` bytes and
            // `state` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2DeSerializeFMUstate", |i| {
                    let bytes = $crate::fmi2::shell::slice(serialized_state.cast::<u8>(), size);
                    let mut handle = state.as_ref().map(|s| $crate::fmi2::shell::handle_of(*s));
                    let status = i.deserialize_fmu_state(bytes, handle.as_mut());
                    if let (Some(s), Some(h)) = (state.as_mut(), handle) {
                        *s = $crate::fmi2::shell::state_of(h);
                    }
                    status
                })
            }
        }

        /// FMI 2.0 `fmi2GetDirectionalDerivative`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::fmi2::shell::sys::fmi2Component,
            _v_unknown_ref: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            _n_unknown: usize,
            _v_known_ref: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            _n_known: usize,
            _dv_known: *const $crate::fmi2::shell::sys::fmi2Real,
            _dv_unknown: *mut $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master); the arrays are not touched.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetDirectionalDerivative", |i| {
                    i.get_directional_derivative()
                })
            }
        }

        /// FMI 2.0 `fmi2SetRealInputDerivatives`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::fmi2::shell::sys::fmi2Integer,
            value: *const $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr, order and value have nvr elements
            // (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetRealInputDerivatives", |i| {
                    let (vr, order, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice(order, nvr),
                        $crate::fmi2::shell::slice(value, nvr),
                    );
                    i.set_real_input_derivatives(vr, order, value)
                })
            }
        }

        /// FMI 2.0 `fmi2GetRealOutputDerivatives`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::fmi2::shell::sys::fmi2Component,
            vr: *const $crate::fmi2::shell::sys::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::fmi2::shell::sys::fmi2Integer,
            value: *mut $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; vr and order have nvr elements, value has
            // room for nvr (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetRealOutputDerivatives", |i| {
                    let (vr, order, value) = (
                        $crate::fmi2::shell::slice(vr, nvr),
                        $crate::fmi2::shell::slice(order, nvr),
                        $crate::fmi2::shell::slice_mut(value, nvr),
                    );
                    i.get_real_output_derivatives(vr, order, value)
                })
            }
        }

        /// FMI 2.0 `fmi2DoStep`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::fmi2::shell::sys::fmi2Component,
            current_communication_point: $crate::fmi2::shell::sys::fmi2Real,
            communication_step_size: $crate::fmi2::shell::sys::fmi2Real,
            no_set_fmu_state_prior_to_current_point: $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2DoStep", |i| {
                    i.do_step(
                        current_communication_point,
                        communication_step_size,
                        no_set_fmu_state_prior_to_current_point != 0,
                    )
                })
            }
        }

        /// FMI 2.0 `fmi2CancelStep`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe { $crate::fmi2::shell::with::<$model>(c, "fmi2CancelStep", |i| i.cancel_step()) }
        }

        /// FMI 2.0 `fmi2GetStatus`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::fmi2::shell::sys::fmi2Component,
            s: $crate::fmi2::shell::sys::fmi2StatusKind,
            value: *mut $crate::fmi2::shell::sys::fmi2Status,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master); `value` is not written.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetStatus", |i| {
                    i.get_status(s, !value.is_null())
                })
            }
        }

        /// FMI 2.0 `fmi2GetRealStatus`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::fmi2::shell::sys::fmi2Component,
            s: $crate::fmi2::shell::sys::fmi2StatusKind,
            value: *mut $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `value` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetRealStatus", |i| {
                    i.get_real_status(s, value.as_mut())
                })
            }
        }

        /// FMI 2.0 `fmi2GetIntegerStatus`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::fmi2::shell::sys::fmi2Component,
            s: $crate::fmi2::shell::sys::fmi2StatusKind,
            value: *mut $crate::fmi2::shell::sys::fmi2Integer,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `value` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetIntegerStatus", |i| {
                    i.get_integer_status(s, value.as_mut())
                })
            }
        }

        /// FMI 2.0 `fmi2GetBooleanStatus`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::fmi2::shell::sys::fmi2Component,
            s: $crate::fmi2::shell::sys::fmi2StatusKind,
            value: *mut $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `value` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetBooleanStatus", |i| {
                    i.get_boolean_status(s, value.as_mut())
                })
            }
        }

        /// FMI 2.0 `fmi2GetStringStatus`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::fmi2::shell::sys::fmi2Component,
            s: $crate::fmi2::shell::sys::fmi2StatusKind,
            value: *mut $crate::fmi2::shell::sys::fmi2String,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master); `value` is not written.
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetStringStatus", |i| {
                    i.get_string_status(s, !value.is_null())
                })
            }
        }

        /// FMI 2.0 `fmi2EnterEventMode`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterEventMode(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2EnterEventMode", |i| {
                    i.enter_event_mode()
                })
            }
        }

        /// FMI 2.0 `fmi2NewDiscreteStates`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::fmi2::shell::sys::fmi2Component,
            event_info: *mut $crate::fmi2::shell::sys::fmi2EventInfo,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; `event_info` is NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2NewDiscreteStates", |i| {
                    $crate::fmi2::shell::new_discrete_states(i, event_info)
                })
            }
        }

        /// FMI 2.0 `fmi2EnterContinuousTimeMode`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
            c: $crate::fmi2::shell::sys::fmi2Component,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2EnterContinuousTimeMode", |i| {
                    i.enter_continuous_time_mode()
                })
            }
        }

        /// FMI 2.0 `fmi2CompletedIntegratorStep`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::fmi2::shell::sys::fmi2Component,
            no_set_fmu_state_prior_to_current_point: $crate::fmi2::shell::sys::fmi2Boolean,
            enter_event_mode: *mut $crate::fmi2::shell::sys::fmi2Boolean,
            terminate_simulation: *mut $crate::fmi2::shell::sys::fmi2Boolean,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; the flags are NULL or writable (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2CompletedIntegratorStep", |i| {
                    $crate::fmi2::shell::completed_integrator_step(
                        i,
                        no_set_fmu_state_prior_to_current_point,
                        enter_event_mode,
                        terminate_simulation,
                    )
                })
            }
        }

        /// FMI 2.0 `fmi2SetTime`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::fmi2::shell::sys::fmi2Component,
            time: $crate::fmi2::shell::sys::fmi2Real,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library (master).
            unsafe { $crate::fmi2::shell::with::<$model>(c, "fmi2SetTime", |i| i.set_time(time)) }
        }

        /// FMI 2.0 `fmi2SetContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::fmi2::shell::sys::fmi2Component,
            x: *const $crate::fmi2::shell::sys::fmi2Real,
            nx: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; x has nx elements (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2SetContinuousStates", |i| {
                    i.set_continuous_states($crate::fmi2::shell::slice(x, nx))
                })
            }
        }

        /// FMI 2.0 `fmi2GetDerivatives`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: $crate::fmi2::shell::sys::fmi2Component,
            derivatives: *mut $crate::fmi2::shell::sys::fmi2Real,
            nx: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; derivatives has room for nx (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetDerivatives", |i| {
                    i.get_derivatives($crate::fmi2::shell::slice_mut(derivatives, nx))
                })
            }
        }

        /// FMI 2.0 `fmi2GetEventIndicators`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::fmi2::shell::sys::fmi2Component,
            event_indicators: *mut $crate::fmi2::shell::sys::fmi2Real,
            ni: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; event_indicators has room for ni (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetEventIndicators", |i| {
                    i.get_event_indicators($crate::fmi2::shell::slice_mut(event_indicators, ni))
                })
            }
        }

        /// FMI 2.0 `fmi2GetContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetContinuousStates(
            c: $crate::fmi2::shell::sys::fmi2Component,
            x: *mut $crate::fmi2::shell::sys::fmi2Real,
            nx: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; x has room for nx (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetContinuousStates", |i| {
                    i.get_continuous_states($crate::fmi2::shell::slice_mut(x, nx))
                })
            }
        }

        /// FMI 2.0 `fmi2GetNominalsOfContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 2.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: $crate::fmi2::shell::sys::fmi2Component,
            x_nominal: *mut $crate::fmi2::shell::sys::fmi2Real,
            nx: usize,
        ) -> $crate::fmi2::shell::sys::fmi2Status {
            // SAFETY: a component of this library; x_nominal has room for nx (master).
            unsafe {
                $crate::fmi2::shell::with::<$model>(c, "fmi2GetNominalsOfContinuousStates", |i| {
                    i.get_nominals_of_continuous_states($crate::fmi2::shell::slice_mut(
                        x_nominal, nx,
                    ))
                })
            }
        }

        // The signatures above, checked against the function types of the FMI 2.0 headers
        // (fmi-sys bindings; the expanding crate has fmi-sys as a dev-dependency).
        #[cfg(test)]
        const _: () = {
            use ::fmi_sys::fmi2;
            let _: fmi2::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            let _: fmi2::fmi2GetVersionTYPE = Some(fmi2GetVersion);
            let _: fmi2::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
            // fmi2CallbackFunctions is the shell's own struct, checked field by field against
            // fmi-sys's in the shell's tests; every other parameter is checked here.
            let _: unsafe extern "C" fn(
                fmi2::fmi2String,
                fmi2::fmi2Type,
                fmi2::fmi2String,
                fmi2::fmi2String,
                *const $crate::fmi2::shell::sys::fmi2CallbackFunctions,
                fmi2::fmi2Boolean,
                fmi2::fmi2Boolean,
            ) -> fmi2::fmi2Component = fmi2Instantiate;
            let _: fmi2::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
            let _: fmi2::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
            let _: fmi2::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
            let _: fmi2::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
            let _: fmi2::fmi2TerminateTYPE = Some(fmi2Terminate);
            let _: fmi2::fmi2ResetTYPE = Some(fmi2Reset);
            let _: fmi2::fmi2GetRealTYPE = Some(fmi2GetReal);
            let _: fmi2::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
            let _: fmi2::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
            let _: fmi2::fmi2GetStringTYPE = Some(fmi2GetString);
            let _: fmi2::fmi2SetRealTYPE = Some(fmi2SetReal);
            let _: fmi2::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
            let _: fmi2::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
            let _: fmi2::fmi2SetStringTYPE = Some(fmi2SetString);
            let _: fmi2::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
            let _: fmi2::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
            let _: fmi2::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
            let _: fmi2::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
            let _: fmi2::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
            let _: fmi2::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
            let _: fmi2::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
            let _: fmi2::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
            let _: fmi2::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
            let _: fmi2::fmi2DoStepTYPE = Some(fmi2DoStep);
            let _: fmi2::fmi2CancelStepTYPE = Some(fmi2CancelStep);
            let _: fmi2::fmi2GetStatusTYPE = Some(fmi2GetStatus);
            let _: fmi2::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
            let _: fmi2::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
            let _: fmi2::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
            let _: fmi2::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            // fmi2EventInfo is the shell's own struct (checked field by field in its tests)
            let _: unsafe extern "C" fn(
                fmi2::fmi2Component,
                *mut $crate::fmi2::shell::sys::fmi2EventInfo,
            ) -> fmi2::fmi2Status = fmi2NewDiscreteStates;
            let _: fmi2::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
            let _: fmi2::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
            let _: fmi2::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
            let _: fmi2::fmi2SetTimeTYPE = Some(fmi2SetTime);
            let _: fmi2::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
            let _: fmi2::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
            let _: fmi2::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
            let _: fmi2::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
            let _: fmi2::fmi2GetNominalsOfContinuousStatesTYPE =
                Some(fmi2GetNominalsOfContinuousStates);
        };
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::{FallingMass, FORCE};
    use std::marker::PhantomData;
    use std::mem::{align_of, offset_of, size_of};
    use std::sync::Mutex;
    use std::sync::OnceLock;

    /// Compiles only if `A` and `B` are the same type.
    fn same<T>(_: PhantomData<T>, _: PhantomData<T>) {}

    macro_rules! same_type {
        ($($t:ident),* $(,)?) => {
            $( same(PhantomData::<sys::$t>, PhantomData::<fmi_sys::fmi2::$t>); )*
        };
    }

    #[test]
    fn c_types_are_those_of_the_fmi2_headers() {
        same_type!(
            fmi2Component,
            fmi2ComponentEnvironment,
            fmi2FMUstate,
            fmi2ValueReference,
            fmi2Real,
            fmi2Integer,
            fmi2Boolean,
            fmi2Char,
            fmi2String,
            fmi2Byte,
            fmi2Status,
            fmi2Type,
            fmi2StatusKind,
            fmi2CallbackLogger,
            fmi2CallbackAllocateMemory,
            fmi2CallbackFreeMemory,
            fmi2StepFinished,
            fmi2GetTypesPlatformTYPE,
            fmi2GetVersionTYPE,
            fmi2SetDebugLoggingTYPE,
            fmi2FreeInstanceTYPE,
            fmi2SetupExperimentTYPE,
            fmi2EnterInitializationModeTYPE,
            fmi2ExitInitializationModeTYPE,
            fmi2TerminateTYPE,
            fmi2GetRealTYPE,
            fmi2GetIntegerTYPE,
            fmi2GetBooleanTYPE,
            fmi2DoStepTYPE,
        );
        // fmi2InstantiateTYPE takes a pointer to the callback struct, whose layout is
        // compared field by field below; the rest of its signature is checked here.
        let ours: sys::fmi2InstantiateTYPE = None;
        let _: Option<
            unsafe extern "C" fn(
                sys::fmi2String,
                sys::fmi2Type,
                sys::fmi2String,
                sys::fmi2String,
                *const sys::fmi2CallbackFunctions,
                sys::fmi2Boolean,
                sys::fmi2Boolean,
            ) -> sys::fmi2Component,
        > = ours;
        let _: fmi_sys::fmi2::fmi2InstantiateTYPE = None::<
            unsafe extern "C" fn(
                fmi_sys::fmi2::fmi2String,
                fmi_sys::fmi2::fmi2Type,
                fmi_sys::fmi2::fmi2String,
                fmi_sys::fmi2::fmi2String,
                *const fmi_sys::fmi2::fmi2CallbackFunctions,
                fmi_sys::fmi2::fmi2Boolean,
                fmi_sys::fmi2::fmi2Boolean,
            ) -> fmi_sys::fmi2::fmi2Component,
        >;
        assert_eq!(
            [
                sys::fmi2OK,
                sys::fmi2Warning,
                sys::fmi2Discard,
                sys::fmi2Error,
                sys::fmi2Fatal,
                sys::fmi2Pending
            ],
            [
                fmi_sys::fmi2::fmi2Status_fmi2OK,
                fmi_sys::fmi2::fmi2Status_fmi2Warning,
                fmi_sys::fmi2::fmi2Status_fmi2Discard,
                fmi_sys::fmi2::fmi2Status_fmi2Error,
                fmi_sys::fmi2::fmi2Status_fmi2Fatal,
                fmi_sys::fmi2::fmi2Status_fmi2Pending,
            ]
        );
        assert_eq!(
            [sys::fmi2ModelExchange, sys::fmi2CoSimulation],
            [
                fmi_sys::fmi2::fmi2Type_fmi2ModelExchange,
                fmi_sys::fmi2::fmi2Type_fmi2CoSimulation
            ]
        );
        assert_eq!(
            [sys::fmi2True as u32, sys::fmi2False as u32],
            [fmi_sys::fmi2::fmi2True, fmi_sys::fmi2::fmi2False]
        );
        type Theirs = fmi_sys::fmi2::fmi2CallbackFunctions;
        type Ours = sys::fmi2CallbackFunctions;
        assert_eq!(size_of::<Ours>(), size_of::<Theirs>());
        assert_eq!(align_of::<Ours>(), align_of::<Theirs>());
        assert_eq!(offset_of!(Ours, logger), offset_of!(Theirs, logger));
        assert_eq!(
            offset_of!(Ours, allocateMemory),
            offset_of!(Theirs, allocateMemory)
        );
        assert_eq!(offset_of!(Ours, freeMemory), offset_of!(Theirs, freeMemory));
        assert_eq!(
            offset_of!(Ours, stepFinished),
            offset_of!(Theirs, stepFinished)
        );
        assert_eq!(
            offset_of!(Ours, componentEnvironment),
            offset_of!(Theirs, componentEnvironment)
        );
        // field types (compile time)
        let f = |o: Ours| -> Theirs {
            Theirs {
                logger: o.logger,
                allocateMemory: o.allocateMemory,
                freeMemory: o.freeMemory,
                stepFinished: o.stepFinished,
                componentEnvironment: o.componentEnvironment,
            }
        };
        let _ = f;
        // status and kind values
        assert_eq!(Status::Ok.raw(), fmi_sys::fmi2::fmi2Status_fmi2OK);
        assert_eq!(Status::Warning.raw(), fmi_sys::fmi2::fmi2Status_fmi2Warning);
        assert_eq!(Status::Discard.raw(), fmi_sys::fmi2::fmi2Status_fmi2Discard);
        assert_eq!(Status::Error.raw(), fmi_sys::fmi2::fmi2Status_fmi2Error);
        assert_eq!(Status::Fatal.raw(), fmi_sys::fmi2::fmi2Status_fmi2Fatal);
        assert_eq!(Status::Pending.raw(), fmi_sys::fmi2::fmi2Status_fmi2Pending);
        assert_eq!(
            crate::fmi2::FMI2_CO_SIMULATION,
            fmi_sys::fmi2::fmi2Type_fmi2CoSimulation
        );
        assert_eq!(
            crate::fmi2::FMI2_MODEL_EXCHANGE,
            fmi_sys::fmi2::fmi2Type_fmi2ModelExchange
        );
        // fmi2EventInfo, field by field
        type TheirInfo = fmi_sys::fmi2::fmi2EventInfo;
        type OurInfo = sys::fmi2EventInfo;
        assert_eq!(size_of::<OurInfo>(), size_of::<TheirInfo>());
        assert_eq!(align_of::<OurInfo>(), align_of::<TheirInfo>());
        macro_rules! same_offsets {
            ($($field:ident),*) => {
                $( assert_eq!(offset_of!(OurInfo, $field), offset_of!(TheirInfo, $field), stringify!($field)); )*
            };
        }
        same_offsets!(
            newDiscreteStatesNeeded,
            terminateSimulation,
            nominalsOfContinuousStatesChanged,
            valuesOfContinuousStatesChanged,
            nextEventTimeDefined,
            nextEventTime
        );
        let g = |o: OurInfo| -> TheirInfo {
            TheirInfo {
                newDiscreteStatesNeeded: o.newDiscreteStatesNeeded,
                terminateSimulation: o.terminateSimulation,
                nominalsOfContinuousStatesChanged: o.nominalsOfContinuousStatesChanged,
                valuesOfContinuousStatesChanged: o.valuesOfContinuousStatesChanged,
                nextEventTimeDefined: o.nextEventTimeDefined,
                nextEventTime: o.nextEventTime,
            }
        };
        let _ = g;
        assert_eq!(
            TYPES_PLATFORM.to_bytes_with_nul(),
            fmi_sys::fmi2::fmi2TypesPlatform
        );
        assert_eq!(VERSION.to_bytes_with_nul(), fmi_sys::fmi2::fmi2Version);
    }

    /// Messages of fmi-sys's C logger (a real variadic printf-style logger), by instance name.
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
            let _ = log::set_logger(c);
            log::set_max_level(log::LevelFilter::Trace);
            c
        })
    }

    fn messages(instance: &str) -> Vec<(log::Level, String)> {
        capture()
            .0
            .lock()
            .unwrap()
            .iter()
            .filter(|(t, _, _)| t == instance)
            .map(|(_, l, m)| (*l, m.clone()))
            .collect()
    }

    fn callbacks() -> sys::fmi2CallbackFunctions {
        capture();
        let logger: fmi_sys::fmi2::fmi2CallbackLogger =
            Some(fmi_sys::fmi2::logger::callback_logger_handler);
        sys::fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        }
    }

    fn new_instance(name: &CStr) -> sys::fmi2Component {
        let cb = callbacks();
        let guid = CString::new(FallingMass::GUID).unwrap();
        // SAFETY: valid C strings and callbacks.
        unsafe { instantiate::<FallingMass>(name.as_ptr(), 1, guid.as_ptr(), &cb, 0) }
    }

    #[test]
    fn a_panic_becomes_fmi2fatal_with_a_message_and_only_free_works_after() {
        let c = new_instance(c"shell-panic");
        assert!(!c.is_null());
        let run = |f: &dyn Fn(&mut Instance<FallingMass>) -> Status| {
            // SAFETY: c is a live component of FallingMass.
            unsafe { with::<FallingMass>(c, "fmi2Test", f) }
        };
        assert_eq!(run(&|i| i.enter_initialization_mode()), 0);
        assert_eq!(run(&|i| i.exit_initialization_mode()), 0);
        assert_eq!(run(&|i| i.set_real(Some(&[FORCE]), Some(&[-1234.5]))), 0);
        assert_eq!(run(&|i| i.do_step(0.0, 0.1, false)), Status::Fatal.raw());
        let m = messages("shell-panic");
        let (level, text) = m.last().unwrap();
        assert_eq!(*level, log::Level::Error);
        assert!(
            text.contains("fmi2Test: internal error: panic: test panic inside the model"),
            "{text}"
        );
        assert_eq!(run(&|i| i.reset()), Status::Error.raw());
        assert!(messages("shell-panic")
            .last()
            .unwrap()
            .1
            .contains("not allowed in state fatal"));
        // SAFETY: c is live and not used afterwards.
        unsafe { free_instance::<FallingMass>(c) };
    }

    #[test]
    fn percent_reaches_a_printf_logger_verbatim_and_hash_is_escaped() {
        let c = new_instance(c"shell-printf");
        // SAFETY: c is a live component of FallingMass.
        let status = unsafe {
            with::<FallingMass>(c, "fmi2Test", |i| {
                i.set_debug_logging(true, Some(&[Some("log%s%n#1#")]))
            })
        };
        assert_eq!(status, Status::Error.raw());
        let m = messages("shell-printf");
        assert!(
            m.last()
                .unwrap()
                .1
                .contains("unknown log category \"log%s%n##1##\""),
            "{m:?}"
        );
        // SAFETY: c is live and not used afterwards.
        unsafe { free_instance::<FallingMass>(c) };
    }

    #[test]
    fn instantiate_refusals_return_null_and_log() {
        let cb = callbacks();
        // SAFETY: valid C strings and callbacks throughout.
        unsafe {
            let c =
                instantiate::<FallingMass>(c"shell-guid".as_ptr(), 1, c"{nope}".as_ptr(), &cb, 0);
            assert!(c.is_null());
            assert!(messages("shell-guid")
                .last()
                .unwrap()
                .1
                .contains("does not match"));
            let c = instantiate::<FallingMass>(c"shell-me".as_ptr(), 0, c"{nope}".as_ptr(), &cb, 0);
            assert!(c.is_null());
            assert!(messages("shell-me")
                .last()
                .unwrap()
                .1
                .contains("Co-Simulation"));
            let guid = CString::new(FallingMass::GUID).unwrap();
            // without callbacks the instance works, it just cannot log
            let c =
                instantiate::<FallingMass>(c"x".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), 0);
            assert!(!c.is_null());
            assert_eq!(
                with::<FallingMass>(c, "fmi2Reset", |i| i.reset()),
                Status::Ok.raw()
            );
            free_instance::<FallingMass>(c);
        }
    }

    #[test]
    fn null_component_and_arrays() {
        // SAFETY: a NULL component is refused before anything is dereferenced.
        let s = unsafe { with::<FallingMass>(std::ptr::null_mut(), "fmi2Reset", |i| i.reset()) };
        assert_eq!(s, Status::Error.raw());
        // SAFETY: NULL is ignored.
        unsafe { free_instance::<FallingMass>(std::ptr::null_mut()) };
        // SAFETY: NULL pointers with and without elements, and a valid array.
        unsafe {
            assert!(slice::<u32>(std::ptr::null(), 0).is_some());
            assert!(slice::<u32>(std::ptr::null(), 3).is_none());
            let x = [1u32, 2];
            assert_eq!(slice(x.as_ptr(), 2), Some(&x[..]));
            assert!(
                slice(x.as_ptr(), usize::MAX).is_none(),
                "an absurd count is refused"
            );
        }
        assert_eq!(handle_of(state_of(0x1234)), 0x1234);
        assert!(state_of(0).is_null());
    }

    #[test]
    fn event_info_and_step_flags_reach_the_c_structs() {
        use crate::test_models::MeBall;
        let cb = callbacks();
        let guid = CString::new(MeBall::GUID).unwrap();
        // SAFETY: valid C strings and callbacks; c is a live component of MeBall until freed;
        // the struct and flag pointers point to live locals.
        unsafe {
            let c = instantiate::<MeBall>(c"shell-me".as_ptr(), 0, guid.as_ptr(), &cb, 0);
            assert!(!c.is_null());
            let run =
                |f: &dyn Fn(&mut Instance<MeBall>) -> Status| with::<MeBall>(c, "fmi2Test", f);
            assert_eq!(run(&|i| i.enter_initialization_mode()), 0);
            assert_eq!(run(&|i| i.exit_initialization_mode()), 0);
            assert_eq!(
                run(&|i| new_discrete_states(i, std::ptr::null_mut())),
                Status::Error.raw()
            );
            let junk = sys::fmi2EventInfo {
                newDiscreteStatesNeeded: 7,
                terminateSimulation: 7,
                nominalsOfContinuousStatesChanged: 7,
                valuesOfContinuousStatesChanged: 7,
                nextEventTimeDefined: 7,
                nextEventTime: 7.0,
            };
            let mut info = junk;
            let p: *mut sys::fmi2EventInfo = &mut info;
            assert_eq!(run(&|i| new_discrete_states(i, p)), 0);
            assert_eq!(
                [
                    info.newDiscreteStatesNeeded,
                    info.terminateSimulation,
                    info.nominalsOfContinuousStatesChanged,
                    info.valuesOfContinuousStatesChanged,
                    info.nextEventTimeDefined
                ],
                [0; 5]
            );
            assert_eq!(info.nextEventTime, 0.0);
            assert_eq!(run(&|i| i.enter_continuous_time_mode()), 0);
            // completed step: both flags written as fmi2False
            let (mut enter, mut terminate) = (7, 7);
            let (pe, pt): (*mut i32, *mut i32) = (&mut enter, &mut terminate);
            assert_eq!(run(&|i| completed_integrator_step(i, 1, pe, pt)), 0);
            assert_eq!((enter, terminate), (0, 0));
            // refused (NULL flag): the other flag is not written
            let mut enter = 7;
            let pe: *mut i32 = &mut enter;
            assert_eq!(
                run(&|i| completed_integrator_step(i, 1, pe, std::ptr::null_mut())),
                Status::Error.raw()
            );
            assert_eq!(enter, 7);
            // below the ground: the event moves the states, which the C struct says
            assert_eq!(run(&|i| i.set_continuous_states(Some(&[-0.1, -3.0]))), 0);
            assert_eq!(run(&|i| i.enter_event_mode()), 0);
            let mut info = junk;
            let p: *mut sys::fmi2EventInfo = &mut info;
            assert_eq!(run(&|i| new_discrete_states(i, p)), 0);
            assert_eq!(info.valuesOfContinuousStatesChanged, 1);
            assert_eq!(info.newDiscreteStatesNeeded, 0);
            // refused in the wrong state: the struct is not written
            assert_eq!(run(&|i| i.enter_continuous_time_mode()), 0);
            let mut info = junk;
            let p: *mut sys::fmi2EventInfo = &mut info;
            assert_eq!(run(&|i| new_discrete_states(i, p)), Status::Error.raw());
            assert_eq!(info.newDiscreteStatesNeeded, 7);
            assert!(messages("shell-me")
                .last()
                .unwrap()
                .1
                .contains("fmi2NewDiscreteStates: not allowed in state continuousTimeMode"));
            free_instance::<MeBall>(c);
        }
    }

    #[test]
    fn c_message_escapes_format_directives() {
        assert_eq!(c_message("50% of #1\0x").as_bytes(), b"50%% of ##1x");
    }
}
