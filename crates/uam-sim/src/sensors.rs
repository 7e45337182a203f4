//! (placeholder: sensors)
