//! Foot glue: a stance foot is held where it landed by stiff spring-dampers at the corners of
//! its sole, so it neither slides nor tips off its edge while a controller learns to stand.
//!
//! When a foot is in stance and not glued, each sole corner `p_i` is anchored at its current
//! world position `a_i` (the "ankle spring" of the issue: several points hold the orientation
//! as well as the position; a foot whose shape is not a box gets one point at its centre of
//! pressure, a pivot). Each step every corner gets
//!
//! `F_i = k (a_i − p_i) − b ṗ_i`
//!
//! at `p_i`, less the mean of the corners' vertical components when that mean pushes up (so
//! the glue holds the sole in place, flat and down on the ground, but never carries weight,
//! which is the ground contact's job), with the reaction taken by the world (the ground).
//! Holding down matters for a push from the side: the body tips over one foot and lifts the
//! other, and only a glue that keeps the lifted foot down makes the stance wide enough to
//! stop it.
//!
//! The corner springs are explicit, so their damping is bounded by the foot's own small mass
//! (`4 b·dt/m < 2`), far below what the slow mode they hold needs: a body rocking from one
//! glued foot to the other, whose inertia is the whole body's. So each foot glued flat (all its
//! corners held; a foot rolling off its heel or toes moves as the reference has it) is *held*:
//! a semi-implicit spring-damper on its pose. With `e` the held feet's pose errors to their
//! targets and `v` their velocities relative to the targets' (body axes, angular then linear,
//! six rows a foot), the wrench `w` solves
//!
//! `(I + dt D Λ⁻¹) w = −K e − D v`,   `D = dt K + B`,
//!
//! the spring-damper `−K (e + dt v⁺) − B v⁺` evaluated at the velocity `v⁺ = v + dt Λ⁻¹ w` it
//! leaves after the step, with the feet's mobility `Λ⁻¹ = J M⁻¹ Jᵀ` (`J` both feet's body
//! Jacobians, `M` the character's joint-space inertia plus the servos' and joints' implicit
//! terms, `dt kd + dt² kp + dt d` on its diagonal, exactly what sim-core's step integrates;
//! refreshed every ten steps, and every step for a weld's stiff gains). Against a foot's own
//! mass it acts at most as "stop in one step", however large the gains; against the whole
//! body it is the full spring-damper. The
//! two feet are solved together: standing on both is one closed loop, and two holds that each
//! took the other foot for free would both correct the same rocking and overshoot. By default
//! only the linear damping `hold_damping_ns_per_m` is on; it is not counted against the cap.
//! (An explicit corner damper beside a stiff hold makes it chatter, one step to the next: the
//! hold's prediction misses the corner's force. [`GlueParams::weld`] turns the corners off.)
//!
//! By default the corner springs hold only while they are needed ([`GlueParams::gate`]): their
//! forces and the hold's gains are scaled by the share a [`CaptureGate`] gives for the capture
//! point in the support polygon, none while it is 5 cm or more inside, all from 3 cm inside on,
//! and both feet are let go while the share is zero (a foot is anchored again where it stands
//! once it is needed; while the share is small but not zero a foot may creep from its anchors,
//! and the stretch then pulls at the share's strength, up to the cap, past which the foot slips
//! and is anchored again). Ungated, a standing character's glue pushes against its own legs: the
//! anchors stay where the feet landed while the feet creep and the contact gives, and the hold
//! damper works against the contact's vibration; on CMU 18_15, which stands on balance alone,
//! that was 1.2 body weights of glue (`BENCHMARKS.md`, "Assists only while needed"). A push
//! opens the gate at once, and SIMBICON's 350 N push still holds from every side.
//!
//! The *welded* glue ([`GlueParams::weld`]) holds the whole pose, stiffly, and follows the
//! mocap (`follow_reference`): the target is the pose where the foot landed, moved as the
//! reference foot has moved since, in the foot's own axes (a heel raise, a pivot on the ball
//! of the foot), never lower than where it landed; the glue then lets go only when the
//! reference sole's lowest point rises (`release_on_sole`: a dancer up on her toes keeps her
//! foot), and the run steers the ankle targets (`steer_ankles`) so the shank above a held foot
//! stands as the mocap's in the world ([`FootGlue::target_rotation`]): mocap feet are often
//! pitched several degrees from the flat foot the glue holds, and tracking the ankle's angle
//! would tilt the whole body by the difference.
//!
//! The glue lets go of a foot when its reference ankle rises more than `release_height_m` above where it is when that
//! foot stands flat (the mocap lifts it), when the COM is farther than `lost_m` from where it
//! should be (holding the feet would only make a falling character pivot about them), or when
//! the net glue force exceeds `cap_n` (the foot slips, and is glued again where it is on the
//! next step, like static friction). A corner the reference lifts more than
//! `corner_release_m` above the reference foot's lowest corner (a heel raised while the toes
//! stay down) is let go, and anchored again where it is when the reference puts it back. The
//! lift is measured against the foot's own lowest corner, not the floor: a capture's floor is
//! often a few centimetres off under one foot, and measured from the floor every corner of
//! that foot would count as lifted and the glue would hold nothing.

use glam::{DQuat, DVec3};
use sim_core::{BodyId, World, jacobian::body_jacobian, spatial::Transform};

use crate::Character;
use crate::com_target::ComTarget;
use crate::marker_solve::linalg::{cholesky_factor, cholesky_substitute};
use crate::support::{CaptureGate, RAISED_CORNER_M, Support};

/// The corner springs' default gate ([`GlueParams::gate`]): no glue while the capture point is
/// 5 cm or more inside the support polygon, all of it from 3 cm inside on.
pub const GATE: CaptureGate = CaptureGate {
    inset_m: 0.05,
    ramp_m: 0.02,
};

