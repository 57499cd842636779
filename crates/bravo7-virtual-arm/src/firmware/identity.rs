//! Plausible constants the arm reports.

/// SERIAL_NUMBER.
pub const SERIAL_NUMBER: f32 = 7042.0;
/// MODEL_NUMBER (a Bravo 7's; every virtual arm reports it: the documents give no other arm's).
pub const MODEL_NUMBER: f32 = 7.0;
/// SOFTWARE_VERSION `[major, sub-major, minor]`.
pub const SOFTWARE_VERSION: [u8; 3] = [1, 12, 5];
/// TEMPERATURE, °C.
pub const TEMPERATURE: f32 = 21.5;
/// VOLTAGE, V.
pub const VOLTAGE: f32 = 48.0;
/// HUMIDITY, %.
pub const HUMIDITY: f32 = 12.0;
/// PRESSURE, bar.
pub const PRESSURE: f32 = 1.01;
