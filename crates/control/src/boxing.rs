//! The boxing scenario: two characters in one world ([`crate::duel`]) face each other in
//! guard, full body with balance, each driven by a state machine over the shipped boxing clips
//! (`assets/clips`, built in). On a seeded timer each boxer picks a punch (jab or cross, to
//! the head or the body) and the punch is rebuilt before it is thrown ([`crate::action`]): its
//! IK offset takes the fist to the opponent's head or chest where it is at that moment. The
//! guard's arms are the blocks (a punch that meets them and does not land counts as blocked);
//! the reactions are the gain scheduler's ([`crate::reactions`]): a hit softens the bodies hit
//! and the gains come back.
//!
//! A punch *lands* when the opponent reports an impact ([`Event::Impact`]) on its head, neck,
//! chest or spine whose other party is the puncher's hand, while the punch is out (one hit per
//! punch at most). A hit's recovery is the time until the opponent's next
//! [`Event::Recovered`] (every scheduled gain back to full); its pose recovery, the time until
//! the opponent's per-step joint RMS is back under [`POSE_RECOVERED`]× its mean before the hit
//! (a 1 s running mean) and stays there [`POSE_SETTLE_S`]. Falls are [`Event::Fallen`] events.

use glam::DVec3;
use mocap::{BvhOptions, Clip, Skeleton};

use crate::action::{Action, ActionParams, Example};
use crate::anatomy::Part;
use crate::balance::BalanceParams;
use crate::clip_keys::ClipKeys;
use crate::duel::{Corner, Duel, DuelError, place_clip};
use crate::reactions::{Event, LoseBalanceParams, SchedulerParams};
use crate::rng::SplitMix64;
use crate::state_machine::{MachineBuilder, Play, StateId, StateMachine, Trigger};
use crate::track::{Mode, TrackOptions};

/// The shipped guard clip (`assets/clips/guard.bvh`).
const GUARD_BVH: &str = include_str!("../../../assets/clips/guard.bvh");
/// The punches: name, clip, keys (`assets/clips`), and whether they go to the head.
const PUNCHES: [(&str, &str, &str, bool); 4] = [
    (
        "jab",
        include_str!("../../../assets/clips/jab.bvh"),
        include_str!("../../../assets/clips/jab.keys"),
        true,
    ),
    (
        "cross",
        include_str!("../../../assets/clips/cross.bvh"),
        include_str!("../../../assets/clips/cross.keys"),
        true,
    ),
    (
        "jab_body",
        include_str!("../../../assets/clips/jab_body.bvh"),
        include_str!("../../../assets/clips/jab_body.keys"),
        false,
    ),
    (
        "cross_body",
        include_str!("../../../assets/clips/cross_body.bvh"),
        include_str!("../../../assets/clips/cross_body.keys"),
        false,
    ),
];

/// How far short of the target body's centre a punch is aimed, toward the puncher, m (a
/// head's radius is about 0.1 m).
pub const AIM_SHORT_M: f64 = 0.08;

/// The longest recovery after a hit that issue 7 accepts, s: a hit unrecovered this long
/// counts as [`BoxingReport::unrecovered`].
pub const RECOVERY_LIMIT_S: f64 = 1.5;

/// A boxer's pose has recovered from a hit when its joint RMS is back under this multiple of
/// its running mean before the hit.
pub const POSE_RECOVERED: f64 = 1.5;
/// … and has stayed there this long, s.
pub const POSE_SETTLE_S: f64 = 0.25;
/// Time constant of the running mean of the joint RMS, s.
const RMS_MEAN_S: f64 = 1.0;

/// Settings of a bout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxingOptions {
    /// Length of the bout, s.
    pub seconds: f64,
    /// Seed of the punch choices and timings.
    pub seed: u64,
    /// Distance between the two characters' roots, m.
    pub distance_m: f64,
    /// Simulation step, s.
    pub dt: f64,
    /// The gain scheduler; `None` leaves the gains alone.
    pub scheduler: Option<SchedulerParams>,
    /// Shortest and longest wait between one boxer's punches, s.
    pub interval_s: (f64, f64),
    /// Whether punches are aimed at the opponent (IK offsets to its head or chest); off, they
    /// follow the clips' own paths.
    pub aim: bool,
    /// The foot glue assist ([`crate::glue`]): holds stance feet where they landed, which
    /// keeps the heading the crosses would otherwise turn on the feet' friction alone.
    pub glue: bool,
}

