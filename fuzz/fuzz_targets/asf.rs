//! ASF reader and its conversion to a skeleton with a rest clip.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(asf) = mocap::parse_asf(data) {
        let _ = asf.to_rest_clip(&mocap::AcclaimOptions::default());
    }
});
