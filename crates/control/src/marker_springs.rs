//! Marker springs: force-based control after Zordan & Horst (2003), "Motion capture driven
//! simulations that hit and react" (SCA 2003), where virtual markers on the simulated bodies
//! are pulled by springs toward the same markers on the mocap.
//!
//! Each landmark is a point fixed on one body. By default every body has three: its centre
//! of mass, the far end of its shape along the bone ([`end_point`]), and a point beside the COM
//! off the bone's axis ([`side_point`]); the three fix the body's orientation as well as its
//! place. (The COM alone, with a far end on the hands, feet and head only, leaves every limb
//! free to twist about its own axis, and with no servos nothing damps that: over the corpus the
//! joint RMS was 11° to 113°, against 0.35° to 3.9° with three landmarks per body.) The
//! same point on the reference pose (the ghost, a world posed at the reference) is its target.
//! Each step the landmark at `x` moving at `v` gets
//!
//! `F = w m (k' (x_ref − x) − b' (v − v_ref))`
//!
//! at `x`, capped at `cap_n`: a spring-damper whose gains scale with the body's mass `m`
//! (`k_f = k' m`, `b_f = b' m`), so every body has the same natural frequency `√k'`
//! whatever its size, and `w` the landmark's weight. The damping acts on the velocity
//! **relative to the reference landmark**, not the absolute velocity: on a moving clip an
//! absolute damper brakes the body against the motion it should follow (a 1 m/s walk with the
//! default gains would lag by `b'/k'·1 m/s ≈ 3 cm`). The ghost is only posed, not moved, so
//! `v_ref` is the reference landmark's displacement since the previous step over `dt`; on the
//! first step (no previous position) it is the landmark's own velocity (no damping), like the
//! hand of God's first step.
//!
//! The springs can stand in for joint tracking (for mocap clean-up or retargeting onto another
//! body: [`crate::track::TrackOptions::joint_tracking`] off) or add to it.

use glam::DVec3;
use sim_core::World;

use crate::Character;
use crate::anatomy::Group;
use crate::body_plan::PlannedShape;

/// Landmark weights per body group (dimensionless, 1 = the full spring).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerWeights {
    /// Pelvis, spine, chest.
    pub trunk: f64,
    /// Neck and head.
    pub head: f64,
    /// Clavicles, arms, hands.
    pub arms: f64,
    /// Legs and feet.
    pub legs: f64,
    /// Multiplier of the far-end landmarks on top of their group (0 switches them off).
    pub end: f64,
    /// Multiplier of the side landmarks on top of their group (0 switches them off).
    pub side: f64,
}

impl Default for MarkerWeights {
    /// Every group at 1; the far-end and side landmarks at 0.5 (the body's COM landmark
    /// carries its position, the other two mainly its orientation).
    fn default() -> MarkerWeights {
        MarkerWeights {
            trunk: 1.0,
            head: 1.0,
            arms: 1.0,
            legs: 1.0,
            end: 0.5,
            side: 0.5,
        }
    }
}

impl MarkerWeights {
    /// The weight of `group`.
    pub fn of(&self, group: Group) -> f64 {
        match group {
            Group::Trunk => self.trunk,
            Group::Head => self.head,
            Group::Arms => self.arms,
            Group::Legs => self.legs,
        }
    }
}

/// Parameters of the marker springs, edited live by the viewer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarkerParams {
    /// Spring stiffness per unit mass `k'`, 1/s² (`k_f = k' m`; the square of the natural
    /// frequency of a free body on its spring).
    pub stiffness: f64,
    /// Damping per unit mass `b'`, 1/s (`b_f = b' m`; `2ζ√k'` for damping ratio ζ), on the
    /// velocity relative to the reference landmark.
    pub damping: f64,
    /// Weights per group and of the far-end landmarks.
    pub weights: MarkerWeights,
    /// Largest force on one landmark, N.
    pub cap_n: f64,
}

/// Natural frequency of the default springs, Hz.
pub const DEFAULT_MARKER_HZ: f64 = 10.0;