/// Parameters of the foot glue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlueParams {
    /// Spring stiffness per sole corner, N/m.
    pub stiffness_n_per_m: f64,
    /// Spring damping per sole corner, N·s/m.
    pub damping_ns_per_m: f64,
    /// A net glue force above this releases the foot, N.
    pub cap_n: f64,
    /// The reference foot this far above its lowest point releases the foot, m.
    pub release_height_m: f64,
    /// The COM this far (horizontally) from the desired COM releases both feet, m.
    pub lost_m: f64,
    /// A sole corner the reference lifts this far above the reference foot's lowest corner
    /// is let go, m.
    pub corner_release_m: f64,
    /// Semi-implicit damping of a held foot's velocity, N·s/m (0: none).
    pub hold_damping_ns_per_m: f64,
    /// Semi-implicit stiffness holding a held foot's origin at its target, N/m (0: none). A
    /// foot is held when every corner is glued (or, following the reference, any).
    pub weld_stiffness_n_per_m: f64,
    /// Semi-implicit stiffness holding a held foot's orientation at its target, N·m/rad (0:
    /// none).
    pub weld_stiffness_nm_per_rad: f64,
    /// Semi-implicit damping of a held foot's angular velocity, N·m·s/rad (0: none).
    pub weld_damping_nms_per_rad: f64,
    /// Whether a glued foot is held where the reference foot has moved it since touchdown
    /// (turned and shifted as the mocap's foot, in the foot's own axes, never lower than where
    /// it landed), rather than where it landed; a foot with some corners still held is held.
    pub follow_reference: bool,
    /// Whether a foot is let go only once the reference sole's lowest point rises
    /// `release_height_m` too (a dancer up on the toes keeps the foot), rather than on the
    /// ankle's rise alone.
    pub release_on_sole: bool,
    /// Whether a glued foot's ankle target turns the shank as the reference's in the world,
    /// from the held foot (see [`FootGlue::target_rotation`]), so a foot held flat where the
    /// mocap's is pitched does not tilt the body above it.
    pub steer_ankles: bool,
    /// Only while needed: the glue holds with the gate's share for the capture point in the
    /// support polygon ([`CaptureGate`]), and lets go of both feet while the share is zero (a
    /// foot is anchored again where it is once it is needed); `None`: always.
    pub gate: Option<CaptureGate>,
}

impl Default for GlueParams {
    /// 20 kN/m and 150 N·s/m per corner, four corners: a 1 cm slip is held with 800 N, and a
    /// foot of about 1 kg stays stable at a 1 ms step (`4 b·dt/m = 0.6`, `4 k·dt²/m = 0.08`);
    /// a semi-implicit 10 kN·s/m on each glued flat foot's velocity (about critical for the
    /// rocking of a 70 kg body on feet 18 cm apart; it was 20 kN·s/m while the hold's mobility
    /// left out the servos' implicit terms, and with them 10 kN·s/m keeps the corpus table's
    /// standing time, see BENCHMARKS.md); no weld;
    /// released above 2 500 N (about 3.6 body weights of a 70 kg character: holding a lifting
    /// foot down against SIMBICON's 350 N side push takes about 2 000 N), a 3 cm rise of the
    /// reference foot, or a COM 25 cm off its target; a corner the reference raises 1.5 cm
    /// above the foot's lowest is let go; held only while needed, from the capture point 5 cm
    /// inside the support polygon, fully from 3 cm (see the module docs).
    fn default() -> GlueParams {
        GlueParams {
            stiffness_n_per_m: 2.0e4,
            damping_ns_per_m: 150.0,
            cap_n: 2500.0,
            release_height_m: 0.03,
            lost_m: 0.25,
            corner_release_m: RAISED_CORNER_M,
            hold_damping_ns_per_m: 10_000.0,
            weld_stiffness_n_per_m: 0.0,
            weld_stiffness_nm_per_rad: 0.0,
            weld_damping_nms_per_rad: 0.0,
            follow_reference: false,
            release_on_sole: false,
            steer_ankles: false,
            gate: Some(GATE),
        }
    }
}

impl GlueParams {
    /// The welded glue: a glued foot is held as one rigid body, not by springs at its sole
    /// corners: a semi-implicit spring-damper on its whole pose, stiff in orientation (400
    /// kN·m/rad, 3 kN·m·s/rad) and firm in position (50 kN/m, 5 kN·s/m; stiffer only fights
    /// the ground's friction and the legs' servos harder), with the feet's mobility computed
    /// every step, that follows the mocap's foot since touchdown (a heel raised, a pivot on the
    /// ball of the foot), released only once the reference sole leaves the floor, with the
    /// ankle targets steered so the shank stands as the mocap's. It keeps dancers up that the
    /// corner springs let tip over their feet, with a glue force of one to three body weights
    /// and a large glue torque (see BENCHMARKS.md); it has no cap and no gate (it holds all the
    /// time).
    pub fn weld() -> GlueParams {
        GlueParams {
            stiffness_n_per_m: 0.0,
            damping_ns_per_m: 0.0,
            corner_release_m: 0.04,
            weld_stiffness_n_per_m: 5.0e4,
            weld_stiffness_nm_per_rad: 4.0e5,
            weld_damping_nms_per_rad: 3.0e3,
            hold_damping_ns_per_m: 5_000.0,
            follow_reference: true,
            release_on_sole: true,
            steer_ankles: true,
            gate: None,
            ..GlueParams::default()
        }
    }
}

/// The spring-damper force `k (a − p) − b ṗ` on a foot point `p` (m) moving at `p_dot` (m/s)
/// toward its anchor `a` (m), N.
pub fn glue_force(params: &GlueParams, anchor: DVec3, p: DVec3, p_dot: DVec3) -> DVec3 {
    params.stiffness_n_per_m * (anchor - p) - params.damping_ns_per_m * p_dot
}

