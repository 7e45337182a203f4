//! Sweeps on clusters (docs/CLUSTER.md): the shard from a scheduler's environment
//! (`--shard auto`; the variables read through a function the caller gives, so tests inject
//! them), the `sbatch` scripts of a Slurm job array and its merge job (`--slurm N`), and output
//! folders that are replaced whole, so an interrupted shard can be rerun alone.

use crate::Shard;
use std::path::{Path, PathBuf};

/// Where `--shard auto` looks, in this order.
pub const AUTO_SOURCES: &str = "UAM_SHARD=K/N, a Slurm job array (SLURM_ARRAY_TASK_ID with \
     SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MAX), or a Kubernetes \
     Indexed Job (JOB_COMPLETION_INDEX, with --shards N)";

/// A shard found in the environment, and what it was found from (for the user).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AutoShard {
    /// The shard.
    pub shard: Shard,
    /// The variables it came from, e.g. `SLURM_ARRAY_TASK_ID=11 of 10-13`.
    pub source: String,
}

/// The shard of this process from its scheduler's environment, read through `env` (so tests
/// inject one): `UAM_SHARD=K/N` first (an explicit choice, e.g. to rerun one shard inside an array
/// job), then a Slurm job array, then a Kubernetes Indexed Job. A Slurm array task `id` of the
/// array `min..=max` with step `s` is shard `(id - min) / s + 1` of `(max - min) / s + 1` (array
/// ids need not start at 0 or 1); a Kubernetes completion index `i` (0-based) is shard `i + 1` of
/// `--shards N`. `shards`, if given, must agree with the count found.
pub fn shard_from_env(
    env: &dyn Fn(&str) -> Option<String>,
    shards: Option<u64>,
) -> Result<AutoShard, String> {
    let var = |name: &str| env(name).filter(|v| !v.trim().is_empty());
    let num = |name: &str| -> Result<Option<u64>, String> {
        match var(name) {
            None => Ok(None),
            Some(v) => v.trim().parse::<u64>().map(Some).map_err(|_| {
                format!(
                    "--shard auto: {name}=\"{v}\" is not a whole number (allowed: 0, 1, 2, ...)"
                )
            }),
        }
    };
    let agree = |found: AutoShard| -> Result<AutoShard, String> {
        match shards {
            Some(n) if n != found.shard.n => Err(format!(
                "--shard auto: {} gives {} shards, but --shards is {n} (rerunning one shard of \
                 an array? set UAM_SHARD=K/{n} for it, e.g. \
                 sbatch --array=3 --export=ALL,UAM_SHARD=3/{n} ...)",
                found.source, found.shard.n
            )),
            _ => Ok(found),
        }
    };
    if let Some(s) = var("UAM_SHARD") {
        let shard = Shard::parse(&s).map_err(|_| {
            format!(
                "--shard auto: UAM_SHARD=\"{s}\" is not a shard (allowed: K/N with 1 <= K <= N)"
            )
        })?;
        return agree(AutoShard { shard, source: format!("UAM_SHARD={s}") });
    }
    let slurm = num("SLURM_ARRAY_TASK_ID")?;
    let k8s = num("JOB_COMPLETION_INDEX")?;
    if slurm.is_some() && k8s.is_some() {
        return Err("--shard auto: both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX are set, so \
                    the scheduler is unclear (allowed: set UAM_SHARD=K/N to choose)"
            .into());
    }
    if let Some(id) = slurm {
        let min = num("SLURM_ARRAY_TASK_MIN")?.ok_or(
            "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_MIN is not, so the \
             array's first id is unknown (allowed: a Slurm array job, which sets both)",
        )?;
        let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if step == 0 {
            return Err("--shard auto: SLURM_ARRAY_TASK_STEP is 0 (allowed: 1 or more)".into());
        }
        let max = num("SLURM_ARRAY_TASK_MAX")?;
        let count = num("SLURM_ARRAY_TASK_COUNT")?;
        let range = |max: u64| -> Result<u64, String> {
            if max < min {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_MAX={max} is below SLURM_ARRAY_TASK_MIN={min}"
                ));
            }
            Ok((max - min) / step + 1)
        };
        let n = match (count, max) {
            (Some(c), Some(m)) => {
                let r = range(m)?;
                if r != c {
                    return Err(format!(
                        "--shard auto: the Slurm array {min}-{m} (step {step}) has {r} ids but \
                         SLURM_ARRAY_TASK_COUNT={c}: not an evenly spaced range (allowed: \
                         --array=A-B or A-B:S)"
                    ));
                }
                c
            }
            (Some(c), None) => c,
            (None, Some(m)) => range(m)?,
            (None, None) => {
                return Err("--shard auto: SLURM_ARRAY_TASK_ID is set but neither \
                            SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX (allowed: a Slurm \
                            array job, which sets them)"
                    .into());
            }
        };
        if n == 0 || id < min || (id - min) % step != 0 || (id - min) / step >= n {
            return Err(format!(
                "--shard auto: SLURM_ARRAY_TASK_ID={id} is not one of the {n} ids of the array \
                 starting at {min} with step {step}"
            ));
        }
        let last = min + (n - 1) * step;
        return agree(AutoShard {
            shard: Shard { k: (id - min) / step + 1, n },
            source: format!("SLURM_ARRAY_TASK_ID={id} of {min}-{last}"),
        });
    }
    if let Some(i) = k8s {
        let n = shards.ok_or(
            "--shard auto: JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but not the \
             shard count (allowed: --shards N with N the Job's completions)",
        )?;
        if i >= n {
            return Err(format!(
                "--shard auto: JOB_COMPLETION_INDEX={i} is not below --shards {n} (allowed: \
                 completions equal to --shards)"
            ));
        }
        return Ok(AutoShard {
            shard: Shard { k: i + 1, n },
            source: format!("JOB_COMPLETION_INDEX={i} of 0-{}", n - 1),
        });
    }
    let hint = if var("SLURM_JOB_ID").is_some() {
        " (SLURM_JOB_ID is set: this Slurm job is not an array; submit it with --array=1-N)"
    } else {
        ""
    };
    Err(format!(
        "--shard auto: no shard in the environment{hint} (allowed: {AUTO_SOURCES}; or --shard K/N)"
    ))
}

