//! The sliding box (`kind = "box"`): its floor friction against closed forms (the force `mu M g`
//! of a sliding patch, the torque `mu M g rho_bar` of a uniform rectangle spinning about its
//! centre), the rotation sense and centre of rotation of an off-centre quasi-static push against
//! the limit-surface prediction (Mason 1986; Lynch, Maekawa, Tanie 1992), energy (friction
//! dissipates exactly the kinetic energy lost), momentum without friction, stick-slip, the time
//! step, the faces and the scenario section.

#![allow(non_snake_case)]

use nalgebra::Vector3;
use uam_sim::structures::box_sliding::{MODE_BREAKAWAY, MODE_SLIP, MODE_STICK};
use uam_sim::structures::{
    BoxParams, Motion, StructureParams, StructureSection, StructureState, StructureStateDerivative,
};

const G: f64 = uam_sim::structures::GRAVITY_M_S2;

/// Mean distance from the centre of an `a x b` rectangle, in closed form: the integral of
/// `sqrt(x^2 + y^2)` over a quarter `[0, A] x [0, B]` (`A = a/2`, `B = b/2`, `D = sqrt(A^2 + B^2)`)
/// is `(2 A B D + A^3 ln((B + D) / A) + B^3 ln((A + D) / B)) / 6`, divided by its area `A B`.
fn mean_distance_closed_form(a: f64, b: f64) -> f64 {
    let (x, y) = (a / 2.0, b / 2.0);
    let d = x.hypot(y);
    (2.0 * x * y * d + x.powi(3) * ((y + d) / x).ln() + y.powi(3) * ((x + d) / y).ln())
        / (6.0 * x * y)
}

/// The same mean distance as a fine midpoint sum (written here, independent of the simulator's
/// patch): `n x n` cells.
fn mean_distance_numeric(a: f64, b: f64, n: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = ((i as f64 + 0.5) / n as f64 - 0.5) * a;
            let y = ((j as f64 + 0.5) / n as f64 - 0.5) * b;
            s += x.hypot(y);
        }
    }
    s / (n * n) as f64
}

/// The push on the box in a state: force \[N, W\] and its point \[m, W\].
type Push<'a> = &'a dyn Fn(&StructureState) -> (Vector3<f64>, Vector3<f64>);

fn state(v: [f64; 3]) -> StructureState {
    StructureState { q: [1.0, -0.5, 0.3], v }
}

/// RK4 step of the box under `force(state) -> (force_W, point_W)`; also integrates the floor's
/// power (dissipated energy, `-w . nu`) with the same stages.
fn rk4(b: &BoxParams, s: &StructureState, h: f64, force: Push) -> (StructureState, f64) {
    let f = |x: &StructureState| -> (StructureStateDerivative, f64) {
        let (fw, pw) = force(x);
        let d = b.derivative(x, &fw, &pw);
        let load = b.mass_kg * b.gravity_m_s2 - fw.z;
        let torque = (pw.x - x.q[0]) * fw.y - (pw.y - x.q[1]) * fw.x;
        let (w, _) = b.floor_wrench(x, [fw.x, fw.y, torque], load);
        (d, -(w[0] * x.v[0] + w[1] * x.v[1] + w[2] * x.v[2]))
    };
    let (k1, p1) = f(s);
    let (k2, p2) = f(&s.add_scaled(&k1, h / 2.0));
    let (k3, p3) = f(&s.add_scaled(&k2, h / 2.0));
    let (k4, p4) = f(&s.add_scaled(&k3, h));
    let mut out = *s;
    for i in 0..3 {
        out.q[i] += h / 6.0 * (k1.dq[i] + 2.0 * k2.dq[i] + 2.0 * k3.dq[i] + k4.dq[i]);
        out.v[i] += h / 6.0 * (k1.dv[i] + 2.0 * k2.dv[i] + 2.0 * k3.dv[i] + k4.dv[i]);
    }
    (out, h / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4))
}

fn no_force(x: &StructureState) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::zeros(), Vector3::new(x.q[0], x.q[1], 0.5))
}

