//! An orbit camera: yaw and pitch about a target, perspective projection onto a screen rect.

use eframe::egui;
use glam::DVec3;

/// Orbit camera looking at `target` from `distance` metres, Y up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Point looked at, world, m.
    pub target: DVec3,
    /// Rotation about the world Y axis, rad (0 looks along −Z from +Z).
    pub yaw: f64,
    /// Elevation above the horizon, rad.
    pub pitch: f64,
    /// Distance from the target, m.
    pub distance: f64,
    /// Vertical field of view, rad.
    pub fov_y: f64,
}

impl Default for Camera {
    fn default() -> Camera {
        Camera {
            target: DVec3::new(0.0, 0.9, 0.0),
            yaw: 0.6,
            pitch: 0.25,
            distance: 4.0,
            fov_y: 0.8,
        }
    }
}

/// Closest a point may be to the eye along the view axis and still be drawn, m.
const NEAR_M: f64 = 0.05;

impl Camera {
    /// Eye position, world, m.
    pub fn eye(&self) -> DVec3 {
        let dir = DVec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            self.yaw.cos() * self.pitch.cos(),
        );
        self.target + dir * self.distance
    }

    /// Camera axes (right, up, forward) in world coordinates.
    fn axes(&self) -> (DVec3, DVec3, DVec3) {
        let forward = (self.target - self.eye()).normalize_or(DVec3::NEG_Z);
        let right = forward.cross(DVec3::Y).normalize_or(DVec3::X);
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// Distance of `p` along the view axis, m.
    pub fn depth(&self, p: DVec3) -> f64 {
        (p - self.eye()).dot(self.axes().2)
    }

    /// Screen position of `p` and the screen size of one metre at its depth, or `None` behind
    /// the near plane.
    pub fn project(&self, p: DVec3, rect: egui::Rect) -> Option<(egui::Pos2, f64)> {
        let (right, up, forward) = self.axes();
        let d = p - self.eye();
        let z = d.dot(forward);
        if z < NEAR_M {
            return None;
        }
        let focal = 0.5 * f64::from(rect.height()) / (0.5 * self.fov_y).tan();
        let scale = focal / z;
        let c = rect.center();
        let x = f64::from(c.x) + d.dot(right) * scale;
        let y = f64::from(c.y) - d.dot(up) * scale;
        Some((egui::pos2(x as f32, y as f32), scale))
    }

    /// The ray through screen point `p` of `rect`: the eye and a unit direction, world frame
    /// (the inverse of [`Camera::project`]).
    pub fn ray(&self, p: egui::Pos2, rect: egui::Rect) -> (DVec3, DVec3) {
        let (right, up, forward) = self.axes();
        let focal = 0.5 * f64::from(rect.height()) / (0.5 * self.fov_y).tan();
        let c = rect.center();
        let x = (f64::from(p.x) - f64::from(c.x)) / focal;
        let y = -(f64::from(p.y) - f64::from(c.y)) / focal;
        let dir = (forward + x * right + y * up).normalize();
        (self.eye(), dir)
    }

    /// The point under screen point `p` at `depth` metres along the view axis, world frame.
    pub fn point_at_depth(&self, p: egui::Pos2, rect: egui::Rect, depth: f64) -> DVec3 {
        let (eye, dir) = self.ray(p, rect);
        eye + dir * (depth / dir.dot(self.axes().2))
    }

    /// Turns the camera by `d_yaw` and `d_pitch` radians (pitch kept between ±85°).
    pub fn orbit(&mut self, d_yaw: f64, d_pitch: f64) {
        self.yaw -= d_yaw;
        self.pitch = (self.pitch + d_pitch).clamp(-1.48, 1.48);
    }

    /// Moves the target (and the eye with it) so the scene follows the pointer's move of
    /// `(dx, dy)` points on a view of `height` points: the point under the pointer at the
    /// target's depth stays under it.
    pub fn pan(&mut self, dx: f64, dy: f64, height: f64) {
        let (right, up, _) = self.axes();
        let metres_per_point = 2.0 * self.distance * (0.5 * self.fov_y).tan() / height.max(1.0);
        self.target += (-dx * right + dy * up) * metres_per_point;
    }

    /// Multiplies the distance by `factor` (kept between 0.5 m and 50 m).
    pub fn zoom(&mut self, factor: f64) {
        self.distance = (self.distance * factor).clamp(0.5, 50.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_points_behind_are_culled() {
        let cam = Camera::default();
        let rect = egui::Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(800.0, 600.0));
        let (p, _) = cam.project(cam.target, rect).expect("in front");
        assert!((p.x - 400.0).abs() < 1e-3 && (p.y - 300.0).abs() < 1e-3);
        let behind = cam.eye() + (cam.eye() - cam.target);
        assert!(cam.project(behind, rect).is_none());
        // Higher points are drawn higher on screen.
        let (hi, _) = cam
            .project(cam.target + DVec3::Y * 0.5, rect)
            .expect("in front");
        assert!(hi.y < p.y);
    }

    #[test]
    fn panning_keeps_the_point_under_the_pointer() {
        let mut cam = Camera::default();
        let rect = egui::Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(800.0, 600.0));
        let (before, _) = cam.project(cam.target, rect).expect("in front");
        let grabbed = cam.target;
        cam.pan(40.0, -25.0, 600.0);
        let (after, _) = cam.project(grabbed, rect).expect("in front");
        assert!(
            (after.x - before.x - 40.0).abs() < 1e-3,
            "{before:?} → {after:?}"
        );
        assert!(
            (after.y - before.y + 25.0).abs() < 1e-3,
            "{before:?} → {after:?}"
        );
    }

    #[test]
    fn the_ray_through_a_projected_point_passes_through_it() {
        let cam = Camera {
            yaw: -1.1,
            pitch: 0.4,
            ..Camera::default()
        };
        let rect = egui::Rect::from_min_size(egui::pos2(30.0, 10.0), egui::vec2(800.0, 600.0));
        let world = DVec3::new(0.3, 1.4, -0.2);
        let (p, _) = cam.project(world, rect).expect("in front");
        let (eye, dir) = cam.ray(p, rect);
        let along = (world - eye).dot(dir);
        // Screen positions are f32 pixels: a miss of a few micrometres at 4 m.
        assert!((eye + along * dir).distance(world) < 1e-4);
        let back = cam.point_at_depth(p, rect, cam.depth(world));
        assert!(back.distance(world) < 1e-4, "{back} vs {world}");
    }
}
