//! Swing-foot clearance: the simulated character stands lower than its reference, so a swing
//! foot tracked from the pelvis is lifted a little higher than the mocap's.
//!
//! A simulated stance sinks into the penalty contact and gives a little at the joints: the
//! pelvis of a walk tracked in full mode rides 1–2 cm below the reference's. Mocap swing feet
//! skim the floor by a few millimetres, so a swing foot that tracks its joint angles from that
//! lower pelvis scuffs the floor, and the scuff trips the character: in the first step of the
//! Bandai walk the swinging foot dips 1.4–1.9 cm below the reference's and takes up to
//! 1 650 N, which unloads the stance foot; the character falls at 0.59 s.
//!
//! While the reference lifts a foot, its leg's targets move the foot up relative to the pelvis
//! by
//!
//! `h · s((l − l₀) / (l₁ − l₀))`, with `s(u) = 3u² − 2u³` on `[0, 1]`,
//!
//! where `l` is the reference ankle's rise above its flat-stance height, `h` = `height_m`,
//! `l₀` = `planted_m` and `l₁` = `full_lift_m`. The lift comes in as the mocap lifts the foot
//! and goes out as the mocap puts it down, so the foot still lands about when and where the
//! mocap's does. A foot
//! the reference keeps planted (`l ≤ l₀`) is left alone, so standing clips are unchanged, and
//! so is a foot the glue holds ([`crate::glue`]): lifting it would only pull against the glue
//! (on CMU 18_15 with both assists, the glue force was 1.29 body weights with held feet lifted,
//! 1.18 with them left alone, 1.05 without the clearance).
//!
//! The lift is read from the ankle, not the sole: a mocap swing foot skims the floor pitched,
//! its sole a few millimetres up while its ankle is well up. A foot standing on its toes has
//! the same signature; weighting the lift by the sole's height or by the foot's speed to spare
//! it cost the corpus more standing time than it saved (`BENCHMARKS.md`).
//!
//! Per leg, the offset is the joint motion that moves the foot up without turning it: the
//! damped least-squares solution over the leg's joints, as the stabilizer's
//! ([`crate::stabilizer`]), added to [`crate::tracking::Tracker::target_offset`]. The damping
//! keeps a nearly straight leg (at a toe-off) from turning its joints far for a lift it can
//! hardly give: with the default 0.1 a knee bent 40° gives 2.1 of the 3 cm asked, and the
//! legs' joint error it adds is about half what 0.05 adds (`BENCHMARKS.md`).

use sim_core::{BodyId, World};

use crate::Character;
use crate::com_shift::LegOffsets;
use crate::reactions::Curve;

/// Parameters of the swing-foot clearance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceParams {
    /// How much higher than the reference's a lifted swing foot is carried, m.
    pub height_m: f64,
    /// The reference ankle's rise above its flat-stance height up to which the foot counts as
    /// planted (no clearance), m: a standing foot's ankle moves a few millimetres as it rolls
    /// and as the weight shifts.
    pub planted_m: f64,
    /// The rise at which the whole clearance applies, m.
    pub full_lift_m: f64,
    /// Damping of the least-squares solve (m, rad): the larger, the less of the lift a
    /// nearly straight leg gets, and the smaller its joints' turn.
    pub damping: f64,
}

impl Default for ClearanceParams {
    /// 3 cm, from a 5 mm rise of the ankle, whole from 3 cm; damping 0.1 (`BENCHMARKS.md`,
    /// "Swing-foot clearance", has the sweeps over the corpus).
    fn default() -> ClearanceParams {
        ClearanceParams {
            height_m: 0.03,
            planted_m: 0.005,
            full_lift_m: 0.03,
            damping: 0.1,
        }
    }
}

/// Rows of a leg column: the foot's angular velocity, then its origin's velocity.
const ROWS: usize = 6;

/// The clearance's offsets and scratch (sized once; [`Clearance::update`] allocates nothing).
#[derive(Clone, Debug)]
pub struct Clearance {
    /// Per leg (left, right): the foot's lift of the last update, m.
    pub lift: [f64; 2],
    /// Joint target offsets on the lifted legs; a leg's rows are the foot's angular velocity
    /// and its origin's velocity.
    legs: LegOffsets<ROWS>,
}

