//! Foot glue: a stance foot is held at the ground point where its stance began by a stiff
//! spring-damper, so it neither slides nor tips off while a controller learns to stand.
//!
//! The anchor `a` is the foot's centre of pressure at touchdown ([`crate::support`]), fixed in
//! the world and in the foot (the point `p` it lands on). Each step the foot gets
//!
//! `F = k (a − p) − b ṗ`
//!
//! at `p`, with the reaction `−F` taken by the world (the ground). The glue lets go of a foot
//! when its reference foot rises more than `release_height_m` above the lowest that reference
//! foot ever is (the mocap lifts it), when the COM leaves the support polygon by more than
//! `com_margin_m` (holding the feet would only make the character pivot about them), or when
//! `|F|` exceeds `cap_n`; a released foot is glued again at its next touchdown.

use glam::DVec3;
use sim_core::World;

use crate::Character;
use crate::support::Support;
use crate::track::body_lowest;

/// Parameters of the foot glue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlueParams {
    /// Spring stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Spring damping, N·s/m.
    pub damping_ns_per_m: f64,
    /// A glue force above this releases the foot, N.
    pub cap_n: f64,
    /// The reference foot this far above its lowest point releases the foot, m.
    pub release_height_m: f64,
    /// The COM this far outside the support polygon releases both feet, m.
    pub com_margin_m: f64,
}

impl Default for GlueParams {
    /// 20 kN/m (a 1 cm slip is held with 200 N) and 400 N·s/m, stable at a 1 ms step for a
    /// foot of about 1 kg (`b·dt/m = 0.4`, `k·dt²/m = 0.02`); released above 400 N, a 3 cm
    /// rise of the reference foot or a COM 5 cm outside the support polygon.
    fn default() -> GlueParams {
        GlueParams {
            stiffness_n_per_m: 2.0e4,
            damping_ns_per_m: 400.0,
            cap_n: 400.0,
            release_height_m: 0.03,
            com_margin_m: 0.05,
        }
    }
}

/// The glue force `k (a − p) − b ṗ` on a foot point `p` (m) moving at `p_dot` (m/s) toward its
/// anchor `a` (m), N, or `None` when it exceeds `params.cap_n` (or is not finite).
pub fn glue_force(params: &GlueParams, anchor: DVec3, p: DVec3, p_dot: DVec3) -> Option<DVec3> {
    let f = params.stiffness_n_per_m * (anchor - p) - params.damping_ns_per_m * p_dot;
    (f.length() <= params.cap_n).then_some(f)
}

/// One glued foot: the anchor in the world and the same point in foot coordinates, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// The ground point, world frame, m.
    pub world: DVec3,
    /// The point on the foot, foot frame, m.
    pub foot: DVec3,
}

/// The foot glue's state across steps (sized once; [`FootGlue::apply`] allocates nothing).
#[derive(Clone, Debug)]
pub struct FootGlue {
    /// Stance and support polygon of the last step.
    pub support: Support,
    /// Per foot (left, right): the anchor while glued.
    pub anchor: [Option<Anchor>; 2],
    /// Per foot: the glue force on the foot in the last step, world frame, N.
    pub force: [DVec3; 2],
    /// Per foot: the lowest height of the reference foot over the clip, m.
    pub reference_floor: [f64; 2],
    was_stance: [bool; 2],
}

impl FootGlue {
    /// Foot glue for `character` in worlds of `world`'s model; `reference_floor` is the lowest
    /// height of each reference foot (left, right) over the clip, m.
    pub fn new(world: &World, character: &Character, reference_floor: [f64; 2]) -> FootGlue {
        FootGlue {
            support: Support::new(world, character),
            anchor: [None; 2],
            force: [DVec3::ZERO; 2],
            reference_floor,
            was_stance: [false; 2],
        }
    }

