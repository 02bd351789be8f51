//! Balance: a PD on the centre of mass in task space, realised by the stance legs as a virtual
//! force (a "virtual actuator", Pratt et al. 2001, Virtual Model Control).
//!
//! Desired horizontal force on the COM, with `m` the mass, `ω = 2π f`, ζ the damping ratio, `c̄`
//! the desired COM ([`crate::com_target`]) and `c̄̇` its rate (finite difference over the step):
//!
//! `F = m (ω² (c̄ − c) + 2ζω (c̄̇ − ċ))`, horizontal components only, capped at `max_force_n`.
//!
//! Joint torques cannot push the COM directly (they are internal); they can push the body off a
//! grounded foot. Treat the stance foot as the base: with the foot held, the leg joints move the
//! rest of the body. The relative spatial velocity of the foot with respect to the pelvis is
//! `V = Σ_k S_k q̇_k` over the leg joints (hip, knee, ankle), so with the foot held the pelvis
//! moves by `−V`, and the point `x` carried by the pelvis has velocity `ẋ = −J(x) q̇`, where
//! `J(x)` holds the leg columns of sim-core's point Jacobian of the foot evaluated at `x` (the
//! velocity the point would have if it moved with the foot). By virtual work, the joint torques
//! equivalent to a force `F` on the pelvis at `x` are
//!
//! `τ = (∂ẋ/∂q̇)ᵀ F = −J(x)ᵀ F`,
//!
//! with the reaction `−F` taken by the ground through the foot. `x` is the COM, so `F` makes no
//! moment about it. The force is split between the stance feet in proportion to their normal
//! force.
//!
//! The ground can only hold an ankle torque whose centre of pressure (CoP) stays under the foot.
//! The joint torque acts on the foot (the child) as `τ_w` (world frame); a quasi-static foot
//! needs the ground's moment about the ankle to change by `−τ_w`. A normal force `N` whose CoP
//! moves by `Δc` changes that moment by `Δc × N ŷ = N (−Δc_z, 0, Δc_x)`, so the balance torque
//! moves the CoP by `Δc = (−τ_w.z, τ_w.x) / N` on the ground `(x, z)`. Starting from the foot's
//! measured CoP, the ankle torque is scaled down so the CoP stays `cop_margin_m` inside the
//! foot's contact polygon ([`crate::support::fraction_inside`]), and the cut is reported in
//! [`Balance::ankle_limited`]. A foot without contact area (one or two contact points) gets no
//! ankle torque. The cut covers the balance term only: the measured CoP already includes the
//! tracking servo's ankle torque of the last step.

use glam::{DVec2, DVec3};
use sim_core::{BodyId, World, jacobian::for_each_point_column};

use crate::Character;
use crate::com_shift::{ComShift, ComShiftParams};
use crate::com_target::{ComTarget, TargetRate};
use crate::stabilizer::{Stabilizer, StabilizerParams};
use crate::support::{DEFAULT_STANCE_FORCE_N, Support, fraction_inside, ground_point};

/// Parameters of the balance term, edited live by the viewer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceParams {
    /// Natural frequency of the COM servo, Hz. It must be well above the inverted-pendulum
    /// divergence rate `√(g/h)/2π ≈ 0.5 Hz` of a 1 m high COM.
    pub frequency_hz: f64,
    /// Damping ratio of the COM servo (1 = critical).
    pub damping_ratio: f64,
    /// Largest horizontal force on the COM, N.
    pub max_force_n: f64,
    /// Normal force above which a foot is in stance, N.
    pub stance_force_n: f64,
    /// How far inside the edge of the foot's contact polygon the ankle torque of the balance
    /// term keeps the centre of pressure, m.
    pub cop_margin_m: f64,
    /// The COM shift through the stance legs' targets ([`crate::com_shift`]); `None` (the
    /// default) leaves the balance to its torques alone. It halves the hand of God's force on
    /// a standing clip but, measured over the corpus, costs dynamic clips more standing time
    /// than it gains, so it is opt-in.
    pub shift: Option<ComShiftParams>,
    /// The stabilizer through the stance legs' targets ([`crate::stabilizer`]): ankle pitch on
    /// the measured centre of pressure, leg lengths on the feet's loads. On by default; the
    /// tracker switches it off while foot glue is on, which holds the feet itself.
    pub stabilizer: Option<StabilizerParams>,
}

