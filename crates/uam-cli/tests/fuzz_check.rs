//! A bounded fuzz of the file readers (bad input: an error, never a panic): the shipped
//! scenario, robot and sweep files, mutated (a value's type changed, a non-finite or huge number, a key deleted,
//! duplicated or misspelled, the file truncated, garbage bytes inserted), each given to
//! `uam check`. Every mutant either checks ok (exit 0) or is rejected with exit 2 and a first
//! stderr line `error: <the file>: ...`; never a signal or a panic; a mutant with a non-finite
//! number as a value is always rejected. A fixed number of cases (`CASES`) keeps it to seconds.
//!
//! Beyond `check`: the URDF reader gets its own mutants (attribute values, elements deleted or
//! duplicated, truncation, garbage) through `uam check` and `uam dynamics`; paths to missing files
//! and to folders, given directly or from inside a file, are rejected the same way; and a sample of
//! the scenario and robot mutants that `check` accepted is run with `uam run` (shortened with
//! `--duration-s`), which must end with exit 0 or 1 (a run that ended early), never a panic, a
//! signal or exit 2 (what `check` accepts, `run` accepts); likewise the first run of a few accepted
//! sweep mutants (`uam sweep --shard 1/100000`).

mod common;
use common::{repo, scratch};

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed, TestRunner};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Mutants per run (each one `uam check` process).
const CASES: u32 = 1024;
/// The mutation generator's seed (both tests).
const FUZZ_SEED: u64 = 0x7541_4D5F_4655_5A5A;

/// Accepted scenario or robot mutants that are also run (each one `uam run` process).
const RUNS: usize = 24;

/// Simulated seconds of each such run (`uam run --duration-s`): through the approach and the first
/// contact of the carts (about 1 s in), the mutated value having had time to act.
const RUN_DURATION_S: &str = "1.5";

/// Accepted sweep mutants whose first run is run (each one `uam sweep --shard 1/100000`).
const SWEEP_RUNS: usize = 6;

/// URDF mutants (each one `uam check` and one `uam dynamics` process).
const URDF_CASES: u32 = 256;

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

/// The first `per_mille` thousandths of the text's bytes.
fn truncate(text: &str, per_mille: u16) -> Vec<u8> {
    let b = text.as_bytes();
    b[..b.len() * per_mille as usize / 1000].to_vec()
}

/// The text's bytes with `g` inserted at `per_mille` thousandths of the way in.
fn garbage(text: &str, per_mille: u16, g: &[u8]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    let at = b.len() * per_mille as usize / 1000;
    b.splice(at..at, g.iter().copied());
    b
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
        Mutation::Truncate(f) => (truncate(text, *f), false),
        Mutation::Garbage(f, g) => (garbage(text, *f, g), false),
    }
}

#[test]
fn mutated_files_are_accepted_or_rejected_cleanly() {
    let files = corpus();
    let dir = scratch("fuzz");
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        // A fixed seed: the same mutants on every run (a failure reproduces; none comes by chance).
        rng_seed: RngSeed::Fixed(FUZZ_SEED),
        ..Config::default()
    });
    let counter = std::cell::Cell::new(0usize);
    let (accepted, rejected) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    let to_run = std::cell::RefCell::new(Vec::<(PathBuf, bool, String)>::new());
    let sweeps = std::cell::RefCell::new(Vec::<(PathBuf, String)>::new());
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
                let kind = kind_of(text);
                let is_scenario = kind == "scenario";
                if kind == "sweep" && sweeps.borrow().len() < SWEEP_RUNS {
                    sweeps.borrow_mut().push((path.clone(), format!("{m:?} on {name}")));
                    return Ok(());
                }
                let kept = to_run.borrow().len() < RUNS && kind != "sweep";
                if kept && matches!(m, Mutation::Value(..) | Mutation::Delete(_)) {
                    to_run.borrow_mut().push((
                        path.clone(),
                        is_scenario,
                        format!("{m:?} on {name}"),
                    ));
                    return Ok(());
                }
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
    run_accepted(&dir, &to_run.into_inner());
    run_accepted_sweeps(&dir, &sweeps.into_inner());
}

