//! `cargo xtask tidy`: the repository-wide checks of the invariants ARCHITECTURE.md states, and of
//! the house rules of the developers' guide, each reporting every problem with its file (and line):
//!
//! - **dependencies**: `hsv-core` depends on nothing internal; the observers, controllers and the TD
//!   on neither `hsv-dynamics` nor `hsv-scenario`; the crates below the scenario layer on no serde,
//!   TOML, thread pool or CSV; the engine `hsv-sim` on `hsv-core` and `hsv-math` alone (only
//!   `[dependencies]`: dev-dependencies may use anything for tests);
//! - **code map**: ARCHITECTURE.md names every crate and example;
//! - **module cycles**: no import cycle between the top-level modules of any crate;
//! - **function length**: no function of library or tool code (`crates/*/src`, `xtask/src`, outside
//!   `#[cfg(test)]` modules) longer than [`MAX_FN_LINES`] lines, from its `fn` line to its closing
//!   brace;
//! - **one step**: no library code outside `hsv-core` and `hsv-sim` names the `Integrator` trait
//!   or calls `Rk4`'s step: the engine's step is the only loop that integrates a plant;
//! - **history**: no issue or work-log reference (an "issue" followed by a number) in code, help
//!   texts, scenarios or reference docs: the history lives in CHANGELOG.md and docs/history/;
//! - **invariants named with their checks**: every "Architecture Invariant:" of ARCHITECTURE.md
//!   names at least one check (a test file, or `cargo xtask tidy`), and every file it names exists.

use std::path::{Path, PathBuf};

/// The longest function the tidy check allows \[lines\].
pub const MAX_FN_LINES: usize = 100;

/// Every problem of the repository at `root`, one line each (empty: tidy).
pub fn problems(root: &Path) -> Vec<String> {
    let mut p = Vec::new();
    dependencies(root, &mut p);
    code_map(root, &mut p);
    module_cycles(root, &mut p);
    function_lengths(root, &mut p);
    one_step(root, &mut p);
    history(root, &mut p);
    invariants_named(root, &mut p);
    p
}

/// `cargo xtask tidy`: prints every problem; an error when there is one.
pub fn tidy(root: &Path) -> anyhow::Result<()> {
    let p = problems(root);
    for line in &p {
        eprintln!("{line}");
    }
    if p.is_empty() {
        println!("tidy: every check passes");
        Ok(())
    } else {
        anyhow::bail!("tidy: {} problem(s)", p.len())
    }
}

/// The `[dependencies]` table of crate `krate` as text (empty when unreadable).
fn deps(root: &Path, krate: &str) -> String {
    let manifest = root.join("crates").join(krate).join("Cargo.toml");
    let text = std::fs::read_to_string(manifest).unwrap_or_default();
    let start = text
        .find("[dependencies]")
        .map(|i| i + 14)
        .unwrap_or(text.len());
    let rest = &text[start..];
    let end = rest.find("\n[").unwrap_or(rest.len());
    rest[..end].to_string()
}

/// The names of the dependencies of a `[dependencies]` text.
fn dep_names(d: &str) -> Vec<String> {
    d.lines()
        .map(|l| l.split(['=', '.']).next().unwrap_or("").trim().to_string())
        .filter(|n| !n.is_empty() && !n.starts_with('#'))
        .collect()
}

