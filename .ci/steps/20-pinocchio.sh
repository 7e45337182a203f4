# Cross-check of the multibody dynamics against Pinocchio (PyPI `pin`).
ci_venv pin numpy
cargo build -p uam-cli
.venv-ci/bin/python scripts/pin_crosscheck.py --uam target/debug/uam
