//! `puppetry`: headless commands over the Puppetry libraries.

use clap::Parser;

/// Physically simulated characters that follow motion capture.
#[derive(Parser)]
#[command(name = "puppetry", version, about)]
struct Cli {}

fn main() {
    let _cli = Cli::parse();
}
