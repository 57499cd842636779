//! The signed distance between shapes: its conventions checked on random placements of every pair
//! (symmetry, witness points on the surfaces by each shape's own implicit function written here,
//! `p_b − p_a = d n`, the derivative along random motions), hand-worked cases and the errors.

// `!(x < tol)` also fails on NaN, which is the point; the kinds are indexed by number on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use bravo7::collision::{signed_distance, PairDistance, Shape};
use bravo7::random::Rng;
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector4};

fn pose(t: [f64; 3], axis_angle: [f64; 3]) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(Translation3::new(t[0], t[1], t[2]), Rotation3::new(Vector3::from(axis_angle)))
}

fn random_rotation(rng: &mut Rng) -> Rotation3<f64> {
    // A uniformly random unit quaternion: a normalised Gaussian-like 4-vector (rejection in the ball).
    loop {
        let v = Vector4::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]));
            return q.to_rotation_matrix();
        }
    }
}

fn random_pose(rng: &mut Rng, spread: f64) -> IsometryMatrix3<f64> {
    let t = Vector3::new(rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-spread, spread));
    IsometryMatrix3::from_parts(Translation3::from(t), random_rotation(rng))
}

fn bounded(rng: &mut Rng, kind: usize) -> Shape {
    let r = rng.uniform(0.02, 0.15);
    let l = rng.uniform(0.02, 0.4);
    match kind {
        0 => Shape::sphere(r),
        1 => Shape::capsule(r, l),
        2 => Shape::cylinder(r, l),
        _ => Shape::cuboid([rng.uniform(0.02, 0.4), rng.uniform(0.02, 0.4), rng.uniform(0.02, 0.4)]),
    }
    .unwrap()
}

/// Each shape's signed distance function at a point of its own frame (independent of the code
/// under test: the textbook formulas).
fn sdf(shape: &Shape, p: &Vector3<f64>) -> f64 {
    match *shape {
        Shape::Sphere { radius } => p.norm() - radius,
        Shape::Capsule { radius, length } => {
            let z = p.z.clamp(-length / 2.0, length / 2.0);
            (p - Vector3::new(0.0, 0.0, z)).norm() - radius
        }
        Shape::Cylinder { radius, length } => {
            let (dr, dz) = (p.x.hypot(p.y) - radius, p.z.abs() - length / 2.0);
            dr.max(0.0).hypot(dz.max(0.0)) + dr.max(dz).min(0.0)
        }
        Shape::Cuboid { size } => {
            let q = p.abs() - size / 2.0;
            q.map(|x| x.max(0.0)).norm() + q.max().min(0.0)
        }
        Shape::HalfSpace => p.z,
        Shape::TankWall { radius } => radius - p.x.hypot(p.y),
    }
}

fn sdf_world(shape: &Shape, pose: &IsometryMatrix3<f64>, p: &Vector3<f64>) -> f64 {
    sdf(shape, &pose.inverse_transform_point(&(*p).into()).coords)
}

/// Every convention a result must meet; returns the first violation.
fn check(a: &Shape, pa: &IsometryMatrix3<f64>, b: &Shape, pb: &IsometryMatrix3<f64>, r: &PairDistance, tol: f64) -> Result<(), String> {
    if !((r.normal.norm() - 1.0).abs() < 1e-12) {
        return Err(format!("normal not unit: {}", r.normal));
    }
    let gap = r.point_b - r.point_a - r.distance * r.normal;
    if !(gap.norm() < 1e-12) {
        return Err(format!("p_b - p_a - d n = {gap}"));
    }
    let (sa, sb) = (sdf_world(a, pa, &r.point_a), sdf_world(b, pb, &r.point_b));
    if !(sa.abs() < tol && sb.abs() < tol) {
        return Err(format!("witness points off the surfaces: sdf_a {sa:e}, sdf_b {sb:e}"));
    }
    // The depth / clearance agrees with the witness points' signed distances into the other shape:
    // for separated solids each witness point is outside the other (by the distance).
    if r.distance > 1e-9 {
        let da = sdf_world(b, pb, &r.point_a);
        if !(da > 0.0 && (da - r.distance).abs() < tol) {
            return Err(format!("point_a is {da:e} from b, distance {}", r.distance));
        }
    }
    Ok(())
}