/// Runs the first run of each accepted sweep mutant (`uam sweep --shard 1/100000`): exit 0 or 1,
/// never a panic, a signal or exit 2.
fn run_accepted_sweeps(dir: &Path, mutants: &[(PathBuf, String)]) {
    for (k, (path, what)) in mutants.iter().enumerate() {
        let out = Command::new(env!("CARGO_BIN_EXE_uam"))
            .args(["sweep", path.to_str().unwrap(), "--shard", "1/100000", "--jobs", "1", "--out"])
            .arg(dir.join(format!("sweep{k}")))
            .current_dir(repo())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "uam sweep panicked on {what}: {stderr}");
        let code = out.status.code();
        assert!(code == Some(0) || code == Some(1), "uam sweep exit {code:?} on {what}: {stderr}");
    }
    eprintln!("{} accepted sweep mutants run (first run each)", mutants.len());
}

/// What a corpus file (unmutated) is: "sweep" (a `scenario =` reference), "robot" (a `[base]`
/// table) or "scenario".
fn kind_of(text: &str) -> &'static str {
    let starts = |p: &str| text.lines().any(|l| l.trim_start().starts_with(p));
    if starts("scenario =") {
        "sweep"
    } else if starts("[base]") {
        "robot"
    } else {
        "scenario"
    }
}

/// Runs accepted mutants with `uam run`: a scenario mutant as it is, a robot mutant under the
/// 42 kg cart's scenario. Exit 0 (completed) or 1 (ended early, with `error:` first), never a
/// panic, a signal or the bad-input exit 2.
fn run_accepted(dir: &Path, mutants: &[(PathBuf, bool, String)]) {
    assert!(mutants.len() >= RUNS / 2, "only {} accepted mutants to run", mutants.len());
    let (mut completed, mut ended_early) = (0, 0);
    for (k, (path, is_scenario, what)) in mutants.iter().enumerate() {
        let scenario = if *is_scenario {
            path.clone()
        } else {
            let robot = repo().join("robots/s500-2dof.toml");
            let text = common::scenario_text("cart-42kg").replace(
                &format!("{:?}", robot.display().to_string()),
                &format!("{:?}", path.display().to_string()),
            );
            let s = dir.join(format!("run{k}-cart-42kg.toml"));
            std::fs::write(&s, text).unwrap();
            // A robot file can be valid yet unable to fly this scenario (a servo too weak to hold
            // its joint): `check` on the scenario says so, and only what it accepts is run.
            let c = Command::new(env!("CARGO_BIN_EXE_uam"))
                .args(["check", s.to_str().unwrap()])
                .current_dir(repo())
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&c.stderr);
            assert!(!stderr.contains("panicked"), "uam check panicked on {what}: {stderr}");
            match c.status.code() {
                Some(0) => {}
                Some(2) => {
                    assert!(stderr.starts_with("error: "), "{what}: {stderr}");
                    continue;
                }
                code => panic!("uam check exit {code:?} on {what}: {stderr}"),
            }
            s
        };
        let out_dir = dir.join(format!("run{k}"));
        let out = Command::new(env!("CARGO_BIN_EXE_uam"))
            .args(["run", scenario.to_str().unwrap(), "--duration-s", RUN_DURATION_S, "--out"])
            .arg(&out_dir)
            .current_dir(repo())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "uam run panicked on {what}: {stderr}");
        match out.status.code() {
            Some(0) => completed += 1,
            Some(1) => {
                assert!(
                    stderr.lines().next().unwrap_or("").starts_with("error: "),
                    "{what}: {stderr}"
                );
                ended_early += 1;
            }
            c => panic!("uam run exit {c:?} on a mutant check accepted ({what}): {stderr}"),
        }
        assert!(out_dir.join("summary.json").is_file() || out.status.code() == Some(1), "{what}");
    }
    eprintln!(
        "{} accepted mutants run: {completed} completed, {ended_early} ended early",
        mutants.len()
    );
}

/// Mutations of a URDF's text: an attribute's value replaced, an element line deleted or
/// duplicated, the file truncated, garbage inserted.
#[derive(Debug, Clone)]
enum UrdfMutation {
    /// Replace the k-th attribute value (`name="..."`) with this text.
    Attr(usize, &'static str),
    /// Delete the k-th line holding an element.
    Delete(usize),
    /// Duplicate the k-th line holding an element.
    Duplicate(usize),
    /// Keep only the first fraction (per mille) of the bytes.
    Truncate(u16),
    /// Insert bytes at a fraction (per mille) of the file.
    Garbage(u16, Vec<u8>),
}

/// Attribute values: non-finite, huge, negative, empty, text, too few or too many numbers.
const ATTR_VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e309",
    "1e308",
    "-1",
    "0",
    "",
    "abc",
    "1 2",
    "1 2 3 4",
    "0 0 0",
    "1e-320",
    "-0.5 0.2 nan",
    "continuous",
    "fixed",
    "prismatic",
    "base",
];

