//! The docs show code that is compiled and run: the worked example of a
//! third-party planner in `docs/third-party-planner.md` is, character for
//! character, `examples/third-party-planner/src/main.rs`, the crate CI
//! builds and runs outside the workspace (`scripts/check.sh`).

use std::path::PathBuf;

fn repo(path: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The fenced blocks of `lang` in `markdown`, in order.
fn blocks(markdown: &str, lang: &str) -> Vec<String> {
    let open = format!("```{lang}\n");
    let mut out = Vec::new();
    let mut rest = markdown;
    while let Some(i) = rest.find(&open) {
        let body = &rest[i + open.len()..];
        let end = body.find("```\n").expect("a closed block");
        out.push(body[..end].to_string());
        rest = &body[end..];
    }
    out
}

#[test]
fn the_third_party_planner_doc_shows_the_example_crate_exactly() {
    let doc = repo("docs/third-party-planner.md");
    let code = repo("examples/third-party-planner/src/main.rs");
    let rust = blocks(&doc, "rust");
    assert_eq!(rust.len(), 1, "one Rust block: the whole crate");
    assert!(
        rust[0] == code,
        "docs/third-party-planner.md differs from examples/third-party-planner/src/main.rs"
    );
    // The dependencies it shows are the example's, from crates.io.
    let manifest = repo("examples/third-party-planner/Cargo.toml");
    for dep in ["quadplan-core", "quadplan-builtin"] {
        assert!(blocks(&doc, "toml")[0].contains(&format!("{dep} = \"0.1\"")));
        assert!(manifest.contains(&format!("{dep} = {{ path = ")), "{dep}");
    }
    // Its own workspace: built as a crate outside quadplan's.
    assert!(manifest.lines().any(|l| l.trim() == "[workspace]"));
}