const KINDS: [&str; 4] = ["sphere", "capsule", "cylinder", "box"];

/// Overlapping pairs that run EPA on a cylinder (cylinder against capsule, cylinder or box): EPA on
/// curved cores iterates, so they are checked in tests of their own.
fn curved_epa(a: &Shape, b: &Shape, r: &PairDistance) -> bool {
    let gjk = |s: &Shape| matches!(s, Shape::Capsule { .. } | Shape::Cylinder { .. } | Shape::Cuboid { .. });
    let cylinder = matches!(a, Shape::Cylinder { .. }) || matches!(b, Shape::Cylinder { .. });
    cylinder && gjk(a) && gjk(b) && r.distance < 1e-9
}

/// Placements at three scales: deep overlaps, near contact, well apart.
fn placements(rng: &mut Rng, n: usize) -> Vec<(IsometryMatrix3<f64>, IsometryMatrix3<f64>)> {
    (0..n).map(|k| (random_pose(rng, 0.3), random_pose(rng, [0.1, 0.3, 1.0][k % 3]))).collect()
}

fn unbounded(rng: &mut Rng, k: usize) -> (Shape, IsometryMatrix3<f64>) {
    if k == 0 {
        (Shape::half_space().unwrap(), random_pose(rng, 0.3))
    } else {
        // A tank wall whose axis passes near the other shape, tilted anyhow.
        (Shape::tank_wall(rng.uniform(0.3, 1.5)).unwrap(), random_pose(rng, 0.3))
    }
}

#[test]
fn every_pair_meets_the_conventions_and_is_symmetric() {
    conventions(false);
}

/// The overlapping cylinder pairs that EPA handles on curved cores.
#[test]
fn overlapping_cylinder_pairs_meet_the_conventions() {
    conventions(true);
}

fn conventions(curved_only: bool) {
    let mut rng = Rng::new(22);
    let mut overlapping = 0;
    let mut total = 0;
    for ka in 0..4 {
        for kb in 0..6 {
            for (pa, pb) in placements(&mut rng, 3000) {
                let a = bounded(&mut rng, ka);
                let (b, pb) = if kb < 4 { (bounded(&mut rng, kb), pb) } else { unbounded(&mut rng, kb - 4) };
                let r = signed_distance(&a, &pa, &b, &pb).unwrap();
                if curved_epa(&a, &b, &r) != curved_only {
                    continue;
                }
                // Cylinders iterate (GJK/EPA): their witness points are off the curved surface by the
                // chord of EPA's last face (measured up to ~1.5e-8 m).
                let tol = if matches!(a, Shape::Cylinder { .. }) || matches!(b, Shape::Cylinder { .. }) { 1e-7 } else { 1e-12 };
                check(&a, &pa, &b, &pb, &r, tol)
                    .unwrap_or_else(|e| panic!("{} vs {}: {e}\n{a:?} {pa}\n{b:?} {pb}\n{r:?}", KINDS[ka], b.kind()));
                let s = signed_distance(&b, &pb, &a, &pa).unwrap();
                assert_eq!(
                    (s.distance, s.point_a, s.point_b, s.normal),
                    (r.distance, r.point_b, r.point_a, -r.normal),
                    "{} vs {}: not symmetric",
                    KINDS[ka],
                    b.kind()
                );
                overlapping += usize::from(r.distance < 0.0);
                total += 1;
                // The negative check: the same result against b moved by 1 mm along the normal
                // puts point_b off b's surface.
                let moved = Translation3::from(1e-3 * r.normal) * pb;
                assert!(check(&a, &pa, &b, &moved, &r, tol).is_err(), "a moved shape passed the checks");
            }
        }
    }
    // Both overlapping and separated placements were tried, in numbers.
    if !curved_only {
        assert!(overlapping > total / 5 && overlapping < total * 4 / 5, "{overlapping} of {total} overlap");
    }
}

