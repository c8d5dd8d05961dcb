//! The code's shape, as ARCHITECTURE.md's invariants state it: no function
//! in the library and CLI crates longer than [`MAX_FN_LINES`], no file of
//! the app longer than [`MAX_VIEWER_FILE_LINES`]. A function that grows past
//! the limit is a sign it holds several parts; name them.

use std::path::{Path, PathBuf};

/// Longest function (signature to closing brace) in
/// `crates/{core,sim,planner,cli}/src`.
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
    for krate in ["core", "sim", "planner", "cli"] {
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
