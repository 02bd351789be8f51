//! Drawing the world with egui's painter: the ground grid and every body's collision shapes
//! projected by the [`Camera`].

use eframe::egui;
use glam::DVec3;
use sim_core::{BodyId, ShapeKind, Transform, World};

use crate::Camera;

pub(crate) fn draw_grid(painter: &egui::Painter, camera: &Camera, rect: egui::Rect) {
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

/// Draws every moving body's shapes, far ones first, the `selected` body highlighted.
pub(crate) fn draw_world(
    painter: &egui::Painter,
    camera: &Camera,
    rect: egui::Rect,
    world: &World,
    ghost: bool,
    selected: Option<BodyId>,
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
        } else if selected == Some(s.body) {
            egui::Color32::from_rgb(120, 210, 255)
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
