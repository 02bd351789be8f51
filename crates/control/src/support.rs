//! The support polygon: the convex hull of the feet's ground contacts, projected on the ground.
//!
//! Ground coordinates are `(x, z)` of the world frame (Y is up), as a `DVec2`; the hull is
//! counter-clockwise in that `(x, z)` plane (positive `(a − o) × (b − o) = a.x·b.y − a.y·b.x`
//! turns). The hull is Andrew's monotone chain (Andrew 1979; de Berg et al., Computational
//! Geometry, 2008, §1.1): sort, then one lower and one upper pass, collinear points dropped.
//!
//! A foot is in stance when the normal force of its ground contacts exceeds a threshold.

use glam::{DVec2, DVec3};
use sim_core::{BodyId, Model, ShapeKind, World};

use crate::Character;
use crate::anatomy::{Part, Side};
use crate::character::BodySet;

/// Default stance threshold: a foot carrying more normal force than this is in stance, N
/// (about 3 % of a 70 kg body weight; light grazing touches stay below it).
pub const DEFAULT_STANCE_FORCE_N: f64 = 20.0;

/// Ground coordinates `(x, z)` of a world point, m.
pub fn ground_point(p: DVec3) -> DVec2 {
    DVec2::new(p.x, p.z)
}

/// The heading of the direction `v` about the vertical, rad: 0 along +z, positive toward +x
/// (counter-clockwise seen from above, a character's left when it faces +z); 0 for a vertical
/// `v`.
pub fn heading(v: DVec3) -> f64 {
    v.x.atan2(v.z)
}

/// The angle `a` wrapped into [−π, π), rad: the shorter way round for a difference of
/// [`heading`]s.
pub fn wrap_angle(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// `(a − o) × (b − o)`: positive when `o → a → b` turns counter-clockwise, m².
fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

/// Writes the convex hull of `points` into `hull`, counter-clockwise, without repeated or
/// collinear vertices: empty for no points, one vertex for coincident points, two for collinear
/// points (a segment). `points` is sorted in place. Allocates only when `hull` has less
/// capacity than `points.len() + 1`.
pub fn convex_hull(points: &mut [DVec2], hull: &mut Vec<DVec2>) {
    hull.clear();
    if let [p] = points {
        hull.push(*p);
        return;
    }
    points.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    // Lower chain left to right, then upper chain right to left; a vertex is popped while the
    // last turn is not strictly counter-clockwise.
    for pass in 0..2 {
        let start = hull.len();
        let push = |p: DVec2, hull: &mut Vec<DVec2>| {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        };
        if pass == 0 {
            points.iter().for_each(|&p| push(p, hull));
        } else {
            points.iter().rev().for_each(|&p| push(p, hull));
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    // Coincident points leave two copies of the same vertex.
    if hull.len() == 2 && hull[0] == hull[1] {
        hull.pop();
    }
}

/// Distance from `p` to the segment `a b`, m.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    (p - segment_closest(p, a, b)).length()
}

/// The point of the segment `a b` nearest to `p`.
fn segment_closest(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + s * ab
}

/// The point of the counter-clockwise convex polygon `hull` nearest to `p` (`p` itself when
/// inside; a one- or two-vertex hull has no inside), m; `None` when empty.
pub fn closest_point(hull: &[DVec2], p: DVec2) -> Option<DVec2> {
    if hull.len() >= 3 && signed_distance(hull, p) >= 0.0 {
        return Some(p);
    }
    let n = hull.len();
    (0..n)
        .map(|i| segment_closest(p, hull[i], hull[(i + 1) % n]))
        .min_by(|a, b| (p - *a).length().total_cmp(&(p - *b).length()))
}

/// Signed distance from `p` to the boundary of the counter-clockwise convex polygon `hull`, m:
/// positive inside, negative outside, zero on an edge. A one-vertex or two-vertex hull (a point,
/// a segment) has no inside: the result is minus the distance to it. An empty hull gives
/// `-∞`.
pub fn signed_distance(hull: &[DVec2], p: DVec2) -> f64 {
    let n = hull.len();
    if n == 0 {
        return f64::NEG_INFINITY;
    }
    let mut nearest = f64::INFINITY;
    let mut inside = n >= 3;
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        nearest = nearest.min(segment_distance(p, a, b));
        inside &= cross(a, b, p) >= 0.0;
    }
    if inside { nearest } else { -nearest }
}

/// Area centroid of the counter-clockwise convex polygon `hull` (the vertex of a point, the
/// midpoint of a segment), m; `None` when empty.
pub fn centroid(hull: &[DVec2]) -> Option<DVec2> {
    match hull.len() {
        0 => None,
        1 => Some(hull[0]),
        2 => Some(0.5 * (hull[0] + hull[1])),
        n => {
            // Fan of triangles from vertex 0, each weighted by its signed area.
            let (mut area, mut sum) = (0.0, DVec2::ZERO);
            for i in 1..n - 1 {
                let a = 0.5 * cross(hull[0], hull[i], hull[i + 1]);
                area += a;
                sum += a * (hull[0] + hull[i] + hull[i + 1]) / 3.0;
            }
            Some(if area > 0.0 { sum / area } else { hull[0] })
        }
    }
}

/// The largest `α ∈ [0, 1]` such that `from + α·delta` lies at least `margin` (m) inside the
/// counter-clockwise convex polygon `hull`: 1 when the whole step stays inside, 0 when `from`
/// is not inside already (or the hull has no area and `delta` is not zero).
pub fn fraction_inside(hull: &[DVec2], from: DVec2, delta: DVec2, margin: f64) -> f64 {
    if delta == DVec2::ZERO {
        return 1.0;
    }
    let n = hull.len();
    if n < 3 {
        return 0.0;
    }
    let mut alpha = 1.0_f64;
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        let len = (b - a).length();
        // Distance inside this edge's line along the step: d(α) = d0 + α·rate.
        let d0 = cross(a, b, from) / len - margin;
        let rate = (b - a).perp_dot(delta) / len;
        if d0 < 0.0 {
            return 0.0;
        }
        if rate < 0.0 {
            alpha = alpha.min(d0 / -rate);
        }
    }
    alpha.clamp(0.0, 1.0)
}

