//! No import circles between the modules of any crate under `crates/*/src`.
//!
//! Each source file is a node. File A uses file B when A names an item of B
//! by a path: a `use` tree or a path in code starting with `crate::`,
//! `super::`, `self::` or the name of one of A's own submodules. A path goes
//! to the deepest module it names; a name that module re-exports (`pub use`)
//! goes on to where it is re-exported from. Comments, string literals and
//! paths into other crates are ignored, and inline modules
//! (`mod tests { .. }`) are part of their file.
//!
//! A module is one with its submodules: uses between a module and its own
//! submodules (`super::item`, `child::item`; declaring `mod child;` is no
//! use) are inside it, and a use of `x/y.rs` by `z.rs` counts as one of
//! `x.rs` by `z.rs`, at the level where their paths part. A circle is a
//! ring of such uses among the modules of one level (`a.rs` uses `b.rs` and
//! `b.rs` uses `a.rs`, or `a/c.rs` uses `b.rs` and `b.rs` uses `a.rs`). Each
//! is reported with its modules and the uses that make it, and the test
//! fails.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fs;
use std::path::{Path, PathBuf};

/// A module path from the crate root, as its segments.
type ModPath = Vec<String>;

/// A path named in a file: where it is written and its segments as written.
struct Reference {
    file: usize,
    scope: ModPath,
    path: Vec<String>,
}

/// One crate root's module tree and the paths its files name.
#[derive(Default)]
struct ModuleTree {
    files: Vec<PathBuf>,
    /// Each file's module path.
    paths: Vec<ModPath>,
    modules: HashMap<ModPath, usize>,
    /// `(module, name)` re-exported by `pub use`, to the path as written.
    reexports: HashMap<(ModPath, String), (ModPath, Vec<String>)>,
    references: Vec<Reference>,
}

/// `src` with comments, string and character literals blanked out.
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        let ident_before = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        let end = if c[i..].starts_with(&['/', '/']) {
            c[i..]
                .iter()
                .position(|&x| x == '\n')
                .map_or(c.len(), |p| i + p)
        } else if c[i..].starts_with(&['/', '*']) {
            block_comment_end(&c, i)
        } else if c[i] == '"' {
            string_end(&c, i + 1)
        } else if !ident_before && (c[i] == 'r' || c[i..].starts_with(&['b', 'r'])) {
            raw_string_end(&c, i + if c[i] == 'b' { 2 } else { 1 }).unwrap_or(i)
        } else if c[i] == '\'' && (c.get(i + 1) == Some(&'\\') || c.get(i + 2) == Some(&'\'')) {
            char_end(&c, i + 1)
        } else {
            i
        };
        if end == i {
            out.push(c[i]);
            i += 1;
        } else {
            out.extend(
                c[i..end]
                    .iter()
                    .map(|&x| if x == '\n' { '\n' } else { ' ' }),
            );
            i = end;
        }
    }
    out
}

