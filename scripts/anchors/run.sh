#!/usr/bin/env bash
# Peer-simulator anchors for the performance table (docs/EXPERIMENTS.md, "Performance goals"): MuJoCo,
# RotorPy and a numpy RK4 on the cart-33kg scenario at 1 ms steps, on this machine.
#
#     scripts/anchors/run.sh          # about 3-4 minutes; prints one line per anchor
#
# Environment: VENV (default /work/venv-anchors, created if missing), CARGO_TARGET_DIR (as for
# cargo; the uam binary is built there for the numpy anchor's cross-check), PYTHON (default python3).
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV="${VENV:-/work/venv-anchors}"
if [ ! -x "$VENV/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$VENV"
fi
PY="$VENV/bin/python"
# Pinned versions that install here (mujoco 4.1.0 lacks its core wheel); fall back to what installs.
if ! "$PY" -m pip install -q mujoco==4.0.1 rotorpy==3.0.0 numpy scipy; then
  echo "WARNING: mujoco==4.0.1 / rotorpy==3.0.0 did not install; trying unpinned versions" >&2
  "$PY" -m pip install -q mujoco rotorpy numpy scipy
fi
cargo build --release -q -p uam-cli
UAM="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/uam"

echo "# $(date -u '+%Y-%m-%d %H:%M UTC'), nproc $(nproc), $(lscpu | grep 'Model name' | sed 's/  */ /g')"
echo "# $("$PY" -m pip list 2>/dev/null | grep -Ei '^(mujoco|rotorpy|numpy|scipy) ' | tr -s ' ' | paste -sd, -)"
echo "# 10 s of simulated time at 1 ms steps per run, best of 3 runs in one process"
echo "# name                       | what was simulated | steps/s | real-time factor"
cd scripts/anchors
"$PY" mujoco_cart.py
"$PY" rotorpy_hover.py
"$PY" numpy_rk4.py --uam "$UAM"
