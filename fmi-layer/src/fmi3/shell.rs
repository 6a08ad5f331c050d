//! The thin `extern "C"` shell of FMI 3.0: `export_fmi3!(Model)` expands every FMI 3.0
//! function under its standard name, each a one-line call of a helper below, which converts
//! the C arguments (pointers to `Option`s of slices and strings, through `crate::ffi`) and
//! calls the safe `Instance` API under `catch_unwind` (a panic never crosses the C boundary:
//! it returns `fmi3Fatal`, logs the panic and leaves the instance in state fatal). The
//! functions of what this FMU does not provide (Scheduled Execution, clocks, configuration
//! mode, the value types it has no variables of) are exported too, as the standard requires,
//! and refuse with a logged message.

use std::ffi::CString;
use std::panic::catch_unwind;

pub use super::c_types as sys;
use super::functions::StepResult;
use super::state::{Call, Fmi3};
use super::Instance;
use crate::ffi;
pub use crate::ffi::{c_str, c_str_list, c_text, handle_of, slice, slice_mut, state_of, Component};
use crate::instance::{EventInfo, StepOptions};
use crate::interface::Interface;
use crate::logging::LogSink;
use crate::model::Model;
use crate::status::Status;

/// `fmi3GetVersion`.
pub const VERSION: &std::ffi::CStr = c"3.0";

/// The master's `fmi3LogMessageCallback` with its instance environment.
struct CLogger {
    logger: unsafe extern "C" fn(
        sys::fmi3InstanceEnvironment,
        sys::fmi3Status,
        sys::fmi3String,
        sys::fmi3String,
    ),
    environment: sys::fmi3InstanceEnvironment,
}

// SAFETY: `environment` is an opaque pointer of the master that this library never
// dereferences; it is only handed back to the master's callback, which the standard lets the
// FMU call from the thread that calls the instance.
unsafe impl Send for CLogger {}

