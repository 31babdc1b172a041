//! Output folders that cannot destroy what a user wrote, and one writer per folder.
//!
//! - Every folder this project writes carries a marker, [`MARKER`] (`run.json`, naming
//!   [`PROJECT`] and what wrote it). Only a marked folder (or one an earlier build wrote,
//!   [`is_legacy_results`]), an empty one, or a new one is ever replaced or written into; any other existing folder is refused before any
//!   simulation runs, naming the path, unless the user passes `--force`. The working
//!   folder, a folder above it, the project itself or above it, and a file system root are
//!   refused even with `--force`: replacing them is never what was meant.
//! - A writer holds an exclusive advisory lock ([`std::fs::File::try_lock`], an `flock` on
//!   Linux, released by the kernel when the process ends however it ends) on the folder's
//!   lock file; a second writer is refused at once, naming the holder's pid. The holder
//!   removes the lock file when it is done (one left by a killed process is reused).
//! - Staging folders (`.NAME.partial-PID`) are registered while they exist, so that a
//!   SIGINT, SIGTERM or SIGHUP removes them before the process exits
//!   ([`install_signal_cleanup`]); ones left by a process killed with SIGKILL are removed
//!   by the next writer of the same folder, which holds the lock and so knows that no one
//!   else writes them.

use std::fs::{self, File};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, Weak};

use crate::error::{Error, Result};

/// The marker file of a folder this project wrote.
pub const MARKER: &str = "run.json";
/// The name the marker carries.
pub const PROJECT: &str = "force-adaptive-wiping-bench";
/// The lock file inside a folder that is written in place (a sweep's, a report's).
pub const LOCK: &str = ".lock";

/// What may be done to an existing destination.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replace {
    /// Only a folder carrying the marker, or an empty one (the default).
    IfMarked,
    /// Any folder, marked or not (`--force`); never the working folder, a folder above it
    /// or a root.
    Any,
}

impl Replace {
    /// `--force` given or not.
    pub fn forced(force: bool) -> Replace {
        if force {
            Replace::Any
        } else {
            Replace::IfMarked
        }
    }
}

/// The marker's text: the project, what wrote the folder, and the command line.
pub fn marker_text(kind: &str) -> String {
    marker_text_with(kind, serde_json::Map::new())
}

/// [`marker_text`] with more fields (a run's record: the build, MuJoCo's version, the
/// seeds).
pub fn marker_text_with(kind: &str, extra: serde_json::Map<String, serde_json::Value>) -> String {
    let args: Vec<String> = std::env::args().collect();
    let mut value = serde_json::json!({
        "tool": PROJECT,
        "kind": kind,
        "version": env!("CARGO_PKG_VERSION"),
        "pid": std::process::id(),
        "command": args,
    });
    if let Some(map) = value.as_object_mut() {
        map.extend(extra);
    }
    format!("{value:#}\n")
}

/// Writes the marker into `dir`.
pub fn write_marker(dir: &Path, kind: &str) -> Result<()> {
    write_marker_with(dir, kind, serde_json::Map::new())
}

/// Writes the marker with more fields into `dir`.
pub fn write_marker_with(
    dir: &Path,
    kind: &str,
    extra: serde_json::Map<String, serde_json::Value>,
) -> Result<()> {
    let f = dir.join(MARKER);
    fs::write(&f, marker_text_with(kind, extra)).map_err(|e| Error::output(&f, e))
}

/// Whether `dir` carries this project's marker.
pub fn is_marked(dir: &Path) -> bool {
    let Ok(text) = fs::read_to_string(dir.join(MARKER)) else {
        return false;
    };
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("tool").and_then(|t| t.as_str()).map(|t| t == PROJECT))
        .unwrap_or(false)
}