/// The index after the (nested) block comment starting at `i`.
fn block_comment_end(c: &[char], mut i: usize) -> usize {
    let mut depth = 0;
    while i < c.len() {
        if c[i..].starts_with(&['/', '*']) {
            depth += 1;
            i += 2;
        } else if c[i..].starts_with(&['*', '/']) {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    c.len()
}

/// The index after the closing quote of a string whose body starts at `i`.
fn string_end(c: &[char], mut i: usize) -> usize {
    while i < c.len() {
        match c[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    c.len()
}

/// The index after a raw string whose `#`s or quote start at `i`, if one does.
fn raw_string_end(c: &[char], i: usize) -> Option<usize> {
    let hashes = c[i..].iter().take_while(|&&x| x == '#').count();
    if c.get(i + hashes) != Some(&'"') {
        return None;
    }
    let mut close = vec!['"'];
    close.extend(std::iter::repeat_n('#', hashes));
    let body = i + hashes + 1;
    let found = (body..c.len()).find(|&j| c[j..].starts_with(&close));
    Some(found.map_or(c.len(), |j| j + close.len()))
}

/// The index after the closing quote of a character literal's body at `i`.
fn char_end(c: &[char], i: usize) -> usize {
    let mut j = if c[i] == '\\' { i + 2 } else { i + 1 };
    while j < c.len() && c[j] != '\'' {
        j += 1;
    }
    (j + 1).min(c.len())
}

/// Identifiers (raw ones without `r#`), `::` and single punctuation.
fn tokens(text: &str) -> Vec<String> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let word = |x: char| x.is_alphanumeric() || x == '_';
        if c[i].is_whitespace() {
            i += 1;
        } else if word(c[i]) {
            let n = c[i..].iter().take_while(|&&x| word(x)).count();
            let w: String = c[i..i + n].iter().collect();
            out.push(w);
            i += n;
            if out.last().is_some_and(|w| w == "r") && c.get(i) == Some(&'#') {
                out.pop();
                i += 1;
            }
        } else if c[i..].starts_with(&[':', ':']) {
            out.push("::".to_string());
            i += 2;
        } else {
            out.push(c[i].to_string());
            i += 1;
        }
    }
    out
}

/// Whether `t` is an identifier.
fn is_ident(t: &str) -> bool {
    t.chars().all(|x| x.is_alphanumeric() || x == '_')
}

/// Reads a `use` tree from `t[*i]`, pushing each leaf path and its name
/// (the alias, or its last segment) to `out`.
fn use_tree(t: &[String], i: &mut usize, prefix: &[String], out: &mut Vec<(Vec<String>, String)>) {
    let mut path = prefix.to_vec();
    loop {
        match t.get(*i).map(String::as_str) {
            Some("::") => *i += 1,
            Some("{") => {
                *i += 1;
                while t.get(*i).is_some_and(|x| x != "}") {
                    use_tree(t, i, &path, out);
                    if t.get(*i).is_some_and(|x| x == ",") {
                        *i += 1;
                    }
                }
                *i += 1;
                return;
            }
            Some("*") => {
                *i += 1;
                return;
            }
            Some("self") if !path.is_empty() => *i += 1,
            Some(s) if is_ident(s) && s != "as" => {
                path.push(s.to_string());
                *i += 1;
            }
            _ => break,
        }
    }
    let mut name = path.last().cloned().unwrap_or_default();
    if t.get(*i).is_some_and(|x| x == "as") {
        name = t.get(*i + 1).cloned().unwrap_or_default();
        *i += 2;
    }
    out.push((path, name));
}

/// Whether the `use` at `t[i]` is `pub`, `pub(crate)`, `pub(super)` or the like.
fn is_pub_use(t: &[String], i: usize) -> bool {
    match i.checked_sub(1).map(|j| t[j].as_str()) {
        Some("pub") => true,
        Some(")") => t[..i]
            .iter()
            .rposition(|x| x == "(")
            .is_some_and(|j| j > 0 && t[j - 1] == "pub"),
        _ => false,
    }
}

/// The segments of the path starting at `t[i]`, and the index after it.
fn path_at(t: &[String], i: usize) -> (Vec<String>, usize) {
    let n = t[i..]
        .iter()
        .take_while(|x| *x == "::" || is_ident(x))
        .count();
    let path = t[i..i + n].iter().filter(|x| *x != "::").cloned().collect();
    (path, i + n)
}

/// The file of submodule `name` declared in a file whose submodules are in `dir`.
fn module_file(dir: &Path, name: &str) -> PathBuf {
    let flat = dir.join(format!("{name}.rs"));
    if flat.exists() {
        flat
    } else {
        dir.join(name).join("mod.rs")
    }
}

/// The directory a file's submodule files are in.
fn child_dir(file: &Path, is_root: bool) -> PathBuf {
    let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
    if is_root || file.file_name().is_some_and(|n| n == "mod.rs") {
        dir
    } else {
        dir.join(file.file_stem().unwrap_or_default())
    }
}

impl ModuleTree {
    /// The module tree of the crate whose root file is `root`.
    fn read(root: &Path) -> ModuleTree {
        let mut tree = ModuleTree::default();
        tree.add_file(root.to_path_buf(), Vec::new(), true);
        tree
    }

    /// Adds `file` as module `module`, then the files it declares.
    fn add_file(&mut self, file: PathBuf, module: ModPath, is_root: bool) {
        let Ok(src) = fs::read_to_string(&file) else {
            return;
        };
        let index = self.files.len();
        self.files.push(file.clone());
        self.paths.push(module.clone());
        self.modules.insert(module.clone(), index);
        let t = tokens(&strip(&src));
        let dir = child_dir(&file, is_root);
        let mut scopes: Vec<(String, usize)> = Vec::new();
        let mut depth = 0;
        let mut i = 0;
        while i < t.len() {
            let scope: ModPath = module
                .iter()
                .cloned()
                .chain(scopes.iter().map(|s| s.0.clone()))
                .collect();
            match t[i].as_str() {
                "{" => depth += 1,
                "}" => {
                    depth -= 1;
                    if scopes.last().is_some_and(|s| s.1 == depth) {
                        scopes.pop();
                    }
                }
                "mod" if t.get(i + 1).is_some_and(|x| is_ident(x)) => {
                    let name = t[i + 1].clone();
                    let mut path = scope.clone();
                    path.push(name.clone());
                    if t.get(i + 2).is_some_and(|x| x == "{") {
                        self.modules.insert(path, index);
                        scopes.push((name, depth));
                    } else {
                        let inline = scopes.iter().map(|s| s.0.as_str());
                        let sub = dir.join(inline.collect::<PathBuf>());
                        self.add_file(module_file(&sub, &name), path, false);
                    }
                    i += 1;
                }
                "use" => {
                    let public = is_pub_use(&t, i);
                    i += 1;
                    let mut leaves = Vec::new();
                    use_tree(&t, &mut i, &[], &mut leaves);
                    self.add_use(index, &scope, leaves, public);
                    continue;
                }
                "in" if i >= 2 && t[i - 1] == "(" && t[i - 2] == "pub" => {
                    i = path_at(&t, i + 1).1;
                    continue;
                }
                // The tail of a path not read from its start (`Vec::<u8>::new`).
                "::" => {
                    i = path_at(&t, i).1;
                    continue;
                }
                s if is_ident(s) && t.get(i + 1).is_some_and(|x| x == "::") => {
                    let (path, end) = path_at(&t, i);
                    self.references.push(Reference {
                        file: index,
                        scope,
                        path,
                    });
                    i = end;
                    continue;
                }
                _ => {}
            }
            i += 1;
        }
    }

    /// Records the leaves of a `use` tree written in `scope` of file `file`.
    fn add_use(
        &mut self,
        file: usize,
        scope: &ModPath,
        leaves: Vec<(Vec<String>, String)>,
        public: bool,
    ) {
        for (path, name) in leaves {
            if public {
                self.reexports
                    .insert((scope.clone(), name), (scope.clone(), path.clone()));
            }
            self.references.push(Reference {
                file,
                scope: scope.clone(),
                path,
            });
        }
    }

    /// The module path that `path`, written in `scope`, starts from, and the
    /// rest of it; `None` for paths into other crates or to local items.
    fn absolute(&self, scope: &ModPath, path: &[String]) -> Option<ModPath> {
        let first = path.first()?.as_str();
        let mut base = scope.clone();
        let mut rest = path;
        match first {
            "crate" => {
                base.clear();
                rest = &path[1..];
            }
            "self" => rest = &path[1..],
            "super" => {
                while rest.first().is_some_and(|s| s == "super") {
                    base.pop()?;
                    rest = &rest[1..];
                }
            }
            _ => {
                let mut child = scope.clone();
                child.push(first.to_string());
                if !self.modules.contains_key(&child) {
                    return None;
                }
            }
        }
        base.extend(rest.iter().cloned());
        Some(base)
    }

    /// The file that the absolute path `path` names an item of, following
    /// re-exports.
    fn file_of(&self, path: &[String], hops: usize) -> Option<usize> {
        let n = (0..=path.len())
            .rev()
            .find(|&n| self.modules.contains_key(&path[..n]))?;
        let module = path[..n].to_vec();
        if let (Some(name), true) = (path.get(n), hops < 16) {
            if let Some((scope, target)) = self.reexports.get(&(module.clone(), name.clone())) {
                if let Some(mut to) = self.absolute(scope, target) {
                    to.extend(path[n + 1..].iter().cloned());
                    if to != path {
                        return self
                            .file_of(&to, hops + 1)
                            .or(self.modules.get(&module).copied());
                    }
                }
            }
        }
        self.modules.get(&module).copied()
    }

    /// The use of `b` by `a` as one between the two modules where their
    /// paths part; `None` when one is inside the other.
    fn lifted(&self, a: usize, b: usize) -> Option<(usize, usize)> {
        let (pa, pb) = (&self.paths[a], &self.paths[b]);
        let k = pa.iter().zip(pb).take_while(|(x, y)| x == y).count();
        if k == pa.len() || k == pb.len() {
            return None;
        }
        Some((self.modules[&pa[..=k]], self.modules[&pb[..=k]]))
    }

    /// The uses between files, each with a path that makes it.
    fn edges(&self) -> BTreeMap<(usize, usize), String> {
        let mut edges = BTreeMap::new();
        for r in &self.references {
            let Some(to) = self
                .absolute(&r.scope, &r.path)
                .and_then(|p| self.file_of(&p, 0))
            else {
                continue;
            };
            if to != r.file {
                edges
                    .entry((r.file, to))
                    .or_insert_with(|| r.path.join("::"));
            }
        }
        edges
    }
}

/// The strongly connected components of more than one node of the graph on
/// nodes `0..n`, by Tarjan's algorithm, each sorted.
fn circles(n: usize, edges: &BTreeSet<(usize, usize)>) -> Vec<Vec<usize>> {
    struct Tarjan<'a> {
        next: Vec<Vec<usize>>,
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        stack: Vec<usize>,
        on_stack: Vec<bool>,
        count: usize,
        found: &'a mut Vec<Vec<usize>>,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: usize) {
            self.index[v] = Some(self.count);
            self.low[v] = self.count;
            self.count += 1;
            self.stack.push(v);
            self.on_stack[v] = true;
            for w in self.next[v].clone() {
                match self.index[w] {
                    None => {
                        self.visit(w);
                        self.low[v] = self.low[v].min(self.low[w]);
                    }
                    Some(i) if self.on_stack[w] => self.low[v] = self.low[v].min(i),
                    Some(_) => {}
                }
            }
            if Some(self.low[v]) == self.index[v] {
                let at = self.stack.iter().rposition(|&x| x == v).unwrap_or(0);
                let mut part: Vec<usize> = self.stack.split_off(at);
                part.iter().for_each(|&x| self.on_stack[x] = false);
                if part.len() > 1 {
                    part.sort_unstable();
                    self.found.push(part);
                }
            }
        }
    }
    let mut next = vec![Vec::new(); n];
    edges
        .iter()
        .filter(|(a, b)| a != b)
        .for_each(|&(a, b)| next[a].push(b));
    let mut found = Vec::new();
    let mut t = Tarjan {
        next,
        index: vec![None; n],
        low: vec![0; n],
        stack: Vec::new(),
        on_stack: vec![false; n],
        count: 0,
        found: &mut found,
    };
    (0..n).for_each(|v| {
        if t.index[v].is_none() {
            t.visit(v)
        }
    });
    found.sort();
    found
}

