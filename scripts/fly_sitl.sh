#!/usr/bin/env bash
# `uam fly` against `uam sitl` on loopback: SCENARIO INNER_LOOP PORT OUT [extra fly args...].
# PORT 0: a free UDP port (bound to port 0, the kernel's pick). Starts the sitl, waits for its
# readiness line (printed once its socket is bound), flies, stops the sitl with SIGINT (it writes
# summary.json), prints the summary.
set -euo pipefail
uam=${UAM:-target/debug/uam}
scenario=$1; inner=$2; port=$3; out=$4; shift 4
rm -rf "$out"; mkdir -p "$out"
if [ "$port" = 0 ]; then
    port=$(python3 -c 'import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
fi
"$uam" sitl "$scenario" --mavlink "udpin:127.0.0.1:$port" --inner-loop "$inner" --out "$out/sitl" \
    --duration-s 120 "${SITL_ARGS[@]+"${SITL_ARGS[@]}"}" > "$out/sitl.log" 2>&1 &
sitl=$!
t0=$SECONDS
until grep -qF "uam sitl: " "$out/sitl.log" 2>/dev/null; do
    if ! kill -0 "$sitl" 2>/dev/null || (( SECONDS - t0 > 60 )); then
        echo "uam sitl did not start:"; tail -20 "$out/sitl.log"; exit 1
    fi
    sleep 0.05
done
set +e
"$uam" fly "$scenario" --mavlink "udpout:127.0.0.1:$port" --out "$out/fly" "$@" > "$out/fly.log" 2>&1
fly_rc=$?
set -e
kill -INT "$sitl"; wait "$sitl"
echo "fly exit code $fly_rc"; tail -3 "$out/fly.log"
echo "$fly_rc" > "$out/fly_rc"