fn dependencies(root: &Path, p: &mut Vec<String>) {
    let mut forbid = |krate: &str, names: &[&str], why: &str| {
        for n in dep_names(&deps(root, krate)) {
            if names.contains(&n.as_str()) {
                p.push(format!("crates/{krate}/Cargo.toml: depends on {n}: {why}"));
            }
        }
    };
    for k in ["hsv-core", "hsv-math"] {
        for n in dep_names(&deps(root, k)) {
            if n.starts_with("hsv-") {
                forbid(
                    k,
                    &[n.as_str()],
                    "hsv-core and hsv-math depend on nothing internal",
                );
            }
        }
    }
    for k in [
        "hsv-td",
        "hsv-elm",
        "hsv-observers",
        "hsv-smpc",
        "hsv-baselines",
    ] {
        forbid(
            k,
            &["hsv-dynamics", "hsv-scenario"],
            "controllers, observers and the TD never see the truth plant",
        );
    }
    for k in [
        "hsv-core",
        "hsv-aero",
        "hsv-dynamics",
        "hsv-td",
        "hsv-elm",
        "hsv-observers",
        "hsv-smpc",
        "hsv-baselines",
        "hsv-sim",
    ] {
        forbid(
            k,
            &["serde", "serde_json", "toml", "rayon", "csv"],
            "only the scenario layer and above know files, serde, TOML and threads",
        );
    }
    for n in dep_names(&deps(root, "hsv-sim")) {
        if n.starts_with("hsv-") && n != "hsv-core" && n != "hsv-math" {
            forbid(
                "hsv-sim",
                &[n.as_str()],
                "the engine knows only hsv-core and hsv-math",
            );
        }
    }
}

fn code_map(root: &Path, p: &mut Vec<String>) {
    let map = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    for (dir, name, _) in workspace_crates(root) {
        if dir == "." {
            continue;
        }
        let named = map.contains(&format!("`{dir}/{name}`"))
            || (dir == "examples" && map.contains(&format!("`{name}`")));
        if !named {
            p.push(format!(
                "ARCHITECTURE.md: the code map does not name {dir}/{name}"
            ));
        }
    }
}

fn module_cycles(root: &Path, p: &mut Vec<String>) {
    for (_, name, dir) in workspace_crates(root) {
        p.extend(cycle_report(&name, &module_graph(&dir)));
    }
}

/// Every crate of the workspace as (folder, name, path): `crates/*`, `examples/*`, and `xtask`
/// (folder `.`).
fn workspace_crates(root: &Path) -> Vec<(String, String, PathBuf)> {
    let mut v = Vec::new();
    for dir in ["crates", "examples"] {
        for e in std::fs::read_dir(root.join(dir))
            .into_iter()
            .flatten()
            .flatten()
        {
            if e.path().join("Cargo.toml").exists() {
                let name = e.file_name().to_string_lossy().into_owned();
                v.push((dir.to_string(), name, e.path()));
            }
        }
    }
    if root.join("xtask/Cargo.toml").exists() {
        v.push((".".into(), "xtask".into(), root.join("xtask")));
    }
    v.sort();
    v
}

/// Every function of `code` (comments and strings stripped, lines kept) outside `#[cfg(test)]`
/// modules, as (name, first line from 1, lines from its `fn` line to its closing brace).
pub fn function_spans(code: &str) -> Vec<(String, usize, usize)> {
    let c: Vec<char> = code.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let line_of = |i: usize| c[..i].iter().filter(|&&x| x == '\n').count() + 1;
    // the end (index of the closing brace) of the block opening at `c[i] == '{'`
    let close = |i: usize| {
        let mut depth = 0usize;
        for (k, &ch) in c.iter().enumerate().skip(i) {
            if ch == '{' {
                depth += 1;
            } else if ch == '}' {
                depth -= 1;
                if depth == 0 {
                    return k;
                }
            }
        }
        c.len().saturating_sub(1)
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if !ident(c[i]) || (i > 0 && ident(c[i - 1])) {
            i += 1;
            continue;
        }
        let start = i;
        while i < c.len() && ident(c[i]) {
            i += 1;
        }
        let word: String = c[start..i].iter().collect();
        if word == "cfg" {
            // `#[cfg(test)] mod name {` (or `pub mod`): skip the module
            let after: String = c[i..(i + 200).min(c.len())].iter().collect();
            let compact: String = after.split_whitespace().collect::<Vec<_>>().join(" ");
            let rest = compact.replace("( test )", "(test)");
            if let Some(r) = rest.strip_prefix("(test)]")
                && let Some(r) = r.trim_start().strip_prefix("pub ").or(Some(r.trim_start()))
                && r.starts_with("mod ")
                && let Some(b) = after.find('{')
                && after[..b].find(';').is_none()
            {
                i = close(i + after[..b].chars().count()) + 1;
            }
            continue;
        }
        if word != "fn" {
            continue;
        }
        let mut j = i;
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        let ns = j;
        while j < c.len() && ident(c[j]) {
            j += 1;
        }
        if ns == j {
            continue; // `fn(` pointer types
        }
        let name: String = c[ns..j].iter().collect();
        // the body opens at the first `{` outside parentheses and brackets; a `;` first is a
        // declaration without a body
        let (mut paren, mut k) = (0i32, j);
        while k < c.len() {
            match c[k] {
                '(' | '[' => paren += 1,
                ')' | ']' => paren -= 1,
                '{' if paren == 0 => break,
                ';' if paren == 0 => break,
                _ => {}
            }
            k += 1;
        }
        if k >= c.len() || c[k] == ';' {
            i = k;
            continue;
        }
        let end = close(k);
        let first = line_of(start);
        out.push((name, first, line_of(end) - first + 1));
        i = k + 1; // nested functions are counted too
    }
    out
}

