//! A tracking character as MuJoCo MJCF: the character's model on the ground plane, posed at the
//! run's current state, with a position servo per joint degree of freedom at the tracking
//! gains, for running the same character in MuJoCo (`puppetry export-mjcf`).

use sim_core::JointKind;
use sim_core::mjcf::{self, MjcfError, MjcfOptions, Servo};

use crate::track::TrackRun;

/// The servo gains of `run`'s tracking at its current pose, one per degree of freedom:
/// `kp = k'·I·g` and `kv = b'·I·g`, with `I` the joint-space inertia diagonal (the subtree's
/// moment of inertia about the joint's axis, as [`crate::tracking`] computes it every step;
/// here frozen at the current pose) and `g` the body's group multiplier times its gain scale.
/// The root's free joint and bodies played kinematically get zero gains.
pub fn servo_gains(run: &mut TrackRun) -> Vec<Servo> {
    let nv = run.world.model().nv();
    let mut inertia = vec![0.0; nv];
    run.world.joint_inertia_diagonal(&mut inertia);
    let mut servos = vec![Servo::default(); nv];
    let params = run.options.tracking;
    let character = &run.character;
    for b in 1..character.body_count() {
        let body = run.world.model().body(character.body_id(b));
        if matches!(body.joint, JointKind::Fixed | JointKind::Free) || !run.dynamic[b] {
            continue;
        }
        let scale = params.groups.of(character.plan.bodies[b].part.group()) * run.gain_scale[b];
        for k in body.v_offset..body.v_offset + body.nv() {
            servos[k] = Servo {
                kp: params.stiffness * inertia[k] * scale,
                kv: params.damping * inertia[k] * scale,
            };
        }
    }
    servos
}

/// MJCF of `run`'s world at its current state: ground plane and contact on, the run's `dt`,
/// MuJoCo's default Euler integrator, the pose as MuJoCo's reference configuration and the
/// servos of [`servo_gains`] holding it with `ctrl = 0` (see [`mjcf::export_with_servos`] for
/// how ball joints are written).
pub fn character_mjcf(run: &mut TrackRun) -> Result<String, MjcfError> {
    let servos = servo_gains(run);
    let options = MjcfOptions {
        contact: true,
        damping: true,
        actuators: false,
        timestep: run.options.dt,
    };
    let q = run.world.state().q.clone();
    mjcf::export_with_servos(run.world.model(), &q, &options, &servos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::full_stack_options;

    #[test]
    fn the_idle_character_exports_with_a_servo_per_joint_dof_at_the_tracking_gains() {
        let mut run = crate::test_skeletons::idle_run(full_stack_options(1.0 / 240.0));
        let servos = servo_gains(&mut run);
        let nv = run.world.model().nv();
        assert_eq!(servos.len(), nv);
        // The free root (6 DoF) has none; every other DoF has k = k'·I with I > 0.
        assert!(servos[..6].iter().all(|s| *s == Servo::default()));
        let k = run.options.tracking.stiffness;
        let b = run.options.tracking.damping;
        for s in &servos[6..] {
            assert!(s.kp > 0.0 && (s.kv / s.kp - b / k).abs() < 1e-12, "{s:?}");
        }
        let xml = character_mjcf(&mut run).expect("exports");
        assert_eq!(xml.matches("<position ").count(), nv - 6);
        assert!(xml.contains("timestep=\"0.004166666666666667\""));
        assert!(xml.contains("type=\"plane\""));
        assert!(!xml.contains("contact=\"disable\""));
    }
}
