#!/usr/bin/env bash
# `uam fly` against `uam sitl` on loopback: SCENARIO INNER_LOOP PORT OUT [extra fly args...].
# Starts the sitl, flies, stops the sitl with SIGINT (it writes summary.json), prints the summary.
set -euo pipefail
uam=${UAM:-target/debug/uam}
scenario=$1; inner=$2; port=$3; out=$4; shift 4
rm -rf "$out"; mkdir -p "$out"
"$uam" sitl "$scenario" --mavlink "udpin:127.0.0.1:$port" --inner-loop "$inner" --out "$out/sitl" \
    --duration-s 120 "${SITL_ARGS[@]+"${SITL_ARGS[@]}"}" > "$out/sitl.log" 2>&1 &
sitl=$!
sleep 1
set +e
"$uam" fly "$scenario" --mavlink "udpout:127.0.0.1:$port" --out "$out/fly" "$@" > "$out/fly.log" 2>&1
fly_rc=$?
set -e
kill -INT "$sitl"; wait "$sitl"
echo "fly exit code $fly_rc"; tail -3 "$out/fly.log"
echo "$fly_rc" > "$out/fly_rc"