impl LogSink for CLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let (category, message): (CString, CString) = (c_text(category), c_text(message));
        // SAFETY: `logger` is the non-NULL callback the master passed at instantiation, called
        // with its environment; both strings are valid NUL-terminated C strings for the call
        // (FMI 3.0 messages are plain text, not format strings).
        unsafe {
            (self.logger)(
                self.environment,
                status.raw(),
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

fn sink(
    environment: sys::fmi3InstanceEnvironment,
    logger: sys::fmi3LogMessageCallback,
) -> Option<Box<dyn LogSink>> {
    logger.map(|logger| {
        Box::new(CLogger {
            logger,
            environment,
        }) as Box<dyn LogSink>
    })
}

/// `fmi3InstantiateModelExchange` / `fmi3InstantiateCoSimulation`: a new instance, or NULL
/// (with a logged message where a logger exists).
///
/// # Safety
/// The strings are NULL or NUL-terminated.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    interface: Interface,
    instance_name: sys::fmi3String,
    token: sys::fmi3String,
    logging_on: bool,
    options: StepOptions,
    n_required_intermediate: usize,
    environment: sys::fmi3InstanceEnvironment,
    logger: sys::fmi3LogMessageCallback,
) -> sys::fmi3Instance {
    let made = catch_unwind(|| {
        // SAFETY: NULL or NUL-terminated strings (caller).
        let (name, token) = unsafe { (c_str(instance_name), c_str(token)) };
        let instance = Instance::<M>::instantiate(
            interface,
            name.as_deref(),
            token.as_deref(),
            sink(environment, logger),
            logging_on,
            options,
            n_required_intermediate,
        )?;
        Some(Component::into_raw(instance))
    });
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateScheduledExecution`: always NULL, with the reason logged.
///
/// # Safety
/// As for [`instantiate`].
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_name: sys::fmi3String,
    environment: sys::fmi3InstanceEnvironment,
    logger: sys::fmi3LogMessageCallback,
) -> sys::fmi3Instance {
    let _ = catch_unwind(|| {
        // SAFETY: NULL or NUL-terminated (caller).
        let name = unsafe { c_str(instance_name) };
        Instance::<M>::refuse_scheduled_execution(
            sink(environment, logger),
            name.as_deref().unwrap_or(""),
        );
    });
    std::ptr::null_mut()
}

/// Run `f` on the instance behind `c` (NULL is `fmi3Error`).
///
/// # Safety
/// `c` is NULL or an instance of this library for `M`, not yet freed.
pub unsafe fn with<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> sys::fmi3Status {
    // SAFETY: forwarded (caller).
    unsafe { ffi::with::<M, Fmi3>(c, function, f) }.raw()
}

/// `fmi3FreeInstance` (NULL is ignored).
///
/// # Safety
/// As for [`with`]; `c` is not used again.
pub unsafe fn free_instance<M: Model>(c: sys::fmi3Instance) {
    // SAFETY: forwarded (caller).
    unsafe { ffi::free::<M, Fmi3>(c, Call::FreeInstance) }
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// `categories` is NULL or `n` NULL-or-NUL-terminated strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys::fmi3Instance,
    on: bool,
    n: usize,
    categories: *const sys::fmi3String,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller).
    unsafe {
        with::<M>(c, "fmi3SetDebugLogging", |i| {
            let list =
                slice(categories, n).map(|l| l.iter().map(|&s| c_str(s)).collect::<Vec<_>>());
            let names: Option<Vec<Option<&str>>> = list
                .as_ref()
                .map(|l| l.iter().map(|s| s.as_deref()).collect());
            i.set_debug_logging(on, names.as_deref())
        })
    }
}

/// Typed get: `nValues` must equal `nValueReferences` (all variables are scalars).
///
/// # Safety
/// `vr` has `nvr` elements and `values` `nv` writable ones (each NULL only if its count is 0).
pub unsafe fn get<M: Model, T>(
    c: sys::fmi3Instance,
    function: &str,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    nv: usize,
    f: impl FnOnce(&mut Instance<M>, Option<&[u32]>, Option<&mut [T]>) -> Status,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller).
    unsafe { with::<M>(c, function, |i| f(i, slice(vr, nvr), slice_mut(values, nv))) }
}

/// Typed set, as [`get`].
///
/// # Safety
/// `vr` has `nvr` elements and `values` `nv` (each NULL only if its count is 0).
pub unsafe fn set<M: Model, T>(
    c: sys::fmi3Instance,
    function: &str,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    nv: usize,
    f: impl FnOnce(&mut Instance<M>, Option<&[u32]>, Option<&[T]>) -> Status,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller).
    unsafe { with::<M>(c, function, |i| f(i, slice(vr, nvr), slice(values, nv))) }
}

/// Get or set of a type without variables in this FMU: only `nvr = 0` succeeds.
///
/// # Safety
/// `vr` has `nvr` elements (NULL only if `nvr` is 0).
pub unsafe fn absent<M: Model>(
    c: sys::fmi3Instance,
    call: Call,
    type_name: &str,
    vr: *const u32,
    nvr: usize,
    values_present: bool,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller).
    unsafe {
        with::<M>(c, call.name(), |i| {
            i.absent_type(call, type_name, slice(vr, nvr), values_present)
        })
    }
}

/// A C `bool*` output written only on success.
///
/// # Safety
/// `p` is NULL or writable.
unsafe fn put<T: Copy>(p: *mut T, value: T) {
    // SAFETY: NULL or writable (caller).
    if let Some(p) = unsafe { p.as_mut() } {
        *p = value;
    }
}

/// `fmi3DoStep`.
///
/// # Safety
/// The four output pointers are NULL or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: sys::fmi3Instance,
    t: f64,
    h: f64,
    no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> sys::fmi3Status {
    let present = !(event_handling_needed.is_null()
        || terminate_simulation.is_null()
        || early_return.is_null()
        || last_successful_time.is_null());
    // SAFETY: as documented (caller); the outputs are written inside the guard.
    unsafe {
        with::<M>(c, "fmi3DoStep", |i| {
            let mut out = StepResult::default();
            let status = i.do_step(t, h, no_set_prior, present.then_some(&mut out));
            if status == Status::Ok {
                // all four are non-NULL here (checked by the instance) and writable (caller)
                put(event_handling_needed, out.event_handling_needed);
                put(terminate_simulation, out.terminate_simulation);
                put(early_return, out.early_return);
                put(last_successful_time, out.last_successful_time);
            }
            status
        })
    }
}

/// `fmi3UpdateDiscreteStates`.
///
/// # Safety
/// The six output pointers are NULL or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: sys::fmi3Instance,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> sys::fmi3Status {
    let present = ![
        discrete_states_need_update,
        terminate_simulation,
        nominals_changed,
        values_changed,
        next_event_time_defined,
    ]
    .iter()
    .any(|p| p.is_null())
        && !next_event_time.is_null();
    // SAFETY: as documented (caller); the outputs are written inside the guard.
    unsafe {
        with::<M>(c, "fmi3UpdateDiscreteStates", |i| {
            let mut info = EventInfo::default();
            let status = i.update_discrete_states(present.then_some(&mut info));
            if status == Status::Ok {
                // non-NULL (checked) and writable (caller)
                put(discrete_states_need_update, info.new_discrete_states_needed);
                put(terminate_simulation, info.terminate_simulation);
                put(nominals_changed, info.nominals_of_continuous_states_changed);
                put(values_changed, info.values_of_continuous_states_changed);
                put(next_event_time_defined, info.next_event_time_defined);
                put(next_event_time, info.next_event_time);
            }
            status
        })
    }
}

/// `fmi3CompletedIntegratorStep`.
///
/// # Safety
/// The two output pointers are NULL or writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi3Instance,
    no_set_prior: bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller); the outputs are written inside the guard.
    unsafe {
        with::<M>(c, "fmi3CompletedIntegratorStep", |i| {
            let (mut enter, mut terminate) = (false, false);
            let status = i.completed_integrator_step(
                no_set_prior,
                (!enter_event_mode.is_null()).then_some(&mut enter),
                (!terminate_simulation.is_null()).then_some(&mut terminate),
            );
            if status == Status::Ok {
                // NULL or writable (caller)
                put(enter_event_mode, enter);
                put(terminate_simulation, terminate);
            }
            status
        })
    }
}

/// `fmi3GetVariableDependencies`: the arrays are filled only on success. Nothing is
/// allocated or sliced from the caller's `n` before the instance has checked it against the
/// variable's own number of dependencies (inside the guard).
///
/// # Safety
/// Each array is NULL or has `n` writable elements.
pub unsafe fn get_variable_dependencies<M: Model>(
    c: sys::fmi3Instance,
    dependent: u32,
    element_indices_of_dependent: *mut usize,
    independents: *mut u32,
    element_indices_of_independents: *mut usize,
    kinds: *mut sys::fmi3DependencyKind,
    n: usize,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller).
    unsafe {
        with::<M>(c, "fmi3GetVariableDependencies", |i| {
            let present = !(element_indices_of_dependent.is_null()
                || independents.is_null()
                || element_indices_of_independents.is_null()
                || kinds.is_null());
            i.get_variable_dependencies(dependent, n, present, |out| {
                // SAFETY: `out.len()` is the caller's `n` (checked by the instance) and the four
                // arrays are non-NULL with that many writable elements (checked, caller).
                let (di, ind, ii, k) = (
                    slice_mut(element_indices_of_dependent, out.len()),
                    slice_mut(independents, out.len()),
                    slice_mut(element_indices_of_independents, out.len()),
                    slice_mut(kinds, out.len()),
                );
                if let (Some(di), Some(ind), Some(ii), Some(k)) = (di, ind, ii, k) {
                    for (j, d) in out.iter().enumerate() {
                        di[j] = 0;
                        ind[j] = d.independent;
                        ii[j] = 0;
                        k[j] = d.kind;
                    }
                }
            })
        })
    }
}

/// A handle behind an `fmi3FMUState*` as the instance sees it: `None` for a NULL pointer.
///
/// # Safety
/// `p` is NULL or points to a readable and writable `fmi3FMUState`.
pub unsafe fn with_state_ptr<M: Model>(
    c: sys::fmi3Instance,
    function: &str,
    p: *mut sys::fmi3FMUState,
    f: impl FnOnce(&mut Instance<M>, Option<&mut crate::FmuStateHandle>) -> Status,
) -> sys::fmi3Status {
    // SAFETY: as documented (caller); the pointer is read and written inside the guard.
    unsafe {
        with::<M>(c, function, |i| {
            let mut handle = p.as_ref().map(|s| handle_of(*s));
            let status = f(i, handle.as_mut());
            if let (Some(h), Some(p)) = (handle, p.as_mut()) {
                *p = state_of(h);
            }
            status
        })
    }
}

/// Expand the FMI 3.0 C API (common, Co-Simulation, Model Exchange and the refusing Scheduled
/// Execution functions) for a model type. Use once per cdylib, beside `export_fmi2!`:
/// `export_fmi3!(crate::model::TramcarBrake);`
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__export_fmi3_inner!($model);
    };
}

/// The expansion of [`export_fmi3!`] (one `#[no_mangle]` function per FMI 3.0 function).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3_inner {
    ($model:ty) => {
        /// FMI 3.0 `fmi3GetVersion`.
        #[no_mangle]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi3::shell::VERSION.as_ptr()
        }

        /// FMI 3.0 `fmi3SetDebugLogging`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetDebugLogging(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            logging_on: bool,
            n_categories: usize,
            categories: *const $crate::fmi3::shell::sys::fmi3String,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::set_debug_logging::<$model>(
                    c,
                    logging_on,
                    n_categories,
                    categories,
                )
            }
        }

        /// FMI 3.0 `fmi3InstantiateModelExchange`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            instance_name: $crate::fmi3::shell::sys::fmi3String,
            instantiation_token: $crate::fmi3::shell::sys::fmi3String,
            _resource_path: $crate::fmi3::shell::sys::fmi3String,
            _visible: bool,
            logging_on: bool,
            instance_environment: $crate::fmi3::shell::sys::fmi3InstanceEnvironment,
            log_message: $crate::fmi3::shell::sys::fmi3LogMessageCallback,
        ) -> $crate::fmi3::shell::sys::fmi3Instance {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::instantiate::<$model>(
                    $crate::Interface::ModelExchange,
                    instance_name,
                    instantiation_token,
                    logging_on,
                    ::std::default::Default::default(),
                    0,
                    instance_environment,
                    log_message,
                )
            }
        }

        /// FMI 3.0 `fmi3InstantiateCoSimulation`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            instance_name: $crate::fmi3::shell::sys::fmi3String,
            instantiation_token: $crate::fmi3::shell::sys::fmi3String,
            _resource_path: $crate::fmi3::shell::sys::fmi3String,
            _visible: bool,
            logging_on: bool,
            event_mode_used: bool,
            early_return_allowed: bool,
            _required_intermediate_variables: *const u32,
            n_required_intermediate_variables: usize,
            instance_environment: $crate::fmi3::shell::sys::fmi3InstanceEnvironment,
            log_message: $crate::fmi3::shell::sys::fmi3LogMessageCallback,
            _intermediate_update: $crate::fmi3::shell::sys::fmi3IntermediateUpdateCallback,
        ) -> $crate::fmi3::shell::sys::fmi3Instance {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::instantiate::<$model>(
                    $crate::Interface::CoSimulation,
                    instance_name,
                    instantiation_token,
                    logging_on,
                    $crate::instance::StepOptions {
                        event_mode_used,
                        early_return_allowed,
                    },
                    n_required_intermediate_variables,
                    instance_environment,
                    log_message,
                )
            }
        }

        /// FMI 3.0 `fmi3InstantiateScheduledExecution`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            instance_name: $crate::fmi3::shell::sys::fmi3String,
            _instantiation_token: $crate::fmi3::shell::sys::fmi3String,
            _resource_path: $crate::fmi3::shell::sys::fmi3String,
            _visible: bool,
            _logging_on: bool,
            instance_environment: $crate::fmi3::shell::sys::fmi3InstanceEnvironment,
            log_message: $crate::fmi3::shell::sys::fmi3LogMessageCallback,
            _clock_update: $crate::fmi3::shell::sys::fmi3ClockUpdateCallback,
            _lock_preemption: $crate::fmi3::shell::sys::fmi3LockPreemptionCallback,
            _unlock_preemption: $crate::fmi3::shell::sys::fmi3UnlockPreemptionCallback,
        ) -> $crate::fmi3::shell::sys::fmi3Instance {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::instantiate_scheduled_execution::<$model>(
                    instance_name,
                    instance_environment,
                    log_message,
                )
            }
        }

        /// FMI 3.0 `fmi3FreeInstance`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeInstance(c: $crate::fmi3::shell::sys::fmi3Instance) {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe { $crate::fmi3::shell::free_instance::<$model>(c) }
        }

        /// FMI 3.0 `fmi3EnterInitializationMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            tolerance_defined: bool,
            tolerance: f64,
            start_time: f64,
            stop_time_defined: bool,
            stop_time: f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EnterInitializationMode", |i| {
                    i.enter_initialization_mode(
                        tolerance_defined.then_some(tolerance),
                        start_time,
                        stop_time_defined.then_some(stop_time),
                    )
                })
            }
        }

        /// FMI 3.0 `fmi3ExitInitializationMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3ExitInitializationMode", |i| {
                    i.exit_initialization_mode()
                })
            }
        }

        /// FMI 3.0 `fmi3EnterEventMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterEventMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EnterEventMode", |i| {
                    i.enter_event_mode()
                })
            }
        }

        /// FMI 3.0 `fmi3Terminate`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Terminate(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe { $crate::fmi3::shell::with::<$model>(c, "fmi3Terminate", |i| i.terminate()) }
        }

        /// FMI 3.0 `fmi3Reset`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Reset(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe { $crate::fmi3::shell::with::<$model>(c, "fmi3Reset", |i| i.reset()) }
        }

        /// FMI 3.0 `fmi3GetFloat64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFloat64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut f64,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::get::<$model, f64>(
                    c,
                    "fmi3GetFloat64",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.get_float64(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3SetFloat64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFloat64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const f64,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::set::<$model, f64>(
                    c,
                    "fmi3SetFloat64",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.set_float64(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3GetInt32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut i32,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::get::<$model, i32>(
                    c,
                    "fmi3GetInt32",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.get_int32(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3SetInt32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const i32,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::set::<$model, i32>(
                    c,
                    "fmi3SetInt32",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.set_int32(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3GetBoolean`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetBoolean(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut bool,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::get::<$model, bool>(
                    c,
                    "fmi3GetBoolean",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.get_boolean(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3SetBoolean`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetBoolean(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const bool,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::set::<$model, bool>(
                    c,
                    "fmi3SetBoolean",
                    value_references,
                    n_value_references,
                    values,
                    n_values,
                    |i, vr, v| i.set_boolean(vr, v),
                )
            }
        }

        /// FMI 3.0 `fmi3GetFloat32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFloat32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut f32,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetFloat32,
                    "Float32",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetFloat32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFloat32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const f32,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetFloat32,
                    "Float32",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetInt8`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt8(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut i8,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetInt8,
                    "Int8",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetInt8`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt8(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const i8,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetInt8,
                    "Int8",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetUInt8`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetUInt8(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut u8,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetUInt8,
                    "UInt8",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetUInt8`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetUInt8(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const u8,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetUInt8,
                    "UInt8",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetInt16`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt16(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut i16,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetInt16,
                    "Int16",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetInt16`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt16(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const i16,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetInt16,
                    "Int16",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetUInt16`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetUInt16(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut u16,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetUInt16,
                    "UInt16",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetUInt16`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetUInt16(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const u16,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetUInt16,
                    "UInt16",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetUInt32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetUInt32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut u32,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetUInt32,
                    "UInt32",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetUInt32`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetUInt32(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const u32,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetUInt32,
                    "UInt32",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetInt64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut i64,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetInt64,
                    "Int64",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetInt64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const i64,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetInt64,
                    "Int64",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetUInt64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetUInt64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut u64,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetUInt64,
                    "UInt64",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetUInt64`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetUInt64(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const u64,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetUInt64,
                    "UInt64",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetString`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetString(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut $crate::fmi3::shell::sys::fmi3String,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetString,
                    "String",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetString`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetString(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const $crate::fmi3::shell::sys::fmi3String,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetString,
                    "String",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetBinary`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetBinary(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            _value_sizes: *mut usize,
            values: *mut $crate::fmi3::shell::sys::fmi3Binary,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetBinary,
                    "Binary",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetBinary`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetBinary(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            _value_sizes: *const usize,
            values: *const $crate::fmi3::shell::sys::fmi3Binary,
            _n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetBinary,
                    "Binary",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetClock`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetClock(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *mut bool,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetClock,
                    "Clock",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetClock`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetClock(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            values: *const bool,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetClock,
                    "Clock",
                    value_references,
                    n_value_references,
                    !values.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetIntervalDecimal`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *mut f64,
            _qualifiers: *mut u32,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetIntervalDecimal,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetIntervalFraction`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetIntervalFraction(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *mut u64,
            _resolutions: *mut u64,
            _qualifiers: *mut u32,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetIntervalFraction,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetShiftDecimal`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *mut f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetShiftDecimal,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetShiftFraction`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetShiftFraction(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *mut u64,
            _resolutions: *mut u64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::GetShiftFraction,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetIntervalDecimal`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetIntervalDecimal(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *const f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetIntervalDecimal,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetIntervalFraction`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetIntervalFraction(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *const u64,
            _resolutions: *const u64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetIntervalFraction,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetShiftDecimal`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetShiftDecimal(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *const f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetShiftDecimal,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3SetShiftFraction`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetShiftFraction(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            intervals: *const u64,
            _resolutions: *const u64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::absent::<$model>(
                    c,
                    $crate::fmi3::Call::SetShiftFraction,
                    "Clock",
                    value_references,
                    n_value_references,
                    !intervals.is_null(),
                )
            }
        }

        /// FMI 3.0 `fmi3GetNumberOfVariableDependencies`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_reference: u32,
            n_dependencies: *mut usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetNumberOfVariableDependencies", |i| {
                    i.get_number_of_variable_dependencies(value_reference, n_dependencies.as_mut())
                })
            }
        }

        /// FMI 3.0 `fmi3GetVariableDependencies`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetVariableDependencies(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            dependent: u32,
            element_indices_of_dependent: *mut usize,
            independents: *mut u32,
            element_indices_of_independents: *mut usize,
            dependency_kinds: *mut $crate::fmi3::shell::sys::fmi3DependencyKind,
            n_dependencies: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::get_variable_dependencies::<$model>(
                    c,
                    dependent,
                    element_indices_of_dependent,
                    independents,
                    element_indices_of_independents,
                    dependency_kinds,
                    n_dependencies,
                )
            }
        }

        /// FMI 3.0 `fmi3GetFMUState`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFMUState(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            fmu_state: *mut $crate::fmi3::shell::sys::fmi3FMUState,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with_state_ptr::<$model>(
                    c,
                    "fmi3GetFMUState",
                    fmu_state,
                    |i, h| i.get_fmu_state(h),
                )
            }
        }

        /// FMI 3.0 `fmi3SetFMUState`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFMUState(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            fmu_state: $crate::fmi3::shell::sys::fmi3FMUState,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3SetFMUState", |i| {
                    i.set_fmu_state($crate::fmi3::shell::handle_of(fmu_state))
                })
            }
        }

        /// FMI 3.0 `fmi3FreeFMUState`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeFMUState(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            fmu_state: *mut $crate::fmi3::shell::sys::fmi3FMUState,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with_state_ptr::<$model>(
                    c,
                    "fmi3FreeFMUState",
                    fmu_state,
                    |i, h| i.free_fmu_state(h),
                )
            }
        }

        /// FMI 3.0 `fmi3SerializedFMUStateSize`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            fmu_state: $crate::fmi3::shell::sys::fmi3FMUState,
            size: *mut usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3SerializedFMUStateSize", |i| {
                    i.serialized_fmu_state_size(
                        $crate::fmi3::shell::handle_of(fmu_state),
                        size.as_mut(),
                    )
                })
            }
        }

        /// FMI 3.0 `fmi3SerializeFMUState`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializeFMUState(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            fmu_state: $crate::fmi3::shell::sys::fmi3FMUState,
            serialized_state: *mut u8,
            size: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3SerializeFMUState", |i| {
                    i.serialize_fmu_state(
                        $crate::fmi3::shell::handle_of(fmu_state),
                        $crate::ffi::slice_mut(serialized_state, size),
                    )
                })
            }
        }

        /// FMI 3.0 `fmi3DeserializeFMUState`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            serialized_state: *const u8,
            size: usize,
            fmu_state: *mut $crate::fmi3::shell::sys::fmi3FMUState,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with_state_ptr::<$model>(
                    c,
                    "fmi3DeserializeFMUState",
                    fmu_state,
                    |i, h| i.deserialize_fmu_state($crate::ffi::slice(serialized_state, size), h),
                )
            }
        }

        /// FMI 3.0 `fmi3GetDirectionalDerivative`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            _unknowns: *const u32,
            _n_unknowns: usize,
            _knowns: *const u32,
            _n_knowns: usize,
            _seed: *const f64,
            _n_seed: usize,
            _sensitivity: *mut f64,
            _n_sensitivity: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetDirectionalDerivative", |i| {
                    i.get_directional_derivative()
                })
            }
        }

        /// FMI 3.0 `fmi3GetAdjointDerivative`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetAdjointDerivative(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            _unknowns: *const u32,
            _n_unknowns: usize,
            _knowns: *const u32,
            _n_knowns: usize,
            _seed: *const f64,
            _n_seed: usize,
            _sensitivity: *mut f64,
            _n_sensitivity: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetAdjointDerivative", |i| {
                    i.get_adjoint_derivative()
                })
            }
        }

        /// FMI 3.0 `fmi3EnterConfigurationMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterConfigurationMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EnterConfigurationMode", |i| {
                    i.enter_configuration_mode()
                })
            }
        }

        /// FMI 3.0 `fmi3ExitConfigurationMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3ExitConfigurationMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3ExitConfigurationMode", |i| {
                    i.exit_configuration_mode()
                })
            }
        }

        /// FMI 3.0 `fmi3EvaluateDiscreteStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EvaluateDiscreteStates", |i| {
                    i.evaluate_discrete_states()
                })
            }
        }

        /// FMI 3.0 `fmi3UpdateDiscreteStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            discrete_states_need_update: *mut bool,
            terminate_simulation: *mut bool,
            nominals_of_continuous_states_changed: *mut bool,
            values_of_continuous_states_changed: *mut bool,
            next_event_time_defined: *mut bool,
            next_event_time: *mut f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::update_discrete_states::<$model>(
                    c,
                    discrete_states_need_update,
                    terminate_simulation,
                    nominals_of_continuous_states_changed,
                    values_of_continuous_states_changed,
                    next_event_time_defined,
                    next_event_time,
                )
            }
        }

        /// FMI 3.0 `fmi3EnterContinuousTimeMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EnterContinuousTimeMode", |i| {
                    i.enter_continuous_time_mode()
                })
            }
        }

        /// FMI 3.0 `fmi3CompletedIntegratorStep`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            no_set_fmu_state_prior_to_current_point: bool,
            enter_event_mode: *mut bool,
            terminate_simulation: *mut bool,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::completed_integrator_step::<$model>(
                    c,
                    no_set_fmu_state_prior_to_current_point,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }

        /// FMI 3.0 `fmi3SetTime`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetTime(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            time: f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe { $crate::fmi3::shell::with::<$model>(c, "fmi3SetTime", |i| i.set_time(time)) }
        }

        /// FMI 3.0 `fmi3SetContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetContinuousStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            continuous_states: *const f64,
            n_continuous_states: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3SetContinuousStates", |i| {
                    i.set_continuous_states($crate::ffi::slice(
                        continuous_states,
                        n_continuous_states,
                    ))
                })
            }
        }

        /// FMI 3.0 `fmi3GetContinuousStateDerivatives`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            derivatives: *mut f64,
            n_continuous_states: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetContinuousStateDerivatives", |i| {
                    i.get_continuous_state_derivatives($crate::ffi::slice_mut(
                        derivatives,
                        n_continuous_states,
                    ))
                })
            }
        }

        /// FMI 3.0 `fmi3GetEventIndicators`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetEventIndicators(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            event_indicators: *mut f64,
            n_event_indicators: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetEventIndicators", |i| {
                    i.get_event_indicators($crate::ffi::slice_mut(
                        event_indicators,
                        n_event_indicators,
                    ))
                })
            }
        }

        /// FMI 3.0 `fmi3GetContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetContinuousStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            continuous_states: *mut f64,
            n_continuous_states: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetContinuousStates", |i| {
                    i.get_continuous_states($crate::ffi::slice_mut(
                        continuous_states,
                        n_continuous_states,
                    ))
                })
            }
        }

        /// FMI 3.0 `fmi3GetNominalsOfContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            nominals: *mut f64,
            n_continuous_states: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetNominalsOfContinuousStates", |i| {
                    i.get_nominals_of_continuous_states($crate::ffi::slice_mut(
                        nominals,
                        n_continuous_states,
                    ))
                })
            }
        }

        /// FMI 3.0 `fmi3GetNumberOfEventIndicators`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            n_event_indicators: *mut usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetNumberOfEventIndicators", |i| {
                    i.get_number_of_event_indicators(n_event_indicators.as_mut())
                })
            }
        }

        /// FMI 3.0 `fmi3GetNumberOfContinuousStates`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            n_continuous_states: *mut usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetNumberOfContinuousStates", |i| {
                    i.get_number_of_continuous_states(n_continuous_states.as_mut())
                })
            }
        }

        /// FMI 3.0 `fmi3EnterStepMode`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterStepMode(
            c: $crate::fmi3::shell::sys::fmi3Instance,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3EnterStepMode", |i| i.enter_step_mode())
            }
        }

        /// FMI 3.0 `fmi3GetOutputDerivatives`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetOutputDerivatives(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            value_references: *const u32,
            n_value_references: usize,
            orders: *const i32,
            values: *mut f64,
            n_values: usize,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3GetOutputDerivatives", |i| {
                    i.get_output_derivatives(
                        $crate::ffi::slice(value_references, n_value_references),
                        $crate::ffi::slice(orders, n_value_references),
                        $crate::ffi::slice_mut(values, n_values),
                    )
                })
            }
        }

        /// FMI 3.0 `fmi3DoStep`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DoStep(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            current_communication_point: f64,
            communication_step_size: f64,
            no_set_fmu_state_prior_to_current_point: bool,
            event_handling_needed: *mut bool,
            terminate_simulation: *mut bool,
            early_return: *mut bool,
            last_successful_time: *mut f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                    event_handling_needed,
                    terminate_simulation,
                    early_return,
                    last_successful_time,
                )
            }
        }

        /// FMI 3.0 `fmi3ActivateModelPartition`.
        /// # Safety
        /// Arguments as the FMI 3.0 standard requires.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3ActivateModelPartition(
            c: $crate::fmi3::shell::sys::fmi3Instance,
            clock_reference: u32,
            activation_time: f64,
        ) -> $crate::fmi3::shell::sys::fmi3Status {
            // SAFETY: the master passes arguments as the FMI 3.0 standard requires.
            unsafe {
                $crate::fmi3::shell::with::<$model>(c, "fmi3ActivateModelPartition", |i| {
                    i.activate_model_partition(clock_reference, activation_time)
                })
            }
        }
    };
}
