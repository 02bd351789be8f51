//! RNEA — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 5 (recursive
//! Newton–Euler algorithm for inverse dynamics).

use crate::model::Model;
use crate::spatial::Motion;
use crate::workspace::Workspace;

/// Joint forces `tau` (`nv`) that produce the joint accelerations `qacc` (`nv`) at the current
/// kinematics in `ws` (poses and velocities must be up to date), under gravity and without
/// external forces: `tau = M(q)·qacc + C(q, v)`. Uses `body_acceleration` and `body_force` of
/// `ws` as scratch.
pub fn inverse_dynamics(model: &Model, ws: &mut Workspace, qacc: &[f64], tau: &mut [f64]) {
    let bodies = model.bodies();
    ws.body_acceleration[0] = Motion::new(glam::DVec3::ZERO, -model.gravity);
    for i in 1..bodies.len() {
        let body = &bodies[i];
        let o = body.v_offset;
        let mut a = ws.parent_from_body[i]
            .inv_apply_motion(ws.body_acceleration[body.parent.index()])
            + ws.bias_acceleration[i];
        for k in 0..body.nv() {
            a += model.axes()[o + k].scale(qacc[o + k]);
        }
        ws.body_acceleration[i] = a;
        let inertia = &model.inertias()[i];
        let v = ws.body_velocity[i];
        ws.body_force[i] = inertia.mul_motion(a) + v.cross_force(inertia.mul_motion(v));
    }
    for i in (1..bodies.len()).rev() {
        let body = &bodies[i];
        let f = ws.body_force[i];
        for k in 0..body.nv() {
            tau[body.v_offset + k] = model.axes()[body.v_offset + k].dot(f);
        }
        let p = body.parent.index();
        if p != 0 {
            let f_p = ws.parent_from_body[i].apply_force(f);
            ws.body_force[p] += f_p;
        }
    }
}
