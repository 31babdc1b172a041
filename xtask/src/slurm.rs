//! `cargo xtask slurm-check`: the README's Slurm job array, run for real on a throwaway
//! single-node Slurm.
//!
//! It installs `slurm-wlm` and `munge` with apt when they are missing (root only), writes a
//! configuration and a munge key under a temporary folder (`SLURM_CONF` points every command
//! at it; its `SlurmctldPort` and `SlurmdPort` are two TCP ports found free at run time, so
//! neither a Slurm of the machine's own nor another check is disturbed, and a daemon that
//! stops because its port was taken meanwhile is reported with the port), starts
//! `munged`, `slurmctld` and `slurmd` in the foreground as its own children, submits the
//! README's job-array script with only the sweep's name and the array's size changed,
//! submits the README's merge step as a job depending on it, and checks that the merged
//! `summary.csv` equals the unsharded sweep's in every column but the wall-clock ones. It
//! stops exactly the daemons it started, by their process ids, on success, on failure and
//! on a panic (their guard's `Drop`).

use std::fs;
use std::net::{Ipv4Addr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context};

/// The sweep the check runs, and in how many shards, by default.
pub const DEFAULT_SWEEP: &str = "press_grid";
/// Shards (array tasks).
pub const DEFAULT_SHARDS: usize = 4;
/// How long the job array and the merge may take (s).
const JOB_TIMEOUT_S: u64 = 600;

/// The options of `cargo xtask slurm-check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// The sweep to run (a name under scenarios/sweeps/ or a path).
    #[arg(long, default_value = DEFAULT_SWEEP)]
    pub sweep: String,
    /// Shards: the job array's size.
    #[arg(long, default_value_t = DEFAULT_SHARDS)]
    pub shards: usize,
}

/// The command.
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    if let Some(why) = unavailable() {
        return Err(anyhow!("slurm-check cannot run here: {why}"));
    }
    let c = check(&args.sweep, args.shards)?;
    println!(
        "slurm-check: job {}, {} rows compared, {:.1} s",
        c.job_id, c.rows, c.seconds
    );
    let r = check_report(2)?;
    println!(
        "slurm-check: report job {}, {} rows compared, {:.1} s",
        r.job_id, r.rows, r.seconds
    );
    Ok(())
}

/// Why the check cannot run on this machine, if it cannot.
pub fn unavailable() -> Option<String> {
    if !cfg!(target_os = "linux") {
        return Some("it needs Linux (Debian's slurm-wlm and munge)".into());
    }
    if !crate::system::is_root() {
        return Some(
            "it must run as root (it installs slurm-wlm and munge and starts their daemons)".into(),
        );
    }
    if !installed() && !crate::system::has_apt() {
        return Some(
            "slurm-wlm and munge are missing and there is no apt-get to install them".into(),
        );
    }
    None
}

/// Whether the daemons and commands the check uses are all here.
fn installed() -> bool {
    [
        "munged",
        "slurmctld",
        "slurmd",
        "sbatch",
        "squeue",
        "scontrol",
        "sinfo",
    ]
    .iter()
    .all(|c| which(c).is_some())
}

fn which(cmd: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin"].map(PathBuf::from))
        .map(|d| d.join(cmd))
        .find(|p| p.is_file())
}

fn ensure_installed() -> anyhow::Result<()> {
    if installed() {
        return Ok(());
    }
    eprintln!("Installing Debian's slurm-wlm and munge ...");
    crate::system::apt_install(&["slurm-wlm", "munge"])?;
    if installed() {
        Ok(())
    } else {
        Err(anyhow!(
            "slurm-wlm and munge are installed but their commands are not found"
        ))
    }
}

/// The daemons this check started, stopped by their process ids when dropped.
struct Daemons {
    started: Vec<(&'static str, Child)>,
    /// The TCP port each Slurm daemon listens on, by its name, and the configuration key.
    ports: Vec<(&'static str, &'static str, u16)>,
}

impl Daemons {
    fn start(&mut self, name: &'static str, cmd: &mut Command, log: &Path) -> anyhow::Result<u32> {
        let out = fs::File::create(log)?;
        let child = cmd
            .stdin(Stdio::null())
            .stdout(out.try_clone()?)
            .stderr(out)
            .spawn()
            .with_context(|| format!("starting {name}"))?;
        let pid = child.id();
        self.started.push((name, child));
        Ok(pid)
    }

