//! The tilt-reference extraction, the `pid` baseline, variant switches, arm references and determinism
//! of the composed controller.

use proptest::prelude::*;
use uam_control::dob_horizontal::tilt_reference;
use uam_control::position::{CascadedPid, CascadedPidGains};
use uam_control::q_filter::QFilterParams;
use uam_control::velocity_estimator::VelocityEstimator;
use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    SurfaceMeasurement, Variant, VehicleNominal,
};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    /// Within the limit, the extracted angles reproduce Phi_r exactly (Phi = [c(r) s(p); s(r)]);
    /// beyond it, Phi keeps its direction with |Phi| = sin(tilt); both angles and the total tilt
    /// stay within the limit.
    #[test]
    fn tilt_extraction_inverts_phi_and_limits_tilt(p0 in -2.0f64..2.0, p1 in -2.0f64..2.0, deg in 5.0f64..60.0) {
        let s_max = deg.to_radians().sin();
        let t = tilt_reference([p0, p1], s_max);
        let n = (p0 * p0 + p1 * p1).sqrt();
        let expect = if n > s_max { [p0 * s_max / n, p1 * s_max / n] } else { [p0, p1] };
        prop_assert_eq!(t.limited, n > s_max);
        let (r, p) = (t.roll_rad, t.pitch_rad);
        prop_assert!((r.cos() * p.sin() - expect[0]).abs() < 1e-12 && (r.sin() - expect[1]).abs() < 1e-12);
        prop_assert!((t.phi_applied[0] - expect[0]).abs() < 1e-12 && (t.phi_applied[1] - expect[1]).abs() < 1e-12);
        let lim = deg.to_radians() + 1e-12;
        prop_assert!(r.abs() <= lim && p.abs() <= lim && (r.cos() * p.cos()).acos() <= lim + 1e-9);
    }
}

/// GIVEN a double integrator with a constant disturbance, WHEN the PX4-style cascade runs, THEN its
/// integral removes the steady-state error (a PD would keep d / kp), and the speed limit holds.
#[test]
fn pid_baseline_rejects_constant_disturbance_with_speed_limit() {
    let g = CascadedPidGains {
        pos_kp_per_s: [1.0, 1.0, 1.5],
        vel_kp_per_s: [2.5, 2.5, 5.0],
        vel_ki_per_s2: [1.0, 1.0, 2.0],
        vel_kd: [0.0; 3],
        max_speed_xy_m_s: 0.5,
        max_speed_z_m_s: 0.7,
        integral_limit_m_s2: 9.0,
    };
    let h = 0.01;
    let vf = QFilterParams::new(1.0, 2.0, 0.02, h).unwrap();
    let mut est = VelocityEstimator::<3>::new();
    let mut pid = CascadedPid::new();
    let (mut p, mut v) = ([0.0f64; 3], [0.0f64; 3]);
    let d = [-2.0, 1.0, -3.0];
    let goal = [3.0, -2.0, 1.0];
    let mut max_xy_speed: f64 = 0.0;
    for _ in 0..3000 {
        let (v_hat, a_hat) = est.update(&vf, &p);
        let a = pid.update(&g, h, goal, p, v_hat, a_hat);
        for _ in 0..10 {
            for i in 0..3 {
                v[i] += 0.001 * (a[i] + d[i]);
                p[i] += 0.001 * v[i];
            }
        }
        max_xy_speed = max_xy_speed.max((v[0] * v[0] + v[1] * v[1]).sqrt());
    }
    for i in 0..3 {
        assert!((p[i] - goal[i]).abs() < 1e-3, "axis {i}: {} vs {}", p[i], goal[i]);
        assert!((pid.integral_m_s2()[i] + d[i]).abs() < 1e-3, "integral learns -d");
    }
    assert!(max_xy_speed < 0.5 * 1.3, "speed limit (with velocity-loop overshoot): {max_xy_speed}");
}

