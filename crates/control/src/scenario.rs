//! Scenarios shared by the CLI (`puppetry scenario`), the viewer and the tests: the project's
//! idle character pushed, or hit by a ball, and what it did about it.
//!
//! Both track the idle clip (`assets/idle.bvh`, built in) in full mode with the
//! virtual-actuator balance, watch for lost balance ([`crate::reactions::LoseBalanceParams`]),
//! act at [`Setup::act_at_s`] ([`ACT_AT_S`] unless set) and run [`Setup::seconds`]
//! ([`SCENARIO_S`] unless set). The report:
//!
//! - `max_deflection_deg`: the largest tilt of the trunk (the chest's up axis) from the
//!   reference's, after the push or hit;
//! - `recovery_s`: from the push's (or the hit's) start until the per-step joint RMS is back
//!   under 1.5× its mean over the second before, for good (0 when it never rose above;
//!   `None` when it is still above at the end or the character lost its balance);
//! - `upper_recovery_s`: the same for the upper body's joints (spine, chest, neck, head,
//!   arms), which a capture step does not keep off the mocap as it does the legs;
//! - `rest_s`: for a character that fell, from the fall (the `fallen` event) until every body
//!   moves slower than [`REST_SPEED_M_S`] for good (`None` when it did not fall, or still
//!   moves at the end);
//! - `turn_deg`: how far the character faces away from the reference at the end, about the
//!   vertical (positive to its left): a recovery's steps may leave it turned, with its joints
//!   back on the mocap's or not;
//! - `fell`, the impacts counted and the events.

use glam::DVec3;

use crate::anatomy::{Part, Side};
use crate::balance::BalanceParams;
use crate::character::Character;
use crate::glue::GlueParams;
use crate::reactions::{Event, LoseBalanceParams, PropDef, Push, SchedulerParams};
use crate::stepping::{StepParams, Stepper};
use crate::track::{Mode, ReactionError, TrackError, TrackOptions, TrackRun};
use sim_core::World;

/// When the push or the ball comes unless [`Setup::act_at_s`] says otherwise, and the
/// earliest it may come, s: the character has stood for two seconds, and the second before the
/// act, the recovery's baseline, is past the start's settling.
pub const ACT_AT_S: f64 = 2.0;
/// Length of a scenario unless [`Setup::seconds`] says otherwise, s.
pub const SCENARIO_S: f64 = 6.0;
/// Longest scenario [`Setup::seconds`] may ask for, s (a typo guard).
pub const MAX_SCENARIO_S: f64 = 600.0;
/// Issue 6's recovery bar: the joints back under 1.5× their pre-push RMS within this after
/// the push, s (a [`SweepCell`] that meets it is marked `R`).
pub const RECOVERY_BAR_S: f64 = 1.0;
/// Shortest scenario [`Setup::seconds`] may ask for with the act at [`ACT_AT_S`], s: the act
/// and the bar's second after it (a shorter run could not tell whether the joints are back
/// within it).
pub const MIN_SCENARIO_S: f64 = ACT_AT_S + RECOVERY_BAR_S;
/// A fallen body slower than this everywhere is at rest, m/s.
pub const REST_SPEED_M_S: f64 = 0.05;

/// Where a push comes from, relative to the way the character faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From in front: the force points backward.
    Front,
    /// From behind.
    Back,
    /// From the character's left.
    Left,
    /// From its right.
    Right,
}

impl Direction {
    /// The four, in the order the grids list them.
    pub const ALL: [Direction; 4] = [
        Direction::Front,
        Direction::Back,
        Direction::Left,
        Direction::Right,
    ];

    /// Its name on the command line and in JSON: `front`, `back`, `left`, `right`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Front => "front",
            Direction::Back => "back",
            Direction::Left => "left",
            Direction::Right => "right",
        }
    }
}

/// What a ball is aimed at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The head.
    Head,
    /// The chest.
    Chest,
    /// The right forearm.
    Arm,
}

/// Common settings of a scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// The gain scheduler; `None` leaves the gains alone.
    pub scheduler: Option<SchedulerParams>,
    /// Foot glue allowed.
    pub glue: bool,
    /// The balance's stabilizer ([`crate::stabilizer`]).
    pub stabilizer: bool,
    /// Capture steps ([`crate::stepping`]).
    pub stepping: bool,
    /// With `stepping`, return steps after them ([`crate::stepping::StepParams::return_steps`]).
    pub return_steps: bool,
    /// With `stepping`, closing steps after a first capture step forward
    /// ([`crate::stepping::StepParams::close_steps`]).
    pub close_steps: bool,
    /// Length of the run, s: at least [`Setup::act_at_s`] and the bar's second after it
    /// ([`MIN_SCENARIO_S`] with the default act), at most [`MAX_SCENARIO_S`]. A longer run
    /// shows whether a character still standing at the default [`SCENARIO_S`] stays up.
    pub seconds: f64,
    /// When the push comes (or the ball arrives), s: [`ACT_AT_S`] or later. The idle clip
    /// sways, so the same push lands on a different stance at another instant; the
    /// simulations are chaotic enough that a push the character survives at one instant may
    /// throw it at the next quarter second (`BENCHMARKS.md`, "The same push at other
    /// instants").
    pub act_at_s: f64,
}

impl Default for Setup {
    fn default() -> Setup {
        Setup {
            scheduler: Some(SchedulerParams::default()),
            glue: false,
            stabilizer: true,
            stepping: true,
            return_steps: true,
            close_steps: true,
            seconds: SCENARIO_S,
            act_at_s: ACT_AT_S,
        }
    }
}

/// Why a scenario could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// [`Setup::seconds`] is not a number from [`Setup::act_at_s`] and a second to
    /// [`MAX_SCENARIO_S`].
    #[error(
        "a scenario runs from {shortest} s (the act at {act_at_s} s and a second after it) to {MAX_SCENARIO_S} s, got {seconds} s",
        shortest = .act_at_s + RECOVERY_BAR_S
    )]
    Length {
        /// The run's length asked for, s.
        seconds: f64,
        /// When the act comes, s.
        act_at_s: f64,
    },
    /// [`Setup::act_at_s`] is not a number from [`ACT_AT_S`] on.
    #[error("the act comes at {ACT_AT_S} s or later, got {0} s")]
    ActAt(f64),
    /// The run could not be set up.
    #[error(transparent)]
    Track(#[from] TrackError),
}

