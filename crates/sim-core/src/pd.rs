//! Stable PD servos — Tan, Liu & Turk (2011), "Stable Proportional-Derivative Controllers",
//! IEEE CG&A 31(4) — and implicit joint damping, both folded into ABA as a diagonal
//! joint-space "armature".
//!
//! With semi-implicit Euler (`v' = v + dt·a`, `q' = q ⊕ dt·v'`) the servo is evaluated at the
//! *next* state: `τ = kp·(q̄ − q') + kd·(v̄ − v')` with `q' ≈ q + dt·v + dt²·a` and
//! `v' = v + dt·a`. Moving the `a` terms to the left adds `dt·kd + dt²·kp` to the diagonal of
//! the joint-space inertia and leaves `τ_pd = kp·(q̄ − q − dt·v) + kd·(v̄ − v)`. Passive damping
//! `τ = −d·v'` adds `dt·d` and leaves `−d·v`. Ball and free joints measure `q̄ − q` with the
//! quaternion logarithm, in body axes (the axes of their velocity coordinates).

use glam::DVec3;

use crate::kinematics::read_quat;
use crate::model::{BodyId, JointKind, Model};
use crate::spatial::quat_log;

/// PD targets and gains, per joint coordinate. Gains persist between steps; zero gains
/// switch a coordinate's servo off. The arrays have fixed lengths (`nq` for positions, `nv`
/// for the rest) and are reached as slices.
#[derive(Clone, Debug, PartialEq)]
pub struct PdTargets {
    q_target: Vec<f64>,
    v_target: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
}

impl PdTargets {
    /// Targets at the neutral pose with zero gains.
    pub fn new(model: &Model) -> Self {
        Self {
            q_target: model.neutral_q(),
            v_target: vec![0.0; model.nv()],
            kp: vec![0.0; model.nv()],
            kd: vec![0.0; model.nv()],
        }
    }

    /// Target positions, `nq` (same layout as `State::q`).
    pub fn q_target(&self) -> &[f64] {
        &self.q_target
    }

    /// Mutable target positions, `nq`.
    pub fn q_target_mut(&mut self) -> &mut [f64] {
        &mut self.q_target
    }

    /// Target velocities, `nv`.
    pub fn v_target(&self) -> &[f64] {
        &self.v_target
    }

    /// Mutable target velocities, `nv`.
    pub fn v_target_mut(&mut self) -> &mut [f64] {
        &mut self.v_target
    }

    /// Stiffness per degree of freedom, `nv`, N·m/rad (N/m for free-joint translation).
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }

    /// Mutable stiffness per degree of freedom, `nv`.
    pub fn kp_mut(&mut self) -> &mut [f64] {
        &mut self.kp
    }

    /// Damping per degree of freedom, `nv`, N·m·s/rad (N·s/m).
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }

    /// Mutable damping per degree of freedom, `nv`.
    pub fn kd_mut(&mut self) -> &mut [f64] {
        &mut self.kd
    }
}

/// Position error `q̄ − q` of one joint in its velocity coordinates, written to `out[..nv]`.
pub fn position_error(kind: &JointKind, q: &[f64], q_target: &[f64], out: &mut [f64]) {
    match kind {
        JointKind::Free => {
            let r = read_quat(q, 3);
            let e = quat_log(r.inverse() * read_quat(q_target, 3));
            let dp = DVec3::new(q_target[0] - q[0], q_target[1] - q[1], q_target[2] - q[2]);
            let lin = r.inverse() * dp;
            out[..3].copy_from_slice(&e.to_array());
            out[3..6].copy_from_slice(&lin.to_array());
        }
        JointKind::Ball => {
            let e = quat_log(read_quat(q, 0).inverse() * read_quat(q_target, 0));
            out[..3].copy_from_slice(&e.to_array());
        }
        JointKind::Hinge { .. } => out[0] = q_target[0] - q[0],
        JointKind::Fixed => {}
    }
}

