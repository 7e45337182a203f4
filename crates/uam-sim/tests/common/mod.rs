//! Helpers shared by the structure tests.

use uam_sim::structures::StructureParams;

/// The push at which a structure at rest starts to move, found from its dynamics (the
/// acceleration it shows under a push along the face's inward normal at its push target), by
/// bisection to 1e-9 N: the physics' break-away, not its formula.
pub fn breakaway_by_push(p: &StructureParams) -> f64 {
    let s = p.initial_state();
    let face = p.face(&s);
    let at = p.push_target_W(&s);
    let moves = |f: f64| p.derivative(&s, &(-face.normal_W * f), &at).dv.iter().any(|a| *a != 0.0);
    let (mut lo, mut hi) = (0.0, 200.0);
    assert!(!moves(lo) && moves(hi));
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if moves(mid) { hi = mid } else { lo = mid }
    }
    hi
}
