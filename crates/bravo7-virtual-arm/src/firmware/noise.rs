//! Reading noise (off with [`super::FirmwareOptions::noise`] = false). Our assumptions, not published
//! figures: 16-bit absolute joint encoders, 0.01 mm jaw resolution, 1 mA current resolution.

use bravo7_core::random::Rng;

/// Joint position quantum, rad (2π / 2¹⁶).
pub const POSITION_QUANTUM: f64 = std::f64::consts::TAU / 65536.0;
/// Joint position noise, standard deviation, rad.
pub const POSITION_SIGMA: f64 = 5e-5;
/// Velocity noise, rad/s (m/s for the jaws × 1e-3).
pub const VELOCITY_SIGMA: f64 = 2e-3;
/// Current noise, A.
pub const CURRENT_SIGMA: f64 = 0.01;
/// Current quantum, A.
pub const CURRENT_QUANTUM: f64 = 0.001;
/// Jaw position quantum, m.
pub const JAW_QUANTUM: f64 = 1e-5;

pub(super) fn gaussian(rng: &mut Rng) -> f64 {
    // Box–Muller; 1 − u keeps the logarithm finite.
    let (u, w) = (1.0 - rng.next_f64(), rng.next_f64());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * w).cos()
}

pub(super) fn quantise(x: f64, quantum: f64) -> f64 {
    (x / quantum).round() * quantum
}
