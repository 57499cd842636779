//! The presets' collision geometry (the manufacturer's URDF primitives, `model/presets/urdf_collision.rs`)
//! and the checks of `CollisionGeometry`'s methods. Each test has a negative check: a changed input
//! must make it fail.

mod support;

use std::collections::BTreeSet;

use bravo7::collision::{signed_distance, Shape};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::presets;
use bravo7::model::{CollisionGeometry, CollisionObject};
use bravo7::random::Rng;
use bravo7::{Data, Frame, Model};
use nalgebra::{IsometryMatrix3, Translation3};

/// Objects per frame (base, link 0, link 1, …), counted by hand in the URDFs: each `<collision>` of
/// a link, on the frame of the last arm joint before that link (the jaws on the last link).
///   MK1 bravo_7_example.urdf: base_link 3 | 1013_base 2 | 1013_joint 1 + 1026_0_base 2 + 1030 (the
///   upper-arm tube) 6 | 1026_0_joint 1 | 1026_1_joint 1 + 1023_0_base 2 | 1023_0_joint 1 |
///   1023_1_joint 1 + 1028 1 + jaw base 1 + two fingers.
///   MK2 bravo_7_example.urdf: as MK1 but two cylinders in each of 1013_joint, 1026_0_joint,
///   1023_0_joint (1038 for 1028). FT xacro: the MK2's and the sensor 1070 on the last link.
///   Bravo 5 MK2: the MK2's base, shoulder, upper arm, then 1023_0_joint 2 and the wrist and jaws.
///   Alpha 5: m3_inline 1 | m2_1_1 1 | m2_joint 3 | m2_1_2 1 | m1 1 + two jaws.
const COUNTS: [(&str, &[usize]); 6] = [
    ("thesis", &[3, 2, 9, 1, 3, 1, 5]),
    ("bravo7", &[3, 2, 9, 1, 3, 1, 5]),
    ("bravo7_mk2", &[3, 2, 10, 2, 3, 2, 5]),
    ("bravo7_mk2_ft", &[3, 2, 10, 2, 3, 2, 6]),
    ("bravo5_mk2", &[3, 2, 10, 2, 5]),
    ("alpha5", &[1, 1, 3, 1, 3]),
];

fn preset(name: &str) -> Model {
    presets::by_name(name).unwrap().unwrap()
}

/// 0 for the base, `i + 1` for link `i`, `dof` for the tool (rigid on the last link).
fn body(frame: Frame, dof: usize) -> usize {
    match frame {
        Frame::Base => 0,
        Frame::Link(i) => i + 1,
        Frame::Tool => dof,
        Frame::World => panic!("the presets carry no world objects"),
    }
}

/// Objects per body of a geometry, for comparison with [`COUNTS`].
fn counts(g: &CollisionGeometry) -> Vec<usize> {
    let mut c = vec![0; g.dof() + 1];
    for o in g.objects() {
        c[body(o.frame, g.dof())] += 1;
    }
    c
}

#[test]
fn every_preset_carries_its_urdfs_primitives_on_frames_it_has() {
    for (name, expected) in COUNTS {
        let model = preset(name);
        let g = model.collision_geometry();
        assert_eq!(g.dof(), model.dof(), "{name}");
        for o in g.objects() {
            if let Frame::Link(i) = o.frame {
                assert!(i < model.dof(), "{name}: {} on link {i} of a {}-joint model", o.name, model.dof());
            }
            assert!(matches!(o.shape, Shape::Cylinder { .. } | Shape::Cuboid { .. }), "{name}: {} is a {}", o.name, o.shape.kind());
            // Every primitive is within the arm's reach of its frame (the longest link is ~0.3 m).
            assert!(o.placement.translation.vector.norm() < 0.35, "{name}: {} at {}", o.name, o.placement.translation.vector);
        }
        assert_eq!(counts(g), expected, "{name}: objects per frame");
    }
    // The thesis models the same arm as bravo7: the same objects.
    assert_eq!(preset("thesis").collision_geometry().objects(), preset("bravo7").collision_geometry().objects());
    // The counts can fail: one object moved to the next frame changes them.
    let mut g = preset("alpha5").collision_geometry().clone();
    let name = g.objects()[0].name.clone();
    g.attach(&name, Frame::Link(0), IsometryMatrix3::identity()).unwrap();
    assert_ne!(counts(&g), COUNTS[5].1);
}

