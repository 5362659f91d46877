//! ARCHITECTURE.md checks itself: its table names every module of `src/` and what each may
//! import, and this test reads the imports of every file (`use crate::…`, `use super::…` and
//! paths written out in code) and fails when a module imports one its row does not allow,
//! when a module has no row (or a row names no module), when the imports form a circle, or
//! when a model module imports the GUI.

#![cfg(not(target_arch = "wasm32"))]

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Crates only the app may use: the model never imports a GUI.
const GUI_CRATES: [&str; 4] = ["egui", "eframe", "egui_plot", "egui_kittest"];

/// A module's path (`plant::motor`) for each source file, with its text.
fn modules() -> BTreeMap<String, String> {
    fn walk(dir: &Path, out: &mut BTreeMap<String, String>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            panic!("cannot read {}", dir.display());
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let relative = path
                .strip_prefix("src")
                .expect("under src")
                .with_extension("");
            let parts: Vec<String> = relative
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            // The binaries are crates of their own over the library; lib.rs is the root.
            if parts.first().is_some_and(|p| p == "bin") || parts == ["lib"] {
                continue;
            }
            let mut parts = parts;
            if parts.last().is_some_and(|p| p == "mod") {
                parts.pop();
            }
            let text = std::fs::read_to_string(&path).expect("readable source");
            out.insert(parts.join("::"), text);
        }
    }
    let mut out = BTreeMap::new();
    walk(Path::new("src"), &mut out);
    out
}

/// The code of a file without its comments (line comments and doc comments; the sources
/// use no block comments) and string literals' contents.
fn code_lines(text: &str) -> impl Iterator<Item = String> + '_ {
    text.lines().map(|line| {
        let mut code = String::new();
        let mut in_string = false;
        let mut previous = ' ';
        for c in line.chars() {
            if in_string {
                if c == '"' && previous != '\\' {
                    in_string = false;
                    code.push('"');
                }
            } else if c == '"' {
                in_string = true;
                code.push('"');
            } else if c == '/' && previous == '/' {
                code.pop();
                break;
            } else {
                code.push(c);
            }
            previous = if previous == '\\' && c == '\\' {
                ' '
            } else {
                c
            };
        }
        code
    })
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths that follow `prefix::` in `code`, each as its segments; `prefix::{a, b::c}`
/// gives `a` and `b::c`.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let needle = format!("{prefix}::");
    let mut rest = code;
    while let Some(at) = rest.find(&needle) {
        let before = rest[..at].chars().next_back();
        rest = &rest[at + needle.len()..];
        if before.is_some_and(|c| is_ident(c) || c == ':') {
            continue;
        }
        found.extend(expand(Vec::new(), rest));
    }
    found
}

/// The path at the start of `text` after `head::`, its brace group expanded one level:
/// `plant::{Plant, motor::Driver}` is `plant::Plant` and `plant::motor::Driver`.
fn expand(head: Vec<String>, text: &str) -> Vec<Vec<String>> {
    let mut path = head;
    let mut rest = text;
    loop {
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            return group[..end]
                .split(',')
                .map(str::trim)
                .filter(|item| !item.is_empty())
                .flat_map(|item| expand(path.clone(), item))
                .collect();
        }
        let end = rest.find(|c: char| !is_ident(c)).unwrap_or(rest.len());
        if end == 0 {
            break;
        }
        path.push(rest[..end].to_string());
        match rest[end..].strip_prefix("::") {
            Some(next) => rest = next,
            None => break,
        }
    }
    vec![path]
}

/// The module a path names: its longest prefix that is a module.
fn resolve(path: &[String], known: &BTreeSet<String>) -> Option<String> {
    (1..=path.len())
        .rev()
        .map(|n| path[..n].join("::"))
        .find(|candidate| known.contains(candidate))
}

/// Each module's imports of the crate's other modules (its own submodules among them), with
/// the line that shows each; and each path through the crate's root that names no module.
fn imports(
    modules: &BTreeMap<String, String>,
) -> (BTreeMap<String, BTreeMap<String, String>>, Vec<String>) {
    let known: BTreeSet<String> = modules.keys().cloned().collect();
    let mut graph = BTreeMap::new();
    let mut unresolved = Vec::new();
    for (module, text) in modules {
        let parent: Vec<String> = {
            let mut parts: Vec<String> = module.split("::").map(str::to_string).collect();
            parts.pop();
            parts
        };
        let own: Vec<String> = module.split("::").map(str::to_string).collect();
        let children: Vec<String> = known
            .iter()
            .filter_map(|k| k.strip_prefix(&format!("{module}::")))
            .filter(|rest| !rest.contains("::"))
            .map(str::to_string)
            .collect();
        let mut edges: BTreeMap<String, String> = BTreeMap::new();
        // Inside an inline module (the unit tests at the end of a file), `super` is the
        // file's module; above it, the module's parent.
        let mut in_inline_module = false;
        for line in code_lines(text) {
            let trimmed = line.trim_start();
            if trimmed.starts_with("mod ") && trimmed.trim_end().ends_with('{') {
                in_inline_module = true;
            }
            let super_base = if in_inline_module { &own } else { &parent };
            let mut paths: Vec<Vec<String>> = paths_after(&line, "crate");
            for relative in paths_after(&line, "super") {
                let mut full = super_base.clone();
                full.extend(relative);
                paths.push(full);
            }
            // A folder's own submodules by their bare names (`use state::AppState`).
            for child in &children {
                for relative in paths_after(&line, child) {
                    let mut full = own.clone();
                    full.push(child.clone());
                    full.extend(relative);
                    paths.push(full);
                }
            }
            for path in paths {
                if path.is_empty() {
                    continue;
                }
                match resolve(&path, &known) {
                    Some(target) => {
                        if target != *module {
                            edges
                                .entry(target)
                                .or_insert_with(|| line.trim().to_string());
                        }
                    }
                    // An item of the crate's root (a re-export in lib.rs).
                    None => unresolved.push(format!("{module}: `{}`", line.trim())),
                }
            }
        }
        graph.insert(module.clone(), edges);
    }
    (graph, unresolved)
}

