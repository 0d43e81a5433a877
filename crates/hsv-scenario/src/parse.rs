//! Reading TOML files into the serde structs of [`crate::file`] and [`crate::vehicle`] with every
//! structural problem reported together (`docs/scenarios.md`, "Validation"):
//!
//! - the bytes must be UTF-8 (the first bad byte is located);
//! - a syntax error is reported with its line and column (TOML cannot be read past it);
//! - structural errors (unknown key — with the closest valid key suggested —, wrong type, missing
//!   key) are collected by deserializing repeatedly, removing the offending key each time, so one
//!   run of `hsv sim` lists them all;
//! - `--set key=value` overrides ([`crate::file::apply_overrides`]) are applied to the parsed
//!   document first; a problem on an overridden key says so and names the key.

use serde::de::DeserializeOwned;

use crate::error::{Problem, line_col, locate_key_or_table};

/// At most this many structural problems are collected from one file.
const MAX_STRUCTURAL: usize = 64;

/// The largest input file hsv reads (scenario, vehicle, campaign and report files) \[bytes\]: the
/// largest of the repository's is a few kB, so 16 MiB leaves room for long weight arrays and
/// refuses a wrong file (a trace, an image) before it fills memory.
pub const INPUT_FILE_CAP: u64 = 16 << 20;

