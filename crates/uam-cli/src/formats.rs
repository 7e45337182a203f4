//! docs/FORMATS.md, generated from the code: the columns of `log.csv` (`uam_run::log::column_names`
//! with `LogRow`'s doc comments), the fields of `summary.json` (`Summary`), the columns of
//! `runs.csv` (`uam_sweep::table::ID_COLUMNS`, `METRIC_COLUMNS` with `RunMetrics`' and `RunPlan`'s
//! doc comments) and the keys of `sitl.json` (the writers' own key lists, described below).
//!
//! The test `docs_formats_md_is_current` fails when docs/FORMATS.md differs from what the code
//! says; `UAM_WRITE_DOCS=1 cargo test -p uam-cli --bin uam formats` rewrites it.

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn source(rel: &str) -> String {
    std::fs::read_to_string(repo().join(rel))
        .unwrap_or_else(|e| panic!("{rel}: {e} (the generator of docs/FORMATS.md reads it)"))
}

/// The `pub` fields of `struct name` in Rust source with their doc comments (joined, unescaped).
fn struct_fields(src: &str, name: &str) -> Vec<(String, String)> {
    let start = src
        .find(&format!("pub struct {name} {{"))
        .or_else(|| src.find(&format!("struct {name} {{")))
        .unwrap_or_else(|| panic!("struct {name} not found"));
    let mut out = Vec::new();
    let mut doc: Vec<String> = Vec::new();
    for line in src[start..].lines().skip(1) {
        let t = line.trim();
        if t == "}" {
            break;
        }
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim().to_string());
        } else if t.starts_with("#[") || t.is_empty() {
            continue;
        } else if let Some((field, _)) = t.trim_start_matches("pub ").split_once(':') {
            let text = doc
                .join(" ")
                .replace("\\[", "[")
                .replace("\\]", "]")
                .replace("[`", "`")
                .replace("`]", "`");
            out.push((field.trim().to_string(), text));
            doc.clear();
        }
    }
    out
}

/// Splits a doc text's last `[unit]` off: ("Simulated time", "s").
fn unit_of(doc: &str) -> (String, String) {
    let trimmed = doc.trim_end_matches('.');
    if let Some(i) = trimmed.rfind(" [")
        && let Some(j) = trimmed[i..].find(']')
    {
        let unit = &trimmed[i + 2..i + j];
        let rest = format!("{}{}", &trimmed[..i], &trimmed[i + j + 1..]);
        if !unit.contains('`') && (!unit.contains(' ') || unit.contains('/') || unit.contains('^'))
        {
            return (rest.trim().trim_end_matches(',').to_string(), unit.to_string());
        }
    }
    (doc.to_string(), String::new())
}

fn table(rows: &[(String, String, String)], head: [&str; 3]) -> String {
    let mut s = format!("| {} | {} | {} |\n|---|---|---|\n", head[0], head[1], head[2]);
    for (a, b, c) in rows {
        s += &format!(
            "| `{a}` | {} | {} |\n",
            if b.is_empty() { "-" } else { b },
            c.replace('|', "\\|")
        );
    }
    s
}