fn function_lengths(root: &Path, p: &mut Vec<String>) {
    let mut files = Vec::new();
    for (dir, _, path) in workspace_crates(root) {
        if dir != "examples" {
            rust_files(&path.join("src"), &mut files);
        }
    }
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for (name, line, n) in function_spans(&strip_comments_and_strings(&text)) {
            if n > MAX_FN_LINES {
                p.push(format!(
                    "{}:{line}: fn {name} is {n} lines (at most {MAX_FN_LINES})",
                    rel(root, &f)
                ));
            }
        }
    }
}

/// Whether stripped `code` names the `Integrator` trait or calls `Rk4`'s step.
pub fn integrates(code: &str) -> bool {
    let compact: String = code.chars().filter(|c| !c.is_whitespace()).collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let word = |w: &str| {
        compact.match_indices(w).any(|(i, _)| {
            !compact[..i].ends_with(ident) && !compact[i + w.len()..].starts_with(ident)
        })
    };
    word("Integrator") || compact.contains("Rk4.step(") || compact.contains("Rk4::step(")
}

fn one_step(root: &Path, p: &mut Vec<String>) {
    let mut files = Vec::new();
    for (_, name, path) in workspace_crates(root) {
        if name != "hsv-core" && name != "hsv-sim" {
            rust_files(&path.join("src"), &mut files);
        }
    }
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        if integrates(&strip_comments_and_strings(&text)) {
            p.push(format!(
                "{}: integrates a plant outside the engine (the step exists once, hsv_sim::Simulation::step)",
                rel(root, &f)
            ));
        }
    }
}

fn rel(root: &Path, f: &Path) -> String {
    f.strip_prefix(root).unwrap_or(f).display().to_string()
}

/// Where `text` has a reference to an issue by number (the word "issue" or "issues", any case,
/// then a number, with or without `#`): the 1-based lines.
pub fn history_lines(text: &str) -> Vec<usize> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.to_lowercase();
        let mut from = 0;
        while let Some(k) = l[from..].find("issue") {
            let at = from + k;
            let rest = l[at + 5..].trim_start_matches(['s', ' ', '#']);
            let word_start = at == 0 || !l[..at].ends_with(|ch: char| ch.is_alphanumeric());
            if word_start && rest.starts_with(|ch: char| ch.is_ascii_digit()) {
                out.push(n + 1);
                break;
            }
            from = at + 5;
        }
    }
    out
}

fn history(root: &Path, p: &mut Vec<String>) {
    let mut files = Vec::new();
    text_files(root, root, &mut files);
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for line in history_lines(&text) {
            p.push(format!(
                "{}:{line}: an issue reference (the history lives in CHANGELOG.md and docs/history/)",
                rel(root, &f)
            ));
        }
    }
}

/// The code, scenario and document files under `dir`, without CHANGELOG.md, docs/history/, build
/// outputs and hidden folders.
fn text_files(root: &Path, dir: &Path, into: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = e.path();
        let r = rel(root, &path);
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name != ".ci" && name != ".github"
            || ["target", "results", "CHANGELOG.md", "docs/history"].contains(&r.as_str())
            || name == "target"
        {
            continue;
        }
        if path.is_dir() {
            text_files(root, &path, into);
        } else if ["rs", "toml", "md", "py", "sh", "yml", "yaml", "h", "c"]
            .iter()
            .any(|x| path.extension().is_some_and(|e| e == *x))
            || r == ".ci/run"
        {
            into.push(path);
        }
    }
}

