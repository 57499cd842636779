//! The model's collision geometry: solids attached to its frames, and the pairs of them that are
//! never checked (an SRDF's `disable_collisions`).
//!
//! # Frames and units
//! Each [`CollisionObject`] rides on one frame of the model: [`Frame::Base`] (frame {0}),
//! [`Frame::Link`]`(i)` (the frame moved by joint `i`, 0-based), [`Frame::Tool`] (rigid on the
//! last link) or [`Frame::World`] (an obstacle in the arm's surroundings). Its `placement` is `frame ← shape` (m), the shape given in its own frame (see
//! [`Shape`]: a cylinder's axis and a capsule's segment along z, a box's full sides). The object's
//! world pose is `world ← frame` ([`crate::Data::frame_pose`]) times its placement.
//!
//! # Allowed pairs
//! A pair of objects is *checked* unless it is *allowed* (never in collision by construction:
//! parts of one link, neighbours that touch at their joint). Pairs are object indices `(i, j)`,
//! kept as `i < j`, sorted, without repeats. [`CollisionGeometry::allow_same_and_adjacent_frames`]
//! applies the presets' rule (same frame, or frames one joint apart; the tool counts as the last
//! link). Removing an object drops its pairs and renumbers the others.

use nalgebra::IsometryMatrix3;
use serde::{Deserialize, Serialize};

use super::Frame;
use crate::collision::{Shape, MAX_POSE_DISTANCE};
use crate::error::{bad_argument, Result};

/// A solid attached to a frame of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionObject {
    /// A name unique within its [`CollisionGeometry`] (the presets use the URDF link it comes from
    /// and the `<collision>`'s index in that link, e.g. `bravo_1013_base_link/1`).
    pub name: String,
    /// The frame the object rides on.
    pub frame: Frame,
    /// `frame ← shape`, m.
    pub placement: IsometryMatrix3<f64>,
    /// The solid, in its own frame.
    pub shape: Shape,
}

/// The collision objects of a model with `dof` joints and the pairs of them that are not checked.
/// Every method that changes it validates its input and leaves it unchanged on an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StoredGeometry")]
pub struct CollisionGeometry {
    dof: usize,
    objects: Vec<CollisionObject>,
    allowed: Vec<(usize, usize)>,
    /// Every pair not allowed, `i < j` in order: derived from the two above after each change (not
    /// stored), so that the queries walk a list instead of searching the allowed pairs per pair.
    #[serde(skip_serializing)]
    checked: Vec<(usize, usize)>,
}

/// A [`CollisionGeometry`] as stored (serde), checked on the way in.
#[derive(Deserialize)]
struct StoredGeometry {
    dof: usize,
    objects: Vec<CollisionObject>,
    allowed: Vec<(usize, usize)>,
}

impl TryFrom<StoredGeometry> for CollisionGeometry {
    type Error = crate::error::Error;

    fn try_from(g: StoredGeometry) -> Result<Self> {
        let mut geometry = CollisionGeometry { dof: g.dof, objects: g.objects, allowed: g.allowed, checked: Vec::new() };
        geometry.validate()?;
        geometry.derive_checked();
        Ok(geometry)
    }
}

/// The rigid body a frame belongs to: 0 the base (and the world, to which the base is bolted), `i + 1`
/// link `i`; the tool is rigid on the last link, so it shares its body.
fn body_of(frame: Frame, dof: usize) -> usize {
    match frame {
        Frame::Base | Frame::World => 0,
        Frame::Link(i) => i + 1,
        Frame::Tool => dof,
    }
}

/// True when frames `a` and `b` are on one rigid body or on bodies one joint apart. The world is the
/// base's body but has no joint to link 0: an obstacle beside the base is checked against link 0,
/// which can swing into it, and against every link after it.
fn same_or_adjacent_frames(a: Frame, b: Frame, dof: usize) -> bool {
    let (i, j) = (body_of(a, dof), body_of(b, dof));
    let world_to_chain = (a == Frame::World && j > 0) || (b == Frame::World && i > 0);
    i.abs_diff(j) <= 1 && !world_to_chain
}