impl Setup {
    /// `Ok` when [`Setup::act_at_s`] and [`Setup::seconds`] are in range.
    fn check(&self) -> Result<(), ScenarioError> {
        let (s, at) = (self.seconds, self.act_at_s);
        if !(at.is_finite() && at >= ACT_AT_S) {
            Err(ScenarioError::ActAt(at))
        } else if (at + RECOVERY_BAR_S..=MAX_SCENARIO_S).contains(&s) {
            Ok(())
        } else {
            Err(ScenarioError::Length {
                seconds: s,
                act_at_s: at,
            })
        }
    }
}

/// What a scenario did.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Whether the character fell.
    pub fell: bool,
    /// Largest trunk tilt from the reference after the act, degrees.
    pub max_deflection_deg: f64,
    /// Time from the act until the joint RMS is back under 1.5× its earlier mean, s.
    pub recovery_s: Option<f64>,
    /// The same for the upper body's joints alone (spine, chest, neck, head, arms): after a
    /// capture step the legs keep the new stance, so the whole body's RMS stays up, while
    /// the trunk and arms may be back on the mocap, s.
    pub upper_recovery_s: Option<f64>,
    /// Impact events.
    pub impacts: usize,
    /// Every event, in order.
    pub events: Vec<Event>,
    /// Largest body speed of the character in the last second, m/s.
    pub final_max_speed: f64,
    /// From the fall until every body stays slower than [`REST_SPEED_M_S`], s; `None` without
    /// a fall or when the body still moves at the end.
    pub rest_s: Option<f64>,
    /// Whether any state became NaN.
    pub non_finite: bool,
    /// How often the run's health check put the character back on the reference
    /// ([`crate::track::TrackMetrics::health_resets`]): a run that needed one did not
    /// recover by itself.
    pub health_resets: u32,
    /// Capture steps taken ([`crate::stepping`]).
    pub steps: usize,
    /// Return steps taken: a foot back beside the other after the capture steps
    /// ([`crate::stepping`], point 7).
    pub return_steps: usize,
    /// Closing steps taken, of the `steps`: the other foot beside the first after a capture
    /// step forward ([`crate::stepping`], point 8).
    pub closing_steps: usize,
    /// Simulated time at the end of the run ([`Setup::seconds`]), s.
    pub sim_seconds: f64,
    /// How far the character faces away from the reference at the end of the run, about the
    /// vertical, positive to its left (counter-clockwise seen from above), degrees: the
    /// [`turn`] between the reference's and the sim's [`facing_in`].
    pub turn_deg: f64,
}

/// The idle character with balance and the reactions on, ready for a scenario.
pub fn idle_run(setup: &Setup, props: Vec<PropDef>) -> Result<TrackRun, TrackError> {
    let anim = crate::crowd::default_animation();
    let mut options = TrackOptions {
        mode: Mode::Full,
        balance: Some(BalanceParams {
            stabilizer: setup
                .stabilizer
                .then(crate::stabilizer::StabilizerParams::default),
            ..BalanceParams::default()
        }),
        glue: setup.glue.then(GlueParams::default),
        stepping: setup.stepping.then(|| StepParams {
            return_steps: setup.return_steps,
            close_steps: setup.close_steps,
            ..StepParams::default()
        }),
        props,
        ..TrackOptions::default()
    };
    options.reactions.scheduler = setup.scheduler;
    options.reactions.lose_balance = Some(LoseBalanceParams::default());
    TrackRun::new(&anim.skeleton, &anim.clip, options)
}

/// The project's get-up clip, on the idle skeleton: from lying on the back to standing, 4 s
/// (`scripts/author_clips.py`), for [`TrackRun::set_get_up`].
pub const GET_UP_BVH: &str = include_str!("../../../assets/get_up.bvh");
/// The same from lying face down.
pub const GET_UP_FRONT_BVH: &str = include_str!("../../../assets/get_up_front.bvh");

/// Gives `run` (on the idle skeleton) the project's two get-up clips, `wait_s` after a fall.
pub fn give_get_up(run: &mut TrackRun, wait_s: f64) -> Result<(), TrackError> {
    let parse = |text| match mocap::parse_bvh(text, &mocap::BvhOptions::default()) {
        Ok(anim) => anim.clip,
        // The files ship with the crate and the tests parse them.
        Err(e) => unreachable!("the get-up clips in assets/ are valid: {e}"),
    };
    run.set_get_up(&parse(GET_UP_BVH), Some(&parse(GET_UP_FRONT_BVH)), wait_s)
}

/// The character's forward and left directions on the ground (unit), from its hips.
pub fn facing(run: &TrackRun) -> (DVec3, DVec3) {
    facing_in(&run.world, &run.character)
}

/// The facing direction and the left of `character` in `world` (the sim's or the
/// reference's), as [`facing`].
pub fn facing_in(world: &World, character: &Character) -> (DVec3, DVec3) {
    let at = |side| {
        character
            .body_with_part(Part::Thigh(side))
            .map(|b| world.world_from_body(character.body_id(b)).translation)
    };
    let left = match (at(Side::Left), at(Side::Right)) {
        (Some(l), Some(r)) => ((l - r) * DVec3::new(1.0, 0.0, 1.0)).normalize_or(DVec3::X),
        _ => DVec3::X,
    };
    (left.cross(DVec3::Y).normalize_or(DVec3::Z), left)
}

/// Pushes the idle character at [`Setup::act_at_s`] with `force_n` for `duration_s` on the
/// chest, from `direction`.
pub fn push(
    setup: &Setup,
    force_n: f64,
    duration_s: f64,
    direction: Direction,
) -> Result<Report, ScenarioError> {
    setup.check()?;
    let mut run = idle_run(setup, Vec::new())?;
    Ok(push_run(
        &mut run,
        (setup.seconds, setup.act_at_s),
        force_n,
        duration_s,
        direction,
    ))
}

/// [`push`] on a run of the caller's (an [`idle_run`] with its options changed), for
/// `seconds`, pushed at `act_at_s`.
pub(crate) fn push_run(
    run: &mut TrackRun,
    (seconds, act_at_s): (f64, f64),
    force_n: f64,
    duration_s: f64,
    direction: Direction,
) -> Report {
    let mut pushed = false;
    drive(run, (seconds, act_at_s), |run| {
        if !pushed && run.time() + 1e-9 >= act_at_s {
            pushed = true;
            let ok = push_chest(run, direction, force_n, run.time(), duration_s);
            debug_assert!(ok.is_ok());
        }
    })
}

