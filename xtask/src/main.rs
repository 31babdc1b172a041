//! `cargo xtask`: the project's automation, in the style of matklad's cargo-xtask.
//!
//! One binary, one module per command. It never links MuJoCo itself, so that it can
//! fetch the library first (see [`mujoco`]) and then run cargo with the environment
//! the MuJoCo-linked crates need.

mod child;
mod forward;
mod gen_demo;
mod mujoco;
mod pinned;
mod python;
mod render;
mod slurm;
mod system;
mod test;
mod view;
mod workspace;

use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Run one scenario (release build) and write results/NAME/:
    /// `run-scenario [NAME|PATH] [--set FIELD=VALUE]... [--tuned] [--out DIR] [--force]`;
    /// without NAME, the default scenario.
    #[command(disable_help_flag = true)]
    RunScenario {
        /// Arguments of `bench run` (see `cargo xtask run-scenario --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// The project's test command: fmt check, clippy, all tests, the Python package's
    /// suite, then the regression gate.
    Test,
    /// The Python package alone: its wheel built from the checkout, installed into
    /// `target/python-venv` beside hash-pinned packages, and its pytest suite run.
    TestPython,
    /// How fast the harness is against a bare `mj_step` replay of the same run, the control
    /// tick's cost by part, and a sweep's speedup: `bench [NAME] [--sweep-cells N]`.
    #[command(disable_help_flag = true)]
    Bench {
        /// Arguments of `bench perf`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Run a sweep in parallel: `sweep SPEC [--force] [--shard I/N] [--jobs N] [--out DIR]`
    /// (SPEC: a name under scenarios/sweeps/ or a path); writes results/sweeps/NAME/.
    #[command(disable_help_flag = true)]
    Sweep {
        /// Arguments of `bench sweep` (see `cargo xtask sweep --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Join the shard summaries of a sharded sweep: `merge INPUTS... [--out FILE]`.
    #[command(disable_help_flag = true)]
    Merge {
        /// Arguments of `bench merge` (see `cargo xtask merge --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// The regression gate: `regress [--update] [--baseline DIR] [--suite FILE]`.
    #[command(disable_help_flag = true)]
    Regress {
        /// Arguments of `bench regress` (see `cargo xtask regress --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Compare gain sets across inclinations: `compare-gains [SPEC] [--out DIR]`; writes
    /// a Markdown table, a CSV and an SVG plot under results/compare-gains/.
    #[command(disable_help_flag = true)]
    CompareGains {
        /// Arguments of `bench compare-gains` (see `cargo xtask compare-gains --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Every wiping method on every shipped wiping scenario and the transfer cases:
    /// `report [--seeds N] [--shard I/N] [--scenarios A,B] [--methods A,B] [--set F=V]...
    /// [--out DIR] [--force] [--jobs N]`; writes results/report/.
    #[command(disable_help_flag = true)]
    Report {
        /// Arguments of `bench report` (see `cargo xtask report --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// One tuning protocol for every wiping method: `tune [METHOD...] [--out DIR] [--force]
    /// [--jobs N] [--task one-arm|two-arm|handover]` (every method when none is named);
    /// writes scenarios/tuned/METHOD.toml (two_arm/, handover/ for the other tasks) and
    /// results/tune/METHOD/.
    #[command(disable_help_flag = true)]
    Tune {
        /// Arguments of `bench tune` (see `cargo xtask tune --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// The robustness spec's wiping methods (five as shipped) against the wrist sensor's
    /// noise and latency:
    /// `robustness [SPEC] [--out DIR] [--force] [--jobs N]`; writes results/robustness/.
    #[command(disable_help_flag = true)]
    Robustness {
        /// Arguments of `bench robustness` (see `cargo xtask robustness --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Each method's force-loop bandwidth (an unknown sine and step of the surface):
    /// `bandwidth [--out DIR] [--force] [--jobs N]`; writes results/bandwidth/.
    #[command(disable_help_flag = true)]
    Bandwidth {
        /// Arguments of `bench bandwidth` (see `cargo xtask bandwidth --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Where learning pays, across the relief's frequency under the pad:
    /// `crossover [--out DIR] [--force] [--jobs N] [--shard I/N]`; writes results/crossover/.
    #[command(disable_help_flag = true)]
    Crossover {
        /// Arguments of `bench crossover` (see `cargo xtask crossover --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// The friction model against the timestep: `convergence [SPEC] [--out DIR] [--force]`;
    /// writes results/convergence/.
    #[command(disable_help_flag = true)]
    Convergence {
        /// Arguments of `bench convergence` (see `cargo xtask convergence --help`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Draw a finished run with MuJoCo's renderer (headless) beside its force trace:
    /// `render NAME|DIR [--fps F] [--width W] [--height H] [--still-at X]
    /// [--camera auto|AZIMUTH,ELEVATION,DISTANCE]`; writes render.gif, still.png and
    /// render.json into the results folder.
    Render(render::RenderArgs),
    /// Replay a finished run in MuJoCo's interactive viewer at real time, the contact force
    /// and the target beside the arm (space pauses, the arrows step): `view NAME|DIR
    /// [--speed S]`. Needs a display; without one it says so and fails.
    View(view::ViewArgs),
    /// Run the README's Slurm job array for real on a throwaway single-node Slurm (as
    /// root; installs slurm-wlm and munge with apt): `slurm-check [--sweep S] [--shards N]`.
    SlurmCheck(slurm::CheckArgs),
    /// Write the shipped human-like wiping demonstration (deterministic for a seed).
    GenDemo {
        /// The wiping pattern (default: every shipped demonstration).
        #[arg(long, value_enum)]
        shape: Option<gen_demo::Shape>,
        /// Seed of the jitter and noise.
        #[arg(long, default_value_t = gen_demo::DEFAULT_SEED)]
        seed: u64,
        /// Output CSV (default scenarios/demos/wiping_circles.csv, wiping_stroke.csv,
        /// wiping_figure8.csv or wiping_spiral.csv).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Setup => mujoco::ensure().map(|dir| println!("{}", dir.display())),
        Cmd::RunScenario { args } => forward::run("run", &args),
        Cmd::Test => test::run(),
        Cmd::TestPython => mujoco::ensure().and_then(|dir| python::check(&dir)),
        Cmd::Bench { args } => forward::run("perf", &args),
        Cmd::Sweep { args } => forward::run("sweep", &args),
        Cmd::Merge { args } => forward::run("merge", &args),
        Cmd::Regress { args } => forward::run("regress", &args),
        Cmd::CompareGains { args } => forward::run("compare-gains", &args),
        Cmd::Report { args } => forward::run("report", &args),
        Cmd::Robustness { args } => forward::run("robustness", &args),
        Cmd::Bandwidth { args } => forward::run("bandwidth", &args),
        Cmd::Crossover { args } => forward::run("crossover", &args),
        Cmd::Tune { args } => forward::run("tune", &args),
        Cmd::Convergence { args } => forward::run("convergence", &args),
        Cmd::Render(args) => render::run(&args),
        Cmd::View(args) => view::run(&args),
        Cmd::SlurmCheck(args) => slurm::run(&args),
        Cmd::GenDemo { shape, seed, out } => gen_demo::run(shape, seed, out.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            // A child that failed gives the xtask its exit code; one that printed its own
            // error and exited gets no line of ours repeating that it failed.
            let failed = msg.downcast_ref::<child::Failed>();
            let silent = failed.is_some_and(child::Failed::is_silent) && msg.chain().count() == 1;
            if !silent {
                eprintln!("error: {msg:#}");
            }
            failed.map_or(ExitCode::FAILURE, |f| ExitCode::from(f.exit_code()))
        }
    }
}
