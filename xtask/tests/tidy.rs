//! Architecture invariants of the whole workspace, checked rather than only written down
//! (after rust-analyzer's `tidy.rs`). Every crate (`crates/*`, `xtask`) is parsed with
//! `syn`, so every function counts whatever its visibility (`pub`, `pub(crate)`,
//! `pub(super)`, `pub(in …)`, private, in an `impl` or a trait):
//! - no product function (under `src/`, outside `#[cfg(test)]`) is longer than
//!   [`MAX_PRODUCT_FN_LINES`], and no test function longer than [`MAX_TEST_FN_LINES`];
//! - in every crate the top-level modules import each other without cycles.
//!
//! `cargo test -p xtask --test tidy -- --nocapture` prints each crate's module map and
//! its longest function.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use proc_macro2::{TokenStream, TokenTree};
use syn::visit::Visit;

/// The longest a product function may be, from its `fn` line to its closing brace.
const MAX_PRODUCT_FN_LINES: usize = 100;
/// The longest a test function may be (a scenario set up, run and judged in one place).
const MAX_TEST_FN_LINES: usize = 120;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every crate of the workspace: (name, its folder).
fn crates() -> Vec<(String, PathBuf)> {
    let mut out: Vec<(String, PathBuf)> = std::fs::read_dir(workspace().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("Cargo.toml").is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    out.push(("xtask".into(), workspace().join("xtask")));
    out.sort();
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
}

fn parse(file: &Path) -> syn::File {
    let text = std::fs::read_to_string(file).unwrap();
    syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

/// A function and its length.
#[derive(Debug, Clone)]
struct Function {
    lines: usize,
    at: String,
    test: bool,
}

fn is_cfg_test(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        a.path().is_ident("test")
            || (a.path().is_ident("cfg") && a.parse_args::<syn::Ident>().is_ok_and(|i| i == "test"))
    })
}

/// Collects every function with a body: free, in an `impl`, a trait's default, nested.
struct Functions<'a> {
    file: &'a Path,
    test: bool,
    out: Vec<Function>,
}

impl Functions<'_> {
    fn record(&mut self, name: &syn::Ident, start: usize, end: usize, test: bool) {
        self.out.push(Function {
            lines: end - start + 1,
            at: format!("{}:{start} {name}", self.file.display()),
            test: self.test || test,
        });
    }
}

impl<'ast> Visit<'ast> for Functions<'_> {
    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        let outer = self.test;
        self.test |= is_cfg_test(&m.attrs);
        syn::visit::visit_item_mod(self, m);
        self.test = outer;
    }

    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        let start = f.sig.fn_token.span.start().line;
        let end = f.block.brace_token.span.close().end().line;
        self.record(&f.sig.ident, start, end, is_cfg_test(&f.attrs));
        syn::visit::visit_item_fn(self, f);
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        let start = f.sig.fn_token.span.start().line;
        let end = f.block.brace_token.span.close().end().line;
        self.record(&f.sig.ident, start, end, is_cfg_test(&f.attrs));
        syn::visit::visit_impl_item_fn(self, f);
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if let Some(body) = &f.default {
            let start = f.sig.fn_token.span.start().line;
            let end = body.brace_token.span.close().end().line;
            self.record(&f.sig.ident, start, end, is_cfg_test(&f.attrs));
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

/// Every function of a crate; those under `tests/`, `benches/` and `examples/` are test code.
fn functions(dir: &Path) -> Vec<Function> {
    let mut out = Vec::new();
    for (sub, test) in [
        ("src", false),
        ("tests", true),
        ("benches", true),
        ("examples", true),
    ] {
        let mut files = Vec::new();
        rust_files(&dir.join(sub), &mut files);
        for f in files {
            let mut v = Functions {
                file: &f,
                test,
                out: Vec::new(),
            };
            v.visit_file(&parse(&f));
            out.extend(v.out);
        }
    }
    out
}

/// The top-level modules of a crate (`src/X.rs`, `src/X/mod.rs`) and its root file.
fn modules(src: &Path) -> (BTreeSet<String>, PathBuf) {
    let mut names = BTreeSet::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if (p.is_file() && p.extension().is_some_and(|x| x == "rs")) || p.join("mod.rs").is_file() {
            names.insert(name);
        }
    }
    let root = if src.join("lib.rs").is_file() {
        "lib"
    } else {
        "main"
    };
    names.remove("lib");
    names.remove("main");
    (names, src.join(format!("{root}.rs")))
}

