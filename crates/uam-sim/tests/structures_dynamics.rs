//! Physics tests of the structures: cart stick-slip, door rotation, wall, geometry, parameters.

#![allow(non_snake_case)]

mod common;
use common::breakaway_by_push;
use nalgebra::Vector3;
use proptest::prelude::*;
use uam_sim::contact::{ContactParams, pad_contact};
use uam_sim::structures::{
    CartParams, DoorParams, GRAVITY_M_S2, StructureParams, StructureState, WallParams,
};

/// An external force on a structure and its point of application, as functions of the state.
type Forcing<'a> = &'a dyn Fn(&StructureState) -> (Vector3<f64>, Vector3<f64>);

/// One RK4 step of a structure under a force that may depend on the state (`force(s)` returns the
/// force and its point of application).
fn rk4(p: &StructureParams, s: &StructureState, dt: f64, force: Forcing<'_>) -> StructureState {
    let d = |s: &StructureState| {
        let (f, at) = force(s);
        p.derivative(s, &f, &at)
    };
    let k1 = d(s);
    let k2 = d(&s.add_scaled(&k1, dt / 2.0));
    let k3 = d(&s.add_scaled(&k2, dt / 2.0));
    let k4 = d(&s.add_scaled(&k3, dt));
    s.add_scaled(&k1, dt / 6.0)
        .add_scaled(&k2, dt / 3.0)
        .add_scaled(&k3, dt / 3.0)
        .add_scaled(&k4, dt / 6.0)
}

fn cart(mass_kg: f64) -> (CartParams, StructureParams) {
    let c = CartParams { mass_kg, ..CartParams::default() };
    (c.clone(), StructureParams::Cart(c))
}

/// A push of `f_n` newtons along +x at the cart's face centre (through the centre of mass).
fn push_at_face(
    p: &StructureParams,
    f_n: f64,
) -> impl Fn(&StructureState) -> (Vector3<f64>, Vector3<f64>) + '_ {
    move |s| (-p.face(s).normal_W * f_n, p.face(s).center_W)
}

#[test]
fn cart_below_breakaway_stays_still() {
    for mass in [33.0, 42.0] {
        let (c, p) = cart(mass);
        let f = 0.95 * c.breakaway_force_n();
        // Above the rolling resistance: a sign()-free model that ignored stiction would move.
        assert!(f > c.rolling_resistance_n(0.0));
        let mut s = p.initial_state();
        let push = push_at_face(&p, f);
        for _ in 0..10_000 {
            s = rk4(&p, &s, 1e-3, &push);
        }
        let moved = ((s.q[0] - 2.0).powi(2) + s.q[1].powi(2)).sqrt();
        assert!(moved < 1e-12, "{mass} kg cart crept {moved} m under {f} N");
        assert!(s.v.iter().all(|v| v.abs() < 1e-12), "velocity {:?}", s.v);
    }
}

#[test]
fn cart_below_breakaway_with_an_off_centre_push_neither_slides_nor_turns() {
    let (c, p) = cart(42.0);
    let f = 0.9 * c.breakaway_force_n();
    let mut s = p.initial_state();
    // Pushed 0.25 m off the centre line: moment 0.25 f, below the yaw break-away mu_s M g r_f.
    let push = |s: &StructureState| {
        let face = p.face(s);
        (-face.normal_W * f, face.center_W + face.tangent_W * 0.25)
    };
    for _ in 0..5_000 {
        s = rk4(&p, &s, 1e-3, &push);
    }
    assert!((s.q[0] - 2.0).abs() < 1e-12 && s.q[1].abs() < 1e-12 && s.q[2].abs() < 1e-12, "{s:?}");
}

