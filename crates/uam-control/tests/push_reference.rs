//! The end-effector reference generator (Section IV, Algorithm 1) and the approach phase.

use uam_control::push_reference::{
    EnvelopeParams, Phase, PushReference, ReferenceInput, ReferenceParams, StructureKind,
};
use uam_control::q_filter::QFilterParams;

const H: f64 = 0.01;

fn params(structure: StructureKind) -> ReferenceParams {
    ReferenceParams {
        structure,
        r_fwd_m_s: 0.12,
        r_back_m_s: 0.2,
        kappa_m2_s: 0.02,
        v_rest_m_s: 0.01,
        delta_max_m: 0.5,
        yaw_tol_rad: 3f64.to_radians(),
        r_fwd_door_m_s: 0.04,
        follow_surface_while_moving: true,
        offset_at_yaw_reference: true,
        approach_speed_m_s: 0.2,
        contact_tolerance_m: 0.02,
        speed_filter: QFilterParams::new(1.0, 2.0, 0.1, H).unwrap(),
        rest_filter: QFilterParams::new(1.0, 2.0, 0.2, H).unwrap(),
        period_s: H,
        envelope: EnvelopeParams::OFF,
    }
}

/// A vehicle whose end-effector sits `gap` metres before the surface point along the normal of yaw `yaw_s`.
fn input(p_s: [f64; 3], yaw_s: f64, gap: f64, yaw: f64) -> ReferenceInput {
    let n = [yaw_s.cos(), yaw_s.sin()];
    let p_e = [p_s[0] - gap * n[0], p_s[1] - gap * n[1], p_s[2]];
    // CoM 0.45 m behind the end-effector and 0.1 m above it.
    let p_c = [p_e[0] - 0.45 * n[0], p_e[1] - 0.45 * n[1], p_e[2] + 0.1];
    ReferenceInput {
        surface: Some((p_s, yaw_s)),
        p_WE: p_e,
        p_WC: p_c,
        yaw_rad: yaw,
        tilt_rad: 0.0,
        tilt_demand_rad: 0.0,
        yaw_torque_kept: 1.0,
        tilt_limited: false,
        push_force_hat_n: 0.0,
    }
}

fn in_contact(rg: &mut PushReference, p: &ReferenceParams, p_s: [f64; 3], yaw_s: f64) {
    let o = rg.update(p, &input(p_s, yaw_s, 0.0, yaw_s));
    assert_eq!(o.phase, Phase::Push);
}

/// GIVEN a structure at rest and the end-effector on it, THEN delta grows at r_fwd up to delta_max,
/// the reference lies on the inward normal at delta from the surface, and the yaw reference equals the
/// surface yaw; the CoM references carry the end-effector-to-CoM offset.
#[test]
fn at_rest_delta_grows_at_r_fwd_up_to_delta_max_on_the_inward_normal() {
    let p = params(StructureKind::Cart);
    let yaw_s = 0.7;
    let p_s = [2.0, 1.0, 1.2];
    let mut rg = PushReference::new();
    in_contact(&mut rg, &p, p_s, yaw_s);
    let mut prev = 0.0;
    for k in 1..=600 {
        let o = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s));
        let expect = (k as f64 * p.r_fwd_m_s * H).min(p.delta_max_m);
        assert!((o.delta_m - expect).abs() < 1e-12, "k {k}: {} vs {expect}", o.delta_m);
        assert!(o.delta_m >= prev);
        prev = o.delta_m;
        let n = [yaw_s.cos(), yaw_s.sin()];
        let d = [o.p_e_r_w[0] - p_s[0], o.p_e_r_w[1] - p_s[1]];
        // On the inward normal: no tangential component, normal component = delta.
        assert!((d[0] * n[1] - d[1] * n[0]).abs() < 1e-12);
        assert!((d[0] * n[0] + d[1] * n[1] - o.delta_m).abs() < 1e-12);
        assert_eq!(o.p_e_r_w[2], p_s[2]);
        assert!((o.yaw_r_rad - yaw_s).abs() < 1e-15);
        // q_u,r = p_e,r - (p_e - p_c); z_r = p_s,z - (p_e,z - p_c,z).
        assert!((o.q_u_r_m[0] - (o.p_e_r_w[0] - 0.45 * n[0])).abs() < 1e-12);
        assert!((o.z_r_m - (p_s[2] + 0.1)).abs() < 1e-12);
    }
    assert_eq!(prev, p.delta_max_m);
}