/// Most anchor points per foot.
pub const MAX_POINTS: usize = 4;

/// One glued foot: its anchor points in the world and the same points in foot coordinates, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// The anchored points, world frame, m (the first `len`).
    pub world: [DVec3; MAX_POINTS],
    /// The same points on the foot, foot frame, m.
    pub foot: [DVec3; MAX_POINTS],
    /// How many points are used.
    pub len: usize,
    /// Which points hold (a point the reference lifts is let go).
    pub active: [bool; MAX_POINTS],
    /// The foot's orientation and origin when it was anchored (or last re-anchored), world.
    pub rotation: DQuat,
    /// See `rotation`, m.
    pub origin: DVec3,
    /// The reference foot's orientation at the same time, world.
    pub reference_rotation: DQuat,
    /// The reference foot's origin at the same time, world, m.
    pub reference_origin: DVec3,
}

impl Anchor {
    /// An anchor with no points, based at the foot's pose `foot` and the reference foot's
    /// `reference` (world).
    fn based(foot: Transform, reference: Transform) -> Anchor {
        let mut a = Anchor {
            world: [DVec3::ZERO; MAX_POINTS],
            foot: [DVec3::ZERO; MAX_POINTS],
            len: 0,
            active: [true; MAX_POINTS],
            rotation: DQuat::IDENTITY,
            origin: DVec3::ZERO,
            reference_rotation: DQuat::IDENTITY,
            reference_origin: DVec3::ZERO,
        };
        a.rebase(foot, reference);
        a
    }

    /// Takes the foot's pose `foot` and the reference foot's `reference` (world) as the ones
    /// the held pose is measured from (at touchdown, and when a corner comes back down).
    fn rebase(&mut self, foot: Transform, reference: Transform) {
        self.rotation = foot.rotation;
        self.origin = foot.translation;
        self.reference_rotation = reference.rotation;
        self.reference_origin = reference.translation;
    }
}

/// The foot glue's state across steps (sized once; [`FootGlue::apply`] allocates nothing).
#[derive(Clone, Debug)]
pub struct FootGlue {
    /// Stance and support polygon of the last step.
    pub support: Support,
    /// Per foot (left, right): the anchor while glued.
    pub anchor: [Option<Anchor>; 2],
    /// Per foot: the net glue force on the foot in the last step, world frame, N.
    pub force: [DVec3; 2],
    /// Per foot: the net glue torque about the foot's origin in the last step, N·m.
    pub torque: [DVec3; 2],
    /// Per foot: the height of the reference ankle (the foot's joint) when the foot stands
    /// flat, m.
    pub reference_floor: [f64; 2],
    /// Per foot: the height of the reference sole's lowest point when the foot stands, m.
    pub sole_floor: [f64; 2],
    /// Per foot: the orientation the hold drives a glued foot to in the last step.
    pub target_rotation: [Option<DQuat>; 2],
    /// Per foot: the hold's target pose of the last step (rotation, origin), world.
    last_target: [Option<(DQuat, DVec3)>; 2],
    /// The gate's share of the last step, in `[0, 1]` (1 without a gate): how much of the
    /// glue acted.
    pub share: f64,
    /// Per foot: the sole corners, foot frame (empty: anchor the centre of pressure).
    sole: [Vec<DVec3>; 2],
    hold: Hold,
}

/// Steps between two computations of the feet's mobilities (the pose of a glued stance
/// changes little in this time).
const HOLD_REFRESH_STEPS: u32 = 10;

/// The same for a hold with a weld's stiffness: every step. A stiff implicit hold stops the
/// foot in one step against the mobility it is given, so a mobility ten steps old (the other
/// leg swung meanwhile) overshoots: on the corpus' salsa the bodies blew up and were reset to
/// the mocap 4–12 times a clip.
const WELD_REFRESH_STEPS: u32 = 0;

/// The semi-implicit hold of glued feet: the feet's joint mobility `Λ⁻¹ = J M⁻¹ Jᵀ` (`J` the
/// two feet's body Jacobians stacked, `M` the character's joint-space inertia with the servos'
/// implicit terms) and the scratch to compute it (sized once: allocation-free). The two feet
/// are held together: a body standing on both is one closed loop, and two holds that each
/// assumed the other foot free would both correct the same rocking and overshoot.
#[derive(Clone, Debug)]
struct Hold {
    /// The model's joint-space inertia, `nv × nv`.
    full: Vec<f64>,
    /// The character's block of it, `n × n`, then its Cholesky factor (lower) in place.
    m: Vec<f64>,
    /// A foot's body Jacobian, `6 × nv`.
    jacobian: Vec<f64>,
    /// The feet's Jacobian rows over the character's columns, `12 × n` (left, then right).
    j: Vec<f64>,
    /// `M⁻¹ Jᵀ`: twelve columns of `n`, one after the other.
    y: Vec<f64>,
    /// The feet's mobility `J M⁻¹ Jᵀ`, 12 × 12 row-major, body axes of each foot (angular
    /// rows first); `None` until computed.
    mobility: Option<[f64; 144]>,
    /// Steps since the mobility was computed.
    age: u32,
    /// The character's first velocity index and its number of velocities.
    v0: usize,
    n: usize,
}

impl Hold {
    fn new(world: &World, character: &Character) -> Hold {
        let model = world.model();
        let nv = model.nv();
        let v0 = model.body(character.first_body).v_offset;
        let n = (0..character.body_count())
            .map(|b| model.body(character.body_id(b)).nv())
            .sum();
        Hold {
            full: vec![0.0; nv * nv],
            m: vec![0.0; n * n],
            jacobian: vec![0.0; 6 * nv],
            j: vec![0.0; 12 * n],
            y: vec![0.0; 12 * n],
            mobility: None,
            age: 0,
            v0,
            n,
        }
    }

