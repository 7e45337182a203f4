//! (placeholder: vehicle)
