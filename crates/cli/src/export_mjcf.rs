//! `puppetry export-mjcf`: a character with its tracking servos as MuJoCo MJCF.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use control::crowd;
use control::track::TrackRun;

/// Arguments of `puppetry export-mjcf`.
#[derive(clap::Args, Debug)]
pub struct ExportMjcfArgs {
    /// A clip (BVH, AMC) or skeleton (ASF) to build the character from, posed at its first
    /// frame (default: the built-in idle character).
    pub input: Option<PathBuf>,
    /// ASF skeleton for an AMC clip.
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// The MJCF file to write. Written atomically; never an input.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Simulation step written as MuJoCo's timestep, s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Servo stiffness per unit inertia k', 1/s² (default: a 12 Hz servo, 5685), as for
    /// `track`.
    #[arg(long)]
    pub stiffness: Option<f64>,
    /// Servo damping per unit inertia b', 1/s (default: critical damping).
    #[arg(long)]
    pub damping: Option<f64>,
}

/// Runs `puppetry export-mjcf`.
pub fn run(args: &ExportMjcfArgs) -> anyhow::Result<()> {
    if !(args.dt > 0.0 && args.dt.is_finite() && args.dt <= 0.1) {
        bail!(
            "--dt must be a positive step of at most 0.1 s, got {}",
            args.dt
        );
    }
    let mut options = crowd::full_stack_options(args.dt);
    options.tracking = crate::track::gains(args.stiffness, args.damping)?;
    let inputs: Vec<&Path> = args
        .input
        .as_deref()
        .into_iter()
        .chain(args.skeleton.as_deref())
        .collect();
    crate::files::check_output(&args.output, &inputs)?;
    let (anim, name) = match &args.input {
        Some(path) => (
            mocap::load_any(path, args.skeleton.as_deref())?.animation,
            path.display().to_string(),
        ),
        None => (crowd::default_animation(), "idle (built in)".to_string()),
    };
    let mut clip = anim.clip;
    if clip.num_frames() == 0 {
        // A skeleton without motion: its rest pose.
        clip = mocap::Clip::rest(&anim.skeleton, 2, 1.0 / 30.0);
    }
    let mut run = TrackRun::new(&anim.skeleton, &clip, options)
        .with_context(|| format!("{name}: cannot build a character"))?;
    let xml = control::mjcf::character_mjcf(&mut run)
        .with_context(|| format!("{name}: cannot export the character"))?;
    mocap::write_atomically(&args.output, xml.as_bytes())?;
    Ok(())
}
