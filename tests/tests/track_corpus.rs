//! Every clip of the corpus builds a character and tracks in upper-body mode (issue 4).

use std::path::{Path, PathBuf};

use control::track::{Mode, TrackOptions, TrackRun};
use control::tracking::TrackingParams;

/// Upper-body joint RMS bound, degrees (issue 4 acceptance).
const UPPER_RMS_DEG: f64 = 3.0;
/// Body speed above which a run counts as exploded, m/s.
const MAX_SPEED: f64 = 50.0;

fn corpus_clips(dir: &Path) -> Vec<PathBuf> {
    puppetry_tests::corpus_files(dir, &["bvh", "amc"])
}

fn run_corpus(name: &str, options: &TrackOptions) {
    let Some(dir) = puppetry_tests::corpus_or_skip(name) else {
        return;
    };
    let clips = corpus_clips(&dir);
    assert!(
        clips.len() >= 30,
        "expected the whole corpus, found {} clips",
        clips.len()
    );
    let mut failures = Vec::new();
    eprintln!(
        "{:<48} {:>7} {:>6} {:>9} {:>9} {:>8}",
        "clip", "seconds", "bodies", "upper°", "all°", "max m/s"
    );
    for path in &clips {
        let label = path
            .strip_prefix(&dir)
            .unwrap_or(path)
            .display()
            .to_string();
        let loaded = mocap::load_any(path, None).unwrap_or_else(|e| panic!("{label}: {e}"));
        let anim = loaded.animation;
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options.clone())
            .unwrap_or_else(|e| panic!("{label}: {e}"));
        run.run_for(None, |_| {});
        let m = run.metrics();
        eprintln!(
            "{label:<48} {:>7.2} {:>6} {:>9.3} {:>9.3} {:>8.2}",
            m.sim_seconds,
            run.character.body_count(),
            m.upper_joint_rms_deg,
            m.joint_rms_deg,
            m.max_body_speed
        );
        if m.non_finite || m.max_body_speed > MAX_SPEED || m.upper_joint_rms_deg > UPPER_RMS_DEG {
            failures.push(format!(
                "{label}: upper RMS {:.3}°, max speed {:.2} m/s, NaN {}",
                m.upper_joint_rms_deg, m.max_body_speed, m.non_finite
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} clips failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_corpus_clip_tracks_upper_body_at_1_ms() {
    run_corpus(
        "every_corpus_clip_tracks_upper_body_at_1_ms",
        &TrackOptions::default(),
    );
}

#[test]
fn stable_pd_tracks_every_clip_at_240_hz_with_ten_times_the_stiffness() {
    let mut tracking = TrackingParams::default();
    tracking.stiffness *= 10.0;
    tracking.damping *= 10f64.sqrt();
    tracking.stable_pd = true;
    let options = TrackOptions {
        dt: 1.0 / 240.0,
        tracking,
        ..TrackOptions::default()
    };
    run_corpus(
        "stable_pd_tracks_every_clip_at_240_hz_with_ten_times_the_stiffness",
        &options,
    );
}

#[test]
fn explicit_pd_at_240_hz_with_ten_times_the_stiffness_is_flagged() {
    let Some(anim) = puppetry_tests::corpus_clip("explicit_pd_flagged", "bvh-games105/idle.bvh")
    else {
        return;
    };
    let mut tracking = TrackingParams::default();
    tracking.stiffness *= 10.0;
    let options = TrackOptions {
        dt: 1.0 / 240.0,
        tracking,
        ..TrackOptions::default()
    };
    let run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
    let (omega_dt, flagged) = run.stability();
    assert!(
        flagged,
        "ω·dt = {omega_dt} must be flagged without stable PD"
    );
    let stable = TrackOptions {
        tracking: TrackingParams {
            stable_pd: true,
            ..tracking
        },
        dt: 1.0 / 240.0,
        ..TrackOptions::default()
    };
    let run = TrackRun::new(&anim.skeleton, &anim.clip, stable).expect("builds");
    assert!(!run.stability().1, "stable PD is never flagged");
}

#[test]
fn full_mode_without_balance_falls_and_says_so() {
    // Jogging has flight phases: without balance control the character must fall.
    let Some(anim) = puppetry_tests::corpus_clip("full_mode_falls", "bvh-sfu/0005_Jogging001.bvh")
    else {
        return;
    };
    let options = TrackOptions {
        mode: Mode::Full,
        ..TrackOptions::default()
    };
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
    run.run_for(None, |_| {});
    let m = run.metrics();
    assert!(!m.non_finite, "no numerical failure");
    assert!(m.fell, "an unbalanced jogger falls: {m:?}");
    let end = run.reference.duration_s();
    assert!(m.fall_time_s.is_some_and(|t| t > 0.0 && t < end), "{m:?}");
}

#[test]
fn full_mode_runs_every_clip_without_numerical_failure() {
    let Some(dir) = puppetry_tests::corpus_or_skip("full_mode_every_clip") else {
        return;
    };
    for path in corpus_clips(&dir) {
        let anim = mocap::load_any(&path, None)
            .expect("corpus loads")
            .animation;
        let options = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        run.run_for(None, |_| {});
        let m = run.metrics();
        eprintln!("{}: fell {} at {:?}", path.display(), m.fell, m.fall_time_s);
        assert!(
            !m.non_finite && m.max_body_speed < MAX_SPEED,
            "{}: {m:?}",
            path.display()
        );
    }
}

#[test]
fn every_corpus_skeleton_is_labelled_as_a_humanoid() {
    use control::anatomy::{Part, Side};
    let Some(dir) = puppetry_tests::corpus_or_skip("every_corpus_skeleton_is_labelled") else {
        return;
    };
    for path in corpus_clips(&dir) {
        let anim = mocap::load_any(&path, None)
            .expect("corpus loads")
            .animation;
        let (_, ch) =
            control::Character::standalone(&anim.skeleton, &control::CharacterParams::default())
                .expect("builds");
        let mut wanted = vec![Part::Pelvis, Part::Chest, Part::Head];
        for side in [Side::Left, Side::Right] {
            wanted.extend([
                Part::UpperArm(side),
                Part::Forearm(side),
                Part::Hand(side),
                Part::Thigh(side),
                Part::Shin(side),
                Part::Foot(side),
            ]);
        }
        for part in wanted {
            let b = ch.body_with_part(part);
            assert!(b.is_some(), "{}: no body for {part:?}", path.display());
        }
        // Left is on the character's left: +X when the rest pose faces +Z, or wherever the
        // names put it; the two thighs are never the same joint.
        let l = ch.body_with_part(Part::Thigh(Side::Left));
        let r = ch.body_with_part(Part::Thigh(Side::Right));
        assert_ne!(l, r);
    }
}