#[test]
fn cart_above_breakaway_accelerates_at_force_minus_rolling_resistance_over_mass() {
    let (c, p) = cart(42.0);
    let f = 25.0;
    assert!(f > c.breakaway_force_n());
    let m = c.mass_kg;
    let f_k = c.mu_rolling * m * GRAVITY_M_S2;
    let b = c.viscous_n_s_per_m;
    let push = push_at_face(&p, f);
    let dt = 1e-3;
    let mut s = p.initial_state();
    // Closed form after leaving the stick band (t0 = v_stick M / (F - F_s)):
    // v(t) = v_inf + (v_stick - v_inf) exp(-b (t - t0) / M), v_inf = (F - F_k) / b.
    let t0 = c.v_stick_m_s * m / (f - c.breakaway_force_n());
    let v_inf = (f - f_k) / b;
    let mut t = 0.0;
    for _ in 0..3000 {
        s = rk4(&p, &s, dt, &push);
        t += dt;
    }
    let v_closed = v_inf + (c.v_stick_m_s - v_inf) * (-b * (t - t0) / m).exp();
    assert!((s.v[0] - v_closed).abs() < 1e-4, "v {} vs closed form {v_closed}", s.v[0]);
    // Acceleration from the derivative at the reached state: (F - mu_k M g - b v) / M.
    let (force, at) = push(&s);
    let a = p.derivative(&s, &force, &at).dv[0];
    let expected = (f - c.rolling_resistance_n(s.v[0])) / m;
    assert!((a - expected).abs() < 1e-12, "a {a} vs {expected}");
    assert!(s.v[1].abs() < 1e-12 && s.v[2].abs() < 1e-12, "pushed straight: no side motion");
}

#[test]
fn released_cart_stops_and_stays_stopped_without_chatter() {
    let (c, p) = cart(33.0);
    let mut s = p.initial_state();
    s.v[0] = 0.3;
    let none = |_: &StructureState| (Vector3::zeros(), Vector3::zeros());
    let dt = 1e-3;
    // Coasting with rolling resistance: v' = -(F_k + b v) / M; stops after
    // t = (M / b) ln(1 + b v0 / F_k), about 0.97 s.
    let f_k = c.mu_rolling * c.mass_kg * GRAVITY_M_S2;
    let t_stop = c.mass_kg / c.viscous_n_s_per_m * (1.0 + c.viscous_n_s_per_m * 0.3 / f_k).ln();
    let mut x_at_stop = None;
    for k in 1..=4000 {
        s = rk4(&p, &s, dt, &none);
        assert!(s.v[0] >= 0.0, "velocity reversed at step {k}: {}", s.v[0]);
        let t = k as f64 * dt;
        if (t - (t_stop + 0.5)).abs() < 0.5 * dt {
            x_at_stop = Some(s.q[0]);
        }
    }
    assert!(s.v[0] < 1e-12, "not at rest: {}", s.v[0]);
    let x_at_stop = x_at_stop.expect("t_stop + 0.5 s within the run");
    assert!((s.q[0] - x_at_stop).abs() < 1e-9, "crept after stopping");
    // Coasting distance, closed form: (M / b) (v0 - F_k t_stop / M), within the band's 1 mm/s.
    let d_closed = c.mass_kg / c.viscous_n_s_per_m * (0.3 - f_k * t_stop / c.mass_kg);
    assert!((s.q[0] - 2.0 - d_closed).abs() < 1e-3, "distance {} vs {d_closed}", s.q[0] - 2.0);
}

#[test]
fn frictionless_cart_off_centre_push_gives_closed_form_linear_and_angular_acceleration() {
    let c = CartParams {
        mu_static: 0.0,
        mu_rolling: 0.0,
        viscous_n_s_per_m: 0.0,
        ..CartParams::default()
    };
    let p = StructureParams::Cart(c.clone());
    let s = p.initial_state();
    let face = p.face(&s);
    let f = Vector3::new(10.0, 0.0, 0.0);
    let e = 0.2;
    let at = face.center_W + face.tangent_W * e; // tangent is -y: the point is at y = -0.2.
    let d = p.derivative(&s, &f, &at);
    assert!((d.dv[0] - 10.0 / c.mass_kg).abs() < 1e-12);
    // Moment z of (r x F) with r = (-0.4, -0.2): -(-0.2)(10) = +2 N m.
    assert!((d.dv[2] - 2.0 / c.yaw_inertia_kg_m2()).abs() < 1e-12, "{}", d.dv[2]);
    assert_eq!(d.dv[1], 0.0);
}

