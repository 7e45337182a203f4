//! Tests of the pad-on-face contact law (docs/MODEL.md, "Contact").

#![allow(non_snake_case)]

use nalgebra::Vector3;
use proptest::prelude::*;
use uam_sim::contact::{ContactParams, Face, pad_contact};

const R: f64 = 0.03;

/// A vertical 0.6 x 0.8 m face at x = 1, facing -x (toward a vehicle at the origin).
fn face() -> Face {
    Face {
        center_W: Vector3::new(1.0, 0.0, 1.0),
        normal_W: Vector3::new(-1.0, 0.0, 0.0),
        tangent_W: Vector3::new(0.0, -1.0, 0.0),
        half_width_m: 0.3,
        half_height_m: 0.4,
    }
}

fn zero() -> Vector3<f64> {
    Vector3::zeros()
}

#[test]
fn binormal_of_a_vertical_face_points_up() {
    let b = face().binormal_W();
    assert!((b - Vector3::z()).norm() < 1e-15, "binormal {b}");
}

#[test]
fn static_penetration_gives_spring_force_along_the_normal() {
    let p = ContactParams::default();
    let d0 = 0.002;
    // Pad centre at x = 1 - R + d0: penetration d0.
    let pad = Vector3::new(1.0 - R + d0, 0.1, 1.2);
    let c = pad_contact(&p, &face(), &pad, &zero(), &zero(), R);
    assert!(c.active);
    assert!((c.penetration_m - d0).abs() < 1e-15);
    assert!((c.normal_force_n - p.stiffness_n_per_m * d0).abs() < 1e-9);
    let expected = Vector3::new(-p.stiffness_n_per_m * d0, 0.0, 0.0);
    assert!((c.force_on_pad_W - expected).norm() < 1e-9);
    assert_eq!(c.friction_force_W, zero());
    // The contact point lies on the face plane, under the pad centre.
    assert!((c.contact_point_W - Vector3::new(1.0, 0.1, 1.2)).norm() < 1e-12);
    // Moment about a vehicle centre of mass 0.45 m in front of the face and 0.2 m above the contact
    // point: r = (0.45, 0, -0.2), F = (-10, 0, 0), r x F = (0, 2, 0) N m.
    let m = c.moment_on_pad_about_W(&Vector3::new(0.55, 0.1, 1.4));
    assert!((m - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-9, "{m}");
}

#[test]
fn no_contact_when_separated_or_outside_the_rectangle_or_behind() {
    let p = ContactParams::default();
    let f = face();
    // Just separated.
    let c = pad_contact(&p, &f, &Vector3::new(1.0 - R - 1e-6, 0.0, 1.0), &zero(), &zero(), R);
    assert!(!c.active && c.normal_force_n == 0.0 && c.force_on_pad_W == zero());
    // Penetrating, but beside the face (|y| > 0.3) or above it (z > 1.4).
    for pad in [
        Vector3::new(0.98, 0.31, 1.0),
        Vector3::new(0.98, -0.31, 1.0),
        Vector3::new(0.98, 0.0, 1.41),
    ] {
        let c = pad_contact(&p, &f, &pad, &zero(), &zero(), R);
        assert!(!c.active, "pad at {pad} should be outside the face");
        assert_eq!(c.force_on_pad_W, zero());
    }
    // Inside the rectangle near its corner: active.
    let c = pad_contact(&p, &f, &Vector3::new(0.98, 0.299, 1.399), &zero(), &zero(), R);
    assert!(c.active);
    // Centre more than one radius behind the plane: the pad is behind the structure.
    let c = pad_contact(&p, &f, &Vector3::new(1.0 + R + 1e-4, 0.0, 1.0), &zero(), &zero(), R);
    assert!(!c.active);
}

#[test]
fn damping_adds_to_the_spring_while_approaching_and_force_never_pulls() {
    let p = ContactParams::default();
    let d0 = 0.001;
    let pad = Vector3::new(1.0 - R + d0, 0.0, 1.0);
    // Approaching at 0.02 m/s (+x, into the face): d_dot = 0.02.
    let c = pad_contact(&p, &face(), &pad, &Vector3::new(0.02, 0.0, 0.0), &zero(), R);
    assert!((c.penetration_rate_m_s - 0.02).abs() < 1e-15);
    assert!((c.normal_force_n - (5.0 + 2.0)).abs() < 1e-9);
    // Separating at 0.1 m/s: k d + c d_dot = 5 - 10 < 0 -> clamped to zero, still in contact.
    let c = pad_contact(&p, &face(), &pad, &Vector3::new(-0.1, 0.0, 0.0), &zero(), R);
    assert!(c.active);
    assert_eq!(c.normal_force_n, 0.0);
    assert_eq!(c.force_on_pad_W, zero());
}

#[test]
fn penetration_rate_uses_the_relative_velocity() {
    let p = ContactParams::default();
    let pad = Vector3::new(1.0 - R + 0.001, 0.0, 1.0);
    // Pad and face both moving at 0.3 m/s along +x (a cart being pushed): no rate, no friction.
    let v = Vector3::new(0.3, 0.0, 0.0);
    let c = pad_contact(&p, &face(), &pad, &v, &v, R);
    assert_eq!(c.penetration_rate_m_s, 0.0);
    assert!((c.normal_force_n - 5.0).abs() < 1e-12);
    // Face sliding sideways under a still pad: friction on the pad drags it along with the face.
    let v_face = Vector3::new(0.0, 0.5, 0.0);
    let c = pad_contact(&p, &face(), &pad, &zero(), &v_face, R);
    assert!(c.friction_force_W.y > 0.0);
}

#[test]
fn friction_saturates_at_mu_fn_opposite_to_sliding() {
    let p = ContactParams::default();
    let pad = Vector3::new(1.0 - R + 0.002, 0.0, 1.0);
    // Sliding fast (1 m/s, 100 v_eps) up and sideways.
    let v = Vector3::new(0.0, 0.6, 0.8);
    let c = pad_contact(&p, &face(), &pad, &v, &zero(), R);
    let fn_ = c.normal_force_n;
    let ft = c.friction_force_W;
    let expected_mag = p.friction_mu * fn_ / (1.0 + p.v_eps_m_s.powi(2)).sqrt();
    assert!((ft.norm() - expected_mag).abs() < 1e-9);
    assert!((ft.normalize() + v).norm() < 1e-12, "friction must oppose v_t");
    assert!(ft.dot(&face().normal_W).abs() < 1e-12);
    // At v_t = v_eps the regularized law gives mu F_n / sqrt(2).
    let v = Vector3::new(0.0, 0.0, p.v_eps_m_s);
    let c = pad_contact(&p, &face(), &pad, &v, &zero(), R);
    let ratio = c.friction_force_W.norm() / (p.friction_mu * c.normal_force_n);
    assert!((ratio - 0.5_f64.sqrt()).abs() < 1e-12, "ratio {ratio}");
}

/// One RK4 step of a point mass (the pad, mass m, no gravity) against the face.
fn rk4_pad(p: &ContactParams, m: f64, x: &mut Vector3<f64>, v: &mut Vector3<f64>, dt: f64) {
    let acc = |x: &Vector3<f64>, v: &Vector3<f64>| {
        pad_contact(p, &face(), x, v, &zero(), R).force_on_pad_W / m
    };
    let (x0, v0) = (*x, *v);
    let k1x = v0;
    let k1v = acc(&x0, &v0);
    let k2x = v0 + k1v * (dt / 2.0);
    let k2v = acc(&(x0 + k1x * (dt / 2.0)), &k2x);
    let k3x = v0 + k2v * (dt / 2.0);
    let k3v = acc(&(x0 + k2x * (dt / 2.0)), &k3x);
    let k4x = v0 + k3v * dt;
    let k4v = acc(&(x0 + k3x * dt), &k4x);
    *x = x0 + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (dt / 6.0);
    *v = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
}

/// Impact of a point mass: returns (contact duration, exit speed) for impact speed `v_in`.
fn impact(p: &ContactParams, m: f64, v_in: f64, dt: f64) -> (f64, f64) {
    let mut x = Vector3::new(1.0 - R, 0.0, 1.0);
    let mut v = Vector3::new(v_in, 0.0, 0.0);
    let mut t = 0.0;
    let mut t_last_force = 0.0;
    for _ in 0..((1.0 / dt) as usize) {
        rk4_pad(p, m, &mut x, &mut v, dt);
        t += dt;
        if pad_contact(p, &face(), &x, &v, &zero(), R).normal_force_n > 0.0 {
            t_last_force = t;
        }
    }
    (t_last_force, -v.x)
}

#[test]
fn undamped_impact_is_elastic_and_lasts_half_a_spring_period() {
    // Closed form for a linear spring: duration pi sqrt(m/k), exit speed = entry speed.
    let p = ContactParams { damping_n_s_per_m: 0.0, ..ContactParams::default() };
    let m = 2.7;
    let dt = 1e-4;
    let (duration, v_out) = impact(&p, m, 0.2, dt);
    let expected = std::f64::consts::PI * (m / p.stiffness_n_per_m).sqrt();
    assert!((duration - expected).abs() < 2.0 * dt, "duration {duration} vs {expected}");
    assert!((v_out - 0.2).abs() < 1e-6, "exit speed {v_out}");
}

#[test]
fn damped_impact_loses_energy_monotonically_with_damping() {
    let m = 2.7;
    let mut last = 0.2;
    for c in [20.0, 100.0, 300.0] {
        let p = ContactParams { damping_n_s_per_m: c, ..ContactParams::default() };
        let (_, v_out) = impact(&p, m, 0.2, 1e-4);
        assert!(v_out > 0.0 && v_out < last, "c = {c}: exit speed {v_out}, previous {last}");
        last = v_out;
    }
}

#[test]
fn impact_converges_with_the_step_size() {
    // The 1 ms step of the runner resolves the contact: exit speed within 1e-3 of the 0.1 ms value.
    let p = ContactParams::default();
    let (_, fine) = impact(&p, 2.7, 0.2, 1e-4);
    let (_, coarse) = impact(&p, 2.7, 0.2, 1e-3);
    let (_, coarser) = impact(&p, 2.7, 0.2, 2e-3);
    assert!((coarse - fine).abs() < 1e-3, "1 ms {coarse} vs 0.1 ms {fine}");
    assert!((coarse - fine).abs() < (coarser - fine).abs());
}

#[test]
fn default_params_validate_and_bad_ones_name_the_field() {
    assert!(ContactParams::default().validate().is_ok());
    let bad = ContactParams { friction_mu: -0.1, ..ContactParams::default() };
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "friction_mu");
    assert!(e.to_string().contains("friction_mu"));
    let bad = ContactParams { stiffness_n_per_m: f64::NAN, ..ContactParams::default() };
    assert_eq!(bad.validate().unwrap_err().field, "stiffness_n_per_m");
    let bad = ContactParams { v_eps_m_s: 0.0, ..ContactParams::default() };
    assert_eq!(bad.validate().unwrap_err().field, "v_eps_m_s");
}

