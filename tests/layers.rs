//! The layering check: every module of `src/` belongs to one layer, and no
//! module imports a module of a higher layer.
//!
//! Layers, bottom up ([`LAYERS`]): units and parameters, with the generic solver (it imports
//! nothing of the crate, and a problem names its integration method); shared numerics; the
//! model; simulate and metrics (and the comparison with measurements); studies, surrogates and
//! the optimizer; reports; the command line (the binary's modules, declared from `main.rs`).
//!
//! How it works. The module tree is read from the `mod NAME;` declarations, starting at
//! `src/lib.rs` (the library) and `src/main.rs` (the binary). The four bottom layers are the
//! crate `advisor-kernel` (`kernel/src/`), which `advisor` re-exports module by module: they are
//! read as one library tree with `src/` (the compiler already keeps the kernel from naming the
//! layers above it, and this check keeps their order within it). In each file, comments, strings and
//! character literals are blanked out; what is left is scanned for references to other modules:
//! `use` trees (grouped ones expanded) and paths anywhere in the code starting with `crate::`,
//! `super::` (resolved from the file's module, and from an inline `mod tests { … }` where it
//! stands), `self::` and, in the binary, `advisor::` (the library). A reference resolves to the
//! longest module path it names. A library module's node is its top-level module (`optimize` for
//! `optimize::search`); every module of the binary is a node of its own. Rules:
//!
//! 1. every library node has a layer (a new module must be placed in [`LAYERS`]);
//! 2. no node imports a node of a higher layer;
//! 3. the nodes' imports have no cycle (within a layer too: `cli/optimize_cmd.rs` and
//!    `cli/report_cmd.rs` calling each other is one);
//! 4. only the binary prints or knows the command-line crates (`println!`, `eprintln!`, `clap`,
//!    `indicatif`, stdout and stderr are the binary's);
//! 5. the report layer formats and computes nothing: it calls no simulation, study or optimizer
//!    entry point ([`REPORT_MUST_NOT_CALL`]); the studies a report shows are computed below it;
//! 6. no door (the command line's `src/cli/`, the Python extension's `python/src/`) imports a
//!    study ([`STUDIES`]): a door imports requests, their answers and output formatting;
//! 7. a command's door (`cli/*_cmd.rs`, the server's `cli/serve/`, `python/src/`) reaches only
//!    the requests and output formatting ([`DOOR_REACHES`]): every rule of a question is the
//!    request's, so that every door asks it the same way.
//!
//! Crate roots (`lib.rs`, `main.rs`) belong to no layer (they declare modules and re-export), and
//! a reference to an item of the library's root (a re-export) is not followed. The checker is
//! tested on small synthetic source trees below, one per rule, so that it is known to fail.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules by layer, bottom up. The binary's modules are all in the top
/// layer.
const LAYERS: &[(&str, &[&str])] = &[
    // The generic solver imports nothing of the crate; it is this low because a problem names
    // its integration method (`solver::Method`).
    (
        "units, parameters and the generic solver",
        &[
            "units",
            "params",
            "problem",
            "spelling",
            "solver",
            "limits",
            "interrupt",
            "digest",
        ],
    ),
    ("shared numerics", &["numerics"]),
    ("model", &["model"]),
    (
        "simulate and metrics",
        &["simulate", "metrics", "cosim", "validate"],
    ),
    (
        "studies, surrogates and the optimizer",
        &[
            "progress",
            "duty",
            "study",
            "surrogate",
            "optimize",
            "calibrate",
            "analysis",
            "control",
        ],
    ),
    ("reports", &["report", "contract", "fmu", "files"]),
    (
        "requests: the front door every door asks through",
        &["request"],
    ),
    ("command line (the binary's modules)", &[]),
];

/// Tokens the library must not contain (rule 4).
const BINARY_ONLY: &[&str] = &[
    "println!",
    "eprintln!",
    "print!",
    "eprint!",
    "dbg!",
    "clap::",
    "indicatif::",
    "io::stdout",
    "io::stderr",
];

/// Functions the report layer must not call (rule 5): they simulate, run studies or optimise.
const REPORT_MUST_NOT_CALL: &[&str] = &[
    "simulate",
    "realistic_comparison",
    "study::run",
    "control::study",
    "optimize",
    "baseline",
    "evaluate",
    "given_design",
    "analyse",
    "control_table",
    "calibrate",
    "model_at",
    "solve_inverse",
];

/// The layer of the report modules (rule 5).
const REPORT_LAYER: &str = "reports";

/// The studies no door imports (rule 6).
const STUDIES: &[&str] = &[
    "optimize",
    "control",
    "study",
    "surrogate",
    "calibrate",
    "analysis",
];

/// What a command's door may reach (rule 7): the requests and their answers, output formatting
/// (reports, the JSON contract, the spelling of settings, quantities with their units, the
/// progress observer the door draws, the one writer of output files), the typed input error it
/// builds its own messages with, and the library's bounds on input files and its interrupt.
const DOOR_REACHES: &[&str] = &[
    "request",
    "report",
    "contract",
    "files",
    "spelling",
    "units",
    "progress",
    "problem",
    "limits",
    "interrupt",
];

/// Door files whose commands are not through a request yet, exempt from rules 6 and 7:
/// `simulate --rule` (the rule file's checks, verdict and realistic rerun) is still the door's.
const DOOR_EXEMPT: &[&str] = &["cli/simulate_cmd.rs"];

/// Which crate a module belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Krate {
    Lib,
    Bin,
}

/// A module: its crate and path inside it (empty for the crate root).
type ModPath = (Krate, Vec<String>);

/// One source file of the tree.
#[derive(Debug)]
struct Module {
    file: String,
    path: ModPath,
    /// Code with comments, strings and character literals blanked (newlines kept).
    code: String,
}