/// Whether `dir` holds results an earlier build of this benchmark wrote, before folders
/// carried the marker: a `summary.csv` whose header is a run's (`scenario,force_target,`),
/// a sweep's (`cell_index,cell,scenario,`) or the report's (`method,case,scenario,`). No
/// folder of a user's starts so.
pub fn is_legacy_results(dir: &Path) -> bool {
    let Ok(file) = File::open(dir.join("summary.csv")) else {
        return false;
    };
    let mut head = [0u8; 64];
    let n = (&file).read(&mut head).unwrap_or(0);
    let head = String::from_utf8_lossy(&head[..n]);
    [
        "scenario,force_target,",
        "cell_index,cell,scenario,",
        "method,case,scenario,",
    ]
    .iter()
    .any(|h| head.starts_with(h))
}

/// `path` made absolute, with symbolic links and `..` resolved as far as it exists.
pub fn resolve(path: &Path) -> Result<PathBuf> {
    let abs = std::path::absolute(path).map_err(|e| Error::output(path, e))?;
    // The longest existing ancestor is canonicalized; the rest is appended as written.
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    let mut head = abs.as_path();
    loop {
        match fs::symlink_metadata(head) {
            Ok(_) => break,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(Error::output(head, e)),
        }
        match (head.parent(), head.file_name()) {
            (Some(p), Some(n)) => {
                rest.push(n.to_owned());
                head = p;
            }
            _ => break,
        }
    }
    let mut out = fs::canonicalize(head).map_err(|e| Error::output(head, e))?;
    for part in rest.iter().rev() {
        if part == ".." || part == "." {
            return Err(Error::refused(
                path,
                "`.` or `..` after a folder that does not exist; write the path without them",
            ));
        }
        out.push(part);
    }
    Ok(out)
}

/// Refuses `dest` (already [`resolve`]d) when it is a root, the working folder, a folder
/// above it, or the project or a folder above it: whatever `--force` says.
fn refuse_never_replaceable(dest: &Path) -> Result<()> {
    if dest.parent().is_none() {
        return Err(Error::refused(
            dest,
            "a file system root is never a results folder",
        ));
    }
    if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize) {
        if cwd.starts_with(dest) {
            let what = if cwd == dest {
                "the working folder"
            } else {
                "a folder above the working folder"
            };
            return Err(Error::refused(
                dest,
                format!("{what} is never a results folder; name a folder inside it"),
            ));
        }
    }
    let home = std::env::var_os("HOME").and_then(|h| fs::canonicalize(h).ok());
    if home.as_deref() == Some(dest) {
        return Err(Error::refused(
            dest,
            "the home folder is never a results folder",
        ));
    }
    if let Ok(root) = fs::canonicalize(scenario::project_root()) {
        if root.starts_with(dest) {
            return Err(Error::refused(
                dest,
                "the project folder (or a folder above it) is never a results folder; \
                 name one under results/",
            ));
        }
        // The project's own folders (scenarios/, crates/, results/ itself, the committed
        // baseline): inside the project, a results folder goes under results/.
        let results = root.join("results");
        let inside = dest.starts_with(&root);
        let own = inside
            && (!dest.starts_with(&results)
                || dest == results
                || dest.starts_with(results.join("baseline")));
        if own {
            return Err(Error::refused(
                dest,
                "a folder of the project itself is never a results folder; name one under results/",
            ));
        }
    }
    Ok(())
}

/// The kind a marked folder's marker names (`run`, `sweep`, `report`, ...).
pub fn marked_kind(dir: &Path) -> Option<String> {
    let text = fs::read_to_string(dir.join(MARKER)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("kind")?.as_str().map(str::to_string)
}

/// Whether `dest` may be written by a writer of `kind`: a new path, an empty folder, a
/// folder marked by a writer of the same kind (or legacy results), or (with
/// [`Replace::Any`]) any folder but those `refuse_never_replaceable` names. Checked
/// before anything runs; `dest` must be [`resolve`]d.
pub fn check_destination_for(dest: &Path, replace: Replace, kind: &str) -> Result<()> {
    check_destination(dest, replace)?;
    if replace == Replace::IfMarked {
        if let Some(other) = marked_kind(dest).filter(|k| k != kind) {
            return Err(Error::refused(
                dest,
                format!(
                    "holds a {other}'s results (its run.json), not a {kind}'s; name another \
                     folder, or pass --force to replace it"
                ),
            ));
        }
    }
    Ok(())
}

/// Whether `dest` may be written: a new path, an empty folder, a marked folder, or (with
/// [`Replace::Any`]) any folder but those `refuse_never_replaceable` names. Checked
/// before anything runs; `dest` must be [`resolve`]d.
pub fn check_destination(dest: &Path, replace: Replace) -> Result<()> {
    refuse_never_replaceable(dest)?;
    let meta = match fs::symlink_metadata(dest) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::output(dest, e)),
    };
    if !meta.is_dir() {
        return Err(Error::refused(
            dest,
            "exists and is not a folder; name a folder, or remove the file yourself",
        ));
    }
    if replace == Replace::Any || is_marked(dest) || is_legacy_results(dest) {
        return Ok(());
    }
    let mut entries = fs::read_dir(dest).map_err(|e| Error::output(dest, e))?;
    if entries.next().is_none() {
        return Ok(());
    }
    Err(Error::refused(
        dest,
        format!(
            "exists, is not empty and was not written by this benchmark (it has no {MARKER}); \
             name another folder, or pass --force to replace it"
        ),
    ))
}

