//! Stance-leg gains: the inertia a leg joint moves depends on which end is held.
//!
//! [`crate::tracking`] scales each servo by the moment of inertia of the joint's subtree, the
//! part that moves when the joint turns with the rest of the body still. That is right for a
//! swinging leg, whose ankle moves a foot of about 0.005 kg·m². A foot planted on the ground
//! turns it around: the ankle now holds up the whole body above it, about 60 kg·m² about the
//! ankle, and a servo tuned to the foot is four orders of magnitude too soft to stand.
//!
//! So for each leg joint between a stance foot and the pelvis, the servo gets the inertia of
//! the *complement* of its subtree (everything except the foot side of the joint) about the
//! joint's axis line, weighted by the share `s` of the body weight that foot carries:
//!
//! `I_stance = s · (aᵀ I_C a + M |(C − p) × a|² − I_subtree)`,
//!
//! with `M`, `C`, `I_C` the whole body's mass, COM and inertia about its COM, `p` the joint
//! position and `a` the unit world axis of the degree of freedom; `I_subtree` is the same sum
//! over the subtree's bodies. Both sums are sim-core's composite inertias (one pass a step,
//! shared with the tracker's inertia diagonal): the complement is the root's composite minus
//! the joint body's, about the joint's axis line. Both legs in double stance share the load
//! and so the stiffness; as a foot unloads, its share (low-pass filtered over
//! [`SHARE_TIME_CONSTANT_S`]) goes to zero and its joints fall back to the swing gains. Since `k / I` stays `k'`, the servo keeps the
//! natural frequency of every other joint: one pair of numbers still tunes the whole body.
//!
//! A stance gain is far above what the foot alone can take with explicit stiffness at a 1 ms
//! step (the foot is held only by the penalty contact), so [`crate::tracking::Tracker`] puts
//! the servos of joints with a stance inertia into sim-core's implicit servo (stable PD), which
//! is stable at any gain.

use glam::DVec3;
use sim_core::{Motion, World};

use crate::Character;
use crate::support::Support;

/// Time constant of the low-pass filter on each foot's load share, s.
pub const SHARE_TIME_CONSTANT_S: f64 = 0.02;

/// Per-step stance inertias of the leg joints (sized once; [`StanceGains::update`] allocates
/// nothing).
#[derive(Clone, Debug)]
pub struct StanceGains {
    /// Stance and support of the last step.
    pub support: Support,
    /// Per foot (left, right): filtered share of the total foot load, 0 to 1.
    pub share: [f64; 2],
    /// Extra inertia per degree of freedom (`nv`), kg·m²: nonzero on stance-leg joints.
    extra: Vec<f64>,
    /// Per leg: plan indices of the leg bodies, foot first, up to and excluding the root.
    legs: [Vec<usize>; 2],
}

