//! The `mechlab` command line (interface.md section 2). Thin: parsing only.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use mechlab::commands::{self, RunArgs};

#[derive(Parser)]
#[command(
    name = "mechlab",
    version,
    about = "A simulated KUKA LWR 4+ opening unknown mechanisms under joint-impedance control"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one scene.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Override a scene key: KEY=VALUE, VALUE a TOML value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Write a CSV row per control step.
        #[arg(long, value_name = "FILE.csv")]
        trace: Option<PathBuf>,
        /// Write a Rerun recording (open it with `rerun FILE.rrd`).
        #[arg(long, value_name = "FILE.rrd")]
        record: Option<PathBuf>,
        /// Frames per second of the recording's 3D state (plots get every step).
        #[arg(long, value_name = "HZ", requires = "record", allow_negative_numbers = true)]
        record_rate: Option<f64>,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Validate scenes as `run` would, URDF and start pose included.
    Check {
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
}

fn main() {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run {
            scene,
            sets,
            trace,
            record,
            record_rate,
            json,
        } => commands::run_command(&RunArgs {
            scene,
            sets,
            trace,
            record,
            record_rate,
            json,
        }),
        Command::Check { scenes } => commands::check_command(&scenes),
    };
    std::process::exit(code);
}