/// The pairs each preset allows beyond the same-or-adjacent-frame rule, by object name: those in
/// contact at the rest pose or in every one of 10,000 random states. Measured by the test below:
/// none, for every preset (no pair two or more joints apart touches at the rest pose, and every such
/// pair is apart in some random state).
fn measured_contacts(_name: &str) -> Vec<(&'static str, &'static str)> {
    Vec::new()
}

/// A set of object pairs `(i, j)`, `i < j`.
type Pairs = BTreeSet<(usize, usize)>;

/// Objects `(i, j)` not allowed by the frame rule that touch or overlap at the rest pose, and those
/// that do in every one of `states` seeded random states.
fn contacts(model: &Model, states: usize, seed: u64) -> (Pairs, Pairs) {
    let g = model.collision_geometry();
    let objects = g.objects();
    let rule: Vec<(usize, usize)> =
        (0..g.len()).flat_map(|i| (i + 1..g.len()).map(move |j| (i, j))).filter(|&(i, j)| !g.same_or_adjacent(i, j)).collect();
    let mut data = Data::new(model);
    let mut poses = Vec::new();
    let touching = |poses: &[IsometryMatrix3<f64>], (i, j): (usize, usize)| {
        signed_distance(&objects[i].shape, &poses[i], &objects[j].shape, &poses[j]).unwrap().distance <= 0.0
    };
    object_poses(model, &mut data, &rest(model), &mut poses);
    let at_rest: BTreeSet<_> = rule.iter().copied().filter(|&p| touching(&poses, p)).collect();
    let mut always: BTreeSet<_> = rule.iter().copied().collect();
    let mut rng = Rng::new(seed);
    for _ in 0..states {
        if always.is_empty() {
            break;
        }
        object_poses(model, &mut data, &support::random_q(model, &mut rng), &mut poses);
        always.retain(|&p| touching(&poses, p));
    }
    (at_rest, always)
}

#[test]
fn the_measured_contacts_are_the_pairs_touching_at_rest_or_in_every_state() {
    for (name, _) in COUNTS {
        let model = preset(name);
        let g = model.collision_geometry();
        let (at_rest, always) = contacts(&model, 10_000, 22);
        let named = |set: &BTreeSet<(usize, usize)>| -> BTreeSet<(String, String)> {
            set.iter().map(|&(i, j)| (g.objects()[i].name.clone(), g.objects()[j].name.clone())).collect()
        };
        let measured: BTreeSet<(String, String)> = named(&at_rest).union(&named(&always)).cloned().collect();
        let shipped: BTreeSet<(String, String)> = measured_contacts(name).iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
        assert_eq!(shipped, measured, "{name}: at rest {:?}, always {:?}", named(&at_rest), named(&always));
    }
    // The measurement can fail: a checked object moved (on its own frame) onto another at the rest
    // pose is in contact there.
    let model = preset("alpha5");
    let mut g = model.collision_geometry().clone();
    let (i, j) = g.checked_pairs().next().unwrap();
    let mut data = Data::new(&model);
    let mut poses = Vec::new();
    object_poses(&model, &mut data, &rest(&model), &mut poses);
    let onto = data.frame_pose(&model, g.objects()[i].frame).inverse() * poses[j];
    g.attach(&g.objects()[i].name.clone(), g.objects()[i].frame, onto).unwrap();
    let (at_rest, _) = contacts(&model.with_collision_geometry(g).unwrap(), 10, 1);
    assert!(at_rest.contains(&(i, j)), "{at_rest:?}");
}

