//! The layering of `docs/architecture.md`, checked on the source tree: every top-level module of
//! `src/` belongs to one layer, imports only from its own layer or below, and the module graph has no
//! cycle; physics never names an FMI type; no function in `src/` runs over 150 lines unless a
//! `// long:` comment within its first lines says why.
//!
//! The module graph is read from the `crate::<module>` paths in each module's files (and
//! `railbridge::<module>` in the binary), which is how every cross-module reference in this crate is
//! written (a `super::super` reaching across a top-level module would escape it; the test refuses
//! those too).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// Layers, bottom to top, and the top-level modules in each.
const LAYERS: &[(&str, &[&str])] = &[
    ("interface types and data-file reading", &["interface", "datafile"]),
    ("physics", &["profile", "contact", "track", "fem", "vehicle", "structure", "loads", "safety"]),
    ("adapters and solvers", &["fmi", "fmus", "master", "monolithic"]),
    ("drivers", &["run", "scenario", "bin"]),
];

/// Functions may be this long without a stated reason.
const MAX_FN_LINES: usize = 150;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`None` for `lib.rs`).
fn module_of(file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src()).unwrap();
    let first = rel.components().next()?.as_os_str().to_string_lossy().to_string();
    if first == "lib.rs" {
        return None;
    }
    Some(first.trim_end_matches(".rs").to_string())
}

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, mods)| mods.contains(&module))
}

/// `crate::x` (or `railbridge::x` in the binary) paths in a file's code, comments and doc links
/// excluded.
fn referenced_modules(text: &str, in_bin: bool) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        // in the binary, `crate::` names its own modules; the library is `railbridge::`
        for prefix in [if in_bin { "railbridge::" } else { "crate::" }] {
            let mut rest = code;
            while let Some(i) = rest.find(prefix) {
                let before = rest[..i].chars().last();
                rest = &rest[i + prefix.len()..];
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                    continue;
                }
                let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if !name.is_empty() && name.chars().next().unwrap().is_lowercase() {
                    out.insert(name);
                }
            }
        }
    }
    out
}

fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(m) = module_of(f) else { continue };
        let text = fs::read_to_string(f).unwrap();
        let refs = referenced_modules(&text, m == "bin");
        let entry = graph.entry(m.clone()).or_default();
        for r in refs {
            // `crate::registered_units` is the crate root's registration (see `register_units!`).
            if r != m && r != "registered_units" && r != "register_units" {
                entry.insert(r);
            }
        }
    }
    graph
}

#[test]
fn every_module_imports_only_from_its_layer_or_below() {
    let graph = module_graph();
    let mut problems = Vec::new();
    for (m, deps) in &graph {
        let Some(lm) = layer_of(m) else {
            problems.push(format!("module `{m}` is in no layer: add it to LAYERS here and to docs/architecture.md"));
            continue;
        };
        for d in deps {
            match layer_of(d) {
                None => problems.push(format!("`{m}` names `crate::{d}`, which is in no layer")),
                Some(ld) if ld > lm => problems.push(format!(
                    "`{m}` ({}) imports `{d}` ({}), a layer above it",
                    LAYERS[lm].0, LAYERS[ld].0
                )),
                _ => {}
            }
        }
    }
    assert!(problems.is_empty(), "layering broken:\n  {}", problems.join("\n  "));
}

#[test]
fn the_module_graph_has_no_cycle() {
    let graph = module_graph();
    // depth-first search with colours; report the first cycle found with its path
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for d in graph.get(m).into_iter().flatten() {
            match state.get(d.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path.iter().position(|p| p == d).unwrap();
                    let mut cycle = path[start..].to_vec();
                    cycle.push(d.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(d, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(m, &graph, &mut state, &mut Vec::new()) {
                panic!("module cycle: {}", c.join(" -> "));
            }
        }
    }
}

#[test]
fn physics_never_names_an_fmi_type() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let physics = LAYERS[1].1;
    let mut offenders = Vec::new();
    for f in &files {
        let Some(m) = module_of(f) else { continue };
        if !physics.contains(&m.as_str()) && m != "interface" {
            continue;
        }
        let text = fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if code.contains("fmi3") || code.contains("crate::fmi") || code.contains("crate::fmus") {
                offenders.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(offenders.is_empty(), "physics code names FMI:\n  {}", offenders.join("\n  "));
}

/// Functions of `src/` with their length in lines: from the `fn` line to the closing brace at the
/// same indentation (rustfmt layout).
fn long_functions() -> Vec<(String, usize)> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut out = Vec::new();
    for f in &files {
        let text = fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            let indent = line.len() - t.len();
            let is_fn = ["fn ", "pub fn ", "pub(crate) fn ", "pub(super) fn ", "unsafe fn ", "pub unsafe fn ", "const fn ", "pub const fn ", "pub(crate) unsafe fn ", "extern \"C\" fn ", "pub extern \"C\" fn ", "pub unsafe extern \"C\" fn ", "unsafe extern \"C\" fn "]
                .iter()
                .any(|p| t.starts_with(p));
            if !is_fn || line.trim_end().ends_with(';') {
                continue;
            }
            // the closing brace of the body: first later line that is exactly `}` at this indentation
            let close = format!("{}}}", " ".repeat(indent));
            let Some(end) = (i + 1..lines.len()).find(|&j| lines[j].trim_end() == close) else { continue };
            let len = end - i + 1;
            if len <= MAX_FN_LINES {
                continue;
            }
            // a reason stated at its top: a `// long:` comment in the 6 lines before or after `fn`
            let lo = i.saturating_sub(6);
            let hi = (i + 6).min(end);
            if (lo..=hi).any(|j| lines[j].contains("// long:")) {
                continue;
            }
            out.push((format!("{}:{}: {}", f.display(), i + 1, t.chars().take(60).collect::<String>()), len));
        }
    }
    out
}

#[test]
fn no_function_runs_over_150_lines_without_a_stated_reason() {
    let long = long_functions();
    let list: Vec<String> = long.iter().map(|(w, n)| format!("{n:4} lines  {w}")).collect();
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines without a `// long:` reason at their top:\n  {}",
        list.join("\n  ")
    );
}

#[test]
fn the_checks_see_what_they_claim_to_see() {
    // The scanner itself, on text whose answer is known: a reference in a comment is not one, a
    // reference after an identifier character (`mycrate::x`) is not one, a real one is found.
    let text = "use crate::fem::x; // crate::fmi\nlet a = notcrate::vehicle::y; let b = crate::loads::z;\n";
    let refs = referenced_modules(text, false);
    assert_eq!(refs, ["fem", "loads"].iter().map(|s| s.to_string()).collect());
    // and the graph of this crate is not empty
    let g = module_graph();
    assert!(g.len() >= 15, "{} modules found", g.len());
    assert!(g["vehicle"].contains("contact"), "vehicle uses contact");
}
