//! The `mechlab` command line (docs/commands.md). Thin: parsing, then the command, then its exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{CommandFactory, Parser, Subcommand};
use mechlab::commands::{self, RunArgs};
use mechlab::error::InputError;
use mechlab::exit::{Exit, report_input_error};
use mechlab::study::generate::{Class, GenerateArgs, generate_command};
use mechlab::study::merge::{MergeArgs, merge_command};
use mechlab::study::paired::{CompareArgs, compare_command};
use mechlab::study::plan::Shard;
use mechlab::study::report::{ReportArgs, report_command};
use mechlab::study::suite::{COMMAND_LINE, SuiteArgs, suite_command};
use mechlab::study::sweep::{SweepArgs, sweep_command};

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
        /// Write a trace row every N control steps, and the last [default: 1, every step].
        #[arg(long, value_name = "N", requires = "trace", allow_hyphen_values = true)]
        trace_every: Option<String>,
        /// Round the trace's numbers to DIGITS significant digits (1-17) [default: in full].
        #[arg(long, value_name = "DIGITS", requires = "trace", allow_hyphen_values = true)]
        trace_precision: Option<String>,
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
        /// Override a scene key of every scene: KEY=VALUE, VALUE a TOML value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Run the product of the scene's [sweep] table and the --over lists in parallel.
    ///
    /// Writes DIR/results.csv (one row per run: the swept keys, the --json fields, then
    /// run, stiffness, kappa, estimator), DIR/series/<run>.csv (t, f_perp_est,
    /// f_perp_meas, mech_pos per step) and DIR/sweep.json, and prints a table of the runs.
    /// Exit code 0 when every run opened, 1 when some did not, 2 on invalid input.
    Sweep {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Sweep a key over values: KEY=V1,V2,... (TOML values, split at commas outside
        /// brackets and quotes; replaces a [sweep] key of the same name; repeatable).
        #[arg(long = "over", value_name = "KEY=V1,V2,...")]
        overs: Vec<String>,
        /// Runs at a time [default: one per core].
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        jobs: Option<u32>,
        /// Output directory [default: sweep-<scene name>, with -shard-K-of-N for a shard].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Run only shard K of N: runs K, K + N, K + 2N, ... of the product (0 <= K < N).
        /// On a Slurm job array: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
        #[arg(long, value_name = "K/N", allow_hyphen_values = true, value_parser = Shard::parse)]
        shard: Option<Shard>,
    },
    /// Write random scene files of household mechanisms (drawers, doors and lids, sliding
    /// doors, latched doors) that the bundled LWR can reach and follow while opening.
    ///
    /// Scene i depends only on --seed, i and --kind. Every file passes `mechlab check`;
    /// its header comment and its `class` key say what was drawn (README: the distribution).
    Generate {
        /// How many scenes.
        #[arg(long, value_name = "N")]
        count: usize,
        /// Seed of the random draws.
        #[arg(long, value_name = "S")]
        seed: u64,
        /// Output directory (must be absent, empty or an earlier `generate` output).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Classes to draw, in turn: drawer, door, sliding_door, latched_door [default: all].
        #[arg(long, value_name = "CLASS,...", value_delimiter = ',', value_parser = Class::parse)]
        kind: Vec<Class>,
    },
    /// Run many scenes in parallel and summarise them per class.
    ///
    /// Validates every scene first (exit 2, nothing run, if one is invalid); writes
    /// DIR/results.csv (one row per scene: file, class, the --json fields, then run,
    /// stiffness, kappa, estimator) and DIR/suite.json, and prints opened %, time to open
    /// (median, 95th percentile), peak force and RMS f_perp per class and overall, then
    /// the scenes that did not open. Exit code 0 when every scene opened, 1 otherwise.
    Suite {
        /// Scene files, and folders whose *.toml files are scenes (taken in name order).
        #[arg(required = true, value_name = "SCENE_OR_DIR")]
        inputs: Vec<PathBuf>,
        /// Runs at a time [default: one per core; never more than the scenes].
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        jobs: Option<u32>,
        /// Output directory [default: suite-<first input's name>, with -shard-K-of-N for a shard].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Override a key of every scene: KEY=VALUE, VALUE a TOML value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Run only shard K of N: scenes K, K + N, K + 2N, ... (0 <= K < N).
        #[arg(long, value_name = "K/N", allow_hyphen_values = true, value_parser = Shard::parse)]
        shard: Option<Shard>,
        /// Also write DIR/series/<run>.csv (t, f_perp_est, f_perp_meas, mech_pos) every N
        /// control steps and at the last, for the curves and failure kinds of `mechlab report`.
        #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = positive_steps)]
        series_every: Option<u64>,
    },
    /// Join the shard directories of one sweep or one suite into one, as if run on one machine.
    Merge {
        /// The shard directories, together holding every run once.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output directory [default: sweep-<scene name>, or suite-<name> for a suite].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Report on a sweep or suite: report.md (printed too), PNG figures, a CSV per table.
    ///
    /// Per swept axis (per class for a suite): opened rate with its 95 % Wilson interval,
    /// time to open, peak and RMS forces; heat maps for every pair of swept axes; the runs'
    /// f_perp(t) and opening(t) curves (from series/); failures by kind. For the paper's
    /// study (both strategies in matched pairs) the paper's claims, tables and Fig. 5/6 first.
    Report {
        /// A sweep or suite directory (one whole study, or merged shards).
        dir: PathBuf,
        /// Where report.md, the figures and the tables go [default: the study directory].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The same sweep with one modelled effect off, LABEL=DIR (repeatable): the
        /// claims table says which verdicts change, and an ablation table is added.
        #[arg(long, value_name = "LABEL=DIR")]
        ablation: Vec<String>,
    },
    /// Compare two suites (or two sweeps) over the same scenes, pair by pair.
    ///
    /// Writes DIR/compare.md (printed too), outcomes.csv, only_one_opened.csv,
    /// differences.csv (paired differences B - A with the sign test and the Wilcoxon
    /// signed-rank test, per class) and scenes.csv, and DIR/compare.json.
    Compare {
        /// The first study (A): a suite or sweep directory.
        a: PathBuf,
        /// The second study (B), over the same scenes.
        b: PathBuf,
        /// Output directory [default: compare-<A>-vs-<B>].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let exit = match Cli::try_parse() {
        Ok(cli) => execute(cli.command),
        Err(error) => usage_error(&error),
    };
    exit.into()
}

fn execute(command: Command) -> Exit {
    match command {
        Command::Run {
            scene,
            sets,
            trace,
            trace_every,
            trace_precision,
            record,
            record_rate,
            json,
        } => commands::run_command(&RunArgs {
            scene,
            sets,
            trace,
            trace_every,
            trace_precision,
            record,
            record_rate,
            json,
        }),
        Command::Check { scenes, sets } => commands::check_command(&scenes, &sets),
        Command::Sweep {
            scene,
            overs,
            jobs,
            out,
            shard,
        } => sweep_command(&SweepArgs {
            scene,
            overs,
            jobs: jobs.map(|n| n as usize),
            out,
            shard,
        }),
        Command::Generate { count, seed, out, kind } => generate_command(&GenerateArgs {
            count,
            seed,
            out,
            kinds: kind,
        }),
        Command::Suite {
            inputs,
            jobs,
            out,
            sets,
            shard,
            series_every,
        } => suite_command(&SuiteArgs {
            inputs,
            jobs: jobs.map(|n| n as usize),
            out,
            sets,
            shard,
            series_every,
        }),
        Command::Merge { dirs, out } => merge_command(&MergeArgs { dirs, out }),
        Command::Report { dir, out, ablation } => report_command(&ReportArgs {
            dir,
            out,
            ablations: ablation,
        }),
        Command::Compare { a, b, out } => compare_command(&CompareArgs { a, b, out }),
    }
}

/// The options whose values clap parses into types (by argument id).
const TYPED_OPTIONS: [&str; 3] = ["shard", "kind", "series_every"];

/// A number of control steps, at least 1.
fn positive_steps(text: &str) -> Result<u64, String> {
    text.trim().parse::<u64>().ok().filter(|n| *n >= 1).ok_or_else(|| {
        format!(
            "must be a whole number of steps, at least 1, got \"{}\"",
            text.escape_debug()
        )
    })
}

/// Prints what clap refused (or the help or version asked for). A refused value
/// of a typed option is an input error like the command's others: it names a
/// sweep's scene, generate's `--out`, or the command line.
fn usage_error(error: &clap::Error) -> Exit {
    let refused = match (error.kind(), error.get(ContextKind::InvalidArg)) {
        (ErrorKind::ValueValidation, Some(ContextValue::String(arg))) => arg.split(' ').next(),
        _ => None,
    };
    let reason = std::error::Error::source(error).map(ToString::to_string);
    if let (Some(flag), Some(reason)) = (refused, reason)
        && TYPED_OPTIONS
            .iter()
            .any(|id| flag == format!("--{}", id.replace('_', "-")))
    {
        return report_input_error(&InputError::new(&error_file(), flag, reason));
    }
    let _ = error.print();
    if error.use_stderr() {
        Exit::InvalidInput
    } else {
        Exit::Done
    }
}

/// The file a sweep's (its scene) or generate's (its `--out`) input errors
/// name, read from the command line with the typed options taken as text.
fn error_file() -> PathBuf {
    let as_text = |arg: clap::Arg| {
        if TYPED_OPTIONS.contains(&arg.get_id().as_str()) {
            arg.value_parser(clap::builder::StringValueParser::new())
        } else {
            arg
        }
    };
    let lenient = Cli::command().mut_subcommands(|command| command.mut_args(as_text));
    let matches = lenient.try_get_matches().ok();
    let named = match matches.as_ref().and_then(|m| m.subcommand()) {
        Some(("sweep", m)) => m.get_one::<PathBuf>("scene"),
        Some(("generate", m)) => m.get_one::<PathBuf>("out"),
        _ => None,
    };
    named.map_or_else(|| Path::new(COMMAND_LINE).to_path_buf(), PathBuf::clone)
}