/// An exclusive lock on a lock file, held until dropped (or the process ends). Clones
/// share the one lock: a process asking again for a lock it holds gets it. The last clone
/// dropped removes the lock file (while still holding the lock), so no lock files pile up.
#[derive(Debug, Clone)]
pub struct FolderLock {
    _held: Vec<Arc<Held>>,
}

/// How a lock is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// By one writer alone (a run, a sweep, a report).
    Exclusive,
    /// Beside other holders of the same kind (the shards of one sweep, which write
    /// different cells and summary files), never beside an exclusive holder.
    Shared,
}

/// A locked lock file; an exclusive one is removed when dropped.
#[derive(Debug)]
struct Held {
    file: File,
    path: PathBuf,
    access: Access,
}

impl Drop for Held {
    fn drop(&mut self) {
        // Removed before the lock is released (when `file` closes): a writer that opened
        // the old file meanwhile finds, once it holds the lock, that the path no longer
        // names its file, and tries again (see `lock`). A shared lock file stays: other
        // holders may still hold it.
        if self.access == Access::Exclusive {
            let _ = fs::remove_file(&self.path);
        }
        let _ = self.file.unlock();
    }
}

/// The locks this process holds, so that asking again is not refused by our own lock.
static HELD: Mutex<Vec<(PathBuf, Weak<Held>)>> = Mutex::new(Vec::new());

/// Whether `file` is still the file at `path` (a lock file removed and created anew by
/// another writer between our open and our lock is not).
fn still_at(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Takes the exclusive lock on `lock_file` (created if absent, the holder's pid written
/// in it), or says who holds it. `folder` is what the lock protects, for the message.
pub fn lock(lock_file: &Path, folder: &Path) -> Result<FolderLock> {
    lock_with(lock_file, folder, Access::Exclusive)
}

/// As [`lock`], with the given access (a shared holder does not write its pid).
pub fn lock_with(lock_file: &Path, folder: &Path, access: Access) -> Result<FolderLock> {
    let mut held = HELD
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    held.retain(|(_, w)| w.strong_count() > 0);
    if let Some(h) = held
        .iter()
        .find(|(p, _)| p == lock_file)
        .and_then(|(_, w)| w.upgrade())
    {
        // Held already: enough for a shared request, or when held exclusively.
        if access == Access::Shared || h.access == Access::Exclusive {
            return Ok(FolderLock { _held: vec![h] });
        }
        return Err(Error::Locked {
            folder: folder.to_path_buf(),
            lock_file: lock_file.to_path_buf(),
            holder: Some(std::process::id()),
        });
    }
    for _ in 0..100 {
        let mut file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(lock_file)
            .map_err(|e| Error::output(lock_file, e))?;
        let locked = match access {
            Access::Exclusive => file.try_lock(),
            Access::Shared => file.try_lock_shared(),
        };
        match locked {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut text = String::new();
                let _ = file.read_to_string(&mut text);
                let holder = text.trim().parse::<u32>().ok();
                return Err(Error::Locked {
                    folder: folder.to_path_buf(),
                    lock_file: lock_file.to_path_buf(),
                    holder,
                });
            }
            Err(fs::TryLockError::Error(e)) => return Err(Error::output(lock_file, e)),
        }
        if !still_at(&file, lock_file) {
            // Its holder removed it as we opened it: lock the file that is there now.
            continue;
        }
        if access == Access::Exclusive {
            let pid = std::process::id().to_string();
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| file.write_all(pid.as_bytes()))
                .map_err(|e| Error::output(lock_file, e))?;
        }
        let h = Arc::new(Held {
            file,
            path: lock_file.to_path_buf(),
            access,
        });
        held.push((lock_file.to_path_buf(), Arc::downgrade(&h)));
        return Ok(FolderLock { _held: vec![h] });
    }
    Err(Error::output(
        lock_file,
        "the lock file keeps being replaced by other writers; try again",
    ))
}

