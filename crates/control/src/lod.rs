//! Level of detail for crowds, the seed's "ultimate speed-up": a character that nothing touches
//! sleeps (plays its mocap kinematically, at almost no cost: [`TrackRun::sleep`]), wakes into
//! simulation when something is about to touch it ([`TrackRun::wake`], from its kinematic pose
//! and velocity), and goes back to sleep with a smooth blend once it has settled. A fallen
//! character, or one that lost its balance, stays simulated.
//!
//! As in Box2D's and MuJoCo's island sleeping, a sleeping character does no dynamics, contact
//! or control: its step is a clock tick. What can touch it here is a ball (seeded throws, a
//! Poisson process per character, or [`LodCrowd::throw`]): while the character sleeps the
//! ball flies on its analytic parabola and is tested against a precomputed bounding box of the
//! reference pose over the current 0.1 s window ([`Bounds`]); a ball within
//! [`WAKE_MARGIN_M`] of the box wakes the character and enters its world with the same
//! position and velocity, one step before it can touch. A push wakes a character too (see
//! [`TrackRun::step`]).
//!
//! The characters of a crowd live in worlds of their own (as in [`crate::crowd::Crowd`]), so
//! they do not touch one another: balls and pushes are what touches them.
//!
//! A character has settled when, for [`SettleParams::calm_s`]: no ball is in play, only its
//! feet touch anything (the ground), the gain scheduler has recovered, and the joint angle
//! RMS, the root position error and the velocity RMS against the reference are under their
//! bounds.

use std::time::Instant;

use glam::DVec3;
use mocap::{Clip, Skeleton};
use rayon::prelude::*;
use sim_core::BodyId;

use crate::anatomy::Part;
use crate::crowd::{BATCH_S, BenchOptions, BenchReport, CrowdError, full_stack_options};
use crate::reactions::PropDef;
use crate::reference::BodyTargets;
use crate::track::{ReactionError, TrackOptions, TrackRun};

/// When a character counts as settled (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleParams {
    /// Largest RMS over the joints of the angle between simulated and reference rotations,
    /// degrees.
    pub joint_rms_deg: f64,
    /// Largest distance between simulated and reference root, m.
    pub root_error_m: f64,
    /// Largest RMS over the character's velocity coordinates of the difference from the
    /// reference's (rad/s and m/s mixed, as `v` is).
    pub velocity_rms: f64,
    /// How long all of it must hold before the character sleeps, s.
    pub calm_s: f64,
}

impl Default for SettleParams {
    /// The full-stack idle character standing undisturbed keeps about 0.2–0.35° of joint
    /// RMS, 1–2 cm of root error and a velocity RMS of 0.002–0.015; the bounds sit a few
    /// times above that, below a character still moving from a hit.
    fn default() -> SettleParams {
        SettleParams {
            joint_rms_deg: 1.5,
            root_error_m: 0.03,
            velocity_rms: 0.05,
            calm_s: 0.5,
        }
    }
}

/// The level-of-detail scene: how often characters are touched and when they sleep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodParams {
    /// Whether characters sleep. Off, everyone is simulated all the time with the same throws
    /// (the baseline the speed-up is measured against).
    pub sleeping: bool,
    /// Balls thrown at each character per second, on average (exponential waits, counted
    /// from when the last ball left play), 1/s; 0 throws none.
    pub touch_rate_per_s: f64,
    /// Seed of the throws.
    pub seed: u64,
    /// The ball.
    pub ball: PropDef,
    /// Mean throw speed, m/s (each throw is within ±20 %).
    pub throw_speed_m_s: f64,
    /// Horizontal distance the ball is thrown from, m.
    pub throw_distance_m: f64,
    /// When a character has settled.
    pub settle: SettleParams,
}

impl Default for LodParams {
    /// Sleeping on; a 1 kg ball of 6 cm radius thrown from 2 m at 6 m/s at each character
    /// every 10 s on average (a visible stagger, not a fall).
    fn default() -> LodParams {
        LodParams {
            sleeping: true,
            touch_rate_per_s: 0.1,
            seed: 1,
            ball: PropDef {
                mass_kg: 1.0,
                radius_m: 0.06,
            },
            throw_speed_m_s: 6.0,
            throw_distance_m: 2.0,
            settle: SettleParams::default(),
        }
    }
}

/// A ball within this of a sleeping character's bounding box wakes it, m (at 5 m/s a ball
/// covers 5 mm per millisecond step: the simulation starts several steps before the touch).
pub const WAKE_MARGIN_M: f64 = 0.05;

