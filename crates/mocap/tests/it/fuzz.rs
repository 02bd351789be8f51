//! No input may panic: truncations and byte mutations of small valid files go through every
//! reader (and, when they still parse, through the conversion and the BVH writer). Nothing is
//! caught; a panic fails the test.

use mocap::{
    AcclaimOptions, BvhOptions, BvhWriteOptions, parse_amc, parse_asf, parse_bvh_bytes, write_bvh,
};

use crate::{SMALL_AMC, SMALL_ASF, SMALL_BVH};

/// Bytes that steer a parser into its less travelled paths.
const INTERESTING: &[u8] = b"\0\n\r \t{}-+.e9:#()\xff0";

fn exercise_bvh(bytes: &[u8]) {
    for lenient in [false, true] {
        let Ok(a) = parse_bvh_bytes(
            bytes,
            &BvhOptions {
                unit_m: None,
                lenient,
            },
        ) else {
            continue;
        };
        if let Ok(text) = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions::default()) {
            let again = parse_bvh_bytes(text.as_bytes(), &BvhOptions::default());
            assert!(
                again.is_ok(),
                "written BVH does not parse: {:?}",
                again.err()
            );
        }
    }
}

fn exercise_acclaim(asf: &[u8], amc: &[u8]) {
    if let Ok(s) = parse_asf(asf) {
        let _ = s.to_rest_clip(&AcclaimOptions::default());
        if let Ok(m) = parse_amc(amc, &s) {
            let a = s.to_animation(&m, &AcclaimOptions::default());
            let _ = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions::default());
        }
    }
}

/// Every prefix, and every byte replaced by each interesting byte.
fn variants(base: &[u8], mut each: impl FnMut(&[u8])) {
    for end in 0..=base.len() {
        each(&base[..end]);
    }
    let mut copy = base.to_vec();
    for i in 0..base.len() {
        for &b in INTERESTING {
            copy[i] = b;
            each(&copy);
        }
        copy[i] = base[i];
    }
}

/// Several random edits at once (deterministic xorshift).
fn random_variants(base: &[u8], count: usize, mut each: impl FnMut(&[u8])) {
    let mut x: u64 = 0x853c_49e6_748f_ea9b;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for _ in 0..count {
        let mut v = base.to_vec();
        for _ in 0..1 + next() % 4 {
            let i = (next() as usize) % v.len().max(1);
            match next() % 3 {
                0 if !v.is_empty() => {
                    v.remove(i);
                }
                1 => v.insert(
                    i.min(v.len()),
                    INTERESTING[(next() as usize) % INTERESTING.len()],
                ),
                _ if !v.is_empty() => v[i] = next() as u8,
                _ => {}
            }
        }
        each(&v);
    }
}

#[test]
fn bvh_truncations_and_byte_flips_never_panic() {
    variants(SMALL_BVH.as_bytes(), exercise_bvh);
    random_variants(SMALL_BVH.as_bytes(), 5000, exercise_bvh);
    // A declared frame count far beyond the data must not allocate for it.
    let huge = SMALL_BVH.replace("Frames: 2", "Frames: 999999999999999999");
    exercise_bvh(huge.as_bytes());
}

#[test]
fn asf_and_amc_truncations_and_byte_flips_never_panic() {
    variants(SMALL_ASF.as_bytes(), |asf| exercise_acclaim(asf, SMALL_AMC));
    variants(SMALL_AMC, |amc| exercise_acclaim(SMALL_ASF.as_bytes(), amc));
    random_variants(SMALL_ASF.as_bytes(), 3000, |asf| {
        exercise_acclaim(asf, SMALL_AMC)
    });
    random_variants(SMALL_AMC, 3000, |amc| {
        exercise_acclaim(SMALL_ASF.as_bytes(), amc)
    });
}
