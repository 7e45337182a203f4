//! The composed controller on a toy whole-vehicle plant pushing a rolling cart with stiction:
//! translational point mass with thrust along the tilted body z (mass 10 % above nominal), attitude
//! following its reference with a first-order lag, a compliant contact on the end-effector, and a
//! 33 kg cart with break-away friction. The `dob` variant must approach, build up tilt until the cart
//! breaks away, and push it, with the tilt reference under 50 deg; `pd` must stall against it.

use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, Phase,
    PositionMeasurement, SurfaceMeasurement, Variant, VehicleNominal,
};

const G: f64 = 9.81;

struct Outcome {
    cart_travel_m: f64,
    peak_pitch_ref_deg: f64,
    pushed: bool,
    peak_delta_m: f64,
}

fn run(variant: Variant) -> Outcome {
    let nominal = VehicleNominal::s500();
    let params = ControllerParams::new(ControllerConfig::default(), nominal, variant).unwrap();
    let mut c = Controller::new(params);
    let m_true = 1.1 * nominal.mass_kg;
    let (k_c, c_c) = (5000.0, 100.0); // contact stiffness [N/m], damping [N s/m]
    let (m_cart, mu_s, mu_k) = (33.0, 0.035, 0.028);
    let offset = [0.45, 0.0, -0.05]; // end-effector from CoM in B (yaw 0)
    let (mut p, mut v) = ([0.0, 0.0, 1.0f64], [0.0f64; 3]);
    let mut e = [0.0f64; 3];
    let (mut x_s, mut v_s) = (1.0f64, 0.0f64);
    let x_s0 = x_s;
    let dt = 0.001;
    let mut out =
        Outcome { cart_travel_m: 0.0, peak_pitch_ref_deg: 0.0, pushed: false, peak_delta_m: 0.0 };
    let mut cmd = *c.last_position_output();
    for k in 0..20_000 {
        let p_e = [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]];
        if k % 10 == 0 {
            cmd = c.position_tick(&PositionMeasurement {
                t_s: k as f64 * dt,
                p_WC: p,
                p_WE: p_e,
                euler_rad: e,
                surface: Some(SurfaceMeasurement { p_WS: [x_s, 0.0, 0.95], yaw_s_rad: 0.0 }),
            });
            out.peak_pitch_ref_deg =
                out.peak_pitch_ref_deg.max(cmd.attitude_ref_rad[1].to_degrees());
            out.peak_delta_m = out.peak_delta_m.max(cmd.internals.delta_m);
            out.pushed |= cmd.internals.phase == Phase::Push;
        }
        if k % 4 == 0 {
            let a = c.attitude_tick(&AttitudeMeasurement {
                euler_rad: e,
                omega_B_rad_s: [0.0; 3],
                joint_rad: [0.0; 2],
            });
            assert!(a.rotor_thrust_n.iter().all(|f| (0.0..=20.0).contains(f)));
        }
        // Attitude: first-order lag (0.05 s) toward the reference.
        for i in 0..3 {
            e[i] += dt / 0.05 * (cmd.attitude_ref_rad[i] - e[i]);
        }
        // Contact along x.
        let pen = p_e[0] - x_s;
        let f_c = if pen > 0.0 { (k_c * pen + c_c * (v[0] - v_s)).max(0.0) } else { 0.0 };
        // Cart with Karnopp stiction.
        if v_s == 0.0 && f_c <= mu_s * m_cart * G {
            v_s = 0.0;
        } else {
            let v_new = v_s + dt * (f_c - mu_k * m_cart * G) / m_cart;
            v_s = v_new.max(0.0);
        }
        x_s += dt * v_s;
        // Vehicle: m a = T R e3 - m g e3 - f_c e1.
        let (sr, cr, sp, cp, sy, cy) =
            (e[0].sin(), e[0].cos(), e[1].sin(), e[1].cos(), e[2].sin(), e[2].cos());
        let r_e3 = [cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr];
        let t = cmd.thrust_n;
        let a = [(t * r_e3[0] - f_c) / m_true, t * r_e3[1] / m_true, t * r_e3[2] / m_true - G];
        for i in 0..3 {
            v[i] += dt * a[i];
            p[i] += dt * v[i];
        }
        assert!(p.iter().chain(&v).all(|x| x.is_finite()));
    }
    out.cart_travel_m = x_s - x_s0;
    out
}

#[test]
fn dob_pushes_the_cart_and_pd_stalls() {
    let dob = run(Variant::Dob);
    let pd = run(Variant::Pd);
    let pid = run(Variant::Pid);
    for (n, o) in [("dob", &dob), ("pd", &pd), ("pid", &pid)] {
        println!(
            "{n}: cart travel {:.3} m, peak pitch ref {:.1} deg, peak delta {:.3} m",
            o.cart_travel_m, o.peak_pitch_ref_deg, o.peak_delta_m
        );
    }
    assert!(dob.pushed && pd.pushed);
    // pid's integrator builds the force past the break-away, with the penetration at its cap
    // (measured 0.39 m against dob's 1.04 m).
    assert!(
        pid.cart_travel_m > 0.3 && pid.cart_travel_m < dob.cart_travel_m,
        "pid {}",
        pid.cart_travel_m
    );
    assert!(
        pid.peak_delta_m > dob.peak_delta_m,
        "pid {} m, dob {} m",
        pid.peak_delta_m,
        dob.peak_delta_m
    );
    assert!(dob.cart_travel_m > 0.3, "dob must move the cart");
    assert!(pd.cart_travel_m < 0.01, "pd cannot exceed break-away with delta <= delta_max");
    // Break-away needs about 11 N: atan(11.3 / 29) = 21 deg of pitch, under the 50 deg limit.
    assert!(dob.peak_pitch_ref_deg > 15.0 && dob.peak_pitch_ref_deg < 50.0);
    assert!(dob.peak_delta_m > 0.0 && dob.peak_delta_m <= 0.5);
}
