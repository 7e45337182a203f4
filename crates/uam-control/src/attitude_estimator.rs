//! The attitude estimator (docs/MODEL.md, "Sensors and the estimator"): the newest delivered
//! motion-capture attitude, propagated forward to the present with the gyro samples taken after its
//! capture (`R <- R exp(w_B dt)`), so the attitude loop sees a fresh attitude despite the
//! motion-capture latency. The gyro bias is not removed (motion capture bounds the drift).
//!
//! Flight software: no_std, no heap, its own sample types ([`GyroSample`], [`MocapSample`]); the
//! runner converts the simulator's (or a real driver's) samples into them.

#![allow(non_snake_case)]

use crate::math::{Quat, Vec3, quat_mul};

/// How many gyro samples the estimator keeps (covers latencies up to 64 gyro periods).
pub const GYRO_HISTORY: usize = 64;

/// One gyro sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroSample {
    /// Sample time \[s\].
    pub t_s: f64,
    /// Measured body angular velocity, body frame (FLU) \[rad/s\].
    pub omega_B_rad_s: Vec3,
}

/// One motion-capture sample of a rigid body's pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapSample {
    /// Time the pose was captured \[s\] (delivered later, after the latency).
    pub t_capture_s: f64,
    /// Measured position of the body frame's origin, world frame \[m\].
    pub p_W_m: Vec3,
    /// Measured attitude, body to world, `[w, x, y, z]`.
    pub q_WB: Quat,
}

/// `exp(theta)` of a body-frame rotation vector \[rad\] as a unit quaternion `[w, x, y, z]`: the
/// Taylor series of `cos(t/2)` and `sin(t/2)/t` below `|theta| = 0.05 rad` (truncation below 1e-19),
/// the closed form above.
#[inline]
pub fn so3_exp(theta_rad: &Vec3) -> Quat {
    let [a, b, c] = *theta_rad;
    let x = a * a + b * b + c * c;
    if x < 0.05 * 0.05 {
        // cos(t/2) = 1 - x/8 + x^2/384 - x^3/46080; sin(t/2)/t = 1/2 - x/48 + x^2/3840 - x^3/645120.
        let w = 1.0 + x * (-1.0 / 8.0 + x * (1.0 / 384.0 - x * (1.0 / 46080.0)));
        let s = 0.5 + x * (-1.0 / 48.0 + x * (1.0 / 3840.0 - x * (1.0 / 645_120.0)));
        [w, s * a, s * b, s * c]
    } else {
        let h = [a / 2.0, b / 2.0, c / 2.0];
        let n = libm::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        let s = libm::sin(n) / n;
        [libm::cos(n), h[0] * s, h[1] * s, h[2] * s]
    }
}

/// Attitude estimate from delayed motion capture and the gyro.
///
/// Each gyro sample's rate is held (zero-order hold) from its sample time until the next sample's;
/// the estimate is the attitude at the newest gyro sample's time (or at the capture time if no
/// sample is newer). The newest sample's rate is not integrated until the next sample arrives:
/// integrating it at once would put the estimate one gyro period ahead of the present.
#[derive(Debug, Clone)]
pub struct AttitudeEstimator {
    history: [GyroSample; GYRO_HISTORY],
    /// Beside each sample of `history` with a newer one: `exp(w h)` of its rate held over the
    /// interval `h` to the next sample's time (`h > 0`), which the propagation from a capture
    /// before that interval takes again ([`Self::set_mocap`]): computed once, when the next
    /// sample arrives.
    step_exp: [Quat; GYRO_HISTORY],
    head: usize,
    len: usize,
    base: Option<MocapSample>,
    estimate: Option<Quat>,
    /// The time the estimate refers to \[s\].
    estimate_t_s: f64,
}

impl Default for AttitudeEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl AttitudeEstimator {
    /// An empty estimator (the sample times themselves set the integration intervals).
    pub fn new() -> Self {
        let zero = GyroSample { t_s: f64::NEG_INFINITY, omega_B_rad_s: [0.0; 3] };
        Self {
            history: [zero; GYRO_HISTORY],
            step_exp: [[1.0, 0.0, 0.0, 0.0]; GYRO_HISTORY],
            head: 0,
            len: 0,
            base: None,
            estimate: None,
            estimate_t_s: f64::NEG_INFINITY,
        }
    }

    /// The `k`-th newest gyro sample (`k = 1` is the newest), `k <= len`.
    fn nth_newest(&self, k: usize) -> GyroSample {
        self.history[(self.head + GYRO_HISTORY - k) % GYRO_HISTORY]
    }

