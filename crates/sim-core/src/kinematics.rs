//! Forward kinematics — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 4 (joint
//! models) and §5.3 (the velocity pass of RNEA).

use glam::{DQuat, DVec3};

use crate::model::{JointKind, Model};
use crate::spatial::{Motion, Transform};
use crate::workspace::Workspace;

/// Reads the quaternion stored `w, x, y, z` at `q[i..i + 4]`, normalised.
#[inline]
pub fn read_quat(q: &[f64], i: usize) -> DQuat {
    DQuat::from_xyzw(q[i + 1], q[i + 2], q[i + 3], q[i]).normalize()
}

/// Writes `r` as `w, x, y, z` at `q[i..i + 4]`.
#[inline]
pub fn write_quat(q: &mut [f64], i: usize, r: DQuat) {
    q[i] = r.w;
    q[i + 1] = r.x;
    q[i + 2] = r.y;
    q[i + 3] = r.z;
}

/// The joint's motion: transform from the moved joint frame (= body frame) to the joint frame.
#[inline]
pub fn joint_transform(kind: &JointKind, q: &[f64]) -> Transform {
    match *kind {
        JointKind::Free => Transform::new(read_quat(q, 3), DVec3::new(q[0], q[1], q[2])),
        JointKind::Ball => Transform::from_rotation(read_quat(q, 0)),
        JointKind::Hinge { axis } => Transform::from_rotation(DQuat::from_axis_angle(axis, q[0])),
        JointKind::Fixed => Transform::IDENTITY,
    }
}

/// Body poses from `q`: fills `parent_from_body`, `world_from_body` and `world_from_body_x`.
pub fn update_poses(model: &Model, q: &[f64], ws: &mut Workspace) {
    ws.com = std::sync::OnceLock::new();
    ws.composites_valid = false;
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        let qi = &q[body.q_offset..body.q_offset + body.nq()];
        let joint = joint_transform(&body.joint, qi);
        // A joint frame that only moves the origin (a mocap skeleton's offsets): the composed
        // rotation is the joint's own; the identity's products are exact, so this is the same
        // to the bit, without a quaternion product and a rotation.
        let parent_from_body = if body.parent_from_joint.rotation == DQuat::IDENTITY {
            Transform::new(
                joint.rotation,
                joint.translation + body.parent_from_joint.translation,
            )
        } else {
            body.parent_from_joint * joint
        };
        let world_from_body = ws.world_from_body[body.parent.index()] * parent_from_body;
        ws.parent_from_body[i] = parent_from_body.into();
        ws.world_from_body[i] = world_from_body;
        ws.world_from_body_x[i] = world_from_body.into();
    }
}

/// The unit axes of a ball joint (see [`Model::unit_axes`]).
pub(crate) const BALL_AXES: &[Option<u8>] = &[Some(0), Some(1), Some(2)];

/// Body velocities from `v` (poses must be current): fills `body_velocity` and
/// `bias_acceleration`. Because every joint's motion subspace is constant in body
/// coordinates, the velocity-product term is `c = v × (S q̇)` (Featherstone eq. 5.7 with
/// `c_J = 0`).
pub fn update_velocities(model: &Model, v: &[f64], ws: &mut Workspace) {
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        let o = body.v_offset;
        // A ball joint's axes are the body's own: S q̇ is the rates themselves (the products
        // with ones and zeros are exact, so this is the same to the bit).
        let vj = if &model.unit_axes()[o..o + body.nv()] == BALL_AXES {
            Motion::new(DVec3::new(v[o], v[o + 1], v[o + 2]), DVec3::ZERO)
        } else {
            joint_velocity(&model.axes()[o..o + body.nv()], &v[o..o + body.nv()])
        };
        let vi =
            ws.parent_from_body[i].inv_apply_motion(ws.body_velocity[body.parent.index()]) + vj;
        ws.body_velocity[i] = vi;
        ws.bias_acceleration[i] = vi.cross_motion(vj);
    }
}

/// `S q̇` for one joint (its motion-subspace columns `axes` and rates `qd`), body coordinates.
#[inline]
pub fn joint_velocity(axes: &[Motion], qd: &[f64]) -> Motion {
    let mut m = Motion::ZERO;
    for (s, x) in axes.iter().zip(qd) {
        m += s.scale(*x);
    }
    m
}

/// Poses and velocities; marks the kinematics valid.
pub fn update(model: &Model, q: &[f64], v: &[f64], ws: &mut Workspace) {
    update_poses(model, q, ws);
    update_velocities(model, v, ws);
    ws.kinematics_valid = true;
}

/// Moves `q` along the joint velocities `v` for `dt` seconds, on the manifold: quaternions are
/// multiplied by the exponential of the body-frame rotation, so they stay unit.
pub fn integrate_positions(model: &Model, q: &mut [f64], v: &[f64], dt: f64) {
    use crate::spatial::quat_exp;
    for body in &model.bodies()[1..] {
        let (iq, iv) = (body.q_offset, body.v_offset);
        match body.joint {
            JointKind::Free => {
                let r = read_quat(q, iq + 3);
                let w = DVec3::new(v[iv], v[iv + 1], v[iv + 2]);
                let lin = DVec3::new(v[iv + 3], v[iv + 4], v[iv + 5]);
                // The body-frame linear velocity is rotated by the pose at the start of the step.
                let dp = r * lin * dt;
                q[iq] += dp.x;
                q[iq + 1] += dp.y;
                q[iq + 2] += dp.z;
                write_quat(q, iq + 3, (r * quat_exp(w * dt)).normalize());
            }
            JointKind::Ball => {
                let r = read_quat(q, iq);
                let w = DVec3::new(v[iv], v[iv + 1], v[iv + 2]);
                write_quat(q, iq, (r * quat_exp(w * dt)).normalize());
            }
            JointKind::Hinge { .. } => q[iq] += v[iv] * dt,
            JointKind::Fixed => {}
        }
    }
}