/// A ball leaves play this long after its throw at the latest (a miss that rolls away, or one
/// resting at the feet), s.
pub const BALL_LIFE_S: f64 = 2.0;

/// Length of the windows of [`Bounds`], s.
const BOUND_WINDOW_S: f64 = 0.1;
/// Reference samples per window (both ends included).
const BOUND_SAMPLES: usize = 6;
/// Growth of each box beyond the sampled shapes: the spline between samples, the blend onto
/// the reference after a sleep, m.
const BOUND_MARGIN_M: f64 = 0.05;

/// An axis-aligned box, world frame, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lowest corner.
    pub min: DVec3,
    /// Highest corner.
    pub max: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    fn add_sphere(&mut self, centre: DVec3, radius: f64) {
        self.min = self.min.min(centre - radius);
        self.max = self.max.max(centre + radius);
    }

    /// Whether a sphere at `centre` of `radius` (m) overlaps the box.
    pub fn touches(&self, centre: DVec3, radius: f64) -> bool {
        let nearest = centre.clamp(self.min, self.max);
        nearest.distance_squared(centre) <= radius * radius
    }
}

/// Bounding boxes of the reference pose over time: one per 0.1 s window, holding every shape
/// of the character at samples through the window, grown by 5 cm. Past the clip's end the last
/// window holds (the reference stands at its last pose).
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    boxes: Vec<Aabb>,
}

impl Bounds {
    /// The bounds of `run`'s reference (its state is left as it is).
    pub fn of(run: &TrackRun) -> Bounds {
        let mut reference = run.reference.clone();
        let mut world = run.world.clone();
        let character = &run.character;
        let mut targets = BodyTargets::new(character.body_count());
        let mut q = world.state().q.clone();
        let windows = ((reference.duration_s() / BOUND_WINDOW_S).ceil() as usize).max(1);
        let mut boxes = Vec::with_capacity(windows);
        for i in 0..windows {
            let mut b = Aabb::EMPTY;
            for k in 0..BOUND_SAMPLES {
                let t = (i as f64 + k as f64 / (BOUND_SAMPLES - 1) as f64) * BOUND_WINDOW_S;
                reference.sample(character, t, &mut targets);
                character.write_q(world.model(), &targets.pose, &mut q);
                // Same model, same length.
                let _ = world.set_q_at_rest(&q);
                for shape in world.model().shapes() {
                    if character.plan_index(shape.body).is_none() {
                        continue;
                    }
                    let centre = world
                        .world_from_body(shape.body)
                        .transform_point(shape.body_from_shape.translation);
                    b.add_sphere(centre, shape.kind.bounding_radius());
                }
            }
            b.min -= DVec3::splat(BOUND_MARGIN_M);
            b.max += DVec3::splat(BOUND_MARGIN_M);
            boxes.push(b);
        }
        Bounds { boxes }
    }

    /// The box of the window holding time `t` (s).
    pub fn at(&self, t: f64) -> &Aabb {
        let i = (t / BOUND_WINDOW_S).floor().max(0.0) as usize;
        &self.boxes[i.min(self.boxes.len() - 1)]
    }
}

/// SplitMix64: a tiny seeded generator, so a seed gives the same throws everywhere.
#[derive(Clone, Copy, Debug)]
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// An exponential wait of mean `1 / rate` (s); infinite for a rate of 0.
    fn wait(&mut self, rate: f64) -> f64 {
        if rate > 0.0 {
            -(1.0 - self.uniform()).ln() / rate
        } else {
            f64::INFINITY
        }
    }
}

/// A ball in play: thrown at `t0` from `p0` with `v0` (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ball {
    t0: f64,
    p0: DVec3,
    v0: DVec3,
    /// Whether it has been within the wake margin of the character.
    near: bool,
}

impl Ball {
    /// Position and velocity on the parabola at `t`, under `gravity`.
    fn at(&self, t: f64, gravity: DVec3) -> (DVec3, DVec3) {
        let s = t - self.t0;
        (
            self.p0 + self.v0 * s + 0.5 * gravity * s * s,
            self.v0 + gravity * s,
        )
    }
}

/// What one character of a [`LodCrowd`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LodStats {
    /// Steps simulated.
    pub simulated_steps: u64,
    /// Steps played kinematically (asleep).
    pub kinematic_steps: u64,
    /// Times it woke.
    pub wakes: u32,
    /// Times it went to sleep (the start excluded).
    pub sleeps: u32,
    /// Balls thrown at it.
    pub throws: u32,
}

