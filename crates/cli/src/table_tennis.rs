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
    /// Where the returns are sent, as the player sees the far half (default centre; one
    /// player only).
    #[arg(long, value_enum)]
    aim: Option<AimArg>,
    /// One player returning machine serves, or two sharing a volley (the stretch: each
    /// return answered by the other player, aimed at the centre).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=2))]
    players: u8,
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
    if args.players == 2 {
        return volley(args);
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
        Some(AimArg::Left) => Aim::Left,
        Some(AimArg::Centre) | None => Aim::Centre,
        Some(AimArg::Right) => Aim::Right,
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

/// `--players 2`: the volley.
fn volley(args: &TableTennisArgs) -> anyhow::Result<()> {
    if args.clip.is_some() || args.aim.is_some() || args.learn == OnOff::Off {
        bail!("--clip, --aim and --learn off are for one player; a volley is aimed at the centre");
    }
    let options = control::table_tennis::volley::VolleyOptions {
        seconds: args.seconds,
        seed: args.seed,
        ..control::table_tennis::volley::VolleyOptions::default()
    };
    let r = control::table_tennis::volley::volley(&options)
        .context("cannot set the table-tennis volley up")?;
    if r.non_finite {
        bail!("the simulation became unstable (NaN)");
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "seconds": r.seconds,
                "seed": args.seed,
                "players": 2,
                "rallies": r.rallies,
                "hits": r.hits,
                "returns": r.returns,
                "longest_rally": r.longest_rally,
                "mean_rally": r.mean_rally,
                "health_resets": r.health_resets,
            })
        );
    } else {
        println!(
            "{:.1} s, seed {}: {} rallies; hits {} / {}, returns {} / {} (player 0 / 1); \
             longest rally {} returns, mean {}",
            r.seconds,
            args.seed,
            r.rallies,
            r.hits[0],
            r.hits[1],
            r.returns[0],
            r.returns[1],
            r.longest_rally,
            r.mean_rally
                .map_or_else(|| "-".to_string(), |m| format!("{m:.2}")),
        );
    }
    Ok(())
}
