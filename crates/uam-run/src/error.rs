//! Errors for bad input: every problem names the file, the field and what is allowed.
//!
//! A [`LoadError`] carries one or more [`FieldError`]s so that `uam check` can explain every problem
//! of a file at once. The CLI maps a [`LoadError`] to exit code 2.

use std::fmt;
use std::path::{Path, PathBuf};

/// One problem with one field of an input file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `structure.mass_kg` (or `(file)` for the whole document).
    pub field: String,
    /// What is wrong, e.g. `must be positive, got -3`.
    pub problem: String,
    /// What is allowed, e.g. `a number in (0, 500] kg`.
    pub allowed: String,
}

impl FieldError {
    /// Builds a field error.
    pub fn new(
        field: impl Into<String>,
        problem: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        Self { field: field.into(), problem: problem.into(), allowed: allowed.into() }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.problem)?;
        if !self.allowed.is_empty() {
            write!(f, " (allowed: {})", self.allowed)?;
        }
        Ok(())
    }
}

/// A file that could not be read, parsed or validated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadError {
    /// The file the problems are in.
    pub file: PathBuf,
    /// Every problem found (at least one).
    pub errors: Vec<FieldError>,
}

impl LoadError {
    /// A load error with a single problem.
    pub fn one(file: &Path, error: FieldError) -> Self {
        Self { file: file.to_path_buf(), errors: vec![error] }
    }

    /// Reads a TOML file's text; a file that cannot be read is a one-problem error naming it.
    pub fn read_toml_text(path: &Path) -> Result<String, LoadError> {
        std::fs::read_to_string(path).map_err(|e| {
            LoadError::one(
                path,
                FieldError::new("(file)", format!("cannot read: {e}"), "a readable TOML file"),
            )
        })
    }

    /// Each problem as one line `FILE: FIELD: PROBLEM (allowed: ...)`.
    pub fn lines(&self) -> Vec<String> {
        self.errors.iter().map(|e| format!("{}: {e}", self.file.display())).collect()
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.lines().join("\n"))
    }
}

impl std::error::Error for LoadError {}

/// Turns a `toml` deserialization error into a [`FieldError`], recovering the field's dotted path
/// from the error's span in `src` (the nearest `[table]` header above it plus the key on its line),
/// and the allowed values from serde's `expected ...` text.
pub fn field_error_from_toml(src: &str, err: &toml::de::Error) -> FieldError {
    let msg = err.message().trim().to_string();
    let (problem, allowed) = split_expected(&msg);
    // serde names the key itself for unknown and missing fields; otherwise it is the key on the line.
    let named = backticked(&msg)
        .filter(|_| msg.starts_with("missing field") || msg.starts_with("unknown field"));
    let mut field = named.clone();
    let mut line_no = None;
    if let Some(span) = err.span() {
        let start = span.start.min(src.len());
        let line_idx = src[..start].matches('\n').count();
        line_no = Some(line_idx + 1);
        let header = table_header_above(src, line_idx);
        let line = src.lines().nth(line_idx).unwrap_or("");
        let key = if line.trim_start().starts_with('[') {
            None
        } else {
            line.split('=')
                .next()
                .map(|k| k.trim().trim_matches('"').to_string())
                .filter(|k| !k.is_empty())
        };
        let key = key.or_else(|| {
            line.trim_start()
                .starts_with('[')
                .then(|| key_with_value(src, line_idx, &msg))
                .flatten()
        });
        let leaf = named.clone().or(key);
        // An unknown `[a.b]` table is reported at its own header line: the header is the path
        // (not `a.b.b`).
        let header_names_it = line.trim_start().starts_with('[')
            && header.as_deref().is_some_and(|h| {
                leaf.as_deref().is_some_and(|l| h == l || h.ends_with(&format!(".{l}")))
            });
        field = Some(if header_names_it {
            header.clone().unwrap_or_default()
        } else {
            join_path(header.as_deref(), leaf.as_deref())
        });
    }
    let field = field.unwrap_or_else(|| "(file)".to_string());
    let problem = match line_no {
        Some(l) => format!("{problem} (line {l})"),
        None => problem,
    };
    FieldError::new(field, problem, allowed)
}

fn join_path(header: Option<&str>, leaf: Option<&str>) -> String {
    match (header, leaf) {
        (Some(h), Some(l)) => format!("{h}.{l}"),
        (Some(h), None) => h.to_string(),
        (None, Some(l)) => l.to_string(),
        (None, None) => "(file)".to_string(),
    }
}