    /// Adds a gyro sample (times increasing) and propagates the estimate to its time with the
    /// previous sample's rate.
    pub fn add_gyro(&mut self, m: GyroSample) {
        let prev = self.gyro();
        // The previous sample's step to this one (h > 0): kept beside it for `set_mocap`.
        let prev_slot = (self.head + GYRO_HISTORY - 1) % GYRO_HISTORY;
        let step = prev.and_then(|p| {
            let h = m.t_s - p.t_s;
            (h > 0.0).then(|| so3_exp(&scaled(&p.omega_B_rad_s, h)))
        });
        if let Some(e) = step {
            self.step_exp[prev_slot] = e;
        }
        self.history[self.head] = m;
        self.head = (self.head + 1) % GYRO_HISTORY;
        self.len = (self.len + 1).min(GYRO_HISTORY);
        if let (Some(q), Some(p)) = (self.estimate, prev) {
            let h = m.t_s - self.estimate_t_s.max(p.t_s);
            if h > 0.0 {
                // From the previous sample's time (the usual case) `h` is the step's own interval,
                // the same number, and its exponential the one just computed.
                let e = match step {
                    Some(e) if self.estimate_t_s <= p.t_s => e,
                    _ => so3_exp(&scaled(&p.omega_B_rad_s, h)),
                };
                self.estimate = Some(quat_mul(&q, &e));
                self.estimate_t_s = m.t_s;
            }
        }
    }

    /// Sets the newest delivered motion-capture sample (if it is new) and re-propagates from it to
    /// the newest gyro sample's time.
    pub fn set_mocap(&mut self, m: MocapSample) {
        if self.base.is_some_and(|b| b.t_capture_s == m.t_capture_s) {
            return;
        }
        self.base = Some(m);
        let mut q = m.q_WB;
        let mut t = m.t_capture_s;
        // Sample k holds from its time to the next (newer) sample's time; the newest holds nothing.
        // A sample whose next one is not newer than the capture holds nothing after it (its
        // interval is not positive and `t` stays the capture time): with the times increasing,
        // those are the oldest ones, so the loop starts at the oldest sample whose next one is
        // newer than the capture (the same products in the same order as a loop over all 64).
        let mut newest_k = 2;
        while newest_k <= self.len && self.nth_newest(newest_k - 1).t_s > t {
            newest_k += 1;
        }
        for k in (2..newest_k.min(self.len + 1)).rev() {
            let (g, next) = (self.nth_newest(k), self.nth_newest(k - 1));
            let h = next.t_s - g.t_s.max(t);
            if h > 0.0 {
                // From the sample's own time (every interval after the capture's) `h` is its step
                // to the next sample, the same number, whose exponential `add_gyro` kept.
                let e = if t <= g.t_s {
                    self.step_exp[(self.head + GYRO_HISTORY - k) % GYRO_HISTORY]
                } else {
                    so3_exp(&scaled(&g.omega_B_rad_s, h))
                };
                q = quat_mul(&q, &e);
                t = next.t_s;
            }
        }
        self.estimate = Some(q);
        self.estimate_t_s = t;
    }

    /// The attitude estimate `q_WB` `[w, x, y, z]`, once motion capture has delivered.
    pub fn attitude(&self) -> Option<Quat> {
        self.estimate
    }

    /// The newest motion-capture sample.
    pub fn mocap(&self) -> Option<MocapSample> {
        self.base
    }

    /// The newest gyro sample.
    pub fn gyro(&self) -> Option<GyroSample> {
        (self.len > 0).then(|| self.nth_newest(1))
    }

    /// The time the attitude estimate refers to \[s\]: the newest gyro sample's (or the capture
    /// time if no gyro sample is newer).
    pub fn attitude_time_s(&self) -> Option<f64> {
        self.estimate.map(|_| self.estimate_t_s)
    }
}