/// GIVEN delta at its maximum, WHEN the structure moves at a steady speed v, THEN delta falls at r_back
/// and is capped by kappa / |v|; the reference keeps following the surface.
#[test]
fn moving_delta_falls_and_is_capped_by_kappa_over_speed() {
    let p = params(StructureKind::Cart);
    let mut rg = PushReference::new();
    let yaw_s = 0.0;
    let mut p_s = [2.0, 0.0, 1.0];
    in_contact(&mut rg, &p, p_s, yaw_s);
    for _ in 0..500 {
        rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s));
    }
    let v = 0.1;
    let mut prev = p.delta_max_m;
    let mut saw_backward = false;
    for k in 0..600 {
        p_s[0] += v * H;
        let o = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s));
        if !o.structure_at_rest {
            // Line 5: at least r_back h less than before (or zero).
            assert!(o.delta_m <= (prev - p.r_back_m_s * H).max(0.0) + 1e-12);
            assert!(o.delta_m <= p.kappa_m2_s / o.structure_speed_m_s + 1e-12);
            assert!(o.delta_m <= prev + 1e-15, "delta must not grow while moving");
            saw_backward = true;
            assert!(
                (o.p_e_r_w[0] - (p_s[0] + o.delta_m)).abs() < 1e-12,
                "p_s_hat follows the surface"
            );
        }
        if k > 300 {
            // Speed estimate converged to v: delta = min(max(0, ...), kappa / v) = 0 after the backward ramp.
            assert!((o.structure_speed_m_s - v).abs() < 1e-6);
            assert!(o.delta_m <= p.kappa_m2_s / v + 1e-9);
        }
        prev = o.delta_m;
    }
    assert!(saw_backward);
    assert_eq!(prev, 0.0, "the backward update drives delta to zero at steady speed");
}

/// GIVEN a slow structure (kappa / v above the backward-updated delta), the cap is kappa / |v|.
#[test]
fn cap_equals_kappa_over_speed() {
    let mut p = params(StructureKind::Cart);
    p.r_back_m_s = 1e-9; // isolate line 6
    let mut rg = PushReference::new();
    let mut p_s = [0.0, 0.0, 1.0];
    in_contact(&mut rg, &p, p_s, 0.0);
    for _ in 0..500 {
        rg.update(&p, &input(p_s, 0.0, 0.0, 0.0));
    }
    let v = 0.08; // kappa / v = 0.25 m < delta_max
    let mut last = None;
    for _ in 0..400 {
        p_s[0] += v * H;
        last = Some(rg.update(&p, &input(p_s, 0.0, 0.0, 0.0)));
    }
    let o = last.unwrap();
    assert!(
        (o.delta_m - p.kappa_m2_s / v).abs() < 1e-6,
        "delta {} vs {}",
        o.delta_m,
        p.kappa_m2_s / v
    );
}

/// GIVEN the door variant, WHEN the vehicle yaw differs from the surface yaw by more than yaw_tol, THEN
/// delta is held (forward update deferred); once the yaw matches, it grows again. The cart ignores yaw.
#[test]
fn door_holds_delta_while_yaw_error_exceeds_tolerance() {
    for kind in [StructureKind::Door, StructureKind::Cart] {
        let p = params(kind);
        let mut rg = PushReference::new();
        let yaw_s = 1.0;
        let p_s = [0.0, 0.0, 1.0];
        in_contact(&mut rg, &p, p_s, yaw_s);
        for _ in 0..50 {
            rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s));
        }
        let held = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s)).delta_m;
        for _ in 0..100 {
            let o = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s + 2.0 * p.yaw_tol_rad));
            match kind {
                StructureKind::Door => {
                    assert_eq!(o.delta_m, held);
                    assert!(o.forward_deferred);
                }
                StructureKind::Cart => assert!(o.delta_m > held && !o.forward_deferred),
            }
        }
        let o = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s + 0.5 * p.yaw_tol_rad));
        assert!(!o.forward_deferred);
        if kind == StructureKind::Door {
            assert!((o.delta_m - (held + p.r_fwd_door_m_s * H)).abs() < 1e-12);
        }
    }
}

/// GIVEN a structure at rest with the yaw matched, THEN the door variant's penetration grows at
/// its own, smaller forward rate `r_fwd_door` (the paper's "more conservatively"), the cart's at
/// `r_fwd`, both linearly in time.
#[test]
fn door_forward_update_uses_its_own_rate() {
    for (kind, rate) in [(StructureKind::Door, 0.04), (StructureKind::Cart, 0.12)] {
        let p = params(kind);
        let mut rg = PushReference::new();
        let (p_s, yaw_s) = ([0.3, -0.2, 1.0], -0.7);
        in_contact(&mut rg, &p, p_s, yaw_s);
        let d0 = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s)).delta_m;
        let mut d = d0;
        for _ in 0..200 {
            d = rg.update(&p, &input(p_s, yaw_s, 0.0, yaw_s)).delta_m;
        }
        assert!((d - d0 - rate * 200.0 * H).abs() < 1e-12, "{kind:?}: {d} {d0}");
    }
}

