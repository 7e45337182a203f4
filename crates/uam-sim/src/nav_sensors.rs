//! Navigation sensors a flight controller such as PX4 needs (docs/PX4_SITL.md): accelerometer,
//! gyroscope, magnetometer, barometer and GPS, each with named parameters and seeded noise.
//!
//! Frames: the simulator's world W is ENU with its origin at the home position (a local tangent
//! plane), the body B is FLU. The models output what PX4's simulator interface carries, in PX4's
//! frames: IMU and magnetometer in the body's FRD axes, GPS velocity in NED. The conversions are the
//! fixed axis flips `FRD = (x, -y, -z)_FLU` and `NED = (y, x, -z)_ENU`.
//!
//! - Accelerometer: specific force `f_B = R_WB^T (a_W - g_W)` with `g_W = (0, 0, -g)`, so at rest
//!   it reads `(0, 0, +g)` FLU = `(0, 0, -g)` FRD; plus a constant bias and white noise per sample.
//! - Gyroscope: body rate plus bias and white noise.
//! - Magnetometer: a constant Earth field (NED, gauss) at the home, rotated into the body, plus
//!   bias and noise.
//! - Barometer: the International Standard Atmosphere (troposphere, ISO 2533):
//!   `p = p0 (1 - L h / T0)^(g0 M / (R L))`, `T = T0 - L h`, at the altitude above mean sea level
//!   `h = home_alt + z_W`; white noise on the pressure; `pressure_alt` is the ISA altitude of the
//!   measured pressure (what PX4 would compute from it).
//! - GPS: position on a sphere of radius 6 371 000 m by the azimuthal equidistant projection about
//!   the home (the projection PX4's `MapProjection` uses, so PX4's local frame and W coincide up to
//!   the axis flips), white noise on position and velocity, fix type, satellites and the reported
//!   accuracies `eph`/`epv` as parameters.
//!
//! Every model draws from its own [`NoiseRng`] stream (`STREAM_NAV_*`), so runs are reproducible
//! and one sensor's rate never changes another's noise.

// Frame-annotated names (`p_W`, `R_WB`, `w_B`) are the house style (docs/MODEL.md, "Conventions").
#![allow(non_snake_case)]

use crate::error::{ParamError, check_range};
use crate::noise::NoiseRng;
use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;

/// Fields renamed to the one spelling of units (`_m_s`, `_m_s2`, docs/CHANGELOG.md), as
/// `(old, new)`: the old name is still read (a serde alias).
pub const RENAMED_FIELDS: [(&str, &str); 3] = [
    ("noise_mps2", "noise_m_s2"),
    ("bias_frd_mps2", "bias_frd_m_s2"),
    ("velocity_noise_mps", "velocity_noise_m_s"),
];

/// Noise stream of the accelerometer.
pub const STREAM_NAV_ACCEL: u64 = 48;
/// Noise stream of the PX4-side gyroscope (the controller's gyro of [`crate::sensors`] keeps its own).
pub const STREAM_NAV_GYRO: u64 = 49;
/// Noise stream of the magnetometer.
pub const STREAM_NAV_MAG: u64 = 50;
/// Noise stream of the barometer.
pub const STREAM_NAV_BARO: u64 = 51;
/// Noise stream of the GPS.
pub const STREAM_NAV_GPS: u64 = 52;

/// Standard gravity [m/s^2] (the accelerometer's and the ISA's `g0`).
pub const G0_M_S2: f64 = 9.80665;
/// Radius of the spherical Earth of the GPS projection \[m\] (PX4's `CONSTANTS_RADIUS_OF_EARTH`).
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;
/// ISA sea-level pressure \[Pa\].
pub const ISA_P0_PA: f64 = 101_325.0;
/// ISA sea-level temperature \[K\].
pub const ISA_T0_K: f64 = 288.15;
/// ISA troposphere lapse rate \[K/m\].
pub const ISA_LAPSE_K_PER_M: f64 = 0.0065;
/// `g0 M / (R L)` of the ISA troposphere (M = 0.0289644 kg/mol, R = 8.3144598 J/(mol K)).
pub const ISA_EXPONENT: f64 = G0_M_S2 * 0.028_964_4 / (8.314_459_8 * ISA_LAPSE_K_PER_M);

/// `FRD = (x, -y, -z)` of an FLU vector (and back: the map is its own inverse).
#[inline]
fn flu_to_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// `NED = (y, x, -z)` of an ENU vector.
#[inline]
fn enu_to_ned(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.x, -v.z)
}

/// `ENU = (y, x, -z)` of an NED vector.
#[inline]
fn ned_to_enu(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.x, -v.z)
}

/// ISA pressure \[Pa\] at an altitude above mean sea level \[m\] (troposphere, below 11 km).
pub fn isa_pressure_pa(alt_msl_m: f64) -> f64 {
    ISA_P0_PA * (1.0 - ISA_LAPSE_K_PER_M * alt_msl_m / ISA_T0_K).powf(ISA_EXPONENT)
}

