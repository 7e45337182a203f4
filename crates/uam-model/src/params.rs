//! Validated, read-only robot parameters ([`RobotParams`]) built from a robot TOML or a URDF.
//!
//! Body indices: 0 is the floating base (frame B, origin at the multirotor's centre of mass for a
//! robot TOML; the root link frame for a URDF), body i >= 1 is the link moved by joint i. Joint i's
//! frame is body i's frame; its pose in body i-1 is `origin * Rot(axis, q_i)` (as in URDF).

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::elementary_arm::ElementaryArm;
use crate::error::ModelError;
use crate::joint_inertia::JointInertia;
use crate::kinematics::JointRotation;
use crate::robot_file::{EndEffectorFile, InertiaFile, RobotFile, RotorFile, ServoFile, SpinFile};
use crate::spatial::{Inertia, Placement};

/// Largest number of arm joints (fixed-size storage; nv <= 12).
pub const MAX_JOINTS: usize = 6;
/// Largest number of bodies (base + links).
pub const MAX_BODIES: usize = MAX_JOINTS + 1;
/// Largest generalized velocity dimension, 6 + [`MAX_JOINTS`].
pub const MAX_NV: usize = 6 + MAX_JOINTS;
/// Largest generalized position dimension, 7 + [`MAX_JOINTS`].
pub const MAX_NQ: usize = 7 + MAX_JOINTS;
/// Largest number of rotors.
pub const MAX_ROTORS: usize = 8;
/// Standard gravity, along -z of the world (ENU) frame [m/s^2] (Pinocchio's default too).
pub const GRAVITY_M_S2: f64 = 9.81;

/// Rotor spin direction seen from above (+z_B).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise: drag (reaction) torque on the body along -z_B.
    Ccw,
    /// Clockwise: drag torque along +z_B.
    Cw,
}

impl Spin {
    /// Sign of the drag torque on the body along z_B: -1 for ccw, +1 for cw.
    #[inline]
    pub fn drag_sign(self) -> f64 {
        match self {
            Spin::Ccw => -1.0,
            Spin::Cw => 1.0,
        }
    }
}

/// A rotor: thrust `f = k_f w^2` along +z_B at `position_B_m`, drag torque `spin.drag_sign() *
/// drag_to_thrust_m * f` along z_B, rotor speed with a first-order lag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorParams {
    /// Hub position in B \[m\].
    pub position_B_m: Vector3<f64>,
    /// Spin direction.
    pub spin: Spin,
    /// Thrust coefficient k_f [N/(rad/s)^2].
    pub k_f: f64,
    /// k_m / k_f \[m\].
    pub drag_to_thrust_m: f64,
    /// Lowest thrust \[N\].
    pub thrust_min_n: f64,
    /// Highest thrust \[N\].
    pub thrust_max_n: f64,
    /// Rotor-speed lag time constant \[s\].
    pub time_constant_s: f64,
}

/// A joint servo: `w_cmd = clamp(k_p (q_ref - q), +-speed_limit)`,
/// `tau = clamp(k_v (w_cmd - q_dot), +-torque_limit)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoParams {
    /// Position loop gain k_p [1/s].
    pub position_gain_per_s: f64,
    /// Velocity loop gain k_v [N m s/rad].
    pub velocity_gain_n_m_s_per_rad: f64,
    /// Torque limit [N m].
    pub torque_limit_n_m: f64,
    /// Speed limit [rad/s].
    pub speed_limit_rad_s: f64,
    /// Reflected motor-rotor inertia through the gearbox [kg m^2] (`armature`): it adds to the
    /// joint's diagonal entry of `M` and sets how fast the servo loop can act on a light link.
    pub armature_kg_m2: f64,
}

/// Armature of the default servo [kg m^2]: an XM430's motor rotor (about 4e-8 kg m^2, est.)
/// reflected through its 353.5:1 gearbox.
pub const DEFAULT_SERVO_ARMATURE_KG_M2: f64 = 0.005;

