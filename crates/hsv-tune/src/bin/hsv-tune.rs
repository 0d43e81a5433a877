//! `hsv-tune`: the tuning and sweep subcommands on their own, until `hsv tune` / `hsv sweep` land in
//! the `hsv` binary (which mounts the same [`hsv_tune::TuneArgs`] and [`hsv_tune::SweepArgs`]).
//!
//! - `hsv-tune tune SCENARIO --param KEY=lo:hi[:log]… [--budget N] [--method random|lhs] [--seed S]
//!   [--jobs J] [--set key=value]… [--out PATH]`
//! - `hsv-tune sweep SCENARIO --param KEY=a:b:n [--param KEY=a:b:n] [--jobs J] [--set …] [--out CSV]`

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "hsv-tune",
    version,
    about = "Fair automatic tuning and parameter sweeps of hsv scenarios"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fixed-budget search of a box of scenario keys under the one cost.
    Tune(hsv_tune::TuneArgs),
    /// Evaluate a one- or two-parameter grid.
    Sweep(hsv_tune::SweepArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Tune(a) => hsv_tune::tune_cmd(a),
        Command::Sweep(a) => hsv_tune::sweep_cmd(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