    /// Updates stance from the last step's contacts, glues, holds or releases each foot, and
    /// applies the glue forces to `world` for the next step. `reference` is a world posed at
    /// the reference.
    pub fn apply(&mut self, world: &mut World, reference: &World, params: &GlueParams) {
        self.support.update(world);
        let com_out = self.support.com_margin(world) < -params.com_margin_m;
        for side in 0..2 {
            self.force[side] = DVec3::ZERO;
            let Some(foot) = self.support.feet[side] else {
                continue;
            };
            let stance = self.support.stance[side];
            let touchdown = stance && !self.was_stance[side];
            self.was_stance[side] = stance;
            let lifted =
                body_lowest(reference, foot) - self.reference_floor[side] > params.release_height_m;
            if lifted || com_out {
                self.anchor[side] = None;
                continue;
            }
            let world_from_foot = world.world_from_body(foot);
            if self.anchor[side].is_none() && touchdown {
                let a = self.support.foot_cop[side];
                self.anchor[side] = Some(Anchor {
                    world: a,
                    foot: world_from_foot.inverse().transform_point(a),
                });
            }
            let Some(anchor) = self.anchor[side] else {
                continue;
            };
            let p = world_from_foot.transform_point(anchor.foot);
            let p_dot = world.point_velocity(foot, p);
            match glue_force(params, anchor.world, p, p_dot) {
                Some(f) if world.apply_force(foot, p, f).is_ok() => self.force[side] = f,
                _ => self.anchor[side] = None,
            }
        }
    }

    /// Sum of the glue force magnitudes of the last step, N.
    pub fn force_magnitude(&self) -> f64 {
        self.force.iter().map(|f| f.length()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions};

    #[test]
    fn the_glue_force_is_a_spring_damper_toward_the_anchor_released_above_the_cap() {
        let p = GlueParams::default();
        let f = glue_force(&p, DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0), DVec3::ZERO);
        assert_eq!(f, Some(DVec3::new(-0.01 * p.stiffness_n_per_m, 0.0, 0.0)));
        let f = glue_force(&p, DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, 0.5));
        assert_eq!(f, Some(DVec3::new(0.0, 0.0, -0.5 * p.damping_ns_per_m)));
        // 3 cm asks for 600 N > 400 N.
        assert_eq!(
            glue_force(&p, DVec3::ZERO, DVec3::new(0.0, 0.03, 0.0), DVec3::ZERO),
            None
        );
        assert_eq!(glue_force(&p, DVec3::ZERO, DVec3::NAN, DVec3::ZERO), None);
    }

    #[test]
    fn standing_feet_are_glued_at_touchdown_and_released_when_the_reference_lifts() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        let floor = [0.0; 2];
        let mut glue = FootGlue::new(&run.world, &run.character, floor);
        let params = GlueParams::default();
        for _ in 0..50 {
            run.step();
            let ghost = run.ghost().clone();
            glue.apply(&mut run.world, &ghost, &params);
        }
        for side in 0..2 {
            let a = glue.anchor[side].expect("both idle feet glued");
            assert!(a.world.y.abs() < 0.02, "on the ground: {a:?}");
            assert!(glue.force[side].length() < params.cap_n);
        }
        // A reference foot far above its floor lets go.
        glue.reference_floor = [-1.0, 0.0];
        let ghost = run.ghost().clone();
        glue.apply(&mut run.world, &ghost, &params);
        assert!(glue.anchor[0].is_none() && glue.force[0] == DVec3::ZERO);
        assert!(glue.anchor[1].is_some());
        // Back on its floor, it is not glued again until a new touchdown.
        glue.reference_floor = [0.0, 0.0];
        glue.apply(&mut run.world, &ghost, &params);
        assert!(glue.anchor[0].is_none());
    }

    #[test]
    fn a_com_outside_the_support_polygon_or_a_tiny_cap_glues_nothing() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        // A negative margin asks for the COM a metre inside the polygon: it is always "out".
        let out = GlueParams {
            com_margin_m: -1.0,
            ..GlueParams::default()
        };
        let weak = GlueParams {
            cap_n: 0.0,
            ..GlueParams::default()
        };
        let mut a = FootGlue::new(&run.world, &run.character, [0.0; 2]);
        let mut b = a.clone();
        for _ in 0..50 {
            run.step();
            let ghost = run.ghost().clone();
            a.apply(&mut run.world.clone(), &ghost, &out);
            b.apply(&mut run.world.clone(), &ghost, &weak);
            assert!(a.anchor.iter().all(Option::is_none) && a.force_magnitude() == 0.0);
            // Glued at touchdown, then let go in the same step: the force is over the cap.
            assert!(b.anchor.iter().all(Option::is_none) && b.force_magnitude() == 0.0);
        }
        assert!(
            a.support.stance.iter().all(|&s| s),
            "the feet were in stance"
        );
    }
}
