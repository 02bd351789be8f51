//! Hand of God: an external force on the pelvis that holds the centre of mass over its target,
//! the training-wheels assist of physics-based character animation (e.g. Yin, Loken and van de
//! Panne 2007, SIMBICON, and Peng et al. 2018, DeepMimic, which use such assists while a
//! controller is developed).
//!
//! The force is the balance term's COM PD ([`crate::balance::com_pd`]) on the horizontal error
//! to the desired COM ([`crate::com_target`]), `F = m (ω² e + 2ζω ė)`, applied at the COM point
//! on the pelvis so that it makes no moment about the whole-body COM. It fades by itself as the
//! error shrinks (it is the PD), is capped at `cap_n`, and is cut off for good when the
//! stiffness part of the force the PD asks for, `m ω² |e|`, stays above `cutoff_n` for
//! `cutoff_window_s`: the assist will not drag a character that has clearly lost its balance,
//! and the character may fall. (The damping part is left out of the test: a desired COM that
//! jumps as a foot lands has a spike of rate that says nothing about balance.) Once cut off,
//! the force ramps down to zero over `ramp_down_s` rather than vanishing in one step.
//!
//! By default it lends a hand only while it is needed ([`HandOfGodParams::gate`]): the force is
//! scaled by the share a [`CaptureGate`] gives for the capture point `ξ = c + ċ/ω` in the
//! support polygon, none while `ξ` is 2 cm or more inside, all of it once `ξ` is on the edge or
//! beyond. A character that could stop by itself is not pushed toward its target, and the
//! cut-off does not count it as lost however far the target is (it watches what the PD asks
//! only while the share is above zero): the COM PD
//! is stiff next to what standing feet give (at 1.5 Hz a 2 cm error asks for a 17 cm shift of
//! the centre of pressure), so ungated it pushes a balanced character all the time, for 2 to
//! 17 % of the body weight on the corpus's standing clips (`BENCHMARKS.md`, "Assists only
//! while needed").
//!
//! An optional upright torque, `τ = k θ â − b ω` capped at `upright_cap_nm` (θ â the rotation
//! vector from the pelvis to the reference pelvis orientation, ω the pelvis angular velocity,
//! both world frame), keeps the trunk from toppling.

use glam::{DQuat, DVec3};
use sim_core::World;

use crate::Character;
use crate::balance::com_pd;
use crate::com_target::{ComTarget, TargetRate};
use crate::support::{CaptureGate, Support};

/// The hand of God's default gate ([`HandOfGodParams::gate`]): no force while the capture
/// point is 2 cm or more inside the support polygon, all of it from the edge on.
pub const GATE: CaptureGate = CaptureGate {
    inset_m: 0.02,
    ramp_m: 0.02,
};

/// Parameters of the hand of God.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandOfGodParams {
    /// Natural frequency of the COM servo, Hz.
    pub frequency_hz: f64,
    /// Damping ratio of the COM servo (1 = critical).
    pub damping_ratio: f64,
    /// Largest force applied, N.
    pub cap_n: f64,
    /// When the PD's stiffness part asks for more than this for `cutoff_window_s`, the assist
    /// is cut off for the rest of the run, N.
    pub cutoff_n: f64,
    /// How long the error must stay beyond the cutoff, s.
    pub cutoff_window_s: f64,
    /// Time over which the force fades out after a cutoff, s.
    pub ramp_down_s: f64,
    /// Whether the upright torque on the pelvis is applied.
    pub upright: bool,
    /// Stiffness of the upright torque, N·m/rad.
    pub upright_stiffness_nm_per_rad: f64,
    /// Damping of the upright torque, N·m·s/rad.
    pub upright_damping_nms_per_rad: f64,
    /// Largest upright torque, N·m.
    pub upright_cap_nm: f64,
    /// Only while needed: the force is scaled by the gate's share for the capture point in
    /// the support polygon ([`CaptureGate`]; applied where the run gives the support, in full
    /// mode); `None`: always the whole force.
    pub gate: Option<CaptureGate>,
}