/// ISA temperature \[K\] at an altitude above mean sea level \[m\] (troposphere).
pub fn isa_temperature_k(alt_msl_m: f64) -> f64 {
    ISA_T0_K - ISA_LAPSE_K_PER_M * alt_msl_m
}

/// ISA altitude \[m\] of a pressure \[Pa\] (the inverse of [`isa_pressure_pa`]).
pub fn isa_altitude_m(pressure_pa: f64) -> f64 {
    ISA_T0_K / ISA_LAPSE_K_PER_M * (1.0 - (pressure_pa / ISA_P0_PA).powf(1.0 / ISA_EXPONENT))
}

/// The home: origin of W on the Earth (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HomeParams {
    /// Latitude \[deg\] (in files degrees; accepted -89 to 89).
    pub latitude_deg: f64,
    /// Longitude \[deg\] (accepted -180 to 180).
    pub longitude_deg: f64,
    /// Altitude of W's origin (the floor) above mean sea level \[m\] (accepted -400 to 8000).
    pub altitude_m: f64,
}

impl Default for HomeParams {
    /// PX4's default SITL home (Zurich: `PX4_HOME_LAT/LON/ALT`).
    fn default() -> Self {
        Self { latitude_deg: 47.397742, longitude_deg: 8.545594, altitude_m: 488.0 }
    }
}

/// A local tangent plane about a home: the azimuthal equidistant projection on a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTangentPlane {
    lat0_rad: f64,
    lon0_rad: f64,
    sin_lat0: f64,
    cos_lat0: f64,
    alt0_m: f64,
}

impl LocalTangentPlane {
    /// The plane about `home`.
    pub fn new(home: &HomeParams) -> Self {
        let lat0_rad = home.latitude_deg.to_radians();
        Self {
            lat0_rad,
            lon0_rad: home.longitude_deg.to_radians(),
            sin_lat0: lat0_rad.sin(),
            cos_lat0: lat0_rad.cos(),
            alt0_m: home.altitude_m,
        }
    }

    /// Latitude, longitude \[deg\] and altitude above mean sea level \[m\] of a point of W \[m, ENU\].
    pub fn to_geodetic(&self, p_W: &Vector3<f64>) -> (f64, f64, f64) {
        let x_rad = p_W.y / EARTH_RADIUS_M; // north
        let y_rad = p_W.x / EARTH_RADIUS_M; // east
        let c = (x_rad * x_rad + y_rad * y_rad).sqrt();
        let alt = self.alt0_m + p_W.z;
        if c == 0.0 {
            return (self.lat0_rad.to_degrees(), self.lon0_rad.to_degrees(), alt);
        }
        let (sin_c, cos_c) = c.sin_cos();
        let lat = (cos_c * self.sin_lat0 + x_rad * sin_c * self.cos_lat0 / c).asin();
        let lon = self.lon0_rad
            + (y_rad * sin_c).atan2(c * self.cos_lat0 * cos_c - x_rad * self.sin_lat0 * sin_c);
        (lat.to_degrees(), lon.to_degrees(), alt)
    }

    /// The point of W \[m, ENU\] at a latitude, longitude \[deg\] and altitude \[m\].
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vector3<f64> {
        let lat = lat_deg.to_radians();
        let (sin_lat, cos_lat) = lat.sin_cos();
        let d_lon = lon_deg.to_radians() - self.lon0_rad;
        let cos_d_lon = d_lon.cos();
        let arg = (self.sin_lat0 * sin_lat + self.cos_lat0 * cos_lat * cos_d_lon).clamp(-1.0, 1.0);
        let c = arg.acos();
        let k = if c.abs() > 0.0 { c / c.sin() } else { 1.0 };
        let north = k * (self.cos_lat0 * sin_lat - self.sin_lat0 * cos_lat * cos_d_lon);
        let east = k * cos_lat * d_lon.sin();
        Vector3::new(east * EARTH_RADIUS_M, north * EARTH_RADIUS_M, alt_m - self.alt0_m)
    }
}

/// Accelerometer parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AccelParams {
    /// White noise per sample on each axis [m/s^2] (accepted 0-5).
    #[serde(alias = "noise_mps2")]
    pub noise_m_s2: f64,
    /// Constant bias, body FRD [m/s^2] (accepted -2 to 2 each).
    #[serde(alias = "bias_frd_mps2")]
    pub bias_frd_m_s2: [f64; 3],
}

impl Default for AccelParams {
    /// A MEMS IMU's noise at 250 Hz (about 0.02 m/s^2) and a residual bias of a few mg.
    fn default() -> Self {
        Self { noise_m_s2: 0.02, bias_frd_m_s2: [0.02, -0.015, 0.01] }
    }
}

/// PX4-side gyroscope parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavGyroParams {
    /// White noise per sample on each axis [rad/s] (accepted 0-1).
    pub noise_rad_s: f64,
    /// Constant bias, body FRD [rad/s] (accepted -0.2 to 0.2 each).
    pub bias_frd_rad_s: [f64; 3],
}

