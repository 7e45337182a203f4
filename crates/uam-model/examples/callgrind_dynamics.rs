//! A fixed workload for instruction counts (valgrind's callgrind), which a shared machine does not
//! disturb as it does wall-clock benches: 10,000 calls of forward kinematics (`fk`) or of forward
//! kinematics + forward dynamics with one pad contact force (`fd`, the default) on the default robot.
//!
//! ```text
//! CARGO_PROFILE_RELEASE_DEBUG=1 cargo build --release -p uam-model --example callgrind_dynamics
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/fd.cg \
//!     $CARGO_TARGET_DIR/release/examples/callgrind_dynamics fd
//! callgrind_annotate --inclusive=yes /tmp/fd.cg | head -20
//! ```
//! Prints a checksum of the results (it changes only by round-off between implementations).

use std::hint::black_box;

use nalgebra::Vector3;
use uam_model::*;

fn main() {
    let robot =
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .expect("the shipped default robot loads");
    let mut data = Data::new();
    let mut q = ConfigVector::zeros();
    q[6] = 1.0;
    q[7] = 0.3;
    let mut v = VelocityVector::zeros();
    v.as_mut_slice()[..8].copy_from_slice(&[0.3, -0.1, 0.2, 0.5, -0.4, 0.3, 1.0, -0.7]);
    let mut tau = VelocityVector::zeros();
    tau[2] = 25.0;
    let ext =
        [ExternalForce::at_point(2, Vector3::new(0.7, 0.0, 1.1), Vector3::new(-5.0, 0.0, 0.0))];
    let kinematics_only = std::env::args().nth(1).is_some_and(|m| m == "fk");
    let mut checksum = 0.0;
    for k in 0..10_000 {
        q[8] = -0.5 + k as f64 * 1e-5;
        forward_kinematics(&robot, &mut data, black_box(&q));
        checksum += if kinematics_only {
            data.link_pose_W(2).pos.x
        } else {
            forward_dynamics_on_kinematics(
                &robot,
                &mut data,
                black_box(&v),
                black_box(&tau),
                black_box(&ext),
                GRAVITY_M_S2,
            )
            .map_or(f64::INFINITY, |a| a[0])
        };
    }
    println!("{checksum}");
}