impl Default for BoxingOptions {
    /// 60 s at 1 ms, seed 1, 0.85 m apart (the punches' reach), the guarded scheduler
    /// ([`SchedulerParams::guarded`]: a hit softens the bodies near it, the trunk holds), a punch
    /// every 0.8–2 s, aimed, foot glue on.
    fn default() -> BoxingOptions {
        BoxingOptions {
            seconds: 60.0,
            seed: 1,
            distance_m: 0.85,
            dt: 1e-3,
            scheduler: Some(SchedulerParams::guarded()),
            interval_s: (0.8, 2.0),
            aim: true,
            glue: true,
        }
    }
}

/// Why a bout could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum BoxingError {
    /// An option out of range.
    #[error("{0}")]
    Options(String),
    /// The two characters could not be built.
    #[error(transparent)]
    Duel(#[from] DuelError),
    /// A shipped clip did not load (a bug).
    #[error("shipped boxing clip: {0}")]
    Asset(String),
    /// A state machine could not be built.
    #[error(transparent)]
    Machine(#[from] crate::state_machine::MachineError),
    /// A punch could not be rebuilt toward its target.
    #[error(transparent)]
    Action(#[from] crate::action::ActionError),
    /// A run refused a clip.
    #[error(transparent)]
    Track(#[from] crate::track::TrackError),
}

/// What a bout did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoxingReport {
    /// Simulated time, s.
    pub seconds: f64,
    /// Punches thrown, both boxers.
    pub punches: u32,
    /// Punches that landed on the opponent's head or trunk.
    pub hits: u32,
    /// Of the hits, those on the head or neck.
    pub head_hits: u32,
    /// Punches that met the opponent's arms (its guard) and did not land.
    pub blocked: u32,
    /// Fallen events, both boxers.
    pub falls: u32,
    /// Mean time from a hit to the opponent's gains all back, s (`None` without hits).
    pub mean_recovery_s: Option<f64>,
    /// Longest such time, s.
    pub max_recovery_s: Option<f64>,
    /// Mean time from a hit until the opponent's joint RMS is back (see the module docs), s.
    pub mean_pose_recovery_s: Option<f64>,
    /// Longest such time, s.
    pub max_pose_recovery_s: Option<f64>,
    /// Hits with no recovery [`RECOVERY_LIMIT_S`] later (or by the end of the bout, for a hit
    /// more than that before it).
    pub unrecovered: u32,
    /// Hits in the last [`RECOVERY_LIMIT_S`] of the bout still waiting for their recovery.
    pub pending: u32,
    /// Health resets, both boxers.
    pub health_resets: u32,
    /// Whether any state became NaN.
    pub non_finite: bool,
}

/// A punch clip placed where its boxer stands, its keys, and whether it goes to the head.
#[derive(Clone, Debug)]
struct Punch {
    clip: Clip,
    keys: ClipKeys,
    head: bool,
}

/// A punch being thrown: its state, whether it landed, and whether the opponent's arms
/// stopped it.
#[derive(Clone, Copy, Debug)]
struct Out {
    state: StateId,
    landed: bool,
    blocked: bool,
}

/// One boxer's punch-picking state.
#[derive(Clone, Debug)]
struct Boxer {
    rng: SplitMix64,
    next_punch_s: f64,
    /// The punch out now.
    out: Option<Out>,
    /// Times of the hits this boxer took that await a recovery, s.
    awaiting: Vec<f64>,
    /// Running mean of the joint RMS while no hit is being watched, degrees.
    rms_mean: f64,
    /// Hits whose pose recovery is watched, and when the joint RMS was last above the bound.
    watched: Vec<f64>,
    last_above: f64,
    /// The bound of the watched hits (from the mean before the first), degrees.
    bound: f64,
}

/// A bout in progress: step it, read the duel for rendering, and the report at the end.
#[derive(Clone)]
pub struct Bout {
    duel: Duel,
    options: BoxingOptions,
    skeleton: Skeleton,
    /// Per boxer: the punches' clips placed where that boxer stands, and their keys.
    punches: [Vec<Punch>; 2],
    states: [Vec<StateId>; 2],
    boxers: [Boxer; 2],
    report: BoxingReport,
    recoveries: Vec<f64>,
    pose_recoveries: Vec<f64>,
}

/// The shipped clips: the skeleton, the guard and the punches with their keys.
fn clips() -> Result<(Skeleton, Clip, Vec<Punch>), BoxingError> {
    let options = BvhOptions::default();
    let guard =
        mocap::parse_bvh(GUARD_BVH, &options).map_err(|e| BoxingError::Asset(e.to_string()))?;
    let mut punches = Vec::with_capacity(PUNCHES.len());
    for (name, bvh, keys, head) in PUNCHES {
        let anim = mocap::parse_bvh(bvh, &options)
            .map_err(|e| BoxingError::Asset(format!("{name}: {e}")))?;
        let keys = ClipKeys::parse(keys).map_err(|e| BoxingError::Asset(format!("{name}: {e}")))?;
        punches.push(Punch {
            clip: anim.clip,
            keys,
            head,
        });
    }
    Ok((guard.skeleton, guard.clip, punches))
}

impl Bout {
    /// Sets the two boxers up in guard, facing each other along Z.
    pub fn new(options: &BoxingOptions) -> Result<Bout, BoxingError> {
        let (lo, hi) = options.interval_s;
        if !(options.seconds.is_finite() && options.seconds >= 0.0) {
            return Err(BoxingError::Options(format!(
                "the bout's length must be a non-negative number of seconds, got {}",
                options.seconds
            )));
        }
        if !(options.distance_m.is_finite() && options.distance_m > 0.3) {
            return Err(BoxingError::Options(format!(
                "the distance must be over 0.3 m, got {}",
                options.distance_m
            )));
        }
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
            return Err(BoxingError::Options(format!(
                "the punch interval must be 0 < shortest <= longest, got {lo}..{hi}"
            )));
        }
        let (skeleton, guard, punches) = clips()?;
        let mut track = TrackOptions {
            mode: Mode::Full,
            dt: options.dt,
            balance: Some(BalanceParams::default()),
            ..TrackOptions::default()
        };
        track.reactions.scheduler = options.scheduler;
        track.glue = options.glue.then(crate::glue::GlueParams::default);
        track.reactions.lose_balance = Some(LoseBalanceParams::default());
        // Boxer 0 at −Z facing +Z, boxer 1 at +Z turned to face −Z.
        let half = 0.5 * options.distance_m;
        let places = [
            (0.0, DVec3::new(0.0, 0.0, -half)),
            (std::f64::consts::PI, DVec3::new(0.0, 0.0, half)),
        ];
        let corner = |i: usize| {
            let (yaw, at) = places[i];
            Corner {
                skeleton: skeleton.clone(),
                clip: place_clip(&guard, &skeleton, yaw, at),
                options: track.clone(),
            }
        };
        let mut duel = Duel::new(&corner(0), &corner(1))?;
        let placed = |i: usize| -> Vec<Punch> {
            let (yaw, at) = places[i];
            punches
                .iter()
                .map(|p| Punch {
                    clip: place_clip(&p.clip, &skeleton, yaw, at),
                    ..p.clone()
                })
                .collect()
        };
        let placed = [placed(0), placed(1)];
        let mut states: [Vec<StateId>; 2] = [Vec::new(), Vec::new()];
        for i in 0..2 {
            let (machine, ids) = machine(&duel, i, &corner(i).clip, &placed[i])?;
            duel.play(i, machine)?;
            states[i] = ids;
        }
        let boxer = |i: u64| {
            let mut rng = SplitMix64::new(options.seed ^ (0x9e37_79b9_7f4a_7c15 * (i + 1)));
            // The first punches come once the guard has settled, not both at once.
            let next_punch_s = 1.0 + rng.range(lo, hi);
            Boxer {
                rng,
                next_punch_s,
                out: None,
                awaiting: Vec::new(),
                rms_mean: f64::NAN,
                watched: Vec::new(),
                last_above: 0.0,
                bound: 0.0,
            }
        };
        Ok(Bout {
            duel,
            options: *options,
            skeleton,
            punches: placed,
            states,
            boxers: [boxer(0), boxer(1)],
            report: BoxingReport::default(),
            recoveries: Vec::new(),
            pose_recoveries: Vec::new(),
        })
    }

    /// The two characters and their world.
    pub fn duel(&self) -> &Duel {
        &self.duel
    }

    /// Whether the bout has run its length.
    pub fn finished(&self) -> bool {
        self.duel.time() >= self.options.seconds - 0.5 * self.options.dt
    }

    /// One step: punches chosen and thrown, the world stepped, hits, falls and recoveries
    /// counted.
    pub fn step(&mut self) -> Result<(), BoxingError> {
        let t = self.duel.time();
        for i in 0..2 {
            self.maybe_punch(i, t)?;
        }
        self.duel.step();
        for i in 0..2 {
            let other = 1 - i;
            // Boxer i's punch is over once its machine has left the punch state.
            if let Some(out) = self.boxers[i].out
                && self
                    .duel
                    .run(i)
                    .reference
                    .machine()
                    .is_some_and(|m| m.current() != out.state)
            {
                self.boxers[i].out = None;
                if out.blocked && !out.landed {
                    self.report.blocked += 1;
                }
            }
            let run = self.duel.run(i);
            for e in run.events() {
                match *e {
                    Event::Impact {
                        t, body, other: by, ..
                    } => {
                        let part = run.character.plan.bodies[body].part;
                        let target =
                            matches!(part, Part::Head | Part::Neck | Part::Chest | Part::Spine);
                        let opponent = &self.duel.run(other).character;
                        let by_hand = by
                            .and_then(|b| opponent.plan_index(b))
                            .is_some_and(|b| matches!(opponent.plan.bodies[b].part, Part::Hand(_)));
                        let arm =
                            matches!(part, Part::Hand(_) | Part::Forearm(_) | Part::UpperArm(_));
                        if let (true, true, Some(out)) =
                            (arm, by_hand, self.boxers[other].out.as_mut())
                        {
                            out.blocked = true;
                        }
                        if let (true, true, Some(out)) =
                            (target, by_hand, self.boxers[other].out.as_mut())
                            && !out.landed
                        {
                            out.landed = true;
                            self.report.hits += 1;
                            if matches!(part, Part::Head | Part::Neck) {
                                self.report.head_hits += 1;
                            }
                            self.boxers[i].awaiting.push(t);
                            let b = &mut self.boxers[i];
                            if b.watched.is_empty() {
                                b.bound = POSE_RECOVERED * b.rms_mean;
                                b.last_above = t;
                            }
                            b.watched.push(t);
                        }
                    }
                    Event::Recovered { t } => {
                        for hit in self.boxers[i].awaiting.drain(..) {
                            self.recoveries.push(t - hit);
                        }
                    }
                    Event::Fallen { .. } => self.report.falls += 1,
                    Event::HealthReset { .. } => self.report.health_resets += 1,
                    _ => {}
                }
            }
            let step = run.last_step();
            let (t, rms) = (step.t, step.joint_rms_deg);
            let b = &mut self.boxers[i];
            if b.watched.is_empty() {
                let keep = (-self.options.dt / RMS_MEAN_S).exp();
                b.rms_mean = if b.rms_mean.is_finite() {
                    keep * b.rms_mean + (1.0 - keep) * rms
                } else {
                    rms
                };
            } else {
                // A NaN (no bound before the first step) counts as above.
                let below = rms < b.bound;
                if !below {
                    b.last_above = t;
                }
                if t - b.last_above >= POSE_SETTLE_S {
                    for hit in b.watched.drain(..) {
                        self.pose_recoveries.push((b.last_above - hit).max(0.0));
                    }
                }
            }
        }
        Ok(())
    }

    /// Throws boxer `i`'s next punch when it is due and the boxer is in guard.
    fn maybe_punch(&mut self, i: usize, t: f64) -> Result<(), BoxingError> {
        // One punch out at a time between them: the other waits in guard (its block), which
        // also keeps two punches from clashing arm on arm.
        if t < self.boxers[i].next_punch_s
            || self.boxers[i].out.is_some()
            || self.boxers[1 - i].out.is_some()
        {
            return Ok(());
        }
        let Some(machine) = self.duel.run(i).reference.machine() else {
            return Ok(());
        };
        if machine.current() != self.states[i][0] || machine.in_transition() {
            return Ok(());
        }
        let k = self.boxers[i].rng.below(PUNCHES.len());
        let Punch { clip, keys, head } = &self.punches[i][k];
        // The target: the opponent's head or chest where it is now, in the clips' frame (the
        // world's, less the run's ground offset).
        let opponent = &self.duel.run(1 - i).character;
        let part = if *head { Part::Head } else { Part::Chest };
        let Some(body) = opponent.body_with_part(part) else {
            return Ok(());
        };
        let world = self.duel.world();
        let id = opponent.body_id(body);
        let com = world.model().body(id).com;
        let centre = world.world_from_body(id).transform_point(com);
        // Short of the centre by `AIM_SHORT_M`, toward the puncher: the fist meets the
        // surface and presses a little, rather than driving its servos through the target.
        let me = self.duel.run(i).character.bodies().com(world);
        let toward = ((me - centre) * DVec3::new(1.0, 0.0, 1.0)).normalize_or(DVec3::ZERO);
        let target = centre + AIM_SHORT_M * toward - DVec3::Y * self.duel.run(i).ground_offset();
        let run = self.duel.run(i);
        let example = Example::fit(clip, *keys, &run.options.smoothing)?;
        let params = ActionParams {
            target: self.options.aim.then_some(target),
            ..ActionParams::default()
        };
        let mut action = Action::new(&self.skeleton, vec![example], params)?;
        let rate = 1.0 / clip.frame_time_s.max(1e-3);
        let (aimed, _) = action.to_clip(rate)?;
        let curve = run.fit_clip(&aimed)?;
        let state = self.states[i][1 + k];
        let Some(machine) = self.duel.machine_mut(i) else {
            return Ok(());
        };
        if machine.set_curve(state, curve).is_ok() && machine.command(PUNCHES[k].0) {
            self.report.punches += 1;
            self.boxers[i].out = Some(Out {
                state,
                landed: false,
                blocked: false,
            });
            let (lo, hi) = self.options.interval_s;
            let wait = self.boxers[i].rng.range(lo, hi);
            self.boxers[i].next_punch_s = t + wait;
        }
        Ok(())
    }

    /// The report so far.
    pub fn report(&self) -> BoxingReport {
        let mut r = self.report.clone();
        r.seconds = self.duel.time();
        let n = self.recoveries.len();
        if n > 0 {
            r.mean_recovery_s = Some(self.recoveries.iter().sum::<f64>() / n as f64);
            r.max_recovery_s = self.recoveries.iter().copied().reduce(f64::max);
        }
        let m = self.pose_recoveries.len();
        if m > 0 {
            r.mean_pose_recovery_s = Some(self.pose_recoveries.iter().sum::<f64>() / m as f64);
            r.max_pose_recovery_s = self.pose_recoveries.iter().copied().reduce(f64::max);
        }
        let end = r.seconds;
        let late = self
            .recoveries
            .iter()
            .filter(|&&s| s > RECOVERY_LIMIT_S)
            .count();
        let waiting = self.boxers.iter().flat_map(|b| &b.awaiting);
        let old = waiting
            .clone()
            .filter(|&&t| end - t > RECOVERY_LIMIT_S)
            .count();
        r.unrecovered = (late + old) as u32;
        r.pending = waiting.count() as u32 - old as u32;
        r.non_finite = (0..2).any(|i| self.duel.run(i).metrics().non_finite);
        r
    }
}

/// The guard-and-punches machine of boxer `i`; the states in order guard, then the punches.
fn machine(
    duel: &Duel,
    i: usize,
    guard: &Clip,
    punches: &[Punch],
) -> Result<(StateMachine, Vec<StateId>), BoxingError> {
    let run = duel.run(i);
    let mut b = MachineBuilder::new();
    let g = b.state("guard", run.fit_clip(guard)?, Play::Loop);
    let mut ids = vec![g];
    for (k, Punch { clip, .. }) in punches.iter().enumerate() {
        let name = PUNCHES[k].0;
        let p = b.state(name, run.fit_clip(clip)?, Play::Once);
        b.transition(g, p, Trigger::Command(name.into()), 0.1);
        b.transition(p, g, Trigger::EndOfClip, 0.2);
        ids.push(p);
    }
    Ok((b.build(g)?, ids))
}

/// Runs a whole bout.
pub fn boxing(options: &BoxingOptions) -> Result<BoxingReport, BoxingError> {
    let mut bout = Bout::new(options)?;
    while !bout.finished() {
        bout.step()?;
    }
    Ok(bout.report())
}
