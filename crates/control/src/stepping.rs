//! Stepping: a capture step when the ankles cannot stop the body.
//!
//! A push that leaves the capture point `ξ = c + ċ/ω` (`ω = √(g/h)`) outside the soles of the
//! standing feet cannot be caught by the ankles and hips: the linear inverted pendulum keeps
//! diverging from any centre of pressure on the feet. Only moving the support under `ξ` stops
//! it (Pratt et al. 2006). The stepper does that through the legs' servo targets, like
//! [`crate::com_shift`] and [`crate::stabilizer`]: the stance legs are hundreds of kN·m/rad
//! stiff, so torques cannot move them, targets can.
//!
//! 1. **Trigger.** `ξ` (whole-body COM) more than `trigger_m` outside the convex hull of the
//!    whole soles of the feet on the ground, for `window_s`, while both reference feet stand.
//!    The soles, not the contacts: a body rocked onto its toes has a contact hull that has
//!    shrunk to the toe line, and it still recovers without a step. Within a recovery, once a
//!    capture step has landed and the foot that would step next carries at most
//!    `follow_share` of the load, the next step starts as soon as `ξ` is within
//!    `follow_margin_m` of the soles' edge, still inside: the body is still moving, and a
//!    capture point at the edge runs out of the soles while the foot lifts. After a
//!    crossing step from the right at 160 and 180 N the unloaded foot steps out 0.16 and
//!    0.08 s after the landing instead of 0.34 and 0.16 s (`BENCHMARKS.md`).
//! 2. **Which foot.** The less loaded one; after a step, the other foot.
//! 3. **Where.** `ξ` at touchdown, predicted from now with the centre of pressure on the
//!    stance sole, moved so `ξ` runs away along the COM's velocity `u`:
//!    `ξ_T = ξ + u max((ξ − p)·u, 0) (e^{ω T} − 1)`. The sole lands `overshoot_m` beyond `ξ_T`
//!    along the facing direction and, across, so `ξ_T` lies half-way between the feet (at
//!    least `min_width_m` apart). Where `ξ_T` lies beyond the stance foot on the far side (a
//!    push from the side unloads the foot on the push's side, the inner one), the step crosses
//!    over, at least `cross_ahead_m` ahead of the stance foot. No step is longer than `max_step_m`. The
//!    landing is planned again at every step of the swing, with the swinging leg's own momentum
//!    left out of `ξ` (or the capture point runs after the foot that chases it). Left out, the
//!    rest of the body's `ξ` answers the swing's own reaction: a fast swing back yaws the
//!    pelvis at 25–35 rad/s, and `ξ` jumps 17 cm across in 10 ms, the landing with it,
//!    which whips the swing foot to 9–10 m/s and the body further (200 N from the front left
//!    the stance foot at 0 N and the feet 0.6 m apart). So a step back (`ξ` behind the swing
//!    foot's start more than across) plans from `ξ` through a low-pass of time constant
//!    `capture_smoothing_s`, started afresh at each lift; the peaks fall to 11–19 rad/s and
//!    4.6 m/s. A step forward follows its plan through `forward_smoothing_s` instead (point 8),
//!    and steps to the side, smoothed too, fell more often (`BENCHMARKS.md`). "Along" and
//!    "across" are the facing direction of the planted feet (the reference's turned by their
//!    turn, see point 5), but a step back's are the reference's own: the swing back turns
//!    the pelvis and the stance foot with it, 30° within 0.15 s after 200 N from the front,
//!    and in the turned frame the landing's `min_width_m` to the side lies partly ahead, so
//!    the foot landed 10 cm short of `ξ`, the next step went 0.6 m back, and the feet ended
//!    0.42 m apart across the turned body, too far for a return step. A later step of a
//!    recovery (the second and after) is planned beside the other foot as the mocap has the
//!    feet (turned with the planted feet), as a closing step is (point 8), when `ξ_T` lies
//!    `close_margin_m` inside the two soles there, and as above otherwise. Planned as a
//!    capture step, the second step after 200 N from the side left the feet 6–7 cm off the
//!    mocap's placement (5 cm now; it touches down before it reaches its plan), within the
//!    return tolerance (point 7), and after the let-go the feet slid and the body rocked
//!    into it, 0.3–0.4 s more before the joints were back.
//! 4. **Swing.** A smoothstep from the start to the landing, reaching it at `1/lead` of
//!    `swing_s`, raised by `height_m · sin(πu)`; after `swing_s` the foot reaches `reach_m`
//!    lower over `reach_s` until it touches. The swing leg's targets are solved from the pelvis
//!    as it is, so the foot goes where it should in the world, and carry the targets' rate as
//!    the servos' velocity targets ([`crate::tracking::Tracker::target_velocity_offset`]):
//!    without it a 12 Hz servo lags a fast swing by 15–20 cm.
//! 5. **Stance.** Once a step has begun, each foot not swinging is held where it stood or
//!    landed, and the stance legs' targets are solved from a *desired* pelvis: upright as the
//!    reference, turned with the planted feet (a stance foot spins on the floor under a fast
//!    swing), at the reference's height less a drop (below), and, horizontally, where the
//!    sim's pelvis is while a foot swings and, with both feet down, moving toward the middle
//!    of the feet (offset as the reference's pelvis is from its own feet) with time constant
//!    `settle_s`; around a return step (point 7), toward where it puts the COM on the return
//!    step's desired COM. The stiff stance legs then carry the body there.
//! 6. **Reach.** A leg reaches only about 0.3 m from under its hip at standing height, so the
//!    pelvis comes down by what the farthest foot target needs (at most `max_drop_m`), no faster
//!    than `drop_rate_m_s` (lowered at once, the stance foot leaves the floor and the body hops).
//! 7. **Return.** The reference's feet are not moved, so after a step the joint RMS against
//!    the mocap stays up until the feet are back where the reference has them from each other.
//!    Once the body is quiet on its held feet (the capture point inside the soles for
//!    `return_after_s`, the COM slower than `return_speed_m_s`) and the feet are more than
//!    `return_tolerance_m` off that placement, the less loaded foot takes a return step: the
//!    desired COM (the balance term's, [`Stepper::weight_over`]) goes from the COM to the
//!    centre of the other sole over `SHIFT_RAMP_S`, the desired pelvis with it; the foot lifts
//!    once it carries less than `lift_share` of the load with the COM and the capture point
//!    inside the stance sole and the capture point within `lift_within_m` of its centre, and
//!    swings over `return_swing_s` to its place beside the other foot, as the reference has it
//!    (turned with the planted feet), the landing fixed. After the landing the desired COM
//!    eases back to the mocap's over `SHIFT_RAMP_S`. With the feet in place and the body
//!    quiet, the stepper lets go, and the offsets ease back to the mocap's targets at
//!    `RELEASE_RATE`. A shift that has not let the foot lift within `shift_s` is given up
//!    (eased back the same way) and tried again once the body is quiet, `MAX_RETURN_TRIES`
//!    times before the next capture step. A return step is tried only when the weight has
//!    at most `max_shift_across_m` to go across the pelvis's facing direction and
//!    `max_shift_along_m` along it: a sole is long and narrow, and the capture point, which
//!    runs ahead of the COM while the weight moves, stays on it further along than across.
//!    Longer shifts (the COM half-way across a wide stance, or from one foot to the other of
//!    a long stagger) tipped the body off its stance foot more often than they brought the
//!    feet back, so such a stance stays where the steps put it (`BENCHMARKS.md`). The
//!    tolerance is wide (8 cm) on purpose: feet the capture steps left that near the mocap's
//!    placement are let go where they stand, and the legs' joints come back to the mocap's
//!    with them; and the placement a return step is sent to moves on while the weight shifts
//!    and the foot swings (the mocap's feet skate, the idle clip's 3 cm over its loop, and the
//!    planted feet's turn that the placement follows changes once the landed foot counts in
//!    it), by 5 cm after a 290 N push, which a tight tolerance would chase with a second
//!    return step. A push during the shift ends it (the capture point leaves the soles), and
//!    a capture step may follow; none starts during a return step's swing.
//! 8. **Closing steps** (`close_steps`). A push from behind steps a foot forward, and the
//!    capture point then lies between the feet, far apart front to back: too long a weight
//!    shift for a return step, so the feet stayed 0.4 m apart and the legs off the mocap. A
//!    recovery whose first capture step goes forward, more than across, is closed up at once
//!    instead, in the body's own momentum (a "step and close"): the first step lands as in
//!    point 3 along the facing direction but, across, with the predicted capture point
//!    `close_width_m` beyond its sole's centre toward the stance foot ([`closing_landing`];
//!    at least `close_min_width_m` from it), so the weight goes onto the landed foot and the
//!    other one is light. Within `close_within_s` of the landing, once the other foot carries
//!    at most `close_share` of the load, it lifts, whether the capture point is inside the
//!    soles or not, and lands beside the first as the reference has the feet (turned with the
//!    planted feet) when the predicted capture point lies `close_margin_m` inside the two
//!    soles there, or as a capture step otherwise. The feet are then within the return
//!    tolerance, and the stepper lets go once the capture point has been inside the soles
//!    for `close_release_s`, without waiting for the body to be quiet: held, the legs stay
//!    1–2.3° off the mocap's joints while the COM slows from 0.2 to 0.1 m/s (0.3 s from
//!    behind at 200 N), and the balance holds the feet's placement. Backward steps are not
//!    closed: closed up at once, a 200 N push from the front fell (`BENCHMARKS.md`). With
//!    closing steps, a step forward (its planned landing ahead of its start more than
//!    across) follows its plan through a low-pass of time constant `forward_smoothing_s`
//!    rather than at once, and no faster than `forward_speed_m_s`: the capture point less the
//!    swing leg jumps when the stance foot slips, and the target with it. 200 N from behind
//!    has the joints back 0.92 s after the push (never within the 6 s run with the target
//!    followed at once; 1.09 s held until the body is quiet, with the swing 5 cm high);
//!    without the bound on its speed, 275 N from behind fell at three of eight instants.
//!    With their landings smoothed this way, the steps back and to the side caught fewer
//!    pushes (a step back plans from a smoothed capture point instead, point 3), and so did
//!    steps forward without the closing step (`BENCHMARKS.md`).
//!
//! Per leg, the offsets are a few iterations of a damped least-squares solve of the foot's
//! position (its orientation kept as the reference pose's relative to the pelvis) on a scratch
//! copy of the reference pose. Nothing allocates after [`Stepper::new`].

