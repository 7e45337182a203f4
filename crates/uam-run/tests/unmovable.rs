//! Structures that cannot be moved (issue 11): the overweight cart and the locked door are held
//! safely at their shipped seeds: `completed`, never moved, tilt under the paper's 50 deg, the pad
//! within 0.3 m of the push target after first contact, and the hold force reported. Over seeds:
//! `scripts/seeds.sh` (docs/SEEDS.md). And the physics says they are unmovable: the break-away force
//! exceeds the vehicle's horizontal authority at the tilt limit.

use std::path::Path;
use uam_run::Scenario;
use uam_run::runner::{prepare, run_setup};
use uam_sim::structures::StructureParams;

fn scenario(id: &str) -> Scenario {
    Scenario::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{id}.toml")),
    )
    .unwrap()
}

#[test]
fn unmovable_structures_are_beyond_the_push_and_held_safely() {
    for id in ["cart-overweight", "door-locked"] {
        let setup = prepare(&scenario(id)).unwrap();
        // Horizontal authority at the 40 deg tilt limit: m_c g tan(40 deg).
        let m_c = setup.robot.total_mass_kg();
        let authority_n = m_c * 9.81 * 40f64.to_radians().tan();
        let breakaway_n = match &setup.structure {
            StructureParams::Cart(c) => c.mu_static * c.mass_kg * 9.81,
            StructureParams::Door(d) => {
                d.hinge_friction_n_m * d.hinge_breakaway_ratio / d.lever_arm_m
            }
            StructureParams::Wall(_) => f64::INFINITY,
        };
        assert!(breakaway_n > 2.0 * authority_n, "{id}: {breakaway_n} N vs {authority_n} N");
        let r = run_setup(&setup, &mut |_| {});
        let s = &r.summary;
        assert!(r.outcome.is_completed(), "{id}: {}", s.outcome);
        assert!(!s.structure_moved, "{id}");
        assert!(s.max_tilt_deg < 50.0, "{id}: {}", s.max_tilt_deg);
        assert!(s.max_pad_distance_m.is_some_and(|d| d < 0.3), "{id}: {:?}", s.max_pad_distance_m);
        let f = s.hold_force_n.expect("a held structure reports its hold force");
        assert!(f > 5.0 && f < authority_n * 1.2, "{id}: hold force {f} N");
    }
}