impl Default for ServoParams {
    /// Dynamixel XM430-W350-like defaults (stall 4.1 N m, 4.8 rad/s no-load speed, velocity gain
    /// = stall torque / no-load speed, armature [`DEFAULT_SERVO_ARMATURE_KG_M2`]).
    fn default() -> Self {
        Self {
            position_gain_per_s: 50.0,
            velocity_gain_n_m_s_per_rad: 0.85,
            torque_limit_n_m: 4.1,
            speed_limit_rad_s: 4.8,
            armature_kg_m2: DEFAULT_SERVO_ARMATURE_KG_M2,
        }
    }
}

/// The end-effector pad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndEffectorParams {
    /// Body carrying the pad (0 = base).
    pub link: usize,
    /// Pad centre in that body's frame \[m\].
    pub offset_m: Vector3<f64>,
    /// Pad radius \[m\].
    pub pad_radius_m: f64,
}

/// A revolute joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointParams {
    /// Name.
    pub name: String,
    /// Joint frame at q = 0 in the parent body's frame.
    pub origin: Placement,
    /// Unit rotation axis in the joint frame.
    pub axis: Vector3<f64>,
}

/// Validated, read-only robot parameters. Build with [`RobotParams::from_file`] or
/// [`RobotParams::from_toml_str`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParams {
    name: String,
    n_joints: usize,
    /// Body inertias about each body's frame origin (fixed size, first `n_joints + 1` used).
    bodies: [Inertia; MAX_BODIES],
    /// Joint i+1 in slot i.
    joints: Vec<JointParams>,
    origins: [Placement; MAX_JOINTS],
    axes: [Vector3<f64>; MAX_JOINTS],
    /// Joint rotations in the parent split for evaluation (from `origins` and `axes`).
    joint_rotations: [JointRotation; MAX_JOINTS],
    /// Body k+1's inertia in body k's frame split for evaluation (from `bodies`, `origins` and
    /// `axes`).
    joint_inertias: [JointInertia; MAX_JOINTS],
    /// The constants of the written-out dynamics of a two-joint arm about elementary axes with
    /// identity origin rotations (`None` for any other robot).
    elementary_arm: Option<ElementaryArm>,
    rotors: Vec<RotorParams>,
    servos: Vec<ServoParams>,
    end_effector: EndEffectorParams,
}

fn finite3(file: &str, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, ModelError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(ModelError::new(file, field, "not finite", Some("finite numbers")))
    }
}

fn check_range(
    file: &str,
    field: &str,
    x: f64,
    lo: f64,
    hi: f64,
    allowed: &str,
) -> Result<f64, ModelError> {
    if x.is_finite() && x >= lo && x <= hi {
        Ok(x)
    } else {
        Err(ModelError::new(file, field, format!("{x} is out of range"), Some(allowed)))
    }
}

fn positive(file: &str, field: &str, x: f64) -> Result<f64, ModelError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::new(
            file,
            field,
            format!("{x} is not a positive finite number"),
            Some("> 0"),
        ))
    }
}

/// Checks a rotational inertia about the centre of mass: finite, symmetric, positive definite
/// principal moments that satisfy the triangle inequality.
pub(crate) fn check_inertia(file: &str, field: &str, i: &Matrix3<f64>) -> Result<(), ModelError> {
    if !i.iter().all(|x| x.is_finite()) {
        return Err(ModelError::new(file, field, "not finite", Some("finite numbers")));
    }
    let scale = i.norm().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).norm() > 1e-12 * scale {
        return Err(ModelError::new(file, field, "not symmetric", Some("a symmetric matrix")));
    }
    let e = i.symmetric_eigenvalues();
    let (a, b, c) = (e[0], e[1], e[2]);
    if a <= 0.0 || b <= 0.0 || c <= 0.0 {
        return Err(ModelError::new(
            file,
            field,
            format!("not positive definite (principal moments {a:.3e}, {b:.3e}, {c:.3e})"),
            Some("positive principal moments"),
        ));
    }
    let tol = 1e-12 * (a + b + c);
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(ModelError::new(
            file,
            field,
            format!("principal moments {a:.3e}, {b:.3e}, {c:.3e} break the triangle inequality"),
            Some("each principal moment <= the sum of the other two"),
        ));
    }
    Ok(())
}