use glam::{DQuat, DVec2, DVec3};
use sim_core::{BodyId, Transform, World};

use crate::Character;
use crate::com_shift::LegOffsets;
use crate::reactions::Curve;
use crate::support::{Support, ground_point, heading, wrap_angle};

/// Parameters of the stepping. The defaults are tuned on the idle character's push sweep
/// (`puppetry scenario sweep`; `BENCHMARKS.md`, "Capture steps" and the fifteenth session's
/// search), and the swing's `swing_s`, `land_after` and `cross_ahead_m` on the same pushes
/// at eight instants of the idle loop (`scripts/push_phases.py`; the twenty-second
/// session's search).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepParams {
    /// A step starts when the capture point is this far outside the soles, m.
    pub trigger_m: f64,
    /// ... for this long, s.
    pub window_s: f64,
    /// Within a recovery, after a capture step has landed, the next starts once the capture
    /// point is within this of the soles' edge, inside them, m (`-trigger_m` or less: the
    /// plain trigger).
    pub follow_margin_m: f64,
    /// ... while the foot that would step next carries at most this share of the feet's
    /// load (a loaded foot is not ready to step, and stepping it early left feet staggered).
    pub follow_share: f64,
    /// Swing duration, s.
    pub swing_s: f64,
    /// The foot reaches its landing at `1/lead` of the swing (≥ 1).
    pub lead: f64,
    /// Swing apex above the line from start to landing, m.
    pub height_m: f64,
    /// The sole lands this far beyond the predicted capture point, m.
    pub overshoot_m: f64,
    /// Longest step (sole centre), m.
    pub max_step_m: f64,
    /// Least distance across from the stance ankle to the landing sole's centre, m.
    pub min_width_m: f64,
    /// A crossing step lands at least this far ahead of the stance foot, m; a capture point
    /// further behind than this gets no crossing step.
    pub cross_ahead_m: f64,
    /// A touchdown ends the swing after this share of it.
    pub land_after: f64,
    /// After the swing's time, how long the foot keeps reaching down for the floor, s.
    pub reach_s: f64,
    /// ... and how far down, m.
    pub reach_m: f64,
    /// A foot whose origin is lower than this counts as on the ground, m.
    pub grounded_m: f64,
    /// Most the pelvis comes down for a foot's reach, m.
    pub max_drop_m: f64,
    /// How fast it comes down or back up, m/s.
    pub drop_rate_m_s: f64,
    /// Time constant of the pelvis's way to the middle of the feet, s.
    pub settle_s: f64,
    /// Most steps in one recovery: after them the stepper takes no more until the capture
    /// point has stayed inside the soles for `settle_after_s` (a body that has not been caught
    /// by then is falling, and more steps only fling it).
    pub max_steps: usize,
    /// See `max_steps`, s.
    pub settle_after_s: f64,
    /// Damping of the least-squares solves.
    pub damping: f64,
    /// Iterations of the solve per step.
    pub iterations: usize,
    /// Return steps: once a recovery is caught and the body is quiet, a foot steps back to
    /// where the reference's feet stand from each other, and the legs' targets then ease back
    /// to the mocap's (off: the feet stay where the capture steps put them).
    pub return_steps: bool,
    /// Quiet: the capture point inside the soles this long, with no swing, s ...
    pub return_after_s: f64,
    /// ... and the COM slower than this across the ground, m/s.
    pub return_speed_m_s: f64,
    /// Feet within this of the reference's placement from each other need no return step (the
    /// stepper lets go, and the legs' joints come back to the mocap's with the feet where they
    /// stand), m.
    pub return_tolerance_m: f64,
    /// Before a return step the COM moves over the sole of the foot that stays; no return
    /// step when that is farther than this across the facing direction, m ...
    pub max_shift_across_m: f64,
    /// ... or than this along it, m.
    pub max_shift_along_m: f64,
    /// A return step's swing, s.
    pub return_swing_s: f64,
    /// The other foot lifts once it carries less than this share of the feet's load, with the
    /// COM and the capture point inside the stance sole ...
    pub lift_share: f64,
    /// ... and the capture point within this of the sole's centre, m.
    pub lift_within_m: f64,
    /// A shift that has not let the foot lift after this long is given up (and tried again
    /// once the body is quiet again), s.
    pub shift_s: f64,
    /// Closing steps (see the module's point 8): after a first capture step forward, the other
    /// foot steps at once to its place beside the landed one (off: it waits for the body to be
    /// quiet and a return step).
    pub close_steps: bool,
    /// The first capture step of a closing recovery lands so the predicted capture point lies
    /// this far from its sole's centre across the facing direction, toward the stance foot,
    /// m ...
    pub close_width_m: f64,
    /// ... and at least this far across from the stance foot, m.
    pub close_min_width_m: f64,
    /// The closing step lifts once the closing foot carries at most this share of the load ...
    pub close_share: f64,
    /// ... within this of the landing, or not at all, s.
    pub close_within_s: f64,
    /// The closing step lands beside the other foot as the mocap has them when the predicted
    /// capture point lies at least this far inside the two soles there, m (otherwise it lands
    /// as a capture step).
    pub close_margin_m: f64,
    /// With closing steps, the time constant of the low-pass through which a step forward's
    /// landing follows its plan (see the module's point 8), s; 0 for none.
    pub forward_smoothing_s: f64,
    /// ... and no faster than this (with the low-pass), m/s.
    pub forward_speed_m_s: f64,
    /// After a closing step, the stepper lets go once the capture point has been inside the
    /// soles this long, whether the body is quiet or not, s.
    pub close_release_s: f64,
    /// Time constant of the low-pass through which a step back reads the capture point it
    /// plans its landing from, restarted at each lift (see the module's point 3), s; 0 for
    /// none.
    pub capture_smoothing_s: f64,
}

impl Default for StepParams {
    fn default() -> StepParams {
        StepParams {
            trigger_m: 0.0,
            window_s: 0.02,
            follow_margin_m: 0.02,
            follow_share: 0.1,
            swing_s: 0.21,
            lead: 1.15,
            height_m: 0.045,
            overshoot_m: 0.04,
            max_step_m: 0.55,
            min_width_m: 0.15,
            cross_ahead_m: 0.097,
            land_after: 0.729,
            reach_s: 0.08,
            reach_m: 0.05,
            grounded_m: 0.09,
            max_drop_m: 0.17,
            drop_rate_m_s: 0.3,
            settle_s: 0.3,
            max_steps: 6,
            settle_after_s: 1.0,
            damping: 0.05,
            iterations: 3,
            return_steps: true,
            return_after_s: 0.3,
            return_speed_m_s: 0.1,
            return_tolerance_m: 0.08,
            max_shift_across_m: 0.08,
            max_shift_along_m: 0.12,
            return_swing_s: 0.4,
            lift_share: 0.15,
            lift_within_m: 0.02,
            shift_s: 1.2,
            close_steps: true,
            close_width_m: 0.05,
            close_min_width_m: 0.10,
            close_share: 0.5,
            close_within_s: 0.3,
            close_margin_m: 0.02,
            forward_smoothing_s: 0.06,
            forward_speed_m_s: 1.5,
            close_release_s: 0.1,
            capture_smoothing_s: 0.06,
        }
    }
}

/// What one update reads: the sim, the reference pose of the same instant, the feet's
/// support of the last step, the parameters, the feet and root, the time and step, s.
struct Moment<'a> {
    world: &'a World,
    reference: &'a World,
    support: &'a Support,
    params: &'a StepParams,
    feet: [BodyId; 2],
    root: BodyId,
    t: f64,
    dt: f64,
}

/// The capture point on the ground, the COM velocity it comes from and `ω`.
struct Capture {
    xi: DVec2,
    v: DVec3,
    w0: f64,
}

/// A swing in progress.
#[derive(Clone, Copy, Debug)]
struct Swing {
    side: usize,
    /// The sole's centre from the foot's origin, on the ground, m.
    centre_off: DVec2,
    /// Foot origin at lift-off and at the planned landing, world, m.
    start: DVec3,
    target: DVec3,
    t0: f64,
    /// The swing's duration, s.
    duration: f64,
    /// A return step: its landing is fixed, not planned again from the capture point.
    fixed: bool,
    /// A closing step: it lands beside the other foot where that still catches the body.
    closing: bool,
}

/// A return step about to start: the weight moves over the foot that stays.
#[derive(Clone, Copy, Debug)]
struct Gather {
    /// The foot that will step.
    side: usize,
    /// The foot origin's landing, world, m.
    target: DVec3,
}

/// The stepper's state and scratch space (sized once; [`Stepper::update`] allocates nothing).
#[derive(Clone, Debug)]
pub struct Stepper {
    swing: Option<Swing>,
    gather: Option<Gather>,
    /// Since when a closing step is due (the first capture step forward landed), s.
    close_due: Option<f64>,
    /// Whether the last capture step was a closing step.
    closed: bool,
    /// The COM of this update on the ground, m.
    com: DVec2,
    /// See [`Stepper::weight_over`].
    weight: Option<(DVec2, f64)>,
    /// Since when, s, and from which share the weight goes back to the mocap's desired COM
    /// (after a return step's landing, a shift given up, or one a capture step took over).
    landed: Option<(f64, f64)>,
    /// The return step's weight shift under way: the desired COM from where the COM was to
    /// the stance sole's centre, from a time on, m and s.
    shift: (DVec2, DVec2, f64),
    /// Per foot (left, right): where the foot is held (world foot origin), once a step began.
    placed: [Option<DVec3>; 2],
    /// Capture steps begun since the stepper was made, and in this recovery; return steps.
    steps: usize,
    returns: usize,
    closings: usize,
    /// Return steps and shifts tried since the last capture step.
    tries: usize,
    bout: usize,
    outside_s: f64,
    inside_s: f64,
    last_side: Option<usize>,
    /// How far the pelvis is lowered, m.
    drop: f64,
    /// The capture point through the swing's low-pass (`capture_smoothing_s`), m.
    swing_xi: Option<DVec2>,
    /// The desired pelvis on the ground with both feet down, m.
    pelvis: Option<DVec2>,
    /// The planted feet's mean turn from the reference's, rad.
    turn: f64,
    /// From when the settling time counts: a run's start, or the first update after a
    /// reset, s.
    since: Option<f64>,
    legs: LegOffsets<6>,
    previous: Vec<f64>,
    velocity: Vec<f64>,
    chains: [Vec<usize>; 2],
    corners: [Option<[DVec3; 4]>; 2],
    thighs: [Option<BodyId>; 2],
    scratch: World,
    q: Vec<f64>,
    points: Vec<DVec2>,
    hull: Vec<DVec2>,
}

