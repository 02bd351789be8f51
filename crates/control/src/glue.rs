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
//! corners held; a foot rolling off its heel or toes moves as the reference has it) gets a
//! semi-implicit damper on its velocity `v` (body axes, at the foot's origin),
//!
//! `f = −(I + dt b Λ⁻¹)⁻¹ b v`,
//!
//! the damper `−b v⁺` at the velocity `v⁺ = v + dt Λ⁻¹ f` it leaves after the step, with the
//! foot's linear mobility `Λ⁻¹ = J M⁻¹ Jᵀ` (`J` the linear rows of its body Jacobian, `M` the
//! character's joint-space inertia, refreshed every few steps). Against the foot's own mass it
//! acts at most as "stop in one step", however large `b`; against the whole body it is the
//! full damper. (The servos' implicit terms make the true mobility smaller than `Λ⁻¹`, so the
//! force errs low.) It is not counted against the cap.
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

use glam::{DMat3, DVec3};
use sim_core::{BodyId, ShapeKind, World, jacobian::body_jacobian};

use crate::Character;
use crate::com_target::ComTarget;
use crate::marker_solve::linalg::{cholesky_factor, cholesky_substitute};
use crate::support::Support;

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
    /// Semi-implicit damping of a glued foot's velocity, N·s/m (0: none).
    pub hold_damping_ns_per_m: f64,
}

impl Default for GlueParams {
    /// 20 kN/m and 150 N·s/m per corner, four corners: a 1 cm slip is held with 800 N, and a
    /// foot of about 1 kg stays stable at a 1 ms step (`4 b·dt/m = 0.6`, `4 k·dt²/m = 0.08`);
    /// a semi-implicit 20 kN·s/m on each glued foot's velocity (critical for the rocking of a
    /// 70 kg body on feet 18 cm apart); released above 2 500 N (about 3.6 body weights of a 70 kg character: holding a lifting
    /// foot down against SIMBICON's 350 N side push takes about 2 000 N), a 3 cm rise of the
    /// reference foot, or a COM 25 cm off its target; a corner the reference raises 1.5 cm
    /// above the foot's lowest is let go.
    fn default() -> GlueParams {
        GlueParams {
            stiffness_n_per_m: 2.0e4,
            damping_ns_per_m: 150.0,
            cap_n: 2500.0,
            release_height_m: 0.03,
            lost_m: 0.25,
            corner_release_m: 0.015,
            hold_damping_ns_per_m: 20_000.0,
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
    /// Per foot: the sole corners, foot frame (empty: anchor the centre of pressure).
    sole: [Vec<DVec3>; 2],
    hold: Hold,
}

/// Steps between two computations of the feet's mobilities (the pose of a glued stance
/// changes little in this time).
const HOLD_REFRESH_STEPS: u32 = 10;

/// The semi-implicit hold of glued feet: each foot's mobility `Λ⁻¹ = J M⁻¹ Jᵀ` (body
/// Jacobian `J`, the character's joint-space inertia `M`) and the scratch to compute it
/// (sized once: allocation-free).
#[derive(Clone, Debug)]
struct Hold {
    /// The model's joint-space inertia, `nv × nv`.
    full: Vec<f64>,
    /// The character's block of it, `n × n`, then its Cholesky factor (lower) in place.
    m: Vec<f64>,
    /// A foot's body Jacobian, `6 × nv`.
    jacobian: Vec<f64>,
    /// `M⁻¹ Jᵀ` over the character's columns and the Jacobian's linear rows: three columns of
    /// `n`, one after the other.
    y: Vec<f64>,
    /// Per foot: the linear block of its mobility, body axes; `None` until computed.
    mobility: [Option<DMat3>; 2],
    /// Steps since the mobilities were computed.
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
            y: vec![0.0; n * 3],
            mobility: [None; 2],
            age: 0,
            v0,
            n,
        }
    }

