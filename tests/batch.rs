//! The one batch driver: threaded runs equal the sequential run bit for bit, for any thread count,
//! and a failure reports the lowest failing item.

mod support;

use bravo7::batch::for_each_item;
use bravo7::dynamics::rnea;
use bravo7::kinematics::{forward_kinematics, tool_poses_batch, write_homogeneous};
use bravo7::random::Rng;
use bravo7::{Data, Error};

#[test]
fn threaded_batches_equal_the_sequential_one_exactly() {
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let n = model.dof();
        let mut rng = Rng::new(71);
        let count = 257; // not a multiple of any thread count tried
        let qs: Vec<f64> = (0..count).flat_map(|_| support::random_q(&model, &mut rng)).collect();
        let qd: Vec<f64> = (0..count * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut data = Data::new(&model);
        let kernel = |m: &bravo7::Model, d: &mut Data, k: usize, o: &mut [f64]| -> bravo7::Result<()> {
            let (q, v) = (&qs[k * n..(k + 1) * n], &qd[k * n..(k + 1) * n]);
            o.copy_from_slice(rnea(m, d, q, v, v)?.as_slice());
            Ok(())
        };
        let mut sequential = vec![0.0; count * n];
        for_each_item(&model, &mut data, 0, count, n, &mut sequential, 1, kernel).unwrap();
        // Independent of the driver: the same calls in a plain loop.
        for k in 0..count {
            let (q, v) = (&qs[k * n..(k + 1) * n], &qd[k * n..(k + 1) * n]);
            assert_eq!(rnea(&model, &mut data, q, v, v).unwrap().as_slice(), &sequential[k * n..(k + 1) * n]);
        }
        for threads in [2, 3, 4, 7, 300] {
            let mut threaded = vec![0.0; count * n];
            for_each_item(&model, &mut data, 0, count, n, &mut threaded, threads, kernel).unwrap();
            assert!(threaded.iter().zip(&sequential).all(|(a, b)| a.to_bits() == b.to_bits()), "{} threads", threads);
        }
        // The core's own batch calls run on the same driver and agree with single calls.
        let mut poses = vec![0.0; count * 16];
        tool_poses_batch(&model, &mut data, &qs, &mut poses).unwrap();
        let mut one = [0.0; 16];
        write_homogeneous(forward_kinematics(&model, &mut data, &qs[5 * n..6 * n]).unwrap(), &mut one);
        assert_eq!(&poses[5 * 16..6 * 16], &one);
    }
}

#[test]
fn a_failing_batch_reports_its_lowest_failing_item() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let n = model.dof();
    let mut qs = vec![0.1; 100 * n];
    qs[40 * n + 2] = f64::NAN;
    qs[90 * n] = f64::INFINITY;
    let mut data = Data::new(&model);
    for threads in [1, 2, 4] {
        let mut out = vec![0.0; 100 * 16];
        let (item, e) = for_each_item(&model, &mut data, 0, 100, 16, &mut out, threads, |m, d, k, o| {
            write_homogeneous(forward_kinematics(m, d, &qs[k * n..(k + 1) * n])?, o);
            Ok(())
        })
        .unwrap_err();
        assert_eq!(item, 40, "{threads} threads");
        assert!(matches!(e, Error::NonFinite { what: "q", index: 2, .. }), "{e:?}");
    }
    let mut short = vec![0.0; 10];
    assert!(matches!(
        for_each_item(&model, &mut data, 0, 100, 16, &mut short, 1, |_, _, _, _| Ok(())),
        Err((0, Error::SizeMismatch { .. }))
    ));
}
