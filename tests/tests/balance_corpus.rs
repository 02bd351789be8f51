//! Full-body balance over the corpus (issue 5): every clip with `--balance virtual` alone and
//! with both assists, in a table (clip, fell, joint RMS, assist as a share of the weight). It
//! never breaks a run numerically, the assists keep characters up longer in total, and the
//! in-place clips stand on balance alone.

use control::balance::BalanceParams;
use control::glue::GlueParams;
use control::hand_of_god::HandOfGodParams;
use control::track::{Mode, TrackMetrics, TrackOptions, TrackRun};

/// Body speed above which a run counts as exploded, m/s.
const MAX_SPEED: f64 = 50.0;

/// The acrobatic clip, run with the upright torque.
const ACROBATIC: &str = "Cartwheel";
/// The bar for every other clip with both assists: joint RMS, degrees…
const ACCEPT_RMS_DEG: f64 = 6.0;
/// …and mean assist force as a share of the body weight.
const ACCEPT_ASSIST_SHARE: f64 = 0.10;

/// In-place clips that must stand on balance alone (the issue names these, among others).
const IN_PLACE: [&str; 2] = [
    "bvh-games105/idle.bvh",
    "bvh-bandai-namco/dataset-2_raise-up-both-hands_normal_001.bvh",
];

#[test]
fn balance_and_assists_in_full_mode_over_the_corpus() {
    let Some(dir) = puppetry_tests::corpus_or_skip("balance_full_mode") else {
        return;
    };
    let run = |anim: &mocap::Animation, assists: bool, upright: bool| -> TrackMetrics {
        let options = TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            hand_of_god: assists.then_some(HandOfGodParams {
                upright,
                ..HandOfGodParams::default()
            }),
            glue: assists.then(GlueParams::default),
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        run.run_for(None, |_| {});
        run.metrics()
    };
    eprintln!(
        "{:<58} {:>6} | {:>7} {:>6} | {:>7} {:>6} {:>7}",
        "clip", "s", "fall", "RMS°", "fall+as", "RMS°", "assist"
    );
    let (mut up_balance, mut up_assisted, mut total) = (0.0, 0.0, 0.0);
    let (mut clips, mut whole, mut meeting) = (0, 0, 0);
    for path in puppetry_tests::corpus_files(&dir, &["bvh", "amc"]) {
        let anim = mocap::load_any(&path, None)
            .expect("corpus loads")
            .animation;
        let name = path
            .strip_prefix(&dir)
            .unwrap_or(&path)
            .display()
            .to_string();
        // The acrobatic clip gets the upright torque on top of the assists (the issue allows
        // it there); its row is reported whatever it shows.
        let acrobatic = name.contains(ACROBATIC);
        let [alone, assisted] = [false, true].map(|a| run(&anim, a, a && acrobatic));
        for m in [&alone, &assisted] {
            assert!(
                !m.non_finite && m.max_body_speed < MAX_SPEED,
                "{name}: {m:?}"
            );
        }
        let fall = |m: &TrackMetrics| {
            m.fall_time_s
                .map_or_else(|| "-".to_string(), |t| format!("{t:.2}"))
        };
        let share = assisted.assist_mean_n / assisted.body_weight_n;
        let meets = !assisted.fell
            && assisted.joint_rms_deg <= ACCEPT_RMS_DEG
            && share <= ACCEPT_ASSIST_SHARE;
        meeting += usize::from(meets && !acrobatic);
        eprintln!(
            "{name:<58} {:>6.2} | {:>7} {:>6.2} | {:>7} {:>6.2} {:>6.1}% {}",
            alone.sim_seconds,
            fall(&alone),
            alone.joint_rms_deg,
            fall(&assisted),
            assisted.joint_rms_deg,
            100.0 * share,
            if acrobatic {
                "(upright torque)"
            } else if meets {
                "meets"
            } else {
                ""
            }
        );
        if IN_PLACE.contains(&name.as_str()) {
            assert!(!alone.fell, "{name} stands on balance alone: {alone:?}");
        }
        total += alone.sim_seconds;
        up_balance += alone.fall_time_s.unwrap_or(alone.sim_seconds);
        up_assisted += assisted.fall_time_s.unwrap_or(assisted.sim_seconds);
        whole += usize::from(!assisted.fell);
        clips += 1;
    }
    eprintln!(
        "{clips} clips, {total:.1} s: standing {up_balance:.1} s on balance alone, \
         {up_assisted:.1} s with both assists; {whole} clips stand to the end with the assists; \
         {meeting} of the non-acrobatic clips meet the issue's bar (no fall, joint RMS ≤ \
         {ACCEPT_RMS_DEG}°, mean assist ≤ {:.0} % of the weight)",
        100.0 * ACCEPT_ASSIST_SHARE
    );
    assert!(clips > 0, "the corpus has clips");
    assert!(
        up_assisted > up_balance,
        "{up_assisted} s with assists vs {up_balance} s without"
    );
}
