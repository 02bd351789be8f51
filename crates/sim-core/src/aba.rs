//! ABA — Featherstone (2008), Rigid Body Dynamics Algorithms, ch. 7 (articulated-body
//! algorithm), with the hybrid-dynamics extension of ch. 9 (§9.2): joints marked kinematic
//! follow a given acceleration and the others get theirs from their torques.
//!
//! The joint-space diagonal `armature` is added to each `D = Sᵀ U`; it is how implicit joint
//! damping and stable PD enter (see `integrate.rs`).

use glam::{DMat3, DVec3};

use crate::kinematics::BALL_AXES as BALL;
use crate::model::Model;
use crate::spatial::{Force, Motion, SpatialInertia, transpose_mul};
use crate::workspace::Workspace;

/// Forward (hybrid) dynamics. Reads from `ws` the current kinematics, `external_force`
/// (world coordinates), `joint_force` (τ) and `armature`; writes `qacc` and, for joints
/// with `kinematic[i]`, sets their acceleration to `kinematic_qacc` and the joint force
/// realising it into `kinematic_force`.
///
/// `kinematic` has one flag per body (or is empty for plain ABA); `kinematic_qacc` has `nv`
/// entries (or is empty).
#[allow(non_snake_case)] // Book symbols: IA, pA, U, D, u, S.
pub fn forward_dynamics(
    model: &Model,
    ws: &mut Workspace,
    kinematic: &[bool],
    kinematic_qacc: &[f64],
) {
    let bodies = model.bodies();
    let nb = bodies.len();
    // Pass 1: rigid-body inertias and bias forces (velocities come from kinematics).
    for i in 1..nb {
        let I = &model.inertias()[i];
        let v = ws.body_velocity[i];
        ws.articulated_inertia[i] = *I;
        ws.bias_force[i] = v.cross_force(I.mul_motion(v));
        if ws.external_force[i] != Force::ZERO {
            let f_ext = ws.world_from_body_x[i].inv_apply_force(ws.external_force[i]);
            ws.bias_force[i] -= f_ext;
        }
    }
    // Pass 2: articulated inertias, leaves to root.
    for i in (1..nb).rev() {
        let body = &bodies[i];
        let (o, p) = (body.v_offset, body.parent.index());
        // Per-joint slices (length n ≤ 6) keep the small loops free of bounds checks.
        let S = &model.axes()[o..o + body.nv()];
        let n = S.len();
        assert!(n <= 6);
        let c = ws.bias_acceleration[i];
        let mut IA = ws.articulated_inertia[i];
        let mut pA = ws.bias_force[i];
        let unit = &model.unit_axes()[o..o + n];
        if kinematic.get(i).copied().unwrap_or(false) {
            // Prescribed motion: the body is rigidly driven, so its full inertia is passed on.
            let mut a_j = c;
            for (s, qdd) in S.iter().zip(&kinematic_qacc[o..o + n]) {
                a_j += s.scale(*qdd);
            }
            pA += IA.mul_motion(a_j);
        } else if unit == BALL {
            // A ball joint, S = [1; 0]: with IA = [A B; Bᵀ C], U = IA S = [A; Bᵀ] and
            // D = A + Λ (Λ the diagonal armature), so IA − U D⁻¹ Uᵀ = [A − A D⁻¹A, B − A D⁻¹B;
            // ·, C − Bᵀ D⁻¹B] and U D⁻¹ u = [A y; Bᵀ y] with y = D⁻¹ u. With A = D − Λ the first
            // two blocks are Λ − Λ D⁻¹ Λ and Λ D⁻¹ B: scalings instead of 3×3 products, and no
            // cancellation between A and A D⁻¹ A when the armature is small.
            let (A, B, C) = (IA.ang_ang, IA.ang_lin, IA.lin_lin);
            let arm = &ws.armature[o..o + 3];
            let lam = DVec3::new(arm[0], arm[1], arm[2]);
            let D_inv = (A + DMat3::from_diagonal(lam)).inverse();
            let tau = &ws.joint_force[o..o + 3];
            let u = DVec3::new(tau[0], tau[1], tau[2]) - pA.angular;
            for k in 0..3 {
                ws.u_cols[o + k] = IA.column(k);
                ws.u[o + k] = u[k];
            }
            ws.d_inv3[i] = D_inv;
            if p == 0 {
                continue;
            }
            let DB = D_inv * B;
            let y = D_inv * u;
            let scale_rows =
                |m: DMat3| DMat3::from_cols(m.x_axis * lam, m.y_axis * lam, m.z_axis * lam);
            let lam_d_lam = DMat3::from_cols(
                D_inv.x_axis * (lam * lam.x),
                D_inv.y_axis * (lam * lam.y),
                D_inv.z_axis * (lam * lam.z),
            );
            IA = SpatialInertia {
                ang_ang: DMat3::from_diagonal(lam) - lam_d_lam,
                ang_lin: scale_rows(DB),
                lin_lin: C - B.transpose() * DB,
            };
            pA += IA.mul_motion(c);
            pA += Force::new(A * y, transpose_mul(&B, y));
        } else {
            let U = &mut ws.u_cols[o..o + n];
            let u = &mut ws.u[o..o + n];
            let (tau, armature) = (&ws.joint_force[o..o + n], &ws.armature[o..o + n]);
            // Unit axes (ball and free joints) pick columns and components instead of
            // multiplying by zeros and ones; the results are identical.
            for k in 0..n {
                U[k] = match unit[k] {
                    Some(j) => IA.column(j as usize),
                    None => IA.mul_axis(S[k]),
                };
            }
            let mut D = [[0.0; 6]; 6];
            for k in 0..n {
                for l in 0..n {
                    D[k][l] = match unit[k] {
                        Some(j) => U[l].get(j as usize),
                        None => S[k].dot(U[l]),
                    };
                }
                D[k][k] += armature[k];
                u[k] = tau[k]
                    - match unit[k] {
                        Some(j) => pA.get(j as usize),
                        None => S[k].dot(pA),
                    };
            }
            invert_spd(&mut D, n);
            ws.d_inv[i] = D;
            if p == 0 {
                continue; // A root's articulated inertia is not needed by the world.
            }
            // IA − U D⁻¹ Uᵀ and pA + IA c + U D⁻¹ u (Featherstone eqs. 7.43–7.44).
            let mut y = [0.0; 6];
            for k in 0..n {
                let mut w = Force::ZERO;
                for l in 0..n {
                    w += U[l].scale(D[k][l]);
                    y[k] += D[k][l] * u[l];
                }
                IA.sub_outer(U[k], w, 1.0);
            }
            pA += IA.mul_motion(c);
            for k in 0..n {
                pA += U[k].scale(y[k]);
            }
        }
        if p != 0 {
            let X = ws.parent_from_body[i];
            let IA_p = X.apply_inertia(&IA);
            ws.articulated_inertia[p] += IA_p;
            let pA_p = X.apply_force(pA);
            ws.bias_force[p] += pA_p;
        }
    }
    // Pass 3: accelerations, root to leaves. The world accelerates at −g (gravity trick).
    ws.body_acceleration[0] = Motion::new(DVec3::ZERO, -model.gravity);
    for i in 1..nb {
        let body = &bodies[i];
        let (o, p) = (body.v_offset, body.parent.index());
        let S = &model.axes()[o..o + body.nv()];
        let n = S.len();
        assert!(n <= 6);
        let mut a = ws.parent_from_body[i].inv_apply_motion(ws.body_acceleration[p])
            + ws.bias_acceleration[i];
        let qacc = &mut ws.qacc[o..o + n];
        let kinematic_force = &mut ws.kinematic_force[o..o + n];
        if kinematic.get(i).copied().unwrap_or(false) {
            qacc.copy_from_slice(&kinematic_qacc[o..o + n]);
            for k in 0..n {
                a += S[k].scale(qacc[k]);
            }
            let f = ws.articulated_inertia[i].mul_motion(a) + ws.bias_force[i];
            for k in 0..n {
                kinematic_force[k] = S[k].dot(f);
            }
        } else if &model.unit_axes()[o..o + n] == BALL {
            // D⁻¹ (u − Uᵀ a) with the 3×3 D⁻¹ of pass 2, and S q̈ is q̈ itself: the same sums in
            // the same order as the general case below.
            let (U, u) = (&ws.u_cols[o..o + 3], &ws.u[o..o + 3]);
            let r = DVec3::new(
                u[0] - U[0].linear.dot(a.linear) - U[0].angular.dot(a.angular),
                u[1] - U[1].linear.dot(a.linear) - U[1].angular.dot(a.angular),
                u[2] - U[2].linear.dot(a.linear) - U[2].angular.dot(a.angular),
            );
            let qdd = ws.d_inv3[i] * r;
            qacc.copy_from_slice(&qdd.to_array());
            kinematic_force.iter_mut().for_each(|f| *f = 0.0);
            a.angular += qdd;
        } else {
            let (U, u) = (&ws.u_cols[o..o + n], &ws.u[o..o + n]);
            let mut r = [0.0; 6];
            for k in 0..n {
                r[k] = u[k] - U[k].linear.dot(a.linear) - U[k].angular.dot(a.angular);
            }
            let D_inv = &ws.d_inv[i];
            for k in 0..n {
                let qdd: f64 = (0..n).map(|l| D_inv[k][l] * r[l]).sum();
                qacc[k] = qdd;
                kinematic_force[k] = 0.0;
            }
            for k in 0..n {
                a += S[k].scale(qacc[k]);
            }
        }
        ws.body_acceleration[i] = a;
    }
}