impl Default for MarkerParams {
    /// A 10 Hz spring, critically damped: `k' = (2π·10)² ≈ 3948 s⁻²`, `b' = 2√k' ≈ 126 s⁻¹`;
    /// gravity alone sags a body on its spring by `g/k' ≈ 2.5 mm`, and a 1 cm error pulls a
    /// 10 kg pelvis with about 400 N. Capped at 2000 N per landmark (a 5 cm error of that
    /// pelvis), so a character that is knocked far off its reference is not yanked back.
    /// The springs are explicit forces: `ω·dt` = 0.063 at 1 kHz. Markers alone (no servos)
    /// want that 1 ms step: at 1/240 s a limp character's light feet on the penalty contact
    /// blow up, with or without the springs (measured on the GAMES-105 idle clip).
    fn default() -> MarkerParams {
        let w = std::f64::consts::TAU * DEFAULT_MARKER_HZ;
        MarkerParams {
            stiffness: w * w,
            damping: 2.0 * w,
            weights: MarkerWeights::default(),
            cap_n: 2000.0,
        }
    }
}

/// The spring-damper force on a landmark of weight `weight` on a body of mass `mass` (kg) at
/// `x` (m, world frame) toward `target` (m), with `relative_velocity` the landmark's velocity
/// minus the target's (m/s): `w m (k' (target − x) − b' relative_velocity)`, capped at
/// `params.cap_n`, N; zero if not finite.
pub fn spring_force(
    params: &MarkerParams,
    mass: f64,
    weight: f64,
    target: DVec3,
    x: DVec3,
    relative_velocity: DVec3,
) -> DVec3 {
    let f = weight * mass * (params.stiffness * (target - x) - params.damping * relative_velocity);
    if !f.is_finite() {
        return DVec3::ZERO;
    }
    f.clamp_length_max(params.cap_n.max(0.0))
}

/// Where a landmark sits on its body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandmarkKind {
    /// The body's centre of mass.
    Com,
    /// The far end of the body's shape, along its long axis.
    End,
    /// A point beside the centre of mass, off the long axis (holds the twist about it).
    Side,
}

/// One landmark: a point fixed on a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmark {
    /// Plan index of the body.
    pub body: usize,
    /// The point in body coordinates, m.
    pub point: DVec3,
    /// COM or far end (chooses the weight).
    pub kind: LandmarkKind,
    /// The body's group (chooses the weight).
    pub group: Group,
    /// The body's mass, kg.
    pub mass: f64,
}

impl Landmark {
    /// The landmark's weight under `weights`.
    pub fn weight(&self, weights: &MarkerWeights) -> f64 {
        let end = match self.kind {
            LandmarkKind::Com => 1.0,
            LandmarkKind::End => weights.end,
            LandmarkKind::Side => weights.side,
        };
        weights.of(self.group) * end
    }
}

/// The point of `shape` farthest out along the direction from the body's joint (its origin)
/// to the shape's centre, body coordinates, m: the fingertips, toes or crown.
pub fn far_end(shape: &PlannedShape) -> DVec3 {
    match *shape {
        PlannedShape::Capsule { a, b, radius } => {
            let (near, far) = if a.length_squared() > b.length_squared() {
                (b, a)
            } else {
                (a, b)
            };
            far + (far - near).try_normalize().unwrap_or(DVec3::ZERO) * radius
        }
        PlannedShape::Box {
            center,
            rotation,
            half_extents,
        } => {
            // The box's support point along the centre direction, restricted to the box's
            // longest-reaching axis so the point lies on a face centre, not a corner.
            let d = center.try_normalize().unwrap_or(DVec3::Y);
            let axes = [
                rotation * DVec3::X * half_extents.x,
                rotation * DVec3::Y * half_extents.y,
                rotation * DVec3::Z * half_extents.z,
            ];
            let best = axes
                .into_iter()
                .max_by(|p, q| p.dot(d).abs().total_cmp(&q.dot(d).abs()))
                .unwrap_or(DVec3::ZERO);
            center + best * best.dot(d).signum()
        }
        PlannedShape::Sphere { center, radius } => {
            center + center.try_normalize().unwrap_or(DVec3::Y) * radius
        }
    }
}

