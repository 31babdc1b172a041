//! docs/sensing.md's table of the realistic preset states the code's numbers: each row is
//! written here from `SensingConfig::realistic()` and must appear in the doc, so a changed
//! noise level, rate or latency cannot leave its documented value behind.

use std::path::Path;

use world_model::sensors::SensingConfig;

/// The doc's row that starts with `| model |`.
fn row<'a>(doc: &'a str, model: &str) -> &'a str {
    let start = format!("| {model} |");
    doc.lines()
        .find(|line| line.starts_with(&start))
        .unwrap_or_else(|| panic!("docs/sensing.md has no row `{start}`"))
}

/// `1/N` for a quantity the doc writes as a fraction of one.
fn reciprocal(x: f64) -> String {
    let n = (1.0 / x).round();
    assert!(
        (1.0 / n - x).abs() < 1e-12 * x,
        "{x} is not 1/n; write the doc's figure another way"
    );
    format!("1/{n}")
}

#[test]
fn the_realistic_preset_table_states_the_presets_numbers() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/sensing.md"),
    )
    .expect("docs/sensing.md");
    let s = SensingConfig::realistic();
    let (w, p) = (s.wrist, s.perception);
    let bits = (std::f64::consts::TAU / s.encoders.resolution_rad).log2();
    assert!(
        (bits - bits.round()).abs() < 1e-9,
        "encoder step is not 2 pi / 2^n"
    );
    let ticks = [
        "same tick",
        "one control tick late",
        "two control ticks late",
    ];
    let expected = [
        (
            "wrist F/T noise",
            format!(
                "{} N, {} N m per axis (sd)",
                reciprocal(w.noise_force_n),
                reciprocal(w.noise_torque_nm)
            ),
        ),
        (
            "wrist resolution",
            format!(
                "{} N, {} N m",
                reciprocal(w.resolution_force_n),
                reciprocal(w.resolution_torque_nm)
            ),
        ),
        (
            "wrist bias",
            format!(
                "{} N, {} N m per axis (sd, drawn once per run)",
                w.bias_force_n, w.bias_torque_nm
            ),
        ),
        (
            "wrist drift",
            format!(
                "random walk {} N/sqrt(s), {:e} N m/sqrt(s)",
                w.drift_force_n_per_sqrt_s, w.drift_torque_nm_per_sqrt_s
            ),
        ),
        (
            "wrist rate, latency",
            format!("{} Hz (every tick), {} ms", w.rate_hz, w.latency_ms),
        ),
        (
            "surface pose",
            format!(
                "{} mm, {} deg per axis (sd) at {} Hz, {} ms late; velocity by finite \
                 difference over {} samples ({} ms)",
                p.noise_mm,
                p.noise_deg,
                p.rate_hz,
                p.latency_ms,
                p.velocity_window,
                p.velocity_window as f64 * 1000.0 / p.rate_hz
            ),
        ),
        (
            "tracker calibration error, occlusions",
            format!("none ({} mm, {} deg, no occlusions)", p.bias_mm, p.bias_deg),
        ),
        ("joint encoders", format!("2 pi / 2^{} rad", bits.round())),
        (
            "torque command",
            format!("applied {}", ticks[s.command_delay_ticks]),
        ),
    ];
    assert_eq!(
        p.dropout_rate_hz, 0.0,
        "the table says the preset has no occlusions"
    );
    let wrong: Vec<String> = expected
        .iter()
        .filter(|(model, text)| !row(&doc, model).contains(text.as_str()))
        .map(|(model, text)| format!("row `{model}` does not say \"{text}\""))
        .collect();
    assert!(wrong.is_empty(), "docs/sensing.md:\n{}", wrong.join("\n"));
}
