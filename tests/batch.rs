//! The one batch driver: threaded runs equal the sequential run bit for bit, for any thread count,
//! and a failure reports the lowest failing item.

mod support;

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use bravo7::batch::{for_each_item, for_each_item_watched, BatchStop};
use bravo7::dynamics::rnea;
use bravo7::kinematics::{forward_kinematics, tool_poses_batch, write_homogeneous};
use bravo7::random::Rng;
use bravo7::{Data, Error};

#[test]
fn threaded_batches_equal_the_sequential_one_exactly() {
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let n = model.dof();
        let mut rng = Rng::new(71);
        let count = 3 * bravo7::batch::THREADED_CHUNK + 57; // not a multiple of any thread count tried, nor of a chunk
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
    let chunk = bravo7::batch::THREADED_CHUNK;
    let count = 12 * chunk;
    // Failures in several chunks, the lowest neither in the first chunk nor first in its own.
    let mut qs = vec![0.1; count * n];
    for (item, index) in [(11 * chunk + 3, 0), (5 * chunk + 40, 4), (2 * chunk + 7, 2), (2 * chunk + 90, 1)] {
        qs[item * n + index] = if index % 2 == 0 { f64::NAN } else { f64::INFINITY };
    }
    let mut data = Data::new(&model);
    for threads in [1, 2, 3, 4, 12] {
        let mut out = vec![0.0; count * 16];
        let (item, e) = for_each_item(&model, &mut data, 0, count, 16, &mut out, threads, |m, d, k, o| {
            write_homogeneous(forward_kinematics(m, d, &qs[k * n..(k + 1) * n])?, o);
            Ok(())
        })
        .unwrap_err();
        assert_eq!(item, 2 * chunk + 7, "{threads} threads");
        assert!(matches!(e, Error::NonFinite { what: "q", index: 2, .. }), "{e:?}");
    }
    let mut short = vec![0.0; 10];
    assert!(matches!(
        for_each_item(&model, &mut data, 0, 100, 16, &mut short, 1, |_, _, _, _| Ok(())),
        Err((0, Error::SizeMismatch { .. }))
    ));
}

#[test]
fn a_watched_batch_is_watched_while_it_runs_and_stops_when_told() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let chunk = bravo7::batch::THREADED_CHUNK;
    let count = 40 * chunk;
    // Each item waits 20 µs: a batch of ≥ 0.4 s on two threads, seen by a watcher every 5 ms.
    let slow = |_: &bravo7::Model, _: &mut Data, k: usize, o: &mut [f64]| -> bravo7::Result<()> {
        std::thread::sleep(Duration::from_micros(20));
        o[0] = k as f64;
        Ok(())
    };
    let mut out = vec![-1.0; count];
    let mut calls = 0;
    let started = Instant::now();
    let stop = for_each_item_watched(&model, 0, count, 1, &mut out, 2, slow, Duration::from_millis(5), || {
        calls += 1;
        if calls == 3 {
            ControlFlow::Break("stop")
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap_err();
    assert!(matches!(stop, BatchStop::Cancelled("stop")), "{stop:?}");
    assert_eq!(calls, 3);
    // The workers finished the chunks they held and started no more: the chunks handed out (a
    // prefix, as they go in order) are done, the rest untouched.
    let done = out.iter().take_while(|&&x| x >= 0.0).count();
    assert!(done > 0 && done < count && done % chunk == 0, "{done} of {count} items done");
    assert!(out[..done].iter().enumerate().all(|(k, &x)| x == k as f64));
    assert!(out[done..].iter().all(|&x| x == -1.0), "items after the stop were computed");
    assert!(started.elapsed() < Duration::from_secs(5));

    // Run to the end, the watcher is called at its interval while the workers run.
    let mut out = vec![-1.0; count];
    let mut calls = 0;
    for_each_item_watched(&model, 0, count, 1, &mut out, 2, slow, Duration::from_millis(5), || {
        calls += 1;
        ControlFlow::<()>::Continue(())
    })
    .unwrap();
    assert!(out.iter().enumerate().all(|(k, &x)| x == k as f64));
    assert!(calls >= 10, "the watcher was called {calls} times in a run of ≥ 0.4 s at 5 ms intervals");
}

#[test]
fn a_panicking_worker_is_an_error_not_a_hang() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let count = 4 * bravo7::batch::THREADED_CHUNK;
    let mut out = vec![0.0; count];
    let mut data = Data::new(&model);
    let (item, e) = for_each_item(&model, &mut data, 0, count, 1, &mut out, 2, |_, _, k, _| {
        assert!(k != 600, "a bug in a kernel");
        Ok(())
    })
    .unwrap_err();
    assert_eq!(item, 0);
    assert!(e.to_string().contains("a worker thread panicked"), "{e}");
}
