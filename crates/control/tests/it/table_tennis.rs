//! The table-tennis scenario (issue 7): seeded serves hit and returned where aimed, the ball's
//! bounce on the table, the world's shapes, and the effector yaw the swings are aimed with.

use control::action::{Action, ActionParams};
use control::anatomy::{Part, Side};
use control::clip_library::ClipLibrary;
use control::ik::{TwoBoneChain, world_pose};
use control::table_tennis::{Aim, TableTennis, TableTennisOptions, ball, table, table_tennis};
use glam::DVec3;
use sim_core::ShapeKind;

/// Ten serves, aimed `aim` (seed 1: 1 s to settle, a serve every 2 s).
fn ten_serves(aim: Aim) -> control::table_tennis::TableTennisReport {
    let options = TableTennisOptions {
        seconds: 21.0,
        aim,
        ..TableTennisOptions::default()
    };
    table_tennis(&options).expect("the scenario runs")
}

#[test]
fn ten_seeded_serves_are_hit_and_returned_into_the_commanded_third() {
    // Measured (seed 1): left 10 hits, 8 returns, 8 in the left third; right 10, 9, 9.
    // 50 serves: left 50 / 44 / 41, centre 50 / 47 / 47, right 50 / 42 / 42.
    for aim in [Aim::Left, Aim::Right] {
        let r = ten_serves(aim);
        assert_eq!(r.serves, 10, "{aim:?}: {r:?}");
        assert!(!r.non_finite && r.health_resets == 0, "{aim:?}: {r:?}");
        assert!(r.hits >= 8, "{aim:?}: {r:?}");
        assert!(r.returns >= 6, "{aim:?}: {r:?}");
        assert!(r.aimed_share().is_some_and(|s| s >= 0.6), "{aim:?}: {r:?}");
        // The paddle's centre meets the ball: the geometric floor is the ball's radius plus
        // half the blade's thickness (0.032 m) for a ball met square on the centre.
        assert!(
            r.mean_paddle_miss_m.is_some_and(|m| m < 0.06),
            "{aim:?}: {r:?}"
        );
    }
}

#[test]
fn a_ball_dropped_on_the_table_bounces_with_the_balls_restitution() {
    // No serve in this session: the ball is dropped by hand.
    let options = TableTennisOptions {
        seconds: 3.0,
        first_serve_s: 100.0,
        ..TableTennisOptions::default()
    };
    let mut s = TableTennis::new(&options).expect("builds");
    let drop_m = 0.3;
    let rest = table::TOP_M + ball::RADIUS_M;
    let z = s.table().net_z() + 0.6;
    s.run_mut()
        .launch(0, DVec3::new(0.2, rest + drop_m, z), DVec3::ZERO)
        .expect("the ball");
    let (mut touched, mut apex) = (false, 0.0f64);
    for _ in 0..1500 {
        s.step();
        let world = &s.run().world;
        let p = world.world_from_body(s.ball()).translation;
        if p.y - rest < 0.002 {
            touched = true;
        } else if touched {
            apex = apex.max(p.y - rest);
            if world.point_velocity(s.ball(), p).y < 0.0 {
                break;
            }
        }
    }
    let e = (apex / drop_m).sqrt();
    eprintln!(
        "bounce on the table: speed ratio {e:.3} (set {})",
        ball::RESTITUTION
    );
    // The penalty spring-damper is set for `RESTITUTION` (0.88); the clipped damper and the
    // explicit spring at 1 ms leave it within a few hundredths.
    assert!((e - ball::RESTITUTION).abs() < 0.04, "measured {e}");
}

