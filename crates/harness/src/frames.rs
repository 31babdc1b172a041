//! What `cargo xtask render` needs to draw a finished run again: the compiled model
//! (`scene.mjb`, overrides applied) and every joint position of the model at
//! [`FRAME_RATE_HZ`] of simulated time (`frames.csv`: `execution`, `t`, then `qpos0`,
//! `qpos1`, ...: the arm, the pad's slide and the surface rig's hinge and slide). Both are
//! written by a [`Probe`] as the run goes, a few kilobytes per simulated second.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::output::CsvStream;

use control_loop::Simulation;

use crate::episode::Probe;
use crate::error::{Error, Result};

/// Frames recorded per second of simulated time (the renderer may draw fewer).
pub const FRAME_RATE_HZ: f64 = 30.0;

/// Writes `scene.mjb` and `frames.csv` into a results folder being staged.
pub struct FrameCapture {
    model_path: PathBuf,
    frames: CsvStream,
    execution: usize,
    next_frame_s: f64,
    header_written: bool,
    model_saved: bool,
    /// One field's text, reused.
    field: String,
    /// The model file's error, if writing it failed.
    error: Option<Error>,
}

impl FrameCapture {
    /// Starts `frames.csv` in `folder` (`scene.mjb` is written when the first execution
    /// starts).
    pub fn create(folder: &Path) -> Result<FrameCapture> {
        Ok(FrameCapture {
            model_path: folder.join("scene.mjb"),
            frames: CsvStream::create(&folder.join("frames.csv"))?,
            execution: 0,
            next_frame_s: 0.0,
            header_written: false,
            model_saved: false,
            field: String::with_capacity(32),
            error: None,
        })
    }

    /// Flushes `frames.csv`; the first error met (the model's or the frames'), if any.
    pub fn finish(mut self) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.frames.finish()
    }

    /// Writes the frame when the simulation has reached the next frame's time.
    fn maybe_frame(&mut self, sim: &Simulation) {
        if sim.time() + 1e-9 < self.next_frame_s {
            return;
        }
        self.next_frame_s += 1.0 / FRAME_RATE_HZ;
        let q = sim.positions();
        let (execution, time) = (self.execution, sim.time());
        let first = !self.header_written;
        self.header_written = true;
        let field = &mut self.field;
        self.frames.write(|w| {
            use std::fmt::Write;
            if first {
                let mut header = vec!["execution".to_string(), "t".to_string()];
                header.extend((0..q.len()).map(|i| format!("qpos{i}")));
                w.write_record(&header)?;
            }
            let mut put = |w: &mut csv::Writer<File>, args: std::fmt::Arguments<'_>| {
                field.clear();
                let _ = field.write_fmt(args);
                w.write_field(&*field)
            };
            put(w, format_args!("{execution}"))?;
            put(w, format_args!("{time:.6}"))?;
            for v in q {
                put(w, format_args!("{v:.9}"))?;
            }
            w.write_record(None::<&[u8]>)
        });
    }
}

impl Probe for FrameCapture {
    fn execution_started(&mut self, sim: &Simulation) {
        if self.error.is_none() && !self.model_saved {
            if let Err(e) = sim.save_model(&self.model_path) {
                self.error = Some(Error::output(&self.model_path, e));
            }
            self.model_saved = true;
        }
        self.next_frame_s = 0.0;
        self.maybe_frame(sim);
    }

    fn controls_written(&mut self, sim: &Simulation) {
        self.maybe_frame(sim);
    }

    fn execution_ended(&mut self, sim: &Simulation, _ran: bool) {
        self.maybe_frame(sim);
        self.execution += 1;
    }
}
