//! A counting global allocator shows zero allocations in a position-loop tick and an attitude-loop
//! tick, for every variant, hovering, approaching and pushing.

#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only forwards to System.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    SurfaceMeasurement, Variant, VehicleNominal,
};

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
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counted() {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ticks_never_allocate() {
    COUNTED.with(|c| c.set(true));
    for variant in Variant::ALL {
        let params =
            ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), variant)
                .unwrap();
        let mut c = Controller::new(params);
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut work = 0.0;
        for k in 0..500 {
            let x = 0.001 * k as f64;
            let surface =
                (k > 50).then_some(SurfaceMeasurement { p_WS: [1.0, 0.0, 1.0], yaw_s_rad: 0.0 });
            let po = c.position_tick(&PositionMeasurement {
                t_s: 0.01 * k as f64,
                p_WC: [x, 0.0, 1.0],
                p_WE: [x + 0.45 + if k > 200 { 0.1 } else { 0.0 }, 0.0, 0.95],
                euler_rad: [0.01, 0.02, 0.0],
                surface,
            });
            let ao = c.attitude_tick(&AttitudeMeasurement {
                euler_rad: [0.01, 0.02, 0.0],
                omega_B_rad_s: [0.1, -0.1, 0.0],
                joint_rad: [0.0, 0.0],
            });
            work += po.thrust_n + ao.rotor_thrust_n[0];
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(work.is_finite());
        assert_eq!(after - before, 0, "{variant}: {} allocations", after - before);
    }
    // The counter works: a Vec allocates.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > before && v.len() == 16);
}