/// The far-end landmark of plan body `b`, body coordinates, m: the shape's [`far_end`], or,
/// where that is within [`MIN_END_M`] of the COM (a shape collapsed onto its joint, as a chest
/// body whose bone has no length), the child joint farthest from the COM, or failing that a
/// point [`MIN_END_M`] above the COM.
pub fn end_point(character: &Character, b: usize) -> DVec3 {
    let body = &character.plan.bodies[b];
    let end = far_end(&body.shape);
    if end.distance(body.com) >= MIN_END_M {
        return end;
    }
    let child = character
        .plan
        .bodies
        .iter()
        .filter(|c| c.parent == Some(b))
        .map(|c| c.joint_in_parent)
        .max_by(|p, q| p.distance(body.com).total_cmp(&q.distance(body.com)));
    match child {
        Some(c) if c.distance(body.com) >= MIN_END_M => c,
        _ => body.com + DVec3::Y * MIN_END_M,
    }
}

/// A point beside `com` (body coordinates, m), perpendicular to the axis from `com` to `end`,
/// at the shape's radius (a box: its half extent along that perpendicular), at least
/// [`MIN_SIDE_M`] out. The twist the point holds has the same natural frequency at any
/// distance (for a capsule the spring's moment and the inertia about the axis both grow with
/// its square), and a point beyond the surface would only lower the body's effective mass
/// there, which an explicit damper feels.
pub fn side_point(shape: &PlannedShape, com: DVec3, end: DVec3) -> DVec3 {
    let axis = (end - com).try_normalize().unwrap_or(DVec3::Y);
    let (perp, r) = match *shape {
        PlannedShape::Capsule { radius, .. } => (axis.any_orthonormal_vector(), radius),
        PlannedShape::Sphere { radius, .. } => (axis.any_orthonormal_vector(), radius),
        PlannedShape::Box {
            rotation,
            half_extents,
            ..
        } => {
            // The box axis most across the long axis, and the box's reach along it.
            let axes = [
                rotation * DVec3::X * half_extents.x,
                rotation * DVec3::Y * half_extents.y,
                rotation * DVec3::Z * half_extents.z,
            ];
            let across = axes
                .into_iter()
                .map(|a| a - axis * a.dot(axis))
                .max_by(|p, q| p.length_squared().total_cmp(&q.length_squared()))
                .unwrap_or(DVec3::ZERO);
            match across.try_normalize() {
                Some(d) => (d, across.length()),
                None => (axis.any_orthonormal_vector(), 0.0),
            }
        }
    };
    com + perp * r.max(MIN_SIDE_M)
}

/// Side landmarks sit at least this far from the COM, m.
pub const MIN_SIDE_M: f64 = 0.01;

/// Far-end landmarks sit at least this far from the COM, m.
pub const MIN_END_M: f64 = 0.03;

/// The default landmarks of `character`: per body its COM, its [`end_point`] and a
/// [`side_point`], in plan order.
pub fn default_landmarks(character: &Character) -> Vec<Landmark> {
    let mut out = Vec::with_capacity(3 * character.body_count());
    for (b, body) in character.plan.bodies.iter().enumerate() {
        let group = body.part.group();
        out.push(Landmark {
            body: b,
            point: body.com,
            kind: LandmarkKind::Com,
            group,
            mass: body.mass,
        });
        let end = end_point(character, b);
        out.push(Landmark {
            body: b,
            point: end,
            kind: LandmarkKind::End,
            group,
            mass: body.mass,
        });
        out.push(Landmark {
            body: b,
            point: side_point(&body.shape, body.com, end),
            kind: LandmarkKind::Side,
            group,
            mass: body.mass,
        });
    }
    out
}

