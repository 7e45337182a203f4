//! How a run ended: completed, or early with a reason (docs/MODEL.md, "Run outcome").

use serde::{Deserialize, Serialize};

/// The end of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// The scenario's duration elapsed.
    Completed,
    /// The tilt exceeded the limit.
    TiltExceeded {
        /// When \[s\].
        t_s: f64,
        /// Tilt reached \[deg\].
        tilt_deg: f64,
        /// Limit \[deg\].
        limit_deg: f64,
    },
    /// The multirotor fell below the minimum altitude.
    FloorCrash {
        /// When \[s\].
        t_s: f64,
        /// Height of the multirotor's CoM \[m\].
        z_m: f64,
    },
    /// A state or command became NaN or infinite.
    NonFinite {
        /// When \[s\].
        t_s: f64,
        /// What was non-finite.
        what: String,
    },
    /// All rotors sat at a thrust limit for too long.
    ThrustSaturated {
        /// When \[s\].
        t_s: f64,
        /// For how long \[s\].
        duration_s: f64,
    },
    /// Contact was lost for too long after first contact.
    LostContact {
        /// When \[s\].
        t_s: f64,
        /// For how long \[s\].
        duration_s: f64,
    },
    /// After first contact the heading error exceeded the limit (the vehicle turned away).
    HeadingLost {
        /// When \[s\].
        t_s: f64,
        /// Heading error \[deg\].
        heading_error_deg: f64,
        /// Limit \[deg\].
        limit_deg: f64,
    },
    /// After first contact the pad went farther than the limit from the face or its reference.
    LeftSurface {
        /// When \[s\].
        t_s: f64,
        /// Distance \[m\].
        distance_m: f64,
        /// Limit \[m\].
        limit_m: f64,
    },
    /// The flight software failed: a controller outside Rust (the Python package's) raised or
    /// returned a command that cannot be flown (wrong size, not finite).
    ControllerFailed {
        /// When \[s\].
        t_s: f64,
        /// What it said.
        error: String,
    },
}

impl Outcome {
    /// Whether the run went the full duration.
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }

    /// `"completed"`, or a human reason such as `"tilt 71.2 deg over the 70 deg limit at t = 3.41 s"`.
    pub fn reason(&self) -> String {
        match self {
            Outcome::Completed => "completed".into(),
            Outcome::TiltExceeded { t_s, tilt_deg, limit_deg } => {
                format!("tilt {tilt_deg:.1} deg over the {limit_deg} deg limit at t = {t_s:.2} s")
            }
            Outcome::FloorCrash { t_s, z_m } => {
                format!("crashed into the floor (z = {z_m:.3} m) at t = {t_s:.2} s")
            }
            Outcome::NonFinite { t_s, what } => format!("non-finite {what} at t = {t_s:.3} s"),
            Outcome::ThrustSaturated { t_s, duration_s } => {
                format!("thrust saturated for {duration_s:.2} s at t = {t_s:.2} s")
            }
            Outcome::LostContact { t_s, duration_s } => {
                format!("lost contact for {duration_s:.2} s at t = {t_s:.2} s")
            }
            Outcome::HeadingLost { t_s, heading_error_deg, limit_deg } => format!(
                "heading lost: {heading_error_deg:.1} deg off the structure (limit {limit_deg} deg) at t = {t_s:.2} s"
            ),
            Outcome::LeftSurface { t_s, distance_m, limit_m } => format!(
                "left the surface: pad {distance_m:.2} m away (limit {limit_m} m) at t = {t_s:.2} s"
            ),
            Outcome::ControllerFailed { t_s, error } => {
                format!("controller failed at t = {t_s:.3} s: {error}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_are_human_and_completed_is_literal() {
        assert_eq!(Outcome::Completed.reason(), "completed");
        let o = Outcome::TiltExceeded { t_s: 3.414, tilt_deg: 71.23, limit_deg: 70.0 };
        assert_eq!(o.reason(), "tilt 71.2 deg over the 70 deg limit at t = 3.41 s");
        assert!(!o.is_completed());
        let o = Outcome::LeftSurface { t_s: 4.0, distance_m: 0.61, limit_m: 0.5 };
        assert_eq!(o.reason(), "left the surface: pad 0.61 m away (limit 0.5 m) at t = 4.00 s");
        let o = Outcome::HeadingLost { t_s: 4.0, heading_error_deg: 46.0, limit_deg: 45.0 };
        assert!(o.reason().starts_with("heading lost: 46.0 deg"));
    }
}
