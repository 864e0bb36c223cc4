//! Checks of lunarlab's own code that the compiler and clippy do not make.
//!
//! [`module_graph`] reads a crate's `src/` into a graph of its top-level
//! modules (`a.rs`, `a/mod.rs` and everything under `a/` are module `a`):
//! an edge `a -> b` when code of `a` names `b` through `crate::`, `super::`
//! or `self::`, directly or through a name the crate root re-exports from
//! `b`. Test modules (from `#[cfg(test)]` on) and the crate root itself are
//! left out: tests may reach anywhere, and the root only declares and
//! re-exports. [`circles`] finds the graph's cycles (Tarjan's strongly
//! connected components), each a set of modules that import one another.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each top-level module and the modules it imports.
pub type Graph = BTreeMap<String, BTreeSet<String>>;

/// The code of a file without comments, string contents and test modules.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                let mut last = ' ';
                for c in chars.by_ref() {
                    if last == '*' && c == '/' {
                        break;
                    }
                    last = c;
                }
            }
            '"' => {
                let mut escaped = false;
                for c in chars.by_ref() {
                    if !escaped && c == '"' {
                        break;
                    }
                    escaped = !escaped && c == '\\';
                }
                out.push_str("\"\"");
            }
            c => out.push(c),
        }
    }
    out
}

/// `a::{b, c::{d}}` as the paths `a::b` and `a::c::d`.
fn expand(tree: &str) -> Vec<String> {
    let Some(open) = tree.find('{') else {
        return vec![tree.to_string()];
    };
    let close = tree.rfind('}').filter(|&c| c > open).unwrap_or(tree.len());
    let (prefix, inner) = (&tree[..open], &tree[open + 1..close]);
    let (mut items, mut depth, mut current) = (Vec::new(), 0, String::new());
    for c in inner.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    items.push(current);
    items
        .iter()
        .filter(|i| !i.is_empty())
        .flat_map(|i| expand(i))
        .map(|p| format!("{prefix}{p}"))
        .collect()
}

/// Every path of `code` that starts with `crate`, `super` or `self`: in
/// `use` trees and inline.
fn paths(code: &str) -> Vec<Vec<String>> {
    let bytes = code.as_bytes();
    let mut found = Vec::new();
    for (at, _) in code.match_indices("use") {
        let before = at.checked_sub(1).map(|i| bytes[i]);
        let after = bytes.get(at + 3).copied();
        let starts = before.is_none_or(|b| b.is_ascii_whitespace() || b"{};)".contains(&b));
        if !(starts && after.is_some_and(|b| b.is_ascii_whitespace())) {
            continue;
        }
        let end = code[at..].find(';').map_or(code.len(), |e| at + e);
        let tree: String = code[at + 3..end]
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        found.extend(expand(&tree));
    }
    for start in ["crate::", "super::", "self::"] {
        for (at, _) in code.match_indices(start) {
            let boundary =
                at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
            if boundary {
                let end = code[at..]
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                    .map_or(code.len(), |e| at + e);
                found.push(code[at..end].to_string());
            }
        }
    }
    found
        .into_iter()
        .map(|p| {
            p.split("::")
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        })
        .collect()
}

/// A crate's source files, as (module path, text): `lib.rs` and `main.rs`
/// are the root `[]`, `a/mod.rs` and `a.rs` are `[a]`.
fn sources(src: &Path) -> std::io::Result<Vec<(Vec<String>, String)>> {
    let mut files = Vec::new();
    let mut pending = vec![src.to_path_buf()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir)? {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let relative = path.strip_prefix(src).unwrap_or(&path).with_extension("");
                let mut module: Vec<String> = relative
                    .iter()
                    .map(|s| s.to_string_lossy().into_owned())
                    .collect();
                if module.last().is_some_and(|m| m == "mod")
                    || module == ["lib"]
                    || module == ["main"]
                {
                    module.pop();
                }
                files.push((module, std::fs::read_to_string(&path)?));
            }
        }
    }
    files.sort();
    Ok(files)
}

