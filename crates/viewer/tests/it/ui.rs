//! The viewer's UI driven headless with kittest (issue 8): widgets are found by their labels
//! through AccessKit, pointer events go through egui as a user's would, and every assertion is
//! on the library's state (the world's servo gains, the run's assist, time, forces and motion),
//! not on pixels. Nothing is rendered, so these need no GPU or display, except the last test,
//! which renders a drag with wgpu (lavapipe without a GPU) to see the force line drawn.

use eframe::egui;
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::DVec3;
use puppetry_viewer::{App, default_scene};
use sim_core::BodyId;

/// One frame's wall time: 1/60 s, 16 steps of 1 ms.
const FRAME_S: f64 = 1.0 / 60.0;

fn harness() -> Harness<'static, App> {
    let mut app = App::new(default_scene().expect("the idle clip loads"));
    app.fixed_frame_dt = Some(FRAME_S);
    Harness::builder()
        .with_size(egui::vec2(1280.0, 900.0))
        .build_ui_state(|ui, app: &mut App| app.show(ui), app)
}

/// A harness that renders `app` with wgpu; `None`, said on stderr, when wgpu finds no adapter
/// at all (kittest panics then), as the screenshot test skips without xvfb.
fn wgpu_harness(app: App) -> Option<Harness<'static, App>> {
    let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Harness::builder()
            .with_size(egui::vec2(1280.0, 900.0))
            .wgpu()
            .build_ui_state(|ui, app: &mut App| app.show(ui), app)
    }));
    if built.is_err() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI installs lavapipe: a wgpu adapter must be there"
        );
        eprintln!("skipped: no wgpu adapter to render with; CI installs lavapipe");
    }
    built.ok()
}

fn frames(h: &mut Harness<'_, App>, n: usize) {
    for _ in 0..n {
        h.step();
    }
}

/// Sum of the servo stiffnesses in the world, N·m/rad.
fn total_kp(app: &App) -> f64 {
    app.run.world.pd().kp().iter().sum()
}

#[test]
fn moving_the_stiffness_slider_changes_the_servo_gains_on_the_next_step() {
    let mut h = harness();
    // Stable PD puts every servo's stiffness in the world's PD gains, where it can be read.
    h.get_by_label("stable PD").click();
    frames(&mut h, 3);
    assert!(h.state().run.options.tracking.stable_pd);
    let k = h.state().run.options.tracking.stiffness;
    let before = total_kp(h.state());
    assert!(before > 0.0);
    h.get_by_role_and_label(Role::Slider, "k' (1/s²)")
        .set_value_accesskit(0.5 * k);
    // The frame that handles the slider steps first, then takes the new value...
    h.step();
    let k_new = h.state().run.options.tracking.stiffness;
    assert!((k_new - 0.5 * k).abs() < 1e-9 * k, "{k} -> {k_new}");
    // ...which the servos use from the next step on (kp = k'·I: halved, up to the change of
    // the joint inertias over one frame of motion).
    h.step();
    let after = total_kp(h.state());
    let ratio = after / before;
    assert!((ratio - 0.5).abs() < 0.02, "kp {before} -> {after}");
}

#[test]
fn toggling_the_hand_of_god_changes_the_reported_assist() {
    let mut h = harness();
    frames(&mut h, 5);
    assert!(h.state().run.options.hand_of_god.is_none());
    assert_eq!(h.state().run.last_step().assist_n, 0.0);
    h.get_by_label("hand of God").click();
    frames(&mut h, 2);
    let gate = |h: &Harness<'_, App>| h.state().run.options.hand_of_god.and_then(|p| p.gate);
    assert!(gate(&h).is_some(), "only while needed, by default");
    frames(&mut h, 8);
    let gated = h.state().run.last_step().assist_n;
    // All the time: the standing character's COM is never exactly on its target.
    h.get_by_label("hand of God only while needed").click();
    frames(&mut h, 10);
    assert!(h.state().run.options.hand_of_god.is_some());
    assert!(gate(&h).is_none());
    let assist = h.state().run.last_step().assist_n;
    assert!(gated < assist, "gated {gated} N, ungated {assist} N");
    assert!(assist > 0.0, "assist {assist} N");
    assert!(h.state().run.metrics().assist_mean_n > 0.0);
    // The panel reports the library's number.
    h.get_by_label(&format!(
        "assist now {:.0} N, mean {:.1} N ({:.1} % of weight)",
        assist,
        h.state().run.metrics().assist_mean_n,
        100.0 * h.state().run.metrics().assist_mean_n / h.state().run.metrics().body_weight_n
    ));
    // All of it from the hand of God: the glue is off.
    let m = h.state().run.metrics();
    assert_eq!(m.glue_mean_n, 0.0);
    h.get_by_label(&format!(
        "of which hand of God {:.1} N, glue 0.0 N",
        m.hand_of_god_mean_n
    ));
    h.get_by_label("hand of God").click();
    frames(&mut h, 2);
    assert!(h.state().run.options.hand_of_god.is_none());
    assert_eq!(h.state().run.last_step().assist_n, 0.0);
}

