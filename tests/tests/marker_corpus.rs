//! Marker springs alone over the corpus (issue 5): every clip in full mode with the springs on
//! and the joint servos off (`puppetry track --mode full --markers --joint-tracking off`), in a
//! table (clip, root RMS, joint RMS, mean marker force). Every clip's root must stay within
//! [`ROOT_RMS_M`] of the mocap's (the acceptance), and its upper-body joints within
//! [`JOINT_RMS_DEG`] (a guard: with one landmark per limb the limbs twisted freely, 11° to 113°;
//! the legs are left out of the guard, and only bounded by [`LEG_RMS_DEG`] over the whole body,
//! since the feet meet the ground where the mocap's rigid foot boxes dip a toe below it).
//! The mean marker force is about the body weight or more: with no servos the joints are limp,
//! so the springs hold every body up. Each clip runs for its first [`SECONDS`] s (the corpus holds
//! clips of up to a minute; the springs' error does not grow with time, so the first seconds
//! of every clip already hold its fastest kinds of motion) to keep the test short.

use control::marker_springs::MarkerParams;
use control::track::{Mode, TrackOptions, TrackRun};

/// Root RMS bound with markers alone, m (issue 5 acceptance).
const ROOT_RMS_M: f64 = 0.05;
/// Upper-body joint RMS bound with markers alone, degrees.
const JOINT_RMS_DEG: f64 = 6.0;
/// Whole-body joint RMS bound with markers alone, degrees. With the tracker's damping floor
/// (`TrackingParams::min_damping`) 32 of the 36 clips are under 3.5°; the worst is mixamo's
/// `test_freebvh.bvh` at 12.9° (9.7° without the floor), its legs.
const LEG_RMS_DEG: f64 = 13.5;
/// Simulated seconds per clip (at most).
const SECONDS: f64 = 10.0;
/// Body speed above which a run counts as exploded, m/s.
const MAX_SPEED: f64 = 50.0;

/// `x ≤ max`, false for NaN.
fn within(x: f64, max: f64) -> bool {
    x <= max
}

#[test]
fn marker_springs_alone_keep_every_corpus_root_on_the_mocap() {
    let Some(dir) = puppetry_tests::corpus_or_skip("marker_springs_alone") else {
        return;
    };
    let options = TrackOptions {
        mode: Mode::Full,
        markers: Some(MarkerParams::default()),
        joint_tracking: false,
        ..TrackOptions::default()
    };
    eprintln!(
        "{:<58} {:>6} {:>8} {:>7} {:>9} {:>6}",
        "clip", "s", "root m", "joint°", "marker N", "% wt"
    );
    let (mut clips, mut failures, mut worst) = (0, Vec::new(), (0.0_f64, String::new()));
    for path in puppetry_tests::corpus_files(&dir, &["bvh", "amc"]) {
        let name = path
            .strip_prefix(&dir)
            .unwrap_or(&path)
            .display()
            .to_string();
        let anim = mocap::load_any(&path, None)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .animation;
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options.clone())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let seconds = run.reference.duration_s().min(SECONDS);
        run.run_for(Some(seconds), |_| {});
        let m = run.metrics();
        eprintln!(
            "{name:<58} {:>6.2} {:>8.4} {:>7.2} {:>9.1} {:>5.0}%",
            m.sim_seconds,
            m.root_rms_m,
            m.joint_rms_deg,
            m.marker_mean_n,
            100.0 * m.marker_mean_n / m.body_weight_n
        );
        if m.non_finite
            || m.max_body_speed >= MAX_SPEED
            || !within(m.root_rms_m, ROOT_RMS_M)
            || !within(m.upper_joint_rms_deg, JOINT_RMS_DEG)
            || !within(m.joint_rms_deg, LEG_RMS_DEG)
        {
            failures.push(format!("{name}: {m:?}"));
        }
        if m.root_rms_m > worst.0 {
            worst = (m.root_rms_m, name);
        }
        clips += 1;
    }
    eprintln!(
        "{clips} clips; worst root RMS {:.4} m ({})",
        worst.0, worst.1
    );
    assert!(
        clips >= 30,
        "expected the whole corpus, found {clips} clips"
    );
    assert!(
        failures.is_empty(),
        "root RMS above {ROOT_RMS_M} m, upper-body joint RMS above {JOINT_RMS_DEG}°, joint RMS \
         above {LEG_RMS_DEG}° or unstable:\n{}",
        failures.join("\n")
    );
}
