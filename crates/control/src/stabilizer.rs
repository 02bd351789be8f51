//! Stabilizer: balance through the stance legs' targets, for servos too stiff to be pushed by
//! torques (after Kajita et al. 2010, the stabilizer of position-controlled humanoids).
//!
//! With stance gains ([`crate::stance_gains`]) the legs hold the body like a statue: the
//! balance term's torques ([`crate::balance`]) deflect the joints by a fraction of a
//! millimetre, and the whole body rocks on the edges of its soles as one rigid block, from
//! foot to foot or over the heels, with nothing in the joints to see it. A rocking block
//! keeps most of its energy at each landing, so a standing character that starts rocking
//! keeps rocking, and falls. The stabilizer measures what the ground does (the feet's loads
//! and centres of pressure from the contacts) and moves the servos' targets until it does what
//! balance needs:
//!
//! 1. **Desired CoP from the capture point.** With `ω = √(g/h)` (`h` the COM height), the
//!    capture point `ξ = c + ċ/ω` and the desired COM `c̄` ([`crate::com_target`], its rate
//!    left out: where a foot leaves the ground its mapping onto the simulated feet jumps),
//!    `p = ξ + (k/ω)(ξ − c̄)`, kept `margin_m` inside the soles of the feet in stance (flat or
//!    not: an ankle can put a raised heel back down).
//! 2. **Ankle pitch** (damping control): the stance feet turn relative to the pelvis, toes
//!    down for a CoP wanted further forward, `θ̇ = k_a (p − p_m)·f − θ/T_a`, with `p_m` the
//!    measured CoP and `f` the facing direction (perpendicular to the line between the
//!    ankles). Where `p` was cut at the soles' edge, a measured CoP already beyond the cut is
//!    not pulled back.
//! 3. **Leg length difference** (foot force difference control, while both reference feet
//!    stand): the load the right foot should carry more than the left, `(2s − 1) F` with `s`
//!    where `p` lies from the left ankle to the right and `F` the feet's total load, against
//!    the measured difference: `ż = k_z (Δf̄ − Δf) − z/T_z`. A straight leg cannot lengthen,
//!    so the other leg shortens by `|z|`. This is what stops the rocking: a lifted foot is
//!    reached down, a foot that lands too hard gives.
//!
//! The offsets reach the servos on the next step through
//! [`crate::tracking::Tracker::target_offset`], like the COM shift's ([`crate::com_shift`]):
//! per leg, the joint motion that turns its foot by `θ` (a foot in stance only) and moves it
//! up by the leg's shortening relative to the pelvis, the damped least-squares solution over
//! the leg's joints. Everything decays to zero without stance feet. `h`, in `ω`, is the COM's
//! height above the lowest sole corner in stance.

use glam::{DVec2, DVec3};
use sim_core::World;

use crate::Character;
use crate::com_shift::LegOffsets;
use crate::support::{
    Support, centroid, convex_hull, foot_bodies, ground_point, signed_distance, sole_corners,
};

/// Parameters of the stabilizer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilizerParams {
    /// Capture-point feedback gain `k`, 1/s.
    pub capture_gain_per_s: f64,
    /// Ankle pitch rate per metre of CoP error `k_a`, rad/(m·s).
    pub ankle_gain: f64,
    /// Time constant `T_a` with which the ankle offset returns to zero, s.
    pub ankle_return_s: f64,
    /// Largest ankle offset, rad.
    pub max_ankle_rad: f64,
    /// Leg length difference rate per newton of load difference error `k_z`, m/(N·s).
    pub load_gain: f64,
    /// Time constant `T_z` with which the length difference returns to zero, s.
    pub load_return_s: f64,
    /// Largest leg length difference, m.
    pub max_length_m: f64,
    /// How far inside the edge of the soles the desired CoP stays, m.
    pub margin_m: f64,
    /// Damping of the least-squares solve (rad or m per unit joint motion).
    pub damping: f64,
}

impl Default for StabilizerParams {
    /// Measured on the idle character (BENCHMARKS.md, "The stabilizer").
    fn default() -> StabilizerParams {
        StabilizerParams {
            capture_gain_per_s: 4.0,
            ankle_gain: 6.0,
            ankle_return_s: 0.5,
            max_ankle_rad: 0.2,
            load_gain: 3e-4,
            load_return_s: 0.5,
            max_length_m: 0.06,
            margin_m: 0.02,
            damping: 0.05,
        }
    }
}

/// Rows of a leg's least-squares system: foot rotation (3) and foot position (3).
const ROWS: usize = 6;

/// Rate at which the offsets decay without stance feet, 1/s.
const DECAY_PER_S: f64 = 5.0;

