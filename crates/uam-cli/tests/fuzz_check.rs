//! A bounded fuzz of the file readers (issue 10, "Bad input"): the shipped scenario, robot and
//! sweep files, mutated (a value's type changed, a non-finite or huge number, a key deleted,
//! duplicated or misspelled, the file truncated, garbage bytes inserted), each given to
//! `uam check`. Every mutant either checks ok (exit 0) or is rejected with exit 2 and a first
//! stderr line `error: <the file>: ...`; never a signal or a panic; a mutant with a non-finite
//! number as a value is always rejected. A fixed number of cases (`CASES`) keeps it to seconds.

mod common;
use common::{repo, scratch};

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Mutants per run (each one `uam check` process).
const CASES: u32 = 1024;

/// The shipped files, with their relative references made absolute so a mutant can live anywhere.
fn corpus() -> Vec<(String, String)> {
    let root = repo();
    let abs = |p: &Path| format!("{:?}", p.display().to_string());
    let mut out = Vec::new();
    for dir in ["scenarios", "scenarios/sweeps", "robots"] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        names.sort();
        for p in names {
            let mut t = std::fs::read_to_string(&p).unwrap();
            let parent = p.parent().unwrap();
            // `"../x"` or `"x.toml"` relative to the file's folder.
            for (quote_from, base) in [("\"../", parent.parent().unwrap()), ("\"", parent)] {
                let mut fixed = String::new();
                for line in t.lines() {
                    let is_ref = ["robot", "scenario", "urdf"]
                        .iter()
                        .any(|k| line.trim_start().starts_with(&format!("{k} =")));
                    if let (true, Some(i)) = (is_ref, line.find(quote_from)) {
                        let rest = &line[i + quote_from.len()..];
                        if let Some(j) = rest.find('"') {
                            let rel = &rest[..j];
                            if !rel.starts_with('/') {
                                let target = base.join(rel);
                                if target.exists() {
                                    fixed += &format!("{}{}\n", &line[..i], abs(&target));
                                    continue;
                                }
                            }
                        }
                    }
                    fixed += line;
                    fixed += "\n";
                }
                t = fixed;
            }
            out.push((p.file_name().unwrap().to_string_lossy().into_owned(), t));
        }
    }
    assert!(out.len() >= 10, "{}", out.len());
    out
}

/// One mutation of a file's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value of the k-th `key = value` line.
    Value(usize, &'static str),
    /// Delete the k-th `key = value` line.
    Delete(usize),
    /// Duplicate the k-th `key = value` line.
    Duplicate(usize),
    /// Misspell the k-th line's key (a letter inserted).
    Misspell(usize),
    /// Keep only the first fraction (per mille) of the bytes.
    Truncate(u16),
    /// Insert bytes at a fraction (per mille) of the file.
    Garbage(u16, Vec<u8>),
}

const VALUES: &[&str] = &[
    "inf",
    "-inf",
    "nan",
    "+nan",
    "1e309",
    "-1e309",
    "1e308",
    "-1e300",
    "1e-320",
    "0",
    "-0.0",
    "9223372036854775807",
    "-1",
    "\"text\"",
    "true",
    "[]",
    "[1.0, inf]",
    "{ a = 1 }",
    "[[1, 2], [3]]",
    "1979-05-27T07:32:00Z",
    "'''multi'''",
];

/// Values that are non-finite numbers: a file carrying one as a value must be rejected.
fn non_finite(v: &str) -> bool {
    ["inf", "-inf", "nan", "+nan", "1e309", "-1e309", "[1.0, inf]"].contains(&v)
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), prop::sample::select(VALUES)).prop_map(|(k, v)| Mutation::Value(k, v)),
        1 => any::<usize>().prop_map(Mutation::Delete),
        1 => any::<usize>().prop_map(Mutation::Duplicate),
        1 => any::<usize>().prop_map(Mutation::Misspell),
        1 => (0u16..1000).prop_map(Mutation::Truncate),
        1 => (0u16..1000, prop::collection::vec(any::<u8>(), 1..12))
            .prop_map(|(at, b)| Mutation::Garbage(at, b)),
    ]
}

