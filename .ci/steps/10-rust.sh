# Formatting, lints, docs, the README's test command, and the controller without std.
step "toolchain"
cargo --version
rustc --version

step "formatting"
cargo fmt --all -- --check

step "lints"
cargo clippy --workspace --all-targets -- -D warnings

step "docs build without warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "tests (the README's test command)"
cargo test --workspace

step "controller builds without std"
cargo build -p uam-control --no-default-features