/// Adds stable-PD and passive-damping torques to `joint_force` and their implicit terms to
/// `armature` (both `nv`), for step `dt` (s).
pub fn add_servo_forces(
    model: &Model,
    q: &[f64],
    v: &[f64],
    pd: &PdTargets,
    dt: f64,
    joint_force: &mut [f64],
    armature: &mut [f64],
) {
    for body in &model.bodies()[1..] {
        let (n, o, oq) = (body.nv(), body.v_offset, body.q_offset);
        if body.damping > 0.0 {
            for k in o..o + n {
                joint_force[k] -= body.damping * v[k];
                armature[k] += dt * body.damping;
            }
        }
        if (o..o + n).all(|k| pd.kp[k] == 0.0 && pd.kd[k] == 0.0) {
            continue;
        }
        let mut e = [0.0; 6];
        // A damping-only servo (kp = 0, as the tracker's explicit mode sets) multiplies the
        // position error by zero: skip the quaternion logarithm.
        if (o..o + n).any(|k| pd.kp[k] != 0.0) {
            let nq = body.nq();
            position_error(
                &body.joint,
                &q[oq..oq + nq],
                &pd.q_target[oq..oq + nq],
                &mut e,
            );
        }
        for k in 0..n {
            let (kp, kd) = (pd.kp[o + k], pd.kd[o + k]);
            joint_force[o + k] +=
                kp * (e[k] - dt * v[o + k]) + kd * (pd.v_target[o + k] - v[o + k]);
            armature[o + k] += dt * kd + dt * dt * kp;
        }
    }
}

/// ω·dt above which an *explicit* PD servo is flagged. Semi-implicit Euler on an undamped
/// oscillator is stable for ω·dt < 2; the flag is at 1 to leave margin for the servo's own
/// damping and for coupling between joints.
pub const EXPLICIT_PD_OMEGA_DT_LIMIT: f64 = 1.0;

/// Stability of one degree of freedom's servo at a step size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofStability {
    /// The joint (body) the degree of freedom belongs to.
    pub joint: BodyId,
    /// Index in `v`.
    pub dof: usize,
    /// Effective inertia: the joint-space inertia diagonal `M[dof][dof]`, kg·m² (kg).
    pub inertia: f64,
    /// Natural frequency `sqrt(kp / inertia)`, rad/s.
    pub omega: f64,
    /// `omega · dt`.
    pub omega_dt: f64,
    /// Whether `omega_dt` exceeds [`EXPLICIT_PD_OMEGA_DT_LIMIT`] (explicit PD would be at risk;
    /// stable PD is not limited by it).
    pub flagged: bool,
}

/// Servo gains from a natural frequency and a damping ratio for an effective inertia:
/// `kp = I·ω²`, `kd = 2·ζ·I·ω` with `ω = 2π·frequency_hz`. Returns `(kp, kd)` in N·m/rad and
/// N·m·s/rad (N/m and N·s/m for a mass in kg).
///
/// Limits: exact for one degree of freedom with constant inertia `I` (use the joint-space
/// inertia diagonal, as [`DofStability::inertia`] reports, or a subtree moment of inertia);
/// coupling between joints shifts the realised frequencies. With explicit PD keep
/// `ω·dt` below [`EXPLICIT_PD_OMEGA_DT_LIMIT`]; stable PD has no such bound, but as
/// `ω·dt` grows the servo behaves more like a heavily damped one than the ratio says.
pub fn gains_from_frequency(inertia: f64, frequency_hz: f64, damping_ratio: f64) -> (f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * frequency_hz;
    (
        inertia * omega * omega,
        2.0 * damping_ratio * inertia * omega,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_from_frequency_give_that_frequency() {
        let (kp, kd) = gains_from_frequency(2.0, 3.0, 0.5);
        let omega = (kp / 2.0f64).sqrt();
        assert!((omega - 6.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((kd / (2.0 * 2.0 * omega) - 0.5).abs() < 1e-12);
    }
}
