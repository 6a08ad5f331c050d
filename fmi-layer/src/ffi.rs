//! The C-boundary helpers both standards' shells use: the component behind an instance
//! handle, running a call under `catch_unwind` (a panic never crosses the C boundary), and
//! turning C pointers into `Option`s of strings and slices. Everything here is `unsafe` at the
//! edge and documented; the shells (`fmi2/shell.rs`, `fmi3/shell.rs`) call nothing else unsafe.

use std::borrow::Cow;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use crate::instance::{FmuStateHandle, Instance};
use crate::model::Model;
use crate::standard::Standard;
use crate::status::Status;

/// What an `fmi2Component` / `fmi3Instance` points to: the instance behind a mutex.
pub struct Component<M: Model, S: Standard> {
    instance: Mutex<Instance<M, S>>,
}

impl<M: Model, S: Standard> Component<M, S> {
    /// The C handle of a new instance (`Box::into_raw`; freed by [`free`]).
    pub fn into_raw(instance: Instance<M, S>) -> *mut c_void {
        let component = Box::new(Component {
            instance: Mutex::new(instance),
        });
        Box::into_raw(component).cast::<c_void>()
    }
}

/// A C string of `text` (NUL bytes dropped).
pub fn c_text(text: &str) -> CString {
    CString::new(text.replace('\0', "")).expect("NUL bytes removed")
}

/// The text of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        format!("panic: {s}")
    } else if let Some(s) = payload.downcast_ref::<String>() {
        format!("panic: {s}")
    } else {
        "panic".to_string()
    }
}

/// A C string argument; `None` for NULL, invalid UTF-8 replaced.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that lives for `'a`.
pub unsafe fn c_str<'a>(p: *const c_char) -> Option<Cow<'a, str>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL, and the caller guarantees a NUL-terminated string living for 'a.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy())
}

pub use crate::instance::MAX_ELEMENTS;

/// Is `n` elements of `T` a size a slice can have and a call can need? (A larger count is
/// garbage from the master and must not reach `from_raw_parts`.)
fn plausible<T>(n: usize) -> bool {
    n <= MAX_ELEMENTS
        && n.checked_mul(std::mem::size_of::<T>().max(1))
            .is_some_and(|bytes| bytes <= isize::MAX as usize)
}

/// An input array of `n` elements; `None` if `p` is NULL while `n > 0` (or `n` is absurd).
///
/// # Safety
/// If `p` is not NULL and `n > 0`, it points to `n` initialized, aligned elements that are
/// not written by anyone else during `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || !plausible::<T>(n) {
        None
    } else {
        // SAFETY: non-NULL, n > 0 and of a possible size; the caller guarantees n valid elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// An output array of `n` elements; `None` if `p` is NULL while `n > 0` (or `n` is absurd).
///
/// # Safety
/// If `p` is not NULL and `n > 0`, it points to `n` aligned elements, writable and not
/// accessed by anyone else during `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || !plausible::<T>(n) {
        None
    } else {
        // SAFETY: as for `slice`, and the caller guarantees exclusive access for 'a.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The list of category names of `SetDebugLogging` (`None` for the whole list if it is
/// NULL while `n > 0`, `None` for a NULL element).
///
/// # Safety
/// As for [`slice`], and every non-NULL element is a NUL-terminated string.
pub unsafe fn c_str_list<'a>(
    p: *const *const c_char,
    n: usize,
) -> Option<Vec<Option<Cow<'a, str>>>> {
    // SAFETY: forwarded to the caller's guarantees.
    let pointers = unsafe { slice(p, n) }?;
    // SAFETY: each element is NULL or a NUL-terminated string (caller).
    Some(pointers.iter().map(|&s| unsafe { c_str(s) }).collect())
}

/// An FMU state handle from an `fmi2FMUstate` / `fmi3FMUState` (never dereferenced: see
/// [`FmuStateHandle`]).
pub fn handle_of(state: *mut c_void) -> FmuStateHandle {
    state.addr()
}

/// The `fmi2FMUstate` / `fmi3FMUState` that carries `handle`.
pub fn state_of(handle: FmuStateHandle) -> *mut c_void {
    std::ptr::without_provenance_mut(handle)
}

/// Run `f` on the instance behind `c` under `catch_unwind`; NULL `c` is an error.
///
/// # Safety
/// `c` is NULL or a component returned by [`Component::into_raw`] for the same `M` and not yet freed.
pub unsafe fn with<M: Model, S: Standard>(
    c: *mut c_void,
    function: &str,
    f: impl FnOnce(&mut Instance<M, S>) -> Status,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a live component of this library for this model (caller); shared access only,
    // the instance itself is behind the mutex.
    let component = unsafe { &*c.cast::<Component<M, S>>() };
    // Everything from taking the lock on runs under the guard. A panic is caught inside the
    // lock, so the mutex is never poisoned by one; if it were, the instance is fatal anyway
    // and its state is still readable.
    catch_unwind(AssertUnwindSafe(|| {
        let mut instance = component
            .instance
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        match catch_unwind(AssertUnwindSafe(|| f(&mut instance))) {
            Ok(status) => status,
            Err(payload) => {
                let message = panic_message(payload.as_ref());
                catch_unwind(AssertUnwindSafe(|| instance.fatal(function, &message)))
                    .unwrap_or(Status::Fatal)
            }
        }
    }))
    .unwrap_or(Status::Fatal)
}

/// `FreeInstance`: drops the component (NULL is ignored).
///
/// # Safety
/// As for [`with`]; `c` must not be used again.
pub unsafe fn free<M: Model, S: Standard>(c: *mut c_void, call: S::Call) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a live component created by `Component::into_raw` (caller), not
        // used after this call.
        let component = unsafe { Box::from_raw(c.cast::<Component<M, S>>()) };
        let mut instance = component
            .instance
            .into_inner()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        instance.free(call);
    }));
}
