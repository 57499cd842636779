//! The base computer's workspace restrictions (protocol v1.12.5 §5.4: up to four box and four
//! cylinder obstacles, global = base frame) and its collision status (§5.5: COLLISION FLAG and
//! COLLISION COORDINATES).
//!
//! Stored in SI (m), converted from and to the packets' mm once, here; answered, kept across a
//! restart (with a state file), and enforced by `keepout` (the arm stops at a margin from them and
//! from itself in position, velocity and the kinematic modes, and sets the collision status).
//!
//! A packet is taken whole or refused whole (counted, nothing changed): wrong length
//! (`bad_payload`), NaN or infinite (`non_finite`), degenerate — a box with zero extent along an
//! axis, a cylinder whose end centres coincide or whose radius is not > 0 — or a coordinate beyond
//! [`MAX_COORDINATE`] (`bad_payload`). All zeros clears the slot (the document is silent on
//! clearing; an all-zero box or cylinder is degenerate, so it cannot mean a real obstacle).

use bravo7_reach::{packet_id as id, Packet};

use super::device_packets::floats;
use super::options::Drop;
use super::Firmware;

/// Box obstacle slots (0xA5..=0xA8).
pub const BOXES: usize = 4;
/// Cylinder obstacle slots (0xAB..=0xAE).
pub const CYLINDERS: usize = 4;
/// The largest coordinate or radius an obstacle may have, m: the core's bound on a shape's
/// placement ([`bravo7_core::collision::MAX_POSE_DISTANCE`], 10 km), so that every stored obstacle
/// is one the core's geometry accepts.
pub const MAX_COORDINATE: f64 = bravo7_core::collision::MAX_POSE_DISTANCE;
/// The fewest joints an arm has for workspace restrictions (see [`supports_workspace`]).
pub const MIN_WORKSPACE_JOINTS: usize = 5;

/// Whether an arm of `n` joints has workspace restrictions. The document: "not available for
/// manipulators with less than 5 functions"; issue 22 names the Bravo 5 and the Alpha 5 (four
/// joints and the jaws) as such arms, so the rule here is `n ≥ 5` joints (the Bravo 7's six).
/// Counting the jaws as a function, as Table 3's axes do, those two arms have five; docs/protocol.md
/// says which reading we took.
pub const fn supports_workspace(n: usize) -> bool {
    n >= MIN_WORKSPACE_JOINTS
}

/// A box obstacle: two diagonally opposed corners, base frame, m (kept as given: the packet reads
/// back as it was sent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// The two corners `[x, y, z]`, m.
    pub corners: [[f64; 3]; 2],
}

/// A cylinder obstacle: the centres of its two end faces and its radius, base frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderObstacle {
    /// The end faces' centres `[x, y, z]`, m.
    pub ends: [[f64; 3]; 2],
    /// Radius, m.
    pub radius: f64,
}

/// What is wrong with an obstacle: found without allocating (the packet path runs in the
/// firmware's period), worded only for an error message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// The first (0) or second (1) point is not finite.
    NonFinite(usize),
    /// The first or second point lies beyond [`MAX_COORDINATE`].
    TooFar(usize),
    /// A box with zero extent along an axis.
    Flat,
    /// A cylinder whose end centres coincide.
    SameEnds,
    /// A cylinder's radius not in (0, [`MAX_COORDINATE`]].
    Radius,
}

fn point_fault(k: usize, p: &[f64; 3]) -> Option<Fault> {
    if !p.iter().all(|v| v.is_finite()) {
        Some(Fault::NonFinite(k))
    } else if !p.iter().all(|v| v.abs() <= MAX_COORDINATE) {
        Some(Fault::TooFar(k))
    } else {
        None
    }
}

fn box_fault(a: &[f64; 3], b: &[f64; 3]) -> Option<Fault> {
    point_fault(0, a).or(point_fault(1, b)).or(if (0..3).any(|k| a[k] == b[k]) { Some(Fault::Flat) } else { None })
}

