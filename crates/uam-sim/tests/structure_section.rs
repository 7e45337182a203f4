//! The scenario's `[structure]` section, read and validated by the simulator: each kind's own
//! fields, its `[structure.physics]` overrides over the shared calibration, errors named by the
//! section's own fields, and the generic properties the runner, metrics, sweeps and figures read
//! instead of the kind (motion, hinge, break-away force, drawn box).

mod common;
use common::breakaway_by_push;
use uam_sim::structures::{
    CartParams, DoorParams, Motion, SectionError, StructureParams, StructureSection, WallParams,
};

fn section(src: &str) -> StructureSection {
    toml::from_str(src).unwrap()
}

/// The field an error names (relative to the section) and its problem and allowed text.
fn field_of(e: &SectionError) -> (String, String) {
    match e {
        SectionError::Field { field, problem, allowed } => {
            (field.clone(), format!("{problem} {allowed}"))
        }
        SectionError::Physics { error, .. } => ("physics".into(), error.message().to_string()),
    }
}

#[test]
fn each_kind_reads_its_own_fields_over_the_shared_calibration() {
    let c = section("kind = \"cart\"\nmass_kg = 42.0\nposition_m = [1.0, 0.5]\n");
    assert_eq!(c.kind(), "cart");
    let want = CartParams { mass_kg: 42.0, position_m: [1.0, 0.5], ..CartParams::default() };
    assert_eq!(c.params().unwrap(), StructureParams::Cart(want));
    let d = section(
        "kind = \"door\"\nlever_arm_m = 0.85\nhinge_m = [1.5, 0.85]\n[physics]\nhinge_friction_n_m = 9.0\n",
    );
    let StructureParams::Door(p) = d.params().unwrap() else { panic!() };
    assert_eq!((p.lever_arm_m, p.hinge_m, p.hinge_friction_n_m), (0.85, [1.5, 0.85], 9.0));
    assert_eq!(p.width_m, DoorParams::default().width_m, "the rest is the shared calibration");
    let w = section("kind = \"wall\"\ncenter_m = [1.5, 0.0, 1.0]\n");
    assert_eq!(w.params().unwrap(), StructureParams::Wall(WallParams::default()));
    // Written back, the section reads the same (the sweeps rewrite scenario files).
    let again: StructureSection = toml::from_str(&toml::to_string(&d).unwrap()).unwrap();
    assert_eq!(again, d);
}

/// Every problem is named by the section's own field: its own values, a physics key it sets
/// itself, an unknown or mistyped physics key, a physics value out of range (a door's slab
/// `mass_kg` is a physics field, a cart's is its own), a non-finite position.
#[test]
fn errors_name_the_sections_own_fields() {
    let cart = "kind = \"cart\"\nmass_kg = 42.0\nposition_m = [1.0, 0.0]\n";
    let door = "kind = \"door\"\nlever_arm_m = 0.95\nhinge_m = [1.5, 0.95]\n";
    let e = section(&cart.replace("42.0", "-1.0")).check_values();
    assert_eq!(field_of(&e[0]).0, "mass_kg");
    assert!(field_of(&e[0]).1.contains("(0, 1000] kg"), "{e:?}");
    let e = section(&door.replace("0.95\nh", "1.5\nh")).check_values();
    assert_eq!(field_of(&e[0]).0, "lever_arm_m");
    let cases: &[(&str, &str, &str)] = &[
        (cart, "[physics]\nmass_kg = 5.0\n", "physics.mass_kg"),
        (cart, "[physics]\nmu_static = 2.0\n", "physics.mu_static"),
        (cart, "[physics]\nmu_statik = 0.1\n", "physics"),
        (cart, "[physics]\nlength_m = \"long\"\n", "physics"),
        (door, "[physics]\nmass_kg = -3.0\n", "physics.mass_kg"),
        (door, "[physics]\nhinge_m = [0.0, 0.0]\n", "physics.hinge_m"),
    ];
    for (base, extra, field) in cases {
        let e = section(&format!("{base}{extra}")).params().expect_err(extra);
        assert_eq!(field_of(&e).0, *field, "{extra}: {e:?}");
    }
    let e = section(&cart.replace("42.0", "0.05")).params().unwrap_err();
    assert_eq!(field_of(&e).0, "mass_kg", "the simulator's own range of a cart's mass");
    let nan = section(&cart.replace("[1.0, 0.0]", "[nan, 0.0]"));
    assert_eq!(field_of(&nan.check_geometry().unwrap()).0, "", "the section itself");
    assert!(section(cart).check_geometry().is_none());
    // Invalid overrides: the calibration without them.
    let bad = section(&format!("{cart}[physics]\nmu_static = 2.0\n"));
    let StructureParams::Cart(p) = bad.params_or_defaults() else { panic!() };
    assert_eq!((p.mu_static, p.mass_kg), (CartParams::default().mu_static, 42.0));
}

/// The generic properties: a cart translates, a door rotates (and is hinged), a wall neither;
/// their displacement between two poses, their break-away force, their drawn box.
#[test]
fn generic_properties_of_each_kind() {
    let cart = StructureParams::Cart(CartParams { mass_kg: 42.0, ..CartParams::default() });
    let door = StructureParams::Door(DoorParams::default());
    let wall = StructureParams::Wall(WallParams::default());
    assert_eq!(
        [cart.motion(), door.motion(), wall.motion()],
        [Motion::Translation, Motion::Rotation, Motion::None]
    );
    assert!(door.is_hinged() && !cart.is_hinged() && !wall.is_hinged());
    let (a, b) = ([1.0, 2.0, 3.0], [4.0, 6.0, 3.0 - 0.25]);
    assert_eq!(Motion::Translation.displacement(a, b), 5.0);
    assert_eq!(Motion::Rotation.displacement(a, b), 0.25);
    assert_eq!(Motion::None.displacement(a, b), 0.0);
    // A yaw across +-pi is a small rotation.
    let wrapped = Motion::Rotation.displacement([0.0, 0.0, 3.1], [0.0, 0.0, -3.1]);
    assert!((wrapped - (std::f64::consts::TAU - 6.2)).abs() < 1e-12, "{wrapped}");
    let g = 9.81;
    // The break-away force each kind reports is the push at which its dynamics start to move it.
    for p in [&cart, &door] {
        let f = p.breakaway_force_n(g).unwrap();
        let pushed = breakaway_by_push(p);
        assert!((f - pushed).abs() < 1e-6, "{:?}: reported {f} N, dynamics {pushed} N", p.motion());
    }
    assert_eq!(wall.breakaway_force_n(g), None);
    // The cart's box stands on the floor under its face's top; the door's slab spans its width.
    let s = cart.initial_state();
    let b = cart.body_box_W(&s);
    assert_eq!(b.center_W.z, b.half_m.z, "on the floor");
    assert_eq!(2.0 * b.half_m.x, 0.8);
    let bd = door.body_box_W(&door.initial_state());
    assert_eq!(2.0 * bd.half_m.x, 1.2);
}
