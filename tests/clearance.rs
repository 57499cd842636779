//! The arm's clearance (`bravo7::clearance`): every checked pair's distance against the pair function
//! on poses composed here from `all_frame_poses`, the closest pair against the minimum, the distance
//! Jacobian against central finite differences, and the refusals.

use bravo7::clearance::{
    check_path, checked_pair_count, closest_pair, in_collision, pair_distance_jacobian, pair_distance_jacobians, pair_distance_values,
    pair_distances,
};
use bravo7::collision::{signed_distance, PairDistance, Shape};
use bravo7::kinematics::all_frame_poses;
use bravo7::model::{presets, CollisionObject};
use bravo7::random::Rng;
use bravo7::{Data, Error, Frame, Model};
use nalgebra::IsometryMatrix3;

/// A preset with obstacles in the world added: a floor 0.4 m below the base, a tilted box beside it,
/// a tank wall of radius 1.1 m and a ball above; each checked against every link, by the presets' rule.
fn preset(name: &str) -> Model {
    let model = presets::by_name(name).unwrap().unwrap();
    let mut geometry = model.collision_geometry().clone();
    let box_pose = IsometryMatrix3::new(nalgebra::Vector3::new(0.35, -0.3, 0.1), nalgebra::Vector3::new(0.2, -0.4, 0.7));
    let obstacles = [
        ("floor", IsometryMatrix3::translation(0.0, 0.0, -0.4), Shape::half_space()),
        ("crate", box_pose, Shape::cuboid([0.2, 0.3, 0.25])),
        ("tank", IsometryMatrix3::identity(), Shape::tank_wall(1.1)),
        ("buoy", IsometryMatrix3::translation(0.1, 0.2, 0.8), Shape::sphere(0.1)),
    ];
    for (name, placement, shape) in obstacles {
        let k = geometry.add(CollisionObject { name: name.into(), frame: Frame::World, placement, shape: shape.unwrap() }).unwrap();
        geometry.allow_same_and_adjacent_frames_of(k);
    }
    model.with_collision_geometry(geometry).unwrap()
}

/// A configuration drawn within the limits (±π where a joint has none).
fn random_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    model
        .lower()
        .iter()
        .zip(model.upper())
        .map(|(&lo, hi)| rng.uniform(lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI)))
        .collect()
}

fn no_distance() -> PairDistance {
    PairDistance {
        distance: f64::NAN,
        point_a: nalgebra::Vector3::zeros(),
        point_b: nalgebra::Vector3::zeros(),
        normal: nalgebra::Vector3::zeros(),
    }
}

#[test]
fn every_checked_pair_and_the_closest_on_every_preset() {
    let mut rng = Rng::new(41);
    for name in presets::PRESET_NAMES {
        let model = preset(name);
        let geometry = model.collision_geometry();
        let pairs: Vec<(usize, usize)> = geometry.checked_pairs().collect();
        assert_eq!(checked_pair_count(&model), pairs.len());
        assert!(pairs.len() > 10, "{name}: {} checked pairs", pairs.len());
        let mut data = Data::new(&model);
        let mut out = vec![no_distance(); pairs.len()];
        let mut frames = vec![IsometryMatrix3::identity(); model.dof() + 2];
        for _ in 0..50 {
            let q = random_q(&model, &mut rng);
            pair_distances(&model, &mut data, &q, &mut out).unwrap();
            all_frame_poses(&model, &mut data, &q, &mut frames).unwrap();
            let pose = |k: usize| {
                let object = &geometry.objects()[k];
                let frame = match object.frame {
                    Frame::Base => frames[0],
                    Frame::Link(i) => frames[i + 1],
                    Frame::Tool => frames[model.dof() + 1],
                    Frame::World => IsometryMatrix3::identity(),
                };
                frame * object.placement
            };
            for (&(i, j), got) in pairs.iter().zip(&out) {
                let (a, b) = (&geometry.objects()[i], &geometry.objects()[j]);
                let expected = signed_distance(&a.shape, &pose(i), &b.shape, &pose(j)).unwrap();
                assert!((got.distance - expected.distance).abs() < 1e-12, "{name} ({i}, {j})");
                assert!((got.point_a - expected.point_a).norm() < 1e-9 && (got.normal - expected.normal).norm() < 1e-9);
            }
            let (k, min) =
                out.iter().enumerate().fold((0, f64::INFINITY), |(k, m), (l, d)| if d.distance < m { (l, d.distance) } else { (k, m) });
            let closest = closest_pair(&model, &mut data, &q).unwrap().unwrap();
            assert_eq!((closest.first, closest.second), pairs[k], "{name}");
            assert_eq!(closest.distance.distance, min);
        }
    }
}

