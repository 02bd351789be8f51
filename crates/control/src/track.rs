//! A tracking run: one character following one clip, stepped at a fixed `dt`, with metrics.
//! Shared by `puppetry track`, the viewer and the tests.

use glam::{DQuat, DVec2, DVec3};
use mocap::{Clip, CurveError, CurveOptions, MotionCurve, Skeleton};
use sim_core::{BodyId, HealthLimits, World};

use crate::anatomy::{Group, Part};
use crate::balance::{Balance, BalanceParams};
use crate::character::{Character, CharacterError, CharacterParams, lowest_shape_point};
use crate::clearance::{Clearance, ClearanceParams};
use crate::com_target::ComTarget;
use crate::glue::{FootGlue, GlueParams};
use crate::hand_of_god::{HandOfGod, HandOfGodParams};
use crate::joint_map::BodyPose;
use crate::marker_springs::{MarkerParams, MarkerSprings};
use crate::reactions::{Event, PARK_X_M, PropDef, Push, ReactionParams, Reactions};
use crate::reference::{BodyTargets, Reference};
use crate::scenery::Scenery;
use crate::stance_gains::StanceGains;
use crate::state_machine::{MachineBuilder, Play, StateMachine};
use crate::stepping::{StepParams, Stepper};
use crate::support::ReferenceSupport;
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
    /// Stance-leg servos scaled by the inertia of the body they hold up rather than the foot
    /// below them ([`crate::stance_gains`]); on by default. Only full mode has stance feet.
    pub stance_gains: bool,
    /// Ankle targets of planted reference feet turned so the sole is flat on the ground: the
    /// capture's small foot tilts, harmless kinematically, would stand a stiff stance ankle
    /// on its heel or toe edge. Applied while the reference foot is within 1.5 cm of its
    /// lowest and tilted less than 10° (fading out by 3 cm and 20°); on by default, full mode
    /// only.
    pub flat_feet: bool,
    /// Swing feet carried a little higher than the mocap's ([`crate::clearance`]): the
    /// simulated stance stands lower than the reference, and a mocap swing foot that skims the
    /// floor would scuff it. On by default (3 cm); full mode only, and off while the welded
    /// glue ([`GlueParams::follow_reference`]) holds the feet: its dancers do not trip, and
    /// left on there the clearance cost them joint RMS and one corpus clip's standing time
    /// (`BENCHMARKS.md`, "Swing-foot clearance").
    pub clearance: Option<ClearanceParams>,
    /// Capture steps ([`crate::stepping`]) when the capture point leaves the soles: full mode
    /// with balance only, off while the glue is on (it holds the feet) and once balance is
    /// lost. `None` (the default) leaves the feet where the reference has them; the scenarios
    /// of [`crate::scenario`] turn it on.
    pub stepping: Option<StepParams>,
    /// Marker springs ([`crate::marker_springs`]), external forces pulling landmarks on the
    /// bodies toward the same landmarks on the reference; `None` (the default) leaves them
    /// off.
    pub markers: Option<MarkerParams>,
    /// Whether the joint servos track the reference (on by default). Off, the servos get zero
    /// gains (no stiffness, no damping, the stance legs included) and everything else runs:
    /// with [`TrackOptions::markers`] the springs alone drive the character.
    pub joint_tracking: bool,
    /// Impacts, the gain scheduler and losing balance ([`crate::reactions`]).
    pub reactions: ReactionParams,
    /// Props in the character's world (balls, parked until launched with
    /// [`TrackRun::launch`]).
    pub props: Vec<PropDef>,
    /// The health check after every step ([`World::health_of`] on the character's bodies):
    /// when the state breaks these limits (NaN, a runaway body, an energy blow-up), the run
    /// resets the character to the reference pose and velocity of that time, parks the props,
    /// restarts the controllers' internal state, switches the servos to stable PD if they were
    /// explicit, and reports [`Event::HealthReset`] instead of going on with garbage. A prop
    /// that goes non-finite or flies off at more than twice the speed limit is parked
    /// ([`Event::PropParked`]).
    /// On by default; `None` lets a blow-up run on (it shows in
    /// [`TrackMetrics::non_finite`]).
    pub health: Option<HealthLimits>,
    /// Static shapes (a table, a net), shapes held by the character (a paddle) and the props'
    /// surface ([`crate::scenery`]); empty by default.
    pub scenery: Scenery,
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
            stance_gains: true,
            flat_feet: true,
            clearance: Some(ClearanceParams::default()),
            stepping: None,
            markers: None,
            joint_tracking: true,
            reactions: ReactionParams::default(),
            props: Vec::new(),
            health: Some(HealthLimits::default()),
            scenery: Scenery::default(),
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
    /// A held shape names a part the character lacks, or scenery has a plane.
    #[error("scenery: {0}")]
    Scenery(String),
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
    /// foot plus each marker spring: all external forces a controller adds), N; 0 without
    /// assists.
    pub assist_mean_n: f64,
    /// Largest total assist force magnitude of one step, N.
    pub assist_max_n: f64,
    /// The character's weight `m |g|`, N (to compare the assist forces with).
    pub body_weight_n: f64,
    /// Mean over steps of the magnitude (Euclidean norm over the degrees of freedom) of the
    /// balance term's joint torques, N·m; 0 without balance.
    pub balance_mean_nm: f64,
    /// Mean over steps of the hand of God's force magnitude, N (counted in `assist_mean_n`);
    /// 0 without it.
    pub hand_of_god_mean_n: f64,
    /// Mean over steps of the summed net glue force magnitudes of the feet, N (counted in
    /// `assist_mean_n`); 0 without glue.
    pub glue_mean_n: f64,
    /// Mean over steps of the glue's net torque on the feet, N·m; 0 without glue.
    pub glue_torque_mean_nm: f64,
    /// Largest horizontal distance a foot moved while it stayed in stance, m (from where its
    /// stance began; full mode only).
    pub foot_slide_m: f64,
    /// Time the mocap's own COM spent outside the mocap's own support, s: the sole corners of
    /// the reference pose's standing feet ([`crate::support::ReferenceSupport`]). A clip
    /// with time here steps, lunges or jumps and cannot be tracked as a statue (full mode
    /// only; 0 otherwise).
    pub reference_unsupported_s: f64,
    /// Time the mocap stood a foot on the ball of the foot, s: the toe end of a reference sole
    /// on the floor and its heel raised ([`crate::support::ReferenceSupport::on_ball`]), which
    /// the simulated foot, one rigid box, meets only with its toe edge (full mode only; 0
    /// otherwise).
    pub reference_on_ball_s: f64,
    /// Mean over steps of the summed marker spring force magnitudes, N (also counted in
    /// `assist_mean_n`); 0 without markers.
    pub marker_mean_n: f64,
    /// Times the health check tripped and the character was reset to the reference
    /// ([`TrackOptions::health`]).
    pub health_resets: u32,
}

/// What the last step did, for traces and plots ([`TrackRun::last_step`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Time at the start of the step, s.
    pub t: f64,
    /// Normalised horizontal COM `(s, p)` of the reference between its feet (the estimate
    /// from the mocap, see [`crate::com_target`]).
    pub com_reference: Option<DVec2>,
    /// The same for the simulation between its feet.
    pub com_simulated: Option<DVec2>,
    /// Signed distance of the COM to the support polygon's edge, m (positive inside; −∞
    /// without ground contact; full mode only, else NaN).
    pub support_margin: f64,
    /// The same for the mocap: the reference COM to the reference's own support
    /// ([`crate::support::ReferenceSupport`]), m (full mode only, else NaN).
    pub reference_margin: f64,
    /// Total assist force magnitude, N.
    pub assist_n: f64,
    /// Magnitude of the balance torques, N·m.
    pub balance_nm: f64,
    /// RMS over the joints of the angle between simulated and reference rotations, degrees.
    pub joint_rms_deg: f64,
    /// The same over the upper body (spine, chest, neck, head and arms), degrees.
    pub upper_joint_rms_deg: f64,
}

/// A character tracking a clip in its own world (ground plane at y = 0), possibly shared with
/// companions ([`TrackRun::seated`]). A clone is an independent run from the same state (see
/// [`crate::crowd`]).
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
    /// The balance term's state, present once [`TrackOptions::balance`] has been set (at
    /// construction or before a step; it runs while `options.balance` is `Some`).
    pub balance: Option<Balance>,
    /// The hand of God's state, present once [`TrackOptions::hand_of_god`] has been set (it
    /// runs while `options.hand_of_god` is `Some`).
    pub hand_of_god: Option<HandOfGod>,
    /// The foot glue's state, present once [`TrackOptions::glue`] has been set (it runs
    /// while `options.glue` is `Some`).
    pub glue: Option<FootGlue>,
    /// The marker springs' state, present once [`TrackOptions::markers`] has been set (they
    /// run while `options.markers` is `Some`).
    pub markers: Option<MarkerSprings>,
    /// Stance inertias of the leg joints ([`crate::stance_gains`]), updated every step while
    /// [`TrackOptions::stance_gains`] is on.
    pub stance: StanceGains,
    /// The mocap's own support, measured every step in full mode.
    reference_support: ReferenceSupport,
    targets: BodyTargets,
    tracker: Tracker,
    /// The swing feet's clearance offsets of this step ([`TrackOptions::clearance`]).
    clearance: Clearance,
    /// The capture steps' state, while [`TrackOptions::stepping`] is on.
    stepper: Option<Stepper>,
    ghost: World,
    qacc: Vec<f64>,
    ref_q: Vec<f64>,
    ref_v: Vec<f64>,
    slices: Vec<JointSlice>,
    sim_pose: BodyPose,
    acc: Accumulators,
    ground_offset: f64,
    repairs: Vec<mocap::repair::SpeedRepair>,
    /// Per foot (left, right): plan index, sole up in the foot frame, height of the
    /// reference ankle when the foot stands flat (m).
    feet: [Option<(usize, DVec3, f64)>; 2],
    /// The glue's floors: per foot, the flat-stance ankle height, m.
    floors: [f64; 2],
    /// The glue's sole floors: per foot, the flat-stance lowest point, m.
    sole_floors: [f64; 2],
    /// Impact windows, the scheduler and the balance watch ([`crate::reactions`]).
    pub reactions: Reactions,
    /// The sim-core bodies of the props, in [`TrackOptions::props`] order.
    props: Vec<BodyId>,
    /// The model's shape indices of [`Scenery::held`], in order.
    held: Vec<usize>,
    /// Pushes not yet over.
    pushes: Vec<Push>,
    /// Per body: the blend of a switch back to kinematic, while it runs.
    blends: Vec<Option<Blend>>,
    /// Per body: the joint torques held over from a switch to dynamic (start time, N·m).
    feedforward: Vec<Option<(f64, [f64; 3])>>,
    /// Limbs played from the mocap until touched ([`TrackRun::kinematic_until_touched`]).
    touch_limbs: Vec<TouchLimb>,
    /// The get-up clip and where its playing is ([`TrackRun::set_get_up`]).
    get_up: Option<Box<GetUp>>,
    /// When the get-up ended, until the next step's events report it, s.
    got_up_at: Option<f64>,
    /// Whether the whole character sleeps ([`TrackRun::sleep`]): steps only advance time.
    asleep: bool,
    /// Inverse-dynamics scratch (`nv`), N·m.
    tau: Vec<f64>,
    /// The inverse dynamics of the arms' feedforward (`nv`), N·m, and the world it is
    /// computed in (a copy of the run's, made on first use).
    feedforward_tau: Vec<f64>,
    feedforward_world: Option<Box<World>>,
    /// Events of the last step.
    events: Vec<Event>,
    /// Per body: the gain multiplier the servos got in the last step (user scale ×
    /// scheduler; going limp acts on the stiffness apart).
    effective_scale: Vec<f64>,
    last: StepReport,
    /// The assists and balance that losing balance switched off, given back by a health
    /// reset.
    released: Option<Released>,
}

/// What [`TrackRun`] switched off when the character lost its balance.
#[derive(Clone, Debug)]
struct Released {
    hand_of_god: Option<HandOfGodParams>,
    glue: Option<GlueParams>,
    balance: Option<BalanceParams>,
    markers: Option<MarkerParams>,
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
    /// The first fall of a run that has got up since (the metrics keep it).
    first_fall: Option<f64>,
    assist_sum: f64,
    assist_max: f64,
    balance_sum: f64,
    hand_of_god_sum: f64,
    glue_sum: f64,
    glue_torque_sum: f64,
    /// Per foot: where its current stance began (horizontal), m.
    stance_start: [Option<DVec2>; 2],
    foot_slide: f64,
    reference_unsupported: f64,
    reference_on_ball: f64,
    marker_sum: f64,
    health_resets: u32,
}

/// The angle between two rotations, rad: `DQuat::angle_between` (`2 acos |a·b|`), with the
/// arcsine's series of `sin(θ/2) = √(1 − (a·b)²)` below 0.1 (a tracking error, every joint
/// every step) in place of `acos`; the two agree to the conditioning of either form.
fn rotation_angle(a: DQuat, b: DQuat) -> f64 {
    let d = a.dot(b).abs().min(1.0);
    let s = (1.0 - d * d).max(0.0).sqrt();
    if s < 0.1 {
        let s2 = s * s;
        2.0 * s
            * (1.0
                + s2 * (1.0 / 6.0
                    + s2 * (3.0 / 40.0
                        + s2 * (5.0 / 112.0 + s2 * (35.0 / 1152.0 + s2 * 63.0 / 2816.0)))))
    } else {
        2.0 * d.acos()
    }
}

