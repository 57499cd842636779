//! One axis device's firmware: its mode, demands, limits and the joint-level servo loop it runs.
//!
//! Everything here is in SI at the joint (rad, rad/s, N·m for the rotary joints; m, m/s, N for the
//! jaws), in the *device's own* zero and sign (the protocol's readings, not the model's `q`). The
//! packets' mm and mA are converted where packets are read and written (`firmware.rs`).
//!
//! # The servo loop (every 1 ms period)
//! A cascade, as actuator firmware commonly runs it (the arm's own gains are not published; these
//! are ours, documented in docs/virtual-arm.md):
//! - position-type modes: `v_ref = clamp(kp · (x_demand − x), v_min, v_max)`;
//! - velocity-type modes: `v_ref = clamp(v_demand, v_min, v_max)`, zero when the axis is at a
//!   position limit and `v_ref` points beyond it;
//! - then a PI velocity loop, `effort = kv · (v_ref − v) + ki · ∫(v_ref − v) dt`, the integral
//!   clamped so that `ki ·|∫|` never exceeds the effort limit (no wind-up);
//! - current mode: `effort = clamp(i_demand, i_min, i_max) · effort_per_amp`;
//! - every effort is then clamped to the current limits (as effort) and the effort limit.
//!
//! Disable and passive apply no effort; standby holds the position it was entered at.

use bravo7_reach::mode;

/// The servo gains of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position loop, 1/s (rad/s per rad).
    pub kp: f64,
    /// Velocity loop proportional gain, N·m·s/rad (N·s/m for the jaws).
    pub kv: f64,
    /// Velocity loop integral gain, N·m/rad (N/m).
    pub ki: f64,
}

/// A `[min, max]` pair.
pub type Range = [f64; 2];

/// One axis device's state.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Operating mode (see [`bravo7_reach::mode`]).
    pub mode: u8,
    /// Position demand, rad or m (device zero and sign).
    pub position_demand: f64,
    /// Velocity demand, rad/s or m/s.
    pub velocity_demand: f64,
    /// Current demand, A.
    pub current_demand: f64,
    /// The position captured on entering indexed relative position mode, rad or m.
    pub index: f64,
    /// Position limits set over the wire (within the factory ones), rad or m.
    pub position_limits: Range,
    /// Velocity limits, rad/s or m/s.
    pub velocity_limits: Range,
    /// Current limits, A.
    pub current_limits: Range,
    /// The factory limits the settable ones cannot exceed.
    pub factory: Factory,
    /// Servo gains.
    pub gains: Gains,
    /// Joint effort per motor current, N·m/A (N/A for the jaws): torque constant × gear ratio.
    pub effort_per_amp: f64,
    /// The largest effort the actuator gives, N·m or N.
    pub effort_limit: f64,
    /// ∫ velocity error dt, rad or m.
    pub integral: f64,
    /// The effort applied over the last period, N·m or N.
    pub effort: f64,
    /// Heartbeat packet ids (0 = unused slot).
    pub heartbeat_ids: [u8; 10],
    /// Heartbeat rate, Hz (0 = off).
    pub heartbeat_hz: u8,
    /// Time of the next heartbeat, s.
    pub next_heartbeat: f64,
}

/// An axis's factory limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factory {
    /// Position, rad or m.
    pub position: Range,
    /// Velocity, rad/s or m/s.
    pub velocity: Range,
    /// Current, A.
    pub current: Range,
}

/// Modes in which the axis follows a position demand.
pub fn is_position_mode(m: u8) -> bool {
    matches!(m, mode::STANDBY | mode::POSITION | mode::POSITION_HOLD | mode::KINEMATIC_POSITION | mode::INDEXED_RELATIVE_POSITION)
}

/// Modes in which the axis follows a velocity demand.
pub fn is_velocity_mode(m: u8) -> bool {
    matches!(m, mode::VELOCITY | mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR)
}

/// Modes that ignore control packets (only MODE leaves them).
pub fn ignores_control(m: u8) -> bool {
    matches!(m, mode::DISABLE | mode::PASSIVE)
}

impl Axis {
    /// An axis at rest at `position`, in standby (holding it), with its factory limits as the
    /// settable ones.
    pub fn new(position: f64, factory: Factory, gains: Gains, effort_per_amp: f64, effort_limit: f64) -> Self {
        Axis {
            mode: mode::STANDBY,
            position_demand: position,
            velocity_demand: 0.0,
            current_demand: 0.0,
            index: position,
            position_limits: factory.position,
            velocity_limits: factory.velocity,
            current_limits: factory.current,
            factory,
            gains,
            effort_per_amp,
            effort_limit,
            integral: 0.0,
            effort: 0.0,
            heartbeat_ids: [0; 10],
            heartbeat_hz: 0,
            next_heartbeat: 0.0,
        }
    }