/// Every "Architecture Invariant:" bullet of ARCHITECTURE.md names a check that exists: at least
/// one file in backticks that exists (a test), or `cargo xtask tidy`; a named file that does not
/// exist is a problem too.
fn invariants_named(root: &Path, p: &mut Vec<String>) {
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    for (line, bullet) in invariant_bullets(&text) {
        let files: Vec<&str> = bullet
            .split('`')
            .skip(1)
            .step_by(2)
            .filter(|s| s.contains('/') && (s.ends_with(".rs") || s.ends_with('/')))
            .collect();
        for f in &files {
            if !root.join(f).exists() {
                p.push(format!(
                    "ARCHITECTURE.md:{line}: the invariant names `{f}`, which does not exist"
                ));
            }
        }
        if files.is_empty() && !bullet.contains("`cargo xtask tidy`") {
            p.push(format!(
                "ARCHITECTURE.md:{line}: the invariant names no check (a test file or `cargo xtask tidy`)"
            ));
        }
    }
}

/// The "Architecture Invariant:" bullets of a text: (1-based line, the bullet's text up to the next
/// bullet, heading or blank line).
pub fn invariant_bullets(text: &str) -> Vec<(usize, String)> {
    let mut out: Vec<(usize, String)> = Vec::new();
    let mut open = false;
    for (n, line) in text.lines().enumerate() {
        if line.starts_with("- Architecture Invariant:") {
            out.push((n + 1, line.to_string()));
            open = true;
        } else if open && line.starts_with("  ") && !line.trim().is_empty() {
            if let Some(last) = out.last_mut() {
                last.1.push(' ');
                last.1.push_str(line.trim());
            }
        } else {
            open = false;
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// No import cycles between the top-level modules of any crate.
//
// A top-level module `m` of a crate is `src/m.rs` or `src/m/mod.rs` (its files: that file and every
// file under `src/m/`). `src/lib.rs`, `src/main.rs` and `src/bin/` are crate roots, not modules.
// m → n when m's code (comments, doc comments and string literals removed) names `crate::n`: in
// `use crate::n…`, in a group `use crate::{n, a::{b, c}}`, or in a path `crate::n::f()` (also
// `$crate::n` in a macro). Self-edges are allowed.

type Graph = std::collections::BTreeMap<String, std::collections::BTreeSet<String>>;

/// The source with `//` and (nested) `/* */` comments and the contents of string and char
/// literals removed (each replaced by a space; line breaks inside comments and strings are kept, so
/// that a line of the result is the same line of the source).
fn strip_comments_and_strings(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            continue;
        }
        if c[i] == '/' && next == Some('*') {
            let mut depth = 0usize;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
            out.push(' ');
            continue;
        }
        // raw strings: r"…", r#"…"#, br#"…"# (the `r` must start a token, possibly after `b`)
        let starts_token =
            i == 0 || !ident(c[i - 1]) || (c[i - 1] == 'b' && (i < 2 || !ident(c[i - 2])));
        if c[i] == 'r'
            && starts_token
            && let Some(k) = raw_string_end(&c, i, &mut out)
        {
            out.push(' ');
            i = k;
            continue;
        }
        if c[i] == '"' {
            let mut k = i + 1;
            while k < c.len() && c[k] != '"' {
                if c[k] == '\\' {
                    k += 1;
                }
                if c.get(k) == Some(&'\n') {
                    out.push('\n');
                }
                k += 1;
            }
            out.push(' ');
            i = k + 1;
            continue;
        }
        if c[i] == '\'' {
            // a char literal ('x', '\n', '\u{..}') or a lifetime ('a)
            if next == Some('\\') {
                let mut k = i + 2;
                while k < c.len() && c[k] != '\'' {
                    k += 1;
                }
                out.push(' ');
                i = k + 1;
                continue;
            }
            if c.get(i + 2) == Some(&'\'') {
                out.push(' ');
                i += 3;
                continue;
            }
        }
        out.push(c[i]);
        i += 1;
    }
    out
}

/// The index after the raw string literal starting at `c[i] == 'r'` (`r"…"`, `r#"…"#`), pushing
/// the line breaks inside it to `out`; `None` when no raw string starts there.
fn raw_string_end(c: &[char], i: usize, out: &mut String) -> Option<usize> {
    let mut j = i + 1;
    while j < c.len() && c[j] == '#' {
        j += 1;
    }
    if c.get(j) != Some(&'"') {
        return None;
    }
    let hashes = j - i - 1;
    let mut k = j + 1;
    while k < c.len() {
        if c[k] == '"' && (0..hashes).all(|h| c.get(k + 1 + h) == Some(&'#')) {
            return Some(k + 1 + hashes);
        }
        if c[k] == '\n' {
            out.push('\n');
        }
        k += 1;
    }
    Some(k)
}

/// The top-level module names a source text reaches through `crate::` (comments already removed).
fn crate_paths(code: &str) -> std::collections::BTreeSet<String> {
    let c: Vec<char> = code.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let skip_ws = |mut i: usize| {
        while i < c.len() && c[i].is_whitespace() {
            i += 1;
        }
        i
    };
    let word = |i: usize| {
        let mut j = i;
        while j < c.len() && ident(c[j]) {
            j += 1;
        }
        (c[i..j].iter().collect::<String>(), j)
    };
    // the first segment of each item of the group opening at `c[i] == '{'`; a group that is
    // itself an item (`crate::{{a, b}, c}`) holds items too, a group after a path
    // (`crate::{a::{b, c}}`) does not
    fn group(
        c: &[char],
        mut i: usize,
        found: &mut std::collections::BTreeSet<String>,
        ident: &dyn Fn(char) -> bool,
    ) {
        let mut top: Vec<bool> = Vec::new();
        let mut item_start = true;
        while i < c.len() {
            let ch = c[i];
            match ch {
                '{' => {
                    top.push(item_start && top.last().copied().unwrap_or(true));
                    item_start = true;
                }
                '}' => {
                    top.pop();
                    if top.is_empty() {
                        return;
                    }
                    item_start = false;
                }
                ',' => item_start = true,
                _ if ch.is_whitespace() => {}
                _ if ident(ch) => {
                    let mut j = i;
                    while j < c.len() && ident(c[j]) {
                        j += 1;
                    }
                    let name: String = c[i..j].iter().collect();
                    if item_start && top.last() == Some(&true) && name != "self" {
                        found.insert(name);
                    }
                    item_start = false;
                    i = j;
                    continue;
                }
                _ => item_start = false,
            }
            i += 1;
        }
    }
    let mut found = std::collections::BTreeSet::new();
    let mut i = 0;
    while i < c.len() {
        if !ident(c[i]) || (i > 0 && ident(c[i - 1])) {
            i += 1;
            continue;
        }
        let (w, end) = word(i);
        i = end;
        if w != "crate" {
            continue;
        }
        let j = skip_ws(end);
        if !(c.get(j) == Some(&':') && c.get(j + 1) == Some(&':')) {
            continue; // `pub(crate)`, `crate` alone
        }
        let k = skip_ws(j + 2);
        match c.get(k) {
            Some('{') => group(&c, k, &mut found, &ident),
            Some(&ch) if ident(ch) => {
                let (name, _) = word(k);
                if name != "self" {
                    found.insert(name);
                }
            }
            _ => {}
        }
    }
    found
}

fn rust_files(dir: &std::path::Path, into: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, into);
        } else if p.extension().is_some_and(|x| x == "rs") {
            into.push(p);
        }
    }
}

