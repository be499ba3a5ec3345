//! The core's layers point one way: no module of `src/` refers to a layer above its own, and
//! the modules inside one layer form no cycle (the table in `src/lib.rs`).
//!
//! A reference is any path that starts at `crate::` or `super::` in code (comments and string
//! literals do not count), in a `use` item, a `use` group or a fully qualified path. Inside a
//! layer, a module names its sibling (`super::body::Body`), never the layer's own re-export
//! (`super::Body`), so that every edge between modules is seen.

use std::collections::BTreeMap;
use std::path::Path;

/// The layers, lowest first; a module may use its own layer and those before it.
const LAYERS: &[&str] = &["geometry", "spec", "friction", "model", "robot", "task", "runners"];

/// One reference from a file: the module it names (`["friction", "body"]`, or `["friction"]`
/// for the layer itself, `[]` for the crate root) and the line it is on.
struct Reference {
    target: Vec<String>,
    line: usize,
}

/// `text` with comments and the contents of string and character literals blanked to spaces,
/// newlines kept (so that line numbers stay right).
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r' && matches!(c.get(i + 1), Some('"') | Some('#')) && !ident_char(c.get(i.wrapping_sub(1)))
        {
            // Raw string r#"..."#: closed by a quote and as many hashes.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            while j < c.len() && !(c[j] == '"' && (1..=hashes).all(|k| c.get(j + k) == Some(&'#'))) {
                j += 1;
            }
            let end = (j + 1 + hashes).min(c.len());
            out.extend(c[i..end].iter().map(|&ch| blank(ch)));
            i = end;
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' && (c.get(i + 1) == Some(&'\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal ('x', '\n', '\u{..}'); a lifetime ('a) has no closing quote.
            let mut j = i + 1;
            if c.get(j) == Some(&'\\') {
                j += 2;
            } else {
                j += 1;
            }
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            let end = (j + 1).min(c.len());
            out.extend(c[i..end].iter().map(|&ch| blank(ch)));
            i = end;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn ident_char(c: Option<&char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || *c == '_')
}

/// The identifier starting at `i` (after spaces), and the index after it.
fn ident_at(c: &[char], mut i: usize) -> (String, usize) {
    while i < c.len() && c[i].is_whitespace() {
        i += 1;
    }
    let start = i;
    while ident_char(c.get(i)) {
        i += 1;
    }
    (c[start..i].iter().collect(), i)
}

/// Whether `::` follows `i` (after spaces); the index after it.
fn colons_at(c: &[char], mut i: usize) -> Option<usize> {
    while i < c.len() && c[i].is_whitespace() {
        i += 1;
    }
    (c.get(i) == Some(&':') && c.get(i + 1) == Some(&':')).then_some(i + 2)
}

/// The paths that continue at `i`, up to `depth` segments each, with `{a::b, c}` groups
/// expanded: `spec::{Scenario, check::finite}` gives `[spec, Scenario]` and `[spec, check]`.
fn continuations(c: &[char], i: usize, depth: usize) -> Vec<Vec<String>> {
    if depth == 0 {
        return vec![Vec::new()];
    }
    let mut j = i;
    while j < c.len() && c[j].is_whitespace() {
        j += 1;
    }
    if c.get(j) == Some(&'{') {
        let mut out = Vec::new();
        let mut k = j + 1;
        loop {
            out.extend(continuations(c, k, depth));
            // Skip to the comma that ends this item at this group's depth, or its closing brace.
            let mut nest = 0;
            while k < c.len() {
                match c[k] {
                    '{' => nest += 1,
                    '}' if nest == 0 => return out,
                    '}' => nest -= 1,
                    ',' if nest == 0 => break,
                    _ => {}
                }
                k += 1;
            }
            k += 1;
            if k >= c.len() {
                return out;
            }
        }
    }
    let (name, after) = ident_at(c, j);
    if name.is_empty() {
        return vec![Vec::new()];
    }
    match colons_at(c, after) {
        Some(next) => continuations(c, next, depth - 1)
            .into_iter()
            .map(|rest| std::iter::once(name.clone()).chain(rest).collect())
            .collect(),
        None => vec![vec![name]],
    }
}

