//! Parameter paths on a `toml::Value` tree: `structure.mass_kg`, `robot.base.mass_kg`,
//! `robot.joints.1.link.mass_kg` (a number indexes an array), `sensors.mocap.latency_s`.
//!
//! A sweep sets a parameter by editing the parsed scenario (or robot) tree and deserializing the
//! result, so every field of every file is reachable without the runner knowing about sweeps. A path
//! that names nothing is an error that lists the nearest valid keys at the level where it failed.

use toml::Value;
use uam_run::error::FieldError;

/// How a sampled number acts on the value at a path (`mode = "set"`, the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Replace the value (the sample is the new value).
    #[default]
    Set,
    /// Multiply every number under the path by the sample (e.g. mass `+-20 %` as a factor in
    /// `[0.8, 1.2]`; on a table such as an inertia it scales every entry).
    Scale,
    /// Add the sample to every number under the path (e.g. a centre-of-mass offset in metres).
    Offset,
}

impl Mode {
    /// `set`, `scale` or `offset`.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Set => "set",
            Mode::Scale => "scale",
            Mode::Offset => "offset",
        }
    }
}

/// Splits a dotted path into its segments; empty segments are an error.
fn segments<'a>(path: &'a str, field: &str) -> Result<Vec<&'a str>, FieldError> {
    let segs: Vec<&str> = path.split('.').collect();
    if path.is_empty() || segs.iter().any(|s| s.is_empty()) {
        return Err(FieldError::new(
            field,
            format!("\"{path}\" is not a parameter path"),
            "dotted keys such as structure.mass_kg or robot.joints.1.link.mass_kg",
        ));
    }
    Ok(segs)
}

/// The keys (or indices) directly under a node, as full paths under `prefix`.
fn children(node: &Value, prefix: &str) -> Vec<String> {
    let join = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match node {
        Value::Table(t) => t.keys().map(|k| join(k)).collect(),
        Value::Array(a) => (0..a.len()).map(|i| join(&i.to_string())).collect(),
        _ => Vec::new(),
    }
}

/// Levenshtein distance (for "did you mean").
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Up to `n` of `candidates` nearest to `want` (by edit distance of the last segment, then name).
pub fn nearest(want: &str, candidates: &[String], n: usize) -> Vec<String> {
    let last = |s: &str| s.rsplit('.').next().unwrap_or(s).to_string();
    let w = last(want);
    let mut scored: Vec<(usize, &String)> =
        candidates.iter().map(|c| (edit_distance(&w, &last(c)), c)).collect();
    scored.sort();
    scored.into_iter().take(n).map(|(_, c)| c.clone()).collect()
}

/// The error for a path that stops at `done` (the valid prefix) under node `at`.
fn no_such(field: &str, path: &str, done: &str, at: &Value, extra: &[String]) -> FieldError {
    let mut cands = children(at, done);
    cands.extend(extra.iter().cloned());
    let allowed = if cands.is_empty() && !matches!(at, Value::Table(_) | Value::Array(_)) {
        format!("{done} is a value, not a table: use the path {done}")
    } else if cands.is_empty() {
        format!("{done} has no keys")
    } else {
        format!("nearest valid keys: {}", nearest(path, &cands, 5).join(", "))
    };
    FieldError::new(field, format!("\"{path}\" names no parameter"), allowed)
}

/// The node at `path`, or an error naming the nearest valid keys. `field` names the sweep-file
/// field the path came from (for the error). `extra` adds top-level names valid elsewhere (e.g.
/// `robot.*`) to the suggestions.
pub fn get<'a>(
    root: &'a Value,
    path: &str,
    field: &str,
    extra: &[String],
) -> Result<&'a Value, FieldError> {
    let segs = segments(path, field)?;
    let mut node = root;
    let mut done = String::new();
    for (i, s) in segs.iter().enumerate() {
        let next = match node {
            Value::Table(t) => t.get(*s),
            Value::Array(a) => s.parse::<usize>().ok().and_then(|k| a.get(k)),
            _ => None,
        };
        match next {
            Some(n) => node = n,
            None => {
                return Err(no_such(field, path, &done, node, if i == 0 { extra } else { &[] }));
            }
        }
        if !done.is_empty() {
            done.push('.');
        }
        done.push_str(s);
    }
    Ok(node)
}

