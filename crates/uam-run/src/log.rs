//! The run log: one typed sample per position-loop tick, written to `log.csv` outside the loop.
//!
//! Column names are the field names of [`LogRow`] (the paper's plus the estimator's internals;
//! listed with their units in docs/FORMATS.md, generated from these doc comments): SI units and
//! radians, frames in the names (`_x` etc. are world-frame axes).

use serde::{Deserialize, Serialize};
use std::io::Write;

/// Phase of the run at a sample.
pub const PHASE_APPROACH: u8 = 0;
/// Pushing phase: from first contact on.
pub const PHASE_PUSH: u8 = 1;

/// One sample of the run, taken at a position-loop tick. Positions are ground truth from the plant;
/// references and estimates are what the controller computed at that tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LogRow {
    /// Simulated time \[s\].
    pub t_s: f64,
    /// 0 ([`PHASE_APPROACH`]) before first contact, 1 ([`PHASE_PUSH`]) after.
    pub phase: u8,
    /// End-effector (pad centre) position in W, x \[m\].
    pub pe_x_m: f64,
    /// End-effector position in W, y \[m\].
    pub pe_y_m: f64,
    /// End-effector position in W, z \[m\].
    pub pe_z_m: f64,
    /// End-effector reference p_e,r in W, x \[m\] (Algorithm 1, line 7).
    pub pe_ref_x_m: f64,
    /// End-effector reference, y \[m\].
    pub pe_ref_y_m: f64,
    /// End-effector reference, z \[m\].
    pub pe_ref_z_m: f64,
    /// Contact-surface target point p_s in W, x \[m\].
    pub ps_x_m: f64,
    /// Contact-surface target point p_s in W, y \[m\].
    pub ps_y_m: f64,
    /// Whole-system centre of mass p_c in W, x \[m\].
    pub pc_x_m: f64,
    /// Whole-system centre of mass p_c in W, y \[m\].
    pub pc_y_m: f64,
    /// Roll phi_x (ZYX Euler) \[rad\].
    pub roll_rad: f64,
    /// Pitch phi_y \[rad\].
    pub pitch_rad: f64,
    /// Yaw phi_z \[rad\].
    pub yaw_rad: f64,
    /// Roll reference phi_x,r \[rad\].
    pub roll_ref_rad: f64,
    /// Pitch reference phi_y,r \[rad\].
    pub pitch_ref_rad: f64,
    /// Yaw reference phi_z,r \[rad\].
    pub yaw_ref_rad: f64,
    /// Tilt: angle between body z and world z \[rad\].
    pub tilt_rad: f64,
    /// Arm joint 1 angle \[rad\].
    pub theta1_rad: f64,
    /// Arm joint 2 angle \[rad\].
    pub theta2_rad: f64,
    /// Arm joint 1 reference (-roll) \[rad\].
    pub theta1_ref_rad: f64,
    /// Arm joint 2 reference (-pitch) \[rad\].
    pub theta2_ref_rad: f64,
    /// Total thrust commanded \[N\].
    pub thrust_n: f64,
    /// Penetration delta of Algorithm 1 \[m\].
    pub delta_m: f64,
    /// Magnitude of the true contact force on the pad \[N\].
    pub contact_force_n: f64,
    /// True contact force on the vehicle in W, x \[N\].
    pub f_contact_x_n: f64,
    /// True contact force on the vehicle in W, y \[N\].
    pub f_contact_y_n: f64,
    /// True contact force on the vehicle in W, z \[N\].
    pub f_contact_z_n: f64,
    /// Structure reference point (cart face centre, door hinge, wall face) in W, x \[m\].
    pub structure_x_m: f64,
    /// Structure reference point in W, y \[m\].
    pub structure_y_m: f64,
    /// Structure yaw (door angle for the door) \[rad\].
    pub structure_yaw_rad: f64,
    /// Speed of the contact surface [m/s].
    #[serde(alias = "structure_speed_mps")]
    pub structure_speed_m_s: f64,
    /// Horizontal DOB's disturbance estimate `-u_u` (eq. 8) in W, x [m/s^2] (0 without it).
    #[serde(alias = "d_u_hat_x_mps2")]
    pub d_u_hat_x_m_s2: f64,
    /// Horizontal DOB's disturbance estimate, y [m/s^2].
    #[serde(alias = "d_u_hat_y_mps2")]
    pub d_u_hat_y_m_s2: f64,
    /// True horizontal disturbance acceleration from contact, f_contact / m_c, x [m/s^2].
    #[serde(alias = "d_u_true_x_mps2")]
    pub d_u_true_x_m_s2: f64,
    /// True horizontal disturbance acceleration from contact, y [m/s^2].
    #[serde(alias = "d_u_true_y_mps2")]
    pub d_u_true_y_m_s2: f64,
    /// Phase of the controller's reference generator: 0 hover, 1 approach, 2 push.
    pub ref_phase: u8,
    /// 1 when the door variant's yaw test (Algorithm 1, line 2a) deferred the forward update on
    /// this position tick.
    pub forward_deferred: u8,
    /// The push's safety envelope: 0 free, 1 forward update held, 2 backing off.
    pub envelope: u8,
    /// 1 while the pad touches the structure.
    pub in_contact: u8,
    /// 1 when the last attitude tick's allocation had to give (a rotor at a limit).
    pub alloc_saturated: u8,
    /// Fraction of the commanded yaw torque the allocation kept on the last attitude tick.
    pub yaw_torque_kept: f64,
}

