//! The protocol's ids: packets, operating modes, devices (v1.12.5, section 5).

/// Packet ids (the document's section 5, and the ids the manufacturer's SDK adds; where they
/// disagree, docs/protocol.md says which we chose and why).
pub mod packet_id {
    /// Operating mode, 1 byte ([`super::mode`]).
    pub const MODE: u8 = 0x01;
    /// Velocity, 1 float: rad/s, mm/s for the jaws.
    pub const VELOCITY: u8 = 0x02;
    /// Position, 1 float: rad, mm for the jaws.
    pub const POSITION: u8 = 0x03;
    /// Motor (quadrature) current, 1 float, mA.
    pub const CURRENT: u8 = 0x05;
    /// Joint torque, 1 float, N·m (MK2 only).
    pub const TORQUE: u8 = 0x0B;
    /// Position relative to the index captured on entering indexed relative position mode, 1 float.
    pub const INDEXED_POSITION: u8 = 0x0D;
    /// Move by this much from the current position, 1 float (the SDK's; not in v1.12.5's list).
    pub const RELATIVE_POSITION: u8 = 0x0E;
    /// Position limits, 2 floats `[max, min]`.
    pub const POSITION_LIMITS: u8 = 0x10;
    /// Velocity limits, 2 floats `[max, min]`.
    pub const VELOCITY_LIMITS: u8 = 0x11;
    /// Current limits, 2 floats `[max, min]`, mA.
    pub const CURRENT_LIMITS: u8 = 0x12;
    /// Save the configuration, 1 byte 0x00.
    pub const SAVE: u8 = 0x50;
    /// Request: 1 to 10 packet ids, each answered by its own packet.
    pub const REQUEST: u8 = 0x60;
    /// Serial number, 1 float (the SDK's id).
    pub const SERIAL_NUMBER: u8 = 0x61;
    /// Model number, 1 float (the SDK's id).
    pub const MODEL_NUMBER: u8 = 0x62;
    /// Internal relative humidity, 1 float, %.
    pub const HUMIDITY: u8 = 0x65;
    /// Internal temperature, 1 float, °C.
    pub const TEMPERATURE: u8 = 0x66;
    /// Hardware status flags, 4 bytes `[A, B, C, D]`.
    pub const HARDWARE_STATUS: u8 = 0x68;
    /// Software version, 3 bytes `[major, sub-major, minor]`.
    pub const SOFTWARE_VERSION: u8 = 0x6C;
    /// Internal pressure, 1 float, bar (the SDK's 0x6E; the document's 0x67 is the SDK's device type).
    pub const PRESSURE: u8 = 0x6E;
    /// Supply voltage, 1 float, V.
    pub const VOLTAGE: u8 = 0x90;
    /// Heartbeat packets, 10 bytes of packet ids (0 = unused).
    pub const HEARTBEAT_PACKETS: u8 = 0x91;
    /// Heartbeat frequency, 1 byte, Hz (0 = off).
    pub const HEARTBEAT_FREQUENCY: u8 = 0x92;
    /// End-effector pose in the base frame, 6 floats `[x, y, z, yaw, pitch, roll]`, mm and rad.
    pub const KM_END_POS: u8 = 0xA1;
    /// End-effector velocity in the base frame, 6 floats `[x, y, z, rz, ry, rx]`, mm/s and rad/s.
    pub const KM_END_VEL: u8 = 0xA2;
    /// Box obstacle 1 (workspace restrictions, §5.4), 6 floats `[x1, y1, z1, x2, y2, z2]`, mm: two
    /// diagonally opposed corners in the base (global) frame. All zeros: no obstacle.
    pub const BOX_OBSTACLE_1: u8 = 0xA5;
    /// Box obstacle 2 (as [`BOX_OBSTACLE_1`]).
    pub const BOX_OBSTACLE_2: u8 = 0xA6;
    /// Box obstacle 3 (as [`BOX_OBSTACLE_1`]).
    pub const BOX_OBSTACLE_3: u8 = 0xA7;
    /// Box obstacle 4 (as [`BOX_OBSTACLE_1`]).
    pub const BOX_OBSTACLE_4: u8 = 0xA8;
    /// The four box obstacles' ids, slot order.
    pub const BOX_OBSTACLES: [u8; 4] = [BOX_OBSTACLE_1, BOX_OBSTACLE_2, BOX_OBSTACLE_3, BOX_OBSTACLE_4];
    /// Cylinder obstacle 1 (§5.4), 7 floats `[x1, y1, z1, x2, y2, z2, r]`, mm: the centres of the
    /// cylinder's two end faces and its radius, base (global) frame. All zeros: no obstacle.
    pub const CYLINDER_OBSTACLE_1: u8 = 0xAB;
    /// Cylinder obstacle 2 (as [`CYLINDER_OBSTACLE_1`]).
    pub const CYLINDER_OBSTACLE_2: u8 = 0xAC;
    /// Cylinder obstacle 3 (as [`CYLINDER_OBSTACLE_1`]).
    pub const CYLINDER_OBSTACLE_3: u8 = 0xAD;
    /// Cylinder obstacle 4 (as [`CYLINDER_OBSTACLE_1`]).
    pub const CYLINDER_OBSTACLE_4: u8 = 0xAE;
    /// The four cylinder obstacles' ids, slot order.
    pub const CYLINDER_OBSTACLES: [u8; 4] = [CYLINDER_OBSTACLE_1, CYLINDER_OBSTACLE_2, CYLINDER_OBSTACLE_3, CYLINDER_OBSTACLE_4];
    /// Collision flag (§5.5), 3 bytes `[type, actuators, obstacle id]`: type none 0, sibling 1,
    /// self 2, obstacle 3; the document's "number of previous actuators in collision"; the packet
    /// id of the obstacle hit (0 if none). Read only.
    pub const COLLISION_FLAG: u8 = 0xAF;
    /// Collision coordinates (§5.5), 3 floats `[x, y, z]`, mm, base frame: where the flagged
    /// collision is. The SDK's id 0xB1; the document's table says 0x64, which is its DEVICE ID
    /// (see docs/protocol.md). Read only.
    pub const COLLISION_COORDINATES: u8 = 0xB1;
    /// End-effector velocity in the end-effector frame, 6 floats `[x, y, z, rz, ry, rx]`.
    pub const KM_END_VEL_LOCAL: u8 = 0xCB;
    /// Force-torque sensor reading, 6 floats `[fx, fy, fz, tx, ty, tz]`, N and N·m.
    pub const FORCE_TORQUE: u8 = 0xD8;
}