/// Checks a placement: finite, a proper rotation (to 1e-9), within [`MAX_POSE_DISTANCE`] of the
/// frame's origin.
fn check_placement(what: &str, placement: &IsometryMatrix3<f64>) -> Result<()> {
    let r = placement.rotation.matrix();
    let t = &placement.translation.vector;
    if let Some(v) = r.iter().chain(t.iter()).find(|v| !v.is_finite()) {
        return Err(bad_argument(what, format!("expected a finite placement, got the value {v}")));
    }
    // A rotation built unchecked (or read from a file) may not be one.
    let off = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if off > 1e-9 || r.determinant() <= 0.0 {
        return Err(bad_argument(
            what,
            format!("expected a rotation (orthonormal, determinant +1), got one with |RᵀR − I| = {off:e} and det {}", r.determinant()),
        ));
    }
    let distance = t.norm();
    if distance > MAX_POSE_DISTANCE {
        return Err(bad_argument(
            what,
            format!("expected a placement within {MAX_POSE_DISTANCE} m of its frame, got one {distance} m away (a length in mm?)"),
        ));
    }
    Ok(())
}

impl CollisionGeometry {
    /// No objects, for a model of `dof` joints (the frames [`Frame::Link`]`(0..dof)` exist).
    pub fn new(dof: usize) -> Self {
        CollisionGeometry { dof, objects: Vec::new(), allowed: Vec::new(), checked: Vec::new() }
    }

