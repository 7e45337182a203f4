//! The 3-D scene of one logged sample, for the animation (`animation.gif`) and the Rerun recording.
//!
//! Everything is rebuilt from `log.csv` and the run's parameters (robot file, structure): the base
//! position is not logged, so it is recovered from the logged pad centre by the model's forward
//! kinematics, `p_WB = p_WE - R_WB p_BE(theta)`, with `R_WB` from the logged ZYX Euler angles (the
//! same decomposition the log was written with, so the pose is exact to rounding). The structure's
//! pose comes from its logged reference point and yaw. Frames: W is ENU, every vector here in W.

#![allow(non_snake_case)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use uam_model::{ConfigVector, Data, RobotParams, forward_kinematics};
use uam_run::LogRow;
use uam_run::estimator::wrap;
use uam_sim::contact::Face;
use uam_sim::structures::{StructureParams, StructureState};

/// An oriented box: centre, three unit axes (columns) and half extents \[m, W\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// Centre \[m, W\].
    pub center_W: Vector3<f64>,
    /// Orientation: columns are the box's axes in W (a rotation: right-handed).
    pub R_W: Matrix3<f64>,
    /// Half extents along the box's axes \[m\].
    pub half_m: Vector3<f64>,
}

impl OrientedBox {
    /// The eight corners, index bits (x, y, z) = (bit 0, bit 1, bit 2) with bit set for `+half`.
    pub fn corners_W(&self) -> [Vector3<f64>; 8] {
        core::array::from_fn(|i| {
            let s = |b: usize| if i & (1 << b) != 0 { 1.0 } else { -1.0 };
            self.center_W
                + self.R_W
                    * Vector3::new(s(0) * self.half_m.x, s(1) * self.half_m.y, s(2) * self.half_m.z)
        })
    }
    /// The twelve edges as corner index pairs.
    pub const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
}

/// What does not change during a run: the robot and the structure, and the scale of the forces.
#[derive(Debug, Clone)]
pub struct SceneParams {
    /// The simulated robot.
    pub robot: RobotParams,
    /// The structure.
    pub structure: StructureParams,
    /// Whole-vehicle mass m_c \[kg\]: the DOB's acceleration estimate times it is its force estimate.
    pub vehicle_mass_kg: f64,
    /// Radius drawn for each rotor disk \[m\]: 0.45 of the smallest hub-to-hub distance (the robot
    /// file has no propeller size).
    pub rotor_radius_m: f64,
}

impl SceneParams {
    /// From the robot and structure a run used.
    pub fn new(robot: RobotParams, structure: StructureParams) -> Self {
        let hubs: Vec<Vector3<f64>> = robot.rotors().iter().map(|r| r.position_B_m).collect();
        let mut d_min = f64::INFINITY;
        for i in 0..hubs.len() {
            for j in i + 1..hubs.len() {
                d_min = d_min.min((hubs[i] - hubs[j]).norm());
            }
        }
        let rotor_radius_m = if d_min.is_finite() && d_min > 0.0 { 0.45 * d_min } else { 0.1 };
        let vehicle_mass_kg = robot.total_mass_kg();
        Self { robot, structure, vehicle_mass_kg, rotor_radius_m }
    }
}

/// The scene at one logged sample \[m, N, W\].
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFrame {
    /// Simulated time \[s\].
    pub t_s: f64,
    /// Base (multirotor centre of mass) position \[m, W\].
    pub p_WB: Vector3<f64>,
    /// Base attitude `R_WB`.
    pub q_WB: UnitQuaternion<f64>,
    /// Rotor hubs \[m, W\].
    pub rotors_W: Vec<Vector3<f64>>,
    /// Arm chain: base origin, every joint's origin, then the pad centre \[m, W\].
    pub arm_W: Vec<Vector3<f64>>,
    /// Pad centre (the logged `p_e`) \[m, W\].
    pub pad_W: Vector3<f64>,
    /// Pad orientation (its link's) `R_WE`.
    pub R_WE: Matrix3<f64>,
    /// The structure's body: cart box, door slab or the wall behind its face.
    pub structure_box: OrientedBox,
    /// The structure's contact face.
    pub face: Face,
    /// The structure's pose (logged reference point and yaw).
    pub structure_pose: (Vector3<f64>, UnitQuaternion<f64>),
    /// True contact force on the pad (on the vehicle) \[N, W\].
    pub force_true_W: Vector3<f64>,
    /// The horizontal DOB's estimate of it, `m_c d_u_hat` \[N, W\] (zero without the DOB).
    pub force_estimate_W: Vector3<f64>,
    /// End-effector reference `p_e,r` \[m, W\].
    pub ee_ref_W: Vector3<f64>,
    /// Penetration delta of Algorithm 1 \[m\].
    pub delta_m: f64,
    /// Whether the pad touches the structure.
    pub in_contact: bool,
}

