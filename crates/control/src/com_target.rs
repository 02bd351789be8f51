//! The desired centre of mass from the mocap, normalised between the feet.
//!
//! A mocap character and its simulation never stand on quite the same feet, so the reference
//! COM is not copied in world coordinates: it is expressed relative to the reference feet and
//! re-applied between the simulated feet. On the ground (`(x, z)`, Y up), with `L`, `R` the
//! left and right foot points, `D = |R − L|`, `u = (R − L)/D` and `w = perp(u)` (`u` turned
//! counter-clockwise in the `(x, z)` plane), a ground point `c` has the normalised coordinates
//!
//! `s = (c − L)·u / D` (0 at the left foot, 1 at the right), `p = (c − L)·w / D`,
//!
//! and `c = L + D (s u + p w)` maps them back. The height is the reference COM's. Feet closer
//! than [`MIN_FOOT_DISTANCE_M`] give no frame (the line between them is undefined).
//!
//! The desired COM keeps `s` (the share of the way from one foot to the other) but takes the
//! offset across the foot line in metres, `D_ref p`: normalised by a foot distance that shrinks
//! to a few centimetres as a walker's feet pass each other, `p` would blow a 10 cm lean up into
//! half a metre between the simulated feet. While either pair of feet is closer than
//! [`STABLE_FOOT_DISTANCE_M`] the reference COM keeps its offset from the feet's midpoint
//! instead.

use glam::{DVec2, DVec3};
use sim_core::World;

use crate::Character;
use crate::support::{foot_bodies, ground_point};

/// Feet closer than this (horizontally) define no normalised frame, m.
pub const MIN_FOOT_DISTANCE_M: f64 = 0.01;

/// Feet closer than this map the desired COM by its offset from their midpoint, m.
pub const STABLE_FOOT_DISTANCE_M: f64 = 0.1;

/// The horizontal frame of a pair of feet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeetFrame {
    /// Left foot point, ground `(x, z)`, m.
    pub left: DVec2,
    /// Right foot point, ground `(x, z)`, m.
    pub right: DVec2,
}

impl FeetFrame {
    /// The unit direction left → right, its counter-clockwise perpendicular, and the foot
    /// distance (m); `None` when the feet are closer than [`MIN_FOOT_DISTANCE_M`].
    fn axes(&self) -> Option<(DVec2, DVec2, f64)> {
        let d = self.right - self.left;
        let len = d.length();
        (len >= MIN_FOOT_DISTANCE_M && len.is_finite()).then(|| {
            let u = d / len;
            (u, u.perp(), len)
        })
    }

    /// Normalised coordinates `(s, p)` of the ground point `c` (dimensionless; see the module
    /// docs), `None` when the feet are too close.
    pub fn normalize(&self, c: DVec2) -> Option<DVec2> {
        let (u, w, len) = self.axes()?;
        let r = c - self.left;
        Some(DVec2::new(r.dot(u), r.dot(w)) / len)
    }

    /// The ground point `c` of the frame `from` carried into this frame (see the module
    /// docs): the same share `s` of the way between the feet, the same offset across their
    /// line in metres, or the same offset from their midpoint when either pair of feet is
    /// closer than [`STABLE_FOOT_DISTANCE_M`].
    pub fn carry(&self, from: &FeetFrame, c: DVec2) -> DVec2 {
        let mid = |f: &FeetFrame| 0.5 * (f.left + f.right);
        match (from.axes(), self.axes()) {
            (Some((u0, w0, d0)), Some((u1, w1, d1)))
                if d0 >= STABLE_FOOT_DISTANCE_M && d1 >= STABLE_FOOT_DISTANCE_M =>
            {
                let r = c - from.left;
                self.left + (r.dot(u0) / d0) * d1 * u1 + r.dot(w0) * w1
            }
            _ => mid(self) + (c - mid(from)),
        }
    }

    /// The ground point with normalised coordinates `sp`, m; the feet's midpoint when the feet
    /// are too close.
    pub fn denormalize(&self, sp: DVec2) -> DVec2 {
        match self.axes() {
            Some((u, w, len)) => self.left + len * (sp.x * u + sp.y * w),
            None => 0.5 * (self.left + self.right),
        }
    }
}

/// The feet frame of `character` in `world`, from each foot's centre of mass; `None` without
/// two feet.
pub fn feet_frame(world: &World, character: &Character) -> Option<FeetFrame> {
    let [Some(l), Some(r)] = foot_bodies(character) else {
        return None;
    };
    let point = |b: usize| {
        let com = character.plan.bodies[b].com;
        ground_point(
            world
                .world_from_body(character.body_id(b))
                .transform_point(com),
        )
    };
    Some(FeetFrame {
        left: point(l),
        right: point(r),
    })
}

/// Time constant of the low-pass filter on the desired COM's rate, s.
pub const RATE_TIME_CONSTANT_S: f64 = 0.05;

/// The rate of the desired COM, s⁻¹·m: a finite difference low-pass filtered over
/// [`RATE_TIME_CONSTANT_S`]. The desired COM moves with the feet's contacts, which flicker by a
/// millimetre from one step to the next; unfiltered, that is a metre per second of rate and a
/// damping force of hundreds of newtons that means nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TargetRate {
    previous: Option<DVec3>,
    rate: DVec3,
}