/// The samples of one run, in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunLog {
    /// Samples, one per position-loop tick.
    pub rows: Vec<LogRow>,
}

impl RunLog {
    /// Writes the log as CSV with a header row.
    pub fn write_csv<W: Write>(&self, w: W) -> Result<(), csv::Error> {
        let mut wr = csv::Writer::from_writer(w);
        if self.rows.is_empty() {
            wr.write_record(column_names())?;
        }
        for r in &self.rows {
            wr.serialize(r)?;
        }
        wr.flush()?;
        Ok(())
    }

    /// Reads a log written by [`RunLog::write_csv`].
    pub fn read_csv<R: std::io::Read>(r: R) -> Result<RunLog, csv::Error> {
        let mut rd = csv::Reader::from_reader(r);
        let rows = rd.deserialize().collect::<Result<Vec<LogRow>, _>>()?;
        Ok(RunLog { rows })
    }
}

/// The CSV header, in column order.
pub fn column_names() -> Vec<String> {
    let mut wr = csv::Writer::from_writer(Vec::new());
    // Serializing one row writes the header first; keep only that line.
    let _ = wr.serialize(LogRow::default());
    let bytes = wr.into_inner().unwrap_or_default();
    let text = String::from_utf8_lossy(&bytes);
    text.lines().next().unwrap_or("").split(',').map(str::to_string).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_has_every_column_of_experiments_md() {
        let cols = column_names();
        for c in "t_s, pe_x_m, pe_y_m, pe_z_m, pe_ref_x_m, pe_ref_y_m, pe_ref_z_m, ps_x_m, ps_y_m, roll_rad, \
                  pitch_rad, yaw_rad, roll_ref_rad, pitch_ref_rad, yaw_ref_rad, theta1_rad, theta2_rad, \
                  theta1_ref_rad, theta2_ref_rad, thrust_n, delta_m, contact_force_n, structure_x_m, \
                  structure_y_m, structure_yaw_rad"
            .split(',')
            .map(str::trim)
        {
            assert!(cols.iter().any(|x| x == c), "missing column {c}");
        }
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let mut r = LogRow { t_s: 0.01, pitch_rad: 0.1 + 0.2, delta_m: 1e-17, ..LogRow::default() };
        r.in_contact = 1;
        let log =
            RunLog { rows: vec![r, LogRow { t_s: 0.02, pitch_rad: -std::f64::consts::PI, ..r }] };
        let mut buf = Vec::new();
        log.write_csv(&mut buf).unwrap();
        let back = RunLog::read_csv(buf.as_slice()).unwrap();
        assert_eq!(back, log);
    }

    /// A log written before the columns' rename (`structure_speed_mps`, `d_u_*_mps2`) is still
    /// read, to the same rows; a new one is written with the new names only.
    #[test]
    fn a_log_with_the_old_column_names_is_still_read() {
        let r = LogRow {
            t_s: 0.01,
            structure_speed_m_s: 0.25,
            d_u_hat_x_m_s2: -1.5,
            d_u_true_y_m_s2: 2.5,
            ..LogRow::default()
        };
        let log = RunLog { rows: vec![r] };
        let mut buf = Vec::new();
        log.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let (header, body) = text.split_once('\n').unwrap();
        assert!(!header.contains("mps"), "{header}");
        let old_header =
            header.replace("_m_s2", "_mps2").replace("structure_speed_m_s", "structure_speed_mps");
        assert_eq!(old_header.matches("mps").count(), 5, "{old_header}");
        let back = RunLog::read_csv(format!("{old_header}\n{body}").as_bytes()).unwrap();
        assert_eq!(back, log);
    }
}