/// Description of `sitl.json`'s keys (the writers have no doc comments to read).
const SITL_KEYS: [(&str, &str, &str); 23] = [
    ("sim_time_s", "s", "Simulated time reached."),
    ("wall_time_s", "s", "Wall-clock time of the session."),
    ("max_lag_s", "s", "Largest lag of the vehicle's clock behind the wall clock."),
    (
        "slipped_s",
        "s",
        "Time the vehicle's clock gave up to stay real time (the sum of the slips).",
    ),
    ("slips", "", "How often the vehicle's clock slipped."),
    ("inner_loop", "", "`px4` or `dob`: the attitude loop the vehicle ran."),
    ("signed", "", "Whether the link was MAVLink 2 signed."),
    (
        "rx",
        "",
        "Received-frame counters of the decoder: `accepted`, `garbage_bytes`, `truncated`, `bad_crc`, `bad_flags`, `mavlink1`, `unparseable`, `unsigned`, `bad_signature`, `unknown_commands`, `dropped_frames`.",
    ),
    ("counters", "", "Counts of the messages and commands the vehicle handled, by name."),
    ("send_failures", "", "Messages the vehicle could not send."),
    ("events", "", "Mode changes, arming, landing and failsafes: a list of `{t_s, event}`."),
    ("steps", "", "Physics steps taken (`--px4`)."),
    ("lockstep_steps", "", "Steps taken in lockstep with PX4 (`--px4`)."),
    (
        "first_actuator_step",
        "",
        "The step of PX4's first actuator message, null if none (`--px4`).",
    ),
    (
        "lockstep_flag",
        "",
        "PX4's lockstep flag as PX4 sent it, null before the first message (`--px4`).",
    ),
    ("actuator_messages", "", "HIL_ACTUATOR_CONTROLS messages received (`--px4`)."),
    ("step_s", "s", "PX4's lockstep period (`--px4`)."),
    ("physics_substeps", "", "Physics steps per lockstep step (`--px4`)."),
    (
        "compute_mean_us",
        "us",
        "Mean wall-clock time of physics and sensors per lockstep step (`--px4`).",
    ),
    ("compute_max_us", "us", "Largest such time (`--px4`)."),
    ("wait_mean_us", "us", "Mean wait for PX4 per lockstep step (`--px4`)."),
    ("end", "", "Why the session ended (`--px4`)."),
    (
        "lockstep",
        "",
        "The lockstep's frame counters: `applied` (one per answered step), `stale` (for an earlier step, dropped), `replaced` (for this step, replaced by a newer one), `timeouts` (steps that went ahead on the held controls) (`--px4`).",
    ),
];

/// The keys the `uam sitl --mavlink` writer puts at the top level of its `json!` report.
fn sitl_mavlink_keys() -> Vec<String> {
    let src = source("crates/uam-cli/src/cmd_sitl.rs");
    let start = src.find("let report = serde_json::json!({").expect("cmd_sitl.rs: the report");
    let body = &src[start..];
    let end = body.find("\n    });").expect("end of the report");
    let mut depth = 0i32;
    let mut keys = Vec::new();
    for line in body[..end].lines().skip(1) {
        let t = line.trim();
        if depth == 0
            && let Some(rest) = t.strip_prefix('"')
            && let Some((k, _)) = rest.split_once("\":")
        {
            keys.push(k.to_string());
        }
        depth += t.matches('{').count() as i32 - t.matches('}').count() as i32;
    }
    keys
}

