//! `puppetry scenario table-tennis`: a character at a table returning seeded serves with a
//! paddle, the returns aimed at a third of the far half.

use std::path::PathBuf;

use anyhow::{Context, bail};
use control::table_tennis::{Aim, TableTennisOptions};

use crate::track::OnOff;

/// Arguments of `puppetry scenario table-tennis`.
#[derive(clap::Args, Debug)]
pub struct TableTennisArgs {
    /// Simulated seconds (a serve every 2 s from 1 s: 101 s is 50 serves).
    #[arg(long, default_value_t = 101.0)]
    seconds: f64,
    /// Seed of the serves.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where the returns are sent, as the player sees the far half.
    #[arg(long, value_enum, default_value = "centre")]
    aim: AimArg,
    /// Whether the player calibrates its swings from its own hits.
    #[arg(long, value_enum, default_value = "on")]
    learn: OnOff,
    /// A swing example (BVH on the table-tennis skeleton, its .keys with a paddle.r effector
    /// beside it) used for every ball instead of the shipped forehands and backhands.
    #[arg(long)]
    clip: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum AimArg {
    Left,
    Centre,
    Right,
}

/// Runs `puppetry scenario table-tennis`.
pub fn run(args: &TableTennisArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds >= 0.0) {
        bail!(
            "--seconds must be a non-negative number, got {}",
            args.seconds
        );
    }
    let swing = match &args.clip {
        Some(path) => {
            let (skeleton, example) = control::clip_library::ClipLibrary::load_example(path)?;
            // load_example fails without keys.
            let keys = example
                .keys
                .with_context(|| format!("{}: no keys", path.display()))?;
            Some((skeleton, example.clip, keys))
        }
        None => None,
    };
    let aim = match args.aim {
        AimArg::Left => Aim::Left,
        AimArg::Centre => Aim::Centre,
        AimArg::Right => Aim::Right,
    };
    let options = TableTennisOptions {
        seconds: args.seconds,
        seed: args.seed,
        aim,
        learn: args.learn == OnOff::On,
        swing,
        ..TableTennisOptions::default()
    };
    let r = control::table_tennis::table_tennis(&options).with_context(|| match &args.clip {
        Some(p) => format!("{}: cannot play with this swing", p.display()),
        None => "cannot set the table-tennis scenario up".to_string(),
    })?;
    if r.non_finite {
        bail!("the simulation became unstable (NaN)");
    }
    let [left, centre, right] = r.landed;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "seconds": r.seconds,
                "seed": args.seed,
                "aim": aim.name(),
                "serves": r.serves,
                "swings": r.swings,
                "hits": r.hits,
                "returns": r.returns,
                "in_aimed_third": r.in_aimed_third,
                "aimed_share": r.aimed_share(),
                "landed": { "left": left, "centre": centre, "right": right },
                "net_touches": r.net_touches,
                "mean_paddle_miss_m": r.mean_paddle_miss_m,
                "mean_hit_timing_s": r.mean_hit_timing_s,
                "health_resets": r.health_resets,
            })
        );
    } else {
        let m = |x: Option<f64>, unit: &str| {
            x.map_or_else(|| "-".to_string(), |v| format!("{v:.3} {unit}"))
        };
        println!(
            "{:.1} s, seed {}: {} serves, {} swings, {} hits, {} returns\n\
             aimed {}: {} in that third ({}); landed left {left}, centre {centre}, right {right}; \
             {} touched the net\n\
             closest ball to the paddle's centre: mean {}; hits {} after the plan on average",
            r.seconds,
            args.seed,
            r.serves,
            r.swings,
            r.hits,
            r.returns,
            aim.name(),
            r.in_aimed_third,
            r.aimed_share()
                .map_or_else(|| "-".to_string(), |s| format!("{:.0} %", 100.0 * s)),
            r.net_touches,
            m(r.mean_paddle_miss_m, "m"),
            m(r.mean_hit_timing_s, "s"),
        );
    }
    Ok(())
}
