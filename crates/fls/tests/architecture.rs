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

/// A crate's modules (path from the crate root, `[]` for `lib.rs`/`main.rs`) and the modules each
/// one's non-test code names (`crate::…` and `super::…` paths, outside comments).
fn module_references(src: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let module_of = |f: &Path| -> Vec<String> {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().to_string()).collect();
        if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
            parts.pop();
        }
        parts
    };
    let modules: BTreeSet<Vec<String>> =
        files.iter().filter(|f| f.extension().is_some_and(|e| e == "rs")).map(|f| module_of(f)).collect();
    let mut out = BTreeMap::new();
    for f in files.iter().filter(|f| f.extension().is_some_and(|e| e == "rs")) {
        let me = module_of(f);
        let text = std::fs::read_to_string(f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        let mut refs = BTreeSet::new();
        for line in code.lines() {
            let line = line.split("//").next().unwrap_or("");
            for (prefix, base) in
                [("crate::", Vec::new()), ("super::", me[..me.len().saturating_sub(1)].to_vec())]
            {
                for (i, _) in line.match_indices(prefix) {
                    if i > 0 && line[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
                        continue;
                    }
                    let path: Vec<String> = line[i + prefix.len()..]
                        .split("::")
                        .map(|seg| {
                            seg.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>()
                        })
                        .take_while(|seg| !seg.is_empty())
                        .collect();
                    // The longest prefix that is a module of this crate.
                    let mut target = base.clone();
                    for seg in path {
                        let mut next = target.clone();
                        next.push(seg);
                        if modules.contains(&next) {
                            target = next;
                        } else {
                            break;
                        }
                    }
                    refs.insert(target);
                }
            }
        }
        out.insert(me, refs);
    }
    out
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let mut circles = Vec::new();
    for entry in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
        let src = entry.path().join("src");
        if !src.is_dir() {
            continue;
        }
        let refs = module_references(&src);
        // Sibling graphs: for two modules that neither contains the other, an edge between the
        // children of their deepest common ancestor (a module and its own submodules are one unit).
        let mut edges: BTreeSet<(Vec<String>, Vec<String>)> = BTreeSet::new();
        for (from, tos) in &refs {
            for to in tos {
                let common = from.iter().zip(to).take_while(|(a, b)| a == b).count();
                if common == from.len() || common == to.len() {
                    continue;
                }
                edges.insert((from[..=common].to_vec(), to[..=common].to_vec()));
            }
        }
        // Any circle, of any length: a module reached again from itself.
        let next = |m: &Vec<String>| -> Vec<Vec<String>> {
            edges.iter().filter(|(a, _)| a == m).map(|(_, b)| b.clone()).collect()
        };
        for (start, _) in &edges {
            let mut stack: Vec<(Vec<String>, Vec<Vec<String>>)> = vec![(start.clone(), vec![start.clone()])];
            let mut seen = BTreeSet::new();
            while let Some((m, path)) = stack.pop() {
                for n in next(&m) {
                    if &n == start {
                        let names: Vec<String> = path.iter().map(|p| p.join("::")).collect();
                        circles.push(format!(
                            "{}: {} -> {}",
                            entry.file_name().to_string_lossy(),
                            names.join(" -> "),
                            start.join("::")
                        ));
                    } else if seen.insert(n.clone()) {
                        let mut p = path.clone();
                        p.push(n.clone());
                        stack.push((n, p));
                    }
                }
            }
        }
    }
    circles.sort();
    circles.dedup();
    assert!(circles.is_empty(), "modules that import each other: {circles:?}");
}