#[test]
fn the_world_holds_the_table_the_net_and_a_paddle_in_the_right_hand() {
    let s = TableTennis::new(&TableTennisOptions::default()).expect("builds");
    let run = s.run();
    let model = run.world.model();
    let statics: Vec<_> = model
        .shapes()
        .iter()
        .filter(|sh| sh.body == sim_core::BodyId::WORLD && sh.kind != ShapeKind::Plane)
        .collect();
    // Top, net, four legs.
    assert_eq!(statics.len(), 6);
    let top = statics[0];
    let ShapeKind::Box { half_extents } = top.kind else {
        panic!("the top is a box");
    };
    assert!((2.0 * half_extents.x - table::WIDTH_M).abs() < 1e-12);
    assert!((top.body_from_shape.translation.y + half_extents.y - table::TOP_M).abs() < 1e-12);
    let paddle = &model.shapes()[run.held_shape(0).expect("a paddle")];
    let hand = run
        .character
        .body_with_part(Part::Hand(Side::Right))
        .expect("a right hand");
    assert_eq!(paddle.body, run.character.body_id(hand));
    // The ball has its own light material, the table and paddle the model's.
    let ball = model
        .shapes()
        .iter()
        .find(|sh| sh.body == s.ball())
        .expect("the ball's shape");
    assert_eq!(ball.material, Some(ball::material()));
    assert!(top.material.is_none() && paddle.material.is_none());
}

#[test]
fn sessions_out_of_range_are_refused() {
    for options in [
        TableTennisOptions {
            seconds: -1.0,
            ..TableTennisOptions::default()
        },
        TableTennisOptions {
            interval_s: 0.5,
            ..TableTennisOptions::default()
        },
        TableTennisOptions {
            dt: 0.01,
            ..TableTennisOptions::default()
        },
    ] {
        assert!(TableTennis::new(&options).is_err(), "{options:?}");
    }
}

#[test]
fn the_effector_yaw_turns_the_paddle_face_and_keeps_it_on_the_target() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
    let lib = ClipLibrary::load_dir(&dir).expect("the shipped clips load");
    let c = lib.get("tt_forehand_low").expect("the forehand");
    let keys = c.keys.expect("keys");
    let example = control::action::Example::fit(&c.clip, keys, &mocap::CurveOptions::default())
        .expect("fits");
    let mut chain = TwoBoneChain::arm(&lib.skeleton, Side::Right).expect("an arm");
    chain.tip = keys.tip.expect("a paddle tip");
    let target = DVec3::new(-0.38, 1.02, 0.32);
    let face = |yaw: f64| {
        let params = ActionParams {
            target: Some(target),
            effector_yaw_rad: yaw,
            ..ActionParams::default()
        };
        let mut action = Action::new(&lib.skeleton, vec![example.clone()], params).expect("builds");
        let mut pose = mocap::Pose::new(lib.skeleton.len());
        action.pose_into(action.keys()[1], &mut pose);
        let (mut p, mut o) = (Vec::new(), Vec::new());
        world_pose(
            &lib.skeleton,
            &pose.rotations,
            &pose.translations,
            &mut p,
            &mut o,
        );
        let tip = p[chain.end] + o[chain.end] * chain.tip;
        let n = o[chain.end] * control::table_tennis::paddle::FOREHAND_NORMAL;
        (tip, n.x.atan2(n.z))
    };
    let (tip0, h0) = face(0.0);
    let (tip1, h1) = face(0.2);
    assert!((tip0 - target).length() < 1e-3, "{tip0}");
    assert!((tip1 - target).length() < 1e-3, "{tip1}");
    eprintln!("a 0.2 rad hand turn turned the face {:.3} rad", h1 - h0);
    // The IK that carries the turned hand back to the target turns it a little more or less.
    assert!(((h1 - h0) - 0.2).abs() < 0.08, "turned {}", h1 - h0);
}

#[test]
fn two_players_share_a_volley() {
    // Measured (seed 1, 30 s): 6 rallies; hits 13 / 11, returns 12 / 9 (player 0 / 1); the
    // longest rally 13 returns. Without the footwork (MAX_SHIFT_M = 0) rallies were at most 6
    // returns long over 60 s; with swings allowed to wind up longer than the ball's flight,
    // at most 3.
    let options = control::table_tennis::volley::VolleyOptions {
        seconds: 30.0,
        ..Default::default()
    };
    let r = control::table_tennis::volley::volley(&options).expect("runs");
    assert!(!r.non_finite && r.health_resets == 0, "{r:?}");
    assert!(r.rallies >= 4, "{r:?}");
    assert!(r.hits[0] >= 9 && r.hits[1] >= 7, "{r:?}");
    assert!(r.returns[0] >= 8 && r.returns[1] >= 5, "{r:?}");
    assert!(r.longest_rally >= 6, "{r:?}");
}
