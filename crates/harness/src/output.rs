//! Writing a run's results folder atomically.
//!
//! Files go into a hidden staging folder beside the destination, which replaces the old
//! folder by renames only once everything is written: an interrupted or failed run never
//! leaves a truncated file that looks complete, and never destroys earlier results.

use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};

pub mod folder;

/// Writes `bytes` to `path` atomically: a hidden temporary file beside it (parents
/// created), renamed into place, so `path` is either the old file or the complete new one
/// and a reader beside this process (another shard) never reads half of it. The one
/// atomic write of every file the harness and the studies write outside a staging folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    fs::create_dir_all(parent)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    fs::write(&tmp, bytes)?;
    fs::rename(&tmp, path).inspect_err(|_| {
        let _ = fs::remove_file(&tmp);
    })
}

/// Writes `rows` as CSV with a header into `path`.
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(|e| Error::output(path, e))?;
    for r in rows {
        w.serialize(r).map_err(|e| Error::output(path, e))?;
    }
    w.flush().map_err(|e| Error::output(path, e))
}

/// The process's peak resident memory so far (KiB: `VmHWM` of `/proc/self/status`);
/// `None` where the kernel does not say (not Linux).
pub fn peak_memory_kib() -> Option<u64> {
    let status = fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// A CSV file written row by row as a run goes, through an 8 KiB buffer, so it never
/// waits in memory. The first write error is kept and stops the writing;
/// [`finish`](CsvStream::finish) returns it.
pub struct CsvStream {
    path: PathBuf,
    writer: csv::Writer<fs::File>,
    error: Option<Error>,
}

impl CsvStream {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<CsvStream> {
        Ok(CsvStream {
            path: path.to_path_buf(),
            writer: csv::Writer::from_path(path).map_err(|e| Error::output(path, e))?,
            error: None,
        })
    }

    /// Writes with `f` unless an earlier write failed; keeps `f`'s error.
    pub fn write(&mut self, f: impl FnOnce(&mut csv::Writer<fs::File>) -> csv::Result<()>) {
        if self.error.is_none() {
            if let Err(e) = f(&mut self.writer) {
                self.error = Some(Error::output(&self.path, e));
            }
        }
    }

    /// Flushes the file; the first error met while writing, if any.
    pub fn finish(mut self) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.writer
            .flush()
            .map_err(|e| Error::output(&self.path, e))
    }
}

/// A run's ticks as `timeseries.csv`: the header, then one row per tick.
pub struct TickCsv(CsvStream);

impl TickCsv {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<TickCsv> {
        CsvStream::create(path).map(TickCsv)
    }

    /// Flushes the file; the first error met while writing, if any.
    pub fn finish(self) -> Result<()> {
        self.0.finish()
    }
}

impl crate::record::RecordSink for TickCsv {
    fn record(&mut self, r: &crate::record::TickRecord) {
        self.0.write(|w| w.serialize(r));
    }
}

/// A results folder being written: a staging folder beside the destination, renamed
/// into place by [`commit`](Staging::commit). The destination is checked before anything
/// runs ([`folder::check_destination`]) and, unless the caller holds the folder it lies in,
/// locked (`.NAME.lock` beside it) for as long as the staging lives.
pub struct Staging {
    staging: PathBuf,
    dest: PathBuf,
    _lock: Option<Vec<folder::FolderLock>>,
}

/// Who else may write a destination.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Writers {
    /// Anyone: take the destination's own lock (`.NAME.lock` beside it).
    Anyone,
    /// No one: the caller holds the lock of the folder the destination lies in (a sweep
    /// writing its cells).
    CallerHoldsParent,
}

impl Staging {
    /// Starts writing the folder `dest` (created with its parents at commit); refuses a
    /// destination `replace` does not allow, or one another process is writing. Recovers
    /// earlier results a commit interrupted between its two renames left aside, and removes
    /// what interrupted runs left.
    pub fn new(dest: &Path, replace: folder::Replace, writers: Writers) -> Result<Staging> {
        let dest = folder::resolve(dest)?;
        folder::check_destination_for(&dest, replace, "run")?;
        let parent = dest.parent().expect("a checked destination is not a root");
        fs::create_dir_all(parent).map_err(|e| Error::output(parent, e))?;
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .expect("a resolved path ends in a name");
        let lock = match writers {
            Writers::Anyone => {
                let beside = folder::lock(&parent.join(format!(".{name}.lock")), &dest)?;
                // A folder written in place (a sweep's, with `--force`) is also kept from
                // being replaced while its own writer runs.
                let inside = folder::LOCK;
                match dest.join(inside).is_file() {
                    true => Some(vec![beside, folder::lock(&dest.join(inside), &dest)?]),
                    false => Some(vec![beside]),
                }
            }
            Writers::CallerHoldsParent => None,
        };
        recover_set_aside(parent, &name, &dest)?;
        folder::remove_leftovers(parent, &name)?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = fs::remove_dir_all(&staging);
        fs::create_dir_all(&staging).map_err(|e| Error::output(&staging, e))?;
        folder::register_staging(&staging);
        Ok(Staging {
            staging,
            dest,
            _lock: lock,
        })
    }