/// A sliding patch (pure translation, any direction, any yaw) feels `mu_k M g` against its
/// velocity; the vertical part of a push lowers the load.
#[test]
fn box_friction_force_of_a_sliding_patch_is_mu_m_g() {
    for (mass, mu) in [(5.0, 0.15), (20.0, 0.4), (1.0, 0.05)] {
        let b = BoxParams {
            mass_kg: mass,
            mu_static: mu * 1.3,
            mu_kinetic: mu,
            ..BoxParams::default()
        };
        for k in 0..16 {
            let a = k as f64 * 0.4;
            let v = [0.3 * a.cos(), 0.3 * a.sin(), 0.0];
            let s = StructureState { q: [0.0, 0.0, 0.7 * a], v };
            let (w, mode) = b.floor_wrench(&s, [0.0; 3], mass * G);
            assert_eq!(mode, MODE_SLIP);
            let want = mu * mass * G;
            assert!((w[0].hypot(w[1]) - want).abs() < 1e-12 * want, "{w:?} vs {want}");
            assert!((w[0] * v[0] + w[1] * v[1]) / (0.3 * want) + 1.0 < 1e-12, "against v");
            assert!(w[2].abs() < 1e-12 * want, "no moment from a uniform patch: {}", w[2]);
        }
        // A push 10 N downward adds 10 N of load.
        let s = state([0.2, 0.0, 0.0]);
        let d = b.derivative(&s, &Vector3::new(0.0, 0.0, -10.0), &Vector3::new(1.0, -0.5, 0.9));
        assert!((d.dv[0] + mu * (mass * G + 10.0) / mass).abs() < 1e-12);
    }
}

/// A uniform rectangle spinning about its centre feels `mu_k M g rho_bar`, `rho_bar` its mean
/// distance from the centre: the closed form above, equal to a fine numeric integral; the
/// simulator's patch converges to it (64 x 64 within 1e-4) and the default 12 x 9 patch is within
/// 0.4 %. No net force.
#[test]
fn box_friction_torque_of_a_spinning_patch_is_the_closed_form() {
    for (a, b) in [(0.8, 0.6), (1.0, 1.0), (0.3, 1.2)] {
        let cf = mean_distance_closed_form(a, b);
        let num = mean_distance_numeric(a, b, 2000);
        assert!((cf - num).abs() < 1e-7 * cf, "closed form {cf} vs numeric {num}");
        for (n, tol) in [(64, 1e-4), (8, 0.02)] {
            let p = BoxParams {
                length_m: a,
                width_m: b,
                patch_nx: n,
                patch_ny: n,
                ..BoxParams::default()
            };
            let s = state([0.0, 0.0, -0.8]);
            let (w, mode) = p.floor_wrench(&s, [0.0; 3], p.mass_kg * G);
            assert_eq!(mode, MODE_SLIP);
            let want = p.mu_kinetic * p.mass_kg * G * cf;
            assert!((w[2] - want).abs() < tol * want, "{a}x{b} n={n}: {} vs {want}", w[2]);
            assert!(w[0].hypot(w[1]) < 1e-9, "no net force of a spin about the centre");
        }
    }
    let d = BoxParams::default();
    let rel = d.friction_radius_m() / mean_distance_closed_form(d.length_m, d.width_m) - 1.0;
    assert!(rel.abs() < 0.004, "default patch friction radius off by {rel}");
}

/// The quasi-static wrench of a patch turning about the centre of rotation `(0, y_c)` (body
/// frame) under a fine independent integral (`n x n`): `(F_x, F_y, tau)` per unit `mu N`.
fn cor_wrench(a: f64, b: f64, y_c: f64, n: usize) -> [f64; 3] {
    let mut w = [0.0; 3];
    for i in 0..n {
        for j in 0..n {
            let x = ((i as f64 + 0.5) / n as f64 - 0.5) * a;
            let y = ((j as f64 + 0.5) / n as f64 - 0.5) * b;
            // Rotation with rate -1 (clockwise) about (0, y_c): v = -z x (r - c).
            let (vx, vy) = (y - y_c, -x);
            let s = vx.hypot(vy);
            let (fx, fy) = (-vx / s, -vy / s);
            w[0] += fx;
            w[1] += fy;
            w[2] += x * fy - y * fx;
        }
    }
    let nn = (n * n) as f64;
    [w[0] / nn, w[1] / nn, w[2] / nn]
}

