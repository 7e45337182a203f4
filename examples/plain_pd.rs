//! A user's own controller plugged into the runner without editing it: a plain PD on the CoM and
//! on the attitude pushing the 33 kg cart (no disturbance observer, no Algorithm 1).
//!
//! The runner calls [`FlightController::position_tick`] every `timing.position_period_s` and
//! [`FlightController::attitude_tick`] every `timing.attitude_period_s` with the measurements
//! (motion capture, gyro, encoders through the estimator), and applies the returned rotor thrusts
//! and joint references (docs/ARCHITECTURE.md, "Add a controller").
//!
//! Run: `cargo run --release -p uam-run --example plain_pd [scenario.toml]`.

#![allow(non_snake_case)] // frame-annotated names (docs/MODEL.md, "Conventions")

use uam_control::allocation::Mixer;
use uam_control::{
    AttitudeMeasurement, AttitudeOutput, FlightController, PositionMeasurement, PositionOutput,
};
use uam_run::{Scenario, runner};

/// Standard gravity [m/s^2].
const G_M_S2: f64 = 9.81;

/// A PD on the CoM (its reference: the pad at the surface, then advancing into it at a constant
/// speed so the force grows until the structure gives way) and a PD on the attitude.
struct PlainPd {
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
    mixer: Mixer,
    period_s: f64,
    /// Previous CoM \[m\] in W, for the velocity.
    prev_p_c_W: Option<[f64; 3]>,
    /// Low-passed CoM velocity [m/s] in W.
    v_c_W_m_s: [f64; 3],
    /// How far the pad reference has advanced past the surface \[m\].
    advance_m: f64,
    last_position: PositionOutput,
    last_attitude: AttitudeOutput,
}

impl PlainPd {
    const KP_PER_S2: f64 = 6.0;
    const KD_PER_S: f64 = 4.0;
    /// Stiff enough that the contact's pitching moment (about 1 N m at a 10 N push) tilts the
    /// vehicle only a few degrees: `J kp` is 4.5 N m/rad about roll and pitch.
    const ATT_KP_PER_S2: [f64; 3] = [150.0, 150.0, 40.0];
    const ATT_KD_PER_S: [f64; 3] = [25.0, 25.0, 10.0];
    const MAX_TILT_RAD: f64 = 0.6;
    /// Speed at which the pad reference advances into the face once the pad is at it [m/s].
    const PUSH_SPEED_M_S: f64 = 0.05;
    /// The advance stops this far past the face \[m\] (the force is then `KP m` times it).
    const MAX_ADVANCE_M: f64 = 1.0;

    fn new(setup: &runner::Setup) -> Self {
        let p = &setup.controller;
        let hover = p.hover_thrust_n;
        let alloc = p.mixer.allocate(hover, &[0.0; 3]);
        Self {
            mass_kg: p.nominal.mass_kg,
            inertia_kg_m2: p.nominal.inertia_kg_m2,
            mixer: p.mixer,
            period_s: setup.scenario.timing.position_period_s,
            prev_p_c_W: None,
            v_c_W_m_s: [0.0; 3],
            advance_m: 0.0,
            last_position: PositionOutput { thrust_n: hover, ..PositionOutput::default() },
            last_attitude: AttitudeOutput {
                rotor_thrust_n: alloc.rotor_thrust_n,
                ..AttitudeOutput::default()
            },
        }
    }
}

#[allow(non_snake_case)]
impl FlightController for PlainPd {
    fn name(&self) -> &str {
        "plain-pd"
    }

    fn position_tick(&mut self, m: &PositionMeasurement) -> PositionOutput {
        let p_c = m.p_WC;
        if let Some(prev) = self.prev_p_c_W {
            for i in 0..3 {
                let v = (p_c[i] - prev[i]) / self.period_s;
                self.v_c_W_m_s[i] += 0.3 * (v - self.v_c_W_m_s[i]);
            }
        }
        self.prev_p_c_W = Some(p_c);
        // Pad reference: hold where it is without a surface; on the surface, advance into it.
        let (pad_ref, yaw_ref) = match m.surface {
            Some(s) => {
                let n_in = [s.yaw_s_rad.cos(), s.yaw_s_rad.sin()];
                let to_face = (s.p_WS[0] - m.p_WE[0]) * n_in[0] + (s.p_WS[1] - m.p_WE[1]) * n_in[1];
                if to_face < 0.02 {
                    self.advance_m = (self.advance_m + Self::PUSH_SPEED_M_S * self.period_s)
                        .min(Self::MAX_ADVANCE_M);
                }
                let d = self.advance_m;
                ([s.p_WS[0] + d * n_in[0], s.p_WS[1] + d * n_in[1], s.p_WS[2]], s.yaw_s_rad)
            }
            None => (m.p_WE, m.euler_rad[2]),
        };
        // The CoM reference keeps the measured CoM-to-pad offset.
        let a: [f64; 3] = core::array::from_fn(|i| {
            let e = pad_ref[i] - m.p_WE[i];
            Self::KP_PER_S2 * e - Self::KD_PER_S * self.v_c_W_m_s[i]
        });
        // Tilt the thrust towards the horizontal acceleration (in the yaw frame; FLU, ZYX).
        let (sy, cy) = m.euler_rad[2].sin_cos();
        let (ax_b, ay_b) = (cy * a[0] + sy * a[1], -sy * a[0] + cy * a[1]);
        let pitch = (ax_b / G_M_S2).atan().clamp(-Self::MAX_TILT_RAD, Self::MAX_TILT_RAD);
        let roll = (-ay_b / G_M_S2).atan().clamp(-Self::MAX_TILT_RAD, Self::MAX_TILT_RAD);
        let (r, p) = (m.euler_rad[0], m.euler_rad[1]);
        let thrust_n = self.mass_kg * (G_M_S2 + a[2]) / (r.cos() * p.cos()).max(0.5);
        self.last_position = PositionOutput {
            attitude_ref_rad: [roll, pitch, yaw_ref],
            thrust_n,
            joint_ref_rad: [-r, -p],
            ..PositionOutput::default()
        };
        self.last_position.internals.p_WE_ref = pad_ref;
        self.last_position
    }

