//! (placeholder: integrator)
