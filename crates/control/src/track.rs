//! A tracking run: one character following one clip, stepped at a fixed `dt`, with metrics.
//! Shared by `puppetry track`, the viewer and the tests.

use glam::{DQuat, DVec3};
use mocap::{Clip, CurveError, CurveOptions, MotionCurve, Skeleton};
use sim_core::World;

use crate::anatomy::{Group, Part};
use crate::balance::{Balance, BalanceParams};
use crate::character::{Character, CharacterError, CharacterParams, lowest_shape_point};
use crate::glue::{FootGlue, GlueParams};
use crate::hand_of_god::{HandOfGod, HandOfGodParams};
use crate::joint_map::BodyPose;
use crate::reference::{BodyTargets, Reference};
use crate::tracking::{Tracker, TrackingParams, omega_dt};

/// Which joints the physics drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The root and legs follow the mocap exactly (kinematic joints, hybrid dynamics); the rest
    /// is simulated: the seed's "waist up".
    UpperBody,
    /// Every joint is simulated; without balance control the character may fall.
    Full,
}

impl Mode {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Mode::UpperBody => "upper-body",
            Mode::Full => "full",
        }
    }
}

/// Everything a tracking run is set up from.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackOptions {
    /// Upper-body or full.
    pub mode: Mode,
    /// Simulation step, s.
    pub dt: f64,
    /// Servo gains.
    pub tracking: TrackingParams,
    /// Character construction.
    pub character: CharacterParams,
    /// Spline smoothing of the reference.
    pub smoothing: CurveOptions,
    /// Rotation steps of the clip faster than this are spread out before fitting (capture
    /// glitches; see [`mocap::repair`]), rad/s; `None` keeps the clip as it is.
    pub max_joint_speed: Option<f64>,
    /// Balance control of the COM by the stance legs ([`crate::balance`]); `None` (the
    /// default) leaves it off. Meant for full mode: in upper-body mode the legs are kinematic
    /// (and their feet, exactly on the ground plane, make no contact), so it does nothing.
    pub balance: Option<BalanceParams>,
    /// The hand of God assist ([`crate::hand_of_god`]), an external force holding the COM
    /// over its target; `None` (the default) leaves it off.
    pub hand_of_god: Option<HandOfGodParams>,
    /// The foot glue assist ([`crate::glue`]), holding stance feet where they landed; `None`
    /// (the default) leaves it off.
    pub glue: Option<GlueParams>,
}

impl Default for TrackOptions {
    fn default() -> TrackOptions {
        TrackOptions {
            mode: Mode::UpperBody,
            dt: 1e-3,
            tracking: TrackingParams::default(),
            character: CharacterParams {
                joint_damping: 0.0,
                ..CharacterParams::default()
            },
            smoothing: CurveOptions::default(),
            max_joint_speed: Some(mocap::repair::MAX_JOINT_SPEED_RAD_S),
            balance: None,
            hand_of_god: None,
            glue: None,
        }
    }
}

/// Why a run could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// The character could not be built.
    #[error(transparent)]
    Character(#[from] CharacterError),
    /// The clip could not be fitted.
    #[error(transparent)]
    Curve(#[from] CurveError),
    /// The clip does not belong to the skeleton.
    #[error("the clip has {clip} joints but the skeleton {skeleton}")]
    Mismatch {
        /// Joints per frame of the clip.
        clip: usize,
        /// Joints of the skeleton.
        skeleton: usize,
    },
    /// `dt` is not a positive finite number.
    #[error("dt must be a positive number of seconds, got {0}")]
    BadStep(f64),
}

/// Metrics of a run so far (see [`TrackRun::metrics`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackMetrics {
    /// Simulated time, s.
    pub sim_seconds: f64,
    /// Whether the character fell: pelvis below half the reference pelvis height for 0.25 s,
    /// or head or trunk on the ground where the reference's are not.
    pub fell: bool,
    /// When the fall was detected (start of the low-pelvis window or the ground touch), s.
    pub fall_time_s: Option<f64>,
    /// RMS over steps and tracked joints of the geodesic angle between simulated and reference
    /// joint rotations, degrees.
    pub joint_rms_deg: f64,
    /// The same over the upper-body joints (spine, chest, neck, head, arms).
    pub upper_joint_rms_deg: f64,
    /// RMS distance between simulated and reference centre of mass, m.
    pub com_rms_m: f64,
    /// RMS distance between simulated and reference root (pelvis joint), m.
    pub root_rms_m: f64,
    /// Largest body speed seen, m/s (a run above 50 m/s is unstable).
    pub max_body_speed: f64,
    /// Whether any state became NaN or infinite.
    pub non_finite: bool,
    /// Steps taken.
    pub steps: u64,
    /// Mean over steps of the total assist force magnitude (hand of God plus each glued
    /// foot), N; 0 without assists.
    pub assist_mean_n: f64,
    /// Largest total assist force magnitude of one step, N.
    pub assist_max_n: f64,
    /// The character's weight `m |g|`, N (to compare the assist forces with).
    pub body_weight_n: f64,
}

