//! Writing a run's results folder atomically.
//!
//! Files go into a hidden staging folder beside the destination, which replaces the old
//! folder by renames only once everything is written: an interrupted or failed run never
//! leaves a truncated file that looks complete, and never destroys earlier results.

use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};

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

/// A results folder being written.
pub struct Staging {
    staging: PathBuf,
    dest: PathBuf,
}

impl Staging {
    /// Starts writing the folder `dest` (created with its parents at commit).
    pub fn new(dest: &Path) -> Result<Staging> {
        let parent = dest.parent().unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(|e| Error::output(parent, e))?;
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "results".into());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = fs::remove_dir_all(&staging);
        fs::create_dir_all(&staging).map_err(|e| Error::output(&staging, e))?;
        Ok(Staging {
            staging,
            dest: dest.to_path_buf(),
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

    /// Moves the staging folder into place, replacing an older `dest`.
    pub fn commit(self) -> Result<PathBuf> {
        let old = self.staging.with_extension("old");
        if old.exists() {
            // Left by a commit interrupted between its two renames: recover it.
            if self.dest.exists() {
                let _ = fs::remove_dir_all(&old);
            } else {
                let _ = fs::rename(&old, &self.dest);
            }
        }
        if self.dest.exists() {
            fs::rename(&self.dest, &old).map_err(|e| Error::output(&self.dest, e))?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.dest) {
            // Put the earlier results back where they were.
            if old.exists() {
                let _ = fs::rename(&old, &self.dest);
            }
            return Err(Error::output(&self.dest, e));
        }
        let _ = fs::remove_dir_all(&old);
        Ok(self.dest.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        // Not committed: leave no half-written folder behind.
        let _ = fs::remove_dir_all(&self.staging);
    }
}
