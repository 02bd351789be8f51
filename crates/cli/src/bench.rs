//! `puppetry bench`: the full controller stack on N characters in parallel, timed; with
//! `--lod`, a crowd whose untouched characters sleep (play their mocap kinematically), timed
//! against simulating everyone.

use std::path::PathBuf;

use anyhow::{Context, bail};
use control::crowd::{self, BenchOptions};
use control::lod::{self, LodBenchOptions, LodParams};

/// Arguments of `puppetry bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Independent characters, each in its own world.
    #[arg(long, default_value_t = 1)]
    pub characters: usize,
    /// Threads stepping them.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Simulated seconds per character.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Simulation step, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// The clip the characters track (default: the built-in idle clip, assets/idle.bvh).
    #[arg(long)]
    pub clip: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Level of detail: characters sleep (play the clip kinematically) until a ball thrown at
    /// them comes near, and go back to sleep once settled; reports the speed-up over
    /// simulating everyone in the same scene, measured in the same run (interleaved).
    #[arg(long)]
    pub lod: bool,
    /// With --lod: balls thrown at each character per second, on average [default: 0.1].
    #[arg(long)]
    pub touch_rate: Option<f64>,
    /// With --lod: seed of the throws [default: 1].
    #[arg(long)]
    pub seed: Option<u64>,
    /// With --lod: simulated seconds of the everyone-simulated baseline [default: 2, at most
    /// --seconds].
    #[arg(long)]
    pub baseline_seconds: Option<f64>,
}

/// Most balls per character per second accepted by --touch-rate.
const MAX_TOUCH_RATE: f64 = 1000.0;

/// Most characters and threads accepted (a typo guard, not a limit of the library).
const MAX_CHARACTERS: usize = 100_000;
const MAX_THREADS: usize = 1024;

