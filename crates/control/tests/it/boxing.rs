//! Issue 7's boxing acceptance: two full-body characters with balance spar for 60 s (seeded,
//! default settings); punches land through contact, every hit is recovered from within 1.5 s,
//! nobody falls.

use control::boxing::{Bout, BoxingOptions, boxing};

#[test]
fn sixty_seconds_of_sparring_land_ten_hits_without_a_fall_and_recover_from_each() {
    let r = boxing(&BoxingOptions::default()).expect("a bout");
    eprintln!("{r:?}");
    assert!(!r.non_finite);
    assert_eq!(r.health_resets, 0);
    assert!(r.punches >= 40, "{} punches", r.punches);
    assert!(r.hits >= 10, "{} hits of {} punches", r.hits, r.punches);
    assert!(r.head_hits > 0 && r.head_hits < r.hits, "{r:?}");
    // A punch is a hit or a block or neither, never both. (The guards blocked 15 of seed 1's
    // punches while the glue let the feet rock; held still, the boxers land 64 of 68.)
    assert!(r.hits + r.blocked <= r.punches, "{r:?}");
    assert_eq!(r.falls, 0);
    assert_eq!(r.unrecovered, 0);
    let worst = r.max_recovery_s.expect("hits were recovered from");
    assert!(worst <= 1.5, "a hit took {worst} s to recover from");
    let pose = r.max_pose_recovery_s.expect("poses were watched");
    assert!(pose <= 1.5, "a pose took {pose} s to come back");
}

#[test]
fn other_seeds_meet_the_acceptance_too() {
    for seed in 2..5 {
        let r = boxing(&BoxingOptions {
            seed,
            ..BoxingOptions::default()
        })
        .expect("a bout");
        eprintln!("seed {seed}: {r:?}");
        assert!(!r.non_finite && r.falls == 0 && r.unrecovered == 0, "{r:?}");
        assert!(r.hits >= 10, "{r:?}");
        assert!(r.max_recovery_s.is_some_and(|s| s <= 1.5), "{r:?}");
        assert!(r.max_pose_recovery_s.is_some_and(|s| s <= 1.5), "{r:?}");
    }
}

#[test]
fn the_two_boxers_share_one_world_and_touch_only_through_punches() {
    // Without punches (a wait longer than the bout), the two guards never touch and stand.
    let mut bout = Bout::new(&BoxingOptions {
        seconds: 3.0,
        interval_s: (10.0, 10.0),
        ..BoxingOptions::default()
    })
    .expect("a bout");
    let duel = bout.duel();
    let n = duel.run(0).character.body_count() + duel.run(1).character.body_count();
    assert_eq!(
        duel.world().model().body_count(),
        n + 1,
        "both characters, one world"
    );
    let mut touched = false;
    while !bout.finished() {
        bout.step().expect("steps");
        let d = bout.duel();
        touched |= d.world().contacts().iter().any(|c| {
            let a = d.run(0).character.plan_index(c.body_a).is_some();
            let b = d.run(1).character.plan_index(c.body_b).is_some();
            let a2 = d.run(1).character.plan_index(c.body_a).is_some();
            let b2 = d.run(0).character.plan_index(c.body_b).is_some();
            (a && b) || (a2 && b2)
        });
    }
    let r = bout.report();
    assert_eq!((r.punches, r.hits, r.falls), (0, 0, 0));
    assert!(!touched);
    // Each boxer stands where it was put, facing the other.
    let d = bout.duel();
    let z = |i: usize| {
        d.world()
            .world_from_body(d.run(i).character.body_id(0))
            .translation
            .z
    };
    assert!(
        (z(0) + 0.425).abs() < 0.03 && (z(1) - 0.425).abs() < 0.03,
        "{} {}",
        z(0),
        z(1)
    );
}

#[test]
fn bad_bout_options_are_errors() {
    for o in [
        BoxingOptions {
            seconds: f64::NAN,
            ..BoxingOptions::default()
        },
        BoxingOptions {
            distance_m: 0.0,
            ..BoxingOptions::default()
        },
        BoxingOptions {
            interval_s: (2.0, 1.0),
            ..BoxingOptions::default()
        },
        BoxingOptions {
            dt: -1.0,
            ..BoxingOptions::default()
        },
    ] {
        assert!(Bout::new(&o).is_err(), "{o:?}");
    }
}