impl Stepper {
    /// A stepper for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> Stepper {
        let nv = world.model().nv();
        let side_of = [crate::anatomy::Side::Left, crate::anatomy::Side::Right];
        Stepper {
            swing: None,
            gather: None,
            close_due: None,
            closed: false,
            com: DVec2::ZERO,
            weight: None,
            landed: None,
            shift: (DVec2::ZERO, DVec2::ZERO, 0.0),
            placed: [None; 2],
            steps: 0,
            returns: 0,
            closings: 0,
            tries: 0,
            bout: 0,
            outside_s: 0.0,
            inside_s: 0.0,
            last_side: None,
            drop: 0.0,
            swing_xi: None,
            pelvis: None,
            turn: 0.0,
            // A run starts at 0 s; a stepper switched on later need not wait.
            since: Some(0.0),
            legs: LegOffsets::new(world, character),
            previous: vec![0.0; nv],
            velocity: vec![0.0; nv],
            chains: character.leg_chains(),
            corners: crate::support::foot_bodies(character).map(|f| {
                f.and_then(|b| crate::support::sole_corners(world.model(), character.body_id(b)))
            }),
            thighs: side_of.map(|side| {
                character
                    .body_with_part(crate::anatomy::Part::Thigh(side))
                    .map(|b| character.body_id(b))
            }),
            scratch: world.clone(),
            q: Vec::with_capacity(world.model().nq()),
            points: Vec::with_capacity(SOLE_POINTS),
            hull: Vec::with_capacity(2 * SOLE_POINTS + 1),
        }
    }

    /// Joint target offsets of this step (`nv`, velocity coordinates; legs only).
    pub fn offset(&self) -> &[f64] {
        self.legs.offset()
    }

    /// Rate of change of [`Stepper::offset`] (`nv`), rad/s: the servos' velocity targets.
    pub fn offset_velocity(&self) -> &[f64] {
        &self.velocity
    }

    /// Where the COM should be around a return step, on the ground `(x, z)`, and how much of
    /// the way from the mocap's desired COM toward it (0–1): on its way from where the COM
    /// was to the stance sole's centre before the lift and through the swing (share 1), then
    /// the share easing to 0 after the landing, or after a shift given up or taken over by a
    /// capture step. `None` otherwise.
    pub fn weight_over(&self) -> Option<(DVec2, f64)> {
        self.weight
    }

    /// Whether foot `side` (0 left, 1 right) swings.
    pub fn swinging(&self, side: usize) -> bool {
        self.swing.is_some_and(|s| s.side == side)
    }

    /// Capture steps begun since the stepper was made ([`Stepper::reset`], which a run's
    /// health reset and get-up call, keeps the count).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Closing steps begun since the stepper was made (counted in [`Stepper::steps`] too; kept
    /// by [`Stepper::reset`]).
    pub fn closing_steps(&self) -> usize {
        self.closings
    }

    /// Return steps begun since the stepper was made (kept by [`Stepper::reset`] too).
    pub fn return_steps(&self) -> usize {
        self.returns
    }

    /// Whether the stepper holds the feet (a step has begun since the last reset and the
    /// stepper has not let go since: a return step put the feet back, or [`Stepper::release`]).
    pub fn active(&self) -> bool {
        self.swing.is_some() || self.placed.iter().any(Option::is_some)
    }

    /// Back to standing on the reference's targets: no swing, no held feet, no offsets.
    pub fn reset(&mut self) {
        self.let_go();
        self.since = None;
        self.previous.fill(0.0);
        self.velocity.fill(0.0);
        self.legs.clear();
    }

    /// Lets go: no swing and nothing held any more, and the offsets ease back to zero at
    /// `RELEASE_RATE` (dropped at once, the stiff legs would snap back to the mocap's
    /// targets and kick the body: a 300 N push from the front then blew up). Returns whether
    /// any offset is left.
    pub fn release(&mut self, dt: f64) -> bool {
        self.let_go();
        let dt = dt.max(1e-6);
        let most = RELEASE_RATE * dt;
        let mut left = false;
        let off = self.legs.offset_mut();
        for ((v, p), o) in self.velocity.iter_mut().zip(&mut self.previous).zip(off) {
            *o = *p - p.clamp(-most, most);
            *v = (*o - *p) / dt;
            *p = *o;
            left |= *o != 0.0;
        }
        left
    }

    /// No swing, no held feet, no recovery under way (the offsets left as they are).
    fn let_go(&mut self) {
        self.swing = None;
        self.gather = None;
        self.close_due = None;
        self.closed = false;
        self.weight = None;
        self.landed = None;
        self.tries = 0;
        self.placed = [None; 2];
        self.bout = 0;
        self.outside_s = 0.0;
        self.inside_s = 0.0;
        self.last_side = None;
        self.drop = 0.0;
        self.swing_xi = None;
        self.pelvis = None;
        self.turn = 0.0;
    }

    /// This step's offsets, from the sim `world`, the `reference` pose of the same instant,
    /// the feet's `support` of the last step, the time `t` and step `dt`, s; `planted` says
    /// which reference feet stand, and a step starts only while both do.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        world: &World,
        reference: &World,
        character: &Character,
        support: &Support,
        params: &StepParams,
        t: f64,
        dt: f64,
        planted: [bool; 2],
    ) {
        self.legs.clear();
        // A clone copies lengths, not capacities: make sure the scratch never grows mid-run.
        room(&mut self.q, world.model().nq());
        room(&mut self.points, SOLE_POINTS);
        room(&mut self.hull, 2 * SOLE_POINTS + 1);
        if let (Some(lf), Some(rf)) = (support.feet[0], support.feet[1]) {
            let now = Moment {
                world,
                reference,
                support,
                params,
                feet: [lf, rf],
                root: character.body_id(0),
                t,
                dt,
            };
            let (com, v) = self.com_and_velocity(world, character);
            // The whole body's, which the balance term's desired COM is compared with.
            self.com = if self.swing.is_some() {
                ground_point(character.bodies().com(world))
            } else {
                ground_point(com)
            };
            let w0 = (world.model().gravity.length() / com.y.max(0.05)).sqrt();
            let capture = Capture {
                xi: ground_point(com + v / w0),
                v,
                w0,
            };
            self.turn = self.planted_turn(&now);
            self.finish_swing(&now);
            self.maybe_step(&now, &capture, planted);
            self.maybe_return(&now, &capture, planted);
            self.replan(&now, &capture);
            self.solve(&now);
        }
        // The targets move no faster than `MAX_OFFSET_RATE` (a solve that jumps, a foot held
        // out of reach, would otherwise kick the body off the floor), and their rate is the
        // servos' velocity target. With nothing held any more (a return step put the feet
        // back), the offsets ease out at `RELEASE_RATE`.
        let dt = dt.max(1e-6);
        let most = if self.active() {
            MAX_OFFSET_RATE
        } else {
            RELEASE_RATE
        } * dt;
        let off = self.legs.offset_mut();
        for ((v, p), o) in self.velocity.iter_mut().zip(&mut self.previous).zip(off) {
            // A solve gone non-finite (degenerate parameters) holds the last offsets.
            *o = if o.is_finite() {
                *p + (*o - *p).clamp(-most, most)
            } else {
                *p
            };
            *v = (*o - *p) / dt;
            *p = *o;
        }
    }

    /// Ends a swing whose time and reach are up, or that touched down late enough.
    fn finish_swing(&mut self, now: &Moment) {
        let (Some(s), p) = (self.swing, now.params) else {
            return;
        };
        let swing_s = s.duration.max(MIN_SWING_S);
        let u = (now.t - s.t0) / swing_s;
        let touched = u > p.land_after && now.support.stance[s.side];
        if touched || u >= 1.0 + p.reach_s.max(0.0) / swing_s {
            let mut at = now.world.world_from_body(now.feet[s.side]).translation;
            at.y = s.target.y;
            self.placed[s.side] = Some(at);
            self.swing = None;
            self.outside_s = 0.0;
            if s.fixed {
                // A quiet body's step: a capture step after it starts a recovery afresh.
                self.landed = Some((now.t, self.weight.map_or(0.0, |w| w.1)));
            } else {
                self.closed = s.closing;
                self.last_side = Some(s.side);
                // The first step of a recovery, forward: the other foot closes up at once.
                let left = left_axis(now.reference, now.root);
                if now.params.close_steps
                    && self.bout == 1
                    && forward(ground_point(at - s.start), left)
                {
                    self.close_due = Some(now.t);
                }
            }
        }
    }

    /// The trigger: the capture point against the whole soles of the feet on the ground; a
    /// step starts when it has been outside long enough.
    fn maybe_step(&mut self, now: &Moment, capture: &Capture, planted: [bool; 2]) {
        let (world, params, feet) = (now.world, now.params, now.feet);
        self.points.clear();
        for side in 0..2 {
            let on_ground = now.support.stance[side]
                || self.placed[side].is_some()
                || world.world_from_body(feet[side]).translation.y < params.grounded_m;
            if !self.swinging(side) && on_ground {
                self.push_sole(world, feet[side], side);
            }
        }
        crate::support::convex_hull(&mut self.points, &mut self.hull);
        let d = crate::support::signed_distance(&self.hull, capture.xi);
        // After a capture step of this recovery, the next one goes before the capture point
        // has left the soles.
        let f = now.support.foot_force;
        let follows = self.last_side.is_some_and(|last| {
            self.bout >= 1 && f[1 - last] <= params.follow_share * (f[0] + f[1])
        });
        let edge = if follows {
            params.follow_margin_m.max(-params.trigger_m)
        } else {
            -params.trigger_m
        };
        let outside = d.is_finite() && d < edge;
        let since = *self.since.get_or_insert(now.t);
        self.outside_s = if outside && now.t - since > SETTLE_S {
            self.outside_s + now.dt
        } else {
            0.0
        };
        self.inside_s = if outside || self.swing.is_some() {
            0.0
        } else {
            self.inside_s + now.dt
        };
        if self.inside_s >= params.settle_after_s {
            // Caught: the next push starts afresh, with the less loaded foot.
            self.bout = 0;
            self.last_side = None;
        }
        // A closing step is due: the foot that did not step lifts once it is light, whether
        // the capture point is outside the soles or not.
        let closing = match (self.close_due, self.last_side) {
            (Some(t0), Some(last)) if self.swing.is_none() => {
                let f = now.support.foot_force;
                let light = f[1 - last] <= params.close_share * (f[0] + f[1]);
                if now.t - t0 > params.close_within_s {
                    self.close_due = None;
                }
                light && now.support.stance[last] && self.close_due.is_some()
            }
            _ => false,
        };
        if self.swing.is_some()
            || self.bout >= params.max_steps
            || !(planted[0] && planted[1])
            || (self.outside_s < params.window_s && !closing)
        {
            return;
        }
        self.close_due = None;
        let side = self
            .last_side
            .map_or_else(|| less_loaded(now.support), |last| 1 - last);
        let other = 1 - side;
        // Nothing to stand on while this foot would swing: no step.
        if !now.support.stance[other] {
            return;
        }
        // The stance foot is held where it stands, on the reference's floor.
        self.placed[other].get_or_insert_with(|| {
            let mut at = world.world_from_body(feet[other]).translation;
            at.y = now.reference.world_from_body(feet[other]).translation.y;
            at
        });
        // Planned at once, on the reference's floor, and again through the swing.
        let mut target = world.world_from_body(feet[side]).translation;
        target.y = now.reference.world_from_body(feet[side]).translation.y;
        self.lift(now, side, target, params.swing_s, false);
        if let Some(s) = self.swing.as_mut() {
            s.closing = closing;
        }
        self.steps += 1;
        self.closings += usize::from(closing);
        self.bout += 1;
        // A new push, not a shift's own undoing: the return steps may try again.
        if self.weight.is_none() {
            self.tries = 0;
        }
    }

    /// Return steps (see the module's point 7): once the body is quiet on held feet, the less
    /// loaded foot steps to where the reference has it from the other foot (turned with the
    /// planted feet), after the weight has moved over the other foot; with the feet back in
    /// place, everything is let go and the offsets ease out.
    fn maybe_return(&mut self, now: &Moment, capture: &Capture, planted: [bool; 2]) {
        let params = now.params;
        // After a return step's landing, the desired COM goes back to the mocap's.
        if let Some((t, at)) = self.landed {
            let u = (now.t - t) / SHIFT_RAMP_S;
            match self.weight.as_mut() {
                Some(w) if u < 1.0 => w.1 = at * (1.0 - Curve::Smoothstep.at(u)),
                _ => {
                    self.weight = None;
                    self.landed = None;
                }
            }
        }
        // A weight shift given up, or taken over by a capture step: the desired COM eases
        // back to the mocap's.
        let cancel = |me: &mut Stepper, t: f64| {
            me.gather = None;
            if me.landed.is_none() {
                me.landed = me.weight.map(|w| (t, w.1));
            }
        };
        if let Some(s) = self.swing {
            if !s.fixed {
                cancel(self, now.t);
            } else if self.landed.is_none() {
                // A return step's swing keeps the weight going over the stance foot.
                self.weight = Some(self.shift_weight(now.t));
            }
            return;
        }
        let (Some(held0), Some(held1)) = (self.placed[0], self.placed[1]) else {
            cancel(self, now.t);
            return;
        };
        if !(params.return_steps && planted[0] && planted[1]) || self.inside_s == 0.0 {
            cancel(self, now.t);
            return;
        }
        let speed = DVec2::new(capture.v.x, capture.v.z).length();
        let quiet = self.inside_s >= params.return_after_s && speed < params.return_speed_m_s;
        let (held, turn) = ([held0, held1], self.turn);
        // Where foot `side` should be, the other staying.
        let wanted = |side: usize| beside(now, turn, side, held[1 - side]);
        let error = ground_point(wanted(1)) - ground_point(held[1]);
        if error.length() < params.return_tolerance_m {
            if self.gather.is_some() {
                cancel(self, now.t);
            } else if (quiet || (self.closed && self.inside_s >= params.close_release_s))
                && self.landed.is_none()
            {
                self.let_go();
            }
            return;
        }
        let com = self.com;
        if let Some(g) = self.gather {
            self.weight = Some(self.shift_weight(now.t));
            let share = now.support.foot_force[g.side]
                / (now.support.foot_force[0] + now.support.foot_force[1]).max(1e-9);
            // Over the other sole: the COM and the capture point inside it by a margin, the
            // capture point near where the shift goes.
            self.sole_hull(now.world, now.feet[1 - g.side], 1 - g.side);
            let over = crate::support::signed_distance(&self.hull, com) >= LIFT_MARGIN_M
                && crate::support::signed_distance(&self.hull, capture.xi) >= LIFT_MARGIN_M
                && capture.xi.distance(self.shift.1) <= params.lift_within_m;
            if share < params.lift_share && over {
                self.lift(now, g.side, g.target, params.return_swing_s, true);
                self.gather = None;
                self.returns += 1;
            } else if now.t - self.shift.2 >= params.shift_s {
                // The weight did not move: try again once quiet again.
                cancel(self, now.t);
                self.inside_s = 0.0;
            }
            return;
        }
        if !quiet || self.landed.is_some() || self.tries >= MAX_RETURN_TRIES {
            return;
        }
        // The less loaded foot steps (the other already carries the body).
        let side = less_loaded(now.support);
        let stays = 1 - side;
        let over = self
            .sole_centre(now.world, now.feet[stays], stays)
            .map_or(ground_point(held[stays]), ground_point);
        let left = left_axis(now.world, now.root);
        if !shift_fits(over - com, DVec2::new(left.x, left.z), params) {
            return;
        }
        self.shift = (com, over, now.t);
        self.weight = Some(self.shift_weight(now.t));
        self.tries += 1;
        // The body was quiet: a capture step from here on starts a recovery afresh.
        self.bout = 0;
        self.last_side = None;
        self.gather = Some(Gather {
            side,
            target: wanted(side),
        });
    }

    /// Lifts foot `side` into a swing of `duration` toward `target` (its origin, world);
    /// `fixed`: a return step's, not planned again.
    fn lift(&mut self, now: &Moment, side: usize, target: DVec3, duration: f64, fixed: bool) {
        let start = now.world.world_from_body(now.feet[side]).translation;
        let centre = self
            .sole_centre(now.world, now.feet[side], side)
            .unwrap_or(start);
        self.swing = Some(Swing {
            side,
            centre_off: ground_point(centre) - ground_point(start),
            start,
            target,
            t0: now.t,
            duration,
            fixed,
            closing: false,
        });
        self.swing_xi = None;
        self.placed[side] = None;
    }

    /// The return step's desired COM at `t` (see [`Stepper::weight_over`]): on its way from
    /// where the COM was to over the stance sole, with the whole share (it starts at the COM,
    /// so the balance term sees no jump in the error).
    fn shift_weight(&self, t: f64) -> (DVec2, f64) {
        let (from, over, t0) = self.shift;
        let u = Curve::Smoothstep.at(((t - t0) / SHIFT_RAMP_S).clamp(0.0, 1.0));
        (from + (over - from) * u, 1.0)
    }

    /// The convex hull of foot `side`'s sole corners on the ground, into `hull`.
    fn sole_hull(&mut self, world: &World, foot: BodyId, side: usize) {
        self.points.clear();
        self.push_sole(world, foot, side);
        crate::support::convex_hull(&mut self.points, &mut self.hull);
    }

    /// Plans the swing's landing from the capture point of now.
    fn replan(&mut self, now: &Moment, capture: &Capture) {
        let Some(mut swing) = self.swing.filter(|s| !s.fixed) else {
            return;
        };
        let other = 1 - swing.side;
        let stance_at = self.placed[other]
            .unwrap_or_else(|| now.world.world_from_body(now.feet[other]).translation);
        let want = self.landing(now, &swing, stance_at, capture);
        // With closing steps, a step forward follows its plan through a low-pass (after the
        // plan at the lift).
        let (tau, close) = (now.params.forward_smoothing_s, now.params.close_steps);
        let from = ground_point(swing.start) + swing.centre_off;
        let smooth = close && tau > 0.0 && now.t - swing.t0 > 0.5 * now.dt;
        let want = if smooth && forward(want - from, left_axis(now.reference, now.root)) {
            let planned = ground_point(swing.target) + swing.centre_off;
            let most = now.params.forward_speed_m_s.max(0.0) * now.dt;
            planned + ((want - planned) * (now.dt / tau).min(1.0)).clamp_length_max(most)
        } else {
            want
        };
        swing.target = step_to(&swing, want, now.params.max_step_m);
        self.swing = Some(swing);
    }

    /// The legs' offsets toward the swing foot's point and the held feet.
    fn solve(&mut self, now: &Moment) {
        let (world, reference, params, feet) = (now.world, now.reference, now.params, now.feet);
        let x_ref = reference.world_from_body(now.root);
        let mut wants = [None; 2];
        for (side, want) in wants.iter_mut().enumerate() {
            *want = match self.swing {
                Some(s) if s.side == side => Some(swing_point(&s, now.t, params)),
                _ => self.placed[side],
            };
        }
        if wants.iter().all(Option::is_none) {
            return;
        }
        let x_des = self.desired_pelvis(now, &wants, x_ref);
        // Into the reference pose's frame: the swing foot from the pelvis as it is, the
        // stance feet from the desired one.
        let from_desired = x_ref * x_des.inverse();
        let from_actual = x_ref * world.world_from_body(now.root).inverse();
        for (side, w) in wants.iter_mut().enumerate() {
            let map = if self.swinging(side) {
                from_actual
            } else {
                from_desired
            };
            *w = w.map(|p| map.transform_point(p));
        }
        let model = world.model();
        self.q.clear();
        self.q.extend_from_slice(&reference.state().q);
        // Same model, same length: cannot fail.
        let _ = self.scratch.set_q_at_rest(&self.q);
        for _ in 0..params.iterations {
            for (side, want) in wants.iter().enumerate() {
                let Some(want) = *want else { continue };
                let foot = feet[side];
                let here = self.scratch.world_from_body(foot).translation;
                let e = want - here;
                self.legs.add(
                    &self.scratch,
                    (foot, here),
                    |w, p| [w.x, w.y, w.z, p.x, p.y, p.z],
                    [0.0, 0.0, 0.0, e.x, e.y, e.z],
                    params.damping,
                );
            }
            self.q.clear();
            self.q.extend_from_slice(&reference.state().q);
            sim_core::kinematics::integrate_positions(model, &mut self.q, self.legs.offset(), 1.0);
            let _ = self.scratch.set_q_at_rest(&self.q);
        }
    }

    /// The desired pelvis: lowered for the reach, upright as the reference, turned with the
    /// planted feet; on the ground where the sim's is while a foot swings, moving to the
    /// middle of the feet with both down, and around a return step to where it puts the COM
    /// on the step's desired COM.
    fn desired_pelvis(
        &mut self,
        now: &Moment,
        wants: &[Option<DVec3>; 2],
        x_ref: Transform,
    ) -> Transform {
        let (world, reference, params, [lf, rf]) = (now.world, now.reference, now.params, now.feet);
        let mut x_des: Transform = world.world_from_body(now.root);
        let drop = self.reach_drop(now, wants, x_ref);
        let rate = params.drop_rate_m_s.max(0.0) * now.dt;
        self.drop = drop.clamp(self.drop - rate, self.drop + rate);
        x_des.translation.y = x_ref.translation.y - self.drop;
        let here = ground_point(x_des.translation);
        // Before and through a return step, the foot that stays.
        let stays = match (self.gather, self.swing) {
            (Some(g), _) => Some(1 - g.side),
            (None, Some(s)) if s.fixed => Some(1 - s.side),
            _ => None,
        };
        if self.swing.is_some() && stays.is_none() {
            self.pelvis = None;
        } else {
            let mid = |w: &World| {
                0.5 * (ground_point(w.world_from_body(lf).translation)
                    + ground_point(w.world_from_body(rf).translation))
            };
            // Around a return step, where it puts the COM on its way over the stance sole.
            let goal = match (stays, self.weight) {
                (Some(_), Some((w, _))) => w + (here - self.com),
                _ => mid(world) + (ground_point(x_ref.translation) - mid(reference)),
            };
            let p = self.pelvis.get_or_insert(here);
            *p += (goal - *p) * (now.dt / params.settle_s.max(now.dt)).min(1.0);
        }
        let h = self.pelvis.unwrap_or(here);
        x_des.translation.x = h.x;
        x_des.translation.z = h.y;
        x_des.rotation = DQuat::from_rotation_y(self.turn) * x_ref.rotation;
        x_des
    }

    /// The COM and its velocity, less the swinging leg while one swings.
    fn com_and_velocity(&self, world: &World, character: &Character) -> (DVec3, DVec3) {
        let bodies = character.bodies();
        let Some(s) = self.swing else {
            return (bodies.com(world), bodies.com_velocity(world));
        };
        let chain = &self.chains[s.side];
        let (mut m, mut c, mut mv) = (0.0, DVec3::ZERO, DVec3::ZERO);
        for b in (0..character.body_count()).filter(|b| !chain.contains(b)) {
            let id = character.body_id(b);
            let body = world.model().body(id);
            let p = world.world_from_body(id).transform_point(body.com);
            m += body.mass;
            c += body.mass * p;
            mv += body.mass * world.point_velocity(id, p);
        }
        if m > 0.0 {
            (c / m, mv / m)
        } else {
            (bodies.com(world), bodies.com_velocity(world))
        }
    }

    /// The mean turn (about the vertical) of the held feet from the reference's, rad.
    fn planted_turn(&self, now: &Moment) -> f64 {
        let (world, reference, feet) = (now.world, now.reference, now.feet);
        let yaw = |w: &World, id: BodyId| heading(w.world_from_body(id).rotation * DVec3::Z);
        let (mut sum, mut n) = (0.0, 0.0);
        for (side, &f) in feet.iter().enumerate() {
            if !self.swinging(side) && self.placed[side].is_some() {
                sum += wrap_angle(yaw(world, f) - yaw(reference, f));
                n += 1.0;
            }
        }
        if n > 0.0 { sum / n } else { 0.0 }
    }

    /// Adds the sole corners of `foot` on the ground to `points`.
    fn push_sole(&mut self, world: &World, foot: BodyId, side: usize) {
        if let Some(c) = self.corners[side] {
            let x = world.world_from_body(foot);
            self.points
                .extend(c.iter().map(|&p| ground_point(x.transform_point(p))));
        }
    }

    fn sole_centre(&self, world: &World, foot: BodyId, side: usize) -> Option<DVec3> {
        let c = self.corners[side]?;
        let x = world.world_from_body(foot);
        Some(0.25 * c.iter().map(|&p| x.transform_point(p)).sum::<DVec3>())
    }

    /// Where the swing's sole should land, on the ground (see the module's point 3).
    fn landing(
        &mut self,
        now: &Moment,
        swing: &Swing,
        stance_at: DVec3,
        capture: &Capture,
    ) -> DVec2 {
        let params = now.params;
        // A step back plans from the capture point through the swing's low-pass (see the
        // module's point 3).
        let tau = params.capture_smoothing_s;
        let a = if tau > 0.0 {
            (now.dt / tau).min(1.0)
        } else {
            1.0
        };
        let smoothed = self
            .swing_xi
            .map_or(capture.xi, |f| f + (capture.xi - f) * a);
        self.swing_xi = Some(smoothed);
        let reference_left = left_axis(now.reference, now.root);
        let back = backward(capture.xi - ground_point(swing.start), reference_left);
        let xi = if back { smoothed } else { capture.xi };
        // A step back lands in the mocap's frame, not turned with the planted feet: those
        // turn with the swing (see the module's point 3).
        let left = if back {
            reference_left
        } else {
            DQuat::from_rotation_y(self.turn) * reference_left
        };
        let other = 1 - swing.side;
        self.sole_hull(now.world, now.feet[other], other);
        let p = crate::support::closest_point(&self.hull, xi).unwrap_or(xi);
        let u = DVec2::new(capture.v.x, capture.v.z).normalize_or_zero();
        let p = xi - u * (xi - p).dot(u).max(0.0);
        let remaining = (swing.duration - (now.t - swing.t0)).max(0.0);
        let xi_t = p + (xi - p) * (capture.w0 * remaining).exp();
        let stance = ground_point(stance_at);
        if swing.closing || self.bout >= 2 {
            // A closing step, or any later step of a recovery: beside the other foot as the
            // mocap has them (turned with the planted feet), if the capture point is inside
            // the two soles there (see the module's point 3).
            let home =
                ground_point(beside(now, self.turn, swing.side, stance_at)) + swing.centre_off;
            let centre = self
                .sole_centre(now.world, now.feet[swing.side], swing.side)
                .map_or(home, ground_point);
            self.points.clear();
            self.push_sole(now.world, now.feet[other], other);
            let n = self.points.len();
            self.push_sole(now.world, now.feet[swing.side], swing.side);
            for q in &mut self.points[n..] {
                *q += home - centre;
            }
            crate::support::convex_hull(&mut self.points, &mut self.hull);
            if crate::support::signed_distance(&self.hull, xi_t) >= params.close_margin_m {
                return home;
            }
        } else if params.close_steps
            && self.bout == 1
            && let Some(at) = closing_landing(xi_t, stance, swing.side, left, params)
        {
            return at;
        }
        landing_point(xi_t, stance, swing.side, left, params)
    }

    /// How far the pelvis must come down for every foot target to be within its leg's reach.
    fn reach_drop(&self, now: &Moment, wants: &[Option<DVec3>; 2], x_ref: Transform) -> f64 {
        let (world, reference, feet, params) = (now.world, now.reference, now.feet, now.params);
        let mut y = x_ref.translation.y;
        for side in 0..2 {
            let (Some(want), Some(thigh)) = (wants[side], self.thighs[side]) else {
                continue;
            };
            let hip_ref = reference.world_from_body(thigh).translation;
            let leg = hip_ref.distance(reference.world_from_body(feet[side]).translation);
            let hip = world.world_from_body(thigh).translation;
            let across = ground_point(hip).distance(ground_point(want));
            let up = (leg * leg - across * across).max(0.0).sqrt();
            y = y.min(want.y + up + (x_ref.translation.y - hip_ref.y));
        }
        (x_ref.translation.y - y).clamp(0.0, params.max_drop_m.max(0.0))
    }
}

