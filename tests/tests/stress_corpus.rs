//! The stress harness over the corpus (issue 10): seeded episodes of 2 s, each a window of a
//! corpus clip tracked with settings drawn from the viewer's slider ranges, pokes up to 3000 N
//! for up to 0.5 s, balls up to 30 m/s and a limb switched kinematic and back. No episode may
//! produce NaN or an explosion the library's health check missed, and the check may trip in
//! at most 2 % of them: a regression guard on a 500-episode sample (3 trip today), looser than
//! the 1 %, which is a figure of the full run (`puppetry stress ../shared/mocap
//! --episodes 10000 --threads 2 --seed 10`: 1.03 %, README.md has its history).

use control::stress::{self, StressParams};

/// Episodes here: a sample of the full run, ~15 s on two cores.
const EPISODES: usize = 500;

#[test]
fn stress_episodes_over_the_corpus_stay_finite_and_rarely_trip_the_health_check() {
    let Some(dir) = puppetry_tests::corpus_or_skip("stress_corpus") else {
        return;
    };
    let clips: Vec<mocap::Animation> = puppetry_tests::corpus_files(&dir, &["bvh", "amc"])
        .iter()
        .map(|p| mocap::load_any(p, None).expect("corpus loads").animation)
        .filter(|a| a.clip.num_frames() >= 2)
        .collect();
    assert!(clips.len() > 10, "the corpus has clips");
    let r = stress::run(&clips, EPISODES, 10, 2, &StressParams::default()).expect("runs");
    eprintln!(
        "{} episodes over {} clips: {} steps in {:.1} s; non-finite {}, unrecovered {}, \
         resets {} in {} episodes, props parked {}, falls {}, max speed {:.1} m/s (props \
         {:.1}), max kinetic energy {:.1} J/kg",
        r.episodes,
        clips.len(),
        r.steps,
        r.wall_s,
        r.non_finite,
        r.unrecovered,
        r.health_resets,
        r.episodes_with_resets,
        r.props_parked,
        r.falls,
        r.max_speed_m_s,
        r.max_prop_speed_m_s,
        r.max_kinetic_energy_j_per_kg
    );
    for e in &r.notable {
        eprintln!("  {e:?}");
    }
    assert!(r.build_errors.is_empty(), "{:?}", r.build_errors);
    assert_eq!(r.steps, EPISODES as u64 * 2000);
    assert_eq!((r.non_finite, r.unrecovered), (0, 0), "{:?}", r.notable);
    assert!(
        r.episodes_with_resets * 50 <= r.episodes,
        "health resets in {} of {} episodes",
        r.episodes_with_resets,
        r.episodes
    );
    // The episodes are hard: some characters go down.
    assert!(r.falls > 0 && r.max_speed_m_s > 5.0, "{r:?}");
}
