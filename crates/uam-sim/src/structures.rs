//! (placeholder: structures)
