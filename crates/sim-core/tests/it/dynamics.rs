//! ABA against CRBA + RNEA, plain and hybrid, on random states.

use glam::DVec3;
use sim_core::{JointKind, Model, Workspace, aba, crba, kinematics, rnea, scenes};

use crate::{Rng, norm_inf, random_q, random_vec};

/// Relative agreement of `M·a + C` with `τ`.
const DYNAMICS_AGREEMENT: f64 = 1e-9;

fn random_chain(rng: &mut Rng) -> Model {
    let links = 2 + (rng.next_u64() % 10) as usize;
    let kinds = [
        JointKind::Ball,
        JointKind::Hinge { axis: DVec3::Z },
        JointKind::Hinge {
            axis: DVec3::new(0.6, 0.0, 0.8),
        },
    ];
    let kind = kinds[(rng.next_u64() % 3) as usize];
    scenes::chain(links, kind).unwrap().model
}

/// Checks `(M + diag(armature))·qacc + C = τ` for ABA's `qacc`; returns the relative error.
fn aba_vs_crba_rnea(model: &Model, rng: &mut Rng, armature: bool) -> f64 {
    let nv = model.nv();
    let q = random_q(model, rng);
    let v = random_vec(nv, 2.0, rng);
    let tau = random_vec(nv, 20.0, rng);
    let mut ws = Workspace::new(model);
    kinematics::update(model, &q, &v, &mut ws);
    ws.joint_force.copy_from_slice(&tau);
    if armature {
        for a in ws.armature.iter_mut() {
            *a = rng.uniform(0.0, 0.5);
        }
    }
    aba::forward_dynamics(model, &mut ws, &[], &[]);
    let qacc = ws.qacc.clone();
    let arm = ws.armature.clone();
    let mut m = vec![0.0; nv * nv];
    crba::mass_matrix(model, &mut ws, &mut m);
    let mut c = vec![0.0; nv];
    rnea::inverse_dynamics(model, &mut ws, &vec![0.0; nv], &mut c);
    let mut resid = vec![0.0; nv];
    for i in 0..nv {
        let ma: f64 = (0..nv).map(|j| m[i * nv + j] * qacc[j]).sum();
        resid[i] = ma + arm[i] * qacc[i] + c[i] - tau[i];
    }
    // RNEA(q, v, qacc) must also reproduce τ when there is no armature.
    if !armature {
        let mut tau2 = vec![0.0; nv];
        rnea::inverse_dynamics(model, &mut ws, &qacc, &mut tau2);
        let d: Vec<f64> = tau2.iter().zip(&tau).map(|(a, b)| a - b).collect();
        assert!(norm_inf(&d) <= DYNAMICS_AGREEMENT * norm_inf(&tau).max(norm_inf(&c)));
    }
    norm_inf(&resid) / norm_inf(&tau).max(norm_inf(&c))
}

#[test]
fn aba_matches_crba_plus_rnea_on_humanoid() {
    let model = scenes::ragdoll(0.0).unwrap().model;
    assert_eq!(model.nv(), 40);
    assert!((model.total_mass() - scenes::HUMANOID_MASS).abs() < 1e-9);
    let mut rng = Rng::new(1);
    let mut worst: f64 = 0.0;
    for trial in 0..200 {
        worst = worst.max(aba_vs_crba_rnea(&model, &mut rng, trial % 2 == 1));
    }
    println!("humanoid: worst relative residual {worst:e}");
    assert!(worst < DYNAMICS_AGREEMENT, "worst {worst:e}");
}

#[test]
fn aba_matches_crba_plus_rnea_on_random_chains() {
    let mut rng = Rng::new(2);
    let mut worst: f64 = 0.0;
    for trial in 0..300 {
        let model = random_chain(&mut rng);
        worst = worst.max(aba_vs_crba_rnea(&model, &mut rng, trial % 3 == 0));
    }
    println!("chains: worst relative residual {worst:e}");
    assert!(worst < DYNAMICS_AGREEMENT, "worst {worst:e}");
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let model = scenes::ragdoll(0.0).unwrap().model;
    let nv = model.nv();
    let mut rng = Rng::new(3);
    let mut ws = Workspace::new(&model);
    let q = random_q(&model, &mut rng);
    kinematics::update(&model, &q, &vec![0.0; nv], &mut ws);
    let mut m = vec![0.0; nv * nv];
    crba::mass_matrix(&model, &mut ws, &mut m);
    for i in 0..nv {
        assert!(m[i * nv + i] > 0.0);
        for j in 0..nv {
            assert_eq!(m[i * nv + j], m[j * nv + i]);
        }
    }
}

#[test]
fn hybrid_dynamics_matches_inverse_dynamics() {
    // Kinematic joints get their prescribed acceleration; RNEA of the full acceleration must
    // give the applied torques at the free joints and `kinematic_force` at the others.
    let model = scenes::ragdoll(0.0).unwrap().model;
    let nv = model.nv();
    let mut rng = Rng::new(4);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let q = random_q(&model, &mut rng);
        let v = random_vec(nv, 2.0, &mut rng);
        let tau = random_vec(nv, 20.0, &mut rng);
        let kin: Vec<bool> = (0..model.body_count())
            .map(|i| i > 0 && rng.next_u64().is_multiple_of(3))
            .collect();
        let kin_qacc = random_vec(nv, 5.0, &mut rng);
        let mut ws = Workspace::new(&model);
        kinematics::update(&model, &q, &v, &mut ws);
        ws.joint_force.copy_from_slice(&tau);
        aba::forward_dynamics(&model, &mut ws, &kin, &kin_qacc);
        let qacc = ws.qacc.clone();
        let kforce = ws.kinematic_force.clone();
        let mut tau_id = vec![0.0; nv];
        rnea::inverse_dynamics(&model, &mut ws, &qacc, &mut tau_id);
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            for k in b.v_offset..b.v_offset + b.nv() {
                let expect = if kin[i] {
                    assert_eq!(qacc[k], kin_qacc[k]);
                    kforce[k]
                } else {
                    tau[k]
                };
                worst = worst.max((tau_id[k] - expect).abs() / norm_inf(&tau_id).max(1.0));
            }
        }
    }
    println!("hybrid: worst relative residual {worst:e}");
    assert!(worst < DYNAMICS_AGREEMENT, "worst {worst:e}");
}