    /// Computes the feet's mobility at the current pose for the step `dt` (a missing foot's
    /// rows are zero); `false` if the inertia was not positive definite (nothing is changed).
    fn refresh(&mut self, world: &mut World, feet: [Option<BodyId>; 2], dt: f64) -> bool {
        let nv = world.model().nv();
        let (v0, n) = (self.v0, self.n);
        world.mass_matrix_into(&mut self.full);
        for i in 0..n {
            for j in 0..n {
                self.m[i * n + j] = self.full[(v0 + i) * nv + v0 + j];
            }
        }
        // The servos' and joints' implicit terms: the armature sim-core adds to the diagonal
        // (`dt kd + dt² kp + dt d`), so the mobility is the one the step sees.
        let (pd, model) = (world.pd(), world.model());
        for body in &model.bodies()[1..] {
            for k in body.v_offset..body.v_offset + body.nv() {
                if (v0..v0 + n).contains(&k) {
                    let i = k - v0;
                    self.m[i * n + i] += dt * (pd.kd()[k] + body.damping) + dt * dt * pd.kp()[k];
                }
            }
        }
        if !cholesky_factor(&mut self.m, n) {
            return false;
        }
        self.j.iter_mut().for_each(|x| *x = 0.0);
        for (side, foot) in feet.into_iter().enumerate() {
            let Some(foot) = foot else {
                continue;
            };
            body_jacobian(world.model(), world.workspace(), foot, &mut self.jacobian);
            for r in 0..6 {
                let row = side * 6 + r;
                self.j[row * n..(row + 1) * n]
                    .copy_from_slice(&self.jacobian[r * nv + v0..r * nv + v0 + n]);
            }
        }
        // y_c = M⁻¹ Jᵀ e_c.
        for c in 0..12 {
            cholesky_substitute(
                &self.m,
                &self.j[c * n..(c + 1) * n],
                &mut self.y[c * n..(c + 1) * n],
                n,
            );
        }
        let mut m = [0.0; 144];
        for r in 0..12 {
            for c in 0..12 {
                m[r * 12 + c] = self.j[r * n..(r + 1) * n]
                    .iter()
                    .zip(&self.y[c * n..(c + 1) * n])
                    .map(|(j, y)| j * y)
                    .sum();
            }
        }
        self.mobility = Some(m);
        self.age = 0;
        true
    }
}

impl FootGlue {
    /// Foot glue for `character` in worlds of `world`'s model; `reference_floor` is the height
    /// of each reference ankle (left, right) when its foot stands flat, and `sole_floor` that
    /// of the reference sole's lowest point, m.
    pub fn new(
        world: &World,
        character: &Character,
        reference_floor: [f64; 2],
        sole_floor: [f64; 2],
    ) -> FootGlue {
        let support = Support::new(world, character);
        let sole = support.feet.map(|foot| {
            foot.and_then(|f| crate::support::sole_corners(world.model(), f))
                .map_or_else(Vec::new, |c| c.to_vec())
        });
        FootGlue {
            support,
            anchor: [None; 2],
            force: [DVec3::ZERO; 2],
            torque: [DVec3::ZERO; 2],
            reference_floor,
            sole_floor,
            target_rotation: [None; 2],
            last_target: [None; 2],
            share: 1.0,
            sole,
            hold: Hold::new(world, character),
        }
    }

