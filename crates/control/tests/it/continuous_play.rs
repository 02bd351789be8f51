//! Issue 7's acceptance test: continuous play on one full-body character with balance: idle,
//! then random punches (jabs and crosses to the head and body) from a boxing guard, then idle again, for 60 s, without falling, and
//! with no reference discontinuity at the transitions (the reference joint speeds and their
//! step-to-step changes stay within the clips' own).

use std::path::Path;

use control::clip_library::ClipLibrary;
use control::crowd::{default_animation, full_stack_options};
use control::state_machine::{MachineBuilder, Play, StateMachine, Trigger};
use control::track::TrackRun;
use mocap::{MotionCurve, Pose};

const DT: f64 = 1e-3;
const SECONDS: f64 = 60.0;

fn library() -> ClipLibrary {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
    ClipLibrary::load_dir(&dir).expect("the shipped clips load")
}

/// The punches, each a state entered from the guard by the command of its name.
const PUNCHES: [&str; 4] = ["jab", "cross", "jab_body", "cross_body"];

/// The boxing machine on `run`'s character, and the fitted curves (idle, guard, punches).
fn boxing(run: &TrackRun, lib: &ClipLibrary) -> (StateMachine, Vec<MotionCurve>) {
    let idle_clip = default_animation().clip;
    let fit = |c: &mocap::Clip| run.fit_clip(c).expect("fits");
    let mut curves = vec![fit(&idle_clip), fit(&lib.get("guard").expect("guard").clip)];
    curves.extend(PUNCHES.map(|p| fit(&lib.get(p).expect("a punch").clip)));
    let mut b = MachineBuilder::new();
    let idle = b.state("idle", curves[0].clone(), Play::Loop);
    let guard = b.state("guard", curves[1].clone(), Play::Loop);
    b.transition(idle, guard, Trigger::Command("fight".into()), 0.6);
    b.transition(guard, idle, Trigger::Command("rest".into()), 0.6);
    for (k, name) in PUNCHES.iter().enumerate() {
        let punch = b.state(name, curves[2 + k].clone(), Play::Once);
        b.transition(guard, punch, Trigger::Command((*name).into()), 0.1);
        b.transition(punch, guard, Trigger::EndOfClip, 0.2);
    }
    (b.build(idle).expect("builds"), curves)
}

/// Largest joint angular speed and largest change of it between consecutive poses.
fn track_speeds(prev: Option<&Pose>, p: &Pose, top: &mut f64, jump: &mut f64) {
    for j in 0..p.len() {
        *top = top.max(p.angular_velocities[j].length());
        if let Some(q) = prev {
            *jump = jump.max((p.angular_velocities[j] - q.angular_velocities[j]).length());
        }
    }
}

#[test]
fn sixty_seconds_of_idle_random_punches_and_idle_without_falling_or_reference_jumps() {
    let turned = play_sixty_seconds(full_stack_options(DT));
    // TODO(heading control): nothing but the feet's friction holds the character's heading.
    // Since the stabilizer keeps both feet loaded it turns 3.3° over this run (and with seeds
    // 1–3); before, a few crosses turned it on its feet by several degrees each (10°, 13–24°
    // with other seeds). Pinned so it gets no worse.
    assert!(
        turned < 30.0,
        "the character turned {turned}° away from the reference"
    );
}

#[test]
fn with_foot_glue_the_character_also_keeps_its_heading() {
    let mut options = full_stack_options(DT);
    options.glue = Some(control::glue::GlueParams::default());
    let turned = play_sixty_seconds(options);
    assert!(
        turned < 5.0,
        "the character turned {turned}° away from the reference"
    );
}