/// Scratch for [`scene_frame`] (the model's kinematics buffers).
#[derive(Debug, Clone, Default)]
pub struct SceneScratch {
    data: Data,
}

/// The structure's state from its logged pose (the estimator's own conversion).
fn structure_state(p: &StructureParams, r: &LogRow) -> StructureState {
    p.state_from_pose(
        &Vector3::new(r.structure_x_m, r.structure_y_m, 0.0),
        &UnitQuaternion::from_axis_angle(&Vector3::z_axis(), r.structure_yaw_rad),
    )
}

/// The structure's body box at a state (the simulator's `StructureParams::body_box_W`).
fn structure_box(p: &StructureParams, s: &StructureState) -> OrientedBox {
    let b = p.body_box_W(s);
    OrientedBox { center_W: b.center_W, R_W: b.R_W, half_m: b.half_m }
}

/// The scene at one log row.
pub fn scene_frame(p: &SceneParams, scratch: &mut SceneScratch, r: &LogRow) -> SceneFrame {
    let robot = &p.robot;
    let q_WB = UnitQuaternion::from_euler_angles(r.roll_rad, r.pitch_rad, r.yaw_rad);
    // Kinematics with the base at the origin, then shifted so the pad lands on the logged p_e.
    let mut q = ConfigVector::zeros();
    q[3] = q_WB.i;
    q[4] = q_WB.j;
    q[5] = q_WB.k;
    q[6] = q_WB.w;
    let joints = [r.theta1_rad, r.theta2_rad];
    for (k, th) in joints.iter().enumerate().take(robot.n_joints()) {
        q[7 + k] = *th;
    }
    let data = &mut scratch.data;
    forward_kinematics(robot, data, &q);
    let ee = robot.end_effector();
    let x_ee = data.link_pose_W(ee.link);
    let pad0 = x_ee.pos + x_ee.rot * ee.offset_m;
    let R_WE = x_ee.rot;
    let pad_W = Vector3::new(r.pe_x_m, r.pe_y_m, r.pe_z_m);
    let p_WB = pad_W - pad0;
    let R_WB = q_WB.to_rotation_matrix();
    let rotors_W = robot.rotors().iter().map(|ro| p_WB + R_WB * ro.position_B_m).collect();
    let mut arm_W: Vec<Vector3<f64>> =
        (0..=robot.n_joints()).map(|i| p_WB + data.link_pose_W(i).pos).collect();
    arm_W.push(pad_W);
    let s = structure_state(&p.structure, r);
    let face = p.structure.face(&s);
    let structure_box = structure_box(&p.structure, &s);
    let m = p.vehicle_mass_kg;
    SceneFrame {
        t_s: r.t_s,
        p_WB,
        q_WB,
        rotors_W,
        arm_W,
        pad_W,
        R_WE,
        structure_box,
        face,
        structure_pose: p.structure.pose_W(&s),
        force_true_W: Vector3::new(r.f_contact_x_n, r.f_contact_y_n, r.f_contact_z_n),
        force_estimate_W: Vector3::new(m * r.d_u_hat_x_m_s2, m * r.d_u_hat_y_m_s2, 0.0),
        ee_ref_W: Vector3::new(r.pe_ref_x_m, r.pe_ref_y_m, r.pe_ref_z_m),
        delta_m: r.delta_m,
        in_contact: r.in_contact != 0,
    }
}

/// Door opening angle \[rad\] of a frame's structure (0 for the others), for labels.
pub fn door_angle_rad(p: &StructureParams, frame: &SceneFrame) -> Option<f64> {
    match p {
        StructureParams::Door(d) => {
            let yaw = frame.structure_pose.1.euler_angles().2;
            Some(wrap(yaw - d.closed_yaw_rad))
        }
        _ => None,
    }
}

/// The four corners of a face, counter-clockwise seen from outside \[m, W\].
pub fn face_corners_W(f: &Face) -> [Vector3<f64>; 4] {
    let t = f.tangent_W * f.half_width_m;
    let b = f.normal_W.cross(&f.tangent_W) * f.half_height_m;
    [f.center_W - t - b, f.center_W + t - b, f.center_W + t + b, f.center_W - t + b]
}