#[test]
fn the_glue_gate_switch_sets_whether_the_glue_holds_only_while_needed() {
    let mut h = harness();
    frames(&mut h, 3);
    let gate = |h: &Harness<'_, App>| h.state().run.options.glue.map(|g| g.gate.is_some());
    assert_eq!(gate(&h), None, "no glue by default");
    assert!(h.query_by_label("glue only while needed").is_none());
    h.get_by_label("foot glue").click();
    frames(&mut h, 2);
    assert_eq!(gate(&h), Some(true), "gated by default");
    // The panel shows how much of the glue acted, from the library's share.
    let share = h.state().run.glue.as_ref().expect("a glue").share;
    let label = puppetry_viewer::gate_label([None, Some(share)]).expect("a label");
    assert_eq!(label, format!("needed now: glue {:.0} %", 100.0 * share));
    h.get_by_label(&label);
    h.get_by_label("glue only while needed").click();
    frames(&mut h, 2);
    assert_eq!(gate(&h), Some(false));
    assert!(
        h.query_by_label_contains("needed now").is_none(),
        "ungated: no share to show"
    );
    h.get_by_label("glue only while needed").click();
    frames(&mut h, 2);
    assert_eq!(gate(&h), Some(true));
}

#[test]
fn the_capture_steps_switch_lets_a_pushed_character_step_and_the_panel_counts_the_steps() {
    let mut h = harness();
    frames(&mut h, 40);
    assert!(h.state().run.options.stepping.is_none(), "off by default");
    assert!(h.query_by_label_contains("capture steps:").is_none());
    h.get_by_label("capture steps").click();
    frames(&mut h, 5);
    assert!(h.state().run.options.stepping.is_some());
    let steps = |h: &Harness<'_, App>| h.state().run.stepper().map_or(0, |s| s.steps());
    assert_eq!(steps(&h), 0, "standing, no step");
    h.get_by_label("Push 350 N × 0.2 s").click_accesskit();
    frames(&mut h, 20);
    assert!(steps(&h) >= 1, "the push is beyond the ankles: a step");
    // The panel shows the library's state.
    let label = puppetry_viewer::stepping_label(h.state().run.stepper().expect("on"));
    assert!(
        label.starts_with(&format!(
            "capture steps: {} taken ({} closing), 0 return steps",
            steps(&h),
            h.state().run.stepper().map_or(0, |s| s.closing_steps())
        )),
        "{label}"
    );
    h.get_by_label(&label);
    h.get_by_label("capture steps").click();
    frames(&mut h, 2);
    assert!(
        !h.state().run.stepper().expect("kept").active(),
        "off: nothing held"
    );
    assert!(h.query_by_label_contains("capture steps:").is_none());
    // The legs' offsets ease back to the mocap's targets.
    frames(&mut h, 60);
    let s = h.state().run.stepper().expect("kept");
    assert!(
        s.offset().iter().all(|&x| x == 0.0),
        "off: the offsets are gone"
    );
}

#[test]
fn the_stabilizer_switch_under_the_balance_turns_its_target_offsets_off_and_on() {
    let mut h = harness();
    frames(&mut h, 5);
    let on = |h: &Harness<'_, App>| {
        h.state()
            .run
            .options
            .balance
            .as_ref()
            .is_some_and(|b| b.stabilizer.is_some())
    };
    let offsets = |h: &Harness<'_, App>| {
        h.state().run.balance.as_ref().map_or(0.0, |b| {
            b.stabilizer.offset().iter().map(|x| x.abs()).sum::<f64>()
        })
    };
    assert!(on(&h), "on by default");
    frames(&mut h, 10);
    assert!(offsets(&h) > 0.0);
    // The panel shows the library's state.
    let label = puppetry_viewer::stabilizer_label(
        &h.state()
            .run
            .balance
            .as_ref()
            .expect("a balance")
            .stabilizer,
    );
    h.get_by_label(&label);
    h.get_by_label("stabilizer").click();
    frames(&mut h, 3);
    assert!(!on(&h));
    assert_eq!(offsets(&h), 0.0);
    h.get_by_label("stabilizer").click();
    frames(&mut h, 10);
    assert!(on(&h));
    assert!(offsets(&h) > 0.0, "back on, it acts again");
}

