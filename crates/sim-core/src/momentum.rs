//! Discrete momentum balance for free-floating trees (optional, off by default).
//!
//! Semi-implicit Euler in joint coordinates conserves a tree's spatial momentum only to O(dt)
//! (the joint-space inertia changes along the step). With the projection on, after each step
//! the root velocity of every free-floating tree is corrected by a rigid-body velocity `δ` of
//! the whole tree so that its momentum satisfies the discrete balance
//!
//! `h(q', v') = h(q, v) + dt · F_ext`,
//!
//! where `F_ext` is the total external wrench of the step (gravity at `q`, contact, applied
//! forces, and the effective joint force of the free root), all in world coordinates about the
//! world origin. `δ = Ic⁻¹ · (h_target − h(q', v'))` with `Ic` the tree's composite inertia in
//! world coordinates (Featherstone 2008, §2.13 and ch. 6). The correction is O(dt²) per step;
//! joint velocities other than the root's are untouched. Free flight then conserves momentum
//! to round-off. Kinematic roots are skipped (their motion is prescribed).

use crate::aba::invert_spd;
use crate::model::{JointKind, Model};
use crate::spatial::{Force, Motion};
use crate::workspace::Workspace;

fn is_free_root(model: &Model, i: usize, kinematic: &[bool]) -> bool {
    let b = &model.bodies()[i];
    b.parent.index() == 0
        && b.joint == JointKind::Free
        && !kinematic.get(i).copied().unwrap_or(false)
}

/// Before integration (kinematics at `q`, `v`; ABA done): stores in `ws.momentum_target`,
/// for each free root, the tree's momentum plus `dt` times its external wrench.
pub fn record_targets(model: &Model, ws: &mut Workspace, kinematic: &[bool], dt: f64) {
    let bodies = model.bodies();
    for r in 1..bodies.len() {
        if !is_free_root(model, r, kinematic) {
            continue;
        }
        let o = bodies[r].v_offset;
        // Effective joint force on the root: τ minus the implicit (armature) part.
        let tau = |k: usize| ws.joint_force[o + k] - ws.armature[o + k] * ws.qacc[o + k];
        let root_wrench = Force::new(
            glam::DVec3::new(tau(0), tau(1), tau(2)),
            glam::DVec3::new(tau(3), tau(4), tau(5)),
        );
        let mut wrench = ws.world_from_body_x[r].apply_force(root_wrench);
        let mut h = Force::ZERO;
        for (i, b) in bodies.iter().enumerate().skip(1) {
            if b.tree.index() != r {
                continue;
            }
            let x = ws.world_from_body_x[i];
            h += x.apply_force(model.inertias()[i].mul_motion(ws.body_velocity[i]));
            wrench += ws.external_force[i];
            wrench += Force::at_point(
                model.gravity * b.mass,
                ws.world_from_body[i].transform_point(b.com),
            );
        }
        ws.momentum_target[r] = h + wrench.scale(dt);
    }
}

/// After integration (kinematics at `q'`, `v'`): corrects each free root's velocity in `v` so
/// that its tree's momentum equals the recorded target. Body velocities must be recomputed
/// afterwards.
pub fn project(model: &Model, ws: &Workspace, kinematic: &[bool], v: &mut [f64]) {
    let bodies = model.bodies();
    for r in 1..bodies.len() {
        if !is_free_root(model, r, kinematic) {
            continue;
        }
        let mut h = Force::ZERO;
        let mut ic = crate::spatial::SpatialInertia::ZERO;
        for i in 1..bodies.len() {
            if bodies[i].tree.index() != r {
                continue;
            }
            let x = ws.world_from_body_x[i];
            h += x.apply_force(model.inertias()[i].mul_motion(ws.body_velocity[i]));
            ic += x.apply_inertia(&model.inertias()[i]);
        }
        let e = ws.momentum_target[r] - h;
        let rhs = [
            e.angular.x,
            e.angular.y,
            e.angular.z,
            e.linear.x,
            e.linear.y,
            e.linear.z,
        ];
        let mut m = [[0.0; 6]; 6];
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] = ic.ang_ang.col(b)[a];
                m[a][b + 3] = ic.ang_lin.col(b)[a];
                m[b + 3][a] = ic.ang_lin.col(b)[a];
                m[a + 3][b + 3] = ic.lin_lin.col(b)[a];
            }
        }
        invert_spd(&mut m, 6);
        let d: [f64; 6] = std::array::from_fn(|a| (0..6).map(|b| m[a][b] * rhs[b]).sum());
        let delta = Motion::new(
            glam::DVec3::new(d[0], d[1], d[2]),
            glam::DVec3::new(d[3], d[4], d[5]),
        );
        let dv = ws.world_from_body_x[r].inv_apply_motion(delta);
        let o = bodies[r].v_offset;
        for k in 0..3 {
            v[o + k] += dv.angular[k];
            v[o + 3 + k] += dv.linear[k];
        }
    }
}