/// Claims the folder `dir`, written in place (a sweep's, a report's): checks it may be
/// written ([`check_destination`]), creates it, takes its lock ([`LOCK`] inside it),
/// writes the marker when absent, and removes the temporary files an interrupted writer
/// left (`.NAME.tmp-PID`, `.NAME.partial-PID`), which no one else can be writing.
pub fn claim(dir: &Path, kind: &str, replace: Replace) -> Result<(PathBuf, FolderLock)> {
    let dir = prepare(dir, kind, replace)?;
    let guard = lock(&dir.join(LOCK), &dir)?;
    write_marker_once(&dir, kind)?;
    remove_leftovers(&dir, "")?;
    Ok((dir, guard))
}

/// Claims the folder `dir` for one shard of a sweep (`label`, e.g. `shard-0-of-4`): a
/// shared lock on [`LOCK`], which the other shards hold too and which keeps out an
/// exclusive writer, and an exclusive one on `.lock-LABEL`, which keeps out the same shard
/// run twice. Removes only what an interrupted run of this shard left (`leftover_of`).
pub fn claim_shard(
    dir: &Path,
    kind: &str,
    replace: Replace,
    label: &str,
) -> Result<(PathBuf, FolderLock)> {
    let dir = prepare(dir, kind, replace)?;
    let shared = lock_with(&dir.join(LOCK), &dir, Access::Shared)?;
    let own = lock(&dir.join(format!("{LOCK}-{label}")), &dir)?;
    write_marker_once(&dir, kind)?;
    let guard = FolderLock {
        _held: shared._held.into_iter().chain(own._held).collect(),
    };
    Ok((dir, guard))
}

/// Checks and creates a folder written in place.
fn prepare(dir: &Path, kind: &str, replace: Replace) -> Result<PathBuf> {
    let dir = resolve(dir)?;
    check_destination_for(&dir, replace, kind)?;
    fs::create_dir_all(&dir).map_err(|e| Error::output(&dir, e))?;
    Ok(dir)
}

/// Writes the marker unless present, through a temporary file and a rename, so a writer
/// beside this one (another shard) never reads half of it.
fn write_marker_once(dir: &Path, kind: &str) -> Result<()> {
    if is_marked(dir) {
        return Ok(());
    }
    let file = dir.join(MARKER);
    super::write_atomic(&file, marker_text(kind).as_bytes()).map_err(|e| Error::output(&file, e))
}

/// The pid of a staging name `.{name}.partial-PID` or `.{name}.partial-PID.old`, or of a
/// temporary file `.{name}.tmp-PID` (any `name` when `name` is empty).
fn leftover_pid(file_name: &str, name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?;
    let tail = if name.is_empty() {
        rest.rsplit_once(".partial-")
            .or_else(|| rest.rsplit_once(".tmp-"))?
            .1
    } else {
        let r = rest.strip_prefix(name)?;
        r.strip_prefix(".partial-")
            .or_else(|| r.strip_prefix(".tmp-"))?
    };
    tail.strip_suffix(".old").unwrap_or(tail).parse().ok()
}

