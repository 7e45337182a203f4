//! `uam`: the command line with the built-in controllers (the library's `main_with`; a user
//! crate's own binary registers its controllers the same way: docs/OWN_CONTROLLER.md).

fn main() {
    uam_cli::main_with(uam_cli::ControllerRegistry::builtins())
}
