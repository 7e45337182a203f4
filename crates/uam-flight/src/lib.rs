//! The flight stack without I/O: what `uam sitl` and `uam fly` run between their sockets and
//! clocks, testable in-process and in simulated time.
//!
//! - [`emulator`]: the PX4-like vehicle of `uam sitl --mavlink` (modes, offboard rules,
//!   parameters, commands, position and attitude control) on the stepping core
//!   ([`uam_run::sim::Sim`]): it sees the sensors' samples and the estimate, never the truth;
//! - [`companion`]: `uam fly`'s state machine (take-off, the paper's position loop on odometry,
//!   back-off, landing, failsafes) on a clock its caller gives;
//! - [`rehearsal`]: an in-process rehearsal of a scenario through the emulator (the emulator and a
//!   companion exchanging MAVLink messages in memory, in simulated time).

pub mod companion;
pub mod emulator;
pub mod rehearsal;