/// One character of a [`LodCrowd`]: its run, its throws and its settling watch.
#[derive(Clone)]
pub struct LodCharacter {
    /// The run (asleep or simulated).
    pub run: TrackRun,
    /// What it did so far.
    pub stats: LodStats,
    rng: Rng,
    next_throw_s: f64,
    ball: Option<Ball>,
    prop: usize,
    calm_since: Option<f64>,
    /// Reference velocities scratch (`nv`).
    v_ref: Vec<f64>,
}

impl LodCharacter {
    /// Whether a ball is in play.
    pub fn ball_in_play(&self) -> bool {
        self.ball.is_some()
    }

    /// One step of `dt` (see the module docs).
    fn tick(&mut self, bounds: &Bounds, params: &LodParams) {
        let t = self.run.time();
        let gravity = self.run.world.model().gravity;
        if self.ball.is_none() && t >= self.next_throw_s {
            let (p0, v0) = self.aim(bounds, params, t, gravity);
            // Finite by construction.
            let _ = self.throw(p0, v0);
        }
        if self.run.is_asleep() {
            if let Some(ball) = self.ball {
                let (p, v) = ball.at(t, gravity);
                let r = params.ball.radius_m;
                if bounds.at(t).touches(p, r + WAKE_MARGIN_M) {
                    self.run.wake();
                    self.stats.wakes += 1;
                    let _ = self.run.launch(self.prop, p, v);
                    self.ball = Some(Ball { near: true, ..ball });
                } else if p.y < r || t - ball.t0 >= BALL_LIFE_S {
                    // A miss: it leaves play where it lands.
                    self.retire(params, t);
                }
            }
            if self.run.is_asleep() {
                self.run.step();
                if self.run.is_asleep() {
                    self.stats.kinematic_steps += 1;
                    return;
                }
                // A push woke it.
                self.stats.wakes += 1;
                self.stats.simulated_steps += 1;
                self.calm_since = None;
                return;
            }
            self.calm_since = None;
        }
        self.run.step();
        self.stats.simulated_steps += 1;
        let t = self.run.time();
        if let (Some(ball), Some(id)) = (&mut self.ball, self.run.prop_body(self.prop)) {
            let p = self.run.world.world_from_body(id).translation;
            let near = bounds
                .at(t)
                .touches(p, params.ball.radius_m + WAKE_MARGIN_M);
            ball.near |= near;
            if (ball.near && !near) || t - ball.t0 >= BALL_LIFE_S {
                let _ = self.run.park(self.prop);
                self.retire(params, t);
            }
        }
        if !params.sleeping {
            return;
        }
        if self.settled(&params.settle) {
            let since = *self.calm_since.get_or_insert(t);
            if t - since >= params.settle.calm_s - 1e-9 {
                self.run.sleep();
                self.stats.sleeps += 1;
                self.calm_since = None;
            }
        } else {
            self.calm_since = None;
        }
    }

    /// Throws the ball from `p0` with `v0` (world frame) now: into the world if the character
    /// is simulated, on its parabola if it sleeps.
    fn throw(&mut self, p0: DVec3, v0: DVec3) -> Result<(), ReactionError> {
        if !(p0.is_finite() && v0.is_finite()) {
            return Err(ReactionError::BadLaunch);
        }
        if !self.run.is_asleep() {
            self.run.launch(self.prop, p0, v0)?;
        }
        self.ball = Some(Ball {
            t0: self.run.time(),
            p0,
            v0,
            near: false,
        });
        self.stats.throws += 1;
        Ok(())
    }

    /// A seeded throw at time `t`: from a random direction, at the throw distance, aimed at a
    /// random height between the thighs and the head of the reference's box at arrival.
    fn aim(
        &mut self,
        bounds: &Bounds,
        params: &LodParams,
        t: f64,
        gravity: DVec3,
    ) -> (DVec3, DVec3) {
        let azimuth = std::f64::consts::TAU * self.rng.uniform();
        let speed = params.throw_speed_m_s * (0.8 + 0.4 * self.rng.uniform());
        let height = 0.45 + 0.4 * self.rng.uniform();
        let flight = params.throw_distance_m / speed.max(0.1);
        let b = bounds.at(t + flight);
        let centre = 0.5 * (b.min + b.max);
        let aim = DVec3::new(centre.x, b.min.y + height * (b.max.y - b.min.y), centre.z);
        let from = aim + params.throw_distance_m * DVec3::new(azimuth.cos(), 0.0, azimuth.sin());
        let v = (aim - from) / flight - 0.5 * gravity * flight;
        (from, v)
    }