impl Default for NavGyroParams {
    /// The controller gyro's calibration of [`crate::sensors`] (0.003 rad/s, about 0.06 deg/s bias).
    fn default() -> Self {
        Self { noise_rad_s: 0.003, bias_frd_rad_s: [0.001, 0.001, -0.0005] }
    }
}

/// Magnetometer parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MagParams {
    /// Earth field at the home, NED \[gauss\] (norm accepted 0.1-1).
    pub field_ned_gauss: [f64; 3],
    /// White noise per sample on each axis \[gauss\] (accepted 0-0.1).
    pub noise_gauss: f64,
    /// Constant (hard-iron) bias, body FRD \[gauss\] (accepted -0.5 to 0.5 each).
    pub bias_frd_gauss: [f64; 3],
    /// Sample rate \[Hz\] (accepted 1-1000).
    pub rate_hz: f64,
}

impl Default for MagParams {
    /// About the World Magnetic Model's field at PX4's default home (Zurich, 2025: declination
    /// +3.1 deg, inclination 63.7 deg, 0.481 gauss), so PX4's field-strength and inclination checks
    /// pass; set it for another home.
    fn default() -> Self {
        Self {
            field_ned_gauss: [0.2128, 0.0115, 0.4312],
            noise_gauss: 0.002,
            bias_frd_gauss: [0.0, 0.0, 0.0],
            rate_hz: 100.0,
        }
    }
}

/// Barometer parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaroParams {
    /// White noise per sample on the pressure \[Pa\] (accepted 0-100; 1 Pa is about 8 cm).
    pub noise_pa: f64,
    /// Constant pressure bias \[Pa\] (accepted -500 to 500).
    pub bias_pa: f64,
    /// Sample rate \[Hz\] (accepted 1-1000).
    pub rate_hz: f64,
}

impl Default for BaroParams {
    /// An MS5611-class sensor (about 1 Pa RMS at its highest oversampling), 50 Hz.
    fn default() -> Self {
        Self { noise_pa: 1.0, bias_pa: 0.0, rate_hz: 50.0 }
    }
}

/// GPS parameters (read-only, validated).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpsParams {
    /// Fix rate \[Hz\] (accepted 1-50; PX4's simulators send 10).
    pub rate_hz: f64,
    /// White noise on the horizontal position, per axis \[m\] (accepted 0-20).
    pub horizontal_noise_m: f64,
    /// White noise on the altitude \[m\] (accepted 0-20).
    pub vertical_noise_m: f64,
    /// White noise on each velocity component [m/s] (accepted 0-5).
    #[serde(alias = "velocity_noise_mps")]
    pub velocity_noise_m_s: f64,
    /// Reported horizontal accuracy `eph` \[m\] (accepted 0.01-100).
    pub eph_m: f64,
    /// Reported vertical accuracy `epv` \[m\] (accepted 0.01-100).
    pub epv_m: f64,
    /// Fix type as MAVLink's GPS_FIX_TYPE (0 none ... 3 3D fix, 4 DGPS, 5 RTK float, 6 RTK fixed;
    /// accepted 0-6).
    pub fix_type: u8,
    /// Satellites visible (accepted 0-60).
    pub satellites: u8,
}

impl Default for GpsParams {
    /// A u-blox M8-class receiver: 3D fix, 10 satellites, eph 0.3 m / epv 0.4 m as Gazebo's defaults.
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            horizontal_noise_m: 0.01,
            vertical_noise_m: 0.015,
            velocity_noise_m_s: 0.01,
            eph_m: 0.3,
            epv_m: 0.4,
            fix_type: 3,
            satellites: 10,
        }
    }
}

/// All navigation-sensor parameters (a `[px4.sensors]`-style table; every sub-table optional).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NavSensorParams {
    /// The home (W's origin on the Earth).
    pub home: HomeParams,
    /// Accelerometer.
    pub accel: AccelParams,
    /// Gyroscope.
    pub gyro: NavGyroParams,
    /// Magnetometer.
    pub mag: MagParams,
    /// Barometer.
    pub baro: BaroParams,
    /// GPS.
    pub gps: GpsParams,
}

