//! `cargo xtask`: the project's automation, in the style of matklad's cargo-xtask.
//!
//! One binary, one module per command. It never links MuJoCo itself, so that it can
//! fetch the library first (see [`mujoco`]) and then run cargo with the environment
//! the MuJoCo-linked crates need.

mod compare_gains;
mod gen_demo;
mod merge;
mod mujoco;
mod regress;
mod run_scenario;
mod sweep;
mod test;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "Automation for the force-adaptive wiping benchmark"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Fetch MuJoCo 3.17.0 (from the official `mujoco` wheel on PyPI) unless
    /// MUJOCO_DYNAMIC_LINK_DIR is set, and print the library folder.
    Setup,
    /// Run one scenario (release build) and write results/NAME/.
    RunScenario {
        /// Scenario name (scenarios/NAME.toml) or a path to a TOML file.
        /// Without it, the default scenario runs.
        scenario: Option<String>,
        /// Write the results into this folder instead of results/NAME/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The project's test command: fmt check, clippy, all tests, then the regression gate.
    Test,
    /// Run a sweep (scenarios/sweeps/NAME.toml or a path) in parallel; writes
    /// results/sweeps/NAME/ (summary.csv, cells/). Finished cells are kept unless --force.
    Sweep {
        /// Sweep spec: a name under scenarios/sweeps/ or a path.
        spec: String,
        /// Redo cells that are already finished.
        #[arg(long)]
        force: bool,
        /// Run only slice I of N (I counts from 0), e.g. --shard 0/4.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Results folder (default results/sweeps/NAME/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Join the shard summaries (summary.shard-I-of-N.csv) of a sharded sweep.
    Merge {
        /// Shard files, folders holding them, or a sweep name (results/sweeps/NAME/).
        #[arg(required = true)]
        inputs: Vec<String>,
        /// Output file (default: summary.csv in the one folder given).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The regression gate: the suite against results/baseline/ under its tolerances.
    Regress {
        /// Rewrite the baseline from this run (only when asked).
        #[arg(long)]
        update: bool,
        /// Baseline folder (default results/baseline/).
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Suite file (default BASELINE/suite.toml).
        #[arg(long)]
        suite: Option<PathBuf>,
    },
    /// Compare gain sets across inclinations (scenarios/sweeps/compare-gains.toml):
    /// Markdown table, CSV and SVG plot under results/compare-gains/.
    CompareGains {
        /// Spec file (default scenarios/sweeps/compare-gains.toml).
        spec: Option<String>,
        /// Output folder (default results/compare-gains/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write the shipped human-like wiping demonstration (deterministic for a seed).
    GenDemo {
        /// Seed of the jitter and noise.
        #[arg(long, default_value_t = gen_demo::DEFAULT_SEED)]
        seed: u64,
        /// Output CSV (default scenarios/demos/wiping_circles.csv).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Setup => mujoco::ensure().map(|dir| println!("{}", dir.display())),
        Cmd::RunScenario { scenario, out } => {
            run_scenario::run(scenario.as_deref(), out.as_deref())
        }
        Cmd::Test => test::run(),
        Cmd::Sweep {
            spec,
            force,
            shard,
            jobs,
            out,
        } => sweep::run(&spec, force, shard.as_deref(), jobs, out.as_deref()),
        Cmd::Merge { inputs, out } => merge::run(&inputs, out.as_deref()),
        Cmd::Regress {
            update,
            baseline,
            suite,
        } => regress::run(update, baseline.as_deref(), suite.as_deref()),
        Cmd::CompareGains { spec, out } => compare_gains::run(spec.as_deref(), out.as_deref()),
        Cmd::GenDemo { seed, out } => gen_demo::run(seed, out.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root (the folder above `xtask/`).
pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// A `cargo` command (the one that runs us, through `$CARGO`) in the project root,
/// with MuJoCo's location in its environment.
pub fn cargo(mujoco_dir: &Path) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(project_root());
    mujoco::apply_env(&mut cmd, mujoco_dir);
    cmd
}

/// Runs a command, turning a non-zero exit into an error that names it.
pub fn run_checked(cmd: &mut Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("could not start {what}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}
