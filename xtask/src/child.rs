//! The commands `cargo xtask` runs in the foreground (`bench`, `cargo clippy`, ...), with
//! the signals that would end the xtask passed on to them.
//!
//! A SIGINT, SIGTERM or SIGHUP sent to the xtask alone (`kill PID`, a closed terminal, a
//! job scheduler) would otherwise end it and leave its child running, orphaned. While a
//! child runs, a forwarding thread receives these signals instead (signal-hook) and sends
//! each on to the child (rustix's `kill_process`); the xtask waits for the child and ends
//! as it did. With no child running, the xtask ends as it would have without the thread
//! (each signal's default action); a signal the xtask was started ignoring (`nohup`) stays
//! ignored. The child is reaped under the same lock that the
//! thread holds to signal it, so a signal never reaches a process id that has been
//! handed on to another process.

use std::fmt;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, ExitStatus};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::Duration;

use anyhow::Context;
use rustix::process::{Pid, Signal};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

/// The signals passed on to the child.
const FORWARDED: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// How often the xtask looks whether its child has exited.
const POLL: Duration = Duration::from_millis(20);

/// A child running in the foreground, and the last signal passed on to it.
struct Foreground {
    pid: Pid,
    forwarded: Option<i32>,
}

/// The children running now (one, as the xtask runs them).
static FOREGROUND: Mutex<Vec<Foreground>> = Mutex::new(Vec::new());

fn foreground() -> MutexGuard<'static, Vec<Foreground>> {
    FOREGROUND
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// How a child ended.
#[derive(Debug, Clone, Copy)]
pub struct Ended {
    /// Its exit status.
    pub status: ExitStatus,
    /// The last signal the xtask received and passed on to it, if any.
    pub forwarded: Option<i32>,
}

/// A child that did not succeed, as an error: the xtask exits with [`Failed::exit_code`].
#[derive(Debug)]
pub struct Failed {
    /// What ran, as messages name it (`` `bench run` ``).
    pub what: String,
    /// How it ended.
    pub ended: Ended,
    /// Whether the child reports its own errors (`bench` does): when it exited with an
    /// error code, the xtask adds no line saying only that it failed.
    pub reports_itself: bool,
}

impl Failed {
    /// The child's exit code, or 128 + the signal that ended it (as a shell reports it); a
    /// child that exited 0 after a signal was passed on to it: 128 + that signal.
    pub fn exit_code(&self) -> u8 {
        let Ended { status, forwarded } = self.ended;
        let code = match (status.code(), status.signal(), forwarded) {
            (Some(0), _, Some(sig)) => 128 + sig,
            (Some(code), _, _) => code & 0xff,
            (None, Some(sig), _) => 128 + sig,
            (None, None, _) => 1,
        };
        u8::try_from(code).unwrap_or(1).max(1)
    }

    /// Whether a message of the xtask would only repeat what the child said (it reports
    /// its own errors and exited with an error code).
    pub fn is_silent(&self) -> bool {
        self.reports_itself && self.ended.status.code().is_some_and(|c| c != 0)
    }
}

impl fmt::Display for Failed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Ended { status, forwarded } = self.ended;
        match (status.signal(), forwarded) {
            (Some(sig), Some(got)) if sig == got => write!(
                f,
                "{} stopped by {} (the xtask received it and passed it on)",
                self.what,
                name(sig)
            ),
            (Some(sig), _) => write!(f, "{} was killed by {}", self.what, name(sig)),
            (None, Some(got)) if status.success() => write!(
                f,
                "{} ended ({status}) after the xtask passed on {}; stopping here",
                self.what,
                name(got)
            ),
            _ => write!(f, "{} failed ({status})", self.what),
        }
    }
}

impl std::error::Error for Failed {}

/// A signal's name.
fn name(sig: i32) -> String {
    match sig {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        SIGHUP => "SIGHUP".into(),
        signal_hook::consts::SIGKILL => "SIGKILL".into(),
        signal_hook::consts::SIGSEGV => "SIGSEGV".into(),
        signal_hook::consts::SIGABRT => "SIGABRT".into(),
        _ => format!("signal {sig}"),
    }
}

/// Starts, once per process, the thread that passes the signals on (or, with no child
/// running, ends the xtask as the signal would have).
fn install_forwarder() -> anyhow::Result<()> {
    // The error is kept for every later call, so shared.
    static INSTALLED: OnceLock<Result<(), Arc<std::io::Error>>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            let mut signals = signal_hook::iterator::Signals::new(caught()).map_err(Arc::new)?;
            std::thread::Builder::new()
                .name("signal-forwarder".into())
                .spawn(move || {
                    for sig in signals.forever() {
                        let mut children = foreground();
                        if children.is_empty() {
                            drop(children);
                            // What the signal would have done to the xtask: end it.
                            let _ = signal_hook::low_level::emulate_default_handler(sig);
                            continue;
                        }
                        for child in children.iter_mut() {
                            child.forwarded = Some(sig);
                            let _ = rustix::process::kill_process(child.pid, signal(sig));
                        }
                    }
                })
                .map_err(Arc::new)?;
            Ok(())
        })
        .clone()
        .context("could not install the xtask's signal forwarding")
}

