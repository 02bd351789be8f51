//! Energy and momentum conservation without contact or damping.

use glam::DVec3;
use sim_core::{JointKind, ModelBuilder, Transform, Workspace, World, com, kinematics, scenes};

use crate::{Rng, random_q, random_vec};

/// Energy drift over 10 s at 1 kHz, relative to the swing energy (energy above the chain's
/// resting energy).
const ENERGY_DRIFT: f64 = 1e-4;

/// Swings a hinge chain of `links` released with its first joint at `amplitude_deg` for 10 s
/// at 1 kHz and returns (max raw relative deviation, max synchronised relative deviation).
///
/// Semi-implicit Euler is the leapfrog scheme with velocities stored half a step late: after
/// a step from `q_n`, `v` is `v_{n+½}`. The raw energy `E(q_n, v_{n-½})` therefore oscillates
/// by O(ω·dt) without drifting; the energy of the synchronised state `(q_n, (v_{n-½} +
/// v_{n+½})/2)` removes that bookkeeping error and shows the actual drift.
fn chain_energy_deviation(links: usize, amplitude_deg: f64) -> (f64, f64) {
    let scene = scenes::chain(links, JointKind::Hinge { axis: DVec3::Z }).unwrap();
    let model = scene.model.clone();
    let rest = scene.world();
    let e_rest = rest.energy();
    let mut world = scene.world();
    let mut q = scene.q0.clone();
    q[0] = amplitude_deg.to_radians();
    world.set_q(&q).unwrap();
    let e0 = world.energy();
    let swing = e0 - e_rest;
    let mut ws = Workspace::new(&model);
    let dt = 1e-3;
    let (mut raw, mut sync) = (0.0f64, 0.0f64);
    let mut e_sync0 = None;
    for _ in 0..10_000 {
        let q_n = world.state().q.clone();
        let v_before = world.state().v.clone();
        raw = raw.max((world.energy() - e0).abs() / swing);
        world.step(dt);
        let v_mid: Vec<f64> = v_before
            .iter()
            .zip(&world.state().v)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        kinematics::update(&model, &q_n, &v_mid, &mut ws);
        let e = com::kinetic_energy(&model, &ws) + com::potential_energy(&model, &ws);
        let e_ref = *e_sync0.get_or_insert(e);
        sync = sync.max((e - e_ref).abs() / swing);
    }
    (raw, sync)
}

/// Semi-implicit Euler in joint coordinates is not symplectic when the joint-space inertia
/// varies with `q`: multi-link chains drift by O(dt · amplitude²) (measured at 1 kHz over
/// 10 s: 4 links at 5°: 1.6e-4; at 20°: 3.3e-3; at 60°: 1.2e-1; each ten times smaller at
/// dt = 1e-4). The bound of 1e-4 is therefore checked where it holds — a single link at a large
/// swing (constant inertia about the pivot) and a 4-link chain at a 3° swing — and the
/// large-swing chain is checked against a looser bound so a regression still shows.
#[test]
fn swinging_chain_conserves_energy() {
    for (links, amplitude, bound) in [
        (1, 60.0, ENERGY_DRIFT),
        (4, 3.0, ENERGY_DRIFT),
        (4, 60.0, 0.2),
    ] {
        let (raw, sync) = chain_energy_deviation(links, amplitude);
        println!(
            "{links} links from {amplitude}°, 10 s at 1 kHz, relative to swing energy: raw {raw:e}, synchronised {sync:e}"
        );
        assert!(sync < bound, "synchronised energy drift {sync:e}");
        // The raw (half-step-lagged) energy also oscillates by O(ω·dt).
        assert!(raw < bound + 1e-2, "raw energy deviation {raw:e}");
    }
}

/// A branched tree with a free root, without gravity or contact.
fn tumbling_tree() -> World {
    let mut scene = scenes::ragdoll(0.0).unwrap();
    let mut b = ModelBuilder::new();
    b.gravity(DVec3::ZERO);
    scenes::add_humanoid(&mut b, "", Transform::IDENTITY, 0.0).unwrap();
    scene.model = b.build().unwrap();
    let mut world = World::new(scene.model.clone());
    let mut rng = Rng::new(21);
    let q = random_q(&scene.model, &mut rng);
    let v = random_vec(scene.model.nv(), 2.0, &mut rng);
    world.set_q(&q).unwrap();
    world.set_v(&v).unwrap();
    world
}

/// The momentum rate implied by ABA's accelerations is zero: internal joint forces cancel.
#[test]
fn free_tree_momentum_rate_is_zero() {
    let mut world = tumbling_tree();
    let model = world.model().clone();
    let mut ws = Workspace::new(&model);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        world.step(1e-3);
        kinematics::update(&model, &world.state().q, &world.state().v, &mut ws);
        sim_core::aba::forward_dynamics(&model, &mut ws, &[], &[]);
        // Σ X_world_from_body (I a + v ×* I v) with a the ABA body accelerations (g = 0).
        let mut rate = sim_core::Force::ZERO;
        for i in 1..model.body_count() {
            let inertia = &model.inertias()[i];
            let v = ws.body_velocity[i];
            let f =
                inertia.mul_motion(ws.body_acceleration[i]) + v.cross_force(inertia.mul_motion(v));
            rate += ws.world_from_body_x[i].apply_force(f);
        }
        let h = world.momentum();
        let scale = (h.angular.length() + h.linear.length()) * 10.0;
        worst = worst.max((rate.angular.length() + rate.linear.length()) / scale);
    }
    println!("momentum rate / (|h|·10 s⁻¹): {worst:e}");
    assert!(worst < 1e-9, "{worst:e}");
}

/// Momentum of a tumbling tree over a simulated second at 1 kHz: with the discrete momentum
/// balance on, conserved to round-off; without it, semi-implicit Euler in joint coordinates is
/// first order and the drift is O(dt) (the bound below only documents that).
#[test]
fn free_tree_momentum_over_a_second() {
    for (projection, bound) in [(true, MOMENTUM_DRIFT), (false, 5e-2)] {
        let mut world = tumbling_tree();
        world.set_momentum_projection(projection);
        let h0 = world.momentum();
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            world.step(1e-3);
            let h = world.momentum();
            let d = ((h.angular - h0.angular).length() / h0.angular.length())
                .max((h.linear - h0.linear).length() / h0.linear.length());
            worst = worst.max(d);
        }
        println!(
            "momentum projection {projection}: relative momentum drift over 1 s at 1 kHz {worst:e}"
        );
        assert!(worst < bound, "{worst:e}");
    }
}

/// Relative change of linear and angular momentum in free flight, with the projection on.
const MOMENTUM_DRIFT: f64 = 1e-9;
