//! The Puppetry viewer: an eframe app over the Puppetry libraries. `main.rs` only parses the
//! command line and starts [`App`]; everything here is testable without a window.
//!
//! The simulation runs on a fixed step decoupled from rendering: each frame adds the frame's
//! (scaled) wall time to an accumulator and takes whole steps of `dt` from it, so the physics
//! never sees the frame time. Drawing reads body poses from the library and projects the
//! collision shapes with a small perspective camera onto egui's painter.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod camera;

use control::balance::BalanceParams;
use control::glue::GlueParams;
use control::hand_of_god::HandOfGodParams;
use control::marker_springs::MarkerParams;
use control::reactions::SchedulerParams;
use control::track::{Mode, TrackOptions, TrackRun};
use control::tuning;
use eframe::egui;
use glam::DVec3;
use image::ImageEncoder;
use sim_core::{ShapeKind, Transform, World};

pub use camera::Camera;

/// Window title.
pub const TITLE: &str = "Puppetry";

/// The project's idle clip, built into the binary so the default scene needs no files.
pub const IDLE_BVH: &str = include_str!("../../../assets/idle.bvh");

/// Most simulated time taken per rendered frame, s (a slow frame slows the simulation down
/// instead of making it catch up in a burst).
const MAX_SIM_PER_FRAME_S: f64 = 1.0 / 20.0;

/// The viewer application state.
pub struct App {
    /// The running scene.
    pub run: TrackRun,
    /// The 3D camera.
    pub camera: Camera,
    /// Simulation paused.
    pub paused: bool,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// Draw the reference pose as a ghost.
    pub show_ghost: bool,
    /// Wall time per frame to use instead of the measured one (screenshots: a fixed number of
    /// frames then shows a fixed amount of simulated time), s.
    pub fixed_frame_dt: Option<f64>,
    /// The hand of God's cap while it is switched off, to restore it, N.
    hog_cap: f64,
    /// The last few events, as shown.
    events: Vec<String>,
    accumulator: f64,
    step_once: bool,
}

/// The default scene: a character tracking the project's idle clip, whole body simulated,
/// standing on its own legs with the virtual-actuator balance.
pub fn default_scene() -> anyhow::Result<TrackRun> {
    let anim = mocap::parse_bvh(IDLE_BVH, &mocap::BvhOptions::default())
        .map_err(|e| anyhow::anyhow!("assets/idle.bvh:{e}"))?;
    Ok(TrackRun::new(
        &anim.skeleton,
        &anim.clip,
        scene_options(Mode::Full),
    )?)
}

