//! Files downloaded from PyPI, pinned by SHA-256 in this source.
//!
//! Every wheel the xtask fetches is one of a list written here, each with the SHA-256 of
//! its bytes (taken from PyPI's index and checked against `pip download` and `sha256sum`
//! when the list was written). The MuJoCo library's wheel is checked here after `pip
//! download` ([`check_pinned`]); the renderer's packages are installed by pip in its
//! hash-checking mode from a requirements text written from the same lists
//! ([`requirements`]). Either way a file whose bytes differ is refused, and the message
//! names the file and both hashes. Updating a version means updating its hashes here.

use std::fs;
use std::io::Read;
use std::path::Path;

use anyhow::{anyhow, Context};
use sha2::{Digest, Sha256};

/// One file of a release, as PyPI names it, and the SHA-256 of its bytes (lower-case hex).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pinned {
    /// The file's name on PyPI (`mujoco-3.17.0-cp311-cp311-manylinux_...whl`).
    pub file: &'static str,
    /// Its SHA-256, 64 lower-case hex digits.
    pub sha256: &'static str,
}

/// A package pip installs at one version (`numpy==2.4.6`), and every file of it that may
/// be accepted.
#[derive(Debug, Clone, Copy)]
pub struct Requirement {
    /// The package's name on PyPI.
    pub name: &'static str,
    /// Its version.
    pub version: &'static str,
    /// The files pip may pick for it (one per CPython version and platform tag).
    pub files: &'static [Pinned],
}

impl Requirement {
    /// `NAME==VERSION`.
    pub fn spec(&self) -> String {
        format!("{}=={}", self.name, self.version)
    }
}

/// The SHA-256 of a file's bytes, as 64 lower-case hex digits.
pub fn sha256_of(path: &Path) -> anyhow::Result<String> {
    let mut file = fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file
            .read(&mut buf)
            .with_context(|| format!("reading {}", path.display()))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Fails unless `path`'s SHA-256 is `expected`; the error names the file and both hashes.
pub fn check_sha256(path: &Path, expected: &str) -> anyhow::Result<()> {
    let got = sha256_of(path)?;
    if got == expected {
        Ok(())
    } else {
        Err(anyhow!(
            "{}: refused: its SHA-256 is not the pinned one (expected {expected}, got {got}); \
             it is not the file pinned in xtask/src/, so nothing of it is used",
            path.display()
        ))
    }
}

/// Fails unless `path` is one of the `pins` by its file name and has that pin's SHA-256.
pub fn check_pinned(path: &Path, pins: &[Pinned]) -> anyhow::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let pin = pins.iter().find(|p| p.file == name).ok_or_else(|| {
        anyhow!(
            "{}: refused, not one of the pinned files ({})",
            path.display(),
            pins.iter().map(|p| p.file).collect::<Vec<_>>().join(", ")
        )
    })?;
    check_sha256(path, pin.sha256)
}

/// A requirements text for `pip --require-hashes`: one line per requirement, with a
/// `--hash=sha256:...` for every file of it that is accepted.
pub fn requirements(reqs: &[Requirement]) -> String {
    let mut text = String::new();
    for r in reqs {
        text.push_str(&r.spec());
        for f in r.files {
            text.push_str(" \\\n    --hash=sha256:");
            text.push_str(f.sha256);
        }
        text.push('\n');
    }
    text
}

/// Fails unless every file of every requirement is a wheel of that package's version (its
/// name starts `name-version-` with PyPI's normalisation: lower case, `_` for `-`) with a
/// 64-digit lower-case hex SHA-256: a version changed without its hashes is caught.
#[cfg(test)]
pub fn check_table(reqs: &[Requirement]) -> anyhow::Result<()> {
    for r in reqs {
        let prefix = format!("{}-{}-", r.name.to_lowercase().replace('-', "_"), r.version);
        if r.files.is_empty() {
            return Err(anyhow!("{}: no file pinned", r.spec()));
        }
        for f in r.files {
            if !(f.file.starts_with(&prefix) && f.file.ends_with(".whl")) {
                return Err(anyhow!("{}: {} is not one of its wheels", r.spec(), f.file));
            }
            let hex = f.sha256.len() == 64
                && f.sha256
                    .bytes()
                    .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
            if !hex {
                return Err(anyhow!(
                    "{}: {}'s SHA-256 is not 64 hex digits",
                    r.spec(),
                    f.file
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch file with `bytes`, removed when the test ends.
    struct Scratch(std::path::PathBuf);

    impl Scratch {
        fn new(name: &str, bytes: &[u8]) -> Self {
            let dir = std::env::temp_dir()
                .join(format!("xtask-pinned-test-{}-{name}", std::process::id()));
            fs::create_dir_all(&dir).unwrap();
            let path = dir.join(name);
            fs::write(&path, bytes).unwrap();
            Scratch(path)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(self.0.parent().unwrap());
        }
    }

    /// The SHA-256 of "abc" (FIPS 180-2's first example).
    const ABC: &str = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";

    #[test]
    fn a_file_is_hashed_as_sha256sum_does() {
        let f = Scratch::new("abc.whl", b"abc");
        assert_eq!(sha256_of(&f.0).unwrap(), ABC);
        check_sha256(&f.0, ABC).unwrap();
    }

    /// A file whose bytes are not the pinned ones is refused, and the message names the
    /// file, the expected hash and the one it has.
    #[test]
    fn a_file_with_another_hash_is_refused_naming_both_hashes() {
        let f = Scratch::new("mujoco-0.0.0-cp311-cp311-linux_x86_64.whl", b"abd");
        let wrong = Pinned {
            file: "mujoco-0.0.0-cp311-cp311-linux_x86_64.whl",
            sha256: ABC,
        };
        let got = sha256_of(&f.0).unwrap();
        assert_ne!(got, ABC);
        let message = format!("{:#}", check_pinned(&f.0, &[wrong]).unwrap_err());
        println!("{message}");
        assert!(
            message.contains("mujoco-0.0.0-cp311-cp311-linux_x86_64.whl"),
            "{message}"
        );
        assert!(message.contains(&format!("expected {ABC}")), "{message}");
        assert!(message.contains(&format!("got {got}")), "{message}");
    }

    #[test]
    fn a_file_that_is_not_pinned_is_refused() {
        let f = Scratch::new("other-1.0-py3-none-any.whl", b"abc");
        let pin = Pinned {
            file: "mujoco-0.0.0-cp311-cp311-linux_x86_64.whl",
            sha256: ABC,
        };
        let message = format!("{:#}", check_pinned(&f.0, &[pin]).unwrap_err());
        assert!(message.contains("not one of the pinned files"), "{message}");
    }

    #[test]
    fn requirements_list_every_accepted_hash() {
        const FILES: [Pinned; 2] = [
            Pinned {
                file: "a-1-cp311.whl",
                sha256: "11",
            },
            Pinned {
                file: "a-1-cp312.whl",
                sha256: "22",
            },
        ];
        let text = requirements(&[Requirement {
            name: "a",
            version: "1",
            files: &FILES,
        }]);
        assert_eq!(
            text,
            "a==1 \\\n    --hash=sha256:11 \\\n    --hash=sha256:22\n"
        );
    }
}
