//! The stress harness: seeded episodes, each a window of a clip tracked with settings drawn
//! from the viewer's full slider ranges ([`crate::tuning`]), random pokes, random ball impacts
//! and random kinematic/dynamic switches of a limb. Every step it checks the state itself (NaN
//! or infinity, a body of the character faster than 50 m/s or a prop faster than 100 m/s,
//! the character's kinetic energy above 450 J/kg) and counts the library's own health resets
//! ([`Event::HealthReset`]) and parked props ([`Event::PropParked`]).
//!
//! The harness computes its checks itself rather than calling [`World::health`], so a library
//! check that let a blow-up through shows here as an unrecovered explosion. A health reset
//! counts as recovered when the character then runs [`RECOVERY_WINDOW_S`] without another.
//!
//! An episode is a pure function of (seed, index, clips, parameters): [`run`] gives the same
//! report whatever the thread count.
//!
//! [`World::health`]: sim_core::World::health

use std::time::Instant;

use glam::DVec3;
use mocap::Animation;
use rayon::prelude::*;

use crate::balance::BalanceParams;
use crate::glue::GlueParams;
use crate::hand_of_god::HandOfGodParams;
use crate::marker_springs::MarkerParams;
use crate::reactions::{Event, LoseBalanceParams, PropDef, Push, SchedulerParams};
use crate::rng::SplitMix64;
use crate::track::{Mode, TrackError, TrackOptions, TrackRun};
use crate::tuning::{self, Range};

/// A health reset followed by another within this window is an unrecovered explosion, s.
pub const RECOVERY_WINDOW_S: f64 = 0.1;

/// What the episodes are made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressParams {
    /// Simulated seconds per episode.
    pub seconds: f64,
    /// Simulation step, s.
    pub dt: f64,
    /// Largest poke force, N.
    pub max_poke_n: f64,
    /// Longest poke, s.
    pub max_poke_s: f64,
    /// Most pokes per episode.
    pub max_pokes: usize,
    /// Most balls thrown per episode.
    pub max_balls: usize,
    /// Fastest ball, m/s.
    pub max_ball_m_s: f64,
    /// The harness's speed bound, m/s.
    pub max_speed_m_s: f64,
    /// The harness's kinetic-energy bound, J per kg of the world's mass.
    pub max_kinetic_energy_j_per_kg: f64,
}

impl Default for StressParams {
    fn default() -> StressParams {
        StressParams {
            seconds: 2.0,
            dt: 1e-3,
            max_poke_n: 3000.0,
            max_poke_s: 0.5,
            max_pokes: 3,
            max_balls: 2,
            max_ball_m_s: 30.0,
            max_speed_m_s: 50.0,
            max_kinetic_energy_j_per_kg: 450.0,
        }
    }
}

/// A ball thrown during an episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Throw {
    /// When, s.
    pub at_s: f64,
    /// The target body (plan index).
    pub body: usize,
    /// Unit direction from the target to where the ball starts.
    pub from: DVec3,
    /// Distance of the start from the target, m.
    pub distance_m: f64,
    /// Launch speed, m/s.
    pub speed_m_s: f64,
}

/// A limb switched to kinematic playback and back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    /// The subtree's root body (plan index, not the root).
    pub body: usize,
    /// When it goes kinematic, s.
    pub kinematic_at_s: f64,
    /// When it goes back to simulated, s.
    pub dynamic_at_s: f64,
}

/// One seeded episode: which clip, where in it, the settings and the pokes.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Its index in the run.
    pub index: usize,
    /// Which clip.
    pub clip: usize,
    /// First frame of the window tracked.
    pub first_frame: usize,
    /// The settings (mode, gains, balance, assists, scheduler, props).
    pub options: TrackOptions,
    /// Pushes, registered at the start (each starts at its own time).
    pub pokes: Vec<Push>,
    /// Balls, one per prop.
    pub throws: Vec<Throw>,
    /// A limb made kinematic for a while.
    pub switch: Option<Switch>,
}

