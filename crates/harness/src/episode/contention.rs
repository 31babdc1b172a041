//! Whether the cores are contended, read from the kernel's scheduler statistics: the time
//! the driver's thread spent ready to run but waiting for a core.

use std::time::Duration;

/// A sequential stretch whose thread waited for a core at least this share of its wall
/// time ran on a contended machine: another runnable thread wanted its core (a busy
/// process per core gives about 1/3 on this 2-core machine, a quiet one under 0.02).
/// Pipelining adds a second runnable thread there, and is not chosen.
pub(super) const CONTENDED_WAIT_SHARE: f64 = 0.1;

/// The time this thread has waited on a run queue since it started
/// (`/proc/thread-self/schedstat`, second field, ns); `None` where the kernel has no such
/// file (not Linux, or without `CONFIG_SCHEDSTATS`).
pub(super) fn waited() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the file exists, the wait never runs backwards.
    #[test]
    fn the_wait_never_runs_backwards() {
        let Some(a) = waited() else { return };
        std::thread::yield_now();
        let b = waited().unwrap();
        assert!(b >= a, "{a:?} then {b:?}");
    }
}
