//! `cargo xtask render NAME`: a finished run drawn again with MuJoCo's own renderer,
//! headless, beside its contact-force trace: `render.gif`, `still.png` and `render.json` in
//! the run's results folder.
//!
//! The run records what this needs (`scene.mjb`, the compiled model with its overrides,
//! and `frames.csv`, every joint position at 30 frames per simulated second). The drawing is
//! `xtask/render/render.py` on the official `mujoco==3.17.0` wheel's `mujoco.Renderer`
//! (the same MuJoCo as the run) with `MUJOCO_GL=osmesa`: Debian's `libosmesa6`, installed
//! with apt when missing (as root), and the wheel, PyOpenGL and Pillow installed with pip
//! into `target/render-py/` (PyPI only). EGL did not start on the development machine,
//! OSMesa did (`shared/notes/rendering.md`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{anyhow, Context};

/// What pip installs into `target/render-py/` besides the `mujoco` wheel of the run's own
/// release ([`crate::mujoco::VERSION`]), pinned so every machine draws alike.
const PACKAGES: [&str; 3] = ["numpy==2.4.6", "PyOpenGL==4.0.0", "Pillow==13.0.0"];

/// Every pinned package pip installs.
fn packages() -> Vec<String> {
    std::iter::once(format!("mujoco=={}", crate::mujoco::VERSION))
        .chain(PACKAGES.iter().map(|p| p.to_string()))
        .collect()
}

/// The options of one rendering.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// A results folder: a scenario's name (results/NAME/) or a path.
    pub results: String,
    /// Frames per second of simulated time in the animation (at most 30, what the run records).
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// Width of the MuJoCo picture (px; the force trace adds 480).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Height (px).
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Where in the run the still is taken, as a fraction of its frames (0-1).
    #[arg(long, default_value_t = 0.6)]
    pub still_at: f64,
}

/// What `render.json` says of the frames drawn.
#[derive(Debug, Clone, Copy)]
pub struct Rendered {
    /// Frames drawn.
    pub frames: usize,
    /// Frames in `render.gif` as Pillow reads the written file back.
    pub gif_frames: usize,
    /// The fewest pixels showing the pad in any frame (MuJoCo's segmentation rendering).
    pub min_pad_pixels: f64,
    /// The smallest standard deviation of a frame's pixel values (0-255): a blank frame has 0.
    pub min_pixel_std: f64,
}

/// The command.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let folder = results_folder(&args.results)?;
    let rendered = render(&folder, args)?;
    println!(
        "wrote {} ({} frames, {} read back; the pad shows in every one, {:.0} pixels at least; pixel standard deviation {:.1} at least), {} and {}",
        folder.join("render.gif").display(),
        rendered.frames,
        rendered.gif_frames,
        rendered.min_pad_pixels,
        rendered.min_pixel_std,
        folder.join("still.png").display(),
        folder.join("render.json").display()
    );
    Ok(())
}

/// `results/NAME/`, or the path itself when it is a folder.
fn results_folder(arg: &str) -> anyhow::Result<PathBuf> {
    let path = Path::new(arg);
    if path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let named = crate::project_root().join("results").join(arg);
    if named.is_dir() {
        return Ok(named);
    }
    Err(anyhow!(
        "no results folder {arg} (neither a folder nor results/{arg}/): run the scenario first (`cargo xtask run-scenario NAME`)"
    ))
}

/// Draws `folder`'s run; returns what `render.json` says.
pub fn render(folder: &Path, args: &RenderArgs) -> anyhow::Result<Rendered> {
    if !(args.fps > 0.0 && args.fps <= 30.0) {
        return Err(anyhow!("--fps must be in (0, 30] (got {})", args.fps));
    }
    if !(16..=4096).contains(&args.width) || !(16..=4096).contains(&args.height) {
        return Err(anyhow!("--width and --height must be 16-4096 px"));
    }
    if !(0.0..=1.0).contains(&args.still_at) {
        return Err(anyhow!(
            "--still-at must be in [0, 1] (got {})",
            args.still_at
        ));
    }
    let (python, site) = ensure()?;
    let script = crate::project_root().join("xtask/render/render.py");
    let status = Command::new(&python)
        .arg(&script)
        .arg(folder)
        .args(["--fps", &args.fps.to_string()])
        .args(["--width", &args.width.to_string()])
        .args(["--height", &args.height.to_string()])
        .args(["--still-at", &args.still_at.to_string()])
        .env("PYTHONPATH", &site)
        .env("MUJOCO_GL", "osmesa")
        .env("PYOPENGL_PLATFORM", "osmesa")
        .status()
        .with_context(|| format!("running {}", script.display()))?;
    if !status.success() {
        return Err(anyhow!("the renderer failed ({status})"));
    }
    let json = folder.join("render.json");
    let text = fs::read_to_string(&json).with_context(|| json.display().to_string())?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| json.display().to_string())?;
    let number = |key: &str| -> anyhow::Result<f64> {
        value[key]
            .as_f64()
            .ok_or_else(|| anyhow!("{}: no number `{key}`", json.display()))
    };
    Ok(Rendered {
        frames: number("frames")? as usize,
        gif_frames: number("gif_frames")? as usize,
        min_pad_pixels: number("min_pad_pixels")?,
        min_pixel_std: number("min_pixel_std")?,
    })
}

