//! Quad-X control allocation: `[T; tau_x; tau_y; tau_z] = M f` with `T = sum f_i`,
//! `tau_x = sum y_i f_i`, `tau_y = -sum x_i f_i`, `tau_z = sum yaw_i f_i`, inverted once when the
//! parameters are built, then clipped to each rotor's range with priorities (docs/CONTROLLER.md):
//! 1. roll/pitch torque: scaled down only when the spread between rotors cannot fit in their ranges;
//! 2. thrust: kept as commanded when possible, otherwise shifted as little as possible so that the
//!    roll/pitch torque fits (PX4 "air-mode"-like);
//! 3. yaw torque: scaled down to what is left.
//!
//! Every rotor thrust is finally within `[f_min_i, f_max_i]`.

use crate::error::ParamError;

/// Read-only mixer of a four-rotor vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    /// `M^-1` (rotor thrusts from `[T, tau_x, tau_y, tau_z]`).
    m_inv: [[f64; 4]; 4],
    /// `M`.
    m: [[f64; 4]; 4],
    f_min_n: [f64; 4],
    f_max_n: [f64; 4],
    /// `f_min_i / u_i` and `f_max_i / u_i` with `u = M^-1 e1` (precomputed for the allocation).
    f_min_over_u: [f64; 4],
    f_max_over_u: [f64; 4],
}

/// The result of one allocation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Allocation {
    /// Rotor thrusts \[N\], each within its limits.
    pub rotor_thrust_n: [f64; 4],
    /// The wrench `[T, tau_x, tau_y, tau_z]` the rotor thrusts produce [N, N m].
    pub achieved: [f64; 4],
    /// Fraction of the roll/pitch torque kept, in `[0, 1]`.
    pub roll_pitch_scale: f64,
    /// Fraction of the yaw torque kept, in `[0, 1]`.
    pub yaw_scale: f64,
    /// Whether anything had to give (torque scaled, thrust shifted or a rotor clipped).
    pub saturated: bool,
}