fn inertia_matrix(i: &InertiaFile) -> Matrix3<f64> {
    Matrix3::new(i.xx, i.xy, i.xz, i.xy, i.yy, i.yz, i.xz, i.yz, i.zz)
}

/// The field path of a toml parse error: the last `[table]` header at or before the error.
fn toml_error(file: &str, text: &str, e: &toml::de::Error) -> ModelError {
    let mut field = String::from("(file)");
    if let Some(span) = e.span() {
        // Up to the end of the line the error starts on (it may start on a `[[table]]` header).
        let start = span.start.min(text.len());
        let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let upto = &text[..end];
        let mut counts: Vec<(String, usize)> = Vec::new();
        for line in upto.lines() {
            let t = line.trim();
            if let Some(inner) = t.strip_prefix("[[").and_then(|s| s.split("]]").next()) {
                let name = inner.trim().to_string();
                let k = match counts.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, c)) => {
                        *c += 1;
                        *c - 1
                    }
                    None => {
                        counts.push((name.clone(), 1));
                        0
                    }
                };
                field = format!("{name}[{k}]");
            } else if let Some(inner) = t.strip_prefix('[').and_then(|s| s.split(']').next()) {
                let name = inner.trim().to_string();
                // A sub-table of an array-of-tables entry (`[joints.link]`) keeps the entry index.
                field = match counts.iter().find(|(n, _)| name.starts_with(&format!("{n}."))) {
                    Some((n, c)) => format!("{n}[{}]{}", c - 1, &name[n.len()..]),
                    None => name,
                };
            }
        }
    }
    let line_idx = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count());
    let msg = e.message().trim();
    // The key on the error's line (a value's error), as the scenario's errors name it; serde
    // names the key itself for unknown and missing fields.
    let named = (msg.starts_with("unknown field") || msg.starts_with("missing field"))
        .then(|| msg.split('`').nth(1).map(str::to_string))
        .flatten();
    let key = named.or_else(|| {
        let l = text.lines().nth(line_idx?)?;
        if l.trim_start().starts_with('[') {
            return None;
        }
        let k = l.split('=').next()?.trim().trim_matches('"');
        (!k.is_empty()).then(|| k.to_string())
    });
    if let Some(k) = key {
        field = if field == "(file)" { k } else { format!("{field}.{k}") };
    }
    let (problem, allowed) = crate::error::toml_message(msg);
    let problem = match line_idx {
        Some(l) => format!("{problem} (line {})", l + 1),
        None => problem,
    };
    ModelError::new(file, field, problem, (!allowed.is_empty()).then_some(allowed.as_str()))
}