/// Pushes the chest of `run`'s character at its centre of mass with `force_n` for
/// `duration_s` from `start_s`, coming from `direction` (relative to the way the character
/// faces now).
pub fn push_chest(
    run: &mut TrackRun,
    direction: Direction,
    force_n: f64,
    start_s: f64,
    duration_s: f64,
) -> Result<(), ReactionError> {
    let chest = run.character.chest();
    let point = run.world.model().body(run.character.body_id(chest)).com;
    let (fwd, left) = facing(run);
    let dir = match direction {
        Direction::Front => -fwd,
        Direction::Back => fwd,
        Direction::Left => -left,
        Direction::Right => left,
    };
    run.push(Push {
        body: chest,
        point,
        force: force_n * dir,
        start_s,
        duration_s,
    })
}

/// One push of a [`push_sweep`]: where it came from, how hard, and what the character did.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepCell {
    /// Where the push came from.
    pub direction: Direction,
    /// Its force, N.
    pub force_n: f64,
    /// What the scenario reported.
    pub report: Report,
}

impl SweepCell {
    /// The cell's letter in a sweep's grid: `F` fell; `X` stood only after the health check
    /// reset it; `R` stood with the joints back (`recovery_s`) within [`RECOVERY_BAR_S`];
    /// `r` back later; `u` with the upper body's back (`upper_recovery_s`); `o` stood, the
    /// joints still off the mocap.
    pub fn mark(&self) -> char {
        let r = &self.report;
        if r.fell {
            'F'
        } else if r.health_resets > 0 {
            'X'
        } else if self.meets_bar() {
            'R'
        } else if r.recovery_s.is_some() {
            'r'
        } else if r.upper_recovery_s.is_some() {
            'u'
        } else {
            'o'
        }
    }

    /// Whether the character stood by itself: no fall, no health reset.
    pub fn stood(&self) -> bool {
        !self.report.fell && self.report.health_resets == 0
    }

    /// Whether the push meets issue 6's bar: the character stood by itself and its joints
    /// were back within [`RECOVERY_BAR_S`].
    pub fn meets_bar(&self) -> bool {
        self.stood() && self.report.recovery_s.is_some_and(|s| s <= RECOVERY_BAR_S)
    }
}

/// The largest force of `direction`'s cells up to which every push meets the bar
/// ([`SweepCell::meets_bar`]), N: the hardest push that met it among those softer than the
/// softest that missed. `None` when the softest push missed, or there is none.
pub fn bar_holds_up_to(cells: &[SweepCell], direction: Direction) -> Option<f64> {
    let row = || cells.iter().filter(move |c| c.direction == direction);
    let missed = row()
        .filter(|c| !c.meets_bar())
        .map(|c| c.force_n)
        .fold(f64::INFINITY, f64::min);
    row()
        .filter(|c| c.meets_bar() && c.force_n < missed)
        .map(|c| c.force_n)
        .reduce(f64::max)
}

