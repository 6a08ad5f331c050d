//! Status codes (`fmi2Status`, and FMI 3.0's `fmi3Status` with the same values) and the result
//! of the body of an FMI function: success and refusal are different types, so a body cannot
//! return an error status without the message that the layer logs for it.

/// `fmi2Status` / `fmi3Status` (the same codes in both standards).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The C value.
    pub const fn raw(self) -> u32 {
        self as u32
    }
}

/// What the body of an FMI function achieved when it did not refuse the call.
#[derive(Clone, Debug, PartialEq)]
pub enum Done {
    /// `Ok`.
    Ok,
    /// `Discard`: the call changed nothing and its result is not usable; the message says
    /// why (logged in category `logStatusWarning`).
    Discarded(String),
}

/// The result of the body of an FMI function: `Err` is a refusal, `Error` status with the
/// message logged in category `logStatusError` (the message names the function's subject:
/// variable, value, state).
pub type Outcome = Result<Done, String>;