impl Default for BalanceParams {
    /// For a 70 kg character: 1.5 Hz critically damped, so a 5 cm COM error asks for
    /// `70 · (2π·1.5)² · 0.05 ≈ 311 N`, capped at 350 N (half the body weight); the centre of
    /// pressure kept 1 cm inside each foot.
    fn default() -> BalanceParams {
        BalanceParams {
            frequency_hz: 1.5,
            damping_ratio: 1.0,
            max_force_n: 350.0,
            stance_force_n: DEFAULT_STANCE_FORCE_N,
            cop_margin_m: 0.01,
            shift: None,
            stabilizer: Some(StabilizerParams::default()),
        }
    }
}

/// The COM servo's force (see the module docs), N: horizontal components of
/// `m (ω² e + 2ζω ė)`, capped at `params.max_force_n`, for the mass `m` (kg) and the COM error
/// `e = c̄ − c` (m) and its rate `ė` (m/s).
pub fn com_force(params: &BalanceParams, mass: f64, error: DVec3, error_rate: DVec3) -> DVec3 {
    com_pd(
        params.frequency_hz,
        params.damping_ratio,
        mass,
        error,
        error_rate,
    )
    .clamp_length_max(params.max_force_n.max(0.0))
}

/// The uncapped horizontal COM PD force, N: the horizontal components of
/// `m (ω² e + 2ζω ė)` with `ω = 2π frequency_hz` (Hz), ζ = `damping_ratio`, the mass `m` (kg),
/// the COM error `e` (m) and its rate `ė` (m/s). Shared by [`com_force`] and the hand of God
/// ([`crate::hand_of_god`]).
pub fn com_pd(
    frequency_hz: f64,
    damping_ratio: f64,
    mass: f64,
    error: DVec3,
    error_rate: DVec3,
) -> DVec3 {
    let w = std::f64::consts::TAU * frequency_hz;
    let f = mass * (w * w * error + 2.0 * damping_ratio * w * error_rate);
    DVec3::new(f.x, 0.0, f.z)
}

/// The balance term's state and scratch space (sized once; [`Balance::apply`] allocates
/// nothing).
#[derive(Clone, Debug)]
pub struct Balance {
    /// Support polygon and stance of the last step.
    pub support: Support,
    /// Desired COM and the normalised COM of the reference and the simulation, last step.
    pub target: ComTarget,
    /// Desired horizontal force on the COM of the last step, world frame, N.
    pub force: DVec3,
    /// Per foot (left, right): whether the ankle torque was capped to keep the centre of
    /// pressure under the foot in the last step.
    pub ankle_limited: [bool; 2],
    /// The COM shift's state: its joint target offsets go to the tracker.
    pub shift: ComShift,
    /// The stabilizer's state: its joint target offsets go to the tracker too.
    pub stabilizer: Stabilizer,
    /// While set, a point on the ground `(x, z)` and a share 0–1 of the way the desired COM
    /// moves from the mocap's toward it (the stepper's weight shift around a return step:
    /// [`crate::stepping::Stepper::weight_over`]).
    pub desired_ground: Option<(DVec2, f64)>,
    /// Per degree of freedom: 1 on the left leg's, 2 on the right's (bit flags), 0 elsewhere.
    leg_mask: Vec<u8>,
    /// The character's root body (the legs end below it).
    root: BodyId,
    /// Joint torques of the last step (`nv`), N·m.
    torque: Vec<f64>,
    rate: TargetRate,
    /// Sum over steps of the squared difference of reference and simulated `(s, p)`, and the
    /// number of steps that had both.
    normalized_sq: (DVec2, u64),
}

