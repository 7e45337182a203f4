//! MAVLink 2 link between the project and PX4: pure frame conversions ([`frames`]: world ENU /
//! body FLU <-> local NED / body FRD, thrust newtons <-> normalized, time stamps), PX4's mode
//! encoding ([`px4`]), and the I/O ([`link`]: a decoder that drops and counts malformed frames,
//! signing with a 32-byte key, UDP and TCP). Used by `uam fly` (the companion computer) and
//! `uam sitl` (a PX4 emulator); docs/FLYING.md describes flying a real vehicle.

pub mod frames;
pub mod link;
pub mod px4;

/// The `mavlink` crate (0.21, common dialect), re-exported so users build messages with the same
/// version.
pub use mavlink;
pub use mavlink::dialects::common::MavMessage;
