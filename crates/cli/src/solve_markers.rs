//! `puppetry solve-markers`: optical marker trajectories (C3D, TRC) to a BVH clip, through the
//! marker solver of `control::marker_solve`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use control::marker_fit::{fit_template_skeleton, spread_frames};
use control::marker_set::MarkerSet;
use control::marker_solve::{MarkerSolver, SolveOptions, solver_character_params};
use mocap::BvhWriteOptions;

/// Arguments of `solve-markers`.
#[derive(clap::Args)]
pub struct SolveMarkersArgs {
    /// The marker file: .c3d or .trc.
    pub markers: PathBuf,
    /// The skeleton to solve onto (.asf or .bvh; its motion is ignored). Default: a humanoid
    /// fitted to the markers (five segment-group scales by least squares).
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// The marker set: one `NAME PART X Y Z` per line (default: the built-in Vicon / CMU set,
    /// `assets/markersets/cmu.txt`).
    #[arg(long)]
    pub markerset: Option<PathBuf>,
    /// Force body-part labels of the skeleton's joints, one `joint name = label` per line
    /// (`assets/markersets/cmu-asf.parts` for CMU ASF skeletons).
    #[arg(long)]
    pub parts: Option<PathBuf>,
    /// Frames to calibrate the landmark offsets on, comma-separated, 0-based (default: eight
    /// spread over the take).
    #[arg(long, value_delimiter = ',')]
    pub calibrate_frames: Vec<usize>,
    /// Calibrate instead on frames where the subject stands in the skeleton's rest pose (a
    /// T-pose static trial), comma-separated, 0-based: unbiased joint angles.
    #[arg(long, value_delimiter = ',', conflicts_with = "calibrate_frames")]
    pub tpose_frames: Vec<usize>,
    /// Keep the marker set's offsets as they are (no calibration).
    #[arg(long)]
    pub no_calibrate: bool,
    /// Scale the markers about the ground origin before solving (retargeting onto a
    /// character this many times the actor's size).
    #[arg(long, default_value_t = 1.0)]
    pub marker_scale: f64,
    /// Pull feet to the ground while a foot marker rests near it.
    #[arg(long)]
    pub foot_plants: bool,
    /// The output BVH. Written atomically; never an input.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn read_text(path: &Path, what: &str) -> anyhow::Result<String> {
    std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the {what}", path.display()))
}

/// The `solve-markers` command.
pub fn run(args: &SolveMarkersArgs) -> anyhow::Result<()> {
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext != "bvh" {
        bail!(
            "{}: unknown output format '{ext}': expected .bvh",
            args.output.display()
        );
    }
    if !(args.marker_scale.is_finite() && args.marker_scale > 0.0) {
        bail!(
            "--marker-scale: expected a positive number, found {}",
            args.marker_scale
        );
    }
    let inputs: Vec<&Path> = std::iter::once(args.markers.as_path())
        .chain(args.skeleton.as_deref())
        .chain(args.markerset.as_deref())
        .chain(args.parts.as_deref())
        .collect();
    crate::files::check_output(&args.output, &inputs)?;

    let data = mocap::load_markers(&args.markers)?;
    if data.num_frames() == 0 {
        bail!("{}: the file has no frames", args.markers.display());
    }
    let set = match &args.markerset {
        Some(path) => MarkerSet::parse(&read_text(path, "marker set")?)
            .map_err(|e| anyhow::anyhow!("{}:{e}", path.display()))?,
        None => MarkerSet::cmu(),
    };
    let mut params = solver_character_params();
    if let Some(parts) = &args.parts {
        params.overrides = control::anatomy::Overrides::parse(&read_text(parts, "part labels")?)
            .map_err(|e| anyhow::anyhow!("{}:{e}", parts.display()))?;
    }
    for (flag, list) in [
        ("--calibrate-frames", &args.calibrate_frames),
        ("--tpose-frames", &args.tpose_frames),
    ] {
        if let Some(&f) = list.iter().find(|&&f| f >= data.num_frames()) {
            bail!(
                "{flag}: frame {f} is past the last frame ({})",
                data.num_frames() - 1
            );
        }
    }
    let frames = if !args.calibrate_frames.is_empty() {
        args.calibrate_frames.clone()
    } else if !args.tpose_frames.is_empty() {
        args.tpose_frames.clone()
    } else {
        spread_frames(&data, 8)
    };
    let scaled_data;
    let fit_data = if args.marker_scale != 1.0 {
        scaled_data = control::marker_solve::scale_markers(&data, args.marker_scale, 0.0);
        &scaled_data
    } else {
        &data
    };
    let (skeleton, set, source) = match &args.skeleton {
        Some(path) => {
            let loaded = mocap::load_any(path, None)?;
            (loaded.animation.skeleton, set, path.display().to_string())
        }
        None => {
            let (skeleton, set, _) = fit_template_skeleton(fit_data, &set, &params, &frames)
                .with_context(|| format!("{}", args.markers.display()))?;
            (skeleton, set, "fitted to the markers".to_string())
        }
    };
    let options = SolveOptions {
        foot_plants: args.foot_plants,
        marker_scale: args.marker_scale,
        ..SolveOptions::default()
    };
    let mut solver = MarkerSolver::new(&skeleton, &params, &set, &data, options)
        .with_context(|| format!("{}", args.markers.display()))?;
    if !args.no_calibrate {
        if args.tpose_frames.is_empty() {
            solver.calibrate(fit_data, &frames);
        } else {
            let rest = control::joint_map::BodyPose::identity(solver.character.body_count());
            let known: Vec<_> = frames.iter().map(|&f| (f, rest.clone())).collect();
            solver.calibrate_at_poses(fit_data, &known);
        }
    }
    let solution = solver
        .solve(&data)
        .with_context(|| format!("{}", args.markers.display()))?;
    let text = mocap::write_bvh(&skeleton, &solution.clip, &BvhWriteOptions::default())
        .with_context(|| format!("{}", args.output.display()))?;
    mocap::write_atomically(&args.output, text.as_bytes())?;

    let r = &solution.report;
    if args.json {
        let report = serde_json::json!({
            "frames": r.frames,
            "markers": r.markers,
            "mean_marker_error_m": r.mean_marker_error_m,
            "max_marker_error_m": r.max_marker_error_m,
            "gaps_filled": r.gaps_filled,
            "max_joint_step_deg": r.max_joint_step_deg,
            "planted_samples": r.planted_samples,
            "frame_rate_hz": data.frame_rate_hz,
            "skeleton": source,
        });
        println!("{report}");
    } else {
        println!(
            "wrote {} ({} joints, {} frames at {} Hz; skeleton {source})",
            args.output.display(),
            skeleton.len(),
            r.frames,
            data.frame_rate_hz
        );
        println!(
            "{} markers bound, {} gaps filled; marker error mean {:.1} mm, max {:.1} mm; largest joint step {:.1}°",
            r.markers,
            r.gaps_filled,
            1000.0 * r.mean_marker_error_m,
            1000.0 * r.max_marker_error_m,
            r.max_joint_step_deg
        );
    }
    Ok(())
}
