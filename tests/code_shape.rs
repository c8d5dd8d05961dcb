//! The code's shape, as ARCHITECTURE.md's invariants state it: no function
//! in the library and CLI crates longer than [`MAX_FN_LINES`], no file of
//! the app longer than [`MAX_VIEWER_FILE_LINES`]. A function that grows past
//! the limit is a sign it holds several parts; name them. Within each crate
//! the modules form a DAG: no module cycles.

use std::path::{Path, PathBuf};

/// Longest function (signature to closing brace) in
/// `crates/{core,sim,planner,export,cli}/src`.
const MAX_FN_LINES: usize = 120;

/// Longest file in `crates/viewer/src`.
const MAX_VIEWER_FILE_LINES: usize = 700;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A line with its string and character literals emptied and its `//`
/// comment cut, so only code braces remain.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_str = true,
            '/' if chars.peek() == Some(&'/') => break,
            '\'' => {
                // A character literal ('{', '\n') or a lifetime ('a).
                let rest: String = chars.clone().take(3).collect();
                if rest.starts_with('\\') {
                    chars.nth(2);
                } else if rest.chars().nth(1) == Some('\'') {
                    chars.nth(1);
                }
            }
            _ => out.push(c),
        }
    }
    out
}

/// Whether `line` starts a function: `fn name` after optional qualifiers.
fn starts_fn(line: &str) -> Option<String> {
    let mut words = line.split_whitespace().peekable();
    while let Some(w) = words.next() {
        match w {
            "pub" | "const" | "async" | "unsafe" | "extern" => continue,
            w if w.starts_with("pub(") => continue,
            "fn" => {
                let name = words.next()?;
                let end = name.find(['(', '<']).unwrap_or(name.len());
                return Some(name[..end].to_string());
            }
            _ => return None,
        }
    }
    None
}

/// `(name, first line, length)` of every function with a body in `text`.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<String> = text.lines().map(code_of).collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = starts_fn(line) else {
            continue;
        };
        let mut depth = 0i64;
        let mut opened = false;
        for (j, l) in lines.iter().enumerate().skip(i) {
            for c in l.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if !opened && l.trim_end().ends_with(';') {
                break; // a declaration without a body
            }
            if opened && depth <= 0 {
                out.push((name.clone(), i + 1, j - i + 1));
                break;
            }
        }
    }
    out
}

#[test]
fn the_scanner_measures_a_function_from_its_signature_to_its_closing_brace() {
    let text = "pub(crate) fn a(x: u8) -> u8 {\n    let s = \"}\";\n    let c = '{';\n    // }\n    x\n}\nfn b();\n";
    assert_eq!(functions(text), vec![("a".to_string(), 1, 6)]);
}