fn attr_non_finite(v: &str) -> bool {
    ["nan", "inf", "-inf", "1e309", "-0.5 0.2 nan"].contains(&v)
}

/// Byte ranges of the attribute values (between the quotes) of the text.
fn attr_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    // From the `<robot` element on (not the XML declaration's `version="1.0"`).
    let mut i = text.find("<robot").unwrap_or(0);
    while i + 1 < b.len() {
        if b[i] == b'=' && b[i + 1] == b'"' {
            let start = i + 2;
            if let Some(len) = text[start..].find('"') {
                out.push((start, start + len));
                i = start + len + 1;
                continue;
            }
        }
        i += 1;
    }
    out
}

fn urdf_mutation() -> impl Strategy<Value = UrdfMutation> {
    prop_oneof![
        5 => (any::<usize>(), prop::sample::select(ATTR_VALUES)).prop_map(|(k, v)| UrdfMutation::Attr(k, v)),
        1 => any::<usize>().prop_map(UrdfMutation::Delete),
        1 => any::<usize>().prop_map(UrdfMutation::Duplicate),
        1 => (0u16..1000).prop_map(UrdfMutation::Truncate),
        1 => (0u16..1000, prop::collection::vec(any::<u8>(), 1..12))
            .prop_map(|(at, b)| UrdfMutation::Garbage(at, b)),
    ]
}

/// Applies a URDF mutation; returns the bytes and whether a numeric attribute became non-finite.
fn apply_urdf(text: &str, m: &UrdfMutation) -> (Vec<u8>, bool) {
    let element_lines = || -> Vec<usize> {
        text.lines()
            .enumerate()
            .filter(|(_, l)| l.trim_start().starts_with('<') && !l.trim_start().starts_with("<!--"))
            .map(|(i, _)| i)
            .collect()
    };
    match m {
        UrdfMutation::Attr(k, v) => {
            let spans = attr_spans(text);
            let (a, b) = spans[k % spans.len()];
            // Only a number-valued attribute made non-finite must be rejected (a name may be "nan").
            let was_number = text[a..b].split_whitespace().all(|w| w.parse::<f64>().is_ok())
                && !text[a..b].trim().is_empty();
            let out = format!("{}{v}{}", &text[..a], &text[b..]);
            (out.into_bytes(), was_number && attr_non_finite(v))
        }
        UrdfMutation::Delete(k) | UrdfMutation::Duplicate(k) => {
            let idx = element_lines();
            let i = idx[k % idx.len()];
            let mut ls: Vec<String> = text.lines().map(str::to_string).collect();
            if matches!(m, UrdfMutation::Delete(_)) {
                ls.remove(i);
            } else {
                ls.insert(i, ls[i].clone());
            }
            ((ls.join("\n") + "\n").into_bytes(), false)
        }
        UrdfMutation::Truncate(f) => (truncate(text, *f), false),
        UrdfMutation::Garbage(f, g) => (garbage(text, *f, g), false),
    }
}