/// The marker springs' landmarks and state across steps (sized once;
/// [`MarkerSprings::apply`] allocates nothing).
#[derive(Clone, Debug)]
pub struct MarkerSprings {
    landmarks: Vec<Landmark>,
    /// One per landmark, world frame, N.
    forces: Vec<DVec3>,
    /// One per landmark, world frame, m.
    targets: Vec<DVec3>,
    /// Sum of the landmark force magnitudes in the last step, N.
    pub total_n: f64,
    has_previous: bool,
}

impl MarkerSprings {
    /// Springs on the default landmarks of `character` ([`default_landmarks`]).
    pub fn new(character: &Character) -> MarkerSprings {
        MarkerSprings::with_landmarks(default_landmarks(character))
    }

    /// Springs on the given landmarks (a landmark on a body the character does not have gets
    /// no force).
    pub fn with_landmarks(landmarks: Vec<Landmark>) -> MarkerSprings {
        let n = landmarks.len();
        MarkerSprings {
            landmarks,
            forces: vec![DVec3::ZERO; n],
            targets: vec![DVec3::ZERO; n],
            total_n: 0.0,
            has_previous: false,
        }
    }

    /// The landmarks.
    pub fn landmarks(&self) -> &[Landmark] {
        &self.landmarks
    }

    /// The force added at each landmark in the last step (one per landmark, in order), world
    /// frame, N.
    pub fn forces(&self) -> &[DVec3] {
        &self.forces
    }

    /// Each landmark's target on the reference in the last step (one per landmark), world
    /// frame, m.
    pub fn targets(&self) -> &[DVec3] {
        &self.targets
    }

    /// Applies this step's spring forces on `character`'s bodies in `world`, toward the same
    /// landmarks on `reference` (a world of the same model posed at the reference). `dynamic`
    /// (one per body; missing entries count as true) skips bodies played kinematically; `dt`
    /// is the step, s (for the reference landmarks' velocity).
    pub fn apply(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &MarkerParams,
        dynamic: &[bool],
        dt: f64,
    ) {
        self.total_n = 0.0;
        for (i, l) in self.landmarks.iter().enumerate() {
            self.forces[i] = DVec3::ZERO;
            if l.body >= character.body_count() {
                continue;
            }
            let id = character.body_id(l.body);
            let target = reference.world_from_body(id).transform_point(l.point);
            let previous = self.targets[i];
            self.targets[i] = target;
            if !dynamic.get(l.body).copied().unwrap_or(true) {
                continue;
            }
            let x = world.world_from_body(id).transform_point(l.point);
            let v = world.point_velocity(id, x);
            let v_ref = if self.has_previous && dt > 0.0 {
                (target - previous) / dt
            } else {
                v
            };
            let f = spring_force(
                params,
                l.mass,
                l.weight(&params.weights),
                target,
                x,
                v - v_ref,
            );
            // Finite by `spring_force`; the point is finite in a finite world.
            if world.apply_force(id, x, f).is_ok() {
                self.forces[i] = f;
                self.total_n += f.length();
            }
        }
        self.has_previous = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::Part;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions};

