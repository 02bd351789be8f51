//! Punches edited on the fly (issue 7's action builder): from a guard, every punch is built
//! anew from its example for a random target and speed, put into the state machine, and played
//! by a full-body character with balance.

use std::path::Path;

use control::action::{Action, ActionParams};
use control::clip_library::ClipLibrary;
use control::crowd::full_stack_options;
use control::state_machine::{MachineBuilder, Play, Trigger};
use control::track::TrackRun;
use glam::DVec3;

const DT: f64 = 1e-3;

#[test]
fn punches_at_random_targets_and_speeds_reach_them_and_the_character_stands() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
    let lib = ClipLibrary::load_dir(&dir).expect("the shipped clips load");
    // The run starts on the guard clip, the machine's first state: the reference does not
    // jump when the machine takes over.
    let guard_clip = &lib.get("guard").expect("guard").clip;
    let mut run =
        TrackRun::new(&lib.skeleton, guard_clip, full_stack_options(DT)).expect("guard builds");
    let skeleton = lib.skeleton.clone();
    let examples = crate::hit_examples(&lib, &["jab", "cross"], &run.options.smoothing);

    let guard_curve = run.fit_clip(guard_clip).expect("fits");
    let mut b = MachineBuilder::new();
    let guard = b.state("guard", guard_curve, Play::Loop);
    let punch_states = [
        b.state("jab", examples[0].0.curve.clone(), Play::Once),
        b.state("cross", examples[1].0.curve.clone(), Play::Once),
    ];
    for (s, name) in punch_states.iter().zip(["jab", "cross"]) {
        b.transition(guard, *s, Trigger::Command(name.into()), 0.1);
        b.transition(*s, guard, Trigger::EndOfClip, 0.2);
    }
    run.play(b.build(guard).expect("builds")).expect("plays");
    let lift = DVec3::new(0.0, run.ground_offset(), 0.0);

    let mut seed: u64 = 0x0ac7_10e5;
    let mut random = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    // Per punch: (target in the world, when its hit is due, which example).
    let mut pending: Option<(DVec3, f64, usize)> = None;
    let (mut punches, mut worst_ref, mut sim_sum, mut sim_worst) = (0, 0.0f64, 0.0, 0.0f64);
    // The simulated pelvis's heading against the reference's, at the hits, degrees.
    let mut turned = 0.0f64;
    let yaw = |q: glam::DQuat| {
        let f = q * DVec3::Z;
        f.x.atan2(f.z).to_degrees()
    };
    let mut next = 1.0;
    let steps = (30.0 / DT) as usize;
    for _ in 0..steps {
        let t = run.time();
        if pending.is_none() && t >= next {
            let k = usize::from(random() < 0.5);
            let (ex, _, fist) = &examples[k];
            // Within ±8 cm across and 6–16 cm short of the example's fist: the example's arm
            // is nearly straight at the hit, so farther targets would be out of reach.
            let offset = DVec3::new(
                0.16 * (random() - 0.5),
                0.16 * (random() - 0.5),
                -0.06 - 0.1 * random(),
            );
            let params = ActionParams {
                target: Some(*fist + offset),
                alpha: 0.8 + 0.45 * random(),
                ..ActionParams::default()
            };
            let mut action = Action::new(&skeleton, vec![ex.clone()], params).expect("builds");
            let ik = action.ik_report().expect("a target");
            assert!(ik.reachable && ik.error_m < 1e-3, "{ik:?}");
            let (clip, keys) = action.to_clip(120.0).expect("samples");
            let curve = run.fit_clip(&clip).expect("fits");
            let machine = run.reference.machine_mut().expect("a machine");
            machine
                .set_curve(punch_states[k], curve)
                .expect("not playing");
            assert!(machine.command(["jab", "cross"][k]));
            pending = Some((*fist + offset + lift, t + keys.hit_s, k));
        }
        run.step();
        if let Some((target, hit_t, k)) = pending
            && (run.time() - hit_t).abs() < 0.5 * DT
        {
            let chain = examples[k].1;
            let p = run.reference.joint_pose();
            let reference_fist =
                crate::effector_at(&skeleton, &chain, &p.rotations, &p.translations);
            worst_ref = worst_ref.max((reference_fist - target).length());
            let hand = crate::effector_body(&run, &chain);
            let sim = run.world.world_from_body(run.character.body_id(hand));
            let e = (sim.transform_point(chain.tip) - target).length();
            sim_sum += e;
            sim_worst = sim_worst.max(e);
            let pelvis = run.world.world_from_body(run.character.body_id(0)).rotation;
            turned = turned.max((yaw(pelvis) - yaw(p.rotations[0])).abs());
            punches += 1;
            pending = None;
            next = run.time() + 0.9 + random();
        }
    }
    let m = run.metrics();
    eprintln!(
        "{punches} punches: reference fist within {:.1} mm of the target at the hit; simulated \
         fist {:.1} cm on average, {:.1} cm at worst; pelvis heading off by {turned:.1}° at most; \
         fell {}",
        worst_ref * 1e3,
        sim_sum / punches.max(1) as f64 * 100.0,
        sim_worst * 100.0,
        m.fell
    );
    assert!(punches >= 12, "{punches}");
    assert!(!m.fell && !m.non_finite, "fell at {:?}", m.fall_time_s);
    // The reference reaches the target up to the refit of the sampled clip.
    assert!(worst_ref < 5e-3, "reference fist {worst_ref} m off");
    // The simulation lags the reference and turns a little on its feet under the punches.
    assert!(
        sim_sum / (punches as f64) < 0.05 && sim_worst < 0.12,
        "simulated fist off"
    );
    assert!(
        turned < 10.0,
        "the character turned {turned}° away from the reference"
    );
}
