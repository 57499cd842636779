//! The jaws: their own small model and state.

use super::PERIOD;
use crate::axis::Axis;

/// The jaws' own small model: a linear axis `m ẍ = F − b ẋ` between hard stops (ours: no document
/// gives the jaws' dynamics; the Alpha 5's jaws are smaller, but no document gives their stroke,
/// speed or force, so every arm gets this default unless the caller sets one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawModel {
    /// Moving mass, kg.
    pub mass: f64,
    /// Viscous damping, N·s/m.
    pub damping: f64,
    /// Opening range, m (0 = closed).
    pub stroke: f64,
    /// Largest speed, m/s.
    pub speed_limit: f64,
    /// Largest force, N (the manual's grabber force 1000 N).
    pub force_limit: f64,
    /// Force per motor current, N/A.
    pub force_per_amp: f64,
}

impl Default for JawModel {
    /// The MK1 jaws: 35 mm push-rod stroke (the MK1 URDF), 20 mm/s, 1000 N at 1 A.
    fn default() -> Self {
        JawModel { mass: 0.5, damping: 20.0, stroke: 0.035, speed_limit: 0.02, force_limit: 1000.0, force_per_amp: 1000.0 }
    }
}

/// The jaws: their axis and state.
pub(super) struct Jaws {
    pub(super) axis: Axis,
    pub(super) model: JawModel,
    pub(super) x: f64,
    pub(super) v: f64,
}

impl Jaws {
    pub(super) fn step(&mut self) {
        let force = self.axis.servo(self.x, self.v, PERIOD);
        // Semi-implicit Euler, the damping implicit: stable for any damping at 1 kHz.
        let m = self.model.mass;
        self.v = (m * self.v + PERIOD * force) / (m + PERIOD * self.model.damping);
        self.x += PERIOD * self.v;
        if self.x < 0.0 {
            (self.x, self.v) = (0.0, self.v.max(0.0));
        } else if self.x > self.model.stroke {
            (self.x, self.v) = (self.model.stroke, self.v.min(0.0));
        }
    }
}