/// Reads an input file: a regular file (a directory, FIFO, socket or device is refused before it
/// is opened, so `/dev/zero` or a pipe cannot hang or fill memory) of at most `cap` bytes. Every
/// reader of input files goes through here (with [`INPUT_FILE_CAP`]).
pub fn read_input_file(path: &std::path::Path, cap: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    let t = meta.file_type();
    if !t.is_file() {
        let what = if t.is_dir() {
            "a directory"
        } else {
            "not a regular file (a pipe, socket or device)"
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{what}; expected a TOML file"),
        ));
    }
    let too_big = |n: u64| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{n} bytes or more, larger than the {} MiB an input file may have; expected a TOML file",
                cap >> 20
            ),
        )
    };
    if meta.len() > cap {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(cap + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_input_file`] with [`INPUT_FILE_CAP`], decoded as UTF-8: a [`crate::LoadError`] naming the
/// file (and, for bad UTF-8, the line and column of the first invalid byte).
pub fn read_input_text(path: &std::path::Path) -> Result<String, crate::LoadError> {
    let bytes = read_input_file(path, INPUT_FILE_CAP).map_err(|source| crate::LoadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    utf8_text(&bytes).map_err(|p| crate::LoadError::Invalid {
        path: path.to_path_buf(),
        problems: vec![p],
    })?;
    Ok(String::from_utf8(bytes).unwrap_or_default())
}

/// Decodes file bytes as UTF-8, or a problem locating the first invalid byte.
pub fn utf8_text(bytes: &[u8]) -> Result<&str, Problem> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        // the prefix is valid UTF-8 by construction
        let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
        Problem {
            key: String::new(),
            location: Some(line_col(prefix, good)),
            message: format!(
                "not a UTF-8 text file (invalid byte 0x{:02x} at byte offset {good}); expected a TOML file",
                bytes[good]
            ),
            structural: true,
        }
    })
}

/// Parses `text` as a TOML table and applies `overrides`: the document every later step reads.
pub fn document(text: &str, overrides: &[String]) -> Result<toml::Table, Vec<Problem>> {
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| {
        vec![Problem {
            key: String::new(),
            location: e.span().map(|s| line_col(text, s.start)),
            message: e.message().trim().to_string(),
            structural: true,
        }]
    })?;
    apply_overrides(&mut doc, overrides).map_err(|m| {
        vec![Problem {
            key: String::new(),
            location: None,
            message: m,
            structural: true,
        }]
    })?;
    Ok(doc)
}

/// Parses `text` as a TOML table, applies `overrides`, and deserializes it into `T`, collecting
/// every structural problem (see the module docs). `Ok` carries the document as well, so that
/// semantic checks can ask which keys were given ([`is_given`]).
pub fn deserialize_all<T: DeserializeOwned>(
    text: &str,
    overrides: &[String],
) -> Result<(T, toml::Table), Vec<Problem>> {
    let doc = document(text, overrides)?;
    let v = deserialize_table(doc.clone(), "", &Source::new(Some(text), overrides))?;
    Ok((v, doc))
}

/// Where a table came from: the file's text (to locate keys) and the `--set` overrides applied
/// (to say that a problem comes from one).
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    /// The file's text, when there is one.
    pub text: Option<&'a str>,
    /// The `--set key=value` overrides applied to the document.
    pub overrides: &'a [String],
}

impl<'a> Source<'a> {
    /// A source.
    pub fn new(text: Option<&'a str>, overrides: &'a [String]) -> Self {
        Source { text, overrides }
    }
}

/// Deserializes the table found at the dotted key `prefix` of a document (`""`: the whole
/// document) into `T`, collecting every structural problem with its full key, located in the
/// source text where it occurs there (see the module docs). Component kinds of the registry read
/// their parameter tables with it.
pub fn deserialize_table<T: DeserializeOwned>(
    mut doc: toml::Table,
    prefix: &str,
    source: &Source<'_>,
) -> Result<T, Vec<Problem>> {
    let overrides = source.overrides;
    // fast path: a good document deserializes directly
    if let Ok(v) = T::deserialize(doc.clone()) {
        return Ok(v);
    }
    let overridden: Vec<&str> = overrides
        .iter()
        .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
        .collect();
    let mut problems = Vec::new();
    for round in 0..MAX_STRUCTURAL {
        // the original text on the first round without overrides (exact spans); afterwards the
        // document as TOML (keys located back in the original text where they occur there)
        let exact_text = source
            .text
            .filter(|_| round == 0 && overrides.is_empty() && prefix.is_empty());
        let shown = if let Some(text) = exact_text {
            text.to_string()
        } else {
            match toml::to_string(&doc) {
                Ok(s) => s,
                Err(e) => {
                    problems.push(Problem {
                        key: String::new(),
                        location: None,
                        message: format!("cannot re-read the document: {e}"),
                        structural: true,
                    });
                    break;
                }
            }
        };
        let err = match toml::from_str::<T>(&shown) {
            Ok(_) => break,
            Err(e) => e,
        };
        let found = Shown {
            text: &shown,
            exact_text,
            prefix,
            source,
            overridden: &overridden,
        }
        .problem(&err);
        problems.push(found.problem);
        if !fix_key(&mut doc, &err, found.key.as_deref(), found.missing, prefix) {
            break;
        }
    }
    if problems.is_empty() {
        // deserializing from the table failed but from its text succeeded: report the table's error
        let e = T::deserialize(doc)
            .err()
            .map(|e| e.message().trim().to_string());
        problems.push(Problem {
            key: String::new(),
            location: None,
            message: e.unwrap_or_else(|| "cannot read the document".into()),
            structural: true,
        });
    }
    Err(problems)
}

/// The full dotted key of `k` under the dotted key `prefix` (`""`: none).
fn under_prefix(prefix: &str, k: &str) -> String {
    match (prefix.is_empty(), k.is_empty()) {
        (true, _) => k.to_string(),
        (false, true) => prefix.to_string(),
        (false, false) => format!("{prefix}.{k}"),
    }
}

/// The text one round of [`deserialize_table`] deserialized, and what locates its problems.
struct Shown<'a> {
    /// The text deserialized.
    text: &'a str,
    /// The source text, when `text` is it (spans are exact then).
    exact_text: Option<&'a str>,
    /// The dotted key of the table deserialized (`""`: the whole document).
    prefix: &'a str,
    /// The document's source.
    source: &'a Source<'a>,
    /// The keys the `--set` overrides give.
    overridden: &'a [&'a str],
}

/// One structural problem of a round of [`deserialize_table`], with its key.
struct Found {
    /// The problem, located and worded.
    problem: Problem,
    /// Its full key (the table's when the error names none), if any.
    key: Option<String>,
    /// Whether a required key is missing.
    missing: bool,
}

impl Shown<'_> {
    /// The structural problem of `err`, deserializing the text: its full key, located in the
    /// source text where it occurs there, its message improved (and marked when from `--set`).
    fn problem(&self, err: &toml::de::Error) -> Found {
        let (shown, exact_text, prefix) = (self.text, self.exact_text, self.prefix);
        let full = |k: &str| under_prefix(prefix, k);
        let message = err.message().trim().to_string();
        let missing = missing_field(&message).map(str::to_string);
        let mut key = match &missing {
            // the span is the enclosing table: name the table, then the key itself
            Some(field) => {
                let table = err
                    .span()
                    .map(|s| table_at(shown, s.start))
                    .unwrap_or_default();
                Some(full(&if table.is_empty() {
                    field.clone()
                } else {
                    format!("{table}.{field}")
                }))
            }
            None => err
                .span()
                .and_then(|s| key_at(shown, s.start))
                .map(|k| full(&k)),
        };
        let location = match exact_text {
            Some(text) if missing.is_none() => err.span().map(|s| line_col(text, s.start)),
            _ => key
                .as_deref()
                .and_then(|k| self.source.text.and_then(|t| locate_key_or_table(t, k))),
        };
        let mut message = improve(&message);
        if let Some(field) = &missing {
            message = format!("missing required key `{field}`");
        }
        if let Some(k) = &key
            && let Some(o) = self.overridden.iter().find(|o| **o == k.as_str())
        {
            message.push_str(&format!(" (from --set {o}=…)"));
        }
        if key.is_none() && !prefix.is_empty() {
            key = Some(prefix.to_string());
        }
        Found {
            problem: Problem {
                key: key.clone().unwrap_or_default(),
                location,
                message,
                structural: true,
            },
            key,
            missing: missing.is_some(),
        }
    }
}

/// Removes the problem of `err` at the full key `key` from `doc` so that the next round finds the
/// next problem: whether it could. A missing key ends the search; a wrongly typed value is
/// replaced by a placeholder of the expected type (so that a required key does not turn into a
/// missing one); an unknown key is removed.
fn fix_key(
    doc: &mut toml::Table,
    err: &toml::de::Error,
    key: Option<&str>,
    missing: bool,
    prefix: &str,
) -> bool {
    let relative = key.map(|k| {
        k.strip_prefix(prefix)
            .map(|r| r.trim_start_matches('.'))
            .unwrap_or(k)
            .to_string()
    });
    match (missing, &relative) {
        (false, Some(k)) if !k.is_empty() => match placeholder(err.message()) {
            Some(v) => replace_key(doc, k, v),
            None => remove_key(doc, k),
        },
        _ => false,
    }
}

/// Whether `--set` takes a value that is not TOML as a plain string (`kind=elm`,
/// `vehicle=../vehicles/x.toml`): yes unless it looks like a malformed number (a digit, or a sign
/// then a digit or a dot, first) or a malformed array, table or quoted string.
fn is_bare_word(v: &str) -> bool {
    let mut c = v.chars();
    match (c.next(), c.next()) {
        (None, _) => false,
        (Some(d), _) if d.is_ascii_digit() => false,
        (Some('+' | '-'), Some(d)) if d.is_ascii_digit() || d == '.' => false,
        (Some('[' | '{' | '"' | '\''), _) => false,
        _ => true,
    }
}

/// Applies `key=value` overrides (dotted keys, TOML values; a bare word is taken as a string) to a
/// parsed TOML document.
pub fn apply_overrides(doc: &mut toml::Table, overrides: &[String]) -> Result<(), String> {
    for o in overrides {
        let (key, value) = o
            .split_once('=')
            .ok_or_else(|| format!("--set {o}: expected key=value"))?;
        let key = key.trim();
        let value = value.trim();
        let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("x = {value}")) {
            Ok(mut t) => t
                .remove("x")
                .unwrap_or(toml::Value::String(value.to_string())),
            // a bare word (`kind=elm`) is a string; anything else that is not TOML is an error
            Err(_) if is_bare_word(value) => toml::Value::String(value.to_string()),
            Err(e) => {
                return Err(format!(
                    "--set {o}: key `{key}`: `{value}` is not a TOML value ({}); quote strings, \
                     integers are 64-bit signed",
                    e.message().trim()
                ));
            }
        };
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(format!("--set {o}: empty key segment"));
        }
        let mut table = &mut *doc;
        for p in &parts[..parts.len() - 1] {
            let entry = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry
                .as_table_mut()
                .ok_or_else(|| format!("--set {o}: `{p}` is not a table"))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), parsed);
    }
    Ok(())
}

/// Whether the dotted key (`controller.smpc.td.gamma.r`, `disturbance[0].slope`) is present in the
/// document.
pub fn is_given(doc: &toml::Table, dotted: &str) -> bool {
    lookup(doc, dotted).is_some()
}

fn lookup<'a>(doc: &'a toml::Table, dotted: &str) -> Option<&'a toml::Value> {
    let mut parts = segments(dotted)?.into_iter();
    let (name, index) = parts.next()?;
    let mut v = index_into(doc.get(name)?, index)?;
    for (name, index) in parts {
        v = index_into(v.as_table()?.get(name)?, index)?;
    }
    Some(v)
}

fn index_into(v: &toml::Value, index: Option<usize>) -> Option<&toml::Value> {
    match index {
        None => Some(v),
        Some(i) => v.as_array()?.get(i),
    }
}

/// `a[1].b.c` → [("a", Some(1)), ("b", None), ("c", None)].
fn segments(dotted: &str) -> Option<Vec<(&str, Option<usize>)>> {
    dotted
        .split('.')
        .map(|s| match s.find('[') {
            Some(i) => {
                let idx = s[i + 1..].strip_suffix(']')?.parse().ok()?;
                Some((&s[..i], Some(idx)))
            }
            None => Some((s, None)),
        })
        .collect()
}

/// Removes a dotted key from the document; false when it is not there.
fn remove_key(doc: &mut toml::Table, dotted: &str) -> bool {
    let Some(parts) = segments(dotted) else {
        return false;
    };
    let Some(((leaf_name, leaf_index), path)) = parts.split_last() else {
        return false;
    };
    let mut table = doc;
    for &(name, index) in path {
        let Some(v) = table.get_mut(name) else {
            return false;
        };
        let v = match index {
            None => v,
            Some(i) => match v.as_array_mut().and_then(|a| a.get_mut(i)) {
                Some(v) => v,
                None => return false,
            },
        };
        let Some(t) = v.as_table_mut() else {
            return false;
        };
        table = t;
    }
    match leaf_index {
        None => table.remove(*leaf_name).is_some(),
        Some(i) => match table.get_mut(*leaf_name).and_then(|v| v.as_array_mut()) {
            Some(a) if *i < a.len() => {
                a.remove(*i);
                true
            }
            _ => false,
        },
    }
}

/// A value of the type a serde "invalid type/value: …, expected X" message asks for.
fn placeholder(message: &str) -> Option<toml::Value> {
    let expected = message.rsplit_once("expected ")?.1.trim();
    Some(match expected {
        "f64" | "f32" => toml::Value::Float(0.0),
        "u64" | "u32" | "usize" | "i64" | "i32" | "u8" | "u16" => toml::Value::Integer(0),
        "a string" => toml::Value::String(String::new()),
        "a boolean" => toml::Value::Boolean(false),
        _ => return None,
    })
}

/// Replaces the value of a dotted key that is present; false when it is not there.
fn replace_key(doc: &mut toml::Table, dotted: &str, value: toml::Value) -> bool {
    let Some((parent, leaf)) = dotted.rsplit_once('.').map_or(Some(("", dotted)), Some) else {
        return false;
    };
    if leaf.contains('[') {
        return false;
    }
    let table = if parent.is_empty() {
        Some(doc)
    } else {
        lookup_mut(doc, parent).and_then(|v| v.as_table_mut())
    };
    match table.and_then(|t| t.get_mut(leaf)) {
        Some(v) => {
            *v = value;
            true
        }
        None => false,
    }
}

fn lookup_mut<'a>(doc: &'a mut toml::Table, dotted: &str) -> Option<&'a mut toml::Value> {
    let mut parts = segments(dotted)?.into_iter();
    let (name, index) = parts.next()?;
    let mut v = index_into_mut(doc.get_mut(name)?, index)?;
    for (name, index) in parts {
        v = index_into_mut(v.as_table_mut()?.get_mut(name)?, index)?;
    }
    Some(v)
}

fn index_into_mut(v: &mut toml::Value, index: Option<usize>) -> Option<&mut toml::Value> {
    match index {
        None => Some(v),
        Some(i) => v.as_array_mut()?.get_mut(i),
    }
}

/// The field of a serde "missing field `x`" message.
fn missing_field(message: &str) -> Option<&str> {
    let rest = message.trim().strip_prefix("missing field `")?;
    rest.split('`').next()
}

/// The dotted key whose line holds byte `offset` of a TOML text: `[table]` and `[[array]]`
/// headers (with the array index), `key = value` lines, and header lines themselves (the table's
/// key). Best effort: plain `key = value` lines and headers, as written by hand and by `toml`.
pub fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut pos = 0usize;
    for raw in text.split_inclusive('\n') {
        let end = pos + raw.len();
        let line = raw.trim();
        let header = if let Some(rest) = line.strip_prefix("[[") {
            let name = unquote_path(rest.split("]]").next().unwrap_or(""));
            let n = match counts.iter_mut().find(|(k, _)| *k == name) {
                Some((_, n)) => {
                    *n += 1;
                    *n - 1
                }
                None => {
                    counts.push((name.clone(), 1));
                    0
                }
            };
            // nested tables of earlier array entries are reset by a new entry
            Some(format!("{name}[{n}]"))
        } else if let Some(rest) = line.strip_prefix('[') {
            let name = unquote_path(rest.split(']').next().unwrap_or(""));
            Some(array_prefixed(&name, &counts))
        } else {
            None
        };
        if let Some(h) = header {
            table = h;
            if offset < end {
                return Some(table);
            }
        } else if offset < end {
            let eq = line.find('=')?;
            let k = unquote_path(&line[..eq]);
            // a line of an inline table or a multi-line array holds no key path of its own
            if k.is_empty() || k.contains(['{', '[', ',', ' ']) {
                return None;
            }
            return Some(if table.is_empty() {
                k
            } else {
                format!("{table}.{k}")
            });
        }
        pos = end;
    }
    None
}