/// Index of a side in per-foot arrays: left 0, right 1.
pub fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The four bottom corners of the first box shape on `foot` (its sole), in the foot's frame,
/// m; `None` for a foot without a box. The two at the box's −z end come first: the heel of a
/// body-plan foot, whose box has its length along z and the toes at +z
/// ([`crate::body_plan`]).
pub fn sole_corners(model: &Model, foot: BodyId) -> Option<[DVec3; 4]> {
    let shape = model
        .shapes()
        .iter()
        .find(|s| s.body == foot && matches!(s.kind, ShapeKind::Box { .. }))?;
    let ShapeKind::Box { half_extents: h } = shape.kind else {
        return None;
    };
    Some(
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, z)| {
            shape
                .body_from_shape
                .transform_point(DVec3::new(x * h.x, -h.y, z * h.z))
        }),
    )
}

/// Plan indices of the left and right feet of `character` (the first body of each side labelled
/// [`Part::Foot`]).
pub fn foot_bodies(character: &Character) -> [Option<usize>; 2] {
    let mut feet = [None; 2];
    for (b, body) in character.plan.bodies.iter().enumerate() {
        if let Part::Foot(side) = body.part {
            feet[side_index(side)].get_or_insert(b);
        }
    }
    feet
}

/// The support state of one character, updated from the contacts of the last step. Sized once;
/// [`Support::update`] allocates nothing.
#[derive(Clone, Debug)]
pub struct Support {
    /// The character's bodies (its centre of mass is the one measured against the polygon).
    pub bodies: BodySet,
    /// The sim-core body of each foot (left, right), if the character has it.
    pub feet: [Option<BodyId>; 2],
    /// Normal force carried by each foot's ground contacts, N.
    pub foot_force: [f64; 2],
    /// Normal-force-weighted centre of pressure of each foot's contacts, world frame, m (the
    /// foot's origin when it has none).
    pub foot_cop: [DVec3; 2],
    /// Whether each foot is in stance (normal force above the threshold).
    pub stance: [bool; 2],
    /// Stance threshold, N (see [`DEFAULT_STANCE_FORCE_N`]).
    pub stance_force_n: f64,
    points: Vec<DVec2>,
    hull: Vec<DVec2>,
    foot_points: [Vec<DVec2>; 2],
    foot_hulls: [Vec<DVec2>; 2],
    /// Contact points kept per step (the model's contact capacity). Not `points.capacity()`:
    /// a clone's vectors start with no capacity.
    capacity: usize,
}