/// The name of the `[table]` (or `[[array]]`) header governing line `line_idx` (0-based), if any.
fn table_header_above(src: &str, line_idx: usize) -> Option<String> {
    src.lines().take(line_idx + 1).collect::<Vec<_>>().iter().rev().find_map(|l| {
        let t = l.trim();
        if t.starts_with('[') {
            Some(t.trim_start_matches('[').split(']').next().unwrap_or("").trim().to_string())
        } else {
            None
        }
    })
}

/// The first `backticked` word of a message.
fn backticked(msg: &str) -> Option<String> {
    let a = msg.find('`')?;
    let b = msg[a + 1..].find('`')?;
    Some(msg[a + 1..a + 1 + b].to_string())
}

/// Splits serde's message into problem and allowed parts, in words (shared with the robot file's
/// errors: [`uam_model::error::toml_message`]).
fn split_expected(msg: &str) -> (String, String) {
    uam_model::error::toml_message(msg)
}

/// The literal a serde `invalid type: string "0.95", expected f64` message found (`"0.95"`).
fn found_literal(msg: &str) -> Option<String> {
    let rest =
        msg.strip_prefix("invalid type: ").or_else(|| msg.strip_prefix("invalid value: "))?;
    let found = rest.split(", expected").next()?;
    let lit = found.split_once(' ').map(|(_, l)| l).unwrap_or(found).trim();
    let lit = lit.strip_prefix("point ").unwrap_or(lit);
    Some(lit.trim_matches('`').to_string())
}

/// For an error reported at a `[table]` header (serde buffers an internally tagged table, such
/// as `[structure]`, and loses the key's position): the one key of that table whose value is the
/// literal the message found.
fn key_with_value(src: &str, header_line: usize, msg: &str) -> Option<String> {
    let lit = found_literal(msg)?;
    let mut hits = src
        .lines()
        .skip(header_line + 1)
        .take_while(|l| !l.trim_start().starts_with('['))
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            let v = v.trim();
            let v = v.split(" #").next().unwrap_or(v).trim();
            (v == lit).then(|| k.trim().trim_matches('"').to_string())
        });
    let first = hits.next()?;
    hits.next().is_none().then_some(first)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        mass_kg: f64,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        seed: u64,
        inner: Inner,
    }

    fn err(src: &str) -> FieldError {
        let e = toml::from_str::<Outer>(src).unwrap_err();
        field_error_from_toml(src, &e)
    }

    #[test]
    fn unknown_field_names_the_table_and_key_and_the_allowed_keys() {
        let e = err("seed = 1\n[inner]\nmass_kg = 3.0\nmas = 2\n");
        assert_eq!(e.field, "inner.mas");
        assert!(e.problem.contains("unknown field"), "{e}");
        assert!(e.allowed.contains("mass_kg"), "{e}");
        assert!(e.problem.contains("line 4"), "{e}");
    }

    #[test]
    fn wrong_type_names_the_key() {
        let e = err("seed = \"x\"\n[inner]\nmass_kg = 3.0\n");
        assert_eq!(e.field, "seed");
        assert!(e.allowed.starts_with("a whole number"), "{e}");
        let e = err("seed = 1\n[inner]\nmass_kg = \"3\"\n");
        assert_eq!(e.field, "inner.mass_kg");
        assert!(e.allowed.starts_with("a number"), "{e}");
        assert!(e.problem.contains("wrong kind of value"), "{e}");
        assert!(!e.to_string().contains("f64"), "{e}");
    }

    #[test]
    fn an_unknown_table_is_named_once() {
        let e = err("seed = 1\n[inner]\nmass_kg = 3.0\n[inner.extra]\nx = 1\n");
        assert_eq!(e.field, "inner.extra", "{e}");
        let e = err("seed = 1\n[inner]\nmass_kg = 3.0\n[extra]\nx = 1\n");
        assert_eq!(e.field, "extra", "{e}");
    }

    #[test]
    fn missing_field_names_the_table_and_missing_key() {
        let e = err("seed = 1\n[inner]\n");
        assert_eq!(e.field, "inner.mass_kg", "{e}");
        assert!(e.problem.contains("missing field"), "{e}");
    }

    #[test]
    fn display_has_field_problem_allowed() {
        let l = LoadError::one(Path::new("a.toml"), FieldError::new("x", "bad", "1..2"));
        assert_eq!(l.to_string(), "a.toml: x: bad (allowed: 1..2)");
    }
}
