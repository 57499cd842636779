//! The workspace restrictions enforced (protocol v1.12.5 §5.4: "regions into which the manipulator
//! will not enter"; self-collision detection): every period in which every joint is in a position
//! or velocity type mode (position, standby, position hold, indexed relative position, velocity,
//! and the kinematic modes), the step the physics took is checked before it is kept.
//!
//! # What is checked
//! - **Self**: the model's checked pairs ([`bravo7_core::model::CollisionGeometry::checked_pairs`],
//!   taken once when the firmware is built).
//! - **Obstacles**: every set box or cylinder (in the protocol's global frame, which is the model's
//!   base frame {0}; composed with the model's base pose into the world) against every object of the
//!   arm that rides on a link or the tool — as a core [`Frame::World`] object would be
//!   (`allow_same_and_adjacent_frames_of`: checked from link 0 on, allowed against the base). A box
//!   from two corners is the axis-aligned [`Shape::Cuboid`] between them; a cylinder from its end
//!   centres and radius is a [`Shape::Cylinder`] along the segment.
//!
//! # The rule
//! Each pair has a *floor*. An obstacle pair's is [`MARGIN`], or, when the arm is already closer
//! when the checks start (an obstacle set where the arm is, a posture reached in current mode),
//! its distance then: it may only get out. A self pair's is the margin; one closer than the margin
//! when the checks start (the boot posture overlaps itself with the manufacturer's shapes, and
//! most joints' moves from it take some of those pairs closer) is tolerated, unchecked, until it
//! is out at the margin again. A kept step raises a pair's floor to its new distance (never above
//! the margin): floors only rise.
//!
//! A step that ends with a pair more than [`TOLERANCE`] below its floor is *refused* when the
//! servos' intent (their reference velocities, over one period from where the step began) takes
//! that pair closer too, or when it ends more than [`HARD_LIMIT`] below the floor: the joints are
//! put back where they were, at rest, and held there (each position demand at the joint's position,
//! velocity demands and the Cartesian twist zero, each servo's integral at the effort that holds
//! the arm: an ideal brake, and nothing winds up); the collision status is set. The arm stays until
//! a new demand; one that leads away is let go at once (its first period from rest may shake a
//! pair a hair closer: the intent, not that shake, decides).
//!
//! # The collision status
//! Set on a refused step, from the refused pair closest (signed distance) after the step: type self
//! (2) or obstacle (3), the "number of previous actuators in collision" (the joints that move the
//! arm's body in the pair, counted from the base: link `i` (0-based) is `i + 1`, the tool `n`; for
//! a self pair the farther body's), the obstacle's packet id (0 for self), and the midpoint of the
//! two witness points, base frame. It stays while the arm stands where it was stopped, clears after
//! [`CLEAR_AFTER`] moving periods in a row with no refused step, and at once in a period that is not
//! checked (current mode, disable, passive: the document's modes that "ignore these
//! restrictions"). Sibling (1) is never set: one arm has no sibling.
//!
//! # Cost
//! No allocation per period (every buffer is sized when the firmware is built). A pair is computed
//! only when it could be below its floor: each pair keeps a lower bound of its distance and the
//! value of a motion odometer when it was found; the odometer adds `2 L |Δq|₁` per period (`L`
//! bounds the distance of any point of the arm from any joint axis: no point moves farther than
//! `L |Δq|₁`, and a signed distance changes by no more than its two solids' points move). A pair
//! whose bound minus the odometer since is still at or above its floor is skipped; a due pair tries
//! a bounding-sphere bound first (exact for obstacles: the distance of the object's centre from
//! the box or cylinder, less the object's bounding radius), and the signed distance only below
//! the margin.

use bravo7_core::collision::{signed_distance, PairDistance, Shape};
use bravo7_core::kinematics::forward_kinematics;
use bravo7_core::model::{Frame, JointKind, Model};
use bravo7_core::{Data, Result};
use bravo7_reach::packet_id as id;
use nalgebra::{IsometryMatrix3, Point3, Rotation3, Translation3, Vector3};

use super::workspace::{BoxObstacle, Collision, CollisionKind, CylinderObstacle, Obstacles, BOXES, CYLINDERS};

/// The clearance kept from an obstacle and between parts of the arm, m (5 mm: ours; the document
/// gives none).
pub const MARGIN: f64 = 5e-3;
/// How far below its floor a pair may end a step before the step is looked at, m: above the
/// signed distance's own error (≤ 5e-7 m for cylinders near contact, docs/collision.md) and a held
/// arm's jitter.
pub const TOLERANCE: f64 = 1e-6;
/// How far below its floor a pair may end a step whatever the servos' intent, m (1 mm): the net
/// under the intent rule (see `Keepout::check`).
pub const HARD_LIMIT: f64 = 1e-3;
/// Moving periods in a row without a refused step before the collision status clears (0.1 s).
pub const CLEAR_AFTER: u32 = 100;