impl Support {
    /// Support tracking for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> Support {
        let feet = foot_bodies(character).map(|f| f.map(|b| character.body_id(b)));
        let capacity = world.model().contact.capacity;
        Support {
            bodies: character.bodies(),
            feet,
            foot_force: [0.0; 2],
            foot_cop: [DVec3::ZERO; 2],
            stance: [false; 2],
            stance_force_n: DEFAULT_STANCE_FORCE_N,
            points: Vec::with_capacity(capacity),
            hull: Vec::with_capacity(capacity + 1),
            foot_points: [(); 2].map(|_| Vec::with_capacity(capacity)),
            foot_hulls: [(); 2].map(|_| Vec::with_capacity(capacity + 1)),
            capacity,
        }
    }

    /// Makes `self` a copy of `other` (another `Support` of the same character and model, e.g.
    /// one already updated this step) without allocating once both are sized.
    pub fn copy_from(&mut self, other: &Support) {
        self.feet = other.feet;
        self.foot_force = other.foot_force;
        self.foot_cop = other.foot_cop;
        self.stance = other.stance;
        self.stance_force_n = other.stance_force_n;
        self.capacity = other.capacity;
        self.points.clone_from(&other.points);
        self.hull.clone_from(&other.hull);
        for side in 0..2 {
            self.foot_points[side].clone_from(&other.foot_points[side]);
            self.foot_hulls[side].clone_from(&other.foot_hulls[side]);
        }
    }

    /// Recomputes stance and the support polygon from `world.contacts()` (the last step's).
    pub fn update(&mut self, world: &World) {
        self.points.clear();
        self.foot_points.iter_mut().for_each(Vec::clear);
        // A cloned `Support` has empty vectors: give them their capacity back once, so that
        // stepping allocates nothing from then on.
        let n = self.capacity;
        for v in std::iter::once(&mut self.points).chain(&mut self.foot_points) {
            v.reserve(n);
        }
        for v in std::iter::once(&mut self.hull).chain(&mut self.foot_hulls) {
            v.clear();
            v.reserve(n + 1);
        }
        self.foot_force = [0.0; 2];
        let mut moment = [DVec3::ZERO; 2];
        for c in world.contacts() {
            // The foot may be either shape of the pair; the normal force on it is `force · n`
            // both ways (the force on b is −force and its outward normal −n).
            let foot = if c.body_b == BodyId::WORLD {
                c.body_a
            } else if c.body_a == BodyId::WORLD {
                c.body_b
            } else {
                continue;
            };
            let Some(side) = self.feet.iter().position(|f| *f == Some(foot)) else {
                continue;
            };
            let normal_force = c.force.dot(c.normal).max(0.0);
            self.foot_force[side] += normal_force;
            moment[side] += normal_force * c.point;
            if self.points.len() < self.capacity {
                self.points.push(ground_point(c.point));
                self.foot_points[side].push(ground_point(c.point));
            }
        }
        for side in 0..2 {
            self.stance[side] = self.foot_force[side] > self.stance_force_n;
            self.foot_cop[side] = if self.foot_force[side] > 0.0 {
                moment[side] / self.foot_force[side]
            } else {
                self.feet[side].map_or(DVec3::ZERO, |f| world.world_from_body(f).translation)
            };
        }
        convex_hull(&mut self.points, &mut self.hull);
        for side in 0..2 {
            convex_hull(&mut self.foot_points[side], &mut self.foot_hulls[side]);
        }
    }

    /// The ground contact polygon of one foot (0 left, 1 right; ground `(x, z)`,
    /// counter-clockwise), m.
    pub fn foot_hull(&self, side: usize) -> &[DVec2] {
        &self.foot_hulls[side]
    }

    /// The support polygon (ground `(x, z)`, counter-clockwise), m.
    pub fn hull(&self) -> &[DVec2] {
        &self.hull
    }

    /// Centroid of the support polygon, m; `None` without contacts.
    pub fn centroid(&self) -> Option<DVec2> {
        centroid(&self.hull)
    }

    /// Signed distance of `p` (ground `(x, z)`) to the support polygon's edge, m: positive
    /// inside (see [`signed_distance`]).
    pub fn signed_distance(&self, p: DVec2) -> f64 {
        signed_distance(&self.hull, p)
    }

    /// Signed distance of the character's centre of mass, projected on the ground, m.
    pub fn com_margin(&self, world: &World) -> f64 {
        self.signed_distance(ground_point(self.bodies.com(world)))
    }
}