/// The allowed pairs the rule gives: objects on one body or on bodies one joint apart, and the
/// measured contacts.
fn expected_allowed(name: &str, g: &CollisionGeometry) -> BTreeSet<(usize, usize)> {
    let mut set = BTreeSet::new();
    let n = g.len();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (body(g.objects()[i].frame, g.dof()), body(g.objects()[j].frame, g.dof()));
            if a.abs_diff(b) <= 1 {
                set.insert((i, j));
            }
        }
    }
    for (a, b) in measured_contacts(name) {
        let (i, j) = (g.index_of(a).unwrap(), g.index_of(b).unwrap());
        set.insert((i.min(j), i.max(j)));
    }
    set
}

#[test]
fn the_allowed_pairs_are_the_same_and_adjacent_frames_and_the_measured_contacts() {
    for (name, _) in COUNTS {
        let g = preset(name).collision_geometry().clone();
        let allowed: BTreeSet<(usize, usize)> = g.allowed_pairs().iter().copied().collect();
        assert_eq!(allowed, expected_allowed(name, &g), "{name}");
        assert_eq!(g.checked_pairs().count(), g.len() * (g.len() - 1) / 2 - allowed.len(), "{name}");
        assert!(g.checked_pairs().all(|(i, j)| !allowed.contains(&(i, j))));
        // The comparison can fail: one pair disallowed more is seen.
        let mut changed = g.clone();
        let (i, j) = g.allowed_pairs()[0];
        changed.disallow(i, j).unwrap();
        let after: BTreeSet<(usize, usize)> = changed.allowed_pairs().iter().copied().collect();
        assert_ne!(after, expected_allowed(name, &changed), "{name}");
    }
}

/// World poses of every object at `q`.
fn object_poses(model: &Model, data: &mut Data, q: &[f64], out: &mut Vec<IsometryMatrix3<f64>>) {
    forward_kinematics(model, data, q).unwrap();
    out.clear();
    out.extend(model.collision_geometry().objects().iter().map(|o| data.frame_pose(model, o.frame) * o.placement));
}

/// The closest checked pair at `q`: (distance, i, j).
fn closest_checked(model: &Model, g: &CollisionGeometry, data: &mut Data, q: &[f64]) -> (f64, usize, usize) {
    let mut poses = Vec::new();
    object_poses(model, data, q, &mut poses);
    let objects = g.objects();
    g.checked_pairs()
        .map(|(i, j)| (signed_distance(&objects[i].shape, &poses[i], &objects[j].shape, &poses[j]).unwrap().distance, i, j))
        .fold((f64::INFINITY, 0, 0), |best, d| if d.0 < best.0 { d } else { best })
}

/// The rest pose: the middle of every joint's limits ([`Model::mid_range`]), the arm stretched
/// out. Neither the readings' zero nor the virtual arm's boot posture (`q = 0` moved inside the
/// limits) is one: both fold the Bravos onto themselves (the upper arm along the base's boxes).
fn rest(model: &Model) -> Vec<f64> {
    model.mid_range()
}

#[test]
fn no_preset_is_in_self_collision_at_its_rest_pose_by_the_checked_pairs() {
    for (name, _) in COUNTS {
        let model = preset(name);
        let g = model.collision_geometry();
        let mut data = Data::new(&model);
        let (d, i, j) = closest_checked(&model, g, &mut data, &rest(&model));
        assert!(d > 0.0, "{name}: {} and {} at {d} m", g.objects()[i].name, g.objects()[j].name);
        // The check can fail: the closest pair's first object moved onto the second is a collision.
        let mut moved = g.clone();
        let mut poses = Vec::new();
        object_poses(&model, &mut data, &rest(&model), &mut poses);
        let target = data.frame_pose(&model, g.objects()[i].frame).inverse() * poses[j];
        moved.attach(&g.objects()[i].name.clone(), g.objects()[i].frame, target).unwrap();
        let moved_model = model.clone().with_collision_geometry(moved.clone()).unwrap();
        let (d_moved, _, _) = closest_checked(&moved_model, &moved, &mut data, &rest(&model));
        assert!(d_moved < 0.0, "{name}: {d_moved}");
    }
}

