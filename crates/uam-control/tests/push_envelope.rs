//! The push's safety envelope (E1/E2 of `push_reference`): the forward update holds past the tilt
//! margin, the heading tolerance or a loss of yaw authority; the reference backs off past the back-off
//! thresholds, never further than `backoff_max_m` in front of the surface; inside the envelope the
//! generator is Algorithm 1 unchanged.

use uam_control::push_reference::{
    EnvelopeParams, EnvelopeState, Phase, PushReference, ReferenceInput, ReferenceParams,
    StructureKind,
};
use uam_control::q_filter::QFilterParams;
use uam_control::{ControllerConfig, ControllerParams, Variant, VehicleNominal};

const H: f64 = 0.01;

/// The envelope the controller builds from its defaults with a 40 deg tilt limit.
fn envelope() -> EnvelopeParams {
    let mut c = ControllerConfig::default();
    c.limits.tilt_limit_deg = 40.0;
    ControllerParams::new(c, VehicleNominal::s500(), Variant::Dob).unwrap().reference.envelope
}

fn params(structure: StructureKind, envelope: EnvelopeParams) -> ReferenceParams {
    ReferenceParams {
        structure,
        r_fwd_m_s: 0.12,
        r_back_m_s: 0.2,
        kappa_m2_s: 0.02,
        v_rest_m_s: 0.01,
        delta_max_m: 0.5,
        yaw_tol_rad: 3f64.to_radians(),
        r_fwd_door_m_s: 0.015,
        follow_surface_while_moving: true,
        offset_at_yaw_reference: true,
        approach_speed_m_s: 0.2,
        contact_tolerance_m: 0.02,
        speed_filter: QFilterParams::new(1.0, 2.0, 0.1, H).unwrap(),
        rest_filter: QFilterParams::new(1.0, 2.0, 0.2, H).unwrap(),
        period_s: H,
        envelope,
    }
}

/// Pad `pen` beyond a surface at x = 1 m facing -x (normal +x), CoM 0.45 m behind it.
fn input(pen: f64, yaw: f64, tilt_deg: f64, demand_deg: f64, kept: f64) -> ReferenceInput {
    let p_s = [1.0, 0.0, 1.0];
    let p_e = [1.0 + pen, 0.0, 1.0];
    ReferenceInput {
        surface: Some((p_s, 0.0)),
        p_WE: p_e,
        p_WC: [p_e[0] - 0.45, 0.0, 1.1],
        yaw_rad: yaw,
        tilt_rad: tilt_deg.to_radians(),
        tilt_demand_rad: demand_deg.to_radians(),
        yaw_torque_kept: kept,
        tilt_limited: false,
        push_force_hat_n: 0.0,
    }
}

/// In contact, then `n` ticks at rest with the given input; returns the last output.
fn push(
    p: &ReferenceParams,
    rg: &mut PushReference,
    n: usize,
    m: &ReferenceInput,
) -> uam_control::push_reference::ReferenceOutput {
    let mut o = rg.update(p, m);
    for _ in 1..n {
        o = rg.update(p, m);
    }
    o
}

#[test]
fn defaults_have_their_documented_values() {
    let e = envelope();
    assert!(e.enabled);
    assert!((e.tilt_hold_rad.to_degrees() - 38.0).abs() < 1e-12);
    assert!((e.tilt_backoff_rad.to_degrees() - 44.0).abs() < 1e-12);
    assert!((e.heading_hold_rad.to_degrees() - 3.0).abs() < 1e-12);
    assert!((e.heading_backoff_rad.to_degrees() - 10.0).abs() < 1e-12);
    assert_eq!(e.yaw_authority_min, 0.0);
    assert!(!e.hold_force_at_tilt_limit);
    assert!(e.push_budget_n.is_finite() && e.push_hold_n < e.push_budget_n);
    // The back-off keeps the paper's 50 deg in reach of the contact moment's 5 deg overshoot.
    assert!(e.tilt_backoff_rad.to_degrees() + 5.0 < 50.0);
}

/// Inside the envelope the generator is bit for bit the paper's Algorithm 1 (envelope off).
#[test]
fn inside_the_envelope_algorithm_1_is_unchanged() {
    for kind in [StructureKind::Cart, StructureKind::Door] {
        let (pa, pb) = (params(kind, envelope()), params(kind, EnvelopeParams::OFF));
        let (mut a, mut b) = (PushReference::new(), PushReference::new());
        for k in 0..600 {
            let m = input(0.001 * (k % 7) as f64, 0.01, 20.0, 30.0, 1.0);
            let (oa, ob) = (a.update(&pa, &m), b.update(&pb, &m));
            assert_eq!(oa.delta_m.to_bits(), ob.delta_m.to_bits(), "{kind:?} tick {k}");
            assert_eq!(oa.envelope, EnvelopeState::Free);
        }
    }
}

