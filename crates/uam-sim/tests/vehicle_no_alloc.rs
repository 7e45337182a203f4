//! The vehicle plant's derivative and an RK4 step allocate nothing (counting global allocator).
// A `GlobalAlloc` implementation needs `unsafe`; it only forwards to the system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use uam_model::{ExternalForce, RobotParams};
use uam_sim::integrator::rk4_step;
use uam_sim::vehicle::VehiclePlant;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether allocations on this thread are counted: only the test's own thread is, since the
    /// test harness's threads may allocate at any time (seen on a loaded machine).
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn counted() -> bool {
    COUNTED.try_with(Cell::get).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counted() {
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
fn plant_step_does_not_allocate() {
    COUNTED.with(|c| c.set(true));
    let robot =
        RobotParams::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/s500-2dof.toml"))
            .unwrap();
    let mut plant = VehiclePlant::new(robot);
    let (mut s, mut u) = plant.hover(Vector3::new(0.0, 0.0, 1.0), 0.2, &[0.1, 0.3]).unwrap();
    u.rotor_thrust_cmd_n[0] += 0.5;
    u.joint_pos_ref_rad[1] = 0.6;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..1000 {
        s = rk4_step(&s, 1e-3, |x| {
            let pad = plant.end_effector(x).p_WE;
            let ext = [ExternalForce::at_point(2, pad, Vector3::new(-2.0, 0.0, 0.0))];
            plant.derivative(x, &u, &ext).unwrap()
        });
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    // The counter does see allocations.
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after && probe.len() == 16);
    assert!(s.is_finite());
    assert_eq!(after - before, 0, "{} allocations in 1000 plant steps", after - before);
}