    /// Fails when a daemon has already exited, naming its port when another process holds
    /// it (the daemon could not listen there).
    fn all_running(&mut self) -> anyhow::Result<()> {
        for (name, child) in &mut self.started {
            if let Some(status) = child.try_wait()? {
                let taken = self
                    .ports
                    .iter()
                    .find(|(daemon, _, port)| daemon == name && port_taken(*port));
                return Err(match taken {
                    Some((_, key, port)) => anyhow!(
                        "{name} exited ({status}): its port {port} ({key} in slurm.conf) is \
                         taken by another process"
                    ),
                    None => anyhow!("{name} exited ({status})"),
                });
            }
        }
        Ok(())
    }
}

impl Drop for Daemons {
    fn drop(&mut self) {
        // The last started first: slurmd, slurmctld, then munged.
        while let Some((name, mut child)) = self.started.pop() {
            let pid = child.id();
            if matches!(child.try_wait(), Ok(Some(_))) {
                // Already exited (and reaped): its pid may be another process's now.
                eprintln!("slurm-check: {name} (pid {pid}) had already exited");
                continue;
            }
            let _ = Command::new("kill").arg(pid.to_string()).status();
            let deadline = Instant::now() + Duration::from_secs(10);
            let mut exited = false;
            while Instant::now() < deadline {
                if matches!(child.try_wait(), Ok(Some(_))) {
                    exited = true;
                    break;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
            if !exited {
                let _ = child.kill();
                let _ = child.wait();
            }
            eprintln!("slurm-check: stopped {name} (pid {pid})");
        }
    }
}

/// The jobs this check submitted, cancelled when dropped before they finished: a check
/// that fails or times out must not leave shards running (and writing into the folder it
/// then removes).
struct Submitted<'a> {
    ids: Vec<String>,
    conf: &'a Path,
    finished: bool,
}

impl Drop for Submitted<'_> {
    fn drop(&mut self) {
        if self.finished || self.ids.is_empty() {
            return;
        }
        let _ = Command::new("scancel")
            .args(&self.ids)
            .env("SLURM_CONF", self.conf)
            .status();
        let deadline = Instant::now() + Duration::from_secs(30);
        while Instant::now() < deadline {
            let gone = Command::new("squeue")
                .args(["-h", "-j", &self.ids.join(",")])
                .env("SLURM_CONF", self.conf)
                .output()
                .is_ok_and(|o| o.status.success() && o.stdout.iter().all(u8::is_ascii_whitespace));
            if gone {
                break;
            }
            std::thread::sleep(Duration::from_millis(250));
        }
        eprintln!("slurm-check: cancelled jobs {}", self.ids.join(", "));
    }
}

/// What the check found.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The array job's id.
    pub job_id: String,
    /// Rows compared between the merged and the unsharded summary.
    pub rows: usize,
    /// Wall time of the whole check (s).
    pub seconds: f64,
}

/// The README's job-array script (the fenced block after "With Slurm") and its merge
/// command (`sbatch --dependency=afterany:JOBID --wrap "..."`).
pub fn readme_script() -> anyhow::Result<(String, String)> {
    readme_script_after("With Slurm")
}

/// The sentence the README's Slurm path for the whole report follows.
pub const REPORT_ANCHOR: &str = "The whole report on Slurm";

/// The job-array script and merge command of the first ```sh block after `anchor`.
pub fn readme_script_after(anchor: &str) -> anyhow::Result<(String, String)> {
    let readme = crate::workspace::project_root().join("README.md");
    let text = fs::read_to_string(&readme).with_context(|| readme.display().to_string())?;
    let at = text
        .find(anchor)
        .ok_or_else(|| anyhow!("README.md: no \"{anchor}\" section"))?;
    let rest = &text[at..];
    let start = rest
        .find("```sh\n")
        .ok_or_else(|| anyhow!("README.md: no ```sh block after \"With Slurm\""))?
        + "```sh\n".len();
    let len = rest[start..]
        .find("```")
        .ok_or_else(|| anyhow!("README.md: the Slurm script's block is not closed"))?;
    let script = rest[start..start + len].to_string();
    let rest = &rest[start + len..];
    let merge_at = rest
        .find("--wrap \"")
        .ok_or_else(|| anyhow!("README.md: no `--wrap \"...\"` merge step after the script"))?
        + "--wrap \"".len();
    let merge_len = rest[merge_at..]
        .find('"')
        .ok_or_else(|| anyhow!("README.md: the merge step's quote is not closed"))?;
    Ok((script, rest[merge_at..merge_at + merge_len].to_string()))
}

/// The README's script with the sweep `name` (as the README has it: `press_grid`) replaced
/// by `sweep` and the array's size by `shards`. Returns the script and the CPUs each task
/// asks for.
pub fn adapt_script(script: &str, sweep: &str, shards: usize) -> anyhow::Result<(String, usize)> {
    if !script.contains(DEFAULT_SWEEP) {
        return Err(anyhow!(
            "README's Slurm script does not name the sweep {DEFAULT_SWEEP}"
        ));
    }
    let (resized, cpus) = resize_array(script, shards)?;
    Ok((resized.replace(DEFAULT_SWEEP, sweep), cpus))
}

