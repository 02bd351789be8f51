//! AMC reader against a fixed skeleton, and the conversion to a clip.
//!
//! The skeleton is the ASF named by `PUPPETRY_FUZZ_ASF` (`scripts/fuzz.sh` copies the corpus'
//! `05.asf`); without it, a small built-in ASF with a root and two bones.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

const BUILT_IN_ASF: &str = ":version 1.10
:name fuzz
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lowerback
     direction 0 1 0
     length 2
     axis 0 0 0  XYZ
    dof rx ry rz
  end
  begin
     id 2
     name lfemur
     direction 0 -1 0
     length 7
     axis 0 0 20  XYZ
    dof rx ry rz
  end
:hierarchy
  begin
    root lowerback lfemur
  end
";

fn skeleton() -> &'static mocap::Asf {
    static ASF: OnceLock<mocap::Asf> = OnceLock::new();
    ASF.get_or_init(|| {
        let bytes = std::env::var_os("PUPPETRY_FUZZ_ASF")
            .and_then(|p| std::fs::read(p).ok())
            .unwrap_or_else(|| BUILT_IN_ASF.as_bytes().to_vec());
        match mocap::parse_asf(&bytes) {
            Ok(asf) => asf,
            Err(e) => panic!("the fuzzing skeleton must parse: {e}"),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let asf = skeleton();
    if let Ok(amc) = mocap::parse_amc(data, asf) {
        let _ = asf.to_animation(&amc, &mocap::AcclaimOptions::default());
    }
});
