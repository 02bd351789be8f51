//! `puppetry scenario push|impact|boxing|dance|table-tennis`: the idle character pushed or hit
//! by a ball, two characters sparring, a dance tracked full body, table-tennis returns
//! ([`crate::table_tennis`]).

use std::path::PathBuf;

use anyhow::{Context, bail};
use control::scenario::{self, Direction, Report, Setup, Target};

use crate::track::{AssistArg, BalanceArg, OnOff};

/// Arguments of `puppetry scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(clap::Subcommand, Debug)]
enum Kind {
    /// Push the standing idle character on the chest at t = 2 s (or --at); run 6 s (or
    /// --seconds).
    Push {
        /// Force, N.
        #[arg(long, default_value_t = 200.0)]
        force: f64,
        /// How long the push lasts, s.
        #[arg(long, default_value_t = 0.2)]
        duration: f64,
        /// Where the push comes from.
        #[arg(long, value_enum, default_value = "front")]
        direction: DirectionArg,
        #[command(flatten)]
        common: Common,
    },
    /// Push the idle character once for every direction and force (each push its own 6 s
    /// run, or --seconds) and print the grid: F fell, X stood after a health reset, R stood
    /// with the joints back within 1 s (issue 6's bar), r back later, u with the upper body
    /// back, o stood; then, per direction, the force up to which every push meets the bar.
    Sweep {
        /// Forces, N: `FROM:TO:STEP` (both ends included) or a comma-separated list.
        #[arg(long, default_value = "100:300:10")]
        forces: String,
        /// How long each push lasts, s.
        #[arg(long, default_value_t = 0.2)]
        duration: f64,
        /// Where the pushes come from, comma-separated.
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "front,back,left,right"
        )]
        directions: Vec<DirectionArg>,
        /// Threads running pushes.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        #[command(flatten)]
        common: Common,
    },
    /// Throw a ball at the standing idle character, arriving at t = 2 s (or --at); run 6 s (or
    /// --seconds).
    Impact {
        /// Ball mass, kg.
        #[arg(long, default_value_t = 1.0)]
        mass: f64,
        /// Ball speed, m/s.
        #[arg(long, default_value_t = 8.0)]
        speed: f64,
        /// What the ball is aimed at.
        #[arg(long, value_enum, default_value = "head")]
        target: TargetArg,
        #[command(flatten)]
        common: Common,
    },
    /// Two characters spar: seeded punches at the head or body, landing through contact.
    Boxing(BoxingArgs),
    /// A dance tracked full body with balance (the project's phrase, or --clip).
    Dance(DanceArgs),
    /// A character returns seeded table-tennis serves with a paddle, aimed left, centre or
    /// right.
    TableTennis(crate::table_tennis::TableTennisArgs),
}