/// The top-level module graph of the crate in `dir` (edges only between its own modules).
fn module_graph(dir: &std::path::Path) -> Graph {
    let src = dir.join("src");
    let mut modules: std::collections::BTreeMap<String, Vec<std::path::PathBuf>> =
        Default::default();
    for e in std::fs::read_dir(&src).into_iter().flatten().flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_file() {
            if let Some(stem) = name.strip_suffix(".rs")
                && stem != "lib"
                && stem != "main"
            {
                modules.entry(stem.to_string()).or_default().push(p);
            }
        } else if p.is_dir() && name != "bin" {
            let mut files = Vec::new();
            rust_files(&p, &mut files);
            if p.join("mod.rs").exists() || src.join(format!("{name}.rs")).exists() {
                modules.entry(name).or_default().extend(files);
            }
        }
    }
    let mut graph = Graph::new();
    for (m, files) in &modules {
        let mut out = std::collections::BTreeSet::new();
        for f in files {
            let text = std::fs::read_to_string(f).unwrap_or_default();
            for n in crate_paths(&strip_comments_and_strings(&text)) {
                if &n != m && modules.contains_key(&n) {
                    out.insert(n);
                }
            }
        }
        graph.insert(m.clone(), out);
    }
    graph
}

/// The strongly connected components of more than one node (Tarjan), each sorted, in name order.
fn cyclic_components(g: &Graph) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a Graph,
        index: std::collections::BTreeMap<&'a str, usize>,
        low: std::collections::BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: std::collections::BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on_stack.insert(v);
        for w in t.g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if w == v || !t.g.contains_key(w) {
                continue;
            }
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on_stack.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on_stack.remove(w);
                comp.push(w.to_string());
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
    let mut t = T {
        g,
        index: Default::default(),
        low: Default::default(),
        stack: Vec::new(),
        on_stack: Default::default(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out.sort();
    t.out
}

/// The shortest cycle through `start` (breadth first; `start` first and last), if any.
fn shortest_cycle(g: &Graph, start: &str) -> Option<Vec<String>> {
    let mut parent: std::collections::BTreeMap<&str, &str> = Default::default();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for w in g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if w == v {
                continue;
            }
            if w == start {
                let mut back = Vec::new();
                let mut x = v;
                while x != start {
                    back.push(x.to_string());
                    x = parent[x];
                }
                back.reverse();
                let mut path = vec![start.to_string()];
                path.extend(back);
                path.push(start.to_string());
                return Some(path);
            }
            if !parent.contains_key(w) {
                parent.insert(w, v);
                queue.push_back(w);
            }
        }
    }
    None
}