impl StanceGains {
    /// Stance gains for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> StanceGains {
        let support = Support::new(world, character);
        let legs = character.leg_chains();
        StanceGains {
            support,
            share: [0.0; 2],
            extra: vec![0.0; world.model().nv()],
            legs,
        }
    }

    /// Extra inertia per degree of freedom (`nv`), kg·m², of the last [`StanceGains::update`].
    pub fn extra_inertia(&self) -> &[f64] {
        &self.extra
    }

    /// Recomputes the load shares from the last step's contacts and the stance inertias of the
    /// leg joints at the current pose; `dt` is the step, s.
    pub fn update(&mut self, world: &mut World, character: &Character, dt: f64) {
        self.support.update(world);
        let s = &self.support;
        let load: f64 = (0..2)
            .filter(|&i| s.stance[i])
            .map(|i| s.foot_force[i])
            .sum();
        let alpha = if dt > 0.0 {
            (dt / SHARE_TIME_CONSTANT_S).min(1.0)
        } else {
            1.0
        };
        for side in 0..2 {
            let raw = if load > 0.0 && s.stance[side] {
                s.foot_force[side] / load
            } else {
                0.0
            };
            self.share[side] += alpha * (raw - self.share[side]);
            if self.share[side] < 1e-3 {
                self.share[side] = 0.0;
            }
        }
        self.extra.iter_mut().for_each(|x| *x = 0.0);
        if self.share.iter().all(|&s| s == 0.0) {
            return;
        }

        // sim-core's composite inertias (each body with its subtree, in its own coordinates;
        // one pass a step, shared with the tracker's inertia diagonal). About a leg joint's
        // axis line, the whole body is the root's composite and the subtree the joint body's;
        // the complement is their difference.
        world.composite_inertias();
        let (model, ws) = (world.model(), world.workspace());
        let root = character.body_id(0).index();
        let (whole, world_from_root) = (&ws.composite_inertia[root], ws.world_from_body[root]);
        if whole.lin_lin.x_axis.x <= 0.0 {
            return;
        }
        let root_from_world = world_from_root.inverse();
        for side in 0..2 {
            let share = self.share[side];
            if share == 0.0 {
                continue;
            }
            for &j in &self.legs[side] {
                let id = character.body_id(j);
                let body = model.body(id);
                let below = &ws.composite_inertia[id.index()];
                // The joint body's frame in root coordinates: its origin is the joint position.
                let root_from_body = root_from_world * ws.world_from_body[id.index()];
                let p = root_from_body.translation;
                for k in body.v_offset..body.v_offset + body.nv() {
                    let axis = model.axes()[k];
                    if axis.linear != DVec3::ZERO || axis.angular == DVec3::ZERO {
                        continue;
                    }
                    // Turning about the line through `p` along `a` (root coordinates) is the
                    // spatial motion (a, p × a): the root origin moves at ω × (0 − p).
                    let a = (root_from_body.rotation * axis.angular).normalize();
                    let s = Motion::new(a, p.cross(a));
                    let total = s.dot(whole.mul_motion(s));
                    // A unit axis (a ball joint's) picks the diagonal entry; the general
                    // product gives the same bits.
                    let own = match model.unit_axes()[k] {
                        Some(j) if j < 3 => below.ang_ang.col(j as usize)[j as usize],
                        _ => axis.dot(below.mul_motion(axis)),
                    };
                    self.extra[k] = share * (total - own).max(0.0);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions};

    #[test]
    fn standing_ankles_get_the_inertia_of_the_body_above_and_a_lifted_foot_none() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        for _ in 0..100 {
            run.step();
        }
        let mut gains = StanceGains::new(&run.world, &run.character);
        for _ in 0..100 {
            gains.update(&mut run.world, &run.character, run.options.dt);
        }
        let shares = gains.share;
        assert!(
            shares.iter().all(|&s| s > 0.2 && s < 0.8)
                && (shares[0] + shares[1] - 1.0).abs() < 0.02,
            "both feet share the load: {shares:?}"
        );
        // The left ankle: about half of a 70 kg body at ~0.9 m, tens of kg·m².
        let foot = run
            .character
            .plan_index(gains.support.feet[0].expect("left foot"))
            .expect("plan");
        let body = run.world.model().body(run.character.body_id(foot));
        let (offset, nv) = (body.v_offset, body.nv());
        let ankle = &gains.extra_inertia()[offset..offset + nv];
        let mut diag = vec![0.0; run.world.model().nv()];
        run.world.joint_inertia_diagonal(&mut diag);
        for (k, &x) in ankle.iter().enumerate() {
            let own = diag[offset + k];
            eprintln!("left ankle dof {k}: stance inertia {x:.2} kg·m², swing {own:.4} kg·m²");
        }
        // Pitch and roll axes are horizontal: lever of the whole body. Yaw is about vertical.
        let big = ankle.iter().filter(|&&x| x > 10.0).count();
        assert!(big >= 2, "{ankle:?}");
        // Lift the whole body off the ground: no contact, no stance, no stance inertia.
        let mut q = run.world.state().q.clone();
        q[1] += 1.0; // the free root's y
        run.world.set_q(&q).expect("same size");
        run.world
            .set_v(&vec![0.0; run.world.model().nv()])
            .expect("same size");
        run.world.step(run.options.dt);
        for _ in 0..200 {
            gains.update(&mut run.world, &run.character, run.options.dt);
        }
        assert!(gains.share.iter().all(|&s| s < 1e-3), "{:?}", gains.share);
        assert!(gains.extra_inertia().iter().all(|&x| x == 0.0));
    }
}
