//! Issue 7's dance scenario: the project's dance phrase tracked full body with balance, and a
//! corpus salsa clip when `PUPPETRY_CORPUS` points at the corpus.

use control::dance::{DanceOptions, dance, dance_phrase};
use control::glue::GlueParams;

#[test]
fn the_dance_phrase_on_balance_and_glue_does_not_fall_and_traces_the_normalised_com() {
    let anim = dance_phrase();
    let options = DanceOptions {
        glue: Some(GlueParams::default()),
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
fn the_corpus_salsa_clips_stand_to_the_end_on_the_welded_glue() {
    let Some(root) = std::env::var_os("PUPPETRY_CORPUS") else {
        eprintln!("PUPPETRY_CORPUS is not set: the corpus salsa clips are not tracked");
        return;
    };
    // Issue 7: a corpus dance clip with balance alone (reported: it falls), and with glue (no
    // fall). The corner springs let the dancer roll off her feet (each of the five falls
    // within 3.1 s); the welded glue holds every CMU 60/61 salsa clip up for its whole length.
    for name in ["60_01", "60_05", "60_12", "61_05", "61_12"] {
        let path = std::path::Path::new(&root).join(format!("cmu-asf-amc/{name}.amc"));
        let anim = mocap::load_any(&path, None)
            .expect("the salsa clip loads")
            .animation;
        let run = |glue: Option<GlueParams>, seconds: Option<f64>| {
            let options = DanceOptions {
                seconds,
                glue,
                ..DanceOptions::default()
            };
            dance(&anim.skeleton, &anim.clip, &options).expect("the salsa clip builds")
        };
        let alone = run(None, Some(5.0));
        let springs = run(Some(GlueParams::default()), Some(5.0));
        let weld = run(Some(GlueParams::weld()), None);
        let m = &weld.metrics;
        eprintln!(
            "{name}: balance alone fell {:?}, corner springs fell {:?}; welded glue: fell {:?} \
             over {:.2} s, joint RMS {:.2}°, glue mean {:.0} N ({:.1} body weights)",
            alone.metrics.fall_time_s,
            springs.metrics.fall_time_s,
            m.fall_time_s,
            m.sim_seconds,
            m.joint_rms_deg,
            m.assist_mean_n,
            m.assist_mean_n / m.body_weight_n
        );
        for r in [&alone, &springs, &weld] {
            assert!(
                !r.metrics.non_finite && !r.trace.is_empty(),
                "{name}: {:?}",
                r.metrics
            );
        }
        assert!(
            !m.fell,
            "{name} on the welded glue fell at {:?}",
            m.fall_time_s
        );
        // Standing on its own, not by being reset to the mocap after a blow-up.
        assert_eq!(m.health_resets, 0, "{name}: {m:?}");
        assert!(
            m.sim_seconds + 0.01 >= anim.clip.duration_s(),
            "{name}: the whole clip, {} s",
            m.sim_seconds
        );
        assert!(m.joint_rms_deg < 6.0, "{name}: {m:?}");
    }
}
