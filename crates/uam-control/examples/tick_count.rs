//! Instruction count of the controller's ticks under callgrind (docs/PERFORMANCE.md):
//! `valgrind --tool=callgrind target/release/examples/tick_count VARIANT CASE N` runs 1000
//! warm-up ticks and then N position ticks, each followed by the 2.5 attitude ticks of a period
//! (the 100 Hz position loop over the 250 Hz attitude loop: 2, 3, 2, 3, ...); the difference between
//! two N gives the instructions per position period. VARIANT: dob, dob-paper, pd, ...; CASE: hover
//! or blocked (as `benches/controller_tick.rs`).
use std::hint::black_box;
use uam_control::{
    AttitudeMeasurement, Controller, ControllerConfig, ControllerParams, PositionMeasurement,
    SurfaceMeasurement, Variant, VehicleNominal,
};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let variant: Variant = a[1].parse().expect("a controller variant");
    let blocked = a[2] == "blocked";
    let n: u64 = a[3].parse().expect("a tick count");
    let params =
        ControllerParams::new(ControllerConfig::default(), VehicleNominal::s500(), variant)
            .unwrap();
    let mut c = Controller::new(params);
    let e = if blocked { [0.01, 0.2, 0.0] } else { [0.0; 3] };
    let pm = PositionMeasurement {
        t_s: 0.0,
        p_WC: [0.0, 0.0, 1.0],
        p_WE: [0.45, 0.0, 0.95],
        euler_rad: e,
        surface: blocked.then_some(SurfaceMeasurement { p_WS: [0.46, 0.0, 0.95], yaw_s_rad: 0.0 }),
    };
    let am =
        AttitudeMeasurement { euler_rad: e, omega_B_rad_s: [0.0; 3], joint_rad: [-e[0], -e[1]] };
    let mut sum = 0.0;
    for k in 0..1000 + n {
        sum += c.position_tick(black_box(&pm)).thrust_n;
        for _ in 0..2 + (k % 2) {
            sum += c.attitude_tick(black_box(&am)).rotor_thrust_n[0];
        }
    }
    println!("{sum}");
}