impl TargetRate {
    /// Feeds this step's desired COM (m) after a step of `dt` (s); returns the filtered rate,
    /// m/s. The first call returns `initial` (and starts the filter there).
    pub fn update(&mut self, desired: DVec3, dt: f64, initial: DVec3) -> DVec3 {
        match self.previous {
            Some(p) if dt > 0.0 => {
                let raw = (desired - p) / dt;
                let a = (dt / RATE_TIME_CONSTANT_S).min(1.0);
                self.rate += a * (raw - self.rate);
            }
            Some(_) => {}
            None => self.rate = initial,
        }
        self.previous = Some(desired);
        if !self.rate.is_finite() {
            self.rate = DVec3::ZERO;
        }
        self.rate
    }
}

/// The desired COM of one step and the comparison between the mocap and the simulation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComTarget {
    /// Normalised `(s, p)` of the reference COM between the reference feet (the estimate from
    /// the mocap); `None` when the reference has no feet frame.
    pub reference: Option<DVec2>,
    /// Normalised `(s, p)` of the simulated COM between the simulated feet.
    pub simulated: Option<DVec2>,
    /// The desired COM, world frame, m: the reference COM carried from the reference feet to
    /// the simulated feet ([`FeetFrame::carry`]), at the reference COM's height (the reference
    /// COM itself when either frame is missing).
    pub desired: DVec3,
    /// The reference COM, world frame, m.
    pub reference_com: DVec3,
}

impl ComTarget {
    /// Computes the target from `reference` (a world posed at the reference) and `world` (the
    /// simulation), both holding `character`.
    pub fn compute(reference: &World, world: &World, character: &Character) -> ComTarget {
        let bodies = character.bodies();
        let ref_com = bodies.com(reference);
        let ref_frame = feet_frame(reference, character);
        let sim_frame = feet_frame(world, character);
        let ref_sp = ref_frame.and_then(|f| f.normalize(ground_point(ref_com)));
        let sim_sp = sim_frame.and_then(|f| f.normalize(ground_point(bodies.com(world))));
        let desired = match (ref_frame, sim_frame) {
            (Some(from), Some(to)) => {
                let g = to.carry(&from, ground_point(ref_com));
                DVec3::new(g.x, ref_com.y, g.y)
            }
            _ => ref_com,
        };
        ComTarget {
            reference: ref_sp,
            simulated: sim_sp,
            desired,
            reference_com: ref_com,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat2;

    const EPS: f64 = 1e-12;

    #[test]
    fn midpoint_is_half_way_and_points_over_a_foot_are_zero_or_one() {
        let f = FeetFrame {
            left: DVec2::new(0.1, 0.0),
            right: DVec2::new(-0.1, 0.0),
        };
        let mid = f.normalize(DVec2::ZERO).expect("frame");
        assert!((mid - DVec2::new(0.5, 0.0)).length() < EPS, "{mid}");
        assert!((f.normalize(f.left).expect("frame") - DVec2::ZERO).length() < EPS);
        assert!((f.normalize(f.right).expect("frame") - DVec2::X).length() < EPS);
        // 5 cm in front of the midpoint with feet 20 cm apart: p = ±0.25.
        let front = f.normalize(DVec2::new(0.0, 0.05)).expect("frame");
        assert!(
            (front.x - 0.5).abs() < EPS && (front.y.abs() - 0.25).abs() < EPS,
            "{front}"
        );
        // Beyond the right foot: s > 1.
        assert!(f.normalize(DVec2::new(-0.2, 0.0)).expect("frame").x > 1.0);
    }

    #[test]
    fn reapplying_on_moved_feet_is_consistent_with_the_rigid_motion() {
        let f = FeetFrame {
            left: DVec2::new(0.12, 0.03),
            right: DVec2::new(-0.09, -0.02),
        };
        let c = DVec2::new(0.04, 0.07);
        let sp = f.normalize(c).expect("frame");
        assert!((f.denormalize(sp) - c).length() < EPS, "round trip");
        // Rotate by 0.8 rad, scale by 1.5 and translate: the point moves with the feet.
        let m = DMat2::from_angle(0.8) * 1.5;
        let t = DVec2::new(2.0, -1.0);
        let g = FeetFrame {
            left: m * f.left + t,
            right: m * f.right + t,
        };
        assert!((g.denormalize(sp) - (m * c + t)).length() < 1e-12);
        assert!((g.normalize(m * c + t).expect("frame") - sp).length() < 1e-12);
    }

    #[test]
    fn coincident_feet_give_no_frame_and_their_midpoint() {
        let f = FeetFrame {
            left: DVec2::new(1.0, 1.0),
            right: DVec2::new(1.0, 1.0 + 0.5 * MIN_FOOT_DISTANCE_M),
        };
        assert_eq!(f.normalize(DVec2::ZERO), None);
        assert!((f.denormalize(DVec2::new(0.3, 0.2)) - DVec2::new(1.0, 1.0025)).length() < EPS);
    }

    #[test]
    fn a_symmetric_standing_pose_has_its_com_half_way_between_the_feet() {
        use crate::CharacterParams;
        use crate::character::tests::test_skeleton;
        let s = test_skeleton();
        let (model, ch) = Character::standalone(&s, &CharacterParams::default()).expect("builds");
        let mut world = World::new(model);
        let clip = mocap::Clip::rest(&s, 1, 0.1);
        ch.set_frame(&mut world, &clip.rotations, &clip.translations);
        let target = ComTarget::compute(&world, &world, &ch);
        let sp = target.reference.expect("two feet");
        assert!((sp.x - 0.5).abs() < 1e-9, "{sp}");
        assert_eq!(target.reference, target.simulated);
        assert!((target.desired - world.com()).length() < 1e-9);
        // The left foot of the plan is at +x (the skeleton's left): the frame's s axis runs −x.
        let frame = feet_frame(&world, &ch).expect("feet");
        assert!(frame.left.x > 0.05 && frame.right.x < -0.05, "{frame:?}");
    }
}