/// A character tracking a clip in its own world (ground plane at y = 0). A clone is an
/// independent run from the same state (see [`crate::crowd`]).
#[derive(Clone)]
pub struct TrackRun {
    /// The simulated world.
    pub world: World,
    /// The character in it.
    pub character: Character,
    /// The reference motion (shifted so its feet rest on the ground).
    pub reference: Reference,
    /// Options the run was made with; `tracking` may be edited between steps.
    pub options: TrackOptions,
    /// Per body: whether it is simulated (false: played kinematically from the reference).
    pub dynamic: Vec<bool>,
    /// Per body: gain multiplier applied on top of the groups (1 = full).
    pub gain_scale: Vec<f64>,
    /// The balance term's state, present when [`TrackOptions::balance`] was set at
    /// construction (it runs while `options.balance` is `Some`).
    pub balance: Option<Balance>,
    /// The hand of God's state, present when [`TrackOptions::hand_of_god`] was set at
    /// construction (it runs while `options.hand_of_god` is `Some`).
    pub hand_of_god: Option<HandOfGod>,
    /// The foot glue's state, present when [`TrackOptions::glue`] was set at construction
    /// (it runs while `options.glue` is `Some`).
    pub glue: Option<FootGlue>,
    targets: BodyTargets,
    tracker: Tracker,
    ghost: World,
    qacc: Vec<f64>,
    ref_q: Vec<f64>,
    ref_v: Vec<f64>,
    slices: Vec<JointSlice>,
    sim_pose: BodyPose,
    acc: Accumulators,
    ground_offset: f64,
    repairs: Vec<mocap::repair::SpeedRepair>,
}

#[derive(Clone, Debug, Default)]
struct Accumulators {
    steps: u64,
    joint_sq: f64,
    joint_n: u64,
    upper_sq: f64,
    upper_n: u64,
    com_sq: f64,
    root_sq: f64,
    max_speed: f64,
    non_finite: bool,
    low_since: Option<f64>,
    fall_time: Option<f64>,
    assist_sum: f64,
    assist_max: f64,
}

fn is_upper(part: Part) -> bool {
    matches!(part.group(), Group::Arms | Group::Head) || matches!(part, Part::Spine | Part::Chest)
}

fn is_trunk_or_head(part: Part) -> bool {
    matches!(part, Part::Spine | Part::Chest | Part::Neck | Part::Head)
}

