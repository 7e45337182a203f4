//! A user's own controller in every `uam` command: a plain PD on the CoM and on the attitude
//! pushing a structure (no disturbance observer, no Algorithm 1), registered as `plain-pd`.
//!
//! The runner calls [`FlightController::position_tick`] every `timing.position_period_s` and
//! [`FlightController::attitude_tick`] every `timing.attitude_period_s` with the measurements
//! (motion capture, gyro, encoders through the estimator), and applies the returned rotor thrusts
//! and joint references (docs/OWN_CONTROLLER.md). [`registry`] adds the controller to the built-in
//! ones; `src/main.rs` hands it to `uam_cli::main_with`, which gives the whole command line:
//!
//! ```text
//! cargo run --release -p own-controller -- run scenarios/cart-33kg.toml --controller plain-pd
//! cargo run --release -p own-controller -- compare scenarios/cart-33kg.toml --controllers plain-pd,pd,dob
//! ```

#![allow(non_snake_case)] // frame-annotated names (docs/MODEL.md, "Conventions")

use uam_control::allocation::Mixer;
use uam_control::{
    AttitudeMeasurement, AttitudeOutput, FlightController, PositionMeasurement, PositionOutput,
};
use uam_run::runner;
use uam_run::{ControllerRegistry, CustomController};

/// Standard gravity [m/s^2].
const G_M_S2: f64 = 9.81;

/// A PD on the CoM (its reference: the pad at the surface, then advancing into it at a constant
/// speed so the force grows until the structure gives way) and a PD on the attitude.
#[derive(Debug, Clone)]
pub struct PlainPd {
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

    /// The controller for a prepared run: the nominal mass and inertia, the mixer and the hover
    /// thrust of the setup's controller parameters (from the robot file), the position period.
    pub fn new(setup: &runner::Setup) -> Self {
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
        NAME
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

/// The name the controller is registered under (and its summaries' `controller`).
pub const NAME: &str = "plain-pd";

/// The built-in controllers and [`PlainPd`] as `plain-pd`.
pub fn registry() -> ControllerRegistry {
    ControllerRegistry::builtins()
        .with(CustomController::new(NAME, |setup| Box::new(PlainPd::new(setup))))
        .expect("plain-pd is a new name")
}
