//! Ray casts against collision shapes — the standard closed forms (Ericson, Real-Time Collision
//! Detection, 2005, §5.3: ray–sphere 5.3.2, ray–box slabs 5.3.3, ray–cylinder 5.3.7; a capsule
//! is a cylinder plus two spheres).
//!
//! Shapes are solid: a ray that starts inside one hits it at distance 0.

use glam::DVec3;

use crate::model::BodyId;
use crate::shape::ShapeKind;
use crate::spatial::Transform;

/// Where a ray first meets a shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// The body the shape belongs to ([`BodyId::WORLD`] for the ground).
    pub body: BodyId,
    /// Index of the shape in [`crate::Model::shapes`].
    pub shape: usize,
    /// The point hit, world frame, m.
    pub point: DVec3,
    /// Distance from the ray's origin to `point`, m.
    pub distance: f64,
}

/// Direction components smaller than this are treated as parallel to a slab or an axis.
const PARALLEL: f64 = 1e-12;

/// Distance along the unit direction `dir` from `origin` (both in the shape's frame) to the
/// first point of `kind`, or `None` when the ray misses.
pub fn ray_shape(kind: &ShapeKind, origin: DVec3, dir: DVec3) -> Option<f64> {
    match *kind {
        ShapeKind::Sphere { radius } => ray_sphere(origin, dir, DVec3::ZERO, radius),
        ShapeKind::Capsule {
            radius,
            half_length,
        } => ray_capsule(origin, dir, radius, half_length),
        ShapeKind::Box { half_extents } => ray_box(origin, dir, half_extents),
        ShapeKind::Plane => ray_half_space(origin, dir),
    }
}

/// Distance to a shape posed at `world_from_shape`, for a ray in world coordinates (`dir` unit).
pub fn ray_shape_at(
    kind: &ShapeKind,
    world_from_shape: &Transform,
    origin: DVec3,
    dir: DVec3,
) -> Option<f64> {
    let shape_from_world = world_from_shape.inverse();
    ray_shape(
        kind,
        shape_from_world.transform_point(origin),
        shape_from_world.transform_vector(dir),
    )
}

fn ray_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    // |o + t d − c|² = r²  ⇒  t² + 2 b t + cc = 0 with b = m·d, cc = m·m − r².
    let m = o - c;
    let b = m.dot(d);
    let cc = m.length_squared() - r * r;
    if cc <= 0.0 {
        return Some(0.0); // inside
    }
    if b > 0.0 {
        return None; // outside and pointing away
    }
    let disc = b * b - cc;
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

fn ray_capsule(o: DVec3, d: DVec3, r: f64, h: f64) -> Option<f64> {
    // The cylinder part: |(o + t d)_xz|² = r² with |y| ≤ h; the caps are spheres at y = ±h.
    let (a, b, c) = (
        d.x * d.x + d.z * d.z,
        o.x * d.x + o.z * d.z,
        o.x * o.x + o.z * o.z - r * r,
    );
    if c <= 0.0 && o.y.abs() <= h {
        return Some(0.0); // inside the cylinder
    }
    let mut best: Option<f64> = None;
    let mut keep = |t: f64| {
        if best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    if a > PARALLEL {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if t >= 0.0 && (o.y + t * d.y).abs() <= h {
                keep(t);
            }
        }
    }
    for y in [-h, h] {
        if let Some(t) = ray_sphere(o, d, DVec3::new(0.0, y, 0.0), r) {
            keep(t);
        }
    }
    best
}

fn ray_box(o: DVec3, d: DVec3, half: DVec3) -> Option<f64> {
    // Slabs: the ray is inside the box for t in the intersection of the three slab intervals.
    let (mut t_min, mut t_max) = (0.0_f64, f64::INFINITY);
    for k in 0..3 {
        let (ok, dk, hk) = (o[k], d[k], half[k]);
        if dk.abs() < PARALLEL {
            if ok.abs() > hk {
                return None;
            }
            continue;
        }
        let (t1, t2) = ((-hk - ok) / dk, (hk - ok) / dk);
        t_min = t_min.max(t1.min(t2));
        t_max = t_max.min(t1.max(t2));
        if t_min > t_max {
            return None;
        }
    }
    Some(t_min)
}