/// The dotted name of the table in force at byte `offset` of a TOML text (`""`: the top level).
fn table_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut pos = 0usize;
    for raw in text.split_inclusive('\n') {
        if pos > offset {
            break;
        }
        let line = raw.trim();
        if line.starts_with('[') {
            // the table header itself, or a later key of it
            if let Some(k) = key_at(text, pos) {
                table = k;
            }
        }
        pos += raw.len();
    }
    table
}

/// `[a.b]` written after `[[a]]` entries belongs to the last entry: `a[n].b`.
fn array_prefixed(name: &str, counts: &[(String, usize)]) -> String {
    for (k, n) in counts {
        if let Some(rest) = name.strip_prefix(k.as_str())
            && let Some(rest) = rest.strip_prefix('.')
        {
            return format!("{k}[{}].{rest}", n - 1);
        }
    }
    name.to_string()
}

fn unquote_path(s: &str) -> String {
    s.split('.')
        .map(|p| p.trim().trim_matches('"').trim_matches('\''))
        .collect::<Vec<_>>()
        .join(".")
}

/// Rewrites serde's unknown-field message into one that suggests the closest valid key.
fn improve(message: &str) -> String {
    if let Some(rest) = message.strip_prefix("unknown variant `") {
        // serde: "unknown variant `x`, expected one of `a`, `b`" (or "expected `a` or `b`")
        if let Some((found, tail)) = rest.split_once('`') {
            let options: Vec<&str> = tail
                .split('`')
                .skip(1)
                .step_by(2)
                .filter(|s| !s.is_empty())
                .collect();
            if !options.is_empty() {
                return one_of_message(found, &options);
            }
        }
        return message.to_string();
    }
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some((name, tail)) = rest.split_once('`') else {
        return message.to_string();
    };
    let valid: Vec<&str> = tail
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|s| !s.is_empty())
        .collect();
    if valid.is_empty() {
        return format!("unknown key `{name}` (this table takes no keys)");
    }
    let list = valid.join(", ");
    match closest(name, &valid) {
        Some(best) => format!("unknown key `{name}`; did you mean `{best}`? (valid keys: {list})"),
        None => format!("unknown key `{name}` (valid keys: {list})"),
    }
}