    fn attitude_tick(&mut self, m: &AttitudeMeasurement) -> AttitudeOutput {
        let r = self.last_position.attitude_ref_rad;
        let tau_B_n_m: [f64; 3] = core::array::from_fn(|i| {
            let mut e = r[i] - m.euler_rad[i];
            if i == 2 {
                e = (e + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            self.inertia_kg_m2[i]
                * (Self::ATT_KP_PER_S2[i] * e - Self::ATT_KD_PER_S[i] * m.omega_B_rad_s[i])
        });
        let alloc = self.mixer.allocate(self.last_position.thrust_n, &tau_B_n_m);
        self.last_attitude = AttitudeOutput {
            rotor_thrust_n: alloc.rotor_thrust_n,
            joint_ref_rad: [-m.euler_rad[0], -m.euler_rad[1]],
            ..AttitudeOutput::default()
        };
        let it = &mut self.last_attitude.internals;
        it.achieved_thrust_n = alloc.achieved[0];
        it.achieved_torque_B_n_m = [alloc.achieved[1], alloc.achieved[2], alloc.achieved[3]];
        it.allocation_saturated = alloc.saturated;
        it.roll_pitch_scale = alloc.roll_pitch_scale;
        it.yaw_scale = alloc.yaw_scale;
        self.last_attitude
    }

    fn last_position_output(&self) -> &PositionOutput {
        &self.last_position
    }

    fn last_attitude_output(&self) -> &AttitudeOutput {
        &self.last_attitude
    }
}

/// What one run of the example gives: the outcome, how far the structure moved, the peak tilt.
struct Summary {
    completed: bool,
    outcome: String,
    moved_m: f64,
    peak_tilt_deg: f64,
    rows: usize,
}

/// Run the scenario at `path` with [`PlainPd`] through `runner::run_setup_with`.
fn run(path: &std::path::Path) -> Result<Summary, Box<dyn std::error::Error>> {
    let setup = runner::prepare(&Scenario::from_file(path)?)?;
    let mut controller = PlainPd::new(&setup);
    let r = runner::run_setup_with(&setup, &mut controller, &mut |_| {});
    let (first, last) = (r.log.rows.first().ok_or("no log rows")?, r.log.rows.last().unwrap());
    let moved_m = ((last.structure_x_m - first.structure_x_m).powi(2)
        + (last.structure_y_m - first.structure_y_m).powi(2))
    .sqrt();
    let peak_tilt_deg = r.log.rows.iter().map(|x| x.tilt_rad).fold(0.0, f64::max).to_degrees();
    Ok(Summary {
        completed: r.outcome.is_completed(),
        outcome: r.outcome.reason(),
        moved_m,
        peak_tilt_deg,
        rows: r.log.rows.len(),
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join("scenarios/cart-33kg.toml"));
    let s = run(&path)?;
    println!(
        "{}: controller plain-pd, outcome {}{}, structure moved {:.3} m, peak tilt {:.1} deg, {} log rows",
        path.display(),
        s.outcome,
        if s.completed { "" } else { " (the run ended early)" },
        s.moved_m,
        s.peak_tilt_deg,
        s.rows
    );
    Ok(())
}

/// `cargo test` runs this (the example has `test = true` in crates/uam-run/Cargo.toml): the
/// plug-in controller, built outside every crate, pushes the 33 kg cart through the runner.
#[cfg(test)]
mod tests {
    #[test]
    fn plain_pd_pushes_the_33kg_cart_through_the_flight_controller_boundary() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let s = super::run(&root.join("scenarios/cart-33kg.toml")).expect("the example runs");
        assert!(s.completed, "outcome {}", s.outcome);
        assert!(s.moved_m > 0.3, "the cart moved only {:.3} m", s.moved_m);
        assert!(s.peak_tilt_deg < 50.0, "peak tilt {:.1} deg", s.peak_tilt_deg);
        assert!(s.rows > 100, "{} log rows", s.rows);
    }
}
