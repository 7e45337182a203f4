//! `uam sweep` on clusters: the process environment read for `--shard auto`; the rules and the
//! Slurm scripts are `uam_sweep::cluster` (docs/CLUSTER.md).

pub use uam_sweep::cluster::{AutoShard, SlurmPlan, Staged, out_for_shard, sh_quote, slurm_files};

/// The shard of this process from its environment (`--shard auto`, [`uam_sweep::cluster::shard_from_env`]).
pub fn shard_from_env(shards: Option<u64>) -> Result<AutoShard, String> {
    uam_sweep::cluster::shard_from_env(&|k| std::env::var(k).ok(), shards)
}