/// The node at `path`, mutably; the path must exist (check it with [`get`] first).
pub fn get_mut<'a>(
    root: &'a mut Value,
    path: &str,
    field: &str,
) -> Result<&'a mut Value, FieldError> {
    let segs = segments(path, field)?;
    let mut node = root;
    for s in segs {
        let next = match node {
            Value::Table(t) => t.get_mut(s),
            Value::Array(a) => s.parse::<usize>().ok().and_then(move |k| a.get_mut(k)),
            _ => None,
        };
        node = next.ok_or_else(|| {
            FieldError::new(field, format!("\"{path}\" names no parameter"), "an existing key")
        })?;
    }
    Ok(node)
}

/// Copies the node at `path` from `defaults` into `root` where `root` lacks it, creating empty
/// tables on the way (only that node is copied, not its siblings), so that a sweep may set a
/// parameter that the file leaves at its default. Does nothing if `root` has the path already or
/// `defaults` lacks it.
pub fn fill_from_defaults(root: &mut Value, defaults: &Value, path: &str) {
    let segs: Vec<&str> = path.split('.').collect();
    let mut node = root;
    let mut def = defaults;
    for (i, s) in segs.iter().enumerate() {
        let Some(d) = (match def {
            Value::Table(t) => t.get(*s),
            Value::Array(a) => s.parse::<usize>().ok().and_then(|k| a.get(k)),
            _ => None,
        }) else {
            return;
        };
        def = d;
        let last = i + 1 == segs.len();
        node = match node {
            Value::Table(t) => t.entry(s.to_string()).or_insert_with(|| match d {
                Value::Table(_) if !last => Value::Table(toml::Table::new()),
                _ => d.clone(),
            }),
            Value::Array(a) => match s.parse::<usize>().ok().and_then(move |k| a.get_mut(k)) {
                Some(n) => n,
                None => return,
            },
            _ => return,
        };
    }
}

fn numeric_leaves(v: &mut Value, f: &dyn Fn(f64) -> f64) -> Result<usize, String> {
    match v {
        Value::Float(x) => {
            *x = f(*x);
            Ok(1)
        }
        Value::Integer(_) => {
            Err("is an integer: sweep it with kind = \"list\" and mode = \"set\"".into())
        }
        Value::Table(t) => t.iter_mut().map(|(_, x)| numeric_leaves(x, f)).sum(),
        Value::Array(a) => a.iter_mut().map(|x| numeric_leaves(x, f)).sum(),
        _ => Err("holds a non-number".into()),
    }
}

