# The `rerun` feature of uam-cli (docs/VISUALIZATION.md): built in the `ci-rerun` profile
# (dependencies unoptimized, no debug info: the 400+ rerun packages are most of the cost), write
# recordings with `uam run --rrd` and `uam reproduce --rrd`, and read them back with the pinned
# viewer's `rerun rrd print` (PyPI rerun-sdk of the crate's version) through scripts/rrd_check.py.
# The build runs in the background from the start of .ci/run (.ci/lib.sh: rr_build_start, its own
# target dir target/ci-rerun-bg, lowest priority); here it is waited for (or run, if this step
# runs alone).
step "rerun feature: build (profile ci-rerun, started in the background by .ci/run)"
rr_t0=$(date +%s)
rr_build_wait
echo "waited $(( $(date +%s) - rr_t0 )) s for it"

step "rerun feature: write a recording and read it back"
ci_venv rerun-sdk==0.36.3
rr_out=$(mktemp -d)
# Keep the viewer's analytics config out of the machine's (and off).
export XDG_CONFIG_HOME="$rr_out/config"
.venv-ci/bin/rerun analytics disable
$RR_BIN run scenarios/door-95cm.toml --out "$rr_out/door" --rrd "$rr_out/door.rrd" --animate
.venv-ci/bin/python scripts/rrd_check.py --rerun .venv-ci/bin/rerun "$rr_out/door.rrd" "$rr_out/door/log.csv"

step "rerun feature: uam reproduce --rrd (one recording per experiment)"
$RR_BIN reproduce --out "$rr_out/reproduce" --rrd "$rr_out/rrd"
for id in wall cart-33kg cart-42kg door-95cm door-85cm; do
    .venv-ci/bin/python scripts/rrd_check.py --rerun .venv-ci/bin/rerun "$rr_out/rrd/$id.rrd" "$rr_out/reproduce/$id/log.csv"
done
rm -rf "$rr_out"
unset XDG_CONFIG_HOME
echo "rerun step took $(( $(date +%s) - rr_t0 )) s"
