//! Foot glue: a stance foot is held where it landed by stiff spring-dampers at the corners of
//! its sole, so it neither slides nor tips off its edge while a controller learns to stand.
//!
//! When a foot is in stance and not glued, each sole corner `p_i` is anchored at its current
//! world position `a_i` (the "ankle spring" of the issue: several points hold the orientation
//! as well as the position; a foot whose shape is not a box gets one point at its centre of
//! pressure, a pivot). Each step every corner gets
//!
//! `F_i = k (a_i − p_i) − b ṗ_i`
//!
//! at `p_i`, less the mean of the corners' vertical components (so the glue holds the sole in
//! place and flat but carries no weight, which is the ground contact's job), with the reaction
//! taken by the world (the ground). The glue lets go of a foot
//! when its reference ankle rises more than `release_height_m` above where it is when that
//! foot stands flat (the mocap lifts it), when the COM is farther than `lost_m` from where it
//! should be (holding the feet would only make a falling character pivot about them), or when
//! the net glue force exceeds `cap_n` (the foot slips, and is glued again where it is on the
//! next step, like static friction). A corner the reference lifts more than
//! `corner_release_m` (a heel raised while the toes stay down) is let go, and anchored again
//! where it is when the reference puts it back.

use glam::DVec3;
use sim_core::{ShapeKind, World};

use crate::Character;
use crate::com_target::ComTarget;
use crate::support::Support;

/// Parameters of the foot glue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlueParams {
    /// Spring stiffness per sole corner, N/m.
    pub stiffness_n_per_m: f64,
    /// Spring damping per sole corner, N·s/m.
    pub damping_ns_per_m: f64,
    /// A net glue force above this releases the foot, N.
    pub cap_n: f64,
    /// The reference foot this far above its lowest point releases the foot, m.
    pub release_height_m: f64,
    /// The COM this far (horizontally) from the desired COM releases both feet, m.
    pub lost_m: f64,
    /// A sole corner the reference lifts this far above the foot's flat-stance sole is let
    /// go, m.
    pub corner_release_m: f64,
}

impl Default for GlueParams {
    /// 20 kN/m and 150 N·s/m per corner, four corners: a 1 cm slip is held with 800 N, and a
    /// foot of about 1 kg stays stable at a 1 ms step (`4 b·dt/m = 0.6`, `4 k·dt²/m = 0.08`);
    /// released above 800 N, a 3 cm rise of the reference foot, or a COM 25 cm off its target;
    /// a corner the reference raises 1.5 cm is let go.
    fn default() -> GlueParams {
        GlueParams {
            stiffness_n_per_m: 2.0e4,
            damping_ns_per_m: 150.0,
            cap_n: 800.0,
            release_height_m: 0.03,
            lost_m: 0.25,
            corner_release_m: 0.015,
        }
    }
}

/// The spring-damper force `k (a − p) − b ṗ` on a foot point `p` (m) moving at `p_dot` (m/s)
/// toward its anchor `a` (m), N.
pub fn glue_force(params: &GlueParams, anchor: DVec3, p: DVec3, p_dot: DVec3) -> DVec3 {
    params.stiffness_n_per_m * (anchor - p) - params.damping_ns_per_m * p_dot
}

/// Most anchor points per foot.
pub const MAX_POINTS: usize = 4;

/// One glued foot: its anchor points in the world and the same points in foot coordinates, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// The anchored points, world frame, m (the first `len`).
    pub world: [DVec3; MAX_POINTS],
    /// The same points on the foot, foot frame, m.
    pub foot: [DVec3; MAX_POINTS],
    /// How many points are used.
    pub len: usize,
    /// Which points hold (a point the reference lifts is let go).
    pub active: [bool; MAX_POINTS],
}

/// The foot glue's state across steps (sized once; [`FootGlue::apply`] allocates nothing).
#[derive(Clone, Debug)]
pub struct FootGlue {
    /// Stance and support polygon of the last step.
    pub support: Support,
    /// Per foot (left, right): the anchor while glued.
    pub anchor: [Option<Anchor>; 2],
    /// Per foot: the net glue force on the foot in the last step, world frame, N.
    pub force: [DVec3; 2],
    /// Per foot: the net glue torque about the foot's origin in the last step, N·m.
    pub torque: [DVec3; 2],
    /// Per foot: the height of the reference ankle (the foot's joint) when the foot stands
    /// flat, m.
    pub reference_floor: [f64; 2],
    /// Per foot: the height of the reference sole when the foot stands flat, m (0 by
    /// default: the reference is grounded with its flat soles at y = 0).
    pub sole_floor: [f64; 2],
    /// Per foot: the sole corners, foot frame (empty: anchor the centre of pressure).
    sole: [Vec<DVec3>; 2],
}

