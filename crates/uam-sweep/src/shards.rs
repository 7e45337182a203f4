//! Which sweep a shard ran, and the checks before shards are merged (docs/CLUSTER.md).
//!
//! Every output folder's `sweep.json` ([`SweepMeta`]) records the `uam` version that wrote it, its
//! shard `K/N`, and the SHA-256 of the files the runs were set up from: the sweep file, its
//! scenario and the scenario's robot ([`InputHash`]; the same hex digest `sha256sum` prints).
//! [`merge_shards`] joins shard folders only if they are all of one sweep (same hashes, same
//! version, same split `N`), each shard is present once, and each holds exactly its own runs; it
//! names every folder that breaks one of these rules, and which shards are missing.

use super::{RunsTable, Shard, SweepMeta, SweepSpec};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The version of `uam` recorded in every output folder.
pub const UAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The hash of one file a sweep's runs depend on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputHash {
    /// What the file is: `sweep`, `scenario`, `robot` or `controller-file <variant>`.
    pub role: String,
    /// Its path as the shard saw it (not compared: shards may run from different folders).
    pub path: String,
    /// SHA-256 of its bytes, lowercase hex.
    pub sha256: String,
}

/// SHA-256 of `bytes`, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The hashes of the sweep file, its scenario and the scenario's robot (TOML or URDF), read now.
pub fn input_hashes(spec: &SweepSpec) -> Result<Vec<InputHash>, String> {
    let scenario =
        uam_run::Scenario::from_file(&spec.space.scenario_path).map_err(|e| e.to_string())?;
    // Controller-gains files (the scenario's and `--controller-file`'s): shards run with other
    // gains are not one sweep.
    let mut files: Vec<(String, &std::path::Path)> = vec![
        ("sweep".into(), spec.file.as_path()),
        ("scenario".into(), spec.space.scenario_path.as_path()),
        ("robot".into(), scenario.robot_path.as_path()),
    ];
    for f in scenario.controller_files.iter().chain(&spec.space.controller_files) {
        files.push((format!("controller-file {}", f.controller), f.path.as_path()));
    }
    files
        .into_iter()
        .map(|(role, p)| {
            let bytes =
                std::fs::read(p).map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
            Ok(InputHash { role, path: p.display().to_string(), sha256: sha256_hex(&bytes) })
        })
        .collect()
}

/// One shard's output folder, read.
#[derive(Debug, Clone)]
pub struct ShardDir {
    /// The folder (for messages).
    pub dir: PathBuf,
    /// Its `sweep.json`.
    pub meta: SweepMeta,
    /// Its `runs.csv`.
    pub table: RunsTable,
}

