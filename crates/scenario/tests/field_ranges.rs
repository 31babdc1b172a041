//! A field's range is declared once, in its table's `BOUNDS`; the field's doc comment
//! states the same interval in the same notation (`Range (0, 50] N`), and this test holds
//! the two together: a range changed in one place and not the other fails here.

use std::collections::BTreeMap;
use std::path::Path;

use controllers::field::Bound;

/// Every field's doc comment in the `struct`s of `file`, by field name.
fn field_docs(file: &str) -> BTreeMap<String, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let parsed = syn::parse_file(&text).unwrap();
    let mut out = BTreeMap::new();
    for item in parsed.items {
        let syn::Item::Struct(s) = item else { continue };
        for f in s.fields {
            let Some(name) = f.ident else { continue };
            let doc: Vec<String> = f
                .attrs
                .iter()
                .filter(|a| a.path().is_ident("doc"))
                .filter_map(|a| match &a.meta {
                    syn::Meta::NameValue(nv) => match &nv.value {
                        syn::Expr::Lit(syn::ExprLit {
                            lit: syn::Lit::Str(s),
                            ..
                        }) => Some(s.value().trim().to_string()),
                        _ => None,
                    },
                    _ => None,
                })
                .collect();
            out.insert(name.to_string(), doc.join(" "));
        }
    }
    out
}

/// Each bound's interval appears in its field's doc, for every table whose fields the
/// scenario file names directly (the task tables and the shared ones).
fn check<T>(bounds: &[Bound<T>], file: &str, wrong: &mut Vec<String>) -> usize {
    let docs = field_docs(file);
    for b in bounds {
        let leaf = b.field.rsplit('.').next().unwrap();
        let name = leaf.split('[').next().unwrap();
        let doc = docs.get(name).map_or("", String::as_str);
        if !doc.contains(&b.range.to_string()) {
            wrong.push(format!(
                "{}: declared {}, its doc says: {doc}",
                b.field, b.range
            ));
        }
    }
    bounds.len()
}

#[test]
fn every_fields_doc_states_its_declared_range() {
    use scenario::tables as t;
    use scenario::task::{press, wiping};
    let mut wrong = Vec::new();
    let n = check(
        wiping::BOUNDS,
        "crates/controllers/src/wiping/config.rs",
        &mut wrong,
    ) + check(press::BOUNDS, "crates/controllers/src/press.rs", &mut wrong)
        + check(t::SCENE_BOUNDS, "crates/scenario/src/tables.rs", &mut wrong)
        + check(
            t::SURFACE_BOUNDS,
            "crates/scenario/src/tables.rs",
            &mut wrong,
        )
        + check(
            t::IMPEDANCE_BOUNDS,
            "crates/scenario/src/tables.rs",
            &mut wrong,
        )
        + check(t::WRIST_BOUNDS, "crates/scenario/src/tables.rs", &mut wrong)
        + check(
            scenario::holder::HOLDER_BOUNDS,
            "crates/scenario/src/holder.rs",
            &mut wrong,
        )
        + check(
            scenario::task::handover::BOUNDS,
            "crates/controllers/src/handover.rs",
            &mut wrong,
        );
    assert!(n > 60, "{n} bounds checked");
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