#[test]
fn the_clearance_switch_sets_the_runs_clearance_and_the_panel_shows_its_lifts() {
    let mut h = harness();
    frames(&mut h, 3);
    let height = |h: &Harness<'_, App>| h.state().run.options.clearance.map(|c| c.height_m);
    assert_eq!(height(&h), Some(0.03), "on by default, 3 cm");
    // The idle character stands: no foot is lifted, and the panel says so.
    let label = puppetry_viewer::clearance_label(h.state().run.clearance());
    assert_eq!(label, "clearance: left foot 0.0 cm, right 0.0 cm");
    h.get_by_label(&label);
    h.get_by_label("swing-foot clearance").click();
    frames(&mut h, 2);
    assert_eq!(height(&h), None);
    assert!(h.query_by_label(&label).is_none(), "the label goes with it");
    h.get_by_label("swing-foot clearance").click();
    frames(&mut h, 2);
    assert_eq!(height(&h), Some(0.03), "back on with the default");
}

#[test]
fn pressing_pause_stops_time_and_step_takes_one_step() {
    let mut h = harness();
    frames(&mut h, 3);
    let running = h.state().run.time();
    assert!(running > 0.04, "{running}");
    h.get_by_label("Pause").click();
    h.step();
    let t = h.state().run.time();
    frames(&mut h, 10);
    assert_eq!(h.state().run.time(), t, "paused: time stands still");
    assert!(h.state().paused);
    h.get_by_label("Step").click();
    frames(&mut h, 3);
    let dt = h.state().run.options.dt;
    assert!((h.state().run.time() - (t + dt)).abs() < 1e-12);
    h.get_by_label("Run").click();
    frames(&mut h, 3);
    assert!(h.state().run.time() > t + 0.03);
}

/// The screen position of `body`'s centre of mass in the view of the last frame.
fn on_screen(app: &App, body: BodyId) -> egui::Pos2 {
    let world = &app.run.world;
    let com = world
        .world_from_body(body)
        .transform_point(world.model().body(body).com);
    app.screen_pos(com).expect("in front of the camera")
}

#[test]
fn clicking_a_body_selects_it_and_clicking_the_background_clears_it() {
    let mut h = harness();
    frames(&mut h, 2);
    let chest = {
        let c = &h.state().run.character;
        c.body_id(c.chest())
    };
    let at = on_screen(h.state(), chest);
    let hit = h.state().pick(at).expect("the ray hits the character");
    h.hover_at(at);
    h.drag_at(at);
    h.drop_at(at);
    frames(&mut h, 1);
    assert_eq!(h.state().selected, Some(hit.body));
    assert!(h.state().run.character.plan_index(hit.body).is_some());
    assert!(h.state().grab.is_none(), "a click is not a drag");
    // The sky above the character: nothing there.
    let sky = h.state().view_rect().left_top() + egui::vec2(20.0, 20.0);
    h.hover_at(sky);
    h.drag_at(sky);
    h.drop_at(sky);
    frames(&mut h, 1);
    assert_eq!(h.state().selected, None);
}