impl TrackRun {
    /// Builds the character for `skeleton`, fits `clip`, and poses the character at the first
    /// frame with the clip's lowest foot point on the ground.
    pub fn new(
        skeleton: &Skeleton,
        clip: &Clip,
        options: TrackOptions,
    ) -> Result<TrackRun, TrackError> {
        if clip.num_joints != skeleton.len() {
            return Err(TrackError::Mismatch {
                clip: clip.num_joints,
                skeleton: skeleton.len(),
            });
        }
        if !(options.dt > 0.0 && options.dt.is_finite()) {
            return Err(TrackError::BadStep(options.dt));
        }
        let (model, character) = Character::standalone(skeleton, &options.character)?;
        let mut ghost = World::new(model.clone());

        // Ground the reference: the lowest foot point over the whole clip goes to y = 0 (so a
        // clip that leaves the ground keeps its flight).
        let mut lowest = f64::INFINITY;
        // Each foot's own lowest point, for the glue's release height.
        let feet = crate::support::foot_bodies(&character).map(|f| f.map(|b| character.body_id(b)));
        let mut foot_floor = [f64::INFINITY; 2];
        for f in 0..clip.num_frames() {
            character.set_frame(
                &mut ghost,
                clip.frame_rotations(f),
                clip.frame_translations(f),
            );
            lowest = lowest.min(foot_lowest(&character, &ghost));
            for (floor, foot) in foot_floor.iter_mut().zip(feet) {
                if let Some(foot) = foot {
                    *floor = floor.min(body_lowest(&ghost, foot));
                }
            }
        }
        let ground_offset = if lowest.is_finite() { -lowest } else { 0.0 };
        let foot_floor = foot_floor.map(|h| {
            if h.is_finite() {
                h + ground_offset
            } else {
                0.0
            }
        });
        let mut grounded = clip.clone();
        let repairs = match options.max_joint_speed {
            Some(max) => mocap::repair::limit_rotation_speed(&mut grounded, max),
            None => Vec::new(),
        };
        for chain_joint in root_translation_joints(skeleton) {
            for f in 0..grounded.num_frames() {
                grounded.translations[f * grounded.num_joints + chain_joint].y += ground_offset;
            }
        }
        let curve = MotionCurve::fit(&grounded, &options.smoothing)?;
        let mut reference = Reference::new(curve);

        let mut world = World::new(model);
        let n = character.body_count();
        let mut targets = BodyTargets::new(n);
        reference.sample(&character, 0.0, &mut targets);
        let mut q = world.state().q.clone();
        character.write_q(world.model(), &targets.pose, &mut q);
        let mut v = vec![0.0; world.model().nv()];
        character.write_v(world.model(), &targets, &mut v);
        // Both have the model's sizes; the pose is finite.
        if world.set_q(&q).is_err() || world.set_v(&v).is_err() {
            debug_assert!(false, "initial state has the model's sizes");
        }
        let dynamic = (0..n)
            .map(|b| match options.mode {
                Mode::Full => true,
                Mode::UpperBody => b != 0 && character.plan.bodies[b].part.group() != Group::Legs,
            })
            .collect();
        let tracker = Tracker::new(&world);
        let balance = options.balance.map(|_| Balance::new(&world, &character));
        let hand_of_god = options.hand_of_god.map(|_| HandOfGod::default());
        let glue = options
            .glue
            .map(|_| FootGlue::new(&world, &character, foot_floor));
        let nv = world.model().nv();
        let slices = (0..n)
            .map(|b| {
                let body = world.model().body(character.body_id(b));
                JointSlice {
                    q: body.q_offset,
                    nq: body.nq(),
                    v: body.v_offset,
                    nv: body.nv(),
                }
            })
            .collect();
        Ok(TrackRun {
            tracker,
            balance,
            hand_of_god,
            glue,
            ghost,
            qacc: vec![0.0; nv],
            ref_q: q,
            ref_v: v,
            slices,
            sim_pose: BodyPose::identity(n),
            acc: Accumulators::default(),
            ground_offset,
            repairs,
            targets,
            dynamic,
            gain_scale: vec![1.0; n],
            world,
            character,
            reference,
            options,
        })
    }

    /// Vertical shift applied to the clip to put its lowest foot point on the ground, m.
    pub fn ground_offset(&self) -> f64 {
        self.ground_offset
    }

    /// Capture glitches spread out in the reference (see [`TrackOptions::max_joint_speed`]).
    pub fn repairs(&self) -> &[mocap::repair::SpeedRepair] {
        &self.repairs
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.state().t
    }

    /// The reference targets of the last step.
    pub fn targets(&self) -> &BodyTargets {
        &self.targets
    }

    /// A world posed at the reference (the ghost), updated every step.
    pub fn ghost(&self) -> &World {
        &self.ghost
    }

    /// `ω·dt` of the servos and whether it is too high for explicit PD at this step.
    pub fn stability(&self) -> (f64, bool) {
        let w = omega_dt(&self.options.tracking, self.options.dt);
        (
            w,
            !self.options.tracking.stable_pd && w > crate::tracking::EXPLICIT_OMEGA_DT_LIMIT,
        )
    }