fn cylinder(name: &str, frame: Frame) -> CollisionObject {
    CollisionObject { name: name.into(), frame, placement: IsometryMatrix3::identity(), shape: Shape::cylinder(0.04, 0.1).unwrap() }
}

#[test]
fn adding_removing_attaching_and_allowing_validate_and_name_what_is_wrong() {
    let mut g = CollisionGeometry::new(4);
    assert_eq!(g.add(cylinder("a", Frame::Base)).unwrap(), 0);
    assert_eq!(g.add(cylinder("b", Frame::Link(3))).unwrap(), 1);
    assert_eq!(g.add(cylinder("c", Frame::Tool)).unwrap(), 2);
    let before = g.clone();
    let error = g.add(cylinder("d", Frame::Link(4))).unwrap_err().to_string();
    assert!(error.contains("'d' frame") && error.contains("link 4") && error.contains("link 0..3"), "{error}");
    let error = g.add(cylinder("a", Frame::Link(1))).unwrap_err().to_string();
    assert!(error.contains("'a'") && error.contains("taken"), "{error}");
    let error = g.add(cylinder(" ", Frame::Link(1))).unwrap_err().to_string();
    assert!(error.contains("non-empty name"), "{error}");
    let mut far = cylinder("far", Frame::Base);
    far.placement = IsometryMatrix3::from_parts(Translation3::new(2e4, 0.0, 0.0), far.placement.rotation);
    let error = g.add(far).unwrap_err().to_string();
    assert!(error.contains("'far' placement") && error.contains("20000"), "{error}");
    let mut nan = cylinder("nan", Frame::Base);
    nan.placement.translation.vector.y = f64::NAN;
    assert!(g.add(nan).unwrap_err().to_string().contains("'nan' placement"));
    let mut bad = cylinder("bad", Frame::Base);
    bad.shape = Shape::Cylinder { radius: -0.01, length: 0.1 };
    let error = g.add(bad).unwrap_err().to_string();
    assert!(error.contains("'bad' shape") && error.contains("radius") && error.contains("-0.01"), "{error}");
    let error = g.allow(0, 3).unwrap_err().to_string();
    assert!(error.contains("pair") && error.contains("below 3") && error.contains("(0, 3)"), "{error}");
    assert!(g.allow(1, 1).unwrap_err().to_string().contains("two different objects"));
    assert!(g.attach("nobody", Frame::Base, IsometryMatrix3::identity()).unwrap_err().to_string().contains("'nobody'"));
    assert!(g.attach("a", Frame::Link(9), IsometryMatrix3::identity()).unwrap_err().to_string().contains("link 9"));
    assert!(g.remove("nobody").unwrap_err().to_string().contains("'nobody'"));
    assert_eq!(g, before, "a refused change leaves the geometry as it was");

    g.allow(2, 0).unwrap();
    g.allow(1, 2).unwrap();
    g.allow(0, 2).unwrap(); // again: no change
    assert_eq!(g.allowed_pairs(), [(0, 2), (1, 2)]);
    assert!(g.is_allowed(2, 1) && !g.is_allowed(0, 1));
    assert_eq!(g.checked_pairs().collect::<Vec<_>>(), [(0, 1)]);
    // Removing "a" drops (0, 2) and renumbers (1, 2) to (0, 1).
    let removed = g.remove("a").unwrap();
    assert_eq!(removed.name, "a");
    assert_eq!(g.allowed_pairs(), [(0, 1)]);
    assert_eq!(g.objects()[0].name, "b");
    g.disallow(1, 0).unwrap();
    assert!(g.allowed_pairs().is_empty());
    g.attach("c", Frame::Link(2), IsometryMatrix3::translation(0.0, 0.0, 0.05)).unwrap();
    assert_eq!((g.objects()[1].frame, g.objects()[1].placement.translation.vector.z), (Frame::Link(2), 0.05));
    // The rule: link 3 (body 4) and link 2 (body 3) are adjacent.
    g.allow_same_and_adjacent_frames();
    assert_eq!(g.allowed_pairs(), [(0, 1)]);
    assert!(g.same_or_adjacent(0, 1));
}

