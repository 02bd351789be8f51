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

use control::track::{Mode, TrackOptions, TrackRun};
use eframe::egui;
use glam::DVec3;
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
    accumulator: f64,
    step_once: bool,
}

/// The default scene: a character tracking the project's idle clip, waist up.
pub fn default_scene() -> anyhow::Result<TrackRun> {
    let anim = mocap::parse_bvh(IDLE_BVH, &mocap::BvhOptions::default())
        .map_err(|e| anyhow::anyhow!("assets/idle.bvh:{e}"))?;
    let options = TrackOptions {
        mode: Mode::UpperBody,
        ..TrackOptions::default()
    };
    Ok(TrackRun::new(&anim.skeleton, &anim.clip, options)?)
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
                self.run.step();
                return 1;
            }
            return 0;
        }
        self.accumulator += (frame_dt * self.time_scale).min(MAX_SIM_PER_FRAME_S);
        let mut steps = 0;
        while self.accumulator >= dt {
            self.run.step();
            self.accumulator -= dt;
            steps += 1;
        }
        steps
    }

    /// Draws one frame of the UI into `ui` (the window's root) and advances the simulation.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let frame_dt = ui.input(|i| f64::from(i.stable_dt));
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
        ui.add(
            egui::Slider::new(&mut self.time_scale, 0.05..=2.0)
                .text("time scale")
                .logarithmic(true),
        );
        ui.separator();
        ui.label("Tracking (k = k'·I, b = b'·I)");
        let t = &mut self.run.options.tracking;
        ui.add(
            egui::Slider::new(&mut t.stiffness, 0.0..=20000.0)
                .text("k' (1/s²)")
                .logarithmic(true),
        );
        ui.add(
            egui::Slider::new(&mut t.damping, 0.0..=500.0)
                .text("b' (1/s)")
                .logarithmic(true),
        );
        ui.checkbox(&mut t.stable_pd, "stable PD");
        let (omega_dt, flagged) = self.run.stability();
        let text = format!("ω·dt = {omega_dt:.3}");
        if flagged {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 60),
                format!("{text}: too stiff for explicit PD"),
            );
        } else {
            ui.label(text);
        }
        ui.separator();
        ui.checkbox(&mut self.show_ghost, "reference ghost");
        let m = self.run.metrics();
        ui.label(format!(
            "joint RMS {:.2}°  upper {:.2}°",
            m.joint_rms_deg, m.upper_joint_rms_deg
        ));
        ui.label(format!("fell: {}", m.fell));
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
        self.camera.target = self.run.world.com() * DVec3::new(1.0, 0.0, 1.0) + DVec3::Y * 0.9;
        draw_grid(&painter, &self.camera, rect);
        if self.show_ghost {
            draw_world(&painter, &self.camera, rect, self.run.ghost(), true);
        }
        draw_world(&painter, &self.camera, rect, &self.run.world, false);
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