#[test]
fn vertical_push_changes_the_breakaway_load() {
    let (c, p) = cart(33.0);
    let s = p.initial_state();
    let at = p.face(&s).center_W;
    // 0.99 F_s horizontally holds; pressing down by 10% of the weight raises the break-away.
    let f_h = 1.01 * c.breakaway_force_n();
    let down = Vector3::new(f_h, 0.0, -0.1 * c.mass_kg * GRAVITY_M_S2);
    let up = Vector3::new(f_h, 0.0, 0.0);
    assert_eq!(p.derivative(&s, &down, &at).dv[0], 0.0);
    assert!(p.derivative(&s, &up, &at).dv[0] > 0.0);
}

fn door(p: DoorParams) -> StructureParams {
    StructureParams::Door(p)
}

#[test]
fn frictionless_door_with_closer_conserves_energy_and_has_the_spring_period() {
    let d = DoorParams {
        hinge_friction_n_m: 0.0,
        hinge_viscous_n_m_s_per_rad: 0.0,
        closer_stiffness_n_m_per_rad: 10.0,
        angle_rad: 0.5,
        ..DoorParams::default()
    };
    let p = door(d.clone());
    let mut s = p.initial_state();
    let e0 = p.kinetic_energy(&s) + p.potential_energy(&s);
    let none = |_: &StructureState| (Vector3::zeros(), Vector3::zeros());
    let dt = 1e-3;
    let period = 2.0 * std::f64::consts::PI * (d.inertia_kg_m2 / 10.0).sqrt();
    let mut max_drift: f64 = 0.0;
    let mut first_downcross = None;
    for k in 1..=20_000 {
        let prev = s.q[0];
        s = rk4(&p, &s, dt, &none);
        let e = p.kinetic_energy(&s) + p.potential_energy(&s);
        max_drift = max_drift.max((e - e0).abs() / e0);
        if first_downcross.is_none() && prev > 0.0 && s.q[0] <= 0.0 {
            first_downcross = Some(k as f64 * dt);
        }
    }
    assert!(max_drift < 1e-8, "energy drift {max_drift}");
    let quarter = first_downcross.expect("oscillates");
    assert!((quarter - period / 4.0).abs() < 2e-3, "quarter period {quarter} vs {}", period / 4.0);
}

#[test]
fn frictionless_door_work_energy_under_a_push_normal_to_the_face() {
    // A 5 N push normal to the face at the lever arm: theta = (F L / I) t^2 / 2 exactly, and the
    // kinetic energy equals the work F L theta.
    let d = DoorParams {
        hinge_friction_n_m: 0.0,
        hinge_viscous_n_m_s_per_rad: 0.0,
        ..DoorParams::default()
    };
    let p = door(d.clone());
    let push = |s: &StructureState| (-p.face(s).normal_W * 5.0, p.push_target_W(s));
    let mut s = p.initial_state();
    for _ in 0..2000 {
        s = rk4(&p, &s, 1e-3, &push);
    }
    let alpha = 5.0 * d.lever_arm_m / d.inertia_kg_m2;
    assert!((s.q[0] - 0.5 * alpha * 4.0).abs() < 1e-9, "theta {}", s.q[0]);
    assert!((p.kinetic_energy(&s) - 5.0 * d.lever_arm_m * s.q[0]).abs() < 1e-9);
}