impl Default for HandOfGodParams {
    /// For a 70 kg character: 1.5 Hz critically damped (as the balance term), so 200 N (about
    /// 30 % of the body weight) is reached at a 3 cm COM error; cut off after 0.1 s beyond
    /// 1000 N (a 16 cm error), fading out over 0.2 s. No upright torque; when switched on,
    /// 300 N·m/rad with 30 N·m·s/rad, capped at 100 N·m. Only while needed: from the capture
    /// point 2 cm inside the support polygon, fully from its edge on.
    fn default() -> HandOfGodParams {
        HandOfGodParams {
            frequency_hz: 1.5,
            damping_ratio: 1.0,
            cap_n: 200.0,
            cutoff_n: 1000.0,
            cutoff_window_s: 0.1,
            ramp_down_s: 0.2,
            upright: false,
            upright_stiffness_nm_per_rad: 300.0,
            upright_damping_nms_per_rad: 30.0,
            upright_cap_nm: 100.0,
            gate: Some(GATE),
        }
    }
}

/// The assist force for the mass `mass` (kg), COM error `error` (m) and its rate `error_rate`
/// (m/s), N (horizontal, capped at `params.cap_n`), and whether the PD's stiffness part asks
/// for more than `params.cutoff_n` (or the force is not finite: then it is zero).
pub fn assist_force(
    params: &HandOfGodParams,
    mass: f64,
    error: DVec3,
    error_rate: DVec3,
) -> (DVec3, bool) {
    let f = com_pd(
        params.frequency_hz,
        params.damping_ratio,
        mass,
        error,
        error_rate,
    );
    let stiffness = com_pd(params.frequency_hz, 0.0, mass, error, DVec3::ZERO);
    if !f.is_finite() {
        return (DVec3::ZERO, true);
    }
    (
        f.clamp_length_max(params.cap_n.max(0.0)),
        stiffness.length().is_nan() || stiffness.length() > params.cutoff_n,
    )
}

/// The upright torque (N·m, world frame) turning the orientation `world_from_pelvis` toward
/// `world_from_reference` with the pelvis angular velocity `omega` (rad/s, world frame), capped
/// at `params.upright_cap_nm`.
pub fn upright_torque(
    params: &HandOfGodParams,
    world_from_pelvis: DQuat,
    world_from_reference: DQuat,
    omega: DVec3,
) -> DVec3 {
    let mut delta = world_from_reference * world_from_pelvis.inverse();
    // The short way round.
    if delta.w < 0.0 {
        delta = -delta;
    }
    let rotation = delta.to_scaled_axis();
    let t =
        params.upright_stiffness_nm_per_rad * rotation - params.upright_damping_nms_per_rad * omega;
    t.clamp_length_max(params.upright_cap_nm.max(0.0))
}

/// The hand of God's state across steps.
#[derive(Clone, Debug, Default)]
pub struct HandOfGod {
    /// Force applied on the pelvis in the last step, world frame, N.
    pub force: DVec3,
    /// Upright torque applied on the pelvis in the last step, world frame, N·m.
    pub torque: DVec3,
    /// Whether the assist has been cut off (it stays off for the rest of the run, after its
    /// ramp-down).
    pub cut_off: bool,
    /// The gate's share of the last step, in `[0, 1]` (1 without a gate or a support; 0
    /// before the first step and once cut off): how much of the PD's force was applied.
    pub share: f64,
    rate: TargetRate,
    /// How long the error has been beyond the cutoff, s.
    beyond_s: f64,
    /// The force fades out from this after the cutoff, N, with the time since the cutoff, s.
    fading: Option<(DVec3, f64)>,
    previous_force: DVec3,
}

impl HandOfGod {
    /// Applies this step's force (and upright torque) on `character`'s pelvis in `world`,
    /// toward the desired COM computed from `reference` (a world posed at the reference). `dt`
    /// is the step, s.
    pub fn apply(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &HandOfGodParams,
        dt: f64,
    ) {
        let desired = ComTarget::compute(reference, world, character).desired;
        self.apply_toward(world, reference, desired, character, params, dt, None);
    }

