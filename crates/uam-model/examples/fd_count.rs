//! Instruction count of one forward-dynamics call on the kinematics (valgrind's callgrind), as
//! `uam-control`'s `tick_count`: `fd_count N` runs forward kinematics at 16 configurations once
//! each and then N calls of [`forward_dynamics_on_kinematics`] (with one contact force on the last
//! link, as the plant's pad contact) cycling over them; the difference
//! between two N gives the instructions per call, without the kinematics or the start-up.
//!
//! ```text
//! cargo build --release -p uam-model --example fd_count
//! for n in 0 10000; do valgrind --tool=callgrind --callgrind-out-file=/tmp/fd$n.cg \
//!     $CARGO_TARGET_DIR/release/examples/fd_count $n 2>&1 | grep 'refs'; done
//! ```
//! `fd_count N ROBOT` loads another robot file (e.g. `robots/test-3dof-skewed.urdf`: the generic
//! path). Prints a checksum of the results, so the work cannot be optimized away.

use std::hint::black_box;

use nalgebra::Vector3;
use uam_model::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).expect("a call count N");
    let path = args.get(2).map_or_else(
        || concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml").to_string(),
        |p| p.clone(),
    );
    let robot = RobotParams::from_file(&path).expect("the robot loads");
    let nj = robot.n_joints();
    // 16 configurations' kinematics, computed before the counted calls.
    let datas: Vec<Data> = (0..16)
        .map(|k| {
            let t = k as f64 * 0.37;
            let quat = nalgebra::UnitQuaternion::from_euler_angles(0.1 * t.sin(), -0.2, t);
            let mut q = ConfigVector::zeros();
            q[0] = 0.3;
            q[2] = 1.2;
            q[3] = quat.coords.x;
            q[4] = quat.coords.y;
            q[5] = quat.coords.z;
            q[6] = quat.coords.w;
            for j in 0..nj {
                q[7 + j] = (t + j as f64).sin() * 1.3;
            }
            let mut data = Data::new();
            forward_kinematics(&robot, &mut data, &q);
            data
        })
        .collect();
    let mut datas = datas;
    let mut v = VelocityVector::zeros();
    for i in 0..6 + nj {
        v[i] = 0.3 - 0.17 * i as f64;
    }
    let mut tau = VelocityVector::zeros();
    tau[2] = 25.0;
    tau[3] = 0.1;
    let ext =
        [ExternalForce::at_point(nj, Vector3::new(0.7, 0.0, 1.1), Vector3::new(-5.0, 0.3, 0.2))];
    let mut checksum = 0.0;
    for k in 0..n {
        v[6] = 1.0 + k as f64 * 1e-6;
        let data = &mut datas[k % 16];
        checksum += forward_dynamics_on_kinematics(
            &robot,
            data,
            black_box(&v),
            black_box(&tau),
            black_box(&ext),
            GRAVITY_M_S2,
        )
        .map_or(f64::INFINITY, |a| a[0] + a[7]);
    }
    println!("{checksum}");
}
