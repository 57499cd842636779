//! criterion benchmark of the Reach protocol codec: encode and decode of a POSITION packet (one
//! float) and of a full 60-byte packet. Run: `taskset -c 1 cargo bench -p bravo7-reach --bench codec`.

use std::hint::black_box;

use bravo7_reach::{Packet, MAX_DATA, MAX_FRAME};
use criterion::{criterion_group, criterion_main, Criterion};

fn reach(c: &mut Criterion) {
    let small = Packet::from_floats(0x02, 0x03, &[1.234]).unwrap();
    let full = Packet::new(0x07, 0x60, &[0x5A; MAX_DATA]).unwrap();
    for (name, packet) in [("position", small), ("60 bytes", full)] {
        let mut frame = [0u8; MAX_FRAME];
        let n = packet.encode(&mut frame);
        c.bench_function(&format!("reach encode {name}"), |b| b.iter(|| black_box(black_box(&packet).encode(&mut frame))));
        let encoded = frame[..n].to_vec();
        c.bench_function(&format!("reach decode {name}"), |b| b.iter(|| black_box(Packet::decode(black_box(&encoded)).unwrap())));
    }
}

criterion_group!(benches, reach);
criterion_main!(benches);