fn check3(
    names: [&'static str; 3],
    v: &[f64; 3],
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), ParamError> {
    for (n, x) in names.iter().zip(v) {
        check_range(n, *x, lo, hi, allowed)?;
    }
    Ok(())
}

impl NavSensorParams {
    /// Check every field; the error names the field (`home.latitude_deg`, ...) and the range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let h = &self.home;
        check_range("home.latitude_deg", h.latitude_deg, -89.0, 89.0, "finite, in [-89, 89] deg")?;
        check_range(
            "home.longitude_deg",
            h.longitude_deg,
            -180.0,
            180.0,
            "finite, in [-180, 180] deg",
        )?;
        check_range("home.altitude_m", h.altitude_m, -400.0, 8000.0, "finite, in [-400, 8000] m")?;
        let a = &self.accel;
        check_range("accel.noise_m_s2", a.noise_m_s2, 0.0, 5.0, "finite, in [0, 5] m/s^2")?;
        check3(
            ["accel.bias_frd_m_s2[0]", "accel.bias_frd_m_s2[1]", "accel.bias_frd_m_s2[2]"],
            &a.bias_frd_m_s2,
            -2.0,
            2.0,
            "finite, in [-2, 2] m/s^2",
        )?;
        let g = &self.gyro;
        check_range("gyro.noise_rad_s", g.noise_rad_s, 0.0, 1.0, "finite, in [0, 1] rad/s")?;
        check3(
            ["gyro.bias_frd_rad_s[0]", "gyro.bias_frd_rad_s[1]", "gyro.bias_frd_rad_s[2]"],
            &g.bias_frd_rad_s,
            -0.2,
            0.2,
            "finite, in [-0.2, 0.2] rad/s",
        )?;
        let m = &self.mag;
        let b = Vector3::from(m.field_ned_gauss).norm();
        if !(b.is_finite() && (0.1..=1.0).contains(&b)) {
            return Err(ParamError {
                field: "mag.field_ned_gauss".into(),
                value: b,
                allowed: "a finite field of norm in [0.1, 1] gauss",
            });
        }
        check_range("mag.noise_gauss", m.noise_gauss, 0.0, 0.1, "finite, in [0, 0.1] gauss")?;
        check3(
            ["mag.bias_frd_gauss[0]", "mag.bias_frd_gauss[1]", "mag.bias_frd_gauss[2]"],
            &m.bias_frd_gauss,
            -0.5,
            0.5,
            "finite, in [-0.5, 0.5] gauss",
        )?;
        check_range("mag.rate_hz", m.rate_hz, 1.0, 1000.0, "finite, in [1, 1000] Hz")?;
        let p = &self.baro;
        check_range("baro.noise_pa", p.noise_pa, 0.0, 100.0, "finite, in [0, 100] Pa")?;
        check_range("baro.bias_pa", p.bias_pa, -500.0, 500.0, "finite, in [-500, 500] Pa")?;
        check_range("baro.rate_hz", p.rate_hz, 1.0, 1000.0, "finite, in [1, 1000] Hz")?;
        let s = &self.gps;
        check_range("gps.rate_hz", s.rate_hz, 1.0, 50.0, "finite, in [1, 50] Hz")?;
        check_range("gps.horizontal_noise_m", s.horizontal_noise_m, 0.0, 20.0, "in [0, 20] m")?;
        check_range("gps.vertical_noise_m", s.vertical_noise_m, 0.0, 20.0, "in [0, 20] m")?;
        check_range("gps.velocity_noise_m_s", s.velocity_noise_m_s, 0.0, 5.0, "in [0, 5] m/s")?;
        check_range("gps.eph_m", s.eph_m, 0.01, 100.0, "finite, in [0.01, 100] m")?;
        check_range("gps.epv_m", s.epv_m, 0.01, 100.0, "finite, in [0.01, 100] m")?;
        check_range("gps.fix_type", f64::from(s.fix_type), 0.0, 6.0, "an integer in [0, 6]")?;
        check_range("gps.satellites", f64::from(s.satellites), 0.0, 60.0, "an integer in [0, 60]")
    }
}

/// The truth the navigation sensors observe at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavTruth {
    /// Position of the IMU (the base frame's origin) \[m, W\].
    pub p_W: Vector3<f64>,
    /// Its velocity [m/s, W].
    pub v_W: Vector3<f64>,
    /// Its acceleration [m/s^2, W] (the classical acceleration, gravity not included).
    pub a_W: Vector3<f64>,
    /// Attitude, body (FLU) to world (ENU).
    pub R_WB: Rotation3<f64>,
    /// Body rate [rad/s, FLU].
    pub w_B: Vector3<f64>,
}

/// One IMU sample (accelerometer and gyroscope), body FRD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Specific force [m/s^2, FRD].
    pub accel_frd_m_s2: Vector3<f64>,
    /// Body rate [rad/s, FRD].
    pub gyro_frd_rad_s: Vector3<f64>,
}

/// One barometer sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaroSample {
    /// Static pressure \[Pa\].
    pub pressure_pa: f64,
    /// ISA altitude of the measured pressure \[m\].
    pub pressure_alt_m: f64,
    /// Air temperature \[degC\] (ISA at the true altitude).
    pub temperature_degc: f64,
}

/// One GPS fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    /// Latitude \[deg\].
    pub latitude_deg: f64,
    /// Longitude \[deg\].
    pub longitude_deg: f64,
    /// Altitude above mean sea level \[m\].
    pub altitude_m: f64,
    /// Velocity, NED [m/s].
    pub vel_ned_m_s: Vector3<f64>,
    /// Reported horizontal accuracy \[m\].
    pub eph_m: f64,
    /// Reported vertical accuracy \[m\].
    pub epv_m: f64,
    /// GPS_FIX_TYPE.
    pub fix_type: u8,
    /// Satellites visible.
    pub satellites: u8,
}

