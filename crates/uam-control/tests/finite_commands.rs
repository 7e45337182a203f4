//! For any finite inputs (and non-finite ones), every command is finite, the tilt reference within its
//! limit, the thrust within (0, 2 T_bar], and the rotor commands within their limits (property test,
//! 100,000 cases of finite multi-tick sequences including extreme values, plus 20,000 with NaN and
//! infinities).

use proptest::prelude::*;
use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    StructureKind, SurfaceMeasurement, Variant, VehicleNominal,
};

/// Finite values from tame to extreme (f64::MAX, subnormals, huge angles).
fn any_finite() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        4 => -5.0f64..5.0,
        2 => -1e3f64..1e3,
        1 => prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
    ]
}

fn maybe_nonfinite() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![20 => any_finite(), 1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(f64::NEG_INFINITY)]
}

fn v3<S: Strategy<Value = f64> + Clone>(s: S) -> impl Strategy<Value = [f64; 3]> {
    (s.clone(), s.clone(), s).prop_map(|(a, b, c)| [a, b, c])
}

#[derive(Debug, Clone)]
struct Tick {
    p_c: [f64; 3],
    p_e: [f64; 3],
    e_pos: [f64; 3],
    surface: Option<([f64; 3], f64)>,
    e_att: [f64; 3],
    w: [f64; 3],
    joints: [f64; 2],
}

fn tick(s: impl Strategy<Value = f64> + Clone) -> impl Strategy<Value = Tick> {
    (
        v3(s.clone()),
        v3(s.clone()),
        v3(s.clone()),
        prop::option::of((v3(s.clone()), s.clone())),
        v3(s.clone()),
        v3(s.clone()),
        (s.clone(), s),
    )
        .prop_map(|(p_c, p_e, e_pos, surface, e_att, w, j)| Tick {
            p_c,
            p_e,
            e_pos,
            surface,
            e_att,
            w,
            joints: [j.0, j.1],
        })
}