#[test]
fn the_distance_changes_at_the_normal_speed_of_the_witness_points() {
    speeds(false);
}

/// The same for the overlapping cylinder pairs of EPA on curved cores (see [`curved_epa`]).
#[test]
fn overlapping_cylinder_pairs_change_at_the_normal_speed() {
    speeds(true);
}

fn speeds(curved_only: bool) {
    let mut rng = Rng::new(23);
    for ka in 0..4 {
        for kb in 0..6 {
            let mut worst: f64 = 0.0;
            for (pa, pb) in placements(&mut rng, 500) {
                let a = bounded(&mut rng, ka);
                let (b, pb) = if kb < 4 { (bounded(&mut rng, kb), pb) } else { unbounded(&mut rng, kb - 4) };
                let r = signed_distance(&a, &pa, &b, &pb).unwrap();
                if curved_epa(&a, &b, &r) != curved_only {
                    continue;
                }
                // b moves with linear velocity v (of its origin) and angular velocity w.
                let v = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                let w = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                let moved = |h: f64| {
                    let rot = Rotation3::new(h * w) * pb.rotation;
                    IsometryMatrix3::from_parts(Translation3::from(pb.translation.vector + h * v), rot)
                };
                let d = |h: f64| signed_distance(&a, &pa, &b, &moved(h)).unwrap().distance;
                let velocity = v + w.cross(&(r.point_b - pb.translation.vector));
                let predicted = r.normal.dot(&velocity);
                // Central differences at two steps: the distance has kinks (where the witness
                // feature changes), and a step may straddle one; the smaller step then agrees.
                // Curved pairs iterate to 1e-12 m, which the quotient divides by the step; the
                // truncation error is ~eps² / r² ~ 1e-8.
                let fds = [1e-5, 1e-6].map(|eps| (d(eps) - d(-eps)) / (2.0 * eps));
                let err = fds.iter().map(|fd| (fd - predicted).abs()).fold(f64::INFINITY, f64::min);
                let fd = fds[0];
                // Cylinder pairs: GJK stops at a 1e-12 m bound gap, which leaves the normal off by
                // ~√(2 · 1e-12 m / r) ~ 5e-6 rad.
                let curved = matches!(a, Shape::Cylinder { .. }) || matches!(b, Shape::Cylinder { .. });
                let tol = if curved { 1e-4 } else { 2e-5 };
                assert!(
                    err < tol,
                    "{} vs {}: d' = {fds:?} by differences, nᵀv = {predicted}\n{a:?} {pa}\n{b:?} {pb}\n{r:?}",
                    KINDS[ka],
                    b.kind()
                );
                worst = worst.max(err);
                // Negative check: the prediction with the normal flipped is wrong (unless nᵀv ≈ 0).
                if predicted.abs() > 0.1 {
                    assert!((fd + predicted).abs() > 2e-5);
                }
            }
            println!(
                "{} vs {}: worst |d' − nᵀv| {worst:e}",
                KINDS[ka],
                ["sphere", "capsule", "cylinder", "box", "half_space", "tank_wall"][kb]
            );
        }
    }
}

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() < 1e-12
}

fn close_v(x: Vector3<f64>, y: [f64; 3]) -> bool {
    (x - Vector3::from(y)).norm() < 1e-12
}