/// Applies `value` at `path` with `mode`. `Set` replaces the node (a number replacing an integer
/// must be whole); `Scale`/`Offset` need a number and act on every number under the node.
pub fn apply(
    root: &mut Value,
    path: &str,
    mode: Mode,
    value: &Value,
    field: &str,
) -> Result<(), FieldError> {
    let node = get_mut(root, path, field)?;
    let bad = |why: String| FieldError::new(field, format!("{path} {why}"), "see the sweep docs");
    match mode {
        Mode::Set => {
            let new = match (&*node, value) {
                (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
                (Value::Integer(_), Value::Float(x)) => {
                    if x.fract() != 0.0 {
                        return Err(bad(format!("is an integer, cannot set it to {x}")));
                    }
                    Value::Integer(*x as i64)
                }
                (old, new) if std::mem::discriminant(old) != std::mem::discriminant(new) => {
                    return Err(bad(format!(
                        "is a {}, cannot set it to a {}",
                        old.type_str(),
                        new.type_str()
                    )));
                }
                _ => value.clone(),
            };
            *node = new;
        }
        Mode::Scale | Mode::Offset => {
            let x = match value {
                Value::Float(x) => *x,
                Value::Integer(i) => *i as f64,
                other => {
                    return Err(bad(format!(
                        "mode {} needs numbers, got a {}",
                        mode.as_str(),
                        other.type_str()
                    )));
                }
            };
            let scale = mode == Mode::Scale;
            let n = numeric_leaves(node, &|v| if scale { v * x } else { v + x }).map_err(bad)?;
            if n == 0 {
                return Err(bad("holds no number".into()));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> Value {
        toml::from_str(
            "seed = 1\n[structure]\nkind = \"cart\"\nmass_kg = 42.0\nposition_m = [0.4, 0.0]\n\
             [inertia]\nxx = 0.03\nyy = 0.03\nzz = 0.05\n[[joints]]\nmass = 0.1\n[[joints]]\nmass = 0.2\n",
        )
        .unwrap()
    }

    #[test]
    fn get_follows_tables_and_array_indices() {
        let t = tree();
        assert_eq!(get(&t, "structure.mass_kg", "p", &[]).unwrap().as_float(), Some(42.0));
        assert_eq!(get(&t, "joints.1.mass", "p", &[]).unwrap().as_float(), Some(0.2));
        assert_eq!(get(&t, "structure.position_m.0", "p", &[]).unwrap().as_float(), Some(0.4));
    }

    #[test]
    fn unknown_path_lists_nearest_keys() {
        let t = tree();
        let e = get(&t, "structure.mass_kgg", "param[0].path", &[]).unwrap_err();
        assert_eq!(e.field, "param[0].path");
        assert!(e.problem.contains("names no parameter"), "{e}");
        assert!(e.allowed.starts_with("nearest valid keys: structure.mass_kg"), "{e}");
        let e = get(&t, "joints.7.mass", "p", &[]).unwrap_err();
        assert!(e.allowed.contains("joints.0") && e.allowed.contains("joints.1"), "{e}");
        let e = get(&t, "robt.base", "p", &["robot.base".to_string()]).unwrap_err();
        assert!(e.allowed.contains("robot.base"), "{e}");
        assert!(get(&t, "structure..mass_kg", "p", &[]).is_err());
    }

    #[test]
    fn scale_acts_on_every_number_of_a_table() {
        let mut t = tree();
        apply(&mut t, "inertia", Mode::Scale, &Value::Float(2.0), "p").unwrap();
        let i = get(&t, "inertia", "p", &[]).unwrap();
        assert_eq!(i["xx"].as_float(), Some(0.06));
        assert_eq!(i["zz"].as_float(), Some(0.1));
        apply(&mut t, "structure.position_m.1", Mode::Offset, &Value::Float(0.25), "p").unwrap();
        assert_eq!(get(&t, "structure.position_m.1", "p", &[]).unwrap().as_float(), Some(0.25));
    }

    #[test]
    fn set_keeps_types_and_refuses_mismatches() {
        let mut t = tree();
        apply(&mut t, "structure.mass_kg", Mode::Set, &Value::Integer(30), "p").unwrap();
        assert_eq!(get(&t, "structure.mass_kg", "p", &[]).unwrap().as_float(), Some(30.0));
        apply(&mut t, "seed", Mode::Set, &Value::Float(4.0), "p").unwrap();
        assert_eq!(get(&t, "seed", "p", &[]).unwrap().as_integer(), Some(4));
        assert!(apply(&mut t, "seed", Mode::Set, &Value::Float(4.5), "p").is_err());
        assert!(apply(&mut t, "structure.kind", Mode::Set, &Value::Float(1.0), "p").is_err());
        assert!(apply(&mut t, "seed", Mode::Scale, &Value::Float(2.0), "p").is_err());
    }

    #[test]
    fn defaults_fill_missing_parameters_only() {
        let mut t: Value = toml::from_str("[sensors]\nnoise = true\n").unwrap();
        let d: Value = toml::from_str(
            "[sensors]\nnoise = false\n[sensors.mocap]\nlatency_s = 0.01\nrate_hz = 100.0\n",
        )
        .unwrap();
        fill_from_defaults(&mut t, &d, "sensors.mocap.latency_s");
        fill_from_defaults(&mut t, &d, "sensors.noise");
        fill_from_defaults(&mut t, &d, "sensors.nothing");
        assert_eq!(get(&t, "sensors.mocap.latency_s", "p", &[]).unwrap().as_float(), Some(0.01));
        assert_eq!(get(&t, "sensors.noise", "p", &[]).unwrap().as_bool(), Some(true));
        assert!(get(&t, "sensors.nothing", "p", &[]).is_err());
        // Only the named node is copied, not its siblings.
        assert!(get(&t, "sensors.mocap.rate_hz", "p", &[]).is_err());
    }

    #[test]
    fn edit_distance_is_levenshtein() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("mass_kg", "mass_kg"), 0);
    }
}
