//! What the xtask asks of the machine before installing a system package: root, apt.

use std::process::Command;

use anyhow::anyhow;

/// Whether this process runs as root.
pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Whether `apt-get` is here.
pub fn has_apt() -> bool {
    Command::new("apt-get")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Installs Debian packages with apt-get (updating the package lists once if the first
/// try fails: a fresh machine may have none).
pub fn apt_install(packages: &[&str]) -> anyhow::Result<()> {
    let install = || {
        Command::new("apt-get")
            .args(["install", "-y", "-q"])
            .args(packages)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    };
    if install() {
        return Ok(());
    }
    let _ = Command::new("apt-get").args(["update", "-q"]).status();
    if install() {
        Ok(())
    } else {
        Err(anyhow!("apt-get could not install {}", packages.join(" ")))
    }
}
