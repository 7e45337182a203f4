//! The scenario's `[structure]` section: which structure, its geometry and mass, and the overrides
//! of its shared calibration (`[structure.physics]`), read and validated here so that a new kind of
//! structure is a change of this crate only (docs/ARCHITECTURE.md, "Add a structure").
//!
//! ```toml
//! [structure]
//! kind = "cart"                 # the tag: "wall" | "cart" | "door" | "box"
//! mass_kg = 42.0                # the kind's own section (CartSection)
//! position_m = [1.0, 0.0]
//! [structure.physics]           # optional: any other field of CartParams
//! mu_static = 0.06
//! ```
//!
//! Errors ([`SectionError`]) name the section's own fields (`mass_kg`, `physics.mu_static`,
//! `position_m[0]`); the runner prefixes the file's `structure.`.

use super::{BoxSection, CartSection, DoorSection, StructureParams, WallSection};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The scenario's `[structure]` section, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum StructureSection {
    /// `kind = "wall"`.
    Wall(WallSection),
    /// `kind = "cart"`.
    Cart(CartSection),
    /// `kind = "door"`.
    Door(DoorSection),
    /// `kind = "box"`.
    Box(BoxSection),
}

/// A problem with the `[structure]` section.
#[derive(Debug, Clone)]
pub enum SectionError {
    /// A field of the section: its path relative to the section (`mass_kg`, `position_m[0]`,
    /// `physics.mu_static`; empty for the section itself), what is wrong and what is allowed.
    Field {
        /// Path relative to the section; empty: the section itself.
        field: String,
        /// What is wrong (`got -1`).
        problem: String,
        /// What is allowed.
        allowed: String,
    },
    /// `physics` is not a set of the kind's parameters (an unknown key, a wrong type): the TOML
    /// text it was read from (generated from the table, not the user's file) and the parser's
    /// error, which names the key by its line in `text`.
    Physics {
        /// The generated TOML text of the `physics` table.
        text: String,
        /// The parser's error on `text`.
        error: toml::de::Error,
    },
}

impl SectionError {
    fn field(
        field: impl Into<String>,
        problem: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        SectionError::Field {
            field: field.into(),
            problem: problem.into(),
            allowed: allowed.into(),
        }
    }
}

impl StructureSection {
    /// The kind's name, the tag in files and `summary.json`'s `structure`: `"wall"`, `"cart"`,
    /// `"door"`, `"box"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Wall(_) => "wall",
            Self::Cart(_) => "cart",
            Self::Door(_) => "door",
            Self::Box(_) => "box",
        }
    }

    /// The section's own values (a cart's mass, a door's lever arm), every problem.
    pub fn check_values(&self) -> Vec<SectionError> {
        let mut errs = Vec::new();
        match self {
            Self::Wall(w) => w.check_values(&mut errs),
            Self::Cart(c) => c.check_values(&mut errs),
            Self::Door(d) => d.check_values(&mut errs),
            Self::Box(b) => b.check_values(&mut errs),
        }
        errs
    }

    /// The geometry's finiteness: an error naming the section itself if a position is not finite.
    pub fn check_geometry(&self) -> Option<SectionError> {
        let finite = match self {
            Self::Wall(w) => w.geometry_is_finite(),
            Self::Cart(c) => c.geometry_is_finite(),
            Self::Door(d) => d.geometry_is_finite(),
            Self::Box(b) => b.geometry_is_finite(),
        };
        (!finite).then(|| SectionError::field("", "non-finite position", "finite numbers in m"))
    }

    /// The structure's parameters: the shared calibration (the kind's `Default`) with the
    /// section's geometry and mass and the `physics` overrides, validated. Errors: a `physics` key
    /// the section sets itself, an unknown key or a wrong type, a value out of range (named
    /// `physics.<field>`, or the section's own `<field>`).
    pub fn params(&self) -> Result<StructureParams, SectionError> {
        let (p, own) = match self {
            Self::Wall(w) => (StructureParams::Wall(w.params(&w.physics)?), WallSection::OWN),
            Self::Cart(c) => (StructureParams::Cart(c.params(&c.physics)?), CartSection::OWN),
            Self::Door(d) => (StructureParams::Door(d.params(&d.physics)?), DoorSection::OWN),
            Self::Box(b) => (StructureParams::Box(b.params(&b.physics)?), BoxSection::OWN),
        };
        p.validate().map_err(|e| {
            let leaf = e.field.split('[').next().unwrap_or(&e.field);
            let field =
                if own.contains(&leaf) { e.field.clone() } else { format!("physics.{}", e.field) };
            SectionError::field(field, format!("got {}", e.value), e.allowed)
        })?;
        Ok(p)
    }

    /// [`Self::params`] for a validated section; if its `physics` overrides are invalid, the shared
    /// calibration without them ([`Self::params`] reports them).
    pub fn params_or_defaults(&self) -> StructureParams {
        self.params().unwrap_or_else(|_| {
            let p = match self {
                Self::Wall(w) => w.params(&None).map(StructureParams::Wall),
                Self::Cart(c) => c.params(&None).map(StructureParams::Cart),
                Self::Door(d) => d.params(&None).map(StructureParams::Door),
                Self::Box(b) => b.params(&None).map(StructureParams::Box),
            };
            p.unwrap_or_else(|_| unreachable!("the defaults need no decoding"))
        })
    }
}

/// `value` in `(0, max]`, else an error naming `field` (`got <value>`, `a number in (0, max] unit`).
pub(crate) fn positive_at_most(
    errs: &mut Vec<SectionError>,
    field: &str,
    value: f64,
    max: f64,
    unit: &str,
) {
    if !(value.is_finite() && value > 0.0 && value <= max) {
        errs.push(SectionError::field(
            field,
            format!("got {value}"),
            format!("a number in (0, {max}] {unit}"),
        ));
    }
}

/// Whether every coordinate is finite.
pub(crate) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The kind's defaults (its shared calibration) with the `physics` overrides: a key of `own` (set
/// by the section itself) is an error naming `physics.<key>`; an unknown key or a wrong type is a
/// [`SectionError::Physics`].
pub(crate) fn physics_over_defaults<T: DeserializeOwned + Default>(
    physics: &Option<toml::Table>,
    own: &[&str],
) -> Result<T, SectionError> {
    let Some(t) = physics else { return Ok(T::default()) };
    if let Some(k) = own.iter().find(|k| t.contains_key(**k)) {
        return Err(SectionError::field(
            format!("physics.{k}"),
            "set in [structure] itself",
            format!("structure.{k}"),
        ));
    }
    let text = toml::to_string(t).map_err(|e| SectionError::field("physics", e.to_string(), ""))?;
    toml::from_str::<T>(&text).map_err(|error| SectionError::Physics { text, error })
}