/// Due times of a periodic sample: sample `k` at `k / rate_hz` (1e-9 s tolerance).
#[derive(Debug, Clone, Copy)]
struct Every {
    rate_hz: f64,
    next: u64,
}

impl Every {
    fn new(rate_hz: f64) -> Self {
        Self { rate_hz, next: 0 }
    }
    fn due(&mut self, t_s: f64) -> bool {
        if t_s + 1e-9 < self.next as f64 / self.rate_hz {
            return false;
        }
        let after = ((t_s + 1e-9) * self.rate_hz).floor().max(0.0) as u64 + 1;
        self.next = after.max(self.next + 1);
        true
    }
}

/// The navigation sensors of one vehicle, each with its own noise stream and schedule.
#[derive(Debug, Clone)]
pub struct NavSensors {
    p: NavSensorParams,
    ltp: LocalTangentPlane,
    g_m_s2: f64,
    rng_accel: NoiseRng,
    rng_gyro: NoiseRng,
    rng_mag: NoiseRng,
    rng_baro: NoiseRng,
    rng_gps: NoiseRng,
    mag_every: Every,
    baro_every: Every,
    gps_every: Every,
}

/// A draw of three independent normal deviates of standard deviation `s`.
fn normal3(rng: &mut NoiseRng, s: f64) -> Vector3<f64> {
    Vector3::new(rng.normal(s), rng.normal(s), rng.normal(s))
}