/// The Python interpreter and the package folder the renderer runs with, installing
/// OSMesa and the packages first when they are missing.
pub fn ensure() -> anyhow::Result<(String, PathBuf)> {
    ensure_osmesa()?;
    let python = crate::mujoco::find_python()?;
    let site = crate::project_root().join("target").join("render-py");
    let marker = site.join(".installed");
    let packages = packages();
    let wanted = packages.join(" ");
    if fs::read_to_string(&marker).is_ok_and(|m| m == wanted) {
        return Ok((python, site));
    }
    eprintln!(
        "Installing the renderer's Python packages ({wanted}) into {} ...",
        site.display()
    );
    let staging = site.with_file_name(format!("render-py.partial-{}", std::process::id()));
    let _ = fs::remove_dir_all(&staging);
    let status = Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--target",
        ])
        .arg(&staging)
        .args(&packages)
        .status()
        .context("running pip")?;
    if !status.success() {
        let _ = fs::remove_dir_all(&staging);
        return Err(anyhow!("pip could not install {wanted} ({status})"));
    }
    fs::write(staging.join(".installed"), &wanted)?;
    let _ = fs::remove_dir_all(&site);
    fs::rename(&staging, &site).with_context(|| site.display().to_string())?;
    Ok((python, site))
}

/// Whether Debian's OSMesa library is present.
fn has_osmesa() -> bool {
    Command::new("ldconfig")
        .arg("-p")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("libOSMesa.so"))
        || Path::new("/usr/lib/x86_64-linux-gnu/libOSMesa.so.8").exists()
}

/// Why rendering cannot run here, if it cannot (no OSMesa and no way to install it).
pub fn unavailable() -> Option<String> {
    if has_osmesa() {
        return None;
    }
    if !crate::system::is_root() || !crate::system::has_apt() {
        return Some(
            "headless rendering needs Debian's libosmesa6; install it as root (`apt-get install libosmesa6`)"
                .to_string(),
        );
    }
    None
}

fn ensure_osmesa() -> anyhow::Result<()> {
    if has_osmesa() {
        return Ok(());
    }
    if let Some(why) = unavailable() {
        return Err(anyhow!(why));
    }
    eprintln!("Installing Debian's libosmesa6 (headless OpenGL for MuJoCo's renderer) ...");
    crate::system::apt_install(&["libosmesa6"])?;
    if has_osmesa() {
        Ok(())
    } else {
        Err(anyhow!(
            "libosmesa6 is installed but libOSMesa.so is not found"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A short wiping run drawn at 5 fps: every frame shows the pad (at least 10 pixels of
    /// it in MuJoCo's segmentation rendering at 320 x 240; a pad out of view or hidden
    /// behind the arm has 0, and the pad's 6 cm face, seen obliquely under the holder,
    /// measured 25 at least here) and none is blank (a single-colour frame has a pixel
    /// standard deviation of 0; the scene's measured 69).
    #[test]
    fn the_rendered_run_shows_the_pad_in_every_frame() {
        if let Some(why) = unavailable() {
            println!("skipped: {why}");
            return;
        }
        let dir = std::env::temp_dir().join(format!("xtask-render-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mujoco = crate::mujoco::ensure().unwrap();
        let status = crate::cargo(&mujoco)
            .args([
                "run",
                "--release",
                "--quiet",
                "-p",
                "bench",
                "--",
                "run",
                "wipe_flat",
            ])
            .args([
                "--set",
                "wiping.executions=1",
                "--set",
                "wiping.periods=3",
                "--out",
            ])
            .arg(&dir)
            .status()
            .unwrap();
        assert!(status.success(), "the short run failed");
        let args = RenderArgs {
            results: dir.display().to_string(),
            fps: 5.0,
            width: 320,
            height: 240,
            still_at: 0.6,
        };
        let r = render(&dir, &args).unwrap_or_else(|e| panic!("{e:#}"));
        println!("{r:?}");
        let png = fs::read(dir.join("still.png")).unwrap();
        let gif = fs::read(dir.join("render.gif")).unwrap();
        let _ = fs::remove_dir_all(&dir);
        // 9.5 s of simulated time (approach 1.5 s, four 2-s periods) at 5 fps.
        assert!(r.frames >= 45, "{r:?}");
        assert_eq!(r.gif_frames, r.frames, "every frame is in the GIF");
        assert!(r.min_pad_pixels >= 10.0, "{r:?}");
        assert!(r.min_pixel_std > 10.0, "{r:?}");
        assert!(png.starts_with(b"\x89PNG"), "still.png is a PNG");
        assert!(gif.starts_with(b"GIF89a"), "render.gif is a GIF");
    }
}
