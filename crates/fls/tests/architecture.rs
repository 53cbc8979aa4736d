//! The workspace keeps its own rules (issue 13): every `DESIGN §N` citation names a section of
//! docs/design.md, and the crates depend on each other only as ARCHITECTURE.md's table allows
//! (read from `cargo metadata`, normal and build dependencies; tests may use more).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Every `.rs` and `.md` file under `dir` (skipping build output).
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                sources(&p, out);
            }
        } else if name.ends_with(".rs") || name.ends_with(".md") {
            out.push(p);
        }
    }
}

#[test]
fn every_design_citation_names_a_section_of_docs_design_md() {
    let root = root();
    let design = std::fs::read_to_string(root.join("docs/design.md")).unwrap();
    let sections: BTreeSet<String> = design
        .lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|l| l.split('.').next())
        .filter(|n| n.chars().all(|c| c.is_ascii_digit()))
        .map(String::from)
        .collect();
    assert!(sections.len() >= 6, "docs/design.md sections: {sections:?}");
    let mut files = Vec::new();
    for d in ["crates", "docs"] {
        sources(&root.join(d), &mut files);
    }
    files.push(root.join("README.md"));
    files.push(root.join("ARCHITECTURE.md"));
    let mut cited = 0;
    let mut missing = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, _) in text.match_indices("DESIGN §") {
            let n: String = text[i + "DESIGN §".len()..].chars().take_while(char::is_ascii_digit).collect();
            if n.is_empty() {
                continue;
            }
            cited += 1;
            if !sections.contains(&n) {
                missing.push(format!("{}: §{n}", f.strip_prefix(&root).unwrap().display()));
            }
        }
    }
    assert!(cited > 50, "only {cited} citations found: is the search looking in the right place?");
    assert!(missing.is_empty(), "citations of sections docs/design.md does not have: {missing:?}");
    // Nothing points outside the repository for the contract any more.
    let outside = concat!("shared/", "DESIGN.md");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(!text.contains(outside), "{} links the contract outside the repo", f.display());
    }
}

/// ARCHITECTURE.md's table: crate → the fls crates it may depend on.
fn allowed() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut out = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| `fls")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let name = cells[1].trim_matches('`').to_string();
        let may = cells[cells.len() - 2];
        let deps: BTreeSet<String> = if may.starts_with("all of the above") {
            order.iter().cloned().collect()
        } else {
            may.split(',')
                .map(|d| d.split('(').next().unwrap().trim())
                .filter(|d| !d.is_empty() && *d != "—")
                .map(|d| format!("fls-{d}"))
                .collect()
        };
        // The table is in data-flow order: a crate may only use crates above it.
        for d in &deps {
            assert!(order.contains(d), "ARCHITECTURE.md: {name} may use {d}, which is not above it");
        }
        order.push(name.clone());
        out.insert(name, deps);
    }
    out
}

#[test]
fn crates_depend_only_as_architecture_md_allows() {
    let allowed = allowed();
    assert!(allowed.len() >= 10, "{allowed:?}");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut seen = 0;
    for pkg in meta["packages"].as_array().unwrap() {
        let name = pkg["name"].as_str().unwrap();
        let Some(may) = allowed.get(name) else {
            panic!("crate {name} is not in ARCHITECTURE.md's table");
        };
        seen += 1;
        for dep in pkg["dependencies"].as_array().unwrap() {
            let d = dep["name"].as_str().unwrap();
            let kind = dep["kind"].as_str();
            if !d.starts_with("fls") || kind == Some("dev") {
                continue;
            }
            assert!(may.contains(d), "{name} depends on {d}; ARCHITECTURE.md allows only {may:?}");
        }
    }
    assert_eq!(seen, allowed.len(), "ARCHITECTURE.md lists crates the workspace does not have");
}
