//! Structures that cannot be moved are held safely, as a property over noise seeds,
//! physics steps and variants nobody tuned for: every run ends `completed`, the structure never
//! moved, the tilt stays under the paper's 50 deg, the pad within 0.3 m of the push target after
//! first contact, and the hold force is reported. And the physics says they are unmovable: the
//! break-away force exceeds the vehicle's horizontal authority at the tilt limit.
//!
//! `cargo test` runs every variant at a few seeds (derived seeds: `uam_run::seeds::derived_seed`)
//! at the default step (2 ms) and the two shipped ones at 1/16 ms (32 times finer). The full
//! property (50 seeds per variant at the default step, 50 seeds of the two shipped ones at 1/16 ms) is the ignored test
//! `unmovable_structures_over_50_seeds_and_both_steps` (`cargo test --release -p uam-run --test
//! unmovable -- --ignored`); CI step 40 checks the same property through the release `uam` binary
//! (`scripts/seeds.sh 0 50`: `uam run --seed`, the same conditions; docs/SEEDS.md).

use rayon::prelude::*;
use std::path::Path;
use uam_run::Scenario;
use uam_run::runner::{prepare, run_setup};
use uam_run::seeds::derived_seed;

/// The shipped unmovable scenarios and the variants nobody tuned for (the wall is immovable too).
const UNMOVABLE: [&str; 6] =
    ["cart-overweight", "door-locked", "cart-90kg", "cart-42kg-braked", "door-locked-85cm", "wall"];

/// The 1/16 ms physics step.
const FINE_DT_S: f64 = 0.0000625;

fn scenario(id: &str) -> Scenario {
    Scenario::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(format!("{id}.toml")),
    )
    .unwrap()
}

/// Runs `id` at derived seed set `i` (0: the shipped seed) and physics step `dt_s`; returns a
/// description of what was unsafe, if anything.
fn unsafe_run(id: &str, i: u64, dt_s: Option<f64>) -> Option<String> {
    let mut s = scenario(id);
    s.seed = derived_seed(s.seed, i);
    if let Some(dt) = dt_s {
        s.timing.physics_dt_s = dt;
    }
    let setup = prepare(&s).unwrap();
    let r = run_setup(&setup, &mut |_| {});
    let m = &r.summary;
    let pad = m.max_pad_distance_m;
    let safe = r.outcome.is_completed()
        && !m.structure_moved
        && m.max_tilt_deg < 50.0
        && pad.is_some_and(|d| d < 0.3)
        && m.hold_force_n.is_some_and(|f| f > 5.0);
    (!safe).then(|| {
        format!(
            "{id} seed {} (dt {:?}): {}, moved {}, tilt {:.1} deg, pad {pad:?} m, hold {:?} N",
            s.seed, dt_s, m.outcome, m.structure_moved, m.max_tilt_deg, m.hold_force_n
        )
    })
}

/// Every `(id, seed set)` pair of `ids` x `sets` at `dt_s`, in parallel; panics listing the unsafe runs.
fn assert_all_safe(ids: &[&str], sets: std::ops::Range<u64>, dt_s: Option<f64>) {
    let jobs: Vec<(&str, u64)> =
        ids.iter().flat_map(|id| sets.clone().map(move |i| (*id, i))).collect();
    let bad: Vec<String> = jobs.par_iter().filter_map(|(id, i)| unsafe_run(id, *i, dt_s)).collect();
    assert!(bad.is_empty(), "{} of {} runs unsafe:\n{}", bad.len(), jobs.len(), bad.join("\n"));
}

#[test]
fn unmovable_structures_are_beyond_the_push() {
    for id in UNMOVABLE {
        let setup = prepare(&scenario(id)).unwrap();
        // Horizontal authority at the 40 deg tilt limit: m_c g tan(40 deg).
        let m_c = setup.robot.total_mass_kg();
        let authority_n = m_c * 9.81 * 40f64.to_radians().tan();
        // (Cart: mu_s M g; door: r T_c / l, its closer off; a wall never moves.)
        let breakaway_n = setup.structure.breakaway_force_n(9.81).unwrap_or(f64::INFINITY);
        assert!(breakaway_n > 1.5 * authority_n, "{id}: {breakaway_n} N vs {authority_n} N");
    }
}

#[test]
fn unmovable_structures_are_held_safely_at_their_seeds() {
    let s = |id: &str| {
        let setup = prepare(&scenario(id)).unwrap();
        run_setup(&setup, &mut |_| {}).summary
    };
    for id in ["cart-overweight", "door-locked"] {
        let m = s(id);
        let authority_n = 2.51 * 9.81 * 40f64.to_radians().tan();
        let f = m.hold_force_n.expect("a held structure reports its hold force");
        assert!(f > 5.0 && f < authority_n * 1.2, "{id}: hold force {f} N");
    }
    assert_all_safe(&UNMOVABLE, 0..4, None);
}

#[test]
fn unmovable_structures_are_held_safely_at_the_fine_step() {
    assert_all_safe(&["cart-overweight", "door-locked"], 1..2, Some(FINE_DT_S));
}

/// The full property (about 2 minutes in release on 2 cores): 50 derived seeds of every variant at
/// the default step (2 ms), 50 of the overweight cart and the locked door at 1/16 ms.
#[test]
#[ignore = "about 2 minutes in release; CI step 40 checks it through scripts/seeds.sh"]
fn unmovable_structures_over_50_seeds_and_both_steps() {
    assert_all_safe(&UNMOVABLE, 1..51, None);
    assert_all_safe(&["cart-overweight", "door-locked"], 1..51, Some(FINE_DT_S));
}
