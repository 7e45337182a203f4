//! The flight stack without I/O: what `uam sitl` and `uam fly` run between their sockets and
//! clocks, testable in-process and in simulated time.
//!
//! - [`emulator`]: the PX4-like vehicle of `uam sitl --mavlink` (modes, offboard rules,
//!   parameters, commands, position and attitude control) on the stepping core
//!   ([`uam_run::sim::Sim`]): it sees the sensors' samples and the estimate, never the truth;
//! - [`companion`]: `uam fly`'s state machine (take-off, the paper's position loop on odometry,
//!   back-off, landing, failsafes) on a clock its caller gives;
//! - [`lockstep`]: PX4 SITL's lockstep with `uam sitl --px4` (time-matched answers, surplus and
//!   late frames dropped, a timeout on lost ones);
//! - [`hil`]: `uam sitl --px4`'s side of PX4 SITL's simulator interface on the stepping core
//!   (PX4's sensors and the HIL messages built and read, the output mapping, the lockstep);
//! - [`rehearsal`]: an in-process rehearsal of a scenario through the emulator (the emulator and a
//!   companion exchanging MAVLink messages in memory, in simulated time).

pub mod companion;
pub mod emulator;
pub mod hil;
pub mod lockstep;
pub mod rehearsal;
