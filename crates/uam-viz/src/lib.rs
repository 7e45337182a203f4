//! Visualization of `uam` runs and sweeps: the run figure (`figure.png/.svg`), the sweep figures
//! (`success`, `plot`), the animation (`animation.gif`), the scene geometry they share and, with the
//! `rerun` feature, 3-D recordings for the Rerun viewer (docs/VISUALIZATION.md).
//!
//! Every function takes data (a [`uam_run::RunLog`], sweep groups, scene parameters) and paths and
//! returns a message on error; the `uam` command line parses arguments and maps the errors.

pub mod animate;
pub mod compare;
pub mod figure;
pub mod plot;
#[cfg(feature = "rerun")]
pub mod record;
pub mod scene;
pub mod spread;
pub mod topview;
