//! The batch driver on one thread and on every core, in Rust alone (no Python, no allocation of the
//! result inside the timing): `forward_kinematics`, `rnea`, `aba` and `mass_matrix` of `bravo7` in
//! fresh water on N seeded states through `batch::for_each_item`, one thread and all cores
//! alternating round by round; each's best round (ns per item) and the speed-up of the bests. The
//! results of the two are checked equal bit for bit first.
//!
//! Run: `cargo run --release --example batch_threads [N] [rounds]` (not pinned: the point is to use
//! every core). `bench/threads_benchmark.py` measures the same through the Python binding.

use std::time::Instant;

use bravo7::batch::for_each_item;
use bravo7::dynamics::{aba, mass_matrix, rnea};
use bravo7::kinematics::{forward_kinematics, write_homogeneous};
use bravo7::model::{presets, Medium};
use bravo7::random::Rng;
use bravo7::{Data, Model};

/// Configuration `k`'s `n` values of a batch of rows.
fn row(x: &[f64], n: usize, k: usize) -> &[f64] {
    &x[k * n..(k + 1) * n]
}

type Kernel<'a> = Box<dyn Fn(&Model, &mut Data, usize, &mut [f64]) -> bravo7::Result<()> + Sync + 'a>;

fn main() {
    let mut args = std::env::args().skip(1);
    let count: usize = args.next().map_or(100_000, |a| a.parse().expect("N"));
    let rounds: usize = args.next().map_or(15, |a| a.parse().expect("rounds"));
    let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let n = model.dof();
    let mut rng = Rng::new(5);
    let mut uniform = |lo: f64, hi: f64| {
        let mut x = vec![0.0; count * n];
        rng.fill_uniform(&mut x, lo, hi);
        x
    };
    let (q, v, a) = (uniform(-2.0, 2.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0));
    let kernels: [(&str, usize, Kernel); 4] = [
        (
            "forward_kinematics",
            16,
            Box::new(|m, d, k, o| {
                write_homogeneous(forward_kinematics(m, d, row(&q, n, k))?, o);
                Ok(())
            }),
        ),
        (
            "rnea",
            n,
            Box::new(|m, d, k, o| {
                o.copy_from_slice(rnea(m, d, row(&q, n, k), row(&v, n, k), row(&a, n, k))?.as_slice());
                Ok(())
            }),
        ),
        (
            "aba",
            n,
            Box::new(|m, d, k, o| {
                o.copy_from_slice(aba(m, d, row(&q, n, k), row(&v, n, k), row(&a, n, k))?.as_slice());
                Ok(())
            }),
        ),
        (
            "mass_matrix",
            n * n,
            Box::new(|m, d, k, o| {
                o.copy_from_slice(mass_matrix(m, d, row(&q, n, k))?.as_slice());
                Ok(())
            }),
        ),
    ];
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    println!("bravo7, fresh water, N = {count}, {cores} cores, best of {rounds} alternating rounds; ns per item");
    println!("{:<20} {:>10} {:>10} {:>9}", "call", "1 thread", "all cores", "speed-up");
    let mut data = Data::new(&model);
    for (name, len, kernel) in &kernels {
        let mut outs = [vec![0.0; count * len], vec![0.0; count * len]];
        let mut best = [f64::INFINITY; 2];
        for _ in 0..rounds {
            for (i, threads) in [1, cores].into_iter().enumerate() {
                let start = Instant::now();
                for_each_item(&model, &mut data, 0, count, *len, &mut outs[i], threads, kernel).unwrap();
                best[i] = best[i].min(start.elapsed().as_nanos() as f64 / count as f64);
            }
        }
        assert!(outs[0].iter().zip(&outs[1]).all(|(x, y)| x.to_bits() == y.to_bits()), "{name}: threaded ≠ sequential");
        println!("{name:<20} {:>10.1} {:>10.1} {:>9.2}", best[0], best[1], best[0] / best[1]);
    }
}
