//! Poking in the 3D view: a ray from the camera through the cursor picks a body, the drag
//! spring of [`control::grab`] pulls it, and the pull is drawn as a line to the cursor.

use control::grab::Grab;
use eframe::egui;
use glam::DVec3;
use sim_core::{BodyId, RayHit};

use crate::App;

impl App {
    /// Gives the drag spring's force for this step to the run: a one-step push on a body of
    /// the character, an applied force on a prop. Returns the force, N.
    pub(crate) fn pull(&mut self, grab: &Grab) -> DVec3 {
        let force = grab.force(&self.run.world, &self.grab_params);
        let input = match self.run.character.plan_index(grab.body) {
            Some(body) => crate::record::Input::Push(control::reactions::Push {
                body,
                point: grab.point_in_body,
                force,
                start_s: self.run.time(),
                duration_s: self.run.options.dt,
            }),
            None => crate::record::Input::Force {
                body: grab.body,
                point: grab.point(&self.run.world),
                force,
            },
        };
        let ok = input.apply(&mut self.run);
        // Part of the step about to be taken, for a recording.
        self.inputs.push(input);
        // The body came from a ray cast on this world and the force is finite.
        debug_assert!(ok);
        force
    }

    /// Where the world point `p` (m) appears in the 3D view of the last frame.
    pub fn screen_pos(&self, p: DVec3) -> Option<egui::Pos2> {
        self.camera.project(p, self.view_rect).map(|(s, _)| s)
    }

    /// The moving body under screen point `p` of the 3D view (the ground does not count).
    pub fn pick(&self, p: egui::Pos2) -> Option<RayHit> {
        let (eye, dir) = self.camera.ray(p, self.view_rect);
        self.run
            .world
            .ray_cast(eye, dir)
            .filter(|h| h.body != BodyId::WORLD)
    }

    /// Throws the selected ball ([`App::ball`]) from just in front of the camera through
    /// screen point `p` of the 3D view at [`App::ball_speed`], aimed for gravity at what the
    /// ray hits (3 m out when it hits nothing). Returns whether a ball was thrown.
    pub fn throw_from_camera(&mut self, p: egui::Pos2) -> bool {
        let (eye, dir) = self.camera.ray(p, self.view_rect);
        let start = eye + dir * THROW_START_M;
        let distance = self
            .run
            .world
            .ray_cast(start, dir)
            .map_or(THROW_DEFAULT_M, |h| h.distance);
        let speed = self.ball_speed.max(0.1);
        // Flight time to the aim point; half of gravity's drop over it made up upward.
        let flight = distance / speed;
        let g = self.run.world.model().gravity;
        let velocity = dir * speed - 0.5 * g * flight;
        let ok = self.run.launch(self.ball, start, velocity).is_ok();
        if ok {
            self.record_launch(self.ball);
        }
        ok
    }

    /// Grabs the body of `hit` at its point and selects it; the pull starts on the next step.
    pub fn begin_grab(&mut self, hit: &RayHit) {
        let body_from_world = self.run.world.world_from_body(hit.body).inverse();
        self.grab = Some(Grab {
            body: hit.body,
            point_in_body: body_from_world.transform_point(hit.point),
            target: hit.point,
        });
        self.selected = Some(hit.body);
        self.grab_depth = self.camera.depth(hit.point);
    }

    /// Moves the drag's target under screen point `p`, at the depth where the drag began.
    pub fn drag_to(&mut self, p: egui::Pos2) {
        let target = self
            .camera
            .point_at_depth(p, self.view_rect, self.grab_depth);
        if let Some(grab) = self.grab.as_mut() {
            grab.target = target;
        }
    }

    /// Lets go of the dragged body.
    pub fn end_grab(&mut self) {
        self.grab = None;
        self.grab_force = DVec3::ZERO;
    }

    /// The drag force of the last step, world frame, N (zero when nothing is dragged).
    pub fn grab_force(&self) -> DVec3 {
        self.grab_force
    }

    /// The drag's force line, from the grabbed point to the target, labelled with the force.
    pub(crate) fn draw_pull(&self, painter: &egui::Painter, rect: egui::Rect, grab: &Grab) {
        let from = grab.point(&self.run.world);
        let (Some((a, _)), Some((b, _))) = (
            self.camera.project(from, rect),
            self.camera.project(grab.target, rect),
        ) else {
            return;
        };
        let color = egui::Color32::from_rgb(255, 90, 60);
        painter.line_segment([a, b], egui::Stroke::new(2.5, color));
        painter.circle_filled(a, 4.0, color);
        painter.circle_stroke(b, 6.0, egui::Stroke::new(1.5, color));
        painter.text(
            b + egui::vec2(8.0, -8.0),
            egui::Align2::LEFT_BOTTOM,
            format!("{:.0} N", self.grab_force.length()),
            egui::FontId::proportional(14.0),
            color,
        );
    }
}

/// How far in front of the eye a thrown ball starts, m.
const THROW_START_M: f64 = 0.3;
/// Aim distance of a throw whose ray hits nothing, m.
const THROW_DEFAULT_M: f64 = 3.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::default_scene;

    #[test]
    fn dragging_the_ball_applies_the_pull_to_it_in_the_world() {
        // The prop is not a body of the character: its pull is an applied force, not a push.
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        let at = DVec3::new(1.0, 1.0, 1.0);
        // The panel's default ball, 1 kg.
        assert_eq!(crate::BALL_MASSES_KG[app.ball], 1.0);
        app.run
            .launch(app.ball, at, DVec3::ZERO)
            .expect("the scene has a ball");
        let ball = app.run.prop_body(app.ball).expect("the scene has a ball");
        let hit = RayHit {
            body: ball,
            shape: 0,
            point: at,
            distance: 1.0,
        };
        app.begin_grab(&hit);
        assert_eq!(app.selected, Some(ball));
        if let Some(g) = app.grab.as_mut() {
            g.target = at + DVec3::new(0.2, 0.3, 0.0);
        }
        app.advance(1.0 / 60.0);
        let f = app.grab_force();
        assert!(f.x > 0.0 && f.y > 0.0, "{f}");
        let external = app.run.world.workspace().external_force[ball.index()].linear;
        assert!((external - f).length() < 1e-9, "{external} vs {f}");
        let centre = app.run.world.world_from_body(ball).translation;
        let v = app.run.world.point_velocity(ball, centre);
        assert!(v.x > 0.0 && v.y > 0.0, "held up and pulled aside: {v}");
        app.end_grab();
        app.advance(1.0 / 60.0);
        assert_eq!(app.grab_force(), DVec3::ZERO);
    }
}