#[test]
fn door_holds_below_hinge_breakaway_and_opens_above_it() {
    let d = DoorParams::default();
    let p = door(d.clone());
    for (lever, label) in [(0.95, "95 cm"), (0.85, "85 cm")] {
        let dl = DoorParams { lever_arm_m: lever, ..d.clone() };
        let pl = door(dl.clone());
        // Between the sliding level T_c and the break-away level: a door at rest stays at rest.
        assert!(dl.hinge_breakaway_n_m() > dl.hinge_friction_n_m);
        let hold = 0.95 * dl.hinge_breakaway_n_m() / lever;
        assert!(hold * lever > dl.hinge_friction_n_m);
        let push = |s: &StructureState| (-pl.face(s).normal_W * hold, pl.push_target_W(s));
        let mut s = pl.initial_state();
        for _ in 0..5000 {
            s = rk4(&pl, &s, 1e-3, &push);
        }
        assert!(s.q[0].abs() < 1e-12, "{label}: door crept to {} rad under {hold} N", s.q[0]);
    }
    // Above: alpha = (F L - T_c - b w) / I once out of the stick band.
    let f = 12.0;
    let push = |s: &StructureState| (-p.face(s).normal_W * f, p.push_target_W(s));
    let mut s = p.initial_state();
    for _ in 0..1000 {
        s = rk4(&p, &s, 1e-3, &push);
    }
    assert!(s.v[0] > 0.0);
    let (force, at) = push(&s);
    let alpha = p.derivative(&s, &force, &at).dv[0];
    let expected =
        (f * d.lever_arm_m - d.hinge_friction_n_m - d.hinge_viscous_n_m_s_per_rad * s.v[0])
            / d.inertia_kg_m2;
    assert!((alpha - expected).abs() < 1e-12, "{alpha} vs {expected}");
}

/// GIVEN a door already turning, THEN a push between the sliding and the break-away level keeps
/// it turning, decelerated by the sliding level only: `alpha = (F L - T_c - b w) / I`; a door at
/// rest under the same push does not move (static friction above sliding friction).
#[test]
fn a_turning_door_needs_only_the_sliding_friction() {
    let d = DoorParams::default();
    let p = door(d.clone());
    let f = 0.5 * (d.hinge_friction_n_m + d.hinge_breakaway_n_m()) / d.lever_arm_m;
    let push = |s: &StructureState| (-p.face(s).normal_W * f, p.push_target_W(s));
    let mut rest = p.initial_state();
    let mut turning = StructureState { v: [0.2, 0.0, 0.0], ..p.initial_state() };
    for _ in 0..2000 {
        rest = rk4(&p, &rest, 1e-3, &push);
        turning = rk4(&p, &turning, 1e-3, &push);
    }
    assert!(rest.q[0].abs() < 1e-12, "door at rest crept to {} rad", rest.q[0]);
    assert!(turning.v[0] > 0.2, "a push above T_c accelerates a turning door: {}", turning.v[0]);
    let (force, at) = push(&turning);
    let alpha = p.derivative(&turning, &force, &at).dv[0];
    let expected =
        (f * d.lever_arm_m - d.hinge_friction_n_m - d.hinge_viscous_n_m_s_per_rad * turning.v[0])
            / d.inertia_kg_m2;
    assert!((alpha - expected).abs() < 1e-12, "{alpha} vs {expected}");
}

