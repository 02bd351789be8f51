//! CRBA — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 6 (composite-rigid-body
//! algorithm for the joint-space inertia matrix).

use crate::model::Model;
use crate::workspace::Workspace;

/// Joint-space inertia matrix `M(q)` at the current poses in `ws`, written row-major into
/// `mass_matrix` (`nv × nv`). Uses `composite_inertia` of `ws` as scratch.
pub fn mass_matrix(model: &Model, ws: &mut Workspace, mass_matrix: &mut [f64]) {
    let bodies = model.bodies();
    let nv = model.nv();
    mass_matrix.iter_mut().for_each(|x| *x = 0.0);
    ws.composite_inertia[1..].copy_from_slice(&model.inertias()[1..]);
    for i in (1..bodies.len()).rev() {
        let p = bodies[i].parent.index();
        if p != 0 {
            let ic = ws.parent_from_body[i].apply_inertia(&ws.composite_inertia[i]);
            ws.composite_inertia[p] += ic;
        }
    }
    for i in 1..bodies.len() {
        let body = &bodies[i];
        for k in 0..body.nv() {
            let row = body.v_offset + k;
            // F = Ic S_k, carried up the tree; each ancestor joint j gets S_jᵀ F.
            let mut f = ws.composite_inertia[i].mul_motion(model.axes()[row]);
            let mut j = i;
            loop {
                let bj = &bodies[j];
                for l in 0..bj.nv() {
                    let col = bj.v_offset + l;
                    let m = model.axes()[col].dot(f);
                    mass_matrix[row * nv + col] = m;
                    mass_matrix[col * nv + row] = m;
                }
                let p = bj.parent.index();
                if p == 0 {
                    break;
                }
                f = ws.parent_from_body[j].apply_force(f);
                j = p;
            }
        }
    }
}