/// The stabilizer's state and scratch space (sized once; [`Stabilizer::update`] allocates
/// nothing).
#[derive(Clone, Debug)]
pub struct Stabilizer {
    /// Ankle offset: the stance feet's rotation relative to the pelvis, world frame, rad.
    pub ankle: DVec3,
    /// Leg length difference `z`, right minus left, m.
    pub length: f64,
    /// Desired CoP of the last update that had feet in stance, on the ground (`y = 0`), m.
    pub desired_cop: DVec3,
    /// Joint target offsets on the legs; a leg's rows are the foot's angular velocity and its
    /// sole centre's velocity.
    legs: LegOffsets<ROWS>,
    /// Per foot (left, right, as `Support::feet`): its sole's four corners in the foot's frame,
    /// m.
    corners: [Option<[DVec3; 4]>; 2],
    points: Vec<DVec2>,
    hull: Vec<DVec2>,
}

impl Stabilizer {
    /// A stabilizer for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> Stabilizer {
        let feet = foot_bodies(character).map(|f| f.map(|b| character.body_id(b)));
        Stabilizer {
            ankle: DVec3::ZERO,
            length: 0.0,
            desired_cop: DVec3::ZERO,
            legs: LegOffsets::new(world, character),
            corners: feet.map(|f| f.and_then(|f| sole_corners(world.model(), f))),
            points: Vec::with_capacity(8),
            hull: Vec::with_capacity(9),
        }
    }

    /// Joint target offsets of the last update (`nv`).
    pub fn offset(&self) -> &[f64] {
        self.legs.offset()
    }

    /// Zeroes the state and the offsets (the stabilizer switched off).
    pub fn reset(&mut self) {
        self.ankle = DVec3::ZERO;
        self.length = 0.0;
        self.legs.clear();
    }

    /// One step of `dt` (s): reads the contacts of `support` (updated this step), with
    /// `planted[side]` whether the reference foot stands, `desired` the desired COM and `com`,
    /// `com_velocity` the character's (world frame, m and m/s), and recomputes the offsets at
    /// the current pose.
    #[allow(clippy::too_many_arguments)] // one fact each: contacts, stance, targets, state, step
    pub fn update(
        &mut self,
        world: &World,
        support: &Support,
        planted: [bool; 2],
        desired: DVec3,
        com: DVec3,
        com_velocity: DVec3,
        params: &StabilizerParams,
        dt: f64,
    ) {
        self.legs.clear();
        // A clone copies lengths, not capacities: make sure the scratch never grows mid-run.
        self.points.reserve(8);
        self.hull.reserve(9);
        let (Some(left), Some(right)) = (support.feet[0], support.feet[1]) else {
            return;
        };
        // The soles of the feet in stance, whole, and the lowest of their corners (the floor
        // the COM height is measured from).
        self.points.clear();
        let mut floor = f64::INFINITY;
        for side in 0..2 {
            let (Some(foot), Some(corners), true) =
                (support.feet[side], self.corners[side], support.stance[side])
            else {
                continue;
            };
            let x = world.world_from_body(foot);
            for c in corners {
                let p = x.transform_point(c);
                floor = floor.min(p.y);
                self.points.push(ground_point(p));
            }
        }
        convex_hull(&mut self.points, &mut self.hull);
        let total = support.foot_force[0] + support.foot_force[1];
        let decay = (1.0 - DECAY_PER_S * dt).clamp(0.0, 1.0);
        let centre = centroid(&self.hull);
        let w = (world.model().gravity.length() / (com.y - floor).max(0.3)).sqrt();
        let ok = self.hull.len() >= 3
            && total > 0.0
            && w > 0.0
            && (com + com_velocity + desired).is_finite();
        let Some(centre) = centre.filter(|_| ok) else {
            self.ankle *= decay;
            self.length *= decay;
            self.offsets(world, support, params.damping);
            return;
        };
        let al = ground_point(world.world_from_body(left).translation);
        let ar = ground_point(world.world_from_body(right).translation);
        let across = (ar - al).normalize_or_zero();
        // The facing direction on the ground, (x, z): the line between the ankles turned by
        // a right angle, as `scenario::facing` has it (left × up).
        let forward = DVec2::new(across.y, -across.x);
        let xi = ground_point(com) + ground_point(com_velocity) / w;
        let wish = xi + (params.capture_gain_per_s / w) * (xi - ground_point(desired));
        let p = if signed_distance(&self.hull, wish) < params.margin_m {
            nearest_inside(&self.hull, wish, params.margin_m, centre)
        } else {
            wish
        };
        self.desired_cop = DVec3::new(p.x, 0.0, p.y);
        // 2. Ankle pitch on the CoP error, less what pulls back from a cut edge.
        let cop = (support.foot_cop[0] * support.foot_force[0]
            + support.foot_cop[1] * support.foot_force[1])
            / total;
        let cut = (wish - p).normalize_or_zero();
        let mut error = p - ground_point(cop);
        error -= cut * error.dot(cut).min(0.0);
        let axis = DVec3::Y.cross(DVec3::new(forward.x, 0.0, forward.y));
        let pitch = self.ankle.dot(axis);
        let max = params.max_ankle_rad.max(0.0);
        let pitch = (pitch
            + dt * (params.ankle_gain * error.dot(forward)
                - pitch / params.ankle_return_s.max(dt)))
        .clamp(-max, max);
        self.ankle = axis * pitch;
        // 3. Leg length difference on the load difference, both reference feet standing.
        if planted[0] && planted[1] {
            let width = (ar - al).length().max(1e-3);
            let s = ((p - al).dot(across) / width).clamp(0.0, 1.0);
            let wanted = (2.0 * s - 1.0) * total;
            let measured = support.foot_force[1] - support.foot_force[0];
            let max = params.max_length_m.max(0.0);
            self.length = (self.length
                + dt * (params.load_gain * (wanted - measured)
                    - self.length / params.load_return_s.max(dt)))
            .clamp(-max, max);
        } else {
            self.length *= decay;
        }
        self.offsets(world, support, params.damping);
    }

    /// Writes the joint target offsets for the current `ankle` and `length`, per leg: the
    /// damped least-squares joint motion that turns the foot (in stance) by `ankle` and moves
    /// it up by the leg's shortening, relative to the pelvis.
    fn offsets(&mut self, world: &World, support: &Support, damping: f64) {
        self.legs.clear();
        if self.ankle == DVec3::ZERO && self.length == 0.0 {
            return;
        }
        // A straight leg cannot lengthen: z > 0 shortens the left leg, z < 0 the right.
        let shorten = [self.length.max(0.0), (-self.length).max(0.0)];
        for side in 0..2 {
            let (Some(foot), Some(corners)) = (support.feet[side], self.corners[side]) else {
                continue;
            };
            let turn = if support.stance[side] {
                self.ankle
            } else {
                DVec3::ZERO
            };
            if turn == DVec3::ZERO && shorten[side] == 0.0 {
                continue;
            }
            let x = world.world_from_body(foot);
            let sole = 0.25 * corners.iter().map(|&c| x.transform_point(c)).sum::<DVec3>();
            // Rows: the foot's angular velocity and its sole centre's velocity.
            self.legs.add(
                world,
                (foot, sole),
                |w, p| [w.x, w.y, w.z, p.x, p.y, p.z],
                [turn.x, turn.y, turn.z, 0.0, shorten[side], 0.0],
                damping,
            );
        }
    }
}