/// Every `crate::` and `super::` reference in the code of the file at module path `module`
/// (`["friction", "body"]` for `src/friction/body.rs`), as absolute module paths.
fn references(module: &[String], text: &str) -> Vec<Reference> {
    let code = code_only(text);
    let c: Vec<char> = code.chars().collect();
    let mut line_of = Vec::with_capacity(c.len());
    let mut line = 1;
    for &ch in &c {
        line_of.push(line);
        if ch == '\n' {
            line += 1;
        }
    }
    // Inline modules (`mod tests { ... }`) open at these brace depths.
    let mut inline_mods: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        match c[i] {
            '{' => {
                depth += 1;
                i += 1;
                continue;
            }
            '}' => {
                depth = depth.saturating_sub(1);
                if inline_mods.last() == Some(&depth) {
                    inline_mods.pop();
                }
                i += 1;
                continue;
            }
            _ => {}
        }
        if !ident_char(Some(&c[i])) || ident_char(c.get(i.wrapping_sub(1))) {
            i += 1;
            continue;
        }
        let (word, after) = ident_at(&c, i);
        if word == "mod" {
            let (_, name_end) = ident_at(&c, after);
            let mut k = name_end;
            while k < c.len() && c[k].is_whitespace() {
                k += 1;
            }
            if c.get(k) == Some(&'{') {
                inline_mods.push(depth);
            }
        }
        let mut base: Option<(Vec<String>, usize)> = None;
        if word == "crate" {
            if let Some(next) = colons_at(&c, after) {
                base = Some((Vec::new(), next));
            }
        } else if word == "super" && !(i >= 2 && c[i - 1] == ':' && c[i - 2] == ':') {
            let mut ups = 1;
            let mut next = colons_at(&c, after);
            while let Some(n) = next {
                let (w, a) = ident_at(&c, n);
                if w != "super" {
                    break;
                }
                ups += 1;
                next = colons_at(&c, a);
            }
            if let Some(n) = next {
                // The first `inline_mods.len()` steps up stay inside this file.
                if ups > inline_mods.len() {
                    let up_files = ups - inline_mods.len();
                    let keep = module.len().saturating_sub(up_files);
                    base = Some((module[..keep].to_vec(), n));
                }
            }
        }
        if let Some((prefix, at)) = base {
            for rest in continuations(&c, at, 2) {
                let full: Vec<String> = prefix.iter().cloned().chain(rest).collect();
                out.push(Reference { target: full, line: line_of[i] });
            }
        }
        i = after;
    }
    out
}

/// The module a reference lands in: `[layer, module]` for a module file of a layer, `[layer]`
/// for the layer itself (its `mod.rs` and re-exports), `[]` for the crate root.
fn resolve(target: &[String], modules: &BTreeMap<String, Vec<String>>) -> Vec<String> {
    match target {
        [layer, module, ..] if modules.get(layer).is_some_and(|m| m.contains(module)) => {
            vec![layer.clone(), module.clone()]
        }
        [layer, ..] if LAYERS.contains(&layer.as_str()) => vec![layer.clone()],
        _ => Vec::new(),
    }
}

/// Every breach of the layering in `files` (path under `src/` → text), one message each.
fn breaches(files: &BTreeMap<String, String>) -> Vec<String> {
    let mut modules: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut module_of: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    let mut out = Vec::new();
    for path in files.keys() {
        if path == "lib.rs" {
            continue;
        }
        let parts: Vec<&str> = path.trim_end_matches(".rs").split('/').collect();
        if !LAYERS.contains(&parts[0]) || parts.len() > 2 || (parts.len() == 1) {
            out.push(format!("src/{path}: not in a layer folder ({})", LAYERS.join(", ")));
            continue;
        }
        let mut module = vec![parts[0].to_string()];
        if parts.len() == 2 && parts[1] != "mod" {
            module.push(parts[1].to_string());
            modules.entry(parts[0].to_string()).or_default().push(parts[1].to_string());
        }
        module_of.insert(path, module);
    }
    let rank = |layer: &str| LAYERS.iter().position(|l| *l == layer).expect("a layer");
    // Edges between modules of one layer: (from, to) → the line of the first reference.
    let mut edges: BTreeMap<(Vec<String>, Vec<String>), (String, usize)> = BTreeMap::new();
    for (path, module) in &module_of {
        let own = rank(&module[0]);
        for r in references(module, &files[*path]) {
            let to = resolve(&r.target, &modules);
            let at = format!("src/{path}:{}", r.line);
            let Some(layer) = to.first() else {
                out.push(format!("{at}: `{}` goes through the crate root; name the layer", r.target.join("::")));
                continue;
            };
            if rank(layer) > own {
                out.push(format!("{at}: {} refers up to {}", module[0], to.join("::")));
            } else if rank(layer) == own && to != *module {
                if to.len() == 1 {
                    out.push(format!(
                        "{at}: `{}` names the layer's re-export; name the sibling module",
                        r.target.join("::")
                    ));
                } else if module.len() == 2 {
                    edges.entry((module.clone(), to)).or_insert((at, r.line));
                }
            }
        }
    }
    // A cycle among the modules of a layer: depth-first search with a path stack.
    let mut graph: BTreeMap<Vec<String>, Vec<Vec<String>>> = BTreeMap::new();
    for (from, to) in edges.keys() {
        graph.entry(from.clone()).or_default().push(to.clone());
    }
    fn visit(
        node: &Vec<String>,
        graph: &BTreeMap<Vec<String>, Vec<Vec<String>>>,
        stack: &mut Vec<Vec<String>>,
        done: &mut Vec<Vec<String>>,
        cycles: &mut Vec<Vec<Vec<String>>>,
    ) {
        if let Some(start) = stack.iter().position(|n| n == node) {
            cycles.push(stack[start..].to_vec());
            return;
        }
        if done.contains(node) {
            return;
        }
        stack.push(node.clone());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, stack, done, cycles);
        }
        stack.pop();
        done.push(node.clone());
    }
    let mut cycles = Vec::new();
    let mut done = Vec::new();
    for node in graph.keys() {
        visit(node, &graph, &mut Vec::new(), &mut done, &mut cycles);
    }
    for cycle in cycles {
        let steps: Vec<String> = (0..cycle.len())
            .map(|k| {
                let (from, to) = (&cycle[k], &cycle[(k + 1) % cycle.len()]);
                format!("{} -> {} ({})", from.join("::"), to.join("::"), edges[&(from.clone(), to.clone())].0)
            })
            .collect();
        out.push(format!("cycle inside a layer: {}", steps.join(", ")));
    }
    out
}