/// The margin test and the path check against the minimum of every pair's distance: the same answer
/// at margins around the configurations' closest distances, the first sample and its closest pair.
#[test]
fn the_margin_test_and_the_path_check_agree_with_every_pair() {
    let mut rng = Rng::new(47);
    for name in presets::PRESET_NAMES {
        let model = preset(name);
        let mut data = Data::new(&model);
        let mut values = vec![0.0; checked_pair_count(&model)];
        let mut path = Vec::new();
        let mut minima = Vec::new();
        for _ in 0..60 {
            let q = random_q(&model, &mut rng);
            pair_distance_values(&model, &mut data, &q, &mut values).unwrap();
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            // Just above and just below the closest distance, and far either side.
            for (margin, expected) in [(min + 1e-9, true), (min - 1e-9, false), (min + 0.5, true), (min - 0.5, false)] {
                assert_eq!(in_collision(&model, &mut data, &q, margin).unwrap(), expected, "{name} margin {margin} min {min}");
            }
            path.extend_from_slice(&q);
            minima.push(min);
        }
        for margin in [-0.02, 0.0, 0.01, 0.05] {
            let expected = minima.iter().position(|&m| m < margin);
            let got = check_path(&model, &mut data, &path, margin).unwrap();
            assert_eq!(got.map(|c| c.sample), expected, "{name} margin {margin}");
            if let Some(contact) = got {
                let q = &path[contact.sample * model.dof()..][..model.dof()];
                let closest = closest_pair(&model, &mut data, q).unwrap().unwrap();
                assert_eq!(
                    (contact.pair.first, contact.pair.second, contact.pair.distance.distance),
                    (closest.first, closest.second, minima[contact.sample])
                );
            }
        }
    }
    let model = preset("bravo7");
    let mut data = Data::new(&model);
    let e = check_path(&model, &mut data, &[0.0; 7], 0.01).unwrap_err().to_string();
    assert!(e.contains("path") && e.contains("N × 6") && e.contains("got 7"), "{e}");
    let mut nan = vec![0.1; 12];
    nan[8] = f64::NAN;
    let e = check_path(&model, &mut data, &nan, 0.01).unwrap_err().to_string();
    assert!(e.contains("path") && e.contains("element 8"), "{e}");
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(in_collision(&model, &mut data, &[0.1; 6], bad).unwrap_err().to_string().contains("margin"));
    }
}

