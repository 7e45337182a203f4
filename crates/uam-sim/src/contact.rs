//! (placeholder: contact)