    /// Advances one step of `options.dt`: samples the reference, plays kinematic bodies,
    /// applies the servos, steps the world, and accumulates the metrics of the state it started
    /// from.
    pub fn step(&mut self) {
        let t = self.world.state().t;
        let dt = self.options.dt;
        self.reference.sample(&self.character, t, &mut self.targets);
        self.measure(t);

        // Kinematic bodies follow the reference exactly: their coordinates are set to it and
        // their accelerations prescribed (hybrid dynamics).
        if self.dynamic.iter().any(|d| !d) {
            let model = self.world.model();
            self.character
                .write_q(model, &self.targets.pose, &mut self.ref_q);
            self.character
                .write_v(model, &self.targets, &mut self.ref_v);
            self.character
                .write_qacc(model, &self.targets, &mut self.qacc);
            for b in 0..self.character.body_count() {
                if self.dynamic[b] {
                    continue;
                }
                let s = self.slices[b];
                let state = self.world.state_mut();
                state.q[s.q..s.q + s.nq].copy_from_slice(&self.ref_q[s.q..s.q + s.nq]);
                state.v[s.v..s.v + s.nv].copy_from_slice(&self.ref_v[s.v..s.v + s.nv]);
                // The id and the slice length come from the model itself.
                let ok = self
                    .world
                    .set_kinematic(self.character.body_id(b), &self.qacc[s.v..s.v + s.nv]);
                debug_assert!(ok.is_ok());
            }
            self.world.update_kinematics();
        }
        self.tracker.apply(
            &mut self.world,
            &self.character,
            &self.targets,
            &self.options.tracking,
            &self.gain_scale,
            &self.dynamic,
        );
        // The ghost was posed at the reference of time t by `measure`.
        if let (Some(balance), Some(params)) = (&mut self.balance, &self.options.balance) {
            balance.apply(&mut self.world, &self.ghost, &self.character, params, dt);
        }
        let mut assist = 0.0;
        if let (Some(hog), Some(params)) = (&mut self.hand_of_god, &self.options.hand_of_god) {
            hog.apply(&mut self.world, &self.ghost, &self.character, params, dt);
            assist += hog.force.length();
        }
        if let (Some(glue), Some(params)) = (&mut self.glue, &self.options.glue) {
            glue.apply(&mut self.world, &self.ghost, params);
            assist += glue.force_magnitude();
        }
        self.acc.assist_sum += assist;
        self.acc.assist_max = self.acc.assist_max.max(assist);
        self.world.step(dt);
    }

    /// Runs until `seconds` of simulated time have passed (or the reference ends when `None`).
    pub fn run_for(&mut self, seconds: Option<f64>, mut progress: impl FnMut(f64)) {
        let end = seconds.unwrap_or_else(|| self.reference.duration_s());
        let steps = (end / self.options.dt).round().max(0.0) as u64;
        let every = (steps / 100).max(1);
        for i in 0..steps {
            self.step();
            if i % every == 0 {
                progress(i as f64 / steps.max(1) as f64);
            }
        }
        progress(1.0);
    }

    /// Accumulates the metrics of the current state against the targets of time `t`.
    fn measure(&mut self, t: f64) {
        let a = &mut self.acc;
        a.steps += 1;
        let finite = self
            .world
            .state()
            .q
            .iter()
            .chain(&self.world.state().v)
            .all(|x| x.is_finite());
        if !finite {
            a.non_finite = true;
            return;
        }
        let model = self.world.model();
        self.character
            .read_q(model, &self.world.state().q, &mut self.sim_pose);
        for b in 1..self.character.body_count() {
            let part = self.character.plan.bodies[b].part;
            let err = self.sim_pose.rotations[b]
                .angle_between(self.targets.pose.rotations[b])
                .to_degrees();
            a.joint_sq += err * err;
            a.joint_n += 1;
            if is_upper(part) {
                a.upper_sq += err * err;
                a.upper_n += 1;
            }
            let speed = self
                .world
                .body_velocity(self.character.body_id(b))
                .linear
                .length();
            a.max_speed = a.max_speed.max(speed);
        }
        let root_err = self.sim_pose.root_position - self.targets.pose.root_position;
        a.root_sq += root_err.length_squared();

        self.character
            .write_q(model, &self.targets.pose, &mut self.ref_q);
        // Same model, same length: cannot fail.
        let _ = self.ghost.set_q_at_rest(&self.ref_q);
        a.com_sq += (self.world.com() - self.ghost.com()).length_squared();

        // Falling: a low pelvis for 0.25 s, or head or trunk on the ground where the
        // reference's are not.
        if a.fall_time.is_none() {
            let ref_h = self.targets.pose.root_position.y;
            if self.sim_pose.root_position.y < 0.5 * ref_h {
                let since = *a.low_since.get_or_insert(t);
                if t - since >= FALL_WINDOW_S {
                    a.fall_time = Some(since);
                }
            } else {
                a.low_since = None;
            }
            for c in self.world.contacts() {
                let (body, other) = (c.body_a, c.body_b);
                if other != sim_core::BodyId::WORLD {
                    continue;
                }
                let Some(b) = self.character.plan_index(body) else {
                    continue;
                };
                if !is_trunk_or_head(self.character.plan.bodies[b].part) {
                    continue;
                }
                if body_lowest(&self.ghost, body) > REFERENCE_CLEARANCE_M {
                    a.fall_time = Some(t);
                    break;
                }
            }
        }
    }

