//! What a result was computed by: the running build's fingerprint, which a run's
//! `run.json` and a sweep cell's `inputs.toml` record, and the stable hash behind it.

/// The running build: a hash of this executable's bytes, read once. A cell records it, so
/// a cell computed by another build of the code (a changed controller, another default) is
/// run again instead of being reused; a binary that cannot be read is `unknown`.
pub fn build_fingerprint() -> &'static str {
    static FINGERPRINT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    FINGERPRINT.get_or_init(|| match std::env::current_exe().and_then(std::fs::read) {
        Ok(bytes) => format!("{:016x} ({} bytes)", fnv1a(&bytes), bytes.len()),
        Err(_) => "unknown".into(),
    })
}

/// FNV-1a (64 bit) of `bytes`: a stable hash for names and fingerprints.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
