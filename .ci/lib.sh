# Shared helpers for the CI steps (sourced by .ci/run before each step).
export CARGO_TERM_COLOR=never
step() { printf '\n=== %s (%s)\n' "$*" "$(date -u +%H:%M:%S)"; }
# ci_venv PKG...: the one CI virtual environment (.venv-ci), made on first use, with PKG installed.
ci_venv() {
    if [ ! -x .venv-ci/bin/python ]; then python3 -m venv .venv-ci; fi
    if [ "$#" -gt 0 ]; then
        .venv-ci/bin/pip install --quiet --disable-pip-version-check "$@"
    fi
}

# The `rerun` feature's build (step 60) is the heaviest single build and needs nothing the other
# steps make: .ci/run starts it in the background at the lowest priority, in its own target dir,
# so it fills the cores' idle time (the other steps' single-threaded links and fat LTO, the
# real-time sitl runs, the package installs) instead of adding its whole time at the end.
RR_TARGET=target/ci-rerun-bg
RR_BIN=$RR_TARGET/ci-rerun/uam
rr_build_start() {
    mkdir -p "$RR_TARGET"
    rm -f "$RR_TARGET/build.rc"
    date +%s > "$RR_TARGET/build.started"
    ( rc=0
      nice -n 19 env CARGO_TARGET_DIR="$RR_TARGET" \
          cargo build -p uam-cli --features rerun --profile ci-rerun > "$RR_TARGET/build.log" 2>&1 || rc=$?
      echo "$rc" > "$RR_TARGET/build.rc" ) &
    RR_PID=$!
}
# Waits for the background build (or runs it here if none was started); fails with its log's tail.
rr_build_wait() {
    [ -f "$RR_TARGET/build.started" ] || rr_build_start
    while [ ! -f "$RR_TARGET/build.rc" ]; do sleep 5; done
    echo "rerun feature build: exit $(cat "$RR_TARGET/build.rc"), finished $(( $(date +%s) - $(cat "$RR_TARGET/build.started") )) s after its start"
    if [ "$(cat "$RR_TARGET/build.rc")" != 0 ]; then tail -40 "$RR_TARGET/build.log"; return 1; fi
}
