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

# The plug-in controller example (examples/plain_pd.rs, through the FlightController boundary) runs
# as a test of the README's test command (`test = true` in crates/uam-run/Cargo.toml): no extra
# build here (a `-p uam-run` build would recompile its dependencies with other features).
