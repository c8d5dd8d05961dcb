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

/// Every table of figures in docs/evaluation.md is one that
/// `scripts/evaluate.sh` makes: it lies between the script's markers for
/// one of the tables the script knows, and its block opens with the stamp
/// of a full run (commit and date), not a quick look's nor a placeholder's.
/// The two tables that describe the set-up (the benches, the problems)
/// hold no figures and stand outside.
#[test]
fn every_table_in_the_evaluation_is_made_and_stamped_by_evaluate_sh() {
    let doc = repo("docs/evaluation.md");
    let script = repo("scripts/evaluate.sh");
    let known = script
        .lines()
        .find_map(|l| l.strip_prefix("tables=("))
        .and_then(|l| l.strip_suffix(')'))
        .expect("evaluate.sh lists its tables as tables=(...)");
    let known: Vec<&str> = known.split_whitespace().collect();
    let lines: Vec<&str> = doc.lines().collect();
    let mut block: Option<(&str, usize)> = None;
    let mut seen = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if let Some(rest) = line.strip_prefix("<!-- evaluate.sh: ") {
            let name = rest.trim_end_matches(" -->");
            assert!(
                known.contains(&name),
                "line {}: unknown table {name}",
                i + 1
            );
            block = Some((name, i));
            let stamp = lines[i + 1..]
                .iter()
                .find(|l| !l.trim().is_empty())
                .unwrap();
            assert!(
                stamp.starts_with("*Made by scripts/evaluate.sh at commit "),
                "table {name} (line {}) is not stamped by a full run: {stamp}",
                i + 1
            );
            seen.push(name);
            continue;
        }
        if line.starts_with("<!-- /evaluate.sh: ") {
            block = None;
            continue;
        }
        let is_table =
            line.starts_with('|') && lines.get(i + 1).is_some_and(|n| n.starts_with("|---"));
        let describes_set_up = line.starts_with("| table | bench |")
            || line.starts_with("| problem | what it tests |");
        if is_table && !describes_set_up {
            assert!(
                block.is_some(),
                "line {}: a table outside evaluate.sh's markers: {line}",
                i + 1
            );
        }
    }
    for name in &known {
        assert!(
            seen.contains(name),
            "evaluate.sh's table {name} is not in the doc"
        );
    }
}

/// The inline figure markers of `doc` (`<!-- fig NAME -->TEXT<!-- /fig -->`),
/// as (line, name, text).
fn marked_figures(doc: &str) -> Vec<(usize, String, String)> {
    let (open, close) = ("<!-- fig ", "<!-- /fig -->");
    let mut out = Vec::new();
    let mut rest = doc;
    let mut offset = 0;
    while let Some(i) = rest.find(open) {
        let after = &rest[i + open.len()..];
        let name_end = after
            .find(" -->")
            .expect("a marker's name ends with ` -->`");
        let name = &after[..name_end];
        let text_start = name_end + " -->".len();
        let text_end = after[text_start..]
            .find(close)
            .expect("every figure marker is closed")
            + text_start;
        let line = doc[..offset + i].matches('\n').count() + 1;
        out.push((
            line,
            name.to_string(),
            after[text_start..text_end].to_string(),
        ));
        let consumed = i + open.len() + text_end + close.len();
        offset += consumed;
        rest = &rest[consumed..];
    }
    out
}

/// The marked figures of `doc` that differ from `figures` (or that it does
/// not have), one line each.
fn drifted(path: &str, doc: &str, figures: &serde_json::Value) -> Vec<String> {
    marked_figures(doc)
        .into_iter()
        .filter_map(|(line, name, text)| match figures.get(&name) {
            Some(v) if v.as_str() == Some(text.as_str()) => None,
            Some(v) => Some(format!(
                "{path}:{line}: {name} says {text:?}, its table {v}"
            )),
            None => Some(format!("{path}:{line}: {name}: no such figure")),
        })
        .collect()
}

/// A figure that README or the evaluation's readings quote sits between
/// markers that `scripts/eval_tables.py write` fills from the figures its
/// tables' makers compute (`docs/evaluation/figures.json`), so the sentence
/// and the table come from the same data and a hand edit or a stale figure
/// fails here.
#[test]
fn every_marked_figure_is_its_tables() {
    let figures: serde_json::Value =
        serde_json::from_str(&repo("docs/evaluation/figures.json")).expect("figures.json parses");
    let mut wrong = Vec::new();
    let mut count = 0;
    for path in ["README.md", "docs/evaluation.md"] {
        let doc = repo(path);
        count += marked_figures(&doc).len();
        wrong.extend(drifted(path, &doc, &figures));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(
        count >= 8,
        "README's headline figures are marked ({count} markers)"
    );
}

#[test]
fn a_figure_that_differs_from_its_table_is_named() {
    let figures = serde_json::json!({ "results/x.median": "0.033 s" });
    let doc = "a\nit took <!-- fig results/x.median -->0.030 s<!-- /fig --> and \
               <!-- fig results/y -->1<!-- /fig -->; <!-- fig results/x.median -->0.033 s<!-- /fig -->\n\
               <!-- fig results/z -->2<!-- /fig -->\n";
    assert_eq!(
        drifted("R.md", doc, &figures),
        [
            "R.md:2: results/x.median says \"0.030 s\", its table \"0.033 s\"",
            "R.md:2: results/y: no such figure",
            "R.md:3: results/z: no such figure",
        ]
    );
}
