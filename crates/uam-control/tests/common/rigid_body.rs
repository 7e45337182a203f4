//! A rigid-body toy plant shared by the attitude tests: `J w_dot = tau - w x J w`, `q_dot = q (0, w)/2`,
//! RK4 on the quaternion with renormalization.

#![allow(dead_code)]

use uam_control::math::{Quat, Vec3, cross3, euler_from_quat, quat_mul};

pub struct RigidBody {
    pub q: Quat,
    pub w: Vec3,
    pub j: Vec3,
}

fn deriv(j: &Vec3, q: &Quat, w: &Vec3, tau: &Vec3) -> (Quat, Vec3) {
    let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
    let g = cross3(w, &jw);
    let wd = [(tau[0] - g[0]) / j[0], (tau[1] - g[1]) / j[1], (tau[2] - g[2]) / j[2]];
    let qd = quat_mul(q, &[0.0, w[0], w[1], w[2]]);
    ([0.5 * qd[0], 0.5 * qd[1], 0.5 * qd[2], 0.5 * qd[3]], wd)
}

impl RigidBody {
    pub fn step(&mut self, tau: &Vec3, dt: f64) {
        let (q0, w0) = (self.q, self.w);
        let addq =
            |a: &Quat, b: &Quat, c: f64| -> Quat { core::array::from_fn(|i| a[i] + c * b[i]) };
        let addw =
            |a: &Vec3, b: &Vec3, c: f64| -> Vec3 { core::array::from_fn(|i| a[i] + c * b[i]) };
        let (k1q, k1w) = deriv(&self.j, &q0, &w0, tau);
        let (k2q, k2w) =
            deriv(&self.j, &addq(&q0, &k1q, dt / 2.0), &addw(&w0, &k1w, dt / 2.0), tau);
        let (k3q, k3w) =
            deriv(&self.j, &addq(&q0, &k2q, dt / 2.0), &addw(&w0, &k2w, dt / 2.0), tau);
        let (k4q, k4w) = deriv(&self.j, &addq(&q0, &k3q, dt), &addw(&w0, &k3w, dt), tau);
        let mut q: Quat = core::array::from_fn(|i| {
            q0[i] + dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
        });
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.iter_mut().for_each(|x| *x /= n);
        self.q = q;
        self.w = core::array::from_fn(|i| {
            w0[i] + dt / 6.0 * (k1w[i] + 2.0 * k2w[i] + 2.0 * k3w[i] + k4w[i])
        });
    }

    pub fn euler(&self) -> Vec3 {
        euler_from_quat(&self.q)
    }
}

/// Rotation angle \[rad\] between two unit quaternions.
pub fn angle_between(a: &Quat, b: &Quat) -> f64 {
    let d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]).abs().min(1.0);
    2.0 * d.acos()
}