impl Balance {
    /// A balance term for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> Balance {
        let support = Support::new(world, character);
        // Each leg (left, right): its bodies, foot first, up to and excluding the root.
        let legs: [Vec<BodyId>; 2] = character
            .leg_chains()
            .map(|chain| chain.into_iter().map(|i| character.body_id(i)).collect());
        let nv = world.model().nv();
        let mut leg_mask = vec![0u8; nv];
        for (side, leg) in legs.iter().enumerate() {
            for &id in leg {
                let body = world.model().body(id);
                for k in body.v_offset..body.v_offset + body.nv() {
                    leg_mask[k] |= 1 << side;
                }
            }
        }
        let shift = ComShift::new(world, character);
        Balance {
            shift,
            stabilizer: Stabilizer::new(world, character),
            desired_ground: None,
            support,
            target: ComTarget::default(),
            force: DVec3::ZERO,
            ankle_limited: [false; 2],
            leg_mask,
            root: character.body_id(0),
            torque: vec![0.0; nv],
            rate: TargetRate::default(),
            normalized_sq: (DVec2::ZERO, 0),
        }
    }

    /// Writes into `out` (`nv`) the joint target offsets of the last step: the COM shift's
    /// and the stabilizer's.
    pub fn target_offset(&self, out: &mut [f64]) {
        for ((o, a), b) in out
            .iter_mut()
            .zip(self.shift.offset())
            .zip(self.stabilizer.offset())
        {
            *o = a + b;
        }
    }

    /// Joint torques of the last step (`nv`), N·m.
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }

    /// RMS over the steps so far of the reference minus the simulated normalised COM
    /// `(s, p)` (dimensionless, see [`crate::com_target`]); `None` before any step had both.
    pub fn normalized_com_rms(&self) -> Option<DVec2> {
        let (sq, n) = self.normalized_sq;
        (n > 0).then(|| (sq / n as f64).map(f64::sqrt))
    }

    /// Computes this step's force from `reference` (a world posed at the reference) and adds
    /// the stance-leg torques to `world.tau_mut()`. `dt` is the step, s. Without the
    /// reference's standing feet the stabilizer leaves the leg lengths alone (see
    /// [`Balance::apply_with_support`]).
    pub fn apply(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &BalanceParams,
        dt: f64,
    ) {
        self.apply_with_support(world, reference, character, params, dt, None, [false; 2]);
    }

    /// [`Balance::apply`], taking this step's support polygon from `support` (updated from the
    /// same contacts, as [`crate::stance_gains::StanceGains::support`] is earlier in a step)
    /// instead of recomputing it, when its stance threshold is the one `params` asks for.
    /// `planted[side]` tells whether the reference's foot stands (the stabilizer evens the
    /// feet's loads only while both do).
    pub fn apply_with_support(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &BalanceParams,
        dt: f64,
        support: Option<&Support>,
        planted: [bool; 2],
    ) {
        match support {
            Some(s) if s.stance_force_n == params.stance_force_n => self.support.copy_from(s),
            _ => {
                self.support.stance_force_n = params.stance_force_n;
                self.support.update(world);
            }
        }
        self.target = ComTarget::compute(reference, world, character);
        if let Some((g, w)) = self.desired_ground {
            let d = &mut self.target.desired;
            d.x += (g.x - d.x) * w;
            d.z += (g.y - d.z) * w;
        }
        if let (Some(r), Some(s)) = (self.target.reference, self.target.simulated) {
            let d = r - s;
            self.normalized_sq.0 += d * d;
            self.normalized_sq.1 += 1;
        }
        let desired = self.target.desired;
        let bodies = self.support.bodies;
        // One pass over the bodies for the COM velocity, used twice.
        let com_velocity = bodies.com_velocity(world);
        let desired_rate = self.rate.update(desired, dt, com_velocity);
        let com = bodies.com(world);
        self.force = com_force(
            params,
            bodies.mass(world),
            desired - com,
            desired_rate - com_velocity,
        );
        let force = self.force;
        match &params.shift {
            Some(shift) => {
                self.shift
                    .update(world, &self.support, shift, desired - com, dt);
            }
            None => self.shift.update(
                world,
                &self.support,
                &ComShiftParams {
                    max_shift_m: 0.0,
                    ..ComShiftParams::default()
                },
                DVec3::ZERO,
                dt,
            ),
        }
        match &params.stabilizer {
            Some(p) => self.stabilizer.update(
                world,
                &self.support,
                planted,
                desired,
                com,
                com_velocity,
                p,
                dt,
            ),
            None => self.stabilizer.reset(),
        }
        self.leg_torques(world, force, params.cop_margin_m);
        for (t, b) in world.tau_mut().iter_mut().zip(&self.torque) {
            *t += b;
        }
    }

    /// Writes into [`Balance::torque`] the stance-leg torques that push the COM with `force`
    /// (N, world frame), split by load, with the ankle torques cut to keep each centre of
    /// pressure `cop_margin_m` (m) inside its foot. Uses the contacts of the last
    /// [`Support::update`]; no stance foot gives zero torques.
    pub fn leg_torques(&mut self, world: &World, force: DVec3, cop_margin_m: f64) {
        self.torque.iter_mut().for_each(|t| *t = 0.0);
        self.ankle_limited = [false; 2];
        let s = &self.support;
        let load: f64 = (0..2)
            .filter(|&i| s.stance[i])
            .map(|i| s.foot_force[i])
            .sum();
        if load <= 0.0 {
            return;
        }
        let (model, ws) = (world.model(), world.workspace());
        let com = s.bodies.com(world);
        for side in 0..2 {
            let (Some(foot), true) = (s.feet[side], s.stance[side]) else {
                continue;
            };
            let share = s.foot_force[side] / load;
            // The point Jacobian's leg columns, foot to hip; `-=`: a body shared by both legs
            // (none in a usual plan) gets both shares.
            let (torque, mask) = (&mut self.torque, &self.leg_mask);
            for_each_point_column(model, ws, foot, self.root, com, |k, column| {
                if mask[k] & (1 << side) != 0 {
                    torque[k] -= share * column.dot(force);
                }
            });
            // Ankle cap: the ankle is the foot's own joint (the first body of its leg).
            let body = model.body(foot);
            let (o, n) = (body.v_offset, body.nv());
            let world_from_foot = world.world_from_body(foot).rotation;
            // Unit joint axes in foot axes (orthonormal for a ball joint): τ_w = R Σ τ_k a_k.
            let ankle: DVec3 = (o..o + n)
                .map(|k| world_from_foot * model.axes()[k].angular * self.torque[k])
                .sum();
            let shift = DVec2::new(-ankle.z, ankle.x) / s.foot_force[side];
            let cop = ground_point(s.foot_cop[side]);
            let scale = fraction_inside(s.foot_hull(side), cop, shift, cop_margin_m);
            if scale < 1.0 {
                self.torque[o..o + n].iter_mut().for_each(|t| *t *= scale);
                self.ankle_limited[side] = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions, TrackRun};
    use crate::tracking::{Tracker, TrackingParams};

    /// The idle clip in full mode, settled on both feet for 0.5 s.
    fn standing() -> TrackRun {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        for _ in 0..500 {
            run.step();
        }
        run
    }

    /// COM velocity after `steps` of holding the current targets, with `force` pushed by the
    /// stance legs (recomputed every step), and whether an ankle was capped.
    fn com_velocity_after(run: &TrackRun, force: DVec3, steps: usize) -> (DVec3, bool) {
        let mut world = run.world.clone();
        let mut tracker = Tracker::new(&world);
        let mut balance = Balance::new(&world, &run.character);
        let n = run.character.body_count();
        let (scale, dynamic) = (vec![1.0; n], vec![true; n]);
        let mut limited = false;
        for _ in 0..steps {
            let params = TrackingParams::default();
            tracker.apply(
                &mut world,
                &run.character,
                run.targets(),
                &params,
                &scale,
                &dynamic,
            );
            balance.support.update(&world);
            balance.leg_torques(&world, force, BalanceParams::default().cop_margin_m);
            limited |= balance.ankle_limited.iter().any(|&l| l);
            for (t, b) in world.tau_mut().iter_mut().zip(balance.torque()) {
                *t += b;
            }
            world.step(run.options.dt);
        }
        (world.com_velocity(), limited)
    }

    #[test]
    fn stance_leg_torques_accelerate_the_com_along_the_force() {
        let run = standing();
        // 50 ms: joint torques are internal, so the COM only moves once the ground pushes back,
        // which the penalty contact does within a few steps.
        let steps = 50;
        let t = steps as f64 * run.options.dt;
        let m = run.world.model().total_mass();
        let (base, _) = com_velocity_after(&run, DVec3::ZERO, steps);
        for force in [DVec3::new(20.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -20.0)] {
            let (v, limited) = com_velocity_after(&run, force, steps);
            let dv = v - base;
            let ideal = force * t / m;
            let along = dv.dot(force.normalize());
            let across = (dv - along * force.normalize()).length();
            eprintln!(
                "F = {force} N for {t} s: Δv_com = {dv} m/s (ideal {ideal}), ankle capped {limited}"
            );
            assert!(
                along > 0.3 * ideal.length(),
                "pushed along F: {dv} vs {ideal}"
            );
            assert!(
                along < 1.5 * ideal.length(),
                "not more than F: {dv} vs {ideal}"
            );
            assert!(across < 0.5 * along, "mostly along F: {dv}");
        }
    }

    #[test]
    fn a_desired_ground_point_moves_the_desired_com_by_its_share() {
        // The stepper's weight shift: the desired COM goes the share of the way from the
        // mocap's toward the point on the ground, its height left alone.
        let run = standing();
        let desired = |ground: Option<(DVec2, f64)>| {
            let mut world = run.world.clone();
            let mut balance = Balance::new(&world, &run.character);
            balance.desired_ground = ground;
            let params = BalanceParams::default();
            let dt = run.options.dt;
            balance.apply_with_support(
                &mut world,
                run.ghost(),
                &run.character,
                &params,
                dt,
                None,
                [true; 2],
            );
            balance.target.desired
        };
        let mocap = desired(None);
        let g = DVec2::new(mocap.x + 0.1, mocap.z - 0.05);
        let whole = desired(Some((g, 1.0)));
        assert!(
            (whole - DVec3::new(g.x, mocap.y, g.y)).length() < 1e-12,
            "{whole} {mocap}"
        );
        let half = desired(Some((g, 0.5)));
        let mid = DVec3::new(mocap.x + 0.05, mocap.y, mocap.z - 0.025);
        assert!((half - mid).length() < 1e-12, "{half} {mocap}");
        assert_eq!(desired(Some((g, 0.0))), mocap);
    }

    #[test]
    fn the_com_force_pulls_toward_the_target_damps_and_is_capped() {
        let p = BalanceParams::default();
        let w = std::f64::consts::TAU * p.frequency_hz;
        let f = com_force(&p, 70.0, DVec3::new(0.01, 0.3, 0.0), DVec3::ZERO);
        assert!(
            (f - DVec3::new(70.0 * w * w * 0.01, 0.0, 0.0)).length() < 1e-9,
            "{f}"
        );
        let f = com_force(&p, 70.0, DVec3::ZERO, DVec3::new(0.0, -1.0, -0.01));
        assert!(
            (f - DVec3::new(0.0, 0.0, -70.0 * 2.0 * w * 0.01)).length() < 1e-9,
            "{f}"
        );
        let f = com_force(&p, 70.0, DVec3::new(-1.0, 0.0, 1.0), DVec3::ZERO);
        assert!(
            (f.length() - p.max_force_n).abs() < 1e-9 && f.x < 0.0 && f.z > 0.0,
            "{f}"
        );
    }

    /// World-frame torque of the foot's own joint (the ankle) in `torque`, N·m.
    fn ankle_torque(world: &World, foot: BodyId, torque: &[f64]) -> DVec3 {
        let model = world.model();
        let body = model.body(foot);
        let r = world.world_from_body(foot).rotation;
        (body.v_offset..body.v_offset + body.nv())
            .map(|k| r * model.axes()[k].angular * torque[k])
            .sum()
    }

    #[test]
    fn no_stance_foot_gives_no_torque_and_a_large_force_keeps_the_cop_in_the_feet() {
        let run = standing();
        let mut balance = Balance::new(&run.world, &run.character);
        balance.leg_torques(&run.world, DVec3::new(100.0, 0.0, 0.0), 0.01);
        assert!(
            balance.torque().iter().all(|&t| t == 0.0),
            "no update: no stance"
        );
        balance.support.update(&run.world);
        assert_eq!(balance.support.stance, [true, true]);
        let margin = 0.01;
        for force in [DVec3::new(2000.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -2000.0)] {
            balance.leg_torques(&run.world, force, margin);
            assert!(
                balance.ankle_limited.iter().all(|&l| l),
                "{:?}",
                balance.ankle_limited
            );
            let s = &balance.support;
            for side in 0..2 {
                let foot = s.feet[side].expect("two feet");
                let tau = ankle_torque(&run.world, foot, balance.torque());
                let cop =
                    ground_point(s.foot_cop[side]) + DVec2::new(-tau.z, tau.x) / s.foot_force[side];
                let inside = crate::support::signed_distance(s.foot_hull(side), cop);
                eprintln!(
                    "F {force}: foot {side} ankle {tau} N·m, predicted CoP {inside:.4} m inside"
                );
                assert!((inside - margin).abs() < 1e-9, "on the margin: {inside}");
            }
            // The hips and knees keep their full share.
            assert!(balance.torque().iter().any(|&t| t.abs() > 10.0));
        }
    }

    #[test]
    fn an_ankle_torque_moves_the_centre_of_pressure_as_predicted() {
        // Checks the sign of Δc = (−τ_z, τ_x)/N against the contact model: a small extra
        // torque on the left ankle, held for 20 ms with the servos holding the pose.
        let run = standing();
        let foot = run
            .character
            .body_id(crate::support::foot_bodies(&run.character)[0].expect("left foot"));
        let model = run.world.model();
        let body = model.body(foot);
        let r = run.world.world_from_body(foot).rotation;
        let cop_after = |extra: DVec3| {
            let mut world = run.world.clone();
            let mut tracker = Tracker::new(&world);
            let n = run.character.body_count();
            let (scale, dynamic) = (vec![1.0; n], vec![true; n]);
            let mut support = Support::new(&world, &run.character);
            for _ in 0..20 {
                let params = TrackingParams::default();
                tracker.apply(
                    &mut world,
                    &run.character,
                    run.targets(),
                    &params,
                    &scale,
                    &dynamic,
                );
                // The world torque `extra` in the joint's coordinates (unit axes in foot axes).
                for k in 0..body.nv() {
                    world.tau_mut()[body.v_offset + k] +=
                        (r * model.axes()[body.v_offset + k].angular).dot(extra);
                }
                world.step(run.options.dt);
            }
            support.update(&world);
            (ground_point(support.foot_cop[0]), support.foot_force[0])
        };
        let (base, n) = cop_after(DVec3::ZERO);
        for extra in [DVec3::new(5.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 5.0)] {
            let (cop, _) = cop_after(extra);
            let predicted = DVec2::new(-extra.z, extra.x) / n;
            let moved = cop - base;
            eprintln!("ankle torque {extra} N·m: CoP moved {moved} m, predicted {predicted} m");
            assert!(
                moved.dot(predicted) > 0.5 * predicted.length_squared(),
                "{moved} vs {predicted}"
            );
        }
    }

    #[test]
    fn balance_keeps_the_idle_character_standing_longer_than_without() {
        struct Figures {
            fall_time: Option<f64>,
            seconds: f64,
            min_margin: f64,
            outside: f64,
            capped_steps: usize,
            max_force: f64,
            normalized_rms: Option<DVec2>,
        }
        let run_full = |balance: Option<BalanceParams>| {
            // Stance gains off for both: they alone keep the idle character up, and the test
            // is about what the balance term adds to plain tracking.
            let mut run = idle_run(TrackOptions {
                mode: Mode::Full,
                balance,
                stance_gains: balance.is_some(),
                ..TrackOptions::default()
            });
            let steps = (run.reference.duration_s() / run.options.dt) as usize;
            let (mut min_margin, mut capped_steps, mut max_force) = (f64::INFINITY, 0, 0.0_f64);
            let (mut outside, mut counted) = (0usize, 0usize);
            for i in 0..steps {
                run.step();
                if let Some(b) = &run.balance
                    && i >= 100
                {
                    let margin = b.support.com_margin(&run.world);
                    min_margin = min_margin.min(margin);
                    outside += usize::from(margin < 0.0);
                    counted += 1;
                    capped_steps += usize::from(b.ankle_limited.iter().any(|&l| l));
                    max_force = max_force.max(b.force.length());
                }
            }
            let m = run.metrics();
            assert!(!m.non_finite);
            let f = Figures {
                fall_time: m.fall_time_s,
                seconds: m.sim_seconds,
                min_margin,
                outside: outside as f64 / counted.max(1) as f64,
                capped_steps,
                max_force,
                normalized_rms: run.balance.as_ref().and_then(Balance::normalized_com_rms),
            };
            eprintln!(
                "balance {}: fall at {:?} of {:.2} s; COM RMS {:.4} m; joint RMS {:.2}°; \
                 COM margin ≥ {:.4} m, outside in {:.2} % of steps; ankle capped in {} steps; |F| ≤ {:.1} N; (s, p) RMS {:?}",
                balance.is_some(),
                f.fall_time,
                f.seconds,
                m.com_rms_m,
                m.joint_rms_deg,
                f.min_margin,
                100.0 * f.outside,
                f.capped_steps,
                f.max_force,
                f.normalized_rms
            );
            f
        };
        let without = run_full(None);
        let with = run_full(Some(BalanceParams::default()));
        // Without balance (and stance gains) the character falls within the clip; with them,
        // it does not.
        assert!(without.fall_time.is_some_and(|t| t < without.seconds));
        assert_eq!(
            with.fall_time, None,
            "stands for the whole {:.2} s",
            with.seconds
        );
        // After the first 0.1 s the COM stays over the support polygon (but for moments when
        // a foot's contacts flicker as it rolls onto an edge).
        assert!(
            with.outside < 0.02,
            "{} % outside, down to {} m",
            100.0 * with.outside,
            with.min_margin
        );
        let rms = with.normalized_rms.expect("two feet every step");
        assert!(
            rms.x < 0.2 && rms.y < 0.2,
            "simulated COM follows the mocap's: {rms}"
        );
    }
}
