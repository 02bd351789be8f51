//! BVH reader: any bytes must give an animation or a `ParseError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(anim) = mocap::parse_bvh_bytes(data, &mocap::BvhOptions::default()) {
        // What a user does next with a clip: write it back out.
        let _ = mocap::write_bvh(
            &anim.skeleton,
            &anim.clip,
            &mocap::BvhWriteOptions::default(),
        );
    }
    let lenient = mocap::BvhOptions {
        lenient: true,
        ..mocap::BvhOptions::default()
    };
    let _ = mocap::parse_bvh_bytes(data, &lenient);
});
