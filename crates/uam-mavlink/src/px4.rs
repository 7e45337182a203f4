//! PX4's conventions on MAVLink (PX4-Autopilot `src/modules/commander/px4_custom_mode.h`,
//! `mavlink_receiver.cpp`; docs/FLYING.md): the custom mode in HEARTBEAT is
//! `main_mode << 16 | sub_mode << 24`; MAV_CMD_DO_SET_MODE carries the main mode in param2 and the
//! sub mode in param3.

/// PX4 main mode: position control.
pub const MAIN_POSCTL: u8 = 3;
/// PX4 main mode: auto (with a sub mode).
pub const MAIN_AUTO: u8 = 4;
/// PX4 main mode: offboard.
pub const MAIN_OFFBOARD: u8 = 6;
/// Auto sub mode: take-off.
pub const SUB_TAKEOFF: u8 = 2;
/// Auto sub mode: loiter (hold).
pub const SUB_LOITER: u8 = 3;
/// Auto sub mode: land.
pub const SUB_LAND: u8 = 6;

/// The flight modes the emulator and `uam fly` use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightMode {
    /// Auto loiter (PX4's "Hold").
    Hold,
    /// Offboard.
    Offboard,
    /// Auto take-off.
    Takeoff,
    /// Auto land.
    Land,
    /// Position control (a manual mode; the emulator reports it but holds position).
    Position,
}

impl FlightMode {
    /// `(main, sub)` mode numbers.
    pub fn main_sub(self) -> (u8, u8) {
        match self {
            Self::Hold => (MAIN_AUTO, SUB_LOITER),
            Self::Offboard => (MAIN_OFFBOARD, 0),
            Self::Takeoff => (MAIN_AUTO, SUB_TAKEOFF),
            Self::Land => (MAIN_AUTO, SUB_LAND),
            Self::Position => (MAIN_POSCTL, 0),
        }
    }
    /// HEARTBEAT custom mode.
    pub fn custom_mode(self) -> u32 {
        let (m, s) = self.main_sub();
        (u32::from(m) << 16) | (u32::from(s) << 24)
    }
    /// From HEARTBEAT's custom mode (`None` for modes not listed here).
    pub fn from_custom_mode(c: u32) -> Option<Self> {
        Self::from_main_sub(((c >> 16) & 0xff) as u8, ((c >> 24) & 0xff) as u8)
    }
    /// From main and sub mode numbers (`None` for modes not listed here).
    pub fn from_main_sub(main: u8, sub: u8) -> Option<Self> {
        match (main, sub) {
            (MAIN_OFFBOARD, _) => Some(Self::Offboard),
            (MAIN_AUTO, SUB_LOITER) => Some(Self::Hold),
            (MAIN_AUTO, SUB_TAKEOFF) => Some(Self::Takeoff),
            (MAIN_AUTO, SUB_LAND) => Some(Self::Land),
            (MAIN_POSCTL, _) => Some(Self::Position),
            _ => None,
        }
    }
    /// Lower-case name for logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Offboard => "offboard",
            Self::Takeoff => "takeoff",
            Self::Land => "land",
            Self::Position => "position",
        }
    }
}

/// Component id of the motion-capture bridge's structure stream (MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY).
pub const MOCAP_COMPONENT_ID: u8 = 197;
/// Force-arm/disarm magic number of MAV_CMD_COMPONENT_ARM_DISARM's param2.
pub const FORCE_ARM_MAGIC: f32 = 21196.0;

/// Arm actuator scale of the project's airframe: MAV_CMD_DO_SET_ACTUATOR value 1 (and a servo
/// output of 1) is this joint angle \[rad\] (docs/FLYING.md).
pub const ACTUATOR_RANGE_RAD: f64 = core::f64::consts::FRAC_PI_2;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn custom_modes_match_px4() {
        // PX4: OFFBOARD 6 << 16; AUTO.LOITER 4 << 16 | 3 << 24; AUTO.LAND 4 << 16 | 6 << 24.
        assert_eq!(FlightMode::Offboard.custom_mode(), 393_216);
        assert_eq!(FlightMode::Hold.custom_mode(), 50_593_792);
        assert_eq!(FlightMode::Land.custom_mode(), 100_925_440);
        assert_eq!(FlightMode::Takeoff.custom_mode(), 33_816_576);
        for m in [
            FlightMode::Hold,
            FlightMode::Offboard,
            FlightMode::Takeoff,
            FlightMode::Land,
            FlightMode::Position,
        ] {
            assert_eq!(FlightMode::from_custom_mode(m.custom_mode()), Some(m));
        }
        assert_eq!(FlightMode::from_custom_mode(7 << 16), None);
    }
}