/// An off-centre quasi-static push: a slow pusher moving along the body x axis presses the rear
/// side at a lateral offset `e` (a stiff frictionless spring). The box turns away from the pushing
/// side (clockwise for `e > 0`) about a centre of rotation on the other side of the centre, on the
/// body y axis, at the distance the exact quasi-static balance of the patch gives (the friction's
/// line of action through the pusher: `tau / F_x = -e`) and near the ellipsoidal limit surface's
/// `rho_bar^2 / e` (Lynch, Maekawa, Tanie 1992, with `c = tau_max / f_max = rho_bar`).
#[test]
fn box_off_centre_push_turns_away_about_the_limit_surface_centre_of_rotation() {
    // Kinetic friction only (mu_s = mu_k): no stick-slip cycles, a steady quasi-static slide.
    let b = BoxParams { patch_nx: 24, patch_ny: 18, mu_static: 0.15, ..BoxParams::default() };
    let (l, w) = (b.length_m, b.width_m);
    for e in [0.1, 0.2, -0.15] {
        let s0 = StructureState { q: [0.0, 0.0, 0.0], v: [0.0; 3] };
        let (speed, k, c) = (0.02, 2.0e3, 200.0);
        let h = 2.0e-4;
        let mut s = s0;
        let mut t = 0.0;
        // The pusher's tip moves along +x at `speed` from the rear side's plane at lateral `e`;
        // a frictionless spring-damper on its depth `d` behind the side pushes along the normal.
        let push = |x: &StructureState, t: f64| {
            let (sn, cs) = x.q[2].sin_cos();
            let n = Vector3::new(cs, sn, 0.0);
            let tip = Vector3::new(-l / 2.0 + speed * t, e, 0.9);
            let c_W = Vector3::new(x.q[0], x.q[1], 0.9);
            let d = n.dot(&(tip - c_W)) + l / 2.0;
            let p = tip - n * d;
            let d_dot = n.dot(&(Vector3::new(speed, 0.0, 0.0) - b.point_velocity(x, &p)));
            ((n * (k * d + c * d_dot)).scale(if d > 0.0 { 1.0 } else { 0.0 }), p)
        };
        while t < 1.5 {
            let tt = t;
            (s, _) = rk4(&b, &s, h, &|x| push(x, tt));
            t += h;
        }
        let (sn, cs) = s.q[2].sin_cos();
        let (vx, vy) = (cs * s.v[0] + sn * s.v[1], -sn * s.v[0] + cs * s.v[1]);
        let om = s.v[2];
        assert!(om * e < 0.0, "e = {e}: turns away from the pushing side (rate {om})");
        // Centre of rotation in the body frame: where v + om z x r = 0.
        let cor = [-vy / om, vx / om];
        // The pusher's line of action in the body frame now (the box turned a little under the
        // pusher, so the offset is not quite `e`): the predictions use it.
        let (_, p_now) = push(&s, t);
        let e_now = -sn * (p_now.x - s.q[0]) + cs * (p_now.y - s.q[1]);
        assert!((e_now - e).abs() < 0.2 * e.abs(), "offset {e_now} vs {e}");
        let e = e_now;
        // The exact quasi-static prediction, by bisection on y_c (opposite side from e).
        let ratio = |y_c: f64| {
            let wq = cor_wrench(l, w, y_c, 400);
            wq[2] / wq[0]
        };
        // Friction balances the push: tau_f / F_f,x = -(tau_push / F_push) = -(-e) ... i.e. the
        // friction wrench's line of action passes through the pusher: tau_f = -e F_f,x.
        let (mut lo, mut hi) = (-e.signum() * 1e-3, -e.signum() * 20.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (ratio(mid) + e) * (ratio(lo) + e) > 0.0 { lo = mid } else { hi = mid }
        }
        let y_exact = 0.5 * (lo + hi);
        let rho = mean_distance_closed_form(l, w);
        let y_ellipse = -rho * rho / e;
        assert!(
            cor[1] * e < 0.0 && cor[1].abs() > e.abs(),
            "e = {e}: COR {cor:?} on the other side"
        );
        assert!(cor[0].abs() < 0.02, "e = {e}: COR on the body y axis: {cor:?}");
        assert!(
            (cor[1] - y_exact).abs() < 0.02 * y_exact.abs(),
            "e = {e}: COR {} vs exact quasi-static {y_exact}",
            cor[1]
        );
        assert!(
            (cor[1] - y_ellipse).abs() < 0.25 * y_ellipse.abs(),
            "e = {e}: COR {} vs ellipsoid {y_ellipse}",
            cor[1]
        );
        eprintln!("e {e}: COR {:.4} exact {y_exact:.4} ellipsoid {y_ellipse:.4}", cor[1]);
    }
}

/// A free slide (translating and spinning, no push) ends at rest, and the energy the floor's
/// friction dissipated (its power integrated with the same RK4 stages) equals the kinetic energy
/// lost, at every instant.
#[test]
fn box_friction_dissipates_exactly_the_kinetic_energy_lost() {
    let b = BoxParams::default();
    for v0 in [[0.6, 0.2, 1.5], [0.0, -0.4, 0.0], [0.05, 0.0, -3.0]] {
        let mut s = state(v0);
        let e0 = b.kinetic_energy(&s);
        let mut dissipated = 0.0;
        let h = 2.0e-3;
        for _ in 0..2000 {
            let (n, d) = rk4(&b, &s, h, &no_force);
            s = n;
            dissipated += d;
            let e = b.kinetic_energy(&s);
            // (The step where the slip ends holds the law's jump: its RK4 error is O(h).)
            assert!((e0 - e - dissipated).abs() < 1e-4 * e0, "{v0:?}: {} vs {dissipated}", e0 - e);
        }
        assert!(b.kinetic_energy(&s) < 1e-9 * e0, "at rest: {:?}", s.v);
        assert!(dissipated > 0.0);
    }
}