fn ray_half_space(o: DVec3, d: DVec3) -> Option<f64> {
    // The solid is y ≤ 0 in the plane's frame.
    if o.y <= 0.0 {
        return Some(0.0);
    }
    (d.y < -PARALLEL).then(|| -o.y / d.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    /// Distances are closed forms in f64: agreement to rounding.
    const EXACT: f64 = 1e-9;

    #[test]
    fn a_ray_hits_a_sphere_on_its_near_side_and_misses_beside_it() {
        let s = ShapeKind::Sphere { radius: 0.5 };
        let t = ray_shape(&s, DVec3::new(0.0, 0.0, 3.0), DVec3::NEG_Z).expect("hit");
        assert!((t - 2.5).abs() < EXACT, "{t}");
        assert!(ray_shape(&s, DVec3::new(0.6, 0.0, 3.0), DVec3::NEG_Z).is_none());
        assert!(ray_shape(&s, DVec3::new(0.0, 0.0, 3.0), DVec3::Z).is_none());
        assert_eq!(ray_shape(&s, DVec3::ZERO, DVec3::X), Some(0.0));
    }

    #[test]
    fn a_ray_hits_a_capsule_on_its_side_and_on_its_caps() {
        let c = ShapeKind::Capsule {
            radius: 0.1,
            half_length: 0.3,
        };
        // The side, at the height of the segment.
        let t = ray_shape(&c, DVec3::new(1.0, 0.2, 0.0), DVec3::NEG_X).expect("side");
        assert!((t - 0.9).abs() < EXACT, "{t}");
        // Above the segment only the top cap is hit: straight down onto its pole.
        let t = ray_shape(&c, DVec3::new(0.0, 1.0, 0.0), DVec3::NEG_Y).expect("cap");
        assert!((t - 0.6).abs() < EXACT, "{t}");
        // Beside the cap, outside its sphere: a miss.
        assert!(ray_shape(&c, DVec3::new(1.0, 0.41, 0.0), DVec3::NEG_X).is_none());
        assert!(ray_shape(&c, DVec3::new(1.0, 0.0, 0.11), DVec3::NEG_X).is_none());
    }

    #[test]
    fn a_ray_hits_a_rotated_box_on_its_face() {
        let b = ShapeKind::Box {
            half_extents: DVec3::new(0.1, 0.2, 0.3),
        };
        // The box turned 90° about Y: its 0.3 half extent lies along world X.
        let at = Transform::new(
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let t = ray_shape_at(&b, &at, DVec3::new(2.0, 1.0, 0.0), DVec3::NEG_X).expect("hit");
        assert!((t - 1.7).abs() < EXACT, "{t}");
        let t = ray_shape_at(&b, &at, DVec3::new(0.0, 1.0, 2.0), DVec3::NEG_Z).expect("hit");
        assert!((t - 1.9).abs() < EXACT, "{t}");
        assert!(ray_shape_at(&b, &at, DVec3::new(2.0, 1.25, 0.0), DVec3::NEG_X).is_none());
    }

    #[test]
    fn a_ray_meets_the_ground_only_going_down() {
        let down = DVec3::new(0.6, -0.8, 0.0);
        let t = ray_shape(&ShapeKind::Plane, DVec3::new(0.0, 2.0, 0.0), down).expect("hit");
        assert!((t - 2.5).abs() < EXACT, "{t}");
        assert!(ray_shape(&ShapeKind::Plane, DVec3::new(0.0, 2.0, 0.0), DVec3::X).is_none());
    }

    #[test]
    fn every_hit_point_lies_on_the_surface() {
        // Distance from the surface of the shape to a point in its frame.
        fn surface_distance(kind: &ShapeKind, p: DVec3) -> f64 {
            match *kind {
                ShapeKind::Sphere { radius } => p.length() - radius,
                ShapeKind::Capsule {
                    radius,
                    half_length,
                } => {
                    let q = DVec3::new(0.0, p.y.clamp(-half_length, half_length), 0.0);
                    p.distance(q) - radius
                }
                ShapeKind::Box { half_extents } => {
                    let q = p.abs() - half_extents;
                    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
                }
                ShapeKind::Plane => p.y,
            }
        }
        let shapes = [
            ShapeKind::Sphere { radius: 0.3 },
            ShapeKind::Capsule {
                radius: 0.2,
                half_length: 0.4,
            },
            ShapeKind::Box {
                half_extents: DVec3::new(0.2, 0.5, 0.3),
            },
        ];
        let mut hits = 0;
        for kind in &shapes {
            for i in 0..200 {
                // Origins on a sphere of radius 2 aimed near the centre (a fixed spiral).
                let (u, v) = (f64::from(i) * 0.618_034, f64::from(i) * 0.1);
                let o = 2.0 * DVec3::new(u.cos() * v.sin(), v.cos(), u.sin() * v.sin());
                let aim = DVec3::new((u * 3.0).sin(), (u * 5.0).cos(), (u * 7.0).sin()) * 0.35;
                let d = (aim - o).normalize();
                if let Some(t) = ray_shape(kind, o, d) {
                    hits += 1;
                    let gap = surface_distance(kind, o + t * d);
                    assert!(gap.abs() < 1e-9, "{kind:?} from {o} along {d}: {gap}");
                }
            }
        }
        // Not vacuous: most of the 600 rays aim within the shapes.
        assert!(hits > 200, "{hits} hits");
    }
}