/// A rotor disk of radius `r` at `hub` in the base's x-y plane, as `n` points \[m, W\].
pub fn rotor_disk_W(
    hub: &Vector3<f64>,
    q_WB: &UnitQuaternion<f64>,
    r: f64,
    n: usize,
) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            hub + q_WB * Vector3::new(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_run::estimator::euler_zyx;
    use uam_sim::structures::{CartParams, DoorParams};
    use uam_sim::vehicle::VehiclePlant;

    fn robot() -> RobotParams {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml");
        RobotParams::from_file(path).unwrap()
    }

    /// A log row written the way the runner writes it, from a plant state.
    fn row_from_state(plant: &mut VehiclePlant, s: &uam_sim::vehicle::VehicleState) -> LogRow {
        let e = euler_zyx(&s.attitude());
        let pad = plant.end_effector(s).p_WE;
        LogRow {
            pe_x_m: pad.x,
            pe_y_m: pad.y,
            pe_z_m: pad.z,
            roll_rad: e[0],
            pitch_rad: e[1],
            yaw_rad: e[2],
            theta1_rad: s.q[7],
            theta2_rad: s.q[8],
            ..LogRow::default()
        }
    }

    /// The base position and the rotor hubs recovered from a log row equal the plant's own, over
    /// poses with large tilts, yaws and joint angles.
    #[test]
    fn base_pose_is_recovered_from_the_logged_pad() {
        let robot = robot();
        let mut plant = VehiclePlant::new(robot.clone());
        let p = SceneParams::new(robot.clone(), StructureParams::Cart(CartParams::default()));
        let mut scratch = SceneScratch::default();
        for k in 0..50 {
            let a = k as f64;
            let p_WB = Vector3::new(0.3 * a.sin(), -1.0 + 0.05 * a, 1.0 + 0.2 * a.cos());
            let yaw = -3.0 + 0.12 * a;
            let (mut s, _) = plant.hover(p_WB, yaw, &[0.0; 2]).unwrap();
            let q_WB = UnitQuaternion::from_euler_angles(0.6 * (0.7 * a).sin(), 0.5 * a.cos(), yaw);
            s.q[3] = q_WB.i;
            s.q[4] = q_WB.j;
            s.q[5] = q_WB.k;
            s.q[6] = q_WB.w;
            s.q[7] = 0.9 * (1.3 * a).sin();
            s.q[8] = -1.2 * (0.4 * a).cos();
            let row = row_from_state(&mut plant, &s);
            let f = scene_frame(&p, &mut scratch, &row);
            assert!((f.p_WB - p_WB).norm() < 1e-12, "base {:?} vs {:?}", f.p_WB, p_WB);
            for (hub, ro) in f.rotors_W.iter().zip(robot.rotors()) {
                let expect = p_WB + q_WB * ro.position_B_m;
                assert!((hub - expect).norm() < 1e-12);
            }
            assert_eq!(f.arm_W.len(), 4);
            assert!((f.arm_W[0] - p_WB).norm() < 1e-12);
            // Joint 1 sits at its origin in B whatever the joint angles.
            let j1 = p_WB + q_WB * robot.joints()[0].origin.pos;
            assert!((f.arm_W[1] - j1).norm() < 1e-12);
            assert!(f.q_WB.angle_to(&q_WB) < 1e-9);
        }
    }

    /// The structure's body contains its face, and the face moves with the logged pose: a cart
    /// moved by 0.5 m moves its face by 0.5 m; a door turned by 90 deg turns its face normal.
    #[test]
    fn structure_box_and_face_follow_the_logged_pose() {
        let robot = robot();
        let cart = CartParams { position_m: [1.0, 0.0], ..CartParams::default() };
        let p = SceneParams::new(robot.clone(), StructureParams::Cart(cart.clone()));
        let mut scratch = SceneScratch::default();
        let r0 = LogRow { structure_x_m: 1.0, ..LogRow::default() };
        let r1 = LogRow { structure_x_m: 1.5, ..LogRow::default() };
        let f0 = scene_frame(&p, &mut scratch, &r0);
        let f1 = scene_frame(&p, &mut scratch, &r1);
        assert!((f1.face.center_W - f0.face.center_W - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-12);
        assert!((f0.face.center_W.x - (1.0 - 0.5 * cart.length_m)).abs() < 1e-12);
        // Every face corner lies on the box's surface (inside it, up to rounding).
        for f in [&f0, &f1] {
            let b = &f.structure_box;
            for c in face_corners_W(&f.face) {
                let local = b.R_W.transpose() * (c - b.center_W);
                for i in 0..3 {
                    assert!(local[i].abs() <= b.half_m[i] + 1e-12, "{local:?} {:?}", b.half_m);
                }
            }
        }
        let door = DoorParams::default();
        let pd = SceneParams::new(robot, StructureParams::Door(door.clone()));
        let closed = LogRow { structure_yaw_rad: door.closed_yaw_rad, ..LogRow::default() };
        let open = LogRow {
            structure_yaw_rad: door.closed_yaw_rad + std::f64::consts::FRAC_PI_2,
            ..LogRow::default()
        };
        let fc = scene_frame(&pd, &mut scratch, &closed);
        for f in [&f0, &fc] {
            let r = f.structure_box.R_W;
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12, "box axes must be right-handed");
        }
        let fo = scene_frame(&pd, &mut scratch, &open);
        assert!(fc.face.normal_W.dot(&fo.face.normal_W).abs() < 1e-12);
        assert!(
            (door_angle_rad(&pd.structure, &fo).unwrap() - std::f64::consts::FRAC_PI_2).abs()
                < 1e-12
        );
    }
}
