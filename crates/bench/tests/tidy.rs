//! Architecture invariants of `bench`, checked rather than only written down (after
//! rust-analyzer's `tidy.rs`): the top-level modules import each other without cycles, and
//! no function is longer than 120 lines. `cargo test -p bench --test tidy -- --nocapture`
//! prints the module map.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FN_LINES: usize = 120;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
}

/// The top-level module a file belongs to (`lib` for the crate root, `main` for the binary).
fn module_of(file: &Path) -> String {
    let rel = file.strip_prefix(src()).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

/// A line without its `//` comment and with string and char literals emptied.
fn code(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => break,
            '"' => {
                out.push('"');
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
                out.push('"');
            }
            '\'' => {
                // A char literal ('x', '\n', '{'), or a lifetime (kept as it is).
                let rest: String = chars.clone().take(3).collect();
                let lit = rest.starts_with('\\') || rest.chars().nth(1) == Some('\'');
                if lit {
                    while let Some(d) = chars.next() {
                        if d == '\\' {
                            chars.next();
                        } else if d == '\'' {
                            break;
                        }
                    }
                    out.push_str("''");
                } else {
                    out.push(c);
                }
            }
            _ => out.push(c),
        }
    }
    out
}

/// The identifiers that follow `prefix` in `line` (for an empty prefix: every identifier
/// followed by `::`).
fn referenced(line: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    if prefix.is_empty() {
        for (i, _) in line.match_indices("::") {
            let before = &line[..i];
            let name: String = before
                .chars()
                .rev()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            let start = i - name.len();
            let preceded = line[..start].ends_with("::");
            if !name.is_empty() && !preceded {
                out.push(name);
            }
        }
        return out;
    }
    let mut rest = line;
    while let Some(i) = rest.find(prefix) {
        let boundary = i == 0
            || !rest[..i]
                .chars()
                .last()
                .is_some_and(|c| c.is_alphanumeric() || c == '_');
        rest = &rest[i + prefix.len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if boundary && !name.is_empty() {
            out.push(name);
        }
    }
    out
}

/// The import graph between top-level modules: `crate::X` paths.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let from = module_of(&f);
        let entry = graph.entry(from.clone()).or_default();
        for line in std::fs::read_to_string(&f).unwrap().lines() {
            let line = code(line);
            // `crate::x` everywhere; in the crate root also the modules it declares
            // (`scenario::load`); in the binary `bench::x`.
            let mut prefixes = vec!["crate::", "bench::"];
            if from == "lib" {
                prefixes.push("");
            }
            for prefix in prefixes {
                for name in referenced(&line, prefix) {
                    let is_module = src().join(format!("{name}.rs")).is_file()
                        || src().join(&name).join("mod.rs").is_file();
                    let to = if is_module {
                        name
                    } else if prefix.is_empty() {
                        continue;
                    } else {
                        "lib".to_string()
                    };
                    if to != from && to != "main" {
                        entry.insert(to);
                    }
                }
            }
        }
    }
    graph
}

fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == n) {
            let mut cycle = path[i..].to_vec();
            cycle.push(n.to_string());
            return Some(cycle);
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn bench_modules_import_each_other_without_cycles() {
    let graph = module_graph();
    println!("bench's module map (module -> the modules it imports):");
    for (m, deps) in &graph {
        let list: Vec<&str> = deps.iter().map(String::as_str).collect();
        println!("  {m} -> {}", list.join(", "));
    }
    assert!(graph.contains_key("episode") && graph["runner"].contains("episode"));
    assert_eq!(find_cycle(&graph), None, "an import cycle between modules");
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(
        find_cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}

/// Every `fn` with its length in lines (from the `fn` line to its closing brace).
fn function_lengths(file: &Path) -> Vec<(usize, usize, String)> {
    let text = std::fs::read_to_string(file).unwrap();
    let lines: Vec<String> = text.lines().map(code).collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let t = t.strip_prefix("pub(crate) ").unwrap_or(t);
        let t = t.strip_prefix("pub ").unwrap_or(t);
        let t = t.strip_prefix("const ").unwrap_or(t);
        let Some(rest) = t.strip_prefix("fn ") else {
            continue;
        };
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut started) = (0i32, false);
        for (j, l2) in lines.iter().enumerate().skip(i) {
            if !started && l2.contains(';') && !l2.contains('{') {
                break;
            }
            for c in l2.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        started = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if started && depth <= 0 {
                out.push((j - i + 1, i + 1, name.clone()));
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_in_bench_is_longer_than_120_lines() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut long = Vec::new();
    let mut longest = (0, String::new());
    for f in &files {
        for (n, line, name) in function_lengths(f) {
            let at = format!("{}:{line} {name}", f.display());
            if n > longest.0 {
                longest = (n, at.clone());
            }
            if n > MAX_FN_LINES {
                long.push(format!("{n} lines: {at}"));
            }
        }
    }
    println!("longest function: {} lines, {}", longest.0, longest.1);
    assert!(longest.0 > 10, "the scan found functions");
    assert!(long.is_empty(), "{}", long.join("\n"));
}