#[test]
fn no_function_in_the_library_and_cli_crates_is_longer_than_the_limit() {
    let mut long = Vec::new();
    for krate in ["core", "sim", "planner", "export", "cli"] {
        let mut files = Vec::new();
        rust_files(&repo().join("crates").join(krate).join("src"), &mut files);
        for file in files {
            let text = std::fs::read_to_string(&file).expect("readable source");
            for (name, line, len) in functions(&text) {
                if len > MAX_FN_LINES {
                    long.push(format!("{}:{line} {name}: {len} lines", file.display()));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn no_file_of_the_app_is_longer_than_the_limit() {
    let mut files = Vec::new();
    rust_files(&repo().join("crates/viewer/src"), &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f)
                .expect("readable source")
                .lines()
                .count();
            (n > MAX_VIEWER_FILE_LINES).then(|| format!("{}: {n} lines", f.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_VIEWER_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

// ---------------------------------------------------------------------------
// Module cycles. ARCHITECTURE.md: within a crate, the modules form a DAG. A
// module depends on another when its code names an item of that module
// through a `crate::…`, `super::…`, `self::…` or child-module path (in a
// `use` or inline). A `pub use` is the module's facade, not a dependency of
// it: a path through a re-export resolves to the module that defines the
// item. `#[cfg(test)]` items, comments (doc comments included), string
// literals and `$crate` paths inside macros are not read.

use std::collections::{BTreeMap, BTreeSet};

/// `text` with comments, string and character literals blanked (newlines
/// kept) so only code remains.
fn strip_comments_and_literals(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && !b[..i]
                .last()
                .is_some_and(|p| p.is_alphanumeric() || *p == '_')
        {
            // A raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            while j < b.len() {
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                if b.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{..}') or a lifetime ('a).
            if next == Some('\\') {
                let mut j = i + 2;
                while j < b.len() && b[j] != '\'' {
                    j += 1;
                }
                out.push_str("' '");
                i = j + 1;
            } else if b.get(i + 2) == Some(&'\'') {
                out.push_str("' '");
                i += 3;
            } else {
                out.push(c);
                i += 1;
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// A token of cleaned code: an identifier or keyword, `::`, or one other
/// character.
fn tokens(code: &str) -> Vec<String> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push(chars[start..i].iter().collect());
        } else if c == ':' && chars.get(i + 1) == Some(&':') {
            out.push("::".to_string());
            i += 2;
        } else if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() {
            while i < chars.len()
                && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '.')
            {
                i += 1;
            }
            out.push("0".to_string());
        } else {
            out.push(c.to_string());
            i += 1;
        }
    }
    out
}

/// Index just past the item starting at `i`: its `;` or its `{…}` block.
fn item_end(t: &[String], mut i: usize) -> usize {
    let mut depth = 0i64;
    while i < t.len() {
        match t[i].as_str() {
            "(" | "[" => depth += 1,
            ")" | "]" => depth -= 1,
            ";" if depth == 0 => return i + 1,
            "{" if depth == 0 => {
                let mut d = 0i64;
                while i < t.len() {
                    match t[i].as_str() {
                        "{" => d += 1,
                        "}" => {
                            d -= 1;
                            if d == 0 {
                                return i + 1;
                            }
                        }
                        _ => {}
                    }
                    i += 1;
                }
                return i;
            }
            _ => {}
        }
        i += 1;
    }
    i
}

/// `t` without its `#[cfg(test)]` items (a `mod tests { … }`, a
/// `mod tests;` declaration, a test-only `use` or function).
fn without_test_items(t: Vec<String>) -> Vec<String> {
    let is_cfg_test = |i: usize| {
        let pat = ["#", "[", "cfg", "(", "test", ")", "]"];
        i + pat.len() <= t.len() && pat.iter().enumerate().all(|(k, p)| t[i + k] == *p)
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if is_cfg_test(i) {
            let mut j = i + 7;
            // Further attributes of the same item.
            while j < t.len() && t[j] == "#" {
                let mut d = 0;
                j += 1;
                while j < t.len() {
                    match t[j].as_str() {
                        "[" => d += 1,
                        "]" => {
                            d -= 1;
                            if d == 0 {
                                j += 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
            }
            i = item_end(&t, j);
        } else {
            out.push(t[i].clone());
            i += 1;
        }
    }
    out
}

/// Whether a `use` at token `i` is a re-export (`pub use`, `pub(crate) use`).
fn is_pub_use(t: &[String], i: usize) -> bool {
    (i >= 1 && t[i - 1] == "pub") || (i >= 4 && t[i - 1] == ")" && t[i - 4] == "pub")
}

/// The paths of a use tree starting at `t[*i]`, each with the name it binds
/// (`*` for a glob); `*i` ends past the tree.
fn use_tree(t: &[String], i: &mut usize, prefix: &[String], out: &mut Vec<(Vec<String>, String)>) {
    let mut path = prefix.to_vec();
    loop {
        match t.get(*i).map(String::as_str) {
            Some("{") => {
                *i += 1;
                while t.get(*i).is_some_and(|s| s != "}") {
                    use_tree(t, i, &path, out);
                    if t.get(*i).is_some_and(|s| s == ",") {
                        *i += 1;
                    }
                }
                *i += 1;
                return;
            }
            Some("*") => {
                *i += 1;
                out.push((path, "*".to_string()));
                return;
            }
            Some("self") if !path.is_empty() => {
                *i += 1;
            }
            Some(s)
                if s.chars()
                    .next()
                    .is_some_and(|c| c.is_alphabetic() || c == '_') =>
            {
                path.push(s.to_string());
                *i += 1;
            }
            _ => return,
        }
        if t.get(*i).is_some_and(|s| s == "::") {
            *i += 1;
            continue;
        }
        let mut name = path.last().cloned().unwrap_or_default();
        if t.get(*i).is_some_and(|s| s == "as") {
            name = t.get(*i + 1).cloned().unwrap_or_default();
            *i += 2;
        }
        out.push((path, name));
        return;
    }
}

/// One module of a crate, read from its file.
struct Module {
    /// Child modules declared with `mod name;` (not `#[cfg(test)]`).
    children: BTreeSet<String>,
    /// Re-exports: bound name → path as written.
    reexports: BTreeMap<String, Vec<String>>,
    /// Every path the module's code names (besides its re-exports).
    paths: Vec<Vec<String>>,
    /// `macro_rules!` names defined here.
    macros: BTreeSet<String>,
}

fn parse_module(text: &str) -> Module {
    let t = without_test_items(tokens(&strip_comments_and_literals(text)));
    let mut m = Module {
        children: BTreeSet::new(),
        reexports: BTreeMap::new(),
        paths: Vec::new(),
        macros: BTreeSet::new(),
    };
    let mut i = 0;
    while i < t.len() {
        let tok = t[i].as_str();
        if tok == "mod" && t.get(i + 2).is_some_and(|s| s == ";") {
            m.children.insert(t[i + 1].clone());
            i += 3;
        } else if tok == "macro_rules" && t.get(i + 1).is_some_and(|s| s == "!") {
            if let Some(name) = t.get(i + 2) {
                m.macros.insert(name.clone());
            }
            i = item_end(&t, i + 3);
        } else if tok == "use" {
            let reexport = is_pub_use(&t, i);
            let mut j = i + 1;
            let mut tree = Vec::new();
            use_tree(&t, &mut j, &[], &mut tree);
            for (path, name) in tree {
                if reexport && name != "*" {
                    m.reexports.insert(name, path.clone());
                }
                if !reexport {
                    m.paths.push(path);
                }
            }
            i = j;
        } else if tok
            .chars()
            .next()
            .is_some_and(|c| c.is_alphabetic() || c == '_')
            && t.get(i + 1).is_some_and(|s| s == "::")
            && !(i >= 1 && (t[i - 1] == "::" || t[i - 1] == "$"))
        {
            let mut path = vec![t[i].clone()];
            let mut j = i + 1;
            while t.get(j).is_some_and(|s| s == "::")
                && t.get(j + 1).is_some_and(|s| {
                    s.chars()
                        .next()
                        .is_some_and(|c| c.is_alphabetic() || c == '_')
                })
            {
                path.push(t[j + 1].clone());
                j += 2;
            }
            m.paths.push(path);
            i = j;
        } else {
            i += 1;
        }
    }
    m
}

/// A crate's modules by path (`""` the root, `"a::b"`) read from the file
/// at `root` under `files` (relative path → text).
fn crate_modules(files: &BTreeMap<PathBuf, String>, root: &Path) -> BTreeMap<Vec<String>, Module> {
    let mut out = BTreeMap::new();
    let mut todo = vec![(Vec::<String>::new(), root.to_path_buf())];
    while let Some((name, file)) = todo.pop() {
        let text = files
            .get(&file)
            .unwrap_or_else(|| panic!("module {} has no file {}", name.join("::"), file.display()));
        let m = parse_module(text);
        // Children of `a.rs` live in `a/`; of `lib.rs`, `main.rs`, `mod.rs` beside them.
        let stem = file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        let dir = if name.is_empty() || stem == "mod" {
            file.parent().unwrap_or(Path::new("")).to_path_buf()
        } else {
            file.with_extension("")
        };
        for child in &m.children {
            let flat = dir.join(format!("{child}.rs"));
            let nested = dir.join(child).join("mod.rs");
            let path = if files.contains_key(&flat) {
                flat
            } else {
                nested
            };
            let mut child_name = name.clone();
            child_name.push(child.clone());
            todo.push((child_name, path));
        }
        out.insert(name, m);
    }
    out
}

/// The module that defines what `path`, named in module `from`, refers to;
/// `None` for a path outside the crate.
fn resolve(
    mods: &BTreeMap<Vec<String>, Module>,
    from: &[String],
    path: &[String],
    depth: usize,
) -> Option<Vec<String>> {
    let first = path.first()?;
    let (mut base, mut rest): (Vec<String>, &[String]) = match first.as_str() {
        "crate" => (Vec::new(), &path[1..]),
        "self" => (from.to_vec(), &path[1..]),
        "super" => {
            let mut base = from.to_vec();
            let mut k = 0;
            while path.get(k).is_some_and(|s| s == "super") {
                base.pop()?;
                k += 1;
            }
            (base, &path[k..])
        }
        s if mods.get(from).is_some_and(|m| m.children.contains(s)) => (from.to_vec(), path),
        _ => return None,
    };
    while let Some(next) = rest.first() {
        if !mods.get(&base).is_some_and(|m| m.children.contains(next)) {
            break;
        }
        base.push(next.clone());
        rest = &rest[1..];
    }
    let Some(item) = rest.first() else {
        return Some(base);
    };
    let module = mods.get(&base)?;
    if let Some(target) = module.reexports.get(item)
        && depth < 8
    {
        let mut through = target.clone();
        through.extend_from_slice(&rest[1..]);
        return resolve(mods, &base, &through, depth + 1).or(Some(base));
    }
    if base.is_empty() && !module.macros.contains(item) {
        // A `#[macro_export]` macro is named at the root; it lives where it is defined.
        if let Some((name, _)) = mods.iter().find(|(_, m)| m.macros.contains(item)) {
            return Some(name.clone());
        }
    }
    Some(base)
}

fn module_name(path: &[String]) -> String {
    if path.is_empty() {
        "(crate root)".to_string()
    } else {
        path.join("::")
    }
}

/// Module → the modules it depends on, each with the path that shows it.
type Graph = BTreeMap<Vec<String>, BTreeMap<Vec<String>, String>>;

/// The module graph: edge `from → to` with the first path that makes it
/// (and the module whose code names it). A module's submodules are its
/// parts: an edge between a module and its own submodule does not count,
/// and an edge from or to a submodule counts as its ancestor's among
/// siblings (`a::x → b` is `a → b`). The crate root is the exception: its
/// own code is a node beside its children, so a module that names an item
/// the root defines (not re-exports) while the root names it is a cycle.
fn module_graph(mods: &BTreeMap<Vec<String>, Module>) -> Graph {
    let mut graph: Graph = BTreeMap::new();
    for (name, m) in mods {
        for path in &m.paths {
            let Some(to) = resolve(mods, name, path, 0) else {
                continue;
            };
            let common = name.iter().zip(&to).take_while(|(a, b)| a == b).count();
            let lift = |m: &Vec<String>| m[..(common + 1).min(m.len())].to_vec();
            let (from_unit, to_unit) = (lift(name), lift(&to));
            if from_unit == to_unit || (common > 0 && (name.len() == common || to.len() == common))
            {
                continue;
            }
            let evidence = if from_unit == *name {
                path.join("::")
            } else {
                format!("{} in {}", path.join("::"), module_name(name))
            };
            graph
                .entry(from_unit)
                .or_default()
                .entry(to_unit)
                .or_insert(evidence);
        }
    }
    graph
}

/// Every cycle of the graph, one per strongly connected component with more
/// than one module, written `a -> b (path) -> a (path)`.
fn cycles(graph: &Graph) -> Vec<String> {
    let reach = |from: &Vec<String>| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for to in graph.get(&n).into_iter().flat_map(|e| e.keys()) {
                if seen.insert(to.clone()) {
                    stack.push(to.clone());
                }
            }
        }
        seen
    };
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for start in graph.keys() {
        if done.contains(start) || !reach(start).contains(start) {
            continue;
        }
        // Shortest way back to `start` (breadth first), for the message.
        let mut prev: BTreeMap<Vec<String>, Vec<String>> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([start.clone()]);
        'search: while let Some(n) = queue.pop_front() {
            for to in graph.get(&n).into_iter().flat_map(|e| e.keys()) {
                if !prev.contains_key(to) {
                    prev.insert(to.clone(), n.clone());
                    if to == start {
                        break 'search;
                    }
                    queue.push_back(to.clone());
                }
            }
        }
        let mut ring = vec![start.clone()];
        let mut at = prev[start].clone();
        while at != *start {
            ring.push(at.clone());
            at = prev[&at].clone();
        }
        ring.push(start.clone());
        ring.reverse();
        let mut text = module_name(start);
        for w in ring.windows(2) {
            text += &format!(" -> {} (`{}`)", module_name(&w[1]), graph[&w[0]][&w[1]]);
        }
        // Everything in the same component is reported with this cycle.
        let from_start = reach(start);
        for n in graph.keys() {
            if from_start.contains(n) && reach(n).contains(start) {
                done.insert(n.clone());
            }
        }
        out.push(text);
    }
    out
}

/// Every `.rs` file under `dir`, by path relative to it.
fn source_files(dir: &Path) -> BTreeMap<PathBuf, String> {
    let mut files = Vec::new();
    rust_files(dir, &mut files);
    files
        .into_iter()
        .map(|f| {
            let text = std::fs::read_to_string(&f).expect("readable source");
            (f.strip_prefix(dir).expect("under dir").to_path_buf(), text)
        })
        .collect()
}

#[test]
fn the_module_scanner_finds_a_cycle_and_resolves_reexports() {
    let files: BTreeMap<PathBuf, String> = [
        ("lib.rs", "pub mod a;\npub mod b;\nmod c;\npub use b::Thing;\n/// crate::a::X in a doc\nfn f() {}\n"),
        ("a.rs", "use crate::Thing;\n// crate::c::x\nconst S: &str = \"crate::c::x\";\n#[cfg(test)]\nmod tests {\n    use crate::c::Y;\n}\n"),
        ("b.rs", "pub struct Thing;\npub mod inner;\nfn k() { inner::h(); }\n"),
        ("b/inner.rs", "use super::super::c::{self, Z as W};\nuse super::Thing;\n"),
        ("c.rs", "pub fn g() { crate::b::inner::h(); }\n"),
    ]
    .into_iter()
    .map(|(p, t)| (PathBuf::from(p), t.to_string()))
    .collect();
    let mods = crate_modules(&files, Path::new("lib.rs"));
    let graph = module_graph(&mods);
    let edges = |m: &str| -> Vec<String> {
        let key: Vec<String> = m
            .split("::")
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        graph
            .get(&key)
            .into_iter()
            .flat_map(|e| e.keys())
            .map(|k| module_name(k))
            .collect()
    };
    // `crate::Thing` is b's, through the root's re-export; comments,
    // strings and the test module name nothing; b and its part b::inner
    // name each other freely, and b::inner's edge to c is b's.
    assert_eq!(edges("a"), vec!["b"]);
    assert_eq!(edges("b"), vec!["c"]);
    assert_eq!(edges("c"), vec!["b"]);
    assert_eq!(edges(""), Vec::<String>::new());
    assert_eq!(
        cycles(&graph),
        vec!["b -> c (`super::super::c in b::inner`) -> b (`crate::b::inner::h`)".to_string()]
    );
}

#[test]
fn no_crate_has_a_module_cycle() {
    let roots = [
        ("core", "lib.rs"),
        ("sim", "lib.rs"),
        ("planner", "lib.rs"),
        ("builtin", "lib.rs"),
        ("export", "lib.rs"),
        ("viewer", "lib.rs"),
        ("viewer", "main.rs"),
        ("cli", "main.rs"),
    ];
    let mut found = Vec::new();
    for (krate, root) in roots {
        let files = source_files(&repo().join("crates").join(krate).join("src"));
        let mods = crate_modules(&files, Path::new(root));
        assert!(
            krate == "builtin" || root == "main.rs" && krate == "viewer" || mods.len() > 1,
            "{krate}: the scanner found no modules"
        );
        for cycle in cycles(&module_graph(&mods)) {
            found.push(format!("crates/{krate} ({root}): {cycle}"));
        }
    }
    assert!(found.is_empty(), "module cycles:\n{}", found.join("\n"));
}

// ---------------------------------------------------------------------------
// Every crate to the same rules (ARCHITECTURE.md): each published crate
// carries both licence files and a README, states its licence, README and
// description in its manifest and warns on missing docs; a library returns
// its own error types, so `anyhow` is a dependency of applications only;
// and no crate declares a dependency its code never names.

/// The workspace's members, as the root manifest lists them: (directory,
/// parsed manifest).
fn members() -> Vec<(PathBuf, toml::Table)> {
    let root: toml::Table = std::fs::read_to_string(repo().join("Cargo.toml"))
        .expect("the root manifest")
        .parse()
        .expect("the root manifest parses");
    root["workspace"]["members"]
        .as_array()
        .expect("members")
        .iter()
        .map(|m| {
            let dir = repo().join(m.as_str().expect("a member path"));
            let manifest = std::fs::read_to_string(dir.join("Cargo.toml"))
                .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                .parse()
                .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            (dir, manifest)
        })
        .collect()
}

/// The breaches of the crate rules by the member in `dir`.
fn crate_rule_breaches(dir: &Path, manifest: &toml::Table) -> Vec<String> {
    let package = manifest["package"].as_table().expect("[package]");
    if package.get("publish").and_then(toml::Value::as_bool) == Some(false) {
        return Vec::new(); // the workspace-level tests: never published
    }
    let name = package["name"].as_str().expect("a name");
    let mut out = Vec::new();
    for file in ["LICENSE-MIT", "LICENSE-APACHE", "README.md"] {
        if !dir.join(file).is_file() {
            out.push(format!("{name}: no {file}"));
        }
    }
    for key in ["description", "license", "readme"] {
        if !package.contains_key(key) {
            out.push(format!("{name}: the manifest has no `{key}`"));
        }
    }
    let lib = dir.join("src/lib.rs");
    if lib.is_file() {
        let text = std::fs::read_to_string(&lib).expect("readable source");
        if !text.contains("#![warn(missing_docs)]") && !text.contains("#![deny(missing_docs)]") {
            out.push(format!("{name}: src/lib.rs does not warn on missing docs"));
        }
        let deps = manifest.get("dependencies").and_then(toml::Value::as_table);
        if deps.is_some_and(|d| d.contains_key("anyhow")) {
            out.push(format!(
                "{name}: a library depends on anyhow (return the crate's own error type)"
            ));
        }
    }
    out
}

/// What `rule` finds over every member, one line each.
fn over_members(rule: fn(&Path, &toml::Table) -> Vec<String>) -> Vec<String> {
    members()
        .iter()
        .flat_map(|(dir, manifest)| rule(dir, manifest))
        .collect()
}

#[test]
fn every_published_crate_keeps_the_crate_rules() {
    let breaches = over_members(crate_rule_breaches);
    assert!(breaches.is_empty(), "{}", breaches.join("\n"));
}

/// What `rule` finds in a scratch crate of `lib_rs` and `manifest` (and a
/// README), made under the temporary directory and removed after.
fn on_scratch_crate(
    name: &str,
    lib_rs: &str,
    manifest: &str,
    rule: fn(&Path, &toml::Table) -> Vec<String>,
) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("quadplan-{name}-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("src/lib.rs"), lib_rs).unwrap();
    std::fs::write(dir.join("README.md"), "# x\n").unwrap();
    let found = rule(&dir, &manifest.parse().unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
    found
}

#[test]
fn the_crate_rules_catch_a_library_on_anyhow_without_docs_or_licences() {
    let breaches = on_scratch_crate(
        "crate-rules",
        "//! A library.\npub fn f() {}\n",
        "[package]\nname = \"x\"\ndescription = \"x\"\n\n[dependencies]\nanyhow = \"1\"\n",
        crate_rule_breaches,
    );
    for expected in [
        "x: no LICENSE-MIT",
        "x: no LICENSE-APACHE",
        "x: the manifest has no `license`",
        "x: the manifest has no `readme`",
        "x: src/lib.rs does not warn on missing docs",
        "x: a library depends on anyhow (return the crate's own error type)",
    ] {
        assert!(
            breaches.iter().any(|b| b == expected),
            "{expected}: {breaches:?}"
        );
    }
    assert_eq!(breaches.len(), 6, "{breaches:?}");
}

/// The dependencies a manifest declares that its code never names, each as
/// "crate: [section] dependency". `[dependencies]` are looked for in the
/// crate's sources, build script, examples, benches and tests (a crate may
/// use them anywhere); dev-dependencies in the tests, benches, examples and
/// `src/` (unit tests); `[target.'cfg(..)'.…]` tables alike. A dependency is
/// named when its code says `dep::`, `use dep` or `dep!`.
fn unused_dependencies(dir: &Path, manifest: &toml::Table) -> Vec<String> {
    let name = manifest["package"]["name"].as_str().expect("a name");
    let mut code = String::new();
    let mut files = Vec::new();
    for sub in ["src", "tests", "benches", "examples", "bin", "fuzz"] {
        if dir.join(sub).is_dir() {
            rust_files(&dir.join(sub), &mut files);
        }
    }
    // The workspace-level tests keep their sources in the crate's root.
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    for f in files {
        code.push_str(&strip_comments_and_literals(
            &std::fs::read_to_string(&f).expect("readable source"),
        ));
        code.push('\n');
    }
    let mut tables: Vec<(String, &toml::Table)> = Vec::new();
    for section in ["dependencies", "dev-dependencies", "build-dependencies"] {
        if let Some(t) = manifest.get(section).and_then(toml::Value::as_table) {
            tables.push((section.to_string(), t));
        }
    }
    if let Some(targets) = manifest.get("target").and_then(toml::Value::as_table) {
        for (cfg, t) in targets {
            for section in ["dependencies", "dev-dependencies"] {
                if let Some(t) = t.get(section).and_then(toml::Value::as_table) {
                    tables.push((format!("target.{cfg}.{section}"), t));
                }
            }
        }
    }
    let mut out = Vec::new();
    for (section, table) in tables {
        for dep in table.keys() {
            // Code names a dependency by its key (a renamed package too).
            let krate = dep.replace('-', "_");
            let named = [
                format!("{krate}::"),
                format!("use {krate}"),
                format!("{krate}!"),
            ]
            .iter()
            .any(|needle| {
                code.match_indices(needle.as_str()).any(|(i, _)| {
                    // Not the tail of a longer name (`my_serde::`).
                    !code[..i]
                        .chars()
                        .next_back()
                        .is_some_and(|c| c.is_alphanumeric() || c == '_')
                })
            });
            if !named {
                out.push(format!("{name}: [{section}] {dep}"));
            }
        }
    }
    out
}

#[test]
fn no_crate_declares_a_dependency_it_never_uses() {
    let unused = over_members(unused_dependencies);
    assert!(
        unused.is_empty(),
        "declared, never named:\n{}",
        unused.join("\n")
    );
}

#[test]
fn the_dependency_check_finds_a_dependency_no_code_names() {
    let unused = on_scratch_crate(
        "unused-deps",
        "//! Uses serde.\nuse serde::Serialize;\n// my_rayon::join\nfn f() { let s = \"toml::\"; }\n",
        "[package]\nname = \"x\"\n[dependencies]\nserde = \"1\"\nrayon = \"1\"\ntoml = \"1\"\n",
        unused_dependencies,
    );
    assert_eq!(
        unused,
        ["x: [dependencies] rayon", "x: [dependencies] toml"]
    );
}

/// One module layout throughout: a module with children is `x.rs` beside
/// `x/`, never `x/mod.rs` (integration tests' shared `common/mod.rs` is
/// cargo's own convention, so no test target is made of it).
#[test]
fn no_module_is_a_mod_rs() {
    let mut found = Vec::new();
    for krate in std::fs::read_dir(repo().join("crates")).expect("crates/") {
        let src = krate.expect("an entry").path().join("src");
        if src.is_dir() {
            let mut files = Vec::new();
            rust_files(&src, &mut files);
            found.extend(files.into_iter().filter(|f| f.ends_with("mod.rs")));
        }
    }
    assert!(found.is_empty(), "mod.rs modules: {found:?}");
}