#[test]
fn world_obstacles_are_checked_against_every_link_but_not_against_the_base_or_each_other() {
    let mut g = CollisionGeometry::new(6);
    let names = ["base", "world_a", "world_b", "link0", "link1", "tool"];
    let frames = [Frame::Base, Frame::World, Frame::World, Frame::Link(0), Frame::Link(1), Frame::Tool];
    for (name, frame) in names.iter().zip(frames) {
        g.add(cylinder(name, frame)).unwrap();
    }
    g.allow_same_and_adjacent_frames();
    // Fixed to each other: base–world and world–world; the chain's neighbours: base–link0, link0–link1.
    assert_eq!(g.allowed_pairs(), [(0, 1), (0, 2), (0, 3), (1, 2), (3, 4)]);
    // The obstacles are checked against link 0 (which swings by the base) and everything after it.
    let checked: Vec<_> = g.checked_pairs().filter(|&(i, j)| i == 1 || j == 1).collect();
    assert_eq!(checked, [(1, 3), (1, 4), (1, 5)]);
    // One object's rule alone gives the same pairs as the whole rule, for that object.
    let mut one = g.clone();
    for &(i, j) in g.allowed_pairs() {
        one.disallow(i, j).unwrap();
    }
    one.allow_same_and_adjacent_frames_of(1);
    assert_eq!(one.allowed_pairs(), [(0, 1), (1, 2)]);
    // The world frame's pose is the identity whatever the model's base transform.
    let model = preset("bravo7");
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &[0.3; 6]).unwrap();
    assert_eq!(data.frame_pose(&model, Frame::World), IsometryMatrix3::identity());
}

/// The checked pairs (kept as a list, updated by every change) are every pair the allowed list does
/// not hold, after any sequence of adds, removals, allows and disallows, and after a serde trip.
#[test]
fn the_checked_pairs_follow_every_change() {
    let mut rng = Rng::new(83);
    let mut g = preset("bravo7").collision_geometry().clone();
    let frames = [Frame::Base, Frame::World, Frame::Link(2), Frame::Link(5), Frame::Tool];
    let expected = |g: &CollisionGeometry| -> Vec<(usize, usize)> {
        let n = g.len();
        (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).filter(|p| !g.allowed_pairs().contains(p)).collect()
    };
    for step in 0..400 {
        let n = g.len();
        match rng.next_u64() % 4 {
            0 => {
                let frame = frames[(rng.next_u64() % 5) as usize];
                let k = g.add(cylinder(&format!("extra{step}"), frame)).unwrap();
                if rng.next_u64().is_multiple_of(2) {
                    g.allow_same_and_adjacent_frames_of(k);
                }
            }
            1 if n > 3 => {
                let name = g.objects()[(rng.next_u64() % n as u64) as usize].name.clone();
                g.remove(&name).unwrap();
            }
            2 => g.allow((rng.next_u64() % n as u64) as usize, (rng.next_u64() % n as u64) as usize).unwrap_or(()),
            _ => g.disallow((rng.next_u64() % n as u64) as usize, (rng.next_u64() % n as u64) as usize).unwrap_or(()),
        }
        assert_eq!(g.checked_pairs().collect::<Vec<_>>(), expected(&g), "after step {step}");
        assert_eq!(g.checked_pair_count(), expected(&g).len());
    }
    let back: CollisionGeometry = postcard::from_bytes(&postcard::to_stdvec(&g).unwrap()).unwrap();
    assert_eq!(back.checked_pairs().collect::<Vec<_>>(), expected(&g));
    assert_eq!(back, g);
}

