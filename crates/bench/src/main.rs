//! `bench`: the scenario runner (usually started through `cargo xtask run-scenario`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(
    name = "bench",
    about = "Force-adaptive wiping benchmark: scenario runner"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one scenario and write results/NAME/ (timeseries.csv, summary.csv).
    Run {
        /// Scenario name (scenarios/NAME.toml) or path; the default scenario when absent.
        scenario: Option<String>,
        /// Results folder (default results/NAME/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Run { scenario, out } => {
            let arg = scenario.unwrap_or_else(|| bench::DEFAULT_SCENARIO.to_string());
            let file = bench::scenario::resolve(&arg);
            let pb = ProgressBar::new(0);
            pb.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {percent}% sim, eta {eta}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            match bench::run_and_write(&file, out.as_deref(), Some(&pb)) {
                Ok((dir, s)) => {
                    pb.finish_and_clear();
                    println!("scenario {}: {}", s.scenario, file.display());
                    println!(
                        "  force target {:.2} N, steady-state contact force {:.3} N (error {:+.3} N)",
                        s.force_target, s.force_final_mean, s.steady_state_error
                    );
                    println!(
                        "  force RMSE {:.3} N (contact) / {:.3} N (wrist sensor), max {:.2} N, contact lost {:.1}% of the time",
                        s.force_rmse,
                        s.force_rmse_sensor,
                        s.force_max,
                        100.0 * s.contact_loss_fraction
                    );
                    println!(
                        "  wrist sensor vs MuJoCo contact force: RMS difference {:.4} N",
                        s.sensor_vs_contact_rmse
                    );
                    println!(
                        "  {} physics steps, {:.2} s simulated in {:.2} s",
                        s.steps, s.sim_time_s, s.wall_time_s
                    );
                    println!("  results: {}", dir.display());
                    if s.stopped_reason.is_empty() {
                        ExitCode::SUCCESS
                    } else {
                        eprintln!("stopped early: {}", s.stopped_reason);
                        ExitCode::FAILURE
                    }
                }
                Err(e) => {
                    pb.finish_and_clear();
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