fn measurement(k: usize) -> (PositionMeasurement, AttitudeMeasurement) {
    let t = k as f64 * 0.01;
    let e = [0.02 * (3.0 * t).sin(), 0.1 + 0.05 * (2.0 * t).cos(), 0.3];
    (
        PositionMeasurement {
            t_s: t,
            p_WC: [0.1 * t, 0.01 * t.sin(), 1.0],
            p_WE: [0.1 * t + 0.45, 0.0, 0.95],
            euler_rad: e,
            surface: Some(SurfaceMeasurement {
                p_WS: [1.0 + 0.01 * t, 0.0, 0.95],
                yaw_s_rad: 0.05,
            }),
        },
        AttitudeMeasurement {
            euler_rad: e,
            omega_B_rad_s: [0.1, -0.05, 0.01],
            joint_rad: [-e[0], -e[1]],
        },
    )
}

/// Same inputs, same outputs, bit for bit (two controllers, and one controller after `reset`).
#[test]
fn deterministic_and_reset_restores_the_initial_state() {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), Variant::Dob)
            .unwrap();
    let mut a = Controller::new(params);
    let mut b = Controller::new(params);
    let mut trace = Vec::new();
    for k in 0..1000 {
        let (pm, am) = measurement(k);
        let (pa, pb) = (a.position_tick(&pm), b.position_tick(&pm));
        assert_eq!(pa, pb);
        let (aa, ab) = (a.attitude_tick(&am), b.attitude_tick(&am));
        assert_eq!(aa, ab);
        trace.push((pa.thrust_n.to_bits(), aa.rotor_thrust_n.map(f64::to_bits)));
    }
    a.reset();
    for (k, t) in trace.iter().enumerate() {
        let (pm, am) = measurement(k);
        let p = a.position_tick(&pm);
        let at = a.attitude_tick(&am);
        assert_eq!((p.thrust_n.to_bits(), at.rotor_thrust_n.map(f64::to_bits)), *t);
    }
}

/// The variants switch the observers as docs/CONTROLLER.md says, and the arm references are -[roll, pitch].
#[test]
fn variants_switch_the_observers_and_arm_follows_attitude() {
    for v in Variant::ALL {
        let params =
            ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), v).unwrap();
        let mut c = Controller::new(params);
        let (mut any_u, mut any_z, mut any_f, mut any_i) = (false, false, false, false);
        for k in 0..300 {
            let (pm, am) = measurement(k);
            let p = c.position_tick(&pm);
            let a = c.attitude_tick(&am);
            assert_eq!(p.joint_ref_rad, [-pm.euler_rad[0], -pm.euler_rad[1]]);
            assert_eq!(a.joint_ref_rad, [-am.euler_rad[0], -am.euler_rad[1]]);
            assert!((p.attitude_ref_rad[2] - 0.05).abs() < 1e-15, "yaw reference = surface yaw");
            any_u |= p.internals.u_u_m_s2 != [0.0; 2];
            any_z |= p.internals.u_z_sqrt_kg_m_s2 != 0.0;
            any_f |= a.internals.u_f_sqrt_kg_m_rad_s2 != [0.0; 3];
            any_i |= p.internals.pid_integral_m_s2 != [0.0; 3];
        }
        let both = matches!(v, Variant::Dob | Variant::DobPaper);
        assert_eq!(any_u, both, "{v}: horizontal DOB");
        assert_eq!(any_z, both || v == Variant::DobF, "{v}: altitude DOB");
        assert_eq!(any_f, both || v == Variant::DobF, "{v}: attitude DOB");
        assert_eq!(any_i, v == Variant::Pid, "{v}: pid integral");
    }
}