#[test]
fn dragging_a_body_pulls_it_with_a_force_in_the_library() {
    let mut h = harness();
    frames(&mut h, 2);
    let chest = {
        let c = &h.state().run.character;
        c.body_id(c.chest())
    };
    let at = on_screen(h.state(), chest);
    let hit = h.state().pick(at).expect("the ray hits the character");
    let body = hit.body;
    // The screen's x axis at the grabbed point, world frame.
    let right = {
        let app = h.state();
        let (rect, depth) = (app.view_rect(), app.camera.depth(hit.point));
        let a = app.camera.point_at_depth(at, rect, depth);
        let b = app
            .camera
            .point_at_depth(at + egui::vec2(1.0, 0.0), rect, depth);
        (b - a).normalize()
    };
    // Press on the body and move 150 px to the right, holding the button.
    h.hover_at(at);
    h.drag_at(at);
    h.hover_at(at + egui::vec2(150.0, 0.0));
    frames(&mut h, 12);
    let app = h.state();
    assert_eq!(app.selected, Some(body));
    let grab = app.grab.expect("dragging");
    assert_eq!(grab.body, body);
    let f = app.grab_force();
    assert!(f.length() > 50.0, "pull {f}");
    assert!(f.length() <= app.grab_params.cap_n + 1e-9);
    assert!(f.dot(right) > 0.5 * f.length(), "pull {f} toward {right}");
    // The world took the force on that body in the last step (the chest has no contacts and
    // no assist is on: its external force is the pull alone).
    let external = app.run.world.workspace().external_force[body.index()].linear;
    assert!(
        (external - f).length() < 1e-6 * f.length(),
        "{external} vs {f}"
    );
    // And the body moves toward the cursor.
    let p = grab.point(&app.run.world);
    let v = app.run.world.point_velocity(body, p);
    assert!(v.dot(right) > 0.05, "velocity {v}");
    // Letting go ends the pull.
    h.drop_at(at + egui::vec2(150.0, 0.0));
    frames(&mut h, 2);
    let app = h.state();
    assert!(app.grab.is_none());
    assert_eq!(app.grab_force(), DVec3::ZERO);
    let external = app.run.world.workspace().external_force[body.index()].linear;
    assert!(external.length() < 1e-9, "{external}");
}

#[test]
fn the_plots_fill_while_running_and_the_panel_collapses() {
    let mut h = harness();
    frames(&mut h, 30);
    let history = &h.state().history;
    // One sample every 10 ms of simulated time, from t = 0.
    let n = history.joint_rms_deg.window().len() as f64;
    let expected = (h.state().run.time() / puppetry_viewer::plots::SAMPLE_S).ceil();
    assert!(
        (n - expected).abs() <= 1.0,
        "{n} samples in {} s",
        h.state().run.time()
    );
    let weight = h.state().run.metrics().body_weight_n;
    let ground = history.ground_n.last().expect("sampled");
    assert!(
        (ground - weight).abs() < 0.3 * weight,
        "standing: ground {ground} N vs weight {weight} N"
    );
    for g in &history.gains {
        assert_eq!(g.last(), Some(1.0), "no impact, full gains");
    }
    h.get_by_label("COM between the feet (s, p)");
    h.get_by_label("plots").click_accesskit();
    frames(&mut h, 20);
    assert!(!h.state().show_plots);
    assert!(h.query_by_label("COM between the feet (s, p)").is_none());
}

#[test]
fn unticking_a_limb_plays_it_from_the_mocap() {
    let mut h = harness();
    frames(&mut h, 2);
    let roots = puppetry_viewer::limb_roots(&h.state().run.character);
    let (_, arm) = roots[0];
    let arm = arm.expect("the idle character has a left arm");
    let limb = |app: &App| -> Vec<usize> {
        (0..app.run.character.body_count())
            .filter(|&b| app.run.character.in_subtree(b, arm))
            .collect()
    };
    assert!(limb(h.state()).iter().all(|&b| h.state().run.dynamic[b]));
    h.get_by_label("left arm").click();
    frames(&mut h, 2);
    let app = h.state();
    let bodies = limb(app);
    assert!(bodies.len() >= 3, "{bodies:?}");
    assert!(bodies.iter().all(|&b| !app.run.dynamic[b]), "the whole arm");
    let others = (0..app.run.character.body_count()).filter(|b| !bodies.contains(b));
    assert!(
        others.into_iter().all(|b| app.run.dynamic[b]),
        "only the arm"
    );
    h.get_by_label("left arm").click();
    frames(&mut h, 2);
    assert!(limb(h.state()).iter().all(|&b| h.state().run.dynamic[b]));
}

#[test]
fn the_panel_reports_the_frame_cpu_time() {
    let mut h = harness();
    frames(&mut h, 5);
    let f = h.state().frame_time;
    assert!(f.frames >= 5);
    // A frame of 1/60 s takes 16 or 17 steps of 1 ms (the remainder carries over).
    assert!((16..=17).contains(&f.steps), "{f:?}");
    assert!(f.sim_s > 0.0 && f.frame_s >= f.sim_s, "{f:?}");
    h.get_by_label_contains("frame CPU");
}

