//! The docs stay true to the repository and the program: README.md, ARCHITECTURE.md,
//! python/README.md and every page of `docs/`.
//!
//! - every relative link and image resolves: the file exists, and a `#anchor` names a
//!   heading of the target page (GitHub's slugs);
//! - every repository path in a code span or code block exists (paths that start at a
//!   top-level entry of the repository; placeholders such as `<scene>` are skipped);
//! - every `gran-node SUB` in code names a subcommand, and every `--flag` after it on
//!   that command line is in `gran-node SUB --help`;
//! - the scene keys of the reference's "Scene files" blocks are exactly the keys the
//!   parser accepts (the fields of `src/config/raw.rs`, table by table);
//! - every message kind of `protocol` is in the reference's wire-format table.

use crate::procs::bin;
use crate::util::repo;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The Markdown files checked, relative to the repository.
fn pages() -> Vec<PathBuf> {
    let mut out = vec![
        PathBuf::from("README.md"),
        PathBuf::from("ARCHITECTURE.md"),
        PathBuf::from("python/README.md"),
    ];
    let mut stack = vec![repo("docs")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("docs/") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p.strip_prefix(repo("")).expect("in repo").to_path_buf());
            }
        }
    }
    out.sort();
    out
}

fn read(rel: &Path) -> String {
    std::fs::read_to_string(repo(&rel.to_string_lossy())).expect("page")
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings (outside code blocks).
fn anchors(text: &str) -> BTreeSet<String> {
    prose_lines(text)
        .filter_map(|l| l.strip_prefix('#'))
        .map(|h| slug(h.trim_start_matches('#')))
        .collect()
}

/// Lines outside fenced code blocks.
fn prose_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut fenced = false;
    text.lines().filter(move |l| {
        if l.trim_start().starts_with("```") {
            fenced = !fenced;
            return false;
        }
        !fenced
    })
}

/// The lines of fenced code blocks (continuations joined) and the inline code spans.
fn code(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fenced = false;
    let mut pending = String::new();
    for l in text.lines() {
        if l.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            pending += l.trim_end_matches('\\');
            if !l.ends_with('\\') {
                out.push(std::mem::take(&mut pending));
            }
            continue;
        }
        out.extend(l.split('`').skip(1).step_by(2).map(str::to_string));
    }
    out
}

/// `(target, line)` of every Markdown link and image `](target)` outside code.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for l in prose_lines(text) {
        let mut rest = l;
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let end = rest.find(')').unwrap_or(rest.len());
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

