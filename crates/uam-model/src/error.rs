//! The error of loading or validating a robot description.

use std::fmt;

/// A problem in a robot file: which file, which field, what is wrong and what is allowed.
///
/// Displays as `<file>: <field>: <problem> (allowed: <allowed>)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError {
    /// The file the problem is in (or `<string>` for text parsed from memory).
    pub file: String,
    /// The field, as a path into the file (`joints[1].link.mass_kg`).
    pub field: String,
    /// What is wrong.
    pub problem: String,
    /// What is allowed, when that can be said.
    pub allowed: Option<String>,
}

impl ModelError {
    /// A new error.
    pub fn new(
        file: impl Into<String>,
        field: impl Into<String>,
        problem: impl Into<String>,
        allowed: Option<&str>,
    ) -> Self {
        Self {
            file: file.into(),
            field: field.into(),
            problem: problem.into(),
            allowed: allowed.map(str::to_owned),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file, self.field, self.problem)?;
        if let Some(a) = &self.allowed {
            write!(f, " (allowed: {a})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// What a Rust type name in serde's `expected ...` means to someone writing the file.
pub fn kind_in_words(expected: &str) -> String {
    let e = expected.trim();
    let words = match e {
        "f64" | "f32" => "a number (e.g. 1.5)",
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number, 0 or more (e.g. 3)",
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number (e.g. -3)",
        "a boolean" | "bool" => "true or false",
        "a string" | "a borrowed string" | "a character" => "a string in quotes",
        "a sequence" => "an array [...]",
        "a map" => "a table",
        _ if e.starts_with("struct ") || e.starts_with("a table") => "a table",
        _ if e.starts_with("an array of length ") || e.starts_with("a tuple of size ") => {
            let n = e.rsplit(' ').next().unwrap_or("");
            return format!("an array of {n} numbers [...]");
        }
        _ => return e.to_string(),
    };
    words.to_string()
}

/// Rewrites serde's `invalid type: string "42"` as `wrong kind of value: got string "42"`, and
/// serde's names of what was found in words (`sequence`: an array, `map`: a table, `floating
/// point`: the number).
fn found_in_words(problem: &str) -> String {
    match problem.strip_prefix("invalid type: ") {
        Some(found) => {
            let found = match found {
                "sequence" => "an array".to_string(),
                "map" => "a table".to_string(),
                f => match f.strip_prefix("floating point ") {
                    Some(v) => format!("the number {}", v.trim_matches('"')),
                    None => f.to_string(),
                },
            };
            format!("wrong kind of value: got {found}")
        }
        None => problem.to_string(),
    }
}

/// Splits the first line of serde's message (`unknown field `x`, expected one of `a`, `b``) into
/// what is wrong and what is allowed, a Rust type in the allowed part said in words (`f64`: a
/// number), backticks turned into quotes. Used by every file's parse errors (robot, scenario,
/// sweep), so they read alike.
pub fn toml_message(msg: &str) -> (String, String) {
    let (problem, allowed) = split_expected_raw(msg);
    (found_in_words(&problem), kind_in_words(&allowed))
}

fn split_expected_raw(msg: &str) -> (String, String) {
    let first_line = msg.lines().next().unwrap_or("").to_string();
    match first_line.find(", expected ") {
        Some(i) => {
            let allowed = first_line[i + ", expected ".len()..].replace('`', "");
            (first_line[..i].replace('`', "\""), allowed)
        }
        None => match first_line.find("expected ") {
            Some(i) if i > 0 => (
                first_line.replace('`', "\""),
                first_line[i + "expected ".len()..].replace('`', ""),
            ),
            _ => (first_line.replace('`', "\""), String::new()),
        },
    }
}

/// Why a dynamics call could not produce a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicsError {
    /// The mass matrix is not positive definite (e.g. a non-finite configuration).
    NotPositiveDefinite,
    /// An external force names a body the robot does not have.
    LinkOutOfRange {
        /// The body index the force named.
        link: usize,
        /// The robot's number of bodies (valid indices are `0..n_bodies`).
        n_bodies: usize,
    },
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositiveDefinite => write!(f, "the mass matrix is not positive definite"),
            Self::LinkOutOfRange { link, n_bodies } => write!(
                f,
                "external force on link {link}, but the robot has bodies 0..={}",
                n_bodies.saturating_sub(1)
            ),
        }
    }
}

impl std::error::Error for DynamicsError {}

/// `Ok` if every external force names a body of a robot with `n_bodies` bodies.
pub(crate) fn check_links(
    ext: &[crate::rnea::ExternalForce],
    n_bodies: usize,
) -> Result<(), DynamicsError> {
    match ext.iter().find(|e| e.link >= n_bodies) {
        Some(e) => Err(DynamicsError::LinkOutOfRange { link: e.link, n_bodies }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::toml_message;

    #[test]
    fn what_was_found_is_said_in_words() {
        for (msg, problem, allowed) in [
            (
                "invalid type: sequence, expected f64",
                "wrong kind of value: got an array",
                "a number",
            ),
            ("invalid type: map, expected f64", "wrong kind of value: got a table", "a number"),
            (
                "invalid type: floating point `1.5`, expected u64",
                "wrong kind of value: got the number 1.5",
                "a whole number",
            ),
            (
                "invalid type: string \"x\", expected f64",
                "wrong kind of value: got string \"x\"",
                "a number",
            ),
        ] {
            let (p, a) = toml_message(msg);
            assert_eq!(p, problem, "{msg}");
            assert!(a.starts_with(allowed), "{msg}: {a}");
        }
    }
}
