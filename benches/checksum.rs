//! The checkpoint checksum of a box in memory: CRC-32 of 256 MiB of box
//! words in one pass on one thread against `crc32_words`, which checksums
//! 8 MiB chunks on every core (rayon) and combines them. One iteration is
//! one checksum of the whole box; both give the same value (checked).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use voxpack::checkpoint::{crc32, crc32_words};

fn checksum(c: &mut Criterion) {
    let words: Vec<u64> = (0..(256u64 << 20) / 8)
        .map(|i| i.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .collect();
    let bytes: &[u8] = bytemuck::cast_slice(&words);
    assert_eq!(crc32(bytes), crc32_words(&words));
    let mut group = c.benchmark_group("box_crc32_256MiB");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.sample_size(10);
    group.bench_function("one_pass", |b| b.iter(|| crc32(black_box(bytes))));
    group.bench_function("chunks_on_every_core", |b| {
        b.iter(|| crc32_words(black_box(&words)))
    });
    group.finish();
}

criterion_group!(benches, checksum);
criterion_main!(benches);