/// Comments, strings and character literals replaced by spaces; newlines kept so that line
/// numbers stay right.
fn blank(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let keep = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        let at = |k: usize| c.get(k).copied().unwrap_or('\0');
        if c[i] == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(keep(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r' && (at(i + 1) == '"' || (at(i + 1) == '#' && at(i + 2) != '[')) {
            // A raw string r"…" or r#"…"# (not r#ident: that has no quote after the hashes).
            let mut j = i + 1;
            let mut hashes = 0;
            while at(j) == '#' {
                hashes += 1;
                j += 1;
            }
            if at(j) != '"' || (i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_')) {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            while j < c.len() && !(c[j] == '"' && (0..hashes).all(|h| at(j + 1 + h) == '#')) {
                j += 1;
            }
            let end = (j + 1 + hashes).min(c.len());
            out.extend(c[i..end].iter().map(|&ch| keep(ch)));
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
                    out.push(keep(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' && (at(i + 1) == '\\' || at(i + 2) == '\'') {
            // A character literal ('x', '\n', '\''); a lifetime ('a) has no closing quote.
            let mut j = i + 1;
            if at(j) == '\\' {
                j += 2;
            } else {
                j += 1;
            }
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            let end = (j + 1).min(c.len());
            out.extend(c[i..end].iter().map(|&ch| keep(ch)));
            i = end;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// `mod NAME;` declarations of a blanked file (inline `mod NAME { … }` are not files).
fn declared_modules(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, _) in code.match_indices("mod ") {
        if code[..k].chars().last().is_some_and(is_ident) {
            continue;
        }
        let after = code[k + 4..].trim_start();
        let name: String = after.chars().take_while(|&ch| is_ident(ch)).collect();
        if !name.is_empty() && after[name.len()..].trim_start().starts_with(';') {
            out.push(name);
        }
    }
    out
}

/// Read the module tree of `krate` from `root` (a path relative to `src/`).
fn load_tree(
    files: &BTreeMap<String, String>,
    krate: Krate,
    root: &str,
    out: &mut Vec<Module>,
) -> Result<(), String> {
    let mut todo = vec![(root.to_string(), Vec::<String>::new())];
    while let Some((file, path)) = todo.pop() {
        let src = files
            .get(&file)
            .ok_or_else(|| format!("{file}: declared but not found"))?;
        let code = blank(src);
        // Children of `a/mod.rs`, `lib.rs`, `main.rs` live in `a/`; those of `a/b.rs` in `a/b/`.
        let dir = match file.rsplit_once('/') {
            Some((d, "mod.rs")) => format!("{d}/"),
            Some((d, name)) => format!("{d}/{}/", name.trim_end_matches(".rs")),
            None if file == "lib.rs" || file == "main.rs" => String::new(),
            None => format!("{}/", file.trim_end_matches(".rs")),
        };
        for m in declared_modules(&code) {
            let a = format!("{dir}{m}.rs");
            let b = format!("{dir}{m}/mod.rs");
            let child = if files.contains_key(&a) { a } else { b };
            let mut p = path.clone();
            p.push(m);
            todo.push((child, p));
        }
        out.push(Module {
            file,
            path: (krate, path),
            code,
        });
    }
    Ok(())
}

/// Expand a `use` tree (`crate::a::{self, b::C, d}`) into full paths.
fn expand_use(tree: &str) -> Vec<Vec<String>> {
    fn parse(s: &[char], i: &mut usize, prefix: &[String], out: &mut Vec<Vec<String>>) {
        let mut path = prefix.to_vec();
        loop {
            while *i < s.len() && s[*i].is_whitespace() {
                *i += 1;
            }
            if *i < s.len() && s[*i] == '{' {
                *i += 1;
                loop {
                    parse(s, i, &path, out);
                    while *i < s.len() && s[*i].is_whitespace() {
                        *i += 1;
                    }
                    if *i < s.len() && s[*i] == ',' {
                        *i += 1;
                        continue;
                    }
                    if *i < s.len() && s[*i] == '}' {
                        *i += 1;
                    }
                    return;
                }
            }
            let start = *i;
            while *i < s.len() && (is_ident(s[*i]) || s[*i] == '*') {
                *i += 1;
            }
            let seg: String = s[start..*i].iter().collect();
            if seg.is_empty() {
                // A leading `::` (an external crate) or the end.
                if *i + 1 < s.len() && s[*i] == ':' && s[*i + 1] == ':' {
                    *i += 2;
                    continue;
                }
                out.push(path);
                return;
            }
            if seg != "self" || path.is_empty() {
                path.push(seg);
            }
            while *i < s.len() && s[*i].is_whitespace() {
                *i += 1;
            }
            if *i + 1 < s.len() && s[*i] == ':' && s[*i + 1] == ':' {
                *i += 2;
                continue;
            }
            // `as NAME`, then the end of this branch.
            while *i < s.len() && s[*i] != ',' && s[*i] != '}' {
                *i += 1;
            }
            out.push(path);
            return;
        }
    }
    let chars: Vec<char> = tree.chars().collect();
    let mut out = Vec::new();
    parse(&chars, &mut 0, &[], &mut out);
    out
}

/// A reference from one file to a module path, with its line.
#[derive(Debug, Clone)]
struct Reference {
    line: usize,
    segments: Vec<String>,
    /// The inline modules (`mod tests { … }`) the reference stands in.
    inline: Vec<String>,
}

/// Every `use` tree and every `crate::` / `super::` / `self::` / `advisor::` path of a file.
fn references(code: &str) -> Vec<Reference> {
    let c: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut line = 1;
    let mut depth = 0usize;
    let mut inline: Vec<(String, usize)> = Vec::new();
    let word_at = |k: usize| -> String { c[k..].iter().take_while(|&&ch| is_ident(ch)).collect() };
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
        }
        if ch == '{' {
            depth += 1;
        }
        if ch == '}' {
            depth = depth.saturating_sub(1);
            if inline.last().is_some_and(|(_, d)| *d == depth) {
                inline.pop();
            }
        }
        let boundary = i == 0 || !(is_ident(c[i - 1]) || c[i - 1] == ':');
        if !boundary || !is_ident(ch) {
            i += 1;
            continue;
        }
        let w = word_at(i);
        let names: Vec<String> = inline.iter().map(|(n, _)| n.clone()).collect();
        if w == "mod" {
            // An inline module: `mod NAME {`.
            let mut j = i + 3;
            while j < c.len() && c[j].is_whitespace() {
                j += 1;
            }
            let name = word_at(j);
            let mut k = j + name.len();
            while k < c.len() && c[k].is_whitespace() {
                k += 1;
            }
            if !name.is_empty() && k < c.len() && c[k] == '{' {
                inline.push((name, depth));
            }
        }
        if w == "use" {
            let mut j = i + 3;
            let mut d = 0;
            let start = j;
            while j < c.len() && !(c[j] == ';' && d == 0) {
                match c[j] {
                    '{' => d += 1,
                    '}' => d -= 1,
                    _ => {}
                }
                j += 1;
            }
            let tree: String = c[start..j.min(c.len())].iter().collect();
            for segments in expand_use(&tree) {
                out.push(Reference {
                    line,
                    segments,
                    inline: names.clone(),
                });
            }
            for &nl in &c[i..j.min(c.len())] {
                if nl == '\n' {
                    line += 1;
                }
            }
            i = j;
            continue;
        }
        if ["crate", "super", "self", "advisor"].contains(&w.as_str()) {
            let mut segments = vec![w.clone()];
            let mut j = i + w.len();
            while j + 1 < c.len() && c[j] == ':' && c[j + 1] == ':' {
                let s = word_at(j + 2);
                if s.is_empty() {
                    break;
                }
                j += 2 + s.len();
                segments.push(s);
            }
            if segments.len() > 1 {
                out.push(Reference {
                    line,
                    segments,
                    inline: names,
                });
            }
            i = j;
            continue;
        }
        i += w.len();
    }
    out
}

/// The module a reference from `from` names (the longest known module path), if it names one of
/// this tree other than a crate root.
fn resolve(from: &ModPath, r: &Reference, known: &BTreeSet<ModPath>) -> Option<ModPath> {
    let (krate, path) = from;
    let mut here: Vec<String> = path.clone();
    here.extend(r.inline.iter().cloned());
    let mut segs = r.segments.iter().peekable();
    let (k, mut base) = match segs.peek().map(|s| s.as_str()) {
        Some("crate") => {
            segs.next();
            (*krate, Vec::new())
        }
        Some("advisor") if *krate == Krate::Bin => {
            segs.next();
            (Krate::Lib, Vec::new())
        }
        Some("self") => {
            segs.next();
            (*krate, here.clone())
        }
        Some("super") => {
            let mut b = here.clone();
            while segs.peek().is_some_and(|s| *s == "super") {
                segs.next();
                b.pop();
            }
            (*krate, b)
        }
        // A bare path: a child module of this one, or an external crate.
        Some(first) => {
            let mut child = here.clone();
            child.push(first.to_string());
            if !known.contains(&(*krate, child)) {
                return None;
            }
            (*krate, here.clone())
        }
        None => return None,
    };
    let mut best = base.clone();
    for s in segs {
        base.push(s.clone());
        if known.contains(&(k, base.clone())) {
            best = base.clone();
        } else {
            break;
        }
    }
    // Inline modules are part of their file.
    let mut m = best;
    while !m.is_empty() && !known.contains(&(k, m.clone())) {
        m.pop();
    }
    (!m.is_empty()).then_some((k, m))
}

/// The node a module belongs to: its top-level module in the library, itself in the binary.
fn node(m: &ModPath) -> String {
    match m.0 {
        Krate::Lib => m.1[0].clone(),
        Krate::Bin => format!("bin::{}", m.1.join("::")),
    }
}

/// Layer index and name of a node, `None` for a library node in no layer.
fn layer_of(node: &str) -> Option<(usize, &'static str)> {
    if node.starts_with("bin::") {
        let top = LAYERS.len() - 1;
        return Some((top, LAYERS[top].0));
    }
    LAYERS
        .iter()
        .enumerate()
        .find(|(_, (_, mods))| mods.contains(&node))
        .map(|(i, (name, _))| (i, *name))
}

/// An import of one node by another, where it stands (`src/FILE:LINE: path`).
#[derive(Debug, Clone)]
struct Edge {
    from: String,
    to: String,
    at: String,
}

/// Strongly connected components with more than one node (Tarjan).
fn cycles(nodes: &BTreeSet<String>, edges: &[Edge]) -> Vec<Vec<String>> {
    let names: Vec<&String> = nodes.iter().collect();
    let idx = |n: &str| names.iter().position(|m| *m == n).expect("a node");
    let mut adj = vec![BTreeSet::new(); names.len()];
    for e in edges {
        adj[idx(&e.from)].insert(idx(&e.to));
    }
    struct T {
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        stack: Vec<usize>,
        on: Vec<bool>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(v: usize, adj: &[BTreeSet<usize>], t: &mut T) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for &w in &adj[v] {
            match t.index[w] {
                None => {
                    visit(w, adj, t);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let n = names.len();
    let mut t = T {
        index: vec![None; n],
        low: vec![0; n],
        stack: Vec::new(),
        on: vec![false; n],
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            visit(v, &adj, &mut t);
        }
    }
    t.out
        .into_iter()
        .map(|c| c.into_iter().map(|k| names[k].clone()).collect())
        .collect()
}

/// Byte ranges of the `#[cfg(test)]` modules of a blanked file (unit tests may print).
fn test_modules(code: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (k, _) in code.match_indices("#[cfg(test)]") {
        let rest = &code[k..];
        let Some(m) = rest.find("mod ") else { continue };
        let Some(open) = rest[m..].find('{') else {
            continue;
        };
        let start = k + m + open;
        let mut depth = 0usize;
        for (i, ch) in code[start..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        out.push((k, start + i));
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Line of a byte offset.
fn line_at(code: &str, offset: usize) -> usize {
    code[..offset].matches('\n').count() + 1
}

/// Check a source tree (paths relative to `src/` → contents); every violation, one line each.
fn check(files: &BTreeMap<String, String>) -> Vec<String> {
    let mut modules = Vec::new();
    let mut problems = Vec::new();
    for (krate, root) in [(Krate::Lib, "lib.rs"), (Krate::Bin, "main.rs")] {
        if files.contains_key(root) {
            if let Err(e) = load_tree(files, krate, root, &mut modules) {
                problems.push(e);
            }
        }
    }
    let known: BTreeSet<ModPath> = modules.iter().map(|m| m.path.clone()).collect();
    let mut nodes = BTreeSet::new();
    let mut unplaced = BTreeSet::new();
    // One edge per (from, to, file and line), with the first path written there.
    let mut found: BTreeMap<(String, String, String), String> = BTreeMap::new();
    for m in &modules {
        if m.path.1.is_empty() {
            continue; // a crate root
        }
        let from = node(&m.path);
        if layer_of(&from).is_none() {
            if unplaced.insert(from.clone()) {
                problems.push(format!(
                    "src/{}: module `{from}` is in no layer: place it in LAYERS (tests/layers.rs)",
                    m.file
                ));
            }
            continue;
        }
        nodes.insert(from.clone());
        for r in references(&m.code) {
            let Some(target) = resolve(&m.path, &r, &known) else {
                continue;
            };
            let to = node(&target);
            if to != from && layer_of(&to).is_some() {
                let at = format!("src/{}:{}", m.file, r.line);
                found
                    .entry((from.clone(), to, at))
                    .or_insert_with(|| r.segments.join("::"));
            }
        }
        // Rule 4: the library prints nothing and knows no command-line crate (its unit tests
        // may print).
        if m.path.0 == Krate::Lib {
            let tests = test_modules(&m.code);
            for token in BINARY_ONLY {
                for (k, _) in m.code.match_indices(token) {
                    let before = m.code[..k].chars().last();
                    let in_test = tests.iter().any(|&(a, b)| (a..b).contains(&k));
                    if before.is_none_or(|b| !is_ident(b)) && !in_test {
                        problems.push(format!(
                            "src/{}:{}: `{token}` in the library: only the binary prints and parses the command line",
                            m.file,
                            line_at(&m.code, k)
                        ));
                    }
                }
            }
        }
        // Rule 5: the reports compute nothing.
        if layer_of(&from).is_some_and(|(_, name)| name == REPORT_LAYER) {
            for call in REPORT_MUST_NOT_CALL {
                let pattern = format!("{call}(");
                for (k, _) in m.code.match_indices(&pattern) {
                    let before = m.code[..k].chars().last();
                    if before.is_none_or(|b| !is_ident(b) && b != '.') {
                        problems.push(format!(
                            "src/{}:{}: the report layer calls `{call}`: compute the study below it and pass the result in",
                            m.file,
                            line_at(&m.code, k)
                        ));
                    }
                }
            }
        }
    }
    let edges: Vec<Edge> = found
        .into_iter()
        .map(|((from, to, at), path)| Edge {
            from,
            to,
            at: format!("{at}: {path}"),
        })
        .collect();
    // Rule 2: downward only.
    for e in &edges {
        nodes.insert(e.to.clone());
        let (lf, nf) = layer_of(&e.from).expect("checked");
        let (lt, nt) = layer_of(&e.to).expect("checked");
        if lt > lf {
            problems.push(format!(
                "{}: `{}` (layer {}, {nf}) imports `{}` (layer {}, {nt}), a higher layer",
                e.at,
                e.from,
                lf + 1,
                e.to,
                lt + 1
            ));
        }
    }
    // Rule 3: no cycles.
    for comp in cycles(&nodes, &edges) {
        let inner: Vec<String> = edges
            .iter()
            .filter(|e| comp.contains(&e.from) && comp.contains(&e.to))
            .map(|e| format!("    {} -> {} ({})", e.from, e.to, e.at))
            .collect();
        problems.push(format!(
            "import cycle between {}:\n{}",
            comp.join(", "),
            inner.join("\n")
        ));
    }
    problems
}

/// Every `.rs` file under `dir`, by path relative to it.
fn read_tree(dir: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .expect("readable src/")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let rel = p.strip_prefix(root).expect("inside").to_string_lossy();
                let text = std::fs::read_to_string(&p).expect("utf-8 source");
                out.insert(rel.replace('\\', "/"), text);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The library's source as one tree: `src/` and the kernel crate's `kernel/src/` (the bottom
/// layers, a crate of their own only for the build: `advisor` re-exports every module of it
/// under its own name), with one `lib.rs` declaring both crates' modules. Returns the tree and
/// the kernel's file names.
fn library_tree() -> (BTreeMap<String, String>, BTreeSet<String>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = read_tree(&root.join("src"));
    let kernel = read_tree(&root.join("kernel/src"));
    let mut names = BTreeSet::new();
    for (name, text) in kernel {
        if name == "lib.rs" {
            let lib = files.get_mut("lib.rs").expect("src/lib.rs");
            lib.push('\n');
            lib.push_str(&text);
        } else {
            assert!(
                files.insert(name.clone(), text).is_none(),
                "{name} is in both src/ and kernel/src/"
            );
            names.insert(name);
        }
    }
    (files, names)
}

#[test]
fn the_source_tree_keeps_its_layers() {
    let (files, kernel) = library_tree();
    // The kernel holds exactly the layers below the studies.
    let kernel_top: BTreeSet<&str> = kernel
        .iter()
        .map(|f| f.split(['/', '.']).next().unwrap_or(f))
        .collect();
    let below_studies: BTreeSet<&str> = LAYERS[..4]
        .iter()
        .flat_map(|(_, m)| m.iter().copied())
        .collect();
    assert_eq!(
        kernel_top, below_studies,
        "kernel/src/ must hold the four bottom layers"
    );
    let problems: Vec<String> = check(&files)
        .into_iter()
        .map(|p| match p.strip_prefix("src/") {
            Some(rest) if kernel.contains(rest.split(':').next().unwrap_or(rest)) => {
                format!("kernel/src/{rest}")
            }
            _ => p,
        })
        .collect();
    assert!(
        problems.is_empty(),
        "{} layering violation(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
    // The check saw the tree: every library layer has a module, and the binary has modules.
    let count = files.len();
    assert!(count > 40, "only {count} files read");
}

/// The library modules a door's file reaches: every `advisor::MODULE` path and `use` tree
/// (`advisor::X` with nothing after it is a module when `modules` names one), with its line.
fn door_reaches(code: &str, modules: &BTreeSet<String>) -> Vec<(usize, String, String)> {
    references(code)
        .into_iter()
        .filter(|r| r.segments.first().is_some_and(|s| s == "advisor"))
        .filter_map(|r| {
            let m = r.segments.get(1)?;
            (modules.contains(m)).then(|| (r.line, m.clone(), r.segments.join("::")))
        })
        .collect()
}

/// Rules 6 and 7 over the doors' files (path → contents, `cli/...` or `python/src/...`); the
/// library's top-level module names are `modules`.
fn check_doors(files: &BTreeMap<String, String>, modules: &BTreeSet<String>) -> Vec<String> {
    let mut problems = Vec::new();
    for (path, text) in files {
        if DOOR_EXEMPT.contains(&path.as_str()) {
            continue;
        }
        let name = path.rsplit('/').next().unwrap_or(path);
        let command = path.starts_with("cli/serve/")
            || path.starts_with("python/src/")
            || (path.starts_with("cli/") && name.ends_with("_cmd.rs"));
        for (line, m, full) in door_reaches(&blank(text), modules) {
            if STUDIES.contains(&m.as_str()) {
                problems.push(format!(
                    "{path}:{line}: {full}: a door imports the study `{m}`: ask its request, and format its answer"
                ));
            } else if command && !DOOR_REACHES.contains(&m.as_str()) {
                problems.push(format!(
                    "{path}:{line}: {full}: a command's door reaches `{m}`: only requests and output formatting ({})",
                    DOOR_REACHES.join(", ")
                ));
            }
        }
    }
    problems
}

/// The doors' files: `src/cli/` (as `cli/...`) and the Python extension's `python/src/`.
fn door_tree() -> BTreeMap<String, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = BTreeMap::new();
    for (dir, prefix) in [("src/cli", "cli/"), ("python/src", "python/src/")] {
        for (name, text) in read_tree(&root.join(dir)) {
            files.insert(format!("{prefix}{name}"), text);
        }
    }
    files
}

/// The library's top-level modules: the `mod` declarations of `src/lib.rs` and the kernel's.
fn library_modules() -> BTreeSet<String> {
    let (files, _) = library_tree();
    declared_modules(&blank(&files["lib.rs"]))
        .into_iter()
        .collect()
}

#[test]
fn doors_ask_requests_and_format_answers() {
    let files = door_tree();
    assert!(files.len() > 20, "only {} door files read", files.len());
    let modules = library_modules();
    assert!(modules.contains("request") && modules.contains("simulate"));
    let problems = check_doors(&files, &modules);
    assert!(
        problems.is_empty(),
        "{} door violation(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn a_door_that_imports_a_study_or_reaches_past_the_requests_fails() {
    let modules: BTreeSet<String> = ["request", "report", "optimize", "simulate", "units"]
        .iter()
        .map(|m| m.to_string())
        .collect();
    let doors = |path: &str, text: &str| {
        let files = tree(&[(path, text)]);
        check_doors(&files, &modules)
    };
    assert!(doors(
        "cli/a_cmd.rs",
        "use advisor::request::Input;\nuse advisor::units::Dim;\n"
    )
    .is_empty());
    only(
        &doors("cli/args.rs", "use advisor::{optimize::Var, units::Dim};\n"),
        "cli/args.rs:1: advisor::optimize::Var: a door imports the study `optimize`",
    );
    // A helper of the command line may use the kernel; a command's door may not.
    assert!(doors("cli/args.rs", "use advisor::simulate::Options;\n").is_empty());
    only(
        &doors(
            "cli/a_cmd.rs",
            "fn f() { advisor::simulate::simulate(); }\n",
        ),
        "a command's door reaches `simulate`",
    );
    only(
        &doors("cli/serve/api.rs", "use advisor::simulate;\n"),
        "cli/serve/api.rs:1",
    );
    only(
        &doors("python/src/lib.rs", "\n\nuse advisor::optimize::Var;\n"),
        "python/src/lib.rs:3",
    );
    // Strings and comments do not count.
    assert!(doors(
        "cli/a_cmd.rs",
        "// advisor::optimize::Var\nconst S: &str = \"advisor::simulate::x\";\n"
    )
    .is_empty());
}

/// Most lines of a library file outside its unit tests.
const MAX_FILE_LINES: usize = 1000;
/// Most lines of a function outside the unit tests, its signature and closing brace included.
const MAX_FUNCTION_LINES: usize = 80;

/// The library's functions still over [`MAX_FUNCTION_LINES`], each at most the lines listed:
/// none may grow, a new one may not join, and each leaves the list when its parts have names.
const LONG_FUNCTIONS: &[(&str, &str, usize)] = &[];

/// Every function of a blanked file outside its test modules: its name, first line and length
/// in lines.
fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let tests = test_modules(code);
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    for (k, _) in code.match_indices("fn ") {
        let before = code[..k].chars().last();
        if before.is_some_and(is_ident) || tests.iter().any(|&(a, b)| (a..b).contains(&k)) {
            continue;
        }
        let name: String = code[k + 3..].chars().take_while(|&c| is_ident(c)).collect();
        // The body: the first `{` before a `;` (a declaration without a body has none).
        let Some(open) = code[k..].find(['{', ';']).map(|i| k + i) else {
            continue;
        };
        if name.is_empty() || bytes[open] == b';' {
            continue;
        }
        let mut depth = 0usize;
        for (i, ch) in code[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        let (a, b) = (line_at(code, k), line_at(code, open + i));
                        out.push((name, a, b - a + 1));
                        break;
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// The lines of a file outside its test modules (`code` is `text` blanked), not counting its
/// `///` doc comments: the crates deny `missing_docs`, and documenting every field and variant
/// does not put more in a room.
fn non_test_lines(code: &str, text: &str) -> usize {
    let tests: Vec<(usize, usize)> = test_modules(code)
        .iter()
        .map(|&(a, b)| (line_at(code, a), line_at(code, b)))
        .collect();
    code.lines()
        .zip(text.lines())
        .enumerate()
        .filter(|(i, (c, t))| {
            let in_test = tests.iter().any(|&(a, b)| a <= *i && *i < b);
            let doc = c.trim().is_empty() && t.trim_start().starts_with("///");
            !in_test && !doc
        })
        .count()
}

/// The public types a blanked file declares (`pub struct`, `enum`, `trait`, `type`, `union`).
fn public_types(code: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for kind in ["struct", "enum", "trait", "type", "union"] {
        let pattern = format!("pub {kind} ");
        for (k, _) in code.match_indices(&pattern) {
            if code[..k].chars().last().is_some_and(is_ident) {
                continue;
            }
            let name: String = code[k + pattern.len()..]
                .chars()
                .take_while(|&c| is_ident(c))
                .collect();
            out.push((name, line_at(code, k)));
        }
    }
    out
}

/// The sizes of rooms: no library file over [`MAX_FILE_LINES`] lines of non-test code, no
/// function of `files` over [`MAX_FUNCTION_LINES`] lines, and no two public library types of
/// one name (`library`: whether a file is the library's, not a door's).
fn check_sizes(
    files: &BTreeMap<String, String>,
    library: &dyn Fn(&str) -> bool,
    long: &[(&str, &str, usize)],
) -> Vec<String> {
    let mut problems = Vec::new();
    let mut seen = Vec::new();
    let mut names: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (path, text) in files {
        let code = blank(text);
        if library(path) {
            let n = non_test_lines(&code, text);
            if n > MAX_FILE_LINES {
                problems.push(format!(
                    "{path}: {n} lines of non-test code, more than {MAX_FILE_LINES}: split it by what it does"
                ));
            }
            for (name, line) in public_types(&code) {
                names
                    .entry(name)
                    .or_default()
                    .push(format!("{path}:{line}"));
            }
        }
        for (name, line, n) in functions(&code) {
            let listed = long.iter().find(|(p, f, _)| *p == path && *f == name);
            if let Some(&(_, _, most)) = listed {
                seen.push((path.clone(), name.clone()));
                if n <= MAX_FUNCTION_LINES {
                    problems.push(format!(
                        "{path}:{line}: fn {name} is {n} lines now: take it off LONG_FUNCTIONS"
                    ));
                } else if n > most {
                    problems.push(format!(
                        "{path}:{line}: fn {name} is {n} lines, more than its listed {most}: give its parts names"
                    ));
                }
            } else if n > MAX_FUNCTION_LINES {
                problems.push(format!(
                    "{path}:{line}: fn {name} is {n} lines, more than {MAX_FUNCTION_LINES}: give its parts names"
                ));
            }
        }
    }
    for (path, name, _) in long {
        if !seen.iter().any(|(p, f)| p == path && f == name) {
            problems.push(format!("{path}: no fn {name}: take it off LONG_FUNCTIONS"));
        }
    }
    for (name, places) in names.into_iter().filter(|(_, p)| p.len() > 1) {
        problems.push(format!(
            "public types named {name} in {}: name each for what it is",
            places.join(", ")
        ));
    }
    problems
}

#[test]
fn rooms_hold_one_thing() {
    let (mut files, _) = library_tree();
    for (path, text) in door_tree()
        .into_iter()
        .filter(|(p, _)| p.starts_with("python/"))
    {
        files.insert(path, text);
    }
    files.remove("lib.rs");
    let library = |p: &str| !(p.starts_with("cli/") || p == "main.rs" || p.starts_with("python/"));
    let problems = check_sizes(&files, &library, LONG_FUNCTIONS);
    assert!(
        problems.is_empty(),
        "{} room(s) too big or named twice:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn a_long_file_a_long_function_and_a_name_twice_fail() {
    let long_fn = format!("fn long() {{\n{}}}\n", "    let x = 1;\n".repeat(80));
    let tests = format!(
        "fn short() {{}}\n#[cfg(test)]\nmod tests {{\n{}}}\n",
        long_fn.repeat(20)
    );
    let files = tree(&[
        ("a.rs", &long_fn),
        ("b.rs", &tests),
        ("c.rs", "pub struct A;\n"),
    ]);
    let all = |_: &str| true;
    only(
        &check_sizes(&files, &all, &[]),
        "a.rs:1: fn long is 82 lines",
    );
    // A listed function may not grow, and leaves the list once short or gone.
    assert!(check_sizes(&files, &all, &[("a.rs", "long", 82)]).is_empty());
    only(
        &check_sizes(&files, &all, &[("a.rs", "long", 81)]),
        "a.rs:1: fn long is 82 lines, more than its listed 81",
    );
    only(
        &check_sizes(&files, &all, &[("a.rs", "long", 82), ("a.rs", "gone", 90)]),
        "a.rs: no fn gone: take it off LONG_FUNCTIONS",
    );
    let short = tree(&[("a.rs", "fn long() {}\n")]);
    only(
        &check_sizes(&short, &all, &[("a.rs", "long", 82)]),
        "a.rs:1: fn long is 1 lines now: take it off LONG_FUNCTIONS",
    );
    let big = format!("{}pub enum A {{}}\n", "// x\n".repeat(1000));
    let files = tree(&[("a.rs", &big), ("c.rs", "pub struct A;\n")]);
    let p = check_sizes(&files, &all, &[]);
    has(&p, "a.rs: 1001 lines of non-test code");
    // Doc comments do not count; other comments, and a test module's first line, do.
    let documented = format!("{}pub enum A {{}}\n", "/// x\n".repeat(1500));
    let files = tree(&[("a.rs", &documented)]);
    assert!(check_sizes(&files, &all, &[]).is_empty());
    let commented = format!("{}{documented}", "// x\n".repeat(999));
    let tested = format!(
        "{commented}#[cfg(test)]\nmod tests {{\n{}}}\n",
        "fn t() {}\n".repeat(9)
    );
    let files = tree(&[("a.rs", &tested)]);
    has(
        &check_sizes(&files, &all, &[]),
        "a.rs: 1001 lines of non-test code",
    );
    has(&p, "public types named A in a.rs:1001, c.rs:1");
    // A door's file is not the library's: neither its length nor its names count.
    let door = |p: &str| p != "a.rs";
    assert!(check_sizes(&files, &door, &[]).is_empty());
}

// ---------------------------------------------------------------------------------------------
// The checker on synthetic trees: each rule must fail on a tree that breaks it.

fn tree(files: &[(&str, &str)]) -> BTreeMap<String, String> {
    files
        .iter()
        .map(|(p, t)| (p.to_string(), t.to_string()))
        .collect()
}

/// A small library: units (layer 1), model (3) with a child valve, report (6).
fn base(extra: &[(&str, &str)]) -> BTreeMap<String, String> {
    let mut files = tree(&[
        (
            "lib.rs",
            "pub mod model;\npub mod report;\npub mod units;\n",
        ),
        ("units.rs", "pub struct Dim;\n"),
        ("model/mod.rs", "pub mod valve;\nuse crate::units::Dim;\n"),
        ("model/valve.rs", "pub fn f() {}\n"),
        (
            "report.rs",
            "use crate::model::valve::f;\nuse crate::units::Dim;\n",
        ),
    ]);
    for (p, t) in extra {
        files.insert(p.to_string(), t.to_string());
    }
    files
}

/// `problems` has one that contains `needle`.
fn has(problems: &[String], needle: &str) {
    assert!(
        problems.iter().any(|p| p.contains(needle)),
        "no violation contains {needle:?}: {problems:#?}"
    );
}

/// `problems` is one violation, containing `needle`.
fn only(problems: &[String], needle: &str) {
    assert_eq!(problems.len(), 1, "{problems:#?}");
    has(problems, needle);
}

#[test]
fn a_tree_that_keeps_its_layers_passes() {
    assert_eq!(check(&base(&[])), Vec::<String>::new());
}

#[test]
fn an_upward_use_fails() {
    // (The report imports units and model, so an upward import is also a cycle.)
    let p = check(&base(&[(
        "units.rs",
        "use crate::report::x;\npub struct Dim;\n",
    )]));
    has(&p, "src/units.rs:1: crate::report::x: `units` (layer 1, units, parameters and the generic solver) imports `report` (layer 6, reports), a higher layer");
    has(&p, "import cycle between model, report, units");
    assert_eq!(p.len(), 2, "{p:#?}");
    // A grouped use, spread over lines; the report does not import units here.
    let mut files = base(&[(
        "units.rs",
        "pub struct Dim;\nuse crate::{\n    model::valve::{self, f},\n};\n",
    )]);
    files.insert("model/mod.rs".into(), "pub mod valve;\n".into());
    only(&check(&files), "src/units.rs:2: crate::model::valve: `units` (layer 1, units, parameters and the generic solver) imports `model` (layer 3, model)");
}

#[test]
fn an_upward_path_in_code_fails() {
    let p = check(&base(&[(
        "model/valve.rs",
        "pub fn f() {\n    let _ = crate::report::g();\n}\n",
    )]));
    has(&p, "src/model/valve.rs:2: crate::report::g: `model` (layer 3, model) imports `report` (layer 6, reports)");
}

#[test]
fn super_reaching_out_fails_and_inline_test_modules_count_as_their_file() {
    let p = check(&base(&[(
        "model/valve.rs",
        "pub fn f() { super::super::report::g() }\n",
    )]));
    has(
        &p,
        "src/model/valve.rs:1: super::super::report::g: `model` (layer 3, model) imports `report`",
    );
    // `super` inside `mod tests { }` is the file's own module: no edge, no violation.
    let ok = check(&base(&[(
        "units.rs",
        "pub struct Dim;\n#[cfg(test)]\nmod tests {\n    use super::*;\n    use super::Dim;\n}\n",
    )]));
    assert!(ok.is_empty(), "{ok:#?}");
    // ... but from inside it, `super::super` leaves the file.
    let p = check(&base(&[(
        "model/valve.rs",
        "pub fn f() {}\nmod tests {\n    fn t() { super::super::super::report::g(); }\n}\n",
    )]));
    has(
        &p,
        "src/model/valve.rs:3: super::super::super::report::g: `model`",
    );
}

#[test]
fn comments_strings_and_chars_do_not_count() {
    let ok = check(&base(&[(
        "units.rs",
        "//! See [`crate::report`].\n// use crate::report::x;\n/* crate::report::y /* nested */ */\npub const S: &str = \"crate::report::z\";\npub const R: &str = r#\"use crate::report::w;\"#;\npub const C: char = '\"';\nfn f<'a>(x: &'a str) -> &'a str { x }\npub struct Dim;\n",
    )]));
    assert!(ok.is_empty(), "{ok:#?}");
}

#[test]
fn a_module_in_no_layer_fails() {
    let mut files = base(&[("gearbox.rs", "use crate::units::Dim;\n")]);
    files.insert(
        "lib.rs".into(),
        "pub mod gearbox;\npub mod model;\npub mod report;\npub mod units;\n".into(),
    );
    only(&check(&files), "module `gearbox` is in no layer");
}

#[test]
fn a_cycle_fails_even_within_a_layer() {
    let files = base(&[
        ("main.rs", "mod cli;\nfn main() {}\n"),
        ("cli/mod.rs", "mod a;\nmod b;\n"),
        ("cli/a.rs", "use super::b::run;\nuse advisor::report::x;\n"),
        ("cli/b.rs", "pub fn run() { super::a::go() }\n"),
    ]);
    only(
        &check(&files),
        "import cycle between bin::cli::a, bin::cli::b",
    );
    // The same two modules, one calling the other only: fine.
    let files = base(&[
        ("main.rs", "mod cli;\nfn main() {}\n"),
        ("cli/mod.rs", "mod a;\nmod b;\n"),
        ("cli/a.rs", "use super::b::run;\n"),
        ("cli/b.rs", "pub fn run() {}\n"),
    ]);
    assert!(check(&files).is_empty());
}

#[test]
fn printing_in_the_library_fails() {
    let p = check(&base(&[(
        "model/valve.rs",
        "pub fn f() { println!(\"x\"); }\n",
    )]));
    only(&p, "src/model/valve.rs:1: `println!` in the library");
    let p = check(&base(&[(
        "units.rs",
        "use clap::Parser;\npub struct Dim;\n",
    )]));
    only(&p, "`clap::` in the library");
    // A unit test may print; code after it may not.
    let p = check(&base(&[(
        "model/valve.rs",
        "pub fn f() {}\n#[cfg(test)]\nmod tests {\n    fn t() { if true { eprintln!(\"e\"); } }\n}\nfn g() { print!(\"x\"); }\n",
    )]));
    only(&p, "src/model/valve.rs:6: `print!` in the library");
    // The binary may print.
    let files = base(&[
        ("main.rs", "mod cli;\nfn main() { cli::run(); }\n"),
        ("cli/mod.rs", "pub fn run() { eprintln!(\"ok\"); }\n"),
    ]);
    assert!(check(&files).is_empty());
}

#[test]
fn a_report_that_simulates_fails() {
    let mut files = base(&[(
        "report.rs",
        "use crate::model::valve::f;\nfn figure(p: &P) { let s = crate::simulate::simulate(p, &o); }\n",
    )]);
    files.insert(
        "lib.rs".into(),
        "pub mod model;\npub mod report;\npub mod simulate;\npub mod units;\n".into(),
    );
    files.insert("simulate.rs".into(), "pub fn simulate() {}\n".into());
    only(
        &check(&files),
        "src/report.rs:2: the report layer calls `simulate`",
    );
    // A method of the same name is not the entry point; formatting is fine.
    let mut files = base(&[(
        "report.rs",
        "fn f(s: &S) -> String { s.simulate(); format!(\"{}\", s.trace()) }\n",
    )]);
    files.insert(
        "lib.rs".into(),
        "pub mod model;\npub mod report;\npub mod units;\n".into(),
    );
    assert!(check(&files).is_empty());
}

#[test]
fn the_use_tree_parser_expands_groups() {
    let got = expand_use(" crate::a::{self, b::{C, D as E}, f} ");
    let want: Vec<Vec<String>> = [
        vec!["crate", "a"],
        vec!["crate", "a", "b", "C"],
        vec!["crate", "a", "b", "D"],
        vec!["crate", "a", "f"],
    ]
    .iter()
    .map(|v| v.iter().map(|s| s.to_string()).collect())
    .collect();
    assert_eq!(got, want);
}

/// The library's public functions (`pub fn`, in `src/` and the kernel's `kernel/src/` outside
/// the binary's `cli/` and `main.rs`), at most. The public API is what an embedder needs (the
/// requests and their answers, problems, parameters and units, `simulate` with its options and
/// metrics, the output formatting the doors use) and what the other workspace members (the FMU,
/// the Python package, the benchmarks) and `tests/` use; everything else is `pub(crate)`.
const MAX_PUBLIC_FNS: usize = 396;

/// The library's public types and constants (`pub struct`, `enum`, `trait`, `const`, `type`,
/// `static`), at most, counted as [`MAX_PUBLIC_FNS`] is.
const MAX_PUBLIC_ITEMS: usize = 361;

/// How many public functions and public types or constants a blanked file declares: each
/// `pub` followed by `fn` (also `const fn`, `async fn`, `unsafe fn`), or by `struct`, `enum`,
/// `trait`, `const`, `type`, `static`; `pub(crate)` and `pub(super)` are not counted.
fn public_items(code: &str) -> (usize, usize) {
    let (mut fns, mut items) = (0, 0);
    for (k, _) in code.match_indices("pub ") {
        if code[..k].chars().last().is_some_and(is_ident) {
            continue;
        }
        let mut rest = code[k + 4..].trim_start();
        let word = |s: &str| -> String { s.chars().take_while(|&c| is_ident(c)).collect() };
        while ["const", "async", "unsafe"].contains(&word(rest).as_str())
            && word(rest[word(rest).len()..].trim_start()) == "fn"
        {
            rest = rest[word(rest).len()..].trim_start();
        }
        match word(rest).as_str() {
            "fn" => fns += 1,
            "struct" | "enum" | "trait" | "const" | "type" | "static" => items += 1,
            _ => {}
        }
    }
    (fns, items)
}

/// The ratchet on the public API: a problem when the library (`library`: whether a file is the
/// library's, not a door's) declares more public functions or types than allowed.
fn check_public_surface(
    files: &BTreeMap<String, String>,
    library: &dyn Fn(&str) -> bool,
    (max_fns, max_items): (usize, usize),
) -> Vec<String> {
    let (mut fns, mut items) = (0, 0);
    for (_, text) in files.iter().filter(|(p, _)| library(p)) {
        let (f, i) = public_items(&blank(text));
        fns += f;
        items += i;
    }
    let mut problems = Vec::new();
    let what = "make the new item pub(crate) (or pub(super)) unless an embedder or another \
                workspace member needs it, or raise the number deliberately";
    if fns > max_fns {
        problems.push(format!(
            "{fns} pub fn in the library, more than MAX_PUBLIC_FNS = {max_fns}: {what}"
        ));
    }
    if items > max_items {
        problems.push(format!(
            "{items} pub struct/enum/trait/const/type/static in the library, more than \
             MAX_PUBLIC_ITEMS = {max_items}: {what}"
        ));
    }
    problems
}

#[test]
fn the_public_api_does_not_grow() {
    let (files, _) = library_tree();
    let library = |p: &str| !(p.starts_with("cli/") || p == "main.rs");
    let problems = check_public_surface(&files, &library, (MAX_PUBLIC_FNS, MAX_PUBLIC_ITEMS));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_new_public_item_fails_the_ratchet() {
    let files = tree(&[
        (
            "a.rs",
            "pub fn f() {}\npub(crate) fn g() {}\npub const fn h() {}\n// pub fn comment() {}\n",
        ),
        (
            "b.rs",
            "pub struct S;\npub(super) enum E {}\npub const C: u8 = 1;\n",
        ),
        ("cli/c.rs", "pub fn door() {}\npub struct Door;\n"),
    ]);
    let library = |p: &str| !p.starts_with("cli/");
    assert!(check_public_surface(&files, &library, (2, 2)).is_empty());
    let problems = check_public_surface(&files, &library, (1, 1));
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].starts_with("2 pub fn in the library, more than MAX_PUBLIC_FNS = 1"));
    assert!(problems[1].starts_with("2 pub struct/enum/trait/const/type/static"));
    assert!(problems[1].contains("make the new item pub(crate)"));
}

/// The crate roots that must deny `missing_docs`: an undocumented public item, field or variant
/// then fails the build itself (a warning would scroll by).
const DOCUMENTED_CRATES: [&str; 2] = ["src/lib.rs", "kernel/src/lib.rs"];

/// The roots among `roots` (path, text) that do not deny `missing_docs` in code (a commented
/// out attribute does not count).
fn missing_docs_not_denied(roots: &[(&str, String)]) -> Vec<String> {
    roots
        .iter()
        .filter(|(_, text)| !blank(text).contains("#![deny(missing_docs)]"))
        .map(|(path, _)| {
            format!("{path}: no #![deny(missing_docs)]: document the new item instead")
        })
        .collect()
}

#[test]
fn every_public_item_must_be_documented() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let roots: Vec<(&str, String)> = DOCUMENTED_CRATES
        .iter()
        .map(|p| {
            (
                *p,
                std::fs::read_to_string(root.join(p)).expect("crate root"),
            )
        })
        .collect();
    let problems = missing_docs_not_denied(&roots);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_crate_root_without_the_deny_fails() {
    let roots = [
        (
            "a.rs",
            "//! A.\n#![deny(missing_docs)]\npub mod m;\n".to_string(),
        ),
        (
            "b.rs",
            "//! B.\n// #![deny(missing_docs)]\n#![warn(missing_docs)]\n".to_string(),
        ),
    ];
    assert_eq!(
        missing_docs_not_denied(&roots),
        ["b.rs: no #![deny(missing_docs)]: document the new item instead"]
    );
}