/// One line per cycle: for each cyclic component, its members, then the shortest cycle through
/// each of its members (duplicates removed), e.g. `crate: a -> b -> a`.
fn cycle_report(krate: &str, g: &Graph) -> Vec<String> {
    let mut lines = Vec::new();
    for comp in cyclic_components(g) {
        lines.push(format!(
            "{krate}: modules {} import each other in a cycle:",
            comp.join(", ")
        ));
        let mut seen: Vec<Vec<String>> = Vec::new();
        for m in &comp {
            let Some(cycle) = shortest_cycle(g, m) else {
                continue;
            };
            // the same cycle seen from another member is a rotation of it
            let body = &cycle[..cycle.len() - 1];
            let min = (0..body.len()).min_by_key(|&i| &body[i]).unwrap_or(0);
            let canon: Vec<String> = body[min..].iter().chain(&body[..min]).cloned().collect();
            if !seen.contains(&canon) {
                seen.push(canon);
                lines.push(format!("  {krate}: {}", cycle.join(" -> ")));
            }
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(edges: &[(&str, &str)]) -> Graph {
        let mut g = Graph::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    }

    #[test]
    fn the_cycle_finder_finds_cycles_and_only_cycles() {
        // a DAG with a self-edge: no cycle
        let dag = graph(&[("a", "b"), ("b", "c"), ("a", "c"), ("c", "c"), ("d", "a")]);
        assert!(cyclic_components(&dag).is_empty());
        assert!(cycle_report("k", &dag).is_empty());
        // a 2-cycle, and a separate 3-cycle reached from it
        let g = graph(&[
            ("a", "b"),
            ("b", "a"),
            ("b", "c"),
            ("c", "d"),
            ("d", "e"),
            ("e", "c"),
            ("e", "f"),
        ]);
        assert_eq!(
            cyclic_components(&g),
            vec![
                vec!["a".to_string(), "b".into()],
                vec!["c".into(), "d".into(), "e".into()]
            ]
        );
        assert_eq!(shortest_cycle(&g, "d").unwrap(), vec!["d", "e", "c", "d"]);
        assert_eq!(shortest_cycle(&g, "f"), None);
        let report = cycle_report("k", &g);
        assert!(
            report.contains(&"  k: a -> b -> a".to_string()),
            "{report:?}"
        );
        assert!(
            report.contains(&"  k: c -> d -> e -> c".to_string()),
            "{report:?}"
        );
        assert_eq!(report.len(), 4, "{report:?}");
    }

    #[test]
    fn the_import_parser_reads_groups_paths_and_skips_comments_and_strings() {
        let src = r##"
    //! Docs naming [`crate::docs_only`].
    use crate::{alpha::X, beta, gamma::{self, Y}, delta as d};
    use crate::{ {nested_a, nested_b::Z}, theta::{iota::{J}, kappa} };
    use crate :: spaced;
    pub(crate) use std::fmt;
    /// `crate::doc_comment`
    // crate::line_comment
    /* crate::block /* crate::nested */ crate::still_comment */
    fn f<'a>(x: &'a str) -> char {
        let _ = crate::epsilon::g(x);
        let _ = "crate::in_string // not a comment";
        let _ = r#"crate::in_raw "string""#;
        let _ = '"';
        let _ = crate::zeta::H;
        'x'
    }
    macro_rules! m { () => { $crate::eta::I } }
    "##;
        let found = crate_paths(&strip_comments_and_strings(src));
        let names: Vec<&str> = found.iter().map(String::as_str).collect();
        assert_eq!(
            names,
            [
                "alpha", "beta", "delta", "epsilon", "eta", "gamma", "nested_a", "nested_b",
                "spaced", "theta", "zeta"
            ]
        );
    }

    #[test]
    fn function_spans_count_from_fn_to_brace_and_skip_test_modules() {
        let src = "fn a() {\n    let s = \"}\n}\";\n}\ntrait T { fn d(&self); }\n\
                   pub(crate) fn b<F: Fn(u8)>(f: F)\nwhere F: Copy,\n{\n    f(1);\n}\n\
                   #[cfg(test)]\nmod tests {\n    fn c() {}\n}\nfn e() { fn inner() {} }\n";
        let spans = function_spans(&strip_comments_and_strings(src));
        let names: Vec<(&str, usize, usize)> =
            spans.iter().map(|(n, l, k)| (n.as_str(), *l, *k)).collect();
        assert_eq!(
            names,
            [("a", 1, 4), ("b", 6, 5), ("e", 15, 1), ("inner", 15, 1)]
        );
    }

    #[test]
    fn integrates_finds_the_trait_and_the_step_only() {
        assert!(integrates("fn f<I: Integrator>(i: I) {}"));
        assert!(integrates("let x = Rk4 . step (&p, t, &x, &u, dt);"));
        assert!(!integrates(
            "let r = hsv_core::Rk4; sim.step(&mut rec); struct MyIntegrator;"
        ));
    }

    #[test]
    fn history_lines_find_issue_numbers_and_nothing_else() {
        let i = "issue";
        let text = format!(
            "ok: the {i} tracker\nsee {i} 16\nIssues #3 and 4\nmis{i} 5 is a word\n{i}: none\n"
        );
        assert_eq!(history_lines(&text), [2, 3]);
    }

    #[test]
    fn invariant_bullets_run_to_the_next_bullet() {
        let text =
            "- Architecture Invariant: a\n  `x/y.rs`\n- other\n- Architecture Invariant: b\n\nc\n";
        assert_eq!(
            invariant_bullets(text),
            [
                (1, "- Architecture Invariant: a `x/y.rs`".to_string()),
                (4, "- Architecture Invariant: b".to_string())
            ]
        );
    }

    /// The repository itself is tidy (what `cargo xtask tidy` checks, in the test suite too).
    #[test]
    fn the_repository_is_tidy() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let p = problems(&root);
        assert!(p.is_empty(), "{}", p.join("\n"));
    }
}