/// The altitude DOB's command filter is fed the collective thrust the allocation achieved, as the
/// attitude channels are fed the achieved torque: GIVEN a vertical plant `m z'' = T_achieved - m g +
/// m d` (level, true mass = nominal) and a one-second burst of roll error so large that the
/// allocation's air-mode moves the collective away from the commanded thrust, THEN the altitude
/// DOB's estimate stays on the true disturbance `d` throughout (fed the commanded thrust instead,
/// it reads the allocation's shift as a disturbance: an error of `(T_achieved - T) / m`, 7.4 m/s^2
/// here, against 0.04 m/s^2 during the burst and 0.0007 after it when fed the achieved thrust).
#[test]
fn altitude_dob_is_fed_the_achieved_collective_thrust() {
    // Rotors of 10 N (hover 6.6 N each): a 4.5 N m roll torque cannot be met at the hover collective.
    let mut vehicle = VehicleNominal::s500();
    for r in &mut vehicle.rotors {
        r.thrust_max_n = 10.0;
    }
    // The plant's thrust is instantaneous and its height undelayed: the nominal model says so.
    let mut config = ControllerConfig::default();
    config.dob.model_rotor_lag = false;
    config.dob.position_delay_s = 0.0;
    let params = ControllerParams::new(config, vehicle, Variant::Dob).unwrap();
    let (pos_steps, att_steps) = (
        (params.config.position_period_s / 0.001).round() as usize,
        (params.config.attitude_period_s / 0.001).round() as usize,
    );
    let m = params.nominal.mass_kg;
    let g = uam_control::math::GRAVITY_M_S2;
    let d = -0.8;
    let mut c = Controller::new(params);
    let (mut z, mut vz) = (1.0f64, 0.0f64);
    let mut t_achieved = params.hover_thrust_n;
    let (mut max_err_burst, mut max_shift, mut max_err_after): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..8000 {
        let t = k as f64 * 0.001;
        if k % pos_steps == 0 {
            let p = c.position_tick(&PositionMeasurement {
                t_s: t,
                p_WC: [0.0, 0.0, z],
                p_WE: [0.45, 0.0, z - 0.05],
                euler_rad: [0.0; 3],
                surface: None,
            });
            let err = (p.internals.d_z_hat_m_s2 - d).abs();
            if (3.0..4.0).contains(&t) {
                max_err_burst = max_err_burst.max(err);
            } else if t > 6.0 {
                max_err_after = max_err_after.max(err);
            }
        }
        if k % att_steps == 0 {
            let burst = (3.0..4.0).contains(&t);
            let (roll, rate) = if burst { (0.8, -8.0) } else { (0.0, 0.0) };
            let a = c.attitude_tick(&AttitudeMeasurement {
                euler_rad: [roll, 0.0, 0.0],
                omega_B_rad_s: [rate, 0.0, 0.0],
                joint_rad: [0.0; 2],
            });
            t_achieved = a.internals.achieved_thrust_n;
            max_shift = max_shift.max((t_achieved - c.last_position_output().thrust_n).abs());
        }
        vz += 0.001 * (t_achieved / m - g + d);
        z += 0.001 * vz;
    }
    assert!(max_shift > 5.0, "the burst shifts the collective: {max_shift} N");
    assert!(max_err_burst < 0.1, "estimate during the burst: error {max_err_burst} m/s^2");
    assert!(max_err_after < 0.005, "estimate after it: error {max_err_after} m/s^2");
}