/// Inverts the symmetric positive-definite top-left `n×n` block of `m` in place
/// (Cholesky factorisation, then the inverse from the factor). `n ≤ 6`.
pub(crate) fn invert_spd(m: &mut [[f64; 6]; 6], n: usize) {
    match n {
        0 => return,
        1 => {
            m[0][0] = 1.0 / m[0][0];
            return;
        }
        3 => {
            // Ball joints: the closed-form (cofactor) inverse is cheaper than Cholesky.
            let a = glam::DMat3::from_cols_array_2d(&[
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ]);
            // A block that is not positive definite (a degenerate or already non-finite
            // state) gives a non-finite or runaway inverse, which `World::health` reports:
            // bad input must not panic, even in a debug build.
            let inv = a.inverse().to_cols_array_2d();
            for (i, col) in inv.iter().enumerate() {
                for (j, x) in col.iter().enumerate() {
                    m[j][i] = *x;
                }
            }
            return;
        }
        _ => {}
    }
    // m = L Lᵀ.
    let mut l = [[0.0; 6]; 6];
    for j in 0..n {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // d ≤ 0 (not positive definite) makes the factor NaN or infinite: see above.
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..n {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    // L⁻¹ (lower triangular), then m⁻¹ = L⁻ᵀ L⁻¹.
    let mut li = [[0.0; 6]; 6];
    for i in 0..n {
        li[i][i] = 1.0 / l[i][i];
        for j in 0..i {
            let mut s = 0.0;
            for k in j..i {
                s -= l[i][k] * li[k][j];
            }
            li[i][j] = s / l[i][i];
        }
    }
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (i..n).map(|k| li[k][i] * li[k][j]).sum();
            m[i][j] = s;
            m[j][i] = s;
        }
    }
}