fn check(variant: Variant, door: bool, ticks: &[Tick]) -> Result<(), TestCaseError> {
    let mut cfg = ControllerConfig::default();
    if door {
        cfg.reference.structure = StructureKind::Door;
    }
    let nominal = VehicleNominal::s500();
    let params = ControllerParams::new(cfg, nominal, variant).unwrap();
    let t_bar = params.hover_thrust_n;
    let tilt = params.tilt_limit_rad;
    let mut c = Controller::new(params);
    for (k, t) in ticks.iter().enumerate() {
        let po = c.position_tick(&PositionMeasurement {
            t_s: k as f64 * 0.01,
            p_WC: t.p_c,
            p_WE: t.p_e,
            euler_rad: t.e_pos,
            surface: t.surface.map(|(p, y)| SurfaceMeasurement { p_WS: p, yaw_s_rad: y }),
        });
        prop_assert!(po.attitude_ref_rad.iter().all(|x| x.is_finite()));
        prop_assert!(po.joint_ref_rad.iter().all(|x| x.is_finite()));
        prop_assert!(po.thrust_n > 0.0 && po.thrust_n <= 2.0 * t_bar, "thrust {}", po.thrust_n);
        let (r, p) = (po.attitude_ref_rad[0], po.attitude_ref_rad[1]);
        prop_assert!(r.abs() <= tilt + 1e-12 && p.abs() <= tilt + 1e-12);
        // Total tilt of the reference: cos(tilt) = cos(roll) cos(pitch).
        prop_assert!(
            (r.cos() * p.cos()).acos() <= tilt + 1e-9,
            "tilt {}",
            (r.cos() * p.cos()).acos()
        );
        let i = &po.internals;
        prop_assert!(i.delta_m.is_finite() && i.p_WE_ref.iter().all(|x| x.is_finite()));
        prop_assert!(i.u_u_m_s2.iter().chain(&i.phi_r).chain(&i.phi_0).all(|x| x.is_finite()));
        prop_assert!(i.u_z_sqrt_kg_m_s2.is_finite() && i.structure_speed_m_s.is_finite());
        for _ in 0..2 {
            let ao = c.attitude_tick(&AttitudeMeasurement {
                euler_rad: t.e_att,
                omega_B_rad_s: t.w,
                joint_rad: t.joints,
            });
            prop_assert!(ao.tau_B_n_m.iter().all(|x| x.is_finite()));
            prop_assert!(ao.joint_ref_rad.iter().all(|x| x.is_finite()));
            prop_assert!(ao.internals.u_f_sqrt_kg_m_rad_s2.iter().all(|x| x.is_finite()));
            for (j, f) in ao.rotor_thrust_n.iter().enumerate() {
                let rot = &nominal.rotors[j];
                prop_assert!(
                    *f >= rot.thrust_min_n && *f <= rot.thrust_max_n,
                    "rotor {} = {}",
                    j,
                    f
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40_000, ..ProptestConfig::default() })]

    /// Sequences of 4 ticks of arbitrary finite inputs, every variant.
    #[test]
    fn every_command_finite_and_within_limits(
        ticks in prop::collection::vec(tick(any_finite()), 4),
        v in 0usize..4,
        door in any::<bool>(),
    ) {
        check(Variant::ALL[v], door, &ticks)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    /// The same, with NaN and infinities mixed in: the previous command is held and flagged.
    #[test]
    fn nonfinite_inputs_give_safe_commands(
        ticks in prop::collection::vec(tick(maybe_nonfinite()), 4),
        v in 0usize..4,
    ) {
        check(Variant::ALL[v], false, &ticks)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 60_000, ..ProptestConfig::default() })]

    /// Long-lived controller near a realistic state, with a single extreme tick injected.
    #[test]
    fn realistic_sequence_with_extreme_tick(
        base in v3(-2.0f64..2.0), x in any_finite(), which in 0usize..7, v in 0usize..4,
    ) {
        let mut ticks = Vec::new();
        for k in 0..6 {
            let mut t = Tick {
                p_c: [base[0], base[1], 1.0 + base[2].abs()],
                p_e: [base[0] + 0.45, base[1], 0.95 + base[2].abs()],
                e_pos: [0.05 * base[0], 0.05 * base[1], base[2]],
                surface: Some(([base[0] + 0.5, base[1], 1.0], 0.1 * base[2])),
                e_att: [0.05 * base[0], 0.05 * base[1], base[2]],
                w: [0.1 * base[0], 0.0, 0.0],
                joints: [0.0, 0.0],
            };
            if k == 3 {
                match which {
                    0 => t.p_c[0] = x,
                    1 => t.p_e[2] = x,
                    2 => t.e_pos[1] = x,
                    3 => t.surface = Some(([x, 0.0, 1.0], 0.0)),
                    4 => t.surface = Some(([0.0, 0.0, 1.0], x)),
                    5 => t.w[2] = x,
                    _ => t.e_att[0] = x,
                }
            }
            ticks.push(t);
        }
        check(Variant::ALL[v], false, &ticks)?;
    }
}

/// A NaN measurement is flagged and the previous command is held exactly.
#[test]
fn nan_is_flagged_and_previous_command_held() {
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), Variant::Dob)
            .unwrap();
    let mut c = Controller::new(params);
    let m = PositionMeasurement {
        t_s: 0.0,
        p_WC: [0.0, 0.0, 1.0],
        p_WE: [0.45, 0.0, 1.0],
        euler_rad: [0.0; 3],
        surface: None,
    };
    let good = c.position_tick(&m);
    let bad = c.position_tick(&PositionMeasurement { p_WC: [f64::NAN, 0.0, 1.0], ..m });
    assert!(bad.internals.nonfinite_input && !good.internals.nonfinite_input);
    assert_eq!(bad.attitude_ref_rad, good.attitude_ref_rad);
    assert_eq!(bad.thrust_n, good.thrust_n);
    let a = c.attitude_tick(&AttitudeMeasurement {
        euler_rad: [0.0; 3],
        omega_B_rad_s: [f64::INFINITY, 0.0, 0.0],
        joint_rad: [0.0; 2],
    });
    assert!(a.internals.nonfinite_input);
    assert!(a.rotor_thrust_n.iter().all(|f| f.is_finite()));
}
