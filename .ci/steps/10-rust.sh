# Formatting, lints, docs and the controller without std (.ci/run runs the README's test command first).
step "toolchain"
cargo --version
rustc --version

step "formatting"
cargo fmt --all -- --check

step "lints"
cargo clippy --workspace --all-targets -- -D warnings

step "docs build without warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "controller builds without std"
cargo build -p uam-control --no-default-features

# The own-controller example (examples/own-controller, a workspace member: `plain-pd` registered
# in every command through `uam_cli::main_with`) runs its tests under the README's test command:
# no extra build here.
