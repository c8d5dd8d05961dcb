//! ARCHITECTURE.md stays short and true: at most [`MAX_LINES`] lines, every
//! path it writes in backticks (or links to) exists in the repository, and
//! every code name it writes in backticks (a type, trait, module, function,
//! constant, macro, field or variant, alone or as a `::` path; a test's
//! name) is defined somewhere in `crates/*/src`, `crates/*/tests` or
//! `tests/`. A rename that leaves the document behind
//! fails here, naming the line.
//!
//! What counts as what, for a span between backticks:
//!
//! * a **path** when its first word contains `/` or ends in `.rs`, `.toml`,
//!   `.md`, `.py`, `.sh` or `.txt` (an `#anchor` is cut off): it must exist
//!   relative to the repository root;
//! * a **crate** when it is `quadplan` or `quadplan-…`: a package or binary
//!   name of a `Cargo.toml` under `crates/` or `tests/`;
//! * a **code name** when it is identifiers joined by `::`, optionally
//!   followed by `!` or `()`: each identifier must be defined (see
//!   [`Definitions`]);
//! * anything else (a command line, a formula, a TOML table, a registry
//!   name such as `global-local`) is prose and not checked.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The most lines ARCHITECTURE.md may have.
const MAX_LINES: usize = 350;

/// Code-name-like spans that are not names in the code, each with why.
/// Keep this short: prefer writing a real name or leaving the backticks off.
const NOT_CODE: &[(&str, &str)] = &[];

/// Extensions that make a span a path.
const PATH_EXTENSIONS: [&str; 6] = [".rs", ".toml", ".md", ".py", ".sh", ".txt"];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The backticked spans outside fenced code blocks, each with its line
/// (from 1); a span broken over two lines is joined with a space.
fn spans(doc: &str) -> Vec<(usize, String)> {
    let mut prose = String::new();
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            prose.push('\n');
            continue;
        }
        if !fenced {
            prose.push_str(line);
        }
        prose.push('\n');
    }
    let mut out = Vec::new();
    let mut rest = prose.as_str();
    let mut line = 1;
    while let Some(open) = rest.find('`') {
        line += rest[..open].matches('\n').count();
        let after = &rest[open + 1..];
        let Some(close) = after.find('`') else {
            break;
        };
        let span = &after[..close];
        out.push((line, span.split_whitespace().collect::<Vec<_>>().join(" ")));
        line += span.matches('\n').count();
        rest = &after[close + 1..];
    }
    out
}

/// The relative targets of the Markdown links `[text](target)`, with their
/// lines, anchors cut off; web addresses and in-page anchors are left out.
fn link_targets(doc: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in doc.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else {
                break;
            };
            let target = after[..end].split('#').next().unwrap_or("");
            if !target.is_empty() && !target.contains("://") {
                out.push((i + 1, target.to_string()));
            }
            rest = &after[end + 1..];
        }
    }
    out
}

