//! The recommended `dob`'s nominal models (docs/ROBUSTNESS.md) on toy plants that match them
//! exactly, against the printed design (`dob-paper`) on the same plants:
//! - attitude: a roll axis whose torque reaches the body through the rotors' 30 ms first-order lag;
//!   with the lag in the nominal model the attitude DOB's estimate stays on the true disturbance
//!   through a reference step, without it the estimate swings by the lag's torque error;
//! - horizontal: a point mass whose position reaches the controller 11 ms late (the default
//!   `dob.position_delay_s`) while the tilt is measured at once; fed the measured tilt delayed to the
//!   position's instant, the horizontal DOB's estimate stays on the true disturbance while the
//!   vehicle sways, fed the commanded tilt it reads the attitude loop's and the delay's error.

use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    Variant, VehicleNominal,
};

/// Largest attitude-DOB estimate error [rad/s^2] on a roll axis `J theta'' = lag(tau) + J d` over
/// a roll-reference step of 0.3 rad at 1 s (after the start-up, 0.5-3 s).
fn roll_estimate_error(variant: Variant) -> f64 {
    let nominal = VehicleNominal::s500();
    let params = ControllerParams::new(ControllerConfig::default(), nominal, variant).unwrap();
    let tau_s = nominal.rotors[0].time_constant_s;
    assert_eq!(tau_s, 0.03);
    let j = nominal.inertia_kg_m2[0];
    let d = 4.0; // rad/s^2
    let mut c = Controller::new(params);
    let dt = 1e-4;
    let (mut th, mut w, mut torque) = (0.0f64, 0.0f64, 0.0f64);
    let mut cmd = 0.0;
    let mut worst: f64 = 0.0;
    let att_steps = (params.config.attitude_period_s / dt).round() as usize;
    for k in 0..30_000 {
        let t = k as f64 * dt;
        if k % att_steps == 0 {
            let r = if t >= 1.0 { 0.3f64 } else { 0.0 };
            let (s, co) = ((r / 2.0).sin(), (r / 2.0).cos());
            assert!(c.set_attitude_target([co, s, 0.0, 0.0], params.hover_thrust_n));
            let a = c.attitude_tick(&AttitudeMeasurement {
                euler_rad: [th, 0.0, 0.0],
                omega_B_rad_s: [w, 0.0, 0.0],
                joint_rad: [0.0; 2],
            });
            cmd = a.internals.achieved_torque_B_n_m[0];
            if t > 0.5 {
                worst = worst.max((a.internals.d_f_hat_rad_s2[0] - d).abs());
            }
        }
        // The rotors' first-order lag (exact for the held command), then the rigid body.
        torque = cmd + (torque - cmd) * (-dt / tau_s).exp();
        let acc = torque / j + d;
        th += dt * w + 0.5 * dt * dt * acc;
        w += dt * acc;
    }
    worst
}

#[test]
fn attitude_dob_with_the_rotor_lag_reads_the_true_disturbance_through_a_step() {
    let robust = roll_estimate_error(Variant::Dob);
    let paper = roll_estimate_error(Variant::DobPaper);
    // The step's torque error through a 30 ms lag is tens of rad/s^2; with the lag modelled only
    // the discretization remains.
    assert!(robust < 0.5, "dob: {robust} rad/s^2");
    assert!(paper > 10.0 * robust, "dob-paper: {paper} rad/s^2 against dob {robust}");
}

/// An attitude-loop error the controller measures: 0.05 rad at 0.5 Hz.
fn sway(t: f64) -> f64 {
    0.05 * (std::f64::consts::PI * t).sin()
}

/// Largest horizontal-DOB estimate error [m/s^2] on `x'' = g sin(pitch) + d`, where the true pitch
/// follows the reference through a first-order 0.1 s lag (an attitude loop) plus a measured sway,
/// and the controller sees the position 11 ms late and the pitch at once; the controller is told
/// `delay_s`.
fn horizontal_estimate_error(variant: Variant, delay_s: f64) -> f64 {
    let plant_delay_s = 0.011;
    let nominal = VehicleNominal::s500();
    let mut config = ControllerConfig::default();
    config.dob.position_delay_s = delay_s;
    let params = ControllerParams::new(config, nominal, variant).unwrap();
    let g = params.dob_u.g_bar_m_s2;
    let d = -0.6; // m/s^2 along x
    let mut c = Controller::new(params);
    let dt = 1e-3;
    let pos_steps = (params.config.position_period_s / dt).round() as usize;
    let delay_steps = (plant_delay_s / dt).round() as usize;
    let mut hist = vec![0.0f64; 20_000];
    let (mut x, mut v, mut pitch) = (0.0f64, 0.0f64, 0.0f64);
    let mut pitch_ref = 0.0;
    let mut worst: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * dt;
        hist[k] = x;
        if k % pos_steps == 0 {
            let x_meas = hist[k.saturating_sub(delay_steps)];
            let p = c.position_tick(&PositionMeasurement {
                t_s: t,
                p_WC: [x_meas, 0.0, 1.0],
                p_WE: [x_meas + 0.45, 0.0, 0.95],
                euler_rad: [0.0, pitch + sway(t), 0.0],
                surface: None,
            });
            pitch_ref = p.attitude_ref_rad[1];
            if t > 4.0 {
                worst = worst.max((p.internals.d_u_hat_m_s2[0] - d).abs());
            }
        }
        pitch += dt / 0.1 * (pitch_ref - pitch);
        let acc = g * (pitch + sway(t)).sin() + d;
        x += dt * v + 0.5 * dt * dt * acc;
        v += dt * acc;
    }
    worst
}

#[test]
fn horizontal_dob_fed_the_delayed_measured_tilt_reads_the_true_disturbance() {
    let robust = horizontal_estimate_error(Variant::Dob, 0.011);
    let undelayed = horizontal_estimate_error(Variant::Dob, 0.0);
    let paper = horizontal_estimate_error(Variant::DobPaper, 0.011);
    assert!(robust < 0.05, "dob: {robust} m/s^2");
    assert!(undelayed > 3.0 * robust, "dob without the delay: {undelayed} against {robust}");
    assert!(paper > 3.0 * robust, "dob-paper: {paper} against {robust}");
}
