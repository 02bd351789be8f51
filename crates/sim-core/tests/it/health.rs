//! The health check: a resting ragdoll is healthy; a NaN, a runaway body, a spin and an energy
//! blow-up are each reported as such; a degenerate step gives a non-finite state the check
//! reports, never a panic (debug builds included).

use sim_core::{BodyId, HealthIssue, HealthLimits, scenes};

#[test]
fn a_falling_ragdoll_is_healthy_and_each_blow_up_is_named() {
    let limits = HealthLimits::default();
    let mut world = scenes::ragdoll(0.5).expect("built-in scene").world();
    for _ in 0..1500 {
        world.step(1e-3);
        assert_eq!(world.health(&limits), Ok(()), "t = {}", world.state().t);
    }

    let mut nan = world.clone();
    nan.state_mut().v[7] = f64::NAN;
    assert_eq!(
        nan.health(&limits),
        Err(HealthIssue::NonFinite {
            velocity: true,
            index: 7
        })
    );
    let mut nan = world.clone();
    nan.state_mut().q[2] = f64::INFINITY;
    assert_eq!(
        nan.health(&limits),
        Err(HealthIssue::NonFinite {
            velocity: false,
            index: 2
        })
    );

    // The pelvis (a free joint: angular then linear velocity in body axes) thrown at 60 m/s.
    let mut fast = world.clone();
    let mut v = fast.state().v.clone();
    v[3] = 60.0;
    fast.set_v(&v).expect("sizes");
    match fast.health(&limits) {
        Err(HealthIssue::Speed { body, m_s }) => {
            assert_eq!(body, BodyId(1));
            assert!((m_s - 60.0).abs() < 1.0, "{m_s}");
        }
        other => panic!("expected a speed issue, got {other:?}"),
    }
    let mut spin = world.clone();
    let mut v = spin.state().v.clone();
    v[6] = 600.0;
    spin.set_v(&v).expect("sizes");
    assert!(matches!(
        spin.health(&limits),
        Err(HealthIssue::Spin { .. })
    ));

    // Under every per-body bound, but the whole ragdoll moving at 40 m/s: 800 J/kg.
    let strict = HealthLimits {
        max_kinetic_energy_j_per_kg: 100.0,
        ..limits
    };
    let mut energetic = world.clone();
    let mut v = energetic.state().v.clone();
    v[3] = 20.0;
    energetic.set_v(&v).expect("sizes");
    assert_eq!(energetic.health(&limits), Ok(()));
    assert!(matches!(
        energetic.health(&strict),
        Err(HealthIssue::Energy { j_per_kg }) if j_per_kg > 100.0
    ));
}

#[test]
fn stepping_a_non_finite_state_does_not_panic_and_stays_flagged() {
    let limits = HealthLimits::default();
    let mut world = scenes::ragdoll(0.5).expect("built-in scene").world();
    world.state_mut().q[8] = f64::NAN;
    world.update_kinematics();
    for _ in 0..10 {
        world.step(1e-3);
    }
    assert!(matches!(
        world.health(&limits),
        Err(HealthIssue::NonFinite { .. })
    ));
}