/// The module of an item the root re-exports from another crate.
const EXTERN: &str = "<extern>";

/// The items the crate's root re-exports (`pub use module::Item;`), by the module that
/// defines them: `crate::Item` elsewhere is an import of that module, not of the root.
fn reexports(root: &syn::File, modules: &BTreeSet<String>) -> BTreeMap<String, String> {
    fn walk(
        t: &syn::UseTree,
        module: Option<&str>,
        modules: &BTreeSet<String>,
        out: &mut BTreeMap<String, String>,
    ) {
        match t {
            syn::UseTree::Path(p) if p.ident == "crate" => walk(&p.tree, module, modules, out),
            syn::UseTree::Path(p) => {
                let m = module.map(str::to_string).or_else(|| {
                    modules
                        .contains(&p.ident.to_string())
                        .then(|| p.ident.to_string())
                });
                walk(&p.tree, m.as_deref(), modules, out);
            }
            syn::UseTree::Name(n) => {
                if let Some(m) = module {
                    out.insert(n.ident.to_string(), m.to_string());
                }
            }
            syn::UseTree::Rename(r) => {
                if let Some(m) = module {
                    out.insert(r.rename.to_string(), m.to_string());
                }
            }
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    walk(t, module, modules, out);
                }
            }
            syn::UseTree::Glob(_) => {}
        }
    }
    let mut out = BTreeMap::new();
    for item in &root.items {
        if let syn::Item::Use(u) = item {
            walk(&u.tree, None, modules, &mut out);
        }
    }
    out
}

/// The modules one file names: `crate::X` paths (in `use` trees, in code, and inside
/// macro calls' tokens), and in the crate's root file also bare `X::` paths.
struct Imports<'a> {
    modules: &'a BTreeSet<String>,
    reexports: &'a BTreeMap<String, String>,
    root: bool,
    out: BTreeSet<String>,
}

impl Imports<'_> {
    /// `crate::name` names the module `name`, or the root for an item the root defines.
    fn crate_path(&mut self, name: &str) {
        if self.modules.contains(name) {
            self.out.insert(name.to_string());
        } else if let Some(m) = self.reexports.get(name) {
            if m != EXTERN {
                self.out.insert(m.clone());
            }
        } else {
            self.out.insert("<root>".to_string());
        }
    }

    fn tokens(&mut self, tokens: TokenStream) {
        let trees: Vec<TokenTree> = tokens.into_iter().collect();
        for (i, t) in trees.iter().enumerate() {
            match t {
                TokenTree::Group(g) => self.tokens(g.stream()),
                TokenTree::Ident(id) if id == "crate" => {
                    if let (Some(TokenTree::Punct(a)), Some(TokenTree::Ident(name))) =
                        (trees.get(i + 1), trees.get(i + 3))
                    {
                        if a.as_char() == ':' {
                            self.crate_path(&name.to_string());
                        }
                    }
                }
                // In the root, a bare `module::item` inside a macro call is an import too
                // (`json!({ "build": sweep::build_fingerprint() })`), unless it is the tail of
                // a longer path (`other_crate::module::item`).
                TokenTree::Ident(id) if self.root && self.modules.contains(&id.to_string()) => {
                    let followed = matches!(trees.get(i + 1), Some(TokenTree::Punct(a)) if a.as_char() == ':')
                        && matches!(trees.get(i + 2), Some(TokenTree::Punct(b)) if b.as_char() == ':');
                    let preceded = i >= 1
                        && matches!(&trees[i - 1], TokenTree::Punct(p) if p.as_char() == ':');
                    if followed && !preceded {
                        self.out.insert(id.to_string());
                    }
                }
                _ => {}
            }
        }
    }

    fn use_tree(&mut self, tree: &syn::UseTree, after_crate: bool) {
        match tree {
            syn::UseTree::Path(p) if p.ident == "crate" => self.use_tree(&p.tree, true),
            syn::UseTree::Path(p) if after_crate => self.crate_path(&p.ident.to_string()),
            syn::UseTree::Path(p) if self.root && self.modules.contains(&p.ident.to_string()) => {
                self.out.insert(p.ident.to_string());
            }
            syn::UseTree::Name(n) if after_crate => self.crate_path(&n.ident.to_string()),
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    self.use_tree(t, after_crate);
                }
            }
            _ => {}
        }
    }
}