fn cylinder_fault(a: &[f64; 3], b: &[f64; 3], radius: f64) -> Option<Fault> {
    point_fault(0, a).or(point_fault(1, b)).or(if a == b {
        Some(Fault::SameEnds)
    } else if !(radius > 0.0 && radius <= MAX_COORDINATE) {
        Some(Fault::Radius)
    } else {
        None
    })
}

/// The error message of `fault` for points named `names` (m).
fn describe(fault: Fault, names: [&str; 2], a: &[f64; 3], b: &[f64; 3], radius: f64) -> String {
    let point = |k: usize| if k == 0 { a } else { b };
    match fault {
        Fault::NonFinite(k) => format!("{}: expected finite coordinates, m, got {:?}", names[k], point(k)),
        Fault::TooFar(k) => format!("{}: expected coordinates within ±{MAX_COORDINATE} m, got {:?}", names[k], point(k)),
        Fault::Flat => format!(
            "{}, {}: expected opposite corners of a box (a non-zero extent along x, y and z), got {a:?} and {b:?}",
            names[0], names[1]
        ),
        Fault::SameEnds => format!("{}, {}: expected two distinct end centres, got {a:?} twice", names[0], names[1]),
        Fault::Radius => format!("radius: expected a radius in (0, {MAX_COORDINATE}] m, got {radius}"),
    }
}

impl BoxObstacle {
    /// A box from two opposite corners (m), checked: finite, within [`MAX_COORDINATE`], a
    /// non-zero extent along every axis.
    pub fn new(corner1: [f64; 3], corner2: [f64; 3]) -> Result<Self, String> {
        match box_fault(&corner1, &corner2) {
            Some(fault) => Err(describe(fault, ["corner1", "corner2"], &corner1, &corner2, 0.0)),
            None => Ok(BoxObstacle { corners: [corner1, corner2] }),
        }
    }

    /// The packet's six floats, mm.
    pub fn to_mm(&self) -> [f32; 6] {
        let [a, b] = self.corners;
        [a[0], a[1], a[2], b[0], b[1], b[2]].map(|v| (v * 1e3) as f32)
    }
}

impl CylinderObstacle {
    /// A cylinder from its end faces' centres and its radius (m), checked: finite, within
    /// [`MAX_COORDINATE`], distinct ends, a radius > 0.
    pub fn new(end1: [f64; 3], end2: [f64; 3], radius: f64) -> Result<Self, String> {
        match cylinder_fault(&end1, &end2, radius) {
            Some(fault) => Err(describe(fault, ["end1", "end2"], &end1, &end2, radius)),
            None => Ok(CylinderObstacle { ends: [end1, end2], radius }),
        }
    }

    /// The packet's seven floats, mm.
    pub fn to_mm(&self) -> [f32; 7] {
        let [a, b] = self.ends;
        [a[0], a[1], a[2], b[0], b[1], b[2], self.radius].map(|v| (v * 1e3) as f32)
    }
}

/// The obstacles an arm holds: slot `k` of `boxes` is packet `0xA5 + k`, of `cylinders` `0xAB + k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Obstacles {
    /// Box obstacles 1..4 (None: the slot is clear).
    pub boxes: [Option<BoxObstacle>; BOXES],
    /// Cylinder obstacles 1..4.
    pub cylinders: [Option<CylinderObstacle>; CYLINDERS],
}

impl Obstacles {
    /// True when every slot is clear.
    pub fn is_empty(&self) -> bool {
        self.boxes.iter().all(Option::is_none) && self.cylinders.iter().all(Option::is_none)
    }

