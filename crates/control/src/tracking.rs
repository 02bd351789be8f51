//! PD tracking of the reference with gains scaled by each joint's moment of inertia.
//!
//! `τ = k (θ̄ − θ) − b (θ̇ − θ̄̇)` per degree of freedom, with `k = k'·I` and `b = b'·I`. `I` is
//! the moment of inertia of the subtree below the joint about the joint's own axis, with the
//! rest of the body held still: the diagonal entry of the joint-space inertia matrix
//! (`Sᵀ I^c S`, with `I^c` the composite inertia of the subtree; Featherstone 2008 §6.2),
//! recomputed every step about the joint's current axes. Since `k/I = k'`, every joint servo
//! has the same natural frequency `√k'` and damping ratio `b' / (2√k')`, whatever its size: one
//! pair of numbers tunes the whole body. Per-group multipliers scale both gains.
//!
//! With `stable_pd` both gains go to sim-core's implicit servo (Tan, Liu & Turk 2011), which
//! stays stable at any `ω·dt`; otherwise the stiffness torque is explicit and needs `√k'·dt` well
//! below 1. Damping is implicit in both cases (see [`Tracker::apply`]).

use sim_core::{JointKind, World, pd::position_error};

use crate::Character;
use crate::anatomy::Group;
use crate::reference::BodyTargets;

/// Natural frequency of the default servos, Hz.
pub const DEFAULT_SERVO_HZ: f64 = 12.0;

/// Largest `ω·dt` (with `ω = √k'`) accepted for explicit stiffness. Semi-implicit Euler keeps an
/// undamped oscillator stable below 2, but `k = k'·M_kk` is tuned to the subtree inertia with
/// every other joint held, and coupled modes of a free body can have a few times less inertia,
/// so their `ω` is up to about twice `√k'`: half the margin is kept for them.
pub const EXPLICIT_OMEGA_DT_LIMIT: f64 = 0.5;

/// Gain multipliers per body group (dimensionless, 1 = the uniform gains).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupGains {
    /// Pelvis, spine, chest.
    pub trunk: f64,
    /// Neck and head.
    pub head: f64,
    /// Clavicles, arms, hands.
    pub arms: f64,
    /// Legs and feet.
    pub legs: f64,
}

impl Default for GroupGains {
    fn default() -> GroupGains {
        GroupGains {
            trunk: 1.0,
            head: 1.0,
            arms: 1.0,
            legs: 1.0,
        }
    }
}

impl GroupGains {
    /// The multiplier of `group`.
    pub fn of(&self, group: Group) -> f64 {
        match group {
            Group::Trunk => self.trunk,
            Group::Head => self.head,
            Group::Arms => self.arms,
            Group::Legs => self.legs,
        }
    }
}

/// Tracking parameters, edited live by the viewer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingParams {
    /// Stiffness per unit inertia `k'`, 1/s² (the square of the servo's natural frequency).
    pub stiffness: f64,
    /// Damping per unit inertia `b'`, 1/s (`2ζ√k'` for damping ratio ζ).
    pub damping: f64,
    /// Per-group multipliers of both gains.
    pub groups: GroupGains,
    /// Treat the servos implicitly (stable PD) instead of as explicit torques. A tracking
    /// run uses stable PD anyway when explicit stiffness would be unstable at its step
    /// ([`explicit_unstable`]).
    pub stable_pd: bool,
    /// Damping every simulated joint gets on top of `b'·I` (toward the reference velocity,
    /// implicit), N·m·s/rad. It matters only for light distal bodies: a hand about the wrist
    /// has ~0.002 kg·m², so 0.5 is a 4 ms time constant, while the hips' is 1000 times
    /// longer. It keeps a barely damped or scheduled-down hand, clavicle or foot from
    /// whipping up to hundreds of rad/s against penalty contacts (the stress harness found
    /// those with `b'` near zero); it is scaled by neither the groups nor the scheduler.
    pub min_damping: f64,
    /// Adds to the arms' servos (clavicles to hands) the joint torques of inverse dynamics on
    /// the reference motion (its gravity, inertia and velocity terms), so the servos no
    /// longer pay for the motion with a lag: a punch's simulated fist meets its reference.
    /// Scaled with the arms' gains (the scheduler, going limp). Off by default.
    pub arm_feedforward: bool,
}