/// The crate roots (`lib.rs`, `main.rs`, `bin/*.rs`) of every crate.
fn crate_roots(crates: &Path) -> Vec<PathBuf> {
    let mut roots = Vec::new();
    let mut dirs: Vec<PathBuf> = fs::read_dir(crates)
        .expect("crates/")
        .flatten()
        .map(|e| e.path())
        .collect();
    dirs.sort();
    for src in dirs.iter().map(|d| d.join("src")) {
        roots.extend(
            ["lib.rs", "main.rs"]
                .map(|f| src.join(f))
                .into_iter()
                .filter(|p| p.exists()),
        );
        if let Ok(bins) = fs::read_dir(src.join("bin")) {
            let mut bins: Vec<PathBuf> = bins.flatten().map(|e| e.path()).collect();
            bins.sort();
            roots.extend(
                bins.into_iter()
                    .map(|b| if b.is_dir() { b.join("main.rs") } else { b }),
            );
        }
    }
    roots
}

/// Each import circle of the crate rooted at `root`: its modules' files,
/// and lines naming them and the uses that make it.
fn report(root: &Path, workspace: &Path) -> Vec<(Vec<String>, String)> {
    let tree = ModuleTree::read(root);
    let edges = tree.edges();
    let name = |i: usize| {
        let file = &tree.files[i];
        file.strip_prefix(workspace)
            .unwrap_or(file)
            .display()
            .to_string()
    };
    let lifted: BTreeSet<(usize, usize)> = edges
        .keys()
        .filter_map(|&(a, b)| tree.lifted(a, b))
        .collect();
    circles(tree.files.len(), &lifted)
        .into_iter()
        .map(|part| {
            let modules: Vec<String> = part.iter().map(|&i| name(i)).collect();
            let uses: Vec<String> = edges
                .iter()
                .filter(|(&(a, b), _)| {
                    tree.lifted(a, b)
                        .is_some_and(|(x, y)| part.contains(&x) && part.contains(&y))
                })
                .map(|(&(a, b), path)| format!("    {} uses {} ({path})", name(a), name(b)))
                .collect();
            let text = format!("circle of {}:\n{}", modules.join(", "), uses.join("\n"));
            (modules, text)
        })
        .collect()
}