    /// Updates stance from the last step's contacts, glues, holds or releases each foot, and
    /// applies the glue forces to `world` for the next step. `reference` is a world posed at
    /// the reference.
    pub fn apply(
        &mut self,
        world: &mut World,
        reference: &World,
        character: &Character,
        params: &GlueParams,
        dt: f64,
    ) {
        self.support.update(world);
        let bodies = &self.support.bodies;
        let com = bodies.com(world);
        // Only while needed: no glue (and no anchors) while the capture point is well inside.
        self.share = params.gate.map_or(1.0, |gate| {
            gate.share_for(&self.support, world, com, bodies.com_velocity(world))
        });
        if self.share == 0.0 {
            self.anchor = [None; 2];
            self.last_target = [None; 2];
            self.target_rotation = [None; 2];
            self.hold.mobility = None;
            self.force = [DVec3::ZERO; 2];
            self.torque = [DVec3::ZERO; 2];
            return;
        }
        let desired = ComTarget::compute(reference, world, character).desired;
        let off = (desired - com) * DVec3::new(1.0, 0.0, 1.0);
        // NaN counts as lost.
        let lost = off.length().is_nan() || off.length() > params.lost_m;
        for side in 0..2 {
            self.force[side] = DVec3::ZERO;
            self.torque[side] = DVec3::ZERO;
            let Some(foot) = self.support.feet[side] else {
                continue;
            };
            let lifted = reference.world_from_body(foot).translation.y - self.reference_floor[side]
                > params.release_height_m
                && (!params.release_on_sole
                    || crate::character::lowest_shape_point(reference, |b| b == foot)
                        - self.sole_floor[side]
                        > params.release_height_m);
            if lifted || lost {
                self.anchor[side] = None;
                self.last_target[side] = None;
                self.hold.mobility = None;
                continue;
            }
            let world_from_foot = world.world_from_body(foot);
            if self.anchor[side].is_none() && self.support.stance[side] {
                let mut a = Anchor::based(world_from_foot, reference.world_from_body(foot));
                if self.sole[side].is_empty() {
                    let cop = self.support.foot_cop[side];
                    a.world[0] = cop;
                    a.foot[0] = world_from_foot.inverse().transform_point(cop);
                    a.len = 1;
                } else {
                    for (i, &p) in self.sole[side].iter().take(MAX_POINTS).enumerate() {
                        a.foot[i] = p;
                        a.world[i] = world_from_foot.transform_point(p);
                        a.len = i + 1;
                    }
                }
                self.anchor[side] = Some(a);
            }
            let Some(anchor) = self.anchor[side].as_mut() else {
                continue;
            };
            // Corners the reference lifts (a heel raised, a toe-off) are let go; one that
            // comes back down is anchored again where it is.
            let reference_foot = reference.world_from_body(foot);
            let corner_y = anchor.foot.map(|p| reference_foot.transform_point(p).y);
            let lowest = corner_y[..anchor.len]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            for i in 0..anchor.len {
                let up = corner_y[i] - lowest > params.corner_release_m;
                if up {
                    anchor.active[i] = false;
                } else if !anchor.active[i] {
                    anchor.active[i] = true;
                    anchor.world[i] = world_from_foot.transform_point(anchor.foot[i]);
                    anchor.rebase(world_from_foot, reference_foot);
                    self.last_target[side] = None;
                }
            }
            let anchor = *anchor;
            let active = anchor.active[..anchor.len].iter().filter(|&&a| a).count();
            // The corners' vertical forces less their mean: the glue holds the sole flat and
            // in place, and leaves carrying the weight (or pulling the foot down) to the
            // ground contact.
            let origin = world_from_foot.translation;
            let mut forces = [DVec3::ZERO; MAX_POINTS];
            let mut points = [DVec3::ZERO; MAX_POINTS];
            let mut mean_y = 0.0;
            for i in 0..anchor.len {
                points[i] = world_from_foot.transform_point(anchor.foot[i]);
                if !anchor.active[i] {
                    continue;
                }
                forces[i] = glue_force(
                    params,
                    anchor.world[i],
                    points[i],
                    world.point_velocity(foot, points[i]),
                );
                mean_y += forces[i].y / active as f64;
            }
            // Only an upward mean comes off: the glue may hold a foot down (the body tipping
            // over the other foot lifts it) but never carries the weight.
            mean_y = mean_y.max(0.0);
            let (mut net, mut torque) = (DVec3::ZERO, DVec3::ZERO);
            for i in (0..anchor.len).filter(|&i| anchor.active[i]) {
                forces[i].y -= mean_y;
                // The gate's share; the cap below is on the force applied.
                forces[i] *= self.share;
                net += forces[i];
                torque += (points[i] - origin).cross(forces[i]);
            }
            // A NaN force fails the comparison and releases the foot too.
            if net.length().is_nan() || net.length() > params.cap_n {
                self.anchor[side] = None;
                self.last_target[side] = None;
                self.hold.mobility = None;
                continue;
            }
            for i in (0..anchor.len).filter(|&i| anchor.active[i]) {
                let ok = world.apply_force(foot, points[i], forces[i]);
                debug_assert!(ok.is_ok(), "finite by the cap test");
            }
            self.force[side] = net;
            self.torque[side] = torque;
        }
        self.hold_feet(world, reference, params, dt);
    }