    /// Checks every obstacle as [`BoxObstacle::new`] and [`CylinderObstacle::new`] do (for
    /// obstacles built field by field, e.g. read from a file); the error names the slot.
    pub fn validate(&self) -> Result<(), String> {
        for (k, b) in self.boxes.iter().enumerate() {
            if let Some(b) = b {
                BoxObstacle::new(b.corners[0], b.corners[1])
                    .map_err(|e| format!("box obstacle {} ({:#04x}): {e}", k + 1, id::BOX_OBSTACLES[k]))?;
            }
        }
        for (k, c) in self.cylinders.iter().enumerate() {
            if let Some(c) = c {
                CylinderObstacle::new(c.ends[0], c.ends[1], c.radius)
                    .map_err(|e| format!("cylinder obstacle {} ({:#04x}): {e}", k + 1, id::CYLINDER_OBSTACLES[k]))?;
            }
        }
        Ok(())
    }
}

/// The COLLISION FLAG's collision type (Table 38).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum CollisionKind {
    /// No collision (0x00).
    #[default]
    None = 0,
    /// Sibling collision (0x01).
    Sibling = 1,
    /// Self-collision (0x02).
    SelfCollision = 2,
    /// Obstacle collision (0x03).
    Obstacle = 3,
}

/// The collision status the base computer reports (COLLISION FLAG and COLLISION COORDINATES).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Collision {
    /// The collision type.
    pub kind: CollisionKind,
    /// The document's "number of previous actuators in collision".
    pub actuators: u8,
    /// The packet id of the obstacle in collision (0 if none).
    pub obstacle: u8,
    /// Where the collision is, base frame, m.
    pub point: [f64; 3],
}

impl Collision {
    /// No collision: type 0, no actuators, no obstacle, the origin.
    pub const NONE: Collision = Collision { kind: CollisionKind::None, actuators: 0, obstacle: 0, point: [0.0; 3] };
}

/// The box slot of a packet id, if it is a box obstacle's.
fn box_slot(packet: u8) -> Option<usize> {
    id::BOX_OBSTACLES.iter().position(|&p| p == packet)
}

/// The cylinder slot of a packet id, if it is a cylinder obstacle's.
fn cylinder_slot(packet: u8) -> Option<usize> {
    id::CYLINDER_OBSTACLES.iter().position(|&p| p == packet)
}

/// Whether a packet id is one of the workspace restrictions' (obstacles, collision flag and
/// coordinates).
pub fn is_workspace_packet(packet: u8) -> bool {
    box_slot(packet).is_some() || cylinder_slot(packet).is_some() || packet == id::COLLISION_FLAG || packet == id::COLLISION_COORDINATES
}

fn point_m(v: &[f64]) -> [f64; 3] {
    [v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3]
}

impl<'m> Firmware<'m> {
    /// Whether this arm has workspace restrictions ([`supports_workspace`] of its joints).
    pub fn supports_workspace(&self) -> bool {
        supports_workspace(self.n)
    }

    /// The obstacles set (over the wire, or by [`Firmware::set_obstacles`]).
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// How many times the obstacles were written (a packet taken, or [`Firmware::set_obstacles`]):
    /// the server saves the state file when it changes.
    pub fn obstacle_changes(&self) -> u64 {
        self.obstacle_changes
    }

    /// Replaces every obstacle (e.g. those a state file kept), checked as a packet would be; an arm
    /// without workspace restrictions takes only none. Enforced from the next period on.
    pub fn set_obstacles(&mut self, obstacles: Obstacles) -> Result<(), String> {
        obstacles.validate()?;
        if !self.supports_workspace() && !obstacles.is_empty() {
            return Err(format!(
                "obstacles: an arm of {} joints has no workspace restrictions (they need at least {MIN_WORKSPACE_JOINTS}), got {} box and {} cylinder obstacles",
                self.n,
                obstacles.boxes.iter().flatten().count(),
                obstacles.cylinders.iter().flatten().count()
            ));
        }
        self.obstacles = obstacles;
        self.obstacle_changes += 1;
        self.obstacles_changed();
        Ok(())
    }

