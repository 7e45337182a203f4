//! A static wall: an immovable vertical rectangular face (the paper's preliminary experiment).

#![allow(non_snake_case)]

use super::horizontal;
use super::section::{SectionError, finite, physics_over_defaults};
use crate::contact::Face;
use crate::error::{ParamError, check_range};
use serde::{Deserialize, Serialize};

/// The scenario's `[structure]` section of a wall (`kind = "wall"`): a static, immovable vertical
/// wall facing -x (towards the vehicle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSection {
    /// Centre of the face in W \[m\].
    pub center_m: [f64; 3],
    /// Overrides of the shared calibration of this structure's physics (`[structure.physics]`):
    /// any field of [`WallParams`] (`normal_yaw_rad`, `half_width_m`, `half_height_m`) except the
    /// ones set above. Absent: the shared calibration (the paper's five scenarios use none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<toml::Table>,
}

impl WallSection {
    /// The fields the section sets itself (not allowed in `physics`).
    pub const OWN: &'static [&'static str] = &["center_m"];

    /// The section's own values (the centre's range is [`WallParams::validate`]'s).
    pub fn check_values(&self, _errs: &mut Vec<SectionError>) {}

    /// Whether the geometry is finite.
    pub fn geometry_is_finite(&self) -> bool {
        finite(&self.center_m)
    }

    /// The shared calibration with the section's centre and the `physics` overrides (not
    /// validated here: [`super::StructureSection::params`] does).
    pub fn params(&self, physics: &Option<toml::Table>) -> Result<WallParams, SectionError> {
        Ok(WallParams { center_m: self.center_m, ..physics_over_defaults(physics, Self::OWN)? })
    }
}

/// Parameters of a static wall (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallParams {
    /// Centre of the face, world frame \[m\].
    pub center_m: [f64; 3],
    /// Yaw of the face's outward normal (toward the vehicle) from +x \[rad\].
    pub normal_yaw_rad: f64,
    /// Half width of the face (horizontal) \[m\].
    pub half_width_m: f64,
    /// Half height of the face (vertical) \[m\].
    pub half_height_m: f64,
}

impl Default for WallParams {
    /// A 2 m x 2 m face at x = 1.5 m facing -x, centred 1 m above the floor.
    fn default() -> Self {
        Self {
            center_m: [1.5, 0.0, 1.0],
            normal_yaw_rad: core::f64::consts::PI,
            half_width_m: 1.0,
            half_height_m: 1.0,
        }
    }
}

impl WallParams {
    /// Check every field; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in [("center_m[0]", self.center_m[0]), ("center_m[1]", self.center_m[1])]
        {
            check_range(field, value, -1.0e3, 1.0e3, "finite, in [-1000, 1000] m")?;
        }
        check_range(
            "center_m[2]",
            self.center_m[2],
            0.0,
            100.0,
            "finite, in [0, 100] m (above the floor)",
        )?;
        check_range(
            "normal_yaw_rad",
            self.normal_yaw_rad,
            -10.0,
            10.0,
            "finite, in [-10, 10] rad",
        )?;
        check_range("half_width_m", self.half_width_m, 0.01, 100.0, "finite, in [0.01, 100] m")?;
        check_range("half_height_m", self.half_height_m, 0.01, 100.0, "finite, in [0.01, 100] m")
    }

    /// The wall's face (constant).
    pub fn face(&self) -> Face {
        let normal_W = horizontal(self.normal_yaw_rad);
        Face {
            center_W: self.center_m.into(),
            normal_W,
            tangent_W: nalgebra::Vector3::z().cross(&normal_W),
            half_width_m: self.half_width_m,
            half_height_m: self.half_height_m,
        }
    }
}
