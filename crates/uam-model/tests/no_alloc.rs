//! The per-call path (kinematics, CRBA, RNEA, forward dynamics with external forces) allocates
//! nothing: a counting global allocator sees zero allocations over many calls. Only the test's own
//! thread is counted (the test harness's threads may allocate at any time, e.g. when a loaded
//! machine schedules them late).
// A `GlobalAlloc` implementation needs `unsafe`; it only forwards to the system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use uam_model::*;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether allocations on this thread are counted (const-initialized, no destructor).
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn dynamics_calls_do_not_allocate() {
    let robot =
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .unwrap();
    let mut data = Data::new();
    let mut q = ConfigVector::zeros();
    q[6] = 1.0;
    q[7] = 0.3;
    let mut v = VelocityVector::zeros();
    v[3] = 0.5;
    v[6] = 1.0;
    let mut tau = VelocityVector::zeros();
    tau[2] = 25.0;
    let ext =
        [ExternalForce::at_point(2, Vector3::new(0.4, 0.0, -0.1), Vector3::new(-3.0, 0.0, 0.0))];
    COUNTED.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for k in 0..1000 {
        q[8] = k as f64 * 1e-3;
        let a = forward_dynamics(&robot, &mut data, &q, &v, &tau, &ext).unwrap();
        acc += a[0];
        acc += mass_matrix(&robot, &mut data, &q)[(0, 0)];
        acc += bias(&robot, &mut data, &q, &v)[2];
        update_kinematics(&robot, &mut data, &q, &v);
        acc += end_effector_state(&robot, &data).p_WE.x
            + end_effector_jacobian_W(&robot, &data)[(0, 0)];
        acc += com_position_W(&robot, &data).z + kinetic_energy_J(&robot, &data);
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    // The counter does see allocations.
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after && probe.len() == 16);
    COUNTED.with(|c| c.set(false));
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "{} allocations in the per-call path", after - before);
}