impl<'ast> Visit<'ast> for Imports<'_> {
    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segs: Vec<String> = p.segments.iter().map(|s| s.ident.to_string()).collect();
        match segs.as_slice() {
            [first, second, ..] if first == "crate" => self.crate_path(second),
            [first, _, ..] if self.root && self.modules.contains(first) => {
                self.out.insert(first.clone());
            }
            _ => {}
        }
        syn::visit::visit_path(self, p);
    }

    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        // The root's `use` items re-export (a facade, see `reexports`); elsewhere a `use`
        // is an import.
        if !self.root {
            self.use_tree(&u.tree, false);
        }
    }

    fn visit_macro(&mut self, m: &'ast syn::Macro) {
        self.tokens(m.tokens.clone());
        syn::visit::visit_macro(self, m);
    }
}

/// The import graph between a crate's top-level modules (`<root>`: its lib.rs or main.rs).
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let (modules, root_file) = modules(src);
    let reexports = reexports(&parse(&root_file), &modules);
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let from = first.trim_end_matches(".rs").to_string();
        let from = if f == root_file {
            "<root>".to_string()
        } else if modules.contains(&from) {
            from
        } else {
            // A second binary's root (bench's main.rs): it uses the library from outside.
            continue;
        };
        let mut v = Imports {
            modules: &modules,
            reexports: &reexports,
            root: from == "<root>",
            out: BTreeSet::new(),
        };
        v.visit_file(&parse(&f));
        v.out.remove(&from);
        graph.entry(from).or_default().extend(v.out);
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
fn every_crates_modules_import_each_other_without_cycles() {
    let mut cycles = Vec::new();
    for (name, dir) in crates() {
        let graph = module_graph(&dir.join("src"));
        println!("{name}'s module map (module -> the modules it imports):");
        for (m, deps) in &graph {
            let list: Vec<&str> = deps.iter().map(String::as_str).collect();
            println!("  {m} -> {}", list.join(", "));
        }
        if name == "harness" {
            assert!(
                graph["runner"].contains("episode"),
                "the scan finds imports"
            );
        }
        if let Some(c) = find_cycle(&graph) {
            cycles.push(format!("{name}: {}", c.join(" -> ")));
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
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

/// The scan sees what a text scan missed: a `pub(super)` function, a method, a trait's
/// default body, a test module's function, and the `crate::` paths inside a macro call.
#[test]
fn the_scans_see_every_visibility_and_macro_paths() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.rs");
    let text =
        "pub(super) fn a() {\n}\nstruct S;\nimpl S {\n    pub(in crate::m) fn b(&self) {\n        \
        format!(\"{}\", crate::other::f());\n    }\n}\ntrait T {\n    fn c() {\n    }\n}\n\
        #[cfg(test)]\nmod tests {\n    fn d() {}\n}\n";
    std::fs::write(&f, text).unwrap();
    let mut v = Functions {
        file: &f,
        test: false,
        out: Vec::new(),
    };
    v.visit_file(&parse(&f));
    let found: Vec<(usize, bool)> = v.out.iter().map(|f| (f.lines, f.test)).collect();
    assert_eq!(found, vec![(2, false), (3, false), (2, false), (1, true)]);
    let modules: BTreeSet<String> = ["other".to_string()].into();
    let mut i = Imports {
        modules: &modules,
        reexports: &BTreeMap::new(),
        root: false,
        out: BTreeSet::new(),
    };
    i.visit_file(&parse(&f));
    assert!(i.out.contains("other"), "{:?}", i.out);
    // In a root file, a bare module path inside a macro (the cycle issue 31 found:
    // `json!({ "build": sweep::build_fingerprint() })`), but not another crate's path.
    let root = dir.path().join("lib.rs");
    std::fs::write(
        &root,
        "fn r() -> String {\n    format!(\"{} {}\", sweep::f(), ext::other::g())\n}\n",
    )
    .unwrap();
    let modules: BTreeSet<String> = ["sweep".to_string(), "other".to_string()].into();
    let mut i = Imports {
        modules: &modules,
        reexports: &BTreeMap::new(),
        root: true,
        out: BTreeSet::new(),
    };
    i.visit_file(&parse(&root));
    assert_eq!(i.out, BTreeSet::from(["sweep".to_string()]));
}

/// The `Result<_, String>` types in product code (under `src/`, outside `#[cfg(test)]`):
/// an error is a type with its source, never a string.
struct StringErrors<'a> {
    file: &'a Path,
    out: Vec<String>,
}

impl<'ast> Visit<'ast> for StringErrors<'_> {
    fn visit_path_segment(&mut self, seg: &'ast syn::PathSegment) {
        if seg.ident == "Result" {
            if let syn::PathArguments::AngleBracketed(a) = &seg.arguments {
                let types: Vec<&syn::Type> = a
                    .args
                    .iter()
                    .filter_map(|g| match g {
                        syn::GenericArgument::Type(t) => Some(t),
                        _ => None,
                    })
                    .collect();
                if let [_, syn::Type::Path(e)] = types.as_slice() {
                    if e.path.segments.last().is_some_and(|l| l.ident == "String") {
                        let line = seg.ident.span().start().line;
                        self.out.push(format!("{}:{line}", self.file.display()));
                    }
                }
            }
        }
        syn::visit::visit_path_segment(self, seg);
    }

    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        if !is_cfg_test(&m.attrs) {
            syn::visit::visit_item_mod(self, m);
        }
    }
}