    /// The collision status COLLISION FLAG and COLLISION COORDINATES report.
    pub fn collision(&self) -> Collision {
        self.collision
    }

    /// Sets the collision status, as the enforcement does (it overwrites it on its next refused
    /// step, or clears it: see `keepout`); for tests of what the packets carry.
    pub fn set_collision(&mut self, collision: Collision) {
        self.collision = collision;
    }

    /// Steps refused so far for breaking a workspace restriction (0 on an arm without them).
    pub fn refused_steps(&self) -> u64 {
        self.keepout.as_ref().map_or(0, |k| k.refused)
    }

    /// The pairs the enforcement checks: the model's self pairs and the obstacle pairs of the set
    /// obstacles (each set obstacle against each object on a link or the tool); (0, 0) on an arm
    /// without workspace restrictions.
    pub fn checked_pairs(&self) -> (usize, usize) {
        self.keepout.as_ref().map_or((0, 0), |k| k.pair_counts())
    }

    /// Hands the obstacles to the enforcement.
    fn obstacles_changed(&mut self) {
        if let Some(keepout) = self.keepout.as_mut() {
            keepout.set_obstacles(self.model, &self.obstacles);
        }
    }

    /// A workspace packet sent to the base computer (callers check [`is_workspace_packet`]).
    pub(super) fn workspace_packet(&mut self, packet: &Packet) -> Result<(), Drop> {
        if !self.supports_workspace() {
            return Err(Drop::Unsupported);
        }
        let data = packet.data();
        // Checked whole before the slot is written (and without allocating: this runs in the period).
        if let Some(k) = box_slot(packet.packet_id) {
            let v = floats::<6>(data)?;
            self.obstacles.boxes[k] = if v.iter().all(|&x| x == 0.0) {
                None
            } else {
                let (a, b) = (point_m(&v[..3]), point_m(&v[3..]));
                if box_fault(&a, &b).is_some() {
                    return Err(Drop::BadPayload);
                }
                Some(BoxObstacle { corners: [a, b] })
            };
        } else if let Some(k) = cylinder_slot(packet.packet_id) {
            let v = floats::<7>(data)?;
            self.obstacles.cylinders[k] = if v.iter().all(|&x| x == 0.0) {
                None
            } else {
                let (a, b, radius) = (point_m(&v[..3]), point_m(&v[3..6]), v[6] * 1e-3);
                if cylinder_fault(&a, &b, radius).is_some() {
                    return Err(Drop::BadPayload);
                }
                Some(CylinderObstacle { ends: [a, b], radius })
            };
        } else {
            // COLLISION FLAG and COORDINATES: "Transmit: command will be ignored."
            return Err(Drop::Ignored);
        }
        self.obstacle_changes += 1;
        self.obstacles_changed();
        self.counters.commands += 1;
        Ok(())
    }

    /// The base computer's answer to a REQUEST of a workspace packet, or None (not one, or an arm
    /// without workspace restrictions).
    pub(super) fn workspace_reading(&self, device_id: u8, packet: u8) -> Option<Packet> {
        if !self.supports_workspace() {
            return None;
        }
        if let Some(k) = box_slot(packet) {
            let mm = self.obstacles.boxes[k].map_or([0.0; 6], |b| b.to_mm());
            return Packet::from_floats(device_id, packet, &mm).ok();
        }
        if let Some(k) = cylinder_slot(packet) {
            let mm = self.obstacles.cylinders[k].map_or([0.0; 7], |c| c.to_mm());
            return Packet::from_floats(device_id, packet, &mm).ok();
        }
        let c = self.collision;
        match packet {
            id::COLLISION_FLAG => Packet::new(device_id, packet, &[c.kind as u8, c.actuators, c.obstacle]).ok(),
            id::COLLISION_COORDINATES => Packet::from_floats(device_id, packet, &c.point.map(|v| (v * 1e3) as f32)).ok(),
            _ => None,
        }
    }
}