    /// The ball leaves play at `t`; the next throw is scheduled from then.
    fn retire(&mut self, params: &LodParams, t: f64) {
        self.ball = None;
        self.next_throw_s = t + self.rng.wait(params.touch_rate_per_s);
    }

    /// Whether the simulated character is settled this step (see [`SettleParams`]).
    fn settled(&mut self, s: &SettleParams) -> bool {
        let run = &self.run;
        if self.ball.is_some() || run.reactions.lost || run.reactions.fallen {
            return false;
        }
        if run.reactions.scale.iter().any(|&x| x < 1.0 - 1e-6) {
            return false;
        }
        let character = &run.character;
        let only_feet_on_ground = run.world.contacts().iter().all(|c| {
            let (a, b) = (
                character.plan_index(c.body_a),
                character.plan_index(c.body_b),
            );
            match (a, b) {
                (None, None) => true,
                (Some(i), None) if c.body_b == BodyId::WORLD => {
                    matches!(character.plan.bodies[i].part, Part::Foot(_))
                }
                (None, Some(i)) if c.body_a == BodyId::WORLD => {
                    matches!(character.plan.bodies[i].part, Part::Foot(_))
                }
                _ => false,
            }
        });
        if !only_feet_on_ground {
            return false;
        }
        let (rms, root, velocity) = self.deviation();
        rms <= s.joint_rms_deg && root <= s.root_error_m && velocity <= s.velocity_rms
    }

    /// How far the simulated character is from the reference after the last step: the joint
    /// angle RMS (degrees), the root position error (m) and the velocity RMS (see
    /// [`SettleParams`]). Meaningless while it sleeps.
    pub fn deviation(&mut self) -> (f64, f64, f64) {
        let run = &self.run;
        let character = &run.character;
        // The ghost is posed at the reference of the step's start, as the targets are.
        let root = character.body_id(0);
        let root_error = run
            .world
            .world_from_body(root)
            .translation
            .distance(run.ghost().world_from_body(root).translation);
        let model = run.world.model();
        character.write_v(model, run.targets(), &mut self.v_ref);
        let v = &run.world.state().v;
        let (mut sq, mut n) = (0.0, 0usize);
        for b in 0..character.body_count() {
            let body = model.body(character.body_id(b));
            for k in body.v_offset..body.v_offset + body.nv() {
                let d = v[k] - self.v_ref[k];
                sq += d * d;
                n += 1;
            }
        }
        let velocity = if n == 0 { 0.0 } else { (sq / n as f64).sqrt() };
        (run.last_step().joint_rms_deg, root_error, velocity)
    }
}

/// Why a throw at a crowd character was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LodError {
    /// There is no such character.
    #[error("no character {0}")]
    NoCharacter(usize),
    /// A ball is in play already.
    #[error("character {0} has a ball in play")]
    Busy(usize),
    /// The launch was refused.
    #[error(transparent)]
    Reaction(#[from] ReactionError),
}

/// N characters tracking the same clip with level of detail (see the module docs), stepped in
/// parallel on a pool of T threads. Each character is seeded from [`LodParams::seed`] and its
/// index, so a crowd's evolution depends on the seed only, not on the threads.
pub struct LodCrowd {
    /// The characters.
    pub characters: Vec<LodCharacter>,
    /// The scene's parameters; may be edited between steps (turning sleeping off leaves
    /// sleeping characters asleep until something wakes them).
    pub params: LodParams,
    bounds: Bounds,
    pool: rayon::ThreadPool,
}

