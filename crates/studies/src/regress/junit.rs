//! The gate's verdict for CI: `regress.junit.xml` (JUnit XML, which CI systems read as
//! test results) beside `regress.md` (the Markdown table the gate prints).
//!
//! One test suite, `regress`, with one test case per finding (a value that moved, a new or
//! missing one; a failure element where it fails the gate), and one test case for the
//! gated values that did not move at all.

use super::{Finding, GateVerdict};

/// XML's five escapes.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn case(f: &Finding) -> String {
    let name = escape(&format!("{} {}", f.cell, f.metric));
    let detail = escape(&format!(
        "{:?}: baseline {}, now {}{}{}",
        f.verdict,
        f.baseline,
        f.now,
        f.change
            .map(|c| format!(", change {:+.4} %", 100.0 * c))
            .unwrap_or_default(),
        f.allowed
            .map(|a| format!(", tolerance ±{a:.4e}"))
            .unwrap_or_default()
    ));
    if f.verdict.fails() {
        format!(
            "    <testcase classname=\"regress\" name=\"{name}\">\n      <failure message=\"{detail}\"/>\n    </testcase>\n"
        )
    } else {
        format!(
            "    <testcase classname=\"regress\" name=\"{name}\">\n      <system-out>{detail}</system-out>\n    </testcase>\n"
        )
    }
}

/// The JUnit XML of `outcome`.
pub fn render(outcome: &GateVerdict) -> String {
    let moved = outcome
        .findings
        .iter()
        .filter(|f| f.allowed.is_some())
        .count();
    let unchanged = outcome.gated.saturating_sub(moved);
    let tests = outcome.findings.len() + 1;
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite name=\"regress\" tests=\"{tests}\" failures=\"{}\">\n",
        outcome.failures()
    );
    for f in &outcome.findings {
        s.push_str(&case(f));
    }
    s.push_str(&format!(
        "    <testcase classname=\"regress\" name=\"{unchanged} gated values unchanged\"/>\n"
    ));
    s.push_str("  </testsuite>\n</testsuites>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regress::Verdict;

    /// A failing finding gets a failure element, a passing one none; names are escaped;
    /// the counts add up.
    #[test]
    fn the_junit_names_each_finding_and_fails_the_failures() {
        let f = |metric: &str, verdict| Finding {
            cell: "cell<a&b>".into(),
            metric: metric.into(),
            baseline: "1.0".into(),
            now: "2.0".into(),
            verdict,
            change: Some(1.0),
            allowed: Some(0.1),
        };
        let outcome = GateVerdict {
            findings: vec![
                f("force_rmse", Verdict::Worse),
                f("coverage", Verdict::Better),
            ],
            cells: 1,
            gated: 5,
        };
        let xml = render(&outcome);
        assert!(xml.contains("tests=\"3\" failures=\"1\""), "{xml}");
        assert_eq!(xml.matches("<failure ").count(), 1, "{xml}");
        assert!(
            xml.contains("name=\"cell&lt;a&amp;b&gt; force_rmse\""),
            "{xml}"
        );
        assert!(xml.contains("3 gated values unchanged"), "{xml}");
        assert!(!xml.contains("<a&b>"), "{xml}");
    }
}