/// What a backticked span is taken for.
#[derive(Debug, PartialEq)]
enum Kind {
    Path(String),
    Crate(String),
    Name(Vec<String>),
    Prose,
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn classify(span: &str) -> Kind {
    let first = span.split_whitespace().next().unwrap_or("");
    if first.contains('/') || PATH_EXTENSIONS.iter().any(|e| first.ends_with(e)) {
        let path = first.split('#').next().unwrap_or(first);
        return Kind::Path(path.to_string());
    }
    if span == "quadplan"
        || span
            .strip_prefix("quadplan-")
            .is_some_and(|r| !r.is_empty() && r.split('-').all(is_identifier))
    {
        return Kind::Crate(span.to_string());
    }
    let name = span
        .strip_suffix("()")
        .or_else(|| span.strip_suffix('!'))
        .unwrap_or(span);
    let parts: Vec<String> = name.split("::").map(str::to_string).collect();
    if parts.iter().all(|p| is_identifier(p)) {
        Kind::Name(parts)
    } else {
        Kind::Prose
    }
}

/// Every name defined in some source: items (`struct`, `enum`, `trait`,
/// `type`, `union`, `mod`, `fn`, `const`, `static`, `macro_rules!`), `pub`
/// fields (a settings table's parameters among them), enum variants,
/// module files and directories, and the crates' library names.
#[derive(Default)]
struct Definitions(BTreeSet<String>);

impl Definitions {
    /// Reads one source file's definitions.
    fn add_source(&mut self, text: &str) {
        const ITEMS: [&str; 9] = [
            "struct", "enum", "trait", "type", "union", "mod", "fn", "const", "static",
        ];
        let mut enum_indent: Option<usize> = None;
        for line in text.lines() {
            let trimmed = line.trim_start();
            let indent = line.len() - trimmed.len();
            if let Some(at) = enum_indent {
                if indent <= at && trimmed.starts_with('}') {
                    enum_indent = None;
                } else if indent == at + 4 {
                    let word: String = trimmed
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if word.starts_with(|c: char| c.is_ascii_uppercase()) {
                        self.0.insert(word);
                    }
                }
            }
            let words: Vec<&str> = trimmed
                .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '!'))
                .filter(|w| !w.is_empty())
                .collect();
            for pair in words.windows(2) {
                if ITEMS.contains(&pair[0]) || pair[0] == "macro_rules!" {
                    self.0.insert(pair[1].to_string());
                    if pair[0] == "enum" && trimmed.ends_with('{') {
                        enum_indent = Some(indent);
                    }
                }
            }
            // A public field: `pub name: Type` (also `pub(crate) name:`).
            if let Some(rest) = trimmed.strip_prefix("pub") {
                let rest = rest
                    .strip_prefix('(')
                    .and_then(|r| r.split_once(')'))
                    .map_or(rest, |(_, r)| r);
                if let Some((name, _)) = rest.trim_start().split_once(':')
                    && is_identifier(name)
                {
                    self.0.insert(name.to_string());
                }
            }
        }
    }

    /// Every definition under `crates/*/src`, `crates/*/tests` and
    /// `tests/`, and the crates' names.
    fn of_repository(root: &Path) -> Self {
        let mut defs = Self::default();
        for krate in read_dir(&root.join("crates")) {
            defs.add_tree(&krate.join("src"));
            defs.add_tree(&krate.join("tests"));
        }
        defs.add_tree(&root.join("tests"));
        for name in package_names(root) {
            defs.0.insert(name.replace('-', "_"));
        }
        defs
    }

    fn add_tree(&mut self, dir: &Path) {
        if !dir.is_dir() {
            return;
        }
        for path in read_dir(dir) {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            if path.is_dir() {
                self.0.insert(stem.to_string());
                self.add_tree(&path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                self.0.insert(stem.to_string());
                let text = std::fs::read_to_string(&path).expect("readable source");
                self.add_source(&text);
            }
        }
    }

    fn defines(&self, name: &str) -> bool {
        self.0.contains(name)
    }
}

fn read_dir(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    out.sort();
    out
}

/// Package and binary names of every `Cargo.toml` under `crates/` and of
/// `tests/Cargo.toml`.
fn package_names(root: &Path) -> BTreeSet<String> {
    let mut manifests: Vec<PathBuf> = read_dir(&root.join("crates"))
        .into_iter()
        .map(|c| c.join("Cargo.toml"))
        .collect();
    manifests.push(root.join("tests/Cargo.toml"));
    let mut names = BTreeSet::new();
    for manifest in manifests {
        let text = std::fs::read_to_string(&manifest)
            .unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
        let mut section = "";
        for line in text.lines() {
            let line = line.trim();
            if line.starts_with('[') {
                section = line;
            } else if (section == "[package]" || section == "[[bin]]")
                && let Some(value) = line.strip_prefix("name = ")
            {
                names.insert(value.trim_matches('"').to_string());
            }
        }
    }
    names
}