/// Default [`TrackingParams::min_damping`], N·m·s/rad.
pub const MIN_DAMPING: f64 = 0.5;

impl Default for TrackingParams {
    /// A 12 Hz servo, critically damped: `k' = (2π·12)² ≈ 5685 s⁻²`, `b' = 2√k' ≈ 151 s⁻¹`
    /// (`ω·dt` = 0.075 at 1 kHz, 0.31 at 240 Hz).
    fn default() -> TrackingParams {
        let w = std::f64::consts::TAU * DEFAULT_SERVO_HZ;
        TrackingParams {
            stiffness: w * w,
            damping: 2.0 * w,
            groups: GroupGains::default(),
            stable_pd: false,
            min_damping: MIN_DAMPING,
            arm_feedforward: false,
        }
    }
}

impl TrackingParams {
    /// Gains from a natural frequency (Hz) and damping ratio, with default groups.
    pub fn from_frequency(hz: f64, damping_ratio: f64) -> TrackingParams {
        let w = std::f64::consts::TAU * hz;
        TrackingParams {
            stiffness: w * w,
            damping: 2.0 * damping_ratio * w,
            ..TrackingParams::default()
        }
    }
}

/// The tracking controller's scratch space (sized once; `apply` allocates nothing).
#[derive(Clone, Debug)]
pub struct Tracker {
    /// Extra inertia per degree of freedom (`nv`), kg·m², added to the subtree inertia of
    /// joints whose far end is held: the stance legs ([`crate::stance_gains`]). Zero by
    /// default; the servo of a degree of freedom with a nonzero entry is implicit (stable PD)
    /// whatever [`TrackingParams::stable_pd`] says, since its gain is far above what the
    /// subtree alone can take with explicit stiffness.
    pub stance_inertia: Vec<f64>,
    /// Offsets of the position targets per degree of freedom (`nv`, velocity coordinates:
    /// body-axis rotation vectors for ball joints), added to the reference's; the balance
    /// term's COM shift ([`crate::com_shift`]) and stabilizer ([`crate::stabilizer`]) move the
    /// stance legs' targets with it, the swing-foot clearance ([`crate::clearance`]) the
    /// lifted legs'. Zero by default.
    pub target_offset: Vec<f64>,
    /// Offsets of the velocity targets per degree of freedom (`nv`), added to the
    /// reference's: the rate of change of [`Tracker::target_offset`] where a controller moves
    /// its targets fast (a stepping leg). Zero by default.
    pub target_velocity_offset: Vec<f64>,
    inertia: Vec<f64>,
    q_target: Vec<f64>,
    v_target: Vec<f64>,
    error: [f64; 6],
}

impl Tracker {
    /// A tracker for worlds of `world`'s model.
    pub fn new(world: &World) -> Tracker {
        let m = world.model();
        Tracker {
            stance_inertia: vec![0.0; m.nv()],
            target_offset: vec![0.0; m.nv()],
            target_velocity_offset: vec![0.0; m.nv()],
            inertia: vec![0.0; m.nv()],
            q_target: m.neutral_q(),
            v_target: vec![0.0; m.nv()],
            error: [0.0; 6],
        }
    }