/// Plays the script on a character with `options`, checks what both tests check, and returns
/// how far the simulated pelvis's heading got from the reference's, degrees.
fn play_sixty_seconds(options: control::track::TrackOptions) -> f64 {
    let anim = default_animation();
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("idle builds");
    let lib = library();
    let (machine, curves) = boxing(&run, &lib);
    run.play(machine).expect("same skeleton");

    // The clips' own speeds, sampled at the run's step.
    let (mut clip_top, mut clip_jump) = (0.0f64, 0.0f64);
    for c in &curves {
        let mut prev: Option<Pose> = None;
        for k in 0..=(c.duration_s() / DT) as usize {
            let p = c.evaluate(k as f64 * DT);
            track_speeds(prev.as_ref(), &p, &mut clip_top, &mut clip_jump);
            prev = Some(p);
        }
    }

    // Idle for 5 s, guard up, a punch every 0.8–2 s (random, seeded), guard down at 50 s.
    let mut seed: u64 = 0x5eed_cafe;
    let mut random = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut next_punch = 7.0;
    let (mut fought, mut rested) = (false, false);
    let (mut punches, mut top, mut jump) = (0, 0.0f64, 0.0f64);
    // The pose itself: the largest joint rotation and root move in one step.
    let (mut turn, mut root_move) = (0.0f64, 0.0f64);
    // The simulated pelvis's heading against the reference root's, degrees.
    let mut turned = 0.0f64;
    let yaw = |q: glam::DQuat| {
        let f = q * glam::DVec3::Z;
        f.x.atan2(f.z).to_degrees()
    };
    let mut prev: Option<Pose> = None;
    let steps = (SECONDS / DT) as usize;
    for _ in 0..steps {
        let t = run.time();
        let machine = run.reference.machine_mut().expect("a machine");
        if !fought && t >= 5.0 {
            fought = machine.command("fight");
        }
        if fought && !rested && t >= 50.0 {
            rested = machine.command("rest");
        }
        if fought && !rested && t >= next_punch && t < 49.0 {
            let which = PUNCHES[((random() * 4.0) as usize).min(3)];
            // Refused while the last punch is still out: tried again next step.
            if machine.command(which) {
                punches += 1;
                next_punch = t + 0.8 + 1.2 * random();
            }
        }
        run.step();
        let p = run.reference.joint_pose();
        track_speeds(prev.as_ref(), p, &mut top, &mut jump);
        if let Some(q) = &prev {
            for j in 0..p.len() {
                turn = turn.max(p.rotations[j].angle_between(q.rotations[j]));
            }
            root_move = root_move.max((p.translations[0] - q.translations[0]).length());
        }
        let pelvis = run.world.world_from_body(run.character.body_id(0)).rotation;
        turned = turned.max((yaw(pelvis) - yaw(p.rotations[0])).abs());
        prev = Some(p.clone());
    }
    let m = run.metrics();
    let machine = run.reference.machine().expect("a machine");
    eprintln!(
        "{punches} punches, {} transitions; fell {} ; joint RMS {:.1}° (upper {:.1}°), COM RMS {:.3} m; \
         reference peak {top:.2} rad/s (clips {clip_top:.2}), step change {jump:.3} (clips {clip_jump:.3}); \
         pelvis heading off by {turned:.1}° at most",
        machine.transitions_fired(),
        m.fell,
        m.joint_rms_deg,
        m.upper_joint_rms_deg,
        m.com_rms_m
    );
    assert!(fought && rested);
    assert!(punches >= 20, "{punches} punches");
    assert_eq!(machine.transitions_fired(), 2 * punches + 2);
    assert_eq!(machine.state_name(machine.current()), "idle");
    assert!(!m.non_finite);
    assert!(!m.fell, "fell at {:?}", m.fall_time_s);
    assert!(
        top <= clip_top * 1.02,
        "reference peak {top} vs the clips' {clip_top}"
    );
    assert!(
        jump <= clip_jump * 1.02,
        "reference step change {jump} vs the clips' {clip_jump}"
    );
    // No cut: no joint turns, and the root does not move, faster than the clips let it.
    assert!(
        turn <= clip_top * DT * 1.02,
        "a joint turned {turn} rad in one step"
    );
    assert!(root_move < 1e-3, "the root moved {root_move} m in one step");
    turned
}

#[test]
fn an_impact_on_the_guard_fires_its_transition_and_the_guard_comes_back() {
    use control::anatomy::Part;
    use control::reactions::{Event, PropDef};
    let lib = library();
    let guard_clip = &lib.get("guard").expect("guard").clip;
    let mut options = full_stack_options(DT);
    options.props = vec![PropDef {
        mass_kg: 1.0,
        radius_m: 0.06,
    }];
    let mut run = TrackRun::new(&lib.skeleton, guard_clip, options).expect("guard builds");
    let mut b = MachineBuilder::new();
    let guard = b.state("guard", run.fit_clip(guard_clip).expect("fits"), Play::Loop);
    let idle_clip = default_animation().clip;
    let hit = b.state("hit", run.fit_clip(&idle_clip).expect("fits"), Play::Loop);
    b.transition(guard, hit, Trigger::Impact, 0.15);
    b.transition(hit, guard, Trigger::Timer(1.5), 0.5);
    run.play(b.build(guard).expect("builds")).expect("plays");
    let (mut impact_at, mut entered) = (None, None);
    while run.time() < 4.0 {
        if run.time() >= 1.0 && run.time() < 1.0 + 0.5 * DT {
            assert!(control::scenario::throw_ball(
                &mut run,
                Part::Chest,
                1.5,
                8.0
            ));
        }
        run.step();
        for e in run.events() {
            if let Event::Impact { t, .. } = e {
                impact_at.get_or_insert(*t);
            }
        }
        let m = run.reference.machine().expect("a machine");
        if m.current() == hit {
            entered.get_or_insert(m.entered_at());
        }
    }
    let impact_at = impact_at.expect("the ball hits");
    let entered = entered.expect("the impact fires the transition");
    eprintln!("impact at {impact_at:.3} s, hit state entered at {entered:.3} s");
    // The step's event reaches the machine after the step; the transition starts at the
    // event's time.
    assert!(
        (entered - impact_at).abs() < 1e-9,
        "{entered} vs {impact_at}"
    );
    let m = run.reference.machine().expect("a machine");
    assert_eq!(m.current(), guard, "back in guard after the timer");
    assert!(!run.metrics().fell);
}