/// E1: past the tilt margin, the heading tolerance, or with the yaw torque cut, delta holds.
#[test]
fn forward_update_holds_past_the_margins() {
    let p = params(StructureKind::Cart, envelope());
    for (yaw_deg, demand_deg) in [(0.0_f64, 38.5), (4.0, 20.0), (-4.0, 20.0)] {
        let mut rg = PushReference::new();
        let free = push(&p, &mut rg, 100, &input(0.0, 0.0, 20.0, 20.0, 1.0));
        assert_eq!(free.phase, Phase::Push);
        assert!(free.delta_m > 0.1, "grows inside the envelope: {}", free.delta_m);
        let held = push(&p, &mut rg, 100, &input(0.0, yaw_deg.to_radians(), 30.0, demand_deg, 1.0));
        assert_eq!(held.envelope, EnvelopeState::Hold, "yaw {yaw_deg}, demand {demand_deg}");
        assert_eq!(held.delta_m, free.delta_m, "held from the first tick past the margin");
    }
}

/// E2: past the back-off thresholds the reference goes to the pad at once (no more push), then out
/// of the surface at `r_backoff_m_s`, never beyond `backoff_max_m`; the door and the cart alike.
#[test]
fn backs_off_to_the_pad_then_out_of_the_surface() {
    for kind in [StructureKind::Cart, StructureKind::Door] {
        let e = envelope();
        let p = params(kind, e);
        for bad in
            [input(0.01, 11f64.to_radians(), 30.0, 30.0, 1.0), input(0.01, 0.0, 45.0, 38.0, 1.0)]
        {
            let mut rg = PushReference::new();
            let grown = push(&p, &mut rg, 300, &input(0.01, 0.0, 20.0, 20.0, 1.0));
            assert!(grown.delta_m > 0.03, "{kind:?}: {}", grown.delta_m);
            let o = rg.update(&p, &bad);
            assert_eq!(o.envelope, EnvelopeState::BackOff);
            assert!((o.delta_m - (0.01 - e.r_backoff_m_s * H)).abs() < 1e-12, "{}", o.delta_m);
            let o2 = rg.update(&p, &bad);
            assert!((o2.delta_m - (o.delta_m - e.r_backoff_m_s * H)).abs() < 1e-12);
            let far = push(&p, &mut rg, 500, &bad);
            assert_eq!(far.delta_m, -e.backoff_max_m);
            // The reference is then in front of the surface point by backoff_max_m.
            assert!((far.p_e_r_w[0] - (1.0 - e.backoff_max_m)).abs() < 1e-12);
            // Back inside the envelope the forward update resumes from there.
            let back = rg.update(&p, &input(0.0, 0.0, 20.0, 20.0, 1.0));
            let r_fwd = if kind == StructureKind::Cart { 0.12 } else { 0.015 };
            assert!((back.delta_m - (far.delta_m + r_fwd * H)).abs() < 1e-12);
            assert_eq!(back.envelope, EnvelopeState::Free);
        }
    }
}

/// A blocked push in a toy closed loop: the demanded tilt integrates the position error (as the
/// horizontal DOB does against a face that does not give way) and the measured tilt overshoots it
/// by 3 deg (the contact moment). Algorithm 1 alone winds the demand to any level; with the
/// envelope the measured tilt stays at the back-off threshold and delta never runs to delta_max.
#[test]
fn blocked_push_stays_inside_the_envelope() {
    let run = |env: EnvelopeParams| {
        let p = params(StructureKind::Cart, env);
        let mut rg = PushReference::new();
        let (mut demand_deg, mut max_demand, mut max_delta) = (0.0_f64, 0.0_f64, 0.0_f64);
        for _ in 0..3000 {
            let o = rg.update(&p, &input(0.0, 0.0, demand_deg + 3.0, demand_deg, 1.0));
            // 40 deg/s of demand per metre of position error (kp/(2 eps) g-scaled, roughly).
            demand_deg += 40.0 * o.delta_m * H;
            max_demand = max_demand.max(demand_deg + 3.0);
            max_delta = max_delta.max(o.delta_m);
        }
        (max_demand, max_delta)
    };
    let (d_off, delta_off) = run(EnvelopeParams::OFF);
    assert!(d_off > 200.0 && delta_off == 0.5, "{d_off} {delta_off}");
    let (d_on, delta_on) = run(envelope());
    assert!(d_on < 44.5, "measured tilt {d_on}");
    assert!(delta_on < 0.5, "delta {delta_on}");
}

