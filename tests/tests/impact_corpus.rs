//! Random impacts (issue 6): seeded balls thrown at a character tracking a corpus clip, in
//! full mode with balance, the gain scheduler and the balance watch. No run may produce NaN or
//! explode, and every run must end either recovered (balanced, every scheduled gain back) or
//! fallen (lost its balance and down), never stuck in between.

use control::balance::BalanceParams;
use control::reactions::{LoseBalanceParams, PropDef, SchedulerParams};
use control::rng::SplitMix64;
use control::track::{Mode, TrackOptions, TrackRun};
use glam::DVec3;

#[test]
fn ten_seeded_random_impacts_end_recovered_or_fallen_never_in_between() {
    let Some(anim) = puppetry_tests::corpus_clip("impact_corpus", "bvh-games105/idle.bvh") else {
        return;
    };
    let mut rng = SplitMix64::new(0x5eed_0006);
    let (mut recovered, mut fallen) = (0, 0);
    for run_index in 0..10 {
        let mass = rng.range(0.5, 3.0);
        let speed = rng.range(2.0, 12.0);
        let mut options = TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            props: vec![PropDef {
                mass_kg: mass,
                radius_m: 0.06,
            }],
            ..TrackOptions::default()
        };
        options.reactions.scheduler = Some(SchedulerParams::default());
        options.reactions.lose_balance = Some(LoseBalanceParams::default());
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        let seconds = run.reference.duration_s().min(3.3);
        let steps = (seconds / run.options.dt) as usize;
        let target = rng.below(run.character.body_count());
        let target = target.min(run.character.body_count() - 1);
        let angle = rng.range(0.0, std::f64::consts::TAU);
        let lift = rng.range(-0.3, 0.3);
        let mut events = Vec::new();
        let mut max_speed: f64 = 0.0;
        for i in 0..steps {
            if i == 1000 {
                let id = run.character.body_id(target);
                let aim = run.world.world_from_body(id).translation;
                let from_dir = DVec3::new(angle.cos(), lift, angle.sin()).normalize();
                run.launch(0, aim + 0.8 * from_dir, -speed * from_dir)
                    .expect("a prop");
            }
            run.step();
            events.extend(run.events().iter().map(|e| e.name()));
            for b in 0..run.character.body_count() {
                let v = run
                    .world
                    .body_velocity(run.character.body_id(b))
                    .linear
                    .length();
                max_speed = max_speed.max(v);
            }
        }
        let m = run.metrics();
        let back = run
            .effective_gain_scale()
            .iter()
            .all(|&g| (g - 1.0).abs() < 1e-9);
        let lost = run.reactions.lost;
        eprintln!(
            "run {run_index}: {mass:.2} kg at {speed:.1} m/s on {:?}: impacts {}, lost {lost}, \
             fell {}, gains back {back}, joint RMS {:.2}°, max body speed {max_speed:.1} m/s",
            run.character.plan.bodies[target].part,
            events.iter().filter(|e| **e == "impact").count(),
            m.fell,
            m.joint_rms_deg
        );
        assert!(!m.non_finite && max_speed < 50.0, "run {run_index}: {m:?}");
        if lost || m.fell {
            assert!(
                m.fell && lost,
                "run {run_index}: lost {lost} but fell {}",
                m.fell
            );
            fallen += 1;
        } else {
            assert!(back, "run {run_index}: standing but gains not back");
            recovered += 1;
        }
    }
    eprintln!("{recovered} recovered, {fallen} fallen");
    assert_eq!(recovered + fallen, 10);
}
