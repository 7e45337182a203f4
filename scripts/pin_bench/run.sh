#!/bin/sh
# Builds and runs the Pinocchio C++ timing against the `pin` wheel's library and headers.
# Usage: scripts/pin_bench/run.sh VENV EIGEN_INCLUDE   (EIGEN_INCLUDE: e.g. from the cmeel-eigen wheel)
# Output binary goes to a temporary directory; nothing is written into the repository.
set -eu
VENV=${1:?venv with pin installed}
EIGEN=${2:?directory containing Eigen/}
PREFIX=$(ls -d "$VENV"/lib/python3*/site-packages/cmeel.prefix)
OUT=$(mktemp -d)
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -I"$PREFIX/include" -I"$EIGEN" "$(dirname "$0")/bench.cpp" -o "$OUT/pin_bench" \
  -L"$PREFIX/lib" -lpinocchio_default -Wl,-rpath,"$PREFIX/lib"
"$OUT/pin_bench"