/// What one episode did.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeReport {
    /// The episode.
    pub index: usize,
    /// Its clip.
    pub clip: usize,
    /// Steps taken.
    pub steps: u64,
    /// Whether the harness saw a NaN or infinite state.
    pub non_finite: bool,
    /// Steps where the harness saw a body above the speed bound or energy above its bound
    /// (after the library's own check had its chance).
    pub explosions: u32,
    /// Health resets by the library.
    pub health_resets: u32,
    /// Health resets followed by another within [`RECOVERY_WINDOW_S`].
    pub repeated_resets: u32,
    /// What the first health reset was about.
    pub first_reset: Option<String>,
    /// Props the library parked for breaking its health check.
    pub props_parked: u32,
    /// Largest speed of a character's body seen, m/s.
    pub max_speed_m_s: f64,
    /// Largest speed of a prop seen, m/s.
    pub max_prop_speed_m_s: f64,
    /// Largest kinetic energy of the character per kilogram of its mass seen, J/kg.
    pub max_kinetic_energy_j_per_kg: f64,
    /// Whether the character fell.
    pub fell: bool,
    /// [`sim_core::World::state_hash`] at the end: the replay check.
    pub state_hash: u64,
}

impl EpisodeReport {
    /// NaN, an explosion the library missed, or a reset that did not hold.
    pub fn unrecovered(&self) -> bool {
        self.non_finite || self.explosions > 0 || self.repeated_resets > 0
    }
}

