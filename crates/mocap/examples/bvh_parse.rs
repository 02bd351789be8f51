//! One BVH parse, for instruction counts under callgrind (`BENCHMARKS.md`, BVH parse throughput).
//!
//! `cargo run --release -p mocap --example bvh_parse -- gen FILE MB` writes the parse benchmark's
//! generated file cut to about MB megabytes; `... -- clip FILE` times one `parse_bvh` of FILE,
//! `... -- channels FILE` one `parse_bvh_channels` and `... -- bvh_anim FILE` one
//! `bvh_anim::from_bytes`.

#[path = "../benches/support/bvh_gen.rs"]
mod bvh_gen;

use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mode, path, rest @ ..] = args.as_slice() else {
        return Err("usage: bvh_parse gen|clip|channels|bvh_anim FILE [MB]".into());
    };
    if mode == "gen" {
        let mb: f64 = rest.first().map_or(Ok(5.0), |s| s.parse())?;
        std::fs::write(path, bvh_gen::generate((mb * 1e6) as usize))?;
        return Ok(());
    }
    let bytes = std::fs::read(path)?;
    let t = Instant::now();
    let frames = match mode.as_str() {
        "clip" => mocap::parse_bvh_bytes(&bytes, &mocap::BvhOptions::default())?
            .clip
            .num_frames(),
        "channels" => {
            mocap::parse_bvh_channels(&bytes, &mocap::BvhOptions::default())?.num_frames()
        }
        "bvh_anim" => bvh_anim::from_bytes(&bytes[..])?.frames().len(),
        _ => return Err(format!("unknown mode {mode}").into()),
    };
    let s = t.elapsed().as_secs_f64();
    println!(
        "{mode}: {frames} frames, {:.1} ms, {:.0} MB/s",
        s * 1e3,
        bytes.len() as f64 / s / 1e6
    );
    Ok(())
}