    /// The metrics so far.
    pub fn metrics(&self) -> TrackMetrics {
        let a = &self.acc;
        let rms = |sq: f64, n: u64| if n == 0 { 0.0 } else { (sq / n as f64).sqrt() };
        TrackMetrics {
            sim_seconds: self.world.state().t,
            fell: a.fall_time.is_some() || a.non_finite,
            fall_time_s: a.fall_time,
            joint_rms_deg: rms(a.joint_sq, a.joint_n),
            upper_joint_rms_deg: rms(a.upper_sq, a.upper_n),
            com_rms_m: rms(a.com_sq, a.steps),
            root_rms_m: rms(a.root_sq, a.steps),
            max_body_speed: a.max_speed,
            non_finite: a.non_finite,
            steps: a.steps,
            assist_mean_n: if a.steps == 0 {
                0.0
            } else {
                a.assist_sum / a.steps as f64
            },
            assist_max_n: a.assist_max,
            body_weight_n: self.world.model().total_mass() * self.world.model().gravity.length(),
        }
    }

    /// The simulated pose as a mocap frame on the source skeleton: merged joints take the
    /// reference's values, everything else what the physics did.
    pub fn simulated_frame(&mut self, rotations: &mut Vec<DQuat>, translations: &mut Vec<DVec3>) {
        let pose = self.reference.joint_pose();
        rotations.clear();
        rotations.extend_from_slice(&pose.rotations);
        translations.clear();
        translations.extend_from_slice(&pose.translations);
        self.character.read_q(
            self.world.model(),
            &self.world.state().q,
            &mut self.sim_pose,
        );
        self.character
            .map
            .to_mocap(&self.sim_pose, rotations, translations);
    }
}

/// A pelvis below half the reference's height for this long counts as a fall, s.
const FALL_WINDOW_S: f64 = 0.25;
/// A head or trunk body of the reference this far above the ground is not touching it, m.
const REFERENCE_CLEARANCE_M: f64 = 0.05;

/// Lowest point of the shapes of one body, m.
pub(crate) fn body_lowest(world: &World, body: sim_core::BodyId) -> f64 {
    lowest_shape_point(world, |b| b == body)
}

/// Coordinate ranges of one body's joint in `q` and `v`.
#[derive(Clone, Copy, Debug, Default)]
struct JointSlice {
    q: usize,
    nq: usize,
    v: usize,
    nv: usize,
}

/// Joints whose translation moves the whole character: the root chain's translated joints.
fn root_translation_joints(skeleton: &Skeleton) -> Vec<usize> {
    skeleton
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.parent.is_none())
        .map(|(i, _)| i)
        .collect()
}