impl FootGlue {
    /// Foot glue for `character` in worlds of `world`'s model; `reference_floor` is the height
    /// of each reference ankle (left, right) when its foot stands flat, m.
    pub fn new(world: &World, character: &Character, reference_floor: [f64; 2]) -> FootGlue {
        let support = Support::new(world, character);
        let sole = support.feet.map(|foot| {
            let Some(foot) = foot else {
                return Vec::new();
            };
            let shape = world
                .model()
                .shapes()
                .iter()
                .find(|s| s.body == foot && matches!(s.kind, ShapeKind::Box { .. }));
            match shape {
                Some(s) => {
                    let ShapeKind::Box { half_extents: h } = s.kind else {
                        return Vec::new();
                    };
                    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .map(|(x, z)| {
                            s.body_from_shape
                                .transform_point(DVec3::new(x * h.x, -h.y, z * h.z))
                        })
                        .to_vec()
                }
                None => Vec::new(),
            }
        });
        FootGlue {
            support,
            anchor: [None; 2],
            force: [DVec3::ZERO; 2],
            torque: [DVec3::ZERO; 2],
            reference_floor,
            sole_floor: [0.0; 2],
            sole,
        }
    }

    /// Updates stance from the last step's contacts, glues, holds or releases each foot, and
    /// applies the glue forces to `world` for the next step. `reference` is a world posed at
    /// the reference.
    pub fn apply(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &GlueParams,
    ) {
        self.support.update(world);
        let desired = ComTarget::compute(reference, world, character).desired;
        let off = (desired - self.support.bodies.com(world)) * DVec3::new(1.0, 0.0, 1.0);
        // NaN counts as lost.
        let lost = off.length().is_nan() || off.length() > params.lost_m;
        for side in 0..2 {
            self.force[side] = DVec3::ZERO;
            self.torque[side] = DVec3::ZERO;
            let Some(foot) = self.support.feet[side] else {
                continue;
            };
            let lifted = reference.world_from_body(foot).translation.y - self.reference_floor[side]
                > params.release_height_m;
            if lifted || lost {
                self.anchor[side] = None;
                continue;
            }
            let world_from_foot = world.world_from_body(foot);
            if self.anchor[side].is_none() && self.support.stance[side] {
                let mut a = Anchor {
                    world: [DVec3::ZERO; MAX_POINTS],
                    foot: [DVec3::ZERO; MAX_POINTS],
                    len: 0,
                    active: [true; MAX_POINTS],
                };
                if self.sole[side].is_empty() {
                    let cop = self.support.foot_cop[side];
                    a.world[0] = cop;
                    a.foot[0] = world_from_foot.inverse().transform_point(cop);
                    a.len = 1;
                } else {
                    for (i, &p) in self.sole[side].iter().take(MAX_POINTS).enumerate() {
                        a.foot[i] = p;
                        a.world[i] = world_from_foot.transform_point(p);
                        a.len = i + 1;
                    }
                }
                self.anchor[side] = Some(a);
            }
            let Some(anchor) = self.anchor[side].as_mut() else {
                continue;
            };
            // Corners the reference lifts (a heel raised, a toe-off) are let go; one that
            // comes back down is anchored again where it is.
            let reference_foot = reference.world_from_body(foot);
            for i in 0..anchor.len {
                let up = reference_foot.transform_point(anchor.foot[i]).y - self.sole_floor[side]
                    > params.corner_release_m;
                if up {
                    anchor.active[i] = false;
                } else if !anchor.active[i] {
                    anchor.active[i] = true;
                    anchor.world[i] = world_from_foot.transform_point(anchor.foot[i]);
                }
            }
            let anchor = *anchor;
            let active = anchor.active[..anchor.len].iter().filter(|&&a| a).count();
            // The corners' vertical forces less their mean: the glue holds the sole flat and
            // in place, and leaves carrying the weight (or pulling the foot down) to the
            // ground contact.
            let origin = world_from_foot.translation;
            let mut forces = [DVec3::ZERO; MAX_POINTS];
            let mut points = [DVec3::ZERO; MAX_POINTS];
            let mut mean_y = 0.0;
            for i in 0..anchor.len {
                points[i] = world_from_foot.transform_point(anchor.foot[i]);
                if !anchor.active[i] {
                    continue;
                }
                forces[i] = glue_force(
                    params,
                    anchor.world[i],
                    points[i],
                    world.point_velocity(foot, points[i]),
                );
                mean_y += forces[i].y / active as f64;
            }
            let (mut net, mut torque) = (DVec3::ZERO, DVec3::ZERO);
            for i in (0..anchor.len).filter(|&i| anchor.active[i]) {
                forces[i].y -= mean_y;
                net += forces[i];
                torque += (points[i] - origin).cross(forces[i]);
            }
            // A NaN force fails the comparison and releases the foot too.
            if net.length().is_nan() || net.length() > params.cap_n {
                self.anchor[side] = None;
                continue;
            }
            for i in (0..anchor.len).filter(|&i| anchor.active[i]) {
                let ok = world.apply_force(foot, points[i], forces[i]);
                debug_assert!(ok.is_ok(), "finite by the cap test");
            }
            self.force[side] = net;
            self.torque[side] = torque;
        }
    }