impl LodCrowd {
    /// `characters` runs of `clip` on `skeleton` with `options` (the ball is added to its
    /// props), stepped on `threads` threads. They start at the clip's first frame, asleep if
    /// [`LodParams::sleeping`].
    pub fn new(
        skeleton: &Skeleton,
        clip: &Clip,
        mut options: TrackOptions,
        params: LodParams,
        characters: usize,
        threads: usize,
    ) -> Result<LodCrowd, CrowdError> {
        if characters == 0 || threads == 0 {
            return Err(CrowdError::Empty);
        }
        let pool = crate::crowd::thread_pool(threads)?;
        let prop = options.props.len();
        options.props.push(params.ball);
        let mut first = TrackRun::new(skeleton, clip, options)?;
        let bounds = Bounds::of(&first);
        if params.sleeping {
            first.sleep();
        }
        let nv = first.world.model().nv();
        let mut list = Vec::with_capacity(characters);
        for i in 0..characters {
            // Distinct, well-mixed streams per character.
            let mut rng = Rng(params.seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
            rng.next_u64();
            let next_throw_s = rng.wait(params.touch_rate_per_s);
            list.push(LodCharacter {
                run: first.clone(),
                stats: LodStats::default(),
                rng,
                next_throw_s,
                ball: None,
                prop,
                calm_since: None,
                v_ref: vec![0.0; nv],
            });
        }
        Ok(LodCrowd {
            characters: list,
            params,
            bounds,
            pool,
        })
    }

    /// Threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The bounding boxes of the reference that wake sleeping characters.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Advances every character by `steps` steps of its `dt`, characters in parallel (whole
    /// characters per task: a sleeping one costs a clock tick, a simulated one a full step).
    pub fn advance(&mut self, steps: u64) {
        let (characters, bounds, params) = (&mut self.characters, &self.bounds, &self.params);
        self.pool.install(|| {
            characters.par_iter_mut().with_max_len(1).for_each(|c| {
                for _ in 0..steps {
                    c.tick(bounds, params);
                }
            });
        });
    }

    /// Throws the ball at character `i` now from `from` (m) with `velocity` (m/s), world
    /// frame: it wakes the character if it comes near.
    pub fn throw(&mut self, i: usize, from: DVec3, velocity: DVec3) -> Result<(), LodError> {
        let c = self.characters.get_mut(i).ok_or(LodError::NoCharacter(i))?;
        if c.ball.is_some() {
            return Err(LodError::Busy(i));
        }
        c.throw(from, velocity)?;
        Ok(())
    }

    /// Characters simulated now.
    pub fn simulated(&self) -> usize {
        self.characters
            .iter()
            .filter(|c| !c.run.is_asleep())
            .count()
    }

    /// Share of character-steps so far that were simulated (0 before any step).
    pub fn simulated_fraction(&self) -> f64 {
        let (sim, all) = self.characters.iter().fold((0u64, 0u64), |(s, a), c| {
            (
                s + c.stats.simulated_steps,
                a + c.stats.simulated_steps + c.stats.kinematic_steps,
            )
        });
        if all == 0 {
            0.0
        } else {
            sim as f64 / all as f64
        }
    }
}

/// What `puppetry bench --lod` runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodBenchOptions {
    /// Characters, threads, simulated seconds and step of the level-of-detail run.
    pub bench: BenchOptions,
    /// The scene.
    pub lod: LodParams,
    /// Simulated seconds of the baseline (everyone simulated, same scene), interleaved with
    /// the level-of-detail run.
    pub baseline_seconds: f64,
}

/// What `puppetry bench --lod` measured.
#[derive(Clone, Debug, PartialEq)]
pub struct LodBenchReport {
    /// The level-of-detail run (`fell` counts its fallen characters).
    pub lod: BenchReport,
    /// The baseline: the same scene with everyone simulated.
    pub full: BenchReport,
    /// Mean share of the characters simulated in the level-of-detail run.
    pub simulated_fraction: f64,
    /// Steps per second of the level-of-detail run over the baseline's.
    pub speedup_over_full: f64,
    /// Wakes, sleeps and throws summed over the characters.
    pub wakes: u64,
    /// See `wakes`.
    pub sleeps: u64,
    /// See `wakes`.
    pub throws: u64,
}