/// Runs `puppetry bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if !(args.dt > 0.0 && args.dt.is_finite() && args.dt <= 0.1) {
        bail!(
            "--dt must be a positive step of at most 0.1 s, got {}",
            args.dt
        );
    }
    if !(args.seconds >= 0.0 && args.seconds.is_finite()) {
        bail!(
            "--seconds must be a non-negative number, got {}",
            args.seconds
        );
    }
    if !(1..=MAX_CHARACTERS).contains(&args.characters) {
        bail!(
            "--characters must be between 1 and {MAX_CHARACTERS}, got {}",
            args.characters
        );
    }
    if !(1..=MAX_THREADS).contains(&args.threads) {
        bail!(
            "--threads must be between 1 and {MAX_THREADS}, got {}",
            args.threads
        );
    }
    if !args.lod {
        for (given, flag) in [
            (args.touch_rate.is_some(), "--touch-rate"),
            (args.seed.is_some(), "--seed"),
            (args.baseline_seconds.is_some(), "--baseline-seconds"),
        ] {
            if given {
                bail!("{flag} needs --lod");
            }
        }
    }
    if let Some(r) = args.touch_rate
        && !(0.0..=MAX_TOUCH_RATE).contains(&r)
    {
        bail!("--touch-rate must be between 0 and {MAX_TOUCH_RATE} per second, got {r}");
    }
    if let Some(s) = args.baseline_seconds
        && !(s >= 0.0 && s.is_finite())
    {
        bail!("--baseline-seconds must be a non-negative number, got {s}");
    }
    let (anim, name) = match &args.clip {
        Some(path) => (
            mocap::load_any(path, None)?.animation,
            path.display().to_string(),
        ),
        None => (crowd::default_animation(), "idle (built in)".to_string()),
    };
    if anim.clip.num_frames() == 0 {
        bail!("{name}: the clip has no frames to track");
    }
    let options = BenchOptions {
        characters: args.characters,
        threads: args.threads,
        seconds: args.seconds,
        dt: args.dt,
    };
    if args.lod {
        return run_lod(args, &anim, &name, options);
    }
    let r = crowd::bench(&anim.skeleton, &anim.clip, &options)
        .with_context(|| format!("{name}: cannot set up the benchmark"))?;
    let peak_rss_mb = crowd::peak_rss_mb();
    if args.json {
        let report = serde_json::json!({
            "dof": r.dof,
            "bodies": r.bodies,
            "characters": r.characters,
            "threads": r.threads,
            "dt": r.dt,
            "steps_per_s": r.steps_per_s,
            "us_per_step": r.us_per_step,
            "real_time_characters": r.real_time_characters,
            "peak_rss_mb": peak_rss_mb,
        });
        println!("{report}");
        if r.fell > 0 {
            eprintln!("warning: {} character(s) fell", r.fell);
        }
    } else {
        println!(
            "{name}: {} character(s) of {} bodies, {} DoF, full mode with balance and ground \
             contact, {} thread(s), dt = {} s, {} steps each\n\
             {:.0} steps/s per character ({:.2} µs per step of the crowd)\n\
             {:.1} characters in real time at this dt on {} thread(s)\n\
             peak memory {}{}",
            r.characters,
            r.bodies,
            r.dof,
            r.threads,
            r.dt,
            r.steps,
            r.steps_per_s,
            r.us_per_step,
            r.real_time_characters,
            r.threads,
            peak_rss_mb.map_or("unknown".to_string(), |m| format!("{m:.1} MB")),
            if r.fell > 0 {
                format!("\nwarning: {} character(s) fell", r.fell)
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// `puppetry bench --lod`.
fn run_lod(
    args: &BenchArgs,
    anim: &mocap::Animation,
    name: &str,
    bench: BenchOptions,
) -> anyhow::Result<()> {
    let defaults = LodParams::default();
    let options = LodBenchOptions {
        bench,
        lod: LodParams {
            touch_rate_per_s: args.touch_rate.unwrap_or(defaults.touch_rate_per_s),
            seed: args.seed.unwrap_or(defaults.seed),
            ..defaults
        },
        baseline_seconds: args
            .baseline_seconds
            .unwrap_or(DEFAULT_BASELINE_S)
            .min(args.seconds),
    };
    let r = lod::bench_lod(&anim.skeleton, &anim.clip, &options)
        .with_context(|| format!("{name}: cannot set up the benchmark"))?;
    let peak_rss_mb = crowd::peak_rss_mb();
    let (l, f) = (&r.lod, &r.full);
    if args.json {
        let report = serde_json::json!({
            "dof": l.dof,
            "bodies": l.bodies,
            "characters": l.characters,
            "threads": l.threads,
            "dt": l.dt,
            "steps_per_s": l.steps_per_s,
            "us_per_step": l.us_per_step,
            "real_time_characters": l.real_time_characters,
            "peak_rss_mb": peak_rss_mb,
            "lod": true,
            "touch_rate": options.lod.touch_rate_per_s,
            "seed": options.lod.seed,
            "simulated_fraction": r.simulated_fraction,
            "throws": r.throws,
            "wakes": r.wakes,
            "sleeps": r.sleeps,
            "fell": l.fell,
            "baseline_seconds": options.baseline_seconds,
            "full_steps_per_s": f.steps_per_s,
            "full_us_per_step": f.us_per_step,
            "full_real_time_characters": f.real_time_characters,
            "speedup_over_full": r.speedup_over_full,
        });
        println!("{report}");
    } else {
        println!(
            "{name}: {} character(s) of {} bodies, {} DoF, full mode with balance and ground \
             contact, level of detail, {} thread(s), dt = {} s, {} steps each\n\
             {} ball(s) thrown ({} per character per second on average, seed {}): {} wake(s), \
             {} sleep(s), {:.1} % of the character-steps simulated\n\
             {:.0} steps/s per character ({:.2} µs per step of the crowd)\n\
             {:.1} characters in real time at this dt on {} thread(s)\n\
             everyone simulated ({} steps, interleaved): {:.0} steps/s, {:.1} characters in real time\n\
             speed-up over simulating everyone: {:.2}×\n\
             peak memory {}",
            l.characters,
            l.bodies,
            l.dof,
            l.threads,
            l.dt,
            l.steps,
            r.throws,
            options.lod.touch_rate_per_s,
            options.lod.seed,
            r.wakes,
            r.sleeps,
            100.0 * r.simulated_fraction,
            l.steps_per_s,
            l.us_per_step,
            l.real_time_characters,
            l.threads,
            f.steps,
            f.steps_per_s,
            f.real_time_characters,
            r.speedup_over_full,
            peak_rss_mb.map_or("unknown".to_string(), |m| format!("{m:.1} MB")),
        );
    }
    if l.fell > 0 {
        eprintln!("warning: {} character(s) fell", l.fell);
    }
    Ok(())
}

/// Simulated seconds of the --lod baseline by default.
const DEFAULT_BASELINE_S: f64 = 2.0;