/// Operating modes (the MODE packet's byte).
pub mod mode {
    /// Standby: holds the position it was entered at (the virtual arm's reading; see docs).
    pub const STANDBY: u8 = 0x00;
    /// Disabled: no effort; control packets are ignored.
    pub const DISABLE: u8 = 0x01;
    /// Position control.
    pub const POSITION: u8 = 0x02;
    /// Velocity control.
    pub const VELOCITY: u8 = 0x03;
    /// Current control.
    pub const CURRENT: u8 = 0x04;
    /// Indexed relative position.
    pub const INDEXED_RELATIVE_POSITION: u8 = 0x13;
    /// Kinematic position in the base frame (the base computer's inverse kinematics).
    pub const KINEMATIC_POSITION: u8 = 0x17;
    /// Kinematic velocity in the base frame.
    pub const KINEMATIC_VELOCITY: u8 = 0x18;
    /// Kinematic velocity in the end-effector frame.
    pub const KINEMATIC_VELOCITY_END_EFFECTOR: u8 = 0x1A;
    /// Position hold: holds the position it was entered at.
    pub const POSITION_HOLD: u8 = 0x1D;
    /// Passive: no effort; control packets are ignored.
    pub const PASSIVE: u8 = 0x26;
}

/// Device ids of the Bravo 7, and of any Reach arm of `n` joints (1 ≤ n ≤ [`device::MAX_JOINTS`]):
/// the jaws 0x01, then the joints from the wrist (0x02, axis B) to the base (`n + 1`: 0x07, axis G,
/// on the Bravo 7; 0x05, axis E, on the Bravo 5 and the Alpha 5).
pub mod device {
    /// The jaws (axis A): a linear axis, mm.
    pub const JAWS: u8 = 0x01;
    /// Wrist rotation (axis B), the model's joint 6.
    pub const WRIST_ROTATE: u8 = 0x02;
    /// The base rotation (axis G), the model's joint 1.
    pub const BASE_ROTATE: u8 = 0x07;
    /// The base's communications router.
    pub const ROUTER: u8 = 0x0D;
    /// The base computer (inverse kinematics).
    pub const COMPUTER: u8 = 0x0E;
    /// Every device.
    pub const ALL: u8 = 0xFF;
    /// The device of each model joint, base to wrist: joint `i` (0-based) is device `0x07 − i`.
    pub const JOINTS: [u8; 6] = [0x07, 0x06, 0x05, 0x04, 0x03, 0x02];
    /// The most joints an arm's devices can number: 0x02..=0x07.
    pub const MAX_JOINTS: usize = 6;

    /// The device of joint `i` (0-based, base to wrist) of an arm of `n` joints: `n + 1 − i`. None
    /// unless `i < n ≤` [`MAX_JOINTS`].
    pub const fn joint_device(n: usize, i: usize) -> Option<u8> {
        if n <= MAX_JOINTS && i < n {
            Some((n + 1 - i) as u8)
        } else {
            None
        }
    }

    /// The joint (0-based, base to wrist) device `device_id` drives on an arm of `n` joints, or
    /// None if that arm has no such joint device (the jaws, 0x01, are no joint).
    pub const fn device_joint(n: usize, device_id: u8) -> Option<usize> {
        let d = device_id as usize;
        if n <= MAX_JOINTS && d >= 2 && d <= n + 1 {
            Some(n + 1 - d)
        } else {
            None
        }
    }
}
