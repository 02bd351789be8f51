//! `puppetry bench`: the full controller stack on N characters in parallel, timed.

use std::path::PathBuf;

use anyhow::{Context, bail};
use control::crowd::{self, BenchOptions};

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
}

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
