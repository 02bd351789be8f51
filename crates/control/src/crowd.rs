//! Many characters at once: independent tracking runs stepped in parallel, and the benchmark
//! behind `puppetry bench`.
//!
//! Each character lives in its own [`World`](sim_core::World) (its own model, state and
//! workspace), so the runs share nothing mutable and a [`Crowd`] steps them on a rayon pool
//! without locks. Characters are given to the threads in chunks of the whole crowd: a crowd of
//! N on T threads costs about N/T single-character steps of wall time per step.

use std::time::Instant;

use mocap::{Clip, Skeleton};
use rayon::prelude::*;

use crate::balance::BalanceParams;
use crate::track::{Mode, TrackError, TrackOptions, TrackRun};

/// The project's idle clip (`assets/idle.bvh`), built in so the default character needs no
/// file.
pub const IDLE_BVH: &str = include_str!("../../../assets/idle.bvh");

/// The default character and clip: the idle clip's skeleton and motion.
pub fn default_animation() -> mocap::Animation {
    // The file ships with the crate and is parsed by the tests: it cannot fail.
    match mocap::parse_bvh(IDLE_BVH, &mocap::BvhOptions::default()) {
        Ok(anim) => anim,
        Err(e) => unreachable!("assets/idle.bvh is valid: {e}"),
    }
}

/// The full controller stack at step `dt`: every joint simulated ([`Mode::Full`]), inertia-scaled
/// PD tracking, the virtual-actuator balance term with its default gains, ground contact.
pub fn full_stack_options(dt: f64) -> TrackOptions {
    TrackOptions {
        mode: Mode::Full,
        dt,
        balance: Some(BalanceParams::default()),
        ..TrackOptions::default()
    }
}

/// Why a crowd could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum CrowdError {
    /// A character's run could not be built.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// Zero characters or zero threads.
    #[error("a crowd needs at least one character and one thread")]
    Empty,
    /// The thread pool could not be started.
    #[error("cannot start {threads} threads: {message}")]
    Pool {
        /// Threads asked for.
        threads: usize,
        /// The reason given by the pool builder.
        message: String,
    },
}

/// N independent characters tracking the same clip, stepped in parallel on a pool of T
/// threads.
pub struct Crowd {
    /// One run per character.
    pub runs: Vec<TrackRun>,
    pool: rayon::ThreadPool,
}

impl Crowd {
    /// `characters` runs of `clip` on `skeleton` with `options`, stepped on `threads` threads.
    /// The first run is built from the clip; the others are clones of it (same start state).
    pub fn new(
        skeleton: &Skeleton,
        clip: &Clip,
        options: TrackOptions,
        characters: usize,
        threads: usize,
    ) -> Result<Crowd, CrowdError> {
        if characters == 0 || threads == 0 {
            return Err(CrowdError::Empty);
        }
        let pool = thread_pool(threads)?;
        let first = TrackRun::new(skeleton, clip, options)?;
        let mut runs = Vec::with_capacity(characters);
        for _ in 1..characters {
            runs.push(first.clone());
        }
        runs.push(first);
        Ok(Crowd { runs, pool })
    }

    /// Threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Advances every character by `steps` steps of its `dt`, characters in parallel (each
    /// thread takes whole characters, so a character's steps stay on one core).
    pub fn advance(&mut self, steps: u64) {
        let runs = &mut self.runs;
        // One character or one thread: no parallelism to gain, so the caller steps them
        // itself rather than handing each batch to a pool thread and waiting for it (a
        // thread wake-up per batch: about 6 µs a step on the development VM, a third of it).
        if runs.len() == 1 || self.pool.current_num_threads() == 1 {
            for run in runs.iter_mut() {
                for _ in 0..steps {
                    run.step();
                }
            }
            return;
        }
        self.pool.install(|| {
            runs.par_iter_mut().with_max_len(1).for_each(|run| {
                for _ in 0..steps {
                    run.step();
                }
            });
        });
    }
}

/// A pool of exactly `threads` threads (rayon reads 0 as one per core: refused here).
pub(crate) fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, CrowdError> {
    if threads == 0 {
        return Err(CrowdError::Empty);
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CrowdError::Pool {
            threads,
            message: e.to_string(),
        })
}

/// What `puppetry bench` runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchOptions {
    /// Independent characters.
    pub characters: usize,
    /// Threads of the pool.
    pub threads: usize,
    /// Simulated seconds per character.
    pub seconds: f64,
    /// Simulation step, s.
    pub dt: f64,
}

impl Default for BenchOptions {
    fn default() -> BenchOptions {
        BenchOptions {
            characters: 1,
            threads: 1,
            seconds: 5.0,
            dt: 1e-3,
        }
    }
}

/// Steps simulated between two hand-backs to the caller, as a game loop at 60 Hz would (the
/// pool's fork and join happen once per batch).
pub(crate) const BATCH_S: f64 = 1.0 / 60.0;

/// What `puppetry bench` measured.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Degrees of freedom of one character.
    pub dof: usize,
    /// Bodies of one character.
    pub bodies: usize,
    /// Characters stepped.
    pub characters: usize,
    /// Threads used.
    pub threads: usize,
    /// Simulation step, s.
    pub dt: f64,
    /// Steps taken by each character.
    pub steps: u64,
    /// Wall time of the stepping (construction excluded), s.
    pub wall_s: f64,
    /// Steps per second of wall time, per character.
    pub steps_per_s: f64,
    /// Wall time of one step of the whole crowd, µs (`1e6 / steps_per_s`; for one character,
    /// the cost of a step).
    pub us_per_step: f64,
    /// Characters at this `dt` that fit in real time on these threads: total character-steps
    /// per second × `dt`.
    pub real_time_characters: f64,
    /// Characters that fell (or went unstable) during the run.
    pub fell: usize,
}