#[test]
fn dragging_the_background_turns_the_camera_and_grabs_nothing() {
    let mut h = harness();
    frames(&mut h, 2);
    let yaw = h.state().camera.yaw;
    let sky = h.state().view_rect().left_top() + egui::vec2(40.0, 40.0);
    assert!(h.state().pick(sky).is_none());
    h.hover_at(sky);
    h.drag_at(sky);
    h.hover_at(sky + egui::vec2(100.0, 0.0));
    frames(&mut h, 2);
    assert!(h.state().grab.is_none());
    assert!((h.state().camera.yaw - yaw).abs() > 0.5, "turned");
    h.drop_at(sky + egui::vec2(100.0, 0.0));
    frames(&mut h, 1);
    assert_eq!(h.state().selected, None);
}

#[test]
fn a_drag_is_drawn_as_a_force_line_to_the_cursor() {
    // Rendered with wgpu (lavapipe on a machine without a GPU); everything else here is not.
    let mut app = App::new(default_scene().expect("the idle clip loads"));
    app.fixed_frame_dt = Some(FRAME_S);
    let Some(mut h) = wgpu_harness(app) else {
        return;
    };
    frames(&mut h, 2);
    let chest = {
        let c = &h.state().run.character;
        c.body_id(c.chest())
    };
    let at = on_screen(h.state(), chest);
    let to = at + egui::vec2(150.0, -40.0);
    h.hover_at(at);
    h.drag_at(at);
    h.hover_at(to);
    frames(&mut h, 8);
    let grab = h.state().grab.expect("dragging");
    let from = h
        .state()
        .screen_pos(grab.point(&h.state().run.world))
        .expect("in view");
    let image = match h.render() {
        Ok(image) => image,
        Err(e) => {
            eprintln!("skipped: no wgpu adapter to render with ({e}); CI installs lavapipe");
            return;
        }
    };
    let scale = image.width() as f32 / 1280.0;
    // The line's colour, 255/90/60, give or take the antialiasing at its edges.
    let is_line = |x: f32, y: f32| {
        let (cx, cy) = ((x * scale) as i64, (y * scale) as i64);
        (-2..=2).any(|dx| {
            (-2..=2).any(|dy| {
                let (px, py) = (cx + dx, cy + dy);
                px >= 0
                    && py >= 0
                    && image
                        .get_pixel_checked(px as u32, py as u32)
                        .is_some_and(|p| {
                            let [r, g, b, _] = p.0;
                            r > 220 && (60..=125).contains(&g) && b < 100
                        })
            })
        })
    };
    let samples = 20;
    let on_line = (1..samples)
        .filter(|&i| {
            let u = i as f32 / samples as f32;
            let p = from + u * (to - from);
            is_line(p.x, p.y)
        })
        .count();
    assert!(
        on_line >= samples - 3,
        "{on_line} of {} samples on the line",
        samples - 1
    );
    // Not everything is that colour: a point well off the line is not.
    let off = from + 0.5 * (to - from) + egui::vec2(0.0, 60.0);
    assert!(!is_line(off.x, off.y));
}

#[test]
fn the_arm_feedforward_box_adds_the_arms_inverse_dynamics_to_their_torques() {
    let mut h = harness();
    frames(&mut h, 3);
    assert!(!h.state().run.options.tracking.arm_feedforward);
    h.get_by_label("arm feedforward").click();
    frames(&mut h, 2);
    assert!(h.state().run.options.tracking.arm_feedforward);
    // Off, then on: the same state stepped once moves the arms otherwise (they hold
    // themselves up against gravity with the feedforward).
    let app = h.state();
    let arm_v = |run: &mut control::track::TrackRun, on: bool| -> Vec<f64> {
        run.options.tracking.arm_feedforward = on;
        run.step();
        let c = &run.character;
        let mut v = Vec::new();
        for b in 0..c.body_count() {
            if c.plan.bodies[b].part.group() == control::anatomy::Group::Arms {
                let body = run.world.model().body(c.body_id(b));
                v.extend_from_slice(&run.world.state().v[body.v_offset..body.v_offset + body.nv()]);
            }
        }
        v
    };
    let (mut off, mut on) = (app.run.clone(), app.run.clone());
    let (a, b) = (arm_v(&mut off, false), arm_v(&mut on, true));
    let differ = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(differ > 1e-6, "arm velocities differ by {differ}");
}

