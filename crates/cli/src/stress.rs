//! `puppetry stress`: seeded episodes of random settings, pokes and balls over clips, checked
//! every step (see `control::stress`).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use control::stress::{self, StressParams, StressReport};

/// Arguments of `puppetry stress`.
#[derive(clap::Args, Debug)]
pub struct StressArgs {
    /// Clips (.bvh, .amc with its CMU-named .asf beside it) or folders searched for them; none:
    /// the built-in idle clip.
    pub clips: Vec<PathBuf>,
    /// Episodes to run.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Simulated seconds per episode.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Seed of the episode draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads running episodes.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Most episodes and threads accepted (a typo guard).
const MAX_EPISODES: usize = 10_000_000;
const MAX_THREADS: usize = 1024;

/// The clip files under `path` (the file itself, or .bvh and .amc files in the folder and
/// below, sorted).
fn clip_files(path: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let meta = std::fs::metadata(path).with_context(|| format!("{}", path.display()))?;
    if !meta.is_dir() {
        out.push(path.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
        .with_context(|| format!("{}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if p.is_dir() {
            clip_files(&p, out)?;
        } else if ext == "bvh" || ext == "amc" {
            out.push(p);
        }
    }
    Ok(())
}

/// Runs `puppetry stress`.
pub fn run(args: &StressArgs) -> anyhow::Result<()> {
    if !(1..=MAX_EPISODES).contains(&args.episodes) {
        bail!(
            "--episodes must be between 1 and {MAX_EPISODES}, got {}",
            args.episodes
        );
    }
    if !(args.seconds > 0.0 && args.seconds <= 3600.0) {
        bail!(
            "--seconds must be a positive number of at most 3600, got {}",
            args.seconds
        );
    }
    if !(1..=MAX_THREADS).contains(&args.threads) {
        bail!(
            "--threads must be between 1 and {MAX_THREADS}, got {}",
            args.threads
        );
    }
    let mut files = Vec::new();
    for p in &args.clips {
        clip_files(p, &mut files)?;
    }
    if !args.clips.is_empty() && files.is_empty() {
        bail!("no .bvh or .amc clips in {}", args.clips[0].display());
    }
    let mut clips = Vec::new();
    for f in &files {
        let anim = mocap::load_any(f, None)?.animation;
        if anim.clip.num_frames() < 2 {
            bail!(
                "{}: the clip has fewer than two frames to track",
                f.display()
            );
        }
        clips.push(anim);
    }
    if clips.is_empty() {
        clips.push(control::crowd::default_animation());
    }
    let params = StressParams {
        seconds: args.seconds,
        ..StressParams::default()
    };
    let r = stress::run(&clips, args.episodes, args.seed, args.threads, &params)?;
    if args.json {
        println!("{}", json(&r, &files, args));
    } else {
        print_text(&r, &files, args);
    }
    if r.unrecovered > 0 {
        bail!(
            "{} of {} episodes went unrecovered (NaN, or an explosion the health check missed)",
            r.unrecovered,
            r.episodes
        );
    }
    Ok(())
}

fn clip_name(files: &[PathBuf], i: usize) -> String {
    files.get(i).map_or_else(
        || "idle (built in)".to_string(),
        |p| p.display().to_string(),
    )
}

fn json(r: &StressReport, files: &[PathBuf], args: &StressArgs) -> serde_json::Value {
    let notable: Vec<serde_json::Value> = r
        .notable
        .iter()
        .map(|e| {
            serde_json::json!({
                "episode": e.index,
                "clip": clip_name(files, e.clip),
                "health_resets": e.health_resets,
                "repeated_resets": e.repeated_resets,
                "first_reset": e.first_reset,
                "non_finite": e.non_finite,
                "explosions": e.explosions,
                "max_speed_m_s": e.max_speed_m_s,
            })
        })
        .collect();
    serde_json::json!({
        "episodes": r.episodes,
        "seconds": args.seconds,
        "seed": args.seed,
        "threads": args.threads,
        "clips": files.len().max(1),
        "steps": r.steps,
        "non_finite": r.non_finite,
        "unrecovered": r.unrecovered,
        "episodes_with_resets": r.episodes_with_resets,
        "reset_rate": r.episodes_with_resets as f64 / r.episodes.max(1) as f64,
        "health_resets": r.health_resets,
        "falls": r.falls,
        "props_parked": r.props_parked,
        "max_prop_speed_m_s": r.max_prop_speed_m_s,
        "max_speed_m_s": r.max_speed_m_s,
        "max_kinetic_energy_j_per_kg": r.max_kinetic_energy_j_per_kg,
        "build_errors": r.build_errors.len(),
        "hash": format!("{:016x}", r.hash),
        "wall_s": r.wall_s,
        "notable": notable,
    })
}

fn print_text(r: &StressReport, files: &[PathBuf], args: &StressArgs) {
    println!(
        "{} episodes of {} s over {} clip(s), seed {}, {} thread(s): {} steps in {:.1} s\n\
         non-finite {}, unrecovered {}, health resets {} in {} episodes ({:.2} %), falls {}, \
         props parked {}\n\
         largest body speed {:.1} m/s, largest kinetic energy {:.1} J/kg, state hash {:016x}",
        r.episodes,
        args.seconds,
        files.len().max(1),
        args.seed,
        args.threads,
        r.steps,
        r.wall_s,
        r.non_finite,
        r.unrecovered,
        r.health_resets,
        r.episodes_with_resets,
        100.0 * r.episodes_with_resets as f64 / r.episodes.max(1) as f64,
        r.falls,
        r.props_parked,
        r.max_speed_m_s,
        r.max_kinetic_energy_j_per_kg,
        r.hash
    );
    for e in &r.notable {
        println!(
            "  episode {} ({}): {} reset(s){}{}",
            e.index,
            clip_name(files, e.clip),
            e.health_resets,
            e.first_reset
                .as_ref()
                .map_or(String::new(), |s| format!(", first at {s}")),
            if e.unrecovered() { ", UNRECOVERED" } else { "" }
        );
    }
    for (i, e) in &r.build_errors {
        println!("  episode {i}: not built: {e}");
    }
}
