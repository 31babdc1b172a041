//! The one skeleton every study runs on: claim its results folder (locked while it runs),
//! run its sweeps in folders under it, write its artefacts there. A study is its own logic
//! only ([`Study::conduct`]): which plans, in which folders, and what it makes of their
//! tables; [`conduct`] does the rest the same way for the report, the gate and its
//! sensitivity probe, the gain comparison, robustness, convergence and the tuner.

use std::path::{Path, PathBuf};

use harness::output::folder::{self, Replace};

use crate::sweep::{self, Options, Plan, Shard, StudyError};

/// How a study is run: what the command line says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct How {
    /// Which existing results folder may be claimed (`--force`: one this project did not
    /// write).
    pub replace: Replace,
    /// Run only this slice of the cells (`--shard I/N`): the study's folder is shared with
    /// the other shards, and the unsharded run writes the files.
    pub shard: Option<Shard>,
    /// Redo finished cells.
    pub force: bool,
    /// Worker threads (default: all cores).
    pub jobs: Option<usize>,
    /// Show a progress bar on stderr (when it is a terminal).
    pub progress: bool,
    /// Whether each cell keeps its full records ([`crate::sweep::Options::timeseries`]).
    pub timeseries: bool,
    /// Cells (by id) that keep them all the same.
    pub keep_records: Vec<String>,
}

impl How {
    /// `--force` as one switch (claim any folder, redo every cell), progress shown, every
    /// cell's time series written, all cores.
    pub fn forced(force: bool, jobs: Option<usize>) -> How {
        How {
            replace: Replace::forced(force),
            shard: None,
            force,
            jobs,
            progress: true,
            timeseries: true,
            keep_records: Vec::new(),
        }
    }
}

/// A study: its plans, run through [`Sweeps`], and the artefacts it writes.
pub trait Study {
    /// What the study gives back (its tables, its Markdown, the files it wrote).
    type Outcome;
    /// Its folder's kind, as the folder's marker records it (`report`, `regress`, ...).
    const KIND: &'static str;
    /// Plans and runs its sweeps through `sweeps` (each in a folder under `out`), then
    /// writes its artefacts into `out`.
    fn conduct(&self, out: &Path, sweeps: &mut Sweeps) -> Result<Self::Outcome, StudyError>;
}

/// The sweeps of a claimed study folder: every plan runs in a folder under it, with the
/// study's options; the folder is the study's, so its sweeps write into it freely.
#[derive(Debug)]
pub struct Sweeps {
    out: PathBuf,
    opts: Options,
}

impl Sweeps {
    /// Runs `plan` in `OUT/folder` (`""`: the study's folder itself).
    pub fn run(&mut self, folder: &str, plan: &Plan) -> Result<sweep::Report, StudyError> {
        self.opts.out = if folder.is_empty() {
            self.out.clone()
        } else {
            self.out.join(folder)
        };
        sweep::run(plan, &self.opts)
    }

    /// Cells (by id) the sweeps run from now on keep their full records, whatever the
    /// study's [`How::timeseries`] says.
    pub fn keep_records(&mut self, ids: Vec<String>) {
        self.opts.keep_records = ids;
    }

    /// The options the last sweep ran with (its folder included).
    pub fn options(&self) -> &Options {
        &self.opts
    }
}

/// Runs `study` into `out` as `how` says: claims the folder (or, for a shard, joins it),
/// then hands it the folder and its sweeps. The claim is released when the study ends.
pub fn conduct<S: Study>(study: &S, out: &Path, how: &How) -> Result<S::Outcome, StudyError> {
    let (out, _lock) = match how.shard {
        None => folder::claim(out, S::KIND, how.replace)?,
        Some(s) => folder::claim_shard(
            out,
            S::KIND,
            how.replace,
            &format!("shard-{}-of-{}", s.index, s.count),
        )?,
    };
    let mut opts = Options::new(&out);
    // The study holds its folder; its sweeps' folders are its own.
    opts.replace = Replace::Any;
    opts.force = how.force;
    opts.shard = how.shard;
    opts.jobs = how.jobs;
    opts.progress = how.progress;
    opts.timeseries = how.timeseries;
    opts.keep_records.clone_from(&how.keep_records);
    let mut sweeps = Sweeps {
        out: out.clone(),
        opts,
    };
    study.conduct(&out, &mut sweeps)
}

/// The scenario files (`*.toml`) of `dir`, by name, sorted.
pub fn scenarios_in(dir: &Path) -> Result<Vec<(String, PathBuf)>, StudyError> {
    let mut v: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .map_err(|e| StudyError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let name = p.file_stem()?.to_str()?.to_string();
            (p.extension()? == "toml").then_some((name, p))
        })
        .collect();
    v.sort();
    Ok(v)
}