#[test]
fn b_in_the_view_throws_the_chosen_ball_from_the_camera_at_the_cursor_and_it_hits() {
    let mut h = harness();
    frames(&mut h, 2);
    // The heaviest ball, thrown at the chest.
    h.get_by_label("4 kg").click_accesskit();
    frames(&mut h, 1);
    assert_eq!(h.state().ball, 2);
    let chest = {
        let c = &h.state().run.character;
        c.body_id(c.chest())
    };
    let at = on_screen(h.state(), chest);
    h.hover_at(at);
    frames(&mut h, 1);
    h.key_press(egui::Key::B);
    frames(&mut h, 1);
    let app = h.state();
    let ball = app.run.prop_body(2).expect("the scene has three balls");
    let p = app.run.world.world_from_body(ball).translation;
    let v = app.run.world.point_velocity(ball, p);
    // Leaving the camera toward the cursor at about the panel's speed.
    let (eye, dir) = app.camera.ray(at, app.view_rect());
    assert!((p - eye).length() < 2.0, "near the camera: {p} vs {eye}");
    assert!(
        v.normalize().dot(dir) > 0.95,
        "toward the cursor: {v} vs {dir}"
    );
    assert!(
        (v.length() - app.ball_speed).abs() < 1.0,
        "{} m/s",
        v.length()
    );
    // The other balls stay parked.
    let parked = app.run.prop_body(0).expect("ball 0");
    assert!(app.run.world.world_from_body(parked).translation.length() > 50.0);
    // Within a second it reaches the character: an impact of that ball.
    let mut hit = false;
    for _ in 0..60 {
        frames(&mut h, 1);
        hit |= h
            .state()
            .recent_events()
            .iter()
            .any(|e| e.starts_with("impact"));
        if hit {
            break;
        }
    }
    assert!(hit, "the ball hit: {:?}", h.state().recent_events());
}

#[test]
fn a_recorded_session_of_slider_pushes_throws_and_drags_replays_bit_for_bit() {
    use puppetry_viewer::record::Input;
    let mut h = harness();
    frames(&mut h, 2);
    h.get_by_label("Record").click_accesskit();
    frames(&mut h, 3);
    assert!(h.state().recording.is_some());
    // A slider, the push preset, a ball from the camera, a drag.
    let k = h.state().run.options.tracking.stiffness;
    h.get_by_role_and_label(Role::Slider, "k' (1/s²)")
        .set_value_accesskit(0.7 * k);
    frames(&mut h, 3);
    h.get_by_label("Push 350 N × 0.2 s").click_accesskit();
    frames(&mut h, 10);
    let chest = {
        let c = &h.state().run.character;
        c.body_id(c.chest())
    };
    let at = on_screen(h.state(), chest);
    h.hover_at(at);
    h.key_press(egui::Key::B);
    frames(&mut h, 10);
    let at = on_screen(h.state(), chest);
    h.hover_at(at);
    h.drag_at(at);
    frames(&mut h, 2);
    h.hover_at(at + egui::vec2(40.0, -30.0));
    frames(&mut h, 8);
    h.drop_at(at + egui::vec2(40.0, -30.0));
    frames(&mut h, 5);
    let (steps, kinds) = {
        let r = h.state().recording.as_ref().expect("recording");
        let all: Vec<&Input> = r.steps.iter().flatten().collect();
        let kinds = [
            all.iter().any(|i| matches!(i, Input::Options(_))),
            all.iter()
                .any(|i| matches!(i, Input::Push(p) if p.duration_s > 0.1)),
            all.iter().any(|i| matches!(i, Input::Launch { .. })),
            all.iter()
                .any(|i| matches!(i, Input::Push(p) if p.duration_s < 0.01)),
        ];
        (r.len(), kinds)
    };
    assert_eq!(
        kinds, [true; 4],
        "options, push, throw and drag were recorded"
    );
    assert!(steps > 500, "{steps} steps");
    // The replay starts again from where the recording began and ends in the same state.
    h.get_by_label("Replay").click_accesskit();
    for _ in 0..steps / 16 + 5 {
        frames(&mut h, 1);
    }
    let app = h.state();
    let replay = app.replay.as_ref().expect("replaying");
    // (The frame that took the click still recorded its steps.)
    assert!(replay.recording.len() >= steps);
    assert!(
        replay.finished(),
        "{} of {}",
        replay.next,
        replay.recording.len()
    );
    assert!(
        replay.exact,
        "every replayed step gave the recorded state hash"
    );
    assert_eq!(
        Some(&app.run.world.state_hash()),
        replay.recording.hashes.last(),
        "it ends where the session ended"
    );
    assert!(app.paused, "a finished replay pauses");
}

