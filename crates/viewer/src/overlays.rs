//! Overlays drawn over the 3D view with egui's painter, each switched on the panel: the centre
//! of mass and the balance's desired COM, the support polygon, ground contacts with their force
//! arrows, the assists' forces (hand of God, foot glue, marker springs) and body axes.

use eframe::egui;
use glam::{DVec2, DVec3};

use control::track::TrackRun;

use crate::Camera;

/// Force arrows: metres drawn per newton.
pub const ARROW_M_PER_N: f64 = 0.001;
/// Length of a drawn body axis, m.
const AXIS_M: f64 = 0.08;

/// Which overlays are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Overlays {
    /// The character's COM on the ground and in the air, and the desired COM.
    pub com: bool,
    /// The support polygon of the feet in contact.
    pub support: bool,
    /// Contact points, each with its force arrow.
    pub contacts: bool,
    /// The assists' forces (hand of God, glue, marker springs).
    pub assists: bool,
    /// Each body's axes (x red, y green, z blue).
    pub axes: bool,
}

impl Default for Overlays {
    fn default() -> Overlays {
        Overlays {
            com: true,
            support: true,
            contacts: true,
            assists: true,
            axes: false,
        }
    }
}

impl Overlays {
    /// The panel's checkboxes.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut self.com, "COM");
            ui.checkbox(&mut self.support, "support polygon");
            ui.checkbox(&mut self.contacts, "contacts");
            ui.checkbox(&mut self.assists, "assist forces");
            ui.checkbox(&mut self.axes, "body axes");
        });
    }
}

/// Projects world points onto the view.
struct View<'a> {
    painter: &'a egui::Painter,
    camera: &'a Camera,
    rect: egui::Rect,
}

impl View<'_> {
    fn at(&self, p: DVec3) -> Option<egui::Pos2> {
        self.camera.project(p, self.rect).map(|(s, _)| s)
    }

    fn line(&self, a: DVec3, b: DVec3, width: f32, color: egui::Color32) {
        if let (Some(a), Some(b)) = (self.at(a), self.at(b)) {
            self.painter
                .line_segment([a, b], egui::Stroke::new(width, color));
        }
    }

    fn arrow(&self, from: DVec3, force: DVec3, color: egui::Color32) {
        if force.length() < 1e-9 {
            return;
        }
        if let (Some(a), Some(b)) = (self.at(from), self.at(from + force * ARROW_M_PER_N)) {
            self.painter.arrow(a, b - a, egui::Stroke::new(2.0, color));
        }
    }

    fn dot(&self, p: DVec3, radius: f32, color: egui::Color32) {
        if let Some(s) = self.at(p) {
            self.painter.circle_filled(s, radius, color);
        }
    }
}

const COM_COLOR: egui::Color32 = egui::Color32::from_rgb(255, 220, 60);
const DESIRED_COLOR: egui::Color32 = egui::Color32::from_rgb(80, 230, 120);
const SUPPORT_COLOR: egui::Color32 = egui::Color32::from_rgb(120, 200, 255);
const CONTACT_COLOR: egui::Color32 = egui::Color32::from_rgb(255, 140, 40);
const ASSIST_COLOR: egui::Color32 = egui::Color32::from_rgb(230, 80, 230);

/// Draws the overlays of `run` in `world` (the run's own, or the world a show shares between
/// characters) chosen by `on`.
pub fn draw(
    painter: &egui::Painter,
    camera: &Camera,
    rect: egui::Rect,
    run: &TrackRun,
    world: &sim_core::World,
    on: &Overlays,
) {
    let view = View {
        painter,
        camera,
        rect,
    };
    let ground = |p: DVec2| DVec3::new(p.x, 0.002, p.y);
    if on.support {
        let hull = run.stance.support.hull();
        for (i, &a) in hull.iter().enumerate() {
            let b = hull[(i + 1) % hull.len()];
            view.line(ground(a), ground(b), 2.0, SUPPORT_COLOR);
        }
    }
    if on.com {
        let com = run.character.bodies().com(world);
        view.line(com, com * DVec3::new(1.0, 0.0, 1.0), 1.0, COM_COLOR);
        view.dot(com, 5.0, COM_COLOR);
        view.dot(com * DVec3::new(1.0, 0.0, 1.0), 4.0, COM_COLOR);
        if let Some(b) = &run.balance {
            let d = b.target.desired;
            view.dot(DVec3::new(d.x, 0.002, d.z), 4.0, DESIRED_COLOR);
            view.line(
                DVec3::new(d.x, 0.002, d.z),
                com * DVec3::new(1.0, 0.0, 1.0),
                1.0,
                DESIRED_COLOR,
            );
        }
    }
    if on.contacts {
        for c in world.contacts() {
            view.dot(c.point, 3.0, CONTACT_COLOR);
            view.arrow(c.point, c.force, CONTACT_COLOR);
        }
    }
    if on.assists {
        let com = run.character.bodies().com(world);
        if let Some(h) = &run.hand_of_god {
            view.arrow(com, h.force, ASSIST_COLOR);
        }
        if let Some(g) = &run.glue {
            for (anchor, force) in g.anchor.iter().zip(g.force) {
                if let Some(a) = anchor {
                    let n = a.len.max(1) as f64;
                    let at = a.world[..a.len].iter().copied().sum::<DVec3>() / n;
                    view.arrow(at, force, ASSIST_COLOR);
                }
            }
        }
        if let Some(m) = &run.markers {
            for ((l, f), target) in m.landmarks().iter().zip(m.forces()).zip(m.targets()) {
                if l.body >= run.character.body_count() {
                    continue;
                }
                let id = run.character.body_id(l.body);
                let at = world.world_from_body(id).transform_point(l.point);
                view.line(at, *target, 1.0, ASSIST_COLOR.gamma_multiply(0.5));
                view.arrow(at, *f, ASSIST_COLOR);
            }
        }
    }
    if on.axes {
        for b in 0..run.character.body_count() {
            let x = world.world_from_body(run.character.body_id(b));
            for (axis, color) in [
                (DVec3::X, egui::Color32::RED),
                (DVec3::Y, egui::Color32::GREEN),
                (DVec3::Z, egui::Color32::from_rgb(60, 120, 255)),
            ] {
                view.line(
                    x.translation,
                    x.translation + x.rotation * axis * AXIS_M,
                    1.5,
                    color,
                );
            }
        }
    }
}
