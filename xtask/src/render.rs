//! `cargo xtask render NAME`: a finished run drawn again with MuJoCo's own renderer,
//! headless, beside its contact-force trace: `render.gif`, `still.png` and `render.json` in
//! the run's results folder.
//!
//! The run records what this needs (`scene.mjb`, the compiled model with its overrides,
//! and `frames.csv`, every joint position at 30 frames per simulated second). The drawing is
//! `xtask/render/render.py` on the official `mujoco==3.17.0` wheel's `mujoco.Renderer`
//! (the same MuJoCo as the run) with `MUJOCO_GL=osmesa`: Debian's `libosmesa6`, installed
//! with apt when missing (as root), and the wheel, numpy, PyOpenGL and Pillow (and what
//! `mujoco` requires) installed with pip into `target/render-py/` (PyPI only), each pinned
//! by version and SHA-256 in [`REQUIREMENTS`] (pip's hash-checking mode refuses any other
//! file, naming it and both hashes). EGL did not start on the development machine, OSMesa
//! did (`shared/notes/rendering.md`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{anyhow, Context};

use crate::pinned::{Pinned, Requirement};

/// A wheel file pinned by its SHA-256 (the tables below are long).
const fn pin(file: &'static str, sha256: &'static str) -> Pinned {
    Pinned { file, sha256 }
}