/// No step in a run's first half second, or in the half second after a reset, while the
/// character settles onto the floor, s.
const SETTLE_S: f64 = 0.5;

/// The foot carrying less of the load (left on a tie).
fn less_loaded(support: &Support) -> usize {
    usize::from(support.foot_force[1] < support.foot_force[0])
}

/// Makes `v`'s capacity at least `n` (`Vec::reserve` counts from the length).
fn room<T>(v: &mut Vec<T>, n: usize) {
    v.reserve(n.saturating_sub(v.len()));
}

/// The corners of two soles; a convex hull of them builds up to twice as many points.
const SOLE_POINTS: usize = 8;

/// The desired COM moves over the foot that stays in this long, s (and comes back as fast
/// after the landing).
const SHIFT_RAMP_S: f64 = 0.4;

/// Shifts begun (each a try, whether it ends in a return step or not) before the stepper stops
/// trying, until it lets go or a capture step starts a new recovery (one that no shift led
/// to: a shift undone by a capture step counts).
const MAX_RETURN_TRIES: usize = 3;

/// Before a return step, the COM counts as over the foot that stays this far inside its sole,
/// m.
const LIFT_MARGIN_M: f64 = 0.01;

/// Shortest swing the stepper takes, whatever `swing_s` says, s.
const MIN_SWING_S: f64 = 0.05;