/// The joint motion in one period (|Δq|₁, rad) above which a period counts as moving (0.1 mrad/s:
/// above a held arm's jitter).
const MOVING: f64 = 1e-7;

/// Obstacle slots: four boxes, then four cylinders.
const SLOTS: usize = BOXES + CYLINDERS;

/// A set obstacle, ready for the distance queries.
#[derive(Debug, Clone, Copy)]
struct Placed {
    shape: Shape,
    /// world ← shape.
    pose: IsometryMatrix3<f64>,
    /// The packet id it was set with.
    packet: u8,
}

/// A refused step's worst pair.
#[derive(Debug, Clone, Copy)]
struct Hit {
    distance: PairDistance,
    /// Self pair index, or `self_pairs.len() + slot · arm_objects + k` for an obstacle pair.
    pair: usize,
}

/// The enforcement's state (see the module docs).
pub(super) struct Keepout {
    /// The model's checked pairs, object indices.
    self_pairs: Vec<(usize, usize)>,
    /// The model's objects on a link or the tool (what obstacles are checked against).
    arm_objects: Vec<usize>,
    /// Each model object's bounding radius about its frame's origin (its shape's centre), m.
    radius: Vec<f64>,
    /// Each model object's world pose at the state checked last.
    poses: Vec<IsometryMatrix3<f64>>,
    obstacles: [Option<Placed>; SLOTS],
    /// Per pair (self pairs, then slot-major obstacle pairs): the floor, the last lower bound of
    /// the distance, the odometer when it was found, and the new distance this period (NaN: not
    /// computed).
    floor: Vec<f64>,
    bound: Vec<f64>,
    mark: Vec<f64>,
    fresh: Vec<f64>,
    /// `2 L` (see the module docs), m per rad; infinite (no skipping) for a model with a prismatic
    /// joint.
    reach: f64,
    odometer: f64,
    /// The self pairs' floors must be taken again from the current state (at boot, after unchecked
    /// periods).
    stale_self: bool,
    /// The obstacle pairs' floors must be taken again (an obstacle changed, unchecked periods).
    stale_obstacles: bool,
    /// This period's pairs below their floors (capacity: every pair, so pushing never allocates),
    /// with their distances after the step.
    offending: Vec<(usize, PairDistance)>,
    /// Periods in a row without a refused step.
    quiet: u32,
    /// Steps refused so far.
    pub(super) refused: u64,
}

/// Bounding radius of a shape about its centre (infinite for the unbounded ones).
fn bounding_radius(shape: &Shape) -> f64 {
    match *shape {
        Shape::Sphere { radius } => radius,
        Shape::Capsule { radius, length } => radius + length / 2.0,
        Shape::Cylinder { radius, length } => radius.hypot(length / 2.0),
        Shape::Cuboid { size } => size.norm() / 2.0,
        Shape::HalfSpace | Shape::TankWall { .. } => f64::INFINITY,
    }
}

/// The distance from the point `p` (world) to the solid of a box or a cylinder obstacle (0 inside).
fn point_to_obstacle(o: &Placed, p: &Vector3<f64>) -> f64 {
    let local = o.pose.inverse_transform_point(&Point3::from(*p)).coords;
    match o.shape {
        Shape::Cuboid { size } => {
            let h = size / 2.0;
            Vector3::new((local.x.abs() - h.x).max(0.0), (local.y.abs() - h.y).max(0.0), (local.z.abs() - h.z).max(0.0)).norm()
        }
        Shape::Cylinder { radius, length } => {
            let radial = (local.x.hypot(local.y) - radius).max(0.0);
            let axial = (local.z.abs() - length / 2.0).max(0.0);
            radial.hypot(axial)
        }
        _ => 0.0,
    }
}

/// The box between two corners (base frame, m) as a shape and its world pose.
fn place_box(base: &IsometryMatrix3<f64>, b: &BoxObstacle) -> Option<(Shape, IsometryMatrix3<f64>)> {
    let (p, q) = (Vector3::from(b.corners[0]), Vector3::from(b.corners[1]));
    let size = (q - p).abs();
    let shape = Shape::cuboid([size.x, size.y, size.z]).ok()?;
    Some((shape, base * Translation3::from((p + q) / 2.0)))
}