/// How the sweeps of `a` and `b` differ, one phrase per difference (empty: the same sweep).
fn differences(a: &SweepMeta, b: &SweepMeta) -> Vec<String> {
    let mut d = Vec::new();
    for h in &a.inputs {
        match b.inputs.iter().find(|x| x.role == h.role) {
            Some(x) if x.sha256 != h.sha256 => d.push(format!(
                "its {} file {} has SHA-256 {}, not {} ({})",
                h.role,
                h.path,
                short(&h.sha256),
                short(&x.sha256),
                x.path
            )),
            Some(_) => {}
            None => d.push(format!("it records a {} file, the other does not", h.role)),
        }
    }
    let mut field = |name: &str, x: String, y: String| {
        if x != y {
            d.push(format!("its {name} is {x}, not {y}"));
        }
    };
    field("name", a.name.clone(), b.name.clone());
    field("seed", a.seed.to_string(), b.seed.to_string());
    field("run count", a.total_runs.to_string(), b.total_runs.to_string());
    field("grid axes", format!("{:?}", a.grid_axes), format!("{:?}", b.grid_axes));
    field("controllers", format!("{:?}", a.controllers), format!("{:?}", b.controllers));
    field("plot", format!("{:?}", a.plot), format!("{:?}", b.plot));
    d
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// A list of at most 20 items, then how many more.
fn list(items: &[String]) -> String {
    let mut s = items.iter().take(20).cloned().collect::<Vec<_>>().join(", ");
    if items.len() > 20 {
        s += &format!(" and {} more", items.len() - 20);
    }
    s
}

/// Checks that `parts` are the shards `1/N..N/N` of one sweep, each once and each complete, and
/// joins them into the table the unsharded sweep writes (and its meta, shard `1/1`). The error
/// names every offending folder (one problem a line): shards of different sweeps (a file's hash,
/// the name, seed, runs, grid, controllers or plot differ), of another `uam` version, of another
/// split `N`, shards given twice, shards missing, and shards whose `runs.csv` is not exactly their
/// runs.
pub fn merge_shards(parts: &[ShardDir]) -> Result<(SweepMeta, RunsTable), String> {
    let Some(first) = parts.first() else { return Err("no shards to merge".into()) };
    let dir = |p: &ShardDir| p.dir.display().to_string();
    let mut errs: Vec<String> = Vec::new();
    let mut shards: Vec<Option<Shard>> = Vec::new();
    for p in parts {
        let m = &p.meta;
        if m.uam_version.is_empty() || m.inputs.is_empty() {
            errs.push(format!(
                "{}: written by a uam that did not record the sweep's hashes and version: rerun \
                 this shard with uam {UAM_VERSION}",
                dir(p)
            ));
        }
        match Shard::parse(&m.shard) {
            Ok(s) => shards.push(Some(s)),
            Err(_) => {
                errs.push(format!(
                    "{}: sweep.json: shard \"{}\" is not K/N (allowed: 1 <= K <= N)",
                    dir(p),
                    m.shard
                ));
                shards.push(None);
            }
        }
    }
    if !errs.is_empty() {
        return Err(errs.join("\n"));
    }
    let n = shards[0].map_or(1, |s| s.n);
    for (p, s) in parts.iter().zip(&shards).skip(1) {
        if p.meta.uam_version != first.meta.uam_version {
            errs.push(format!(
                "{}: written by uam {}, but {} by uam {}: run all shards with one version",
                dir(p),
                p.meta.uam_version,
                dir(first),
                first.meta.uam_version
            ));
        }
        let diff = differences(&p.meta, &first.meta);
        if !diff.is_empty() {
            errs.push(format!(
                "{}: not a shard of the sweep in {}: {}",
                dir(p),
                dir(first),
                diff.join("; ")
            ));
        }
        if let Some(s) = s
            && s.n != n
        {
            errs.push(format!(
                "{}: shard {s}, but {} is shard {}: shards of different splits do not merge",
                dir(p),
                dir(first),
                first.meta.shard
            ));
        }
    }
    if !errs.is_empty() {
        return Err(errs.join("\n"));
    }
    // One sweep, one split: every shard once, each complete.
    let total = first.meta.total_runs;
    let mut by_k: BTreeMap<u64, Vec<&ShardDir>> = BTreeMap::new();
    for (p, s) in parts.iter().zip(&shards) {
        let s = s.unwrap_or(Shard::ALL);
        by_k.entry(s.k).or_default().push(p);
        let want = s.indices(total);
        let rows = &p.table.rows;
        let foreign = rows
            .iter()
            .filter_map(|r| r.first().and_then(|x| x.parse::<u64>().ok()))
            .find(|&i| i >= total || !s.contains(i));
        if let Some(i) = foreign {
            errs.push(format!(
                "{}: runs.csv holds run {i}, which is not one of shard {s}'s runs",
                dir(p)
            ));
        } else if rows.len() != want.len() {
            errs.push(format!(
                "{}: runs.csv holds {} rows, shard {s} has {} runs (interrupted?): rerun it alone \
                 with --shard {s}",
                dir(p),
                rows.len(),
                want.len()
            ));
        }
    }
    for (k, ps) in &by_k {
        if ps.len() > 1 {
            let dirs: Vec<String> = ps.iter().map(|p| dir(p)).collect();
            errs.push(format!("shard {k}/{n} is given {} times: {}", ps.len(), dirs.join(", ")));
        }
    }
    let missing: Vec<String> =
        (1..=n).filter(|k| !by_k.contains_key(k)).map(|k| format!("{k}/{n}")).collect();
    if !missing.is_empty() {
        errs.push(format!(
            "missing shard{} {} of the sweep `{}`: run each with --shard K/{n} (or UAM_SHARD=K/{n})",
            if missing.len() > 1 { "s" } else { "" },
            list(&missing),
            first.meta.name
        ));
    }
    if !errs.is_empty() {
        return Err(errs.join("\n"));
    }
    let tables: Vec<RunsTable> = parts.iter().map(|p| p.table.clone()).collect();
    let merged = RunsTable::merge(&tables, Some(total))?;
    Ok((SweepMeta { shard: Shard::ALL.to_string(), ..first.meta.clone() }, merged))
}

/// Reads a shard folder's `sweep.json` and `runs.csv`.
pub fn read_shard_dir(dir: &Path) -> Result<ShardDir, String> {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        format!(
            "{}: (file): cannot read: {e} (allowed: the output folder of `uam sweep`)",
            p.display()
        )
    })?;
    let meta: SweepMeta =
        serde_json::from_str(&text).map_err(|e| format!("{}: (file): {e}", p.display()))?;
    let table = RunsTable::read_csv(&dir.join("runs.csv"))?;
    Ok(ShardDir { dir: dir.to_path_buf(), meta, table })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(shard: &str) -> SweepMeta {
        SweepMeta {
            name: "s".into(),
            sweep_file: "s.toml".into(),
            seed: 3,
            total_runs: 10,
            shard: shard.into(),
            grid_axes: vec!["g".into()],
            controllers: vec!["pd".into(), "dob".into()],
            plot: None,
            uam_version: UAM_VERSION.into(),
            inputs: ["sweep", "scenario", "robot"]
                .iter()
                .map(|r| InputHash {
                    role: r.to_string(),
                    path: format!("/a/{r}.toml"),
                    sha256: sha256_hex(r.as_bytes()),
                })
                .collect(),
        }
    }

    /// Shard `k/n` of a 10-run sweep, as its folder would hold it.
    fn part(k: u64, n: u64) -> ShardDir {
        let s = Shard { k, n };
        ShardDir {
            dir: PathBuf::from(format!("out/shard-{k}-of-{n}")),
            meta: meta(&s.to_string()),
            table: RunsTable {
                header: vec!["run_index".into(), "x".into()],
                rows: s
                    .indices(10)
                    .iter()
                    .map(|i| vec![i.to_string(), format!("{}", i * i)])
                    .collect(),
            },
        }
    }

    #[test]
    fn sha256_matches_the_standard_test_vectors() {
        // FIPS 180-2 appendix B.1 and the empty message.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn complete_shards_merge_in_any_order_to_the_whole() {
        let parts = vec![part(3, 4), part(1, 4), part(4, 4), part(2, 4)];
        let (m, t) = merge_shards(&parts).unwrap();
        assert_eq!(m.shard, "1/1");
        assert_eq!(t, part(1, 1).table);
        // Paths may differ between shards (different working folders): still one sweep.
        let mut moved = part(2, 4);
        for h in &mut moved.meta.inputs {
            h.path = format!("/elsewhere/{}", h.role);
        }
        assert!(merge_shards(&[part(1, 4), moved, part(3, 4), part(4, 4)]).is_ok());
    }

    #[test]
    fn missing_and_duplicated_shards_are_named() {
        let e = merge_shards(&[part(1, 4), part(3, 4)]).unwrap_err();
        assert!(e.contains("missing shards 2/4, 4/4"), "{e}");
        let e = merge_shards(&[part(1, 3), part(2, 3), part(2, 3), part(3, 3)]).unwrap_err();
        assert!(
            e.contains("shard 2/3 is given 2 times: out/shard-2-of-3, out/shard-2-of-3"),
            "{e}"
        );
        assert!(!e.contains("missing"), "{e}");
        let e = merge_shards(&[part(1, 3), part(1, 3)]).unwrap_err();
        assert!(e.contains("shard 1/3 is given 2 times") && e.contains("missing shards 2/3, 3/3"));
    }

    #[test]
    fn shards_of_different_sweeps_versions_or_splits_are_refused() {
        // The robot file changed between shards.
        let mut other = part(2, 2);
        other.meta.inputs[2].sha256 = sha256_hex(b"robot, edited");
        let e = merge_shards(&[part(1, 2), other]).unwrap_err();
        assert!(
            e.contains("out/shard-2-of-2: not a shard of the sweep in out/shard-1-of-2"),
            "{e}"
        );
        assert!(e.contains("its robot file /a/robot.toml has SHA-256"), "{e}");
        // Another seed.
        let mut other = part(2, 2);
        other.meta.seed = 4;
        let e = merge_shards(&[part(1, 2), other]).unwrap_err();
        assert!(e.contains("its seed is 4, not 3"), "{e}");
        // Another uam version.
        let mut other = part(1, 2);
        other.meta.uam_version = "0.0.9".into();
        let e = merge_shards(&[other, part(2, 2)]).unwrap_err();
        assert!(e.contains(&format!("out/shard-2-of-2: written by uam {UAM_VERSION}")), "{e}");
        assert!(e.contains("by uam 0.0.9"), "{e}");
        // Another split.
        let e = merge_shards(&[part(1, 2), part(2, 3), part(3, 3)]).unwrap_err();
        assert!(e.contains("shards of different splits"), "{e}");
        // A folder from before shards recorded their identity.
        let mut old = part(2, 2);
        old.meta.inputs.clear();
        old.meta.uam_version.clear();
        let e = merge_shards(&[part(1, 2), old]).unwrap_err();
        assert!(e.contains("did not record the sweep's hashes"), "{e}");
    }

    #[test]
    fn a_shard_that_does_not_hold_exactly_its_runs_is_refused() {
        let mut cut = part(2, 3);
        cut.table.rows.pop();
        let e = merge_shards(&[part(1, 3), cut, part(3, 3)]).unwrap_err();
        assert!(e.contains("holds 2 rows, shard 2/3 has 3 runs (interrupted?)"), "{e}");
        let mut foreign = part(2, 3);
        foreign.table.rows[0][0] = "0".into();
        let e = merge_shards(&[part(1, 3), foreign, part(3, 3)]).unwrap_err();
        assert!(e.contains("holds run 0, which is not one of shard 2/3's runs"), "{e}");
    }

    #[test]
    fn the_hashes_follow_the_sweep_scenario_and_robot_files() {
        let d = super::super::tests::Dir::new(super::super::tests::SWEEP);
        let spec = d.spec().unwrap();
        let h = input_hashes(&spec).unwrap();
        let roles: Vec<&str> = h.iter().map(|x| x.role.as_str()).collect();
        assert_eq!(roles, ["sweep", "scenario", "robot"]);
        let robot = std::fs::read(d.0.join("robot.toml")).unwrap();
        assert_eq!(h[2].sha256, sha256_hex(&robot));
        assert_eq!(h[1].sha256, sha256_hex(&std::fs::read(d.0.join("cart.toml")).unwrap()));
        // Editing the robot (one comment line) changes only the robot's hash.
        std::fs::write(d.0.join("robot.toml"), [robot.as_slice(), b"\n# edited\n"].concat())
            .unwrap();
        let h2 = input_hashes(&spec).unwrap();
        assert_eq!(h2[..2], h[..2]);
        assert_ne!(h2[2], h[2]);
        let a = SweepMeta { inputs: h, ..SweepMeta::of(&spec, Shard::ALL).unwrap() };
        let b = SweepMeta { inputs: h2, ..a.clone() };
        assert!(!a.same_sweep(&b));
        assert!(a.same_sweep(&SweepMeta { shard: "2/3".into(), ..a.clone() }));
    }
}
