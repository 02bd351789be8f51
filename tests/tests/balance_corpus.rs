//! Balance in full mode over the corpus (issue 5): it never breaks a run numerically, and it
//! keeps characters up at least as long, in total, as tracking alone.

use control::balance::BalanceParams;
use control::track::{Mode, TrackOptions, TrackRun};

/// Body speed above which a run counts as exploded, m/s.
const MAX_SPEED: f64 = 50.0;

#[test]
fn balance_in_full_mode_over_the_corpus() {
    let Some(dir) = puppetry_tests::corpus_or_skip("balance_full_mode") else {
        return;
    };
    // Time standing per run: until the fall, or the whole clip, s.
    let (mut up_without, mut up_with, mut total) = (0.0, 0.0, 0.0);
    let (mut better, mut worse, mut clips) = (0, 0, 0);
    eprintln!(
        "{:<48} {:>7} {:>9} {:>9}",
        "clip", "seconds", "fall", "fall+bal"
    );
    for path in puppetry_tests::corpus_files(&dir, &["bvh", "amc"]) {
        let anim = mocap::load_any(&path, None)
            .expect("corpus loads")
            .animation;
        let (mut standing, mut seconds) = ([0.0; 2], 0.0);
        for (i, balance) in [None, Some(BalanceParams::default())]
            .into_iter()
            .enumerate()
        {
            let options = TrackOptions {
                mode: Mode::Full,
                balance,
                ..TrackOptions::default()
            };
            let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
            run.run_for(None, |_| {});
            let m = run.metrics();
            assert!(
                !m.non_finite && m.max_body_speed < MAX_SPEED,
                "{} (balance {}): {m:?}",
                path.display(),
                balance.is_some()
            );
            standing[i] = m.fall_time_s.unwrap_or(m.sim_seconds);
            seconds = m.sim_seconds;
        }
        let name = path
            .strip_prefix(&dir)
            .unwrap_or(&path)
            .display()
            .to_string();
        eprintln!(
            "{name:<48} {seconds:>7.2} {:>9.2} {:>9.2}",
            standing[0], standing[1]
        );
        total += seconds;
        up_without += standing[0];
        up_with += standing[1];
        clips += 1;
        better += usize::from(standing[1] > standing[0] + 0.05);
        worse += usize::from(standing[1] + 0.05 < standing[0]);
    }
    eprintln!(
        "{clips} clips, {total:.1} s: standing {up_without:.1} s without balance, {up_with:.1} s \
         with; longer on {better}, shorter on {worse}"
    );
    // Balance without stepping cannot keep a walker up, but on the whole it must help.
    assert!(
        up_with > up_without,
        "{up_with} s with vs {up_without} s without balance"
    );
}