/// The [`FORWARDED`] signals that this process does not ignore. One ignored when the
/// xtask started (`nohup` ignores SIGHUP, a non-interactive shell SIGINT for `&` jobs)
/// stays ignored, by the xtask and by its children as they inherit it: catching it would
/// end a run that its user asked to survive it. Linux's `/proc/self/status` says which
/// (`SigIgn`, a hex mask, bit N-1 for signal N); without it every one is caught.
fn caught() -> Vec<i32> {
    let ignored = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("SigIgn:"))
                .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        })
        .unwrap_or(0);
    FORWARDED
        .into_iter()
        .filter(|&sig| ignored & (1 << (sig - 1)) == 0)
        .collect()
}

/// One of [`FORWARDED`] as rustix names it.
fn signal(sig: i32) -> Signal {
    match sig {
        SIGINT => Signal::INT,
        SIGHUP => Signal::HUP,
        _ => Signal::TERM,
    }
}

/// Runs `cmd` in the foreground (its stdin, stdout and stderr the xtask's), passing on
/// SIGINT, SIGTERM and SIGHUP to it while it runs, and returns how it ended.
pub fn run(cmd: &mut Command, what: &str) -> anyhow::Result<Ended> {
    install_forwarder()?;
    let mut child = {
        // Started under the lock: a signal arriving meanwhile waits for it and then
        // reaches the child.
        let mut children = foreground();
        let child = cmd
            .spawn()
            .with_context(|| format!("could not start {what}"))?;
        children.push(Foreground {
            pid: Pid::from_child(&child),
            forwarded: None,
        });
        child
    };
    let pid = Pid::from_child(&child);
    loop {
        {
            // Reaped under the lock, and forgotten before it is released.
            let mut children = foreground();
            let waited = child.try_wait();
            if !matches!(waited, Ok(None)) {
                let at = children.iter().position(|c| c.pid == pid);
                let forwarded = at.and_then(|i| children.remove(i).forwarded);
                let status = waited.with_context(|| format!("waiting for {what}"))?;
                return Ok(Ended {
                    status: status.expect("not None"),
                    forwarded,
                });
            }
        }
        std::thread::sleep(POLL);
    }
}

