# Shared helpers for the CI steps (sourced by .ci/run before each step).
export CARGO_TERM_COLOR=never
# A clean clone builds once: incremental compilation's caches would only take disk (several GB over
# the run's target dirs) for rebuilds that never come.
export CARGO_INCREMENTAL=0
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

# free_port udp|tcp: a port on 127.0.0.1 free now (bound to port 0, the kernel's pick, then
# released), so no two steps or runs contend for a fixed number.
free_port() {
    python3 -c 'import socket, sys
kind = socket.SOCK_DGRAM if sys.argv[1] == "udp" else socket.SOCK_STREAM
s = socket.socket(socket.AF_INET, kind)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1])' "$1"
}
# wait_for_line FILE TEXT PID [TIMEOUT_S]: waits until FILE holds TEXT (a process's readiness line),
# failing early if PID exits or after TIMEOUT_S (default 60) with FILE's tail.
wait_for_line() {
    local file=$1 text=$2 pid=$3 timeout=${4:-60} t0=$SECONDS
    until grep -qF -- "$text" "$file" 2>/dev/null; do
        if ! kill -0 "$pid" 2>/dev/null; then
            echo "process $pid exited before printing \"$text\":"; tail -20 "$file"; return 1
        fi
        if (( SECONDS - t0 > timeout )); then
            echo "no \"$text\" in $file after $timeout s:"; tail -20 "$file"; return 1
        fi
        sleep 0.05
    done
}
