//! Determinism (issue 10): the same inputs replay to the bit-identical state hash, run after run
//! and on 1 or 2 threads.
//!
//! The run is the full controller stack with every assist on (full mode, virtual balance, hand
//! of God and foot glue) so that every term that reads or writes state is in the hash.

use control::crowd::{Crowd, full_stack_options};
use control::glue::GlueParams;
use control::hand_of_god::HandOfGodParams;
use control::track::{TrackOptions, TrackRun};

/// Simulated seconds per run.
const SECONDS: f64 = 3.0;
/// Runs compared.
const REPEATS: usize = 5;

fn options() -> TrackOptions {
    TrackOptions {
        hand_of_god: Some(HandOfGodParams::default()),
        glue: Some(GlueParams::default()),
        ..full_stack_options(1e-3)
    }
}

fn idle() -> mocap::Animation {
    control::crowd::default_animation()
}

/// A corpus walk (moves the feet, so glue lets go and lands again), when the corpus is there.
fn corpus_walk(test: &str) -> Option<mocap::Animation> {
    puppetry_tests::corpus_clip(test, "bvh-games105/walk_forward.bvh")
}

/// State hash after `SECONDS` of tracking `anim`, and the metrics' finiteness.
fn hash_after(anim: &mocap::Animation, options: &TrackOptions) -> u64 {
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options.clone())
        .unwrap_or_else(|e| panic!("{e}"));
    run.run_for(Some(SECONDS), |_| {});
    assert!(!run.metrics().non_finite, "the run went non-finite");
    run.world.state_hash()
}

fn assert_repeats(label: &str, anim: &mocap::Animation) {
    let options = options();
    let hashes: Vec<u64> = (0..REPEATS).map(|_| hash_after(anim, &options)).collect();
    eprintln!("{label}: {:016x} ({REPEATS} runs)", hashes[0]);
    assert!(
        hashes.iter().all(|&h| h == hashes[0]),
        "{label}: state hashes differ across {REPEATS} identical runs: {hashes:016x?}"
    );
}

#[test]
fn idle_full_stack_replays_to_the_same_state_hash_five_times() {
    assert_repeats("idle", &idle());
}

#[test]
fn corpus_walk_full_stack_replays_to_the_same_state_hash_five_times() {
    let Some(walk) =
        corpus_walk("corpus_walk_full_stack_replays_to_the_same_state_hash_five_times")
    else {
        return;
    };
    assert_repeats("walk_forward", &walk);
}

/// Per-character hashes of a crowd of distinct characters stepped on `threads` threads.
fn crowd_hashes(anims: &[mocap::Animation], threads: usize) -> Vec<u64> {
    let options = options();
    let first = &anims[0];
    let mut crowd = Crowd::new(&first.skeleton, &first.clip, options.clone(), 1, threads)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(crowd.threads(), threads);
    // Distinct characters: other clips, and the idle clip at other gains, so that a mix-up of
    // characters between threads would show in the hashes.
    for (i, anim) in anims.iter().enumerate().skip(1) {
        let mut o = options.clone();
        o.tracking.stiffness *= 1.0 + 0.1 * i as f64;
        let run = TrackRun::new(&anim.skeleton, &anim.clip, o).unwrap_or_else(|e| panic!("{e}"));
        crowd.runs.push(run);
    }
    crowd.advance((SECONDS / 1e-3).round() as u64);
    crowd.runs.iter().map(|r| r.world.state_hash()).collect()
}

#[test]
fn crowd_gives_the_same_per_character_hashes_on_one_and_two_threads() {
    let mut anims = vec![idle(), idle(), idle()];
    if let Some(walk) =
        corpus_walk("crowd_gives_the_same_per_character_hashes_on_one_and_two_threads")
    {
        anims.push(walk);
    }
    let one = crowd_hashes(&anims, 1);
    let two = crowd_hashes(&anims, 2);
    eprintln!("1 thread: {one:016x?}\n2 threads: {two:016x?}");
    assert_eq!(
        one, two,
        "per-character hashes differ between 1 and 2 threads"
    );
    // The characters differ, so equal hashes are not all the same number.
    assert!(one[0] != one[1], "the characters were meant to differ");
    // And a character in the crowd ends where the same run on its own ends.
    assert_eq!(one[0], hash_after(&anims[0], &options()));
}

/// Recorded inputs with pokes: stress episodes (a clip window, random settings, pokes, balls, a
/// limb switched kinematic and back) replay to the same final state hashes five times, and the
/// stress run folds them to the same hash on 1 and 2 threads.
#[test]
fn stress_episodes_with_pokes_replay_to_the_same_hashes_on_one_and_two_threads() {
    use control::stress::{self, StressParams};
    let mut clips = vec![idle()];
    if let Some(walk) = corpus_walk("stress_episodes_with_pokes_replay") {
        clips.push(walk);
    }
    let params = StressParams::default();
    let bodies = [17, 17];
    let episodes: Vec<_> = (0..4)
        .map(|i| stress::episode(7, i, &clips, &params, &bodies))
        .collect();
    assert!(
        episodes.iter().any(|e| !e.pokes.is_empty()),
        "the draw has pokes"
    );
    let hashes = |_: usize| -> Vec<u64> {
        episodes
            .iter()
            .map(|e| {
                stress::run_episode(&clips, e, &params)
                    .unwrap_or_else(|err| panic!("{err}"))
                    .state_hash
            })
            .collect()
    };
    let first = hashes(0);
    for i in 1..REPEATS {
        assert_eq!(hashes(i), first, "replay {i} differs");
    }
    let one = stress::run(&clips, 6, 7, 1, &params).unwrap_or_else(|e| panic!("{e}"));
    let two = stress::run(&clips, 6, 7, 2, &params).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("episode hashes {first:016x?}; run hash {:016x}", one.hash);
    assert_eq!(
        one.hash, two.hash,
        "the stress run differs between 1 and 2 threads"
    );
}