/// The table of ARCHITECTURE.md: each module named in a row's first cell, with the modules
/// of the crate named (in backticks) in its last cell.
fn rules(known: &BTreeSet<String>) -> (BTreeMap<String, BTreeSet<String>>, Vec<String>) {
    let text = std::fs::read_to_string("ARCHITECTURE.md").expect("ARCHITECTURE.md");
    let backticked = |cell: &str| -> Vec<String> {
        cell.split('`')
            .skip(1)
            .step_by(2)
            .map(|s| s.trim().to_string())
            .collect()
    };
    let mut rules = BTreeMap::new();
    let mut stale = Vec::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | module | owns | may import |
        if cells.len() != 5 || !cells[1].starts_with('`') {
            continue;
        }
        let allowed: BTreeSet<String> = backticked(cells[3])
            .into_iter()
            .filter(|name| known.contains(name))
            .collect();
        for name in backticked(cells[1]) {
            if !known.contains(&name) {
                stale.push(name.clone());
            }
            rules.insert(name, allowed.clone());
        }
    }
    (rules, stale)
}

/// A circle of imports, if there is one, as its modules in order.
fn circle(graph: &BTreeMap<String, BTreeMap<String, String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeMap<String, String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flat_map(|edges| edges.keys()) {
            match state.get(next.as_str()) {
                Some(1) => {
                    let start = stack.iter().position(|n| n == next).unwrap_or(0);
                    let mut found = stack[start..].to_vec();
                    found.push(next.clone());
                    return Some(found);
                }
                Some(_) => {}
                None => {
                    if let Some(found) = visit(next, graph, state, stack) {
                        return Some(found);
                    }
                }
            }
        }
        stack.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        if !state.contains_key(node) {
            if let Some(found) = visit(node, graph, &mut state, &mut Vec::new()) {
                return Some(found);
            }
        }
    }
    None
}

#[test]
fn every_module_has_a_row_and_imports_only_what_it_allows() {
    let modules = modules();
    let known: BTreeSet<String> = modules.keys().cloned().collect();
    let (rules, stale) = rules(&known);
    assert!(
        stale.is_empty(),
        "ARCHITECTURE.md names modules that do not exist: {stale:?}"
    );
    let missing: Vec<&String> = known.iter().filter(|m| !rules.contains_key(*m)).collect();
    assert!(
        missing.is_empty(),
        "modules without a row in ARCHITECTURE.md: {missing:?}"
    );
    let (graph, unresolved) = imports(&modules);
    assert!(
        unresolved.is_empty(),
        "paths through the crate's root instead of the module that owns the item:\n{}",
        unresolved.join("\n")
    );
    let mut broken = Vec::new();
    for (module, edges) in &graph {
        for (target, line) in edges {
            // A folder module declares its submodules, so it may import them unsaid.
            let own_submodule = target.starts_with(&format!("{module}::"));
            if !own_submodule && !rules[module].contains(target) {
                broken.push(format!("{module} imports {target}: {line}"));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "imports that ARCHITECTURE.md does not allow:\n{}",
        broken.join("\n")
    );
}

#[test]
fn the_imports_form_no_circle() {
    let (graph, _) = imports(&modules());
    if let Some(found) = circle(&graph) {
        panic!("an import circle: {}", found.join(" -> "));
    }
}

#[test]
fn the_model_never_imports_the_gui() {
    let mut found = Vec::new();
    for (module, text) in modules() {
        if module == "app" || module.starts_with("app::") {
            continue;
        }
        for line in code_lines(&text) {
            for gui in GUI_CRATES {
                if !paths_after(&line, gui).is_empty() {
                    found.push(format!("{module}: {}", line.trim()));
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_reader_sees_imports_circles_and_brace_groups() {
    let line = "use crate::plant::{Plant, motor::Driver}; let x = super::theme::INK; // crate::sim";
    let code: Vec<String> = code_lines(line).collect();
    let path = |p: &str| p.split("::").map(str::to_string).collect::<Vec<_>>();
    assert_eq!(
        paths_after(&code[0], "crate"),
        vec![path("plant::Plant"), path("plant::motor::Driver")],
        "the brace group is expanded, and the comment is not code"
    );
    assert_eq!(
        paths_after("use super::{lines, theme::TimeAxis};", "super"),
        vec![
            vec!["lines".to_string()],
            vec!["theme".to_string(), "TimeAxis".to_string()]
        ]
    );
    assert!(paths_after("my_crate::thing", "crate").is_empty());
    let strings: Vec<String> = code_lines(r#"let s = "crate::sim"; crate::plant::x"#).collect();
    assert_eq!(
        paths_after(&strings[0], "crate"),
        vec![vec!["plant".to_string(), "x".to_string()]]
    );
    let mut graph: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    graph
        .entry("a".into())
        .or_default()
        .insert("b".into(), String::new());
    graph
        .entry("b".into())
        .or_default()
        .insert("c".into(), String::new());
    assert_eq!(circle(&graph), None);
    graph
        .entry("c".into())
        .or_default()
        .insert("a".into(), String::new());
    assert_eq!(
        circle(&graph),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}