/// Arguments of `puppetry scenario boxing`.
#[derive(clap::Args, Debug)]
struct BoxingArgs {
    /// Length of the bout, s.
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Seed of the punch choices and timings.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Distance between the two characters, m.
    #[arg(long, default_value_t = 0.85)]
    distance: f64,
    /// The gain scheduler (softens the bodies hit, then brings their gains back).
    #[arg(long, value_enum, default_value = "on")]
    scheduler: OnOff,
    /// Foot glue (holds stance feet where they landed).
    #[arg(long, value_enum, default_value = "on")]
    glue: OnOff,
    /// Punches aimed at the opponent by IK (on), or the clips' own paths (off).
    #[arg(long, value_enum, default_value = "on")]
    aim: OnOff,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Arguments of `puppetry scenario dance`.
#[derive(clap::Args, Debug)]
struct DanceArgs {
    /// The clip: BVH, or AMC (with --skeleton, or its CMU-named ASF beside it); default the
    /// project's dance phrase.
    #[arg(long)]
    clip: Option<PathBuf>,
    /// ASF skeleton for an AMC clip.
    #[arg(long)]
    skeleton: Option<PathBuf>,
    /// Simulated seconds (default: the clip's duration).
    #[arg(long)]
    seconds: Option<f64>,
    /// Balance control of the centre of mass over the feet.
    #[arg(long, value_enum, default_value = "virtual")]
    balance: BalanceArg,
    /// Assists: hand of God, foot glue, both, or none.
    #[arg(long, value_enum, default_value = "none")]
    assist: AssistArg,
    /// How the glue holds a foot: springs at the sole's corners, or welded, the whole foot
    /// following the mocap's (see `track --help`); dances default to the weld.
    #[arg(long, value_enum, default_value = "weld")]
    glue: crate::track::GlueArg,
    /// Write the normalised COM trace as CSV: t_s, then s and p of the mocap and of the
    /// simulation, then the support margin.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct Common {
    /// The gain scheduler (softens the bodies hit, then brings their gains back).
    #[arg(long, value_enum, default_value = "on")]
    scheduler: crate::track::OnOff,
    /// Foot glue allowed.
    #[arg(long)]
    glue: bool,
    /// The balance's stabilizer (see `track --help`).
    #[arg(long, value_enum, default_value = "on")]
    stabilizer: crate::track::OnOff,
    /// Capture steps: a foot steps under the capture point when the ankles cannot hold the
    /// body.
    #[arg(long, value_enum, default_value = "on")]
    stepping: crate::track::OnOff,
    /// With capture steps, return steps: once the body is quiet, a foot steps back beside the
    /// other as the mocap has it, and the joints go back to the mocap's (feet within 8 cm of
    /// the mocap's placement need none; only where the weight has at most 8 cm to move over
    /// the other foot across the facing direction and 12 cm along it; off: the feet stay
    /// where the capture steps put them, held).
    #[arg(long, value_enum, default_value = "on")]
    return_steps: crate::track::OnOff,
    /// With capture steps, closing steps: after a first capture step forward (a push from
    /// behind), the other foot steps at once beside it as the mocap has the feet, if the body
    /// is caught there (off: it waits for the body to be quiet and a return step).
    #[arg(long, value_enum, default_value = "on")]
    close_steps: crate::track::OnOff,
    /// Length of the run (of each run in a sweep), s: from 3 (the act at 2 s and the bar's
    /// second after it; a second after --at) to 600. A longer run shows whether a character
    /// standing at 6 s stays up.
    #[arg(long, default_value_t = scenario::SCENARIO_S)]
    seconds: f64,
    /// When the push comes or the ball arrives (every push of a sweep), s: 2 or later. The
    /// idle clip sways, and the same push at another instant can end otherwise.
    #[arg(long, default_value_t = scenario::ACT_AT_S)]
    at: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum DirectionArg {
    Front,
    Back,
    Left,
    Right,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum TargetArg {
    Head,
    Chest,
    Arm,
}

/// Runs `puppetry scenario`.
pub fn run(args: &ScenarioArgs) -> anyhow::Result<()> {
    let positive = |x: f64| x > 0.0 && x.is_finite();
    let (report, common) = match &args.kind {
        Kind::Boxing(b) => return boxing(b),
        Kind::Dance(d) => return dance(d),
        Kind::TableTennis(t) => return crate::table_tennis::run(t),
        Kind::Sweep {
            forces,
            duration,
            directions,
            threads,
            common,
        } => {
            let forces = parse_forces(forces)?;
            let directions: Vec<Direction> = directions.iter().map(|&d| to_direction(d)).collect();
            if let Some(twice) = directions
                .iter()
                .enumerate()
                .find(|&(i, d)| directions[..i].contains(d))
            {
                bail!("--directions: {} is given twice", twice.1.name());
            }
            if !(1..=MAX_THREADS).contains(threads) {
                bail!("--threads must be between 1 and {MAX_THREADS}, got {threads}");
            }
            let cells =
                scenario::push_sweep(&setup(common), &forces, *duration, &directions, *threads)?;
            if cells.iter().any(|c| c.report.non_finite) {
                bail!("the simulation became unstable (NaN)");
            }
            print_sweep(&cells, &forces, &directions, common.json);
            return Ok(());
        }
        Kind::Push {
            force,
            duration,
            direction,
            common,
        } => {
            if !(force.is_finite() && *force >= 0.0 && positive(*duration)) {
                bail!(
                    "--force must be a non-negative number of newtons and --duration a positive number of seconds"
                );
            }
            (
                scenario::push(&setup(common), *force, *duration, to_direction(*direction))?,
                common,
            )
        }
        Kind::Impact {
            mass,
            speed,
            target,
            common,
        } => {
            if !positive(*mass) || !positive(*speed) {
                bail!("--mass and --speed must be positive numbers");
            }
            let target = match target {
                TargetArg::Head => Target::Head,
                TargetArg::Chest => Target::Chest,
                TargetArg::Arm => Target::Arm,
            };
            (
                scenario::impact(&setup(common), *mass, *speed, target)?,
                common,
            )
        }
    };
    if report.non_finite {
        bail!("the simulation became unstable (NaN)");
    }
    print(&report, common.json);
    Ok(())
}

fn to_direction(d: DirectionArg) -> Direction {
    match d {
        DirectionArg::Front => Direction::Front,
        DirectionArg::Back => Direction::Back,
        DirectionArg::Left => Direction::Left,
        DirectionArg::Right => Direction::Right,
    }
}

/// Most forces one `--forces` gives.
const MAX_FORCES: usize = 1000;
/// Most threads `--threads` takes (a typo guard).
const MAX_THREADS: usize = 1024;

/// `FROM:TO:STEP` (both ends included, at most [`MAX_FORCES`] values) or `A,B,C`, in newtons.
fn parse_forces(text: &str) -> anyhow::Result<Vec<f64>> {
    let number = |s: &str| -> anyhow::Result<f64> {
        let x: f64 = s
            .trim()
            .parse()
            .with_context(|| format!("--forces: expected a number of newtons, found {s:?}"))?;
        if !(x.is_finite() && x >= 0.0) {
            bail!("--forces: expected a non-negative number of newtons, found {s:?}");
        }
        // `-0` is 0.
        Ok(x.abs())
    };
    let parts: Vec<&str> = text.split(':').collect();
    match parts[..] {
        [from, to, step] => {
            let (from, to, step) = (number(from)?, number(to)?, number(step)?);
            // Counted in steps so the end is not lost to rounding, and kept within TO.
            let steps = (to - from) / step + 1e-9;
            if step <= 0.0 || to < from || steps >= MAX_FORCES as f64 {
                bail!(
                    "--forces FROM:TO:STEP needs FROM ≤ TO and a positive STEP giving at most {MAX_FORCES} forces, found {text:?}"
                );
            }
            let n = steps.floor() as usize;
            Ok((0..=n).map(|i| (from + step * i as f64).min(to)).collect())
        }
        [list] => {
            let forces: Vec<f64> = list.split(',').map(number).collect::<anyhow::Result<_>>()?;
            if forces.len() > MAX_FORCES {
                bail!(
                    "--forces: at most {MAX_FORCES} forces, found {}",
                    forces.len()
                );
            }
            Ok(forces)
        }
        _ => bail!("--forces: expected FROM:TO:STEP or a comma-separated list, found {text:?}"),
    }
}

fn print_sweep(
    cells: &[scenario::SweepCell],
    forces: &[f64],
    directions: &[Direction],
    json: bool,
) {
    let stood = cells.iter().filter(|c| c.stood()).count();
    let count = |m: char| cells.iter().filter(|c| c.mark() == m).count();
    // Per direction: the force up to which the bar holds, and whether no push missed it.
    let holds: Vec<(Direction, Option<f64>, bool)> = directions
        .iter()
        .map(|&d| {
            let all = cells
                .iter()
                .filter(|c| c.direction == d)
                .all(scenario::SweepCell::meets_bar);
            (d, scenario::bar_holds_up_to(cells, d), all)
        })
        .collect();
    if json {
        let rows: Vec<serde_json::Value> = cells
            .iter()
            .map(|c| {
                let r = &c.report;
                serde_json::json!({
                    "direction": c.direction.name(),
                    "force_n": c.force_n,
                    "mark": c.mark().to_string(),
                    "fell": r.fell,
                    "max_deflection_deg": r.max_deflection_deg,
                    "recovery_s": r.recovery_s,
                    "upper_recovery_s": r.upper_recovery_s,
                    "steps": r.steps,
                    "return_steps": r.return_steps,
                    "closing_steps": r.closing_steps,
                    "turn_deg": r.turn_deg,
                    "health_resets": r.health_resets,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "pushes": cells.len(),
                "stood": stood,
                "recovered": count('R') + count('r'),
                "within_bar": count('R'),
                "upper_recovered": count('u'),
                "bar_holds_up_to_n": holds
                    .iter()
                    .map(|(d, f, _)| (d.name().to_string(), serde_json::json!(f)))
                    .collect::<serde_json::Map<_, _>>(),
                // Whether every push of the direction met it: the figure above is then only
                // the hardest push tried, not a limit.
                "bar_all_met": holds
                    .iter()
                    .map(|(d, _, all)| (d.name().to_string(), serde_json::json!(all)))
                    .collect::<serde_json::Map<_, _>>(),
                "cells": rows,
            })
        );
        return;
    }
    let labels: Vec<String> = forces.iter().map(|f| format!("{f}")).collect();
    let w = labels.iter().map(String::len).max().unwrap_or(1).max(4);
    let mut head = format!("{:<6}", "N");
    for l in &labels {
        head += &format!(" {l:>w$}");
    }
    println!("{head}");
    for (d, row) in directions.iter().zip(cells.chunks(forces.len().max(1))) {
        let mut line = format!("{:<6}", d.name());
        for c in row {
            line += &format!(" {:>w$}", c.mark());
        }
        println!("{line}");
    }
    println!(
        "stood {stood} of {} (R {}, r {}, u {}, o {}), fell {}, health resets {}",
        cells.len(),
        count('R'),
        count('r'),
        count('u'),
        count('o'),
        count('F'),
        count('X')
    );
    let holds: Vec<String> = holds
        .iter()
        .map(|(d, f, all)| match (f, all) {
            (Some(f), true) => format!("{} {f} N (all met it)", d.name()),
            (Some(f), false) => format!("{} {f} N", d.name()),
            (None, _) => format!("{} none", d.name()),
        })
        .collect();
    println!(
        "every push meets the bar (no fall or health reset, joints back within {} s) up to: {}",
        scenario::RECOVERY_BAR_S,
        holds.join(", ")
    );
}

fn setup(common: &Common) -> Setup {
    Setup {
        scheduler: (common.scheduler == crate::track::OnOff::On)
            .then(control::reactions::SchedulerParams::default),
        glue: common.glue,
        stabilizer: common.stabilizer == crate::track::OnOff::On,
        stepping: common.stepping == crate::track::OnOff::On,
        return_steps: common.return_steps == crate::track::OnOff::On,
        close_steps: common.close_steps == crate::track::OnOff::On,
        seconds: common.seconds,
        act_at_s: common.at,
    }
}

fn print(r: &Report, json: bool) {
    let events: Vec<serde_json::Value> = r
        .events
        .iter()
        .map(|e| serde_json::json!({ "event": e.name(), "t": e.time() }))
        .collect();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "fell": r.fell,
                "max_deflection_deg": r.max_deflection_deg,
                "recovery_s": r.recovery_s,
                "upper_recovery_s": r.upper_recovery_s,
                "rest_s": r.rest_s,
                "impacts": r.impacts,
                "health_resets": r.health_resets,
                "steps": r.steps,
                "return_steps": r.return_steps,
                "closing_steps": r.closing_steps,
                "turn_deg": r.turn_deg,
                "sim_seconds": r.sim_seconds,
                "events": events,
            })
        );
    } else {
        println!(
            "fell: {}\nlargest trunk tilt {:.1}°\nrecovery {}\nupper body back {}\nat rest {}\nhealth resets {}\ncapture steps {} ({} closing)\nreturn steps {}\nturned {:+.1}° from the reference\n{} impacts; events: {}",
            r.fell,
            r.max_deflection_deg,
            r.recovery_s
                .map_or_else(|| "never".to_string(), |s| format!("{s:.2} s")),
            r.upper_recovery_s
                .map_or_else(|| "never".to_string(), |s| format!("{s:.2} s")),
            r.rest_s
                .map_or_else(|| "-".to_string(), |s| format!("{s:.2} s after the fall")),
            r.health_resets,
            r.steps,
            r.closing_steps,
            r.return_steps,
            r.turn_deg,
            r.impacts,
            r.events
                .iter()
                .map(|e| format!("{} at {:.2} s", e.name(), e.time()))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

fn boxing(args: &BoxingArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds >= 0.0) {
        bail!(
            "--seconds must be a non-negative number, got {}",
            args.seconds
        );
    }
    let defaults = control::boxing::BoxingOptions::default();
    let options = control::boxing::BoxingOptions {
        seconds: args.seconds,
        seed: args.seed,
        distance_m: args.distance,
        scheduler: defaults.scheduler.filter(|_| args.scheduler == OnOff::On),
        glue: args.glue == OnOff::On,
        aim: args.aim == OnOff::On,
        ..defaults
    };
    let r = control::boxing::boxing(&options)?;
    if r.non_finite {
        bail!("the simulation became unstable (NaN)");
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "seconds": r.seconds,
                "seed": args.seed,
                "punches": r.punches,
                "hits": r.hits,
                "head_hits": r.head_hits,
                "blocked": r.blocked,
                "falls": r.falls,
                "mean_recovery_s": r.mean_recovery_s,
                "max_recovery_s": r.max_recovery_s,
                "mean_pose_recovery_s": r.mean_pose_recovery_s,
                "max_pose_recovery_s": r.max_pose_recovery_s,
                "unrecovered": r.unrecovered,
                "pending": r.pending,
            })
        );
    } else {
        let s = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |s| format!("{s:.2} s"));
        println!(
            "{:.1} s, seed {}: {} punches, {} hits ({} to the head), {} blocked, {} falls\n\
             recovery after a hit: mean {}, longest {}; {} not recovered within {} s, {} pending\n\
             the pose (joint RMS) back: mean {}, longest {}",
            r.seconds,
            args.seed,
            r.punches,
            r.hits,
            r.head_hits,
            r.blocked,
            r.falls,
            s(r.mean_recovery_s),
            s(r.max_recovery_s),
            r.unrecovered,
            control::boxing::RECOVERY_LIMIT_S,
            r.pending,
            s(r.mean_pose_recovery_s),
            s(r.max_pose_recovery_s)
        );
    }
    Ok(())
}

