//! The robot TOML file format (serde, `deny_unknown_fields`): what a user writes.
//!
//! Validated into [`crate::RobotParams`] by [`crate::params`]. Units are in the field names.

use serde::Deserialize;

/// Fields renamed to the one spelling of units (`_rad_s`, `_n_m`, docs/CHANGELOG.md), as
/// `(old, new)`: the old name is still read (a serde alias) and `uam check` notes it.
pub const RENAMED_FIELDS: [(&str, &str); 4] = [
    ("thrust_coefficient_n_per_radps2", "thrust_coefficient_n_s2_per_rad2"),
    ("velocity_gain_nm_s_per_rad", "velocity_gain_n_m_s_per_rad"),
    ("torque_limit_nm", "torque_limit_n_m"),
    ("speed_limit_radps", "speed_limit_rad_s"),
];

/// A whole robot file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Robot name.
    pub name: String,
    /// Optional URDF file (relative to the TOML file) giving the body tree instead of
    /// `[base]` and `[[joints]]`. Its root link is the floating base.
    #[serde(default)]
    pub urdf: Option<String>,
    /// The multirotor base (absent when `urdf` is given).
    #[serde(default)]
    pub base: Option<BaseFile>,
    /// The arm joints, base to tip (absent when `urdf` is given).
    #[serde(default)]
    pub joints: Option<Vec<JointFile>>,
    /// Rotors.
    pub rotors: Vec<RotorFile>,
    /// One servo per joint, in joint order.
    #[serde(default)]
    pub servos: Vec<ServoFile>,
    /// End-effector pad.
    pub end_effector: EndEffectorFile,
}

/// Rotational inertia about the centre of mass, in the link frame [kg m^2].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaFile {
    /// I_xx.
    pub xx: f64,
    /// I_yy.
    pub yy: f64,
    /// I_zz.
    pub zz: f64,
    /// I_xy.
    #[serde(default)]
    pub xy: f64,
    /// I_xz.
    #[serde(default)]
    pub xz: f64,
    /// I_yz.
    #[serde(default)]
    pub yz: f64,
}

/// The multirotor base: its frame B has its origin at the base's centre of mass.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Mass \[kg\].
    pub mass_kg: f64,
    /// Inertia about the centre of mass in B [kg m^2].
    pub inertia_kg_m2: InertiaFile,
}

/// A link's inertial properties, in the link (child joint) frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    /// Mass \[kg\].
    pub mass_kg: f64,
    /// Centre of mass in the link frame \[m\].
    pub com_m: [f64; 3],
    /// Inertia about the centre of mass, link axes [kg m^2].
    pub inertia_kg_m2: InertiaFile,
}

/// A revolute joint and the link it moves.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// Joint name.
    pub name: String,
    /// Joint origin in the parent link frame \[m\].
    pub origin_xyz_m: [f64; 3],
    /// Joint origin orientation, URDF roll-pitch-yaw \[rad\].
    #[serde(default)]
    pub origin_rpy_rad: [f64; 3],
    /// Rotation axis in the joint frame (normalized on load; must not be zero).
    pub axis: [f64; 3],
    /// The link the joint moves.
    pub link: LinkFile,
}

/// Spin direction seen from above (from +z_B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpinFile {
    /// Counter-clockwise: reaction torque on the body along -z_B.
    Ccw,
    /// Clockwise: reaction torque on the body along +z_B.
    Cw,
}

/// A rotor.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFile {
    /// Rotor hub position in B \[m\].
    pub position_m: [f64; 3],
    /// Spin direction seen from above.
    pub spin: SpinFile,
    /// Thrust coefficient k_f in f = k_f w^2 [N/(rad/s)^2].
    #[serde(alias = "thrust_coefficient_n_per_radps2")]
    pub thrust_coefficient_n_s2_per_rad2: f64,
    /// Drag torque to thrust ratio k_m/k_f \[m\].
    pub drag_to_thrust_m: f64,
    /// Lowest thrust \[N\].
    pub thrust_min_n: f64,
    /// Highest thrust \[N\].
    pub thrust_max_n: f64,
    /// First-order lag time constant of the rotor speed \[s\].
    pub time_constant_s: f64,
}

/// A joint servo: cascaded position (P) and velocity (P) loop with torque and speed limits.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoFile {
    /// Position loop gain: commanded rate per rad of error [1/s].
    pub position_gain_per_s: f64,
    /// Velocity loop gain [N m s/rad].
    #[serde(alias = "velocity_gain_nm_s_per_rad")]
    pub velocity_gain_n_m_s_per_rad: f64,
    /// Torque limit (stall torque) [N m].
    #[serde(alias = "torque_limit_nm")]
    pub torque_limit_n_m: f64,
    /// Speed limit [rad/s].
    #[serde(alias = "speed_limit_radps")]
    pub speed_limit_rad_s: f64,
    /// Reflected inertia of the servo's motor rotor through its gearbox (`armature`, as Pinocchio
    /// and MuJoCo call it) [kg m^2], added to the joint's diagonal of the mass matrix. Default 0.
    #[serde(default)]
    pub armature_kg_m2: f64,
}

/// The end-effector pad.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndEffectorFile {
    /// Link carrying the pad (0 = base, i = after joint i).
    pub link: usize,
    /// Pad centre in that link's frame \[m\].
    pub offset_m: [f64; 3],
    /// Pad radius \[m\].
    pub pad_radius_m: f64,
}
