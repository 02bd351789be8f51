//! `puppetry scenario push|impact`: the idle character pushed or hit by a ball.

use anyhow::bail;
use control::scenario::{self, Direction, Report, Setup, Target};

/// Arguments of `puppetry scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(clap::Subcommand, Debug)]
enum Kind {
    /// Push the standing idle character on the chest at t = 2 s; run 6 s.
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
    /// Throw a ball at the standing idle character, arriving at t = 2 s; run 6 s.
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
}

#[derive(clap::Args, Debug)]
struct Common {
    /// The gain scheduler (softens the bodies hit, then brings their gains back).
    #[arg(long, value_enum, default_value = "on")]
    scheduler: crate::track::OnOff,
    /// Foot glue allowed.
    #[arg(long)]
    glue: bool,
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
            let direction = match direction {
                DirectionArg::Front => Direction::Front,
                DirectionArg::Back => Direction::Back,
                DirectionArg::Left => Direction::Left,
                DirectionArg::Right => Direction::Right,
            };
            (
                scenario::push(&setup(common), *force, *duration, direction)?,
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

fn setup(common: &Common) -> Setup {
    Setup {
        scheduler: (common.scheduler == crate::track::OnOff::On)
            .then(control::reactions::SchedulerParams::default),
        glue: common.glue,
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
                "impacts": r.impacts,
                "events": events,
            })
        );
    } else {
        println!(
            "fell: {}\nlargest trunk tilt {:.1}°\nrecovery {}\n{} impacts; events: {}",
            r.fell,
            r.max_deflection_deg,
            r.recovery_s
                .map_or_else(|| "never".to_string(), |s| format!("{s:.2} s")),
            r.impacts,
            r.events
                .iter()
                .map(|e| format!("{} at {:.2} s", e.name(), e.time()))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}