    /// Sum of the net glue force magnitudes of the last step, N.
    pub fn force_magnitude(&self) -> f64 {
        self.force.iter().map(|f| f.length()).sum()
    }

    /// Sum of the net glue torque magnitudes of the last step, N·m.
    pub fn torque_magnitude(&self) -> f64 {
        self.torque.iter().map(|t| t.length()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions, TrackRun};

    #[test]
    fn the_glue_force_is_a_spring_damper_toward_the_anchor() {
        let p = GlueParams::default();
        let f = glue_force(&p, DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0), DVec3::ZERO);
        assert_eq!(f, DVec3::new(-0.01 * p.stiffness_n_per_m, 0.0, 0.0));
        let f = glue_force(&p, DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, 0.5));
        assert_eq!(f, DVec3::new(0.0, 0.0, -0.5 * p.damping_ns_per_m));
    }

    fn glue_step(run: &mut TrackRun, glue: &mut FootGlue, params: &GlueParams) {
        run.step();
        let ghost = run.ghost().clone();
        glue.apply(&mut run.world, &ghost, &run.character, params);
    }

    #[test]
    fn standing_feet_are_glued_at_their_sole_corners_and_released_when_the_reference_lifts() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        // The idle clip stands flat: its ankles' heights now are their flat-stance heights.
        run.step();
        let floor = crate::support::foot_bodies(&run.character).map(|f| {
            let foot = run.character.body_id(f.expect("two feet"));
            run.ghost().world_from_body(foot).translation.y
        });
        let mut glue = FootGlue::new(&run.world, &run.character, floor);
        let params = GlueParams::default();
        for _ in 0..50 {
            glue_step(&mut run, &mut glue, &params);
        }
        for side in 0..2 {
            let a = glue.anchor[side].expect("both idle feet glued");
            assert_eq!(a.len, 4, "four sole corners of the box foot");
            for p in &a.world[..a.len] {
                assert!(p.y.abs() < 0.02, "on the ground: {a:?}");
            }
            assert!(glue.force[side].length() < params.cap_n);
        }
        // A reference foot far above its floor lets go.
        glue.reference_floor = [floor[0] - 1.0, floor[1]];
        glue_step(&mut run, &mut glue, &params);
        assert!(glue.anchor[0].is_none() && glue.force[0] == DVec3::ZERO);
        assert!(glue.anchor[1].is_some());
        // Back on its floor and still in stance, it is glued again where it is.
        glue.reference_floor = floor;
        glue_step(&mut run, &mut glue, &params);
        assert!(glue.anchor[0].is_some());
    }

    #[test]
    fn a_lost_com_or_a_tiny_cap_glues_nothing() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        // A negative distance: the COM is always "lost".
        let lost = GlueParams {
            lost_m: -1.0,
            ..GlueParams::default()
        };
        let weak = GlueParams {
            cap_n: 0.0,
            ..GlueParams::default()
        };
        let mut a = FootGlue::new(&run.world, &run.character, [1.0; 2]);
        let mut b = a.clone();
        for _ in 0..50 {
            run.step();
            let ghost = run.ghost().clone();
            a.apply(&mut run.world.clone(), &ghost, &run.character, &lost);
            b.apply(&mut run.world.clone(), &ghost, &run.character, &weak);
            assert!(a.anchor.iter().all(Option::is_none) && a.force_magnitude() == 0.0);
            // Glued, then let go in the same step: the force is over the cap.
            assert!(b.anchor.iter().all(Option::is_none) && b.force_magnitude() == 0.0);
        }
        assert!(
            a.support.stance.iter().all(|&s| s),
            "the feet were in stance"
        );
    }
}