    /// Adds the semi-implicit hold of the glued feet (see the module docs; `reference` is the
    /// world posed at the reference) to `world` and to the reported force and torque.
    fn hold_feet(&mut self, world: &mut World, reference: &World, params: &GlueParams, dt: f64) {
        // The gate's share scales the gains (1 without a gate).
        let b = params.hold_damping_ns_per_m.max(0.0) * self.share;
        let kl = params.weld_stiffness_n_per_m.max(0.0) * self.share;
        let ka = params.weld_stiffness_nm_per_rad.max(0.0) * self.share;
        let ba = params.weld_damping_nms_per_rad.max(0.0) * self.share;
        if (b == 0.0 && kl == 0.0 && ka == 0.0 && ba == 0.0) || dt.is_nan() || dt <= 0.0 {
            return;
        }
        self.target_rotation = [None; 2];
        let last_target = std::mem::take(&mut self.last_target);
        let mut next_target = [None; 2];
        let follow = params.follow_reference;
        // Only a foot held flat (every corner anchored): a foot rolling off its heel or toes
        // moves as the reference has it, and damping it cost the corpus 12 s of standing. A
        // hold that follows the reference rolls with it, and holds any foot still glued.
        let glued = [0, 1].map(|side| {
            let held = self.anchor[side].is_some_and(|a| {
                let active = &a.active[..a.len];
                active.iter().all(|&x| x) || (follow && active.iter().any(|&x| x))
            });
            held.then_some(self.support.feet[side]).flatten()
        });
        if glued.iter().all(Option::is_none) {
            return;
        }
        self.hold.age += 1;
        let refresh_after = if kl > 0.0 || ka > 0.0 || ba > 0.0 {
            WELD_REFRESH_STEPS
        } else {
            HOLD_REFRESH_STEPS
        };
        let stale = self.hold.age > refresh_after || self.hold.mobility.is_none();
        if stale && !self.hold.refresh(world, self.support.feet, dt) {
            return;
        }
        let Some(mobility) = self.hold.mobility else {
            return;
        };
        // The rows of the glued feet: six per foot (angular, then linear, body axes), those
        // with a gain (a row without one gets no wrench: `w = −K e − D v = 0`).
        let (mut rows, mut m) = ([0usize; 12], 0);
        let mut a = [0.0; 144];
        let mut rhs = [0.0; 12];
        let mut wrench = [[0.0; 6]; 2];
        let k = [ka, kl];
        let d = [dt * ka + ba, dt * kl + b];
        for side in 0..2 {
            let (Some(foot), Some(anchor)) = (glued[side], self.anchor[side]) else {
                continue;
            };
            let x = world.world_from_body(foot);
            let vel = world.body_velocity(foot);
            // The target: where the foot landed, or (following the reference) moved from
            // there as the reference foot has moved since, in the foot's own axes.
            let (target_rotation, target_origin) = if follow {
                let rf = reference.world_from_body(foot);
                let turned = anchor.reference_rotation.inverse() * rf.rotation;
                let moved = anchor.reference_rotation.inverse()
                    * (rf.translation - anchor.reference_origin);
                let mut origin = anchor.origin + anchor.rotation * moved;
                // Never into the ground: a reference foot still settling would press it there.
                origin.y = origin.y.max(anchor.origin.y);
                ((anchor.rotation * turned).normalize(), origin)
            } else {
                (anchor.rotation, anchor.origin)
            };
            self.target_rotation[side] = Some(target_rotation);
            // The target's own velocity (body axes of the foot), by difference with the last
            // step's target of the same anchor: the damping acts on the velocity relative to it.
            let (mut w_t, mut v_t) = (DVec3::ZERO, DVec3::ZERO);
            if let Some((r0, o0)) = last_target[side] {
                let mut dq = r0.inverse() * target_rotation;
                if dq.w < 0.0 {
                    dq = -dq;
                }
                let w_world = r0 * dq.to_scaled_axis() / dt;
                w_t = x.rotation.inverse() * w_world;
                v_t = x.rotation.inverse() * ((target_origin - o0) / dt);
            }
            next_target[side] = Some((target_rotation, target_origin));
            let mut turn = target_rotation.inverse() * x.rotation;
            if turn.w < 0.0 {
                turn = -turn;
            }
            let error = [
                turn.to_scaled_axis(),
                x.rotation.inverse() * (x.translation - target_origin),
            ];
            for r in 0..6 {
                let (g, i) = (r / 3, r % 3);
                if d[g] <= 0.0 {
                    continue;
                }
                let v = if g == 0 {
                    vel.angular[i] - w_t[i]
                } else {
                    vel.linear[i] - v_t[i]
                };
                rows[m] = side * 6 + r;
                // Divided by the row's D: the system below is then symmetric.
                rhs[m] = (-k[g] * error[g][i]) / d[g] - v;
                m += 1;
            }
        }
        if m == 0 {
            return;
        }
        // (I + dt D Λ⁻¹) w = −K e − D v, multiplied by D⁻¹: (D⁻¹ + dt Λ⁻¹) w = D⁻¹(−K e) − v,
        // symmetric positive definite.
        for (r, &row) in rows[..m].iter().enumerate() {
            for (c, &col) in rows[..m].iter().enumerate() {
                a[r * m + c] = dt * mobility[row * 12 + col];
            }
            a[r * m + r] += 1.0 / d[(row % 6) / 3];
        }
        let mut w = [0.0; 12];
        if !cholesky_factor(&mut a[..m * m], m) {
            return;
        }
        cholesky_substitute(&a[..m * m], &rhs[..m], &mut w[..m], m);
        for (r, &row) in rows[..m].iter().enumerate() {
            wrench[row / 6][row % 6] = w[r];
        }
        for side in 0..2 {
            let Some(foot) = glued[side] else {
                continue;
            };
            let w = wrench[side];
            let x = world.world_from_body(foot);
            let torque = x.rotation * DVec3::new(w[0], w[1], w[2]);
            let mut force = x.rotation * DVec3::new(w[3], w[4], w[5]);
            // A held pose holds the foot down, but never carries weight (a damper alone may
            // push up against a falling foot: it carries nothing at rest).
            if kl > 0.0 {
                force.y = force.y.min(0.0);
            }
            if force.is_finite()
                && torque.is_finite()
                && world.apply_force(foot, x.translation, force).is_ok()
                && world.apply_torque(foot, torque).is_ok()
            {
                self.force[side] += force;
                self.torque[side] += torque;
            }
        }
        self.last_target = next_target;
    }

    /// Sum of the net glue force magnitudes of the last step, N.
    pub fn force_magnitude(&self) -> f64 {
        self.force.iter().map(|f| f.length()).sum()
    }

