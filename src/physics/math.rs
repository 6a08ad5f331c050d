//! The transcendental functions the physics uses (sin, cos, exp, atan2), from the pure-Rust
//! `libm` crate instead of the platform's C math library. `f64::sin` and friends call the C
//! library of the target (glibc on Linux, msvcrt on Windows, libSystem on macOS), whose last bits
//! differ between platforms; with these the FMU's results are the same to the last bit on every
//! platform (`tests/python/test_platforms.py` checks the Windows binary under wine). Square
//! roots and the arithmetic are IEEE 754 exact everywhere and need no such care.

#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `atan2(y, x)`, the angle of the point (x, y).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