#[test]
fn two_spheres() {
    let a = Shape::sphere(0.1).unwrap();
    let b = Shape::sphere(0.2).unwrap();
    // Centres 1 m apart along x: 1 − 0.1 − 0.2 = 0.7 m; witnesses at x = 0.1 and x = 1 − 0.2.
    let r = signed_distance(&a, &pose([0.0; 3], [0.3, 0.2, 0.1]), &b, &pose([1.0, 0.0, 0.0], [0.0; 3])).unwrap();
    assert!(close(r.distance, 0.7) && close_v(r.point_a, [0.1, 0.0, 0.0]) && close_v(r.point_b, [0.8, 0.0, 0.0]));
    assert!(close_v(r.normal, [1.0, 0.0, 0.0]));
    // Centres 0.25 m apart along y: 0.25 − 0.3 = −0.05 m; a's witness at y = 0.1 (inside b), b's at
    // y = 0.25 − 0.2 = 0.05.
    let r = signed_distance(&a, &pose([0.0; 3], [0.0; 3]), &b, &pose([0.0, 0.25, 0.0], [0.0; 3])).unwrap();
    assert!(close(r.distance, -0.05) && close_v(r.point_a, [0.0, 0.1, 0.0]) && close_v(r.point_b, [0.0, 0.05, 0.0]));
    // Negative check: b moved by 1 mm is not 0.7 m away.
    let r = signed_distance(&a, &pose([0.0; 3], [0.0; 3]), &b, &pose([1.001, 0.0, 0.0], [0.0; 3])).unwrap();
    assert!(!close(r.distance, 0.7));
}

#[test]
fn a_sphere_over_a_box_face_and_inside_a_box() {
    let sphere = Shape::sphere(0.05).unwrap();
    let cuboid = Shape::cuboid([0.4, 0.2, 0.1]).unwrap();
    // Box top face at z = 0.05; sphere centre at z = 0.2: 0.2 − 0.05 − 0.05 = 0.1 m, normal −z from
    // the sphere to the box, witnesses straight below the centre.
    let r = signed_distance(&sphere, &pose([0.1, 0.05, 0.2], [0.0; 3]), &cuboid, &IsometryMatrix3::identity()).unwrap();
    assert!(close(r.distance, 0.1) && close_v(r.normal, [0.0, 0.0, -1.0]));
    assert!(close_v(r.point_a, [0.1, 0.05, 0.15]) && close_v(r.point_b, [0.1, 0.05, 0.05]));
    // Centre inside at (0.17, 0, 0): nearest face x = 0.2 at 0.03 → −(0.03 + 0.05) = −0.08 m, the
    // box's witness on that face, the sphere's 0.05 beyond the centre on the far side (x = 0.12).
    let r = signed_distance(&cuboid, &IsometryMatrix3::identity(), &sphere, &pose([0.17, 0.0, 0.0], [0.0; 3])).unwrap();
    assert!(close(r.distance, -0.08) && close_v(r.normal, [1.0, 0.0, 0.0]));
    assert!(close_v(r.point_a, [0.2, 0.0, 0.0]) && close_v(r.point_b, [0.12, 0.0, 0.0]));
    // Negative check: the box moved 1 mm up is not 0.1 m below the sphere.
    let r = signed_distance(&sphere, &pose([0.1, 0.05, 0.2], [0.0; 3]), &cuboid, &pose([0.0, 0.0, 0.001], [0.0; 3])).unwrap();
    assert!(!close(r.distance, 0.1));
}

#[test]
fn parallel_capsules() {
    let c = Shape::capsule(0.05, 0.4).unwrap();
    // Both along z, 0.3 m apart in x, the second shifted by 0.1 m in z: the segments overlap for
    // z ∈ [−0.1, 0.2], clearance 0.3 − 2 · 0.05 = 0.2 m along +x.
    let r = signed_distance(&c, &IsometryMatrix3::identity(), &c, &pose([0.3, 0.0, 0.1], [0.0; 3])).unwrap();
    assert!(close(r.distance, 0.2) && close_v(r.normal, [1.0, 0.0, 0.0]));
    assert!(close(r.point_a.x, 0.05) && close(r.point_b.x, 0.25) && close(r.point_a.z, r.point_b.z));
    assert!((-0.1 - 1e-12..=0.2 + 1e-12).contains(&r.point_a.z));
    // Crossing at right angles, one along x, the other along y 0.06 m above: the segments are
    // 0.06 m apart along z, 0.06 − 0.1 = −0.04 m.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let r = signed_distance(&c, &pose([0.0; 3], [0.0, half_pi, 0.0]), &c, &pose([0.0, 0.0, 0.06], [half_pi, 0.0, 0.0])).unwrap();
    assert!(close(r.distance, -0.04) && close_v(r.normal, [0.0, 0.0, 1.0]));
    assert!(close_v(r.point_a, [0.0, 0.0, 0.05]) && close_v(r.point_b, [0.0, 0.0, 0.01]));
    // Negative check: moved 1 mm apart, the clearance is not 0.2 m.
    let r = signed_distance(&c, &IsometryMatrix3::identity(), &c, &pose([0.301, 0.0, 0.1], [0.0; 3])).unwrap();
    assert!(!close(r.distance, 0.2));
}