/// The cylinder between two end centres (base frame, m) as a shape along the segment and its pose.
fn place_cylinder(base: &IsometryMatrix3<f64>, c: &CylinderObstacle) -> Option<(Shape, IsometryMatrix3<f64>)> {
    let (p, q) = (Vector3::from(c.ends[0]), Vector3::from(c.ends[1]));
    let axis = q - p;
    let length = axis.norm();
    let shape = Shape::cylinder(c.radius, length).ok()?;
    let dir = axis / length;
    let up = if dir.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    // face_towards: the rotation whose local z is `dir`.
    let rotation = Rotation3::face_towards(&dir, &up);
    Some((shape, base * IsometryMatrix3::from_parts(Translation3::from((p + q) / 2.0), rotation)))
}

/// The joints that move a frame, counted from the base.
fn actuators_of(frame: Frame, dof: usize) -> u8 {
    match frame {
        Frame::Base | Frame::World => 0,
        Frame::Link(i) => (i + 1) as u8,
        Frame::Tool => dof as u8,
    }
}

impl Keepout {
    /// For `model` at `q` (`data` is the firmware's kinematics workspace).
    pub(super) fn new(model: &Model, data: &mut Data, q: &[f64]) -> Result<Self> {
        let geometry = model.collision_geometry();
        let objects = geometry.objects();
        let self_pairs: Vec<(usize, usize)> = geometry.checked_pairs().collect();
        let arm_objects: Vec<usize> = (0..objects.len()).filter(|&k| matches!(objects[k].frame, Frame::Link(_) | Frame::Tool)).collect();
        let radius: Vec<f64> = objects.iter().map(|o| bounding_radius(&o.shape)).collect();
        // L: the joint origins' path (rigid segments, the same at any q of a revolute chain) plus the
        // farthest object point from the last joint origin before it.
        forward_kinematics(model, data, q)?;
        let n = model.dof();
        let origin = |j: usize| data.joint_frame(j).translation.vector;
        let mut path = (1..n).map(|j| (origin(j) - origin(j - 1)).norm()).sum::<f64>();
        path += (data.tool_pose().translation.vector - origin(n - 1)).norm();
        let extent = objects
            .iter()
            .zip(&radius)
            .map(|(o, r)| {
                let last = match o.frame {
                    Frame::Link(i) => i,
                    _ => n - 1,
                };
                (data.frame_pose(model, o.frame) * o.placement).translation.vector.metric_distance(&origin(last)) + r
            })
            .fold(0.0, f64::max);
        let revolute = model.joints().iter().all(|j| j.kind == JointKind::Revolute);
        let reach = if revolute { 2.0 * (path + extent) } else { f64::INFINITY };
        let pairs = self_pairs.len() + SLOTS * arm_objects.len();
        Ok(Keepout {
            self_pairs,
            arm_objects,
            radius,
            poses: vec![IsometryMatrix3::identity(); objects.len()],
            obstacles: [None; SLOTS],
            floor: vec![MARGIN; pairs],
            bound: vec![f64::NEG_INFINITY; pairs],
            mark: vec![0.0; pairs],
            fresh: vec![f64::NAN; pairs],
            reach,
            odometer: 0.0,
            stale_self: true,
            stale_obstacles: true,
            offending: Vec::with_capacity(pairs),
            quiet: 0,
            refused: 0,
        })
    }

    /// Takes the obstacles as they are now (after a packet or a state file). No allocation.
    pub(super) fn set_obstacles(&mut self, model: &Model, obstacles: &Obstacles) {
        let base = model.base();
        for k in 0..BOXES {
            self.obstacles[k] = obstacles.boxes[k].and_then(|b| place_box(base, &b)).map(|(shape, pose)| Placed {
                shape,
                pose,
                packet: id::BOX_OBSTACLES[k],
            });
        }
        for k in 0..CYLINDERS {
            self.obstacles[BOXES + k] = obstacles.cylinders[k].and_then(|c| place_cylinder(base, &c)).map(|(shape, pose)| Placed {
                shape,
                pose,
                packet: id::CYLINDER_OBSTACLES[k],
            });
        }
        // Only the obstacles' floors: a self pair held at its margin stays held.
        self.stale_obstacles = true;
    }

    /// A period that is not checked: the floors are taken again when checks resume, and the status
    /// clears.
    pub(super) fn unchecked(&mut self) -> Collision {
        (self.stale_self, self.stale_obstacles) = (true, true);
        self.quiet = 0;
        Collision::NONE
    }

