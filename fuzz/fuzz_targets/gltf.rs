//! glTF reader (`.gltf` JSON with embedded buffers, or `.glb`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = mocap::gltf::read(data, &mocap::gltf::ReadOptions::default());
});