/// Without friction a free slide keeps its linear momentum and its angular momentum about the
/// origin (`I_z w + M (x v_y - y v_x)`).
#[test]
fn box_without_friction_keeps_momentum() {
    let b = BoxParams { mu_static: 0.0, mu_kinetic: 0.0, ..BoxParams::default() };
    let mut s = state([0.4, -0.3, 2.0]);
    let ang = |s: &StructureState| {
        b.yaw_inertia_kg_m2() * s.v[2] + b.mass_kg * (s.q[0] * s.v[1] - s.q[1] * s.v[0])
    };
    let (p0, l0) = ([s.v[0], s.v[1]], ang(&s));
    for _ in 0..5000 {
        s = rk4(&b, &s, 2.0e-3, &no_force).0;
    }
    assert!((s.v[0] - p0[0]).abs() < 1e-14 && (s.v[1] - p0[1]).abs() < 1e-14);
    assert!((ang(&s) - l0).abs() < 1e-12 * l0.abs());
    assert!((s.q[0] - (1.0 + 0.4 * 10.0)).abs() < 1e-9, "straight line at constant speed");
}

/// Stick-slip: at rest a push below `mu_s M g` (through the centre) is held (the box stays within
/// the stick band), one above breaks away and slides against `mu_k M g`; a pure torque below
/// `mu_s M g rho` is held, above it the box turns.
#[test]
fn box_sticks_below_and_breaks_away_above_the_static_limit() {
    let b = BoxParams::default();
    let fs = b.breakaway_force_n();
    let centre = |x: &StructureState| Vector3::new(x.q[0], x.q[1], 0.0);
    for (f, moves) in [(0.9 * fs, false), (1.1 * fs, true)] {
        let mut s = state([0.0; 3]);
        let (_, mode) = b.derivative_with_mode(&s, &Vector3::new(f, 0.0, 0.0), &centre(&s));
        assert_eq!(mode & MODE_BREAKAWAY != 0, moves, "{f}: mode {mode}");
        for _ in 0..1000 {
            s = rk4(&b, &s, 2.0e-3, &|x| (Vector3::new(f, 0.0, 0.0), centre(x))).0;
        }
        let d = (s.q[0] - 1.0).hypot(s.q[1] + 0.5);
        if moves {
            let want = (f - b.mu_kinetic * b.mass_kg * G) / b.mass_kg;
            assert!((s.v[0] / 2.0 - want).abs() < 0.01 * want, "a = {} vs {want}", s.v[0] / 2.0);
        } else {
            assert!(d < 1e-4 && s.v[0].abs() < b.v_stick_m_s, "held: moved {d} m");
            let (_, mode) = b.derivative_with_mode(&s, &Vector3::new(f, 0.0, 0.0), &centre(&s));
            assert_eq!(mode & !4, MODE_STICK);
        }
    }
    let ts = fs * b.friction_radius_m();
    for (tq, turns) in [(0.9 * ts, false), (1.1 * ts, true)] {
        let mut s = state([0.0; 3]);
        // A couple: equal and opposite forces 0.2 m either side of the centre.
        let (_, mode) = b.floor_wrench(&s, [0.0, 0.0, tq], b.mass_kg * G);
        assert_eq!(mode & MODE_BREAKAWAY != 0, turns);
        for _ in 0..5000 {
            let (w, _) = b.floor_wrench(&s, [0.0, 0.0, tq], b.mass_kg * G);
            let d = StructureStateDerivative {
                dq: s.v,
                dv: [w[0] / b.mass_kg, w[1] / b.mass_kg, (tq + w[2]) / b.yaw_inertia_kg_m2()],
            };
            s = s.add_scaled(&d, 1.0e-4);
        }
        let band = b.v_stick_m_s / b.friction_radius_m();
        assert_eq!(s.v[2].abs() > band, turns, "torque {tq}: rate {}", s.v[2]);
    }
}