/// The script with its array's size (`--array=0-N` and the `/SIZE"` of the shard argument)
/// changed to `shards`, and the CPUs each task asks for.
fn resize_array(script: &str, shards: usize) -> anyhow::Result<(String, usize)> {
    let array = script
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array=0-"))
        .ok_or_else(|| anyhow!("README's Slurm script: no `#SBATCH --array=0-N` line"))?;
    let size: usize = array
        .trim()
        .parse::<usize>()
        .map_err(|e| anyhow!("README's Slurm script: `--array=0-{array}`: {e}"))?
        + 1;
    let cpus = script
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --cpus-per-task="))
        .map_or(Ok(1), |v| v.trim().parse::<usize>())
        .map_err(|e| anyhow!("README's Slurm script: `--cpus-per-task`: {e}"))?;
    let adapted = script
        .replace(
            &format!("--array=0-{}", size - 1),
            &format!("--array=0-{}", shards - 1),
        )
        .replace(&format!("/{size}\""), &format!("/{shards}\""));
    Ok((adapted, cpus))
}

/// The folder of this process's throwaway cluster: configuration, munge key, state, logs.
fn cluster_folder() -> PathBuf {
    std::env::temp_dir().join(format!("slurm-check-{}", std::process::id()))
}

/// What every check does first: the packages installed, MuJoCo fetched, a fresh cluster
/// folder. Returns the start time, MuJoCo's folder and the cluster folder.
fn prepare(shards: usize) -> anyhow::Result<(Instant, PathBuf, PathBuf)> {
    if shards == 0 {
        return Err(anyhow!("--shards must be at least 1"));
    }
    let started = Instant::now();
    ensure_installed()?;
    let mujoco = crate::mujoco::ensure()?;
    let tmp = cluster_folder();
    let _ = fs::remove_dir_all(&tmp);
    for d in ["state", "spool", "munge", "logs"] {
        fs::create_dir_all(tmp.join(d))?;
    }
    Ok((started, mujoco, tmp))
}

/// The check's result: on success the cluster folder is removed and the time printed; on
/// failure it is kept and named.
fn concluded(
    outcome: anyhow::Result<(String, usize)>,
    (started, tmp, what): (Instant, &Path, &str),
) -> anyhow::Result<Checked> {
    match outcome {
        Ok((job_id, rows)) => {
            let _ = fs::remove_dir_all(tmp);
            let seconds = started.elapsed().as_secs_f64();
            println!("slurm-check: {what} passed in {seconds:.1} s");
            Ok(Checked {
                job_id,
                rows,
                seconds,
            })
        }
        Err(e) => Err(e.context(format!(
            "slurm-check ({what}) failed (its configuration and logs are kept in {})",
            tmp.display()
        ))),
    }
}

/// Runs the check with sweep `sweep` in `shards` array tasks.
pub fn check(sweep: &str, shards: usize) -> anyhow::Result<Checked> {
    let (started, mujoco, tmp) = prepare(shards)?;
    // The sweep under a name of the check's own, so results/sweeps/ of the user's runs
    // is not touched; its scenarios resolve as the original's do.
    let spec_src = resolve_sweep(sweep);
    let stem = format!(
        "slurm_check_{}",
        spec_src
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy())
    );
    let spec = tmp.join(format!("{stem}.toml"));
    let text = fs::read_to_string(&spec_src).with_context(|| spec_src.display().to_string())?;
    fs::write(&spec, without_own_name(&text))?;
    let results = crate::workspace::project_root()
        .join("results")
        .join("sweeps")
        .join(&stem);
    let _ = fs::remove_dir_all(&results);
    let outcome = run_cluster(&tmp, &spec, &stem, shards, &mujoco);
    let _ = fs::remove_dir_all(&results);
    concluded(outcome, (started, &tmp, "sweep"))
}

/// The check on a sweep whose third cell (cell 2, so shard 2 of 4) asks for a force out
/// of range: it must fail, naming shard 2 and the cell's error.
pub fn check_failing_shard() -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("slurm-check-failing-{}", std::process::id()));
    fs::create_dir_all(&dir)?;
    let spec = dir.join("failing_shard.toml");
    fs::write(
        &spec,
        "description = \"Four press cells; the third asks for a force out of range.\"\n\
         scenarios = [\"press_10N_0deg\"]\n\n[grid]\n\
         \"press.force_target_n\" = [5.0, 10.0, 1e9, 20.0]\n",
    )?;
    let outcome = check(&spec.display().to_string(), DEFAULT_SHARDS);
    let _ = fs::remove_dir_all(&dir);
    match outcome {
        Ok(_) => Err(anyhow!("slurm-check passed a sweep whose shard 2 fails")),
        Err(e) => {
            let message = format!("{e:#}");
            // Shard 2 by its number; that the cell's error names the field is read from its
            // log (the output of another process).
            let named = e.downcast_ref::<ShardsFailed>().is_some_and(|f| {
                f.failed
                    .iter()
                    .any(|s| s.shard == 2 && s.log_tail.contains("press.force_target_n"))
            });
            if named {
                println!("slurm-check: the failing shard was named, as it must be:\n{message}");
                // The kept logs of a failure the check expected.
                let _ = fs::remove_dir_all(cluster_folder());
                Ok(())
            } else {
                Err(anyhow!(
                    "slurm-check failed, but without naming shard 2: {message}"
                ))
            }
        }
    }
}

