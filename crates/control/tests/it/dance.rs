//! Issue 7's dance scenario: the project's dance phrase tracked full body with balance, and a
//! corpus salsa clip when `PUPPETRY_CORPUS` points at the corpus.

use control::dance::{DanceOptions, dance, dance_phrase};

#[test]
fn the_dance_phrase_on_balance_and_glue_does_not_fall_and_traces_the_normalised_com() {
    let anim = dance_phrase();
    let options = DanceOptions {
        glue: true,
        ..DanceOptions::default()
    };
    let r = dance(&anim.skeleton, &anim.clip, &options).expect("the phrase builds");
    let m = &r.metrics;
    eprintln!(
        "glue: fell {} at {:?}; joint RMS {:.2}°, COM RMS {:.3} m, assist mean {:.1} N, slide {:.3} m",
        m.fell, m.fall_time_s, m.joint_rms_deg, m.com_rms_m, m.assist_mean_n, m.foot_slide_m
    );
    assert!(!m.non_finite);
    assert!(!m.fell, "fell at {:?}", m.fall_time_s);
    assert!(
        m.sim_seconds > 7.9,
        "the whole 8 s phrase: {}",
        m.sim_seconds
    );
    // 20 samples a second, each with both normalised COMs while the feet stand.
    assert!((r.trace.len() as f64 - 20.0 * m.sim_seconds).abs() <= 2.0);
    let both = r
        .trace
        .iter()
        .filter(|c| c.reference.is_some() && c.simulated.is_some())
        .count();
    assert!(
        both * 10 >= r.trace.len() * 9,
        "{both} of {}",
        r.trace.len()
    );
    // The phrase shifts the weight: the reference's COM crosses the middle of the feet.
    let s: Vec<f64> = r
        .trace
        .iter()
        .filter_map(|c| c.reference.map(|v| v.x))
        .collect();
    let (lo, hi) = s
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    assert!(lo < 0.45 && hi > 0.55, "s from {lo} to {hi}");
}

#[test]
fn the_dance_phrase_without_assists_runs_and_reports() {
    // TODO(lateral balance): with the virtual-actuator balance alone the phrase's 2 cm weight
    // shifts pump the COM sideways until the character falls (at 5.3 s); glue holds it.
    let anim = dance_phrase();
    let r = dance(&anim.skeleton, &anim.clip, &DanceOptions::default()).expect("builds");
    let m = &r.metrics;
    eprintln!("no assist: fell {} at {:?}", m.fell, m.fall_time_s);
    assert!(!m.non_finite);
    assert_eq!(m.assist_mean_n, 0.0);
    assert!(m.sim_seconds > 7.9);
}

#[test]
fn a_corpus_salsa_clip_runs_and_reports() {
    let Some(root) = std::env::var_os("PUPPETRY_CORPUS") else {
        eprintln!("PUPPETRY_CORPUS is not set: the corpus salsa clip is not tracked");
        return;
    };
    let path = std::path::Path::new(&root).join("cmu-asf-amc/60_01.amc");
    let loaded = mocap::load_any(&path, None).expect("60_01 loads");
    let anim = loaded.animation;
    for glue in [false, true] {
        let options = DanceOptions {
            seconds: Some(5.0),
            glue,
            ..DanceOptions::default()
        };
        let r = dance(&anim.skeleton, &anim.clip, &options).expect("60_01 builds");
        let m = &r.metrics;
        // TODO(dance balance): both fall (at 1.4 s) today; this pins that it runs and reports.
        eprintln!("60_01, glue {glue}: fell {} at {:?}", m.fell, m.fall_time_s);
        assert!(!m.non_finite);
        assert!((m.sim_seconds - 5.0).abs() < 0.01);
        assert!(!r.trace.is_empty());
    }
}
