//! Shared helpers of the uam-model integration tests (included with `mod common;`).
#![allow(dead_code, non_snake_case)]

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use uam_model::{ConfigVector, RobotParams, VelocityVector};

/// The shipped default robot.
pub fn default_robot() -> RobotParams {
    RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
        .unwrap()
}

/// The shipped 3-joint URDF test robot (skewed axes, off-axis CoMs, a merged fixed payload).
pub fn urdf_robot() -> RobotParams {
    RobotParams::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/test-3dof-skewed.urdf"
    ))
    .unwrap()
}

/// A small deterministic generator (SplitMix64) so the tests need no RNG crate.
pub struct Rng(pub u64);
impl Rng {
    /// A uniform number in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// A random state: position in a 4 m cube, any attitude, joints in (-3.1, 3.1) rad, rates in (-2, 2).
    pub fn state(&mut self, robot: &RobotParams) -> (ConfigVector, VelocityVector) {
        let mut q = ConfigVector::zeros();
        let mut v = VelocityVector::zeros();
        for k in 0..3 {
            q[k] = self.uniform(-2.0, 2.0);
        }
        let quat = Quaternion::new(
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
        );
        set_attitude(&mut q, &UnitQuaternion::from_quaternion(quat));
        for j in 0..robot.n_joints() {
            q[7 + j] = self.uniform(-3.1, 3.1);
        }
        for k in 0..robot.nv() {
            v[k] = self.uniform(-2.0, 2.0);
        }
        (q, v)
    }
}

/// Writes an attitude into q (x, y, z, w).
pub fn set_attitude(q: &mut ConfigVector, a: &UnitQuaternion<f64>) {
    q[3] = a.coords.x;
    q[4] = a.coords.y;
    q[5] = a.coords.z;
    q[6] = a.coords.w;
}

/// `q` moved along `v` for a time `eps`: position by `R_WB v_lin eps` (exact to first order in
/// eps, enough for central differences), attitude by `exp(eps w_B)`, joints linearly.
pub fn integrate_q(
    q: &ConfigVector,
    v: &VelocityVector,
    eps: f64,
    n_joints: usize,
) -> ConfigVector {
    let mut out = *q;
    let att = uam_model::base_attitude(q);
    let p = att * Vector3::new(v[0], v[1], v[2]) * eps;
    for k in 0..3 {
        out[k] += p[k];
    }
    set_attitude(
        &mut out,
        &(att * UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]) * eps)),
    );
    for j in 0..n_joints {
        out[7 + j] += v[6 + j] * eps;
    }
    out
}