fn dance(args: &DanceArgs) -> anyhow::Result<()> {
    if let Some(s) = args.seconds
        && !(s >= 0.0 && s.is_finite())
    {
        bail!("--seconds must be a non-negative number, got {s}");
    }
    if let Some(trace) = &args.trace {
        let inputs: Vec<&std::path::Path> = args
            .clip
            .iter()
            .chain(&args.skeleton)
            .map(PathBuf::as_path)
            .collect();
        crate::files::check_output(trace, &inputs)?;
    }
    let (anim, name) = match &args.clip {
        Some(path) => {
            let loaded = mocap::load_any(path, args.skeleton.as_deref())?;
            (loaded.animation, path.display().to_string())
        }
        None => (control::dance::dance_phrase(), "dance phrase".to_string()),
    };
    if anim.clip.num_frames() == 0 {
        bail!("{name}: the clip has no frames to track");
    }
    let options = control::dance::DanceOptions {
        seconds: args.seconds,
        balance: matches!(args.balance, BalanceArg::Virtual),
        glue: matches!(args.assist, AssistArg::Glue | AssistArg::Both).then(|| args.glue.params()),
        hand_of_god: matches!(args.assist, AssistArg::HandOfGod | AssistArg::Both),
        ..control::dance::DanceOptions::default()
    };
    let r = control::dance::dance(&anim.skeleton, &anim.clip, &options)
        .with_context(|| format!("{name}: cannot build a character"))?;
    let m = &r.metrics;
    if m.non_finite {
        bail!("the simulation became unstable (NaN)");
    }
    if let Some(path) = &args.trace {
        use std::fmt::Write;
        let mut csv =
            String::from("t_s,com_s_mocap,com_p_mocap,com_s_sim,com_p_sim,support_margin_m\n");
        let num = |x: Option<f64>| {
            x.filter(|x| x.is_finite())
                .map(|x| format!("{x:.5}"))
                .unwrap_or_default()
        };
        for c in &r.trace {
            let (a, b) = (c.reference.map(|v| v.x), c.reference.map(|v| v.y));
            let (d, e) = (c.simulated.map(|v| v.x), c.simulated.map(|v| v.y));
            // Writing into a String cannot fail.
            let _ = writeln!(
                csv,
                "{:.4},{},{},{},{},{}",
                c.t,
                num(a),
                num(b),
                num(d),
                num(e),
                num(Some(c.support_margin_m))
            );
        }
        mocap::write_atomically(path, csv.as_bytes())?;
    }
    let min_margin = r
        .trace
        .iter()
        .map(|c| c.support_margin_m)
        .filter(|x| x.is_finite())
        .reduce(f64::min);
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "clip": name,
                "sim_seconds": m.sim_seconds,
                "fell": m.fell,
                "fall_time_s": m.fall_time_s,
                "joint_rms_deg": m.joint_rms_deg,
                "upper_joint_rms_deg": m.upper_joint_rms_deg,
                "com_rms_m": m.com_rms_m,
                "root_rms_m": m.root_rms_m,
                "assist_mean_n": m.assist_mean_n,
                "assist_max_n": m.assist_max_n,
                "balance_mean_nm": m.balance_mean_nm,
                "foot_slide_m": m.foot_slide_m,
                "min_support_margin_m": min_margin,
                "health_resets": m.health_resets,
            })
        );
    } else {
        println!(
            "{name}: {:.2} s full body\nfell: {}{}\njoint RMS {:.2}°, upper body {:.2}°, COM {:.3} m, root {:.3} m\n\
             assist: mean {:.1} N, max {:.1} N; balance torque mean {:.1} N·m; foot slide {:.3} m",
            m.sim_seconds,
            m.fell,
            m.fall_time_s
                .map(|t| format!(" at {t:.2} s"))
                .unwrap_or_default(),
            m.joint_rms_deg,
            m.upper_joint_rms_deg,
            m.com_rms_m,
            m.root_rms_m,
            m.assist_mean_n,
            m.assist_max_n,
            m.balance_mean_nm,
            m.foot_slide_m
        );
    }
    Ok(())
}