/// The whole run.
#[derive(Clone, Debug, PartialEq)]
pub struct StressReport {
    /// Episodes run.
    pub episodes: usize,
    /// Steps over all episodes.
    pub steps: u64,
    /// Episodes with a NaN or infinite state.
    pub non_finite: usize,
    /// Episodes with an unrecovered explosion (see [`EpisodeReport::unrecovered`]).
    pub unrecovered: usize,
    /// Episodes where the library's health check tripped at least once.
    pub episodes_with_resets: usize,
    /// Health resets over all episodes.
    pub health_resets: u64,
    /// Episodes where the character fell (expected often: 3000 N pokes, limp settings).
    pub falls: usize,
    /// Props parked by the library's health check, over all episodes.
    pub props_parked: u64,
    /// Largest speed of a character's body seen, m/s.
    pub max_speed_m_s: f64,
    /// Largest speed of a prop seen, m/s.
    pub max_prop_speed_m_s: f64,
    /// Largest kinetic energy of a character per kilogram seen, J/kg.
    pub max_kinetic_energy_j_per_kg: f64,
    /// Episodes whose run could not be built (a clip window too short, …), with the reason.
    pub build_errors: Vec<(usize, String)>,
    /// The episodes that tripped the health check or went unrecovered, at most 20.
    pub notable: Vec<EpisodeReport>,
    /// The episodes' final state hashes folded in order (FNV-1a over the hashes): equal runs
    /// of the same build give the same value on any thread count.
    pub hash: u64,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Why a stress run could not start.
#[derive(Debug, thiserror::Error)]
pub enum StressError {
    /// No clips to draw from.
    #[error("the stress harness needs at least one clip")]
    NoClips,
    /// Zero threads, or a pool that would not start.
    #[error("cannot start {threads} threads: {message}")]
    Pool {
        /// Threads asked for.
        threads: usize,
        /// Why.
        message: String,
    },
    /// Bad parameters.
    #[error("stress parameters: {0}")]
    Params(&'static str),
}

/// A value of `range` as a person might set it: 5 % the minimum, 5 % the maximum, else
/// uniform along the slider.
fn slider(rng: &mut SplitMix64, range: Range) -> f64 {
    let r = rng.unit();
    if r < 0.05 {
        range.min
    } else if r < 0.1 {
        range.max
    } else {
        range.at(rng.unit())
    }
}

/// Frames of a clip an episode tracks: its seconds and one frame either side.
fn window_frames(clip: &mocap::Clip, params: &StressParams) -> usize {
    ((params.seconds / clip.frame_time_s).ceil() as usize).saturating_add(2)
}

/// Draws episode `index` of the run seeded `seed` over `clips` (their skeletons give the body
/// counts; their lengths the windows).
pub fn episode(
    seed: u64,
    index: usize,
    clips: &[Animation],
    params: &StressParams,
    bodies: &[usize],
) -> Episode {
    let mut rng = SplitMix64::new(seed ^ (index as u64).wrapping_mul(0xd134_2543_de82_ef95));
    rng.next_u64();
    let clip = rng.below(clips.len());
    let c = &clips[clip].clip;
    let window = window_frames(c, params);
    let first_frame = rng.below(c.num_frames().saturating_sub(window) + 1);
    let n = bodies.get(clip).copied().unwrap_or(1).max(1);

    let mut o = crate::crowd::full_stack_options(params.dt);
    if rng.chance(0.2) {
        o.mode = Mode::UpperBody;
    }
    o.tracking.stiffness = slider(&mut rng, tuning::STIFFNESS);
    o.tracking.damping = slider(&mut rng, tuning::DAMPING);
    o.tracking.stable_pd = rng.chance(0.5);
    o.stance_gains = rng.chance(0.5);
    o.balance = rng.chance(0.5).then(BalanceParams::default);
    o.hand_of_god = rng.chance(0.5).then(|| HandOfGodParams {
        cap_n: slider(&mut rng, tuning::HAND_OF_GOD_CAP_N),
        upright: rng.chance(0.5),
        gate: rng.chance(0.5).then_some(crate::hand_of_god::GATE),
        ..HandOfGodParams::default()
    });
    o.glue = rng.chance(0.5).then(|| GlueParams {
        gate: rng.chance(0.5).then_some(crate::glue::GATE),
        ..GlueParams::default()
    });
    o.markers = rng.chance(0.5).then(MarkerParams::default);
    o.joint_tracking = rng.chance(0.8);
    o.reactions.scheduler = rng.chance(0.5).then(|| SchedulerParams {
        min_gain: slider(&mut rng, tuning::SCHEDULER_MIN_GAIN),
        falloff: slider(&mut rng, tuning::SCHEDULER_FALLOFF),
        recovery_s: slider(&mut rng, tuning::SCHEDULER_RECOVERY_S),
        ..SchedulerParams::default()
    });
    o.reactions.lose_balance = rng.chance(0.8).then(LoseBalanceParams::default);

    let pokes = (0..rng.below(params.max_pokes + 1))
        .map(|_| Push {
            body: rng.below(n),
            point: DVec3::ZERO,
            force: rng.direction() * rng.range(0.0, params.max_poke_n),
            start_s: rng.range(0.0, params.seconds),
            duration_s: rng.range(0.005, params.max_poke_s),
        })
        .collect();
    let balls = rng.below(params.max_balls + 1);
    o.props = (0..balls)
        .map(|_| PropDef {
            mass_kg: rng.range(0.2, 5.0),
            radius_m: rng.range(0.05, 0.12),
        })
        .collect();
    let throws = (0..balls)
        .map(|_| {
            let heading = rng.range(0.0, std::f64::consts::TAU);
            let elevation = rng.range(-0.2, 0.7);
            Throw {
                at_s: rng.range(0.0, (params.seconds - 0.2).max(0.0)),
                body: rng.below(n),
                from: DVec3::new(
                    elevation.cos() * heading.cos(),
                    elevation.sin(),
                    elevation.cos() * heading.sin(),
                ),
                distance_m: rng.range(0.8, 3.0),
                speed_m_s: rng.range(3.0, params.max_ball_m_s),
            }
        })
        .collect();
    let switch = (n > 1 && rng.chance(0.3)).then(|| {
        let a = rng.range(0.0, params.seconds);
        Switch {
            body: 1 + rng.below(n - 1),
            kinematic_at_s: a,
            dynamic_at_s: rng.range(a, params.seconds),
        }
    });
    Episode {
        index,
        clip,
        first_frame,
        options: o,
        pokes,
        throws,
        switch,
    }
}

/// Runs one episode.
pub fn run_episode(
    clips: &[Animation],
    episode: &Episode,
    params: &StressParams,
) -> Result<EpisodeReport, TrackError> {
    let anim = &clips[episode.clip];
    let window = window_frames(&anim.clip, params);
    let clip = anim
        .clip
        .sub_clip(episode.first_frame..episode.first_frame + window);
    let mut run = TrackRun::new(&anim.skeleton, &clip, episode.options.clone())?;
    // Pokes name bodies of the character, checked by `push`; a character with fewer bodies
    // than the draw assumed drops the extra ones.
    for p in &episode.pokes {
        let point = match run.character.body_count() > p.body {
            true => run.world.model().body(run.character.body_id(p.body)).com,
            false => continue,
        };
        let _ = run.push(Push { point, ..*p });
    }
    let mut report = EpisodeReport {
        index: episode.index,
        clip: episode.clip,
        steps: 0,
        non_finite: false,
        explosions: 0,
        health_resets: 0,
        repeated_resets: 0,
        first_reset: None,
        props_parked: 0,
        max_speed_m_s: 0.0,
        max_prop_speed_m_s: 0.0,
        max_kinetic_energy_j_per_kg: 0.0,
        fell: false,
        state_hash: 0,
    };
    let mut thrown = vec![false; episode.throws.len()];
    let (mut kinematic, mut back) = (false, false);
    let mut last_reset: Option<f64> = None;
    let steps = (params.seconds / params.dt).round() as u64;
    for _ in 0..steps {
        let t = run.time();
        for (i, throw) in episode.throws.iter().enumerate() {
            if !thrown[i] && t >= throw.at_s {
                thrown[i] = true;
                crate::scenario::throw_at(
                    &mut run,
                    i,
                    throw.body,
                    throw.from,
                    throw.distance_m,
                    throw.speed_m_s,
                );
            }
        }
        if let Some(s) = episode.switch {
            if !kinematic && t >= s.kinematic_at_s {
                kinematic = true;
                run.set_dynamic(s.body, false);
            }
            if kinematic && !back && t >= s.dynamic_at_s {
                back = true;
                run.set_dynamic(s.body, true);
            }
        }
        run.step();
        report.steps += 1;
        for e in run.events() {
            if matches!(e, Event::PropParked { .. }) {
                report.props_parked += 1;
            }
            if let Event::HealthReset { t, issue, .. } = e {
                report.health_resets += 1;
                if last_reset.is_some_and(|l| t - l < RECOVERY_WINDOW_S) {
                    report.repeated_resets += 1;
                }
                last_reset = Some(*t);
                report
                    .first_reset
                    .get_or_insert_with(|| format!("t = {t:.3} s: {issue}"));
            }
        }
        // The harness's own checks of the state after the step.
        let world = &run.world;
        let state = world.state();
        if !state.q.iter().chain(&state.v).all(|x| x.is_finite()) {
            report.non_finite = true;
            break;
        }
        let model = world.model();
        let first = run.character.first_body.index();
        let character = first..first + run.character.body_count();
        let (mut speed, mut prop_speed): (f64, f64) = (0.0, 0.0);
        let (mut energy, mut mass) = (0.0, 0.0);
        for i in 1..model.body_count() {
            let id = sim_core::BodyId(i as u32);
            let body = model.body(id);
            let c = world.world_from_body(id).transform_point(body.com);
            let s = world.point_velocity(id, c).length();
            if character.contains(&i) {
                speed = speed.max(s);
                let v = world.body_velocity(id);
                energy += 0.5 * v.dot(model.inertias()[i].mul_motion(v));
                mass += body.mass;
            } else {
                prop_speed = prop_speed.max(s);
            }
        }
        let energy = energy / mass.max(1e-9);
        report.max_speed_m_s = report.max_speed_m_s.max(speed);
        report.max_prop_speed_m_s = report.max_prop_speed_m_s.max(prop_speed);
        report.max_kinetic_energy_j_per_kg = report.max_kinetic_energy_j_per_kg.max(energy);
        if speed > params.max_speed_m_s
            || prop_speed > 2.0 * params.max_speed_m_s
            || energy > params.max_kinetic_energy_j_per_kg
        {
            report.explosions += 1;
        }
    }
    report.fell = run.metrics().fell;
    report.state_hash = run.world.state_hash();
    Ok(report)
}

/// Runs `episodes` episodes seeded `seed` over `clips` on `threads` threads.
pub fn run(
    clips: &[Animation],
    episodes: usize,
    seed: u64,
    threads: usize,
    params: &StressParams,
) -> Result<StressReport, StressError> {
    if clips.is_empty() {
        return Err(StressError::NoClips);
    }
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !(ok(params.seconds) && ok(params.dt) && params.seconds / params.dt < 1e9) {
        return Err(StressError::Params(
            "seconds and dt must be positive numbers, and seconds/dt below 10⁹",
        ));
    }
    let pool = crate::crowd::thread_pool(threads).map_err(|e| StressError::Pool {
        threads,
        message: e.to_string(),
    })?;
    // Bodies per clip's character, so pokes and throws name real bodies.
    let bodies: Vec<usize> = clips
        .iter()
        .map(|a| {
            let params = TrackOptions::default().character;
            crate::character::Character::standalone(&a.skeleton, &params)
                .map_or(1, |(_, c)| c.body_count())
        })
        .collect();
    let start = Instant::now();
    let results: Vec<Result<EpisodeReport, String>> = pool.install(|| {
        (0..episodes)
            .into_par_iter()
            .with_max_len(1)
            .map(|i| {
                let e = episode(seed, i, clips, params, &bodies);
                run_episode(clips, &e, params).map_err(|err| err.to_string())
            })
            .collect()
    });
    let mut report = StressReport {
        episodes,
        steps: 0,
        non_finite: 0,
        unrecovered: 0,
        episodes_with_resets: 0,
        health_resets: 0,
        falls: 0,
        props_parked: 0,
        max_speed_m_s: 0.0,
        max_prop_speed_m_s: 0.0,
        max_kinetic_energy_j_per_kg: 0.0,
        build_errors: Vec::new(),
        notable: Vec::new(),
        hash: 0xcbf2_9ce4_8422_2325,
        wall_s: 0.0,
    };
    for (i, r) in results.into_iter().enumerate() {
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                report.build_errors.push((i, e));
                continue;
            }
        };
        report.hash = (report.hash ^ r.state_hash).wrapping_mul(0x0000_0100_0000_01b3);
        report.steps += r.steps;
        report.non_finite += usize::from(r.non_finite);
        report.unrecovered += usize::from(r.unrecovered());
        report.episodes_with_resets += usize::from(r.health_resets > 0);
        report.health_resets += u64::from(r.health_resets);
        report.falls += usize::from(r.fell);
        report.props_parked += u64::from(r.props_parked);
        report.max_speed_m_s = report.max_speed_m_s.max(r.max_speed_m_s);
        report.max_prop_speed_m_s = report.max_prop_speed_m_s.max(r.max_prop_speed_m_s);
        report.max_kinetic_energy_j_per_kg = report
            .max_kinetic_energy_j_per_kg
            .max(r.max_kinetic_energy_j_per_kg);
        if (r.health_resets > 0 || r.unrecovered()) && report.notable.len() < 20 {
            report.notable.push(r);
        }
    }
    report.wall_s = start.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episodes_are_seeded_and_the_report_does_not_depend_on_threads() {
        let clips = vec![crate::crowd::default_animation()];
        let params = StressParams {
            seconds: 0.5,
            ..StressParams::default()
        };
        let a = episode(3, 5, &clips, &params, &[17]);
        assert_eq!(a, episode(3, 5, &clips, &params, &[17]));
        assert_ne!(a, episode(3, 6, &clips, &params, &[17]));
        let one = run(&clips, 6, 3, 1, &params).expect("runs");
        let two = run(&clips, 6, 3, 2, &params).expect("runs");
        assert_eq!(one.steps, 6 * 500);
        assert_eq!(
            (one.notable, one.health_resets, one.max_speed_m_s, one.hash),
            (two.notable, two.health_resets, two.max_speed_m_s, two.hash)
        );
        assert!(one.unrecovered == 0 && one.non_finite == 0);
    }