/// Root mean square of `n` values whose squares sum to `sq` (0 for none).
fn rms(sq: f64, n: u64) -> f64 {
    if n == 0 { 0.0 } else { (sq / n as f64).sqrt() }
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
        TrackRun::seated(skeleton, clip, options, &[], 0)
    }

    /// As [`TrackRun::new`], in a world shared with other characters ([`Companion`]s): the
    /// model holds `companions` with the run's own character inserted at position `seat` (0:
    /// first, clamped to the end), then the props. The companions' bodies collide with the
    /// run's character like any other tree, and the run's controllers, metrics and health
    /// check see only its own character; they stand at their neutral pose until someone else
    /// ([`crate::duel::Duel`]) drives them. Give the companions' `plan.sole_up` explicitly so
    /// every seat builds the same model: the run fills its own character's from its clip.
    pub fn seated(
        skeleton: &Skeleton,
        clip: &Clip,
        options: TrackOptions,
        companions: &[Companion],
        seat: usize,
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
        let seat = seat.min(companions.len());
        let (model, character, props, _) = build(
            skeleton,
            &options.character,
            companions,
            seat,
            &options.props,
            &options.scenery,
        )?;
        let mut ghost = World::new(model.clone());
        // Soles flat on the ground where the clip stands on them (the foot bone of many
        // skeletons points down or sideways): rebuild the feet with their stance "up".
        let (model, character, sole_up, held) =
            if options.character.plan.sole_up.iter().all(Option::is_none) {
                let mut params = options.character.clone();
                params.plan.sole_up = sole_directions(&character, &mut ghost, clip);
                let (model, character, _, held) = build(
                    skeleton,
                    &params,
                    companions,
                    seat,
                    &options.props,
                    &options.scenery,
                )?;
                ghost = World::new(model.clone());
                (model, character, params.plan.sole_up, held)
            } else {
                let sole_up = options.character.plan.sole_up;
                let held = held_shapes(&model, &character, &options.scenery);
                (model, character, sole_up, held)
            };

        // Ground the reference where its feet stand flat: a rigid foot box pitched at a heel
        // strike or a toe-off dips a corner below the sole (a real foot bends at the toes), so
        // the lowest point over the clip would leave every flat stance floating. Each foot's
        // floor is a low percentile of its lowest point over the frames where its sole is
        // within 10° of level and near the ground; the lower floor goes to y = 0. A foot never
        // flat (acrobatics) falls back to its lowest point over the clip, and a clip without
        // feet to the lowest point of the character (so a clip that leaves the ground keeps its
        // flight).
        let feet = crate::support::foot_bodies(&character).map(|f| f.map(|b| character.body_id(b)));
        let mut lowest = f64::INFINITY;
        let mut foot_min = [f64::INFINITY; 2];
        let mut flat: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut all_lows: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        // Ankle (foot joint) heights over the flat frames: the glue, the slide metric and the
        // flat-foot targets tell a lifted reference foot by its ankle, which a rolling foot
        // does not move much while a corner of its box dips or rises.
        let mut flat_ankle: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut ankle_min = [f64::INFINITY; 2];
        for f in 0..clip.num_frames() {
            character.set_frame(
                &mut ghost,
                clip.frame_rotations(f),
                clip.frame_translations(f),
            );
            lowest = lowest.min(foot_lowest(&character, &ghost));
            for side in 0..2 {
                let Some(foot) = feet[side] else {
                    continue;
                };
                let h = body_lowest(&ghost, foot);
                foot_min[side] = foot_min[side].min(h);
                all_lows[side].push(h);
                let up = ghost.world_from_body(foot).rotation * sole_up[side].unwrap_or(DVec3::Y);
                let ankle = ghost.world_from_body(foot).translation.y;
                ankle_min[side] = ankle_min[side].min(ankle);
                if up.angle_between(DVec3::Y) < FLAT_SOLE_RAD {
                    flat[side].push(h);
                    flat_ankle[side].push(ankle);
                }
            }
        }
        // Flat frames count only near the ground: within `FLAT_NEAR_LOWEST_M` of the foot's
        // lowest over the clip (a dancer's foot held flat in the air is not a stance), or of its
        // lowest flat frames when none is that near.
        let low_percentile = |h: &[f64], near: &[bool], fallback: f64| {
            let mut h: Vec<f64> = h
                .iter()
                .zip(near)
                .filter(|(_, n)| **n)
                .map(|(h, _)| *h)
                .collect();
            if h.is_empty() {
                return fallback;
            }
            h.sort_by(f64::total_cmp);
            h[(h.len() - 1) / 10]
        };
        // A low percentile (the 2nd) of a foot's lowest points, robustly: one glitch frame
        // under the floor does not set it; `fallback` without points.
        let robust_low = |mut h: Vec<f64>, fallback: f64| {
            h.sort_by(f64::total_cmp);
            h.get(h.len().saturating_sub(1) / 50)
                .copied()
                .unwrap_or(fallback)
        };
        // The foot's lowest over all frames.
        let foot_min =
            [0, 1].map(|side| robust_low(std::mem::take(&mut all_lows[side]), foot_min[side]));
        let near = [0, 1].map(|side| {
            let near_to = |base: f64| {
                flat[side]
                    .iter()
                    .map(|&h| h <= base + FLAT_NEAR_LOWEST_M)
                    .collect::<Vec<bool>>()
            };
            let near = near_to(foot_min[side]);
            if near.contains(&true) {
                return near;
            }
            // None: measure from the foot's lowest flat frames instead. A rigid box on pointed
            // toes (a dancer's relevé, a toe tap) dips its tip several centimetres below where
            // the real foot, bent at the toes, stands; measured from there, the flat stances of
            // CMU 05_18 lay 6 cm up, out of reach, and the foot fell back to its lowest point.
            near_to(robust_low(flat[side].clone(), foot_min[side]))
        });
        let raw_floor = [0, 1].map(|side| low_percentile(&flat[side], &near[side], foot_min[side]));
        let ankle_floor =
            [0, 1].map(|side| low_percentile(&flat_ankle[side], &near[side], ankle_min[side]));
        let ground = raw_floor[0].min(raw_floor[1]);
        let ground = if ground.is_finite() { ground } else { lowest };
        let ground_offset = if ground.is_finite() { -ground } else { 0.0 };
        let foot_floor = ankle_floor.map(|h| {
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
        for (i, &id) in props.iter().enumerate() {
            let o = world.model().body(id).q_offset;
            q[o..o + 3].copy_from_slice(&park_position(i, options.props[i].radius_m).to_array());
        }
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
        let reactions = Reactions::new(&character);
        let stance = StanceGains::new(&world, &character);
        let reference_support = ReferenceSupport::new(world.model(), &character);
        let balance = options.balance.map(|_| Balance::new(&world, &character));
        let hand_of_god = options.hand_of_god.map(|_| HandOfGod::default());
        let sole_floors = raw_floor.map(|h| {
            if h.is_finite() {
                h + ground_offset
            } else {
                0.0
            }
        });
        let glue = options
            .glue
            .map(|_| FootGlue::new(&world, &character, foot_floor, sole_floors));
        let markers = options.markers.map(|_| MarkerSprings::new(&character));
        let plan_feet = crate::support::foot_bodies(&character);
        let feet = [0, 1].map(|side| {
            let b = plan_feet[side]?;
            let up = sole_up[side].unwrap_or(DVec3::Y);
            Some((b, up, foot_floor[side]))
        });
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
            clearance: Clearance::new(&world, &character),
            stepper: options.stepping.map(|_| Stepper::new(&world, &character)),
            tracker,
            stance,
            reference_support,
            balance,
            hand_of_god,
            glue,
            markers,
            ghost,
            qacc: vec![0.0; nv],
            ref_q: q,
            ref_v: v,
            slices,
            sim_pose: BodyPose::identity(n),
            acc: Accumulators::default(),
            ground_offset,
            repairs,
            feet,
            floors: foot_floor,
            sole_floors,
            reactions,
            props,
            held,
            pushes: Vec::new(),
            blends: vec![None; n],
            feedforward: vec![None; n],
            touch_limbs: Vec::new(),
            get_up: None,
            got_up_at: None,
            asleep: false,
            tau: vec![0.0; nv],
            feedforward_tau: vec![0.0; nv],
            feedforward_world: None,
            events: Vec::new(),
            effective_scale: vec![1.0; n],
            last: StepReport::default(),
            released: None,
            targets,
            dynamic,
            gain_scale: vec![1.0; n],
            world,
            character,
            reference,
            options,
        })
    }

    /// A clip on this run's skeleton fitted as the run's own was (capture glitches spread out,
    /// [`TrackOptions::smoothing`]), for a state machine's states. It is not grounded: the
    /// machine gets the run's ground offset in [`TrackRun::play`].
    pub fn fit_clip(&self, clip: &Clip) -> Result<MotionCurve, TrackError> {
        let joints = self.reference_joints();
        if clip.num_joints != joints {
            return Err(TrackError::Mismatch {
                clip: clip.num_joints,
                skeleton: joints,
            });
        }
        let mut clip = clip.clone();
        if let Some(max) = self.options.max_joint_speed {
            mocap::repair::limit_rotation_speed(&mut clip, max);
        }
        Ok(MotionCurve::fit(&clip, &self.options.smoothing)?)
    }

    /// Plays `machine` from now on instead of the current reference: it restarts in its
    /// current state at the run's time, its clips raised by the run's ground offset (so clips
    /// on the skeleton of the clip the run was made with stand where it stood), and it receives
    /// the run's events (impacts, losing balance) after every step. The reference switches at
    /// once: start the machine in a state whose clip is where the run's reference is now (the
    /// clip the run was built from, at the run's start), or the reference jumps.
    pub fn play(&mut self, mut machine: StateMachine) -> Result<(), TrackError> {
        let joints = self.reference_joints();
        if machine.num_joints() != joints {
            return Err(TrackError::Mismatch {
                clip: machine.num_joints(),
                skeleton: joints,
            });
        }
        machine.set_ground_offset(self.ground_offset);
        machine.restart(machine.current(), self.time());
        self.reference = Reference::from_machine(machine);
        Ok(())
    }

    fn reference_joints(&self) -> usize {
        self.reference.joint_pose().len()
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

    /// Jumps to time `t` (s) of the clip: the character takes the reference's pose and
    /// velocity there, the props are parked, pending pushes dropped and the controllers
    /// restarted, as after a health reset (the metrics keep accumulating). A scrubbing
    /// timeline calls it. Returns `false`, changing nothing, for a time outside
    /// `[0, duration]` (or not finite), for a state machine (it has no timeline), and while
    /// the run sleeps.
    pub fn seek(&mut self, t: f64) -> bool {
        let d = self.reference.duration_s();
        if !(t.is_finite() && d.is_finite() && (0.0..=d).contains(&t)) || self.asleep {
            return false;
        }
        self.pushes.clear();
        self.world.state_mut().t = t;
        self.reset_to_reference();
        true
    }

    /// The reference targets of the last step.
    pub fn targets(&self) -> &BodyTargets {
        &self.targets
    }

    /// A world posed at the reference (the ghost), updated every step.
    pub fn ghost(&self) -> &World {
        &self.ghost
    }

    /// `ω·dt` of the servos and whether the gains are unstable for explicit PD at this step
    /// (the run then uses stable PD; see [`crate::tracking::explicit_unstable`]).
    pub fn stability(&self) -> (f64, bool) {
        let t = &self.options.tracking;
        let w = omega_dt(t, self.options.dt);
        (
            w,
            !t.stable_pd && crate::tracking::explicit_unstable(t, self.options.dt),
        )
    }

    /// Advances one step of `options.dt`: samples the reference, plays kinematic bodies,
    /// applies the servos, steps the world, and accumulates the metrics of the state it started
    /// from.
    ///
    /// A sleeping run ([`TrackRun::sleep`]) only advances its clock, unless a push is due: a
    /// push wakes it ([`TrackRun::wake`]) and the step is simulated.
    pub fn step(&mut self) {
        let t = self.world.state().t;
        if let Some(GetUp {
            phase: GetUpPhase::Playing { until },
            ..
        }) = self.get_up.as_deref()
            && t + 0.5 * self.options.dt >= *until
        {
            self.finish_get_up(t);
        }
        if self.asleep {
            if !self.pushes.iter().any(|p| p.active(t)) {
                self.world.state_mut().t = t + self.options.dt;
                // A get-up is watched: its pose is the world's at every step.
                if self
                    .get_up
                    .as_deref()
                    .is_some_and(|g| matches!(g.phase, GetUpPhase::Playing { .. }))
                {
                    self.sleeping_pose();
                }
                return;
            }
            self.wake();
        }
        self.apply_controls();
        self.world.step(self.options.dt);
        self.after_step();
    }

    /// The first half of [`TrackRun::step`] on an awake run: everything up to stepping the
    /// world (the reference, the metrics of the state, the servos, balance, assists, pushes, and
    /// the events passed to the state machine). A world shared by several runs
    /// ([`crate::duel::Duel`]) gets every run's controls before it steps once.
    pub(crate) fn apply_controls(&mut self) {
        let t = self.world.state().t;
        let dt = self.options.dt;
        self.ensure_states();
        self.reference.sample(&self.character, t, &mut self.targets);
        self.measure(t);
        if self.options.mode == Mode::Full && self.options.flat_feet {
            self.flatten_planted_feet();
        }
        if self.options.mode == Mode::Full && self.options.glue.is_some_and(|g| g.steer_ankles) {
            self.steer_glued_ankles();
        }

        // Kinematic bodies follow the reference exactly: their coordinates are set to it and
        // their accelerations prescribed (hybrid dynamics).
        if self.dynamic.iter().any(|d| !d) {
            self.kinematic_targets(t);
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
        let full = self.options.mode == Mode::Full;
        if full {
            self.stance.update(&mut self.world, &self.character, dt);
            self.measure_feet();
        }
        // Reactions: impacts of the last step's contacts and this step's pushes, the
        // scheduler, and the balance watch.
        self.events.clear();
        // Room for a busy step's events before the first one comes (a clone has none).
        self.events.reserve(EVENTS_ROOM);
        // A get-up that ended at the top of this step ([`TrackRun::step`]) reports here.
        if let Some(t) = self.got_up_at.take() {
            self.events.push(Event::GotUp { t });
        }
        let plan_feet = crate::support::foot_bodies(&self.character);
        self.reactions.update_impacts(
            &self.world,
            &self.character,
            &self.pushes,
            plan_feet,
            &self.options.reactions,
            t,
            dt,
            &mut self.events,
        );
        let mut limp = 1.0;
        if let (Some(params), true) = (self.options.reactions.lose_balance, full) {
            // A glued foot holds the body beyond its support polygon: while the glue holds
            // (it lets go by itself when the COM is lost), the support counts as the glue's.
            let glued = self.options.glue.is_some()
                && self
                    .glue
                    .as_ref()
                    .is_some_and(|g| g.anchor.iter().any(Option::is_some));
            let margin = if glued {
                0.0
            } else {
                self.stance.support.com_margin(&self.world)
            };
            let v = self.character.bodies().com_velocity(&self.world);
            let was = self.reactions.lost;
            limp = self.reactions.update_balance(
                &params,
                margin,
                v,
                self.acc.fall_time.is_some(),
                t,
                dt,
                &mut self.events,
            );
            if self.reactions.lost && !was {
                // Beyond recovery: the assists and the balance let go.
                self.released = Some(Released {
                    hand_of_god: self.options.hand_of_god.take(),
                    glue: self.options.glue.take(),
                    balance: self.options.balance.take(),
                    markers: self.options.markers.take(),
                });
            }
        }
        if self.acc.fall_time.is_some() && !self.reactions.fallen {
            self.reactions.fallen = true;
            self.events.push(Event::Fallen { t });
            // A get-up waits from the event (the fall time itself can lie a window earlier).
            if let Some(g) = self.get_up.as_deref_mut()
                && matches!(g.phase, GetUpPhase::Waiting | GetUpPhase::Lying { .. })
            {
                g.phase = GetUpPhase::Lying { since: t };
            }
        }
        for (b, e) in self.effective_scale.iter_mut().enumerate() {
            *e = self.gain_scale[b] * self.reactions.scale[b];
        }
        // Going limp lowers the stiffness only: the damping stays, so the body comes to rest.
        let mut tracking = self.options.tracking;
        // Explicit stiffness only where it is stable at this step.
        tracking.stable_pd |= crate::tracking::explicit_unstable(&tracking, dt);
        tracking.stiffness *= limp;
        // The balance term's COM shift and stabilizer of the last step move the stance legs'
        // targets. The stabilizer needs stance feet (full mode) and leaves them to the glue;
        // switched off, it lets go at once and starts afresh when it comes back.
        let stabilized = full && self.options.glue.is_none();
        match (&mut self.balance, &self.options.balance) {
            (Some(b), Some(p)) => {
                if p.stabilizer.is_none() || !stabilized {
                    b.stabilizer.reset();
                }
                b.target_offset(&mut self.tracker.target_offset);
            }
            (b, _) => {
                if let Some(b) = b {
                    b.stabilizer.reset();
                }
                self.tracker.target_offset.iter_mut().for_each(|x| *x = 0.0);
            }
        }
        // The swing feet's clearance, for this step's reference (the ghost posed by
        // `measure`); not under the welded glue, which holds each foot as the mocap's until
        // the mocap's sole leaves the floor (see `TrackOptions::clearance`).
        let welded = self.options.glue.is_some_and(|g| g.follow_reference);
        match (self.options.clearance, full && !welded) {
            (Some(params), true) => {
                let rise = [0, 1].map(|side| self.reference_rise(side).unwrap_or(0.0));
                let glue = self.glue.as_ref().filter(|_| self.options.glue.is_some());
                let held = [0, 1].map(|side| glue.is_some_and(|g| g.anchor[side].is_some()));
                let feet = self.stance.support.feet;
                self.clearance
                    .update(&self.world, feet, rise, held, &params);
                for (o, c) in self
                    .tracker
                    .target_offset
                    .iter_mut()
                    .zip(self.clearance.offset())
                {
                    *o += c;
                }
            }
            _ => self.clearance.reset(),
        }
        // Which reference feet stand (the ghost was posed at the reference of time t by
        // `measure`): for the stepper and the balance below.
        let reference_planted = [0, 1].map(|side| self.reference_lifts(side) == Some(false));
        // Off while the glue holds the feet, and once balance is lost (the body falls limp).
        let stepping = full
            && self.options.glue.is_none()
            && self.options.balance.is_some()
            && !self.reactions.lost;
        let acting = match (&mut self.stepper, self.options.stepping, stepping) {
            (Some(stepper), Some(params), true) => {
                stepper.update(
                    &self.world,
                    &self.ghost,
                    &self.character,
                    &self.stance.support,
                    &params,
                    t,
                    dt,
                    reference_planted,
                );
                true
            }
            // Switched off or not allowed now: the offsets ease out.
            (Some(stepper), _, _) => stepper.release(dt),
            (None, _, _) => false,
        };
        if let Some(stepper) = &self.stepper {
            if acting {
                for (o, c) in self.tracker.target_offset.iter_mut().zip(stepper.offset()) {
                    *o += c;
                }
                self.tracker
                    .target_velocity_offset
                    .copy_from_slice(stepper.offset_velocity());
            } else {
                self.tracker.target_velocity_offset.fill(0.0);
            }
        }
        if self.options.stance_gains && full {
            self.tracker
                .stance_inertia
                .copy_from_slice(self.stance.extra_inertia());
        } else {
            self.tracker
                .stance_inertia
                .iter_mut()
                .for_each(|x| *x = 0.0);
        }
        // Joint tracking off keeps the damping floor (toward the reference velocity).
        let off = TrackingParams {
            stiffness: 0.0,
            damping: 0.0,
            ..self.options.tracking
        };
        self.tracker.apply(
            &mut self.world,
            &self.character,
            &self.targets,
            if self.options.joint_tracking {
                &tracking
            } else {
                &off
            },
            &self.effective_scale,
            &self.dynamic,
        );
        if self.options.tracking.arm_feedforward && self.options.joint_tracking {
            self.arm_feedforward(limp);
        }
        for b in 0..self.character.body_count() {
            let Some((start, ff)) = self.feedforward[b] else {
                continue;
            };
            let u = (t - start) / HYBRID_BLEND_S;
            if u >= 1.0 || !self.dynamic[b] {
                self.feedforward[b] = None;
                continue;
            }
            let s = self.slices[b];
            let fade = 1.0 - u * u * (3.0 - 2.0 * u);
            for k in 0..s.nv.min(3) {
                self.world.tau_mut()[s.v + k] += fade * ff[k];
            }
        }
        let mut balance_nm = 0.0;
        // A foot the stepper swings does not stand, whatever the reference does.
        let planted = [0, 1].map(|side| {
            reference_planted[side] && !self.stepper.as_ref().is_some_and(|s| s.swinging(side))
        });
        let target = match (&mut self.balance, &self.options.balance) {
            (Some(balance), Some(params)) => {
                balance.desired_ground = self
                    .stepper
                    .as_ref()
                    .filter(|_| acting)
                    .and_then(Stepper::weight_over);
                // Full mode updated the stance gains' support from the same contacts.
                let support = full.then_some(&self.stance.support);
                let params = BalanceParams {
                    stabilizer: params.stabilizer.filter(|_| stabilized),
                    ..*params
                };
                balance.apply_with_support(
                    &mut self.world,
                    &self.ghost,
                    &self.character,
                    &params,
                    dt,
                    support,
                    planted,
                );
                balance_nm = balance.torque().iter().map(|t| t * t).sum::<f64>().sqrt();
                balance.target
            }
            _ => ComTarget::compute(&self.ghost, &self.world, &self.character),
        };
        self.acc.balance_sum += balance_nm;
        let mut assist = 0.0;
        if let (Some(hog), Some(params)) = (&mut self.hand_of_god, &self.options.hand_of_god) {
            // Toward the step's desired COM (the balance term's, or computed above).
            hog.apply_toward(
                &mut self.world,
                &self.ghost,
                target.desired,
                &self.character,
                params,
                dt,
                full.then_some(&self.stance.support),
            );
            assist += hog.force.length();
            self.acc.hand_of_god_sum += hog.force.length();
        }
        if let (Some(glue), Some(params)) = (&mut self.glue, &self.options.glue) {
            glue.apply(&mut self.world, &self.ghost, &self.character, params, dt);
            assist += glue.force_magnitude();
            self.acc.glue_sum += glue.force_magnitude();
            self.acc.glue_torque_sum += glue.torque_magnitude();
        }
        if let (Some(markers), Some(params)) = (&mut self.markers, &self.options.markers) {
            markers.apply(
                &mut self.world,
                &self.ghost,
                &self.character,
                params,
                &self.dynamic,
                dt,
            );
            assist += markers.total_n;
            self.acc.marker_sum += markers.total_n;
        }
        self.acc.assist_sum += assist;
        self.acc.assist_max = self.acc.assist_max.max(assist);
        // The ghost was posed at the reference of time t by `measure`; the target has its COM.
        let reference_margin = if full {
            let m = self.reference_support.margin(
                &self.ghost,
                target.reference_com,
                self.floors,
                LIFTED_REFERENCE_FOOT_M,
            );
            if m < 0.0 {
                self.acc.reference_unsupported += dt;
            }
            if self
                .reference_support
                .on_ball(&self.ghost, self.sole_floors)
            {
                self.acc.reference_on_ball += dt;
            }
            m
        } else {
            f64::NAN
        };
        self.last = StepReport {
            t,
            com_reference: target.reference,
            com_simulated: target.simulated,
            support_margin: if full {
                self.stance.support.com_margin(&self.world)
            } else {
                f64::NAN
            },
            reference_margin,
            assist_n: assist,
            balance_nm,
            joint_rms_deg: self.last.joint_rms_deg,
            upper_joint_rms_deg: self.last.upper_joint_rms_deg,
        };
        for p in &self.pushes {
            if p.active(t) && p.body < self.character.body_count() {
                let id = self.character.body_id(p.body);
                let point = self.world.world_from_body(id).transform_point(p.point);
                let ok = self.world.apply_force(id, point, p.force);
                debug_assert!(ok.is_ok(), "pushes are checked finite");
            }
        }
        self.pushes.retain(|p| t + dt < p.start_s + p.duration_s);
        if let Some(machine) = self.reference.machine_mut() {
            machine.notify(&self.events);
        }
    }

    /// The second half of [`TrackRun::step`], after the world has stepped: the health check
    /// and the limbs kinematic until touched.
    pub(crate) fn after_step(&mut self) {
        if let Some(limits) = self.options.health {
            self.check_health(&limits);
        }
        if !self.touch_limbs.is_empty() {
            self.update_touch_limbs();
        }
        if self.get_up.is_some() {
            self.maybe_get_up();
        }
    }

    /// Plays the subtree rooted at plan body `body` (not the root) from the mocap until
    /// something touches it (a contact between one of its bodies and anything outside it:
    /// a prop, the ground, another character, the rest of its own), simulates it from then
    /// on, and blends it back onto the mocap once it has gone `settle_s` untouched: the seed's
    /// "simulate only the arm in contact". Each switch is an event ([`Event::LimbDynamic`],
    /// [`Event::LimbKinematic`]). Returns `false` for the root, a body the character lacks, a
    /// limb already watched or inside one, or while the run sleeps.
    pub fn kinematic_until_touched(&mut self, body: usize, settle_s: f64) -> bool {
        let inside = |l: &TouchLimb| {
            self.character.in_subtree(body, l.body) || self.character.in_subtree(l.body, body)
        };
        if self.touch_limbs.iter().any(inside) || !self.set_dynamic(body, false) {
            return false;
        }
        self.touch_limbs.push(TouchLimb {
            body,
            settle_s: settle_s.max(0.0),
            last_touch: None,
        });
        true
    }

    /// Stops watching the limb rooted at `body` (it stays as it is now, simulated or
    /// kinematic); `false` if it was not watched.
    pub fn stop_watching_touches(&mut self, body: usize) -> bool {
        let before = self.touch_limbs.len();
        self.touch_limbs.retain(|l| l.body != body);
        self.touch_limbs.len() != before
    }

    /// Switches the watched limbs on this step's contacts (see
    /// [`TrackRun::kinematic_until_touched`]).
    fn update_touch_limbs(&mut self) {
        let t = self.world.state().t;
        for i in 0..self.touch_limbs.len() {
            let limb = self.touch_limbs[i];
            let inside = |id: BodyId| {
                self.character
                    .plan_index(id)
                    .is_some_and(|b| self.character.in_subtree(b, limb.body))
            };
            let touched = self
                .world
                .contacts()
                .iter()
                .any(|c| inside(c.body_a) != inside(c.body_b));
            if touched {
                self.touch_limbs[i].last_touch = Some(t);
                if !self.dynamic[limb.body] && self.set_dynamic(limb.body, true) {
                    self.events.push(Event::LimbDynamic { t, body: limb.body });
                }
            } else if self.dynamic[limb.body]
                && limb.last_touch.is_none_or(|last| t - last >= limb.settle_s)
                && self.set_dynamic(limb.body, false)
            {
                self.events
                    .push(Event::LimbKinematic { t, body: limb.body });
            }
        }
    }

    /// The health check of [`TrackOptions::health`]: the character against `limits`, each
    /// prop against twice the speed limit (a ball struck by a limb can leave at twice the
    /// limb's speed) and for non-finite state. A prop out of bounds is parked.
    fn check_health(&mut self, limits: &HealthLimits) {
        let t = self.world.state().t;
        let first = self.character.first_body.index();
        let bodies = first..first + self.character.body_count();
        if let Err(issue) = self.world.health_of(bodies, limits) {
            self.reset_to_reference();
            self.acc.health_resets += 1;
            // Explicit stiffness is the usual culprit (a light body between heavy ones has a
            // coupled mode far faster than its own servo): the servos go implicit.
            let stable_pd = !self.options.tracking.stable_pd;
            self.options.tracking.stable_pd = true;
            self.events.push(Event::HealthReset {
                t,
                issue,
                stable_pd,
            });
            return;
        }
        // A small ball rolls at v/r: its spin says nothing of its health.
        let props = HealthLimits {
            max_speed_m_s: 2.0 * limits.max_speed_m_s,
            max_angular_speed_rad_s: f64::INFINITY,
            max_kinetic_energy_j_per_kg: f64::INFINITY,
        };
        for prop in 0..self.props.len() {
            let i = self.props[prop].index();
            if let Err(issue) = self.world.health_of(i..i + 1, &props) {
                let ok = self.park(prop);
                debug_assert!(ok.is_ok());
                self.events.push(Event::PropParked { t, prop, issue });
            }
        }
    }

    /// Puts the character back on the reference at the current time (pose and velocity, as a
    /// new run starts), parks the props, drops contact memory, restarts the balance, assist,
    /// stance and reaction states and gives back what losing balance switched off. Pushes
    /// acting now are dropped (they are the likely cause); later ones stay, and so do the
    /// kinematic/dynamic choices and gain scales, which are the user's.
    fn reset_to_reference(&mut self) {
        let t = self.world.state().t;
        self.pushes.retain(|p| p.start_s > t);
        self.reference.sample(&self.character, t, &mut self.targets);
        let model = self.world.model();
        let mut state = sim_core::State::new(model);
        state.t = t;
        // Companions ([`TrackRun::seated`]) carry on where they are.
        state.q.copy_from_slice(&self.world.state().q);
        state.v.copy_from_slice(&self.world.state().v);
        self.character
            .write_q(model, &self.targets.pose, &mut state.q);
        self.character.write_v(model, &self.targets, &mut state.v);
        for (i, &id) in self.props.iter().enumerate() {
            let o = model.body(id).q_offset;
            state.q[o..o + 3]
                .copy_from_slice(&park_position(i, self.options.props[i].radius_m).to_array());
        }
        // The state has the model's sizes.
        let ok = self.world.set_state(state);
        debug_assert!(ok.is_ok());
        self.restart_controllers();
        self.blends.iter_mut().for_each(|b| *b = None);
        self.feedforward.iter_mut().for_each(|f| *f = None);
    }

    /// Gives back what losing balance switched off and restarts the balance, assist, stance
    /// and reaction states.
    fn restart_controllers(&mut self) {
        if let Some(r) = self.released.take() {
            self.options.hand_of_god = r.hand_of_god;
            self.options.glue = r.glue;
            self.options.balance = r.balance;
            self.options.markers = r.markers;
        }
        self.stance = StanceGains::new(&self.world, &self.character);
        (self.balance, self.hand_of_god, self.glue, self.markers) = (None, None, None, None);
        if let Some(s) = &mut self.stepper {
            s.reset();
        }
        self.tracker.target_velocity_offset.fill(0.0);
        self.ensure_states();
        self.reactions = Reactions::new(&self.character);
        self.acc.low_since = None;
    }

    /// Supplies get-up clips (on this run's skeleton), one that starts lying on the back and
    /// optionally one that starts face down: `wait_s` after the run has fallen
    /// ([`Event::Fallen`]), the character plays the one whose first pose lies as it does
    /// (the root's axes tilted most alike), from where it lies, kinematically: the clip is
    /// turned and moved on the ground to the fallen body's heading and position, the body
    /// eases onto it ([`TrackRun::sleep`]) and follows it to its end, then wakes standing in
    /// its last pose with the balance, the assists and the gains back ([`Event::GotUp`]); the
    /// reference then holds that pose. While it plays, each step poses the world at the clip
    /// ([`TrackRun::sleeping_pose`]). The metrics keep the fall.
    pub fn set_get_up(
        &mut self,
        from_back: &Clip,
        from_front: Option<&Clip>,
        wait_s: f64,
    ) -> Result<(), TrackError> {
        let mut curves = vec![self.fit_clip(from_back)?];
        if let Some(clip) = from_front {
            curves.push(self.fit_clip(clip)?);
        }
        self.get_up = Some(Box::new(GetUp {
            curves,
            wait_s: if wait_s.is_finite() {
                wait_s.max(0.0)
            } else {
                0.0
            },
            phase: GetUpPhase::Waiting,
        }));
        Ok(())
    }

    /// Starts the get-up clip once the run has lain `wait_s` since [`Event::Fallen`] (see
    /// [`TrackRun::set_get_up`]).
    fn maybe_get_up(&mut self) {
        let t = self.world.state().t;
        let Some(g) = self.get_up.as_deref() else {
            return;
        };
        let due = matches!(g.phase, GetUpPhase::Lying { since } if t - since >= g.wait_s)
            && self.acc.fall_time.is_some();
        if !due || self.asleep {
            return;
        }
        let (mut rotations, mut translations) = (Vec::new(), Vec::new());
        self.simulated_frame(&mut rotations, &mut translations);
        let (Some(&rotation), Some(&position)) = (rotations.first(), translations.first()) else {
            return;
        };
        // The root's axes' heights say how it lies, whatever its heading.
        let tilt = |r: DQuat| [DVec3::X, DVec3::Y, DVec3::Z].map(|a| (r * a).y);
        let lying = tilt(rotation);
        let unlike = |c: &MotionCurve| {
            let start = c.evaluate(0.0);
            let t = tilt(start.rotations.first().copied().unwrap_or(DQuat::IDENTITY));
            (0..3).map(|k| (t[k] - lying[k]).powi(2)).sum::<f64>()
        };
        let Some(g) = self.get_up.as_deref() else {
            return;
        };
        let Some(curve) = g
            .curves
            .iter()
            .min_by(|a, b| unlike(a).total_cmp(&unlike(b)))
            .cloned()
        else {
            return;
        };
        let duration = curve.duration_s();
        let mut b = MachineBuilder::new();
        let state = b.state("get_up", curve, Play::Once);
        let Ok(mut machine) = b.build(state) else {
            return;
        };
        machine.set_ground_offset(self.ground_offset);
        machine.restart_at_root(state, t, rotation, position);
        self.reference = Reference::from_machine(machine);
        self.sleep();
        if let Some(g) = self.get_up.as_deref_mut() {
            g.phase = GetUpPhase::Playing {
                until: t + duration,
            };
        }
    }

    /// Ends the get-up: the character wakes in the clip's last pose, the controllers come back
    /// and the run counts as standing again.
    fn finish_get_up(&mut self, t: f64) {
        self.wake();
        self.restart_controllers();
        self.acc.first_fall = self.acc.first_fall.or(self.acc.fall_time);
        self.acc.fall_time = None;
        if let Some(g) = self.get_up.as_deref_mut() {
            g.phase = GetUpPhase::Done;
        }
        self.got_up_at = Some(t);
    }

    /// Switches the subtree rooted at plan body `body` (not the root) to simulated
    /// (`dynamic`) or played from the mocap. Going dynamic starts from the kinematic pose and
    /// velocity (the state already holds them); going kinematic blends from where the physics
    /// left each joint onto the reference over [`HYBRID_BLEND_S`], position, velocity and
    /// acceleration continuous. Returns `false` for the root, a body the character lacks, or
    /// while the run sleeps (the whole character, root included, switches with
    /// [`TrackRun::sleep`] and [`TrackRun::wake`]).
    pub fn set_dynamic(&mut self, body: usize, dynamic: bool) -> bool {
        let n = self.character.body_count();
        if body == 0 || body >= n || self.asleep {
            return false;
        }
        let t = self.world.state().t;
        // The blends start now: measure them against the reference of now (the targets hold
        // the last step's, one step behind, which put a step of the clip's motion into the
        // blend's start).
        self.reference.sample(&self.character, t, &mut self.targets);
        let model = self.world.model();
        self.character
            .write_q(model, &self.targets.pose, &mut self.ref_q);
        self.character
            .write_v(model, &self.targets, &mut self.ref_v);
        // Going dynamic: the torques the joints were exerting (inverse dynamics of the
        // reference accelerations at this state) carry on and fade over the blend window, so
        // the servos take the load over gradually instead of the limb sagging at once.
        self.character
            .write_qacc(model, &self.targets, &mut self.qacc);
        if dynamic {
            self.world.inverse_dynamics(&self.qacc, &mut self.tau);
            for b in 0..n {
                if self.character.in_subtree(b, body) && !self.dynamic[b] {
                    self.hold_torques(b, t);
                }
            }
        }
        for b in 0..n {
            if !self.character.in_subtree(b, body) || self.dynamic[b] == dynamic {
                continue;
            }
            self.dynamic[b] = dynamic;
            if dynamic {
                self.blends[b] = None;
                continue;
            }
            self.feedforward[b] = None;
            self.blends[b] = Some(self.blend_from_state(b, t));
        }
        true
    }

    /// Adds the arms' share of inverse dynamics to the joint torques
    /// ([`TrackingParams::arm_feedforward`]), scaled like the arms' gains and by `limp`: the
    /// arms at the reference's coordinates and rates on the simulated rest of the body (so
    /// gravity acts along the simulated trunk), with the reference's accelerations.
    fn arm_feedforward(&mut self, limp: f64) {
        let model = self.world.model();
        self.character
            .write_v(model, &self.targets, &mut self.ref_v);
        self.character
            .write_qacc(model, &self.targets, &mut self.qacc);
        let scratch = self
            .feedforward_world
            .get_or_insert_with(|| Box::new(self.world.clone()));
        let state = scratch.state_mut();
        state.q.copy_from_slice(&self.world.state().q);
        state.v.copy_from_slice(&self.world.state().v);
        for b in 0..self.character.body_count() {
            if self.character.plan.bodies[b].part.group() == Group::Arms {
                let s = self.slices[b];
                state.q[s.q..s.q + s.nq].copy_from_slice(&self.ref_q[s.q..s.q + s.nq]);
                state.v[s.v..s.v + s.nv].copy_from_slice(&self.ref_v[s.v..s.v + s.nv]);
            }
        }
        scratch.update_kinematics();
        scratch.inverse_dynamics(&self.qacc, &mut self.feedforward_tau);
        for b in 0..self.character.body_count() {
            if !self.dynamic[b] || self.character.plan.bodies[b].part.group() != Group::Arms {
                continue;
            }
            let s = self.slices[b];
            let scale = self.effective_scale[b] * limp;
            for k in s.v..s.v + s.nv {
                self.world.tau_mut()[k] += scale * self.feedforward_tau[k];
            }
        }
    }

    /// Holds the torques of `self.tau` on body `b`'s joint from `t`, fading over
    /// [`HYBRID_BLEND_S`].
    fn hold_torques(&mut self, b: usize, t: f64) {
        let s = self.slices[b];
        // The passive joint damping starts acting too: the held torque covers it.
        let damping = self.world.model().body(self.character.body_id(b)).damping;
        let mut ff = [0.0; 3];
        for k in 0..s.nv.min(3) {
            ff[k] = self.tau[s.v + k] + damping * self.world.state().v[s.v + k];
        }
        self.feedforward[b] = Some((t, ff));
    }

    /// The blend of body `b` from its simulated state (and the last step's acceleration) onto
    /// the reference in `ref_q`, `ref_v` and `qacc`, starting at `t`.
    fn blend_from_state(&self, b: usize, t: f64) -> Blend {
        let s = self.slices[b];
        let joint = self.world.model().body(self.character.body_id(b)).joint;
        let state = self.world.state();
        let mut dq = [0.0; 6];
        sim_core::pd::position_error(
            &joint,
            &self.ref_q[s.q..s.q + s.nq],
            &state.q[s.q..s.q + s.nq],
            &mut dq,
        );
        let mut blend = Blend {
            start: t,
            dq: [0.0; 6],
            dv: [0.0; 6],
            da: [0.0; 6],
        };
        for k in 0..s.nv {
            blend.dq[k] = dq[k];
            blend.dv[k] = state.v[s.v + k] - self.ref_v[s.v + k];
            blend.da[k] = self.world.qacc()[s.v + k] - self.qacc[s.v + k];
        }
        blend
    }

    /// Fills `ref_q`, `ref_v` and `qacc` for the kinematic bodies at time `t` from the targets
    /// (sampled at `t`) and the blends of bodies switched back, ending blends that are over.
    fn kinematic_targets(&mut self, t: f64) {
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
            let Some(blend) = self.blends[b] else {
                continue;
            };
            let s = self.slices[b];
            // A body switched back to kinematic eases from where the physics left it onto
            // the reference: q = q_ref ⊕ e(t) with e a quintic Hermite from (Δq, Δv, Δa) at
            // the switch to (0, 0, 0) after the blend window, so neither the velocity nor the
            // acceleration jumps.
            let u = ((t - blend.start) / HYBRID_BLEND_S).clamp(0.0, 1.0);
            if u >= 1.0 {
                self.blends[b] = None;
                continue;
            }
            let w = HYBRID_BLEND_S;
            let [p, v, a] = quintic_blend(u);
            let mut e = [0.0; 6];
            for k in 0..s.nv {
                let (dq, dv, da) = (blend.dq[k], blend.dv[k], blend.da[k]);
                e[k] = p[0] * dq + p[1] * w * dv + p[2] * w * w * da;
                self.ref_v[s.v + k] += v[0] * dq / w + v[1] * dv + v[2] * w * da;
                self.qacc[s.v + k] += a[0] * dq / (w * w) + a[1] * dv / w + a[2] * da;
            }
            let joint = self.world.model().body(self.character.body_id(b)).joint;
            offset_joint(&joint, &mut self.ref_q[s.q..s.q + s.nq], &e);
        }
    }

    /// Puts the whole character, root included, to sleep: from now on it plays the reference
    /// kinematically and [`TrackRun::step`] only advances the clock (no dynamics, contact or
    /// controllers: a sleeping character costs almost nothing). The pose eases from where the
    /// physics left it onto the reference over [`HYBRID_BLEND_S`] (a quintic Hermite per joint,
    /// position, velocity and acceleration continuous); [`TrackRun::sleeping_pose`] evaluates it when
    /// something needs it. The metrics count the simulated steps only. Returns `false` if the
    /// run already sleeps.
    pub fn sleep(&mut self) -> bool {
        if self.asleep {
            return false;
        }
        let t = self.world.state().t;
        self.reference.sample(&self.character, t, &mut self.targets);
        let model = self.world.model();
        self.character
            .write_q(model, &self.targets.pose, &mut self.ref_q);
        self.character
            .write_v(model, &self.targets, &mut self.ref_v);
        self.character
            .write_qacc(model, &self.targets, &mut self.qacc);
        for b in 0..self.character.body_count() {
            self.feedforward[b] = None;
            if self.dynamic[b] || self.blends[b].is_none() {
                // A kinematic body without a blend is on the reference already: its blend
                // starts from zero.
                self.blends[b] = Some(self.blend_from_state(b, t));
            }
            self.dynamic[b] = false;
        }
        self.asleep = true;
        true
    }

    /// Whether the run sleeps ([`TrackRun::sleep`]).
    pub fn is_asleep(&self) -> bool {
        self.asleep
    }

    /// Writes the pose and velocity of a sleeping character at the current time (the
    /// reference, eased from where the physics left it) into the world's state and updates its
    /// kinematics, so the world's poses can be drawn or queried; does nothing for a run that
    /// is awake (its state is current). Costs one reference sample and one kinematics pass.
    pub fn sleeping_pose(&mut self) {
        if !self.asleep {
            return;
        }
        let t = self.world.state().t;
        self.reference.sample(&self.character, t, &mut self.targets);
        self.kinematic_targets(t);
        let state = self.world.state_mut();
        for s in &self.slices {
            state.q[s.q..s.q + s.nq].copy_from_slice(&self.ref_q[s.q..s.q + s.nq]);
            state.v[s.v..s.v + s.nv].copy_from_slice(&self.ref_v[s.v..s.v + s.nv]);
        }
        self.world.update_kinematics();
    }

    /// Wakes a sleeping character: the simulation starts from its kinematic pose and velocity
    /// at the current time (so nothing jumps), the joints it drives per [`TrackOptions::mode`]
    /// become simulated, and each of them holds the torques it was exerting (the inverse
    /// dynamics of the kinematic accelerations), fading over [`HYBRID_BLEND_S`] while the
    /// servos take the load over. Contacts restart without friction memory. Returns `false`
    /// if the run was awake.
    pub fn wake(&mut self) -> bool {
        if !self.asleep {
            return false;
        }
        self.sleeping_pose();
        self.asleep = false;
        let t = self.world.state().t;
        self.world.state_mut().anchors.clear();
        // The contacts of before the sleep are not where the body is now.
        self.world.forget_contacts();
        self.world.update_kinematics();
        self.world.inverse_dynamics(&self.qacc, &mut self.tau);
        for b in 0..self.character.body_count() {
            let dynamic = match self.options.mode {
                Mode::Full => true,
                Mode::UpperBody => {
                    b != 0 && self.character.plan.bodies[b].part.group() != Group::Legs
                }
            };
            self.dynamic[b] = dynamic;
            if dynamic {
                self.blends[b] = None;
                if b != 0 {
                    self.hold_torques(b, t);
                }
            }
        }
        // The fall watch restarts: the time asleep was not low.
        self.acc.low_since = None;
        true
    }

    /// Pushes a body: `push.force` (N, world frame) at `push.point` (body frame) from
    /// `push.start_s` for `push.duration_s`. A push on a body the character lacks, or with a
    /// non-finite force, is refused.
    pub fn push(&mut self, push: Push) -> Result<(), ReactionError> {
        let finite = push.force.is_finite()
            && push.point.is_finite()
            && push.start_s.is_finite()
            && push.duration_s.is_finite();
        if push.body >= self.character.body_count() || !finite {
            return Err(ReactionError::BadPush);
        }
        self.pushes.push(push);
        Ok(())
    }

    /// Launches prop `i` from `position` (m) with `velocity` (m/s), world frame, not spinning.
    pub fn launch(
        &mut self,
        i: usize,
        position: DVec3,
        velocity: DVec3,
    ) -> Result<(), ReactionError> {
        let id = *self.props.get(i).ok_or(ReactionError::NoProp(i))?;
        if !(position.is_finite() && velocity.is_finite()) {
            return Err(ReactionError::BadLaunch);
        }
        let body = self.world.model().body(id);
        let (qo, vo) = (body.q_offset, body.v_offset);
        let state = self.world.state_mut();
        state.q[qo..qo + 7]
            .copy_from_slice(&[position.x, position.y, position.z, 1.0, 0.0, 0.0, 0.0]);
        // Free joint velocity: angular then linear, body axes (= world at identity).
        state.v[vo..vo + 6].copy_from_slice(&[0.0, 0.0, 0.0, velocity.x, velocity.y, velocity.z]);
        self.world.update_kinematics();
        Ok(())
    }

    /// Parks prop `i` far away at rest (removes it from the scene).
    pub fn park(&mut self, i: usize) -> Result<(), ReactionError> {
        let radius = self
            .options
            .props
            .get(i)
            .ok_or(ReactionError::NoProp(i))?
            .radius_m;
        self.launch(i, park_position(i, radius), DVec3::ZERO)
    }

    /// The model's index of held shape `i` ([`Scenery::held`]), for telling its contacts
    /// ([`sim_core::Model::pairs`]) from the hand's own.
    pub fn held_shape(&self, i: usize) -> Option<usize> {
        self.held.get(i).copied()
    }

    /// The sim-core body of prop `i`.
    pub fn prop_body(&self, i: usize) -> Option<BodyId> {
        self.props.get(i).copied()
    }

    /// Events of the last step (impacts, losing balance, the fall, recovery).
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Per body: the gain multiplier the servos got in the last step (the user's
    /// [`TrackRun::gain_scale`] × the scheduler). Going limp after losing balance lowers the
    /// stiffness of every servo on top of this, and not the damping.
    pub fn effective_gain_scale(&self) -> &[f64] {
        &self.effective_scale
    }

    /// Creates the state of every term switched on in `options` since construction (the
    /// viewer turns them on live).
    fn ensure_states(&mut self) {
        if self.options.balance.is_some() && self.balance.is_none() {
            self.balance = Some(Balance::new(&self.world, &self.character));
        }
        if self.options.hand_of_god.is_some() && self.hand_of_god.is_none() {
            self.hand_of_god = Some(HandOfGod::default());
        }
        if self.options.glue.is_some() && self.glue.is_none() {
            self.glue = Some(FootGlue::new(
                &self.world,
                &self.character,
                self.floors,
                self.sole_floors,
            ));
        }
        if self.options.markers.is_some() && self.markers.is_none() {
            self.markers = Some(MarkerSprings::new(&self.character));
        }
        if self.options.stepping.is_some() && self.stepper.is_none() {
            self.stepper = Some(Stepper::new(&self.world, &self.character));
        }
    }

    /// What the last step did: the normalised COM of the reference and the simulation,
    /// support margin, assist and balance magnitudes, joint RMS.
    pub fn last_step(&self) -> &StepReport {
        &self.last
    }

    /// The capture steps' state ([`TrackOptions::stepping`]); `None` until stepping is first
    /// on (switched off, it stays, letting go; a health reset or a get-up resets it).
    pub fn stepper(&self) -> Option<&Stepper> {
        self.stepper.as_ref()
    }

    /// The swing-foot clearance of this step ([`TrackOptions::clearance`]): its lifts and
    /// joint target offsets (zero when it is off).
    pub fn clearance(&self) -> &Clearance {
        &self.clearance
    }

    /// Whether the reference lifts foot `side`: its ankle more than [`LIFTED_REFERENCE_FOOT_M`]
    /// above its flat-stance height (`false`: the foot stands); `None` for a character without
    /// that foot. Uses the ghost, posed at the reference by `measure`.
    fn reference_lifts(&self, side: usize) -> Option<bool> {
        Some(self.reference_rise(side)? > LIFTED_REFERENCE_FOOT_M)
    }

    /// How far the reference's ankle of foot `side` is above its flat-stance height, m; `None`
    /// for a character without that foot. Uses the ghost, posed at the reference by `measure`.
    fn reference_rise(&self, side: usize) -> Option<f64> {
        let foot = self.stance.support.feet[side]?;
        Some(self.ghost.world_from_body(foot).translation.y - self.floors[side])
    }

    /// Foot slide: how far each stance foot has moved since its stance began. A stance ends
    /// when the reference lifts the foot (3 cm above its lowest), so contact flicker as a foot
    /// rolls does not hide a slide.
    fn measure_feet(&mut self) {
        let support = &self.stance.support;
        for side in 0..2 {
            let Some(foot) = support.feet[side] else {
                continue;
            };
            if self.reference_lifts(side) == Some(true) {
                self.acc.stance_start[side] = None;
            }
            if !support.stance[side] {
                continue;
            }
            let p = self.world.world_from_body(foot).translation;
            let here = DVec2::new(p.x, p.z);
            let start = *self.acc.stance_start[side].get_or_insert(here);
            self.acc.foot_slide = self.acc.foot_slide.max(here.distance(start));
        }
    }

    /// Turns the ankle targets of planted reference feet so their soles are flat on the ground
    /// (see [`TrackOptions::flat_feet`]). Uses the ghost, posed at the reference by `measure`.
    fn flatten_planted_feet(&mut self) {
        for (b, up, floor) in self.feet.into_iter().flatten() {
            let Some(shin) = self.character.plan.bodies[b].parent else {
                continue;
            };
            let foot = self.ghost.world_from_body(self.character.body_id(b));
            let height = foot.translation.y - floor;
            let sole = foot.rotation * up;
            let tilt = sole.angle_between(DVec3::Y);
            let w = fade(height, FLAT_HEIGHT_M) * fade(tilt, FLAT_TILT_RAD);
            if w <= 0.0 {
                continue;
            }
            let flat = DQuat::from_rotation_arc(sole.normalize(), DVec3::Y) * foot.rotation;
            let shin = self
                .ghost
                .world_from_body(self.character.body_id(shin))
                .rotation;
            let local = &mut self.targets.pose.rotations[b];
            let target = (shin.inverse() * flat).normalize();
            *local = local.slerp(target, w).normalize();
        }
    }

    /// Turns the ankle target of each foot the glue holds so the shank above it takes the
    /// reference shank's orientation in the world from the foot as the glue holds it (see
    /// [`GlueParams::steer_ankles`]): a foot held flat where the mocap's is pitched would
    /// otherwise tilt the whole body by the difference. Uses the ghost, posed at the
    /// reference, and the glue's hold of the last step.
    fn steer_glued_ankles(&mut self) {
        let Some(glue) = self.glue.as_ref() else {
            return;
        };
        for side in 0..2 {
            let (Some((b, _, _)), Some(foot)) = (self.feet[side], glue.target_rotation[side])
            else {
                continue;
            };
            let Some(shin) = self.character.plan.bodies[b].parent else {
                continue;
            };
            let shin = self
                .ghost
                .world_from_body(self.character.body_id(shin))
                .rotation;
            self.targets.pose.rotations[b] = (shin.inverse() * foot).normalize();
        }
    }

    /// Runs until `seconds` of simulated time have passed (or the reference ends when `None`;
    /// a state machine never ends, so `None` runs nothing).
    pub fn run_for(&mut self, seconds: Option<f64>, mut progress: impl FnMut(f64)) {
        let end = seconds.unwrap_or_else(|| self.reference.duration_s());
        // A state machine has no end: without a time, nothing runs.
        let end = if end.is_finite() { end } else { 0.0 };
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
        let (mut step_sq, mut step_n, mut upper_sq, mut upper_n) = (0.0, 0u32, 0.0, 0u32);
        for b in 1..self.character.body_count() {
            let part = self.character.plan.bodies[b].part;
            let err = rotation_angle(self.sim_pose.rotations[b], self.targets.pose.rotations[b])
                .to_degrees();
            a.joint_sq += err * err;
            a.joint_n += 1;
            step_sq += err * err;
            step_n += 1;
            if is_upper(part) {
                a.upper_sq += err * err;
                a.upper_n += 1;
                upper_sq += err * err;
                upper_n += 1;
            }
            let speed = self
                .world
                .body_velocity(self.character.body_id(b))
                .linear
                .length();
            a.max_speed = a.max_speed.max(speed);
        }
        self.last.joint_rms_deg = rms(step_sq, u64::from(step_n));
        self.last.upper_joint_rms_deg = rms(upper_sq, u64::from(upper_n));
        let root_err = self.sim_pose.root_position - self.targets.pose.root_position;
        a.root_sq += root_err.length_squared();

        self.character
            .write_q(model, &self.targets.pose, &mut self.ref_q);
        // Same model, same length: cannot fail.
        let _ = self.ghost.set_q_at_rest(&self.ref_q);
        let bodies = self.character.bodies();
        a.com_sq += (bodies.com(&self.world) - bodies.com(&self.ghost)).length_squared();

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
        let mean = |sum: f64| {
            if a.steps == 0 {
                0.0
            } else {
                sum / a.steps as f64
            }
        };
        TrackMetrics {
            sim_seconds: self.world.state().t,
            fell: a.fall_time.is_some() || a.first_fall.is_some() || a.non_finite,
            fall_time_s: a.first_fall.or(a.fall_time),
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
            body_weight_n: self.character.bodies().mass(&self.world)
                * self.world.model().gravity.length(),
            balance_mean_nm: mean(a.balance_sum),
            hand_of_god_mean_n: mean(a.hand_of_god_sum),
            glue_mean_n: mean(a.glue_sum),
            glue_torque_mean_nm: mean(a.glue_torque_sum),
            foot_slide_m: a.foot_slide,
            reference_unsupported_s: a.reference_unsupported,
            reference_on_ball_s: a.reference_on_ball,
            marker_mean_n: mean(a.marker_sum),
            health_resets: a.health_resets,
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

/// The quintic Hermite basis at `u` in [0, 1] and its first and second derivatives in `u`:
/// `[h0, h1, h2]` weigh the start's value, slope and curvature, each going to zero with its
/// slope and curvature at `u = 1`.
fn quintic_blend(u: f64) -> [[f64; 3]; 3] {
    let (u2, u3) = (u * u, u * u * u);
    let (u4, u5) = (u3 * u, u3 * u2);
    [
        [
            1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
            u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
            0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5,
        ],
        [
            -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
            1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
            u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4,
        ],
        [
            -60.0 * u + 180.0 * u2 - 120.0 * u3,
            -36.0 * u + 96.0 * u2 - 60.0 * u3,
            1.0 - 9.0 * u + 18.0 * u2 - 10.0 * u3,
        ],
    ]
}

/// Length of the blend from the simulated pose onto the mocap when a body goes back to
/// kinematic, s.
pub const HYBRID_BLEND_S: f64 = 0.3;

/// The get-up clips, fitted, and where the playing is.
#[derive(Clone, Debug)]
struct GetUp {
    /// From lying on the back, then (optionally) from lying face down.
    curves: Vec<MotionCurve>,
    wait_s: f64,
    phase: GetUpPhase,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum GetUpPhase {
    /// Not fallen yet.
    Waiting,
    /// Fallen ([`Event::Fallen`]) at this time, s, and waiting `wait_s` from it.
    Lying { since: f64 },
    /// Playing until this time, s.
    Playing { until: f64 },
    /// Got up (it does not get up twice).
    Done,
}

/// A limb played from the mocap until touched: its root (plan index), how long it must go
/// untouched before it goes back, and when it was last touched (s).
#[derive(Clone, Copy, Debug, PartialEq)]
struct TouchLimb {
    body: usize,
    settle_s: f64,
    last_touch: Option<f64>,
}

/// A switch back to kinematic: when, and the offset (rotation vector, body axes), velocity and
/// acceleration difference from the reference it started with.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Blend {
    start: f64,
    dq: [f64; 6],
    dv: [f64; 6],
    da: [f64; 6],
}

/// Moves the joint coordinates `q` by `e` (velocity coordinates: a body-axis rotation vector
/// for a ball joint, an angle for a hinge; for a free joint a body-axis rotation vector and a
/// body-axis translation, as [`sim_core::pd::position_error`] measures them).
fn offset_joint(joint: &sim_core::JointKind, q: &mut [f64], e: &[f64; 6]) {
    match joint {
        sim_core::JointKind::Free => {
            let r = DQuat::from_xyzw(q[4], q[5], q[6], q[3]);
            let p = r * DVec3::new(e[3], e[4], e[5]);
            let r = (r * sim_core::spatial::quat_exp(DVec3::new(e[0], e[1], e[2]))).normalize();
            let position = DVec3::new(q[0], q[1], q[2]) + p;
            q[..3].copy_from_slice(&position.to_array());
            q[3..].copy_from_slice(&[r.w, r.x, r.y, r.z]);
        }
        sim_core::JointKind::Ball => {
            let r = DQuat::from_xyzw(q[1], q[2], q[3], q[0]);
            let r = (r * sim_core::spatial::quat_exp(DVec3::new(e[0], e[1], e[2]))).normalize();
            q.copy_from_slice(&[r.w, r.x, r.y, r.z]);
        }
        sim_core::JointKind::Hinge { .. } => q[0] += e[0],
        _ => {}
    }
}

/// Why a push or a launch was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReactionError {
    /// The push names a body the character lacks, or is not finite.
    #[error("a push needs a body of the character and finite numbers")]
    BadPush,
    /// The launch is not finite.
    #[error("a launch needs a finite position and velocity")]
    BadLaunch,
    /// There is no such prop.
    #[error("no prop {0}")]
    NoProp(usize),
}

/// Where prop `i` of radius `r` (m) waits, resting on the ground far from the character, m.
fn park_position(i: usize, r: f64) -> DVec3 {
    DVec3::new(PARK_X_M + 2.0 * i as f64, r, 0.0)
}

/// Another character in a run's world ([`TrackRun::seated`]).
#[derive(Clone, Debug)]
pub struct Companion {
    /// Its skeleton.
    pub skeleton: Skeleton,
    /// How its bodies are built.
    pub params: CharacterParams,
}

/// The model with the ground plane and the scenery's static shapes, the companions with the
/// run's character at `seat` (each holding the scenery's held shapes), and the props; the run's
/// character, the props' bodies and its held shapes' indices.
type Built = (sim_core::Model, Character, Vec<BodyId>, Vec<usize>);
fn build(
    skeleton: &Skeleton,
    params: &CharacterParams,
    companions: &[Companion],
    seat: usize,
    props: &[PropDef],
    scenery: &Scenery,
) -> Result<Built, TrackError> {
    use sim_core::{BodyDef, ModelBuilder, ShapeDef, ShapeKind};
    let model_err = |e: sim_core::ModelError| TrackError::Character(e.into());
    let mut builder = ModelBuilder::new();
    builder
        .add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))
        .map_err(model_err)?;
    for s in &scenery.statics {
        if s.kind == ShapeKind::Plane {
            return Err(TrackError::Scenery(
                "a static shape cannot be a plane".into(),
            ));
        }
        let mut def = ShapeDef::new(BodyId::WORLD, s.kind).at(s.world_from_shape);
        def.material = s.material;
        builder.add_shape(def).map_err(model_err)?;
    }
    // Every character holds the held shapes, right after its own shapes, so each seat of a
    // shared world builds the same model.
    let hold = |builder: &mut ModelBuilder,
                character: &Character,
                filter: sim_core::CollisionFilter|
     -> Result<(), TrackError> {
        for h in &scenery.held {
            let body = character.body_with_part(h.part).ok_or_else(|| {
                TrackError::Scenery(format!("the character has no {:?} to hold a shape", h.part))
            })?;
            if h.kind == ShapeKind::Plane {
                return Err(TrackError::Scenery("a held shape cannot be a plane".into()));
            }
            let mut def = ShapeDef::new(character.body_id(body), h.kind).at(h.body_from_shape);
            def.filter = filter;
            def.material = h.material;
            builder.add_shape(def).map_err(model_err)?;
        }
        Ok(())
    };
    for c in &companions[..seat] {
        let other = Character::add_to(&mut builder, &c.skeleton, &c.params)?;
        hold(&mut builder, &other, c.params.filter)?;
    }
    let character = Character::add_to(&mut builder, skeleton, params)?;
    hold(&mut builder, &character, params.filter)?;
    for c in &companions[seat..] {
        let other = Character::add_to(&mut builder, &c.skeleton, &c.params)?;
        hold(&mut builder, &other, c.params.filter)?;
    }
    let mut ids = Vec::with_capacity(props.len());
    let surface = scenery.prop_surface;
    for (i, p) in props.iter().enumerate() {
        let (m, r) = (p.mass_kg, p.radius_m);
        let body = builder
            .add_body(BodyDef {
                name: format!("prop{i}"),
                mass: m,
                inertia: glam::DMat3::from_diagonal(DVec3::splat(0.4 * m * r * r)),
                // A little (implicit) damping on the free joint: an undamped ball rolling among
                // the feet spun itself up on the explicit contact springs until it went NaN
                // (found by the random-impact test); 0.02 N·s/m is 0.16 N of drag at 8 m/s.
                damping: surface.map_or(0.02, |s| s.damping),
                ..BodyDef::default()
            })
            .map_err(model_err)?;
        let mut def = ShapeDef::new(body, ShapeKind::Sphere { radius: r });
        def.material = surface.map(|s| s.material);
        builder.add_shape(def).map_err(model_err)?;
        ids.push(body);
    }
    let model = builder.build().map_err(model_err)?;
    let held = held_shapes(&model, &character, scenery);
    Ok((model, character, ids, held))
}

/// The model's indices of the held shapes of `scenery` on `character` (added right after the
/// character's own shapes, in order).
fn held_shapes(model: &sim_core::Model, character: &Character, scenery: &Scenery) -> Vec<usize> {
    let last = character.body_id(character.body_count().saturating_sub(1));
    let own = model
        .shapes()
        .iter()
        .rposition(|s| (character.first_body.index()..=last.index()).contains(&s.body.index()));
    let Some(end) = own else {
        return Vec::new();
    };
    let first = end + 1 - scenery.held.len();
    (first..=end).collect()
}

/// A pelvis below half the reference's height for this long counts as a fall, s.
const FALL_WINDOW_S: f64 = 0.25;

/// Events a step has room for before its list grows (after `clear`, empty: `reserve` counts
/// from zero).
const EVENTS_ROOM: usize = 16;
/// A head or trunk body of the reference this far above the ground is not touching it, m.
const REFERENCE_CLEARANCE_M: f64 = 0.05;

/// Lowest point of the shapes of one body, m.
pub(crate) fn body_lowest(world: &World, body: sim_core::BodyId) -> f64 {
    lowest_shape_point(world, |b| b == body)
}

/// A reference foot this far above its lowest is lifted (it ends a stance for the slide
/// metric), m.
const LIFTED_REFERENCE_FOOT_M: f64 = 0.03;

/// A reference foot is flattened fully up to this height above its lowest, and not at all
/// from twice it, m.
const FLAT_HEIGHT_M: f64 = 0.015;
/// A reference sole tilted up to this is flattened fully, and not at all from twice it (a
/// heel strike or a toe-off keeps its roll), rad.
const FLAT_TILT_RAD: f64 = 0.17;

/// 1 up to `x0`, 0 from `2 x0`, smooth in between.
fn fade(x: f64, x0: f64) -> f64 {
    let u = ((x - x0) / x0).clamp(0.0, 1.0);
    1.0 - u * u * (3.0 - 2.0 * u)
}

/// A flat sole this far above the foot's lowest point over the clip is in the air, m.
const FLAT_NEAR_LOWEST_M: f64 = 0.05;

/// A sole within this of level counts as flat for grounding the clip, rad (10°).
const FLAT_SOLE_RAD: f64 = 0.1745;

/// Height above its lowest over the clip within which an ankle counts as planted, m.
const PLANTED_ANKLE_M: f64 = 0.03;

/// Per foot (left, right): the mean world up direction in the foot's body frame over the
/// frames of `clip` where that foot is planted (its joint within `PLANTED_ANKLE_M`, 3 cm, of its
/// lowest), for [`crate::body_plan::PlanParams::sole_up`]; `None` for a missing foot. `world`
/// is posed through the clip (any world of the character's model).
pub fn sole_directions(
    character: &Character,
    world: &mut World,
    clip: &Clip,
) -> [Option<DVec3>; 2] {
    let feet = crate::support::foot_bodies(character).map(|f| f.map(|b| character.body_id(b)));
    let frames = clip.num_frames();
    let mut samples: [Vec<(f64, DVec3)>; 2] =
        [Vec::with_capacity(frames), Vec::with_capacity(frames)];
    for f in 0..frames {
        character.set_frame(world, clip.frame_rotations(f), clip.frame_translations(f));
        for (side, foot) in feet.iter().enumerate() {
            if let Some(foot) = *foot {
                let x = world.world_from_body(foot);
                samples[side].push((x.translation.y, x.rotation.inverse() * DVec3::Y));
            }
        }
    }
    [0, 1].map(|side| {
        let s = &samples[side];
        // A low percentile, not the minimum: a glitch frame with the foot under the floor
        // must not decide which frames are planted.
        let mut heights: Vec<f64> = s.iter().map(|p| p.0).collect();
        heights.sort_by(f64::total_cmp);
        let low = *heights.get(heights.len().saturating_sub(1) / 20)?;
        let sum: DVec3 = s
            .iter()
            .filter(|p| p.0 <= low + PLANTED_ANKLE_M)
            .map(|p| p.1)
            .sum();
        let count = s.iter().filter(|p| p.0 <= low + PLANTED_ANKLE_M).count();
        // Planted frames that disagree on "up" (a foot that never stands the same way twice:
        // kneeling, acrobatics) keep the rest direction.
        (sum.length() >= MIN_SOLE_AGREEMENT * count as f64)
            .then(|| sum.try_normalize())
            .flatten()
    })
}

/// Least mean resultant length of the planted frames' up directions for a stance up to be
/// trusted (1 = all the same).
const MIN_SOLE_AGREEMENT: f64 = 0.9;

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
    fn a_blown_up_state_is_reset_to_the_reference_and_reported() {
        let mut run = crate::test_skeletons::idle_run(crate::crowd::full_stack_options(1e-3));
        for _ in 0..300 {
            run.step();
        }
        assert_eq!(run.metrics().health_resets, 0);
        // A runaway hand: 80 m/s of joint velocity on its last degree of freedom.
        let hand = run
            .character
            .body_with_part(Part::Hand(crate::anatomy::Side::Right))
            .expect("idle has hands");
        let v = run.world.model().body(run.character.body_id(hand)).v_offset;
        run.world.state_mut().v[v] = 8e4;
        run.world.update_kinematics();
        run.step();
        let resets: Vec<&Event> = run
            .events()
            .iter()
            .filter(|e| matches!(e, Event::HealthReset { .. }))
            .collect();
        assert_eq!(resets.len(), 1, "{:?}", run.events());
        assert_eq!(run.metrics().health_resets, 1);
        // Back on the reference: every joint within a degree of it, and it goes on standing.
        let t = run.time();
        let mut targets = BodyTargets::new(run.character.body_count());
        run.reference.sample(&run.character, t, &mut targets);
        let mut pose = BodyPose::identity(run.character.body_count());
        let model = run.world.model();
        run.character.read_q(model, &run.world.state().q, &mut pose);
        for b in 1..run.character.body_count() {
            let err = pose.rotations[b].angle_between(targets.pose.rotations[b]);
            assert!(err < 1f64.to_radians(), "body {b}: {err} rad");
        }
        run.run_for(Some(1.0), |_| {});
        let m = run.metrics();
        assert!(!m.fell && !m.non_finite && m.health_resets == 1, "{m:?}");
    }

    #[test]
    fn the_clearance_lifts_a_lifted_foot_in_full_mode_only_and_not_under_the_weld() {
        // The idle clip with the left knee bent 40° and the thigh forward 20° over its first
        // half, so at t = 0 the mocap's left ankle is well above its flat-stance height (from
        // the second half).
        let anim = crate::test_skeletons::idle_with_left_leg_bent(0..240);
        let lifts = |options: TrackOptions| {
            let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
            run.step();
            let moved = run.clearance().offset().iter().any(|&x| x != 0.0);
            (run.clearance().lift, moved)
        };
        let full = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let (lift, moved) = lifts(full.clone());
        assert!(
            (lift[0] - 0.03).abs() < 1e-12 && lift[1] == 0.0 && moved,
            "{lift:?}"
        );
        // Off: by the option, in upper-body mode (the legs play the mocap), under the weld.
        for (what, options) in [
            (
                "off",
                TrackOptions {
                    clearance: None,
                    ..full.clone()
                },
            ),
            ("upper body", TrackOptions::default()),
            (
                "weld",
                TrackOptions {
                    glue: Some(GlueParams::weld()),
                    ..full.clone()
                },
            ),
        ] {
            assert_eq!(lifts(options), ([0.0; 2], false), "{what}");
        }
    }

    #[test]
    fn the_fuzzers_long_forearm_stays_finite() {
        // The fuzzer's find: a 1.5 m right forearm made full mode with balance go non-finite
        // within about 10 ms, with explicit servos and no damping floor. With the floor it
        // runs on its own; without it the health check keeps it finite.
        let text = include_str!("../../../assets/idle.bvh").replacen(
            "OFFSET -25.0000 0.0000 0.0000",
            "OFFSET -150.0000 0.0000 0.0000",
            1,
        );
        let anim = mocap::parse_bvh(&text, &mocap::BvhOptions::default()).expect("parses");
        let run_with = |health: Option<HealthLimits>, min_damping: f64| {
            let mut options = TrackOptions {
                health,
                ..crate::crowd::full_stack_options(1e-3)
            };
            options.tracking.min_damping = min_damping;
            let mut run = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("builds");
            run.run_for(Some(0.5), |_| {});
            (run.metrics(), run.world.health(&HealthLimits::default()))
        };
        let (plain, _) = run_with(None, crate::tracking::MIN_DAMPING);
        assert!(!plain.non_finite, "{plain:?}");
        let (off, _) = run_with(None, 0.0);
        assert!(
            off.non_finite,
            "undamped and unchecked it blows up: {off:?}"
        );
        let (on, health) = run_with(Some(HealthLimits::default()), 0.0);
        assert!(!on.non_finite && on.health_resets > 0, "{on:?}");
        assert_eq!(health, Ok(()));
    }

    #[test]
    fn terms_switched_on_between_steps_start_running() {
        let mut run = crate::test_skeletons::idle_run(TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        });
        run.step();
        assert!(run.balance.is_none() && run.hand_of_god.is_none() && run.glue.is_none());
        run.options.balance = Some(BalanceParams::default());
        run.options.hand_of_god = Some(HandOfGodParams::default());
        run.options.glue = Some(GlueParams::default());
        for _ in 0..100 {
            run.step();
        }
        assert!(run.balance.is_some() && run.hand_of_god.is_some() && run.glue.is_some());
        assert!(run.last_step().balance_nm > 0.0, "{:?}", run.last_step());
        assert!(run.metrics().assist_mean_n > 0.0);
    }

    #[test]
    fn seeking_puts_the_character_on_the_reference_at_that_time_and_refuses_bad_times() {
        let mut run = crate::test_skeletons::idle_run(TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            props: vec![PropDef {
                mass_kg: 1.0,
                radius_m: 0.05,
            }],
            ..TrackOptions::default()
        });
        for _ in 0..500 {
            run.step();
        }
        run.launch(0, DVec3::new(0.0, 1.0, 1.0), DVec3::new(0.0, 0.0, -5.0))
            .expect("a prop");
        let chest = run.character.chest();
        let point = run.world.model().body(run.character.body_id(chest)).com;
        run.push(Push {
            body: chest,
            point,
            force: DVec3::X * 100.0,
            start_s: run.time(),
            duration_s: 1.0,
        })
        .expect("pushes");
        let d = run.reference.duration_s();
        for t in [-0.1, d + 0.1, f64::NAN] {
            let before = run.world.state_hash();
            assert!(!run.seek(t), "{t}");
            assert_eq!(run.world.state_hash(), before, "{t}: unchanged");
        }
        assert!(run.seek(2.0));
        assert_eq!(run.time(), 2.0);
        // The character is the reference of t = 2 s: the ghost, posed there, matches it.
        run.step();
        let root = run.character.body_id(0);
        let sim = run.world.world_from_body(root).translation;
        let ghost = run.ghost().world_from_body(root).translation;
        assert!((sim - ghost).length() < 0.01, "{sim} vs {ghost}");
        // The prop is parked and the push is gone.
        let ball = run.prop_body(0).expect("a prop");
        assert!(run.world.world_from_body(ball).translation.length() > 50.0);
        let v = run.world.body_velocity(root).linear.length();
        assert!(v < 0.5, "no push left: {v} m/s");
        // A state machine has no timeline.
        let curve = run
            .fit_clip(&crate::test_skeletons::idle_clip())
            .expect("fits");
        let mut b = crate::state_machine::MachineBuilder::new();
        let s = b.state("idle", curve, crate::state_machine::Play::Loop);
        run.play(b.build(s).expect("builds")).expect("plays");
        assert!(!run.seek(1.0));
    }

    /// Switches `run`'s right arm kinematic → dynamic at `at[0]` and back at `at[1]` (s) over
    /// `seconds`; per window of ±0.15 s around each switch, the largest step-to-step change of
    /// the arm's joint velocities, simulated and in the clip (rad/s).
    fn arm_switch_jumps(mut run: TrackRun, at: [f64; 2], seconds: f64) -> ([f64; 2], [f64; 2]) {
        let arm = run
            .character
            .body_with_part(Part::UpperArm(crate::anatomy::Side::Right))
            .expect("a right arm");
        // The arm's subtree and its velocity coordinates.
        let dofs: Vec<usize> = (0..run.character.body_count())
            .filter(|&b| run.character.in_subtree(b, arm))
            .flat_map(|b| {
                let s = run.slices[b];
                s.v..s.v + s.nv
            })
            .collect();
        assert!(run.set_dynamic(arm, false) && !run.dynamic[arm]);
        assert!(!run.set_dynamic(0, true), "the root is not switchable");
        let dt = run.options.dt;
        let mut last_v: Option<Vec<f64>> = None;
        let mut last_ref: Option<Vec<f64>> = None;
        // Per window around a switch: the largest step-to-step change of the arm's joint
        // velocities, simulated and in the clip.
        let (mut sim_jump, mut clip_jump) = ([0.0f64; 2], [0.0f64; 2]);
        let steps = (seconds / dt) as usize;
        for i in 0..steps {
            let t = i as f64 * dt;
            if i == (at[0] / dt) as usize {
                assert!(run.set_dynamic(arm, true));
            }
            if i == (at[1] / dt) as usize {
                assert!(run.set_dynamic(arm, false));
            }
            run.step();
            let v: Vec<f64> = dofs.iter().map(|&k| run.world.state().v[k]).collect();
            let mut rv = vec![0.0; run.world.model().nv()];
            run.character
                .write_v(run.world.model(), run.targets(), &mut rv);
            let r: Vec<f64> = dofs.iter().map(|&k| rv[k]).collect();
            for (w, at) in at.into_iter().enumerate() {
                if (t - at).abs() <= 0.15
                    && let (Some(lv), Some(lr)) = (&last_v, &last_ref)
                {
                    for k in 0..v.len() {
                        sim_jump[w] = sim_jump[w].max((v[k] - lv[k]).abs());
                        clip_jump[w] = clip_jump[w].max((r[k] - lr[k]).abs());
                    }
                }
            }
            last_v = Some(v);
            last_ref = Some(r);
        }
        eprintln!(
            "largest joint velocity change per step around the switches: simulated {sim_jump:?} rad/s, clip {clip_jump:?} rad/s"
        );
        assert!(!run.metrics().non_finite);
        (sim_jump, clip_jump)
    }

    #[test]
    fn switching_the_right_arm_kinematic_dynamic_kinematic_makes_no_velocity_jump() {
        let run = crate::test_skeletons::idle_run(TrackOptions::default());
        let (sim_jump, clip_jump) = arm_switch_jumps(run, [3.2, 6.6], 7.5);
        // The idle clip's arms barely move (a few 1e-5 rad/s per step), so the bound is the
        // clip's own change or 1e-3 rad/s per step (1 rad/s² of acceleration), whichever is
        // larger; without the held torques the switch to dynamic sagged by 0.025 rad/s in a
        // step, without the blend the switch back jumped by the whole tracking error.
        for w in 0..2 {
            assert!(
                sim_jump[w] <= clip_jump[w].max(1e-3),
                "{sim_jump:?} vs {clip_jump:?}"
            );
        }
    }

    #[test]
    fn switching_a_waving_arm_jumps_no_more_than_the_clip_itself() {
        // Issue 6: the dance phrase waves its arms, so the clip's own joint velocities change
        // from step to step. Over seven pairs of switch times (to dynamic, back to kinematic),
        // the largest per-step change of the simulated arm's velocities within 0.15 s of each
        // switch stays within the clip's own in the same window (5 % for the dynamics' own
        // noise: measured up to 0.5 % above going dynamic, below coming back). Before the blend
        // started against the reference of the switch's own time (not the step before) and
        // matched the acceleration, coming back jumped by up to twice the clip's change.
        let anim = crate::dance::dance_phrase();
        for at in [
            [1.5, 4.5],
            [3.0, 4.5],
            [3.5, 4.5],
            [4.0, 5.0],
            [2.0, 3.0],
            [5.0, 6.0],
            [6.0, 7.0],
        ] {
            let run =
                TrackRun::new(&anim.skeleton, &anim.clip, TrackOptions::default()).expect("builds");
            let (sim_jump, clip_jump) = arm_switch_jumps(run, at, at[1] + 0.5);
            for w in 0..2 {
                assert!(clip_jump[w] > 1e-4, "the arm moves: {at:?} {clip_jump:?}");
                assert!(
                    sim_jump[w] <= 1.05 * clip_jump[w],
                    "{at:?}: {sim_jump:?} vs {clip_jump:?}"
                );
            }
        }
    }

    #[test]
    fn flat_stances_stand_on_the_ground_though_pointed_toes_dip_below_it() {
        // Both feet flat for 120 frames, then pointed 70° down for 80 (a relevé on a rigid
        // box foot: its tip 10 cm below the flat sole, with the pelvis where it was).
        let s = test_skeleton();
        let mut clip = Clip::rest(&s, 200, 0.01);
        let n = s.len();
        let feet = [s.find("LeftFoot"), s.find("RightFoot")].map(|f| f.expect("feet"));
        for f in 0..200 {
            clip.translations[f * n].y = 1.0;
            if f >= 120 {
                for &j in &feet {
                    clip.rotations[f * n + j] = DQuat::from_rotation_x(70f64.to_radians());
                }
            }
        }
        let mut run = TrackRun::new(&s, &clip, TrackOptions::default()).expect("builds");
        // Frame 0 is flat: its soles on the ground, not 10 cm above it.
        let flat = foot_lowest(&run.character, &run.world);
        assert!(
            flat.abs() < 1e-6,
            "the flat soles stand on the ground: {flat}"
        );
        // Pointed, the rigid tips go below it.
        run.run_for(Some(1.8), |_| {});
        let pointed = foot_lowest(&run.character, run.ghost());
        assert!(pointed < -0.05, "{pointed}");
    }

    #[test]
    fn a_glitch_frame_under_the_floor_does_not_lift_the_clip_off_the_ground() {
        let s = test_skeleton();
        let mut clip = Clip::rest(&s, 200, 0.01);
        for f in 0..200 {
            clip.translations[f * s.len()].y = 1.0;
        }
        // One frame sinks 30 cm (a capture glitch).
        clip.translations[77 * s.len()].y = 0.7;
        let run = TrackRun::new(&s, &clip, TrackOptions::default()).expect("builds");
        let lowest = foot_lowest(&run.character, &run.world);
        assert!(
            lowest.abs() < 1e-6,
            "the standing frames touch the ground: {lowest}"
        );
        // The sole is flat on the ground at rest.
        let feet = crate::support::foot_bodies(&run.character);
        for b in feet.into_iter().flatten() {
            let id = run.character.body_id(b);
            for shape in run.world.model().shapes().iter().filter(|x| x.body == id) {
                let up = run.world.world_from_body(id).rotation
                    * shape.body_from_shape.rotation
                    * DVec3::Y;
                assert!(up.angle_between(DVec3::Y) < 1e-6, "{up}");
            }
        }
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
    fn idle_in_full_mode_stands_for_5_s_on_stance_gains_and_on_assists_with_a_small_mean_force() {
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
        // Swing gains on the stance legs are far too soft: the character falls.
        let soft = run_for(TrackOptions {
            stance_gains: false,
            ..full.clone()
        });
        assert!(
            soft.fell,
            "without stance gains the idle character falls: {soft:?}"
        );
        // Stance gains alone hold it up, with no assist.
        let bare = run_for(full.clone());
        assert!(!bare.fell, "stance gains alone stand: {bare:?}");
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
        // The total is the two terms' own means, each of which did something.
        assert!(m.hand_of_god_mean_n > 0.0 && m.glue_mean_n > 0.0, "{m:?}");
        assert!(
            (m.hand_of_god_mean_n + m.glue_mean_n - m.assist_mean_n).abs() < 1e-9 * m.assist_mean_n,
            "{m:?}"
        );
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
        assert_eq!(hog.glue_mean_n, 0.0);
        assert!(
            (hog.hand_of_god_mean_n - hog.assist_mean_n).abs() < 1e-9,
            "{hog:?}"
        );
    }

    #[test]
    fn the_gated_assists_leave_a_balanced_character_alone_and_help_a_pushed_one() {
        // Standing idle for 3 s, then pushed 250 N from the front for 0.2 s: both assists, with
        // their gates and without.
        let run_for = |hand_of_god: HandOfGodParams, glue: GlueParams| {
            let mut run = crate::test_skeletons::idle_run(TrackOptions {
                mode: Mode::Full,
                hand_of_god: Some(hand_of_god),
                glue: Some(glue),
                ..TrackOptions::default()
            });
            // After the first half second (the character settles onto the floor).
            run.run_for(Some(0.5), |_| {});
            let (mut calm, mut calm_steps) = (0.0, 0.0);
            while run.time() < 3.0 {
                run.step();
                calm += run.last_step().assist_n;
                calm_steps += 1.0;
            }
            let chest = run.character.chest();
            let point = run.world.model().body(run.character.body_id(chest)).com;
            let (fwd, _) = crate::scenario::facing(&run);
            run.push(Push {
                body: chest,
                point,
                force: -250.0 * fwd,
                start_s: run.time(),
                duration_s: 0.2,
            })
            .expect("a push");
            let (mut pushed, mut glued) = (0.0_f64, false);
            while run.time() < 3.5 {
                run.step();
                pushed = pushed.max(run.last_step().assist_n);
                glued |= run
                    .glue
                    .as_ref()
                    .is_some_and(|g| g.anchor.iter().any(Option::is_some));
            }
            (calm / calm_steps, pushed, glued, run.metrics())
        };
        let (hog, glue) = (HandOfGodParams::default(), GlueParams::default());
        assert!(
            hog.gate.is_some() && glue.gate.is_some(),
            "gated by default"
        );
        let (calm, pushed, glued, m) = run_for(hog, glue);
        let (calm_always, _, _, _) = run_for(
            HandOfGodParams { gate: None, ..hog },
            GlueParams { gate: None, ..glue },
        );
        eprintln!(
            "gated: calm {calm:.2} N, pushed up to {pushed:.0} N, glued {glued}; ungated: calm \
             {calm_always:.2} N; {m:?}"
        );
        assert!(!m.fell, "{m:?}");
        // Standing calmly the gated assists do (almost) nothing, the ungated ones work.
        assert!(calm < 0.5, "{calm} N");
        assert!(calm_always > 10.0 * calm.max(0.5), "{calm_always} N");
        // Pushed, they engage.
        assert!(glued && pushed > 100.0, "{pushed} N");
    }

    #[test]
    fn idle_in_full_mode_stands_and_follows_on_marker_springs_alone() {
        let options = TrackOptions {
            mode: Mode::Full,
            markers: Some(MarkerParams::default()),
            joint_tracking: false,
            ..TrackOptions::default()
        };
        let mut run = crate::test_skeletons::idle_run(options.clone());
        run.run_for(Some(3.0), |_| {});
        let m = run.metrics();
        eprintln!(
            "markers alone: root {:.4} m, joint RMS {:.2}°, marker mean {:.1} N",
            m.root_rms_m, m.joint_rms_deg, m.marker_mean_n
        );
        assert!(!m.fell && !m.non_finite, "{m:?}");
        assert!(m.root_rms_m < 0.05, "{m:?}");
        assert!(m.marker_mean_n > 0.0, "{m:?}");
        assert_eq!(
            m.assist_mean_n, m.marker_mean_n,
            "markers are the only assist"
        );
        // Neither springs nor servos: the ragdoll collapses.
        let mut limp = crate::test_skeletons::idle_run(TrackOptions {
            markers: None,
            ..options
        });
        limp.run_for(Some(3.0), |_| {});
        let l = limp.metrics();
        assert!(l.fell && l.marker_mean_n == 0.0, "{l:?}");
    }

    /// The idle animation, and its clip with the joints named in `joints` set to their
    /// rotations from the middle frame on, and that frame's index.
    fn idle_changed_from_half(joints: &[(&str, DQuat)]) -> (mocap::Animation, Clip, usize) {
        let anim = crate::crowd::default_animation();
        let mut clip = anim.clip.clone();
        let n = clip.num_joints;
        let half = clip.num_frames() / 2;
        for &(name, rotation) in joints {
            let j = anim.skeleton.find(name).expect("the idle skeleton has it");
            for f in half..clip.num_frames() {
                clip.rotations[f * n + j] = rotation;
            }
        }
        (anim, clip, half)
    }

    /// Asserts that `measured` (s, of the run with metrics `m`) is the time from frame `half`
    /// of `clip` to the end, give or take the smoothed reference's way there (0.3 s).
    fn assert_about_the_changed_half(measured: f64, m: &TrackMetrics, half: usize, clip: &Clip) {
        let changed = m.sim_seconds - half as f64 * clip.frame_time_s;
        assert!(
            (measured - changed).abs() < 0.3,
            "{measured} s of {changed} s: {m:?}"
        );
    }

    #[test]
    fn a_heel_raised_on_the_toes_counts_as_a_stance_on_the_ball() {
        // The idle clip, its right foot turned toes down by 25° from 4 s on: the toe end of
        // the sole at the floor (the rigid box's tip below it), the heel up.
        let (anim, clip, half) =
            idle_changed_from_half(&[("RightFoot", DQuat::from_rotation_x(25f64.to_radians()))]);
        let full = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &clip, full.clone()).expect("builds");
        run.run_for(Some(3.5), |_| {});
        assert_eq!(run.metrics().reference_on_ball_s, 0.0, "flat feet");
        let end = run.reference.duration_s();
        run.run_for(Some(end - run.time()), |_| {});
        let m = run.metrics();
        assert_about_the_changed_half(m.reference_on_ball_s, &m, half, &clip);

        // The unchanged clip never does; upper-body mode does not measure it.
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, full).expect("builds");
        run.run_for(Some(8.0), |_| {});
        assert_eq!(run.metrics().reference_on_ball_s, 0.0);
        let mut run =
            TrackRun::new(&anim.skeleton, &clip, TrackOptions::default()).expect("builds");
        run.run_for(Some(8.0), |_| {});
        assert_eq!(run.metrics().reference_on_ball_s, 0.0);
    }

    #[test]
    fn the_mocaps_own_support_tells_a_clip_on_one_leg_from_one_on_two() {
        // The idle clip on both feet keeps its COM well inside them. The same clip with the
        // left leg drawn up from 4 s on (hip flexed 70°, knee bent 90°) stands on the right
        // foot alone with its COM between the feet: outside the mocap's own support.
        let anim = crate::crowd::default_animation();
        let full = TrackOptions {
            mode: Mode::Full,
            ..TrackOptions::default()
        };
        let mut run = TrackRun::new(&anim.skeleton, &anim.clip, full.clone()).expect("builds");
        run.run_for(Some(1.0), |_| {});
        assert!(
            run.last_step().reference_margin > 0.03,
            "{:?}",
            run.last_step()
        );
        assert_eq!(run.metrics().reference_unsupported_s, 0.0);

        let (_, clip, half) = idle_changed_from_half(&[
            ("LeftUpLeg", DQuat::from_rotation_x((-70.0f64).to_radians())),
            ("LeftLeg", DQuat::from_rotation_x(90f64.to_radians())),
        ]);
        let mut run = TrackRun::new(&anim.skeleton, &clip, full).expect("builds");
        run.run_for(Some(3.5), |_| {});
        assert!(
            run.last_step().reference_margin > 0.03,
            "{:?}",
            run.last_step()
        );
        let end = run.reference.duration_s();
        run.run_for(Some(end - run.time()), |_| {});
        assert!(
            run.last_step().reference_margin < 0.0,
            "{:?}",
            run.last_step()
        );
        let m = run.metrics();
        assert_about_the_changed_half(m.reference_unsupported_s, &m, half, &clip);

        // Upper-body mode does not measure it.
        let mut run = crate::test_skeletons::idle_run(TrackOptions::default());
        run.run_for(Some(0.1), |_| {});
        assert!(run.last_step().reference_margin.is_nan());
        assert_eq!(run.metrics().reference_unsupported_s, 0.0);
    }

    #[test]
    fn a_free_joint_offset_undoes_its_position_error() {
        let joint = sim_core::JointKind::Free;
        let r = DQuat::from_euler(glam::EulerRot::YXZ, 0.4, -0.2, 0.1);
        let reference = [0.1, 0.9, -0.3, r.w, r.x, r.y, r.z];
        let s = (r * DQuat::from_rotation_z(0.05)).normalize();
        let simulated = [0.12, 0.88, -0.27, s.w, s.x, s.y, s.z];
        let mut e = [0.0; 6];
        sim_core::pd::position_error(&joint, &reference, &simulated, &mut e);
        let mut q = reference;
        offset_joint(&joint, &mut q, &e);
        for k in 0..7 {
            assert!(
                (q[k] - simulated[k]).abs() < 1e-12,
                "{q:?} vs {simulated:?}"
            );
        }
    }

    #[test]
    fn a_sleeping_run_only_ticks_and_wakes_from_its_kinematic_pose_and_velocity() {
        let mut run = crate::test_skeletons::idle_run(TrackOptions {
            mode: Mode::Full,
            balance: Some(BalanceParams::default()),
            ..TrackOptions::default()
        });
        for _ in 0..200 {
            run.step();
        }
        assert!(run.sleep() && !run.sleep() && run.is_asleep());
        assert!(run.dynamic.iter().all(|d| !d), "root included");
        assert!(!run.set_dynamic(1, true), "not body by body while asleep");
        let (q, steps) = (run.world.state().q.clone(), run.metrics().steps);
        for _ in 0..100 {
            run.step();
        }
        assert_eq!(run.world.state().q, q, "no simulation while asleep");
        assert_eq!(run.metrics().steps, steps);
        assert!((run.time() - 0.3).abs() < 1e-9);
        run.sleeping_pose();
        let (q, v) = (run.world.state().q.clone(), run.world.state().v.clone());
        assert!(run.wake() && !run.wake() && !run.is_asleep());
        assert_eq!((&run.world.state().q, &run.world.state().v), (&q, &v));
        assert!(run.dynamic.iter().all(|d| *d));
        for _ in 0..500 {
            run.step();
        }
        assert!(!run.metrics().fell, "{:?}", run.metrics());
    }

    #[test]
    fn upper_body_mode_wakes_with_root_and_legs_kinematic_on_the_mocap() {
        let mut run = crate::test_skeletons::idle_run(TrackOptions::default());
        for _ in 0..200 {
            run.step();
        }
        let upper: Vec<bool> = run.dynamic.clone();
        assert!(run.sleep());
        for _ in 0..100 {
            run.step();
        }
        assert!(run.wake());
        assert_eq!(run.dynamic, upper, "the mode's split again");
        for _ in 0..500 {
            run.step();
        }
        let m = run.metrics();
        assert!(!m.fell && !m.non_finite, "{m:?}");
        // The root's blend (a free joint: rotation and translation) ends on the mocap.
        assert!(m.root_rms_m < 1e-6, "{m:?}");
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

    #[test]
    fn rotation_angle_matches_glams_angle_between() {
        let axis = DVec3::new(0.3, -0.8, 0.52).normalize();
        let base = DQuat::from_euler(glam::EulerRot::YXZ, 0.4, -1.1, 0.25);
        // 1e-6 rad to 2 rad.
        for i in 0..370 {
            let angle = 1e-6 * 1.04_f64.powi(i);
            let other = base * DQuat::from_axis_angle(axis, angle);
            let (ours, glams) = (rotation_angle(base, other), base.angle_between(other));
            // Both read a dot product near 1 that is good to a few 1e-16: the angle's error is
            // about 1e-15 / sin(θ/2) either way.
            let tolerance = 4e-15 / (0.5 * angle).sin() + 1e-12 * angle;
            assert!((ours - angle).abs() < tolerance, "{angle}: {ours}");
            assert!(
                (ours - glams).abs() < 2.0 * tolerance,
                "{angle}: {ours} vs {glams}"
            );
        }
    }
}
