//! The reference motion in the character's joint terms: pose, velocity and acceleration of
//! every body at any time, from a spline-fitted [`MotionCurve`].
//!
//! Velocities compose along each body's chain of mocap joints. With `A_{i-1}` the product of the
//! chain's rotations before joint `i` and `ω_i`, `α_i` the joint's angular velocity and
//! acceleration relative to its parent (in the parent's frame, as the curve gives them), the
//! body's angular velocity relative to its parent body, in the parent body's frame, is
//! `Ω = Σ A_{i-1} ω_i`, and `Ω̇ = Σ (A_{i-1} α_i + W_{i-1} × A_{i-1} ω_i)` with
//! `W_{i-1} = Σ_{m<i} A_{m-1} ω_m`. sim-core's ball joints take body-axis angular velocity,
//! `R⁻¹ Ω`, whose derivative is `R⁻¹ Ω̇` (the `Ω × Ω` term vanishes). The root's world position
//! `p = Σ A_{i-1} t_i` over the root chain differentiates the same way; its free joint takes the
//! body-axis linear velocity `R⁻¹ ṗ`, whose derivative is `R⁻¹ (p̈ − Ω × ṗ)`.

use glam::{DQuat, DVec3};
use mocap::{MotionCurve, Pose};
use sim_core::{JointKind, Model};

use crate::Character;
use crate::joint_map::BodyPose;

/// Reference state of a character's bodies at one instant, in sim-core's joint conventions.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyTargets {
    /// Pose (root world pose and joint rotations).
    pub pose: BodyPose,
    /// Per body: angular velocity relative to the parent body in body axes, rad/s (root:
    /// world angular velocity in body axes).
    pub angular_velocity: Vec<DVec3>,
    /// Per body: time derivative of `angular_velocity`, rad/s².
    pub angular_acceleration: Vec<DVec3>,
    /// Root: linear velocity of the root joint in body axes, m/s.
    pub root_linear_velocity: DVec3,
    /// Root: time derivative of `root_linear_velocity`, m/s².
    pub root_linear_acceleration: DVec3,
}

impl BodyTargets {
    /// Zero targets for `bodies` bodies.
    pub fn new(bodies: usize) -> BodyTargets {
        BodyTargets {
            pose: BodyPose::identity(bodies),
            angular_velocity: vec![DVec3::ZERO; bodies],
            angular_acceleration: vec![DVec3::ZERO; bodies],
            root_linear_velocity: DVec3::ZERO,
            root_linear_acceleration: DVec3::ZERO,
        }
    }
}

/// A character's reference: the fitted curve and scratch space, evaluated allocation-free.
#[derive(Clone, Debug)]
pub struct Reference {
    /// The fitted motion.
    pub curve: MotionCurve,
    scratch: Pose,
}

/// Angular velocity and acceleration of a chain relative to its base, in the base frame, and
/// the chain's rotation.
fn chain_motion(chain: &[usize], pose: &Pose) -> (DQuat, DVec3, DVec3) {
    let mut a = DQuat::IDENTITY;
    let mut w = DVec3::ZERO;
    let mut wd = DVec3::ZERO;
    for &j in chain {
        let wj = a * pose.angular_velocities[j];
        wd += a * pose.angular_accelerations[j] + w.cross(wj);
        w += wj;
        a = (a * pose.rotations[j]).normalize();
    }
    (a, w, wd)
}

impl Reference {
    /// A reference following `curve`.
    pub fn new(curve: MotionCurve) -> Reference {
        let scratch = curve.new_pose();
        Reference { curve, scratch }
    }

    /// Duration of the reference, s.
    pub fn duration_s(&self) -> f64 {
        self.curve.duration_s()
    }

    /// The mocap-joint pose at the last [`Reference::sample`].
    pub fn joint_pose(&self) -> &Pose {
        &self.scratch
    }

    /// Evaluates the reference of `character` at `t` seconds into `out`.
    pub fn sample(&mut self, character: &Character, t: f64, out: &mut BodyTargets) {
        self.curve.evaluate_into(t, &mut self.scratch);
        let pose = &self.scratch;
        character
            .map
            .to_bodies(&pose.rotations, &pose.translations, &mut out.pose);
        let n = character.body_count();
        out.angular_velocity.resize(n, DVec3::ZERO);
        out.angular_acceleration.resize(n, DVec3::ZERO);
        for (b, body) in character.plan.bodies.iter().enumerate() {
            let (r, w, wd) = chain_motion(&body.chain, pose);
            let inv = r.inverse();
            out.angular_velocity[b] = inv * w;
            out.angular_acceleration[b] = inv * wd;
            if b == 0 {
                // Root position p = Σ A_{i-1} t_i, differentiated term by term.
                let mut a = DQuat::IDENTITY;
                let (mut ww, mut wwd) = (DVec3::ZERO, DVec3::ZERO);
                let (mut pd, mut pdd) = (DVec3::ZERO, DVec3::ZERO);
                for &j in &body.chain {
                    let at = a * pose.translations[j];
                    let atd = a * pose.linear_velocities[j];
                    let atdd = a * pose.linear_accelerations[j];
                    pd += ww.cross(at) + atd;
                    pdd += wwd.cross(at) + ww.cross(ww.cross(at)) + 2.0 * ww.cross(atd) + atdd;
                    let wj = a * pose.angular_velocities[j];
                    wwd += a * pose.angular_accelerations[j] + ww.cross(wj);
                    ww += wj;
                    a = (a * pose.rotations[j]).normalize();
                }
                out.root_linear_velocity = inv * pd;
                out.root_linear_acceleration = inv * (pdd - w.cross(pd));
            }
        }
    }
}

impl Character {
    /// Writes the reference velocities (`targets`) into `v` of `model` (this character only).
    pub fn write_v(&self, model: &Model, targets: &BodyTargets, v: &mut [f64]) {
        self.write_rates(
            model,
            &targets.angular_velocity,
            targets.root_linear_velocity,
            v,
        );
    }

    /// Writes the reference accelerations (`targets`) into `qacc` of `model` (this character only).
    pub fn write_qacc(&self, model: &Model, targets: &BodyTargets, qacc: &mut [f64]) {
        self.write_rates(
            model,
            &targets.angular_acceleration,
            targets.root_linear_acceleration,
            qacc,
        );
    }

    fn write_rates(&self, model: &Model, angular: &[DVec3], root_linear: DVec3, out: &mut [f64]) {
        for b in 0..self.body_count() {
            let body = model.body(self.body_id(b));
            let o = body.v_offset;
            match body.joint {
                JointKind::Free => {
                    out[o..o + 3].copy_from_slice(&angular[b].to_array());
                    out[o + 3..o + 6].copy_from_slice(&root_linear.to_array());
                }
                JointKind::Ball => out[o..o + 3].copy_from_slice(&angular[b].to_array()),
                JointKind::Hinge { axis } => out[o] = angular[b].dot(axis),
                JointKind::Fixed => {}
            }
        }
    }
}