#[test]
fn params_parse_from_toml_and_reject_unknown_fields() {
    let p: ContactParams = toml::from_str("stiffness_n_per_m = 8000.0\nfriction_mu = 0.4").unwrap();
    assert_eq!(p.stiffness_n_per_m, 8000.0);
    assert_eq!(p.friction_mu, 0.4);
    assert_eq!(p.damping_n_s_per_m, ContactParams::default().damping_n_s_per_m);
    let e = toml::from_str::<ContactParams>("stifness_n_per_m = 8000.0").unwrap_err();
    assert!(e.to_string().contains("stifness_n_per_m"), "{e}");
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

proptest! {
    /// For any finite state: finite output, F_n >= 0, friction tangent, bounded by mu F_n, and its
    /// power on the relative sliding velocity never positive.
    #[test]
    fn contact_invariants(
        dp in vec3(0.05),
        v_pad in vec3(3.0),
        v_face in vec3(1.0),
        mu in 0.0..1.5f64,
        c in 0.0..500.0f64,
    ) {
        let p = ContactParams { friction_mu: mu, damping_n_s_per_m: c, ..ContactParams::default() };
        let f = face();
        let pad = Vector3::new(1.0 - R, 0.0, 1.0) + dp;
        let r = pad_contact(&p, &f, &pad, &v_pad, &v_face, R);
        prop_assert!(r.normal_force_n >= 0.0);
        prop_assert!(r.force_on_pad_W.iter().all(|x| x.is_finite()));
        prop_assert!(r.friction_force_W.dot(&f.normal_W).abs() < 1e-9);
        prop_assert!(r.friction_force_W.norm() <= mu * r.normal_force_n + 1e-12);
        let v_rel = v_pad - v_face;
        let v_t = v_rel - f.normal_W * f.normal_W.dot(&v_rel);
        prop_assert!(r.friction_force_W.dot(&v_t) <= 1e-15);
        // The normal part of the force on the pad pushes it out of the structure, never in.
        prop_assert!(r.force_on_pad_W.dot(&f.normal_W) >= 0.0);
        if !r.active {
            prop_assert_eq!(r.force_on_pad_W, Vector3::zeros());
        }
    }
}

/// Calibration check: the default contact's damping ratio for the pad-on-face mode with the robot
/// file's mass (computed, 2.51 kg) is about 0.45, its natural frequency about 45 rad/s.
#[test]
fn calibration_check_contact_damping_ratio_from_the_robot_mass() {
    let robot = uam_model::RobotParams::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/s500-2dof.toml"
    ))
    .unwrap();
    let (p, m) = (ContactParams::default(), robot.total_mass_kg());
    let zeta = p.damping_n_s_per_m / (2.0 * (p.stiffness_n_per_m * m).sqrt());
    let w = (p.stiffness_n_per_m / m).sqrt();
    assert!((zeta - 0.446).abs() < 0.001 && (w - 44.6).abs() < 0.1, "zeta {zeta}, w {w}");
}