impl RobotParams {
    /// Loads a robot TOML, or a `.urdf` file (whose root link is the floating base; no rotors,
    /// default servos but with armature 0, since a URDF declares none and Pinocchio and MuJoCo
    /// read 0; the end-effector at the last link's origin with zero radius).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let is_urdf = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if is_urdf {
            let tree = crate::urdf::load_urdf(path)?;
            let n = tree.joints.len();
            let ee = EndEffectorFile { link: n, offset_m: [0.0; 3], pad_radius_m: 0.0 };
            let servo = ServoParams { armature_kg_m2: 0.0, ..ServoParams::default() };
            return Self::assemble(&file, tree, &[], &vec![servo; n], ee);
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::new(&file, "(file)", format!("cannot read: {e}"), None))?;
        Self::from_toml_str_in(&text, &file, path.parent())
    }

    /// Parses a robot TOML held in memory (a `urdf` it names is resolved against the current
    /// directory). Errors name the file as `<string>`.
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        Self::from_toml_str_in(text, "<string>", None)
    }

    fn from_toml_str_in(text: &str, file: &str, dir: Option<&Path>) -> Result<Self, ModelError> {
        let rf: RobotFile = toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        let mut tree = match (&rf.urdf, &rf.base, &rf.joints) {
            (Some(u), None, None) => {
                let p = dir.map(|d| d.join(u)).unwrap_or_else(|| u.into());
                crate::urdf::load_urdf(&p).map_err(|mut e| {
                    e.field = format!("urdf ({}): {}", e.file, e.field);
                    e.file = file.to_string();
                    e
                })?
            }
            (None, Some(base), joints) => {
                let mut t = BodyTree::default();
                positive(file, "base.mass_kg", base.mass_kg)?;
                let ib = inertia_matrix(&base.inertia_kg_m2);
                check_inertia(file, "base.inertia_kg_m2", &ib)?;
                t.bodies.push(Inertia::from_com(base.mass_kg, Vector3::zeros(), ib));
                for (k, j) in joints.iter().flatten().enumerate() {
                    let f = |s: &str| format!("joints[{k}].{s}");
                    let xyz = finite3(file, &f("origin_xyz_m"), j.origin_xyz_m)?;
                    let rpy = finite3(file, &f("origin_rpy_rad"), j.origin_rpy_rad)?;
                    let axis = finite3(file, &f("axis"), j.axis)?;
                    let axis = axis.try_normalize(1e-9).ok_or_else(|| {
                        ModelError::new(
                            file,
                            f("axis"),
                            "has zero length",
                            Some("a non-zero vector"),
                        )
                    })?;
                    let m = positive(file, &f("link.mass_kg"), j.link.mass_kg)?;
                    let c = finite3(file, &f("link.com_m"), j.link.com_m)?;
                    let il = inertia_matrix(&j.link.inertia_kg_m2);
                    check_inertia(file, &f("link.inertia_kg_m2"), &il)?;
                    t.joints.push(JointParams {
                        name: j.name.clone(),
                        origin: Placement {
                            rot: Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z).into_inner(),
                            pos: xyz,
                        },
                        axis,
                    });
                    t.bodies.push(Inertia::from_com(m, c, il));
                }
                t
            }
            (Some(_), _, _) => {
                return Err(ModelError::new(
                    file,
                    "urdf",
                    "given together with [base] or [[joints]]",
                    Some("either `urdf` or `[base]` + `[[joints]]`"),
                ));
            }
            (None, None, _) => {
                return Err(ModelError::new(
                    file,
                    "base",
                    "missing",
                    Some("a [base] table, or `urdf = \"file.urdf\"`"),
                ));
            }
        };
        tree.name = rf.name.clone();
        let n = tree.joints.len();
        let servos = if rf.servos.is_empty() && n > 0 {
            return Err(ModelError::new(
                file,
                "servos",
                format!("missing: {n} joints need {n} [[servos]]"),
                Some("one [[servos]] table per joint"),
            ));
        } else {
            validate_servos(file, &rf.servos, n)?
        };
        Self::assemble(file, tree, &rf.rotors, &servos, rf.end_effector)
    }

    fn assemble(
        file: &str,
        tree: BodyTree,
        rotors: &[RotorFile],
        servos: &[ServoParams],
        ee: EndEffectorFile,
    ) -> Result<Self, ModelError> {
        let n = tree.joints.len();
        if n > MAX_JOINTS {
            return Err(ModelError::new(
                file,
                "joints",
                format!("{n} joints"),
                Some(&format!("at most {MAX_JOINTS} joints")),
            ));
        }
        if rotors.len() > MAX_ROTORS {
            return Err(ModelError::new(
                file,
                "rotors",
                format!("{} rotors", rotors.len()),
                Some(&format!("at most {MAX_ROTORS} rotors")),
            ));
        }
        let mut rs = Vec::with_capacity(rotors.len());
        for (k, r) in rotors.iter().enumerate() {
            let f = |s: &str| format!("rotors[{k}].{s}");
            let lo = check_range(file, &f("thrust_min_n"), r.thrust_min_n, 0.0, f64::MAX, ">= 0")?;
            let hi = positive(file, &f("thrust_max_n"), r.thrust_max_n)?;
            if hi <= lo {
                return Err(ModelError::new(
                    file,
                    f("thrust_max_n"),
                    "not above thrust_min_n",
                    Some("> thrust_min_n"),
                ));
            }
            rs.push(RotorParams {
                position_B_m: finite3(file, &f("position_m"), r.position_m)?,
                spin: match r.spin {
                    SpinFile::Ccw => Spin::Ccw,
                    SpinFile::Cw => Spin::Cw,
                },
                k_f: positive(
                    file,
                    &f("thrust_coefficient_n_s2_per_rad2"),
                    r.thrust_coefficient_n_s2_per_rad2,
                )?,
                drag_to_thrust_m: check_range(
                    file,
                    &f("drag_to_thrust_m"),
                    r.drag_to_thrust_m,
                    0.0,
                    1.0,
                    "0 to 1 m",
                )?,
                thrust_min_n: lo,
                thrust_max_n: hi,
                time_constant_s: positive(file, &f("time_constant_s"), r.time_constant_s)?,
            });
        }
        if ee.link > n {
            return Err(ModelError::new(
                file,
                "end_effector.link",
                format!("{} is not a body", ee.link),
                Some(&format!("0 (base) to {n}")),
            ));
        }
        let end_effector = EndEffectorParams {
            link: ee.link,
            offset_m: finite3(file, "end_effector.offset_m", ee.offset_m)?,
            pad_radius_m: check_range(
                file,
                "end_effector.pad_radius_m",
                ee.pad_radius_m,
                0.0,
                10.0,
                "0 to 10 m",
            )?,
        };
        let mut bodies = [Inertia::default(); MAX_BODIES];
        bodies[..=n].copy_from_slice(&tree.bodies);
        let mut origins = [Placement::default(); MAX_JOINTS];
        let mut axes = [Vector3::zeros(); MAX_JOINTS];
        let mut joint_rotations = [JointRotation::default(); MAX_JOINTS];
        for (k, j) in tree.joints.iter().enumerate() {
            origins[k] = j.origin;
            axes[k] = j.axis;
            joint_rotations[k] = JointRotation::new(&j.origin.rot, &j.axis);
        }
        let mut joint_inertias = [JointInertia::default(); MAX_JOINTS];
        for (k, j) in tree.joints.iter().enumerate() {
            joint_inertias[k] =
                JointInertia::new(&bodies[k + 1], &j.origin.rot, &j.origin.pos, &j.axis);
        }
        let elementary_arm = (n == 2)
            .then(|| {
                let arm = |k: usize| servos.get(k).map_or(0.0, |s| s.armature_kg_m2);
                ElementaryArm::new(&bodies[..3], &origins[..2], &axes[..2], [arm(0), arm(1)])
            })
            .flatten();
        Ok(Self {
            name: tree.name,
            n_joints: n,
            bodies,
            joints: tree.joints,
            origins,
            axes,
            joint_rotations,
            joint_inertias,
            elementary_arm,
            rotors: rs,
            servos: servos.to_vec(),
            end_effector,
        })
    }

    /// A one-line description for `uam check`: name, joints, dimensions, mass, rotors and the
    /// thrust-to-weight ratio, the end-effector body.
    pub fn summary(&self) -> String {
        let max_thrust: f64 = self.rotors.iter().map(|r| r.thrust_max_n).sum();
        let weight = self.total_mass_kg() * GRAVITY_M_S2;
        format!(
            "{}: {} joints (nq {}, nv {}), total mass {:.3} kg, {} rotors (max thrust {:.1} N, thrust/weight {:.2}), end-effector on body {} (pad radius {} m)",
            self.name,
            self.n_joints,
            self.nq(),
            self.nv(),
            self.total_mass_kg(),
            self.rotors.len(),
            max_thrust,
            max_thrust / weight,
            self.end_effector.link,
            self.end_effector.pad_radius_m
        )
    }

    /// Robot name.
    #[inline]
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of arm joints n.
    #[inline]
    pub fn n_joints(&self) -> usize {
        self.n_joints
    }
    /// Number of bodies, n + 1.
    #[inline]
    pub fn n_bodies(&self) -> usize {
        self.n_joints + 1
    }
    /// Generalized position dimension, 7 + n.
    #[inline]
    pub fn nq(&self) -> usize {
        7 + self.n_joints
    }
    /// Generalized velocity dimension, 6 + n.
    #[inline]
    pub fn nv(&self) -> usize {
        6 + self.n_joints
    }
    /// Inertia of body `i` about its frame origin, in its frame (0 = base).
    #[inline]
    pub fn body_inertia(&self, i: usize) -> &Inertia {
        &self.bodies[i]
    }
    /// Base mass \[kg\].
    #[inline]
    pub fn base_mass_kg(&self) -> f64 {
        self.bodies[0].mass_kg
    }
    /// Base inertia about its centre of mass, in B [kg m^2].
    pub fn base_inertia_kg_m2(&self) -> Matrix3<f64> {
        self.bodies[0].inertia_com_kg_m2().unwrap_or_else(Matrix3::zeros)
    }
    /// Total mass of base and links \[kg\].
    #[inline]
    pub fn total_mass_kg(&self) -> f64 {
        self.bodies[..self.n_bodies()].iter().map(|b| b.mass_kg).sum()
    }
    /// The joints, joint 1 first.
    #[inline]
    pub fn joints(&self) -> &[JointParams] {
        &self.joints
    }
    /// Joint origins (fixed-size, first n used), for the dynamics loops.
    pub(crate) fn origins(&self) -> &[Placement; MAX_JOINTS] {
        &self.origins
    }
    /// Joint axes (fixed-size, first n used).
    pub(crate) fn axes(&self) -> &[Vector3<f64>; MAX_JOINTS] {
        &self.axes
    }
    /// Joint rotations in the parent, split for evaluation (fixed-size, first n used).
    #[inline]
    pub(crate) fn joint_rotations(&self) -> &[JointRotation; MAX_JOINTS] {
        &self.joint_rotations
    }
    /// Body k+1's inertia in body k's frame as a function of joint k's angle (fixed-size, first n
    /// used).
    #[inline]
    pub(crate) fn joint_inertias(&self) -> &[JointInertia; MAX_JOINTS] {
        &self.joint_inertias
    }
    /// The constants of the written-out two-joint dynamics, for a robot it applies to.
    #[inline]
    pub(crate) fn elementary_arm(&self) -> Option<&ElementaryArm> {
        self.elementary_arm.as_ref()
    }
    /// Armature (reflected rotor inertia) of joint `k` (0-based) [kg m^2]; 0 without a servo.
    #[inline]
    pub fn armature_kg_m2(&self, k: usize) -> f64 {
        self.servos.get(k).map_or(0.0, |s| s.armature_kg_m2)
    }
    /// The rotors.
    #[inline]
    pub fn rotors(&self) -> &[RotorParams] {
        &self.rotors
    }
    /// The servos, one per joint.
    #[inline]
    pub fn servos(&self) -> &[ServoParams] {
        &self.servos
    }
    /// The end-effector pad.
    #[inline]
    pub fn end_effector(&self) -> &EndEffectorParams {
        &self.end_effector
    }
}

