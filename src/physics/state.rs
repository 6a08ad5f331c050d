//! The continuous state vector of the arrest model: its length [`NS`] and one named index per
//! state (public for the Model-Exchange mapping).
//!
//! The right-hand side reads the first four states (five with friction fade), the event
//! functions the first six ([`DYNAMIC`]); the rest are the energy account's quadratures.

/// Number of continuous states.
pub const NS: usize = 11;
/// Car velocity v \[m/s\].
pub const VELOCITY: usize = 0;
/// Rope pay-out p from one roller \[m\].
pub const PAYOUT: usize = 1;
/// Pay-out speed w = dp/dt \[m/s\].
pub const PAYOUT_SPEED: usize = 2;
/// Rope stretch delta = x - p + e0 \[m\], integrated as a state of its own (delta' = v - w): it
/// is a small difference of two large numbers, and the rope force depends on it alone.
pub const STRETCH: usize = 3;
/// Plate temperature theta of one absorber \[K\].
pub const PLATE_TEMPERATURE: usize = 4;
/// Car position x \[m\].
pub const POSITION: usize = 5;
/// The states the right-hand side and the event functions read (`VELOCITY..=POSITION`).
pub const DYNAMIC: usize = 6;
/// Friction work of all absorbers \[J\].
pub const ABSORBER_WORK: usize = 6;
/// Work of the track resistance \[J\].
pub const TRACK_WORK: usize = 7;
/// Work of the external force \[J\].
pub const EXTERNAL_WORK: usize = 8;
/// Energy dissipated by the damping of all ropes \[J\].
pub const DAMPING_WORK: usize = 9;
/// Work of the neglected dl/dp terms \[J\].
pub const NEGLECTED_WORK: usize = 10;
