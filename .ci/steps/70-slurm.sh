# A sweep on a real single-node Slurm (docs/CLUSTER.md): Debian's slurm-wlm and munge, the daemons
# started by scripts/slurm_local.sh for this machine's hostname and core count, the array of 4
# shards and its merge job written by `uam sweep --slurm 4` and submitted as a user would
# (submit.sh: the merge after the array, afterok); the merged runs.csv must equal the unsharded
# sweep's row for row. The daemons are stopped by their process ids afterwards, also on failure.
step "slurm: install slurm-wlm and munge"
t_install=$(date +%s)
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurm-wlm munge >/dev/null
fi
slurmctld -V
munged --version
echo "install: $(( $(date +%s) - t_install )) s"

step "slurm: the uam binary"
cargo build --release -p uam-cli
UAM=$PWD/target/release/uam
SWEEP=$PWD/scenarios/sweeps/cluster-smoke.toml

SLURM_DIR=$(mktemp -d /tmp/uam-ci-slurm.XXXXXX)
JOB_DIR=$SLURM_DIR/job
export SLURM_CONF=$SLURM_DIR/slurm.conf
# Ports apart from the defaults, in case the packages started daemons of their own.
export UAM_SLURMCTLD_PORT=6917 UAM_SLURMD_PORT=6918
slurm_cleanup() {
    local rc=$?
    if [ "$rc" -ne 0 ]; then
        echo "slurm step failed (exit $rc); daemon logs:" >&2
        tail -n 30 "$SLURM_DIR"/log/*.log >&2 || true
        tail -n 30 "$JOB_DIR"/logs/*.out >&2 || true
    fi
    scripts/slurm_local.sh stop "$SLURM_DIR" || true
    rm -rf "$SLURM_DIR"
}
trap slurm_cleanup EXIT

step "slurm: start a single-node cluster"
t_up=$(date +%s)
scripts/slurm_local.sh start "$SLURM_DIR"
sinfo
echo "cluster up: $(( $(date +%s) - t_up )) s"

step "slurm: a 4-task array sweep and its merge job"
t_jobs=$(date +%s)
"$UAM" sweep "$SWEEP" --slurm 4 --sbatch=--time=00:10:00 --out "$JOB_DIR"
submitted=$(bash "$JOB_DIR/submit.sh")
echo "$submitted"
ids=$(echo "$submitted" | sed -n 's/^submitted the shards as job \([0-9]*\) and the merge as job \([0-9]*\)$/\1 \2/p')
read -r array merge <<<"$ids"
[ -n "${array:-}" ] && [ -n "${merge:-}" ] || { echo "could not read the job ids" >&2; exit 1; }
deadline=$(( $(date +%s) + 600 ))
while [ -n "$(squeue -h -j "$array,$merge" 2>/dev/null)" ]; do
    if [ "$(date +%s)" -gt "$deadline" ]; then
        echo "the jobs did not finish within 600 s" >&2
        squeue -j "$array,$merge" >&2 || true
        exit 1
    fi
    sleep 2
done
# Every array task and the merge must have completed (no accounting database: scontrol keeps
# finished jobs for MinJobAge = 300 s).
states=$(scontrol -o show job "$array" | grep -o 'JobState=[A-Z_]*' | sort | uniq -c)
echo "array $array: $states"
[ "$(scontrol -o show job "$array" | grep -c 'JobState=COMPLETED')" -eq 4 ] || {
    echo "not all 4 shards completed" >&2
    exit 1
}
scontrol -o show job "$merge" | grep -q 'JobState=COMPLETED' || {
    echo "the merge job did not complete: $(scontrol -o show job "$merge")" >&2
    exit 1
}
echo "jobs (submit to merged): $(( $(date +%s) - t_jobs )) s"
for k in 1 2 3 4; do
    grep -h "shard $k/4 (from SLURM_ARRAY_TASK_ID=" "$JOB_DIR"/logs/shard-*.out
done
cat "$JOB_DIR/logs/merge.out"

step "slurm: merged runs.csv == unsharded runs.csv, row for row"
"$UAM" sweep "$SWEEP" --out "$SLURM_DIR/whole"
rows=$(( $(wc -l < "$SLURM_DIR/whole/runs.csv") - 1 ))
[ "$rows" -eq 32 ] || { echo "the unsharded sweep has $rows rows, not 32" >&2; exit 1; }
if cmp "$SLURM_DIR/whole/runs.csv" "$JOB_DIR/merged/runs.csv"; then
    echo "merged runs.csv: $rows rows, identical to the unsharded sweep's"
else
    diff "$SLURM_DIR/whole/runs.csv" "$JOB_DIR/merged/runs.csv" | head -n 20 >&2
    exit 1
fi
cmp "$SLURM_DIR/whole/summary.csv" "$JOB_DIR/merged/summary.csv"
echo "merged summary.csv identical too"

step "slurm: a lost shard is named by the merge, rerun alone, and merged again"
rm -rf "$JOB_DIR/shards/shard-3-of-4"
if "$UAM" sweep merge --out "$SLURM_DIR/refused" "$JOB_DIR"/shards/shard-*-of-4 2>"$SLURM_DIR/refused.err"; then
    echo "the merge accepted 3 of 4 shards" >&2
    exit 1
fi
grep "missing shard 3/4" "$SLURM_DIR/refused.err"
sbatch --wait --array=3 --export=ALL,UAM_SHARD=3/4 "$JOB_DIR/shards.sbatch"
sbatch --wait "$JOB_DIR/merge.sbatch"
cmp "$SLURM_DIR/whole/runs.csv" "$JOB_DIR/merged/runs.csv"
echo "after rerunning shard 3/4 alone: merged runs.csv identical again"
