//! `bench`: the scenario runner (usually started through `cargo xtask run-scenario`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

/// Writes one line to stdout. A closed stdout (the reader of a pipe gone, as in
/// `bench run | head -1`) ends the program quietly with status 0, as ripgrep does; any
/// other failure to write is an error (status 1). Every result is written before its
/// account is printed, so nothing is lost.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::stdout_line(format_args!($($arg)*))
    };
}

fn stdout_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out
        .write_fmt(line)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush())
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

#[derive(Parser)]
#[command(
    name = "bench",
    about = "Force-adaptive wiping benchmark: scenario runner"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

/// `bench report`'s arguments.
#[derive(clap::Args)]
struct ReportArgs {
    /// Output folder (default results/report/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seeds per case (each a sensing seed and a randomised world).
    #[arg(long, default_value_t = studies::report::DEFAULT_SEEDS)]
    seeds: usize,
    /// Run only the seeds K with K mod N = I, as I/N (e.g. 0/4), into the same folder;
    /// the report run again unsharded writes the files from the finished cells.
    #[arg(long)]
    shard: Option<studies::sweep::Shard>,
    /// Only these shipped wiping scenarios, comma-separated (a smaller report: the
    /// transfer, ideal and stress stages keep theirs among them).
    #[arg(long, value_delimiter = ',')]
    scenarios: Option<Vec<String>>,
    /// Only these methods, comma-separated.
    #[arg(long, value_delimiter = ',', value_parser = parse_method)]
    methods: Option<Vec<controllers::wiping::Method>>,
    /// Redo finished cells.
    #[arg(long)]
    force: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Set one scenario field in every cell, as if written in the file:
    /// `--set wiping.k_c=0.05 --set surface.tilt_deg=25` (validated like the file).
    #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = scenario::parse_set)]
    set: Vec<scenario::Override>,
    /// A folder of an outside method's runs written by the Python package's
    /// `evaluate` over the report's seeds (its `summary.csv`): judged beside the
    /// methods, paired by seed (repeatable).
    #[arg(long = "with", value_name = "DIR")]
    with: Vec<PathBuf>,
    /// A cell (by id, `METHOD__CASE__sK`) that keeps its full records: the time series,
    /// the plot and the render frames the report's cells do not write (repeatable).
    #[arg(long = "keep-records", value_name = "CELL")]
    keep_records: Vec<String>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one scenario and write results/NAME/ (timeseries.csv, summary.csv).
    Run {
        /// Scenario name (scenarios/NAME.toml) or path; the default scenario when absent.
        scenario: Option<String>,
        /// Results folder (default results/NAME/). An existing folder is replaced only when
        /// this benchmark wrote it (it holds run.json) or it is empty.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the --out folder even though this benchmark did not write it (never the
        /// working folder, a folder above it, or a root).
        #[arg(long)]
        force: bool,
        /// Set one scenario field for this run, as if written in the file:
        /// `--set wiping.k_c=0.05 --set surface.tilt_deg=25` (validated like the file).
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = scenario::parse_set)]
        set: Vec<scenario::Override>,
        /// Run the wiping method with its tuned configuration (scenarios/tuned/METHOD.toml,
        /// what the report uses): its fields replace the defaults, not what the file sets,
        /// and any --set wins.
        #[arg(long)]
        tuned: bool,
    },
    /// Run a sweep (scenarios/sweeps/NAME.toml or a path): every cell of its grid, in
    /// parallel; writes results/sweeps/NAME/ (summary.csv, cells/CELL/). Finished cells
    /// are not run again unless --force. Exits non-zero when a cell failed.
    Sweep {
        /// Sweep spec: a name under scenarios/sweeps/ or a path.
        spec: String,
        /// Redo cells that are already finished, and write into an existing --out folder
        /// this benchmark did not write.
        #[arg(long)]
        force: bool,
        /// Run only slice I of N (I from 0), e.g. --shard 0/4; writes summary.shard-I-of-N.csv.
        #[arg(long)]
        shard: Option<studies::sweep::Shard>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Results folder (default results/sweeps/NAME/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Set one scenario field in every cell, as if written in the file (the spec's own overrides and varied values win):
        /// `--set wiping.k_c=0.05 --set surface.tilt_deg=25` (validated like the file).
        #[arg(long = "set", value_name = "FIELD=VALUE", value_parser = scenario::parse_set)]
        set: Vec<scenario::Override>,
    },
    /// Join the shard summaries of a sharded sweep into one summary.csv.
    Merge {
        /// Shard summary files, or folders holding summary.shard-I-of-N.csv files, or a
        /// sweep name (results/sweeps/NAME/).
        #[arg(required = true)]
        inputs: Vec<String>,
        /// Output file (default: summary.csv in the folder, when one folder is given).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The regression gate: run the suite and compare with the baseline under its
    /// tolerances; exits non-zero when a metric got worse or a cell fails.
    Regress {
        /// Rewrite the baseline's summary.csv (the means over the tolerances' seeds) and
        /// spread.csv (each value's seed-to-seed standard deviation) from this run instead of
        /// comparing.
        #[arg(long, conflicts_with = "sensitivity")]
        update: bool,
        /// Show how sensitive the gate is instead of comparing: every suite cell run with
        /// its gains cut by 10, 25 and 50 %, each judged alone against the baseline.
        #[arg(long)]
        sensitivity: bool,
        /// Baseline folder (summary.csv, tolerances.toml; default results/baseline/).
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Suite, a sweep spec (default BASELINE/suite.toml).
        #[arg(long)]
        suite: Option<PathBuf>,
        /// Where the suite's cells are written (default results/regress/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into an existing --out folder this benchmark did not write.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Every wiping method on every shipped wiping scenario and the transfer cases; writes
    /// results/report/report.md, summary.csv and SVG plots.
    Report(ReportArgs),
    /// Tunes wiping methods by one protocol (the same budget, search, tuning set and
    /// objective for every method; see `studies::tune`): writes scenarios/tuned/METHOD.toml,
    /// which the report applies (the committed file is replaced: git keeps the earlier one),
    /// and results/tune/METHOD/ (evaluations.csv, tuning.md).
    Tune {
        /// Methods to tune (default: every method), e.g. `ccdmp_lwpr world_dmp_force`.
        methods: Vec<String>,
        /// Output folder of the evaluations (default results/tune/; one folder per method).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo finished evaluations.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// The class of tasks to tune for, on its own tuning set: `one-arm` (default:
        /// scenarios/tuning/, written to scenarios/tuned/), `two-arm` (the `[holder]` task:
        /// scenarios/tuning_two_arm/, written to scenarios/tuned/two_arm/) or `handover` (the
        /// hand-over's methods, `ccdmp dmp_goal_switching cartesian_tracker`:
        /// scenarios/tuning_handover/, written to scenarios/tuned/handover/; see
        /// `studies::tune_handover`).
        #[arg(long, default_value = "one-arm", value_parser = ["one-arm", "two-arm", "handover"])]
        task: String,
    },
    /// Five wiping methods against the wrist sensor's noise (0-1 N) and latency (0-20 ms):
    /// runs scenarios/sweeps/robustness.toml, writes results/robustness/ (summary.csv,
    /// robustness.md, robustness.svg).
    Robustness {
        /// Spec (default scenarios/sweeps/robustness.toml).
        spec: Option<PathBuf>,
        /// Output folder (default results/robustness/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo finished cells.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Each method's force-loop bandwidth: the flat plane moved along its normal (a sine at
    /// 0.25-4.8 Hz, a 2 mm step) while the controller believes it still; writes
    /// results/bandwidth/ (bandwidth.md: sensitivity, −3 dB frequency, step rise time).
    Bandwidth {
        /// Output folder (default results/bandwidth/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo finished cells, and write into a folder this benchmark did not write.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Where learning pays: every method on unknown ribs whose frequency under the pad runs
    /// from 0.8 to 8.7 Hz, 10 seeds a point; writes results/crossover/ (crossover.md,
    /// crossover.svg: the learned first period against the best non-learner's).
    Crossover {
        /// Output folder (default results/crossover/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo finished cells, and write into a folder this benchmark did not write.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only slice I of N (I from 0), e.g. --shard 0/4 (a Slurm array task; the
        /// unsharded run writes the files from the finished cells).
        #[arg(long)]
        shard: Option<studies::sweep::Shard>,
    },
    /// The friction model against the timestep: runs scenarios/sweeps/convergence.toml and
    /// writes results/convergence/ (summary.csv, convergence.md).
    Convergence {
        /// Spec (default scenarios/sweeps/convergence.toml).
        spec: Option<PathBuf>,
        /// Output folder (default results/convergence/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Redo finished cells.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// How fast the harness is: the scenario (default: the default scenario) timed tick by
    /// tick, a bare `mj_step` replay of its controls, their ratio, and a sweep's speedup on
    /// all cores against one.
    Perf {
        /// Scenario name or path.
        scenario: Option<String>,
        /// Cells of the speedup sweep (0: skip it).
        #[arg(long, default_value_t = 4)]
        sweep_cells: usize,
    },
    /// Compare gain sets across inclinations: Markdown table, CSV and SVG plot.
    CompareGains {
        /// Spec (default scenarios/sweeps/compare-gains.toml).
        spec: Option<PathBuf>,
        /// Output folder (default results/compare-gains/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into an existing --out folder this benchmark did not write.
        #[arg(long)]
        force: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
}

/// The command line, its help naming `cargo xtask COMMAND` where the xtask started this
/// runner (it sets `BENCH_XTASK_COMMAND`), so that the usage shown is the one to type.
fn parse_cli() -> Cli {
    let mut command = Cli::command();
    if let Ok(xtask) = std::env::var("BENCH_XTASK_COMMAND") {
        command = command.bin_name("cargo xtask");
        // The xtask hands over its own subcommand first (`bench run ...` for
        // `cargo xtask run-scenario ...`): the name mapping lives in the xtask only.
        let own = std::env::args().nth(1).unwrap_or_default();
        if own != xtask && command.find_subcommand(&own).is_some() {
            // The xtask's name differs from the runner's (`run-scenario` for `run`).
            command = command.mut_subcommand(&own, |c| {
                let usage = c.clone().render_usage().to_string();
                let rest = usage
                    .trim_start_matches("Usage: ")
                    .trim_start_matches(own.as_str())
                    .to_string();
                c.override_usage(format!("cargo xtask {xtask}{rest}"))
            });
        }
    }
    let matches = command.get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The command line, acted on: `Ok` with the status to exit with (a failure where cells
/// failed or a run stopped, its results written and named), `Err` where nothing could be
/// done (main prints it once).
fn run() -> Result<ExitCode, CliError> {
    let cli = parse_cli();
    exit_with_parent();
    if let Err(e) = harness::output::folder::install_signal_cleanup() {
        eprintln!("warning: an interrupted run will not remove its unfinished folder: {e}");
    }
    match cli.command {
        Cmd::Sweep {
            spec,
            force,
            shard,
            jobs,
            out,
            set,
        } => sweep_cmd(&spec, force, shard, jobs, out, &set),
        Cmd::Merge { inputs, out } => merge_cmd(&inputs, out),
        Cmd::Report(args) => report_cmd(args),
        Cmd::Robustness {
            spec,
            out,
            force,
            jobs,
        } => robustness_cmd(spec, out, force, jobs),
        Cmd::Tune {
            methods,
            out,
            force,
            jobs,
            task,
        } => tune_cmd(&methods, out, force, jobs, &task),
        Cmd::Bandwidth { out, force, jobs } => bandwidth_cmd(out, force, jobs),
        Cmd::Crossover {
            out,
            force,
            jobs,
            shard,
        } => crossover_cmd(out, force, jobs, shard),
        Cmd::Convergence {
            spec,
            out,
            force,
            jobs,
        } => {
            let spec = spec.unwrap_or_else(studies::convergence::default_spec);
            let out = out.unwrap_or_else(|| scenario::project_root().join("results/convergence"));
            Ok(print_written(studies::convergence::run(
                &spec, &out, force, jobs,
            )?))
        }
        Cmd::CompareGains {
            spec,
            out,
            force,
            jobs,
        } => compare_gains_cmd(spec, out, force, jobs),
        Cmd::Regress {
            update,
            sensitivity,
            baseline,
            suite,
            out,
            force,
            jobs,
        } => {
            let mut paths = studies::regress::Paths::resolve(baseline, suite, out);
            paths.replace = harness::output::folder::Replace::forced(force);
            if sensitivity {
                let (_, table) =
                    studies::regress::sensitivity::run(&paths, &[0.9, 0.75, 0.5], jobs)?;
                Ok(print_written((table, Vec::new())))
            } else {
                regress_cmd(update, &paths, jobs)
            }
        }
        Cmd::Run {
            scenario,
            out,
            force,
            set,
            tuned,
        } => run_cmd(scenario, out.as_deref(), force, &set, tuned),
        Cmd::Perf {
            scenario,
            sweep_cells,
        } => perf_cmd(scenario, sweep_cells),
    }
}

/// Started by `cargo xtask` (which names itself in `BENCH_EXIT_WITH_PARENT`), asks the
/// kernel to send SIGTERM when the xtask dies, however it dies, so no run goes on as an
/// orphan beside a rerun; exits at once when the xtask is already gone.
fn exit_with_parent() {
    let Some(parent) = std::env::var("BENCH_EXIT_WITH_PARENT")
        .ok()
        .and_then(|v| v.parse::<i32>().ok())
    else {
        return;
    };
    #[cfg(target_os = "linux")]
    {
        use rustix::process::{getppid, set_parent_process_death_signal};
        if let Err(e) = set_parent_process_death_signal(Some(rustix::process::Signal::TERM)) {
            eprintln!("warning: this run will not end with `cargo xtask`: {e}");
        }
        if getppid().map(|p| p.as_raw_nonzero().get()) != Some(parent) {
            eprintln!("error: `cargo xtask` (pid {parent}) ended before this run started");
            std::process::exit(143);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = parent;
}

/// `bench bandwidth`: each method's force loop against an unknown sine and step of the
/// surface; prints its table.
fn bandwidth_cmd(
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
) -> Result<ExitCode, CliError> {
    let out = out.unwrap_or_else(|| scenario::project_root().join("results/bandwidth"));
    let how = studies::study::How::forced(force, jobs);
    Ok(print_written(studies::bandwidth::run(&out, &how)?))
}

/// `bench crossover`: every method on unknown ribs across their frequency under the pad;
/// prints its tables.
fn crossover_cmd(
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
    shard: Option<studies::sweep::Shard>,
) -> Result<ExitCode, CliError> {
    let out = out.unwrap_or_else(|| scenario::project_root().join("results/crossover"));
    let mut how = studies::study::How::forced(force, jobs);
    // Its cells keep their tables only (the figure reads the summary).
    how.timeseries = false;
    how.shard = shard;
    Ok(print_written(studies::crossover::run(&out, &how)?))
}

/// `bench robustness`: runs the robustness sweep and prints its table.
fn robustness_cmd(
    spec: Option<PathBuf>,
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
) -> Result<ExitCode, CliError> {
    let spec = spec.unwrap_or_else(studies::robustness::default_spec);
    let out = out.unwrap_or_else(|| scenario::project_root().join("results/robustness"));
    let r = studies::robustness::run(&spec, &out, force, jobs)?;
    for (id, why) in &r.failed {
        eprintln!("  could not run: {id}: {why}");
    }
    let code = print_written((r.markdown, r.files));
    Ok(if r.failed.is_empty() {
        code
    } else {
        ExitCode::FAILURE
    })
}

/// Prints a command's Markdown and the files it wrote.
fn print_written((markdown, files): (String, Vec<PathBuf>)) -> ExitCode {
    say!("{markdown}");
    for f in &files {
        say!("  wrote {}", f.display());
    }
    ExitCode::SUCCESS
}

/// Why a command line cannot be acted on.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// A method name that `--methods` does not know.
    #[error("unknown method `{name}` (one of {})", method_names())]
    UnknownMethod {
        /// The name given.
        name: String,
    },
    /// A method name that `bench tune` does not know.
    #[error("no method `{name}`; the methods: {}", method_names())]
    NoMethod {
        /// The name given.
        name: String,
    },
    /// `--tuned` could not be applied.
    #[error(transparent)]
    Tuned(#[from] studies::tune::TunedError),
    /// A scenario argument that names no scenario file.
    #[error("{}", missing_text(arg, file, why))]
    NoScenario {
        /// The argument as given.
        arg: String,
        /// The file it resolves to.
        file: PathBuf,
        /// Why it is not a scenario file.
        why: Missing,
    },
    /// `bench merge` of several inputs without `--out`.
    #[error("give --out FILE when merging more than one folder or files")]
    MergeOut,
    /// A sweep cell that the command line's `--set` makes invalid.
    #[error("cell {id}: {source}")]
    Cell {
        /// The cell.
        id: String,
        /// Why it cannot load.
        #[source]
        source: scenario::Error,
    },
    /// A hand-over method's tuning failed.
    #[error("tuning {method}: {source}")]
    HandoverTuning {
        /// The method.
        method: &'static str,
        /// Why.
        #[source]
        source: studies::sweep::StudyError,
    },
    /// `tune --task handover` named no hand-over method.
    #[error("`{name}` is not a hand-over method (ccdmp, dmp_goal_switching, cartesian_tracker)")]
    NoHandoverMethod {
        /// The name given.
        name: String,
    },
    /// A method's tuning failed.
    #[error("tuning {method}: {source}")]
    Tuning {
        /// The method.
        method: controllers::wiping::Method,
        /// Why.
        #[source]
        source: studies::sweep::StudyError,
    },
    /// The speed study failed.
    #[error(transparent)]
    Perf(#[from] studies::perf::SpeedupError),
    /// A scenario could not be loaded.
    #[error(transparent)]
    Scenario(#[from] harness::Error),
    /// The shipped scenarios or the tuned configuration could not be read.
    #[error(transparent)]
    Sweep(#[from] studies::sweep::StudyError),
}

/// Why a scenario argument names no scenario file.
#[derive(Debug)]
enum Missing {
    /// The path exists but cannot be read.
    Unreadable(std::io::Error),
    /// The path is a folder (or another non-file).
    NotAFile,
    /// No such file; the shipped scenarios, for the message.
    NoSuch {
        /// The scenarios folder.
        dir: PathBuf,
        /// The shipped scenarios' names.
        names: Vec<String>,
    },
}

fn missing_text(arg: &str, file: &Path, why: &Missing) -> String {
    match why {
        Missing::Unreadable(e) => format!("scenario `{arg}`: {}: {e}", file.display()),
        Missing::NotAFile => format!("scenario `{arg}`: {} is not a file", file.display()),
        Missing::NoSuch { dir, names } => format!(
            "no scenario `{arg}` ({} does not exist); the scenarios under {}: {}",
            file.display(),
            dir.display(),
            names.join(", ")
        ),
    }
}

impl From<scenario::Error> for CliError {
    fn from(e: scenario::Error) -> CliError {
        CliError::Scenario(e.into())
    }
}

/// Every method's name, comma-separated.
fn method_names() -> String {
    let all: Vec<&str> = controllers::wiping::Method::ALL
        .iter()
        .map(|m| m.name())
        .collect();
    all.join(", ")
}

/// A method's name on the command line.
fn parse_method(name: &str) -> Result<controllers::wiping::Method, CliError> {
    controllers::wiping::Method::from_name(name).ok_or_else(|| CliError::UnknownMethod {
        name: name.to_string(),
    })
}

/// `bench report`: runs the report and prints it with the files written.
fn report_cmd(args: ReportArgs) -> Result<ExitCode, CliError> {
    let settings = studies::report::Settings {
        seeds: args.seeds,
        shard: args.shard,
        force: args.force,
        jobs: args.jobs,
        base: args.set,
        scenarios: args.scenarios,
        methods: args.methods,
        outside: args.with,
        keep_records: args.keep_records,
    };
    let out = args
        .out
        .unwrap_or_else(|| scenario::project_root().join("results/report"));
    let r = studies::report::run(&out, &settings)?;
    if settings.shard.is_some() {
        say!("report shard done: run `bench report` unsharded (same --seeds and --set) to write the files");
    }
    say!("{}", r.markdown);
    for f in &r.files {
        say!("  wrote {}", f.display());
    }
    for (id, why) in &r.failed {
        eprintln!("  failed: {id}: {why}");
    }
    say!("report: {:.1} s", r.wall_s);
    Ok(if r.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `bench tune`: tunes each named method (every method by default) and prints its table.
fn tune_cmd(
    methods: &[String],
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
    task: &str,
) -> Result<ExitCode, CliError> {
    use controllers::wiping::Method;
    use studies::tune::TaskClass;
    if task == "handover" {
        return tune_handover_cmd(methods, out, force, jobs);
    }
    let class = if task == "two-arm" {
        TaskClass::TwoArm
    } else {
        TaskClass::OneArm
    };
    let chosen: Vec<Method> = if methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        methods
            .iter()
            .map(|n| Method::from_name(n).ok_or_else(|| CliError::NoMethod { name: n.clone() }))
            .collect::<Result<_, _>>()?
    };
    let out = out.unwrap_or_else(|| match class {
        TaskClass::OneArm => scenario::project_root().join("results/tune"),
        TaskClass::TwoArm => scenario::project_root().join("results/tune-two-arm"),
    });
    for m in chosen {
        let o = studies::tune::run((m, class), &out.join(m.name()), force, jobs, &[])
            .map_err(|source| CliError::Tuning { method: m, source })?;
        say!("{}", o.markdown);
        for f in &o.files {
            say!("  wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench tune --task handover`: tunes each named hand-over method (every one by default).
fn tune_handover_cmd(
    methods: &[String],
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
) -> Result<ExitCode, CliError> {
    use controllers::handover::HandoverMethod;
    let chosen: Vec<HandoverMethod> = if methods.is_empty() {
        HandoverMethod::ALL.to_vec()
    } else {
        methods
            .iter()
            .map(|n| {
                HandoverMethod::ALL
                    .into_iter()
                    .find(|m| m.name() == n)
                    .ok_or_else(|| CliError::NoHandoverMethod { name: n.clone() })
            })
            .collect::<Result<_, _>>()?
    };
    let out = out.unwrap_or_else(|| scenario::project_root().join("results/tune-handover"));
    for m in chosen {
        let o =
            studies::tune_handover::run(m, &out.join(m.name()), force, jobs).map_err(|source| {
                CliError::HandoverTuning {
                    method: m.name(),
                    source,
                }
            })?;
        say!("{}", o.markdown);
        for f in &o.files {
            say!("  wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench compare-gains`: runs the comparison and prints its table.
fn compare_gains_cmd(
    spec: Option<PathBuf>,
    out: Option<PathBuf>,
    force: bool,
    jobs: Option<usize>,
) -> Result<ExitCode, CliError> {
    use studies::compare_gains as cg;
    let spec = spec.unwrap_or_else(cg::default_spec);
    let out = out.unwrap_or_else(|| {
        scenario::project_root()
            .join("results")
            .join("compare-gains")
    });
    let comparison = cg::load(&spec)?;
    let replace = harness::output::folder::Replace::forced(force);
    let r = cg::run(&comparison, &out, jobs, true, replace)?;
    Ok(print_written((r.markdown, r.files)))
}

/// `bench regress`: runs the regression gate (or updates the baseline).
fn regress_cmd(
    update: bool,
    paths: &studies::regress::Paths,
    jobs: Option<usize>,
) -> Result<ExitCode, CliError> {
    let (outcome, text) = studies::regress::run(paths, update, jobs, true)?;
    say!("{}", text.trim_end_matches('\n'));
    Ok(if outcome.failures() == 0 {
        ExitCode::SUCCESS
    } else {
        eprintln!("regression gate FAILED: {} failure(s)", outcome.failures());
        ExitCode::FAILURE
    })
}

/// `bench perf`: the harness against bare MuJoCo.
fn perf_cmd(scenario: Option<String>, sweep_cells: usize) -> Result<ExitCode, CliError> {
    let arg = scenario.unwrap_or_else(|| scenario::DEFAULT_SCENARIO.to_string());
    let file = existing_scenario(&arg)?;
    let ls = scenario::load(&file)?;
    let mut m = studies::perf::measure(&ls)?;
    // The speedup sweep runs short wiping copies; a press scenario skips it.
    if sweep_cells > 0 && ls.scenario.wiping().is_some() {
        m.sweep = Some(studies::perf::sweep_speedup(&ls, sweep_cells)?);
    }
    say!("{}", studies::perf::markdown(&ls.name, &m));
    let (label, world) = studies::perf::randomised_world()?;
    say!("{}", studies::perf::world_markdown(&label, &world));
    let dir = studies::perf::tempfile_dir("cells")?;
    let cells = studies::perf_cell::report_cells(&dir);
    let methods = cells
        .as_ref()
        .ok()
        .map(|_| studies::perf_cell::method_ticks(&dir));
    let _ = std::fs::remove_dir_all(&dir);
    say!("\n{}", studies::perf_cell::markdown(&cells?));
    if let Some(m) = methods {
        say!("\n{}", studies::perf_cell::method_markdown(&m?));
    }
    Ok(ExitCode::SUCCESS)
}

/// `bench run`: runs one scenario with a progress bar and prints its summary.
fn run_cmd(
    scenario: Option<String>,
    out: Option<&Path>,
    force: bool,
    set: &[scenario::Override],
    tuned: bool,
) -> Result<ExitCode, CliError> {
    let arg = scenario.unwrap_or_else(|| scenario::DEFAULT_SCENARIO.to_string());
    let file = existing_scenario(&arg)?;
    let (set, record) = if tuned {
        let (s, r) = studies::tune::with_tuned(&file, set)?;
        (s, Some(r))
    } else {
        (set.to_vec(), None)
    };
    let ls = scenario::LoadedScenario {
        tuned: record,
        ..scenario::load_with_overrides(&file, &set)?
    };
    let pb = ProgressBar::new(0);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% sim, eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let dest = harness::Destination {
        path: out,
        replace: harness::output::folder::Replace::forced(force),
        writers: harness::output::Writers::Anyone,
        timeseries: true,
        figures: true,
        // One run: the controller may tick on a second core beside the physics.
        pipelining: harness::episode::Pipelining::for_one_run(&ls.scenario.sensing),
        record_run: true,
    };
    let lines = harness::progress::PlainLines::new(&pb);
    let result = harness::run_loaded_and_write_to(&ls, &dest, Some(&pb));
    drop(lines);
    pb.finish_and_clear();
    let (dir, s) = result?;
    print_summary(&file, &dir, &s);
    Ok(if let Some(reason) = &s.stopped {
        eprintln!("stopped early: {reason}");
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

/// The scenario file `arg` names (a path, or a name under `scenarios/`), or why there is
/// none: a file that cannot be read, a folder, or no such scenario (the shipped ones listed).
fn existing_scenario(arg: &str) -> Result<PathBuf, CliError> {
    let file = scenario::resolve(arg);
    let not = |why| CliError::NoScenario {
        arg: arg.to_string(),
        file: file.clone(),
        why,
    };
    match std::fs::metadata(&file) {
        Ok(m) if m.is_file() => return Ok(file),
        // A file that is there but cannot be read (a symbolic-link loop, no permission).
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(not(Missing::Unreadable(e)))
        }
        Ok(_) => return Err(not(Missing::NotAFile)),
        Err(_) => {}
    }
    let dir = scenario::project_root().join("scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map(|d| {
            d.filter_map(std::result::Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .filter_map(|p| Some(p.file_stem()?.to_string_lossy().into_owned()))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    Err(not(Missing::NoSuch { dir, names }))
}

/// Prints the summary of a finished `bench run` (results in `dir`).
fn print_summary(file: &Path, dir: &Path, s: &harness::metrics::Summary) {
    say!("scenario {}: {}", s.scenario, file.display());
    say!(
        "  force target {:.2} N, steady-state contact force {:.3} N (error {:+.3} N)",
        s.force_target,
        s.force_final_mean,
        s.steady_state_error
    );
    say!(
        "  force RMSE {:.3} N (contact) / {:.3} N (wrist sensor), max {:.2} N, contact lost {:.1}% of the time",
        s.force_rmse,
        s.force_rmse_sensor,
        s.force_max,
        100.0 * s.contact_loss_fraction
    );
    say!(
        "  wrist sensor vs MuJoCo contact force: RMS difference {:.4} N",
        s.sensor_vs_contact_rmse
    );
    if s.first_period_rmse.is_finite() {
        say!(
            "  wiping, {} executions: first period {:.3} N cold, {:.3} N learned; converged (last 3 periods) {:.3} N, p95 |error| {:.3} N",
            s.executions,
            s.first_period_rmse,
            s.learned_first_period_rmse,
            s.converged_rmse,
            s.force_p95_abs_err
        );
        say!(
            "  periods to converge {}, path RMSE {:.2} mm, pad tilt error {:.2} deg",
            if s.periods_to_converge.is_finite() {
                format!("{}", s.periods_to_converge)
            } else {
                "- (never under 10 % for three periods)".into()
            },
            s.path_rmse_mm,
            s.tilt_error_deg
        );
    }
    say!(
        "  {} physics steps, {:.2} s simulated in {:.2} s",
        s.steps,
        s.sim_time_s,
        s.wall_time_s
    );
    if let Some(kib) = harness::output::peak_memory_kib() {
        say!("  peak memory {:.1} MB (resident)", kib as f64 / 1024.0);
    }
    say!("  results: {}", dir.display());
}

fn sweep_cmd(
    spec: &str,
    force: bool,
    shard: Option<studies::sweep::Shard>,
    jobs: Option<usize>,
    out: Option<PathBuf>,
    set: &[scenario::Override],
) -> Result<ExitCode, CliError> {
    use studies::sweep;
    let file = sweep::spec::resolve(spec);
    let plan = sweep::spec::load(&file)?.with_base_overrides(set);
    // A bad --set is refused before any cell runs (and before anything is written).
    if !set.is_empty() {
        for cell in &plan.cells {
            scenario::load_with_overrides(&cell.file, &cell.overrides).map_err(|source| {
                CliError::Cell {
                    id: cell.id.clone(),
                    source,
                }
            })?;
        }
    }
    let opts = sweep::Options {
        out: out.unwrap_or_else(|| sweep::default_out(&plan.name)),
        force,
        shard,
        jobs,
        progress: true,
        replace: harness::output::folder::Replace::forced(force),
        timeseries: true,
        keep_records: Vec::new(),
    };
    let r = sweep::run(&plan, &opts)?;
    say!("{}", sweep::account(&plan, &opts, &r));
    for (id, why) in &r.failed {
        eprintln!("  failed: {id}: {why}");
    }
    Ok(if r.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `bench merge`: the shard summaries of `inputs` into one summary.
fn merge_cmd(inputs: &[String], out: Option<PathBuf>) -> Result<ExitCode, CliError> {
    use studies::sweep;
    let paths: Vec<PathBuf> = inputs
        .iter()
        .map(|a| {
            let p = PathBuf::from(a);
            if !p.exists() && !a.contains('/') && sweep::default_out(a).is_dir() {
                sweep::default_out(a)
            } else {
                p
            }
        })
        .collect();
    let out = match (out, paths.as_slice()) {
        (Some(o), _) => o,
        (None, [dir]) if dir.is_dir() => dir.join("summary.csv"),
        _ => return Err(CliError::MergeOut),
    };
    let (n, t) = sweep::merge::merge_into(&paths, &out)?;
    let failed = sweep::failures(&t);
    say!(
        "merged {n} shard(s): {} cells, {} failed -> {}",
        t.rows.len(),
        failed.len(),
        out.display()
    );
    for (id, why) in &failed {
        eprintln!("  failed: {id}: {why}");
    }
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/speed.md states `bench perf`'s default number of sweep cells as the CLI's own.
    #[test]
    fn the_speed_docs_state_the_perf_sweeps_default() {
        let Cmd::Perf { sweep_cells, .. } = Cli::parse_from(["bench", "perf"]).command else {
            panic!("`bench perf` did not parse as Perf");
        };
        let doc = include_str!("../../../docs/speed.md");
        let stated = format!("(default {sweep_cells}, one short execution each)");
        assert!(
            doc.contains(&stated),
            "docs/speed.md does not say \"{stated}\""
        );
    }
}
