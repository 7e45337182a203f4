//! Configuration: defaults validate, every rule names its parameter, variant names round-trip.

use uam_control::{ControllerConfig, ControllerParams, Variant, VehicleNominal};

fn err(cfg: ControllerConfig) -> uam_control::ParamError {
    ControllerParams::new(cfg, VehicleNominal::s500(), Variant::Dob).unwrap_err()
}

#[test]
fn defaults_validate_for_every_variant() {
    for v in Variant::ALL {
        let p =
            ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), v).unwrap();
        assert!((p.hover_thrust_n - 2.7 * 9.81).abs() < 1e-12);
        assert!(p.thrust_range_n[0] > 0.0 && p.thrust_range_n[1] <= 2.0 * p.hover_thrust_n);
        assert!((p.tilt_limit_rad - 50f64.to_radians()).abs() < 1e-15);
    }
}

#[test]
fn each_rule_names_its_parameter() {
    let base = ControllerConfig::default();
    let mut c = base;
    c.dob.a0 = 1.0;
    c.dob.a1 = 1.2; // a0 / a1^2 = 0.69
    let e = err(c);
    assert_eq!(e.path(), "dob.a0/a1^2");
    assert!(e.to_string().contains("1/2"), "{e}");
    let mut c = base;
    c.dob.eps_u_s = 0.0;
    assert_eq!(err(c).path(), "dob.eps_u_s");
    let mut c = base;
    c.dob.eps_f_s = f64::NAN;
    assert_eq!(err(c).path(), "dob.eps_f_s");
    let mut c = base;
    c.attitude_period_s = -0.004;
    assert_eq!(err(c).path(), "attitude_period_s");
    let mut c = base;
    c.position_period_s = 0.0;
    assert_eq!(err(c).path(), "position_period_s");
    let mut c = base;
    c.dob.saturation_u_m_s2.bound = 5.0; // below the linear range 9
    assert_eq!(err(c).path(), "dob.saturation_u_m_s2.bound");
    let mut c = base;
    c.horizontal.kp_per_s2 = -1.0;
    assert_eq!(err(c).path(), "horizontal.kp_per_s2");
    let mut c = base;
    c.limits.tilt_limit_deg = 70.0;
    let e = err(c);
    assert_eq!(e.path(), "limits.tilt_limit_deg");
    assert!(e.to_string().contains("Lemma 2"));
    let mut c = base;
    c.limits.thrust_max_ratio = 2.5;
    assert_eq!(err(c).path(), "limits.thrust_max_ratio");
    let mut c = base;
    c.reference.kappa_m2_s = 0.0;
    assert_eq!(err(c).path(), "reference.kappa_m2_s");
    let mut c = base;
    c.reference.envelope.push_release_m = -1.0;
    assert_eq!(err(c).path(), "reference.envelope.push_release_m");
    let mut c = base;
    c.reference.envelope.tilt_margin_deg = 60.0; // above the 50 deg tilt limit
    let e = err(c);
    assert_eq!(e.path(), "reference.envelope.tilt_margin_deg");
    assert_eq!(e.path().to_string(), "reference.envelope.tilt_margin_deg");
    assert!(e.to_string().contains("`reference.envelope.tilt_margin_deg` = 60"), "{e}");
    let mut c = base;
    c.pid.vel_kd[2] = f64::INFINITY;
    assert_eq!(err(c).path(), "pid.vel_kd");
    let mut c = base;
    c.attitude.max_rate_rad_s[0] = 0.0;
    assert_eq!(err(c).path(), "attitude.max_rate_rad_s");
    let mut n = VehicleNominal::s500();
    n.mass_kg = 0.0;
    assert_eq!(ControllerParams::new(base, n, Variant::Pd).unwrap_err().path(), "nominal.mass_kg");
    let mut n = VehicleNominal::s500();
    n.rotors.iter_mut().for_each(|r| r.thrust_max_n = 5.0); // 20 N total < m g
    assert_eq!(
        ControllerParams::new(base, n, Variant::Pd).unwrap_err().path(),
        "nominal.rotors.thrust_max_n"
    );
}

#[test]
fn variant_names_round_trip_and_unknown_lists_allowed() {
    for v in Variant::ALL {
        assert_eq!(v.as_str().parse::<Variant>().unwrap(), v);
        assert_eq!(v.to_string(), v.as_str());
    }
    assert_eq!(["pd", "pid", "dob-f", "dob-paper", "dob"], Variant::ALL.map(Variant::as_str));
    assert_eq!(Variant::NAMES, "pd, pid, dob-f, dob-paper, dob", "built from ALL");
    let e = "dobf".parse::<Variant>().unwrap_err().to_string();
    assert!(e.contains("pd, pid, dob-f, dob-paper, dob"), "{e}");
}

#[cfg(feature = "serde")]
#[test]
fn toml_with_defaults_and_unknown_fields_rejected() {
    let c: ControllerConfig = toml::from_str(
        r#"
        position_period_s = 0.008
        [dob]
        eps_u_s = 0.15
        [reference]
        structure = "door"
        "#,
    )
    .unwrap();
    assert_eq!(c.position_period_s, 0.008);
    assert_eq!(c.dob.eps_u_s, 0.15);
    assert_eq!(c.dob.a1, 2.0);
    assert_eq!(c.reference.structure, uam_control::StructureKind::Door);
    assert_eq!(c.attitude_period_s, 0.004);
    let e = toml::from_str::<ControllerConfig>("[dob]\neps_x = 1.0\n").unwrap_err().to_string();
    assert!(e.contains("eps_x"), "{e}");
    let v: std::collections::BTreeMap<String, Variant> = toml::from_str("a = \"dob-f\"").unwrap();
    assert_eq!(v["a"], Variant::DobF);
    let n: VehicleNominal =
        toml::from_str(&toml::to_string(&VehicleNominal::s500()).unwrap()).unwrap();
    assert_eq!(n, VehicleNominal::s500());
}