#[test]
fn door_face_turns_with_the_door_and_the_target_keeps_its_lever_arm() {
    let d = DoorParams::default();
    let p = door(d.clone());
    let closed = p.initial_state();
    let f0 = p.face(&closed);
    assert!((f0.normal_W - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    let t0 = p.push_target_W(&closed);
    assert!((t0 - Vector3::new(1.48, 0.0, 0.9)).norm() < 1e-12, "{t0}");
    let open = StructureState { q: [30f64.to_radians(), 0.0, 0.0], v: [0.0; 3] };
    let f1 = p.face(&open);
    let cos = f0.normal_W.dot(&f1.normal_W);
    assert!((cos - 30f64.to_radians().cos()).abs() < 1e-12);
    assert!(f0.normal_W.cross(&f1.normal_W).z > 0.0, "opens counter-clockwise");
    // The heading the vehicle must match turns with the door: 0 closed, 30 deg at 30 deg open.
    assert!(f0.approach_yaw_rad().unwrap().abs() < 1e-12);
    assert!((f1.approach_yaw_rad().unwrap() - 30f64.to_radians()).abs() < 1e-12);
    let t1 = p.push_target_W(&open);
    let r = t1 - Vector3::new(d.hinge_m[0], d.hinge_m[1], d.push_height_m);
    // Along the slab: the lever arm; across: half the thickness.
    assert!((r.dot(&f1.tangent_W) - d.lever_arm_m).abs() < 1e-12);
    assert!((r.dot(&f1.normal_W) - 0.5 * d.thickness_m).abs() < 1e-12);
    // The target lies on the face and inside it.
    assert!(f1.signed_distance_m(&t1).abs() < 1e-12 && f1.contains_projection(&t1));
}

/// Finite-difference check of point_velocity: a material point moves with the face.
fn check_point_velocity(p: &StructureParams, s: &StructureState, p_W: Vector3<f64>) {
    // The material point's coordinates in the face frame stay fixed as the structure moves.
    let face = p.face(s);
    let r = p_W - face.center_W;
    let (a, b, c) = (r.dot(&face.tangent_W), r.dot(&face.binormal_W()), r.dot(&face.normal_W));
    let h = 1e-6;
    // Move with the current velocity only (dq = v), no acceleration.
    let mut d = p.derivative(s, &Vector3::zeros(), &Vector3::zeros());
    d.dv = [0.0; 3];
    let moved = |h: f64| {
        let f = p.face(&s.add_scaled(&d, h));
        f.center_W + f.tangent_W * a + f.binormal_W() * b + f.normal_W * c
    };
    let fd = (moved(h) - moved(-h)) / (2.0 * h);
    let v = p.point_velocity(s, &p_W);
    assert!((fd - v).norm() < 1e-7, "finite difference {fd} vs point_velocity {v}");
}

#[test]
fn point_velocity_matches_finite_differences_of_the_face() {
    let (_, cart) = cart(33.0);
    let s = StructureState { q: [2.0, 0.3, 0.4], v: [0.2, -0.1, 0.5] };
    check_point_velocity(&cart, &s, Vector3::new(1.5, 0.2, 0.9));
    let d = door(DoorParams::default());
    let s = StructureState { q: [0.3, 0.0, 0.0], v: [0.7, 0.0, 0.0] };
    check_point_velocity(&d, &s, d.push_target_W(&s));
}

#[test]
fn wall_is_immovable() {
    let p = StructureParams::Wall(WallParams::default());
    let s = p.initial_state();
    let face = p.face(&s);
    let d = p.derivative(&s, &Vector3::new(100.0, 5.0, 3.0), &face.center_W);
    assert_eq!(d.dq, [0.0; 3]);
    assert_eq!(d.dv, [0.0; 3]);
    assert_eq!(p.point_velocity(&s, &face.center_W), Vector3::zeros());
    assert!((face.normal_W - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    assert!((face.binormal_W() - Vector3::z()).norm() < 1e-12);
}

#[test]
fn pad_pushing_a_cart_through_the_contact_law_moves_it_at_the_pad_speed() {
    // A pad driven at 0.2 m/s into the 33 kg cart: the cart ends up moving with the pad, the contact
    // force settles at the rolling resistance (F_n = F_k + b v, no cart acceleration).
    let (c, p) = cart(33.0);
    let cp = ContactParams::default();
    let r = 0.03;
    let v_pad = Vector3::new(0.2, 0.0, 0.0);
    let mut s = p.initial_state();
    let face0 = p.face(&s);
    let start = face0.center_W + face0.normal_W * r;
    let dt = 1e-3;
    let mut t = 0.0;
    let mut max_power: f64 = f64::NEG_INFINITY;
    // 12 s: the first impact bounces the cart off the pad; the pushing mode then settles
    // (damping ratio about 0.12 at 12 rad/s).
    for _ in 0..12_000 {
        let pad_at = |t: f64| start + v_pad * t;
        let force = |s: &StructureState, t: f64| {
            let face = p.face(s);
            let pad = pad_at(t);
            let vf = p.point_velocity(s, &pad);
            let c = pad_contact(&cp, &face, &pad, &v_pad, &vf, r);
            (-c.force_on_pad_W, c.contact_point_W)
        };
        // RK4 with time-dependent forcing.
        let d = |s: &StructureState, t: f64| {
            let (f, at) = force(s, t);
            p.derivative(s, &f, &at)
        };
        let k1 = d(&s, t);
        let k2 = d(&s.add_scaled(&k1, dt / 2.0), t + dt / 2.0);
        let k3 = d(&s.add_scaled(&k2, dt / 2.0), t + dt / 2.0);
        let k4 = d(&s.add_scaled(&k3, dt), t + dt);
        s = s
            .add_scaled(&k1, dt / 6.0)
            .add_scaled(&k2, dt / 3.0)
            .add_scaled(&k3, dt / 3.0)
            .add_scaled(&k4, dt / 6.0);
        t += dt;
        let face = p.face(&s);
        let pad = pad_at(t);
        let cr = pad_contact(&cp, &face, &pad, &v_pad, &p.point_velocity(&s, &pad), r);
        assert!(cr.normal_force_n >= 0.0);
        max_power = max_power.max(cr.friction_force_W.dot(&(v_pad - p.point_velocity(&s, &pad))));
    }
    assert!((s.v[0] - 0.2).abs() < 1e-3, "cart speed {}", s.v[0]);
    let face = p.face(&s);
    let pad = start + v_pad * t;
    let cr = pad_contact(&cp, &face, &pad, &v_pad, &p.point_velocity(&s, &pad), r);
    let expected = c.rolling_resistance_n(0.2);
    assert!((cr.normal_force_n - expected).abs() < 0.02, "F_n {} vs {expected}", cr.normal_force_n);
    assert!(max_power <= 0.0, "pad friction did positive work: {max_power}");
}

#[test]
fn defaults_are_inside_the_spec_ranges_and_validate() {
    let c = CartParams::default();
    assert!((0.035..=0.04).contains(&c.mu_static), "docs/MODEL.md: mu_s 0.035-0.04");
    assert!((c.mu_rolling - 0.028).abs() < 1e-12, "docs/MODEL.md: mu_k about 0.028");
    assert!(c.mu_rolling < c.mu_static);
    let d = DoorParams::default();
    assert!((4.0..=9.0).contains(&d.hinge_friction_n_m), "docs/MODEL.md: hinge 4-9 N m");
    assert!((4.0..=9.0).contains(&d.hinge_breakaway_n_m()), "docs/MODEL.md: hinge 4-9 N m");
    assert!(d.hinge_breakaway_ratio >= 1.0);
    assert_eq!((d.width_m, d.height_m, d.mass_kg, d.inertia_kg_m2), (1.2, 1.6, 11.0, 5.28));
    // 5.28 kg m^2 is a uniform 11 kg, 1.2 m slab about its edge, m W^2 / 3.
    assert!((d.mass_kg * d.width_m.powi(2) / 3.0 - d.inertia_kg_m2).abs() < 1e-12);
    for p in [
        StructureParams::Wall(WallParams::default()),
        StructureParams::Cart(c),
        StructureParams::Door(d),
    ] {
        p.validate().unwrap();
    }
}

#[test]
fn bad_parameters_name_the_field() {
    let bad = StructureParams::Cart(CartParams { mass_kg: -1.0, ..CartParams::default() });
    assert_eq!(bad.validate().unwrap_err().field, "mass_kg");
    let bad = StructureParams::Cart(CartParams { mu_rolling: 0.05, ..CartParams::default() });
    assert_eq!(bad.validate().unwrap_err().field, "mu_rolling");
    let bad = StructureParams::Door(DoorParams { inertia_kg_m2: 1.0, ..DoorParams::default() });
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "inertia_kg_m2");
    // The simulator names its own field; the runner prefixes the file section.
    assert!(e.to_string().starts_with("inertia_kg_m2 = 1"), "{e}");
    let bad = StructureParams::Door(DoorParams { lever_arm_m: 1.3, ..DoorParams::default() });
    assert_eq!(bad.validate().unwrap_err().field, "lever_arm_m");
    let bad =
        StructureParams::Wall(WallParams { half_width_m: f64::INFINITY, ..WallParams::default() });
    assert_eq!(bad.validate().unwrap_err().field, "half_width_m");
}

#[test]
fn structures_parse_as_a_tagged_enum_and_reject_unknown_fields() {
    let p: StructureParams = toml::from_str("kind = \"cart\"\nmass_kg = 42.0\n").unwrap();
    match &p {
        StructureParams::Cart(c) => assert_eq!(c.mass_kg, 42.0),
        other => panic!("expected a cart, got {other:?}"),
    }
    let p: StructureParams = toml::from_str("kind = \"door\"\nlever_arm_m = 0.85\n").unwrap();
    assert!(matches!(p, StructureParams::Door(ref d) if d.lever_arm_m == 0.85));
    let p: StructureParams =
        toml::from_str("kind = \"wall\"\ncenter_m = [2.0, 0.0, 1.2]\n").unwrap();
    assert!(matches!(p, StructureParams::Wall(ref w) if w.center_m == [2.0, 0.0, 1.2]));
    let e = toml::from_str::<StructureParams>("kind = \"cart\"\nmas_kg = 42.0\n").unwrap_err();
    assert!(e.to_string().contains("mas_kg"), "{e}");
    let e = toml::from_str::<StructureParams>("kind = \"drawer\"\n").unwrap_err();
    assert!(e.to_string().contains("drawer"), "{e}");
}

proptest! {
    /// Floor and hinge friction never do positive work, whatever the state and the applied force,
    /// and the derivative is finite.
    #[test]
    fn structure_friction_is_dissipative(
        vx in -0.01..0.01f64, vy in -0.01..0.01f64, w in -0.05..0.05f64,
        scale in prop_oneof![Just(1.0), Just(100.0)],
        fx in -40.0..40.0f64, fy in -40.0..40.0f64, fz in -40.0..40.0f64,
        ex in -0.5..0.5f64, ey in -0.5..0.5f64,
    ) {
        let (c, p) = cart(33.0);
        let s = StructureState { q: [2.0, 0.0, 0.3], v: [vx * scale, vy * scale, w * scale] };
        let f = Vector3::new(fx, fy, fz);
        let at = Vector3::new(2.0 + ex, ey, 0.9);
        let d = p.derivative(&s, &f, &at);
        prop_assert!(d.dv.iter().all(|x| x.is_finite()));
        let friction = [d.dv[0] * c.mass_kg - fx, d.dv[1] * c.mass_kg - fy];
        let torque_applied = ex * fy - ey * fx;
        let torque_friction = d.dv[2] * c.yaw_inertia_kg_m2() - torque_applied;
        let power = friction[0] * s.v[0] + friction[1] * s.v[1] + torque_friction * s.v[2];
        prop_assert!(power <= 1e-12, "floor friction power {}", power);

        let dp = DoorParams::default();
        let door_p = door(dp.clone());
        let ds = StructureState { q: [0.2, 0.0, 0.0], v: [w * scale, 0.0, 0.0] };
        let target = door_p.push_target_W(&ds);
        let dd = door_p.derivative(&ds, &f, &target);
        let r = target - Vector3::new(dp.hinge_m[0], dp.hinge_m[1], 0.0);
        let applied = r.x * fy - r.y * fx;
        let hinge = dd.dv[0] * dp.inertia_kg_m2 - applied;
        prop_assert!(hinge * ds.v[0] <= 1e-12, "hinge friction power {}", hinge * ds.v[0]);
    }
}

/// Calibration check (the argument the friction was chosen from, not a prediction): with the robot
/// file's mass (2.51 kg, computed from its bodies, not a hard-coded 2.7 kg) a vehicle tilted by
/// `phi` pushes `m g tan(phi)`; the 42 kg cart breaks away at a tilt over the paper's 30 deg and
/// under the attitude reference's 40 deg limit (32.4 deg), the 33 kg cart lower (26.5 deg); the
/// doors break away at about 20.5 deg (0.95 m) and 22.7 deg (0.85 m), the shorter lever higher.
#[test]
fn calibration_check_breakaway_tilts_from_the_robot_mass() {
    let robot = uam_model::RobotParams::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/s500-2dof.toml"
    ))
    .unwrap();
    let m = robot.total_mass_kg();
    assert!((m - 2.51).abs() < 1e-9, "robot mass {m}");
    let tilt = |force_n: f64| (force_n / (m * GRAVITY_M_S2)).atan().to_degrees();
    // The break-away forces from the structures' dynamics (pushed at rest), not their formulas.
    let cart = |mass_kg| StructureParams::Cart(CartParams { mass_kg, ..CartParams::default() });
    let (t42, t33) = (tilt(breakaway_by_push(&cart(42.0))), tilt(breakaway_by_push(&cart(33.0))));
    assert!((30.0..40.0).contains(&t42), "42 kg: {t42} deg");
    assert!((t42 - 32.45).abs() < 0.05 && (t33 - 26.55).abs() < 0.05, "{t42} {t33}");
    let door =
        |lever_arm_m| StructureParams::Door(DoorParams { lever_arm_m, ..DoorParams::default() });
    let d = |l: f64| tilt(breakaway_by_push(&door(l)));
    let (d95, d85) = (d(0.95), d(0.85));
    assert!(d85 > d95 && (d95 - 20.5).abs() < 0.1 && (d85 - 22.7).abs() < 0.1, "{d95} {d85}");
}

/// One gravity: the structures' constant is the model's, and a cart under the vehicle's gravity
/// (`with_gravity`) scales its floor load with it: under zero gravity a push of 1 N moves a 42 kg
/// cart (no friction), under standard gravity it does not.
#[test]
fn structures_honour_the_vehicles_gravity() {
    assert_eq!(uam_sim::structures::GRAVITY_M_S2.to_bits(), uam_model::GRAVITY_M_S2.to_bits());
    let robot = uam_model::RobotParams::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/s500-2dof.toml"
    ))
    .unwrap();
    let v0 = uam_sim::vehicle::VehiclePlant::new(robot).with_gravity(0.0);
    let cart = StructureParams::Cart(CartParams { mass_kg: 42.0, ..CartParams::default() });
    let zero_g = cart.clone().with_gravity(v0.gravity_m_s2());
    let StructureParams::Cart(c0) = &zero_g else { panic!() };
    assert_eq!(c0.breakaway_force_n(), 0.0);
    let s = cart.initial_state();
    let face = cart.face(&s);
    let p = cart.push_target_W(&s);
    // Under standard gravity the 42 kg cart breaks away at docs/MODEL.md's 15.7 N
    // (`0.038 * 42 * 9.81` = 15.66 N), found from its dynamics: a push of 15.6 N leaves it at rest,
    // 15.7 N moves it.
    let push = |f: f64| cart.derivative(&s, &(-face.normal_W * f), &p).dv[0];
    assert!(push(15.6) == 0.0 && push(15.7) > 0.0, "{} {}", push(15.6), push(15.7));
    let f = -face.normal_W * 1.0;
    let a0 = zero_g.derivative(&s, &f, &p);
    let a1 = cart.derivative(&s, &f, &p);
    assert!(a0.dv[0] > 0.0 && a1.dv[0] == 0.0, "{:?} {:?}", a0.dv, a1.dv);
}