/// The free slide at the default 2 ms step ends within 1 mm and 0.2 deg of the 1/16 ms run.
#[test]
fn box_free_slide_converges_in_the_time_step() {
    let b = BoxParams::default();
    let run = |h: f64| {
        let mut s = state([0.7, 0.3, 2.0]);
        let n = (2.0 / h).round() as usize;
        for _ in 0..n {
            s = rk4(&b, &s, h, &no_force).0;
        }
        s
    };
    let (a, f) = (run(2.0e-3), run(2.0e-3 / 16.0));
    let dp = (a.q[0] - f.q[0]).hypot(a.q[1] - f.q[1]);
    let dy = (a.q[2] - f.q[2]).abs().to_degrees();
    assert!(dp < 1e-3 && dy < 0.2, "{dp} m, {dy} deg");
}

/// The contact face is the side the pad is in front of, and each side's outward normal points
/// away from the centre; the generic properties of a box.
#[test]
fn box_faces_and_generic_properties() {
    let b = BoxParams::default();
    let p = StructureParams::Box(b.clone());
    let s = StructureState { q: [2.0, 1.0, 0.4], v: [0.0; 3] };
    for k in 0..4 {
        let f = b.side(&s, k);
        let out = f.center_W - Vector3::new(2.0, 1.0, f.center_W.z);
        assert!((out.normalize() - f.normal_W).norm() < 1e-12, "side {k} faces outwards");
        let pad = f.center_W + f.normal_W * 0.05 + f.tangent_W * 0.1;
        let got = p.face_toward(&s, &pad);
        assert!((got.normal_W - f.normal_W).norm() < 1e-12, "pad in front of side {k}");
    }
    assert_eq!(p.motion(), Motion::Translation);
    assert!(!p.is_hinged());
    assert_eq!(p.breakaway_force_n(9.81), Some(b.mu_static * 5.0 * 9.81));
    let bb = p.body_box_W(&s);
    assert_eq!(bb.center_W.z, bb.half_m.z, "on the floor");
    assert_eq!((2.0 * bb.half_m.x, 2.0 * bb.half_m.y), (0.8, 0.6));
    // Gravity is the vehicle's.
    let StructureParams::Box(m) = p.with_gravity(3.7) else { panic!() };
    assert_eq!(m.breakaway_force_n(), b.mu_static * 5.0 * 3.7);
}

/// The `[structure]` section of a box: its own fields over the shared calibration, overrides,
/// errors named by field.
#[test]
fn box_section_reads_and_validates() {
    let sec: StructureSection = toml::from_str(
        "kind = \"box\"\nmass_kg = 8.0\nposition_m = [1.0, 0.5]\n[physics]\nmu_static = 0.3\n",
    )
    .unwrap();
    assert_eq!(sec.kind(), "box");
    let StructureParams::Box(b) = sec.params().unwrap() else { panic!() };
    assert_eq!((b.mass_kg, b.position_m, b.mu_static), (8.0, [1.0, 0.5], 0.3));
    assert_eq!(b.length_m, BoxParams::default().length_m);
    for (extra, field) in [
        ("[physics]\nmu_kinetic = 0.5\n", "physics.mu_kinetic"),
        ("[physics]\npatch_nx = 0\n", "physics.patch_nx"),
        ("[physics]\npush_height_m = 2.0\n", "physics.push_height_m"),
        ("[physics]\nmass_kg = 2.0\n", "physics.mass_kg"),
    ] {
        let sec: StructureSection = toml::from_str(&format!(
            "kind = \"box\"\nmass_kg = 8.0\nposition_m = [1.0, 0.5]\n{extra}"
        ))
        .unwrap();
        match sec.params() {
            Err(uam_sim::structures::SectionError::Field { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{extra}: {other:?}"),
        }
    }
    let bad: StructureSection =
        toml::from_str("kind = \"box\"\nmass_kg = -1.0\nposition_m = [1.0, 0.5]\n").unwrap();
    assert_eq!(bad.check_values().len(), 1);
}

/// A residual motion decayed to 1e-253 m/s (its square underflows to zero) gives a finite
/// derivative, not a division by zero.
#[test]
fn box_stick_band_with_an_underflowing_residual_is_finite() {
    let b = BoxParams::default();
    let s = StructureState { q: [2.13, 0.005, -0.004], v: [4.3e-253, -3.6e-254, 2.4e-253] };
    for f in [Vector3::zeros(), Vector3::new(-1.0e-250, 0.0, 0.0), Vector3::new(3.0, -1.0, 0.0)] {
        let d = b.derivative(&s, &f, &Vector3::new(2.0, -0.3, 0.9));
        assert!(d.dv.iter().chain(d.dq.iter()).all(|x| x.is_finite()), "{f:?}: {d:?}");
    }
}
