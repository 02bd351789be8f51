//! `puppetry`: headless commands over the Puppetry libraries.
//!
//! A thin shell: argument handling here, one module per command, the work in the libraries.
//! Every failure prints one line on stderr (`error: FILE:LINE:COLUMN: what`) and exits with 2.

mod bench;
mod convert;
mod export_mjcf;
mod files;
mod inspect;
mod scenario;
mod solve_markers;
mod stress;
mod table_tennis;
mod track;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Physically simulated characters that follow motion capture.
#[derive(Parser)]
#[command(name = "puppetry", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a motion file (BVH, ASF/AMC): format, joints, channels, frames, timing and the
    /// standing height of the rest pose in metres.
    Inspect {
        /// The file: .bvh, .amc (with its skeleton) or .asf.
        file: PathBuf,
        /// The ASF skeleton of an AMC file (default: CMU naming, `05_02.amc` → `05.asf`).
        #[arg(long)]
        skeleton: Option<PathBuf>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Convert BVH, ASF/AMC or glTF to BVH (in the source's units and rotation orders) or to
    /// glTF (`.gltf` with an embedded buffer, or `.glb`).
    Convert {
        /// The input: .bvh or .amc (with its skeleton).
        input: PathBuf,
        /// The ASF skeleton of an AMC input (default: CMU naming).
        #[arg(long)]
        skeleton: Option<PathBuf>,
        /// The output file (.bvh, .gltf or .glb). Written atomically; never the input itself.
        #[arg(short, long)]
        output: PathBuf,
        /// Digits after the decimal point (default: shortest exact).
        #[arg(long)]
        decimals: Option<u8>,
    },
    /// Build a character from the clip's skeleton and track the clip with PD servos.
    Track(track::TrackArgs),
    /// Push the idle character, or throw a ball at it, and report how it reacts.
    Scenario(scenario::ScenarioArgs),
    /// Solve optical marker trajectories (C3D or TRC) to a BVH clip: marker springs pull
    /// landmarks of a damped skeleton (Zordan & Horst 2003).
    SolveMarkers(solve_markers::SolveMarkersArgs),
    /// Time the full controller stack (full mode, balance, ground contact) on N copies of the
    /// default character stepped in parallel.
    Bench(bench::BenchArgs),
    /// Export a character (built from a clip or skeleton, or the default one) with its
    /// tracking servos as MuJoCo MJCF, with the ground plane and contact.
    ExportMjcf(export_mjcf::ExportMjcfArgs),
    /// Run seeded stress episodes: clips tracked with random settings, pokes up to 3000 N and
    /// ball impacts, every step checked for NaN, runaway speeds and energy, health resets
    /// counted.
    Stress(stress::StressArgs),
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // A usage error is one line too: clap's first, without its tips and usage.
            let text = e.render().to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("error");
            let line = line.strip_prefix("error: ").unwrap_or(line);
            eprintln!("error: {line} (see --help)");
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        Command::Inspect {
            file,
            skeleton,
            json,
        } => inspect::run(&file, skeleton.as_deref(), json),
        Command::Convert {
            input,
            skeleton,
            output,
            decimals,
        } => convert::run(&input, skeleton.as_deref(), &output, decimals),
        Command::Track(args) => track::run(&args),
        Command::Scenario(args) => scenario::run(&args),
        Command::SolveMarkers(args) => solve_markers::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::ExportMjcf(args) => export_mjcf::run(&args),
        Command::Stress(args) => stress::run(&args),
    };
    if let Err(e) = result {
        // One line: the chain of causes, skipping a cause whose text its parent already shows
        // (a load error displays its parse error after the file name), line breaks flattened.
        let mut message = String::new();
        for cause in e.chain() {
            let text = cause.to_string();
            if !message.contains(&text) {
                if !message.is_empty() {
                    message.push_str(": ");
                }
                message.push_str(&text);
            }
        }
        eprintln!("error: {}", message.replace(['\n', '\r'], " "));
        std::process::exit(2);
    }
}
