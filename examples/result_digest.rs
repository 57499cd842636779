//! A digest of the bits of every dynamics and kinematics result on 10,000 seeded states of the
//! `bravo7` model, in air and in fresh water: two builds whose digests match give bit-identical
//! results on those states (used to check that a build for the machine, `RUSTFLAGS="-C
//! target-cpu=native"`, computes exactly what the portable build does).
//!
//! Run: `cargo run --release --example result_digest`, then the same with the other build's flags
//! (and its own `CARGO_TARGET_DIR`), and compare the lines.

use bravo7::dynamics::{aba, gravity_torque, mass_matrix, nonlinear_effects, rnea};
use bravo7::jacobian::{tool_jacobian, JacobianFrame};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::{presets, Medium};
use bravo7::random::Rng;
use bravo7::Data;

const STATES: usize = 10_000;

/// FNV-1a over the bit patterns of `values`.
fn digest(hash: &mut u64, values: &[f64]) {
    for x in values {
        for byte in x.to_bits().to_le_bytes() {
            *hash = (*hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn main() {
    let air = presets::bravo7().unwrap();
    let water = air.clone().with_medium(Medium::fresh_water()).unwrap();
    for (label, model) in [("air", &air), ("fresh water", &water)] {
        let n = model.dof();
        let mut data = Data::new(model);
        let mut rng = Rng::new(7);
        let mut x = vec![0.0; 3 * n];
        let mut hashes = [0xcbf2_9ce4_8422_2325u64; 7];
        for _ in 0..STATES {
            rng.fill_uniform(&mut x, -3.0, 3.0);
            let (q, rest) = x.split_at(n);
            let (v, a) = rest.split_at(n);
            let pose = forward_kinematics(model, &mut data, q).unwrap().to_homogeneous();
            digest(&mut hashes[0], pose.as_slice());
            digest(&mut hashes[1], tool_jacobian(model, &mut data, q, JacobianFrame::World).unwrap().as_slice());
            let tau = rnea(model, &mut data, q, v, a).unwrap().clone();
            digest(&mut hashes[2], tau.as_slice());
            digest(&mut hashes[3], nonlinear_effects(model, &mut data, q, v).unwrap().as_slice());
            digest(&mut hashes[4], mass_matrix(model, &mut data, q).unwrap().as_slice());
            digest(&mut hashes[5], aba(model, &mut data, q, v, tau.as_slice()).unwrap().as_slice());
            digest(&mut hashes[6], gravity_torque(model, &mut data, q).unwrap().as_slice());
        }
        let names = ["fk", "jacobian", "rnea", "nonlinear_effects", "mass_matrix", "aba", "gravity_torque"];
        for (name, hash) in names.iter().zip(hashes) {
            println!("{label:<12} {name:<18} {hash:016x}");
        }
    }
}