    /// Whether the floors must be taken from the current state before the next check.
    pub(super) fn is_stale(&self) -> bool {
        self.stale_self || self.stale_obstacles
    }

    /// Takes the stale pairs' floors from the state at `q`: an obstacle pair's distance, at most the
    /// margin; a self pair closer than the margin is tolerated (unchecked) until it is out at the
    /// margin again, one farther gets the margin.
    pub(super) fn reset_floors(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.evaluate(model, data, q, true)?;
        let selfs = self.self_pairs.len();
        for p in 0..self.floor.len() {
            // Every pair was computed (or bounded above the margin).
            let fresh = self.fresh[p];
            if p < selfs && self.stale_self {
                self.floor[p] = if fresh < MARGIN { f64::NEG_INFINITY } else { MARGIN };
            } else if p >= selfs && self.stale_obstacles {
                self.floor[p] = fresh.min(MARGIN);
            }
        }
        (self.stale_self, self.stale_obstacles) = (false, false);
        Ok(())
    }

    /// The objects' world poses at `q`.
    fn pose_objects(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        forward_kinematics(model, data, q)?;
        for (pose, o) in self.poses.iter_mut().zip(model.collision_geometry().objects()) {
            *pose = data.frame_pose(model, o.frame) * o.placement;
        }
        Ok(())
    }

    /// Computes `fresh` at `q` for every pair that could be below its floor (`all`: every pair,
    /// bounded above the margin or computed), and lists in `offending` those below it.
    fn evaluate(&mut self, model: &Model, data: &mut Data, q: &[f64], all: bool) -> Result<()> {
        self.pose_objects(model, data, q)?;
        let objects = model.collision_geometry().objects();
        self.offending.clear();
        let offending = &mut self.offending;
        let mut consider = |p: usize, d: PairDistance, floor: f64| {
            if d.distance < floor - TOLERANCE {
                offending.push((p, d));
            }
        };
        let selfs = self.self_pairs.len();
        for p in 0..self.fresh.len() {
            self.fresh[p] = f64::NAN;
            let travel = self.odometer - self.mark[p];
            let due = if self.floor[p] == f64::NEG_INFINITY {
                // A tolerated self pair: only whether it may be out at the margin.
                self.bound[p] + travel >= MARGIN
            } else {
                self.bound[p] - travel < self.floor[p] - TOLERANCE
            };
            if !all && !due {
                continue;
            }
            self.mark[p] = self.odometer;
            if p < selfs {
                let (i, j) = self.self_pairs[p];
                let (a, b) = (&self.poses[i], &self.poses[j]);
                let lower = a.translation.vector.metric_distance(&b.translation.vector) - self.radius[i] - self.radius[j];
                if lower >= MARGIN {
                    (self.bound[p], self.fresh[p]) = (lower, MARGIN);
                    continue;
                }
                let d = signed_distance(&objects[i].shape, a, &objects[j].shape, b)?;
                (self.bound[p], self.fresh[p]) = (d.distance, d.distance);
                consider(p, d, self.floor[p]);
            } else {
                let (slot, k) = ((p - selfs) / self.arm_objects.len(), (p - selfs) % self.arm_objects.len());
                let Some(obstacle) = self.obstacles[slot] else {
                    (self.bound[p], self.fresh[p]) = (f64::INFINITY, MARGIN);
                    continue;
                };
                let i = self.arm_objects[k];
                let a = &self.poses[i];
                let lower = point_to_obstacle(&obstacle, &a.translation.vector) - self.radius[i];
                if lower >= MARGIN {
                    (self.bound[p], self.fresh[p]) = (lower, MARGIN);
                    continue;
                }
                let d = signed_distance(&objects[i].shape, a, &obstacle.shape, &obstacle.pose)?;
                (self.bound[p], self.fresh[p]) = (d.distance, d.distance);
                consider(p, d, self.floor[p]);
            }
        }
        Ok(())
    }

    /// The distance of pair `p` on the poses of the last [`Keepout::pose_objects`].
    fn pair_distance(&self, model: &Model, p: usize) -> Result<f64> {
        let objects = model.collision_geometry().objects();
        let selfs = self.self_pairs.len();
        if p < selfs {
            let (i, j) = self.self_pairs[p];
            Ok(signed_distance(&objects[i].shape, &self.poses[i], &objects[j].shape, &self.poses[j])?.distance)
        } else {
            let (slot, k) = ((p - selfs) / self.arm_objects.len(), (p - selfs) % self.arm_objects.len());
            let i = self.arm_objects[k];
            let o = self.obstacles[slot].expect("an offending obstacle pair has its obstacle");
            Ok(signed_distance(&objects[i].shape, &self.poses[i], &o.shape, &o.pose)?.distance)
        }
    }

