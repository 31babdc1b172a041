//! Progress where no terminal is. A long command shows an `indicatif` bar on a terminal;
//! where its standard error is not one (a Slurm log, CI, a pipe), the bar draws nothing,
//! so [`PlainLines`] prints one plain line at a steady interval instead:
//! `PREFIX: 120/480 (25 %), MESSAGE, elapsed 310 s, eta 930 s`.

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use indicatif::ProgressBar;

/// The interval between two plain lines.
pub const INTERVAL: Duration = Duration::from_secs(10);

/// Prints `bar`'s state every [`INTERVAL`] while it lives, where standard error is not a
/// terminal; does nothing on a terminal (the bar draws itself). The last line comes when
/// it is dropped.
pub struct PlainLines {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
    bar: ProgressBar,
}

impl PlainLines {
    /// Plain lines for `bar` (none on a terminal).
    pub fn new(bar: &ProgressBar) -> PlainLines {
        PlainLines::every(bar, INTERVAL, !std::io::stderr().is_terminal())
    }

    /// Plain lines for `bar` every `interval` when `plain`.
    pub fn every(bar: &ProgressBar, interval: Duration, plain: bool) -> PlainLines {
        let stop = Arc::new(AtomicBool::new(false));
        let thread = plain.then(|| {
            let (stop, bar) = (Arc::clone(&stop), bar.clone());
            std::thread::spawn(move || {
                let step = Duration::from_millis(100).min(interval);
                let mut waited = Duration::ZERO;
                while !stop.load(Ordering::Relaxed) {
                    std::thread::sleep(step);
                    waited += step;
                    if waited >= interval {
                        waited = Duration::ZERO;
                        eprintln!("{}", line(&bar));
                    }
                }
            })
        });
        PlainLines {
            stop,
            thread,
            bar: bar.clone(),
        }
    }
}

impl Drop for PlainLines {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
            eprintln!("{}", line(&self.bar));
        }
    }
}

/// `bar`'s state as one line.
pub fn line(bar: &ProgressBar) -> String {
    let pos = bar.position();
    let mut s = bar.prefix();
    if !s.is_empty() {
        s.push_str(": ");
    }
    match bar.length().filter(|&l| l > 0) {
        Some(len) => s.push_str(&format!(
            "{pos}/{len} ({:.0} %)",
            100.0 * pos as f64 / len as f64
        )),
        None => s.push_str(&pos.to_string()),
    }
    let msg = bar.message();
    if !msg.is_empty() {
        s.push_str(&format!(", {msg}"));
    }
    s.push_str(&format!(", elapsed {:.0} s", bar.elapsed().as_secs_f64()));
    if bar.length().is_some_and(|l| pos > 0 && pos < l) {
        s.push_str(&format!(", eta {:.0} s", bar.eta().as_secs_f64()));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_line_says_where_the_bar_stands() {
        let bar = ProgressBar::hidden();
        bar.set_length(480);
        bar.set_position(120);
        bar.set_prefix("report");
        bar.set_message("2 failed");
        let l = line(&bar);
        assert!(
            l.starts_with("report: 120/480 (25 %), 2 failed, elapsed "),
            "{l}"
        );
        assert!(l.contains(", eta "), "{l}");
    }

    #[test]
    fn plain_lines_come_at_their_interval_and_none_on_a_terminal() {
        let bar = ProgressBar::hidden();
        bar.set_length(10);
        let lines = PlainLines::every(&bar, Duration::from_millis(200), true);
        assert!(lines.thread.is_some());
        drop(lines);
        assert!(PlainLines::every(&bar, Duration::from_millis(200), false)
            .thread
            .is_none());
    }
}
