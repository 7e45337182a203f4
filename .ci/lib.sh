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