#[test]
fn the_timeline_puts_the_character_on_the_reference_at_the_chosen_time_and_clips_switch() {
    let mut h = harness();
    frames(&mut h, 30);
    h.get_by_label("Pause").click_accesskit();
    frames(&mut h, 1);
    h.get_by_role_and_label(Role::Slider, "time (s)")
        .set_value_accesskit(5.0);
    frames(&mut h, 1);
    let app = h.state();
    assert_eq!(app.run.time(), 5.0);
    // On the reference there: the root exactly where the reference of 5 s puts it.
    let root = app.run.character.body_id(0);
    let sim = app.run.world.world_from_body(root).translation;
    let reference = app.run.targets().pose.root_position;
    assert!((sim - reference).length() < 1e-9, "{sim} vs {reference}");
    // The dance phrase: a new run of it, from its start.
    h.get_by_label("dance").click_accesskit();
    frames(&mut h, 1);
    let app = h.state();
    assert_eq!(app.clip_name, "dance");
    assert_is_a_new_dance_run(app);
}

/// The viewer's run is a new run of the built-in dance: the same state as one built afresh,
/// after as many steps (idle and dance are both 8 s long, so the duration would not tell).
fn assert_is_a_new_dance_run(app: &App) {
    assert!(app.run.time() < 0.05, "a new run: {} s", app.run.time());
    let mut fresh = puppetry_viewer::builtin_scene("dance", control::track::Mode::Full)
        .expect("the dance loads");
    while fresh.time() < app.run.time() - 1e-9 {
        fresh.step();
    }
    assert_eq!(app.run.world.state_hash(), fresh.world.state_hash());
}

/// A file dropped on the window, as an integration hands it to egui.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_files(h: &mut Harness<'_, App>, paths: &[std::path::PathBuf]) {
    for p in paths {
        h.input_mut()
            .dropped_files
            .push(std::sync::Arc::new(Dropped(p.clone())));
    }
    frames(h, 1);
}

