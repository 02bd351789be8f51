//! TRC marker reader (text; the load layer turns invalid UTF-8 into an error first).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = mocap::markers::parse_trc(text);
    }
});