    /// The staging folder itself.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Path of a file inside the staging folder.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Marks the staging folder as this project's ([`folder::MARKER`]), then moves it into
    /// place, replacing an older `dest`.
    pub fn commit(self, kind: &str) -> Result<PathBuf> {
        self.commit_with(kind, serde_json::Map::new(), false)
            .map(|(dest, _)| dest)
    }

    /// As [`Staging::commit`], the marker holding `extra` too; with `keep_previous`, the
    /// replaced folder is kept as `NAME.prev` beside it (one generation: an older
    /// `NAME.prev` this project wrote is removed), and its path returned.
    pub fn commit_with(
        self,
        kind: &str,
        extra: serde_json::Map<String, serde_json::Value>,
        keep_previous: bool,
    ) -> Result<(PathBuf, Option<PathBuf>)> {
        folder::write_marker_with(&self.staging, kind, extra)?;
        let old = self.staging.with_file_name(format!(
            "{}.old",
            self.staging
                .file_name()
                .expect("a staging folder has a name")
                .to_string_lossy()
        ));
        if self.dest.exists() {
            fs::rename(&self.dest, &old).map_err(|e| {
                Error::output(
                    &self.dest,
                    format!("could not move the earlier results aside: {e}"),
                )
            })?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.dest) {
            // Put the earlier results back where they were.
            if old.exists() {
                let _ = fs::rename(&old, &self.dest);
            }
            return Err(Error::output(&self.dest, e));
        }
        folder::unregister_staging(&self.staging);
        let kept = if keep_previous && old.exists() {
            keep_as_previous(&old, &self.dest)
        } else {
            None
        };
        if old.exists() {
            if let Err(e) = fs::remove_dir_all(&old) {
                eprintln!(
                    "warning: the new results are in {}, but the earlier ones at {} could not be \
                     removed: {e}",
                    self.dest.display(),
                    old.display()
                );
            }
        }
        Ok((self.dest.clone(), kept))
    }
}

/// `dest`'s previous generation: `NAME.prev` beside it.
pub fn previous_of(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dest.with_file_name(format!("{name}.prev"))
}

/// Moves the replaced results `old` to `NAME.prev`; `None` (with a warning) where a
/// `NAME.prev` this project did not write is in the way or the move fails.
fn keep_as_previous(old: &Path, dest: &Path) -> Option<PathBuf> {
    let prev = previous_of(dest);
    if prev.exists() {
        if !(folder::is_marked(&prev) || folder::is_legacy_results(&prev)) {
            eprintln!(
                "warning: {} is not this benchmark's, so the replaced results were not kept",
                prev.display()
            );
            return None;
        }
        if let Err(e) = fs::remove_dir_all(&prev) {
            eprintln!("warning: {} could not be replaced: {e}", prev.display());
            return None;
        }
    }
    match fs::rename(old, &prev) {
        Ok(()) => Some(prev),
        Err(e) => {
            eprintln!(
                "warning: the replaced results could not be kept as {}: {e}",
                prev.display()
            );
            None
        }
    }
}

/// Puts back earlier results of `dest` that an interrupted commit left aside
/// (`.NAME.partial-PID.old`, or `.NAME.old` of older builds) when `dest` is gone.
fn recover_set_aside(parent: &Path, name: &str, dest: &Path) -> Result<()> {
    let ours = |p: &Path| folder::is_marked(p) || folder::is_legacy_results(p);
    let legacy = parent.join(format!(".{name}.old"));
    if dest.exists() {
        if legacy.is_dir() && ours(&legacy) {
            fs::remove_dir_all(&legacy).map_err(|e| {
                Error::output(
                    &legacy,
                    format!("left by an interrupted run and cannot be removed: {e}"),
                )
            })?;
        }
        return Ok(());
    }
    let prefix = format!(".{name}.partial-");
    let candidates = fs::read_dir(parent)
        .map_err(|e| Error::output(parent, e))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().map(|n| n.to_string_lossy().into_owned());
            n.is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".old"))
        })
        .chain(std::iter::once(legacy).filter(|p| p.is_dir()))
        .filter(|p| ours(p));
    if let Some(old) = candidates.into_iter().next() {
        fs::rename(&old, dest).map_err(|e| {
            Error::output(
                &old,
                format!("earlier results set aside here could not be put back: {e}"),
            )
        })?;
    }
    Ok(())
}

impl Drop for Staging {
    fn drop(&mut self) {
        // Not committed: leave no half-written folder behind.
        let _ = fs::remove_dir_all(&self.staging);
        folder::unregister_staging(&self.staging);
    }
}