#[test]
fn no_crate_has_an_import_circle() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let workspace = workspace.canonicalize().expect("workspace");
    let roots = crate_roots(&workspace.join("crates"));
    assert!(roots.len() > 10, "found only {} crate roots", roots.len());
    let found: Vec<(Vec<String>, String)> =
        roots.iter().flat_map(|r| report(r, &workspace)).collect();
    let texts: Vec<&str> = found.iter().map(|(_, text)| text.as_str()).collect();
    assert!(
        texts.is_empty(),
        "{} import circles:\n{}",
        texts.len(),
        texts.join("\n")
    );
}

#[test]
fn the_cycle_finder_finds_a_ring_and_only_a_ring() {
    let ring: BTreeSet<(usize, usize)> = [(0, 1), (1, 2), (2, 0), (2, 3), (4, 4)].into();
    assert_eq!(circles(5, &ring), vec![vec![0, 1, 2]]);
    let tree_like: BTreeSet<(usize, usize)> = [(0, 1), (0, 2), (1, 2), (2, 3)].into();
    assert!(circles(4, &tree_like).is_empty());
}

#[test]
fn paths_resolve_and_a_submodule_uses_as_its_module() {
    let dir = std::env::temp_dir().join(format!("import-circles-{}", std::process::id()));
    fs::create_dir_all(dir.join("a")).expect("temp dir");
    let files = [
        ("lib.rs", "mod a; mod b; mod c;\npub use c::Item;\n"),
        (
            "a.rs",
            "mod inner;\nfn f() { inner::g(); } // crate::c::x\n",
        ),
        ("a/inner.rs", "use super::super::{b::{self, B}};\n"),
        (
            "b.rs",
            "use crate::Item;\nconst S: &str = \"crate::a::x\";\n",
        ),
        (
            "c.rs",
            "pub struct Item;\n#[cfg(test)]\nmod tests { use super::Item; use crate::a; }\n",
        ),
    ];
    for (path, text) in files {
        fs::write(dir.join(path), text).expect("write");
    }
    let tree = ModuleTree::read(&dir.join("lib.rs"));
    let name = |i: usize| {
        tree.files[i]
            .strip_prefix(&dir)
            .expect("in dir")
            .display()
            .to_string()
    };
    let edges: Vec<(String, String)> = tree
        .edges()
        .keys()
        .map(|&(a, b)| (name(a), name(b)))
        .collect();
    let found: Vec<Vec<String>> = report(&dir.join("lib.rs"), &dir)
        .into_iter()
        .map(|(files, _)| files)
        .collect();
    let _ = fs::remove_dir_all(&dir);
    // a/inner.rs uses b.rs as a.rs does: a ring of a.rs, b.rs and c.rs.
    assert_eq!(found, vec![vec!["a.rs", "b.rs", "c.rs"]]);
    let expected = [
        ("lib.rs", "c.rs"),
        ("a.rs", "a/inner.rs"),
        ("a/inner.rs", "b.rs"),
        ("b.rs", "c.rs"),
        ("c.rs", "a.rs"),
    ];
    let mut expected: Vec<(String, String)> = expected
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    expected.sort();
    let mut edges = edges;
    edges.sort();
    assert_eq!(edges, expected);
}