#[test]
fn a_capsule_and_a_cylinder_inside_the_tank_wall() {
    let wall = Shape::tank_wall(1.0).unwrap();
    let c = Shape::capsule(0.05, 0.4).unwrap();
    let half_pi = std::f64::consts::FRAC_PI_2;
    // Along x (rotated about y) at x = 0.5: its far end at x = 0.7, plus the radius: 1 − 0.75 =
    // 0.25 m, the wall's witness at x = 1, the normal −x (from the wall inwards).
    let r = signed_distance(&wall, &IsometryMatrix3::identity(), &c, &pose([0.5, 0.0, 0.3], [0.0, half_pi, 0.0])).unwrap();
    assert!(close(r.distance, 0.25) && close_v(r.normal, [-1.0, 0.0, 0.0]));
    assert!(close_v(r.point_a, [1.0, 0.0, 0.3]) && close_v(r.point_b, [0.75, 0.0, 0.3]));
    // Along y at x = 0.5: ends at (0.5, ±0.2), ρ = √(0.25 + 0.04) = 0.5385164807134504,
    // d = 1 − 0.5385164807134504 − 0.05 = 0.4114835192865496.
    let r = signed_distance(&wall, &IsometryMatrix3::identity(), &c, &pose([0.5, 0.0, 0.0], [half_pi, 0.0, 0.0])).unwrap();
    assert!(close(r.distance, 0.4114835192865496));
    // Pushed through the wall: along x at x = 0.9, far end ρ = 1.1 + 0.05: −0.15 m.
    let r = signed_distance(&wall, &IsometryMatrix3::identity(), &c, &pose([0.9, 0.0, 0.0], [0.0, half_pi, 0.0])).unwrap();
    assert!(close(r.distance, -0.15) && close_v(r.point_b, [1.15, 0.0, 0.0]));
    // A cylinder of radius 0.1, length 0.4, along x at x = 0.5: the rim at x = 0.7 is a circle of
    // radius 0.1 in the yz plane; its farthest points from the z axis are (0.7, ±0.1, z):
    // ρ = √(0.49 + 0.01) = 0.7071067811865476, d = 0.2928932188134524.
    let cyl = Shape::cylinder(0.1, 0.4).unwrap();
    let r = signed_distance(&wall, &IsometryMatrix3::identity(), &cyl, &pose([0.5, 0.0, 0.0], [0.0, half_pi, 0.0])).unwrap();
    assert!(close(r.distance, 0.2928932188134524), "{r:?}");
    // Negative check: the capsule moved 1 mm outwards is not 0.25 m from the wall.
    let r = signed_distance(&wall, &IsometryMatrix3::identity(), &c, &pose([0.501, 0.0, 0.3], [0.0, half_pi, 0.0])).unwrap();
    assert!(!close(r.distance, 0.25));
}

