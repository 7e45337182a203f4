//! (placeholder: noise)
