//! Full-body balance over the corpus (issue 5): every clip with `--balance virtual` alone, with
//! both assists, and with both on the welded glue (`GlueParams::weld`), in a table (clip, fell,
//! joint RMS, assist as a share of the weight and the hand of God's part of it, how long the
//! mocap's own COM is outside its own feet, `unsup`, and how long it stands a foot on its
//! ball, `ball`, which the rigid box feet meet only with their toe edge, in seconds). It never
//! breaks a run numerically, the assists keep characters up longer in total (the welded glue
//! longer still), and three of the four in-place clips stand on balance alone.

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

/// In-place clips that must stand on balance alone. The issue names these and one more, the
/// Bandai punch, which steps between its punches and still falls on balance alone (the table
/// shows when). CMU 18_15 stands since the stabilizer ([`control::stabilizer`]).
const IN_PLACE: [&str; 3] = [
    "bvh-games105/idle.bvh",
    "bvh-bandai-namco/dataset-2_raise-up-both-hands_normal_001.bvh",
    "cmu-asf-amc/18_15.amc",
];
/// Of those, the ones whose mocap never takes its COM off its own feet (18_15 does, for about
/// half a second, on its toes).
const ALWAYS_SUPPORTED: [&str; 2] = [IN_PLACE[0], IN_PLACE[1]];

/// A boxer on the balls of his feet (CMU 17_10): `reference_on_ball_s` counts it.
const ON_ITS_TOES: &str = "cmu-asf-amc/17_10.amc";

#[test]
fn balance_and_assists_in_full_mode_over_the_corpus() {
    let Some(dir) = puppetry_tests::corpus_or_skip("balance_full_mode") else {
        return;
    };
    let run = |anim: &mocap::Animation, glue: Option<GlueParams>, upright: bool| -> TrackMetrics {
        let options = TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            hand_of_god: glue.is_some().then_some(HandOfGodParams {
                upright,
                ..HandOfGodParams::default()
            }),
            glue,
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        run.run_for(None, |_| {});
        run.metrics()
    };
    eprintln!(
        "{:<58} {:>6} {:>6} {:>6} | {:>7} {:>6} | {:>7} {:>6} {:>7} {:>6} | {:>7} {:>6} {:>7} {:>6}",
        "clip",
        "s",
        "unsup",
        "ball",
        "fall",
        "RMS°",
        "fall+as",
        "RMS°",
        "assist",
        "HoG",
        "welded",
        "RMS°",
        "assist",
        "HoG"
    );
    let (mut up_balance, mut up_assisted, mut up_welded, mut total) = (0.0, 0.0, 0.0, 0.0);
    let (mut clips, mut whole, mut whole_welded, mut meeting) = (0, 0, 0, 0);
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
        let alone = run(&anim, None, false);
        let assisted = run(&anim, Some(GlueParams::default()), acrobatic);
        let welded = run(&anim, Some(GlueParams::weld()), acrobatic);
        for m in [&alone, &assisted, &welded] {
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
        let welded_share = welded.assist_mean_n / welded.body_weight_n;
        let meets = !assisted.fell
            && assisted.joint_rms_deg <= ACCEPT_RMS_DEG
            && share <= ACCEPT_ASSIST_SHARE;
        meeting += usize::from(meets && !acrobatic);
        eprintln!(
            "{name:<58} {:>6.2} {:>6.2} {:>6.2} | {:>7} {:>6.2} | {:>7} {:>6.2} {:>6.1}% {:>5.1}% | {:>7} {:>6.2} {:>6.0}% {:>5.0}% {}",
            alone.sim_seconds,
            alone.reference_unsupported_s,
            alone.reference_on_ball_s,
            fall(&alone),
            alone.joint_rms_deg,
            fall(&assisted),
            assisted.joint_rms_deg,
            100.0 * share,
            100.0 * assisted.hand_of_god_mean_n / assisted.body_weight_n,
            fall(&welded),
            welded.joint_rms_deg,
            100.0 * welded_share,
            100.0 * welded.hand_of_god_mean_n / welded.body_weight_n,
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
        if ALWAYS_SUPPORTED.contains(&name.as_str()) {
            assert_eq!(alone.reference_unsupported_s, 0.0, "{name}: {alone:?}");
            assert_eq!(alone.reference_on_ball_s, 0.0, "{name}: {alone:?}");
        }
        if name == ON_ITS_TOES {
            assert!(
                alone.reference_on_ball_s > 0.25 * alone.sim_seconds,
                "{name} stands on the balls of its feet a quarter of the time or more: {alone:?}"
            );
        }
        total += alone.sim_seconds;
        up_balance += alone.fall_time_s.unwrap_or(alone.sim_seconds);
        up_assisted += assisted.fall_time_s.unwrap_or(assisted.sim_seconds);
        up_welded += welded.fall_time_s.unwrap_or(welded.sim_seconds);
        whole += usize::from(!assisted.fell);
        whole_welded += usize::from(!welded.fell);
        clips += 1;
    }
    eprintln!(
        "{clips} clips, {total:.1} s: standing {up_balance:.1} s on balance alone, \
         {up_assisted:.1} s with both assists, {up_welded:.1} s with both on the welded glue; \
         {whole} clips stand to the end with the assists, {whole_welded} on the welded glue; \
         {meeting} of the non-acrobatic clips meet the issue's bar (no fall, joint RMS ≤ \
         {ACCEPT_RMS_DEG}°, mean assist ≤ {:.0} % of the weight)",
        100.0 * ACCEPT_ASSIST_SHARE
    );
    assert!(clips > 0, "the corpus has clips");
    assert!(
        up_assisted > up_balance,
        "{up_assisted} s with assists vs {up_balance} s without"
    );
    assert!(
        up_welded > up_assisted,
        "{up_welded} s on the welded glue vs {up_assisted} s on the corner springs"
    );
}

/// Swing-foot clearance ([`control::clearance`]): in the Bandai walk's first step the mocap's
/// swinging left foot skims the floor by a few millimetres. Tracked from the simulated pelvis,
/// which rides 1–2 cm below the mocap's, it scuffs the floor and takes the load off the stance
/// foot (the character then falls at 0.6 s); carried 3 cm higher, it stays clear.
#[test]
fn the_clearance_keeps_the_bandai_walks_first_swing_foot_off_the_floor() {
    let Some(anim) = puppetry_tests::corpus_clip(
        "clearance",
        "bvh-bandai-namco/dataset-1_walk_normal_001.bvh",
    ) else {
        return;
    };
    // The largest load on the left foot while the mocap swings it down (0.05–0.16 s), and
    // when the run fell.
    let swing_load = |clearance: Option<control::clearance::ClearanceParams>| {
        let options = TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            clearance,
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        let mut load: f64 = 0.0;
        while run.time() < 0.16 {
            run.step();
            if run.time() >= 0.05 {
                load = load.max(run.stance.support.foot_force[0]);
            }
        }
        run.run_for(Some(3.0), |_| {});
        (load, run.metrics().fall_time_s)
    };
    let without = swing_load(None);
    let with = swing_load(Some(control::clearance::ClearanceParams::default()));
    eprintln!("left foot's load, fall: without {without:?}, with {with:?}");
    assert!(without.0 > 500.0, "{without:?}");
    assert!(with.0 < 50.0, "{with:?}");
    // The first step lands: the walk falls later (it still falls, in the next steps).
    let (Some(fell_without), fell_with) = (without.1, with.1) else {
        panic!("without the clearance the walk falls in its first step: {without:?}");
    };
    assert!(fell_with.is_none_or(|t| t > fell_without + 0.5), "{with:?}");
}