/// The indices of `key = value` lines (not comments, not table headers).
fn key_lines(lines: &[&str]) -> Vec<usize> {
    lines
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim_start();
            !t.starts_with('#')
                && !t.starts_with('[')
                && t.find('=').is_some_and(|i| {
                    let k = t[..i].trim();
                    !k.is_empty()
                        && k.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
                })
        })
        .map(|(i, _)| i)
        .collect()
}

/// Applies `m`; returns the bytes and whether a non-finite number became a value.
fn apply(text: &str, m: &Mutation) -> (Vec<u8>, bool) {
    let lines: Vec<&str> = text.lines().collect();
    let keys = key_lines(&lines);
    let pick = |k: usize| keys[k % keys.len()];
    let join = |ls: Vec<String>| (ls.join("\n") + "\n").into_bytes();
    let owned = || lines.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    match m {
        Mutation::Value(k, v) => {
            let i = pick(*k);
            let mut ls = owned();
            let eq = ls[i].find('=').unwrap();
            // A value continued over several lines (an array) is not cut: skip those.
            let rest = ls[i][eq + 1..].trim();
            let multiline = rest.starts_with('[') && !rest.ends_with(']')
                || rest.starts_with("\"\"\"") && rest.len() < 6;
            if multiline {
                return (join(ls), false);
            }
            ls[i] = format!("{}= {v}", &ls[i][..eq]);
            (join(ls), non_finite(v))
        }
        Mutation::Delete(k) => {
            let mut ls = owned();
            ls.remove(pick(*k));
            (join(ls), false)
        }
        Mutation::Duplicate(k) => {
            let mut ls = owned();
            let i = pick(*k);
            ls.insert(i, ls[i].clone());
            (join(ls), false)
        }
        Mutation::Misspell(k) => {
            let mut ls = owned();
            let i = pick(*k);
            let at = ls[i].len() - ls[i].trim_start().len() + 1;
            ls[i].insert(at, 'x');
            (join(ls), false)
        }
        Mutation::Truncate(f) => {
            let b = text.as_bytes();
            (b[..b.len() * *f as usize / 1000].to_vec(), false)
        }
        Mutation::Garbage(f, g) => {
            let mut b = text.as_bytes().to_vec();
            let at = b.len() * *f as usize / 1000;
            b.splice(at..at, g.iter().copied());
            (b, false)
        }
    }
}

#[test]
fn mutated_files_are_accepted_or_rejected_cleanly() {
    let files = corpus();
    let dir = scratch("fuzz");
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    });
    let counter = std::cell::Cell::new(0usize);
    let (accepted, rejected) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner
        .run(&(0..files.len(), mutation()), |(f, m)| {
            let (name, text) = &files[f];
            let (bytes, must_reject) = apply(text, &m);
            let n = counter.get();
            counter.set(n + 1);
            // The name keeps the original's (a URDF stays a URDF, `.toml` stays TOML).
            let path = dir.join(format!("m{n}-{name}"));
            std::fs::write(&path, &bytes).unwrap();
            let p = path.to_str().unwrap();
            let out = Command::new(env!("CARGO_BIN_EXE_uam"))
                .args(["check", p])
                .current_dir(repo())
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            let ctx = format!("{m:?} on {name}: stderr {stderr}");
            prop_assert!(!stderr.contains("panicked"), "panic: {}", ctx);
            let code = out.status.code();
            prop_assert!(code == Some(0) || code == Some(2), "exit {:?}: {}", code, ctx);
            if code == Some(2) {
                let first = stderr.lines().next().unwrap_or("");
                prop_assert!(first.starts_with("error: "), "first line: {}", ctx);
                prop_assert!(first.contains(p), "file not named: {}", ctx);
                rejected.set(rejected.get() + 1);
            } else {
                prop_assert!(!must_reject, "non-finite value accepted: {}", ctx);
                accepted.set(accepted.get() + 1);
            }
            let _ = std::fs::remove_file(&path);
            Ok(())
        })
        .unwrap();
    eprintln!(
        "{} mutants: {} accepted, {} rejected",
        counter.get(),
        accepted.get(),
        rejected.get()
    );
    // Both outcomes occur (the mutations are neither all harmless nor all fatal).
    assert!(accepted.get() > 0 && rejected.get() > 0, "{} / {}", accepted.get(), rejected.get());
}