#[test]
fn a_tilted_cylinder_on_the_floor_and_two_overlapping_boxes() {
    let floor = Shape::half_space().unwrap();
    let cyl = Shape::cylinder(0.1, 0.4).unwrap();
    // Axis tilted 30° from vertical, centre at z = 0.3: the lowest point is the rim's lowest,
    // 0.2 cos 30° + 0.1 sin 30° = 0.2232050807568877 below the centre: d = 0.0767949192431123.
    let r = signed_distance(&cyl, &pose([0.0, 0.0, 0.3], [std::f64::consts::FRAC_PI_6, 0.0, 0.0]), &floor, &IsometryMatrix3::identity())
        .unwrap();
    assert!(close(r.distance, 0.0767949192431123) && close_v(r.normal, [0.0, 0.0, -1.0]));
    // Unit cubes offset by (0.9, 0.2, 0.1): overlaps 0.1, 0.8 and 0.9 along x, y, z; the least is
    // the depth: −0.1 m along +x.
    let cube = Shape::cuboid([1.0, 1.0, 1.0]).unwrap();
    let r = signed_distance(&cube, &IsometryMatrix3::identity(), &cube, &pose([0.9, 0.2, 0.1], [0.0; 3])).unwrap();
    assert!(close(r.distance, -0.1) && close_v(r.normal, [1.0, 0.0, 0.0]), "{r:?}");
    assert!(close(r.point_a.x, 0.5) && close(r.point_b.x, 0.4));
    // Negative check: moved 1 mm further in, the depth is not 0.1 m.
    let r = signed_distance(&cube, &IsometryMatrix3::identity(), &cube, &pose([0.899, 0.2, 0.1], [0.0; 3])).unwrap();
    assert!(!close(r.distance, -0.1));
}

#[test]
fn bad_sizes_far_poses_and_two_unbounded_shapes_are_errors_that_name_them() {
    let message = |r: bravo7::Result<Shape>| r.unwrap_err().to_string();
    let m = message(Shape::capsule(0.05, -1.0));
    assert!(m.contains("capsule") && m.contains("length") && m.contains("-1"), "{m}");
    let m = message(Shape::sphere(0.0));
    assert!(m.contains("sphere") && m.contains("radius") && m.contains("got 0"), "{m}");
    let m = message(Shape::cuboid([0.1, f64::NAN, 0.1]));
    assert!(m.contains("size[1]") && m.contains("NaN"), "{m}");
    assert!(message(Shape::tank_wall(f64::INFINITY)).contains("inf"));
    assert!(message(Shape::cylinder(-0.1, 0.2)).contains("radius"));
    let s = Shape::sphere(0.1).unwrap();
    let id = IsometryMatrix3::identity();
    let far = pose([10_001.0, 0.0, 0.0], [0.0; 3]);
    let m = signed_distance(&s, &id, &s, &far).unwrap_err().to_string();
    assert!(m.contains("pose_b") && m.contains("10001"), "{m}");
    // 10 km itself is allowed.
    assert!(signed_distance(&s, &pose([0.0, 10_000.0, 0.0], [0.0; 3]), &s, &id).is_ok());
    let m = signed_distance(&Shape::half_space().unwrap(), &id, &Shape::tank_wall(1.0).unwrap(), &id).unwrap_err().to_string();
    assert!(m.contains("half_space") && m.contains("tank_wall"), "{m}");
    // A shape built by hand with a bad size is refused by the query, naming the argument.
    let m = signed_distance(&s, &id, &Shape::Sphere { radius: -1.0 }, &id).unwrap_err().to_string();
    assert!(m.starts_with("b radius"), "{m}");
}

/// A rotation that maps axes onto axes (parallel faces and axes on purpose).
fn axis_rotation(rng: &mut Rng) -> Rotation3<f64> {
    let mut perm = [0usize, 1, 2];
    for i in (1..3).rev() {
        let j = ((rng.next_f64() * (i + 1) as f64) as usize).min(i);
        perm.swap(i, j);
    }
    let mut m = nalgebra::Matrix3::zeros();
    for i in 0..3 {
        m[(i, perm[i])] = if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
    }
    if m.determinant() < 0.0 {
        m.column_mut(0).neg_mut();
    }
    Rotation3::from_matrix_unchecked(m)
}