    /// Computes the mobility of each foot in `feet` (`None`: skipped) at the current pose;
    /// `false` if the inertia was not positive definite (nothing is changed then).
    fn refresh(&mut self, world: &mut World, feet: [Option<BodyId>; 2]) -> bool {
        let nv = world.model().nv();
        let (v0, n) = (self.v0, self.n);
        world.mass_matrix_into(&mut self.full);
        for i in 0..n {
            for j in 0..n {
                self.m[i * n + j] = self.full[(v0 + i) * nv + v0 + j];
            }
        }
        if !cholesky_factor(&mut self.m, n) {
            return false;
        }
        for (side, foot) in feet.into_iter().enumerate() {
            let Some(foot) = foot else {
                continue;
            };
            body_jacobian(world.model(), world.workspace(), foot, &mut self.jacobian);
            // y_c = M⁻¹ Jᵀ e_c over the linear rows (3..6) of the body Jacobian.
            let row = |r: usize| (3 + r) * nv + v0..(3 + r) * nv + v0 + n;
            for c in 0..3 {
                cholesky_substitute(
                    &self.m,
                    &self.jacobian[row(c)],
                    &mut self.y[c * n..(c + 1) * n],
                    n,
                );
            }
            let entry = |r: usize, c: usize| -> f64 {
                let y = &self.y[c * n..(c + 1) * n];
                self.jacobian[row(r)]
                    .iter()
                    .zip(y)
                    .map(|(j, y)| j * y)
                    .sum()
            };
            let cols = [0, 1, 2].map(|c| DVec3::new(entry(0, c), entry(1, c), entry(2, c)));
            self.mobility[side] = Some(DMat3::from_cols(cols[0], cols[1], cols[2]));
        }
        self.age = 0;
        true
    }
}

/// The semi-implicit damping force `f = −(I + dt b Λ⁻¹)⁻¹ b v` (N, body axes, at the body
/// origin) on a body origin moving at `v` (m/s, body axes) with linear mobility `Λ⁻¹` (m/(N·s²),
/// the 3 × 3 block of `J M⁻¹ Jᵀ`), for the damping `b` (N·s/m) and step `dt` (s): the damper
/// `f = −b v⁺` evaluated at the velocity `v⁺ = v + dt Λ⁻¹ f` it leaves after the step.
/// However large `b`, it at most stops the point in one step, so it never overshoots.
pub fn hold_force(mobility: DMat3, v: DVec3, b: f64, dt: f64) -> DVec3 {
    let a = DMat3::IDENTITY + mobility * (dt * b);
    if a.determinant().abs() > 1e-12 {
        a.inverse() * (-b * v)
    } else {
        DVec3::ZERO
    }
}