/// `∂d/∂q` against central differences of the distance, for separated pairs (1 cm or more: no
/// change of the pair's topology within the step) of every preset.
#[test]
fn the_distance_jacobian_is_the_derivative_of_the_distance() {
    let mut rng = Rng::new(43);
    let (mut checked, mut worst) = (0usize, 0.0f64);
    for name in presets::PRESET_NAMES {
        let model = preset(name);
        let pairs: Vec<(usize, usize)> = model.collision_geometry().checked_pairs().collect();
        let cylinder = |k: usize| matches!(model.collision_geometry().objects()[k].shape, Shape::Cylinder { .. });
        let mut data = Data::new(&model);
        let mut jacobian = vec![0.0; model.dof()];
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            for &(i, j) in &pairs {
                let d = pair_distance_jacobian(&model, &mut data, &q, i, j, &mut jacobian).unwrap();
                if d.distance < 0.01 {
                    continue;
                }
                // Where the nearest features are nearly parallel (a face and a rim or face) the
                // witness points move fast with q and the distance bends within a few mrad: the
                // difference is taken at three steps and the best must agree. Cylinder pairs end
                // GJK at a bound gap of 1e-12 m (the distance to ~1e-9 m): a looser tolerance.
                let tolerance = if cylinder(i) || cylinder(j) { 2e-5 } else { 1e-7 };
                let mut scratch = vec![0.0; model.dof()];
                for k in 0..model.dof() {
                    let mut at = |dq: f64| {
                        let mut x = q.clone();
                        x[k] += dq;
                        pair_distance_jacobian(&model, &mut data, &x, i, j, &mut scratch).unwrap().distance
                    };
                    let error = [1e-3, 1e-4, 1e-5]
                        .iter()
                        .map(|&step| ((at(step) - at(-step)) / (2.0 * step) - jacobian[k]).abs())
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(error / tolerance);
                    assert!(error < tolerance, "{name} ({i}, {j}) joint {k}: analytic {}, best difference off by {error:e}", jacobian[k]);
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked} pairs checked");
    eprintln!("{checked} pairs, worst error / tolerance {worst:.3}");
}

/// All pairs' distances and Jacobians at once are each pair's own, bit for bit.
#[test]
fn every_pairs_jacobian_at_once_is_each_pairs_own() {
    let mut rng = Rng::new(89);
    for name in presets::PRESET_NAMES {
        let model = preset(name);
        let (p, n) = (checked_pair_count(&model), model.dof());
        let mut data = Data::new(&model);
        let (mut distances, mut jacobians, mut row) = (vec![0.0; p], vec![0.0; p * n], vec![0.0; n]);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            pair_distance_jacobians(&model, &mut data, &q, &mut distances, &mut jacobians).unwrap();
            for (k, (i, j)) in model.collision_geometry().checked_pairs().enumerate() {
                let d = pair_distance_jacobian(&model, &mut data, &q, i, j, &mut row).unwrap();
                assert_eq!((d.distance, &row[..]), (distances[k], &jacobians[k * n..][..n]), "{name} pair {k}");
            }
        }
        let mut short = vec![0.0; p * n - 1];
        assert!(pair_distance_jacobians(&model, &mut data, &[0.1; 6][..n], &mut distances, &mut short)
            .unwrap_err()
            .to_string()
            .contains("jacobians"));
    }
}

#[test]
fn bad_arguments_are_refused_by_name() {
    let model = preset("bravo7");
    let mut data = Data::new(&model);
    let q = vec![-1.0, 0.5, 1.0, -0.5, 1.5, 0.0];
    let mut short = vec![no_distance(); 3];
    assert!(matches!(pair_distances(&model, &mut data, &q, &mut short), Err(Error::SizeMismatch { what, .. }) if what.starts_with("out")));
    let mut row = vec![0.0; 6];
    let n = model.collision_geometry().len();
    for (i, j) in [(0, 0), (0, n), (n, 1)] {
        let e = pair_distance_jacobian(&model, &mut data, &q, i, j, &mut row).unwrap_err().to_string();
        assert!(e.contains("first, second") && e.contains("different object indices"), "{e}");
    }
    let mut wrong = vec![0.0; 5];
    assert!(
        matches!(pair_distance_jacobian(&model, &mut data, &q, 0, 5, &mut wrong), Err(Error::SizeMismatch { what, .. }) if what.starts_with("jacobian"))
    );
    let mut nan_q = q.clone();
    nan_q[2] = f64::NAN;
    let mut out = vec![no_distance(); checked_pair_count(&model)];
    assert!(pair_distances(&model, &mut data, &nan_q, &mut out).unwrap_err().to_string().contains('q'));
    assert!(closest_pair(&model, &mut data, &q[..5]).is_err());
}