    /// [`HandOfGod::apply`] toward `desired`, the desired COM (world frame, m) of this step's
    /// [`ComTarget`] when the caller has it already (the balance term computed it), gated by
    /// `support` (the character's support of this step) when the params have a gate.
    /// ([`HandOfGod::apply`] has no support, and applies the whole force.)
    pub fn apply_toward(
        &mut self,
        world: &mut World,
        reference: &World,
        desired: DVec3,
        character: &Character,
        params: &HandOfGodParams,
        dt: f64,
        support: Option<&Support>,
    ) {
        self.force = DVec3::ZERO;
        self.torque = DVec3::ZERO;
        let pelvis = character.body_id(0);
        if self.cut_off {
            // No PD any more, and so no share of it.
            self.share = 0.0;
            // Ramp-down: the last force fades out linearly, then nothing.
            if let Some((f0, since)) = self.fading.as_mut() {
                *since += dt;
                let left = 1.0 - *since / params.ramp_down_s.max(dt).max(1e-9);
                if left > 0.0 {
                    let f = *f0 * left;
                    let com = character.bodies().com(world);
                    if world.apply_force(pelvis, com, f).is_ok() {
                        self.force = f;
                    }
                } else {
                    self.fading = None;
                }
            }
            return;
        }
        // The first step takes the reference COM's own velocity as the target's rate (a
        // character that starts walking must not be braked, nor the assist cut off, at once).
        let bodies = character.bodies();
        // One pass over the bodies for the COM velocity, used twice.
        let com_velocity = bodies.com_velocity(world);
        let desired_rate = self.rate.update(desired, dt, com_velocity);
        let com = bodies.com(world);
        let (force, beyond) = assist_force(
            params,
            bodies.mass(world),
            desired - com,
            desired_rate - com_velocity,
        );
        // Only while needed: the share the capture point asks for.
        self.share = match (params.gate, support) {
            (Some(gate), Some(support)) => gate.share_for(support, world, com, com_velocity),
            _ => 1.0,
        };
        // A character that could stop by itself (share 0) has not lost its balance, however
        // far its target: the cut-off watches only while the assist would act.
        self.beyond_s = if beyond && self.share > 0.0 {
            self.beyond_s + dt
        } else {
            0.0
        };
        if !force.is_finite() || self.beyond_s > params.cutoff_window_s {
            self.cut_off = true;
            self.share = 0.0;
            let last = self.previous_force;
            self.fading = (last.is_finite() && last != DVec3::ZERO).then_some((last, 0.0));
            return;
        }
        let force = force * self.share;
        // Finite (a non-finite force cuts the assist off above).
        let ok = world.apply_force(pelvis, com, force);
        debug_assert!(ok.is_ok());
        self.force = force;
        self.previous_force = force;
        if params.upright {
            let sim = world.world_from_body(pelvis).rotation;
            let omega = sim * world.body_velocity(pelvis).angular;
            let target = reference.world_from_body(pelvis).rotation;
            let torque = upright_torque(params, sim, target, omega);
            if world.apply_torque(pelvis, torque).is_ok() {
                self.torque = torque;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions};

    #[test]
    fn the_force_is_the_horizontal_pd_capped_and_cut_off_beyond_the_cutoff() {
        let p = HandOfGodParams::default();
        let w = std::f64::consts::TAU * p.frequency_hz;
        // 1 cm in x, and a vertical error that must be ignored.
        let (f, cut) = assist_force(&p, 70.0, DVec3::new(0.01, 0.5, 0.0), DVec3::ZERO);
        assert!(!cut);
        assert!(
            (f - DVec3::new(70.0 * w * w * 0.01, 0.0, 0.0)).length() < 1e-9,
            "{f}"
        );
        // Damping on the rate.
        let (f, _) = assist_force(&p, 70.0, DVec3::ZERO, DVec3::new(0.0, 0.0, -0.1));
        assert!(
            (f - DVec3::new(0.0, 0.0, -70.0 * 2.0 * w * 0.1)).length() < 1e-9,
            "{f}"
        );
        // 5 cm asks for ~311 N: capped at 200 N, same direction.
        let (f, cut) = assist_force(&p, 70.0, DVec3::new(0.0, 0.0, 0.05), DVec3::ZERO);
        assert!(
            !cut && (f.length() - p.cap_n).abs() < 1e-9 && f.z > 0.0,
            "{f}"
        );
        // 20 cm asks for ~1243 N > 1000 N: beyond the cutoff (still capped while the window
        // runs).
        let (f, cut) = assist_force(&p, 70.0, DVec3::new(0.2, 0.0, 0.0), DVec3::ZERO);
        assert!(cut && (f.length() - p.cap_n).abs() < 1e-9, "{f}");
        // A fast error rate alone is not beyond it: only the stiffness part counts.
        let (_, cut) = assist_force(&p, 70.0, DVec3::ZERO, DVec3::new(3.0, 0.0, 0.0));
        assert!(!cut);
        // A non-finite error cuts it off too.
        let (_, cut) = assist_force(&p, 70.0, DVec3::NAN, DVec3::ZERO);
        assert!(cut);
    }

    #[test]
    fn the_upright_torque_turns_toward_the_reference_damps_and_is_capped() {
        let p = HandOfGodParams::default();
        let small = upright_torque(
            &p,
            DQuat::IDENTITY,
            DQuat::from_rotation_z(0.1),
            DVec3::ZERO,
        );
        assert!(
            (small - DVec3::new(0.0, 0.0, 0.1 * p.upright_stiffness_nm_per_rad)).length() < 1e-9,
            "{small}"
        );
        let damped = upright_torque(&p, DQuat::IDENTITY, DQuat::IDENTITY, DVec3::X);
        assert!((damped + p.upright_damping_nms_per_rad * DVec3::X).length() < 1e-9);
        let big = upright_torque(
            &p,
            DQuat::IDENTITY,
            DQuat::from_rotation_x(1.5),
            DVec3::ZERO,
        );
        assert!(
            (big.length() - p.upright_cap_nm).abs() < 1e-9 && big.x > 0.0,
            "{big}"
        );
        // The quaternion's sign does not matter.
        let neg = upright_torque(
            &p,
            -DQuat::IDENTITY,
            DQuat::from_rotation_z(0.1),
            DVec3::ZERO,
        );
        assert!((neg - small).length() < 1e-9, "{neg}");
    }

    #[test]
    fn a_tiny_cutoff_removes_the_force_for_the_rest_of_the_run() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        let params = HandOfGodParams {
            cutoff_n: 1e-9,
            cutoff_window_s: 0.0,
            ramp_down_s: 0.0,
            ..HandOfGodParams::default()
        };
        let mut hog = HandOfGod::default();
        for _ in 0..20 {
            run.step();
            let ghost = run.ghost().clone();
            hog.apply(
                &mut run.world,
                &ghost,
                &run.character,
                &params,
                run.options.dt,
            );
            if hog.cut_off {
                break;
            }
        }
        assert!(hog.cut_off && hog.force == DVec3::ZERO);
        hog.apply(
            &mut run.world.clone(),
            run.ghost(),
            &run.character,
            &HandOfGodParams::default(),
            1e-3,
        );
        assert!(hog.cut_off && hog.force == DVec3::ZERO, "stays off");
    }

    #[test]
    fn a_balanced_character_is_not_cut_off_however_far_its_target() {
        // The idle character standing, its capture point well inside its feet: with the gate,
        // even a tiny cutoff does not count it as lost (nor does the force act); without the
        // gate it is cut off at once.
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        run.run_for(Some(0.5), |_| {});
        let tiny = HandOfGodParams {
            cutoff_n: 1e-9,
            cutoff_window_s: 0.0,
            ramp_down_s: 0.0,
            ..HandOfGodParams::default()
        };
        let ungated = HandOfGodParams { gate: None, ..tiny };
        let after = |params: &HandOfGodParams| {
            let mut hog = HandOfGod::default();
            let mut world = run.world.clone();
            let desired = ComTarget::compute(run.ghost(), &world, &run.character).desired;
            for _ in 0..5 {
                hog.apply_toward(
                    &mut world,
                    run.ghost(),
                    desired,
                    &run.character,
                    params,
                    run.options.dt,
                    Some(&run.stance.support),
                );
            }
            hog
        };
        let gated = after(&tiny);
        assert!(!gated.cut_off && gated.share == 0.0 && gated.force == DVec3::ZERO);
        assert!(after(&ungated).cut_off);
    }
}