impl FootGlue {
    /// Foot glue for `character` in worlds of `world`'s model; `reference_floor` is the height
    /// of each reference ankle (left, right) when its foot stands flat, m.
    pub fn new(world: &World, character: &Character, reference_floor: [f64; 2]) -> FootGlue {
        let support = Support::new(world, character);
        let sole = support.feet.map(|foot| {
            let Some(foot) = foot else {
                return Vec::new();
            };
            let shape = world
                .model()
                .shapes()
                .iter()
                .find(|s| s.body == foot && matches!(s.kind, ShapeKind::Box { .. }));
            match shape {
                Some(s) => {
                    let ShapeKind::Box { half_extents: h } = s.kind else {
                        return Vec::new();
                    };
                    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .map(|(x, z)| {
                            s.body_from_shape
                                .transform_point(DVec3::new(x * h.x, -h.y, z * h.z))
                        })
                        .to_vec()
                }
                None => Vec::new(),
            }
        });
        FootGlue {
            support,
            anchor: [None; 2],
            force: [DVec3::ZERO; 2],
            torque: [DVec3::ZERO; 2],
            reference_floor,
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
        let desired = ComTarget::compute(reference, world, character).desired;
        let off = (desired - self.support.bodies.com(world)) * DVec3::new(1.0, 0.0, 1.0);
        // NaN counts as lost.
        let lost = off.length().is_nan() || off.length() > params.lost_m;
        for side in 0..2 {
            self.force[side] = DVec3::ZERO;
            self.torque[side] = DVec3::ZERO;
            let Some(foot) = self.support.feet[side] else {
                continue;
            };
            let lifted = reference.world_from_body(foot).translation.y - self.reference_floor[side]
                > params.release_height_m;
            if lifted || lost {
                self.anchor[side] = None;
                self.hold.mobility[side] = None;
                continue;
            }
            let world_from_foot = world.world_from_body(foot);
            if self.anchor[side].is_none() && self.support.stance[side] {
                let mut a = Anchor {
                    world: [DVec3::ZERO; MAX_POINTS],
                    foot: [DVec3::ZERO; MAX_POINTS],
                    len: 0,
                    active: [true; MAX_POINTS],
                };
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
            let corner_y = |i: usize| reference_foot.transform_point(anchor.foot[i]).y;
            let lowest = (0..anchor.len).map(corner_y).fold(f64::INFINITY, f64::min);
            for i in 0..anchor.len {
                let up = corner_y(i) - lowest > params.corner_release_m;
                if up {
                    anchor.active[i] = false;
                } else if !anchor.active[i] {
                    anchor.active[i] = true;
                    anchor.world[i] = world_from_foot.transform_point(anchor.foot[i]);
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
                net += forces[i];
                torque += (points[i] - origin).cross(forces[i]);
            }
            // A NaN force fails the comparison and releases the foot too.
            if net.length().is_nan() || net.length() > params.cap_n {
                self.anchor[side] = None;
                self.hold.mobility[side] = None;
                continue;
            }
            for i in (0..anchor.len).filter(|&i| anchor.active[i]) {
                let ok = world.apply_force(foot, points[i], forces[i]);
                debug_assert!(ok.is_ok(), "finite by the cap test");
            }
            self.force[side] = net;
            self.torque[side] = torque;
        }
        self.hold_feet(world, params, dt);
    }

    /// Adds the semi-implicit damping of each glued foot's velocity (see the module docs) to
    /// `world` and to the reported force and torque.
    fn hold_feet(&mut self, world: &mut World, params: &GlueParams, dt: f64) {
        let b = params.hold_damping_ns_per_m.max(0.0);
        if b == 0.0 || dt.is_nan() || dt <= 0.0 {
            return;
        }
        // Only a foot held flat (every corner anchored): a foot rolling off its heel or toes
        // moves as the reference has it, and damping it cost the corpus 12 s of standing.
        let glued = [0, 1].map(|side| {
            let flat = self.anchor[side].is_some_and(|a| a.active[..a.len].iter().all(|&x| x));
            flat.then_some(self.support.feet[side]).flatten()
        });
        if glued.iter().all(Option::is_none) {
            return;
        }
        self.hold.age += 1;
        let stale = self.hold.age > HOLD_REFRESH_STEPS
            || (0..2).any(|side| glued[side].is_some() && self.hold.mobility[side].is_none());
        if stale && !self.hold.refresh(world, glued) {
            return;
        }
        for side in 0..2 {
            let (Some(foot), Some(mobility)) = (glued[side], self.hold.mobility[side]) else {
                continue;
            };
            let v = world.body_velocity(foot).linear;
            let x = world.world_from_body(foot);
            let force = x.rotation * hold_force(mobility, v, b, dt);
            if world.apply_force(foot, x.translation, force).is_ok() {
                self.force[side] += force;
            }
        }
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
    fn the_hold_damper_is_the_full_damper_on_a_heavy_body_and_at_most_stops_a_light_one() {
        let v = DVec3::new(0.1, -0.2, 0.05);
        // 70 kg: Λ⁻¹ = 1/70; b dt / m ≪ 1, so nearly −b v.
        let heavy = hold_force(DMat3::from_diagonal(DVec3::splat(1.0 / 70.0)), v, 2e4, 1e-3);
        let full = -2e4 * v;
        assert!((heavy - full).length() < 0.25 * full.length(), "{heavy}");
        // 0.1 kg: the explicit damper −b v would reverse it (b dt / m = 200); this one leaves
        // v⁺ = v + dt f / m with the same direction and a smaller speed.
        let m = 0.1;
        let light = hold_force(DMat3::from_diagonal(DVec3::splat(1.0 / m)), v, 2e4, 1e-3);
        let after = v + 1e-3 * light / m;
        assert!(
            after.dot(v) >= 0.0 && after.length() < 0.01 * v.length(),
            "{after}"
        );
        assert_eq!(hold_force(DMat3::IDENTITY, v, 0.0, 1e-3), DVec3::ZERO);
    }

    #[test]
    fn the_glue_force_is_a_spring_damper_toward_the_anchor() {
        let p = GlueParams::default();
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
        let params = GlueParams::default();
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
        let mut glue = FootGlue::new(&run.world, &run.character, floor);
        for _ in 0..50 {
            glue_step(&mut run, &mut glue, &GlueParams::default());
        }
        assert!(glue.anchor.iter().all(Option::is_some));
        (run, glue, floor)
    }

    #[test]
    fn the_glue_holds_a_lifting_foot_down_but_never_carries_weight() {
        let (run, glue, _) = glued_idle();
        // The corner springs alone (the hold damper acts on the foot's velocity).
        let params = GlueParams {
            hold_damping_ns_per_m: 0.0,
            ..GlueParams::default()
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
            &GlueParams::default(),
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
            ..GlueParams::default()
        };
        let weak = GlueParams {
            cap_n: 0.0,
            ..GlueParams::default()
        };
        let mut a = FootGlue::new(&run.world, &run.character, [1.0; 2]);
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