    /// Rebuilds the list of checked pairs after the objects or the allowed pairs changed.
    fn derive_checked(&mut self) {
        let n = self.objects.len();
        let allowed = &self.allowed;
        self.checked = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).filter(|p| allowed.binary_search(p).is_err()).collect();
    }

    /// The number of joints of the model whose frames the objects ride on.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The objects, in the order they were added (their indices are the pairs' indices).
    pub fn objects(&self) -> &[CollisionObject] {
        &self.objects
    }

    /// The number of objects.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// True when there are no objects.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The index of the object called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// The allowed (unchecked) pairs `(i, j)`, `i < j`, sorted.
    pub fn allowed_pairs(&self) -> &[(usize, usize)] {
        &self.allowed
    }

    /// True when the pair of objects `i` and `j` (either order) is allowed, i.e. not checked.
    pub fn is_allowed(&self, i: usize, j: usize) -> bool {
        self.allowed.binary_search(&(i.min(j), i.max(j))).is_ok()
    }

    /// The checked pairs `(i, j)`, `i < j`, in order: every pair that is not allowed. No allocation.
    pub fn checked_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.checked.iter().copied()
    }

    /// The number of checked pairs.
    pub fn checked_pair_count(&self) -> usize {
        self.checked.len()
    }

    fn check_frame(&self, what: &str, frame: Frame) -> Result<()> {
        match frame {
            Frame::Link(i) if i >= self.dof => Err(bad_argument(
                what,
                format!("expected a frame of the model (the base, link 0..{} or the tool), got link {i}", self.dof.saturating_sub(1)),
            )),
            _ => Ok(()),
        }
    }

    fn check_object(&self, what: &str, object: &CollisionObject) -> Result<()> {
        if object.name.trim().is_empty() {
            return Err(bad_argument(what, "expected a non-empty name, got an empty one"));
        }
        let what = format!("{what} '{}'", object.name);
        self.check_frame(&format!("{what} frame"), object.frame)?;
        check_placement(&format!("{what} placement"), &object.placement)?;
        object.shape.validate(&format!("{what} shape"))
    }

    fn check_pair(&self, what: &str, i: usize, j: usize) -> Result<()> {
        let n = self.objects.len();
        if i >= n || j >= n {
            return Err(bad_argument(what, format!("expected object indices below {n} (the number of objects), got ({i}, {j})")));
        }
        if i == j {
            return Err(bad_argument(what, format!("expected two different objects, got ({i}, {j})")));
        }
        Ok(())
    }

    /// Adds `object` (validated: a new non-empty name, a frame of the model, a finite proper
    /// placement within 10 km, a valid shape); returns its index. Its pairs are checked until allowed.
    pub fn add(&mut self, object: CollisionObject) -> Result<usize> {
        self.check_object("collision object", &object)?;
        if self.index_of(&object.name).is_some() {
            return Err(bad_argument("collision object", format!("expected a new name, got '{}', which is taken", object.name)));
        }
        self.objects.push(object);
        self.derive_checked();
        Ok(self.objects.len() - 1)
    }

    fn find(&self, what: &str, name: &str) -> Result<usize> {
        self.index_of(name)
            .ok_or_else(|| bad_argument(what, format!("expected the name of a collision object, got '{name}', which is none")))
    }

    /// Removes the object called `name` and returns it; its allowed pairs go, the other objects'
    /// indices above it move down by one.
    pub fn remove(&mut self, name: &str) -> Result<CollisionObject> {
        let k = self.find("name", name)?;
        let renumber = |i: usize| if i > k { i - 1 } else { i };
        self.allowed = self.allowed.iter().filter(|&&(i, j)| i != k && j != k).map(|&(i, j)| (renumber(i), renumber(j))).collect();
        let removed = self.objects.remove(k);
        self.derive_checked();
        Ok(removed)
    }

    /// Moves the object called `name` onto `frame` at `placement` (`frame ← shape`, m): a camera
    /// clamped to a link, a tool held in the jaws. Its allowed pairs are kept.
    pub fn attach(&mut self, name: &str, frame: Frame, placement: IsometryMatrix3<f64>) -> Result<()> {
        let k = self.find("name", name)?;
        self.check_frame("frame", frame)?;
        check_placement("placement", &placement)?;
        self.objects[k].frame = frame;
        self.objects[k].placement = placement;
        Ok(())
    }

    /// Stops checking the pair of objects `i` and `j` (either order; allowing an allowed pair is no
    /// change).
    pub fn allow(&mut self, i: usize, j: usize) -> Result<()> {
        self.check_pair("pair", i, j)?;
        let pair = (i.min(j), i.max(j));
        if let Err(at) = self.allowed.binary_search(&pair) {
            self.allowed.insert(at, pair);
            if let Ok(at) = self.checked.binary_search(&pair) {
                self.checked.remove(at);
            }
        }
        Ok(())
    }

    /// Checks the pair of objects `i` and `j` again (either order; a checked pair stays checked).
    pub fn disallow(&mut self, i: usize, j: usize) -> Result<()> {
        self.check_pair("pair", i, j)?;
        let pair = (i.min(j), i.max(j));
        if let Ok(at) = self.allowed.binary_search(&pair) {
            self.allowed.remove(at);
            if let Err(at) = self.checked.binary_search(&pair) {
                self.checked.insert(at, pair);
            }
        }
        Ok(())
    }

    /// Allows every pair of objects on the same rigid body or on bodies one joint apart (the base
    /// and link 0, link `i` and link `i + 1`; the tool is part of the last link; world objects are
    /// on the base's body but not next to link 0): the parts of one link overlap, neighbours touch
    /// at their joint by construction, and objects fixed to the world and the base never move
    /// relative to each other.
    pub fn allow_same_and_adjacent_frames(&mut self) {
        for k in 0..self.objects.len() {
            self.allow_same_and_adjacent_frames_of(k);
        }
    }

    /// [`CollisionGeometry::allow_same_and_adjacent_frames`] for the pairs of object `k` only: what
    /// a newly added object needs (an object index out of range is no change).
    pub fn allow_same_and_adjacent_frames_of(&mut self, k: usize) {
        for other in 0..self.objects.len() {
            if other != k && k < self.objects.len() && self.same_or_adjacent(k, other) {
                // In range and distinct by construction.
                let _ = self.allow(k, other);
            }
        }
    }

    /// True when objects `i` and `j` are on the same rigid body or on bodies one joint apart (see
    /// [`CollisionGeometry::allow_same_and_adjacent_frames`]).
    pub fn same_or_adjacent(&self, i: usize, j: usize) -> bool {
        same_or_adjacent_frames(self.objects[i].frame, self.objects[j].frame, self.dof)
    }

    /// Checks everything again (after deserialising, or against a model of `dof` joints with
    /// [`CollisionGeometry::validate_for`]).
    pub fn validate(&self) -> Result<()> {
        for (k, object) in self.objects.iter().enumerate() {
            self.check_object(&format!("collision object {k}"), object)?;
            if let Some(other) = self.objects[..k].iter().position(|o| o.name == object.name) {
                return Err(bad_argument(
                    format!("collision object {k}"),
                    format!("expected a unique name, got '{}', the name of object {other} too", object.name),
                ));
            }
        }
        for (p, &(i, j)) in self.allowed.iter().enumerate() {
            self.check_pair(&format!("allowed pair {p}"), i, j)?;
            if i > j || (p > 0 && self.allowed[p - 1] >= (i, j)) {
                return Err(bad_argument(
                    format!("allowed pair {p}"),
                    format!(
                        "expected pairs (i, j) with i < j, sorted and without repeats, got ({i}, {j}) after {:?}",
                        self.allowed.get(p.wrapping_sub(1))
                    ),
                ));
            }
        }
        Ok(())
    }

    /// [`CollisionGeometry::validate`], and that the geometry is for a model of `dof` joints.
    pub fn validate_for(&self, dof: usize) -> Result<()> {
        if self.dof != dof {
            return Err(bad_argument(
                "collision geometry",
                format!("expected the frames of a model of {dof} joints, got geometry for {} joints", self.dof),
            ));
        }
        self.validate()
    }
}
