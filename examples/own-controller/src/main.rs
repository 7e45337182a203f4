//! The `uam` command line with this crate's `plain-pd` added by name: every command that takes a
//! controller (`run`, `compare`, `sweep`, `reproduce`, `fly`) accepts it.

fn main() {
    uam_cli::main_with(own_controller::registry())
}