/// `--out` with `{k}` and `{n}` replaced by the shard's numbers (one command line for all tasks).
pub fn out_for_shard(out: &Path, shard: Shard) -> PathBuf {
    let s = out.to_string_lossy();
    if s.contains("{k}") || s.contains("{n}") {
        PathBuf::from(s.replace("{k}", &shard.k.to_string()).replace("{n}", &shard.n.to_string()))
    } else {
        out.to_path_buf()
    }
}

/// An output folder written under a temporary name next to it and then renamed into place, so a
/// reader never sees half of it and a rerun replaces it whole. An existing folder is replaced
/// only if it is empty or a sweep's output (it has `sweep.json`).
#[derive(Debug)]
pub struct Staged {
    dest: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl Staged {
    /// Prepares `dest` (its parent is created): the staging folder is `.NAME.partial` beside it,
    /// left over from an interrupted run or not.
    pub fn new(dest: &Path) -> Result<Staged, String> {
        let name = dest.file_name().ok_or_else(|| {
            format!(
                "--out {}: not a folder name a sweep can write (allowed: a new or sweep output \
                 folder, e.g. out/sweeps/mine)",
                dest.display()
            )
        })?;
        if dest.exists() {
            if !dest.is_dir() {
                return Err(format!("--out {}: exists and is not a folder", dest.display()));
            }
            let empty = std::fs::read_dir(dest)
                .map_err(|e| format!("--out {}: cannot read: {e}", dest.display()))?
                .next()
                .is_none();
            if !empty && !dest.join("sweep.json").is_file() {
                return Err(format!(
                    "--out {}: holds files but is not a sweep's output folder (no sweep.json), \
                     and a sweep replaces its folder whole (allowed: a new, empty or sweep output \
                     folder)",
                    dest.display()
                ));
            }
        }
        let parent = dest.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("{}: cannot write: {e}", parent.display()))?;
        let tmp = parent.join(format!(".{}.partial", name.to_string_lossy()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp)
                .map_err(|e| format!("{}: cannot remove: {e}", tmp.display()))?;
        }
        std::fs::create_dir_all(&tmp)
            .map_err(|e| format!("{}: cannot write: {e}", tmp.display()))?;
        Ok(Staged { dest: dest.to_path_buf(), tmp, done: false })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Moves the written folder into place (the old one, if any, aside first, then deleted).
    pub fn commit(mut self) -> Result<(), String> {
        let old = self.tmp.with_file_name(format!(
            "{}.old",
            self.tmp.file_name().unwrap_or_default().to_string_lossy().trim_end_matches(".partial")
        ));
        if old.exists() {
            std::fs::remove_dir_all(&old)
                .map_err(|e| format!("{}: cannot remove: {e}", old.display()))?;
        }
        let had = self.dest.exists();
        if had {
            std::fs::rename(&self.dest, &old)
                .map_err(|e| format!("{}: cannot move aside: {e}", self.dest.display()))?;
        }
        std::fs::rename(&self.tmp, &self.dest)
            .map_err(|e| format!("{}: cannot write: {e}", self.dest.display()))?;
        self.done = true;
        if had {
            std::fs::remove_dir_all(&old)
                .map_err(|e| format!("{}: cannot remove: {e}", old.display()))?;
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Options of the generated Slurm scripts.
#[derive(Debug, Clone)]
pub struct SlurmPlan {
    /// Sweep name (job names).
    pub name: String,
    /// The sweep file, absolute.
    pub sweep: PathBuf,
    /// The `uam` binary, absolute.
    pub uam: PathBuf,
    /// Number of array tasks (shards).
    pub shards: u64,
    /// CPUs per task (`--cpus-per-task`; also the shard's `--jobs`).
    pub cpus: u64,
    /// Extra `#SBATCH` options, e.g. `--partition=short`.
    pub sbatch: Vec<String>,
    /// The job folder, absolute: scripts, `shards/`, `logs/`, `merged/`.
    pub dir: PathBuf,
}

/// A word quoted for a POSIX shell.
pub fn sh_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The three files of a Slurm sweep: `shards.sbatch` (the array), `merge.sbatch` (the merge) and
/// `submit.sh` (submits both, the merge with `--dependency=afterok` on the array), as
/// `(file name, text)`.
pub fn slurm_files(p: &SlurmPlan) -> Vec<(&'static str, String)> {
    let q = |p: &Path| sh_quote(&p.to_string_lossy());
    let d = &p.dir;
    let n = p.shards;
    let extra: String = p.sbatch.iter().map(|o| format!("#SBATCH {o}\n")).collect();
    let job = format!("uam-{}", p.name);
    let shards = format!(
        "#!/bin/bash\n\
         # Shards of the sweep `{name}` ({sweep}): a Slurm array of {n} tasks, task K runs shard K/{n}.\n\
         # Written by `uam sweep --slurm {n}`; submit it with its merge job: bash {submit}\n\
         # Rerun one shard alone (e.g. 3 of {n}; its folder is replaced whole):\n\
         #   sbatch --array=3 --export=ALL,UAM_SHARD=3/{n} {me}\n\
         #SBATCH --job-name={job}\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --output={logs}/shard-%a.out\n\
         {extra}\
         set -euo pipefail\n\
         exec {uam} sweep {sweep_q} --shard auto --shards {n} --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" \\\n    \
         --out {out}\n",
        name = p.name,
        sweep = p.sweep.display(),
        submit = q(&d.join("submit.sh")),
        me = q(&d.join("shards.sbatch")),
        cpus = p.cpus,
        logs = d.join("logs").display(),
        uam = q(&p.uam),
        sweep_q = q(&p.sweep),
        out = q(&d.join("shards").join(format!("shard-{{k}}-of-{n}"))),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merge of the {n} shards of the sweep `{name}`: checks that they are of one sweep, each\n\
         # once and complete, and writes runs.csv, summary and figures to {merged}.\n\
         # Written by `uam sweep --slurm {n}`; submitted by submit.sh after the array (afterok).\n\
         #SBATCH --job-name={job}-merge\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={logs}/merge.out\n\
         {extra}\
         set -euo pipefail\n\
         exec {uam} sweep merge --out {merged_q} {shards_q}/shard-*-of-{n}\n",
        name = p.name,
        merged = d.join("merged").display(),
        logs = d.join("logs").display(),
        uam = q(&p.uam),
        merged_q = q(&d.join("merged")),
        shards_q = q(&d.join("shards")),
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the sweep `{name}` to Slurm: the array of {n} shards, then the merge job, which\n\
         # starts once every shard succeeded (--dependency=afterok). Written by `uam sweep --slurm {n}`.\n\
         set -euo pipefail\n\
         mkdir -p {logs}\n\
         array=$(sbatch --parsable {shards_sb})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" {merge_sb})\n\
         merge=${{merge%%;*}}\n\
         echo \"submitted the shards as job $array and the merge as job $merge\"\n\
         echo \"watch: squeue -j $array,$merge; result: {merged}/runs.csv\"\n",
        name = p.name,
        logs = q(&d.join("logs")),
        shards_sb = q(&d.join("shards.sbatch")),
        merge_sb = q(&d.join("merge.sbatch")),
        merged = d.join("merged").display(),
    );
    vec![("shards.sbatch", shards), ("merge.sbatch", merge), ("submit.sh", submit)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// `shard_from_env` on an injected environment.
    fn auto(vars: &[(&str, &str)], shards: Option<u64>) -> Result<AutoShard, String> {
        let m: HashMap<String, String> =
            vars.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        shard_from_env(&|k| m.get(k).cloned(), shards)
    }

    fn slurm(id: u64, min: u64, max: u64, count: u64) -> Vec<(&'static str, String)> {
        vec![
            ("SLURM_JOB_ID", "77".into()),
            ("SLURM_ARRAY_JOB_ID", "70".into()),
            ("SLURM_ARRAY_TASK_ID", id.to_string()),
            ("SLURM_ARRAY_TASK_MIN", min.to_string()),
            ("SLURM_ARRAY_TASK_MAX", max.to_string()),
            ("SLURM_ARRAY_TASK_COUNT", count.to_string()),
            ("SLURM_ARRAY_TASK_STEP", "1".into()),
        ]
    }

    fn k(r: Result<AutoShard, String>) -> (u64, u64) {
        let s = r.unwrap().shard;
        (s.k, s.n)
    }

    fn refs<'a>(v: &'a [(&'static str, String)]) -> Vec<(&'static str, &'a str)> {
        v.iter().map(|(a, b)| (*a, b.as_str())).collect()
    }

    #[test]
    fn slurm_arrays_give_their_shard_wherever_the_ids_start() {
        // --array=0-3, 1-4 and 10-13: the first id is shard 1, the last shard 4.
        for min in [0, 1, 10] {
            for t in 0..4 {
                let env = slurm(min + t, min, min + 3, 4);
                assert_eq!(k(auto(&refs(&env), None)), (t + 1, 4), "min {min} task {t}");
                assert_eq!(k(auto(&refs(&env), Some(4))), (t + 1, 4));
            }
        }
        // Only the count, or only the max.
        let env = slurm(12, 10, 13, 4);
        let no_max: Vec<_> =
            refs(&env).into_iter().filter(|(k, _)| *k != "SLURM_ARRAY_TASK_MAX").collect();
        assert_eq!(k(auto(&no_max, None)), (3, 4));
        let no_count: Vec<_> =
            refs(&env).into_iter().filter(|(k, _)| *k != "SLURM_ARRAY_TASK_COUNT").collect();
        assert_eq!(k(auto(&no_count, None)), (3, 4));
        // A stepped array: --array=5-17:4 is 5, 9, 13, 17.
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "13"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
            ("SLURM_ARRAY_TASK_MAX", "17"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let a = auto(&stepped, None).unwrap();
        assert_eq!((a.shard.k, a.shard.n), (3, 4));
        assert_eq!(a.source, "SLURM_ARRAY_TASK_ID=13 of 5-17");
    }

    #[test]
    fn slurm_environments_that_cannot_name_a_shard_are_refused() {
        let env = slurm(12, 10, 13, 4);
        let without = |name: &str| -> Vec<(&str, &str)> {
            refs(&env).into_iter().filter(|(k, _)| *k != name).collect()
        };
        let e = auto(&without("SLURM_ARRAY_TASK_MIN"), None).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_MIN is not"), "{e}");
        let only_id = [("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "0")];
        assert!(auto(&only_id, None).unwrap_err().contains("neither SLURM_ARRAY_TASK_COUNT"));
        // --array=1,2,7: count 3 but the range 1-7 has 7 ids.
        let list_env = slurm(2, 1, 7, 3);
        let list = refs(&list_env);
        assert!(auto(&list, None).unwrap_err().contains("not an evenly spaced range"));
        let outside_env = slurm(9, 10, 13, 4);
        let outside = refs(&outside_env);
        assert!(auto(&outside, None).unwrap_err().contains("is not one of the 4 ids"));
        let words = [("SLURM_ARRAY_TASK_ID", "x"), ("SLURM_ARRAY_TASK_MIN", "0")];
        assert!(
            auto(&words, None).unwrap_err().contains("SLURM_ARRAY_TASK_ID=\"x\" is not a whole")
        );
        // A rerun of one task (`sbatch --array=3`): a one-task array, not the sweep's 4 shards.
        let rerun_env = slurm(3, 3, 3, 1);
        let rerun = refs(&rerun_env);
        let e = auto(&rerun, Some(4)).unwrap_err();
        assert!(
            e.contains("gives 1 shards, but --shards is 4") && e.contains("UAM_SHARD=3/4"),
            "{e}"
        );
        // ... which UAM_SHARD settles.
        let mut with = rerun.clone();
        with.push(("UAM_SHARD", "3/4"));
        assert_eq!(k(auto(&with, Some(4))), (3, 4));
    }

    #[test]
    fn kubernetes_indexed_jobs_are_zero_based_with_the_count_from_shards() {
        for i in 0..5 {
            let v = i.to_string();
            let a = auto(&[("JOB_COMPLETION_INDEX", &v)], Some(5)).unwrap();
            assert_eq!((a.shard.k, a.shard.n), (i + 1, 5));
        }
        let e = auto(&[("JOB_COMPLETION_INDEX", "2")], None).unwrap_err();
        assert!(e.contains("--shards N"), "{e}");
        let e = auto(&[("JOB_COMPLETION_INDEX", "5")], Some(5)).unwrap_err();
        assert!(e.contains("not below --shards 5"), "{e}");
    }

    #[test]
    fn uam_shard_is_explicit_and_checked() {
        assert_eq!(k(auto(&[("UAM_SHARD", "2/7")], None)), (2, 7));
        // It wins over a scheduler's variables (to rerun one shard inside an array job).
        let slurm_env = slurm(10, 10, 13, 4);
        let mut env = refs(&slurm_env);
        env.push(("UAM_SHARD", "4/4"));
        assert_eq!(k(auto(&env, None)), (4, 4));
        for bad in ["0/3", "4/3", "x", "2"] {
            let e = auto(&[("UAM_SHARD", bad)], None).unwrap_err();
            assert!(e.contains(&format!("UAM_SHARD=\"{bad}\" is not a shard")), "{e}");
        }
        let e = auto(&[("UAM_SHARD", "1/3")], Some(4)).unwrap_err();
        assert!(e.contains("--shards is 4"), "{e}");
    }

    #[test]
    fn no_scheduler_or_two_schedulers_are_clear_errors() {
        let e = auto(&[], None).unwrap_err();
        assert!(e.contains("no shard in the environment") && e.contains("UAM_SHARD=K/N"), "{e}");
        let e = auto(&[("SLURM_JOB_ID", "5")], None).unwrap_err();
        assert!(e.contains("not an array"), "{e}");
        let both_env = slurm(0, 0, 1, 2);
        let mut both = refs(&both_env);
        both.push(("JOB_COMPLETION_INDEX", "0"));
        assert!(auto(&both, Some(2)).unwrap_err().contains("both SLURM_ARRAY_TASK_ID and"));
        // Empty values count as unset.
        assert!(auto(&[("UAM_SHARD", " ")], None).unwrap_err().contains("no shard"));
    }

    #[test]
    fn out_placeholders_take_the_shard() {
        let s = Shard { k: 3, n: 8 };
        assert_eq!(out_for_shard(Path::new("r/shard-{k}-of-{n}"), s), Path::new("r/shard-3-of-8"));
        assert_eq!(out_for_shard(Path::new("r/x"), s), Path::new("r/x"));
    }

    #[test]
    fn shell_quoting_survives_spaces_and_quotes() {
        assert_eq!(sh_quote("/a/b-c_1.toml"), "/a/b-c_1.toml");
        assert_eq!(sh_quote("/my dir/it's"), "'/my dir/it'\\''s'");
        assert_eq!(sh_quote("shard-{k}"), "'shard-{k}'");
    }

    #[test]
    fn a_staged_folder_replaces_the_old_one_whole_or_not_at_all() {
        let root = std::env::temp_dir().join(format!("uam-staged-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let dest = root.join("sweep");
        // First write.
        let s = Staged::new(&dest).unwrap();
        std::fs::write(s.path().join("sweep.json"), "1").unwrap();
        std::fs::write(s.path().join("stale.csv"), "x").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dest.join("sweep.json")).unwrap(), "1");
        // An interrupted rewrite leaves the old folder as it was.
        let s = Staged::new(&dest).unwrap();
        std::fs::write(s.path().join("sweep.json"), "2").unwrap();
        drop(s);
        assert_eq!(std::fs::read_to_string(dest.join("sweep.json")).unwrap(), "1");
        // A rerun replaces it whole: the stale file is gone, no staging folders remain.
        let s = Staged::new(&dest).unwrap();
        std::fs::write(s.path().join("sweep.json"), "3").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(dest.join("sweep.json")).unwrap(), "3");
        assert!(!dest.join("stale.csv").exists());
        let names: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["sweep"]);
        // A folder of other files is not replaced.
        let other = root.join("notes");
        std::fs::create_dir_all(&other).unwrap();
        std::fs::write(other.join("a.txt"), "keep").unwrap();
        assert!(Staged::new(&other).unwrap_err().contains("not a sweep's output folder"));
        assert!(Staged::new(Path::new("/")).is_err());
        let _ = std::fs::remove_dir_all(&root);
    }
}