impl BenchReport {
    /// The rates of `options.characters` characters that each took `steps` steps of
    /// `options.dt` in `wall_s` seconds of wall time; the character's sizes, the threads and
    /// the falls are the caller's to fill in.
    pub(crate) fn timed(options: &BenchOptions, steps: u64, wall_s: f64) -> BenchReport {
        let steps_per_s = if wall_s > 0.0 {
            steps as f64 / wall_s
        } else {
            0.0
        };
        BenchReport {
            dof: 0,
            bodies: 0,
            characters: options.characters,
            threads: options.threads,
            dt: options.dt,
            steps,
            wall_s,
            steps_per_s,
            us_per_step: if steps_per_s > 0.0 {
                1e6 / steps_per_s
            } else {
                0.0
            },
            real_time_characters: steps_per_s * options.characters as f64 * options.dt,
            fell: 0,
        }
    }
}

/// Builds a crowd of the full controller stack ([`full_stack_options`]) on `skeleton` and
/// `clip`, steps it for `options.seconds` and reports the speed.
pub fn bench(
    skeleton: &Skeleton,
    clip: &Clip,
    options: &BenchOptions,
) -> Result<BenchReport, CrowdError> {
    let track = full_stack_options(options.dt);
    let mut crowd = Crowd::new(skeleton, clip, track, options.characters, options.threads)?;
    let steps = (options.seconds / options.dt).round().max(0.0) as u64;
    let batch = ((BATCH_S / options.dt).round() as u64).max(1);
    let started = Instant::now();
    let mut done = 0;
    while done < steps {
        let n = batch.min(steps - done);
        crowd.advance(n);
        done += n;
    }
    let wall_s = started.elapsed().as_secs_f64();
    let first = &crowd.runs[0];
    Ok(BenchReport {
        dof: first.world.model().nv(),
        bodies: first.character.body_count(),
        threads: crowd.threads(),
        fell: crowd.runs.iter().filter(|r| r.metrics().fell).count(),
        ..BenchReport::timed(options, steps, wall_s)
    })
}

/// Peak resident memory of this process, MB (10⁶ bytes): `VmHWM` of `/proc/self/status`;
/// `None` where that file does not exist or says nothing readable.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm(&status)
}

/// `VmHWM:  12345 kB` → 12.345 (MB).
fn parse_vm_hwm(status: &str) -> Option<f64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let mut words = line["VmHWM:".len()..].split_whitespace();
    let kb: f64 = words.next()?.parse().ok()?;
    (words.next() == Some("kB")).then_some(kb * 1024.0 / 1e6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crowd_steps_every_character_the_same_as_one_run_alone() {
        let anim = default_animation();
        let options = full_stack_options(1e-3);
        let mut crowd =
            Crowd::new(&anim.skeleton, &anim.clip, options.clone(), 3, 2).expect("a crowd");
        let mut alone = TrackRun::new(&anim.skeleton, &anim.clip, options).expect("a run");
        crowd.advance(50);
        for _ in 0..50 {
            alone.step();
        }
        let want = alone.world.state_hash();
        for run in &crowd.runs {
            assert_eq!(
                run.world.state_hash(),
                want,
                "independent and deterministic"
            );
            assert_eq!(run.metrics().steps, 50);
        }
        assert_eq!(crowd.threads(), 2);
    }

    #[test]
    fn bench_reports_consistent_figures() {
        let anim = default_animation();
        let options = BenchOptions {
            characters: 2,
            threads: 1,
            seconds: 0.02,
            dt: 1e-3,
        };
        let r = bench(&anim.skeleton, &anim.clip, &options).expect("runs");
        assert_eq!((r.steps, r.characters, r.threads), (20, 2, 1));
        assert!(r.dof > 30 && r.bodies > 10, "{r:?}");
        assert!(r.steps_per_s > 0.0, "{r:?}");
        assert!((r.us_per_step * r.steps_per_s - 1e6).abs() < 1e-3, "{r:?}");
        assert!((r.real_time_characters - r.steps_per_s * 2.0 * 1e-3).abs() < 1e-9);
        assert_eq!(r.fell, 0);
    }

    #[test]
    fn empty_crowds_are_refused() {
        let anim = default_animation();
        let options = full_stack_options(1e-3);
        for (n, t) in [(0, 1), (1, 0)] {
            assert!(matches!(
                Crowd::new(&anim.skeleton, &anim.clip, options.clone(), n, t),
                Err(CrowdError::Empty)
            ));
        }
    }

    #[test]
    fn vm_hwm_is_read_in_kilobytes() {
        let status = "Name:\tpuppetry\nVmPeak:\t  99 kB\nVmHWM:\t   12800 kB\nVmRSS:\t 1 kB\n";
        assert_eq!(parse_vm_hwm(status), Some(12800.0 * 1024.0 / 1e6));
        assert_eq!(parse_vm_hwm("VmHWM: lots\n"), None);
        assert_eq!(parse_vm_hwm("Name: x\n"), None);
    }
}
