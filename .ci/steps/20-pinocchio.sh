# Cross-check of the multibody dynamics against Pinocchio (PyPI `pin`), through `uam dynamics`.
# The release binary, which steps 40, 50, 55 and 70 use too: it is built once, here (a debug
# `cargo build -p uam-cli` would compile the dependencies again, with other features than the
# test build's).
ci_venv pin numpy
cargo build --release -p uam-cli
.venv-ci/bin/python scripts/pin_crosscheck.py --uam target/release/uam --tol 1e-14