/// The candidate closest to `word` by Damerau–Levenshtein distance, when close enough to be a
/// plausible misspelling (distance ≤ max(2, len/3)) or when one is a prefix of the other.
pub fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = 2.max(word.chars().count() / 3);
    candidates
        .iter()
        .map(|c| (strsim::damerau_levenshtein(word, c), *c))
        .filter(|(d, c)| {
            *d <= limit || (word.len() >= 2 && (c.starts_with(word) || word.starts_with(*c)))
        })
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// "expected one of a, b, c, found `x`" with a suggestion when `x` is a near miss.
pub fn one_of_message(found: &str, options: &[&str]) -> String {
    let list = options.join(", ");
    match closest(found, options) {
        Some(best) => format!("expected one of {list}, found `{found}`; did you mean `{best}`?"),
        None => format!("expected one of {list}, found `{found}`"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_at_follows_tables_and_arrays() {
        let t = "a = 1\n[run]\ndt-s = 2\n[[d]]\nx = 1\n[[d]]\nx = 2\n[d.sub]\ny = 3\n";
        let at = |needle: &str| key_at(t, t.find(needle).unwrap());
        assert_eq!(at("a = 1").as_deref(), Some("a"));
        assert_eq!(at("dt-s").as_deref(), Some("run.dt-s"));
        assert_eq!(at("x = 1").as_deref(), Some("d[0].x"));
        assert_eq!(at("x = 2").as_deref(), Some("d[1].x"));
        assert_eq!(at("y = 3").as_deref(), Some("d[1].sub.y"));
        assert_eq!(at("[run]").as_deref(), Some("run"));
    }

    #[test]
    fn closest_suggests_near_misses_only() {
        let keys = ["t-final-s", "dt-s", "control-period-s", "record-period-s"];
        assert_eq!(closest("dt", &keys), Some("dt-s"));
        assert_eq!(closest("t-finall-s", &keys), Some("t-final-s"));
        assert_eq!(closest("controll-period", &keys), Some("control-period-s"));
        assert_eq!(closest("zzzzzz", &keys), None);
    }

    #[test]
    fn given_and_remove_handle_indices() {
        let mut doc: toml::Table = toml::from_str("[[d]]\nx = 1\n[[d]]\nx = 2\ny = 3\n").unwrap();
        assert!(is_given(&doc, "d[1].y"));
        assert!(!is_given(&doc, "d[0].y"));
        assert!(!is_given(&doc, "d[2].x"));
        assert!(remove_key(&mut doc, "d[1].y"));
        assert!(!is_given(&doc, "d[1].y"));
        assert!(!remove_key(&mut doc, "d[1].y"));
        assert!(replace_key(&mut doc, "d[1].x", toml::Value::Integer(7)));
        assert_eq!(lookup(&doc, "d[1].x"), Some(&toml::Value::Integer(7)));
        assert!(!replace_key(&mut doc, "d[1].z", toml::Value::Integer(7)));
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields, rename_all = "kebab-case")]
    #[allow(dead_code)]
    struct Two {
        a: f64,
        b: Inner,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields, rename_all = "kebab-case")]
    #[allow(dead_code)]
    struct Inner {
        c: u64,
        d: String,
    }

    #[test]
    fn every_structural_problem_is_reported() {
        let text = "a = \"x\"\nzz = 1\n[b]\nc = 1.5\nd = 3\ne = 1\n";
        let problems = deserialize_all::<Two>(text, &[]).unwrap_err();
        let keys: Vec<&str> = problems.iter().map(|p| p.key.as_str()).collect();
        for k in ["a", "zz", "b.c", "b.d", "b.e"] {
            assert!(keys.contains(&k), "{k} missing from {problems:?}");
        }
        assert!(
            problems.iter().all(|p| p.location.is_some()),
            "{problems:?}"
        );
    }

    #[test]
    fn missing_keys_are_named_in_their_table() {
        let problems = deserialize_all::<Two>("a = 1.0\n[b]\nc = 1\n", &[]).unwrap_err();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].key, "b.d");
        assert!(problems[0].message.contains("missing required key `d`"));
    }

    #[test]
    fn override_type_errors_name_the_key() {
        let text = "a = 1.0\n[b]\nc = 1\nd = \"s\"\n";
        let problems = deserialize_all::<Two>(text, &["b.c=\"many\"".to_string()]).unwrap_err();
        assert_eq!(problems[0].key, "b.c", "{problems:?}");
        assert!(problems[0].message.contains("--set b.c"), "{problems:?}");
        assert_eq!(problems[0].location, Some((3, 1)));
    }
}