/// The graph of a crate's top-level modules, from its `src/` folder.
pub fn module_graph(src: &Path) -> std::io::Result<Graph> {
    let files = sources(src)?;
    let tops: BTreeSet<String> = files
        .iter()
        .filter_map(|(m, _)| m.first().cloned())
        .collect();
    // Names the root re-exports, and the module each comes from.
    let mut reexported = BTreeMap::new();
    for (_, text) in files.iter().filter(|(m, _)| m.is_empty()) {
        for path in paths(&code_of(text)) {
            let path: Vec<&String> = path
                .iter()
                .skip_while(|s| *s == "crate" || *s == "self")
                .collect();
            if let (Some(first), Some(last)) = (path.first(), path.last()) {
                if tops.contains(*first) {
                    reexported.insert((*last).clone(), (*first).clone());
                }
            }
        }
    }
    let mut graph = Graph::new();
    for (module, text) in files.iter().filter(|(m, _)| !m.is_empty()) {
        let edges = graph.entry(module[0].clone()).or_default();
        for path in paths(&code_of(text)) {
            let absolute: Vec<String> = match path.first().map(String::as_str) {
                Some("crate") => path[1..].to_vec(),
                Some("self") => [&module[..], &path[1..]].concat(),
                Some("super") => {
                    let ups = path.iter().take_while(|s| *s == "super").count();
                    let keep = module.len().saturating_sub(ups);
                    [&module[..keep], &path[ups..]].concat()
                }
                _ => continue,
            };
            let target = match absolute.first() {
                Some(first) if tops.contains(first) => first.clone(),
                Some(first) => match reexported.get(first) {
                    Some(from) => from.clone(),
                    None => continue,
                },
                None => continue,
            };
            if target != module[0] {
                edges.insert(target);
            }
        }
    }
    Ok(graph)
}

/// The graph's circles: each set of two or more modules that reach one
/// another, sorted.
pub fn circles(graph: &Graph) -> Vec<Vec<String>> {
    struct Tarjan<'g> {
        graph: &'g Graph,
        index: BTreeMap<&'g str, (usize, usize)>,
        stack: Vec<&'g str>,
        found: Vec<Vec<String>>,
    }
    impl<'g> Tarjan<'g> {
        fn visit(&mut self, v: &'g str) -> usize {
            let n = self.index.len();
            self.index.insert(v, (n, n));
            self.stack.push(v);
            let mut low = n;
            for w in self.graph.get(v).into_iter().flatten() {
                let w = w.as_str();
                low = match self.index.get(w) {
                    None => low.min(self.visit(w)),
                    Some(&(i, _)) if self.stack.contains(&w) => low.min(i),
                    Some(_) => low,
                };
            }
            self.index.insert(v, (n, low));
            if low == n {
                let at = self.stack.iter().position(|&s| s == v).unwrap_or(0);
                let mut component: Vec<String> = self.stack.drain(at..).map(String::from).collect();
                if component.len() > 1 {
                    component.sort();
                    self.found.push(component);
                }
            }
            low
        }
    }
    let mut t = Tarjan {
        graph,
        index: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !t.index.contains_key(v.as_str()) {
            t.visit(v);
        }
    }
    t.found.sort();
    t.found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crate's `src/` of these files, in a temporary folder.
    fn crate_of(files: &[(&str, &str)]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for (path, text) in files {
            let path = dir.path().join(path);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, text).unwrap();
        }
        dir
    }

    #[test]
    fn a_circle_through_a_use_tree_and_a_reexport_is_found() {
        let dir = crate_of(&[
            ("lib.rs", "mod a; mod b; mod c;\npub use c::Thing;\n"),
            (
                "a.rs",
                "use crate::{b::f, x};\n// use crate::c; in a comment\n",
            ),
            ("b.rs", "pub fn f() { crate::Thing::new(); }\n"),
            ("c.rs", "use super::a;\npub struct Thing;\n"),
        ]);
        let graph = module_graph(dir.path()).unwrap();
        assert_eq!(
            circles(&graph),
            vec![vec!["a".to_string(), "b".into(), "c".into()]]
        );
    }

    #[test]
    fn submodules_tests_and_strings_make_no_circle() {
        let dir = crate_of(&[
            ("lib.rs", "mod a; mod b;\n"),
            ("a.rs", "mod inner;\nuse crate::b::g;\npub fn h() {}\n"),
            ("a/inner.rs", "use super::h;\n"),
            ("b.rs", "pub fn g() { let s = \"crate::a::h\"; }\n#[cfg(test)]\nmod tests { use crate::a::h; }\n"),
        ]);
        let graph = module_graph(dir.path()).unwrap();
        assert!(circles(&graph).is_empty(), "{graph:?}");
        assert_eq!(graph["a"], BTreeSet::from(["b".to_string()]));
    }
}