fn invert4(a: &[[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    // Gauss-Jordan with partial pivoting.
    let mut m = *a;
    let mut inv = [[0.0; 4]; 4];
    for i in 0..4 {
        inv[i][i] = 1.0;
    }
    let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    for c in 0..4 {
        let mut piv = c;
        for r in c + 1..4 {
            if m[r][c].abs() > m[piv][c].abs() {
                piv = r;
            }
        }
        if !(m[piv][c].abs() > 1e-12 * scale) {
            return None;
        }
        m.swap(c, piv);
        inv.swap(c, piv);
        let d = 1.0 / m[c][c];
        for k in 0..4 {
            m[c][k] *= d;
            inv[c][k] *= d;
        }
        for r in 0..4 {
            if r != c {
                let f = m[r][c];
                for k in 0..4 {
                    m[r][k] -= f * m[c][k];
                    inv[r][k] -= f * inv[c][k];
                }
            }
        }
    }
    Some(inv)
}

impl Mixer {
    /// Builds the mixer from rotor positions `x_m, y_m` \[m\] in B, yaw coefficients \[m\]
    /// (`tau_z = sum yaw_i f_i`) and thrust limits \[N\]. Requires `M` invertible, `0 <= f_min < f_max`,
    /// and a collective-thrust direction `M^-1 e1` with every entry positive.
    pub fn new(
        x_m: [f64; 4],
        y_m: [f64; 4],
        yaw_m: [f64; 4],
        f_min_n: [f64; 4],
        f_max_n: [f64; 4],
    ) -> Result<Self, ParamError> {
        for i in 0..4 {
            if !(x_m[i].is_finite() && y_m[i].is_finite() && yaw_m[i].is_finite()) {
                return Err(ParamError::new(
                    "nominal.rotors",
                    f64::NAN,
                    "rotor geometry must be finite",
                ));
            }
            if !(f_min_n[i].is_finite() && f_min_n[i] >= 0.0) {
                return Err(ParamError::new(
                    "nominal.rotors.thrust_min_n",
                    f_min_n[i],
                    "must be finite and >= 0",
                ));
            }
            if !(f_max_n[i].is_finite() && f_max_n[i] > f_min_n[i]) {
                return Err(ParamError::new(
                    "nominal.rotors.thrust_max_n",
                    f_max_n[i],
                    "must be finite and > thrust_min_n",
                ));
            }
        }
        let m = [[1.0; 4], y_m, [-x_m[0], -x_m[1], -x_m[2], -x_m[3]], yaw_m];
        let m_inv = invert4(&m).ok_or(ParamError::new(
            "nominal.rotors",
            0.0,
            "the mixer matrix [1; y; -x; yaw] must be invertible (check rotor positions and yaw signs)",
        ))?;
        for i in 0..4 {
            if !(m_inv[i][0] > 0.0) {
                return Err(ParamError::new(
                    "nominal.rotors",
                    m_inv[i][0],
                    "every rotor must share the collective thrust positively (M^-1 e1 > 0)",
                ));
            }
        }
        let f_min_over_u = core::array::from_fn(|i| f_min_n[i] / m_inv[i][0]);
        let f_max_over_u = core::array::from_fn(|i| f_max_n[i] / m_inv[i][0]);
        Ok(Self { m_inv, m, f_min_n, f_max_n, f_min_over_u, f_max_over_u })
    }

    /// Rotor thrust limits `(min, max)` \[N\].
    pub fn limits(&self) -> ([f64; 4], [f64; 4]) {
        (self.f_min_n, self.f_max_n)
    }

    /// The largest collective thrust with zero torque \[N\].
    pub fn max_collective_thrust_n(&self) -> f64 {
        (0..4).map(|i| self.f_max_n[i] / self.m_inv[i][0]).fold(f64::INFINITY, f64::min)
    }

    /// The wrench `[T, tau_x, tau_y, tau_z]` of rotor thrusts `f`.
    pub fn wrench(&self, f: &[f64; 4]) -> [f64; 4] {
        core::array::from_fn(|r| (0..4).map(|c| self.m[r][c] * f[c]).sum())
    }

    /// Allocates thrust `t_n` \[N\] and body torque `tau_n_m` [N m] with the priorities of the module doc.
    pub fn allocate(&self, t_n: f64, tau_n_m: &[f64; 3]) -> Allocation {
        let t_n = if t_n.is_finite() { t_n } else { 0.0 };
        let tau: [f64; 3] =
            core::array::from_fn(|i| if tau_n_m[i].is_finite() { tau_n_m[i] } else { 0.0 });
        let u: [f64; 4] = core::array::from_fn(|i| self.m_inv[i][0]);
        let rp: [f64; 4] =
            core::array::from_fn(|i| self.m_inv[i][1] * tau[0] + self.m_inv[i][2] * tau[1]);
        let yw: [f64; 4] = core::array::from_fn(|i| self.m_inv[i][3] * tau[2]);
        // Fast path: the exact solution already fits every rotor.
        let exact: [f64; 4] = core::array::from_fn(|i| t_n * u[i] + rp[i] + yw[i]);
        if (0..4).all(|i| exact[i] >= self.f_min_n[i] && exact[i] <= self.f_max_n[i]) {
            return Allocation {
                rotor_thrust_n: exact,
                achieved: self.wrench(&exact),
                roll_pitch_scale: 1.0,
                yaw_scale: 1.0,
                saturated: false,
            };
        }
        // 1. Largest s in [0, 1] such that some collective c fits all rotors:
        //    (f_min_i - s rp_i)/u_i <= c <= (f_max_j - s rp_j)/u_j for all i, j.
        let r: [f64; 4] = core::array::from_fn(|i| rp[i] / u[i]);
        let mut s: f64 = 1.0;
        for i in 0..4 {
            for j in 0..4 {
                let k = r[j] - r[i];
                if k > 0.0 {
                    let room = self.f_max_over_u[j] - self.f_min_over_u[i];
                    if room < s * k {
                        s = (room / k).max(0.0);
                    }
                }
            }
        }
        // 2. Collective as close to the command as that allows.
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        for i in 0..4 {
            lo = lo.max(self.f_min_over_u[i] - s * r[i]);
            hi = hi.min(self.f_max_over_u[i] - s * r[i]);
        }
        let c = if lo <= hi { t_n.clamp(lo, hi) } else { 0.5 * (lo + hi) };
        let f0: [f64; 4] = core::array::from_fn(|i| c * u[i] + s * rp[i]);
        // 3. Yaw with what is left.
        let mut sy: f64 = 1.0;
        for i in 0..4 {
            if yw[i] > 0.0 {
                sy = sy.min(((self.f_max_n[i] - f0[i]) / yw[i]).max(0.0));
            } else if yw[i] < 0.0 {
                sy = sy.min(((self.f_min_n[i] - f0[i]) / yw[i]).max(0.0));
            }
        }
        let mut clipped = false;
        let f: [f64; 4] = core::array::from_fn(|i| {
            let v = f0[i] + sy * yw[i];
            let cl = v.clamp(self.f_min_n[i], self.f_max_n[i]);
            if (cl - v).abs() > 1e-9 * (1.0 + v.abs()) {
                clipped = true;
            }
            cl
        });
        let saturated = s < 1.0 || sy < 1.0 || c != t_n || clipped;
        Allocation {
            rotor_thrust_n: f,
            achieved: self.wrench(&f),
            roll_pitch_scale: s,
            yaw_scale: sy,
            saturated,
        }
    }
}