/// A point `margin` inside the counter-clockwise convex `hull`, near `p`: `p` moved onto each
/// edge's line drawn `margin` inside whose wrong side it is on, a few passes over the edges
/// (the nearest such point when one or two edges are crossed, as past a box sole's side or
/// corner); toward `centre` where the passes do not get inside (a hull too narrow for the
/// margin).
fn nearest_inside(hull: &[DVec2], p: DVec2, margin: f64, centre: DVec2) -> DVec2 {
    let n = hull.len();
    let mut q = p;
    for _ in 0..4 {
        let mut moved = false;
        for i in 0..n {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            let inward = DVec2::new(a.y - b.y, b.x - a.x).normalize_or_zero();
            let d = (q - a).dot(inward) - margin;
            if d < 0.0 {
                q -= inward * d;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    if signed_distance(hull, q) >= margin - 1e-9 {
        return q;
    }
    let (mut inside, mut outside) = (centre, q);
    for _ in 0..30 {
        let m = 0.5 * (inside + outside);
        if signed_distance(hull, m) >= margin {
            inside = m;
        } else {
            outside = m;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ACT_AT_S, Direction, Setup, facing, idle_run, push, push_chest};

    /// The convex hull of `points` and its centroid.
    fn hull_of(points: &[[f64; 2]]) -> (Vec<DVec2>, DVec2) {
        let mut points: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        let mut hull = Vec::new();
        convex_hull(&mut points, &mut hull);
        let centre = centroid(&hull).expect("a hull");
        (hull, centre)
    }

    #[test]
    fn the_nearest_point_inside_keeps_the_along_edge_coordinate() {
        let (hull, centre) = hull_of(&[[0.0, 0.0], [0.1, 0.0], [0.1, 0.25], [0.0, 0.25]]);
        // Beyond the side x = 0.1: back to 2 cm inside it, y unchanged.
        let q = nearest_inside(&hull, DVec2::new(0.3, 0.05), 0.02, centre);
        assert!((q - DVec2::new(0.08, 0.05)).length() < 1e-12, "{q:?}");
        // Beyond a corner: the inner corner.
        let q = nearest_inside(&hull, DVec2::new(0.3, -0.3), 0.02, centre);
        assert!((q - DVec2::new(0.08, 0.02)).length() < 1e-12, "{q:?}");
        // Inside already: unchanged; a hull narrower than twice the margin: its centre.
        let p = DVec2::new(0.05, 0.2);
        assert_eq!(nearest_inside(&hull, p, 0.02, centre), p);
        let (narrow, c) = hull_of(&[[0.0, 0.0], [0.2, 0.0], [0.1, 0.01]]);
        let q = nearest_inside(&narrow, DVec2::new(0.1, -0.5), 0.02, c);
        assert!((q - c).length() < 1e-6, "{q:?} vs {c:?}");
    }

    /// The scenarios' setup without the gain scheduler or the capture steps, with or
    /// without the stabilizer.
    fn setup(stabilizer: bool) -> Setup {
        Setup {
            scheduler: None,
            stabilizer,
            stepping: false,
            ..Setup::default()
        }
    }

    /// The scenario's character with or without the stabilizer, pushed on the chest from
    /// `direction` with `force_n` for 0.2 s at [`ACT_AT_S`].
    fn pushed(stabilizer: bool, force_n: f64, direction: Direction) -> crate::scenario::Report {
        push(&setup(stabilizer), force_n, 0.2, direction).expect("runs")
    }

    #[test]
    fn the_stabilizer_holds_a_push_from_behind_that_topples_the_statue() {
        // 140 N from behind tips the stiff statue over its toes; the stabilizer's ankles move
        // the centre of pressure there in time, and the joints come back.
        let (with, without) = (
            pushed(true, 140.0, Direction::Back),
            pushed(false, 140.0, Direction::Back),
        );
        eprintln!("with: {with:?}\nwithout: {without:?}");
        assert!(without.fell, "{without:?}");
        assert!(!with.fell && !with.non_finite, "{with:?}");
        assert!(with.recovery_s.is_some_and(|s| s <= 2.0), "{with:?}");
    }

    #[test]
    fn after_a_side_push_the_stabilizer_stops_the_rocking_from_foot_to_foot() {
        // 80 N from the left: the statue tips onto one foot, lands on the other, and keeps
        // rocking (a slender rocking block keeps most of its energy at each landing). Over the
        // last two seconds, count the time a foot carries no load and the lateral COM speed.
        let rocking = |stabilizer: bool| {
            let mut run = idle_run(&setup(stabilizer), Vec::new()).expect("builds");
            let (mut unloaded, mut speed_sq, mut n) = (0.0, 0.0, 0);
            let mut pushed = false;
            while run.time() < 6.0 {
                if !pushed && run.time() + 1e-9 >= ACT_AT_S {
                    pushed = true;
                    let now = run.time();
                    push_chest(&mut run, Direction::Left, 80.0, now, 0.2).expect("a push");
                }
                run.step();
                if run.time() >= 4.0 {
                    let s = &run.stance.support;
                    if s.foot_force[0].min(s.foot_force[1]) < s.stance_force_n {
                        unloaded += run.options.dt;
                    }
                    let (_, left) = facing(&run);
                    speed_sq += run.world.com_velocity().dot(left).powi(2);
                    n += 1;
                }
            }
            assert!(!run.metrics().fell, "stabilizer {stabilizer}");
            (unloaded, (speed_sq / f64::from(n)).sqrt())
        };
        let (with, without) = (rocking(true), rocking(false));
        eprintln!("a foot unloaded, lateral COM speed RMS: with {with:?}, without {without:?}");
        assert!(with.0 < 0.25 * without.0, "{with:?} vs {without:?}");
        assert!(with.1 < 0.5 * without.1, "{with:?} vs {without:?}");
    }

    #[test]
    fn quiet_standing_costs_the_stabilizer_little_and_its_offsets_stay_small() {
        let run = |stabilizer: bool| {
            let mut run = idle_run(&setup(stabilizer), Vec::new()).expect("builds");
            let mut largest: f64 = 0.0;
            while run.time() < 6.0 {
                run.step();
                if let Some(b) = &run.balance {
                    largest = b
                        .stabilizer
                        .offset()
                        .iter()
                        .fold(largest, |m, x| m.max(x.abs()));
                }
            }
            (run.metrics(), largest)
        };
        let ((with, offset), (without, none)) = (run(true), run(false));
        eprintln!(
            "joint RMS {:.3}° with (largest offset {offset:.4} rad), {:.3}° without",
            with.joint_rms_deg, without.joint_rms_deg
        );
        assert_eq!(none, 0.0);
        assert!(!with.fell && with.foot_slide_m < 0.005, "{with:?}");
        assert!(offset > 0.0 && offset < 0.05, "{offset}");
        assert!(
            with.joint_rms_deg < without.joint_rms_deg + 0.2,
            "{with:?} vs {without:?}"
        );
    }
}