/// docs/FORMATS.md as the code defines it.
pub fn formats_md() -> String {
    let mut s = String::from(
        "# Output formats\n\n\
         <!-- Generated from the code by `UAM_WRITE_DOCS=1 cargo test -p uam-cli --bin uam formats`; \
         `cargo test` fails when this file is not current. Edit the doc comments, not this file. -->\n\n\
         Every file a command writes, its columns or fields, and their units. SI units and radians \
         (degrees only where a name ends in `_deg`); `_x`, `_y`, `_z` are axes of the world frame W \
         (ENU: x east, y north, z up). The penetration `delta` is how far Algorithm 1 pushes the \
         end-effector reference into the contact surface (docs/CONTROLLER.md); DOB is the \
         disturbance observer.\n\n",
    );
    // log.csv
    let log_src = source("crates/uam-run/src/log.rs");
    let docs = struct_fields(&log_src, "LogRow");
    let cols = uam_run::log::column_names();
    let mut rows = Vec::new();
    for c in &cols {
        let doc = docs
            .iter()
            .find(|(f, _)| f == c)
            .map(|(_, d)| d.clone())
            .unwrap_or_else(|| panic!("log.csv column {c} has no doc comment in LogRow"));
        let (text, unit) = unit_of(&doc);
        rows.push((c.clone(), unit, text));
    }
    s += &format!(
        "## `log.csv`\n\nWritten by `uam run`, `uam reproduce`, `uam compare` (each run's folder) and \
         `uam sitl`: one row per position-loop tick, {} columns in this order. Positions and forces \
         are the simulator's truth; references and estimates are what the controller computed at \
         that tick. Flags (`phase`, `in_contact`, ...) are 0 or 1 unless said otherwise.\n\n",
        cols.len()
    );
    s += &table(&rows, ["column", "unit", "meaning"]);
    // summary.json
    let sum_src = source("crates/uam-run/src/metrics.rs");
    let rows: Vec<_> = struct_fields(&sum_src, "Summary")
        .into_iter()
        .map(|(f, d)| {
            let (text, unit) = unit_of(&d);
            (f, unit, text)
        })
        .collect();
    s += "\n## `summary.json`\n\nWritten beside every `log.csv`: one object, the run's metrics \
          (angles in degrees). A field that does not apply to the run is `null`.\n\n";
    s += &table(&rows, ["field", "unit", "meaning"]);
    // runs.csv
    let plan_src = source("crates/uam-sweep/src/spec.rs");
    let plan = struct_fields(&plan_src, "RunPlan");
    let met_src = source("crates/uam-sweep/src/metrics.rs");
    let met = struct_fields(&met_src, "RunMetrics");
    let mut rows = Vec::new();
    for c in uam_sweep::table::ID_COLUMNS {
        let d = plan.iter().find(|(f, _)| f == c).map(|(_, d)| d.clone());
        rows.push((c.to_string(), String::new(), d.unwrap_or_else(|| panic!("RunPlan.{c}"))));
    }
    rows.push((
        "<grid axis name>".into(),
        String::new(),
        "One column per `[[grid]]` axis: the grid point's label on it.".into(),
    ));
    rows.push((
        "<parameter path>".into(),
        String::new(),
        "One column per `[[param]]`: the drawn value, in the unit its path names.".into(),
    ));
    let outcome = met.iter().find(|(f, _)| f == "outcome").map(|(_, d)| d.clone());
    rows.push(("outcome".into(), String::new(), outcome.expect("RunMetrics.outcome")));
    for c in uam_sweep::METRIC_COLUMNS {
        let d = met
            .iter()
            .find(|(f, _)| f == c)
            .map(|(_, d)| d.clone())
            .unwrap_or_else(|| panic!("runs.csv column {c} has no doc comment in RunMetrics"));
        let (mut text, unit) = unit_of(&d);
        if c == "success" || c == "feasible" {
            text += " 1 or 0.";
        }
        rows.push((c.to_string(), unit, text));
    }
    s += "\n## `runs.csv`\n\nWritten by `uam sweep` and `uam sweep merge`: one row per run, sorted \
          by `run_index`; an empty cell is a metric that does not apply (or a run that could not \
          start: its `outcome` says why).\n\n";
    s += &table(&rows, ["column", "unit", "meaning"]);
    // sitl.json
    let mut keys = sitl_mavlink_keys();
    let px4_src = source("crates/uam-cli/src/sitl_px4.rs");
    keys.extend(struct_fields(&px4_src, "StepStats").into_iter().map(|(f, _)| f));
    let mut rows = Vec::new();
    for k in &keys {
        if rows.iter().any(|(r, _, _): &(String, String, String)| r == k) {
            continue;
        }
        let (_, unit, text) = SITL_KEYS
            .iter()
            .find(|(n, _, _)| n == k)
            .unwrap_or_else(|| panic!("sitl.json key {k} is not described in formats.rs"));
        rows.push((k.clone(), unit.to_string(), text.to_string()));
    }
    for (n, _, _) in SITL_KEYS {
        assert!(
            keys.iter().any(|k| k == n),
            "formats.rs describes sitl.json key {n}, gone from the code"
        );
    }
    s += "\n## `sitl.json`\n\nWritten by `uam sitl` beside its `log.csv` and `summary.json`: the \
          link's counters and the session's timing. `uam sitl --mavlink` writes the keys without \
          `(--px4)`; `uam sitl --px4` the keys marked so and `sim_time_s`, `wall_time_s`, `rx`, \
          `send_failures`.\n\n";
    s += &table(&rows, ["key", "unit", "meaning"]);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn docs_formats_md_is_current() {
        let want = formats_md();
        let path = repo().join("docs/FORMATS.md");
        if std::env::var_os("UAM_WRITE_DOCS").is_some() {
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "docs/FORMATS.md is not what the code says; regenerate it with \
             `UAM_WRITE_DOCS=1 cargo test -p uam-cli --bin uam formats`"
        );
    }

    #[test]
    fn units_are_split_off_the_doc_text() {
        assert_eq!(unit_of("Simulated time [s]."), ("Simulated time".into(), "s".into()));
        assert_eq!(unit_of("Speed [m/s]"), ("Speed".into(), "m/s".into()));
        assert_eq!(unit_of("No unit."), ("No unit.".into(), String::new()));
    }
}