    #[test]
    fn the_force_is_a_mass_scaled_spring_toward_the_target_with_relative_damping() {
        let p = MarkerParams::default();
        // 1 cm below the target on a 2 kg body: up, k' m 0.01.
        let f = spring_force(
            &p,
            2.0,
            1.0,
            DVec3::Y,
            DVec3::new(0.0, 0.99, 0.0),
            DVec3::ZERO,
        );
        assert!(
            (f - DVec3::new(0.0, 2.0 * p.stiffness * 0.01, 0.0)).length() < 1e-9,
            "{f}"
        );
        // Twice the mass, twice the force.
        let g = spring_force(
            &p,
            4.0,
            1.0,
            DVec3::Y,
            DVec3::new(0.0, 0.99, 0.0),
            DVec3::ZERO,
        );
        assert!((g - 2.0 * f).length() < 1e-9, "{g}");
        // On target, moving at 0.1 m/s relative to it: damped against the relative motion.
        let d = spring_force(
            &p,
            2.0,
            1.0,
            DVec3::ZERO,
            DVec3::ZERO,
            DVec3::new(0.1, 0.0, 0.0),
        );
        assert!(
            (d - DVec3::new(-2.0 * p.damping * 0.1, 0.0, 0.0)).length() < 1e-9,
            "{d}"
        );
        // The weight scales it; a zero weight switches the landmark off.
        let h = spring_force(
            &p,
            2.0,
            0.5,
            DVec3::Y,
            DVec3::new(0.0, 0.99, 0.0),
            DVec3::ZERO,
        );
        assert!((h - 0.5 * f).length() < 1e-9, "{h}");
        let off = spring_force(&p, 2.0, 0.0, DVec3::Y, DVec3::ZERO, DVec3::X);
        assert_eq!(off, DVec3::ZERO);
        // 1 m off on a 10 kg body asks for ~39 kN: capped at cap_n, same direction.
        let c = spring_force(&p, 10.0, 1.0, DVec3::Z, DVec3::ZERO, DVec3::ZERO);
        assert!(
            (c.length() - p.cap_n).abs() < 1e-9 && c.z > 0.0 && c.x == 0.0,
            "{c}"
        );
        // Non-finite input gives no force.
        let n = spring_force(&p, 2.0, 1.0, DVec3::NAN, DVec3::ZERO, DVec3::ZERO);
        assert_eq!(n, DVec3::ZERO);
    }

    #[test]
    fn weights_come_from_the_group_and_the_end_multiplier() {
        let w = MarkerWeights {
            arms: 0.25,
            end: 0.5,
            ..MarkerWeights::default()
        };
        let mut l = Landmark {
            body: 0,
            point: DVec3::ZERO,
            kind: LandmarkKind::Com,
            group: Group::Arms,
            mass: 1.0,
        };
        assert_eq!(l.weight(&w), 0.25);
        l.kind = LandmarkKind::End;
        assert_eq!(l.weight(&w), 0.125);
        l.group = Group::Legs;
        assert_eq!(l.weight(&w), 0.5);
    }

    #[test]
    fn far_ends_are_the_shape_points_farthest_from_the_joint() {
        let capsule = PlannedShape::Capsule {
            a: DVec3::ZERO,
            b: DVec3::new(0.0, -0.2, 0.0),
            radius: 0.05,
        };
        assert!((far_end(&capsule) - DVec3::new(0.0, -0.25, 0.0)).length() < 1e-12);
        let foot = PlannedShape::Box {
            center: DVec3::new(0.0, -0.05, 0.1),
            rotation: glam::DQuat::IDENTITY,
            half_extents: DVec3::new(0.05, 0.03, 0.12),
        };
        assert!((far_end(&foot) - DVec3::new(0.0, -0.05, 0.22)).length() < 1e-12);
        let head = PlannedShape::Sphere {
            center: DVec3::new(0.0, 0.1, 0.0),
            radius: 0.1,
        };
        assert!((far_end(&head) - DVec3::new(0.0, 0.2, 0.0)).length() < 1e-12);
    }

    #[test]
    fn default_landmarks_are_a_com_an_end_and_a_side_point_per_body_spread_apart() {
        let run = idle_run(TrackOptions::default());
        let c = &run.character;
        let l = default_landmarks(c);
        assert_eq!(l.len(), 3 * c.body_count());
        for (b, body) in c.plan.bodies.iter().enumerate() {
            let mine: Vec<&Landmark> = l.iter().filter(|l| l.body == b).collect();
            let kinds: Vec<LandmarkKind> = mine.iter().map(|l| l.kind).collect();
            assert_eq!(
                kinds,
                [LandmarkKind::Com, LandmarkKind::End, LandmarkKind::Side]
            );
            let (com, end, side) = (mine[0].point, mine[1].point, mine[2].point);
            assert_eq!(com, body.com);
            // Three points that are not on one line: they hold the orientation.
            let area = (end - com).cross(side - com).length();
            assert!(
                end.distance(com) >= MIN_END_M - 1e-12 && area > 1e-4,
                "{} {:?}: {com} {end} {side}",
                body.name,
                body.part
            );
        }
        // A hand's far end is beyond its COM, away from the wrist.
        let hand = c
            .body_with_part(Part::Hand(crate::anatomy::Side::Left))
            .expect("a hand");
        let end = end_point(c, hand);
        assert!(end.length() > c.plan.bodies[hand].com.length(), "{end}");
    }