/// Every URDF mutant is accepted or rejected cleanly by `uam check` and by `uam dynamics`, never
/// a panic or a signal; a numeric attribute made non-finite is always rejected; what `dynamics`
/// reads, `check` accepts.
#[test]
fn mutated_urdf_files_are_accepted_or_rejected_cleanly() {
    let text = std::fs::read_to_string(repo().join("robots/test-3dof-skewed.urdf")).unwrap();
    let dir = scratch("fuzz-urdf");
    let mut runner = TestRunner::new(Config {
        cases: URDF_CASES,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        // A fixed seed: the same mutants on every run (a failure reproduces; none comes by chance).
        rng_seed: RngSeed::Fixed(FUZZ_SEED),
        ..Config::default()
    });
    let counter = std::cell::Cell::new(0usize);
    let (accepted, rejected) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    runner
        .run(&urdf_mutation(), |m| {
            let (bytes, must_reject) = apply_urdf(&text, &m);
            let n = counter.get();
            counter.set(n + 1);
            let path = dir.join(format!("m{n}-test-3dof-skewed.urdf"));
            std::fs::write(&path, &bytes).unwrap();
            let p = path.to_str().unwrap();
            let mut codes = Vec::new();
            // The zero state of the 3-joint robot (q: position, quaternion x y z w, joints).
            let (q, v) = ("0,0,1,0,0,0,1,0.1,-0.2,0.3", "0.1,0,0,0,0,0.2,0,0,0");
            for args in [vec!["check", p], vec!["dynamics", p, "--q", q, "--v", v]] {
                let out = Command::new(env!("CARGO_BIN_EXE_uam"))
                    .args(&args)
                    .current_dir(repo())
                    .output()
                    .unwrap();
                let stderr = String::from_utf8_lossy(&out.stderr);
                let ctx = format!("uam {} on {m:?}: stderr {stderr}", args[0]);
                prop_assert!(!stderr.contains("panicked"), "panic: {}", ctx);
                let code = out.status.code();
                prop_assert!(code == Some(0) || code == Some(2), "exit {:?}: {}", code, ctx);
                if code == Some(2) {
                    let first = stderr.lines().next().unwrap_or("");
                    prop_assert!(first.starts_with("error: "), "first line: {}", ctx);
                    prop_assert!(first.contains(p), "file not named: {}", ctx);
                } else {
                    prop_assert!(!must_reject, "non-finite attribute accepted: {}", ctx);
                }
                codes.push(code);
            }
            // What `dynamics` reads, `check` accepted (a joint deleted may still make the state the
            // wrong size for `dynamics`, not the other way round).
            prop_assert!(
                codes[1] != Some(0) || codes[0] == Some(0),
                "check rejects what dynamics reads: {:?}",
                m
            );
            if codes[0] == Some(0) {
                accepted.set(accepted.get() + 1);
            } else {
                rejected.set(rejected.get() + 1);
            }
            let _ = std::fs::remove_file(&path);
            Ok(())
        })
        .unwrap();
    eprintln!(
        "{} URDF mutants: {} accepted, {} rejected",
        counter.get(),
        accepted.get(),
        rejected.get()
    );
    assert!(accepted.get() > 0 && rejected.get() > 0, "{} / {}", accepted.get(), rejected.get());
}

/// Paths to missing files and to folders, given on the command line or named inside a file, are
/// rejected with exit 2 and a first line `error: <the path>`; never a panic.
#[test]
fn missing_files_and_folders_are_rejected_by_name() {
    let dir = scratch("fuzz-paths");
    let missing = dir.join("no-such-file.toml");
    let folder = repo().join("scenarios");
    let mut cases: Vec<(Vec<String>, String)> = Vec::new();
    for p in [&missing, &folder, &dir.join("no-such.urdf")] {
        let s = p.display().to_string();
        for cmd in ["check", "run"] {
            cases.push((vec![cmd.into(), s.clone()], s.clone()));
        }
        let (q, v) = ("0,0,1,0,0,0,1,0,0", "0,0,0,0,0,0,0,0");
        cases.push((
            ["dynamics", s.as_str(), "--q", q, "--v", v].map(String::from).to_vec(),
            s.clone(),
        ));
    }
    // A scenario whose robot is missing or a folder; a sweep whose scenario is missing or a folder.
    let robot = repo().join("robots/s500-2dof.toml");
    let robot_q = format!("{:?}", robot.display().to_string());
    for (k, target) in [missing.clone(), folder.clone()].iter().enumerate() {
        let t = format!("{:?}", target.display().to_string());
        let scen = dir.join(format!("scenario-robot{k}.toml"));
        std::fs::write(&scen, common::scenario_text("cart-42kg").replace(&robot_q, &t)).unwrap();
        for cmd in ["check", "run"] {
            cases.push((vec![cmd.into(), scen.display().to_string()], scen.display().to_string()));
        }
        let sweep = dir.join(format!("sweep-scenario{k}.toml"));
        std::fs::write(
            &sweep,
            format!(
                "name = \"paths\"\nscenario = {t}\nseed = 1\ncontrollers = [\"dob\"]\n\
                 [[grid]]\nname = \"m\"\npath = \"structure.mass_kg\"\nvalues = [30.0, 40.0]\n"
            ),
        )
        .unwrap();
        for cmd in ["check", "sweep"] {
            cases
                .push((vec![cmd.into(), sweep.display().to_string()], sweep.display().to_string()));
        }
    }
    for (args, named) in &cases {
        let mut full = args.clone();
        if args[0] == "run" || args[0] == "sweep" {
            full.extend(["--out".into(), dir.join("out").display().to_string()]);
        }
        let out = Command::new(env!("CARGO_BIN_EXE_uam"))
            .args(&full)
            .current_dir(repo())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{full:?}: {stderr}");
        assert_eq!(out.status.code(), Some(2), "{full:?}: {stderr}");
        let first = stderr.lines().next().unwrap_or("");
        assert!(
            first.starts_with("error: ") && first.contains(named.as_str()),
            "{full:?}: {stderr}"
        );
    }
}