fn validate_servos(
    file: &str,
    servos: &[ServoFile],
    n: usize,
) -> Result<Vec<ServoParams>, ModelError> {
    if servos.len() != n {
        return Err(ModelError::new(
            file,
            "servos",
            format!("{} servos for {n} joints", servos.len()),
            Some("one [[servos]] table per joint"),
        ));
    }
    servos
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let f = |x: &str| format!("servos[{k}].{x}");
            Ok(ServoParams {
                position_gain_per_s: positive(
                    file,
                    &f("position_gain_per_s"),
                    s.position_gain_per_s,
                )?,
                velocity_gain_n_m_s_per_rad: positive(
                    file,
                    &f("velocity_gain_n_m_s_per_rad"),
                    s.velocity_gain_n_m_s_per_rad,
                )?,
                torque_limit_n_m: positive(file, &f("torque_limit_n_m"), s.torque_limit_n_m)?,
                speed_limit_rad_s: positive(file, &f("speed_limit_rad_s"), s.speed_limit_rad_s)?,
                armature_kg_m2: check_range(
                    file,
                    &f("armature_kg_m2"),
                    s.armature_kg_m2,
                    0.0,
                    1.0e3,
                    ">= 0 kg m^2",
                )?,
            })
        })
        .collect()
}

/// A body tree before validation of the rest of the robot: base inertia, then one body per joint.
#[derive(Debug, Clone, Default)]
pub(crate) struct BodyTree {
    pub name: String,
    pub bodies: Vec<Inertia>,
    pub joints: Vec<JointParams>,
}
