//! The shared calibration of the controller: set once here, the same for every experiment, applied
//! before a scenario's own `[controller_config]` overrides (which the paper's five scenarios do
//! not use). The plant's calibration (friction, contact stiffness) is the simulator's defaults
//! (`uam_sim::structures`, `uam_sim::contact`), which scenario files cannot override.
//!
//! Only what the paper does not give is set, each with its physical reason:
//! - `dob.saturation_attitude_rad_s2 = {linear 200, bound 300}` rad/s^2. The pad pushes 0.45 m
//!   ahead of and 0.05 m below the centre of mass (more below once the vehicle pitches), and its
//!   friction acts at the 0.45 m lever, so a 30 N push is a pitching moment of a few N m, over
//!   100 rad/s^2 on `J_m = 0.03 kg m^2`. The attitude DOB must be able to cancel it (CONTROL.md
//!   makes the same remark for the horizontal bound); with the controller crate's generic
//!   60 rad/s^2 bound (1.8 N m) the pitch ran away past 70 deg on both carts. The bound
//!   300 rad/s^2 (9 N m) is above the rotors' pitch authority (about 6.8 N m), so the allocation,
//!   not the observer, is the limit.
//! - `limits.tilt_limit_deg = 40`: the attitude reference's tilt limit, inside CONTROL.md's
//!   `(0, 60]`. Against a face that does not give way (the wall, or a cart before break-away) the
//!   horizontal DOB drives the reference to this limit and the pitch then overshoots it by about
//!   5 deg under the contact moment (measured: wall 45.5 deg at a 40 deg limit, 52.5 deg at 45),
//!   so 40 deg keeps the tilt under the paper's 50 deg; it still leaves room for the 42 kg cart's
//!   break-away tilt (about 32 deg with the robot file's 2.51 kg: `uam_sim::structures`).
//! - Yaw: `attitude.kp_per_s[2] = 6`, `attitude.rate_kp_per_s[2] = 16` (the crate's generic 3 and
//!   8, doubled). Pushing through a pad 0.45 m ahead of the CoM is a negative yaw spring of about
//!   `0.45 F` N m/rad (11 N m/rad at 25 N) while the rotors' drag gives only about 0.6 N m of yaw
//!   torque, so yaw must be held tightly before it grows; with the generic gains the 42 kg cart's
//!   yaw diverged once the cart moved. Roll and pitch keep the crate's values.

use uam_control::ControllerConfig;

/// The controller configuration every experiment starts from.
pub fn controller_config() -> ControllerConfig {
    let mut c = ControllerConfig::default();
    c.dob.saturation_attitude_rad_s2.linear = 200.0;
    c.dob.saturation_attitude_rad_s2.bound = 300.0;
    c.limits.tilt_limit_deg = 40.0;
    c.attitude.kp_per_s[2] = 6.0;
    c.attitude.rate_kp_per_s[2] = 16.0;
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use uam_control::{ControllerParams, Variant, VehicleNominal};

    #[test]
    fn calibration_is_valid_for_every_variant() {
        for v in Variant::ALL {
            ControllerParams::new(controller_config(), VehicleNominal::s500(), v).unwrap();
        }
    }

    #[test]
    fn attitude_bound_covers_the_contact_moment_of_a_30_n_push() {
        // 30 N at 0.14 m below the CoM on J_m = 0.03 kg m^2.
        let needed = 30.0 * 0.14 / 0.03;
        assert!(controller_config().dob.saturation_attitude_rad_s2.linear > needed);
    }
}