/// Every `.rs` file under `dir`, keyed by its path relative to `root` with `/` separators.
fn read_tree(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            read_tree(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let key = path.strip_prefix(root).expect("under src/").to_string_lossy().replace('\\', "/");
            out.insert(key, std::fs::read_to_string(&path).expect("a readable source file"));
        }
    }
}

#[test]
fn no_module_refers_to_a_higher_layer_or_closes_a_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = BTreeMap::new();
    read_tree(&src, &src, &mut files);
    assert!(files.len() > 20, "read {} files from {}", files.len(), src.display());
    let found = breaches(&files);
    assert!(found.is_empty(), "the layers must point one way:\n{}", found.join("\n"));
}

fn tree(files: &[(&str, &str)]) -> BTreeMap<String, String> {
    files.iter().map(|(p, t)| (p.to_string(), t.to_string())).collect()
}

#[test]
fn an_upward_reference_is_named_by_file_and_line() {
    let files = tree(&[
        ("geometry/mod.rs", "mod shape;"),
        ("geometry/shape.rs", "//! Shapes.\n\nuse crate::spec::{check::finite, Scenario};\n"),
        ("spec/mod.rs", "pub(crate) mod check;"),
        ("spec/check.rs", "pub fn finite() {}"),
    ]);
    let found = breaches(&files);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].starts_with("src/geometry/shape.rs:3: geometry refers up to spec::check"), "{found:?}");
    assert!(found[1].starts_with("src/geometry/shape.rs:3: geometry refers up to spec"), "{found:?}");
}

#[test]
fn fully_qualified_and_super_paths_count_and_comments_and_strings_do_not() {
    let files = tree(&[
        ("model/mod.rs", "fn f() { let x = crate::task::episode::Episode::new(); }\n"),
        ("task/mod.rs", "mod episode;"),
        ("task/episode.rs", "/// [`crate::runners::Batch`]\nconst S: &str = \"crate::runners\";\n"),
        (
            "robot/pusher.rs",
            "#[cfg(test)]\nmod tests {\n    use super::*;\n    use super::super::super::runners::sim;\n}\n",
        ),
        ("robot/mod.rs", "mod pusher;"),
        ("runners/mod.rs", "mod sim;"),
        ("runners/sim.rs", ""),
    ]);
    let found = breaches(&files);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].starts_with("src/model/mod.rs:1: model refers up to task::episode"), "{found:?}");
    assert!(found[1].starts_with("src/robot/pusher.rs:4: robot refers up to runners::sim"), "{found:?}");
}

#[test]
fn a_cycle_inside_a_layer_is_named_with_its_edges() {
    let files = tree(&[
        ("friction/mod.rs", "mod body;\nmod support;\n"),
        ("friction/body.rs", "use super::support::hull;\n"),
        ("friction/support.rs", "\nuse crate::friction::body::Body;\n"),
    ]);
    let found = breaches(&files);
    assert_eq!(
        found,
        vec!["cycle inside a layer: friction::body -> friction::support (src/friction/body.rs:1), \
              friction::support -> friction::body (src/friction/support.rs:2)"
            .to_string()],
    );
}

#[test]
fn a_sibling_named_through_the_layer_or_the_crate_root_is_refused() {
    let files = tree(&[
        ("task/mod.rs", "mod episode;\nmod seeded;\npub use seeded::stream;\n"),
        ("task/episode.rs", "use super::stream;\nuse crate::Model;\n"),
        ("task/seeded.rs", ""),
        ("stray.rs", ""),
    ]);
    let found = breaches(&files);
    assert_eq!(found.len(), 3, "{found:?}");
    assert!(found[0].starts_with("src/stray.rs: not in a layer folder"), "{found:?}");
    assert!(found[1].contains("task/episode.rs:1: `task::stream` names the layer's re-export"), "{found:?}");
    assert!(found[2].contains("task/episode.rs:2: `Model` goes through the crate root"), "{found:?}");
}
