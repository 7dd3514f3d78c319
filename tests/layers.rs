//! The structure shows the layers: no module of `src/` names a module above it.
//!
//! Order (lowest first; modules on one line may use each other):
//! theory < engine < config < protocol < analysis < record, bus < figures < node < cli.
//! Every `crate::<module>` path counts, in `use` lines and inline alike
//! (`crate::{a, b::c}` groups too); comments do not.

use crate::util::repo;

const ORDER: &[&[&str]] = &[
    &["theory"],
    &["engine"],
    &["config"],
    &["protocol"],
    &["analysis"],
    &["record", "bus"],
    &["figures"],
    &["node"],
    &["cli"],
];

fn rank(module: &str) -> Option<usize> {
    ORDER.iter().position(|layer| layer.contains(&module))
}

/// The modules a `crate::` path starting at `rest` names (one, or each of a group).
fn named(rest: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let Some(group) = rest.strip_prefix('{') else {
        return vec![ident(rest)];
    };
    let (mut depth, mut out, mut item_start) = (0usize, vec![], 0usize);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                out.push(ident(&group[item_start..i]));
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(ident(&group[item_start..i]));
                item_start = i + 1;
            }
            _ => {}
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// `(line, target)` of every path in `text` (a file of module `top`) that goes up.
fn going_up(top: &str, text: &str) -> Vec<(usize, String)> {
    let Some(mine) = rank(top) else {
        return vec![];
    };
    // Comments out, line numbers kept.
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(at) => &l[..at],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut up = vec![];
    for (at, _) in code.match_indices("crate::") {
        let line = code[..at].matches('\n').count() + 1;
        for target in named(&code[at + "crate::".len()..]) {
            if rank(&target).is_some_and(|r| r > mine) {
                up.push((line, target));
            }
        }
    }
    up
}

fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("src").flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn the_rule_catches_paths_that_go_up() {
    let bad = "use crate::{engine::Observer, node::x};\nfn f() { crate::analysis::g() }\n\
               // crate::cli::main in a comment is fine\n";
    assert_eq!(
        going_up("protocol", bad),
        vec![(1, "node".to_string()), (2, "analysis".to_string())]
    );
    assert!(going_up("node", bad).is_empty());
    assert_eq!(named("{a::{b, c}, d::e}"), vec!["a", "d"]);
}

#[test]
fn no_module_names_a_module_above_it() {
    let src = repo("src");
    let mut files = vec![];
    rust_files(&src, &mut files);
    let mut violations = vec![];
    for f in &files {
        let rel = f.strip_prefix(&src).expect("under src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .unwrap_or("")
            .trim_end_matches(".rs");
        let text = std::fs::read_to_string(f).expect("read");
        for (line, target) in going_up(top, &text) {
            violations.push(format!(
                "src/{}:{line}: {top} uses crate::{target}",
                rel.display()
            ));
        }
    }
    assert!(files.len() > 50, "read only {} files", files.len());
    assert!(
        violations.is_empty(),
        "paths that go up the layers:\n{}",
        violations.join("\n")
    );
}

/// (first line, length) of every `fn` in `text` whose body closes at its own indent.
fn function_lengths(text: &str) -> Vec<(usize, usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = vec![];
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let indent = &l[..l.len() - t.len()];
        let is_fn = [
            "fn ",
            "pub fn ",
            "pub(super) fn ",
            "pub(crate) fn ",
            "const fn ",
        ]
        .iter()
        .any(|p| t.starts_with(p));
        if !is_fn || t.ends_with(';') {
            continue;
        }
        let close = format!("{indent}}}");
        if let Some(j) = (i + 1..lines.len()).find(|&j| lines[j] == close) {
            out.push((i + 1, j - i + 1, t.chars().take(60).collect()));
        }
    }
    out
}

#[test]
fn functions_in_figures_and_the_sweeps_are_under_80_lines() {
    let long = "fn f() {\n".to_string() + &"    x();\n".repeat(80) + "}\n";
    assert_eq!(function_lengths(&long)[0].1, 82, "the counter itself");
    let mut files = vec![];
    rust_files(&repo("src/figures"), &mut files);
    rust_files(&repo("src/node/sweep"), &mut files);
    let mut over = vec![];
    for f in &files {
        let text = std::fs::read_to_string(f).expect("read");
        for (line, n, head) in function_lengths(&text) {
            if n >= 80 {
                over.push(format!("{}:{line}: {n} lines: {head}", f.display()));
            }
        }
    }
    assert!(files.len() >= 7, "read {} files", files.len());
    assert!(
        over.is_empty(),
        "functions of 80 lines or more:\n{}",
        over.join("\n")
    );
}

#[test]
fn only_the_summary_module_reads_summary_keys_by_name() {
    // The keys, from the one place that spells them (the `numbers!` table).
    let schema = std::fs::read_to_string(repo("src/analysis/summary/schema.rs")).expect("schema");
    let keys: Vec<&str> = schema
        .lines()
        .filter_map(|l| l.trim().strip_suffix("_err;"))
        .filter_map(|l| l.split_once(", ").map(|p| p.0))
        .collect();
    assert!(keys.len() >= 19 && keys.contains(&"tau_star"), "{keys:?}");
    let mut files = vec![];
    rust_files(&repo("src"), &mut files);
    let mut found = vec![];
    for f in files
        .iter()
        .filter(|f| !f.starts_with(repo("src/analysis/summary")) && !f.ends_with("tests.rs"))
    {
        let text = std::fs::read_to_string(f).expect("read");
        for k in &keys {
            for pat in [
                format!("[\"{k}\"]"),
                format!("\"{k}\")"),
                format!("\"{k}_err\""),
            ] {
                if text.contains(&pat) {
                    found.push(format!("{}: {pat}", f.display()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "summary keys read by name:\n{}",
        found.join("\n")
    );
}