impl Clearance {
    /// A clearance for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> Clearance {
        Clearance {
            lift: [0.0; 2],
            legs: LegOffsets::new(world, character),
        }
    }

    /// Joint target offsets of the last update (`nv`).
    pub fn offset(&self) -> &[f64] {
        self.legs.offset()
    }

    /// Zeroes the offsets.
    pub fn reset(&mut self) {
        self.lift = [0.0; 2];
        self.legs.clear();
    }

    /// Recomputes the offsets at `world`'s pose for the feet `feet` (left, right, as
    /// [`crate::support::Support::feet`]), the reference's foot rises `rise[side]` (the
    /// reference ankle above its flat-stance height, m) and `held[side]`, whether glue holds
    /// that foot (a held foot is left to the glue: lifting it would only pull against it).
    pub fn update(
        &mut self,
        world: &World,
        feet: [Option<BodyId>; 2],
        rise: [f64; 2],
        held: [bool; 2],
        params: &ClearanceParams,
    ) {
        self.legs.clear();
        for side in 0..2 {
            let span = params.full_lift_m - params.planted_m;
            let u = if rise[side].is_finite() && span > 0.0 {
                (rise[side] - params.planted_m) / span
            } else {
                0.0
            };
            let lift = if held[side] {
                0.0
            } else {
                params.height_m.max(0.0) * Curve::Smoothstep.at(u)
            };
            self.lift[side] = lift;
            let Some(foot) = feet[side].filter(|_| lift > 0.0) else {
                continue;
            };
            self.legs.add(
                world,
                (foot, world.world_from_body(foot).translation),
                |w, p| [w.x, w.y, w.z, p.x, p.y, p.z],
                [0.0, 0.0, 0.0, 0.0, lift, 0.0],
                params.damping,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::foot_bodies;
    use crate::track::{Mode, TrackOptions};
    use glam::DVec3;

    #[test]
    fn a_lifted_foot_goes_up_without_turning_and_a_planted_one_stays() {
        // The idle character with its left knee bent 40° and the thigh forward 20°, as a
        // swing leg is: a straight leg cannot shorten to first order.
        let anim = crate::test_skeletons::idle_with_left_leg_bent(0..usize::MAX);
        let options = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let run = crate::track::TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
        let (world, character) = (&run.world, &run.character);
        let mut clearance = Clearance::new(world, character);
        let params = ClearanceParams::default();
        let feet = foot_bodies(character).map(|f| f.map(|b| character.body_id(b)));
        let free = [false; 2];
        // Planted feet (and a rise below zero, a foot pressed into its floor): no offset.
        clearance.update(world, feet, [0.0, -0.01], free, &params);
        assert!(clearance.offset().iter().all(|&x| x == 0.0));
        // The left foot lifted halfway (1.75 cm, from 0.5 to 3): half the clearance.
        clearance.update(world, feet, [0.0175, 0.0], free, &params);
        assert!(
            (clearance.lift[0] - 0.015).abs() < 1e-12,
            "{:?}",
            clearance.lift
        );
        assert_eq!(clearance.lift[1], 0.0);
        // Fully lifted: the joint offsets, applied to the pose, carry the foot up toward 3 cm
        // relative to the pelvis, not turned, and leave the other leg alone.
        // A lifted foot the glue holds is left to the glue.
        clearance.update(world, feet, [0.2, 0.0], [true, false], &params);
        assert!(clearance.offset().iter().all(|&x| x == 0.0));
        clearance.update(world, feet, [0.2, 0.0], free, &params);
        let feet = feet.map(|f| f.expect("a foot"));
        let root = character.body_id(0);
        let model = world.model();
        let mut q = world.state().q.clone();
        sim_core::kinematics::integrate_positions(model, &mut q, clearance.offset(), 1.0);
        let mut moved = World::new(model.clone());
        moved.set_q(&q).expect("sizes");
        let rel = |w: &World, f: BodyId| w.world_from_body(root).inverse() * w.world_from_body(f);
        let (before, after) = (rel(world, feet[0]), rel(&moved, feet[0]));
        let up = world.world_from_body(root).rotation.inverse() * DVec3::Y;
        let rise = (after.translation - before.translation).dot(up);
        // The damped solve gives less than it is asked for (2.1 cm of 3 at this knee), never
        // more.
        assert!(rise > 0.018 && rise <= 0.0301, "the foot rose {rise} m");
        assert!(
            before.rotation.angle_between(after.rotation) < 0.01,
            "turned by {} rad",
            before.rotation.angle_between(after.rotation)
        );
        let (other_before, other_after) = (rel(world, feet[1]), rel(&moved, feet[1]));
        assert!((other_after.translation - other_before.translation).length() < 1e-12);
    }
}