/// The capture point of a body whose centre of mass is at `com` (m, ground at y = 0) moving at
/// `com_velocity` (m/s) under gravity `gravity` (m/s²), on the ground `(x, z)`: `ξ = c + ċ/ω`,
/// `ω = √(g/h)`, where the linear inverted pendulum comes to rest (Pratt et al. 2006), m. `h`
/// is the COM's height above the ground plane (the stabilizer measures it from the lowest sole
/// corner in stance instead, for the desired centre of pressure it keeps inside the soles).
pub fn capture_point(com: DVec3, com_velocity: DVec3, gravity: f64) -> DVec2 {
    let omega = (gravity / com.y.max(0.05)).sqrt();
    ground_point(com + com_velocity / omega)
}

/// When an assist lends a hand: only while the character could not stop by itself, its
/// capture point ([`capture_point`]) near the edge of its support polygon or beyond it. Off
/// while the capture point is at least `inset_m` inside, whole once it is `ramp_m` farther out,
/// linear between.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaptureGate {
    /// How far inside the support polygon the capture point must be for no assist, m.
    pub inset_m: f64,
    /// How much farther out the assist is whole, m.
    pub ramp_m: f64,
}

impl CaptureGate {
    /// The share of the assist to apply, in `[0, 1]`, for the capture point's signed distance
    /// `margin` (m, positive inside) to the support polygon: 1 without support (`−∞`) or for
    /// NaN.
    pub fn share(&self, margin: f64) -> f64 {
        if margin.is_nan() {
            return 1.0;
        }
        ((self.inset_m - margin) / self.ramp_m.max(1e-9)).clamp(0.0, 1.0)
    }

    /// The share for the capture point of the character whose centre of mass is at `com`
    /// moving at `com_velocity` in `world`, in its support polygon `support`.
    pub fn share_for(
        &self,
        support: &Support,
        world: &World,
        com: DVec3,
        com_velocity: DVec3,
    ) -> f64 {
        let g = world.model().gravity.length();
        self.share(support.signed_distance(capture_point(com, com_velocity, g)))
    }
}

/// A standing reference foot's sole corner more than this above the foot's lowest corner is
/// off the ground (a raised heel, a toe-off), m; also the corner springs' default
/// `corner_release_m` ([`crate::glue::GlueParams`]).
pub const RAISED_CORNER_M: f64 = 0.015;

/// A reference foot on the ball of the foot has the toe end of its sole within this of the
/// foot's floor ([`ReferenceSupport::on_ball`]), m...
pub const BALL_TOE_M: f64 = 0.02;

/// ...and its heel end more than this above its toe end, m.
pub const BALL_HEEL_M: f64 = 0.03;

/// The mocap's own support: the convex hull of the sole corners of the reference pose's
/// standing feet (a foot whose ankle is within `lifted_m` of its flat-stance height, less the
/// corners it raises [`RAISED_CORNER_M`] above its lowest one), and the reference COM's signed
/// distance to it. Negative means the capture itself is not statically balanced on this body
/// (its rigid box soles) at that moment: it steps, lunges or jumps, and a character tracking
/// it has to balance dynamically too. Sized once; [`ReferenceSupport::margin`] allocates
/// nothing.
#[derive(Clone, Debug)]
pub struct ReferenceSupport {
    feet: [Option<BodyId>; 2],
    /// Per foot: its sole's four corners in the foot's frame, m.
    corners: [Option<[DVec3; 4]>; 2],
    points: Vec<DVec2>,
    hull: Vec<DVec2>,
}

impl ReferenceSupport {
    /// The reference support of `character`, whose feet's sole boxes are in `model`.
    pub fn new(model: &Model, character: &Character) -> ReferenceSupport {
        let feet = foot_bodies(character).map(|f| f.map(|b| character.body_id(b)));
        ReferenceSupport {
            feet,
            corners: feet.map(|f| f.and_then(|f| sole_corners(model, f))),
            points: Vec::with_capacity(8),
            hull: Vec::with_capacity(9),
        }
    }

    /// Whether a foot of `reference` (a world posed at the reference) stands on the ball of
    /// the foot: the toe end of its sole within [`BALL_TOE_M`] of `sole_floors[side]` (the
    /// foot's lowest point when it stands flat, m) and both heel corners more than
    /// [`BALL_HEEL_M`] above the toe end. The one rigid box foot meets that stance only with
    /// its toe edge, a knife edge to balance on, where the real foot bends at the toes and
    /// stands on them; the box's tip dips below the floor instead.
    pub fn on_ball(&self, reference: &World, sole_floors: [f64; 2]) -> bool {
        (0..2).any(|side| {
            let (Some(foot), Some(corners)) = (self.feet[side], self.corners[side]) else {
                return false;
            };
            let x = reference.world_from_body(foot);
            let y = corners.map(|p| x.transform_point(p).y);
            let (heel, toe) = (y[0].min(y[1]), y[2].min(y[3]));
            toe - sole_floors[side] <= BALL_TOE_M && heel - toe > BALL_HEEL_M
        })
    }