#[test]
fn a_model_takes_only_geometry_for_its_own_frames() {
    let model = preset("bravo5_mk2");
    let six = preset("bravo7").collision_geometry().clone();
    let error = model.clone().with_collision_geometry(six).unwrap_err().to_string();
    assert!(error.contains("collision geometry") && error.contains("4 joints") && error.contains("6 joints"), "{error}");
    let mut g = model.collision_geometry().clone();
    g.add(cylinder("camera", Frame::Link(2))).unwrap();
    let with_camera = model.clone().with_collision_geometry(g).unwrap();
    assert_eq!(with_camera.collision_geometry().len(), model.collision_geometry().len() + 1);
    assert_ne!(with_camera, model);
    // A model read from its own URDF carries its objects (tests/urdf.rs checks them); one read from a
    // URDF without collisions has none.
    let urdf = bravo7::model::urdf::from_urdf_str(&model.to_urdf(), None, Some("tool")).unwrap();
    assert!(urdf.collision_geometry().len() == model.collision_geometry().len() && urdf.collision_geometry().dof() == 4);
    let bare = model.clone().with_collision_geometry(CollisionGeometry::new(4)).unwrap();
    let urdf = bravo7::model::urdf::from_urdf_str(&bare.to_urdf(), None, Some("tool")).unwrap();
    assert!(urdf.collision_geometry().is_empty() && urdf.collision_geometry().dof() == 4);
}

#[test]
fn the_geometry_survives_a_serde_round_trip_and_a_tampered_one_is_refused() {
    for (name, _) in COUNTS {
        let model = preset(name);
        let bytes = postcard::to_stdvec(&model).unwrap();
        let back: Model = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back.collision_geometry(), model.collision_geometry(), "{name}");
        assert_eq!(back, model, "{name}");
    }
    // A geometry whose allowed pair points past its objects is refused on the way in.
    let mut g = CollisionGeometry::new(2);
    g.add(cylinder("a", Frame::Base)).unwrap();
    g.add(cylinder("b", Frame::Link(1))).unwrap();
    g.allow(0, 1).unwrap();
    let mut bytes = postcard::to_stdvec(&g).unwrap();
    assert_eq!(postcard::from_bytes::<CollisionGeometry>(&bytes).unwrap(), g);
    // The last two bytes are the pair's indices (postcard varints): make it (0, 7).
    let last = bytes.len() - 1;
    assert_eq!(bytes[last], 1);
    bytes[last] = 7;
    assert!(postcard::from_bytes::<CollisionGeometry>(&bytes).is_err());
}

/// The link pairs of `to_srdf`'s `<disable_collisions>`, read from the text.
fn disabled_link_pairs(srdf: &str) -> BTreeSet<(String, String)> {
    let value = |line: &str, key: &str| line.split(&format!("{key}=\"")).nth(1).and_then(|r| r.split('"').next()).unwrap().to_string();
    srdf.lines().filter(|l| l.contains("<disable_collisions")).map(|l| (value(l, "link1"), value(l, "link2"))).collect()
}

/// The link `to_urdf` writes an object on `frame` into.
fn urdf_link(frame: Frame) -> String {
    match frame {
        Frame::Base => "frame0".into(),
        Frame::Link(i) => format!("frame{}", i + 1),
        Frame::Tool => "tool".into(),
        Frame::World => unreachable!(),
    }
}

