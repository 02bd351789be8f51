//! Analytic Jacobians against central finite differences on the joint manifold.

use glam::DVec3;
use sim_core::{BodyId, Workspace, com, jacobian, kinematics, scenes, spatial::quat_log};

use crate::{Rng, random_q};

/// Relative agreement of analytic and finite-difference Jacobians.
const JACOBIAN_AGREEMENT: f64 = 1e-6;
/// Finite-difference step along each joint direction.
const EPS: f64 = 1e-6;

#[test]
fn jacobians_match_finite_differences() {
    let model = scenes::ragdoll(0.0).unwrap().model;
    let nv = model.nv();
    let mut rng = Rng::new(11);
    let mut ws = Workspace::new(&model);
    let mut wp = Workspace::new(&model);
    let mut wm = Workspace::new(&model);
    let zero = vec![0.0; nv];
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        let q = random_q(&model, &mut rng);
        kinematics::update(&model, &q, &zero, &mut ws);
        for bi in 1..model.body_count() {
            let body = BodyId(bi as u32);
            let local = DVec3::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
            );
            let point = ws.world_from_body[bi].transform_point(local);
            let mut jp = vec![0.0; 3 * nv];
            let mut jb = vec![0.0; 6 * nv];
            let mut jc = vec![0.0; 3 * nv];
            jacobian::point_jacobian(&model, &ws, body, point, &mut jp);
            jacobian::body_jacobian(&model, &ws, body, &mut jb);
            jacobian::com_jacobian(&model, &ws, &mut jc);
            for c in 0..nv {
                let mut dir = zero.clone();
                dir[c] = 1.0;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                kinematics::integrate_positions(&model, &mut qp, &dir, EPS);
                kinematics::integrate_positions(&model, &mut qm, &dir, -EPS);
                kinematics::update(&model, &qp, &zero, &mut wp);
                kinematics::update(&model, &qm, &zero, &mut wm);
                let (tp, tm) = (wp.world_from_body[bi], wm.world_from_body[bi]);
                let dp = (tp.transform_point(local) - tm.transform_point(local)) / (2.0 * EPS);
                let r = ws.world_from_body[bi].rotation;
                let dlin = r.inverse() * (tp.translation - tm.translation) / (2.0 * EPS);
                let dang = quat_log(tm.rotation.inverse() * tp.rotation) / (2.0 * EPS);
                let dcom = (com::center_of_mass(&model, &wp) - com::center_of_mass(&model, &wm))
                    / (2.0 * EPS);
                for row in 0..3 {
                    let errs = [
                        (jp[row * nv + c] - dp[row]).abs(),
                        (jb[row * nv + c] - dang[row]).abs(),
                        (jb[(row + 3) * nv + c] - dlin[row]).abs(),
                        (jc[row * nv + c] - dcom[row]).abs(),
                    ];
                    for e in errs {
                        worst = worst.max(e);
                    }
                }
            }
        }
    }
    // Columns are O(1) (unit joint rates, metre-scale lever arms): absolute = relative here.
    println!("worst Jacobian error {worst:e}");
    assert!(worst < JACOBIAN_AGREEMENT, "worst {worst:e}");
}

#[test]
fn body_jacobian_reproduces_body_velocity() {
    let model = scenes::ragdoll(0.0).unwrap().model;
    let nv = model.nv();
    let mut rng = Rng::new(12);
    let q = random_q(&model, &mut rng);
    let v = crate::random_vec(nv, 1.0, &mut rng);
    let mut ws = Workspace::new(&model);
    kinematics::update(&model, &q, &v, &mut ws);
    let mut jb = vec![0.0; 6 * nv];
    for bi in 1..model.body_count() {
        jacobian::body_jacobian(&model, &ws, BodyId(bi as u32), &mut jb);
        let vb = ws.body_velocity[bi];
        for r in 0..6 {
            let jv: f64 = (0..nv).map(|c| jb[r * nv + c] * v[c]).sum();
            assert!((jv - vb.get(r)).abs() < 1e-12, "body {bi} row {r}");
        }
    }
    let mut jc = vec![0.0; 3 * nv];
    jacobian::com_jacobian(&model, &ws, &mut jc);
    let vc = com::center_of_mass_velocity(&model, &ws);
    for r in 0..3 {
        let jv: f64 = (0..nv).map(|c| jc[r * nv + c] * v[c]).sum();
        assert!((jv - vc[r]).abs() < 1e-12);
    }
}

#[test]
fn twist_columns_are_the_point_jacobian_and_the_body_jacobians_angular_rows_in_world_axes() {
    let model = scenes::ragdoll(0.0).unwrap().model;
    let nv = model.nv();
    let mut rng = Rng::new(13);
    let q = random_q(&model, &mut rng);
    let mut ws = Workspace::new(&model);
    kinematics::update(&model, &q, &vec![0.0; nv], &mut ws);
    let (mut jp, mut jb) = (vec![0.0; 3 * nv], vec![0.0; 6 * nv]);
    for bi in 1..model.body_count() {
        let body = BodyId(bi as u32);
        let point = ws.world_from_body[bi].transform_point(DVec3::new(0.1, -0.05, 0.02));
        jacobian::point_jacobian(&model, &ws, body, point, &mut jp);
        jacobian::body_jacobian(&model, &ws, body, &mut jb);
        let r = ws.world_from_body[bi].rotation;
        let mut seen = vec![false; nv];
        jacobian::for_each_twist_column(&model, &ws, body, BodyId::WORLD, point, |c, w, p| {
            seen[c] = true;
            let wb = r * DVec3::new(jb[c], jb[nv + c], jb[2 * nv + c]);
            let pj = DVec3::new(jp[c], jp[nv + c], jp[2 * nv + c]);
            assert!((w - wb).length() < 1e-12, "body {bi} column {c}");
            assert!((p - pj).length() < 1e-12, "body {bi} column {c}");
        });
        // Every column it skips is zero in both Jacobians.
        for c in (0..nv).filter(|&c| !seen[c]) {
            assert!((0..3).all(|row| jp[row * nv + c] == 0.0 && jb[row * nv + c] == 0.0));
        }
        // Below an ancestor: the same columns, less that ancestor's and those above it.
        let parent = model.bodies()[bi].parent;
        let above: Vec<usize> = (0..nv).filter(|&c| seen[c]).collect();
        let mut below = Vec::new();
        jacobian::for_each_twist_column(&model, &ws, body, parent, point, |c, _, _| {
            below.push(c);
        });
        let own =
            model.bodies()[bi].v_offset..model.bodies()[bi].v_offset + model.bodies()[bi].nv();
        if parent == BodyId::WORLD {
            assert_eq!(below.len(), above.len());
        } else {
            assert!(
                below.iter().all(|c| own.contains(c)),
                "body {bi}: {below:?}"
            );
            assert_eq!(below.len(), own.len(), "body {bi}");
        }
    }
}