#[test]
fn a_clip_dropped_on_the_window_opens_and_a_bad_one_is_an_error_line() {
    let mut h = harness();
    frames(&mut h, 10);
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    // A bad file: the run stays, one error line names the file.
    let dir = std::env::temp_dir().join(format!("puppetry-viewer-drop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    let bad = dir.join("broken.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 oops 0\n").expect("writes");
    let before = h.state().run.reference.duration_s();
    drop_files(&mut h, std::slice::from_ref(&bad));
    let events = h.state().recent_events().to_vec();
    eprintln!("{events:?}");
    assert!(
        events.iter().any(|e| e.contains("broken.bvh")),
        "{events:?}"
    );
    assert_eq!(h.state().run.reference.duration_s(), before);
    // An ASF alone has no motion.
    drop_files(&mut h, &[dir.join("skeleton.asf")]);
    assert!(
        h.state()
            .recent_events()
            .iter()
            .any(|e| e.contains("ASF skeleton alone")),
        "{:?}",
        h.state().recent_events()
    );
    // The dance phrase: a new run of it.
    drop_files(&mut h, &[assets.join("dance.bvh")]);
    let app = h.state();
    assert_eq!(app.clip_name, "");
    assert_is_a_new_dance_run(app);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_scene_buttons_open_the_boxing_bout_and_return_to_the_default_scene() {
    let mut h = harness();
    frames(&mut h, 2);
    h.get_by_label("boxing").click();
    frames(&mut h, 1);
    let show = h.state().show.as_ref().expect("the bout is playing");
    assert_eq!(show.runs().len(), 2);
    let t0 = show.time();
    frames(&mut h, 30);
    let t1 = h.state().show.as_ref().expect("still playing").time();
    // 30 frames of 1/60 s step the bout's own world by 0.5 s, in whole steps of 1 ms.
    assert!((t1 - t0 - 0.5).abs() < 1.5e-3, "{t0} → {t1}");
    // Its report is on the panel.
    h.get_by_label_contains("punches ");
    h.get_by_label("Pause").click();
    frames(&mut h, 2);
    let t2 = h.state().show.as_ref().expect("playing").time();
    frames(&mut h, 5);
    let t3 = h.state().show.as_ref().expect("playing").time();
    assert_eq!(t2, t3, "paused: time stops");
    h.get_by_label("default").click();
    frames(&mut h, 1);
    assert!(h.state().show.is_none());
    assert!(h.state().run.time() < 0.1, "a fresh default run");
}

#[test]
fn the_open_dialog_browses_folders_and_opens_the_clip_clicked() {
    let dir = std::env::temp_dir().join(format!("puppetry-viewer-open-{}", std::process::id()));
    let sub = dir.join("clips");
    std::fs::create_dir_all(&sub).expect("a temp dir");
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    std::fs::copy(assets.join("dance.bvh"), sub.join("dance.bvh")).expect("copied");
    std::fs::write(dir.join("notes.txt"), "not a clip").expect("writes");
    let mut h = harness();
    h.state_mut().file_dialog = puppetry_viewer::file_dialog::FileDialog::new(dir.clone());
    frames(&mut h, 2);
    h.get_by_label("Open…").click();
    // A new window's first frame is an invisible sizing pass.
    frames(&mut h, 5);
    assert!(h.state().file_dialog.open);
    // Only folders and clips are listed.
    assert!(h.query_by_label("notes.txt").is_none());
    h.get_by_label("clips/").click();
    frames(&mut h, 2);
    assert_eq!(h.state().file_dialog.dir, sub);
    h.get_by_label("dance.bvh").click();
    frames(&mut h, 1);
    assert!(!h.state().file_dialog.open, "the dialog closes on a clip");
    assert_is_a_new_dance_run(h.state());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_arms_multiplier_scales_only_the_arm_servos_and_reset_keeps_the_gains() {
    let mut h = harness();
    h.get_by_label("stable PD").click_accesskit();
    frames(&mut h, 3);
    let kp = |app: &App| app.run.world.pd().kp().to_vec();
    let before = kp(h.state());
    h.get_by_role_and_label(Role::Slider, "arms ×")
        .set_value_accesskit(0.5);
    frames(&mut h, 2);
    assert_eq!(h.state().run.options.tracking.groups.arms, 0.5);
    let after = kp(h.state());
    // Some servos (the arms') halve; the legs' and trunk's hardly move (their inertias change
    // a little as the arms do).
    let ratios: Vec<f64> = before
        .iter()
        .zip(&after)
        .filter(|(b, _)| **b > 0.0)
        .map(|(b, a)| a / b)
        .collect();
    let halved = ratios.iter().filter(|r| (**r - 0.5).abs() < 0.05).count();
    let kept = ratios.iter().filter(|r| (**r - 1.0).abs() < 0.05).count();
    assert!(halved >= 6 && kept >= 6, "{ratios:?}");
    // The timestep slider changes the step the run takes.
    h.get_by_role_and_label(Role::Slider, "timestep (s)")
        .set_value_accesskit(0.002);
    frames(&mut h, 1);
    let t0 = h.state().run.time();
    frames(&mut h, 3);
    let dt = h.state().run.options.dt;
    assert_eq!(dt, 0.002);
    let steps = (h.state().run.time() - t0) / dt;
    assert!(
        (steps - steps.round()).abs() < 1e-6,
        "whole steps of 2 ms: {steps}"
    );
    // Reset starts over, with the gains set on the panel.
    h.get_by_label("Reset").click_accesskit();
    frames(&mut h, 1);
    assert!(h.state().run.time() < 0.05, "{}", h.state().run.time());
    assert_eq!(h.state().run.options.tracking.groups.arms, 0.5);
    assert!(h.state().run.options.tracking.stable_pd);
}

#[test]
fn the_screenshot_button_saves_numbered_pngs_without_overwriting() {
    let dir = std::env::temp_dir().join(format!("puppetry-viewer-shots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temp dir");
    // A file already there keeps its bytes: the first shot takes the next number.
    std::fs::write(dir.join("puppetry-1.png"), "mine").expect("writes");
    let mut app = App::new(default_scene().expect("the idle clip loads"));
    app.fixed_frame_dt = Some(FRAME_S);
    app.screenshot_dir = dir.clone();
    let Some(mut h) = wgpu_harness(app) else {
        return;
    };
    frames(&mut h, 2);
    for _ in 0..2 {
        h.get_by_label("Screenshot").click_accesskit();
        frames(&mut h, 3);
    }
    assert_eq!(
        std::fs::read(dir.join("puppetry-1.png")).expect("kept"),
        b"mine"
    );
    for n in [2, 3] {
        let img = image::open(dir.join(format!("puppetry-{n}.png")))
            .expect("a PNG")
            .to_rgba8();
        assert!(
            img.width() >= 1000 && img.height() >= 700,
            "{:?}",
            img.dimensions()
        );
    }
    assert!(
        h.state()
            .recent_events()
            .iter()
            .any(|e| e.contains("saved") && e.contains("puppetry-3.png")),
        "{:?}",
        h.state().recent_events()
    );
    std::fs::remove_dir_all(&dir).ok();
}
