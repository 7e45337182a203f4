//! (placeholder: servo)