/// E2 on yaw authority: a single tick of cut yaw torque (noise on the tight yaw loop) is not a loss
/// of authority; a persistent cut backs off once the filtered fraction falls below the minimum.
#[test]
fn persistent_loss_of_yaw_authority_backs_off() {
    let e = EnvelopeParams { yaw_authority_min: 0.9, ..envelope() };
    let p = params(StructureKind::Cart, e);
    let mut rg = PushReference::new();
    push(&p, &mut rg, 100, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    let o = rg.update(&p, &input(0.01, 0.0, 20.0, 20.0, 0.0));
    assert_eq!(o.envelope, EnvelopeState::Free, "one tick");
    push(&p, &mut rg, 300, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    // Ticks until the filtered fraction (1 - a)^n drops below the minimum.
    let a = H / (e.yaw_authority_tau_s + H);
    let n = ((e.yaw_authority_min).ln() / (1.0 - a).ln()).ceil() as usize;
    for k in 1..=n {
        let o = rg.update(&p, &input(0.01, 0.0, 20.0, 20.0, 0.0));
        let want = if k < n { EnvelopeState::Free } else { EnvelopeState::BackOff };
        assert_eq!(o.envelope, want, "tick {k} of {n}");
    }
}

/// While the tilt limit cuts the demand the reference sits at the pad (the force holds): delta
/// drops to the measured penetration and stays there; without the cut it grows again.
#[test]
fn demand_cut_by_the_tilt_limit_holds_the_force() {
    let p = params(
        StructureKind::Cart,
        EnvelopeParams { hold_force_at_tilt_limit: true, ..envelope() },
    );
    let mut rg = PushReference::new();
    let grown = push(&p, &mut rg, 200, &input(0.01, 0.0, 30.0, 30.0, 1.0));
    assert!(grown.delta_m > 0.1);
    let mut m = input(0.01, 0.0, 40.0, 41.0, 1.0);
    m.tilt_limited = true;
    for _ in 0..50 {
        let o = rg.update(&p, &m);
        assert_eq!(o.envelope, EnvelopeState::Hold);
        assert!((o.delta_m - 0.01).abs() < 1e-12, "{}", o.delta_m);
    }
}

/// While the structure moves (a door turning its face) a heading error does not back off: only the
/// backward update of lines 5-6 acts; the same error at rest backs off.
#[test]
fn heading_backs_off_only_at_rest() {
    let p = params(StructureKind::Cart, envelope());
    let mut rg = PushReference::new();
    push(&p, &mut rg, 200, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    let yaw = 12f64.to_radians();
    let mut o = rg.update(&p, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    for k in 1..200 {
        // The surface (and the pad on it) moves along +x at 0.1 m/s.
        // The heading error comes once the rest test (its own 0.2 s filter) has seen the motion.
        let x = 0.001 * k as f64;
        let mut m = input(0.01, if k > 30 { yaw } else { 0.0 }, 20.0, 20.0, 1.0);
        m.surface = Some(([1.0 + x, 0.0, 1.0], 0.0));
        m.p_WE[0] += x;
        m.p_WC[0] += x;
        o = rg.update(&p, &m);
        if k > 50 {
            assert!(!o.structure_at_rest);
            assert_ne!(o.envelope, EnvelopeState::BackOff, "tick {k}");
        }
    }
    assert!(o.delta_m >= 0.0);
    let mut rg = PushReference::new();
    push(&p, &mut rg, 200, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    assert_eq!(rg.update(&p, &input(0.01, yaw, 20.0, 20.0, 1.0)).envelope, EnvelopeState::BackOff);
}

/// The push budget's defaults: the horizontal DOB's reading (linear in `Phi` at the hover thrust,
/// `T_bar sin(tilt)`) of the force held at 4 deg below the tilt limit, the forward update holding
/// at 95 % of it. The hold threshold's tilt lies above the 42 kg cart's break-away tilt (32.4 deg
/// with the shared calibration) and the budget's below the tilt limit.
#[test]
fn push_budget_is_the_force_at_four_degrees_below_the_tilt_limit() {
    let e = envelope();
    let t_bar = VehicleNominal::s500().mass_kg * uam_control::math::GRAVITY_M_S2;
    let want = t_bar * 36f64.to_radians().sin();
    assert!((e.push_budget_n - want).abs() < 1e-9, "{} vs {want}", e.push_budget_n);
    assert!((e.push_hold_n - 0.95 * want).abs() < 1e-9);
    let hold_tilt_deg = (e.push_hold_n / t_bar).asin().to_degrees();
    assert!(hold_tilt_deg > 32.4 + 1.0 && hold_tilt_deg < 36.0, "hold at {hold_tilt_deg} deg");
    // Off with the envelope.
    assert_eq!(EnvelopeParams::OFF.push_budget_n, f64::INFINITY);
}

/// E1/E2 on the force estimate: below 95 % of the budget the forward update runs; between 95 % and
/// 100 % delta holds; over the budget at rest for the dwell the penetration is capped at the pad and
/// the cap lowered at `r_backoff_m_s` (Algorithm 1's delta kept under it); a non-finite estimate
/// counts as over the budget; once the face moved `push_release_m` the cap goes and the reference
/// is Algorithm 1's again.
#[test]
fn push_budget_holds_then_caps_the_penetration_on_the_force_estimate() {
    let e = envelope();
    assert!((e.push_budget_dwell_s - 0.3).abs() < 1e-12 && (e.push_release_m - 0.02).abs() < 1e-12);
    let p = params(StructureKind::Cart, e);
    let with_f = |f: f64, x: f64| {
        let mut m = input(0.01, 0.0, 20.0, 20.0, 1.0);
        m.push_force_hat_n = f;
        m.surface = Some(([1.0 + x, 0.0, 1.0], 0.0));
        m.p_WE[0] += x;
        m.p_WC[0] += x;
        m
    };
    let mut rg = PushReference::new();
    let grown = push(&p, &mut rg, 100, &with_f(0.9 * e.push_budget_n, 0.0));
    assert_eq!(grown.envelope, EnvelopeState::Free);
    assert!(grown.delta_m > 0.1);
    let held = push(&p, &mut rg, 50, &with_f(0.97 * e.push_budget_n, 0.0));
    assert_eq!(held.envelope, EnvelopeState::Hold);
    assert_eq!(held.delta_m, grown.delta_m);
    // Over the budget: nothing for the dwell (30 ticks of 10 ms), then the cap at the pad.
    let dwell_ticks = (e.push_budget_dwell_s / H).round() as usize;
    for k in 1..dwell_ticks {
        let o = rg.update(&p, &with_f(1.01 * e.push_budget_n, 0.0));
        assert_eq!(o.delta_m, grown.delta_m, "tick {k}");
    }
    let mut o = rg.update(&p, &with_f(f64::NAN, 0.0));
    if o.envelope != EnvelopeState::BackOff {
        // The dwell's last tick (30 x 10 ms in floating point).
        o = rg.update(&p, &with_f(f64::NAN, 0.0));
    }
    assert_eq!(o.envelope, EnvelopeState::BackOff);
    assert!((o.delta_m - (0.01 - e.r_backoff_m_s * H)).abs() < 1e-12, "{}", o.delta_m);
    assert!((o.p_e_r_w[0] - (1.0 + o.delta_m)).abs() < 1e-12);
    let far = push(&p, &mut rg, 300, &with_f(1.2 * e.push_budget_n, 0.0));
    assert_eq!(far.delta_m, -e.backoff_max_m);
    // Between hold and budget the cap stays; below the hold threshold it rises at r_fwd.
    let o = rg.update(&p, &with_f(0.97 * e.push_budget_n, 0.0));
    assert_eq!((o.envelope, o.delta_m), (EnvelopeState::Hold, -e.backoff_max_m));
    let o = rg.update(&p, &with_f(0.5 * e.push_budget_n, 0.0));
    assert!((o.delta_m - (-e.backoff_max_m + 0.12 * H)).abs() < 1e-12, "{}", o.delta_m);
    // The face gives way by more than push_release_m: Algorithm 1's delta again (it was kept).
    let o = rg.update(&p, &with_f(1.2 * e.push_budget_n, 0.03));
    assert!(o.delta_m > 0.1, "released: {}", o.delta_m);
}

/// A blocked push in a toy closed loop where the contact force follows the penetration of the
/// reference (the DOB integrates the position error until the vehicle is at the reference: a
/// compliant face of stiffness `k` gives `F -> k delta`, the pad penetrating it by `F / k`): the force settles inside the budget's band and stays there, at any face stiffness, and
/// the measured tilt (the force's tilt plus a 4 deg contact-moment overshoot) stays under the
/// tilt back-off.
#[test]
fn blocked_push_settles_inside_the_push_budget() {
    let e = envelope();
    let p = params(StructureKind::Cart, e);
    let t_bar = VehicleNominal::s500().mass_kg * uam_control::math::GRAVITY_M_S2;
    for k_n_m in [200.0, 1000.0, 5000.0] {
        let mut rg = PushReference::new();
        let (mut f, mut f_max, mut f_late_min) = (0.0_f64, 0.0_f64, f64::INFINITY);
        let mut max_tilt_deg = 0.0_f64;
        for tick in 0..3000 {
            let tilt_deg = (f / t_bar).min(1.0).asin().to_degrees();
            // The pad penetrates the compliant face by F / k.
            let mut m = input(f / k_n_m, 0.0, tilt_deg + 4.0, tilt_deg, 1.0);
            m.push_force_hat_n = f;
            let o = rg.update(&p, &m);
            // The force approaches k * delta with the loop's 0.5 s time constant.
            let target = (k_n_m * o.delta_m).max(0.0);
            f += (target - f) * H / 0.5;
            f_max = f_max.max(f);
            if tick > 1500 {
                f_late_min = f_late_min.min(f);
            }
            max_tilt_deg = max_tilt_deg.max(tilt_deg);
        }
        // The dwell lets the force overshoot the budget for 0.3 s (the toy has no tilt limit; the
        // controller's caps the reference at 40 deg): under the tilt back-off's 44 deg, then the
        // force settles in the budget's band.
        let backoff_deg = e.tilt_backoff_rad.to_degrees();
        assert!(max_tilt_deg < backoff_deg, "k {k_n_m}: peak tilt {max_tilt_deg} deg, {f_max} N");
        assert!(
            f_late_min > 0.7 * e.push_budget_n,
            "k {k_n_m}: the hold keeps pushing: {f_late_min} N"
        );
    }
}

/// The push's yaw moment `L F_hat |sin(psi)|` (L = 0.45 m here): under its budget nothing happens,
/// over it the reference backs off whether the structure rests or moves, down to
/// `yaw_moment_backoff_max_m` (deeper than the other back-offs), and once the moment is back inside
/// the reference returns at once to the pad (here 1 cm in) and holds there.
#[test]
fn the_yaw_moment_backs_off_deeper_and_hands_back_to_the_pad() {
    let e = envelope();
    assert!((e.yaw_moment_backoff_n_m - 0.3).abs() < 1e-12);
    assert!(e.yaw_moment_backoff_max_m > e.backoff_max_m);
    for kind in [StructureKind::Cart, StructureKind::Door] {
        let p = params(kind, e);
        let with = |pen: f64, yaw_deg: f64, f_n: f64| ReferenceInput {
            push_force_hat_n: f_n,
            ..input(pen, yaw_deg.to_radians(), 20.0, 20.0, 1.0)
        };
        // 2.5 deg at 12 N: 0.45 * 12 * sin(2.5 deg) = 0.236 N m, under the budget (and under the
        // 3 deg heading hold and the push hold: delta keeps growing).
        let mut rg = PushReference::new();
        let before = push(&p, &mut rg, 300, &with(0.01, 0.0, 5.0)).delta_m;
        let o = push(&p, &mut rg, 10, &with(0.01, 2.5, 12.0));
        assert_eq!(o.envelope, EnvelopeState::Free, "{kind:?}");
        assert!(o.delta_m > before);
        // 5 deg at 12 N: 0.471 N m: back off, below the 10 deg heading test and the push budget.
        let over = with(0.01, 5.0, 12.0);
        assert!(0.45 * 12.0 * 5f64.to_radians().sin() > e.yaw_moment_backoff_n_m);
        assert!(12.0 < e.push_budget_n);
        let o = rg.update(&p, &over);
        assert_eq!(o.envelope, EnvelopeState::BackOff, "{kind:?}");
        assert!((o.delta_m - (0.01 - e.r_backoff_m_s * H)).abs() < 1e-12, "{}", o.delta_m);
        let far = push(&p, &mut rg, 500, &over);
        assert_eq!(far.delta_m, -e.yaw_moment_backoff_max_m, "{kind:?}");
        // Back inside the budget (the force shed): at once back to the pad, which is 1 cm in.
        let back = rg.update(&p, &with(0.01, 2.5, 8.0));
        assert!((back.delta_m - 0.01).abs() < 1e-12, "{kind:?}: {}", back.delta_m);
        // A pad that left the face: the reference goes to the face, not to the pad.
        let mut rg = PushReference::new();
        push(&p, &mut rg, 300, &with(0.01, 0.0, 5.0));
        push(&p, &mut rg, 500, &over);
        let back = rg.update(&p, &with(-0.05, 2.5, 1.0));
        assert_eq!(back.delta_m, 0.0, "{kind:?}");
    }
}

/// A door's surface point measured through its slab's yaw at 5 mrad of attitude noise on a 0.9 m
/// lever (4.5 mm per frame, a frame every tick): the rest test's own 0.2 s filter keeps the door at
/// rest and the door's penetration builds at its forward rate; with the rest test on the 0.1 s
/// filter the backward update keeps it near zero (the `robustness-door` failures at high attitude
/// noise, docs/ROBUSTNESS.md).
#[test]
fn motion_capture_noise_on_a_door_does_not_read_as_motion() {
    let mut rng = 0x2545_f491_4f6c_dd1d_u64;
    let mut normal = || {
        // Sum of 12 uniforms minus 6: unit variance, deterministic.
        (0..12)
            .map(|_| {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    };
    let noise: Vec<f64> = (0..1000).map(|_| 0.9 * 0.005 * normal()).collect();
    let mut grown = [0.0; 2];
    for (slot, rest_eps) in [(0, 0.2), (1, 0.1)] {
        let mut p = params(StructureKind::Door, envelope());
        p.rest_filter = QFilterParams::new(1.0, 2.0, rest_eps, H).unwrap();
        let mut rg = PushReference::new();
        let mut o = None;
        for n in &noise {
            let mut m = input(0.0, 0.0, 10.0, 10.0, 1.0);
            // The slab's yaw error moves the surface point along the normal (x) by the lever arm.
            m.surface = Some(([1.0 + n, 0.0, 1.0], 0.0));
            m.p_WE = [1.0 + n, 0.0, 1.0];
            m.p_WC = [0.55 + n, 0.0, 1.1];
            o = Some(rg.update(&p, &m));
        }
        grown[slot] = o.unwrap().delta_m;
    }
    // 10 s at 0.015 m/s would be 0.15 m without noise.
    assert!(grown[0] > 0.12, "0.2 s rest filter: {}", grown[0]);
    assert!(grown[1] < 0.05, "0.1 s rest filter: {}", grown[1]);
}

/// After a back-off has ended with the pad off the face, the reference returns to the face at
/// `r_backoff_m_s` and stops there, even while a door's yaw test defers the forward update (the
/// `robustness-door` runs that lost contact for good, docs/HEADING.md); with the pad still on the
/// face nothing changes.
#[test]
fn after_a_back_off_the_reference_returns_to_a_face_the_pad_left() {
    let e = envelope();
    let p = params(StructureKind::Door, e);
    let mut rg = PushReference::new();
    push(&p, &mut rg, 300, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    // 11 deg of heading error at rest: the heading back-off takes the reference out.
    let far = push(&p, &mut rg, 500, &input(0.01, 11f64.to_radians(), 20.0, 20.0, 1.0));
    assert_eq!(far.delta_m, -e.backoff_max_m);
    // 5 deg: inside the back-off threshold, past the yaw tolerance (deferred) and the heading hold.
    let off_face = input(-0.05, 5f64.to_radians(), 5.0, 5.0, 1.0);
    let o = rg.update(&p, &off_face);
    assert!(o.forward_deferred);
    assert!((o.delta_m - (far.delta_m + e.r_backoff_m_s * H)).abs() < 1e-12, "{}", o.delta_m);
    let later = push(&p, &mut rg, 200, &off_face);
    assert_eq!(later.delta_m, 0.0);
    // The pad on the face (1 cm in) with the reference behind it: held where it is.
    let mut rg = PushReference::new();
    push(&p, &mut rg, 300, &input(0.01, 0.0, 20.0, 20.0, 1.0));
    let far = push(&p, &mut rg, 500, &input(0.01, 11f64.to_radians(), 20.0, 20.0, 1.0));
    let on_face = input(0.01, 5f64.to_radians(), 5.0, 5.0, 1.0);
    let o = push(&p, &mut rg, 50, &on_face);
    assert_eq!(o.delta_m, far.delta_m);
}
