//! CRBA — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 6 (composite-rigid-body
//! algorithm for the joint-space inertia matrix).

use glam::{DMat3, DVec3};

use crate::model::Model;
use crate::spatial::{SpatialInertia, SpatialTransform, rotate_symmetric, skew};
use crate::workspace::Workspace;

/// A rigid-body inertia by its parameters: mass `m` (kg), first moment `h = m c` (kg·m) and
/// rotational inertia about the frame's origin `Ī` (kg·m²). Sums and changes of frame of rigid
/// inertias stay rigid, so the composite pass works on these ten numbers instead of the 6×6
/// form (Featherstone 2008, §2.13 and §6.2: `I = [Ī, [h]×; [h]×ᵀ, m 1]`).
#[derive(Clone, Copy)]
struct Rigid {
    m: f64,
    h: DVec3,
    i_bar: DMat3,
}

impl Rigid {
    /// The parameters of a rigid-body spatial inertia (as `SpatialInertia::rigid` and
    /// [`Rigid::spatial`] build them: `ang_lin = [h]×`, `lin_lin = m 1`).
    fn of(i: &SpatialInertia) -> Rigid {
        debug_assert!(i.lin_lin.x_axis.y == 0.0 && i.lin_lin.x_axis.x == i.lin_lin.z_axis.z);
        let b = i.ang_lin; // [h]×
        Rigid {
            m: i.lin_lin.x_axis.x,
            h: DVec3::new(b.y_axis.z, b.z_axis.x, b.x_axis.y),
            i_bar: i.ang_ang,
        }
    }

    /// The same inertia in the parent's coordinates (`parent_from_body`: rotation `E`,
    /// origin `p`): `h' = E h + m p`, `Ī' = E Ī Eᵀ − ([E h]×[p]× + [p]×[E h]×) − m [p]×[p]×`
    /// (the parallel-axis theorem written without the centre of mass, so `m = 0` is fine).
    fn in_parent(&self, x: &SpatialTransform) -> Rigid {
        let (e, p) = (x.rot, x.pos);
        let eh = e * self.h;
        // [a]×[b]× = b aᵀ − (a·b) 1.
        let skew_skew =
            |a: DVec3, b: DVec3| outer(b, a) - DMat3::from_diagonal(DVec3::splat(a.dot(b)));
        Rigid {
            m: self.m,
            h: eh + p * self.m,
            i_bar: rotate_symmetric(&e, &self.i_bar)
                - skew_skew(eh, p)
                - skew_skew(p, eh)
                - skew_skew(p, p) * self.m,
        }
    }

    fn add(&mut self, o: &Rigid) {
        self.m += o.m;
        self.h += o.h;
        self.i_bar += o.i_bar;
    }

    fn spatial(&self) -> SpatialInertia {
        SpatialInertia {
            ang_ang: self.i_bar,
            ang_lin: skew(self.h),
            lin_lin: DMat3::from_diagonal(DVec3::splat(self.m)),
        }
    }
}

/// `a bᵀ`.
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Composite inertias `I^c_i` (each body with its whole subtree, in body coordinates) into
/// `ws.composite_inertia`: the backward pass of CRBA (Featherstone 2008, §6.2), on rigid-body
/// parameters (see `Rigid`; every body inertia of a model is rigid, and so is each sum).
/// Done once per pose: a second call before the next pose update returns at once.
pub fn composite_inertias(model: &Model, ws: &mut Workspace) {
    if ws.composites_valid {
        return;
    }
    ws.composites_valid = true;
    let bodies = model.bodies();
    ws.composite_inertia[1..].copy_from_slice(&model.inertias()[1..]);
    for i in (1..bodies.len()).rev() {
        let p = bodies[i].parent.index();
        if p != 0 {
            let child = Rigid::of(&ws.composite_inertia[i]).in_parent(&ws.parent_from_body[i]);
            let mut sum = Rigid::of(&ws.composite_inertia[p]);
            sum.add(&child);
            ws.composite_inertia[p] = sum.spatial();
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
    use super::*;
    use crate::scenes;

    #[test]
    fn rigid_composites_match_the_6x6_transform() {
        let mut world = scenes::ragdoll(1.0).expect("ragdoll builds").world();
        let mut q = world.state().q.clone();
        for (i, x) in q.iter_mut().enumerate().skip(7) {
            *x += 0.4 * ((i as f64) * 2.3).sin();
        }
        world.set_q(&q).expect("q has the model's length");
        let model = world.model().clone();
        let mut ws = world.workspace().clone();
        composite_inertias(&model, &mut ws);
        // The plain backward pass with `X* I X⁻¹` on the 6×6 form.
        let mut want = model.inertias().to_vec();
        for i in (1..model.body_count()).rev() {
            let p = model.bodies()[i].parent.index();
            if p != 0 {
                let ic = ws.parent_from_body[i].apply_inertia(&want[i]);
                want[p] += ic;
            }
        }
        for i in 1..model.body_count() {
            let (a, b) = (&ws.composite_inertia[i], &want[i]);
            let largest = |m: DMat3| {
                m.to_cols_array()
                    .iter()
                    .fold(0.0_f64, |a, x| a.max(x.abs()))
            };
            let scale = largest(b.ang_ang).max(largest(b.lin_lin));
            for (x, y) in [
                (a.ang_ang, b.ang_ang),
                (a.ang_lin, b.ang_lin),
                (a.lin_lin, b.lin_lin),
            ] {
                let err = largest(x - y);
                assert!(err <= 1e-13 * scale, "body {i}: {err} (scale {scale})");
            }
        }
    }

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
