//! C3D marker reader.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = mocap::markers::parse_c3d(data);
});