/// GIVEN a surface 1 m ahead, THEN the approach moves the reference along the normal at the approach
/// speed at the contact height, and switches to Push once the end-effector is within tolerance.
#[test]
fn approach_moves_along_the_normal_at_bounded_speed_then_pushes() {
    let p = params(StructureKind::Cart);
    let mut rg = PushReference::new();
    let yaw_s = -0.4;
    let p_s = [3.0, -1.0, 1.5];
    let mut prev: Option<[f64; 3]> = None;
    for k in 0..200 {
        // The vehicle stays 1 m away: only the reference moves.
        let o = rg.update(&p, &input(p_s, yaw_s, 1.0, yaw_s));
        assert_eq!(o.phase, Phase::Approach);
        assert_eq!(o.delta_m, 0.0);
        assert_eq!(o.p_e_r_w[2], p_s[2]);
        let n = [yaw_s.cos(), yaw_s.sin()];
        let d = [p_s[0] - o.p_e_r_w[0], p_s[1] - o.p_e_r_w[1]];
        assert!((d[0] * n[1] - d[1] * n[0]).abs() < 1e-12, "on the normal line");
        let expect = (1.0 - (k + 1) as f64 * p.approach_speed_m_s * H).max(0.0);
        assert!((d[0] * n[0] + d[1] * n[1] - expect).abs() < 1e-12);
        if let Some(q) = prev {
            let step = ((o.p_e_r_w[0] - q[0]).powi(2) + (o.p_e_r_w[1] - q[1]).powi(2)).sqrt();
            assert!(step <= p.approach_speed_m_s * H + 1e-12);
        }
        prev = Some(o.p_e_r_w);
    }
    // Within tolerance: push.
    let o = rg.update(&p, &input(p_s, yaw_s, 0.5 * p.contact_tolerance_m, yaw_s));
    assert_eq!(o.phase, Phase::Push);
    // No surface: hover where the vehicle is.
    let mut none = input(p_s, yaw_s, 0.3, yaw_s);
    none.surface = None;
    let o = rg.update(&p, &none);
    assert_eq!(o.phase, Phase::Hover);
    assert_eq!(o.q_u_r_m, [none.p_WC[0], none.p_WC[1]]);
    assert_eq!(o.z_r_m, none.p_WC[2]);
}

/// GIVEN the vehicle yawed 0.3 rad off the surface yaw with its pad on the surface (the arm's
/// offset turned with the vehicle), THEN with `offset_at_yaw_reference` the CoM reference lies on
/// the inward normal through `p_e,r`, at the offset's horizontal length behind it; without it the
/// CoM reference follows the measured (turned) offset.
#[test]
fn line_8_offset_turned_to_the_yaw_reference() {
    let yaw_s: f64 = 0.7;
    let yaw = yaw_s + 0.3;
    let p_s = [2.0, 1.0, 1.2];
    // Pad on the surface point; CoM 0.45 m behind the pad along the VEHICLE's heading.
    let p_e = p_s;
    let p_c = [p_e[0] - 0.45 * yaw.cos(), p_e[1] - 0.45 * yaw.sin(), p_e[2] + 0.1];
    let m = ReferenceInput {
        surface: Some((p_s, yaw_s)),
        p_WE: p_e,
        p_WC: p_c,
        yaw_rad: yaw,
        tilt_rad: 0.0,
        tilt_demand_rad: 0.0,
        yaw_torque_kept: 1.0,
        tilt_limited: false,
        push_force_hat_n: 0.0,
    };
    for turned in [true, false] {
        let p = ReferenceParams { offset_at_yaw_reference: turned, ..params(StructureKind::Cart) };
        let mut rg = PushReference::new();
        let o = rg.update(&p, &m);
        assert_eq!(o.phase, Phase::Push);
        let d = [o.p_e_r_w[0] - o.q_u_r_m[0], o.p_e_r_w[1] - o.q_u_r_m[1]];
        let heading = if turned { yaw_s } else { yaw };
        assert!((d[0] - 0.45 * heading.cos()).abs() < 1e-12, "{turned}: {d:?}");
        assert!((d[1] - 0.45 * heading.sin()).abs() < 1e-12, "{turned}: {d:?}");
        // The altitude reference keeps the measured height offset either way.
        assert!((o.z_r_m - (p_s[2] + 0.1)).abs() < 1e-12);
    }
}