    /// Sum of the net glue torque magnitudes of the last step, N·m.
    pub fn torque_magnitude(&self) -> f64 {
        self.torque.iter().map(|t| t.length()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions, TrackRun};

    #[test]
    fn the_hold_mobility_is_the_feet_one_step_response_to_a_push() {
        // J M⁻¹ Jᵀ with the servos' implicit terms is what one step does to the feet: a unit
        // wrench on the left foot changes both feet's velocities by dt times its column.
        let (run, mut glue, _) = glued_idle();
        let mut world = run.world.clone();
        let dt = run.options.dt;
        let feet = glue.support.feet;
        assert!(glue.hold.refresh(&mut world, feet, dt));
        let mobility = glue.hold.mobility.expect("computed");
        let [Some(left), Some(right)] = feet else {
            panic!("two feet");
        };
        let x = world.world_from_body(left);
        for axis in 0..6 {
            let (mut free, mut pushed) = (world.clone(), world.clone());
            let mut unit = DVec3::ZERO;
            unit[axis % 3] = 1.0;
            let ok = if axis < 3 {
                pushed.apply_torque(left, x.rotation * unit)
            } else {
                pushed.apply_force(left, x.translation, x.rotation * unit)
            };
            assert!(ok.is_ok());
            free.step(dt);
            pushed.step(dt);
            for (f, foot) in [left, right].into_iter().enumerate() {
                let (a, b) = (free.body_velocity(foot), pushed.body_velocity(foot));
                let dv = [b.angular - a.angular, b.linear - a.linear];
                for row in 0..6 {
                    let seen = dv[row / 3][row % 3];
                    let said = dt * mobility[(f * 6 + row) * 12 + axis];
                    assert!(
                        (seen - said).abs() <= 1e-6 + 1e-3 * said.abs(),
                        "foot {f} row {row}, wrench axis {axis}: {seen} seen, {said} said"
                    );
                }
            }
        }
    }

    #[test]
    fn a_welded_foot_keeps_its_pose_under_a_hard_push_where_the_corner_springs_let_it_roll() {
        // 250 N on the chest from the side for a second: the corner springs let the stance
        // foot roll over its edge; the weld holds it (it turns about as the idle mocap's foot
        // does, 1.4°) and does not chatter.
        let turn = |params: GlueParams| {
            let anim = crate::crowd::default_animation();
            let mut run = TrackRun::new(
                &anim.skeleton,
                &anim.clip,
                TrackOptions {
                    mode: Mode::Full,
                    balance: Some(crate::balance::BalanceParams::default()),
                    glue: Some(params),
                    ..TrackOptions::default()
                },
            )
            .expect("builds");
            let feet = crate::support::foot_bodies(&run.character)
                .map(|f| run.character.body_id(f.expect("two feet")));
            let chest = run.character.chest();
            let (mut turn, mut spin) = (0.0_f64, 0.0_f64);
            let mut start = None;
            for i in 0..3000 {
                if i == 1000 {
                    let push = crate::reactions::Push {
                        body: chest,
                        point: DVec3::ZERO,
                        force: DVec3::new(250.0, 0.0, 0.0),
                        start_s: run.time(),
                        duration_s: 1.0,
                    };
                    assert!(run.push(push).is_ok());
                }
                run.step();
                let now = feet.map(|f| run.world.world_from_body(f).rotation);
                let r0 = *start.get_or_insert(now);
                if i < 500 {
                    start = Some(now);
                    continue;
                }
                for k in 0..2 {
                    let mut d = now[k] * r0[k].inverse();
                    if d.w < 0.0 {
                        d = -d;
                    }
                    turn = turn.max(d.to_scaled_axis().length().to_degrees());
                    spin = spin.max(run.world.body_velocity(feet[k]).angular.length());
                }
            }
            assert!(!run.metrics().non_finite);
            (turn, spin, run.metrics().fell)
        };
        let (springs, _, _) = turn(ungated());
        let (weld, spin, fell) = turn(GlueParams::weld());
        eprintln!(
            "foot turn: weld {weld:.2}°, springs {springs:.2}°; welded foot spin {spin:.2} rad/s"
        );
        assert!(!fell, "the welded character stands the push");
        assert!(
            weld < 2.5 && springs > 3.0 * weld,
            "weld {weld}°, springs {springs}°"
        );
        // A hold that chattered spun the foot at 26 rad/s, one way then the other each step.
        assert!(spin < 2.0, "the held foot spins at {spin} rad/s");
    }

    #[test]
    fn the_glue_force_is_a_spring_damper_toward_the_anchor() {
        let p = ungated();
        let f = glue_force(&p, DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0), DVec3::ZERO);
        assert_eq!(f, DVec3::new(-0.01 * p.stiffness_n_per_m, 0.0, 0.0));
        let f = glue_force(&p, DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, 0.5));
        assert_eq!(f, DVec3::new(0.0, 0.0, -0.5 * p.damping_ns_per_m));
    }

    fn glue_step(run: &mut TrackRun, glue: &mut FootGlue, params: &GlueParams) {
        run.step();
        let ghost = run.ghost().clone();
        glue.apply(
            &mut run.world,
            &ghost,
            &run.character,
            params,
            run.options.dt,
        );
    }

    #[test]
    fn standing_feet_are_glued_at_their_sole_corners_and_released_when_the_reference_lifts() {
        let (mut run, mut glue, floor) = glued_idle();
        let params = ungated();
        for side in 0..2 {
            let a = glue.anchor[side].expect("both idle feet glued");
            assert_eq!(a.len, 4, "four sole corners of the box foot");
            for p in &a.world[..a.len] {
                assert!(p.y.abs() < 0.02, "on the ground: {a:?}");
            }
            assert!(glue.force[side].length() < params.cap_n);
        }
        // A reference foot far above its floor lets go.
        glue.reference_floor = [floor[0] - 1.0, floor[1]];
        glue_step(&mut run, &mut glue, &params);
        assert!(glue.anchor[0].is_none() && glue.force[0] == DVec3::ZERO);
        assert!(glue.anchor[1].is_some());
        // Back on its floor and still in stance, it is glued again where it is.
        glue.reference_floor = floor;
        glue_step(&mut run, &mut glue, &params);
        assert!(glue.anchor[0].is_some());
    }

    /// The corner springs with no gate: glued whenever a foot stands (the gate has its own
    /// test).
    fn ungated() -> GlueParams {
        GlueParams {
            gate: None,
            ..GlueParams::default()
        }
    }

    /// The idle run glued on both feet after 50 steps, with its glue and the reference ankle
    /// floors.
    fn glued_idle() -> (TrackRun, FootGlue, [f64; 2]) {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        // The idle clip stands flat: its ankles' heights now are their flat-stance heights.
        run.step();
        let floor = crate::support::foot_bodies(&run.character).map(|f| {
            let foot = run.character.body_id(f.expect("two feet"));
            run.ghost().world_from_body(foot).translation.y
        });
        let mut glue = FootGlue::new(&run.world, &run.character, floor, [0.0; 2]);
        for _ in 0..50 {
            glue_step(&mut run, &mut glue, &ungated());
        }
        assert!(glue.anchor.iter().all(Option::is_some));
        (run, glue, floor)
    }

    #[test]
    fn the_gate_scales_the_glue_it_applies_and_lets_go_at_zero_share() {
        let (run, glue, _) = glued_idle();
        let ghost = run.ghost().clone();
        let bodies = run.character.bodies();
        let g = run.world.model().gravity.length();
        let xi = crate::support::capture_point(
            bodies.com(&run.world),
            bodies.com_velocity(&run.world),
            g,
        );
        let margin = glue.support.signed_distance(xi);
        assert!(
            margin > 0.05,
            "the idle character stands well inside: {margin}"
        );
        // The corner springs alone: their force is linear in the share (the hold's
        // semi-implicit solve is not). A gate whose ramp is centred on the margin gives half.
        let corners = |inset: Option<f64>| GlueParams {
            hold_damping_ns_per_m: 0.0,
            gate: inset.map(|inset_m| CaptureGate {
                inset_m,
                ramp_m: 0.02,
            }),
            ..GlueParams::default()
        };
        // The glue of one step, and the velocities after the step it acts in.
        let after = |params: Option<GlueParams>| {
            let (mut run, mut glue) = (run.clone(), glue.clone());
            if let Some(p) = params {
                glue.apply(&mut run.world, &ghost, &run.character, &p, run.options.dt);
            }
            run.step();
            (glue, run.world.state().v.clone())
        };
        let (_, v_none) = after(None);
        let (full, v_full) = after(Some(corners(None)));
        let (half, v_half) = after(Some(corners(Some(margin + 0.01))));
        let (off, v_off) = after(Some(corners(Some(margin - 0.05))));
        assert_eq!(full.share, 1.0);
        assert!((half.share - 0.5).abs() < 1e-9, "{}", half.share);
        assert!(full.force_magnitude() > 1.0, "{:?}", full.force);
        for side in 0..2 {
            let d = half.force[side] - 0.5 * full.force[side];
            assert!(d.length() < 1e-9, "{d}");
        }
        // What it applies is half as well: the step's velocity change is.
        let change = |v: &[f64]| {
            v.iter()
                .zip(&v_none)
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>()
        };
        let (dv_full, dv_half) = (change(&v_full), change(&v_half));
        let scale = dv_full.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0);
        for (f, h) in dv_full.iter().zip(&dv_half) {
            assert!((h - 0.5 * f).abs() < 1e-6 * scale, "{h} vs {f}");
        }
        // At zero share it lets go of both feet and applies nothing.
        assert_eq!(off.share, 0.0);
        assert!(off.anchor.iter().all(Option::is_none) && off.force_magnitude() == 0.0);
        assert_eq!(v_off, v_none);
    }

    #[test]
    fn the_glue_holds_a_lifting_foot_down_but_never_carries_weight() {
        let (run, glue, _) = glued_idle();
        // The corner springs alone (the hold damper acts on the foot's velocity).
        let params = GlueParams {
            hold_damping_ns_per_m: 0.0,
            ..ungated()
        };
        let ghost = run.ghost().clone();
        // Anchors 1 cm under the sole: the foot is held down with the full spring force.
        let mut down = glue.clone();
        let mut up = glue.clone();
        for side in 0..2 {
            for p in down.anchor[side].as_mut().expect("glued").world.iter_mut() {
                p.y -= 0.01;
            }
            for p in up.anchor[side].as_mut().expect("glued").world.iter_mut() {
                p.y += 0.01;
            }
        }
        down.apply(
            &mut run.world.clone(),
            &ghost,
            &run.character,
            &params,
            1e-3,
        );
        up.apply(
            &mut run.world.clone(),
            &ghost,
            &run.character,
            &params,
            1e-3,
        );
        for side in 0..2 {
            // The four springs' extra pull, less what they pushed up at rest (the soles sink a
            // little into the penalty ground).
            let pull = 4.0 * 0.01 * params.stiffness_n_per_m;
            assert!(
                down.force[side].y < -0.25 * pull,
                "held down: {}",
                down.force[side]
            );
            // Anchors above the sole would lift the foot: the upward mean comes off.
            assert!(up.force[side].y.abs() < 1e-9, "no lift: {}", up.force[side]);
        }
    }

    #[test]
    fn a_reference_foot_above_the_floor_but_flat_keeps_every_corner_glued() {
        // A capture whose floor is 2 cm off under a foot: the whole reference foot floats, flat.
        // Measured from the foot's own lowest corner no corner is lifted, and all four hold
        // (measured from the floor, all four were let go and the glue held nothing).
        let (run, mut glue, _) = glued_idle();
        let mut ghost = run.ghost().clone();
        let root = ghost.model().body(run.character.first_body).q_offset;
        let mut q = ghost.state().q.clone();
        q[root + 1] += 0.02;
        ghost.set_q(&q).expect("finite");
        glue.apply(
            &mut run.world.clone(),
            &ghost,
            &run.character,
            &ungated(),
            1e-3,
        );
        for side in 0..2 {
            let a = glue.anchor[side].expect("still glued: below the release height");
            assert!(a.active[..a.len].iter().all(|&x| x), "{a:?}");
            assert!(glue.torque[side].is_finite());
        }
    }

    #[test]
    fn a_lost_com_or_a_tiny_cap_glues_nothing() {
        let mut run = idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        // A negative distance: the COM is always "lost".
        let lost = GlueParams {
            lost_m: -1.0,
            ..ungated()
        };
        let weak = GlueParams {
            cap_n: 0.0,
            ..ungated()
        };
        let mut a = FootGlue::new(&run.world, &run.character, [1.0; 2], [0.0; 2]);
        let mut b = a.clone();
        for _ in 0..50 {
            run.step();
            let ghost = run.ghost().clone();
            a.apply(&mut run.world.clone(), &ghost, &run.character, &lost, 1e-3);
            b.apply(&mut run.world.clone(), &ghost, &run.character, &weak, 1e-3);
            assert!(a.anchor.iter().all(Option::is_none) && a.force_magnitude() == 0.0);
            // Glued, then let go in the same step: the force is over the cap.
            assert!(b.anchor.iter().all(Option::is_none) && b.force_magnitude() == 0.0);
        }
        assert!(
            a.support.stance.iter().all(|&s| s),
            "the feet were in stance"
        );
    }
}