#[inline]
fn scaled(v: &Vec3, h: f64) -> Vec3 {
    [v[0] * h, v[1] * h, v[2] * h]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{euler_from_quat, quat_from_euler};

    fn yaw(q: &Quat) -> f64 {
        euler_from_quat(q)[2]
    }

    #[test]
    fn propagation_recovers_a_constant_rotation_despite_latency() {
        // True attitude: yaw rate 1 rad/s from identity. Gyro at 1 kHz; mocap captured at t = 0.
        let w = [0.0, 0.0, 1.0];
        let mut e = AttitudeEstimator::new();
        for k in 0..10 {
            e.add_gyro(GyroSample { t_s: k as f64 * 0.001, omega_B_rad_s: w });
        }
        e.set_mocap(MocapSample { t_capture_s: 0.0, p_W_m: [0.0; 3], q_WB: [1.0, 0.0, 0.0, 0.0] });
        // The newest gyro sample is at 9 ms: the estimate is the attitude at 9 ms, yaw 0.009 rad.
        let y = yaw(&e.attitude().unwrap());
        assert!((y - 0.009).abs() < 1e-12, "{y}");
        assert!((e.attitude_time_s().unwrap() - 0.009).abs() < 1e-15);
        e.add_gyro(GyroSample { t_s: 0.010, omega_B_rad_s: w });
        assert!((yaw(&e.attitude().unwrap()) - 0.010).abs() < 1e-12);
    }

    /// The estimate is the attitude at the present (the newest gyro sample's time), not one gyro
    /// period ahead: with a varying rate `w(t) = a t` the true yaw is `a t^2 / 2`, and the
    /// zero-order-hold estimate at `t` is `a dt^2 n (n - 1) / 2` (samples `0..n-1` each held one
    /// period), for every latency and for captures between gyro samples.
    #[test]
    fn estimate_is_at_the_newest_gyro_time_not_one_period_ahead() {
        let (a, dt) = (2.0, 0.001);
        for n in [5usize, 12, 40] {
            for capture_k in [0.0, 1.0, 2.5] {
                let mut e = AttitudeEstimator::new();
                for k in 0..=n {
                    let t = k as f64 * dt;
                    e.add_gyro(GyroSample { t_s: t, omega_B_rad_s: [0.0, 0.0, a * t] });
                }
                // The capture's attitude is the truth under the same hold at its time.
                let t_c = capture_k * dt;
                let k_c = libm::floor(capture_k);
                let yaw_c = a * dt * dt * k_c * (k_c - 1.0) / 2.0 + a * k_c * dt * (t_c - k_c * dt);
                e.set_mocap(MocapSample {
                    t_capture_s: t_c,
                    p_W_m: [0.0; 3],
                    q_WB: quat_from_euler(&[0.0, 0.0, yaw_c]),
                });
                let t_now = n as f64 * dt;
                let expect = a * dt * dt * (n * (n - 1)) as f64 / 2.0;
                let y = yaw(&e.attitude().unwrap());
                assert!((y - expect).abs() < 1e-12, "n {n}, t_c {t_c}: {y} vs {expect}");
                assert!((e.attitude_time_s().unwrap() - t_now).abs() < 1e-15);
                // One more sample: the estimate follows it to its time.
                let t1 = t_now + dt;
                e.add_gyro(GyroSample { t_s: t1, omega_B_rad_s: [0.0, 0.0, a * t1] });
                let expect1 = expect + a * t_now * dt;
                let y1 = yaw(&e.attitude().unwrap());
                assert!((y1 - expect1).abs() < 1e-12, "{y1} vs {expect1}");
            }
        }
    }

    /// The series and the closed form of `exp` agree across the switch, and both are unit.
    #[test]
    fn so3_exp_series_matches_the_closed_form() {
        let axis = [0.3, -0.8, 0.52];
        let n = libm::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
        for t in [0.0, 1e-9, 1e-3, 0.03, 0.0499, 0.05, 0.2, 3.1] {
            let th = [axis[0] * t / n, axis[1] * t / n, axis[2] * t / n];
            let q = so3_exp(&th);
            let (s, c) = (libm::sin(t / 2.0), libm::cos(t / 2.0));
            let want = [
                c,
                s * th[0] / t.max(1e-300),
                s * th[1] / t.max(1e-300),
                s * th[2] / t.max(1e-300),
            ];
            for i in 0..4 {
                let w = if t == 0.0 { [1.0, 0.0, 0.0, 0.0][i] } else { want[i] };
                assert!((q[i] - w).abs() < 4e-16, "t = {t}: {q:?} vs {want:?}");
            }
            let norm = q.iter().map(|x| x * x).sum::<f64>();
            assert!((norm - 1.0).abs() < 1e-15, "t = {t}");
        }
    }

    /// The re-propagation from a capture starts at the first gyro sample that holds after it, and
    /// gives the same bits as the loop over every kept sample: captures older than the whole
    /// history, between samples, on a sample's time and newer than every sample, with a varying
    /// rate, a repeated time and a full (wrapped) history.
    #[test]
    fn repropagation_equals_the_loop_over_every_sample() {
        fn full_loop(e: &AttitudeEstimator, m: &MocapSample) -> (Quat, f64) {
            let (mut q, mut t) = (m.q_WB, m.t_capture_s);
            for k in (2..=e.len).rev() {
                let (g, next) = (e.nth_newest(k), e.nth_newest(k - 1));
                let h = next.t_s - g.t_s.max(t);
                if h > 0.0 {
                    q = quat_mul(&q, &so3_exp(&scaled(&g.omega_B_rad_s, h)));
                    t = next.t_s;
                }
            }
            (q, t)
        }
        for n in [1usize, 2, 5, 40, 64, 150] {
            let mut e = AttitudeEstimator::new();
            for k in 0..n {
                // One repeated time (samples 3 and 4), otherwise a 1 ms period.
                let t = if k == 4 { 0.003 } else { k as f64 * 0.001 };
                let a = k as f64;
                let w = [0.3 * (0.7 * a).sin(), -0.2 + 0.01 * a, 0.5 * (0.3 * a).cos()];
                e.add_gyro(GyroSample { t_s: t, omega_B_rad_s: w });
            }
            let newest = (n - 1) as f64 * 0.001;
            let q0 = quat_from_euler(&[0.1, -0.2, 0.7]);
            for t_c in [-1.0, 0.0, 0.0025, 0.003, newest - 0.0173, newest - 0.001, newest, 5.0] {
                let m = MocapSample { t_capture_s: t_c, p_W_m: [0.0; 3], q_WB: q0 };
                let want = full_loop(&e, &m);
                e.base = None;
                e.set_mocap(m);
                assert_eq!(e.attitude().unwrap(), want.0, "n = {n}, capture {t_c}");
                assert_eq!(e.attitude_time_s().unwrap(), want.1, "n = {n}, capture {t_c}");
            }
        }
    }

    /// The kept steps change no number: a sequence of gyro samples (a varying rate, repeated
    /// times, more than the history holds) and motion-capture deliveries (between samples, on a
    /// sample's time, newer than every sample, repeated) gives, after every call, the estimate of
    /// the propagation that computes every exponential afresh (the estimator before the steps were
    /// kept), bit for bit.
    #[test]
    fn kept_steps_give_the_fresh_propagation_bit_for_bit() {
        /// The estimator without kept steps.
        struct Fresh {
            hist: Vec<GyroSample>,
            q: Option<Quat>,
            t: f64,
        }
        impl Fresh {
            fn add_gyro(&mut self, m: GyroSample) {
                let prev = self.hist.last().copied();
                self.hist.push(m);
                if self.hist.len() > GYRO_HISTORY {
                    self.hist.remove(0);
                }
                if let (Some(q), Some(p)) = (self.q, prev) {
                    let h = m.t_s - self.t.max(p.t_s);
                    if h > 0.0 {
                        self.q = Some(quat_mul(&q, &so3_exp(&scaled(&p.omega_B_rad_s, h))));
                        self.t = m.t_s;
                    }
                }
            }
            fn set_mocap(&mut self, m: &MocapSample) {
                let (mut q, mut t) = (m.q_WB, m.t_capture_s);
                for w in self.hist.windows(2) {
                    let h = w[1].t_s - w[0].t_s.max(t);
                    if h > 0.0 {
                        q = quat_mul(&q, &so3_exp(&scaled(&w[0].omega_B_rad_s, h)));
                        t = w[1].t_s;
                    }
                }
                self.q = Some(q);
                self.t = t;
            }
        }
        let mut e = AttitudeEstimator::new();
        let mut f = Fresh { hist: Vec::new(), q: None, t: f64::NEG_INFINITY };
        let (mut t, mut f_base) = (0.0, None);
        for k in 0..3000u32 {
            let a = f64::from(k);
            // Mostly 1 ms apart; some repeated times, some 0.3 ms.
            t += match k % 97 {
                5 => 0.0,
                11 | 12 => 0.0003,
                _ => 0.001,
            };
            let w =
                [0.9 * (0.07 * a).sin(), -0.4 + 0.3 * (0.011 * a).cos(), 2.5 * (0.03 * a).sin()];
            let g = GyroSample { t_s: t, omega_B_rad_s: w };
            e.add_gyro(g);
            f.add_gyro(g);
            if k % 7 == 3 || k % 50 == 0 {
                let t_c = match k % 4 {
                    0 => t - 0.0073,
                    1 => t - 0.002,
                    2 => t + 0.0004,
                    _ => t - 0.1,
                };
                let m = MocapSample {
                    t_capture_s: t_c,
                    p_W_m: [0.0; 3],
                    q_WB: quat_from_euler(&[0.1 * (0.01 * a).sin(), -0.2, 0.001 * a]),
                };
                e.set_mocap(m);
                // (A sample with the base's capture time is not new: both skip it.)
                if f_base != Some(t_c) {
                    f.set_mocap(&m);
                    f_base = Some(t_c);
                }
            }
            assert_eq!(e.attitude(), f.q, "sample {k}");
            if f.q.is_some() {
                assert_eq!(e.attitude_time_s(), Some(f.t), "sample {k}");
            }
        }
    }
}