/// Everything pip installs into `target/render-py/`, pinned by version and by the SHA-256
/// of every file accepted, so every machine draws alike and nothing else is installed: the
/// `mujoco` wheel of the run's own release ([`crate::mujoco::VERSION`]), numpy, PyOpenGL and
/// Pillow, then what `mujoco` 3.17.0 requires (absl-py, etils\[epath\] with fsspec,
/// typing_extensions and zipp, glfw, websockets; none of it behind a marker), which pip's
/// hash-checking mode needs pinned too. Compiled packages: the x86_64 Linux wheels of
/// CPython 3.11-3.14 (numpy 2.4.6, Pillow 13.0.0, websockets 17.4 and etils 1.15.0 need
/// 3.11 at least). From PyPI's index, each checked against the files that `pip download
/// --only-binary=:all: --platform manylinux_2_28_x86_64 --python-version 3.X` fetched for
/// 3.11-3.14 and `sha256sum` (glfw's manylinux2014 wheel: `--platform manylinux2014_x86_64`).
const REQUIREMENTS: [Requirement; 11] = [
    Requirement {
        name: "mujoco",
        version: crate::mujoco::VERSION,
        files: crate::mujoco::WHEELS,
    },
    Requirement {
        name: "numpy",
        version: "2.4.6",
        files: &[
            pin(
                "numpy-2.4.6-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "89cd468399cfd2504718f0ba50e410dca55a170b61a02ad92bb18c8a65186e93",
            ),
            pin(
                "numpy-2.4.6-cp312-cp312-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "90f9849678c75fe7afa2d348ac842c168b0a4d3d61919687216dfc547976d853",
            ),
            pin(
                "numpy-2.4.6-cp313-cp313-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "a7830bab239b79cda9c08c2da014761cafb48da6150e1da17ac06283f43b6089",
            ),
            pin(
                "numpy-2.4.6-cp314-cp314-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "a2c306dea656c12c68f51f4cea133cbe78ca7435eb28c735eac1d3ebe73be6e8",
            ),
        ],
    },
    Requirement {
        name: "PyOpenGL",
        version: "4.0.0",
        files: &[pin(
            "pyopengl-4.0.0-py3-none-any.whl",
            "0defe8fb3b230d6e29e19c0527825d2a49bef2837be0c5a0b41885e14b05624f",
        )],
    },
    Requirement {
        name: "Pillow",
        version: "13.0.0",
        files: &[
            pin(
                "pillow-13.0.0-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "a625df9a2a5597fa5e5266e01aefc82604bb85d291e3547981e863560d75da6c",
            ),
            pin(
                "pillow-13.0.0-cp312-cp312-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "42d63be3af4f9b951b199b0a9d23365d37ab14687e6d77b74940432c8515c4ca",
            ),
            pin(
                "pillow-13.0.0-cp313-cp313-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "5f56499c1a74d2b862beb0c33b8016f99d095858455df9d21583bbbc1c15b582",
            ),
            pin(
                "pillow-13.0.0-cp314-cp314-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
                "e91c2b1cbeae768c98752e67e717e283d68dae45717b41f2d91eaee648e37b7d",
            ),
        ],
    },
    Requirement {
        name: "absl-py",
        version: "2.5.1",
        files: &[pin(
            "absl_py-2.5.1-py3-none-any.whl",
            "721200f2f0e9960f2ca9dc3a2a706b201f5f75d812c158f059cbbe29eeafbdb8",
        )],
    },
    Requirement {
        name: "etils",
        version: "1.15.0",
        files: &[pin(
            "etils-1.15.0-py3-none-any.whl",
            "b9e7f3d7ab980c564245cd54e2b928e6abcb0521d6042ad3fdb13eea725309f0",
        )],
    },
    Requirement {
        name: "fsspec",
        version: "2026.9.0",
        files: &[pin(
            "fsspec-2026.9.0-py3-none-any.whl",
            "8dd6e646e99ea382bd85f97a45e6b526a442d79423a7dc673f1e2756d05fcb5f",
        )],
    },
    Requirement {
        name: "typing_extensions",
        version: "4.16.0",
        files: &[pin(
            "typing_extensions-4.16.0-py3-none-any.whl",
            "481caa481374e813c1b176ada14e97f1f67a4539ce9cfeb3f350d78d6370c2e8",
        )],
    },
    Requirement {
        name: "zipp",
        version: "4.1.2",
        files: &[pin(
            "zipp-4.1.2-py3-none-any.whl",
            "b30cb6cd253122169c47de245ca24a86bac2a5d3802ba15bf7ba6414eb9e144d",
        )],
    },
    Requirement {
        name: "glfw",
        version: "2.11.1",
        files: &[
            pin(
                "glfw-2.11.1-py2.py3-none-manylinux_2_28_x86_64.whl",
                "25c36cb963f3d476566d711333a9766fc99a9bd06eb329022098cf9fae3b95ec",
            ),
            pin(
                "glfw-2.11.1-py2.py3-none-manylinux2014_x86_64.whl",
                "39618e598aabff473c73bc30519da489f0d1f7fd8f78dc8a898ee598045fc1f4",
            ),
        ],
    },
    Requirement {
        name: "websockets",
        version: "17.4",
        files: &[
            pin(
                "websockets-17.4-cp311-cp311-manylinux1_x86_64.manylinux_2_28_x86_64.manylinux_2_5_x86_64.whl",
                "cebad8f4796248b91fc2168515e507e5cb6b663a32befd09f3b1e7920acdcb1a",
            ),
            pin(
                "websockets-17.4-cp312-cp312-manylinux1_x86_64.manylinux_2_28_x86_64.manylinux_2_5_x86_64.whl",
                "9ae1429ee9e52b139167ed0169757806a27ed7307e942e8c62037a9184e9843b",
            ),
            pin(
                "websockets-17.4-cp313-cp313-manylinux1_x86_64.manylinux_2_28_x86_64.manylinux_2_5_x86_64.whl",
                "25eb661d8ba7e2b85ebb4e7a1bb9f6a3280910ed10b84330a7abfb5ed32d2764",
            ),
            pin(
                "websockets-17.4-cp314-cp314-manylinux1_x86_64.manylinux_2_28_x86_64.manylinux_2_5_x86_64.whl",
                "ef03fb4b3685df0ed9dc6a074a090f030345cad2c23c61818da3e08e693a9caa",
            ),
        ],
    },
];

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
    /// The camera: `auto` (facing the surface: its view 62 degrees from the surface's
    /// normal, so a tilted plate is not seen edge-on) or `AZIMUTH,ELEVATION,DISTANCE`
    /// (MuJoCo's free camera: degrees, degrees, metres; e.g. `140,-25,1.4`).
    #[arg(long, default_value = "auto", value_parser = parse_camera, allow_hyphen_values = true)]
    pub camera: Camera,
}

/// Where the renderer's camera stands ([`RenderArgs::camera`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// Facing the surface, from its normal in the run's first frame.
    Auto,
    /// MuJoCo's free camera at these angles and distance, looking at the pad.
    Fixed {
        /// Azimuth (deg, about the world z axis), in [-360, 360].
        azimuth_deg: f64,
        /// Elevation (deg; negative looks down), in [-90, 90].
        elevation_deg: f64,
        /// Distance from the point looked at (m), in (0, 20].
        distance_m: f64,
    },
}