/// A position loop flown without this controller's attitude loop (a companion computer, the
/// autopilot's attitude loop tracking the setpoints) feeds the altitude DOB through
/// `note_collective_command`, once per attitude period: GIVEN a vertical plant under a disturbance
/// and a thrust step (the reference climbs), a controller ticking its attitude loop at level
/// attitude (the allocation unsaturated: it achieves the commanded collective) and one fed the
/// commanded thrust by `note_collective_command` give the same position outputs to rounding;
/// without the calls (the thrust taken as applied at once) they differ.
#[test]
fn collective_command_feeds_the_altitude_dob_as_attitude_ticks_do() {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), Variant::Dob)
            .unwrap();
    let (pos_steps, att_steps) = (
        (params.config.position_period_s / 0.001).round() as usize,
        (params.config.attitude_period_s / 0.001).round() as usize,
    );
    let m = params.nominal.mass_kg;
    let g = uam_control::math::GRAVITY_M_S2;
    let d = -0.8;
    let mut a = Controller::new(params);
    let mut b = Controller::new(params);
    let mut c = Controller::new(params);
    let (mut z, mut vz) = (1.0f64, 0.0f64);
    let (mut max_ab, mut max_ac): (f64, f64) = (0.0, 0.0);
    for k in 0..6000 {
        let t = k as f64 * 0.001;
        if k % att_steps == 0 && k > 0 {
            a.attitude_tick(&AttitudeMeasurement {
                euler_rad: [0.0; 3],
                omega_B_rad_s: [0.0; 3],
                joint_rad: [0.0; 2],
            });
            b.note_collective_command(b.last_position_output().thrust_n);
        }
        if k % pos_steps == 0 {
            let z_meas = if t < 2.0 { z } else { z - 0.3 };
            let m_p = PositionMeasurement {
                t_s: t,
                p_WC: [0.0, 0.0, z_meas],
                p_WE: [0.45, 0.0, z_meas - 0.05],
                euler_rad: [0.0; 3],
                surface: None,
            };
            let (pa, pb, pc) =
                (a.position_tick(&m_p), b.position_tick(&m_p), c.position_tick(&m_p));
            max_ab = max_ab
                .max((pa.thrust_n - pb.thrust_n).abs())
                .max((pa.internals.d_z_hat_m_s2 - pb.internals.d_z_hat_m_s2).abs());
            max_ac = max_ac.max((pa.thrust_n - pc.thrust_n).abs());
        }
        let thrust = a.last_position_output().thrust_n;
        vz += 0.001 * (thrust / m - g + d);
        z += 0.001 * vz;
    }
    assert!(max_ab < 1e-9, "fed by note_collective_command: {max_ab}");
    assert!(max_ac > 1e-3, "without it the outputs differ: {max_ac}");
}

/// An end-effector reference set from outside replaces Algorithm 1: the position loop's reference
/// is that target (phase approach, no penetration) and its CoM reference the target less the
/// measured pad-to-CoM offset; `None` gives the reference back to Algorithm 1 (its phase that of a
/// controller that never had a target); a non-finite target is refused.
#[test]
fn an_external_end_effector_target_replaces_algorithm_1() {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), Variant::Dob)
            .unwrap();
    let mut c = Controller::new(params);
    let target = [0.4, 0.1, 0.95];
    assert!(!c.set_end_effector_target(Some(([f64::NAN, 0.0, 0.0], 0.0))));
    assert!(c.set_end_effector_target(Some((target, 0.2))));
    for k in 0..50 {
        let (pm, am) = measurement(k);
        let out = c.position_tick(&pm);
        c.attitude_tick(&am);
        let it = out.internals;
        assert_eq!(it.p_WE_ref, target);
        assert_eq!(it.delta_m, 0.0);
        let off = [pm.p_WE[0] - pm.p_WC[0], pm.p_WE[1] - pm.p_WC[1], pm.p_WE[2] - pm.p_WC[2]];
        // (The configuration turns the offset to the yaw reference: its length stays.)
        let got = [target[0] - it.q_u_r_m[0], target[1] - it.q_u_r_m[1]];
        assert!((got[0].hypot(got[1]) - off[0].hypot(off[1])).abs() < 1e-12, "tick {k}");
        assert!((target[2] - it.z_r_m - off[2]).abs() < 1e-12, "tick {k}");
        assert!((out.attitude_ref_rad[2] - 0.2).abs() < 1e-12);
    }
    assert!(c.set_end_effector_target(None));
    let mut fresh = Controller::new(params);
    let (pm, _) = measurement(0);
    let (a, b) = (c.position_tick(&pm), fresh.position_tick(&pm));
    assert_eq!(a.internals.phase, b.internals.phase);
    assert_ne!(a.internals.p_WE_ref, target);
}