impl NavSensors {
    /// Sensors with validated parameters, seeded from the scenario's `seed`, under gravity
    /// `g_m_s2` (the plant's).
    pub fn new(params: &NavSensorParams, seed: u64, g_m_s2: f64) -> Self {
        Self {
            p: params.clone(),
            ltp: LocalTangentPlane::new(&params.home),
            g_m_s2,
            rng_accel: NoiseRng::new(seed, STREAM_NAV_ACCEL),
            rng_gyro: NoiseRng::new(seed, STREAM_NAV_GYRO),
            rng_mag: NoiseRng::new(seed, STREAM_NAV_MAG),
            rng_baro: NoiseRng::new(seed, STREAM_NAV_BARO),
            rng_gps: NoiseRng::new(seed, STREAM_NAV_GPS),
            mag_every: Every::new(params.mag.rate_hz),
            baro_every: Every::new(params.baro.rate_hz),
            gps_every: Every::new(params.gps.rate_hz),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &NavSensorParams {
        &self.p
    }

    /// The local tangent plane about the home.
    pub fn plane(&self) -> &LocalTangentPlane {
        &self.ltp
    }

    /// The noiseless specific force [m/s^2, FRD] and rate [rad/s, FRD] of a truth.
    pub fn ideal_imu(&self, x: &NavTruth) -> ImuSample {
        let g_W = Vector3::new(0.0, 0.0, -self.g_m_s2);
        let f_B = x.R_WB.inverse() * (x.a_W - g_W);
        ImuSample { accel_frd_m_s2: flu_to_frd(&f_B), gyro_frd_rad_s: flu_to_frd(&x.w_B) }
    }

    /// Accelerometer and gyroscope (every call: they set the interface's step).
    pub fn imu(&mut self, x: &NavTruth) -> ImuSample {
        let ideal = self.ideal_imu(x);
        let a = &self.p.accel;
        let g = &self.p.gyro;
        ImuSample {
            accel_frd_m_s2: ideal.accel_frd_m_s2
                + Vector3::from(a.bias_frd_m_s2)
                + normal3(&mut self.rng_accel, a.noise_m_s2),
            gyro_frd_rad_s: ideal.gyro_frd_rad_s
                + Vector3::from(g.bias_frd_rad_s)
                + normal3(&mut self.rng_gyro, g.noise_rad_s),
        }
    }

    /// The magnetometer [gauss, FRD] if a sample is due at `t_s`.
    pub fn mag(&mut self, t_s: f64, x: &NavTruth) -> Option<Vector3<f64>> {
        if !self.mag_every.due(t_s) {
            return None;
        }
        let m = &self.p.mag;
        let b_B = x.R_WB.inverse() * ned_to_enu(&Vector3::from(m.field_ned_gauss));
        Some(
            flu_to_frd(&b_B)
                + Vector3::from(m.bias_frd_gauss)
                + normal3(&mut self.rng_mag, m.noise_gauss),
        )
    }

    /// The barometer if a sample is due at `t_s`.
    pub fn baro(&mut self, t_s: f64, x: &NavTruth) -> Option<BaroSample> {
        if !self.baro_every.due(t_s) {
            return None;
        }
        let b = &self.p.baro;
        let alt = self.p.home.altitude_m + x.p_W.z;
        let p = isa_pressure_pa(alt) + b.bias_pa + self.rng_baro.normal(b.noise_pa);
        Some(BaroSample {
            pressure_pa: p,
            pressure_alt_m: isa_altitude_m(p),
            temperature_degc: isa_temperature_k(alt) - 273.15,
        })
    }

    /// A GPS fix if one is due at `t_s`.
    pub fn gps(&mut self, t_s: f64, x: &NavTruth) -> Option<GpsFix> {
        if !self.gps_every.due(t_s) {
            return None;
        }
        let s = &self.p.gps;
        let r = &mut self.rng_gps;
        let dp = Vector3::new(
            r.normal(s.horizontal_noise_m),
            r.normal(s.horizontal_noise_m),
            r.normal(s.vertical_noise_m),
        );
        let dv = normal3(r, s.velocity_noise_m_s);
        let (lat, lon, alt) = self.ltp.to_geodetic(&(x.p_W + dp));
        Some(GpsFix {
            latitude_deg: lat,
            longitude_deg: lon,
            altitude_m: alt,
            vel_ned_m_s: enu_to_ned(&(x.v_W + dv)),
            eph_m: s.eph_m,
            epv_m: s.epv_m,
            fix_type: s.fix_type,
            satellites: s.satellites,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// The renamed fields are still read under their old names, to the same values.
    #[test]
    fn old_field_names_are_still_read() {
        let old: AccelParams =
            toml::from_str("noise_mps2 = 0.5\nbias_frd_mps2 = [0.1, 0.2, 0.3]").unwrap();
        let new: AccelParams =
            toml::from_str("noise_m_s2 = 0.5\nbias_frd_m_s2 = [0.1, 0.2, 0.3]").unwrap();
        assert_eq!(old, new);
        let old: GpsParams = toml::from_str("velocity_noise_mps = 0.3").unwrap();
        let new: GpsParams = toml::from_str("velocity_noise_m_s = 0.3").unwrap();
        assert_eq!(old, new);
        assert_eq!(new.velocity_noise_m_s, 0.3);
        assert!(
            toml::from_str::<GpsParams>("velocity_noise_mps = 0.3\nvelocity_noise_m_s = 0.3")
                .is_err()
        );
    }

    fn at_rest(R_WB: Rotation3<f64>, z_m: f64) -> NavTruth {
        NavTruth {
            p_W: Vector3::new(0.3, -0.2, z_m),
            v_W: Vector3::zeros(),
            a_W: Vector3::zeros(),
            R_WB,
            w_B: Vector3::zeros(),
        }
    }

    fn noiseless() -> NavSensorParams {
        let mut p = NavSensorParams {
            accel: AccelParams { noise_m_s2: 0.0, bias_frd_m_s2: [0.0; 3] },
            gyro: NavGyroParams { noise_rad_s: 0.0, bias_frd_rad_s: [0.0; 3] },
            ..NavSensorParams::default()
        };
        p.mag.noise_gauss = 0.0;
        p.baro.noise_pa = 0.0;
        p.gps.horizontal_noise_m = 0.0;
        p.gps.vertical_noise_m = 0.0;
        p.gps.velocity_noise_m_s = 0.0;
        p
    }

    /// The ISA table (ICAO Doc 7488): 1013.25 hPa and 15 degC at sea level; 898.75 hPa at 1 km,
    /// 794.95 hPa at 2 km, 540.20 hPa at 5 km, 226.32 hPa and -56.5 degC at 11 km; and the inverse.
    #[test]
    fn isa_pressure_and_temperature_at_known_altitudes() {
        assert!((isa_pressure_pa(0.0) - 101_325.0).abs() < 1e-9);
        assert!((isa_temperature_k(0.0) - 273.15 - 15.0).abs() < 1e-12);
        for (h, p_hpa) in [(1000.0, 898.75), (2000.0, 794.95), (5000.0, 540.20), (11_000.0, 226.32)]
        {
            let p = isa_pressure_pa(h) / 100.0;
            assert!((p - p_hpa).abs() < 0.06, "{h} m: {p} hPa vs {p_hpa}");
            assert!((isa_altitude_m(isa_pressure_pa(h)) - h).abs() < 1e-6);
        }
        assert!((isa_temperature_k(11_000.0) - 273.15 + 56.5).abs() < 1e-9);
        // The barometric gradient near sea level: dp/dh = -rho g = -1.225 * 9.80665 Pa/m.
        let dpdh = (isa_pressure_pa(0.5) - isa_pressure_pa(-0.5)) / 1.0;
        assert!((dpdh + 1.225 * G0_M_S2).abs() < 0.01, "{dpdh}");
    }

    /// At rest, level or tilted: the accelerometer reads `R_WB^T (0, 0, g)`, which is `(0, 0, -g)`
    /// FRD when level; the gyro reads zero; in free fall the specific force vanishes.
    #[test]
    fn specific_force_at_rest_and_in_free_fall() {
        let s = NavSensors::new(&noiseless(), 1, G0_M_S2);
        let level = s.ideal_imu(&at_rest(Rotation3::identity(), 0.0));
        assert_eq!(level.accel_frd_m_s2, Vector3::new(0.0, 0.0, -G0_M_S2));
        assert_eq!(level.gyro_frd_rad_s, Vector3::zeros());
        // Rolled by 0.5 rad about x (FLU and FRD share x: the right side goes down): gravity's
        // reaction tips towards the left, -y in FRD.
        let R = Rotation3::from_euler_angles(0.5, 0.0, 0.0);
        let f = s.ideal_imu(&at_rest(R, 0.0)).accel_frd_m_s2;
        let want_flu = R.inverse() * Vector3::new(0.0, 0.0, G0_M_S2);
        assert!((f - flu_to_frd(&want_flu)).norm() < 1e-12);
        assert!((f.norm() - G0_M_S2).abs() < 1e-12);
        assert!((f.y + G0_M_S2 * 0.5_f64.sin()).abs() < 1e-12, "{f}");
        assert!((f.z + G0_M_S2 * 0.5_f64.cos()).abs() < 1e-12, "{f}");
        let mut fall = at_rest(R, 3.0);
        fall.a_W = Vector3::new(0.0, 0.0, -G0_M_S2);
        assert!(s.ideal_imu(&fall).accel_frd_m_s2.norm() < 1e-12);
        // A body yawing at 1 rad/s (FLU +z, counter-clockwise from above) reads -1 rad/s FRD z.
        let mut spin = at_rest(R, 0.0);
        spin.w_B = Vector3::new(0.1, 0.2, 1.0);
        assert_eq!(s.ideal_imu(&spin).gyro_frd_rad_s, Vector3::new(0.1, -0.2, -1.0));
    }

    /// The projection: the home maps to the origin; the distance from the home is preserved
    /// (haversine great-circle distance equals the plane's radius); round trips to 1e-6 m over
    /// points up to 50 km away; north is +y of W and east +x.
    #[test]
    fn local_tangent_plane_round_trips_and_preserves_distance() {
        for home in [
            HomeParams::default(),
            HomeParams { latitude_deg: -33.9, longitude_deg: 151.2, altitude_m: 10.0 },
            HomeParams { latitude_deg: 0.0, longitude_deg: -179.9, altitude_m: 0.0 },
        ] {
            let ltp = LocalTangentPlane::new(&home);
            let (lat, lon, alt) = ltp.to_geodetic(&Vector3::zeros());
            assert_eq!((lat, lon, alt), (home.latitude_deg, home.longitude_deg, home.altitude_m));
            for k in 0..60 {
                let a = k as f64;
                let p = Vector3::new(
                    (a * 0.7).sin() * 50_000.0 * (a / 60.0),
                    (a * 1.3).cos() * 30_000.0,
                    a - 20.0,
                );
                let (lat, lon, alt) = ltp.to_geodetic(&p);
                let back = ltp.to_local(lat, lon, alt);
                assert!((back - p).norm() < 1e-6, "{p} -> {back}");
                // Haversine distance on the same sphere.
                let (p1, p2) = (home.latitude_deg.to_radians(), lat.to_radians());
                let dl = (lon - home.longitude_deg).to_radians();
                let h = ((p2 - p1) / 2.0).sin().powi(2)
                    + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
                let d = 2.0 * EARTH_RADIUS_M * h.sqrt().asin();
                assert!((d - p.xy().norm()).abs() < 1e-6, "{d} vs {}", p.xy().norm());
            }
            let (lat_n, lon_n, _) = ltp.to_geodetic(&Vector3::new(0.0, 100.0, 0.0));
            assert!(lat_n > home.latitude_deg && (lon_n - home.longitude_deg).abs() < 1e-12);
            let (lat_e, lon_e, _) = ltp.to_geodetic(&Vector3::new(100.0, 0.0, 0.0));
            assert!(lon_e > home.longitude_deg && (lat_e - home.latitude_deg).abs() < 1e-6);
            // 1 m north is 1 / R rad of latitude.
            let (lat1, _, _) = ltp.to_geodetic(&Vector3::new(0.0, 1.0, 0.0));
            assert!(((lat1 - home.latitude_deg).to_radians() * EARTH_RADIUS_M - 1.0).abs() < 1e-9);
        }
    }

    /// The magnetometer reads the NED field when level and facing north (yaw 90 deg in ENU: x_B
    /// along north), rotates with yaw, and keeps its norm.
    #[test]
    fn magnetometer_reads_the_field_in_the_body() {
        let p = noiseless();
        let mut s = NavSensors::new(&p, 3, G0_M_S2);
        let field = Vector3::from(p.mag.field_ned_gauss);
        let north = Rotation3::from_euler_angles(0.0, 0.0, core::f64::consts::FRAC_PI_2);
        let m = s.mag(0.0, &at_rest(north, 0.0)).unwrap();
        assert!((m - field).norm() < 1e-12, "{m}");
        // Facing east (yaw 0 in ENU): body x = east, y (FRD right) = south, so (E, -N, D).
        let m = s.mag(0.01, &at_rest(Rotation3::identity(), 0.0)).unwrap();
        assert!((m - Vector3::new(field.y, -field.x, field.z)).norm() < 1e-12, "{m}");
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let m = s.mag(0.02, &at_rest(q.to_rotation_matrix(), 0.0)).unwrap();
        assert!((m.norm() - field.norm()).abs() < 1e-12);
        assert!(s.mag(0.025, &at_rest(north, 0.0)).is_none(), "100 Hz: nothing 5 ms later");
    }

    /// Schedules: over 1 s of 4 ms steps, 100 mag samples, 50 baro samples, 10 GPS fixes.
    #[test]
    fn rates_over_one_second_of_4ms_steps() {
        let mut s = NavSensors::new(&NavSensorParams::default(), 5, G0_M_S2);
        let x = at_rest(Rotation3::identity(), 0.0);
        let (mut m, mut b, mut g) = (0, 0, 0);
        for k in 0..250 {
            let t = k as f64 * 0.004;
            m += usize::from(s.mag(t, &x).is_some());
            b += usize::from(s.baro(t, &x).is_some());
            g += usize::from(s.gps(t, &x).is_some());
        }
        assert_eq!((m, b, g), (100, 50, 10));
    }

    /// Noise statistics over 20 000 samples: the accelerometer's mean is the bias plus (0, 0, -g)
    /// and its standard deviation the parameter (within 3 %); the barometer's pressure spread is
    /// its noise; the GPS horizontal spread (in metres, through the projection) is its noise.
    /// Same seed, same samples; another seed, others.
    #[test]
    fn noise_statistics_and_seeding() {
        let p = NavSensorParams::default();
        let x = at_rest(Rotation3::identity(), 2.0);
        let n = 20_000;
        let mut s = NavSensors::new(&p, 11, G0_M_S2);
        let (mut sum, mut sq) = (Vector3::zeros(), Vector3::zeros());
        let (mut bs, mut bq) = (0.0, 0.0);
        let (mut gs, mut gq) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..n {
            let a = s.imu(&x).accel_frd_m_s2;
            sum += a;
            sq += a.component_mul(&a);
            // Baro and GPS sampled every call by asking at their own due times.
            let b = s.baro(k as f64 / p.baro.rate_hz, &x).unwrap().pressure_pa;
            bs += b;
            bq += b * b;
            let f = s.gps(k as f64 / p.gps.rate_hz, &x).unwrap();
            let e = s.plane().to_local(f.latitude_deg, f.longitude_deg, f.altitude_m) - x.p_W;
            gs += e;
            gq += e.component_mul(&e);
        }
        let nf = n as f64;
        let mean = sum / nf;
        let want = Vector3::from(p.accel.bias_frd_m_s2) + Vector3::new(0.0, 0.0, -G0_M_S2);
        let sem = p.accel.noise_m_s2 / nf.sqrt();
        assert!((mean - want).abs().max() < 4.0 * sem, "{mean} vs {want}");
        for i in 0..3 {
            let sd = (sq[i] / nf - mean[i] * mean[i]).sqrt();
            assert!((sd / p.accel.noise_m_s2 - 1.0).abs() < 0.03, "axis {i}: {sd}");
            let gsd = (gq[i] / nf - (gs[i] / nf).powi(2)).sqrt();
            let want = if i < 2 { p.gps.horizontal_noise_m } else { p.gps.vertical_noise_m };
            assert!((gsd / want - 1.0).abs() < 0.03, "gps axis {i}: {gsd}");
        }
        let bsd = (bq / nf - (bs / nf).powi(2)).sqrt();
        assert!((bsd / p.baro.noise_pa - 1.0).abs() < 0.03, "{bsd}");
        assert!((bs / nf - isa_pressure_pa(p.home.altitude_m + 2.0)).abs() < 4.0 / nf.sqrt());
        let draw = |seed| {
            let mut s = NavSensors::new(&p, seed, G0_M_S2);
            (0..5).map(|_| s.imu(&x).accel_frd_m_s2).collect::<Vec<_>>()
        };
        assert_eq!(draw(7), draw(7));
        assert_ne!(draw(7), draw(8));
    }

    /// Validation names the field and the range.
    #[test]
    fn validation_names_the_field() {
        assert!(NavSensorParams::default().validate().is_ok());
        let mut p = NavSensorParams::default();
        p.home.latitude_deg = 95.0;
        assert_eq!(p.validate().unwrap_err().field, "home.latitude_deg");
        let mut p = NavSensorParams::default();
        p.mag.field_ned_gauss = [0.0, 0.0, 0.0];
        assert_eq!(p.validate().unwrap_err().field, "mag.field_ned_gauss");
        let mut p = NavSensorParams::default();
        p.gps.fix_type = 9;
        assert_eq!(p.validate().unwrap_err().field, "gps.fix_type");
        let mut p = NavSensorParams::default();
        p.baro.noise_pa = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "baro.noise_pa");
    }
}