/// Times the full controller stack ([`full_stack_options`]) with level of detail for
/// `bench.seconds`, and the baseline (the same scene, same throws, everyone simulated) for
/// `baseline_seconds`, on the same threads. The baseline's batches are interleaved evenly with
/// the level-of-detail run's, so both see the same machine load and the speed-up compares like
/// with like on a shared machine.
pub fn bench_lod(
    skeleton: &Skeleton,
    clip: &Clip,
    options: &LodBenchOptions,
) -> Result<LodBenchReport, CrowdError> {
    let o = &options.bench;
    let track = full_stack_options(o.dt);
    let full_params = LodParams {
        sleeping: false,
        ..options.lod
    };
    let mut full = LodCrowd::new(
        skeleton,
        clip,
        track.clone(),
        full_params,
        o.characters,
        o.threads,
    )?;
    let mut lod = LodCrowd::new(skeleton, clip, track, options.lod, o.characters, o.threads)?;
    let steps = |seconds: f64| (seconds / o.dt).round().max(0.0) as u64;
    let (lod_steps, full_steps) = (steps(o.seconds), steps(options.baseline_seconds));
    let batch = ((BATCH_S / o.dt).round() as u64).max(1);
    let (lod_batches, full_batches) = (lod_steps.div_ceil(batch), full_steps.div_ceil(batch));
    let (mut lod_done, mut full_done) = (0, 0);
    let (mut lod_wall, mut full_wall) = (0.0, 0.0);
    for i in 0..lod_batches.max(1) {
        // Baseline batches due by the end of this one: ⌈(i + 1) · full / lod⌉ in all.
        let due = ((i + 1) * full_batches).div_ceil(lod_batches.max(1));
        while full_done < full_steps && full_done.div_ceil(batch) < due {
            let n = batch.min(full_steps - full_done);
            let started = Instant::now();
            full.advance(n);
            full_wall += started.elapsed().as_secs_f64();
            full_done += n;
        }
        if lod_done < lod_steps {
            let n = batch.min(lod_steps - lod_done);
            let started = Instant::now();
            lod.advance(n);
            lod_wall += started.elapsed().as_secs_f64();
            lod_done += n;
        }
    }
    let sum = |f: fn(&LodStats) -> u64| lod.characters.iter().map(|c| f(&c.stats)).sum();
    let (lod_report, full_report) = (
        report(&lod, o, lod_steps, lod_wall),
        report(&full, o, full_steps, full_wall),
    );
    Ok(LodBenchReport {
        speedup_over_full: if full_report.steps_per_s > 0.0 {
            lod_report.steps_per_s / full_report.steps_per_s
        } else {
            0.0
        },
        simulated_fraction: lod.simulated_fraction(),
        wakes: sum(|s| u64::from(s.wakes)),
        sleeps: sum(|s| u64::from(s.sleeps)),
        throws: sum(|s| u64::from(s.throws)),
        full: full_report,
        lod: lod_report,
    })
}