/// The farthest extent of a bounded shape along the unit `u` (its support function, the textbook
/// formulas), world frame.
fn extent(shape: &Shape, pose: &IsometryMatrix3<f64>, u: &Vector3<f64>) -> f64 {
    let l = pose.rotation.inverse() * u;
    let local = match *shape {
        Shape::Sphere { radius } => radius,
        Shape::Capsule { radius, length } => radius + 0.5 * length * l.z.abs(),
        Shape::Cylinder { radius, length } => radius * l.x.hypot(l.y) + 0.5 * length * l.z.abs(),
        Shape::Cuboid { size } => 0.5 * (size.x * l.x.abs() + size.y * l.y.abs() + size.z * l.z.abs()),
        Shape::HalfSpace | Shape::TankWall { .. } => unreachable!("bounded shapes only"),
    };
    local + u.dot(&pose.translation.vector)
}

/// The gap between a and b across the plane normal to the unit `n` (a below, b above): the signed
/// distance for the contact normal, less for any other direction.
fn gap_along(a: &Shape, pa: &IsometryMatrix3<f64>, b: &Shape, pb: &IsometryMatrix3<f64>, n: &Vector3<f64>) -> f64 {
    -extent(b, pb, &-n) - extent(a, pa, n)
}

/// Touching placements built as the coal test builds them: a random placement (a fifth with
/// axis-aligned rotations), b moved back along the normal by the distance. At contact the normal
/// must be a contact normal: the plane normal to it separates the two shapes (by their support
/// functions, written here), b moved by `+eps` along it is `eps` apart, and by `−eps` it is not
/// apart (it overlaps by at most `eps`; less where the normal is one of a vertex's or an edge's
/// cone of contact normals, as on boxes).
#[test]
fn touching_solids_get_the_contact_normal() {
    const EPS: f64 = 1e-6;
    let mut rng = Rng::new(24);
    let pairs = [(1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3), (0, 2), (0, 3)];
    for (ka, kb) in pairs {
        // Cylinder pairs iterate: near contact their distance is good to ~5e-7 m (measured: the
        // placements moved to contact are up to 5.4e-7 m apart by the code, and as much off in
        // the moved ones), which bounds both checks there. The other pairs are exact.
        let tol = if ka == 2 || kb == 2 { 1e-6 } else { 1e-12 };
        let (mut worst_d, mut worst_plane, mut worst_eps) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..2000 {
            let parallel = k % 5 == 0;
            let rot = |rng: &mut Rng| if parallel { axis_rotation(rng) } else { random_rotation(rng) };
            let spread = [0.08, 0.25, 0.8][k % 3];
            let ta = Vector3::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
            let tb = Vector3::new(rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-spread, spread));
            let pa = IsometryMatrix3::from_parts(Translation3::from(ta), rot(&mut rng));
            let pb = IsometryMatrix3::from_parts(Translation3::from(tb), rot(&mut rng));
            let (a, b) = (bounded(&mut rng, ka), bounded(&mut rng, kb));
            let r0 = signed_distance(&a, &pa, &b, &pb).unwrap();
            let pb = Translation3::from(-r0.distance * r0.normal) * pb;
            let r = signed_distance(&a, &pa, &b, &pb).unwrap();
            let plane = -gap_along(&a, &pa, &b, &pb, &r.normal);
            let moved = |s: f64| signed_distance(&a, &pa, &b, &(Translation3::from(s * r.normal) * pb)).unwrap().distance;
            let (up, down) = (moved(EPS), moved(-EPS));
            let eps_err = (up - EPS).abs().max((down - down.clamp(-EPS, 0.0)).abs());
            assert!(
                r.distance.abs() <= tol && plane <= tol && eps_err <= tol / 2.0,
                "{} vs {} #{k}: distance {:e}, plane normal to n overlapped by {plane:e}, b moved by ±{EPS:e} along n: {up:e}, {down:e}\n{a:?} {pa}\n{b:?} {pb}\n{r:?}",
                KINDS[ka],
                KINDS[kb],
                r.distance
            );
            worst_d = worst_d.max(r.distance.abs());
            worst_plane = worst_plane.max(plane);
            worst_eps = worst_eps.max(eps_err);
        }
        println!("{} vs {}: worst |d| {worst_d:.1e}, plane {worst_plane:.1e}, ±eps {worst_eps:.1e} m", KINDS[ka], KINDS[kb]);
    }
}