/// Bound on the rate of the offsets (and so of the velocity targets), rad/s.
const MAX_OFFSET_RATE: f64 = 20.0;

/// How fast the offsets go back to zero once nothing is held ([`Stepper::release`], or a
/// return step that put the feet back), rad/s.
const RELEASE_RATE: f64 = 3.0;

/// The foot origin's target for a sole landing at `want`: the step from the sole's start
/// limited to `max_step`, on the floor height the swing planned.
fn step_to(swing: &Swing, want: DVec2, max_step: f64) -> DVec3 {
    let from = ground_point(swing.start) + swing.centre_off;
    let delta = (want - from).clamp_length_max(max_step);
    DVec3::new(
        swing.start.x + delta.x,
        swing.target.y,
        swing.start.z + delta.y,
    )
}

/// The swing foot's target at `t`: a smoothstep to the landing reached at `1/lead` of the
/// swing, raised by a sine arch; then reaching down for the floor.
fn swing_point(s: &Swing, t: f64, params: &StepParams) -> DVec3 {
    let u = ((t - s.t0) / s.duration.max(MIN_SWING_S)).clamp(0.0, 1.0);
    let k = Curve::Smoothstep.at((u * params.lead.max(1.0)).min(1.0));
    let mut p = s.start + (s.target - s.start) * k;
    p.y += params.height_m * (std::f64::consts::PI * u).sin();
    let over = (t - s.t0) - s.duration;
    if over > 0.0 {
        p.y -= params.reach_m * (over / params.reach_s.max(1e-6)).min(1.0);
    }
    p
}

