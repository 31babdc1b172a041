//! `cargo xtask view NAME`: a finished run replayed in MuJoCo's own interactive viewer, at
//! real time, with pause and the contact force and target shown beside the arm.
//!
//! The viewer is the official `mujoco` wheel's passive viewer (`mujoco.viewer`, GLFW), run
//! by `xtask/render/view.py` with the packages the renderer pins by hash
//! (`target/render-py/`): the same MuJoCo 3.17.0 as the benchmark, and no second build of
//! it. mujoco-rs's own `viewer` feature would build GLFW from source into the workspace
//! for one command. The replay logic (which frame shows when, pause, stepping, the text) is
//! `xtask/render/replay.py`, tested headless by its `tests`. Without a display (no `DISPLAY`
//! or `WAYLAND_DISPLAY`) the command says so and exits non-zero before installing anything.

use anyhow::anyhow;
use std::process::Command;

/// The options of `cargo xtask view`.
#[derive(Debug, Clone, clap::Args)]
pub struct ViewArgs {
    /// A results folder: a scenario's name (results/NAME/) or a path.
    pub results: String,
    /// Replay speed (1 = real time).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
}

/// The display a window would open on, if any.
fn display() -> Option<String> {
    ["WAYLAND_DISPLAY", "DISPLAY"]
        .iter()
        .find_map(|v| std::env::var(v).ok().filter(|s| !s.is_empty()))
}

/// Runs the viewer on the run's folder.
pub fn run(args: &ViewArgs) -> anyhow::Result<()> {
    if !(args.speed > 0.0 && args.speed <= 100.0) {
        return Err(anyhow!("--speed must be in (0, 100] (got {})", args.speed));
    }
    let folder = crate::render::results_folder(&args.results)?;
    for name in ["scene.mjb", "frames.csv", "timeseries.csv"] {
        if !folder.join(name).is_file() {
            return Err(anyhow!(
                "{}: no {name} (a run on its own writes it: `cargo xtask run-scenario NAME`)",
                folder.display()
            ));
        }
    }
    if display().is_none() {
        return Err(anyhow!(
            "no display: `cargo xtask view` opens a window, and neither DISPLAY nor \
             WAYLAND_DISPLAY is set (a headless machine or an ssh session without -X); \
             `cargo xtask render {}` draws the run without one",
            args.results
        ));
    }
    let (python, site) = crate::render::ensure_packages()?;
    let script = crate::workspace::project_root().join("xtask/render/view.py");
    let mut viewer = Command::new(&python);
    viewer
        .arg(&script)
        .arg(&folder)
        .arg(format!("--speed={}", args.speed))
        .env("PYTHONPATH", &site);
    let status = crate::child::run(&mut viewer, &script.display().to_string())?.status;
    if !status.success() {
        return Err(anyhow!("the viewer failed ({status})"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The replay logic, headless: `python3 -m unittest test_replay` in `xtask/render/`
    /// (standard library only, no window, no MuJoCo).
    #[test]
    fn the_replay_logic_passes_its_headless_tests() {
        let python = crate::mujoco::find_python().unwrap();
        let dir = crate::workspace::project_root().join("xtask/render");
        let out = Command::new(python)
            .args(["-B", "-m", "unittest", "-v", "test_replay"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{text}");
        assert!(text.contains("Ran 4 tests"), "{text}");
    }

    /// Without a display the command refuses, naming the variables and `render`, before
    /// anything is installed.
    #[test]
    fn without_a_display_it_says_so_and_fails() {
        if display().is_some() {
            return;
        }
        let dir = std::env::temp_dir().join(format!("xtask-view-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["scene.mjb", "frames.csv", "timeseries.csv"] {
            std::fs::write(dir.join(name), "").unwrap();
        }
        let args = ViewArgs {
            results: dir.display().to_string(),
            speed: 1.0,
        };
        let e = format!("{:#}", run(&args).unwrap_err());
        let _ = std::fs::remove_dir_all(&dir);
        assert!(e.contains("no display") && e.contains("DISPLAY"), "{e}");
        assert!(e.contains("cargo xtask render"), "{e}");
    }
}
