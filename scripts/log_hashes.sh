#!/usr/bin/env bash
# SHA-256 of the five paper experiments' log.csv (and the two locked structures'), for refactoring
# commits that must not change behaviour: run before and after, compare, and quote the
# hashes in the commit message.
#
#   scripts/log_hashes.sh [OUT]      (default out/log-hashes; uses target/release/uam, built if missing)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/log-hashes}
UAM=${UAM:-target/release/uam}
[ -x "$UAM" ] || cargo build --release -p uam-cli
rm -rf "$OUT"
"$UAM" reproduce --out "$OUT" >/dev/null
for sc in cart-overweight door-locked; do
    "$UAM" run "scenarios/$sc.toml" --out "$OUT/$sc" >/dev/null || true
done
(cd "$OUT" && sha256sum */log.csv)