/// Where a sole should land so that the predicted capture point `xi_t` ends up inside the new
/// stance, on the ground: `overshoot_m` beyond it along the facing direction (from `left`,
/// the character's left) and, across, half-way between the feet (`min_width_m` apart at
/// least, from the stance ankle to the landing sole); a crossing step at least
/// `cross_ahead_m` ahead of the stance foot at `stance` where `xi_t` lies beyond it on the far
/// side from the swing foot (`side` 0 left, 1 right) and not more than `cross_ahead_m` behind
/// it (further behind, the foot lands on its own side).
pub fn landing_point(
    xi_t: DVec2,
    stance: DVec2,
    side: usize,
    left: DVec3,
    params: &StepParams,
) -> DVec2 {
    let (along, across) = along_across(xi_t - stance, left);
    let (fwd, left) = ground_axes(left);
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let (a, l) = if sign * across < 0.0 && along > -params.cross_ahead_m {
        (
            along.max(params.cross_ahead_m),
            across - sign * params.overshoot_m,
        )
    } else {
        let beyond = if along.abs() > NO_OVERSHOOT_M {
            along.signum() * params.overshoot_m
        } else {
            0.0
        };
        (
            along + beyond,
            sign * (2.0 * across).abs().max(params.min_width_m),
        )
    };
    stance + fwd * a + left * l
}

/// Where the first step of a closing recovery lands (see the module's point 8), or `None` when
/// the predicted capture point `xi_t` does not lie ahead of the stance foot at `stance` more
/// than across (the step is then planned by [`landing_point`]): along the facing direction
/// as there, and across, so that `xi_t` lies `close_width_m` from the landing sole's centre
/// toward the stance foot (the side the closing foot goes to), the sole at least
/// `close_min_width_m` from the stance foot.
pub fn closing_landing(
    xi_t: DVec2,
    stance: DVec2,
    side: usize,
    left: DVec3,
    params: &StepParams,
) -> Option<DVec2> {
    if !forward(xi_t - stance, left) {
        return None;
    }
    let (along, across) = along_across(xi_t - stance, left);
    let (fwd, left) = ground_axes(left);
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let beyond = if along > NO_OVERSHOOT_M {
        params.overshoot_m
    } else {
        0.0
    };
    let l = across + sign * params.close_width_m;
    // Crossing over (the capture point beyond the stance foot), ahead of it as in
    // `landing_point`; on its own side, not nearer across than `close_min_width_m`.
    let (a, l) = if sign * across < 0.0 {
        ((along + beyond).max(params.cross_ahead_m), l)
    } else {
        (
            along + beyond,
            sign * (sign * l).max(params.close_min_width_m),
        )
    };
    Some(stance + fwd * a + left * l)
}

/// The facing direction and the character's left on the ground, unit, from its left `left`
/// (the facing direction is left × up).
fn ground_axes(left: DVec3) -> (DVec2, DVec2) {
    let left = DVec2::new(left.x, left.z).normalize_or(DVec2::X);
    (DVec2::new(-left.y, left.x), left)
}

/// The ground vector `v` along the facing direction and across it (toward the left `left`).
fn along_across(v: DVec2, left: DVec3) -> (f64, f64) {
    let (fwd, left) = ground_axes(left);
    (v.dot(fwd), v.dot(left))
}

/// Whether the ground vector `v` goes forward (toward the facing direction, from the left
/// `left`) more than across.
fn forward(v: DVec2, left: DVec3) -> bool {
    let (along, across) = along_across(v, left);
    along > across.abs()
}

/// Whether the ground vector `v` goes backward (away from the facing direction, from the left
/// `left`) more than across.
fn backward(v: DVec2, left: DVec3) -> bool {
    forward(-v, left)
}

/// Where foot `side`'s origin goes beside the other foot's at `other_at` as the reference has
/// the feet, turned by `turn` (the planted feet's turn, rad), on the reference foot's height.
fn beside(now: &Moment, turn: f64, side: usize, other_at: DVec3) -> DVec3 {
    let r = |s: usize| now.reference.world_from_body(now.feet[s]).translation;
    let mut at = other_at + DQuat::from_rotation_y(turn) * (r(side) - r(1 - side));
    at.y = r(side).y;
    at
}

/// Capture points within this of the stance foot along the facing direction get no
/// overshoot that way, m.
const NO_OVERSHOOT_M: f64 = 0.03;

/// Whether a return step's weight `shift` (on the ground) is short enough: at most
/// `max_shift_across_m` along the unit `left` (across the facing direction) and
/// `max_shift_along_m` square to it (along the facing direction). A longer shift (the COM half-way across a wide stance) tipped the body
/// off the stance foot more often than it brought the feet back (`BENCHMARKS.md`); along the
/// facing direction the sole is longer, and the capture point that runs ahead of the COM stays
/// on it.
fn shift_fits(shift: DVec2, left: DVec2, params: &StepParams) -> bool {
    shift.dot(left).abs() <= params.max_shift_across_m
        && shift.perp_dot(left).abs() <= params.max_shift_along_m
}