    /// Adds this step's servo torques (or stable-PD targets and gains) for every non-root joint
    /// of `character` toward `targets`. `gain_scale[b]` (one per body, 1 = full gains) lets a
    /// scheduler soften bodies; `dynamic[b]` false skips bodies that are played kinematically.
    pub fn apply(
        &mut self,
        world: &mut World,
        character: &Character,
        targets: &BodyTargets,
        params: &TrackingParams,
        gain_scale: &[f64],
        dynamic: &[bool],
    ) {
        world.joint_inertia_diagonal(&mut self.inertia);
        character.write_q(world.model(), &targets.pose, &mut self.q_target);
        if self.target_offset.iter().any(|&x| x != 0.0) {
            sim_core::kinematics::integrate_positions(
                world.model(),
                &mut self.q_target,
                &self.target_offset,
                1.0,
            );
        }
        character.write_v(world.model(), targets, &mut self.v_target);
        if self.target_velocity_offset.iter().any(|&x| x != 0.0) {
            for (v, o) in self.v_target.iter_mut().zip(&self.target_velocity_offset) {
                *v += o;
            }
        }
        for b in 1..character.body_count() {
            let id = character.body_id(b);
            let body = world.model().body(id);
            let (oq, ov, nv) = (body.q_offset, body.v_offset, body.nv());
            let joint = body.joint;
            let scale = params.groups.of(character.plan.bodies[b].part.group())
                * gain_scale.get(b).copied().unwrap_or(1.0);
            let on = dynamic.get(b).copied().unwrap_or(true) && !matches!(joint, JointKind::Fixed);
            let floor = if on { params.min_damping.max(0.0) } else { 0.0 };
            if params.stable_pd {
                let pd = world.pd_mut();
                pd.q_target_mut()[oq..oq + joint.nq()]
                    .copy_from_slice(&self.q_target[oq..oq + joint.nq()]);
                pd.v_target_mut()[ov..ov + nv].copy_from_slice(&self.v_target[ov..ov + nv]);
                for k in ov..ov + nv {
                    let i = if on {
                        (self.inertia[k] + self.stance_inertia[k]) * scale
                    } else {
                        0.0
                    };
                    pd.kp_mut()[k] = params.stiffness * i;
                    pd.kd_mut()[k] = params.damping * i + floor;
                }
                continue;
            }
            // Explicit stiffness. The damping goes to sim-core's implicit servo all the same
            // (kp = 0): a light body between two heavy ones (a clavicle, the neck) has a
            // counter-rotation mode whose inertia is far below M_kk, and explicit damping of
            // b'·M_kk on it is unstable at any useful gain. Implicit damping is stable for all.
            let stance = on && self.stance_inertia[ov..ov + nv].iter().any(|&x| x > 0.0);
            let pd = world.pd_mut();
            pd.v_target_mut()[ov..ov + nv].copy_from_slice(&self.v_target[ov..ov + nv]);
            if stance {
                pd.q_target_mut()[oq..oq + joint.nq()]
                    .copy_from_slice(&self.q_target[oq..oq + joint.nq()]);
                for k in ov..ov + nv {
                    let i = (self.inertia[k] + self.stance_inertia[k]) * scale;
                    pd.kp_mut()[k] = params.stiffness * i;
                    pd.kd_mut()[k] = params.damping * i + floor;
                }
                continue;
            }
            for k in ov..ov + nv {
                let i = if on { self.inertia[k] * scale } else { 0.0 };
                pd.kp_mut()[k] = 0.0;
                pd.kd_mut()[k] = params.damping * i + floor;
            }
            if !on {
                continue;
            }
            let q = &world.state().q[oq..oq + joint.nq()];
            position_error(
                &joint,
                q,
                &self.q_target[oq..oq + joint.nq()],
                &mut self.error,
            );
            for k in 0..nv {
                let i = self.inertia[ov + k] * scale;
                world.tau_mut()[ov + k] += params.stiffness * i * self.error[k];
            }
        }
    }
}

/// Whether explicit stiffness would be unstable at step `dt`: `ω·dt` above
/// [`EXPLICIT_OMEGA_DT_LIMIT`], or too little damping for the fast coupled modes. A light body
/// between two heavy ones (a clavicle twisting against the upper arm) has a mode whose inertia
/// is thousands of times below `M_kk`; explicit stiffness `k'·M_kk` on it is stable only
/// through the implicit damping `b'·M_kk`, and for such a mode semi-implicit Euler needs
/// `k'·dt < 2·b'` whatever its inertia. Half of that is kept as margin: explicit stiffness
/// needs `k'·dt ≤ b'`.
pub fn explicit_unstable(params: &TrackingParams, dt: f64) -> bool {
    omega_dt(params, dt) > EXPLICIT_OMEGA_DT_LIMIT || params.stiffness * dt > params.damping
}

/// Natural frequency of the servos, rad/s, and `ω·dt` for a step: explicit PD needs it well
/// below 1 (semi-implicit Euler on an undamped oscillator is stable for `ω·dt < 2`, and
/// accurate only far below).
pub fn omega_dt(params: &TrackingParams, dt: f64) -> f64 {
    let mult = [
        params.groups.trunk,
        params.groups.head,
        params.groups.arms,
        params.groups.legs,
    ]
    .into_iter()
    .fold(0.0_f64, f64::max);
    (params.stiffness * mult).sqrt() * dt
}
