//! (placeholder: rotor)
