//! CRBA — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 6 (composite-rigid-body
//! algorithm for the joint-space inertia matrix).

use crate::model::Model;
use crate::workspace::Workspace;

/// Composite inertias `I^c_i` (each body with its whole subtree, in body coordinates) into
/// `ws.composite_inertia`: the backward pass of CRBA (Featherstone 2008, §6.2).
fn composite_inertias(model: &Model, ws: &mut Workspace) {
    let bodies = model.bodies();
    ws.composite_inertia[1..].copy_from_slice(&model.inertias()[1..]);
    for i in (1..bodies.len()).rev() {
        let p = bodies[i].parent.index();
        if p != 0 {
            let ic = ws.parent_from_body[i].apply_inertia(&ws.composite_inertia[i]);
            ws.composite_inertia[p] += ic;
        }
    }
}

/// Joint-space inertia matrix `M(q)` at the current poses in `ws`, written row-major into
/// `mass_matrix` (`nv × nv`). Uses `composite_inertia` of `ws` as scratch.
pub fn mass_matrix(model: &Model, ws: &mut Workspace, mass_matrix: &mut [f64]) {
    let bodies = model.bodies();
    let nv = model.nv();
    mass_matrix.iter_mut().for_each(|x| *x = 0.0);
    composite_inertias(model, ws);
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

/// The diagonal of `M(q)`, `M_kk = S_kᵀ I^c S_k`: the moment of inertia of the subtree below each
/// degree of freedom about its own axis, with every other joint held still (kg·m², or kg for
/// free-joint translation). O(n), allocation-free; written into `out` (`nv`).
pub fn mass_matrix_diagonal(model: &Model, ws: &mut Workspace, out: &mut [f64]) {
    composite_inertias(model, ws);
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        let ic = &ws.composite_inertia[i];
        for k in body.v_offset..body.v_offset + body.nv() {
            // A unit axis e_j (ball and free joints) picks the diagonal entry j of I^c; the
            // product by zeros and ones below gives the same number.
            out[k] = match model.unit_axes()[k] {
                Some(j) => ic.column(j as usize).get(j as usize),
                None => {
                    let s = model.axes()[k];
                    s.dot(ic.mul_motion(s))
                }
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scenes;

    #[test]
    fn mass_matrix_diagonal_is_the_diagonal_of_the_mass_matrix() {
        let mut world = scenes::ragdoll(1.0).expect("ragdoll builds").world();
        // A bent pose, so the diagonal depends on the configuration.
        let mut q = world.state().q.clone();
        for (i, x) in q.iter_mut().enumerate().skip(7) {
            *x += 0.3 * ((i as f64) * 1.7).sin();
        }
        world.set_q(&q).expect("q has the model's length");
        let nv = world.model().nv();
        let m = world.mass_matrix();
        let mut d = vec![0.0; nv];
        world.joint_inertia_diagonal(&mut d);
        for k in 0..nv {
            let want = m[k * nv + k];
            assert!(
                (d[k] - want).abs() <= 1e-12 * want.abs().max(1.0),
                "dof {k}: {} vs {want}",
                d[k]
            );
        }
    }
}
