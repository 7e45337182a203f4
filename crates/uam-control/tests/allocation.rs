//! Quad-X control allocation: exact inside the limits, limits always respected, priorities
//! (roll/pitch and thrust ahead of yaw) when something must give.

use proptest::prelude::*;
use uam_control::VehicleNominal;
use uam_control::allocation::Mixer;

fn s500_mixer() -> Mixer {
    let n = VehicleNominal::s500();
    Mixer::new(
        core::array::from_fn(|i| n.rotors[i].x_m),
        core::array::from_fn(|i| n.rotors[i].y_m),
        core::array::from_fn(|i| n.rotors[i].yaw_m),
        [0.0; 4],
        [20.0; 4],
    )
    .unwrap()
}

/// GIVEN a feasible wrench, THEN the allocation reproduces it exactly, with the mixer's sign conventions
/// (T = sum f, tau_x = sum y f, tau_y = -sum x f, tau_z = sum yaw f).
#[test]
fn feasible_wrench_is_reproduced_exactly() {
    let m = s500_mixer();
    let a = m.allocate(26.5, &[0.3, -0.2, 0.05]);
    assert!(!a.saturated);
    let f = a.rotor_thrust_n;
    let n = VehicleNominal::s500();
    let t: f64 = f.iter().sum();
    let tx: f64 = (0..4).map(|i| n.rotors[i].y_m * f[i]).sum();
    let ty: f64 = (0..4).map(|i| -n.rotors[i].x_m * f[i]).sum();
    let tz: f64 = (0..4).map(|i| n.rotors[i].yaw_m * f[i]).sum();
    for (got, want) in [(t, 26.5), (tx, 0.3), (ty, -0.2), (tz, 0.05)] {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    // A positive roll torque (about +x_B) loads the left rotors (y > 0: rotors 1 and 2).
    assert!(f[1] + f[2] > f[0] + f[3]);
}

/// GIVEN a yaw demand too large for the rotors, THEN thrust and roll/pitch are kept and yaw gives.
#[test]
fn yaw_gives_first() {
    let m = s500_mixer();
    let a = m.allocate(40.0, &[0.5, 0.3, 5.0]);
    assert!(a.saturated && a.yaw_scale < 1.0 && a.roll_pitch_scale == 1.0);
    assert!((a.achieved[0] - 40.0).abs() < 1e-9);
    assert!((a.achieved[1] - 0.5).abs() < 1e-9 && (a.achieved[2] - 0.3).abs() < 1e-9);
    assert!(a.achieved[3] > 0.0 && a.achieved[3] < 5.0);
}

/// GIVEN a roll torque that does not fit at full thrust, THEN the thrust shifts so the torque is kept.
#[test]
fn thrust_shifts_to_keep_roll_pitch() {
    let m = s500_mixer();
    let a = m.allocate(78.0, &[2.0, 0.0, 0.0]);
    assert!(a.saturated && a.roll_pitch_scale == 1.0);
    assert!((a.achieved[1] - 2.0).abs() < 1e-9);
    assert!(a.achieved[0] < 78.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    /// Every rotor within its limits; the achieved roll/pitch torque is the commanded one scaled by
    /// `roll_pitch_scale` (direction kept); the achieved yaw has the commanded sign and no more magnitude.
    #[test]
    fn limits_always_hold_and_directions_are_kept(
        t in -10.0f64..120.0, tx in -20.0f64..20.0, ty in -20.0f64..20.0, tz in -5.0f64..5.0,
    ) {
        let m = s500_mixer();
        let a = m.allocate(t, &[tx, ty, tz]);
        for f in a.rotor_thrust_n {
            prop_assert!((0.0..=20.0).contains(&f));
        }
        let s = a.roll_pitch_scale;
        prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&a.yaw_scale));
        prop_assert!((a.achieved[1] - s * tx).abs() < 1e-9 && (a.achieved[2] - s * ty).abs() < 1e-9);
        prop_assert!(a.achieved[3] * tz >= -1e-12 && a.achieved[3].abs() <= tz.abs() + 1e-9);
        if !a.saturated {
            prop_assert!((a.achieved[0] - t).abs() < 1e-9);
        }
    }
}

/// A singular geometry (all rotors on a line) is rejected with the parameter named.
#[test]
fn singular_geometry_is_rejected() {
    let e =
        Mixer::new([0.1, 0.2, 0.3, 0.4], [0.0; 4], [0.01, -0.01, 0.01, -0.01], [0.0; 4], [20.0; 4])
            .unwrap_err();
    assert_eq!(e.path(), "nominal.rotors");
    assert!(
        Mixer::new(
            [0.1, -0.1, 0.1, -0.1],
            [-0.1, 0.1, 0.1, -0.1],
            [-0.01, -0.01, 0.01, 0.01],
            [0.0; 4],
            [-1.0; 4]
        )
        .is_err()
    );
}