/// Every statement of `doc` that does not hold: `line N: what`.
fn problems(doc: &str, root: &Path, defs: &Definitions, crates: &BTreeSet<String>) -> Vec<String> {
    let mut out = Vec::new();
    for (line, span) in spans(doc) {
        if NOT_CODE.iter().any(|(s, _)| *s == span) {
            continue;
        }
        match classify(&span) {
            Kind::Path(p) if !root.join(&p).exists() => {
                out.push(format!("line {line}: `{span}`: no such path {p}"));
            }
            Kind::Crate(c) if !crates.contains(&c) => {
                out.push(format!("line {line}: `{span}`: no package or binary {c}"));
            }
            Kind::Name(parts) => {
                for part in parts.iter().filter(|p| !defs.defines(p)) {
                    out.push(format!(
                        "line {line}: `{span}`: {part} is defined nowhere in the crates or tests"
                    ));
                }
            }
            _ => {}
        }
    }
    for (line, target) in link_targets(doc) {
        if !root.join(&target).exists() {
            out.push(format!(
                "line {line}: link to {target}, which does not exist"
            ));
        }
    }
    out
}

fn too_long(doc: &str) -> Option<String> {
    let n = doc.lines().count();
    (n > MAX_LINES).then(|| format!("{n} lines, more than {MAX_LINES}"))
}

#[test]
fn the_checker_refuses_a_made_up_name_path_crate_and_link_and_too_many_lines() {
    let root = repo();
    let defs = Definitions::of_repository(&root);
    let crates = package_names(&root);
    let doc = "# T\n\nA `Planner` with `quadplan_core::Termination`, `settings_table!`,\n\
               `PlanStatus::Solved`, `LocalSettings::quasi_newton`, `quadplan-core`,\n\
               `crates/core/src/motion.rs`, `--param NAME=VALUE` and [a](docs/flying.md#x).\n\
               But `NoSuchTypeAnywhere`, `quadplan_core::NotATrait`, `crates/nowhere/x.rs`,\n\
               `quadplan-nothing` and [b](docs/nowhere.md).\n\
               ```text\n`InsideAFence` is not read\n```\n";
    let found = problems(doc, &root, &defs, &crates);
    assert_eq!(
        found,
        [
            "line 6: `NoSuchTypeAnywhere`: NoSuchTypeAnywhere is defined nowhere in the crates or tests",
            "line 6: `quadplan_core::NotATrait`: NotATrait is defined nowhere in the crates or tests",
            "line 6: `crates/nowhere/x.rs`: no such path crates/nowhere/x.rs",
            "line 7: `quadplan-nothing`: no package or binary quadplan-nothing",
            "line 7: link to docs/nowhere.md, which does not exist",
        ]
    );
    assert!(too_long(&"line\n".repeat(MAX_LINES)).is_none());
    assert!(too_long(&"line\n".repeat(MAX_LINES + 1)).is_some());
}

#[test]
fn spans_are_classified_as_paths_crates_names_or_prose() {
    assert_eq!(
        classify("docs/evaluation.md#results"),
        Kind::Path("docs/evaluation.md".into())
    );
    assert_eq!(
        classify("scripts/plan-hashes.sh --update"),
        Kind::Path("scripts/plan-hashes.sh".into())
    );
    assert_eq!(classify("quadplan-cli"), Kind::Crate("quadplan-cli".into()));
    assert_eq!(
        classify("Limited::row"),
        Kind::Name(vec!["Limited".into(), "row".into()])
    );
    assert_eq!(
        classify("settings_table!"),
        Kind::Name(vec!["settings_table".into()])
    );
    for prose in [
        "global-local",
        "quadplan-cli plan --log",
        "[limits]",
        "d + r",
    ] {
        assert_eq!(classify(prose), Kind::Prose, "{prose}");
    }
}

#[test]
fn architecture_md_is_short_and_names_only_what_exists() {
    let root = repo();
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let mut found: Vec<String> = too_long(&doc).into_iter().collect();
    found.extend(problems(
        &doc,
        &root,
        &Definitions::of_repository(&root),
        &package_names(&root),
    ));
    assert!(found.is_empty(), "ARCHITECTURE.md:\n{}", found.join("\n"));
    // The checker read something: a document without spans would pass.
    assert!(spans(&doc).len() > 50, "too few backticked spans found");
}