    /// Signed distance, m, of the reference COM `com` (world frame, m) to the support of
    /// `reference` (a world posed at the reference), with `ankle_floors[side]` each foot's
    /// ankle height when it stands flat and a foot standing while its ankle is within
    /// `lifted_m` of that, m; `−∞` when no foot stands.
    pub fn margin(
        &mut self,
        reference: &World,
        com: DVec3,
        ankle_floors: [f64; 2],
        lifted_m: f64,
    ) -> f64 {
        self.points.clear();
        for side in 0..2 {
            let (Some(foot), Some(corners)) = (self.feet[side], self.corners[side]) else {
                continue;
            };
            let x = reference.world_from_body(foot);
            if x.translation.y - ankle_floors[side] > lifted_m {
                continue;
            }
            let world = corners.map(|c| x.transform_point(c));
            let lowest = world.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            for p in world {
                if p.y <= lowest + RAISED_CORNER_M {
                    self.points.push(ground_point(p));
                }
            }
        }
        convex_hull(&mut self.points, &mut self.hull);
        signed_distance(&self.hull, ground_point(com))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-12;

    #[test]
    fn a_heading_is_counted_from_z_toward_x_and_a_difference_wraps_the_short_way() {
        use std::f64::consts::{FRAC_PI_2, PI};
        assert!(heading(DVec3::Z).abs() < EPS);
        assert!((heading(DVec3::X) - FRAC_PI_2).abs() < EPS);
        assert!((heading(DVec3::new(-1.0, 5.0, 0.0)) + FRAC_PI_2).abs() < EPS);
        assert_eq!(heading(DVec3::Y), 0.0);
        // From 170° to −170° is 20° to the left, not 340° to the right.
        let (a, b) = (170f64.to_radians(), (-170f64).to_radians());
        assert!((wrap_angle(b - a) - 20f64.to_radians()).abs() < EPS);
        assert!((wrap_angle(a - b) + 20f64.to_radians()).abs() < EPS);
        assert!((wrap_angle(PI) + PI).abs() < EPS);
        assert!((wrap_angle(0.3) - 0.3).abs() < EPS);
    }

    #[test]
    fn the_capture_gate_opens_as_the_capture_point_nears_the_edge() {
        let gate = CaptureGate {
            inset_m: 0.02,
            ramp_m: 0.04,
        };
        // Well inside: nothing; at the inset it starts; a ramp farther out, all of it.
        assert_eq!(gate.share(0.10), 0.0);
        assert_eq!(gate.share(0.02), 0.0);
        assert!((gate.share(0.0) - 0.5).abs() < EPS);
        assert_eq!(gate.share(-0.02), 1.0);
        assert_eq!(gate.share(-0.5), 1.0);
        // No support, or a NaN margin: the whole assist.
        assert_eq!(gate.share(f64::NEG_INFINITY), 1.0);
        assert_eq!(gate.share(f64::NAN), 1.0);
        // The capture point: under a COM at rest, and v/ω ahead of a moving one (ω = √(g/h)).
        let com = DVec3::new(0.1, 0.9, -0.2);
        assert_eq!(capture_point(com, DVec3::ZERO, 9.81), DVec2::new(0.1, -0.2));
        let xi = capture_point(com, DVec3::new(0.0, -5.0, 0.5), 9.81);
        let omega = (9.81_f64 / 0.9).sqrt();
        assert!(
            (xi - DVec2::new(0.1, -0.2 + 0.5 / omega)).length() < EPS,
            "{xi}"
        );
    }

    /// The idle character in full mode after `steps` steps.
    fn standing(steps: usize) -> crate::track::TrackRun {
        let mut run = crate::test_skeletons::idle_run(crate::track::TrackOptions {
            mode: crate::track::Mode::Full,
            ..crate::track::TrackOptions::default()
        });
        for _ in 0..steps {
            run.step();
        }
        run
    }

    #[test]
    fn the_reference_support_leaves_out_a_lifted_foot() {
        // The idle clip with the left leg bent (its foot 4 cm and more up): posed at its first
        // frame, the mocap stands on the right foot alone and its COM, between the feet, is
        // outside that sole; counted as standing (a lift allowance of 1 m) the left sole joins
        // and the COM is inside.
        let bent = crate::test_skeletons::idle_with_left_leg_bent(0..usize::MAX);
        let run = crate::track::TrackRun::new(
            &bent.skeleton,
            &bent.clip,
            crate::track::TrackOptions {
                mode: crate::track::Mode::Full,
                ..crate::track::TrackOptions::default()
            },
        )
        .expect("builds");
        let (character, model) = (&run.character, run.world.model());
        let mut ghost = World::new(model.clone());
        character.set_frame(
            &mut ghost,
            bent.clip.frame_rotations(0),
            bent.clip.frame_translations(0),
        );
        let feet = foot_bodies(character).map(|f| character.body_id(f.expect("a foot")));
        let ankle = |side: usize| ghost.world_from_body(feet[side]).translation.y;
        assert!(
            ankle(0) - ankle(1) > 0.04,
            "the left ankle {} m up",
            ankle(0) - ankle(1)
        );
        // Both feet's floors at the standing right ankle's height.
        let floors = [ankle(1); 2];
        let com = character.bodies().com(&ghost);
        let mut support = ReferenceSupport::new(model, character);
        let lifted = support.margin(&ghost, com, floors, 0.03);
        let both = support.margin(&ghost, com, floors, 1.0);
        assert!(
            lifted < 0.0 && both > 0.0,
            "lifted {lifted} m, both standing {both} m"
        );
        // No foot within the allowance: no support at all.
        let none = support.margin(&ghost, com, [ankle(1) - 0.5; 2], 0.03);
        assert_eq!(none, f64::NEG_INFINITY);
    }

    #[test]
    fn a_standing_foots_sole_corners_are_where_its_contacts_are() {
        let run = standing(300);
        let mut support = Support::new(&run.world, &run.character);
        support.update(&run.world);
        for side in 0..2 {
            let foot = support.feet[side].expect("a foot");
            let corners = sole_corners(run.world.model(), foot).expect("a box foot");
            let x = run.world.world_from_body(foot);
            let world: Vec<DVec3> = corners.iter().map(|&p| x.transform_point(p)).collect();
            // The corners are the sole's: on the floor, a foot's length and width apart.
            for p in &world {
                assert!(p.y.abs() < 0.01, "{side}: {p:?}");
            }
            let bounds = |points: &mut dyn Iterator<Item = DVec2>| {
                points.fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p), hi.max(p))
                })
            };
            let (lo, hi) = bounds(&mut world.iter().map(|&p| ground_point(p)));
            let (clo, chi) = bounds(&mut support.foot_hull(side).iter().copied());
            assert!(
                lo.distance(clo) < 0.005 && hi.distance(chi) < 0.005,
                "{side}: sole {lo:?}..{hi:?}, contacts {clo:?}..{chi:?}"
            );
            assert!(hi.y - lo.y > 0.15, "a foot's length: {lo:?}..{hi:?}");
            assert!(hi.x - lo.x > 0.05, "a foot's width: {lo:?}..{hi:?}");
        }
    }

    fn hull_of(points: &[[f64; 2]]) -> Vec<DVec2> {
        let mut pts: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        let mut hull = Vec::new();
        convex_hull(&mut pts, &mut hull);
        hull
    }

    #[test]
    fn hull_of_a_square_with_inner_and_edge_points_is_its_corners_counter_clockwise() {
        let hull = hull_of(&[
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 0.0],
            [0.5, 0.0], // on an edge: collinear, dropped
            [1.0, 0.0],
            [0.0, 1.0],
            [0.2, 0.7],
            [1.0, 1.0], // repeated
        ]);
        let expected = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(DVec2::from);
        assert_eq!(hull, expected);
        for i in 0..4 {
            assert!(
                cross(hull[i], hull[(i + 1) % 4], hull[(i + 2) % 4]) > 0.0,
                "counter-clockwise"
            );
        }
        assert!((centroid(&hull).expect("a polygon") - DVec2::new(0.5, 0.5)).length() < EPS);
    }

    #[test]
    fn degenerate_hulls_are_empty_a_point_or_a_segment() {
        assert!(hull_of(&[]).is_empty());
        assert_eq!(hull_of(&[[1.0, 2.0]]), vec![DVec2::new(1.0, 2.0)]);
        assert_eq!(
            hull_of(&[[1.0, 2.0], [1.0, 2.0]]),
            vec![DVec2::new(1.0, 2.0)]
        );
        assert_eq!(
            hull_of(&[[2.0, 2.0], [0.0, 0.0], [1.0, 1.0]]),
            vec![DVec2::ZERO, DVec2::new(2.0, 2.0)]
        );
    }

    #[test]
    fn signed_distance_is_positive_inside_zero_on_an_edge_and_negative_outside() {
        // Triangle (0,0) (4,0) (0,3): the hypotenuse is 3x + 4y = 12.
        let tri = hull_of(&[[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]);
        assert!((signed_distance(&tri, DVec2::new(1.0, 0.5)) - 0.5).abs() < EPS);
        assert!((signed_distance(&tri, DVec2::new(1.0, 1.0)) - 1.0).abs() < EPS);
        assert!(signed_distance(&tri, DVec2::new(2.0, 0.0)).abs() < EPS);
        assert!(signed_distance(&tri, DVec2::new(2.0, 1.5)).abs() < EPS);
        // Outside across the hypotenuse: (4, 3) is (12 + 12 − 12)/5 = 2.4 from it.
        assert!((signed_distance(&tri, DVec2::new(4.0, 3.0)) + 2.4).abs() < EPS);
        // Outside beyond a corner: the distance to the vertex.
        assert!((signed_distance(&tri, DVec2::new(-3.0, -4.0)) + 5.0).abs() < EPS);
        assert!((signed_distance(&tri, DVec2::new(1.0, -2.0)) + 2.0).abs() < EPS);
    }

    #[test]
    fn the_closest_point_of_a_polygon_is_the_point_inside_or_on_the_nearest_edge() {
        let tri = hull_of(&[[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]);
        let inside = DVec2::new(1.0, 1.0);
        assert_eq!(closest_point(&tri, inside), Some(inside));
        // Below the bottom edge, and beyond a corner.
        let q = closest_point(&tri, DVec2::new(2.0, -1.0)).expect("a hull");
        assert!((q - DVec2::new(2.0, 0.0)).length() < EPS, "{q}");
        let q = closest_point(&tri, DVec2::new(-1.0, -1.0)).expect("a hull");
        assert!(q.length() < EPS, "{q}");
        // Across the hypotenuse, on it, as far as the signed distance says.
        let p = DVec2::new(4.0, 3.0);
        let q = closest_point(&tri, p).expect("a hull");
        assert!(signed_distance(&tri, q).abs() < EPS);
        assert!(((p - q).length() + signed_distance(&tri, p)).abs() < EPS);
        // A segment and a point have no inside; nothing has no closest point.
        let segment = [DVec2::ZERO, DVec2::new(2.0, 0.0)];
        let q = closest_point(&segment, DVec2::new(1.0, 0.5)).expect("a segment");
        assert!((q - DVec2::new(1.0, 0.0)).length() < EPS);
        assert_eq!(closest_point(&[DVec2::ONE], DVec2::ZERO), Some(DVec2::ONE));
        assert_eq!(closest_point(&[], DVec2::ZERO), None);
    }

    #[test]
    fn a_point_or_segment_polygon_has_minus_the_distance_to_it() {
        assert_eq!(signed_distance(&[], DVec2::ZERO), f64::NEG_INFINITY);
        assert_eq!(centroid(&[]), None);
        let point = [DVec2::new(1.0, 1.0)];
        assert!((signed_distance(&point, DVec2::new(4.0, 5.0)) + 5.0).abs() < EPS);
        assert!(signed_distance(&point, point[0]).abs() < EPS);
        let segment = [DVec2::ZERO, DVec2::new(2.0, 0.0)];
        assert!((signed_distance(&segment, DVec2::new(1.0, 0.3)) + 0.3).abs() < EPS);
        assert!((signed_distance(&segment, DVec2::new(1.0, -0.3)) + 0.3).abs() < EPS);
        assert!((signed_distance(&segment, DVec2::new(5.0, 4.0)) + 5.0).abs() < EPS);
        assert!(signed_distance(&segment, DVec2::new(0.5, 0.0)).abs() < EPS);
        assert_eq!(centroid(&segment), Some(DVec2::new(1.0, 0.0)));
    }

    #[test]
    fn fraction_inside_stops_a_step_at_the_margin_from_the_edge() {
        let square = hull_of(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        let from = DVec2::new(0.5, 0.5);
        assert_eq!(
            fraction_inside(&square, from, DVec2::new(0.2, 0.1), 0.0),
            1.0
        );
        assert!((fraction_inside(&square, from, DVec2::new(1.0, 0.0), 0.0) - 0.5).abs() < EPS);
        assert!((fraction_inside(&square, from, DVec2::new(1.0, 0.0), 0.1) - 0.4).abs() < EPS);
        assert!((fraction_inside(&square, from, DVec2::new(-2.0, 2.0), 0.0) - 0.25).abs() < EPS);
        assert_eq!(
            fraction_inside(&square, DVec2::new(2.0, 0.5), DVec2::X, 0.0),
            0.0
        );
        assert_eq!(
            fraction_inside(&square[..2], from, DVec2::X, 0.0),
            0.0,
            "no area"
        );
        assert_eq!(
            fraction_inside(&square[..2], from, DVec2::ZERO, 0.0),
            1.0,
            "no step"
        );
    }

    #[test]
    fn hull_needs_no_allocation_with_enough_capacity() {
        let mut pts: Vec<DVec2> = (0..50)
            .map(|i| DVec2::from_angle(i as f64 * 0.37) * (1.0 + 0.1 * (i % 3) as f64))
            .collect();
        let mut hull = Vec::with_capacity(pts.len() + 1);
        let before = hull.as_ptr();
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull.as_ptr(), before, "no reallocation");
        assert!(hull.len() >= 3);
        // Every input point is inside or on the hull.
        for &p in &pts {
            assert!(signed_distance(&hull, p) >= -1e-12, "{p}");
        }
    }

    #[test]
    fn both_feet_are_in_stance_on_the_idle_clip_after_half_a_second() {
        // Full mode: in upper-body mode the feet are kinematic at exactly the grounded
        // reference, whose lowest foot point is at y = 0, so they never penetrate the ground
        // and penalty contact (depth > 0) reports nothing.
        let mut run = crate::test_skeletons::idle_run(crate::track::TrackOptions {
            mode: crate::track::Mode::Full,
            ..crate::track::TrackOptions::default()
        });
        let mut support = Support::new(&run.world, &run.character);
        assert!(support.feet.iter().all(Option::is_some), "two feet");
        for _ in 0..500 {
            run.step();
        }
        support.update(&run.world);
        eprintln!(
            "idle, 0.5 s: foot forces {:?} N, hull {} vertices, COM margin {:.4} m",
            support.foot_force,
            support.hull().len(),
            support.com_margin(&run.world)
        );
        assert_eq!(support.stance, [true, true], "{:?} N", support.foot_force);
        assert!(support.hull().len() >= 3);
        for side in 0..2 {
            // Box feet lie flat: each has an area, containing its centre of pressure.
            let hull = support.foot_hull(side);
            let cop = ground_point(support.foot_cop[side]);
            assert!(hull.len() >= 3, "foot {side}: {hull:?}");
            assert!(
                signed_distance(hull, cop) > 0.0,
                "foot {side}: {cop} in {hull:?}"
            );
            assert!(signed_distance(support.hull(), cop) > 0.0);
        }
        // The feet carry the body's weight (70 kg), give or take the sway.
        let weight = run.world.model().total_mass() * 9.81;
        let carried = support.foot_force[0] + support.foot_force[1];
        assert!(
            (carried / weight - 1.0).abs() < 0.1,
            "{carried} N of {weight} N"
        );
        // Standing still, the COM projects inside the support polygon.
        assert!(support.com_margin(&run.world) > 0.0);
    }

    #[test]
    fn a_lifted_character_or_a_high_threshold_has_no_stance() {
        let mut run = standing(200);
        let mut support = Support::new(&run.world, &run.character);
        support.stance_force_n = 1e6;
        support.update(&run.world);
        assert!(support.foot_force.iter().all(|&f| f > 0.0), "touching");
        assert_eq!(support.stance, [false, false], "below a 1 MN threshold");
        // Lift the whole character 0.5 m: the next step finds no ground contact.
        let root = run.world.model().body(run.character.body_id(0)).q_offset;
        run.world.state_mut().q[root + 1] += 0.5;
        run.world.step(run.options.dt);
        support.stance_force_n = DEFAULT_STANCE_FORCE_N;
        support.update(&run.world);
        assert_eq!(support.stance, [false, false]);
        assert_eq!(support.foot_force, [0.0, 0.0]);
        assert!(support.hull().is_empty() && support.centroid().is_none());
        assert_eq!(support.com_margin(&run.world), f64::NEG_INFINITY);
    }
}