impl std::fmt::Display for Camera {
    /// As `--camera` takes it (and `render.py` too).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Camera::Auto => f.write_str("auto"),
            Camera::Fixed {
                azimuth_deg,
                elevation_deg,
                distance_m,
            } => write!(f, "{azimuth_deg},{elevation_deg},{distance_m}"),
        }
    }
}

/// What `--camera` must be, said in every refusal.
const CAMERA_USAGE: &str = "expected `auto` or AZIMUTH,ELEVATION,DISTANCE in degrees, degrees and metres (e.g. 140,-25,1.4)";

/// Why a `--camera` value is refused (clap prints it after the option and the value).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// Not `auto` and not three values.
    #[error("{CAMERA_USAGE}; got {0} value(s)")]
    Count(usize),
    /// A value that is not a finite number.
    #[error("{CAMERA_USAGE}; the {name} `{value}` is not a number")]
    NotANumber {
        /// Which value (azimuth, elevation, distance).
        name: &'static str,
        /// The value as given.
        value: String,
    },
    /// A number outside its range.
    #[error("the {name} must be in {range} (got {value})")]
    OutOfRange {
        /// Which value.
        name: &'static str,
        /// Its range with its unit.
        range: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Reads `--camera`: `auto`, or three numbers within their ranges. clap's error names the
/// option and the value refused, with this reason.
pub fn parse_camera(text: &str) -> Result<Camera, CameraError> {
    if text.trim() == "auto" {
        return Ok(Camera::Auto);
    }
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [az, el, dist] = parts[..] else {
        return Err(CameraError::Count(parts.len()));
    };
    let number = |name: &'static str, v: &str| {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| CameraError::NotANumber {
                name,
                value: v.to_string(),
            })
    };
    let (azimuth_deg, elevation_deg, distance_m) = (
        number("azimuth", az)?,
        number("elevation", el)?,
        number("distance", dist)?,
    );
    let out = |name, range, value| CameraError::OutOfRange { name, range, value };
    if !(-360.0..=360.0).contains(&azimuth_deg) {
        return Err(out("azimuth", "[-360, 360] degrees", azimuth_deg));
    }
    if !(-90.0..=90.0).contains(&elevation_deg) {
        return Err(out("elevation", "[-90, 90] degrees", elevation_deg));
    }
    if !(distance_m > 0.0 && distance_m <= 20.0) {
        return Err(out("distance", "(0, 20] m", distance_m));
    }
    Ok(Camera::Fixed {
        azimuth_deg,
        elevation_deg,
        distance_m,
    })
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
pub fn results_folder(arg: &str) -> anyhow::Result<PathBuf> {
    let path = Path::new(arg);
    if path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let named = crate::workspace::project_root().join("results").join(arg);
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
    let script = crate::workspace::project_root().join("xtask/render/render.py");
    // In the foreground: a signal to the xtask stops the renderer too.
    let mut renderer = Command::new(&python);
    renderer
        .arg(&script)
        .arg(folder)
        .args(["--fps", &args.fps.to_string()])
        .args(["--width", &args.width.to_string()])
        .args(["--height", &args.height.to_string()])
        .args(["--still-at", &args.still_at.to_string()])
        // One argument: a negative azimuth would read as an option of its own.
        .arg(format!("--camera={}", args.camera))
        .env("PYTHONPATH", &site)
        .env("MUJOCO_GL", "osmesa")
        .env("PYOPENGL_PLATFORM", "osmesa");
    let status = crate::child::run(&mut renderer, &script.display().to_string())?.status;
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
    ensure_packages()
}

/// The Python interpreter and the renderer's package folder, installing the packages (not
/// OSMesa: the interactive viewer draws with the display's OpenGL) when they are missing.
pub fn ensure_packages() -> anyhow::Result<(String, PathBuf)> {
    let python = crate::mujoco::find_python()?;
    let site = crate::workspace::project_root()
        .join("target")
        .join("render-py");
    install(&python, &site, &REQUIREMENTS)?;
    Ok((python, site))
}