/// The figures of `crowd` after `steps` steps in `wall_s` seconds.
fn report(crowd: &LodCrowd, o: &BenchOptions, steps: u64, wall_s: f64) -> BenchReport {
    let first = &crowd.characters[0].run;
    BenchReport {
        // The character's own, without the ball's free joint.
        dof: (0..first.character.body_count())
            .map(|b| first.world.model().body(first.character.body_id(b)).nv())
            .sum(),
        bodies: first.character.body_count(),
        threads: crowd.threads(),
        fell: crowd
            .characters
            .iter()
            .filter(|c| c.run.metrics().fell)
            .count(),
        ..BenchReport::timed(o, steps, wall_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::default_animation;
    use crate::track::HYBRID_BLEND_S;

    fn crowd(params: LodParams, characters: usize, threads: usize) -> LodCrowd {
        let anim = default_animation();
        LodCrowd::new(
            &anim.skeleton,
            &anim.clip,
            full_stack_options(1e-3),
            params,
            characters,
            threads,
        )
        .expect("a crowd")
    }

    fn quiet() -> LodParams {
        LodParams {
            touch_rate_per_s: 0.0,

            ..LodParams::default()
        }
    }

    /// Throws character `i`'s ball at its chest from 2 m in front, at 5 m/s.
    fn throw_at_chest(crowd: &mut LodCrowd, i: usize) {
        let c = &mut crowd.characters[i];
        assert!(c.run.is_asleep());
        c.run.sleeping_pose();
        let chest = c.run.character.chest();
        let id = c.run.character.body_id(chest);
        let aim = c.run.world.world_from_body(id).translation;
        let (fwd, _) = crate::scenario::facing(&c.run);
        assert!(
            c.run.is_asleep(),
            "posing a sleeping run on demand does not wake it"
        );
        let flight = 2.0 / 6.0;
        let from = aim + 2.0 * fwd;
        let g = c.run.world.model().gravity;
        let v = (aim - from) / flight - 0.5 * g * flight;
        crowd.throw(i, from, v).expect("thrown");
    }

    /// Character-local velocity and position coordinates of `run`.
    fn character_state(run: &TrackRun) -> (Vec<f64>, Vec<f64>) {
        let model = run.world.model();
        let (mut q, mut v) = (Vec::new(), Vec::new());
        for b in 0..run.character.body_count() {
            let body = model.body(run.character.body_id(b));
            q.extend_from_slice(&run.world.state().q[body.q_offset..body.q_offset + body.nq()]);
            v.extend_from_slice(&run.world.state().v[body.v_offset..body.v_offset + body.nv()]);
        }
        (q, v)
    }

    #[test]
    fn untouched_characters_sleep_through_and_play_the_reference_exactly() {
        let mut crowd = crowd(quiet(), 2, 2);
        crowd.advance(1500);
        assert_eq!(crowd.simulated(), 0);
        assert_eq!(crowd.simulated_fraction(), 0.0);
        for c in &mut crowd.characters {
            assert_eq!(
                c.stats,
                LodStats {
                    kinematic_steps: 1500,
                    ..LodStats::default()
                }
            );
            assert!((c.run.time() - 1.5).abs() < 1e-9);
            // The pose on demand is the reference at the character's time, exactly.
            c.run.sleeping_pose();
            let t = c.run.time();
            let mut reference = c.run.reference.clone();
            let mut targets = BodyTargets::new(c.run.character.body_count());
            reference.sample(&c.run.character, t, &mut targets);
            let mut q = c.run.world.state().q.clone();
            let mut v = c.run.world.state().v.clone();
            c.run
                .character
                .write_q(c.run.world.model(), &targets.pose, &mut q);
            c.run
                .character
                .write_v(c.run.world.model(), &targets, &mut v);
            assert_eq!(c.run.world.state().q, q);
            assert_eq!(c.run.world.state().v, v);
        }
    }

    #[test]
    fn a_thrown_ball_wakes_the_character_it_hits_and_it_reacts_while_the_others_sleep() {
        let mut crowd = crowd(quiet(), 3, 2);
        crowd.advance(500);
        throw_at_chest(&mut crowd, 1);
        let ball = crowd.characters[1].run.prop_body(0);
        let (mut woke_at, mut hit_at) = (None, None);
        let mut largest_rms: f64 = 0.0;
        // The same character from the moment it woke, with the ball taken away.
        let mut twin: Option<TrackRun> = None;
        let mut apart: f64 = 0.0;
        for _ in 0..600 {
            crowd.advance(1);
            let c = &crowd.characters[1];
            if !c.run.is_asleep() {
                woke_at.get_or_insert(c.run.time());
                largest_rms = largest_rms.max(c.run.last_step().joint_rms_deg);
                let twin = twin.get_or_insert_with(|| {
                    let mut t = c.run.clone();
                    t.park(0).expect("a ball");
                    t
                });
                if twin.time() < c.run.time() {
                    twin.step();
                }
                let chest = c.run.character.body_id(c.run.character.chest());
                let d = c.run.world.world_from_body(chest).translation
                    - twin.world.world_from_body(chest).translation;
                apart = apart.max(d.length());
            }
            for e in c.run.events() {
                if let crate::reactions::Event::Impact { t, other, .. } = e
                    && *other == ball
                {
                    hit_at.get_or_insert(*t);
                }
            }
        }
        let (woke_at, hit_at) = (woke_at.expect("it woke"), hit_at.expect("the ball hit it"));
        eprintln!(
            "woke at {woke_at:.3} s, hit at {hit_at:.3} s; joint RMS up to {largest_rms:.2}°, \
             chest up to {apart:.3} m from where it would have been"
        );
        assert!(woke_at < hit_at, "awake before the touch");
        assert!(hit_at - woke_at < 0.2, "not long before it");
        // The hit moves it: the chest leaves the unhit twin's by centimetres.
        assert!(apart > 0.01, "{apart}");
        assert_eq!(crowd.characters[1].stats.wakes, 1);
        for i in [0, 2] {
            let c = &crowd.characters[i];
            assert!(
                c.run.is_asleep() && c.stats.simulated_steps == 0,
                "{i}: {:?}",
                c.stats
            );
        }
    }

    #[test]
    fn a_settled_character_goes_back_to_sleep_without_a_jump() {
        let mut crowd = crowd(quiet(), 1, 1);
        crowd.advance(500);
        throw_at_chest(&mut crowd, 0);
        let dt = 1e-3;
        let mut awake = false;
        for _ in 0..5000 {
            crowd.advance(1);
            let c = &mut crowd.characters[0];
            if !c.run.is_asleep() {
                awake = true;
                continue;
            }
            if !awake {
                continue;
            }
            // It fell asleep at the end of this step: the world holds the simulated state of
            // that moment. The pose on demand a step later:
            let (q_sim, v_sim) = character_state(&c.run);
            crowd.advance(1);
            let c = &mut crowd.characters[0];
            c.run.sleeping_pose();
            let (q_kin, v_kin) = character_state(&c.run);
            let dv = v_sim
                .iter()
                .zip(&v_kin)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            // The root, from where the physics left it.
            let root_sim = DVec3::new(q_sim[0], q_sim[1], q_sim[2]);
            let root_kin = DVec3::new(q_kin[0], q_kin[1], q_kin[2]);
            let moved = root_kin.distance(root_sim);
            eprintln!(
                "slept at {:.3} s: largest velocity change {dv:.2e} in the step after, root moved \
                 {moved:.2e} m",
                c.run.time() - dt
            );
            assert_eq!(c.stats.sleeps, 1);
            // 10 rad/s² (m/s²) over a step: the blend's own acceleration is a few rad/s² for a
            // settled character, while a switch without it jumps by the whole velocity
            // difference at once (and the root by its 1–3 cm error).
            assert!(dv < 1e-2, "{dv}");
            assert!(moved < 2e-3, "{moved}");
            // After the blend window it plays the reference exactly.
            crowd.advance((HYBRID_BLEND_S / dt) as u64 + 10);
            let c = &mut crowd.characters[0];
            assert!(c.run.is_asleep());
            c.run.sleeping_pose();
            let mut targets = BodyTargets::new(c.run.character.body_count());
            let mut reference = c.run.reference.clone();
            reference.sample(&c.run.character, c.run.time(), &mut targets);
            let mut q = c.run.world.state().q.clone();
            c.run
                .character
                .write_q(c.run.world.model(), &targets.pose, &mut q);
            assert_eq!(c.run.world.state().q, q);
            return;
        }
        panic!("it did not settle: {:?}", crowd.characters[0].stats);
    }

    #[test]
    fn a_fallen_character_stays_simulated() {
        let mut crowd = crowd(quiet(), 1, 1);
        let run = &mut crowd.characters[0].run;
        let chest = run.character.chest();
        let (fwd, _) = crate::scenario::facing(run);
        run.push(crate::reactions::Push {
            body: chest,
            point: DVec3::ZERO,
            force: -1500.0 * fwd,
            start_s: 0.3,
            duration_s: 0.2,
        })
        .expect("a push");
        crowd.advance(5000);
        let c = &crowd.characters[0];
        assert!(c.run.metrics().fell, "{:?}", c.run.metrics());
        assert!(!c.run.is_asleep());
        assert_eq!((c.stats.wakes, c.stats.sleeps), (1, 0), "the push woke it");
        assert_eq!(c.stats.kinematic_steps, 300);
    }

    #[test]
    fn a_crowd_is_deterministic_for_a_seed_whatever_the_threads() {
        let busy = LodParams {
            touch_rate_per_s: 2.0,
            seed: 7,
            ..LodParams::default()
        };
        let run = |params: LodParams, threads: usize| {
            let mut crowd = crowd(params, 4, threads);
            crowd.advance(2500);
            crowd
                .characters
                .iter()
                .map(|c| (c.run.world.state_hash(), c.stats))
                .collect::<Vec<_>>()
        };
        let a = run(busy, 1);
        assert_eq!(a, run(busy, 2), "the same for a seed");
        assert!(a.iter().any(|(_, s)| s.throws > 0 && s.wakes > 0), "{a:?}");
        assert_ne!(
            a,
            run(LodParams { seed: 8, ..busy }, 2),
            "another seed differs"
        );
    }

    #[test]
    fn bench_lod_reports_consistent_figures() {
        let anim = default_animation();
        let options = LodBenchOptions {
            bench: BenchOptions {
                characters: 3,
                threads: 2,
                seconds: 0.2,
                dt: 1e-3,
            },
            lod: LodParams {
                touch_rate_per_s: 5.0,
                ..LodParams::default()
            },
            baseline_seconds: 0.05,
        };
        let r = bench_lod(&anim.skeleton, &anim.clip, &options).expect("runs");
        assert_eq!((r.lod.steps, r.full.steps, r.lod.characters), (200, 50, 3));
        assert_eq!((r.lod.dof, r.lod.bodies), (63, 20), "the character's own");
        assert!((0.0..=1.0).contains(&r.simulated_fraction), "{r:?}");
        assert!(
            (r.speedup_over_full - r.lod.steps_per_s / r.full.steps_per_s).abs() < 1e-9,
            "{r:?}"
        );
        assert!((r.lod.real_time_characters - r.lod.steps_per_s * 3.0 * 1e-3).abs() < 1e-9);
        assert!(r.wakes <= r.throws, "{r:?}");
    }
}