#[test]
fn the_srdf_holds_exactly_the_allowed_pairs_of_the_presets() {
    for (name, _) in COUNTS {
        let model = preset(name);
        let g = model.collision_geometry();
        let disabled = disabled_link_pairs(&model.to_srdf());
        // What an SRDF reader allows: pairs on one link (never checked) and pairs on disabled links.
        let objects = g.objects();
        let read_allowed: BTreeSet<(usize, usize)> = (0..objects.len())
            .flat_map(|i| (i + 1..objects.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let (a, b) = (urdf_link(objects[i].frame), urdf_link(objects[j].frame));
                a == b || disabled.contains(&(a.clone(), b.clone())) || disabled.contains(&(b, a))
            })
            .collect();
        let allowed: BTreeSet<(usize, usize)> = g.allowed_pairs().iter().copied().collect();
        assert_eq!(read_allowed, allowed, "{name}");
        // Checking one allowed pair between two links again takes that link pair out, and says so.
        let (i, j) = *g.allowed_pairs().iter().find(|&&(i, j)| objects[i].frame != objects[j].frame).unwrap();
        let mut changed = g.clone();
        changed.disallow(i, j).unwrap();
        let srdf = model.clone().with_collision_geometry(changed).unwrap().to_srdf();
        let fewer = disabled_link_pairs(&srdf);
        assert_eq!(fewer.len() + 1, disabled.len(), "{name}");
        // Said in a comment when other object pairs between the two links are still allowed.
        let between =
            objects.iter().filter(|o| o.frame == objects[i].frame).count() * objects.iter().filter(|o| o.frame == objects[j].frame).count();
        assert_eq!(srdf.contains("<!-- 1 link pairs have some object pairs allowed and some checked"), between > 1, "{name}: {srdf}");
    }
}

#[test]
fn the_mjcf_holds_every_object_it_can_with_one_contact_pair_per_checked_pair() {
    use bravo7::collision::Shape;
    let model = preset("bravo7");
    let mut g = model.collision_geometry().clone();
    let placement = IsometryMatrix3::from_parts(Translation3::new(0.1, 0.2, -0.3), nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.0));
    let extra = [
        ("floor", Frame::World, Shape::half_space().unwrap()),
        ("tank", Frame::World, Shape::tank_wall(2.0).unwrap()),
        ("wall on a link", Frame::Link(2), Shape::half_space().unwrap()),
        ("rod", Frame::Tool, Shape::capsule(0.02, 0.3).unwrap()),
        ("ball", Frame::Base, Shape::sphere(0.05).unwrap()),
    ];
    for (name, frame, shape) in extra {
        let k = g.add(CollisionObject { name: name.into(), frame, placement, shape }).unwrap();
        g.allow_same_and_adjacent_frames_of(k);
    }
    let n = g.len();
    let model = model.with_collision_geometry(g.clone()).unwrap();
    let mjcf = model.to_mjcf();
    let geoms = mjcf.matches("<geom name=\"collision").count();
    assert_eq!(geoms, n - 2, "all but the tank wall and the link's half-space");
    assert!(mjcf.contains(&format!("<!-- collision object {} (a tank_wall) has no MuJoCo primitive", n - 4)), "{mjcf}");
    assert!(mjcf.contains(&format!("<!-- collision object {} (a half_space) is on a moving body", n - 3)), "{mjcf}");
    assert!(mjcf.contains(&format!("<geom name=\"collision{}\" type=\"plane\"", n - 5)));
    assert!(mjcf.contains(&format!("<geom name=\"collision{}\" type=\"capsule\" size=\"0.02 0.15\"", n - 2)));
    let written = |k: usize| k != n - 4 && k != n - 3;
    let pairs = g.checked_pairs().filter(|&(i, j)| written(i) && written(j)).count();
    assert_eq!(mjcf.matches("<pair geom1=").count(), pairs);
    // The URDF holds the same objects but the world's and the half-space, the capsule as three.
    let urdf = model.to_urdf();
    assert_eq!(urdf.matches("<collision ").count(), n - 3 + 2);
    for k in [n - 5, n - 4, n - 3] {
        assert!(urdf.contains(&format!("<!-- collision object {k} (")), "{k}");
    }
}