/// The character's left on the ground, from its pelvis (the body plan's left is +x in the
/// pelvis frame).
fn left_axis(world: &World, root: BodyId) -> DVec3 {
    let l = world.world_from_body(root).rotation * DVec3::X;
    DVec3::new(l.x, 0.0, l.z).normalize_or(DVec3::X)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ACT_AT_S, Direction, Setup, idle_run, push, push_chest};

    fn setup(stepping: bool) -> Setup {
        Setup {
            stepping,
            ..Setup::default()
        }
    }

    #[test]
    fn capture_steps_catch_pushes_the_ankles_cannot_hold() {
        // Issue 6's 200 N × 0.2 s on the chest, on balance alone: from every side the feet
        // in place fall; with capture steps the character steps and stands, its trunk within
        // 30° of the mocap's, without the health check's help.
        for dir in Direction::ALL {
            let without = push(&setup(false), 200.0, 0.2, dir).expect("runs");
            assert!(without.fell, "{dir:?} without: {without:?}");
            let with = push(&setup(true), 200.0, 0.2, dir).expect("runs");
            eprintln!(
                "{dir:?}: {} steps, {} return steps, trunk {:.1}°, recovery {:?}, upper body {:?}",
                with.steps,
                with.return_steps,
                with.max_deflection_deg,
                with.recovery_s,
                with.upper_recovery_s
            );
            assert!(!with.fell && !with.non_finite, "{dir:?} with: {with:?}");
            assert_eq!(with.health_resets, 0, "{dir:?} with: {with:?}");
            assert!(
                with.steps >= 1 && with.max_deflection_deg < 30.0,
                "{dir:?}: {with:?}"
            );
            // The trunk, head and arms come back to the mocap before the run ends (0.79 s from
            // behind to 1.32 s from the left, when measured). From the front and the sides the
            // second step lands beside the first as the mocap has the feet (point 3): no
            // return step, the stepper lets go, and the joints are back 1.41 s (front), 2.00 s
            // (left) and 1.16 s (right) after the push (from the front never, before a step
            // back landed in the mocap's frame: the feet stayed too far apart for a return
            // step's shift). From behind the step forward is closed up at once (point 8), and
            // the joints are back 0.92 s after the push
            // (`a_closing_step_puts_the_feet_side_by_side_after_a_step_forward`).
            assert!(with.upper_recovery_s.is_some(), "{dir:?}: {with:?}");
            assert_eq!(with.return_steps, 0, "{dir:?}: {with:?}");
            match dir {
                Direction::Front | Direction::Left | Direction::Right => {
                    assert!(with.recovery_s.is_some_and(|s| s < 3.0), "{with:?}");
                }
                Direction::Back => {
                    assert_eq!(with.closing_steps, 1, "{with:?}");
                    assert!(with.recovery_s.is_some_and(|s| s <= 1.0), "{with:?}");
                }
            }
            if dir == Direction::Front {
                // Still standing at 10 s.
                let longer = Setup {
                    seconds: 10.0,
                    ..setup(true)
                };
                let r = push(&longer, 200.0, 0.2, dir).expect("runs");
                assert!(!r.fell && r.health_resets == 0, "{r:?}");
            }
        }
    }

    #[test]
    fn a_return_step_puts_the_feet_back_and_the_joints_come_back_to_the_mocap() {
        // 150 N from the left: one capture step. Without return steps the feet stay apart and
        // the joints never come back under 1.5× their pre-push RMS; with them, once the body is
        // quiet, a foot steps back beside the other and the joints come back (2.89 s after
        // the push, when measured), the trunk no further off than without.
        let off = Setup {
            return_steps: false,
            ..setup(true)
        };
        let without = push(&off, 150.0, 0.2, Direction::Left).expect("runs");
        assert!(!without.fell && without.steps >= 1, "{without:?}");
        assert_eq!(without.return_steps, 0, "{without:?}");
        assert_eq!(without.recovery_s, None, "{without:?}");
        let with = push(&setup(true), 150.0, 0.2, Direction::Left).expect("runs");
        assert!(!with.fell && with.health_resets == 0, "{with:?}");
        assert_eq!(with.steps, without.steps, "{with:?}");
        assert!(with.return_steps >= 1, "{with:?}");
        assert!(with.recovery_s.is_some(), "{with:?}");
        assert!(
            with.max_deflection_deg <= without.max_deflection_deg + 1e-9,
            "{with:?}"
        );
        // The same push on a run of its own: the stepper moves the desired COM for the return
        // step, then lets go of the feet, and its offsets are back to zero before 6 s.
        let (mut shifted, mut end) = (false, None);
        let fell = pushed_from(
            Direction::Left,
            StepParams::default(),
            &[(ACT_AT_S, 150.0)],
            6.0,
            |_, s| {
                shifted |= s.weight_over().is_some();
                let zero = s.offset().iter().all(|&x| x == 0.0);
                end = Some((s.return_steps(), s.active(), s.weight_over(), zero));
            },
        );
        assert!(!fell && shifted);
        let (returns, active, weight, zero) = end.expect("ran");
        assert!(
            returns >= 1 && !active && weight.is_none() && zero,
            "{end:?}"
        );
    }

    #[test]
    fn a_closing_step_puts_the_feet_side_by_side_after_a_step_forward() {
        // 200 N from behind: a capture step forward, then the other foot closes up beside it
        // at once, as the mocap has the feet, and the joints come back within issue 6's second
        // (0.92 s after the push, when measured). Without closing steps a second capture step
        // and, once the body is quiet, a return step put the feet back, and the joints come
        // back only 3.15 s after the push.
        let pushed = |close_steps: bool| {
            let mut run = tuned_run(|p| p.close_steps = close_steps);
            let report =
                crate::scenario::push_run(&mut run, (6.0, ACT_AT_S), 200.0, 0.2, Direction::Back);
            assert!(!report.fell, "close_steps {close_steps}: {report:?}");
            // How far the feet's distance on the ground is from the mocap's, m.
            let [l, r] = run.stance.support.feet.map(|f| f.expect("feet"));
            let apart = |w: &World| {
                ground_point(w.world_from_body(l).translation)
                    .distance(ground_point(w.world_from_body(r).translation))
            };
            ((apart(&run.world) - apart(run.ghost())).abs(), report)
        };
        let (error, with) = pushed(true);
        assert!(error < 0.03, "{error}");
        assert!(with.steps == 2 && with.closing_steps == 1, "{with:?}");
        assert!(with.recovery_s.is_some_and(|s| s <= 1.0), "{with:?}");
        let (_, without) = pushed(false);
        assert!(
            without.closing_steps == 0 && without.return_steps == 1,
            "{without:?}"
        );
        assert!(without.recovery_s.is_some_and(|s| s > 2.0), "{without:?}");
        // A push from the front steps back: no closing step (closed up at once, a step back
        // fell at 200 N, when tried).
        let front = push(&setup(true), 200.0, 0.2, Direction::Front).expect("runs");
        assert!(!front.fell && front.closing_steps == 0, "{front:?}");
    }

    #[test]
    fn a_closing_recovery_follows_its_plan_through_a_low_pass_and_lets_go_early() {
        // 200 N from behind, the same closing step each time. The step forward's target
        // followed at once, the capture point's jumps move it about, and the joints come back
        // later (not within the 6 s run, when measured) than through the 60 ms low-pass
        // (0.92 s). Held until the body is quiet rather than let go 0.1 s after the capture
        // point is inside the soles, the legs stay off the mocap longer (1.09 s with the swing
        // 5 cm high).
        let report = |forward_smoothing_s: f64, close_release_s: f64| {
            let mut run = tuned_run(|p| {
                p.forward_smoothing_s = forward_smoothing_s;
                p.close_release_s = close_release_s;
            });
            let r =
                crate::scenario::push_run(&mut run, (6.0, ACT_AT_S), 200.0, 0.2, Direction::Back);
            assert!(!r.fell && r.closing_steps == 1, "{r:?}");
            r.recovery_s.unwrap_or(f64::INFINITY)
        };
        let p = StepParams::default();
        let kept = report(p.forward_smoothing_s, p.close_release_s);
        let at_once = report(0.0, p.close_release_s);
        let held = report(p.forward_smoothing_s, f64::INFINITY);
        assert!(
            kept <= 1.0 && at_once > 1.2 && held > kept,
            "{kept} {at_once} {held}"
        );
    }

    #[test]
    fn the_first_step_of_a_closing_recovery_leaves_the_capture_point_toward_the_stance_foot() {
        let p = StepParams::default();
        let left = DVec3::X;
        // Stance: the left foot at the origin; the right foot steps. Left is +x, so the
        // facing direction is +z.
        let stance = DVec2::ZERO;
        // 0.3 m ahead, on the body's midline: the sole lands `overshoot_m` beyond it, and
        // `close_width_m` to its right, so the capture point lies toward the stance foot.
        let at = closing_landing(DVec2::new(-0.09, 0.3), stance, 1, left, &p).expect("ahead");
        assert!((at.y - (0.3 + p.overshoot_m)).abs() < 1e-12, "{at}");
        assert!((at.x - (-0.09 - p.close_width_m)).abs() < 1e-12, "{at}");
        // Nearer the stance foot's line: never closer across than `close_min_width_m`.
        let at = closing_landing(DVec2::new(-0.02, 0.3), stance, 1, left, &p).expect("ahead");
        assert!((at.x + p.close_min_width_m).abs() < 1e-12, "{at}");
        // The left foot stepping mirrors it.
        let at = closing_landing(DVec2::new(0.09, 0.3), stance, 0, left, &p).expect("ahead");
        assert!((at.x - (0.09 + p.close_width_m)).abs() < 1e-12, "{at}");
        // Behind, or more to the side than ahead: not a closing recovery.
        assert_eq!(
            closing_landing(DVec2::new(-0.09, -0.3), stance, 1, left, &p),
            None
        );
        assert_eq!(
            closing_landing(DVec2::new(-0.4, 0.1), stance, 1, left, &p),
            None
        );
    }

    #[test]
    fn a_standing_character_and_a_light_push_take_no_step() {
        // Standing still: no step, no offsets, nothing held.
        let mut run = idle_run(&setup(true), Vec::new()).expect("runs");
        while run.time() < 3.0 {
            run.step();
            let s = run.stepper().expect("on");
            assert!(
                !s.active() && s.offset().iter().all(|&x| x == 0.0),
                "t {}",
                run.time()
            );
        }
        assert_eq!(run.stepper().map(Stepper::steps), Some(0));
        assert_eq!(run.stepper().map(Stepper::return_steps), Some(0));
        // 60 N from any side is for the ankles: the scenario's figures are those without
        // stepping.
        for dir in Direction::ALL {
            let with = push(&setup(true), 60.0, 0.2, dir).expect("runs");
            let without = push(&setup(false), 60.0, 0.2, dir).expect("runs");
            assert_eq!(with.steps, 0, "{dir:?}: {with:?}");
            assert_eq!(with.recovery_s, without.recovery_s, "{dir:?}");
            assert_eq!(
                with.max_deflection_deg, without.max_deflection_deg,
                "{dir:?}"
            );
        }
    }

    #[test]
    fn the_landing_puts_the_capture_point_between_the_feet_or_crosses_over() {
        let p = StepParams::default();
        let left = DVec3::X;
        // Stance: the left foot at the origin; the right foot steps.
        let stance = DVec2::ZERO;
        // Straight back, 0.3 m behind: the sole lands beyond it, `min_width_m` to the right.
        let at = landing_point(DVec2::new(0.0, -0.3), stance, 1, left, &p);
        assert!(
            (at - DVec2::new(-p.min_width_m, -0.3 - p.overshoot_m)).length() < 1e-12,
            "{at}"
        );
        // Back and 0.15 m to the right: half-way between the feet across is the capture point,
        // and the sole lands beyond it.
        let xi = DVec2::new(-0.15, -0.3);
        let at = landing_point(xi, stance, 1, left, &p);
        assert!((0.5 * (at.x + stance.x) - xi.x).abs() < 1e-12, "{at}");
        assert!((at.y - (xi.y - p.overshoot_m)).abs() < 1e-12, "{at}");
        // Well behind and just past the stance foot: no crossing step forward; the foot lands
        // behind, on its own side.
        let at = landing_point(DVec2::new(0.01, -0.3), stance, 1, left, &p);
        assert!(at.y < -0.3 && at.x <= -p.min_width_m, "{at}");
        // Pushed from the right, the capture point beyond the left stance foot: the right foot
        // crosses over, ahead of the stance foot, beyond the capture point.
        let xi = DVec2::new(0.2, 0.0);
        let at = landing_point(xi, stance, 1, left, &p);
        assert!(at.x > xi.x && at.y >= p.cross_ahead_m, "{at}");
        // Mirrored for the left foot stepping from a right stance foot.
        let at = landing_point(DVec2::new(-0.2, 0.0), stance, 0, left, &p);
        assert!(at.x < -0.2 && at.y >= p.cross_ahead_m, "{at}");
        // Turned a quarter (facing -x, left = +z), back is +x.
        let at = landing_point(DVec2::new(0.3, 0.0), stance, 1, DVec3::Z, &p);
        assert!(at.x > 0.3 && at.y < 0.0, "{at}");
    }

    /// The idle character with capture steps, its step parameters changed by `tune`.
    fn tuned_run(tune: impl FnOnce(&mut StepParams)) -> crate::track::TrackRun {
        let mut run = idle_run(&setup(true), Vec::new()).expect("runs");
        if let Some(p) = run.options.stepping.as_mut() {
            tune(p);
        }
        run
    }

    /// The idle character on `params`, pushed on the chest from `direction` by each `(time,
    /// force)` of `pushes` for 0.2 s, run to `until` s; `each` sees the stepper after every
    /// step. Returns whether it fell.
    fn pushed_from(
        direction: Direction,
        params: StepParams,
        pushes: &[(f64, f64)],
        until: f64,
        mut each: impl FnMut(f64, &Stepper),
    ) -> bool {
        let mut run = tuned_run(|p| *p = params);
        while run.time() < until {
            for &(at, force) in pushes {
                if (run.time() - at).abs() < 0.5e-3 {
                    let now = run.time();
                    let pushed = push_chest(&mut run, direction, force, now, 0.2);
                    assert!(pushed.is_ok());
                }
            }
            run.step();
            each(run.time(), run.stepper().expect("on"));
        }
        run.metrics().fell
    }

    #[test]
    fn a_step_forward_follows_its_plan_no_faster_than_its_bound_and_hard_pushes_from_behind_stand()
    {
        // 275 N from behind at 2.25, 2.5 and 2.75 s: the landing of the step forward, chasing
        // a capture point that jumps as the stance foot slips, threw the body at all three
        // when measured, and at 2.75 s still does since a later step of a recovery lands at
        // the mocap's placement (of 24 pushes of 250–300 N at eight instants, the only one
        // to fall); moving no faster than 1.5 m/s, none falls.
        let falls = |forward_speed_m_s: f64| {
            let params = StepParams {
                forward_speed_m_s,
                ..StepParams::default()
            };
            [2.25, 2.5, 2.75]
                .into_iter()
                .filter(|&at| {
                    pushed_from(Direction::Back, params, &[(at, 275.0)], at + 4.0, |_, _| {})
                })
                .count()
        };
        assert_eq!(falls(StepParams::default().forward_speed_m_s), 0);
        assert!(falls(f64::INFINITY) >= 1);
    }

    #[test]
    fn a_step_back_plans_from_the_smoothed_capture_point_and_the_pushes_from_the_front_stand() {
        // 200 N from the front at eight instants of the idle loop, 0.25 s apart. The swing
        // back yaws the pelvis, and the capture point without the swing leg jumps across with
        // it; planned from it raw, the landing whips the legs, and three of the eight fell when
        // measured. Planned from its low-pass, none.
        let falls = |capture_smoothing_s: f64| {
            let params = StepParams {
                capture_smoothing_s,
                ..StepParams::default()
            };
            (0..8)
                .filter(|&k| {
                    let at = 2.0 + 0.25 * f64::from(k);
                    pushed_from(
                        Direction::Front,
                        params,
                        &[(at, 200.0)],
                        at + 4.0,
                        |_, _| {},
                    )
                })
                .count()
        };
        assert_eq!(falls(StepParams::default().capture_smoothing_s), 0);
        assert!(falls(0.0) >= 2);
    }

    #[test]
    fn a_later_step_lands_where_the_mocap_has_the_feet_and_two_step_recoveries_come_back() {
        // 200 N from the front, the left and the right at eight instants of the idle loop,
        // 0.25 s apart: two capture steps, and the second lands beside the first as the mocap
        // has the feet where the capture point is caught there (point 3). Every one of the 24
        // stands and has the joints back within 3 s (1.16–2.86 s when measured). Landed as a
        // capture step, the second left the feet 5–7 cm off the mocap's placement from the
        // sides, which the feet then slid and rocked into after the let-go: 16 of the 24 were
        // back within 3 s, one fell from the left and four never came back.
        for dir in [Direction::Front, Direction::Left, Direction::Right] {
            for k in 0..8 {
                let at = ACT_AT_S + 0.25 * f64::from(k);
                let setup = Setup {
                    act_at_s: at,
                    seconds: at + 4.0,
                    ..setup(true)
                };
                let r = push(&setup, 200.0, 0.2, dir).expect("runs");
                assert!(!r.fell && r.health_resets == 0, "{dir:?} at {at}: {r:?}");
                assert!(r.steps >= 2, "{dir:?} at {at}: {r:?}");
                assert!(
                    r.recovery_s.is_some_and(|s| s < 3.0),
                    "{dir:?} at {at}: {r:?}"
                );
            }
        }
    }

    #[test]
    fn after_a_capture_step_the_next_goes_before_the_capture_point_leaves_the_soles() {
        // 160 and 180 N from the right: the right foot crosses over, and the left, unloaded,
        // steps out once the capture point nears the edge of the landed sole (0.16 and
        // 0.08 s after the landing, when measured). Without the follow margin it waited for
        // the point to leave the soles (0.34 and 0.16 s).
        let gap = |force_n: f64, follow_margin_m: f64| {
            let params = StepParams {
                follow_margin_m,
                ..StepParams::default()
            };
            let (mut landed, mut lifted, mut was) = (None, None, false);
            let pushes = [(ACT_AT_S, force_n)];
            let fell = pushed_from(Direction::Right, params, &pushes, ACT_AT_S + 1.5, |t, s| {
                let swinging = s.swing.is_some();
                if was && !swinging && s.steps == 1 {
                    landed.get_or_insert(t);
                }
                if s.steps == 2 {
                    lifted.get_or_insert(t);
                }
                was = swinging;
            });
            assert!(!fell, "{force_n} N, margin {follow_margin_m} m");
            match (landed, lifted) {
                (Some(a), Some(b)) => b - a,
                _ => panic!("two steps at {force_n} N with margin {follow_margin_m} m"),
            }
        };
        for force_n in [160.0, 180.0] {
            let (kept, none) = (
                gap(force_n, StepParams::default().follow_margin_m),
                gap(force_n, 0.0),
            );
            assert!(
                kept + 0.05 < none,
                "{force_n} N: {kept} s, {none} s without"
            );
        }
    }

    #[test]
    fn a_shift_that_never_lets_the_foot_lift_is_given_up_and_tried_at_most_three_times() {
        // 155 N from the left, one capture step (at 150 N a second one now comes during the
        // second shift); then the return step's foot may lift only under less than no load:
        // never. Each shift is given up after
        // `shift_s` (or when the capture point leaves the soles), the desired COM easing back
        // without a jump, and after `MAX_RETURN_TRIES` shifts the stepper holds the feet where
        // they are and tries no more until the next capture step.
        let params = StepParams {
            lift_share: 0.0,
            ..StepParams::default()
        };
        // When each shift began and ended, s.
        let mut shifts: Vec<(f64, Option<f64>)> = Vec::new();
        let (mut easing_rose, mut last_share) = (false, 1.0);
        let mut end = None;
        let until = 15.0;
        let fell = pushed_from(
            Direction::Left,
            params,
            &[(ACT_AT_S, 155.0)],
            until,
            |t, s| {
                match (s.gather.is_some(), shifts.last_mut()) {
                    (true, None | Some((_, Some(_)))) => shifts.push((t, None)),
                    (false, Some((_, open @ None))) => *open = Some(t),
                    _ => {}
                }
                // Given up, the share only goes down.
                let share = s.weight_over().map_or(0.0, |w| w.1);
                if s.landed.is_some() {
                    easing_rose |= share > last_share;
                }
                last_share = share;
                end = Some((s.steps(), s.return_steps(), s.active(), s.weight_over()));
            },
        );
        assert!(!fell);
        assert_eq!(shifts.len(), MAX_RETURN_TRIES, "{shifts:?}");
        let (t0, t1) = shifts[0];
        let lasted = t1.expect("given up") - t0;
        assert!((lasted - params.shift_s).abs() < 2e-3, "{shifts:?}");
        // Time for a fourth after the last, had there been no cap.
        let last = shifts[MAX_RETURN_TRIES - 1].1.expect("given up");
        assert!(until - last > 2.0 * params.shift_s, "{shifts:?}");
        assert!(!easing_rose);
        let (steps, returns, active, weight) = end.expect("ran");
        assert_eq!((steps, returns), (1, 0), "{end:?}");
        assert!(active && weight.is_none(), "{end:?}");
    }

    #[test]
    fn a_capture_step_takes_over_from_a_shift() {
        // A second push while the weight moves for a return step (150 N from the left, then
        // 140 N from the left again at 3.4 s, into the shift): the capture point leaves the
        // soles, the shift ends with the desired COM easing back from where it was, and a
        // capture step starts within the trigger's window while it eases. The try is kept (a
        // capture step no shift led to would reset the tries), and the body stands.
        let params = StepParams {
            lift_share: 0.0,
            ..StepParams::default()
        };
        let second = 3.4;
        let (mut shift_ended, mut took_over) = (None, None);
        let (mut easing_rose, mut last) = (false, (false, 0, 1.0));
        let fell = pushed_from(
            Direction::Left,
            params,
            &[(ACT_AT_S, 150.0), (second, 140.0)],
            6.0,
            |t, s| {
                let share = s.weight_over().map_or(0.0, |w| w.1);
                let (gathering, steps, last_share) = last;
                if t > second && gathering && s.gather.is_none() && shift_ended.is_none() {
                    shift_ended = Some((t, share, s.landed.is_some()));
                }
                if shift_ended.is_some() && s.steps() > steps && took_over.is_none() {
                    took_over = Some((t, share, s.tries));
                }
                if s.landed.is_some() {
                    easing_rose |= share > last_share;
                }
                last = (s.gather.is_some(), s.steps(), share);
            },
        );
        assert!(!fell);
        let (ended, share, easing) = shift_ended.expect("the shift ended after the push");
        assert!(easing && share == 1.0, "{shift_ended:?}");
        let (at, share, tries) = took_over.expect("a capture step after it");
        assert!(
            at - ended <= params.window_s + 2e-3,
            "{shift_ended:?} {took_over:?}"
        );
        assert!(share > 0.0 && share < 1.0 && tries == 1, "{took_over:?}");
        assert!(!easing_rose);
    }

    #[test]
    fn one_return_step_is_enough_though_the_mocaps_placement_moves_on() {
        // 285 N from the left: three capture steps, then one return step. The placement it
        // was sent to moves on while the weight shifts and the foot swings; within the
        // tolerance the stepper lets go, and the joints come back (at 290 N with a 3 cm
        // tolerance and the swing 5 cm high it took a second return step after the placement,
        // and the body fell at 11.3 s; at 290 N today a capture step follows the return step
        // and leaves the feet 12 cm off the mocap's placement, too far along for another).
        let mut end = None;
        let fell = pushed_from(
            Direction::Left,
            StepParams::default(),
            &[(ACT_AT_S, 285.0)],
            12.0,
            |_, s| end = Some((s.return_steps(), s.active())),
        );
        assert!(!fell);
        assert_eq!(end, Some((1, false)));
    }

    #[test]
    fn a_new_push_after_a_return_step_gets_its_own_return_step() {
        // 150 N from the left, a capture step and a return step, the stepper lets go; the same
        // push again at 7.5 s: a capture step, and after it a return step of its own (the first
        // recovery leaves nothing behind that would keep the second from stepping back). The
        // same push at 6 s, 6.5 s or 7 s meets another stance of the idle and takes more steps.
        let mut end = None;
        let fell = pushed_from(
            Direction::Left,
            StepParams::default(),
            &[(ACT_AT_S, 150.0), (7.5, 150.0)],
            12.0,
            |t, s| {
                if t < 7.5 {
                    assert!(s.steps() <= 1, "t {t}: {s:?}");
                }
                end = Some((s.steps(), s.return_steps(), s.active()));
            },
        );
        assert!(!fell);
        assert_eq!(end, Some((2, 2, false)), "{end:?}");
    }

    #[test]
    fn a_return_steps_shift_may_be_longer_along_the_feet_than_across() {
        let p = StepParams::default();
        let left = DVec2::new(0.0, 1.0);
        // Left is +z here, so the facing direction is along x.
        let fits = |x: f64, z: f64| shift_fits(DVec2::new(x, z), left, &p);
        assert!(fits(0.10, 0.0) && fits(-0.10, 0.0), "10 cm along");
        assert!(!fits(0.0, 0.10) && !fits(0.0, -0.10), "10 cm across");
        assert!(fits(p.max_shift_along_m, p.max_shift_across_m));
        assert!(!fits(p.max_shift_along_m + 1e-3, 0.0));
        assert!(!fits(0.0, p.max_shift_across_m + 1e-3));
        // Turned a quarter: left along x, the facing direction along z.
        let turned = DVec2::new(1.0, 0.0);
        assert!(shift_fits(DVec2::new(0.0, 0.10), turned, &p));
        assert!(!shift_fits(DVec2::new(0.10, 0.0), turned, &p));
    }
}