#[test]
fn every_link_and_image_resolves() {
    let mut bad = Vec::new();
    for page in pages() {
        let text = read(&page);
        for target in links(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let dir = page.parent().unwrap_or(Path::new(""));
            let path = if file.is_empty() {
                page.clone()
            } else {
                dir.join(file)
            };
            if !repo(&path.to_string_lossy()).exists() {
                bad.push(format!(
                    "{}: {target}: no file {}",
                    page.display(),
                    path.display()
                ));
                continue;
            }
            if !anchor.is_empty() && !anchors(&read(&path)).contains(anchor) {
                bad.push(format!(
                    "{}: {target}: no heading #{anchor}",
                    page.display()
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Top-level entries of the repository a path in the docs may start at.
const ROOTS: [&str; 11] = [
    "src/",
    "python/",
    "tests/",
    "nodes/",
    "docs/",
    "recordings/",
    ".ci/",
    "Cargo.toml",
    "README.md",
    "ARCHITECTURE.md",
    "build.rs",
];

/// The repository paths a line of code names.
fn paths_in(line: &str) -> Vec<String> {
    line.split(|c: char| c.is_whitespace() || matches!(c, '(' | ')' | '`' | '"' | '\'' | '='))
        .map(|t| t.trim_end_matches([',', '.', ';', ':']))
        .filter(|t| ROOTS.iter().any(|r| t.starts_with(r)))
        .filter(|t| !t.contains(['<', '*', '{', '$', '|', '[']) && !t.contains("..."))
        .map(str::to_string)
        .collect()
}

#[test]
fn every_repository_path_in_code_exists() {
    let mut bad = Vec::new();
    for page in pages() {
        for line in code(&read(&page)) {
            for p in paths_in(&line) {
                if !repo(&p).exists() {
                    bad.push(format!("{}: `{p}` does not exist", page.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The help text of `gran-node ARGS --help`.
fn help(args: &[&str]) -> String {
    let o = bin().args(args).arg("--help").output().expect("gran-node");
    assert!(o.status.success(), "{args:?} --help");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `(subcommand, flags)` of every `gran-node SUB ...` (or `cargo run -- SUB ...`) in code.
fn commands(line: &str) -> Vec<(String, Vec<String>)> {
    let line = line
        .replace("\\|", "|")
        .replace("cargo run --", "gran-node");
    let mut out = Vec::new();
    let parts = line.split("gran-node ").collect::<Vec<_>>();
    for (before, part) in parts.iter().zip(parts.iter().skip(1)) {
        // A command, not a path ending in gran-node (`.../debug/gran-node X`).
        if !(before.is_empty() || before.ends_with([' ', '(', '$'])) {
            continue;
        }
        let command = part.split(['|', ';', '&', '#', '>']).next().unwrap_or("");
        let mut words = command.split_whitespace();
        let Some(sub) = words.next() else { continue };
        let word = |w: &str| w.chars().all(|c| c.is_ascii_lowercase() || c == '-');
        // Output quoted in the docs (`gran-node submit: runs ...`) is not a command.
        if !word(sub) {
            continue;
        }
        let flags = words
            .map(|w| w.trim_matches(|c| matches!(c, '[' | ']' | '(' | ')' | ',' | '.')))
            .filter(|w| w.starts_with("--"))
            .map(|w| w.split('=').next().unwrap_or(w).to_string())
            .collect();
        out.push((sub.to_string(), flags));
    }
    out
}

#[test]
fn every_subcommand_and_flag_in_the_docs_exists() {
    let top = help(&[]);
    let mut helps: BTreeMap<String, String> = BTreeMap::new();
    let mut bad = Vec::new();
    for page in pages() {
        for line in code(&read(&page)) {
            for (sub, flags) in commands(&line) {
                if sub.starts_with("--") {
                    if !top.contains(&sub) {
                        bad.push(format!("{}: gran-node {sub}", page.display()));
                    }
                    continue;
                }
                let listed = top
                    .lines()
                    .any(|l| l.split_whitespace().next() == Some(&sub));
                if !listed {
                    bad.push(format!("{}: no subcommand `{sub}`", page.display()));
                    continue;
                }
                let h = helps.entry(sub.clone()).or_insert_with(|| help(&[&sub]));
                for f in flags
                    .iter()
                    .filter(|f| !h.contains(&format!("{f} ")) && !h.contains(&format!("{f}\n")))
                {
                    bad.push(format!("{}: `gran-node {sub}` has no {f}", page.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The keys the parser accepts, by table: the fields of the raw structs.
fn parser_keys() -> BTreeSet<String> {
    let text = std::fs::read_to_string(repo("src/config/raw.rs")).expect("raw.rs");
    let tables = [
        ("RawScene", "scene"),
        ("RawMd", "md"),
        ("RawOutput", "output"),
        ("RawDsmc", "dsmc"),
        ("RawSuite", "suite"),
    ];
    let mut out = BTreeSet::new();
    for (name, table) in tables {
        let start = text.find(&format!("struct {name} {{")).expect(name);
        let body = &text[start..start + text[start..].find('}').expect("end")];
        for l in body.lines().skip(1) {
            let l = l.trim().trim_start_matches("pub(super)").trim();
            if let Some((field, _)) = l.split_once(':') {
                out.insert(format!("{table}.{}", field.trim()));
            }
        }
    }
    out
}

/// The keys the reference's "Scene files" section lists in its TOML blocks.
fn listed_keys() -> BTreeSet<String> {
    let text = read(Path::new("docs/reference.md"));
    let start = text.find("\n## Scene files").expect("Scene files section");
    let section = &text[start + 1..];
    let section = &section[..section[1..].find("\n## ").map_or(section.len(), |e| e + 1)];
    let (mut out, mut table, mut fenced) = (BTreeSet::new(), String::new(), false);
    for l in section.lines() {
        if l.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            continue;
        }
        let l = l.trim_start_matches('#').trim();
        if let Some(t) = l.strip_prefix('[').and_then(|r| r.split_once(']')) {
            table = t.0.to_string();
        } else if let Some((key, _)) = l.split_once(" = ") {
            let key = key.trim();
            if key.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
                out.insert(format!("{table}.{key}"));
            }
        }
    }
    out
}

#[test]
fn the_reference_lists_exactly_the_scene_keys_the_parser_accepts() {
    let (parser, listed) = (parser_keys(), listed_keys());
    assert!(parser.len() > 20, "{parser:?}");
    let unlisted: Vec<_> = parser.difference(&listed).collect();
    let unknown: Vec<_> = listed.difference(&parser).collect();
    assert!(
        unlisted.is_empty() && unknown.is_empty(),
        "accepted but not in docs/reference.md: {unlisted:?}; listed but not accepted: {unknown:?}"
    );
}

#[test]
fn every_message_kind_is_in_the_wire_format_table() {
    let text = read(Path::new("docs/reference.md"));
    let header = text
        .lines()
        .find(|l| l.starts_with("| 6 | kind:"))
        .expect("the kind row of the header table");
    let kinds: Vec<_> = (0..=u16::MAX)
        .filter_map(gran_node::protocol::Kind::from_code)
        .collect();
    assert!(kinds.len() >= 6, "{kinds:?}");
    for k in kinds {
        let (code, name) = (k as u16, k.as_str());
        assert!(
            header.contains(&format!("{code} {name}")),
            "kind {code} {name} not in: {header}"
        );
        assert!(
            text.contains(&format!("\n- {name}:")) || text.contains(&format!("\n- {name} (")),
            "no body of {name} in the wire-format section"
        );
    }
}
