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

use std::sync::Arc;

use glam::{DQuat, DVec3};
use mocap::{MotionCurve, Pose};
use sim_core::{JointKind, Model};

use crate::Character;
use crate::joint_map::BodyPose;
use crate::state_machine::StateMachine;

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

/// A character's reference: one fitted clip, or a state machine chaining clips, and scratch
/// space, evaluated allocation-free.
#[derive(Clone, Debug)]
pub struct Reference {
    source: Source,
    scratch: Pose,
}

/// Where the reference's mocap pose comes from.
#[derive(Clone, Debug)]
enum Source {
    /// One clip, played once; shared by clones (a crowd of one clip holds one copy of its
    /// knots, which keeps the crowd's working set in cache).
    Curve(Arc<MotionCurve>),
    /// Clips chained by a state machine, played without end.
    Machine(Box<StateMachine>),
}

/// Angular velocity and acceleration of a chain relative to its base, in the base frame, and
/// the chain's rotation.
fn chain_motion(chain: &[usize], pose: &Pose) -> (DQuat, DVec3, DVec3) {
    // One joint (most bodies): the loop's first turn, with the identity's products left out
    // (they are exact, so this is the same to the bit).
    if let [j] = *chain {
        return (
            pose.rotations[j].normalize(),
            pose.angular_velocities[j],
            pose.angular_accelerations[j],
        );
    }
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
        Reference {
            source: Source::Curve(Arc::new(curve)),
            scratch,
        }
    }

    /// A reference played by a state machine: each [`Reference::sample`] advances the machine
    /// to the sample's time, so sample at non-decreasing times (as a run does).
    pub fn from_machine(machine: StateMachine) -> Reference {
        let scratch = Pose::new(machine.num_joints());
        Reference {
            source: Source::Machine(Box::new(machine)),
            scratch,
        }
    }

    /// The clip's curve, for a reference of one clip.
    pub fn curve(&self) -> Option<&MotionCurve> {
        match &self.source {
            Source::Curve(c) => Some(c),
            Source::Machine(_) => None,
        }
    }

    /// The state machine, for a reference played by one.
    pub fn machine(&self) -> Option<&StateMachine> {
        match &self.source {
            Source::Machine(m) => Some(m),
            Source::Curve(_) => None,
        }
    }

    /// The state machine, to send it commands.
    pub fn machine_mut(&mut self) -> Option<&mut StateMachine> {
        match &mut self.source {
            Source::Machine(m) => Some(m),
            Source::Curve(_) => None,
        }
    }

    /// Duration of the reference, s: the clip's, or infinite for a state machine (give
    /// [`crate::track::TrackRun::run_for`] a time).
    pub fn duration_s(&self) -> f64 {
        match &self.source {
            Source::Curve(c) => c.duration_s(),
            Source::Machine(_) => f64::INFINITY,
        }
    }

    /// The mocap-joint pose at the last [`Reference::sample`].
    pub fn joint_pose(&self) -> &Pose {
        &self.scratch
    }

    /// Evaluates the reference of `character` at `t` seconds into `out`.
    pub fn sample(&mut self, character: &Character, t: f64, out: &mut BodyTargets) {
        match &mut self.source {
            Source::Curve(c) => c.evaluate_into(t, &mut self.scratch),
            Source::Machine(m) => {
                m.advance(t);
                m.evaluate_into(t, &mut self.scratch);
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CharacterParams;
    use crate::character::tests::test_skeleton;
    use mocap::{Clip, CurveOptions};

    /// A clip with smooth motion on every joint and a moving root.
    fn moving_clip(s: &mocap::Skeleton) -> Clip {
        let frames = 240;
        let mut c = Clip::rest(s, frames, 1.0 / 120.0);
        for f in 0..frames {
            let t = f as f64 / 120.0;
            for j in 0..s.len() {
                let a = 0.4 * (1.3 * t + j as f64).sin();
                let axis = DVec3::new((j as f64).sin(), 1.0, (j as f64 * 0.7).cos()).normalize();
                c.rotations[f * s.len() + j] = DQuat::from_axis_angle(axis, a);
            }
            c.translations[f * s.len()] =
                DVec3::new(0.3 * t, 0.95 + 0.02 * (3.0 * t).sin(), 0.1 * t * t);
        }
        c
    }

    #[test]
    fn body_velocities_and_accelerations_match_finite_differences() {
        let s = test_skeleton();
        let (model, ch) = Character::standalone(&s, &CharacterParams::default()).expect("builds");
        let curve = MotionCurve::fit(&moving_clip(&s), &CurveOptions::default()).expect("fits");
        let mut r = Reference::new(curve);
        let n = ch.body_count();
        let (mut at, mut lo, mut hi) = (
            BodyTargets::new(n),
            BodyTargets::new(n),
            BodyTargets::new(n),
        );
        let h = 1e-5;
        for &t in &[0.31, 0.77, 1.42] {
            r.sample(&ch, t, &mut at);
            r.sample(&ch, t - h, &mut lo);
            r.sample(&ch, t + h, &mut hi);
            for b in 1..n {
                // Ball joints: R(t+h) ≈ R(t-h)·exp(2h ω_body).
                let d = (lo.pose.rotations[b].inverse() * hi.pose.rotations[b]).to_scaled_axis()
                    / (2.0 * h);
                assert!(
                    (d - at.angular_velocity[b]).length() < 1e-5,
                    "body {b}: {d} vs {}",
                    at.angular_velocity[b]
                );
                let dd = (hi.angular_velocity[b] - lo.angular_velocity[b]) / (2.0 * h);
                assert!(
                    (dd - at.angular_acceleration[b]).length() < 1e-3 * (1.0 + dd.length()),
                    "body {b}"
                );
            }
            // Root: world rotation and body-axis velocities.
            let r0 = at.pose.root_rotation;
            let w = (lo.pose.root_rotation.inverse() * hi.pose.root_rotation).to_scaled_axis()
                / (2.0 * h);
            assert!(
                (w - at.angular_velocity[0]).length() < 1e-5,
                "root ω {w} vs {}",
                at.angular_velocity[0]
            );
            let v = r0.inverse() * (hi.pose.root_position - lo.pose.root_position) / (2.0 * h);
            assert!(
                (v - at.root_linear_velocity).length() < 1e-6,
                "root v {v} vs {}",
                at.root_linear_velocity
            );
            let a = (hi.root_linear_velocity - lo.root_linear_velocity) / (2.0 * h);
            assert!(
                (a - at.root_linear_acceleration).length() < 1e-3 * (1.0 + a.length()),
                "root a"
            );
        }
        let _ = model;
    }

    #[test]
    fn clones_share_the_curve_and_sample_alike() {
        let s = test_skeleton();
        let (_, ch) = Character::standalone(&s, &CharacterParams::default()).expect("builds");
        let curve = MotionCurve::fit(&moving_clip(&s), &CurveOptions::default()).expect("fits");
        let mut a = Reference::new(curve);
        let mut b = a.clone();
        let (ca, cb) = (a.curve().expect("a curve"), b.curve().expect("a curve"));
        assert!(std::ptr::eq(ca, cb), "one copy of the knots");
        let n = ch.body_count();
        let (mut ta, mut tb) = (BodyTargets::new(n), BodyTargets::new(n));
        a.sample(&ch, 0.6, &mut ta);
        b.sample(&ch, 0.6, &mut tb);
        assert_eq!(ta.pose.rotations, tb.pose.rotations);
        assert_eq!(ta.angular_velocity, tb.angular_velocity);
    }
}