    #[test]
    fn a_shape_collapsed_onto_its_joint_takes_its_far_end_from_a_child_joint() {
        // The CMU cgspeed chest body has a zero-length bone: its capsule is a point at the
        // joint, and its far end was its COM, which left the chest free to turn (over 100°).
        let mut run = idle_run(TrackOptions::default());
        let chest = run.character.body_with_part(Part::Chest).expect("a chest");
        let body = &mut run.character.plan.bodies[chest];
        body.shape = PlannedShape::Capsule {
            a: DVec3::ZERO,
            b: DVec3::ZERO,
            radius: 0.07,
        };
        body.com = DVec3::ZERO;
        let end = end_point(&run.character, chest);
        let children: Vec<DVec3> = run
            .character
            .plan
            .bodies
            .iter()
            .filter(|c| c.parent == Some(chest))
            .map(|c| c.joint_in_parent)
            .collect();
        assert!(!children.is_empty());
        assert!(
            children.contains(&end) && end.length() >= MIN_END_M,
            "{end}"
        );
    }

    #[test]
    fn a_landmark_on_a_body_the_character_lacks_gets_no_force() {
        let mut run = idle_run(TrackOptions::default());
        let ghost = run.ghost().clone();
        let missing = Landmark {
            body: run.character.body_count(),
            point: DVec3::ZERO,
            kind: LandmarkKind::Com,
            group: Group::Trunk,
            mass: 1.0,
        };
        let mut springs = MarkerSprings::with_landmarks(vec![missing]);
        springs.apply(
            &mut run.world,
            &ghost,
            &run.character,
            &MarkerParams::default(),
            &[],
            1e-3,
        );
        assert_eq!(
            (springs.forces(), springs.total_n),
            (&[DVec3::ZERO][..], 0.0)
        );
    }

    #[test]
    fn springs_pull_displaced_bodies_back_and_record_each_force() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        run.step();
        let ghost = run.ghost().clone();
        let mut springs = MarkerSprings::new(&run.character);
        // On the reference: tiny forces (the state has just left it by one step).
        springs.apply(
            &mut run.world.clone(),
            &ghost,
            &run.character,
            &MarkerParams::default(),
            &[],
            1e-3,
        );
        let on_target = springs.total_n;
        // Lift the whole character 3 cm: every landmark is pulled down.
        let mut q = run.world.state().q.clone();
        let root = run.world.model().body(run.character.body_id(0)).q_offset;
        q[root + 1] += 0.03;
        let mut lifted = run.world.clone();
        lifted.set_q(&q).expect("same model");
        springs.apply(
            &mut lifted,
            &ghost,
            &run.character,
            &MarkerParams::default(),
            &[],
            1e-3,
        );
        assert!(
            springs.forces().iter().all(|f| f.y < 0.0),
            "{:?}",
            springs.forces
        );
        let sum: f64 = springs.forces().iter().map(|f| f.length()).sum();
        assert!((springs.total_n - sum).abs() < 1e-9);
        assert!(
            springs.total_n > 10.0 * on_target.max(1.0),
            "{} vs {on_target}",
            springs.total_n
        );
        // A kinematic body gets none.
        let mut dynamic = vec![true; run.character.body_count()];
        dynamic[0] = false;
        springs.apply(
            &mut lifted,
            &ghost,
            &run.character,
            &MarkerParams::default(),
            &dynamic,
            1e-3,
        );
        for (l, f) in springs.landmarks().iter().zip(springs.forces()) {
            assert!(
                if l.body == 0 {
                    *f == DVec3::ZERO
                } else {
                    f.y < 0.0
                },
                "{l:?}: {f}"
            );
        }
    }
}