/// `state_from_pose` inverts `pose_W` on what a pose shows: the cart's `[x, y, yaw]`, the door's
/// opening angle (wrapped), nothing for the wall; rates are zero.
#[test]
fn state_from_pose_inverts_pose_w() {
    let structures = [
        StructureParams::Wall(Default::default()),
        StructureParams::Cart(Default::default()),
        StructureParams::Door(Default::default()),
        StructureParams::Box(Default::default()),
    ];
    for p in structures {
        for k in 0..40 {
            let a = k as f64 * 0.37 - 7.0;
            let mut s = p.initial_state();
            match p {
                StructureParams::Wall(_) => {}
                StructureParams::Cart(_) | StructureParams::Box(_) => {
                    s.q = [a * 0.1, -a * 0.05, (0.7 * a).sin() * 3.0]
                }
                StructureParams::Door(_) => s.q[0] = (0.3 * a).sin() * 1.5,
            }
            s.v = [0.0; 3];
            let (p_W, q_WB) = p.pose_W(&s);
            let back = p.state_from_pose(&p_W, &q_WB);
            for i in 0..3 {
                assert!((back.q[i] - s.q[i]).abs() < 1e-12, "{p:?} {s:?} -> {back:?}");
            }
            assert_eq!(back.v, [0.0; 3]);
        }
    }
}