/// Lowest point of the character's feet (or of all its shapes, if it has no feet), m.
fn foot_lowest(character: &Character, world: &World) -> f64 {
    let is_foot = |body| {
        character
            .plan_index(body)
            .is_some_and(|b| matches!(character.plan.bodies[b].part, Part::Foot(_)))
    };
    let feet = lowest_shape_point(world, is_foot);
    if feet.is_finite() {
        feet
    } else {
        character.lowest_point(world)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::character::tests::test_skeleton;

    #[test]
    fn the_clips_lowest_foot_point_is_put_on_the_ground() {
        let s = test_skeleton();
        let mut clip = Clip::rest(&s, 3, 0.1);
        for f in 0..3 {
            clip.translations[f * s.len()].y = 2.0 + 0.1 * f as f64;
        }
        let run = TrackRun::new(&s, &clip, TrackOptions::default()).expect("builds");
        // Frame 0 is the lowest: the character starts with its soles at y = 0.
        let lowest = foot_lowest(&run.character, &run.world);
        assert!(lowest.abs() < 1e-9, "{lowest}");
        assert!(run.ground_offset() < -1.0, "{}", run.ground_offset());
    }

    #[test]
    fn upper_body_mode_plays_root_and_legs_exactly_and_simulates_the_rest() {
        let s = test_skeleton();
        let mut clip = Clip::rest(&s, 120, 1.0 / 60.0);
        let knee = s.find("LeftLeg").expect("knee");
        for f in 0..120 {
            clip.rotations[f * s.len() + knee] =
                glam::DQuat::from_rotation_x(0.5 * (f as f64 / 20.0).sin());
        }
        let mut run = TrackRun::new(&s, &clip, TrackOptions::default()).expect("builds");
        for _ in 0..1000 {
            run.step();
        }
        let m = run.metrics();
        assert!(!m.fell && !m.non_finite, "{m:?}");
        assert!(m.root_rms_m < 1e-6, "the root follows the mocap: {m:?}");
        assert!(m.upper_joint_rms_deg < 3.0, "{m:?}");
        let shin = run.character.plan.body_of_joint[knee];
        assert!(
            !run.dynamic[shin]
                && run.dynamic[run.character.body_with_part(Part::Head).expect("head")]
        );
    }

    #[test]
    fn idle_in_full_mode_stands_for_5_s_on_both_assists_with_a_small_mean_force() {
        let full = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let run_for = |options: TrackOptions| {
            let mut run = crate::test_skeletons::idle_run(options);
            run.run_for(Some(5.0), |_| {});
            let m = run.metrics();
            let cut = run.hand_of_god.as_ref().is_some_and(|h| h.cut_off);
            eprintln!(
                "fell {:?}; assist mean {:.1} N, max {:.1} N; weight {:.1} N; joint RMS {:.2}°; \
                 hand of God cut off {cut}",
                m.fall_time_s, m.assist_mean_n, m.assist_max_n, m.body_weight_n, m.joint_rms_deg
            );
            m
        };
        let bare = run_for(full.clone());
        assert!(bare.fell, "without help the idle character falls: {bare:?}");
        assert_eq!((bare.assist_mean_n, bare.assist_max_n), (0.0, 0.0));
        let m = run_for(TrackOptions {
            hand_of_god: Some(HandOfGodParams::default()),
            glue: Some(GlueParams::default()),
            ..full.clone()
        });
        assert!(!m.fell && !m.non_finite, "{m:?}");
        assert!((m.sim_seconds - 5.0).abs() < 1e-6);
        assert!(m.body_weight_n > 300.0, "{m:?}");
        assert!(m.assist_mean_n > 0.0, "the assists did something: {m:?}");
        assert!(
            m.assist_mean_n < 0.1 * m.body_weight_n,
            "mean assist below 10 % of the body weight: {m:?}"
        );
        // The hand of God alone is enough for the idle clip, well under its cap.
        let hog = run_for(TrackOptions {
            hand_of_god: Some(HandOfGodParams::default()),
            ..full
        });
        assert!(!hog.fell, "{hog:?}");
        assert!(
            hog.assist_max_n < HandOfGodParams::default().cap_n,
            "{hog:?}"
        );
    }

    /// A clone of a run used to lose every support point: `Support::update` kept points while
    /// `points.len() < points.capacity()`, and a cloned vector has no capacity, so the clone's
    /// balance saw no support polygon and the two runs parted after the feet touched down.
    #[test]
    fn a_cloned_run_keeps_its_support_points_and_steps_like_the_original() {
        let options = TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            ..TrackOptions::default()
        };
        let mut a = crate::test_skeletons::idle_run(options);
        let mut b = a.clone();
        for _ in 0..100 {
            a.step();
            b.step();
        }
        assert_eq!(a.world.state_hash(), b.world.state_hash());
    }
}