/// A scene tracking the clip at `path` (BVH, ASF/AMC with `skeleton` or its CMU-named ASF,
/// glTF), in `mode`, with balance in full mode.
pub fn clip_scene(
    path: &std::path::Path,
    skeleton: Option<&std::path::Path>,
    mode: Mode,
) -> anyhow::Result<TrackRun> {
    let anim = mocap::load_any(path, skeleton)?.animation;
    if anim.clip.num_frames() == 0 {
        anyhow::bail!("{}: the clip has no frames to play", path.display());
    }
    TrackRun::new(&anim.skeleton, &anim.clip, scene_options(mode))
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// The viewer's options for a scene in `mode`: balance on in full mode, the balance watch on,
/// and one ball to throw.
fn scene_options(mode: Mode) -> TrackOptions {
    let mut options = TrackOptions {
        mode,
        balance: (mode == Mode::Full).then(BalanceParams::default),
        props: vec![control::reactions::PropDef {
            mass_kg: 1.0,
            radius_m: 0.06,
        }],
        ..TrackOptions::default()
    };
    options.reactions.lose_balance = Some(control::reactions::LoseBalanceParams::default());
    options
}

impl App {
    /// The viewer on `run`.
    pub fn new(run: TrackRun) -> App {
        App {
            run,
            camera: Camera::default(),
            paused: false,
            time_scale: 1.0,
            show_ghost: true,
            fixed_frame_dt: None,
            hog_cap: HandOfGodParams::default().cap_n,
            events: Vec::new(),
            accumulator: 0.0,
            step_once: false,
        }
    }

    /// Advances the simulation by `frame_dt` seconds of wall time (scaled, capped, in whole
    /// steps). Returns the number of steps taken.
    pub fn advance(&mut self, frame_dt: f64) -> usize {
        let dt = self.run.options.dt;
        if self.paused {
            self.accumulator = 0.0;
            if std::mem::take(&mut self.step_once) {
                self.step();
                return 1;
            }
            return 0;
        }
        self.accumulator += (frame_dt * self.time_scale).min(MAX_SIM_PER_FRAME_S);
        let mut steps = 0;
        while self.accumulator >= dt {
            self.step();
            self.accumulator -= dt;
            steps += 1;
        }
        steps
    }

    /// One step of the run, keeping its events for the panel.
    fn step(&mut self) {
        self.run.step();
        for e in self.run.events() {
            self.events
                .push(format!("{} at {:.2} s", e.name(), e.time()));
        }
        let skip = self.events.len().saturating_sub(4);
        self.events.drain(..skip);
    }

    /// The last few events, newest last.
    pub fn recent_events(&self) -> &[String] {
        &self.events
    }

    /// Draws one frame of the UI into `ui` (the window's root) and advances the simulation.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let frame_dt = self
            .fixed_frame_dt
            .unwrap_or_else(|| ui.input(|i| f64::from(i.stable_dt)));
        self.advance(frame_dt);
        egui::Panel::right("controls").show(ui, |ui| self.controls(ui));
        egui::CentralPanel::default().show(ui, |ui| self.view(ui));
        ui.ctx().request_repaint();
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading(TITLE);
        ui.label(format!("t = {:.2} s", self.run.time()));
        ui.horizontal(|ui| {
            if ui
                .button(if self.paused { "Run" } else { "Pause" })
                .clicked()
            {
                self.paused = !self.paused;
            }
            if ui.button("Step").clicked() {
                self.paused = true;
                self.step_once = true;
            }
        });
        ui.add(log_slider(&mut self.time_scale, tuning::TIME_SCALE).text("time scale"));
        ui.separator();
        ui.label("Tracking (k = k'·I, b = b'·I)");
        let t = &mut self.run.options.tracking;
        ui.add(log_slider(&mut t.stiffness, tuning::STIFFNESS).text("k' (1/s²)"));
        ui.add(log_slider(&mut t.damping, tuning::DAMPING).text("b' (1/s)"));
        ui.checkbox(&mut t.stable_pd, "stable PD");
        let (omega_dt, flagged) = self.run.stability();
        let text = format!("ω·dt = {omega_dt:.3}");
        if flagged {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 60),
                format!("{text}: too stiff for explicit PD, stable PD used"),
            );
        } else {
            ui.label(text);
        }
        ui.checkbox(&mut self.run.options.stance_gains, "stance-leg gains");
        ui.separator();
        self.assists(ui);
        ui.separator();
        self.pokes(ui);
        ui.separator();
        ui.checkbox(&mut self.show_ghost, "reference ghost");
        let m = self.run.metrics();
        ui.label(format!(
            "joint RMS {:.2}°  upper {:.2}°",
            m.joint_rms_deg, m.upper_joint_rms_deg
        ));
        ui.label(format!("fell: {}", m.fell));
    }

    /// Pokes: the SIMBICON push on the chest and a ball at the head; the scheduler switch; the
    /// last events.
    fn pokes(&mut self, ui: &mut egui::Ui) {
        ui.label("Pokes");
        ui.horizontal(|ui| {
            if ui.button("Push 350 N × 0.2 s").clicked() {
                self.push_chest(350.0, 0.2);
            }
            if ui.button("Throw ball").clicked() {
                control::scenario::throw_ball(
                    &mut self.run,
                    control::anatomy::Part::Head,
                    1.5,
                    8.0,
                );
            }
        });
        let r = &mut self.run.options.reactions;
        toggle(
            ui,
            &mut r.scheduler,
            "gain scheduler",
            SchedulerParams::default,
        );
        if let Some(s) = r.scheduler.as_mut() {
            let r = |x, range: tuning::Range| egui::Slider::new(x, range.inclusive());
            ui.add(r(&mut s.min_gain, tuning::SCHEDULER_MIN_GAIN).text("min gain"));
            ui.add(r(&mut s.falloff, tuning::SCHEDULER_FALLOFF).text("falloff"));
            ui.add(r(&mut s.recovery_s, tuning::SCHEDULER_RECOVERY_S).text("recovery (s)"));
        }
        for e in &self.events {
            ui.label(e);
        }
    }

    /// Pushes the chest from the front with `force_n` for `duration_s`.
    pub fn push_chest(&mut self, force_n: f64, duration_s: f64) {
        let c = &self.run.character;
        let chest = c.chest();
        let point = self.run.world.model().body(c.body_id(chest)).com;
        let (fwd, _) = control::scenario::facing(&self.run);
        let t = self.run.time();
        let ok = self.run.push(control::reactions::Push {
            body: chest,
            point,
            force: -force_n * fwd,
            start_s: t,
            duration_s,
        });
        debug_assert!(ok.is_ok());
    }

    /// Balance and assist switches; each applies on the next step.
    fn assists(&mut self, ui: &mut egui::Ui) {
        let full = self.run.options.mode == Mode::Full;
        ui.label(format!(
            "Balance and assists ({} mode)",
            self.run.options.mode.name()
        ));
        let o = &mut self.run.options;
        toggle(
            ui,
            &mut o.balance,
            "virtual balance",
            BalanceParams::default,
        );
        toggle(ui, &mut o.hand_of_god, "hand of God", || HandOfGodParams {
            cap_n: self.hog_cap,
            ..HandOfGodParams::default()
        });
        if let Some(h) = o.hand_of_god.as_mut() {
            ui.add(
                egui::Slider::new(&mut h.cap_n, tuning::HAND_OF_GOD_CAP_N.inclusive())
                    .text("cap (N)"),
            );
            self.hog_cap = h.cap_n;
            ui.checkbox(&mut h.upright, "upright torque");
        }
        toggle(ui, &mut o.glue, "foot glue", GlueParams::default);
        toggle(ui, &mut o.markers, "marker springs", MarkerParams::default);
        ui.checkbox(&mut o.joint_tracking, "joint tracking");
        if !full {
            ui.label("(balance and glue act on stance feet: full mode)");
        }
        let m = self.run.metrics();
        let step = *self.run.last_step();
        ui.label(format!(
            "assist now {:.0} N, mean {:.1} N ({:.1} % of weight)",
            step.assist_n,
            m.assist_mean_n,
            100.0 * m.assist_mean_n / m.body_weight_n.max(1e-9)
        ));
        ui.label(format!("balance torque {:.0} N·m", step.balance_nm));
        if step.support_margin.is_finite() {
            ui.label(format!(
                "support margin {:.1} cm",
                100.0 * step.support_margin
            ));
        }
    }

    fn view(&mut self, ui: &mut egui::Ui) {
        let (response, painter) = ui.allocate_painter(ui.available_size(), egui::Sense::drag());
        if response.dragged() {
            let d = response.drag_delta();
            self.camera
                .orbit(f64::from(d.x) * 0.01, f64::from(d.y) * 0.01);
        }
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if response.hovered() && scroll != 0.0 {
            self.camera.zoom((-f64::from(scroll) * 0.002).exp());
        }
        let rect = response.rect;
        painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(32, 34, 38));
        self.camera.target = self.run.character.bodies().com(&self.run.world)
            * DVec3::new(1.0, 0.0, 1.0)
            + DVec3::Y * 0.9;
        draw_grid(&painter, &self.camera, rect);
        if self.show_ghost {
            draw_world(&painter, &self.camera, rect, self.run.ghost(), true);
        }
        draw_world(&painter, &self.camera, rect, &self.run.world, false);
    }
}