/// Runs `cmd` as [`run`] does; a failure, or a signal passed on to it (the xtask stops
/// after it too, whatever the child did), is a [`Failed`] error (`reports_itself`: the
/// child prints its own errors, so an exit with an error code needs no line of ours).
pub fn run_checked(cmd: &mut Command, what: &str, reports_itself: bool) -> anyhow::Result<()> {
    let ended = run(cmd, what)?;
    if ended.status.success() && ended.forwarded.is_none() {
        Ok(())
    } else {
        Err(Failed {
            what: what.to_string(),
            ended,
            reports_itself,
        }
        .into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    use std::time::Instant;

    /// Set in the helper process that [`a_signal_to_the_xtask_stops_its_child`] starts.
    const HELPER: &str = "XTASK_CHILD_TEST_HELPER";

    /// Whether process `pid` is still running (neither gone nor a zombie).
    fn alive(pid: u32) -> bool {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
            let state = s.rsplit(')').next().unwrap_or("").trim_start();
            !state.starts_with('Z') && !state.starts_with('X')
        })
    }

    /// Not a test by itself (it returns at once unless [`HELPER`] is set): in the helper
    /// process, runs `sleep 30` through [`run_checked`], prints the sleep's pid, and exits
    /// as the xtask's `main` would.
    #[test]
    #[ignore = "a helper process of a_signal_to_the_xtask_stops_its_child"]
    fn helper_runs_sleep_in_the_foreground() {
        if std::env::var_os(HELPER).is_none() {
            return;
        }
        let mut cmd = Command::new("sleep");
        cmd.arg("30");
        // The pid is printed by a thread once the child shows up in the foreground list.
        std::thread::spawn(|| loop {
            if let Some(c) = foreground().first() {
                println!("\nchild-pid={}", c.pid.as_raw_nonzero());
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        });
        let code = match run_checked(&mut cmd, "`sleep 30`", true) {
            Ok(()) => 0,
            Err(e) => {
                let f = e.downcast_ref::<Failed>().unwrap();
                eprintln!("error: {e:#}");
                f.exit_code()
            }
        };
        std::process::exit(i32::from(code));
    }

    /// The helper process (this test binary again, in its helper test) started under
    /// `wrapper` (a command that execs the rest, or none), and the pid of its `sleep`.
    fn start_helper(wrapper: &[&str]) -> (std::process::Child, u32) {
        let exe = std::env::current_exe().unwrap();
        let mut cmd = match wrapper.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        let mut helper = cmd
            .args([
                "--exact",
                "child::tests::helper_runs_sleep_in_the_foreground",
                "--ignored",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(HELPER, "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = BufReader::new(helper.stdout.take().unwrap()).lines();
        let sleep: u32 = lines
            .by_ref()
            .map_while(Result::ok)
            .find_map(|l| {
                l.split_once("child-pid=")
                    .map(|(_, p)| p.trim().parse().unwrap())
            })
            .expect("the helper names its child");
        assert!(alive(sleep), "sleep {sleep} runs");
        (helper, sleep)
    }

    /// Sends `sig` to the helper, waits for it, and returns its status, what it said, and
    /// whether its `sleep` outlived it (then ended here, by its pid).
    fn stop_helper(
        mut helper: std::process::Child,
        sleep: u32,
        sig: Signal,
    ) -> (ExitStatus, String, bool) {
        rustix::process::kill_process(Pid::from_child(&helper), sig).unwrap();
        let status = helper.wait().unwrap();
        let mut said = String::new();
        std::io::Read::read_to_string(&mut helper.stderr.take().unwrap(), &mut said).unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while alive(sleep) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let orphaned = alive(sleep);
        if orphaned {
            // The test's own grandchild: end it by its pid before failing.
            let _ = Command::new("kill").arg(sleep.to_string()).status();
        }
        println!("helper: {status}; said: {}", said.trim());
        (status, said, orphaned)
    }

    /// SIGTERM to a process running a child through [`run`] stops the child too: the
    /// helper exits 128 + 15, says why, and the child is gone.
    #[test]
    fn a_signal_to_the_xtask_stops_its_child() {
        let (helper, sleep) = start_helper(&[]);
        let (status, said, orphaned) = stop_helper(helper, sleep, Signal::TERM);
        assert!(!orphaned, "sleep {sleep} outlived the helper");
        assert_eq!(status.code(), Some(128 + SIGTERM), "{status}; {said}");
        assert!(
            said.contains("`sleep 30` stopped by SIGTERM (the xtask received it and passed it on)"),
            "{said}"
        );
    }

    /// Under `nohup` (SIGHUP ignored from the start) a SIGHUP is not passed on: the helper
    /// and its child keep running; a SIGTERM then stops both.
    #[test]
    fn a_signal_ignored_from_the_start_stays_ignored() {
        let (helper, sleep) = start_helper(&["nohup"]);
        rustix::process::kill_process(Pid::from_child(&helper), Signal::HUP).unwrap();
        std::thread::sleep(Duration::from_millis(200));
        let both = alive(helper.id()) && alive(sleep);
        let (status, said, orphaned) = stop_helper(helper, sleep, Signal::TERM);
        assert!(both, "a SIGHUP under nohup ended the helper or its child");
        assert!(!orphaned, "sleep {sleep} outlived the helper");
        assert_eq!(status.code(), Some(128 + SIGTERM), "{status}; {said}");
    }

    /// A child's exit code is the xtask's, and its own error (it reports itself) gets no
    /// second line.
    #[test]
    fn a_failing_child_gives_its_exit_code() {
        let err = run_checked(Command::new("sh").args(["-c", "exit 3"]), "`sh`", true).unwrap_err();
        let f = err.downcast_ref::<Failed>().unwrap();
        assert_eq!(f.exit_code(), 3);
        assert!(f.is_silent());
        assert_eq!(f.to_string(), "`sh` failed (exit status: 3)");
        let err =
            run_checked(Command::new("sh").args(["-c", "exit 3"]), "`sh`", false).unwrap_err();
        assert!(!err.downcast_ref::<Failed>().unwrap().is_silent());
        run_checked(&mut Command::new("true"), "`true`", true).unwrap();
    }

    /// A child that exits 0 when a signal is passed on to it still stops the xtask, with
    /// 128 + the signal.
    #[test]
    fn a_child_that_ends_well_after_a_signal_still_stops_the_xtask() {
        let f = Failed {
            what: "`sh`".into(),
            ended: Ended {
                status: ExitStatus::from_raw(0),
                forwarded: Some(SIGINT),
            },
            reports_itself: true,
        };
        assert_eq!(f.exit_code(), 128 + 2);
        assert!(!f.is_silent());
        assert_eq!(
            f.to_string(),
            "`sh` ended (exit status: 0) after the xtask passed on SIGINT; stopping here"
        );
    }

    /// A child killed by a signal the xtask did not pass on: 128 + the signal, and a line
    /// naming it.
    #[test]
    fn a_child_killed_by_a_signal_is_named() {
        let err = run_checked(
            Command::new("sh").args(["-c", "kill -KILL $$"]),
            "`sh`",
            true,
        )
        .unwrap_err();
        let f = err.downcast_ref::<Failed>().unwrap();
        assert_eq!(f.exit_code(), 128 + 9);
        assert!(!f.is_silent());
        assert_eq!(f.to_string(), "`sh` was killed by SIGKILL");
    }
}
