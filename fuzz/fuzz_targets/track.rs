//! The whole path: a BVH file → a character → 1 s of full-body tracking with balance. Any input
//! must give an error or a run whose state stays finite or is flagged non-finite, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// Simulated time per input, s (the issue: one second of tracking).
const SECONDS: f64 = 1.0;
/// Step, s: the library's default.
const DT: f64 = 1e-3;

fuzz_target!(|data: &[u8]| {
    let Ok(anim) = mocap::parse_bvh_bytes(data, &mocap::BvhOptions::default()) else {
        return;
    };
    let options = control::crowd::full_stack_options(DT);
    let Ok(mut run) = control::track::TrackRun::new(&anim.skeleton, &anim.clip, options) else {
        return;
    };
    run.run_for(Some(SECONDS), |_| {});
    let _ = run.metrics();
});