/// Refuses a screenshot path that would go into a missing folder or replace something that is
/// not a PNG file (checked before the window opens).
pub fn check_screenshot_path(path: &std::path::Path) -> anyhow::Result<()> {
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        anyhow::bail!("{}: the screenshot must be a .png file", path.display());
    }
    if path.is_dir() {
        anyhow::bail!("{}: is a directory", path.display());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        anyhow::bail!("{}: no such folder for the screenshot", parent.display());
    }
    Ok(())
}

/// Writes `image` (egui's RGBA pixels) to `path` as PNG, atomically (a temporary file beside
/// it, then a rename).
pub fn save_png(path: &std::path::Path, image: &egui::ColorImage) -> anyhow::Result<()> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| anyhow::anyhow!("{}: cannot encode the screenshot: {e}", path.display()))?;
    mocap::write_atomically(path, &bytes)?;
    Ok(())
}

/// A logarithmic slider over a range of [`tuning`].
fn log_slider(value: &mut f64, range: tuning::Range) -> egui::Slider<'_> {
    let slider = egui::Slider::new(value, range.inclusive()).logarithmic(true);
    match range.smallest_positive {
        Some(lo) => slider.smallest_positive(lo),
        None => slider,
    }
}

/// A checkbox that switches an optional term on (with `make`) or off.
fn toggle<T>(ui: &mut egui::Ui, value: &mut Option<T>, label: &str, make: impl FnOnce() -> T) {
    let mut on = value.is_some();
    if ui.checkbox(&mut on, label).changed() {
        *value = on.then(make);
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

fn draw_grid(painter: &egui::Painter, camera: &Camera, rect: egui::Rect) {
    let stroke = egui::Stroke::new(1.0, egui::Color32::from_gray(70));
    for i in -10..=10 {
        let x = f64::from(i) * 0.5;
        for (a, b) in [
            (DVec3::new(x, 0.0, -5.0), DVec3::new(x, 0.0, 5.0)),
            (DVec3::new(-5.0, 0.0, x), DVec3::new(5.0, 0.0, x)),
        ] {
            if let (Some(pa), Some(pb)) = (camera.project(a, rect), camera.project(b, rect)) {
                painter.line_segment([pa.0, pb.0], stroke);
            }
        }
    }
}

/// Draws every moving body's shapes, far ones first.
fn draw_world(
    painter: &egui::Painter,
    camera: &Camera,
    rect: egui::Rect,
    world: &World,
    ghost: bool,
) {
    let model = world.model();
    let mut items: Vec<(f64, usize)> = model
        .shapes()
        .iter()
        .enumerate()
        .filter(|(_, s)| s.body.0 != 0)
        .map(|(i, s)| {
            let at = world.world_from_body(s.body) * s.body_from_shape;
            (camera.depth(at.translation), i)
        })
        .collect();
    items.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, i) in items {
        let s = &model.shapes()[i];
        let at = world.world_from_body(s.body) * s.body_from_shape;
        let shade = 0.55 + 0.45 * (s.body.0 as f32 * 0.37).sin().abs();
        let color = if ghost {
            egui::Color32::from_rgba_unmultiplied(120, 200, 255, 40)
        } else {
            let c = |x: f32| (x * shade) as u8;
            egui::Color32::from_rgb(c(230.0), c(180.0), c(130.0))
        };
        draw_shape(painter, camera, rect, &s.kind, &at, color);
    }
}

fn draw_shape(
    painter: &egui::Painter,
    camera: &Camera,
    rect: egui::Rect,
    kind: &ShapeKind,
    at: &Transform,
    color: egui::Color32,
) {
    match *kind {
        ShapeKind::Sphere { radius } => {
            if let Some((p, scale)) = camera.project(at.translation, rect) {
                painter.circle_filled(p, (radius * scale) as f32, color);
            }
        }
        ShapeKind::Capsule {
            radius,
            half_length,
        } => {
            let axis = at.rotation * DVec3::Y * half_length;
            let (a, b) = (at.translation - axis, at.translation + axis);
            if let (Some((pa, sa)), Some((pb, sb))) =
                (camera.project(a, rect), camera.project(b, rect))
            {
                let w = (radius * 0.5 * (sa + sb)) as f32;
                painter.line_segment([pa, pb], egui::Stroke::new(2.0 * w, color));
                painter.circle_filled(pa, (radius * sa) as f32, color);
                painter.circle_filled(pb, (radius * sb) as f32, color);
            }
        }
        ShapeKind::Box { half_extents: h } => {
            let mut pts = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        let corner = at.transform_point(DVec3::new(sx * h.x, sy * h.y, sz * h.z));
                        if let Some((p, _)) = camera.project(corner, rect) {
                            pts.push(p);
                        }
                    }
                }
            }
            if pts.len() == 8 {
                painter.add(egui::Shape::convex_polygon(
                    convex_hull(pts),
                    color,
                    egui::Stroke::NONE,
                ));
            }
        }
        ShapeKind::Plane => {}
    }
}