/// Why a [`push_sweep`] could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A force, the duration or the thread count out of range.
    #[error("push sweep: {0}")]
    Params(&'static str),
    /// More pushes than [`MAX_SWEEP_CELLS`].
    #[error("push sweep: {0} pushes, more than the {max} one sweep runs", max = MAX_SWEEP_CELLS)]
    TooMany(usize),
    /// The thread pool would not start.
    #[error("cannot start {threads} threads: {message}")]
    Pool {
        /// Threads asked for.
        threads: usize,
        /// Why.
        message: String,
    },
    /// The setup's length is out of range, or a run could not be set up.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// Most pushes one sweep runs (a typo guard: each is a simulation of [`Setup::seconds`]).
pub const MAX_SWEEP_CELLS: usize = 10_000;

/// Pushes the idle character once for every direction in `directions` and force in
/// `forces` (N), each lasting `duration_s`, on `threads` threads: the cells direction by
/// direction, forces in the order given. Each push is its own run, so the cells do not depend
/// on the threads. The simulations are chaotic (a push 10 N harder can fall where the softer
/// one stood), so a change to a controller is better judged on a sweep than on one push.
pub fn push_sweep(
    setup: &Setup,
    forces: &[f64],
    duration_s: f64,
    directions: &[Direction],
    threads: usize,
) -> Result<Vec<SweepCell>, SweepError> {
    use rayon::prelude::*;
    if forces.iter().any(|f| !(f.is_finite() && *f >= 0.0)) {
        return Err(SweepError::Params(
            "forces must be non-negative numbers of newtons",
        ));
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(SweepError::Params(
            "the duration must be a positive number of seconds",
        ));
    }
    let n = forces.len().saturating_mul(directions.len());
    if n > MAX_SWEEP_CELLS {
        return Err(SweepError::TooMany(n));
    }
    // Before the pool starts (each push checks it too).
    setup.check()?;
    if threads == 0 {
        return Err(SweepError::Params("no threads to run the pushes on"));
    }
    let pool = crate::crowd::thread_pool(threads).map_err(|e| SweepError::Pool {
        threads,
        message: e.to_string(),
    })?;
    let cells: Vec<(Direction, f64)> = directions
        .iter()
        .flat_map(|&d| forces.iter().map(move |&f| (d, f)))
        .collect();
    pool.install(|| {
        cells
            .into_par_iter()
            .with_max_len(1)
            .map(|(direction, force_n)| {
                Ok(SweepCell {
                    direction,
                    force_n,
                    report: push(setup, force_n, duration_s, direction)?,
                })
            })
            .collect()
    })
}

/// Throws a ball of `mass_kg` at `speed_m_s` at `target` from 1.5 m in front of it, arriving
/// at [`Setup::act_at_s`] (aimed for gravity).
pub fn impact(
    setup: &Setup,
    mass_kg: f64,
    speed_m_s: f64,
    target: Target,
) -> Result<Report, ScenarioError> {
    setup.check()?;
    let radius = 0.06;
    let mut run = idle_run(
        setup,
        vec![PropDef {
            mass_kg,
            radius_m: radius,
        }],
    )?;
    let part = match target {
        Target::Head => Part::Head,
        Target::Chest => Part::Chest,
        Target::Arm => Part::Forearm(Side::Right),
    };
    let distance = 1.5;
    let flight = distance / speed_m_s.max(0.1);
    let mut thrown = false;
    let act_at_s = setup.act_at_s;
    Ok(drive(&mut run, (setup.seconds, act_at_s), |run| {
        if !thrown && run.time() + 1e-9 >= act_at_s - flight {
            thrown = true;
            let ok = throw_ball(run, part, distance, speed_m_s);
            debug_assert!(ok);
        }
    }))
}

/// Throws prop 0 of `run` at the body with `part` from `distance` m in front of it at
/// `speed_m_s`, aimed for gravity; `false` without such a prop or body.
pub fn throw_ball(run: &mut TrackRun, part: Part, distance: f64, speed_m_s: f64) -> bool {
    let Some(body) = run.character.body_with_part(part) else {
        return false;
    };
    let (fwd, _) = facing(run);
    throw_at(run, 0, body, fwd, distance, speed_m_s)
}

/// Throws prop `prop` of `run` at the centre of mass of plan body `body` from `distance` m
/// away along the unit direction `from` at `speed_m_s`, aimed for gravity; `false` without
/// such a prop or body, or for non-finite numbers.
pub fn throw_at(
    run: &mut TrackRun,
    prop: usize,
    body: usize,
    from: DVec3,
    distance: f64,
    speed_m_s: f64,
) -> bool {
    if body >= run.character.body_count() {
        return false;
    }
    let id = run.character.body_id(body);
    let com = run.world.model().body(id).com;
    let aim = run.world.world_from_body(id).transform_point(com);
    let flight = distance / speed_m_s.max(0.1);
    let start = aim + from * distance;
    let v = (aim - start) / flight - 0.5 * run.world.model().gravity * flight;
    run.launch(prop, start, v).is_ok()
}

/// Runs `run` for `seconds`, calling `act` before every step, and measures the report of the
/// act at `act_at_s`.
fn drive(
    run: &mut TrackRun,
    (seconds, act_at_s): (f64, f64),
    mut act: impl FnMut(&mut TrackRun),
) -> Report {
    let dt = run.options.dt;
    let steps = (seconds / dt).round() as usize;
    let chest = run.character.chest();
    let mut max_tilt: f64 = 0.0;
    let mut events = Vec::new();
    let mut final_max_speed: f64 = 0.0;
    // The last time any body moved at REST_SPEED_M_S or faster.
    let mut last_moving = f64::NEG_INFINITY;
    let mut rms_at = Vec::with_capacity(steps);
    for _ in 0..steps {
        act(run);
        run.step();
        let last = run.last_step();
        let t = last.t;
        rms_at.push((t, [last.joint_rms_deg, last.upper_joint_rms_deg]));
        if t >= act_at_s {
            let id = run.character.body_id(chest);
            let sim = run.world.world_from_body(id).rotation * DVec3::Y;
            let reference = run.ghost().world_from_body(id).rotation * DVec3::Y;
            max_tilt = max_tilt.max(sim.angle_between(reference).to_degrees());
        }
        events.extend_from_slice(run.events());
        let speed = (0..run.character.body_count())
            .map(|b| {
                run.world
                    .body_velocity(run.character.body_id(b))
                    .linear
                    .length()
            })
            .fold(0.0, f64::max);
        if t >= seconds - 1.0 {
            final_max_speed = final_max_speed.max(speed);
        }
        if speed.is_nan() || speed >= REST_SPEED_M_S {
            last_moving = t;
        }
    }
    let end = rms_at.last().map_or(0.0, |p| p.0);
    let rest_s = events.iter().find_map(|e| match *e {
        Event::Fallen { t } if last_moving < end => Some((last_moving + dt - t).max(0.0)),
        _ => None,
    });
    let lost = run.reactions.lost;
    let m = run.metrics();
    let (sim, _) = facing(run);
    let (reference, _) = facing_in(run.ghost(), &run.character);
    Report {
        fell: m.fell,
        max_deflection_deg: max_tilt,
        recovery_s: recovery(&rms_at, act_at_s, 0, lost),
        upper_recovery_s: recovery(&rms_at, act_at_s, 1, lost),
        impacts: events
            .iter()
            .filter(|e| matches!(e, Event::Impact { .. }))
            .count(),
        events,
        final_max_speed,
        rest_s,
        non_finite: m.non_finite,
        health_resets: m.health_resets,
        steps: run.stepper().map_or(0, Stepper::steps),
        return_steps: run.stepper().map_or(0, Stepper::return_steps),
        closing_steps: run.stepper().map_or(0, Stepper::closing_steps),
        sim_seconds: m.sim_seconds,
        turn_deg: turn(reference, sim).to_degrees(),
    }
}

/// The turn about the vertical from the direction `from` to `to` (their `y` ignored),
/// positive counter-clockwise seen from above (from +z toward +x), rad in (−π, π]; 0 when
/// either is vertical. Up to rounding, [`crate::support::wrap_angle`] of the difference of
/// their [`crate::support::heading`]s, here from the cross and dot products.
pub fn turn(from: DVec3, to: DVec3) -> f64 {
    let (a, b) = (DVec3::new(from.x, 0.0, from.z), DVec3::new(to.x, 0.0, to.z));
    a.cross(b).y.atan2(a.dot(b))
}

/// From the act at `act_at_s` until series `k` of the per-step joint RMS (`rms_at`: time and the
/// series) is back under 1.5× its mean over the second before, for good: 0 when it never rose
/// above, `None` when it is still above at the end or the balance was `lost`, s.
fn recovery(rms_at: &[(f64, [f64; 2])], act_at_s: f64, k: usize, lost: bool) -> Option<f64> {
    let (sum, n) = rms_at
        .iter()
        .filter(|(t, _)| (act_at_s - 1.0..act_at_s).contains(t))
        .fold((0.0, 0u32), |(s, n), (_, r)| (s + r[k], n + 1));
    let baseline = if n > 0 { sum / f64::from(n) } else { 0.0 };
    let end = rms_at.last().map_or(0.0, |p| p.0);
    let last_above = rms_at
        .iter()
        .rev()
        .find(|(t, r)| *t >= act_at_s && r[k] > 1.5 * baseline)
        .map(|p| p.0);
    match last_above {
        _ if lost => None,
        None => Some(0.0),
        Some(t) if t >= end - 1e-9 => None,
        Some(t) => Some(t - act_at_s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_push_sweep_is_its_pushes_whatever_the_threads() {
        let setup = Setup::default();
        let forces = [60.0, 200.0];
        let dirs = [Direction::Back, Direction::Left];
        let one = push_sweep(&setup, &forces, 0.2, &dirs, 1).expect("runs");
        let two = push_sweep(&setup, &forces, 0.2, &dirs, 2).expect("runs");
        assert_eq!(one, two);
        assert_eq!(one.len(), 4);
        for (cell, (d, f)) in one.iter().zip([
            (Direction::Back, 60.0),
            (Direction::Back, 200.0),
            (Direction::Left, 60.0),
            (Direction::Left, 200.0),
        ]) {
            assert_eq!((cell.direction, cell.force_n), (d, f));
            assert_eq!(cell.report, push(&setup, f, 0.2, d).expect("runs"));
        }
        // 60 N is for the ankles, back within the bar; 200 N from behind takes a step and a
        // closing step, and the joints are back within the bar too.
        assert_eq!(one[0].mark(), 'R', "{:?}", one[0]);
        assert_eq!(one[1].mark(), 'R', "{:?}", one[1]);
        assert!(one.iter().all(SweepCell::stood));
        assert_eq!(bar_holds_up_to(&one, Direction::Back), Some(200.0));
        assert_eq!(bar_holds_up_to(&one, Direction::Left), Some(60.0));
        for bad in [
            push_sweep(&setup, &[-1.0], 0.2, &dirs, 1),
            push_sweep(&setup, &[f64::NAN], 0.2, &dirs, 1),
            push_sweep(&setup, &forces, 0.0, &dirs, 1),
            push_sweep(&setup, &forces, 0.2, &dirs, 0),
        ] {
            assert!(matches!(bad, Err(SweepError::Params(_))), "{bad:?}");
        }
        let short = Setup {
            seconds: ACT_AT_S,
            ..setup
        };
        let bad = push_sweep(&short, &forces, 0.2, &dirs, 1);
        assert!(
            matches!(bad, Err(SweepError::Scenario(ScenarioError::Length { .. }))),
            "{bad:?}"
        );
        let many = push_sweep(&setup, &vec![1.0; MAX_SWEEP_CELLS], 0.2, &dirs, 1);
        let message = many.expect_err("too many").to_string();
        assert!(
            message.contains("20000 pushes, more than the 10000"),
            "{message}"
        );
    }

    /// A push from the left with `force_n` that fell, or stood with its joints (all of them)
    /// back after `recovery_s` (never: `None`) and `health_resets` resets.
    fn cell(force_n: f64, fell: bool, recovery_s: Option<f64>, health_resets: u32) -> SweepCell {
        SweepCell {
            direction: Direction::Left,
            force_n,
            report: Report {
                fell,
                max_deflection_deg: 1.0,
                recovery_s,
                upper_recovery_s: recovery_s,
                impacts: 0,
                events: Vec::new(),
                final_max_speed: 0.0,
                rest_s: None,
                non_finite: false,
                health_resets,
                steps: 0,
                return_steps: 0,
                closing_steps: 0,
                sim_seconds: SCENARIO_S,
                turn_deg: 0.0,
            },
        }
    }

    #[test]
    fn the_bar_holds_from_the_softest_push_up_to_the_first_that_misses_it() {
        // Out of order on purpose: 50 and 60 N meet the bar, 70 N is back too late, 80 N
        // would meet it again but comes after a miss.
        let cells = [
            cell(80.0, false, Some(0.4), 0),
            cell(50.0, false, Some(0.2), 0),
            cell(70.0, false, Some(RECOVERY_BAR_S + 0.01), 0),
            cell(60.0, false, Some(RECOVERY_BAR_S), 0),
        ];
        assert_eq!(
            cells.iter().map(SweepCell::mark).collect::<String>(),
            "RRrR"
        );
        assert_eq!(bar_holds_up_to(&cells, Direction::Left), Some(60.0));
        assert_eq!(bar_holds_up_to(&cells, Direction::Right), None);
        // A fall, a health reset or joints never back miss it, at the softest push too.
        for miss in [
            cell(10.0, true, None, 0),
            cell(10.0, false, Some(0.1), 1),
            cell(10.0, false, None, 0),
        ] {
            assert!(!miss.meets_bar(), "{miss:?}");
            let mut row = cells.to_vec();
            row.push(miss.clone());
            assert_eq!(bar_holds_up_to(&row, Direction::Left), None);
            // A push of the same force that met the bar does not count past one that missed.
            let mut row = cells.to_vec();
            row.push(SweepCell {
                force_n: 60.0,
                ..miss
            });
            assert_eq!(bar_holds_up_to(&row, Direction::Left), Some(50.0));
        }
    }

    #[test]
    fn a_scenario_runs_for_its_length_and_refuses_one_too_short_for_the_bar() {
        for seconds in [MIN_SCENARIO_S, 7.5] {
            let setup = Setup {
                seconds,
                ..Setup::default()
            };
            let r = push(&setup, 60.0, 0.2, Direction::Back).expect("runs");
            assert!((r.sim_seconds - seconds).abs() < 1e-6, "{r:?}");
            // The push came and showed.
            assert!(r.max_deflection_deg > 0.5 && r.impacts == 1, "{r:?}");
        }
        let almost = MIN_SCENARIO_S - 1e-3;
        for seconds in [
            almost,
            ACT_AT_S,
            f64::NAN,
            f64::INFINITY,
            MAX_SCENARIO_S + 1.0,
        ] {
            let setup = Setup {
                seconds,
                ..Setup::default()
            };
            let e = push(&setup, 100.0, 0.2, Direction::Front).expect_err("refused");
            assert!(matches!(e, ScenarioError::Length { .. }), "{e:?}");
            let e = impact(&setup, 1.0, 8.0, Target::Head).expect_err("refused");
            assert!(e.to_string().contains("from 3 s (the act at 2 s"), "{e}");
        }
    }

    #[test]
    fn a_turn_is_measured_about_the_vertical_toward_the_left() {
        let deg = |a: DVec3, b: DVec3| turn(a, b).to_degrees();
        // Facing +z, the left is +x ([`facing_in`]): a turn to the left is positive.
        assert!((deg(DVec3::Z, DVec3::X) - 90.0).abs() < 1e-9);
        assert!((deg(DVec3::Z, -DVec3::X) + 90.0).abs() < 1e-9);
        assert!((deg(DVec3::X, DVec3::Z) + 90.0).abs() < 1e-9);
        assert!((deg(DVec3::Z, -DVec3::Z).abs() - 180.0).abs() < 1e-9);
        // Heights do not count, and nothing is measured from a vertical.
        assert!((deg(DVec3::new(0.0, 5.0, 1.0), DVec3::new(1.0, -3.0, 1.0)) - 45.0).abs() < 1e-9);
        assert_eq!(deg(DVec3::Y, DVec3::X), 0.0);
    }

    #[test]
    fn the_report_tells_how_far_a_recovery_left_the_character_turned() {
        let setup = Setup::default();
        // A light push: no step, and the character faces as the mocap does, but for the
        // idle's own sway (its hips turn by about 2° over the loop, the sim's feet stay put).
        let light = push(&setup, 60.0, 0.2, Direction::Back).expect("runs");
        assert!(light.steps == 0 && light.turn_deg.abs() < 3.0, "{light:?}");
        // 200 N from the front: the steps back turn the body, and the report's turn is the
        // pelvis's own about the vertical, from the reference's.
        let mut run = idle_run(&setup, Vec::new()).expect("builds");
        let r = push_run(
            &mut run,
            (setup.seconds, setup.act_at_s),
            200.0,
            0.2,
            Direction::Front,
        );
        let pelvis = |w: &World| w.world_from_body(run.character.body_id(0)).rotation;
        let (sim, reference) = (pelvis(&run.world), pelvis(run.ghost()));
        let (ahead, _) = facing_in(run.ghost(), &run.character);
        let pelvis_turn = turn(ahead, sim * reference.inverse() * ahead).to_degrees();
        assert!(!r.fell && r.steps >= 1, "{r:?}");
        assert!(pelvis_turn.abs() > 5.0, "{pelvis_turn}° {r:?}");
        assert!(
            (r.turn_deg - pelvis_turn).abs() < 3.0,
            "{} against the pelvis's {pelvis_turn}°",
            r.turn_deg
        );
    }

    #[test]
    fn a_later_act_comes_at_its_instant_and_the_run_must_leave_the_bar_after_it() {
        let at = 2.5;
        let setup = Setup {
            act_at_s: at,
            seconds: at + RECOVERY_BAR_S,
            ..Setup::default()
        };
        let first_impact = |r: &Report| {
            r.events
                .iter()
                .find(|e| matches!(e, Event::Impact { .. }))
                .map(Event::time)
        };
        // The push and the ball both land at the later instant, not at ACT_AT_S: an impact is
        // told once its impulse over a short window passes the threshold, and the ball, aimed
        // at the chest's centre of mass, touches its front a little before.
        let soon = |t: f64| (at - 0.05..at + 0.1).contains(&t);
        let pushed = push(&setup, 60.0, 0.2, Direction::Back).expect("runs");
        let t = first_impact(&pushed).expect("the push is an impact");
        assert!(soon(t), "pushed at {t} s: {pushed:?}");
        assert!(
            pushed.recovery_s.is_some_and(|s| s < RECOVERY_BAR_S),
            "{pushed:?}"
        );
        let hit = impact(&setup, 1.0, 8.0, Target::Chest).expect("runs");
        let t = first_impact(&hit).expect("the ball hits");
        assert!(soon(t), "hit at {t} s: {hit:?}");
        // The same push at the default instant is another run.
        assert_ne!(
            pushed,
            push(&Setup::default(), 60.0, 0.2, Direction::Back).expect("runs")
        );
        // Too short for the bar's second after a later act; an act before ACT_AT_S.
        let short = Setup {
            seconds: at + RECOVERY_BAR_S - 1e-3,
            ..setup
        };
        let e = push(&short, 60.0, 0.2, Direction::Back).expect_err("refused");
        assert!(
            e.to_string().contains("from 3.5 s (the act at 2.5 s"),
            "{e}"
        );
        for act_at_s in [ACT_AT_S - 0.1, f64::NAN, f64::INFINITY] {
            let early = Setup { act_at_s, ..setup };
            let e = push(&early, 60.0, 0.2, Direction::Back).expect_err("refused");
            assert!(matches!(e, ScenarioError::ActAt(_)), "{e:?}");
        }
    }

    #[test]
    fn recovery_counts_each_series_from_the_act_until_it_is_back_for_good() {
        // 1 ms steps from 0 to 4 s: both series at 1° before the act; the whole body's above
        // 1.5° from 2.1 s to the end, the upper body's above from 2.1 s to 2.4 s.
        let rms_at: Vec<(f64, [f64; 2])> = (0..=4000)
            .map(|i| {
                let t = f64::from(i) * 1e-3;
                let whole = if t >= 2.1 { 3.0 } else { 1.0 };
                let upper = if (2.1..2.4).contains(&t) { 3.0 } else { 1.0 };
                (t, [whole, upper])
            })
            .collect();
        assert_eq!(recovery(&rms_at, ACT_AT_S, 0, false), None);
        let upper = recovery(&rms_at, ACT_AT_S, 1, false).expect("back");
        assert!((upper - 0.399).abs() < 1e-9, "{upper}");
        // A lost balance never counts as recovered; a series that never rose is back at once.
        assert_eq!(recovery(&rms_at, ACT_AT_S, 1, true), None);
        let flat: Vec<(f64, [f64; 2])> = rms_at.iter().map(|&(t, _)| (t, [1.0, 1.0])).collect();
        assert_eq!(recovery(&flat, ACT_AT_S, 0, false), Some(0.0));
    }
    use crate::reactions::Curve;

    #[test]
    fn a_fallen_character_with_a_get_up_clip_gets_up_and_stands() {
        // Issue 6's optional get-up, on the back and on the front.
        for from in [Direction::Front, Direction::Back] {
            get_up_after_a_fall(from);
        }
    }

    /// 1500 N × 0.3 s from `from` lays the character on its back (from the front) or its
    /// face (from the back); 1 s after the fall it gets up with the matching clip and stands.
    fn get_up_after_a_fall(from: Direction) {
        let mut run = idle_run(&Setup::default(), Vec::new()).expect("builds");
        give_get_up(&mut run, 1.0).expect("the idle skeleton's clips");
        let chest = run.character.chest();
        let point = run.world.model().body(run.character.body_id(chest)).com;
        let dt = run.options.dt;
        let mut events: Vec<(&str, f64)> = Vec::new();
        let standing = run
            .world
            .world_from_body(run.character.body_id(0))
            .translation
            .y;
        let mut low_after = f64::INFINITY;
        for i in 0..(14.0 / dt) as usize {
            if i == (2.0 / dt) as usize {
                let (fwd, _) = facing(&run);
                let sign = if from == Direction::Front { -1.0 } else { 1.0 };
                let push = Push {
                    body: chest,
                    point,
                    force: sign * 1500.0 * fwd,
                    start_s: run.time(),
                    duration_s: 0.3,
                };
                assert!(run.push(push).is_ok());
            }
            run.step();
            events.extend(run.events().iter().map(|e| (e.name(), e.time())));
            if let Some(&(_, up)) = events.iter().find(|(n, _)| *n == "got_up")
                && run.time() > up + 1.0
            {
                let y = run
                    .world
                    .world_from_body(run.character.body_id(0))
                    .translation
                    .y;
                low_after = low_after.min(y);
            }
        }
        let names: Vec<&str> = events
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| *n != "impact")
            .collect();
        eprintln!(
            "{from:?}: {events:?}\nstanding pelvis {standing:.3} m, lowest from 1 s after getting up {low_after:.3} m"
        );
        assert_eq!(names, ["lose_balance", "fallen", "got_up"], "{events:?}");
        let fallen = events.iter().find(|(n, _)| *n == "fallen").expect("fell").1;
        let up = events
            .iter()
            .find(|(n, _)| *n == "got_up")
            .expect("got up")
            .1;
        // 1 s lying, then the 4 s clip.
        assert!((up - fallen - 5.0).abs() < 0.05, "fell {fallen}, up {up}");
        assert!(
            low_after > 0.8 * standing,
            "stands: {low_after} of {standing}"
        );
        let m = run.metrics();
        assert!(m.fell && !m.non_finite, "the fall is kept: {m:?}");
        assert!(
            run.options.balance.is_some() && !run.reactions.lost && !run.is_asleep(),
            "the balance is back, the gains too, and the body is simulated"
        );
    }

    #[test]
    fn an_arm_kinematic_until_touched_goes_dynamic_on_the_ball_and_back_once_settled() {
        // Issue 6's policy: the right arm plays the mocap until something touches it.
        let mut run = idle_run(
            &Setup::default(),
            vec![PropDef {
                mass_kg: 1.0,
                radius_m: 0.06,
            }],
        )
        .expect("builds");
        let arm = run
            .character
            .body_with_part(Part::UpperArm(Side::Right))
            .expect("a right arm");
        let forearm = run
            .character
            .body_with_part(Part::Forearm(Side::Right))
            .expect("a right forearm");
        assert!(run.kinematic_until_touched(arm, 0.5));
        assert!(
            !run.kinematic_until_touched(forearm, 0.5),
            "inside a watched limb"
        );
        assert!(!run.dynamic[arm] && !run.dynamic[forearm]);
        let dt = run.options.dt;
        let mut names: Vec<(&str, f64)> = Vec::new();
        let mut kinematic_before_hit = true;
        for i in 0..(4.0 / dt) as usize {
            if i == (1.0 / dt) as usize {
                // 1.5 m at 6 m/s: the ball arrives at about 1.25 s.
                assert!(throw_ball(&mut run, Part::Forearm(Side::Right), 1.5, 6.0));
            }
            run.step();
            let t = run.time();
            if t < 1.2 {
                kinematic_before_hit &= !run.dynamic[arm];
            }
            names.extend(
                run.events()
                    .iter()
                    .filter(|e| {
                        matches!(e, Event::LimbDynamic { .. } | Event::LimbKinematic { .. })
                    })
                    .map(|e| (e.name(), e.time())),
            );
        }
        eprintln!("{names:?}");
        assert!(kinematic_before_hit, "untouched, the arm plays the mocap");
        let (first, t_dyn) = names[0];
        assert_eq!(first, "limb_dynamic");
        assert!(
            (1.15..1.45).contains(&t_dyn),
            "on the ball's arrival: {t_dyn}"
        );
        let back = names
            .iter()
            .find(|(n, _)| *n == "limb_kinematic")
            .expect("settles and goes back");
        assert!(back.1 >= t_dyn + 0.5, "{names:?}");
        assert!(
            !run.dynamic[arm] && !run.dynamic[forearm],
            "kinematic at the end"
        );
        let m = run.metrics();
        assert!(!m.non_finite && !m.fell, "{m:?}");
        assert!(run.stop_watching_touches(arm) && !run.stop_watching_touches(arm));
    }

    #[test]
    fn light_pushes_from_every_side_leave_the_character_standing_and_it_recovers() {
        // What the balance holds today without stepping or a hip strategy: 60 N for 0.2 s (the
        // issue's 200 N is beyond it; see the closing note).
        for dir in Direction::ALL {
            let r = push(
                &Setup {
                    scheduler: None,
                    glue: false,
                    stabilizer: true,
                    stepping: true,
                    ..Setup::default()
                },
                60.0,
                0.2,
                dir,
            )
            .expect("runs");
            eprintln!("{dir:?}: {r:?}");
            assert!(!r.fell && !r.non_finite, "{dir:?}: {r:?}");
            assert!(r.recovery_s.is_some_and(|s| s <= 1.0), "{dir:?}: {r:?}");
            assert!(r.max_deflection_deg > 0.5, "the push shows: {r:?}");
        }
    }

    #[test]
    fn glued_feet_hold_the_simbicon_push_from_every_side() {
        // Issue 6: 350 N for 0.2 s on the chest (SIMBICON's test) with glue: no fall from any
        // side. From the side the body tips over one foot and lifts the other; the glue holds
        // that foot down (before it could only hold it flat, and the side pushes toppled it).
        for dir in Direction::ALL {
            let r = push(
                &Setup {
                    scheduler: None,
                    glue: true,
                    stabilizer: true,
                    stepping: true,
                    ..Setup::default()
                },
                350.0,
                0.2,
                dir,
            )
            .expect("runs");
            eprintln!(
                "{dir:?}: fell {} tilt {:.1}° recovery {:?} fastest body in the last second {:.3} m/s",
                r.fell, r.max_deflection_deg, r.recovery_s, r.final_max_speed
            );
            assert!(!r.fell && !r.non_finite, "{dir:?}: {r:?}");
            // The joints are back within 1.5 s (1 s from the front and the back).
            let bound = match dir {
                Direction::Front | Direction::Back => 1.0,
                Direction::Left | Direction::Right => 1.5,
            };
            assert!(r.recovery_s.is_some_and(|s| s <= bound), "{dir:?}: {r:?}");
            // The glue's hold damper stops the rocking from foot to foot (without it, body
            // speeds were still ~1 m/s at the end of a side push).
            assert!(r.final_max_speed < 0.5, "{dir:?}: {r:?}");
        }
    }

    #[test]
    fn a_hard_push_loses_the_balance_then_the_character_falls_and_comes_to_rest() {
        // Issue 6: 1500 N for 0.3 s from any side, the scenario's defaults (scheduler on).
        for dir in Direction::ALL {
            let r = push(&Setup::default(), 1500.0, 0.3, dir).expect("runs");
            let names: Vec<&str> = r.events.iter().map(Event::name).collect();
            eprintln!(
                "{dir:?}: {names:?}; at rest {:?} s after the fall",
                r.rest_s
            );
            assert!(r.fell && !r.non_finite, "{dir:?}");
            let lose = names
                .iter()
                .position(|n| *n == "lose_balance")
                .expect("lose_balance");
            let fallen = names.iter().position(|n| *n == "fallen").expect("fallen");
            assert!(lose < fallen, "{dir:?}: {names:?}");
            assert_eq!(r.recovery_s, None);
            assert!(!names.contains(&"recovered"), "{dir:?}: {names:?}");
            // Every body below 5 cm/s within 3 s of the fall, and for good: `rest_s` counts
            // to the last step any body moved faster, so the bodies stay under it to the end
            // of the run. (A fall at 2.4 s may come to rest after 5 s, within the last second
            // of the run: the thrown body tumbles over its head, its settling time chaotic.)
            let rest = r.rest_s.expect("comes to rest");
            assert!(
                rest <= 3.0,
                "{dir:?}: at rest {rest} s after the fall: {r:?}"
            );
        }
    }

    #[test]
    fn the_scheduler_lets_a_ball_on_the_head_show_and_the_character_recovers_within_a_second() {
        // Issue 6: a 1 kg ball at 8 m/s on the head tilts the trunk at least twice as far with
        // the scheduler as without, and the joints are back within 1 s.
        let hit = |scheduler| {
            impact(
                &Setup {
                    scheduler,
                    glue: false,
                    stabilizer: true,
                    stepping: true,
                    ..Setup::default()
                },
                1.0,
                8.0,
                Target::Head,
            )
            .expect("runs")
        };
        let (on, off) = (hit(Some(SchedulerParams::default())), hit(None));
        eprintln!("on: {on:?}\noff: {off:?}");
        for r in [&on, &off] {
            assert!(!r.fell && !r.non_finite && r.impacts >= 1, "{r:?}");
            assert!(r.recovery_s.is_some_and(|s| s <= 1.0), "{r:?}");
            assert_eq!(r.rest_s, None);
        }
        assert!(
            on.max_deflection_deg >= 2.0 * off.max_deflection_deg,
            "{:.2}° with the scheduler, {:.2}° without",
            on.max_deflection_deg,
            off.max_deflection_deg
        );
    }

    #[test]
    fn a_ball_on_the_head_is_an_impact_from_the_prop_and_the_scheduler_softens_and_restores() {
        let setup = Setup {
            scheduler: Some(SchedulerParams {
                curve: Curve::Linear,
                ..SchedulerParams::default()
            }),
            glue: false,
            stabilizer: true,
            stepping: true,
            ..Setup::default()
        };
        let mut run = idle_run(
            &setup,
            vec![PropDef {
                mass_kg: 1.0,
                radius_m: 0.06,
            }],
        )
        .expect("builds");
        let head = run.character.body_with_part(Part::Head).expect("a head");
        let id = run.character.body_id(head);
        for _ in 0..1000 {
            run.step();
        }
        let aim = run.world.world_from_body(id).translation;
        let (fwd, _) = facing(&run);
        run.launch(0, aim + 0.5 * fwd, -8.0 * fwd).expect("a prop");
        let (mut hit, mut lowest) = (None, 1.0_f64);
        for _ in 0..300 {
            run.step();
            for e in run.events() {
                if let Event::Impact { body, other, .. } = *e
                    && hit.is_none()
                {
                    hit = Some((body, other));
                }
            }
            lowest = lowest.min(run.effective_gain_scale()[head]);
        }
        let (body, other) = hit.expect("an impact");
        assert_eq!(other, run.prop_body(0), "the ball hit");
        let near = run.character.plan.bodies[body].part;
        assert!(
            matches!(near, Part::Head | Part::Neck | Part::Chest),
            "{near:?}"
        );
        assert!(lowest < 0.5, "the head was softened: {lowest}");
        // Legs keep their gains; after the recovery time every gain is back.
        let thigh = run
            .character
            .body_with_part(Part::Thigh(Side::Left))
            .expect("thigh");
        for _ in 0..1000 {
            run.step();
            assert_eq!(run.effective_gain_scale()[thigh], 1.0);
        }
        assert!(
            run.effective_gain_scale()
                .iter()
                .all(|&g| (g - 1.0).abs() < 1e-9)
        );
        assert!(!run.metrics().non_finite);
        // Parked again, far away.
        run.park(0).expect("a prop");
        let p = run
            .world
            .world_from_body(run.prop_body(0).expect("prop"))
            .translation;
        assert!(p.x > 100.0);
        assert!(run.launch(3, DVec3::ZERO, DVec3::ZERO).is_err());
        assert!(
            run.push(Push {
                body: 999,
                point: DVec3::ZERO,
                force: DVec3::X,
                start_s: 0.0,
                duration_s: 1.0
            })
            .is_err()
        );
    }
}