fn string_errors(file: &Path) -> Vec<String> {
    let mut v = StringErrors {
        file,
        out: Vec::new(),
    };
    v.visit_file(&parse(file));
    v.out
}

#[test]
fn no_product_code_returns_a_string_as_its_error() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.rs");
    std::fs::write(
        &f,
        "type R = Result<(), String>;\nfn a() -> Result<u8, std::string::String> { Ok(1) }\n\
         fn b() -> Result<u8, E> { Ok(1) }\n#[cfg(test)]\nmod tests {\n    fn c() -> Result<(), String> { Ok(()) }\n}\n",
    )
    .unwrap();
    assert_eq!(
        string_errors(&f).len(),
        2,
        "the scan sees an alias and a full path"
    );
    let mut found = Vec::new();
    for (_, dir) in crates() {
        let mut files = Vec::new();
        rust_files(&dir.join("src"), &mut files);
        for f in files {
            found.extend(string_errors(&f));
        }
    }
    assert!(
        found.is_empty(),
        "Result<_, String> in product code:\n{}",
        found.join("\n")
    );
}

#[test]
fn no_function_is_longer_than_its_limit_in_any_crate() {
    let mut long = Vec::new();
    for (name, dir) in crates() {
        let fns = functions(&dir);
        assert!(fns.len() > 10, "{name}: the scan found functions");
        for test in [false, true] {
            let limit = if test {
                MAX_TEST_FN_LINES
            } else {
                MAX_PRODUCT_FN_LINES
            };
            let kind = if test { "test" } else { "product" };
            if let Some(f) = fns
                .iter()
                .filter(|f| f.test == test)
                .max_by_key(|f| f.lines)
            {
                println!(
                    "{name}: longest {kind} function {} lines, {}",
                    f.lines, f.at
                );
            }
            for f in fns.iter().filter(|f| f.test == test && f.lines > limit) {
                long.push(format!(
                    "{} lines ({kind}, limit {limit}): {}",
                    f.lines, f.at
                ));
            }
        }
    }
    assert!(long.is_empty(), "{}", long.join("\n"));
}
