//! Point, body and centre-of-mass Jacobians — Featherstone (2008), Rigid Body Dynamics
//! Algorithms, §4.4 (the columns of a body Jacobian are the ancestors' motion subspaces).
//! All outputs are row-major with `nv` columns; columns of non-ancestor joints are zero.

use glam::DVec3;

use crate::model::{BodyId, Model};
use crate::spatial::Motion;
use crate::workspace::Workspace;

/// Calls `f(column, S_column_in_world)` for every degree of freedom that moves body `i`, up to
/// and excluding body `above` (0: every one);
/// the motion is a world-frame spatial vector about the world origin.
fn for_each_ancestor_column(
    model: &Model,
    ws: &Workspace,
    i: usize,
    above: usize,
    mut f: impl FnMut(usize, Motion),
) {
    let mut j = i;
    while j != 0 && j != above {
        let b = &model.bodies()[j];
        for k in 0..b.nv() {
            f(
                b.v_offset + k,
                ws.world_from_body_x[j].apply_motion(model.axes()[b.v_offset + k]),
            );
        }
        j = b.parent.index();
    }
}

/// Calls `f(k, ṗ_k)` for each degree of freedom `k` of `body` and its ancestors below `above`
/// (exclusive; [`BodyId::WORLD`] for all of them): `ṗ_k` is the world velocity of the point
/// `point_in_world` (m) moving with `body` per unit `v[k]`, the column `k` of
/// [`point_jacobian`], without the 3 × nv matrix. Poses must be current.
pub fn for_each_point_column(
    model: &Model,
    ws: &Workspace,
    body: BodyId,
    above: BodyId,
    point_in_world: DVec3,
    mut f: impl FnMut(usize, DVec3),
) {
    for_each_ancestor_column(model, ws, body.index(), above.index(), |c, s| {
        f(c, s.point_velocity(point_in_world));
    });
}

/// Calls `f(k, ω_k, ṗ_k)` for each degree of freedom `k` of `body` and its ancestors below
/// `above` (exclusive, as in [`for_each_point_column`]): `ω_k` is the world angular velocity
/// of `body` and `ṗ_k` the world velocity of the point `point_in_world` (m) moving with it,
/// per unit `v[k]` (column `k` of the body Jacobian's angular rows in world axes, and of
/// [`point_jacobian`]). Poses must be current.
pub fn for_each_twist_column(
    model: &Model,
    ws: &Workspace,
    body: BodyId,
    above: BodyId,
    point_in_world: DVec3,
    mut f: impl FnMut(usize, DVec3, DVec3),
) {
    for_each_ancestor_column(model, ws, body.index(), above.index(), |c, s| {
        f(c, s.angular, s.point_velocity(point_in_world));
    });
}

/// Jacobian (3 × nv) of the world-frame velocity of the point `point_in_world` (m) moving with
/// `body`: `ṗ = J v`. Poses must be current.
pub fn point_jacobian(
    model: &Model,
    ws: &Workspace,
    body: BodyId,
    point_in_world: DVec3,
    out: &mut [f64],
) {
    let nv = model.nv();
    out[..3 * nv].iter_mut().for_each(|x| *x = 0.0);
    for_each_point_column(model, ws, body, BodyId::WORLD, point_in_world, |c, v| {
        for r in 0..3 {
            out[r * nv + c] = v[r];
        }
    });
}

/// Jacobian (6 × nv) of the body's spatial velocity in body coordinates, rows (angular,
/// linear): `v_body = J v`. Poses must be current.
pub fn body_jacobian(model: &Model, ws: &Workspace, body: BodyId, out: &mut [f64]) {
    let nv = model.nv();
    out[..6 * nv].iter_mut().for_each(|x| *x = 0.0);
    let x = ws.world_from_body_x[body.index()];
    for_each_ancestor_column(model, ws, body.index(), 0, |c, s| {
        let m = x.inv_apply_motion(s);
        for r in 0..6 {
            out[r * nv + c] = m.get(r);
        }
    });
}

/// Jacobian (3 × nv) of the world-frame centre-of-mass velocity. Poses must be current.
pub fn com_jacobian(model: &Model, ws: &Workspace, out: &mut [f64]) {
    let nv = model.nv();
    out[..3 * nv].iter_mut().for_each(|x| *x = 0.0);
    let total = model.total_mass();
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        let com = ws.world_from_body[i].transform_point(b.com);
        let w = b.mass / total;
        for_each_ancestor_column(model, ws, i, 0, |c, s| {
            let v = s.point_velocity(com);
            for r in 0..3 {
                out[r * nv + c] += w * v[r];
            }
        });
    }
}