    /// Switches to `new_mode` at position `x`. Entering a holding mode captures `x`; entering a
    /// servo mode from one without the loop preloads the integral with the effort applied so far,
    /// so the change does not jolt the joint.
    pub fn set_mode(&mut self, new_mode: u8, x: f64) {
        if new_mode == self.mode {
            return;
        }
        let had_loop = is_position_mode(self.mode) || is_velocity_mode(self.mode);
        let has_loop = is_position_mode(new_mode) || is_velocity_mode(new_mode);
        if has_loop && !had_loop {
            self.integral = if self.gains.ki > 0.0 { self.effort / self.gains.ki } else { 0.0 };
        }
        match new_mode {
            mode::STANDBY | mode::POSITION_HOLD => self.position_demand = x,
            mode::INDEXED_RELATIVE_POSITION => {
                self.index = x;
                self.position_demand = x;
            }
            mode::POSITION | mode::KINEMATIC_POSITION if !is_position_mode(self.mode) => self.position_demand = x,
            mode::VELOCITY | mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR => self.velocity_demand = 0.0,
            mode::CURRENT => self.current_demand = 0.0,
            _ => {}
        }
        self.mode = new_mode;
    }

    /// Sets position limits `[min, max]` within the factory ones (as the arm does: custom limits
    /// "will not override the factory limits"). Returns false (and changes nothing) for `min > max`.
    pub fn set_position_limits(&mut self, limits: Range) -> bool {
        set_within(&mut self.position_limits, limits, self.factory.position)
    }

    /// Sets velocity limits within the factory ones.
    pub fn set_velocity_limits(&mut self, limits: Range) -> bool {
        set_within(&mut self.velocity_limits, limits, self.factory.velocity)
    }

    /// Sets current limits within the factory ones.
    pub fn set_current_limits(&mut self, limits: Range) -> bool {
        set_within(&mut self.current_limits, limits, self.factory.current)
    }

    /// The velocity the servo asks for at position `x` (the loop's `v_ref`, module docs): in a
    /// position-type mode `clamp(kp (x_demand − x), v_min, v_max)`, in a velocity-type mode
    /// `clamp(v_demand, v_min, v_max)`, zero at a position limit it points beyond; zero in the modes
    /// without the loop.
    pub fn reference_velocity(&self, x: f64) -> f64 {
        let [v_min, v_max] = self.velocity_limits;
        let v_ref = if is_position_mode(self.mode) {
            (self.gains.kp * (self.position_demand - x)).clamp(v_min, v_max)
        } else if is_velocity_mode(self.mode) {
            self.velocity_demand.clamp(v_min, v_max)
        } else {
            0.0
        };
        let [x_min, x_max] = self.position_limits;
        if (x >= x_max && v_ref > 0.0) || (x <= x_min && v_ref < 0.0) {
            0.0
        } else {
            v_ref
        }
    }

    /// The effort for one period of `dt` s at position `x` and velocity `v` (the loop of the
    /// module docs). Updates the integral and [`Axis::effort`].
    pub fn servo(&mut self, x: f64, v: f64, dt: f64) -> f64 {
        let g = self.gains;
        let effort = if is_position_mode(self.mode) || is_velocity_mode(self.mode) {
            let error = self.reference_velocity(x) - v;
            let bound = self.effort_limit / g.ki;
            self.integral = (self.integral + error * dt).clamp(-bound, bound);
            g.kv * error + g.ki * self.integral
        } else if self.mode == mode::CURRENT {
            self.current_demand.clamp(self.current_limits[0], self.current_limits[1]) * self.effort_per_amp
        } else {
            0.0
        };
        let lo = (self.current_limits[0] * self.effort_per_amp).max(-self.effort_limit);
        let hi = (self.current_limits[1] * self.effort_per_amp).min(self.effort_limit);
        self.effort = effort.clamp(lo.min(0.0), hi.max(0.0));
        self.effort
    }

    /// The motor current that gives the applied effort, A.
    pub fn current(&self) -> f64 {
        self.effort / self.effort_per_amp
    }
}

fn set_within(target: &mut Range, limits: Range, factory: Range) -> bool {
    if !(limits[0] <= limits[1]) {
        return false;
    }
    *target = [limits[0].clamp(factory[0], factory[1]), limits[1].clamp(factory[0], factory[1])];
    true
}