/// Installs `reqs` with pip into `site` unless they are there already (its `.installed`
/// holds the requirements text, hashes included, of the last install: any change of a pin
/// installs again). pip runs in hash-checking mode on a requirements text written from
/// `reqs`: a file whose SHA-256 is not pinned there is refused, by pip, with its name and
/// both hashes. The install is staged and moved into place in one rename.
fn install(python: &str, site: &Path, reqs: &[Requirement]) -> anyhow::Result<()> {
    let marker = site.join(".installed");
    let text = crate::pinned::requirements(reqs);
    if fs::read_to_string(&marker).is_ok_and(|m| m == text) {
        return Ok(());
    }
    let wanted = reqs
        .iter()
        .map(Requirement::spec)
        .collect::<Vec<_>>()
        .join(" ");
    eprintln!(
        "Installing the renderer's Python packages ({wanted}) into {} ...",
        site.display()
    );
    let staging = site.with_file_name(format!(
        "{}.partial-{}",
        site.file_name()
            .map_or("render-py".into(), |n| n.to_string_lossy()),
        std::process::id()
    ));
    let _ = fs::remove_dir_all(&staging);
    fs::create_dir_all(&staging).with_context(|| staging.display().to_string())?;
    // Kept in the folder: the record of what was installed, by hash.
    let requirements = staging.join("requirements.txt");
    fs::write(&requirements, &text).with_context(|| requirements.display().to_string())?;
    let out = Command::new(python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--require-hashes",
            "--target",
        ])
        .arg(&staging)
        .arg("-r")
        .arg(&requirements)
        // pip's messages (warnings only, when it succeeds: it runs quiet) are kept to go
        // into the error when it fails.
        .stdout(Stdio::inherit())
        .output()
        .context("running pip")?;
    let said = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let _ = fs::remove_dir_all(&staging);
        let why = if said.contains("DO NOT MATCH THE HASHES") {
            "a file whose SHA-256 is not the one pinned in xtask/src/render.rs is refused; pip \
             names it, with the expected and the downloaded hash"
        } else {
            "pip says"
        };
        return Err(anyhow!(
            "pip could not install {wanted} ({}); {why}:\n{}",
            out.status,
            said.trim_end()
        ));
    }
    eprint!("{said}");
    fs::write(staging.join(".installed"), &text)?;
    let _ = fs::remove_dir_all(site);
    fs::rename(&staging, site).with_context(|| site.display().to_string())?;
    Ok(())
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

    /// docs/rendering.md's synopsis states the options' defaults as the CLI's own.
    #[test]
    fn the_rendering_docs_state_the_options_defaults() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: RenderArgs,
        }
        let a = <Cli as clap::Parser>::parse_from(["render", "NAME"]).args;
        assert_eq!(a.camera, Camera::Auto);
        let stated = format!(
            "[--fps {}] [--width {}] [--height {}] [--still-at {}] [--camera auto]",
            a.fps, a.width, a.height, a.still_at
        );
        let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
        let doc = include_str!("../../docs/rendering.md");
        assert!(
            squash(doc).contains(&stated),
            "docs/rendering.md does not say \"{stated}\""
        );
    }

    /// Every pin is a wheel of its package's version with a well-formed SHA-256 (a version
    /// bumped without its hashes fails here), and the mujoco pin is the xtask's one release.
    #[test]
    fn every_renderer_package_is_pinned_by_hash() {
        crate::pinned::check_table(&REQUIREMENTS).unwrap();
        assert_eq!(
            REQUIREMENTS[0].spec(),
            format!("mujoco=={}", crate::mujoco::VERSION)
        );
        let text = crate::pinned::requirements(&REQUIREMENTS);
        assert_eq!(text.matches("--hash=sha256:").count(), 24, "{text}");
    }

    /// `--camera`: `auto`, three numbers in range, or a refusal that says what it wants.
    #[test]
    fn the_camera_is_auto_or_three_numbers_in_range() {
        assert_eq!(parse_camera("auto"), Ok(Camera::Auto));
        let fixed = parse_camera("140, -25, 1.6").unwrap();
        assert_eq!(
            fixed,
            Camera::Fixed {
                azimuth_deg: 140.0,
                elevation_deg: -25.0,
                distance_m: 1.6
            }
        );
        assert_eq!(fixed.to_string(), "140,-25,1.6");
        for (bad, why) in [
            ("front", "expected `auto`"),
            ("140,-25", "got 2 value(s)"),
            ("140,-25,1.6,2", "got 4 value(s)"),
            ("140,x,1.6", "the elevation `x` is not a number"),
            ("140,-25,nan", "the distance `nan` is not a number"),
            ("400,-25,1.6", "azimuth must be in [-360, 360]"),
            ("140,-95,1.6", "elevation must be in [-90, 90]"),
            ("140,-25,0", "distance must be in (0, 20]"),
        ] {
            let e = parse_camera(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    /// A scratch folder of this test, removed when it ends.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!(
                "xtask-render-pip-test-{}-{name}",
                std::process::id()
            ));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// The renderer's packages installed into a scratch folder with their pins: Python
    /// imports each of them from there, at its pinned version.
    #[test]
    #[ignore = "downloads about 55 MB of wheels from PyPI (pip's cache may hold them)"]
    fn the_pinned_packages_install_and_import() {
        let python = crate::mujoco::find_python().unwrap();
        let scratch = Scratch::new("install");
        let site = scratch.0.join("render-py");
        install(&python, &site, &REQUIREMENTS).unwrap_or_else(|e| panic!("{e:#}"));
        let out = Command::new(&python)
            .args([
                "-c",
                "import mujoco, numpy, OpenGL, PIL; print(mujoco.__version__, numpy.__version__, OpenGL.__version__, PIL.__version__)",
            ])
            .env("PYTHONPATH", &site)
            .output()
            .unwrap();
        let versions = String::from_utf8_lossy(&out.stdout);
        println!("{versions}");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(versions.trim(), "3.17.0 2.4.6 4.0.0 13.0.0");
        // Installed already: the marker matches, pip is not run again.
        install(&python, &site, &REQUIREMENTS).unwrap();
    }

    /// A pin whose hash is not the file's: pip refuses the download (its message names the
    /// file and both hashes), the install fails and leaves no folder behind.
    #[test]
    #[ignore = "downloads the 3 MB PyOpenGL wheel from PyPI (pip's cache may hold it)"]
    fn a_package_that_does_not_match_its_pin_is_refused() {
        let python = crate::mujoco::find_python().unwrap();
        let scratch = Scratch::new("refuse");
        let site = scratch.0.join("render-py");
        const WRONG: [Pinned; 1] = [pin(
            "pyopengl-4.0.0-py3-none-any.whl",
            "0000000000000000000000000000000000000000000000000000000000000000",
        )];
        let wrong = [Requirement {
            name: "PyOpenGL",
            version: "4.0.0",
            files: &WRONG,
        }];
        let message = format!("{:#}", install(&python, &site, &wrong).unwrap_err());
        println!("{message}");
        assert!(message.contains("is refused"), "{message}");
        assert!(
            message.contains("pyopengl-4.0.0-py3-none-any.whl"),
            "{message}"
        );
        assert!(
            message.contains(
                "Expected sha256 0000000000000000000000000000000000000000000000000000000000000000"
            ),
            "{message}"
        );
        assert!(
            message.contains("0defe8fb3b230d6e29e19c0527825d2a49bef2837be0c5a0b41885e14b05624f"),
            "the downloaded file's hash: {message}"
        );
        let left: Vec<_> = fs::read_dir(&scratch.0).unwrap().collect();
        assert!(left.is_empty(), "nothing left behind: {left:?}");
    }

    /// A short wiping run drawn at 5 fps: every frame shows the pad (at least 10 pixels of
    /// it in MuJoCo's segmentation rendering at 320 x 240; a pad out of view or hidden
    /// behind the arm has 0, and the pad's 6 cm face, seen obliquely under the holder,
    /// measured 29 at least from the auto camera) and none is blank (a single-colour frame
    /// has a pixel standard deviation of 0; the scene's measured 69). The auto camera looks
    /// down on the flat plate at 28 degrees.
    #[test]
    fn the_rendered_run_shows_the_pad_in_every_frame() {
        if let Some(why) = unavailable() {
            println!("skipped: {why}");
            return;
        }
        let dir = std::env::temp_dir().join(format!("xtask-render-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mujoco = crate::mujoco::ensure().unwrap();
        let status = crate::mujoco::cargo(&mujoco)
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
            camera: Camera::Auto,
        };
        let r = render(&dir, &args).unwrap_or_else(|e| panic!("{e:#}"));
        println!("{r:?}");
        // The auto camera faces the flat plate 62 degrees from its normal: 28 degrees down.
        let json = fs::read_to_string(dir.join("render.json")).unwrap();
        let camera = &serde_json::from_str::<serde_json::Value>(&json).unwrap()["camera"];
        assert_eq!(camera["mode"], "auto", "{camera}");
        let elevation = camera["elevation_deg"].as_f64().unwrap();
        assert!((elevation + 28.0).abs() < 0.5, "{camera}");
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