/// Removes, from the folder `parent`, what interrupted writers of `name` (of anything
/// when `name` is empty) left: staging folders and temporary files of processes that are
/// gone (a live one's may be in use: a shard of another split of the same sweep). An entry
/// that cannot be removed is an error naming it.
pub fn remove_leftovers(parent: &Path, name: &str) -> Result<()> {
    let me = std::process::id();
    let Ok(entries) = fs::read_dir(parent) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let file_name = e.file_name();
        let Some(pid) = leftover_pid(&file_name.to_string_lossy(), name) else {
            continue;
        };
        if pid == me || process_alive(pid) {
            continue;
        }
        let path = e.path();
        let removed = if path.is_dir() {
            fs::remove_dir_all(&path)
        } else {
            fs::remove_file(&path)
        };
        removed.map_err(|err| {
            Error::output(
                &path,
                format!("left by an interrupted run (pid {pid}) and cannot be removed: {err}"),
            )
        })?;
    }
    Ok(())
}

/// Whether process `pid` is running (Linux: `/proc/PID/status` exists and is not a zombie's).
/// Without `/proc` every process counts as gone: the caller's lock is then the guard.
fn process_alive(pid: u32) -> bool {
    match fs::read_to_string(format!("/proc/{pid}/status")) {
        Ok(s) => !s
            .lines()
            .any(|l| l.starts_with("State:") && l.contains('Z')),
        Err(_) => false,
    }
}

/// The staging folders that exist now, removed on a signal.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Records a staging folder, to be removed if a signal ends the process.
pub fn register_staging(dir: &Path) {
    STAGING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .push(dir.to_path_buf());
}

/// Forgets a staging folder (renamed into place, or removed).
pub fn unregister_staging(dir: &Path) {
    STAGING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .retain(|d| d != dir);
}

/// Whether signal `sig` was ignored when this process started (`nohup` ignores SIGHUP, a
/// non-interactive shell SIGINT for `&` jobs): Linux's `/proc/self/status` says so
/// (`SigIgn`, a hex mask, bit N-1 for signal N); elsewhere none is taken as ignored.
fn ignored_at_start(sig: i32) -> bool {
    let mask = fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("SigIgn:"))
                .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        })
        .unwrap_or(0);
    mask & (1 << (sig - 1)) != 0
}

/// On SIGINT, SIGTERM or SIGHUP: removes every registered staging folder and the lock
/// files this process holds, and exits with status 128 + the signal's number (130 for
/// Ctrl-C), so an interrupted run leaves nothing half-written behind (the locks themselves
/// go with the process). A signal ignored when the process started stays ignored, so a run
/// under `nohup` survives a hang-up. Call once, from `main`.
pub fn install_signal_cleanup() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let caught: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
        .into_iter()
        .filter(|&s| !ignored_at_start(s))
        .collect();
    let mut signals = signal_hook::iterator::Signals::new(&caught)?;
    std::thread::Builder::new()
        .name("clean-up-on-signal".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let dirs = std::mem::take(&mut *STAGING.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
                let removed = dirs.iter().filter(|d| fs::remove_dir_all(d).is_ok()).count();
                // The locks go with the process; their files are removed as a normal end does.
                // Only exclusive ones: a shared one (a sweep's shards) may be held by others.
                for (_, held) in HELD.lock().unwrap_or_else(std::sync::PoisonError::into_inner).iter() {
                    if let Some(h) = held.upgrade().filter(|h| h.access == Access::Exclusive) {
                        let _ = fs::remove_file(&h.path);
                    }
                }
                eprintln!(
                    "interrupted: removed {removed} unfinished results folder(s); finished results are kept"
                );
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftover_names_are_recognised_for_their_folder_only() {
        assert_eq!(leftover_pid(".wipe.partial-12", "wipe"), Some(12));
        assert_eq!(leftover_pid(".wipe.partial-12.old", "wipe"), Some(12));
        assert_eq!(leftover_pid(".wipe.partial-12", "wip"), None);
        assert_eq!(leftover_pid(".wipe.x.partial-12", "wipe"), None);
        assert_eq!(leftover_pid(".summary.csv.tmp-7", ""), Some(7));
        assert_eq!(leftover_pid("wipe.partial-12", "wipe"), None);
        assert_eq!(leftover_pid(".wipe.partial-x", "wipe"), None);
    }
}