    /// Checks the step from `q_old` to `q_new`; `q_intent` is where the servos' reference
    /// velocities would take the joints from `q_old` in one period. `Some(status)` when the step
    /// must be refused (the caller puts the joints back; the status names the closest refused pair),
    /// else `None` (kept: the floors rise). A step is refused when a pair ends it below its floor
    /// and the servos' intent takes that pair closer, or when it ends more than [`HARD_LIMIT`] below
    /// it: an arm whose demand leads away from a hold (or stays put) is let go even if the first
    /// period's shake, from rest, brings a pair a hair closer.
    pub(super) fn check(
        &mut self,
        model: &Model,
        data: &mut Data,
        q_old: &[f64],
        q_new: &[f64],
        q_intent: &[f64],
    ) -> Result<Option<Collision>> {
        let moved: f64 = q_old.iter().zip(q_new).map(|(a, b)| (a - b).abs()).sum();
        self.odometer += self.reach * moved;
        self.evaluate(model, data, q_new, false)?;
        let mut hit: Option<Hit> = None;
        if !self.offending.is_empty() {
            // Each offending pair at q_old and at q_intent (two more forward kinematics).
            self.pose_objects(model, data, q_old)?;
            for k in 0..self.offending.len() {
                let p = self.offending[k].0;
                self.fresh[p] = self.pair_distance(model, p)?; // the distance at q_old, for a moment
            }
            self.pose_objects(model, data, q_intent)?;
            for k in 0..self.offending.len() {
                let (p, d) = self.offending[k];
                let intent = self.pair_distance(model, p)?;
                let refused = intent < self.fresh[p] || d.distance < self.floor[p] - HARD_LIMIT;
                if refused && hit.is_none_or(|h| d.distance < h.distance.distance) {
                    hit = Some(Hit { distance: d, pair: p });
                }
                self.fresh[p] = d.distance;
            }
        }
        match hit {
            Some(h) => {
                // Back to q_old: the bounds found at q_new hold there too once the odometer counts the
                // way back.
                self.odometer += self.reach * moved;
                self.quiet = 0;
                self.refused += 1;
                Ok(Some(self.describe(model, &h)))
            }
            None => {
                for p in 0..self.fresh.len() {
                    let fresh = self.fresh[p];
                    if fresh.is_nan() {
                        continue;
                    }
                    if self.floor[p] == f64::NEG_INFINITY {
                        // A tolerated self pair is checked again once it is out at the margin.
                        if fresh >= MARGIN {
                            self.floor[p] = MARGIN;
                        }
                    } else {
                        self.floor[p] = self.floor[p].max(fresh.min(MARGIN));
                    }
                }
                // Only periods that move count towards clearing: an arm standing where it was
                // stopped keeps its status.
                if moved > MOVING {
                    self.quiet = self.quiet.saturating_add(1);
                }
                Ok(None)
            }
        }
    }

    /// Whether the status should clear now (enough quiet periods).
    pub(super) fn clears(&self) -> bool {
        self.quiet >= CLEAR_AFTER
    }

    fn describe(&self, model: &Model, h: &Hit) -> Collision {
        let objects = model.collision_geometry().objects();
        let n = model.dof();
        let middle = (h.distance.point_a + h.distance.point_b) / 2.0;
        let point = model.base().inverse_transform_point(&Point3::from(middle)).coords;
        let point = [point.x, point.y, point.z];
        if h.pair < self.self_pairs.len() {
            let (i, j) = self.self_pairs[h.pair];
            let actuators = actuators_of(objects[i].frame, n).max(actuators_of(objects[j].frame, n));
            Collision { kind: CollisionKind::SelfCollision, actuators, obstacle: 0, point }
        } else {
            let p = h.pair - self.self_pairs.len();
            let (slot, k) = (p / self.arm_objects.len(), p % self.arm_objects.len());
            let packet = self.obstacles[slot].map_or(0, |o| o.packet);
            let actuators = actuators_of(objects[self.arm_objects[k]].frame, n);
            Collision { kind: CollisionKind::Obstacle, actuators, obstacle: packet, point }
        }
    }

    /// Pairs checked: the model's self pairs and the obstacle pairs of the set slots.
    pub(super) fn pair_counts(&self) -> (usize, usize) {
        let set = self.obstacles.iter().flatten().count();
        (self.self_pairs.len(), set * self.arm_objects.len())
    }
}
