//! BVH parse throughput: a generated ≥ 50 MB file (a 31-joint CMU-like skeleton, random angles
//! printed with 6 decimals), read by our reader (to channel values, and to a `Clip`) and by the
//! `bvh_anim` crate (to channel values) in the same run.
//!
//! `cargo bench -p mocap --bench parse`

#[path = "support/bvh_gen.rs"]
mod bvh_gen;

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

/// Size of the generated file.
const TARGET_BYTES: usize = 50 * 1024 * 1024;

fn bench(c: &mut Criterion) {
    let text = bvh_gen::generate(TARGET_BYTES);
    let frames = text.lines().count()
        - text
            .lines()
            .position(|l| l.starts_with("Frame Time"))
            .unwrap_or(0)
        - 1;
    eprintln!(
        "generated BVH: {:.1} MB, {frames} frames, {} joints",
        text.len() as f64 / 1e6,
        bvh_gen::JOINTS.len()
    );
    // Both readers must accept the file before they are timed.
    let ours = mocap::parse_bvh(&text, &mocap::BvhOptions::default()).map(|a| a.clip.num_frames());
    assert_eq!(ours.ok(), Some(frames), "mocap reads the generated file");
    let channels = mocap::parse_bvh_channels(text.as_bytes(), &mocap::BvhOptions::default());
    assert_eq!(
        channels.map(|c| c.num_frames()).ok(),
        Some(frames),
        "mocap reads its channels"
    );
    let theirs = bvh_anim::from_bytes(text.as_bytes()).map(|b| b.frames().len());
    assert_eq!(
        theirs.ok(),
        Some(frames),
        "bvh_anim reads the generated file"
    );

    let mut g = c.benchmark_group("bvh_parse_50MB");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Bytes(text.len() as u64));
    // Text to channel values, as bvh_anim produces them: the like-for-like comparison.
    g.bench_function("mocap channels", |b| {
        b.iter(|| {
            mocap::parse_bvh_channels(
                std::hint::black_box(text.as_bytes()),
                &mocap::BvhOptions::default(),
            )
        })
    });
    // Text to `Clip` (quaternions, metres): what the rest of Puppetry loads.
    g.bench_function("mocap clip", |b| {
        b.iter(|| mocap::parse_bvh(std::hint::black_box(&text), &mocap::BvhOptions::default()))
    });
    g.bench_function("bvh_anim 0.4", |b| {
        b.iter(|| bvh_anim::from_bytes(std::hint::black_box(text.as_bytes())))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
