# The Python package (python/, docs/PYTHON.md). What it adds: the README's install command
# `pip install ./python` run in a clean virtual environment (the Rust extension built from source
# by maturin, in target/python), the README's one-liner, then the package's pytest suite
# (python/tests): `uam.run` against the CLI's `uam run` bit for bit on the five paper scenarios
# (target/release/uam, built by step 20), `uam.Sim` (the paper's controller stepped from Python,
# ground truth, external wrenches), Python controllers at both levels and their errors, and the
# Gymnasium environments (check_env, same seed same observations, the vector environment against
# single ones, its autoreset), and the examples (the Python PD against the Rust plain-pd of examples/own-controller, the
# policy search improving the CartPush return). Its time: the extension's release build (about 4 min of CPU from a
# clean target dir) and about 1-2 min of tests.
step "python: pip install ./python into a clean virtual environment"
py_t0=$(date +%s)
rm -rf .venv-python
python3 -m venv .venv-python
CARGO_TARGET_DIR=target/python .venv-python/bin/pip install --quiet --disable-pip-version-check \
    ./python "gymnasium==1.4.*" numpy pytest
echo "install took $(( $(date +%s) - py_t0 )) s"

step "python: the README's one-liner, then pytest python/tests"
[ -x target/release/uam ] || cargo build --release -p uam-cli
# The Rust PD the Python one is compared with (examples/python/pd_controller.py): the example
# program, `uam` with `plain-pd` registered (examples/own-controller).
cargo build --release -p own-controller
test "$(.venv-python/bin/python -c "import uam; print(uam.run('scenarios/cart-42kg.toml')['outcome'])")" = completed
UAM_BIN=target/release/uam UAM_OWN_CONTROLLER=target/release/own-controller UAM_REQUIRE_CLI=1 \
    .venv-python/bin/python -m pytest -q python/tests
echo "python step took $(( $(date +%s) - py_t0 )) s"