    #[test]
    fn a_health_reset_is_counted_and_a_missed_explosion_is_unrecovered() {
        let clips = vec![crate::crowd::default_animation()];
        let params = StressParams {
            seconds: 0.6,
            ..StressParams::default()
        };
        let mut e = episode(1, 0, &clips, &params, &[17]);
        e.options = crate::crowd::full_stack_options(params.dt);
        e.throws.clear();
        e.switch = None;
        // 3000 N on the pelvis for 0.3 s: about 13 m/s, well inside the real bounds.
        e.pokes = vec![Push {
            body: 0,
            point: DVec3::ZERO,
            force: DVec3::new(3000.0, 0.0, 0.0),
            start_s: 0.1,
            duration_s: 0.3,
        }];
        let calm = run_episode(&clips, &e, &params).expect("runs");
        assert!(calm.health_resets == 0 && !calm.unrecovered(), "{calm:?}");
        assert!(calm.max_speed_m_s > 5.0, "{calm:?}");
        // The library's limit at 2 m/s: it resets once (dropping the push that did it) and the
        // character goes on.
        e.options.health = Some(sim_core::HealthLimits {
            max_speed_m_s: 2.0,
            ..sim_core::HealthLimits::default()
        });
        let tripped = run_episode(&clips, &e, &params).expect("runs");
        assert!(
            tripped.health_resets == 1 && tripped.first_reset.is_some(),
            "{tripped:?}"
        );
        assert!(!tripped.unrecovered(), "{tripped:?}");
        // A second push just after the reset trips it again within the window: a reset that
        // did not hold.
        let second = Push {
            start_s: 0.15,
            ..e.pokes[0]
        };
        e.pokes.push(second);
        let again = run_episode(&clips, &e, &params).expect("runs");
        assert!(
            again.repeated_resets > 0 && again.unrecovered(),
            "{again:?}"
        );
        e.pokes.pop();
        // The library's check off and the harness's bound at 2 m/s: an explosion it missed.
        e.options.health = None;
        let strict = StressParams {
            max_speed_m_s: 2.0,
            ..params
        };
        let missed = run_episode(&clips, &e, &strict).expect("runs");
        assert!(missed.explosions > 0 && missed.unrecovered(), "{missed:?}");
        assert!(matches!(
            run(&[], 1, 0, 1, &params),
            Err(StressError::NoClips)
        ));
        assert!(matches!(
            run(&clips, 1, 0, 0, &params),
            Err(StressError::Pool { .. })
        ));
    }
}