/// The spec without a top-level `name = ...` (its results folder would be that name, not
/// the check's own).
fn without_own_name(spec: &str) -> String {
    let mut top_level = true;
    let mut out = String::with_capacity(spec.len());
    for line in spec.lines() {
        let t = line.trim_start();
        top_level &= !t.starts_with('[');
        let is_name = t
            .strip_prefix("name")
            .is_some_and(|r| r.trim_start().starts_with('='));
        if !(top_level && is_name) {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// A sweep's spec file from its name or path, as `bench sweep` resolves it
/// (`studies::sweep::spec::resolve`, which the xtask does not link: keep the two alike).
fn resolve_sweep(arg: &str) -> PathBuf {
    let p = PathBuf::from(arg);
    if p.is_file() || arg.ends_with(".toml") || arg.contains('/') {
        p
    } else {
        crate::workspace::project_root()
            .join("scenarios")
            .join("sweeps")
            .join(format!("{arg}.toml"))
    }
}

/// A job array and its merge step, as the README writes them (adapted to the check).
struct ArrayJob {
    /// The job-array script.
    script: String,
    /// CPUs each task asks for.
    cpus: usize,
    /// The merge command (run by `sbatch --wrap` once the array is done).
    merge: String,
    /// Array tasks.
    shards: usize,
}

/// Starts the cluster, runs the job array and the merge step, and checks that every shard
/// and the merge completed; the daemons stop when this returns. Returns the array's job id.
fn run_array(tmp: &Path, job: &ArrayJob, mujoco: &Path) -> anyhow::Result<String> {
    let job_file = tmp.join("job.sh");
    fs::write(&job_file, &job.script)?;
    let (ctld_port, slurmd_port) = free_ports()?;
    let conf = write_config(tmp, job.cpus * job.shards, ctld_port, slurmd_port)?;
    println!("slurm-check: slurmctld on port {ctld_port}, slurmd on port {slurmd_port}");
    let mut daemons = Daemons {
        started: Vec::new(),
        ports: vec![
            ("slurmctld", "SlurmctldPort", ctld_port),
            ("slurmd", "SlurmdPort", slurmd_port),
        ],
    };
    start_daemons(&mut daemons, tmp, &conf)?;
    let env = |cmd: &mut Command| {
        cmd.env("SLURM_CONF", &conf);
        crate::mujoco::apply_env(cmd, mujoco);
    };
    let mut sbatch = Command::new("sbatch");
    env(&mut sbatch);
    sbatch
        .args(["--parsable", "--chdir"])
        .arg(crate::workspace::project_root())
        .arg("--output")
        .arg(tmp.join("logs/shard-%a.out"))
        .arg(&job_file);
    // Declared after the daemons, so dropped before them: a failed check cancels its jobs
    // while the cluster still runs.
    let mut jobs = Submitted {
        ids: Vec::new(),
        conf: &conf,
        finished: false,
    };
    let job_id = submitted(&mut sbatch)?;
    jobs.ids.push(job_id.clone());
    println!("slurm-check: job {job_id} submitted");
    let mut merge_cmd = Command::new("sbatch");
    env(&mut merge_cmd);
    merge_cmd
        .arg("--parsable")
        .arg(format!("--dependency=afterany:{job_id}"))
        .arg("--chdir")
        .arg(crate::workspace::project_root())
        .arg("--output")
        .arg(tmp.join("logs/merge.out"))
        .args(["--wrap", &job.merge]);
    let merge_id = submitted(&mut merge_cmd)?;
    jobs.ids.push(merge_id.clone());
    println!(
        "slurm-check: merge step `{}` submitted as job {merge_id}",
        job.merge
    );
    wait_for(&[&job_id, &merge_id], &conf, &mut daemons)?;
    jobs.finished = true;
    let shard_states = job_states(&job_id, &conf)?;
    report_shards(&shard_states, tmp, job.shards)?;
    let merged_state = job_states(&merge_id, &conf)?;
    if merged_state.iter().any(|s| s.state != "COMPLETED") {
        return Err(anyhow!(
            "the merge job {merge_id} failed: {:?}\n{}",
            merged_state,
            tail(&tmp.join("logs/merge.out"))
        ));
    }
    println!(
        "slurm-check: merge job {merge_id}: {}",
        tail(&tmp.join("logs/merge.out")).trim()
    );
    Ok(job_id)
}

/// Starts the cluster, runs the job array and the merge, compares; the daemons stop when
/// this returns.
fn run_cluster(
    tmp: &Path,
    spec: &Path,
    stem: &str,
    shards: usize,
    mujoco: &Path,
) -> anyhow::Result<(String, usize)> {
    let (script, merge) = readme_script()?;
    let (script, cpus) = adapt_script(&script, &spec.display().to_string(), shards)?;
    println!(
        "slurm-check: submitting the README's script ({shards} shards of {})",
        spec.display()
    );
    let job = ArrayJob {
        script,
        cpus,
        merge: merge.replace(DEFAULT_SWEEP, stem),
        shards,
    };
    let job_id = run_array(tmp, &job, mujoco)?;
    let sweep_dir = crate::workspace::project_root()
        .join("results/sweeps")
        .join(stem);
    for shard in 0..shards {
        let f = sweep_dir.join(format!("summary.shard-{shard}-of-{shards}.csv"));
        let rows = fs::read_to_string(&f).map_or(0, |t| t.lines().count().saturating_sub(1));
        println!(
            "slurm-check: shard {shard}'s summary: {} ({rows} cells)",
            f.display()
        );
    }
    let merged = sweep_dir.join("summary.csv");
    let unsharded = tmp.join("unsharded");
    println!("slurm-check: the unsharded sweep, for comparison");
    crate::forward::run(
        "sweep",
        &[
            spec.display().to_string(),
            "--out".into(),
            unsharded.display().to_string(),
        ],
    )?;
    let rows = compare_summaries(&merged, &unsharded.join("summary.csv"))?;
    println!(
        "slurm-check: merged summary.csv equals the unsharded sweep's ({rows} rows, every column but the wall-clock ones)"
    );
    Ok((job_id, rows))
}

/// The small report the check runs (1 scenario with its transfer cases, 2 methods, 2
/// seeds, short executions): every stage, in a few seconds of cells.
const SMALL_REPORT: &str = "--seeds 2 --scenarios wipe_incline_10deg_unknown --methods ccdmp_lwpr,fixed_offset --set wiping.executions=2 --set wiping.periods=3";

/// The README's Slurm path for the whole report, run on a small report (the README's
/// command with [`SMALL_REPORT`]'s options and a folder of the check's own) in `shards`
/// array tasks: the merged `summary.csv` must equal the unsharded report's in every
/// column but the wall-clock ones.
pub fn check_report(shards: usize) -> anyhow::Result<Checked> {
    let (started, mujoco, tmp) = prepare(shards)?;
    let (script, merge) = readme_script_after(REPORT_ANCHOR)?;
    let (script, cpus) = resize_array(&script, shards)?;
    let command = "cargo xtask report";
    if !script.contains(command) || !merge.contains(command) {
        return Err(anyhow!(
            "README's report Slurm path: the script and the merge must run `{command}`"
        ));
    }
    let sharded = tmp.join("report");
    let small = format!("--out {} {SMALL_REPORT}", sharded.display());
    let job = ArrayJob {
        script: script.replace(command, &format!("{command} {small}")),
        cpus,
        merge: merge.replace(command, &format!("{command} {small}")),
        shards,
    };
    println!(
        "slurm-check: submitting the README's report script ({shards} shards of a small report)"
    );
    let outcome = run_array(&tmp, &job, &mujoco).and_then(|job_id| {
        let unsharded = tmp.join("unsharded-report");
        println!("slurm-check: the unsharded report, for comparison");
        let mut args = vec!["--out".to_string(), unsharded.display().to_string()];
        args.extend(SMALL_REPORT.split(' ').map(String::from));
        crate::forward::run("report", &args)?;
        let rows = compare_summaries(&sharded.join("summary.csv"), &unsharded.join("summary.csv"))?;
        println!(
            "slurm-check: the merged report's summary.csv equals the unsharded report's ({rows} rows, every column but the wall-clock ones)"
        );
        Ok((job_id, rows))
    });
    concluded(outcome, (started, &tmp, "report"))
}

fn submitted(cmd: &mut Command) -> anyhow::Result<String> {
    let out = cmd.output().context("running sbatch")?;
    if !out.status.success() {
        return Err(anyhow!(
            "sbatch failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let id = String::from_utf8_lossy(&out.stdout).trim().to_string();
    Ok(id.split(';').next().unwrap_or_default().to_string())
}

/// Two distinct TCP ports free now, for slurmctld and slurmd: each found by binding port 0
/// (the kernel picks a free one), read, and closed once both are read (so the two differ).
/// The bind is on every address (0.0.0.0), not 127.0.0.1 alone, because the daemons listen
/// on every address: a port free on 127.0.0.1 but held on another address would not do.
/// No traffic is sent. Another process may still take a port before its daemon listens:
/// the daemon then exits and [`Daemons::all_running`] names the port.
pub fn free_ports() -> anyhow::Result<(u16, u16)> {
    let bind = || {
        TcpListener::bind((Ipv4Addr::UNSPECIFIED, 0)).context("binding a free TCP port (port 0)")
    };
    let (first, second) = (bind()?, bind()?);
    let ports = (first.local_addr()?.port(), second.local_addr()?.port());
    drop((first, second));
    Ok(ports)
}

/// Whether another process holds TCP `port` (it cannot be bound on every address).
fn port_taken(port: u16) -> bool {
    TcpListener::bind((Ipv4Addr::UNSPECIFIED, port)).is_err()
}

/// A one-node configuration in `tmp` for `cpus` CPUs (the node's own count is overridden:
/// the README's tasks ask for more than this machine has, and all shards run at once), the
/// controller on TCP port `ctld_port` and the node's daemon on `slurmd_port`.
fn write_config(
    tmp: &Path,
    cpus: usize,
    ctld_port: u16,
    slurmd_port: u16,
) -> anyhow::Result<PathBuf> {
    let host = String::from_utf8(Command::new("hostname").arg("-s").output()?.stdout)?
        .trim()
        .to_string();
    let t = tmp.display();
    let conf = format!(
        "ClusterName=slurmcheck\n\
         SlurmctldHost={host}\n\
         SlurmctldPort={ctld_port}\n\
         SlurmdPort={slurmd_port}\n\
         SlurmUser=root\n\
         SlurmdUser=root\n\
         AuthType=auth/munge\n\
         CredType=cred/munge\n\
         AuthInfo=socket={t}/munge/munge.socket\n\
         StateSaveLocation={t}/state\n\
         SlurmdSpoolDir={t}/spool\n\
         SlurmctldPidFile={t}/slurmctld.pid\n\
         SlurmdPidFile={t}/slurmd.pid\n\
         SlurmctldLogFile={t}/logs/slurmctld.log\n\
         SlurmdLogFile={t}/logs/slurmd.log\n\
         ProctrackType=proctrack/linuxproc\n\
         TaskPlugin=task/none\n\
         JobAcctGatherType=jobacct_gather/none\n\
         SelectType=select/cons_tres\n\
         SelectTypeParameters=CR_Core\n\
         SlurmdParameters=config_overrides\n\
         ReturnToService=2\n\
         MinJobAge=600\n\
         NodeName={host} CPUs={cpus} State=UNKNOWN\n\
         PartitionName=check Nodes={host} Default=YES MaxTime=INFINITE State=UP\n"
    );
    let path = tmp.join("slurm.conf");
    fs::write(&path, conf)?;
    Ok(path)
}

/// munged (with a fresh key), slurmctld and slurmd, each in the foreground as a child;
/// returns once the node is idle.
fn start_daemons(daemons: &mut Daemons, tmp: &Path, conf: &Path) -> anyhow::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let key = tmp.join("munge/munge.key");
    let mut bytes = vec![0u8; 1024];
    std::io::Read::read_exact(&mut fs::File::open("/dev/urandom")?, &mut bytes)?;
    fs::write(&key, &bytes)?;
    fs::set_permissions(&key, fs::Permissions::from_mode(0o400))?;
    let socket = tmp.join("munge/munge.socket");
    let pid = daemons.start(
        "munged",
        Command::new(which("munged").unwrap_or("munged".into()))
            .args(["--foreground", "--force", "--key-file"])
            .arg(&key)
            .arg("--socket")
            .arg(&socket)
            .arg("--pid-file")
            .arg(tmp.join("munge/munged.pid"))
            .arg("--log-file")
            .arg(tmp.join("logs/munged.log"))
            .arg("--seed-file")
            .arg(tmp.join("munge/munge.seed")),
        &tmp.join("logs/munged.out"),
    )?;
    println!("slurm-check: started munged (pid {pid})");
    wait_until("munged's socket", 20, daemons, || Ok(socket.exists()))?;
    // Free when picked; say so if another process has taken one since.
    for (name, key, port) in &daemons.ports {
        if port_taken(*port) {
            return Err(anyhow!(
                "{name}'s port {port} ({key} in slurm.conf), free a moment ago, is taken by \
                 another process now; run the check again"
            ));
        }
    }
    for (name, log) in [("slurmctld", "slurmctld.out"), ("slurmd", "slurmd.out")] {
        let mut cmd = Command::new(which(name).unwrap_or(name.into()));
        cmd.arg("-D").env("SLURM_CONF", conf);
        let pid = daemons.start(name, &mut cmd, &tmp.join("logs").join(log))?;
        println!("slurm-check: started {name} (pid {pid})");
    }
    wait_until("the node to be idle", 60, daemons, || {
        let out = Command::new("sinfo")
            .args(["-h", "-o", "%t"])
            .env("SLURM_CONF", conf)
            .output()?;
        Ok(String::from_utf8_lossy(&out.stdout).trim() == "idle")
    })
}

/// Polls `ready` every 250 ms for up to `seconds`, failing early when a daemon exits.
fn wait_until(
    what: &str,
    seconds: u64,
    daemons: &mut Daemons,
    mut ready: impl FnMut() -> anyhow::Result<bool>,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + Duration::from_secs(seconds);
    loop {
        daemons.all_running()?;
        if ready()? {
            return Ok(());
        }
        if Instant::now() > deadline {
            return Err(anyhow!("timed out after {seconds} s waiting for {what}"));
        }
        std::thread::sleep(Duration::from_millis(250));
    }
}

/// Waits until none of `jobs` is queued or running.
fn wait_for(jobs: &[&str], conf: &Path, daemons: &mut Daemons) -> anyhow::Result<()> {
    wait_until("the jobs to finish", JOB_TIMEOUT_S, daemons, || {
        let out = Command::new("squeue")
            .args(["-h", "-o", "%i %T", "-j", &jobs.join(",")])
            .env("SLURM_CONF", conf)
            .output()?;
        // A failed squeue (the controller busy) is asked again, not taken for "finished".
        Ok(out.status.success() && String::from_utf8_lossy(&out.stdout).trim().is_empty())
    })
}

/// One job's (or array task's) end as `scontrol show job` says it.
#[derive(Debug, Clone)]
pub struct JobState {
    /// The array task's id (`None` for a plain job).
    pub task: Option<usize>,
    /// `COMPLETED`, `FAILED`, ...
    pub state: String,
    /// `ExitCode=code:signal`.
    pub exit_code: String,
}

fn job_states(job: &str, conf: &Path) -> anyhow::Result<Vec<JobState>> {
    let out = Command::new("scontrol")
        .args(["show", "job", "-o", job])
        .env("SLURM_CONF", conf)
        .output()?;
    if !out.status.success() {
        return Err(anyhow!(
            "scontrol show job {job} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(parse_job_states(&text))
}

/// Parses `scontrol show job -o`: one line per job or array task.
pub fn parse_job_states(text: &str) -> Vec<JobState> {
    let field = |line: &str, key: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .map(str::to_string)
    };
    text.lines()
        .filter(|l| l.contains("JobId="))
        .map(|l| JobState {
            task: field(l, "ArrayTaskId=").and_then(|v| v.parse().ok()),
            state: field(l, "JobState=").unwrap_or_default(),
            exit_code: field(l, "ExitCode=").unwrap_or_default(),
        })
        .collect()
}

/// Shards of the job array that did not complete.
#[derive(Debug, thiserror::Error)]
#[error("{}", failed.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
pub struct ShardsFailed {
    /// Each shard that did not complete, in shard order.
    pub failed: Vec<FailedShard>,
}

/// A shard (array task) that did not complete.
#[derive(Debug, Clone)]
pub struct FailedShard {
    /// The shard's index (its array task id).
    pub shard: usize,
    /// Shards in the array.
    pub shards: usize,
    /// How it ended (`FAILED`, ...; `MISSING` when Slurm does not know it).
    pub state: String,
    /// `ExitCode=code:signal` (empty when missing).
    pub exit_code: String,
    /// The last lines of its output.
    pub log_tail: String,
}

impl std::fmt::Display for FailedShard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "shard {} of {} (array task {}) ended {}, exit code {}:\n{}",
            self.shard, self.shards, self.shard, self.state, self.exit_code, self.log_tail
        )
    }
}

/// Prints each shard's end and summary file; fails naming every shard that did not
/// complete, with the end of its output.
fn report_shards(states: &[JobState], tmp: &Path, shards: usize) -> Result<(), ShardsFailed> {
    let mut failed = Vec::new();
    for shard in 0..shards {
        let s = states.iter().find(|s| s.task == Some(shard));
        let (state, code) = s.map_or(("MISSING", ""), |s| {
            (s.state.as_str(), s.exit_code.as_str())
        });
        println!("slurm-check: shard {shard}/{shards}: {state} (exit code {code})");
        if state != "COMPLETED" {
            failed.push(FailedShard {
                shard,
                shards,
                state: state.to_string(),
                exit_code: code.to_string(),
                log_tail: tail(&tmp.join(format!("logs/shard-{shard}.out"))),
            });
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(ShardsFailed { failed })
    }
}

/// The last lines of a log file.
fn tail(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(8)..].join("\n")
}

/// Compares two sweep summaries in every column whose name does not contain `wall`;
/// returns the rows compared.
pub fn compare_summaries(merged: &Path, unsharded: &Path) -> anyhow::Result<usize> {
    let read = |p: &Path| -> anyhow::Result<(Vec<String>, Vec<Vec<String>>)> {
        let mut r = csv::Reader::from_path(p).with_context(|| p.display().to_string())?;
        let header = r.headers()?.iter().map(str::to_string).collect();
        let rows = r
            .records()
            .map(|rec| rec.map(|rec| rec.iter().map(str::to_string).collect()))
            .collect::<Result<_, _>>()?;
        Ok((header, rows))
    };
    let (h1, r1) = read(merged)?;
    let (h2, r2) = read(unsharded)?;
    if h1 != h2 {
        return Err(anyhow!(
            "the merged summary's columns differ from the unsharded one's"
        ));
    }
    if r1.len() != r2.len() {
        return Err(anyhow!(
            "the merged summary has {} rows, the unsharded one {}",
            r1.len(),
            r2.len()
        ));
    }
    for (i, (a, b)) in r1.iter().zip(&r2).enumerate() {
        for (c, name) in h1.iter().enumerate() {
            if !name.contains("wall") && a[c] != b[c] {
                return Err(anyhow!(
                    "row {i}, column `{name}`: merged {} against unsharded {}",
                    a[c],
                    b[c]
                ));
            }
        }
    }
    Ok(r1.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The README's script is found, and only its sweep and array size change.
    #[test]
    fn the_readme_script_is_adapted_only_in_sweep_and_size() {
        let (script, merge) = readme_script().unwrap();
        assert!(
            merge.starts_with("cargo xtask merge results/sweeps/"),
            "{merge}"
        );
        let (adapted, cpus) = adapt_script(&script, "/tmp/x/other.toml", 4).unwrap();
        assert!(cpus >= 1);
        assert!(adapted.contains("#SBATCH --array=0-3"), "{adapted}");
        assert!(
            adapted.contains("/tmp/x/other.toml --shard \"${SLURM_ARRAY_TASK_ID}/4\""),
            "{adapted}"
        );
        let changed: Vec<(&str, &str)> = script
            .lines()
            .zip(adapted.lines())
            .filter(|(a, b)| a != b)
            .collect();
        assert_eq!(changed.len(), 3, "job name, array, command: {changed:?}");
    }

    /// A spec's own `name` would send the shards' results elsewhere: it is dropped, and
    /// only at the top level.
    #[test]
    fn the_copied_spec_loses_its_own_name_only() {
        let spec = "name = \"mine\"\nscenarios = [\"a\"]\n[grid]\nname = [1]\n";
        assert_eq!(
            without_own_name(spec),
            "scenarios = [\"a\"]\n[grid]\nname = [1]\n"
        );
    }

    /// The two ports differ, and each can be listened on (on 127.0.0.1 and on every
    /// address) once the picker returns; a port held by another listener is seen as taken.
    #[test]
    fn the_port_picker_gives_two_distinct_free_ports() {
        let (a, b) = free_ports().unwrap();
        println!("picked ports {a} and {b}");
        assert_ne!(a, b);
        for port in [a, b] {
            assert_ne!(port, 0);
            drop(TcpListener::bind((Ipv4Addr::LOCALHOST, port)).unwrap());
            assert!(!port_taken(port), "port {port} is free");
        }
        let held = TcpListener::bind((Ipv4Addr::LOCALHOST, a)).unwrap();
        assert!(port_taken(a), "port {a} is held by `held`");
        drop(held);
    }

    #[test]
    fn scontrol_lines_give_each_task_its_state() {
        let text = "JobId=5 ArrayJobId=4 ArrayTaskId=1 JobName=x JobState=FAILED Reason=NonZeroExitCode ExitCode=1:0\n\
                    JobId=4 ArrayJobId=4 ArrayTaskId=0 JobName=x JobState=COMPLETED Reason=None ExitCode=0:0\n";
        let s = parse_job_states(text);
        assert_eq!(s.len(), 2);
        assert_eq!(
            (s[0].task, s[0].state.as_str(), s[0].exit_code.as_str()),
            (Some(1), "FAILED", "1:0")
        );
        assert_eq!((s[1].task, s[1].state.as_str()), (Some(0), "COMPLETED"));
    }

    /// The failed shards read as before (one block per shard, in shard order), and a
    /// caller finds them by type under the check's context.
    #[test]
    fn failed_shards_are_told_by_type_and_read_as_before() {
        let tmp = std::env::temp_dir().join(format!("slurm-shards-{}", std::process::id()));
        fs::create_dir_all(tmp.join("logs")).unwrap();
        fs::write(
            tmp.join("logs/shard-2.out"),
            "cell 2\nerror: press.force_target_n\n",
        )
        .unwrap();
        let states = parse_job_states(
            "JobId=5 ArrayTaskId=0 JobState=COMPLETED ExitCode=0:0\n\
             JobId=6 ArrayTaskId=2 JobState=FAILED ExitCode=1:0\n",
        );
        let failed = report_shards(&states, &tmp, 3).unwrap_err();
        let _ = fs::remove_dir_all(&tmp);
        assert_eq!(
            failed.to_string(),
            "shard 1 of 3 (array task 1) ended MISSING, exit code :\n\n\
             shard 2 of 3 (array task 2) ended FAILED, exit code 1:0:\ncell 2\nerror: press.force_target_n"
        );
        let e = anyhow::Error::from(failed).context("slurm-check (sweep) failed");
        let found = e.downcast_ref::<ShardsFailed>().expect("under the context");
        let shards: Vec<usize> = found.failed.iter().map(|f| f.shard).collect();
        assert_eq!(shards, [1, 2]);
    }
}