/// Convex hull of 2D points (monotone chain), counter-clockwise.
fn convex_hull(mut pts: Vec<egui::Pos2>) -> Vec<egui::Pos2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: egui::Pos2, a: egui::Pos2, b: egui::Pos2| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<egui::Pos2> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &egui::Pos2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_builds_and_steps_on_a_fixed_step() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        let dt = app.run.options.dt;
        // A 16.7 ms frame takes 16 whole steps of 1 ms and keeps the rest for the next frame.
        let steps = app.advance(1.0 / 60.0);
        assert_eq!(steps, 16);
        assert!((app.run.time() - 16.0 * dt).abs() < 1e-12);
        app.paused = true;
        assert_eq!(app.advance(0.5), 0, "paused: time stops");
        app.step_once = true;
        assert_eq!(app.advance(0.5), 1, "single step while paused");
    }

    #[test]
    fn the_default_scene_stands_on_its_own_legs_with_balance() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        assert_eq!(app.run.options.mode, Mode::Full);
        assert!(app.run.options.balance.is_some());
        for _ in 0..180 {
            app.advance(1.0 / 60.0);
        }
        let m = app.run.metrics();
        assert!(m.sim_seconds > 2.8 && !m.fell && !m.non_finite, "{m:?}");
    }

    #[test]
    fn the_push_button_pushes_the_chest_in_the_library() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        for _ in 0..30 {
            app.advance(1.0 / 60.0);
        }
        let before = app.run.character.bodies().com_velocity(&app.run.world);
        app.push_chest(350.0, 0.2);
        for _ in 0..6 {
            app.advance(1.0 / 60.0);
        }
        let after = app.run.character.bodies().com_velocity(&app.run.world);
        let (fwd, _) = control::scenario::facing(&app.run);
        assert!(
            (after - before).dot(-fwd) > 0.1,
            "pushed backward: {before} -> {after}"
        );
        assert!(
            app.recent_events().iter().any(|e| e.starts_with("impact")),
            "{:?}",
            app.recent_events()
        );
        assert!(!app.run.metrics().non_finite);
    }

    #[test]
    fn hull_of_a_square_with_an_inner_point_is_the_square() {
        let p = |x, y| egui::pos2(x, y);
        let hull = convex_hull(vec![
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(0.5, 0.5),
            p(1.0, 1.0),
            p(0.0, 1.0),
        ]);
        assert_eq!(hull.len(), 4);
    }
}
